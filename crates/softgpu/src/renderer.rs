//! The renderer: runs a frame of commands sort-middle. The front end (vertex stage, assembly,
//! culling, clipping, setup, binning) runs in batches of triangles, the back end one 64×64 tile at
//! a time replaying every command in API order; both on one pool of worker threads.

use std::time::Instant;

use rayon::prelude::*;

use crate::backend::{
    clear_tile, shade_stamp, ColorTile, DepthTile, DrawContext, PendingColor, PendingDepth, PendingFills, Scratch,
    TileTargets,
};
use crate::clip::{all_finite, ClipVolume, MAX_CLIPPED_VERTICES};
use crate::command::{Command, Draw, FragmentStage};
use crate::error::RenderError;
use crate::raster::rasterize;
use crate::setup::{
    doubled_area, is_culled, is_front_facing, primitive_planes, project, setup_triangle, DepthResolution, PixelBounds,
    Plane, SetupParams, SetupTriangle, WindowTransform, WindowVertex, SUBPIXEL_ONE,
};
use crate::simd::SimdPath;
use crate::state::{ShadeModel, Viewport};
use crate::stats::{FrameStats, PassStats};
use crate::target::{ColorBuffer, DepthBuffer, DepthFormat, Framebuffer, TILE_SIZE};
use crate::texturing::TextureStages;
use crate::vertex::{ShadedVertex, VaryingLayout, MAX_CLIP_PLANES, MAX_VARYINGS};

/// Triangles per front-end batch.
const BATCH_TRIANGLES: usize = 512;

/// Runs frames on a pool of worker threads.
#[derive(Debug)]
pub struct Renderer {
    pool: rayon::ThreadPool,
    threads: usize,
    /// Time the back-end stages (clear, raster, fragment) of every tile: `softgpu stats`.
    measure_stages: bool,
    /// Kernels specialized per draw (depth/stencil-only stamps, fixed blend functions); off runs
    /// every stamp through the general path, for tests that the kernels give the same bits.
    specialized_kernels: bool,
    /// The instruction-set path of the back end.
    simd: SimdPath,
}

impl Renderer {
    /// A renderer with `threads` workers; 0 means one per available core.
    pub fn new(threads: usize) -> Result<Self, RenderError> {
        let threads =
            if threads == 0 { std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1) } else { threads };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("softgpu-worker-{i}"))
            .build()
            .map_err(|e| RenderError::Threads { threads, reason: e.to_string() })?;
        Ok(Renderer { pool, threads, measure_stages: false, specialized_kernels: true, simd: SimdPath::detect() })
    }

    /// Times the back-end stages (clear, raster, fragment: [`crate::stats::StageTimes`]) of every
    /// tile, at the price of two clock reads per stamp; off by default.
    pub fn set_measure_stages(&mut self, measure: bool) {
        self.measure_stages = measure;
    }

    /// The same renderer with the per-draw specialized kernels on (the default) or off. Off, every
    /// stamp takes the general path; buffers come out identical, only `fragments_shaded` and the
    /// texel counts of depth/stencil-only draws differ (the general path shades them).
    #[must_use]
    pub fn with_specialized_kernels(mut self, on: bool) -> Self {
        self.specialized_kernels = on;
        self
    }

    /// The same renderer with the back end on instruction-set path `path`, or on the fastest
    /// supported one below it when this CPU lacks it. Every path gives the same bits.
    #[must_use]
    pub fn with_simd_path(mut self, path: SimdPath) -> Self {
        self.simd =
            SimdPath::ALL.into_iter().filter(|p| *p <= path && p.is_supported()).max().unwrap_or(SimdPath::Scalar);
        self
    }

    /// The back end's instruction-set path.
    pub fn simd_path(&self) -> SimdPath {
        self.simd
    }

    /// Number of worker threads.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Executes `commands` in order on `target` and returns the frame's statistics.
    pub fn render(&self, target: &mut Framebuffer, commands: &[Command<'_>]) -> Result<FrameStats, RenderError> {
        let start = Instant::now();
        let plan = FramePlan::new(target, commands, self.specialized_kernels)?;
        let tiles_x = target.tiles_x();
        let tiles_y = target.tiles_y();
        let tile_count = (tiles_x * tiles_y) as usize;

        let batch_outputs: Vec<BatchOutput> =
            self.pool.install(|| plan.batches.par_iter().map(|b| run_front_end(&plan, b, tiles_x, tiles_y)).collect());

        let width = target.width();
        let height = target.height();
        let stencil_bits = target.stencil_bits();
        let tiles = split_tiles(target, tiles_x, tile_count, width, height, stencil_bits);
        let pass_count = plan.pass_names.len();
        let tile_results: Vec<TileResult> = self.pool.install(|| {
            tiles
                .into_par_iter()
                .enumerate()
                .map(|(index, mut tile)| {
                    run_back_end_on(self.simd, &plan, &batch_outputs, index, &mut tile, pass_count, self.measure_stages)
                })
                .collect()
        });

        let mut passes: Vec<PassStats> = plan.pass_names.iter().map(|n| PassStats::named(n)).collect();
        for out in &batch_outputs {
            passes[plan.draws[out.draw].pass].accumulate(&out.stats);
        }
        let mut tiles_per_worker = vec![0u64; self.threads];
        for r in &tile_results {
            for (p, s) in passes.iter_mut().zip(&r.passes) {
                p.accumulate(s);
            }
            if let Some(w) = tiles_per_worker.get_mut(r.worker) {
                *w += 1;
            }
        }
        Ok(FrameStats {
            threads: self.threads,
            tiles_per_worker,
            passes,
            wall_ms: start.elapsed().as_secs_f64() * 1000.0,
            stages_measured: self.measure_stages,
        })
    }
}

