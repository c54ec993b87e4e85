//! Texture sampling (3.8.7–3.8.9, 3.8.14): wrap modes, LOD from quad derivatives, mipmap level
//! selection, nearest and linear filtering, cube face selection and depth comparison (2×2
//! percentage-closer filtering with LINEAR), over whole 4×4 stamps.

use crate::fragment::{Lanes, STAMP_LANES};
use crate::sampler_fixed;
use crate::state::CompareFunction;
use crate::texture::{Level, Texture, TextureFormat, TextureTarget};

/// GL_MAX_TEXTURE_LOD_BIAS.
pub const MAX_TEXTURE_LOD_BIAS: f32 = 16.0;

macro_rules! sampler_enum {
    ($($item:item)*) => {
        $(
            #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
            #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
            #[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
            $item
        )*
    };
}

sampler_enum! {
    /// TEXTURE_WRAP_S/T/R (3.8.7).
    #[derive(Default)]
    pub enum WrapMode {
        /// Only the fractional part of the coordinate counts.
        #[default]
        Repeat,
        /// Repeats mirrored every other time (ARB_texture_mirrored_repeat).
        MirroredRepeat,
        /// Clamps the coordinate to [0, 1]; LINEAR then blends in the border colour at the edge.
        Clamp,
        /// Clamps to [1/2N, 1 − 1/2N]: never reads the border.
        ClampToEdge,
        /// Clamps to [−1/2N, 1 + 1/2N]: reads the border colour beyond the edge.
        ClampToBorder,
    }

    /// TEXTURE_MAG_FILTER.
    #[derive(Default)]
    pub enum MagFilter {
        /// The nearest texel.
        Nearest,
        /// Bilinear (trilinear for 3D) weighting of the nearest texels.
        #[default]
        Linear,
    }

    /// TEXTURE_MIN_FILTER.
    #[derive(Default)]
    pub enum MinFilter {
        /// NEAREST on the base level.
        Nearest,
        /// LINEAR on the base level.
        Linear,
        /// NEAREST on the nearest mipmap level.
        NearestMipmapNearest,
        /// LINEAR on the nearest mipmap level.
        LinearMipmapNearest,
        /// NEAREST on the two nearest levels, blended.
        #[default]
        NearestMipmapLinear,
        /// LINEAR on the two nearest levels, blended (trilinear).
        LinearMipmapLinear,
    }

    /// DEPTH_TEXTURE_MODE (ARB_depth_texture): how a depth (or comparison) result becomes a colour.
    #[derive(Default)]
    pub enum DepthTextureMode {
        /// (D, D, D, 1).
        #[default]
        Luminance,
        /// (D, D, D, D).
        Intensity,
        /// (0, 0, 0, D).
        Alpha,
    }
}

impl MinFilter {
    /// True when the filter reads mipmap levels other than the base.
    pub fn uses_mipmaps(self) -> bool {
        !matches!(self, MinFilter::Nearest | MinFilter::Linear)
    }
}

sampler_enum! {
    /// How LINEAR filters and mipmap blends weigh unorm8 texels (GL leaves the precision to the
    /// implementation).
    #[derive(Default)]
    pub enum FilterPrecision {
        /// 8 bits of sub-texel and mipmap weight, texel bytes mixed as integers
        /// (a + ⌊(w·(b − a) + 128)/256⌋, w in 256ths), as Mesa llvmpipe (the reference) and hardware
        /// filter. Applies to unorm8 colour textures under REPEAT or CLAMP_TO_EDGE without
        /// anisotropy or seamless cube filtering; the others filter in f32.
        #[default]
        Unorm8,
        /// Weights and sums in f32 for every texture (the exact weighted average).
        Float,
    }
}

/// Sampler state of one texture (3.8.4, 3.8.14, EXT_texture_lod_bias, EXT_texture_filter_anisotropic).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SamplerState {
    /// Wrap mode of s.
    pub wrap_s: WrapMode,
    /// Wrap mode of t.
    pub wrap_t: WrapMode,
    /// Wrap mode of r.
    pub wrap_r: WrapMode,
    /// Minification filter.
    pub min_filter: MinFilter,
    /// Magnification filter.
    pub mag_filter: MagFilter,
    /// TEXTURE_MIN_LOD.
    pub min_lod: f32,
    /// TEXTURE_MAX_LOD.
    pub max_lod: f32,
    /// TEXTURE_LOD_BIAS of the texture object.
    pub lod_bias: f32,
    /// TEXTURE_BASE_LEVEL.
    pub base_level: u32,
    /// TEXTURE_MAX_LEVEL.
    pub max_level: u32,
    /// TEXTURE_BORDER_COLOR.
    pub border_color: [f32; 4],
    /// TEXTURE_COMPARE_MODE = COMPARE_R_TO_TEXTURE with this TEXTURE_COMPARE_FUNC, or none.
    pub compare: Option<CompareFunction>,
    /// DEPTH_TEXTURE_MODE.
    pub depth_mode: DepthTextureMode,
    /// TEXTURE_MAX_ANISOTROPY_EXT, 1 to 16 (1: isotropic).
    pub max_anisotropy: f32,
    /// ARB_seamless_cube_map: LINEAR filtering of cube maps reads across face edges.
    pub seamless_cube: bool,
    /// The arithmetic of LINEAR filtering and mipmap blending for unorm8 textures.
    pub filter_precision: FilterPrecision,
}

