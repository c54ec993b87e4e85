//! The vertex stage: vertex attributes in, clip-space position and varyings out, either through a
//! Rust vertex program or GL's fixed-function transform and lighting (2.11, 2.14).

use glam::{Mat4, Vec3, Vec4};

use crate::lighting::{light_vertex, LightingState};

/// Most varying floats a vertex may carry to the rasterizer: exactly the fixed-function layout
/// with [`crate::texturing::MAX_TEXTURE_UNITS`] units, fog inputs and two-sided lighting.
pub const MAX_VARYINGS: usize = 50;
/// Most user clip planes / clip distances (GL_MAX_CLIP_PLANES is at least 6).
pub const MAX_CLIP_PLANES: usize = 8;

/// One vertex attribute: an array with one value per vertex, or GL's "current" value for all.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Attribute<T> {
    /// One value per vertex.
    PerVertex(Vec<T>),
    /// The same value for every vertex (glColor, glNormal outside glBegin/glEnd).
    Constant(T),
}

impl<T: Copy> Attribute<T> {
    /// The value for vertex `index`. Indices are validated against [`VertexAttributes::len`].
    #[inline(always)]
    pub fn get(&self, index: usize) -> T {
        match self {
            Attribute::PerVertex(values) => values[index],
            Attribute::Constant(value) => *value,
        }
    }

    /// Number of per-vertex values, or `None` for a constant.
    #[allow(clippy::len_without_is_empty)]
    pub fn len(&self) -> Option<usize> {
        match self {
            Attribute::PerVertex(values) => Some(values.len()),
            Attribute::Constant(_) => None,
        }
    }
}

/// The vertex arrays of a draw (glVertexPointer, glColorPointer, glNormalPointer, ...).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct VertexAttributes {
    /// Object-space positions (x, y, z, w).
    pub positions: Vec<[f32; 4]>,
    /// Primary colours; GL's current colour defaults to (1, 1, 1, 1).
    pub colors: Attribute<[f32; 4]>,
    /// Normals; GL's current normal defaults to (0, 0, 1).
    pub normals: Attribute<[f32; 3]>,
    /// Texture coordinate sets (s, t, r, q), one per texture unit; used by vertex programs and,
    /// from step 2 on, by the fixed-function texture stage.
    pub texcoords: Vec<Attribute<[f32; 4]>>,
    /// Secondary colours (glSecondaryColor); GL's current secondary colour defaults to
    /// (0, 0, 0, 1). Only RGB reaches the colour sum.
    #[cfg_attr(feature = "serde", serde(default = "default_secondary_colors"))]
    pub secondary_colors: Attribute<[f32; 4]>,
    /// Fog coordinates (glFogCoord), read by fog with the FOG_COORD source; GL's current fog
    /// coordinate defaults to 0.
    #[cfg_attr(feature = "serde", serde(default = "default_fog_coordinates"))]
    pub fog_coordinates: Attribute<f32>,
}

/// GL's initial current secondary colour (2.7).
pub const DEFAULT_SECONDARY_COLOR: [f32; 4] = [0.0, 0.0, 0.0, 1.0];

#[cfg(feature = "serde")]
fn default_secondary_colors() -> Attribute<[f32; 4]> {
    Attribute::Constant(DEFAULT_SECONDARY_COLOR)
}

#[cfg(feature = "serde")]
fn default_fog_coordinates() -> Attribute<f32> {
    Attribute::Constant(0.0)
}

impl VertexAttributes {
    /// Positions with GL's current colour, normal, secondary colour and fog coordinate.
    pub fn from_positions(positions: Vec<[f32; 4]>) -> Self {
        VertexAttributes {
            positions,
            colors: Attribute::Constant([1.0; 4]),
            normals: Attribute::Constant([0.0, 0.0, 1.0]),
            texcoords: Vec::new(),
            secondary_colors: Attribute::Constant(DEFAULT_SECONDARY_COLOR),
            fog_coordinates: Attribute::Constant(0.0),
        }
    }

