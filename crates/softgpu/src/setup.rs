//! Triangle setup (3.5.1, 3.5.5): the perspective divide and viewport transform, snapping to 8
//! subpixel bits, facing, edge functions with the fill rule, attribute planes and polygon offset.

use crate::state::{CullMode, FrontFace, PolygonOffsetState, Viewport};
use crate::vertex::ShadedVertex;

/// Subpixel precision of window coordinates (GL_SUBPIXEL_BITS).
pub const SUBPIXEL_BITS: u32 = 8;
/// One pixel in subpixel units.
pub const SUBPIXEL_ONE: i64 = 1 << SUBPIXEL_BITS;
/// Half a pixel in subpixel units: the offset of a pixel centre.
pub const SUBPIXEL_HALF: i64 = SUBPIXEL_ONE / 2;

/// An edge function `E(x, y) = a·x + b·y + c` over subpixel coordinates; a sample is inside when
/// E ≥ 0 (the fill rule is folded into `c`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Edge {
    /// ∂E/∂x per subpixel unit.
    pub a: i64,
    /// ∂E/∂y per subpixel unit.
    pub b: i64,
    /// Constant, including the fill-rule bias.
    pub c: i64,
}

impl Edge {
    /// E at the centre of pixel (x, y).
    #[inline(always)]
    pub fn at_pixel_center(&self, x: i32, y: i32) -> i64 {
        self.a * (x as i64 * SUBPIXEL_ONE + SUBPIXEL_HALF)
            + self.b * (y as i64 * SUBPIXEL_ONE + SUBPIXEL_HALF)
            + self.c
    }
}

/// Whether samples exactly on a directed edge of a counter-clockwise triangle (y up) belong to the
/// triangle: left edges (going down) and top edges (horizontal, going left), the top-left rule in
/// GL's window coordinates. The rule matches Mesa llvmpipe, measured by `tools/ref-gl`'s tests.
#[inline(always)]
pub fn edge_owns_boundary(dx: i64, dy: i64) -> bool {
    dy < 0 || (dy == 0 && dx < 0)
}

/// A value linear in window space: at the centre of pixel (X, Y) it is
/// `c0 + dx·(X + ½ − x_ref) + dy·(Y + ½ − y_ref)`, with the triangle's reference point.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Plane {
    /// Value at the reference point.
    pub c0: f32,
    /// Change per pixel in x.
    pub dx: f32,
    /// Change per pixel in y.
    pub dy: f32,
}

impl Plane {
    /// The value at window position (x, y) given relative to the reference point.
    #[inline(always)]
    pub fn at(&self, rx: f32, ry: f32) -> f32 {
        self.c0 + self.dx * rx + self.dy * ry
    }
}

/// The viewport transform of a draw (2.11.1) plus depth clamping bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowTransform {
    /// Centre x in pixels.
    pub cx: f32,
    /// Centre y in pixels.
    pub cy: f32,
    /// Half width.
    pub hw: f32,
    /// Half height.
    pub hh: f32,
    /// (f − n) / 2.
    pub z_scale: f32,
    /// (n + f) / 2.
    pub z_bias: f32,
    /// Lower bound of window z (0, or min(n, f) under depth clamp).
    pub z_min: f32,
    /// Upper bound of window z (1, or max(n, f) under depth clamp).
    pub z_max: f32,
}

impl WindowTransform {
    /// The transform of `viewport`; `depth_clamp` narrows z to the depth range.
    pub fn new(viewport: &Viewport, depth_clamp: bool) -> Self {
        let n = viewport.depth_near.clamp(0.0, 1.0);
        let f = viewport.depth_far.clamp(0.0, 1.0);
        let (z_min, z_max) = if depth_clamp {
            (n.min(f), n.max(f))
        } else {
            (0.0, 1.0)
        };
        WindowTransform {
            cx: viewport.x + viewport.width * 0.5,
            cy: viewport.y + viewport.height * 0.5,
            hw: viewport.width * 0.5,
            hh: viewport.height * 0.5,
            z_scale: (f - n) * 0.5,
            z_bias: (n + f) * 0.5,
            z_min,
            z_max,
        }
    }
}

