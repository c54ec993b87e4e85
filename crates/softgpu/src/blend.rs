//! Blending (4.1.8): every factor and equation, separate RGB and alpha, in exact unorm8 arithmetic
//! for RGBA8 targets and in f32 for float targets.

use crate::color::{mul_unorm8, unorm8_from_f32};
use crate::state::{BlendComponent, BlendEquation, BlendFactor, BlendState};

/// The blend constant of `state` converted to unorm8.
pub fn constant_unorm8(state: &BlendState) -> [u8; 4] {
    state.constant.map(unorm8_from_f32)
}

#[inline(always)]
fn factor_unorm8(factor: BlendFactor, channel: usize, src: [u8; 4], dst: [u8; 4], k: [u8; 4]) -> u8 {
    match factor {
        BlendFactor::Zero => 0,
        BlendFactor::One => 255,
        BlendFactor::SrcColor => src[channel],
        BlendFactor::OneMinusSrcColor => 255 - src[channel],
        BlendFactor::DstColor => dst[channel],
        BlendFactor::OneMinusDstColor => 255 - dst[channel],
        BlendFactor::SrcAlpha => src[3],
        BlendFactor::OneMinusSrcAlpha => 255 - src[3],
        BlendFactor::DstAlpha => dst[3],
        BlendFactor::OneMinusDstAlpha => 255 - dst[3],
        BlendFactor::ConstantColor => k[channel],
        BlendFactor::OneMinusConstantColor => 255 - k[channel],
        BlendFactor::ConstantAlpha => k[3],
        BlendFactor::OneMinusConstantAlpha => 255 - k[3],
        BlendFactor::SrcAlphaSaturate => {
            if channel == 3 {
                255
            } else {
                src[3].min(255 - dst[3])
            }
        }
    }
}

#[inline(always)]
fn equation_unorm8(c: &BlendComponent, channel: usize, src: [u8; 4], dst: [u8; 4], k: [u8; 4]) -> u8 {
    let s = src[channel];
    let d = dst[channel];
    let term_s = || mul_unorm8(s, factor_unorm8(c.src_factor, channel, src, dst, k)) as i32;
    let term_d = || mul_unorm8(d, factor_unorm8(c.dst_factor, channel, src, dst, k)) as i32;
    match c.equation {
        BlendEquation::Add => (term_s() + term_d()).min(255) as u8,
        BlendEquation::Subtract => (term_s() - term_d()).max(0) as u8,
        BlendEquation::ReverseSubtract => (term_d() - term_s()).max(0) as u8,
        BlendEquation::Min => s.min(d),
        BlendEquation::Max => s.max(d),
    }
}

/// Blends a source colour into a destination, both unorm8. Each weighted term is rounded to
/// nearest (s·f / 255), then the terms are combined with saturation to [0, 255].
#[inline]
pub fn blend_rgba8(state: &BlendState, src: [u8; 4], dst: [u8; 4], constant: [u8; 4]) -> [u8; 4] {
    [
        equation_unorm8(&state.color, 0, src, dst, constant),
        equation_unorm8(&state.color, 1, src, dst, constant),
        equation_unorm8(&state.color, 2, src, dst, constant),
        equation_unorm8(&state.alpha, 3, src, dst, constant),
    ]
}

#[inline(always)]
fn factor_f32(factor: BlendFactor, channel: usize, src: [f32; 4], dst: [f32; 4], k: [f32; 4]) -> f32 {
    match factor {
        BlendFactor::Zero => 0.0,
        BlendFactor::One => 1.0,
        BlendFactor::SrcColor => src[channel],
        BlendFactor::OneMinusSrcColor => 1.0 - src[channel],
        BlendFactor::DstColor => dst[channel],
        BlendFactor::OneMinusDstColor => 1.0 - dst[channel],
        BlendFactor::SrcAlpha => src[3],
        BlendFactor::OneMinusSrcAlpha => 1.0 - src[3],
        BlendFactor::DstAlpha => dst[3],
        BlendFactor::OneMinusDstAlpha => 1.0 - dst[3],
        BlendFactor::ConstantColor => k[channel],
        BlendFactor::OneMinusConstantColor => 1.0 - k[channel],
        BlendFactor::ConstantAlpha => k[3],
        BlendFactor::OneMinusConstantAlpha => 1.0 - k[3],
        BlendFactor::SrcAlphaSaturate => {
            if channel == 3 {
                1.0
            } else {
                src[3].min(1.0 - dst[3])
            }
        }
    }
}

/// Blends in f32 for float targets; nothing is clamped.
#[inline]
pub fn blend_f32(state: &BlendState, src: [f32; 4], dst: [f32; 4]) -> [f32; 4] {
    let k = state.constant;
    let mut out = [0.0; 4];
    for (channel, o) in out.iter_mut().enumerate() {
        let c = if channel == 3 { &state.alpha } else { &state.color };
        let s = src[channel];
        let d = dst[channel];
        let sf = factor_f32(c.src_factor, channel, src, dst, k);
        let df = factor_f32(c.dst_factor, channel, src, dst, k);
        *o = match c.equation {
            BlendEquation::Add => s * sf + d * df,
            BlendEquation::Subtract => s * sf - d * df,
            BlendEquation::ReverseSubtract => d * df - s * sf,
            BlendEquation::Min => s.min(d),
            BlendEquation::Max => s.max(d),
        };
    }
    out
}