    /// Number of vertices: the shortest per-vertex array.
    pub fn len(&self) -> usize {
        let mut n = self.positions.len();
        let lengths = [self.colors.len(), self.normals.len(), self.secondary_colors.len(), self.fog_coordinates.len()];
        for len in lengths.into_iter().flatten() {
            n = n.min(len);
        }
        for t in &self.texcoords {
            if let Some(len) = t.len() {
                n = n.min(len);
            }
        }
        n
    }

    /// True when there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// How the varyings of a vertex program are laid out, for the stages that treat colours specially.
///
/// [`FixedFunction`] writes, with `u` texture units ([`crate::texturing`] reads the same
/// places): the primary colour at 0..4 and the secondary colour at 4..8 (the 8 colour
/// components, so flat shading and the back-colour swap treat both colours), unit i's (s, t, r, q)
/// at [`crate::texturing::TEXCOORD_VARYINGS`] + 4·i, the fog inputs at
/// [`crate::texturing::fog_varyings`]`(u)` (eye z, then the fog coordinate attribute), and, with
/// two-sided lighting, the back primary and secondary colours in the 8 varyings after those.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VaryingLayout {
    /// Number of varying floats used (at most [`MAX_VARYINGS`]).
    pub count: usize,
    /// The first `color_components` varyings are colours: flat shading takes them from the
    /// provoking vertex, and the fixed fragment stage reads RGBA from varyings 0..4.
    pub color_components: usize,
    /// Where the back-face colours start, for two-sided lighting: back-facing polygons use
    /// varyings `back..back + color_components` as their colours.
    pub back_colors: Option<usize>,
    /// Number of user clip distances written (at most [`MAX_CLIP_PLANES`]); a point is kept where
    /// the distance is ≥ 0.
    pub clip_distances: usize,
}

/// A vertex after the vertex stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadedVertex {
    /// Clip-space position (x, y, z, w).
    pub clip: [f32; 4],
    /// Varyings; the first [`VaryingLayout::count`] are meaningful.
    pub varyings: [f32; MAX_VARYINGS],
    /// User clip distances.
    pub clip_distances: [f32; MAX_CLIP_PLANES],
}

impl Default for ShadedVertex {
    fn default() -> Self {
        ShadedVertex { clip: [0.0; 4], varyings: [0.0; MAX_VARYINGS], clip_distances: [0.0; MAX_CLIP_PLANES] }
    }
}

/// A programmable vertex stage written in Rust. It must be pure: the pipeline may call it more
/// than once per vertex, from any worker thread.
pub trait VertexProgram: Sync {
    /// The varyings this program writes.
    fn layout(&self) -> VaryingLayout;
    /// Shades vertex `index` of `attributes` into `out` (which starts zeroed).
    fn shade(&self, attributes: &VertexAttributes, index: usize, out: &mut ShadedVertex);
}

/// Texture coordinate generation for one coordinate (2.11.4).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum TexGen {
    /// OBJECT_LINEAR: plane · object position.
    ObjectLinear([f32; 4]),
    /// EYE_LINEAR: plane · eye position; the plane is in eye coordinates (GL transforms it by the
    /// inverse modelview in force when it is specified).
    EyeLinear([f32; 4]),
    /// SPHERE_MAP (s and t only).
    SphereMap,
    /// REFLECTION_MAP: the eye-space reflection vector (s, t and r).
    ReflectionMap,
    /// NORMAL_MAP: the eye-space normal (s, t and r).
    NormalMap,
}

/// Texture coordinates of one unit: per-coordinate generation, then the texture matrix.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct TexCoordUnit {
    /// Generation for s, t, r and q; `None` takes the vertex's texture coordinate of this unit.
    pub texgen: [Option<TexGen>; 4],
    /// GL_TEXTURE matrix.
    pub matrix: Mat4,
}

impl Default for TexCoordUnit {
    fn default() -> Self {
        TexCoordUnit { texgen: [None; 4], matrix: Mat4::IDENTITY }
    }
}

