//! `softgpu bench`: the SCENES.md benchmark scenes (and S6 of docs/bench/S6.md) timed through softgpu and, interleaved per scene in the same run, Mesa llvmpipe, each side in a process of its own; images compared by SCENES.md's rule.
//!
//! Per scene and protocol step (run × LP_NUM_THREADS setting), the command re-executes itself
//! twice with the hidden `--internal-side softgpu|llvmpipe`: the softgpu child sets the `bench-*`
//! built-in up once ([`BenchFrames`]), draws the warm-up frames, then times each frame as the
//! per-frame CPU work, every pass of [`softgpu_scene::Scene::render`] and the read-back of the
//! finished RGBA8 image into a linear buffer; the llvmpipe child runs the same protocol
//! ([`ref_gl::GlReference::time_bench`]) with `LP_NUM_THREADS` set as the step says (llvmpipe
//! reads it once, when OSMesa creates its screen, hence a process per setting). Each child
//! writes its times, its peak resident memory (VmHWM of /proc/self/status: that scene's side
//! alone), its last frame and FNV-1a hash to a temporary directory the parent reads back.
//! Without OSMesa the softgpu side still runs: the llvmpipe fields are `null`, a warning says
//! why, and the exit status is 0. docs/CLI-extensions.md documents the options and fields.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use ref_gl::bench_scenes::{compare_images, BenchScene};
use softgpu::Renderer;
use softgpu_scene::builtins::bench_frames::{builtin_of_id, BenchFrames, BENCH_SCENES};
use softgpu_scene::image::write_png_rgba8;

use crate::{pass_json, UserError};

/// The most timed or warm-up frames per scene.
pub(crate) const MAX_BENCH_FRAMES: u32 = 100_000;
/// The most protocol runs.
pub(crate) const MAX_BENCH_RUNS: u32 = 20;
/// The environment variable llvmpipe reads for its rasterizer threads.
const LP_NUM_THREADS: &str = "LP_NUM_THREADS";

/// The options of `softgpu bench`.
pub(crate) struct BenchOptions {
    pub json: Option<PathBuf>,
    pub png: Option<PathBuf>,
    pub scenes: Option<String>,
    pub size: Option<(u32, u32)>,
    pub frames: u32,
    pub warmup: u32,
    pub runs: Option<u32>,
    pub lp_threads: Option<String>,
    pub protocol: Option<String>,
    pub internal_side: Option<String>,
    pub internal_out: Option<PathBuf>,
}

/// One LP_NUM_THREADS setting of the llvmpipe child.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum LpThreads {
    /// Whatever this process's environment says (no `--lp-threads`).
    Inherit,
    /// Unset (llvmpipe uses a rasterizer thread per CPU).
    Unset,
    /// Set to this count.
    Count(u32),
}

impl LpThreads {
    /// The value llvmpipe sees, `None` when unset (or unset or unparsable in the environment).
    fn value(self) -> Option<u32> {
        match self {
            LpThreads::Inherit => std::env::var(LP_NUM_THREADS).ok().and_then(|v| v.trim().parse().ok()),
            LpThreads::Unset => None,
            LpThreads::Count(n) => Some(n),
        }
    }

    fn label(self) -> String {
        self.value().map_or("default".into(), |n| n.to_string())
    }

    fn apply(self, command: &mut Command) {
        match self {
            LpThreads::Inherit => {}
            LpThreads::Unset => {
                command.env_remove(LP_NUM_THREADS);
            }
            LpThreads::Count(n) => {
                command.env(LP_NUM_THREADS, n.to_string());
            }
        }
    }
}

/// `--lp-threads default,1`: each entry `default` (unset) or a count 1..=1024.
fn parse_lp_threads(text: &str) -> Result<Vec<LpThreads>, UserError> {
    let mut out = Vec::new();
    for part in text.split(',').map(str::trim) {
        let setting = match part {
            "default" | "unset" => LpThreads::Unset,
            n => match n.parse::<u32>() {
                Ok(n) if (1..=1024).contains(&n) => LpThreads::Count(n),
                _ => {
                    return Err(UserError(format!(
                        "--lp-threads: '{part}' is neither 'default' nor a thread count 1..=1024"
                    )))
                }
            },
        };
        if !out.contains(&setting) {
            out.push(setting);
        }
    }
    Ok(out)
}

