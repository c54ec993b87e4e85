//! The texture environment (3.8.13): REPLACE, MODULATE, DECAL, BLEND and ADD by base format
//! (Tables 3.22–3.23), and ARB_texture_env_combine with ARB_texture_env_dot3 and
//! ARB_texture_env_crossbar: three arguments from any source, four operands, eight functions,
//! RGB and alpha scale, clamped to [0, 1].

use crate::fragment::{Lanes, STAMP_LANES};
use crate::texture::BaseFormat;

macro_rules! env_enum {
    ($($item:item)*) => {
        $(
            #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
            #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
            #[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
            $item
        )*
    };
}

env_enum! {
    /// COMBINE_RGB / COMBINE_ALPHA functions.
    pub enum CombineFunction {
        /// Arg0.
        Replace,
        /// Arg0 · Arg1.
        Modulate,
        /// Arg0 + Arg1.
        Add,
        /// Arg0 + Arg1 − ½.
        AddSigned,
        /// Arg0 · Arg2 + Arg1 · (1 − Arg2).
        Interpolate,
        /// Arg0 − Arg1.
        Subtract,
        /// 4 · Σ (Arg0 − ½)(Arg1 − ½) over RGB, into R, G and B (RGB function only).
        Dot3Rgb,
        /// The same dot product into R, G, B and A; the alpha function is ignored (RGB only).
        Dot3Rgba,
    }

    /// SOURCEn_RGB / SOURCEn_ALPHA.
    pub enum CombineSource {
        /// This unit's texture.
        Texture,
        /// Texture unit n's texture (ARB_texture_env_crossbar).
        TextureUnit(u8),
        /// TEXTURE_ENV_COLOR.
        Constant,
        /// The fragment's primary colour.
        PrimaryColor,
        /// The previous unit's result (the primary colour on unit 0).
        Previous,
    }

    /// OPERANDn_RGB.
    pub enum RgbOperand {
        /// C.
        SrcColor,
        /// 1 − C.
        OneMinusSrcColor,
        /// (A, A, A).
        SrcAlpha,
        /// 1 − (A, A, A).
        OneMinusSrcAlpha,
    }

    /// OPERANDn_ALPHA.
    pub enum AlphaOperand {
        /// A.
        SrcAlpha,
        /// 1 − A.
        OneMinusSrcAlpha,
    }
}

/// ARB_texture_env_combine state of one unit.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct CombineState {
    /// COMBINE_RGB.
    pub rgb: CombineFunction,
    /// COMBINE_ALPHA (DOT3 functions are not allowed here).
    pub alpha: CombineFunction,
    /// SOURCE0..2_RGB.
    pub rgb_sources: [CombineSource; 3],
    /// OPERAND0..2_RGB.
    pub rgb_operands: [RgbOperand; 3],
    /// SOURCE0..2_ALPHA.
    pub alpha_sources: [CombineSource; 3],
    /// OPERAND0..2_ALPHA.
    pub alpha_operands: [AlphaOperand; 3],
    /// RGB_SCALE: 1, 2 or 4.
    pub rgb_scale: f32,
    /// ALPHA_SCALE: 1, 2 or 4.
    pub alpha_scale: f32,
}

impl Default for CombineState {
    /// GL's initial state: MODULATE of TEXTURE and PREVIOUS with CONSTANT third.
    fn default() -> Self {
        use CombineSource::*;
        CombineState {
            rgb: CombineFunction::Modulate,
            alpha: CombineFunction::Modulate,
            rgb_sources: [Texture, Previous, Constant],
            rgb_operands: [RgbOperand::SrcColor, RgbOperand::SrcColor, RgbOperand::SrcAlpha],
            alpha_sources: [Texture, Previous, Constant],
            alpha_operands: [AlphaOperand::SrcAlpha; 3],
            rgb_scale: 1.0,
            alpha_scale: 1.0,
        }
    }
}

/// TEXTURE_ENV_MODE.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum TexEnvMode {
    /// GL_REPLACE.
    Replace,
    /// GL_MODULATE (GL's initial mode).
    Modulate,
    /// GL_DECAL.
    Decal,
    /// GL_BLEND, with TEXTURE_ENV_COLOR.
    Blend,
    /// GL_ADD.
    Add,
    /// GL_COMBINE.
    Combine(CombineState),
}

