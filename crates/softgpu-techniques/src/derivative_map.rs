//! Derivative maps (HILO pairs dh/du, dh/dv) and the per-fragment bump shading shared by the
//! bump representations: a tangent-frame vertex program and a fragment program that builds the
//! normal from a normal map, a derivative map, Toksvig-filtered normals or supersampled normals.
//!
//! The vertex program [`TangentVertex`] reads positions, normals, texture coordinates (unit 0:
//! (s, t)) and the parametric derivatives P_s and P_t (units 1 and 2, from
//! [`parametric_derivatives`]); it writes the fixed-function layout's unit-0 coordinates and, after
//! them, the tangent-space light and half vectors and the reciprocal lengths 1/|P_s|, 1/|P_t| (the
//! factors that turn texture-space slopes into object-space slopes, so the bump height stays the
//! height it is given under any object scale or parametrization).

use glam::{Mat3, Mat4, Vec3, Vec4};
use softgpu::sampler::{sample, LodSource, SampleRequest};
use softgpu::{
    Attribute, FragmentOutput, FragmentProgram, FragmentStamp, Lanes, SamplerState, ShadedVertex, Texture,
    TextureError, TextureFormat, VaryingLayout, VertexAttributes, VertexProgram, STAMP_LANES,
};

/// Varying of s (t follows; r = 0, q = 1): where fixed-function unit 0's coordinates go.
pub const UV: usize = softgpu::TEXCOORD_VARYINGS;
/// First of the three varyings of the tangent-space light vector (unnormalized).
pub const LIGHT: usize = UV + 4;
/// First of the three varyings of the tangent-space half vector (unnormalized).
pub const HALF: usize = LIGHT + 3;
/// 1/|P_s| and 1/|P_t| in world units per texture unit.
pub const SCALE: usize = HALF + 3;
/// Varyings [`TangentVertex`] writes.
pub const VARYINGS: usize = SCALE + 2;

/// Per-vertex parametric derivatives (P_s, P_t) of an indexed triangle list: each triangle's
/// solution of e1 = P_s Δs1 + P_t Δt1, e2 = P_s Δs2 + P_t Δt2, averaged over the triangles of a
/// vertex. Triangles with degenerate texture coordinates or bad indices are skipped.
pub fn parametric_derivatives(
    positions: &[[f32; 3]],
    texcoords: &[[f32; 2]],
    indices: &[u32],
) -> Vec<([f32; 3], [f32; 3])> {
    let n = positions.len();
    let mut sum = vec![(Vec3::ZERO, Vec3::ZERO, 0u32); n];
    for tri in indices.chunks_exact(3) {
        let [a, b, c] = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
        if a >= n || b >= n || c >= n || a >= texcoords.len() || b >= texcoords.len() || c >= texcoords.len() {
            continue;
        }
        let p0 = Vec3::from_array(positions[a]);
        let (e1, e2) = (Vec3::from_array(positions[b]) - p0, Vec3::from_array(positions[c]) - p0);
        let (ds1, dt1) = (texcoords[b][0] - texcoords[a][0], texcoords[b][1] - texcoords[a][1]);
        let (ds2, dt2) = (texcoords[c][0] - texcoords[a][0], texcoords[c][1] - texcoords[a][1]);
        let det = ds1 * dt2 - ds2 * dt1;
        if !det.is_finite() || det.abs() < 1e-12 {
            continue;
        }
        let ps = (e1 * dt2 - e2 * dt1) / det;
        let pt = (e2 * ds1 - e1 * ds2) / det;
        if !(ps.is_finite() && pt.is_finite()) {
            continue;
        }
        for v in [a, b, c] {
            sum[v].0 += ps;
            sum[v].1 += pt;
            sum[v].2 += 1;
        }
    }
    sum.into_iter()
        .map(|(ps, pt, k)| {
            let k = k.max(1) as f32;
            ((ps / k).to_array(), (pt / k).to_array())
        })
        .collect()
}

