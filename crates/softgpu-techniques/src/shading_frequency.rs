//! Per-vertex (Gouraud) against per-fragment Blinn–Phong shading of the same smooth surface: one
//! lighting equation evaluated at the vertices and interpolated, or evaluated at every fragment
//! from the interpolated normal.
//!
//! Both compute albedo·(ambient + max(L·N, 0)) + specular·max(H·N, 0)^s in world space with a local
//! light and viewer ([`crate::bump_eye::BumpLight::shade`]). Per vertex the colour is clamped to [0, 1] there, as GL
//! clamps lit vertex colours (2.14.6), so a highlight narrower than a triangle is cut to the
//! vertices it happens to touch and smeared across their triangles; per fragment it keeps its shape.

use glam::{Mat3, Mat4, Vec3, Vec4};
use softgpu::fragment::FragmentStamp;
use softgpu::vertex::{ShadedVertex, VaryingLayout, VertexAttributes, VertexProgram};
use softgpu::{FragmentOutput, FragmentProgram, STAMP_LANES};

use crate::bump_eye::{lane_vec, write_opaque};
use crate::shading_space::SpaceLight;

/// Where the lighting equation is evaluated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ShadingFrequency {
    /// At the vertices; the colour is interpolated (Gouraud).
    PerVertex,
    /// At every fragment, from the interpolated P and N (Phong).
    PerFragment,
}

impl ShadingFrequency {
    /// "per_vertex" or "per_fragment".
    pub fn name(self) -> &'static str {
        match self {
            ShadingFrequency::PerVertex => "per_vertex",
            ShadingFrequency::PerFragment => "per_fragment",
        }
    }

    /// Varyings written and read: RGB per vertex, or world-space P and N per fragment.
    pub fn varyings(self) -> usize {
        match self {
            ShadingFrequency::PerVertex => 3,
            ShadingFrequency::PerFragment => 6,
        }
    }
}

/// The lit colour at world-space point `p` with normal `n` (not necessarily unit).
fn lit(light: &SpaceLight, p: Vec3, n: Vec3) -> Vec3 {
    let n = n.normalize_or_zero();
    let l = if light.light.w == 0.0 { light.light.truncate() } else { light.light.truncate() / light.light.w - p }
        .normalize_or_zero();
    let e = (light.eye - p).normalize_or_zero();
    let h = (l + e).normalize_or_zero();
    light.material.shade(n, l, h)
}

/// The vertex stage: world-space P and N, then either the clamped colour (per vertex) or P and N
/// themselves (per fragment) as varyings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlinnPhongVertex {
    /// Where the equation is evaluated.
    pub frequency: ShadingFrequency,
    /// Object to world.
    pub world_from_object: Mat4,
    /// World to clip.
    pub clip_from_world: Mat4,
    /// Light, viewer and material (world space).
    pub light: SpaceLight,
}

impl VertexProgram for BlinnPhongVertex {
    fn layout(&self) -> VaryingLayout {
        VaryingLayout { count: self.frequency.varyings(), color_components: 0, back_colors: None, clip_distances: 0 }
    }

    fn shade(&self, attributes: &VertexAttributes, index: usize, out: &mut ShadedVertex) {
        let world = self.world_from_object * Vec4::from(attributes.positions[index]);
        out.clip = (self.clip_from_world * world).to_array();
        let p = if world.w != 0.0 { world.truncate() / world.w } else { world.truncate() };
        let n =
            Mat3::from_mat4(self.world_from_object).inverse().transpose() * Vec3::from(attributes.normals.get(index));
        match self.frequency {
            ShadingFrequency::PerVertex => {
                let c = lit(&self.light, p, n).clamp(Vec3::ZERO, Vec3::ONE);
                out.varyings[..3].copy_from_slice(&c.to_array());
            }
            ShadingFrequency::PerFragment => {
                out.varyings[..3].copy_from_slice(&p.to_array());
                out.varyings[3..6].copy_from_slice(&n.to_array());
            }
        }
    }
}

/// The fragment stage: the interpolated colour, or the equation at the interpolated P and the
/// renormalized interpolated N.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlinnPhongFragment {
    /// Where the equation is evaluated.
    pub frequency: ShadingFrequency,
    /// Light, viewer and material (world space).
    pub light: SpaceLight,
}

impl FragmentProgram for BlinnPhongFragment {
    fn varyings_read(&self) -> usize {
        self.frequency.varyings()
    }

    fn shade(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        let v = stamp.varyings;
        for i in 0..STAMP_LANES {
            let c = match self.frequency {
                ShadingFrequency::PerVertex => lane_vec(v, 0, i),
                ShadingFrequency::PerFragment => lit(&self.light, lane_vec(v, 0, i), lane_vec(v, 3, i)),
            };
            write_opaque(out, i, c);
        }
    }
}
