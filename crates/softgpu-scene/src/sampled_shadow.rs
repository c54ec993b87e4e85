//! The shadow-map fragment programs of `softgpu_techniques::shadow_map` (N×N PCF, PCSS, the omnidirectional cube) as scene programs handed the depth map the frame renders, so their light pass runs each frame as an offscreen step.
//!
//! [`ShadowedShading`] and [`OmniShadowShading`] shade with a borrowed map; here they become
//! [`SampledFragmentProgram`]s, given the map through [`crate::Step::SampledProgramDraw`] (the
//! draw's only texture). Built-ins and scene files both use them.

use softgpu::fragment::{FragmentOutput, FragmentStamp};
use softgpu::Texture;
use softgpu_techniques::shadow_map::{OmniShadowShading, ShadowedShading};

use crate::SampledFragmentProgram;

/// The gated form with an N×N PCF or PCSS matte from a 2D depth map.
impl SampledFragmentProgram for ShadowedShading {
    fn varyings_read(&self) -> usize {
        ShadowedShading::varyings_read(self)
    }

    fn shade(&self, textures: &[&Texture], stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        if let Some(map) = textures.first() {
            ShadowedShading::shade(self, map, stamp, out);
        }
    }
}

/// The gated form with a depth cube (omnidirectional map); unit 0 carries the direction from the
/// light (`omni_direction_texgen`).
impl SampledFragmentProgram for OmniShadowShading {
    fn varyings_read(&self) -> usize {
        OmniShadowShading::varyings_read(self)
    }

    fn shade(&self, textures: &[&Texture], stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        if let Some(cube) = textures.first() {
            OmniShadowShading::shade(self, cube, stamp, out);
        }
    }
}
