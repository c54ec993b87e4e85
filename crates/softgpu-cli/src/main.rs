//! The `softgpu` command: render, list, gallery, info, stats, bench and view (contract: shared CLI.md).

mod bench;
mod view;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use softgpu::{FrameStats, PassStats, Renderer};
use softgpu_scene::builtin::{builtin_frame, builtins, is_animated_builtin};
use softgpu_scene::image::write_png_rgba8;
use softgpu_scene::image_io::write_exr_rgba32f;
use softgpu_scene::scene_file::{SceneDocument, MAX_FRAMES};
use softgpu_scene::visualize::{visualize, Show};
use softgpu_scene::Scene;

#[derive(Parser)]
#[command(name = "softgpu", version, about = "A software GPU: the lecture's real-time shading techniques on the CPU")]
struct Cli {
    #[command(subcommand)]
    command: Commands,
}

#[derive(Subcommand)]
enum Commands {
    /// Renders a scene to a PNG or EXR file, or an animation to numbered files.
    Render {
        /// A scene: a scene file (.toml), a model (.gltf, .glb, .obj) or builtin:NAME.
        scene: String,
        /// Output file (.png, or .exr for float targets); with --frames a pattern such as
        /// DIR/NAME_%04d.png.
        #[arg(short = 'o', long = "output")]
        output: PathBuf,
        /// Render an animation of N frames (frame k replaces %0Nd in the output name).
        #[arg(long)]
        frames: Option<u32>,
        /// Size as WxH (default: the scene's own size).
        #[arg(long)]
        size: Option<String>,
        /// Worker threads (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
        /// Write a visualization instead of the image (one frame, PNG), with a legend:
        /// overdraw (fragments rasterized per pixel, every draw counted with depth/stencil tests
        /// off, colour-masked passes included), stencil (the stencil buffer at the end of the frame,
        /// signed: shadow-volume counts), shadow-texels (each shadow map replaced by a depth checker of
        /// 64 squares across the map: its texel density on screen), mip-level (2D textures of
        /// fixed-function draws replaced by one colour per mipmap level), tangent-frames
        /// (T red, B green, N blue at mesh vertices over the image).
        #[arg(long, value_name = "KIND")]
        show: Option<String>,
    },
    /// Lists the built-in scenes, one `NAME<TAB>description` a line.
    List,
    /// Renders every built-in scene into DIR with an index.html.
    Gallery {
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Size as WxH (default: each scene's own size).
        #[arg(long)]
        size: Option<String>,
        /// Worker threads (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Describes a scene.
    Info {
        /// A scene: a scene file (.toml), a model (.gltf, .glb, .obj) or builtin:NAME.
        scene: String,
    },
    /// Renders a scene once and prints its pipeline statistics.
    Stats {
        /// A scene: a scene file (.toml), a model (.gltf, .glb, .obj) or builtin:NAME.
        scene: String,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Size as WxH.
        #[arg(long)]
        size: Option<String>,
        /// Worker threads (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Times the SCENES.md benchmark scenes through softgpu and Mesa llvmpipe, interleaved per scene.
    ///
    /// Prints a table (median and minimum ms of each side, their ratio, images_match by SCENES.md's
    /// rule). Without OSMesa (Debian: libosmesa6; or the library SOFTGPU_OSMESA names) softgpu is
    /// still timed, the llvmpipe columns are empty (null in JSON) and the exit status is 0.
    Bench {
        /// Write the results as a JSON array to FILE.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Write each side's last timed frame as DIR/<ID>_softgpu.png and DIR/<ID>_llvmpipe.png.
        #[arg(long)]
        png: Option<PathBuf>,
        /// SCENES.md ids, comma-separated (default: S0,S1,S1_2pass,S2a,S2b,S3,S4,S5).
        #[arg(long)]
        scenes: Option<String>,
        /// Size as WxH (default: 1280x720, the bench scenes' size).
        #[arg(long)]
        size: Option<String>,
        /// softgpu worker threads (default: one per core; llvmpipe keeps its default).
        #[arg(long)]
        threads: Option<usize>,
        /// Timed frames per scene and side.
        #[arg(long, default_value_t = 30)]
        frames: u32,
        /// Untimed warm-up frames per scene and side.
        #[arg(long, default_value_t = 5)]
        warmup: u32,
        /// Times the whole protocol runs (run1, run2, ...; default 1).
        #[arg(long)]
        runs: Option<u32>,
        /// LP_NUM_THREADS settings for llvmpipe, comma-separated: `default` (unset) or a count
        /// (default: this process's environment).
        #[arg(long)]
        lp_threads: Option<String>,
        /// `full`: SCENES.md's timing protocol, `--runs 2 --lp-threads default,1`.
        #[arg(long)]
        protocol: Option<String>,
        /// Internal: run one side (softgpu or llvmpipe) of one scene in this process.
        #[arg(long, hide = true)]
        internal_side: Option<String>,
        /// Internal: where the one side writes its results.
        #[arg(long, hide = true)]
        internal_out: Option<PathBuf>,
    },
    /// Shows a scene in a window in real time (X11: a desktop or Xvfb).
    ///
    /// Keys: Tab / PageDown next variant of the built-in's family, PageUp previous; S shadow volumes ↔
    /// shadow maps; B bias, F filter (PCF size), N normalization, Z stencil counting variants; arrows or
    /// drag orbit, +/- or wheel dolly, Home reset; L / K move the light; M texture filter; H HUD; P or F12 screenshot
    /// (softgpu-view-NNNN.png); Esc or Q quit.
    View {
        /// A scene: a scene file (.toml), a model (.gltf, .glb, .obj) or builtin:NAME.
        scene: String,
        /// Size as WxH (default: the scene's own size).
        #[arg(long)]
        size: Option<String>,
        /// After --frames frames, save the presented window buffer (read back from the X server) as
        /// this PNG and exit.
        #[arg(long)]
        screenshot: Option<PathBuf>,
        /// Frames to show before --screenshot.
        #[arg(long)]
        frames: Option<u32>,
        /// Comma-separated X key names (Tab, Left, p, ...) sent to the window through the X server
        /// after the first frame; they reach the same handler as typed keys.
        #[arg(long)]
        keys: Option<String>,
        /// Hide the HUD (frame time, counters, help).
        #[arg(long)]
        no_hud: bool,
        /// Worker threads (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
    },
}

/// A user error, printed as `error: ...` with exit status 1.
struct UserError(String);

impl<E: std::fmt::Display> From<E> for UserError {
    fn from(e: E) -> Self {
        UserError(e.to_string())
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(UserError(message)) => {
            eprintln!("error: {message}");
            ExitCode::from(1)
        }
    }
}

fn run(cli: Cli) -> Result<(), UserError> {
    match cli.command {
        Commands::Render { scene, output, frames, size, threads, show } => {
            let source = SceneSource::open(&scene)?;
            let size = parse_size(size.as_deref())?;
            let renderer = renderer(threads)?;
            if let Some(kind) = show {
                return render_visualization(&source.frame(size, 0)?, &kind, frames, &renderer, &output);
            }
            match frames {
                None => {
                    render_to_file(&source.frame(size, 0)?, &renderer, &output)?;
                }
                Some(frames) => render_animation(&source, size, frames, &renderer, &output)?,
            }
            Ok(())
        }
        Commands::List => {
            for b in builtins() {
                println!("{}\t{}", b.name, b.description);
            }
            Ok(())
        }
        Commands::Gallery { out, size, threads } => gallery(&out, parse_size(size.as_deref())?, threads),
        Commands::Info { scene } => {
            let scene = load_scene(&scene, None)?;
            println!("name: {}", scene.name);
            println!("size: {}x{}", scene.framebuffer.width, scene.framebuffer.height);
            println!("description: {}", scene.description);
            let mut passes: Vec<String> = Vec::new();
            for step in &scene.steps {
                match step {
                    softgpu_scene::Step::Pass(n) => passes.push(n.clone()),
                    softgpu_scene::Step::Offscreen(o) => passes.extend(o.steps.iter().filter_map(|s| match s {
                        softgpu_scene::Step::Pass(n) => Some(format!("{n} (offscreen)")),
                        _ => None,
                    })),
                    _ => {}
                }
            }
            println!("passes: {}", passes.join(", "));
            Ok(())
        }
        Commands::Bench {
            json,
            png,
            scenes,
            size,
            threads,
            frames,
            warmup,
            runs,
            lp_threads,
            protocol,
            internal_side,
            internal_out,
        } => {
            let size = parse_size(size.as_deref())?;
            let renderer = renderer(threads)?;
            let options = bench::BenchOptions {
                json,
                png,
                scenes,
                size,
                frames,
                warmup,
                runs,
                lp_threads,
                protocol,
                internal_side,
                internal_out,
            };
            bench::bench(options, &renderer)
        }
        Commands::View { scene, size, screenshot, frames, keys, no_hud, threads } => {
            let options =
                view::ViewOptions { scene, size: parse_size(size.as_deref())?, screenshot, frames, keys, no_hud };
            view::view(options, &renderer(threads)?)
        }
        Commands::Stats { scene, json, size, threads } => {
            let scene = load_scene(&scene, parse_size(size.as_deref())?)?;
            let mut renderer = renderer(threads)?;
            renderer.set_measure_stages(true);
            let (_, stats) = scene.render(&renderer)?;
            if json {
                println!("{}", stats_json(&scene, &stats));
            } else {
                print_stats_table(&scene, &stats);
            }
            Ok(())
        }
    }
}

fn renderer(threads: Option<usize>) -> Result<Renderer, UserError> {
    if threads == Some(0) {
        return Err(UserError("--threads must be at least 1 (got 0)".into()));
    }
    Ok(Renderer::new(threads.unwrap_or(0))?)
}

fn parse_size(size: Option<&str>) -> Result<Option<(u32, u32)>, UserError> {
    let Some(text) = size else {
        return Ok(None);
    };
    let bad =
        || UserError(format!("invalid --size '{text}': expected WxH with each side 1..={}", softgpu::MAX_TARGET_SIZE));
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if w == 0 || h == 0 || w > softgpu::MAX_TARGET_SIZE || h > softgpu::MAX_TARGET_SIZE {
        return Err(bad());
    }
    Ok(Some((w, h)))
}

/// Where a scene comes from: built-ins and models are one fixed scene; scene files build each
/// frame of their animation.
enum SceneSource {
    Builtin(String),
    Model(PathBuf),
    File(Box<SceneDocument>),
}

impl SceneSource {
    fn open(name: &str) -> Result<Self, UserError> {
        if let Some(builtin_name) = name.strip_prefix("builtin:") {
            if !builtins().iter().any(|b| b.name == builtin_name) {
                let names: Vec<&str> = builtins().iter().map(|b| b.name).collect();
                return Err(UserError(format!("unknown built-in scene '{builtin_name}'; known: {}", names.join(", "))));
            }
            return Ok(SceneSource::Builtin(builtin_name.to_string()));
        }
        let path = Path::new(name);
        if !path.exists() {
            return Err(UserError(format!("{name}: no such file")));
        }
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("gltf" | "glb" | "obj") => Ok(SceneSource::Model(path.to_path_buf())),
            Some("toml") => Ok(SceneSource::File(Box::new(SceneDocument::load(path)?))),
            _ => Err(UserError(format!(
                "{name}: unknown scene type (expected a scene file .toml, a model .gltf/.glb/.obj, or builtin:NAME)"
            ))),
        }
    }

    /// Frame `frame` at `size` (default: the scene's own).
    fn frame(&self, size: Option<(u32, u32)>, frame: u32) -> Result<Scene, UserError> {
        match self {
            SceneSource::Builtin(name) => builtin_frame(name, size, frame)
                .ok_or_else(|| UserError(format!("built-in scene '{name}' could not be built at this size"))),
            SceneSource::Model(path) => softgpu_scene::model::model_scene(path, size).map_err(UserError),
            SceneSource::File(document) => Ok(document.scene(size, frame)?),
        }
    }
}

fn load_scene(name: &str, size: Option<(u32, u32)>) -> Result<Scene, UserError> {
    SceneSource::open(name)?.frame(size, 0)
}

/// The output formats.
#[derive(Clone, Copy, PartialEq, Eq)]
enum OutputFormat {
    Png,
    Exr,
}

fn output_format(output: &Path) -> Result<OutputFormat, UserError> {
    match output.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("png") => Ok(OutputFormat::Png),
        Some("exr") => Ok(OutputFormat::Exr),
        _ => Err(UserError(format!("{}: output must be a .png or .exr file", output.display()))),
    }
}

fn render_to_file(scene: &Scene, renderer: &Renderer, output: &Path) -> Result<FrameStats, UserError> {
    let format = output_format(output)?;
    let (target, stats) = scene.render(renderer)?;
    let no_color = || UserError(format!("scene '{}' has no colour buffer to write", scene.name));
    let written = match format {
        OutputFormat::Png => {
            let pixels = target.read_rgba8_top_down().ok_or_else(no_color)?;
            write_png_rgba8(output, target.width(), target.height(), &pixels)
        }
        OutputFormat::Exr => {
            let bottom_up = target.read_rgba_f32_bottom_up().ok_or_else(no_color)?;
            let top_down: Vec<[f32; 4]> = bottom_up.chunks(target.width() as usize).rev().flatten().copied().collect();
            write_exr_rgba32f(output, target.width(), target.height(), &top_down)
        }
    };
    written.map_err(|e| UserError(format!("{}: cannot write: {e}", output.display())))?;
    Ok(stats)
}

/// `render --show KIND`: one frame's visualization as a PNG.
fn render_visualization(
    scene: &Scene,
    kind: &str,
    frames: Option<u32>,
    renderer: &Renderer,
    output: &Path,
) -> Result<(), UserError> {
    let names: Vec<&str> = Show::ALL.iter().map(|s| s.name()).collect();
    let show =
        Show::parse(kind).ok_or_else(|| UserError(format!("unknown --show '{kind}'; known: {}", names.join(", "))))?;
    if frames.is_some() {
        return Err(UserError("--show draws one frame; leave out --frames".into()));
    }
    if output_format(output)? != OutputFormat::Png {
        return Err(UserError(format!("{}: --show writes a .png file", output.display())));
    }
    let v = visualize(scene, show, renderer)?;
    write_png_rgba8(output, v.width, v.height, &v.rgba)
        .map_err(|e| UserError(format!("{}: cannot write: {e}", output.display())))
}

/// The file name of frame `frame` of `pattern`: its `%0Nd` (or `%d`) replaced by the number.
fn frame_path(pattern: &Path, frame: u32) -> Result<PathBuf, UserError> {
    let text = pattern.to_string_lossy();
    let bad = || {
        UserError(format!(
            "{}: with --frames the output needs a frame-number pattern such as NAME_%04d.png",
            pattern.display()
        ))
    };
    let start = text.find('%').ok_or_else(bad)?;
    let rest = &text[start + 1..];
    let end = rest.find('d').ok_or_else(bad)?;
    let spec = &rest[..end];
    let width: usize = if spec.is_empty() { 0 } else { spec.trim_start_matches('0').parse().map_err(|_| bad())? };
    if width > 12 || rest[end + 1..].contains('%') {
        return Err(bad());
    }
    Ok(PathBuf::from(format!("{}{:0width$}{}", &text[..start], frame, &rest[end + 1..])))
}

fn render_animation(
    source: &SceneSource,
    size: Option<(u32, u32)>,
    frames: u32,
    renderer: &Renderer,
    output: &Path,
) -> Result<(), UserError> {
    if frames == 0 || frames > MAX_FRAMES {
        return Err(UserError(format!("--frames must be 1..={MAX_FRAMES} (got {frames})")));
    }
    output_format(output)?;
    let first = frame_path(output, 0)?;
    if let Some(parent) = first.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| UserError(format!("{}: cannot create: {e}", parent.display())))?;
    }
    let progress = indicatif::ProgressBar::new(frames as u64);
    progress.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} frames, {elapsed} elapsed, {eta} left")
            .expect("a valid template"),
    );
    // Models and most built-ins do not move: build them once.
    let still = match source {
        SceneSource::File(_) => None,
        SceneSource::Builtin(name) if is_animated_builtin(name) => None,
        _ => Some(source.frame(size, 0)?),
    };
    for frame in 0..frames {
        let scene = match &still {
            Some(scene) => std::borrow::Cow::Borrowed(scene),
            None => std::borrow::Cow::Owned(source.frame(size, frame)?),
        };
        render_to_file(&scene, renderer, &frame_path(output, frame)?)?;
        progress.inc(1);
    }
    progress.finish_and_clear();
    Ok(())
}

