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
        self.a * (x as i64 * SUBPIXEL_ONE + SUBPIXEL_HALF) + self.b * (y as i64 * SUBPIXEL_ONE + SUBPIXEL_HALF) + self.c
    }
}

/// Whether samples exactly on a directed edge of a counter-clockwise triangle (y up) belong to the
/// triangle: left edges (going down) and bottom edges (horizontal, going right). This is the
/// bottom-left rule in GL's window coordinates (Direct3D's top-left rule seen with y flipped), the
/// rule Mesa llvmpipe applies; `tools/ref-gl`'s tests measure it on edges through pixel centres.
#[inline(always)]
pub fn edge_owns_boundary(dx: i64, dy: i64) -> bool {
    dy < 0 || (dy == 0 && dx > 0)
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
        let (z_min, z_max) = if depth_clamp { (n.min(f), n.max(f)) } else { (0.0, 1.0) };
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
    /// x in pixels before snapping (attribute planes use the unsnapped position, as Mesa does).
    pub xf: f32,
    /// y in pixels before snapping.
    pub yf: f32,
    /// Window z.
    pub z: f32,
    /// 1 / clip w.
    pub inv_w: f32,
}

/// Projects a clipped vertex to window space; `None` when w ≤ 0 or the result is not finite.
#[inline(always)]
pub fn project(v: &ShadedVertex, t: &WindowTransform) -> Option<WindowVertex> {
    let [x, y, z, w] = v.clip;
    if w.is_nan() || w <= 0.0 {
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
        xf: xw,
        yf: yw,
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
    /// Fixed point with this many bits: r = 2 / (2^bits − 1), two steps of the buffer. GL leaves
    /// r to the implementation (3.5.5: the smallest offset *guaranteed* to be resolvable); with
    /// window z in f32 one step can be lost to rounding near 1.0, so softgpu takes two, as Mesa does.
    Fixed(u32),
    /// Float depth: r = 2^(e − 23) for the largest exponent e of the triangle's z.
    Float,
}

impl DepthResolution {
    fn r(self, z: [f32; 3]) -> f32 {
        match self {
            DepthResolution::Fixed(bits) => 2.0 / ((1u64 << bits) - 1) as f32,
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

/// The interpolation planes of one primitive, shared by every triangle clipping makes of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrimitivePlanes {
    /// Reference point of the planes, in pixels.
    pub ref_x: f32,
    /// Reference point of the planes, in pixels.
    pub ref_y: f32,
    /// Window z with polygon offset.
    pub z: Plane,
    /// 1 / w.
    pub inv_w: Plane,
    /// Index of the first varying plane (a/w, or a for flat varyings) in the plane arena.
    pub varying_planes: u32,
}

/// The homogeneous basis of a primitive (Olano and Greer 1997): the adjugate of the 3×3 matrix M
/// of its clip-space rows (x, y, w) and 1 / det M. With b = (X, Y, 1)·M⁻¹ at NDC position (X, Y):
/// 1/w = Σ bᵢ, a/w = Σ bᵢ·aᵢ and z/w = Σ bᵢ·zᵢ. This is exact for vertices behind the eye or at
/// infinity (w ≤ 0), where projected vertices would be meaningless, and needs no clipped vertex.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrimitiveBasis {
    adj: [[f64; 3]; 3],
    inv_det: f64,
}

impl PrimitiveBasis {
    /// The basis of the primitive with these three clip-space vertices, under viewport transform
    /// `t`; `None` when the primitive is seen edge-on (or the viewport is empty), as GL draws nothing.
    #[inline(always)]
    pub fn new(tri: [&ShadedVertex; 3], t: &WindowTransform) -> Option<Self> {
        // Plain code, no closures: the front end's instruction-set builds inline all of it.
        let m = [
            [tri[0].clip[0] as f64, tri[0].clip[1] as f64, tri[0].clip[3] as f64],
            [tri[1].clip[0] as f64, tri[1].clip[1] as f64, tri[1].clip[3] as f64],
            [tri[2].clip[0] as f64, tri[2].clip[1] as f64, tri[2].clip[3] as f64],
        ];
        #[inline(always)]
        fn cof(m: &[[f64; 3]; 3], r0: usize, r1: usize, c0: usize, c1: usize) -> f64 {
            m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0]
        }
        // Adjugate of M (inverse times determinant): inv[i][j] = cofactor(j, i).
        let adj = [
            [cof(&m, 1, 2, 1, 2), -cof(&m, 0, 2, 1, 2), cof(&m, 0, 1, 1, 2)],
            [-cof(&m, 1, 2, 0, 2), cof(&m, 0, 2, 0, 2), -cof(&m, 0, 1, 0, 2)],
            [cof(&m, 1, 2, 0, 1), -cof(&m, 0, 2, 0, 1), cof(&m, 0, 1, 0, 1)],
        ];
        let det = m[0][0] * adj[0][0] + m[0][1] * adj[1][0] + m[0][2] * adj[2][0];
        if det == 0.0 || !det.is_finite() || t.hw == 0.0 || t.hh == 0.0 {
            return None;
        }
        Some(PrimitiveBasis { adj, inv_det: 1.0 / det })
    }

    /// The plane of Σ bᵢ·uᵢ·scale + bias in window pixels around the reference point, given as
    /// its offset (rx − cx, ry − cy) from the viewport centre; `half` is the viewport's half size.
    #[inline(always)]
    fn plane(&self, u: [f64; 3], scale: f64, bias: f64, offset: (f64, f64), half: (f64, f64)) -> Plane {
        let (adj, inv_det) = (&self.adj, self.inv_det);
        let g0 = (adj[0][0] * u[0] + adj[0][1] * u[1] + adj[0][2] * u[2]) * inv_det;
        let g1 = (adj[1][0] * u[0] + adj[1][1] * u[1] + adj[1][2] * u[2]) * inv_det;
        let g2 = (adj[2][0] * u[0] + adj[2][1] * u[1] + adj[2][2] * u[2]) * inv_det;
        let (hw, hh) = half;
        let (fx, fy, f0) = (g0 / hw, g1 / hh, g2);
        let at_ref = f0 + g0 * offset.0 / hw + g1 * offset.1 / hh;
        Plane { c0: (at_ref * scale + bias) as f32, dx: (fx * scale) as f32, dy: (fy * scale) as f32 }
    }

    /// The planes of the primitive `tri` (the vertices this basis was built from, colours as the
    /// fragments see them), in window pixels around `reference`, a window position near the
    /// primitive. `window_z` are the window depths of the clipped polygon (for the float-depth
    /// offset unit). Varying planes (a/w, or a for flat varyings) are appended to `planes`.
    #[inline(always)]
    pub fn planes(
        &self,
        tri: [&ShadedVertex; 3],
        t: &WindowTransform,
        reference: (f32, f32),
        window_z: &[f32],
        params: &SetupParams<'_>,
        planes: &mut Vec<Plane>,
    ) -> PrimitivePlanes {
        let (rx, ry) = (reference.0 as f64, reference.1 as f64);
        let (cx, cy, hw, hh) = (t.cx as f64, t.cy as f64, t.hw as f64, t.hh as f64);
        let (offset, half) = ((rx - cx, ry - cy), (hw, hh));
        let clip_z = [tri[0].clip[2] as f64, tri[1].clip[2] as f64, tri[2].clip[2] as f64];
        let mut z = self.plane(clip_z, t.z_scale as f64, t.z_bias as f64, offset, half);
        let mut z_max = 0.0f32;
        for z in window_z {
            z_max = z_max.max(z.abs());
        }
        z.c0 += polygon_offset(params.polygon_offset, z.dx, z.dy, params.depth_resolution.r([z_max, 0.0, 0.0]));
        let inv_w = self.plane([1.0; 3], 1.0, 0.0, offset, half);

        let varying_planes = planes.len() as u32;
        for k in 0..params.varyings {
            if k < params.flat {
                planes.push(Plane { c0: tri[2].varyings[k], dx: 0.0, dy: 0.0 });
            } else {
                let u = [tri[0].varyings[k] as f64, tri[1].varyings[k] as f64, tri[2].varyings[k] as f64];
                planes.push(self.plane(u, 1.0, 0.0, offset, half));
            }
        }
        PrimitivePlanes { ref_x: reference.0, ref_y: reference.1, z, inv_w, varying_planes }
    }
}

/// The coverage set-up of one triangle: counter-clockwise edges with the fill rule and the
/// pixel bounds they may cover.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TriangleCoverage {
    /// The three edge functions.
    pub edges: [Edge; 3],
    /// Pixels whose centres may be covered, clipped to the raster bounds.
    pub bounds: PixelBounds,
}

