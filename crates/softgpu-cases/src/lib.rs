//! Reference cases for softgpu: GL state and geometry written once as data, run by softgpu and by
//! real OpenGL (tools/ref-gl), and compared.
pub mod case;
pub use case::*;
pub mod fog_cases;
pub mod generate;
pub mod run;
pub use run::{compare, output_of, run_softgpu, Comparison, SoftgpuInputs};
pub mod texture_cases;
