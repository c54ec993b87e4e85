//! Textures: 1D, 2D, 3D and cube-map images with mipmaps, stored decoded as RGBA f32 texels in
//! GL's texture source colour convention (Table 3.21: ALPHA → (0, 0, 0, A), LUMINANCE →
//! (L, L, L, 1), INTENSITY → (I, I, I, I), ...), plus the base format that the texture environment
//! needs.

use thiserror::Error;

/// Largest width, height or depth of a texture level 0.
pub const MAX_TEXTURE_SIZE: u32 = 16384;

/// What kind of image a texture is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum TextureTarget {
    /// GL_TEXTURE_1D.
    D1,
    /// GL_TEXTURE_2D.
    D2,
    /// GL_TEXTURE_3D.
    D3,
    /// GL_TEXTURE_CUBE_MAP: six square faces, in the order +X, −X, +Y, −Y, +Z, −Z.
    Cube,
}

/// Internal formats, with the data each texel carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum TextureFormat {
    /// GL_RGBA8.
    Rgba8,
    /// GL_RGB8.
    Rgb8,
    /// GL_LUMINANCE8.
    Luminance8,
    /// GL_LUMINANCE8_ALPHA8.
    LuminanceAlpha8,
    /// GL_ALPHA8.
    Alpha8,
    /// GL_INTENSITY8.
    Intensity8,
    /// GL_SRGB8_ALPHA8: colour decoded from sRGB to linear before filtering.
    Srgb8Alpha8,
    /// GL_R16: one 16-bit unsigned normalized channel (a precise height field).
    R16,
    /// GL_RG16: two 16-bit unsigned normalized channels (HILO pairs).
    Rg16,
    /// GL_RG16_SNORM: two 16-bit signed normalized channels.
    Rg16Snorm,
    /// GL_RGBA16F.
    Rgba16F,
    /// GL_R32F.
    R32F,
    /// GL_RGBA32F.
    Rgba32F,
    /// GL_DEPTH_COMPONENT16.
    Depth16,
    /// GL_DEPTH_COMPONENT24.
    Depth24,
    /// GL_DEPTH_COMPONENT32F.
    Depth32F,
    /// A 16-bit unsigned integer index (normal-index maps): sampled with NEAREST, the value is the
    /// index itself, in the red channel.
    Index16,
}

/// The base internal format (Table 3.15), which decides how the texture environment combines.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum BaseFormat {
    /// GL_ALPHA.
    Alpha,
    /// GL_LUMINANCE.
    Luminance,
    /// GL_LUMINANCE_ALPHA.
    LuminanceAlpha,
    /// GL_INTENSITY.
    Intensity,
    /// GL_RGB (and RG formats, whose blue is 0).
    Rgb,
    /// GL_RGBA.
    Rgba,
    /// GL_DEPTH_COMPONENT: sampled as LUMINANCE, INTENSITY or ALPHA by the depth texture mode.
    Depth,
}

impl TextureFormat {
    /// The base format.
    pub fn base(self) -> BaseFormat {
        use TextureFormat::*;
        match self {
            Rgba8 | Srgb8Alpha8 | Rgba16F | Rgba32F => BaseFormat::Rgba,
            Rgb8 | Rg16 | Rg16Snorm | R16 | R32F | Index16 => BaseFormat::Rgb,
            Luminance8 => BaseFormat::Luminance,
            LuminanceAlpha8 => BaseFormat::LuminanceAlpha,
            Alpha8 => BaseFormat::Alpha,
            Intensity8 => BaseFormat::Intensity,
            Depth16 | Depth24 | Depth32F => BaseFormat::Depth,
        }
    }

    /// True for depth formats.
    pub fn is_depth(self) -> bool {
        self.base() == BaseFormat::Depth
    }

    /// True for the 8-bit unsigned normalized colour formats, whose stored channels are all
    /// k / 255 (sRGB is decoded before storage, so it is not one of them).
    pub fn is_unorm8(self) -> bool {
        use TextureFormat::*;
        matches!(self, Rgba8 | Rgb8 | Luminance8 | LuminanceAlpha8 | Alpha8 | Intensity8)
    }

    /// Bytes one texel occupies in the GL format (for statistics).
    pub fn bytes_per_texel(self) -> u32 {
        use TextureFormat::*;
        match self {
            Luminance8 | Alpha8 | Intensity8 => 1,
            LuminanceAlpha8 | R16 | Depth16 | Index16 => 2,
            Rgb8 => 3,
            Rgba8 | Srgb8Alpha8 | Rg16 | Rg16Snorm | R32F | Depth24 | Depth32F => 4,
            Rgba16F => 8,
            Rgba32F => 16,
        }
    }

