//! Blending (4.1.8): every factor and equation, separate RGB and alpha, in exact unorm8 arithmetic
//! for RGBA8 targets and in f32 for float targets.

use crate::color::{mul_unorm8, unorm8_from_f32};
use crate::state::{BlendEquation, BlendFactor, BlendState};

/// The blend constant of `state` converted to unorm8.
pub fn constant_unorm8(state: &BlendState) -> [u8; 4] {
    state.constant.map(unorm8_from_f32)
}

/// A blend factor for channel `ch` of N lanes, the factor chosen once for all lanes.
#[inline(always)]
fn factor_unorm8<const N: usize>(
    factor: BlendFactor,
    ch: usize,
    src: &[[u8; N]; 4],
    dst: &[[u8; N]; 4],
    k: [u8; 4],
) -> [u8; N] {
    let inv = |v: &[u8; N]| v.map(|x| 255 - x);
    match factor {
        BlendFactor::Zero => [0; N],
        BlendFactor::One => [255; N],
        BlendFactor::SrcColor => src[ch],
        BlendFactor::OneMinusSrcColor => inv(&src[ch]),
        BlendFactor::DstColor => dst[ch],
        BlendFactor::OneMinusDstColor => inv(&dst[ch]),
        BlendFactor::SrcAlpha => src[3],
        BlendFactor::OneMinusSrcAlpha => inv(&src[3]),
        BlendFactor::DstAlpha => dst[3],
        BlendFactor::OneMinusDstAlpha => inv(&dst[3]),
        BlendFactor::ConstantColor => [k[ch]; N],
        BlendFactor::OneMinusConstantColor => [255 - k[ch]; N],
        BlendFactor::ConstantAlpha => [k[3]; N],
        BlendFactor::OneMinusConstantAlpha => [255 - k[3]; N],
        BlendFactor::SrcAlphaSaturate => {
            if ch == 3 {
                [255; N]
            } else {
                std::array::from_fn(|i| src[3][i].min(255 - dst[3][i]))
            }
        }
    }
}

/// Blends N lanes of unorm8 colours, channel-major (`src[channel][lane]`). Each weighted term is
/// rounded to nearest (s·f / 255), then the terms are combined with saturation to [0, 255].
#[inline(always)]
pub fn blend_rgba8_lanes<const N: usize>(
    state: &BlendState,
    src: &[[u8; N]; 4],
    dst: &[[u8; N]; 4],
    constant: [u8; 4],
) -> [[u8; N]; 4] {
    let mut out = [[0u8; N]; 4];
    for (ch, o) in out.iter_mut().enumerate() {
        let c = if ch == 3 { &state.alpha } else { &state.color };
        let (s, d) = (&src[ch], &dst[ch]);
        match c.equation {
            BlendEquation::Min => *o = std::array::from_fn(|i| s[i].min(d[i])),
            BlendEquation::Max => *o = std::array::from_fn(|i| s[i].max(d[i])),
            equation => {
                let sf = factor_unorm8(c.src_factor, ch, src, dst, constant);
                let df = factor_unorm8(c.dst_factor, ch, src, dst, constant);
                let mut ts = [0i16; N];
                let mut td = [0i16; N];
                for i in 0..N {
                    ts[i] = mul_unorm8(s[i], sf[i]) as i16;
                    td[i] = mul_unorm8(d[i], df[i]) as i16;
                }
                *o = match equation {
                    BlendEquation::Add => std::array::from_fn(|i| (ts[i] + td[i]).min(255) as u8),
                    BlendEquation::Subtract => std::array::from_fn(|i| (ts[i] - td[i]).max(0) as u8),
                    _ => std::array::from_fn(|i| (td[i] - ts[i]).max(0) as u8),
                };
            }
        }
    }
    out
}

/// [`blend_rgba8_lanes`] specialized to FUNC_ADD with ONE, ONE_MINUS_SRC_ALPHA on every channel
/// (premultiplied "over"), on packed little-endian RGBA8 pixels. Per byte min(255, s + round(d·(255
/// − a_s)/255)) with the rounded quotient as Blinn's ⌊(t + ⌊t/256⌋)/256⌋ of t = d·(255 − a_s) + 128:
/// the same bits as the general kernel (ONE's term is s exactly), and every step fits 16 bits.
#[inline(always)]
pub fn blend_premultiplied_over<const N: usize>(src: &[u32; N], dst: &[u32; N]) -> [u32; N] {
    let mut out = [0u32; N];
    for i in 0..N {
        let (s, d) = (src[i].to_le_bytes(), dst[i].to_le_bytes());
        let inv_alpha = 255 - s[3] as u16;
        out[i] = u32::from_le_bytes(std::array::from_fn(|b| {
            let t = d[b] as u16 * inv_alpha + 128;
            s[b].saturating_add(((t + (t >> 8)) >> 8) as u8)
        }));
    }
    out
}