/// The protocol steps: (runs, LP_NUM_THREADS settings) from `--protocol`, `--runs`,
/// `--lp-threads`.
fn protocol(options: &BenchOptions) -> Result<(u32, Vec<LpThreads>), UserError> {
    let (mut runs, mut lp) = (1, vec![LpThreads::Inherit]);
    match options.protocol.as_deref() {
        None => {}
        Some("full") => (runs, lp) = (2, vec![LpThreads::Unset, LpThreads::Count(1)]),
        Some(other) => {
            return Err(UserError(format!("--protocol: unknown protocol '{other}' (known: full)")));
        }
    }
    if let Some(n) = options.runs {
        if !(1..=MAX_BENCH_RUNS).contains(&n) {
            return Err(UserError(format!("--runs must be 1..={MAX_BENCH_RUNS} (got {n})")));
        }
        runs = n;
    }
    if let Some(text) = &options.lp_threads {
        lp = parse_lp_threads(text)?;
    }
    Ok((runs, lp))
}

/// What a child measured of one side of one scene.
#[derive(Clone, Debug, Default)]
struct SideResult {
    frame_ms: Vec<f64>,
    /// Per-frame CPU work of the softgpu side (empty for llvmpipe).
    cpu_ms: Vec<f64>,
    peak_mb: Option<f64>,
    hash: u64,
    image: Vec<u8>,
    /// softgpu only: worker threads and the `frame` counters of `stats`.
    threads: usize,
    counters: serde_json::Value,
}

/// One scene's results in one protocol step.
struct SceneResult {
    id: &'static str,
    run: u32,
    lp: LpThreads,
    width: u32,
    height: u32,
    frames: u32,
    softgpu: SideResult,
    /// The llvmpipe side, or why it is missing.
    llvmpipe: Result<SideResult, String>,
}

/// Median and minimum of `times` (not empty).
fn median_min(times: &[f64]) -> (f64, f64) {
    let mut sorted = times.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let median = if n % 2 == 1 { sorted[n / 2] } else { (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0 };
    (median, sorted[0])
}

/// FNV-1a (64 bit) of `bytes`, as SCENES.md reports each frame.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3))
}

/// This process's peak resident set (VmHWM) in MiB, where /proc tells it.
fn peak_resident_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.trim_start_matches("VmHWM:").trim().trim_end_matches("kB").trim().parse().ok()?;
    Some(kb / 1024.0)
}

/// The SCENES.md ids of `--scenes` (all of them by default), checked.
fn parse_scenes(scenes: Option<&str>) -> Result<Vec<&'static str>, UserError> {
    let known = || BENCH_SCENES.iter().map(|(id, _)| *id).collect::<Vec<_>>().join(", ");
    let Some(text) = scenes else {
        return Ok(BENCH_SCENES.iter().map(|(id, _)| *id).collect());
    };
    let mut ids = Vec::new();
    for part in text.split(',').map(str::trim) {
        let id = BENCH_SCENES
            .iter()
            .map(|(id, _)| *id)
            .find(|id| *id == part)
            .ok_or_else(|| UserError(format!("--scenes: unknown scene id '{part}' (known: {})", known())))?;
        if !ids.contains(&id) {
            ids.push(id);
        }
    }
    Ok(ids)
}

fn check_frames(flag: &str, n: u32, min: u32) -> Result<(), UserError> {
    if n < min || n > MAX_BENCH_FRAMES {
        return Err(UserError(format!("{flag} must be {min}..={MAX_BENCH_FRAMES} (got {n})")));
    }
    Ok(())
}

