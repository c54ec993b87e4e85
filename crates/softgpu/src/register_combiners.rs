//! NV_register_combiners as plain data and a pure evaluator over 4×4 stamps: general and final combiners, validation.
//!
//! The model follows the extension's section 3.8.12 (version 1.7). A fragment's register set holds
//! RGBA vectors in [−1, 1]: the read-only `ZERO`, two constant colours and the fog colour, and the
//! read/write primary and secondary colours, `SPARE0`, `SPARE1` and one register per texture unit.
//! Every general combiner stage maps four inputs A, B, C, D per portion (RGB and alpha) with the
//! range mappings of Table 4, computes `A·B` (or the dot product of the RGB triples), `C·D` and
//! their sum or mux, applies `(x + bias) · scale`, clamps to [−1, 1] and writes the three results
//! into registers *after* both portions have been computed. The final combiner computes
//! `min(A·B + (1 − A)·C + D, 1)` per RGB component and takes alpha from G.
//!
//! Decisions where the specification leaves room:
//!
//! - Values loaded from colours, textures, the fog colour and the constants are clamped to [0, 1]
//!   (NaN becomes 0). Constants are clamped because `CombinerParameter*NV` clamps them; colours
//!   and texels are [0, 1] in GL's fixed-point fragment pipeline.
//! - Undefined initial values read as 0: the RGB of `SPARE0`, all of `SPARE1`, and the texture
//!   registers of units that [`CombinerInputs::textures`] does not supply. `SPARE0`'s alpha is
//!   texture 0's alpha (0 without textures). The secondary colour's alpha is whatever the caller
//!   passes.
//! - The sum and the mux combine the AB and CD results as computed, that is the dot products when
//!   `ab_dot_product` / `cd_dot_product` are set (version 1.6 allows a dot product with a sum output,
//!   "the hardware is capable of summing the two dot products"), although the `gcc5rgb` formula is
//!   written with the component-wise products.
//! - The mux reads `SPARE0`'s alpha as the stage received it (the stage's own register set).
//! - [`evaluate`] on a state that [`validate`] rejects does not panic; its result is unspecified
//!   (pseudo-registers outside the final combiner and texture units ≥ 8 read as 0, writes to
//!   read-only registers are dropped, signed mappings in the final combiner act as
//!   `UNSIGNED_IDENTITY`).
//!
//! [`CombinerPrecision::Fixed9`] models the 9-bit signed fixed point of 2001 hardware exactly, in
//! integer arithmetic: see its documentation.

use crate::color::saturate;
use crate::fragment::{Lanes, STAMP_LANES};
use std::fmt;
use std::ops::Range;
use thiserror::Error;

/// Most general combiner stages (`MAX_GENERAL_COMBINERS_NV`).
pub const MAX_GENERAL_COMBINERS: usize = 8;

/// Texture units with a combiner register (`TEXTURE0_ARB` ..).
pub const MAX_TEXTURE_UNITS: usize = 8;

macro_rules! plain_enum {
    ($($item:item)*) => {
        $(
            #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
            #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
            #[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
            $item
        )*
    };
}

macro_rules! plain_data {
    ($($item:item)*) => {
        $(
            #[derive(Clone, Copy, Debug, PartialEq)]
            #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
            #[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
            $item
        )*
    };
}

plain_enum! {
    /// A combiner register (Table NV_register_combiners.1) or one of the final combiner's two
    /// pseudo-registers.
    pub enum Register {
        /// `ZERO`: 0, read only.
        Zero,
        /// `CONSTANT_COLOR0_NV`: [`RegisterCombinerState::constant0`], read only.
        Constant0,
        /// `CONSTANT_COLOR1_NV`: [`RegisterCombinerState::constant1`], read only.
        Constant1,
        /// `FOG`: the fog colour, with the fog factor as alpha (alpha usable only in the final
        /// combiner), read only.
        Fog,
        /// `PRIMARY_COLOR_NV`, read/write.
        PrimaryColor,
        /// `SECONDARY_COLOR_NV`, read/write.
        SecondaryColor,
        /// `TEXTURE<i>_ARB` for unit i in 0..8, read/write.
        Texture(u8),
        /// `SPARE0_NV`, read/write; its alpha starts as texture 0's alpha.
        Spare0,
        /// `SPARE1_NV`, read/write.
        Spare1,
        /// `SPARE0_PLUS_SECONDARY_COLOR_NV`: final combiner B, C or D only, RGB usage only.
        Spare0PlusSecondary,
        /// `E_TIMES_F_NV`: final combiner A, B, C or D only, RGB usage only.
        EfProduct,
    }

    /// A range mapping of a combiner input (Table NV_register_combiners.4).
    pub enum InputMapping {
        /// `UNSIGNED_IDENTITY_NV`: max(0, e).
        UnsignedIdentity,
        /// `UNSIGNED_INVERT_NV`: 1 − min(max(e, 0), 1).
        UnsignedInvert,
        /// `EXPAND_NORMAL_NV`: 2·max(0, e) − 1.
        ExpandNormal,
        /// `EXPAND_NEGATE_NV`: −2·max(0, e) + 1.
        ExpandNegate,
        /// `HALF_BIAS_NORMAL_NV`: max(0, e) − ½.
        HalfBiasNormal,
        /// `HALF_BIAS_NEGATE_NV`: −max(0, e) + ½.
        HalfBiasNegate,
        /// `SIGNED_IDENTITY_NV`: e.
        SignedIdentity,
        /// `SIGNED_NEGATE_NV`: −e.
        SignedNegate,
    }

    /// Which components of the register an input reads.
    pub enum ComponentUsage {
        /// The RGB triple (RGB portion and final combiner A–F only).
        Rgb,
        /// The alpha, replicated across RGB in the RGB portion.
        Alpha,
        /// The blue component (alpha portion and final combiner G only).
        Blue,
    }

    /// Where a general combiner output goes.
    #[derive(Default)]
    pub enum Output {
        /// `DISCARD_NV`: not written.
        #[default]
        Discard,
        /// A read/write register: primary or secondary colour, spare 0 or 1, or a texture.
        Register(Register),
    }

    /// A general combiner portion's output scale.
    #[derive(Default)]
    pub enum Scale {
        /// ×1.
        #[default]
        None,
        /// `SCALE_BY_TWO_NV`.
        ByTwo,
        /// `SCALE_BY_FOUR_NV`.
        ByFour,
        /// `SCALE_BY_ONE_HALF_NV`.
        ByOneHalf,
    }

    /// A general combiner portion's output bias, added before the scale.
    #[derive(Default)]
    pub enum Bias {
        /// +0.
        #[default]
        None,
        /// `BIAS_BY_NEGATIVE_ONE_HALF_NV`: −½ (not with [`Scale::ByOneHalf`] or [`Scale::ByFour`]).
        MinusOneHalf,
    }

    /// The arithmetic of [`evaluate`].
    #[derive(Default)]
    pub enum CombinerPrecision {
        /// f32 arithmetic with the specification's clamps; no quantization.
        #[default]
        Float,
        /// NV10/NV20's 9-bit signed fixed point, modelled exactly. Loaded values (colours,
        /// texels, fog colour, constants) become 8-bit unsigned k = round(255·c), exactly rounded
        /// (Mesa's [`crate::color::unorm8_from_f32`] can differ within 1e-5 of a tie). Inside a
        /// stage the arithmetic is exact; every stage output, after its clamp, is rounded to the nearest
        /// k/255 with k in −255..=255 (ties away from zero), and so is the final combiner's
        /// output (k in 0..=255). Intermediate values inside a stage (the products, the sum, the
        /// final combiner's `E·F` and `SPARE0 + SECONDARY`) are not rounded. Results are the f32
        /// nearest to k/255.
        Fixed9,
    }

    /// A general combiner portion, for error sites.
    pub enum PortionKind {
        /// The RGB portion.
        Rgb,
        /// The alpha portion.
        Alpha,
    }

    /// A combiner variable, for error sites.
    pub enum Variable {
        /// A.
        A,
        /// B.
        B,
        /// C.
        C,
        /// D.
        D,
        /// E (final combiner).
        E,
        /// F (final combiner).
        F,
        /// G (final combiner).
        G,
    }

    /// Where in the state a [`CombinerError`] was found.
    pub enum Site {
        /// An input variable of a general combiner stage.
        GeneralInput {
            /// Stage index.
            stage: usize,
            /// Portion.
            portion: PortionKind,
            /// Variable A–D.
            variable: Variable,
        },
        /// The output configuration of a general combiner stage's portion.
        GeneralOutput {
            /// Stage index.
            stage: usize,
            /// Portion.
            portion: PortionKind,
        },
        /// An input variable of the final combiner.
        FinalInput {
            /// Variable A–G.
            variable: Variable,
        },
    }

    /// The GL error the specification generates for a [`CombinerError`].
    pub enum GlErrorCode {
        /// `INVALID_ENUM`: a value the command does not accept at all.
        InvalidEnum,
        /// `INVALID_VALUE`.
        InvalidValue,
        /// `INVALID_OPERATION`.
        InvalidOperation,
    }
}

plain_data! {
    /// One combiner input variable: a register, its range mapping and component usage.
    pub struct Input {
        /// Source register.
        pub register: Register,
        /// Range mapping.
        pub mapping: InputMapping,
        /// Components read.
        pub usage: ComponentUsage,
    }
}

impl Input {
    /// An input from its three parts.
    pub const fn new(register: Register, mapping: InputMapping, usage: ComponentUsage) -> Self {
        Self { register, mapping, usage }
    }
}

