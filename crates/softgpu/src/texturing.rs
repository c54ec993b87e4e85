//! The fixed-function fragment stage with texturing (3.8, 3.9): each enabled texture unit samples
//! its texture at its projected coordinates and applies its environment to the previous unit's
//! result, in unit order; then the colour sum adds the secondary colour (3.9) and fog blends in
//! the fog colour (3.10, [`crate::fog`]).
//!
//! The stage reads the varyings [`crate::FixedFunction`] writes (see [`crate::VaryingLayout`]):
//! the primary colour at 0..4, the secondary colour at [`SECONDARY_COLOR_VARYINGS`]..+4, unit i's
//! coordinates at [`TEXCOORD_VARYINGS`] + 4·i and the fog inputs at [`fog_varyings`]`(units)`,
//! where `units` is `units.len()` of the stage: a vertex stage feeding fog must write as many
//! units as the fragment stage has (disabled units included).

use crate::fog::{apply_fog, fog_factor, FogCoordinate, FogState};
use crate::fragment::{Lanes, STAMP_LANES};
use crate::sampler::{is_complete, sample, LodSource, SampleRequest, SamplerState};
use crate::texenv::{apply, EnvInputs, StampColor, TexEnv};
use crate::texture::{BaseFormat, Texture};

/// Texture units of the fixed-function pipeline (GL_MAX_TEXTURE_UNITS is at least 8).
pub const MAX_TEXTURE_UNITS: usize = 8;
/// The varying where unit 0's (s, t, r, q) starts; unit i's follows at 4·i. Varyings 0..4 are the
/// primary colour, 4..8 the secondary colour.
pub const TEXCOORD_VARYINGS: usize = 8;
/// The varying where the secondary colour (RGBA; the alpha is unused) starts.
pub const SECONDARY_COLOR_VARYINGS: usize = 4;
/// Varyings of the fog inputs: the eye z (the FRAGMENT_DEPTH source takes its absolute value),
/// then the fog coordinate attribute (the FOG_COORD source).
pub const FOG_VARYINGS: usize = 2;

/// The first fog input varying when `units` texture units precede it.
pub const fn fog_varyings(units: usize) -> usize {
    TEXCOORD_VARYINGS + 4 * units
}

/// One enabled texture unit: a texture, how it is sampled, and its environment.
#[derive(Clone, Copy, Debug)]
pub struct TextureUnit<'a> {
    /// The bound texture (of its target; GL enables the highest-priority target per unit).
    pub texture: &'a Texture,
    /// The texture object's sampling state.
    pub sampler: SamplerState,
    /// TEXTURE_ENV state.
    pub env: TexEnv,
    /// Where the unit's coordinates come from: its own, or computed from an earlier unit's texel
    /// (dependent texturing).
    pub shader: TextureShader,
}

/// How a unit forms its texture coordinates (NV_texture_shader, ATI_envmap_bumpmap). Dependent
/// coordinates are computed per lane, so the LOD comes from the quad differences of the
/// computed coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum TextureShader {
    /// The unit's interpolated (s/q, t/q, r/q) (cube maps: (s, t, r)).
    #[default]
    Standard,
    /// OFFSET_TEXTURE_2D: s' = s + a1·ds + a3·dt, t' = t + a2·ds + a4·dt, with (ds, dt) the red and
    /// green of unit `previous`'s texel (a signed texture such as RG16_SNORM holds them directly).
    Offset2D {
        /// The unit whose texel gives (ds, dt).
        previous: u8,
        /// (a1, a2, a3, a4): OFFSET_TEXTURE_MATRIX / BUMP_ROT_MATRIX, column-major 2×2.
        matrix: [f32; 4],
    },
    /// DOT_PRODUCT_REFLECT_CUBE_MAP in one step: the normal n is unit `previous`'s texel RGB
    /// (expanded from [0, 1] by 2c − 1 when `expand`), the eye vector e is this unit's (s, t, r), and
    /// the cube map is sampled at R = 2·n·(n·e)/(n·n) − e.
    ReflectCube {
        /// The unit whose texel is the normal.
        previous: u8,
        /// Expand unsigned texels to [−1, 1].
        expand: bool,
    },
    /// Normal-index lookup: unit `previous`'s red channel (an INDEX16 texel) selects texel `index`
    /// of this unit's 1D or 2D table texture (row-major), fetched NEAREST.
    IndexLookup {
        /// The unit whose texel is the index.
        previous: u8,
    },
}

/// Arithmetic of the environment chain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum EnvPrecision {
    /// f32 throughout.
    #[default]
    Float,
    /// Each unit's result is rounded to 8-bit unsigned, as 2001 hardware did (banding visible).
    Unorm8,
}

