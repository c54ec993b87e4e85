//! The slide projector (Segal et al. 1992): EYE_LINEAR texgen into the projector's light space, the per-fragment projective divide, a q gate against back-projection, a spot light and an optional shadow map.
//!
//! A projector at `position` looking at `target` maps a world point P to the slide coordinates
//! (s, t, r, q) = B · C_light · V_light · P, where V_light is the projector's view, C_light its
//! perspective and B the bias ½x + ½ that takes [−1, 1] to [0, 1]
//! ([`Projector::texture_from_world`]). The texture unit's projective divide gives (s/q, t/q) on
//! the slide and r/q, the point's window depth in the projector, for a shadow-map comparison.
//!
//! **Texgen in eye space.** GL evaluates EYE_LINEAR planes on the eye-space vertex and stores a
//! plane p given under modelview M as p·M⁻¹ (2.11.4). Given under the camera's view V_cam, the
//! rows of B·C·V_light become the stored planes rows(B·C·V_light·V_cam⁻¹)
//! ([`Projector::eye_planes`]); the object's own model matrix cancels, so every object is lit the
//! same way. [`ProjectorCoords::TextureMatrix`] is the other GL form: identity EYE_LINEAR planes
//! (s, t, r, q) = P_eye and the whole product in the texture matrix. Both give the same
//! coordinates.
//!
//! **No back-projection.** Points behind the projector have q < 0; the divide maps them into the
//! slide again, mirrored. A clip plane would cut the geometry itself, so the projected light is
//! gated per fragment instead, with a second texture unit (GL 1.3 mechanisms only): EYE_LINEAR
//! texgen s = (q − near)/(far − near) (the projector's own distance along its axis, a linear form,
//! so exact per fragment after perspective-correct interpolation), t = r = 0, q = 1, on a one-texel
//! white 1D texture sampled NEAREST with CLAMP_TO_BORDER and a black border
//! ([`gate_texture`], [`gate_sampler`]): s < 0 and s ≥ 1 read the border, so the gate MODULATEs
//! the projector's light to zero behind its near plane (q < near, which includes q ≤ 0) and beyond
//! its far plane, and passes it unchanged in between. The slide's own CLAMP_TO_BORDER black
//! border cuts the four side planes of the frustum.
//!
//! **Passes.** The projector is a light, so its contribution is added: a base pass lights the
//! scene without it, then the projector pass draws the same geometry at depth EQUAL with additive
//! blending, lit only by the projector's spot light ([`Projector::spot_light`], its cone just wider
//! than the frustum), MODULATEd by the slide (unit [`SLIDE_UNIT`]), the gate
//! ([`GATE_UNIT`]) and, for shadows, the comparison of r/q with a depth map rendered from the
//! projector ([`SHADOW_UNIT`], [`shadow_sampler`], [`Projector::depth_pass_program`]). The shadow
//! map here is the minimal form (one depth pass, slope-scaled polygon offset, 2×2 PCF in the
//! sampler), made of the pieces of [`crate::shadow_map`] with the projector as the light's view
//! ([`Projector::light_view`]).

use glam::{DMat4, Mat4, Vec3, Vec4};
use softgpu::{
    BlendComponent, BlendState, CompareFunction, CullMode, DepthState, FixedFunction, Light, LightingState, MagFilter,
    Material, MinFilter, RenderState, SamplerState, TexCoordUnit, TexGen, Texture, TextureError, TextureFormat,
    TextureTarget, WrapMode,
};

use crate::shadow_map::{self, LightView, ShadowBias, ShadowFilter, TEXTURE_FROM_CLIP};

/// A `size`² depth texture for the projector's shadow map (filled by an offscreen depth pass):
/// [`shadow_map::depth_map_texture`].
pub use crate::shadow_map::depth_map_texture as shadow_map_texture;

/// Texture unit of the slide in the projector pass.
pub const SLIDE_UNIT: usize = 0;
/// Texture unit of the q gate (no back-projection).
pub const GATE_UNIT: usize = 1;
/// Texture unit of the projector's shadow map, when there is one.
pub const SHADOW_UNIT: usize = 2;

