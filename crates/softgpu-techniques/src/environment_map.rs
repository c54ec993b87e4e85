//! Environment mapping: cube and sphere maps, their texel density over directions, and reflection per vertex (REFLECTION_MAP texgen) and per fragment (a program computing R = 2N(N·E) − E).
//!
//! The lecture's argument for cube maps is "uniform resolution": every direction is seen by one
//! face at most 54.7° off its axis, so a texel's solid angle varies only by 3√3 (centre against
//! corner, `dω = du dv / (1 + u² + v²)^{3/2}` on a face [−1, 1]²). A sphere map is, pointwise, an
//! equal-area map (`dω = 4 dA` on the unit disk: the reflection angle θ = 2 asin ρ), but its
//! texels are stretched without bound near the rim, where the one direction behind the sphere
//! becomes the whole circle: [`sphere_map_density`] measures both.

use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3, Vec4};
use softgpu::sampler::{sample, LodSource, SampleRequest};
use softgpu::{
    FragmentOutput, FragmentProgram, FragmentStamp, MagFilter, MinFilter, SamplerState, ShadedVertex, TexCoordUnit,
    TexGen, Texture, TextureError, TextureFormat, TextureTarget, VaryingLayout, VertexAttributes, VertexProgram,
    WrapMode, STAMP_LANES,
};

/// The (forward, up) of GL's cube faces +X, −X, +Y, −Y, +Z, −Z as seen from the centre: a 90°
/// view along `forward` with `up` renders the face in its texture orientation.
pub const CUBE_FACE_VIEWS: [(Vec3, Vec3); 6] = [
    (Vec3::X, Vec3::NEG_Y),
    (Vec3::NEG_X, Vec3::NEG_Y),
    (Vec3::Y, Vec3::Z),
    (Vec3::NEG_Y, Vec3::NEG_Z),
    (Vec3::Z, Vec3::NEG_Y),
    (Vec3::NEG_Z, Vec3::NEG_Y),
];

/// Clamp-to-edge, seamless, linear (trilinear with `mipmaps`) sampling of an environment cube.
pub fn cube_sampler(mipmaps: bool) -> SamplerState {
    SamplerState {
        wrap_s: WrapMode::ClampToEdge,
        wrap_t: WrapMode::ClampToEdge,
        wrap_r: WrapMode::ClampToEdge,
        min_filter: if mipmaps { MinFilter::LinearMipmapLinear } else { MinFilter::Linear },
        mag_filter: MagFilter::Linear,
        seamless_cube: true,
        ..Default::default()
    }
}

/// Clamp-to-edge trilinear sampling of a sphere map.
pub fn sphere_map_sampler() -> SamplerState {
    SamplerState {
        wrap_s: WrapMode::ClampToEdge,
        wrap_t: WrapMode::ClampToEdge,
        min_filter: MinFilter::LinearMipmapLinear,
        mag_filter: MagFilter::Linear,
        ..Default::default()
    }
}

/// The rotation part of `eye_from_world`, inverted: world from eye directions.
pub fn world_from_eye_rotation(eye_from_world: Mat4) -> Mat3 {
    Mat3::from_mat4(eye_from_world).transpose()
}

/// Per-vertex reflection: REFLECTION_MAP on s, t and r (the eye-space reflection vector of each
/// vertex, interpolated), and the texture matrix `world_from_eye` so that the cube is indexed in
/// world space.
pub fn reflection_map_texgen(world_from_eye: Mat3) -> TexCoordUnit {
    let r = Some(TexGen::ReflectionMap);
    TexCoordUnit { texgen: [r, r, r, None], matrix: Mat4::from_mat3(world_from_eye) }
}

/// SPHERE_MAP on s and t (GL 2.11.4: m = 2√(rx² + ry² + (rz + 1)²), s = rx/m + ½, t = ry/m + ½).
pub fn sphere_map_texgen() -> TexCoordUnit {
    let s = Some(TexGen::SphereMap);
    TexCoordUnit { texgen: [s, s, None, None], matrix: Mat4::IDENTITY }
}

/// The unit direction through (s, t) ∈ [0, 1]² of cube face `face` (+X −X +Y −Y +Z −Z), Table
/// 3.19 of GL 2.1 inverted; the zero vector for faces outside 0..6.
pub fn cube_direction(face: usize, s: f32, t: f32) -> Vec3 {
    if face >= 6 {
        return Vec3::ZERO;
    }
    Vec3::from(softgpu::sampler::cube_direction(face, s, t)).normalize_or_zero()
}

