//! The lecture's basic bump-mapping algorithm in eye space: Blinn's perturbation per fragment from
//! a height field, N' = N − h_u (P_v × N) − h_v (N × P_u), then diffuse and specular lighting.

use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3, Vec4};
use softgpu::fragment::FragmentStamp;
use softgpu::sampler::{sample, LodSource, SampleRequest};
use softgpu::vertex::{ShadedVertex, VaryingLayout, VertexAttributes, VertexProgram};
use softgpu::{FragmentOutput, FragmentProgram, Lanes, SamplerState, Texture, STAMP_LANES};

use crate::normalize::Normalizer;

/// Light, viewer and material shared by the bump-mapping programs (all in eye space).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BumpLight {
    /// The light: w = 0 a direction toward an infinite light, w = 1 a local position.
    pub light: Vec4,
    /// A local viewer at the eye-space origin (E = −P/|P|); otherwise E = (0, 0, 1).
    pub local_viewer: bool,
    /// Base (diffuse) colour.
    pub albedo: Vec3,
    /// Ambient term, a fraction of the albedo.
    pub ambient: f32,
    /// Specular colour.
    pub specular: Vec3,
    /// Specular exponent s of max(H·N', 0)^s.
    pub shininess: f32,
}

impl Default for BumpLight {
    fn default() -> Self {
        BumpLight {
            light: Vec4::new(0.4, 0.6, 0.7, 0.0),
            local_viewer: false,
            albedo: Vec3::new(0.8, 0.62, 0.45),
            ambient: 0.12,
            specular: Vec3::splat(0.5),
            shininess: 16.0,
        }
    }
}

impl BumpLight {
    /// The unnormalized vector from eye-space point `p` toward the light.
    pub fn to_light(&self, p: Vec3) -> Vec3 {
        if self.light.w == 0.0 {
            self.light.truncate()
        } else {
            self.light.truncate() / self.light.w - p
        }
    }

    /// The unnormalized vector from eye-space point `p` toward the viewer.
    pub fn to_eye(&self, p: Vec3) -> Vec3 {
        if self.local_viewer {
            -p
        } else {
            Vec3::Z
        }
    }

    /// albedo·(ambient + max(L·N, 0)) + specular·max(H·N, 0)^s for unit L, H and N.
    pub fn shade(&self, n: Vec3, l: Vec3, h: Vec3) -> Vec3 {
        let diffuse = l.dot(n).max(0.0);
        let spec = h.dot(n).max(0.0).powf(self.shininess);
        self.albedo * (self.ambient + diffuse) + self.specular * spec
    }
}

/// Varying layout of [`EyeSpaceVertex`]: P, N, P_u, P_v (eye space, three each), then (s, t).
pub const EYE_VARYINGS: usize = 14;

/// The vertex stage of eye-space bump mapping: P and N in eye space, and the parametric
/// derivatives P_u, P_v (object-space vectors from texture-coordinate sets `p_u_set` and `p_v_set`)
/// transformed by the modelview, with (s, t) from set `texcoord_set`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EyeSpaceVertex {
    /// GL_MODELVIEW.
    pub eye_from_object: Mat4,
    /// GL_PROJECTION.
    pub clip_from_eye: Mat4,
    /// Texture-coordinate set of (s, t).
    pub texcoord_set: usize,
    /// Texture-coordinate set holding ∂P/∂s per vertex.
    pub p_u_set: usize,
    /// Texture-coordinate set holding ∂P/∂t per vertex.
    pub p_v_set: usize,
}

fn texcoord(attributes: &VertexAttributes, set: usize, index: usize) -> [f32; 4] {
    attributes.texcoords.get(set).map_or([0.0, 0.0, 0.0, 1.0], |a| a.get(index))
}

impl VertexProgram for EyeSpaceVertex {
    fn layout(&self) -> VaryingLayout {
        VaryingLayout { count: EYE_VARYINGS, color_components: 0, back_colors: None, clip_distances: 0 }
    }