/// Runs the benchmark and prints its table; writes the JSON and PNGs when asked. With
/// `--internal-side`, runs one side of one scene as a child instead.
pub(crate) fn bench(options: BenchOptions, renderer: &Renderer) -> Result<(), UserError> {
    check_frames("--frames", options.frames, 1)?;
    check_frames("--warmup", options.warmup, 0)?;
    let ids = parse_scenes(options.scenes.as_deref())?;
    let (width, height) = options.size.unwrap_or((1280, 720));
    if let Some(side) = options.internal_side.as_deref() {
        let out =
            options.internal_out.as_deref().ok_or_else(|| UserError("--internal-side needs --internal-out".into()))?;
        let [id] = ids[..] else {
            return Err(UserError("--internal-side runs exactly one scene".into()));
        };
        return child_side(side, id, (width, height), &options, renderer, out);
    }
    let (runs, lp_settings) = protocol(&options)?;
    if let Some(dir) = &options.png {
        std::fs::create_dir_all(dir).map_err(|e| UserError(format!("{}: cannot create: {e}", dir.display())))?;
    }
    let reference = ref_gl::with_reference(|gl| gl.renderer_string()).map_err(|e| e.to_string());
    match &reference {
        Ok(name) => {
            eprintln!("llvmpipe: {name}");
            if lp_settings == [LpThreads::Inherit] {
                if let Ok(n) = std::env::var(LP_NUM_THREADS) {
                    eprintln!(
                        "note: LP_NUM_THREADS={n} is set; SCENES.md's figures leave it unset (a thread per core)"
                    );
                }
            }
        }
        Err(e) => eprintln!(
            "warning: llvmpipe is missing ({e}); timing softgpu only, the llvmpipe columns are empty (null in JSON)"
        ),
    }
    let scratch = std::env::temp_dir().join(format!("softgpu-bench-{}", std::process::id()));
    let mut results = Vec::new();
    eprintln!("{}", header());
    let outcome = (|| -> Result<(), UserError> {
        for run in 1..=runs {
            for (k, &lp) in lp_settings.iter().enumerate() {
                for &id in &ids {
                    let name = builtin_of_id(id).expect("a checked id");
                    let softgpu = run_child("softgpu", id, lp, &options, renderer, &scratch)
                        .map_err(|e| UserError(format!("{id}: {e}")))?;
                    let llvmpipe = match (&reference, BenchScene::from_name(name)) {
                        (Err(e), _) => Err(e.clone()),
                        (Ok(_), None) => Err(format!("ref-gl does not draw {name}")),
                        (Ok(_), Some(_)) => run_child("llvmpipe", id, lp, &options, renderer, &scratch),
                    };
                    if let (Ok(_), Err(e)) = (&reference, &llvmpipe) {
                        eprintln!("warning: {id}: llvmpipe failed: {e}");
                    }
                    let result = SceneResult { id, run, lp, width, height, frames: options.frames, softgpu, llvmpipe };
                    eprintln!("{}", row(&result));
                    if let (Some(dir), true) = (&options.png, run == 1 && k == 0) {
                        write_pngs(dir, &result)?;
                    }
                    results.push(result);
                }
            }
        }
        Ok(())
    })();
    let _ = std::fs::remove_dir_all(&scratch);
    outcome?;
    println!("{}", header());
    for r in &results {
        println!("{}", row(r));
    }
    if runs > 1 || lp_settings.len() > 1 {
        for line in determinism_summary(&ids, &results) {
            println!("{line}");
        }
    }
    if let Some(path) = &options.json {
        let json = serde_json::Value::Array(results.iter().map(result_json).collect());
        let text = serde_json::to_string_pretty(&json).expect("JSON values serialize");
        std::fs::write(path, text + "\n").map_err(|e| UserError(format!("{}: cannot write: {e}", path.display())))?;
    }
    Ok(())
}

/// Runs one side of scene `id` in a child process (this executable with `--internal-side`) and
/// reads its results back.
fn run_child(
    side: &str,
    id: &str,
    lp: LpThreads,
    options: &BenchOptions,
    renderer: &Renderer,
    scratch: &Path,
) -> Result<SideResult, String> {
    let dir = scratch.join(format!("{id}-{side}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: cannot create: {e}", dir.display()))?;
    let exe = std::env::current_exe().map_err(|e| format!("cannot find this executable: {e}"))?;
    let (width, height) = options.size.unwrap_or((1280, 720));
    let mut command = Command::new(exe);
    command.args(["bench", "--internal-side", side, "--scenes", id]);
    command.args(["--size", &format!("{width}x{height}")]);
    command.args(["--threads", &renderer.threads().to_string()]);
    command.args(["--frames", &options.frames.to_string(), "--warmup", &options.warmup.to_string()]);
    command.arg("--internal-out").arg(&dir);
    lp.apply(&mut command);
    let output = command.output().map_err(|e| format!("cannot start the {side} child: {e}"))?;
    let read = || -> Result<SideResult, String> {
        let text = std::fs::read_to_string(dir.join("result.json")).map_err(|e| format!("no result: {e}"))?;
        let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| format!("bad result: {e}"))?;
        if let Some(error) = v["error"].as_str() {
            return Err(error.to_string());
        }
        let times = |key: &str| -> Vec<f64> {
            v[key].as_array().map(|a| a.iter().filter_map(serde_json::Value::as_f64).collect()).unwrap_or_default()
        };
        let image = std::fs::read(dir.join("image.rgba")).map_err(|e| format!("no image: {e}"))?;
        Ok(SideResult {
            frame_ms: times("frame_ms"),
            cpu_ms: times("cpu_ms"),
            peak_mb: v["peak_mb"].as_f64(),
            hash: fnv1a(&image),
            image,
            threads: v["threads"].as_u64().unwrap_or(0) as usize,
            counters: v["counters"].clone(),
        })
    };
    let result = read();
    let _ = std::fs::remove_dir_all(&dir);
    match result {
        Ok(r) if output.status.success() && !r.frame_ms.is_empty() => Ok(r),
        Ok(_) | Err(_) if !output.status.success() => Err(format!(
            "the {side} child exited with {} ({})",
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        )),
        Ok(_) => Err(format!("the {side} child timed no frame")),
        Err(e) => Err(e),
    }
}

