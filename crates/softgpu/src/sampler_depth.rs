//! Compared-depth lookups of single-level 2D shadow maps over a stamp: CLAMP_TO_EDGE, NEAREST or
//! LINEAR (2×2 PCF) without mipmaps, D24/D32F render targets read in place or stored depths, one
//! lookup or the sum of several offset taps ([`sample_taps_sum`]), all four channels or only red
//! ([`sample_red`], [`sample_taps_sum_red`]: no filtered constant, no expansion); the general
//! path's bits.
//!
//! Everything is structure of arrays over the 16 lanes and branch-free per lane, so the loops
//! vectorize (gathers from the surface's storage included): the tiled addresses are computed in
//! lanes, lazily filled tiles are found once per tap from the lanes' bounding box, and a 24-bit
//! depth k is compared as an integer against thresholds found once per lookup from the
//! reference — `ref ≤ k / (2^24 − 1)` (rounded to f32, as the general path divides) holds exactly
//! for k at or above one integer, so the four divisions per lane and tap become integer compares.

// Lane loops index several per-lane arrays at once (structure of arrays).
#![allow(clippy::needless_range_loop)]

use std::cell::RefCell;

use crate::fragment::{Lanes, STAMP_LANES};
use crate::sampler::{
    is_complete, lod_free, sample, DepthTextureMode, MagFilter, SampleRequest, SamplerState, WrapMode,
};
use crate::sampler_stamp::{kernel_isa, max_f, min_f, KernelIsa};
use crate::state::CompareFunction;
use crate::target::{Surface, TILE_SIZE};
use crate::texture::{TargetTexels, Texture, TextureTarget};

const N: usize = STAMP_LANES;

/// 2^24 − 1: a D24 value k stands for k / D24_MAX.
const D24_MAX: f32 = 16_777_215.0;

/// The depth of a D24 value, as the general path converts it.
#[inline(always)]
fn d24_depth(k: u32) -> f32 {
    k as f32 / D24_MAX
}

/// Where the level's depths are read.
#[derive(Clone, Copy)]
enum Depths<'a> {
    /// A 24-bit depth buffer in its tiled layout.
    D24(&'a Surface<u32>),
    /// A float depth buffer in its tiled layout.
    D32F(&'a Surface<f32>),
    /// Stored texels, row-major, the depth in red.
    Stored(&'a [[f32; 4]]),
}

/// One configuration the kernel covers, resolved once per call.
#[derive(Clone, Copy)]
struct Plan<'a> {
    depths: Depths<'a>,
    width: i32,
    height: i32,
    /// LINEAR (2×2 PCF) or NEAREST: without mipmaps λ cannot change the filter.
    linear: bool,
    compare: CompareFunction,
    mode: DepthTextureMode,
}

/// The kernel's plan for this texture and sampler, or None where `sampler::sample` must decide.
fn plan<'a>(texture: &'a Texture, sampler: &SamplerState) -> Option<Plan<'a>> {
    let compare = sampler.compare?;
    if texture.target() != TextureTarget::D2
        || !texture.format().is_depth()
        || !lod_free(sampler)
        || sampler.wrap_s != WrapMode::ClampToEdge
        || sampler.wrap_t != WrapMode::ClampToEdge
        || !is_complete(texture, sampler)
    {
        return None;
    }
    // λ is never computed (`lod_free`), so every lane reads the base level with the
    // magnification filter, as `select_levels` gives for λ = 0.
    let base = sampler.base_level.min(texture.levels() - 1);
    let level = texture.level(0, base);
    let depths = match &level.target {
        Some(TargetTexels::D24(s)) => Depths::D24(s),
        Some(TargetTexels::D32F(s)) => Depths::D32F(s),
        Some(_) => return None,
        None => Depths::Stored(&level.texels),
    };
    Some(Plan {
        depths,
        width: level.width as i32,
        height: level.height as i32,
        linear: sampler.mag_filter == MagFilter::Linear,
        compare,
        mode: sampler.depth_mode,
    })
}

/// Whether [`sample`] takes this kernel for the texture and sampler.
pub fn covers(texture: &Texture, sampler: &SamplerState) -> bool {
    plan(texture, sampler).is_some()
}

/// The hook of `sampler::sample`: the lookup, or None where this kernel does not cover the
/// configuration.
#[inline]
pub(crate) fn sample_covered(
    texture: &Texture,
    sampler: &SamplerState,
    request: &SampleRequest<'_>,
    fetches: &mut u64,
) -> Option<[Lanes; 4]> {
    let plan = plan(texture, sampler)?;
    let (filtered, one) = run::<true>(&plan, request, None, fetches);
    Some(expand(plan.mode, request.lanes, &filtered, &one))
}

/// The red channel of `sampler::sample` (the comparison under LUMINANCE and INTENSITY, 0 under
/// ALPHA; inactive lanes 0), without the other three: what a program reading `shadow2D(…).r`
/// needs. Texels read are added to `fetches`.
pub fn sample_red(texture: &Texture, sampler: &SamplerState, request: &SampleRequest<'_>, fetches: &mut u64) -> Lanes {
    let Some(plan) = plan(texture, sampler) else {
        return sample(texture, sampler, request, fetches)[0];
    };
    let (filtered, _) = run::<false>(&plan, request, None, fetches);
    red(plan.mode, request.lanes, &filtered)
}

