//! Building the viewed scene through the hooks its builder exposes: the movable light
//! (shadow-volume rigs and shadow-map worlds are rebuilt with their lights turned about the
//! vertical axis, so volumes, maps and lit passes follow; other animated built-ins and scene files
//! step their animation frame; any other scene keeps its light) and, for shadow-map worlds, the
//! orbit camera (their world's `eye_from_world`, so programmed vertex stages orbit too).

use glam::{Mat3, Vec3};
use softgpu_scene::builtin::{builtins, is_animated_builtin};
use softgpu_scene::builtins::{shadow_maps, shadow_volumes};
use softgpu_scene::Scene;

use super::orbit::{Orbit, OrbitRig};
use crate::{SceneSource, UserError};

/// How the light of a scene source can move.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightHook {
    /// A shadow-volume rig: lights turn about the world's y axis.
    RigTurn,
    /// A shadow-map world: the light and its map's view turn about the world's y axis.
    WorldTurn,
    /// An animation whose frame moves the light.
    AnimationFrame,
    /// The builder has no light parameter.
    Fixed,
}

/// The light hook of `source`.
pub fn light_hook(source: &SceneSource) -> LightHook {
    match source {
        SceneSource::Builtin(name) if shadow_volumes::rig(name).is_some() => LightHook::RigTurn,
        SceneSource::Builtin(name) if name != "sm-omni" && shadow_maps::INFOS.iter().any(|b| b.name == name) => {
            LightHook::WorldTurn
        }
        SceneSource::Builtin(name) if is_animated_builtin(name) => LightHook::AnimationFrame,
        SceneSource::File(_) => LightHook::AnimationFrame,
        _ => LightHook::Fixed,
    }
}

/// Degrees a light turns per step of [`LightHook::RigTurn`] and [`LightHook::WorldTurn`].
pub const TURN_DEGREES: f32 = 15.0;

/// True when the builder of `source` takes the camera (shadow-map worlds): the viewer orbits by
/// rebuilding it rather than by moving its programs.
pub fn builder_takes_camera(source: &SceneSource) -> bool {
    matches!(source, SceneSource::Builtin(name) if shadow_maps::INFOS.iter().any(|b| b.name == name))
}

/// `source` built at `size` with its light moved `step` steps (see [`LightHook`]; a fixed light
/// ignores `step`) and, where [`builder_takes_camera`], its camera moved by `orbit` (about the
/// world's origin and up axis); elsewhere `orbit` is ignored here.
pub fn scene_with_light(source: &SceneSource, size: (u32, u32), step: i32, orbit: Orbit) -> Result<Scene, UserError> {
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
        (_, SceneSource::Builtin(name)) if builder_takes_camera(source) => {
            let turn = if light_hook(source) == LightHook::WorldTurn { TURN_DEGREES * step as f32 } else { 0.0 };
            let scene = shadow_maps::scene_in_world(name, size.0, size.1, 0, &|world| {
                if turn != 0.0 {
                    world.turn_light(turn);
                }
                if orbit != Orbit::default() {
                    let home = world.eye_from_world;
                    let rig = OrbitRig::about(home.transform_point3(Vec3::ZERO), home.transform_vector3(Vec3::Y));
                    world.eye_from_world = rig.eye_motion(orbit) * home;
                }
            });
            scene.ok_or_else(|| UserError(format!("built-in scene '{name}' could not be built at this size")))
        }
        (LightHook::AnimationFrame, _) => source.frame(Some(size), step.max(0) as u32),
        _ => source.frame(Some(size), 0),
    }
}

