//! Built-in benchmark scenes S0 (clear only), S3 and S4, exactly as ../shared/bench/SCENES.md specifies them (1280x720), and the scene data shared with the Mesa reference.
//!
//! Everything both implementations need (the seamed torus in world space, the per-frame
//! tangent-space light vectors of S3, the view and projection matrices, and every texture level as
//! RGBA8) is generated here by public functions; `tools/ref-gl` draws the same data through
//! OpenGL on Mesa. Choices where SCENES.md leaves one open (made the same way on both sides):
//!
//! * Geometry, rotation and textures are computed in f64 and stored as f32 (vertices) or
//!   quantized once per level to RGBA8 (textures); the texture alpha channels are 1.
//! * Vertex (i, j) of the seamed torus is vertex `j·(nu+1) + i`; quads are emitted for i, then j
//!   inside it (`for i { for j { .. } }`).
//! * The depth test is on with LESS and depth writes (the clear depth is 1.0), and the primary
//!   colour is white with alpha 1, so every written alpha is 1.
//! * S3's alpha combiners keep GL's initial COMBINE_ALPHA (MODULATE of TEXTURE and PREVIOUS),
//!   which gives 1; S4's fragment colour is the cube texel, alpha 1.
//! * The view is `gluLookAt` and the projection `gluPerspective`, both computed once in f32
//!   (glam's `look_at_rh` / `perspective_rh_gl`) and loaded into GL as the same 16 floats.
//! * S4's vertex stage writes the interpolated (not renormalized) world N, T and B; the fragment
//!   stage normalizes only the perturbed normal, as the SCENES.md formula is written.

use std::f64::consts::PI;
use std::sync::Arc;

use glam::{Mat4, Vec3};
use softgpu::fragment::{FragmentOutput, FragmentProgram, FragmentStamp, STAMP_LANES};
use softgpu::vertex::{ShadedVertex, TexCoordUnit, VaryingLayout, VertexProgram};
use softgpu::{
    Attribute, ClearCommand, CombineFunction, CombineSource, CombineState, CullMode, EnvPrecision, FixedFunction,
    FramebufferDescriptor, MagFilter, MinFilter, RgbOperand, SamplerState, SimdPath, StampSampler, TexEnv, TexEnvMode,
    Texture, TextureFormat, TextureShader, TextureTarget, Topology, VertexAttributes, WrapMode,
};

use super::bench_lanes as lanes;
use super::bench_shadows::simd_path;
use crate::builtin::BuiltinInfo;
use crate::{Mesh, Scene, SceneTextureUnit, SceneTexturing, Shared, Step};

/// The scenes of this family.
pub const INFOS: &[BuiltinInfo] = &[
    BuiltinInfo {
        name: "bench-s0",
        description: "Benchmark S0 (SCENES.md clear_finish): the floor, a frame that only clears colour, depth and \
                      stencil (the clear colour fills the image)",
        size: (1280, 720),
    },
    BuiltinInfo {
        name: "bench-s3",
        description: "Benchmark S3 (SCENES.md): fixed-function DOT3 bump mapping of a brick torus: per-vertex \
                      tangent-space light vectors through a normalization cube map (REPLACE), DOT3_RGB with the normal \
                      map, MODULATE with the base texture",
        size: (1280, 720),
    },
    BuiltinInfo {
        name: "bench-s4",
        description: "Benchmark S4 (SCENES.md): reflective bump mapping as a fragment program: normal map to a \
                      world-space normal, reflection of the eye vector, dependent lookup of a procedural sky/ground \
                      cube environment with a grid and a sun",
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
        "bench-s0" => Some(s0_scene(info, width, height)),
        "bench-s3" => s3_scene(info, width, height),
        "bench-s4" => s4_scene(info, width, height),
        _ => None,
    }
}

