//! The TOML scene format as serde types: what a file may say, with every key checked.
//!
//! Every table denies unknown keys, so a misspelt or unused parameter is an error with its
//! position. Values that later checks may reject (file names, references, sizes, transforms) are
//! kept [`Spanned`] so those errors can point at them too. The format is documented in
//! `docs/scene-format.md`.

use std::collections::BTreeMap;

use serde::Deserialize;
use softgpu::fog::FogState;
use softgpu::register_combiners::{CombinerPrecision, RegisterCombinerState};
use softgpu::{ClearCommand, EnvPrecision, RenderState, SamplerState, TexEnv, TexGen, TextureShader};
use toml::Spanned;

/// A whole scene file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Scene name (default: the file stem).
    pub name: Option<String>,
    /// What the scene shows.
    #[serde(default)]
    pub description: String,
    /// The render target.
    #[serde(default)]
    pub output: Output,
    /// The camera.
    #[serde(default)]
    pub camera: Camera,
    /// Lights, at most 8.
    #[serde(default)]
    pub lights: Vec<Spanned<LightDef>>,
    /// Textures by name.
    #[serde(default)]
    pub textures: BTreeMap<String, Spanned<TextureDef>>,
    /// Materials by name.
    #[serde(default)]
    pub materials: BTreeMap<String, Spanned<MaterialDef>>,
    /// The environment cube map.
    pub environment: Option<Spanned<EnvironmentDef>>,
    /// The objects.
    #[serde(default)]
    pub objects: Vec<Spanned<ObjectDef>>,
    /// Explicit passes; when present they replace the passes the materials' techniques make.
    #[serde(default)]
    pub passes: Vec<Spanned<PassDef>>,
    /// Slide projectors, each added after the lights.
    #[serde(default)]
    pub projectors: Vec<Spanned<ProjectorDef>>,
}

/// Colour formats of the output.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ColorFormatDef {
    /// 8-bit unsigned normalized RGBA.
    Rgba8,
    /// 32-bit float RGBA (write it as EXR).
    Rgba32f,
}

/// Depth formats of the output.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum DepthFormatDef {
    /// 24-bit fixed point.
    D24,
    /// 32-bit float.
    D32f,
    /// No depth buffer.
    None,
}

/// `[output]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    /// Width and height in pixels.
    pub size: Spanned<[u32; 2]>,
    /// Colour buffer format.
    pub color: ColorFormatDef,
    /// Depth buffer format.
    pub depth: DepthFormatDef,
    /// Stencil bits (0..=32; shadow volumes need at least 1).
    pub stencil: Spanned<u32>,
    /// The clear colour.
    pub background: [f32; 4],
}

impl Default for Output {
    fn default() -> Self {
        Output {
            size: Spanned::new(0..0, [640, 360]),
            color: ColorFormatDef::Rgba8,
            depth: DepthFormatDef::D24,
            stencil: Spanned::new(0..0, 8),
            background: [0.0, 0.0, 0.0, 1.0],
        }
    }
}

/// `[camera]`: a perspective camera looking from `position` at `target`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Camera {
    /// Eye position (world).
    pub position: Spanned<[f32; 3]>,
    /// Point looked at.
    pub target: Spanned<[f32; 3]>,
    /// Up direction.
    pub up: Spanned<[f32; 3]>,
    /// Vertical field of view in degrees (0 < fov_y < 180).
    pub fov_y: Spanned<f32>,
    /// Near plane distance (> 0).
    pub near: Spanned<f32>,
    /// Far plane distance (> near; `inf` puts it at infinity).
    pub far: Spanned<f32>,
    /// Animation: degrees per frame the camera orbits the target about `up`.
    pub orbit: Spanned<f32>,
}

impl Default for Camera {
    fn default() -> Self {
        let v = |v| Spanned::new(0..0, v);
        let f = |f| Spanned::new(0..0, f);
        Camera {
            position: v([0.0, 1.5, 5.0]),
            target: v([0.0, 0.0, 0.0]),
            up: v([0.0, 1.0, 0.0]),
            fov_y: f(45.0),
            near: f(0.1),
            far: f(100.0),
            orbit: f(0.0),
        }
    }
}

/// Kinds of light.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum LightKind {
    /// A point light at `position`.
    Point,
    /// A spot light at `position` shining along `direction`.
    Spot,
    /// A light at infinity shining along `direction`.
    Directional,
}

/// Shadow techniques of a light.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum ShadowDef {
    /// No shadows.
    #[default]
    None,
    /// Stencil shadow volumes (z-fail, infinite extrusion) of every object with `cast_shadows`.
    Volume,
    /// Shadow maps (Williams 1978): depth from the light each frame, compared in the sampler.
    Map,
}