/// How the projector's coordinates are generated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ProjectorCoords {
    /// EYE_LINEAR planes = rows of B·C_light·V_light·V_cam⁻¹; identity texture matrix.
    #[default]
    TexgenPlanes,
    /// EYE_LINEAR planes = identity (the eye position), texture matrix = B·C_light·V_light·V_cam⁻¹.
    TextureMatrix,
}

/// A slide projector: a perspective light with a frustum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projector {
    /// Centre of projection, world space.
    pub position: Vec3,
    /// A point on the projector's axis, world space.
    pub target: Vec3,
    /// Up direction of the slide, world space.
    pub up: Vec3,
    /// Vertical field of view in degrees.
    pub fov_y_degrees: f32,
    /// Slide width / height.
    pub aspect: f32,
    /// Near plane distance (> 0): nothing closer is lit.
    pub near: f32,
    /// Far plane distance: nothing farther is lit.
    pub far: f32,
}

/// A projector that cannot form a frustum.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ProjectorError {
    /// The field of view is not in (0°, 180°).
    #[error("projector: field of view {0}° is not in (0, 180)")]
    FieldOfView(f32),
    /// The aspect ratio is not positive and finite.
    #[error("projector: aspect ratio {0} is not positive")]
    Aspect(f32),
    /// The depth range is not 0 < near < far (finite).
    #[error("projector: depth range near {near}, far {far} is not 0 < near < far")]
    DepthRange {
        /// The near distance given.
        near: f32,
        /// The far distance given.
        far: f32,
    },
    /// Position, target and up do not define a view (target at the position, or up along the axis).
    #[error("projector: position {position:?}, target {target:?} and up {up:?} define no view")]
    View {
        /// The position given.
        position: [f32; 3],
        /// The target given.
        target: [f32; 3],
        /// The up direction given.
        up: [f32; 3],
    },
}

/// B: the bias and scale taking clip-space [−1, 1] (after the divide) to [0, 1] in s, t and r.
/// [`TEXTURE_FROM_CLIP`] in f64 (its entries are exact in both).
pub fn bias_matrix() -> DMat4 {
    TEXTURE_FROM_CLIP.as_dmat4()
}

fn to_f64(m: Mat4) -> DMat4 {
    m.as_dmat4()
}

impl Projector {
    /// Checks that the projector forms a frustum; the other methods assume it does.
    pub fn validate(&self) -> Result<(), ProjectorError> {
        if !(self.fov_y_degrees > 0.0 && self.fov_y_degrees < 180.0) {
            return Err(ProjectorError::FieldOfView(self.fov_y_degrees));
        }
        if !(self.aspect > 0.0 && self.aspect.is_finite()) {
            return Err(ProjectorError::Aspect(self.aspect));
        }
        if !(self.near > 0.0 && self.far > self.near && self.far.is_finite()) {
            return Err(ProjectorError::DepthRange { near: self.near, far: self.far });
        }
        let axis = self.target - self.position;
        if !axis.is_finite()
            || !self.up.is_finite()
            || axis.cross(self.up).length_squared() <= 1e-12 * axis.length_squared()
        {
            return Err(ProjectorError::View {
                position: self.position.to_array(),
                target: self.target.to_array(),
                up: self.up.to_array(),
            });
        }
        Ok(())
    }

    /// V_light: light (projector eye) space from world space.
    pub fn light_from_world(&self) -> Mat4 {
        Mat4::look_at_rh(self.position, self.target, self.up)
    }

    /// C_light: the projector's perspective (GL's, depth to [−1, 1]).
    pub fn clip_from_light(&self) -> Mat4 {
        Mat4::perspective_rh_gl(self.fov_y_degrees.to_radians(), self.aspect, self.near, self.far)
    }

    /// B·C_light·V_light in f64: world point → (s, t, r, q).
    pub fn texture_from_world(&self) -> DMat4 {
        let view = DMat4::look_at_rh(self.position.as_dvec3(), self.target.as_dvec3(), self.up.as_dvec3());
        let projection = DMat4::perspective_rh_gl(
            (self.fov_y_degrees as f64).to_radians(),
            self.aspect as f64,
            self.near as f64,
            self.far as f64,
        );
        bias_matrix() * projection * view
    }