/// A vertex in window space.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct WindowVertex {
    /// x in subpixel units.
    pub x: i64,
    /// y in subpixel units.
    pub y: i64,
    /// Window z.
    pub z: f32,
    /// 1 / clip w.
    pub inv_w: f32,
}

/// Projects a clipped vertex to window space; `None` when w ≤ 0 or the result is not finite.
#[inline]
pub fn project(v: &ShadedVertex, t: &WindowTransform) -> Option<WindowVertex> {
    let [x, y, z, w] = v.clip;
    if !(w > 0.0) {
        return None;
    }
    let inv_w = 1.0 / w;
    let xw = (x * inv_w) * t.hw + t.cx;
    let yw = (y * inv_w) * t.hh + t.cy;
    let zw = (z * inv_w) * t.z_scale + t.z_bias;
    if !(xw.is_finite() && yw.is_finite() && zw.is_finite() && inv_w.is_finite()) {
        return None;
    }
    Some(WindowVertex {
        x: (xw * SUBPIXEL_ONE as f32).round_ties_even() as i64,
        y: (yw * SUBPIXEL_ONE as f32).round_ties_even() as i64,
        z: zw,
        inv_w,
    })
}

/// Twice the signed area of a triangle in subpixel units squared; positive is counter-clockwise
/// with y up (eq. 2.6).
#[inline(always)]
pub fn doubled_area(a: &WindowVertex, b: &WindowVertex, c: &WindowVertex) -> i64 {
    (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y)
}

/// Whether a polygon with this doubled signed area is front-facing.
#[inline(always)]
pub fn is_front_facing(doubled_area: i64, front_face: FrontFace) -> bool {
    (doubled_area > 0) == (front_face == FrontFace::CounterClockwise)
}

/// Whether the cull mode removes a polygon of this facing.
#[inline(always)]
pub fn is_culled(cull: CullMode, front_facing: bool) -> bool {
    match cull {
        CullMode::None => false,
        CullMode::Front => front_facing,
        CullMode::Back => !front_facing,
        CullMode::FrontAndBack => true,
    }
}

/// An inclusive pixel rectangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelBounds {
    /// First column.
    pub min_x: i32,
    /// First row.
    pub min_y: i32,
    /// Last column.
    pub max_x: i32,
    /// Last row.
    pub max_y: i32,
}

impl PixelBounds {
    /// The intersection, or `None` if empty.
    #[inline]
    pub fn intersect(&self, other: &PixelBounds) -> Option<PixelBounds> {
        let r = PixelBounds {
            min_x: self.min_x.max(other.min_x),
            min_y: self.min_y.max(other.min_y),
            max_x: self.max_x.min(other.max_x),
            max_y: self.max_y.min(other.max_y),
        };
        (r.min_x <= r.max_x && r.min_y <= r.max_y).then_some(r)
    }
}

/// A triangle ready to rasterize: counter-clockwise edges, bounds and interpolation planes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetupTriangle {
    /// The three edge functions.
    pub edges: [Edge; 3],
    /// Pixels whose centres may be covered, already clipped to the target and scissor.
    pub bounds: PixelBounds,
    /// Reference point of the planes, in pixels.
    pub ref_x: f32,
    /// Reference point of the planes, in pixels.
    pub ref_y: f32,
    /// Window z, polygon offset included (clamped per fragment).
    pub z: Plane,
    /// 1 / w, for perspective correction.
    pub inv_w: Plane,
    /// Facing of the polygon this triangle came from.
    pub front_facing: bool,
    /// Index of the first varying plane in the batch's plane arena.
    pub varying_planes: u32,
}

/// The slopes of a value given at three window positions (pixels): (∂/∂x, ∂/∂y).
#[inline(always)]
fn gradient(p: &[(f64, f64); 3], v: [f64; 3], inv_det: f64) -> (f64, f64) {
    let (x0, y0) = p[0];
    let (x1, y1) = p[1];
    let (x2, y2) = p[2];
    let (d1, d2) = (v[1] - v[0], v[2] - v[0]);
    let dx = (d1 * (y2 - y0) - d2 * (y1 - y0)) * inv_det;
    let dy = (d2 * (x1 - x0) - d1 * (x2 - x0)) * inv_det;
    (dx, dy)
}

