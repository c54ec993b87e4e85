//! Shadow maps (Williams 1978): depth rendered from the light, then a projective lookup from the eye compared in the sampler (ARB_depth_texture / ARB_shadow), with the lecture's forms, biases and filters.
//!
//! The lecture's algorithm is three steps: render depth from the light (no shading), make it a
//! texture (the lecture copies the framebuffer; softgpu can also render straight into the
//! texture), and render from the eye with each fragment's position carried into light space,
//! `(s, t, r, q) = texture_from_clip · clip_from_light · light_from_world · p`, divided by q per
//! fragment and compared: `lit = (r/q ≤ depth(s/q, t/q))`. Here:
//!
//! - **Lookup**: EYE_LINEAR texgen whose four planes are the rows of
//!   `texture_from_world · world_from_eye` ([`shadow_lookup_texgen`]), or the vertices' own
//!   positions as texture coordinates through the texture matrix
//!   ([`shadow_lookup_from_texcoords`]), which is how the normal offset is applied: the
//!   coordinates are the positions moved along their normals ([`normal_offset_texcoords`]).
//! - **Forms**: Williams modulates the lit colour by the matte ([`williams_env`]), so shadow takes
//!   the ambient light with it; the correct forms gate only the light's contribution: one
//!   INTERPOLATE of the combiner, `matte · lit + (1 − matte) · ambient` ([`gated_env`]), or the
//!   lecture's second algorithm, which sets stencil where the test passes and draws the lit pass
//!   there ([`stencil_mark_state`], [`stencil_lit_state`]).
//! - **Bias**: a constant in the texture matrix (r − c·q), a slope-scaled one in the light pass
//!   (polygon offset), and the normal offset ([`ShadowBias`]).
//! - **Filters**: NEAREST compares one texel; LINEAR with compare is the hardware 2×2
//!   percentage-closer filter; [`pcf`] averages N×N NEAREST comparisons (Reeves, Salesin and
//!   Cook), [`pcss`] adds a blocker search and a penumbra estimate for an area light
//!   (Fernando 2005), both in fragment programs ([`ShadowedProgram`]).
//! - **Omnidirectional**: six 90° depth passes into the faces of a depth cube
//!   ([`render_depth_cube`]); GL 2.1 has no cube comparison, so [`OmniShadowProgram`] reads the
//!   face's depth and compares it with [`cube_face_depth`] of the fragment's direction.
//!
//! Maps are made either way the lecture allows: rendered straight into a depth texture each
//! frame (an offscreen pass of [`depth_pass_framebuffer`] into [`depth_map_texture`] or a face of
//! [`depth_cube_texture`]), or rendered with [`render_depth_map`] / [`render_depth_cube`] and
//! copied out of the depth buffer with glCopyTexSubImage ([`copy_depth_texture`]), the lecture's
//! "copy from the framebuffer". The fragment programs come in two forms: [`ShadowedShading`] and
//! [`OmniShadowShading`] are handed their map per draw (so they can read this frame's map), and
//! [`ShadowedProgram`] and [`OmniShadowProgram`] own it (`Arc<Texture>`).

use std::sync::Arc;

use glam::{Mat4, Vec3};
use softgpu::sampler::{sample, LodSource, SampleRequest};
use softgpu::{
    AlphaTestState, ClearCommand, ColorMask, CombineFunction, CombineSource, CombineState, Command, CompareFunction,
    CullMode, DepthFormat, DepthState, DepthTextureMode, Draw, FixedFunction, FragmentOutput, FragmentProgram,
    FragmentStage, FragmentStamp, FrameStats, Framebuffer, FramebufferDescriptor, Lanes, LightingState, MagFilter,
    MinFilter, PolygonOffsetState, Rect, RenderError, RenderState, Renderer, RgbOperand, SamplerState,
    StencilFaceState, StencilOperation, StencilState, TargetError, TexCoordUnit, TexEnv, TexEnvMode, TexGen, Texture,
    TextureError, TextureFormat, TextureTarget, Topology, VertexAttributes, WrapMode, STAMP_LANES, TEXCOORD_VARYINGS,
};
use thiserror::Error;

/// Maps clip coordinates [−1, 1] to texture coordinates [0, 1] in s, t and r (q = w).
pub const TEXTURE_FROM_CLIP: Mat4 = Mat4::from_cols_array(&[
    0.5, 0.0, 0.0, 0.0, //
    0.0, 0.5, 0.0, 0.0, //
    0.0, 0.0, 0.5, 0.0, //
    0.5, 0.5, 0.5, 1.0,
]);

pub use crate::environment_map::CUBE_FACE_VIEWS;

