//! The back end's kernel for stencil-only draws (shadow volumes): no colour, stencil function
//! ALWAYS on both faces, a 24-bit depth test without depth writes. Each stamp is one pass of
//! whole-vector loops with lane masks kept as all-ones/all-zeros words from the depth comparison to
//! the stencil store; the general path's bits and counters.

use crate::backend::{stencil_bytes, stencil_operation_lanes, DepthTile, DrawContext, TileTargets, LANE_X, LANE_Y};
use crate::depth::{d24_from_depth, D24_MAX};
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

/// `d24_from_depth(z.max(z_min).min(z_max))` for `0 ≤ z_min ≤ z_max ≤ 1`, with fewer operations:
/// the clamps as comparisons (NaN goes to `z_min`, as `f32::max` sends it; where they pick the
/// other of two equal zeros, the sign does not change the result), no saturation (the clamped value
/// is already in [0, 1]) and `round_ties_even` for the rounding that `d24_from_depth` builds from
/// adds (the same result: both round to nearest, ties to even, and values from 2^23 on are
/// integers).
#[inline(always)]
fn d24_clamped(z: f32, z_min: f32, z_max: f32) -> u32 {
    let z = if z > z_min { z } else { z_min };
    let z = if z < z_max { z } else { z_max };
    let v = (z * D24_MAX as f32).round_ties_even();
    // SAFETY: z is in [z_min, z_max] ⊂ [0, 1] and not NaN, so v is an integer in [0, 2^24 − 1] and
    // the conversion is exact.
    unsafe { v.to_int_unchecked::<i32>() as u32 }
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
    let (z_min, z_max) = (ctx.z_min, ctx.z_max);
    let mut incoming = [0u32; STAMP_LANES];
    if 0.0 <= z_min && z_min <= z_max && z_max <= 1.0 {
        for lane in 0..STAMP_LANES {
            incoming[lane] = d24_clamped(tri.z.at(ox + LANE_X[lane], oy + LANE_Y[lane]), z_min, z_max);
        }
    } else {
        for lane in 0..STAMP_LANES {
            let z = tri.z.at(ox + LANE_X[lane], oy + LANE_Y[lane]);
            incoming[lane] = d24_from_depth(z.max(z_min).min(z_max));
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamped_d24_is_d24_from_depth_of_the_clamped_value() {
        let specials = [0.0f32, -0.0, 1.0, 0.5, f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -1e-30, 1.0 + f32::EPSILON];
        let ranges = [(0.0f32, 1.0f32), (0.25, 0.75), (0.0, 0.0), (1.0, 1.0), (0.3, 0.3)];
        let mut seed = 0x9e37_79b9_u32;
        for (z_min, z_max) in ranges {
            let check = |z: f32| {
                let expected = d24_from_depth(z.max(z_min).min(z_max));
                assert_eq!(d24_clamped(z, z_min, z_max), expected, "z {z:e} in [{z_min}, {z_max}]");
            };
            specials.iter().for_each(|&z| check(z));
            // Every 24-bit step's neighbourhood near the ties, and random bit patterns.
            for k in (0..=D24_MAX).step_by(997) {
                let z = k as f32 / D24_MAX as f32;
                for z in [z, f32::from_bits(z.to_bits() + 1), f32::from_bits(z.to_bits().saturating_sub(1))] {
                    check(z);
                    check((k as f32 + 0.5) / D24_MAX as f32);
                }
            }
            for _ in 0..200_000 {
                seed ^= seed << 13;
                seed ^= seed >> 17;
                seed ^= seed << 5;
                check(f32::from_bits(seed));
                check(f32::from_bits(seed >> 2) * 4e-10);
            }
        }
    }
}
