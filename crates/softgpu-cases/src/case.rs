//! The case format: one rendering experiment as plain data, executed identically by softgpu and
//! by OpenGL. Every field maps to one GL call; nothing is implied.

use serde::{Deserialize, Serialize};
use softgpu::{
    ClearCommand, FogState, FramebufferDescriptor, LightingState, RenderState, SamplerState, TexCoordUnit, TexEnv,
    TextureFormat, TextureShader, TextureTarget, Topology,
};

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
    /// Textures the draws use, by index.
    #[serde(default)]
    pub textures: Vec<CaseTexture>,
    /// The commands, in order.
    pub commands: Vec<CaseCommand>,
}

/// A texture of a case: target, format, size and the levels given (others are generated when
/// `generate_mipmaps`, else left undefined).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseTexture {
    /// The target.
    pub target: TextureTarget,
    /// The internal format.
    pub format: TextureFormat,
    /// Level-0 width.
    pub width: u32,
    /// Level-0 height (1 for 1D).
    pub height: u32,
    /// Level-0 depth (1 except 3D).
    pub depth: u32,
    /// Uploaded images (glTexImage): RGBA floats, row 0 first, converted by the format.
    pub images: Vec<CaseImage>,
    /// glGenerateMipmap after the uploads (box filter).
    #[serde(default)]
    pub generate_mipmaps: bool,
}

/// One uploaded image of a texture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseImage {
    /// Mipmap level.
    pub level: u32,
    /// Cube face 0..6 (+X −X +Y −Y +Z −Z); 0 for other targets.
    #[serde(default)]
    pub face: u32,
    /// Texels, RGBA floats.
    pub texels: Vec<[f32; 4]>,
}

/// One texture unit of a draw: texture, sampler, environment and coordinates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseTextureUnit {
    /// Index into [`Case::textures`]; `None` leaves the unit disabled.
    pub texture: Option<usize>,
    /// Sampler (texture object) state.
    #[serde(default)]
    pub sampler: SamplerState,
    /// Texture environment.
    #[serde(default)]
    pub env: TexEnv,
    /// Coordinate generation and texture matrix.
    #[serde(default)]
    pub coords: TexCoordUnit,
    /// Dependent coordinates (NV_texture_shader-style); Mesa has no such stage, so cases that
    /// use anything but `Standard` are checked against an f64 reference instead.
    #[serde(default)]
    pub shader: TextureShader,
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
    /// glCopyTexSubImage2D from the colour buffer (depth buffer for depth textures) into a
    /// texture level (cube: one face).
    CopyTexSubImage(CaseCopy),
}

/// The arguments of glCopyTexSubImage2D.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseCopy {
    /// Index into [`Case::textures`] (a 2D or cube texture).
    pub texture: usize,
    /// Mipmap level.
    pub level: u32,
    /// Cube face 0..6 (+X −X +Y −Y +Z −Z); 0 for 2D.
    #[serde(default)]
    pub face: u32,
    /// Destination texel column.
    pub xoffset: u32,
    /// Destination texel row.
    pub yoffset: u32,
    /// Source rectangle in window coordinates (lower-left origin).
    pub rect: softgpu::Rect,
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
    /// Texture units 0.. (empty: texturing off).
    #[serde(default)]
    pub texture_units: Vec<CaseTextureUnit>,
    /// GL_COLOR_SUM (3.9). GL also sums whenever lighting is on.
    #[serde(default)]
    pub color_sum: bool,
    /// GL_FOG with its state (3.10), if enabled.
    #[serde(default)]
    pub fog: Option<FogState>,
}

/// One vertex of a case draw.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseVertex {
    /// Object-space position (glVertex4f).
    pub position: [f32; 4],
    /// Colour (glColor4f).
    pub color: [f32; 4],
    /// Normal (glNormal3f).
    #[serde(default = "default_normal")]
    pub normal: [f32; 3],
    /// Texture coordinates per unit (glMultiTexCoord4f); missing units get (0, 0, 0, 1).
    #[serde(default)]
    pub texcoords: Vec<[f32; 4]>,
    /// Secondary colour (glSecondaryColor3f: GL takes RGB; the alpha is unused), default GL's
    /// initial (0, 0, 0, 1).
    #[serde(default = "default_secondary_color")]
    pub secondary_color: [f32; 4],
    /// Fog coordinate (glFogCoordf), default 0.
    #[serde(default)]
    pub fog_coordinate: f32,
}

fn default_normal() -> [f32; 3] {
    [0.0, 0.0, 1.0]
}

fn default_secondary_color() -> [f32; 4] {
    softgpu::vertex::DEFAULT_SECONDARY_COLOR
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

impl Default for CaseVertex {
    fn default() -> Self {
        CaseVertex {
            position: [0.0, 0.0, 0.0, 1.0],
            color: [1.0; 4],
            normal: default_normal(),
            texcoords: Vec::new(),
            secondary_color: default_secondary_color(),
            fog_coordinate: 0.0,
        }
    }
}

/// The identity matrix, column-major.
pub const IDENTITY: [f32; 16] = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];

impl Default for CaseDraw {
    fn default() -> Self {
        CaseDraw {
            state: RenderState::default(),
            modelview: IDENTITY,
            projection: IDENTITY,
            lighting: LightingState::default(),
            clip_planes: Vec::new(),
            topology: Topology::TriangleList,
            vertices: Vec::new(),
            indices: None,
            texture_units: Vec::new(),
            color_sum: false,
            fog: None,
        }
    }
}
