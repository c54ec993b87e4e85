//! Coverage: walks a set-up triangle over one tile in 4×4 stamps and yields each stamp's
//! 16-bit coverage mask (bit i = lane i, lanes as in [`crate::target::LANE_XY`]).
//!
//! 16×16 blocks, then their stamps, are first tested at their corners against each edge: blocks and
//! stamps wholly outside an edge are skipped, edges that hold for a whole block or stamp are not
//! evaluated below it.

use crate::setup::{PixelBounds, SetupTriangle, SUBPIXEL_ONE};
use crate::target::LANE_XY;

/// The mask of the stamp lanes for which `test(lane)` holds: each lane selects its own bit and the
/// bits are ORed together (measured 2 % faster on S1 than shifting each lane's bool into a running
/// u16; gathering one byte per lane by multiplication was slower).
#[inline(always)]
pub fn lane_mask(test: impl Fn(usize) -> bool) -> u16 {
    let mut bits = [0u32; 16];
    for (lane, bit) in bits.iter_mut().enumerate() {
        *bit = if test(lane) { 1 << lane } else { 0 };
    }
    bits.iter().fold(0, |m, b| m | b) as u16
}

/// Lane masks of a stamp's pixel columns `lo..=hi` (`[lo][hi]`, empty when lo > hi).
const COLUMN_RANGE_MASKS: [[u16; 4]; 4] = lane_range_masks(0);
/// Lane masks of a stamp's pixel rows `lo..=hi`.
const ROW_RANGE_MASKS: [[u16; 4]; 4] = lane_range_masks(1);

/// Per (lo, hi), the lanes whose x (`axis` 0) or y (`axis` 1) offset lies in lo..=hi.
const fn lane_range_masks(axis: usize) -> [[u16; 4]; 4] {
    let mut masks = [[0u16; 4]; 4];
    let mut lane = 0;
    while lane < 16 {
        let offset = if axis == 0 { LANE_XY[lane].0 } else { LANE_XY[lane].1 } as usize;
        let mut lo = 0;
        while lo <= offset {
            let mut hi = offset;
            while hi < 4 {
                masks[lo][hi] |= 1 << lane;
                hi += 1;
            }
            lo += 1;
        }
        lane += 1;
    }
    masks
}

/// Lane mask of the lanes whose pixel lies inside `bounds`, for the stamp at (sx, sy).
#[inline(always)]
pub fn bounds_mask(sx: i32, sy: i32, bounds: &PixelBounds) -> u16 {
    // The columns and rows of the stamp inside the bounds, as offsets 0..=3.
    let (x0, x1) = ((bounds.min_x - sx).max(0), (bounds.max_x - sx).min(3));
    let (y0, y1) = ((bounds.min_y - sy).max(0), (bounds.max_y - sy).min(3));
    if x0 > x1 || y0 > y1 {
        return 0;
    }
    COLUMN_RANGE_MASKS[x0 as usize][x1 as usize] & ROW_RANGE_MASKS[y0 as usize][y1 as usize]
}

/// Coverage of the stamp whose lower-left pixel is (sx, sy).
#[inline(always)]
pub fn stamp_coverage(tri: &SetupTriangle, sx: i32, sy: i32) -> u16 {
    let mut mask = 0xffffu16;
    for edge in &tri.edges {
        let e0 = edge.at_pixel_center(sx, sy);
        let step_x = edge.a * SUBPIXEL_ONE;
        let step_y = edge.b * SUBPIXEL_ONE;
        let lo = e0 + (3 * step_x).min(0) + (3 * step_y).min(0);
        if lo >= 0 {
            continue;
        }
        let hi = e0 + (3 * step_x).max(0) + (3 * step_y).max(0);
        if hi < 0 {
            return 0;
        }
        let mut edge_mask = 0u16;
        for (lane, &(lx, ly)) in LANE_XY.iter().enumerate() {
            let e = e0 + step_x * lx as i64 + step_y * ly as i64;
            edge_mask |= ((e >= 0) as u16) << lane;
        }
        mask &= edge_mask;
        if mask == 0 {
            return 0;
        }
    }
    mask
}

/// Most lanes inside the bounds for which [`pixel_coverage`] beats [`stamp_coverage`].
const SPARSE_LANES: u32 = 4;

/// Coverage of the lanes `lanes` of the stamp at (sx, sy), each pixel tested against every edge:
/// the same exact values as [`stamp_coverage`] (E at a lane is E at the stamp's first pixel plus
/// the lane's steps, which is E at the lane's pixel).
#[inline(always)]
pub fn pixel_coverage(tri: &SetupTriangle, sx: i32, sy: i32, lanes: u16) -> u16 {
    let mut coverage = 0u16;
    let mut rest = lanes;
    while rest != 0 {
        let lane = rest.trailing_zeros() as usize;
        rest &= rest - 1;
        let (x, y) = (sx + LANE_XY[lane].0 as i32, sy + LANE_XY[lane].1 as i32);
        let [e0, e1, e2] = &tri.edges;
        let inside = e0.at_pixel_center(x, y) >= 0 && e1.at_pixel_center(x, y) >= 0 && e2.at_pixel_center(x, y) >= 0;
        coverage |= (inside as u16) << lane;
    }
    coverage
}

