//! The per-tile back end: for each covered 4×4 stamp, depth, interpolation, the fragment stage and
//! the fragment operations in GL order (4.1): alpha test, stencil, depth, blending, masks.
//!
//! Early depth/stencil runs before the fragment stage whenever the result cannot change (no alpha
//! test, no discarding program); otherwise the tests run after it.

use crate::blend::{blend_additive, blend_f32, blend_premultiplied_over, blend_rgba8_lanes};
use crate::color::{unorm8_bits, unorm8_from_f32};
use crate::command::{ClearCommand, FragmentStage};
use crate::depth::{d24_from_clear, d24_from_depth};
use crate::fragment::{FragmentOutput, FragmentStamp, Lanes, STAMP_LANES};
use crate::setup::{PixelBounds, Plane, SetupTriangle};
use crate::simd::SimdPath;
use crate::state::{CompareFunction, RenderState, StencilFaceState, StencilOperation};
use crate::stats::PassStats;
use crate::stencil;
use crate::target::{LANE_XY, TILE_SIZE};
use crate::texture_chain::PackedChainKernel;
use crate::texturing::SingleUnitKernel;
use crate::vertex::MAX_VARYINGS;

/// Lane x offsets within a stamp, as floats.
pub(crate) const LANE_X: [f32; STAMP_LANES] = {
    let mut t = [0.0; STAMP_LANES];
    let mut i = 0;
    while i < STAMP_LANES {
        t[i] = LANE_XY[i].0 as f32;
        i += 1;
    }
    t
};
/// Lane y offsets within a stamp, as floats.
pub(crate) const LANE_Y: [f32; STAMP_LANES] = {
    let mut t = [0.0; STAMP_LANES];
    let mut i = 0;
    while i < STAMP_LANES {
        t[i] = LANE_XY[i].1 as f32;
        i += 1;
    }
    t
};

/// Per-worker scratch space reused across stamps, so no stamp clears kilobytes of varyings.
pub(crate) struct Scratch {
    varyings: Box<[Lanes; MAX_VARYINGS]>,
    output: FragmentOutput,
    /// The covered stamps of one triangle in a tile: (x, y, coverage).
    pub stamps: Vec<(i32, i32, u16)>,
    /// The packed stamp being filled ([`DrawContext::pack_quads`]): its varyings and window z
    /// per slot, and the stamps whose quads it holds.
    packed_varyings: Box<[Lanes; MAX_VARYINGS]>,
    packed_depth: Lanes,
    pending: PendingStamp,
}

impl Scratch {
    pub fn new() -> Self {
        let stamps_per_tile = (TILE_SIZE as usize / 4) * (TILE_SIZE as usize / 4);
        Scratch {
            varyings: Box::new([[0.0; STAMP_LANES]; MAX_VARYINGS]),
            output: FragmentOutput::default(),
            stamps: Vec::with_capacity(stamps_per_tile),
            packed_varyings: Box::new([[0.0; STAMP_LANES]; MAX_VARYINGS]),
            packed_depth: [0.0; STAMP_LANES],
            pending: PendingStamp::default(),
        }
    }
}

/// A stamp whose live quads wait in slots of the packed stamp ([`shade_packed`]).
#[derive(Clone, Copy, Default)]
struct PackedPart {
    x: i32,
    y: i32,
    /// The stamp's block in the tile's buffers.
    base: usize,
    /// Its lanes that passed the early tests.
    live: u16,
    /// Its live quads in slot order (the first `count`), from slot `first` on.
    quads: [usize; 3],
    count: usize,
    first: usize,
}

/// Per set of live quads (bit q for quad q) of fewer than four: the quads in order and their
/// count ([`PackedPart::quads`]).
const LIVE_QUAD_LISTS: [([usize; 3], usize); 16] = {
    let mut lists = [([0usize; 3], 0usize); 16];
    let mut set = 0;
    while set < 15 {
        let mut q = 0;
        while q < 4 {
            if set & (1 << q) != 0 {
                lists[set].0[lists[set].1] = q;
                lists[set].1 += 1;
            }
            q += 1;
        }
        set += 1;
    }
    lists
};

/// The stamps whose quads fill the packed stamp so far (one per slot at most).
#[derive(Clone, Copy, Default)]
struct PendingStamp {
    parts: [PackedPart; 4],
    count: usize,
    slots: usize,
    front_facing: bool,
}

/// The colour buffer's part of one tile.
pub(crate) enum ColorTile<'a> {
    Rgba8(&'a mut [[u8; 4]]),
    Rgba32F(&'a mut [[f32; 4]]),
}

/// The depth buffer's part of one tile.
pub(crate) enum DepthTile<'a> {
    D24(&'a mut [u32]),
    D32F(&'a mut [f32]),
}

/// Everything of one tile that a worker writes.
pub(crate) struct TileTargets<'a> {
    /// Lower-left pixel of the tile.
    pub x: i32,
    pub y: i32,
    /// Pixels of the tile inside the target.
    pub bounds: PixelBounds,
    pub color: Option<ColorTile<'a>>,
    pub depth: Option<DepthTile<'a>>,
    pub stencil: Option<&'a mut [u32]>,
    pub stencil_bits: u32,
    /// The buffers' lazy fills of this tile ([`crate::target`]).
    pub pending: PendingFills<'a>,
}

/// A tile's lazy fills: `Some(v)` while every pixel of that buffer's part of the tile is `v` and
/// its storage is stale.
pub(crate) struct PendingFills<'a> {
    pub color: Option<PendingColor<'a>>,
    pub depth: Option<PendingDepth<'a>>,
    pub stencil: Option<&'a mut Option<u32>>,
}

