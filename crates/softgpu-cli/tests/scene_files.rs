//! Scene files through the `softgpu` command: the examples render, info and stats report their passes,
//! animations, EXR output of float targets, and a multipass technique written entirely in a file.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn softgpu<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_softgpu")).args(args).output().unwrap()
}

fn ok(args: &[&str]) -> Output {
    let out = softgpu(args);
    assert_eq!(out.status.code(), Some(0), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    out
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("softgpu-scene-files-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn examples_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/scenes"))
}

/// An RGBA8 image read back from a PNG.
struct Image {
    width: u32,
    height: u32,
    rgba: Vec<[u8; 4]>,
}

impl Image {
    fn px(&self, x: u32, y: u32) -> [u8; 4] {
        self.rgba[(y * self.width + x) as usize]
    }
}

fn read_png(path: &Path) -> Image {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.bit_depth, png::BitDepth::Eight, "{}", path.display());
    let channels = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        other => panic!("{}: PNG colour type {other:?}, expected RGB or RGBA", path.display()),
    };
    let rgba = buf[..info.buffer_size()]
        .chunks(channels)
        .map(|c| [c[0], c[1], c[2], if channels == 4 { c[3] } else { 255 }])
        .collect();
    Image { width: info.width, height: info.height, rgba }
}

fn distinct_colours(image: &Image) -> usize {
    image.rgba.iter().map(|p| [p[0], p[1], p[2]]).collect::<HashSet<_>>().len()
}

