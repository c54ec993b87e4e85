//! Homogeneous clipping (2.12): triangles against the view volume's near and far planes, a guard
//! band in x and y, and user clip distances, before the perspective divide.
//!
//! Rules kept here:
//! - Nothing is divided by w before clipping, so vertices with w = 0 (points at infinity, as in
//!   shadow volumes extruded under an infinite far plane) are handled exactly: with zc = wc the far
//!   test `zc ≤ wc` is inclusive and the vertex stays.
//! - An edge shared by two triangles is cut at the same point in both: the intersection is always
//!   computed from the inside vertex toward the outside one, whatever the edge's direction.
//! - x and y are clipped only against a guard band far outside the viewport (the window
//!   coordinates that fixed-point setup can represent); the rasterizer's scissor does the rest.
//! - With depth clamp on, near and far clipping is off and a `w ≥ ε` plane keeps the divide safe.

use crate::vertex::{ShadedVertex, MAX_CLIP_PLANES};

/// The largest |window x| or |window y| that survives clipping, in pixels. With 8 subpixel bits
/// this keeps fixed-point coordinates within 2^24 and edge products within i64.
pub const GUARD_BAND_PIXELS: f32 = 32768.0;
/// The smallest clip w kept when depth clamp disables the near plane.
pub const MIN_W_DEPTH_CLAMP: f32 = 1.0e-6;
/// Most vertices a clipped triangle can have (3 + one per plane).
pub const MAX_CLIPPED_VERTICES: usize = 3 + 6 + MAX_CLIP_PLANES + 1;

/// One clipping plane: keep where `dot(coefficients, clip) + constant ≥ 0`, or where user clip
/// distance `i` is ≥ 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ClipPlane {
    /// A plane in clip coordinates.
    Clip {
        /// Coefficients of (x, y, z, w).
        coefficients: [f32; 4],
        /// Added to the dot product.
        constant: f32,
    },
    /// User clip distance `i` of the vertex stage.
    User(usize),
}

impl ClipPlane {
    #[inline(always)]
    fn distance(&self, v: &ShadedVertex) -> f32 {
        match *self {
            ClipPlane::Clip { coefficients: [a, b, c, d], constant } => {
                a * v.clip[0] + b * v.clip[1] + c * v.clip[2] + d * v.clip[3] + constant
            }
            ClipPlane::User(i) => v.clip_distances[i],
        }
    }
}

/// Most planes in clip coordinates (near, far and the four guard-band planes).
const MAX_VOLUME_PLANES: usize = 8;

/// The planes a draw clips against.
#[derive(Clone, Debug, PartialEq)]
pub struct ClipVolume {
    planes: Vec<ClipPlane>,
    varyings: usize,
    distances: usize,
    /// The planes in clip coordinates (which come first), coefficient by coefficient for the
    /// outcodes: x, y, z and w coefficients, then the constants; unused lanes are 0.
    volume: [[f32; MAX_VOLUME_PLANES]; 5],
    /// How many planes are in `volume`.
    volume_planes: usize,
}

