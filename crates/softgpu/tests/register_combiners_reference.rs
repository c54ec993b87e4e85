//! NV_register_combiners checked exhaustively against an independent f64 model of the extension's section 3.8.12.

// The model below shares no code with `softgpu::register_combiners`; it uses only the public types
// as data. It evaluates one lane at a time, literally as the specification reads: the register set
// of Table NV_register_combiners.1, the mappings of Table 4, the ten gcc expressions, out1–out3 with
// scale, bias and clamp, the copy of the written register set to the next stage, and fcoc.
//
// Float: the model carries, next to each f64 value, a first-order bound on how far an f32
// evaluation may have drifted from it (unit roundoff 2^-24 per rounded operation, propagated through
// products, sums, scales and clamps). Lanes are compared to within 1e-5 plus twice that bound; a
// lane whose mux decision (spare0 alpha < ½) lies within the bound of ½ is undecidable in f32 and is
// skipped (counted, and required to be rare).
//
// Fixed9: values are loaded as round(255·c)/255, and every stage output and the final combiner's
// output is rounded to the nearest k/255, ties away from zero. The model computes in f64 and
// recognises ties exactly: every value is a rational with a small denominator (at most 2040 for
// 255·out, 255³ for 255·fcoc), so a distance below 1e-9 from a half-integer is a tie. Results must
// be exactly the f32 nearest k/255.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use softgpu::register_combiners::*;
use softgpu::Lanes;

const LANES: usize = 16;
const U: f64 = 1.0 / 16_777_216.0;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    Float,
    Fixed9,
}

impl Mode {
    fn precision(self) -> CombinerPrecision {
        match self {
            Mode::Float => CombinerPrecision::Float,
            Mode::Fixed9 => CombinerPrecision::Fixed9,
        }
    }
}

/// A value and the bound on an f32 evaluation's distance from it.
#[derive(Clone, Copy, Debug)]
struct X {
    v: f64,
    e: f64,
}

const ZERO: X = X { v: 0.0, e: 0.0 };

fn exact(v: f64) -> X {
    X { v, e: 0.0 }
}

struct Model {
    mode: Mode,
    /// A mux decision was within rounding of ½ (Float).
    undecidable: bool,
}

impl Model {
    /// The result of one rounded f32 operation whose exact value is `r`, with `propagated` error
    /// from its operands.
    fn rounded(&self, r: f64, propagated: f64) -> X {
        if self.mode == Mode::Fixed9 || (propagated == 0.0 && (r as f32) as f64 == r) {
            X { v: r, e: propagated }
        } else {
            X { v: r, e: propagated + U * r.abs() }
        }
    }

    fn mul(&self, a: X, b: X) -> X {
        self.rounded(a.v * b.v, a.v.abs() * b.e + b.v.abs() * a.e + a.e * b.e)
    }

    fn add(&self, a: X, b: X) -> X {
        self.rounded(a.v + b.v, a.e + b.e)
    }

    fn affine(&self, x: X, k: f64, c: f64) -> X {
        // k·x + c with k ∈ {±1, ±2}: the multiply is exact, the add rounds.
        if c == 0.0 {
            X { v: k * x.v, e: k.abs() * x.e }
        } else {
            self.rounded(k * x.v + c, k.abs() * x.e)
        }
    }

    fn clamp(&self, x: X, lo: f64, hi: f64) -> X {
        if x.v - x.e > hi {
            exact(hi)
        } else if x.v + x.e < lo {
            exact(lo)
        } else {
            X { v: x.v.clamp(lo, hi), e: x.e }
        }
    }

    fn max0(&self, x: X) -> X {
        self.clamp(x, 0.0, f64::INFINITY)
    }

    /// Table NV_register_combiners.4.
    fn map(&self, mapping: InputMapping, e: X) -> X {
        match mapping {
            InputMapping::UnsignedIdentity => self.max0(e),
            InputMapping::UnsignedInvert => self.affine(self.clamp(e, 0.0, 1.0), -1.0, 1.0),
            InputMapping::ExpandNormal => self.affine(self.max0(e), 2.0, -1.0),
            InputMapping::ExpandNegate => self.affine(self.max0(e), -2.0, 1.0),
            InputMapping::HalfBiasNormal => self.affine(self.max0(e), 1.0, -0.5),
            InputMapping::HalfBiasNegate => self.affine(self.max0(e), -1.0, 0.5),
            InputMapping::SignedIdentity => e,
            InputMapping::SignedNegate => X { v: -e.v, e: e.e },
        }
    }

    /// A colour, texel or constant entering the register set.
    fn load(&self, x: f32) -> X {
        let c = if x.is_nan() { 0.0 } else { (x as f64).clamp(0.0, 1.0) };
        match self.mode {
            Mode::Float => exact(c),
            Mode::Fixed9 => exact((c * 255.0).round() / 255.0),
        }
    }

    /// Nearest k/255, ties away from zero, recognising exact ties.
    fn grid(&self, x: X) -> X {
        if self.mode == Mode::Float {
            return x;
        }
        let t = x.v * 255.0;
        let f = t.floor();
        let k = if (t - f - 0.5).abs() < 1e-9 {
            if t > 0.0 {
                f + 1.0
            } else {
                f
            }
        } else {
            t.round()
        };
        exact(k / 255.0)
    }

