//! The instruction-set paths the back end is compiled for (scalar SSE2, AVX2 + FMA, AVX-512),
//! detected at run time. Every path runs the same Rust code and gives the same bits: integer and
//! fixed-point stages are exact, and float code is never contracted into FMAs.

/// An instruction-set path of the back end.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SimdPath {
    /// The baseline target (SSE2 on x86-64).
    Scalar,
    /// AVX2 with FMA, BMI1/2, LZCNT and POPCNT.
    Avx2,
    /// AVX-512 F, BW, DQ and VL on top of the AVX2 path's extensions.
    Avx512,
}

impl SimdPath {
    /// Every path, slowest first.
    pub const ALL: [SimdPath; 3] = [SimdPath::Scalar, SimdPath::Avx2, SimdPath::Avx512];

    /// The path's name, as `SOFTGPU_SIMD` takes it.
    pub fn name(self) -> &'static str {
        match self {
            SimdPath::Scalar => "scalar",
            SimdPath::Avx2 => "avx2",
            SimdPath::Avx512 => "avx512",
        }
    }

    /// True when this CPU can run the path.
    pub fn is_supported(self) -> bool {
        match self {
            SimdPath::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
                    && std::arch::is_x86_feature_detected!("bmi1")
                    && std::arch::is_x86_feature_detected!("bmi2")
                    && std::arch::is_x86_feature_detected!("lzcnt")
                    && std::arch::is_x86_feature_detected!("popcnt")
            }
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 => {
                SimdPath::Avx2.is_supported()
                    && std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512bw")
                    && std::arch::is_x86_feature_detected!("avx512dq")
                    && std::arch::is_x86_feature_detected!("avx512vl")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The fastest supported path, or the one the environment variable `SOFTGPU_SIMD` names
    /// (`scalar`, `avx2`, `avx512`; an unsupported or unknown name falls back to the fastest).
    pub fn detect() -> SimdPath {
        let fastest = Self::ALL.into_iter().rev().find(|p| p.is_supported()).unwrap_or(SimdPath::Scalar);
        match std::env::var("SOFTGPU_SIMD") {
            Ok(name) => Self::ALL.into_iter().find(|p| p.name() == name && p.is_supported()).unwrap_or(fastest),
            Err(_) => fastest,
        }
    }
}
