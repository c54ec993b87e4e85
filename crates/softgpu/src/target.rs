//! Render targets: colour, depth and stencil surfaces stored in 64×64 tiles of 4×4 stamps.
//!
//! Layout: a surface is a sequence of tiles (row-major over the image, GL orientation: tile row 0
//! holds pixel rows 0..64, the bottom of the picture). A tile is 256 blocks of 4×4 pixels, row-major
//! inside the tile; a block stores its 16 pixels in *stamp lane order* (four 2×2 quads, see
//! [`lane_offset`]). A rasterizer stamp therefore reads and writes 16 consecutive elements, a tile
//! is one contiguous slice that one worker owns, and a later pass can sample any surface in place.
//!
//! Tiles are filled lazily: a tile whose pixels all hold one value (a new surface, a tile a clear
//! covered wholly) records that value instead of writing it, and its storage is written only when
//! something draws into it (as llvmpipe clears). Reads see the value either way.

use crate::error::TargetError;
use crate::storage_pool::{self, Pooled};
use rayon::prelude::*;

/// Width and height of a tile in pixels.
pub const TILE_SIZE: u32 = 64;
/// Pixels in one tile.
pub const TILE_PIXELS: usize = (TILE_SIZE * TILE_SIZE) as usize;
/// The largest width or height of a render target, in pixels.
pub const MAX_TARGET_SIZE: u32 = 16384;
/// The most stencil bitplanes a target may have.
pub const MAX_STENCIL_BITS: u32 = 32;

/// The lane (0..16) of pixel (x & 3, y & 3) in a 4×4 stamp: four 2×2 quads in the order
/// (0,0) (2,0) (0,2) (2,2), each quad in the order (0,0) (1,0) (0,1) (1,1).
#[inline(always)]
pub const fn lane_offset(x_in_stamp: u32, y_in_stamp: u32) -> usize {
    let quad = ((y_in_stamp >> 1) << 1) | (x_in_stamp >> 1);
    let within = ((y_in_stamp & 1) << 1) | (x_in_stamp & 1);
    (quad * 4 + within) as usize
}

/// The (x, y) offset inside its stamp of each lane; the inverse of [`lane_offset`].
pub const LANE_XY: [(u32, u32); 16] = {
    let mut table = [(0u32, 0u32); 16];
    let mut y = 0;
    while y < 4 {
        let mut x = 0;
        while x < 4 {
            table[lane_offset(x, y)] = (x, y);
            x += 1;
        }
        y += 1;
    }
    table
};

/// Index of pixel (x, y) inside its tile's slice.
#[inline(always)]
pub const fn index_in_tile(x: u32, y: u32) -> usize {
    let (tx, ty) = (x % TILE_SIZE, y % TILE_SIZE);
    let block = (ty / 4) * (TILE_SIZE / 4) + tx / 4;
    block as usize * 16 + lane_offset(tx & 3, ty & 3)
}

/// Rows per job of the parallel read-back (a band of 16 rows of a 1280-pixel image is 80 KB).
const READ_BAND_ROWS: usize = 16;

/// A 2D array of `T` in the tiled layout described in the module documentation.
#[derive(Clone, Debug)]
pub struct Surface<T> {
    width: u32,
    height: u32,
    tiles_x: u32,
    tiles_y: u32,
    data: Vec<T>,
    /// Per tile: `Some(v)` when every pixel of the tile is `v` and its storage is stale.
    uniform: Vec<Option<T>>,
    /// Hands the storage back to [`crate::storage_pool`] on drop.
    recycle: fn(Vec<T>),
}

impl<T> Drop for Surface<T> {
    fn drop(&mut self) {
        (self.recycle)(std::mem::take(&mut self.data));
    }
}

/// The lane of the first pixel of row `y_in_stamp` of a stamp; the row's four pixels are this
/// lane, the next, and the two four lanes on (two quads side by side).
#[inline(always)]
const fn row_first_lane(y_in_stamp: u32) -> usize {
    lane_offset(0, y_in_stamp)
}

impl<T: Copy + PartialEq> PartialEq for Surface<T> {
    fn eq(&self, other: &Self) -> bool {
        // The pixels inside the surface compare; tile padding and lazy fills do not matter.
        self.width == other.width && self.height == other.height && self.rows_bottom_up() == other.rows_bottom_up()
    }
}