/// The fixed-function fragment stage: the units in order (`None`: disabled), then colour sum and
/// fog. With no units it is GL's untextured fragment stage (colour sum and fog only).
#[derive(Clone, Debug, Default)]
pub struct TextureStages<'a> {
    /// Units 0.., at most [`MAX_TEXTURE_UNITS`].
    pub units: Vec<Option<TextureUnit<'a>>>,
    /// Combiner arithmetic.
    pub precision: EnvPrecision,
    /// GL_REGISTER_COMBINERS_NV: when set, the register combiners replace the texture
    /// environments (which are then ignored), the colour sum and fog, and combine the units'
    /// texels with the primary and secondary colours and the fog colour and factor.
    pub register_combiners: Option<RegisterCombiners>,
    /// GL_COLOR_SUM (3.9): the secondary RGB is added to the textured colour, clamped to [0, 1].
    /// GL applies the colour sum whenever fixed-function lighting is on, whatever COLOR_SUM says:
    /// set this for lit draws whose secondary colour may be non-zero (separate specular).
    pub color_sum: bool,
    /// GL_FOG (3.10), if enabled.
    pub fog: Option<FogState>,
}

/// Register combiners enabled on a texture stage, with their arithmetic.
#[derive(Clone, Debug, PartialEq)]
pub struct RegisterCombiners {
    /// The combiner state (validated by [`crate::register_combiners::validate`] when drawn).
    pub state: crate::register_combiners::RegisterCombinerState,
    /// f32, or the 9-bit signed arithmetic of 2001 hardware.
    pub precision: crate::register_combiners::CombinerPrecision,
}

impl TextureStages<'_> {
    /// Varyings the stage reads: the primary colour, the coordinates of every unit, the
    /// secondary colour when the colour sum or the register combiners read it, and the fog inputs
    /// of the fog source.
    pub fn varyings_read(&self) -> usize {
        let mut n = if self.units.is_empty() { 4 } else { TEXCOORD_VARYINGS + 4 * self.units.len() };
        if self.color_sum || self.register_combiners.is_some() {
            n = n.max(SECONDARY_COLOR_VARYINGS + 4);
        }
        if let Some(fog) = &self.fog {
            let read = match fog.coordinate {
                FogCoordinate::FragmentDepth => 1,
                FogCoordinate::Attribute => 2,
            };
            n = n.max(fog_varyings(self.units.len()) + read);
        }
        n
    }

    /// The varyings the stage's result depends on, bit k for varying k (within
    /// [`Self::varyings_read`]): the coordinates of the enabled units, the secondary colour for the
    /// colour sum or the register combiners, the fog input of the fog source, and the primary colour
    /// unless a unit replaces every channel of it before anything reads it (REPLACE of an RGBA,
    /// LUMINANCE_ALPHA or INTENSITY texture). The back end interpolates only these.
    pub fn varyings_used(&self) -> u64 {
        let colour = |first: usize| 0xfu64 << first;
        let mut used = 0u64;
        for (i, unit) in self.units.iter().enumerate().take(MAX_TEXTURE_UNITS) {
            if unit.is_some() {
                used |= colour(TEXCOORD_VARYINGS + 4 * i);
            }
        }
        if self.color_sum || self.register_combiners.is_some() {
            used |= colour(SECONDARY_COLOR_VARYINGS);
        }
        if let Some(fog) = &self.fog {
            used |= 1
                << match fog.coordinate {
                    FogCoordinate::FragmentDepth => fog_varyings(self.units.len()),
                    FogCoordinate::Attribute => fog_varyings(self.units.len()) + 1,
                };
        }
        if self.reads_primary() {
            used |= colour(0);
        }
        used
    }

    /// False only when the result provably ignores the primary colour: the register combiners
    /// are off, no combine source is PRIMARY_COLOR, and some unit replaces all of PREVIOUS with its
    /// texel (a complete texture, standard coordinates, REPLACE of a base format with colour and
    /// alpha).
    fn reads_primary(&self) -> bool {
        if self.register_combiners.is_some() {
            return true;
        }
        let units = || self.units.iter().take(MAX_TEXTURE_UNITS).flatten();
        let reads_primary_source = |unit: &TextureUnit<'_>| match unit.env.mode {
            crate::texenv::TexEnvMode::Combine(combine) => combine
                .rgb_sources
                .iter()
                .chain(&combine.alpha_sources)
                .any(|s| *s == crate::texenv::CombineSource::PrimaryColor),
            _ => false,
        };
        if units().any(reads_primary_source) {
            return true;
        }
        for unit in units() {
            let replaces_all = unit.env.mode == crate::texenv::TexEnvMode::Replace
                && unit.shader == TextureShader::Standard
                && is_complete(unit.texture, &unit.sampler)
                && matches!(
                    effective_base(unit),
                    BaseFormat::Rgba | BaseFormat::LuminanceAlpha | BaseFormat::Intensity
                );
            if replaces_all {
                return false;
            }
        }
        true
    }

    /// The fog coordinate c of each lane, for `fog`.
    fn fog_coordinates(&self, fog: &FogState, varyings: &[Lanes]) -> Lanes {
        let base = fog_varyings(self.units.len());
        match fog.coordinate {
            FogCoordinate::FragmentDepth => varyings[base].map(f32::abs),
            FogCoordinate::Attribute => varyings[base + 1],
        }
    }
}