    /// max(min((x + bias)·scale, 1), −1), then the fixed-point grid.
    fn out(&self, x: X, p: &Portion) -> X {
        let biased = match p.bias {
            Bias::None => x,
            Bias::MinusOneHalf => self.affine(x, 1.0, -0.5),
        };
        let s = match p.scale {
            Scale::None => 1.0,
            Scale::ByTwo => 2.0,
            Scale::ByFour => 4.0,
            Scale::ByOneHalf => 0.5,
        };
        let scaled = X { v: biased.v * s, e: biased.e * s };
        self.grid(self.clamp(scaled, -1.0, 1.0))
    }
}

// ------------------------------------------------------------------------------------------------
// The register set of one lane
// ------------------------------------------------------------------------------------------------

/// Table NV_register_combiners.1: zero, ccc0, ccc1, fog, primary, secondary, spare0, spare1,
/// texture 0..7.
#[derive(Clone, Copy, Debug)]
struct Set([[X; 4]; 16]);

fn index(r: Register) -> Option<usize> {
    Some(match r {
        Register::Zero => 0,
        Register::Constant0 => 1,
        Register::Constant1 => 2,
        Register::Fog => 3,
        Register::PrimaryColor => 4,
        Register::SecondaryColor => 5,
        Register::Spare0 => 6,
        Register::Spare1 => 7,
        Register::Texture(i) if i < 8 => 8 + i as usize,
        _ => return None,
    })
}

fn output_index(o: Output) -> Option<usize> {
    match o {
        Output::Discard => None,
        Output::Register(r) => index(r).filter(|&i| i >= 4),
    }
}

struct Stamp {
    primary: [Lanes; 4],
    secondary: [Lanes; 4],
    fog: [f32; 4],
    textures: Vec<[Lanes; 4]>,
}

impl Stamp {
    fn inputs(&self) -> CombinerInputs<'_> {
        CombinerInputs { primary: &self.primary, secondary: &self.secondary, fog: self.fog, textures: &self.textures }
    }
}

fn initial_set(m: &Model, st: &RegisterCombinerState, stamp: &Stamp, lane: usize) -> Set {
    let mut s = Set([[ZERO; 4]; 16]);
    for c in 0..4 {
        s.0[1][c] = m.load(st.constant0[c]);
        s.0[2][c] = m.load(st.constant1[c]);
        s.0[3][c] = m.load(stamp.fog[c]);
        s.0[4][c] = m.load(stamp.primary[c][lane]);
        s.0[5][c] = m.load(stamp.secondary[c][lane]);
        for (unit, t) in stamp.textures.iter().enumerate().take(8) {
            s.0[8 + unit][c] = m.load(t[c][lane]);
        }
    }
    // "The initial value of the alpha portion of register SPARE0_NV is the alpha component of
    // texture 0"; the undefined RGB of spare0 and all of spare1 are 0 in this implementation.
    s.0[6][3] = s.0[8][3];
    s
}

/// A general combiner variable for the RGB portion (three components).
fn rgb_variable(m: &Model, set: &Set, input: &Input) -> [X; 3] {
    let reg = &set.0[index(input.register).expect("valid register")];
    let v = |c: usize| match input.usage {
        ComponentUsage::Rgb => reg[c],
        ComponentUsage::Alpha => reg[3],
        ComponentUsage::Blue => unreachable!("BLUE in the RGB portion"),
    };
    [m.map(input.mapping, v(0)), m.map(input.mapping, v(1)), m.map(input.mapping, v(2))]
}

/// A general combiner variable for the alpha portion (one component).
fn alpha_variable(m: &Model, set: &Set, input: &Input) -> X {
    let reg = &set.0[index(input.register).expect("valid register")];
    let v = match input.usage {
        ComponentUsage::Alpha => reg[3],
        ComponentUsage::Blue => reg[2],
        ComponentUsage::Rgb => unreachable!("RGB in the alpha portion"),
    };
    m.map(input.mapping, v)
}

fn mux_picks_ab(m: &mut Model, set: &Set) -> bool {
    let alpha = set.0[6][3];
    if m.mode == Mode::Float && (alpha.v - 0.5).abs() < 2.0 * alpha.e {
        m.undecidable = true;
    }
    alpha.v < 0.5
}

