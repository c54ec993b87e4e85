//! Reflective bump mapping as dependent texturing: per fragment, the frame (T, B, N), the normal map, the normal moved to world space, R = −E + 2N(N·E), the cube map; through the texture-shader dot-product reflect cube map and through a fragment program.
//!
//! The pipeline's `TextureShader::ReflectCube` is the one-step form of NV_texture_shader's
//! DOT_PRODUCT_REFLECT_CUBE_MAP: it reflects the interpolated eye vector of its own unit about
//! the previous unit's texel as it stands, without the per-fragment 3×3 matrix of the three-unit
//! original. So the texture-shader path needs the normal map already in world space; on a surface
//! whose frame is constant (a plane) that move is exact and is done once, texel by texel
//! ([`world_space_normal_map`]), and the eye vector comes from EYE_LINEAR texgen (−P_eye) with the
//! texture matrix rotating it to world space ([`eye_vector_texgen`]). The fragment program
//! ([`ReflectiveBumpProgram`]) does the lecture's per-fragment move with the interpolated frame
//! and works on any surface.

use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3, Vec4};
use softgpu::sampler::{sample, LodSource, SampleRequest};
use softgpu::{
    FragmentOutput, FragmentProgram, FragmentStamp, SamplerState, ShadedVertex, TexCoordUnit, TexGen, Texture,
    TextureError, TextureShader, VaryingLayout, VertexAttributes, VertexProgram, STAMP_LANES,
};

use crate::environment_map::{reflect, shade_environment};

/// The dependent read of the cube unit: reflect its eye vector about unit `normal_unit`'s texel,
/// expanded from [0, 1] to [−1, 1].
pub fn reflect_cube_shader(normal_unit: u8) -> TextureShader {
    TextureShader::ReflectCube { previous: normal_unit, expand: true }
}

/// The eye vector in world space as texture coordinates: EYE_LINEAR planes giving −P_eye (the
/// vector from the surface to the eye), q = 1, and the texture matrix `world_from_eye`.
pub fn eye_vector_texgen(world_from_eye: Mat3) -> TexCoordUnit {
    TexCoordUnit {
        texgen: [
            Some(TexGen::EyeLinear([-1.0, 0.0, 0.0, 0.0])),
            Some(TexGen::EyeLinear([0.0, -1.0, 0.0, 0.0])),
            Some(TexGen::EyeLinear([0.0, 0.0, -1.0, 0.0])),
            Some(TexGen::EyeLinear([0.0, 0.0, 0.0, 1.0])),
        ],
        matrix: Mat4::from_mat3(world_from_eye),
    }
}

/// The tangent-space normal map `normal_map` (RGB = (n + 1)/2) moved to world space for the
/// constant frame (t, b, n): every level, texel by texel, n_world = t·nx + b·ny + n·nz, encoded
/// the same way. Levels are converted as they are (a rotation commutes with the box filter).
pub fn world_space_normal_map(normal_map: &Texture, t: Vec3, b: Vec3, n: Vec3) -> Result<Texture, TextureError> {
    let base = normal_map.level(0, 0);
    let mut out = Texture::new(normal_map.target(), normal_map.format(), base.width, base.height, 1)?;
    let frame = Mat3::from_cols(t, b, n);
    for level in 0..normal_map.levels().min(out.levels()) {
        if !normal_map.is_level_defined(level) {
            continue;
        }
        let l = normal_map.level(0, level);
        let texels: Vec<[f32; 4]> = l
            .texels
            .iter()
            .map(|c| {
                let tangent = Vec3::new(2.0 * c[0] - 1.0, 2.0 * c[1] - 1.0, 2.0 * c[2] - 1.0);
                let w = frame * tangent;
                [(w.x + 1.0) / 2.0, (w.y + 1.0) / 2.0, (w.z + 1.0) / 2.0, c[3]]
            })
            .collect();
        out.upload(0, level, &texels)?;
    }
    Ok(out)
}

/// Vertex stage of the program path: clip position, and in world space T (varyings 0..3),
/// B = w·(N × T) (3..6), N (6..9), the vector to the eye (9..12), then (s, t) (12..14). Reads
/// normals, texture set 0 (s, t) and set 1 (tangent xyz, handedness w).
#[derive(Clone, Debug)]
pub struct ReflectiveBumpVertexProgram {
    /// Object to world.
    pub world_from_object: Mat4,
    /// World to clip.
    pub clip_from_world: Mat4,
    /// The eye in world space.
    pub eye: Vec3,
}