fn gallery(out: &Path, size: Option<(u32, u32)>, threads: Option<usize>) -> Result<(), UserError> {
    std::fs::create_dir_all(out).map_err(|e| UserError(format!("{}: cannot create: {e}", out.display())))?;
    let renderer = renderer(threads)?;
    let mut rows = String::new();
    for b in builtins() {
        let scene = SceneSource::Builtin(b.name.to_string()).frame(size, 0)?;
        let stats = render_to_file(&scene, &renderer, &out.join(format!("{}.png", b.name)))?;
        let total = stats.total();
        eprintln!("{}: {} ms", b.name, format_ms(stats.wall_ms));
        rows.push_str(&format!(
            "<figure><img src=\"{name}.png\" alt=\"{name}\"><figcaption><b>{name}</b> — {desc}<br><small>\
             {tris} triangles, {frags} fragments rasterized, {passed} passed, {ms} ms</small>\n{table}</figcaption></figure>\n",
            name = b.name,
            desc = html_escape(b.description),
            tris = total.primitives_submitted,
            frags = total.fragments_rasterized,
            passed = total.fragments_passed,
            ms = format_ms(stats.wall_ms),
            table = gallery_stats_table(&stats),
        ));
    }
    let html = format!(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>softgpu gallery</title>\
         <style>body{{font-family:sans-serif;background:#222;color:#eee}}figure{{display:inline-block;\
         max-width:660px;vertical-align:top}}img{{image-rendering:pixelated}}table.stats{{font-size:11px;\
         border-collapse:collapse;margin-top:4px}}table.stats td,table.stats th{{padding:0 5px;text-align:right}}\
         table.stats td:first-child,table.stats th:first-child{{text-align:left}}table.stats tr.frame{{\
         border-top:1px solid #888;font-weight:bold}}</style></head><body>\n\
         <h1>softgpu gallery</h1>\n{rows}</body></html>\n"
    );
    std::fs::write(out.join("index.html"), html)
        .map_err(|e| UserError(format!("{}: cannot write index.html: {e}", out.display())))?;
    Ok(())
}

/// The compact per-pass statistics table of a gallery figure (the frame's totals last).
fn gallery_stats_table(stats: &FrameStats) -> String {
    let mut html = String::from(
        "<table class=\"stats\"><tr><th>pass</th><th>prims</th><th>rasterized</th><th>passed</th>\
         <th>texels</th><th>target MB r/w</th><th>texture MB</th><th>ms</th></tr>\n",
    );
    let total = stats.total();
    for (p, class) in stats.passes.iter().map(|p| (p, "")).chain([(&total, " class=\"frame\"")]) {
        html.push_str(&format!(
            "<tr{class}><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} / {}</td><td>{}</td><td>{}</td></tr>\n",
            html_escape(&p.name),
            p.primitives_submitted,
            p.fragments_rasterized,
            p.fragments_passed,
            p.texel_fetches.iter().sum::<u64>(),
            format_mb(p.bytes_read),
            format_mb(p.bytes_written),
            format_mb(p.texture_bytes_read),
            format_ms(p.ms),
        ));
    }
    html.push_str("</table>");
    html
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

fn format_ms(ms: f64) -> String {
    format!("{ms:.2}")
}

pub(crate) fn pass_json(p: &PassStats) -> serde_json::Value {
    serde_json::json!({
        "name": p.name,
        "primitives_submitted": p.primitives_submitted,
        "primitives_culled": p.primitives_culled,
        "primitives_clipped": p.primitives_clipped,
        "primitives_dropped": p.primitives_dropped,
        "fragments_rasterized": p.fragments_rasterized,
        "fragments_early_rejected": p.fragments_early_rejected,
        "fragments_shaded": p.fragments_shaded,
        "fragments_passed": p.fragments_passed,
        "depth_fail": p.depth_fail,
        "stencil_fail": p.stencil_fail,
        "fragments_discarded": p.fragments_discarded,
        "stencil_writes": p.stencil_writes,
        "blended_writes": p.blended_writes,
        "texel_fetches": p.texel_fetches,
        "dependent_fetches": p.dependent_fetches,
        "bytes_read": p.bytes_read,
        "bytes_written": p.bytes_written,
        "target_bytes_read": p.bytes_read,
        "target_bytes_written": p.bytes_written,
        "texture_bytes_read": p.texture_bytes_read,
        "ms": p.ms,
        "stage_ms": {
            "front_end": p.stage_ms.front_end,
            "clear": p.stage_ms.clear,
            "raster": p.stage_ms.raster,
            "fragment": p.stage_ms.fragment,
        },
    })
}

fn stats_json(scene: &Scene, stats: &FrameStats) -> serde_json::Value {
    serde_json::json!({
        "scene": scene.name,
        "width": scene.framebuffer.width,
        "height": scene.framebuffer.height,
        "threads": stats.threads,
        "tiles_per_worker": stats.tiles_per_worker,
        "passes": stats.passes.iter().map(pass_json).collect::<Vec<_>>(),
        "frame": pass_json(&stats.total()),
        "wall_ms": stats.wall_ms,
        "stages_measured": stats.stages_measured,
    })
}

fn print_stats_table(scene: &Scene, stats: &FrameStats) {
    println!(
        "scene {} {}x{}, {} threads, tiles per worker {:?}, {} ms",
        scene.name,
        scene.framebuffer.width,
        scene.framebuffer.height,
        stats.threads,
        stats.tiles_per_worker,
        format_ms(stats.wall_ms)
    );
    let mut rows: Vec<PassStats> = stats.passes.clone();
    rows.push(stats.total());
    let width = rows.iter().map(|p| p.name.len()).max().unwrap_or(4).max(5);
    println!(
        "{:<width$} {:>8} {:>7} {:>7} {:>10} {:>9} {:>10} {:>10} {:>10} {:>9} {:>9} {:>9}",
        "pass",
        "prims",
        "culled",
        "clipped",
        "rasterized",
        "early-rej",
        "shaded",
        "passed",
        "depth-fail",
        "stencil-w",
        "blended",
        "texels"
    );
    for p in &rows {
        println!(
            "{:<width$} {:>8} {:>7} {:>7} {:>10} {:>9} {:>10} {:>10} {:>10} {:>9} {:>9} {:>9}",
            p.name,
            p.primitives_submitted,
            p.primitives_culled,
            p.primitives_clipped,
            p.fragments_rasterized,
            p.fragments_early_rejected,
            p.fragments_shaded,
            p.fragments_passed,
            p.depth_fail,
            p.stencil_writes,
            p.blended_writes,
            p.texel_fetches.iter().sum::<u64>()
        );
    }
    println!();
    println!("bytes in MB (10^6); worker ms summed over workers, per stage:");
    println!(
        "{:<width$} {:>11} {:>11} {:>11} {:>10} {:>8} {:>8} {:>8} {:>9}",
        "pass", "target-read", "target-writ", "texture-rd", "front-end", "clear", "raster", "fragment", "ms"
    );
    for p in &rows {
        println!(
            "{:<width$} {:>11} {:>11} {:>11} {:>10} {:>8} {:>8} {:>8} {:>9}",
            p.name,
            format_mb(p.bytes_read),
            format_mb(p.bytes_written),
            format_mb(p.texture_bytes_read),
            format_ms(p.stage_ms.front_end),
            format_ms(p.stage_ms.clear),
            format_ms(p.stage_ms.raster),
            format_ms(p.stage_ms.fragment),
            format_ms(p.ms)
        );
    }
}

fn format_mb(bytes: u64) -> String {
    format!("{:.2}", bytes as f64 / 1e6)
}
