//! Ray-cast visibility reference for hard shadows from a point light: a BVH over world-space triangles in plain f64, sharing no code with the pipeline.
//!
//! Per pixel centre, the eye ray from the near plane finds its first triangle (no face culling);
//! a shadow segment from that point to the light then decides lit or shadowed. Only the
//! triangles and the camera matrix come from the scene, as `f32` data; every computation here
//! is written out in `f64` (no glam, no softgpu). A shadow-map test can call
//! [`reference_mask`] with its own scene's triangles, camera and light to get the same table.
#![allow(dead_code)] // each test binary uses part of it

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn add_scaled(a: V3, d: V3, t: f64) -> V3 {
    [a[0] + t * d[0], a[1] + t * d[1], a[2] + t * d[2]]
}

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// What a pixel centre sees.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Visibility {
    /// No triangle.
    Background,
    /// A surface the light reaches.
    Lit,
    /// A surface with a triangle between it and the light.
    Shadowed,
}

/// The camera of a reference image.
#[derive(Clone, Copy, Debug)]
pub struct RefCamera {
    /// Clip from world, column-major (`columns[c][r]`, glam's `to_cols_array_2d`).
    pub clip_from_world: [[f64; 4]; 4],
    /// GL viewport `x, y, width, height` in pixels (y from the bottom).
    pub viewport: [i64; 4],
    /// Target width in pixels.
    pub width: u32,
    /// Target height in pixels.
    pub height: u32,
}

#[derive(Clone, Copy, Debug)]
struct Node {
    min: V3,
    max: V3,
    /// Leaf: first triangle; inner: index of the left child (the right one is `left + 1`).
    first: usize,
    /// Leaf: triangle count; inner: 0.
    count: usize,
}

/// A bounding-volume hierarchy over triangles (median split on the longest centroid axis).
pub struct Bvh {
    triangles: Vec<[V3; 3]>,
    nodes: Vec<Node>,
}

const LEAF: usize = 4;

impl Bvh {
    /// The hierarchy of `triangles` (world space); triangles with a non-finite corner are left out.
    pub fn new(triangles: &[[[f32; 3]; 3]]) -> Self {
        let mut triangles: Vec<[V3; 3]> = triangles
            .iter()
            .map(|t| t.map(|p| p.map(f64::from)))
            .filter(|t| t.iter().flatten().all(|c| c.is_finite()))
            .collect();
        let mut nodes = vec![Node { min: [0.0; 3], max: [0.0; 3], first: 0, count: 0 }];
        let n = triangles.len();
        build(&mut triangles, &mut nodes, 0, 0, n);
        Bvh { triangles, nodes }
    }

    /// The smallest `t` in `(t_min, t_max)` where `origin + t·dir` hits a triangle (either side).
    pub fn first_hit(&self, origin: V3, dir: V3, t_min: f64, t_max: f64) -> Option<f64> {
        self.trace(origin, dir, t_min, t_max, false)
    }

    /// Whether any triangle is hit with `t` in `(t_min, t_max)`.
    pub fn occluded(&self, origin: V3, dir: V3, t_min: f64, t_max: f64) -> bool {
        self.trace(origin, dir, t_min, t_max, true).is_some()
    }

    fn trace(&self, origin: V3, dir: V3, t_min: f64, mut t_max: f64, any: bool) -> Option<f64> {
        if self.triangles.is_empty() {
            return None;
        }
        let inv = dir.map(|d| 1.0 / d);
        let mut best = None;
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            let node = self.nodes[i];
            if !slab(node.min, node.max, origin, inv, t_min, t_max) {
                continue;
            }
            if node.count == 0 {
                stack.push(node.first);
                stack.push(node.first + 1);
                continue;
            }
            for t in &self.triangles[node.first..node.first + node.count] {
                if let Some(h) = intersect(t, origin, dir, t_min, t_max) {
                    if any {
                        return Some(h);
                    }
                    t_max = h;
                    best = Some(h);
                }
            }
        }
        best
    }
}

fn bounds(triangles: &[[V3; 3]]) -> (V3, V3) {
    let mut min = [f64::INFINITY; 3];
    let mut max = [f64::NEG_INFINITY; 3];
    for p in triangles.iter().flatten() {
        for k in 0..3 {
            min[k] = min[k].min(p[k]);
            max[k] = max[k].max(p[k]);
        }
    }
    (min, max)
}

