//! The per-tile back end: for each covered 4×4 stamp, depth, interpolation, the fragment stage and
//! the fragment operations in GL order (4.1): alpha test, stencil, depth, blending, masks.
//!
//! Early depth/stencil runs before the fragment stage whenever the result cannot change (no alpha
//! test, no discarding program); otherwise the tests run after it.

use crate::blend::{blend_f32, blend_rgba8};
use crate::color::unorm8_from_f32;
use crate::command::{ClearCommand, FragmentStage};
use crate::depth::{d24_from_clear, d24_from_depth};
use crate::fragment::{FragmentOutput, FragmentStamp, Lanes, STAMP_LANES};
use crate::setup::{PixelBounds, Plane, SetupTriangle};
use crate::state::{RenderState, StencilFaceState, StencilOperation};
use crate::stats::PassStats;
use crate::stencil;
use crate::target::{LANE_XY, TILE_SIZE};
use crate::vertex::MAX_VARYINGS;

/// Lane x offsets within a stamp, as floats.
const LANE_X: [f32; STAMP_LANES] = {
    let mut t = [0.0; STAMP_LANES];
    let mut i = 0;
    while i < STAMP_LANES {
        t[i] = LANE_XY[i].0 as f32;
        i += 1;
    }
    t
};
/// Lane y offsets within a stamp, as floats.
const LANE_Y: [f32; STAMP_LANES] = {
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
}

impl Scratch {
    pub fn new() -> Self {
        Scratch { varyings: Box::new([[0.0; STAMP_LANES]; MAX_VARYINGS]) }
    }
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
}

/// Per-draw constants the back end needs, resolved once per frame.
pub(crate) struct DrawContext<'a> {
    pub state: RenderState,
    pub fragment: FragmentStage<'a>,
    /// Varyings interpolated per fragment.
    pub varyings: usize,
    /// Leading varyings that are flat (not divided by w).
    pub flat: usize,
    pub z_min: f32,
    pub z_max: f32,
    pub blend_constant: [u8; 4],
    /// Depth/stencil may run before the fragment stage.
    pub early_tests: bool,
    pub stencil_enabled: bool,
    pub depth_enabled: bool,
}

