//! The viewer's orbit camera: a rigid eye-space transform applied to the fixed-function vertex
//! stages of a scene's main pass (modelview, light positions, clip and EYE_LINEAR planes, the
//! texture matrices of eye-space reflection/normal lookups), so the world stays put and the camera
//! moves. Offscreen passes (light views, dynamic cube faces) keep their own cameras.

use std::collections::BTreeSet;

use glam::{Mat3, Mat4, Quat, Vec3, Vec4};
use softgpu::{FixedFunction, TexGen};
use softgpu_scene::{Scene, Step};

/// Orbit angles (radians) and dolly (fraction of the pivot's distance moved towards it).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Orbit {
    /// Turn about the scene's up axis through the pivot.
    pub yaw: f32,
    /// Tilt about the eye's x axis through the pivot.
    pub pitch: f32,
    /// 0: the scene's own distance; 0.5: half way to the pivot; negative: farther away.
    pub dolly: f32,
}

impl Orbit {
    /// True when the orbit leaves the scene's own camera.
    pub fn is_home(&self) -> bool {
        *self == Orbit::default()
    }
}

/// A scene's movable camera: its main-pass fixed-function programs as built, and the pivot.
#[derive(Clone, Debug)]
pub struct OrbitRig {
    base: Vec<(usize, FixedFunction)>,
    /// The pivot in the scene's eye coordinates (see [`pivot_and_up`]).
    pivot: Vec3,
    /// The scene's up direction in eye coordinates.
    up: Vec3,
}

/// True for a perspective GL_PROJECTION (w_clip = −z_eye), as opposed to screen-space overlays.
fn is_perspective(m: &Mat4) -> bool {
    m.row(3).abs_diff_eq(Vec4::new(0.0, 0.0, -1.0, 0.0), 1e-6)
}

/// The orbit's pivot and up axis in eye coordinates from the modelviews of a scene's camera
/// programs: the mean of their object origins, and the object +y most of them agree on (the
/// world's up when meshes are in world space or turn about y only), else the eye's +y.
fn pivot_and_up(modelviews: impl Iterator<Item = Mat4>) -> (Vec3, Vec3) {
    let modelviews: Vec<Mat4> = modelviews.collect();
    let origins: Vec<Vec3> = modelviews.iter().map(|m| m.transform_point3(Vec3::ZERO)).collect();
    let pivot = origins.iter().copied().sum::<Vec3>() / origins.len().max(1) as f32;
    let ups: Vec<Vec3> = modelviews.iter().map(|m| m.transform_vector3(Vec3::Y).normalize_or(Vec3::Y)).collect();
    let agreeing = |u: Vec3| ups.iter().filter(|v| v.dot(u) > 0.999).count();
    let up =
        ups.iter().copied().max_by_key(|u| agreeing(*u)).filter(|u| 2 * agreeing(*u) > ups.len()).unwrap_or(Vec3::Y);
    (pivot, up)
}

impl OrbitRig {
    /// The orbit rig of `scene`, or why its camera cannot move.
    pub fn of(scene: &Scene) -> Result<OrbitRig, &'static str> {
        let mut main = BTreeSet::new();
        let mut offscreen = BTreeSet::new();
        for step in &scene.steps {
            match step {
                Step::Draw { program, .. } => {
                    main.insert(*program);
                }
                Step::ProgramDraw { .. } | Step::SampledProgramDraw { .. } => {
                    return Err("camera fixed: programmed vertex stage");
                }
                Step::Offscreen(pass) => {
                    offscreen.extend(pass.steps.iter().filter_map(|s| match s {
                        Step::Draw { program, .. } => Some(*program),
                        _ => None,
                    }));
                }
                _ => {}
            }
        }
        let movable: Vec<usize> = main
            .iter()
            .copied()
            .filter(|i| scene.programs.get(*i).is_some_and(|p| is_perspective(&p.clip_from_eye)))
            .collect();
        if movable.iter().any(|i| offscreen.contains(i)) {
            return Err("camera fixed: shared with an offscreen pass");
        }
        if movable.is_empty() {
            return Err("camera fixed: no perspective view");
        }
        let (pivot, up) = pivot_and_up(movable.iter().map(|&i| scene.programs[i].eye_from_object));
        if !pivot.is_finite() || pivot.length() < 1e-4 {
            return Err("camera fixed: no pivot in front of the eye");
        }
        Ok(OrbitRig { base: movable.into_iter().map(|i| (i, scene.programs[i].clone())).collect(), pivot, up })
    }

    /// A rig with no programs that turns about `pivot` and `up` (eye coordinates): for builders
    /// that take the camera themselves.
    pub fn about(pivot: Vec3, up: Vec3) -> OrbitRig {
        OrbitRig { base: Vec::new(), pivot, up: up.normalize_or(Vec3::Y) }
    }

    /// The eye-space transform of `orbit`: new eye from the scene's eye coordinates.
    pub fn eye_motion(&self, orbit: Orbit) -> Mat4 {
        let p = self.pivot;
        let dolly = orbit.dolly.clamp(-4.0, 0.9) * p;
        Mat4::from_translation(p - dolly)
            * Mat4::from_quat(Quat::from_axis_angle(Vec3::X, orbit.pitch))
            * Mat4::from_quat(Quat::from_axis_angle(self.up, orbit.yaw))
            * Mat4::from_translation(-p)
    }

    /// Writes the programs of `orbit` into `scene` (which must be the scene this rig was made of).
    pub fn apply(&self, scene: &mut Scene, orbit: Orbit) {
        let motion = self.eye_motion(orbit);
        for (index, base) in &self.base {
            if let Some(program) = scene.programs.get_mut(*index) {
                *program = moved(base, motion);
            }
        }
    }
}