fn build(triangles: &mut [[V3; 3]], nodes: &mut Vec<Node>, node: usize, start: usize, end: usize) {
    let (min, max) = bounds(&triangles[start..end]);
    nodes[node] = Node { min, max, first: start, count: end - start };
    if end - start <= LEAF {
        return;
    }
    let centroid = |t: &[V3; 3], k: usize| t[0][k] + t[1][k] + t[2][k];
    let (mut cmin, mut cmax) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for t in &triangles[start..end] {
        for k in 0..3 {
            cmin[k] = cmin[k].min(centroid(t, k));
            cmax[k] = cmax[k].max(centroid(t, k));
        }
    }
    let axis = (0..3).max_by(|&a, &b| (cmax[a] - cmin[a]).total_cmp(&(cmax[b] - cmin[b]))).unwrap();
    let mid = (start + end) / 2;
    triangles[start..end].select_nth_unstable_by(mid - start, |a, b| centroid(a, axis).total_cmp(&centroid(b, axis)));
    let left = nodes.len();
    nodes.push(nodes[node]);
    nodes.push(nodes[node]);
    nodes[node] = Node { min, max, first: left, count: 0 };
    build(triangles, nodes, left, start, mid);
    build(triangles, nodes, left + 1, mid, end);
}

/// Whether the ray meets the box `[min, max]` within `(t_min, t_max)`.
fn slab(min: V3, max: V3, origin: V3, inv: V3, t_min: f64, t_max: f64) -> bool {
    let (mut t0, mut t1) = (t_min, t_max);
    for k in 0..3 {
        let (a, b) = ((min[k] - origin[k]) * inv[k], (max[k] - origin[k]) * inv[k]);
        // NaN (0 · ∞ for a ray in the slab's plane) keeps the interval.
        let (near, far) = if a <= b { (a, b) } else { (b, a) };
        if near > t0 {
            t0 = near;
        }
        if far < t1 {
            t1 = far;
        }
        if t0 > t1 {
            return false;
        }
    }
    true
}

/// Möller–Trumbore, both sides, `t` strictly inside `(t_min, t_max)`.
fn intersect(t: &[V3; 3], origin: V3, dir: V3, t_min: f64, t_max: f64) -> Option<f64> {
    let (e1, e2) = (sub(t[1], t[0]), sub(t[2], t[0]));
    let p = cross(dir, e2);
    let det = dot(e1, p);
    if det.abs() < 1e-300 {
        return None;
    }
    let s = sub(origin, t[0]);
    let u = dot(s, p) / det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = cross(s, e1);
    let v = dot(dir, q) / det;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let h = dot(e2, q) / det;
    (h > t_min && h < t_max).then_some(h)
}

/// The first hit by testing every triangle (to check [`Bvh`]).
pub fn first_hit_linear(triangles: &[[[f32; 3]; 3]], origin: V3, dir: V3, t_min: f64, t_max: f64) -> Option<f64> {
    triangles
        .iter()
        .filter_map(|t| intersect(&t.map(|p| p.map(f64::from)), origin, dir, t_min, t_max))
        .min_by(f64::total_cmp)
}

/// The inverse of a column-major 4×4 matrix by Gauss–Jordan elimination with partial pivoting.
fn inverse(m: [[f64; 4]; 4]) -> Option<[[f64; 4]; 4]> {
    // Row-major working copy: a[r][c] = m[c][r], augmented with the identity.
    let mut a = [[0.0; 8]; 4];
    for r in 0..4 {
        for c in 0..4 {
            a[r][c] = m[c][r];
        }
        a[r][4 + r] = 1.0;
    }
    for col in 0..4 {
        let pivot = (col..4).max_by(|&x, &y| a[x][col].abs().total_cmp(&a[y][col].abs()))?;
        if a[pivot][col].abs() < 1e-300 {
            return None;
        }
        a.swap(col, pivot);
        let d = a[col][col];
        for v in a[col].iter_mut() {
            *v /= d;
        }
        for r in 0..4 {
            if r != col {
                let f = a[r][col];
                let row = a[col];
                for (v, p) in a[r].iter_mut().zip(row) {
                    *v -= f * p;
                }
            }
        }
    }
    let mut out = [[0.0; 4]; 4];
    for r in 0..4 {
        for c in 0..4 {
            out[c][r] = a[r][4 + c];
        }
    }
    Some(out)
}

fn transform(m: &[[f64; 4]; 4], p: [f64; 4]) -> [f64; 4] {
    std::array::from_fn(|r| (0..4).map(|c| m[c][r] * p[c]).sum())
}