/// Runs the stage over a stamp: `varyings` as interpolated, `lanes` the covered lanes. Returns
/// the fragment colour and adds each unit's texel reads to `fetches[unit]` (and those of units
/// with dependent coordinates to `dependent_fetches`).
pub fn shade(
    stages: &TextureStages<'_>,
    varyings: &[Lanes],
    lanes: u16,
    fetches: &mut [u64],
    dependent_fetches: &mut u64,
) -> StampColor {
    let primary: StampColor = [varyings[0], varyings[1], varyings[2], varyings[3]];
    let mut texels: [Option<StampColor>; MAX_TEXTURE_UNITS] = [None; MAX_TEXTURE_UNITS];
    let mut bases = [BaseFormat::Rgba; MAX_TEXTURE_UNITS];
    for (i, unit) in stages.units.iter().enumerate().take(MAX_TEXTURE_UNITS) {
        let Some(unit) = unit else { continue };
        if !is_complete(unit.texture, &unit.sampler) {
            continue;
        }
        let v = TEXCOORD_VARYINGS + 4 * i;
        let mut coords = [[0.0f32; STAMP_LANES]; 3];
        for lane in 0..STAMP_LANES {
            let q = varyings[v + 3][lane];
            let inv_q = if q != 0.0 { 1.0 / q } else { 0.0 };
            for k in 0..3 {
                coords[k][lane] = varyings[v + k][lane] * inv_q;
            }
        }
        if unit.texture.target() == crate::texture::TextureTarget::Cube {
            // Cube maps ignore q (3.8.6): the direction is (s, t, r) as interpolated.
            coords.copy_from_slice(&varyings[v..v + 3]);
        }
        let dependent = unit.shader != TextureShader::Standard;
        let mut n = 0;
        let texel = match unit.shader {
            TextureShader::Standard => {
                let request = SampleRequest {
                    coords: &coords,
                    lanes,
                    lod: LodSource::Implicit,
                    unit_lod_bias: unit.env.lod_bias,
                };
                Some(sample(unit.texture, &unit.sampler, &request, &mut n))
            }
            TextureShader::Offset2D { previous, matrix } => texels.get(previous as usize).copied().flatten().map(|p| {
                let [a1, a2, a3, a4] = matrix;
                for lane in 0..STAMP_LANES {
                    let (ds, dt) = (p[0][lane], p[1][lane]);
                    coords[0][lane] += a1 * ds + a3 * dt;
                    coords[1][lane] += a2 * ds + a4 * dt;
                }
                let request = SampleRequest {
                    coords: &coords,
                    lanes,
                    lod: LodSource::Implicit,
                    unit_lod_bias: unit.env.lod_bias,
                };
                sample(unit.texture, &unit.sampler, &request, &mut n)
            }),
            TextureShader::ReflectCube { previous, expand } => {
                texels.get(previous as usize).copied().flatten().map(|p| {
                    let mut r = [[0.0f32; STAMP_LANES]; 3];
                    for lane in 0..STAMP_LANES {
                        let nrm =
                            std::array::from_fn::<f32, 3, _>(
                                |c| if expand { 2.0 * p[c][lane] - 1.0 } else { p[c][lane] },
                            );
                        let e = [varyings[v][lane], varyings[v + 1][lane], varyings[v + 2][lane]];
                        let ne = nrm[0] * e[0] + nrm[1] * e[1] + nrm[2] * e[2];
                        let nn = nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2];
                        let k = if nn > 0.0 { 2.0 * ne / nn } else { 0.0 };
                        for c in 0..3 {
                            r[c][lane] = k * nrm[c] - e[c];
                        }
                    }
                    let request =
                        SampleRequest { coords: &r, lanes, lod: LodSource::Implicit, unit_lod_bias: unit.env.lod_bias };
                    sample(unit.texture, &unit.sampler, &request, &mut n)
                })
            }
            TextureShader::IndexLookup { previous } => texels.get(previous as usize).copied().flatten().map(|p| {
                let table = unit.texture.level(0, 0);
                let count = (table.width * table.height).max(1) as usize;
                let mut out = [[0.0f32; STAMP_LANES]; 4];
                for lane in 0..STAMP_LANES {
                    let index = (p[0][lane].max(0.0) as usize).min(count - 1);
                    let t = table.texel(index as u32 % table.width, index as u32 / table.width, 0);
                    for c in 0..4 {
                        out[c][lane] = t[c];
                    }
                }
                n += lanes.count_ones() as u64;
                out
            }),
        };
        texels[i] = texel;
        if let Some(f) = fetches.get_mut(i) {
            *f += n;
        }
        if dependent {
            *dependent_fetches += n;
        }
        bases[i] = effective_base(unit);
    }
    if let Some(rc) = &stages.register_combiners {
        let zero = [[0.0f32; STAMP_LANES]; 4];
        let textures: Vec<StampColor> = texels.iter().map(|t| t.unwrap_or(zero)).collect();
        let secondary = secondary_color(varyings);
        let Some(fog) = &stages.fog else {
            // The FOG register: the fog colour (GL's initial (0, 0, 0) when fog is off) with
            // alpha 1 (NV_register_combiners, "the alpha component ... is one").
            let inputs = crate::register_combiners::CombinerInputs {
                primary: &primary,
                secondary: &secondary,
                fog: [0.0, 0.0, 0.0, 1.0],
                textures: &textures,
            };
            return crate::register_combiners::evaluate(&rc.state, &inputs, rc.precision);
        };
        // With fog, the FOG register's alpha is each fragment's fog factor, while the combiners
        // take one fog value per stamp: evaluate per lane (this state is rare).
        let c = stages.fog_coordinates(fog, varyings);
        let mut out = zero;
        for lane in 0..STAMP_LANES {
            if lanes & (1 << lane) == 0 {
                continue;
            }
            let [r, g, b, _] = fog.color;
            let inputs = crate::register_combiners::CombinerInputs {
                primary: &primary,
                secondary: &secondary,
                fog: [r, g, b, fog_factor(fog.mode, c[lane])],
                textures: &textures,
            };
            let result = crate::register_combiners::evaluate(&rc.state, &inputs, rc.precision);
            for (o, r) in out.iter_mut().zip(&result) {
                o[lane] = r[lane];
            }
        }
        return out;
    }
    let mut previous = primary;
    for (i, unit) in stages.units.iter().enumerate().take(MAX_TEXTURE_UNITS) {
        let Some(unit) = unit else { continue };
        let inputs = EnvInputs {
            texture: texels[i].as_ref().map(|t| (t, bases[i])),
            previous: &previous,
            primary: &primary,
            units: &texels[..stages.units.len().min(MAX_TEXTURE_UNITS)],
        };
        let mut result = apply(&unit.env, &inputs);
        if stages.precision == EnvPrecision::Unorm8 {
            for channel in &mut result {
                for v in channel.iter_mut() {
                    *v = crate::color::unorm8_from_f32(*v) as f32 / 255.0;
                }
            }
        }
        previous = result;
    }
    if stages.color_sum {
        // 3.9: RGB summed and clamped to [0, 1]; alpha from the primary.
        let secondary = secondary_color(varyings);
        for (channel, s) in previous.iter_mut().zip(&secondary).take(3) {
            for (c, s) in channel.iter_mut().zip(s) {
                let sum = *c + s;
                // Written out rather than `clamp`, which keeps NaN.
                *c = if sum > 0.0 { sum.min(1.0) } else { 0.0 };
            }
        }
    }
    if let Some(fog) = &stages.fog {
        let c = stages.fog_coordinates(fog, varyings);
        apply_fog(fog, &c, &mut previous);
    }
    previous
}

