//! The vertex stage: vertex attributes in, clip-space position and varyings out, either through a
//! Rust vertex program or GL's fixed-function transform and lighting (2.11, 2.14).

use glam::{Mat4, Vec3, Vec4};

use crate::lighting::{light_vertex, LightingState};

/// Most varying floats a vertex may carry to the rasterizer.
pub const MAX_VARYINGS: usize = 48;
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
}

impl VertexAttributes {
    /// Positions with GL's current colour and normal.
    pub fn from_positions(positions: Vec<[f32; 4]>) -> Self {
        VertexAttributes {
            positions,
            colors: Attribute::Constant([1.0; 4]),
            normals: Attribute::Constant([0.0, 0.0, 1.0]),
            texcoords: Vec::new(),
        }
    }

    /// Number of vertices: the shortest per-vertex array.
    pub fn len(&self) -> usize {
        let mut n = self.positions.len();
        for len in [self.colors.len(), self.normals.len()].into_iter().flatten() {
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

/// GL's fixed-function vertex stage: modelview, projection, lighting and user clip planes.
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
        let units = self.texture_units.len().min(crate::texturing::MAX_TEXTURE_UNITS);
        VaryingLayout {
            count: if units > 0 {
                crate::texturing::TEXCOORD_VARYINGS + 4 * units
            } else if two_sided {
                8
            } else {
                4
            },
            color_components: 4,
            back_colors: two_sided.then_some(4),
            clip_distances: self.clip_planes.len().min(MAX_CLIP_PLANES),
        }
    }

    fn shade(&self, attributes: &VertexAttributes, index: usize, out: &mut ShadedVertex) {
        let object = Vec4::from_array(attributes.positions[index]);
        let eye = self.eye_from_object * object;
        out.clip = (self.clip_from_eye * eye).to_array();
        let color = attributes.colors.get(index);
        if self.lighting.enabled {
            let normal = Vec3::from_array(attributes.normals.get(index));
            let eye_normal = normal_matrix(self.eye_from_object) * normal;
            let lit = light_vertex(&self.lighting, eye, eye_normal, color);
            out.varyings[0..4].copy_from_slice(&lit.front);
            if self.lighting.two_sided {
                out.varyings[4..8].copy_from_slice(&lit.back);
            }
        } else {
            // GL clamps the current colour to [0, 1] (2.14.6 with lighting off).
            for (o, c) in out.varyings[0..4].iter_mut().zip(color) {
                *o = c.clamp(0.0, 1.0);
            }
        }
        for (distance, plane) in out.clip_distances.iter_mut().zip(&self.clip_planes) {
            *distance = Vec4::from_array(*plane).dot(eye);
        }
        if !self.texture_units.is_empty() {
            self.texture_coordinates(attributes, index, object, eye, out);
        }
    }
}

impl FixedFunction {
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