/// Side of the square blocks classified before their stamps, in pixels.
const BLOCK: i32 = 16;

/// Calls `visit(sx, sy, coverage)` for every stamp of `region` (a tile's pixels, inclusive) that
/// the triangle covers. Stamps come in row-major order inside row-major 16×16 blocks: a block
/// wholly outside an edge is skipped, and edges that hold for a whole block are not evaluated for
/// its stamps (the same exact integer tests, so the same coverage as stamp by stamp). A triangle
/// whose bounds lie inside one block (most small triangles) skips the block set-up: its stamps
/// are tested alone, in the same order.
#[inline(always)]
pub fn rasterize(tri: &SetupTriangle, region: &PixelBounds, mut visit: impl FnMut(i32, i32, u16)) {
    let Some(b) = tri.bounds.intersect(region) else {
        return;
    };
    if (b.min_x ^ b.max_x) & !(BLOCK - 1) == 0 && (b.min_y ^ b.max_y) & !(BLOCK - 1) == 0 {
        let mut sy = b.min_y & !3;
        while sy <= b.max_y {
            let mut sx = b.min_x & !3;
            while sx <= b.max_x {
                let inside = bounds_mask(sx, sy, &b);
                // A few pixels (the bounds of a tiny triangle) are tested one by one.
                let coverage = if inside.count_ones() <= SPARSE_LANES {
                    pixel_coverage(tri, sx, sy, inside)
                } else {
                    inside & stamp_coverage(tri, sx, sy)
                };
                if coverage != 0 {
                    visit(sx, sy, coverage);
                }
                sx += 4;
            }
            sy += 4;
        }
        return;
    }
    rasterize_blocks(tri, &b, visit);
}