/// Vertex arrays for [`TangentVertex`]: positions (w = 1), normals, (s, t) in unit 0, P_s and P_t in
/// units 1 and 2.
pub fn tangent_attributes(
    positions: &[[f32; 3]],
    normals: &[[f32; 3]],
    texcoords: &[[f32; 2]],
    indices: &[u32],
) -> VertexAttributes {
    let derivatives = parametric_derivatives(positions, texcoords, indices);
    let mut attributes = VertexAttributes::from_positions(positions.iter().map(|p| [p[0], p[1], p[2], 1.0]).collect());
    attributes.normals = Attribute::PerVertex(normals.to_vec());
    attributes.texcoords = vec![
        Attribute::PerVertex(texcoords.iter().map(|t| [t[0], t[1], 0.0, 1.0]).collect()),
        Attribute::PerVertex(derivatives.iter().map(|(s, _)| [s[0], s[1], s[2], 0.0]).collect()),
        Attribute::PerVertex(derivatives.iter().map(|(_, t)| [t[0], t[1], t[2], 0.0]).collect()),
    ];
    attributes
}

/// The orthonormal tangent frame (T, B, N) of a vertex from its normal and parametric derivatives
/// (Gram–Schmidt; B = ±N × T on the side of P_t), with the lengths |P_s| and |P_t|.
pub fn tangent_frame(normal: Vec3, ps: Vec3, pt: Vec3) -> (Mat3, f32, f32) {
    let n = normal.normalize_or(Vec3::Z);
    let mut t = (ps - n * n.dot(ps)).normalize_or_zero();
    if t == Vec3::ZERO {
        t = n.any_orthonormal_vector();
    }
    let mut b = n.cross(t);
    if b.dot(pt) < 0.0 {
        b = -b;
    }
    (Mat3::from_cols(t, b, n), ps.length(), pt.length())
}

/// Bilinear REPEAT read of the red channel of `texture`'s level 0 at (s, t) (0 for an empty level).
pub fn height_at(texture: &Texture, s: f32, t: f32) -> f32 {
    let level = texture.level(0, 0);
    let (w, h) = (level.width as i64, level.height as i64);
    if w == 0 || h == 0 || !(s.is_finite() && t.is_finite()) {
        return 0.0;
    }
    let (x, y) = (s * w as f32 - 0.5, t * h as f32 - 0.5);
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let at = |i: i64, j: i64| level.texel(i.rem_euclid(w) as u32, j.rem_euclid(h) as u32, 0)[0];
    let (i, j) = (x0 as i64, y0 as i64);
    let bottom = at(i, j) * (1.0 - fx) + at(i + 1, j) * fx;
    let top = at(i, j + 1) * (1.0 - fx) + at(i + 1, j + 1) * fx;
    bottom * (1.0 - fy) + top * fy
}

/// Central-difference gradient (∂h/∂s, ∂h/∂t) of the red channel of level 0, per texel, with s and
/// t over [0, 1] (wrap-around), row-major.
pub fn height_gradients(height: &Texture) -> (u32, u32, Vec<[f32; 2]>) {
    let level = height.level(0, 0);
    let (w, h) = (level.width, level.height);
    let at = |i: i64, j: i64| level.texel(i.rem_euclid(w as i64) as u32, j.rem_euclid(h as i64) as u32, 0)[0];
    let mut out = Vec::with_capacity((w * h) as usize);
    for j in 0..h as i64 {
        for i in 0..w as i64 {
            let ds = (at(i + 1, j) - at(i - 1, j)) * 0.5 * w as f32;
            let dt = (at(i, j + 1) - at(i, j - 1)) * 0.5 * h as f32;
            out.push([ds, dt]);
        }
    }
    (w, h, out)
}

/// A derivative map: (dh/ds, dh/dt) / `range` in a signed 16-bit HILO pair, mipmapped by box
/// averaging (averaging slopes is exact linear filtering of the height's gradient).
#[derive(Clone, Debug)]
pub struct DerivativeMap {
    /// The `Rg16Snorm` texture.
    pub texture: Texture,
    /// The largest |dh/ds| or |dh/dt|: the stored values are slopes divided by it. The shading
    /// scale factor is k = range × the height of h = 1 (in texture widths, or in object units
    /// with the geometric correction).
    pub range: f32,
}

/// Builds the derivative map of a height field (its level 0's red channel).
pub fn derivative_map(height: &Texture) -> Result<DerivativeMap, TextureError> {
    let (w, h, gradients) = height_gradients(height);
    let range = gradients.iter().flatten().fold(0.0f32, |m, g| m.max(g.abs())).max(1e-6);
    let texels: Vec<[f32; 4]> = gradients.iter().map(|g| [g[0] / range, g[1] / range, 0.0, 1.0]).collect();
    let mut texture = Texture::from_rgba_2d(TextureFormat::Rg16Snorm, w, h, &texels)?;
    texture.generate_mipmaps(false);
    Ok(DerivativeMap { texture, range })
}