plain_data! {
    /// One portion (RGB or alpha) of a general combiner stage: `CombinerInputNV` for A–D and
    /// `CombinerOutputNV`.
    pub struct Portion {
        /// Variable A.
        pub a: Input,
        /// Variable B.
        pub b: Input,
        /// Variable C.
        pub c: Input,
        /// Variable D.
        pub d: Input,
        /// Where A·B (or A•B) goes.
        pub ab_output: Output,
        /// Where C·D (or C•D) goes.
        pub cd_output: Output,
        /// Where the sum (or mux) goes.
        pub sum_output: Output,
        /// A•B is the RGB dot product, broadcast to RGB (RGB portion only).
        pub ab_dot_product: bool,
        /// C•D is the RGB dot product, broadcast to RGB (RGB portion only).
        pub cd_dot_product: bool,
        /// The third output is the mux (AB if `SPARE0` alpha < ½, else CD) instead of AB + CD.
        pub mux_sum: bool,
        /// Output scale.
        pub scale: Scale,
        /// Output bias.
        pub bias: Bias,
    }
}

impl Portion {
    /// Table NV_register_combiners.5 for one portion: `A = PRIMARY_COLOR`, `B = 1 − ZERO`,
    /// C = D = `ZERO`, the sum to `SPARE0`, so the stage copies the primary colour to `SPARE0`.
    fn initial(usage: ComponentUsage) -> Self {
        use InputMapping::{UnsignedIdentity, UnsignedInvert};
        Self {
            a: Input::new(Register::PrimaryColor, UnsignedIdentity, usage),
            b: Input::new(Register::Zero, UnsignedInvert, usage),
            c: Input::new(Register::Zero, UnsignedIdentity, usage),
            d: Input::new(Register::Zero, UnsignedIdentity, usage),
            ab_output: Output::Discard,
            cd_output: Output::Discard,
            sum_output: Output::Register(Register::Spare0),
            ab_dot_product: false,
            cd_dot_product: false,
            mux_sum: false,
            scale: Scale::None,
            bias: Bias::None,
        }
    }
}

plain_data! {
    /// One general combiner stage.
    pub struct GeneralCombiner {
        /// The RGB portion (inputs with [`ComponentUsage::Rgb`] or [`ComponentUsage::Alpha`]).
        pub rgb: Portion,
        /// The alpha portion (inputs with [`ComponentUsage::Alpha`] or [`ComponentUsage::Blue`]).
        pub alpha: Portion,
    }

    /// The final combiner's inputs (`FinalCombinerInputNV`) and the colour sum clamp.
    pub struct FinalCombiner {
        /// Variable A (RGB).
        pub a: Input,
        /// Variable B (RGB).
        pub b: Input,
        /// Variable C (RGB).
        pub c: Input,
        /// Variable D (RGB).
        pub d: Input,
        /// Variable E (RGB), a factor of `E_TIMES_F_NV`.
        pub e: Input,
        /// Variable F (RGB), a factor of `E_TIMES_F_NV`.
        pub f: Input,
        /// Variable G (alpha): the output alpha.
        pub g: Input,
        /// `COLOR_SUM_CLAMP_NV`: clamp `SPARE0 + SECONDARY` to [0, 1].
        pub color_sum_clamp: bool,
    }
}

impl Default for GeneralCombiner {
    /// Table NV_register_combiners.5 (every stage starts like this).
    fn default() -> Self {
        Self { rgb: Portion::initial(ComponentUsage::Rgb), alpha: Portion::initial(ComponentUsage::Alpha) }
    }
}

impl Default for FinalCombiner {
    /// Table NV_register_combiners.6: GL's colour sum and fog, `fog·(spare0 + secondary) +
    /// (1 − fog)·fog colour`, alpha from `SPARE0`; the colour sum clamp is on.
    fn default() -> Self {
        use ComponentUsage::{Alpha, Rgb};
        use InputMapping::UnsignedIdentity as Id;
        Self {
            a: Input::new(Register::Fog, Id, Alpha),
            b: Input::new(Register::Spare0PlusSecondary, Id, Rgb),
            c: Input::new(Register::Fog, Id, Rgb),
            d: Input::new(Register::Zero, Id, Rgb),
            e: Input::new(Register::Zero, Id, Rgb),
            f: Input::new(Register::Zero, Id, Rgb),
            g: Input::new(Register::Spare0, Id, Alpha),
            color_sum_clamp: true,
        }
    }
}

/// The whole register combiner state.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct RegisterCombinerState {
    /// The active general combiner stages, in order (`NUM_GENERAL_COMBINERS_NV` = length,
    /// 1..=[`MAX_GENERAL_COMBINERS`]).
    pub general: Vec<GeneralCombiner>,
    /// The final combiner.
    pub final_combiner: FinalCombiner,
    /// `CONSTANT_COLOR0_NV` (clamped to [0, 1] when loaded).
    pub constant0: [f32; 4],
    /// `CONSTANT_COLOR1_NV` (clamped to [0, 1] when loaded).
    pub constant1: [f32; 4],
}

impl Default for RegisterCombinerState {
    /// GL's initial state: one general stage (Table 5), the final combiner of Table 6, constants 0.
    fn default() -> Self {
        Self {
            general: vec![GeneralCombiner::default()],
            final_combiner: FinalCombiner::default(),
            constant0: [0.0; 4],
            constant1: [0.0; 4],
        }
    }
}

/// The per-stamp values the registers start from.
#[derive(Clone, Copy, Debug)]
pub struct CombinerInputs<'a> {
    /// Primary colour RGBA per lane.
    pub primary: &'a [Lanes; 4],
    /// Secondary colour RGBA per lane.
    pub secondary: &'a [Lanes; 4],
    /// Fog colour RGB and the fog factor as alpha (1 when fog is disabled), for the stamp.
    pub fog: [f32; 4],
    /// Filtered texels of units 0, 1, ... (after Table NV_register_combiners.2's component
    /// mapping); missing units read as 0, units beyond [`MAX_TEXTURE_UNITS`] are ignored.
    pub textures: &'a [[Lanes; 4]],
}

/// The read/write registers after the general combiner stages, as [`evaluate_general`] returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CombinerRegisters {
    /// `PRIMARY_COLOR_NV`.
    pub primary: [Lanes; 4],
    /// `SECONDARY_COLOR_NV`.
    pub secondary: [Lanes; 4],
    /// `SPARE0_NV`.
    pub spare0: [Lanes; 4],
    /// `SPARE1_NV`.
    pub spare1: [Lanes; 4],
    /// `TEXTURE<i>_ARB`.
    pub textures: [[Lanes; 4]; MAX_TEXTURE_UNITS],
}

/// A register combiner state the specification rejects (the GL call would raise
/// [`CombinerError::gl_error`] and leave the state unchanged).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Error)]
pub enum CombinerError {
    /// `NUM_GENERAL_COMBINERS_NV` outside 1..=[`MAX_GENERAL_COMBINERS`] (INVALID_VALUE).
    #[error("{count} general combiner stages: must be 1..={max}", max = MAX_GENERAL_COMBINERS)]
    StageCount {
        /// The number of stages given.
        count: usize,
    },
    /// `TEXTURE<i>_ARB` with i ≥ [`MAX_TEXTURE_UNITS`] (INVALID_ENUM).
    #[error("{site}: texture unit {unit} does not exist (units 0..{max})", max = MAX_TEXTURE_UNITS)]
    TextureUnit {
        /// Where.
        site: Site,
        /// The unit named.
        unit: u8,
    },
    /// An input register this variable does not accept: a pseudo-register in a general combiner
    /// (INVALID_ENUM), `E_TIMES_F` or `SPARE0_PLUS_SECONDARY_COLOR` for E, F or G, or
    /// `SPARE0_PLUS_SECONDARY_COLOR` for A (INVALID_OPERATION).
    #[error("{site}: input register {register:?} is not allowed here")]
    InputRegister {
        /// Where.
        site: Site,
        /// The register.
        register: Register,
    },
    /// A component usage not allowed here (INVALID_OPERATION): RGB in an alpha portion or for G,
    /// BLUE in an RGB portion or for final A–F, ALPHA of `FOG` in a general combiner, or ALPHA or
    /// BLUE of a pseudo-register.
    #[error("{site}: component usage {usage:?} of {register:?} is not allowed here")]
    ComponentUsage {
        /// Where.
        site: Site,
        /// The register.
        register: Register,
        /// The usage.
        usage: ComponentUsage,
    },
    /// A final combiner mapping other than `UNSIGNED_IDENTITY` or `UNSIGNED_INVERT` (INVALID_ENUM).
    #[error("{site}: mapping {mapping:?} is not allowed in the final combiner")]
    FinalMapping {
        /// Where.
        site: Site,
        /// The mapping.
        mapping: InputMapping,
    },
    /// A dot product in an alpha portion (INVALID_VALUE).
    #[error("{site}: dot products exist only in the RGB portion")]
    AlphaDotProduct {
        /// Where.
        site: Site,
    },
    /// `BIAS_BY_NEGATIVE_ONE_HALF` with `SCALE_BY_ONE_HALF` or `SCALE_BY_FOUR` (INVALID_OPERATION).
    #[error("{site}: bias −½ is not allowed with scale {scale:?}")]
    ScaleBias {
        /// Where.
        site: Site,
        /// The scale.
        scale: Scale,
    },
    /// An output to a register that is not read/write (INVALID_ENUM).
    #[error("{site}: register {register:?} is not writable")]
    OutputRegister {
        /// Where.
        site: Site,
        /// The register.
        register: Register,
    },
    /// Two outputs of one portion name the same register (INVALID_OPERATION).
    #[error("{site}: two outputs write {register:?}")]
    DuplicateOutput {
        /// Where.
        site: Site,
        /// The register.
        register: Register,
    },
}

