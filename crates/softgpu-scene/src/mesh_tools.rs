//! Mesh tools: procedural meshes, welding, MikkTSpace tangents, edge adjacency and silhouettes.
//!
//! Everything here is plain data ([`TriangleMesh`]: indexed triangle lists). Conventions:
//! * every procedural mesh winds its triangles counter-clockwise seen from outside (or from the side
//!   its normals point to), with unit normals and texcoords;
//! * tangents are `[x, y, z, w]` with `w = ±1` the MikkTSpace handedness: the bitangent (the
//!   direction of +t) is `w · (N × T)`;
//! * [`TriangleMesh::to_mesh`] puts texcoords in texture unit 0 as `(s, t, 0, 1)` and tangents in
//!   texture unit 1 as `(x, y, z, w)`.

use std::collections::HashMap;
use std::f32::consts::PI;

use glam::Vec3;
use softgpu::{Attribute, Topology, VertexAttributes};
use thiserror::Error;

use crate::Mesh;

/// Errors of the mesh tools.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum MeshError {
    /// A mesh that must be closed (a shadow-volume occluder) has open edges.
    #[error(
        "mesh '{mesh}' is not closed: {open_edges} open edge(s); shadow volumes need a closed 2-manifold \
         occluder - weld it, close it, or draw it with the scene's open-edge fallback (open edges always \
         extruded as silhouettes, two-sided caps)"
    )]
    NotClosed {
        /// The mesh.
        mesh: String,
        /// How many edges have only one face.
        open_edges: usize,
    },
    /// An edge is shared by more than two triangles.
    #[error("non-manifold edge ({v0}, {v1}): shared by {faces} triangles (at most 2 allowed)")]
    NonManifoldEdge {
        /// First vertex (position-welded index).
        v0: u32,
        /// Second vertex.
        v1: u32,
        /// How many triangles share it.
        faces: usize,
    },
    /// Two triangles run along a shared edge in the same direction (inconsistent winding).
    #[error(
        "edge ({v0}, {v1}) is traversed in the same direction by triangles {face0} and {face1}: inconsistent winding"
    )]
    InconsistentWinding {
        /// First vertex.
        v0: u32,
        /// Second vertex.
        v1: u32,
        /// One triangle.
        face0: u32,
        /// The other.
        face1: u32,
    },
    /// Tangent generation needs one texcoord per vertex.
    #[error("tangent generation needs texcoords: the mesh has {texcoords} texcoord(s) for {vertices} vertices")]
    MissingTexcoords {
        /// Vertex count.
        vertices: usize,
        /// Texcoord count.
        texcoords: usize,
    },
    /// Tangent generation needs one normal per vertex.
    #[error("tangent generation needs normals: the mesh has {normals} normal(s) for {vertices} vertices")]
    MissingNormals {
        /// Vertex count.
        vertices: usize,
        /// Normal count.
        normals: usize,
    },
    /// The index list is not a triangle list over the vertices.
    #[error("bad index list: {0}")]
    BadIndices(String),
    /// MikkTSpace rejected the geometry.
    #[error("MikkTSpace could not generate tangents for this geometry")]
    TangentGeneration,
}

/// An indexed triangle list with per-vertex attributes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    /// Object-space positions.
    pub positions: Vec<[f32; 3]>,
    /// Unit normals, one per vertex (or empty).
    pub normals: Vec<[f32; 3]>,
    /// Texcoords (s, t), one per vertex (or empty).
    pub texcoords: Vec<[f32; 2]>,
    /// Tangents `[x, y, z, w]`, `w = ±1` the handedness (bitangent = `w · (N × T)`).
    pub tangents: Option<Vec<[f32; 4]>>,
    /// Triangles, three indices each, CCW seen from the front.
    pub indices: Vec<u32>,
}

impl TriangleMesh {
    /// The number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// The vertex arrays for drawing: positions (w = 1), normals, texcoords in unit 0 as
    /// `(s, t, 0, 1)` and tangents in unit 1 as `(x, y, z, w)`; indexed triangle list. Without
    /// texcoords but with tangents, unit 0 gets the constant `(0, 0, 0, 1)`.
    pub fn to_mesh(&self) -> Mesh {
        let positions = self.positions.iter().map(|p| [p[0], p[1], p[2], 1.0]).collect();
        let mut attributes = VertexAttributes::from_positions(positions);
        if !self.normals.is_empty() {
            attributes.normals = Attribute::PerVertex(self.normals.clone());
        }
        if !self.texcoords.is_empty() {
            attributes
                .texcoords
                .push(Attribute::PerVertex(self.texcoords.iter().map(|t| [t[0], t[1], 0.0, 1.0]).collect()));
        }
        if let Some(tangents) = &self.tangents {
            if attributes.texcoords.is_empty() {
                attributes.texcoords.push(Attribute::Constant([0.0, 0.0, 0.0, 1.0]));
            }
            attributes.texcoords.push(Attribute::PerVertex(tangents.clone()));
        }
        Mesh { attributes, indices: Some(self.indices.clone()), topology: Topology::TriangleList }
    }

    fn check_indices(&self) -> Result<(), MeshError> {
        check_indices(self.positions.len(), &self.indices)
    }
}