/// `[[lights]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightDef {
    /// A name for passes to refer to.
    pub name: Option<String>,
    /// The kind.
    #[serde(rename = "type")]
    pub kind: LightKind,
    /// Position (point and spot lights).
    pub position: Option<Spanned<[f32; 3]>>,
    /// Direction the light travels (directional and spot lights).
    pub direction: Option<Spanned<[f32; 3]>>,
    /// Diffuse and specular colour.
    #[serde(default = "white3")]
    pub color: [f32; 3],
    /// Multiplies `color`.
    #[serde(default = "one")]
    pub intensity: f32,
    /// The light's ambient colour.
    #[serde(default)]
    pub ambient: [f32; 3],
    /// Constant, linear and quadratic attenuation (point and spot lights).
    pub attenuation: Option<Spanned<[f32; 3]>>,
    /// Spot cone half-angle in degrees, 0..=90 (spot lights).
    pub spot_cutoff: Option<Spanned<f32>>,
    /// Spot exponent, 0..=128 (spot lights).
    pub spot_exponent: Option<Spanned<f32>>,
    /// The shadow technique.
    pub shadow: Option<Spanned<ShadowDef>>,
    /// Options of `shadow = "map"`.
    pub shadow_map: Option<Spanned<ShadowMapDef>>,
    /// Options of `shadow = "volume"`.
    pub shadow_volume: Option<Spanned<ShadowVolumeDef>>,
}

/// `[lights.shadow_map]`: how a light's shadow map is made and read.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShadowMapDef {
    /// Side of the depth map in texels (1..=8192; a cube face for point lights).
    #[serde(default = "shadow_map_size")]
    pub size: Spanned<u32>,
    /// Bias against self-shadowing.
    #[serde(default)]
    pub bias: ShadowBiasDef,
    /// How the map is filtered around the lookup.
    #[serde(default = "default_spanned")]
    pub filter: Spanned<ShadowFilterDef>,
    /// How the comparison result is applied.
    #[serde(default = "default_spanned")]
    pub form: Spanned<ShadowFormDef>,
    /// Spot lights: the map's field of view in degrees (default twice `spot_cutoff`, at most 160).
    pub fov: Option<Spanned<f32>>,
    /// PCSS: the area light's width in world units.
    #[serde(default = "light_width")]
    pub light_size: Spanned<f32>,
}

fn shadow_map_size() -> Spanned<u32> {
    Spanned::new(0..0, 1024)
}
fn light_width() -> Spanned<f32> {
    Spanned::new(0..0, 0.5)
}

/// `bias = { ... }`: the three biases of the lecture.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ShadowBiasDef {
    /// Constant, in depth-map units [0, 1], subtracted from the lookup's r/q.
    pub constant: Spanned<f32>,
    /// Slope-scaled: glPolygonOffset factor of the light pass.
    pub slope: Spanned<f32>,
    /// glPolygonOffset units of the light pass.
    pub units: Spanned<f32>,
    /// Normal offset in object units: the lookup position moves along the normal.
    pub normal_offset: Spanned<f32>,
}

impl Default for ShadowBiasDef {
    fn default() -> Self {
        let f = |f| Spanned::new(0..0, f);
        ShadowBiasDef { constant: f(0.0), slope: f(1.5), units: f(4.0), normal_offset: f(0.0) }
    }
}

/// The filter of a shadow-map lookup.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum ShadowFilterDef {
    /// One texel's comparison (NEAREST).
    #[default]
    Nearest,
    /// GL_LINEAR with comparison: the four nearest comparisons weighted bilinearly.
    #[serde(rename = "hardware_2x2")]
    Hardware2x2,
    /// `{ pcf = N }`: N×N NEAREST comparisons averaged in a fragment program.
    Pcf(u32),
    /// Percentage-closer soft shadows (spot lights).
    Pcss,
}

/// How a shadow-map comparison is applied.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum ShadowFormDef {
    /// The test gates the light's contribution before it is added.
    #[default]
    Gated,
    /// Williams' form: the image so far times the matte (shadow removes the ambient light too).
    Williams,
    /// The lecture's second algorithm: the test sets stencil, the lit pass draws there.
    Stencil,
}

/// `[lights.shadow_volume]`: the stencil algorithm of the light's volumes.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ShadowVolumeDef {
    /// "zfail" (robust, the default) or "zpass".
    pub test: VolumeTestDef,
    /// "wrap", "saturate" or "parity".
    pub count: VolumeCountDef,
    /// "two_sided" or "two_passes".
    pub sides: VolumeSidesDef,
    /// ARB_depth_clamp in the volume passes.
    pub depth_clamp: bool,
}

