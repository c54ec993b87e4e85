//! Branch-free per-lane arithmetic of the benchmark programs (normalize, `pow(x, 48)`, the checker parity, smoothstep), written so that a loop over a stamp's 16 lanes vectorizes without per-lane libm calls.
//!
//! Each function is the scalar formula for one lane, `#[inline(always)]` and free of data
//! dependent branches (selects only), so the compiler turns `for lane in 0..STAMP_LANES` loops
//! that call them into SIMD code. `pow48` is repeated squaring in f32 (x⁴⁸ = ((((x³)²)²)²)², 6
//! multiplies; each squaring doubles the relative error, which stays below 48 ε = 5.7·10⁻⁶ of the
//! result, far below the 1/255 steps of the output); the floor uses a truncating conversion
//! (exact for |x| < 2³¹, where the benchmark positions are).

/// `v / |v|` with the inverse length `1/sqrt(|v|²)` (as `normalize`), or `v` unchanged when it
/// is zero.
#[inline(always)]
pub(crate) fn normalize3(x: f32, y: f32, z: f32) -> [f32; 3] {
    let len2 = x * x + y * y + z * z;
    let inv = if len2 > 0.0 { 1.0 / len2.sqrt() } else { 1.0 };
    [x * inv, y * inv, z * inv]
}

/// `x⁴⁸` by repeated squaring: x³, then four squarings.
#[inline(always)]
pub(crate) fn pow48(x: f32) -> f32 {
    let x3 = x * x * x;
    let x6 = x3 * x3;
    let x12 = x6 * x6;
    let x24 = x12 * x12;
    x24 * x24
}

/// `floor(x)` as an integer, for |x| < 2³¹ (a NaN gives 0).
#[inline(always)]
pub(crate) fn floor_i32(x: f32) -> i32 {
    let t = x as i32;
    t - i32::from((t as f32) > x)
}

/// `mod(floor(x) + floor(z), 2)` of the ground checker, as 0.0 or 1.0.
#[inline(always)]
pub(crate) fn checker_parity(x: f32, z: f32) -> f32 {
    ((floor_i32(x) + floor_i32(z)) & 1) as f32
}

/// GLSL `smoothstep(e0, e1, x)`.
#[inline(always)]
pub(crate) fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pow48_is_within_48_epsilon_of_the_exact_power() {
        for k in 0..=10_000 {
            let x = k as f32 / 10_000.0;
            let (fast, exact) = (pow48(x), f64::from(x).powi(48));
            let error = (f64::from(fast) - exact).abs();
            assert!(error <= 48.0 * f64::from(f32::EPSILON) * exact + 1e-38, "{x}: {fast} vs {exact}");
        }
        assert_eq!((pow48(0.0), pow48(1.0)), (0.0, 1.0));
    }

    #[test]
    fn the_checker_parity_is_the_glsl_mod_of_floors() {
        for (x, z) in [(0.5, 0.5), (-0.5, 0.5), (-0.5, -0.5), (1.0, 0.0), (-1.0, 0.0), (-10.0, 9.99), (3.2, -7.7)] {
            let expected = (f32::floor(x) + f32::floor(z)).rem_euclid(2.0);
            assert_eq!(checker_parity(x, z), expected, "({x}, {z})");
        }
        assert_eq!((floor_i32(-0.0), floor_i32(-1e-7), floor_i32(2.0)), (0, -1, 2));
    }

    #[test]
    fn normalize_gives_unit_vectors_and_keeps_zero() {
        let n = normalize3(3.0, 0.0, 4.0);
        assert_eq!(n, [0.6, 0.0, 0.8]);
        assert_eq!(normalize3(0.0, 0.0, 0.0), [0.0; 3]);
        assert_eq!(smoothstep(0.0, 1.0, 0.5), 0.5);
        assert_eq!((smoothstep(0.2, 0.4, 0.1), smoothstep(0.2, 0.4, 0.9)), (0.0, 1.0));
    }
}