fn check_indices(vertices: usize, indices: &[u32]) -> Result<(), MeshError> {
    if indices.len() / 3 * 3 != indices.len() {
        return Err(MeshError::BadIndices(format!("{} indices is not a multiple of 3", indices.len())));
    }
    if let Some(&i) = indices.iter().find(|&&i| i as usize >= vertices) {
        return Err(MeshError::BadIndices(format!("index {i} out of range for {vertices} vertices")));
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Procedural meshes
// ---------------------------------------------------------------------------------------------

/// A `width × depth` plane at y = 0 centred on the origin, normal +y, as a `segments × segments`
/// grid ((segments+1)² vertices), CCW seen from +y. Texcoords: s = 0..1 along +x, t = 0..1 along
/// −z, so MikkTSpace gives T = +x, w = +1.
pub fn plane(width: f32, depth: f32, segments: u32) -> TriangleMesh {
    let n = segments.max(1);
    let mut mesh = TriangleMesh::default();
    for j in 0..=n {
        for i in 0..=n {
            let (fs, ft) = (i as f32 / n as f32, j as f32 / n as f32);
            // Row j runs along +x at z = depth/2 − ft·depth.
            mesh.positions.push([(fs - 0.5) * width, 0.0, (0.5 - ft) * depth]);
            mesh.normals.push([0.0, 1.0, 0.0]);
            mesh.texcoords.push([fs, ft]);
        }
    }
    let row = n + 1;
    for j in 0..n {
        for i in 0..n {
            let a = j * row + i;
            let (b, c, d) = (a + 1, a + 1 + row, a + row);
            // a → b is +x, a → d is −z: (a, b, c) is CCW seen from +y.
            mesh.indices.extend_from_slice(&[a, b, c, a, c, d]);
        }
    }
    mesh
}

/// An axis-aligned cube of edge `size` centred on the origin: 24 vertices (4 per face), per-face
/// normals and texcoords (0..1 on each face), CCW seen from outside.
pub fn cube(size: f32) -> TriangleMesh {
    let h = 0.5 * size;
    // (normal, s axis, t axis); s × t = normal so the quad (−s−t, +s−t, +s+t, −s+t) is CCW from outside.
    let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
        ([1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]),
        ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        ([0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]),
        ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
    ];
    let mut mesh = TriangleMesh::default();
    for (f, (n, s, t)) in faces.iter().enumerate() {
        let base = 4 * f as u32;
        for (us, ut) in [(-1.0f32, -1.0f32), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let p: [f32; 3] = std::array::from_fn(|k| h * (n[k] + us * s[k] + ut * t[k]));
            mesh.positions.push(p);
            mesh.normals.push(*n);
            mesh.texcoords.push([0.5 * (us + 1.0), 0.5 * (ut + 1.0)]);
        }
        mesh.indices.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    mesh
}

fn sphere_normal(phi: f32, theta: f32) -> [f32; 3] {
    [phi.sin() * theta.cos(), phi.cos(), phi.sin() * theta.sin()]
}

/// The UV sphere of SCENES.md (y up), welded: single pole vertices at (0, ±r, 0), rings k =
/// 1..stacks−1 at polar angle π·k/stacks, slice s at θ = 2π·s/slices, `n = (sin φ cos θ, cos φ,
/// sin φ sin θ)`, wrap-around indices: 2 + (stacks−1)·slices vertices and 2·slices·(stacks−1)
/// triangles (482 and 960 for 32 × 16), closed, CCW from outside. Texcoords s = 1 − θ/2π, t = 1 − φ/π
/// wrap at the seam (s jumps from 1/slices back to 1), so use [`uv_sphere`] to texture.
pub fn uv_sphere_welded(radius: f32, slices: u32, stacks: u32) -> TriangleMesh {
    let (slices, stacks) = (slices.max(3), stacks.max(2));
    let mut mesh = TriangleMesh::default();
    let push = |mesh: &mut TriangleMesh, n: [f32; 3], st: [f32; 2]| {
        mesh.positions.push(n.map(|c| c * radius));
        mesh.normals.push(n);
        mesh.texcoords.push(st);
    };
    push(&mut mesh, [0.0, 1.0, 0.0], [0.5, 1.0]);
    for k in 1..stacks {
        let phi = PI * k as f32 / stacks as f32;
        for s in 0..slices {
            let theta = 2.0 * PI * s as f32 / slices as f32;
            push(
                &mut mesh,
                sphere_normal(phi, theta),
                [1.0 - s as f32 / slices as f32, 1.0 - k as f32 / stacks as f32],
            );
        }
    }
    push(&mut mesh, [0.0, -1.0, 0.0], [0.5, 0.0]);
    let bottom = mesh.positions.len() as u32 - 1;
    let ring = |k: u32, s: u32| 1 + (k - 1) * slices + s % slices;
    for s in 0..slices {
        // θ grows toward +z from +x: seen from outside (above), (top, s+1, s) is CCW.
        mesh.indices.extend_from_slice(&[0, ring(1, s + 1), ring(1, s)]);
    }
    for k in 1..stacks - 1 {
        for s in 0..slices {
            let (a, b, c, d) = (ring(k, s), ring(k, s + 1), ring(k + 1, s + 1), ring(k + 1, s));
            mesh.indices.extend_from_slice(&[a, b, c, a, c, d]);
        }
    }
    for s in 0..slices {
        mesh.indices.extend_from_slice(&[bottom, ring(stacks - 1, s), ring(stacks - 1, s + 1)]);
    }
    orient_outward(&mut mesh, Vec3::ZERO);
    mesh
}

/// A texturable UV sphere (y up) with the same rings and triangles as [`uv_sphere_welded`] but a
/// seam: each ring has `slices + 1` vertices (s = 1 − θ/2π, running left to right seen from
/// outside, the last repeating the first position)
/// and each pole one vertex per slice (s at the slice middle); t = 1 at the top, 0 at the bottom.
/// Welded by position it is the closed [`uv_sphere_welded`] topology.
pub fn uv_sphere(radius: f32, slices: u32, stacks: u32) -> TriangleMesh {
    let (slices, stacks) = (slices.max(3), stacks.max(2));
    let mut mesh = TriangleMesh::default();
    let row = slices + 1;
    for k in 0..=stacks {
        let phi = PI * k as f32 / stacks as f32;
        for s in 0..=slices {
            let pole = k == 0 || k == stacks;
            let fs = if pole { (s as f32 + 0.5) / slices as f32 } else { s as f32 / slices as f32 };
            // θ grows toward the viewer's left seen from outside: s = 1 − θ/2π runs to the right.
            let fs = 1.0 - fs;
            let n = if k == 0 {
                [0.0, 1.0, 0.0]
            } else if k == stacks {
                [0.0, -1.0, 0.0]
            } else {
                // s % slices so the seam column has bit-identical positions to column 0.
                sphere_normal(phi, 2.0 * PI * (s % slices) as f32 / slices as f32)
            };
            mesh.positions.push(n.map(|c| c * radius));
            mesh.normals.push(n);
            mesh.texcoords.push([fs, 1.0 - k as f32 / stacks as f32]);
        }
    }
    let v = |k: u32, s: u32| k * row + s;
    for k in 0..stacks {
        for s in 0..slices {
            let (a, b, c, d) = (v(k, s), v(k, s + 1), v(k + 1, s + 1), v(k + 1, s));
            if k == 0 {
                mesh.indices.extend_from_slice(&[a, c, d]);
            } else if k == stacks - 1 {
                mesh.indices.extend_from_slice(&[a, b, d]);
            } else {
                mesh.indices.extend_from_slice(&[a, b, c, a, c, d]);
            }
        }
    }
    orient_outward(&mut mesh, Vec3::ZERO);
    mesh
}

/// Flips every triangle whose geometric normal points toward `centre` (for star-shaped meshes).
fn orient_outward(mesh: &mut TriangleMesh, centre: Vec3) {
    for t in mesh.indices.chunks_mut(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| Vec3::from(mesh.positions[i as usize]));
        if (b - a).cross(c - a).dot((a + b + c) / 3.0 - centre) < 0.0 {
            t.swap(1, 2);
        }
    }
}

fn torus_point(major: f32, minor: f32, u: f32, v: f32) -> ([f32; 3], [f32; 3]) {
    let (su, cu, sv, cv) = (u.sin(), u.cos(), v.sin(), v.cos());
    ([(major + minor * cv) * cu, (major + minor * cv) * su, minor * sv], [cv * cu, cv * su, sv])
}

/// The welded torus of SCENES.md (axis +z): `nu × nv` vertices (index `i·nv + j`), u = 2πi/nu,
/// v = 2πj/nv, `P = ((R + r cos v) cos u, (R + r cos v) sin u, r sin v)`, `N = (cos v cos u,
/// cos v sin u, sin v)`; quad (i, j) → a = (i, j), b = (i+1, j), c = (i+1, j+1), d = (i, j+1)
/// with wrap-around, triangles (a, b, c), (a, c, d). A closed 2-manifold. Texcoords are i/nu,
/// j/nv (they wrap at the seams; use [`torus_seamed`] to texture).
pub fn torus_welded(major: f32, minor: f32, nu: u32, nv: u32) -> TriangleMesh {
    let (nu, nv) = (nu.max(3), nv.max(3));
    let mut mesh = TriangleMesh::default();
    for i in 0..nu {
        for j in 0..nv {
            let (u, v) = (2.0 * PI * i as f32 / nu as f32, 2.0 * PI * j as f32 / nv as f32);
            let (p, n) = torus_point(major, minor, u, v);
            mesh.positions.push(p);
            mesh.normals.push(n);
            mesh.texcoords.push([i as f32 / nu as f32, j as f32 / nv as f32]);
        }
    }
    let idx = |i: u32, j: u32| (i % nu) * nv + j % nv;
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            mesh.indices.extend_from_slice(&[a, b, c, a, c, d]);
        }
    }
    mesh
}

