//! The depth test (4.1.6) and the conversion of window z to the depth buffer's fixed point.

/// The largest 24-bit depth value, standing for 1.0.
pub const D24_MAX: u32 = 0x00ff_ffff;

/// Window z in [0, 1] to a 24-bit depth value: round to nearest of z · (2^24 − 1) in f32, as Mesa
/// converts it (the product is rounded to f32 first, then to the nearest integer, ties to even).
#[inline(always)]
pub fn d24_from_depth(z: f32) -> u32 {
    let v = crate::color::saturate(z) * D24_MAX as f32;
    // Below 2^23, adding and removing 2^23 rounds to the nearest integer, ties to even; from
    // 2^23 on, every f32 is already an integer. All f32, so lanes vectorize.
    const TWO_23: f32 = 8_388_608.0;
    let rounded = (v + TWO_23) - TWO_23;
    let r = if v < TWO_23 { rounded } else { v };
    // SAFETY: r is an integer in [0, 2^24 − 1] (NaN was saturated to 0), so the conversion is exact.
    unsafe { r.to_int_unchecked::<i32>() as u32 }
}

/// Round to nearest, ties to even, of a float in [0, 2^31): adding and removing 2^52 in f64
/// rounds with the FPU's default mode, which is exactly that (and needs no SSE4.1 `roundss`).
#[inline(always)]
pub fn round_ties_even_small(x: f32) -> u32 {
    const MAGIC: f64 = 4_503_599_627_370_496.0; // 2^52
    ((x as f64 + MAGIC) - MAGIC) as u32
}

/// A clear value to 24 bits: round to nearest in double precision (Mesa's util_pack_z).
pub fn d24_from_clear(z: f32) -> u32 {
    let z = (z as f64).clamp(0.0, 1.0);
    (z * D24_MAX as f64).round_ties_even() as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_and_middle_convert_exactly() {
        assert_eq!(d24_from_depth(0.0), 0);
        assert_eq!(d24_from_depth(1.0), D24_MAX);
        assert_eq!(d24_from_depth(0.5), 0x80_0000);
        assert_eq!(d24_from_clear(0.5), 0x80_0000);
        assert_eq!(d24_from_depth(f32::NAN), 0);
    }

    #[test]
    fn fast_rounding_matches_round_ties_even() {
        for x in [0.0f32, 0.5, 1.5, 2.5, 8_388_607.5, 8_388_608.5, 16_777_214.0, 16_777_215.0, 1234.5] {
            assert_eq!(round_ties_even_small(x), x.round_ties_even() as u32, "{x}");
        }
        let mut z = 0.0f32;
        while z <= 1.0 {
            assert_eq!(round_ties_even_small(z * 16_777_215.0), (z * 16_777_215.0).round_ties_even() as u32);
            z += 0.000_123_7;
        }
    }
}