impl<'a> DrawContext<'a> {
    pub fn new(
        state: RenderState,
        fragment: FragmentStage<'a>,
        varyings: usize,
        flat: usize,
        z_range: (f32, f32),
        targets: (bool, bool),
    ) -> Self {
        let discards = match fragment {
            FragmentStage::Color => false,
            FragmentStage::Program(p) => p.may_discard(),
        };
        let (has_depth, has_stencil) = targets;
        DrawContext {
            state,
            fragment,
            varyings,
            flat,
            z_min: z_range.0,
            z_max: z_range.1,
            blend_constant: crate::blend::constant_unorm8(&state.blend),
            early_tests: !state.alpha_test.enabled && !discards,
            stencil_enabled: state.stencil.enabled && has_stencil,
            depth_enabled: state.depth.test_enabled && has_depth,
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
    // A clear of the whole tile storage (the padding outside the target included) is a fill.
    let whole_tile = region.min_x == tx
        && region.min_y == ty
        && region.max_x - tx + 1 >= TILE_SIZE as i32
        && region.max_y - ty + 1 >= TILE_SIZE as i32;
    if whole_tile {
        // Fast fills for the unmasked parts of the clear; the rest goes the general way.
        let mut rest = *clear;
        if let (Some(ColorTile::Rgba8(px)), Some(c)) = (t.color.as_mut(), clear.color) {
            if mask == [true; 4] {
                px.fill(c.map(unorm8_from_f32));
                stats.bytes_written += pixels * 4;
                rest.color = None;
            }
        }
        if let (Some(DepthTile::D24(d)), Some(z)) = (t.depth.as_mut(), clear.depth) {
            d.fill(d24_from_clear(z));
            stats.bytes_written += pixels * 4;
            rest.depth = None;
        }
        if let (Some(s), Some(value)) = (t.stencil.as_mut(), clear.stencil) {
            let max = stencil::max_value(t.stencil_bits);
            if clear.stencil_write_mask & max == max {
                s.fill(value & max);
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

fn stencil_bytes(bits: u32) -> u64 {
    match bits {
        0 => 0,
        1..=8 => 1,
        9..=16 => 2,
        _ => 4,
    }
}

/// Processes one covered stamp of a triangle.
#[allow(clippy::too_many_arguments)]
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
    let mut z = [0.0f32; STAMP_LANES];
    for lane in 0..STAMP_LANES {
        z[lane] = tri.z.at(rx[lane], ry[lane]).max(ctx.z_min).min(ctx.z_max);
    }

    let face = if tri.front_facing { &ctx.state.stencil.front } else { &ctx.state.stencil.back };
    let mut live = coverage;
    if ctx.early_tests {
        live = depth_stencil(ctx, face, t, base, &z, live, stats);
        stats.fragments_early_rejected += (coverage.count_ones() - live.count_ones()) as u64;
        if live == 0 {
            return;
        }
    }

    // Interpolate and run the fragment stage.
    let varyings = &mut *scratch.varyings;
    let mut w = [0.0f32; STAMP_LANES];
    for lane in 0..STAMP_LANES {
        w[lane] = 1.0 / tri.inv_w.at(rx[lane], ry[lane]);
    }
    let vary = &planes[tri.varying_planes as usize..tri.varying_planes as usize + ctx.varyings];
    for (k, plane) in vary.iter().enumerate() {
        let out = &mut varyings[k];
        if k < ctx.flat {
            *out = [plane.c0; STAMP_LANES];
        } else {
            for lane in 0..STAMP_LANES {
                out[lane] = plane.at(rx[lane], ry[lane]) * w[lane];
            }
        }
    }
    stats.fragments_shaded += live.count_ones() as u64;
    let mut output = FragmentOutput::default();
    match ctx.fragment {
        FragmentStage::Color => {
            output.color.copy_from_slice(&varyings[..4]);
        }
        FragmentStage::Program(program) => {
            let stamp = FragmentStamp {
                x: sx,
                y: sy,
                coverage: live,
                front_facing: tri.front_facing,
                varyings: &varyings[..ctx.varyings],
                depth: &z,
            };
            program.shade(&stamp, &mut output);
        }
    }

    if !ctx.early_tests {
        let before = live;
        live &= !output.discard;
        if ctx.state.alpha_test.enabled {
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
    write_color(ctx, t, base, &output.color, live, stats);
}

/// The depth test of a whole stamp against a D24 buffer without stencil: converts all lanes,
/// compares them in one loop per function (monomorphized), and writes the passing lanes.
#[inline(always)]
fn depth_test_d24(
    compare: crate::state::CompareFunction,
    write: bool,
    z: &Lanes,
    stored: &mut [u32; STAMP_LANES],
    mask: u16,
) -> u16 {
    use crate::state::CompareFunction as F;
    #[inline(always)]
    fn run(z: &Lanes, stored: &mut [u32; STAMP_LANES], mask: u16, write: bool, test: impl Fn(u32, u32) -> bool) -> u16 {
        let mut incoming = [0u32; STAMP_LANES];
        for lane in 0..STAMP_LANES {
            incoming[lane] = d24_from_depth(z[lane]);
        }
        let mut pass = 0u16;
        for lane in 0..STAMP_LANES {
            pass |= (test(incoming[lane], stored[lane]) as u16) << lane;
        }
        pass &= mask;
        if write {
            for lane in 0..STAMP_LANES {
                if pass & (1 << lane) != 0 {
                    stored[lane] = incoming[lane];
                }
            }
        }
        pass
    }
    match compare {
        F::Never => 0,
        F::Less => run(z, stored, mask, write, |a, b| a < b),
        F::Equal => run(z, stored, mask, write, |a, b| a == b),
        F::LessEqual => run(z, stored, mask, write, |a, b| a <= b),
        F::Greater => run(z, stored, mask, write, |a, b| a > b),
        F::NotEqual => run(z, stored, mask, write, |a, b| a != b),
        F::GreaterEqual => run(z, stored, mask, write, |a, b| a >= b),
        F::Always => run(z, stored, mask, write, |_, _| true),
    }
}

/// The stencil and depth tests with their updates; returns the lanes that pass both.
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
    if !ctx.stencil_enabled {
        if let Some(DepthTile::D24(d)) = t.depth.as_mut() {
            let stored: &mut [u32; STAMP_LANES] = (&mut d[base..base + STAMP_LANES]).try_into().unwrap();
            let write = ctx.state.depth.write_enabled;
            let pass = depth_test_d24(ctx.state.depth.compare, write, z, stored, mask);
            stats.bytes_read += mask.count_ones() as u64 * 4;
            if write {
                stats.bytes_written += pass.count_ones() as u64 * 4;
            }
            stats.depth_fail += (mask.count_ones() - pass.count_ones()) as u64;
            return pass;
        }
    }
    let bits = t.stencil_bits;
    let stencil_write_mask = face.write_mask & stencil::max_value(bits);
    let writes = |op: StencilOperation| op != StencilOperation::Keep && stencil_write_mask != 0;
    let depth_state = ctx.state.depth;
    let mut pass = 0u16;
    let mut m = mask;
    while m != 0 {
        let lane = m.trailing_zeros() as usize;
        m &= m - 1;
        let i = base + lane;
        let stored_stencil = match (&t.stencil, ctx.stencil_enabled) {
            (Some(s), true) => {
                stats.bytes_read += stencil_bytes(bits);
                Some(s[i])
            }
            _ => None,
        };
        let mut op = StencilOperation::Keep;
        let mut lane_passes = true;
        if let Some(value) = stored_stencil {
            if !stencil::test(face, value, bits) {
                stats.stencil_fail += 1;
                op = face.fail_op;
                lane_passes = false;
            }
        }
        if lane_passes {
            let depth_pass = if ctx.depth_enabled {
                stats.bytes_read += 4;
                match t.depth.as_mut() {
                    Some(DepthTile::D24(d)) => {
                        let incoming = d24_from_depth(z[lane]);
                        let ok = depth_state.compare.test(incoming, d[i]);
                        if ok && depth_state.write_enabled {
                            d[i] = incoming;
                            stats.bytes_written += 4;
                        }
                        ok
                    }
                    Some(DepthTile::D32F(d)) => {
                        let ok = depth_state.compare.test(z[lane], d[i]);
                        if ok && depth_state.write_enabled {
                            d[i] = z[lane];
                            stats.bytes_written += 4;
                        }
                        ok
                    }
                    None => true,
                }
            } else {
                true
            };
            if depth_pass {
                op = face.pass_op;
            } else {
                stats.depth_fail += 1;
                op = face.depth_fail_op;
                lane_passes = false;
            }
        }
        if let (Some(value), Some(s)) = (stored_stencil, t.stencil.as_mut()) {
            if writes(op) {
                s[i] = stencil::update(op, value, face, bits);
                stats.stencil_writes += 1;
                stats.bytes_written += stencil_bytes(bits);
            }
        }
        if lane_passes {
            pass |= 1 << lane;
        }
    }
    pass
}

/// Blending and the colour mask.
fn write_color(
    ctx: &DrawContext<'_>,
    t: &mut TileTargets<'_>,
    base: usize,
    color: &[Lanes; 4],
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
    let mut m = live;
    let n = live.count_ones() as u64;
    match target {
        ColorTile::Rgba8(px) if !blend.enabled && mask == [true; 4] => {
            let mut converted = [[0u8; 4]; STAMP_LANES];
            for (lane, c) in converted.iter_mut().enumerate() {
                for ch in 0..4 {
                    c[ch] = unorm8_from_f32(color[ch][lane]);
                }
            }
            let out: &mut [[u8; 4]; STAMP_LANES] = (&mut px[base..base + STAMP_LANES]).try_into().unwrap();
            if live == 0xffff {
                *out = converted;
            } else {
                for lane in 0..STAMP_LANES {
                    if live & (1 << lane) != 0 {
                        out[lane] = converted[lane];
                    }
                }
            }
            stats.bytes_written += n * 4;
        }
        ColorTile::Rgba8(px) => {
            while m != 0 {
                let lane = m.trailing_zeros() as usize;
                m &= m - 1;
                let i = base + lane;
                let src = [
                    unorm8_from_f32(color[0][lane]),
                    unorm8_from_f32(color[1][lane]),
                    unorm8_from_f32(color[2][lane]),
                    unorm8_from_f32(color[3][lane]),
                ];
                let dst = px[i];
                let out = if blend.enabled { blend_rgba8(blend, src, dst, ctx.blend_constant) } else { src };
                for ch in 0..4 {
                    if mask[ch] {
                        px[i][ch] = out[ch];
                    }
                }
            }
            stats.bytes_written += n * 4;
            if blend.enabled || !mask.iter().all(|&m| m) {
                stats.bytes_read += n * 4;
            }
        }
        ColorTile::Rgba32F(px) => {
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
        }
    }
    if blend.enabled {
        stats.blended_writes += n;
    }
}
