//! Golden images of the built-in scenes at their own sizes (raster-smoke 320x180; the mechanism
//! grids at the size that keeps their labels readable). `SOFTGPU_BLESS=1` rewrites them; on a
//! mismatch the actual image and a diff image are written to target/golden/.

use std::path::PathBuf;

use softgpu::Renderer;
use softgpu_scene::builtin::{builtin, BUILTINS};
use softgpu_scene::image::{read_png_rgba8, write_png_rgba8};

#[test]
fn builtin_scenes_match_their_golden_images() {
    let golden_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let out_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/golden");
    std::fs::create_dir_all(&out_dir).unwrap();
    let bless = std::env::var("SOFTGPU_BLESS").is_ok_and(|v| v == "1");
    let renderer = Renderer::new(2).unwrap();
    let mut failures = Vec::new();
    for info in BUILTINS {
        let scene = builtin(info.name, None).unwrap();
        let (w, h) = (scene.framebuffer.width, scene.framebuffer.height);
        let (target, _) = scene.render(&renderer).unwrap();
        let actual = target.read_rgba8_top_down().unwrap();
        let golden = golden_dir.join(format!("{}.png", info.name));
        if bless {
            write_png_rgba8(&golden, w, h, &actual).unwrap();
            continue;
        }
        let (gw, gh, expected) = read_png_rgba8(&golden)
            .unwrap_or_else(|e| panic!("{}: {e} (bless with SOFTGPU_BLESS=1)", golden.display()));
        assert_eq!((gw, gh), (w, h), "{}: golden size", info.name);
        let differing = actual.chunks(4).zip(expected.chunks(4)).filter(|(a, b)| a != b).count();
        if differing > 0 {
            let diff: Vec<u8> = actual
                .chunks(4)
                .zip(expected.chunks(4))
                .flat_map(|(a, b)| if a == b { [a[0] / 4, a[1] / 4, a[2] / 4, 255] } else { [255, 0, 255, 255] })
                .collect();
            write_png_rgba8(&out_dir.join(format!("{}.actual.png", info.name)), w, h, &actual).unwrap();
            write_png_rgba8(&out_dir.join(format!("{}.diff.png", info.name)), w, h, &diff).unwrap();
            failures.push(format!("{}: {differing} pixels differ", info.name));
        }
    }
    assert!(failures.is_empty(), "golden mismatches (see target/golden): {failures:?}");
}