/// The seamed torus of SCENES.md: `(nu+1)(nv+1)` vertices (index `i·(nv+1) + j`), texcoords
/// s = rep_s·i/nu, t = rep_t·j/nv, analytic tangents T = dP/du normalised = (−sin u, cos u, 0),
/// w = +1 (B = dP/dv direction = N × T). Same triangles as [`torus_welded`]; the seam rows repeat
/// the first rows' positions bit for bit (angles are taken of i mod nu, j mod nv).
pub fn torus_seamed(major: f32, minor: f32, nu: u32, nv: u32, rep_s: f32, rep_t: f32) -> TriangleMesh {
    let (nu, nv) = (nu.max(3), nv.max(3));
    let mut mesh = TriangleMesh::default();
    let mut tangents = Vec::new();
    for i in 0..=nu {
        for j in 0..=nv {
            let u = 2.0 * PI * (i % nu) as f32 / nu as f32;
            let v = 2.0 * PI * (j % nv) as f32 / nv as f32;
            let (p, n) = torus_point(major, minor, u, v);
            mesh.positions.push(p);
            mesh.normals.push(n);
            mesh.texcoords.push([rep_s * i as f32 / nu as f32, rep_t * j as f32 / nv as f32]);
            tangents.push([-u.sin(), u.cos(), 0.0, 1.0]);
        }
    }
    let row = nv + 1;
    let idx = |i: u32, j: u32| i * row + j;
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            mesh.indices.extend_from_slice(&[a, b, c, a, c, d]);
        }
    }
    mesh.tangents = Some(tangents);
    mesh
}

/// A closed cylinder (axis y) of `radius` and `height` centred on the origin, with `segments`
/// around. Side: `2(segments+1)` vertices with radial normals, s = angle/2π (seam repeated), t = 0
/// at the bottom, 1 at the top. Caps: a centre vertex and a ring each, normals ±y, texcoords the
/// planar projection (0.5 + x/2r, 0.5 ∓ z/2r). CCW from outside; welded by position it is closed.
pub fn cylinder(radius: f32, height: f32, segments: u32) -> TriangleMesh {
    let n = segments.max(3);
    let h = 0.5 * height;
    let ring = |s: u32| {
        let a = 2.0 * PI * (s % n) as f32 / n as f32;
        (a.cos(), a.sin())
    };
    let mut mesh = TriangleMesh::default();
    // Side: vertex 2s at the bottom, 2s+1 at the top. θ grows from +x toward +z.
    for s in 0..=n {
        let (c, si) = ring(s);
        for (y, t) in [(-h, 0.0), (h, 1.0)] {
            mesh.positions.push([radius * c, y, radius * si]);
            mesh.normals.push([c, 0.0, si]);
            mesh.texcoords.push([1.0 - s as f32 / n as f32, t]);
        }
    }
    for s in 0..n {
        let (b0, t0, b1, t1) = (2 * s, 2 * s + 1, 2 * s + 2, 2 * s + 3);
        // Seen from outside, +θ runs toward the viewer's left: (b1, b0, t0) and (b1, t0, t1) are CCW.
        mesh.indices.extend_from_slice(&[b1, b0, t0, b1, t0, t1]);
    }
    for (y, ny) in [(h, 1.0f32), (-h, -1.0)] {
        let centre = mesh.positions.len() as u32;
        mesh.positions.push([0.0, y, 0.0]);
        mesh.normals.push([0.0, ny, 0.0]);
        mesh.texcoords.push([0.5, 0.5]);
        for s in 0..n {
            let (c, si) = ring(s);
            mesh.positions.push([radius * c, y, radius * si]);
            mesh.normals.push([0.0, ny, 0.0]);
            mesh.texcoords.push([0.5 + 0.5 * c, 0.5 - 0.5 * ny * si]);
        }
        for s in 0..n {
            let (p, q) = (centre + 1 + s, centre + 1 + (s + 1) % n);
            // From above (+y), +θ (toward +z) is clockwise: (centre, q, p) is CCW for the top cap.
            if ny > 0.0 {
                mesh.indices.extend_from_slice(&[centre, q, p]);
            } else {
                mesh.indices.extend_from_slice(&[centre, p, q]);
            }
        }
    }
    mesh
}

// ---------------------------------------------------------------------------------------------
// The Utah teapot
// ---------------------------------------------------------------------------------------------

/// Cubic Bernstein weights at `t` and their derivatives.
fn bernstein3(t: f32) -> ([f32; 4], [f32; 4]) {
    let s = 1.0 - t;
    (
        [s * s * s, 3.0 * t * s * s, 3.0 * t * t * s, t * t * t],
        [-3.0 * s * s, 3.0 * s * s - 6.0 * t * s, 6.0 * t * s - 3.0 * t * t, 3.0 * t * t],
    )
}

/// A bicubic patch at (u, v) (u along the control-point columns, v along the rows): the point,
/// ∂P/∂u, ∂P/∂v and ∂²P/∂u∂v.
fn bezier_patch(cp: &[Vec3; 16], u: f32, v: f32) -> [Vec3; 4] {
    let ((bu, du), (bv, dv)) = (bernstein3(u), bernstein3(v));
    let mut out = [Vec3::ZERO; 4];
    for r in 0..4 {
        for c in 0..4 {
            let q = cp[r * 4 + c];
            out[0] += q * (bv[r] * bu[c]);
            out[1] += q * (bv[r] * du[c]);
            out[2] += q * (dv[r] * bu[c]);
            out[3] += q * (dv[r] * du[c]);
        }
    }
    out
}

