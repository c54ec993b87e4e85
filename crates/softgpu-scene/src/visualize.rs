//! Visualizations of what a scene costs and how it samples (`softgpu render --show KIND`): each
//! is a transformation of the scene's plain-data steps (or a read-back of a buffer), rendered
//! through the ordinary pipeline and mapped to a palette with a legend in the label font.
//!
//! - `overdraw`: fragments rasterized per pixel — every draw of the main target with depth,
//!   stencil and alpha tests off and additive blending of 1 into a float target, so colour-masked
//!   passes (shadow volumes) count too: the fill rate the frame spends.
//! - `stencil`: the stencil buffer at the end of the frame (shadow-volume counts), read as signed
//!   values of the buffer's bits, over the dimmed image.
//! - `shadow-texels`: every shadow map replaced by a depth checker (depth 0 and 1) of 64 squares
//!   across the map, so the shadow test draws the map's texel grid where it lands on the scene:
//!   the legend says how many texels a square is.
//! - `mip-level`: the first 2D colour texture of each fixed-function draw replaced by a mip chain
//!   with one colour per level, drawn with REPLACE (blending off) through the scene's own sampler
//!   (the classic technique); other units, combiners and fog off.
//! - `tangent-frames`: T (red), B (green) and N (blue) segments at mesh vertices over the image;
//!   frames are the lecture's (`tangent_space::vertex_frames`) from normals and texcoord set 0.

use std::sync::Arc;

use softgpu::fragment::{FragmentOutput, FragmentStamp};
use softgpu::{
    Attribute, BlendComponent, BlendState, ClearCommand, ColorFormat, ColorMask, DepthState, FixedFunction,
    FragmentProgram, RenderState, Renderer, ShadedVertex, StencilState, TexEnv, TexEnvMode, Texture, TextureFormat,
    TextureTarget, Topology, VertexAttributes, VertexProgram,
};
use thiserror::Error;

use crate::font::text_mesh;
use crate::{Mesh, Scene, SceneError, Shared, Step};

/// What `render --show` draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Show {
    /// Fragments rasterized per pixel.
    Overdraw,
    /// The stencil buffer at the end of the frame.
    Stencil,
    /// The shadow maps' texel grid on the scene.
    ShadowTexels,
    /// The mipmap level each pixel samples.
    MipLevel,
    /// Tangent frames at the mesh vertices.
    TangentFrames,
}

impl Show {
    /// Every kind, in the order the help lists them.
    pub const ALL: [Show; 5] = [Show::Overdraw, Show::Stencil, Show::ShadowTexels, Show::MipLevel, Show::TangentFrames];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Show::Overdraw => "overdraw",
            Show::Stencil => "stencil",
            Show::ShadowTexels => "shadow-texels",
            Show::MipLevel => "mip-level",
            Show::TangentFrames => "tangent-frames",
        }
    }

    /// The kind named `name`.
    pub fn parse(name: &str) -> Option<Show> {
        Show::ALL.into_iter().find(|s| s.name() == name)
    }
}

/// Why a visualization could not be made.
#[derive(Debug, Error)]
pub enum VisualizeError {
    /// The visualization does not apply to the scene.
    #[error("--show {show}: scene '{scene}' {why}")]
    NotApplicable {
        /// The kind.
        show: &'static str,
        /// The scene.
        scene: String,
        /// Why.
        why: String,
    },
    /// Rendering failed.
    #[error(transparent)]
    Scene(#[from] SceneError),
}

/// A visualization: the image (RGBA8, row 0 at the top, legend included) and, for the counting
/// kinds, the value of each pixel (row 0 at the top): overdraw counts, signed stencil values, mip
/// levels (of the nearest level colour).
#[derive(Clone, Debug, PartialEq)]
pub struct Visualization {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The picture, top-down RGBA8.
    pub rgba: Vec<u8>,
    /// Per-pixel values, top-down, before the legend was drawn (overdraw, stencil, mip-level).
    pub values: Option<Vec<i64>>,
}

/// Renders `show` of `scene`.
pub fn visualize(scene: &Scene, show: Show, renderer: &Renderer) -> Result<Visualization, VisualizeError> {
    let not_applicable = |why: &str| VisualizeError::NotApplicable {
        show: show.name(),
        scene: scene.name.clone(),
        why: why.to_string(),
    };
    match show {
        Show::Overdraw => overdraw(scene, renderer, not_applicable),
        Show::Stencil => stencil(scene, renderer, not_applicable),
        Show::ShadowTexels => shadow_texels(scene, renderer, not_applicable),
        Show::MipLevel => mip_level(scene, renderer, not_applicable),
        Show::TangentFrames => tangent_frames(scene, renderer, not_applicable),
    }
}

/// Writes 1 into every channel: with additive blending the target counts fragments.
struct CountFragments;

impl FragmentProgram for CountFragments {
    fn varyings_read(&self) -> usize {
        0
    }