/// `program` seen by an eye moved by `motion` (new eye from old eye, rigid).
pub fn moved(program: &FixedFunction, motion: Mat4) -> FixedFunction {
    let rotation = Mat3::from_mat4(motion);
    // Planes are row vectors: plane' = plane · motion⁻¹.
    let plane_map = motion.inverse().transpose();
    let plane = |p: [f32; 4]| (plane_map * Vec4::from_array(p)).to_array();
    let mut out = program.clone();
    out.eye_from_object = motion * program.eye_from_object;
    for light in &mut out.lighting.lights {
        light.position = (motion * Vec4::from_array(light.position)).to_array();
        light.spot_direction = (rotation * Vec3::from_array(light.spot_direction)).to_array();
    }
    for p in &mut out.clip_planes {
        *p = plane(*p);
    }
    for unit in &mut out.texture_units {
        let mut eye_direction = false;
        for generator in unit.texgen.iter_mut().flatten() {
            match generator {
                TexGen::EyeLinear(p) => *p = plane(*p),
                TexGen::ReflectionMap | TexGen::NormalMap => eye_direction = true,
                TexGen::ObjectLinear(_) | TexGen::SphereMap => {}
            }
        }
        if eye_direction {
            // The lookup direction turned with the eye: turn it back before the texture matrix.
            unit.matrix *= Mat4::from_mat3(rotation.transpose());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use softgpu::Light;

    fn rig_of(name: &str) -> (Scene, OrbitRig) {
        let scene = softgpu_scene::builtin::builtin(name, Some((64, 36))).expect("a built-in");
        let rig = OrbitRig::of(&scene).expect("orbitable");
        (scene, rig)
    }

    #[test]
    fn the_home_orbit_leaves_the_scene_unchanged() {
        let (scene, rig) = rig_of("sv-zfail");
        let mut moved_scene = scene.clone();
        rig.apply(&mut moved_scene, Orbit::default());
        for (a, b) in scene.programs.iter().zip(&moved_scene.programs) {
            assert!(a.eye_from_object.abs_diff_eq(b.eye_from_object, 1e-5));
        }
    }

    #[test]
    fn the_pivot_stays_put_and_the_world_turns_rigidly() {
        let (_, rig) = rig_of("sv-zfail");
        let m = rig.eye_motion(Orbit { yaw: 0.7, pitch: -0.2, dolly: 0.0 });
        assert!(m.transform_point3(rig.pivot).abs_diff_eq(rig.pivot, 1e-4));
        let a = Vec3::new(1.0, 2.0, -3.0);
        let b = Vec3::new(-2.0, 0.5, -8.0);
        let d0 = a.distance(b);
        let d1 = m.transform_point3(a).distance(m.transform_point3(b));
        assert!((d0 - d1).abs() < 1e-4, "{d0} vs {d1}");
        // Dolly half way: the pivot is at half its distance.
        let half = rig.eye_motion(Orbit { dolly: 0.5, ..Default::default() });
        assert!((half.transform_point3(rig.pivot).length() - 0.5 * rig.pivot.length()).abs() < 1e-4);
    }

    #[test]
    fn the_up_axis_is_the_one_most_programs_share() {
        let view = Mat4::look_at_rh(Vec3::new(0.0, 3.0, 6.0), Vec3::ZERO, Vec3::Y);
        let world_up = view.transform_vector3(Vec3::Y);
        let programs = [view, view * Mat4::from_rotation_y(0.5), view * Mat4::from_rotation_x(0.9)];
        let (pivot, up) = pivot_and_up(programs.into_iter());
        assert!(up.abs_diff_eq(world_up, 1e-5), "{up}");
        assert!(pivot.abs_diff_eq(view.transform_point3(Vec3::ZERO), 1e-5));
        // Two objects tilted differently: no majority, the eye's up.
        let tilted = [Mat4::from_rotation_x(-1.0), Mat4::from_rotation_z(0.6)];
        assert_eq!(pivot_and_up(tilted.into_iter()).1, Vec3::Y);
    }

    #[test]
    fn lights_and_planes_move_with_the_world() {
        let mut program = FixedFunction::default();
        program.lighting.lights = vec![Light { position: [1.0, 2.0, -3.0, 1.0], ..Default::default() }];
        program.clip_planes = vec![[0.0, 1.0, 0.0, -2.0]]; // y ≥ 2 in eye space
        let motion = Mat4::from_translation(Vec3::new(0.5, 0.0, -1.0)) * Mat4::from_rotation_y(0.9);
        let out = moved(&program, motion);
        let light = Vec4::from_array(out.lighting.lights[0].position);
        assert!(light.abs_diff_eq(motion * Vec4::new(1.0, 2.0, -3.0, 1.0), 1e-5));
        // A point on the plane stays on the moved plane.
        let on_plane = Vec4::new(3.0, 2.0, -1.0, 1.0);
        let plane = Vec4::from_array(out.clip_planes[0]);
        assert!(plane.dot(motion * on_plane).abs() < 1e-5);
    }

    #[test]
    fn scenes_with_programmed_vertex_stages_say_why_they_cannot_orbit() {
        let scene = softgpu_scene::builtin::builtin("bump-tangent-program", Some((64, 36))).expect("a built-in");
        assert_eq!(OrbitRig::of(&scene).err(), Some("camera fixed: programmed vertex stage"));
        let grid = softgpu_scene::builtin::builtin("stencil-ops", Some((64, 36))).expect("a built-in");
        assert!(OrbitRig::of(&grid).is_err());
    }
}