/// The clear colour of every benchmark scene.
pub const CLEAR_COLOR: [f32; 4] = [0.05, 0.05, 0.08, 1.0];
/// The eye of S3 and S4.
pub const EYE: [f32; 3] = [0.0, 0.0, 4.5];
/// The look-at target of S3 and S4.
pub const TARGET: [f32; 3] = [0.0, -0.45, 0.0];
/// Vertical field of view of S3 and S4, degrees.
pub const FOVY_DEGREES: f32 = 45.0;
/// Near plane of S3 and S4.
pub const NEAR: f32 = 0.5;
/// Far plane of S3 and S4.
pub const FAR: f32 = 50.0;
/// S3's light position (world space).
pub const S3_LIGHT: [f32; 3] = [-3.0, 4.0, 6.0];
/// Covered pixels of the torus at 1280x720 in the reference (SCENES.md).
pub const TORUS_COVERED_PIXELS: u64 = 408_992;
/// Floats per interleaved vertex: pos3, nrm3, uv2, tan3, bit3 (56 bytes).
pub const VERTEX_FLOATS: usize = 14;

/// The view matrix (`gluLookAt(EYE, TARGET, +y)`), column-major.
pub fn view_matrix() -> [f32; 16] {
    Mat4::look_at_rh(Vec3::from(EYE), Vec3::from(TARGET), Vec3::Y).to_cols_array()
}

/// The projection (`gluPerspective(45°, width/height, 0.5, 50)`), column-major.
pub fn projection_matrix(width: u32, height: u32) -> [f32; 16] {
    let aspect = width.max(1) as f32 / height.max(1) as f32;
    Mat4::perspective_rh_gl(FOVY_DEGREES.to_radians(), aspect, NEAR, FAR).to_cols_array()
}

/// The seamed torus of S3/S4 in world space (model matrix Rx(−55°) applied).
#[derive(Clone, Debug, PartialEq)]
pub struct BenchTorus {
    /// World positions.
    pub positions: Vec<[f32; 3]>,
    /// Unit world normals.
    pub normals: Vec<[f32; 3]>,
    /// Texture coordinates (s, t) = (rep_s·i/nu, rep_t·j/nv).
    pub uvs: Vec<[f32; 2]>,
    /// Unit world tangents T = dP/du.
    pub tangents: Vec<[f32; 3]>,
    /// Unit world bitangents B = dP/dv.
    pub bitangents: Vec<[f32; 3]>,
    /// Triangle list, CCW from outside.
    pub indices: Vec<u32>,
}

impl BenchTorus {
    /// The vertices interleaved as pos3, nrm3, uv2, tan3, bit3 (the VBO layout of SCENES.md).
    pub fn interleaved(&self) -> Vec<f32> {
        let mut out = Vec::with_capacity(self.positions.len() * VERTEX_FLOATS);
        for k in 0..self.positions.len() {
            out.extend_from_slice(&self.positions[k]);
            out.extend_from_slice(&self.normals[k]);
            out.extend_from_slice(&self.uvs[k]);
            out.extend_from_slice(&self.tangents[k]);
            out.extend_from_slice(&self.bitangents[k]);
        }
        out
    }
}

/// The seamed torus of SCENES.md: R = 1.5, r = 0.6, 96x48 segments, repeats 5x2, model Rx(−55°):
/// 4753 vertices and 9216 triangles.
pub fn bench_torus() -> BenchTorus {
    torus(1.5, 0.6, 96, 48, 5.0, 2.0, -55.0)
}

fn torus(big_r: f64, r: f64, nu: u32, nv: u32, rep_s: f64, rep_t: f64, rx_degrees: f64) -> BenchTorus {
    let (sa, ca) = rx_degrees.to_radians().sin_cos();
    // Rx(a): y goes to z.
    let rot =
        |v: [f64; 3]| -> [f32; 3] { [v[0] as f32, (v[1] * ca - v[2] * sa) as f32, (v[1] * sa + v[2] * ca) as f32] };
    let count = ((nu + 1) * (nv + 1)) as usize;
    let mut t = BenchTorus {
        positions: Vec::with_capacity(count),
        normals: Vec::with_capacity(count),
        uvs: Vec::with_capacity(count),
        tangents: Vec::with_capacity(count),
        bitangents: Vec::with_capacity(count),
        indices: Vec::with_capacity((nu * nv * 6) as usize),
    };
    for j in 0..=nv {
        for i in 0..=nu {
            let u = 2.0 * PI * i as f64 / nu as f64;
            let v = 2.0 * PI * j as f64 / nv as f64;
            let (su, cu) = u.sin_cos();
            let (sv, cv) = v.sin_cos();
            t.positions.push(rot([(big_r + r * cv) * cu, (big_r + r * cv) * su, r * sv]));
            t.normals.push(rot([cv * cu, cv * su, sv]));
            t.uvs.push([(rep_s * i as f64 / nu as f64) as f32, (rep_t * j as f64 / nv as f64) as f32]);
            t.tangents.push(rot([-su, cu, 0.0]));
            t.bitangents.push(rot([-sv * cu, -sv * su, cv]));
        }
    }
    let index = |i: u32, j: u32| j * (nu + 1) + i;
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (index(i, j), index(i + 1, j), index(i + 1, j + 1), index(i, j + 1));
            t.indices.extend_from_slice(&[a, b, c, a, c, d]);
        }
    }
    t
}