/// Where a light is: a direction toward it (w = 0) or a point (w = 1), in world coordinates.
pub type LightPosition = [f32; 4];

/// The tangent-frame vertex program: world transform, optional true displacement P' = P + h·N,
/// tangent-space light and half vectors per vertex.
#[derive(Clone, Debug)]
pub struct TangentVertex {
    /// World from object.
    pub world_from_object: Mat4,
    /// Clip from world (projection × view).
    pub clip_from_world: Mat4,
    /// The light, in world coordinates.
    pub light: LightPosition,
    /// The eye position, in world coordinates.
    pub eye: [f32; 3],
    /// True displacement: the height field and the object-space height of h = 1.
    pub displacement: Option<(Texture, f32)>,
}

impl VertexProgram for TangentVertex {
    fn layout(&self) -> VaryingLayout {
        VaryingLayout { count: VARYINGS, color_components: 8, back_colors: None, clip_distances: 0 }
    }

    fn shade(&self, attributes: &VertexAttributes, index: usize, out: &mut ShadedVertex) {
        let p = attributes.positions[index];
        let normal = Vec3::from_array(attributes.normals.get(index));
        let get = |unit: usize| attributes.texcoords.get(unit).map(|a| a.get(index)).unwrap_or([0.0, 0.0, 0.0, 1.0]);
        let (uv, ps, pt) = (get(0), get(1), get(2));
        let mut object = Vec3::new(p[0], p[1], p[2]);
        if let Some((height, scale)) = &self.displacement {
            object += normal.normalize_or_zero() * height_at(height, uv[0], uv[1]) * *scale;
        }
        let world = self.world_from_object * Vec4::new(object.x, object.y, object.z, 1.0);
        out.clip = (self.clip_from_world * world).to_array();
        let linear = Mat3::from_mat4(self.world_from_object);
        let normal_matrix = linear.inverse().transpose();
        let (frame, a, b) = tangent_frame(
            normal_matrix * normal,
            linear * Vec3::new(ps[0], ps[1], ps[2]),
            linear * Vec3::new(pt[0], pt[1], pt[2]),
        );
        let world = world.truncate();
        let light = Vec4::from_array(self.light);
        let l = (light.truncate() - world * light.w).normalize_or_zero();
        let v = (Vec3::from_array(self.eye) - world).normalize_or_zero();
        let hv = (l + v).normalize_or_zero();
        let to_tangent = frame.transpose();
        let (lt, ht) = (to_tangent * l, to_tangent * hv);
        out.varyings[0..4].copy_from_slice(&[1.0; 4]);
        out.varyings[UV..UV + 4].copy_from_slice(&[uv[0], uv[1], 0.0, 1.0]);
        out.varyings[LIGHT..LIGHT + 3].copy_from_slice(&lt.to_array());
        out.varyings[HALF..HALF + 3].copy_from_slice(&ht.to_array());
        let inv = |x: f32| if x > 1e-12 && x.is_finite() { 1.0 / x } else { 0.0 };
        out.varyings[SCALE] = inv(a);
        out.varyings[SCALE + 1] = inv(b);
    }
}

/// Where the fragment program's normal comes from.
#[derive(Clone, Debug)]
pub enum NormalSource {
    /// The geometric normal (0, 0, 1): no bumps.
    Flat,
    /// An RGB normal map, n = normalize(2c − 1).
    NormalMap {
        /// The map.
        texture: Texture,
        /// Its sampling.
        sampler: SamplerState,
    },
    /// A derivative map: n = normalize(−k·du·σs, −k·dv·σt, 1) with σ = 1/|P_s|, 1/|P_t| when
    /// `geometric`, else 1 (heights in texture widths).
    Derivative {
        /// The `Rg16Snorm` map.
        texture: Texture,
        /// Its sampling.
        sampler: SamplerState,
        /// k: the map's range × the height of h = 1.
        k: f32,
        /// Correct slopes by the parametrization's stretch (bump height in object units).
        geometric: bool,
    },
    /// Toksvig: RGB the unnormalized average normal, A its length |Na|; the exponent becomes
    /// s' = ft·s with ft = |Na| / (|Na| + s(1 − |Na|)).
    Toksvig {
        /// An `Rgba16F` or `Rgba32F` map (see [`crate::bump_filter::toksvig_map`]).
        texture: Texture,
        /// Its sampling.
        sampler: SamplerState,
    },
    /// Ground truth: shade n×n samples of the level-0 normal map spread over the pixel's
    /// footprint (n chosen per stamp from the footprint, at most `max_samples` per axis) and
    /// average the shading.
    Supersampled {
        /// The map (level 0 is read, LINEAR).
        texture: Texture,
        /// At most this many samples per axis.
        max_samples: u32,
    },
}