/// The unit normal ∂P/∂u × ∂P/∂v of a patch at (u, v). Where a row of control points collapses to
/// one point (the lid's knob top and the bottom centre), ∂P/∂u vanishes along that edge; there
/// ∂P/∂u ≈ (v − v_edge)·∂²P/∂u∂v, so the limit normal is ±∂²P/∂u∂v × ∂P/∂v (likewise for a
/// collapsed column). If that is degenerate too, the normal a small step inside the patch is used.
fn bezier_normal(cp: &[Vec3; 16], u: f32, v: f32) -> Vec3 {
    let degenerate = |n: Vec3, a: Vec3, b: Vec3| n.length() <= 1e-6 * (a.length() + b.length()).powi(2).max(1e-30);
    let [_, pu, pv, puv] = bezier_patch(cp, u, v);
    let n = pu.cross(pv);
    if !degenerate(n, pu, pv) {
        return n.normalize();
    }
    let side = |t: f32| if t < 0.5 { 1.0 } else { -1.0 };
    if pu.length() <= pv.length() {
        let n = (puv * side(v)).cross(pv);
        if !degenerate(n, puv, pv) {
            return n.normalize();
        }
    } else {
        let n = pu.cross(puv * side(u));
        if !degenerate(n, pu, puv) {
            return n.normalize();
        }
    }
    for step in [1e-3f32, 1e-2, 1e-1] {
        let [_, pu, pv, _] = bezier_patch(cp, u + side(u) * step, v + side(v) * step);
        let n = pu.cross(pv);
        if !degenerate(n, pu, pv) {
            return n.normalize();
        }
    }
    Vec3::Y
}

/// The Utah teapot: Newell's 32 bicubic Bézier patches (306 control points; rim, body, handle,
/// spout, lid and Crow's bottom), each tessellated into `subdivisions × subdivisions` quads of
/// two triangles, so `32 · subdivisions² · 2` triangles over `32 · (subdivisions + 1)²` vertices
/// (the patches are not welded: each keeps its own texcoords). Patch k (in the published order:
/// rim 0–3, body 4–11, handle 12–15, spout 16–19, lid 20–27, bottom 28–31) owns vertices
/// `k·(n+1)² + i·(n+1) + j` at (u, v) = (j/n, i/n). The triangles at the lid's knob top and the
/// bottom centre (row v = 0 of patches 20–23 and 28–31), where a patch edge collapses to a point,
/// have zero area.
///
/// * +Y up (the data's z becomes y, its y becomes −z: a rotation, so the winding is kept); the
///   bottom at y = 0; the tessellated bounds centred on the y axis in x and z (so the body's axis
///   of revolution sits slightly toward −x, since the spout reaches further than the handle);
///   scaled so the largest extent (spout tip to handle along x, about twice the height) is
///   `|size|`: the teapot fits in `[−size/2, size/2] × [0, size/2] × [−size/2, size/2]`.
/// * Normals are the analytic ∂P/∂u × ∂P/∂v (outward), with the limit normal at the collapsed
///   patch edges (see `bezier_normal`); triangles are CCW seen from outside.
/// * Texcoords per patch: `(s, t) = (1 − u, 1 − v)`, u along a patch's control-point columns
///   (around the axis) and v along its rows (down the profile), so an image stands upright, not
///   mirrored, on each body patch seen from outside, and MikkTSpace gives w = +1.
pub fn teapot(size: f32, subdivisions: u32) -> TriangleMesh {
    let n = subdivisions.max(1);
    let mut mesh = TriangleMesh::default();
    let points: Vec<Vec3> = TEAPOT_POINTS.iter().map(|&[x, y, z]| Vec3::new(x, z, -y)).collect();
    for patch in &TEAPOT_PATCHES {
        let cp: [Vec3; 16] = std::array::from_fn(|k| points[patch[k] as usize - 1]);
        let base = mesh.positions.len() as u32;
        for i in 0..=n {
            for j in 0..=n {
                let (u, v) = (j as f32 / n as f32, i as f32 / n as f32);
                mesh.positions.push(bezier_patch(&cp, u, v)[0].to_array());
                mesh.normals.push(bezier_normal(&cp, u, v).to_array());
                mesh.texcoords.push([1.0 - u, 1.0 - v]);
            }
        }
        let row = n + 1;
        for i in 0..n {
            for j in 0..n {
                // a → b is +u, a → d is +v; ∂P/∂u × ∂P/∂v points outward, so (a, b, c) is CCW.
                let a = base + i * row + j;
                let (b, c, d) = (a + 1, a + 1 + row, a + row);
                mesh.indices.extend_from_slice(&[a, b, c, a, c, d]);
            }
        }
    }
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for p in &mesh.positions {
        lo = lo.min(Vec3::from(*p));
        hi = hi.max(Vec3::from(*p));
    }
    // |size|: a negative size would mirror the mesh and turn it inside out.
    let scale = size.abs() / (hi - lo).max_element();
    let offset = Vec3::new(-0.5 * (lo.x + hi.x), -lo.y, -0.5 * (lo.z + hi.z));
    for p in &mut mesh.positions {
        *p = ((Vec3::from(*p) + offset) * scale).to_array();
    }
    mesh
}

