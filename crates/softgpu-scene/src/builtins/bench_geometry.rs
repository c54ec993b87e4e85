//! Built-in benchmark scene S6 (docs/bench/S6.md): a geometry-heavy field of 256 welded tori, 1,048,576 triangles in one indexed draw, lit per fragment by SCENES.md's lighting model, and the scene data shared with the Mesa reference.
//!
//! Everything both implementations need (the tori in world space with a per-vertex albedo, the
//! matrices, the light) is generated here by public functions; `tools/ref-gl` draws the same data
//! through OpenGL on Mesa (`bench_scenes`, scene S6). Choices docs/bench/S6.md leaves open are
//! those of S1/S2 (`bench_shadows`): geometry in f64 stored as f32, matrices in f32 through glam,
//! depth LESS with writes, back faces culled, alpha 1.

use std::sync::Arc;

use glam::{DMat3, DVec3, Mat4, Vec3, Vec4};
use softgpu::fragment::{FragmentOutput, FragmentProgram, FragmentStamp, STAMP_LANES};
use softgpu::vertex::{ShadedVertex, VaryingLayout, VertexProgram};
use softgpu::{Attribute, SimdPath, Topology, VertexAttributes};

use super::bench::{clear, framebuffer};
use super::bench_lanes as lanes;
use super::bench_shadows::{simd_path, welded_torus};
use crate::builtin::BuiltinInfo;
use crate::{Mesh, Scene, Shared, Step};

/// The scenes of this family.
pub const INFOS: &[BuiltinInfo] = &[BuiltinInfo {
    name: "bench-s6",
    description: "Benchmark S6 (docs/bench/S6.md): geometry throughput, a 16x16 field of differently tilted and \
                  coloured welded tori, 1,048,576 triangles in one indexed draw (about half back-face culled, most \
                  smaller than a pixel), lit per fragment with a Blinn-Phong highlight",
    size: (1280, 720),
}];

/// Builds scene `name` of this family at `width`×`height`.
pub fn scene(name: &str, width: u32, height: u32) -> Option<Scene> {
    let info = INFOS.iter().find(|i| i.name == name)?;
    if width == 0 || height == 0 {
        return None;
    }
    match name {
        "bench-s6" => Some(s6_scene(info, width, height)),
        _ => None,
    }
}

/// Tori per row and per column of the field.
pub const FIELD_SIDE: u32 = 16;
/// Major and minor radius of each torus.
pub const TORUS_RADII: (f64, f64) = (0.32, 0.12);
/// Segments of each torus (around the axis, around the tube).
pub const TORUS_SEGMENTS: (u32, u32) = (64, 32);
/// Triangles of the field: 256 · 64 · 32 · 2.
pub const FIELD_TRIANGLES: usize = (FIELD_SIDE * FIELD_SIDE * TORUS_SEGMENTS.0 * TORUS_SEGMENTS.1 * 2) as usize;
/// Pixels of the frame covered by a torus at 1280x720, counted on Mesa's image.
pub const FIELD_COVERED_PIXELS: u64 = 356_316;
/// The eye.
pub const EYE: [f32; 3] = [0.0, 10.0, 12.0];
/// The look-at target.
pub const TARGET: [f32; 3] = [0.0, 0.0, 1.0];
/// Vertical field of view, degrees.
pub const FOVY_DEGREES: f32 = 45.0;
/// Near and far planes.
pub const NEAR_FAR: (f32, f32) = (1.0, 60.0);
/// The point light (world space).
pub const LIGHT: [f32; 3] = [-6.0, 12.0, 8.0];
/// Floats per interleaved vertex: pos3, nrm3, rgb3 (36 bytes).
pub const VERTEX_FLOATS: usize = 9;

/// The field in world space: one mesh of every torus, each vertex with its torus's albedo.
#[derive(Clone, Debug, PartialEq)]
pub struct GeometryField {
    /// World positions.
    pub positions: Vec<[f32; 3]>,
    /// Unit world normals.
    pub normals: Vec<[f32; 3]>,
    /// Albedo (RGB) per vertex, constant over a torus.
    pub albedos: Vec<[f32; 3]>,
    /// Triangle list, CCW from outside.
    pub indices: Vec<u32>,
}

impl GeometryField {
    /// The vertices interleaved as pos3, nrm3, rgb3 (the VBO layout of docs/bench/S6.md).
    pub fn interleaved(&self) -> Vec<f32> {
        let mut out = Vec::with_capacity(self.positions.len() * VERTEX_FLOATS);
        for k in 0..self.positions.len() {
            out.extend_from_slice(&self.positions[k]);
            out.extend_from_slice(&self.normals[k]);
            out.extend_from_slice(&self.albedos[k]);
        }
        out
    }
}

