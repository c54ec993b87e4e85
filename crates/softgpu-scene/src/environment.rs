//! Cube environment maps from image files: six face images, a cross, or an equirectangular panorama.
//!
//! # Faces
//!
//! Cube textures hold six square faces in GL's order +X, −X, +Y, −Y, +Z, −Z (faces 0..6). A face
//! texel (s, t) is addressed as in Table 3.19 of the GL 2.1 specification (the RenderMan
//! convention): for a direction r with major axis m, s = (sc/|m| + 1)/2, t = (tc/|m| + 1)/2 with
//!
//! | face | sc  | tc  |
//! |------|-----|-----|
//! | +X   | −rz | −ry |
//! | −X   | +rz | −ry |
//! | +Y   | +rx | +rz |
//! | −Y   | +rx | −rz |
//! | +Z   | +rx | −ry |
//! | −Z   | −rx | −ry |
//!
//! so for the four side faces t = 0 is the top (+Y) edge: a face image's top row is t = 0, and
//! faces are uploaded **without** row flipping ([`ImageOptions::flip_rows`] does not apply here).
//! [`cube_direction`] inverts the table.
//!
//! # Crosses ([`cube_from_cross`])
//!
//! A cross is one image of square cells of side n (cells marked `.` are ignored). Faces are copied
//! as stored (no rotation) except where noted; with these placements the edges of neighbouring
//! cells meet exactly as the faces do on the cube.
//!
//! Horizontal cross, 4n wide × 3n high:
//!
//! ```text
//!  .   +Y  .   .
//!  −X  +Z  +X  −Z
//!  .   −Y  .   .
//! ```
//!
//! Vertical cross, 3n wide × 4n high: −Z is stored rotated by 180° (its cell's top row is the
//! face's bottom row, reversed), so that it continues below −Y:
//!
//! ```text
//!  .   +Y  .
//!  −X  +Z  +X
//!  .   −Y  .
//!  .   −Z↻ .
//! ```
//!
//! # Equirectangular panoramas ([`cube_from_equirect`])
//!
//! Directions are (x, y, z) with +Y up, in GL's right-handed eye space (the default camera looks
//! along −Z with +X to its right). A unit direction d has longitude φ = atan2(x, −z) ∈ (−π, π]
//! and latitude θ = asin(y) ∈ [−π/2, π/2]; the panorama's normalized image coordinates (u to the
//! right, v downward, both in [0, 1]) are u = 1/2 + φ/(2π), v = 1/2 − θ/π. So the image's
//! horizontal centre looks along −Z, its right quarter-point along +X, its left and right edges
//! along +Z, and its top row is +Y: seen from inside the cube with the default camera the
//! panorama appears upright and not mirrored. [`equirect_direction`] and [`equirect_uv`] are the
//! two directions of this mapping.

use std::f32::consts::PI;
use std::path::Path;

use glam::Vec3;
use softgpu::{Texture, TextureTarget};

use crate::image_io::{read_image, DecodedImage, ImageError, ImageOptions};

/// Names of the faces in GL's order, as the usual file names spell them.
pub const FACE_NAMES: [&str; 6] = ["posx", "negx", "posy", "negy", "posz", "negz"];

/// The unit direction through face coordinates (s, t) ∈ [0, 1] of cube face `face` (0..6 in the
/// order +X −X +Y −Y +Z −Z): Table 3.19 inverted. A texel (i, j) of an n×n face has its centre at
/// s = (i + ½)/n, t = (j + ½)/n. Faces outside 0..6 give the zero vector.
pub fn cube_direction(face: usize, s: f32, t: f32) -> Vec3 {
    if face >= 6 {
        return Vec3::ZERO;
    }
    Vec3::from(softgpu::sampler::cube_direction(face, s, t)).normalize_or_zero()
}

/// The unit direction of normalized panorama coordinates (u, v) (u to the right, v down, see the
/// module documentation).
pub fn equirect_direction(u: f32, v: f32) -> Vec3 {
    let phi = (u - 0.5) * 2.0 * PI;
    let theta = (0.5 - v) * PI;
    let (sin_t, cos_t) = theta.sin_cos();
    let (sin_p, cos_p) = phi.sin_cos();
    Vec3::new(cos_t * sin_p, sin_t, -cos_t * cos_p)
}

/// The normalized panorama coordinates (u, v) of a direction (need not be unit length; the zero
/// vector gives the centre).
pub fn equirect_uv(d: Vec3) -> (f32, f32) {
    let d = d.normalize_or_zero();
    if d == Vec3::ZERO {
        return (0.5, 0.5);
    }
    let phi = d.x.atan2(-d.z);
    let theta = d.y.clamp(-1.0, 1.0).asin();
    (0.5 + phi / (2.0 * PI), 0.5 - theta / PI)
}

fn faces_error(path: &Path, reason: String) -> ImageError {
    ImageError::Faces { path: path.to_path_buf(), reason }
}