impl Default for ShadowVolumeDef {
    fn default() -> Self {
        ShadowVolumeDef {
            test: VolumeTestDef::Zfail,
            count: VolumeCountDef::Wrap,
            sides: VolumeSidesDef::TwoSided,
            depth_clamp: true,
        }
    }
}

/// Which fragments of a volume count.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum VolumeTestDef {
    /// Where the depth test fails (Carmack's reverse).
    Zfail,
    /// Where the depth test passes (Heidmann).
    Zpass,
}

/// How the stencil counts.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum VolumeCountDef {
    /// INCR_WRAP / DECR_WRAP.
    Wrap,
    /// INCR / DECR.
    Saturate,
    /// INVERT: odd means shadow.
    Parity,
}

/// One two-sided pass or two culled passes.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum VolumeSidesDef {
    /// EXT_stencil_two_side.
    TwoSided,
    /// Front faces, then back faces.
    TwoPasses,
}

/// `[[projectors]]`: a slide projector (Segal et al.), its light added in a pass of its own.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProjectorDef {
    /// Centre of projection (world).
    pub position: Spanned<[f32; 3]>,
    /// A point on its axis.
    pub target: Spanned<[f32; 3]>,
    /// Up direction of the slide.
    #[serde(default = "up_y")]
    pub up: Spanned<[f32; 3]>,
    /// Vertical field of view in degrees (0 < fov < 180).
    pub fov: Spanned<f32>,
    /// Slide width / height (default: the image's).
    pub aspect: Option<Spanned<f32>>,
    /// Nothing nearer is lit.
    #[serde(default = "projector_near")]
    pub near: Spanned<f32>,
    /// Nothing farther is lit.
    #[serde(default = "projector_far")]
    pub far: Spanned<f32>,
    /// The slide: a texture's name (an image file or a procedural texture).
    pub texture: Spanned<String>,
    /// Multiplies the lamp's white.
    #[serde(default = "one_spanned")]
    pub intensity: Spanned<f32>,
    /// A shadow map from the projector (2×2 PCF).
    #[serde(default)]
    pub shadow: bool,
    /// Side of that shadow map in texels (1..=8192).
    #[serde(default = "projector_map_size")]
    pub shadow_size: Spanned<u32>,
}

fn up_y() -> Spanned<[f32; 3]> {
    Spanned::new(0..0, [0.0, 1.0, 0.0])
}
fn projector_near() -> Spanned<f32> {
    Spanned::new(0..0, 0.1)
}
fn projector_far() -> Spanned<f32> {
    Spanned::new(0..0, 100.0)
}
fn projector_map_size() -> Spanned<u32> {
    Spanned::new(0..0, 512)
}

fn white3() -> [f32; 3] {
    [1.0; 3]
}
fn white4() -> [f32; 4] {
    [1.0; 4]
}
fn one() -> f32 {
    1.0
}
fn yes() -> bool {
    true
}

/// `[textures.NAME]`: exactly one source (`file`, `checker`, `bricks`, `noise`, `bricks_height`)
/// plus how to store it.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TextureDef {
    /// An image file (PNG, JPEG, HDR, EXR), relative to the scene file.
    pub file: Option<Spanned<String>>,
    /// A checkerboard.
    pub checker: Option<Checker>,
    /// A brick wall.
    pub bricks: Option<Bricks>,
    /// A fractal noise height field.
    pub noise: Option<Noise>,
    /// A brick height field (1 on bricks, 0 in mortar).
    pub bricks_height: Option<Bricks>,
    /// Turn the (height field) source into a tangent-space normal map of this strength.
    pub normal_map: Option<Spanned<f32>>,
    /// The file's colours are sRGB-encoded (decoded before filtering).
    #[serde(default)]
    pub srgb: bool,
    /// Build the mipmap chain.
    #[serde(default = "yes")]
    pub mipmaps: bool,
}

/// `checker = { ... }`.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Checker {
    /// Side in texels.
    pub size: u32,
    /// Squares per side.
    pub squares: u32,
    /// The two colours.
    #[serde(default = "checker_colors")]
    pub colors: [[f32; 4]; 2],
}

fn checker_colors() -> [[f32; 4]; 2] {
    [[0.9, 0.9, 0.9, 1.0], [0.2, 0.2, 0.2, 1.0]]
}

