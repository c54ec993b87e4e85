//! True displacement P' = P + h·N on a finely tessellated surface against bump mapping of the same
//! height field, and the "Distortions" slide's bump height under object scale and stretched
//! parametrization.
//!
//! Both sides shade with [`crate::derivative_map::BumpProgram`] reading a derivative map with the
//! geometric correction, so the shading normal is that of the displaced surface to first order
//! ((P_s + h_s N) × (P_t + h_t N) ∝ N − (h_s/|P_s|) T − (h_t/|P_t|) B for an orthogonal frame);
//! only the geometry differs: silhouettes, occlusion and the cost (triangles, fragments).

use softgpu::{SamplerState, Texture, TextureError};

use crate::derivative_map::{derivative_map, BumpProgram, NormalSource, Terms};

/// The derivative-map shading of a height field whose h = 1 is `height` object units tall,
/// corrected by the parametrization (`geometric`) or not (then `height` is in texture widths, as a
/// normal map's strength is, and the bumps distort under scale and stretched coordinates).
pub fn bump_program(height_field: &Texture, height: f32, geometric: bool) -> Result<BumpProgram, TextureError> {
    let map = derivative_map(height_field)?;
    let height = if height.is_finite() { height } else { 0.0 };
    Ok(BumpProgram {
        normals: NormalSource::Derivative {
            texture: map.texture,
            sampler: SamplerState { min_filter: softgpu::MinFilter::LinearMipmapLinear, ..Default::default() },
            k: map.range * height,
            geometric,
        },
        albedo: [0.75, 0.55, 0.35],
        ambient: [0.08, 0.07, 0.06],
        specular: [0.35, 0.35, 0.35],
        shininess: 24.0,
        terms: Terms::All,
    })
}

/// Cost of one rendering: triangles submitted and fragments shaded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Cost {
    /// Triangles drawn.
    pub triangles: u64,
    /// Fragments shaded.
    pub fragments: u64,
}

/// The cost of a rendering from its statistics.
pub fn cost(stats: &softgpu::FrameStats) -> Cost {
    Cost {
        triangles: stats.passes.iter().map(|p| p.primitives_submitted).sum(),
        fragments: stats.passes.iter().map(|p| p.fragments_shaded).sum(),
    }
}