/// Errors making a shadow map.
#[derive(Debug, Error)]
pub enum ShadowMapError {
    /// The depth target could not be made.
    #[error("shadow map target: {0}")]
    Target(#[from] TargetError),
    /// The renderer rejected the light pass.
    #[error("shadow map pass: {0}")]
    Render(#[from] RenderError),
    /// The depth texture could not take the copy.
    #[error("shadow map texture: {0}")]
    Texture(#[from] TextureError),
}

/// The light's view: the camera the depth map is rendered with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightView {
    /// Light from world (the light's modelview).
    pub light_from_world: Mat4,
    /// Clip from light (the light's projection: perspective for spot and point lights,
    /// orthographic for directional ones).
    pub clip_from_light: Mat4,
}

impl LightView {
    /// A spot light at `position` aimed at `target`: a square perspective frustum of `fov_y_degrees`.
    pub fn spot(position: Vec3, target: Vec3, up: Vec3, fov_y_degrees: f32, near: f32, far: f32) -> LightView {
        LightView {
            light_from_world: Mat4::look_at_rh(position, target, up),
            clip_from_light: Mat4::perspective_rh_gl(fov_y_degrees.to_radians(), 1.0, near, far),
        }
    }

    /// A directional light shining along `direction` onto the box of half-size `half_extent`
    /// around `centre`: an orthographic frustum from `depth` before the centre to `depth` behind.
    pub fn directional(direction: Vec3, centre: Vec3, half_extent: f32, depth: f32) -> LightView {
        let d = direction.normalize_or(Vec3::NEG_Y);
        let up = if d.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y };
        LightView {
            light_from_world: Mat4::look_at_rh(centre - d * depth, centre, up),
            clip_from_light: Mat4::orthographic_rh_gl(
                -half_extent,
                half_extent,
                -half_extent,
                half_extent,
                0.0,
                2.0 * depth,
            ),
        }
    }

    /// Face `face` (0..6, +X −X +Y −Y +Z −Z) of a point light at `position`: 90°, GL's orientation.
    pub fn cube_face(position: Vec3, face: usize, near: f32, far: f32) -> LightView {
        let (forward, up) = CUBE_FACE_VIEWS[face.min(5)];
        LightView::spot(position, position + forward, up, 90.0, near, far)
    }

    /// Clip from world.
    pub fn clip_from_world(&self) -> Mat4 {
        self.clip_from_light * self.light_from_world
    }

    /// Shadow-map texture coordinates (s, t, r, q) from world positions.
    pub fn texture_from_world(&self) -> Mat4 {
        TEXTURE_FROM_CLIP * self.clip_from_world()
    }
}

/// How far the comparison is pushed away from self-shadowing.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ShadowBias {
    /// Constant, in depth-map units [0, 1]: the lookup compares r/q − constant (the lecture's
    /// `z_l < shadow.z + bias`), through the texture matrix.
    pub constant: f32,
    /// Slope-scaled: polygon offset factor of the light pass (times the depth slope).
    pub slope: f32,
    /// Polygon offset units of the light pass (times the smallest resolvable depth step).
    pub units: f32,
    /// Normal offset, in world units: the lookup position moves along the surface normal.
    pub normal_offset: f32,
}

impl ShadowBias {
    /// No bias.
    pub const NONE: ShadowBias = ShadowBias { constant: 0.0, slope: 0.0, units: 0.0, normal_offset: 0.0 };

    /// The light pass's polygon offset.
    pub fn polygon_offset(&self) -> PolygonOffsetState {
        PolygonOffsetState {
            enabled: self.slope != 0.0 || self.units != 0.0,
            factor: self.slope,
            units: self.units,
            clamp: 0.0,
        }
    }
}

/// The light pass: depth test LESS with writes, no colour, both faces drawn, the bias's polygon offset.
pub fn depth_pass_state(bias: &ShadowBias) -> RenderState {
    RenderState {
        depth: DepthState { test_enabled: true, compare: CompareFunction::Less, write_enabled: true },
        color_mask: ColorMask::NONE,
        cull: CullMode::None,
        polygon_offset: bias.polygon_offset(),
        ..Default::default()
    }
}

/// The light pass's target: a `size`² 24-bit depth buffer and no colour.
pub fn depth_pass_framebuffer(size: u32) -> FramebufferDescriptor {
    FramebufferDescriptor { width: size, height: size, color: None, depth: Some(DepthFormat::D24), stencil_bits: 0 }
}

/// The texture a 2D map is rendered into: `size`² DEPTH_COMPONENT24, one level (its image is
/// defined by the light pass that renders into it).
pub fn depth_map_texture(size: u32) -> Result<Texture, TextureError> {
    Texture::new(TextureTarget::D2, TextureFormat::Depth24, size, size, 1)
}

