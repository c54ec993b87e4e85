//! raster-bench: times softgpu and Mesa llvmpipe (OSMesa) side by side on the same fill-rate and
//! small-triangle workloads, checks that their images match, and prints a table (and JSON).

use std::process::ExitCode;
use std::time::Instant;

use ref_gl::GlReference;
use softgpu::{
    BlendComponent, BlendState, ClearCommand, ColorMask, CompareFunction, DepthState, Framebuffer,
    FramebufferDescriptor, LightingState, RenderState, Renderer, StencilFaceState, StencilOperation, StencilState,
    Topology, MAX_TARGET_SIZE,
};
use softgpu_cases::{
    compare, output_of, Case, CaseCommand, CaseDraw, CaseOutput, CaseVertex, SoftgpuInputs, Tolerance,
};

const WARMUP: usize = 3;
/// Full-screen layers of the fill-rate workloads.
const LAYERS: usize = 8;
/// Cell of the small-triangle grid: two triangles of 10 px² each.
const CELL_W: u32 = 4;
const CELL_H: u32 = 5;

const USAGE: &str = "usage: raster-bench [--size WxH] [--frames N] [--threads N] [--json FILE]
  --size WxH     target size (default 1280x720)
  --frames N     timed frames per workload and side, after 3 warm-up frames (default 20)
  --threads N    softgpu worker threads (default: available cores); llvmpipe uses its own
                 default, or LP_NUM_THREADS when set
  --json FILE    also write the results as a JSON array
  --workloads A,B  run only these workloads
  --softgpu-only   time softgpu alone (for profiling); llvmpipe columns read 0";

struct Options {
    width: u32,
    height: u32,
    frames: usize,
    threads: usize,
    json: Option<String>,
    workloads: Option<Vec<String>>,
    softgpu_only: bool,
}

fn parse_args(args: &[String]) -> Result<Options, String> {
    let mut options =
        Options { width: 1280, height: 720, frames: 20, threads: 0, json: None, workloads: None, softgpu_only: false };
    let mut args = args.iter();
    while let Some(flag) = args.next() {
        let mut value = || args.next().ok_or_else(|| format!("{flag} needs a value\n{USAGE}"));
        match flag.as_str() {
            "--size" => {
                let v = value()?;
                let parsed =
                    v.split_once(['x', 'X']).and_then(|(w, h)| Some((w.parse::<u32>().ok()?, h.parse::<u32>().ok()?)));
                match parsed {
                    Some((w, h)) if (1..=MAX_TARGET_SIZE).contains(&w) && (1..=MAX_TARGET_SIZE).contains(&h) => {
                        options.width = w;
                        options.height = h;
                    }
                    _ => return Err(format!("--size {v}: expected WxH with sides in 1..={MAX_TARGET_SIZE}")),
                }
            }
            "--frames" => {
                let v = value()?;
                options.frames = match v.parse::<usize>() {
                    Ok(n) if n > 0 => n,
                    _ => return Err(format!("--frames {v}: expected a positive integer")),
                };
            }
            "--threads" => {
                let v = value()?;
                options.threads = match v.parse::<usize>() {
                    Ok(n) if n > 0 => n,
                    _ => return Err(format!("--threads {v}: expected a positive integer")),
                };
            }
            "--json" => options.json = Some(value()?.clone()),
            "--workloads" => options.workloads = Some(value()?.split(',').map(str::to_string).collect()),
            "--softgpu-only" => options.softgpu_only = true,
            other => return Err(format!("unrecognized argument {other:?}\n{USAGE}")),
        }
    }
    Ok(options)
}

// ---------------------------------------------------------------------------------------------
// Workloads.

/// One workload: a case plus the work it represents, counted from its geometry.
struct Workload {
    case: Case,
    triangles: u64,
    fragments: u64,
}

const IDENTITY: [f32; 16] = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];

/// Orthographic projection with object units = window pixels and window z = 0.5 − 0.5·z
/// (glOrtho(0, w, 0, h, -1, 1), column-major).
fn pixels(width: u32, height: u32) -> [f32; 16] {
    let (w, h) = (width as f32, height as f32);
    [2.0 / w, 0.0, 0.0, 0.0, 0.0, 2.0 / h, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, -1.0, -1.0, 0.0, 1.0]
}