/// A draw resolved against the target.
struct DrawPlan<'a> {
    draw: Draw<'a>,
    pass: usize,
    layout: VaryingLayout,
    context: DrawContext<'a>,
    transform: WindowTransform,
    clip: ClipVolume,
    raster_bounds: Option<PixelBounds>,
    /// The whole target: the planes' reference point is clamped to it, not to the scissor box,
    /// so the scissor has no side effect on the values of the pixels it keeps (appendix A, rule 2).
    target_bounds: PixelBounds,
    depth_resolution: DepthResolution,
    vertex_count: usize,
}

enum PlannedCommand {
    Pass(usize),
    Clear(crate::command::ClearCommand, usize),
    Draw { draw: usize, batches: std::ops::Range<usize> },
}

struct Batch {
    draw: usize,
    first: usize,
    count: usize,
}

struct FramePlan<'a> {
    pass_names: Vec<String>,
    commands: Vec<PlannedCommand>,
    draws: Vec<DrawPlan<'a>>,
    batches: Vec<Batch>,
}

impl<'a> FramePlan<'a> {
    fn new(target: &Framebuffer, commands: &[Command<'a>], specialize: bool) -> Result<Self, RenderError> {
        let mut plan =
            FramePlan { pass_names: Vec::new(), commands: Vec::new(), draws: Vec::new(), batches: Vec::new() };
        let mut pass = None;
        let current_pass = |plan: &mut FramePlan<'a>, pass: &mut Option<usize>| -> usize {
            *pass.get_or_insert_with(|| {
                plan.pass_names.push("default".to_string());
                plan.pass_names.len() - 1
            })
        };
        for (index, command) in commands.iter().enumerate() {
            match command {
                Command::Pass(name) => {
                    plan.pass_names.push(name.to_string());
                    pass = Some(plan.pass_names.len() - 1);
                    plan.commands.push(PlannedCommand::Pass(plan.pass_names.len() - 1));
                }
                Command::Clear(clear) => {
                    let p = current_pass(&mut plan, &mut pass);
                    plan.commands.push(PlannedCommand::Clear(*clear, p));
                }
                Command::Draw(draw) => {
                    let p = current_pass(&mut plan, &mut pass);
                    let draw_plan = DrawPlan::new(target, draw, p, index, specialize)?;
                    let triangles = draw.topology.triangle_count(match draw.indices {
                        Some(indices) => indices.len(),
                        None => draw_plan.vertex_count,
                    });
                    let d = plan.draws.len();
                    plan.draws.push(draw_plan);
                    let first_batch = plan.batches.len();
                    let mut first = 0;
                    while first < triangles {
                        let count = BATCH_TRIANGLES.min(triangles - first);
                        plan.batches.push(Batch { draw: d, first, count });
                        first += count;
                    }
                    plan.commands.push(PlannedCommand::Draw { draw: d, batches: first_batch..plan.batches.len() });
                }
            }
        }
        Ok(plan)
    }
}

