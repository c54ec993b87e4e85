//! Built-in benchmark scenes S1, S1_2pass, S2a, S2b and S5, exactly as ../shared/bench/SCENES.md specifies them (1280x720), and the scene data shared with the Mesa reference.
//!
//! S1 draws z-fail stencil shadow volumes extruded on the CPU, S2 a projective shadow map with
//! hardware 2x2 PCF (one lookup) or 16 taps of it, and S5 is 16 full-screen premultiplied-alpha
//! quads. Everything both implementations need (the welded tori, UV spheres and ground in world
//! space, the volume array, the matrices and the S5 texture) is generated here by public
//! functions; `tools/ref-gl` draws the same data through OpenGL on Mesa. Choices where SCENES.md
//! leaves one open (made the same way on both sides):
//!
//! * Geometry and model matrices are computed in f64 and stored as f32; face normals, the lit
//!   test and the extrusion are computed in f32 from the stored vertices. Matrices are computed
//!   in f32 (glam's `look_at_rh` / `perspective_rh_gl`; the infinite projection from
//!   `f = 1/tan(fovy/2)` in f32) and loaded into GL as the same 16 floats.
//! * Vertex (i, j) of the welded torus is vertex `j·nu + i`, quads emitted for i, then j inside
//!   it. The sphere is the top pole, rings k = 1..15 of 32 vertices (slice s fastest), the bottom
//!   pole; triangles are the top fan, the ring quads `(a, b, c), (a, c, d)` and the bottom fan,
//!   each turned CCW from outside where it is not.
//! * The ground's vertices are (−10,0,−10) (−10,0,10) (10,0,10) (10,0,−10), triangles (0,1,2) and
//!   (0,2,3).
//! * The volume array holds, per occluder in table order, each triangle in index order: a lit
//!   triangle's front cap followed by the side quads of its silhouette edges (edges in winding
//!   order); then that occluder's dark caps, in triangle order.
//! * Every fragment colour has alpha 1. S1's volume pass and S2's depth pass are fixed-function
//!   (they write no colour); the other passes are the GLSL of the lighting model.
//! * S5 draws its 16 quads as one triangle list of 32 triangles, in order k = 0..15 (vertices
//!   (−1,−1) (1,−1) (1,1) (−1,1), triangles (0,1,2) and (0,2,3) of each quad).

use std::collections::HashMap;
use std::f64::consts::PI;
use std::sync::Arc;

use glam::{Mat4, Vec3, Vec4};
use softgpu::fragment::{FragmentOutput, FragmentStamp, STAMP_LANES};
use softgpu::sampler::{LodSource, SampleRequest};
use softgpu::sampler_depth::{sample_red, sample_taps_sum_red};
use softgpu::vertex::{ShadedVertex, VaryingLayout, VertexProgram};
use softgpu::{
    Attribute, BlendComponent, BlendEquation, BlendFactor, BlendState, ColorMask, CompareFunction, CullMode,
    DepthState, FixedFunction, MagFilter, MinFilter, PolygonOffsetState, RenderState, SamplerState, SimdPath,
    StencilFaceState, StencilOperation, StencilState, TexCoordUnit, TexEnv, TexEnvMode, Texture, TextureShader,
    Topology, VertexAttributes, WrapMode,
};
use softgpu_techniques::shadow_map::{self, clamped_to_edge, depth_map_texture, ShadowFilter};

use super::bench::{clear, framebuffer, normalize_f32, quantize, texture_2d, Rgba8Level};
use super::bench_lanes as lanes;
use super::light_pass::depth_pass_step;
use crate::builtin::BuiltinInfo;
use crate::{Mesh, SampledFragmentProgram, Scene, SceneTextureUnit, SceneTexturing, Shared, Step};

/// The scenes of this family.
pub const INFOS: &[BuiltinInfo] = &[
    BuiltinInfo {
        name: "bench-s1",
        description: "Benchmark S1 (SCENES.md): z-fail stencil shadow volumes of three tori and two spheres over a \
                      checkered ground, extruded on the CPU to an infinite far plane; two-sided INCR_WRAP/DECR_WRAP \
                      in one draw, then the lit pass where stencil = 0",
        size: (1280, 720),
    },
    BuiltinInfo {
        name: "bench-s1-2pass",
        description: "Benchmark S1_2pass (SCENES.md): S1 with the volumes drawn twice (cull front with INCR_WRAP on \
                      depth fail, then cull back with DECR_WRAP); the same image as bench-s1",
        size: (1280, 720),
    },
    BuiltinInfo {
        name: "bench-s2a",
        description: "Benchmark S2a (SCENES.md): S1's scene lit by a spot light with a 1024² shadow map (polygon \
                      offset 1.1/4, front faces culled), one projective depth-compare lookup (2x2 PCF) per fragment",
        size: (1280, 720),
    },
    BuiltinInfo {
        name: "bench-s2b",
        description: "Benchmark S2b (SCENES.md): S2a with 16-tap PCF, 16 depth-compare lookups per fragment (each \
                      a 2x2 compare) in a 4x4 pattern one texel apart",
        size: (1280, 720),
    },
    BuiltinInfo {
        name: "bench-s5",
        description: "Benchmark S5 (SCENES.md): fill-rate probe, 16 full-screen quads of a magnified premultiplied \
                      texture blended with ONE, ONE_MINUS_SRC_ALPHA",
        size: (1280, 720),
    },
];