/// Sets up the edges (with the fill rule) and bounds of one triangle of window vertices.
/// `polygon_sign` is the sign of the area of the polygon the triangle came from: a sub-triangle
/// whose snapped area disagrees (a sliver flipped by snapping) or is zero is dropped, as is one
/// with no pixel centre inside `raster_bounds`' part of its bounding box.
#[inline(always)]
pub fn triangle_coverage(
    w: [&WindowVertex; 3],
    polygon_sign: i64,
    raster_bounds: &PixelBounds,
) -> Option<TriangleCoverage> {
    let area = doubled_area(w[0], w[1], w[2]);
    if area == 0 || (area > 0) != (polygon_sign > 0) {
        return None;
    }
    // Orient counter-clockwise for the edge functions.
    let w = if area > 0 { w } else { [w[0], w[2], w[1]] };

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

    let min_x = w[0].x.min(w[1].x).min(w[2].x);
    let max_x = w[0].x.max(w[1].x).max(w[2].x);
    let min_y = w[0].y.min(w[1].y).min(w[2].y);
    let max_y = w[0].y.max(w[1].y).max(w[2].y);
    let ceil_div = |a: i64| -((-(a - SUBPIXEL_HALF)).div_euclid(SUBPIXEL_ONE));
    let floor_div = |a: i64| (a - SUBPIXEL_HALF).div_euclid(SUBPIXEL_ONE);
    let to_i32 = |a: i64| a.clamp(i32::MIN as i64, i32::MAX as i64) as i32;
    let bounds = PixelBounds {
        min_x: to_i32(ceil_div(min_x)),
        min_y: to_i32(ceil_div(min_y)),
        max_x: to_i32(floor_div(max_x)),
        max_y: to_i32(floor_div(max_y)),
    }
    .intersect(raster_bounds)?;
    Some(TriangleCoverage { edges, bounds })
}

impl SetupTriangle {
    /// The triangle with this coverage set-up, of a polygon with this facing and these planes.
    #[inline(always)]
    pub fn new(coverage: TriangleCoverage, front_facing: bool, planes: &PrimitivePlanes) -> Self {
        SetupTriangle {
            edges: coverage.edges,
            bounds: coverage.bounds,
            ref_x: planes.ref_x,
            ref_y: planes.ref_y,
            z: planes.z,
            inv_w: planes.inv_w,
            front_facing,
            varying_planes: planes.varying_planes,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygon_offset_follows_eq_3_10_and_its_clamp() {
        let mut s = PolygonOffsetState { enabled: true, factor: 2.0, units: 3.0, clamp: 0.0 };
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
        assert_eq!(DepthResolution::Fixed(24).r([0.0; 3]), 2.0 / 16_777_215.0);
    }

    #[test]
    fn left_and_bottom_edges_own_their_pixel_centres() {
        // In a CCW triangle with y up: left edges go down, right edges go up, bottom edges go
        // right and top edges go left.
        assert!(edge_owns_boundary(0, -256));
        assert!(!edge_owns_boundary(0, 256));
        assert!(edge_owns_boundary(256, 0));
        assert!(!edge_owns_boundary(-256, 0));
    }
}