/// Section 3.8.12.2 for one stage: returns the register set passed to the next stage.
fn general_stage(m: &mut Model, set: &Set, gc: &GeneralCombiner) -> Set {
    let mut next = *set;
    // RGB portion.
    let p = &gc.rgb;
    let (a, b) = (rgb_variable(m, set, &p.a), rgb_variable(m, set, &p.b));
    let (c, d) = (rgb_variable(m, set, &p.c), rgb_variable(m, set, &p.d));
    let gcc1 = [m.mul(a[0], b[0]), m.mul(a[1], b[1]), m.mul(a[2], b[2])];
    let dot_ab = m.add(m.add(gcc1[0], gcc1[1]), gcc1[2]);
    let gcc2 = [dot_ab; 3];
    let gcc3 = [m.mul(c[0], d[0]), m.mul(c[1], d[1]), m.mul(c[2], d[2])];
    let dot_cd = m.add(m.add(gcc3[0], gcc3[1]), gcc3[2]);
    let gcc4 = [dot_cd; 3];
    let ab = if p.ab_dot_product { gcc2 } else { gcc1 };
    let cd = if p.cd_dot_product { gcc4 } else { gcc3 };
    let picks_ab = p.mux_sum && mux_picks_ab(m, set);
    let third: [X; 3] = std::array::from_fn(|i| {
        if !p.mux_sum {
            m.add(ab[i], cd[i]) // gcc5rgb, of the (dot) products
        } else if picks_ab {
            ab[i] // gcc6rgb
        } else {
            cd[i]
        }
    });
    let out1: [X; 3] = std::array::from_fn(|i| m.out(ab[i], p));
    let out2: [X; 3] = std::array::from_fn(|i| m.out(cd[i], p));
    let out3: [X; 3] = std::array::from_fn(|i| m.out(third[i], p));
    for (target, value) in [(p.ab_output, out1), (p.cd_output, out2), (p.sum_output, out3)] {
        if let Some(r) = output_index(target) {
            next.0[r][..3].copy_from_slice(&value);
        }
    }
    // Alpha portion.
    let q = &gc.alpha;
    let gcc1a = m.mul(alpha_variable(m, set, &q.a), alpha_variable(m, set, &q.b));
    let gcc2a = m.mul(alpha_variable(m, set, &q.c), alpha_variable(m, set, &q.d));
    let gcc3a = m.add(gcc1a, gcc2a);
    let gcc4a = if q.mux_sum && mux_picks_ab(m, set) { gcc1a } else { gcc2a };
    let outs = [m.out(gcc1a, q), m.out(gcc2a, q), m.out(if q.mux_sum { gcc4a } else { gcc3a }, q)];
    for (target, value) in [q.ab_output, q.cd_output, q.sum_output].into_iter().zip(outs) {
        if let Some(r) = output_index(target) {
            next.0[r][3] = value;
        }
    }
    next
}

/// Section 3.8.12.3: fcoc.
fn final_stage(m: &Model, set: &Set, fc: &FinalCombiner) -> [X; 4] {
    let spare0_plus_secondary: [X; 3] = std::array::from_fn(|i| {
        let s = m.add(m.max0(set.0[6][i]), m.max0(set.0[5][i]));
        if fc.color_sum_clamp {
            m.clamp(s, 0.0, 1.0)
        } else {
            s
        }
    });
    let final_map = |mapping: InputMapping, v: X| match mapping {
        InputMapping::UnsignedIdentity => m.max0(v),
        InputMapping::UnsignedInvert => m.affine(m.clamp(v, 0.0, 1.0), -1.0, 1.0),
        other => panic!("final combiner mapping {other:?}"),
    };
    let rgb_of = |input: &Input, ef: Option<[X; 3]>| -> [X; 3] {
        let raw: [X; 3] = match (input.register, input.usage) {
            (Register::EfProduct, ComponentUsage::Rgb) => ef.expect("E_TIMES_F only in A–D"),
            (Register::Spare0PlusSecondary, ComponentUsage::Rgb) => spare0_plus_secondary,
            (r, ComponentUsage::Rgb) => {
                let reg = set.0[index(r).unwrap()];
                [reg[0], reg[1], reg[2]]
            }
            (r, ComponentUsage::Alpha) => [set.0[index(r).unwrap()][3]; 3],
            (_, ComponentUsage::Blue) => panic!("BLUE for an RGB final variable"),
        };
        raw.map(|v| final_map(input.mapping, v))
    };
    let e = rgb_of(&fc.e, None);
    let f = rgb_of(&fc.f, None);
    let ef: [X; 3] = std::array::from_fn(|i| m.mul(e[i], f[i]));
    let a = rgb_of(&fc.a, Some(ef));
    let b = rgb_of(&fc.b, Some(ef));
    let c = rgb_of(&fc.c, Some(ef));
    let d = rgb_of(&fc.d, Some(ef));
    let mut fcoc = [ZERO; 4];
    for i in 0..3 {
        let ab = m.mul(a[i], b[i]);
        let iac = m.mul(m.affine(a[i], -1.0, 1.0), c[i]);
        fcoc[i] = m.grid(m.clamp(m.add(m.add(ab, iac), d[i]), f64::NEG_INFINITY, 1.0));
    }
    let g_reg = set.0[index(fc.g.register).unwrap()];
    let g = match fc.g.usage {
        ComponentUsage::Alpha => g_reg[3],
        ComponentUsage::Blue => g_reg[2],
        ComponentUsage::Rgb => panic!("RGB for G"),
    };
    fcoc[3] = m.grid(final_map(fc.g.mapping, g));
    fcoc
}

struct LaneResult {
    set: Set,
    fcoc: [X; 4],
    undecidable: bool,
}

fn reference_lane(mode: Mode, st: &RegisterCombinerState, stamp: &Stamp, lane: usize) -> LaneResult {
    let mut m = Model { mode, undecidable: false };
    let mut set = initial_set(&m, st, stamp, lane);
    for gc in &st.general {
        set = general_stage(&mut m, &set, gc);
    }
    let fcoc = final_stage(&m, &set, &st.final_combiner);
    LaneResult { set, fcoc, undecidable: m.undecidable }
}

