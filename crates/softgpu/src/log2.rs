//! The base-2 logarithm of the sampler's λ = log2 ρ: one definition for every path, written so
//! that 16 lanes of it vectorize, with the bits of glibc's `log2f` on FMA machines.
//!
//! λ decides mipmap levels and the fixed-point level weight ⌊frac(λ)·256⌋, so the general path
//! and the stamp kernels must agree on every bit of it, on every SIMD build and every machine.
//! `f32::log2` calls the platform's libm: a scalar call per lane that no kernel can vectorize,
//! whose bits differ between libms (and, in glibc, between its FMA and non-FMA builds).
//!
//! The algorithm is the one of glibc's `log2f` (from Arm's optimized-routines, by Szabolcs Nagy,
//! MIT licensed): x = 2^k · z with z in [0x3f330000, 0x3fb30000) as bits, the top 4 bits of z's
//! mantissa pick c near z from a 16-entry table, and log2 x = k + log2 c + log2(z/c), with
//! r = z·(1/c) − 1 and a degree-4 polynomial in r, all in f64 with fused multiply-adds in the order
//! of glibc's x86-64 FMA build (`__log2f_fma`). The table and coefficients below are that
//! implementation's, so the result equals glibc's `log2f` on FMA machines bit for bit (checked in
//! the tests against `f32::log2` for every positive float); elsewhere it is the same function
//! computed exactly as here. Its error is below 0.502 ulp (the reference's bound).

/// (1/c, log2 c) per subinterval of z, as in the reference implementation.
const TABLE: [(f64, f64); 16] = [
    (f64::from_bits(0x3ff661ec79f8f3be), f64::from_bits(0xbfdefec65b963019)),
    (f64::from_bits(0x3ff571ed4aaf883d), f64::from_bits(0xbfdb0b6832d4fca4)),
    (f64::from_bits(0x3ff49539f0f010b0), f64::from_bits(0xbfd7418b0a1fb77b)),
    (f64::from_bits(0x3ff3c995b0b80385), f64::from_bits(0xbfd39de91a6dcf7b)),
    (f64::from_bits(0x3ff30d190c8864a5), f64::from_bits(0xbfd01d9bf3f2b631)),
    (f64::from_bits(0x3ff25e227b0b8ea0), f64::from_bits(0xbfc97c1d1b3b7af0)),
    (f64::from_bits(0x3ff1bb4a4a1a343f), f64::from_bits(0xbfc2f9e393af3c9f)),
    (f64::from_bits(0x3ff12358f08ae5ba), f64::from_bits(0xbfb960cbbf788d5c)),
    (f64::from_bits(0x3ff0953f419900a7), f64::from_bits(0xbfaa6f9db6475fce)),
    (1.0, 0.0),
    (f64::from_bits(0x3fee608cfd9a47ac), f64::from_bits(0x3fb338ca9f24f53d)),
    (f64::from_bits(0x3feca4b31f026aa0), f64::from_bits(0x3fc476a9543891ba)),
    (f64::from_bits(0x3feb2036576afce6), f64::from_bits(0x3fce840b4ac4e4d2)),
    (f64::from_bits(0x3fe9c2d163a1aa2d), f64::from_bits(0x3fd40645f0c6651c)),
    (f64::from_bits(0x3fe886e6037841ed), f64::from_bits(0x3fd88e9c2c1b9ff8)),
    (f64::from_bits(0x3fe767dcf5534862), f64::from_bits(0x3fdce0a44eb17bcc)),
];

/// [`TABLE`]'s columns, for lane loops that read them with vector gathers.
const INV_C: [f64; 16] = column(0);
const LOG_C: [f64; 16] = column(1);

const fn column(c: usize) -> [f64; 16] {
    let mut out = [0.0; 16];
    let mut i = 0;
    while i < 16 {
        out[i] = if c == 0 { TABLE[i].0 } else { TABLE[i].1 };
        i += 1;
    }
    out
}

/// The polynomial's coefficients A0..A3 (of r⁴, r³, r², r).
const A: [f64; 4] = [
    f64::from_bits(0xbfd712b6f70a7e4d),
    f64::from_bits(0x3fdecabf496832e0),
    f64::from_bits(0xbfe715479ffae3de),
    f64::from_bits(0x3ff715475f35c8b8),
];

/// The bits of z's subinterval origin (z in [OFF, OFF + 2^23) as bits, about [0.7, 1.4)).
const OFF: u32 = 0x3f33_0000;

/// log2 of each lane with glibc's bits, 16 (or N) lanes at a time; inlined into the caller's SIMD
/// build. Written as one loop per stage (the table read apart, the special cases as selects at
/// the end): a per-lane form's branches and tuple loads kept the compiler from vectorizing it,
/// so it ran lane by lane. `mul_add` must compile to an FMA instruction for speed (inside
/// `target_feature` builds with FMA); elsewhere it is libm's correctly rounded `fma`, so the
/// bits are the same.
#[inline(always)]
pub(crate) fn log2_lanes<const N: usize>(x: [f32; N]) -> [f32; N] {
    log2_lanes_by(x, |entry| {
        let (mut inv_c, mut log_c) = ([0.0f64; N], [0.0f64; N]);
        for l in 0..N {
            inv_c[l] = INV_C[entry[l] as usize & 15];
            log_c[l] = LOG_C[entry[l] as usize & 15];
        }
        (inv_c, log_c)
    })
}