/// The environment of one texture unit.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct TexEnv {
    /// The mode.
    pub mode: TexEnvMode,
    /// TEXTURE_ENV_COLOR.
    pub color: [f32; 4],
    /// TEXTURE_LOD_BIAS of the unit (EXT_texture_lod_bias).
    pub lod_bias: f32,
}

impl Default for TexEnv {
    fn default() -> Self {
        TexEnv { mode: TexEnvMode::Modulate, color: [0.0; 4], lod_bias: 0.0 }
    }
}

/// RGBA over the lanes of a stamp, channel-major.
pub type StampColor = [Lanes; 4];

/// What an environment reads: this unit's texel colour (`None` when the unit's texture is
/// incomplete, which makes the unit pass `previous` through), the previous result, the primary
/// colour, and every unit's texel colour for crossbar sources.
#[derive(Clone, Copy, Debug)]
pub struct EnvInputs<'a> {
    /// This unit's filtered texel colour (Table 3.21 expanded) and the texture's base format.
    pub texture: Option<(&'a StampColor, BaseFormat)>,
    /// The previous unit's output (primary colour on unit 0).
    pub previous: &'a StampColor,
    /// The primary colour.
    pub primary: &'a StampColor,
    /// The texel colours of all units (`None` where disabled), for TEXTUREn sources.
    pub units: &'a [Option<StampColor>],
}

#[inline(always)]
fn lanes(f: impl Fn(usize) -> f32) -> Lanes {
    std::array::from_fn(f)
}

/// Applies one unit's environment over a stamp.
pub fn apply(env: &TexEnv, inputs: &EnvInputs<'_>) -> StampColor {
    let Some((texel, base)) = inputs.texture else {
        return *inputs.previous;
    };
    let p = inputs.previous;
    let s = texel;
    let c = env.color;
    let rgb = |f: &dyn Fn(usize, usize) -> f32| -> [Lanes; 3] { std::array::from_fn(|ch| lanes(|l| f(ch, l))) };
    let with_alpha = |rgb: [Lanes; 3], a: Lanes| -> StampColor { [rgb[0], rgb[1], rgb[2], a] };
    let ap = |l: usize| p[3][l];
    match env.mode {
        TexEnvMode::Combine(combine) => apply_combine(&combine, env, inputs),
        TexEnvMode::Replace | TexEnvMode::Modulate => apply_plain(env, s, base, p, inputs.primary),
        TexEnvMode::Decal => match base {
            BaseFormat::Rgb => with_alpha(rgb(&|ch, l| s[ch][l]), p[3]),
            BaseFormat::Rgba => with_alpha(rgb(&|ch, l| p[ch][l] * (1.0 - s[3][l]) + s[ch][l] * s[3][l]), p[3]),
            // Undefined in GL for other formats; pass the fragment through.
            _ => *p,
        },
        TexEnvMode::Blend => {
            let cv = |ch: usize, l: usize| {
                if base == BaseFormat::Alpha {
                    p[ch][l]
                } else {
                    p[ch][l] * (1.0 - s[ch][l]) + c[ch] * s[ch][l]
                }
            };
            let av = match base {
                BaseFormat::Luminance | BaseFormat::Rgb => p[3],
                BaseFormat::Intensity => lanes(|l| ap(l) * (1.0 - s[3][l]) + c[3] * s[3][l]),
                _ => lanes(|l| ap(l) * s[3][l]),
            };
            with_alpha(rgb(&cv), av)
        }
        TexEnvMode::Add => {
            let cv = |ch: usize, l: usize| {
                if base == BaseFormat::Alpha {
                    p[ch][l]
                } else {
                    sat(p[ch][l] + s[ch][l])
                }
            };
            let av = match base {
                BaseFormat::Luminance | BaseFormat::Rgb => p[3],
                BaseFormat::Intensity => lanes(|l| sat(ap(l) + s[3][l])),
                _ => lanes(|l| ap(l) * s[3][l]),
            };
            with_alpha(rgb(&cv), av)
        }
    }
}

/// Whether [`apply_plain`] covers `env`: REPLACE, MODULATE, or COMBINE whose sources are this
/// unit's texture, the constant, the primary colour and the previous result (no crossbar).
pub(crate) fn plain(env: &TexEnv) -> bool {
    match env.mode {
        TexEnvMode::Replace | TexEnvMode::Modulate => true,
        TexEnvMode::Combine(combine) => combine
            .rgb_sources
            .iter()
            .chain(&combine.alpha_sources)
            .all(|s| !matches!(s, CombineSource::TextureUnit(_))),
        _ => false,
    }
}