impl CombinerError {
    /// The GL error the corresponding call would generate.
    pub fn gl_error(&self) -> GlErrorCode {
        match self {
            Self::StageCount { .. } | Self::AlphaDotProduct { .. } => GlErrorCode::InvalidValue,
            Self::TextureUnit { .. } | Self::FinalMapping { .. } | Self::OutputRegister { .. } => {
                GlErrorCode::InvalidEnum
            }
            Self::InputRegister { site: Site::GeneralInput { .. }, .. } => GlErrorCode::InvalidEnum,
            Self::InputRegister { .. }
            | Self::ComponentUsage { .. }
            | Self::ScaleBias { .. }
            | Self::DuplicateOutput { .. } => GlErrorCode::InvalidOperation,
        }
    }
}

impl fmt::Display for Site {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Site::GeneralInput { stage, portion, variable } => {
                write!(f, "general combiner {stage}, {portion:?} portion, variable {variable:?}")
            }
            Site::GeneralOutput { stage, portion } => write!(f, "general combiner {stage}, {portion:?} portion output"),
            Site::FinalInput { variable } => write!(f, "final combiner variable {variable:?}"),
        }
    }
}

// ------------------------------------------------------------------------------------------------
// Validation
// ------------------------------------------------------------------------------------------------

fn is_pseudo(register: Register) -> bool {
    matches!(register, Register::Spare0PlusSecondary | Register::EfProduct)
}

fn is_writable(register: Register) -> bool {
    matches!(
        register,
        Register::PrimaryColor | Register::SecondaryColor | Register::Spare0 | Register::Spare1 | Register::Texture(_)
    )
}

fn check_texture_unit(site: Site, register: Register) -> Result<(), CombinerError> {
    match register {
        Register::Texture(unit) if unit as usize >= MAX_TEXTURE_UNITS => Err(CombinerError::TextureUnit { site, unit }),
        _ => Ok(()),
    }
}

fn validate_general_input(site: Site, portion: PortionKind, input: &Input) -> Result<(), CombinerError> {
    check_texture_unit(site, input.register)?;
    if is_pseudo(input.register) {
        return Err(CombinerError::InputRegister { site, register: input.register });
    }
    let usage_ok = match (portion, input.usage) {
        (_, ComponentUsage::Alpha) => input.register != Register::Fog,
        (PortionKind::Rgb, ComponentUsage::Rgb) | (PortionKind::Alpha, ComponentUsage::Blue) => true,
        (PortionKind::Rgb, ComponentUsage::Blue) | (PortionKind::Alpha, ComponentUsage::Rgb) => false,
    };
    if !usage_ok {
        return Err(CombinerError::ComponentUsage { site, register: input.register, usage: input.usage });
    }
    Ok(())
}

fn validate_portion(stage: usize, kind: PortionKind, portion: &Portion) -> Result<(), CombinerError> {
    let variables =
        [(Variable::A, &portion.a), (Variable::B, &portion.b), (Variable::C, &portion.c), (Variable::D, &portion.d)];
    for (variable, input) in variables {
        validate_general_input(Site::GeneralInput { stage, portion: kind, variable }, kind, input)?;
    }
    let site = Site::GeneralOutput { stage, portion: kind };
    if kind == PortionKind::Alpha && (portion.ab_dot_product || portion.cd_dot_product) {
        return Err(CombinerError::AlphaDotProduct { site });
    }
    if portion.bias == Bias::MinusOneHalf && matches!(portion.scale, Scale::ByOneHalf | Scale::ByFour) {
        return Err(CombinerError::ScaleBias { site, scale: portion.scale });
    }
    let outputs = [portion.ab_output, portion.cd_output, portion.sum_output];
    for (i, output) in outputs.iter().enumerate() {
        if let Output::Register(register) = *output {
            check_texture_unit(site, register)?;
            if !is_writable(register) {
                return Err(CombinerError::OutputRegister { site, register });
            }
            if outputs[..i].contains(output) {
                return Err(CombinerError::DuplicateOutput { site, register });
            }
        }
    }
    Ok(())
}

fn validate_final_input(variable: Variable, input: &Input) -> Result<(), CombinerError> {
    let site = Site::FinalInput { variable };
    check_texture_unit(site, input.register)?;
    let register_ok = match input.register {
        Register::EfProduct => matches!(variable, Variable::A | Variable::B | Variable::C | Variable::D),
        Register::Spare0PlusSecondary => matches!(variable, Variable::B | Variable::C | Variable::D),
        _ => true,
    };
    if !register_ok {
        return Err(CombinerError::InputRegister { site, register: input.register });
    }
    let usage_ok = match input.usage {
        ComponentUsage::Rgb => variable != Variable::G,
        ComponentUsage::Alpha => !is_pseudo(input.register),
        ComponentUsage::Blue => variable == Variable::G && !is_pseudo(input.register),
    };
    if !usage_ok {
        return Err(CombinerError::ComponentUsage { site, register: input.register, usage: input.usage });
    }
    if !matches!(input.mapping, InputMapping::UnsignedIdentity | InputMapping::UnsignedInvert) {
        return Err(CombinerError::FinalMapping { site, mapping: input.mapping });
    }
    Ok(())
}

/// Checks `state` against every error of the specification (and its 1.6 relaxation: a dot product
/// may feed a sum output). Returns the first problem, scanning stages in order (RGB portion, then
/// alpha; inputs A–D, then outputs), then the final combiner's A–G.
pub fn validate(state: &RegisterCombinerState) -> Result<(), CombinerError> {
    let count = state.general.len();
    if count == 0 || count > MAX_GENERAL_COMBINERS {
        return Err(CombinerError::StageCount { count });
    }
    for (stage, combiner) in state.general.iter().enumerate() {
        validate_portion(stage, PortionKind::Rgb, &combiner.rgb)?;
        validate_portion(stage, PortionKind::Alpha, &combiner.alpha)?;
    }
    let fc = &state.final_combiner;
    let variables = [
        (Variable::A, &fc.a),
        (Variable::B, &fc.b),
        (Variable::C, &fc.c),
        (Variable::D, &fc.d),
        (Variable::E, &fc.e),
        (Variable::F, &fc.f),
        (Variable::G, &fc.g),
    ];
    for (variable, input) in variables {
        validate_final_input(variable, input)?;
    }
    Ok(())
}

// ------------------------------------------------------------------------------------------------
// Arithmetic: f32, or exact 9-bit fixed point
// ------------------------------------------------------------------------------------------------

/// The number types of one precision: a register component, a mapped general input, a product or
/// sum of products, and a final combiner variable.
trait Arith {
    type Reg: Copy + Default;
    type In: Copy + Default;
    type Acc: Copy + Default;
    type Fin: Copy + Default;
    fn load(x: f32) -> Self::Reg;
    fn to_f32(r: Self::Reg) -> f32;
    fn map(mapping: InputMapping, r: Self::Reg) -> Self::In;
    fn mul(a: Self::In, b: Self::In) -> Self::Acc;
    fn add(a: Self::Acc, b: Self::Acc) -> Self::Acc;
    /// `(x + bias) · scale` clamped to [−1, 1] (and quantized).
    fn output(x: Self::Acc, bias: Bias, scale: Scale) -> Self::Reg;
    fn below_half(r: Self::Reg) -> bool;
    fn fin(r: Self::Reg) -> Self::Fin;
    /// `max(0, spare0) + max(0, secondary)`, clamped to [0, 1] when `clamp`.
    fn color_sum(spare0: Self::Reg, secondary: Self::Reg, clamp: bool) -> Self::Fin;
    fn fin_mul(e: Self::Fin, f: Self::Fin) -> Self::Fin;
    fn fin_map(mapping: InputMapping, v: Self::Fin) -> Self::Fin;
    /// `min(A·B + (1 − A)·C + D, 1)`.
    fn fin_rgb(a: Self::Fin, b: Self::Fin, c: Self::Fin, d: Self::Fin) -> f32;
    fn fin_alpha(g: Self::Fin) -> f32;
}

struct Float;

#[inline(always)]
fn clamp_signed(x: f32) -> f32 {
    let x = if x > -1.0 { x } else { -1.0 };
    if x < 1.0 {
        x
    } else {
        1.0
    }
}

impl Arith for Float {
    type Reg = f32;
    type In = f32;
    type Acc = f32;
    type Fin = f32;

    #[inline(always)]
    fn load(x: f32) -> f32 {
        saturate(x)
    }

    #[inline(always)]
    fn to_f32(r: f32) -> f32 {
        r
    }

    #[inline(always)]
    fn map(mapping: InputMapping, e: f32) -> f32 {
        let pos = if e > 0.0 { e } else { 0.0 };
        match mapping {
            InputMapping::UnsignedIdentity => pos,
            InputMapping::UnsignedInvert => 1.0 - saturate(e),
            InputMapping::ExpandNormal => 2.0 * pos - 1.0,
            InputMapping::ExpandNegate => -2.0 * pos + 1.0,
            InputMapping::HalfBiasNormal => pos - 0.5,
            InputMapping::HalfBiasNegate => -pos + 0.5,
            InputMapping::SignedIdentity => e,
            InputMapping::SignedNegate => -e,
        }
    }

    #[inline(always)]
    fn mul(a: f32, b: f32) -> f32 {
        a * b
    }

    #[inline(always)]
    fn add(a: f32, b: f32) -> f32 {
        a + b
    }

