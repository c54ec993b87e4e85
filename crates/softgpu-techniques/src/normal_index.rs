//! Normal-index maps: 16-bit indices into a table of precomputed, quantized normals, read with the
//! dependent IndexLookup texture shader and lit by DOT3 with a per-vertex light vector.
//!
//! The table is a 64×64 grid over the upper hemisphere in the octahedral parametrization
//! (4096 normals, about 2° apart). Units: 0 the `Index16` map (passed through), 1 the table read at
//! the index and combined DOT3_RGB with the primary colour (the tangent-space light, 0.5 + 0.5·L
//! per vertex), 2 the base colour, MODULATE.

use glam::Vec3;
use softgpu::{
    Attribute, CombineFunction, CombineSource, CombineState, MagFilter, MinFilter, RgbOperand, SamplerState, TexEnv,
    TexEnvMode, Texture, TextureError, TextureFormat, TextureShader, VertexAttributes,
};

use crate::emboss::tangent_space_lights;

/// Table entries per side: 64 × 64 = 4096 normals.
pub const TABLE_SIZE: u32 = 64;

/// The table index of the hemisphere cell holding `n` (z is clamped to the upper hemisphere).
pub fn encode_index(n: Vec3) -> u16 {
    let n = Vec3::new(n.x, n.y, n.z.max(0.0));
    let sum = n.x.abs() + n.y.abs() + n.z;
    let (px, py) = if sum > 0.0 && sum.is_finite() { (n.x / sum, n.y / sum) } else { (0.0, 0.0) };
    let (u, v) = (px + py, px - py);
    let cell = |c: f32| (((c + 1.0) * 0.5 * TABLE_SIZE as f32).floor() as i64).clamp(0, TABLE_SIZE as i64 - 1) as u32;
    (cell(v) * TABLE_SIZE + cell(u)) as u16
}

/// The unit normal of table entry `index` (the centre of its cell).
pub fn table_normal(index: u16) -> Vec3 {
    let (i, j) = (index as u32 % TABLE_SIZE, (index as u32 / TABLE_SIZE).min(TABLE_SIZE - 1));
    let centre = |k: u32| (k as f32 + 0.5) / TABLE_SIZE as f32 * 2.0 - 1.0;
    let (u, v) = (centre(i), centre(j));
    let (px, py) = ((u + v) * 0.5, (u - v) * 0.5);
    Vec3::new(px, py, (1.0 - px.abs() - py.abs()).max(0.0)).normalize_or(Vec3::Z)
}

/// The table texture: entry k at texel (k mod 64, k div 64), RGB = n·½ + ½ (`Rgba8`, one level).
pub fn normal_table() -> Result<Texture, TextureError> {
    let texels: Vec<[f32; 4]> = (0..TABLE_SIZE * TABLE_SIZE)
        .map(|k| {
            let n = table_normal(k as u16);
            [n.x * 0.5 + 0.5, n.y * 0.5 + 0.5, n.z * 0.5 + 0.5, 1.0]
        })
        .collect();
    Texture::from_rgba_2d(TextureFormat::Rgba8, TABLE_SIZE, TABLE_SIZE, &texels)
}

/// The `Index16` map of `normals` (w×h, row-major), one level.
pub fn normal_index_map(w: u32, h: u32, normals: &[Vec3]) -> Result<Texture, TextureError> {
    if normals.len() != (w as usize) * (h as usize) {
        return Err(TextureError::WrongLength { level: 0, face: 0, got: normals.len(), expected: (w * h) as usize });
    }
    let texels: Vec<[f32; 4]> = normals.iter().map(|&n| [encode_index(n) as f32, 0.0, 0.0, 1.0]).collect();
    Texture::from_rgba_2d(TextureFormat::Index16, w, h, &texels)
}

/// NEAREST without mipmaps: what an `Index16` map and the table need.
pub fn nearest() -> SamplerState {
    SamplerState { min_filter: MinFilter::Nearest, mag_filter: MagFilter::Nearest, ..Default::default() }
}

/// The vertex arrays: the primary colour is the tangent-space direction to `light` encoded
/// 0.5 + 0.5·L; units 0, 1 and 2 all get the (s, t) of unit 0.
pub fn light_vector_attributes(attributes: &VertexAttributes, light: [f32; 4]) -> VertexAttributes {
    let lights = tangent_space_lights(attributes, light);
    let uv: Vec<[f32; 4]> = (0..attributes.len())
        .map(|i| attributes.texcoords.first().map(|a| a.get(i)).unwrap_or([0.0, 0.0, 0.0, 1.0]))
        .collect();
    let mut out = VertexAttributes::from_positions(attributes.positions[..attributes.len()].to_vec());
    out.normals = attributes.normals.clone();
    out.colors =
        Attribute::PerVertex(lights.iter().map(|l| [l.x * 0.5 + 0.5, l.y * 0.5 + 0.5, l.z * 0.5 + 0.5, 1.0]).collect());
    out.texcoords = vec![Attribute::PerVertex(uv.clone()), Attribute::PerVertex(uv.clone()), Attribute::PerVertex(uv)];
    out
}

/// The three units' (environment, texture shader): pass the index through, DOT3 the looked-up
/// normal with the primary colour, modulate by the base colour.
pub fn units() -> [(TexEnv, TextureShader); 3] {
    let pass_through = CombineState {
        rgb: CombineFunction::Replace,
        alpha: CombineFunction::Replace,
        rgb_sources: [CombineSource::Previous; 3],
        alpha_sources: [CombineSource::Previous; 3],
        ..Default::default()
    };
    let dot3 = CombineState {
        rgb: CombineFunction::Dot3Rgb,
        alpha: CombineFunction::Replace,
        rgb_sources: [CombineSource::Texture, CombineSource::PrimaryColor, CombineSource::Constant],
        rgb_operands: [RgbOperand::SrcColor; 3],
        alpha_sources: [CombineSource::PrimaryColor; 3],
        ..Default::default()
    };
    let env = |c| TexEnv { mode: TexEnvMode::Combine(c), ..Default::default() };
    [
        (env(pass_through), TextureShader::Standard),
        (env(dot3), TextureShader::IndexLookup { previous: 0 }),
        (TexEnv { mode: TexEnvMode::Modulate, ..Default::default() }, TextureShader::Standard),
    ]
}