/// The texture stage of the commonest draws, chosen once per draw: one unit with standard 2D (or
/// 1D, 3D) coordinates, a complete texture and a REPLACE or MODULATE environment, no colour sum, no
/// fog, f32 arithmetic, no register combiners. It repeats [`shade`]'s arithmetic for that case
/// operation for operation (the same bits), inlined into the back end's instruction-set builds and
/// writing the colour in place.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SingleUnitKernel<'a> {
    unit: TextureUnit<'a>,
    /// The unit's environment is MODULATE (else REPLACE).
    modulate: bool,
    base: BaseFormat,
    /// REPLACE of a texture that filters in fixed point, with colour channels (any base format
    /// but ALPHA): [`Self::shade_words`] gives the colour as packed RGBA8 words.
    packed_replace: bool,
    /// For `packed_replace` kernels, the draw's lookups through the mipmap-free LINEAR kernel
    /// when it covers them (its stamps go straight to it, set-up and dispatch done once per draw).
    bilinear: Option<crate::sampler_bilinear::BilinearPlan<'a>>,
}

impl<'a> SingleUnitKernel<'a> {
    /// The kernel for `stages`, when it covers them.
    pub fn select(stages: &TextureStages<'a>) -> Option<Self> {
        let plain = stages.register_combiners.is_none()
            && stages.fog.is_none()
            && !stages.color_sum
            && stages.precision == EnvPrecision::Float;
        let [Some(unit)] = stages.units.as_slice() else {
            return None;
        };
        let modulate = match unit.env.mode {
            crate::texenv::TexEnvMode::Replace => false,
            crate::texenv::TexEnvMode::Modulate => true,
            _ => return None,
        };
        let covered = plain
            && unit.shader == TextureShader::Standard
            && unit.texture.target() != crate::texture::TextureTarget::Cube
            && is_complete(unit.texture, &unit.sampler);
        let base = effective_base(unit);
        let packed_replace =
            !modulate && base != BaseFormat::Alpha && crate::sampler_fixed::applies(unit.texture, &unit.sampler);
        let bilinear =
            if packed_replace { crate::sampler_bilinear::BilinearPlan::new(unit.texture, &unit.sampler) } else { None };
        covered.then_some(SingleUnitKernel { unit: *unit, modulate, base, packed_replace, bilinear })
    }