/// Every example scene renders at 160x90 into a valid PNG of that size that shows something.
#[test]
fn every_example_scene_renders() {
    let assets = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/assets"));
    assert!(assets.is_dir(), "the examples refer to the shared assets: {} is missing", assets.display());
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(examples_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 5, "the example scenes: {scenes:?}");
    let dir = temp_dir("examples");
    for scene in &scenes {
        let out = dir.join(format!("{}.png", scene.file_stem().unwrap().to_str().unwrap()));
        ok(&["render", s(scene), "-o", s(&out), "--size", "160x90"]);
        let image = read_png(&out);
        assert_eq!((image.width, image.height), (160, 90), "{}", scene.display());
        let colours = distinct_colours(&image);
        assert!(colours >= 16, "{}: only {colours} distinct colours", scene.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `info` lists the shadow-volume scene's passes; `stats --json` reports them with stencil writes
/// in the volume pass.
#[test]
fn info_and_stats_report_the_shadow_volume_passes() {
    let scene = examples_dir().join("shadow-volumes.toml");
    let expected = ["ambient", "shadow volumes: sun", "light: sun"];
    let info = String::from_utf8(ok(&["info", s(&scene)]).stdout).unwrap();
    let mut from = 0;
    for name in expected {
        let at = info[from..].find(name).unwrap_or_else(|| panic!("info lacks pass {name:?} (in order): {info}"));
        from += at + name.len();
    }
    let stats = ok(&["stats", s(&scene), "--json", "--size", "160x90"]);
    let v: serde_json::Value = serde_json::from_slice(&stats.stdout).unwrap();
    assert_eq!((v["width"].as_u64(), v["height"].as_u64()), (Some(160), Some(90)));
    let passes = v["passes"].as_array().unwrap();
    let names: Vec<&str> = passes.iter().map(|p| p["name"].as_str().unwrap()).collect();
    assert_eq!(names, expected, "the passes in order");
    let pass = |name: &str| passes.iter().find(|p| p["name"] == name).unwrap();
    assert!(pass("shadow volumes: sun")["stencil_writes"].as_u64().unwrap() > 0, "the volumes write the stencil");
    assert!(pass("light: sun")["fragments_passed"].as_u64().unwrap() > 0, "the light pass lights something");
    assert_eq!(pass("ambient")["stencil_writes"], 0);
}

const ANIMATED: &str = r#"
[output]
size = [320, 180]
background = [0.1, 0.1, 0.15, 1.0]

[camera]
position = [0.0, 2.0, 5.0]
target = [0.0, 0.5, 0.0]
orbit = 15.0

[[lights]]
type = "point"
position = [3.0, 5.0, 4.0]

[textures.checker]
checker = { size = 64, squares = 8 }

[materials.floor]
lit = { texture = { name = "checker" } }

[materials.red]
lit = { diffuse = [0.9, 0.2, 0.1, 1.0], specular = [1.0, 1.0, 1.0, 1.0], shininess = 40.0 }

[[objects]]
mesh.plane = { size = [6.0, 6.0], segments = 2 }
material = "floor"

[[objects]]
mesh.cube = { size = 1.0 }
material = "red"
translate = [0.0, 0.5, 0.0]
spin = [0.0, 25.0, 10.0]
"#;

/// `--frames 3` writes three different frames through the `%04d` pattern, and frame 0 is exactly
/// the plain render.
#[test]
fn frames_write_an_animation_whose_first_frame_is_the_plain_render() {
    let dir = temp_dir("frames");
    let scene = dir.join("anim.toml");
    std::fs::write(&scene, ANIMATED).unwrap();
    let pattern = dir.join("out/f_%04d.png");
    ok(&["render", s(&scene), "--frames", "3", "-o", s(&pattern), "--size", "160x90"]);
    let plain = dir.join("plain.png");
    ok(&["render", s(&scene), "-o", s(&plain), "--size", "160x90"]);
    let mut written: Vec<String> =
        std::fs::read_dir(dir.join("out")).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    written.sort();
    assert_eq!(written, ["f_0000.png", "f_0001.png", "f_0002.png"]);
    let frames: Vec<Image> = written.iter().map(|f| read_png(&dir.join("out").join(f))).collect();
    for f in &frames {
        assert_eq!((f.width, f.height), (160, 90));
    }
    assert_ne!(frames[0].rgba, frames[1].rgba, "frame 1 moved");
    assert_ne!(frames[1].rgba, frames[2].rgba, "frame 2 moved");
    assert_ne!(frames[0].rgba, frames[2].rgba);
    assert_eq!(
        std::fs::read(dir.join("out/f_0000.png")).unwrap(),
        std::fs::read(&plain).unwrap(),
        "frame 0 is byte-identical to a plain render"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

const FLOAT_SCENE: &str = r#"
[output]
size = [160, 90]
color = "rgba32f"
background = [0.2, 0.3, 0.45, 1.0]

[camera]
position = [0.0, 1.5, 4.0]
target = [0.3, 0.4, 0.0]

[[lights]]
type = "point"
position = [2.0, 4.0, 3.0]

[materials.red]
lit = { diffuse = [0.9, 0.3, 0.1, 1.0], specular = [0.6, 0.6, 0.6, 1.0], shininess = 30.0 }

[[objects]]
mesh.plane = { size = [4.0, 4.0], segments = 2 }

[[objects]]
mesh.sphere = { radius = 0.6 }
material = "red"
translate = [0.8, 0.6, 0.0]
"#;

fn read_exr(path: &Path) -> image::Rgba32FImage {
    image::ImageReader::open(path)
        .unwrap()
        .with_guessed_format()
        .unwrap()
        .decode()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgba32f()
}

/// A float target written as EXR reads back at its size with the PNG's values (within 1/255 where
/// the PNG is not saturated), the right way up.
#[test]
fn exr_of_a_float_scene_matches_its_png() {
    let dir = temp_dir("exr");
    let scene = dir.join("float.toml");
    std::fs::write(&scene, FLOAT_SCENE).unwrap();
    let (exr, png) = (dir.join("out.exr"), dir.join("out.png"));
    ok(&["render", s(&scene), "-o", s(&exr)]);
    ok(&["render", s(&scene), "-o", s(&png)]);
    let float = read_exr(&exr);
    let bytes = read_png(&png);
    assert_eq!(float.dimensions(), (160, 90));
    assert_eq!((bytes.width, bytes.height), (160, 90));
    assert!(distinct_colours(&bytes) >= 16, "the scene shows something");
    let mut compared = 0;
    for y in 0..90 {
        for x in 0..160 {
            let f = float.get_pixel(x, y).0;
            let b = bytes.px(x, y);
            for c in 0..3 {
                if b[c] == 255 || b[c] == 0 {
                    continue;
                }
                compared += 1;
                let diff = (f[c] * 255.0 - b[c] as f32).abs();
                assert!(diff <= 1.0, "({x}, {y}) channel {c}: EXR {} vs PNG {}", f[c], b[c]);
            }
        }
    }
    assert!(compared > 160 * 90 * 2, "most channels are unsaturated and compared ({compared})");
    // Row 0 is the top: the background above, the floor below.
    let top = float.get_pixel(2, 2).0;
    assert!((top[0] - 0.2).abs() < 1e-3 && (top[2] - 0.45).abs() < 1e-3, "background at the top: {top:?}");
    assert_ne!(bytes.px(2, 87), bytes.px(2, 2), "the floor at the bottom");
    let _ = std::fs::remove_dir_all(&dir);
}

/// An HDR background colour above 1 survives in the EXR of a float target (and saturates the PNG).
#[test]
fn exr_keeps_values_above_one() {
    let dir = temp_dir("hdr");
    let scene = dir.join("hdr.toml");
    std::fs::write(&scene, FLOAT_SCENE.replace("[0.2, 0.3, 0.45, 1.0]", "[4.0, 2.5, 0.5, 1.0]")).unwrap();
    let (exr, png) = (dir.join("hdr.exr"), dir.join("hdr.png"));
    ok(&["render", s(&scene), "-o", s(&exr), "--size", "96x54"]);
    ok(&["render", s(&scene), "-o", s(&png), "--size", "96x54"]);
    let float = read_exr(&exr);
    assert_eq!(float.dimensions(), (96, 54));
    let corner = float.get_pixel(1, 1).0;
    assert!((corner[0] - 4.0).abs() < 1e-3 && (corner[1] - 2.5).abs() < 1e-3, "HDR kept: {corner:?}");
    assert!((corner[2] - 0.5).abs() < 1e-3, "{corner:?}");
    let bytes = read_png(&png);
    assert_eq!(&bytes.px(1, 1)[..2], &[255, 255], "the PNG saturates");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two uniform textures: A, and B multiplied over it by a second pass.
const A: [f32; 3] = [0.8, 0.5, 0.25];
const B: [f32; 3] = [0.5, 0.6, 1.0];

fn explicit_passes_scene() -> String {
    let c = |v: [f32; 3]| format!("[{:?}, {:?}, {:?}, 1.0]", v[0], v[1], v[2]);
    format!(
        r#"
[output]
size = [64, 36]
background = [0.0, 0.0, 0.0, 1.0]

[camera]
position = [0.0, 4.0, 0.0]
target = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]

[textures.a]
checker = {{ size = 8, squares = 1, colors = [{a}, {a}] }}

[textures.b]
checker = {{ size = 8, squares = 1, colors = [{b}, {b}] }}

[[objects]]
name = "quad"
mesh.plane = {{ size = [20.0, 20.0], segments = 1 }}

[[passes]]
name = "base"
objects = ["quad"]
lights = []
color = [1.0, 1.0, 1.0, 1.0]
state.depth = {{ test_enabled = true, compare = "less", write_enabled = true }}
[[passes.units]]
texture = "a"
sampler = {{ min_filter = "nearest", mag_filter = "nearest" }}
env = {{ mode = "modulate" }}

[[passes]]
name = "multiply"
objects = ["quad"]
lights = []
color = [1.0, 1.0, 1.0, 1.0]
state.depth = {{ test_enabled = true, compare = "equal", write_enabled = false }}
state.blend.enabled = true
state.blend.color = {{ src_factor = "dst_color", dst_factor = "zero" }}
state.blend.alpha = {{ src_factor = "zero", dst_factor = "one" }}
[[passes.units]]
texture = "b"
sampler = {{ min_filter = "nearest", mag_filter = "nearest" }}
env = {{ mode = "modulate" }}
"#,
        a = c(A),
        b = c(B)
    )
}

/// A technique written in the file: pass 1 draws the quad with texture A under depth LESS, pass 2
/// draws it again with texture B under blend DST_COLOR × ZERO; every pixel is A × B.
#[test]
fn explicit_passes_multiply_two_textures() {
    let dir = temp_dir("passes");
    let scene = dir.join("passes.toml");
    std::fs::write(&scene, explicit_passes_scene()).unwrap();
    let png = dir.join("out.png");
    ok(&["render", s(&scene), "-o", s(&png)]);
    let image = read_png(&png);
    assert_eq!((image.width, image.height), (64, 36));
    let expected: Vec<f32> = (0..3).map(|c| A[c] * B[c] * 255.0).collect();
    for (x, y) in [(32, 18), (1, 1), (62, 1), (1, 34), (62, 34), (20, 10)] {
        let p = image.px(x, y);
        for c in 0..3 {
            assert!(
                (p[c] as f32 - expected[c]).abs() <= 2.0,
                "({x}, {y}) channel {c}: {} vs A×B = {} (pixel {p:?})",
                p[c],
                expected[c]
            );
        }
    }
    // The product differs from either texture alone, so both passes drew.
    let differs = |t: [f32; 3]| (0..3).any(|c| (t[c] * 255.0 - expected[c]).abs() > 10.0);
    assert!(differs(A) && differs(B));
    let stats = ok(&["stats", s(&scene), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&stats.stdout).unwrap();
    let passes = v["passes"].as_array().unwrap();
    let pass = |name: &str| passes.iter().find(|p| p["name"] == name).unwrap_or_else(|| panic!("no pass {name}: {v}"));
    assert_eq!(pass("base")["fragments_passed"], 64 * 36, "pass 1 covers the target");
    assert_eq!(pass("multiply")["fragments_passed"], 64 * 36, "pass 2 passes depth EQUAL everywhere");
    assert_eq!(pass("multiply")["blended_writes"], 64 * 36, "and blends every pixel");
    let _ = std::fs::remove_dir_all(&dir);
}
