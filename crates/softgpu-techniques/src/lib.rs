//! The lecture's techniques as short compositions over the public `softgpu` API: each module
//! plans passes (targets, state, draws) from pipeline mechanisms and adds none of its own.

pub mod bump_eye;
pub mod bump_filter;
pub mod bump_tangent;
pub mod derivative_map;
pub mod displacement;
pub mod emboss;
pub mod environment_map;
pub mod normal_index;
pub mod normalize;
pub mod projector;
pub mod reflective_bump;
pub mod shade_first;
pub mod shading_frequency;
pub mod shading_space;
pub mod shadow_map;
pub mod tangent_space;