    /// Converts one texel given as RGBA floats (e.g. decoded from an image file) to the stored
    /// value: quantized to the format's precision and expanded by Table 3.21.
    pub fn store(self, rgba: [f32; 4]) -> [f32; 4] {
        use TextureFormat::*;
        let u8n = |c: f32| crate::color::unorm8_from_f32(c) as f32 / 255.0;
        let u16n = |c: f32| (c.clamp(0.0, 1.0) as f64 * 65535.0).round() as f32 / 65535.0;
        let s16n = |c: f32| ((c.clamp(-1.0, 1.0) as f64 * 32767.0).round() as f32 / 32767.0).max(-1.0);
        let [r, g, b, a] = rgba;
        match self {
            Rgba8 => [u8n(r), u8n(g), u8n(b), u8n(a)],
            Rgb8 => [u8n(r), u8n(g), u8n(b), 1.0],
            Luminance8 => [u8n(r), u8n(r), u8n(r), 1.0],
            LuminanceAlpha8 => [u8n(r), u8n(r), u8n(r), u8n(a)],
            Alpha8 => [0.0, 0.0, 0.0, u8n(a)],
            Intensity8 => [u8n(r); 4],
            Srgb8Alpha8 => {
                // Quantize the encoded value to 8 bits, then decode (EXT_texture_sRGB).
                let decode = |c: f32| srgb_to_linear(u8n(c));
                [decode(r), decode(g), decode(b), u8n(a)]
            }
            R16 => [u16n(r), 0.0, 0.0, 1.0],
            Rg16 => [u16n(r), u16n(g), 0.0, 1.0],
            Rg16Snorm => [s16n(r), s16n(g), 0.0, 1.0],
            Rgba16F => rgba.map(half_round_trip),
            R32F => [r, 0.0, 0.0, 1.0],
            Rgba32F => rgba,
            Depth16 => [u16n(r), 0.0, 0.0, 1.0],
            Depth24 => [(r.clamp(0.0, 1.0) as f64 * 16_777_215.0).round() as f32 / 16_777_215.0, 0.0, 0.0, 1.0],
            Depth32F => [r.clamp(0.0, 1.0), 0.0, 0.0, 1.0],
            Index16 => [r.clamp(0.0, 65535.0).round(), 0.0, 0.0, 1.0],
        }
    }
}

fn take_target(target: crate::target::Framebuffer, depth: bool) -> Result<(TextureFormat, TargetTexels), TextureError> {
    use crate::target::{ColorBuffer, DepthBuffer};
    let missing = TextureError::InvalidSize {
        target: TextureTarget::D2,
        width: target.width(),
        height: target.height(),
        depth: 1,
        max: MAX_TEXTURE_SIZE,
        extra: " (the framebuffer has no such buffer)",
    };
    if depth {
        match target.depth {
            Some(DepthBuffer::D24(s)) => Ok((TextureFormat::Depth24, TargetTexels::D24(s))),
            Some(DepthBuffer::D32F(s)) => Ok((TextureFormat::Depth32F, TargetTexels::D32F(s))),
            None => Err(missing),
        }
    } else {
        match target.color {
            Some(ColorBuffer::Rgba8(s)) => Ok((TextureFormat::Rgba8, TargetTexels::Rgba8(s))),
            Some(ColorBuffer::Rgba32F(s)) => Ok((TextureFormat::Rgba32F, TargetTexels::Rgba32F(s))),
            None => Err(missing),
        }
    }
}

/// The sRGB decoding of EXT_texture_sRGB.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// f32 → binary16 → f32, round to nearest even (GL's conversion to 16-bit float, 2.1.2).
fn half_round_trip(c: f32) -> f32 {
    if !c.is_finite() {
        return c;
    }
    let bits = c.to_bits();
    let exp = ((bits >> 23) & 0xff) as i32 - 127;
    if exp > 15 {
        return if c > 0.0 { 65504.0 } else { -65504.0 };
    }
    // Quantum of the half value at this magnitude (subnormal below 2^-14). Rounding at exponent
    // 15 can carry to 2^16, beyond the largest half: saturate to ±65504 as values above do.
    let quantum = 2f32.powi(exp.max(-14) - 10);
    let rounded = ((c as f64 / quantum as f64).round_ties_even() * quantum as f64) as f32;
    rounded.clamp(-65504.0, 65504.0)
}

