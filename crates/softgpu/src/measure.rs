//! Cost measurement beyond the counters: texture bytes by format per draw, and the optional
//! per-stage timing of the back end (clear, raster, fragment) that `Renderer::set_measure_stages`
//! turns on. Kept out of the hot loops: an unmeasured frame pays one branch per bin and one
//! snapshot of the fetch counters per draw and tile.

use std::time::{Duration, Instant};

use crate::backend::{finish_bin, shade_stamp, DrawContext, Scratch, TileTargets};
use crate::command::FragmentStage;
use crate::raster::rasterize;
use crate::setup::{PixelBounds, Plane, SetupTriangle};
use crate::stats::PassStats;
use crate::texturing::MAX_TEXTURE_UNITS;

/// The per-unit texel fetch counters of a pass before a draw.
pub(crate) type FetchSnapshot = [u64; MAX_TEXTURE_UNITS];

/// The fetch counters of `stats` now.
#[inline]
pub(crate) fn fetch_snapshot(stats: &PassStats) -> FetchSnapshot {
    let mut snapshot = [0; MAX_TEXTURE_UNITS];
    for (s, f) in snapshot.iter_mut().zip(&stats.texel_fetches) {
        *s = *f;
    }
    snapshot
}

/// Adds the texture bytes of the fetches a draw made since `before`: each unit's fetches times
/// its texture format's bytes per texel; a program's fetches (counted on unit 0) times the
/// program's [`crate::FragmentProgram::bytes_per_texel`].
#[inline]
pub(crate) fn add_texture_bytes(fragment: &FragmentStage<'_>, before: &FetchSnapshot, stats: &mut PassStats) {
    let fetched = |unit: usize| stats.texel_fetches.get(unit).copied().unwrap_or(0) - before[unit];
    let bytes = match fragment {
        FragmentStage::Color => 0,
        FragmentStage::Textured(stages) => stages
            .units
            .iter()
            .enumerate()
            .take(MAX_TEXTURE_UNITS)
            .filter_map(|(i, u)| u.as_ref().map(|u| fetched(i) * u.texture.format().bytes_per_texel() as u64))
            .sum(),
        FragmentStage::Program(program) => fetched(0) * program.bytes_per_texel() as u64,
    };
    stats.texture_bytes_read += bytes;
}

/// Runs `f`, adding its duration in milliseconds to `ms` when `measure` is on.
#[inline]
pub(crate) fn timed<R>(measure: bool, ms: &mut f64, f: impl FnOnce() -> R) -> R {
    if !measure {
        return f();
    }
    let start = Instant::now();
    let result = f();
    *ms += start.elapsed().as_secs_f64() * 1000.0;
    result
}

/// The renderer's bin loop with the stages timed: the time inside each stamp's fragment pipeline
/// is `fragment`, the rest of the bin (the stamp walk and coverage) is `raster`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn draw_bin_timed(
    ctx: &DrawContext<'_>,
    triangles: &[SetupTriangle],
    planes: &[Plane],
    bin: &[u32],
    region: &PixelBounds,
    targets: &mut TileTargets<'_>,
    scratch: &mut Scratch,
    stats: &mut PassStats,
) {
    let start = Instant::now();
    let mut fragment = Duration::ZERO;
    for &ti in bin {
        let tri = &triangles[ti as usize];
        rasterize(tri, region, |sx, sy, coverage| {
            let stamp = Instant::now();
            shade_stamp(ctx, tri, planes, targets, sx, sy, coverage, scratch, stats);
            fragment += stamp.elapsed();
        });
    }
    let finish = Instant::now();
    finish_bin(ctx, targets, scratch, stats);
    fragment += finish.elapsed();
    let total = start.elapsed();
    stats.stage_ms.fragment += fragment.as_secs_f64() * 1000.0;
    stats.stage_ms.raster += total.saturating_sub(fragment).as_secs_f64() * 1000.0;
}