/// Builds scene `name` of this family at `width`×`height`.
pub fn scene(name: &str, width: u32, height: u32) -> Option<Scene> {
    let info = INFOS.iter().find(|i| i.name == name)?;
    if width == 0 || height == 0 {
        return None;
    }
    match name {
        "bench-s1" => s1_scene(info, width, height, VolumePass::TwoSided),
        "bench-s1-2pass" => s1_scene(info, width, height, VolumePass::TwoPasses),
        "bench-s2a" => s2_scene(info, width, height, ShadowTaps::One),
        "bench-s2b" => s2_scene(info, width, height, ShadowTaps::Sixteen),
        "bench-s5" => s5_scene(info, width, height),
        _ => None,
    }
}

/// The light of S1 and S2 (world space).
pub const LIGHT: [f32; 3] = [-4.5, 9.0, 3.5];
/// The eye of S1 and S2: target (0, 0.8, 0), distance 15, elevation 35°.
pub const EYE: [f32; 3] = [0.0, 9.403647, 12.287281];
/// The look-at target of S1 and S2.
pub const TARGET: [f32; 3] = [0.0, 0.8, 0.0];
/// Vertical field of view of the eye, degrees.
pub const FOVY_DEGREES: f32 = 45.0;
/// Near plane of the eye.
pub const NEAR: f32 = 0.5;
/// S2's far plane.
pub const S2_FAR: f32 = 100.0;
/// S1's infinite projection epsilon.
pub const INFINITE_EPSILON: f32 = 4.8e-7;
/// Where S2's spot light aims.
pub const SPOT_AIM: [f32; 3] = [0.3, 0.5, -0.3];
/// Side of S2's shadow map.
pub const SHADOW_MAP_SIZE: u32 = 1024;
/// S2's polygon offset (factor, units).
pub const SHADOW_OFFSET: (f32, f32) = (1.1, 4.0);
/// Pixels covered by geometry at 1280x720 in the reference (SCENES.md).
pub const COVERED_PIXELS: u64 = 617_941;
/// Fragments the S1 volume pass rasterizes in the reference.
pub const VOLUME_FRAGMENTS: u64 = 1_515_560;
/// Of those, the fragments that fail the depth test (the stencil updates).
pub const VOLUME_DEPTH_FAIL: u64 = 1_367_728;
/// Fragments S1's lit pass writes in the reference.
pub const LIT_FRAGMENTS: u64 = 559_324;
/// Floats per interleaved vertex of S1/S2: position and normal.
pub const VERTEX_FLOATS: usize = 6;
/// Side of S5's texture.
pub const S5_TEXTURE_SIZE: u32 = 512;
/// S5's quads.
pub const S5_QUADS: usize = 16;

/// One object of S1/S2 in world space.
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowObject {
    /// World positions.
    pub positions: Vec<[f32; 3]>,
    /// Unit world normals.
    pub normals: Vec<[f32; 3]>,
    /// Triangle list, CCW from outside.
    pub indices: Vec<u32>,
    /// Albedo (RGB).
    pub albedo: [f32; 3],
    /// The ground: checkered, casts no shadow.
    pub ground: bool,
}

impl ShadowObject {
    /// The vertices interleaved as position, normal (the VBO layout of SCENES.md).
    pub fn interleaved(&self) -> Vec<f32> {
        let mut out = Vec::with_capacity(self.positions.len() * VERTEX_FLOATS);
        for (p, n) in self.positions.iter().zip(&self.normals) {
            out.extend_from_slice(p);
            out.extend_from_slice(n);
        }
        out
    }
}

type Mat3d = [[f64; 3]; 3];

fn rx(degrees: f64) -> Mat3d {
    let (s, c) = degrees.to_radians().sin_cos();
    [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
}

fn ry(degrees: f64) -> Mat3d {
    let (s, c) = degrees.to_radians().sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}

const IDENTITY3: Mat3d = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

fn mul3(a: Mat3d, b: Mat3d) -> Mat3d {
    std::array::from_fn(|r| std::array::from_fn(|c| (0..3).map(|k| a[r][k] * b[k][c]).sum()))
}

fn apply3(m: Mat3d, v: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|r| m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2])
}

/// A mesh in object space (f64) before its model matrix.
pub(crate) struct ObjectMesh {
    pub(crate) positions: Vec<[f64; 3]>,
    pub(crate) normals: Vec<[f64; 3]>,
    pub(crate) indices: Vec<u32>,
}

/// SCENES.md's welded torus (axis +z): vertex (i, j) is `j·nu + i`, quads for i, then j inside.
pub(crate) fn welded_torus(big_r: f64, r: f64, nu: u32, nv: u32) -> ObjectMesh {
    let mut m = ObjectMesh { positions: Vec::new(), normals: Vec::new(), indices: Vec::new() };
    for j in 0..nv {
        for i in 0..nu {
            let (su, cu) = (2.0 * PI * i as f64 / nu as f64).sin_cos();
            let (sv, cv) = (2.0 * PI * j as f64 / nv as f64).sin_cos();
            m.positions.push([(big_r + r * cv) * cu, (big_r + r * cv) * su, r * sv]);
            m.normals.push([cv * cu, cv * su, sv]);
        }
    }
    let index = |i: u32, j: u32| (j % nv) * nu + (i % nu);
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (index(i, j), index(i + 1, j), index(i + 1, j + 1), index(i, j + 1));
            m.indices.extend_from_slice(&[a, b, c, a, c, d]);
        }
    }
    m
}