/// [`blend_premultiplied_over`] of a stamp in AVX-512BW: the destination bytes widened to 16-bit
/// lanes, 255 − a_s spread over each pixel's channels by a byte shuffle of the source, Blinn's
/// quotient as the high half of t·257 (⌊(t + ⌊t/256⌋)/256⌋ = ⌊257·t/2^16⌋ for t < 2^16), the
/// terms narrowed back and added to the source with unsigned saturation. The same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw")]
#[inline]
pub(crate) fn blend_premultiplied_over_avx512(src: &[u32; 16], dst: &[u32; 16]) -> [u32; 16] {
    use std::arch::x86_64::{
        __m512i, _mm512_add_epi16, _mm512_adds_epu8, _mm512_loadu_si512, _mm512_mulhi_epu16, _mm512_mullo_epi16,
        _mm512_packus_epi16, _mm512_set1_epi16, _mm512_setzero_si512, _mm512_shuffle_epi8, _mm512_storeu_si512,
        _mm512_sub_epi16, _mm512_unpackhi_epi8, _mm512_unpacklo_epi8,
    };
    /// Per 128-bit lane, the source alpha byte of the pixel each 16-bit lane of the low (first
    /// table) or high (second) unpacked half belongs to, high bytes zeroed (0x80).
    const ALPHA: [[u8; 64]; 2] = {
        let mut t = [[0x80u8; 64]; 2];
        let mut half = 0;
        while half < 2 {
            let mut i = 0;
            while i < 32 {
                // 16-bit lane i (of 128-bit lane i / 8) is byte 8·half + i % 8 of that lane: pixel
                // (i % 8) / 4 of the lane's half.
                t[half][2 * i] = (8 * half + (i % 8) / 4 * 4 + 3) as u8;
                i += 1;
            }
            half += 1;
        }
        t
    };
    // SAFETY: `src`, `dst` and the tables are 64 bytes each (unaligned loads).
    let (s, d, alpha_low, alpha_high) = unsafe {
        (
            _mm512_loadu_si512(src.as_ptr().cast()),
            _mm512_loadu_si512(dst.as_ptr().cast()),
            _mm512_loadu_si512(ALPHA[0].as_ptr().cast()),
            _mm512_loadu_si512(ALPHA[1].as_ptr().cast()),
        )
    };
    /// round(d·(255 − a)/255) per 16-bit lane, `alpha` the shuffle that spreads a over the lanes.
    #[target_feature(enable = "avx512f,avx512bw")]
    fn term(s: __m512i, d: __m512i, alpha: __m512i) -> __m512i {
        let inv_alpha = _mm512_sub_epi16(_mm512_set1_epi16(255), _mm512_shuffle_epi8(s, alpha));
        let t = _mm512_add_epi16(_mm512_mullo_epi16(d, inv_alpha), _mm512_set1_epi16(128));
        _mm512_mulhi_epu16(t, _mm512_set1_epi16(257))
    }
    let zero = _mm512_setzero_si512();
    let low = term(s, _mm512_unpacklo_epi8(d, zero), alpha_low);
    let high = term(s, _mm512_unpackhi_epi8(d, zero), alpha_high);
    let blended = _mm512_adds_epu8(s, _mm512_packus_epi16(low, high));
    let mut out = [0u32; 16];
    // SAFETY: `out` is 64 bytes (an unaligned store).
    unsafe { _mm512_storeu_si512(out.as_mut_ptr().cast(), blended) };
    out
}

/// [`blend_rgba8_lanes`] specialized to FUNC_ADD with ONE, ONE on every channel (additive), on
/// packed little-endian RGBA8 pixels: min(255, s + d) per byte, the same bits as the general kernel
/// (ONE's terms are exact).
#[inline(always)]
pub fn blend_additive<const N: usize>(src: &[u32; N], dst: &[u32; N]) -> [u32; N] {
    let mut out = [0u32; N];
    for i in 0..N {
        let (s, d) = (src[i].to_le_bytes(), dst[i].to_le_bytes());
        out[i] = u32::from_le_bytes(std::array::from_fn(|b| s[b].saturating_add(d[b])));
    }
    out
}