/// Errors creating or filling textures.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum TextureError {
    /// Zero or too large a size, or a cube face that is not square.
    #[error("invalid texture size {width}x{height}x{depth} for {target:?}: sides must be 1..={max}{extra}")]
    InvalidSize {
        /// The target.
        target: TextureTarget,
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// Requested depth.
        depth: u32,
        /// The limit.
        max: u32,
        /// More explanation.
        extra: &'static str,
    },
    /// Level data of the wrong length.
    #[error("texture level {level} face {face}: {got} texels given, {expected} expected")]
    WrongLength {
        /// Level.
        level: u32,
        /// Cube face (0 for other targets).
        face: u32,
        /// Texels given.
        got: usize,
        /// Texels expected.
        expected: usize,
    },
    /// A level beyond the mipmap chain.
    #[error("texture level {level} does not exist: the chain has {levels} levels")]
    NoSuchLevel {
        /// Requested level.
        level: u32,
        /// Levels in the chain.
        levels: u32,
    },
}

/// One mipmap level of one face: texels in row-major order, row 0 first (t = 0), then slices.
#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    /// Width in texels.
    pub width: u32,
    /// Height in texels (1 for 1D).
    pub height: u32,
    /// Depth in texels (1 except 3D).
    pub depth: u32,
    /// Stored texels (unused while the level is a render target's surface).
    pub texels: Vec<[f32; 4]>,
    /// A render target's surface this level reads in place (render to texture, no copy).
    pub(crate) target: Option<TargetTexels>,
}

/// A render target's buffer used as a texture level, read in its tiled layout.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum TargetTexels {
    /// An RGBA8 colour buffer: texels k / 255.
    Rgba8(crate::target::Surface<[u8; 4]>),
    /// An RGBA32F colour buffer.
    Rgba32F(crate::target::Surface<[f32; 4]>),
    /// A 24-bit depth buffer: texels k / (2^24 − 1) in red.
    D24(crate::target::Surface<u32>),
    /// A float depth buffer.
    D32F(crate::target::Surface<f32>),
}

impl TargetTexels {
    #[inline(always)]
    fn texel(&self, i: u32, j: u32) -> [f32; 4] {
        match self {
            TargetTexels::Rgba8(s) => s.get(i, j).map(|c| c as f32 / 255.0),
            TargetTexels::Rgba32F(s) => s.get(i, j),
            TargetTexels::D24(s) => [s.get(i, j) as f32 / 16_777_215.0, 0.0, 0.0, 1.0],
            TargetTexels::D32F(s) => [s.get(i, j), 0.0, 0.0, 1.0],
        }
    }
}

/// Where one level of one face lies in [`PackedTexels::words`] (row-major, row 0 first).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PackedLevel {
    /// Index of the level's first texel.
    pub(crate) offset: u32,
    /// Width in texels.
    pub(crate) width: u32,
    /// Height in texels.
    pub(crate) height: u32,
    /// Depth in texels (1 except 3D).
    pub(crate) depth: u32,
    /// Whether the words hold the level's texels (not while it is a render target's surface).
    pub(crate) valid: bool,
}

/// The texels of every level of every face of a unorm8 texture packed as RGBA8 (red in the low
/// byte) in one buffer, so the sampler's stamp kernels read 4 bytes a texel instead of 16 and
/// lanes on different levels and faces gather from one base. `k as f32 / 255.0` gives back the
/// stored value bit for bit. Empty for other formats.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct PackedTexels {
    /// All packed texels, face by face, each face's levels in order.
    pub(crate) words: Vec<u32>,
    /// `levels[face · levels_per_face + level]`.
    pub(crate) levels: Vec<PackedLevel>,
    /// Levels in each face's chain.
    pub(crate) levels_per_face: usize,
    /// True when every level is valid (the kernels then read any level from the words).
    pub(crate) complete: bool,
    /// Where each of the first 16 levels of a face starts inside the face's words: level l of
    /// face f starts at f · `face_words` + `level_origins[l]` (every face's chain has the same
    /// sizes), so a kernel finds it without reading the table.
    pub(crate) level_origins: [u32; 16],
    /// The words of one face's chain.
    pub(crate) face_words: u32,
}

