//! Embossing: bump mapping a height field in passes by shifting texture coordinates toward the light and subtracting.
//!
//! With n ≈ (−k·h_s, −k·h_t, 1), N·L ≈ L_z − k (h_s L_x + h_t L_y), and h(s, t) − h(s + δL_x,
//! t + δL_y) ≈ −δ (h_s L_x + h_t L_y), so N·L ≈ L_z + (k/δ)(h₀ − h₁). The passes: (1) the
//! per-vertex L_z as the colour; (2) add 4·max(h₀ − h₁, 0) (ARB combine SUBTRACT with RGB_SCALE
//! 4: the shift is δ = k/4); (3) reverse-subtract 4·max(h₁ − h₀, 0); (4) multiply by the base
//! colour (blend DST_COLOR × ZERO). The light's tangent-space direction is computed per vertex by
//! the application, as 2001 programs did, and shifts the second coordinate set.

use glam::Vec3;
use softgpu::{
    Attribute, BlendComponent, BlendEquation, BlendFactor, BlendState, CombineFunction, CombineSource, CombineState,
    CompareFunction, RenderState, RgbOperand, TexEnv, TexEnvMode, Texture, TextureError, TextureFormat,
    VertexAttributes,
};

use crate::derivative_map::tangent_frame;

/// RGB_SCALE of the difference passes: the shift δ is k / EMBOSS_SCALE.
pub const EMBOSS_SCALE: f32 = 4.0;

/// The tangent-space direction toward `light` (world; w = 0 a direction, 1 a point) at each vertex
/// of [`crate::derivative_map::tangent_attributes`] arrays (object = world coordinates).
pub fn tangent_space_lights(attributes: &VertexAttributes, light: [f32; 4]) -> Vec<Vec3> {
    let get = |unit: usize, i: usize| attributes.texcoords.get(unit).map(|a| a.get(i)).unwrap_or([0.0; 4]);
    (0..attributes.len())
        .map(|i| {
            let p = attributes.positions[i];
            let n = Vec3::from_array(attributes.normals.get(i));
            let (ps, pt) = (get(1, i), get(2, i));
            let (frame, _, _) = tangent_frame(n, Vec3::new(ps[0], ps[1], ps[2]), Vec3::new(pt[0], pt[1], pt[2]));
            let l = Vec3::new(light[0], light[1], light[2]) - Vec3::new(p[0], p[1], p[2]) * light[3];
            frame.transpose() * l.normalize_or_zero()
        })
        .collect()
}

/// The emboss vertex arrays: colour (L_z, L_z, L_z, 1) (clamped to [0, 1]), unit 0 the original
/// (s, t), unit 1 (s, t) shifted by δ·(L_x, L_y) with δ = `strength` / [`EMBOSS_SCALE`], where
/// `strength` is the height of h = 1 in texture widths (as in the normal map it replaces).
pub fn emboss_attributes(attributes: &VertexAttributes, light: [f32; 4], strength: f32) -> VertexAttributes {
    let delta = if strength.is_finite() { strength / EMBOSS_SCALE } else { 0.0 };
    let lights = tangent_space_lights(attributes, light);
    let uv: Vec<[f32; 4]> = (0..attributes.len())
        .map(|i| attributes.texcoords.first().map(|a| a.get(i)).unwrap_or([0.0, 0.0, 0.0, 1.0]))
        .collect();
    let shifted = uv.iter().zip(&lights).map(|(t, l)| [t[0] + delta * l.x, t[1] + delta * l.y, 0.0, 1.0]).collect();
    let mut out = VertexAttributes::from_positions(attributes.positions[..attributes.len()].to_vec());
    out.normals = attributes.normals.clone();
    out.colors = Attribute::PerVertex(
        lights
            .iter()
            .map(|l| {
                let z = l.z.clamp(0.0, 1.0);
                [z, z, z, 1.0]
            })
            .collect(),
    );
    out.texcoords = vec![Attribute::PerVertex(uv), Attribute::PerVertex(shifted)];
    out
}

/// The height field as grey RGB (h, h, h, 1) in `Rgba16F` with box mipmaps, so the texture
/// environment sees the height on every channel.
pub fn grey_height(height: &Texture) -> Result<Texture, TextureError> {
    let level = height.level(0, 0);
    let texels: Vec<[f32; 4]> = level.texels.iter().map(|t| [t[0], t[0], t[0], 1.0]).collect();
    let mut out = Texture::from_rgba_2d(TextureFormat::Rgba16F, level.width, level.height, &texels)?;
    out.generate_mipmaps(false);
    Ok(out)
}

/// Unit 0 (REPLACE: h₀) and unit 1 (COMBINE SUBTRACT ×4: h₀ − h₁ when `toward_light`, else
/// h₁ − h₀; alpha 1) of a difference pass; both units sample [`grey_height`].
pub fn difference_envs(toward_light: bool) -> [TexEnv; 2] {
    let replace = TexEnv { mode: TexEnvMode::Replace, ..Default::default() };
    let sources = if toward_light {
        [CombineSource::Previous, CombineSource::Texture, CombineSource::Constant]
    } else {
        [CombineSource::Texture, CombineSource::Previous, CombineSource::Constant]
    };
    let combine = CombineState {
        rgb: CombineFunction::Subtract,
        alpha: CombineFunction::Replace,
        rgb_sources: sources,
        rgb_operands: [RgbOperand::SrcColor; 3],
        rgb_scale: EMBOSS_SCALE,
        ..Default::default()
    };
    [replace, TexEnv { mode: TexEnvMode::Combine(combine), ..Default::default() }]
}

/// The four passes' render states: L_z (depth LEQUAL, written), add, reverse subtract, and the
/// base-colour modulation (the last three at depth EQUAL, depth and alpha not written).
pub fn pass_states(base: RenderState) -> [RenderState; 4] {
    let mut first = base;
    first.depth.test_enabled = true;
    first.depth.compare = CompareFunction::LessEqual;
    let mut later = first;
    later.depth.compare = CompareFunction::Equal;
    later.depth.write_enabled = false;
    // The passes change colour only: alpha keeps the first pass's 1.
    later.color_mask.a = false;
    let blend = |c: BlendComponent| BlendState::uniform(c);
    let add = RenderState { blend: blend(BlendComponent::ADDITIVE), ..later };
    let subtract = RenderState {
        blend: blend(BlendComponent {
            src_factor: BlendFactor::One,
            dst_factor: BlendFactor::One,
            equation: BlendEquation::ReverseSubtract,
        }),
        ..later
    };
    let modulate = RenderState {
        blend: blend(BlendComponent {
            src_factor: BlendFactor::DstColor,
            dst_factor: BlendFactor::Zero,
            equation: BlendEquation::Add,
        }),
        ..later
    };
    [first, add, subtract, modulate]
}