    /// B·C_light·V_light·V_cam⁻¹: eye point → (s, t, r, q), for a camera `eye_from_world`.
    pub fn texture_from_eye(&self, eye_from_world: Mat4) -> Mat4 {
        (self.texture_from_world() * to_f64(eye_from_world).inverse()).as_mat4()
    }

    /// The four EYE_LINEAR planes as GL stores them when the rows of B·C_light·V_light are given
    /// with the camera's view `eye_from_world` as the modelview (each plane times V_cam⁻¹).
    pub fn eye_planes(&self, eye_from_world: Mat4) -> [[f32; 4]; 4] {
        let m = self.texture_from_eye(eye_from_world);
        std::array::from_fn(|i| m.row(i).to_array())
    }

    /// The projector's texture coordinates for a camera `eye_from_world`, in either GL form.
    pub fn texgen(&self, eye_from_world: Mat4, coords: ProjectorCoords) -> TexCoordUnit {
        match coords {
            ProjectorCoords::TexgenPlanes => {
                let p = self.eye_planes(eye_from_world);
                TexCoordUnit { texgen: p.map(|plane| Some(TexGen::EyeLinear(plane))), matrix: Mat4::IDENTITY }
            }
            ProjectorCoords::TextureMatrix => {
                let identity: [[f32; 4]; 4] = std::array::from_fn(|i| Mat4::IDENTITY.row(i).to_array());
                TexCoordUnit {
                    texgen: identity.map(|plane| Some(TexGen::EyeLinear(plane))),
                    matrix: self.texture_from_eye(eye_from_world),
                }
            }
        }
    }

    /// The gate's coordinates: s = (q − near)/(far − near) as an EYE_LINEAR plane, t = r = 0, q = 1.
    pub fn gate_texgen(&self, eye_from_world: Mat4) -> TexCoordUnit {
        let q = Vec4::from_array(self.eye_planes(eye_from_world)[3]);
        let s = (q - Vec4::new(0.0, 0.0, 0.0, self.near)) / (self.far - self.near);
        TexCoordUnit {
            texgen: [
                Some(TexGen::EyeLinear(s.to_array())),
                Some(TexGen::EyeLinear([0.0; 4])),
                Some(TexGen::EyeLinear([0.0; 4])),
                Some(TexGen::EyeLinear([0.0, 0.0, 0.0, 1.0])),
            ],
            matrix: Mat4::IDENTITY,
        }
    }

    /// Half the angle across the frustum's diagonal, in degrees: the smallest spot cutoff that
    /// lights the whole slide.
    pub fn half_diagonal_degrees(&self) -> f32 {
        let t = (self.fov_y_degrees.to_radians() * 0.5).tan();
        (t * (1.0 + self.aspect * self.aspect).sqrt()).atan().to_degrees()
    }

    /// The projector's lamp as a GL spot light in the camera's eye space: at the projector, along
    /// its axis, cutoff `margin_degrees` wider than [`Self::half_diagonal_degrees`] (at most 90°),
    /// with `exponent` for the fall-off towards the edges.
    pub fn spot_light(&self, eye_from_world: Mat4, color: [f32; 4], margin_degrees: f32, exponent: f32) -> Light {
        let position = eye_from_world * self.position.extend(1.0);
        let axis = (self.target - self.position).normalize_or(Vec3::NEG_Z);
        let direction = eye_from_world.transform_vector3(axis);
        Light {
            enabled: true,
            diffuse: color,
            specular: color,
            position: position.to_array(),
            spot_direction: direction.to_array(),
            spot_exponent: exponent.clamp(0.0, 128.0),
            spot_cutoff: (self.half_diagonal_degrees() + margin_degrees).min(90.0),
            ..Default::default()
        }
    }

