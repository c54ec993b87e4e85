//! The lecture's fast bump-mapping algorithm in tangent space: L and H moved to tangent space per
//! vertex, interpolated, renormalized per fragment and lit with a normal map — as a fragment
//! program, or as 2001 fixed function (normalization cube map, DOT3 combiners, specular passes).

use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3, Vec4};
use softgpu::fragment::FragmentStamp;
use softgpu::sampler::{sample, LodSource, SampleRequest};
use softgpu::vertex::{ShadedVertex, VaryingLayout, VertexAttributes, VertexProgram};
use softgpu::{
    BlendComponent, BlendEquation, BlendFactor, BlendState, CombineFunction, CombineSource, CombineState,
    CompareFunction, DepthState, FragmentOutput, FragmentProgram, RenderState, RgbOperand, SamplerState, TexEnv,
    TexEnvMode, Texture, STAMP_LANES,
};

use crate::bump_eye::{lane_vec, normalize_stamp_vectors, write_opaque, BumpLight};
use crate::normalize::Normalizer;
use crate::tangent_space::Frame;

/// Tangent-space L and H (unit) of one vertex: P, N and the tangent `[x, y, z, w]` in object space,
/// moved to eye space by `eye_from_object`; L and E toward `light`'s light and viewer, normalized,
/// H = (L + E)/|L + E|, then both through R⁻¹ = (T B N)ᵀ. A degenerate frame gives (0, 0, 1).
pub fn vertex_tangent_vectors(
    eye_from_object: Mat4,
    light: &BumpLight,
    position: [f32; 4],
    normal: [f32; 3],
    tangent: [f32; 4],
) -> (Vec3, Vec3) {
    let eye = eye_from_object * Vec4::from(position);
    let p = if eye.w != 0.0 { eye.truncate() / eye.w } else { eye.truncate() };
    let m = Mat3::from_mat4(eye_from_object);
    let n = m.inverse().transpose() * Vec3::from(normal);
    let t = m * Vec3::new(tangent[0], tangent[1], tangent[2]);
    let Some(frame) = Frame::from_tangent(n, [t.x, t.y, t.z, tangent[3]]) else {
        return (Vec3::Z, Vec3::Z);
    };
    let l = light.to_light(p).normalize_or_zero();
    let e = light.to_eye(p).normalize_or_zero();
    let h = (l + e).normalize_or_zero();
    (frame.to_tangent(l), frame.to_tangent(h))
}

/// [`vertex_tangent_vectors`] for every vertex of `attributes` (tangents from texture-coordinate
/// set `tangent_set`), as texture coordinates (x, y, z, 1): the per-vertex work of the fixed-function
/// path, done by the host as 2001 applications did. Returns (L, H) arrays.
pub fn tangent_space_texcoords(
    attributes: &VertexAttributes,
    tangent_set: usize,
    eye_from_object: Mat4,
    light: &BumpLight,
) -> (Vec<[f32; 4]>, Vec<[f32; 4]>) {
    let mut ls = Vec::with_capacity(attributes.len());
    let mut hs = Vec::with_capacity(attributes.len());
    for i in 0..attributes.len() {
        let tangent = attributes.texcoords.get(tangent_set).map_or([1.0, 0.0, 0.0, 1.0], |a| a.get(i));
        let (l, h) =
            vertex_tangent_vectors(eye_from_object, light, attributes.positions[i], attributes.normals.get(i), tangent);
        ls.push([l.x, l.y, l.z, 1.0]);
        hs.push([h.x, h.y, h.z, 1.0]);
    }
    (ls, hs)
}

/// Varying layout of [`TangentSpaceVertex`]: (s, t), tangent-space L, tangent-space H.
pub const TANGENT_VARYINGS: usize = 8;

/// The vertex stage of the fast algorithm: [`vertex_tangent_vectors`] per vertex, with (s, t)
/// from set `texcoord_set` and the tangent from set `tangent_set`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TangentSpaceVertex {
    /// GL_MODELVIEW.
    pub eye_from_object: Mat4,
    /// GL_PROJECTION.
    pub clip_from_eye: Mat4,
    /// Light and viewer (eye space).
    pub light: BumpLight,
    /// Texture-coordinate set of (s, t).
    pub texcoord_set: usize,
    /// Texture-coordinate set of the tangent `[x, y, z, w]`.
    pub tangent_set: usize,
}

impl VertexProgram for TangentSpaceVertex {
    fn layout(&self) -> VaryingLayout {
        VaryingLayout { count: TANGENT_VARYINGS, color_components: 0, back_colors: None, clip_distances: 0 }
    }

    fn shade(&self, attributes: &VertexAttributes, index: usize, out: &mut ShadedVertex) {
        let position = attributes.positions[index];
        out.clip = (self.clip_from_eye * self.eye_from_object * Vec4::from(position)).to_array();
        let tangent = attributes.texcoords.get(self.tangent_set).map_or([1.0, 0.0, 0.0, 1.0], |a| a.get(index));
        let (l, h) =
            vertex_tangent_vectors(self.eye_from_object, &self.light, position, attributes.normals.get(index), tangent);
        let st = attributes.texcoords.get(self.texcoord_set).map_or([0.0; 4], |a| a.get(index));
        out.varyings[..2].copy_from_slice(&st[..2]);
        out.varyings[2..5].copy_from_slice(&l.to_array());
        out.varyings[5..8].copy_from_slice(&h.to_array());
    }
}

/// What [`TangentSpaceBump`] writes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TangentView {
    /// The lit surface.
    Lit,
    /// The normalization's error on the interpolated L: red = | |L'| − 1 |·`scale`,
    /// green = angle(L', L/|L|) in radians·`scale`, blue = the lit surface's grey at ¼ for context.
    NormalizationError {
        /// Gain of the error map.
        scale: f32,
    },
}