impl Default for SamplerState {
    fn default() -> Self {
        SamplerState {
            wrap_s: WrapMode::Repeat,
            wrap_t: WrapMode::Repeat,
            wrap_r: WrapMode::Repeat,
            min_filter: MinFilter::NearestMipmapLinear,
            mag_filter: MagFilter::Linear,
            min_lod: -1000.0,
            max_lod: 1000.0,
            lod_bias: 0.0,
            base_level: 0,
            max_level: 1000,
            border_color: [0.0; 4],
            compare: None,
            depth_mode: DepthTextureMode::Luminance,
            max_anisotropy: 1.0,
            seamless_cube: false,
            filter_precision: FilterPrecision::Unorm8,
        }
    }
}

/// Where the level of detail comes from.
#[derive(Clone, Copy, Debug)]
pub enum LodSource<'a> {
    /// From the differences of the coordinates across each 2×2 quad (fixed function, `texture2D`).
    Implicit,
    /// A given λbase per lane (`texture2DLod`); the texture and unit biases still apply
    /// (2.15.4: the explicit value replaces λbase of eq. 3.18).
    Explicit(&'a Lanes),
    /// Given derivatives of (s, t, r) in x and y per lane (`texture2DGrad`).
    Gradients {
        /// ∂(s, t, r)/∂x.
        ddx: &'a [Lanes; 3],
        /// ∂(s, t, r)/∂y.
        ddy: &'a [Lanes; 3],
    },
}

/// One texture lookup over a stamp.
#[derive(Clone, Copy, Debug)]
pub struct SampleRequest<'a> {
    /// Coordinates (s, t, r), already divided by q; for cube maps the direction; for depth
    /// comparison on 2D textures r is the reference.
    pub coords: &'a [Lanes; 3],
    /// Lanes that need a result; others may hold anything but still feed quad derivatives.
    pub lanes: u16,
    /// How λ is found.
    pub lod: LodSource<'a>,
    /// Added to λ with the texture's bias (the texture unit's TEXTURE_LOD_BIAS), clamped together
    /// to ±[`MAX_TEXTURE_LOD_BIAS`].
    pub unit_lod_bias: f32,
}

/// Whether the texture is complete for this sampler (3.8.10); an incomplete texture disables its
/// texture unit.
pub fn is_complete(texture: &Texture, sampler: &SamplerState) -> bool {
    let levels = texture.levels();
    if sampler.base_level >= levels || sampler.base_level > sampler.max_level {
        return false;
    }
    // The base level must be defined, and with a mipmap filter every level up to q.
    let q = if sampler.min_filter.uses_mipmaps() { sampler.max_level.min(levels - 1) } else { sampler.base_level };
    if !(sampler.base_level..=q).all(|l| texture.is_level_defined(l)) {
        return false;
    }
    if sampler.compare.is_some() && !texture.format().is_depth() {
        // Comparison on a colour texture: GL leaves the result undefined; softgpu treats the
        // texture as incomplete so the unit is disabled.
        return false;
    }
    texture.format() != TextureFormat::Index16
        || (sampler.min_filter == MinFilter::Nearest && sampler.mag_filter == MagFilter::Nearest)
}

/// The face (0..6: +X −X +Y −Y +Z −Z) and face coordinates (s, t) in [0, 1] of a cube direction
/// (Table 3.19). Ties between axes go to Z, then Y, then X (the order Mesa uses).
#[inline]
pub fn cube_face(r: [f32; 3]) -> (usize, f32, f32) {
    let [rx, ry, rz] = r;
    let (ax, ay, az) = (rx.abs(), ry.abs(), rz.abs());
    let (face, sc, tc, ma) = if az >= ax && az >= ay {
        if rz >= 0.0 {
            (4, rx, -ry, az)
        } else {
            (5, -rx, -ry, az)
        }
    } else if ay >= ax {
        if ry >= 0.0 {
            (2, rx, rz, ay)
        } else {
            (3, rx, -rz, ay)
        }
    } else if rx >= 0.0 {
        (0, -rz, -ry, ax)
    } else {
        (1, rz, -ry, ax)
    };
    if ma == 0.0 {
        return (face, 0.5, 0.5);
    }
    (face, 0.5 * (sc / ma + 1.0), 0.5 * (tc / ma + 1.0))
}

/// The sc, tc and ma of cube face `face` as linear forms of the direction (Table 3.19).
#[inline(always)]
pub(crate) fn cube_face_axes(face: usize) -> ([f32; 3], [f32; 3], [f32; 3]) {
    match face {
        0 => ([0.0, 0.0, -1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]),
        1 => ([0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0]),
        2 => ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        3 => ([1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, -1.0, 0.0]),
        4 => ([1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]),
        _ => ([-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]),
    }
}

/// Texel coordinates and weights along one axis.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Taps {
    /// First texel index (may be outside [0, size) only where the border colour is read).
    i0: i32,
    /// Second texel index (LINEAR).
    i1: i32,
    /// Weight of i1 (LINEAR); 0 for NEAREST.
    alpha: f32,
}

