//! Scenes for softgpu: what to draw, as data the pipeline's commands are made from. Built-in
//! scenes, procedural meshes and PNG output live here; the pipeline knows none of them.

pub mod builtin;
pub mod builtins;
mod case_grid;
mod combiners;
pub mod environment;
pub mod font;
pub mod gltf_import;
pub mod image;
pub mod image_io;
pub mod mesh;
pub mod mesh_tools;
pub mod model;
pub mod obj;
pub mod procedural;
pub mod sampled_shadow;
mod scene;
pub mod scene_file;
pub mod shadow_volume;
pub mod visualize;

pub use scene::{
    BoundProgram, Mesh, OffscreenPass, SampledFragmentProgram, Scene, SceneError, SceneTextureUnit, SceneTexturing,
    Shared, Step,
};