/// The fragment stage of the fast algorithm: interpolated L and H renormalized by `normalize`,
/// N' fetched from the RGB normal map (expanded by 2c − 1, renormalized exactly as the map stores
/// unit normals), then [`BumpLight::shade`].
#[derive(Clone, Debug)]
pub struct TangentSpaceBump {
    /// The tangent-space normal map (RGB = 0.5·n + 0.5).
    pub normal_map: Arc<Texture>,
    /// How it is sampled.
    pub sampler: SamplerState,
    /// Light colours and exponent (its direction was used per vertex).
    pub light: BumpLight,
    /// How L and H are renormalized.
    pub normalize: Normalizer,
    /// What to write.
    pub view: TangentView,
}

impl FragmentProgram for TangentSpaceBump {
    fn varyings_read(&self) -> usize {
        TANGENT_VARYINGS
    }

    fn shade(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        let v = stamp.varyings;
        let coords = [v[0], v[1], [0.0; STAMP_LANES]];
        let request =
            SampleRequest { coords: &coords, lanes: stamp.coverage, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
        let mut fetches = 0;
        let texel = sample(&self.normal_map, &self.sampler, &request, &mut fetches);
        let mut l = [Vec3::ZERO; STAMP_LANES];
        let mut h = [Vec3::ZERO; STAMP_LANES];
        for i in 0..STAMP_LANES {
            l[i] = lane_vec(v, 2, i);
            h[i] = lane_vec(v, 5, i);
        }
        let raw = l;
        fetches += normalize_stamp_vectors(&self.normalize, &mut l, stamp.coverage);
        fetches += normalize_stamp_vectors(&self.normalize, &mut h, stamp.coverage);
        for i in 0..STAMP_LANES {
            let n = Vec3::new(2.0 * texel[0][i] - 1.0, 2.0 * texel[1][i] - 1.0, 2.0 * texel[2][i] - 1.0)
                .normalize_or_zero();
            let lit = self.light.shade(n, l[i], h[i]);
            let c = match self.view {
                TangentView::Lit => lit,
                TangentView::NormalizationError { scale } => {
                    let exact = raw[i].normalize_or_zero();
                    let length = (l[i].length() - 1.0).abs();
                    let angle = crate::tangent_space::angle_between(l[i], exact);
                    let grey = (lit.x + lit.y + lit.z) / 12.0;
                    Vec3::new(length * scale + grey, angle * scale + grey, grey)
                }
            };
            write_opaque(out, i, c);
        }
        out.texel_fetches += fetches;
    }
}

fn combine(rgb: CombineFunction, sources: [CombineSource; 3]) -> TexEnv {
    TexEnv {
        mode: TexEnvMode::Combine(CombineState {
            rgb,
            rgb_sources: sources,
            rgb_operands: [RgbOperand::SrcColor; 3],
            ..Default::default()
        }),
        ..Default::default()
    }
}

/// The diffuse pass of the fixed-function path, one environment per unit: unit 0 the normalization
/// cube map at the tangent-space L (REPLACE), unit 1 the normal map with DOT3_RGB(texture, previous)
/// = max(N'·L, 0) (DOT3 clamps), unit 2 ADD of the ambient constant, unit 3 MODULATE by the
/// primary colour (the albedo as vertex colour). Units 2 and 3 need any complete texture bound.
pub fn dot3_diffuse_envs(ambient: f32) -> [TexEnv; 4] {
    use CombineSource::*;
    let replace = TexEnv { mode: TexEnvMode::Replace, ..Default::default() };
    let mut add = combine(CombineFunction::Add, [Previous, Constant, Constant]);
    add.color = [ambient, ambient, ambient, 1.0];
    [
        replace,
        combine(CombineFunction::Dot3Rgb, [Texture, Previous, Constant]),
        add,
        combine(CombineFunction::Modulate, [Previous, PrimaryColor, Constant]),
    ]
}

/// The specular pass: unit 0 the cube map at the tangent-space H, unit 1 DOT3_RGB with the normal
/// map = max(N'·H, 0), then `squarings` units each MODULATE(previous, previous) — (N'·H)^(2^k), so
/// 4 squarings give the exponent 16 — and a last unit MODULATE by the specular colour constant.
/// Units after 1 need any complete texture bound. At most 6 squarings (8 units).
pub fn dot3_specular_envs(specular: Vec3, squarings: usize) -> Vec<TexEnv> {
    use CombineSource::*;
    let mut envs = vec![
        TexEnv { mode: TexEnvMode::Replace, ..Default::default() },
        combine(CombineFunction::Dot3Rgb, [Texture, Previous, Constant]),
    ];
    for _ in 0..squarings.min(6) {
        envs.push(combine(CombineFunction::Modulate, [Previous, Previous, Constant]));
    }
    let mut tint = combine(CombineFunction::Modulate, [Previous, Constant, Constant]);
    tint.color = [specular.x, specular.y, specular.z, 1.0];
    envs.push(tint);
    envs
}

/// The render state of the diffuse pass (depth LESS, written) and of the specular pass (depth
/// EQUAL, not written, added with ONE, ONE), from a base state.
pub fn dot3_pass_states(base: RenderState) -> (RenderState, RenderState) {
    let diffuse = RenderState {
        depth: DepthState { test_enabled: true, compare: CompareFunction::Less, write_enabled: true },
        ..base
    };
    let add =
        BlendComponent { src_factor: BlendFactor::One, dst_factor: BlendFactor::One, equation: BlendEquation::Add };
    let specular = RenderState {
        depth: DepthState { test_enabled: true, compare: CompareFunction::Equal, write_enabled: false },
        blend: BlendState::uniform(add),
        ..base
    };
    (diffuse, specular)
}
