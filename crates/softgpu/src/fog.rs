//! Fog (GL 2.1 section 3.10): the fog colour blended into each fragment by its fog factor.
//!
//! The factor is `f = exp(−d·c)` (EXP), `exp(−(d·c)²)` (EXP2) or `(e − c)/(e − s)` (LINEAR),
//! clamped to [0, 1], and the fragment's RGB becomes `f·C_r + (1 − f)·C_f`; alpha is unchanged.
//! With the fog source FRAGMENT_DEPTH, `c` is |z_e|, the absolute eye-space z of the fragment,
//! interpolated perspective-correctly: GL allows it in place of the eye distance, and Mesa llvmpipe
//! uses it. With FOG_COORD, `c` is the interpolated fog coordinate attribute (glFogCoord) as given.
//! The factor is computed per fragment (GL also allows per vertex).

use crate::fragment::{Lanes, STAMP_LANES};

/// The fog equation (GL_FOG_MODE with its parameters).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum FogMode {
    /// GL_LINEAR, equation 3.33: `f = (end − c)/(end − start)`. GL leaves `start = end`
    /// undefined; here it gives `f = 1` for `c < end`, else 0.
    Linear {
        /// GL_FOG_START, s.
        start: f32,
        /// GL_FOG_END, e.
        end: f32,
    },
    /// GL_EXP, equation 3.31: `f = exp(−density·c)`.
    Exp {
        /// GL_FOG_DENSITY, d ≥ 0.
        density: f32,
    },
    /// GL_EXP2, equation 3.32: `f = exp(−(density·c)²)`.
    Exp2 {
        /// GL_FOG_DENSITY, d ≥ 0.
        density: f32,
    },
}

impl Default for FogMode {
    /// GL's initial fog: EXP with density 1.
    fn default() -> Self {
        FogMode::Exp { density: 1.0 }
    }
}

/// Where the fog coordinate `c` comes from (GL_FOG_COORD_SRC).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum FogCoordinate {
    /// GL_FRAGMENT_DEPTH: |z_e| of the fragment (GL's initial source).
    #[default]
    FragmentDepth,
    /// GL_FOG_COORD: the interpolated per-vertex fog coordinate
    /// ([`crate::VertexAttributes::fog_coordinates`]).
    Attribute,
}

/// GL_FOG enabled, with its equation, colour and coordinate source.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct FogState {
    /// The equation and its parameters.
    pub mode: FogMode,
    /// GL_FOG_COLOR, C_f; clamped to [0, 1] when applied (GL clamps it when specified). GL's
    /// initial colour is (0, 0, 0, 0).
    pub color: [f32; 4],
    /// The coordinate source.
    pub coordinate: FogCoordinate,
}

/// The fog factor `f` of `mode` for fog coordinate `c`, clamped to [0, 1] (NaN gives 0).
#[inline]
pub fn fog_factor(mode: FogMode, c: f32) -> f32 {
    let f = match mode {
        FogMode::Linear { start, end } if start == end => {
            if c < end {
                1.0
            } else {
                0.0
            }
        }
        FogMode::Linear { start, end } => (end - c) / (end - start),
        FogMode::Exp { density } => (-(density * c)).exp(),
        FogMode::Exp2 { density } => {
            let x = density * c;
            (-(x * x)).exp()
        }
    };
    clamp_unit(f)
}

/// Applies `fog` to the RGB of `color` per lane: `coordinate` holds each lane's `c` (already
/// |z_e| for [`FogCoordinate::FragmentDepth`]).
pub fn apply_fog(fog: &FogState, coordinate: &Lanes, color: &mut [Lanes; 4]) {
    let fog_color = fog.color.map(clamp_unit);
    for lane in 0..STAMP_LANES {
        let f = fog_factor(fog.mode, coordinate[lane]);
        for (channel, cf) in color.iter_mut().zip(fog_color).take(3) {
            channel[lane] = f * channel[lane] + (1.0 - f) * cf;
        }
    }
}

