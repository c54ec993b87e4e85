//! The fixed-function fragment stage with texturing (3.8, 3.9): each enabled texture unit samples
//! its texture at its projected coordinates and applies its environment to the previous unit's
//! result, in unit order; then the colour sum adds the secondary colour.

use crate::fragment::{Lanes, STAMP_LANES};
use crate::sampler::{is_complete, sample, LodSource, SampleRequest, SamplerState};
use crate::texenv::{apply, EnvInputs, StampColor, TexEnv};
use crate::texture::{BaseFormat, Texture};

/// Texture units of the fixed-function pipeline (GL_MAX_TEXTURE_UNITS is at least 8).
pub const MAX_TEXTURE_UNITS: usize = 8;
/// The varying where unit 0's (s, t, r, q) starts; unit i's follows at 4·i. Varyings 0..4 are the
/// front colour, 4..8 the back colour (two-sided lighting).
pub const TEXCOORD_VARYINGS: usize = 8;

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

/// The fixed-function fragment stage: the units in order (`None`: disabled).
#[derive(Clone, Debug, Default)]
pub struct TextureStages<'a> {
    /// Units 0.., at most [`MAX_TEXTURE_UNITS`].
    pub units: Vec<Option<TextureUnit<'a>>>,
    /// Combiner arithmetic.
    pub precision: EnvPrecision,
    /// GL_REGISTER_COMBINERS_NV: when set, the register combiners replace the texture
    /// environments (which are then ignored) and combine the units' texels.
    pub register_combiners: Option<RegisterCombiners>,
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
    /// Varyings the stage reads: the colours and the coordinates of every unit.
    pub fn varyings_read(&self) -> usize {
        if self.units.is_empty() {
            4
        } else {
            TEXCOORD_VARYINGS + 4 * self.units.len()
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
                let count = table.texels.len().max(1);
                let mut out = [[0.0f32; STAMP_LANES]; 4];
                for lane in 0..STAMP_LANES {
                    let index = (p[0][lane].max(0.0) as usize).min(count - 1);
                    let t = table.texels[index];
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
        bases[i] = match unit.texture.format().base() {
            BaseFormat::Depth => match unit.sampler.depth_mode {
                crate::sampler::DepthTextureMode::Luminance => BaseFormat::Luminance,
                crate::sampler::DepthTextureMode::Intensity => BaseFormat::Intensity,
                crate::sampler::DepthTextureMode::Alpha => BaseFormat::Alpha,
            },
            b => b,
        };
    }
    if let Some(rc) = &stages.register_combiners {
        let zero = [[0.0f32; STAMP_LANES]; 4];
        let textures: Vec<StampColor> = texels.iter().map(|t| t.unwrap_or(zero)).collect();
        let inputs = crate::register_combiners::CombinerInputs {
            primary: &primary,
            secondary: &zero,
            fog: [0.0, 0.0, 0.0, 1.0],
            textures: &textures,
        };
        return crate::register_combiners::evaluate(&rc.state, &inputs, rc.precision);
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
    previous
}