// ------------------------------------------------------------------------------------------------
// The rules of the Errors section, independently
// ------------------------------------------------------------------------------------------------

fn texture_ok(r: Register) -> bool {
    !matches!(r, Register::Texture(i) if i >= 8)
}

fn general_input_ok(rgb_portion: bool, i: &Input) -> bool {
    let accepted = texture_ok(i.register) && !matches!(i.register, Register::EfProduct | Register::Spare0PlusSecondary);
    let usage = match i.usage {
        ComponentUsage::Rgb => rgb_portion,
        ComponentUsage::Blue => !rgb_portion,
        ComponentUsage::Alpha => i.register != Register::Fog,
    };
    accepted && usage
}

fn portion_ok(rgb_portion: bool, p: &Portion) -> bool {
    let inputs = [&p.a, &p.b, &p.c, &p.d].iter().all(|i| general_input_ok(rgb_portion, i));
    let dots = rgb_portion || !(p.ab_dot_product || p.cd_dot_product);
    let scale_bias = !(p.bias == Bias::MinusOneHalf && matches!(p.scale, Scale::ByOneHalf | Scale::ByFour));
    let named: Vec<Register> = [p.ab_output, p.cd_output, p.sum_output]
        .iter()
        .filter_map(|o| match o {
            Output::Discard => None,
            Output::Register(r) => Some(*r),
        })
        .collect();
    let writable = named.iter().all(|r| {
        texture_ok(*r)
            && matches!(
                r,
                Register::PrimaryColor
                    | Register::SecondaryColor
                    | Register::Spare0
                    | Register::Spare1
                    | Register::Texture(_)
            )
    });
    let unique = (0..named.len()).all(|i| !named[i + 1..].contains(&named[i]));
    inputs && dots && scale_bias && writable && unique
}

fn final_input_ok(variable: char, i: &Input) -> bool {
    let pseudo = matches!(i.register, Register::EfProduct | Register::Spare0PlusSecondary);
    let mapping = matches!(i.mapping, InputMapping::UnsignedIdentity | InputMapping::UnsignedInvert);
    let register = match i.register {
        Register::EfProduct => "ABCD".contains(variable),
        Register::Spare0PlusSecondary => "BCD".contains(variable),
        r => texture_ok(r),
    };
    let usage = match i.usage {
        ComponentUsage::Rgb => variable != 'G',
        ComponentUsage::Alpha => !pseudo,
        ComponentUsage::Blue => variable == 'G' && !pseudo,
    };
    mapping && register && usage
}

fn reference_valid(st: &RegisterCombinerState) -> bool {
    let fc = &st.final_combiner;
    (1..=8).contains(&st.general.len())
        && st.general.iter().all(|g| portion_ok(true, &g.rgb) && portion_ok(false, &g.alpha))
        && [('A', &fc.a), ('B', &fc.b), ('C', &fc.c), ('D', &fc.d), ('E', &fc.e), ('F', &fc.f), ('G', &fc.g)]
            .iter()
            .all(|(v, i)| final_input_ok(*v, i))
}

// ------------------------------------------------------------------------------------------------
// Random states and stamps
// ------------------------------------------------------------------------------------------------

const MAPPINGS: [InputMapping; 8] = [
    InputMapping::UnsignedIdentity,
    InputMapping::UnsignedInvert,
    InputMapping::ExpandNormal,
    InputMapping::ExpandNegate,
    InputMapping::HalfBiasNormal,
    InputMapping::HalfBiasNegate,
    InputMapping::SignedIdentity,
    InputMapping::SignedNegate,
];
const FINAL_MAPPINGS: [InputMapping; 2] = [InputMapping::UnsignedIdentity, InputMapping::UnsignedInvert];
const USAGES: [ComponentUsage; 3] = [ComponentUsage::Rgb, ComponentUsage::Alpha, ComponentUsage::Blue];
const SCALES: [Scale; 4] = [Scale::None, Scale::ByTwo, Scale::ByFour, Scale::ByOneHalf];
const BIASES: [Bias; 2] = [Bias::None, Bias::MinusOneHalf];

/// Every register a general combiner input may read.
fn sources() -> Vec<Register> {
    let mut v = vec![
        Register::Zero,
        Register::Constant0,
        Register::Constant1,
        Register::Fog,
        Register::PrimaryColor,
        Register::SecondaryColor,
        Register::Spare0,
        Register::Spare1,
    ];
    v.extend((0..8).map(Register::Texture));
    v
}

fn writable() -> Vec<Register> {
    let mut v = vec![Register::PrimaryColor, Register::SecondaryColor, Register::Spare0, Register::Spare1];
    v.extend((0..8).map(Register::Texture));
    v
}

fn pick<T: Copy>(rng: &mut ChaCha8Rng, items: &[T]) -> T {
    items[rng.gen_range(0..items.len())]
}

fn random_value(rng: &mut ChaCha8Rng) -> f32 {
    const SPECIAL: [f32; 16] = [
        0.0,
        1.0,
        0.5,
        0.25,
        0.75,
        1.0 / 255.0,
        127.0 / 255.0,
        128.0 / 255.0,
        254.0 / 255.0,
        0.3,
        0.1,
        0.9,
        -0.5,
        1.5,
        0.001,
        0.999,
    ];
    match rng.gen_range(0..100) {
        0 => f32::NAN,
        1..=40 => pick(rng, &SPECIAL),
        _ => rng.gen::<f32>(),
    }
}

