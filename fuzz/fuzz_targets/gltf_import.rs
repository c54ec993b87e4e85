//! Fuzz target: importing arbitrary bytes as glTF / GLB and flattening its meshes must never panic.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use softgpu_scene::gltf_import;

fuzz_target!(|data: &[u8]| {
    // A directory that does not exist: external buffers and images are missing (an error).
    let Ok(scene) = gltf_import::load_from_bytes(Path::new("/nonexistent/fuzz/model.glb"), data) else {
        return;
    };
    for mesh in &scene.meshes {
        let world = mesh.to_world_triangles();
        assert_eq!(world.positions.len(), mesh.positions.len());
    }
    let _ = scene.world_bounds();
});