/// [`apply`] of an environment [`plain`] covers with this unit's `texel` (of a complete texture),
/// inlined into the caller's build: the same operations per lane, so the same bits.
#[inline(always)]
pub(crate) fn apply_plain(
    env: &TexEnv,
    texel: &StampColor,
    base: BaseFormat,
    previous: &StampColor,
    primary: &StampColor,
) -> StampColor {
    let (p, s) = (previous, texel);
    let keeps_alpha = matches!(base, BaseFormat::Luminance | BaseFormat::Rgb);
    let alpha_only = base == BaseFormat::Alpha;
    match env.mode {
        TexEnvMode::Combine(combine) => {
            let inputs = EnvInputs { texture: Some((texel, base)), previous, primary, units: &[] };
            apply_combine(&combine, env, &inputs)
        }
        // Table 3.22.
        TexEnvMode::Replace => {
            let mut out = *s;
            if alpha_only {
                out[..3].copy_from_slice(&p[..3]);
            }
            if keeps_alpha {
                out[3] = p[3];
            }
            out
        }
        // Table 3.23 (MODULATE); other modes are not plain.
        _ => {
            let mut out = *p;
            if !alpha_only {
                for ch in 0..3 {
                    for l in 0..STAMP_LANES {
                        out[ch][l] = p[ch][l] * s[ch][l];
                    }
                }
            }
            if !keeps_alpha {
                for l in 0..STAMP_LANES {
                    out[3][l] = p[3][l] * s[3][l];
                }
            }
            out
        }
    }
}

/// ARB_texture_env_combine over a stamp: the sources resolved once, each argument's operand and
/// the function chosen once per stamp, then each lane's arithmetic in a plain loop (the
/// operations and their order of [`tests::apply_combine_reference`], per lane, so the same bits).
#[inline(always)]
fn apply_combine(combine: &CombineState, env: &TexEnv, inputs: &EnvInputs<'_>) -> StampColor {
    let constant: StampColor = env.color.map(|c| [c; STAMP_LANES]);
    let source = |src: CombineSource| -> Option<&StampColor> {
        match src {
            CombineSource::Texture => inputs.texture.map(|(t, _)| t),
            CombineSource::TextureUnit(n) => inputs.units.get(n as usize).and_then(|u| u.as_ref()),
            CombineSource::Constant => Some(&constant),
            CombineSource::PrimaryColor => Some(inputs.primary),
            CombineSource::Previous => Some(inputs.previous),
        }
    };
    // A crossbar reference to a disabled unit is undefined in GL; ARB_texture_env_crossbar says
    // the unit is then disabled: pass previous through (whether or not the function reads it).
    let mut rgb_sources = [inputs.previous; 3];
    let mut alpha_sources = [inputs.previous; 3];
    for k in 0..3 {
        let (Some(rgb), Some(alpha)) = (source(combine.rgb_sources[k]), source(combine.alpha_sources[k])) else {
            return *inputs.previous;
        };
        rgb_sources[k] = rgb;
        alpha_sources[k] = alpha;
    }
    let rgb_arg = |k: usize, ch: usize| operand_lanes(rgb_sources[k], combine.rgb_operands[k], ch);
    let alpha_arg = |k: usize| {
        let v = alpha_sources[k];
        match combine.alpha_operands[k] {
            AlphaOperand::SrcAlpha => v[3],
            AlphaOperand::OneMinusSrcAlpha => one_minus(&v[3]),
        }
    };
    let mut out = [[0.0f32; STAMP_LANES]; 4];
    match combine.rgb {
        CombineFunction::Dot3Rgb | CombineFunction::Dot3Rgba => {
            // Plain loops rather than `array::map` / `array::from_fn`, whose closures stayed out of
            // line (about 9 % of bench S3 in the chain kernel).
            let (mut a0, mut a1) = ([[0.0f32; STAMP_LANES]; 3], [[0.0f32; STAMP_LANES]; 3]);
            for ch in 0..3 {
                a0[ch] = rgb_arg(0, ch);
                a1[ch] = rgb_arg(1, ch);
            }
            let scaled = dot3_lanes([&a0[0], &a0[1], &a0[2]], [&a1[0], &a1[1], &a1[2]], combine.rgb_scale);
            out[..3].fill(scaled);
            if combine.rgb == CombineFunction::Dot3Rgba {
                out[3] = out[0];
                return out;
            }
        }
        function => {
            // All three arguments, read or not (every source is resolved): a fixed shape keeps
            // the lanes in whole vectors, where a count of arguments left them split.
            for (ch, channel) in out.iter_mut().enumerate().take(3) {
                let args = [rgb_arg(0, ch), rgb_arg(1, ch), rgb_arg(2, ch)];
                *channel = combine_lanes(function, &args, combine.rgb_scale);
            }
        }
    }
    let args = [alpha_arg(0), alpha_arg(1), alpha_arg(2)];
    out[3] = combine_lanes(combine.alpha, &args, combine.alpha_scale);
    out
}