/// The eye-space reflection direction a sphere map stores at (s, t): the mirror sphere's normal
/// there is n = (2s − 1, 2t − 1, √(1 − x² − y²)) and r = 2n(n·e) − e with e = (0, 0, 1), so
/// r = (2 nz nx, 2 nz ny, 2 nz² − 1). Outside the disk: `None`.
pub fn sphere_map_direction(s: f32, t: f32) -> Option<Vec3> {
    let (x, y) = (2.0 * s - 1.0, 2.0 * t - 1.0);
    let rho2 = x * x + y * y;
    if rho2 > 1.0 {
        return None;
    }
    let nz = (1.0 - rho2).sqrt();
    Some(Vec3::new(2.0 * nz * x, 2.0 * nz * y, 2.0 * nz * nz - 1.0))
}

/// A `size`² sphere map resampled from `cube` (bilinear, level 0) for a view whose rotation is
/// `world_from_eye`: texel (i, j) holds the cube in the world direction of
/// [`sphere_map_direction`] at its centre. Texels outside the disk take the direction straight
/// away from the viewer, the value the rim converges to. Mipmapped (box filter).
pub fn sphere_map_from_cube(cube: &Texture, size: u32, world_from_eye: Mat3) -> Result<Texture, TextureError> {
    let format = if cube.format() == TextureFormat::Rgba32F { TextureFormat::Rgba32F } else { TextureFormat::Rgba8 };
    let mut map = Texture::new(TextureTarget::D2, format, size, size, 1)?;
    let sampler = cube_sampler(false);
    let directions: Vec<Vec3> = (0..size * size)
        .map(|k| {
            let (i, j) = (k % size, k / size);
            let (s, t) = ((i as f32 + 0.5) / size as f32, (j as f32 + 0.5) / size as f32);
            world_from_eye * sphere_map_direction(s, t).unwrap_or(Vec3::NEG_Z)
        })
        .collect();
    let mut texels = Vec::with_capacity(directions.len());
    let zero_lod = [0.0f32; STAMP_LANES];
    for chunk in directions.chunks(STAMP_LANES) {
        let mut coords = [[0.0f32; STAMP_LANES]; 3];
        for (lane, d) in chunk.iter().enumerate() {
            coords[0][lane] = d.x;
            coords[1][lane] = d.y;
            coords[2][lane] = d.z;
        }
        let request =
            SampleRequest { coords: &coords, lanes: u16::MAX, lod: LodSource::Explicit(&zero_lod), unit_lod_bias: 0.0 };
        let mut fetches = 0;
        let rgba = sample(cube, &sampler, &request, &mut fetches);
        texels.extend((0..chunk.len()).map(|lane| [rgba[0][lane], rgba[1][lane], rgba[2][lane], 1.0]));
    }
    map.upload(0, 0, &texels)?;
    map.generate_mipmaps(false);
    Ok(map)
}

/// Texel density of a map over directions, measured over its texels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TexelDensity {
    /// Texels measured.
    pub texels: usize,
    /// Smallest solid angle of a texel (sr).
    pub min_solid_angle: f64,
    /// Largest solid angle of a texel (sr).
    pub max_solid_angle: f64,
    /// Sum of the texels' solid angles (4π for a map that covers the sphere once).
    pub total_solid_angle: f64,
    /// Smallest angular extent of a texel along its most compressed axis (radians).
    pub min_extent: f64,
    /// Largest angular extent of a texel along its most stretched axis (radians).
    pub max_extent: f64,
    /// Largest ratio of a texel's two principal angular extents (1: square on the sphere).
    pub max_anisotropy: f64,
}

impl TexelDensity {
    /// min / max solid angle per texel (1: uniform).
    pub fn solid_angle_ratio(&self) -> f64 {
        self.min_solid_angle / self.max_solid_angle
    }

    /// min / max angular extent over all texels and axes (1: uniform and isotropic).
    pub fn extent_ratio(&self) -> f64 {
        self.min_extent / self.max_extent
    }
}

/// Solid angle of the spherical triangle (a, b, c) (Van Oosterom and Strackee).
fn triangle_solid_angle(a: glam::DVec3, b: glam::DVec3, c: glam::DVec3) -> f64 {
    let numerator = a.dot(b.cross(c)).abs();
    let denominator = 1.0 + a.dot(b) + b.dot(c) + c.dot(a);
    2.0 * numerator.atan2(denominator)
}