/// The cube an omnidirectional map is rendered into: six `size`² DEPTH_COMPONENT24 faces, one
/// level each (face `f` is the light pass of [`LightView::cube_face`] `f`).
pub fn depth_cube_texture(size: u32) -> Result<Texture, TextureError> {
    Texture::new(TextureTarget::Cube, TextureFormat::Depth24, size, size, 1)
}

/// The light pass's vertex stage for an object: transform only.
pub fn depth_pass_program(light: &LightView, world_from_object: Mat4) -> FixedFunction {
    FixedFunction::new(light.light_from_world * world_from_object, light.clip_from_light)
}

/// How the depth map is filtered around the lookup.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShadowFilter {
    /// One texel's comparison: a binary matte.
    Nearest,
    /// GL_LINEAR with comparison: the 2×2 comparisons weighted bilinearly (hardware PCF).
    Linear,
}

/// The lookup sampler: comparison `compare` (COMPARE_R_TO_TEXTURE), no mipmaps, CLAMP_TO_BORDER
/// with border depth 1 (outside the map is lit), the result as LUMINANCE.
pub fn shadow_sampler(filter: ShadowFilter, compare: CompareFunction) -> SamplerState {
    let (min_filter, mag_filter) = match filter {
        ShadowFilter::Nearest => (MinFilter::Nearest, MagFilter::Nearest),
        ShadowFilter::Linear => (MinFilter::Linear, MagFilter::Linear),
    };
    SamplerState {
        wrap_s: WrapMode::ClampToBorder,
        wrap_t: WrapMode::ClampToBorder,
        wrap_r: WrapMode::ClampToBorder,
        min_filter,
        mag_filter,
        border_color: [1.0; 4],
        compare: Some(compare),
        depth_mode: DepthTextureMode::Luminance,
        ..Default::default()
    }
}

/// `sampler` with CLAMP_TO_EDGE in s, t and r: outside the map repeats its edge texels instead of
/// reading the lit border (cube maps, and lookups whose colour filter reaches past the map).
pub fn clamped_to_edge(sampler: SamplerState) -> SamplerState {
    SamplerState {
        wrap_s: WrapMode::ClampToEdge,
        wrap_t: WrapMode::ClampToEdge,
        wrap_r: WrapMode::ClampToEdge,
        ..sampler
    }
}

/// A sampler that reads depths without comparing (blocker search, cube maps): NEAREST, clamped.
pub fn depth_read_sampler() -> SamplerState {
    SamplerState { compare: None, ..shadow_sampler(ShadowFilter::Nearest, CompareFunction::LessEqual) }
}

/// The texture matrix of the constant bias: r − constant·q.
fn constant_bias_matrix(bias: &ShadowBias) -> Mat4 {
    Mat4::from_translation(Vec3::new(0.0, 0.0, -bias.constant))
}

/// EYE_LINEAR texgen into the light's texture space: the planes are the rows of
/// `texture_from_world · world_from_eye` (given in eye coordinates, as GL stores them), the
/// texture matrix applies the constant bias. (The normal offset needs the texcoord path.)
pub fn shadow_lookup_texgen(light: &LightView, eye_from_world: Mat4, bias: &ShadowBias) -> TexCoordUnit {
    let m = light.texture_from_world() * eye_from_world.inverse();
    let row = |i: usize| Some(TexGen::EyeLinear(m.row(i).to_array()));
    TexCoordUnit { texgen: [row(0), row(1), row(2), row(3)], matrix: constant_bias_matrix(bias) }
}

/// The lookup through the texture matrix alone: the unit's texture coordinates are object
/// positions (see [`normal_offset_texcoords`]) and the matrix takes them to the light's texture
/// space, constant bias included.
pub fn shadow_lookup_from_texcoords(light: &LightView, world_from_object: Mat4, bias: &ShadowBias) -> TexCoordUnit {
    TexCoordUnit {
        texgen: [None; 4],
        matrix: constant_bias_matrix(bias) * light.texture_from_world() * world_from_object,
    }
}

/// Texture coordinates for [`shadow_lookup_from_texcoords`]: each position moved `offset` along
/// its unit normal (object units; world units for rigid transforms), w = 1. Missing normals
/// leave positions in place.
pub fn normal_offset_texcoords(positions: &[[f32; 3]], normals: &[[f32; 3]], offset: f32) -> Vec<[f32; 4]> {
    positions
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let n = normals.get(i).map_or(Vec3::ZERO, |n| Vec3::from_array(*n).normalize_or_zero());
            let q = Vec3::from_array(*p) + n * offset;
            [q.x, q.y, q.z, 1.0]
        })
        .collect()
}