/// ⌊x⌋ for the coordinate range of texturing (|x| < 2^31, NaN → 0), without a libm call: the
/// baseline x86-64 target has no `roundss`, so `f32::floor` is a function call.
#[inline(always)]
pub(crate) fn floor_fast(x: f32) -> f32 {
    if x.is_nan() {
        return 0.0;
    }
    if x.abs() >= 2_147_483_520.0 {
        return x.floor();
    }
    let t = x as i32 as f32;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

#[inline(always)]
fn mirror(f: f32) -> f32 {
    let fl = floor_fast(f);
    let frac = f - fl;
    if (fl as i64).rem_euclid(2) == 0 {
        frac
    } else {
        1.0 - frac
    }
}

/// Applies a wrap mode to coordinate `s` for a level of `size` texels (3.8.7, 3.8.8).
#[inline(always)]
fn taps(mode: WrapMode, s: f32, size: u32, linear: bool) -> Taps {
    let n = size as f32;
    let s = if s.is_finite() { s } else { 0.0 };
    let u = match mode {
        WrapMode::Repeat => (s - floor_fast(s)) * n,
        WrapMode::MirroredRepeat => mirror(s) * n,
        WrapMode::Clamp => s.clamp(0.0, 1.0) * n,
        WrapMode::ClampToEdge => s.clamp(0.0, 1.0) * n,
        WrapMode::ClampToBorder => s.clamp(-0.5 / n, 1.0 + 0.5 / n) * n,
    };
    let size = size as i32;
    let power_of_two = size & (size - 1) == 0;
    let wrap_index = |i: i32| match mode {
        // For power-of-two sizes the two's-complement mask is the Euclidean remainder.
        WrapMode::Repeat if power_of_two => i & (size - 1),
        WrapMode::Repeat => i.rem_euclid(size),
        WrapMode::MirroredRepeat | WrapMode::ClampToEdge => i.clamp(0, size - 1),
        WrapMode::Clamp | WrapMode::ClampToBorder => i,
    };
    if linear {
        let uu = match mode {
            // Clamping the texel centre keeps both taps inside the image.
            WrapMode::ClampToEdge | WrapMode::MirroredRepeat => u.clamp(0.5, n - 0.5),
            _ => u,
        } - 0.5;
        let i0 = floor_fast(uu);
        let alpha = uu - i0;
        let i0 = i0 as i32;
        Taps { i0: wrap_index(i0), i1: wrap_index(i0 + 1), alpha }
    } else {
        let i = (floor_fast(u) as i32).min(match mode {
            // s = 1 selects the last texel (i = size − 1 when u = size), except under
            // CLAMP_TO_BORDER, where u = size reads the border as GL 3.2+ and Mesa do (GL 2.1's
            // eq. 3.23 can be read either way).
            WrapMode::ClampToBorder => size,
            _ => size - 1,
        });
        let i = wrap_index(i);
        Taps { i0: i, i1: i, alpha: 0.0 }
    }
}

/// Reads texel (i, j, k) of a level, or the border colour outside it.
#[inline(always)]
fn fetch(level: &Level, i: i32, j: i32, k: i32, border: &[f32; 4]) -> [f32; 4] {
    if i < 0 || j < 0 || k < 0 || i >= level.width as i32 || j >= level.height as i32 || k >= level.depth as i32 {
        *border
    } else {
        level.texel(i as u32, j as u32, k as u32)
    }
}

/// What one lane's lookup computes before filtering.
#[derive(Clone, Copy)]
pub(crate) struct LaneLookup {
    pub(crate) face: usize,
    pub(crate) coords: [f32; 3],
    pub(crate) lambda: f32,
    /// Anisotropic probes (1: isotropic) and the major axis of the footprint in coordinates.
    pub(crate) probes: u32,
    axis: [f32; 3],
}

/// The mipmap levels one lane's λ selects (3.8.8–3.8.9): `first`, and with `blend` > 0 only where
/// `two`, `second` mixed in as (1 − blend)·first + blend·second; `linear` is the filter on them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LevelChoice {
    pub(crate) first: u32,
    pub(crate) second: u32,
    pub(crate) blend: f32,
    pub(crate) two: bool,
    pub(crate) linear: bool,
}

/// Magnification or minification and mipmap selection for λ (`c`: the switch point, `base` and
/// `q`: the first and last levels).
#[inline(always)]
pub(crate) fn select_levels(sampler: &SamplerState, lambda: f32, base: u32, q: u32, c: f32) -> LevelChoice {
    let one = |level: u32, linear: bool| LevelChoice { first: level, second: level, blend: 0.0, two: false, linear };
    if lambda <= c {
        return one(base, sampler.mag_filter == MagFilter::Linear);
    }
    let linear = matches!(
        sampler.min_filter,
        MinFilter::Linear | MinFilter::LinearMipmapNearest | MinFilter::LinearMipmapLinear
    );
    match sampler.min_filter {
        MinFilter::Nearest | MinFilter::Linear => one(base, linear),
        MinFilter::NearestMipmapNearest | MinFilter::LinearMipmapNearest => {
            // Eq. 3.27: d = base if λ ≤ ½, else ⌈base + λ + ½⌉ − 1, at most q.
            let level = if lambda <= 0.5 {
                base
            } else {
                let dl = (base as f32 + lambda + 0.5).ceil() - 1.0;
                (dl.min(q as f32) as u32).max(base)
            };
            one(level, linear)
        }
        MinFilter::NearestMipmapLinear | MinFilter::LinearMipmapLinear => {
            let bl = base as f32 + lambda;
            if bl >= q as f32 {
                one(q, linear)
            } else {
                // floor_fast is ⌊x⌋ (NaN → 0, where max and the difference give what floor does).
                let floor = floor_fast(bl);
                let d1 = floor.max(base as f32) as u32;
                let d2 = (d1 + 1).min(q);
                let f = bl - floor;
                LevelChoice { first: d1, second: d2, blend: f, two: true, linear }
            }
        }
    }
}

/// True when the result cannot depend on λ: no mipmaps, the same filter for magnification and
/// minification, no anisotropy. λ is then not computed at all.
pub(crate) fn lod_free(sampler: &SamplerState) -> bool {
    !sampler.min_filter.uses_mipmaps()
        && (sampler.min_filter == MinFilter::Linear) == (sampler.mag_filter == MagFilter::Linear)
        && sampler.max_anisotropy <= 1.0
}