impl PackedTexels {
    /// Zeroed words for every level of `faces` chains of level-0 size `width × height × depth`
    /// (the zero texels a new texture holds), or nothing for formats other than unorm8.
    fn new(format: TextureFormat, faces: usize, levels: u32, width: u32, height: u32, depth: u32) -> Self {
        if !format.is_unorm8() {
            return PackedTexels::default();
        }
        let mut table = Vec::with_capacity(faces * levels as usize);
        let mut offset = 0u64;
        for _ in 0..faces {
            for l in 0..levels {
                let (w, h, d) = ((width >> l).max(1), (height >> l).max(1), (depth >> l).max(1));
                // Texels beyond u32 offsets (never reached: 2^28 texels per 3D texture, 6 · 4/3 ·
                // 2^28 per cube) would leave the level unpacked.
                let valid = offset + (w as u64 * h as u64 * d as u64) <= u32::MAX as u64;
                table.push(PackedLevel { offset: offset as u32, width: w, height: h, depth: d, valid });
                offset += if valid { w as u64 * h as u64 * d as u64 } else { 0 };
            }
        }
        let complete = table.iter().all(|e| e.valid);
        let mut level_origins = [0u32; 16];
        for (origin, level) in level_origins.iter_mut().zip(&table) {
            *origin = level.offset;
        }
        // Offsets of valid levels fit in u32, and so does one face of a complete buffer.
        let face_words = u32::try_from(offset / faces.max(1) as u64).unwrap_or(u32::MAX);
        PackedTexels {
            words: vec![0; offset as usize],
            levels: table,
            levels_per_face: levels as usize,
            complete,
            level_origins,
            face_words,
        }
    }

    /// The packed words of level `level` of `face`, when valid.
    #[inline(always)]
    pub(crate) fn level(&self, face: usize, level: u32) -> Option<&[u32]> {
        let entry = self.levels.get(face * self.levels_per_face + level as usize)?;
        if !entry.valid {
            return None;
        }
        let start = entry.offset as usize;
        let len = entry.width as usize * entry.height as usize * entry.depth as usize;
        self.words.get(start..start + len)
    }

    /// Rewrites the words of level `level` of `face` from its texels after they changed: valid
    /// only when every channel round-trips exactly and the level is not a render target
    /// (otherwise the kernels read the f32 texels or the target).
    fn store(&mut self, face: usize, level: usize, texels: &Level) {
        let Some(entry) = self.levels.get_mut(face * self.levels_per_face + level) else {
            return;
        };
        entry.valid = false;
        let start = entry.offset as usize;
        let packable = texels.target.is_none() && start + texels.texels.len() <= self.words.len();
        if packable && pack_words(&texels.texels, &mut self.words[start..start + texels.texels.len()]) {
            entry.valid = true;
        }
        self.complete = self.levels.iter().all(|e| e.valid);
    }

    /// Marks level `level` of `face` as not packed (it now reads a render target in place).
    fn invalidate(&mut self, face: usize, level: usize) {
        if let Some(entry) = self.levels.get_mut(face * self.levels_per_face + level) {
            entry.valid = false;
            self.complete = false;
        }
    }
}

/// Packs texels k / 255 into RGBA8 words; false when some channel is not exactly k / 255.
fn pack_words(texels: &[[f32; 4]], words: &mut [u32]) -> bool {
    for (t, out) in texels.iter().zip(words.iter_mut()) {
        let mut word = 0u32;
        for (c, &v) in t.iter().enumerate() {
            let k = (v * 255.0).round();
            if !(0.0..=255.0).contains(&k) || (k / 255.0).to_bits() != v.to_bits() {
                return false;
            }
            word |= (k as u32) << (8 * c);
        }
        *out = word;
    }
    true
}

impl Level {
    /// The texel at (i, j, k), which must be inside the level.
    #[inline(always)]
    pub fn texel(&self, i: u32, j: u32, k: u32) -> [f32; 4] {
        if let Some(target) = &self.target {
            return target.texel(i, j);
        }
        self.texels[((k * self.height + j) * self.width + i) as usize]
    }

    /// True when the level reads a render target's surface in place.
    pub fn is_render_target(&self) -> bool {
        self.target.is_some()
    }

    /// Turns a render-target level into ordinary texels (before it is written by an upload or
    /// a copy).
    fn materialize(&mut self, format: TextureFormat) {
        if let Some(target) = self.target.take() {
            self.texels = (0..self.height)
                .flat_map(|j| (0..self.width).map(move |i| (i, j)))
                .map(|(i, j)| format.store(target.texel(i, j)))
                .collect();
        }
    }
}

