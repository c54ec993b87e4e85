//! Regression tests for inputs found by the fuzz targets in `fuzz/`: each must give an error or Ok, never panic.

use std::path::{Path, PathBuf};

use softgpu::Renderer;
use softgpu_scene::gltf_import;
use softgpu_scene::scene_file::SceneDocument;

/// What the `scene_parser` fuzz target does with one input.
fn scene_parser(text: &str) {
    let Ok(doc) = SceneDocument::parse(text, Path::new("/nonexistent/fuzz/scene.toml")) else {
        return;
    };
    let _ = doc.name();
    let Ok(scene) = doc.scene(Some((32, 18)), 0) else {
        return;
    };
    let renderer = Renderer::new(1).expect("a one-thread renderer");
    let _ = scene.render(&renderer);
}

/// What the `gltf_import` fuzz target does with one input.
fn gltf_import(bytes: &[u8]) {
    let Ok(scene) = gltf_import::load_from_bytes(Path::new("/nonexistent/fuzz/model.glb"), bytes) else {
        return;
    };
    for mesh in &scene.meshes {
        let world = mesh.to_world_triangles();
        assert_eq!(world.positions.len(), mesh.positions.len());
    }
    let _ = scene.world_bounds();
}

fn corpus(target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus").join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
}

/// Every committed seed of the scene parser corpus (the example scenes and hand-written variants).
#[test]
fn scene_parser_seed_corpus() {
    let files = corpus("scene_parser");
    assert!(files.len() >= 20, "{} seeds", files.len());
    for file in files {
        let bytes = std::fs::read(&file).expect("seed");
        if let Ok(text) = std::str::from_utf8(&bytes) {
            eprintln!("{}", file.display());
            scene_parser(text);
        }
    }
}

/// Every committed seed of the glTF corpus (sample models, truncated and corrupted copies).
#[test]
fn gltf_import_seed_corpus() {
    let files = corpus("gltf_import");
    assert!(files.len() >= 5, "{} seeds", files.len());
    for file in files {
        eprintln!("{}", file.display());
        gltf_import(&std::fs::read(&file).expect("seed"));
    }
}
