//! Image files as textures: PNG, JPEG, Radiance HDR and OpenEXR read into `softgpu::Texture`, and OpenEXR output.
//!
//! Formats are recognised from the file's content, never from its extension. Every image's header
//! is read before any texel is decoded, so a header claiming a size beyond
//! [`softgpu::MAX_TARGET_SIZE`] per side is an [`ImageError::TooLarge`], never an allocation.
//!
//! Orientation: image files store their top row first; GL's t = 0 is the bottom row of a 2D
//! texture. [`ImageOptions::flip_rows`] (the default) makes the file's bottom row texture row 0, so
//! a quad with (s, t) = (0, 0) at its bottom-left corner shows the picture upright.

use std::io::{self, Cursor};
use std::path::{Path, PathBuf};

use image::{DynamicImage, ImageFormat, ImageReader};
use softgpu::{Texture, TextureFormat, MAX_TARGET_SIZE};

/// Most bytes a decoder may allocate while decoding one image (1 GiB).
pub const MAX_DECODE_BYTES: u64 = 1 << 30;

/// How an image file becomes a texture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageOptions {
    /// 8-bit colour is sRGB-encoded: the texture is `Srgb8Alpha8` (decoded to linear when
    /// sampled). Ignored for floating-point images (HDR, EXR), which are linear.
    pub srgb: bool,
    /// Generate the full mipmap chain (box filter) after loading level 0.
    pub mipmaps: bool,
    /// Make the file's bottom row texture row 0 (t = 0), so images appear upright in GL's
    /// convention. Does not apply to cube maps (see [`crate::environment`]), whose faces are
    /// stored top row first as Table 3.19 expects.
    pub flip_rows: bool,
}

impl Default for ImageOptions {
    fn default() -> Self {
        ImageOptions { srgb: false, mipmaps: true, flip_rows: true }
    }
}

/// Why an image file could not become a texture. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    /// The file does not exist.
    #[error("{}: no such file", .path.display())]
    Missing {
        /// The file.
        path: PathBuf,
    },
    /// The file exists but could not be read.
    #[error("{}: cannot read: {source}", .path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: io::Error,
    },
    /// The content is not a valid image of a supported format.
    #[error("{}: not a valid PNG/JPEG/HDR/EXR image: {reason}", .path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// What the decoder found wrong.
        reason: String,
    },
    /// The header claims a size beyond the limit.
    #[error("{}: the image header claims {width}x{height}, more than the limit of {max} per side", .path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Width claimed by the header.
        width: u32,
        /// Height claimed by the header.
        height: u32,
        /// The limit, [`softgpu::MAX_TARGET_SIZE`].
        max: u32,
    },
    /// A valid image this loader cannot use (another format, too much memory, ...).
    #[error("{}: unsupported image: {reason}", .path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Images that cannot form a cube map (not square, sizes differ, a cross of the wrong shape).
    #[error("{}: cannot make a cube map: {reason}", .path.display())]
    Faces {
        /// The offending file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

/// A decoded image: RGBA floats, top row first, as the file stores it.
#[derive(Clone, Debug, PartialEq)]
pub struct DecodedImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Pixels, row-major, the file's top row first. 8- and 16-bit channels are normalized to
    /// [0, 1] (still sRGB-encoded if the file is); float images keep their linear values.
    pub rgba: Vec<[f32; 4]>,
    /// True for floating-point images (Radiance HDR, OpenEXR).
    pub float: bool,
}

impl DecodedImage {
    /// The pixel at column `x`, row `y` (row 0 at the top), which must be inside the image.
    pub fn pixel(&self, x: u32, y: u32) -> [f32; 4] {
        self.rgba[(y * self.width + x) as usize]
    }

    /// The texture format the image gets: `Rgba32F` for float images, else `Rgba8` or
    /// `Srgb8Alpha8`.
    pub fn texture_format(&self, srgb: bool) -> TextureFormat {
        match (self.float, srgb) {
            (true, _) => TextureFormat::Rgba32F,
            (false, true) => TextureFormat::Srgb8Alpha8,
            (false, false) => TextureFormat::Rgba8,
        }
    }
}

/// Opens the file for reading.
fn open(path: &Path) -> Result<io::BufReader<std::fs::File>, ImageError> {
    std::fs::File::open(path).map(io::BufReader::new).map_err(|source| open_error(path, source))
}