/// S3's per-frame CPU work: `Lts = (l·T, l·B, l·N)` with `l = S3_LIGHT − P`, unnormalized.
pub fn s3_light_vectors(torus: &BenchTorus) -> Vec<[f32; 3]> {
    (0..torus.positions.len()).map(|k| s3_light_vector(torus, k)).collect()
}

/// [`s3_light_vectors`] as texture coordinates (s, t, r, 1), written into `out` (its buffer
/// reused from frame to frame).
pub fn s3_light_texcoords_into(torus: &BenchTorus, out: &mut Vec<[f32; 4]>) {
    out.clear();
    out.extend((0..torus.positions.len()).map(|k| {
        let l = s3_light_vector(torus, k);
        [l[0], l[1], l[2], 1.0]
    }));
}

/// `Lts` of vertex `k`.
#[inline]
fn s3_light_vector(torus: &BenchTorus, k: usize) -> [f32; 3] {
    let dot = |a: [f32; 3], b: [f32; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let p = torus.positions[k];
    let l = [S3_LIGHT[0] - p[0], S3_LIGHT[1] - p[1], S3_LIGHT[2] - p[2]];
    [dot(l, torus.tangents[k]), dot(l, torus.bitangents[k]), dot(l, torus.normals[k])]
}

/// One RGBA8 texture level, row 0 (t = 0) first, 4 bytes per texel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rgba8Level {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// RGBA8 texels.
    pub texels: Vec<u8>,
}

/// A float level before quantization.
struct FloatLevel {
    size: u32,
    texels: Vec<[f64; 4]>,
}

pub(crate) fn quantize(v: f64) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Quantizes a level: `encode` maps the float texel to the stored [0, 1] value.
fn to_rgba8(level: &FloatLevel, encode: impl Fn([f64; 4]) -> [f64; 4]) -> Rgba8Level {
    let texels = level.texels.iter().flat_map(|&t| encode(t).map(quantize)).collect();
    Rgba8Level { width: level.size, height: level.size, texels }
}

/// The 2x2 box average of a square level; with `renormalize`, xyz is renormalized (normal maps).
fn box_down(level: &FloatLevel, renormalize: bool) -> FloatLevel {
    let n = level.size;
    let m = (n / 2).max(1);
    let mut texels = Vec::with_capacity((m * m) as usize);
    for y in 0..m {
        for x in 0..m {
            let mut sum = [0.0f64; 4];
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let (sx, sy) = ((2 * x + dx).min(n - 1), (2 * y + dy).min(n - 1));
                let t = level.texels[(sy * n + sx) as usize];
                for c in 0..4 {
                    sum[c] += t[c] * 0.25;
                }
            }
            if renormalize {
                let len = (sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2]).sqrt();
                if len > 0.0 {
                    for c in sum.iter_mut().take(3) {
                        *c /= len;
                    }
                }
            }
            texels.push(sum);
        }
    }
    FloatLevel { size: m, texels }
}

/// The full chain down to 1x1, each level from the unquantized level above, quantized separately.
fn mip_chain(base: FloatLevel, renormalize: bool, encode: impl Fn([f64; 4]) -> [f64; 4]) -> Vec<Rgba8Level> {
    let mut out = vec![to_rgba8(&base, &encode)];
    let mut level = base;
    while level.size > 1 {
        level = box_down(&level, renormalize);
        out.push(to_rgba8(&level, &encode));
    }
    out
}