/// Williams' form: MODULATE, the lit colour (ambient included) times the matte.
pub fn williams_env() -> TexEnv {
    TexEnv { mode: TexEnvMode::Modulate, ..Default::default() }
}

/// The matte itself: REPLACE (white where lit, black in shadow).
pub fn matte_env() -> TexEnv {
    TexEnv { mode: TexEnvMode::Replace, ..Default::default() }
}

/// The gated form in one combiner stage: INTERPOLATE(primary, constant = `ambient`, texture) =
/// matte · lit + (1 − matte) · ambient, so shadow removes only the light's diffuse and specular.
/// `ambient` is what lighting gives without the light ([`ambient_of`]); alpha is the primary's.
pub fn gated_env(ambient: [f32; 4]) -> TexEnv {
    use CombineSource::*;
    TexEnv {
        mode: TexEnvMode::Combine(CombineState {
            rgb: CombineFunction::Interpolate,
            alpha: CombineFunction::Replace,
            rgb_sources: [PrimaryColor, Constant, Texture],
            rgb_operands: [RgbOperand::SrcColor; 3],
            alpha_sources: [PrimaryColor, Constant, Texture],
            ..Default::default()
        }),
        color: ambient,
        lod_bias: 0.0,
    }
}

/// The colour GL lighting gives a front face with every light's diffuse and specular removed:
/// emission + ambient·model ambient + Σ light ambient·ambient (attenuation and spot factors
/// taken as 1, so keep lights' ambient at 0 where they matter), clamped, alpha the diffuse's.
pub fn ambient_of(lighting: &LightingState) -> [f32; 4] {
    let m = &lighting.front;
    let mut c: [f32; 4] = std::array::from_fn(|k| m.emission[k] + m.ambient[k] * lighting.model_ambient[k]);
    for light in lighting.lights.iter().filter(|l| l.enabled) {
        for (k, c) in c.iter_mut().enumerate().take(3) {
            *c += light.ambient[k] * m.ambient[k];
        }
    }
    [c[0].clamp(0.0, 1.0), c[1].clamp(0.0, 1.0), c[2].clamp(0.0, 1.0), m.diffuse[3].clamp(0.0, 1.0)]
}

/// The stencil value of lit pixels in the stencil form.
pub const LIT_STENCIL: u32 = 1;

/// The sampler of the stencil form's marking pass: the comparison in alpha (DEPTH_TEXTURE_MODE
/// ALPHA), for the alpha test.
pub fn stencil_mark_sampler() -> SamplerState {
    SamplerState {
        depth_mode: DepthTextureMode::Alpha,
        ..shadow_sampler(ShadowFilter::Nearest, CompareFunction::LessEqual)
    }
}

/// The lecture's second algorithm, step 3.4 "set stencil": over the ambient pass's depth (EQUAL,
/// no writes, no colour), the alpha test keeps fragments whose comparison passed (the matte in
/// alpha through REPLACE and [`stencil_mark_sampler`]) and they write [`LIT_STENCIL`].
pub fn stencil_mark_state() -> RenderState {
    RenderState {
        depth: DepthState { test_enabled: true, compare: CompareFunction::Equal, write_enabled: false },
        color_mask: ColorMask::NONE,
        cull: CullMode::Back,
        alpha_test: AlphaTestState { enabled: true, compare: CompareFunction::Greater, reference: 0.5 },
        stencil: StencilState::both(StencilFaceState {
            compare: CompareFunction::Always,
            reference: LIT_STENCIL,
            pass_op: StencilOperation::Replace,
            ..Default::default()
        }),
        ..Default::default()
    }
}

/// The lit pass of the stencil form: full lighting where stencil = [`LIT_STENCIL`], at the
/// ambient pass's depth (EQUAL), replacing the ambient colour.
pub fn stencil_lit_state() -> RenderState {
    RenderState {
        depth: DepthState { test_enabled: true, compare: CompareFunction::Equal, write_enabled: false },
        cull: CullMode::Back,
        stencil: StencilState::both(StencilFaceState {
            compare: CompareFunction::Equal,
            reference: LIT_STENCIL,
            ..Default::default()
        }),
        ..Default::default()
    }
}