impl<'a> DrawPlan<'a> {
    fn new(
        target: &Framebuffer,
        draw: &Draw<'a>,
        pass: usize,
        index: usize,
        specialize: bool,
    ) -> Result<Self, RenderError> {
        let invalid = |reason: String| RenderError::InvalidDraw { draw: index, reason };
        let layout = draw.vertex_program.layout();
        if layout.count > MAX_VARYINGS {
            return Err(invalid(format!("vertex program writes {} varyings, at most {MAX_VARYINGS}", layout.count)));
        }
        if layout.color_components > layout.count {
            return Err(invalid(format!(
                "vertex program declares {} colour components but only {} varyings",
                layout.color_components, layout.count
            )));
        }
        if let Some(back) = layout.back_colors {
            if back + layout.color_components > layout.count {
                return Err(invalid(format!("back colours at {back} exceed the {} varyings", layout.count)));
            }
        }
        if layout.clip_distances > MAX_CLIP_PLANES {
            return Err(invalid(format!(
                "{} clip distances requested, at most {MAX_CLIP_PLANES}",
                layout.clip_distances
            )));
        }
        if let FragmentStage::Textured(TextureStages { register_combiners: Some(rc), .. }) = draw.fragment {
            crate::register_combiners::validate(&rc.state)
                .map_err(|e| invalid(format!("invalid register combiners: {e}")))?;
        }
        let fragment_varyings = match draw.fragment {
            FragmentStage::Color => 4,
            FragmentStage::Textured(t) => t.varyings_read(),
            FragmentStage::Program(p) => p.varyings_read(),
        };
        if fragment_varyings > layout.count {
            return Err(invalid(format!(
                "fragment stage reads {fragment_varyings} varyings but the vertex stage writes {}",
                layout.count
            )));
        }
        let state = draw.state;
        let viewport = state.viewport.unwrap_or_else(|| Viewport::full(target.width(), target.height()));
        let vp_values =
            [viewport.x, viewport.y, viewport.width, viewport.height, viewport.depth_near, viewport.depth_far];
        if vp_values.iter().any(|v| !v.is_finite()) || viewport.width < 0.0 || viewport.height < 0.0 {
            return Err(invalid(format!("invalid viewport {viewport:?}")));
        }
        let transform = WindowTransform::new(&viewport, state.depth_clamp);
        let (fw, fh) = (target.width() as i32, target.height() as i32);
        let target_bounds = PixelBounds { min_x: 0, min_y: 0, max_x: fw - 1, max_y: fh - 1 };
        let mut raster_bounds = Some(target_bounds);
        if let Some(s) = state.scissor {
            let scissor = PixelBounds {
                min_x: s.x,
                min_y: s.y,
                max_x: s.x.saturating_add(s.width.min(i32::MAX as u32) as i32) - 1,
                max_y: s.y.saturating_add(s.height.min(i32::MAX as u32) as i32) - 1,
            };
            raster_bounds = raster_bounds.and_then(|b| b.intersect(&scissor));
        }
        let flat =
            if state.shade_model == ShadeModel::Flat { layout.color_components.min(fragment_varyings) } else { 0 };
        let context = DrawContext::new(
            state,
            draw.fragment,
            fragment_varyings,
            flat,
            (transform.z_min, transform.z_max),
            (target.color.is_some(), target.depth.is_some(), target.stencil.is_some()),
            specialize,
        );
        let depth_resolution = match target.depth_format() {
            Some(DepthFormat::D32F) => DepthResolution::Float,
            _ => DepthResolution::Fixed(24),
        };
        Ok(DrawPlan {
            draw: *draw,
            pass,
            layout,
            context,
            transform,
            clip: ClipVolume::new(
                (transform.cx, transform.cy),
                (transform.hw, transform.hh),
                state.depth_clamp,
                layout.clip_distances,
                layout.count,
            ),
            raster_bounds,
            target_bounds,
            depth_resolution,
            vertex_count: draw.attributes.len(),
        })
    }
}

