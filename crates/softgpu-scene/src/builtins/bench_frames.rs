//! Benchmark frames: the SCENES.md ids of the `bench-*` built-ins, and a scene set up once whose per-frame CPU work is redone for every timed frame.
//!
//! The `bench-*` built-ins compute their per-frame CPU work (S1's shadow-volume extrusion, S3's
//! tangent-space light vectors) when the scene is built. Building the whole scene per frame would
//! also rebuild what SCENES.md calls static (meshes, textures), so [`BenchFrames`] builds the
//! built-in once and [`BenchFrames::next_frame`] recomputes exactly the per-frame data, with the
//! same functions and into the same mesh attributes as the built-in: the scene it returns is the
//! built-in scene, drawn through [`Scene::render`] as `softgpu render builtin:bench-...` does.

use softgpu::Attribute;

use super::bench::{self, s3_light_texcoords_into, BenchTorus};
use super::bench_geometry;
use super::bench_shadows::{
    self, occluders, shadow_scene_objects, shadow_volumes_into, Occluder, VolumeGeometry, LIGHT,
};
use crate::Scene;

/// The benchmark scenes: SCENES.md id and built-in name, in SCENES.md order (S0 first, the floor).
pub const BENCH_SCENES: [(&str, &str); 9] = [
    ("S0", "bench-s0"),
    ("S1", "bench-s1"),
    ("S1_2pass", "bench-s1-2pass"),
    ("S2a", "bench-s2a"),
    ("S2b", "bench-s2b"),
    ("S3", "bench-s3"),
    ("S4", "bench-s4"),
    ("S5", "bench-s5"),
    ("S6", "bench-s6"),
];

/// The built-in name of SCENES.md id `id` (exact spelling, e.g. `S1_2pass`).
pub fn builtin_of_id(id: &str) -> Option<&'static str> {
    BENCH_SCENES.iter().find(|(i, _)| *i == id).map(|(_, name)| *name)
}

/// The CPU work each frame redoes.
enum PerFrame {
    /// Nothing (S0, S2, S4, S5, S6: their per-frame work is passes only).
    None,
    /// S1: extrude the volumes of the occluders (adjacency and face normals static) into mesh `mesh`.
    Volumes { occluders: Vec<Occluder>, mesh: usize },
    /// S3: the tangent-space light vectors of the (static) torus into texcoord unit 0 of mesh 0.
    LightVectors { torus: BenchTorus },
}

/// A `bench-*` built-in set up once, ready for timed frames.
pub struct BenchFrames {
    scene: Scene,
    per_frame: PerFrame,
}

impl std::fmt::Debug for BenchFrames {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BenchFrames").field("scene", &self.scene.name).finish_non_exhaustive()
    }
}

impl BenchFrames {
    /// Sets built-in `name` (`bench-s0` .. `bench-s5`) up at `width`×`height`; `None` for another
    /// name or a size the built-in cannot be built at.
    pub fn new(name: &str, width: u32, height: u32) -> Option<BenchFrames> {
        let scene = bench::scene(name, width, height)
            .or_else(|| bench_shadows::scene(name, width, height))
            .or_else(|| bench_geometry::scene(name, width, height))?;
        let per_frame = match name {
            "bench-s1" | "bench-s1-2pass" => {
                // The built-in puts the volume mesh after the six objects.
                let mesh = shadow_scene_objects().len();
                if scene.meshes.len() != mesh + 1 {
                    return None;
                }
                PerFrame::Volumes { occluders: occluders(&shadow_scene_objects()), mesh }
            }
            "bench-s3" => {
                let lts = scene.meshes.first().and_then(|m| m.attributes.texcoords.first());
                if !matches!(lts, Some(Attribute::PerVertex(_))) {
                    return None;
                }
                PerFrame::LightVectors { torus: bench::bench_torus() }
            }
            _ => PerFrame::None,
        };
        Some(BenchFrames { scene, per_frame })
    }

    /// The scene's name (`bench-...`).
    pub fn name(&self) -> &str {
        &self.scene.name
    }

    /// Redoes this frame's CPU work (S1: silhouettes and extrusion; S3: light vectors) and returns
    /// the scene to render. Time this together with the render and the read-back.
    pub fn next_frame(&mut self) -> &Scene {
        match &self.per_frame {
            PerFrame::None => {}
            PerFrame::Volumes { occluders, mesh } => {
                // The positions buffer is refilled in place (the built-in's volume mesh holds
                // positions only).
                let attributes = &mut self.scene.meshes[*mesh].attributes;
                let mut volumes =
                    VolumeGeometry { vertices: std::mem::take(&mut attributes.positions), ..Default::default() };
                shadow_volumes_into(occluders, LIGHT, &mut volumes);
                attributes.positions = volumes.vertices;
            }
            PerFrame::LightVectors { torus } => {
                // `new` checked that unit 0 holds a per-vertex buffer: refilled in place.
                if let Some(Attribute::PerVertex(lts)) = self.scene.meshes[0].attributes.texcoords.get_mut(0) {
                    s3_light_texcoords_into(torus, lts);
                }
            }
        }
        &self.scene
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin::builtin;

    #[test]
    fn every_id_names_a_builtin_that_sets_up() {
        for (id, name) in BENCH_SCENES {
            assert_eq!(builtin_of_id(id), Some(name));
            let frames = BenchFrames::new(name, 32, 18).unwrap_or_else(|| panic!("{id}: {name} sets up"));
            assert_eq!(frames.name(), name);
        }
        assert_eq!(builtin_of_id("s1"), None, "ids are exact");
        assert!(BenchFrames::new("raster-smoke", 32, 18).is_none());
    }

    #[test]
    fn a_bench_frame_renders_the_builtin_image() {
        let renderer = softgpu::Renderer::new(1).expect("renderer");
        for name in ["bench-s0", "bench-s1", "bench-s3"] {
            let expected = builtin(name, Some((96, 54))).expect("built-in");
            let (target, _) = expected.render(&renderer).expect("renders");
            let mut frames = BenchFrames::new(name, 96, 54).expect("sets up");
            for _ in 0..2 {
                let (frame, _) = frames.next_frame().render(&renderer).expect("renders");
                assert_eq!(frame.read_rgba8_top_down(), target.read_rgba8_top_down(), "{name}");
            }
        }
    }
}