    /// The projector pass's vertex stage for an object: lit by `light` alone (no ambient, no
    /// emission, so only the projector's light is added), the slide and gate coordinates on units
    /// [`SLIDE_UNIT`] and [`GATE_UNIT`], and with `shadow` the same (s, t, r, q) on
    /// [`SHADOW_UNIT`].
    #[allow(clippy::too_many_arguments)]
    pub fn pass_program(
        &self,
        eye_from_world: Mat4,
        world_from_object: Mat4,
        clip_from_eye: Mat4,
        light: Light,
        diffuse: [f32; 4],
        specular: [f32; 4],
        shininess: f32,
        shadow: bool,
    ) -> FixedFunction {
        let material =
            Material { ambient: [0.0, 0.0, 0.0, 1.0], diffuse, specular, emission: [0.0, 0.0, 0.0, 1.0], shininess };
        let lighting = LightingState {
            enabled: true,
            lights: vec![light],
            model_ambient: [0.0, 0.0, 0.0, 1.0],
            normalize: true,
            front: material,
            back: material,
            ..Default::default()
        };
        let coords = self.texgen(eye_from_world, ProjectorCoords::TexgenPlanes);
        let mut texture_units = vec![coords.clone(), self.gate_texgen(eye_from_world)];
        if shadow {
            texture_units.push(coords);
        }
        FixedFunction {
            eye_from_object: eye_from_world * world_from_object,
            clip_from_eye,
            lighting,
            texture_units,
            ..Default::default()
        }
    }

    /// The projector as a shadow-map light: its view and perspective.
    pub fn light_view(&self) -> LightView {
        LightView { light_from_world: self.light_from_world(), clip_from_light: self.clip_from_light() }
    }

    /// The depth pass's vertex stage: the object seen by the projector
    /// ([`shadow_map::depth_pass_program`] of [`Self::light_view`]).
    pub fn depth_pass_program(&self, world_from_object: Mat4) -> FixedFunction {
        shadow_map::depth_pass_program(&self.light_view(), world_from_object)
    }
}

/// The projector pass's state: depth EQUAL without writes over the base pass, back faces culled,
/// the contribution added (ONE, ONE).
pub fn pass_state() -> RenderState {
    RenderState {
        depth: DepthState { test_enabled: true, compare: CompareFunction::Equal, write_enabled: false },
        cull: CullMode::Back,
        blend: BlendState::uniform(BlendComponent::ADDITIVE),
        ..Default::default()
    }
}

/// The depth pass's state: [`shadow_map::depth_pass_state`] with slope-scaled polygon offset
/// (`factor`, `units`) against self-shadowing.
pub fn depth_pass_state(factor: f32, units: f32) -> RenderState {
    shadow_map::depth_pass_state(&ShadowBias { slope: factor, units, ..ShadowBias::NONE })
}

/// The slide's sampler: CLAMP_TO_BORDER with a black border (nothing lit outside the frustum's
/// side planes), `mag` and `min` filters.
pub fn slide_sampler(mag: MagFilter, min: MinFilter) -> SamplerState {
    SamplerState {
        wrap_s: WrapMode::ClampToBorder,
        wrap_t: WrapMode::ClampToBorder,
        min_filter: min,
        mag_filter: mag,
        border_color: [0.0, 0.0, 0.0, 1.0],
        ..Default::default()
    }
}

/// The gate: a one-texel white 1D luminance texture.
pub fn gate_texture() -> Result<Texture, TextureError> {
    let mut gate = Texture::new(TextureTarget::D1, TextureFormat::Luminance8, 1, 1, 1)?;
    gate.upload(0, 0, &[[1.0; 4]])?;
    Ok(gate)
}

/// The gate's sampler: NEAREST, CLAMP_TO_BORDER, black border: 1 for s ∈ [0, 1), else 0.
pub fn gate_sampler() -> SamplerState {
    SamplerState {
        wrap_s: WrapMode::ClampToBorder,
        wrap_t: WrapMode::ClampToBorder,
        min_filter: MinFilter::Nearest,
        mag_filter: MagFilter::Nearest,
        border_color: [0.0; 4],
        ..Default::default()
    }
}

/// The shadow map's sampler: [`shadow_map::shadow_sampler`] (r/q ≤ stored depth is lit, 2×2 PCF
/// with LINEAR) clamped to the edge instead of a lit border: the slide's LINEAR filter still gives
/// light half a texel beyond the frustum's sides, and a lit border there would draw a line of light
/// wherever a shadow reaches the edge (66 pixels of projector-shadowed, up to 72/255).
pub fn shadow_sampler() -> SamplerState {
    shadow_map::clamped_to_edge(shadow_map::shadow_sampler(ShadowFilter::Linear, CompareFunction::LessEqual))
}