/// The largest TEXTURE_MAX_ANISOTROPY_EXT (MAX_TEXTURE_MAX_ANISOTROPY_EXT).
pub const MAX_ANISOTROPY: f32 = 16.0;

/// Samples `texture` over a stamp; returns RGBA per lane and adds the texels read to `fetches`.
/// Inactive lanes return 0. The common configurations run through the stamp-wide kernels of
/// [`crate::sampler_stamp`], which give the same bits as [`sample_general`].
pub fn sample(texture: &Texture, sampler: &SamplerState, request: &SampleRequest<'_>, fetches: &mut u64) -> [Lanes; 4] {
    sample_with(texture, sampler, request, fetches, true)
}

/// [`sample`] of `request.lanes` and of the `helpers` lanes (helper invocations, whose texels only
/// feed later quad derivatives) in one lookup where the stamp kernel takes the union, adding to
/// `fetches` the texel reads of `request.lanes` only. Each lane gets the bits [`sample`] gives it
/// when the two sets are sampled on their own (a lane's result does not depend on which other lanes
/// are active).
pub fn sample_with_helpers(
    texture: &Texture,
    sampler: &SamplerState,
    request: &SampleRequest<'_>,
    helpers: u16,
    fetches: &mut u64,
) -> [Lanes; 4] {
    let helpers = helpers & !request.lanes;
    if helpers == 0 {
        return sample(texture, sampler, request, fetches);
    }
    if is_complete(texture, sampler) && !texture.format().is_depth() && matches!(request.lod, LodSource::Implicit) {
        // As `sample_with` up to the stamp kernel, over both sets.
        let all = SampleRequest { lanes: request.lanes | helpers, ..*request };
        let setup = LevelSetup::of(texture, sampler, &all);
        if let Some(out) =
            crate::sampler_stamp::sample_implicit_counted(texture, sampler, &all, &setup, request.lanes, fetches)
        {
            return out;
        }
    }
    let mut out = sample(texture, sampler, request, fetches);
    let helper = sample(texture, sampler, &SampleRequest { lanes: helpers, ..*request }, &mut 0);
    for (o, h) in out.iter_mut().zip(&helper) {
        for lane in 0..STAMP_LANES {
            if helpers & (1 << lane) != 0 {
                o[lane] = h[lane];
            }
        }
    }
    out
}

/// [`sample`] through the general per-lane path only (the reference the stamp kernels are tested
/// against).
pub fn sample_general(
    texture: &Texture,
    sampler: &SamplerState,
    request: &SampleRequest<'_>,
    fetches: &mut u64,
) -> [Lanes; 4] {
    sample_with(texture, sampler, request, fetches, false)
}

/// What a lookup derives from the sampler and the base level before any lane: the levels in use
/// (`base` ..= `top`), the base level's size, the clamped bias, the magnification switch point c
/// (3.8.9) and whether λ can change the result.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LevelSetup {
    pub(crate) base: u32,
    pub(crate) top: u32,
    pub(crate) dims: [f32; 3],
    pub(crate) bias: f32,
    pub(crate) c: f32,
    pub(crate) lod: bool,
}

impl LevelSetup {
    /// The set-up of `request` on a complete `texture`.
    #[inline(always)]
    pub(crate) fn of(texture: &Texture, sampler: &SamplerState, request: &SampleRequest<'_>) -> Self {
        let base = sampler.base_level.min(texture.levels() - 1);
        let top = sampler.max_level.min(texture.levels() - 1).max(base);
        let base_level = texture.level(0, base);
        let dims = [base_level.width as f32, base_level.height as f32, base_level.depth as f32];
        let bias = (sampler.lod_bias + request.unit_lod_bias).clamp(-MAX_TEXTURE_LOD_BIAS, MAX_TEXTURE_LOD_BIAS);
        // The magnification/minification switch point (3.8.9).
        let c = if sampler.mag_filter == MagFilter::Linear
            && matches!(sampler.min_filter, MinFilter::NearestMipmapNearest | MinFilter::NearestMipmapLinear)
        {
            0.5
        } else {
            0.0
        };
        LevelSetup { base, top, dims, bias, c, lod: !lod_free(sampler) }
    }
}

/// [`sample`] of a unorm8 colour texture that filters in fixed point (the caller has checked
/// `sampler_fixed::applies` for the draw), with implicit LOD, as packed RGBA8 words: byte k of a
/// channel is the channel [`sample`] gives as k / 255 (inactive lanes 0). None where [`sample`]'s
/// stamp kernel does not cover the request (then `fetches` is unchanged and [`sample`] gives the
/// texels).
#[inline(always)]
pub(crate) fn sample_words(
    texture: &Texture,
    sampler: &SamplerState,
    request: &SampleRequest<'_>,
    fetches: &mut u64,
) -> Option<[u32; STAMP_LANES]> {
    // As `sample_with` up to the stamp kernel.
    if !is_complete(texture, sampler) || texture.format().is_depth() || !matches!(request.lod, LodSource::Implicit) {
        return None;
    }
    let setup = LevelSetup::of(texture, sampler, request);
    crate::sampler_stamp::sample_implicit_words(texture, sampler, request, &setup, fetches)
}