/// `x` clamped to [0, 1], NaN to 0.
#[inline]
fn clamp_unit(x: f32) -> f32 {
    if x > 0.0 {
        x.min(1.0)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const EPS: f32 = 1e-6;

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() <= EPS
    }

    #[test]
    fn linear_factor_is_one_at_start_and_zero_at_end() {
        let mode = FogMode::Linear { start: 2.0, end: 10.0 };
        assert_eq!(fog_factor(mode, 2.0), 1.0);
        assert_eq!(fog_factor(mode, 10.0), 0.0);
        // (10 − 4)/(10 − 2) = 0.75; (10 − 8)/8 = 0.25.
        assert!(close(fog_factor(mode, 4.0), 0.75));
        assert!(close(fog_factor(mode, 8.0), 0.25));
        // Clamped on both sides.
        assert_eq!(fog_factor(mode, 0.0), 1.0);
        assert_eq!(fog_factor(mode, -5.0), 1.0);
        assert_eq!(fog_factor(mode, 20.0), 0.0);
    }

    #[test]
    fn linear_factor_with_start_beyond_end_runs_backwards() {
        // s = 10, e = 2: f = (2 − c)/(2 − 10), so f rises from 0 at c = 2 to 1 at c = 10.
        let mode = FogMode::Linear { start: 10.0, end: 2.0 };
        assert_eq!(fog_factor(mode, 2.0), 0.0);
        assert!(close(fog_factor(mode, 4.0), 0.25));
        assert_eq!(fog_factor(mode, 10.0), 1.0);
    }

    #[test]
    fn linear_factor_with_start_equal_to_end_is_a_finite_step() {
        let mode = FogMode::Linear { start: 3.0, end: 3.0 };
        assert_eq!(fog_factor(mode, 2.9), 1.0);
        assert_eq!(fog_factor(mode, 3.0), 0.0);
        assert_eq!(fog_factor(mode, 4.0), 0.0);
    }

    #[test]
    fn exp_factors() {
        let exp = FogMode::Exp { density: 0.5 };
        assert_eq!(fog_factor(exp, 0.0), 1.0);
        // exp(−0.5 · 2) = e^−1.
        assert!(close(fog_factor(exp, 2.0), (-1.0f32).exp()));
        assert!(close(fog_factor(exp, 6.0), (-3.0f32).exp()));
        // Negative coordinates give exp of a positive number: clamped to 1.
        assert_eq!(fog_factor(exp, -2.0), 1.0);
        let exp2 = FogMode::Exp2 { density: 0.5 };
        assert_eq!(fog_factor(exp2, 0.0), 1.0);
        // exp(−(0.5 · 2)²) = e^−1; exp(−(0.5 · 4)²) = e^−4; the sign of c does not matter.
        assert!(close(fog_factor(exp2, 2.0), (-1.0f32).exp()));
        assert!(close(fog_factor(exp2, 4.0), (-4.0f32).exp()));
        assert!(close(fog_factor(exp2, -4.0), (-4.0f32).exp()));
        // Density 0: no fog at any distance.
        assert_eq!(fog_factor(FogMode::Exp { density: 0.0 }, 1e30), 1.0);
        assert_eq!(fog_factor(FogMode::Exp2 { density: 0.0 }, 1e30), 1.0);
        // Far away: fully fogged, not NaN.
        assert_eq!(fog_factor(exp, f32::INFINITY), 0.0);
        assert_eq!(fog_factor(exp2, f32::MAX), 0.0);
    }

    #[test]
    fn nan_coordinates_give_full_fog() {
        for mode in
            [FogMode::Linear { start: 0.0, end: 1.0 }, FogMode::Exp { density: 1.0 }, FogMode::Exp2 { density: 1.0 }]
        {
            assert_eq!(fog_factor(mode, f32::NAN), 0.0);
        }
    }

    #[test]
    fn default_is_gls_initial_state() {
        let fog = FogState::default();
        assert_eq!(fog.mode, FogMode::Exp { density: 1.0 });
        assert_eq!(fog.color, [0.0; 4]);
        assert_eq!(fog.coordinate, FogCoordinate::FragmentDepth);
    }

    #[test]
    fn blend_keeps_alpha_and_clamps_the_fog_colour() {
        // Linear 0..4 at c = 1, 2, 3: f = 0.75, 0.5, 0.25; lane 3 at c = 5: f = 0.
        let fog = FogState {
            mode: FogMode::Linear { start: 0.0, end: 4.0 },
            color: [2.0, -1.0, 0.5, 0.0],
            coordinate: FogCoordinate::FragmentDepth,
        };
        let mut c = [0.0f32; STAMP_LANES];
        c[0] = 1.0;
        c[1] = 2.0;
        c[2] = 3.0;
        c[3] = 5.0;
        let mut color = [[0.4f32; STAMP_LANES], [0.8; STAMP_LANES], [0.2; STAMP_LANES], [0.6; STAMP_LANES]];
        apply_fog(&fog, &c, &mut color);
        // C_f clamps to (1, 0, 0.5).
        let expect = |f: f32| [f * 0.4 + (1.0 - f), f * 0.8, f * 0.2 + (1.0 - f) * 0.5];
        for (lane, f) in [(0, 0.75), (1, 0.5), (2, 0.25), (3, 0.0), (4, 1.0)] {
            let e = expect(f);
            for ch in 0..3 {
                assert!(close(color[ch][lane], e[ch]), "lane {lane} channel {ch}: {} vs {}", color[ch][lane], e[ch]);
            }
            assert_eq!(color[3][lane], 0.6);
        }
    }
}
