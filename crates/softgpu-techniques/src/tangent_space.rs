//! Tangent space on triangles: the lecture's frame (T = P_u/|P_u|, B = N × T) from positions and
//! texture coordinates, per-vertex parametric derivatives, and R = (T B N) in both directions.

use glam::{Vec2, Vec3};

/// An orthonormal frame: R = (T B N) maps tangent-space vectors to object space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Tangent, along increasing s.
    pub t: Vec3,
    /// Bitangent, along increasing t (B = w·(N × T)).
    pub b: Vec3,
    /// Normal.
    pub n: Vec3,
}

impl Frame {
    /// The frame of a unit normal and a tangent `[x, y, z, w]` (w the handedness, as MikkTSpace
    /// and glTF store it): T is made orthogonal to N (Gram–Schmidt), B = w·(N × T). Returns `None`
    /// when the tangent is parallel to the normal, zero or not finite.
    pub fn from_tangent(normal: Vec3, tangent: [f32; 4]) -> Option<Frame> {
        let n = normal.try_normalize()?;
        let t = Vec3::new(tangent[0], tangent[1], tangent[2]);
        let t = (t - n * n.dot(t)).try_normalize()?;
        let w = if tangent[3] < 0.0 { -1.0 } else { 1.0 };
        Some(Frame { t, b: n.cross(t) * w, n })
    }

    /// R·v: a tangent-space vector (components along T, B, N) in object space.
    pub fn to_object(&self, v: Vec3) -> Vec3 {
        self.t * v.x + self.b * v.y + self.n * v.z
    }

    /// Rᵀ·v = R⁻¹·v: an object-space vector in tangent space (T·v, B·v, N·v).
    pub fn to_tangent(&self, v: Vec3) -> Vec3 {
        Vec3::new(self.t.dot(v), self.b.dot(v), self.n.dot(v))
    }
}

/// The parametric derivatives and the lecture's frame of one triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleFrame {
    /// ∂P/∂s (not normalized: its length is the "length of parametric derivatives" of the
    /// Distortions slide).
    pub p_u: Vec3,
    /// ∂P/∂t.
    pub p_v: Vec3,
    /// The lecture's frame: N the face normal (CCW winding), T = P_u/|P_u|, B = N × T.
    pub frame: Frame,
    /// +1 when (P_u × P_v) points along N (the texture is not mirrored), −1 otherwise.
    pub handedness: f32,
}

/// The lecture's tangent frame of the triangle `p` with texture coordinates `uv`: solves
/// (P1 − P0, P2 − P0) = (P_u P_v)·(Δuv) for P_u and P_v. Returns `None` for a triangle degenerate
/// in space or in texture coordinates, or with non-finite input.
pub fn triangle_frame(p: [Vec3; 3], uv: [Vec2; 3]) -> Option<TriangleFrame> {
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let (d1, d2) = (uv[1] - uv[0], uv[2] - uv[0]);
    let det = d1.x * d2.y - d2.x * d1.y;
    if !det.is_finite() || det.abs() < 1e-12 {
        return None;
    }
    let p_u = (e1 * d2.y - e2 * d1.y) / det;
    let p_v = (e2 * d1.x - e1 * d2.x) / det;
    let n = e1.cross(e2).try_normalize()?;
    // P_u lies in the triangle's plane; T = P_u/|P_u|.
    let t = p_u.try_normalize()?;
    let frame = Frame { t, b: n.cross(t), n };
    let handedness = if p_u.cross(p_v).dot(n) < 0.0 { -1.0 } else { 1.0 };
    Some(TriangleFrame { p_u, p_v, frame, handedness })
}

/// Per-vertex results of [`vertex_frames`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VertexFrames {
    /// The lecture's tangent per vertex `[x, y, z, w]`: the area-weighted sum of the adjacent
    /// triangles' P_u, made orthogonal to the vertex normal and normalized; w the handedness.
    pub tangents: Vec<[f32; 4]>,
    /// Area-weighted average ∂P/∂s per vertex (for eye-space bump mapping).
    pub p_u: Vec<[f32; 3]>,
    /// Area-weighted average ∂P/∂t per vertex.
    pub p_v: Vec<[f32; 3]>,
}

/// The lecture's frame at every vertex of an indexed triangle list (`indices` in threes).
/// Triangles with an index out of range or degenerate in space or texture are skipped; a vertex
/// no triangle gives a frame gets T = any unit vector orthogonal to its normal and w = +1.
pub fn vertex_frames(positions: &[[f32; 3]], normals: &[[f32; 3]], uvs: &[[f32; 2]], indices: &[u32]) -> VertexFrames {
    let count = positions.len().min(normals.len()).min(uvs.len());
    let mut sum_u = vec![Vec3::ZERO; count];
    let mut sum_v = vec![Vec3::ZERO; count];
    let mut weight = vec![0.0f32; count];
    let mut hand = vec![0.0f32; count];
    for tri in indices.chunks_exact(3) {
        let idx = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
        if idx.iter().any(|&i| i >= count) {
            continue;
        }
        let p = idx.map(|i| Vec3::from(positions[i]));
        let uv = idx.map(|i| Vec2::from(uvs[i]));
        let Some(f) = triangle_frame(p, uv) else { continue };
        let area = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length();
        for &i in &idx {
            sum_u[i] += f.p_u * area;
            sum_v[i] += f.p_v * area;
            weight[i] += area;
            hand[i] += f.handedness * area;
        }
    }
    let mut out = VertexFrames::default();
    for i in 0..count {
        let n = Vec3::from(normals[i]).try_normalize().unwrap_or(Vec3::Z);
        let (pu, pv) =
            if weight[i] > 0.0 { (sum_u[i] / weight[i], sum_v[i] / weight[i]) } else { (Vec3::ZERO, Vec3::ZERO) };
        let t = (pu - n * n.dot(pu)).try_normalize().unwrap_or_else(|| n.any_orthonormal_vector());
        let w = if hand[i] < 0.0 { -1.0 } else { 1.0 };
        out.tangents.push([t.x, t.y, t.z, w]);
        out.p_u.push(pu.to_array());
        out.p_v.push(pv.to_array());
    }
    out
}

/// Angle in radians between two directions (0 when either is zero).
pub fn angle_between(a: Vec3, b: Vec3) -> f32 {
    let (la, lb) = (a.length(), b.length());
    if la == 0.0 || lb == 0.0 || !(la * lb).is_finite() {
        return 0.0;
    }
    (a.dot(b) / (la * lb)).clamp(-1.0, 1.0).acos()
}