fn sample_with(
    texture: &Texture,
    sampler: &SamplerState,
    request: &SampleRequest<'_>,
    fetches: &mut u64,
    stamp_kernels: bool,
) -> [Lanes; 4] {
    let mut out = [[0.0f32; STAMP_LANES]; 4];
    if !is_complete(texture, sampler) {
        // The unit is disabled; callers check completeness, but be safe.
        out[3] = [1.0; STAMP_LANES];
        return out;
    }
    if stamp_kernels {
        if let Some(out) = crate::sampler_depth::sample_covered(texture, sampler, request, fetches) {
            return out;
        }
    }
    let target = texture.target();
    let setup = LevelSetup::of(texture, sampler, request);
    let LevelSetup { base, top, dims: [w, h, d], bias, c, .. } = setup;
    let coords = request.coords;
    if stamp_kernels && matches!(request.lod, LodSource::Implicit) {
        // Unorm8 colour with implicit LOD: set-up and filtering in one stamp-wide kernel.
        if let Some(out) = crate::sampler_stamp::sample_implicit(texture, sampler, request, &setup, fetches) {
            return out;
        }
    }

    // Per-lane face and face coordinates.
    let mut lookups: [LaneLookup; STAMP_LANES] = std::array::from_fn(|lane| {
        let c = [coords[0][lane], coords[1][lane], coords[2][lane]];
        if target == TextureTarget::Cube {
            let (face, s, t) = cube_face(c);
            LaneLookup { face, coords: [s, t, 0.0], lambda: 0.0, probes: 1, axis: [0.0; 3] }
        } else {
            LaneLookup { face: 0, coords: c, lambda: 0.0, probes: 1, axis: [0.0; 3] }
        }
    });

    // λ per quad from the quad's first pixel's differences (per pixel for cube maps), as llvmpipe
    // does by default, or as given.
    let dims = [w, h, d];
    let used_axes = match target {
        TextureTarget::D1 => 1,
        TextureTarget::D2 | TextureTarget::Cube => 2,
        TextureTarget::D3 => 3,
    };
    // Without λ, lanes keep λ = 0: the base level with the (single) filter, as λ would give.
    let quads = if lod_free(sampler) { 0 } else { 4 };
    for quad in 0..quads {
        let b = quad * 4;
        let lambda = match request.lod {
            LodSource::Explicit(l) => [l[b] + bias, l[b + 1] + bias, l[b + 2] + bias, l[b + 3] + bias],
            LodSource::Implicit | LodSource::Gradients { .. } => {
                let mut rho = [0.0f32; 4];
                let max_aniso = sampler.max_anisotropy.clamp(1.0, MAX_ANISOTROPY);
                // Implicit LOD is one value per quad, except for cube maps: there each pixel takes
                // its own face and differences (a quad may straddle faces), as llvmpipe does.
                // Gradients give one value per lane.
                let per_quad = matches!(request.lod, LodSource::Implicit) && target != TextureTarget::Cube;
                let lanes = if per_quad { 1 } else { 4 };
                for (k, r) in rho.iter_mut().enumerate().take(lanes) {
                    let (mut x2, mut y2) = (0.0f32, 0.0f32);
                    let mut ddx_c = [0.0f32; 3];
                    let mut ddy_c = [0.0f32; 3];
                    for axis in 0..used_axes {
                        let (dx, dy) = match request.lod {
                            LodSource::Gradients { ddx, ddy } => (ddx[axis][b + k], ddy[axis][b + k]),
                            _ if target == TextureTarget::Cube => {
                                // The chain rule on this pixel's own face: the direction's
                                // differences along its row and column give
                                // d(sc/ma) = (dsc·ma − sc·dma)/ma², so a quad that straddles a
                                // face edge does not see the jump between faces.
                                let lane = b + k;
                                let (sc_axis, tc_axis, ma_axis) = cube_face_axes(lookups[lane].face);
                                let dir = |lane: usize| [coords[0][lane], coords[1][lane], coords[2][lane]];
                                let dot = |a: [f32; 3], v: [f32; 3]| a[0] * v[0] + a[1] * v[1] + a[2] * v[2];
                                let c_axis = if axis == 0 { sc_axis } else { tc_axis };
                                let here = dir(lane);
                                let (c, ma) = (dot(c_axis, here), dot(ma_axis, here));
                                let derivative = |from: usize, to: usize| {
                                    let (d0, d1) = (dir(from), dir(to));
                                    let delta = [d1[0] - d0[0], d1[1] - d0[1], d1[2] - d0[2]];
                                    0.5 * (dot(c_axis, delta) * ma - c * dot(ma_axis, delta)) / (ma * ma)
                                };
                                // Lanes b..b+4 are (0,0) (1,0) (0,1) (1,1): the row pair and the
                                // column pair of lane k.
                                let row = b + (k & 2);
                                let column = b + (k & 1);
                                if ma > 0.0 {
                                    (derivative(row, row + 1), derivative(column, column + 2))
                                } else {
                                    (0.0, 0.0)
                                }
                            }
                            _ => {
                                let c = |lane: usize| lookups[lane].coords[axis];
                                (c(b + 1) - c(b), c(b + 2) - c(b))
                            }
                        };
                        ddx_c[axis] = dx;
                        ddy_c[axis] = dy;
                        x2 += (dx * dims[axis]).powi(2);
                        y2 += (dy * dims[axis]).powi(2);
                    }
                    let (px, py) = (x2.sqrt(), y2.sqrt());
                    *r = px.max(py);
                    if max_aniso > 1.0 {
                        // EXT_texture_filter_anisotropic: N probes along the major axis at
                        // λ' = log2(Pmax / N).
                        let (pmax, pmin) = (px.max(py), px.min(py));
                        let n = if pmin > 0.0 { (pmax / pmin).ceil().min(max_aniso).max(1.0) } else { max_aniso };
                        let n = if n.is_finite() { n } else { 1.0 };
                        *r = pmax / n;
                        let axis = if px > py { ddx_c } else { ddy_c };
                        for lane in [b, b + 1, b + 2, b + 3] {
                            if per_quad || lane == b + k {
                                lookups[lane].probes = n as u32;
                                lookups[lane].axis = axis;
                            }
                        }
                    }
                }
                if per_quad {
                    [crate::log2::log2(rho[0]) + bias; 4]
                } else {
                    rho.map(|r| crate::log2::log2(r) + bias)
                }
            }
        };
        for k in 0..4 {
            let l = lambda[k];
            let l = if l.is_nan() { 0.0 } else { l };
            // max then min: no panic where TEXTURE_MIN_LOD > TEXTURE_MAX_LOD (the maximum wins).
            lookups[b + k].lambda = l.max(sampler.min_lod).min(sampler.max_lod);
        }
    }

    let q = top;
    if stamp_kernels {
        if let Some(out) = crate::sampler_stamp::sample_stamp(texture, sampler, &lookups, request, base, q, c, fetches)
        {
            return out;
        }
    }
    let fixed = sampler_fixed::applies(texture, sampler);
    for (lane, look) in lookups.iter().enumerate() {
        if request.lanes & (1 << lane) == 0 {
            continue;
        }
        let color = if look.probes > 1 {
            // TauAniso = 1/N Σ Tau(coords + axis·(i/(N+1) − ½)), i = 1..N.
            let n = look.probes;
            let mut sum = [0.0f32; 4];
            for i in 1..=n {
                let f = i as f32 / (n + 1) as f32 - 0.5;
                let mut probe = *look;
                for a in 0..3 {
                    probe.coords[a] += look.axis[a] * f;
                }
                let t = sample_lane(texture, sampler, &probe, base, q, c, fixed, coords, lane, fetches);
                for ch in 0..4 {
                    sum[ch] += t[ch];
                }
            }
            sum.map(|v| v / n as f32)
        } else {
            sample_lane(texture, sampler, look, base, q, c, fixed, coords, lane, fetches)
        };
        for ch in 0..4 {
            out[ch][lane] = color[ch];
        }
    }
    out
}

