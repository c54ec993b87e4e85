//! Coverage: walks a set-up triangle over one tile in 4×4 stamps and yields each stamp's
//! 16-bit coverage mask (bit i = lane i, lanes as in [`crate::target::LANE_XY`]).
//!
//! A stamp is first tested at its corners against each edge: stamps wholly outside an edge are
//! skipped, edges that hold for the whole stamp are not evaluated per lane.

use crate::setup::{PixelBounds, SetupTriangle, SUBPIXEL_ONE};
use crate::target::LANE_XY;

/// Lane mask of the lanes whose pixel lies inside `bounds`, for the stamp at (sx, sy).
#[inline(always)]
pub fn bounds_mask(sx: i32, sy: i32, bounds: &PixelBounds) -> u16 {
    if sx >= bounds.min_x && sy >= bounds.min_y && sx + 3 <= bounds.max_x && sy + 3 <= bounds.max_y {
        return 0xffff;
    }
    let mut mask = 0u16;
    for (lane, &(lx, ly)) in LANE_XY.iter().enumerate() {
        let (x, y) = (sx + lx as i32, sy + ly as i32);
        if x >= bounds.min_x && x <= bounds.max_x && y >= bounds.min_y && y <= bounds.max_y {
            mask |= 1 << lane;
        }
    }
    mask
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

/// Calls `visit(sx, sy, coverage)` for every stamp of `region` (a tile's pixels, inclusive) that
/// the triangle covers, in row-major stamp order.
#[inline(always)]
pub fn rasterize(tri: &SetupTriangle, region: &PixelBounds, mut visit: impl FnMut(i32, i32, u16)) {
    let Some(b) = tri.bounds.intersect(region) else {
        return;
    };
    let x0 = b.min_x & !3;
    let y0 = b.min_y & !3;
    let mut sy = y0;
    while sy <= b.max_y {
        let mut sx = x0;
        while sx <= b.max_x {
            let coverage = stamp_coverage(tri, sx, sy);
            if coverage != 0 {
                let coverage = coverage & bounds_mask(sx, sy, &b);
                if coverage != 0 {
                    visit(sx, sy, coverage);
                }
            }
            sx += 4;
        }
        sy += 4;
    }
}