/// The lazy fill of a colour tile.
pub(crate) enum PendingColor<'a> {
    Rgba8(&'a mut Option<[u8; 4]>),
    Rgba32F(&'a mut Option<[f32; 4]>),
}

/// The lazy fill of a depth tile.
pub(crate) enum PendingDepth<'a> {
    D24(&'a mut Option<u32>),
    D32F(&'a mut Option<f32>),
}

impl TileTargets<'_> {
    /// Writes the colour tile's lazy fill into its storage.
    pub fn materialize_color(&mut self) {
        match (self.color.as_mut(), self.pending.color.as_mut()) {
            (Some(ColorTile::Rgba8(px)), Some(PendingColor::Rgba8(fill))) => {
                if let Some(v) = fill.take() {
                    px.fill(v);
                }
            }
            (Some(ColorTile::Rgba32F(px)), Some(PendingColor::Rgba32F(fill))) => {
                if let Some(v) = fill.take() {
                    px.fill(v);
                }
            }
            _ => {}
        }
    }

    /// Writes the depth tile's lazy fill into its storage.
    pub fn materialize_depth(&mut self) {
        match (self.depth.as_mut(), self.pending.depth.as_mut()) {
            (Some(DepthTile::D24(d)), Some(PendingDepth::D24(fill))) => {
                if let Some(v) = fill.take() {
                    d.fill(v);
                }
            }
            (Some(DepthTile::D32F(d)), Some(PendingDepth::D32F(fill))) => {
                if let Some(v) = fill.take() {
                    d.fill(v);
                }
            }
            _ => {}
        }
    }

    /// Writes the stencil tile's lazy fill into its storage.
    pub fn materialize_stencil(&mut self) {
        if let (Some(s), Some(fill)) = (self.stencil.as_mut(), self.pending.stencil.as_mut()) {
            if let Some(v) = fill.take() {
                s.fill(v);
            }
        }
    }

    /// Writes the lazy fills of the buffers a draw can read or write, before it draws into the
    /// tile: colour unless its stamps are depth/stencil-only, depth under the depth test, stencil
    /// under the stencil test. The others stay lazy (nothing of the draw touches their storage), so
    /// an eye pass without stencil, or a depth-only pass, writes no fill it never reads.
    #[inline(always)]
    pub fn materialize_for(&mut self, ctx: &DrawContext<'_>) {
        if !ctx.depth_stencil_only {
            self.materialize_color();
        }
        if ctx.depth_enabled {
            self.materialize_depth();
        }
        if ctx.stencil_enabled {
            self.materialize_stencil();
        }
    }
}

/// Per-draw constants the back end needs, resolved once per frame.
pub(crate) struct DrawContext<'a> {
    pub state: RenderState,
    pub fragment: FragmentStage<'a>,
    /// Varyings interpolated per fragment.
    pub varyings: usize,
    /// Bit k: the fragment stage reads varying k (the others are not interpolated).
    pub interpolated: u64,
    /// Leading varyings that are flat (not divided by w).
    pub flat: usize,
    pub z_min: f32,
    pub z_max: f32,
    pub blend_constant: [u8; 4],
    /// Depth/stencil may run before the fragment stage.
    pub early_tests: bool,
    pub stencil_enabled: bool,
    pub depth_enabled: bool,
    /// Window z is read: by the depth test or by a fragment program.
    pub needs_depth: bool,
    /// The fragment stage's output cannot matter (no colour buffer or every channel masked, and
    /// early tests): covered stamps run depth/stencil only, with no interpolation or shading.
    pub depth_stencil_only: bool,
    /// Depth/stencil-only stamps of a stencil-only state ([`crate::stencil_only::covers`]) run
    /// [`crate::stencil_only::stamp`].
    pub stencil_only: bool,
    /// The bits of an RGBA8 pixel the colour mask writes (0xff per written channel).
    pub color_bits: u32,
    /// The blending kernel chosen for this draw's state.
    pub blend_kernel: BlendKernel,
    /// The single-unit texturing kernel, when it covers this draw's texture stage.
    pub texture_kernel: Option<SingleUnitKernel<'a>>,
    /// The instruction-set path the back end runs (supported by this CPU): the blend kernels'
    /// AVX-512 forms run under [`SimdPath::Avx512`].
    pub simd: SimdPath,
    /// The packed multi-unit kernel, when it covers the texture stage and the single-unit one does
    /// not.
    pub texture_chain: Option<PackedChainKernel<'a>>,
    /// Partly covered stamps share runs of the fragment stage ([`shade_packed`]): the lanes'
    /// results do not depend on which stamp holds them (a textured stage, or a program that
    /// [`crate::FragmentProgram::packs_quads`]), a run costs enough (not a single-unit kernel),
    /// and the early tests have run.
    pub pack_quads: bool,
}

/// The kernel that blends RGBA8 stamps, chosen once per draw from the blend state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum BlendKernel {
    /// Any state: factors and equations matched per stamp ([`blend_rgba8_lanes`]).
    General,
    /// FUNC_ADD with ONE, ONE_MINUS_SRC_ALPHA for RGB and alpha (premultiplied "over"): in u16
    /// lanes, out = min(255, s + round(d·(255 − a_s)/255)), the same bits as the general kernel.
    PremultipliedOver,
    /// FUNC_ADD with ONE, ONE for RGB and alpha (additive): min(255, s + d).
    Additive,
}

impl BlendKernel {
    fn select(state: &crate::state::BlendState) -> Self {
        use crate::state::{BlendComponent, BlendEquation, BlendFactor};
        let over = BlendComponent {
            equation: BlendEquation::Add,
            src_factor: BlendFactor::One,
            dst_factor: BlendFactor::OneMinusSrcAlpha,
        };
        let additive = BlendComponent::ADDITIVE;
        if state.enabled && state.color == over && state.alpha == over {
            BlendKernel::PremultipliedOver
        } else if state.enabled && state.color == additive && state.alpha == additive {
            BlendKernel::Additive
        } else {
            BlendKernel::General
        }
    }
}