/// GL's fixed-function vertex stage: modelview, projection, lighting (primary and secondary
/// colours), user clip planes, texture coordinates and the fog inputs. See [`VaryingLayout`] for
/// where it writes them.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct FixedFunction {
    /// Eye from object (GL_MODELVIEW).
    pub eye_from_object: Mat4,
    /// Clip from eye (GL_PROJECTION).
    pub clip_from_eye: Mat4,
    /// Lighting; when disabled the vertex colour passes through.
    pub lighting: LightingState,
    /// Enabled user clip planes in eye coordinates (glClipPlane, already transformed by the
    /// inverse modelview in force when they were specified): keep where `plane · eye ≥ 0`.
    pub clip_planes: Vec<[f32; 4]>,
    /// Texture coordinates per texture unit, written to varyings
    /// [`crate::texturing::TEXCOORD_VARYINGS`] + 4·unit.
    pub texture_units: Vec<TexCoordUnit>,
}

impl Default for FixedFunction {
    fn default() -> Self {
        FixedFunction {
            eye_from_object: Mat4::IDENTITY,
            clip_from_eye: Mat4::IDENTITY,
            lighting: LightingState::default(),
            clip_planes: Vec::new(),
            texture_units: Vec::new(),
        }
    }
}

impl FixedFunction {
    /// A transform-only stage.
    pub fn new(eye_from_object: Mat4, clip_from_eye: Mat4) -> Self {
        FixedFunction { eye_from_object, clip_from_eye, ..Default::default() }
    }
}

impl VertexProgram for FixedFunction {
    fn layout(&self) -> VaryingLayout {
        let two_sided = self.lighting.enabled && self.lighting.two_sided;
        let back = self.back_colors();
        VaryingLayout {
            count: if two_sided { back + COLOR_COMPONENTS } else { back },
            color_components: COLOR_COMPONENTS,
            back_colors: two_sided.then_some(back),
            clip_distances: self.clip_planes.len().min(MAX_CLIP_PLANES),
        }
    }

    fn shade(&self, attributes: &VertexAttributes, index: usize, out: &mut ShadedVertex) {
        let object = Vec4::from_array(attributes.positions[index]);
        let eye = self.eye_from_object * object;
        out.clip = (self.clip_from_eye * eye).to_array();
        let color = attributes.colors.get(index);
        const SECONDARY: usize = crate::texturing::SECONDARY_COLOR_VARYINGS;
        if self.lighting.enabled {
            let normal = Vec3::from_array(attributes.normals.get(index));
            let eye_normal = normal_matrix(self.eye_from_object) * normal;
            let lit = light_vertex(&self.lighting, eye, eye_normal, color);
            out.varyings[0..4].copy_from_slice(&lit.front);
            out.varyings[SECONDARY..SECONDARY + 4].copy_from_slice(&lit.front_secondary);
            if self.lighting.two_sided {
                let b = self.back_colors();
                out.varyings[b..b + 4].copy_from_slice(&lit.back);
                out.varyings[b + SECONDARY..b + SECONDARY + 4].copy_from_slice(&lit.back_secondary);
            }
        } else {
            // GL clamps the current colours to [0, 1] (2.14.6 with lighting off).
            let secondary = attributes.secondary_colors.get(index);
            for (o, c) in out.varyings[0..4].iter_mut().zip(color) {
                *o = c.clamp(0.0, 1.0);
            }
            for (o, c) in out.varyings[SECONDARY..SECONDARY + 4].iter_mut().zip(secondary) {
                *o = c.clamp(0.0, 1.0);
            }
        }
        // The fog inputs: eye z (|z_e| is taken per fragment; Mesa too uses the eye z of the
        // un-divided eye position) and the fog coordinate attribute.
        let fog = crate::texturing::fog_varyings(self.units());
        out.varyings[fog] = eye.z;
        out.varyings[fog + 1] = attributes.fog_coordinates.get(index);
        for (distance, plane) in out.clip_distances.iter_mut().zip(&self.clip_planes) {
            *distance = Vec4::from_array(*plane).dot(eye);
        }
        if !self.texture_units.is_empty() {
            self.texture_coordinates(attributes, index, object, eye, out);
        }
    }
}

/// Colour components of the fixed-function layout: primary then secondary RGBA.
const COLOR_COMPONENTS: usize = 8;