/// Torus (i, j) of the field: its model matrix `T(c) · Ry(yaw) · Rx(tilt)` and its albedo.
pub fn field_torus(i: u32, j: u32) -> (DVec3, f64, f64, [f32; 3]) {
    let centre = DVec3::new(i as f64 - 7.5, 0.5, j as f64 - 7.5);
    let yaw = 23.0 * i as f64 + 41.0 * j as f64;
    let tilt = 35.0 + 10.0 * ((3 * i + 5 * j) % 6) as f64;
    let (u, v) = (i as f32 / 15.0, j as f32 / 15.0);
    let albedo = [0.25 + 0.65 * u, 0.30 + 0.55 * v, 0.85 - 0.30 * (u + v)];
    (centre, yaw, tilt, albedo)
}

/// The field of docs/bench/S6.md: tori in row-major order (j outer, i inner), each the welded
/// torus of SCENES.md with `TORUS_RADII` and `TORUS_SEGMENTS` under its model matrix.
pub fn geometry_field() -> GeometryField {
    let (big_r, r) = TORUS_RADII;
    let torus = welded_torus(big_r, r, TORUS_SEGMENTS.0, TORUS_SEGMENTS.1);
    let count = (FIELD_SIDE * FIELD_SIDE) as usize;
    let per = torus.positions.len();
    let mut field = GeometryField {
        positions: Vec::with_capacity(count * per),
        normals: Vec::with_capacity(count * per),
        albedos: Vec::with_capacity(count * per),
        indices: Vec::with_capacity(count * torus.indices.len()),
    };
    let to_f32 = |v: DVec3| [v.x as f32, v.y as f32, v.z as f32];
    for j in 0..FIELD_SIDE {
        for i in 0..FIELD_SIDE {
            let (centre, yaw, tilt, albedo) = field_torus(i, j);
            let rotation = DMat3::from_rotation_y(yaw.to_radians()) * DMat3::from_rotation_x(tilt.to_radians());
            let base = field.positions.len() as u32;
            for (p, n) in torus.positions.iter().zip(&torus.normals) {
                field.positions.push(to_f32(rotation * DVec3::from(*p) + centre));
                field.normals.push(to_f32(rotation * DVec3::from(*n)));
                field.albedos.push(albedo);
            }
            field.indices.extend(torus.indices.iter().map(|&k| base + k));
        }
    }
    field
}

/// The view matrix (`gluLookAt(EYE, TARGET, +y)`), column-major.
pub fn view_matrix() -> [f32; 16] {
    Mat4::look_at_rh(Vec3::from(EYE), Vec3::from(TARGET), Vec3::Y).to_cols_array()
}

/// The projection (`gluPerspective(45°, width/height, 1, 60)`), column-major.
pub fn projection_matrix(width: u32, height: u32) -> [f32; 16] {
    let aspect = width.max(1) as f32 / height.max(1) as f32;
    Mat4::perspective_rh_gl(FOVY_DEGREES.to_radians(), aspect, NEAR_FAR.0, NEAR_FAR.1).to_cols_array()
}

/// Varyings of S6: world P (3), N (3), albedo (3).
const FIELD_VARYINGS: usize = 9;

/// S6's vertex shader: clip = P·V·P_world; passes world P, N and the albedo (`gl_Color.rgb`).
#[derive(Debug)]
pub struct FieldVertex {
    clip_from_world: Mat4,
}

impl VertexProgram for FieldVertex {
    fn layout(&self) -> VaryingLayout {
        VaryingLayout { count: FIELD_VARYINGS, color_components: 0, back_colors: None, clip_distances: 0 }
    }

    fn shade(&self, attributes: &VertexAttributes, index: usize, out: &mut ShadedVertex) {
        let p = attributes.positions[index];
        out.clip = (self.clip_from_world * Vec4::from(p)).to_array();
        let n = attributes.normals.get(index);
        let albedo = attributes.colors.get(index);
        let v = &mut out.varyings;
        v[0..3].copy_from_slice(&p[0..3]);
        v[3..6].copy_from_slice(&n);
        v[6..9].copy_from_slice(&albedo[0..3]);
    }
}

/// S6's fragment shader: `0.2·albedo + 0.9·d·albedo + 0.5·s` (SCENES.md's lighting model, white
/// light, no attenuation), alpha 1.
#[derive(Debug)]
pub struct FieldFragment;

impl FragmentProgram for FieldFragment {
    fn varyings_read(&self) -> usize {
        FIELD_VARYINGS
    }