/// Measures a map given as `direction(s, t)` over an `n`² grid of texels; `inside` selects the
/// texels counted. Solid angles integrate `sub`² spherical quads per texel; extents are the
/// singular values of the direction's Jacobian at the texel centre times the texel size.
fn measure(
    n: u32,
    faces: usize,
    sub: u32,
    direction: impl Fn(usize, f64, f64) -> Option<glam::DVec3>,
    inside: impl Fn(f64, f64, f64) -> bool,
) -> TexelDensity {
    let mut d = TexelDensity {
        texels: 0,
        min_solid_angle: f64::INFINITY,
        max_solid_angle: 0.0,
        total_solid_angle: 0.0,
        min_extent: f64::INFINITY,
        max_extent: 0.0,
        max_anisotropy: 1.0,
    };
    let size = 1.0 / n as f64;
    for face in 0..faces {
        for j in 0..n {
            for i in 0..n {
                let (s0, t0) = (i as f64 * size, j as f64 * size);
                if !inside(s0, t0, size) {
                    continue;
                }
                let mut omega = 0.0;
                let step = size / sub as f64;
                let mut ok = true;
                for b in 0..sub {
                    for a in 0..sub {
                        let (s, t) = (s0 + a as f64 * step, t0 + b as f64 * step);
                        let corners = [(s, t), (s + step, t), (s + step, t + step), (s, t + step)];
                        let p: Vec<Option<glam::DVec3>> = corners.iter().map(|&(s, t)| direction(face, s, t)).collect();
                        match (p[0], p[1], p[2], p[3]) {
                            (Some(p0), Some(p1), Some(p2), Some(p3)) => {
                                omega += triangle_solid_angle(p0, p1, p2) + triangle_solid_angle(p0, p2, p3);
                            }
                            _ => ok = false,
                        }
                    }
                }
                let (sc, tc) = (s0 + size / 2.0, t0 + size / 2.0);
                let h = size * 1e-3;
                let jac = (
                    direction(face, sc + h, tc),
                    direction(face, sc - h, tc),
                    direction(face, sc, tc + h),
                    direction(face, sc, tc - h),
                );
                let (Some(sp), Some(sm), Some(tp), Some(tm), true) = (jac.0, jac.1, jac.2, jac.3, ok) else {
                    continue;
                };
                let ds = (sp - sm) / (2.0 * h);
                let dt = (tp - tm) / (2.0 * h);
                let (g11, g12, g22) = (ds.dot(ds), ds.dot(dt), dt.dot(dt));
                let mean = (g11 + g22) / 2.0;
                let root = (((g11 - g22) / 2.0).powi(2) + g12 * g12).sqrt();
                let (big, small) = ((mean + root).sqrt() * size, (mean - root).max(0.0).sqrt() * size);
                d.texels += 1;
                d.min_solid_angle = d.min_solid_angle.min(omega);
                d.max_solid_angle = d.max_solid_angle.max(omega);
                d.total_solid_angle += omega;
                d.min_extent = d.min_extent.min(small);
                d.max_extent = d.max_extent.max(big);
                if small > 0.0 {
                    d.max_anisotropy = d.max_anisotropy.max(big / small);
                }
            }
        }
    }
    d
}

/// Texel density of a cube map of `n`² faces (all six faces).
pub fn cube_map_density(n: u32) -> TexelDensity {
    measure(n, 6, 2, |face, s, t| Some(cube_direction_f64(face, s, t)), |_, _, _| true)
}

/// [`cube_direction`] in f64.
fn cube_direction_f64(face: usize, s: f64, t: f64) -> glam::DVec3 {
    let (sc, tc) = (2.0 * s - 1.0, 2.0 * t - 1.0);
    let d = match face {
        0 => glam::DVec3::new(1.0, -tc, -sc),
        1 => glam::DVec3::new(-1.0, -tc, sc),
        2 => glam::DVec3::new(sc, 1.0, tc),
        3 => glam::DVec3::new(sc, -1.0, -tc),
        4 => glam::DVec3::new(sc, -tc, 1.0),
        _ => glam::DVec3::new(-sc, -tc, -1.0),
    };
    d.normalize()
}

/// Texel density of an `n`² sphere map, over the texels that lie wholly inside its disk.
pub fn sphere_map_density(n: u32) -> TexelDensity {
    let direction = |_: usize, s: f64, t: f64| {
        let (x, y) = (2.0 * s - 1.0, 2.0 * t - 1.0);
        let rho2 = x * x + y * y;
        (rho2 <= 1.0).then(|| {
            let nz = (1.0 - rho2).sqrt();
            glam::DVec3::new(2.0 * nz * x, 2.0 * nz * y, 2.0 * nz * nz - 1.0)
        })
    };
    let inside = |s: f64, t: f64, size: f64| {
        [(s, t), (s + size, t), (s, t + size), (s + size, t + size)]
            .iter()
            .all(|&(s, t)| (2.0 * s - 1.0).powi(2) + (2.0 * t - 1.0).powi(2) <= 1.0)
    };
    measure(n, 1, 4, direction, inside)
}