pub(crate) fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Side of the brick textures.
pub const BRICK_SIZE: u32 = 512;

/// The brick distance field of texel (x, y): (d, row, col).
fn brick(x: u32, y: u32) -> (f64, u32, u32) {
    let row = y / 64;
    let yy = y % 64;
    let xo = (x + if row % 2 == 1 { 64 } else { 0 }) % 512;
    let col = xo / 128;
    let xx = xo % 128;
    let dx = (xx as f64 + 0.5).min(128.0 - (xx as f64 + 0.5));
    let dy = (yy as f64 + 0.5).min(64.0 - (yy as f64 + 0.5));
    (dx.min(dy) - 4.0, row, col)
}

fn brick_height(x: u32, y: u32) -> f64 {
    let (d, _, _) = brick(x, y);
    if d <= 0.0 {
        0.0
    } else {
        smoothstep(0.0, 10.0, d)
    }
}

/// The brick normal map: 10 levels (512 down to 1), `n·0.5 + 0.5` with alpha 1.
pub fn brick_normal_map() -> Vec<Rgba8Level> {
    let n = BRICK_SIZE;
    let h: Vec<f64> = (0..n * n).map(|k| brick_height(k % n, k / n)).collect();
    let at = |x: u32, y: u32| h[((y % n) * n + (x % n)) as usize];
    let mut texels = Vec::with_capacity((n * n) as usize);
    for y in 0..n {
        for x in 0..n {
            let dhdx = (at(x + 1, y) - at(x + n - 1, y)) / 2.0;
            let dhdy = (at(x, y + 1) - at(x, y + n - 1)) / 2.0;
            let v = [-8.0 * dhdx, -8.0 * dhdy, 1.0];
            let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            texels.push([v[0] / len, v[1] / len, v[2] / len, 1.0]);
        }
    }
    mip_chain(FloatLevel { size: n, texels }, true, |t| [t[0] * 0.5 + 0.5, t[1] * 0.5 + 0.5, t[2] * 0.5 + 0.5, 1.0])
}

/// The brick base colour (S3): 10 box-filtered levels, alpha 1.
pub fn brick_base() -> Vec<Rgba8Level> {
    let n = BRICK_SIZE;
    let mut texels = Vec::with_capacity((n * n) as usize);
    for y in 0..n {
        for x in 0..n {
            let (d, row, col) = brick(x, y);
            if d <= 0.0 {
                texels.push([0.78, 0.76, 0.72, 1.0]);
            } else {
                let id = row * 4 + col;
                let var = 0.8 + 0.4 * ((id.wrapping_mul(2_654_435_761) >> 24) as f64 / 255.0);
                texels.push([0.70 * var, 0.33 * var, 0.22 * var, 1.0]);
            }
        }
    }
    mip_chain(FloatLevel { size: n, texels }, false, |t| t)
}

/// The direction of face coordinates (sc, tc) in [−1, 1] on cube face `face` (+X −X +Y −Y +Z −Z).
fn cube_direction(face: usize, sc: f64, tc: f64) -> [f64; 3] {
    match face {
        0 => [1.0, -tc, -sc],
        1 => [-1.0, -tc, sc],
        2 => [sc, 1.0, tc],
        3 => [sc, -1.0, -tc],
        4 => [sc, -tc, 1.0],
        _ => [-sc, -tc, -1.0],
    }
}

fn normalize3(v: [f64; 3]) -> [f64; 3] {
    let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / len, v[1] / len, v[2] / len]
}

/// Side of the normalization cube map.
pub const NORMALIZATION_CUBE_SIZE: u32 = 64;

/// S3's normalization cube map: 6 faces (+X −X +Y −Y +Z −Z) of 64x64, one level each,
/// `normalize(dir)·0.5 + 0.5` with alpha 1.
pub fn normalization_cube() -> Vec<Rgba8Level> {
    let n = NORMALIZATION_CUBE_SIZE;
    (0..6)
        .map(|face| {
            let mut texels = Vec::with_capacity((n * n * 4) as usize);
            for j in 0..n {
                for i in 0..n {
                    let sc = 2.0 * (i as f64 + 0.5) / n as f64 - 1.0;
                    let tc = 2.0 * (j as f64 + 0.5) / n as f64 - 1.0;
                    let d = normalize3(cube_direction(face, sc, tc));
                    texels.extend([d[0] * 0.5 + 0.5, d[1] * 0.5 + 0.5, d[2] * 0.5 + 0.5, 1.0].map(quantize));
                }
            }
            Rgba8Level { width: n, height: n, texels }
        })
        .collect()
}