    fn shade(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        // Programs called through `dyn` are baseline code; the lane loops run on AVX2 where the
        // back end does, as `LitFragment`'s (its AVX-512 build measured slower there).
        match simd_path() {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `simd_path` names only paths this CPU supports, and AVX-512 includes AVX2's.
            SimdPath::Avx512 | SimdPath::Avx2 => unsafe { self.shade_avx2(stamp, out) },
            _ => self.shade_lanes(stamp, out),
        }
    }
}

impl FieldFragment {
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
    unsafe fn shade_avx2(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        self.shade_lanes(stamp, out);
    }

    /// The program over the stamp's covered 2×2 quads (compiled once per instruction-set path;
    /// Rust never contracts into FMAs, so every path gives the same bits). Most of S6's
    /// triangles are smaller than a pixel, so most stamps cover one quad: a quad with no
    /// covered lane is not shaded (its colour is 0, which no buffer receives). Each lane's
    /// arithmetic is the same whichever quads run.
    #[inline(always)]
    fn shade_lanes(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        const QUAD: usize = 4;
        let v = stamp.varyings;
        // The rows as fixed-size arrays: no bounds checks inside the lane loops, which vectorize.
        let (px, py, pz, nx, ny, nz) = (&v[0], &v[1], &v[2], &v[3], &v[4], &v[5]);
        let (ar, ag, ab) = (&v[6], &v[7], &v[8]);
        for quad in 0..STAMP_LANES / QUAD {
            let first = quad * QUAD;
            let [red, green, blue, _] = &mut out.color;
            if (stamp.coverage >> first) & 0xf == 0 {
                for channel in [&mut *red, &mut *green, &mut *blue] {
                    channel[first..first + QUAD].fill(0.0);
                }
                continue;
            }
            let (mut diffuse, mut specular) = ([0.0f32; QUAD], [0.0f32; QUAD]);
            for lane in 0..QUAD {
                let i = first + lane;
                let n = lanes::normalize3(nx[i], ny[i], nz[i]);
                let l = lanes::normalize3(LIGHT[0] - px[i], LIGHT[1] - py[i], LIGHT[2] - pz[i]);
                let e = lanes::normalize3(EYE[0] - px[i], EYE[1] - py[i], EYE[2] - pz[i]);
                let h = lanes::normalize3(l[0] + e[0], l[1] + e[1], l[2] + e[2]);
                let d = (n[0] * l[0] + n[1] * l[1] + n[2] * l[2]).max(0.0);
                let highlight = lanes::pow48((n[0] * h[0] + n[1] * h[1] + n[2] * h[2]).max(0.0));
                diffuse[lane] = d;
                specular[lane] = if d > 0.0 { highlight } else { 0.0 };
            }
            for (color, albedo) in [(&mut *red, ar), (&mut *green, ag), (&mut *blue, ab)] {
                for lane in 0..QUAD {
                    let a = albedo[first + lane];
                    color[first + lane] = 0.2 * a + (0.9 * diffuse[lane] * a + 0.5 * specular[lane]);
                }
            }
        }
        out.color[3] = [1.0; STAMP_LANES];
    }
}

