//! Fixed-point filtering of unorm8 textures: 8 bits of sub-texel and mipmap weight, each texel
//! byte interpolated as an integer (the arithmetic of Mesa llvmpipe's AoS sampler, and of
//! hardware's 8-bit sub-texel precision), so softgpu filters unorm8 textures as the reference does.
//!
//! Along an axis of n texels, LINEAR takes u = s·n·256 rounded to an integer (ties to even),
//! minus 128 (half a texel): the texel index is u >> 8 and the weight of the next texel is
//! u & 255, in 256ths. Two texels a and b mix as a + ⌊(w·(b − a) + 128)/256⌋ per byte, first along s
//! (both rows), then along t; two mipmap levels mix the same way with the weight ⌊frac(λ)·256⌋.
//! REPEAT wraps the indices, CLAMP_TO_EDGE clamps them. NEAREST filtering is unchanged (it reads
//! one texel either way).

use crate::sampler::{SamplerState, WrapMode, MAX_ANISOTROPY};
use crate::texture::{Texture, TextureTarget};

/// Whether `texture` filters in fixed point under `sampler`: `FilterPrecision::Unorm8`, a unorm8
/// colour format, REPEAT or CLAMP_TO_EDGE on every axis the target uses, no anisotropy, and not
/// a seamless cube map (the configurations llvmpipe samples in fixed point).
pub(crate) fn applies(texture: &Texture, sampler: &SamplerState) -> bool {
    if sampler.filter_precision != crate::sampler::FilterPrecision::Unorm8 || !texture.format().is_unorm8() {
        return false;
    }
    let simple = |m: WrapMode| matches!(m, WrapMode::Repeat | WrapMode::ClampToEdge);
    let wraps = match texture.target() {
        TextureTarget::D1 => simple(sampler.wrap_s),
        TextureTarget::D2 => simple(sampler.wrap_s) && simple(sampler.wrap_t),
        TextureTarget::Cube => !sampler.seamless_cube && simple(sampler.wrap_s) && simple(sampler.wrap_t),
        TextureTarget::D3 => simple(sampler.wrap_s) && simple(sampler.wrap_t) && simple(sampler.wrap_r),
    };
    // As `sample_with`: probes only where the clamped anisotropy exceeds 1 (NaN takes none).
    let anisotropy = sampler.max_anisotropy.clamp(1.0, MAX_ANISOTROPY);
    wraps && (anisotropy <= 1.0 || anisotropy.is_nan())
}

/// ⌊x⌉ with ties to even, x clamped to ±2^22 (NaN → −2^22): adding 1.5·2^23 leaves the integer
/// in the sum's low mantissa bits (the float unit rounds to nearest even; no fused operations in
/// Rust), read back without a float-to-integer conversion, so the lanes stay vectors.
#[inline(always)]
fn round_to_integer(x: f32) -> i32 {
    const LIMIT: f32 = 4_194_304.0;
    const MAGIC: f32 = 12_582_912.0;
    // Comparisons rather than f32::clamp, whose NaN handling keeps loops scalar.
    let low = if x > -LIMIT { x } else { -LIMIT };
    let x = if low < LIMIT { low } else { LIMIT };
    // x + 1.5·2^23 lies in [2^23, 2^24]: its bits are 0x4B40_0000 + ⌊x⌉.
    (x + MAGIC).to_bits() as i32 - 0x4B40_0000
}

/// The LINEAR taps of one axis in fixed point: (first texel, second texel, weight of the second
/// in 256ths). `s` must be finite; `floor` is ⌊s⌋ (the caller's fast form). `size` ≤ 16384, so
/// s·n·256 with s ∈ [0, 1] stays within 2^22.
#[inline(always)]
pub(crate) fn linear_taps(repeat: bool, s: f32, size: i32, floor: impl Fn(f32) -> f32) -> (i32, i32, i32) {
    let n = size as f32;
    let last = size - 1;
    // REPEAT: the fractional part (exact), which gives s·n·256 modulo n·256 for power-of-two n.
    // CLAMP_TO_EDGE: coordinates outside [0, 1] read the edge texel whatever the weight, so
    // clamping s first changes nothing and keeps the product small (comparisons: NaN → 0).
    let f = if repeat {
        s - floor(s)
    } else {
        let low = if s > 0.0 { s } else { 0.0 };
        if low < 1.0 {
            low
        } else {
            1.0
        }
    };
    let u = round_to_integer(f * n * 256.0) - 128;
    let weight = u & 255;
    let i0 = u >> 8;
    if repeat {
        // u ∈ [−128, n·256 − 128]: i0 ∈ [−1, n − 1].
        let i0 = if i0 < 0 { last } else { i0 };
        let i1 = if i0 == last { 0 } else { i0 + 1 };
        (i0, i1, weight)
    } else {
        (i0.max(0).min(last), (i0 + 1).max(0).min(last), weight)
    }
}