/// Side of S4's environment cube.
pub const ENVIRONMENT_SIZE: u32 = 256;

fn mix3(a: [f64; 3], b: [f64; 3], x: f64) -> [f64; 3] {
    std::array::from_fn(|c| a[c] * (1.0 - x) + b[c] * x)
}

/// The environment colour of texel (s, t) = ((i+.5)/256, (j+.5)/256) of `face`.
fn environment_texel(face: usize, s: f64, t: f64) -> [f64; 4] {
    let d = normalize3(cube_direction(face, 2.0 * s - 1.0, 2.0 * t - 1.0));
    let mut c = if d[1] >= 0.0 {
        mix3([0.85, 0.90, 1.00], [0.10, 0.30, 0.80], d[1].powf(0.6))
    } else {
        mix3([0.55, 0.45, 0.30], [0.20, 0.15, 0.10], (-d[1]).powf(0.5))
    };
    let grid = |v: f64| (8.0 * v - (8.0 * v).round()).abs() < 1.0 / 16.0;
    if grid(s) || grid(t) {
        c = c.map(|v| v * 0.35);
    }
    let sun = normalize3([-0.4, 0.5, 0.75]);
    let ds = d[0] * sun[0] + d[1] * sun[1] + d[2] * sun[2];
    if ds > 0.0 {
        let k = 3.0 * ds.powf(400.0);
        let tint = [1.0, 0.95, 0.8];
        c = std::array::from_fn(|i| (c[i] + k * tint[i]).min(1.0));
    }
    [c[0], c[1], c[2], 1.0]
}

/// S4's environment cube: `[face][level]`, 6 faces of 256x256 with 9 box-filtered levels each.
pub fn environment_cube() -> Vec<Vec<Rgba8Level>> {
    let n = ENVIRONMENT_SIZE;
    (0..6)
        .map(|face| {
            let mut texels = Vec::with_capacity((n * n) as usize);
            for j in 0..n {
                for i in 0..n {
                    texels.push(environment_texel(face, (i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64));
                }
            }
            mip_chain(FloatLevel { size: n, texels }, false, |t| t)
        })
        .collect()
}

/// Uploads RGBA8 levels into face `face` of `texture`.
fn upload(texture: &mut Texture, face: u32, levels: &[Rgba8Level]) -> Option<()> {
    for (l, level) in levels.iter().enumerate() {
        let texels: Vec<[f32; 4]> =
            level.texels.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]].map(|v| v as f32 / 255.0)).collect();
        texture.upload_face(face, l as u32, &texels).ok()?;
    }
    Some(())
}

pub(crate) fn texture_2d(levels: &[Rgba8Level]) -> Option<Texture> {
    let first = levels.first()?;
    let mut t = Texture::new(TextureTarget::D2, TextureFormat::Rgba8, first.width, first.height, 1).ok()?;
    upload(&mut t, 0, levels)?;
    Some(t)
}

fn texture_cube(faces: &[Vec<Rgba8Level>]) -> Option<Texture> {
    let first = faces.first()?.first()?;
    let mut t = Texture::new(TextureTarget::Cube, TextureFormat::Rgba8, first.width, first.height, 1).ok()?;
    for (face, levels) in faces.iter().enumerate() {
        upload(&mut t, face as u32, levels)?;
    }
    Some(t)
}

/// The sampler of the normal map and the base texture: trilinear, REPEAT.
pub fn trilinear_repeat() -> SamplerState {
    SamplerState {
        min_filter: MinFilter::LinearMipmapLinear,
        mag_filter: MagFilter::Linear,
        wrap_s: WrapMode::Repeat,
        wrap_t: WrapMode::Repeat,
        ..Default::default()
    }
}