fn random_color(rng: &mut ChaCha8Rng) -> [f32; 4] {
    std::array::from_fn(|_| random_value(rng))
}

fn random_lanes(rng: &mut ChaCha8Rng) -> [Lanes; 4] {
    std::array::from_fn(|_| std::array::from_fn(|_| random_value(rng)))
}

fn random_stamp(rng: &mut ChaCha8Rng) -> Stamp {
    let units = if rng.gen_bool(0.8) { 8 } else { rng.gen_range(0..8) };
    Stamp {
        primary: random_lanes(rng),
        secondary: random_lanes(rng),
        fog: random_color(rng),
        textures: (0..units).map(|_| random_lanes(rng)).collect(),
    }
}

fn random_general_input(rng: &mut ChaCha8Rng, rgb_portion: bool) -> Input {
    loop {
        let register = pick(rng, &sources());
        let usage = if rgb_portion {
            pick(rng, &[ComponentUsage::Rgb, ComponentUsage::Alpha])
        } else {
            pick(rng, &[ComponentUsage::Alpha, ComponentUsage::Blue])
        };
        if register == Register::Fog && usage == ComponentUsage::Alpha {
            continue;
        }
        return Input { register, mapping: pick(rng, &MAPPINGS), usage };
    }
}

/// Three distinct outputs; each is discarded with probability `discard`.
fn random_outputs(rng: &mut ChaCha8Rng, discard: f64) -> [Output; 3] {
    let mut free = writable();
    std::array::from_fn(|_| {
        if rng.gen_bool(discard) {
            Output::Discard
        } else {
            let r = free.remove(rng.gen_range(0..free.len()));
            Output::Register(r)
        }
    })
}

fn random_portion(rng: &mut ChaCha8Rng, rgb_portion: bool) -> Portion {
    let scale = pick(rng, &SCALES);
    let bias = if matches!(scale, Scale::ByOneHalf | Scale::ByFour) { Bias::None } else { pick(rng, &BIASES) };
    let [ab_output, cd_output, sum_output] = random_outputs(rng, 0.25);
    Portion {
        a: random_general_input(rng, rgb_portion),
        b: random_general_input(rng, rgb_portion),
        c: random_general_input(rng, rgb_portion),
        d: random_general_input(rng, rgb_portion),
        ab_output,
        cd_output,
        sum_output,
        ab_dot_product: rgb_portion && rng.gen_bool(0.3),
        cd_dot_product: rgb_portion && rng.gen_bool(0.3),
        mux_sum: rng.gen_bool(0.3),
        scale,
        bias,
    }
}

fn random_general(rng: &mut ChaCha8Rng) -> GeneralCombiner {
    GeneralCombiner { rgb: random_portion(rng, true), alpha: random_portion(rng, false) }
}

fn random_final_input(rng: &mut ChaCha8Rng, variable: char) -> Input {
    let mut registers = sources();
    if "ABCD".contains(variable) {
        registers.push(Register::EfProduct);
    }
    if "BCD".contains(variable) {
        registers.push(Register::Spare0PlusSecondary);
    }
    let register = pick(rng, &registers);
    let usage = match (variable, register) {
        ('G', _) => pick(rng, &[ComponentUsage::Alpha, ComponentUsage::Blue]),
        (_, Register::EfProduct | Register::Spare0PlusSecondary) => ComponentUsage::Rgb,
        _ => pick(rng, &[ComponentUsage::Rgb, ComponentUsage::Alpha]),
    };
    Input { register, mapping: pick(rng, &FINAL_MAPPINGS), usage }
}

fn random_final(rng: &mut ChaCha8Rng) -> FinalCombiner {
    FinalCombiner {
        a: random_final_input(rng, 'A'),
        b: random_final_input(rng, 'B'),
        c: random_final_input(rng, 'C'),
        d: random_final_input(rng, 'D'),
        e: random_final_input(rng, 'E'),
        f: random_final_input(rng, 'F'),
        g: random_final_input(rng, 'G'),
        color_sum_clamp: rng.gen_bool(0.5),
    }
}

fn random_state(rng: &mut ChaCha8Rng, stages: usize) -> RegisterCombinerState {
    RegisterCombinerState {
        general: (0..stages).map(|_| random_general(rng)).collect(),
        final_combiner: random_final(rng),
        constant0: random_color(rng),
        constant1: random_color(rng),
    }
}

fn one(usage: ComponentUsage) -> Input {
    Input { register: Register::Zero, mapping: InputMapping::UnsignedInvert, usage }
}

fn tex(unit: u8, mapping: InputMapping, usage: ComponentUsage) -> Input {
    Input { register: Register::Texture(unit), mapping, usage }
}