/// The child: one side of scene `id`, results written to `out` (result.json, image.rgba).
fn child_side(
    side: &str,
    id: &'static str,
    (width, height): (u32, u32),
    options: &BenchOptions,
    renderer: &Renderer,
    out: &Path,
) -> Result<(), UserError> {
    let name = builtin_of_id(id).expect("a checked id");
    let measured: Result<(serde_json::Value, Vec<u8>), String> = match side {
        "softgpu" => {
            let mut frames = BenchFrames::new(name, width, height)
                .ok_or_else(|| UserError(format!("{id}: {name} cannot be built at {width}x{height}")))?;
            let t = time_softgpu(&mut frames, renderer, options.warmup, options.frames)?;
            let json = serde_json::json!({
                "frame_ms": t.frame_ms,
                "cpu_ms": t.cpu_ms,
                "peak_mb": peak_resident_mb(),
                "threads": t.stats.threads,
                "counters": pass_json(&t.stats.total()),
            });
            Ok((json, t.image))
        }
        "llvmpipe" => match BenchScene::from_name(name) {
            None => Err(format!("ref-gl does not draw {name}")),
            Some(scene) => ref_gl::with_reference(|gl| {
                gl.time_bench(scene, width, height, options.warmup as usize, options.frames as usize)
            })
            .map_err(|e| e.to_string())
            .and_then(|r| r.map_err(|e| e.to_string()))
            .map(|t| {
                let json = serde_json::json!({ "frame_ms": t.frame_ms, "peak_mb": peak_resident_mb() });
                (json, t.last_frame.rgba)
            }),
        },
        other => return Err(UserError(format!("--internal-side: unknown side '{other}'"))),
    };
    let write = |path: PathBuf, bytes: &[u8]| {
        std::fs::write(&path, bytes).map_err(|e| UserError(format!("{}: cannot write: {e}", path.display())))
    };
    let json = match measured {
        Ok((json, image)) => {
            write(out.join("image.rgba"), &image)?;
            json
        }
        Err(error) => serde_json::json!({ "error": error }),
    };
    write(out.join("result.json"), json.to_string().as_bytes())
}

/// The softgpu side: `warmup` untimed frames, then `frames` timed ones (per-frame CPU work,
/// render, read-back). Returns the frame times, the per-frame CPU work's share of them, the last
/// image (top row first) and its statistics.
fn time_softgpu(
    frames: &mut BenchFrames,
    renderer: &Renderer,
    warmup: u32,
    timed: u32,
) -> Result<SoftgpuTiming, UserError> {
    // The caller's image buffer is allocated once and rewritten whole by every frame's read-back,
    // as llvmpipe's side copies each frame into OSMesa's client buffer at glFinish.
    let mut image = Vec::new();
    let mut one_frame = |image: &mut Vec<u8>| -> Result<(f64, softgpu::FrameStats), UserError> {
        let start = Instant::now();
        let scene = frames.next_frame();
        let cpu_ms = start.elapsed().as_secs_f64() * 1000.0;
        let (target, stats) = scene.render(renderer)?;
        if !renderer.read_rgba8_top_down_into(&target, image) {
            return Err(UserError("bench scene has no colour buffer".into()));
        }
        Ok((cpu_ms, stats))
    };
    for _ in 0..warmup {
        renderer.install(|| one_frame(&mut image))?;
    }
    let mut times = Vec::with_capacity(timed as usize);
    let mut cpu = Vec::with_capacity(timed as usize);
    let mut last = None;
    for _ in 0..timed {
        let start = Instant::now();
        // The whole frame as one job of the renderer's pool (see `Renderer::install`).
        let (cpu_ms, stats) = renderer.install(|| one_frame(&mut image))?;
        times.push(start.elapsed().as_secs_f64() * 1000.0);
        cpu.push(cpu_ms);
        last = Some(stats);
    }
    let stats = last.expect("at least one timed frame");
    Ok(SoftgpuTiming { frame_ms: times, cpu_ms: cpu, image, stats })
}

