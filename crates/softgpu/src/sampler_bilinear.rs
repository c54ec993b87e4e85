//! Fixed-point bilinear lookups of one level of a 2D unorm8 texture over a stamp, in AVX-512: the
//! mipmap-free LINEAR case (every lane reads the base level, λ is not needed; S5's magnified
//! quads). A lane's two texels of a row are adjacent words of the packed buffer, so each row is one
//! 64-bit gather per lane, and the bytes mix in 16-bit lanes with `sampler_fixed`'s formula: the
//! packed kernel's bits. Stamps with a lane whose pair is not adjacent (REPEAT's seam,
//! CLAMP_TO_EDGE's edges) or whose coordinates are out of range go back to the packed kernel.

// Lane loops index several per-lane arrays at once (structure of arrays).
#![allow(clippy::needless_range_loop)]

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::{
    __m512i, _mm512_add_epi16, _mm512_castsi512_si256, _mm512_extracti64x4_epi64, _mm512_loadu_si512,
    _mm512_mask_i32gather_epi64, _mm512_maskz_mov_epi32, _mm512_min_epu32, _mm512_mullo_epi16, _mm512_packus_epi16,
    _mm512_permutexvar_epi16, _mm512_permutexvar_epi32, _mm512_set1_epi16, _mm512_set1_epi32, _mm512_setzero_si512,
    _mm512_shuffle_epi8, _mm512_srli_epi16, _mm512_storeu_si512, _mm512_sub_epi16,
};

use crate::fragment::{Lanes, STAMP_LANES};
use crate::sampler::{is_complete, lod_free, MagFilter, SamplerState, WrapMode};
use crate::sampler_fixed;
use crate::texture::{PackedLevel, Texture, TextureTarget};

const N: usize = STAMP_LANES;

/// An active lane's coordinates must be below this in magnitude (and not NaN), as the packed
/// kernel's set-up requires.
const LIMIT: f32 = 8_388_608.0;

/// A draw's lookups of one texture through [`stamp_avx512`], found once per draw: the texture's
/// packed texels, its base level and wrap modes. It exists only where the kernel covers every
/// stamp of the draw but those [`stamp_avx512`] refuses, and where the sampler's kernels run the
/// AVX-512 variant (so the CPU has AVX-512F and AVX-512BW).
#[derive(Clone, Copy, Debug)]
pub(crate) struct BilinearPlan<'a> {
    words: &'a [u32],
    level: PackedLevel,
    wrap: [WrapMode; 2],
}

impl<'a> BilinearPlan<'a> {
    /// The plan of implicit-LOD lookups of `texture` under `sampler`, where they take the kernel:
    /// a complete 2D unorm8 colour texture that filters in fixed point, no mipmaps and LINEAR
    /// either way (λ cannot matter: the base level, magnified), its texels packed.
    pub(crate) fn new(texture: &'a Texture, sampler: &SamplerState) -> Option<Self> {
        let packed = texture.packed();
        let covered = texture.target() == TextureTarget::D2
            && crate::sampler_stamp::kernel_isa() == crate::sampler_stamp::KernelIsa::Avx512
            && sampler_fixed::applies(texture, sampler)
            && is_complete(texture, sampler)
            && lod_free(sampler)
            && sampler.mag_filter == MagFilter::Linear
            && packed.complete
            && (2..=i32::MAX as usize).contains(&packed.words.len());
        if !covered {
            return None;
        }
        // The base level, as `LevelSetup` finds it (a complete texture has one).
        let base = sampler.base_level.min(texture.levels() - 1) as usize;
        let level = *packed.levels.get(base)?;
        Some(BilinearPlan { words: &packed.words, level, wrap: [sampler.wrap_s, sampler.wrap_t] })
    }

    /// [`stamp_avx512`] of this plan's texture at (s, t).
    #[inline(always)]
    pub(crate) fn sample(&self, s: &Lanes, t: &Lanes, lanes: u16) -> Option<([u32; N], u64)> {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: a plan exists only where `kernel_isa()` chose the AVX-512 variant, which
            // it does only on CPUs with AVX-512F and AVX-512BW.
            unsafe { stamp_avx512(self.words, &self.level, self.wrap, s, t, lanes) }
        }
        #[cfg(not(target_arch = "x86_64"))]
        None
    }
}