/// DOT3_RGB's `sat(4 · Σ (Arg0 − ½)(Arg1 − ½) · scale)` per lane, over the R, G and B of the
/// two arguments.
#[inline(always)]
fn dot3_lanes(a0: [&Lanes; 3], a1: [&Lanes; 3], scale: f32) -> Lanes {
    let mut scaled = [0.0f32; STAMP_LANES];
    for l in 0..STAMP_LANES {
        let dot = 4.0
            * ((a0[0][l] - 0.5) * (a1[0][l] - 0.5)
                + (a0[1][l] - 0.5) * (a1[1][l] - 0.5)
                + (a0[2][l] - 0.5) * (a1[2][l] - 0.5));
        scaled[l] = sat(dot * scale);
    }
    scaled
}

/// MODULATE's `sat(Arg0 · Arg1 · scale)` per lane.
#[inline(always)]
fn modulate_lanes(a0: &Lanes, a1: &Lanes, scale: f32) -> Lanes {
    let mut out = [0.0f32; STAMP_LANES];
    for l in 0..STAMP_LANES {
        out[l] = sat(a0[l] * a1[l] * scale);
    }
    out
}

/// An environment [`plain`] covers, resolved once per draw into the shapes that have a
/// straight-line form: the sources and operands are known, so a stamp runs no match on them and
/// its colours stay in registers (the general combine's jump tables and argument copies were
/// about a tenth of bench S3, a DOT3 bump-mapping chain).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum ResolvedEnv {
    /// REPLACE of a texture with colour and alpha: the texel.
    Texel,
    /// COMBINE whose RGB and alpha functions read this unit's texture and PREVIOUS as Arg0 and
    /// Arg1 (in either order, `*_texture_first` says which), through SRC_COLOR and SRC_ALPHA:
    /// RGB MODULATE or DOT3_RGB (`dot3`), alpha MODULATE.
    TexturePrevious { dot3: bool, rgb_texture_first: bool, alpha_texture_first: bool, rgb_scale: f32, alpha_scale: f32 },
    /// Any other: [`apply_plain`].
    Plain,
}

impl ResolvedEnv {
    /// The resolved form of `env` (one [`plain`] covers) for a texture of base format `base`.
    pub(crate) fn of(env: &TexEnv, base: BaseFormat) -> Self {
        use CombineSource::{Previous, Texture};
        match env.mode {
            TexEnvMode::Replace
                if matches!(base, BaseFormat::Rgba | BaseFormat::LuminanceAlpha | BaseFormat::Intensity) =>
            {
                ResolvedEnv::Texel
            }
            TexEnvMode::Combine(c) => {
                let texture_first = |sources: &[CombineSource; 3]| match (sources[0], sources[1]) {
                    (Texture, Previous) => Some(true),
                    (Previous, Texture) => Some(false),
                    _ => None,
                };
                let operands = c.rgb_operands[..2] == [RgbOperand::SrcColor; 2]
                    && c.alpha_operands[..2] == [AlphaOperand::SrcAlpha; 2];
                let functions = matches!(c.rgb, CombineFunction::Modulate | CombineFunction::Dot3Rgb)
                    && c.alpha == CombineFunction::Modulate;
                match (texture_first(&c.rgb_sources), texture_first(&c.alpha_sources)) {
                    (Some(rgb_texture_first), Some(alpha_texture_first)) if operands && functions => {
                        ResolvedEnv::TexturePrevious {
                            dot3: c.rgb == CombineFunction::Dot3Rgb,
                            rgb_texture_first,
                            alpha_texture_first,
                            rgb_scale: c.rgb_scale,
                            alpha_scale: c.alpha_scale,
                        }
                    }
                    _ => ResolvedEnv::Plain,
                }
            }
            _ => ResolvedEnv::Plain,
        }
    }