/// What one front-end batch produced.
struct BatchOutput {
    draw: usize,
    triangles: Vec<SetupTriangle>,
    planes: Vec<Plane>,
    /// Per tile, the indices of `triangles` that touch it, in submission order.
    bins: Vec<Vec<u32>>,
    stats: PassStats,
}

/// A small direct-mapped cache of shaded vertices.
struct VertexCache {
    keys: [u32; 32],
    values: Box<[ShadedVertex; 32]>,
}

impl VertexCache {
    fn new() -> Self {
        VertexCache { keys: [u32::MAX; 32], values: Box::new([ShadedVertex::default(); 32]) }
    }

    #[inline]
    fn get(&mut self, plan: &DrawPlan<'_>, index: u32) -> ShadedVertex {
        let slot = (index % 32) as usize;
        if self.keys[slot] != index {
            let mut v = ShadedVertex::default();
            plan.draw.vertex_program.shade(plan.draw.attributes, index as usize, &mut v);
            self.values[slot] = v;
            self.keys[slot] = index;
        }
        self.values[slot]
    }
}

fn run_front_end(plan: &FramePlan<'_>, batch: &Batch, tiles_x: u32, tiles_y: u32) -> BatchOutput {
    let start = Instant::now();
    let d = &plan.draws[batch.draw];
    let mut out = BatchOutput {
        draw: batch.draw,
        triangles: Vec::new(),
        planes: Vec::new(),
        bins: (0..tiles_x * tiles_y).map(|_| Vec::new()).collect(),
        stats: PassStats::default(),
    };
    out.stats.primitives_submitted = batch.count as u64;
    let Some(raster_bounds) = d.raster_bounds else {
        return out;
    };
    let layout = d.layout;
    let params = SetupParams {
        raster_bounds,
        polygon_offset: &d.draw.state.polygon_offset,
        depth_resolution: d.depth_resolution,
        varyings: d.context.varyings,
        flat: d.context.flat,
    };
    let flat_shading = d.draw.state.shade_model == ShadeModel::Flat;
    let mut cache = VertexCache::new();
    let mut polygon = [ShadedVertex::default(); MAX_CLIPPED_VERTICES];
    let mut window = [WindowVertex::default(); MAX_CLIPPED_VERTICES];

    for t in batch.first..batch.first + batch.count {
        let positions = d.draw.topology.triangle(t);
        let mut ids = [0u32; 3];
        let mut valid = true;
        for (k, &p) in positions.iter().enumerate() {
            let id = match d.draw.indices {
                Some(indices) => indices[p],
                None => p as u32,
            };
            valid &= (id as usize) < d.vertex_count;
            ids[k] = id;
        }
        if !valid {
            out.stats.primitives_dropped += 1;
            continue;
        }
        let mut tri = [cache.get(d, ids[0]), cache.get(d, ids[1]), cache.get(d, ids[2])];
        if !all_finite(&tri) {
            out.stats.primitives_dropped += 1;
            continue;
        }
        if flat_shading {
            // The provoking vertex (the last) gives every colour of the triangle (2.14.7).
            let provoking = tri[2];
            for v in &mut tri[..2] {
                let cc = layout.color_components;
                v.varyings[..cc].copy_from_slice(&provoking.varyings[..cc]);
                if let Some(b) = layout.back_colors {
                    v.varyings[b..b + cc].copy_from_slice(&provoking.varyings[b..b + cc]);
                }
            }
        }
        let Some(crossing) = d.clip.classify(&tri) else {
            out.stats.primitives_culled += 1;
            continue;
        };
        let n = if crossing == 0 {
            polygon[..3].copy_from_slice(&tri);
            3
        } else {
            out.stats.primitives_clipped += 1;
            d.clip.clip(&tri, crossing, &mut polygon)
        };
        if n < 3 {
            out.stats.primitives_culled += 1;
            continue;
        }
        let mut projected = true;
        for k in 0..n {
            match project(&polygon[k], &d.transform) {
                Some(w) => window[k] = w,
                None => projected = false,
            }
        }
        if !projected {
            out.stats.primitives_dropped += 1;
            continue;
        }
        let mut area = 0i64;
        for k in 1..n - 1 {
            area += doubled_area(&window[0], &window[k], &window[k + 1]);
        }
        if area == 0 {
            out.stats.primitives_culled += 1;
            continue;
        }
        let front_facing = is_front_facing(area, d.draw.state.front_face);
        if is_culled(d.draw.state.cull, front_facing) {
            out.stats.primitives_culled += 1;
            continue;
        }
        if !front_facing {
            if let Some(b) = layout.back_colors {
                let cc = layout.color_components;
                for v in &mut tri {
                    let back: [f32; MAX_VARYINGS] = v.varyings;
                    v.varyings[..cc].copy_from_slice(&back[b..b + cc]);
                }
            }
        }
        let window_z: [f32; MAX_CLIPPED_VERTICES] = std::array::from_fn(|k| if k < n { window[k].z } else { 0.0 });
        // Planes are referenced to the middle of the part of the polygon's bounds inside the
        // target, so that f32 evaluation stays precise even for polygons reaching into the guard
        // band. The target, not the scissor box: a scissor must not change the kept pixels.
        let (mut lo_x, mut lo_y, mut hi_x, mut hi_y) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
        for w in &window[..n] {
            lo_x = lo_x.min(w.xf);
            lo_y = lo_y.min(w.yf);
            hi_x = hi_x.max(w.xf);
            hi_y = hi_y.max(w.yf);
        }
        let tb = &d.target_bounds;
        let clamp_x = |x: f32| x.clamp(tb.min_x as f32, tb.max_x as f32 + 1.0);
        let clamp_y = |y: f32| y.clamp(tb.min_y as f32, tb.max_y as f32 + 1.0);
        let reference = ((clamp_x(lo_x) + clamp_x(hi_x)) * 0.5, (clamp_y(lo_y) + clamp_y(hi_y)) * 0.5);
        let Some(planes) = primitive_planes(&tri, &d.transform, reference, &window_z[..n], &params, &mut out.planes)
        else {
            out.stats.primitives_culled += 1;
            continue;
        };
        for k in 1..n - 1 {
            let Some(setup) =
                setup_triangle([&window[0], &window[k], &window[k + 1]], area, front_facing, &raster_bounds, &planes)
            else {
                continue;
            };
            let index = out.triangles.len() as u32;
            bin_triangle(&setup, index, tiles_x, &mut out.bins);
            out.triangles.push(setup);
        }
    }
    out.stats.ms = start.elapsed().as_secs_f64() * 1000.0;
    out.stats.stage_ms.front_end = out.stats.ms;
    out
}