/// A stamp's taps on one level: per lane the packed-buffer index of the first texel of its
/// bottom row pair (row j0) and of its top row pair (row j1), and the weights of the second texel
/// along s and of the top row, in 256ths.
struct PairTaps {
    bottom: [i32; N],
    top: [i32; N],
    weight_s: [u32; N],
    weight_t: [u32; N],
}

/// [`sampler_fixed::linear_taps`] of every lane on `level`; None where an active lane's
/// coordinates are NaN or not below 2^23, or its two texels along s are not adjacent (i1 ≠ i0 + 1).
/// Inactive lanes compute at (0, 0).
#[inline(always)]
fn pair_taps(level: &PackedLevel, wrap: [WrapMode; 2], s: &Lanes, t: &Lanes, lanes: u16) -> Option<PairTaps> {
    let (width, height) = (level.width as i32, level.height as i32);
    let offset = level.offset as i32;
    let (repeat_s, repeat_t) = (wrap[0] == WrapMode::Repeat, wrap[1] == WrapMode::Repeat);
    let mut taps = PairTaps { bottom: [0; N], top: [0; N], weight_s: [0; N], weight_t: [0; N] };
    // One flag over all lanes rather than a return per lane, so the loop runs 16 lanes wide.
    let mut refused = false;
    for l in 0..N {
        let active = lanes & (1 << l) != 0;
        let in_range = s[l].abs() < LIMIT && t[l].abs() < LIMIT;
        refused |= active & !in_range;
        let (sl, tl) = if active & in_range { (s[l], t[l]) } else { (0.0, 0.0) };
        let (i0, i1, weight_s) = sampler_fixed::linear_taps(repeat_s, sl, width, crate::sampler_stamp::floor_in_range);
        let (j0, j1, weight_t) = sampler_fixed::linear_taps(repeat_t, tl, height, crate::sampler_stamp::floor_in_range);
        refused |= active & (i1 != i0 + 1);
        taps.bottom[l] = offset + j0 * width + i0;
        taps.top[l] = offset + j1 * width + i0;
        taps.weight_s[l] = weight_s as u32;
        taps.weight_t[l] = weight_t as u32;
    }
    (!refused).then_some(taps)
}