impl FixedFunction {
    /// Texture units written.
    fn units(&self) -> usize {
        self.texture_units.len().min(crate::texturing::MAX_TEXTURE_UNITS)
    }

    /// Where the back colours (primary, then secondary) start: after the fog inputs.
    fn back_colors(&self) -> usize {
        crate::texturing::fog_varyings(self.units()) + crate::texturing::FOG_VARYINGS
    }

    fn texture_coordinates(
        &self,
        attributes: &VertexAttributes,
        index: usize,
        object: Vec4,
        eye: Vec4,
        out: &mut ShadedVertex,
    ) {
        let needs_normal = self.texture_units.iter().any(|u| {
            u.texgen.iter().any(|g| matches!(g, Some(TexGen::SphereMap | TexGen::ReflectionMap | TexGen::NormalMap)))
        });
        let (n, r, sphere) = if needs_normal {
            let mut n = normal_matrix(self.eye_from_object) * Vec3::from_array(attributes.normals.get(index));
            if self.lighting.normalize {
                n = n.normalize_or_zero();
            }
            // u: the unit vector from the eye to the vertex; r = u − 2 n (n · u) (2.11.4).
            let u = if eye.w != 0.0 {
                (eye.truncate() / eye.w).normalize_or_zero()
            } else {
                eye.truncate().normalize_or_zero()
            };
            let r = u - 2.0 * n * n.dot(u);
            let m = 2.0 * (r.x * r.x + r.y * r.y + (r.z + 1.0) * (r.z + 1.0)).sqrt();
            let sphere = if m > 0.0 { [r.x / m + 0.5, r.y / m + 0.5] } else { [0.5, 0.5] };
            (n, r, sphere)
        } else {
            (Vec3::ZERO, Vec3::ZERO, [0.5, 0.5])
        };
        for (unit, tc) in self.texture_units.iter().enumerate().take(crate::texturing::MAX_TEXTURE_UNITS) {
            let given = attributes.texcoords.get(unit).map_or([0.0, 0.0, 0.0, 1.0], |a| a.get(index));
            let mut coords = given;
            for (k, generation) in tc.texgen.iter().enumerate() {
                if let Some(g) = generation {
                    coords[k] = match g {
                        TexGen::ObjectLinear(p) => Vec4::from_array(*p).dot(object),
                        TexGen::EyeLinear(p) => Vec4::from_array(*p).dot(eye),
                        TexGen::SphereMap => sphere.get(k).copied().unwrap_or(given[k]),
                        TexGen::ReflectionMap => r.to_array().get(k).copied().unwrap_or(given[k]),
                        TexGen::NormalMap => n.to_array().get(k).copied().unwrap_or(given[k]),
                    };
                }
            }
            let transformed = tc.matrix * Vec4::from_array(coords);
            let base = crate::texturing::TEXCOORD_VARYINGS + 4 * unit;
            out.varyings[base..base + 4].copy_from_slice(&transformed.to_array());
        }
    }
}

