//! `softgpu bench`: the SCENES.md benchmark scenes timed through softgpu and, interleaved per scene in the same run, Mesa llvmpipe; images compared by SCENES.md's rule.
//!
//! Per scene: the softgpu side sets the `bench-*` built-in up once ([`BenchFrames`]), draws the
//! warm-up frames, then times each frame as the per-frame CPU work, every pass of
//! [`softgpu_scene::Scene::render`] and the read-back of the finished RGBA8 image into a linear
//! buffer. Then the llvmpipe side runs the same protocol ([`ref_gl::GlReference::time_bench`]).
//! Without OSMesa the softgpu side still runs: the llvmpipe fields are `null`, a warning says why,
//! and the exit status is 0.

use std::path::{Path, PathBuf};
use std::time::Instant;

use ref_gl::bench_scenes::{compare_images, BenchScene, BenchTiming};
use softgpu::{FrameStats, Renderer};
use softgpu_scene::builtins::bench_frames::{builtin_of_id, BenchFrames, BENCH_SCENES};
use softgpu_scene::image::write_png_rgba8;

use crate::{pass_json, UserError};

/// The most timed or warm-up frames per scene.
pub(crate) const MAX_BENCH_FRAMES: u32 = 100_000;

/// The options of `softgpu bench`.
pub(crate) struct BenchOptions {
    pub json: Option<PathBuf>,
    pub png: Option<PathBuf>,
    pub scenes: Option<String>,
    pub size: Option<(u32, u32)>,
    pub frames: u32,
    pub warmup: u32,
}

/// One scene's results.
struct SceneResult {
    id: &'static str,
    width: u32,
    height: u32,
    threads: usize,
    frames: u32,
    softgpu_ms: Vec<f64>,
    softgpu_image: Vec<u8>,
    stats: FrameStats,
    /// The llvmpipe side, or why it is missing.
    llvmpipe: Result<BenchTiming, String>,
}