/// A first stage that fills spare0, spare1 and the secondary colour with signed values:
/// 2·t0 − 1, 1 − 2·t1 and their sum (RGB and alpha), so later stages read every sign.
fn signed_prep_stage() -> GeneralCombiner {
    use ComponentUsage::{Alpha, Rgb};
    use InputMapping::{ExpandNegate, ExpandNormal};
    let portion = |usage| Portion {
        a: tex(0, ExpandNormal, usage),
        b: one(usage),
        c: tex(1, ExpandNegate, usage),
        d: one(usage),
        ab_output: Output::Register(Register::Spare0),
        cd_output: Output::Register(Register::Spare1),
        sum_output: Output::Register(Register::SecondaryColor),
        ab_dot_product: false,
        cd_dot_product: false,
        mux_sum: false,
        scale: Scale::None,
        bias: Bias::None,
    };
    GeneralCombiner { rgb: portion(Rgb), alpha: portion(Alpha) }
}

// ------------------------------------------------------------------------------------------------
// Comparison
// ------------------------------------------------------------------------------------------------

#[derive(Default, Debug)]
struct Stats {
    lanes: usize,
    undecidable: usize,
    /// Values whose f32 error bound exceeded the fixed 1e-5.
    loose: usize,
    /// Values more than 1e-5 from the model (each within its bound).
    beyond: usize,
    /// Largest |f32 − model| seen.
    max_diff: f64,
    values: usize,
}

fn check_value(mode: Mode, got: f32, want: X, what: &dyn Fn() -> String, stats: &mut Stats) {
    stats.values += 1;
    match mode {
        Mode::Float => {
            let tol = 1e-5 + 2.0 * want.e;
            if 2.0 * want.e > 1e-5 {
                stats.loose += 1;
            }
            let diff = (got as f64 - want.v).abs();
            stats.max_diff = stats.max_diff.max(diff);
            if diff > 1e-5 {
                stats.beyond += 1;
            }
            assert!(diff <= tol, "{}: got {got}, want {} (±{tol})", what(), want.v);
        }
        Mode::Fixed9 => {
            let k = (want.v * 255.0).round();
            assert!((want.v * 255.0 - k).abs() < 1e-6, "model value off the grid");
            let on_grid = (k / 255.0) as f32;
            assert!(got == on_grid, "{}: got {got} ({}·255), want {k}/255", what(), got as f64 * 255.0);
        }
    }
}

/// Evaluates `st` on `stamp` and compares every register the final combiner receives and fcoc.
fn compare(mode: Mode, st: &RegisterCombinerState, stamp: &Stamp, stats: &mut Stats) {
    assert_eq!(validate(st), Ok(()), "{st:#?}");
    let regs = evaluate_general(st, &stamp.inputs(), mode.precision());
    let fcoc = evaluate(st, &stamp.inputs(), mode.precision());
    let mut named: Vec<(&str, usize, &[Lanes; 4])> = vec![
        ("primary", 4, &regs.primary),
        ("secondary", 5, &regs.secondary),
        ("spare0", 6, &regs.spare0),
        ("spare1", 7, &regs.spare1),
    ];
    for (unit, t) in regs.textures.iter().enumerate() {
        named.push(("texture", 8 + unit, t));
    }
    for lane in 0..LANES {
        stats.lanes += 1;
        let r = reference_lane(mode, st, stamp, lane);
        if r.undecidable {
            stats.undecidable += 1;
            continue;
        }
        for &(name, i, got) in &named {
            for (c, (got, want)) in got.iter().zip(r.set.0[i]).enumerate() {
                let what = || format!("{mode:?} lane {lane} {name} (set index {i}) component {c}\nstate {st:#?}");
                check_value(mode, got[lane], want, &what, stats);
            }
        }
        for (c, (got, want)) in fcoc.iter().zip(r.fcoc).enumerate() {
            let what = || format!("{mode:?} lane {lane} fcoc component {c}\nstate {st:#?}");
            check_value(mode, got[lane], want, &what, stats);
        }
    }
}

fn report(test: &str, stats: &Stats) {
    eprintln!(
        "{test}: {} lanes, {} values compared; {} lanes with an undecidable f32 mux skipped; {} values had an \
         f32 error bound above 1e-5, {} differed by more; largest difference {:.3e}",
        stats.lanes, stats.values, stats.undecidable, stats.loose, stats.beyond, stats.max_diff
    );
    assert!(stats.undecidable * 200 <= stats.lanes, "too many undecidable lanes: {stats:?}");
}

// ------------------------------------------------------------------------------------------------
// Tests
// ------------------------------------------------------------------------------------------------