    #[inline(always)]
    fn output(x: f32, bias: Bias, scale: Scale) -> f32 {
        let bias = match bias {
            Bias::None => 0.0,
            Bias::MinusOneHalf => -0.5,
        };
        let scale = match scale {
            Scale::None => 1.0,
            Scale::ByTwo => 2.0,
            Scale::ByFour => 4.0,
            Scale::ByOneHalf => 0.5,
        };
        clamp_signed((x + bias) * scale)
    }

    #[inline(always)]
    fn below_half(r: f32) -> bool {
        r < 0.5
    }

    #[inline(always)]
    fn fin(r: f32) -> f32 {
        r
    }

    #[inline(always)]
    fn color_sum(spare0: f32, secondary: f32, clamp: bool) -> f32 {
        let s = spare0.max(0.0) + secondary.max(0.0);
        if clamp {
            saturate(s)
        } else {
            s
        }
    }

    #[inline(always)]
    fn fin_mul(e: f32, f: f32) -> f32 {
        e * f
    }

    #[inline(always)]
    fn fin_map(mapping: InputMapping, v: f32) -> f32 {
        match mapping {
            InputMapping::UnsignedInvert => 1.0 - saturate(v),
            _ => v.max(0.0),
        }
    }

    #[inline(always)]
    fn fin_rgb(a: f32, b: f32, c: f32, d: f32) -> f32 {
        (a * b + (1.0 - a) * c + d).min(1.0)
    }

    #[inline(always)]
    fn fin_alpha(g: f32) -> f32 {
        g
    }
}

/// Exact fixed point. A register component is k for k/255; a mapped input is in units of 1/510
/// (the half-bias mappings make half steps); products and their sums are in units of 1/510²; a
/// final combiner variable is in units of 1/255².
struct Fixed9;

/// `n / d` rounded to nearest, ties away from zero (`d > 0`).
#[inline(always)]
fn div_round(n: i64, d: i64) -> i64 {
    if n >= 0 {
        (n + d / 2) / d
    } else {
        -((-n + d / 2) / d)
    }
}

/// One in the final combiner's units.
const FIN_ONE: i64 = 255 * 255;

impl Arith for Fixed9 {
    type Reg = i32;
    type In = i32;
    type Acc = i32;
    type Fin = i64;

    #[inline(always)]
    fn load(x: f32) -> i32 {
        // Exact: c·255 is exact in f64, and round() takes ties (only c = ½) up.
        (saturate(x) as f64 * 255.0).round() as i32
    }

    #[inline(always)]
    fn to_f32(k: i32) -> f32 {
        k as f32 / 255.0
    }

    #[inline(always)]
    fn map(mapping: InputMapping, k: i32) -> i32 {
        let pos = k.max(0);
        match mapping {
            InputMapping::UnsignedIdentity => 2 * pos,
            InputMapping::UnsignedInvert => 2 * (255 - pos.min(255)),
            InputMapping::ExpandNormal => 2 * (2 * pos - 255),
            InputMapping::ExpandNegate => 2 * (255 - 2 * pos),
            InputMapping::HalfBiasNormal => 2 * pos - 255,
            InputMapping::HalfBiasNegate => 255 - 2 * pos,
            InputMapping::SignedIdentity => 2 * k,
            InputMapping::SignedNegate => -2 * k,
        }
    }

    #[inline(always)]
    fn mul(a: i32, b: i32) -> i32 {
        a * b
    }

    #[inline(always)]
    fn add(a: i32, b: i32) -> i32 {
        a + b
    }

    #[inline(always)]
    fn output(x: i32, bias: Bias, scale: Scale) -> i32 {
        // x is in units of 1/260100; the scaled value is in units of 1/520200 = 1/(2040·255).
        let bias = match bias {
            Bias::None => 0,
            Bias::MinusOneHalf => -130_050,
        };
        let twice_scale = match scale {
            Scale::None => 2,
            Scale::ByTwo => 4,
            Scale::ByFour => 8,
            Scale::ByOneHalf => 1,
        };
        let n = ((x + bias) * twice_scale).clamp(-520_200, 520_200);
        div_round(n as i64, 2040) as i32
    }

    #[inline(always)]
    fn below_half(k: i32) -> bool {
        2 * k < 255
    }

    #[inline(always)]
    fn fin(k: i32) -> i64 {
        k as i64 * 255
    }

    #[inline(always)]
    fn color_sum(spare0: i32, secondary: i32, clamp: bool) -> i64 {
        let s = (spare0.max(0) + secondary.max(0)) as i64 * 255;
        if clamp {
            s.min(FIN_ONE)
        } else {
            s
        }
    }

    #[inline(always)]
    fn fin_mul(e: i64, f: i64) -> i64 {
        // Exact: E and F come from registers, multiples of 255.
        e * f / FIN_ONE
    }

    #[inline(always)]
    fn fin_map(mapping: InputMapping, v: i64) -> i64 {
        match mapping {
            InputMapping::UnsignedInvert => FIN_ONE - v.clamp(0, FIN_ONE),
            _ => v.max(0),
        }
    }

    #[inline(always)]
    fn fin_rgb(a: i64, b: i64, c: i64, d: i64) -> f32 {
        // Units of 1/255⁴; the result k/255 is n/255³ rounded.
        let n = (a * b + (FIN_ONE - a) * c + d * FIN_ONE).min(FIN_ONE * FIN_ONE);
        div_round(n, 255 * 255 * 255) as f32 / 255.0
    }

    #[inline(always)]
    fn fin_alpha(g: i64) -> f32 {
        div_round(g, 255) as f32 / 255.0
    }
}

// ------------------------------------------------------------------------------------------------
// Evaluation
// ------------------------------------------------------------------------------------------------

const PRIMARY: usize = 0;
const SECONDARY: usize = 1;
const SPARE0: usize = 2;
const SPARE1: usize = 3;
const TEXTURE0: usize = 4;
const SLOTS: usize = TEXTURE0 + MAX_TEXTURE_UNITS;

type Vec4<R> = [[R; STAMP_LANES]; 4];

/// One fragment stamp's register set.
struct Registers<R> {
    /// The read/write registers, `rw[slot][component][lane]`.
    rw: [Vec4<R>; SLOTS],
    constant0: [R; 4],
    constant1: [R; 4],
    fog: [R; 4],
}

fn slot(register: Register) -> Option<usize> {
    match register {
        Register::PrimaryColor => Some(PRIMARY),
        Register::SecondaryColor => Some(SECONDARY),
        Register::Spare0 => Some(SPARE0),
        Register::Spare1 => Some(SPARE1),
        Register::Texture(unit) if (unit as usize) < MAX_TEXTURE_UNITS => Some(TEXTURE0 + unit as usize),
        _ => None,
    }
}

/// The register component an input reads for component `component` of its portion (3 for the
/// alpha portion and G).
#[inline(always)]
fn source_component(usage: ComponentUsage, component: usize) -> usize {
    match usage {
        ComponentUsage::Rgb => component,
        ComponentUsage::Alpha => 3,
        ComponentUsage::Blue => 2,
    }
}

impl<R: Copy + Default> Registers<R> {
    fn read(&self, register: Register, component: usize) -> [R; STAMP_LANES] {
        match register {
            Register::Constant0 => [self.constant0[component]; STAMP_LANES],
            Register::Constant1 => [self.constant1[component]; STAMP_LANES],
            Register::Fog => [self.fog[component]; STAMP_LANES],
            other => match slot(other) {
                Some(s) => self.rw[s][component],
                None => [R::default(); STAMP_LANES],
            },
        }
    }
}

fn load_vec4<A: Arith>(dst: &mut Vec4<A::Reg>, src: &[Lanes; 4]) {
    for (d, s) in dst.iter_mut().zip(src) {
        *d = s.map(A::load);
    }
}

fn load<A: Arith>(state: &RegisterCombinerState, inputs: &CombinerInputs) -> Registers<A::Reg> {
    let mut rw = [[[A::Reg::default(); STAMP_LANES]; 4]; SLOTS];
    load_vec4::<A>(&mut rw[PRIMARY], inputs.primary);
    load_vec4::<A>(&mut rw[SECONDARY], inputs.secondary);
    for (unit, texels) in inputs.textures.iter().take(MAX_TEXTURE_UNITS).enumerate() {
        load_vec4::<A>(&mut rw[TEXTURE0 + unit], texels);
    }
    rw[SPARE0][3] = rw[TEXTURE0][3];
    Registers {
        rw,
        constant0: state.constant0.map(A::load),
        constant1: state.constant1.map(A::load),
        fog: inputs.fog.map(A::load),
    }
}

fn fetch<A: Arith>(regs: &Registers<A::Reg>, input: &Input, component: usize) -> [A::In; STAMP_LANES] {
    regs.read(input.register, source_component(input.usage, component)).map(|r| A::map(input.mapping, r))
}