/// A surface of `width × height` filled with `value`. Sizes are checked by the caller.
fn new_surface<T: Pooled>(width: u32, height: u32, value: T) -> Surface<T> {
    let tiles_x = width.div_ceil(TILE_SIZE);
    let tiles_y = height.div_ceil(TILE_SIZE);
    let len = tiles_x as usize * tiles_y as usize * TILE_PIXELS;
    Surface {
        width,
        height,
        tiles_x,
        tiles_y,
        data: storage_pool::any(len, value),
        uniform: vec![Some(value); tiles_x as usize * tiles_y as usize],
        recycle: storage_pool::recycle::<T>,
    }
}

impl<T: Copy> Surface<T> {
    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Tiles across and down.
    pub fn tiles(&self) -> (u32, u32) {
        (self.tiles_x, self.tiles_y)
    }

    /// Index of pixel (x, y) (GL orientation: y = 0 is the bottom row) in the storage.
    #[inline(always)]
    pub fn index(&self, x: u32, y: u32) -> usize {
        let tile = (y / TILE_SIZE) * self.tiles_x + x / TILE_SIZE;
        tile as usize * TILE_PIXELS + index_in_tile(x, y)
    }

    /// The value at (x, y). Panics when out of bounds; callers address inside the surface.
    #[inline(always)]
    pub fn get(&self, x: u32, y: u32) -> T {
        debug_assert!(x < self.width && y < self.height);
        let index = self.index(x, y);
        match self.uniform[index / TILE_PIXELS] {
            Some(v) => v,
            None => self.data[index],
        }
    }

    /// The storage in tile order ([`Self::index`]); stale in tiles with a lazy fill.
    #[inline(always)]
    pub(crate) fn storage(&self) -> &[T] {
        &self.data
    }

    /// The value every pixel of tile `tile` (tile order) holds while its storage is stale, or None
    /// when the storage holds the pixels.
    #[inline(always)]
    pub(crate) fn lazy_fill(&self, tile: usize) -> Option<T> {
        self.uniform[tile]
    }

    /// Sets the value at (x, y).
    #[inline(always)]
    pub fn set(&mut self, x: u32, y: u32, value: T) {
        let index = self.index(x, y);
        self.materialize_tile(index / TILE_PIXELS);
        self.data[index] = value;
    }

    /// Writes a lazily filled tile's value into its storage.
    fn materialize_tile(&mut self, tile: usize) {
        if let Some(v) = self.uniform[tile].take() {
            self.data[tile * TILE_PIXELS..(tile + 1) * TILE_PIXELS].fill(v);
        }
    }

    /// The tiles as mutable slices of [`TILE_PIXELS`] elements, in tile order.
    pub fn tiles_mut(&mut self) -> std::slice::ChunksExactMut<'_, T> {
        for tile in 0..self.uniform.len() {
            self.materialize_tile(tile);
        }
        self.data.chunks_exact_mut(TILE_PIXELS)
    }

    /// The tiles as mutable slices, each with its lazy fill (`Some(v)`: the slice is stale and
    /// every pixel is `v`), for workers that fill on first use.
    pub(crate) fn lazy_tiles_mut(&mut self) -> impl Iterator<Item = (&mut [T], &mut Option<T>)> {
        self.data.chunks_exact_mut(TILE_PIXELS).zip(self.uniform.iter_mut())
    }

    /// The tile slice of tile index `tile`.
    pub fn tile(&mut self, tile: usize) -> &[T] {
        self.materialize_tile(tile);
        &self.data[tile * TILE_PIXELS..(tile + 1) * TILE_PIXELS]
    }

    /// Copies pixel row `y` (GL orientation) into `row` (`width` elements), four pixels of a
    /// stamp row at a time.
    pub fn copy_row(&self, y: u32, row: &mut [T]) {
        let w = self.width as usize;
        let row = &mut row[..w];
        let tile_row = (y / TILE_SIZE * self.tiles_x) as usize;
        let block_row = ((y % TILE_SIZE) / 4 * (TILE_SIZE / 4)) as usize;
        let first = row_first_lane(y & 3);
        for (tx, tile_row_pixels) in row.chunks_mut(TILE_SIZE as usize).enumerate() {
            if let Some(v) = self.uniform[tile_row + tx] {
                tile_row_pixels.fill(v);
                continue;
            }
            let tile = &self.data[(tile_row + tx) * TILE_PIXELS..][..TILE_PIXELS];
            let stamp_row = |bx: usize| {
                let b = &tile[(block_row + bx) * 16 + first..][..6];
                [b[0], b[1], b[4], b[5]]
            };
            // Whole stamp rows as fixed-size stores (a slice copy of a run-time length was a
            // memcpy call per four pixels), then the partial stamp at the right edge.
            let (whole, partial) = tile_row_pixels.as_chunks_mut::<4>();
            for (bx, out) in whole.iter_mut().enumerate() {
                *out = stamp_row(bx);
            }
            if !partial.is_empty() {
                partial.copy_from_slice(&stamp_row(whole.len())[..partial.len()]);
            }
        }
    }

    /// All values in GL row order: row 0 is the bottom of the image.
    pub fn rows_bottom_up(&self) -> Vec<T> {
        let w = self.width as usize;
        let fill = match (self.uniform.first(), self.data.first()) {
            (Some(Some(v)), _) | (_, Some(v)) => *v,
            _ => return Vec::new(),
        };
        let mut out = vec![fill; w * self.height as usize];
        for (y, row) in out.chunks_exact_mut(w).enumerate() {
            self.copy_row(y as u32, row);
        }
        out
    }
}