fn vertex(x: f32, y: f32, z: f32, color: [f32; 4]) -> CaseVertex {
    CaseVertex { position: [x, y, z, 1.0], color, ..Default::default() }
}

/// An axis-aligned rectangle as two CCW triangles.
fn rect(x1: f32, y1: f32, z: f32, color: [f32; 4]) -> Vec<CaseVertex> {
    let v = |x, y| vertex(x, y, z, color);
    vec![v(0.0, 0.0), v(x1, 0.0), v(x1, y1), v(0.0, 0.0), v(x1, y1), v(0.0, y1)]
}

fn draw(
    state: RenderState,
    projection: [f32; 16],
    vertices: Vec<CaseVertex>,
    indices: Option<Vec<u32>>,
) -> CaseCommand {
    CaseCommand::Draw(CaseDraw {
        state,
        modelview: IDENTITY,
        projection,
        lighting: LightingState::default(),
        clip_planes: Vec::new(),
        topology: Topology::TriangleList,
        vertices,
        indices,
        texture_units: Vec::new(),
        ..Default::default()
    })
}

fn layer_color(k: usize, alpha: f32) -> [f32; 4] {
    let c = |n: usize| ((n * 37 + 23) % 256) as f32 / 255.0;
    [c(k), c(k + 3), c(k * 5 + 1), alpha]
}

fn clear() -> CaseCommand {
    CaseCommand::Clear(ClearCommand::all([0.1, 0.2, 0.3, 1.0], 1.0, 0))
}

fn incr_wrap_stencil() -> StencilState {
    StencilState::both(StencilFaceState { pass_op: StencilOperation::IncrementWrap, ..Default::default() })
}

fn case(name: &str, width: u32, height: u32, commands: Vec<CaseCommand>) -> Case {
    Case {
        name: format!("bench/{name}"),
        mechanism: "bench".into(),
        framebuffer: FramebufferDescriptor::rgba8_d24_s8(width, height),
        // Colour and stencil are compared exactly (depth is left out of the comparison).
        tolerance: Tolerance::Exact,
        textures: Vec::new(),
        commands,
    }
}

/// `LAYERS` full-screen quads with `state`; layer `k` (in draw order) at object z `z(k)`.
fn layers(name: &str, width: u32, height: u32, state: RenderState, alpha: f32, z: impl Fn(usize) -> f32) -> Workload {
    let p = pixels(width, height);
    let mut commands = vec![clear()];
    for k in 0..LAYERS {
        commands.push(draw(state, p, rect(width as f32, height as f32, z(k), layer_color(k, alpha)), None));
    }
    Workload {
        case: case(name, width, height, commands),
        triangles: 2 * LAYERS as u64,
        fragments: LAYERS as u64 * width as u64 * height as u64,
    }
}

/// A grid of `CELL_W`×`CELL_H` cells covering the target, two triangles a cell, indexed with
/// shared vertices; depth varies across the screen.
fn grid(name: &str, width: u32, height: u32, state: RenderState) -> Workload {
    let nx = width.div_ceil(CELL_W);
    let ny = height.div_ceil(CELL_H);
    let color = [0.25, 0.5, 0.75, 1.0];
    let mut vertices = Vec::with_capacity(((nx + 1) * (ny + 1)) as usize);
    for j in 0..=ny {
        for i in 0..=nx {
            let (x, y) = ((i * CELL_W) as f32, (j * CELL_H) as f32);
            let z = 0.5 * x / width as f32 - 0.25 * y / height as f32;
            vertices.push(vertex(x, y, z, color));
        }
    }
    let mut indices = Vec::with_capacity((nx * ny * 6) as usize);
    let at = |i: u32, j: u32| j * (nx + 1) + i;
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            indices.extend_from_slice(&[a, b, c, a, c, d]);
        }
    }
    let commands = vec![clear(), draw(state, pixels(width, height), vertices, Some(indices))];
    Workload {
        case: case(name, width, height, commands),
        triangles: 2 * nx as u64 * ny as u64,
        fragments: width as u64 * height as u64,
    }
}