/// `bricks = { ... }`.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bricks {
    /// Side in texels.
    pub size: u32,
    /// Brick rows.
    #[serde(default = "eight")]
    pub rows: u32,
    /// Bricks per row.
    #[serde(default = "four")]
    pub columns: u32,
    /// Mortar width as a fraction of a brick's height.
    #[serde(default = "mortar")]
    pub mortar: f32,
    /// Brick colour.
    #[serde(default = "brick_color")]
    pub color: [f32; 4],
    /// Mortar colour.
    #[serde(default = "mortar_color")]
    pub mortar_color: [f32; 4],
}

fn eight() -> u32 {
    8
}
fn four() -> u32 {
    4
}
fn mortar() -> f32 {
    0.1
}
fn brick_color() -> [f32; 4] {
    [0.62, 0.25, 0.16, 1.0]
}
fn mortar_color() -> [f32; 4] {
    [0.78, 0.76, 0.7, 1.0]
}

/// `noise = { ... }`.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Noise {
    /// Side in texels.
    pub size: u32,
    /// Octaves summed.
    #[serde(default = "four")]
    pub octaves: u32,
    /// Seed.
    #[serde(default)]
    pub seed: u64,
    /// Base frequency in cycles per texture.
    #[serde(default = "four_f")]
    pub frequency: f32,
}

fn four_f() -> f32 {
    4.0
}

/// `[environment]`: exactly one source.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentDef {
    /// Six face images in GL order +X, −X, +Y, −Y, +Z, −Z.
    pub faces: Option<Spanned<Vec<Spanned<String>>>>,
    /// One image holding the six faces as a horizontal (4×3) or vertical (3×4) cross.
    pub cross: Option<Spanned<String>>,
    /// An equirectangular (latitude–longitude) image, typically HDR.
    pub equirect: Option<Spanned<String>>,
    /// Rendered in the scene: the objects seen from `position` into a cube of `size`².
    pub dynamic: Option<DynamicEnvironment>,
    /// Face size of the cube made from `equirect`.
    #[serde(default = "face_size")]
    pub face_size: u32,
    /// Draw the environment behind the objects.
    #[serde(default = "yes")]
    pub background: bool,
    /// The images' colours are sRGB-encoded.
    #[serde(default)]
    pub srgb: bool,
    /// Scale of the environment's colours (HDR images: before tone mapping).
    #[serde(default = "one")]
    pub exposure: f32,
    /// Tone map float images with Reinhard's c / (1 + c) (default true for float images).
    pub tone_map: Option<bool>,
}

fn face_size() -> u32 {
    256
}

/// `dynamic = { ... }`.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicEnvironment {
    /// The cube's centre (world).
    pub position: [f32; 3],
    /// Face size in pixels.
    #[serde(default = "dynamic_size")]
    pub size: u32,
}

fn dynamic_size() -> u32 {
    128
}

/// A texture as a material uses it.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TextureUse {
    /// The texture's name.
    pub name: Spanned<String>,
    /// How it is sampled (default: trilinear, repeat).
    pub sampler: Option<SamplerState>,
}

/// `[materials.NAME]`: exactly one technique key with its parameters.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum MaterialDef {
    /// The interpolated colour, optionally MODULATEd by a texture; no lighting.
    Unlit(Unlit),
    /// GL per-vertex lighting (2.14.1) with the scene's lights, optionally textured.
    Lit(Lit),
    /// A lit base blended with the environment cube map read along the reflection vector
    /// (REFLECTION_MAP texture generation).
    Reflect(Reflect),
    /// Tangent-space bump mapping per fragment (the lecture's fast algorithm): L and H moved to
    /// tangent space per vertex, renormalized per fragment, lit with a normal map.
    Bump(Bump),
    /// Blinn–Phong of the smooth surface, evaluated per vertex (Gouraud) or per fragment.
    BlinnPhong(BlinnPhong),
    /// Embossing a height field (multipass: L_z, plus and minus the height shifted toward the light,
    /// times the base colour).
    Emboss(Emboss),
    /// Bump mapping from a derivative map (HILO pairs of the height's slopes) per fragment.
    DerivativeMap(DerivativeMapDef),
    /// Bump mapping from a normal-index map: 16-bit indices into a table of normals (dependent read),
    /// DOT3 with the per-vertex light vector.
    NormalIndex(NormalIndex),
    /// Reflective bump mapping: the normal map's normal in world space, R = 2N(N·E) − E, the
    /// environment cube at R.
    ReflectiveBump(ReflectiveBump),
    /// Shade-first (Catmull): a torus tessellated uniformly or adaptively, shaded in its (u, v)
    /// domain into a texture by an offscreen pass, then that texture warped onto it.
    ShadeFirst(ShadeFirstDef),
}