fn uv_sphere(radius: f64, slices: u32, stacks: u32) -> ObjectMesh {
    let mut m = ObjectMesh { positions: Vec::new(), normals: Vec::new(), indices: Vec::new() };
    let mut push = |n: [f64; 3]| {
        m.positions.push(n.map(|c| c * radius));
        m.normals.push(n);
    };
    push([0.0, 1.0, 0.0]);
    for k in 1..stacks {
        let (sp, cp) = (PI * k as f64 / stacks as f64).sin_cos();
        for s in 0..slices {
            let (st, ct) = (2.0 * PI * s as f64 / slices as f64).sin_cos();
            push([sp * ct, cp, sp * st]);
        }
    }
    push([0.0, -1.0, 0.0]);
    let bottom = 1 + (stacks - 1) * slices;
    let ring = |k: u32, s: u32| 1 + (k - 1) * slices + s % slices;
    let mut triangles = Vec::new();
    for s in 0..slices {
        triangles.push([0, ring(1, s + 1), ring(1, s)]);
    }
    for k in 1..stacks - 1 {
        for s in 0..slices {
            let (a, b, c, d) = (ring(k, s), ring(k, s + 1), ring(k + 1, s + 1), ring(k + 1, s));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    for s in 0..slices {
        triangles.push([bottom, ring(stacks - 1, s), ring(stacks - 1, s + 1)]);
    }
    // Orient every triangle CCW seen from outside (its normal away from the centre).
    for t in &mut triangles {
        let p = t.map(|i| m.positions[i as usize]);
        let e1 = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
        let e2 = [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]];
        let n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
        let centroid: [f64; 3] = std::array::from_fn(|c| p[0][c] + p[1][c] + p[2][c]);
        if n[0] * centroid[0] + n[1] * centroid[1] + n[2] * centroid[2] < 0.0 {
            t.swap(1, 2);
        }
    }
    m.indices = triangles.into_iter().flatten().collect();
    m
}

fn place(mesh: ObjectMesh, rotation: Mat3d, translation: [f64; 3], albedo: [f32; 3]) -> ShadowObject {
    let to_f32 = |v: [f64; 3]| v.map(|c| c as f32);
    ShadowObject {
        positions: mesh
            .positions
            .iter()
            .map(|&p| {
                let q = apply3(rotation, p);
                to_f32([q[0] + translation[0], q[1] + translation[1], q[2] + translation[2]])
            })
            .collect(),
        normals: mesh.normals.iter().map(|&n| to_f32(apply3(rotation, n))).collect(),
        indices: mesh.indices,
        albedo,
        ground: false,
    }
}

/// The six objects of S1/S2 in table order: ground, tori A, B, C, spheres D, E.
pub fn shadow_scene_objects() -> Vec<ShadowObject> {
    let ground = ShadowObject {
        positions: vec![[-10.0, 0.0, -10.0], [-10.0, 0.0, 10.0], [10.0, 0.0, 10.0], [10.0, 0.0, -10.0]],
        normals: vec![[0.0, 1.0, 0.0]; 4],
        indices: vec![0, 1, 2, 0, 2, 3],
        albedo: [0.80, 0.80, 0.75],
        ground: true,
    };
    let torus = || welded_torus(1.0, 0.35, 48, 24);
    let sphere = || uv_sphere(0.8, 32, 16);
    vec![
        ground,
        place(torus(), rx(70.0), [-3.2, 1.8, 0.6], [0.85, 0.25, 0.20]),
        place(torus(), mul3(ry(30.0), rx(20.0)), [0.2, 2.6, -2.6], [0.25, 0.75, 0.30]),
        place(torus(), mul3(rx(45.0), ry(60.0)), [3.3, 1.7, 1.2], [0.25, 0.40, 0.90]),
        place(sphere(), IDENTITY3, [-0.6, 1.3, 2.7], [0.90, 0.80, 0.25]),
        place(sphere(), IDENTITY3, [1.5, 3.4, -0.1], [0.85, 0.85, 0.85]),
    ]
}

/// An occluder's precomputed data: face normals and edge adjacency of the welded mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Occluder {
    /// World positions.
    pub positions: Vec<[f32; 3]>,
    /// Triangle list.
    pub indices: Vec<u32>,
    /// `(v1 − v0) × (v2 − v0)` per triangle.
    pub face_normals: Vec<[f32; 3]>,
    /// The triangle across edge k (`t[k] → t[k+1]`) of each triangle, or `u32::MAX` at an open edge.
    pub neighbors: Vec<[u32; 3]>,
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Occluder {
    /// Precomputes the face normals and adjacency of `object`.
    pub fn new(object: &ShadowObject) -> Occluder {
        let triangles: Vec<[u32; 3]> = object.indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
        let p = |i: u32| object.positions[i as usize];
        let face_normals = triangles.iter().map(|t| cross(sub(p(t[1]), p(t[0])), sub(p(t[2]), p(t[0])))).collect();
        let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
        for (f, t) in triangles.iter().enumerate() {
            for k in 0..3 {
                edges.insert((t[k], t[(k + 1) % 3]), f as u32);
            }
        }
        let neighbors = triangles
            .iter()
            .map(|t| std::array::from_fn(|k| *edges.get(&(t[(k + 1) % 3], t[k])).unwrap_or(&u32::MAX)))
            .collect();
        Occluder { positions: object.positions.clone(), indices: object.indices.clone(), face_normals, neighbors }
    }
}

/// The occluders of S1 (every object but the ground), precomputed.
pub fn occluders(objects: &[ShadowObject]) -> Vec<Occluder> {
    objects.iter().filter(|o| !o.ground).map(Occluder::new).collect()
}

/// S1's per-frame volume array: non-indexed homogeneous triangles.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VolumeGeometry {
    /// Three vertices per triangle, w = 1 on the occluder and 0 at infinity.
    pub vertices: Vec<[f32; 4]>,
    /// Front and dark cap triangles.
    pub cap_triangles: usize,
    /// Side triangles (2 per silhouette edge).
    pub side_triangles: usize,
    /// Silhouette edges.
    pub silhouette_edges: usize,
}

impl VolumeGeometry {
    /// The number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.vertices.len() / 3
    }
}

