//! Built-in scene families beyond the step 1-2 mechanism scenes; each family lists its scenes
//! and builds them by name.

pub mod bench;
pub mod bench_frames;
pub mod bench_geometry;
mod bench_lanes;
pub mod bench_shadows;
pub mod bump;
pub mod bump_variants;
pub mod environment;
mod light_pass;
pub mod projection;
pub mod shading_space;
pub mod shadow_maps;
pub mod shadow_volumes;

use softgpu::{CompareFunction, CullMode, DepthState, RenderState};

use crate::builtin::BuiltinInfo;
use crate::Scene;

/// A family: its scenes and the function that builds them.
pub(crate) type Family = (&'static [BuiltinInfo], fn(&str, u32, u32) -> Option<Scene>);

/// Every family, in gallery order.
pub(crate) const FAMILIES: &[Family] = &[
    (bump::INFOS, bump::scene),
    (bump_variants::INFOS, bump_variants::scene),
    (environment::INFOS, environment::scene),
    (shading_space::INFOS, shading_space::scene),
    (shadow_volumes::INFOS, shadow_volumes::scene),
    (shadow_maps::INFOS, shadow_maps::scene),
    (projection::INFOS, projection::scene),
    (bench::INFOS, bench::scene),
    (bench_shadows::INFOS, bench_shadows::scene),
    (bench_geometry::INFOS, bench_geometry::scene),
];

/// Opaque surfaces: depth test LESS with writes, back faces culled.
pub(crate) fn opaque() -> RenderState {
    RenderState {
        depth: DepthState { test_enabled: true, compare: CompareFunction::Less, write_enabled: true },
        cull: CullMode::Back,
        ..Default::default()
    }
}

/// Appends `item` to `list` and returns its index (scenes refer to their meshes, programs and
/// textures by index).
pub(crate) fn push<T>(list: &mut Vec<T>, item: T) -> usize {
    list.push(item);
    list.len() - 1
}