/// Newell's teapot control points (306, z up), as published (Crow, IEEE CG&A 1987).
#[rustfmt::skip]
const TEAPOT_POINTS: [[f32; 3]; 306] = [
    [1.4, 0.0, 2.4], [1.4, -0.784, 2.4], [0.784, -1.4, 2.4], [0.0, -1.4, 2.4], [1.3375, 0.0, 2.53125],
    [1.3375, -0.749, 2.53125], [0.749, -1.3375, 2.53125], [0.0, -1.3375, 2.53125], [1.4375, 0.0, 2.53125],
    [1.4375, -0.805, 2.53125], [0.805, -1.4375, 2.53125], [0.0, -1.4375, 2.53125], [1.5, 0.0, 2.4], [1.5, -0.84, 2.4],
    [0.84, -1.5, 2.4], [0.0, -1.5, 2.4], [-0.784, -1.4, 2.4], [-1.4, -0.784, 2.4], [-1.4, 0.0, 2.4],
    [-0.749, -1.3375, 2.53125], [-1.3375, -0.749, 2.53125], [-1.3375, 0.0, 2.53125], [-0.805, -1.4375, 2.53125],
    [-1.4375, -0.805, 2.53125], [-1.4375, 0.0, 2.53125], [-0.84, -1.5, 2.4], [-1.5, -0.84, 2.4], [-1.5, 0.0, 2.4],
    [-1.4, 0.784, 2.4], [-0.784, 1.4, 2.4], [0.0, 1.4, 2.4], [-1.3375, 0.749, 2.53125], [-0.749, 1.3375, 2.53125],
    [0.0, 1.3375, 2.53125], [-1.4375, 0.805, 2.53125], [-0.805, 1.4375, 2.53125], [0.0, 1.4375, 2.53125],
    [-1.5, 0.84, 2.4], [-0.84, 1.5, 2.4], [0.0, 1.5, 2.4], [0.784, 1.4, 2.4], [1.4, 0.784, 2.4],
    [0.749, 1.3375, 2.53125], [1.3375, 0.749, 2.53125], [0.805, 1.4375, 2.53125], [1.4375, 0.805, 2.53125],
    [0.84, 1.5, 2.4], [1.5, 0.84, 2.4], [1.75, 0.0, 1.875], [1.75, -0.98, 1.875], [0.98, -1.75, 1.875],
    [0.0, -1.75, 1.875], [2.0, 0.0, 1.35], [2.0, -1.12, 1.35], [1.12, -2.0, 1.35], [0.0, -2.0, 1.35], [2.0, 0.0, 0.9],
    [2.0, -1.12, 0.9], [1.12, -2.0, 0.9], [0.0, -2.0, 0.9], [-0.98, -1.75, 1.875], [-1.75, -0.98, 1.875],
    [-1.75, 0.0, 1.875], [-1.12, -2.0, 1.35], [-2.0, -1.12, 1.35], [-2.0, 0.0, 1.35], [-1.12, -2.0, 0.9],
    [-2.0, -1.12, 0.9], [-2.0, 0.0, 0.9], [-1.75, 0.98, 1.875], [-0.98, 1.75, 1.875], [0.0, 1.75, 1.875],
    [-2.0, 1.12, 1.35], [-1.12, 2.0, 1.35], [0.0, 2.0, 1.35], [-2.0, 1.12, 0.9], [-1.12, 2.0, 0.9], [0.0, 2.0, 0.9],
    [0.98, 1.75, 1.875], [1.75, 0.98, 1.875], [1.12, 2.0, 1.35], [2.0, 1.12, 1.35], [1.12, 2.0, 0.9],
    [2.0, 1.12, 0.9], [2.0, 0.0, 0.45], [2.0, -1.12, 0.45], [1.12, -2.0, 0.45], [0.0, -2.0, 0.45], [1.5, 0.0, 0.225],
    [1.5, -0.84, 0.225], [0.84, -1.5, 0.225], [0.0, -1.5, 0.225], [1.5, 0.0, 0.15], [1.5, -0.84, 0.15],
    [0.84, -1.5, 0.15], [0.0, -1.5, 0.15], [-1.12, -2.0, 0.45], [-2.0, -1.12, 0.45], [-2.0, 0.0, 0.45],
    [-0.84, -1.5, 0.225], [-1.5, -0.84, 0.225], [-1.5, 0.0, 0.225], [-0.84, -1.5, 0.15], [-1.5, -0.84, 0.15],
    [-1.5, 0.0, 0.15], [-2.0, 1.12, 0.45], [-1.12, 2.0, 0.45], [0.0, 2.0, 0.45], [-1.5, 0.84, 0.225],
    [-0.84, 1.5, 0.225], [0.0, 1.5, 0.225], [-1.5, 0.84, 0.15], [-0.84, 1.5, 0.15], [0.0, 1.5, 0.15],
    [1.12, 2.0, 0.45], [2.0, 1.12, 0.45], [0.84, 1.5, 0.225], [1.5, 0.84, 0.225], [0.84, 1.5, 0.15],
    [1.5, 0.84, 0.15], [-1.6, 0.0, 2.025], [-1.6, -0.3, 2.025], [-1.5, -0.3, 2.25], [-1.5, 0.0, 2.25],
    [-2.3, 0.0, 2.025], [-2.3, -0.3, 2.025], [-2.5, -0.3, 2.25], [-2.5, 0.0, 2.25], [-2.7, 0.0, 2.025],
    [-2.7, -0.3, 2.025], [-3.0, -0.3, 2.25], [-3.0, 0.0, 2.25], [-2.7, 0.0, 1.8], [-2.7, -0.3, 1.8],
    [-3.0, -0.3, 1.8], [-3.0, 0.0, 1.8], [-1.5, 0.3, 2.25], [-1.6, 0.3, 2.025], [-2.5, 0.3, 2.25], [-2.3, 0.3, 2.025],
    [-3.0, 0.3, 2.25], [-2.7, 0.3, 2.025], [-3.0, 0.3, 1.8], [-2.7, 0.3, 1.8], [-2.7, 0.0, 1.575],
    [-2.7, -0.3, 1.575], [-3.0, -0.3, 1.35], [-3.0, 0.0, 1.35], [-2.5, 0.0, 1.125], [-2.5, -0.3, 1.125],
    [-2.65, -0.3, 0.9375], [-2.65, 0.0, 0.9375], [-2.0, -0.3, 0.9], [-1.9, -0.3, 0.6], [-1.9, 0.0, 0.6],
    [-3.0, 0.3, 1.35], [-2.7, 0.3, 1.575], [-2.65, 0.3, 0.9375], [-2.5, 0.3, 1.125], [-1.9, 0.3, 0.6],
    [-2.0, 0.3, 0.9], [1.7, 0.0, 1.425], [1.7, -0.66, 1.425], [1.7, -0.66, 0.6], [1.7, 0.0, 0.6], [2.6, 0.0, 1.425],
    [2.6, -0.66, 1.425], [3.1, -0.66, 0.825], [3.1, 0.0, 0.825], [2.3, 0.0, 2.1], [2.3, -0.25, 2.1],
    [2.4, -0.25, 2.025], [2.4, 0.0, 2.025], [2.7, 0.0, 2.4], [2.7, -0.25, 2.4], [3.3, -0.25, 2.4], [3.3, 0.0, 2.4],
    [1.7, 0.66, 0.6], [1.7, 0.66, 1.425], [3.1, 0.66, 0.825], [2.6, 0.66, 1.425], [2.4, 0.25, 2.025],
    [2.3, 0.25, 2.1], [3.3, 0.25, 2.4], [2.7, 0.25, 2.4], [2.8, 0.0, 2.475], [2.8, -0.25, 2.475],
    [3.525, -0.25, 2.49375], [3.525, 0.0, 2.49375], [2.9, 0.0, 2.475], [2.9, -0.15, 2.475], [3.45, -0.15, 2.5125],
    [3.45, 0.0, 2.5125], [2.8, 0.0, 2.4], [2.8, -0.15, 2.4], [3.2, -0.15, 2.4], [3.2, 0.0, 2.4],
    [3.525, 0.25, 2.49375], [2.8, 0.25, 2.475], [3.45, 0.15, 2.5125], [2.9, 0.15, 2.475], [3.2, 0.15, 2.4],
    [2.8, 0.15, 2.4], [0.0, 0.0, 3.15], [0.0, -0.002, 3.15], [0.002, 0.0, 3.15], [0.8, 0.0, 3.15], [0.8, -0.45, 3.15],
    [0.45, -0.8, 3.15], [0.0, -0.8, 3.15], [0.0, 0.0, 2.85], [0.2, 0.0, 2.7], [0.2, -0.112, 2.7], [0.112, -0.2, 2.7],
    [0.0, -0.2, 2.7], [-0.002, 0.0, 3.15], [-0.45, -0.8, 3.15], [-0.8, -0.45, 3.15], [-0.8, 0.0, 3.15],
    [-0.112, -0.2, 2.7], [-0.2, -0.112, 2.7], [-0.2, 0.0, 2.7], [0.0, 0.002, 3.15], [-0.8, 0.45, 3.15],
    [-0.45, 0.8, 3.15], [0.0, 0.8, 3.15], [-0.2, 0.112, 2.7], [-0.112, 0.2, 2.7], [0.0, 0.2, 2.7], [0.45, 0.8, 3.15],
    [0.8, 0.45, 3.15], [0.112, 0.2, 2.7], [0.2, 0.112, 2.7], [0.4, 0.0, 2.55], [0.4, -0.224, 2.55],
    [0.224, -0.4, 2.55], [0.0, -0.4, 2.55], [1.3, 0.0, 2.55], [1.3, -0.728, 2.55], [0.728, -1.3, 2.55],
    [0.0, -1.3, 2.55], [1.3, 0.0, 2.4], [1.3, -0.728, 2.4], [0.728, -1.3, 2.4], [0.0, -1.3, 2.4],
    [-0.224, -0.4, 2.55], [-0.4, -0.224, 2.55], [-0.4, 0.0, 2.55], [-0.728, -1.3, 2.55], [-1.3, -0.728, 2.55],
    [-1.3, 0.0, 2.55], [-0.728, -1.3, 2.4], [-1.3, -0.728, 2.4], [-1.3, 0.0, 2.4], [-0.4, 0.224, 2.55],
    [-0.224, 0.4, 2.55], [0.0, 0.4, 2.55], [-1.3, 0.728, 2.55], [-0.728, 1.3, 2.55], [0.0, 1.3, 2.55],
    [-1.3, 0.728, 2.4], [-0.728, 1.3, 2.4], [0.0, 1.3, 2.4], [0.224, 0.4, 2.55], [0.4, 0.224, 2.55],
    [0.728, 1.3, 2.55], [1.3, 0.728, 2.55], [0.728, 1.3, 2.4], [1.3, 0.728, 2.4], [0.0, 0.0, 0.0], [1.5, 0.0, 0.15],
    [1.5, 0.84, 0.15], [0.84, 1.5, 0.15], [0.0, 1.5, 0.15], [1.5, 0.0, 0.075], [1.5, 0.84, 0.075], [0.84, 1.5, 0.075],
    [0.0, 1.5, 0.075], [1.425, 0.0, 0.0], [1.425, 0.798, 0.0], [0.798, 1.425, 0.0], [0.0, 1.425, 0.0],
    [-0.84, 1.5, 0.15], [-1.5, 0.84, 0.15], [-1.5, 0.0, 0.15], [-0.84, 1.5, 0.075], [-1.5, 0.84, 0.075],
    [-1.5, 0.0, 0.075], [-0.798, 1.425, 0.0], [-1.425, 0.798, 0.0], [-1.425, 0.0, 0.0], [-1.5, -0.84, 0.15],
    [-0.84, -1.5, 0.15], [0.0, -1.5, 0.15], [-1.5, -0.84, 0.075], [-0.84, -1.5, 0.075], [0.0, -1.5, 0.075],
    [-1.425, -0.798, 0.0], [-0.798, -1.425, 0.0], [0.0, -1.425, 0.0], [0.84, -1.5, 0.15], [1.5, -0.84, 0.15],
    [0.84, -1.5, 0.075], [1.5, -0.84, 0.075], [0.798, -1.425, 0.0], [1.425, -0.798, 0.0],
];