fn s6_scene(info: &BuiltinInfo, width: u32, height: u32) -> Scene {
    let field = geometry_field();
    let mut attributes =
        VertexAttributes::from_positions(field.positions.iter().map(|p| [p[0], p[1], p[2], 1.0]).collect());
    attributes.normals = Attribute::PerVertex(field.normals);
    attributes.colors = Attribute::PerVertex(field.albedos.iter().map(|a| [a[0], a[1], a[2], 1.0]).collect());
    let mesh = Mesh { attributes, indices: Some(field.indices), topology: Topology::TriangleList };
    let clip_from_world =
        Mat4::from_cols_array(&projection_matrix(width, height)) * Mat4::from_cols_array(&view_matrix());
    Scene {
        name: info.name.to_string(),
        description: info.description.to_string(),
        framebuffer: framebuffer(width, height),
        meshes: vec![mesh],
        programs: Vec::new(),
        textures: Vec::new(),
        steps: vec![
            Step::Pass("clear".into()),
            clear(),
            Step::Pass("field".into()),
            Step::ProgramDraw {
                mesh: 0,
                vertex: Shared::new(Arc::new(FieldVertex { clip_from_world })),
                fragment: Shared::new(Arc::new(FieldFragment)),
                state: super::opaque(),
            },
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// S6's fragment shader for one lane, the formula of the program's lane loops.
    fn field_lane(v: &[[f32; STAMP_LANES]; FIELD_VARYINGS], lane: usize) -> [f32; 3] {
        let n = lanes::normalize3(v[3][lane], v[4][lane], v[5][lane]);
        let l = lanes::normalize3(LIGHT[0] - v[0][lane], LIGHT[1] - v[1][lane], LIGHT[2] - v[2][lane]);
        let e = lanes::normalize3(EYE[0] - v[0][lane], EYE[1] - v[1][lane], EYE[2] - v[2][lane]);
        let h = lanes::normalize3(l[0] + e[0], l[1] + e[1], l[2] + e[2]);
        let d = (n[0] * l[0] + n[1] * l[1] + n[2] * l[2]).max(0.0);
        let highlight = lanes::pow48((n[0] * h[0] + n[1] * h[1] + n[2] * h[2]).max(0.0));
        let s = if d > 0.0 { highlight } else { 0.0 };
        std::array::from_fn(|c| {
            let a = v[6 + c][lane];
            0.2 * a + (0.9 * d * a + 0.5 * s)
        })
    }

    #[test]
    fn the_fragment_program_shades_covered_lanes_as_each_lane_alone() {
        // Random stamps and coverages (one lane to all 16), through the dispatched build and the
        // baseline build: every covered lane has the one-lane formula's bits.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut unit = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        for round in 0..2000 {
            let mut v = [[0.0f32; STAMP_LANES]; FIELD_VARYINGS];
            // Positions around the field, normals of any length, albedos in [0, 1).
            let (positions, rest) = v.split_at_mut(3);
            let (normals, albedos) = rest.split_at_mut(3);
            positions.iter_mut().flatten().for_each(|x| *x = (unit() - 0.5) * 20.0);
            normals.iter_mut().flatten().for_each(|x| *x = unit() - 0.5);
            albedos.iter_mut().flatten().for_each(|x| *x = unit());
            let coverage = match round % 3 {
                0 => 1u16 << (round % 16),
                1 => (unit() * 65536.0) as u16 | 1,
                _ => 0xffff,
            };
            let depth = [0.5f32; STAMP_LANES];
            let stamp = FragmentStamp { x: 0, y: 0, coverage, front_facing: true, varyings: &v, depth: &depth };
            let (mut dispatched, mut baseline) = (FragmentOutput::default(), FragmentOutput::default());
            FieldFragment.shade(&stamp, &mut dispatched);
            FieldFragment.shade_lanes(&stamp, &mut baseline);
            for lane in (0..STAMP_LANES).filter(|&lane| coverage & (1 << lane) != 0) {
                let expected = field_lane(&v, lane).map(f32::to_bits);
                for out in [&dispatched, &baseline] {
                    let got = [out.color[0][lane], out.color[1][lane], out.color[2][lane]].map(f32::to_bits);
                    assert_eq!(got, expected, "lane {lane} of round {round}");
                    assert_eq!(out.color[3][lane], 1.0);
                }
            }
        }
    }

    #[test]
    fn the_field_has_over_a_million_outward_triangles() {
        let field = geometry_field();
        assert_eq!(FIELD_TRIANGLES, 1_048_576);
        assert_eq!(field.indices.len(), FIELD_TRIANGLES * 3);
        assert_eq!(field.positions.len(), 256 * 64 * 32);
        assert!(field.indices.iter().all(|&k| (k as usize) < field.positions.len()));
        // Every triangle of the first and the last torus is CCW seen from outside.
        let per = 64 * 32 * 2;
        for t in
            field.indices.chunks_exact(3).take(per).chain(field.indices.chunks_exact(3).skip(FIELD_TRIANGLES - per))
        {
            let p: [Vec3; 3] = std::array::from_fn(|c| Vec3::from(field.positions[t[c] as usize]));
            let face = (p[1] - p[0]).cross(p[2] - p[0]);
            let vn: Vec3 = t.iter().map(|&k| Vec3::from(field.normals[k as usize])).sum();
            assert!(face.dot(vn) > 0.0, "{t:?}");
        }
        // Tori stay inside their unit cell: neighbours never intersect.
        let reach = (TORUS_RADII.0 + TORUS_RADII.1) as f32;
        assert!(reach < 0.5);
        for (k, p) in field.positions.iter().enumerate().step_by(997) {
            let torus = (k / (64 * 32)) as u32;
            let (centre, ..) = field_torus(torus % FIELD_SIDE, torus / FIELD_SIDE);
            let d = Vec3::from(*p) - centre.as_vec3();
            assert!(d.length() <= reach + 1e-5, "{k}: {d}");
        }
    }
}