/// S1's per-frame CPU work: the z-fail volumes of `occluders` for a point light at `light`, as
/// SCENES.md builds them (front caps, side quads of silhouette edges, dark caps at infinity).
pub fn shadow_volumes(occluders: &[Occluder], light: [f32; 3]) -> VolumeGeometry {
    let mut g = VolumeGeometry::default();
    shadow_volumes_into(occluders, light, &mut g);
    g
}

/// [`shadow_volumes`] into `g`, reusing its vertex buffer (a frame loop allocates nothing once
/// the buffer has grown to the volume's size).
pub fn shadow_volumes_into(occluders: &[Occluder], light: [f32; 3], g: &mut VolumeGeometry) {
    g.vertices.clear();
    (g.cap_triangles, g.side_triangles, g.silhouette_edges) = (0, 0, 0);
    let mut lit = Vec::new();
    for o in occluders {
        let p = |i: u32| o.positions[i as usize];
        let finite = |i: u32| {
            let v = p(i);
            [v[0], v[1], v[2], 1.0]
        };
        let infinite = |i: u32| {
            let v = sub(p(i), light);
            [v[0], v[1], v[2], 0.0]
        };
        lit.clear();
        lit.extend(o.indices.chunks_exact(3).zip(&o.face_normals).map(|(t, n)| dot(*n, sub(light, p(t[0]))) > 0.0));
        for (f, t) in o.indices.chunks_exact(3).enumerate() {
            if !lit[f] {
                continue;
            }
            g.vertices.extend(t.iter().map(|&i| finite(i)));
            g.cap_triangles += 1;
            for k in 0..3 {
                let neighbor = o.neighbors[f][k];
                if neighbor != u32::MAX && lit[neighbor as usize] {
                    continue;
                }
                let (a, b) = (t[k], t[(k + 1) % 3]);
                g.vertices.extend([finite(b), finite(a), infinite(a), finite(b), infinite(a), infinite(b)]);
                g.side_triangles += 2;
                g.silhouette_edges += 1;
            }
        }
        for (f, t) in o.indices.chunks_exact(3).enumerate() {
            if !lit[f] {
                g.vertices.extend(t.iter().map(|&i| infinite(i)));
                g.cap_triangles += 1;
            }
        }
    }
}

/// The eye's view matrix (`gluLookAt(EYE, TARGET, +y)`), column-major.
pub fn view_matrix() -> [f32; 16] {
    Mat4::look_at_rh(Vec3::from(EYE), Vec3::from(TARGET), Vec3::Y).to_cols_array()
}

fn aspect(width: u32, height: u32) -> f32 {
    width.max(1) as f32 / height.max(1) as f32
}

/// S1's projection with an infinite far plane: `m[0] = f/aspect, m[5] = f, m[10] = eps − 1,
/// m[11] = −1, m[14] = n(eps − 2)`.
pub fn infinite_projection_matrix(width: u32, height: u32) -> [f32; 16] {
    let f = 1.0 / (0.5 * FOVY_DEGREES.to_radians()).tan();
    let mut m = [0.0f32; 16];
    m[0] = f / aspect(width, height);
    m[5] = f;
    m[10] = INFINITE_EPSILON - 1.0;
    m[11] = -1.0;
    m[14] = NEAR * (INFINITE_EPSILON - 2.0);
    m
}

/// S2's eye projection (`gluPerspective(45°, width/height, 0.5, 100)`), column-major.
pub fn s2_projection_matrix(width: u32, height: u32) -> [f32; 16] {
    Mat4::perspective_rh_gl(FOVY_DEGREES.to_radians(), aspect(width, height), NEAR, S2_FAR).to_cols_array()
}

/// The spot light's view (`gluLookAt(LIGHT, SPOT_AIM, +y)`), column-major.
pub fn light_view_matrix() -> [f32; 16] {
    Mat4::look_at_rh(Vec3::from(LIGHT), Vec3::from(SPOT_AIM), Vec3::Y).to_cols_array()
}

/// The spot light's projection (`gluPerspective(76°, 1, 4, 25)`), column-major.
pub fn light_projection_matrix() -> [f32; 16] {
    Mat4::perspective_rh_gl(76f32.to_radians(), 1.0, 4.0, 25.0).to_cols_array()
}

/// `Bias · Plight · Vlight`: world position to shadow-map coordinates (s, t, r, q).
pub fn shadow_matrix() -> [f32; 16] {
    let bias = Mat4::from_translation(Vec3::splat(0.5)) * Mat4::from_scale(Vec3::splat(0.5));
    (bias * Mat4::from_cols_array(&light_projection_matrix()) * Mat4::from_cols_array(&light_view_matrix()))
        .to_cols_array()
}

/// S5's premultiplied texture, 512x512 RGBA8, one level.
pub fn s5_texture() -> Rgba8Level {
    let n = S5_TEXTURE_SIZE;
    let mut texels = Vec::with_capacity((n * n * 4) as usize);
    for y in 0..n {
        for x in 0..n {
            let (xf, yf) = (x as f64, y as f64);
            let a = 0.35 + 0.3 * (2.0 * PI * xf / 64.0).sin() * (2.0 * PI * yf / 64.0).sin();
            let rgb = [
                0.5 + 0.5 * (2.0 * PI * xf / 128.0).sin(),
                0.5 + 0.5 * (2.0 * PI * yf / 256.0 + 1.0).sin(),
                0.5 + 0.5 * (2.0 * PI * (xf + yf) / 256.0).cos(),
            ];
            texels.extend([a * rgb[0], a * rgb[1], a * rgb[2], a].map(quantize));
        }
    }
    Rgba8Level { width: n, height: n, texels }
}

