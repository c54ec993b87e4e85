//! Deterministic procedural textures (checkers, bricks, fractal noise, normal maps from height fields), mipmapped.
//!
//! All textures are square 2D textures with the full mipmap chain generated. Texel (i, j) is
//! column i, row j in GL's convention (row 0 is t = 0, the bottom of an upright picture); its
//! centre is at (s, t) = ((i + ½)/size, (j + ½)/size). Colour textures are `Rgba8` (components
//! clamped to [0, 1]), height fields `R16`, normal maps `Rgba8` (renormalized mipmaps). The same
//! arguments always give the same texels, on any machine.

use glam::Vec3;
use softgpu::{Texture, TextureError, TextureFormat, TextureTarget, MAX_TARGET_SIZE};

/// Invalid arguments for a procedural texture.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProceduralError {
    /// A size of 0 or beyond [`softgpu::MAX_TARGET_SIZE`].
    #[error("texture size {size} is outside 1..={max}")]
    InvalidSize {
        /// The size asked for.
        size: u32,
        /// The limit.
        max: u32,
    },
    /// Another argument out of its range.
    #[error("{name} = {value}: {expected}")]
    InvalidParameter {
        /// The argument.
        name: &'static str,
        /// Its value, printed.
        value: String,
        /// What it must be.
        expected: &'static str,
    },
    /// The texture could not be built.
    #[error(transparent)]
    Texture(#[from] TextureError),
}

fn check_size(size: u32) -> Result<(), ProceduralError> {
    if size == 0 || size > MAX_TARGET_SIZE {
        return Err(ProceduralError::InvalidSize { size, max: MAX_TARGET_SIZE });
    }
    Ok(())
}

fn check_count(name: &'static str, n: u32, size: u32) -> Result<(), ProceduralError> {
    if n == 0 || n > size {
        return Err(ProceduralError::InvalidParameter {
            name,
            value: n.to_string(),
            expected: "must be at least 1 and at most the texture size",
        });
    }
    Ok(())
}

fn finish(
    format: TextureFormat,
    size: u32,
    texels: &[[f32; 4]],
    renormalize: bool,
) -> Result<Texture, ProceduralError> {
    let mut t = Texture::from_rgba_2d(format, size, size, texels)?;
    t.generate_mipmaps(renormalize);
    Ok(t)
}

fn texels(size: u32, f: impl Fn(u32, u32) -> [f32; 4]) -> Vec<[f32; 4]> {
    let mut v = Vec::with_capacity(size as usize * size as usize);
    for j in 0..size {
        for i in 0..size {
            v.push(f(i, j));
        }
    }
    v
}

/// A checkerboard of `squares` × `squares` squares: the square holding texel (0, 0) (bottom-left)
/// is colour `a`, its neighbours `b`. Square (p, q) covers texels i with ⌊i·squares/size⌋ = p.
/// `squares` must be 1..=size.
pub fn checker(size: u32, squares: u32, a: [f32; 4], b: [f32; 4]) -> Result<Texture, ProceduralError> {
    check_size(size)?;
    check_count("squares", squares, size)?;
    let cell = |i: u32| (i as u64 * squares as u64 / size as u64) as u32;
    let t = texels(size, |i, j| if (cell(i) + cell(j)) % 2 == 0 { a } else { b });
    finish(TextureFormat::Rgba8, size, &t, false)
}

/// How far texel (i, j)'s centre lies inside its brick, in brick heights from the brick's edge
/// (≤ 0 in the mortar).
fn brick_distance(size: u32, rows: u32, columns: u32, mortar: f32, i: u32, j: u32) -> f32 {
    let (x, y) = ((i as f32 + 0.5) / size as f32, (j as f32 + 0.5) / size as f32);
    let row_f = y * rows as f32;
    let row = row_f.floor();
    let offset = if (row as u32) % 2 == 1 { 0.5 } else { 0.0 };
    let col_f = x * columns as f32 + offset;
    // Distances to the nearest joint line, in brick heights (1/rows of the texture).
    let fv = row_f - row;
    let dv = fv.min(1.0 - fv);
    let fu = col_f - col_f.floor();
    let du = fu.min(1.0 - fu) * rows as f32 / columns as f32;
    dv.min(du) - mortar * 0.5
}

fn check_mortar(name: &'static str, v: f32) -> Result<(), ProceduralError> {
    if !(0.0..1.0).contains(&v) {
        return Err(ProceduralError::InvalidParameter {
            name,
            value: v.to_string(),
            expected: "must be a fraction of the brick height in [0, 1)",
        });
    }
    Ok(())
}