fn workloads(width: u32, height: u32) -> Vec<Workload> {
    let depth_less = RenderState {
        depth: DepthState { test_enabled: true, compare: CompareFunction::Less, write_enabled: true },
        ..Default::default()
    };
    // Object z from −0.875 (window 0.9375) to 0.875 (window 0.0625): nearer with k.
    let near = |k: usize| -0.875 + 0.25 * k as f32;
    let stencil_only = RenderState {
        depth: DepthState { write_enabled: false, ..depth_less.depth },
        stencil: incr_wrap_stencil(),
        color_mask: ColorMask::NONE,
        ..Default::default()
    };
    let blend = RenderState { blend: BlendState::uniform(BlendComponent::OVER), ..Default::default() };
    let grid_stencil = RenderState { stencil: incr_wrap_stencil(), color_mask: ColorMask::NONE, ..depth_less };
    vec![
        layers("flat-fill", width, height, depth_less, 1.0, near),
        layers("early-z-reject", width, height, depth_less, 1.0, |k| near(LAYERS - 1 - k)),
        layers("stencil-only", width, height, stencil_only, 1.0, near),
        layers("blend-over", width, height, blend, 0.5, near),
        grid("small-triangles", width, height, depth_less),
        grid("small-triangles-stencil", width, height, grid_stencil),
        textured("bilinear", width, height, TexturedKind::Bilinear),
        textured("trilinear", width, height, TexturedKind::Trilinear),
        textured("combiner-chain-4", width, height, TexturedKind::CombinerChain),
        textured("dependent-offset", width, height, TexturedKind::Dependent),
    ]
}

/// Texturing workloads: 4 full-screen layers, blended OVER so each layer is shaded.
#[derive(Clone, Copy, PartialEq)]
enum TexturedKind {
    /// One 256² RGBA8 texture, LINEAR, about one texel per pixel.
    Bilinear,
    /// The same mipmapped, LINEAR_MIPMAP_LINEAR, minified about 2.5×.
    Trilinear,
    /// Four units of 64² textures combined: INTERPOLATE, ADD_SIGNED, MODULATE, DOT3_RGB.
    CombinerChain,
    /// An RG16_SNORM bump map offsetting a mipmapped texture (OFFSET_TEXTURE_2D); llvmpipe has no
    /// such stage, so softgpu runs alone.
    Dependent,
}

const TEXTURED_LAYERS: usize = 4;