impl<'a> DrawContext<'a> {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        state: RenderState,
        fragment: FragmentStage<'a>,
        varyings: usize,
        flat: usize,
        z_range: (f32, f32),
        targets: (bool, bool, bool),
        specialize: bool,
        simd: SimdPath,
    ) -> Self {
        let discards = match fragment {
            FragmentStage::Color | FragmentStage::Textured(_) => false,
            FragmentStage::Program(p) => p.may_discard(),
        };
        let (has_color, has_depth, has_stencil) = targets;
        let early_tests = !state.alpha_test.enabled && !discards;
        let mask = state.color_mask.channels();
        let color_written = has_color && mask.iter().any(|&m| m);
        let all_varyings = if varyings >= 64 { u64::MAX } else { (1u64 << varyings) - 1 };
        // Specialized draws interpolate only what their texture stage reads.
        let interpolated = match fragment {
            FragmentStage::Textured(stages) if specialize => stages.varyings_used() & all_varyings,
            _ => all_varyings,
        };
        let texture_kernel = match fragment {
            FragmentStage::Textured(stages) if specialize => SingleUnitKernel::select(stages),
            _ => None,
        };
        let texture_chain = match fragment {
            FragmentStage::Textured(stages) if specialize && texture_kernel.is_none() => {
                PackedChainKernel::select(stages)
            }
            _ => None,
        };
        let depth_enabled = state.depth.test_enabled && has_depth;
        let depth_stencil_only = specialize && early_tests && !color_written;
        let pack_quads = specialize
            && early_tests
            && !depth_stencil_only
            && match fragment {
                FragmentStage::Color => false,
                // Multitexture and general stages; the single-unit kernels cost too little per
                // stamp (REPLACE also writes the sampler's words straight to the target).
                FragmentStage::Textured(_) => texture_kernel.is_none(),
                FragmentStage::Program(p) => p.packs_quads(),
            };
        DrawContext {
            state,
            fragment,
            varyings,
            interpolated,
            flat,
            z_min: z_range.0,
            z_max: z_range.1,
            blend_constant: crate::blend::constant_unorm8(&state.blend),
            early_tests,
            stencil_enabled: state.stencil.enabled && has_stencil,
            depth_enabled,
            needs_depth: depth_enabled || matches!(fragment, FragmentStage::Program(_)),
            depth_stencil_only,
            stencil_only: depth_stencil_only && has_depth && has_stencil && crate::stencil_only::covers(&state),
            color_bits: (0..4).fold(0u32, |m, ch| if mask[ch] { m | (0xff << (8 * ch)) } else { m }),
            blend_kernel: if specialize { BlendKernel::select(&state.blend) } else { BlendKernel::General },
            texture_kernel,
            simd,
            texture_chain,
            pack_quads,
        }
    }
}

/// Clears the part of a tile inside the clear's scissor.
pub(crate) fn clear_tile(clear: &ClearCommand, t: &mut TileTargets<'_>, stats: &mut PassStats) {
    let mut region = t.bounds;
    if let Some(s) = clear.scissor {
        let scissor = PixelBounds {
            min_x: s.x,
            min_y: s.y,
            max_x: s.x.saturating_add(s.width as i32) - 1,
            max_y: s.y.saturating_add(s.height as i32) - 1,
        };
        match region.intersect(&scissor) {
            Some(r) => region = r,
            None => return,
        }
    }
    let mask = clear.color_mask.channels();
    let pixels = ((region.max_x - region.min_x + 1) * (region.max_y - region.min_y + 1)) as u64;
    let (tx, ty) = (t.x, t.y);
    // A clear of every pixel of the tile inside the target becomes the tile's lazy fill.
    if region == t.bounds {
        // Lazy fills for the unmasked parts of the clear; the rest goes the general way.
        let mut rest = *clear;
        if let (Some(pending), Some(c)) = (t.pending.color.as_mut(), clear.color) {
            if mask == [true; 4] {
                match pending {
                    PendingColor::Rgba8(fill) => {
                        **fill = Some(c.map(unorm8_from_f32));
                        stats.bytes_written += pixels * 4;
                    }
                    PendingColor::Rgba32F(fill) => {
                        **fill = Some(c);
                        stats.bytes_written += pixels * 16;
                    }
                }
                rest.color = None;
            }
        }
        if let (Some(pending), Some(z)) = (t.pending.depth.as_mut(), clear.depth) {
            match pending {
                PendingDepth::D24(fill) => **fill = Some(d24_from_clear(z)),
                PendingDepth::D32F(fill) => **fill = Some(z.clamp(0.0, 1.0)),
            }
            stats.bytes_written += pixels * 4;
            rest.depth = None;
        }
        if let (Some(fill), Some(value)) = (t.pending.stencil.as_mut(), clear.stencil) {
            let max = stencil::max_value(t.stencil_bits);
            if clear.stencil_write_mask & max == max {
                **fill = Some(value & max);
                stats.bytes_written += pixels * stencil_bytes(t.stencil_bits);
                rest.stencil = None;
            }
        }
        if rest == *clear {
            // Nothing was filled: fall through to the general path below.
        } else if rest.color.is_none() && rest.depth.is_none() && rest.stencil.is_none() {
            return;
        } else {
            return clear_tile(&rest, t, stats);
        }
    }
    let for_each = |f: &mut dyn FnMut(usize)| {
        for y in region.min_y..=region.max_y {
            for x in region.min_x..=region.max_x {
                f(crate::target::index_in_tile((x - tx) as u32, (y - ty) as u32));
            }
        }
    };
    if clear.color.is_some() && mask.iter().any(|&m| m) {
        t.materialize_color();
    }
    if clear.depth.is_some() {
        t.materialize_depth();
    }
    if clear.stencil.is_some() {
        t.materialize_stencil();
    }
    if let (Some(color), Some(c)) = (t.color.as_mut(), clear.color) {
        if mask.iter().any(|&m| m) {
            match color {
                ColorTile::Rgba8(px) => {
                    let value = c.map(unorm8_from_f32);
                    for_each(&mut |i| {
                        for ch in 0..4 {
                            if mask[ch] {
                                px[i][ch] = value[ch];
                            }
                        }
                    });
                    stats.bytes_written += pixels * 4;
                }
                ColorTile::Rgba32F(px) => {
                    for_each(&mut |i| {
                        for ch in 0..4 {
                            if mask[ch] {
                                px[i][ch] = c[ch];
                            }
                        }
                    });
                    stats.bytes_written += pixels * 16;
                }
            }
        }
    }
    if let (Some(depth), Some(z)) = (t.depth.as_mut(), clear.depth) {
        match depth {
            DepthTile::D24(d) => {
                let value = d24_from_clear(z);
                for_each(&mut |i| d[i] = value);
            }
            DepthTile::D32F(d) => {
                let value = z.clamp(0.0, 1.0);
                for_each(&mut |i| d[i] = value);
            }
        }
        stats.bytes_written += pixels * 4;
    }
    if let (Some(s), Some(value)) = (t.stencil.as_mut(), clear.stencil) {
        let max = stencil::max_value(t.stencil_bits);
        let wm = clear.stencil_write_mask & max;
        let value = value & max;
        for_each(&mut |i| s[i] = (s[i] & !wm) | (value & wm));
        stats.bytes_written += pixels * stencil_bytes(t.stencil_bits);
    }
}

