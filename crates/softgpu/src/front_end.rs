//! The front end of one batch of a draw's triangles: vertices shaded once per chunk, assembly,
//! clipping, projection, culling, attribute planes, edge set-up and binning to tiles.
//!
//! A batch is processed in chunks of [`CHUNK_TRIANGLES`]: first every distinct vertex of the
//! chunk is shaded once, classified against the clip volume (an outcode) and projected; then each
//! triangle combines its vertices' outcodes and window positions, and only triangles that cross a
//! clip plane copy vertices and clip. Attribute planes are built only for primitives that keep a
//! triangle with pixel centres in the raster bounds. The per-vertex work is the same arithmetic,
//! in the same order, as the per-triangle work it replaces, so the bits are the same.

use std::cell::RefCell;
use std::ops::{Index, Range};
use std::sync::{Mutex, PoisonError};
use std::time::Instant;

use crate::clip::MAX_CLIPPED_VERTICES;
use crate::renderer::{Batch, DrawPlan};
use crate::setup::{
    doubled_area, is_culled, is_front_facing, project, triangle_coverage, Plane, PrimitiveBasis, SetupParams,
    SetupTriangle, TriangleCoverage, WindowVertex, SUBPIXEL_ONE,
};
use crate::simd::SimdPath;
use crate::state::ShadeModel;
use crate::stats::PassStats;
use crate::target::TILE_SIZE;
use crate::vertex::{ShadedVertex, MAX_VARYINGS};

/// Triangles whose distinct vertices are shaded together.
const CHUNK_TRIANGLES: usize = 512;
/// Slots of the table from vertex index to a chunk's shaded vertex (index modulo the slots: a
/// chunk's indices usually span fewer, so they never collide; a collision shades a vertex twice).
const VERTEX_SLOTS: usize = 2048;
/// Outcode bit of a vertex with a non-finite clip coordinate (a clip volume has at most
/// 6 + `MAX_CLIP_PLANES` planes, well below this bit).
const NOT_FINITE: u32 = 1 << 31;
/// Chunk-local vertex of a triangle with an index outside the vertex arrays.
const INVALID_VERTEX: u32 = u32::MAX;

/// What one front-end batch produced.
pub(crate) struct BatchOutput {
    pub(crate) draw: usize,
    pub(crate) triangles: Vec<SetupTriangle>,
    pub(crate) planes: Vec<Plane>,
    /// Per tile, the indices of `triangles` that touch it, in submission order.
    pub(crate) bins: TileBins,
    pub(crate) stats: PassStats,
}

impl BatchOutput {
    /// The output's buffers, emptied, for a later batch.
    fn into_buffers(self) -> BatchBuffers {
        let BatchOutput { mut triangles, mut planes, bins: TileBins { mut offsets, mut items }, .. } = self;
        triangles.clear();
        planes.clear();
        offsets.clear();
        items.clear();
        BatchBuffers { triangles, planes, bin_offsets: offsets, bin_items: items }
    }
}

/// The bins of a batch: per tile, indices of the batch's triangles in submission order, stored
/// as one array ordered by tile; `bins[tile]` is the tile's slice.
#[derive(Debug, Default)]
pub(crate) struct TileBins {
    /// Tile t's triangles are `items[offsets[t]..offsets[t + 1]]`; empty when no tile has any.
    offsets: Vec<u32>,
    items: Vec<u32>,
}

impl TileBins {
    /// The bins of `entries` ((tile, triangle) pairs in submission order) over `tiles` tiles, in
    /// the (emptied) vectors `offsets` and `items`.
    fn from_entries(tiles: usize, entries: &[(u32, u32)], mut offsets: Vec<u32>, mut items: Vec<u32>) -> Self {
        offsets.clear();
        items.clear();
        if entries.is_empty() {
            return TileBins { offsets, items };
        }
        // A counting sort by tile keeps submission order inside each tile.
        offsets.resize(tiles + 1, 0);
        for &(tile, _) in entries {
            offsets[tile as usize + 1] += 1;
        }
        for t in 0..tiles {
            offsets[t + 1] += offsets[t];
        }
        items.resize(entries.len(), 0);
        // offsets[t] counts up to tile t's end as its items are placed, then takes its start
        // back from offsets[t - 1].
        for &(tile, triangle) in entries {
            let slot = &mut offsets[tile as usize];
            items[*slot as usize] = triangle;
            *slot += 1;
        }
        for t in (1..=tiles).rev() {
            offsets[t] = offsets[t - 1];
        }
        offsets[0] = 0;
        TileBins { offsets, items }
    }
}