/// The fixed-point LINEAR lookup of every active lane of a stamp on `level` of a 2D texture whose
/// packed texels are `words`, as packed RGBA8 words (inactive lanes 0), and the texels read; the
/// bits of the packed kernel's fixed-point pass. None (nothing read) where the stamp needs the
/// packed kernel: see [`pair_taps`], no active lane, or `words` shorter than 2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw")]
#[inline]
pub(crate) fn stamp_avx512(
    words: &[u32],
    level: &PackedLevel,
    wrap: [WrapMode; 2],
    s: &Lanes,
    t: &Lanes,
    lanes: u16,
) -> Option<([u32; N], u64)> {
    if lanes == 0 || words.len() < 2 || words.len() > i32::MAX as usize {
        return None;
    }
    let taps = pair_taps(level, wrap, s, t, lanes)?;
    // The largest index whose pair (index, index + 1) lies in `words`. Taps lie inside their level
    // and the level inside `words`, so the clamp changes nothing; it bounds the gathers' reads.
    let last_pair = _mm512_set1_epi32((words.len() - 2) as i32);
    let bottom = _mm512_min_epu32(load_table(&taps.bottom), last_pair);
    let top = _mm512_min_epu32(load_table(&taps.top), last_pair);
    let (weight_s, weight_t) = (load_table(&taps.weight_s), load_table(&taps.weight_t));
    let base = words.as_ptr().cast::<i64>();
    let mut filtered = [_mm512_setzero_si512(); 2];
    for (half, out) in filtered.iter_mut().enumerate() {
        // Lanes 8·half .. 8·half + 8.
        let mask = (lanes >> (8 * half)) as u8;
        let (bottom, top) = if half == 0 {
            (_mm512_castsi512_si256(bottom), _mm512_castsi512_si256(top))
        } else {
            (_mm512_extracti64x4_epi64::<1>(bottom), _mm512_extracti64x4_epi64::<1>(top))
        };
        // SAFETY: each index is at most words.len() − 2 < 2^31 (the unsigned clamp above), so as
        // a signed 32-bit offset it is that index, and the 8 bytes at `base` + 4·index are
        // words[index] and words[index + 1], inside `words`; lanes outside `mask` read nothing.
        let (bottom, top) = unsafe {
            (
                _mm512_mask_i32gather_epi64::<4>(_mm512_setzero_si512(), mask, bottom, base),
                _mm512_mask_i32gather_epi64::<4>(_mm512_setzero_si512(), mask, top, base),
            )
        };
        // 16-bit lanes 4p + c: channel c of lane p's first texel, and of its second texel.
        let (first, second) = (load_table(&PAIR_TEXELS[0]), load_table(&PAIR_TEXELS[1]));
        let spread = load_table(&SPREAD[half]);
        let (ws, wt) = (_mm512_permutexvar_epi16(spread, weight_s), _mm512_permutexvar_epi16(spread, weight_t));
        let bottom_row = mix(_mm512_shuffle_epi8(bottom, first), _mm512_shuffle_epi8(bottom, second), ws);
        let top_row = mix(_mm512_shuffle_epi8(top, first), _mm512_shuffle_epi8(top, second), ws);
        *out = mix(bottom_row, top_row, wt);
    }
    // Bytes again (each value is below 256): 128-bit lane k holds lanes 2k, 2k + 1 of the first
    // half and then of the second; put the words back in lane order.
    let packed = _mm512_packus_epi16(filtered[0], filtered[1]);
    let order = load_table(&LANE_ORDER);
    let result = _mm512_maskz_mov_epi32(lanes, _mm512_permutexvar_epi32(order, packed));
    let mut out = [0u32; N];
    // SAFETY: `out` is 16 32-bit words (64 bytes, an unaligned store).
    unsafe { _mm512_storeu_si512(out.as_mut_ptr().cast(), result) };
    Some((out, 4 * lanes.count_ones() as u64))
}

/// The word of the packed result holding lane l: lanes 2k, 2k + 1 of each half sit in 128-bit
/// lane k (the first half's before the second's).
const LANE_ORDER: [u32; N] = [0, 1, 4, 5, 8, 9, 12, 13, 2, 3, 6, 7, 10, 11, 14, 15];

/// For each half of the lanes, the 16-bit element of a per-lane 32-bit vector (its low half)
/// that 16-bit lane 4p + c takes: lane 8·half + p's, so each lane's weight covers its 4 channels.
const SPREAD: [[u16; 32]; 2] = {
    let mut t = [[0u16; 32]; 2];
    let mut half = 0;
    while half < 2 {
        let mut i = 0;
        while i < 32 {
            t[half][i] = (2 * (8 * half + i / 4)) as u16;
            i += 1;
        }
        half += 1;
    }
    t
};

/// A 64-byte table as a vector.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
fn load_table<T: Copy, const K: usize>(table: &[T; K]) -> __m512i {
    const { assert!(std::mem::size_of::<[T; K]>() == 64) };
    // SAFETY: the table is 64 bytes (asserted above; an unaligned load).
    unsafe { _mm512_loadu_si512(table.as_ptr().cast()) }
}

/// The byte shuffle that widens the texel at byte `start` of each 64-bit pair to 16-bit lanes:
/// 128-bit lane k (pairs 2k, 2k + 1) becomes that texel's 4 channels of pair 2k, then of 2k + 1
/// (0x80 zeroes the high bytes).
const fn pair_texel(start: u8) -> [u8; 64] {
    let mut table = [0x80u8; 64];
    let mut lane = 0;
    while lane < 4 {
        let mut c = 0;
        while c < 4 {
            table[16 * lane + 2 * c] = start + c as u8;
            table[16 * lane + 8 + 2 * c] = 8 + start + c as u8;
            c += 1;
        }
        lane += 1;
    }
    table
}

/// [`pair_texel`] of each pair's first texel and of its second.
const PAIR_TEXELS: [[u8; 64]; 2] = [pair_texel(0), pair_texel(4)];