    /// Whether [`Self::shade_words`] may give the colour.
    #[inline(always)]
    pub fn packed_replace(&self) -> bool {
        self.packed_replace
    }

    /// [`Self::shade`] of a `packed_replace` kernel as packed RGBA8 words, byte k of a channel for
    /// the colour k / 255 that [`Self::shade`] gives, and the primary alpha converted by
    /// [`crate::color::unorm8_bits`] where the base format keeps it (the unorm8 a colour target
    /// stores of either, bit for bit: `unorm8_bits(k / 255) = k`). None (nothing counted) where the
    /// sampler's packed kernel does not cover the stamp; [`Self::shade`] then gives the colour.
    #[inline(always)]
    pub fn shade_words(&self, varyings: &[Lanes], lanes: u16, fetches: &mut u64) -> Option<[u32; STAMP_LANES]> {
        debug_assert!(self.packed_replace);
        let coords = projected_coords(varyings);
        let request =
            SampleRequest { coords: &coords, lanes, lod: LodSource::Implicit, unit_lod_bias: self.unit.env.lod_bias };
        // The same lookup `sample_words` would make through the same kernel, without its per-stamp
        // set-up; stamps the kernel refuses take `sample_words`.
        let direct = self.bilinear.as_ref().and_then(|plan| plan.sample(&coords[0], &coords[1], lanes));
        let mut words = match direct {
            Some((words, count)) => {
                *fetches += count;
                words
            }
            None => crate::sampler::sample_words(self.unit.texture, &self.unit.sampler, &request, fetches)?,
        };
        if matches!(self.base, BaseFormat::Luminance | BaseFormat::Rgb) {
            let alpha = &varyings[3];
            for lane in 0..STAMP_LANES {
                words[lane] = (words[lane] & 0x00ff_ffff) | crate::color::unorm8_bits(alpha[lane]) << 24;
            }
        }
        Some(words)
    }

    /// [`shade`] of the stages this kernel was selected for, into `out`; adds the unit's texel
    /// reads to `fetches[0]`.
    #[inline(always)]
    pub fn shade(&self, varyings: &[Lanes], lanes: u16, fetches: &mut u64, out: &mut StampColor) {
        let coords = projected_coords(varyings);
        let request =
            SampleRequest { coords: &coords, lanes, lod: LodSource::Implicit, unit_lod_bias: self.unit.env.lod_bias };
        let texel = sample(self.unit.texture, &self.unit.sampler, &request, fetches);
        let p = &varyings[..4];
        // Table 3.22 (REPLACE) and 3.23 (MODULATE), as texenv::apply.
        let alpha_only = self.base == BaseFormat::Alpha;
        let keeps_alpha = matches!(self.base, BaseFormat::Luminance | BaseFormat::Rgb);
        for ch in 0..3 {
            out[ch] = match (self.modulate, alpha_only) {
                (_, true) => p[ch],
                (false, false) => texel[ch],
                (true, false) => {
                    let mut c = [0.0f32; STAMP_LANES];
                    for lane in 0..STAMP_LANES {
                        c[lane] = p[ch][lane] * texel[ch][lane];
                    }
                    c
                }
            };
        }
        out[3] = match (self.modulate, keeps_alpha) {
            (_, true) => p[3],
            (false, false) => texel[3],
            (true, false) => {
                let mut a = [0.0f32; STAMP_LANES];
                for lane in 0..STAMP_LANES {
                    a[lane] = p[3][lane] * texel[3][lane];
                }
                a
            }
        };
    }
}

/// Unit 0's (s/q, t/q, r/q), as [`shade`] divides.
#[inline(always)]
fn projected_coords(varyings: &[Lanes]) -> [Lanes; 3] {
    unit_projected_coords(&varyings[TEXCOORD_VARYINGS..TEXCOORD_VARYINGS + 4])
}

/// (s/q, t/q, r/q) of a unit's coordinates `v` = (s, t, r, q), as [`shade`] divides.
#[inline(always)]
pub(crate) fn unit_projected_coords(v: &[Lanes]) -> [Lanes; 3] {
    let (s, t, r, q) = (&v[0], &v[1], &v[2], &v[3]);
    let mut coords = [[0.0f32; STAMP_LANES]; 3];
    for lane in 0..STAMP_LANES {
        let inv_q = if q[lane] != 0.0 { 1.0 / q[lane] } else { 0.0 };
        coords[0][lane] = s[lane] * inv_q;
        coords[1][lane] = t[lane] * inv_q;
        coords[2][lane] = r[lane] * inv_q;
    }
    coords
}