/// glCopyTexSubImage of a depth buffer into a new DEPTH_COMPONENT24 2D texture of its size.
pub fn copy_depth_texture(framebuffer: &Framebuffer) -> Result<Texture, TextureError> {
    let (w, h) = (framebuffer.width(), framebuffer.height());
    let mut texture = Texture::new(TextureTarget::D2, TextureFormat::Depth24, w, h, 1)?;
    // glTexImage2D(.., NULL) defines the level, then glCopyTexSubImage2D fills it.
    texture.upload_face(0, 0, &vec![[1.0, 0.0, 0.0, 1.0]; (w * h) as usize])?;
    texture.copy_from_framebuffer(0, 0, 0, 0, framebuffer, Rect { x: 0, y: 0, width: w, height: h })?;
    Ok(texture)
}

/// A shadow caster: vertex arrays, triangle-list indices and its placement.
#[derive(Clone, Copy, Debug)]
pub struct Caster<'a> {
    /// The vertices.
    pub attributes: &'a VertexAttributes,
    /// Triangle-list indices (`None`: in order).
    pub indices: Option<&'a [u32]>,
    /// World from object.
    pub world_from_object: Mat4,
}

/// Renders the casters' depth from `light` into a `size`² D24 target (pass `pass`).
fn render_light_pass(
    renderer: &Renderer,
    size: u32,
    light: &LightView,
    casters: &[Caster<'_>],
    bias: &ShadowBias,
    pass: &str,
) -> Result<(Framebuffer, FrameStats), ShadowMapError> {
    let mut target = Framebuffer::new(depth_pass_framebuffer(size))?;
    let programs: Vec<FixedFunction> = casters.iter().map(|c| depth_pass_program(light, c.world_from_object)).collect();
    let mut commands =
        vec![Command::Pass(pass), Command::Clear(ClearCommand { depth: Some(1.0), ..Default::default() })];
    for (caster, program) in casters.iter().zip(&programs) {
        commands.push(Command::Draw(Draw {
            state: depth_pass_state(bias),
            vertex_program: program,
            fragment: FragmentStage::Color,
            attributes: caster.attributes,
            topology: Topology::TriangleList,
            indices: caster.indices,
        }));
    }
    let stats = renderer.render(&mut target, &commands)?;
    Ok((target, stats))
}

/// Steps 1–2 of the lecture: the casters' depth from `light` into a `size`² depth buffer, copied
/// into a DEPTH_COMPONENT24 texture; returns it with the light pass's statistics.
pub fn render_depth_map(
    renderer: &Renderer,
    size: u32,
    light: &LightView,
    casters: &[Caster<'_>],
    bias: &ShadowBias,
) -> Result<(Texture, FrameStats), ShadowMapError> {
    let (target, stats) = render_light_pass(renderer, size, light, casters, bias, "shadow map")?;
    Ok((copy_depth_texture(&target)?, stats))
}

/// An omnidirectional map: six 90° light passes from `position`, each copied into its face of a
/// DEPTH_COMPONENT24 cube; returns it with the six passes' statistics.
pub fn render_depth_cube(
    renderer: &Renderer,
    size: u32,
    position: Vec3,
    near: f32,
    far: f32,
    casters: &[Caster<'_>],
    bias: &ShadowBias,
) -> Result<(Texture, FrameStats), ShadowMapError> {
    let mut cube = depth_cube_texture(size)?;
    let mut all = FrameStats::default();
    for face in 0..6 {
        let light = LightView::cube_face(position, face, near, far);
        let name = format!("shadow cube face {face}");
        let (target, stats) = render_light_pass(renderer, size, &light, casters, bias, &name)?;
        cube.upload_face(face as u32, 0, &vec![[1.0, 0.0, 0.0, 1.0]; (size * size) as usize])?;
        cube.copy_from_framebuffer(face as u32, 0, 0, 0, &target, Rect { x: 0, y: 0, width: size, height: size })?;
        all.threads = stats.threads;
        all.passes.extend(stats.passes);
        all.wall_ms += stats.wall_ms;
    }
    Ok((cube, all))
}

/// The window depth in [0, 1] that a 90° face (near `near`, far `far`) stores for a point at
/// `direction` from its centre: the perspective depth of the major-axis distance.
pub fn cube_face_depth(direction: Vec3, near: f32, far: f32) -> f32 {
    let ma = direction.abs().max_element().max(f32::MIN_POSITIVE);
    let ndc = (far + near) / (far - near) - 2.0 * far * near / ((far - near) * ma);
    0.5 * ndc + 0.5
}

/// A perspective window depth `depth` in [0, 1] back to the distance along the view axis.
pub fn linear_depth(depth: f32, near: f32, far: f32) -> f32 {
    near * far / (far - depth * (far - near))
}

fn sample_channel0(
    texture: &Texture,
    sampler: &SamplerState,
    coords: &[Lanes; 3],
    lanes: u16,
    fetches: &mut u64,
) -> Lanes {
    let request = SampleRequest { coords, lanes, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
    sample(texture, sampler, &request, fetches)[0]
}

/// Percentage-closer filtering (Reeves, Salesin, Cook 1987): the fraction of the `kernel` ×
/// `kernel` texels around (s, t) whose depth passes `sampler`'s comparison with r, per lane.
/// `coords` are (s/q, t/q, r/q); `sampler` must compare with NEAREST filtering
/// ([`shadow_sampler`]); taps sit at texel offsets (i − (kernel − 1)/2)/size.
pub fn pcf(
    texture: &Texture,
    sampler: &SamplerState,
    coords: &[Lanes; 3],
    lanes: u16,
    kernel: u32,
    fetches: &mut u64,
) -> Lanes {
    pcf_scaled(texture, sampler, coords, lanes, kernel, &[1.0; STAMP_LANES], fetches)
}

/// [`pcf`] with taps spaced `spacing` texels apart per lane (variable-width PCF).
fn pcf_scaled(
    texture: &Texture,
    sampler: &SamplerState,
    coords: &[Lanes; 3],
    lanes: u16,
    kernel: u32,
    spacing: &Lanes,
    fetches: &mut u64,
) -> Lanes {
    let kernel = kernel.max(1);
    let level = texture.level(0, 0);
    let (w, h) = (level.width as f32, level.height as f32);
    let mut sum = [0.0f32; STAMP_LANES];
    let centre = (kernel as f32 - 1.0) * 0.5;
    for j in 0..kernel {
        for i in 0..kernel {
            let (di, dj) = (i as f32 - centre, j as f32 - centre);
            let tap = [
                std::array::from_fn(|l| coords[0][l] + di * spacing[l] / w),
                std::array::from_fn(|l| coords[1][l] + dj * spacing[l] / h),
                coords[2],
            ];
            let result = sample_channel0(texture, sampler, &tap, lanes, fetches);
            for (s, r) in sum.iter_mut().zip(result) {
                *s += r;
            }
        }
    }
    let n = (kernel * kernel) as f32;
    sum.map(|s| s / n)
}

/// Percentage-closer soft shadows for an area light seen by a perspective map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pcss {
    /// The light's width over the map's frustum width at unit distance (W / (2 tan(fov/2))).
    pub light_size: f32,
    /// The light frustum's near distance.
    pub near: f32,
    /// The light frustum's far distance.
    pub far: f32,
    /// Blocker-search taps per side.
    pub search_kernel: u32,
    /// Filter taps per side (each a hardware 2×2 comparison).
    pub filter_kernel: u32,
    /// Widest filter, in texels.
    pub max_texels: f32,
}

/// PCSS (Fernando 2005) per lane: search the map within the light's footprint for depths nearer
/// than the receiver (blockers), estimate the penumbra width `light_size · (z_r − z_b) / (z_b z_r)`
/// from their mean distance, and filter with PCF that wide (LINEAR comparisons on a
/// `filter_kernel`² grid). Lanes without blockers are lit. `coords` are (s/q, t/q, r/q).
pub fn pcss(texture: &Texture, params: &Pcss, coords: &[Lanes; 3], lanes: u16, fetches: &mut u64) -> Lanes {
    let size = texture.level(0, 0).width as f32;
    let read = depth_read_sampler();
    let z_receiver: Lanes =
        std::array::from_fn(|l| linear_depth(coords[2][l].clamp(0.0, 1.0), params.near, params.far));
    // Blocker search over the light's footprint at the near plane, in texels.
    let search: Lanes = std::array::from_fn(|l| {
        let uv = params.light_size * (z_receiver[l] - params.near) / (params.near * z_receiver[l]);
        (uv * size).clamp(1.0, params.max_texels)
    });
    let n = params.search_kernel.max(1);
    let centre = (n as f32 - 1.0) * 0.5;
    let mut blocker_sum = [0.0f32; STAMP_LANES];
    let mut blockers = [0.0f32; STAMP_LANES];
    for j in 0..n {
        for i in 0..n {
            let (di, dj) = ((i as f32 - centre) / n as f32, (j as f32 - centre) / n as f32);
            let tap = [
                std::array::from_fn(|l| coords[0][l] + di * search[l] / size),
                std::array::from_fn(|l| coords[1][l] + dj * search[l] / size),
                coords[2],
            ];
            let depth = sample_channel0(texture, &read, &tap, lanes, fetches);
            for l in 0..STAMP_LANES {
                if depth[l] < coords[2][l] {
                    blocker_sum[l] += linear_depth(depth[l], params.near, params.far);
                    blockers[l] += 1.0;
                }
            }
        }
    }
    let spacing: Lanes = std::array::from_fn(|l| {
        if blockers[l] == 0.0 {
            return 0.0;
        }
        let z_b = blocker_sum[l] / blockers[l];
        let penumbra = params.light_size * (z_receiver[l] - z_b) / (z_b * z_receiver[l]) * size;
        (penumbra.clamp(1.0, params.max_texels)) / params.filter_kernel.max(1) as f32
    });
    let linear = shadow_sampler(ShadowFilter::Linear, CompareFunction::LessEqual);
    let filtered = pcf_scaled(texture, &linear, coords, lanes, params.filter_kernel, &spacing, fetches);
    std::array::from_fn(|l| if blockers[l] == 0.0 { 1.0 } else { filtered[l] })
}

/// How [`ShadowedProgram`] filters its map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ProgramFilter {
    /// N×N percentage-closer filtering of NEAREST comparisons.
    Pcf(u32),
    /// Percentage-closer soft shadows.
    Pcss(Pcss),
}

/// The gated form in a fragment program, its map handed per draw: reads the fixed-function
/// layout (the lit primary colour at varyings 0..4, unit 0's light-space (s, t, r, q) at
/// [`TEXCOORD_VARYINGS`]) and writes `ambient + matte · (lit − ambient)` with the matte from its
/// filter over the map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowedShading {
    /// The filter.
    pub filter: ProgramFilter,
    /// The unlit colour ([`ambient_of`]).
    pub ambient: [f32; 4],
}

impl ShadowedShading {
    /// Number of varyings read: the fixed-function layout up to unit 0's coordinates.
    pub fn varyings_read(&self) -> usize {
        TEXCOORD_VARYINGS + 4
    }

    /// Shades `stamp` into `out` with `map` (a DEPTH_COMPONENT texture).
    pub fn shade(&self, map: &Texture, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        let coords = projected_unit0(stamp.varyings);
        let mut fetches = 0;
        let matte = match self.filter {
            ProgramFilter::Pcf(kernel) => {
                let sampler = shadow_sampler(ShadowFilter::Nearest, CompareFunction::LessEqual);
                pcf(map, &sampler, &coords, stamp.coverage, kernel, &mut fetches)
            }
            ProgramFilter::Pcss(params) => pcss(map, &params, &coords, stamp.coverage, &mut fetches),
        };
        write_gated(stamp.varyings, self.ambient, &matte, out);
        out.texel_fetches += fetches;
    }
}

/// [`ShadowedShading`] owning its map.
#[derive(Clone, Debug)]
pub struct ShadowedProgram {
    /// The depth map (DEPTH_COMPONENT texture).
    pub map: Arc<Texture>,
    /// The filter.
    pub filter: ProgramFilter,
    /// The unlit colour ([`ambient_of`]).
    pub ambient: [f32; 4],
}

/// The per-lane (s/q, t/q, r/q) of unit 0 of the fixed-function layout.
fn projected_unit0(varyings: &[Lanes]) -> [Lanes; 3] {
    let v = TEXCOORD_VARYINGS;
    let mut coords = [[0.0f32; STAMP_LANES]; 3];
    for lane in 0..STAMP_LANES {
        let q = varyings[v + 3][lane];
        let inv_q = if q != 0.0 { 1.0 / q } else { 0.0 };
        for (k, c) in coords.iter_mut().enumerate() {
            c[lane] = varyings[v + k][lane] * inv_q;
        }
    }
    coords
}

/// `ambient + matte · (lit − ambient)` into `out`, alpha the lit colour's.
fn write_gated(varyings: &[Lanes], ambient: [f32; 4], matte: &Lanes, out: &mut FragmentOutput) {
    for c in 0..3 {
        for lane in 0..STAMP_LANES {
            let lit = varyings[c][lane];
            out.color[c][lane] = ambient[c] + matte[lane] * (lit - ambient[c]);
        }
    }
    out.color[3] = varyings[3];
}

impl ShadowedProgram {
    /// The program without its map.
    pub fn shading(&self) -> ShadowedShading {
        ShadowedShading { filter: self.filter, ambient: self.ambient }
    }
}

impl FragmentProgram for ShadowedProgram {
    fn varyings_read(&self) -> usize {
        self.shading().varyings_read()
    }

    fn shade(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        self.shading().shade(&self.map, stamp, out);
    }
}

/// EYE_LINEAR texgen of the direction from a point light at `light` (world) to the vertex, in
/// world axes: (s, t, r) = p_world − light, q = 1.
pub fn omni_direction_texgen(light: Vec3, eye_from_world: Mat4) -> TexCoordUnit {
    let m = Mat4::from_translation(-light) * eye_from_world.inverse();
    let row = |i: usize| Some(TexGen::EyeLinear(m.row(i).to_array()));
    TexCoordUnit { texgen: [row(0), row(1), row(2), row(3)], matrix: Mat4::IDENTITY }
}

/// The gated form with an omnidirectional map handed per draw: unit 0 carries the direction from
/// the light ([`omni_direction_texgen`]); the program reads the cube face's depth there (no
/// comparison in GL 2.1's cube sampler) and compares it with [`cube_face_depth`] − `bias` (LEQUAL).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OmniShadowShading {
    /// The faces' near distance.
    pub near: f32,
    /// The faces' far distance.
    pub far: f32,
    /// Constant bias in depth units.
    pub bias: f32,
    /// The unlit colour ([`ambient_of`]).
    pub ambient: [f32; 4],
}