/// Which lighting terms the fragment program writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Terms {
    /// ambient + diffuse + specular.
    All,
    /// max(N·L, 0) × albedo only.
    Diffuse,
    /// The specular term only.
    Specular,
}

/// Per-fragment bump shading in tangent space: Blinn–Phong with the normal of [`NormalSource`].
#[derive(Clone, Debug)]
pub struct BumpProgram {
    /// The normal.
    pub normals: NormalSource,
    /// Diffuse reflectance (RGB).
    pub albedo: [f32; 3],
    /// Ambient light × reflectance (RGB).
    pub ambient: [f32; 3],
    /// Specular colour (RGB).
    pub specular: [f32; 3],
    /// Specular exponent s.
    pub shininess: f32,
    /// The terms written.
    pub terms: Terms,
}

fn normalize3(v: [f32; 3]) -> Vec3 {
    Vec3::from_array(v).normalize_or(Vec3::Z)
}

impl BumpProgram {
    /// (diffuse, specular) of one normal with the exponent `s`, light `l` and half vector `h`.
    fn light(&self, n: Vec3, l: Vec3, h: Vec3, s: f32) -> (f32, f32) {
        let diffuse = n.dot(l).max(0.0);
        let specular = if l.z > 0.0 && s > 0.0 { n.dot(h).max(0.0).powf(s) } else { 0.0 };
        (diffuse, specular)
    }

    /// Samples `texture` over the stamp at (s, t) with `sampler` and the given LOD.
    fn fetch(
        texture: &Texture,
        sampler: &SamplerState,
        coords: &[Lanes; 3],
        lanes: u16,
        lod: LodSource<'_>,
        out: &mut FragmentOutput,
    ) -> [Lanes; 4] {
        let request = SampleRequest { coords, lanes, lod, unit_lod_bias: 0.0 };
        let mut fetches = 0;
        let texel = sample(texture, sampler, &request, &mut fetches);
        out.texel_fetches += fetches;
        texel
    }
}

impl FragmentProgram for BumpProgram {
    fn varyings_read(&self) -> usize {
        VARYINGS
    }