/// Mixes packed RGBA8 texels per byte: a + ⌊(w·(b − a) + 128)/256⌋ = ⌊(a·(256 − w) + b·w +
/// 128)/256⌋ (llvmpipe's rounding multiply, `pmulhrsw`), two bytes at a time in 16-bit fields
/// (each sum is below 2^16). `w` ∈ [0, 255].
#[inline(always)]
pub(crate) fn lerp_words(a: u32, b: u32, w: u32) -> u32 {
    const EVEN: u32 = 0x00ff_00ff;
    const HALF: u32 = 0x0080_0080;
    let v = 256 - w;
    let even = ((a & EVEN) * v + (b & EVEN) * w + HALF) >> 8;
    let odd = ((a >> 8) & EVEN) * v + ((b >> 8) & EVEN) * w + HALF;
    (even & EVEN) | (odd & !EVEN)
}

/// The mipmap weight in 256ths of a blend factor in [0, 1): ⌊f·256⌋ (0 for NaN, at most 255).
#[inline(always)]
pub(crate) fn mip_weight(f: f32) -> u32 {
    let w = f * 256.0;
    let w = if w > 0.0 { w } else { 0.0 };
    let w = if w < 255.0 { w } else { 255.0 };
    // Truncation of a value in [0, 255]: ⌊w⌉ of w − ½ rounds to even at ties, so correct it.
    let r = round_to_integer(w);
    (if r as f32 > w { r - 1 } else { r }) as u32
}

/// A texel's channels (each k / 255) as a packed RGBA8 word.
#[inline(always)]
pub(crate) fn pack(texel: [f32; 4]) -> u32 {
    let byte = |v: f32| (v * 255.0 + 0.5) as u32 & 0xff;
    byte(texel[0]) | byte(texel[1]) << 8 | byte(texel[2]) << 16 | byte(texel[3]) << 24
}

/// A packed RGBA8 word as channels k / 255.
#[inline(always)]
pub(crate) fn unpack(word: u32) -> [f32; 4] {
    word.to_le_bytes().map(|k| k as f32 / 255.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lerp_reference(a: u32, b: u32, w: u32) -> u32 {
        (a as i32 + ((w as i32 * (b as i32 - a as i32) + 128) >> 8)) as u32
    }

    #[test]
    fn word_lerp_is_the_byte_formula() {
        let mut x = 0x1234_5678u32;
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            let (a, b, w) = (x, x.rotate_left(11) ^ 0x9e37_79b9, x.rotate_left(23) & 255);
            let got = lerp_words(a, b, w);
            for byte in 0..4 {
                let (ka, kb) = ((a >> (8 * byte)) & 255, (b >> (8 * byte)) & 255);
                assert_eq!((got >> (8 * byte)) & 255, lerp_reference(ka, kb, w), "{a:08x} {b:08x} {w}");
            }
        }
        for (ka, kb) in [(0, 255), (255, 0), (255, 255), (0, 0), (1, 254)] {
            for w in 0..256 {
                assert_eq!(lerp_words(ka, kb, w), lerp_reference(ka, kb, w));
            }
        }
    }

    #[test]
    fn rounding_is_to_nearest_even() {
        for (x, r) in [(0.5f32, 0), (1.5, 2), (2.5, 2), (-0.5, 0), (-1.5, -2), (3.49, 3), (4_194_304.0, 4_194_304)] {
            assert_eq!(round_to_integer(x), r, "{x}");
        }
        assert_eq!(round_to_integer(1e30), 4_194_304);
        assert_eq!(round_to_integer(-1e30), -4_194_304);
        assert_eq!(round_to_integer(f32::NAN), -4_194_304);
        for i in -5000..5000 {
            let x = i as f32 * 0.37;
            assert_eq!(round_to_integer(x), x.round_ties_even() as i32, "{x}");
        }
    }

    #[test]
    fn taps_follow_the_fixed_point_rule() {
        let floor = |x: f32| x.floor();
        // Texel centres have weight 0; half-way between two centres 128.
        assert_eq!(linear_taps(true, 0.5 / 4.0, 4, floor), (0, 1, 0));
        assert_eq!(linear_taps(true, 1.0 / 4.0, 4, floor), (0, 1, 128));
        // REPEAT wraps below the first centre and past the last.
        assert_eq!(linear_taps(true, 0.0, 4, floor), (3, 0, 128));
        assert_eq!(linear_taps(true, -0.25, 4, floor), (2, 3, 128));
        assert_eq!(linear_taps(true, 1.0, 4, floor), (3, 0, 128));
        // CLAMP_TO_EDGE clamps both texels.
        assert_eq!(linear_taps(false, 0.0, 4, floor).0, 0);
        assert_eq!(linear_taps(false, 0.0, 4, floor).1, 0);
        assert_eq!(linear_taps(false, 7.0, 4, floor), (3, 3, 128));
        // Non-power-of-two sizes: s·n·256 = 0.3·3·256 = 230.4 → 230 − 128 = 102.
        assert_eq!(linear_taps(true, 0.3, 3, floor), (0, 1, 102));
    }

    #[test]
    fn mip_weights_truncate() {
        assert_eq!(mip_weight(0.0), 0);
        assert_eq!(mip_weight(0.999), 255);
        assert_eq!(mip_weight(0.5), 128);
        assert_eq!(mip_weight(0.00390624), 0);
        assert_eq!(mip_weight(f32::NAN), 0);
        for i in 0..10_000 {
            let f = i as f32 / 10_000.0;
            assert_eq!(mip_weight(f), (f * 256.0) as u32, "{f}");
        }
    }
}