/// Builds the cube texture from six n×n faces (texels top row first, as Table 3.19 addresses
/// them), all float or all not.
fn build_cube(
    path: &Path,
    faces: [Vec<[f32; 4]>; 6],
    n: u32,
    float: bool,
    options: ImageOptions,
) -> Result<Texture, ImageError> {
    let format = DecodedImage { width: n, height: n, rgba: Vec::new(), float }.texture_format(options.srgb);
    let unsupported =
        |e: softgpu::TextureError| ImageError::Unsupported { path: path.to_path_buf(), reason: e.to_string() };
    let mut cube = Texture::new(TextureTarget::Cube, format, n, n, 1).map_err(unsupported)?;
    for (face, texels) in faces.iter().enumerate() {
        cube.upload_face(face as u32, 0, texels).map_err(unsupported)?;
    }
    if options.mipmaps {
        cube.generate_mipmaps(false);
    }
    Ok(cube)
}

/// A cube map from six image files in GL's order +X, −X, +Y, −Y +Z, −Z (posx, negx, posy, negy,
/// posz, negz). Faces must be square, of one size, and all 8-bit/16-bit or all floating point;
/// the error names the offending file and its size. Faces are uploaded top row first (no
/// flipping); `options.flip_rows` is ignored.
pub fn cube_from_faces(paths: [&Path; 6], options: ImageOptions) -> Result<Texture, ImageError> {
    let mut images = Vec::with_capacity(6);
    for path in paths {
        images.push(read_image(path)?);
    }
    cube_from_face_images(paths, images, options)
}

/// [`cube_from_faces`] for six decoded images, named by `paths` in errors.
pub fn cube_from_face_images(
    paths: [&Path; 6],
    decoded: Vec<DecodedImage>,
    options: ImageOptions,
) -> Result<Texture, ImageError> {
    if decoded.len() != 6 {
        return Err(faces_error(paths[0], format!("a cube needs six faces, got {}", decoded.len())));
    }
    let mut images: Vec<DecodedImage> = Vec::with_capacity(6);
    for (face, (path, image)) in paths.iter().zip(decoded).enumerate() {
        if image.width != image.height {
            return Err(faces_error(
                path,
                format!(
                    "face {} ({}) is {}x{}; cube faces must be square",
                    face, FACE_NAMES[face], image.width, image.height
                ),
            ));
        }
        if let Some(first) = images.first() {
            if image.width != first.width {
                return Err(faces_error(
                    path,
                    format!(
                        "face {} ({}) is {}x{} but face 0 ({}, {}) is {}x{}; all faces must be the same size",
                        face,
                        FACE_NAMES[face],
                        image.width,
                        image.height,
                        FACE_NAMES[0],
                        paths[0].display(),
                        first.width,
                        first.height
                    ),
                ));
            }
            if image.float != first.float {
                let kind = |f: bool| if f { "floating point (HDR)" } else { "8/16-bit" };
                return Err(faces_error(
                    path,
                    format!(
                        "face {} ({}) is {} but face 0 ({}) is {}; faces must all be of one kind",
                        face,
                        FACE_NAMES[face],
                        kind(image.float),
                        paths[0].display(),
                        kind(first.float)
                    ),
                ));
            }
        }
        images.push(image);
    }
    let n = images[0].width;
    let float = images[0].float;
    let mut faces = images.into_iter().map(|i| i.rgba);
    let faces: [Vec<[f32; 4]>; 6] = std::array::from_fn(|_| faces.next().unwrap_or_default());
    build_cube(paths[0], faces, n, float, options)
}

/// Which cross layout an image's proportions make.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Cross {
    Horizontal,
    Vertical,
}

/// Cell (column, row) of each face in a cross, and whether it is stored rotated by 180°.
fn cross_cells(layout: Cross) -> [(u32, u32, bool); 6] {
    match layout {
        Cross::Horizontal => [(2, 1, false), (0, 1, false), (1, 0, false), (1, 2, false), (1, 1, false), (3, 1, false)],
        Cross::Vertical => [(2, 1, false), (0, 1, false), (1, 0, false), (1, 2, false), (1, 1, false), (1, 3, true)],
    }
}

/// A cube map from one cross image, horizontal (4n × 3n) or vertical (3n × 4n), laid out as the
/// module documentation shows. Any other proportions are an [`ImageError::Faces`] error.
/// `options.flip_rows` is ignored (faces keep the orientation of Table 3.19).
pub fn cube_from_cross(path: &Path, options: ImageOptions) -> Result<Texture, ImageError> {
    cube_from_cross_image(path, &read_image(path)?, options)
}