/// How `shade_first` tessellates the surface.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum TessellationDef {
    /// A 2^levels[0] × 2^levels[1] grid.
    Uniform,
    /// Cells split until their lines are at most `max_edge_pixels` on screen.
    #[default]
    Adaptive,
}

/// `shade_first = { ... }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShadeFirstDef {
    /// The shaded texture's width and height in texels (1..=4096 each).
    #[serde(default = "shade_first_texture_size")]
    pub texture_size: Spanned<[u32; 2]>,
    /// Uniform or adaptive.
    #[serde(default = "default_spanned")]
    pub tessellation: Spanned<TessellationDef>,
    /// Adaptive: a cell line longer than this on screen splits the cell (pixels, > 0).
    #[serde(default = "shade_first_edge")]
    pub max_edge_pixels: Spanned<f32>,
    /// Uniform: the grid's levels in u and v; adaptive: the finest levels.
    #[serde(default = "shade_first_levels")]
    pub levels: Spanned<[u32; 2]>,
    /// Adaptive: the levels every cell reaches before measuring.
    #[serde(default = "shade_first_min_levels")]
    pub min_levels: Spanned<[u32; 2]>,
    /// Shade per pixel in image space instead (the reference shade-first is compared with).
    #[serde(default)]
    pub image_space: bool,
    /// The two albedos of the smooth (u, v) pattern.
    #[serde(default = "shade_first_albedo")]
    pub albedo: [[f32; 3]; 2],
    /// Cycles of the pattern over u and v.
    #[serde(default = "shade_first_pattern")]
    pub pattern: [f32; 2],
    /// Ambient light as a fraction of the albedo.
    #[serde(default = "shade_first_ambient")]
    pub ambient: f32,
    /// Specular reflectance.
    #[serde(default = "shade_first_specular")]
    pub specular: f32,
    /// Blinn–Phong exponent.
    #[serde(default = "shade_first_shininess")]
    pub shininess: Spanned<f32>,
}

fn shade_first_texture_size() -> Spanned<[u32; 2]> {
    Spanned::new(0..0, [1024, 256])
}
fn shade_first_edge() -> Spanned<f32> {
    Spanned::new(0..0, 8.0)
}
fn shade_first_levels() -> Spanned<[u32; 2]> {
    Spanned::new(0..0, [10, 9])
}
fn shade_first_min_levels() -> Spanned<[u32; 2]> {
    Spanned::new(0..0, [3, 2])
}
fn shade_first_albedo() -> [[f32; 3]; 2] {
    [[0.85, 0.3, 0.12], [0.15, 0.45, 0.55]]
}
fn shade_first_pattern() -> [f32; 2] {
    [12.0, 4.0]
}
fn shade_first_ambient() -> f32 {
    0.12
}
fn shade_first_specular() -> f32 {
    0.6
}
fn shade_first_shininess() -> Spanned<f32> {
    Spanned::new(0..0, 40.0)
}

/// The space a bump material lights in (the "Shading space" slide).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum SpaceDef {
    /// L and H moved to tangent space per vertex (the lecture's fast algorithm).
    #[default]
    Tangent,
    /// The light moved to eye space per frame, the frame per vertex, the normal per fragment.
    Eye,
    /// The frame moved to world space per vertex, the normal per fragment.
    World,
}

/// Where `blinn_phong` evaluates its equation.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum FrequencyDef {
    /// At the vertices, interpolated (Gouraud).
    PerVertex,
    /// At every fragment (Phong).
    #[default]
    PerFragment,
}

/// `blinn_phong = { ... }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlinnPhong {
    /// Diffuse colour.
    #[serde(default = "bump_albedo")]
    pub albedo: [f32; 3],
    /// Ambient term as a fraction of the albedo.
    #[serde(default = "bump_ambient")]
    pub ambient: f32,
    /// Specular colour.
    #[serde(default = "bump_specular")]
    pub specular: [f32; 3],
    /// Specular exponent.
    #[serde(default = "bump_shininess")]
    pub shininess: Spanned<f32>,
    /// Per vertex or per fragment.
    #[serde(default)]
    pub frequency: FrequencyDef,
}

/// `emboss = { ... }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Emboss {
    /// The height field (red channel, 0..1).
    pub height: TextureUse,
    /// Height of h = 1 in texture widths.
    #[serde(default = "emboss_strength")]
    pub strength: Spanned<f32>,
    /// The base colour's texture (default: `color` alone).
    pub texture: Option<TextureUse>,
    /// The base colour.
    #[serde(default = "white3")]
    pub color: [f32; 3],
}

