//! Golden images of the built-in scenes at their own sizes (raster-smoke 320x180; the mechanism
//! grids at the size that keeps their labels readable) and of the example scene files
//! (examples/scenes, 320x180). `SOFTGPU_BLESS=1` rewrites them (`SOFTGPU_BLESS=a,b` only those); on a mismatch the actual image and
//! a diff image are written to target/golden/.

use std::path::PathBuf;

use softgpu::Renderer;
use softgpu_scene::builtin::{builtin, builtins};
use softgpu_scene::image::{read_png_rgba8, write_png_rgba8};
use softgpu_scene::scene_file::SceneDocument;
use softgpu_scene::Scene;

/// Renders `scene` and compares it with `tests/golden/NAME.png`; returns a failure message.
fn check_golden(name: &str, scene: &Scene, renderer: &Renderer) -> Option<String> {
    let golden_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let out_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/golden");
    std::fs::create_dir_all(&out_dir).unwrap();
    // SOFTGPU_BLESS=1 blesses every image; SOFTGPU_BLESS=name,name only those.
    let bless = std::env::var("SOFTGPU_BLESS").is_ok_and(|v| v == "1" || v.split(',').any(|n| n == name));
    let (w, h) = (scene.framebuffer.width, scene.framebuffer.height);
    let (target, _) = scene.render(renderer).unwrap();
    let actual = target.read_rgba8_top_down().unwrap();
    let golden = golden_dir.join(format!("{name}.png"));
    if bless {
        write_png_rgba8(&golden, w, h, &actual).unwrap();
        return None;
    }
    let (gw, gh, expected) =
        read_png_rgba8(&golden).unwrap_or_else(|e| panic!("{}: {e} (bless with SOFTGPU_BLESS=1)", golden.display()));
    assert_eq!((gw, gh), (w, h), "{name}: golden size");
    let differing = actual.chunks(4).zip(expected.chunks(4)).filter(|(a, b)| a != b).count();
    if differing == 0 {
        return None;
    }
    let diff: Vec<u8> = actual
        .chunks(4)
        .zip(expected.chunks(4))
        .flat_map(|(a, b)| if a == b { [a[0] / 4, a[1] / 4, a[2] / 4, 255] } else { [255, 0, 255, 255] })
        .collect();
    write_png_rgba8(&out_dir.join(format!("{name}.actual.png")), w, h, &actual).unwrap();
    write_png_rgba8(&out_dir.join(format!("{name}.diff.png")), w, h, &diff).unwrap();
    Some(format!("{name}: {differing} pixels differ"))
}

#[test]
fn builtin_scenes_match_their_golden_images() {
    let renderer = Renderer::new(2).unwrap();
    let failures: Vec<String> = builtins()
        .iter()
        .filter_map(|info| check_golden(info.name, &builtin(info.name, None).unwrap(), &renderer))
        .collect();
    assert!(failures.is_empty(), "golden mismatches (see target/golden): {failures:?}");
}

#[test]
fn example_scene_files_match_their_golden_images() {
    let examples = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&examples)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 6, "expected the example scenes in {}", examples.display());
    let renderer = Renderer::new(2).unwrap();
    let mut failures = Vec::new();
    for file in &files {
        let document = SceneDocument::load(file).unwrap_or_else(|e| panic!("{e}"));
        let scene = document.scene(None, 0).unwrap();
        assert_eq!((scene.framebuffer.width, scene.framebuffer.height), (320, 180), "{}", file.display());
        let name = format!("example-{}", file.file_stem().unwrap().to_string_lossy());
        failures.extend(check_golden(&name, &scene, &renderer));
    }
    assert!(failures.is_empty(), "golden mismatches (see target/golden): {failures:?}");
}