pub(crate) fn stencil_bytes(bits: u32) -> u64 {
    match bits {
        0 => 0,
        1..=8 => 1,
        9..=16 => 2,
        _ => 4,
    }
}

/// Processes one covered stamp of a triangle.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn shade_stamp(
    ctx: &DrawContext<'_>,
    tri: &SetupTriangle,
    planes: &[Plane],
    t: &mut TileTargets<'_>,
    sx: i32,
    sy: i32,
    coverage: u16,
    scratch: &mut Scratch,
    stats: &mut PassStats,
) {
    if ctx.stencil_only && crate::stencil_only::stamp(ctx, tri, t, sx, sy, coverage, stats) {
        return;
    }
    stats.fragments_rasterized += coverage.count_ones() as u64;
    let block = (((sy - t.y) as u32 / 4) * (TILE_SIZE / 4) + (sx - t.x) as u32 / 4) as usize;
    let base = block * STAMP_LANES;

    let mut rx = [0.0f32; STAMP_LANES];
    let mut ry = [0.0f32; STAMP_LANES];
    let ox = sx as f32 + 0.5 - tri.ref_x;
    let oy = sy as f32 + 0.5 - tri.ref_y;
    for lane in 0..STAMP_LANES {
        rx[lane] = ox + LANE_X[lane];
        ry[lane] = oy + LANE_Y[lane];
    }
    // Window z, for the depth test and fragment programs (nothing else reads it).
    let mut z = [0.0f32; STAMP_LANES];
    if ctx.needs_depth {
        let plane = plane_lanes(tri.z, &rx, &ry);
        for lane in 0..STAMP_LANES {
            z[lane] = plane[lane].max(ctx.z_min).min(ctx.z_max);
        }
    }

    let face = if tri.front_facing { &ctx.state.stencil.front } else { &ctx.state.stencil.back };
    let mut live = coverage;
    if ctx.early_tests {
        live = depth_stencil(ctx, face, t, base, &z, live, stats);
        stats.fragments_early_rejected += (coverage.count_ones() - live.count_ones()) as u64;
        if live == 0 {
            return;
        }
        if ctx.depth_stencil_only {
            // Nothing the fragment stage computes can reach a buffer.
            stats.fragments_passed += live.count_ones() as u64;
            return;
        }
    }

    // Interpolate and run the fragment stage.
    let varyings = &mut *scratch.varyings;
    // Affine primitives (constant w, e.g. orthographic) need no per-fragment divide; constant
    // planes need no per-lane work. Both give the same bits as the general formula.
    let affine = tri.inv_w.dx == 0.0 && tri.inv_w.dy == 0.0;
    let mut w = [1.0 / tri.inv_w.c0; STAMP_LANES];
    // Only varyings read w (a program that reads none, like S1's ambient pass off the ground,
    // skips the 16 divisions).
    if !affine && ctx.interpolated != 0 {
        let inv_w = plane_lanes(tri.inv_w, &rx, &ry);
        for lane in 0..STAMP_LANES {
            w[lane] = 1.0 / inv_w[lane];
        }
    }
    let vary = &planes[tri.varying_planes as usize..tri.varying_planes as usize + ctx.varyings];
    // Bit k: varying k is the same in every lane of this stamp.
    let mut uniform_varyings = 0u64;
    // Only the varyings the fragment stage reads (the others' slots keep stale values), visited
    // by their bits (`interpolated` has none at or past `ctx.varyings`): a loop over every
    // varying that skips most of them cost more than the interpolation (S5 reads 4 of 12).
    let mut pending = ctx.interpolated;
    if !affine && ctx.flat == 0 {
        // Perspective and no flat varyings (S3's and S4's draws): every varying is divided by
        // w, so the loop tests nothing per varying (the tests were a third of its instructions).
        while pending != 0 {
            let k = pending.trailing_zeros() as usize;
            pending &= pending - 1;
            let (Some(&plane), Some(out)) = (vary.get(k), varyings.get_mut(k)) else { break };
            let values = plane_lanes(plane, &rx, &ry);
            let mut v = [0.0f32; STAMP_LANES];
            for lane in 0..STAMP_LANES {
                v[lane] = values[lane] * w[lane];
            }
            *out = v;
        }
    }
    while pending != 0 {
        let k = pending.trailing_zeros() as usize;
        pending &= pending - 1;
        let plane = vary[k];
        let out = &mut varyings[k];
        if k < ctx.flat {
            *out = [plane.c0; STAMP_LANES];
            uniform_varyings |= 1 << k;
        } else if affine && plane.dx == 0.0 && plane.dy == 0.0 {
            *out = [plane.c0 * w[0]; STAMP_LANES];
            uniform_varyings |= 1 << k;
        } else {
            // Into a local first: `out` could alias the plane for the compiler, which would then
            // reload the plane for every lane instead of vectorizing.
            let values = plane_lanes(plane, &rx, &ry);
            let mut v = [0.0f32; STAMP_LANES];
            for lane in 0..STAMP_LANES {
                v[lane] = values[lane] * w[lane];
            }
            *out = v;
        }
    }
    stats.fragments_shaded += live.count_ones() as u64;
    if let (FragmentStage::Textured(stages), Some(kernel)) = (ctx.fragment, &ctx.texture_kernel) {
        if stats.texel_fetches.len() < stages.units.len() {
            stats.texel_fetches.resize(stages.units.len(), 0);
        }
        // REPLACE of a fixed-point texture into an RGBA8 target after early tests: the
        // sampler's packed words go straight to the blend (no f32 round trip).
        if kernel.packed_replace() && ctx.early_tests && matches!(t.color, Some(ColorTile::Rgba8(_))) {
            if let Some(words) = kernel.shade_words(&varyings[..ctx.varyings], live, &mut stats.texel_fetches[0]) {
                stats.fragments_passed += live.count_ones() as u64;
                write_color_words(ctx, t, base, &words, live, stats);
                return;
            }
        }
    }
    if ctx.pack_quads && shade_packed(ctx, tri, t, (sx, sy, base), live, &z, scratch, stats) {
        return;
    }
    let output = &mut scratch.output;
    let stamp = FragmentStamp {
        x: sx,
        y: sy,
        coverage: live,
        front_facing: tri.front_facing,
        varyings: &scratch.varyings[..ctx.varyings],
        depth: &z,
    };
    run_fragment_stage(ctx, &stamp, output, stats);

    if !ctx.early_tests {
        let before = live;
        live &= !output.discard;
        if ctx.state.alpha_test.enabled {
            output.resolve_color();
            let reference = ctx.state.alpha_test.reference.clamp(0.0, 1.0);
            let clamp_alpha = matches!(t.color, Some(ColorTile::Rgba8(_)) | None);
            for lane in 0..STAMP_LANES {
                if live & (1 << lane) != 0 {
                    let mut a = output.color[3][lane];
                    if clamp_alpha {
                        a = a.clamp(0.0, 1.0);
                    }
                    if !ctx.state.alpha_test.compare.test(a, reference) {
                        live &= !(1 << lane);
                    }
                }
            }
        }
        stats.fragments_discarded += (before.count_ones() - live.count_ones()) as u64;
        live = depth_stencil(ctx, face, t, base, &z, live, stats);
        if live == 0 {
            return;
        }
    }
    stats.fragments_passed += live.count_ones() as u64;
    // A constant colour (flat or constant planes through the plain colour stage) is converted once.
    let uniform_color = matches!(ctx.fragment, FragmentStage::Color) && uniform_varyings & 0xf == 0xf;
    match output.color_words {
        Some(words) if matches!(t.color, Some(ColorTile::Rgba8(_))) => {
            write_color_words(ctx, t, base, &words, live, stats)
        }
        _ => write_color(ctx, t, base, output.resolve_color(), uniform_color, live, stats),
    }
}

