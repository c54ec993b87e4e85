//! Normalizing interpolated vectors three ways, selectable: a normalization cube map (Voorhies and
//! Foran), one Newton–Raphson reciprocal-square-root step from x0 = 1, and exact; with error maps.

use std::sync::Arc;

use glam::Vec3;
use softgpu::sampler::{sample, LodSource, SampleRequest};
use softgpu::STAMP_LANES;
use softgpu::{
    Lanes, MagFilter, MinFilter, SamplerState, Texture, TextureError, TextureFormat, TextureTarget, WrapMode,
};

/// How a vector is normalized.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Normalization {
    /// Fetch n/|n| from a normalization cube map (texels 0.5·n + 0.5), expanded by 2c − 1.
    CubeMap,
    /// One Newton–Raphson step for 1/√(v·v) from x0 = 1: v' = v·(3 − v·v)/2.
    NewtonRaphson,
    /// v/|v| in f32.
    Exact,
}

impl Normalization {
    /// The scene-name suffix of each method (`cubemap`, `newton`, `exact`).
    pub fn name(self) -> &'static str {
        match self {
            Normalization::CubeMap => "cubemap",
            Normalization::NewtonRaphson => "newton",
            Normalization::Exact => "exact",
        }
    }
}

/// The direction of texel (i, j) of cube face `face` (+X, −X, +Y, −Y, +Z, −Z) at `size`, by the
/// face orientations of GL 2.1's Table 3.20 (s along sc, t along tc, through texel centres).
pub fn cube_texel_direction(face: u32, i: u32, j: u32, size: u32) -> Vec3 {
    let size = size.max(1) as f32;
    let sc = 2.0 * (i as f32 + 0.5) / size - 1.0;
    let tc = 2.0 * (j as f32 + 0.5) / size - 1.0;
    match face {
        0 => Vec3::new(1.0, -tc, -sc),
        1 => Vec3::new(-1.0, -tc, sc),
        2 => Vec3::new(sc, 1.0, tc),
        3 => Vec3::new(sc, -1.0, -tc),
        4 => Vec3::new(sc, -tc, 1.0),
        _ => Vec3::new(-sc, -tc, -1.0),
    }
}

/// A normalization cube map of `size`×`size` faces in `format` (RGBA8 as 2001 hardware; RGBA32F to
/// see the resolution error alone): every texel holds 0.5·n/|n| + 0.5 for its centre direction n.
/// Only level 0 is defined; sample it with [`cube_map_sampler`].
pub fn normalization_cube_map(size: u32, format: TextureFormat) -> Result<Texture, TextureError> {
    let mut texture = Texture::new(TextureTarget::Cube, format, size, size, 1)?;
    for face in 0..6 {
        let mut texels = Vec::with_capacity(size as usize * size as usize);
        for j in 0..size {
            for i in 0..size {
                let n = cube_texel_direction(face, i, j, size).normalize();
                texels.push([0.5 * n.x + 0.5, 0.5 * n.y + 0.5, 0.5 * n.z + 0.5, 1.0]);
            }
        }
        texture.upload_face(face, 0, &texels)?;
    }
    Ok(texture)
}

/// LINEAR, no mipmaps, clamped to the edges: how a normalization cube map is sampled.
pub fn cube_map_sampler() -> SamplerState {
    SamplerState {
        wrap_s: WrapMode::ClampToEdge,
        wrap_t: WrapMode::ClampToEdge,
        wrap_r: WrapMode::ClampToEdge,
        min_filter: MinFilter::Linear,
        mag_filter: MagFilter::Linear,
        ..Default::default()
    }
}

/// One Newton–Raphson step of the reciprocal square root from x0 = 1, applied to `v`:
/// x1 = x0·(3 − |v|²·x0²)/2, result v·x1. Exact for |v| = 1, with length error (|v| − 1)²(|v| + 2)/2
/// and no direction error.
pub fn newton_raphson(v: Vec3) -> Vec3 {
    let x0 = 1.0;
    let x1 = x0 * (3.0 - v.length_squared() * x0 * x0) * 0.5;
    v * x1
}

/// A normalizer for fragment programs: the method and, for [`Normalization::CubeMap`], the cube.
#[derive(Clone, Debug)]
pub struct Normalizer {
    /// The method.
    pub method: Normalization,
    /// The normalization cube map (used by [`Normalization::CubeMap`]).
    pub cube: Arc<Texture>,
    /// How the cube is sampled.
    pub sampler: SamplerState,
}

impl Normalizer {
    /// A normalizer with its own RGBA8 cube of `cube_size` (built even when the method does not
    /// use it, so switching methods keeps the same state).
    pub fn new(method: Normalization, cube_size: u32) -> Result<Normalizer, TextureError> {
        Ok(Normalizer {
            method,
            cube: Arc::new(normalization_cube_map(cube_size, TextureFormat::Rgba8)?),
            sampler: cube_map_sampler(),
        })
    }

