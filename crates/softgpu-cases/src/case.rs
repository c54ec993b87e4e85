//! The case format: one rendering experiment as plain data, executed identically by softgpu and
//! by OpenGL. Every field maps to one GL call; nothing is implied.

use serde::{Deserialize, Serialize};
use softgpu::{ClearCommand, FramebufferDescriptor, LightingState, RenderState, Topology};

/// One reference case.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Unique name, `mechanism/what`.
    pub name: String,
    /// The mechanism it exercises (clipping, coverage, depth, stencil, polygon_offset, blend,
    /// alpha_test, scissor, masks, lighting, random).
    pub mechanism: String,
    /// The render targets.
    pub framebuffer: FramebufferDescriptor,
    /// How closely the two sides must agree.
    pub tolerance: Tolerance,
    /// The commands, in order.
    pub commands: Vec<CaseCommand>,
}

/// How two images of a case are compared.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Tolerance {
    /// Every colour, depth and stencil value identical (geometry on the subpixel grid).
    Exact,
    /// At most this fraction of pixels may differ in any way (transformed geometry: edge pixels),
    /// and colours elsewhere by at most `max_channel_diff` of 255.
    EdgePixels {
        /// Largest fraction of differing pixels, e.g. 0.001.
        max_fraction: f64,
        /// Largest per-channel difference in pixels that count as equal.
        max_channel_diff: u8,
        /// Largest depth difference that counts as equal, in D24 steps or f32 ULPs.
        max_depth_diff: u32,
    },
}

/// One command of a case.
#[allow(clippy::large_enum_variant)] // cases are data read once; boxing would only add noise
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CaseCommand {
    /// Starts a pass: an occlusion query (GL_SAMPLES_PASSED) spans each pass.
    Pass {
        /// The pass's name.
        name: String,
    },
    /// glClear with the given values and masks.
    Clear(ClearCommand),
    /// A draw with fixed-function transform and lighting.
    Draw(CaseDraw),
}

/// A draw through the fixed-function vertex stage and the fixed colour fragment stage.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseDraw {
    /// Raster and fragment state.
    pub state: RenderState,
    /// GL_MODELVIEW, column-major.
    pub modelview: [f32; 16],
    /// GL_PROJECTION, column-major.
    pub projection: [f32; 16],
    /// Lighting; positions and directions are in eye coordinates (GL: specified under an
    /// identity modelview).
    #[serde(default)]
    pub lighting: LightingState,
    /// User clip planes in eye coordinates (specified under an identity modelview).
    #[serde(default)]
    pub clip_planes: Vec<[f32; 4]>,
    /// Triangle assembly.
    pub topology: Topology,
    /// The vertices.
    pub vertices: Vec<CaseVertex>,
    /// Indices for glDrawElements; none for glDrawArrays.
    #[serde(default)]
    pub indices: Option<Vec<u32>>,
}

/// One vertex of a case draw.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseVertex {
    /// Object-space position (glVertex4f).
    pub position: [f32; 4],
    /// Colour (glColor4f).
    pub color: [f32; 4],
    /// Normal (glNormal3f).
    #[serde(default = "default_normal")]
    pub normal: [f32; 3],
}

fn default_normal() -> [f32; 3] {
    [0.0, 0.0, 1.0]
}

/// What a case produced: the buffers, read back in GL row order (row 0 at the bottom), and the
/// samples passed per pass.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CaseOutput {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// RGBA8 colour (4 bytes a pixel), for RGBA8 targets.
    pub color_rgba8: Option<Vec<u8>>,
    /// Float colour, for RGBA32F targets.
    pub color_f32: Option<Vec<[f32; 4]>>,
    /// Depth: D24 values, or D32F bit patterns.
    pub depth: Option<Vec<u32>>,
    /// Stencil values.
    pub stencil: Option<Vec<u32>>,
    /// GL_SAMPLES_PASSED of each pass, in order (commands before the first pass form pass 0
    /// named "default").
    pub samples_passed: Vec<u64>,
}