/// A texture: its target, format and the full mipmap chain of each face. Levels not uploaded
/// hold zeros; a texture whose used levels are incomplete samples as GL's incomplete texture.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    target: TextureTarget,
    format: TextureFormat,
    /// `faces[face][level]`: one face except for cube maps (six).
    faces: Vec<Vec<Level>>,
    /// `defined[face][level]`: whether the level was given (uploaded or generated); undefined
    /// levels make the texture incomplete for filters that read them (3.8.10).
    defined: Vec<Vec<bool>>,
    /// Bit l set when level l is defined on every face (`defined` summarized for the sampler's
    /// completeness check on each stamp).
    defined_everywhere: u64,
    /// The RGBA8 copy of every level for unorm8 formats.
    packed: PackedTexels,
}

/// Number of levels of a full mipmap chain for a level-0 size (3.8.8): ⌊log2 max⌋ + 1.
pub fn level_count(width: u32, height: u32, depth: u32) -> u32 {
    32 - width.max(height).max(depth).max(1).leading_zeros()
}

impl Texture {
    /// A texture of the given level-0 size with a full chain of zeroed levels.
    pub fn new(
        target: TextureTarget,
        format: TextureFormat,
        width: u32,
        height: u32,
        depth: u32,
    ) -> Result<Self, TextureError> {
        let (height, depth) = match target {
            TextureTarget::D1 => (1, 1),
            TextureTarget::D2 | TextureTarget::Cube => (height, 1),
            TextureTarget::D3 => (height, depth),
        };
        let bad = |extra| TextureError::InvalidSize { target, width, height, depth, max: MAX_TEXTURE_SIZE, extra };
        let valid = |n: u32| (1..=MAX_TEXTURE_SIZE).contains(&n);
        if !(valid(width) && valid(height) && valid(depth)) {
            return Err(bad(""));
        }
        if target == TextureTarget::D3 && (width as u64 * height as u64 * depth as u64) > (1 << 28) {
            return Err(bad(" and at most 2^28 texels"));
        }
        if target == TextureTarget::Cube && width != height {
            return Err(bad(" (cube faces are square)"));
        }
        let levels = level_count(width, height, depth);
        let face_count = if target == TextureTarget::Cube { 6 } else { 1 };
        let chain = (0..levels)
            .map(|l| {
                let (w, h, d) = ((width >> l).max(1), (height >> l).max(1), (depth >> l).max(1));
                let n = (w * h * d) as usize;
                Level { width: w, height: h, depth: d, texels: vec![[0.0; 4]; n], target: None }
            })
            .collect::<Vec<_>>();
        Ok(Texture {
            target,
            format,
            faces: vec![chain; face_count],
            defined: vec![vec![false; levels as usize]; face_count],
            defined_everywhere: 0,
            packed: PackedTexels::new(format, face_count, levels, width, height, depth),
        })
    }

    /// A 2D texture with level 0 given as RGBA floats (row 0 first).
    pub fn from_rgba_2d(
        format: TextureFormat,
        width: u32,
        height: u32,
        texels: &[[f32; 4]],
    ) -> Result<Self, TextureError> {
        let mut t = Texture::new(TextureTarget::D2, format, width, height, 1)?;
        t.upload(0, 0, texels)?;
        Ok(t)
    }

    /// The target.
    pub fn target(&self) -> TextureTarget {
        self.target
    }

    /// The internal format.
    pub fn format(&self) -> TextureFormat {
        self.format
    }

    /// Number of mipmap levels in the chain.
    pub fn levels(&self) -> u32 {
        self.faces[0].len() as u32
    }

    /// Level `level` of face `face` (0 except for cube maps, 0..6 in +X −X +Y −Y +Z −Z order).
    #[inline(always)]
    pub fn level(&self, face: usize, level: u32) -> &Level {
        &self.faces[face][level as usize]
    }

    /// The packed RGBA8 copy of every level (empty for formats other than unorm8).
    #[inline(always)]
    pub(crate) fn packed(&self) -> &PackedTexels {
        &self.packed
    }

    /// Replaces level `level` of `face` with `texels` (RGBA floats, row 0 first), converted to
    /// the texture's format.
    pub fn upload_face(&mut self, face: u32, level: u32, texels: &[[f32; 4]]) -> Result<(), TextureError> {
        let levels = self.levels();
        if level >= levels {
            return Err(TextureError::NoSuchLevel { level, levels });
        }
        let format = self.format;
        let faces = self.faces.len() as u32;
        let target = self.target;
        let Some(chain) = self.faces.get_mut(face as usize) else {
            let (width, height, depth) = (0, 0, 0);
            return Err(TextureError::InvalidSize {
                target,
                width,
                height,
                depth,
                max: faces,
                extra: " (no such face)",
            });
        };
        let l = &mut chain[level as usize];
        l.materialize(format);
        if texels.len() != l.texels.len() {
            return Err(TextureError::WrongLength { level, face, got: texels.len(), expected: l.texels.len() });
        }
        for (dst, src) in l.texels.iter_mut().zip(texels) {
            *dst = format.store(*src);
        }
        self.packed.store(face as usize, level as usize, &self.faces[face as usize][level as usize]);
        self.defined[face as usize][level as usize] = true;
        self.summarize_defined();
        Ok(())
    }