/// Σ over `offsets` of `sample(texture, sampler, request with (s + dx, t + dy))`, added per lane
/// and channel in the order given, from 0 (N-tap percentage-closer filtering in one call; the bits
/// of the loop over `sample`). Texels read are added to `fetches`.
pub fn sample_taps_sum(
    texture: &Texture,
    sampler: &SamplerState,
    request: &SampleRequest<'_>,
    offsets: &[[f32; 2]],
    fetches: &mut u64,
) -> [Lanes; 4] {
    if let Some(plan) = plan(texture, sampler) {
        let (filtered, one) =
            TAPS_WINDOW.with_borrow_mut(|window| run::<true>(&plan, request, Some((offsets, window)), fetches));
        return expand(plan.mode, request.lanes, &filtered, &one);
    }
    taps_sum_general(texture, sampler, request, offsets, fetches)
}

/// The red channel of [`sample_taps_sum`] (the bits of its channel 0) without the other three.
pub fn sample_taps_sum_red(
    texture: &Texture,
    sampler: &SamplerState,
    request: &SampleRequest<'_>,
    offsets: &[[f32; 2]],
    fetches: &mut u64,
) -> Lanes {
    let Some(plan) = plan(texture, sampler) else {
        return taps_sum_general(texture, sampler, request, offsets, fetches)[0];
    };
    let (filtered, _) =
        TAPS_WINDOW.with_borrow_mut(|window| run::<false>(&plan, request, Some((offsets, window)), fetches));
    red(plan.mode, request.lanes, &filtered)
}

/// [`sample_taps_sum`] as the loop over `sample` (configurations the kernel does not cover).
fn taps_sum_general(
    texture: &Texture,
    sampler: &SamplerState,
    request: &SampleRequest<'_>,
    offsets: &[[f32; 2]],
    fetches: &mut u64,
) -> [Lanes; 4] {
    let mut sum = [[0.0f32; N]; 4];
    for &[dx, dy] in offsets {
        let mut coords = *request.coords;
        for l in 0..N {
            coords[0][l] = request.coords[0][l] + dx;
            coords[1][l] = request.coords[1][l] + dy;
        }
        let tap = sample(texture, sampler, &SampleRequest { coords: &coords, ..*request }, fetches);
        for ch in 0..4 {
            for l in 0..N {
                sum[ch][l] += tap[ch][l];
            }
        }
    }
    sum
}

/// The offsets of the taps to sum, and the window they are read through.
type SummedTaps<'a> = (&'a [[f32; 2]], &'a mut Window<MAX_LINES>);

thread_local! {
    /// The window of the taps, kept per thread: 4 KB that a window built per call zeroed
    /// through a `memset` call (every vector register spilled around it; 3.5 % of S2b), though
    /// `fill` writes all that is read. (Borrowed here, outside the ISA builds: a closure inside
    /// them is compiled without their features.)
    static TAPS_WINDOW: RefCell<Window<MAX_LINES>> = const { RefCell::new(Window::EMPTY) };
}

