//! The `softgpu` command: render, list, gallery, info and stats (contract: shared CLI.md).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use softgpu::{FrameStats, PassStats, Renderer};
use softgpu_scene::builtin::{builtin, BUILTINS};
use softgpu_scene::image::write_png_rgba8;
use softgpu_scene::Scene;

#[derive(Parser)]
#[command(name = "softgpu", version, about = "A software GPU: the lecture's real-time shading techniques on the CPU")]
struct Cli {
    #[command(subcommand)]
    command: Commands,
}

#[derive(Subcommand)]
enum Commands {
    /// Renders a scene to a PNG file.
    Render {
        /// A scene: builtin:NAME.
        scene: String,
        /// Output file (.png).
        #[arg(short = 'o', long = "output")]
        output: PathBuf,
        /// Size as WxH (default: the scene's own size).
        #[arg(long)]
        size: Option<String>,
        /// Worker threads (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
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
        /// A scene: builtin:NAME.
        scene: String,
    },
    /// Renders a scene once and prints its pipeline statistics.
    Stats {
        /// A scene: builtin:NAME.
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
        Commands::Render { scene, output, size, threads } => {
            let scene = load_scene(&scene, parse_size(size.as_deref())?)?;
            let renderer = renderer(threads)?;
            render_to_png(&scene, &renderer, &output)?;
            Ok(())
        }
        Commands::List => {
            for b in BUILTINS {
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
            let passes: Vec<&str> = scene
                .steps
                .iter()
                .filter_map(|s| match s {
                    softgpu_scene::Step::Pass(n) => Some(n.as_str()),
                    _ => None,
                })
                .collect();
            println!("passes: {}", passes.join(", "));
            Ok(())
        }
        Commands::Stats { scene, json, size, threads } => {
            let scene = load_scene(&scene, parse_size(size.as_deref())?)?;
            let renderer = renderer(threads)?;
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

fn load_scene(name: &str, size: Option<(u32, u32)>) -> Result<Scene, UserError> {
    if let Some(builtin_name) = name.strip_prefix("builtin:") {
        return builtin(builtin_name, size).ok_or_else(|| {
            let names: Vec<&str> = BUILTINS.iter().map(|b| b.name).collect();
            UserError(format!("unknown built-in scene '{builtin_name}'; known: {}", names.join(", ")))
        });
    }
    let path = Path::new(name);
    if !path.exists() {
        return Err(UserError(format!("{name}: no such file")));
    }
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("gltf" | "glb" | "obj") => softgpu_scene::model::model_scene(path, size).map_err(UserError),
        _ => Err(UserError(format!(
            "{name}: scene files (.toml) are not supported yet; models (.gltf, .glb, .obj) and builtin:NAME are"
        ))),
    }
}

fn render_to_png(scene: &Scene, renderer: &Renderer, output: &Path) -> Result<FrameStats, UserError> {
    match output.extension().and_then(|e| e.to_str()) {
        Some(ext) if ext.eq_ignore_ascii_case("png") => {}
        _ => return Err(UserError(format!("{}: output must be a .png file", output.display()))),
    }
    let (target, stats) = scene.render(renderer)?;
    let pixels = target
        .read_rgba8_top_down()
        .ok_or_else(|| UserError(format!("scene '{}' has no colour buffer to write", scene.name)))?;
    write_png_rgba8(output, target.width(), target.height(), &pixels)
        .map_err(|e| UserError(format!("{}: cannot write: {e}", output.display())))?;
    Ok(stats)
}

fn gallery(out: &Path, size: Option<(u32, u32)>, threads: Option<usize>) -> Result<(), UserError> {
    std::fs::create_dir_all(out).map_err(|e| UserError(format!("{}: cannot create: {e}", out.display())))?;
    let renderer = renderer(threads)?;
    let mut rows = String::new();
    for b in BUILTINS {
        let scene = builtin(b.name, size).expect("listed built-ins exist");
        let stats = render_to_png(&scene, &renderer, &out.join(format!("{}.png", b.name)))?;
        let total = stats.total();
        eprintln!("{}: {} ms", b.name, format_ms(stats.wall_ms));
        rows.push_str(&format!(
            "<figure><img src=\"{name}.png\" alt=\"{name}\"><figcaption><b>{name}</b> — {desc}<br><small>\
             {tris} triangles, {frags} fragments rasterized, {passed} passed, {ms} ms</small></figcaption></figure>\n",
            name = b.name,
            desc = html_escape(b.description),
            tris = total.primitives_submitted,
            frags = total.fragments_rasterized,
            passed = total.fragments_passed,
            ms = format_ms(stats.wall_ms),
        ));
    }
    let html = format!(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>softgpu gallery</title>\
         <style>body{{font-family:sans-serif;background:#222;color:#eee}}figure{{display:inline-block;\
         max-width:660px;vertical-align:top}}img{{image-rendering:pixelated}}</style></head><body>\n\
         <h1>softgpu gallery</h1>\n{rows}</body></html>\n"
    );
    std::fs::write(out.join("index.html"), html)
        .map_err(|e| UserError(format!("{}: cannot write index.html: {e}", out.display())))?;
    Ok(())
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

fn format_ms(ms: f64) -> String {
    format!("{ms:.2}")
}

fn pass_json(p: &PassStats) -> serde_json::Value {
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
        "ms": p.ms,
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
    println!(
        "{:<16} {:>8} {:>7} {:>7} {:>10} {:>9} {:>10} {:>10} {:>9} {:>9} {:>9} {:>8}",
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
        "ms"
    );
    let mut rows: Vec<PassStats> = stats.passes.clone();
    rows.push(stats.total());
    for p in &rows {
        println!(
            "{:<16} {:>8} {:>7} {:>7} {:>10} {:>9} {:>10} {:>10} {:>9} {:>9} {:>9} {:>8}",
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
            format_ms(p.ms)
        );
    }
}
