//! The back end's kernel for stencil-only draws (shadow volumes): no colour, stencil function
//! ALWAYS on both faces, a 24-bit depth test without depth writes. Each stamp is one pass of
//! whole-vector loops with lane masks kept as all-ones/all-zeros words from the depth comparison to
//! the stencil store; the general path's bits and counters.

use crate::backend::{stencil_bytes, stencil_operation_lanes, DepthTile, DrawContext, TileTargets, LANE_X, LANE_Y};
use crate::depth::d24_from_depth;
use crate::fragment::STAMP_LANES;
use crate::setup::SetupTriangle;
use crate::state::{CompareFunction, RenderState, StencilOperation};
use crate::stats::PassStats;
use crate::target::TILE_SIZE;

/// Whether a draw's state is one the kernel covers (besides writing no colour with early tests,
/// which [`DrawContext`] decides): the stencil test always passes, so only the depth test picks a
/// face's depth-fail or pass operation, and depth is never written.
pub(crate) fn covers(state: &RenderState) -> bool {
    state.stencil.enabled
        && state.depth.test_enabled
        && !state.depth.write_enabled
        && state.stencil.front.compare == CompareFunction::Always
        && state.stencil.back.compare == CompareFunction::Always
}

/// Per lane, all ones where `incoming FUNC stored` holds, else zero (the function chosen once per
/// stamp).
#[inline(always)]
fn compare_words(f: CompareFunction, incoming: &[u32; STAMP_LANES], stored: &[u32; STAMP_LANES]) -> [u32; STAMP_LANES] {
    #[inline(always)]
    fn run(a: &[u32; STAMP_LANES], b: &[u32; STAMP_LANES], test: impl Fn(u32, u32) -> bool) -> [u32; STAMP_LANES] {
        let mut out = [0u32; STAMP_LANES];
        for lane in 0..STAMP_LANES {
            out[lane] = (test(a[lane], b[lane]) as u32).wrapping_neg();
        }
        out
    }
    match f {
        CompareFunction::Never => [0; STAMP_LANES],
        CompareFunction::Less => run(incoming, stored, |a, b| a < b),
        CompareFunction::Equal => run(incoming, stored, |a, b| a == b),
        CompareFunction::LessEqual => run(incoming, stored, |a, b| a <= b),
        CompareFunction::Greater => run(incoming, stored, |a, b| a > b),
        CompareFunction::NotEqual => run(incoming, stored, |a, b| a != b),
        CompareFunction::GreaterEqual => run(incoming, stored, |a, b| a >= b),
        CompareFunction::Always => [u32::MAX; STAMP_LANES],
    }
}

/// Runs the depth test and the stencil operations of one covered stamp, with the counters of the
/// general path (`shade_stamp` with `depth_stencil`). Returns false, having done nothing, when
/// the tile's buffers are not a 24-bit depth and a stencil buffer.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn stamp(
    ctx: &DrawContext<'_>,
    tri: &SetupTriangle,
    t: &mut TileTargets<'_>,
    sx: i32,
    sy: i32,
    coverage: u16,
    stats: &mut PassStats,
) -> bool {
    let bits = t.stencil_bits;
    let (Some(DepthTile::D24(depth)), Some(stencil)) = (t.depth.as_mut(), t.stencil.as_mut()) else {
        return false;
    };
    let block = (((sy - t.y) as u32 / 4) * (TILE_SIZE / 4) + (sx - t.x) as u32 / 4) as usize;
    let base = block * STAMP_LANES;
    let covered: [u32; STAMP_LANES] = std::array::from_fn(|lane| ((coverage as u32 >> lane) & 1).wrapping_neg());

    // Window z and its 24-bit value, as `shade_stamp` computes them.
    let ox = sx as f32 + 0.5 - tri.ref_x;
    let oy = sy as f32 + 0.5 - tri.ref_y;
    let mut incoming = [0u32; STAMP_LANES];
    for lane in 0..STAMP_LANES {
        let z = tri.z.at(ox + LANE_X[lane], oy + LANE_Y[lane]);
        incoming[lane] = d24_from_depth(z.max(ctx.z_min).min(ctx.z_max));
    }
    let stored: &[u32; STAMP_LANES] = (&depth[base..base + STAMP_LANES]).try_into().unwrap();
    let tested = compare_words(ctx.state.depth.compare, &incoming, stored);
    let mut pass = [0u32; STAMP_LANES];
    let mut fail = [0u32; STAMP_LANES];
    for lane in 0..STAMP_LANES {
        pass[lane] = tested[lane] & covered[lane];
        fail[lane] = !tested[lane] & covered[lane];
    }
    let covered_n = coverage.count_ones() as u64;
    let pass_n = pass.iter().fold(0u32, |n, &w| n + (w & 1)) as u64;
    let fail_n = covered_n - pass_n;

    // Each outcome's operation from the stored values, merged into its lanes.
    let face = if tri.front_facing { &ctx.state.stencil.front } else { &ctx.state.stencil.back };
    let max = crate::stencil::max_value(bits);
    let write_mask = face.write_mask & max;
    let s: &mut [u32; STAMP_LANES] = (&mut stencil[base..base + STAMP_LANES]).try_into().unwrap();
    let values = *s;
    let mut merged = values;
    let mut writes = 0;
    for (op, selected, n) in [(face.depth_fail_op, &fail, fail_n), (face.pass_op, &pass, pass_n)] {
        if n == 0 || op == StencilOperation::Keep || write_mask == 0 {
            continue;
        }
        let updated = stencil_operation_lanes(op, &values, face.reference, bits, write_mask);
        for lane in 0..STAMP_LANES {
            merged[lane] = (merged[lane] & !selected[lane]) | (updated[lane] & selected[lane]);
        }
        writes += n;
    }
    *s = merged;

    let per_stencil = stencil_bytes(bits);
    stats.fragments_rasterized += covered_n;
    stats.bytes_read += covered_n * (per_stencil + 4);
    stats.depth_fail += fail_n;
    stats.fragments_early_rejected += fail_n;
    stats.stencil_writes += writes;
    stats.bytes_written += writes * per_stencil;
    stats.fragments_passed += pass_n;
    true
}
