//! Built-in bump-mapping scenes: eye space, tangent space (DOT3 and program), normalization.

use crate::builtin::BuiltinInfo;
use crate::Scene;

/// The scenes of this family.
pub const INFOS: &[BuiltinInfo] = &[];

/// Builds scene `name` of this family at `width`×`height`.
pub fn scene(name: &str, width: u32, height: u32) -> Option<Scene> {
    let _ = (name, width, height);
    None
}
