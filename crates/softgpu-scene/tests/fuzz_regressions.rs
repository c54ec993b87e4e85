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

/// The error of parsing `text` as a scene file (it must not parse).
fn scene_error(text: &str) -> String {
    match SceneDocument::parse(text, Path::new("/nonexistent/fuzz/scene.toml")) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e.to_string(),
    }
}

/// Found by probing the fuzz targets: sizes within the per-side limits that would still have
/// allocated gigabytes or built hundreds of millions of triangles are errors now, each naming
/// the value and the limit, before anything is allocated.
#[test]
fn absurd_procedural_sizes_are_errors_before_allocation() {
    for (text, expected) in [
        ("[textures.t]\nchecker = { size = 16384, squares = 2 }\n", "size 16384 is out of range 1..=4096"),
        ("[textures.t]\nnoise = { size = 16384 }\n", "size 16384 is out of range 1..=4096"),
        (
            "[environment]\ndynamic = { position = [0.0, 0.0, 0.0], size = 16384 }\n",
            "dynamic environment size 16384 is out of range 1..=1024",
        ),
        (
            "[environment]\ndynamic = { position = [0.0, 0.0, 0.0], size = 2048 }\n",
            "dynamic environment size 2048 is out of range 1..=1024",
        ),
        ("[[objects]]\nmesh.teapot = { subdivisions = 2048 }\n", "268435456 triangles"),
        ("[[objects]]\nmesh.plane = { segments = 2048 }\n", "8388608 triangles"),
        ("[[objects]]\nmesh.sphere = { slices = 2048, stacks = 2048 }\n", "8388608 triangles"),
    ] {
        let message = scene_error(text);
        assert!(message.contains(expected), "{text}: {message}");
        assert!(message.starts_with("/nonexistent/fuzz/scene.toml:1:1: "), "{message}");
    }
}

/// Found by probing the glTF target: a percent sign followed by a multi-byte character in a URI
/// panicked by slicing the string inside the character; now the URI is decoded byte-wise and the
/// missing file is an error naming it.
#[test]
fn percent_before_a_multibyte_character_in_a_uri_is_not_a_panic() {
    for text in [
        r#"{"asset":{"version":"2.0"},"buffers":[{"uri":"%aé","byteLength":1}]}"#,
        r#"{"asset":{"version":"2.0"},"buffers":[{"uri":"data:,%aé","byteLength":1}]}"#,
        r#"{"asset":{"version":"2.0"},"images":[{"uri":"%é%"}]}"#,
    ] {
        gltf_import(text.as_bytes());
    }
    let Err(err) = gltf_import::load_from_bytes(
        Path::new("/nonexistent/fuzz/model.gltf"),
        r#"{"asset":{"version":"2.0"},"buffers":[{"uri":"%aé","byteLength":1}]}"#.as_bytes(),
    ) else {
        panic!("the buffer does not exist");
    };
    assert!(err.to_string().contains("%aé"), "{err}");
}