/// The fragment stage of one stamp (the stamp's own or a packed one) into `output`.
#[inline(always)]
fn run_fragment_stage(
    ctx: &DrawContext<'_>,
    stamp: &FragmentStamp<'_>,
    output: &mut FragmentOutput,
    stats: &mut PassStats,
) {
    output.discard = 0;
    output.color_words = None;
    output.texel_fetches = 0;
    output.dependent_fetches = 0;
    let (varyings, live) = (stamp.varyings, stamp.coverage);
    match ctx.fragment {
        FragmentStage::Color => {
            output.color.copy_from_slice(&varyings[..4]);
        }
        FragmentStage::Textured(stages) => {
            if stats.texel_fetches.len() < stages.units.len() {
                stats.texel_fetches.resize(stages.units.len(), 0);
            }
            if let Some(kernel) = &ctx.texture_kernel {
                kernel.shade(varyings, live, &mut stats.texel_fetches[0], &mut output.color);
            } else if let Some(chain) = &ctx.texture_chain {
                chain.shade(varyings, live, &mut stats.texel_fetches, &mut output.color);
            } else {
                output.color = crate::texturing::shade(
                    stages,
                    varyings,
                    live,
                    &mut stats.texel_fetches,
                    &mut stats.dependent_fetches,
                );
            }
        }
        FragmentStage::Program(program) => {
            program.shade(stamp, output);
            if stats.texel_fetches.is_empty() {
                stats.texel_fetches.push(0);
            }
            stats.texel_fetches[0] += output.texel_fetches;
            stats.dependent_fetches += output.dependent_fetches;
        }
    }
}

/// Copies quad `from` of `source`'s varyings (those the stage reads) and window z into slot `to`
/// of the packed stamp.
#[inline(always)]
fn pack_quad(
    ctx: &DrawContext<'_>,
    source: (&[Lanes], &Lanes),
    packed: (&mut [Lanes], &mut Lanes),
    from: usize,
    to: usize,
) {
    let (varyings, z) = source;
    let (packed_varyings, packed_z) = packed;
    let (from, to) = (4 * from..4 * from + 4, 4 * to..4 * to + 4);
    let mut pending = ctx.interpolated;
    while pending != 0 {
        let k = pending.trailing_zeros() as usize;
        pending &= pending - 1;
        packed_varyings[k][to.clone()].copy_from_slice(&varyings[k][from.clone()]);
    }
    packed_z[to].copy_from_slice(&z[from]);
}

/// One lane value of the packed stamp back in the lanes of `part`'s own stamp: each of its
/// quads from its slot (lanes of other quads 0, not written).
#[inline(always)]
fn unpack_quads<T: Copy + Default>(packed: &[T; STAMP_LANES], part: &PackedPart) -> [T; STAMP_LANES] {
    let mut lanes = [T::default(); STAMP_LANES];
    for (i, &q) in part.quads[..part.count].iter().enumerate() {
        let slot = 4 * (part.first + i);
        lanes[4 * q..4 * q + 4].copy_from_slice(&packed[slot..slot + 4]);
    }
    lanes
}