impl OmniShadowShading {
    /// Number of varyings read: the fixed-function layout up to unit 0's coordinates.
    pub fn varyings_read(&self) -> usize {
        TEXCOORD_VARYINGS + 4
    }

    /// Shades `stamp` into `out` with `cube` (a DEPTH_COMPONENT cube, [`depth_cube_texture`]).
    pub fn shade(&self, cube: &Texture, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        let v = TEXCOORD_VARYINGS;
        let coords: [Lanes; 3] = std::array::from_fn(|k| stamp.varyings[v + k]);
        let mut fetches = 0;
        let sampler = clamped_to_edge(depth_read_sampler());
        let stored = sample_channel0(cube, &sampler, &coords, stamp.coverage, &mut fetches);
        let matte: Lanes = std::array::from_fn(|l| {
            let d = Vec3::new(coords[0][l], coords[1][l], coords[2][l]);
            let reference = cube_face_depth(d, self.near, self.far) - self.bias;
            if reference <= stored[l] {
                1.0
            } else {
                0.0
            }
        });
        write_gated(stamp.varyings, self.ambient, &matte, out);
        out.texel_fetches += fetches;
    }
}

/// [`OmniShadowShading`] owning its cube.
#[derive(Clone, Debug)]
pub struct OmniShadowProgram {
    /// The DEPTH_COMPONENT cube ([`render_depth_cube`]).
    pub cube: Arc<Texture>,
    /// The faces' near distance.
    pub near: f32,
    /// The faces' far distance.
    pub far: f32,
    /// Constant bias in depth units.
    pub bias: f32,
    /// The unlit colour ([`ambient_of`]).
    pub ambient: [f32; 4],
}