/// The filtered comparison of the lookup or the sum of the taps' (every lane), and with `ONE` the
/// filtered constant 1 likewise (LUMINANCE's alpha; else left 1), for [`expand`] or [`red`].
fn run<const ONE: bool>(
    plan: &Plan<'_>,
    request: &SampleRequest<'_>,
    taps: Option<SummedTaps<'_>>,
    fetches: &mut u64,
) -> (Lanes, Lanes) {
    if request.lanes == 0 {
        return ([0.0; N], [0.0; N]);
    }
    // Only LUMINANCE shows the filtered constant (in alpha).
    let one = ONE && plan.mode == DepthTextureMode::Luminance;
    match (kernel_isa(), one) {
        // SAFETY: kernel_isa() chose the variant from the CPU's features.
        #[cfg(target_arch = "x86_64")]
        (KernelIsa::Avx512, true) => unsafe { run_avx512::<true>(plan, request, taps, fetches) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        (KernelIsa::Avx512, false) => unsafe { run_avx512::<false>(plan, request, taps, fetches) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        (KernelIsa::Avx2, true) => unsafe { run_avx2::<true>(plan, request, taps, fetches) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        (KernelIsa::Avx2, false) => unsafe { run_avx2::<false>(plan, request, taps, fetches) },
        (_, true) => run_body::<false, true>(plan, request, taps, fetches),
        (_, false) => run_body::<false, false>(plan, request, taps, fetches),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn run_avx512<const ONE: bool>(
    plan: &Plan<'_>,
    request: &SampleRequest<'_>,
    taps: Option<SummedTaps<'_>>,
    fetches: &mut u64,
) -> (Lanes, Lanes) {
    run_body::<true, ONE>(plan, request, taps, fetches)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn run_avx2<const ONE: bool>(
    plan: &Plan<'_>,
    request: &SampleRequest<'_>,
    taps: Option<SummedTaps<'_>>,
    fetches: &mut u64,
) -> (Lanes, Lanes) {
    run_body::<false, ONE>(plan, request, taps, fetches)
}

/// How the comparison is evaluated per texel.
#[derive(Clone, Copy)]
enum Test {
    /// D24: lit exactly where `k − lo < hi − lo` (unsigned: lo ≤ k < hi), inverted with `invert`.
    D24 { lo: [u32; N], hi: [u32; N], invert: bool },
    /// Float depths: `reference FUNC depth`.
    Float { reference: [f32; N], compare: CompareFunction },
}

/// min{k : f(k) ≥ r} and min{k : f(k) > r} for a reference r ∈ [0, 1], where f(k) = k / (2^24 − 1)
/// rounded to f32 (monotone in k). With x = r·(2^24 − 1) (exact in f64): f(⌈x⌉) ≥ r, and below
/// ⌈x⌉ − 1 every k/(2^24 − 1) lies more than half an ulp under r, so the first threshold is ⌈x⌉ − 1
/// or ⌈x⌉; likewise f(k) ≤ r for k ≤ ⌊x⌋ and f(⌊x⌋ + 2) > r, so the second is ⌊x⌋ + 1 or ⌊x⌋ + 2.
/// (Checked for every f(k) and its neighbours by a test.)
#[inline(always)]
fn d24_thresholds(r: f32) -> (u32, u32) {
    debug_assert!((0.0..=1.0).contains(&r));
    let x = r as f64 * D24_MAX as f64;
    // SAFETY: r ∈ [0, 1] (callers clamp it and replace NaN), so x ∈ [0, 2^24 − 1]: finite and in
    // u32's range, where the conversion truncates, which is ⌊x⌋ (unchecked, it vectorizes; the
    // saturating `as` was converted lane by lane).
    let floor: u32 = unsafe { x.to_int_unchecked() };
    let ceil = floor + ((floor as f64) < x) as u32;
    let below = ceil.wrapping_sub(1);
    let ge = if ceil > 0 && d24_depth(below) >= r { below } else { ceil };
    let gt = if d24_depth(floor + 1) > r { floor + 1 } else { floor + 2 };
    (ge, gt)
}

impl Test {
    #[inline(always)]
    fn new(plan: &Plan<'_>, r: &[f32; N]) -> Test {
        // The general path's reference: r clamped to [0, 1] (NaN stays NaN).
        let mut reference = [0.0f32; N];
        for l in 0..N {
            reference[l] = r[l].clamp(0.0, 1.0);
        }
        let Depths::D24(_) = plan.depths else {
            return Test::Float { reference, compare: plan.compare };
        };
        let (mut ge, mut gt, mut nan) = ([0u32; N], [0u32; N], [false; N]);
        for l in 0..N {
            nan[l] = reference[l].is_nan();
            (ge[l], gt[l]) = d24_thresholds(if nan[l] { 0.0 } else { reference[l] });
        }
        // lit ⟺ lo ≤ k < hi: ref ≤ f(k) ⟺ k ≥ ge, ref < f(k) ⟺ k ≥ gt.
        use CompareFunction as F;
        let (none, all) = ([0u32; N], [u32::MAX; N]);
        let (mut lo, mut hi) = match plan.compare {
            F::Never | F::Always => (none, none),
            F::LessEqual => (ge, all),
            F::Less => (gt, all),
            F::GreaterEqual => (none, gt),
            F::Greater => (none, ge),
            F::Equal | F::NotEqual => (ge, gt),
        };
        // A NaN reference fails every comparison but NOTEQUAL and ALWAYS (the empty range,
        // inverted for those two).
        for l in 0..N {
            lo[l] = if nan[l] { 0 } else { lo[l] };
            hi[l] = if nan[l] { 0 } else { hi[l] };
        }
        Test::D24 { lo, hi, invert: matches!(plan.compare, F::NotEqual | F::Always) }
    }
}

/// Texel coordinates and weights of one tap for all lanes, as `sampler::taps` computes them
/// under CLAMP_TO_EDGE.
struct Taps {
    i0: [i32; N],
    i1: [i32; N],
    alpha: [f32; N],
}

/// x truncated, for x ∈ [−1, 2^24] (no saturation or NaN handling, so it vectorizes).
#[inline(always)]
fn trunc_small(x: f32) -> i32 {
    debug_assert!(x.abs() <= 16_777_216.0);
    // SAFETY: callers pass clamped coordinates times the level size: finite, |x| ≤ 16385.
    unsafe { x.to_int_unchecked::<i32>() }
}

/// CLAMP_TO_EDGE taps of one axis: non-finite coordinates read as 0, u = clamp(s, 0, 1)·n;
/// LINEAR takes ⌊u′⌋ and the next texel (clamped) with u′ = clamp(u, ½, n − ½) − ½ ≥ 0, so ⌊u′⌋
/// is truncation; NEAREST the texel under u, at most the last. (`clamp` of non-NaN values is max
/// then min; a −0 from either only ever meets the clamps and truncation, where it is +0.)
#[inline(always)]
fn axis_taps<const LINEAR: bool>(coord: &[f32; N], size: i32) -> Taps {
    let mut t = Taps { i0: [0; N], i1: [0; N], alpha: [0.0; N] };
    let n = size as f32;
    let last = size - 1;
    for l in 0..N {
        let s = coord[l];
        let s = if s.abs() < f32::INFINITY { s } else { 0.0 };
        let u = min_f(max_f(s, 0.0), 1.0) * n;
        if LINEAR {
            let uu = min_f(max_f(u, 0.5), n - 0.5) - 0.5;
            let i0 = trunc_small(uu);
            t.alpha[l] = uu - i0 as f32;
            t.i0[l] = i0;
            t.i1[l] = (i0 + 1).min(last);
        } else {
            let i = trunc_small(u).min(last);
            t.i0[l] = i;
            t.i1[l] = i;
        }
    }
    t
}

/// log2 of the tile side: tiles are square powers of two of 4×4 stamps.
const TILE_SHIFT: i32 = TILE_SIZE.trailing_zeros() as i32;
const _: () = assert!(TILE_SIZE.is_power_of_two() && TILE_SIZE >= 8);
/// Mask of a block's column (or row) inside its tile.
const BLOCKS_MASK: i32 = (TILE_SIZE / 4) as i32 - 1;

/// The column's share of a pixel's storage index (`Surface::index` = column part + row part):
/// tile column · 4096, block column · 16, then the lane bits of x (bit 1 → 4, bit 0 → 1).
#[inline(always)]
fn column_part(i: i32) -> i32 {
    ((i >> TILE_SHIFT) << (2 * TILE_SHIFT)) | (((i >> 2) & BLOCKS_MASK) << 4) | (((i >> 1) & 1) << 2) | (i & 1)
}

/// The row's share: tile row · tiles across · 4096, block row · 256, lane bits of y (bit 1 → 8,
/// bit 0 → 2).
#[inline(always)]
fn row_part(j: i32, tiles_x: i32) -> i32 {
    (((j >> TILE_SHIFT) * tiles_x) << (2 * TILE_SHIFT))
        | (((j >> 2) & BLOCKS_MASK) << (TILE_SHIFT + 2))
        | (((j >> 1) & 1) << 3)
        | ((j & 1) << 1)
}

/// Where a lookup's texels lie in a tiled surface, found once from the lanes' bounding rectangle.
#[derive(Clone, Copy)]
enum Region<T> {
    /// Within one lazily filled tile: every texel is this value.
    Fill(T),
    /// Within 2×2 tiles (tx0, ty0)..: gathered from storage, each lane taking its tile's fill
    /// where it has one; `fills` in the order (0, 0) (1, 0) (0, 1) (1, 1), None: stored.
    Tiles { tx0: i32, ty0: i32, fills: [Option<T>; 4] },
    /// Spread over more tiles (rare): pixel by pixel through `Surface::get`.
    Spread,
}

/// The region of texels [i_lo, i_hi] × [j_lo, j_hi].
#[inline(always)]
fn region<T: Copy>(surface: &Surface<T>, (i_lo, i_hi): (i32, i32), (j_lo, j_hi): (i32, i32)) -> Region<T> {
    let (tx0, ty0) = (i_lo >> TILE_SHIFT, j_lo >> TILE_SHIFT);
    let (wide, high) = ((i_hi >> TILE_SHIFT) - tx0, (j_hi >> TILE_SHIFT) - ty0);
    if wide > 1 || high > 1 {
        return Region::Spread;
    }
    let tiles_x = surface.tiles().0 as i32;
    // A tile beyond the rectangle repeats one inside it (no lane reads it).
    let (bottom, top) = (ty0 * tiles_x + tx0, (ty0 + high) * tiles_x + tx0);
    let fills = [bottom, bottom + wide, top, top + wide].map(|tile| surface.lazy_fill(tile as usize));
    match fills[0] {
        Some(v) if wide == 0 && high == 0 => Region::Fill(v),
        _ => Region::Tiles { tx0, ty0, fills },
    }
}

/// A depth storage word: 32 bits, every bit pattern a valid value.
trait Word: Copy + Default {
    fn from_bits(bits: u32) -> Self;
}

impl Word for u32 {
    #[inline(always)]
    fn from_bits(bits: u32) -> Self {
        bits
    }
}

impl Word for f32 {
    #[inline(always)]
    fn from_bits(bits: u32) -> Self {
        f32::from_bits(bits)
    }
}

/// Per lane `fill[l]` where `lazy[l]` is all ones, else `storage[index[l]]`, each index below
/// `storage.len()` (the caller's proof; under a lazy fill the storage is stale but initialized).
/// With `GATHER16` (only in the AVX-512 variant) one masked 16-lane `vpgatherdd`: the lane loops
/// compiled to partial gathers and selects reassembled through the stack, and the reload of the
/// pieces stalled on store forwarding (a fifth of S2b's kernel time).
#[inline(always)]
fn gather<T: Word, const GATHER16: bool>(storage: &[T], index: &[i32; N], fill: &[T; N], lazy: &[u32; N]) -> [T; N] {
    #[cfg(target_arch = "x86_64")]
    if GATHER16 {
        // SAFETY: GATHER16 is true only under `run_avx512`, which runs where the CPU has
        // AVX-512F; the indices are in bounds, as the caller proves.
        return unsafe { gather16(storage, index, fill, lazy) };
    }
    let mut out = [T::default(); N];
    for l in 0..N {
        debug_assert!((index[l] as usize) < storage.len());
        // SAFETY: in bounds, as the caller proves.
        let stored = unsafe { *storage.get_unchecked(index[l] as usize) };
        out[l] = if lazy[l] != 0 { fill[l] } else { stored };
    }
    out
}

/// [`gather`] as one masked AVX-512 gather of 32-bit words (lazy lanes are not loaded).
///
/// # Safety
/// The CPU has AVX-512F and every `index[l]` of a lane with `lazy[l] == 0` is below
/// `storage.len()`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn gather16<T: Word>(storage: &[T], index: &[i32; N], fill: &[T; N], lazy: &[u32; N]) -> [T; N] {
    use std::arch::x86_64::{
        _mm512_loadu_si512, _mm512_mask_i32gather_epi32, _mm512_storeu_si512, _mm512_testn_epi32_mask,
    };
    const { assert!(std::mem::size_of::<T>() == 4) };
    for l in 0..N {
        debug_assert!(lazy[l] != 0 || (index[l] >= 0 && (index[l] as usize) < storage.len()));
    }
    let mut bits = [0u32; N];
    // SAFETY: `index`, `fill`, `lazy` and `bits` are 16 32-bit words each (64 bytes, unaligned
    // loads and stores); the gather reads the 4-byte words `storage[index[l]]` (scale 4 =
    // size_of::<T>()) of the lanes with `lazy[l] == 0` only, each in bounds by the contract.
    unsafe {
        let offsets = _mm512_loadu_si512(index.as_ptr().cast());
        let fills = _mm512_loadu_si512(fill.as_ptr().cast());
        let lazy = _mm512_loadu_si512(lazy.as_ptr().cast());
        let stored = _mm512_testn_epi32_mask(lazy, lazy);
        let words = _mm512_mask_i32gather_epi32::<4>(fills, stored, offsets, storage.as_ptr().cast());
        _mm512_storeu_si512(bits.as_mut_ptr().cast(), words);
    }
    bits.map(T::from_bits)
}

/// Texel (i, j) of every lane from a tiled surface, `column` and `row` its [`column_parts`] and
/// [`row_parts`]. The storage is gathered even under a lazy fill (stale, but initialized memory),
/// then each lane takes its tile's fill where it has one, by selects.
#[inline(always)]
fn read_corner<T: Word, const GATHER16: bool>(
    surface: &Surface<T>,
    region: &Region<T>,
    (i, j): (&[i32; N], &[i32; N]),
    (column, row): (&[i32; N], &[i32; N]),
) -> [T; N] {
    let mut out = [T::default(); N];
    match *region {
        Region::Fill(v) => out = [v; N],
        Region::Spread => {
            for l in 0..N {
                out[l] = surface.get(i[l] as u32, j[l] as u32);
            }
        }
        Region::Tiles { tx0, ty0, fills } => {
            let storage = surface.storage();
            // The indices in one 32-bit loop, then the gather (one instruction with 32-bit lanes).
            let mut index = [0i32; N];
            for l in 0..N {
                index[l] = column[l] + row[l];
            }
            if fills.iter().all(Option::is_none) {
                // In bounds, as below.
                return gather::<T, GATHER16>(storage, &index, &[T::default(); N], &[0; N]);
            }
            // Each lane's tile fill, by selects.
            let (mut v, mut z) = ([T::default(); 4], [0u32; 4]);
            for k in 0..4 {
                (v[k], z[k]) = (fills[k].unwrap_or_default(), if fills[k].is_some() { u32::MAX } else { 0 });
            }
            let (mut fill, mut lazy) = ([T::default(); N], [0u32; N]);
            for l in 0..N {
                let (right, up) = ((i[l] >> TILE_SHIFT) != tx0, (j[l] >> TILE_SHIFT) != ty0);
                let (bottom, top) = (if right { v[1] } else { v[0] }, if right { v[3] } else { v[2] });
                let (bottom_lazy, top_lazy) = (if right { z[1] } else { z[0] }, if right { z[3] } else { z[2] });
                (fill[l], lazy[l]) = if up { (top, top_lazy) } else { (bottom, bottom_lazy) };
            }
            // In bounds: the taps are clamped into the level (0 ≤ i < width, 0 ≤ j < height), and
            // column part + row part is `Surface::index(i, j)` (tested), which is below tiles
            // across · tiles down · TILE_PIXELS = the storage's length.
            out = gather::<T, GATHER16>(storage, &index, &fill, &lazy);
        }
    }
    out
}

/// Whether two lines hold the same index in every lane.
#[inline(always)]
fn same_lanes(a: &[i32; N], b: &[i32; N]) -> bool {
    let mut same = true;
    for l in 0..N {
        same &= a[l] == b[l];
    }
    same
}

/// [`column_part`] of each lane.
#[inline(always)]
fn column_parts(i: &[i32; N]) -> [i32; N] {
    let mut out = [0; N];
    for l in 0..N {
        out[l] = column_part(i[l]);
    }
    out
}

/// [`row_part`] of each lane.
#[inline(always)]
fn row_parts(j: &[i32; N], tiles_x: i32) -> [i32; N] {
    let mut out = [0; N];
    for l in 0..N {
        out[l] = row_part(j[l], tiles_x);
    }
    out
}

/// 1 where a D24 value lies in [lo, hi) (inverted with `invert`), else 0.
#[inline(always)]
fn lit_d24(raw: &[u32; N], lo: &[u32; N], hi: &[u32; N], invert: bool) -> [f32; N] {
    let mut lit = [0.0f32; N];
    for l in 0..N {
        let inside = raw[l].wrapping_sub(lo[l]) < hi[l].wrapping_sub(lo[l]);
        lit[l] = if inside != invert { 1.0 } else { 0.0 };
    }
    lit
}

/// 1 where `reference FUNC depth`, else 0.
#[inline(always)]
pub(crate) fn lit_float(reference: &[f32; N], compare: CompareFunction, depth: &[f32; N]) -> [f32; N] {
    let mut lit = [0.0f32; N];
    macro_rules! compare_all {
        ($op:tt) => {
            for l in 0..N {
                lit[l] = if reference[l] $op depth[l] { 1.0 } else { 0.0 };
            }
        };
    }
    match compare {
        CompareFunction::Never => {}
        CompareFunction::Less => compare_all!(<),
        CompareFunction::Equal => compare_all!(==),
        CompareFunction::LessEqual => compare_all!(<=),
        CompareFunction::Greater => compare_all!(>),
        CompareFunction::NotEqual => compare_all!(!=),
        CompareFunction::GreaterEqual => compare_all!(>=),
        CompareFunction::Always => lit = [1.0; N],
    }
    lit
}

/// The most distinct offsets per axis, and lines (texel columns or rows), that one window of
/// [`sample_taps_sum`] holds; more fall back to a window per tap.
const MAX_LINES: usize = 6;

/// The texel lines the coordinates of one axis read, each once (taps one texel apart share
/// lines: 16 taps in a 4×4 pattern read 5 columns and 5 rows instead of 32 of each).
struct Lines<const L: usize> {
    /// Texel index per lane of each distinct line.
    index: [[i32; N]; L],
    count: usize,
    /// Per coordinate: its first and second line (equal under NEAREST) and LINEAR's weight.
    first: [usize; L],
    second: [usize; L],
    alpha: [[f32; N]; L],
}

impl<const L: usize> Lines<L> {
    const EMPTY: Self = Lines { index: [[0; N]; L], count: 0, first: [0; L], second: [0; L], alpha: [[0.0; N]; L] };

    /// Adds the lines of `coords` (at most L) in a level of `size` texels; false beyond L lines.
    /// (Built in place: the callers' windows are large to move.)
    #[inline(always)]
    fn add<const LINEAR: bool>(&mut self, coords: impl Iterator<Item = [f32; N]>, size: i32) -> bool {
        for (c, coord) in coords.enumerate() {
            let taps = axis_taps::<LINEAR>(&coord, size);
            let Some(first) = self.find_or_add(&taps.i0) else { return false };
            let second = if LINEAR { self.find_or_add(&taps.i1) } else { Some(first) };
            let Some(second) = second else { return false };
            (self.first[c], self.second[c]) = (first, second);
            self.alpha[c] = taps.alpha;
        }
        true
    }

    #[inline(always)]
    fn find_or_add(&mut self, index: &[i32; N]) -> Option<usize> {
        for k in 0..self.count {
            if same_lanes(&self.index[k], index) {
                return Some(k);
            }
        }
        if self.count == L {
            return None;
        }
        self.index[self.count] = *index;
        self.count += 1;
        Some(self.count - 1)
    }

    /// The smallest and largest texel index over the lines and lanes.
    #[inline(always)]
    fn bounds(&self) -> (i32, i32) {
        // Per lane over the lines (a vector min and max per line), then across the lanes once.
        let (mut lo, mut hi) = (self.index[0], self.index[0]);
        for line in &self.index[1..self.count] {
            for l in 0..N {
                lo[l] = lo[l].min(line[l]);
                hi[l] = hi[l].max(line[l]);
            }
        }
        (lanes_min(lo), lanes_max(hi))
    }

    /// [`Lines::bounds`] of the lines of one coordinate: its i0 and, where distinct, its i1, and
    /// i0 ≤ i1 in every lane (i1 is i0 + 1 clamped to the last texel, which i0 is at most), so the
    /// first line holds the smallest index and the last the largest. (The single lookup's case:
    /// two reductions instead of `bounds`' chain of dependent compares over every lane and line.
    /// Written for many lines, lanes reduced per line, it made the 16-tap windows slower.)
    #[inline(always)]
    fn bounds_of_one_coordinate(&self) -> (i32, i32) {
        debug_assert!((1..=2).contains(&self.count));
        (lanes_min(self.index[0]), lanes_max(self.index[self.count - 1]))
    }
}

/// The smallest lane of `v`, reduced by halves of fixed size (each step one vector operation; a loop
/// over the widths compiled to scalar code).
#[inline(always)]
fn lanes_min(v: [i32; N]) -> i32 {
    lanes_reduce(v, i32::min)
}

/// The largest lane of `v`, as [`lanes_min`].
#[inline(always)]
fn lanes_max(v: [i32; N]) -> i32 {
    lanes_reduce(v, i32::max)
}

#[inline(always)]
fn lanes_reduce(v: [i32; N], f: impl Fn(i32, i32) -> i32) -> i32 {
    const { assert!(N == 16) };
    let mut eight = [0i32; 8];
    for l in 0..8 {
        eight[l] = f(v[l], v[l + 8]);
    }
    let mut four = [0i32; 4];
    for l in 0..4 {
        four[l] = f(eight[l], eight[l + 4]);
    }
    f(f(four[0], four[2]), f(four[1], four[3]))
}

/// The comparison results (1 or 0) of every texel the taps read: row r, column c for all lanes.
struct Window<const L: usize> {
    columns: Lines<L>,
    rows: Lines<L>,
    lit: [[[f32; N]; L]; L],
}

impl<const L: usize> Window<L> {
    const EMPTY: Self = Window { columns: Lines::EMPTY, rows: Lines::EMPTY, lit: [[[0.0; N]; L]; L] };

    /// Fills the window of the taps at the s coordinates × the t coordinates, `one_coordinate`
    /// where each axis has one; false beyond L lines. Only what it writes is read later (the
    /// lines below their counts, the results of those lines), so a window that held other taps
    /// needs only its counts reset.
    #[inline(always)]
    fn fill<const LINEAR: bool, const GATHER16: bool>(
        &mut self,
        plan: &Plan<'_>,
        test: &Test,
        (s, t): (impl Iterator<Item = [f32; N]>, impl Iterator<Item = [f32; N]>),
        one_coordinate: bool,
    ) -> bool {
        (self.columns.count, self.rows.count) = (0, 0);
        if !(self.columns.add::<LINEAR>(s, plan.width) && self.rows.add::<LINEAR>(t, plan.height)) {
            return false;
        }
        let Window { columns, rows, lit } = self;
        let (nc, nr) = (columns.count, rows.count);
        let bounds = |lines: &Lines<L>| {
            if one_coordinate {
                lines.bounds_of_one_coordinate()
            } else {
                lines.bounds()
            }
        };
        match (plan.depths, test) {
            (Depths::D24(surface), Test::D24 { lo, hi, invert }) => {
                let region = region(surface, bounds(columns), bounds(rows));
                let tiles_x = surface.tiles().0 as i32;
                let mut column_part = [[0; N]; L];
                for c in 0..nc {
                    column_part[c] = column_parts(&columns.index[c]);
                }
                for r in 0..nr {
                    let row_part = row_parts(&rows.index[r], tiles_x);
                    for c in 0..nc {
                        let texel = (&columns.index[c], &rows.index[r]);
                        let raw = read_corner::<_, GATHER16>(surface, &region, texel, (&column_part[c], &row_part));
                        lit[r][c] = lit_d24(&raw, lo, hi, *invert);
                    }
                }
            }
            (Depths::D32F(surface), Test::Float { reference, compare }) => {
                let region = region(surface, bounds(columns), bounds(rows));
                let tiles_x = surface.tiles().0 as i32;
                let mut column_part = [[0; N]; L];
                for c in 0..nc {
                    column_part[c] = column_parts(&columns.index[c]);
                }
                for r in 0..nr {
                    let row_part = row_parts(&rows.index[r], tiles_x);
                    for c in 0..nc {
                        let texel = (&columns.index[c], &rows.index[r]);
                        let depth = read_corner::<_, GATHER16>(surface, &region, texel, (&column_part[c], &row_part));
                        lit[r][c] = lit_float(reference, *compare, &depth);
                    }
                }
            }
            (Depths::Stored(texels), Test::Float { reference, compare }) => {
                let w = plan.width as usize;
                for r in 0..nr {
                    for c in 0..nc {
                        let (i, j) = (&columns.index[c], &rows.index[r]);
                        let mut depth = [0.0f32; N];
                        for l in 0..N {
                            depth[l] = texels[j[l] as usize * w + i[l] as usize][0];
                        }
                        lit[r][c] = lit_float(reference, *compare, &depth);
                    }
                }
            }
            // `Test::new` makes the D24 test exactly for D24 depths.
            _ => unreachable!("the test matches the depths"),
        }
        true
    }

    /// The tap at s coordinate `a` and t coordinate `b`: the filtered comparison and, with `ONE`,
    /// the filtered constant 1 (LUMINANCE's alpha; else 1), as the general path filters each
    /// channel of (d, d, d, 1):
    /// (1 − α)·t00 + α·t10, (1 − α)·t01 + α·t11, then the same in t.
    #[inline(always)]
    fn tap<const LINEAR: bool, const ONE: bool>(&self, a: usize, b: usize) -> ([f32; N], [f32; N]) {
        let (c0, c1) = (self.columns.first[a], self.columns.second[a]);
        let (r0, r1) = (self.rows.first[b], self.rows.second[b]);
        if !LINEAR {
            return (self.lit[r0][c0], [1.0; N]);
        }
        let (t00, t10, t01, t11) = (&self.lit[r0][c0], &self.lit[r0][c1], &self.lit[r1][c0], &self.lit[r1][c1]);
        let (alpha, beta) = (&self.columns.alpha[a], &self.rows.alpha[b]);
        let mut filtered = [0.0f32; N];
        let mut one = [1.0f32; N];
        for l in 0..N {
            let (a, b) = (alpha[l], beta[l]);
            let bottom = (1.0 - a) * t00[l] + a * t10[l];
            let top = (1.0 - a) * t01[l] + a * t11[l];
            filtered[l] = (1.0 - b) * bottom + b * top;
        }
        if ONE {
            for l in 0..N {
                let (a, b) = (alpha[l], beta[l]);
                let bottom_one = (1.0 - a) * 1.0 + a * 1.0;
                let top_one = (1.0 - a) * 1.0 + a * 1.0;
                one[l] = (1.0 - b) * bottom_one + b * top_one;
            }
        }
        (filtered, one)
    }
}

/// Puts the distinct values of `values` (by bits) into `out[..count]` in first-seen order;
/// false beyond [`MAX_LINES`].
#[inline(always)]
fn distinct(values: impl Iterator<Item = f32>, out: &mut [f32; MAX_LINES], count: &mut usize) -> bool {
    for v in values {
        if !out[..*count].iter().any(|o| o.to_bits() == v.to_bits()) {
            if *count == MAX_LINES {
                return false;
            }
            out[*count] = v;
            *count += 1;
        }
    }
    true
}

/// Where `v` is in `values` (by bits); `distinct` put it there.
#[inline(always)]
fn position(values: &[f32], v: f32) -> usize {
    values.iter().position(|o| o.to_bits() == v.to_bits()).unwrap_or(0)
}

/// The depth mode's expansion of (filtered, one), inactive lanes 0.
#[inline(always)]
fn expand(mode: DepthTextureMode, lanes: u16, filtered: &[f32; N], one: &[f32; N]) -> [Lanes; 4] {
    let (mut f, mut o) = ([0.0f32; N], [0.0f32; N]);
    for l in 0..N {
        let active = lanes & (1 << l) != 0;
        f[l] = if active { filtered[l] } else { 0.0 };
        o[l] = if active { one[l] } else { 0.0 };
    }
    let zero = [0.0f32; N];
    match mode {
        DepthTextureMode::Luminance => [f, f, f, o],
        DepthTextureMode::Intensity => [f; 4],
        DepthTextureMode::Alpha => [zero, zero, zero, f],
    }
}

/// The red channel of [`expand`].
#[inline(always)]
fn red(mode: DepthTextureMode, lanes: u16, filtered: &[f32; N]) -> Lanes {
    let mut f = [0.0f32; N];
    if mode != DepthTextureMode::Alpha {
        for l in 0..N {
            f[l] = if lanes & (1 << l) != 0 { filtered[l] } else { 0.0 };
        }
    }
    f
}

/// One lookup: a window of one coordinate per axis holds its two lines.
#[inline(always)]
fn single<const LINEAR: bool, const GATHER16: bool, const ONE: bool>(
    plan: &Plan<'_>,
    test: &Test,
    s: &[f32; N],
    t: &[f32; N],
) -> ([f32; N], [f32; N]) {
    let mut window = Window::<2>::EMPTY;
    let filled = window.fill::<LINEAR, GATHER16>(plan, test, (std::iter::once(*s), std::iter::once(*t)), true);
    debug_assert!(filled);
    window.tap::<LINEAR, ONE>(0, 0)
}

/// `c + d` in every lane.
#[inline(always)]
fn shifted(c: &[f32; N], d: f32) -> [f32; N] {
    let mut out = [0.0f32; N];
    for l in 0..N {
        out[l] = c[l] + d;
    }
    out
}

/// `c` in the active lanes, lane `first`'s value in the others.
#[inline(always)]
fn active_or(c: &[f32; N], lanes: u16, first: usize) -> [f32; N] {
    let mut out = [0.0f32; N];
    for l in 0..N {
        out[l] = if lanes & (1 << l) != 0 { c[l] } else { c[first] };
    }
    out
}

#[inline(always)]
fn run_body<const GATHER16: bool, const ONE: bool>(
    plan: &Plan<'_>,
    request: &SampleRequest<'_>,
    taps: Option<SummedTaps<'_>>,
    fetches: &mut u64,
) -> (Lanes, Lanes) {
    if plan.linear {
        run_filter::<true, GATHER16, ONE>(plan, request, taps, fetches)
    } else {
        run_filter::<false, GATHER16, ONE>(plan, request, taps, fetches)
    }
}

/// The lookup or the taps with one filter (a constant, so the lane loops hold no branch). The taps
/// are summed before the depth mode expands them: per lane and channel that is the sequence of
/// additions from 0 that summing the expanded taps makes (inactive lanes end at 0 either way).
#[inline(always)]
fn run_filter<const LINEAR: bool, const GATHER16: bool, const ONE: bool>(
    plan: &Plan<'_>,
    request: &SampleRequest<'_>,
    taps: Option<SummedTaps<'_>>,
    fetches: &mut u64,
) -> (Lanes, Lanes) {
    let lanes = request.lanes;
    // Inactive lanes may hold anything: they take the first active lane's coordinates, so their
    // texels add nothing to the rectangle of tiles read.
    let first = lanes.trailing_zeros() as usize;
    let (s, t) = (active_or(&request.coords[0], lanes, first), active_or(&request.coords[1], lanes, first));
    let test = Test::new(plan, &request.coords[2]);
    let per_tap = lanes.count_ones() as u64 * if LINEAR { 4 } else { 1 };
    let Some((offsets, window)) = taps else {
        *fetches += per_tap;
        return single::<LINEAR, GATHER16, ONE>(plan, &test, &s, &t);
    };
    *fetches += per_tap * offsets.len() as u64;
    if offsets.is_empty() {
        return ([0.0; N], [0.0; N]);
    }
    // One window for every tap where the distinct offsets and the lines they read fit.
    let (mut dx, mut nx, mut dy, mut ny) = ([0.0f32; MAX_LINES], 0, [0.0f32; MAX_LINES], 0);
    let mut windowed = distinct(offsets.iter().map(|o| o[0]), &mut dx, &mut nx)
        && distinct(offsets.iter().map(|o| o[1]), &mut dy, &mut ny);
    if windowed {
        let s_taps = dx[..nx].iter().map(|&d| shifted(&s, d));
        let t_taps = dy[..ny].iter().map(|&d| shifted(&t, d));
        windowed = window.fill::<LINEAR, GATHER16>(plan, &test, (s_taps, t_taps), false);
    }
    let (mut sum, mut sum_one) = ([0.0f32; N], [0.0f32; N]);
    for &[ox, oy] in offsets {
        let (filtered, one) = if windowed {
            window.tap::<LINEAR, ONE>(position(&dx[..nx], ox), position(&dy[..ny], oy))
        } else {
            single::<LINEAR, GATHER16, ONE>(plan, &test, &shifted(&s, ox), &shifted(&t, oy))
        };
        for l in 0..N {
            sum[l] += filtered[l];
        }
        if ONE {
            for l in 0..N {
                sum_one[l] += one[l];
            }
        }
    }
    (sum, sum_one)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_and_row_parts_are_the_surface_index() {
        let surface = crate::target::Framebuffer::new(crate::target::FramebufferDescriptor {
            width: 200,
            height: 131,
            color: None,
            depth: Some(crate::target::DepthFormat::D24),
            stencil_bits: 0,
        })
        .expect("framebuffer");
        let Some(crate::target::DepthBuffer::D24(s)) = &surface.depth else { unreachable!() };
        let tiles_x = s.tiles().0 as i32;
        for j in 0..131 {
            for i in 0..200 {
                assert_eq!((column_part(i) + row_part(j, tiles_x)) as usize, s.index(i as u32, j as u32), "{i} {j}");
            }
        }
    }

    #[test]
    fn d24_thresholds_split_every_depth_exactly() {
        // Every representable depth f(k), its neighbours and a few others, against the definition:
        // f(ge − 1) < r ≤ f(ge) and f(gt − 1) ≤ r < f(gt) (f is monotone).
        let f = |k: u32| d24_depth(k);
        let check = |r: f32| {
            let (ge, gt) = d24_thresholds(r);
            assert!(f(ge) >= r && (ge == 0 || f(ge - 1) < r), "ge {r} {ge}");
            assert!(f(gt) > r && (gt == 0 || f(gt - 1) <= r), "gt {r} {gt}");
        };
        for k in 0..(1u32 << 24) {
            let r = f(k);
            check(r);
            if r > 0.0 {
                check(f32::from_bits(r.to_bits() - 1));
            }
            if r < 1.0 {
                check(f32::from_bits(r.to_bits() + 1));
            }
        }
        for r in [0.0f32, 1.0, 0.5, 1e-30, 1e-8, 0.999_999_9] {
            check(r);
        }
    }
}