/// Adds a triangle to the bins of the tiles it may cover: tiles inside its bounds that are not
/// wholly outside one of its edges.
fn bin_triangle(tri: &SetupTriangle, index: u32, tiles_x: u32, bins: &mut [Vec<u32>]) {
    let b = tri.bounds;
    let t = TILE_SIZE as i32;
    for ty in b.min_y / t..=b.max_y / t {
        for tx in b.min_x / t..=b.max_x / t {
            // The tile's pixel centres span [x0, x0 + 63] × [y0, y0 + 63].
            let (x0, y0) = (tx * t, ty * t);
            let outside = tri.edges.iter().any(|e| {
                let c = e.at_pixel_center(x0, y0);
                let span = (t as i64 - 1) * SUBPIXEL_ONE;
                c + (e.a * span).max(0) + (e.b * span).max(0) < 0
            });
            if !outside {
                bins[(ty as u32 * tiles_x + tx as u32) as usize].push(index);
            }
        }
    }
}

struct TileResult {
    worker: usize,
    passes: Vec<PassStats>,
}

fn split_tiles(
    target: &mut Framebuffer,
    tiles_x: u32,
    tile_count: usize,
    width: u32,
    height: u32,
    stencil_bits: u32,
) -> Vec<TileTargets<'_>> {
    type Color<'t> = Option<(ColorTile<'t>, PendingColor<'t>)>;
    type Depth<'t> = Option<(DepthTile<'t>, PendingDepth<'t>)>;
    let mut colors: Vec<Color<'_>> = match target.color.as_mut() {
        Some(ColorBuffer::Rgba8(s)) => {
            s.lazy_tiles_mut().map(|(t, f)| Some((ColorTile::Rgba8(t), PendingColor::Rgba8(f)))).collect()
        }
        Some(ColorBuffer::Rgba32F(s)) => {
            s.lazy_tiles_mut().map(|(t, f)| Some((ColorTile::Rgba32F(t), PendingColor::Rgba32F(f)))).collect()
        }
        None => (0..tile_count).map(|_| None).collect(),
    };
    let mut depths: Vec<Depth<'_>> = match target.depth.as_mut() {
        Some(DepthBuffer::D24(s)) => {
            s.lazy_tiles_mut().map(|(t, f)| Some((DepthTile::D24(t), PendingDepth::D24(f)))).collect()
        }
        Some(DepthBuffer::D32F(s)) => {
            s.lazy_tiles_mut().map(|(t, f)| Some((DepthTile::D32F(t), PendingDepth::D32F(f)))).collect()
        }
        None => (0..tile_count).map(|_| None).collect(),
    };
    let mut stencils: Vec<Option<(&mut [u32], &mut Option<u32>)>> = match target.stencil.as_mut() {
        Some(s) => s.lazy_tiles_mut().map(Some).collect(),
        None => (0..tile_count).map(|_| None).collect(),
    };
    let mut tiles = Vec::with_capacity(tile_count);
    for index in 0..tile_count {
        let tx = index as u32 % tiles_x;
        let ty = index as u32 / tiles_x;
        let x = (tx * TILE_SIZE) as i32;
        let y = (ty * TILE_SIZE) as i32;
        let (color, pending_color) = colors[index].take().unzip();
        let (depth, pending_depth) = depths[index].take().unzip();
        let (stencil, pending_stencil) = stencils[index].take().unzip();
        tiles.push(TileTargets {
            x,
            y,
            bounds: PixelBounds {
                min_x: x,
                min_y: y,
                max_x: (x + TILE_SIZE as i32).min(width as i32) - 1,
                max_y: (y + TILE_SIZE as i32).min(height as i32) - 1,
            },
            color,
            depth,
            stencil,
            stencil_bits,
            pending: PendingFills { color: pending_color, depth: pending_depth, stencil: pending_stencil },
        });
    }
    tiles
}