/// The 32 bicubic patches: 16 control-point numbers each (1-based, as published), row-major 4 × 4.
#[rustfmt::skip]
const TEAPOT_PATCHES: [[u16; 16]; 32] = [
    // rim
    [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16],
    [4, 17, 18, 19, 8, 20, 21, 22, 12, 23, 24, 25, 16, 26, 27, 28],
    [19, 29, 30, 31, 22, 32, 33, 34, 25, 35, 36, 37, 28, 38, 39, 40],
    [31, 41, 42, 1, 34, 43, 44, 5, 37, 45, 46, 9, 40, 47, 48, 13],
    // body
    [13, 14, 15, 16, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60],
    [16, 26, 27, 28, 52, 61, 62, 63, 56, 64, 65, 66, 60, 67, 68, 69],
    [28, 38, 39, 40, 63, 70, 71, 72, 66, 73, 74, 75, 69, 76, 77, 78],
    [40, 47, 48, 13, 72, 79, 80, 49, 75, 81, 82, 53, 78, 83, 84, 57],
    [57, 58, 59, 60, 85, 86, 87, 88, 89, 90, 91, 92, 93, 94, 95, 96],
    [60, 67, 68, 69, 88, 97, 98, 99, 92, 100, 101, 102, 96, 103, 104, 105],
    [69, 76, 77, 78, 99, 106, 107, 108, 102, 109, 110, 111, 105, 112, 113, 114],
    [78, 83, 84, 57, 108, 115, 116, 85, 111, 117, 118, 89, 114, 119, 120, 93],
    // handle
    [121, 122, 123, 124, 125, 126, 127, 128, 129, 130, 131, 132, 133, 134, 135, 136],
    [124, 137, 138, 121, 128, 139, 140, 125, 132, 141, 142, 129, 136, 143, 144, 133],
    [133, 134, 135, 136, 145, 146, 147, 148, 149, 150, 151, 152, 69, 153, 154, 155],
    [136, 143, 144, 133, 148, 156, 157, 145, 152, 158, 159, 149, 155, 160, 161, 69],
    // spout
    [162, 163, 164, 165, 166, 167, 168, 169, 170, 171, 172, 173, 174, 175, 176, 177],
    [165, 178, 179, 162, 169, 180, 181, 166, 173, 182, 183, 170, 177, 184, 185, 174],
    [174, 175, 176, 177, 186, 187, 188, 189, 190, 191, 192, 193, 194, 195, 196, 197],
    [177, 184, 185, 174, 189, 198, 199, 186, 193, 200, 201, 190, 197, 202, 203, 194],
    // lid
    [204, 204, 204, 204, 207, 208, 209, 210, 211, 211, 211, 211, 212, 213, 214, 215],
    [204, 204, 204, 204, 210, 217, 218, 219, 211, 211, 211, 211, 215, 220, 221, 222],
    [204, 204, 204, 204, 219, 224, 225, 226, 211, 211, 211, 211, 222, 227, 228, 229],
    [204, 204, 204, 204, 226, 230, 231, 207, 211, 211, 211, 211, 229, 232, 233, 212],
    [212, 213, 214, 215, 234, 235, 236, 237, 238, 239, 240, 241, 242, 243, 244, 245],
    [215, 220, 221, 222, 237, 246, 247, 248, 241, 249, 250, 251, 245, 252, 253, 254],
    [222, 227, 228, 229, 248, 255, 256, 257, 251, 258, 259, 260, 254, 261, 262, 263],
    [229, 232, 233, 212, 257, 264, 265, 234, 260, 266, 267, 238, 263, 268, 269, 242],
    // bottom
    [270, 270, 270, 270, 279, 280, 281, 282, 275, 276, 277, 278, 271, 272, 273, 274],
    [270, 270, 270, 270, 282, 289, 290, 291, 278, 286, 287, 288, 274, 283, 284, 285],
    [270, 270, 270, 270, 291, 298, 299, 300, 288, 295, 296, 297, 285, 292, 293, 294],
    [270, 270, 270, 270, 300, 305, 306, 279, 297, 303, 304, 275, 294, 301, 302, 271],
];