fn textured(name: &str, width: u32, height: u32, kind: TexturedKind) -> Workload {
    use softgpu::{
        CombineFunction, CombineSource, CombineState, MagFilter, MinFilter, SamplerState, TexEnv, TexEnvMode,
        TextureFormat, TextureShader, TextureTarget,
    };
    use softgpu_cases::{CaseImage, CaseTexture, CaseTextureUnit};
    let texture = |format: TextureFormat, size: u32, seed: u32, mipmaps: bool| CaseTexture {
        target: TextureTarget::D2,
        format,
        width: size,
        height: size,
        depth: 1,
        images: vec![CaseImage {
            level: 0,
            face: 0,
            texels: (0..size * size)
                .map(|i| {
                    let (x, y) = ((i % size) as f32, (i / size) as f32);
                    let v = |k: f32| (0.5 + 0.5 * ((x * 0.21 + y * 0.13) * k + seed as f32).sin()).clamp(0.0, 1.0);
                    [v(1.0), v(1.7), v(2.3), 1.0]
                })
                .collect(),
        }],
        generate_mipmaps: mipmaps,
    };
    let linear = SamplerState { min_filter: MinFilter::Linear, mag_filter: MagFilter::Linear, ..Default::default() };
    let trilinear = SamplerState { min_filter: MinFilter::LinearMipmapLinear, ..Default::default() };
    let replace = TexEnv { mode: TexEnvMode::Replace, ..Default::default() };
    let unit = |texture: usize, sampler: SamplerState, env: TexEnv| CaseTextureUnit {
        texture: Some(texture),
        sampler,
        env,
        coords: Default::default(),
        shader: TextureShader::Standard,
    };
    let (textures, units, repeats): (Vec<CaseTexture>, Vec<CaseTextureUnit>, f32) = match kind {
        TexturedKind::Bilinear => {
            (vec![texture(TextureFormat::Rgba8, 256, 1, false)], vec![unit(0, linear, replace)], 1.0)
        }
        TexturedKind::Trilinear => {
            (vec![texture(TextureFormat::Rgba8, 256, 2, true)], vec![unit(0, trilinear, replace)], 2.5)
        }
        TexturedKind::CombinerChain => {
            use CombineSource::*;
            let chain = [
                CombineState {
                    rgb: CombineFunction::Interpolate,
                    rgb_sources: [Texture, PrimaryColor, Constant],
                    ..Default::default()
                },
                CombineState {
                    rgb: CombineFunction::AddSigned,
                    rgb_sources: [Previous, Texture, Constant],
                    ..Default::default()
                },
                CombineState {
                    rgb: CombineFunction::Modulate,
                    rgb_sources: [Previous, Texture, Constant],
                    ..Default::default()
                },
                CombineState {
                    rgb: CombineFunction::Dot3Rgb,
                    rgb_sources: [Previous, Texture, Constant],
                    ..Default::default()
                },
            ];
            (
                (0..4).map(|i| texture(TextureFormat::Rgba8, 64, 3 + i, false)).collect(),
                (0..4)
                    .map(|i| {
                        unit(
                            i,
                            linear,
                            TexEnv { mode: TexEnvMode::Combine(chain[i]), color: [0.5, 0.6, 0.7, 0.5], lod_bias: 0.0 },
                        )
                    })
                    .collect(),
                4.0,
            )
        }
        TexturedKind::Dependent => {
            let mut bump = texture(TextureFormat::Rg16Snorm, 64, 9, false);
            for t in &mut bump.images[0].texels {
                *t = [t[0] * 2.0 - 1.0, t[1] * 2.0 - 1.0, 0.0, 1.0];
            }
            let pass = TexEnv {
                mode: TexEnvMode::Combine(CombineState {
                    rgb: CombineFunction::Replace,
                    rgb_sources: [CombineSource::Previous; 3],
                    alpha: CombineFunction::Replace,
                    alpha_sources: [CombineSource::Previous; 3],
                    ..Default::default()
                }),
                ..Default::default()
            };
            let mut offset = unit(1, trilinear, replace);
            offset.shader = TextureShader::Offset2D { previous: 0, matrix: [0.02, 0.0, 0.0, 0.02] };
            (vec![bump, texture(TextureFormat::Rgba8, 256, 4, true)], vec![unit(0, linear, pass), offset], 2.5)
        }
    };
    let (w, h) = (width as f32, height as f32);
    let (sw, th) = (repeats * w / 256.0, repeats * h / 256.0);
    let mut commands = vec![clear()];
    let blend = RenderState { blend: BlendState::uniform(BlendComponent::OVER), ..Default::default() };
    for layer in 0..TEXTURED_LAYERS {
        let shift = layer as f32 * 0.37;
        let corners = [
            (0.0, 0.0, shift, shift),
            (w, 0.0, sw + shift, shift),
            (w, h, sw + shift, th + shift),
            (0.0, h, shift, th + shift),
        ];
        let vertices: Vec<CaseVertex> = [0, 1, 2, 0, 2, 3]
            .iter()
            .map(|&i| {
                let (x, y, s, t) = corners[i];
                CaseVertex {
                    position: [x, y, 0.0, 1.0],
                    color: [0.8, 0.7, 0.6, 0.6],
                    texcoords: vec![[s, t, 0.0, 1.0]; units.len()],
                    ..Default::default()
                }
            })
            .collect();
        commands.push(CaseCommand::Draw(CaseDraw {
            state: blend,
            projection: pixels(width, height),
            vertices,
            texture_units: units.clone(),
            ..Default::default()
        }));
    }
    let mut c = case(name, width, height, commands);
    c.textures = textures;
    // Filtering may differ by rounding; compare within 2/255 like the texturing reference cases.
    c.tolerance = Tolerance::EdgePixels { max_fraction: 0.001, max_channel_diff: 2, max_depth_diff: 8 };
    Workload {
        case: c,
        triangles: 2 * TEXTURED_LAYERS as u64,
        fragments: TEXTURED_LAYERS as u64 * width as u64 * height as u64,
    }
}