    /// [`apply_plain`] of `env`, whose resolved form this is: the same operations per lane in
    /// the same order, so the same bits.
    #[inline(always)]
    pub(crate) fn apply(
        self,
        env: &TexEnv,
        texel: &StampColor,
        base: BaseFormat,
        previous: &StampColor,
        primary: &StampColor,
    ) -> StampColor {
        match self {
            ResolvedEnv::Texel => *texel,
            ResolvedEnv::TexturePrevious { dot3, rgb_texture_first, alpha_texture_first, rgb_scale, alpha_scale } => {
                let args = |texture_first: bool| if texture_first { (texel, previous) } else { (previous, texel) };
                let (c0, c1) = args(rgb_texture_first);
                let mut out = [[0.0f32; STAMP_LANES]; 4];
                if dot3 {
                    let scaled = dot3_lanes([&c0[0], &c0[1], &c0[2]], [&c1[0], &c1[1], &c1[2]], rgb_scale);
                    out[..3].fill(scaled);
                } else {
                    // One loop over the three channels' lanes laid end to end: a loop per channel
                    // was vectorized across the channels, with gathers.
                    let (x, y) = (c0[..3].as_flattened(), c1[..3].as_flattened());
                    for ((o, x), y) in out[..3].as_flattened_mut().iter_mut().zip(x).zip(y) {
                        *o = sat(x * y * rgb_scale);
                    }
                }
                let (a0, a1) = args(alpha_texture_first);
                out[3] = modulate_lanes(&a0[3], &a1[3], alpha_scale);
                out
            }
            ResolvedEnv::Plain => apply_plain(env, texel, base, previous, primary),
        }
    }
}

/// Clamps to [0, 1] as `f32::clamp` (NaN stays NaN).
#[inline(always)]
fn sat(x: f32) -> f32 {
    x.clamp(0.0, 1.0)
}

/// 1 − v per lane.
#[inline(always)]
fn one_minus(v: &Lanes) -> Lanes {
    let mut out = [0.0f32; STAMP_LANES];
    for l in 0..STAMP_LANES {
        out[l] = 1.0 - v[l];
    }
    out
}

/// Channel `ch` of an RGB argument: `v` through OPERANDn_RGB.
#[inline(always)]
fn operand_lanes(v: &StampColor, operand: RgbOperand, ch: usize) -> Lanes {
    match operand {
        RgbOperand::SrcColor => v[ch],
        RgbOperand::OneMinusSrcColor => one_minus(&v[ch]),
        RgbOperand::SrcAlpha => v[3],
        RgbOperand::OneMinusSrcAlpha => one_minus(&v[3]),
    }
}