/// A partly covered stamp (after the early tests) under [`DrawContext::pack_quads`]. Its live
/// quads join the packed stamp's free slots, and the packed stamp runs the fragment stage once
/// for all its stamps when its four slots are full ([`flush_packed`] runs the rest at the end of
/// the draw's triangles in the tile). Each lane's result is the one it has in its own stamp:
/// lanes compute apart but for the differences across each quad, and quads move whole. Colours
/// still reach each pixel in primitive order: a stamp on the block of a waiting one, or of the
/// other facing, first runs the waiting ones, and they write in the order they came.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn shade_packed(
    ctx: &DrawContext<'_>,
    tri: &SetupTriangle,
    t: &mut TileTargets<'_>,
    (sx, sy, base): (i32, i32, usize),
    live: u16,
    z: &Lanes,
    scratch: &mut Scratch,
    stats: &mut PassStats,
) -> bool {
    let pending = &scratch.pending;
    if pending.parts[..pending.count].iter().any(|p| p.base == base) {
        flush_packed(ctx, t, scratch, stats);
    }
    // Bit q: quad q has a live lane. The quads' list comes from a table (a loop that appended
    // them branched on each stamp's own pattern).
    let mut live_quads = 0usize;
    for q in 0..4 {
        live_quads |= (((live >> (4 * q)) & 0xf != 0) as usize) << q;
    }
    if live_quads == 0xf {
        // Four live quads: the stamp runs as it is.
        return false;
    }
    let (quads, count) = LIVE_QUAD_LISTS[live_quads];
    let mut part = PackedPart { x: sx, y: sy, base, live, quads, count, first: 0 };
    if scratch.pending.count > 0 && scratch.pending.front_facing != tri.front_facing {
        flush_packed(ctx, t, scratch, stats);
    }
    let pending = &scratch.pending;
    if pending.slots + part.count > 4 {
        if part.count > pending.slots {
            // The fuller stamp runs now (this one, as it is); the waiting ones keep waiting.
            return false;
        }
        flush_packed(ctx, t, scratch, stats);
    }
    stats.fragments_passed += live.count_ones() as u64;
    let Scratch { varyings, packed_varyings, packed_depth, pending, .. } = scratch;
    part.first = pending.slots;
    for (i, &q) in part.quads[..part.count].iter().enumerate() {
        pack_quad(ctx, (&varyings[..], z), (&mut packed_varyings[..], packed_depth), q, part.first + i);
    }
    pending.parts[pending.count] = part;
    pending.count += 1;
    pending.slots += part.count;
    pending.front_facing = tri.front_facing;
    if pending.slots == 4 {
        flush_packed(ctx, t, scratch, stats);
    }
    true
}

/// Finishes a bin's stamps: a bin loop calls it after its last [`shade_stamp`] of a draw, so that
/// stamps waiting in the packed stamp ([`DrawContext::pack_quads`]) are shaded and written.
#[inline(always)]
pub(crate) fn finish_bin(ctx: &DrawContext<'_>, t: &mut TileTargets<'_>, scratch: &mut Scratch, stats: &mut PassStats) {
    if ctx.pack_quads {
        flush_packed(ctx, t, scratch, stats);
    }
}

/// Runs the fragment stage of the packed stamp's waiting stamps, if any, and writes their
/// colours in the order they came.
#[inline(always)]
fn flush_packed(ctx: &DrawContext<'_>, t: &mut TileTargets<'_>, scratch: &mut Scratch, stats: &mut PassStats) {
    let Scratch { output, packed_varyings, packed_depth, pending, .. } = scratch;
    if pending.count == 0 {
        return;
    }
    let parts = &pending.parts[..pending.count];
    let mut coverage = 0u16;
    for part in parts {
        for (i, &q) in part.quads[..part.count].iter().enumerate() {
            coverage |= ((part.live >> (4 * q)) & 0xf) << (4 * (part.first + i));
        }
    }
    let stamp = FragmentStamp {
        x: parts[0].x,
        y: parts[0].y,
        coverage,
        front_facing: pending.front_facing,
        varyings: &packed_varyings[..ctx.varyings],
        depth: packed_depth,
    };
    run_fragment_stage(ctx, &stamp, output, stats);
    if matches!(t.color, Some(ColorTile::Rgba8(_))) {
        // One conversion for the packed stamp, then each stamp's words.
        let words = match output.color_words {
            Some(words) => words,
            None => rgba8_words(&output.color),
        };
        for part in parts {
            write_color_words(ctx, t, part.base, &unpack_quads(&words, part), part.live, stats);
        }
    } else {
        let color = output.resolve_color();
        for part in parts {
            let own = [0, 1, 2, 3].map(|ch| unpack_quads(&color[ch], part));
            write_color(ctx, t, part.base, &own, false, part.live, stats);
        }
    }
    *pending = PendingStamp::default();
}

/// Lanes of a stamp for which `incoming FUNC stored` holds, with the comparison chosen once per
/// stamp (one monomorphized loop per function).
#[inline(always)]
fn compare_lanes<T: Copy + PartialOrd>(
    f: CompareFunction,
    incoming: &[T; STAMP_LANES],
    stored: &[T; STAMP_LANES],
) -> u16 {
    #[inline(always)]
    fn run<T: Copy>(a: &[T; STAMP_LANES], b: &[T; STAMP_LANES], test: impl Fn(T, T) -> bool) -> u16 {
        crate::raster::lane_mask(|lane| test(a[lane], b[lane]))
    }
    match f {
        CompareFunction::Never => 0,
        CompareFunction::Less => run(incoming, stored, |a, b| a < b),
        CompareFunction::Equal => run(incoming, stored, |a, b| a == b),
        CompareFunction::LessEqual => run(incoming, stored, |a, b| a <= b),
        CompareFunction::Greater => run(incoming, stored, |a, b| a > b),
        CompareFunction::NotEqual => run(incoming, stored, |a, b| a != b),
        CompareFunction::GreaterEqual => run(incoming, stored, |a, b| a >= b),
        CompareFunction::Always => 0xffff,
    }
}

/// Stores `new` into the lanes of `stored` selected by `lanes`. The lanes merge through an
/// all-ones or all-zeros word per lane (integer AND/OR vectorize whole; a per-lane select or branch
/// did not).
#[inline(always)]
fn store_lanes(stored: &mut [u32; STAMP_LANES], new: &[u32; STAMP_LANES], lanes: u16) {
    if lanes == 0xffff {
        *stored = *new;
    } else {
        let mut merged = [0u32; STAMP_LANES];
        for lane in 0..STAMP_LANES {
            let m = ((lanes as u32 >> lane) & 1).wrapping_neg();
            merged[lane] = (stored[lane] & !m) | (new[lane] & m);
        }
        *stored = merged;
    }
}

/// [`store_lanes`] for float depth, by bits.
#[inline(always)]
fn store_lanes_f32(stored: &mut [f32; STAMP_LANES], new: &[f32; STAMP_LANES], lanes: u16) {
    let mut bits = stored.map(f32::to_bits);
    store_lanes(&mut bits, &new.map(f32::to_bits), lanes);
    *stored = bits.map(f32::from_bits);
}