// ---------------------------------------------------------------------------------------------
// Tangents
// ---------------------------------------------------------------------------------------------

struct MikkGeometry<'a> {
    mesh: &'a TriangleMesh,
    tangents: Vec<[f32; 4]>,
}

impl MikkGeometry<'_> {
    fn vertex(&self, face: usize, vert: usize) -> usize {
        self.mesh.indices[face * 3 + vert] as usize
    }
}

impl bevy_mikktspace::Geometry for MikkGeometry<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.indices.len() / 3
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.positions[self.vertex(face, vert)]
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.normals[self.vertex(face, vert)]
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.mesh.texcoords[self.vertex(face, vert)]
    }
    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        let v = self.vertex(face, vert);
        self.tangents[v] = tangent;
    }
}

/// Fills `mesh.tangents` with MikkTSpace tangents when it is `None`; supplied tangents (and their
/// w signs) are kept untouched. Needs one normal and one texcoord per vertex. MikkTSpace works per
/// triangle corner; where it would split a shared vertex the last corner written wins (weld or
/// unweld the mesh beforehand if that matters).
pub fn generate_tangents(mesh: &mut TriangleMesh) -> Result<(), MeshError> {
    if mesh.tangents.is_some() {
        return Ok(());
    }
    let vertices = mesh.positions.len();
    if mesh.texcoords.len() != vertices {
        return Err(MeshError::MissingTexcoords { vertices, texcoords: mesh.texcoords.len() });
    }
    if mesh.normals.len() != vertices {
        return Err(MeshError::MissingNormals { vertices, normals: mesh.normals.len() });
    }
    mesh.check_indices()?;
    let mut geometry = MikkGeometry { mesh, tangents: vec![[1.0, 0.0, 0.0, 1.0]; vertices] };
    if !bevy_mikktspace::generate_tangents(&mut geometry) {
        return Err(MeshError::TangentGeneration);
    }
    let tangents = geometry.tangents;
    mesh.tangents = Some(tangents);
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Welding
// ---------------------------------------------------------------------------------------------

/// A bit pattern key for exact comparison (−0 and +0 merged).
fn key3(p: [f32; 3]) -> [u32; 3] {
    p.map(|c| if c == 0.0 { 0 } else { c.to_bits() })
}

fn near<const N: usize>(a: &[f32; N], b: &[f32; N], eps: f32) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= eps)
}

/// Merges vertices whose position, normal, texcoord and tangent (where present) are equal within
/// `epsilon` (per component); the first vertex of each group is kept. Triangles that become
/// degenerate are kept (their indices remapped) so the triangle count is unchanged.
pub fn weld(mesh: &TriangleMesh, epsilon: f32) -> TriangleMesh {
    let eps = epsilon.max(0.0);
    let n = mesh.positions.len();
    let same = |a: usize, b: usize| {
        near(&mesh.positions[a], &mesh.positions[b], eps)
            && (mesh.normals.len() != n || near(&mesh.normals[a], &mesh.normals[b], eps))
            && (mesh.texcoords.len() != n || near(&mesh.texcoords[a], &mesh.texcoords[b], eps))
            && mesh.tangents.as_ref().is_none_or(|t| t.len() != n || near(&t[a], &t[b], eps))
    };
    // Bucket by position: cells of size eps (searching the 27 neighbouring cells), or the exact
    // bit pattern when eps = 0.
    let cell = |p: [f32; 3]| -> [i64; 3] {
        if eps > 0.0 {
            p.map(|c| (c / eps).floor() as i64)
        } else {
            key3(p).map(|k| k as i64)
        }
    };
    let offsets: &[i64] = if eps > 0.0 { &[-1, 0, 1] } else { &[0] };
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    let mut remap = Vec::with_capacity(n);
    let mut kept: Vec<usize> = Vec::new();
    for (v, &p) in mesh.positions.iter().enumerate() {
        let c = cell(p);
        let found = offsets.iter().find_map(|&dx| {
            offsets.iter().find_map(|&dy| {
                offsets.iter().find_map(|&dz| {
                    grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz])?.iter().find(|&&k| same(kept[k], v)).copied()
                })
            })
        });
        match found {
            Some(k) => remap.push(k as u32),
            None => {
                remap.push(kept.len() as u32);
                grid.entry(c).or_default().push(kept.len());
                kept.push(v);
            }
        }
    }
    let pick = |len: usize| len == n;
    TriangleMesh {
        positions: kept.iter().map(|&v| mesh.positions[v]).collect(),
        normals: if pick(mesh.normals.len()) { kept.iter().map(|&v| mesh.normals[v]).collect() } else { Vec::new() },
        texcoords: if pick(mesh.texcoords.len()) {
            kept.iter().map(|&v| mesh.texcoords[v]).collect()
        } else {
            Vec::new()
        },
        tangents: mesh.tangents.as_ref().filter(|t| pick(t.len())).map(|t| kept.iter().map(|&v| t[v]).collect()),
        indices: mesh.indices.iter().map(|&i| remap[i as usize]).collect(),
    }
}

/// For each vertex, the index of the first vertex with a bit-identical position (−0 = +0).
fn canonical_positions(positions: &[[f32; 3]]) -> Vec<u32> {
    let mut first: HashMap<[u32; 3], u32> = HashMap::new();
    positions.iter().enumerate().map(|(i, &p)| *first.entry(key3(p)).or_insert(i as u32)).collect()
}

/// Merges vertices by (exact) position only, for topology: the distinct positions in first-seen
/// order and the triangles re-indexed onto them.
pub fn weld_positions(mesh: &TriangleMesh) -> (Vec<[f32; 3]>, Vec<u32>) {
    let canonical = canonical_positions(&mesh.positions);
    let mut compact = vec![u32::MAX; mesh.positions.len()];
    let mut positions = Vec::new();
    for (v, &c) in canonical.iter().enumerate() {
        if c as usize == v {
            compact[v] = positions.len() as u32;
            positions.push(mesh.positions[v]);
        }
    }
    let indices = mesh.indices.iter().map(|&i| compact[canonical[i as usize] as usize]).collect();
    (positions, indices)
}

// ---------------------------------------------------------------------------------------------
// Adjacency and silhouettes
// ---------------------------------------------------------------------------------------------

/// An edge of the position-welded topology.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Edge {
    /// First vertex (the first vertex index with that position).
    pub v0: u32,
    /// Second vertex.
    pub v1: u32,
    /// `faces[0]` runs v0 → v1 in its winding; `faces[1]`, if any, runs v1 → v0 (`None`: an open
    /// edge).
    pub faces: [Option<u32>; 2],
}

impl Edge {
    /// Whether the edge has only one triangle.
    pub fn is_open(&self) -> bool {
        self.faces[1].is_none()
    }
}