/// What [`time_softgpu`] measured.
struct SoftgpuTiming {
    frame_ms: Vec<f64>,
    cpu_ms: Vec<f64>,
    /// The last timed frame, top row first.
    image: Vec<u8>,
    stats: softgpu::FrameStats,
}

/// The llvmpipe figures and the comparison.
struct Compared {
    median: f64,
    min: f64,
    ratio: f64,
    images_match: bool,
    over_8: f64,
    over_2: f64,
}

fn compared(r: &SceneResult) -> Option<Compared> {
    let gl = r.llvmpipe.as_ref().ok()?;
    let (median, min) = median_min(&gl.frame_ms);
    let c = compare_images(&r.softgpu.image, &gl.image)?;
    let (softgpu_median, _) = median_min(&r.softgpu.frame_ms);
    Some(Compared {
        median,
        min,
        ratio: softgpu_median / median,
        images_match: c.images_match(),
        over_8: c.over_8,
        over_2: c.over_2,
    })
}

/// Triangles submitted per frame (every pass), from the softgpu counters.
fn triangles(r: &SceneResult) -> u64 {
    r.softgpu.counters["primitives_submitted"].as_u64().unwrap_or(0)
}

/// Million triangles per second at a median of `ms`.
fn mtri_per_s(triangles: u64, ms: f64) -> f64 {
    triangles as f64 / (ms / 1000.0) / 1e6
}

fn header() -> String {
    format!(
        "{:<9} {:>9} {:>7} {:>6} {:>3} {:>7} {:>11} {:>9} {:>12} {:>7} {:>6} {:>5} {:>7} {:>7} {:>8} {:>8}",
        "scene",
        "size",
        "threads",
        "frames",
        "run",
        "LP",
        "softgpu ms",
        "(min)",
        "llvmpipe ms",
        "(min)",
        "ratio",
        "match",
        "sg MB",
        "lp MB",
        "sg Mtri/s",
        "lp Mtri/s"
    )
}

fn row(r: &SceneResult) -> String {
    let (median, min) = median_min(&r.softgpu.frame_ms);
    let size = format!("{}x{}", r.width, r.height);
    let missing = || ("missing".to_string(), "-".to_string(), "-".to_string(), "-".to_string());
    let (gl_median, gl_min, ratio, matched) = match compared(r) {
        Some(c) => (
            format!("{:.2}", c.median),
            format!("{:.2}", c.min),
            format!("{:.2}", c.ratio),
            format!("{}", c.images_match),
        ),
        None => missing(),
    };
    let mb = |m: Option<f64>| m.map_or("-".to_string(), |m| format!("{m:.0}"));
    let gl = r.llvmpipe.as_ref().ok();
    let tris = triangles(r);
    let rate = |ms: f64| if tris == 0 { "-".to_string() } else { format!("{:.2}", mtri_per_s(tris, ms)) };
    format!(
        "{:<9} {:>9} {:>7} {:>6} {:>3} {:>7} {:>11.2} {:>9.2} {:>12} {:>7} {:>6} {:>5} {:>7} {:>7} {:>8} {:>8}",
        r.id,
        size,
        r.softgpu.threads,
        r.frames,
        r.run,
        r.lp.label(),
        median,
        min,
        gl_median,
        gl_min,
        ratio,
        matched,
        mb(r.softgpu.peak_mb),
        mb(gl.and_then(|g| g.peak_mb)),
        rate(median),
        gl.map_or("-".to_string(), |g| rate(median_min(&g.frame_ms).0)),
    )
}