/// The stencil and depth tests of a whole stamp with their updates (4.1.5, 4.1.6); returns the
/// lanes that pass both. Each outcome's stencil operation runs once over its lanes.
#[inline(always)]
fn depth_stencil(
    ctx: &DrawContext<'_>,
    face: &StencilFaceState,
    t: &mut TileTargets<'_>,
    base: usize,
    z: &Lanes,
    mask: u16,
    stats: &mut PassStats,
) -> u16 {
    if !ctx.stencil_enabled && !ctx.depth_enabled {
        return mask;
    }
    let lanes = base..base + STAMP_LANES;
    let bits = t.stencil_bits;
    let max = stencil::max_value(bits);

    // The stencil test.
    let mut stencil_values = [0u32; STAMP_LANES];
    let stencil_pass = match (&t.stencil, ctx.stencil_enabled) {
        (Some(s), true) => {
            stencil_values.copy_from_slice(&s[lanes.clone()]);
            stats.bytes_read += mask.count_ones() as u64 * stencil_bytes(bits);
            let reference = face.reference.min(max);
            let read_mask = face.read_mask & max;
            let mut masked = [0u32; STAMP_LANES];
            for lane in 0..STAMP_LANES {
                masked[lane] = stencil_values[lane] & read_mask;
            }
            compare_lanes(face.compare, &[reference & read_mask; STAMP_LANES], &masked)
        }
        _ => 0xffff,
    };
    let stencil_fail = mask & !stencil_pass;
    let tested = mask & stencil_pass;

    // The depth test, and depth writes for the lanes that pass it.
    let depth = ctx.state.depth;
    let depth_pass = if ctx.depth_enabled && tested != 0 {
        stats.bytes_read += tested.count_ones() as u64 * 4;
        match t.depth.as_mut() {
            Some(DepthTile::D24(d)) => {
                let stored: &mut [u32; STAMP_LANES] = (&mut d[lanes.clone()]).try_into().unwrap();
                let mut incoming = [0u32; STAMP_LANES];
                for lane in 0..STAMP_LANES {
                    incoming[lane] = d24_from_depth(z[lane]);
                }
                let pass = compare_lanes(depth.compare, &incoming, stored) & tested;
                if depth.write_enabled {
                    store_lanes(stored, &incoming, pass);
                    stats.bytes_written += pass.count_ones() as u64 * 4;
                }
                pass
            }
            Some(DepthTile::D32F(d)) => {
                let stored: &mut [f32; STAMP_LANES] = (&mut d[lanes.clone()]).try_into().unwrap();
                let pass = compare_lanes(depth.compare, z, stored) & tested;
                if depth.write_enabled {
                    store_lanes_f32(stored, z, pass);
                    stats.bytes_written += pass.count_ones() as u64 * 4;
                }
                pass
            }
            None => tested,
        }
    } else {
        tested
    };
    let depth_fail = tested & !depth_pass;
    stats.stencil_fail += stencil_fail.count_ones() as u64;
    stats.depth_fail += depth_fail.count_ones() as u64;

    // The stencil operation of each outcome, through the write mask.
    if let (Some(s), true) = (t.stencil.as_mut(), ctx.stencil_enabled) {
        let write_mask = face.write_mask & max;
        let stored: &mut [u32; STAMP_LANES] = (&mut s[lanes]).try_into().unwrap();
        for (op, selected) in
            [(face.fail_op, stencil_fail), (face.depth_fail_op, depth_fail), (face.pass_op, depth_pass)]
        {
            if selected == 0 || op == StencilOperation::Keep || write_mask == 0 {
                continue;
            }
            let updated = stencil_operation_lanes(op, &stencil_values, face.reference, bits, write_mask);
            store_lanes(stored, &updated, selected);
            let n = selected.count_ones() as u64;
            stats.stencil_writes += n;
            stats.bytes_written += n * stencil_bytes(bits);
        }
    }
    depth_pass
}

/// A stencil operation over all lanes through the write mask, the operation chosen once.
#[inline(always)]
pub(crate) fn stencil_operation_lanes(
    op: StencilOperation,
    values: &[u32; STAMP_LANES],
    reference: u32,
    bits: u32,
    write_mask: u32,
) -> [u32; STAMP_LANES] {
    #[inline(always)]
    fn run(values: &[u32; STAMP_LANES], write_mask: u32, f: impl Fn(u32) -> u32) -> [u32; STAMP_LANES] {
        let mut out = [0u32; STAMP_LANES];
        for lane in 0..STAMP_LANES {
            out[lane] = (values[lane] & !write_mask) | (f(values[lane]) & write_mask);
        }
        out
    }
    match op {
        StencilOperation::Keep => *values,
        StencilOperation::Zero => run(values, write_mask, |_| 0),
        StencilOperation::Replace => {
            run(values, write_mask, |v| stencil::operate(StencilOperation::Replace, v, reference, bits))
        }
        StencilOperation::IncrementClamp => {
            run(values, write_mask, |v| stencil::operate(StencilOperation::IncrementClamp, v, reference, bits))
        }
        StencilOperation::DecrementClamp => run(values, write_mask, |v| v.saturating_sub(1)),
        StencilOperation::Invert => {
            run(values, write_mask, |v| stencil::operate(StencilOperation::Invert, v, reference, bits))
        }
        StencilOperation::IncrementWrap => {
            run(values, write_mask, |v| stencil::operate(StencilOperation::IncrementWrap, v, reference, bits))
        }
        StencilOperation::DecrementWrap => {
            run(values, write_mask, |v| stencil::operate(StencilOperation::DecrementWrap, v, reference, bits))
        }
    }
}