/// The storage format of a colour buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum ColorFormat {
    /// 8-bit unsigned normalized RGBA; arithmetic is exact unorm8.
    Rgba8,
    /// 32-bit float RGBA; colours are not clamped.
    Rgba32F,
}

/// The storage format of a depth buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum DepthFormat {
    /// 24-bit unsigned normalized depth: k stands for k / (2^24 − 1).
    D24,
    /// 32-bit float depth in [0, 1].
    D32F,
}

/// A colour buffer.
#[derive(Clone, Debug)]
pub enum ColorBuffer {
    /// RGBA8 texels, one `[r, g, b, a]` per pixel.
    Rgba8(Surface<[u8; 4]>),
    /// RGBA32F texels.
    Rgba32F(Surface<[f32; 4]>),
}

/// A depth buffer.
#[derive(Clone, Debug)]
pub enum DepthBuffer {
    /// 24-bit values in the low bits of a `u32`.
    D24(Surface<u32>),
    /// Float values.
    D32F(Surface<f32>),
}

/// What to create: size and the formats of each buffer (`None` or 0 bits: no such buffer).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FramebufferDescriptor {
    /// Width in pixels, 1..=[`MAX_TARGET_SIZE`].
    pub width: u32,
    /// Height in pixels, 1..=[`MAX_TARGET_SIZE`].
    pub height: u32,
    /// The colour buffer's format.
    pub color: Option<ColorFormat>,
    /// The depth buffer's format.
    pub depth: Option<DepthFormat>,
    /// Stencil bitplanes, 0..=32.
    pub stencil_bits: u32,
}

impl FramebufferDescriptor {
    /// RGBA8 colour, 24-bit depth and 8-bit stencil: the usual GL window.
    pub fn rgba8_d24_s8(width: u32, height: u32) -> Self {
        FramebufferDescriptor {
            width,
            height,
            color: Some(ColorFormat::Rgba8),
            depth: Some(DepthFormat::D24),
            stencil_bits: 8,
        }
    }
}

/// A set of render targets drawn together: colour, depth and stencil of one size.
#[derive(Clone, Debug)]
pub struct Framebuffer {
    width: u32,
    height: u32,
    /// The colour buffer, if any.
    pub color: Option<ColorBuffer>,
    /// The depth buffer, if any.
    pub depth: Option<DepthBuffer>,
    /// The stencil buffer (values below 2^stencil_bits), if stencil_bits > 0.
    pub stencil: Option<Surface<u32>>,
    stencil_bits: u32,
}