/// The growable buffers of a batch's output.
#[derive(Debug, Default)]
pub(crate) struct BatchBuffers {
    triangles: Vec<SetupTriangle>,
    planes: Vec<Plane>,
    bin_offsets: Vec<u32>,
    bin_items: Vec<u32>,
}

/// The last frame's batch buffers, reused by the next frame's batches: a large draw's output
/// then needs no reallocation as it grows and no fresh pages each frame. Batch i takes the
/// buffers of the last frame's batch i, which in an animation usually needs about as much, so
/// the pool holds about what one frame uses.
#[derive(Debug, Default)]
pub(crate) struct BatchBufferPool {
    spare: Mutex<Vec<BatchBuffers>>,
}

impl BatchBufferPool {
    /// Buffers for the frame's batch `index`: those of the last frame's batch `index`, or new ones.
    pub(crate) fn take(&self, index: usize) -> BatchBuffers {
        let mut spare = self.spare.lock().unwrap_or_else(PoisonError::into_inner);
        spare.get_mut(index).map(std::mem::take).unwrap_or_default()
    }

    /// Keeps the buffers of this frame's `outputs`, in batch order (and drops the last frame's
    /// that no batch took).
    pub(crate) fn recycle(&self, outputs: Vec<BatchOutput>) {
        let mut spare = self.spare.lock().unwrap_or_else(PoisonError::into_inner);
        spare.clear();
        spare.extend(outputs.into_iter().map(BatchOutput::into_buffers));
    }
}

impl Index<usize> for TileBins {
    type Output = [u32];

    #[inline]
    fn index(&self, tile: usize) -> &[u32] {
        match self.offsets.get(tile..tile + 2) {
            Some(&[start, end]) => &self.items[start as usize..end as usize],
            _ => &[],
        }
    }
}

/// The distinct vertices of a chunk, each shaded once, with what its triangles need of it.
struct ChunkVertices {
    /// Per slot, the local vertex last stored for an index of this slot (valid when that
    /// vertex's index matches).
    slots: Box<[u32; VERTEX_SLOTS]>,
    /// Per local vertex: its index in the draw's vertex arrays.
    indices: Vec<u32>,
    /// Per local vertex: the vertex stage's output.
    shaded: Vec<ShadedVertex>,
    /// Per local vertex: the clip planes it is outside of, or [`NOT_FINITE`].
    outcodes: Vec<u32>,
    /// Per local vertex: its window position, `None` where projection fails.
    windows: Vec<Option<WindowVertex>>,
    /// Per triangle of the chunk: its local vertices, or [`INVALID_VERTEX`] first.
    triangles: Vec<[u32; 3]>,
}

impl ChunkVertices {
    fn new() -> Self {
        ChunkVertices {
            slots: Box::new([0; VERTEX_SLOTS]),
            indices: Vec::new(),
            shaded: Vec::new(),
            outcodes: Vec::new(),
            windows: Vec::new(),
            triangles: Vec::new(),
        }
    }

    /// Assembles triangles `triangles` of the draw and shades their distinct vertices.
    #[inline(always)]
    fn load(&mut self, d: &DrawPlan<'_>, triangles: Range<usize>) {
        self.indices.clear();
        self.shaded.clear();
        self.outcodes.clear();
        self.windows.clear();
        self.triangles.clear();
        for t in triangles {
            // Plain loops, not closures: those would not inherit the caller's target features.
            let positions = d.draw.topology.triangle(t);
            let mut ids = [0u32; 3];
            let mut valid = true;
            for k in 0..3 {
                ids[k] = match d.draw.indices {
                    Some(indices) => indices[positions[k]],
                    None => positions[k] as u32,
                };
                valid &= (ids[k] as usize) < d.vertex_count;
            }
            if !valid {
                self.triangles.push([INVALID_VERTEX; 3]);
                continue;
            }
            let mut local = [0u32; 3];
            for k in 0..3 {
                local[k] = self.local_vertex(d, ids[k]);
            }
            self.triangles.push(local);
        }
    }