    fn shade(&self, attributes: &VertexAttributes, index: usize, out: &mut ShadedVertex) {
        let p = Vec4::from(attributes.positions[index]);
        let eye = self.eye_from_object * p;
        out.clip = (self.clip_from_eye * eye).to_array();
        let m = Mat3::from_mat4(self.eye_from_object);
        let n = (m.inverse().transpose() * Vec3::from(attributes.normals.get(index))).normalize_or_zero();
        let pu = m * Vec3::from_slice(&texcoord(attributes, self.p_u_set, index)[..3]);
        let pv = m * Vec3::from_slice(&texcoord(attributes, self.p_v_set, index)[..3]);
        let st = texcoord(attributes, self.texcoord_set, index);
        let eye3 = if eye.w != 0.0 { eye.truncate() / eye.w } else { eye.truncate() };
        let values = [eye3, n, pu, pv];
        for (k, v) in values.iter().enumerate() {
            out.varyings[3 * k..3 * k + 3].copy_from_slice(&v.to_array());
        }
        out.varyings[12] = st[0];
        out.varyings[13] = st[1];
    }
}

/// Reads lane `l` of varyings `k..k+3` as a vector.
pub(crate) fn lane_vec(v: &[Lanes], k: usize, l: usize) -> Vec3 {
    Vec3::new(v[k][l], v[k + 1][l], v[k + 2][l])
}

/// Writes colour `c` with alpha 1 to lane `l` of `out` (the counterpart of [`lane_vec`]).
pub(crate) fn write_opaque(out: &mut FragmentOutput, l: usize, c: Vec3) {
    out.color[0][l] = c.x;
    out.color[1][l] = c.y;
    out.color[2][l] = c.z;
    out.color[3][l] = 1.0;
}

/// The mipmap level a quad's footprint selects on a `size`-texel texture (λ rounded, clamped to
/// the texture's levels; 0 when the sampler has no mipmap filter).
pub(crate) fn footprint_levels(s: &Lanes, t: &Lanes, size: f32, sampler: &SamplerState, levels: u32) -> Lanes {
    let mut out = [0.0; STAMP_LANES];
    if !sampler.min_filter.uses_mipmaps() {
        return out;
    }
    let (sx, sy) = (FragmentStamp::ddx(s), FragmentStamp::ddy(s));
    let (tx, ty) = (FragmentStamp::ddx(t), FragmentStamp::ddy(t));
    for l in 0..STAMP_LANES {
        let rho = (sx[l].hypot(tx[l])).max(sy[l].hypot(ty[l])) * size;
        let lambda = if rho > 0.0 && rho.is_finite() { rho.log2() } else { 0.0 };
        out[l] = lambda.round().clamp(0.0, levels.saturating_sub(1) as f32);
    }
    out
}

/// The fragment stage of eye-space bump mapping. Per fragment: N renormalized; h_u, h_v by central
/// differences of the height field (one texel of the selected mipmap level apart, bilinear), in
/// eye units (`height_scale` is the eye-space height of h = 1); Blinn's
/// N' = c·N − h_u (P_v × N) − h_v (N × P_u) with c = (P_u × P_v)·N (the perturbed P'_u × P'_v for
/// unit N; the sign keeps N' outward for mirrored parametrizations); N', L and H normalized by
/// `normalize`; then [`BumpLight::shade`].
#[derive(Clone, Debug)]
pub struct EyeSpaceBump {
    /// The height field (red channel, 0..1).
    pub height: Arc<Texture>,
    /// How it is sampled (a mipmap filter selects a level per quad; sample with LINEAR filtering).
    pub sampler: SamplerState,
    /// Eye-space height of h = 1.
    pub height_scale: f32,
    /// Light, viewer and material.
    pub light: BumpLight,
    /// How N, N', L and H are normalized.
    pub normalize: Normalizer,
}