    fn shade(&self, _stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        out.color = [[1.0; softgpu::STAMP_LANES]; 4];
    }
}

/// The vertex stage and state of a main-target draw step, or `None` for other steps.
fn draw_of(scene: &Scene, step: &Step) -> Option<(usize, Shared<dyn VertexProgram + Send>, RenderState)> {
    match step {
        Step::Draw { mesh, program, state, .. } => {
            let vertex: Arc<dyn VertexProgram + Send> = Arc::new(scene.programs.get(*program)?.clone());
            Some((*mesh, Shared::new(vertex), *state))
        }
        Step::ProgramDraw { mesh, vertex, state, .. } | Step::SampledProgramDraw { mesh, vertex, state, .. } => {
            Some((*mesh, vertex.clone(), *state))
        }
        _ => None,
    }
}

fn overdraw(
    scene: &Scene,
    renderer: &Renderer,
    not_applicable: impl Fn(&str) -> VisualizeError,
) -> Result<Visualization, VisualizeError> {
    let count: Arc<dyn FragmentProgram + Send> = Arc::new(CountFragments);
    let count = Shared::new(count);
    let mut steps = vec![Step::Clear(ClearCommand { color: Some([0.0; 4]), ..Default::default() })];
    for step in &scene.steps {
        match step {
            Step::Pass(name) => steps.push(Step::Pass(name.clone())),
            _ => {
                if let Some((mesh, vertex, state)) = draw_of(scene, step) {
                    let state = RenderState {
                        alpha_test: Default::default(),
                        stencil: StencilState::default(),
                        depth: DepthState { test_enabled: false, write_enabled: false, ..Default::default() },
                        blend: BlendState::uniform(BlendComponent::ADDITIVE),
                        color_mask: ColorMask::ALL,
                        ..state
                    };
                    steps.push(Step::ProgramDraw { mesh, vertex, fragment: count.clone(), state });
                }
            }
        }
    }
    if !steps.iter().any(|s| matches!(s, Step::ProgramDraw { .. })) {
        return Err(not_applicable("draws nothing into its image"));
    }
    let mut counting = scene.clone();
    counting.framebuffer.color = Some(ColorFormat::Rgba32F);
    counting.steps = steps;
    let (target, _) = counting.render(renderer)?;
    let (w, h) = (target.width(), target.height());
    let bottom_up = target.read_rgba_f32_bottom_up().expect("a colour buffer");
    let values: Vec<i64> = top_down(&bottom_up, w, h).iter().map(|c| c[0].round() as i64).collect();
    let max = values.iter().copied().max().unwrap_or(0).max(1);
    let mut rgba: Vec<u8> = values.iter().flat_map(|&v| heat(v as f32 / max as f32)).collect();
    let mut legend = Legend::new(w, h);
    legend.text(&mut rgba, "OVERDRAW 0", [1.0; 4]);
    legend.ramp(&mut rgba, 60, heat);
    legend.text(&mut rgba, &format!("{max}"), [1.0; 4]);
    Ok(Visualization { width: w, height: h, rgba, values: Some(values) })
}

fn stencil(
    scene: &Scene,
    renderer: &Renderer,
    not_applicable: impl Fn(&str) -> VisualizeError,
) -> Result<Visualization, VisualizeError> {
    let bits = scene.framebuffer.stencil_bits;
    if bits == 0 {
        return Err(not_applicable("has no stencil buffer"));
    }
    let uses_stencil = scene.steps.iter().any(|s| draw_of(scene, s).is_some_and(|(_, _, state)| state.stencil.enabled));
    if !uses_stencil {
        return Err(not_applicable("does not use the stencil test in its image"));
    }
    let (target, _) = scene.render(renderer)?;
    let (w, h) = (target.width(), target.height());
    let stencil = target.read_stencil_bottom_up().expect("a stencil buffer");
    let signed = |v: u32| -> i64 {
        let v = v as i64;
        if bits < 32 && v >= 1 << (bits - 1) {
            v - (1 << bits)
        } else {
            v
        }
    };
    let values: Vec<i64> = top_down(&stencil, w, h).iter().map(|&v| signed(v)).collect();
    let image = target.read_rgba8_top_down();
    let mut rgba = Vec::with_capacity((w * h * 4) as usize);
    for (i, &v) in values.iter().enumerate() {
        if v == 0 {
            // The frame, dimmed to grey, where the count is zero.
            let g = image.as_ref().map_or(0.0, |px| {
                let p = &px[4 * i..4 * i + 4];
                (0.3 * p[0] as f32 + 0.59 * p[1] as f32 + 0.11 * p[2] as f32) * 0.35
            });
            rgba.extend_from_slice(&[g as u8, g as u8, g as u8, 255]);
        } else {
            rgba.extend_from_slice(&count_color(v));
        }
    }
    let mut present: Vec<i64> = values.iter().copied().filter(|&v| v != 0).collect();
    present.sort_unstable();
    present.dedup();
    let mut legend = Legend::new(w, h);
    legend.text(&mut rgba, "STENCIL", [1.0; 4]);
    for v in present.iter().take(8) {
        legend.swatch(&mut rgba, count_color(*v));
        legend.text(&mut rgba, &format!("{v}"), [1.0; 4]);
    }
    if present.is_empty() {
        legend.text(&mut rgba, "ALL 0", [1.0; 4]);
    }
    Ok(Visualization { width: w, height: h, rgba, values: Some(values) })
}

/// Checker squares across a shadow map's larger side in the shadow-texel visualization.
pub const SHADOW_CHECKER_SQUARES: u32 = 64;

/// Side in texels of a checker square of a `width`×`height` shadow map: the map's size over
/// [`SHADOW_CHECKER_SQUARES`], at least 1 (a 1024 map: 16 texels; 64 or less: every texel).
pub fn shadow_checker_texels(width: u32, height: u32) -> u32 {
    (width.max(height) / SHADOW_CHECKER_SQUARES).max(1)
}

fn shadow_texels(
    scene: &Scene,
    renderer: &Renderer,
    not_applicable: impl Fn(&str) -> VisualizeError,
) -> Result<Visualization, VisualizeError> {
    let mut checkered = scene.clone();
    let mut maps: Vec<(usize, u32, u32)> = Vec::new();
    checkered.steps.retain(|step| match step {
        Step::Offscreen(pass) if pass.depth => {
            maps.push((pass.texture, pass.framebuffer.width, pass.framebuffer.height));
            false
        }
        _ => true,
    });
    if maps.is_empty() {
        return Err(not_applicable("renders no shadow map (no depth pass into a texture)"));
    }
    maps.sort_unstable();
    maps.dedup_by_key(|m| m.0);
    for &(index, width, height) in &maps {
        let Some(original) = scene.textures.get(index) else {
            return Err(not_applicable(&format!("names shadow-map texture {index}, which it lacks")));
        };
        let format = if original.format().is_depth() { original.format() } else { TextureFormat::Depth24 };
        let faces = if original.target() == TextureTarget::Cube { 6 } else { 1 };
        let cell = shadow_checker_texels(width, height);
        let checker: Vec<[f32; 4]> = (0..width * height)
            .map(|i| {
                let (x, y) = (i % width / cell, i / width / cell);
                let z = if (x + y) % 2 == 0 { 0.0 } else { 1.0 };
                [z, z, z, 1.0]
            })
            .collect();
        let target = if faces == 6 { TextureTarget::Cube } else { TextureTarget::D2 };
        let mut texture = Texture::new(target, format, width, height, 1)
            .map_err(|e| not_applicable(&format!("has a shadow map that cannot be replaced: {e}")))?;
        for face in 0..faces {
            texture
                .upload_face(face, 0, &checker)
                .map_err(|e| not_applicable(&format!("has a shadow map that cannot be replaced: {e}")))?;
        }
        checkered.textures[index] = texture;
    }
    let (target, _) = checkered.render(renderer)?;
    let (w, h) = (target.width(), target.height());
    let mut rgba = target.read_rgba8_top_down().ok_or_else(|| not_applicable("has no colour buffer"))?;
    let (_, mw, mh) = maps[0];
    let mut legend = Legend::new(w, h);
    legend.text(&mut rgba, &format!("SQUARE = {0}X{0} TEXELS OF {mw}X{mh}", shadow_checker_texels(mw, mh)), [1.0; 4]);
    Ok(Visualization { width: w, height: h, rgba, values: None })
}

/// The colour of mip level `level` in the mip-level visualization (RGBA8).
pub fn level_color(level: u32) -> [u8; 4] {
    const COLORS: [[u8; 3]; 12] = [
        [230, 40, 40],
        [245, 150, 30],
        [240, 230, 40],
        [60, 200, 60],
        [40, 210, 210],
        [50, 90, 240],
        [150, 60, 230],
        [240, 60, 200],
        [255, 255, 255],
        [150, 150, 150],
        [120, 70, 30],
        [30, 100, 60],
    ];
    let c = COLORS[(level as usize).min(COLORS.len() - 1)];
    [c[0], c[1], c[2], 255]
}

fn mip_level(
    scene: &Scene,
    renderer: &Renderer,
    not_applicable: impl Fn(&str) -> VisualizeError,
) -> Result<Visualization, VisualizeError> {
    let mut coloured = scene.clone();
    let mut most_levels = 0;
    // One level-coloured copy per texture that a fixed-function draw samples as 2D.
    let mut replaced: Vec<Option<usize>> = vec![None; scene.textures.len()];
    for step in coloured.steps.iter_mut() {
        let Step::Draw { texturing: Some(texturing), state, .. } = step else { continue };
        let Some(unit_index) = texturing.units.iter().position(|u| {
            u.is_some_and(|u| {
                scene.textures.get(u.texture).is_some_and(|t| t.target() == TextureTarget::D2 && !t.format().is_depth())
            })
        }) else {
            continue;
        };
        let mut unit = texturing.units[unit_index].expect("found above");
        let texture_index = match replaced[unit.texture] {
            Some(i) => i,
            None => {
                let original = &scene.textures[unit.texture];
                let level0 = original.level(0, 0);
                let mut texture = Texture::new(TextureTarget::D2, TextureFormat::Rgba8, level0.width, level0.height, 1)
                    .map_err(|e| not_applicable(&format!("has a texture that cannot be replaced: {e}")))?;
                for level in 0..texture.levels() {
                    let l = texture.level(0, level);
                    let c = level_color(level).map(|v| v as f32 / 255.0);
                    let texels = vec![c; (l.width * l.height) as usize];
                    texture
                        .upload(0, level, &texels)
                        .map_err(|e| not_applicable(&format!("has a texture that cannot be replaced: {e}")))?;
                }
                most_levels = most_levels.max(texture.levels());
                coloured.textures.push(texture);
                replaced[unit.texture] = Some(coloured.textures.len() - 1);
                coloured.textures.len() - 1
            }
        };
        unit.texture = texture_index;
        unit.env = TexEnv { mode: TexEnvMode::Replace, ..unit.env };
        unit.shader = softgpu::TextureShader::Standard;
        texturing.units = vec![None; unit_index + 1];
        texturing.units[unit_index] = Some(unit);
        texturing.register_combiners = None;
        texturing.color_sum = false;
        texturing.fog = None;
        texturing.precision = softgpu::EnvPrecision::default();
        // The colour of the level, not a blend of passes.
        state.blend.enabled = false;
    }
    if most_levels == 0 {
        return Err(not_applicable(
            "has no fixed-function draw sampling a 2D colour texture (fragment programs, cube and depth maps are not \
             shown)",
        ));
    }
    let (target, _) = coloured.render(renderer)?;
    let (w, h) = (target.width(), target.height());
    let mut rgba = target.read_rgba8_top_down().ok_or_else(|| not_applicable("has no colour buffer"))?;
    let values: Vec<i64> = rgba
        .chunks(4)
        .map(|p| {
            (0..most_levels)
                .min_by_key(|&l| {
                    let c = level_color(l);
                    (0..3).map(|k| (c[k] as i32 - p[k] as i32).pow(2)).sum::<i32>()
                })
                .unwrap_or(0) as i64
        })
        .collect();
    let mut legend = Legend::new(w, h);
    legend.text(&mut rgba, "LEVEL", [1.0; 4]);
    for level in 0..most_levels.min(12) {
        legend.swatch(&mut rgba, level_color(level));
        legend.text(&mut rgba, &format!("{level}"), [1.0; 4]);
    }
    Ok(Visualization { width: w, height: h, rgba, values: Some(values) })
}

/// Most frames drawn per draw (vertices are taken at an even stride beyond that).
pub const MAX_FRAMES_PER_DRAW: usize = 160;

/// Window depth a frame segment is moved toward the eye, so that it passes LEQUAL against the
/// surface it starts on while nearer surfaces still hide it.
const FRAME_DEPTH_BIAS: f32 = 1e-4;

/// A triangle list of `mesh` (strips and fans unrolled).
fn triangle_list(mesh: &Mesh) -> Vec<u32> {
    let n = mesh.indices.as_ref().map_or(mesh.attributes.len(), |i| i.len());
    let index = |p: usize| mesh.indices.as_ref().map_or(p as u32, |i| i[p]);
    (0..mesh.topology.triangle_count(n)).flat_map(|t| mesh.topology.triangle(t).map(index)).collect()
}

fn tangent_frames(
    scene: &Scene,
    renderer: &Renderer,
    not_applicable: impl Fn(&str) -> VisualizeError,
) -> Result<Visualization, VisualizeError> {
    let (w, h) = (scene.framebuffer.width as f32, scene.framebuffer.height as f32);
    let mut quads: Vec<[f32; 4]> = Vec::new();
    let mut colors: Vec<[f32; 4]> = Vec::new();
    let mut drawn_meshes: Vec<(usize, usize)> = Vec::new();
    for step in &scene.steps {
        let Some((mesh_index, vertex, state)) = draw_of(scene, step) else { continue };
        if state.color_mask == ColorMask::NONE {
            continue;
        }
        let key = (mesh_index, Arc::as_ptr(&vertex.0) as *const () as usize);
        if drawn_meshes.contains(&key) {
            continue;
        }
        drawn_meshes.push(key);
        let Some(mesh) = scene.meshes.get(mesh_index) else { continue };
        let a = &mesh.attributes;
        let (Attribute::PerVertex(normals), Some(Attribute::PerVertex(uvs))) = (&a.normals, a.texcoords.first()) else {
            continue;
        };
        let count = a.len();
        let positions: Vec<[f32; 3]> = a.positions[..count]
            .iter()
            .map(|p| if p[3] != 0.0 { [p[0] / p[3], p[1] / p[3], p[2] / p[3]] } else { [p[0], p[1], p[2]] })
            .collect();
        let uv: Vec<[f32; 2]> = uvs[..count].iter().map(|t| [t[0], t[1]]).collect();
        let frames =
            softgpu_techniques::tangent_space::vertex_frames(&positions, &normals[..count], &uv, &triangle_list(mesh));
        let (lo, hi) = positions.iter().fold(([f32::MAX; 3], [f32::MIN; 3]), |(lo, hi), p| {
            (std::array::from_fn(|k| lo[k].min(p[k])), std::array::from_fn(|k| hi[k].max(p[k])))
        });
        let diagonal = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f32>().sqrt();
        let length = 0.05 * diagonal;
        let viewport = state.viewport.unwrap_or_else(|| softgpu::Viewport::full(w as u32, h as u32));
        let mut attributes: VertexAttributes = a.clone();
        let program = &*vertex.0;
        // Window x, y and depth of object point p given to vertex i.
        let window = |attributes: &mut VertexAttributes, i: usize, p: [f32; 3]| -> Option<[f32; 3]> {
            let saved = attributes.positions[i];
            attributes.positions[i] = [p[0], p[1], p[2], 1.0];
            let mut out = ShadedVertex::default();
            program.shade(attributes, i, &mut out);
            attributes.positions[i] = saved;
            let c = out.clip;
            if c.iter().any(|v| !v.is_finite()) || c[3] <= 1e-6 {
                return None;
            }
            let (x, y, z) = (c[0] / c[3], c[1] / c[3], (c[2] / c[3]).clamp(-1.0, 1.0));
            let depth = viewport.depth_near + (z + 1.0) * 0.5 * (viewport.depth_far - viewport.depth_near);
            Some([
                viewport.x + (x + 1.0) * 0.5 * viewport.width,
                viewport.y + (y + 1.0) * 0.5 * viewport.height,
                (depth - FRAME_DEPTH_BIAS).max(0.0),
            ])
        };
        let stride = count.div_ceil(MAX_FRAMES_PER_DRAW).max(1);
        for i in (0..count).step_by(stride) {
            let n = glam::Vec3::from(normals[i]).normalize_or_zero();
            let t4 = frames.tangents[i];
            let t = glam::Vec3::new(t4[0], t4[1], t4[2]).normalize_or_zero();
            let b = n.cross(t) * t4[3];
            let p = glam::Vec3::from(positions[i]);
            let Some(origin) = window(&mut attributes, i, positions[i]) else { continue };
            for (axis, color) in [(t, [1.0, 0.1, 0.1, 1.0]), (b, [0.1, 1.0, 0.1, 1.0]), (n, [0.2, 0.4, 1.0, 1.0])] {
                let Some(end) = window(&mut attributes, i, (p + axis * length).to_array()) else { continue };
                push_segment(&mut quads, &mut colors, origin, end, 0.6, color);
            }
        }
    }
    if quads.is_empty() {
        return Err(not_applicable(
            "has no mesh with per-vertex normals and texture coordinates (set 0) in its image to take frames from",
        ));
    }
    let mut overlay = scene.clone();
    let mut attributes = VertexAttributes::from_positions(quads);
    attributes.colors = Attribute::PerVertex(colors);
    overlay.meshes.push(Mesh { attributes, indices: None, topology: Topology::TriangleList });
    overlay.programs.push(window_program(w, h));
    let (mesh, program) = (overlay.meshes.len() - 1, overlay.programs.len() - 1);
    overlay.steps.push(Step::Pass("tangent-frames".into()));
    // Hidden by nearer surfaces of the frame's depth buffer (when it has one), never writing it.
    let depth = DepthState { test_enabled: true, compare: softgpu::CompareFunction::LessEqual, write_enabled: false };
    let state = RenderState { depth, ..Default::default() };
    overlay.steps.push(Step::Draw { mesh, program, state, texturing: None });
    let (target, _) = overlay.render(renderer)?;
    let (tw, th) = (target.width(), target.height());
    let mut rgba = target.read_rgba8_top_down().ok_or_else(|| not_applicable("has no colour buffer"))?;
    let mut legend = Legend::new(tw, th);
    legend.text(&mut rgba, "T", [1.0, 0.1, 0.1, 1.0]);
    legend.text(&mut rgba, "B", [0.1, 1.0, 0.1, 1.0]);
    legend.text(&mut rgba, "N", [0.2, 0.4, 1.0, 1.0]);
    Ok(Visualization { width: tw, height: th, rgba, values: None })
}

/// A fixed-function stage whose object space is window pixels (y up) of a `w`×`h` target, z the
/// window depth in [0, 1].
fn window_program(w: f32, h: f32) -> FixedFunction {
    // Object z maps to NDC 2z − 1 and so, through the default depth range, to window depth z.
    let depth = glam::Mat4::from_cols(
        glam::Vec4::X,
        glam::Vec4::Y,
        glam::Vec4::new(0.0, 0.0, -2.0, 0.0),
        glam::Vec4::new(0.0, 0.0, 1.0, 1.0),
    );
    FixedFunction {
        clip_from_eye: glam::Mat4::orthographic_rh_gl(0.0, w, 0.0, h, -1.0, 1.0) * depth,
        ..Default::default()
    }
}

/// A segment from `a` to `b` (window pixels) as a quad `half_width` pixels to each side.
fn push_segment(
    quads: &mut Vec<[f32; 4]>,
    colors: &mut Vec<[f32; 4]>,
    a: [f32; 3],
    b: [f32; 3],
    half_width: f32,
    color: [f32; 4],
) {
    let d = glam::Vec2::new(b[0] - a[0], b[1] - a[1]);
    let n = if d.length() > 1e-6 { d.normalize().perp() * half_width } else { glam::Vec2::new(half_width, 0.0) };
    let (a2, b2) = (glam::Vec2::new(a[0], a[1]), glam::Vec2::new(b[0], b[1]));
    for (p, z) in [(a2 - n, a[2]), (b2 - n, b[2]), (b2 + n, b[2]), (a2 - n, a[2]), (b2 + n, b[2]), (a2 + n, a[2])] {
        quads.push([p.x, p.y, z, 1.0]);
        colors.push(color);
    }
}

/// Rows of a bottom-up image, top row first.
fn top_down<T: Copy>(bottom_up: &[T], w: u32, h: u32) -> Vec<T> {
    (0..h as usize).rev().flat_map(|row| bottom_up[row * w as usize..(row + 1) * w as usize].iter().copied()).collect()
}

/// The heat palette at t in [0, 1]: black, blue, magenta, red, yellow, white.
fn heat(t: f32) -> [u8; 4] {
    const STOPS: [[f32; 3]; 6] =
        [[0.0, 0.0, 0.0], [0.1, 0.2, 0.9], [0.8, 0.1, 0.8], [0.95, 0.15, 0.1], [1.0, 0.9, 0.1], [1.0, 1.0, 1.0]];
    let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f32;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f32;
    let c: [f32; 3] = std::array::from_fn(|k| STOPS[i][k] + (STOPS[i + 1][k] - STOPS[i][k]) * f);
    [(c[0] * 255.0).round() as u8, (c[1] * 255.0).round() as u8, (c[2] * 255.0).round() as u8, 255]
}

/// The colour of a signed stencil count.
fn count_color(v: i64) -> [u8; 4] {
    const POSITIVE: [[u8; 3]; 5] = [[240, 80, 40], [250, 210, 40], [80, 220, 80], [40, 200, 230], [230, 70, 220]];
    const NEGATIVE: [[u8; 3]; 2] = [[60, 90, 250], [160, 80, 250]];
    let c = if v > 0 { POSITIVE[(v as usize - 1).min(4)] } else { NEGATIVE[((-v) as usize - 1).min(1)] };
    [c[0], c[1], c[2], 255]
}

/// A legend strip along the bottom of an image, filled left to right.
struct Legend {
    width: u32,
    height: u32,
    x: f32,
}

/// Legend strip height in pixels.
const LEGEND_HEIGHT: u32 = 11;

impl Legend {
    fn new(width: u32, height: u32) -> Self {
        Legend { width, height, x: 3.0 }
    }