/// Per scene: whether each side's last-frame hash is the same in every run and LP setting.
fn determinism_summary(ids: &[&str], results: &[SceneResult]) -> Vec<String> {
    let mut lines = vec!["hashes (FNV-1a of the last frame's RGBA, across runs and LP_NUM_THREADS):".to_string()];
    for id in ids {
        let of = |side: &dyn Fn(&SceneResult) -> Option<u64>| {
            let hashes: Vec<u64> = results.iter().filter(|r| r.id == *id).filter_map(side).collect();
            match hashes.first() {
                None => "-".to_string(),
                Some(h) if hashes.iter().all(|x| x == h) => format!("{h:016x} (all {} equal)", hashes.len()),
                Some(_) => format!("DIFFER ({} values)", hashes.len()),
            }
        };
        let softgpu = of(&|r| Some(r.softgpu.hash));
        let llvmpipe = of(&|r| r.llvmpipe.as_ref().ok().map(|g| g.hash));
        lines.push(format!("  {id:<9} softgpu {softgpu}  llvmpipe {llvmpipe}"));
    }
    lines
}

fn result_json(r: &SceneResult) -> serde_json::Value {
    let (median, min) = median_min(&r.softgpu.frame_ms);
    let c = compared(r);
    let gl = r.llvmpipe.as_ref().ok();
    let tris = triangles(r);
    serde_json::json!({
        "scene": r.id,
        "width": r.width,
        "height": r.height,
        "threads": r.softgpu.threads,
        "frames": r.frames,
        "softgpu_ms_median": median,
        "softgpu_ms_min": min,
        "llvmpipe_ms_median": c.as_ref().map(|c| c.median),
        "llvmpipe_ms_min": c.as_ref().map(|c| c.min),
        "ratio": c.as_ref().map(|c| c.ratio),
        "images_match": c.as_ref().map(|c| c.images_match),
        "diff_fraction_8": c.as_ref().map(|c| c.over_8),
        "diff_fraction_2": c.as_ref().map(|c| c.over_2),
        "counters": r.softgpu.counters,
        "run": r.run,
        "lp_num_threads": r.lp.value(),
        "hash_softgpu": format!("{:016x}", r.softgpu.hash),
        "hash_llvmpipe": gl.map(|g| format!("{:016x}", g.hash)),
        "softgpu_peak_mb": r.softgpu.peak_mb,
        "llvmpipe_peak_mb": gl.and_then(|g| g.peak_mb),
        "softgpu_cpu_ms_median": median_min(&r.softgpu.cpu_ms).0,
        "triangles": tris,
        "mtri_per_s": mtri_per_s(tris, median),
        "llvmpipe_mtri_per_s": c.as_ref().map(|c| mtri_per_s(tris, c.median)),
    })
}

fn write_pngs(dir: &Path, r: &SceneResult) -> Result<(), UserError> {
    let write = |side: &str, pixels: &[u8]| {
        let path = dir.join(format!("{}_{side}.png", r.id));
        write_png_rgba8(&path, r.width, r.height, pixels)
            .map_err(|e| UserError(format!("{}: cannot write: {e}", path.display())))
    };
    write("softgpu", &r.softgpu.image)?;
    if let Ok(gl) = &r.llvmpipe {
        write("llvmpipe", &gl.image)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median_min(&[3.0, 1.0, 2.0]), (2.0, 1.0));
        assert_eq!(median_min(&[4.0, 1.0, 3.0, 2.0]), (2.5, 1.0));
    }

    #[test]
    fn scene_ids_are_checked_and_deduplicated() {
        assert_eq!(parse_scenes(None).ok().map(|v| v.len()), Some(9));
        assert_eq!(parse_scenes(Some("S5, S0,S5")).ok(), Some(vec!["S5", "S0"]));
        let error = parse_scenes(Some("S0,S9")).expect_err("S9 is unknown").0;
        assert!(error.contains("'S9'") && error.contains("S1_2pass"), "{error}");
        assert!(parse_scenes(Some("")).is_err());
    }

    #[test]
    fn fnv1a_has_the_reference_values() {
        // The published FNV-1a 64 test vectors.
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn lp_thread_settings_are_parsed_and_checked() {
        assert_eq!(parse_lp_threads("default,1, 1").ok(), Some(vec![LpThreads::Unset, LpThreads::Count(1)]));
        let error = parse_lp_threads("default,0").expect_err("0 threads").0;
        assert!(error.contains("'0'"), "{error}");
        assert!(parse_lp_threads("two").is_err());
        assert_eq!(LpThreads::Count(1).value(), Some(1));
        assert_eq!(LpThreads::Unset.label(), "default");
    }

    #[test]
    fn peak_memory_is_read_from_proc() {
        if cfg!(target_os = "linux") {
            let mb = peak_resident_mb().expect("VmHWM on Linux");
            assert!(mb > 0.5 && mb < 1e6, "{mb}");
        }
    }
}