/// S5's quads: positions (x, y) and texcoords (s, t) of 4 vertices per quad, and the triangle
/// list.
pub fn s5_quads() -> (Vec<[f32; 4]>, Vec<u32>) {
    let mut vertices = Vec::with_capacity(S5_QUADS * 4);
    let mut indices = Vec::with_capacity(S5_QUADS * 6);
    for k in 0..S5_QUADS {
        let o = k as f32 / S5_QUADS as f32;
        let base = vertices.len() as u32;
        for (x, y) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            vertices.push([x, y, o + (x + 1.0) / 2.0, o + (y + 1.0) / 2.0]);
        }
        indices.extend([0, 1, 2, 0, 2, 3].map(|i| base + i));
    }
    (vertices, indices)
}

/// Varyings of the lit passes: world P (3), N (3), then shadow coordinates (4).
const LIT_VARYINGS: usize = 10;

/// The vertex shader of the lit passes: clip = P·V·P_world; passes world P and N, and with a
/// shadow map `sc = Bias·Plight·Vlight·P_world`.
#[derive(Debug)]
pub struct LitVertex {
    clip_from_world: Mat4,
    shadow_from_world: Option<Mat4>,
}

impl VertexProgram for LitVertex {
    fn layout(&self) -> VaryingLayout {
        let count = if self.shadow_from_world.is_some() { LIT_VARYINGS } else { 6 };
        VaryingLayout { count, color_components: 0, back_colors: None, clip_distances: 0 }
    }

    fn shade(&self, attributes: &VertexAttributes, index: usize, out: &mut ShadedVertex) {
        let p = attributes.positions[index];
        out.clip = (self.clip_from_world * Vec4::from(p)).to_array();
        let n = attributes.normals.get(index);
        let v = &mut out.varyings;
        v[0..3].copy_from_slice(&p[0..3]);
        v[3..6].copy_from_slice(&n);
        if let Some(m) = self.shadow_from_world {
            v[6..10].copy_from_slice(&(m * Vec4::from(p)).to_array());
        }
    }
}

/// What a lit fragment program writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LitTerm {
    /// S1 pass 1: `ambient`.
    Ambient,
    /// S1 pass 3: `direct`.
    Direct,
    /// S2: `ambient + direct·spot·shadow` with a shadow map (texture 0 of the draw).
    Shadowed(ShadowTaps),
}

/// S2's shadow lookups per fragment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShadowTaps {
    /// S2a: one `shadow2DProj` (2x2 hardware PCF).
    One,
    /// S2b: 16 `shadow2D` taps (each a 2x2 compare) at offsets (i − 1.5, j − 1.5)/1024.
    Sixteen,
}

/// S2b's tap offsets (i − 1.5, j − 1.5)/1024 in texture coordinates, i outer.
const SIXTEEN_TAP_OFFSETS: [[f32; 2]; 16] = {
    let texel = 1.0 / SHADOW_MAP_SIZE as f32;
    let mut offsets = [[0.0f32; 2]; 16];
    let mut k = 0;
    while k < 16 {
        offsets[k] = [((k / 4) as f32 - 1.5) * texel, ((k % 4) as f32 - 1.5) * texel];
        k += 1;
    }
    offsets
};

/// The lighting model of SCENES.md per fragment, with the ground's checker.
#[derive(Debug)]
pub struct LitFragment {
    albedo: [f32; 3],
    checker: bool,
    term: LitTerm,
    shadow_sampler: SamplerState,
    /// `normalize(aim − Lpos)` of S2's spot light.
    spot_dir: [f32; 3],
    /// (cos 36°, cos 28°): the spot's outer and inner cone.
    spot_cos: (f32, f32),
}

impl LitFragment {
    fn new(object: &ShadowObject, term: LitTerm) -> Self {
        LitFragment {
            albedo: object.albedo,
            checker: object.ground,
            term,
            shadow_sampler: shadow_sampler(),
            spot_dir: normalize_f32(sub(SPOT_AIM, LIGHT)),
            spot_cos: (36f32.to_radians().cos(), 28f32.to_radians().cos()),
        }
    }

    /// The shadow factor per lane (1 where lit), and the texels read.
    #[inline(always)]
    fn shadow(&self, map: &Texture, taps: ShadowTaps, stamp: &FragmentStamp<'_>) -> ([f32; STAMP_LANES], u64) {
        let v = stamp.varyings;
        let mut p = [[0.0f32; STAMP_LANES]; 3];
        for lane in 0..STAMP_LANES {
            let q = v[9][lane];
            for c in 0..3 {
                p[c][lane] = v[6 + c][lane] / q;
            }
        }
        let mut fetches = 0;
        let request = SampleRequest { coords: &p, lanes: stamp.coverage, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
        let shadow = match taps {
            ShadowTaps::One => sample_red(map, &self.shadow_sampler, &request, &mut fetches),
            ShadowTaps::Sixteen => {
                // The taps (i, j) in order, i outer: sum = Σ shadow2D(p + (i − 1.5, j − 1.5)/1024).
                let sum = sample_taps_sum_red(map, &self.shadow_sampler, &request, &SIXTEEN_TAP_OFFSETS, &mut fetches);
                sum.map(|s| s / 16.0)
            }
        };
        (shadow, fetches)
    }
}

impl SampledFragmentProgram for LitFragment {
    /// S2's shadow lookups make a run worth packing (S2b one-thread CPU −8 %); S1's terms are
    /// cheaper than moving the varyings (+9 % packed).
    fn packs_quads(&self) -> bool {
        matches!(self.term, LitTerm::Shadowed(_))
    }

    fn varyings_read(&self) -> usize {
        match self.term {
            LitTerm::Shadowed(_) => LIT_VARYINGS,
            LitTerm::Direct => 6,
            // The ambient term reads only the ground's world x and z (its checker): the rasterizer
            // then builds and interpolates no planes for the normal, or none at all.
            LitTerm::Ambient if self.checker => 3,
            LitTerm::Ambient => 0,
        }
    }

