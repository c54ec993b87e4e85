//! The `register-combiners` built-in scene: NV_register_combiners configurations from the
//! lecture (DOT3 diffuse and specular bump lighting, mux, signed arithmetic, the final
//! combiner's lerp) over a normal map and a colour texture, in f32 and in 9-bit fixed point.

use softgpu::register_combiners::{
    Bias, CombinerPrecision, ComponentUsage, FinalCombiner, GeneralCombiner, Input, InputMapping, Output, Portion,
    Register, RegisterCombinerState, Scale,
};
use softgpu::RegisterCombiners;

use crate::case_grid::case_grid;
use crate::{Scene, Step};

use ComponentUsage::{Alpha, Rgb};
use InputMapping::{ExpandNormal, HalfBiasNormal, SignedIdentity, SignedNegate, UnsignedIdentity, UnsignedInvert};

fn one(usage: ComponentUsage) -> Input {
    Input::new(Register::Zero, UnsignedInvert, usage)
}

fn zero(usage: ComponentUsage) -> Input {
    Input::new(Register::Zero, UnsignedIdentity, usage)
}

/// A portion computing `a·b + c·d` into `sum` (no other outputs).
fn sum(a: Input, b: Input, c: Input, d: Input, out: Register) -> Portion {
    Portion {
        a,
        b,
        c,
        d,
        ab_output: Output::Discard,
        cd_output: Output::Discard,
        sum_output: Output::Register(out),
        ab_dot_product: false,
        cd_dot_product: false,
        mux_sum: false,
        scale: Scale::None,
        bias: Bias::None,
    }
}

/// A portion writing the dot product a•b to `out`.
fn dot(a: Input, b: Input, out: Register) -> Portion {
    Portion {
        ab_output: Output::Register(out),
        sum_output: Output::Discard,
        ab_dot_product: true,
        ..sum(a, b, zero(Rgb), zero(Rgb), Register::Spare1)
    }
}

/// The alpha portion that keeps SPARE0's alpha at 1.
fn alpha_one() -> Portion {
    sum(one(Alpha), one(Alpha), zero(Alpha), zero(Alpha), Register::Spare0)
}

/// The final combiner that outputs `E·F` (A = B = C = 0, D = EF) with alpha 1.
fn final_ef(e: Input, f: Input) -> FinalCombiner {
    FinalCombiner {
        a: zero(Rgb),
        b: zero(Rgb),
        c: zero(Rgb),
        d: Input::new(Register::EfProduct, UnsignedIdentity, Rgb),
        e,
        f,
        g: one(Alpha),
        color_sum_clamp: true,
    }
}

fn state(general: Vec<GeneralCombiner>, final_combiner: FinalCombiner) -> RegisterCombinerState {
    RegisterCombinerState {
        general,
        final_combiner,
        constant0: [0.65, 0.75, 0.9, 1.0],
        constant1: [0.5, 0.6, 1.0, 1.0],
    }
}

