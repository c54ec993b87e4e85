//! The viewer's movable light, through the hooks the scene builders expose: shadow-volume rigs
//! are rebuilt with their lights turned about the vertical axis (volumes and lit passes follow);
//! animated built-ins and scene files step their animation frame (the shadow-map field's
//! circling sun); any other scene keeps its light.

use glam::{Mat3, Vec3};
use softgpu_scene::builtin::{builtins, is_animated_builtin};
use softgpu_scene::builtins::shadow_volumes;
use softgpu_scene::Scene;

use crate::{SceneSource, UserError};

/// How the light of a scene source can move.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightHook {
    /// A shadow-volume rig: lights turn about the world's y axis.
    RigTurn,
    /// An animation whose frame moves the light.
    AnimationFrame,
    /// The builder has no light parameter.
    Fixed,
}

/// The light hook of `source`.
pub fn light_hook(source: &SceneSource) -> LightHook {
    match source {
        SceneSource::Builtin(name) if shadow_volumes::rig(name).is_some() => LightHook::RigTurn,
        SceneSource::Builtin(name) if is_animated_builtin(name) => LightHook::AnimationFrame,
        SceneSource::File(_) => LightHook::AnimationFrame,
        _ => LightHook::Fixed,
    }
}

/// Degrees a light turns per step of [`LightHook::RigTurn`].
pub const TURN_DEGREES: f32 = 15.0;

/// `source` built at `size` with its light moved `step` steps (see [`LightHook`]; a fixed light
/// ignores `step`).
pub fn scene_with_light(source: &SceneSource, size: (u32, u32), step: i32) -> Result<Scene, UserError> {
    match (light_hook(source), source) {
        (LightHook::RigTurn, SceneSource::Builtin(name)) => {
            let mut rig = shadow_volumes::rig(name).ok_or_else(|| UserError(format!("no rig for '{name}'")))?;
            let turn = Mat3::from_rotation_y((TURN_DEGREES * step as f32).to_radians());
            for light in &mut rig.lights {
                light.position = (turn * Vec3::from_array(light.position)).to_array();
            }
            let description = builtins().iter().find(|b| b.name == name).map(|b| b.description).unwrap_or_default();
            shadow_volumes::rig_scene(&rig, name, description, size.0, size.1, shadow_volumes::Shading::Lit)
                .map_err(|e| UserError(format!("built-in scene '{name}': {e}")))
        }
        (LightHook::AnimationFrame, _) => source.frame(Some(size), step.max(0) as u32),
        _ => source.frame(Some(size), 0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use softgpu::Renderer;

    fn pixels(scene: &Scene) -> Vec<u8> {
        let (target, _) = scene.render(&Renderer::new(1).expect("renderer")).expect("renders");
        target.read_rgba8_top_down().expect("colour")
    }

    #[test]
    fn step_zero_is_the_builtin_itself() {
        for name in ["sv-zfail", "sm-bias-right", "raster-smoke"] {
            let source = SceneSource::Builtin(name.into());
            let ours = scene_with_light(&source, (96, 54), 0).ok().expect("builds");
            let theirs = softgpu_scene::builtin::builtin(name, Some((96, 54))).expect("builds");
            assert_eq!(pixels(&ours), pixels(&theirs), "{name}");
        }
    }

    #[test]
    fn a_turned_rig_light_moves_the_shadow() {
        let source = SceneSource::Builtin("sv-zfail".into());
        assert_eq!(light_hook(&source), LightHook::RigTurn);
        let home = pixels(&scene_with_light(&source, (96, 54), 0).ok().expect("builds"));
        let turned = pixels(&scene_with_light(&source, (96, 54), 3).ok().expect("builds"));
        let changed = home.chunks(4).zip(turned.chunks(4)).filter(|(a, b)| a != b).count();
        assert!(changed > 96 * 54 / 50, "only {changed} pixels changed");
        assert_eq!(light_hook(&SceneSource::Builtin("raster-smoke".into())), LightHook::Fixed);
        assert_eq!(light_hook(&SceneSource::Builtin("sm-bias-acne".into())), LightHook::AnimationFrame);
    }
}