/// The three outputs of one portion for the components in `components`, `[ab, cd, sum]`;
/// discarded outputs are left at zero.
fn portion_outputs<A: Arith>(
    regs: &Registers<A::Reg>,
    portion: &Portion,
    components: Range<usize>,
    below_half: &[bool; STAMP_LANES],
) -> [Vec4<A::Reg>; 3] {
    let rgb = components.len() == 3;
    let mut ab = [[A::Acc::default(); STAMP_LANES]; 3];
    let mut cd = [[A::Acc::default(); STAMP_LANES]; 3];
    for (i, c) in components.clone().enumerate() {
        let (a, b) = (fetch::<A>(regs, &portion.a, c), fetch::<A>(regs, &portion.b, c));
        let (cc, d) = (fetch::<A>(regs, &portion.c, c), fetch::<A>(regs, &portion.d, c));
        for l in 0..STAMP_LANES {
            ab[i][l] = A::mul(a[l], b[l]);
            cd[i][l] = A::mul(cc[l], d[l]);
        }
    }
    for (products, dot) in [(&mut ab, portion.ab_dot_product), (&mut cd, portion.cd_dot_product)] {
        if rgb && dot {
            for l in 0..STAMP_LANES {
                let s = A::add(A::add(products[0][l], products[1][l]), products[2][l]);
                for p in products.iter_mut() {
                    p[l] = s;
                }
            }
        }
    }
    let mut out = [[[A::Reg::default(); STAMP_LANES]; 4]; 3];
    let (bias, scale) = (portion.bias, portion.scale);
    for (i, c) in components.enumerate() {
        for l in 0..STAMP_LANES {
            if portion.ab_output != Output::Discard {
                out[0][c][l] = A::output(ab[i][l], bias, scale);
            }
            if portion.cd_output != Output::Discard {
                out[1][c][l] = A::output(cd[i][l], bias, scale);
            }
            if portion.sum_output != Output::Discard {
                let sum = if !portion.mux_sum {
                    A::add(ab[i][l], cd[i][l])
                } else if below_half[l] {
                    ab[i][l]
                } else {
                    cd[i][l]
                };
                out[2][c][l] = A::output(sum, bias, scale);
            }
        }
    }
    out
}

fn general_stage<A: Arith>(regs: &mut Registers<A::Reg>, stage: &GeneralCombiner) {
    let below_half = regs.rw[SPARE0][3].map(A::below_half);
    let rgb = portion_outputs::<A>(regs, &stage.rgb, 0..3, &below_half);
    let alpha = portion_outputs::<A>(regs, &stage.alpha, 3..4, &below_half);
    for (portion, values, components) in [(&stage.rgb, &rgb, 0..3), (&stage.alpha, &alpha, 3..4)] {
        for (output, value) in [portion.ab_output, portion.cd_output, portion.sum_output].into_iter().zip(values) {
            if let Output::Register(register) = output {
                if let Some(s) = slot(register) {
                    regs.rw[s][components.clone()].copy_from_slice(&value[components.clone()]);
                }
            }
        }
    }
}

fn run_general<A: Arith>(state: &RegisterCombinerState, inputs: &CombinerInputs) -> Registers<A::Reg> {
    let mut regs = load::<A>(state, inputs);
    for stage in state.general.iter().take(MAX_GENERAL_COMBINERS) {
        general_stage::<A>(&mut regs, stage);
    }
    regs
}

/// A final combiner variable's component `component` (3 for G), mapped.
fn final_input<A: Arith>(
    regs: &Registers<A::Reg>,
    input: &Input,
    component: usize,
    clamp: bool,
    ef: Option<&[[A::Fin; STAMP_LANES]; 3]>,
) -> [A::Fin; STAMP_LANES] {
    let src = source_component(input.usage, component);
    let raw = match input.register {
        Register::EfProduct => match ef {
            Some(ef) if src < 3 => ef[src],
            _ => [A::Fin::default(); STAMP_LANES],
        },
        Register::Spare0PlusSecondary if src < 3 => {
            let (s0, sec) = (&regs.rw[SPARE0][src], &regs.rw[SECONDARY][src]);
            std::array::from_fn(|l| A::color_sum(s0[l], sec[l], clamp))
        }
        Register::Spare0PlusSecondary => [A::Fin::default(); STAMP_LANES],
        register => regs.read(register, src).map(A::fin),
    };
    raw.map(|v| A::fin_map(input.mapping, v))
}

fn final_stage<A: Arith>(regs: &Registers<A::Reg>, fc: &FinalCombiner) -> [Lanes; 4] {
    let clamp = fc.color_sum_clamp;
    let mut ef = [[A::Fin::default(); STAMP_LANES]; 3];
    for (c, ef) in ef.iter_mut().enumerate() {
        let e = final_input::<A>(regs, &fc.e, c, clamp, None);
        let f = final_input::<A>(regs, &fc.f, c, clamp, None);
        *ef = std::array::from_fn(|l| A::fin_mul(e[l], f[l]));
    }
    let mut out = [[0.0; STAMP_LANES]; 4];
    for (c, out) in out.iter_mut().take(3).enumerate() {
        let a = final_input::<A>(regs, &fc.a, c, clamp, Some(&ef));
        let b = final_input::<A>(regs, &fc.b, c, clamp, Some(&ef));
        let cc = final_input::<A>(regs, &fc.c, c, clamp, Some(&ef));
        let d = final_input::<A>(regs, &fc.d, c, clamp, Some(&ef));
        *out = std::array::from_fn(|l| A::fin_rgb(a[l], b[l], cc[l], d[l]));
    }
    out[3] = final_input::<A>(regs, &fc.g, 3, clamp, Some(&ef)).map(A::fin_alpha);
    out
}

fn registers_f32<A: Arith>(regs: &Registers<A::Reg>) -> CombinerRegisters {
    let v = |s: usize| regs.rw[s].map(|c| c.map(A::to_f32));
    CombinerRegisters {
        primary: v(PRIMARY),
        secondary: v(SECONDARY),
        spare0: v(SPARE0),
        spare1: v(SPARE1),
        textures: std::array::from_fn(|unit| v(TEXTURE0 + unit)),
    }
}

/// The final combiner output colour fcoc (RGBA per lane) of one stamp. `state` should pass
/// [`validate`]; otherwise the result is unspecified, but this never panics.
pub fn evaluate(state: &RegisterCombinerState, inputs: &CombinerInputs, precision: CombinerPrecision) -> [Lanes; 4] {
    match precision {
        CombinerPrecision::Float => final_stage::<Float>(&run_general::<Float>(state, inputs), &state.final_combiner),
        CombinerPrecision::Fixed9 => {
            final_stage::<Fixed9>(&run_general::<Fixed9>(state, inputs), &state.final_combiner)
        }
    }
}