fn emboss_strength() -> Spanned<f32> {
    Spanned::new(0..0, 0.02)
}

/// `derivative_map = { ... }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DerivativeMapDef {
    /// The height field (red channel, 0..1) whose slopes the map stores.
    pub height: TextureUse,
    /// Object-space height of h = 1 (slopes corrected by the parametrization's stretch).
    #[serde(default = "bump_height")]
    pub bump_height: Spanned<f32>,
    /// Diffuse colour.
    #[serde(default = "bump_albedo")]
    pub albedo: [f32; 3],
    /// Ambient term as a fraction of the albedo.
    #[serde(default = "bump_ambient")]
    pub ambient: f32,
    /// Specular colour.
    #[serde(default = "bump_specular")]
    pub specular: [f32; 3],
    /// Specular exponent.
    #[serde(default = "bump_shininess")]
    pub shininess: Spanned<f32>,
}

fn bump_height() -> Spanned<f32> {
    Spanned::new(0..0, 0.02)
}

/// `normal_index = { ... }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormalIndex {
    /// The height field (red channel, 0..1) whose normals are indexed.
    pub height: TextureUse,
    /// Height of h = 1 in texture widths.
    #[serde(default = "emboss_strength")]
    pub strength: Spanned<f32>,
    /// The base colour's texture (default: `color` alone).
    pub texture: Option<TextureUse>,
    /// The base colour.
    #[serde(default = "white3")]
    pub color: [f32; 3],
}

/// How `reflective_bump` is done.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum ReflectiveBumpForm {
    /// A fragment program: the interpolated frame moves the normal to world space (any mesh).
    #[default]
    Program,
    /// The dependent read (TextureShader::ReflectCube) about a normal map moved to world space
    /// once: planes only (a constant frame).
    TextureShader,
}

/// `reflective_bump = { ... }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReflectiveBump {
    /// The tangent-space normal map (RGB = 0.5·n + 0.5).
    pub normal_map: TextureUse,
    /// Program or texture shader.
    #[serde(default = "default_spanned")]
    pub form: Spanned<ReflectiveBumpForm>,
}

/// How a bump material renormalizes the interpolated L and H.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum NormalizeDef {
    /// A normalization cube map (32² RGBA8 faces).
    CubeMap,
    /// One Newton–Raphson reciprocal-square-root step.
    NewtonRaphson,
    /// Exact.
    #[default]
    Exact,
}

/// `bump = { ... }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bump {
    /// The tangent-space normal map (RGB = 0.5·n + 0.5, OpenGL +Y), e.g. a height field's
    /// `normal_map`.
    pub normal_map: TextureUse,
    /// Diffuse colour.
    #[serde(default = "bump_albedo")]
    pub albedo: [f32; 3],
    /// Ambient term as a fraction of the albedo.
    #[serde(default = "bump_ambient")]
    pub ambient: f32,
    /// Specular colour.
    #[serde(default = "bump_specular")]
    pub specular: [f32; 3],
    /// Specular exponent.
    #[serde(default = "bump_shininess")]
    pub shininess: Spanned<f32>,
    /// How L and H are renormalized per fragment.
    #[serde(default)]
    pub normalize: NormalizeDef,
    /// A local viewer (E = −P/|P|) rather than one at infinity.
    #[serde(default = "yes")]
    pub local_viewer: bool,
    /// The shading space: "tangent", "eye" or "world" (eye and world use a local viewer).
    #[serde(default = "default_spanned")]
    pub space: Spanned<SpaceDef>,
}

fn default_spanned<T: Default>() -> Spanned<T> {
    Spanned::new(0..0, T::default())
}

fn bump_albedo() -> [f32; 3] {
    [0.8, 0.8, 0.8]
}
fn bump_ambient() -> f32 {
    0.1
}
fn bump_specular() -> [f32; 3] {
    [0.3, 0.3, 0.3]
}
fn bump_shininess() -> Spanned<f32> {
    Spanned::new(0..0, 16.0)
}

/// `unlit = { ... }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Unlit {
    /// The colour.
    #[serde(default = "white4")]
    pub color: [f32; 4],
    /// A texture, MODULATEd.
    pub texture: Option<TextureUse>,
}

