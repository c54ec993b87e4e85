//! The light's depth pass as a scene step: draws into a depth-only target whose depth buffer becomes a texture face of this frame (render to texture), shared by the shadow-map, projector and shadow-benchmark scenes.

use softgpu::ClearCommand;
use softgpu_techniques::shadow_map::depth_pass_framebuffer;

use crate::{OffscreenPass, Step};

/// Pass `pass`: a depth clear to 1, then `draws`, into a `size`² D24 target without colour
/// ([`depth_pass_framebuffer`]) whose depth becomes face `face` (0 for 2D) of texture `texture`.
pub(crate) fn depth_pass_step(pass: &str, size: u32, texture: usize, face: u32, draws: Vec<Step>) -> Step {
    let mut steps =
        vec![Step::Pass(pass.to_string()), Step::Clear(ClearCommand { depth: Some(1.0), ..Default::default() })];
    steps.extend(draws);
    Step::Offscreen(OffscreenPass { framebuffer: depth_pass_framebuffer(size), steps, texture, face, depth: true })
}