#[test]
fn general_inputs_every_register_mapping_and_usage() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_0001);
    let mut stats = Stats::default();
    let mut configurations = 0;
    for mode in [Mode::Float, Mode::Fixed9] {
        for rgb_portion in [true, false] {
            for variable in 0..4 {
                for mapping in MAPPINGS {
                    for usage in USAGES {
                        for register in sources() {
                            let tested = Input { register, mapping, usage };
                            let mut portion = random_portion(&mut rng, rgb_portion);
                            let [ab_output, cd_output, sum_output] = random_outputs(&mut rng, 0.0);
                            portion.ab_output = ab_output;
                            portion.cd_output = cd_output;
                            portion.sum_output = sum_output;
                            let partner_usage = if rgb_portion { ComponentUsage::Rgb } else { ComponentUsage::Alpha };
                            let vars = [&mut portion.a, &mut portion.b, &mut portion.c, &mut portion.d];
                            let [a, b, c, d] = vars;
                            match variable {
                                0 => (*a, *b) = (tested, one(partner_usage)),
                                1 => (*b, *a) = (tested, one(partner_usage)),
                                2 => (*c, *d) = (tested, one(partner_usage)),
                                _ => (*d, *c) = (tested, one(partner_usage)),
                            }
                            let mut stage = random_general(&mut rng);
                            if rgb_portion {
                                stage.rgb = portion;
                            } else {
                                stage.alpha = portion;
                            }
                            let mut st = random_state(&mut rng, 1);
                            st.general = vec![signed_prep_stage(), stage];
                            if !general_input_ok(rgb_portion, &tested) {
                                assert!(validate(&st).is_err(), "accepted {tested:?} in the {rgb_portion} portion");
                                continue;
                            }
                            configurations += 1;
                            for _ in 0..2 {
                                compare(mode, &st, &random_stamp(&mut rng), &mut stats);
                            }
                        }
                    }
                }
            }
        }
    }
    // 2 modes × [RGB portion: (16 + 15) registers·usages, alpha portion: (15 + 16)] × 4 × 8.
    assert_eq!(configurations, 2 * (31 + 31) * 4 * 8);
    report("general_inputs_every_register_mapping_and_usage", &stats);
}