impl ClipVolume {
    /// The volume for a viewport (centre `cx, cy`, half-size `hw, hh` in pixels), with near/far
    /// clipping unless `depth_clamp`, and `user_planes` clip distances. `varyings` is the number
    /// of varyings to interpolate at new vertices.
    pub fn new(
        center: (f32, f32),
        half_size: (f32, f32),
        depth_clamp: bool,
        user_planes: usize,
        varyings: usize,
    ) -> Self {
        let (cx, cy) = center;
        let (hw, hh) = half_size;
        let l = GUARD_BAND_PIXELS;
        // Window x = cx + hw·x/w must lie in [−L, L]: (L − cx)·w − hw·x ≥ 0 and (L + cx)·w + hw·x ≥ 0.
        // Depth planes first: the guard band then cuts the far-flung vertices they create, which
        // keeps window coordinates, and the planes set up from them, precise.
        let mut planes = Vec::with_capacity(6 + MAX_CLIP_PLANES);
        if depth_clamp {
            planes.push(ClipPlane::Clip { coefficients: [0.0, 0.0, 0.0, 1.0], constant: -MIN_W_DEPTH_CLAMP });
        } else {
            // Near: z ≥ −w. Far: z ≤ w (inclusive, so points at infinity with z = w stay).
            planes.push(ClipPlane::Clip { coefficients: [0.0, 0.0, 1.0, 1.0], constant: 0.0 });
            planes.push(ClipPlane::Clip { coefficients: [0.0, 0.0, -1.0, 1.0], constant: 0.0 });
        }
        planes.extend([
            ClipPlane::Clip { coefficients: [-hw, 0.0, 0.0, l - cx], constant: 0.0 },
            ClipPlane::Clip { coefficients: [hw, 0.0, 0.0, l + cx], constant: 0.0 },
            ClipPlane::Clip { coefficients: [0.0, -hh, 0.0, l - cy], constant: 0.0 },
            ClipPlane::Clip { coefficients: [0.0, hh, 0.0, l + cy], constant: 0.0 },
        ]);
        let mut volume = [[0.0; MAX_VOLUME_PLANES]; 5];
        for (lane, plane) in planes.iter().enumerate() {
            if let ClipPlane::Clip { coefficients, constant } = *plane {
                for (row, value) in volume.iter_mut().zip([
                    coefficients[0],
                    coefficients[1],
                    coefficients[2],
                    coefficients[3],
                    constant,
                ]) {
                    row[lane] = value;
                }
            }
        }
        let volume_planes = planes.len();
        let distances = user_planes.min(MAX_CLIP_PLANES);
        planes.extend((0..distances).map(ClipPlane::User));
        ClipVolume { planes, varyings, distances, volume, volume_planes }
    }

    /// The planes vertex `v` lies outside of (bit i: plane i, NaN counts as outside), as
    /// [`Self::classify`] tests them: a triangle is wholly outside when its vertices' outcodes
    /// share a bit, and crosses the planes of their union otherwise.
    #[inline(always)]
    pub fn outcode(&self, v: &ShadedVertex) -> u32 {
        // The clip-coordinate planes side by side, each lane the arithmetic of
        // `ClipPlane::distance` in its order; lanes past `volume_planes` are dropped.
        let [a, b, c, d, k] = &self.volume;
        let [x, y, z, w] = v.clip;
        let mut code = 0u32;
        for lane in 0..MAX_VOLUME_PLANES {
            let distance = a[lane] * x + b[lane] * y + c[lane] * z + d[lane] * w + k[lane];
            code |= ((distance.is_nan() || distance < 0.0) as u32) << lane;
        }
        code &= (1 << self.volume_planes) - 1;
        for i in 0..self.distances {
            let distance = v.clip_distances[i];
            code |= ((distance.is_nan() || distance < 0.0) as u32) << (self.volume_planes + i);
        }
        code
    }

    /// Classifies a triangle: returns a bit mask of the planes it crosses, or `None` when it lies
    /// entirely outside one plane. A mask of 0 means it is entirely inside.
    #[inline]
    pub fn classify(&self, tri: &[ShadedVertex; 3]) -> Option<u32> {
        let mut crossing = 0u32;
        for (i, plane) in self.planes.iter().enumerate() {
            let d = [plane.distance(&tri[0]), plane.distance(&tri[1]), plane.distance(&tri[2])];
            // NaN counts as outside.
            let outside = d.map(|d| d.is_nan() || d < 0.0);
            if outside[0] && outside[1] && outside[2] {
                return None;
            }
            if outside[0] || outside[1] || outside[2] {
                crossing |= 1 << i;
            }
        }
        Some(crossing)
    }