/// The base format a unit's environment sees: a depth texture's by its depth texture mode.
fn effective_base(unit: &TextureUnit<'_>) -> BaseFormat {
    match unit.texture.format().base() {
        BaseFormat::Depth => match unit.sampler.depth_mode {
            crate::sampler::DepthTextureMode::Luminance => BaseFormat::Luminance,
            crate::sampler::DepthTextureMode::Intensity => BaseFormat::Intensity,
            crate::sampler::DepthTextureMode::Alpha => BaseFormat::Alpha,
        },
        b => b,
    }
}

/// The interpolated secondary colour.
fn secondary_color(varyings: &[Lanes]) -> StampColor {
    std::array::from_fn(|k| varyings[SECONDARY_COLOR_VARYINGS + k])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fog::FogMode;
    use crate::texenv::{CombineSource, TexEnvMode};

    /// Varyings with the given primary, secondary colour and fog inputs in every lane.
    fn varyings(stages: &TextureStages<'_>, primary: [f32; 4], secondary: [f32; 4], fog: [f32; 2]) -> Vec<Lanes> {
        let mut v = vec![[0.0; STAMP_LANES]; stages.varyings_read()];
        for k in 0..4 {
            v[k] = [primary[k]; STAMP_LANES];
            if let Some(s) = v.get_mut(SECONDARY_COLOR_VARYINGS + k) {
                *s = [secondary[k]; STAMP_LANES];
            }
        }
        let base = fog_varyings(stages.units.len());
        for (k, value) in fog.iter().enumerate() {
            if let Some(f) = v.get_mut(base + k) {
                *f = [*value; STAMP_LANES];
            }
        }
        v
    }

    fn run(stages: &TextureStages<'_>, varyings: &[Lanes]) -> [f32; 4] {
        let color = shade(stages, varyings, u16::MAX, &mut [], &mut 0);
        std::array::from_fn(|k| color[k][0])
    }

    fn close(a: [f32; 4], b: [f32; 4]) -> bool {
        a.iter().zip(b).all(|(a, b)| (a - b).abs() <= 1e-6)
    }

    #[test]
    // Lane loops index several per-lane arrays at once.
    #[allow(clippy::needless_range_loop)]
    fn packed_replace_words_are_the_general_paths_unorm8() {
        use crate::sampler::{sample_general, FilterPrecision, MagFilter, MinFilter, WrapMode};
        use crate::texture::TextureFormat;
        use rand::{Rng, SeedableRng};
        // The byte round trip the words stand for: unorm8_bits(k / 255) = k.
        for k in 0..=255u32 {
            assert_eq!(crate::color::unorm8_bits(crate::sampler_stamp::unorm8_to_f32(k)), k);
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let formats = [
            TextureFormat::Rgba8,
            TextureFormat::Rgb8,
            TextureFormat::Luminance8,
            TextureFormat::LuminanceAlpha8,
            TextureFormat::Intensity8,
        ];
        let (mut covered, mut stamps) = (0, 0);
        for round in 0..400 {
            let format = formats[round % formats.len()];
            let (w, h) = ([4u32, 16, 64][rng.gen_range(0..3)], [4u32, 32][rng.gen_range(0..2)]);
            let texels: Vec<[f32; 4]> = (0..w * h).map(|_| [rng.gen(), rng.gen(), rng.gen(), rng.gen()]).collect();
            let mut texture = Texture::from_rgba_2d(format, w, h, &texels).unwrap();
            let mipmapped = rng.gen_bool(0.5);
            if mipmapped {
                texture.generate_mipmaps(false);
            }
            let pick = |rng: &mut rand_chacha::ChaCha8Rng, n: usize| rng.gen_range(0..n);
            let sampler = SamplerState {
                min_filter: if mipmapped {
                    [MinFilter::LinearMipmapLinear, MinFilter::NearestMipmapLinear][pick(&mut rng, 2)]
                } else {
                    [MinFilter::Linear, MinFilter::Nearest][pick(&mut rng, 2)]
                },
                mag_filter: [MagFilter::Linear, MagFilter::Nearest][pick(&mut rng, 2)],
                wrap_s: [WrapMode::Repeat, WrapMode::ClampToEdge][pick(&mut rng, 2)],
                wrap_t: [WrapMode::Repeat, WrapMode::ClampToEdge][pick(&mut rng, 2)],
                filter_precision: FilterPrecision::Unorm8,
                ..Default::default()
            };
            let unit = TextureUnit {
                texture: &texture,
                sampler,
                env: TexEnv {
                    mode: crate::texenv::TexEnvMode::Replace,
                    lod_bias: [0.0, 0.7][pick(&mut rng, 2)],
                    ..Default::default()
                },
                shader: TextureShader::Standard,
            };
            let stages = TextureStages { units: vec![Some(unit)], ..Default::default() };
            let kernel = SingleUnitKernel::select(&stages).unwrap();
            assert!(kernel.packed_replace());
            // Mipmap-free LINEAR lookups go straight to the AVX-512 bilinear kernel where it runs.
            let bilinear = !mipmapped
                && sampler.min_filter == MinFilter::Linear
                && sampler.mag_filter == MagFilter::Linear
                && crate::sampler_stamp::kernel_isa() == crate::sampler_stamp::KernelIsa::Avx512;
            assert_eq!(kernel.bilinear.is_some(), bilinear, "{sampler:?}");
            // A random primary colour per lane and (s, t) on a random plane over the stamp (from
            // magnified to minified), some lanes with q != 1.
            let mut v = vec![[0.0f32; STAMP_LANES]; stages.varyings_read()];
            let scale = [0.01f32, 0.1, 1.0][pick(&mut rng, 3)];
            let (s0, t0) = (rng.gen_range(-3.0..3.0f32), rng.gen_range(-3.0..3.0f32));
            for lane in 0..STAMP_LANES {
                let (x, y) = (crate::backend::LANE_X[lane], crate::backend::LANE_Y[lane]);
                for k in 0..4 {
                    v[k][lane] = rng.gen();
                }
                v[TEXCOORD_VARYINGS][lane] = s0 + scale * (x + 0.3 * y);
                v[TEXCOORD_VARYINGS + 1][lane] = t0 + scale * (y - 0.2 * x);
                v[TEXCOORD_VARYINGS + 2][lane] = rng.gen();
                v[TEXCOORD_VARYINGS + 3][lane] = if rng.gen_bool(0.9) { 1.0 } else { rng.gen_range(0.5..2.0) };
            }
            let lanes: u16 = if rng.gen_bool(0.5) { u16::MAX } else { rng.gen() };
            let mut fetches = 0;
            stamps += 1;
            let Some(words) = kernel.shade_words(&v, lanes, &mut fetches) else {
                assert_eq!(fetches, 0);
                continue;
            };
            covered += 1;
            // The reference: the general per-lane sampler, REPLACE, then the unorm8 conversion.
            let coords = projected_coords(&v);
            let request =
                SampleRequest { coords: &coords, lanes, lod: LodSource::Implicit, unit_lod_bias: unit.env.lod_bias };
            let mut general_fetches = 0;
            let texel = sample_general(&texture, &sampler, &request, &mut general_fetches);
            assert_eq!(fetches, general_fetches);
            let keeps_alpha = matches!(format.base(), BaseFormat::Rgb | BaseFormat::Luminance);
            for lane in (0..STAMP_LANES).filter(|l| lanes & (1 << l) != 0) {
                let alpha = if keeps_alpha { v[3][lane] } else { texel[3][lane] };
                let expected = [texel[0][lane], texel[1][lane], texel[2][lane], alpha].map(crate::color::unorm8_bits);
                let got = words[lane].to_le_bytes().map(u32::from);
                assert_eq!(got, expected, "round {round} lane {lane} {format:?} {sampler:?}");
            }
        }
        // Most stamps have 4 or more lanes: the packed kernel ran for them.
        assert!(covered > stamps / 2, "{covered} of {stamps}");
    }

    #[test]
    fn varyings_read_covers_what_the_stage_uses() {
        let mut stages = TextureStages::default();
        assert_eq!(stages.varyings_read(), 4);
        stages.color_sum = true;
        assert_eq!(stages.varyings_read(), 8);
        stages.fog = Some(FogState::default());
        assert_eq!(stages.varyings_read(), fog_varyings(0) + 1);
        stages.fog = Some(FogState { coordinate: FogCoordinate::Attribute, ..Default::default() });
        assert_eq!(stages.varyings_read(), fog_varyings(0) + 2);
        stages.units = vec![None, None];
        assert_eq!(stages.varyings_read(), fog_varyings(2) + 2);
        stages.fog = None;
        assert_eq!(stages.varyings_read(), TEXCOORD_VARYINGS + 8);
    }

    #[test]
    fn varyings_used_drops_the_primary_colour_only_when_a_replace_covers_it() {
        let texture = |format| Texture::from_rgba_2d(format, 1, 1, &[[0.5; 4]]).unwrap();
        let (rgba, rgb) = (texture(crate::texture::TextureFormat::Rgba8), texture(crate::texture::TextureFormat::Rgb8));
        let unit = |texture, mode| {
            Some(TextureUnit {
                texture,
                sampler: SamplerState::default(),
                env: TexEnv { mode, ..Default::default() },
                shader: TextureShader::Standard,
            })
        };
        let coords = 0xf << TEXCOORD_VARYINGS;
        let replace = TextureStages { units: vec![unit(&rgba, TexEnvMode::Replace)], ..Default::default() };
        assert_eq!(replace.varyings_used(), coords);
        // RGB keeps the primary alpha; MODULATE reads the primary colour.
        let rgb_replace = TextureStages { units: vec![unit(&rgb, TexEnvMode::Replace)], ..Default::default() };
        assert_eq!(rgb_replace.varyings_used(), coords | 0xf);
        let modulate = TextureStages { units: vec![unit(&rgba, TexEnvMode::Modulate)], ..Default::default() };
        assert_eq!(modulate.varyings_used(), coords | 0xf);
        // A later PRIMARY_COLOR source reads it past the REPLACE; the colour sum reads the secondary.
        let combine = crate::texenv::CombineState {
            rgb_sources: [CombineSource::PrimaryColor, CombineSource::Previous, CombineSource::Constant],
            ..Default::default()
        };
        let crossed = TextureStages {
            units: vec![unit(&rgba, TexEnvMode::Replace), unit(&rgba, TexEnvMode::Combine(combine))],
            color_sum: true,
            ..Default::default()
        };
        assert_eq!(crossed.varyings_used(), (0xff << TEXCOORD_VARYINGS) | 0xff);
    }

    #[test]
    fn colour_sum_adds_the_secondary_rgb_clamped_and_keeps_the_primary_alpha() {
        let stages = TextureStages { color_sum: true, ..Default::default() };
        let v = varyings(&stages, [0.25, 0.5, 0.75, 0.4], [0.5, 0.75, 0.125, 0.9], [0.0; 2]);
        assert!(close(run(&stages, &v), [0.75, 1.0, 0.875, 0.4]));
        // Without COLOR_SUM the secondary colour is ignored.
        let off = TextureStages::default();
        assert!(close(run(&off, &v[..4]), [0.25, 0.5, 0.75, 0.4]));
    }

    #[test]
    fn fog_follows_the_colour_sum_and_leaves_alpha() {
        // LINEAR 0..8 at |z_e| = 2: f = 0.75; C = 0.75·(clamped sum) + 0.25·C_f.
        let fog = FogState {
            mode: FogMode::Linear { start: 0.0, end: 8.0 },
            color: [1.0, 0.0, 0.5, 0.0],
            coordinate: FogCoordinate::FragmentDepth,
        };
        let stages = TextureStages { color_sum: true, fog: Some(fog), ..Default::default() };
        let v = varyings(&stages, [0.25, 0.5, 0.75, 0.4], [0.5, 0.75, 0.125, 0.9], [-2.0, 100.0]);
        let expect = [0.75 * 0.75 + 0.25, 0.75, 0.75 * 0.875 + 0.125, 0.4];
        assert!(close(run(&stages, &v), expect), "{:?}", run(&stages, &v));
        // The FOG_COORD source reads the attribute as given: c = 6, f = 0.25.
        let stages =
            TextureStages { fog: Some(FogState { coordinate: FogCoordinate::Attribute, ..fog }), ..Default::default() };
        let v = varyings(&stages, [0.25, 0.5, 0.75, 0.4], [0.0; 4], [-2.0, 6.0]);
        let expect = [0.25 * 0.25 + 0.75, 0.25 * 0.5, 0.25 * 0.75 + 0.375, 0.4];
        assert!(close(run(&stages, &v), expect), "{:?}", run(&stages, &v));
    }

    #[test]
    fn default_register_combiners_are_the_colour_sum_and_fog_per_lane() {
        // NV_register_combiners' initial state computes GL's colour sum and fog; the FOG
        // register's alpha is each lane's own fog factor.
        let fog = FogState {
            mode: FogMode::Exp { density: 0.5 },
            color: [0.2, 0.9, 0.4, 1.0],
            coordinate: FogCoordinate::FragmentDepth,
        };
        let combiners = RegisterCombiners {
            state: Default::default(),
            precision: crate::register_combiners::CombinerPrecision::Float,
        };
        let fixed = TextureStages { color_sum: true, fog: Some(fog), ..Default::default() };
        let combined = TextureStages { register_combiners: Some(combiners), fog: Some(fog), ..Default::default() };
        assert_eq!(fixed.varyings_read(), combined.varyings_read());
        let mut v = varyings(&fixed, [0.25, 0.5, 0.75, 0.4], [0.5, 0.75, 0.125, 0.9], [0.0; 2]);
        for (lane, z) in v[fog_varyings(0)].iter_mut().enumerate() {
            *z = -0.25 * lane as f32;
        }
        let a = shade(&fixed, &v, u16::MAX, &mut [], &mut 0);
        let b = shade(&combined, &v, u16::MAX, &mut [], &mut 0);
        for lane in 0..STAMP_LANES {
            for k in 0..4 {
                assert!((a[k][lane] - b[k][lane]).abs() <= 1e-6, "lane {lane}: {} vs {}", a[k][lane], b[k][lane]);
            }
        }
        // Lanes 0 and 15 really are fogged differently.
        assert!((a[0][0] - a[0][15]).abs() > 0.1);
    }
}
