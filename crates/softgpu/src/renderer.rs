//! The renderer: runs a frame of commands sort-middle. The front end (vertex stage, assembly,
//! culling, clipping, setup, binning) runs in batches of triangles, the back end one 64×64 tile at
//! a time replaying every command in API order; both on one pool of worker threads.

use std::time::Instant;

use rayon::prelude::*;

use crate::backend::{
    clear_tile, finish_bin, shade_stamp, ColorTile, DepthTile, DrawContext, PendingColor, PendingDepth, PendingFills,
    Scratch, TileTargets,
};
use crate::clip::ClipVolume;
use crate::command::{Command, Draw, FragmentStage};
use crate::error::RenderError;
use crate::front_end::{run_front_end_on, BatchBufferPool, BatchOutput};
use crate::raster::rasterize;
use crate::setup::{DepthResolution, PixelBounds, WindowTransform};
use crate::simd::SimdPath;
use crate::state::{ShadeModel, Viewport};
use crate::stats::{FrameStats, PassStats};
use crate::target::{ColorBuffer, DepthBuffer, DepthFormat, Framebuffer, TILE_SIZE};
use crate::texturing::TextureStages;
use crate::vertex::{VaryingLayout, MAX_CLIP_PLANES, MAX_VARYINGS};

/// Fewest triangles per front-end batch.
const MIN_BATCH_TRIANGLES: usize = 512;
/// Most triangles per front-end batch.
const MAX_BATCH_TRIANGLES: usize = 8192;
/// A large draw is split into about this many batches (fewer batches mean fewer bins for each
/// tile to look at, enough of them keep every worker busy).
const BATCHES_PER_DRAW: usize = 64;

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
    /// The front end's output buffers, kept from frame to frame.
    batch_buffers: BatchBufferPool,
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
        Ok(Renderer {
            pool,
            threads,
            measure_stages: false,
            specialized_kernels: true,
            simd: SimdPath::detect(),
            batch_buffers: BatchBufferPool::default(),
        })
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

    /// [`Framebuffer::read_rgba8_top_down_into`] on this renderer's worker threads (bands of rows
    /// in parallel), for callers that read every frame back.
    pub fn read_rgba8_top_down_into(&self, target: &Framebuffer, out: &mut Vec<u8>) -> bool {
        self.pool.install(|| target.read_rgba8_top_down_into(out))
    }

    /// Runs `work` on one of this renderer's worker threads and returns its result. [`Self::render`]
    /// and [`Self::read_rgba8_top_down_into`] called inside it run their parallel phases straight
    /// from that worker: a caller that wraps each whole frame (its CPU work, the render, the
    /// read-back) hands the frame to the pool once, rather than once a phase. Each hand-over from
    /// outside the pool puts the calling thread to sleep and wakes it at the end: a `perf sched`
    /// trace of S4 showed idle gaps of about 60 µs (median) on a core at each phase change.
    /// (The bench's frames: S0 0.93 of the time, S1, S3 and S4 within their noise.)
    pub fn install<R: Send>(&self, work: impl FnOnce() -> R + Send) -> R {
        self.pool.install(work)
    }

    /// Executes `commands` in order on `target` and returns the frame's statistics.
    pub fn render(&self, target: &mut Framebuffer, commands: &[Command<'_>]) -> Result<FrameStats, RenderError> {
        // One job for the whole frame: the serial steps between the front end and the back end
        // run on a worker, so the phases change inside the pool.
        self.pool.install(|| self.render_in_pool(target, commands))
    }

    /// [`Self::render`] on one of the pool's workers.
    fn render_in_pool(&self, target: &mut Framebuffer, commands: &[Command<'_>]) -> Result<FrameStats, RenderError> {
        let start = Instant::now();
        let plan = FramePlan::new(target, commands, self.specialized_kernels, self.simd)?;
        let tiles_x = target.tiles_x();
        let tiles_y = target.tiles_y();
        let tile_count = (tiles_x * tiles_y) as usize;

        // Already on one of the pool's workers: the parallel iterators run on its pool.
        let batch_outputs: Vec<BatchOutput> = plan
            .batches
            .par_iter()
            .with_max_len(1)
            .enumerate()
            .map(|(index, b)| {
                let buffers = self.batch_buffers.take(index);
                run_front_end_on(self.simd, &plan.draws[b.draw], b, (tiles_x, tiles_y), buffers)
            })
            .collect();

        let width = target.width();
        let height = target.height();
        let stencil_bits = target.stencil_bits();
        let tiles = split_tiles(target, tiles_x, tile_count, width, height, stencil_bits);
        let pass_count = plan.pass_names.len();
        // One job per tile (and per batch above): rayon's default split stops at len / 4 items
        // unless a piece is stolen, and a piece runs its items in sequence, so a run of heavy
        // tiles in one piece left the other worker idle for up to a third of S2a's eye pass.
        let tile_results: Vec<TileResult> = tiles
            .into_par_iter()
            .with_max_len(1)
            .enumerate()
            .map(|(index, mut tile)| {
                run_back_end_on(self.simd, &plan, &batch_outputs, index, &mut tile, pass_count, self.measure_stages)
            })
            .collect();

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
        self.batch_buffers.recycle(batch_outputs);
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
pub(crate) struct DrawPlan<'a> {
    pub(crate) draw: Draw<'a>,
    pass: usize,
    pub(crate) layout: VaryingLayout,
    pub(crate) context: DrawContext<'a>,
    pub(crate) transform: WindowTransform,
    pub(crate) clip: ClipVolume,
    pub(crate) raster_bounds: Option<PixelBounds>,
    /// The whole target: the planes' reference point is clamped to it, not to the scissor box,
    /// so the scissor has no side effect on the values of the pixels it keeps (appendix A, rule 2).
    pub(crate) target_bounds: PixelBounds,
    pub(crate) depth_resolution: DepthResolution,
    pub(crate) vertex_count: usize,
}

enum PlannedCommand {
    Pass(usize),
    Clear(crate::command::ClearCommand, usize),
    Draw { draw: usize, batches: std::ops::Range<usize> },
}

/// Consecutive triangles of a draw, set up by one front-end job.
pub(crate) struct Batch {
    pub(crate) draw: usize,
    pub(crate) first: usize,
    pub(crate) count: usize,
}

struct FramePlan<'a> {
    pass_names: Vec<String>,
    commands: Vec<PlannedCommand>,
    draws: Vec<DrawPlan<'a>>,
    batches: Vec<Batch>,
}

impl<'a> FramePlan<'a> {
    fn new(
        target: &Framebuffer,
        commands: &[Command<'a>],
        specialize: bool,
        simd: SimdPath,
    ) -> Result<Self, RenderError> {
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
                    let draw_plan = DrawPlan::new(target, draw, p, index, specialize, simd)?;
                    let triangles = draw.topology.triangle_count(match draw.indices {
                        Some(indices) => indices.len(),
                        None => draw_plan.vertex_count,
                    });
                    let d = plan.draws.len();
                    plan.draws.push(draw_plan);
                    let first_batch = plan.batches.len();
                    let batch_triangles =
                        (triangles / BATCHES_PER_DRAW).clamp(MIN_BATCH_TRIANGLES, MAX_BATCH_TRIANGLES);
                    let mut first = 0;
                    while first < triangles {
                        let count = batch_triangles.min(triangles - first);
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
        simd: SimdPath,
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
            simd,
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

/// How many triangles of a bin ahead of the one drawn [`draw_bin`] prefetches the set-up of.
const PREFETCH_TRIANGLES_AHEAD: usize = 8;
/// How many triangles ahead [`draw_bin`] prefetches the varying planes of (their set-up was
/// prefetched earlier).
const PREFETCH_PLANES_AHEAD: usize = 4;

/// Asks the CPU to bring the cache lines of `value` closer (a hint: no effect on results).
#[inline(always)]
fn prefetch_lines<T: ?Sized>(value: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let start = (value as *const T).cast::<i8>();
        let size = std::mem::size_of_val(value);
        let mut offset = 0;
        while offset < size {
            // SAFETY: a prefetch reads no memory and cannot fault; the address is inside `value`.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(start.wrapping_add(offset)) };
            offset += 64;
        }
        // The last line, when `value` does not start on a line boundary.
        // SAFETY: as above.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(start.wrapping_add(size.saturating_sub(1))) };
    }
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
    for (i, &ti) in bin.iter().enumerate() {
        // A bin's triangles are spread over its batch's arrays (most of S6's cover one stamp):
        // fetch a later triangle's set-up, and a nearer one's planes, while this one is drawn.
        if let Some(&ahead) = bin.get(i + PREFETCH_TRIANGLES_AHEAD) {
            prefetch_lines(&out.triangles[ahead as usize]);
        }
        if let Some(&ahead) = bin.get(i + PREFETCH_PLANES_AHEAD) {
            let first = out.triangles[ahead as usize].varying_planes as usize;
            if let Some(planes) = out.planes.get(first..first + ctx.varyings) {
                prefetch_lines(planes);
            }
        }
        let tri = &out.triangles[ti as usize];
        stamps.clear();
        rasterize(tri, region, |sx, sy, coverage| stamps.push((sx, sy, coverage)));
        for &(sx, sy, coverage) in &stamps {
            shade_stamp(ctx, tri, &out.planes, targets, sx, sy, coverage, scratch, stats);
        }
    }
    finish_bin(ctx, targets, scratch, stats);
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
                    targets.materialize_for(&d.context);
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