// ---------------------------------------------------------------------------------------------
// softgpu side: programs, vertex arrays and commands built once, only `Renderer::render` timed.

/// Times `frames` frames of `case` after `WARMUP`; returns ms per frame and the last frame's
/// output.
fn time_softgpu(case: &Case, renderer: &Renderer, frames: usize) -> Result<(Vec<f64>, CaseOutput), String> {
    let inputs = SoftgpuInputs::new(case)?;
    let stages = inputs.stages(case);
    let commands = inputs.commands(case, &stages);
    let mut target = Framebuffer::new(case.framebuffer).map_err(|e| format!("{}: {e}", case.name))?;
    let render = |target: &mut Framebuffer| {
        renderer.render(target, &commands).map_err(|e| format!("{}: softgpu: {e}", case.name))
    };
    for _ in 0..WARMUP {
        render(&mut target)?;
    }
    let mut times = Vec::with_capacity(frames);
    let mut last_stats = None;
    for _ in 0..frames {
        let start = Instant::now();
        let stats = render(&mut target)?;
        times.push(start.elapsed().as_secs_f64() * 1000.0);
        last_stats = Some(stats);
    }
    let output = output_of(&target, &last_stats.ok_or("no frames")?);
    Ok((times, output))
}

// ---------------------------------------------------------------------------------------------
// Reporting.

struct Row {
    workload: String,
    triangles: u64,
    fragments: u64,
    softgpu_median: f64,
    softgpu_min: f64,
    llvmpipe_median: f64,
    llvmpipe_min: f64,
    images_match: bool,
    differing_pixels: usize,
    samples_match: bool,
}

impl Row {
    fn ratio(&self) -> f64 {
        self.softgpu_median / self.llvmpipe_median
    }
}

fn median(times: &[f64]) -> f64 {
    let mut sorted = times.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    }
}

fn min(times: &[f64]) -> f64 {
    times.iter().copied().fold(f64::INFINITY, f64::min)
}

/// Millions per second of `count` items in `ms` milliseconds.
fn rate(count: u64, ms: f64) -> f64 {
    count as f64 / (ms * 1e3)
}

fn print_table(rows: &[Row]) {
    println!(
        "{:<24} {:>7} {:>6} | {:>9} {:>9} {:>8} {:>8} | {:>9} {:>9} {:>8} {:>8} | {:>6} | images",
        "workload",
        "tris",
        "Mfrag",
        "sg med ms",
        "sg min ms",
        "Mtri/s",
        "Mpix/s",
        "lp med ms",
        "lp min ms",
        "Mtri/s",
        "Mpix/s",
        "sg/lp",
    );
    println!("{}", "-".repeat(136));
    for r in rows {
        let images = if r.images_match {
            "match: yes".to_string()
        } else {
            format!("match: no ({} pixels differ)", r.differing_pixels)
        };
        let samples = if r.samples_match { "" } else { ", samples passed differ" };
        println!(
            "{:<24} {:>7} {:>6.2} | {:>9.3} {:>9.3} {:>8.2} {:>8.0} | {:>9.3} {:>9.3} {:>8.2} {:>8.0} | {:>6.2} | {images}{samples}",
            r.workload,
            r.triangles,
            r.fragments as f64 / 1e6,
            r.softgpu_median,
            r.softgpu_min,
            rate(r.triangles, r.softgpu_median),
            rate(r.fragments, r.softgpu_median),
            r.llvmpipe_median,
            r.llvmpipe_min,
            rate(r.triangles, r.llvmpipe_median),
            rate(r.fragments, r.llvmpipe_median),
            r.ratio(),
        );
    }
}