#[test]
fn general_outputs_every_scale_bias_dot_mux_and_destination() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_0002);
    let mut stats = Stats::default();
    let (mut valid, mut rejected) = (0, 0);
    for mode in [Mode::Float, Mode::Fixed9] {
        for rgb_portion in [true, false] {
            for scale in SCALES {
                for bias in BIASES {
                    for ab_dot in [false, true] {
                        for cd_dot in [false, true] {
                            for mux in [false, true] {
                                for written in 0..8u32 {
                                    let mut portion = random_portion(&mut rng, rgb_portion);
                                    let outs = random_outputs(&mut rng, 0.0);
                                    let out =
                                        |i: usize| if written & (1 << i) != 0 { outs[i] } else { Output::Discard };
                                    (portion.ab_output, portion.cd_output, portion.sum_output) =
                                        (out(0), out(1), out(2));
                                    (portion.scale, portion.bias) = (scale, bias);
                                    (portion.ab_dot_product, portion.cd_dot_product, portion.mux_sum) =
                                        (ab_dot, cd_dot, mux);
                                    let mut stage = random_general(&mut rng);
                                    if rgb_portion {
                                        stage.rgb = portion;
                                    } else {
                                        stage.alpha = portion;
                                    }
                                    let mut st = random_state(&mut rng, 1);
                                    st.general = vec![signed_prep_stage(), stage, random_general(&mut rng)];
                                    let allowed = !(bias == Bias::MinusOneHalf
                                        && matches!(scale, Scale::ByOneHalf | Scale::ByFour))
                                        && (rgb_portion || !(ab_dot || cd_dot));
                                    if !allowed {
                                        assert!(validate(&st).is_err());
                                        rejected += 1;
                                        continue;
                                    }
                                    valid += 1;
                                    for _ in 0..3 {
                                        compare(mode, &st, &random_stamp(&mut rng), &mut stats);
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    // Per mode: RGB 6 valid scale·bias × 8 flag sets × 8; alpha 6 × 2 × 8 (dots rejected).
    assert_eq!(valid, 2 * (6 * 8 * 8 + 6 * 2 * 8));
    assert_eq!(valid + rejected, 2 * 2 * 8 * 8 * 8);
    report("general_outputs_every_scale_bias_dot_mux_and_destination", &stats);
}

#[test]
fn final_combiner_every_variable_register_mapping_and_usage() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_0003);
    let mut stats = Stats::default();
    let (mut valid, mut rejected) = (0, 0);
    let mut registers = sources();
    registers.extend([Register::EfProduct, Register::Spare0PlusSecondary]);
    for mode in [Mode::Float, Mode::Fixed9] {
        for variable in "ABCDEFG".chars() {
            for &register in &registers {
                for mapping in MAPPINGS {
                    for usage in USAGES {
                        for clamp in [false, true] {
                            let mut st = random_state(&mut rng, 2);
                            st.general[0] = signed_prep_stage();
                            let fc = &mut st.final_combiner;
                            fc.color_sum_clamp = clamp;
                            let slot = match variable {
                                'A' => &mut fc.a,
                                'B' => &mut fc.b,
                                'C' => &mut fc.c,
                                'D' => &mut fc.d,
                                'E' => &mut fc.e,
                                'F' => &mut fc.f,
                                _ => &mut fc.g,
                            };
                            *slot = Input { register, mapping, usage };
                            if !reference_valid(&st) {
                                assert!(
                                    validate(&st).is_err(),
                                    "accepted final {variable} = {:?}",
                                    slot_of(&st, variable)
                                );
                                rejected += 1;
                                continue;
                            }
                            valid += 1;
                            for _ in 0..2 {
                                compare(mode, &st, &random_stamp(&mut rng), &mut stats);
                            }
                        }
                    }
                }
            }
        }
    }
    // Valid per mode and clamp setting, × 2 unsigned mappings: A 16·2 + EF; B, C, D 16·2 + 2;
    // E, F 16·2; G 16·2 (ALPHA or BLUE).
    let per = (32 + 1) + 3 * (32 + 2) + 2 * 32 + 32;
    assert_eq!(valid, 2 * 2 * 2 * per);
    assert_eq!(valid + rejected, 2 * 7 * 18 * 8 * 3 * 2);
    report("final_combiner_every_variable_register_mapping_and_usage", &stats);
}

fn slot_of(st: &RegisterCombinerState, variable: char) -> Input {
    let fc = &st.final_combiner;
    match variable {
        'A' => fc.a,
        'B' => fc.b,
        'C' => fc.c,
        'D' => fc.d,
        'E' => fc.e,
        'F' => fc.f,
        _ => fc.g,
    }
}

#[test]
fn random_chains_of_one_to_eight_stages() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_0004);
    for mode in [Mode::Float, Mode::Fixed9] {
        let mut stats = Stats::default();
        for i in 0..4000 {
            let st = random_state(&mut rng, 1 + i % 8);
            compare(mode, &st, &random_stamp(&mut rng), &mut stats);
        }
        report(&format!("random_chains_of_one_to_eight_stages ({mode:?})"), &stats);
    }
}

#[test]
fn validation_agrees_with_the_errors_section() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_0005);
    let mut all_registers = sources();
    all_registers.extend([
        Register::EfProduct,
        Register::Spare0PlusSecondary,
        Register::Texture(8),
        Register::Texture(11),
    ]);
    let (mut valid, mut invalid) = (0, 0);
    for _ in 0..20_000 {
        let stages = if rng.gen_bool(0.05) { pick(&mut rng, &[0, 9, 10]) } else { rng.gen_range(1..=8) };
        let mut st = random_state(&mut rng, stages);
        // Mutate a few fields to arbitrary values (possibly invalid).
        for _ in 0..rng.gen_range(0..3) {
            let input = Input {
                register: pick(&mut rng, &all_registers),
                mapping: pick(&mut rng, &MAPPINGS),
                usage: pick(&mut rng, &USAGES),
            };
            let output =
                if rng.gen_bool(0.2) { Output::Discard } else { Output::Register(pick(&mut rng, &all_registers)) };
            let fc = &mut st.final_combiner;
            match (rng.gen_range(0..10), st.general.len()) {
                (0, _) => fc.a = input,
                (1, _) => fc.b = input,
                (2, _) => fc.e = input,
                (3, _) => fc.g = input,
                (_, 0) => {}
                (k, n) => {
                    let g = &mut st.general[rng.gen_range(0..n)];
                    let p = if rng.gen_bool(0.5) { &mut g.rgb } else { &mut g.alpha };
                    match k {
                        4 => p.a = input,
                        5 => p.d = input,
                        6 => p.cd_output = output,
                        7 => p.sum_output = output,
                        8 => (p.ab_dot_product, p.cd_dot_product) = (rng.gen_bool(0.5), rng.gen_bool(0.5)),
                        _ => (p.scale, p.bias) = (pick(&mut rng, &SCALES), pick(&mut rng, &BIASES)),
                    }
                }
            }
        }
        let want = reference_valid(&st);
        let got = validate(&st);
        assert_eq!(got.is_ok(), want, "{got:?} for {st:#?}");
        if want {
            valid += 1;
        } else {
            invalid += 1;
        }
    }
    eprintln!("validation_agrees_with_the_errors_section: {valid} valid, {invalid} invalid states");
    assert!(valid > 5000 && invalid > 5000);
}

#[test]
fn default_state_is_tables_5_and_6() {
    use ComponentUsage::{Alpha, Rgb};
    use InputMapping::{UnsignedIdentity as Id, UnsignedInvert as Inv};
    let inp = |register, mapping, usage| Input { register, mapping, usage };
    let portion = |u| Portion {
        a: inp(Register::PrimaryColor, Id, u),
        b: inp(Register::Zero, Inv, u),
        c: inp(Register::Zero, Id, u),
        d: inp(Register::Zero, Id, u),
        ab_output: Output::Discard,
        cd_output: Output::Discard,
        sum_output: Output::Register(Register::Spare0),
        ab_dot_product: false,
        cd_dot_product: false,
        mux_sum: false,
        scale: Scale::None,
        bias: Bias::None,
    };
    let want = RegisterCombinerState {
        general: vec![GeneralCombiner { rgb: portion(Rgb), alpha: portion(Alpha) }],
        final_combiner: FinalCombiner {
            a: inp(Register::Fog, Id, Alpha),
            b: inp(Register::Spare0PlusSecondary, Id, Rgb),
            c: inp(Register::Fog, Id, Rgb),
            d: inp(Register::Zero, Id, Rgb),
            e: inp(Register::Zero, Id, Rgb),
            f: inp(Register::Zero, Id, Rgb),
            g: inp(Register::Spare0, Id, Alpha),
            color_sum_clamp: true,
        },
        constant0: [0.0; 4],
        constant1: [0.0; 4],
    };
    assert_eq!(RegisterCombinerState::default(), want);
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_0006);
    let mut stats = Stats::default();
    for mode in [Mode::Float, Mode::Fixed9] {
        for _ in 0..64 {
            compare(mode, &want, &random_stamp(&mut rng), &mut stats);
        }
    }
    report("default_state_is_tables_5_and_6", &stats);
}