    fn shade(&self, textures: &[&Texture], stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        // Programs called through `dyn` are baseline code; the lane loops run on AVX2 where the
        // back end does (its AVX-512 build measured slower here: the sqrt and division heavy
        // loops in zmm registers cost S2a 1300 -> 1480 ms of CPU time over 33 frames).
        match simd_path() {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `simd_path` names only paths this CPU supports, and AVX-512 includes AVX2's.
            SimdPath::Avx512 | SimdPath::Avx2 => unsafe { self.shade_avx2(textures, stamp, out) },
            _ => self.shade_lanes(textures, stamp, out),
        }
    }
}

/// The back end's instruction-set path (`SimdPath::detect`, read once).
pub(super) fn simd_path() -> SimdPath {
    static PATH: std::sync::OnceLock<SimdPath> = std::sync::OnceLock::new();
    *PATH.get_or_init(SimdPath::detect)
}

impl LitFragment {
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
    unsafe fn shade_avx2(&self, textures: &[&Texture], stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        self.shade_lanes(textures, stamp, out);
    }

    /// The program over the stamp's lanes (compiled once per instruction-set path; Rust never
    /// contracts into FMAs, so every path gives the same bits).
    #[inline(always)]
    fn shade_lanes(&self, textures: &[&Texture], stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        const N: usize = STAMP_LANES;
        let v = stamp.varyings;
        let (shadow, fetches) = match (self.term, textures.first()) {
            (LitTerm::Shadowed(taps), Some(map)) => self.shadow(map, taps, stamp),
            _ => ([1.0; N], 0),
        };
        out.texel_fetches += fetches;
        // Structure of arrays over the stamp: every loop below is branch-free per lane.
        let mut albedo = [[0.0f32; N]; 3];
        for (c, channel) in albedo.iter_mut().enumerate() {
            *channel = [self.albedo[c]; N];
        }
        if self.checker {
            let (x, z) = (&v[0], &v[2]);
            for lane in 0..N {
                let factor = 1.0 - 0.3 * lanes::checker_parity(x[lane], z[lane]);
                for channel in albedo.iter_mut() {
                    channel[lane] *= factor;
                }
            }
        }
        out.color[3] = [1.0; N];
        if self.term == LitTerm::Ambient {
            for (color, albedo) in out.color.iter_mut().zip(&albedo) {
                for lane in 0..N {
                    color[lane] = 0.2 * albedo[lane];
                }
            }
            return;
        }
        let shadowed = matches!(self.term, LitTerm::Shadowed(_));
        let (spot_dir, (cos_outer, cos_inner)) = (self.spot_dir, self.spot_cos);
        // The rows as fixed-size arrays: no bounds checks inside the lane loops, which vectorize.
        let (px, py, pz, nx, ny, nz) = (&v[0], &v[1], &v[2], &v[3], &v[4], &v[5]);
        let (mut diffuse, mut specular, mut cos_axis) = ([0.0f32; N], [0.0f32; N], [0.0f32; N]);
        for lane in 0..N {
            let n = lanes::normalize3(nx[lane], ny[lane], nz[lane]);
            let l = lanes::normalize3(LIGHT[0] - px[lane], LIGHT[1] - py[lane], LIGHT[2] - pz[lane]);
            let e = lanes::normalize3(EYE[0] - px[lane], EYE[1] - py[lane], EYE[2] - pz[lane]);
            let h = lanes::normalize3(l[0] + e[0], l[1] + e[1], l[2] + e[2]);
            let d = (n[0] * l[0] + n[1] * l[1] + n[2] * l[2]).max(0.0);
            let highlight = lanes::pow48((n[0] * h[0] + n[1] * h[1] + n[2] * h[2]).max(0.0));
            diffuse[lane] = d;
            specular[lane] = if d > 0.0 { highlight } else { 0.0 };
            cos_axis[lane] = -(l[0] * spot_dir[0] + l[1] * spot_dir[1] + l[2] * spot_dir[2]);
        }
        let mut spot = [1.0f32; N];
        if shadowed {
            for lane in 0..N {
                spot[lane] = lanes::smoothstep(cos_outer, cos_inner, cos_axis[lane]);
            }
        }
        for (color, albedo) in out.color.iter_mut().zip(&albedo) {
            for lane in 0..N {
                let direct = 0.9 * diffuse[lane] * albedo[lane] + 0.5 * specular[lane];
                color[lane] = if shadowed { 0.2 * albedo[lane] + direct * spot[lane] * shadow[lane] } else { direct };
            }
        }
    }
}

/// The fragment stage of the volume pass, which writes no colour.
#[derive(Debug)]
struct NoColor;

impl SampledFragmentProgram for NoColor {
    fn varyings_read(&self) -> usize {
        0
    }