/// `lit = { ... }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lit {
    /// GL_AMBIENT.
    #[serde(default = "gl_ambient")]
    pub ambient: [f32; 4],
    /// GL_DIFFUSE.
    #[serde(default = "gl_diffuse")]
    pub diffuse: [f32; 4],
    /// GL_SPECULAR.
    #[serde(default = "gl_specular")]
    pub specular: [f32; 4],
    /// GL_EMISSION.
    #[serde(default = "gl_specular")]
    pub emission: [f32; 4],
    /// GL_SHININESS, 0..=128.
    pub shininess: Option<Spanned<f32>>,
    /// A texture, MODULATEd; the specular term is added after it (separate specular colour).
    pub texture: Option<TextureUse>,
    /// Light back faces with the negated normal (two-sided lighting; no culling).
    #[serde(default)]
    pub two_sided: bool,
}

fn gl_ambient() -> [f32; 4] {
    [0.2, 0.2, 0.2, 1.0]
}
fn gl_diffuse() -> [f32; 4] {
    [0.8, 0.8, 0.8, 1.0]
}
fn gl_specular() -> [f32; 4] {
    [0.0, 0.0, 0.0, 1.0]
}

/// `reflect = { ... }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reflect {
    /// The lit base colour (diffuse).
    #[serde(default = "gl_diffuse")]
    pub base: [f32; 4],
    /// Fraction of the environment in the result, 0..=1.
    #[serde(default = "one_spanned")]
    pub reflectivity: Spanned<f32>,
}

fn one_spanned() -> Spanned<f32> {
    Spanned::new(0..0, 1.0)
}

/// How open edges of a shadow-casting mesh are treated.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum OpenEdgesDef {
    /// A caster must be closed.
    #[default]
    Error,
    /// Open edges always count as silhouette edges (the fallback for open meshes).
    Silhouette,
}

/// `[[objects]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectDef {
    /// Name (passes and errors refer to it).
    pub name: Option<String>,
    /// The geometry: one key naming a procedural mesh or a model file.
    pub mesh: MeshDef,
    /// The material's name (default: a white `lit` material, or a model's own base colour).
    pub material: Option<Spanned<String>>,
    /// Translation.
    pub translate: Option<Spanned<[f32; 3]>>,
    /// Rotation in degrees about x, then y, then z.
    pub rotate: Option<Spanned<[f32; 3]>>,
    /// Scale: one number or three.
    pub scale: Option<Spanned<ScaleDef>>,
    /// Animation: degrees per frame added to `rotate`.
    pub spin: Option<Spanned<[f32; 3]>>,
    /// Casts stencil shadow volumes for lights with `shadow = "volume"`.
    #[serde(default = "yes")]
    pub cast_shadows: bool,
    /// Open edges of a shadow-casting mesh.
    #[serde(default)]
    pub open_edges: OpenEdgesDef,
}

/// A uniform or per-axis scale.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(untagged)]
pub enum ScaleDef {
    /// The same on every axis.
    Uniform(f32),
    /// Per axis.
    Axes([f32; 3]),
}

/// `mesh = { KIND = { ... } }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum MeshDef {
    /// A plane at y = 0 facing +y.
    Plane(PlaneMesh),
    /// A cube centred on the origin.
    Cube(CubeMesh),
    /// A UV sphere.
    Sphere(SphereMesh),
    /// A torus about the y axis.
    Torus(TorusMesh),
    /// A capped cylinder along y.
    Cylinder(CylinderMesh),
    /// The Utah teapot.
    Teapot(TeapotMesh),
    /// A model file: glTF 2.0 (.gltf, .glb) or Wavefront OBJ, relative to the scene file.
    File(Spanned<String>),
}

/// `plane = { ... }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneMesh {
    /// Width (x) and depth (z).
    #[serde(default = "plane_size")]
    pub size: [f32; 2],
    /// Grid cells per side.
    #[serde(default = "ten")]
    pub segments: u32,
}

fn plane_size() -> [f32; 2] {
    [10.0, 10.0]
}
fn ten() -> u32 {
    10
}

/// `cube = { ... }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CubeMesh {
    /// Edge length.
    #[serde(default = "one")]
    pub size: f32,
}

/// `sphere = { ... }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereMesh {
    /// Radius.
    #[serde(default = "one")]
    pub radius: f32,
    /// Slices around y.
    #[serde(default = "forty_eight")]
    pub slices: u32,
    /// Stacks from pole to pole.
    #[serde(default = "twenty_four")]
    pub stacks: u32,
}

fn forty_eight() -> u32 {
    48
}
fn twenty_four() -> u32 {
    24
}

/// `torus = { ... }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorusMesh {
    /// Distance from the centre to the tube's centre.
    #[serde(default = "one")]
    pub major_radius: f32,
    /// Tube radius.
    #[serde(default = "third")]
    pub minor_radius: f32,
    /// Segments around the ring.
    #[serde(default = "forty_eight")]
    pub segments: u32,
    /// Segments around the tube.
    #[serde(default = "twenty_four")]
    pub tube_segments: u32,
}