fn open_error(path: &Path, source: io::Error) -> ImageError {
    match source.kind() {
        io::ErrorKind::NotFound => ImageError::Missing { path: path.to_path_buf() },
        _ => ImageError::Read { path: path.to_path_buf(), source },
    }
}

/// The file's first bytes (at most 16), for recognising its format.
fn file_head(path: &Path) -> Result<Vec<u8>, ImageError> {
    let mut head = Vec::with_capacity(16);
    let file = std::fs::File::open(path).map_err(|e| open_error(path, e))?;
    io::Read::read_to_end(&mut io::Read::take(file, 16), &mut head)
        .map_err(|source| ImageError::Read { path: path.to_path_buf(), source })?;
    Ok(head)
}

/// The format an image's first bytes announce; the extension plays no part.
fn sniff(path: &Path, head: &[u8]) -> Result<ImageFormat, ImageError> {
    let p = || path.to_path_buf();
    match image::guess_format(head) {
        Ok(f @ (ImageFormat::Png | ImageFormat::Jpeg | ImageFormat::Hdr | ImageFormat::OpenExr)) => Ok(f),
        Ok(other) => Err(ImageError::Unsupported {
            path: p(),
            reason: format!(
                "{} images are not supported; use PNG, JPEG, Radiance HDR or OpenEXR",
                other.extensions_str().first().copied().unwrap_or("this kind of").to_uppercase()
            ),
        }),
        Err(_) if head.is_empty() => Err(ImageError::Decode { path: p(), reason: "the file is empty".to_string() }),
        Err(_) => {
            let hex: Vec<String> = head.iter().take(8).map(|b| format!("{b:02x}")).collect();
            Err(ImageError::Decode {
                path: p(),
                reason: format!("unrecognised content (it starts with bytes {})", hex.join(" ")),
            })
        }
    }
}

/// A decoder's error as ours: truncated files are decode errors, memory limits unsupported.
fn decode_error(path: &Path, e: image::ImageError) -> ImageError {
    let p = path.to_path_buf();
    match e {
        image::ImageError::Limits(l) => {
            ImageError::Unsupported { path: p, reason: format!("decoding needs more memory than allowed ({l})") }
        }
        image::ImageError::IoError(source) if source.kind() == io::ErrorKind::UnexpectedEof => {
            ImageError::Decode { path: p, reason: "the file ends early (truncated?)".to_string() }
        }
        image::ImageError::IoError(source) => ImageError::Read { path: p, source },
        e => ImageError::Decode { path: p, reason: e.to_string() },
    }
}

/// Reads and decodes an image file (PNG, JPEG, Radiance HDR or OpenEXR, recognised from its
/// content) after checking the header's size against [`softgpu::MAX_TARGET_SIZE`].
pub fn read_image(path: &Path) -> Result<DecodedImage, ImageError> {
    if path.is_dir() {
        return Err(ImageError::Read {
            path: path.to_path_buf(),
            source: io::Error::other("is a directory, not an image file"),
        });
    }
    let head = file_head(path)?;
    decode_with(path, &head, || open(path))
}

/// Decodes an image held in memory (embedded assets) exactly as [`read_image`] decodes a file;
/// `name` names it in errors.
pub fn decode_image(name: &Path, bytes: &[u8]) -> Result<DecodedImage, ImageError> {
    decode_with(name, &bytes[..bytes.len().min(16)], || Ok(Cursor::new(bytes)))
}

/// Recognises the format from `head`, checks the header's size, then decodes under limits; `open`
/// gives a fresh reader of the whole image each time it is called.
fn decode_with<R: io::BufRead + io::Seek>(
    path: &Path,
    head: &[u8],
    open: impl Fn() -> Result<R, ImageError>,
) -> Result<DecodedImage, ImageError> {
    let p = || path.to_path_buf();
    let format = sniff(path, head)?;
    let reader = || open().map(|r| ImageReader::with_format(r, format));
    // The header alone: no texels are allocated.
    let (width, height) = reader()?.into_dimensions().map_err(|e| decode_error(path, e))?;
    if width > MAX_TARGET_SIZE || height > MAX_TARGET_SIZE {
        return Err(ImageError::TooLarge { path: p(), width, height, max: MAX_TARGET_SIZE });
    }
    if width == 0 || height == 0 {
        return Err(ImageError::Decode { path: p(), reason: format!("the header claims {width}x{height} pixels") });
    }
    let mut reader = reader()?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_TARGET_SIZE);
    limits.max_image_height = Some(MAX_TARGET_SIZE);
    limits.max_alloc = Some(MAX_DECODE_BYTES);
    reader.limits(limits);
    let decoded = reader.decode().map_err(|e| decode_error(path, e))?;
    if decoded.width() != width || decoded.height() != height {
        return Err(ImageError::Decode {
            path: p(),
            reason: format!("the header claims {width}x{height} but {}x{} decoded", decoded.width(), decoded.height()),
        });
    }
    Ok(to_rgba(decoded))
}

