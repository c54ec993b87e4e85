//! Reference cases for softgpu: GL state and geometry written once as data, run by softgpu and by
//! real OpenGL (tools/ref-gl), and compared.
pub mod case;
pub use case::*;