    fn fill(&self, rgba: &mut [u8], x0: i32, y0: i32, x1: i32, y1: i32, color: [u8; 4]) {
        // (x, y) in window pixels, y up; the image is top-down.
        for y in y0.max(0)..y1.min(self.height as i32) {
            for x in x0.max(0)..x1.min(self.width as i32) {
                let i = ((self.height as i32 - 1 - y) as usize * self.width as usize + x as usize) * 4;
                rgba[i..i + 4].copy_from_slice(&color);
            }
        }
    }

    /// Darkens the strip behind the next `width` pixels.
    fn backdrop(&self, rgba: &mut [u8], width: f32) {
        let (x0, x1) = (self.x as i32 - 2, (self.x + width) as i32 + 2);
        for y in 0..(LEGEND_HEIGHT as i32).min(self.height as i32) {
            for x in x0.max(0)..x1.min(self.width as i32) {
                let i = ((self.height as i32 - 1 - y) as usize * self.width as usize + x as usize) * 4;
                for c in &mut rgba[i..i + 3] {
                    *c /= 4;
                }
            }
        }
    }

    fn text(&mut self, rgba: &mut [u8], text: &str, color: [f32; 4]) {
        let mesh = text_mesh(text, self.x, 2.0, 1.0, color);
        let width = crate::font::text_width(text, 1.0);
        self.backdrop(rgba, width);
        let c = color.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8);
        for quad in mesh.attributes.positions.chunks(6) {
            let (p0, p2) = (quad[0], quad[2]);
            self.fill(rgba, p0[0] as i32, p0[1] as i32, p2[0] as i32, p2[1] as i32, c);
        }
        self.x += width + 3.0;
    }

    fn swatch(&mut self, rgba: &mut [u8], color: [u8; 4]) {
        self.backdrop(rgba, 7.0);
        self.fill(rgba, self.x as i32, 2, self.x as i32 + 7, 9, color);
        self.x += 9.0;
    }

    fn ramp(&mut self, rgba: &mut [u8], width: u32, palette: impl Fn(f32) -> [u8; 4]) {
        self.backdrop(rgba, width as f32);
        for k in 0..width as i32 {
            let x = self.x as i32 + k;
            self.fill(rgba, x, 2, x + 1, 9, palette(k as f32 / (width - 1).max(1) as f32));
        }
        self.x += width as f32 + 3.0;
    }
}