fn to_rgba(image: DynamicImage) -> DecodedImage {
    let (width, height) = (image.width(), image.height());
    let float = matches!(image, DynamicImage::ImageRgb32F(_) | DynamicImage::ImageRgba32F(_));
    let sixteen = matches!(
        image,
        DynamicImage::ImageLuma16(_)
            | DynamicImage::ImageLumaA16(_)
            | DynamicImage::ImageRgb16(_)
            | DynamicImage::ImageRgba16(_)
    );
    let rgba: Vec<[f32; 4]> = if float {
        image.into_rgba32f().pixels().map(|p| p.0).collect()
    } else if sixteen {
        image.into_rgba16().pixels().map(|p| p.0.map(|c| c as f32 / 65535.0)).collect()
    } else {
        image.into_rgba8().pixels().map(|p| p.0.map(|c| c as f32 / 255.0)).collect()
    };
    DecodedImage { width, height, rgba, float }
}

/// Loads an image file as a 2D texture. 8- and 16-bit images become `Rgba8` (or `Srgb8Alpha8`
/// with `options.srgb`), Radiance HDR and OpenEXR `Rgba32F`. See [`ImageOptions`] for row order
/// and mipmaps.
pub fn load_texture(path: &Path, options: ImageOptions) -> Result<Texture, ImageError> {
    let image = read_image(path)?;
    let (w, h) = (image.width as usize, image.height as usize);
    let texels: Vec<[f32; 4]> = if options.flip_rows {
        let mut flipped = Vec::with_capacity(image.rgba.len());
        for row in image.rgba.chunks_exact(w).rev() {
            flipped.extend_from_slice(row);
        }
        flipped
    } else {
        image.rgba.clone()
    };
    debug_assert_eq!(texels.len(), w * h);
    let mut texture = Texture::from_rgba_2d(image.texture_format(options.srgb), image.width, image.height, &texels)
        .map_err(|e| ImageError::Unsupported { path: path.to_path_buf(), reason: e.to_string() })?;
    if options.mipmaps {
        texture.generate_mipmaps(false);
    }
    Ok(texture)
}

/// Writes RGBA float pixels (rows top-down) as an OpenEXR file (32-bit float channels). The file
/// is written to a temporary name beside the target and renamed, so a failed write never leaves
/// a partial file under the requested name.
pub fn write_exr_rgba32f(path: &Path, width: u32, height: u32, rgba_top_down: &[[f32; 4]]) -> io::Result<()> {
    if width == 0 || height == 0 || width > MAX_TARGET_SIZE || height > MAX_TARGET_SIZE {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{}: cannot write a {width}x{height} image (sides must be 1..={MAX_TARGET_SIZE})", path.display()),
        ));
    }
    if rgba_top_down.len() as u64 != width as u64 * height as u64 {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{}: {} pixels given for a {width}x{height} image", path.display(), rgba_top_down.len()),
        ));
    }
    let flat: Vec<f32> = rgba_top_down.iter().flatten().copied().collect();
    let buffer = image::Rgba32FImage::from_raw(width, height, flat)
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "pixel buffer does not match the size"))?;
    let mut bytes = Cursor::new(Vec::new());
    DynamicImage::ImageRgba32F(buffer).write_to(&mut bytes, ImageFormat::OpenExr).map_err(io::Error::other)?;
    let bytes = bytes.into_inner();
    crate::image::write_atomically(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_flip_and_mipmap_linear_colour() {
        assert_eq!(ImageOptions::default(), ImageOptions { srgb: false, mipmaps: true, flip_rows: true });
    }

    #[test]
    fn exr_writer_rejects_mismatched_buffers() {
        let dir = std::env::temp_dir();
        let p = dir.join(format!("softgpu-image-io-{}-bad.exr", std::process::id()));
        assert!(write_exr_rgba32f(&p, 2, 2, &[[0.0; 4]; 3]).is_err());
        assert!(write_exr_rgba32f(&p, 0, 2, &[]).is_err());
        assert!(!p.exists());
    }
}