/// The polygon offset of a triangle with depth slopes (dzdx, dzdy) (eq. 3.9–3.11, with the
/// max-slope approximation of m). `r` is the minimum resolvable depth difference of the buffer.
#[inline]
pub fn polygon_offset(state: &PolygonOffsetState, dzdx: f32, dzdy: f32, r: f32) -> f32 {
    if !state.enabled {
        return 0.0;
    }
    let m = dzdx.abs().max(dzdy.abs());
    let o = m * state.factor + r * state.units;
    if state.clamp > 0.0 {
        o.min(state.clamp)
    } else if state.clamp < 0.0 {
        o.max(state.clamp)
    } else {
        o
    }
}

/// How the minimum resolvable depth difference r is found (3.5.5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DepthResolution {
    /// Fixed point with this many bits: r = 1 / (2^bits − 1).
    Fixed(u32),
    /// Float depth: r = 2^(e − 23) for the largest exponent e of the triangle's z.
    Float,
}

impl DepthResolution {
    fn r(self, z: [f32; 3]) -> f32 {
        match self {
            DepthResolution::Fixed(bits) => 1.0 / ((1u64 << bits) - 1) as f32,
            DepthResolution::Float => {
                let zmax = z.iter().fold(0.0f32, |m, z| m.max(z.abs()));
                if zmax == 0.0 {
                    f32::MIN_POSITIVE
                } else {
                    let e = ((zmax.to_bits() >> 23) & 0xff) as i32 - 127;
                    2f32.powi(e - 23)
                }
            }
        }
    }
}

/// What setup needs to know about the draw.
#[derive(Clone, Copy, Debug)]
pub struct SetupParams<'a> {
    /// Rectangle that may be written (target ∩ scissor).
    pub raster_bounds: PixelBounds,
    /// Polygon offset state.
    pub polygon_offset: &'a PolygonOffsetState,
    /// The depth buffer's resolution.
    pub depth_resolution: DepthResolution,
    /// Number of varyings to build planes for.
    pub varyings: usize,
    /// The first `flat` varyings are constant over the triangle (flat shading).
    pub flat: usize,
}

