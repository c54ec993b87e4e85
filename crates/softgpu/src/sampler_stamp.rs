//! Stamp-wide sampler kernels: all 16 lanes' taps, weights, gathers and filters at once (structure
//! of arrays) for the common configurations — 2D and non-seamless cube textures, REPEAT or
//! CLAMP_TO_EDGE, NEAREST/LINEAR with any mipmap filter, no anisotropy, colour textures (unorm8
//! ones read from their packed RGBA8 copy) and depth textures with comparison (2×2 PCF with
//! LINEAR), stored or render targets read in place. The arithmetic is the general path's, operation
//! for operation (no fused multiply-add), so the result is the same bits; the SIMD variants
//! (AVX-512, AVX2, runtime-detected) and the scalar reference compile the same code. Unorm8
//! colour textures take the packed kernel: each lane on its own face and levels (per-quad λ,
//! per-pixel cube λ), gathered from the texture's one packed RGBA8 buffer; with implicit LOD its
//! set-up (cube faces, face coordinates, λ) runs in the kernel too.

// Lane loops index several per-lane arrays at once (structure of arrays).
#![allow(clippy::needless_range_loop)]

use std::sync::atomic::{AtomicU8, Ordering};

use crate::fragment::{Lanes, STAMP_LANES};
use crate::log2;
use crate::sampler::{
    cube_face_axes, select_levels, DepthTextureMode, LaneLookup, LevelSetup, MagFilter, MinFilter, SampleRequest,
    SamplerState, WrapMode,
};
use crate::sampler_fixed;
use crate::simd::SimdPath;
use crate::state::CompareFunction;
use crate::texture::{PackedTexels, TargetTexels, Texture, TextureFormat, TextureTarget};

const N: usize = STAMP_LANES;

/// Below this many active lanes the general per-lane path is faster (same result either way) for
/// stamps whose set-up the general path already did ([`sample_stamp`]). Implicit-LOD stamps
/// ([`sample_implicit`]) take the packed kernel from one lane on, 2D as well as cube maps: its
/// set-up 16 lanes wide costs less than the general path's for the whole stamp (cube: sampler
/// microbench, trilinear 256² cube, 1 lane 548 → 414 ns; 2D since the fixed-point filter: bench
/// S3 / S4 sampler samples per back-end sample −6 % / −14 %).
const MIN_LANES: u32 = 4;

/// Which compiled variant of the stamp kernels runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KernelPath {
    /// The best the CPU supports (AVX-512, then AVX2 + FMA, then scalar), detected at run time.
    Detect,
    /// The portable build, as a reference (also set by `SOFTGPU_SAMPLER_SCALAR=1`).
    Scalar,
}

/// 0: not yet read, 1: detect, 2: scalar.
static KERNEL_PATH: AtomicU8 = AtomicU8::new(0);

/// Chooses the compiled variant of the stamp kernels for the whole process (tests compare them).
pub fn set_kernel_path(path: KernelPath) {
    KERNEL_PATH.store(if path == KernelPath::Scalar { 2 } else { 1 }, Ordering::Relaxed);
}

pub(crate) fn kernel_path() -> KernelPath {
    match KERNEL_PATH.load(Ordering::Relaxed) {
        1 => KernelPath::Detect,
        2 => KernelPath::Scalar,
        _ => {
            let scalar = std::env::var_os("SOFTGPU_SAMPLER_SCALAR").is_some_and(|v| v != "0" && !v.is_empty());
            let path = if scalar { KernelPath::Scalar } else { KernelPath::Detect };
            set_kernel_path(path);
            path
        }
    }
}

/// The compiled variant a stamp kernel dispatches to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum KernelIsa {
    /// AVX-512 F, BW and VL (where [`SimdPath::Avx512`] runs: with DQ, AVX2, FMA, BMI1, BMI2,
    /// LZCNT and POPCNT).
    Avx512,
    /// AVX2 with FMA, BMI1, BMI2, LZCNT and POPCNT ([`SimdPath::Avx2`]).
    Avx2,
    /// The portable build.
    Portable,
}

/// The variant the sampler's kernels run now: the scalar reference when [`kernel_path`] asks for
/// it, otherwise the best the CPU supports.
pub(crate) fn kernel_isa() -> KernelIsa {
    if kernel_path() == KernelPath::Detect {
        *DETECTED_ISA.get_or_init(detect_isa)
    } else {
        KernelIsa::Portable
    }
}

/// The best variant this CPU runs, detected once.
static DETECTED_ISA: std::sync::OnceLock<KernelIsa> = std::sync::OnceLock::new();

/// The best variant this CPU runs: the back end's paths' feature sets ([`SimdPath::is_supported`],
/// whatever `SOFTGPU_SIMD` asks of the back end). Both vector variants are built with the
/// bit-manipulation instructions of those sets (BMI1, BMI2, LZCNT, POPCNT): without POPCNT each
/// `count_ones` of a lane mask had compiled to a dozen shifts and masks (seven in each
/// `packed_avx512`).
fn detect_isa() -> KernelIsa {
    if SimdPath::Avx512.is_supported() {
        KernelIsa::Avx512
    } else if SimdPath::Avx2.is_supported() {
        KernelIsa::Avx2
    } else {
        KernelIsa::Portable
    }
}

