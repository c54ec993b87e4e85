//! Built-in environment-mapping scenes: photographic, cross, HDR and dynamic cubes, sphere maps, reflection per vertex and fragment, reflective bump mapping.

use crate::builtin::BuiltinInfo;
use crate::Scene;

/// The scenes of this family.
pub const INFOS: &[BuiltinInfo] = &[];

/// Builds scene `name` of this family at `width`×`height`.
pub fn scene(name: &str, width: u32, height: u32) -> Option<Scene> {
    let _ = (name, width, height);
    None
}