impl OmniShadowProgram {
    /// The program without its cube.
    pub fn shading(&self) -> OmniShadowShading {
        OmniShadowShading { near: self.near, far: self.far, bias: self.bias, ambient: self.ambient }
    }
}

impl FragmentProgram for OmniShadowProgram {
    fn varyings_read(&self) -> usize {
        self.shading().varyings_read()
    }

    fn shade(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        self.shading().shade(&self.cube, stamp, out);
    }
}

/// The f64 reference of one comparison result of a 2D depth lookup (ARB_shadow, 3.8.14) at
/// `str` = (s, t, r): the texels around (s, t) at `size`, NEAREST (one) or LINEAR (four, bilinear weights), each 1 where
/// `r compare D` holds (r clamped to [0, 1]), weighted; CLAMP_TO_BORDER with `border` depth.
pub fn reference_compare(
    depths: &[f64],
    size: (u32, u32),
    str: [f64; 3],
    compare: CompareFunction,
    filter: ShadowFilter,
    border: f64,
) -> f64 {
    let (w, h) = (size.0 as i64, size.1 as i64);
    let [s, t, r] = str;
    let r = r.clamp(0.0, 1.0);
    let at = |i: i64, j: i64| -> f64 {
        let d = if i < 0 || j < 0 || i >= w || j >= h { border } else { depths[(j * w + i) as usize] };
        if compare.test(r, d) {
            1.0
        } else {
            0.0
        }
    };
    let (u, v) = (s * w as f64, t * h as f64);
    match filter {
        ShadowFilter::Nearest => at(u.floor() as i64, v.floor() as i64),
        ShadowFilter::Linear => {
            let (u, v) = (u - 0.5, v - 0.5);
            let (i0, j0) = (u.floor() as i64, v.floor() as i64);
            let (a, b) = (u - u.floor(), v - v.floor());
            (1.0 - a) * (1.0 - b) * at(i0, j0)
                + a * (1.0 - b) * at(i0 + 1, j0)
                + (1.0 - a) * b * at(i0, j0 + 1)
                + a * b * at(i0 + 1, j0 + 1)
        }
    }
}