/// How one level's texels are read.
#[derive(Clone, Copy)]
enum View<'a> {
    /// Decoded RGBA f32, row-major.
    F32(&'a [[f32; 4]]),
    /// Packed RGBA8 (unorm8 formats), row-major.
    U8(&'a [u32]),
    /// A render target's surface, in its tiled layout.
    Target(&'a TargetTexels),
}

impl<'a> View<'a> {
    #[inline(always)]
    fn of(texture: &'a Texture, face: usize, level_index: u32) -> Self {
        let level = texture.level(face, level_index);
        if let Some(target) = &level.target {
            View::Target(target)
        } else if let Some(words) = texture.packed().level(face, level_index) {
            View::U8(words)
        } else {
            View::F32(&level.texels)
        }
    }
}

#[inline(always)]
fn unpack(word: u32) -> [f32; 4] {
    // k / 255 in one 4-wide conversion and division (the stored values, bit for bit).
    word.to_le_bytes().map(|k| k as f32 / 255.0)
}

/// Reads texel (i, j) of a level of `width` texels (inside it) as the general path's
/// `Level::texel` does.
#[inline(always)]
fn read(view: View<'_>, width: usize, i: i32, j: i32) -> [f32; 4] {
    let index = j as usize * width + i as usize;
    match view {
        View::F32(t) => t[index],
        View::U8(p) => unpack(p[index]),
        View::Target(target) => match target {
            TargetTexels::Rgba8(s) => s.get(i as u32, j as u32).map(|c| c as f32 / 255.0),
            TargetTexels::Rgba32F(s) => s.get(i as u32, j as u32),
            TargetTexels::D24(s) => [s.get(i as u32, j as u32) as f32 / 16_777_215.0, 0.0, 0.0, 1.0],
            TargetTexels::D32F(s) => [s.get(i as u32, j as u32), 0.0, 0.0, 1.0],
        },
    }
}

/// Reads the depth (red) of texel (i, j).
#[inline(always)]
fn read_depth(view: View<'_>, width: usize, i: i32, j: i32) -> f32 {
    match view {
        View::Target(TargetTexels::D24(s)) => s.get(i as u32, j as u32) as f32 / 16_777_215.0,
        View::Target(TargetTexels::D32F(s)) => s.get(i as u32, j as u32),
        _ => read(view, width, i, j)[0],
    }
}

/// Whether the stamp kernels cover this texture and sampler (lanes with NaN or huge coordinates
/// and anisotropic probes still take the general path).
pub fn covers(texture: &Texture, sampler: &SamplerState) -> bool {
    covered(texture, sampler)
}

fn covered(texture: &Texture, sampler: &SamplerState) -> bool {
    let wrap = |m: WrapMode| matches!(m, WrapMode::Repeat | WrapMode::ClampToEdge);
    let target_ok = match texture.target() {
        TextureTarget::D2 => true,
        TextureTarget::Cube => !sampler.seamless_cube,
        TextureTarget::D1 | TextureTarget::D3 => false,
    };
    let format_ok = if texture.format().is_depth() {
        sampler.compare.is_some()
    } else {
        texture.format() != TextureFormat::Index16
    };
    target_ok && format_ok && wrap(sampler.wrap_s) && wrap(sampler.wrap_t)
}

/// One level per lane, read by one filter per lane.
struct Pass {
    level: [u32; N],
    linear: [bool; N],
}

/// The stamp-wide lookup, or None where the general path must run (configuration not covered,
/// anisotropic probes, coordinates beyond ±2^23 or NaN in an active lane).
#[allow(clippy::too_many_arguments)]
pub(crate) fn sample_stamp(
    texture: &Texture,
    sampler: &SamplerState,
    lookups: &[LaneLookup; N],
    request: &SampleRequest<'_>,
    base: u32,
    q: u32,
    c: f32,
    fetches: &mut u64,
) -> Option<[Lanes; 4]> {
    if !covered(texture, sampler) {
        return None;
    }
    const LIMIT: f32 = 8_388_608.0;
    let lanes = request.lanes;
    if lanes == 0 {
        return Some([[0.0; N]; 4]);
    }
    if lanes.count_ones() < MIN_LANES {
        // A few lanes (helper lanes sampled on their own, stamp edges) cost less one by one.
        return None;
    }
    for (lane, look) in lookups.iter().enumerate() {
        if lanes & (1 << lane) != 0
            && !(look.probes == 1 && look.coords[0].abs() < LIMIT && look.coords[1].abs() < LIMIT)
        {
            return None;
        }
    }
    let packed = texture.packed();
    let fixed = sampler_fixed::applies(texture, sampler);
    if packed.complete && packed.words.len() <= i32::MAX as usize {
        // Unorm8 colour: every lane on its own face and levels, read from one packed buffer.
        let prepared = PackedLanes {
            face: std::array::from_fn(|l| lookups[l].face as u32),
            s: std::array::from_fn(|l| lookups[l].coords[0]),
            t: std::array::from_fn(|l| lookups[l].coords[1]),
            lambda: std::array::from_fn(|l| lookups[l].lambda),
            counted: u16::MAX,
        };
        return run_packed(packed, sampler, PackedInput::Lanes(&prepared), lanes, base, q, c, fixed, fetches);
    }
    if fixed {
        // Unorm8 render targets read in place filter in fixed point on the general path.
        return None;
    }
    // The other kernels take stamps whose active lanes share the face and the levels (one λ, or
    // all magnified): lanes on different levels or faces measured slower than the general path
    // (bench-s4: 73 → 93 ms), and the check must cost little since such stamps then fall back.
    let first_lane = lanes.trailing_zeros() as usize;
    let (face, lambda) = (lookups[first_lane].face, lookups[first_lane].lambda);
    let (mut same_lambda, mut magnified) = (true, true);
    for (l, look) in lookups.iter().enumerate() {
        if lanes & (1 << l) != 0 {
            if look.face != face {
                return None;
            }
            same_lambda &= look.lambda.to_bits() == lambda.to_bits();
            magnified &= look.lambda <= c;
        }
    }
    if !(same_lambda || magnified) {
        return None;
    }
    // Every λ ≤ c selects the base level with the magnification filter, whatever its value.
    let choices = [select_levels(sampler, lambda, base, q, c); N];
    let first =
        Pass { level: std::array::from_fn(|l| choices[l].first), linear: std::array::from_fn(|l| choices[l].linear) };
    let reference: [f32; N] = std::array::from_fn(|l| request.coords[2][l].clamp(0.0, 1.0));
    let mut out = run_pass(texture, sampler, lookups, &first, lanes, &reference, fetches);
    let two = (0..N).fold(0u16, |m, l| if choices[l].two { m | (1 << l) } else { m }) & lanes;
    if two != 0 {
        let second = Pass {
            level: std::array::from_fn(|l| choices[l].second),
            linear: std::array::from_fn(|l| choices[l].linear),
        };
        let t2 = run_pass(texture, sampler, lookups, &second, two, &reference, fetches);
        let f: [f32; N] = std::array::from_fn(|l| choices[l].blend);
        for ch in 0..4 {
            for l in 0..N {
                let mixed = (1.0 - f[l]) * out[ch][l] + f[l] * t2[ch][l];
                out[ch][l] = if two & (1 << l) != 0 { mixed } else { out[ch][l] };
            }
        }
    }
    Some(out)
}

fn run_pass(
    texture: &Texture,
    sampler: &SamplerState,
    lookups: &[LaneLookup; N],
    pass: &Pass,
    lanes: u16,
    reference: &[f32; N],
    fetches: &mut u64,
) -> [Lanes; 4] {
    match kernel_isa() {
        // SAFETY: kernel_isa() chose the variant from the CPU's features.
        #[cfg(target_arch = "x86_64")]
        KernelIsa::Avx512 => unsafe { pass_avx512(texture, sampler, lookups, pass, lanes, reference, fetches) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        KernelIsa::Avx2 => unsafe { pass_avx2(texture, sampler, lookups, pass, lanes, reference, fetches) },
        _ => pass_body(texture, sampler, lookups, pass, lanes, reference, fetches),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn pass_avx512(
    texture: &Texture,
    sampler: &SamplerState,
    lookups: &[LaneLookup; N],
    pass: &Pass,
    lanes: u16,
    reference: &[f32; N],
    fetches: &mut u64,
) -> [Lanes; 4] {
    pass_body(texture, sampler, lookups, pass, lanes, reference, fetches)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn pass_avx2(
    texture: &Texture,
    sampler: &SamplerState,
    lookups: &[LaneLookup; N],
    pass: &Pass,
    lanes: u16,
    reference: &[f32; N],
    fetches: &mut u64,
) -> [Lanes; 4] {
    pass_body(texture, sampler, lookups, pass, lanes, reference, fetches)
}

/// Texel indices and weights along one axis for all lanes, as `sampler::taps` computes them.
struct AxisTaps {
    i0: [i32; N],
    i1: [i32; N],
    alpha: [f32; N],
    nearest: [i32; N],
}

/// x truncated to an integer, for finite |x| < 2^31 (without the saturating cast's NaN and range
/// handling, so it vectorizes).
#[inline(always)]
fn trunc_in_range(x: f32) -> i32 {
    debug_assert!(x.abs() < 2_147_483_520.0);
    // SAFETY: the kernels' values are finite and below 2^31: coordinates are below 2^23 (checked
    // by `sample_stamp` for active lanes, zero for the others), u, u − ½ lie in [−½, 16384], and
    // `levels_soa` holds base + λ in ±(2^31 − 256) and its level in [0, 2^31 − 256] by comparisons
    // (NaN to a bound).
    unsafe { x.to_int_unchecked::<i32>() }
}

/// ⌊x⌋ for finite |x| < 2^31: `floor_fast` without its NaN and range branches.
#[inline(always)]
pub(crate) fn floor_in_range(x: f32) -> f32 {
    let t = trunc_in_range(x) as f32;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

/// max(a, b) as a comparison (vectorizes; f32::max's NaN handling keeps loops scalar).
#[inline(always)]
pub(crate) fn max_f(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

/// min(a, b) as a comparison.
#[inline(always)]
pub(crate) fn min_f(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

/// The wrapped taps; equal to `sampler::taps` for finite coordinates below 2^23 (checked by the
/// caller) and REPEAT or CLAMP_TO_EDGE. `clamp` of non-NaN values is max then min, and REPEAT's
/// u ∈ [0, n] puts i0 in [−1, n − 1] and i1 in [0, n], so one conditional step is the Euclidean
/// remainder (or the power-of-two mask) there.
#[inline(always)]
fn axis_taps(mode: WrapMode, coord: &[f32; N], size: &[i32; N]) -> AxisTaps {
    if mode == WrapMode::Repeat {
        axis_taps_for::<true>(coord, size)
    } else {
        axis_taps_for::<false>(coord, size)
    }
}

#[inline(always)]
fn axis_taps_for<const REPEAT: bool>(coord: &[f32; N], size: &[i32; N]) -> AxisTaps {
    let mut t = AxisTaps { i0: [0; N], i1: [0; N], alpha: [0.0; N], nearest: [0; N] };
    let repeat = REPEAT;
    for l in 0..N {
        let n = size[l] as f32;
        let s = coord[l];
        let u = if repeat { (s - floor_in_range(s)) * n } else { min_f(max_f(s, 0.0), 1.0) * n };
        let last = size[l] - 1;
        // LINEAR: the taps either side of u − ½.
        let uu = if repeat { u } else { min_f(max_f(u, 0.5), n - 0.5) } - 0.5;
        let i0f = floor_in_range(uu);
        let i0 = trunc_in_range(i0f);
        let i1 = i0 + 1;
        t.alpha[l] = uu - i0f;
        // NEAREST: the texel under u, at most the last (u ∈ [0, n], so at least 0).
        let near = trunc_in_range(floor_in_range(u)).min(last);
        if repeat {
            t.i0[l] = if i0 < 0 { i0 + size[l] } else { i0 };
            t.i1[l] = if i1 > last { i1 - size[l] } else { i1 };
            t.nearest[l] = near;
        } else {
            // i32::clamp's min ≤ max assertion would keep the loop scalar.
            t.i0[l] = i0.max(0).min(last);
            t.i1[l] = i1.max(0).min(last);
            t.nearest[l] = near.max(0);
        }
    }
    t
}

/// Compared depth with one level for every lane: the loads, then conversion, comparison and the
/// 2×2 filter 16 lanes wide (the general path's operations on each channel, so the same bits).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn depth_pass_uniform(
    view: View<'_>,
    w: usize,
    ts: &AxisTaps,
    tt: &AxisTaps,
    pass: &Pass,
    lanes: u16,
    compare: CompareFunction,
    mode: DepthTextureMode,
    reference: &[f32; N],
) -> ([Lanes; 4], u64) {
    let mut ci = [[0i32; N]; 4];
    let mut cj = [[0i32; N]; 4];
    let mut count = 0;
    for l in 0..N {
        let (taps, used) = corner_taps(ts, tt, pass.linear[l], l);
        if lanes & (1 << l) != 0 {
            count += used as u64;
        }
        for k in 0..4 {
            ci[k][l] = taps[k].0;
            cj[k][l] = taps[k].1;
        }
    }
    let active = |l: usize| lanes & (1 << l) != 0;
    let mut depth = [[0.0f32; N]; 4];
    match view {
        View::Target(TargetTexels::D24(surface)) => {
            let mut raw = [[0u32; N]; 4];
            for l in (0..N).filter(|&l| active(l)) {
                for k in 0..4 {
                    raw[k][l] = surface.get(ci[k][l] as u32, cj[k][l] as u32);
                }
            }
            for k in 0..4 {
                for l in 0..N {
                    depth[k][l] = raw[k][l] as f32 / 16_777_215.0;
                }
            }
        }
        View::Target(TargetTexels::D32F(surface)) => {
            for l in (0..N).filter(|&l| active(l)) {
                for k in 0..4 {
                    depth[k][l] = surface.get(ci[k][l] as u32, cj[k][l] as u32);
                }
            }
        }
        _ => {
            for l in (0..N).filter(|&l| active(l)) {
                for k in 0..4 {
                    depth[k][l] = read_depth(view, w, ci[k][l], cj[k][l]);
                }
            }
        }
    }
    // The comparison of every corner (one loop per function).
    let mut lit = [[0.0f32; N]; 4];
    for k in 0..4 {
        lit[k] = crate::sampler_depth::lit_float(reference, compare, &depth[k]);
    }
    // The filtered comparison and the filtered constant 1 (LUMINANCE's alpha), as the general
    // path filters each channel of (d, d, d, 1).
    let mut filtered = [0.0f32; N];
    let mut one = [0.0f32; N];
    for l in 0..N {
        let (a, b) = (ts.alpha[l], tt.alpha[l]);
        let bottom = (1.0 - a) * lit[0][l] + a * lit[1][l];
        let top = (1.0 - a) * lit[2][l] + a * lit[3][l];
        let bottom_one = (1.0 - a) * 1.0 + a * 1.0;
        let top_one = (1.0 - a) * 1.0 + a * 1.0;
        let (v, o) = if pass.linear[l] {
            ((1.0 - b) * bottom + b * top, (1.0 - b) * bottom_one + b * top_one)
        } else {
            (lit[0][l], 1.0)
        };
        filtered[l] = if active(l) { v } else { 0.0 };
        one[l] = if active(l) { o } else { 0.0 };
    }
    let zero = [0.0f32; N];
    let out = match mode {
        DepthTextureMode::Luminance => [filtered, filtered, filtered, one],
        DepthTextureMode::Intensity => [filtered; 4],
        DepthTextureMode::Alpha => [zero, zero, zero, filtered],
    };
    (out, count)
}

/// Corner k of lane l: (i0, j0), (i1, j0), (i0, j1), (i1, j1); NEAREST reads corner 0 only.
#[inline(always)]
fn corner_taps(ts: &AxisTaps, tt: &AxisTaps, linear: bool, l: usize) -> ([(i32, i32); 4], usize) {
    if linear {
        ([(ts.i0[l], tt.i0[l]), (ts.i1[l], tt.i0[l]), (ts.i0[l], tt.i1[l]), (ts.i1[l], tt.i1[l])], 4)
    } else {
        ([(ts.nearest[l], tt.nearest[l]); 4], 1)
    }
}

/// Gathers every active lane's corners through `read(lane, i, j)`; returns the texels read.
#[inline(always)]
fn gather<F: Fn(usize, i32, i32) -> [f32; 4]>(
    read: F,
    ts: &AxisTaps,
    tt: &AxisTaps,
    pass: &Pass,
    lanes: u16,
    corner: &mut [[[f32; 4]; N]; 4],
) -> u64 {
    let mut count = 0;
    for l in 0..N {
        if lanes & (1 << l) == 0 {
            continue;
        }
        let (taps, used) = corner_taps(ts, tt, pass.linear[l], l);
        count += used as u64;
        for (k, &(i, j)) in taps.iter().enumerate().take(used) {
            corner[k][l] = read(l, i, j);
        }
    }
    count
}

#[inline(always)]
fn pass_body(
    texture: &Texture,
    sampler: &SamplerState,
    lookups: &[LaneLookup; N],
    pass: &Pass,
    lanes: u16,
    reference: &[f32; N],
    fetches: &mut u64,
) -> [Lanes; 4] {
    // One level for every active lane (2D without mipmaps, or quads alike) reads through one view.
    let first_lane = lanes.trailing_zeros() as usize;
    let key = |l: usize| (lookups[l].face, pass.level[l]);
    let uniform = (0..N).all(|l| lanes & (1 << l) == 0 || key(l) == key(first_lane));
    let mut width = [1i32; N];
    let mut height = [1i32; N];
    let mut views: [Option<View<'_>>; N] = [None; N];
    if uniform {
        let level = texture.level(lookups[first_lane].face, pass.level[first_lane]);
        width = [level.width as i32; N];
        height = [level.height as i32; N];
    } else {
        for l in 0..N {
            if lanes & (1 << l) != 0 {
                let level = texture.level(lookups[l].face, pass.level[l]);
                width[l] = level.width as i32;
                height[l] = level.height as i32;
                views[l] = Some(View::of(texture, lookups[l].face, pass.level[l]));
            }
        }
    }
    // Inactive lanes may hold anything: they compute at 0.
    let active = |l: usize, v: f32| if lanes & (1 << l) != 0 { v } else { 0.0 };
    let s: [f32; N] = std::array::from_fn(|l| active(l, lookups[l].coords[0]));
    let t: [f32; N] = std::array::from_fn(|l| active(l, lookups[l].coords[1]));
    let ts = axis_taps(sampler.wrap_s, &s, &width);
    let tt = axis_taps(sampler.wrap_t, &t, &height);

    // Texels as read (corner, lane, channel): one store a texel.
    let mut corner = [[[0.0f32; 4]; N]; 4];
    // covered() admits depth textures only with a comparison.
    let compare = if texture.format().is_depth() { sampler.compare } else { None };
    let count = if let Some(compare) = compare {
        // The comparison result replaces the depth (before filtering), as the depth mode expands it.
        let expand = |l: usize, depth: f32| {
            let d = if compare.test(reference[l], depth) { 1.0 } else { 0.0 };
            match sampler.depth_mode {
                DepthTextureMode::Luminance => [d, d, d, 1.0],
                DepthTextureMode::Intensity => [d; 4],
                DepthTextureMode::Alpha => [0.0, 0.0, 0.0, d],
            }
        };
        if uniform {
            let view = View::of(texture, lookups[first_lane].face, pass.level[first_lane]);
            let w = width[0] as usize;
            if !matches!(view, View::U8(_)) {
                let (out, count) =
                    depth_pass_uniform(view, w, &ts, &tt, pass, lanes, compare, sampler.depth_mode, reference);
                *fetches += count;
                return out;
            }
            match view {
                View::Target(TargetTexels::D24(surface)) => gather(
                    |l, i, j| expand(l, surface.get(i as u32, j as u32) as f32 / 16_777_215.0),
                    &ts,
                    &tt,
                    pass,
                    lanes,
                    &mut corner,
                ),
                View::Target(TargetTexels::D32F(surface)) => {
                    gather(|l, i, j| expand(l, surface.get(i as u32, j as u32)), &ts, &tt, pass, lanes, &mut corner)
                }
                View::F32(texels) => gather(
                    |l, i, j| expand(l, texels[j as usize * w + i as usize][0]),
                    &ts,
                    &tt,
                    pass,
                    lanes,
                    &mut corner,
                ),
                _ => gather(|l, i, j| expand(l, read_depth(view, w, i, j)), &ts, &tt, pass, lanes, &mut corner),
            }
        } else {
            gather(
                |l, i, j| {
                    let view = views[l].unwrap_or(View::F32(&[]));
                    expand(l, read_depth(view, width[l] as usize, i, j))
                },
                &ts,
                &tt,
                pass,
                lanes,
                &mut corner,
            )
        }
    } else if uniform {
        let view = View::of(texture, lookups[first_lane].face, pass.level[first_lane]);
        let w = width[0] as usize;
        match view {
            View::U8(packed) => {
                gather(|_, i, j| unpack(packed[j as usize * w + i as usize]), &ts, &tt, pass, lanes, &mut corner)
            }
            View::F32(texels) => {
                gather(|_, i, j| texels[j as usize * w + i as usize], &ts, &tt, pass, lanes, &mut corner)
            }
            _ => gather(|_, i, j| read(view, w, i, j), &ts, &tt, pass, lanes, &mut corner),
        }
    } else {
        // Levels differ per lane: one dispatch on the storage per lane, then its corners.
        let mut count = 0;
        for l in 0..N {
            let Some(view) = views[l] else { continue };
            let (taps, used) = corner_taps(&ts, &tt, pass.linear[l], l);
            count += used as u64;
            let w = width[l] as usize;
            let mut put = |k: usize, texel: [f32; 4]| corner[k][l] = texel;
            match view {
                View::U8(packed) => {
                    for (k, &(i, j)) in taps.iter().enumerate().take(used) {
                        put(k, unpack(packed[j as usize * w + i as usize]));
                    }
                }
                View::F32(texels) => {
                    for (k, &(i, j)) in taps.iter().enumerate().take(used) {
                        put(k, texels[j as usize * w + i as usize]);
                    }
                }
                View::Target(_) => {
                    for (k, &(i, j)) in taps.iter().enumerate().take(used) {
                        put(k, read(view, w, i, j));
                    }
                }
            }
        }
        count
    };
    *fetches += count;

    // Filter: (1 − a)·t00 + a·t10, (1 − a)·t01 + a·t11, then the same in t (the general path's
    // order). Inactive lanes stay 0.
    let mut out = [[0.0f32; N]; 4];
    for l in 0..N {
        if lanes & (1 << l) == 0 {
            continue;
        }
        let v = if pass.linear[l] {
            let (a, b) = (ts.alpha[l], tt.alpha[l]);
            let c = |k: usize| corner[k][l];
            let bottom: [f32; 4] = std::array::from_fn(|ch| (1.0 - a) * c(0)[ch] + a * c(1)[ch]);
            let top: [f32; 4] = std::array::from_fn(|ch| (1.0 - a) * c(2)[ch] + a * c(3)[ch]);
            std::array::from_fn(|ch| (1.0 - b) * bottom[ch] + b * top[ch])
        } else {
            corner[0][l]
        };
        for ch in 0..4 {
            out[ch][l] = v[ch];
        }
    }
    out
}

/// One stamp's lookups as the packed kernel reads them (structure of arrays): cube face (0 for
/// 2D), face coordinates and clamped λ per lane.
#[derive(Clone, Copy)]
struct PackedLanes {
    face: [u32; N],
    s: [f32; N],
    t: [f32; N],
    lambda: [f32; N],
    /// The lanes whose texel reads are counted (helper lanes are sampled, not counted).
    counted: u16,
}

/// A stamp with implicit LOD before its faces and λ are known (the kernel derives them).
#[derive(Clone, Copy)]
struct ImplicitStamp<'a> {
    coords: &'a [Lanes; 3],
    cube: bool,
    /// False when λ cannot change the result (it stays 0, as the general path leaves it).
    lod: bool,
    /// The base level's width and height.
    dims: [f32; 2],
    /// The texture's and the unit's bias, clamped.
    bias: f32,
    /// The lanes whose texel reads are counted.
    counted: u16,
}

impl<'a> ImplicitStamp<'a> {
    /// The stamp of `request` on `texture` with the lookup's set-up, counting the `counted` lanes.
    #[inline(always)]
    fn of(texture: &Texture, request: &SampleRequest<'a>, setup: &LevelSetup, counted: u16) -> Self {
        let &LevelSetup { dims: [w, h, _], bias, lod, .. } = setup;
        ImplicitStamp {
            coords: request.coords,
            cube: texture.target() == TextureTarget::Cube,
            lod,
            dims: [w, h],
            bias,
            counted,
        }
    }
}

/// What the packed kernel starts from.
#[derive(Clone, Copy)]
enum PackedInput<'a> {
    /// Faces, coordinates and λ the general set-up found.
    Lanes(&'a PackedLanes),
    /// The request itself: faces, face coordinates and λ found 16 lanes wide in the kernel.
    Implicit(ImplicitStamp<'a>),
}

/// The whole lookup of a unorm8 colour stamp with implicit LOD (fixed function, `texture2D`,
/// `textureCube`) in the packed kernel, set-up included: cube faces, face coordinates and λ per
/// quad (per pixel for cube maps, by the chain rule) the general path's operations 16 lanes wide.
/// None where the general path must run (not covered, anisotropy, no active lane, NaN or huge
/// coordinates in an active lane).
pub(crate) fn sample_implicit(
    texture: &Texture,
    sampler: &SamplerState,
    request: &SampleRequest<'_>,
    setup: &LevelSetup,
    fetches: &mut u64,
) -> Option<[Lanes; 4]> {
    let fixed = sampler_fixed::applies(texture, sampler);
    implicit_packed(texture, sampler, request, setup, fixed, u16::MAX, fetches)
}

/// [`sample_implicit`] of `request.lanes`, counting the texel reads of the `counted` lanes only
/// (helper lanes, sampled for later derivatives, are not fragments).
pub(crate) fn sample_implicit_counted(
    texture: &Texture,
    sampler: &SamplerState,
    request: &SampleRequest<'_>,
    setup: &LevelSetup,
    counted: u16,
    fetches: &mut u64,
) -> Option<[Lanes; 4]> {
    let fixed = sampler_fixed::applies(texture, sampler);
    implicit_packed(texture, sampler, request, setup, fixed, counted, fetches)
}

/// [`sample_implicit`] of a texture that filters in fixed point (the caller checked
/// [`sampler_fixed::applies`] once for the draw), each lane's texel as the packed RGBA8 word whose
/// bytes k give its channels k / 255 (inactive lanes 0). None where [`sample_implicit`] would be
/// None.
#[inline(always)]
pub(crate) fn sample_implicit_words(
    texture: &Texture,
    sampler: &SamplerState,
    request: &SampleRequest<'_>,
    setup: &LevelSetup,
    fetches: &mut u64,
) -> Option<[u32; N]> {
    debug_assert!(sampler_fixed::applies(texture, sampler));
    implicit_packed(texture, sampler, request, setup, true, u16::MAX, fetches)
}

/// An implicit-LOD stamp's faces, face coordinates and clamped λ as the packed kernel derives
/// them, kept so that a later unit whose λ is the same function of the same coordinates (same
/// target, base size, bias and LOD clamps) reuses them ([`sample_lanes_words`]).
#[derive(Clone, Copy)]
pub(crate) struct StampLanes(PackedLanes);

/// The set-up [`sample_implicit_words`] runs before filtering, for the stamp's active `lanes` (the
/// caller checked the draw: a packed fixed-point unorm8 texture the kernel covers, no anisotropy).
/// None where [`sample_implicit_words`] would be None.
#[inline(always)]
pub(crate) fn stamp_lanes(
    texture: &Texture,
    sampler: &SamplerState,
    request: &SampleRequest<'_>,
    setup: &LevelSetup,
) -> Option<StampLanes> {
    if request.lanes == 0 {
        return None;
    }
    implicit_lanes::<false>(sampler, &ImplicitStamp::of(texture, request, setup, u16::MAX), request.lanes)
        .map(StampLanes)
}

/// [`sample_implicit_words`] of the stamp whose set-up [`stamp_lanes`] found (for this texture,
/// or one whose λ is the same function of the same coordinates), over the same active `lanes`.
#[inline(always)]
pub(crate) fn sample_lanes_words(
    texture: &Texture,
    sampler: &SamplerState,
    stamp: &StampLanes,
    lanes: u16,
    setup: &LevelSetup,
    fetches: &mut u64,
) -> [u32; N] {
    debug_assert!(sampler_fixed::applies(texture, sampler) && covered(texture, sampler));
    let packed = texture.packed();
    let ([words], count) = run_lanes_words(packed, [&packed.words], sampler, &stamp.0, lanes, setup);
    *fetches += count;
    words
}

/// Whether [`sample_lanes_words`] of `a` and of `b` read the same texel indices with the same
/// weights whatever the stamp, given the same sampler state and set-up: the packed buffers have
/// the same (face, level) table, so [`sample_lanes_words_pair`] may look both up at once.
pub(crate) fn same_packed_layout(a: &Texture, b: &Texture) -> bool {
    let (a, b) = (a.packed(), b.packed());
    a.levels == b.levels && a.levels_per_face == b.levels_per_face && a.words.len() == b.words.len()
}

/// [`sample_lanes_words`] of two textures of the same packed layout ([`same_packed_layout`])
/// under one sampler state and set-up: the level choice, table reads, taps and texel indices
/// once, then each texture's gathers and filter. Returns both textures' words and the texels read
/// from each (the same count for both).
#[inline(always)]
pub(crate) fn sample_lanes_words_pair(
    textures: [&Texture; 2],
    sampler: &SamplerState,
    stamp: &StampLanes,
    lanes: u16,
    setup: &LevelSetup,
) -> ([[u32; N]; 2], u64) {
    debug_assert!(same_packed_layout(textures[0], textures[1]));
    debug_assert!(textures.iter().all(|t| sampler_fixed::applies(t, sampler) && covered(t, sampler)));
    let words = textures.map(|t| &t.packed().words[..]);
    run_lanes_words(textures[0].packed(), words, sampler, &stamp.0, lanes, setup)
}

/// The fixed-point packed kernel over prepared lanes for `K` buffers of `table`'s layout, in the
/// best compiled variant.
#[inline(always)]
fn run_lanes_words<const K: usize>(
    table: &PackedTexels,
    words: [&[u32]; K],
    sampler: &SamplerState,
    lookups: &PackedLanes,
    lanes: u16,
    setup: &LevelSetup,
) -> ([[u32; N]; K], u64) {
    match kernel_isa() {
        // SAFETY: kernel_isa() chose the variant from the CPU's features.
        #[cfg(target_arch = "x86_64")]
        KernelIsa::Avx512 => unsafe { lanes_words_avx512(table, words, sampler, lookups, lanes, setup) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        KernelIsa::Avx2 => unsafe { lanes_words_avx2(table, words, sampler, lookups, lanes, setup) },
        _ => lanes_words::<K, false>(table, words, sampler, lookups, lanes, setup),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn lanes_words_avx512<const K: usize>(
    table: &PackedTexels,
    words: [&[u32]; K],
    sampler: &SamplerState,
    lookups: &PackedLanes,
    lanes: u16,
    setup: &LevelSetup,
) -> ([[u32; N]; K], u64) {
    lanes_words::<K, true>(table, words, sampler, lookups, lanes, setup)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn lanes_words_avx2<const K: usize>(
    table: &PackedTexels,
    words: [&[u32]; K],
    sampler: &SamplerState,
    lookups: &PackedLanes,
    lanes: u16,
    setup: &LevelSetup,
) -> ([[u32; N]; K], u64) {
    lanes_words::<K, false>(table, words, sampler, lookups, lanes, setup)
}

/// [`packed_body`]'s fixed-point lookup of prepared lanes, for `K` buffers.
#[inline(always)]
fn lanes_words<const K: usize, const GATHER16: bool>(
    table: &PackedTexels,
    words: [&[u32]; K],
    sampler: &SamplerState,
    lookups: &PackedLanes,
    lanes: u16,
    setup: &LevelSetup,
) -> ([[u32; N]; K], u64) {
    let &LevelSetup { base, top, c, .. } = setup;
    let plan = level_plan(table, sampler, lookups, lanes, base, top, c);
    fixed_words::<K, GATHER16>(table, words, sampler, &plan, lanes, lookups.counted)
}

/// The packed kernel of [`sample_implicit`], its texels as `R`.
#[inline(always)]
fn implicit_packed<R: PackedResult>(
    texture: &Texture,
    sampler: &SamplerState,
    request: &SampleRequest<'_>,
    setup: &LevelSetup,
    fixed: bool,
    counted: u16,
    fetches: &mut u64,
) -> Option<R> {
    if !implicit_covers(texture, sampler) {
        return None;
    }
    implicit_checked(texture, sampler, request, setup, fixed, counted, fetches)
}

/// Whether the packed kernel of [`sample_implicit`] covers this texture and sampler: the checks
/// that depend on them alone (a complete packed copy within i32 indices, no anisotropic probes,
/// a covered target, format and wrap modes).
pub(crate) fn implicit_covers(texture: &Texture, sampler: &SamplerState) -> bool {
    let packed = texture.packed();
    // As `sample_with`: probes only where the clamped anisotropy exceeds 1 (NaN takes none).
    let anisotropy = sampler.max_anisotropy.clamp(1.0, crate::sampler::MAX_ANISOTROPY);
    let isotropic = anisotropy <= 1.0 || anisotropy.is_nan();
    packed.complete && packed.words.len() <= i32::MAX as usize && isotropic && covered(texture, sampler)
}

/// [`sample_implicit_counted`] for a texture and sampler that [`implicit_covers`] accepted and
/// that are complete and not depth (a [`crate::stamp_sampler::StampSampler`] checked them once),
/// with the set-up and [`sampler_fixed::applies`] of the pair: the same bits, without the checks.
#[inline(always)]
pub(crate) fn implicit_checked<R: PackedResult>(
    texture: &Texture,
    sampler: &SamplerState,
    request: &SampleRequest<'_>,
    setup: &LevelSetup,
    fixed: bool,
    counted: u16,
    fetches: &mut u64,
) -> Option<R> {
    if request.lanes == 0 {
        return None;
    }
    let &LevelSetup { base, top, c, .. } = setup;
    let stamp = ImplicitStamp::of(texture, request, setup, counted);
    run_packed(texture.packed(), sampler, PackedInput::Implicit(stamp), request.lanes, base, top, c, fixed, fetches)
}

/// The texels a packed kernel gives its caller: f32 channels, or each lane's texel as a packed
/// RGBA8 word (of fixed-point filtering only; byte k of a channel stands for k / 255).
pub(crate) trait PackedResult: Sized {
    /// The result of fixed-point filtering, each lane's texel as a packed word (inactive lanes 0).
    fn from_words(words: [u32; N]) -> Self;
    /// The result of f32 filtering; None where `Self` holds words only.
    fn from_channels(channels: [Lanes; 4]) -> Option<Self>;
}

/// Packed RGBA8 words as channels: each word's bytes k as k / 255, bit for bit.
#[inline(always)]
pub(crate) fn word_channels(word: &[u32; N]) -> [Lanes; 4] {
    // One channel at a time into its own array (LLVM otherwise vectorizes across channels and
    // scatters).
    let channel = |shift: u32| {
        let mut v = [0.0f32; N];
        for l in 0..N {
            v[l] = unorm8_to_f32((word[l] >> shift) & 0xff);
        }
        v
    };
    [channel(0), channel(8), channel(16), channel(24)]
}

impl PackedResult for [Lanes; 4] {
    /// A word's bytes k as k / 255, bit for bit.
    #[inline(always)]
    fn from_words(word: [u32; N]) -> Self {
        word_channels(&word)
    }

    #[inline(always)]
    fn from_channels(channels: [Lanes; 4]) -> Option<Self> {
        Some(channels)
    }
}

impl PackedResult for [u32; N] {
    #[inline(always)]
    fn from_words(words: [u32; N]) -> Self {
        words
    }

    #[inline(always)]
    fn from_channels(_: [Lanes; 4]) -> Option<Self> {
        None
    }
}

/// Runs the packed unorm8 colour kernel in the best compiled variant, adding the texels read to
/// `fetches`. The kernels add them too and return the texels alone, so the 256-byte result goes
/// straight to each caller's return slot (it was copied twice through `memcpy` on the way out
/// when returned with its count: 2.5 % of S4's samples).
#[allow(clippy::too_many_arguments)]
fn run_packed<R: PackedResult>(
    packed: &PackedTexels,
    sampler: &SamplerState,
    input: PackedInput<'_>,
    lanes: u16,
    base: u32,
    q: u32,
    c: f32,
    fixed: bool,
    fetches: &mut u64,
) -> Option<R> {
    match kernel_isa() {
        // SAFETY: kernel_isa() chose the variant from the CPU's features.
        #[cfg(target_arch = "x86_64")]
        KernelIsa::Avx512 => unsafe { packed_avx512(packed, sampler, input, lanes, base, q, c, fixed, fetches) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        KernelIsa::Avx2 => unsafe { packed_avx2(packed, sampler, input, lanes, base, q, c, fixed, fetches) },
        _ => packed_stamp::<R, false>(packed, sampler, input, lanes, base, q, c, fixed, fetches),
    }
}

#[allow(clippy::too_many_arguments)]
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn packed_avx512<R: PackedResult>(
    packed: &PackedTexels,
    sampler: &SamplerState,
    input: PackedInput<'_>,
    lanes: u16,
    base: u32,
    q: u32,
    c: f32,
    fixed: bool,
    fetches: &mut u64,
) -> Option<R> {
    // Fixed-point LINEAR on the base level for every lane (no mipmaps, one filter: λ = 0 ≤ c
    // selects the base level and the magnification filter, as `packed_body` would).
    if let PackedInput::Implicit(stamp) = input {
        if fixed && !stamp.cube && !stamp.lod && sampler.mag_filter == MagFilter::Linear {
            let level = &packed.levels[base as usize];
            let wrap = [sampler.wrap_s, sampler.wrap_t];
            let [s, t, _] = stamp.coords;
            if let Some((words, _)) = crate::sampler_bilinear::stamp_avx512(&packed.words, level, wrap, s, t, lanes) {
                // Four texels per lane, counted for the counted lanes only (helper lanes are not).
                *fetches += 4 * (lanes & stamp.counted).count_ones() as u64;
                return Some(R::from_words(words));
            }
        }
    }
    packed_stamp::<R, true>(packed, sampler, input, lanes, base, q, c, fixed, fetches)
}

#[allow(clippy::too_many_arguments)]
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn packed_avx2<R: PackedResult>(
    packed: &PackedTexels,
    sampler: &SamplerState,
    input: PackedInput<'_>,
    lanes: u16,
    base: u32,
    q: u32,
    c: f32,
    fixed: bool,
    fetches: &mut u64,
) -> Option<R> {
    packed_stamp::<R, false>(packed, sampler, input, lanes, base, q, c, fixed, fetches)
}

/// The packed kernel on prepared or implicit lanes; `GATHER16` (only in the AVX-512 variant)
/// reads the texels with 16-lane gathers ([`packed_gather`]).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn packed_stamp<R: PackedResult, const GATHER16: bool>(
    packed: &PackedTexels,
    sampler: &SamplerState,
    input: PackedInput<'_>,
    lanes: u16,
    base: u32,
    q: u32,
    c: f32,
    fixed: bool,
    fetches: &mut u64,
) -> Option<R> {
    let prepared = match input {
        PackedInput::Lanes(prepared) => *prepared,
        PackedInput::Implicit(stamp) => implicit_lanes::<GATHER16>(sampler, &stamp, lanes)?,
    };
    packed_body::<R, GATHER16>(packed, sampler, &prepared, lanes, base, q, c, fixed, fetches)
}

/// Faces, face coordinates and λ of an implicit-LOD stamp, 16 lanes wide: `sampler::cube_face`
/// and `sample_with`'s λ (per quad from its first pixel's differences; per pixel on its own face
/// for cube maps), the same operations in the same order, so the same bits. None when an active
/// lane's face coordinates are NaN or beyond ±2^23.
#[inline(always)]
fn implicit_lanes<const GATHER16: bool>(
    sampler: &SamplerState,
    stamp: &ImplicitStamp<'_>,
    lanes: u16,
) -> Option<PackedLanes> {
    const LIMIT: f32 = 8_388_608.0;
    let [x, y, z] = stamp.coords;
    let mut face = [0u32; N];
    let (mut s, mut t) = (*x, *y);
    if stamp.cube {
        for l in 0..N {
            let (rx, ry, rz) = (x[l], y[l], z[l]);
            let (ax, ay, az) = (rx.abs(), ry.abs(), rz.abs());
            // Table 3.19, ties to Z, then Y, then X (as `cube_face`).
            let on_z = az >= ax && az >= ay;
            let on_y = !on_z && ay >= ax;
            let on_x = !on_z && !on_y;
            face[l] = if on_z {
                if rz >= 0.0 {
                    4
                } else {
                    5
                }
            } else if on_y {
                if ry >= 0.0 {
                    2
                } else {
                    3
                }
            } else if rx >= 0.0 {
                0
            } else {
                1
            };
            let sc = if on_z {
                if rz >= 0.0 {
                    rx
                } else {
                    -rx
                }
            } else if on_y {
                rx
            } else if rx >= 0.0 {
                -rz
            } else {
                rz
            };
            let tc = if on_y {
                if ry >= 0.0 {
                    rz
                } else {
                    -rz
                }
            } else {
                -ry
            };
            let ma = if on_z {
                az
            } else if on_x {
                ax
            } else {
                ay
            };
            s[l] = if ma == 0.0 { 0.5 } else { 0.5 * (sc / ma + 1.0) };
            t[l] = if ma == 0.0 { 0.5 } else { 0.5 * (tc / ma + 1.0) };
        }
    }
    // One flag over all lanes rather than a return per lane, so the test runs 16 lanes wide.
    let mut outside = false;
    for l in 0..N {
        outside |= (lanes & (1 << l) != 0) & !(s[l].abs() < LIMIT && t[l].abs() < LIMIT);
    }
    if outside {
        return None;
    }
    let mut lambda = [0.0f32; N];
    if stamp.lod {
        let clamp = |l: f32| {
            let l = if l.is_nan() { 0.0 } else { l };
            l.max(sampler.min_lod).min(sampler.max_lod)
        };
        if stamp.cube {
            let rho = cube_rho(stamp.coords, &face, stamp.dims);
            #[cfg(target_arch = "x86_64")]
            // SAFETY: GATHER16 is true only under `packed_avx512`, which runs where the CPU has
            // AVX-512F.
            let log_rho = if GATHER16 {
                log2::log2_lanes_by(rho, |entry| unsafe { log2::table16_avx512(entry) })
            } else {
                log2::log2_lanes(rho)
            };
            #[cfg(not(target_arch = "x86_64"))]
            let log_rho = log2::log2_lanes(rho);
            for l in 0..N {
                lambda[l] = clamp(log_rho[l] + stamp.bias);
            }
        } else {
            let mut rho = [0.0f32; 4];
            for (quad, rho) in rho.iter_mut().enumerate() {
                let b = quad * 4;
                let (mut x2, mut y2) = (0.0f32, 0.0f32);
                for (axis, c) in [x, y].into_iter().enumerate() {
                    let (dx, dy) = (c[b + 1] - c[b], c[b + 2] - c[b]);
                    x2 += (dx * stamp.dims[axis]).powi(2);
                    y2 += (dy * stamp.dims[axis]).powi(2);
                }
                *rho = x2.sqrt().max(y2.sqrt());
            }
            let log_rho = log2::log2_lanes(rho);
            for quad in 0..4 {
                lambda[quad * 4..quad * 4 + 4].fill(clamp(log_rho[quad] + stamp.bias));
            }
        }
    }
    Some(PackedLanes { face, s, t, lambda, counted: stamp.counted })
}

/// ρ per pixel of a cube-map stamp on each pixel's own face (`sample_with`'s chain rule:
/// d(sc/ma) = (dsc·ma − sc·dma)/ma² from the direction's differences along the pixel's quad row
/// and column), 16 lanes wide.
#[inline(always)]
fn cube_rho(coords: &[Lanes; 3], face: &[u32; N], dims: [f32; 2]) -> [f32; N] {
    // The face's sc, tc and ma axes per lane.
    let mut axes = [[0.0f32; N]; 9];
    for l in 0..N {
        let (sc, tc, ma) = cube_face_axes(face[l] as usize);
        for i in 0..3 {
            axes[i][l] = sc[i];
            axes[3 + i][l] = tc[i];
            axes[6 + i][l] = ma[i];
        }
    }
    // Lanes b..b+4 are (0,0) (1,0) (0,1) (1,1): the row pair and the column pair of each lane.
    let mut along_row = [[0.0f32; N]; 3];
    let mut along_column = [[0.0f32; N]; 3];
    for a in 0..3 {
        for l in 0..N {
            let (b, k) = (l & !3, l & 3);
            let (row, column) = (b + (k & 2), b + (k & 1));
            along_row[a][l] = coords[a][row + 1] - coords[a][row];
            along_column[a][l] = coords[a][column + 2] - coords[a][column];
        }
    }
    // dot(axis, v) = a0·v0 + a1·v1 + a2·v2, as `sample_with` adds.
    let mut ma = [0.0f32; N];
    let mut ma_row = [0.0f32; N];
    let mut ma_column = [0.0f32; N];
    for l in 0..N {
        ma[l] = axes[6][l] * coords[0][l] + axes[7][l] * coords[1][l] + axes[8][l] * coords[2][l];
        ma_row[l] = axes[6][l] * along_row[0][l] + axes[7][l] * along_row[1][l] + axes[8][l] * along_row[2][l];
        ma_column[l] =
            axes[6][l] * along_column[0][l] + axes[7][l] * along_column[1][l] + axes[8][l] * along_column[2][l];
    }
    let (mut x2, mut y2) = ([0.0f32; N], [0.0f32; N]);
    for axis in 0..2 {
        let o = 3 * axis;
        for l in 0..N {
            let c = axes[o][l] * coords[0][l] + axes[o + 1][l] * coords[1][l] + axes[o + 2][l] * coords[2][l];
            let c_row =
                axes[o][l] * along_row[0][l] + axes[o + 1][l] * along_row[1][l] + axes[o + 2][l] * along_row[2][l];
            let c_column = axes[o][l] * along_column[0][l]
                + axes[o + 1][l] * along_column[1][l]
                + axes[o + 2][l] * along_column[2][l];
            let m = ma[l];
            let dx = 0.5 * (c_row * m - c * ma_row[l]) / (m * m);
            let dy = 0.5 * (c_column * m - c * ma_column[l]) / (m * m);
            let (dx, dy) = if m > 0.0 { (dx, dy) } else { (0.0, 0.0) };
            x2[l] += (dx * dims[axis]).powi(2);
            y2[l] += (dy * dims[axis]).powi(2);
        }
    }
    let mut rho = [0.0f32; N];
    for l in 0..N {
        rho[l] = x2[l].sqrt().max(y2[l].sqrt());
    }
    rho
}

/// k / 255 for k in 0..=255, bit for bit, without a division: k / 255 = k · 65793 / 2^24 ·
/// (1 + 2^−24 + 2^−48 + ...), and rounding b + b·2^−24 (b = k · 65793 / 2^24, exact: an integer
/// below 2^24 times a power of two, so one float multiply by 65793 / 2^24 gives it) is the
/// correctly rounded quotient for every k (`unorm8_formula_is_the_quotient` checks all 256).
#[inline(always)]
pub(crate) fn unorm8_to_f32(k: u32) -> f32 {
    const TWO_TO_MINUS_24: f32 = 1.0 / 16_777_216.0;
    const STEP: f32 = 65_793.0 / 16_777_216.0;
    let b = k as i32 as f32 * STEP;
    b + b * TWO_TO_MINUS_24
}

/// Unorm8 colour over a stamp whose lanes may each take their own face and levels (per-quad λ,
/// per-pixel cube λ and faces): the level choice per lane ([`level_plan`]), then up to two
/// structure-of-arrays passes over the packed buffer (taps, gathers, k / 255 and the filter 16
/// lanes wide, inactive lanes computing at index 0), then the trilinear mix. Returns the colours
/// (as `R`) and adds the texels read to `fetches`; None (nothing added) where `R` cannot hold the
/// result of f32 filtering.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn packed_body<R: PackedResult, const GATHER16: bool>(
    packed: &PackedTexels,
    sampler: &SamplerState,
    lookups: &PackedLanes,
    lanes: u16,
    base: u32,
    q: u32,
    c: f32,
    fixed: bool,
    fetches: &mut u64,
) -> Option<R> {
    let plan = level_plan(packed, sampler, lookups, lanes, base, q, c);
    if fixed {
        let ([word], count) =
            fixed_words::<1, GATHER16>(packed, [&packed.words], sampler, &plan, lanes, lookups.counted);
        // Inactive lanes hold 0 (packed_pass_fixed), which converts to 0.
        *fetches += count;
        return Some(R::from_words(word));
    }
    let first = first_fields::<GATHER16>(packed, &plan);
    let LevelPlan { linear, linear_lanes, blend: f, is_two, two, s, t, .. } = &plan;
    let taps = (linear, *linear_lanes);
    let counted = lookups.counted;
    if *two == 0 {
        let (out, mut count) = packed_pass::<GATHER16>(packed, sampler, &first, taps, s, t, lanes);
        if counted & lanes != lanes {
            count = texels_read(*linear_lanes, lanes & counted);
        }
        let out = R::from_channels(out)?;
        *fetches += count;
        return Some(out);
    }
    // Both levels' loads before either filter, as in `fixed_words`.
    let second = second_fields::<GATHER16>(packed, &plan, &first);
    let (pass, pass2) = (pass_taps(sampler, &first, linear, s, t), pass_taps(sampler, &second, linear, s, t));
    let gathered = packed_gather::<1, GATHER16>([&packed.words], &first.0, &first.1, &pass.corners, lanes);
    let gathered2 = packed_gather::<1, GATHER16>([&packed.words], &second.0, &second.1, &pass2.corners, *two);
    let (mut out, mut count) = pass_filter(&pass, gathered, taps, lanes);
    let (t2, count2) = pass_filter(&pass2, gathered2, taps, *two);
    if counted & lanes != lanes {
        count = texels_read(*linear_lanes, lanes & counted);
    }
    count += if counted & two != *two { texels_read(*linear_lanes, two & counted) } else { count2 };
    for ch in 0..4 {
        let (o, t2) = (&mut out[ch], &t2[ch]);
        for l in 0..N {
            let mixed = (1.0 - f[l]) * o[l] + f[l] * t2[l];
            o[l] = if is_two[l] { mixed } else { o[l] };
        }
    }
    let out = R::from_channels(out)?;
    *fetches += count;
    Some(out)
}

/// Each lane's levels as the packed kernel reads them; inactive lanes take the first active
/// lane's face and levels (valid entries, results dropped) and compute at coordinates 0.
struct LevelPlan {
    /// The first level's entry in the packed table.
    first: [u32; N],
    /// The second level's entry (trilinear lanes).
    second: [u32; N],
    /// The face (inactive lanes: the first active lane's).
    face: [u32; N],
    /// The first level in the face's chain (for its sizes, [`packed_levels`]).
    first_level: [u32; N],
    /// The second level in the face's chain.
    second_level: [u32; N],
    /// LINEAR (else NEAREST) filtering, as flags and as a lane mask (of all 16 lanes).
    linear: [bool; N],
    linear_lanes: u16,
    /// The mipmap blend factor of the second level.
    blend: [f32; N],
    /// Active lanes that mix two levels, as flags and as a lane mask.
    is_two: [bool; N],
    two: u16,
    /// The face coordinates.
    s: [f32; N],
    t: [f32; N],
}

/// The level choice of [`packed_body`] (`select_levels` per lane, 16 lanes wide where λ differs
/// between lanes) and each lane's table entries.
#[inline(always)]
fn level_plan(
    packed: &PackedTexels,
    sampler: &SamplerState,
    lookups: &PackedLanes,
    lanes: u16,
    base: u32,
    q: u32,
    c: f32,
) -> LevelPlan {
    let first_lane = lanes.trailing_zeros() as usize;
    let active = |l: usize| lanes & (1 << l) != 0;
    let lambda0 = lookups.lambda[first_lane];
    // Inactive lanes take the first active lane's λ and face (valid levels, results dropped).
    let mut shared = true;
    for l in 0..N {
        shared &= !active(l) | (lookups.lambda[l].to_bits() == lambda0.to_bits());
    }
    // Loops rather than `array::from_fn`, whose closures may stay out of line in baseline code.
    let mut active_lane = [false; N];
    for (l, a) in active_lane.iter_mut().enumerate() {
        *a = active(l);
    }
    let (mut first_level, mut second_level) = ([0u32; N], [0u32; N]);
    let mut linear = [false; N];
    let mut f = [0.0f32; N];
    let mut is_two = [false; N];
    if shared {
        // One choice for every lane, broadcast.
        let choice = select_levels(sampler, lambda0, base, q, c);
        first_level = [choice.first; N];
        second_level = [choice.second; N];
        linear = [choice.linear; N];
        f = [choice.blend; N];
        is_two = [choice.two; N];
    } else if !levels_soa(
        sampler,
        &lookups.lambda,
        &active_lane,
        lambda0,
        base,
        q,
        c,
        &mut [&mut first_level, &mut second_level],
        &mut f,
        &mut is_two,
        &mut linear,
    ) {
        for l in 0..N {
            let choice = select_levels(sampler, if active(l) { lookups.lambda[l] } else { lambda0 }, base, q, c);
            first_level[l] = choice.first;
            second_level[l] = choice.second;
            linear[l] = choice.linear;
            f[l] = choice.blend;
            is_two[l] = choice.two;
        }
    }
    let face0 = lookups.face[first_lane];
    // Table indices in 32 bits (at most 6 faces of at most 15 levels), so the lanes stay 16 wide.
    let levels_per_face = packed.levels_per_face as u32;
    let (mut first, mut second) = ([0u32; N], [0u32; N]);
    let (mut s, mut t) = ([0.0f32; N], [0.0f32; N]);
    let mut face = [0u32; N];
    let mut two = 0u16;
    // Once a plan: the passes and the texel counts read the mask (building it from the flags
    // had compiled to a horizontal reduction at each of them).
    let mut linear_lanes = 0u16;
    for l in 0..N {
        linear_lanes |= (linear[l] as u16) << l;
    }
    for l in 0..N {
        face[l] = if active_lane[l] { lookups.face[l] } else { face0 };
        let entry_base = face[l] * levels_per_face;
        first[l] = entry_base + first_level[l];
        second[l] = entry_base + second_level[l];
        s[l] = if active_lane[l] { lookups.s[l] } else { 0.0 };
        t[l] = if active_lane[l] { lookups.t[l] } else { 0.0 };
        is_two[l] &= active_lane[l];
        two |= (is_two[l] as u16) << l;
    }
    LevelPlan { first, second, face, first_level, second_level, linear, linear_lanes, blend: f, is_two, two, s, t }
}

/// Where each lane's first level lies (offset and sizes).
#[inline(always)]
fn first_fields<const GATHER16: bool>(table: &PackedTexels, plan: &LevelPlan) -> LevelFields {
    packed_levels::<GATHER16>(table, &plan.first, &plan.first_level, &plan.face)
}

/// Where each lane's second level lies. The second level of a `two` lane is the next one of its
/// face (`select_levels`: d1 + 1), which a complete buffer places right after the first
/// ([`next_levels`]: no table read).
#[inline(always)]
fn second_fields<const GATHER16: bool>(table: &PackedTexels, plan: &LevelPlan, first: &LevelFields) -> LevelFields {
    if table.complete {
        next_levels(first)
    } else {
        packed_levels::<GATHER16>(table, &plan.second, &plan.second_level, &plan.face)
    }
}

/// The fixed-point half of [`packed_body`] for `K` buffers laid out as `table` says (their words
/// at the same indices): each level's filtered texel as a packed word, the levels mixed per
/// byte. Returns each buffer's words and the texels read from each (counting the `counted`
/// lanes).
#[inline(always)]
fn fixed_words<const K: usize, const GATHER16: bool>(
    table: &PackedTexels,
    words: [&[u32]; K],
    sampler: &SamplerState,
    plan: &LevelPlan,
    lanes: u16,
    counted: u16,
) -> ([[u32; N]; K], u64) {
    let first = first_fields::<GATHER16>(table, plan);
    let LevelPlan { linear, linear_lanes, blend, is_two, two, s, t, .. } = plan;
    let taps = (linear, *linear_lanes);
    if *two == 0 {
        let (word, mut count) = packed_pass_fixed::<K, GATHER16>(words, sampler, &first, taps, s, t, lanes);
        if counted & lanes != lanes {
            count = texels_read(*linear_lanes, lanes & counted);
        }
        return (word, count);
    }
    // Both levels' loads before either filter, so that the second level's loads go out while
    // the first's are still in flight (the first pass's loads, waiting on the caches, had been an
    // eighth of S4's packed-kernel samples, the second's a twenty-fifth).
    let second = second_fields::<GATHER16>(table, plan, &first);
    let (pass, pass2) = (fixed_pass_taps(sampler, &first, taps, s, t), fixed_pass_taps(sampler, &second, taps, s, t));
    let gathered = packed_gather::<K, GATHER16>(words, &first.0, &first.1, &pass.corners, lanes);
    let gathered2 = packed_gather::<K, GATHER16>(words, &second.0, &second.1, &pass2.corners, *two);
    let (mut word, mut count) = fixed_pass_filter(&pass, gathered, taps, lanes);
    let (word2, count2) = fixed_pass_filter(&pass2, gathered2, taps, *two);
    if counted & lanes != lanes {
        count = texels_read(*linear_lanes, lanes & counted);
    }
    count += if counted & two != *two { texels_read(*linear_lanes, two & counted) } else { count2 };
    let mut weight = [0u32; N];
    for l in 0..N {
        weight[l] = sampler_fixed::mip_weight(blend[l]);
    }
    for (word, word2) in word.iter_mut().zip(&word2) {
        for l in 0..N {
            let mixed = sampler_fixed::lerp_words(word[l], word2[l], weight[l]);
            word[l] = if is_two[l] { mixed } else { word[l] };
        }
    }
    (word, count)
}

/// `select_levels` for every lane at once (inactive lanes take `lambda0`) where the minifying
/// filter is LINEAR_MIPMAP_LINEAR: every branch's operations on every lane, then a select, so
/// the same bits. False (nothing to use) for other filters or where some lane's base + λ is NaN
/// or beyond ±2^31 (`floor_fast`'s other branches).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn levels_soa(
    sampler: &SamplerState,
    lambda: &[f32; N],
    active: &[bool; N],
    lambda0: f32,
    base: u32,
    q: u32,
    c: f32,
    levels: &mut [&mut [u32; N]; 2],
    blend: &mut [f32; N],
    two: &mut [bool; N],
    linear: &mut [bool; N],
) -> bool {
    if sampler.min_filter != MinFilter::LinearMipmapLinear {
        return false;
    }
    let mag_linear = sampler.mag_filter == MagFilter::Linear;
    let (base_f, q_f) = (base as f32, q as f32);
    let mut odd = false;
    for l in 0..N {
        let lambda = if active[l] { lambda[l] } else { lambda0 };
        let bl = base_f + lambda;
        odd |= bl.is_nan() | (bl.abs() >= 2_147_483_520.0);
        // floor_fast for |bl| < 2^31, bl held in ±(2^31 − 256) by comparisons first (odd lanes
        // only move; NaN to the lower bound) so the conversion needs no saturation and stays a
        // vector (the saturating `as i32` went lane by lane).
        let held = min_f(max_f(bl, -2_147_483_392.0), 2_147_483_392.0);
        let truncated = trunc_in_range(held) as f32;
        let floor = if truncated > bl { truncated - 1.0 } else { truncated };
        // ⌊base + λ⌋, at least the base level. It lies in [0, 2^31 − 256] where the lane is not odd;
        // odd lanes (whose levels are not used) are held there by comparisons, so the conversion
        // needs no saturation and stays a vector (the saturating `as u32` went lane by lane: a
        // sixth of S4's packed-kernel samples).
        let d1 = trunc_in_range(min_f(max_f(floor, base_f), 2_147_483_392.0)) as u32;
        let d2 = d1.saturating_add(1).min(q);
        let magnified = lambda <= c;
        let top = bl >= q_f;
        levels[0][l] = if magnified {
            base
        } else if top {
            q
        } else {
            d1
        };
        levels[1][l] = if magnified {
            base
        } else if top {
            q
        } else {
            d2
        };
        blend[l] = if magnified || top { 0.0 } else { bl - floor };
        two[l] = !magnified && !top;
        linear[l] = !magnified || mag_linear;
    }
    !odd
}

/// One level per lane (`fields`: where it lies, from [`packed_levels`]) filtered NEAREST or
/// LINEAR, all lanes at once; lanes outside `lanes` give 0 and read nothing that counts. The pass
/// in its two halves: [`pass_taps`] with [`packed_gather`], then [`pass_filter`].
#[inline(always)]
fn packed_pass<const GATHER16: bool>(
    packed: &PackedTexels,
    sampler: &SamplerState,
    fields: &LevelFields,
    taps: (&[bool; N], u16),
    s: &[f32; N],
    t: &[f32; N],
    lanes: u16,
) -> ([Lanes; 4], u64) {
    let pass = pass_taps(sampler, fields, taps.0, s, t);
    let gathered = packed_gather::<1, GATHER16>([&packed.words], &fields.0, &fields.1, &pass.corners, lanes);
    pass_filter(&pass, gathered, taps, lanes)
}

/// The taps of one f32 pass over a level per lane (`fields`).
struct PassTaps {
    s: AxisTaps,
    t: AxisTaps,
    corners: CornerTaps,
}

#[inline(always)]
fn pass_taps(sampler: &SamplerState, fields: &LevelFields, linear: &[bool; N], s: &[f32; N], t: &[f32; N]) -> PassTaps {
    let (_, width, height) = fields;
    let ts = axis_taps(sampler.wrap_s, s, width);
    let tt = axis_taps(sampler.wrap_t, t, height);
    // Corner k of lane l: (i0, j0), (i1, j0), (i0, j1), (i1, j1); NEAREST reads its texel 4 times.
    let mut corners = CornerTaps { i0: [0; N], i1: [0; N], j0: [0; N], j1: [0; N] };
    for l in 0..N {
        (corners.i0[l], corners.i1[l], corners.j0[l], corners.j1[l]) = if linear[l] {
            (ts.i0[l], ts.i1[l], tt.i0[l], tt.i1[l])
        } else {
            (ts.nearest[l], ts.nearest[l], tt.nearest[l], tt.nearest[l])
        };
    }
    PassTaps { s: ts, t: tt, corners }
}

/// The filter of one f32 pass over its gathered corners (None: the buffer was empty, and the
/// pass gives zeros and reads nothing); lanes outside `lanes` give 0.
#[inline(always)]
fn pass_filter(
    pass: &PassTaps,
    gathered: Option<[[[u32; N]; 4]; 1]>,
    (linear, linear_lanes): (&[bool; N], u16),
    lanes: u16,
) -> ([Lanes; 4], u64) {
    let Some([word]) = gathered else {
        return ([[0.0; N]; 4], 0);
    };
    let (ts, tt) = (&pass.s, &pass.t);
    let mut out = [[0.0f32; N]; 4];
    for ch in 0..4 {
        let shift = 8 * ch as u32;
        let texel = |k: usize, l: usize| unorm8_to_f32((word[k][l] >> shift) & 0xff);
        for l in 0..N {
            // (1 − a)·t00 + a·t10, (1 − a)·t01 + a·t11, then the same in t (the general path's
            // order).
            let (a, b) = (ts.alpha[l], tt.alpha[l]);
            let t00 = texel(0, l);
            let bottom = (1.0 - a) * t00 + a * texel(1, l);
            let top = (1.0 - a) * texel(2, l) + a * texel(3, l);
            let v = if linear[l] { (1.0 - b) * bottom + b * top } else { t00 };
            out[ch][l] = if lanes & (1 << l) != 0 { v } else { 0.0 };
        }
    }
    (out, texels_read(linear_lanes, lanes))
}

/// [`packed_pass`] in fixed point (`sampler_fixed`) of `K` buffers of one layout: each lane's
/// filtered texel of each buffer as a packed RGBA8 word, and the texels read from each. The pass
/// in its two halves: [`fixed_pass_taps`] with [`packed_gather`], then [`fixed_pass_filter`].
#[inline(always)]
fn packed_pass_fixed<const K: usize, const GATHER16: bool>(
    words: [&[u32]; K],
    sampler: &SamplerState,
    fields: &LevelFields,
    taps: (&[bool; N], u16),
    s: &[f32; N],
    t: &[f32; N],
    lanes: u16,
) -> ([[u32; N]; K], u64) {
    let pass = fixed_pass_taps(sampler, fields, taps, s, t);
    let gathered = packed_gather::<K, GATHER16>(words, &fields.0, &fields.1, &pass.corners, lanes);
    fixed_pass_filter(&pass, gathered, taps, lanes)
}

/// The taps of one fixed-point pass over a level per lane (`fields`): LINEAR lanes' fixed-point
/// taps and weights, NEAREST lanes' texel under (s, t) as the float kernel reads it.
struct FixedPassTaps {
    s: FixedAxisTaps,
    t: FixedAxisTaps,
    corners: CornerTaps,
}

#[inline(always)]
fn fixed_pass_taps(
    sampler: &SamplerState,
    fields: &LevelFields,
    (linear, linear_lanes): (&[bool; N], u16),
    s: &[f32; N],
    t: &[f32; N],
) -> FixedPassTaps {
    let (_, width, height) = fields;
    let ts = fixed_axis_taps(sampler.wrap_s, s, width);
    let tt = fixed_axis_taps(sampler.wrap_t, t, height);
    let mut corners = CornerTaps { i0: ts.i0, i1: ts.i1, j0: tt.i0, j1: tt.i1 };
    if linear_lanes != u16::MAX {
        // NEAREST lanes read the texel under (s, t), as the float kernel does.
        let near_s = axis_taps(sampler.wrap_s, s, width);
        let near_t = axis_taps(sampler.wrap_t, t, height);
        for l in 0..N {
            if !linear[l] {
                (corners.i0[l], corners.i1[l]) = (near_s.nearest[l], near_s.nearest[l]);
                (corners.j0[l], corners.j1[l]) = (near_t.nearest[l], near_t.nearest[l]);
            }
        }
    }
    FixedPassTaps { s: ts, t: tt, corners }
}

/// The filter of one fixed-point pass over its gathered corners (None: a buffer was empty, and
/// the pass gives zeros and reads nothing): LINEAR lanes mix the packed texels per byte; lanes
/// outside `lanes` give 0.
#[inline(always)]
fn fixed_pass_filter<const K: usize>(
    pass: &FixedPassTaps,
    gathered: Option<[[[u32; N]; 4]; K]>,
    (linear, linear_lanes): (&[bool; N], u16),
    lanes: u16,
) -> ([[u32; N]; K], u64) {
    let Some(gathered) = gathered else {
        return ([[0; N]; K], 0);
    };
    let (ts, tt) = (&pass.s, &pass.t);
    let mut out = [[0u32; N]; K];
    for (out, word) in out.iter_mut().zip(&gathered) {
        for l in 0..N {
            let bottom = sampler_fixed::lerp_words(word[0][l], word[1][l], ts.weight[l]);
            let top = sampler_fixed::lerp_words(word[2][l], word[3][l], ts.weight[l]);
            let v = if linear[l] { sampler_fixed::lerp_words(bottom, top, tt.weight[l]) } else { word[0][l] };
            out[l] = if lanes & (1 << l) != 0 { v } else { 0 };
        }
    }
    (out, texels_read(linear_lanes, lanes))
}

/// Texels a pass reads: 4 per LINEAR lane (bit set in `linear_lanes`), 1 per NEAREST lane.
#[inline(always)]
fn texels_read(linear_lanes: u16, lanes: u16) -> u64 {
    let linear_count = (lanes & linear_lanes).count_ones() as u64;
    4 * linear_count + (lanes.count_ones() as u64 - linear_count)
}

/// The texel columns (i) and rows (j) of each lane's four corners.
struct CornerTaps {
    i0: [i32; N],
    i1: [i32; N],
    j0: [i32; N],
    j1: [i32; N],
}

/// Fixed-point LINEAR taps of one axis for all lanes (`sampler_fixed::linear_taps`; coordinates
/// finite and below 2^23, checked by the callers).
struct FixedAxisTaps {
    i0: [i32; N],
    i1: [i32; N],
    weight: [u32; N],
}

#[inline(always)]
fn fixed_axis_taps(mode: WrapMode, coord: &[f32; N], size: &[i32; N]) -> FixedAxisTaps {
    let mut t = FixedAxisTaps { i0: [0; N], i1: [0; N], weight: [0; N] };
    let repeat = mode == WrapMode::Repeat;
    let mut fill = |repeat: bool| {
        for l in 0..N {
            let (i0, i1, w) = sampler_fixed::linear_taps(repeat, coord[l], size[l], floor_in_range);
            t.i0[l] = i0;
            t.i1[l] = i1;
            t.weight[l] = w as u32;
        }
    };
    // One loop per mode, so each compiles without the other's branch.
    if repeat {
        fill(true)
    } else {
        fill(false)
    }
    t
}

/// Each lane's level in the packed buffer: the offset of its first texel, its width and height.
type LevelFields = ([i32; N], [i32; N], [i32; N]);

/// Each lane's level in the packed buffer from its table entry (`face` · levels a face + `level`),
/// its face and its level in the face's chain. The sizes of a complete buffer follow from the
/// level alone (max(size >> level, 1) of the base size, as `PackedTexels::new` lays every face
/// out), and so does the offset: the face's start plus the level's origin inside its face
/// (`PackedTexels::level_origins`), so lanes on different levels read no table. With `GATHER16`
/// (only in the AVX-512 variant) that offset is one register permute ([`level_offsets16`]; it had
/// been a microcoded 16-lane gather of the table's field); otherwise the table is read per lane.
#[inline(always)]
fn packed_levels<const GATHER16: bool>(
    packed: &PackedTexels,
    entry: &[u32; N],
    level: &[u32; N],
    face: &[u32; N],
) -> LevelFields {
    let mut offset = [0i32; N];
    let mut width = [1i32; N];
    let mut height = [1i32; N];
    let mut same = true;
    for &e in entry {
        same &= e == entry[0];
    }
    if same {
        let e = packed.levels[entry[0] as usize];
        return ([e.offset as i32; N], [e.width as i32; N], [e.height as i32; N]);
    }
    if !packed.complete {
        for l in 0..N {
            let e = packed.levels[entry[l] as usize];
            offset[l] = e.offset as i32;
            width[l] = e.width as i32;
            height[l] = e.height as i32;
        }
        return (offset, width, height);
    }
    let base = packed.levels[0];
    for l in 0..N {
        // Levels are below 16 (at most 16384 texels a side); wrapping_shr needs no range check.
        width[l] = (base.width.wrapping_shr(level[l]) as i32).max(1);
        height[l] = (base.height.wrapping_shr(level[l]) as i32).max(1);
    }
    #[cfg(target_arch = "x86_64")]
    if GATHER16 && packed.levels_per_face <= packed.level_origins.len() {
        // SAFETY: GATHER16 is true only under `packed_avx512` and `lanes_words_avx512` (and in
        // the unit test, after detecting AVX-512F), which run where the CPU has AVX-512F.
        return (unsafe { level_offsets16(packed, level, face) }, width, height);
    }
    let _ = face;
    for l in 0..N {
        offset[l] = packed.levels[entry[l] as usize].offset as i32;
    }
    (offset, width, height)
}

/// The level after each lane's level in its face's chain, from the fields alone: a complete packed
/// buffer holds each face's levels in order, level l + 1 right after level l's width · height
/// words and max(size >> 1, 1) in each dimension (`PackedTexels::new`), so the second pass of a
/// mipmap blend reads no table (its lookups were 7 % of S4's packed kernel with the first
/// pass's). Lanes whose level is a face's last get fields past it, unused: `two` lanes are below
/// the top level, and `packed_gather` clamps every index to the buffer.
#[inline(always)]
fn next_levels(fields: &LevelFields) -> LevelFields {
    let (offset, width, height) = fields;
    let mut next = ([0i32; N], [1i32; N], [1i32; N]);
    for l in 0..N {
        // Wrapping operations: no overflow checks in the lane loop (offsets and sizes lie in a
        // buffer of at most i32::MAX words, so nothing wraps).
        next.0[l] = offset[l].wrapping_add(width[l].wrapping_mul(height[l]));
        next.1[l] = (width[l] >> 1).max(1);
        next.2[l] = (height[l] >> 1).max(1);
    }
    next
}

/// The offset of level `level[l]` of face `face[l]` in a complete packed buffer for all 16 lanes:
/// f · `face_words` + `level_origins[l]`, the origin read by `vpermd` from a register.
///
/// # Safety
/// The CPU has AVX-512F. (The result is the table's offset where `packed` is complete, has at
/// most 16 levels a face, and each lane's face and level exist.)
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn level_offsets16(packed: &PackedTexels, level: &[u32; N], face: &[u32; N]) -> [i32; N] {
    use std::arch::x86_64::{
        _mm512_add_epi32, _mm512_loadu_si512, _mm512_mullo_epi32, _mm512_permutexvar_epi32, _mm512_set1_epi32,
        _mm512_storeu_si512,
    };
    let mut offsets = [0i32; N];
    // SAFETY: `level`, `face`, `level_origins` and `offsets` are 16 32-bit words (64 bytes,
    // unaligned loads and store); the permute reads each level's low 4 bits.
    unsafe {
        let origins = _mm512_loadu_si512(packed.level_origins.as_ptr().cast());
        let origin = _mm512_permutexvar_epi32(_mm512_loadu_si512(level.as_ptr().cast()), origins);
        let face_start =
            _mm512_mullo_epi32(_mm512_loadu_si512(face.as_ptr().cast()), _mm512_set1_epi32(packed.face_words as i32));
        _mm512_storeu_si512(offsets.as_mut_ptr().cast(), _mm512_add_epi32(face_start, origin));
    }
    offsets
}

/// The packed words at each lane's four corners in each of `K` buffers of one layout (None when
/// one is empty): the indices are computed once. Lanes outside `lanes` may read any texel (their
/// results are dropped). With `GATHER16` (only in the AVX-512 variant): each row as one 64-bit
/// load per lane ([`row_pairs16`]: half the element loads), the corners of the (at most 8) active
/// lanes whose two texels of a row are not adjacent words then read one by one; otherwise one
/// 16-lane `vpgatherdd` per corner and buffer (the lane loop had compiled to pairs of 8-lane `vpgatherqd` on 64-bit indices, the
/// `usize` clamp: 28 % of S3's packed kernel).
#[inline(always)]
fn packed_gather<const K: usize, const GATHER16: bool>(
    words: [&[u32]; K],
    offset: &[i32; N],
    width: &[i32; N],
    corners: &CornerTaps,
    lanes: u16,
) -> Option<[[[u32; N]; 4]; K]> {
    let mut last = usize::MAX;
    for words in words {
        last = last.min(words.len().checked_sub(1)?);
    }
    // Every index lies inside its level (taps are inside the level); the clamp to the buffers
    // only lets the loads go without a bounds check each.
    let mut index = [[0u32; N]; 4];
    for l in 0..N {
        let (i0, i1, j0, j1) = (corners.i0[l], corners.i1[l], corners.j0[l], corners.j1[l]);
        let (row0, row1) = (offset[l] + j0 * width[l], offset[l] + j1 * width[l]);
        index[0][l] = (row0 + i0) as u32;
        index[1][l] = (row0 + i1) as u32;
        index[2][l] = (row1 + i0) as u32;
        index[3][l] = (row1 + i1) as u32;
    }
    let mut word = [[[0u32; N]; 4]; K];
    // Buffers past 2^31 words (never built: levels of at most 16384² texels) take the loop below.
    #[cfg(target_arch = "x86_64")]
    if let (true, Some(last32)) = (GATHER16, u32::try_from(last).ok().filter(|&l| l <= i32::MAX as u32)) {
        // Active lanes whose two texels of a row are not adjacent words (a REPEAT seam, an edge
        // clamp, a level one texel wide): the rows come as pairs all the same, and these lanes'
        // corners are then read one by one (a sixth of S4's lookups have some; they had taken
        // four microcoded `vpgatherdd` instead).
        // SAFETY: GATHER16 is true only where the CPU has AVX-512F (as below).
        let apart = unsafe { apart16(&corners.i0, &corners.i1, lanes) };
        if apart.count_ones() <= 8 && last32 >= 1 {
            // An active adjacent lane's pair lies inside its level, so the clamp to the last pair
            // changes only other lanes' indices (and keeps their reads inside the buffers).
            // SAFETY: GATHER16 is true only where the CPU has AVX-512F (as below).
            let pairs = unsafe { [min16(&index[0], last32 - 1), min16(&index[2], last32 - 1)] };
            for (word, words) in word.iter_mut().zip(words) {
                // SAFETY: GATHER16 is true only under `packed_avx512` and `lanes_words_avx512`,
                // which run where the CPU has AVX-512F; every index is at most `last` − 1, so
                // each pair lies in each buffer, after the clamp.
                unsafe {
                    (word[0], word[1]) = row_pairs16(words, &pairs[0]);
                    (word[2], word[3]) = row_pairs16(words, &pairs[1]);
                }
                let mut lanes_apart = apart;
                while lanes_apart != 0 {
                    let l = lanes_apart.trailing_zeros() as usize;
                    lanes_apart &= lanes_apart - 1;
                    for k in 0..4 {
                        word[k][l] = words[(index[k][l] as usize).min(last)];
                    }
                }
            }
            return Some(word);
        }
        for k in 0..4 {
            for l in 0..N {
                index[k][l] = index[k][l].min(last32);
            }
            for (word, words) in word.iter_mut().zip(words) {
                // SAFETY: GATHER16 is true only under `packed_avx512` and `lanes_words_avx512`,
                // which run where the CPU has AVX-512F; every index is at most `last`, below each
                // buffer's length, after the clamp.
                word[k] = unsafe { gather16(words, &index[k]) };
            }
        }
        return Some(word);
    }
    for (word, words) in word.iter_mut().zip(words) {
        for k in 0..4 {
            for l in 0..N {
                word[k][l] = words[(index[k][l] as usize).min(last)];
            }
        }
    }
    Some(word)
}

/// `(words[index[l]], words[index[l] + 1])` for all 16 lanes as 16 64-bit loads, split into the
/// first and the second words.
///
/// # Safety
/// The CPU has AVX-512F and every `index[l] + 1` is below `words.len()` and at most `i32::MAX`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn row_pairs16(words: &[u32], index: &[u32; N]) -> ([u32; N], [u32; N]) {
    use std::arch::x86_64::{
        __m128i, _mm256_castsi128_si256, _mm256_inserti128_si256, _mm512_castsi256_si512, _mm512_inserti64x4,
        _mm512_loadu_si512, _mm512_permutex2var_epi32, _mm512_storeu_si512, _mm_castpd_si128, _mm_castsi128_pd,
        _mm_loadh_pd, _mm_loadl_epi64,
    };
    /// Dword k of the concatenated gathers (lane l's pair at 2l, 2l + 1): the first words, then
    /// the second words.
    const FIRST: [u32; N] = [0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30];
    const SECOND: [u32; N] = [1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31];
    for &i in index {
        debug_assert!((i as usize) + 1 < words.len() && i < i32::MAX as u32);
    }
    let (mut first, mut second) = ([0u32; N], [0u32; N]);
    // SAFETY: the tables, `first` and `second` are 16 32-bit words (64 bytes, unaligned loads and
    // stores); lane l's load reads the 8 bytes (unaligned) at words[index[l]], which are
    // words[index[l]] and words[index[l] + 1], in bounds by the contract.
    unsafe {
        // Scalar 64-bit loads built into vectors rather than `vpgatherdq`, which is microcoded
        // on AMD Zen (2.5 ns per 8-lane gather on this project's Zen 5 machine, 1.8 ns for the
        // loads; their µops also overlap the kernel's arithmetic where a gather's do not).
        let base = words.as_ptr();
        let pair = |l: usize| -> __m128i {
            let first = _mm_loadl_epi64(base.add(index[l] as usize).cast());
            _mm_castpd_si128(_mm_loadh_pd(_mm_castsi128_pd(first), base.add(index[l + 1] as usize).cast()))
        };
        let quad = |l: usize| _mm256_inserti128_si256::<1>(_mm256_castsi128_si256(pair(l)), pair(l + 2));
        let low = _mm512_inserti64x4::<1>(_mm512_castsi256_si512(quad(0)), quad(4));
        let high = _mm512_inserti64x4::<1>(_mm512_castsi256_si512(quad(8)), quad(12));
        let (first_of, second_of) =
            (_mm512_loadu_si512(FIRST.as_ptr().cast()), _mm512_loadu_si512(SECOND.as_ptr().cast()));
        _mm512_storeu_si512(first.as_mut_ptr().cast(), _mm512_permutex2var_epi32(low, first_of, high));
        _mm512_storeu_si512(second.as_mut_ptr().cast(), _mm512_permutex2var_epi32(low, second_of, high));
    }
    (first, second)
}

/// The lanes of `lanes` whose `i1` is not `i0 + 1` (wrapping), as one masked compare (the lane
/// loop had built the mask with a horizontal reduction of nine instructions).
///
/// # Safety
/// The CPU has AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn apart16(i0: &[i32; N], i1: &[i32; N], lanes: u16) -> u16 {
    use std::arch::x86_64::{_mm512_add_epi32, _mm512_loadu_si512, _mm512_mask_cmpneq_epi32_mask, _mm512_set1_epi32};
    // SAFETY: `i0` and `i1` are 16 32-bit words (64 bytes, unaligned loads).
    unsafe {
        let next = _mm512_add_epi32(_mm512_loadu_si512(i0.as_ptr().cast()), _mm512_set1_epi32(1));
        _mm512_mask_cmpneq_epi32_mask(lanes, _mm512_loadu_si512(i1.as_ptr().cast()), next)
    }
}

/// `min(index[l], bound)` for all 16 lanes in one register (the lane loop had stayed scalar, a
/// compare and a conditional move per lane before each row-pair load: 4 % of S4's packed-kernel
/// samples).
///
/// # Safety
/// The CPU has AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn min16(index: &[u32; N], bound: u32) -> [u32; N] {
    use std::arch::x86_64::{_mm512_loadu_si512, _mm512_min_epu32, _mm512_set1_epi32, _mm512_storeu_si512};
    let mut out = [0u32; N];
    // SAFETY: `index` and `out` are 16 32-bit words (64 bytes, unaligned load and store).
    unsafe {
        let clamped = _mm512_min_epu32(_mm512_loadu_si512(index.as_ptr().cast()), _mm512_set1_epi32(bound as i32));
        _mm512_storeu_si512(out.as_mut_ptr().cast(), clamped);
    }
    out
}

/// `words[index[l]]` for all 16 lanes as one AVX-512 gather of 32-bit words.
///
/// # Safety
/// The CPU has AVX-512F and every `index[l]` is below `words.len()` and at most `i32::MAX`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn gather16(words: &[u32], index: &[u32; N]) -> [u32; N] {
    use std::arch::x86_64::{_mm512_i32gather_epi32, _mm512_loadu_si512, _mm512_storeu_si512};
    for &i in index {
        debug_assert!((i as usize) < words.len() && i <= i32::MAX as u32);
    }
    let mut out = [0u32; N];
    // SAFETY: `index` and `out` are 16 32-bit words (64 bytes, unaligned load and store); the
    // gather reads the 4-byte words `words[index[l]]` (scale 4), each in bounds by the contract
    // (indices at most i32::MAX, so their sign-extension is the index itself).
    unsafe {
        let offsets = _mm512_loadu_si512(index.as_ptr().cast());
        let gathered = _mm512_i32gather_epi32::<4>(offsets, words.as_ptr().cast());
        _mm512_storeu_si512(out.as_mut_ptr().cast(), gathered);
    }
    out
}

/// Random (s, t, r) for a stamp's lanes, each on a plane over the stamp: an origin in [−3, 3)
/// and steps of up to `scale` per pixel (magnified to minified); for the sampler's tests.
#[cfg(test)]
pub(crate) fn random_stamp_coords(rng: &mut impl rand::Rng, scale: f32) -> [Lanes; 3] {
    let mut coords = [[0.0f32; N]; 3];
    for row in &mut coords {
        let (origin, dx, dy) = (rng.gen_range(-3.0..3.0), rng.gen_range(-1.0f32..1.0), rng.gen_range(-1.0f32..1.0));
        for (l, c) in row.iter_mut().enumerate() {
            let (x, y) = (crate::backend::LANE_X[l], crate::backend::LANE_Y[l]);
            *c = origin + scale * (dx * x + dy * y);
        }
    }
    coords
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::LodSource;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A mipmapped unorm8 texture of random texels: 2D or cube, `w × h`.
    fn random_texture(rng: &mut ChaCha8Rng, cube: bool, w: u32, h: u32) -> Texture {
        let target = if cube { TextureTarget::Cube } else { TextureTarget::D2 };
        let mut texture = Texture::new(target, TextureFormat::Rgba8, w, h, 1).unwrap();
        for face in 0..if cube { 6 } else { 1 } {
            let texels: Vec<[f32; 4]> = (0..w * h).map(|_| [rng.gen(), rng.gen(), rng.gen(), rng.gen()]).collect();
            texture.upload_face(face, 0, &texels).unwrap();
        }
        texture.generate_mipmaps(false);
        texture
    }

    /// [`lanes_words`] of `K` buffers in every compiled variant this CPU runs.
    fn lanes_words_variants<const K: usize>(
        table: &PackedTexels,
        words: [&[u32]; K],
        sampler: &SamplerState,
        lookups: &PackedLanes,
        lanes: u16,
        setup: &LevelSetup,
    ) -> Vec<([[u32; N]; K], u64)> {
        let mut out = vec![lanes_words::<K, false>(table, words, sampler, lookups, lanes, setup)];
        #[cfg(target_arch = "x86_64")]
        {
            let best = detect_isa();
            if best != KernelIsa::Portable {
                // SAFETY: the CPU has AVX2, FMA and the bit-manipulation sets (`detect_isa`).
                out.push(unsafe { lanes_words_avx2(table, words, sampler, lookups, lanes, setup) });
            }
            if best == KernelIsa::Avx512 {
                // SAFETY: the CPU has AVX-512 F, BW and VL with them (`detect_isa`).
                out.push(unsafe { lanes_words_avx512(table, words, sampler, lookups, lanes, setup) });
            }
        }
        out
    }

    #[test]
    // Lane loops index several per-lane arrays at once.
    #[allow(clippy::needless_range_loop)]
    fn pair_lookups_give_each_textures_words_and_counts() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let pick = |rng: &mut ChaCha8Rng, n: usize| rng.gen_range(0..n);
        for round in 0..200 {
            let cube = rng.gen_bool(0.3);
            let (w, h) =
                if cube { (16, 16) } else { ([4u32, 32, 64][pick(&mut rng, 3)], [8u32, 64][pick(&mut rng, 2)]) };
            let textures = [random_texture(&mut rng, cube, w, h), random_texture(&mut rng, cube, w, h)];
            assert!(same_packed_layout(&textures[0], &textures[1]));
            let sampler = SamplerState {
                min_filter: [
                    MinFilter::LinearMipmapLinear,
                    MinFilter::NearestMipmapLinear,
                    MinFilter::LinearMipmapNearest,
                    MinFilter::Linear,
                ][pick(&mut rng, 4)],
                mag_filter: [MagFilter::Linear, MagFilter::Nearest][pick(&mut rng, 2)],
                wrap_s: [WrapMode::Repeat, WrapMode::ClampToEdge][pick(&mut rng, 2)],
                wrap_t: [WrapMode::Repeat, WrapMode::ClampToEdge][pick(&mut rng, 2)],
                ..Default::default()
            };
            for _ in 0..8 {
                // (s, t, r) on a random plane over the stamp, from magnified to minified.
                let scale = [0.01f32, 0.1, 1.0, 4.0][pick(&mut rng, 4)];
                let coords = random_stamp_coords(&mut rng, scale);
                let lanes: u16 = if rng.gen_bool(0.5) { u16::MAX } else { rng.gen::<u16>().max(1) };
                let bias = [0.0f32, 0.7, -1.5][pick(&mut rng, 3)];
                let request = SampleRequest { coords: &coords, lanes, lod: LodSource::Implicit, unit_lod_bias: bias };
                let setup = LevelSetup::of(&textures[0], &sampler, &request);
                let Some(stamp) = stamp_lanes(&textures[0], &sampler, &request, &setup) else {
                    panic!("round {round}: finite coordinates take the packed kernel");
                };
                let single: Vec<_> = textures
                    .iter()
                    .map(|t| {
                        let mut fetches = 0;
                        let words = sample_lanes_words(t, &sampler, &stamp, lanes, &setup, &mut fetches);
                        // The existing implicit lookup, set-up included.
                        let mut implicit_fetches = 0;
                        let implicit = sample_implicit_words(t, &sampler, &request, &setup, &mut implicit_fetches);
                        assert_eq!(implicit, Some(words), "round {round}");
                        assert_eq!(implicit_fetches, fetches, "round {round}");
                        (words, fetches)
                    })
                    .collect();
                let words = [&textures[0].packed().words[..], &textures[1].packed().words[..]];
                let table = textures[0].packed();
                for (variant, (pair, count)) in
                    lanes_words_variants(table, words, &sampler, &stamp.0, lanes, &setup).into_iter().enumerate()
                {
                    for k in 0..2 {
                        assert_eq!(pair[k], single[k].0, "round {round} variant {variant} texture {k}");
                        assert_eq!(count, single[k].1, "round {round} variant {variant} texture {k}");
                    }
                }
                assert_eq!(
                    sample_lanes_words_pair([&textures[0], &textures[1]], &sampler, &stamp, lanes, &setup),
                    ([single[0].0, single[1].0], single[0].1)
                );
            }
        }
    }

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn apart_lanes_are_the_active_lanes_whose_columns_are_not_adjacent() {
        if !std::arch::is_x86_feature_detected!("avx512f") {
            return;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..1000 {
            let i0: [i32; N] = std::array::from_fn(|_| [0, 5, i32::MAX, -1][rng.gen_range(0..4)]);
            let i1: [i32; N] = std::array::from_fn(|l| i0[l].wrapping_add(rng.gen_range(-1..3)));
            let lanes: u16 = rng.gen();
            let expected = (0..N)
                .filter(|&l| lanes & (1 << l) != 0 && i1[l] != i0[l].wrapping_add(1))
                .fold(0u16, |m, l| m | 1 << l);
            // SAFETY: the CPU has AVX-512F.
            assert_eq!(unsafe { apart16(&i0, &i1, lanes) }, expected);
        }
    }

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn row_pairs_are_the_words_at_each_index_and_the_next() {
        if !std::arch::is_x86_feature_detected!("avx512f") {
            return;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let words: Vec<u32> = (0..1000).map(|_| rng.gen()).collect();
        for _ in 0..1000 {
            let index: [u32; N] = std::array::from_fn(|_| rng.gen_range(0..words.len() as u32 - 1));
            // SAFETY: the CPU has AVX-512F; every index + 1 is below words.len().
            let (first, second) = unsafe { row_pairs16(&words, &index) };
            for l in 0..N {
                assert_eq!(first[l], words[index[l] as usize]);
                assert_eq!(second[l], words[index[l] as usize + 1]);
            }
        }
    }

    #[test]
    fn layouts_differ_with_size_or_target() {
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let a = random_texture(&mut rng, false, 16, 16);
        assert!(same_packed_layout(&a, &random_texture(&mut rng, false, 16, 16)));
        assert!(!same_packed_layout(&a, &random_texture(&mut rng, false, 16, 8)));
        assert!(!same_packed_layout(&a, &random_texture(&mut rng, true, 16, 16)));
    }

    /// Every (face, level) entry of 2D and cube textures of many sizes: `packed_levels` of lanes
    /// on mixed levels gives the table's fields, and `next_levels` of a level's fields the next
    /// level's.
    #[test]
    fn level_fields_follow_the_packed_table() {
        let sizes = [(1, 1), (2, 1), (1, 7), (5, 3), (64, 64), (512, 512), (300, 17), (16384, 2), (256, 256)];
        for (target, (w, h)) in sizes.iter().flat_map(|&s| [(TextureTarget::D2, s), (TextureTarget::Cube, s)]) {
            if target == TextureTarget::Cube && w != h {
                continue;
            }
            let texture = Texture::new(target, TextureFormat::Rgba8, w, h, 1).expect("valid size");
            let packed = texture.packed();
            let per_face = packed.levels_per_face as u32;
            let entries = packed.levels.len() as u32;
            let field = |e: u32| {
                let level = packed.levels[e as usize];
                (level.offset as i32, level.width as i32, level.height as i32)
            };
            // 16 lanes on different entries (lane 0 and lane l), so the table is not read once.
            for e in 0..entries {
                let entry: [u32; N] = std::array::from_fn(|l| if l % 2 == 0 { e } else { (e + l as u32) % entries });
                let level: [u32; N] = std::array::from_fn(|l| entry[l] % per_face);
                let face: [u32; N] = std::array::from_fn(|l| entry[l] / per_face);
                let check = |fields: LevelFields, what: &str| {
                    for l in 0..N {
                        let got = (fields.0[l], fields.1[l], fields.2[l]);
                        assert_eq!(got, field(entry[l]), "{what} {target:?} {w}x{h} entry {} lane {l}", entry[l]);
                    }
                };
                check(packed_levels::<false>(packed, &entry, &level, &face), "packed_levels");
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx512f") {
                    check(packed_levels::<true>(packed, &entry, &level, &face), "packed_levels (AVX-512 permute)");
                }
                let next = next_levels(&packed_levels::<false>(packed, &entry, &level, &face));
                for l in 0..N {
                    if entry[l] % per_face + 1 < per_face {
                        let got = (next.0[l], next.1[l], next.2[l]);
                        assert_eq!(got, field(entry[l] + 1), "next_levels {target:?} {w}x{h} entry {}", entry[l]);
                    }
                }
            }
        }
    }

    #[test]
    fn unorm8_formula_is_the_quotient() {
        for k in 0..=255u32 {
            assert_eq!(unorm8_to_f32(k).to_bits(), (k as f32 / 255.0).to_bits(), "{k}");
        }
    }
}