/// The matrix that takes object normals to eye normals: the inverse transpose of the upper 3×3
/// of the modelview (2.11.3).
pub fn normal_matrix(eye_from_object: Mat4) -> glam::Mat3 {
    glam::Mat3::from_mat4(eye_from_object).inverse().transpose()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lighting::{Light, Material};
    use crate::texturing::{fog_varyings, SECONDARY_COLOR_VARYINGS, TEXCOORD_VARYINGS};

    fn shade(program: &FixedFunction, attributes: &VertexAttributes) -> ShadedVertex {
        let mut out = ShadedVertex::default();
        program.shade(attributes, 0, &mut out);
        out
    }

    #[test]
    fn layout_puts_both_colours_first_then_coordinates_fog_and_back_colours() {
        let plain = FixedFunction::default();
        assert_eq!(
            plain.layout(),
            VaryingLayout { count: 10, color_components: 8, back_colors: None, clip_distances: 0 }
        );
        let units = FixedFunction { texture_units: vec![TexCoordUnit::default(); 2], ..Default::default() };
        assert_eq!(fog_varyings(2), TEXCOORD_VARYINGS + 8);
        assert_eq!(units.layout().count, fog_varyings(2) + 2);
        let mut two_sided = units.clone();
        two_sided.lighting.enabled = true;
        two_sided.lighting.two_sided = true;
        let layout = two_sided.layout();
        assert_eq!(layout.back_colors, Some(fog_varyings(2) + 2));
        assert_eq!(layout.count, fog_varyings(2) + 2 + 8);
        // Every unit with two-sided lighting still fits.
        two_sided.texture_units = vec![TexCoordUnit::default(); crate::texturing::MAX_TEXTURE_UNITS];
        assert_eq!(two_sided.layout().count, MAX_VARYINGS);
    }

    #[test]
    fn unlit_vertices_carry_the_clamped_secondary_colour_eye_z_and_fog_coordinate() {
        let program = FixedFunction::new(Mat4::from_translation(Vec3::new(0.0, 0.0, -5.0)), Mat4::IDENTITY);
        let mut attributes = VertexAttributes::from_positions(vec![[1.0, 2.0, 0.5, 1.0]]);
        attributes.secondary_colors = Attribute::PerVertex(vec![[1.5, -0.25, 0.5, 0.0]]);
        attributes.fog_coordinates = Attribute::PerVertex(vec![-3.0]);
        let out = shade(&program, &attributes);
        assert_eq!(out.varyings[..4], [1.0; 4]);
        assert_eq!(out.varyings[SECONDARY_COLOR_VARYINGS..SECONDARY_COLOR_VARYINGS + 4], [1.0, 0.0, 0.5, 0.0]);
        let fog = fog_varyings(0);
        assert_eq!(out.varyings[fog..fog + 2], [-4.5, -3.0]);
        // GL's current secondary colour and fog coordinate.
        let out = shade(&program, &VertexAttributes::from_positions(vec![[0.0, 0.0, 0.0, 1.0]]));
        assert_eq!(out.varyings[SECONDARY_COLOR_VARYINGS..SECONDARY_COLOR_VARYINGS + 4], [0.0, 0.0, 0.0, 1.0]);
        assert_eq!(out.varyings[fog + 1], 0.0);
    }

    #[test]
    fn separate_specular_goes_to_the_secondary_varyings_front_and_back() {
        // A white specular-only light along +z, shininess 0: the specular term is 1 on whichever
        // side faces the light.
        let light = Light { enabled: true, specular: [1.0; 4], position: [0.0, 0.0, 1.0, 0.0], ..Default::default() };
        let material = Material { specular: [0.5, 0.25, 1.0, 1.0], ..Default::default() };
        let lighting = crate::LightingState {
            enabled: true,
            lights: vec![light],
            separate_specular: true,
            two_sided: true,
            model_ambient: [0.0, 0.0, 0.0, 1.0],
            front: Material { ambient: [0.0; 4], ..material },
            back: Material { ambient: [0.0; 4], specular: [0.25, 0.5, 0.75, 1.0], ..material },
            ..Default::default()
        };
        let program = FixedFunction { lighting, ..Default::default() };
        let mut attributes = VertexAttributes::from_positions(vec![[0.0, 0.0, 0.0, 1.0]]);
        // The secondary colour attribute is ignored when lit.
        attributes.secondary_colors = Attribute::Constant([1.0; 4]);
        let back = program.layout().back_colors.unwrap();
        let out = shade(&program, &attributes);
        assert_eq!(out.varyings[SECONDARY_COLOR_VARYINGS..SECONDARY_COLOR_VARYINGS + 4], [0.5, 0.25, 1.0, 1.0]);
        assert_eq!(out.varyings[back + 4..back + 8], [0.0, 0.0, 0.0, 1.0]);
        attributes.normals = Attribute::Constant([0.0, 0.0, -1.0]);
        let out = shade(&program, &attributes);
        assert_eq!(out.varyings[SECONDARY_COLOR_VARYINGS..SECONDARY_COLOR_VARYINGS + 4], [0.0, 0.0, 0.0, 1.0]);
        assert_eq!(out.varyings[back + 4..back + 8], [0.25, 0.5, 0.75, 1.0]);
        // The primary colours hold no specular.
        assert_eq!(out.varyings[back..back + 3], [0.0; 3]);
    }
}