/// Blending and the colour mask.
#[inline(always)]
fn write_color(
    ctx: &DrawContext<'_>,
    t: &mut TileTargets<'_>,
    base: usize,
    color: &[Lanes; 4],
    uniform: bool,
    live: u16,
    stats: &mut PassStats,
) {
    let mask = ctx.state.color_mask.channels();
    if !mask.iter().any(|&m| m) {
        return;
    }
    let blend = &ctx.state.blend;
    let Some(target) = t.color.as_mut() else {
        return;
    };
    match target {
        ColorTile::Rgba8(px) => {
            // Channel-major unorm8 source, converted in u32 lanes (which vectorize), then packed.
            let src = if uniform {
                pack_rgba8(&std::array::from_fn(|ch| [unorm8_bits(color[ch][0]); STAMP_LANES]))
            } else {
                rgba8_words(color)
            };
            write_rgba8(ctx, px, base, &src, live, stats);
        }
        ColorTile::Rgba32F(px) => {
            let n = live.count_ones() as u64;
            let mut m = live;
            while m != 0 {
                let lane = m.trailing_zeros() as usize;
                m &= m - 1;
                let i = base + lane;
                let src = [color[0][lane], color[1][lane], color[2][lane], color[3][lane]];
                let dst = px[i];
                let out = if blend.enabled { blend_f32(blend, src, dst) } else { src };
                for ch in 0..4 {
                    if mask[ch] {
                        px[i][ch] = out[ch];
                    }
                }
            }
            stats.bytes_written += n * 16;
            if blend.enabled || !mask.iter().all(|&m| m) {
                stats.bytes_read += n * 16;
            }
            if blend.enabled {
                stats.blended_writes += n;
            }
        }
    }
}

/// [`write_color`] of a colour given as packed RGBA8 words (byte k of a channel for k / 255): the
/// bits [`write_color`] stores for the colour k / 255 into an RGBA8 colour tile (nothing into
/// another).
#[inline(always)]
fn write_color_words(
    ctx: &DrawContext<'_>,
    t: &mut TileTargets<'_>,
    base: usize,
    words: &[u32; STAMP_LANES],
    live: u16,
    stats: &mut PassStats,
) {
    let Some(ColorTile::Rgba8(px)) = t.color.as_mut() else {
        return;
    };
    if ctx.color_bits != 0 {
        write_rgba8(ctx, px, base, words, live, stats);
    }
}

/// Blending and the colour mask of a stamp into an RGBA8 tile, the source as packed RGBA8 words.
#[inline(always)]
fn write_rgba8(
    ctx: &DrawContext<'_>,
    px: &mut [[u8; 4]],
    base: usize,
    src: &[u32; STAMP_LANES],
    live: u16,
    stats: &mut PassStats,
) {
    let blend = &ctx.state.blend;
    let n = live.count_ones() as u64;
    let out: &mut [[u8; 4]; STAMP_LANES] = (&mut px[base..base + STAMP_LANES]).try_into().unwrap();
    let mut old = [0u32; STAMP_LANES];
    for lane in 0..STAMP_LANES {
        old[lane] = u32::from_le_bytes(out[lane]);
    }
    let packed = if blend.enabled {
        stats.bytes_read += n * 4;
        match ctx.blend_kernel {
            // SAFETY: `ctx.simd` is a path this CPU supports (the renderer selects only those), so
            // under `SimdPath::Avx512` it has AVX-512F and AVX-512BW.
            #[cfg(target_arch = "x86_64")]
            BlendKernel::PremultipliedOver if ctx.simd == SimdPath::Avx512 => unsafe {
                crate::blend::blend_premultiplied_over_avx512(src, &old)
            },
            BlendKernel::PremultipliedOver => blend_premultiplied_over(src, &old),
            BlendKernel::Additive => blend_additive(src, &old),
            BlendKernel::General => {
                let mut s8 = [[0u8; STAMP_LANES]; 4];
                let mut dst = [[0u8; STAMP_LANES]; 4];
                for ch in 0..4 {
                    for lane in 0..STAMP_LANES {
                        s8[ch][lane] = (src[lane] >> (8 * ch)) as u8;
                        dst[ch][lane] = (old[lane] >> (8 * ch)) as u8;
                    }
                }
                let blended = blend_rgba8_lanes(blend, &s8, &dst, ctx.blend_constant);
                let mut wide = [[0u32; STAMP_LANES]; 4];
                for ch in 0..4 {
                    for lane in 0..STAMP_LANES {
                        wide[ch][lane] = blended[ch][lane] as u32;
                    }
                }
                pack_rgba8(&wide)
            }
        }
    } else {
        *src
    };
    // Merge masked channels and lanes with bit masks.
    for lane in 0..STAMP_LANES {
        let write = ctx.color_bits & ((live as u32 >> lane) & 1).wrapping_neg();
        out[lane] = ((old[lane] & !write) | (packed[lane] & write)).to_le_bytes();
    }
    stats.bytes_written += n * 4;
    if blend.enabled {
        stats.blended_writes += n;
    }
}

/// A stamp's colours as packed RGBA8 words: channel-major unorm8 values converted in u32 lanes
/// (which vectorize), then packed.
#[inline(always)]
fn rgba8_words(color: &[Lanes; 4]) -> [u32; STAMP_LANES] {
    pack_rgba8(&[unorm8_lanes(&color[0]), unorm8_lanes(&color[1]), unorm8_lanes(&color[2]), unorm8_lanes(&color[3])])
}

/// Unorm8 values of one channel's lanes, in u32 lanes.
#[inline(always)]
fn unorm8_lanes(c: &Lanes) -> [u32; STAMP_LANES] {
    let mut out = [0u32; STAMP_LANES];
    for lane in 0..STAMP_LANES {
        out[lane] = unorm8_bits(c[lane]);
    }
    out
}

/// Channel-major unorm8 lanes (each in 0..=255) packed into little-endian RGBA8 pixels.
#[inline(always)]
fn pack_rgba8(c: &[[u32; STAMP_LANES]; 4]) -> [u32; STAMP_LANES] {
    let mut packed = [0u32; STAMP_LANES];
    for lane in 0..STAMP_LANES {
        packed[lane] = c[0][lane] | c[1][lane] << 8 | c[2][lane] << 16 | c[3][lane] << 24;
    }
    packed
}

/// A plane's value at every lane, `c0 + dx·rx + dy·ry` as [`Plane::at`] computes it.
#[inline(always)]
fn plane_lanes(plane: Plane, rx: &Lanes, ry: &Lanes) -> Lanes {
    let mut out = [0.0f32; STAMP_LANES];
    for lane in 0..STAMP_LANES {
        out[lane] = plane.at(rx[lane], ry[lane]);
    }
    out
}