    /// Clips a triangle against the planes in `crossing` (from [`Self::classify`]). The result
    /// is a convex polygon (fan order, same winding) written to `out`; returns its vertex count,
    /// which is 0 or at least 3.
    pub fn clip(
        &self,
        tri: &[ShadedVertex; 3],
        crossing: u32,
        out: &mut [ShadedVertex; MAX_CLIPPED_VERTICES],
    ) -> usize {
        let mut a = [ShadedVertex::default(); MAX_CLIPPED_VERTICES];
        a[..3].copy_from_slice(tri);
        let mut n = 3;
        let mut b = [ShadedVertex::default(); MAX_CLIPPED_VERTICES];
        for (i, plane) in self.planes.iter().enumerate() {
            if crossing & (1 << i) == 0 {
                continue;
            }
            let mut m = 0;
            for k in 0..n {
                let current = &a[k];
                let next = &a[(k + 1) % n];
                let dc = plane.distance(current);
                let dn = plane.distance(next);
                let current_in = dc >= 0.0;
                let next_in = dn >= 0.0;
                if current_in {
                    b[m] = *current;
                    m += 1;
                }
                if current_in != next_in && m < MAX_CLIPPED_VERTICES {
                    // Always interpolate from the inside vertex to the outside one.
                    let (inside, d_in, outside, d_out) =
                        if current_in { (current, dc, next, dn) } else { (next, dn, current, dc) };
                    let t = d_in / (d_in - d_out);
                    b[m] = self.lerp(inside, outside, t);
                    m += 1;
                }
            }
            std::mem::swap(&mut a, &mut b);
            n = m;
            if n < 3 {
                return 0;
            }
        }
        out[..n].copy_from_slice(&a[..n]);
        n
    }

    #[inline]
    fn lerp(&self, from: &ShadedVertex, to: &ShadedVertex, t: f32) -> ShadedVertex {
        let mut v = *from;
        for i in 0..4 {
            v.clip[i] = from.clip[i] + t * (to.clip[i] - from.clip[i]);
        }
        for i in 0..self.varyings {
            v.varyings[i] = from.varyings[i] + t * (to.varyings[i] - from.varyings[i]);
        }
        for i in 0..self.distances {
            v.clip_distances[i] = from.clip_distances[i] + t * (to.clip_distances[i] - from.clip_distances[i]);
        }
        v
    }
}