/// The eye motion [`scene_with_light`] gives a world whose camera is `eye_from_world`.
#[cfg(test)]
fn world_motion(eye_from_world: glam::Mat4, orbit: Orbit) -> glam::Mat4 {
    OrbitRig::about(eye_from_world.transform_point3(Vec3::ZERO), eye_from_world.transform_vector3(Vec3::Y))
        .eye_motion(orbit)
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
        for name in ["sv-zfail", "sm-bias-right", "sm-soft", "raster-smoke"] {
            let source = SceneSource::Builtin(name.into());
            let ours = scene_with_light(&source, (96, 54), 0, Orbit::default()).ok().expect("builds");
            let theirs = softgpu_scene::builtin::builtin(name, Some((96, 54))).expect("builds");
            assert_eq!(pixels(&ours), pixels(&theirs), "{name}");
        }
    }

    #[test]
    fn a_turned_rig_light_moves_the_shadow() {
        let source = SceneSource::Builtin("sv-zfail".into());
        assert_eq!(light_hook(&source), LightHook::RigTurn);
        let home = pixels(&scene_with_light(&source, (96, 54), 0, Orbit::default()).ok().expect("builds"));
        let turned = pixels(&scene_with_light(&source, (96, 54), 3, Orbit::default()).ok().expect("builds"));
        let changed = home.chunks(4).zip(turned.chunks(4)).filter(|(a, b)| a != b).count();
        assert!(changed > 96 * 54 / 50, "only {changed} pixels changed");
        assert_eq!(light_hook(&SceneSource::Builtin("raster-smoke".into())), LightHook::Fixed);
        assert_eq!(light_hook(&SceneSource::Builtin("sm-bias-acne".into())), LightHook::WorldTurn);
        assert_eq!(light_hook(&SceneSource::Builtin("sm-omni".into())), LightHook::Fixed);
    }

    #[test]
    fn shadow_map_worlds_orbit_through_their_builder_even_with_programs() {
        let source = SceneSource::Builtin("sm-soft".into());
        assert!(builder_takes_camera(&source));
        let home = pixels(&scene_with_light(&source, (96, 54), 0, Orbit::default()).ok().expect("builds"));
        let orbit = Orbit { yaw: 0.6, ..Default::default() };
        let turned = pixels(&scene_with_light(&source, (96, 54), 0, orbit).ok().expect("builds"));
        let changed = home.chunks(4).zip(turned.chunks(4)).filter(|(a, b)| a != b).count();
        assert!(changed > 96 * 54 / 10, "only {changed} pixels changed");
        // The motion keeps the world's origin where the eye saw it and turns about the world's up.
        let view = softgpu_scene::builtins::shadow_maps::yard_world(1.0).eye_from_world;
        let motion = world_motion(view, orbit);
        let origin = view.transform_point3(Vec3::ZERO);
        assert!(motion.transform_point3(origin).abs_diff_eq(origin, 1e-4));
        let up = view.transform_vector3(Vec3::Y);
        assert!(motion.transform_vector3(up).abs_diff_eq(up, 1e-4));
    }

    #[test]
    fn a_turned_shadow_map_light_keeps_its_map_on_the_light() {
        use glam::Vec3;
        use softgpu_scene::builtins::shadow_maps::{yard_world, ShadowLight};
        let home = yard_world(16.0 / 9.0);
        let mut turned = home.clone();
        turned.turn_light(40.0);
        let (ShadowLight::Spot { position: p0, .. }, ShadowLight::Spot { position: p1, .. }) =
            (home.light, turned.light)
        else {
            panic!("the yard has a spot light")
        };
        assert!((p0.length() - p1.length()).abs() < 1e-4 && p0.distance(p1) > 1.0, "{p0} → {p1}");
        // The map's view sees the turned light's world as it saw the home one.
        let turn = glam::Mat4::from_rotation_y(40f32.to_radians());
        let q = Vec3::new(0.7, 0.2, -0.4);
        let a = home.light_view.light_from_world.transform_point3(q);
        let b = turned.light_view.light_from_world.transform_point3(turn.transform_point3(q));
        assert!(a.abs_diff_eq(b, 1e-4), "{a} vs {b}");
        // Its shadows move.
        let source = SceneSource::Builtin("sm-williams".into());
        let before = pixels(&scene_with_light(&source, (96, 54), 0, Orbit::default()).ok().expect("builds"));
        let after = pixels(&scene_with_light(&source, (96, 54), 3, Orbit::default()).ok().expect("builds"));
        let changed = before.chunks(4).zip(after.chunks(4)).filter(|(a, b)| a != b).count();
        assert!(changed > 96 * 54 / 50, "only {changed} pixels changed");
    }
}