fn clamp_to_edge(min_filter: MinFilter) -> SamplerState {
    SamplerState {
        min_filter,
        mag_filter: MagFilter::Linear,
        wrap_s: WrapMode::ClampToEdge,
        wrap_t: WrapMode::ClampToEdge,
        wrap_r: WrapMode::ClampToEdge,
        seamless_cube: false,
        ..Default::default()
    }
}

/// Back-face culling and the depth test LESS with writes, for both scenes.
fn torus_state() -> softgpu::RenderState {
    let mut state = softgpu::RenderState { cull: CullMode::Back, ..Default::default() };
    state.depth.test_enabled = true;
    state
}

pub(crate) fn framebuffer(width: u32, height: u32) -> FramebufferDescriptor {
    FramebufferDescriptor::rgba8_d24_s8(width, height)
}

pub(crate) fn clear() -> Step {
    Step::Clear(ClearCommand::all(CLEAR_COLOR, 1.0, 0))
}

fn positions(torus: &BenchTorus) -> Vec<[f32; 4]> {
    torus.positions.iter().map(|p| [p[0], p[1], p[2], 1.0]).collect()
}

pub(crate) fn vec4s(v: &[[f32; 3]]) -> Attribute<[f32; 4]> {
    Attribute::PerVertex(v.iter().map(|a| [a[0], a[1], a[2], 1.0]).collect())
}

fn uv4s(torus: &BenchTorus) -> Attribute<[f32; 4]> {
    Attribute::PerVertex(torus.uvs.iter().map(|a| [a[0], a[1], 0.0, 1.0]).collect())
}

/// S0: clear colour, depth and stencil, nothing else.
fn s0_scene(info: &BuiltinInfo, width: u32, height: u32) -> Scene {
    Scene {
        name: info.name.to_string(),
        description: info.description.to_string(),
        framebuffer: framebuffer(width, height),
        meshes: Vec::new(),
        programs: Vec::new(),
        textures: Vec::new(),
        steps: vec![Step::Pass("clear".into()), clear()],
    }
}

fn s3_scene(info: &BuiltinInfo, width: u32, height: u32) -> Option<Scene> {
    let torus = bench_torus();
    let mut attributes = VertexAttributes::from_positions(positions(&torus));
    attributes.normals = Attribute::PerVertex(torus.normals.clone());
    attributes.texcoords = vec![vec4s(&s3_light_vectors(&torus)), uv4s(&torus), uv4s(&torus)];
    let mesh = Mesh { attributes, indices: Some(torus.indices.clone()), topology: Topology::TriangleList };
    let program = FixedFunction {
        texture_units: vec![TexCoordUnit::default(); 3],
        ..FixedFunction::new(
            Mat4::from_cols_array(&view_matrix()),
            Mat4::from_cols_array(&projection_matrix(width, height)),
        )
    };
    let normalization: Vec<Vec<Rgba8Level>> = normalization_cube().into_iter().map(|f| vec![f]).collect();
    let textures = vec![texture_cube(&normalization)?, texture_2d(&brick_normal_map())?, texture_2d(&brick_base())?];
    let combine = |rgb, sources: [CombineSource; 2]| TexEnv {
        mode: TexEnvMode::Combine(CombineState {
            rgb,
            rgb_sources: [sources[0], sources[1], CombineSource::Constant],
            rgb_operands: [RgbOperand::SrcColor, RgbOperand::SrcColor, RgbOperand::SrcAlpha],
            ..Default::default()
        }),
        ..Default::default()
    };
    let units = vec![
        Some(SceneTextureUnit {
            texture: 0,
            sampler: clamp_to_edge(MinFilter::Linear),
            env: TexEnv { mode: TexEnvMode::Replace, ..Default::default() },
            shader: TextureShader::Standard,
        }),
        Some(SceneTextureUnit {
            texture: 1,
            sampler: trilinear_repeat(),
            env: combine(CombineFunction::Dot3Rgb, [CombineSource::Previous, CombineSource::Texture]),
            shader: TextureShader::Standard,
        }),
        Some(SceneTextureUnit {
            texture: 2,
            sampler: trilinear_repeat(),
            env: combine(CombineFunction::Modulate, [CombineSource::Previous, CombineSource::Texture]),
            shader: TextureShader::Standard,
        }),
    ];
    let texturing = SceneTexturing { units, precision: EnvPrecision::Float, ..Default::default() };
    Some(Scene {
        name: info.name.to_string(),
        description: info.description.to_string(),
        framebuffer: framebuffer(width, height),
        meshes: vec![mesh],
        programs: vec![program],
        textures,
        steps: vec![
            Step::Pass("clear".into()),
            clear(),
            Step::Pass("torus".into()),
            Step::Draw { mesh: 0, program: 0, state: torus_state(), texturing: Some(texturing) },
        ],
    })
}