/// Varyings written by [`ReflectiveBumpVertexProgram`].
pub const VARYINGS: usize = 14;

impl VertexProgram for ReflectiveBumpVertexProgram {
    fn layout(&self) -> VaryingLayout {
        VaryingLayout { count: VARYINGS, color_components: 0, back_colors: None, clip_distances: 0 }
    }

    fn shade(&self, attributes: &VertexAttributes, index: usize, out: &mut ShadedVertex) {
        let p = attributes.positions.get(index).copied().unwrap_or([0.0, 0.0, 0.0, 1.0]);
        let world = self.world_from_object * Vec4::from(p);
        out.clip = (self.clip_from_world * world).to_array();
        let normal_matrix = Mat3::from_mat4(self.world_from_object).inverse().transpose();
        let n = (normal_matrix * Vec3::from(attributes.normals.get(index))).normalize_or_zero();
        let st = attributes.texcoords.first().map(|a| a.get(index)).unwrap_or([0.0; 4]);
        let tangent = attributes.texcoords.get(1).map(|a| a.get(index)).unwrap_or([1.0, 0.0, 0.0, 1.0]);
        let t = (Mat3::from_mat4(self.world_from_object) * Vec3::new(tangent[0], tangent[1], tangent[2]))
            .normalize_or_zero();
        let t = (t - n * n.dot(t)).normalize_or_zero();
        let handedness = if tangent[3] < 0.0 { -1.0 } else { 1.0 };
        let b = handedness * n.cross(t);
        let w = if world.w != 0.0 { world.w } else { 1.0 };
        let e = self.eye - world.truncate() / w;
        let values = [t.x, t.y, t.z, b.x, b.y, b.z, n.x, n.y, n.z, e.x, e.y, e.z, st[0], st[1]];
        out.varyings[..VARYINGS].copy_from_slice(&values);
    }
}

/// The program path: fetch the tangent-space normal at (s, t), move it to world space with the
/// interpolated, renormalized frame, R = 2N(N·E) − E, and the cube at R.
#[derive(Debug)]
pub struct ReflectiveBumpProgram {
    /// Tangent-space normal map, RGB = (n + 1)/2.
    pub normal_map: Arc<Texture>,
    /// How it is sampled.
    pub normal_sampler: SamplerState,
    /// The world-space environment.
    pub cube: Arc<Texture>,
    /// How it is sampled.
    pub cube_sampler: SamplerState,
}

impl FragmentProgram for ReflectiveBumpProgram {
    fn varyings_read(&self) -> usize {
        VARYINGS
    }

    fn shade(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        let v = stamp.varyings;
        let mut st = [[0.0f32; STAMP_LANES]; 3];
        st[0] = v[12];
        st[1] = v[13];
        let request =
            SampleRequest { coords: &st, lanes: stamp.coverage, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
        let mut fetches = 0;
        let texel = sample(&self.normal_map, &self.normal_sampler, &request, &mut fetches);
        out.texel_fetches += fetches;
        let mut coords = [[0.0f32; STAMP_LANES]; 3];
        for lane in 0..STAMP_LANES {
            let at = |k: usize| Vec3::new(v[k][lane], v[k + 1][lane], v[k + 2][lane]);
            let (t, b, n) = (at(0).normalize_or_zero(), at(3).normalize_or_zero(), at(6).normalize_or_zero());
            let tangent_normal = Vec3::new(texel[0][lane], texel[1][lane], texel[2][lane]) * 2.0 - Vec3::ONE;
            let world_normal = t * tangent_normal.x + b * tangent_normal.y + n * tangent_normal.z;
            let r = reflect(world_normal, at(9));
            coords[0][lane] = r.x;
            coords[1][lane] = r.y;
            coords[2][lane] = r.z;
        }
        let dependent = shade_environment(&self.cube, &self.cube_sampler, &coords, stamp.coverage, [0.0; 4], 1.0, out);
        out.dependent_fetches += dependent;
    }
}