/// Edge adjacency of a triangle list, on its position-welded topology.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Adjacency {
    /// The edges, in first-seen order.
    pub edges: Vec<Edge>,
    /// Per triangle, the edge index of its edges k = 0, 1, 2 (from corner k to corner k+1);
    /// `u32::MAX` for the edges of degenerate triangles.
    pub face_edges: Vec<[u32; 3]>,
    /// Triangles skipped because two corners share a position.
    pub degenerate_faces: usize,
    /// Distinct positions referenced by the triangles.
    pub vertex_count: usize,
}

/// Builds edge adjacency of `indices` over `positions`, merging vertices with bit-identical
/// positions first (so seams do not open the mesh); edge vertex ids are the first index with each
/// position. Errors on edges shared by more than two triangles and on inconsistent winding.
pub fn build_adjacency(positions: &[[f32; 3]], indices: &[u32]) -> Result<Adjacency, MeshError> {
    check_indices(positions.len(), indices)?;
    let canonical = canonical_positions(positions);
    let mut map: HashMap<(u32, u32), u32> = HashMap::new();
    let mut counts: Vec<usize> = Vec::new();
    let mut adjacency = Adjacency::default();
    let mut used = vec![false; positions.len()];
    for (f, t) in indices.chunks(3).enumerate() {
        let c = [t[0], t[1], t[2]].map(|i| canonical[i as usize]);
        if c[0] == c[1] || c[1] == c[2] || c[0] == c[2] {
            adjacency.degenerate_faces += 1;
            adjacency.face_edges.push([u32::MAX; 3]);
            continue;
        }
        let mut fe = [0u32; 3];
        for k in 0..3 {
            used[c[k] as usize] = true;
            let (a, b) = (c[k], c[(k + 1) % 3]);
            let key = (a.min(b), a.max(b));
            let e = match map.get(&key) {
                None => {
                    let e = adjacency.edges.len() as u32;
                    adjacency.edges.push(Edge { v0: a, v1: b, faces: [Some(f as u32), None] });
                    counts.push(1);
                    map.insert(key, e);
                    e
                }
                Some(&e) => {
                    let edge = &mut adjacency.edges[e as usize];
                    counts[e as usize] += 1;
                    if counts[e as usize] > 2 {
                        let faces = indices
                            .chunks(3)
                            .filter(|t| {
                                let c = [t[0], t[1], t[2]].map(|i| canonical[i as usize]);
                                (0..3).any(|k| (c[k].min(c[(k + 1) % 3]), c[k].max(c[(k + 1) % 3])) == key)
                            })
                            .count();
                        return Err(MeshError::NonManifoldEdge { v0: edge.v0, v1: edge.v1, faces });
                    }
                    if edge.v0 == a {
                        return Err(MeshError::InconsistentWinding {
                            v0: a,
                            v1: b,
                            face0: edge.faces[0].unwrap_or(0),
                            face1: f as u32,
                        });
                    }
                    edge.faces[1] = Some(f as u32);
                    e
                }
            };
            fe[k] = e;
        }
        adjacency.face_edges.push(fe);
    }
    adjacency.vertex_count = used.iter().filter(|&&u| u).count();
    Ok(adjacency)
}

impl Adjacency {
    /// Whether every edge has two triangles.
    pub fn is_closed(&self) -> bool {
        self.edges.iter().all(|e| !e.is_open())
    }

    /// The edges with only one triangle.
    pub fn open_edges(&self) -> Vec<Edge> {
        self.edges.iter().filter(|e| e.is_open()).copied().collect()
    }

    /// The triangles (non-degenerate) the adjacency was built from.
    pub fn face_count(&self) -> usize {
        self.face_edges.len() - self.degenerate_faces
    }

    /// V − E + F of the welded topology (2 for a sphere-like closed mesh, 0 for a torus).
    pub fn euler_characteristic(&self) -> i64 {
        self.vertex_count as i64 - self.edges.len() as i64 + self.face_count() as i64
    }

    /// The triangle across edge `k` (corner k → k+1) of triangle `face`, if any.
    pub fn neighbor(&self, face: u32, k: usize) -> Option<u32> {
        let e = *self.face_edges.get(face as usize)?.get(k)?;
        let edge = self.edges.get(e as usize)?;
        match edge.faces {
            [Some(f0), f1] if f0 == face => f1,
            [f0, Some(f1)] if f1 == face => f0,
            _ => None,
        }
    }

    /// `Ok` when the mesh is closed, else [`MeshError::NotClosed`] naming `name`.
    pub fn require_closed(&self, name: &str) -> Result<(), MeshError> {
        let open_edges = self.edges.iter().filter(|e| e.is_open()).count();
        if open_edges == 0 {
            Ok(())
        } else {
            Err(MeshError::NotClosed { mesh: name.to_string(), open_edges })
        }
    }

    /// Per triangle, whether it faces `light` (`[x, y, z, 1]` a point, `[x, y, z, 0]` a direction
    /// toward the light): `dot((v1 − v0) × (v2 − v0), L.xyz − L.w · v0) > 0`. Degenerate ones: false.
    pub fn lit_faces(&self, positions: &[[f32; 3]], indices: &[u32], light: [f32; 4]) -> Vec<bool> {
        let l = Vec3::new(light[0], light[1], light[2]);
        indices
            .chunks(3)
            .map(|t| {
                let [a, b, c] = [t[0], t[1], t[2]].map(|i| Vec3::from(positions[i as usize]));
                (b - a).cross(c - a).dot(l - light[3] * a) > 0.0
            })
            .collect()
    }

    /// The silhouette edges seen from `light` (see [`Adjacency::lit_faces`]): edges between a lit
    /// and an unlit triangle, plus every open edge. Each `(a, b)` is oriented as it runs in the
    /// winding of its lit triangle (the light-facing side), so the lit triangle lies to the left of
    /// a → b seen from its front and the side quad `(b, a, a − L, b − L)` of a shadow volume faces
    /// outward. An open edge whose only triangle is unlit is reversed (its back side faces the
    /// light). Vertex ids are the first index with each position, valid in `positions`.
    pub fn silhouette_edges(&self, positions: &[[f32; 3]], indices: &[u32], light: [f32; 4]) -> Vec<(u32, u32)> {
        let lit = self.lit_faces(positions, indices, light);
        self.edges
            .iter()
            .filter_map(|e| {
                let l0 = e.faces[0].is_some_and(|f| lit[f as usize]);
                match e.faces[1] {
                    Some(f1) if lit[f1 as usize] == l0 => None,
                    _ if l0 => Some((e.v0, e.v1)),
                    _ => Some((e.v1, e.v0)),
                }
            })
            .collect()
    }
}

/// Builds the adjacency of `mesh` and requires it closed (a shadow-volume occluder).
pub fn require_closed(mesh: &TriangleMesh, name: &str) -> Result<Adjacency, MeshError> {
    let adjacency = build_adjacency(&mesh.positions, &mesh.indices)?;
    adjacency.require_closed(name)?;
    Ok(adjacency)
}