/// `sat(function(Arg0, Arg1, Arg2) · scale)` per lane, the function matched once. DOT3 functions
/// are invalid here (alpha) and give Arg0.
#[inline(always)]
fn combine_lanes(function: CombineFunction, args: &[Lanes; 3], scale: f32) -> Lanes {
    let [a0, a1, a2] = args;
    let mut out = [0.0f32; STAMP_LANES];
    macro_rules! per_lane {
        (|$l:ident| $e:expr) => {
            for $l in 0..STAMP_LANES {
                out[$l] = sat($e * scale);
            }
        };
    }
    match function {
        CombineFunction::Replace | CombineFunction::Dot3Rgb | CombineFunction::Dot3Rgba => per_lane!(|l| a0[l]),
        CombineFunction::Modulate => return modulate_lanes(a0, a1, scale),
        CombineFunction::Add => per_lane!(|l| (a0[l] + a1[l])),
        CombineFunction::AddSigned => per_lane!(|l| (a0[l] + a1[l] - 0.5)),
        CombineFunction::Interpolate => per_lane!(|l| (a0[l] * a2[l] + a1[l] * (1.0 - a2[l]))),
        CombineFunction::Subtract => per_lane!(|l| (a0[l] - a1[l])),
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The environment combine as first written (closures per lane): the reference
    /// [`super::apply_combine`] is tested against.
    pub(super) fn apply_combine_reference(combine: &CombineState, env: &TexEnv, inputs: &EnvInputs<'_>) -> StampColor {
        let constant: StampColor = env.color.map(|c| [c; STAMP_LANES]);
        let source = |src: CombineSource| -> Option<&StampColor> {
            match src {
                CombineSource::Texture => inputs.texture.map(|(t, _)| t),
                CombineSource::TextureUnit(n) => inputs.units.get(n as usize).and_then(|u| u.as_ref()),
                CombineSource::Constant => Some(&constant),
                CombineSource::PrimaryColor => Some(inputs.primary),
                CombineSource::Previous => Some(inputs.previous),
            }
        };
        // A crossbar reference to a disabled unit is undefined in GL; softgpu reads (0, 0, 0, 0)...
        // but ARB_texture_env_crossbar says the unit is then disabled: pass previous through.
        let mut rgb_args = [[[0.0f32; STAMP_LANES]; 3]; 3];
        for (k, (src, operand)) in combine.rgb_sources.iter().zip(combine.rgb_operands).enumerate() {
            let Some(v) = source(*src) else {
                return *inputs.previous;
            };
            for ch in 0..3 {
                rgb_args[k][ch] = lanes(|l| match operand {
                    RgbOperand::SrcColor => v[ch][l],
                    RgbOperand::OneMinusSrcColor => 1.0 - v[ch][l],
                    RgbOperand::SrcAlpha => v[3][l],
                    RgbOperand::OneMinusSrcAlpha => 1.0 - v[3][l],
                });
            }
        }
        let mut alpha_args = [[0.0f32; STAMP_LANES]; 3];
        for (k, (src, operand)) in combine.alpha_sources.iter().zip(combine.alpha_operands).enumerate() {
            let Some(v) = source(*src) else {
                return *inputs.previous;
            };
            alpha_args[k] = lanes(|l| match operand {
                AlphaOperand::SrcAlpha => v[3][l],
                AlphaOperand::OneMinusSrcAlpha => 1.0 - v[3][l],
            });
        }
        let f = |function: CombineFunction, a0: f32, a1: f32, a2: f32| match function {
            CombineFunction::Replace => a0,
            CombineFunction::Modulate => a0 * a1,
            CombineFunction::Add => a0 + a1,
            CombineFunction::AddSigned => a0 + a1 - 0.5,
            CombineFunction::Interpolate => a0 * a2 + a1 * (1.0 - a2),
            CombineFunction::Subtract => a0 - a1,
            // Dot products are computed below; as an alpha function they are invalid in GL.
            CombineFunction::Dot3Rgb | CombineFunction::Dot3Rgba => a0,
        };
        let sat = |x: f32| x.clamp(0.0, 1.0);
        let mut out = [[0.0f32; STAMP_LANES]; 4];
        match combine.rgb {
            CombineFunction::Dot3Rgb | CombineFunction::Dot3Rgba => {
                let [a0, a1, _] = &rgb_args;
                let dot = lanes(|l| {
                    4.0 * ((a0[0][l] - 0.5) * (a1[0][l] - 0.5)
                        + (a0[1][l] - 0.5) * (a1[1][l] - 0.5)
                        + (a0[2][l] - 0.5) * (a1[2][l] - 0.5))
                });
                let scaled = lanes(|l| sat(dot[l] * combine.rgb_scale));
                out[..3].fill(scaled);
                if combine.rgb == CombineFunction::Dot3Rgba {
                    out[3] = out[0];
                    return out;
                }
            }
            function => {
                for ch in 0..3 {
                    out[ch] = lanes(|l| {
                        sat(f(function, rgb_args[0][ch][l], rgb_args[1][ch][l], rgb_args[2][ch][l]) * combine.rgb_scale)
                    });
                }
            }
        }
        out[3] =
            lanes(
                |l| sat(f(combine.alpha, alpha_args[0][l], alpha_args[1][l], alpha_args[2][l]) * combine.alpha_scale),
            );
        out
    }

    fn uniform(c: [f32; 4]) -> StampColor {
        c.map(|v| [v; STAMP_LANES])
    }

    fn run(mode: TexEnvMode, base: BaseFormat, texel: [f32; 4], previous: [f32; 4]) -> [f32; 4] {
        let t = uniform(texel);
        let p = uniform(previous);
        let env = TexEnv { mode, color: [0.25, 0.5, 0.75, 1.0], lod_bias: 0.0 };
        let inputs = EnvInputs { texture: Some((&t, base)), previous: &p, primary: &p, units: &[] };
        apply(&env, &inputs).map(|c| c[0])
    }

    #[test]
    fn classic_modes_follow_tables_3_22_and_3_23() {
        let p = [0.5, 0.5, 0.5, 0.5];
        assert_eq!(run(TexEnvMode::Modulate, BaseFormat::Rgba, [1.0, 0.5, 0.0, 0.5], p), [0.5, 0.25, 0.0, 0.25]);
        assert_eq!(run(TexEnvMode::Modulate, BaseFormat::Rgb, [1.0, 0.5, 0.0, 1.0], p), [0.5, 0.25, 0.0, 0.5]);
        assert_eq!(run(TexEnvMode::Replace, BaseFormat::Alpha, [0.0, 0.0, 0.0, 0.25], p), [0.5, 0.5, 0.5, 0.25]);
        assert_eq!(run(TexEnvMode::Decal, BaseFormat::Rgba, [1.0, 1.0, 1.0, 0.25], p), [0.625, 0.625, 0.625, 0.5]);
        assert_eq!(run(TexEnvMode::Blend, BaseFormat::Luminance, [0.5, 0.5, 0.5, 1.0], p), [0.375, 0.5, 0.625, 0.5]);
        assert_eq!(run(TexEnvMode::Add, BaseFormat::Intensity, [0.75; 4], p), [1.0, 1.0, 1.0, 1.0]);
    }

    #[test]
    fn dot3_uses_expanded_arguments_and_the_rgb_scale() {
        let combine = CombineState {
            rgb: CombineFunction::Dot3Rgba,
            rgb_sources: [CombineSource::Texture, CombineSource::Previous, CombineSource::Constant],
            ..Default::default()
        };
        // (1, 0.5, 0.5) · (1, 0.5, 0.5) expanded: 4 · (0.5 · 0.5) = 1.
        let out = run(TexEnvMode::Combine(combine), BaseFormat::Rgb, [1.0, 0.5, 0.5, 1.0], [1.0, 0.5, 0.5, 0.0]);
        assert_eq!(out, [1.0; 4]);
        let half = CombineState { rgb_scale: 2.0, ..combine };
        let out = run(TexEnvMode::Combine(half), BaseFormat::Rgb, [0.75, 0.5, 0.5, 1.0], [0.75, 0.5, 0.5, 0.0]);
        assert_eq!(out, [0.5; 4]);
    }
    fn random_stamp(rng: &mut rand_chacha::ChaCha8Rng) -> StampColor {
        std::array::from_fn(|_| {
            std::array::from_fn(|_| match rng.gen_range(0..16) {
                0 => f32::NAN,
                1 => 0.5,
                2 => 1.0,
                3 => 0.0,
                _ => rng.gen_range(-0.25f32..1.25),
            })
        })
    }

    #[test]
    fn resolved_environments_give_apply_plains_bits() {
        use CombineFunction::*;
        use CombineSource::*;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x5eed_d073);
        let bases = [
            BaseFormat::Rgba,
            BaseFormat::Rgb,
            BaseFormat::Alpha,
            BaseFormat::Luminance,
            BaseFormat::LuminanceAlpha,
            BaseFormat::Intensity,
        ];
        let mut resolved_shapes = 0;
        for _ in 0..20_000 {
            // Mostly the resolved shapes' sources, operands and functions, so that many resolve.
            let pick_source = |rng: &mut rand_chacha::ChaCha8Rng| {
                [Texture, Previous, Texture, Previous, Texture, Previous, Texture, Previous, Constant, PrimaryColor]
                    [rng.gen_range(0..10)]
            };
            let combine = CombineState {
                rgb: [Modulate, Dot3Rgb, Modulate, Dot3Rgb, Dot3Rgba, Add][rng.gen_range(0..6)],
                alpha: [Modulate, Modulate, Modulate, Replace][rng.gen_range(0..4)],
                rgb_sources: [pick_source(&mut rng), pick_source(&mut rng), pick_source(&mut rng)],
                rgb_operands: [(); 3].map(|_| {
                    [RgbOperand::SrcColor, RgbOperand::SrcColor, RgbOperand::SrcColor, RgbOperand::OneMinusSrcColor]
                        [rng.gen_range(0..4)]
                }),
                alpha_sources: [pick_source(&mut rng), pick_source(&mut rng), pick_source(&mut rng)],
                alpha_operands: [(); 3].map(|_| {
                    [
                        AlphaOperand::SrcAlpha,
                        AlphaOperand::SrcAlpha,
                        AlphaOperand::SrcAlpha,
                        AlphaOperand::OneMinusSrcAlpha,
                    ][rng.gen_range(0..4)]
                }),
                rgb_scale: [1.0, 2.0, 4.0][rng.gen_range(0..3)],
                alpha_scale: [1.0, 2.0, 4.0][rng.gen_range(0..3)],
            };
            let mode = match rng.gen_range(0..4) {
                0 => TexEnvMode::Replace,
                1 => TexEnvMode::Modulate,
                _ => TexEnvMode::Combine(combine),
            };
            let env = TexEnv { mode, color: std::array::from_fn(|_| rng.gen_range(0.0f32..1.0)), lod_bias: 0.0 };
            let base = bases[rng.gen_range(0..bases.len())];
            let (texel, previous, primary) = (random_stamp(&mut rng), random_stamp(&mut rng), random_stamp(&mut rng));
            let resolved = ResolvedEnv::of(&env, base);
            if matches!(resolved, ResolvedEnv::TexturePrevious { .. }) {
                resolved_shapes += 1;
            }
            let fast = resolved.apply(&env, &texel, base, &previous, &primary);
            let reference = apply_plain(&env, &texel, base, &previous, &primary);
            assert_eq!(fast.map(|c| c.map(f32::to_bits)), reference.map(|c| c.map(f32::to_bits)), "{env:?} {base:?}");
        }
        // The shapes of bench S3's units resolve (REPLACE, then DOT3_RGB and MODULATE of PREVIOUS
        // and TEXTURE).
        assert!(resolved_shapes > 50, "{resolved_shapes}");
        for rgb in [Dot3Rgb, Modulate] {
            let combine = CombineState {
                rgb,
                rgb_sources: [Previous, Texture, Constant],
                rgb_operands: [RgbOperand::SrcColor, RgbOperand::SrcColor, RgbOperand::SrcAlpha],
                ..Default::default()
            };
            let env = TexEnv { mode: TexEnvMode::Combine(combine), ..Default::default() };
            assert!(matches!(ResolvedEnv::of(&env, BaseFormat::Rgba), ResolvedEnv::TexturePrevious { .. }));
        }
        let replace = TexEnv { mode: TexEnvMode::Replace, ..Default::default() };
        assert_eq!(ResolvedEnv::of(&replace, BaseFormat::Rgba), ResolvedEnv::Texel);
    }

    #[test]
    fn combine_gives_the_reference_bits() {
        use CombineFunction::*;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x5eed_0c0b);
        let functions = [Replace, Modulate, Add, AddSigned, Interpolate, Subtract, Dot3Rgb, Dot3Rgba];
        let scales = [1.0, 2.0, 4.0];
        for _ in 0..4000 {
            let source = |rng: &mut rand_chacha::ChaCha8Rng| match rng.gen_range(0..5) {
                0 => CombineSource::Texture,
                1 => CombineSource::TextureUnit(rng.gen_range(0..4)),
                2 => CombineSource::Constant,
                3 => CombineSource::PrimaryColor,
                _ => CombineSource::Previous,
            };
            let rgb_operands = [(); 3].map(|_| {
                [RgbOperand::SrcColor, RgbOperand::OneMinusSrcColor, RgbOperand::SrcAlpha, RgbOperand::OneMinusSrcAlpha]
                    [rng.gen_range(0..4)]
            });
            let alpha_operands =
                [(); 3].map(|_| [AlphaOperand::SrcAlpha, AlphaOperand::OneMinusSrcAlpha][rng.gen_range(0..2)]);
            let combine = CombineState {
                rgb: functions[rng.gen_range(0..8)],
                alpha: functions[rng.gen_range(0..8)],
                rgb_sources: [(); 3].map(|_| source(&mut rng)),
                rgb_operands,
                alpha_sources: [(); 3].map(|_| source(&mut rng)),
                alpha_operands,
                rgb_scale: scales[rng.gen_range(0..3)],
                alpha_scale: scales[rng.gen_range(0..3)],
            };
            let env = TexEnv {
                mode: TexEnvMode::Combine(combine),
                color: std::array::from_fn(|_| rng.gen_range(0.0f32..1.0)),
                lod_bias: 0.0,
            };
            let (texel, previous, primary) = (random_stamp(&mut rng), random_stamp(&mut rng), random_stamp(&mut rng));
            let units: Vec<Option<StampColor>> =
                (0..3).map(|_| rng.gen_bool(0.8).then(|| random_stamp(&mut rng))).collect();
            let inputs = EnvInputs {
                texture: Some((&texel, BaseFormat::Rgba)),
                previous: &previous,
                primary: &primary,
                units: &units,
            };
            let fast = apply(&env, &inputs);
            let reference = apply_combine_reference(&combine, &env, &inputs);
            assert_eq!(fast.map(|c| c.map(f32::to_bits)), reference.map(|c| c.map(f32::to_bits)), "{combine:?}");
        }
    }
}