/// Blends a source colour into a destination, both unorm8 (one lane of [`blend_rgba8_lanes`]).
#[inline]
pub fn blend_rgba8(state: &BlendState, src: [u8; 4], dst: [u8; 4], constant: [u8; 4]) -> [u8; 4] {
    let out = blend_rgba8_lanes::<1>(state, &src.map(|c| [c]), &dst.map(|c| [c]), constant);
    out.map(|c| c[0])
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::{BlendComponent, BlendEquation, BlendFactor};

    /// Packs channel-major unorm8 lanes into little-endian RGBA8 words.
    fn pack(c: &[[u8; 16]; 4]) -> [u32; 16] {
        std::array::from_fn(|i| u32::from_le_bytes([c[0][i], c[1][i], c[2][i], c[3][i]]))
    }

    #[test]
    fn additive_gives_the_general_kernels_bits_for_every_input() {
        let state = BlendState::uniform(BlendComponent::ADDITIVE);
        for s in 0..=255u8 {
            for d0 in (0..256).step_by(16) {
                let dst_lanes: [u8; 16] = std::array::from_fn(|i| (d0 + i) as u8);
                let src = [[s; 16], [255 - s; 16], [s / 3; 16], [s ^ 0x33; 16]];
                let dst = [dst_lanes, dst_lanes.map(|d| 255 - d), dst_lanes, dst_lanes.map(|d| d ^ 0x5a)];
                assert_eq!(
                    blend_additive(&pack(&src), &pack(&dst)),
                    pack(&blend_rgba8_lanes(&state, &src, &dst, [0; 4])),
                    "s {s} d {d0}.."
                );
            }
        }
    }

    #[test]
    fn premultiplied_over_gives_the_general_kernels_bits_for_every_input() {
        let over = BlendComponent {
            equation: BlendEquation::Add,
            src_factor: BlendFactor::One,
            dst_factor: BlendFactor::OneMinusSrcAlpha,
        };
        let state = BlendState::uniform(over);
        #[cfg(target_arch = "x86_64")]
        let avx512 = std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("avx512bw");
        // Every (source, source alpha, destination) triple, 16 destinations per call.
        for a in 0..=255u8 {
            for s in 0..=255u8 {
                for d0 in (0..256).step_by(16) {
                    let dst_lanes: [u8; 16] = std::array::from_fn(|i| (d0 + i) as u8);
                    let src = [[s; 16], [s.wrapping_add(77); 16], [255 - s; 16], [a; 16]];
                    let dst = [dst_lanes, dst_lanes.map(|d| 255 - d), dst_lanes.map(|d| d ^ 0x5a), dst_lanes];
                    let expected = pack(&blend_rgba8_lanes(&state, &src, &dst, [0; 4]));
                    let (src, dst) = (pack(&src), pack(&dst));
                    assert_eq!(blend_premultiplied_over(&src, &dst), expected, "s {s} a {a} d {d0}..");
                    #[cfg(target_arch = "x86_64")]
                    if avx512 {
                        // SAFETY: the CPU has AVX-512F and AVX-512BW (checked above).
                        let wide = unsafe { blend_premultiplied_over_avx512(&src, &dst) };
                        assert_eq!(wide, expected, "AVX-512: s {s} a {a} d {d0}..");
                    }
                }
            }
        }
    }

    #[test]
    fn premultiplied_over_takes_each_pixels_own_alpha() {
        let over = BlendComponent {
            equation: BlendEquation::Add,
            src_factor: BlendFactor::One,
            dst_factor: BlendFactor::OneMinusSrcAlpha,
        };
        let state = BlendState::uniform(over);
        let unpack = |w: &[u32; 16]| -> [[u8; 16]; 4] { std::array::from_fn(|ch| w.map(|p| (p >> (8 * ch)) as u8)) };
        let mut x = 0x9e37_79b9u32;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            x
        };
        for _ in 0..20_000 {
            let src: [u32; 16] = std::array::from_fn(|_| next());
            let dst: [u32; 16] = std::array::from_fn(|_| next());
            let expected = pack(&blend_rgba8_lanes(&state, &unpack(&src), &unpack(&dst), [0; 4]));
            assert_eq!(blend_premultiplied_over(&src, &dst), expected, "{src:08x?} {dst:08x?}");
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("avx512bw") {
                // SAFETY: the CPU has AVX-512F and AVX-512BW (checked above).
                let wide = unsafe { blend_premultiplied_over_avx512(&src, &dst) };
                assert_eq!(wide, expected, "AVX-512: {src:08x?} {dst:08x?}");
            }
        }
    }
}