/// Varyings of S4's vertex program: world P, N, T, B (3 each), then uv (2).
const S4_VARYINGS: usize = 14;

/// S4's vertex shader: clip = P·V·P_world; passes world P, N, T, B and uv.
#[derive(Debug)]
pub struct S4Vertex {
    clip_from_world: Mat4,
}

impl VertexProgram for S4Vertex {
    fn layout(&self) -> VaryingLayout {
        VaryingLayout { count: S4_VARYINGS, color_components: 0, back_colors: None, clip_distances: 0 }
    }

    fn shade(&self, attributes: &VertexAttributes, index: usize, out: &mut ShadedVertex) {
        let p = attributes.positions[index];
        out.clip = (self.clip_from_world * glam::Vec4::from(p)).to_array();
        let n = attributes.normals.get(index);
        let texcoord = |unit: usize| attributes.texcoords.get(unit).map_or([0.0; 4], |a| a.get(index));
        let (uv, t, b) = (texcoord(0), texcoord(1), texcoord(2));
        let v = &mut out.varyings;
        v[0..3].copy_from_slice(&p[0..3]);
        v[3..6].copy_from_slice(&n);
        v[6..9].copy_from_slice(&t[0..3]);
        v[9..12].copy_from_slice(&b[0..3]);
        v[12..14].copy_from_slice(&uv[0..2]);
    }
}

/// S4's fragment shader: normal map → world normal → reflection → cube environment.
#[derive(Debug)]
pub struct S4Fragment {
    /// The normal map with its sampler, checked once.
    normal_map: StampSampler,
    /// The environment cube map with its sampler, checked once.
    environment: StampSampler,
    eye: [f32; 3],
}

/// Lanes of the 2×2 quads of a stamp that hold at least one covered lane (GLSL helper
/// invocations run the shader too, so dependent coordinates have derivatives).
fn quad_lanes(coverage: u16) -> u16 {
    (0..4).filter(|q| coverage & (0xF << (4 * q)) != 0).fold(0, |m, q| m | (0xF << (4 * q)))
}

impl FragmentProgram for S4Fragment {
    fn varyings_read(&self) -> usize {
        S4_VARYINGS
    }

    /// Reads no window position; its two lookups make packing pay (one-thread CPU −13 %).
    fn packs_quads(&self) -> bool {
        true
    }