/// Sets up one counter-clockwise-or-clockwise triangle of window vertices (with the clipped
/// vertices carrying their varyings). `polygon_sign` is the sign of the area of the polygon the
/// triangle came from: a sub-triangle whose snapped area disagrees (a sliver flipped by snapping)
/// or is zero is dropped. Planes are appended to `planes`.
#[allow(clippy::too_many_arguments)]
pub fn setup_triangle(
    w: [&WindowVertex; 3],
    v: [&ShadedVertex; 3],
    polygon_sign: i64,
    front_facing: bool,
    params: &SetupParams<'_>,
    planes: &mut Vec<Plane>,
) -> Option<SetupTriangle> {
    let area = doubled_area(w[0], w[1], w[2]);
    if area == 0 || (area > 0) != (polygon_sign > 0) {
        return None;
    }
    // Orient counter-clockwise for the edge functions.
    let (w, v) = if area > 0 {
        (w, v)
    } else {
        ([w[0], w[2], w[1]], [v[0], v[2], v[1]])
    };

    let mut edges = [Edge { a: 0, b: 0, c: 0 }; 3];
    for k in 0..3 {
        let (p, q) = (w[k], w[(k + 1) % 3]);
        let (dx, dy) = (q.x - p.x, q.y - p.y);
        let a = -dy;
        let b = dx;
        let mut c = -(a * p.x + b * p.y);
        if !edge_owns_boundary(dx, dy) {
            c -= 1;
        }
        edges[k] = Edge { a, b, c };
    }

    let min_x = w.iter().map(|p| p.x).min().unwrap_or(0);
    let max_x = w.iter().map(|p| p.x).max().unwrap_or(0);
    let min_y = w.iter().map(|p| p.y).min().unwrap_or(0);
    let max_y = w.iter().map(|p| p.y).max().unwrap_or(0);
    let ceil_div = |a: i64| -((-(a - SUBPIXEL_HALF)).div_euclid(SUBPIXEL_ONE));
    let floor_div = |a: i64| (a - SUBPIXEL_HALF).div_euclid(SUBPIXEL_ONE);
    let bounds = PixelBounds {
        min_x: ceil_div(min_x).clamp(i32::MIN as i64, i32::MAX as i64) as i32,
        min_y: ceil_div(min_y).clamp(i32::MIN as i64, i32::MAX as i64) as i32,
        max_x: floor_div(max_x).clamp(i32::MIN as i64, i32::MAX as i64) as i32,
        max_y: floor_div(max_y).clamp(i32::MIN as i64, i32::MAX as i64) as i32,
    }
    .intersect(&params.raster_bounds)?;

    let one = SUBPIXEL_ONE as f64;
    let pos = [
        (w[0].x as f64 / one, w[0].y as f64 / one),
        (w[1].x as f64 / one, w[1].y as f64 / one),
        (w[2].x as f64 / one, w[2].y as f64 / one),
    ];
    let inv_det = one * one / area as f64;
    let plane_of = |values: [f64; 3]| {
        let (dx, dy) = gradient(&pos, values, inv_det);
        Plane {
            c0: values[0] as f32,
            dx: dx as f32,
            dy: dy as f32,
        }
    };

    let zs = [w[0].z, w[1].z, w[2].z];
    let mut z = plane_of(zs.map(f64::from));
    z.c0 += polygon_offset(
        params.polygon_offset,
        z.dx,
        z.dy,
        params.depth_resolution.r(zs),
    );
    let inv_w = plane_of([w[0].inv_w as f64, w[1].inv_w as f64, w[2].inv_w as f64]);

    let varying_planes = planes.len() as u32;
    for k in 0..params.varyings {
        if k < params.flat {
            planes.push(Plane {
                c0: v[0].varyings[k],
                dx: 0.0,
                dy: 0.0,
            });
        } else {
            planes.push(plane_of([
                v[0].varyings[k] as f64 * w[0].inv_w as f64,
                v[1].varyings[k] as f64 * w[1].inv_w as f64,
                v[2].varyings[k] as f64 * w[2].inv_w as f64,
            ]));
        }
    }

    Some(SetupTriangle {
        edges,
        bounds,
        ref_x: pos[0].0 as f32,
        ref_y: pos[0].1 as f32,
        z,
        inv_w,
        front_facing,
        varying_planes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygon_offset_follows_eq_3_10_and_its_clamp() {
        let mut s = PolygonOffsetState {
            enabled: true,
            factor: 2.0,
            units: 3.0,
            clamp: 0.0,
        };
        let r = 1.0 / 16_777_215.0;
        assert_eq!(polygon_offset(&s, 0.25, -0.5, r), 0.5 * 2.0 + 3.0 * r);
        s.clamp = 0.1;
        assert_eq!(polygon_offset(&s, 0.25, -0.5, r), 0.1);
        s.clamp = -0.1;
        s.factor = -2.0;
        s.units = 0.0;
        assert_eq!(polygon_offset(&s, 0.25, -0.5, r), -0.1);
        s.enabled = false;
        assert_eq!(polygon_offset(&s, 0.25, -0.5, r), 0.0);
    }

    #[test]
    fn float_depth_resolution_tracks_the_exponent() {
        assert_eq!(DepthResolution::Float.r([0.5, 0.25, 0.75]), 2f32.powi(-24));
        assert_eq!(DepthResolution::Fixed(24).r([0.0; 3]), 1.0 / 16_777_215.0);
    }

    #[test]
    fn pixel_centre_on_a_left_edge_belongs_to_the_triangle() {
        // Vertical edge at x = 2.5 going down (a left edge of a CCW triangle).
        assert!(edge_owns_boundary(0, -256));
        assert!(!edge_owns_boundary(0, 256));
    }
}
