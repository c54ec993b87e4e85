//! Commands of a frame: named passes, clears and draws, executed in order by a [`crate::Renderer`].

use crate::fragment::FragmentProgram;
use crate::state::{ColorMask, Rect, RenderState};
use crate::texturing::TextureStages;
use crate::vertex::{VertexAttributes, VertexProgram};

/// How vertices form triangles (2.6.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Topology {
    /// GL_TRIANGLES: vertices (3i, 3i+1, 3i+2).
    #[default]
    TriangleList,
    /// GL_TRIANGLE_STRIP: (i, i+1, i+2) for even i, (i+1, i, i+2) for odd i.
    TriangleStrip,
    /// GL_TRIANGLE_FAN: (0, i+1, i+2).
    TriangleFan,
}

impl Topology {
    /// Number of triangles formed by `n` vertices.
    pub fn triangle_count(self, n: usize) -> usize {
        match self {
            Topology::TriangleList => n / 3,
            Topology::TriangleStrip | Topology::TriangleFan => n.saturating_sub(2),
        }
    }

    /// The vertex positions (in the draw's vertex sequence) of triangle `i`, provoking vertex
    /// last (2.14.7: the last vertex of each independent triangle, vertex i+2 of strips and fans).
    #[inline(always)]
    pub fn triangle(self, i: usize) -> [usize; 3] {
        match self {
            Topology::TriangleList => [3 * i, 3 * i + 1, 3 * i + 2],
            Topology::TriangleStrip if i.is_multiple_of(2) => [i, i + 1, i + 2],
            Topology::TriangleStrip => [i + 1, i, i + 2],
            Topology::TriangleFan => [0, i + 1, i + 2],
        }
    }
}

/// glClear: the buffers named get their clear values, through the colour mask, the stencil write
/// mask and the scissor box (4.2.3). The depth buffer is cleared only when `depth` is given (GL
/// skips it when the depth mask is off).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct ClearCommand {
    /// glClearColor, if the colour buffer is cleared.
    pub color: Option<[f32; 4]>,
    /// glClearDepth (clamped to [0, 1]), if the depth buffer is cleared.
    pub depth: Option<f32>,
    /// glClearStencil (masked to the buffer's bits), if the stencil buffer is cleared.
    pub stencil: Option<u32>,
    /// glColorMask in force.
    pub color_mask: ColorMask,
    /// glStencilMask (front) in force.
    pub stencil_write_mask: u32,
    /// The scissor box, if GL_SCISSOR_TEST is on.
    pub scissor: Option<Rect>,
}

impl Default for ClearCommand {
    fn default() -> Self {
        ClearCommand {
            color: None,
            depth: None,
            stencil: None,
            color_mask: ColorMask::ALL,
            stencil_write_mask: u32::MAX,
            scissor: None,
        }
    }
}

impl ClearCommand {
    /// Clears colour, depth and stencil everywhere.
    pub fn all(color: [f32; 4], depth: f32, stencil: u32) -> Self {
        ClearCommand { color: Some(color), depth: Some(depth), stencil: Some(stencil), ..Default::default() }
    }
}

/// What computes fragment colours.
#[derive(Clone, Copy)]
pub enum FragmentStage<'a> {
    /// The interpolated (or flat) primary colour, varyings 0..4: GL with texturing off.
    Color,
    /// GL's fixed-function texturing: texture units with their environments.
    Textured(&'a TextureStages<'a>),
    /// A Rust fragment program.
    Program(&'a dyn FragmentProgram),
}

impl std::fmt::Debug for FragmentStage<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FragmentStage::Color => f.write_str("Color"),
            FragmentStage::Textured(t) => write!(f, "Textured({} units)", t.units.len()),
            FragmentStage::Program(_) => f.write_str("Program(..)"),
        }
    }
}

/// One draw: state, programs, vertices and how they form triangles.
#[derive(Clone, Copy)]
#[allow(missing_debug_implementations)]
pub struct Draw<'a> {
    /// Plain-data raster and fragment state.
    pub state: RenderState,
    /// The vertex stage ([`crate::FixedFunction`] or a Rust program).
    pub vertex_program: &'a dyn VertexProgram,
    /// The fragment stage.
    pub fragment: FragmentStage<'a>,
    /// The vertex arrays.
    pub attributes: &'a VertexAttributes,
    /// Triangle assembly.
    pub topology: Topology,
    /// glDrawElements indices; `None` draws vertices 0..n in order (glDrawArrays).
    pub indices: Option<&'a [u32]>,
}

/// A command of a frame.
#[derive(Clone, Copy)]
#[allow(missing_debug_implementations)]
pub enum Command<'a> {
    /// Starts a named pass: statistics and the occlusion count are kept per pass.
    Pass(&'a str),
    /// Clears buffers.
    Clear(ClearCommand),
    /// Draws triangles.
    Draw(Draw<'a>),
}
