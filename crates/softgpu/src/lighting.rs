//! GL's per-vertex lighting (2.14.1): ambient, diffuse and specular terms of up to eight lights,
//! local or infinite lights and viewer, attenuation, spot lights, colour material and two-sided
//! lighting.

use glam::{Vec3, Vec4};

/// One light source (glLight), in eye coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct Light {
    /// GL_LIGHTi enable.
    pub enabled: bool,
    /// GL_AMBIENT, default (0, 0, 0, 1).
    pub ambient: [f32; 4],
    /// GL_DIFFUSE, default (0, 0, 0, 1) (light 0 in GL defaults to white; set it explicitly).
    pub diffuse: [f32; 4],
    /// GL_SPECULAR, default (0, 0, 0, 1).
    pub specular: [f32; 4],
    /// GL_POSITION in eye coordinates; w = 0 is a directional (infinite) light.
    pub position: [f32; 4],
    /// GL_SPOT_DIRECTION in eye coordinates.
    pub spot_direction: [f32; 3],
    /// GL_SPOT_EXPONENT, 0..=128.
    pub spot_exponent: f32,
    /// GL_SPOT_CUTOFF in degrees: 0..=90, or 180 for no spot.
    pub spot_cutoff: f32,
    /// GL_CONSTANT_ATTENUATION.
    pub constant_attenuation: f32,
    /// GL_LINEAR_ATTENUATION.
    pub linear_attenuation: f32,
    /// GL_QUADRATIC_ATTENUATION.
    pub quadratic_attenuation: f32,
}

impl Default for Light {
    fn default() -> Self {
        Light {
            enabled: false,
            ambient: [0.0, 0.0, 0.0, 1.0],
            diffuse: [0.0, 0.0, 0.0, 1.0],
            specular: [0.0, 0.0, 0.0, 1.0],
            position: [0.0, 0.0, 1.0, 0.0],
            spot_direction: [0.0, 0.0, -1.0],
            spot_exponent: 0.0,
            spot_cutoff: 180.0,
            constant_attenuation: 1.0,
            linear_attenuation: 0.0,
            quadratic_attenuation: 0.0,
        }
    }
}

/// Material of one face (glMaterial).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct Material {
    /// GL_AMBIENT, default (0.2, 0.2, 0.2, 1).
    pub ambient: [f32; 4],
    /// GL_DIFFUSE, default (0.8, 0.8, 0.8, 1); its alpha is the lit alpha.
    pub diffuse: [f32; 4],
    /// GL_SPECULAR, default (0, 0, 0, 1).
    pub specular: [f32; 4],
    /// GL_EMISSION, default (0, 0, 0, 1).
    pub emission: [f32; 4],
    /// GL_SHININESS, 0..=128.
    pub shininess: f32,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            ambient: [0.2, 0.2, 0.2, 1.0],
            diffuse: [0.8, 0.8, 0.8, 1.0],
            specular: [0.0, 0.0, 0.0, 1.0],
            emission: [0.0, 0.0, 0.0, 1.0],
            shininess: 0.0,
        }
    }
}

/// Which faces glColorMaterial affects.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Face {
    /// The front material.
    Front,
    /// The back material.
    Back,
    /// Both materials.
    #[default]
    FrontAndBack,
}

/// Which material property tracks the vertex colour (glColorMaterial's mode).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum ColorMaterialMode {
    /// GL_AMBIENT.
    Ambient,
    /// GL_DIFFUSE.
    Diffuse,
    /// GL_SPECULAR.
    Specular,
    /// GL_EMISSION.
    Emission,
    /// GL_AMBIENT_AND_DIFFUSE (GL's default mode).
    #[default]
    AmbientAndDiffuse,
}

/// GL_COLOR_MATERIAL: the vertex colour replaces a material property.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct ColorMaterial {
    /// The faces affected.
    pub face: Face,
    /// The property replaced.
    pub mode: ColorMaterialMode,
}

/// Everything GL lighting reads.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct LightingState {
    /// GL_LIGHTING.
    pub enabled: bool,
    /// The lights, at most 8 (GL_MAX_LIGHTS); disabled ones contribute nothing.
    pub lights: Vec<Light>,
    /// GL_LIGHT_MODEL_AMBIENT, default (0.2, 0.2, 0.2, 1).
    pub model_ambient: [f32; 4],
    /// GL_LIGHT_MODEL_LOCAL_VIEWER: the viewer at the eye origin rather than at (0, 0, ∞).
    pub local_viewer: bool,
    /// GL_LIGHT_MODEL_TWO_SIDE: back faces lit with the back material and the negated normal.
    pub two_sided: bool,
    /// GL_NORMALIZE: normalize eye-space normals before lighting.
    pub normalize: bool,
    /// The front material.
    pub front: Material,
    /// The back material.
    pub back: Material,
    /// GL_COLOR_MATERIAL, if enabled.
    pub color_material: Option<ColorMaterial>,
}

impl Default for LightingState {
    fn default() -> Self {
        LightingState {
            enabled: false,
            lights: Vec::new(),
            model_ambient: [0.2, 0.2, 0.2, 1.0],
            local_viewer: false,
            two_sided: false,
            normalize: false,
            front: Material::default(),
            back: Material::default(),
            color_material: None,
        }
    }
}

/// The lit colours of one vertex, each clamped to [0, 1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LitColors {
    /// Colour for front-facing polygons.
    pub front: [f32; 4],
    /// Colour for back-facing polygons (meaningful when two-sided lighting is on).
    pub back: [f32; 4],
}

/// Lights one vertex: `eye` is its eye-space position, `normal` its eye-space normal (normalized
/// here if `state.normalize`), `color` the vertex's current colour (used by colour material).
pub fn light_vertex(state: &LightingState, eye: Vec4, normal: Vec3, color: [f32; 4]) -> LitColors {
    let _ = (state, eye, normal, color);
    todo!("GL 2.1 section 2.14.1 lighting")
}