    /// Normalizes the vectors `v` (x, y, z per lane) of a stamp in place; lanes outside `lanes`
    /// are computed too (helper lanes). Returns the texels read.
    #[allow(clippy::needless_range_loop)] // a lane indexes three parallel arrays
    pub fn normalize_lanes(&self, v: &mut [Lanes; 3], lanes: u16) -> u64 {
        match self.method {
            Normalization::Exact => {
                for l in 0..STAMP_LANES {
                    let n = Vec3::new(v[0][l], v[1][l], v[2][l]).normalize_or_zero();
                    (v[0][l], v[1][l], v[2][l]) = (n.x, n.y, n.z);
                }
                0
            }
            Normalization::NewtonRaphson => {
                for l in 0..STAMP_LANES {
                    let n = newton_raphson(Vec3::new(v[0][l], v[1][l], v[2][l]));
                    (v[0][l], v[1][l], v[2][l]) = (n.x, n.y, n.z);
                }
                0
            }
            Normalization::CubeMap => {
                let zero = [0.0; STAMP_LANES];
                let request = SampleRequest { coords: v, lanes, lod: LodSource::Explicit(&zero), unit_lod_bias: 0.0 };
                let mut fetches = 0;
                let texel = sample(&self.cube, &self.sampler, &request, &mut fetches);
                for c in 0..3 {
                    for l in 0..STAMP_LANES {
                        v[c][l] = 2.0 * texel[c][l] - 1.0;
                    }
                }
                fetches
            }
        }
    }

    /// Normalizes one vector (through the same sampling path as [`Self::normalize_lanes`]).
    pub fn normalize(&self, v: Vec3) -> Vec3 {
        let mut lanes = [[v.x; STAMP_LANES], [v.y; STAMP_LANES], [v.z; STAMP_LANES]];
        self.normalize_lanes(&mut lanes, 1);
        Vec3::new(lanes[0][0], lanes[1][0], lanes[2][0])
    }
}

/// Errors of a normalization against exact v/|v|.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NormalizationError {
    /// Largest angle between the result and v/|v|, degrees.
    pub max_angle_deg: f32,
    /// Mean angle, degrees.
    pub mean_angle_deg: f32,
    /// Largest | |result| − 1 |.
    pub max_length_error: f32,
    /// Mean | |result| − 1 |.
    pub mean_length_error: f32,
    /// Vectors measured.
    pub samples: usize,
}

/// `count` directions spread evenly over the sphere (a Fibonacci spiral).
pub fn sphere_directions(count: usize) -> Vec<Vec3> {
    let golden = std::f32::consts::PI * (3.0 - 5f32.sqrt());
    (0..count)
        .map(|k| {
            let z = 1.0 - 2.0 * (k as f32 + 0.5) / count as f32;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = golden * k as f32;
            Vec3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect()
}

/// Measures `normalizer` over every direction of `directions` scaled by every length of `lengths`.
pub fn measure(normalizer: &Normalizer, directions: &[Vec3], lengths: &[f32]) -> NormalizationError {
    let mut e = NormalizationError::default();
    let (mut sum_angle, mut sum_length) = (0.0f64, 0.0f64);
    for chunk_dir in directions {
        let d = chunk_dir.normalize_or_zero();
        for &len in lengths {
            let n = normalizer.normalize(d * len);
            let angle = crate::tangent_space::angle_between(n, d).to_degrees();
            let length = (n.length() - 1.0).abs();
            e.max_angle_deg = e.max_angle_deg.max(angle);
            e.max_length_error = e.max_length_error.max(length);
            sum_angle += angle as f64;
            sum_length += length as f64;
            e.samples += 1;
        }
    }
    if e.samples > 0 {
        e.mean_angle_deg = (sum_angle / e.samples as f64) as f32;
        e.mean_length_error = (sum_length / e.samples as f64) as f32;
    }
    e
}

/// An error map of one cube face: for each of `size`×`size` directions through face `face`
/// (scaled to `length`), the angle error in degrees and the length error, row 0 first.
pub fn error_map(normalizer: &Normalizer, face: u32, size: u32, length: f32) -> Vec<(f32, f32)> {
    let mut out = Vec::with_capacity(size as usize * size as usize);
    for j in 0..size {
        for i in 0..size {
            let d = cube_texel_direction(face, i, j, size).normalize();
            let n = normalizer.normalize(d * length);
            out.push((crate::tangent_space::angle_between(n, d).to_degrees(), (n.length() - 1.0).abs()));
        }
    }
    out
}