/// Magnification or minification with mipmap selection (3.8.8–3.8.9) for one lane's lookup.
#[allow(clippy::too_many_arguments)]
#[inline]
fn sample_lane(
    texture: &Texture,
    sampler: &SamplerState,
    look: &LaneLookup,
    base: u32,
    q: u32,
    c: f32,
    fixed: bool,
    coords: &[Lanes; 3],
    lane: usize,
    fetches: &mut u64,
) -> [f32; 4] {
    let choice = select_levels(sampler, look.lambda, base, q, c);
    let t1 = filter_level(texture, sampler, look, choice.first, choice.linear, fixed, coords, lane, fetches);
    if !choice.two {
        return t1;
    }
    let f = choice.blend;
    let t2 = filter_level(texture, sampler, look, choice.second, choice.linear, fixed, coords, lane, fetches);
    if fixed {
        let mixed =
            sampler_fixed::lerp_words(sampler_fixed::pack(t1), sampler_fixed::pack(t2), sampler_fixed::mip_weight(f));
        return sampler_fixed::unpack(mixed);
    }
    std::array::from_fn(|ch| (1.0 - f) * t1[ch] + f * t2[ch])
}

/// Filters one level for one lane: NEAREST or LINEAR (in fixed point where `fixed`), with depth
/// comparison and the depth mode.
#[allow(clippy::too_many_arguments)]
#[inline]
fn filter_level(
    texture: &Texture,
    sampler: &SamplerState,
    look: &LaneLookup,
    level_index: u32,
    linear: bool,
    fixed: bool,
    coords: &[Lanes; 3],
    lane: usize,
    fetches: &mut u64,
) -> [f32; 4] {
    let level = texture.level(look.face, level_index);
    let target = texture.target();
    // Non-seamless cube maps (GL 2.1) address each face with the sampler's wrap modes.
    let (wrap_s, wrap_t) = (sampler.wrap_s, sampler.wrap_t);
    let ts = taps(wrap_s, look.coords[0], level.width, linear);
    let tt = if matches!(target, TextureTarget::D1) {
        Taps { i0: 0, i1: 0, alpha: 0.0 }
    } else {
        taps(wrap_t, look.coords[1], level.height, linear)
    };
    let tr = if target == TextureTarget::D3 {
        taps(sampler.wrap_r, look.coords[2], level.depth, linear)
    } else {
        Taps { i0: 0, i1: 0, alpha: 0.0 }
    };
    let border = &sampler.border_color;
    // Depth comparison: each texel's depth against the reference, then the results filtered.
    let reference = coords[2][lane].clamp(0.0, 1.0);
    let texel_value = |t: [f32; 4]| -> [f32; 4] {
        if texture.format().is_depth() {
            let dval = match sampler.compare {
                Some(f) => {
                    if f.test(reference, t[0]) {
                        1.0
                    } else {
                        0.0
                    }
                }
                None => t[0],
            };
            match sampler.depth_mode {
                DepthTextureMode::Luminance => [dval, dval, dval, 1.0],
                DepthTextureMode::Intensity => [dval; 4],
                DepthTextureMode::Alpha => [0.0, 0.0, 0.0, dval],
            }
        } else {
            t
        }
    };
    let texel = |i: i32, j: i32, k: i32| -> [f32; 4] { texel_value(fetch(level, i, j, k, border)) };
    if target == TextureTarget::Cube && sampler.seamless_cube {
        return seamless_cube_filter(texture, level_index, look, linear, fetches, &texel_value);
    }
    if fixed && linear {
        // Unorm8 colour under REPEAT or CLAMP_TO_EDGE: every tap lies inside the level.
        let axis = |mode: WrapMode, s: f32, size: u32| {
            let s = if s.is_finite() { s } else { 0.0 };
            sampler_fixed::linear_taps(mode == WrapMode::Repeat, s, size as i32, floor_fast)
        };
        let (s0, s1, ws) = axis(wrap_s, look.coords[0], level.width);
        // The packed copy where there is one (the same bytes), else the texels converted.
        let words = texture.packed().level(look.face, level_index);
        let (w, h) = (level.width as usize, level.height as usize);
        let texel = |i: i32, j: i32, k: i32| match words {
            Some(words) => words[(k as usize * h + j as usize) * w + i as usize],
            None => sampler_fixed::pack(fetch(level, i, j, k, border)),
        };
        let row = |j: i32, k: i32| sampler_fixed::lerp_words(texel(s0, j, k), texel(s1, j, k), ws as u32);
        let word = if target == TextureTarget::D1 {
            *fetches += 2;
            row(0, 0)
        } else {
            let (t0, t1, wt) = axis(wrap_t, look.coords[1], level.height);
            let slice = |k: i32| sampler_fixed::lerp_words(row(t0, k), row(t1, k), wt as u32);
            if target == TextureTarget::D3 {
                *fetches += 8;
                let (r0, r1, wr) = axis(sampler.wrap_r, look.coords[2], level.depth);
                sampler_fixed::lerp_words(slice(r0), slice(r1), wr as u32)
            } else {
                *fetches += 4;
                slice(0)
            }
        };
        return sampler_fixed::unpack(word);
    }
    // Fast path: a colour 2D image whose wrap modes keep every tap inside it reads texels
    // directly (no border test, no depth handling). Same arithmetic as the general path.
    let in_range = |m: WrapMode| matches!(m, WrapMode::Repeat | WrapMode::MirroredRepeat | WrapMode::ClampToEdge);
    if matches!(target, TextureTarget::D2 | TextureTarget::Cube)
        && !level.is_render_target()
        && !texture.format().is_depth()
        && in_range(wrap_s)
        && in_range(wrap_t)
    {
        let w = level.width as usize;
        let at = |i: i32, j: i32| level.texels[j as usize * w + i as usize];
        if !linear {
            *fetches += 1;
            return at(ts.i0, tt.i0);
        }
        *fetches += 4;
        let (t00, t10, t01, t11) = (at(ts.i0, tt.i0), at(ts.i1, tt.i0), at(ts.i0, tt.i1), at(ts.i1, tt.i1));
        let (a, b) = (ts.alpha, tt.alpha);
        return std::array::from_fn(|c| {
            let bottom = (1.0 - a) * t00[c] + a * t10[c];
            let top = (1.0 - a) * t01[c] + a * t11[c];
            (1.0 - b) * bottom + b * top
        });
    }
    if !linear {
        *fetches += 1;
        return texel(ts.i0, tt.i0, tr.i0);
    }
    let lerp = |a: [f32; 4], b: [f32; 4], f: f32| -> [f32; 4] { std::array::from_fn(|c| (1.0 - f) * a[c] + f * b[c]) };
    let row = |j: i32, k: i32| lerp(texel(ts.i0, j, k), texel(ts.i1, j, k), ts.alpha);
    match target {
        TextureTarget::D1 => {
            *fetches += 2;
            row(0, 0)
        }
        TextureTarget::D2 | TextureTarget::Cube => {
            *fetches += 4;
            lerp(row(tt.i0, 0), row(tt.i1, 0), tt.alpha)
        }
        TextureTarget::D3 => {
            *fetches += 8;
            let slice = |k: i32| lerp(row(tt.i0, k), row(tt.i1, k), tt.alpha);
            lerp(slice(tr.i0), slice(tr.i1), tr.alpha)
        }
    }
}