    fn shade(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        // Programs called through `dyn` are baseline code; the lane loops run in the back end's
        // instruction set (AVX-512: 16 lanes a register, one-thread S4 about 1 % faster in an
        // in-process A/B against the AVX2 build; `LitFragment` measured the other way).
        match simd_path() {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `simd_path` names only paths this CPU supports.
            SimdPath::Avx512 => unsafe { self.shade_avx512(stamp, out) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as above.
            SimdPath::Avx2 => unsafe { self.shade_avx2(stamp, out) },
            _ => self.shade_lanes(stamp, out),
        }
    }
}

impl S4Fragment {
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512vl,avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
    unsafe fn shade_avx512(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        self.shade_lanes(stamp, out);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
    unsafe fn shade_avx2(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        self.shade_lanes(stamp, out);
    }

    /// The program over the stamp's lanes (compiled once per instruction-set path; Rust never
    /// contracts into FMAs, so every path gives the same bits).
    #[inline(always)]
    fn shade_lanes(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        let v = stamp.varyings;
        let covered = stamp.coverage;
        let helpers = quad_lanes(covered) & !covered;
        // The normal map for covered lanes (counted) and helper lanes (not counted: they write
        // nothing, but their reflection vectors give the covered lanes' cube derivatives).
        // Both sets in one lookup where the sampler's stamp kernel takes them.
        let uv = [v[12], v[13], [0.0; STAMP_LANES]];
        let mut normal_fetches = 0;
        let texel = self.normal_map.sample_with_helpers(&uv, covered, helpers, &mut normal_fetches);
        // Structure of arrays over the stamp, branch-free per lane.
        // The rows as fixed-size arrays: no bounds checks inside the lane loop, which vectorizes.
        let (p, n, t, b) = (&v[0..3], &v[3..6], &v[6..9], &v[9..12]);
        let mut r = [[0.0f32; STAMP_LANES]; 3];
        for lane in 0..STAMP_LANES {
            let m = [texel[0][lane] * 2.0 - 1.0, texel[1][lane] * 2.0 - 1.0, texel[2][lane] * 2.0 - 1.0];
            let world = |c: usize| m[0] * t[c][lane] + m[1] * b[c][lane] + m[2] * n[c][lane];
            let nn = lanes::normalize3(world(0), world(1), world(2));
            let e = lanes::normalize3(self.eye[0] - p[0][lane], self.eye[1] - p[1][lane], self.eye[2] - p[2][lane]);
            let ne = nn[0] * e[0] + nn[1] * e[1] + nn[2] * e[2];
            for c in 0..3 {
                r[c][lane] = 2.0 * ne * nn[c] - e[c];
            }
        }
        // Helper lanes' colours are never written, so the environment is sampled for the covered
        // lanes only (the quad derivatives still read every lane's R).
        let mut env_fetches = 0;
        // The colour is the texel: packed words straight to the framebuffer where the sampler has
        // them so.
        match self.environment.sample_words(&r, covered, &mut env_fetches) {
            Some(words) => out.color_words = Some(words),
            None => out.color = self.environment.sample(&r, covered, &mut env_fetches),
        }
        out.texel_fetches += normal_fetches + env_fetches;
        out.dependent_fetches += env_fetches;
    }
}

pub(crate) fn normalize_f32(v: [f32; 3]) -> [f32; 3] {
    let len2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    if len2 > 0.0 {
        let inv = 1.0 / len2.sqrt();
        v.map(|c| c * inv)
    } else {
        v
    }
}

fn s4_scene(info: &BuiltinInfo, width: u32, height: u32) -> Option<Scene> {
    let torus = bench_torus();
    let mut attributes = VertexAttributes::from_positions(positions(&torus));
    attributes.normals = Attribute::PerVertex(torus.normals.clone());
    attributes.texcoords = vec![uv4s(&torus), vec4s(&torus.tangents), vec4s(&torus.bitangents)];
    let mesh = Mesh { attributes, indices: Some(torus.indices.clone()), topology: Topology::TriangleList };
    let clip_from_world =
        Mat4::from_cols_array(&projection_matrix(width, height)) * Mat4::from_cols_array(&view_matrix());
    let vertex = S4Vertex { clip_from_world };
    let fragment = S4Fragment {
        normal_map: StampSampler::new(Arc::new(texture_2d(&brick_normal_map())?), trilinear_repeat()),
        environment: StampSampler::new(
            Arc::new(texture_cube(&environment_cube())?),
            clamp_to_edge(MinFilter::LinearMipmapLinear),
        ),
        eye: EYE,
    };
    Some(Scene {
        name: info.name.to_string(),
        description: info.description.to_string(),
        framebuffer: framebuffer(width, height),
        meshes: vec![mesh],
        programs: Vec::new(),
        textures: Vec::new(),
        steps: vec![
            Step::Pass("clear".into()),
            clear(),
            Step::Pass("torus".into()),
            Step::ProgramDraw {
                mesh: 0,
                vertex: Shared::new(Arc::new(vertex)),
                fragment: Shared::new(Arc::new(fragment)),
                state: torus_state(),
            },
        ],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_torus_and_textures_have_the_specified_sizes() {
        let t = bench_torus();
        assert_eq!(t.positions.len(), 4753);
        assert_eq!(t.indices.len(), 9216 * 3);
        assert_eq!(brick_normal_map().len(), 10);
        assert_eq!(brick_base().len(), 10);
        assert_eq!(normalization_cube().len(), 6);
        let env = environment_cube();
        assert_eq!((env.len(), env[0].len()), (6, 9));
    }
}