/// (1/c, log2 c) of each lane's table entry (0..16), each column held in two registers and read
/// with `vpermt2pd`: the table of [`log2_lanes_by`] for 16 lanes in AVX-512 builds, instead of
/// four microcoded `vgatherdpd` (on AMD Zen), the same bits.
///
/// # Safety
/// The CPU has AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) unsafe fn table16_avx512(entry: &[u32; 16]) -> ([f64; 16], [f64; 16]) {
    use std::arch::x86_64::{
        _mm256_loadu_si256, _mm512_cvtepu32_epi64, _mm512_loadu_pd, _mm512_permutex2var_pd, _mm512_storeu_pd,
    };
    let (mut inv_c, mut log_c) = ([0.0f64; 16], [0.0f64; 16]);
    // SAFETY: every load and store is of 8 f64 or 8 u32 inside the 16-element arrays (unaligned
    // forms); the permutes read the index's low 4 bits, the entries.
    unsafe {
        for half in 0..2 {
            let index = _mm512_cvtepu32_epi64(_mm256_loadu_si256(entry.as_ptr().add(8 * half).cast()));
            for (table, out) in [(&INV_C, &mut inv_c), (&LOG_C, &mut log_c)] {
                let (low, high) = (_mm512_loadu_pd(table.as_ptr()), _mm512_loadu_pd(table.as_ptr().add(8)));
                _mm512_storeu_pd(out.as_mut_ptr().add(8 * half), _mm512_permutex2var_pd(low, index, high));
            }
        }
    }
    (inv_c, log_c)
}

/// [`log2_lanes`] with the table read by `table` (each lane's (1/c, log2 c) of its entry, 0..16).
#[inline(always)]
pub(crate) fn log2_lanes_by<const N: usize>(
    x: [f32; N],
    table: impl Fn(&[u32; N]) -> ([f64; N], [f64; N]),
) -> [f32; N] {
    let (mut entry, mut k, mut z) = ([0u32; N], [0i32; N], [0.0f64; N]);
    for l in 0..N {
        let ix = x[l].to_bits();
        // Subnormals are scaled by 2^23 into the normal range and k corrected by 23.
        let scaled = (x[l] * 8_388_608.0).to_bits().wrapping_sub(23 << 23);
        let ix_normal = if ix < 0x0080_0000 { scaled } else { ix };
        let tmp = ix_normal.wrapping_sub(OFF);
        entry[l] = (tmp >> 19) & 15;
        k[l] = (tmp as i32) >> 23;
        z[l] = f32::from_bits(ix_normal.wrapping_sub(tmp & 0xff80_0000)) as f64;
    }
    let (inv_c, log_c) = table(&entry);
    let mut out = [0.0f32; N];
    for l in 0..N {
        let r = z[l].mul_add(inv_c[l], -1.0);
        let y0 = log_c[l] + k[l] as f64;
        let r2 = r * r;
        let y = r.mul_add(A[1], A[2]);
        let y = r2.mul_add(A[0], y);
        let p = r.mul_add(A[3], y0);
        out[l] = r2.mul_add(y, p) as f32;
    }
    // ±0 → −∞, +∞ → +∞, negative and NaN → NaN (glibc's special cases).
    for l in 0..N {
        let ix = x[l].to_bits();
        // −0's bits lie above +∞'s too, so the zero test comes last and wins.
        out[l] = if ix > 0x7f80_0000 { f32::NAN } else { out[l] };
        out[l] = if ix == 0x7f80_0000 { f32::INFINITY } else { out[l] };
        out[l] = if ix << 1 == 0 { f32::NEG_INFINITY } else { out[l] };
    }
    out
}