/// The (unnormalized) direction through face coordinates (s, t) ∈ [0, 1] of cube face `face`
/// (+X −X +Y −Y +Z −Z; Table 3.19 inverted; faces above 5 are −Z).
pub fn cube_direction(face: usize, s: f32, t: f32) -> [f32; 3] {
    let (sc, tc) = (2.0 * s - 1.0, 2.0 * t - 1.0);
    match face {
        0 => [1.0, -tc, -sc],
        1 => [-1.0, -tc, sc],
        2 => [sc, 1.0, tc],
        3 => [sc, -1.0, -tc],
        4 => [sc, -tc, 1.0],
        _ => [-sc, -tc, -1.0],
    }
}

/// ARB_seamless_cube_map filtering of one level: NEAREST clamps to the face's edge; LINEAR takes
/// texels beyond a face edge from the neighbouring face (re-projecting the texel centre's
/// direction), and at a corner, where one of the four texels does not exist, uses the average of
/// the other three.
fn seamless_cube_filter(
    texture: &Texture,
    level_index: u32,
    look: &LaneLookup,
    linear: bool,
    fetches: &mut u64,
    value: &dyn Fn([f32; 4]) -> [f32; 4],
) -> [f32; 4] {
    let level = texture.level(look.face, level_index);
    let n = level.width as i32;
    let size = n as f32;
    let (s, t) = (look.coords[0].clamp(0.0, 1.0), look.coords[1].clamp(0.0, 1.0));
    if !linear {
        *fetches += 1;
        let i = ((s * size).floor() as i32).clamp(0, n - 1);
        let j = ((t * size).floor() as i32).clamp(0, n - 1);
        return value(level.texel(i as u32, j as u32, 0));
    }
    let (u, v) = (s * size - 0.5, t * size - 0.5);
    let (i0, j0) = (u.floor() as i32, v.floor() as i32);
    let (a, b) = (u - u.floor(), v - v.floor());
    let tap = |i: i32, j: i32| -> Option<[f32; 4]> {
        let inside_i = (0..n).contains(&i);
        let inside_j = (0..n).contains(&j);
        if inside_i && inside_j {
            return Some(value(level.texel(i as u32, j as u32, 0)));
        }
        if !inside_i && !inside_j {
            return None; // beyond a corner: no such texel
        }
        let dir = cube_direction(look.face, (i as f32 + 0.5) / size, (j as f32 + 0.5) / size);
        let (face, s2, t2) = cube_face(dir);
        let other = texture.level(face, level_index);
        let i2 = ((s2 * size).floor() as i32).clamp(0, n - 1);
        let j2 = ((t2 * size).floor() as i32).clamp(0, n - 1);
        Some(value(other.texel(i2 as u32, j2 as u32, 0)))
    };
    let mut taps = [tap(i0, j0), tap(i0 + 1, j0), tap(i0, j0 + 1), tap(i0 + 1, j0 + 1)];
    *fetches += 4;
    if let Some(missing) = taps.iter().position(Option::is_none) {
        let present: Vec<[f32; 4]> = taps.iter().flatten().copied().collect();
        let avg = std::array::from_fn(|ch| present.iter().map(|p| p[ch]).sum::<f32>() / present.len().max(1) as f32);
        taps[missing] = Some(avg);
    }
    let [t00, t10, t01, t11] = taps.map(|t| t.unwrap_or([0.0; 4]));
    std::array::from_fn(|ch| {
        (1.0 - a) * (1.0 - b) * t00[ch] + a * (1.0 - b) * t10[ch] + (1.0 - a) * b * t01[ch] + a * b * t11[ch]
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_floor_matches_floor() {
        for x in [-3.5f32, -3.0, -0.5, -1e-7, 0.0, 1e-7, 0.5, 2.0, 2.99999, 1e9, -1e9, 3e9, f32::NAN, f32::INFINITY] {
            let expected = if x.is_nan() { 0.0 } else { x.floor() };
            assert_eq!(floor_fast(x), expected, "{x}");
        }
    }

    #[test]
    fn cube_directions_invert_the_face_table() {
        for face in 0..6 {
            for (s, t) in [(0.5, 0.5), (0.1, 0.8), (0.9, 0.3)] {
                let (f, s2, t2) = cube_face(cube_direction(face, s, t));
                assert_eq!(f, face);
                assert!((s2 - s).abs() < 1e-6 && (t2 - t).abs() < 1e-6, "{face} {s} {t}: {s2} {t2}");
            }
        }
    }

    #[test]
    fn wrap_modes_follow_3_8_7() {
        // NEAREST on 4 texels.
        assert_eq!(taps(WrapMode::Repeat, 1.3, 4, false).i0, 1);
        assert_eq!(taps(WrapMode::Repeat, -0.1, 4, false).i0, 3);
        assert_eq!(taps(WrapMode::ClampToEdge, 1.0, 4, false).i0, 3);
        assert_eq!(taps(WrapMode::ClampToBorder, 1.1, 4, false).i0, 4);
        assert_eq!(taps(WrapMode::ClampToBorder, -0.1, 4, false).i0, -1);
        assert_eq!(taps(WrapMode::MirroredRepeat, 1.1, 4, false).i0, 3);
        // LINEAR: CLAMP blends the border at the edge; CLAMP_TO_EDGE never does.
        let t = taps(WrapMode::Clamp, 0.0, 4, true);
        assert_eq!((t.i0, t.i1, t.alpha), (-1, 0, 0.5));
        let t = taps(WrapMode::ClampToEdge, 0.0, 4, true);
        assert_eq!((t.i0, t.i1, t.alpha), (0, 1, 0.0));
        let t = taps(WrapMode::Repeat, 0.0, 4, true);
        assert_eq!((t.i0, t.i1, t.alpha), (3, 0, 0.5));
    }

    #[test]
    fn face_axes_agree_with_face_selection() {
        let dot = |a: [f32; 3], v: [f32; 3]| a[0] * v[0] + a[1] * v[1] + a[2] * v[2];
        for r in
            [[1.0, 0.3, -0.2], [-1.0, 0.1, 0.5], [0.2, 1.0, 0.3], [0.1, -1.0, -0.4], [0.3, 0.2, 1.0], [-0.4, 0.1, -1.0]]
        {
            let (face, s, t) = cube_face(r);
            let (sc, tc, ma) = cube_face_axes(face);
            assert!(dot(ma, r) > 0.0);
            assert!((0.5 * (dot(sc, r) / dot(ma, r) + 1.0) - s).abs() < 1e-6);
            assert!((0.5 * (dot(tc, r) / dot(ma, r) + 1.0) - t).abs() < 1e-6);
        }
    }

    #[test]
    fn cube_faces_follow_table_3_19() {
        assert_eq!(cube_face([1.0, 0.0, 0.0]), (0, 0.5, 0.5));
        assert_eq!(cube_face([-1.0, 0.0, 0.0]).0, 1);
        assert_eq!(cube_face([0.0, 1.0, 0.0]).0, 2);
        assert_eq!(cube_face([0.0, -1.0, 0.0]).0, 3);
        assert_eq!(cube_face([0.0, 0.0, 1.0]).0, 4);
        assert_eq!(cube_face([0.0, 0.0, -1.0]).0, 5);
        // +X: sc = −rz, tc = −ry.
        let (_, s, t) = cube_face([1.0, 0.5, -0.5]);
        assert_eq!((s, t), (0.75, 0.25));
        // Ties go to Z, then Y.
        assert_eq!(cube_face([1.0, 1.0, 1.0]).0, 4);
        assert_eq!(cube_face([1.0, 1.0, 0.0]).0, 2);
    }
}
