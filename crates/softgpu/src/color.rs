//! Colour conversions between float and unsigned normalized fixed point (2.14.9, 4.3.2).

/// Converts a float to unorm8 by clamping to [0, 1] and rounding to nearest: the result is
/// round(c · 255). NaN becomes 0. The arithmetic is the one Mesa uses (a multiply by 255/256 and an
/// add of 2^15 whose low mantissa bits hold the rounded result), so ties round identically.
#[inline(always)]
pub fn unorm8_from_f32(c: f32) -> u8 {
    unorm8_bits(c) as u8
}

/// [`unorm8_from_f32`] as a u32 in 0..=255, for code that packs pixels in 32-bit lanes.
#[inline(always)]
pub fn unorm8_bits(c: f32) -> u32 {
    let biased = saturate(c) * (255.0 / 256.0) + 32768.0;
    biased.to_bits() & 0xff
}

/// Clamps to [0, 1], NaN to 0. Written as comparisons so that loops over lanes vectorize to
/// `maxps`/`minps` (f32::max and f32::min have IEEE maxNum semantics and stay scalar).
#[inline(always)]
#[allow(clippy::manual_clamp)]
pub fn saturate(c: f32) -> f32 {
    let c = if c > 0.0 { c } else { 0.0 };
    if c < 1.0 {
        c
    } else {
        1.0
    }
}

/// k / 255 as a float.
#[inline(always)]
pub fn f32_from_unorm8(k: u8) -> f32 {
    k as f32 * (1.0 / 255.0)
}

/// Exact unorm8 product round(a · b / 255) (Blinn's formula).
#[inline(always)]
pub fn mul_unorm8(a: u8, b: u8) -> u8 {
    let t = a as u32 * b as u32 + 128;
    ((t + (t >> 8)) >> 8) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unorm8_rounds_to_nearest_and_clamps() {
        for k in 0..=255u8 {
            assert_eq!(unorm8_from_f32(k as f32 / 255.0), k);
        }
        assert_eq!(unorm8_from_f32(-1.0), 0);
        assert_eq!(unorm8_from_f32(2.0), 255);
        assert_eq!(unorm8_from_f32(f32::NAN), 0);
        assert_eq!(unorm8_from_f32(0.5), 128);
    }

    #[test]
    fn unorm8_product_is_exactly_rounded() {
        for a in 0..=255u32 {
            for b in 0..=255u32 {
                let exact = (a * b) as f64 / 255.0;
                assert_eq!(mul_unorm8(a as u8, b as u8) as f64, exact.round(), "{a}*{b}");
            }
        }
    }
}