/// The exact solid angle of the cube-face texel [x0, x1] × [y0, y1] (face coordinates in
/// [−1, 1], face at distance 1): Σ ± atan2(xy, √(x² + y² + 1)) over its corners.
pub fn cube_texel_solid_angle(x0: f64, y0: f64, x1: f64, y1: f64) -> f64 {
    let a = |x: f64, y: f64| (x * y).atan2((x * x + y * y + 1.0).sqrt());
    a(x1, y1) - a(x0, y1) - a(x1, y0) + a(x0, y0)
}

/// The exact min/max solid-angle ratio of a cube map with `n`² faces: its corner texel against a
/// texel at the centre (n even: one touching the centre). Tends to 1/(3√3) ≈ 0.19245 as n grows.
pub fn cube_solid_angle_ratio_exact(n: u32) -> f64 {
    let h = 2.0 / n as f64;
    cube_texel_solid_angle(1.0 - h, 1.0 - h, 1.0, 1.0) / cube_texel_solid_angle(0.0, 0.0, h, h)
}

/// Vertex stage of per-fragment reflection: clip position, and in world space the normal
/// (varyings 0..3) and the vector to the eye (3..6).
#[derive(Clone, Debug)]
pub struct ReflectVertexProgram {
    /// Object to world.
    pub world_from_object: Mat4,
    /// World to clip.
    pub clip_from_world: Mat4,
    /// The eye in world space.
    pub eye: Vec3,
}

impl VertexProgram for ReflectVertexProgram {
    fn layout(&self) -> VaryingLayout {
        VaryingLayout { count: 6, color_components: 0, back_colors: None, clip_distances: 0 }
    }

    fn shade(&self, attributes: &VertexAttributes, index: usize, out: &mut ShadedVertex) {
        let p = attributes.positions.get(index).copied().unwrap_or([0.0, 0.0, 0.0, 1.0]);
        let world = self.world_from_object * Vec4::from(p);
        out.clip = (self.clip_from_world * world).to_array();
        let n = attributes.normals.get(index);
        let normal_matrix = Mat3::from_mat4(self.world_from_object).inverse().transpose();
        let n = (normal_matrix * Vec3::from(n)).normalize_or_zero();
        let w = if world.w != 0.0 { world.w } else { 1.0 };
        let e = self.eye - world.truncate() / w;
        out.varyings[..6].copy_from_slice(&[n.x, n.y, n.z, e.x, e.y, e.z]);
    }
}

/// Per-fragment reflection: R = 2N(N·E) − E from the interpolated, renormalized N and E, then
/// the cube at R (implicit LOD from R's quad differences), mixed with `base` by `reflectivity`.
#[derive(Debug)]
pub struct ReflectFragmentProgram {
    /// The world-space environment.
    pub cube: Arc<Texture>,
    /// How it is sampled.
    pub sampler: SamplerState,
    /// The colour under the reflection.
    pub base: [f32; 4],
    /// 1: a mirror.
    pub reflectivity: f32,
}

/// R = 2N(N·E) − E with N and E normalized first (the zero vector stays zero).
pub fn reflect(n: Vec3, e: Vec3) -> Vec3 {
    let (n, e) = (n.normalize_or_zero(), e.normalize_or_zero());
    2.0 * n * n.dot(e) - e
}

impl FragmentProgram for ReflectFragmentProgram {
    fn varyings_read(&self) -> usize {
        6
    }

    fn shade(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        let v = stamp.varyings;
        let mut coords = [[0.0f32; STAMP_LANES]; 3];
        for lane in 0..STAMP_LANES {
            let r =
                reflect(Vec3::new(v[0][lane], v[1][lane], v[2][lane]), Vec3::new(v[3][lane], v[4][lane], v[5][lane]));
            coords[0][lane] = r.x;
            coords[1][lane] = r.y;
            coords[2][lane] = r.z;
        }
        shade_environment(&self.cube, &self.sampler, &coords, stamp.coverage, self.base, self.reflectivity, out);
    }
}

/// Samples `cube` at `coords` and writes `reflectivity`·cube + (1 − reflectivity)·`base`.
pub(crate) fn shade_environment(
    cube: &Texture,
    sampler: &SamplerState,
    coords: &[[f32; STAMP_LANES]; 3],
    lanes: u16,
    base: [f32; 4],
    reflectivity: f32,
    out: &mut FragmentOutput,
) -> u64 {
    let request = SampleRequest { coords, lanes, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
    let mut fetches = 0;
    let env = sample(cube, sampler, &request, &mut fetches);
    for (c, channel) in env.iter().enumerate().take(3) {
        for (o, e) in out.color[c].iter_mut().zip(channel) {
            *o = reflectivity * e + (1.0 - reflectivity) * base[c];
        }
    }
    out.color[3] = [1.0; STAMP_LANES];
    out.texel_fetches += fetches;
    fetches
}