/// A brick wall of `rows` courses of `columns` bricks, every odd row (counting from the bottom)
/// offset by half a brick. Mortar joints are `mortar` × the brick height thick (a fraction in
/// [0, 1), centred on the joint lines, horizontal and vertical joints equally thick). The
/// pattern tiles; the staggering continues across the top edge when `rows` is even.
pub fn bricks(
    size: u32,
    rows: u32,
    columns: u32,
    mortar: f32,
    brick: [f32; 4],
    mortar_color: [f32; 4],
) -> Result<Texture, ProceduralError> {
    check_size(size)?;
    check_count("rows", rows, size)?;
    check_count("columns", columns, size)?;
    check_mortar("mortar", mortar)?;
    let t =
        texels(size, |i, j| if brick_distance(size, rows, columns, mortar, i, j) > 0.0 { brick } else { mortar_color });
    finish(TextureFormat::Rgba8, size, &t, false)
}

/// The height field of [`bricks`] with the same layout: 1 on bricks, 0 in the mortar, rising
/// linearly over a bevel of `bevel` × the brick height at each brick's edge (`bevel` in [0, 1);
/// 0 is a sharp step). `R16`.
pub fn bricks_height(size: u32, rows: u32, columns: u32, mortar: f32, bevel: f32) -> Result<Texture, ProceduralError> {
    check_size(size)?;
    check_count("rows", rows, size)?;
    check_count("columns", columns, size)?;
    check_mortar("mortar", mortar)?;
    check_mortar("bevel", bevel)?;
    let t = texels(size, |i, j| {
        let d = brick_distance(size, rows, columns, mortar, i, j);
        let h = if d <= 0.0 {
            0.0
        } else if bevel <= 0.0 {
            1.0
        } else {
            (d / bevel).min(1.0)
        };
        [h, h, h, 1.0]
    });
    finish(TextureFormat::R16, size, &t, false)
}

/// SplitMix64: a fixed, portable integer hash.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The unit gradient of lattice point (x, y) of octave `octave`.
fn gradient(seed: u64, octave: u32, x: u32, y: u32) -> (f32, f32) {
    let h = mix(mix(mix(seed ^ octave as u64) ^ x as u64) ^ y as u64);
    // 16 directions evenly spaced: exact, portable values.
    const DIRS: [(f32, f32); 16] = {
        // cos and sin of k·22.5°.
        const C: [f32; 5] = [1.0, 0.923_879_5, std::f32::consts::FRAC_1_SQRT_2, 0.382_683_43, 0.0];
        [
            (C[0], C[4]),
            (C[1], C[3]),
            (C[2], C[2]),
            (C[3], C[1]),
            (C[4], C[0]),
            (-C[3], C[1]),
            (-C[2], C[2]),
            (-C[1], C[3]),
            (-C[0], C[4]),
            (-C[1], -C[3]),
            (-C[2], -C[2]),
            (-C[3], -C[1]),
            (C[4], -C[0]),
            (C[3], -C[1]),
            (C[2], -C[2]),
            (C[1], -C[3]),
        ]
    };
    DIRS[(h >> 60) as usize]
}

/// Periodic 2D gradient (Perlin) noise with a lattice of `period` × `period` cells over [0, 1)²,
/// in about [−0.71, 0.71].
fn gradient_noise(seed: u64, octave: u32, period: u32, x: f32, y: f32) -> f32 {
    let (px, py) = (x * period as f32, y * period as f32);
    let (x0, y0) = (px.floor(), py.floor());
    let (fx, fy) = (px - x0, py - y0);
    let (ix, iy) = ((x0 as i64).rem_euclid(period as i64) as u32, (y0 as i64).rem_euclid(period as i64) as u32);
    let (ix1, iy1) = ((ix + 1) % period, (iy + 1) % period);
    let dot = |gx: u32, gy: u32, dx: f32, dy: f32| {
        let (a, b) = gradient(seed, octave, gx, gy);
        a * dx + b * dy
    };
    let fade = |t: f32| t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
    let (u, v) = (fade(fx), fade(fy));
    let n00 = dot(ix, iy, fx, fy);
    let n10 = dot(ix1, iy, fx - 1.0, fy);
    let n01 = dot(ix, iy1, fx, fy - 1.0);
    let n11 = dot(ix1, iy1, fx - 1.0, fy - 1.0);
    let a = n00 + (n10 - n00) * u;
    let b = n01 + (n11 - n01) * u;
    a + (b - a) * v
}