/// [`rasterize`] over bounds `b` (the triangle's, inside the tile) by 16×16 blocks.
#[inline(always)]
fn rasterize_blocks(tri: &SetupTriangle, b: &PixelBounds, mut visit: impl FnMut(i32, i32, u16)) {
    let b = *b;
    // Per edge: the value at each lane relative to the stamp's lower-left pixel centre, and the
    // extremes over a stamp and over a block.
    let mut lane_offsets = [[0i64; 16]; 3];
    let mut stamp_lo = [0i64; 3];
    let mut stamp_hi = [0i64; 3];
    let mut block_lo = [0i64; 3];
    let mut block_hi = [0i64; 3];
    for (k, edge) in tri.edges.iter().enumerate() {
        let step_x = edge.a * SUBPIXEL_ONE;
        let step_y = edge.b * SUBPIXEL_ONE;
        for (lane, &(lx, ly)) in LANE_XY.iter().enumerate() {
            lane_offsets[k][lane] = step_x * lx as i64 + step_y * ly as i64;
        }
        stamp_lo[k] = (3 * step_x).min(0) + (3 * step_y).min(0);
        stamp_hi[k] = (3 * step_x).max(0) + (3 * step_y).max(0);
        let span = (BLOCK - 1) as i64;
        block_lo[k] = (span * step_x).min(0) + (span * step_y).min(0);
        block_hi[k] = (span * step_x).max(0) + (span * step_y).max(0);
    }
    let x0 = b.min_x & !(BLOCK - 1);
    let y0 = b.min_y & !(BLOCK - 1);
    let mut by = y0;
    while by <= b.max_y {
        let mut bx = x0;
        while bx <= b.max_x {
            // Which edges need testing inside this block (bit k), or none at all.
            let mut partial = 0u32;
            let mut outside = false;
            for (k, edge) in tri.edges.iter().enumerate() {
                let e = edge.at_pixel_center(bx, by);
                if e + block_hi[k] < 0 {
                    outside = true;
                    break;
                }
                if e + block_lo[k] < 0 {
                    partial |= 1 << k;
                }
            }
            if !outside {
                let sy_end = (by + BLOCK - 4).min(b.max_y);
                let sx_end = (bx + BLOCK - 4).min(b.max_x);
                let mut sy = by.max(b.min_y & !3);
                while sy <= sy_end {
                    let mut sx = bx.max(b.min_x & !3);
                    'stamps: while sx <= sx_end {
                        let mut coverage = bounds_mask(sx, sy, &b);
                        let mut edges = partial;
                        while edges != 0 && coverage != 0 {
                            let k = edges.trailing_zeros() as usize;
                            edges &= edges - 1;
                            let e0 = tri.edges[k].at_pixel_center(sx, sy);
                            if e0 + stamp_lo[k] >= 0 {
                                continue;
                            }
                            if e0 + stamp_hi[k] < 0 {
                                sx += 4;
                                continue 'stamps;
                            }
                            let offsets = &lane_offsets[k];
                            coverage &= lane_mask(|lane| e0 + offsets[lane] >= 0);
                        }
                        if coverage != 0 {
                            visit(sx, sy, coverage);
                        }
                        sx += 4;
                    }
                    sy += 4;
                }
            }
            bx += BLOCK;
        }
        by += BLOCK;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::setup::{edge_owns_boundary, Edge, Plane};

    /// A counter-clockwise triangle over subpixel vertices, edges as setup builds them.
    fn triangle(v: [(i64, i64); 3], bounds: PixelBounds) -> SetupTriangle {
        let area = (v[1].0 - v[0].0) * (v[2].1 - v[0].1) - (v[2].0 - v[0].0) * (v[1].1 - v[0].1);
        let v = if area >= 0 { v } else { [v[0], v[2], v[1]] };
        let edges = std::array::from_fn(|k| {
            let (p, q) = (v[k], v[(k + 1) % 3]);
            let (dx, dy) = (q.0 - p.0, q.1 - p.1);
            let (a, b) = (-dy, dx);
            let c = -(a * p.0 + b * p.1) - if edge_owns_boundary(dx, dy) { 0 } else { 1 };
            Edge { a, b, c }
        });
        SetupTriangle {
            edges,
            bounds,
            ref_x: 0.0,
            ref_y: 0.0,
            z: Plane::default(),
            inv_w: Plane::default(),
            front_facing: true,
            varying_planes: 0,
        }
    }

    #[test]
    fn lane_mask_sets_exactly_the_lanes_that_pass() {
        for mask in 0..=u16::MAX {
            assert_eq!(lane_mask(|lane| mask & (1 << lane) != 0), mask);
        }
    }

    #[test]
    fn bounds_masks_are_the_lanes_inside_the_bounds() {
        for (min_x, max_x, min_y, max_y) in [(0, 3, 0, 3), (-5, 1, 2, 9), (1, 2, 3, 3), (4, 9, 0, 3), (0, 3, -4, -1)] {
            for (sx, sy) in [(0, 0), (-4, 0), (0, 4)] {
                let bounds = PixelBounds { min_x, min_y, max_x, max_y };
                let mut lanes = 0u16;
                for (lane, &(lx, ly)) in LANE_XY.iter().enumerate() {
                    let (x, y) = (sx + lx as i32, sy + ly as i32);
                    if x >= min_x && x <= max_x && y >= min_y && y <= max_y {
                        lanes |= 1 << lane;
                    }
                }
                assert_eq!(bounds_mask(sx, sy, &bounds), lanes, "{bounds:?} at {sx}, {sy}");
            }
        }
    }

    #[test]
    fn blocks_give_the_coverage_of_every_stamp_tested_alone() {
        let mut seed = 12345u64;
        let mut next = |range: i64| {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 33) as i64).rem_euclid(range)
        };
        let tile = PixelBounds { min_x: 64, min_y: 128, max_x: 127, max_y: 191 };
        for i in 0..5000 {
            // Small, tile-sized and huge triangles around the tile, in subpixels.
            let reach = [8 * 256, 80 * 256, 40_000 * 256, 2 * 256, 5 * 256][i % 5];
            let centre = (96 * 256 + next(64 * 256) - 32 * 256, 160 * 256 + next(64 * 256) - 32 * 256);
            let v = std::array::from_fn(|_| (centre.0 + next(2 * reach) - reach, centre.1 + next(2 * reach) - reach));
            // Bounds as setup clips them (here: a clipped box, sometimes narrower than the tile).
            let bounds = PixelBounds {
                min_x: 64 + next(3) as i32 * 5,
                min_y: 128 + next(3) as i32 * 7,
                max_x: 127 - next(3) as i32 * 6,
                max_y: 191 - next(3) as i32 * 3,
            };
            let tri = triangle(v, bounds);
            let mut blocks = Vec::new();
            rasterize(&tri, &tile, |x, y, c| blocks.push((x, y, c)));
            let mut stamps = Vec::new();
            let b = bounds.intersect(&tile).unwrap();
            for sy in (b.min_y & !3..=b.max_y).step_by(4) {
                for sx in (b.min_x & !3..=b.max_x).step_by(4) {
                    let c = stamp_coverage(&tri, sx, sy) & bounds_mask(sx, sy, &b);
                    if c != 0 {
                        stamps.push((sx, sy, c));
                    }
                }
            }
            // Small triangles take their own path: the block path gives the same stamps, in the
            // same order.
            let mut by_blocks = Vec::new();
            rasterize_blocks(&tri, &b, |x, y, c| by_blocks.push((x, y, c)));
            assert_eq!(blocks, by_blocks, "triangle {i}: {v:?}");
            blocks.sort_unstable();
            stamps.sort_unstable();
            assert_eq!(blocks, stamps, "triangle {i}: {v:?}");
            for &(sx, sy, _) in &stamps {
                for lanes in [0xffff, 0x8421, 0x0003, 0x1000] {
                    let by_pixel = pixel_coverage(&tri, sx, sy, lanes);
                    assert_eq!(by_pixel, stamp_coverage(&tri, sx, sy) & lanes, "triangle {i}: {v:?}");
                }
            }
        }
    }
}