fn json(rows: &[Row], options: &Options, threads: usize) -> serde_json::Value {
    serde_json::Value::Array(
        rows.iter()
            .map(|r| {
                serde_json::json!({
                    "workload": r.workload,
                    "width": options.width,
                    "height": options.height,
                    "threads": threads,
                    "frames": options.frames,
                    "softgpu_ms_median": r.softgpu_median,
                    "softgpu_ms_min": r.softgpu_min,
                    "llvmpipe_ms_median": r.llvmpipe_median,
                    "llvmpipe_ms_min": r.llvmpipe_min,
                    "ratio": r.ratio(),
                    "triangles": r.triangles,
                    "fragments": r.fragments,
                    "images_match": r.images_match,
                })
            })
            .collect(),
    )
}

fn run(options: &Options) -> Result<(), String> {
    let mut gl = GlReference::open().map_err(|e| format!("cannot open OSMesa: {e}"))?;
    let renderer = Renderer::new(options.threads).map_err(|e| e.to_string())?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let lp_threads = match std::env::var("LP_NUM_THREADS") {
        Ok(v) => format!("LP_NUM_THREADS={v}"),
        Err(_) => "llvmpipe default (LP_NUM_THREADS unset)".to_string(),
    };
    println!("llvmpipe: {}", gl.renderer_string());
    println!("machine: {cores} cores");
    println!("softgpu threads: {}; llvmpipe threads: {lp_threads}", renderer.threads());
    println!(
        "target {}x{} RGBA8 + D24S8; {WARMUP} warm-up frames, {} timed frames per side",
        options.width, options.height, options.frames
    );
    println!(
        "sg = softgpu, lp = llvmpipe; rates from the median; sg/lp < 1: softgpu faster; \
         images: colour and stencil compared exactly"
    );
    println!();

    let mut rows = Vec::new();
    for workload in workloads(options.width, options.height) {
        let case = &workload.case;
        let name = case.name.trim_start_matches("bench/");
        if options.workloads.as_ref().is_some_and(|w| !w.iter().any(|n| n == name)) {
            continue;
        }
        let (sg_times, mut sg_output) = time_softgpu(case, &renderer, options.frames)?;
        let unsupported = case.commands.iter().any(|c| match c {
            CaseCommand::Draw(d) => d.texture_units.iter().any(|u| u.shader != softgpu::TextureShader::Standard),
            _ => false,
        });
        let (lp_times, mut lp_output) = if options.softgpu_only || unsupported {
            (vec![0.0], sg_output.clone())
        } else {
            let times =
                gl.time_case(case, WARMUP, options.frames).map_err(|e| format!("{}: llvmpipe: {e}", case.name))?;
            (times, gl.run(case).map_err(|e| format!("{}: llvmpipe: {e}", case.name))?)
        };
        // Colour and stencil only: depth interpolation may round differently.
        sg_output.depth = None;
        lp_output.depth = None;
        let comparison = compare(case, &sg_output, &lp_output);
        rows.push(Row {
            workload: case.name.trim_start_matches("bench/").to_string(),
            triangles: workload.triangles,
            fragments: workload.fragments,
            softgpu_median: median(&sg_times),
            softgpu_min: min(&sg_times),
            llvmpipe_median: median(&lp_times),
            llvmpipe_min: min(&lp_times),
            images_match: comparison.differing_pixels == 0,
            differing_pixels: comparison.differing_pixels,
            samples_match: comparison.samples_passed.0 == comparison.samples_passed.1,
        });
    }
    print_table(&rows);
    for r in &rows {
        println!(
            "{}: images match: {} ({} pixels differ)",
            r.workload,
            if r.images_match { "yes" } else { "no" },
            r.differing_pixels
        );
    }

    if let Some(path) = &options.json {
        let text =
            serde_json::to_string_pretty(&json(&rows, options, renderer.threads())).map_err(|e| e.to_string())?;
        std::fs::write(path, text + "\n").map_err(|e| format!("cannot write {path}: {e}"))?;
        println!("wrote {path}");
    }
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if matches!(args.first().map(String::as_str), Some("-h" | "--help" | "help")) {
        println!("{USAGE}");
        return ExitCode::SUCCESS;
    }
    match parse_args(&args).and_then(|options| run(&options)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