    /// Whether level `level` of every face has been given (uploaded, generated or copied into
    /// after definition).
    #[inline]
    pub fn is_level_defined(&self, level: u32) -> bool {
        level < 64 && self.defined_everywhere & (1 << level) != 0
    }

    /// Recomputes `defined_everywhere` after `defined` changed.
    fn summarize_defined(&mut self) {
        let levels = self.levels().min(64);
        self.defined_everywhere = (0..levels)
            .filter(|&l| self.defined.iter().all(|face| face[l as usize]))
            .fold(0, |mask, l| mask | (1 << l));
    }

    /// [`Self::upload_face`] for face 0.
    pub fn upload(&mut self, _face: u32, level: u32, texels: &[[f32; 4]]) -> Result<(), TextureError> {
        self.upload_face(0, level, texels)
    }

    /// Render to texture: the colour buffer (or, with `depth`, the depth buffer) of a rendered
    /// framebuffer becomes level 0 of a 2D texture, read in place in its tiled layout — no copy.
    /// RGBA8 becomes TextureFormat::Rgba8, RGBA32F Rgba32F, D24 Depth24, D32F Depth32F. Levels
    /// above 0 are undefined until uploaded or generated.
    pub fn from_render_target(target: crate::target::Framebuffer, depth: bool) -> Result<Self, TextureError> {
        let (w, h) = (target.width(), target.height());
        let (format, storage) = take_target(target, depth)?;
        let mut texture = Texture::new(TextureTarget::D2, format, w, h, 1)?;
        let level = &mut texture.faces[0][0];
        level.texels = Vec::new();
        level.target = Some(storage);
        texture.packed.invalidate(0, 0);
        texture.defined[0][0] = true;
        texture.summarize_defined();
        Ok(texture)
    }

    /// Render to one cube face: `target`'s colour (or depth) buffer becomes level 0 of `face`, read
    /// in place. The target must be square, of the cube's size, and of the texture's format.
    pub fn set_face_from_render_target(
        &mut self,
        face: u32,
        target: crate::target::Framebuffer,
        depth: bool,
    ) -> Result<(), TextureError> {
        let (w, h) = (target.width(), target.height());
        let expected = (self.faces[0][0].width, self.faces[0][0].height);
        let bad = |extra| TextureError::InvalidSize {
            target: self.target,
            width: w,
            height: h,
            depth: 1,
            max: expected.0,
            extra,
        };
        if (w, h) != expected {
            return Err(bad(" (the render target must match the texture level)"));
        }
        let (format, storage) = take_target(target, depth)?;
        if format != self.format {
            return Err(bad(" (the render target's format differs from the texture's)"));
        }
        let Some(chain) = self.faces.get_mut(face as usize) else {
            return Err(bad(" (no such face)"));
        };
        chain[0].texels = Vec::new();
        chain[0].target = Some(storage);
        self.packed.invalidate(face as usize, 0);
        self.defined[face as usize][0] = true;
        self.summarize_defined();
        Ok(())
    }

    /// [`Texture::set_face_from_render_target`] on a copy of this texture, without copying the
    /// texels of the level the render target replaces (a shadow map's placeholder level is
    /// megabytes that each frame's render-to-texture would otherwise clone and drop).
    pub fn with_face_from_render_target(
        &self,
        face: u32,
        target: crate::target::Framebuffer,
        depth: bool,
    ) -> Result<Texture, TextureError> {
        let faces = self
            .faces
            .iter()
            .enumerate()
            .map(|(f, chain)| {
                chain
                    .iter()
                    .enumerate()
                    .map(|(l, level)| {
                        if f == face as usize && l == 0 {
                            Level { texels: Vec::new(), target: None, ..*level }
                        } else {
                            level.clone()
                        }
                    })
                    .collect()
            })
            .collect();
        let mut texture = Texture {
            target: self.target,
            format: self.format,
            faces,
            defined: self.defined.clone(),
            defined_everywhere: self.defined_everywhere,
            packed: self.packed.clone(),
        };
        texture.set_face_from_render_target(face, target, depth)?;
        Ok(texture)
    }