/// log2 x for scalar callers (the general path): the FMA build where the CPU has FMA, otherwise
/// the same operations through libm's `fma`.
pub(crate) fn log2(x: f32) -> f32 {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU supports FMA, checked just above.
            return unsafe { log2_fma(x) };
        }
    }
    log2_lanes([x])[0]
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
unsafe fn log2_fma(x: f32) -> f32 {
    log2_lanes([x])[0]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bits of glibc's `log2f` where it is the reference (x86-64 Linux with FMA), and within
    /// 1 ulp of the f64 logarithm anywhere.
    fn check(x: f32, got: f32) {
        let exact = (x as f64).log2();
        if exact.is_nan() {
            assert!(got.is_nan(), "log2({x:e}) = {got:e}, want NaN");
            return;
        }
        #[cfg(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu"))]
        if std::arch::is_x86_feature_detected!("fma") {
            assert_eq!(
                got.to_bits(),
                x.log2().to_bits(),
                "log2({x:e} = {:#x}) = {got:e}, glibc {:e}",
                x.to_bits(),
                x.log2()
            );
            return;
        }
        let ulp = (exact as f32).abs().max(f32::MIN_POSITIVE) * f32::EPSILON;
        assert!(((got as f64) - exact).abs() <= ulp as f64, "log2({x:e}) = {got:e}, exact {exact:e}");
    }

    #[test]
    fn special_values_follow_ieee_and_glibc() {
        assert_eq!(log2(0.0), f32::NEG_INFINITY);
        assert_eq!(log2(-0.0), f32::NEG_INFINITY);
        assert_eq!(log2(f32::INFINITY), f32::INFINITY);
        assert!(log2(f32::NAN).is_nan() && log2(-1.0).is_nan() && log2(f32::NEG_INFINITY).is_nan());
        assert_eq!(log2(1.0).to_bits(), 0.0f32.to_bits());
        let special = [0.0, -0.0, f32::INFINITY, f32::NEG_INFINITY, f32::NAN, -1.0, 1.0];
        for (isa, lanes) in vector_builds(std::array::from_fn(|l| special[l % special.len()])) {
            let want = [f32::NEG_INFINITY, f32::NEG_INFINITY, f32::INFINITY];
            assert_eq!(lanes[..3], want, "{isa} build at ±0 and +∞");
            assert!(lanes[3..6].iter().all(|y| y.is_nan()), "{isa} build at −∞, NaN and −1");
        }
        for e in -149..128 {
            let x = if e < -126 { f32::from_bits(1 << (e + 149)) } else { f32::from_bits(((e + 127) as u32) << 23) };
            assert_eq!(log2(x), e as f32, "log2(2^{e})");
        }
    }

    /// The 16-lane form as the AVX-512 and AVX2 kernels inline it (vectorized, with FMA), where
    /// the CPU has them.
    fn vector_builds(x: [f32; 16]) -> Vec<(&'static str, [f32; 16])> {
        #[allow(unused_mut)]
        let mut out = Vec::new();
        #[cfg(target_arch = "x86_64")]
        {
            #[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2,fma")]
            unsafe fn avx512(x: [f32; 16]) -> [f32; 16] {
                log2_lanes(x)
            }
            #[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2,fma")]
            unsafe fn avx512_permuted(x: [f32; 16]) -> [f32; 16] {
                // SAFETY: the caller's contract (AVX-512F).
                log2_lanes_by(x, |entry| unsafe { table16_avx512(entry) })
            }
            #[target_feature(enable = "avx2,fma")]
            unsafe fn avx2(x: [f32; 16]) -> [f32; 16] {
                log2_lanes(x)
            }
            let avx2_fma = is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma");
            if avx2_fma
                && is_x86_feature_detected!("avx512f")
                && is_x86_feature_detected!("avx512bw")
                && is_x86_feature_detected!("avx512vl")
            {
                // SAFETY: the CPU has the features, checked just above.
                out.push(("AVX-512", unsafe { avx512(x) }));
                // SAFETY: as above.
                out.push(("AVX-512 with permuted table", unsafe { avx512_permuted(x) }));
            }
            if avx2_fma {
                // SAFETY: as above.
                out.push(("AVX2", unsafe { avx2(x) }));
            }
        }
        out
    }

    /// Every positive float whose bits are ≡ 0 mod 61 (35 million values spread over all
    /// exponents and table entries), the smallest subnormals and the values next to each
    /// subinterval edge of the table, through both the scalar and the 16-lane form.
    #[test]
    fn equals_the_reference_for_positive_floats() {
        let mut edges = Vec::new();
        for e in 0u32..256 {
            for i in 0u32..16 {
                let b = (OFF & 0x007f_ffff).wrapping_add(i << 19) & 0x007f_ffff;
                for d in [-1i32, 0, 1] {
                    edges.push(((e << 23) | b).wrapping_add_signed(d) & 0x7fff_ffff);
                }
            }
        }
        let strided = (0u32..0x7f80_0000).step_by(61);
        let all: Vec<u32> = strided.chain(edges).chain(0..4096).chain(0x7f7f_f000..0x7f80_0001).collect();
        for chunk in all.chunks(16) {
            let mut lanes = [1.0f32; 16];
            for (lane, &bits) in lanes.iter_mut().zip(chunk) {
                *lane = f32::from_bits(bits);
            }
            let out = log2_lanes(lanes);
            for (&x, &got) in lanes.iter().zip(&out) {
                check(x, got);
                assert_eq!(log2(x).to_bits(), got.to_bits(), "scalar and lane forms of log2({x:e})");
            }
            for (isa, vector) in vector_builds(lanes) {
                assert_eq!(vector.map(f32::to_bits), out.map(f32::to_bits), "{isa} build of log2 of {lanes:?}");
            }
        }
    }
}
