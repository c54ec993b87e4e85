//! Built-in benchmark scenes, exactly as ../shared/bench/SCENES.md specifies them (1280x720).

use crate::builtin::BuiltinInfo;
use crate::Scene;

/// The scenes of this family.
pub const INFOS: &[BuiltinInfo] = &[];

/// Builds scene `name` of this family at `width`×`height`.
pub fn scene(name: &str, width: u32, height: u32) -> Option<Scene> {
    let _ = (name, width, height);
    None
}