/// Rasterizes and shades one bin of triangles in a tile.
#[inline(always)]
fn draw_bin(
    ctx: &DrawContext<'_>,
    out: &BatchOutput,
    bin: &[u32],
    region: &PixelBounds,
    targets: &mut TileTargets<'_>,
    scratch: &mut Scratch,
    stats: &mut PassStats,
) {
    // Coverage first, into a list, then the stamps: shade_stamp is inlined here (in the back
    // end's SIMD path), not in a closure compiled for the baseline target.
    let mut stamps = std::mem::take(&mut scratch.stamps);
    for &ti in bin {
        let tri = &out.triangles[ti as usize];
        stamps.clear();
        rasterize(tri, region, |sx, sy, coverage| stamps.push((sx, sy, coverage)));
        for &(sx, sy, coverage) in &stamps {
            shade_stamp(ctx, tri, &out.planes, targets, sx, sy, coverage, scratch, stats);
        }
    }
    scratch.stamps = stamps;
}

/// [`run_back_end`] compiled for instruction-set path `path` (supported by this CPU).
fn run_back_end_on(
    path: SimdPath,
    plan: &FramePlan<'_>,
    batches: &[BatchOutput],
    tile: usize,
    targets: &mut TileTargets<'_>,
    pass_count: usize,
    measure_stages: bool,
) -> TileResult {
    match path {
        // SAFETY: `Renderer` only selects paths that `SimdPath::is_supported` confirmed.
        #[cfg(target_arch = "x86_64")]
        SimdPath::Avx512 => unsafe { run_back_end_avx512(plan, batches, tile, targets, pass_count, measure_stages) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        SimdPath::Avx2 => unsafe { run_back_end_avx2(plan, batches, tile, targets, pass_count, measure_stages) },
        _ => run_back_end(plan, batches, tile, targets, pass_count, measure_stages),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn run_back_end_avx2(
    plan: &FramePlan<'_>,
    batches: &[BatchOutput],
    tile: usize,
    targets: &mut TileTargets<'_>,
    pass_count: usize,
    measure_stages: bool,
) -> TileResult {
    run_back_end(plan, batches, tile, targets, pass_count, measure_stages)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn run_back_end_avx512(
    plan: &FramePlan<'_>,
    batches: &[BatchOutput],
    tile: usize,
    targets: &mut TileTargets<'_>,
    pass_count: usize,
    measure_stages: bool,
) -> TileResult {
    run_back_end(plan, batches, tile, targets, pass_count, measure_stages)
}

/// The back end of one tile: every command in API order.
#[inline(always)]
fn run_back_end(
    plan: &FramePlan<'_>,
    batches: &[BatchOutput],
    tile: usize,
    targets: &mut TileTargets<'_>,
    pass_count: usize,
    measure_stages: bool,
) -> TileResult {
    let mut passes = vec![PassStats::default(); pass_count];
    let mut scratch = Scratch::new();
    let mut current = 0usize;
    let mut started = Instant::now();
    let region = targets.bounds;
    for command in &plan.commands {
        match command {
            PlannedCommand::Pass(p) => {
                if pass_count > 0 {
                    passes[current].ms += started.elapsed().as_secs_f64() * 1000.0;
                }
                started = Instant::now();
                current = *p;
            }
            PlannedCommand::Clear(clear, p) => {
                current = *p;
                let stats = &mut passes[current];
                let mut ms = 0.0;
                crate::measure::timed(measure_stages, &mut ms, || clear_tile(clear, targets, stats));
                stats.stage_ms.clear += ms;
            }
            PlannedCommand::Draw { draw, batches: range } => {
                let d = &plan.draws[*draw];
                current = d.pass;
                let stats = &mut passes[current];
                let fetches = crate::measure::fetch_snapshot(stats);
                for out in &batches[range.clone()] {
                    let bin = &out.bins[tile];
                    if bin.is_empty() {
                        continue;
                    }
                    targets.materialize();
                    if measure_stages {
                        let (tris, planes) = (&out.triangles, &out.planes);
                        crate::measure::draw_bin_timed(
                            &d.context,
                            tris,
                            planes,
                            bin,
                            &region,
                            targets,
                            &mut scratch,
                            stats,
                        );
                    } else {
                        draw_bin(&d.context, out, bin, &region, targets, &mut scratch, stats);
                    }
                }
                crate::measure::add_texture_bytes(&d.context.fragment, &fetches, stats);
            }
        }
    }
    if pass_count > 0 {
        passes[current].ms += started.elapsed().as_secs_f64() * 1000.0;
    }
    TileResult { worker: rayon::current_thread_index().unwrap_or(0), passes }
}
