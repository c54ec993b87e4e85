//! softgpu: a software GPU. The OpenGL 2.1 pipeline (fixed-function and programmable) on the CPU,
//! exact against GL's rules and parallel across cores.
//!
//! The data flow is: [`Command`]s of a frame → vertex stage ([`FixedFunction`] or a
//! [`VertexProgram`]) → primitive assembly and culling → homogeneous clipping ([`clip`]) → setup
//! in 8-bit subpixel fixed point ([`setup`]) → binning into 64×64 tiles → per tile, per 4×4 stamp:
//! coverage ([`raster`]), early or late depth/stencil, the fragment stage, alpha test, stencil
//! ([`stencil`]), depth ([`depth`]), blending ([`blend`]) and masks → render targets ([`target`]).
//! The front end runs in batches and the back end one tile at a time, both on a pool of as many
//! workers as cores; every tile replays the commands in API order, so the pixels are the same for
//! any thread count.
#![warn(missing_docs, missing_debug_implementations)]

mod backend;
pub mod blend;
pub mod clip;
pub mod color;
pub mod command;
pub mod depth;
pub mod error;
pub mod fog;
pub mod fragment;
mod front_end;
pub mod lighting;
mod log2;
mod measure;
pub mod raster;
pub mod register_combiners;
mod renderer;
pub mod sampler;
mod sampler_bilinear;
pub mod sampler_depth;
mod sampler_fixed;
pub mod sampler_stamp;
pub mod setup;
pub mod simd;
pub mod stamp_sampler;
pub mod state;
pub mod stats;
pub mod stencil;
mod stencil_only;
mod storage_pool;
pub mod target;
pub mod texenv;
pub mod texture;
mod texture_chain;
pub mod texturing;
pub mod vertex;

pub use command::{ClearCommand, Command, Draw, FragmentStage, Topology};
pub use error::{RenderError, TargetError};
pub use fog::{FogCoordinate, FogMode, FogState};
pub use fragment::{FragmentOutput, FragmentProgram, FragmentStamp, Lanes, STAMP_LANES};
pub use lighting::{ColorMaterial, ColorMaterialMode, Face, Light, LightingState, Material};
pub use renderer::Renderer;
pub use sampler::{DepthTextureMode, FilterPrecision, MagFilter, MinFilter, SamplerState, WrapMode};
pub use simd::SimdPath;
pub use stamp_sampler::StampSampler;
pub use state::*;
pub use stats::{FrameStats, PassStats, StageTimes};
pub use target::{
    ColorBuffer, ColorFormat, DepthBuffer, DepthFormat, Framebuffer, FramebufferDescriptor, Surface, MAX_STENCIL_BITS,
    MAX_TARGET_SIZE, TILE_SIZE,
};
pub use texenv::{AlphaOperand, CombineFunction, CombineSource, CombineState, RgbOperand, TexEnv, TexEnvMode};
pub use texture::{BaseFormat, Texture, TextureError, TextureFormat, TextureTarget};
pub use texturing::{
    EnvPrecision, RegisterCombiners, TextureShader, TextureStages, TextureUnit, MAX_TEXTURE_UNITS, TEXCOORD_VARYINGS,
};
pub use vertex::{
    Attribute, FixedFunction, ShadedVertex, TexCoordUnit, TexGen, VaryingLayout, VertexAttributes, VertexProgram,
    MAX_CLIP_PLANES, MAX_VARYINGS,
};