/// A tileable fractal height field: the sum of `octaves` (1..=16) of periodic gradient noise,
/// octave k with ⌈`frequency`·2^k⌉ lattice cells across the texture and amplitude 2^−k, mapped
/// to [0, 1] (0.5 is the mean level) and stored as `R16`. `frequency` (cells of the first octave
/// across the texture, rounded up to a whole number so the noise tiles) must be in 1..=size. The
/// same `seed` always gives the same texture; different seeds give unrelated ones.
pub fn noise_height(size: u32, octaves: u32, seed: u64, frequency: f32) -> Result<Texture, ProceduralError> {
    check_size(size)?;
    if !(1..=16).contains(&octaves) {
        return Err(ProceduralError::InvalidParameter {
            name: "octaves",
            value: octaves.to_string(),
            expected: "must be 1..=16",
        });
    }
    if !(frequency.is_finite() && frequency > 0.0 && frequency <= size as f32) {
        return Err(ProceduralError::InvalidParameter {
            name: "frequency",
            value: frequency.to_string(),
            expected: "must be a number of lattice cells across the texture, in (0, size]",
        });
    }
    let periods: Vec<u32> = (0..octaves)
        .map(|k| ((frequency as f64 * (1u64 << k) as f64).ceil().clamp(1.0, (1u64 << 30) as f64)) as u32)
        .collect();
    let total: f32 = (0..octaves).map(|k| 0.5f32.powi(k as i32)).sum();
    let t = texels(size, |i, j| {
        let (x, y) = ((i as f32 + 0.5) / size as f32, (j as f32 + 0.5) / size as f32);
        let mut sum = 0.0;
        for (k, &period) in periods.iter().enumerate() {
            sum += 0.5f32.powi(k as i32) * gradient_noise(seed, k as u32, period, x, y);
        }
        let h = (0.5 + sum / total * std::f32::consts::FRAC_1_SQRT_2).clamp(0.0, 1.0);
        [h, h, h, 1.0]
    });
    finish(TextureFormat::R16, size, &t, false)
}

/// A tangent-space normal map of a height field (its level 0, red channel): central differences
/// with wrap-around, n = normalize(−strength·∂h/∂s, −strength·∂h/∂t, 1) where s and t run over
/// [0, 1] across the texture (so `strength` is the height of h = 1 in texture widths), stored
/// as RGB = n·½ + ½ with alpha 1 in `Rgba8` with renormalized mipmaps. OpenGL's +Y convention:
/// green grows toward +t, so a height rising toward +s tilts the normal toward −s (red < ½).
pub fn normal_map_from_height(height: &Texture, strength: f32) -> Result<Texture, ProceduralError> {
    if height.target() != TextureTarget::D2 {
        return Err(ProceduralError::InvalidParameter {
            name: "height",
            value: format!("{:?} texture", height.target()),
            expected: "must be a 2D texture",
        });
    }
    if !strength.is_finite() {
        return Err(ProceduralError::InvalidParameter {
            name: "strength",
            value: strength.to_string(),
            expected: "must be finite",
        });
    }
    let level = height.level(0, 0);
    let (w, h) = (level.width, level.height);
    if w != h {
        // Procedural textures are square; keep the output square as well.
        return Err(ProceduralError::InvalidParameter {
            name: "height",
            value: format!("{w}x{h}"),
            expected: "must be square",
        });
    }
    let at = |i: i64, j: i64| level.texel(i.rem_euclid(w as i64) as u32, j.rem_euclid(h as i64) as u32, 0)[0];
    let t = texels(w, |i, j| {
        let (i, j) = (i as i64, j as i64);
        let dhds = (at(i + 1, j) - at(i - 1, j)) * 0.5 * w as f32;
        let dhdt = (at(i, j + 1) - at(i, j - 1)) * 0.5 * h as f32;
        let n = Vec3::new(-strength * dhds, -strength * dhdt, 1.0).normalize();
        [n.x * 0.5 + 0.5, n.y * 0.5 + 0.5, n.z * 0.5 + 0.5, 1.0]
    });
    finish(TextureFormat::Rgba8, w, &t, true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_sizes_are_errors() {
        assert!(matches!(checker(0, 1, [0.0; 4], [1.0; 4]), Err(ProceduralError::InvalidSize { .. })));
        assert!(matches!(checker(16385, 1, [0.0; 4], [1.0; 4]), Err(ProceduralError::InvalidSize { .. })));
        assert!(checker(8, 0, [0.0; 4], [1.0; 4]).is_err());
        assert!(bricks(8, 2, 2, 1.5, [1.0; 4], [0.0; 4]).is_err());
        assert!(bricks(8, 2, 2, f32::NAN, [1.0; 4], [0.0; 4]).is_err());
        assert!(noise_height(8, 0, 1, 2.0).is_err());
        assert!(noise_height(8, 3, 1, f32::INFINITY).is_err());
    }
}