/// The named configurations shown, in order.
fn configurations() -> Vec<(&'static str, RegisterCombinerState, CombinerPrecision)> {
    let tex0 = |m: InputMapping| Input::new(Register::Texture(0), m, Rgb);
    let tex1 = Input::new(Register::Texture(1), UnsignedIdentity, Rgb);
    let spare0 = |m: InputMapping| Input::new(Register::Spare0, m, Rgb);
    // N·L with N from the normal map and L in constant 0, both expanded, then times the colour.
    let diffuse = state(
        vec![GeneralCombiner {
            rgb: dot(tex0(ExpandNormal), Input::new(Register::Constant0, ExpandNormal, Rgb), Register::Spare0),
            alpha: alpha_one(),
        }],
        final_ef(spare0(UnsignedIdentity), tex1),
    );
    // (N·H)^8 by repeated squaring through the stages.
    let square = GeneralCombiner {
        rgb: sum(spare0(SignedIdentity), spare0(SignedIdentity), zero(Rgb), zero(Rgb), Register::Spare0),
        alpha: alpha_one(),
    };
    let specular = state(
        vec![
            GeneralCombiner {
                rgb: dot(tex0(ExpandNormal), Input::new(Register::Constant1, ExpandNormal, Rgb), Register::Spare0),
                alpha: alpha_one(),
            },
            square,
            square,
            square,
        ],
        final_ef(spare0(UnsignedIdentity), one(Rgb)),
    );
    // SPARE0's alpha starts as texture 0's alpha (the stripes): the mux picks the normal map
    // where it is below ½, the colour texture elsewhere.
    let mux = state(
        vec![GeneralCombiner {
            rgb: Portion { mux_sum: true, ..sum(tex0(UnsignedIdentity), one(Rgb), tex1, one(Rgb), Register::Spare0) },
            alpha: alpha_one(),
        }],
        final_ef(spare0(UnsignedIdentity), one(Rgb)),
    );
    // Signed difference of the two textures, doubled: only its positive part survives the
    // final combiner's unsigned mapping.
    let difference = state(
        vec![GeneralCombiner {
            rgb: Portion {
                scale: Scale::ByTwo,
                ..sum(
                    tex0(UnsignedIdentity),
                    one(Rgb),
                    Input::new(Register::Texture(1), SignedNegate, Rgb),
                    one(Rgb),
                    Register::Spare0,
                )
            },
            alpha: alpha_one(),
        }],
        final_ef(spare0(UnsignedIdentity), one(Rgb)),
    );
    // (tex0 − ½) + tex1, then (x − ½)·2: HALF_BIAS_NORMAL and the output bias and scale.
    let half_bias = state(
        vec![GeneralCombiner {
            rgb: Portion {
                scale: Scale::ByTwo,
                bias: Bias::MinusOneHalf,
                ..sum(tex0(HalfBiasNormal), one(Rgb), tex1, one(Rgb), Register::Spare0)
            },
            alpha: alpha_one(),
        }],
        final_ef(spare0(UnsignedIdentity), one(Rgb)),
    );
    // The final combiner's A·B + (1 − A)·C: lerp from the primary colour to the texture by the
    // normal map's alpha stripes.
    let lerp = state(
        vec![GeneralCombiner::default()],
        FinalCombiner {
            a: Input::new(Register::Texture(0), UnsignedIdentity, Alpha),
            b: tex1,
            c: Input::new(Register::PrimaryColor, UnsignedIdentity, Rgb),
            d: zero(Rgb),
            e: zero(Rgb),
            f: zero(Rgb),
            g: one(Alpha),
            color_sum_clamp: true,
        },
    );
    vec![
        ("dot3-diffuse", diffuse.clone(), CombinerPrecision::Float),
        ("dot3-diffuse-9bit", diffuse, CombinerPrecision::Fixed9),
        ("specular-power-8", specular.clone(), CombinerPrecision::Float),
        ("specular-power-8-9bit", specular, CombinerPrecision::Fixed9),
        ("mux-by-spare0-alpha", mux, CombinerPrecision::Float),
        ("signed-difference", difference, CombinerPrecision::Float),
        ("half-bias-scale-bias", half_bias, CombinerPrecision::Float),
        ("final-lerp", lerp, CombinerPrecision::Float),
    ]
}

/// Builds the scene: one cell per configuration, cells `w / 4` wide.
pub fn register_combiners_scene(name: &str, description: &str, w: u32, h: u32) -> Scene {
    let configurations = configurations();
    let names: Vec<&str> = configurations.iter().map(|c| c.0).collect();
    let cases = softgpu_cases::texture_cases::combiner_input_cases(&names);
    let columns = 4;
    let rows = (cases.len() as u32).div_ceil(columns);
    let cell = (w / columns).min((h / rows).saturating_sub(12)).max(8);
    let mut scene = case_grid(name, description, &cases, columns, cell);
    // Each case has one textured draw, in order: give it its combiners.
    let mut next = configurations.into_iter();
    for step in &mut scene.steps {
        if let Step::Draw { texturing: Some(t), .. } = step {
            if let Some((_, state, precision)) = next.next() {
                t.register_combiners = Some(RegisterCombiners { state, precision });
            }
        }
    }
    scene
}