impl EyeSpaceBump {
    fn height_at(&self, s: &Lanes, t: &Lanes, lod: &Lanes, lanes: u16, fetches: &mut u64) -> Lanes {
        let coords = [*s, *t, [0.0; STAMP_LANES]];
        let request = SampleRequest { coords: &coords, lanes, lod: LodSource::Explicit(lod), unit_lod_bias: 0.0 };
        sample(&self.height, &self.sampler, &request, fetches)[0]
    }
}

/// Normalizes one vector per lane with `normalizer`; returns the texels read.
pub(crate) fn normalize_stamp_vectors(normalizer: &Normalizer, v: &mut [Vec3; STAMP_LANES], lanes: u16) -> u64 {
    let mut packed = [[0.0; STAMP_LANES]; 3];
    for (l, x) in v.iter().enumerate() {
        packed[0][l] = x.x;
        packed[1][l] = x.y;
        packed[2][l] = x.z;
    }
    let fetches = normalizer.normalize_lanes(&mut packed, lanes);
    for (l, x) in v.iter_mut().enumerate() {
        *x = Vec3::new(packed[0][l], packed[1][l], packed[2][l]);
    }
    fetches
}

impl FragmentProgram for EyeSpaceBump {
    fn varyings_read(&self) -> usize {
        EYE_VARYINGS
    }

    fn shade(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        let v = stamp.varyings;
        let (s, t) = (&v[12], &v[13]);
        let size = self.height.level(0, 0).width.max(1) as f32;
        let lod = footprint_levels(s, t, size, &self.sampler, self.height.levels());
        let mut fetches = 0;
        let mut shifted = |ds: f32, dt: f32| {
            let mut ss = *s;
            let mut tt = *t;
            for l in 0..STAMP_LANES {
                let delta = lod[l].exp2() / size;
                ss[l] += ds * delta;
                tt[l] += dt * delta;
            }
            self.height_at(&ss, &tt, &lod, 0xffff, &mut fetches)
        };
        let (hs_p, hs_m, ht_p, ht_m) = (shifted(1.0, 0.0), shifted(-1.0, 0.0), shifted(0.0, 1.0), shifted(0.0, -1.0));
        let mut n = [Vec3::ZERO; STAMP_LANES];
        for (l, x) in n.iter_mut().enumerate() {
            *x = lane_vec(v, 3, l);
        }
        fetches += normalize_stamp_vectors(&self.normalize, &mut n, stamp.coverage);
        let mut perturbed = [Vec3::ZERO; STAMP_LANES];
        let mut to_light = [Vec3::ZERO; STAMP_LANES];
        let mut to_eye = [Vec3::ZERO; STAMP_LANES];
        for l in 0..STAMP_LANES {
            let p = lane_vec(v, 0, l);
            let (pu, pv) = (lane_vec(v, 6, l), lane_vec(v, 9, l));
            let delta = lod[l].exp2() / size;
            let h_u = (hs_p[l] - hs_m[l]) / (2.0 * delta) * self.height_scale;
            let h_v = (ht_p[l] - ht_m[l]) / (2.0 * delta) * self.height_scale;
            let c = pu.cross(pv).dot(n[l]);
            let sign = if c < 0.0 { -1.0 } else { 1.0 };
            perturbed[l] = sign * (c * n[l] - h_u * pv.cross(n[l]) - h_v * n[l].cross(pu));
            to_light[l] = self.light.to_light(p);
            to_eye[l] = self.light.to_eye(p).normalize_or_zero();
        }
        fetches += normalize_stamp_vectors(&self.normalize, &mut perturbed, stamp.coverage);
        fetches += normalize_stamp_vectors(&self.normalize, &mut to_light, stamp.coverage);
        let mut half = [Vec3::ZERO; STAMP_LANES];
        for l in 0..STAMP_LANES {
            half[l] = to_light[l] + to_eye[l];
        }
        fetches += normalize_stamp_vectors(&self.normalize, &mut half, stamp.coverage);
        for l in 0..STAMP_LANES {
            let c = self.light.shade(perturbed[l], to_light[l], half[l]);
            write_opaque(out, l, c);
        }
        out.texel_fetches += fetches;
    }
}