/// Median and minimum of `times` (not empty).
fn median_min(times: &[f64]) -> (f64, f64) {
    let mut sorted = times.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    let median = if n % 2 == 1 { sorted[n / 2] } else { (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0 };
    (median, sorted[0])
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

/// Runs the benchmark and prints its table; writes the JSON and PNGs when asked.
pub(crate) fn bench(options: BenchOptions, renderer: &Renderer) -> Result<(), UserError> {
    check_frames("--frames", options.frames, 1)?;
    check_frames("--warmup", options.warmup, 0)?;
    let ids = parse_scenes(options.scenes.as_deref())?;
    if let Some(dir) = &options.png {
        std::fs::create_dir_all(dir).map_err(|e| UserError(format!("{}: cannot create: {e}", dir.display())))?;
    }
    let reference = ref_gl::with_reference(|gl| gl.renderer_string()).map_err(|e| e.to_string());
    match &reference {
        Ok(name) => {
            eprintln!("llvmpipe: {name}");
            if let Ok(n) = std::env::var("LP_NUM_THREADS") {
                eprintln!("note: LP_NUM_THREADS={n} is set; SCENES.md's figures leave it unset (a thread per core)");
            }
        }
        Err(e) => eprintln!(
            "warning: llvmpipe is missing ({e}); timing softgpu only, the llvmpipe columns are empty (null in JSON)"
        ),
    }
    let mut results = Vec::new();
    for id in ids {
        let name = builtin_of_id(id).expect("a checked id");
        let (width, height) = options.size.unwrap_or((1280, 720));
        let mut frames = BenchFrames::new(name, width, height)
            .ok_or_else(|| UserError(format!("{id}: {name} cannot be built at {width}x{height}")))?;
        let (softgpu_ms, softgpu_image, stats) = time_softgpu(&mut frames, renderer, options.warmup, options.frames)?;
        let llvmpipe = match (&reference, BenchScene::from_name(name)) {
            (Err(e), _) => Err(e.clone()),
            (Ok(_), None) => Err(format!("ref-gl does not draw {name}")),
            (Ok(_), Some(scene)) => ref_gl::with_reference(|gl| {
                gl.time_bench(scene, width, height, options.warmup as usize, options.frames as usize)
            })
            .map_err(|e| e.to_string())
            .and_then(|r| r.map_err(|e| e.to_string())),
        };
        if let (Ok(_), Err(e)) = (&reference, &llvmpipe) {
            eprintln!("warning: {id}: llvmpipe failed: {e}");
        }
        let result = SceneResult {
            id,
            width,
            height,
            threads: stats.threads,
            frames: options.frames,
            softgpu_ms,
            softgpu_image,
            stats,
            llvmpipe,
        };
        eprintln!("{}", row(&result));
        if let Some(dir) = &options.png {
            write_pngs(dir, &result)?;
        }
        results.push(result);
    }
    println!("{}", header());
    for r in &results {
        println!("{}", row(r));
    }
    if let Some(path) = &options.json {
        let json = serde_json::Value::Array(results.iter().map(result_json).collect());
        let text = serde_json::to_string_pretty(&json).expect("JSON values serialize");
        std::fs::write(path, text + "\n").map_err(|e| UserError(format!("{}: cannot write: {e}", path.display())))?;
    }
    Ok(())
}

/// The softgpu side: `warmup` untimed frames, then `frames` timed ones (per-frame CPU work,
/// render, read-back). Returns the times, the last image (top row first) and its statistics.
fn time_softgpu(
    frames: &mut BenchFrames,
    renderer: &Renderer,
    warmup: u32,
    timed: u32,
) -> Result<(Vec<f64>, Vec<u8>, FrameStats), UserError> {
    let mut one_frame = || -> Result<(Vec<u8>, FrameStats), UserError> {
        let (target, stats) = frames.next_frame().render(renderer)?;
        let pixels =
            target.read_rgba8_top_down().ok_or_else(|| UserError("bench scene has no colour buffer".into()))?;
        Ok((pixels, stats))
    };
    for _ in 0..warmup {
        one_frame()?;
    }
    let mut times = Vec::with_capacity(timed as usize);
    let mut last = None;
    for _ in 0..timed {
        let start = Instant::now();
        let frame = one_frame()?;
        times.push(start.elapsed().as_secs_f64() * 1000.0);
        last = Some(frame);
    }
    let (pixels, stats) = last.expect("at least one timed frame");
    Ok((times, pixels, stats))
}

/// The llvmpipe figures and the comparison: (median, min, ratio, images_match, over 8, over 2).
struct Compared {
    median: f64,
    min: f64,
    ratio: f64,
    images_match: bool,
    over_8: f64,
    over_2: f64,
}

fn compared(r: &SceneResult) -> Option<Compared> {
    let timing = r.llvmpipe.as_ref().ok()?;
    let (median, min) = median_min(&timing.frame_ms);
    let c = compare_images(&r.softgpu_image, &timing.last_frame.rgba)?;
    let (softgpu_median, _) = median_min(&r.softgpu_ms);
    Some(Compared {
        median,
        min,
        ratio: softgpu_median / median,
        images_match: c.images_match(),
        over_8: c.over_8,
        over_2: c.over_2,
    })
}

fn header() -> String {
    format!(
        "{:<9} {:>9} {:>10} {:>9} {:>11} {:>11} {:>12} {:>7} {:>8} {:>8}",
        "scene", "size", "threads", "frames", "softgpu ms", "(min)", "llvmpipe ms", "(min)", "ratio", "match"
    )
}

fn row(r: &SceneResult) -> String {
    let (median, min) = median_min(&r.softgpu_ms);
    let size = format!("{}x{}", r.width, r.height);
    let (gl_median, gl_min, ratio, matched) = match compared(r) {
        Some(c) => (
            format!("{:.2}", c.median),
            format!("{:.2}", c.min),
            format!("{:.2}", c.ratio),
            format!("{}", c.images_match),
        ),
        None => ("missing".into(), "-".into(), "-".into(), "-".into()),
    };
    format!(
        "{:<9} {:>9} {:>10} {:>9} {:>11.2} {:>11.2} {:>12} {:>7} {:>8} {:>8}",
        r.id, size, r.threads, r.frames, median, min, gl_median, gl_min, ratio, matched
    )
}

fn result_json(r: &SceneResult) -> serde_json::Value {
    let (median, min) = median_min(&r.softgpu_ms);
    let c = compared(r);
    serde_json::json!({
        "scene": r.id,
        "width": r.width,
        "height": r.height,
        "threads": r.threads,
        "frames": r.frames,
        "softgpu_ms_median": median,
        "softgpu_ms_min": min,
        "llvmpipe_ms_median": c.as_ref().map(|c| c.median),
        "llvmpipe_ms_min": c.as_ref().map(|c| c.min),
        "ratio": c.as_ref().map(|c| c.ratio),
        "images_match": c.as_ref().map(|c| c.images_match),
        "diff_fraction_8": c.as_ref().map(|c| c.over_8),
        "diff_fraction_2": c.as_ref().map(|c| c.over_2),
        "counters": pass_json(&r.stats.total()),
    })
}

fn write_pngs(dir: &Path, r: &SceneResult) -> Result<(), UserError> {
    let write = |side: &str, pixels: &[u8]| {
        let path = dir.join(format!("{}_{side}.png", r.id));
        write_png_rgba8(&path, r.width, r.height, pixels)
            .map_err(|e| UserError(format!("{}: cannot write: {e}", path.display())))
    };
    write("softgpu", &r.softgpu_image)?;
    if let Ok(timing) = &r.llvmpipe {
        write("llvmpipe", &timing.last_frame.rgba)?;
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
        assert_eq!(parse_scenes(None).ok().map(|v| v.len()), Some(8));
        assert_eq!(parse_scenes(Some("S5, S0,S5")).ok(), Some(vec!["S5", "S0"]));
        let error = parse_scenes(Some("S0,S9")).expect_err("S9 is unknown").0;
        assert!(error.contains("'S9'") && error.contains("S1_2pass"), "{error}");
        assert!(parse_scenes(Some("")).is_err());
    }
}