/// a + ⌊(w·(b − a) + 128)/256⌋ per 16-bit lane, as ⌊(a·(256 − w) + b·w + 128)/256⌋
/// ([`sampler_fixed::lerp_words`]): a, b ≤ 255 and w ≤ 255, so the sum stays below 2^16.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw")]
#[inline]
fn mix(a: __m512i, b: __m512i, w: __m512i) -> __m512i {
    let v = _mm512_sub_epi16(_mm512_set1_epi16(256), w);
    let sum = _mm512_add_epi16(_mm512_mullo_epi16(a, v), _mm512_mullo_epi16(b, w));
    _mm512_srli_epi16::<8>(_mm512_add_epi16(sum, _mm512_set1_epi16(128)))
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::sampler::{sample_general, LodSource, MagFilter, MinFilter, SampleRequest, SamplerState};
    use crate::texture::{Texture, TextureFormat, TextureTarget};

    /// A xorshift generator.
    struct Rng(u32);

    impl Rng {
        fn next(&mut self) -> u32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 17;
            self.0 ^= self.0 << 5;
            self.0
        }

        fn unit(&mut self) -> f32 {
            (self.next() >> 8) as f32 / 16_777_216.0
        }
    }

    #[test]
    fn pair_kernel_gives_the_general_paths_bytes() {
        if !(std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("avx512bw")) {
            return;
        }
        let mut rng = Rng(0x5eed_b11e);
        for (w, h) in [(64u32, 64u32), (37, 20), (512, 4), (2, 2)] {
            let mut texture = Texture::new(TextureTarget::D2, TextureFormat::Rgba8, w, h, 1).expect("valid texture");
            let texels: Vec<[f32; 4]> =
                (0..w * h).map(|_| std::array::from_fn(|_| (rng.next() % 256) as f32 / 255.0)).collect();
            texture.upload_face(0, 0, &texels).expect("level 0 fits");
            let packed = texture.packed();
            let level = packed.levels[0];
            let (mut taken, mut stamps) = (0, 0);
            for wrap in [[WrapMode::Repeat, WrapMode::Repeat], [WrapMode::ClampToEdge, WrapMode::Repeat]] {
                let sampler = SamplerState {
                    wrap_s: wrap[0],
                    wrap_t: wrap[1],
                    min_filter: MinFilter::Linear,
                    mag_filter: MagFilter::Linear,
                    ..Default::default()
                };
                for _ in 0..2000 {
                    let (s0, t0) = (rng.unit() * 3.0 - 1.0, rng.unit() * 3.0 - 1.0);
                    let step = rng.unit() / (4.0 * w as f32);
                    let s: Lanes = std::array::from_fn(|l| s0 + (l % 4) as f32 * step);
                    let t: Lanes = std::array::from_fn(|l| t0 + (l / 4) as f32 * step);
                    let lanes = if rng.next() & 1 == 0 { u16::MAX } else { rng.next() as u16 };
                    stamps += 1;
                    // SAFETY: the CPU has AVX-512F and AVX-512BW (checked above).
                    let fast = unsafe { stamp_avx512(&packed.words, &level, wrap, &s, &t, lanes) };
                    let Some((words, count)) = fast else {
                        continue;
                    };
                    taken += 1;
                    let coords = [s, t, [0.0; N]];
                    let request =
                        SampleRequest { coords: &coords, lanes, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
                    let mut fetches = 0;
                    let general = sample_general(&texture, &sampler, &request, &mut fetches);
                    for l in 0..N {
                        let expected = if lanes & (1 << l) != 0 {
                            (0..4).fold(0u32, |word, c| word | ((general[c][l] * 255.0).round() as u32) << (8 * c))
                        } else {
                            0
                        };
                        assert_eq!(words[l], expected, "{w}x{h} {wrap:?} lane {l} s {s:?} t {t:?} lanes {lanes:#x}");
                    }
                    assert_eq!(count, fetches);
                }
            }
            // Most stamps of the wider textures have no lane on a seam or edge.
            assert!(w < 32 || taken * 10 > stamps * 6, "{w}x{h}: {taken} of {stamps} stamps");
        }
    }
}