    fn shade(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        let v = stamp.varyings;
        let coords = [v[UV], v[UV + 1], [0.0; STAMP_LANES]];
        let lane_vec = |base: usize, lane: usize| [v[base][lane], v[base + 1][lane], v[base + 2][lane]];
        // Per lane: (diffuse, specular).
        let mut shaded = [(0.0f32, 0.0f32); STAMP_LANES];
        let lanes = stamp.coverage;
        match &self.normals {
            NormalSource::Flat => {
                for (lane, s) in shaded.iter_mut().enumerate() {
                    *s = self.light(
                        Vec3::Z,
                        normalize3(lane_vec(LIGHT, lane)),
                        normalize3(lane_vec(HALF, lane)),
                        self.shininess,
                    );
                }
            }
            NormalSource::NormalMap { texture, sampler } => {
                let t = Self::fetch(texture, sampler, &coords, lanes, LodSource::Implicit, out);
                for (lane, s) in shaded.iter_mut().enumerate() {
                    let n = normalize3([t[0][lane] * 2.0 - 1.0, t[1][lane] * 2.0 - 1.0, t[2][lane] * 2.0 - 1.0]);
                    *s = self.light(
                        n,
                        normalize3(lane_vec(LIGHT, lane)),
                        normalize3(lane_vec(HALF, lane)),
                        self.shininess,
                    );
                }
            }
            NormalSource::Derivative { texture, sampler, k, geometric } => {
                let t = Self::fetch(texture, sampler, &coords, lanes, LodSource::Implicit, out);
                for (lane, s) in shaded.iter_mut().enumerate() {
                    let (ss, st) = if *geometric { (v[SCALE][lane], v[SCALE + 1][lane]) } else { (1.0, 1.0) };
                    let n = normalize3([-k * t[0][lane] * ss, -k * t[1][lane] * st, 1.0]);
                    *s = self.light(
                        n,
                        normalize3(lane_vec(LIGHT, lane)),
                        normalize3(lane_vec(HALF, lane)),
                        self.shininess,
                    );
                }
            }
            NormalSource::Toksvig { texture, sampler } => {
                let t = Self::fetch(texture, sampler, &coords, lanes, LodSource::Implicit, out);
                for (lane, s) in shaded.iter_mut().enumerate() {
                    let n = normalize3([t[0][lane], t[1][lane], t[2][lane]]);
                    let length = t[3][lane].clamp(1e-4, 1.0);
                    let ft = length / (length + self.shininess * (1.0 - length));
                    let exponent = ft * self.shininess;
                    let (d, spec) =
                        self.light(n, normalize3(lane_vec(LIGHT, lane)), normalize3(lane_vec(HALF, lane)), exponent);
                    // Keep the lobe's energy: Blinn–Phong integrates to about 1/(1 + s).
                    *s = (d, spec * (1.0 + exponent) / (1.0 + self.shininess));
                }
            }
            NormalSource::Supersampled { texture, max_samples } => {
                let level = texture.level(0, 0);
                let (w, h) = (level.width as f32, level.height as f32);
                let (dsx, dtx) = (FragmentStamp::ddx(&coords[0]), FragmentStamp::ddx(&coords[1]));
                let (dsy, dty) = (FragmentStamp::ddy(&coords[0]), FragmentStamp::ddy(&coords[1]));
                let mut footprint = 0.0f32;
                for lane in 0..STAMP_LANES {
                    let fx = (dsx[lane] * w).hypot(dtx[lane] * h);
                    let fy = (dsy[lane] * w).hypot(dty[lane] * h);
                    if fx.is_finite() && fy.is_finite() {
                        footprint = footprint.max(fx.max(fy));
                    }
                }
                let n = ((footprint * 2.0).ceil() as u32).clamp(1, (*max_samples).max(1));
                let sampler = SamplerState {
                    min_filter: softgpu::MinFilter::Linear,
                    mag_filter: softgpu::MagFilter::Linear,
                    ..Default::default()
                };
                let zero = [0.0; STAMP_LANES];
                let mut sum = [(0.0f32, 0.0f32); STAMP_LANES];
                for j in 0..n {
                    for i in 0..n {
                        let (a, b) = ((i as f32 + 0.5) / n as f32 - 0.5, (j as f32 + 0.5) / n as f32 - 0.5);
                        let sc: Lanes = std::array::from_fn(|l| coords[0][l] + a * dsx[l] + b * dsy[l]);
                        let tc: Lanes = std::array::from_fn(|l| coords[1][l] + a * dtx[l] + b * dty[l]);
                        let t = Self::fetch(texture, &sampler, &[sc, tc, zero], lanes, LodSource::Explicit(&zero), out);
                        for (lane, acc) in sum.iter_mut().enumerate() {
                            let nn =
                                normalize3([t[0][lane] * 2.0 - 1.0, t[1][lane] * 2.0 - 1.0, t[2][lane] * 2.0 - 1.0]);
                            let (d, s) = self.light(
                                nn,
                                normalize3(lane_vec(LIGHT, lane)),
                                normalize3(lane_vec(HALF, lane)),
                                self.shininess,
                            );
                            acc.0 += d;
                            acc.1 += s;
                        }
                    }
                }
                let count = (n * n) as f32;
                for (s, acc) in shaded.iter_mut().zip(sum) {
                    *s = (acc.0 / count, acc.1 / count);
                }
            }
        }
        for (lane, (d, s)) in shaded.into_iter().enumerate() {
            for c in 0..3 {
                out.color[c][lane] = match self.terms {
                    Terms::All => self.ambient[c] + d * self.albedo[c] + s * self.specular[c],
                    Terms::Diffuse => d * self.albedo[c],
                    Terms::Specular => s * self.specular[c],
                };
            }
            out.color[3][lane] = 1.0;
        }
    }
}