    /// glCopyTexSubImage: copies the `width × height` rectangle of `source`'s colour buffer at
    /// (x, y) (GL orientation, lower-left origin) into level `level` of `face` at texel
    /// (xoffset, yoffset), converted to the texture's format (4.3.2 read conversions: RGBA8 to
    /// k/255). Pixels outside the framebuffer leave their texels unchanged (GL leaves them
    /// undefined). Rendering into a texture is a render followed by this copy of the whole target.
    #[allow(clippy::too_many_arguments)]
    pub fn copy_from_framebuffer(
        &mut self,
        face: u32,
        level: u32,
        xoffset: u32,
        yoffset: u32,
        source: &crate::target::Framebuffer,
        rect: crate::state::Rect,
    ) -> Result<(), TextureError> {
        let levels = self.levels();
        if level >= levels {
            return Err(TextureError::NoSuchLevel { level, levels });
        }
        let format = self.format;
        let target = self.target;
        let Some(chain) = self.faces.get_mut(face as usize) else {
            return Err(TextureError::InvalidSize {
                target,
                width: 0,
                height: 0,
                depth: 0,
                max: 6,
                extra: " (no such face)",
            });
        };
        let l = &mut chain[level as usize];
        l.materialize(format);
        if xoffset.saturating_add(rect.width) > l.width || yoffset.saturating_add(rect.height) > l.height {
            return Err(TextureError::InvalidSize {
                target,
                width: xoffset.saturating_add(rect.width),
                height: yoffset.saturating_add(rect.height),
                depth: 1,
                max: l.width.max(l.height),
                extra: " (copy region exceeds the level)",
            });
        }
        let depth_copy = format.is_depth();
        for j in 0..rect.height {
            for i in 0..rect.width {
                let (x, y) = (rect.x as i64 + i as i64, rect.y as i64 + j as i64);
                if x < 0 || y < 0 || x >= source.width() as i64 || y >= source.height() as i64 {
                    continue;
                }
                let (x, y) = (x as u32, y as u32);
                let value = if depth_copy {
                    match &source.depth {
                        Some(crate::target::DepthBuffer::D24(s)) => [s.get(x, y) as f32 / 16_777_215.0, 0.0, 0.0, 1.0],
                        Some(crate::target::DepthBuffer::D32F(s)) => [s.get(x, y), 0.0, 0.0, 1.0],
                        None => continue,
                    }
                } else {
                    match &source.color {
                        Some(crate::target::ColorBuffer::Rgba8(s)) => s.get(x, y).map(|c| c as f32 / 255.0),
                        Some(crate::target::ColorBuffer::Rgba32F(s)) => s.get(x, y),
                        None => continue,
                    }
                };
                let index = ((yoffset + j) * l.width + xoffset + i) as usize;
                l.texels[index] = format.store(value);
            }
        }
        self.packed.store(face as usize, level as usize, &self.faces[face as usize][level as usize]);
        Ok(())
    }