/// The read/write registers as the final combiner receives them (after every general stage), for
/// inspection and tests; the values [`evaluate`] would combine.
pub fn evaluate_general(
    state: &RegisterCombinerState,
    inputs: &CombinerInputs,
    precision: CombinerPrecision,
) -> CombinerRegisters {
    match precision {
        CombinerPrecision::Float => registers_f32::<Float>(&run_general::<Float>(state, inputs)),
        CombinerPrecision::Fixed9 => registers_f32::<Fixed9>(&run_general::<Fixed9>(state, inputs)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ComponentUsage::{Alpha, Blue, Rgb};
    use InputMapping::*;

    const ALL_MAPPINGS: [InputMapping; 8] = [
        UnsignedIdentity,
        UnsignedInvert,
        ExpandNormal,
        ExpandNegate,
        HalfBiasNormal,
        HalfBiasNegate,
        SignedIdentity,
        SignedNegate,
    ];

    fn table4(mapping: InputMapping, e: f64) -> f64 {
        match mapping {
            UnsignedIdentity => e.max(0.0),
            UnsignedInvert => 1.0 - e.clamp(0.0, 1.0),
            ExpandNormal => 2.0 * e.max(0.0) - 1.0,
            ExpandNegate => -2.0 * e.max(0.0) + 1.0,
            HalfBiasNormal => e.max(0.0) - 0.5,
            HalfBiasNegate => -e.max(0.0) + 0.5,
            SignedIdentity => e,
            SignedNegate => -e,
        }
    }

    fn input(register: Register, mapping: InputMapping, usage: ComponentUsage) -> Input {
        Input::new(register, mapping, usage)
    }

    fn zero(usage: ComponentUsage) -> Input {
        input(Register::Zero, UnsignedIdentity, usage)
    }

    fn one(usage: ComponentUsage) -> Input {
        input(Register::Zero, UnsignedInvert, usage)
    }

    /// A portion computing `a·1` into `sum` (everything else discarded).
    fn pass(a: Input, sum: Register) -> Portion {
        let usage = if a.usage == Rgb { Rgb } else { Alpha };
        Portion {
            a,
            b: one(usage),
            c: zero(usage),
            d: zero(usage),
            ab_output: Output::Discard,
            cd_output: Output::Discard,
            sum_output: Output::Register(sum),
            ab_dot_product: false,
            cd_dot_product: false,
            mux_sum: false,
            scale: Scale::None,
            bias: Bias::None,
        }
    }

    /// A portion that writes nothing.
    fn idle(usage: ComponentUsage) -> Portion {
        Portion { sum_output: Output::Discard, ..pass(zero(usage), Register::Spare0) }
    }

    /// A final combiner that outputs D = spare0 (RGB) and G = spare0 alpha.
    fn final_spare0() -> FinalCombiner {
        FinalCombiner {
            a: zero(Rgb),
            b: zero(Rgb),
            c: zero(Rgb),
            d: input(Register::Spare0, UnsignedIdentity, Rgb),
            e: zero(Rgb),
            f: zero(Rgb),
            g: input(Register::Spare0, UnsignedIdentity, Alpha),
            color_sum_clamp: true,
        }
    }

    fn state(general: Vec<GeneralCombiner>) -> RegisterCombinerState {
        RegisterCombinerState { general, final_combiner: final_spare0(), ..Default::default() }
    }

    fn splat(c: [f32; 4]) -> [Lanes; 4] {
        c.map(|v| [v; STAMP_LANES])
    }

    /// Lane-constant primary, secondary and textures.
    struct Fixture {
        primary: [Lanes; 4],
        secondary: [Lanes; 4],
        fog: [f32; 4],
        textures: Vec<[Lanes; 4]>,
    }

    impl Fixture {
        fn new(primary: [f32; 4], secondary: [f32; 4], textures: &[[f32; 4]]) -> Self {
            Self {
                primary: splat(primary),
                secondary: splat(secondary),
                fog: [0.0; 4],
                textures: textures.iter().map(|&t| splat(t)).collect(),
            }
        }

        fn inputs(&self) -> CombinerInputs<'_> {
            CombinerInputs {
                primary: &self.primary,
                secondary: &self.secondary,
                fog: self.fog,
                textures: &self.textures,
            }
        }
    }

    fn lane0(v: &[Lanes; 4]) -> [f32; 4] {
        v.map(|c| c[0])
    }

    fn assert_close(got: [f32; 4], want: [f64; 4]) {
        for (g, w) in got.iter().zip(want) {
            assert!((*g as f64 - w).abs() < 1e-6, "got {got:?}, want {want:?}");
        }
    }

    #[test]
    fn mappings_follow_table_4() {
        for mapping in ALL_MAPPINGS {
            for k in -255..=255 {
                let e = k as f64 / 255.0;
                let want = table4(mapping, e);
                let float = Float::map(mapping, e as f32) as f64;
                assert!((float - want).abs() < 1e-6, "{mapping:?}({e}) = {float}, want {want}");
                let fixed = Fixed9::map(mapping, k) as f64 / 510.0;
                assert!((fixed - want).abs() < 1e-12, "{mapping:?}({k}/255) = {fixed}, want {want}");
            }
        }
    }

    #[test]
    fn every_mapping_through_a_stage_with_signed_registers() {
        // Stage 0 writes 2·t − 1 (signed) to spare1; stage 1 maps it with every mapping; the
        // result is read back as spare0 with evaluate_general.
        for mapping in ALL_MAPPINGS {
            for t in [0.0f32, 0.25, 0.5, 0.75, 1.0] {
                let s0 =
                    Portion { a: input(Register::Texture(0), ExpandNormal, Rgb), ..pass(zero(Rgb), Register::Spare1) };
                let s0a = Portion {
                    a: input(Register::Texture(0), ExpandNormal, Alpha),
                    ..pass(zero(Alpha), Register::Spare1)
                };
                let s1 = pass(input(Register::Spare1, mapping, Rgb), Register::Spare0);
                let s1a = pass(input(Register::Spare1, mapping, Alpha), Register::Spare0);
                let st = state(vec![GeneralCombiner { rgb: s0, alpha: s0a }, GeneralCombiner { rgb: s1, alpha: s1a }]);
                let fx = Fixture::new([0.0; 4], [0.0; 4], &[[t; 4]]);
                for precision in [CombinerPrecision::Float, CombinerPrecision::Fixed9] {
                    let loaded = match precision {
                        CombinerPrecision::Float => t as f64,
                        CombinerPrecision::Fixed9 => (t as f64 * 255.0).round() / 255.0,
                    };
                    let want = table4(mapping, 2.0 * loaded - 1.0);
                    let regs = evaluate_general(&st, &fx.inputs(), precision);
                    let tol = if precision == CombinerPrecision::Float { 1e-6 } else { 0.5 / 255.0 + 1e-6 };
                    for v in lane0(&regs.spare0) {
                        assert!((v as f64 - want).abs() <= tol, "{mapping:?} {t} {precision:?}: {v} vs {want}");
                    }
                }
            }
        }
    }

    #[test]
    fn component_usage_selects_rgb_alpha_or_blue() {
        let fx = Fixture::new([0.1, 0.2, 0.3, 0.4], [0.0; 4], &[]);
        let rgb_alpha = pass(input(Register::PrimaryColor, UnsignedIdentity, Alpha), Register::Spare0);
        let alpha_blue = pass(input(Register::PrimaryColor, UnsignedIdentity, Blue), Register::Spare0);
        let st = state(vec![GeneralCombiner { rgb: rgb_alpha, alpha: alpha_blue }]);
        assert_eq!(validate(&st), Ok(()));
        let out = evaluate(&st, &fx.inputs(), CombinerPrecision::Float);
        assert_close(lane0(&out), [0.4, 0.4, 0.4, 0.3]);
        let st = state(vec![GeneralCombiner::default()]);
        assert_close(lane0(&evaluate(&st, &fx.inputs(), CombinerPrecision::Float)), [0.1, 0.2, 0.3, 0.4]);
    }

    #[test]
    fn dot_product_broadcasts_to_rgb_and_sums() {
        // A = expand(tex0), B = expand(tex1): (2t−1)•(2u−1) for normal-map style vectors.
        let t = [0.75f32, 0.5, 1.0, 1.0];
        let u = [1.0f32, 0.25, 0.5, 1.0];
        let fx = Fixture::new([0.0; 4], [0.0; 4], &[t, u]);
        let dot: f64 = (0..3).map(|i| (2.0 * t[i] as f64 - 1.0) * (2.0 * u[i] as f64 - 1.0)).sum();
        let rgb = Portion {
            a: input(Register::Texture(0), ExpandNormal, Rgb),
            b: input(Register::Texture(1), ExpandNormal, Rgb),
            c: input(Register::Texture(0), ExpandNormal, Rgb),
            d: input(Register::Texture(1), ExpandNormal, Rgb),
            ab_output: Output::Register(Register::Spare0),
            cd_output: Output::Register(Register::Spare1),
            sum_output: Output::Register(Register::Texture(2)),
            ab_dot_product: true,
            cd_dot_product: false,
            ..pass(zero(Rgb), Register::Spare0)
        };
        let st = state(vec![GeneralCombiner { rgb, alpha: idle(Alpha) }]);
        assert_eq!(validate(&st), Ok(()));
        let regs = evaluate_general(&st, &fx.inputs(), CombinerPrecision::Float);
        let cd: Vec<f64> = (0..3).map(|i| (2.0 * t[i] as f64 - 1.0) * (2.0 * u[i] as f64 - 1.0)).collect();
        assert_close(lane0(&regs.spare0), [dot, dot, dot, 1.0]);
        assert_close(lane0(&regs.spare1), [cd[0], cd[1], cd[2], 0.0]);
        let sum = |i: usize| (dot + cd[i]).clamp(-1.0, 1.0);
        assert_close(lane0(&regs.textures[2]), [sum(0), sum(1), sum(2), 0.0]);
    }

    #[test]
    fn mux_reads_spare0_alpha_from_the_start_of_the_stage() {
        // Per lane spare0 alpha (= texture 0 alpha) alternates around ½; AB = 0.2, CD = 0.7.
        // The alpha portion overwrites spare0 alpha in the same stage, which must not matter.
        let mut tex = splat([0.0; 4]);
        for (l, a) in tex[3].iter_mut().enumerate() {
            *a = [0.25, 0.5, 127.0 / 255.0, 1.0][l % 4];
        }
        let textures = [tex];
        let (primary, secondary) = (splat([0.2, 0.2, 0.2, 0.2]), splat([0.7, 0.7, 0.7, 0.7]));
        let inputs = CombinerInputs { primary: &primary, secondary: &secondary, fog: [0.0; 4], textures: &textures };
        let mux = |usage| Portion {
            a: input(Register::PrimaryColor, UnsignedIdentity, usage),
            b: one(usage),
            c: input(Register::SecondaryColor, UnsignedIdentity, usage),
            d: one(usage),
            mux_sum: true,
            ..pass(zero(usage), Register::Spare0)
        };
        let st = state(vec![GeneralCombiner { rgb: mux(Rgb), alpha: mux(Alpha) }; 2]);
        for precision in [CombinerPrecision::Float, CombinerPrecision::Fixed9] {
            let out = evaluate(&st, &inputs, precision);
            for l in 0..STAMP_LANES {
                // Stage 0 picks by the texture alpha, stage 1 by stage 0's result.
                let first = if [0.25, 0.5, 127.0 / 255.0, 1.0][l % 4] < 0.5 { 0.2 } else { 0.7 };
                let second = if first < 0.5 { 0.2 } else { 0.7 };
                for (c, out) in out.iter().enumerate() {
                    assert!((out[l] - second).abs() < 0.003, "{precision:?} lane {l} component {c}: {}", out[l]);
                }
            }
        }
    }

    #[test]
    fn scale_bias_then_clamp() {
        let cases = [
            (Scale::None, Bias::None, 1.0, 0.0),
            (Scale::ByTwo, Bias::None, 2.0, 0.0),
            (Scale::ByFour, Bias::None, 4.0, 0.0),
            (Scale::ByOneHalf, Bias::None, 0.5, 0.0),
            (Scale::None, Bias::MinusOneHalf, 1.0, -0.5),
            (Scale::ByTwo, Bias::MinusOneHalf, 2.0, -0.5),
        ];
        for (scale, bias, s, b) in cases {
            for t in [0.0f32, 0.1, 0.3, 0.6, 0.9, 1.0] {
                let fx = Fixture::new([0.0; 4], [0.0; 4], &[[t; 4]]);
                let rgb = Portion {
                    scale,
                    bias,
                    ..pass(input(Register::Texture(0), UnsignedIdentity, Rgb), Register::Spare1)
                };
                let alpha =
                    Portion { scale, bias, ..pass(input(Register::Texture(0), SignedNegate, Alpha), Register::Spare1) };
                let st = state(vec![GeneralCombiner { rgb, alpha }]);
                assert_eq!(validate(&st), Ok(()));
                let regs = evaluate_general(&st, &fx.inputs(), CombinerPrecision::Float);
                let want = ((t as f64 + b) * s).clamp(-1.0, 1.0);
                let want_alpha = ((-t as f64 + b) * s).clamp(-1.0, 1.0);
                assert_close(lane0(&regs.spare1), [want, want, want, want_alpha]);
            }
        }
    }

    #[test]
    fn registers_are_written_after_both_portions() {
        // RGB: spare0 ← primary, spare1 ← old spare0 (0); alpha: spare0 ← old spare0 blue (0),
        // spare1 ← primary blue. The primary colour is overwritten with texture 0 by the CD output
        // of the RGB portion while the alpha portion reads its old blue.
        let fx = Fixture::new([0.1, 0.2, 0.3, 0.4], [0.0; 4], &[[0.9, 0.8, 0.7, 0.6]]);
        let rgb = Portion {
            a: input(Register::PrimaryColor, UnsignedIdentity, Rgb),
            b: one(Rgb),
            c: input(Register::Texture(0), UnsignedIdentity, Rgb),
            d: one(Rgb),
            ab_output: Output::Register(Register::Spare0),
            cd_output: Output::Register(Register::PrimaryColor),
            sum_output: Output::Discard,
            ..pass(zero(Rgb), Register::Spare0)
        };
        let alpha = Portion {
            a: input(Register::Spare0, UnsignedIdentity, Blue),
            b: one(Alpha),
            c: input(Register::PrimaryColor, UnsignedIdentity, Blue),
            d: one(Alpha),
            ab_output: Output::Register(Register::Spare0),
            cd_output: Output::Register(Register::Spare1),
            sum_output: Output::Discard,
            ..pass(zero(Alpha), Register::Spare0)
        };
        let st = state(vec![GeneralCombiner { rgb, alpha }]);
        assert_eq!(validate(&st), Ok(()));
        let regs = evaluate_general(&st, &fx.inputs(), CombinerPrecision::Float);
        assert_close(lane0(&regs.spare0), [0.1, 0.2, 0.3, 0.0]);
        assert_close(lane0(&regs.spare1), [0.0, 0.0, 0.0, 0.3]);
        assert_close(lane0(&regs.primary), [0.9, 0.8, 0.7, 0.4]);
    }

    #[test]
    fn default_state_is_gl_color_sum_and_fog() {
        let st = RegisterCombinerState::default();
        assert_eq!(validate(&st), Ok(()));
        assert_eq!(st.general.len(), 1);
        assert_eq!(st.general[0].rgb.b, input(Register::Zero, UnsignedInvert, Rgb));
        assert_eq!(st.general[0].alpha.a, input(Register::PrimaryColor, UnsignedIdentity, Alpha));
        assert_eq!(st.general[0].rgb.sum_output, Output::Register(Register::Spare0));
        assert_eq!(st.final_combiner.b.register, Register::Spare0PlusSecondary);
        assert!(st.final_combiner.color_sum_clamp);
        let mut fx = Fixture::new([0.5, 0.25, 0.75, 0.6], [0.25, 0.5, 0.5, 0.9], &[[0.3, 0.3, 0.3, 0.2]]);
        fx.fog = [0.2, 0.4, 0.8, 0.25];
        let out = evaluate(&st, &fx.inputs(), CombinerPrecision::Float);
        let f = 0.25;
        let want = |c: f64, s: f64, fog: f64| f * (c + s).min(1.0) + (1.0 - f) * fog;
        assert_close(lane0(&out), [want(0.5, 0.25, 0.2), want(0.25, 0.5, 0.4), want(0.75, 0.5, 0.8), 0.6]);
        // Without the colour sum clamp, B may reach 2; the output still saturates at 1.
        let mut st = st;
        st.final_combiner.color_sum_clamp = false;
        fx.fog = [0.0, 0.0, 0.0, 1.0];
        let out = evaluate(&st, &fx.inputs(), CombinerPrecision::Float);
        assert_close(lane0(&out), [0.75, 0.75, 1.0, 0.6]);
        st.final_combiner.b.mapping = UnsignedInvert;
        let out = evaluate(&st, &fx.inputs(), CombinerPrecision::Float);
        assert_close(lane0(&out), [0.25, 0.25, 0.0, 0.6]);
    }

    #[test]
    fn final_combiner_lerp_ef_product_and_g_blue() {
        let fx =
            Fixture::new([0.5, 0.2, 0.8, 0.1], [0.6, 0.4, 0.2, 0.3], &[[0.1, 0.3, 0.9, 0.5], [0.5, 0.5, 0.5, 0.5]]);
        let st = RegisterCombinerState {
            final_combiner: FinalCombiner {
                a: input(Register::EfProduct, UnsignedIdentity, Rgb),
                b: input(Register::Texture(0), UnsignedIdentity, Rgb),
                c: input(Register::SecondaryColor, UnsignedInvert, Rgb),
                d: input(Register::Texture(1), UnsignedIdentity, Alpha),
                e: input(Register::Spare0, UnsignedIdentity, Rgb),
                f: input(Register::Texture(1), UnsignedInvert, Rgb),
                g: input(Register::Texture(0), UnsignedInvert, Blue),
                color_sum_clamp: true,
            },
            ..Default::default()
        };
        assert_eq!(validate(&st), Ok(()));
        let out = evaluate(&st, &fx.inputs(), CombinerPrecision::Float);
        let p = [0.5, 0.2, 0.8];
        let t0 = [0.1, 0.3, 0.9];
        let sec = [0.6, 0.4, 0.2];
        let want: Vec<f64> = (0..3)
            .map(|i| {
                let a = p[i] * 0.5;
                (a * t0[i] + (1.0 - a) * (1.0 - sec[i]) + 0.5f64).min(1.0)
            })
            .collect();
        assert_close(lane0(&out), [want[0], want[1], want[2], 1.0 - 0.9]);
    }

    #[test]
    fn loads_clamp_to_unit_range_and_nan_to_zero() {
        let fx = Fixture::new([-0.5, 1.5, f32::NAN, f32::INFINITY], [0.0; 4], &[]);
        let st = state(vec![GeneralCombiner::default()]);
        for precision in [CombinerPrecision::Float, CombinerPrecision::Fixed9] {
            assert_eq!(lane0(&evaluate(&st, &fx.inputs(), precision)), [0.0, 1.0, 0.0, 1.0]);
        }
        let mut st = st;
        st.general[0].rgb.a = input(Register::Constant1, SignedIdentity, Rgb);
        st.constant1 = [-1.0, 2.0, 0.5, f32::NAN];
        assert_close(lane0(&evaluate(&st, &fx.inputs(), CombinerPrecision::Float)), [0.0, 1.0, 0.5, 1.0]);
    }

    #[test]
    fn missing_textures_read_zero_and_spare0_alpha_starts_as_texture0_alpha() {
        let st = state(vec![GeneralCombiner {
            rgb: pass(input(Register::Texture(5), UnsignedInvert, Rgb), Register::Spare1),
            alpha: idle(Alpha),
        }]);
        let fx = Fixture::new([0.0; 4], [0.0; 4], &[[0.0, 0.0, 0.0, 0.75]]);
        let regs = evaluate_general(&st, &fx.inputs(), CombinerPrecision::Float);
        assert_close(lane0(&regs.spare1), [1.0, 1.0, 1.0, 0.0]);
        assert_close(lane0(&regs.spare0), [0.0, 0.0, 0.0, 0.75]);
        let fx = Fixture::new([0.0; 4], [0.0; 4], &[]);
        assert_close(lane0(&evaluate_general(&st, &fx.inputs(), CombinerPrecision::Float).spare0), [0.0; 4]);
    }

    #[test]
    fn fixed9_quantizes_loads_and_outputs() {
        // 77/255 ×½ gives 38.5/255, a tie, rounded away from zero to 39/255.
        let k77 = 77.0 / 255.0;
        let fx = Fixture::new([k77; 4], [0.0; 4], &[]);
        let mut st = state(vec![GeneralCombiner::default()]);
        st.general[0].rgb.scale = Scale::ByOneHalf;
        st.general[0].alpha.a.mapping = HalfBiasNormal; // 77/255 − ½ = −50.5/255 → −51/255
        st.general[0].alpha.b.mapping = UnsignedInvert;
        let regs = evaluate_general(&st, &fx.inputs(), CombinerPrecision::Fixed9);
        assert_eq!(lane0(&regs.spare0), [39.0 / 255.0, 39.0 / 255.0, 39.0 / 255.0, -51.0 / 255.0]);
        let regs = evaluate_general(&st, &fx.inputs(), CombinerPrecision::Float);
        let (half, biased) = (k77 as f64 / 2.0, k77 as f64 - 0.5);
        assert_close(lane0(&regs.spare0), [half, half, half, biased]);
        // A product is rounded once, at the output: (200/255)·(100/255) = 78.43/255 → 78/255.
        let fx = Fixture::new([200.0 / 255.0; 4], [100.0 / 255.0; 4], &[]);
        let mut st = state(vec![GeneralCombiner::default()]);
        st.general[0].rgb.b = input(Register::SecondaryColor, UnsignedIdentity, Rgb);
        let out = evaluate(&st, &fx.inputs(), CombinerPrecision::Fixed9);
        assert_eq!(out[0][0], 78.0 / 255.0);
    }

    #[test]
    fn fixed9_bands_small_increments_that_float_keeps() {
        // Eight stages each add c0·c1 ≈ 0.0015 (less than half a 1/255 step) to spare0.
        let accumulate = |usage| Portion {
            a: input(Register::Spare0, SignedIdentity, usage),
            b: one(usage),
            c: input(Register::Constant0, UnsignedIdentity, usage),
            d: input(Register::Constant1, UnsignedIdentity, usage),
            ..pass(zero(usage), Register::Spare0)
        };
        let mut st = state(vec![GeneralCombiner { rgb: accumulate(Rgb), alpha: accumulate(Alpha) }; 8]);
        st.constant0 = [0.04; 4];
        st.constant1 = [0.04; 4];
        // spare0 starts as texture 0's alpha in alpha; copy it into RGB with a first stage.
        st.general[0].rgb.a = input(Register::Texture(0), UnsignedIdentity, Alpha);
        assert_eq!(validate(&st), Ok(()));
        let fx = Fixture::new([0.0; 4], [0.0; 4], &[[0.0, 0.0, 0.0, 0.5]]);
        let float = lane0(&evaluate(&st, &fx.inputs(), CombinerPrecision::Float));
        let fixed = lane0(&evaluate(&st, &fx.inputs(), CombinerPrecision::Fixed9));
        let step = 0.04f64 * 0.04;
        assert_close(float, [0.5 + 8.0 * step; 4]);
        // 0.5 loads as 128/255, and every increment (10/255)² ≈ 0.39/255 rounds away.
        assert_eq!(fixed, [128.0 / 255.0; 4]);
        assert!(float[0] - fixed[0] > 0.01);
    }

    fn expect_err(st: &RegisterCombinerState, code: GlErrorCode) -> CombinerError {
        let err = validate(st).expect_err("state should be rejected");
        assert_eq!(err.gl_error(), code, "{err}");
        assert!(!err.to_string().is_empty());
        err
    }

    #[test]
    fn validate_rejects_what_the_spec_rejects() {
        use GlErrorCode::*;
        let ok = RegisterCombinerState::default();
        assert_eq!(validate(&ok), Ok(()));

        let mut st = ok.clone();
        st.general.clear();
        assert_eq!(expect_err(&st, InvalidValue), CombinerError::StageCount { count: 0 });
        st.general = vec![GeneralCombiner::default(); 9];
        assert_eq!(expect_err(&st, InvalidValue), CombinerError::StageCount { count: 9 });
        st.general = vec![GeneralCombiner::default(); 8];
        assert_eq!(validate(&st), Ok(()));

        let edit = |f: &dyn Fn(&mut RegisterCombinerState)| {
            let mut st = ok.clone();
            st.general = vec![GeneralCombiner::default(); 2];
            f(&mut st);
            st
        };
        let site_a = Site::GeneralInput { stage: 1, portion: PortionKind::Rgb, variable: Variable::A };
        let err = expect_err(&edit(&|s| s.general[1].rgb.a.register = Register::Texture(8)), InvalidEnum);
        assert_eq!(err, CombinerError::TextureUnit { site: site_a, unit: 8 });
        assert_eq!(validate(&edit(&|s| s.general[1].rgb.a.register = Register::Texture(7))), Ok(()));
        expect_err(&edit(&|s| s.general[1].rgb.ab_output = Output::Register(Register::Texture(8))), InvalidEnum);
        expect_err(&edit(&|s| s.final_combiner.d.register = Register::Texture(200)), InvalidEnum);
        // Pseudo-registers in general combiners.
        expect_err(&edit(&|s| s.general[0].rgb.c.register = Register::EfProduct), InvalidEnum);
        expect_err(&edit(&|s| s.general[0].alpha.d.register = Register::Spare0PlusSecondary), InvalidEnum);
        // Component usages.
        expect_err(&edit(&|s| s.general[0].rgb.b.usage = Blue), InvalidOperation);
        expect_err(&edit(&|s| s.general[0].alpha.b.usage = Rgb), InvalidOperation);
        assert_eq!(validate(&edit(&|s| s.general[0].alpha.b.usage = Blue)), Ok(()));
        assert_eq!(validate(&edit(&|s| s.general[0].rgb.b.usage = Alpha)), Ok(()));
        let fog_alpha =
            |s: &mut RegisterCombinerState| s.general[0].rgb.a = input(Register::Fog, UnsignedIdentity, Alpha);
        expect_err(&edit(&fog_alpha), InvalidOperation);
        expect_err(&edit(&|s| s.general[0].alpha.a.register = Register::Fog), InvalidOperation);
        assert_eq!(validate(&edit(&|s| s.general[0].alpha.a = input(Register::Fog, SignedNegate, Blue))), Ok(()));
        assert_eq!(validate(&edit(&|s| s.general[0].rgb.a = input(Register::Fog, SignedNegate, Rgb))), Ok(()));
        // Outputs.
        expect_err(&edit(&|s| s.general[0].alpha.ab_dot_product = true), InvalidValue);
        expect_err(&edit(&|s| s.general[0].alpha.cd_dot_product = true), InvalidValue);
        for scale in [Scale::ByOneHalf, Scale::ByFour] {
            let err = expect_err(
                &edit(&|s| {
                    s.general[1].alpha.bias = Bias::MinusOneHalf;
                    s.general[1].alpha.scale = scale;
                }),
                InvalidOperation,
            );
            let site = Site::GeneralOutput { stage: 1, portion: PortionKind::Alpha };
            assert_eq!(err, CombinerError::ScaleBias { site, scale });
        }
        for scale in [Scale::None, Scale::ByTwo] {
            let st = edit(&|s| {
                s.general[1].rgb.bias = Bias::MinusOneHalf;
                s.general[1].rgb.scale = scale;
            });
            assert_eq!(validate(&st), Ok(()));
        }
        for register in [Register::Zero, Register::Constant0, Register::Constant1, Register::Fog, Register::EfProduct] {
            expect_err(&edit(&|s| s.general[0].rgb.cd_output = Output::Register(register)), InvalidEnum);
        }
        let dup = edit(&|s| s.general[0].rgb.ab_output = Output::Register(Register::Spare0));
        assert!(matches!(expect_err(&dup, InvalidOperation), CombinerError::DuplicateOutput { .. }));
        let dup = edit(&|s| {
            s.general[0].alpha.ab_output = Output::Register(Register::Texture(1));
            s.general[0].alpha.cd_output = Output::Register(Register::Texture(1));
        });
        expect_err(&dup, InvalidOperation);
        // RGB and alpha portions may write the same register; several discards are fine; a dot
        // product may feed the sum and the mux (version 1.6).
        let st = edit(&|s| {
            s.general[0].rgb.ab_output = Output::Register(Register::Spare1);
            s.general[0].alpha.ab_output = Output::Register(Register::Spare1);
            s.general[0].rgb.ab_dot_product = true;
            s.general[0].rgb.cd_dot_product = true;
            s.general[1].rgb.ab_dot_product = true;
            s.general[1].rgb.mux_sum = true;
        });
        assert_eq!(validate(&st), Ok(()));
        // Final combiner.
        for mapping in ALL_MAPPINGS.into_iter().skip(2) {
            expect_err(&edit(&|s| s.final_combiner.c.mapping = mapping), InvalidEnum);
        }
        for r in [Register::EfProduct, Register::Spare0PlusSecondary] {
            expect_err(&edit(&|s| s.final_combiner.e.register = r), InvalidOperation);
            expect_err(&edit(&|s| s.final_combiner.f.register = r), InvalidOperation);
            expect_err(&edit(&|s| s.final_combiner.g = input(r, UnsignedIdentity, Alpha)), InvalidOperation);
            expect_err(&edit(&|s| s.final_combiner.d = input(r, UnsignedIdentity, Alpha)), InvalidOperation);
            assert_eq!(validate(&edit(&|s| s.final_combiner.d = input(r, UnsignedInvert, Rgb))), Ok(()));
        }
        expect_err(&edit(&|s| s.final_combiner.a.register = Register::Spare0PlusSecondary), InvalidOperation);
        let ok_a = edit(&|s| s.final_combiner.a = input(Register::EfProduct, UnsignedInvert, Rgb));
        assert_eq!(validate(&ok_a), Ok(()));
        expect_err(&edit(&|s| s.final_combiner.g.usage = Rgb), InvalidOperation);
        expect_err(&edit(&|s| s.final_combiner.a.usage = Blue), InvalidOperation);
        assert_eq!(validate(&edit(&|s| s.final_combiner.g.usage = Blue)), Ok(()));
        assert_eq!(validate(&edit(&|s| s.final_combiner.g.register = Register::Fog)), Ok(()));
    }

    #[test]
    fn invalid_states_evaluate_without_panicking() {
        let fx = Fixture::new([0.5; 4], [0.5; 4], &[[0.5; 4]; 12]);
        let mut st = RegisterCombinerState { general: vec![], ..Default::default() };
        let check = |st: &RegisterCombinerState| {
            assert!(validate(st).is_err());
            for precision in [CombinerPrecision::Float, CombinerPrecision::Fixed9] {
                let out = evaluate(st, &fx.inputs(), precision);
                assert!(out.iter().flatten().all(|v| v.is_finite()));
            }
        };
        check(&st);
        st.general = vec![GeneralCombiner::default(); 12];
        check(&st);
        let mut g = GeneralCombiner::default();
        g.rgb.a.register = Register::Texture(250);
        g.rgb.b.register = Register::EfProduct;
        g.alpha.c.register = Register::Spare0PlusSecondary;
        g.alpha.ab_dot_product = true;
        g.rgb.ab_output = Output::Register(Register::Constant0);
        g.rgb.cd_output = Output::Register(Register::Spare0);
        g.rgb.sum_output = Output::Register(Register::Texture(99));
        g.rgb.c.usage = Blue;
        g.alpha.a.usage = Rgb;
        st.general = vec![g; 3];
        st.final_combiner.e.register = Register::EfProduct;
        st.final_combiner.g.register = Register::Spare0PlusSecondary;
        st.final_combiner.a.mapping = ExpandNegate;
        st.final_combiner.b.usage = Alpha;
        check(&st);
    }
}