    /// The local vertex of vertex `index`, shaded on first use.
    #[inline(always)]
    fn local_vertex(&mut self, d: &DrawPlan<'_>, index: u32) -> u32 {
        let slot = &mut self.slots[index as usize % VERTEX_SLOTS];
        if self.indices.get(*slot as usize) == Some(&index) {
            return *slot;
        }
        let local = self.indices.len() as u32;
        *slot = local;
        self.indices.push(index);
        self.shaded.push(ShadedVertex::default());
        let v = self.shaded.last_mut().expect("just pushed");
        d.draw.vertex_program.shade(d.draw.attributes, index as usize, v);
        let finite = v.clip[0].is_finite() && v.clip[1].is_finite() && v.clip[2].is_finite() && v.clip[3].is_finite();
        self.outcodes.push(if finite { d.clip.outcode(v) } else { NOT_FINITE });
        self.windows.push(project(v, &d.transform));
        local
    }
}

/// The front end's buffers, kept per worker thread across batches and frames.
struct FrontScratch {
    chunk: ChunkVertices,
    /// (tile, triangle) pairs of the batch, in submission order.
    bin_entries: Vec<(u32, u32)>,
}

thread_local! {
    static SCRATCH: RefCell<FrontScratch> =
        RefCell::new(FrontScratch { chunk: ChunkVertices::new(), bin_entries: Vec::new() });
}