fn third() -> f32 {
    0.35
}

/// `cylinder = { ... }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderMesh {
    /// Radius.
    #[serde(default = "half")]
    pub radius: f32,
    /// Height along y (centred on the origin).
    #[serde(default = "one")]
    pub height: f32,
    /// Segments around y.
    #[serde(default = "forty_eight")]
    pub segments: u32,
}

fn half() -> f32 {
    0.5
}

/// `teapot = { ... }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TeapotMesh {
    /// Overall size.
    #[serde(default = "one")]
    pub size: f32,
    /// Subdivisions of each Bézier patch per side.
    #[serde(default = "ten")]
    pub subdivisions: u32,
}

/// What a pass draws.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum PassGeometry {
    /// The objects.
    #[default]
    Objects,
    /// The shadow volumes of the objects for the pass's `light`.
    ShadowVolumes,
    /// A full-screen quad (texcoords 0..1; with the environment, its view directions).
    FullScreen,
}

/// `[[passes]]`: one pass of an explicit multipass effect, with its full pipeline state.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PassDef {
    /// Name (statistics report it).
    pub name: String,
    /// A clear at the start of the pass (every field of `ClearCommand`).
    pub clear: Option<ClearCommand>,
    /// What is drawn.
    #[serde(default)]
    pub draw: PassGeometry,
    /// The objects drawn (default: all).
    pub objects: Option<Vec<Spanned<String>>>,
    /// The lights enabled, by name (default: all); `[]` turns lighting off.
    pub lights: Option<Vec<Spanned<String>>>,
    /// Include ambient and emitted light (turn off for additive per-light passes).
    #[serde(default = "yes")]
    pub ambient: bool,
    /// The vertex colour when lighting is off (default: the material's colour).
    pub color: Option<[f32; 4]>,
    /// The light whose shadow volumes `draw = "shadow_volumes"` draws.
    pub light: Option<Spanned<String>>,
    /// The pipeline state (every field of `RenderState`; GL's initial values where omitted).
    #[serde(default)]
    pub state: RenderState,
    /// Texture units 0.. in order.
    #[serde(default)]
    pub units: Vec<UnitDef>,
    /// Combiner arithmetic.
    #[serde(default)]
    pub precision: EnvPrecision,
    /// COLOR_SUM: add the secondary colour after texturing.
    #[serde(default)]
    pub color_sum: bool,
    /// Fog.
    pub fog: Option<FogState>,
    /// NV_register_combiners in place of the texture environments.
    pub register_combiners: Option<RegisterCombinerState>,
    /// Register combiner arithmetic.
    #[serde(default)]
    pub combiner_precision: CombinerPrecisionDef,
}

/// Register combiner arithmetic in a file.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum CombinerPrecisionDef {
    /// f32.
    #[default]
    Float,
    /// 9-bit signed fixed point, as 2001 hardware.
    Fixed9,
}

impl From<CombinerPrecisionDef> for CombinerPrecision {
    fn from(p: CombinerPrecisionDef) -> Self {
        match p {
            CombinerPrecisionDef::Float => CombinerPrecision::Float,
            CombinerPrecisionDef::Fixed9 => CombinerPrecision::Fixed9,
        }
    }
}

/// Where a unit's texture coordinates come from.
#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct TexGenDef {
    /// s.
    pub s: Option<TexGen>,
    /// t.
    pub t: Option<TexGen>,
    /// r.
    pub r: Option<TexGen>,
    /// q.
    pub q: Option<TexGen>,
}

/// The texture matrix of a unit.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub enum TextureMatrixDef {
    /// A named matrix: "world_from_eye" (undo the view rotation, for world-space cube maps).
    Named(String),
    /// Sixteen numbers, column-major.
    Matrix([f32; 16]),
}

/// `[[passes.units]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnitDef {
    /// A texture name, or "environment" for the environment cube map.
    pub texture: Spanned<String>,
    /// Sampling state.
    #[serde(default)]
    pub sampler: SamplerState,
    /// The texture environment.
    #[serde(default)]
    pub env: TexEnv,
    /// The coordinate source (dependent texturing).
    #[serde(default)]
    pub shader: TextureShader,
    /// Texture coordinate generation per coordinate.
    #[serde(default)]
    pub texgen: TexGenDef,
    /// The texture matrix.
    pub matrix: Option<TextureMatrixDef>,
    /// The mesh's texture coordinate set read when not generated (0: the mesh's UVs, 1: tangents).
    #[serde(default)]
    pub coords: u32,
}
