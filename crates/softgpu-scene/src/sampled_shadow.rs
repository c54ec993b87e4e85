//! Shadow-map fragment programs bound per draw to the depth map the frame renders (N×N PCF, PCSS, the omnidirectional cube), so their light pass runs each frame as an offscreen step.
//!
//! [`softgpu_techniques::shadow_map::ShadowedProgram`] and `OmniShadowProgram` own their maps;
//! these are the same shading ([`shade_shadowed`], [`shade_omni`]) as
//! [`SampledFragmentProgram`]s, handed the map through [`crate::Step::SampledProgramDraw`].

use softgpu::fragment::{FragmentOutput, FragmentStamp};
use softgpu::{Texture, TEXCOORD_VARYINGS};
use softgpu_techniques::shadow_map::{shade_omni, shade_shadowed, ProgramFilter};

use crate::SampledFragmentProgram;

/// The gated form with an N×N PCF or PCSS matte from texture 0 (a 2D depth map), unit 0's
/// light-space coordinates and the lit colour of the fixed-function layout.
#[derive(Clone, Copy, Debug)]
pub struct SampledShadowProgram {
    /// The filter.
    pub filter: ProgramFilter,
    /// The unlit colour (`ambient_of`; zero in an additive per-light pass).
    pub ambient: [f32; 4],
}

impl SampledFragmentProgram for SampledShadowProgram {
    fn varyings_read(&self) -> usize {
        TEXCOORD_VARYINGS + 4
    }

    fn shade(&self, textures: &[&Texture], stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        shade_shadowed(textures[0], self.filter, self.ambient, stamp, out);
    }
}

/// The gated form with texture 0 a depth cube (omnidirectional map), unit 0 the direction from
/// the light (`omni_direction_texgen`).
#[derive(Clone, Copy, Debug)]
pub struct SampledOmniProgram {
    /// The faces' near distance.
    pub near: f32,
    /// The faces' far distance.
    pub far: f32,
    /// Constant bias in depth units.
    pub bias: f32,
    /// The unlit colour.
    pub ambient: [f32; 4],
}

impl SampledFragmentProgram for SampledOmniProgram {
    fn varyings_read(&self) -> usize {
        TEXCOORD_VARYINGS + 4
    }

    fn shade(&self, textures: &[&Texture], stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        shade_omni(textures[0], self.near, self.far, self.bias, self.ambient, stamp, out);
    }
}