/// True when every clip coordinate of the triangle is finite. GL leaves NaN and infinite
/// positions undefined; softgpu drops such triangles before clipping.
#[inline]
pub fn all_finite(tri: &[ShadedVertex; 3]) -> bool {
    tri.iter().all(|v| v.clip.iter().all(|c| c.is_finite()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vertex(clip: [f32; 4]) -> ShadedVertex {
        ShadedVertex { clip, ..Default::default() }
    }

    fn volume() -> ClipVolume {
        ClipVolume::new((32.0, 32.0), (32.0, 32.0), false, 0, 4)
    }

    #[test]
    fn inside_triangles_are_not_clipped() {
        let tri = [vertex([0.0, 0.0, 0.0, 1.0]), vertex([0.5, 0.0, 0.0, 1.0]), vertex([0.0, 0.5, 0.0, 1.0])];
        assert_eq!(volume().classify(&tri), Some(0));
    }

    #[test]
    fn triangles_beyond_far_are_rejected() {
        let tri = [vertex([0.0, 0.0, 2.0, 1.0]), vertex([0.5, 0.0, 2.0, 1.0]), vertex([0.0, 0.5, 2.0, 1.0])];
        assert_eq!(volume().classify(&tri), None);
    }

    #[test]
    fn points_at_infinity_with_z_equal_w_stay() {
        // A shadow-volume cap at infinity: w = 0, z = w (P∞ gives zc = wc exactly).
        let tri = [vertex([0.0, 0.0, 0.0, 0.0]), vertex([0.0, 0.0, 1.0, 1.0]), vertex([0.5, 0.5, 1.0, 1.0])];
        let crossing = volume().classify(&tri).unwrap();
        let mut out = [ShadedVertex::default(); MAX_CLIPPED_VERTICES];
        let n = volume().clip(&tri, crossing, &mut out);
        assert!(n >= 3);
        for v in &out[..n] {
            assert!(v.clip[2] <= v.clip[3]);
        }
    }

    #[test]
    fn near_clipping_cuts_at_w_equals_minus_z_and_never_divides_by_zero() {
        let tri = [vertex([0.0, 0.0, -2.0, -1.0]), vertex([0.5, 0.0, 0.5, 1.0]), vertex([0.0, 0.5, 0.5, 1.0])];
        let v = volume();
        let crossing = v.classify(&tri).unwrap();
        let mut out = [ShadedVertex::default(); MAX_CLIPPED_VERTICES];
        let n = v.clip(&tri, crossing, &mut out);
        assert_eq!(n, 4);
        for p in &out[..n] {
            assert!(p.clip[2] + p.clip[3] >= -1e-6, "{:?}", p.clip);
            assert!(p.clip[3] > 0.0);
        }
    }

    #[test]
    fn shared_edges_are_cut_identically_in_both_directions() {
        let p = vertex([0.3, 0.1, -3.0, -1.0]);
        let q = vertex([0.2, -0.4, 0.7, 1.3]);
        let r = vertex([-0.5, 0.5, 0.2, 1.0]);
        let s = vertex([0.9, 0.2, 0.1, 1.0]);
        let v = volume();
        let mut out1 = [ShadedVertex::default(); MAX_CLIPPED_VERTICES];
        let mut out2 = [ShadedVertex::default(); MAX_CLIPPED_VERTICES];
        let t1 = [p, q, r];
        let t2 = [q, p, s];
        let n1 = v.clip(&t1, v.classify(&t1).unwrap(), &mut out1);
        let n2 = v.clip(&t2, v.classify(&t2).unwrap(), &mut out2);
        let cut1: Vec<_> = out1[..n1].iter().map(|v| v.clip).filter(|c| c != &q.clip && c != &r.clip).collect();
        let cut2: Vec<_> = out2[..n2].iter().map(|v| v.clip).filter(|c| c != &q.clip && c != &s.clip).collect();
        // The point where edge pq meets the near plane appears bit-identically in both.
        assert!(cut1.iter().any(|c| cut2.contains(c)), "{cut1:?} vs {cut2:?}");
    }

    #[test]
    fn outcodes_classify_as_triangles_do() {
        let mut seed = 99u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 40) as f32 / (1u64 << 24) as f32) * 4.0 - 2.0
        };
        for depth_clamp in [false, true] {
            let v = ClipVolume::new((640.0, 360.0), (640.0, 360.0), depth_clamp, 2, 4);
            for i in 0..5000 {
                let tri: [ShadedVertex; 3] = std::array::from_fn(|_| {
                    let mut p = vertex([next(), next(), next(), next() * 0.5 + 0.5]);
                    p.clip_distances[0] = next();
                    p.clip_distances[1] = if i % 97 == 0 { f32::NAN } else { next() };
                    // Some vertices far outside the guard band.
                    if i % 5 == 0 {
                        p.clip[0] *= 1.0e5;
                    }
                    p
                });
                let codes = tri.each_ref().map(|p| v.outcode(p));
                let combined = (codes[0] & codes[1] & codes[2] == 0).then_some(codes[0] | codes[1] | codes[2]);
                assert_eq!(combined, v.classify(&tri), "triangle {i}: {tri:?}");
            }
        }
    }

    #[test]
    fn non_finite_triangles_are_recognised() {
        let ok = [vertex([0.0, 0.0, 0.0, 1.0]); 3];
        assert!(all_finite(&ok));
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let mut tri = ok;
            tri[1].clip[2] = bad;
            assert!(!all_finite(&tri));
        }
    }
}