    /// Generates levels 1.. from level 0 of each face with a box filter (average of the 2×2(×2)
    /// texels below, in float, each level quantized to the format separately). With
    /// `renormalize`, texels are treated as normals encoded c = (n + 1) / 2 and renormalized per
    /// level (normal-map mode).
    pub fn generate_mipmaps(&mut self, renormalize: bool) {
        for face in &mut self.defined {
            face.fill(true);
        }
        self.summarize_defined();
        let format = self.format;
        for chain in &mut self.faces {
            for level in chain.iter_mut().skip(1) {
                level.materialize(format);
            }
        }
        for (face, chain) in self.faces.iter_mut().enumerate() {
            for level in 1..chain.len() {
                let (above, below) = chain.split_at_mut(level);
                let src = &above[level - 1];
                let dst = &mut below[0];
                for k in 0..dst.depth {
                    for j in 0..dst.height {
                        for i in 0..dst.width {
                            let mut sum = [0.0f64; 4];
                            let mut n = 0.0;
                            for dk in 0..2u32.min(src.depth) {
                                for dj in 0..2u32.min(src.height) {
                                    for di in 0..2u32.min(src.width) {
                                        let t = src.texel(
                                            (2 * i + di).min(src.width - 1),
                                            (2 * j + dj).min(src.height - 1),
                                            (2 * k + dk).min(src.depth - 1),
                                        );
                                        for c in 0..4 {
                                            sum[c] += t[c] as f64;
                                        }
                                        n += 1.0;
                                    }
                                }
                            }
                            let mut avg = sum.map(|s| (s / n) as f32);
                            if renormalize {
                                let v = [avg[0] * 2.0 - 1.0, avg[1] * 2.0 - 1.0, avg[2] * 2.0 - 1.0];
                                let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                                if len > 0.0 {
                                    for c in 0..3 {
                                        avg[c] = (v[c] / len + 1.0) * 0.5;
                                    }
                                }
                            }
                            let index = ((k * dst.height + j) * dst.width + i) as usize;
                            dst.texels[index] = format.store(avg);
                        }
                    }
                }
                self.packed.store(face, level, dst);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chains_have_floor_log2_plus_one_levels() {
        assert_eq!(level_count(1, 1, 1), 1);
        assert_eq!(level_count(256, 64, 1), 9);
        assert_eq!(level_count(5, 3, 1), 3);
        let t = Texture::new(TextureTarget::D2, TextureFormat::Rgba8, 5, 3, 1).unwrap();
        assert_eq!(t.levels(), 3);
        assert_eq!((t.level(0, 1).width, t.level(0, 1).height), (2, 1));
        assert_eq!((t.level(0, 2).width, t.level(0, 2).height), (1, 1));
    }

    #[test]
    fn formats_expand_by_table_3_21() {
        assert_eq!(TextureFormat::Alpha8.store([0.5, 0.5, 0.5, 1.0]), [0.0, 0.0, 0.0, 1.0]);
        assert_eq!(TextureFormat::Luminance8.store([1.0, 0.0, 0.0, 0.0]), [1.0, 1.0, 1.0, 1.0]);
        assert_eq!(TextureFormat::Intensity8.store([0.0, 0.0, 0.0, 0.0]), [0.0; 4]);
        assert_eq!(TextureFormat::Rgb8.store([0.0, 1.0, 0.0, 0.0]), [0.0, 1.0, 0.0, 1.0]);
        assert_eq!(TextureFormat::Rgba8.store([0.5, 0.0, 0.0, 0.0])[0], 128.0 / 255.0);
        assert_eq!(TextureFormat::Rgba16F.store([1.0 / 3.0, 0.0, 0.0, 0.0])[0], 0.333_251_95);
        assert!((srgb_to_linear(0.5) - 0.214_041).abs() < 1e-6);
    }

    #[test]
    fn box_mipmaps_average_and_normal_maps_renormalize() {
        let texels = [[1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0], [0.0, 0.0, 1.0, 1.0], [1.0, 1.0, 1.0, 1.0]];
        let mut t = Texture::from_rgba_2d(TextureFormat::Rgba32F, 2, 2, &texels).unwrap();
        t.generate_mipmaps(false);
        assert_eq!(t.level(0, 1).texels[0], [0.5, 0.5, 0.5, 1.0]);
        let n = |x: f32, y: f32, z: f32| [(x + 1.0) / 2.0, (y + 1.0) / 2.0, (z + 1.0) / 2.0, 1.0];
        let normals = [n(1.0, 0.0, 0.0), n(0.0, 0.0, 1.0), n(0.0, 0.0, 1.0), n(1.0, 0.0, 0.0)];
        let mut t = Texture::from_rgba_2d(TextureFormat::Rgba32F, 2, 2, &normals).unwrap();
        t.generate_mipmaps(true);
        let m = t.level(0, 1).texels[0];
        let v = [m[0] * 2.0 - 1.0, m[1] * 2.0 - 1.0, m[2] * 2.0 - 1.0];
        assert!(((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn bad_sizes_are_errors() {
        assert!(Texture::new(TextureTarget::D2, TextureFormat::Rgba8, 0, 4, 1).is_err());
        assert!(Texture::new(TextureTarget::Cube, TextureFormat::Rgba8, 8, 4, 1).is_err());
        assert!(Texture::new(TextureTarget::D2, TextureFormat::Rgba8, MAX_TEXTURE_SIZE + 1, 4, 1).is_err());
        let mut t = Texture::new(TextureTarget::D2, TextureFormat::Rgba8, 4, 4, 1).unwrap();
        assert!(matches!(t.upload(0, 0, &[[0.0; 4]; 3]), Err(TextureError::WrongLength { .. })));
        assert!(matches!(t.upload(0, 9, &[[0.0; 4]; 1]), Err(TextureError::NoSuchLevel { .. })));
    }
}