/// [`run_front_end`] compiled for instruction-set path `path` (supported by this CPU), its output
/// in `buffers`.
pub(crate) fn run_front_end_on(
    path: SimdPath,
    d: &DrawPlan<'_>,
    batch: &Batch,
    (tiles_x, tiles_y): (u32, u32),
    buffers: BatchBuffers,
) -> BatchOutput {
    SCRATCH.with(|scratch| {
        let scratch = &mut *scratch.borrow_mut();
        match path {
            // The AVX-512 build measured slower than the AVX2 build (S6, one thread: 2599 against
            // 2429 front-end samples), so AVX-512 machines run the AVX2 build too.
            // SAFETY: `Renderer` only selects paths that `SimdPath::is_supported` confirmed, and
            // AVX-512 includes AVX2's extensions.
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 | SimdPath::Avx2 => unsafe {
                run_front_end_avx2(d, batch, tiles_x, tiles_y, scratch, buffers)
            },
            _ => run_front_end(d, batch, tiles_x, tiles_y, scratch, buffers),
        }
    })
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn run_front_end_avx2(
    d: &DrawPlan<'_>,
    batch: &Batch,
    tiles_x: u32,
    tiles_y: u32,
    scratch: &mut FrontScratch,
    buffers: BatchBuffers,
) -> BatchOutput {
    run_front_end(d, batch, tiles_x, tiles_y, scratch, buffers)
}

/// The work buffers of one triangle.
struct TriangleWork {
    /// The triangle's vertices when they are modified (flat shading, back colours).
    copied: [ShadedVertex; 3],
    /// The clipped polygon.
    polygon: [ShadedVertex; MAX_CLIPPED_VERTICES],
    /// The polygon in window space.
    window: [WindowVertex; MAX_CLIPPED_VERTICES],
    /// The fan triangles that keep pixel centres.
    kept: [TriangleCoverage; MAX_CLIPPED_VERTICES - 2],
}

/// The front end of one batch: its triangles set up and binned.
#[inline(always)]
fn run_front_end(
    d: &DrawPlan<'_>,
    batch: &Batch,
    tiles_x: u32,
    tiles_y: u32,
    scratch: &mut FrontScratch,
    buffers: BatchBuffers,
) -> BatchOutput {
    let start = Instant::now();
    let BatchBuffers { triangles, planes, bin_offsets, bin_items } = buffers;
    let mut out = BatchOutput {
        draw: batch.draw,
        triangles,
        planes,
        bins: TileBins { offsets: bin_offsets, items: bin_items },
        stats: PassStats::default(),
    };
    out.stats.primitives_submitted = batch.count as u64;
    let Some(raster_bounds) = d.raster_bounds else {
        return out;
    };
    let params = SetupParams {
        raster_bounds,
        polygon_offset: &d.draw.state.polygon_offset,
        depth_resolution: d.depth_resolution,
        // Depth/stencil-only stamps interpolate nothing (`shade_stamp` returns before the
        // varyings), so their triangles need no varying planes.
        varyings: if d.context.depth_stencil_only { 0 } else { d.context.varyings },
        flat: d.context.flat,
    };
    let mut work = Box::new(TriangleWork {
        copied: [ShadedVertex::default(); 3],
        polygon: [ShadedVertex::default(); MAX_CLIPPED_VERTICES],
        window: [WindowVertex::default(); MAX_CLIPPED_VERTICES],
        kept: [TriangleCoverage { edges: [crate::setup::Edge { a: 0, b: 0, c: 0 }; 3], bounds: raster_bounds };
            MAX_CLIPPED_VERTICES - 2],
    });
    scratch.bin_entries.clear();
    let end = batch.first + batch.count;
    let mut first = batch.first;
    while first < end {
        let last = (first + CHUNK_TRIANGLES).min(end);
        scratch.chunk.load(d, first..last);
        for k in 0..last - first {
            let local = scratch.chunk.triangles[k];
            set_up_triangle(d, &params, &scratch.chunk, local, &mut work, &mut out, &mut scratch.bin_entries, tiles_x);
        }
        first = last;
    }
    let TileBins { offsets, items } = std::mem::take(&mut out.bins);
    out.bins = TileBins::from_entries((tiles_x * tiles_y) as usize, &scratch.bin_entries, offsets, items);
    out.stats.ms = start.elapsed().as_secs_f64() * 1000.0;
    out.stats.stage_ms.front_end = out.stats.ms;
    out
}

/// Takes one assembled triangle (chunk-local vertices) through clipping, projection, culling and
/// set-up into `out`, binning what it keeps.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn set_up_triangle(
    d: &DrawPlan<'_>,
    params: &SetupParams<'_>,
    chunk: &ChunkVertices,
    local: [u32; 3],
    work: &mut TriangleWork,
    out: &mut BatchOutput,
    bin_entries: &mut Vec<(u32, u32)>,
    tiles_x: u32,
) {
    let stats = &mut out.stats;
    if local[0] == INVALID_VERTEX {
        stats.primitives_dropped += 1;
        return;
    }
    let [l0, l1, l2] = local.map(|l| l as usize);
    let codes = [chunk.outcodes[l0], chunk.outcodes[l1], chunk.outcodes[l2]];
    if (codes[0] | codes[1] | codes[2]) & NOT_FINITE != 0 {
        stats.primitives_dropped += 1;
        return;
    }
    let layout = d.layout;
    let shaded = [&chunk.shaded[l0], &chunk.shaded[l1], &chunk.shaded[l2]];
    let flat_shading = d.draw.state.shade_model == ShadeModel::Flat;
    // Flat shading and back colours change the vertices' colours for this triangle only.
    let copy = flat_shading || layout.back_colors.is_some();
    if copy {
        work.copied = [*shaded[0], *shaded[1], *shaded[2]];
    }
    if flat_shading {
        // The provoking vertex (the last) gives every colour of the triangle (2.14.7).
        let provoking = work.copied[2];
        for v in &mut work.copied[..2] {
            let cc = layout.color_components;
            v.varyings[..cc].copy_from_slice(&provoking.varyings[..cc]);
            if let Some(b) = layout.back_colors {
                v.varyings[b..b + cc].copy_from_slice(&provoking.varyings[b..b + cc]);
            }
        }
    }
    if codes[0] & codes[1] & codes[2] != 0 {
        // Wholly outside one plane.
        stats.primitives_culled += 1;
        return;
    }
    let crossing = codes[0] | codes[1] | codes[2];
    let window = &mut work.window;
    let n = if crossing == 0 {
        match (&chunk.windows[l0], &chunk.windows[l1], &chunk.windows[l2]) {
            (Some(a), Some(b), Some(c)) => {
                window[0] = *a;
                window[1] = *b;
                window[2] = *c;
                3
            }
            _ => {
                stats.primitives_dropped += 1;
                return;
            }
        }
    } else {
        stats.primitives_clipped += 1;
        let tri = if copy { work.copied } else { [*shaded[0], *shaded[1], *shaded[2]] };
        let n = d.clip.clip(&tri, crossing, &mut work.polygon);
        if n < 3 {
            stats.primitives_culled += 1;
            return;
        }
        let mut projected = true;
        for (w, v) in window.iter_mut().zip(&work.polygon[..n]) {
            match project(v, &d.transform) {
                Some(p) => *w = p,
                None => projected = false,
            }
        }
        if !projected {
            stats.primitives_dropped += 1;
            return;
        }
        n
    };
    let mut area = 0i64;
    for k in 1..n - 1 {
        area += doubled_area(&window[0], &window[k], &window[k + 1]);
    }
    if area == 0 {
        stats.primitives_culled += 1;
        return;
    }
    let front_facing = is_front_facing(area, d.draw.state.front_face);
    if is_culled(d.draw.state.cull, front_facing) {
        stats.primitives_culled += 1;
        return;
    }
    if !front_facing {
        if let Some(b) = layout.back_colors {
            let cc = layout.color_components;
            for v in &mut work.copied {
                let back: [f32; MAX_VARYINGS] = v.varyings;
                v.varyings[..cc].copy_from_slice(&back[b..b + cc]);
            }
        }
    }
    let tri = if copy { [&work.copied[0], &work.copied[1], &work.copied[2]] } else { shaded };
    let Some(basis) = PrimitiveBasis::new(tri, &d.transform) else {
        stats.primitives_culled += 1;
        return;
    };
    let mut kept = 0;
    for k in 1..n - 1 {
        if let Some(c) = triangle_coverage([&window[0], &window[k], &window[k + 1]], area, &params.raster_bounds) {
            work.kept[kept] = c;
            kept += 1;
        }
    }
    if kept == 0 {
        return;
    }
    let mut window_z = [0.0f32; MAX_CLIPPED_VERTICES];
    for k in 0..n {
        window_z[k] = window[k].z;
    }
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
    let planes = basis.planes(tri, &d.transform, reference, &window_z[..n], params, &mut out.planes);
    for coverage in &work.kept[..kept] {
        let setup = SetupTriangle::new(*coverage, front_facing, &planes);
        let index = out.triangles.len() as u32;
        bin_triangle(&setup, index, tiles_x, bin_entries);
        out.triangles.push(setup);
    }
}

/// Bins a triangle to the tiles it may cover: tiles inside its bounds that are not wholly outside
/// one of its edges.
#[inline(always)]
fn bin_triangle(tri: &SetupTriangle, index: u32, tiles_x: u32, bin_entries: &mut Vec<(u32, u32)>) {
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
                bin_entries.push((ty as u32 * tiles_x + tx as u32, index));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tile_bins_keep_submission_order_per_tile() {
        let entries = [(3, 0), (1, 1), (3, 2), (0, 3), (1, 4), (3, 5)];
        let bins = TileBins::from_entries(5, &entries, Vec::new(), vec![7; 9]);
        assert_eq!(&bins[0], &[3]);
        assert_eq!(&bins[1], &[1, 4]);
        assert!(bins[2].is_empty());
        assert_eq!(&bins[3], &[0, 2, 5]);
        assert!(bins[4].is_empty());
        let empty = TileBins::from_entries(5, &[], bins.offsets, bins.items);
        assert!((0..5).all(|t| empty[t].is_empty()));
    }
}