    fn shade(&self, _textures: &[&Texture], _stamp: &FragmentStamp<'_>, _out: &mut FragmentOutput) {}
}

/// S2's shadow-map sampler: LINEAR, CLAMP_TO_EDGE, compare LEQUAL (2x2 PCF).
pub fn shadow_sampler() -> SamplerState {
    clamped_to_edge(shadow_map::shadow_sampler(ShadowFilter::Linear, CompareFunction::LessEqual))
}

fn object_mesh(object: &ShadowObject) -> Mesh {
    let mut attributes =
        VertexAttributes::from_positions(object.positions.iter().map(|p| [p[0], p[1], p[2], 1.0]).collect());
    attributes.normals = Attribute::PerVertex(object.normals.clone());
    Mesh { attributes, indices: Some(object.indices.clone()), topology: Topology::TriangleList }
}

fn depth_less(write: bool) -> DepthState {
    DepthState { test_enabled: true, compare: CompareFunction::Less, write_enabled: write }
}

/// S1 pass 1 and S2 pass 2: back-face culling, depth LESS with writes.
fn opaque_state() -> RenderState {
    RenderState { cull: CullMode::Back, depth: depth_less(true), ..Default::default() }
}

/// How S1 draws its volumes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum VolumePass {
    /// One draw, culling off, two-sided stencil.
    TwoSided,
    /// Cull front with INCR_WRAP, then cull back with DECR_WRAP.
    TwoPasses,
}

fn zfail(op: StencilOperation) -> StencilFaceState {
    StencilFaceState { compare: CompareFunction::Always, depth_fail_op: op, ..Default::default() }
}

fn volume_state(cull: CullMode, front: StencilOperation, back: StencilOperation) -> RenderState {
    RenderState {
        cull,
        stencil: StencilState { enabled: true, front: zfail(front), back: zfail(back) },
        depth: depth_less(false),
        color_mask: ColorMask::NONE,
        ..Default::default()
    }
}

fn lit_state() -> RenderState {
    let add =
        BlendComponent { src_factor: BlendFactor::One, dst_factor: BlendFactor::One, equation: BlendEquation::Add };
    RenderState {
        cull: CullMode::Back,
        stencil: StencilState::both(StencilFaceState {
            compare: CompareFunction::Equal,
            reference: 0,
            ..Default::default()
        }),
        depth: DepthState { test_enabled: true, compare: CompareFunction::LessEqual, write_enabled: false },
        blend: BlendState { enabled: true, ..BlendState::uniform(add) },
        ..Default::default()
    }
}

fn lit_draw(mesh: usize, vertex: &Shared<dyn VertexProgram + Send>, fragment: LitFragment, state: RenderState) -> Step {
    let textures = if matches!(fragment.term, LitTerm::Shadowed(_)) { vec![0] } else { Vec::new() };
    Step::SampledProgramDraw {
        mesh,
        vertex: vertex.clone(),
        fragment: Shared::new(Arc::new(fragment)),
        textures,
        state,
    }
}

fn s1_scene(info: &BuiltinInfo, width: u32, height: u32, volumes: VolumePass) -> Option<Scene> {
    let objects = shadow_scene_objects();
    let view = Mat4::from_cols_array(&view_matrix());
    let projection = Mat4::from_cols_array(&infinite_projection_matrix(width, height));
    let volume = shadow_volumes(&occluders(&objects), LIGHT);
    let mut meshes: Vec<Mesh> = objects.iter().map(object_mesh).collect();
    let volume_mesh = meshes.len();
    meshes.push(Mesh {
        attributes: VertexAttributes::from_positions(volume.vertices),
        indices: None,
        topology: Topology::TriangleList,
    });
    let vertex: Shared<dyn VertexProgram + Send> =
        Shared::new(Arc::new(LitVertex { clip_from_world: projection * view, shadow_from_world: None }));
    let mut steps = vec![Step::Pass("clear".into()), clear(), Step::Pass("ambient".into())];
    for (k, o) in objects.iter().enumerate() {
        steps.push(lit_draw(k, &vertex, LitFragment::new(o, LitTerm::Ambient), opaque_state()));
    }
    steps.push(Step::Pass("volumes".into()));
    let (incr, decr) = (StencilOperation::IncrementWrap, StencilOperation::DecrementWrap);
    let volume_states = match volumes {
        VolumePass::TwoSided => vec![volume_state(CullMode::None, decr, incr)],
        VolumePass::TwoPasses => {
            vec![volume_state(CullMode::Front, incr, incr), volume_state(CullMode::Back, decr, decr)]
        }
    };
    // The volumes go through the lit passes' vertex program: the same transform gives the front
    // caps exactly the depth of the surface they lie on (a separate view and projection product
    // rounds differently and speckles the lit surfaces with false shadow).
    let no_color: Shared<dyn SampledFragmentProgram + Send> = Shared::new(Arc::new(NoColor));
    for state in volume_states {
        steps.push(Step::SampledProgramDraw {
            mesh: volume_mesh,
            vertex: vertex.clone(),
            fragment: no_color.clone(),
            textures: Vec::new(),
            state,
        });
    }
    steps.push(Step::Pass("lit".into()));
    for (k, o) in objects.iter().enumerate() {
        steps.push(lit_draw(k, &vertex, LitFragment::new(o, LitTerm::Direct), lit_state()));
    }
    Some(Scene {
        name: info.name.to_string(),
        description: info.description.to_string(),
        framebuffer: framebuffer(width, height),
        meshes,
        programs: Vec::new(),
        textures: Vec::new(),
        steps,
    })
}

fn s2_scene(info: &BuiltinInfo, width: u32, height: u32, taps: ShadowTaps) -> Option<Scene> {
    let objects = shadow_scene_objects();
    let meshes: Vec<Mesh> = objects.iter().map(object_mesh).collect();
    let light_program = FixedFunction::new(
        Mat4::from_cols_array(&light_view_matrix()),
        Mat4::from_cols_array(&light_projection_matrix()),
    );
    let (factor, units) = SHADOW_OFFSET;
    let depth_state = RenderState {
        cull: CullMode::Front,
        depth: depth_less(true),
        polygon_offset: PolygonOffsetState { enabled: true, factor, units, ..Default::default() },
        ..Default::default()
    };
    let map_draws =
        (0..objects.len()).map(|k| Step::Draw { mesh: k, program: 0, state: depth_state, texturing: None }).collect();
    let map = depth_map_texture(SHADOW_MAP_SIZE).ok()?;
    let clip_from_world =
        Mat4::from_cols_array(&s2_projection_matrix(width, height)) * Mat4::from_cols_array(&view_matrix());
    let vertex: Shared<dyn VertexProgram + Send> = Shared::new(Arc::new(LitVertex {
        clip_from_world,
        shadow_from_world: Some(Mat4::from_cols_array(&shadow_matrix())),
    }));
    let mut steps = vec![
        depth_pass_step("shadow map", SHADOW_MAP_SIZE, 0, 0, map_draws),
        Step::Pass("clear".into()),
        clear(),
        Step::Pass("eye".into()),
    ];
    for (k, o) in objects.iter().enumerate() {
        steps.push(lit_draw(k, &vertex, LitFragment::new(o, LitTerm::Shadowed(taps)), opaque_state()));
    }
    Some(Scene {
        name: info.name.to_string(),
        description: info.description.to_string(),
        framebuffer: framebuffer(width, height),
        meshes,
        programs: vec![light_program],
        textures: vec![map],
        steps,
    })
}

fn s5_scene(info: &BuiltinInfo, width: u32, height: u32) -> Option<Scene> {
    let (vertices, indices) = s5_quads();
    let mut attributes = VertexAttributes::from_positions(vertices.iter().map(|v| [v[0], v[1], 0.0, 1.0]).collect());
    attributes.texcoords = vec![Attribute::PerVertex(vertices.iter().map(|v| [v[2], v[3], 0.0, 1.0]).collect())];
    let mesh = Mesh { attributes, indices: Some(indices), topology: Topology::TriangleList };
    let program = FixedFunction {
        texture_units: vec![TexCoordUnit::default()],
        ..FixedFunction::new(Mat4::IDENTITY, Mat4::IDENTITY)
    };
    let sampler = SamplerState {
        min_filter: MinFilter::Linear,
        mag_filter: MagFilter::Linear,
        wrap_s: WrapMode::Repeat,
        wrap_t: WrapMode::Repeat,
        ..Default::default()
    };
    let texturing = SceneTexturing {
        units: vec![Some(SceneTextureUnit {
            texture: 0,
            sampler,
            env: TexEnv { mode: TexEnvMode::Replace, ..Default::default() },
            shader: TextureShader::Standard,
        })],
        ..Default::default()
    };
    let over = BlendComponent {
        src_factor: BlendFactor::One,
        dst_factor: BlendFactor::OneMinusSrcAlpha,
        equation: BlendEquation::Add,
    };
    let state = RenderState { blend: BlendState { enabled: true, ..BlendState::uniform(over) }, ..Default::default() };
    Some(Scene {
        name: info.name.to_string(),
        description: info.description.to_string(),
        framebuffer: framebuffer(width, height),
        meshes: vec![mesh],
        programs: vec![program],
        textures: vec![texture_2d(&[s5_texture()])?],
        steps: vec![
            Step::Pass("clear".into()),
            clear(),
            Step::Pass("quads".into()),
            Step::Draw { mesh: 0, program: 0, state, texturing: Some(texturing) },
        ],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_meshes_have_the_specified_sizes() {
        let objects = shadow_scene_objects();
        let triangles: Vec<usize> = objects.iter().map(|o| o.indices.len() / 3).collect();
        let vertices: Vec<usize> = objects.iter().map(|o| o.positions.len()).collect();
        assert_eq!(triangles, [2, 2304, 2304, 2304, 960, 960]);
        assert_eq!(vertices, [4, 1152, 1152, 1152, 482, 482]);
        assert_eq!(triangles.iter().sum::<usize>(), 8834);
        // Every occluder is closed: each edge has a neighbour.
        for o in occluders(&objects) {
            assert!(o.neighbors.iter().flatten().all(|&n| n != u32::MAX));
        }
    }

    #[test]
    fn every_triangle_faces_outward() {
        for (k, o) in shadow_scene_objects().iter().enumerate() {
            for t in o.indices.chunks_exact(3) {
                let p: [[f32; 3]; 3] = std::array::from_fn(|c| o.positions[t[c] as usize]);
                let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
                let vn: [f32; 3] = std::array::from_fn(|c| t.iter().map(|&i| o.normals[i as usize][c]).sum());
                assert!(dot(n, vn) > 0.0, "object {k}: triangle {t:?} is not CCW from outside");
            }
        }
    }

    #[test]
    fn the_volumes_have_the_counts_of_scenes_md() {
        let g = shadow_volumes(&occluders(&shadow_scene_objects()), LIGHT);
        assert_eq!(g.silhouette_edges, 470);
        assert_eq!((g.cap_triangles, g.side_triangles), (8832, 940));
        assert_eq!(g.triangle_count(), 9772);
        assert_eq!(g.vertices.len(), 9772 * 3);
    }

    #[test]
    fn the_infinite_projection_keeps_points_at_infinity_inside_the_far_plane() {
        let m = Mat4::from_cols_array(&infinite_projection_matrix(1280, 720));
        let clip = m * Vec4::new(0.0, 0.0, -1.0, 0.0);
        let z_ndc = clip.z / clip.w;
        assert!(z_ndc < 1.0 && z_ndc > 0.999_999, "{z_ndc}");
    }

    #[test]
    fn a_sampled_program_draw_naming_a_missing_texture_is_an_error() {
        let mut scene = scene("bench-s2a", 32, 18).expect("builds");
        for step in &mut scene.steps {
            if let Step::SampledProgramDraw { textures, .. } = step {
                *textures = vec![7];
            }
        }
        let renderer = softgpu::Renderer::new(1).expect("renderer");
        let error = scene.render(&renderer).expect_err("texture 7 does not exist");
        assert!(error.to_string().contains("[7]"), "{error}");
    }

    #[test]
    fn s5_texture_is_premultiplied() {
        let t = s5_texture();
        assert_eq!(t.texels.len(), 512 * 512 * 4);
        assert!(t.texels.chunks_exact(4).all(|p| p[0] <= p[3] && p[1] <= p[3] && p[2] <= p[3]));
    }
}
