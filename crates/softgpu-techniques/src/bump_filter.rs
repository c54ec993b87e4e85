//! Filtering bump maps, which the lecture calls unsolved: renormalized averaged normals, Toksvig's
//! map (the unnormalized average's length widens the highlight: s' = ft·s with
//! ft = |Na| / (|Na| + s(1 − |Na|))), and a supersampled ground truth
//! ([`crate::derivative_map::NormalSource::Supersampled`]) that shades level-0 normals per sample.

use glam::Vec3;
use softgpu::{SamplerState, Texture, TextureError, TextureFormat, TextureTarget};

use crate::derivative_map::{height_gradients, BumpProgram, NormalSource, Terms};

/// Level-0 unit normals of a height field: n = normalize(−strength·∂h/∂s, −strength·∂h/∂t, 1)
/// (strength: the height of h = 1 in texture widths), with the level's size.
pub fn normals_from_height(height: &Texture, strength: f32) -> (u32, u32, Vec<Vec3>) {
    let strength = if strength.is_finite() { strength } else { 0.0 };
    let (w, h, gradients) = height_gradients(height);
    let normals = gradients.iter().map(|g| Vec3::new(-strength * g[0], -strength * g[1], 1.0).normalize()).collect();
    (w, h, normals)
}

/// The mip chain of unnormalized box averages of `normals` (level k: the mean of the level-0
/// normals under each texel).
fn average_chain(w: u32, h: u32, normals: &[Vec3]) -> Vec<(u32, u32, Vec<Vec3>)> {
    let mut chain = vec![(w, h, normals.to_vec())];
    while let Some((pw, ph, prev)) = chain.last() {
        if *pw == 1 && *ph == 1 {
            break;
        }
        let (nw, nh) = ((pw / 2).max(1), (ph / 2).max(1));
        let mut next = Vec::with_capacity((nw * nh) as usize);
        for j in 0..nh {
            for i in 0..nw {
                let mut sum = Vec3::ZERO;
                let mut count = 0.0;
                for dj in 0..2u32.min(*ph) {
                    for di in 0..2u32.min(*pw) {
                        let (x, y) = ((2 * i + di).min(pw - 1), (2 * j + dj).min(ph - 1));
                        sum += prev[(y * pw + x) as usize];
                        count += 1.0;
                    }
                }
                next.push(sum / count);
            }
        }
        chain.push((nw, nh, next));
    }
    chain
}

/// A normal map (RGB = n·½ + ½) whose levels are the renormalized averages of the level-0
/// normals: plain averaging, which loses the bumps' roughness at a distance. `Rgba16F`.
pub fn averaged_normal_map(w: u32, h: u32, normals: &[Vec3]) -> Result<Texture, TextureError> {
    build(w, h, normals, |n| {
        let u = n.normalize_or(Vec3::Z);
        [u.x * 0.5 + 0.5, u.y * 0.5 + 0.5, u.z * 0.5 + 0.5, 1.0]
    })
}

/// Toksvig's map: RGB the unnormalized average normal Na of each level, A = |Na|. `Rgba16F`.
pub fn toksvig_map(w: u32, h: u32, normals: &[Vec3]) -> Result<Texture, TextureError> {
    build(w, h, normals, |n| [n.x, n.y, n.z, n.length().min(1.0)])
}

fn build(w: u32, h: u32, normals: &[Vec3], encode: impl Fn(Vec3) -> [f32; 4]) -> Result<Texture, TextureError> {
    if normals.len() != (w as usize) * (h as usize) {
        return Err(TextureError::WrongLength { level: 0, face: 0, got: normals.len(), expected: (w * h) as usize });
    }
    let mut texture = Texture::new(TextureTarget::D2, TextureFormat::Rgba16F, w, h, 1)?;
    for (level, (_, _, texels)) in average_chain(w, h, normals).into_iter().enumerate() {
        if level as u32 >= texture.levels() {
            break;
        }
        let encoded: Vec<[f32; 4]> = texels.into_iter().map(&encode).collect();
        texture.upload(0, level as u32, &encoded)?;
    }
    Ok(texture)
}

/// The three filtering methods compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilterMethod {
    /// Renormalized averaged normals, trilinear.
    Average,
    /// Toksvig's exponent scaling, trilinear.
    Toksvig,
    /// Supersampled level-0 shading.
    Truth,
}

/// The fragment program of `method` for a height field's level-0 `normals` (w×h), Blinn–Phong with
/// exponent `shininess`, writing `terms`.
pub fn filter_program(
    method: FilterMethod,
    w: u32,
    h: u32,
    normals: &[Vec3],
    shininess: f32,
    terms: Terms,
) -> Result<BumpProgram, TextureError> {
    let sampler = SamplerState { min_filter: softgpu::MinFilter::LinearMipmapLinear, ..Default::default() };
    let normals = match method {
        FilterMethod::Average => NormalSource::NormalMap { texture: averaged_normal_map(w, h, normals)?, sampler },
        FilterMethod::Toksvig => NormalSource::Toksvig { texture: toksvig_map(w, h, normals)?, sampler },
        FilterMethod::Truth => {
            NormalSource::Supersampled { texture: averaged_normal_map(w, h, normals)?, max_samples: 12 }
        }
    };
    Ok(BumpProgram {
        normals,
        albedo: [0.55, 0.5, 0.45],
        ambient: [0.06, 0.06, 0.07],
        specular: [0.9, 0.9, 0.9],
        shininess,
        terms,
    })
}