/// [`cube_from_cross`] for a decoded image, named by `path` in errors.
pub fn cube_from_cross_image(path: &Path, image: &DecodedImage, options: ImageOptions) -> Result<Texture, ImageError> {
    let (w, h) = (image.width, image.height);
    let layout = if w % 4 == 0 && h % 3 == 0 && w / 4 == h / 3 {
        Cross::Horizontal
    } else if w % 3 == 0 && h % 4 == 0 && w / 3 == h / 4 {
        Cross::Vertical
    } else {
        return Err(faces_error(
            path,
            format!(
                "a cross image must be 4:3 (horizontal cross, 4n x 3n) or 3:4 (vertical cross, 3n x 4n) \
                 with square cells, but this one is {w}x{h}"
            ),
        ));
    };
    let n = if layout == Cross::Horizontal { w / 4 } else { w / 3 };
    let cells = cross_cells(layout);
    let faces: [Vec<[f32; 4]>; 6] = std::array::from_fn(|face| {
        let (cx, cy, rotated) = cells[face];
        let mut texels = Vec::with_capacity((n * n) as usize);
        for j in 0..n {
            for i in 0..n {
                let (fi, fj) = if rotated { (n - 1 - i, n - 1 - j) } else { (i, j) };
                texels.push(image.pixel(cx * n + fi, cy * n + fj));
            }
        }
        texels
    });
    build_cube(path, faces, n, image.float, options)
}

/// Bilinear sample of a panorama at normalized (u, v): wraps in longitude (u), clamps in
/// latitude (v); pixel centres at (x + ½)/width.
fn sample_equirect(image: &DecodedImage, u: f32, v: f32) -> [f32; 4] {
    let (w, h) = (image.width as i64, image.height as i64);
    let x = u * w as f32 - 0.5;
    let y = (v * h as f32 - 0.5).clamp(0.0, (h - 1) as f32);
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let xi0 = (x0 as i64).rem_euclid(w);
    let xi1 = (xi0 + 1).rem_euclid(w);
    let yi0 = (y0 as i64).clamp(0, h - 1);
    let yi1 = (yi0 + 1).min(h - 1);
    let p = |x: i64, y: i64| image.rgba[(y * w + x) as usize];
    let (a, b, c, d) = (p(xi0, yi0), p(xi1, yi0), p(xi0, yi1), p(xi1, yi1));
    std::array::from_fn(|k| {
        let top = a[k] + (b[k] - a[k]) * fx;
        let bottom = c[k] + (d[k] - c[k]) * fx;
        top + (bottom - top) * fy
    })
}

/// A cube map of `face_size`² faces resampled from an equirectangular (latitude-longitude, 2:1)
/// panorama with bilinear filtering (wrapping in longitude, clamped in latitude), oriented as the
/// module documentation describes. Each face texel takes the panorama's value in the direction
/// of its centre. Float panoramas give `Rgba32F` cubes, others `Rgba8`/`Srgb8Alpha8` (filtered in
/// the file's encoding). `options.flip_rows` is ignored.
pub fn cube_from_equirect(path: &Path, face_size: u32, options: ImageOptions) -> Result<Texture, ImageError> {
    cube_from_equirect_image(path, &read_image(path)?, face_size, options)
}

/// [`cube_from_equirect`] for a decoded panorama, named by `path` in errors.
pub fn cube_from_equirect_image(
    path: &Path,
    image: &DecodedImage,
    face_size: u32,
    options: ImageOptions,
) -> Result<Texture, ImageError> {
    if face_size == 0 || face_size > softgpu::MAX_TARGET_SIZE {
        return Err(ImageError::Unsupported {
            path: path.to_path_buf(),
            reason: format!("a cube face size of {face_size} is outside 1..={}", softgpu::MAX_TARGET_SIZE),
        });
    }
    let (w, h) = (image.width as u64, image.height as u64);
    // 2:1, allowing a pixel (or 1%) of slack for panoramas cut slightly off.
    if w.abs_diff(2 * h) > 1.max(w / 100) {
        return Err(ImageError::Unsupported {
            path: path.to_path_buf(),
            reason: format!(
                "an equirectangular panorama must be twice as wide as it is high, but this one is {}x{}",
                image.width, image.height
            ),
        });
    }
    let n = face_size;
    let faces: [Vec<[f32; 4]>; 6] = std::array::from_fn(|face| {
        let mut texels = Vec::with_capacity((n * n) as usize);
        for j in 0..n {
            for i in 0..n {
                let d = cube_direction(face, (i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                let (u, v) = equirect_uv(d);
                texels.push(sample_equirect(image, u, v));
            }
        }
        texels
    });
    build_cube(path, faces, n, image.float, options)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equirect_mapping_round_trips_and_centres_minus_z() {
        assert!(equirect_direction(0.5, 0.5).distance(Vec3::NEG_Z) < 1e-6);
        assert!(equirect_direction(0.75, 0.5).distance(Vec3::X) < 1e-6);
        assert!(equirect_direction(0.3, 0.0).distance(Vec3::Y) < 1e-6);
        for (u, v) in [(0.1, 0.2), (0.6, 0.7), (0.9, 0.45)] {
            let (u2, v2) = equirect_uv(equirect_direction(u, v));
            assert!((u - u2).abs() < 1e-5 && (v - v2).abs() < 1e-5, "{u},{v} -> {u2},{v2}");
        }
    }

    #[test]
    fn cube_directions_are_unit_and_face_centres_are_axes() {
        let axes = [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z];
        for (face, axis) in axes.iter().enumerate() {
            assert!(cube_direction(face, 0.5, 0.5).distance(*axis) < 1e-6);
        }
        assert_eq!(cube_direction(6, 0.5, 0.5), Vec3::ZERO);
    }
}