impl Framebuffer {
    /// Creates the buffers, cleared to colour 0, depth 1 and stencil 0.
    pub fn new(descriptor: FramebufferDescriptor) -> Result<Self, TargetError> {
        let FramebufferDescriptor { width, height, color, depth, stencil_bits } = descriptor;
        if width == 0 || height == 0 || width > MAX_TARGET_SIZE || height > MAX_TARGET_SIZE {
            return Err(TargetError::InvalidSize { width, height, max: MAX_TARGET_SIZE });
        }
        if stencil_bits > MAX_STENCIL_BITS {
            return Err(TargetError::InvalidStencilBits { bits: stencil_bits });
        }
        Ok(Framebuffer {
            width,
            height,
            color: color.map(|format| match format {
                ColorFormat::Rgba8 => ColorBuffer::Rgba8(new_surface(width, height, [0; 4])),
                ColorFormat::Rgba32F => ColorBuffer::Rgba32F(new_surface(width, height, [0.0; 4])),
            }),
            depth: depth.map(|format| match format {
                DepthFormat::D24 => DepthBuffer::D24(new_surface(width, height, 0x00ff_ffff)),
                DepthFormat::D32F => DepthBuffer::D32F(new_surface(width, height, 1.0)),
            }),
            stencil: (stencil_bits > 0).then(|| new_surface(width, height, 0)),
            stencil_bits,
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Number of stencil bitplanes.
    pub fn stencil_bits(&self) -> u32 {
        self.stencil_bits
    }

    /// Tiles across.
    pub fn tiles_x(&self) -> u32 {
        self.width.div_ceil(TILE_SIZE)
    }

    /// Tiles down.
    pub fn tiles_y(&self) -> u32 {
        self.height.div_ceil(TILE_SIZE)
    }

    /// The colour format, if there is a colour buffer.
    pub fn color_format(&self) -> Option<ColorFormat> {
        self.color.as_ref().map(|c| match c {
            ColorBuffer::Rgba8(_) => ColorFormat::Rgba8,
            ColorBuffer::Rgba32F(_) => ColorFormat::Rgba32F,
        })
    }

    /// The depth format, if there is a depth buffer.
    pub fn depth_format(&self) -> Option<DepthFormat> {
        self.depth.as_ref().map(|d| match d {
            DepthBuffer::D24(_) => DepthFormat::D24,
            DepthBuffer::D32F(_) => DepthFormat::D32F,
        })
    }

    /// The colour buffer as RGBA8 bytes, rows top-down (image order, GL's last row first).
    /// Float buffers are clamped and rounded. `None` without a colour buffer.
    pub fn read_rgba8_top_down(&self) -> Option<Vec<u8>> {
        let color = self.color.as_ref()?;
        let (w, h) = (self.width as usize, self.height as usize);
        // Rows go through a small buffer (in cache) and are appended, so the output is written
        // once (no zeroing pass over megabytes first).
        let mut out = Vec::with_capacity(w * h * 4);
        match color {
            ColorBuffer::Rgba8(s) => {
                let mut row = vec![[0u8; 4]; w];
                for y in (0..h as u32).rev() {
                    s.copy_row(y, &mut row);
                    out.extend_from_slice(row.as_flattened());
                }
            }
            ColorBuffer::Rgba32F(s) => {
                let mut row = vec![[0f32; 4]; w];
                for y in (0..h as u32).rev() {
                    s.copy_row(y, &mut row);
                    out.extend(row.iter().flat_map(|px| px.map(crate::color::unorm8_from_f32)));
                }
            }
        }
        Some(out)
    }

    /// [`Self::read_rgba8_top_down`] into `out`, resized to width·height·4 bytes and reusing its
    /// allocation, so that a caller reading every frame (the bench, a viewer) pays no allocation,
    /// page faults or intermediate copy for it; every byte is written. Bands of rows are copied in
    /// parallel on the current rayon pool ([`crate::Renderer::read_rgba8_top_down_into`] runs it
    /// on the renderer's). False (and `out` left as it is) without a colour buffer.
    pub fn read_rgba8_top_down_into(&self, out: &mut Vec<u8>) -> bool {
        let Some(color) = self.color.as_ref() else {
            return false;
        };
        let (w, h) = (self.width as usize, self.height as usize);
        out.resize(w * h * 4, 0);
        let (pixels, _) = out.as_chunks_mut::<4>();
        // Bands of rows on the current rayon pool (the renderer's, through
        // `Renderer::read_rgba8_top_down_into`): each band's rows come from their own tiles.
        let band = READ_BAND_ROWS * w.max(1);
        pixels.par_chunks_mut(band).enumerate().for_each(|(b, band)| {
            let rows = band.chunks_exact_mut(w.max(1)).enumerate();
            let gl_row = |i: usize| (h - 1 - (b * READ_BAND_ROWS + i)) as u32;
            match color {
                ColorBuffer::Rgba8(s) => rows.for_each(|(i, row)| s.copy_row(gl_row(i), row)),
                ColorBuffer::Rgba32F(s) => {
                    let mut floats = vec![[0f32; 4]; w];
                    for (i, row) in rows {
                        s.copy_row(gl_row(i), &mut floats);
                        for (px, f) in row.iter_mut().zip(&floats) {
                            *px = f.map(crate::color::unorm8_from_f32);
                        }
                    }
                }
            }
        });
        true
    }

    /// The colour buffer as float RGBA, rows bottom-up (GL order). RGBA8 becomes k / 255.
    pub fn read_rgba_f32_bottom_up(&self) -> Option<Vec<[f32; 4]>> {
        Some(match self.color.as_ref()? {
            ColorBuffer::Rgba8(s) => s.rows_bottom_up().into_iter().map(|p| p.map(|c| c as f32 / 255.0)).collect(),
            ColorBuffer::Rgba32F(s) => s.rows_bottom_up(),
        })
    }

    /// The depth buffer as values in [0, 1], rows bottom-up. D24 becomes k / (2^24 − 1) in f64.
    pub fn read_depth_bottom_up(&self) -> Option<Vec<f64>> {
        Some(match self.depth.as_ref()? {
            DepthBuffer::D24(s) => s.rows_bottom_up().into_iter().map(|k| k as f64 / 16_777_215.0).collect(),
            DepthBuffer::D32F(s) => s.rows_bottom_up().into_iter().map(f64::from).collect(),
        })
    }

    /// The depth buffer as raw values (D24 integers, or D32F bit patterns), rows bottom-up.
    pub fn read_depth_raw_bottom_up(&self) -> Option<Vec<u32>> {
        Some(match self.depth.as_ref()? {
            DepthBuffer::D24(s) => s.rows_bottom_up(),
            DepthBuffer::D32F(s) => s.rows_bottom_up().into_iter().map(f32::to_bits).collect(),
        })
    }

    /// The stencil buffer, rows bottom-up.
    pub fn read_stencil_bottom_up(&self) -> Option<Vec<u32>> {
        self.stencil.as_ref().map(Surface::rows_bottom_up)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_form_quads_and_cover_the_stamp_once() {
        let mut seen = [false; 16];
        for (lane, &(x, y)) in LANE_XY.iter().enumerate() {
            assert_eq!(lane_offset(x, y), lane);
            assert!(!seen[lane]);
            seen[lane] = true;
        }
        // Lanes 0..4 are the bottom-left 2×2 quad.
        assert_eq!(&LANE_XY[0..4], &[(0, 0), (1, 0), (0, 1), (1, 1)]);
        assert_eq!(LANE_XY[4], (2, 0));
        assert_eq!(LANE_XY[8], (0, 2));
    }

    #[test]
    fn every_pixel_has_its_own_storage() {
        let s = new_surface(130, 70, 0u8);
        let mut used = vec![false; s.data.len()];
        for y in 0..70 {
            for x in 0..130 {
                let i = s.index(x, y);
                assert!(!used[i], "pixel ({x},{y}) aliases");
                used[i] = true;
            }
        }
    }

    #[test]
    fn rows_read_back_every_pixel_in_place() {
        // Sizes that end mid-stamp and mid-tile.
        for (w, h) in [(130u32, 70u32), (1, 1), (67, 5), (64, 64)] {
            let mut s = new_surface(w, h, 0u32);
            for y in 0..h {
                for x in 0..w {
                    s.set(x, y, y * 1000 + x);
                }
            }
            let rows = s.rows_bottom_up();
            for y in 0..h {
                for x in 0..w {
                    assert_eq!(rows[(y * w + x) as usize], y * 1000 + x, "({x},{y}) of {w}x{h}");
                }
            }
            let mut fb = Framebuffer::new(FramebufferDescriptor::rgba8_d24_s8(w, h)).unwrap();
            let Some(ColorBuffer::Rgba8(c)) = fb.color.as_mut() else { unreachable!() };
            for y in 0..h {
                for x in 0..w {
                    c.set(x, y, [x as u8, y as u8, (x + y) as u8, 255]);
                }
            }
            let top_down = fb.read_rgba8_top_down().unwrap();
            let float = FramebufferDescriptor {
                color: Some(ColorFormat::Rgba32F),
                ..FramebufferDescriptor::rgba8_d24_s8(w, h)
            };
            let mut ff = Framebuffer::new(float).unwrap();
            let Some(ColorBuffer::Rgba32F(f)) = ff.color.as_mut() else { unreachable!() };
            for y in 0..h {
                for x in 0..w {
                    f.set(x, y, [x as u8 as f32 / 255.0, y as u8 as f32 / 255.0, (x + y) as u8 as f32 / 255.0, 2.0]);
                }
            }
            assert_eq!(ff.read_rgba8_top_down().unwrap(), top_down, "{w}x{h}: float buffers convert alike");
            // Into a reused buffer of another size and content: the same bytes, all rewritten.
            for (buffer, name) in [(&fb, "rgba8"), (&ff, "rgba32f")] {
                let mut reused = vec![0xa5u8; (w * h * 4) as usize / 2 + 7];
                assert!(buffer.read_rgba8_top_down_into(&mut reused));
                assert_eq!(reused, top_down, "{w}x{h} {name}: read into a reused buffer");
            }
            // Lazily filled tiles beside a written pixel.
            let mut lazy = Framebuffer::new(FramebufferDescriptor::rgba8_d24_s8(w, h)).unwrap();
            let Some(ColorBuffer::Rgba8(c)) = lazy.color.as_mut() else { unreachable!() };
            c.set(w - 1, 0, [1, 2, 3, 4]);
            let mut reused = vec![0xffu8; 3];
            assert!(lazy.read_rgba8_top_down_into(&mut reused));
            assert_eq!(reused, lazy.read_rgba8_top_down().unwrap(), "{w}x{h}: lazy tiles read into a buffer");
            let depth_only =
                Framebuffer::new(FramebufferDescriptor { color: None, ..FramebufferDescriptor::rgba8_d24_s8(w, h) });
            assert!(!depth_only.unwrap().read_rgba8_top_down_into(&mut reused), "no colour buffer");
            assert_eq!(reused.len(), (w * h * 4) as usize, "left as it was");
            for y in 0..h {
                for x in 0..w {
                    let i = (((h - 1 - y) * w + x) * 4) as usize;
                    assert_eq!(&top_down[i..i + 4], &[x as u8, y as u8, (x + y) as u8, 255], "({x},{y}) of {w}x{h}");
                }
            }
        }
    }

    #[test]
    fn lazy_tiles_read_their_value_until_written() {
        let mut s = new_surface(130, 70, 5u32);
        assert!(s.uniform.iter().all(|u| *u == Some(5)));
        assert_eq!(s.get(129, 69), 5);
        s.set(70, 3, 9);
        // Only the written tile has storage now; its other pixels kept the value.
        assert_eq!(s.uniform.iter().filter(|u| u.is_none()).count(), 1);
        assert_eq!((s.get(70, 3), s.get(71, 3), s.get(0, 0)), (9, 5, 5));
        let rows = s.rows_bottom_up();
        assert_eq!(rows.iter().filter(|&&v| v == 9).count(), 1);
        assert_eq!(rows.iter().filter(|&&v| v == 5).count(), 130 * 70 - 1);
        let mut t = new_surface(130, 70, 5u32);
        assert!(s != t);
        t.set(70, 3, 9);
        assert_eq!(t.tiles_mut().count(), 6);
        assert!(s == t, "lazy and written tiles compare by their pixels");
    }

    #[test]
    fn sizes_are_validated() {
        let bad = FramebufferDescriptor::rgba8_d24_s8(0, 10);
        assert!(matches!(Framebuffer::new(bad), Err(TargetError::InvalidSize { .. })));
        let huge = FramebufferDescriptor::rgba8_d24_s8(MAX_TARGET_SIZE + 1, 10);
        assert!(Framebuffer::new(huge).is_err());
        let mut s33 = FramebufferDescriptor::rgba8_d24_s8(4, 4);
        s33.stencil_bits = 33;
        assert!(matches!(Framebuffer::new(s33), Err(TargetError::InvalidStencilBits { bits: 33 })));
    }
}