/// The reference visibility of every pixel, rows top-down (as `read_rgba8_top_down`): the eye
/// ray through each pixel centre starts on the near plane (what the pipeline's near clipping
/// keeps) and ends at the far plane (none for an infinite projection); its first hit is
/// [`Visibility::Lit`] when the segment to `light` meets no triangle strictly between them
/// (`t` in `(1e-6, 1 − 1e-6)` of the segment), else [`Visibility::Shadowed`]. Pixels outside the
/// viewport and rays that hit nothing are [`Visibility::Background`].
pub fn reference_mask(triangles: &[[[f32; 3]; 3]], camera: &RefCamera, light: [f64; 3]) -> Vec<Visibility> {
    let bvh = Bvh::new(triangles);
    let (w, h) = (camera.width as usize, camera.height as usize);
    let Some(world_from_clip) = inverse(camera.clip_from_world) else {
        return vec![Visibility::Background; w * h];
    };
    let [vx, vy, vw, vh] = camera.viewport.map(|v| v as f64);
    let mut out = Vec::with_capacity(w * h);
    for row in 0..h {
        let y = (h - 1 - row) as f64; // window y, from the bottom
        for x in 0..w {
            let (px, py) = (x as f64 + 0.5, y + 0.5);
            if px < vx || px >= vx + vw || py < vy || py >= vy + vh {
                out.push(Visibility::Background);
                continue;
            }
            let (nx, ny) = (2.0 * (px - vx) / vw - 1.0, 2.0 * (py - vy) / vh - 1.0);
            let near = transform(&world_from_clip, [nx, ny, -1.0, 1.0]);
            let mid = transform(&world_from_clip, [nx, ny, 0.0, 1.0]);
            let far = transform(&world_from_clip, [nx, ny, 1.0, 1.0]);
            let origin = [near[0] / near[3], near[1] / near[3], near[2] / near[3]];
            let dir = sub([mid[0] / mid[3], mid[1] / mid[3], mid[2] / mid[3]], origin);
            let t_far = if far[3].abs() > 1e-12 * far.iter().map(|c| c.abs()).fold(0.0, f64::max) {
                dot(sub([far[0] / far[3], far[1] / far[3], far[2] / far[3]], origin), dir) / dot(dir, dir)
            } else {
                f64::INFINITY
            };
            out.push(match bvh.first_hit(origin, dir, 0.0, t_far) {
                None => Visibility::Background,
                Some(t) => {
                    let p = add_scaled(origin, dir, t);
                    if bvh.occluded(p, sub(light, p), 1e-6, 1.0 - 1e-6) {
                        Visibility::Shadowed
                    } else {
                        Visibility::Lit
                    }
                }
            });
        }
    }
    out
}

/// Agreement of a mask with the reference.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Agreement {
    /// Pixels compared (the whole image).
    pub pixels: usize,
    /// Reference pixels on a surface (lit or shadowed).
    pub surface: usize,
    /// Reference pixels in shadow.
    pub shadowed: usize,
    /// Pixels within 1 px (8-neighbourhood) of a change of the reference's class: silhouette and
    /// shadow edges.
    pub edge: usize,
    /// Disagreements away from edges.
    pub interior_disagree: usize,
    /// Disagreements on edge pixels.
    pub edge_disagree: usize,
}

impl Agreement {
    /// Interior disagreements as a fraction of the non-edge pixels.
    pub fn interior_fraction(&self) -> f64 {
        self.interior_disagree as f64 / (self.pixels - self.edge).max(1) as f64
    }

    /// All disagreements as a fraction of all pixels.
    pub fn total_fraction(&self) -> f64 {
        (self.interior_disagree + self.edge_disagree) as f64 / self.pixels.max(1) as f64
    }
}

/// Compares `mask` with `reference` (both `width × height`, same row order).
pub fn compare(mask: &[Visibility], reference: &[Visibility], width: usize, height: usize) -> Agreement {
    assert_eq!((mask.len(), reference.len()), (width * height, width * height));
    let mut a = Agreement { pixels: width * height, ..Default::default() };
    for y in 0..height {
        for x in 0..width {
            let i = y * width + x;
            let r = reference[i];
            a.surface += (r != Visibility::Background) as usize;
            a.shadowed += (r == Visibility::Shadowed) as usize;
            let edge = (y.saturating_sub(1)..(y + 2).min(height))
                .any(|ny| (x.saturating_sub(1)..(x + 2).min(width)).any(|nx| reference[ny * width + nx] != r));
            a.edge += edge as usize;
            if mask[i] != r {
                if edge {
                    a.edge_disagree += 1;
                } else {
                    a.interior_disagree += 1;
                }
            }
        }
    }
    a
}
