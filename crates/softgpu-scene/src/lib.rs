//! Scenes for softgpu: what to draw, as data the pipeline's commands are made from. Built-in
//! scenes, procedural meshes and PNG output live here; the pipeline knows none of them.

pub mod builtin;
pub mod image;
pub mod mesh;
mod scene;

pub use scene::{Mesh, Scene, SceneError, Step};
