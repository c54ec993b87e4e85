//! The `softgpu` command's contract (shared CLI.md): outputs, JSON fields, exit codes, errors.

use std::process::Command;

fn softgpu(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_softgpu")).args(args).output().unwrap()
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("softgpu-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn render_writes_a_png_of_the_requested_size_deterministically() {
    let dir = temp_dir("render");
    let a = dir.join("a.png");
    let b = dir.join("b.png");
    let out =
        softgpu(&["render", "builtin:raster-smoke", "-o", a.to_str().unwrap(), "--size", "96x54", "--threads", "1"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out =
        softgpu(&["render", "builtin:raster-smoke", "-o", b.to_str().unwrap(), "--size", "96x54", "--threads", "2"]);
    assert!(out.status.success());
    let bytes = std::fs::read(&a).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    // IHDR width and height.
    assert_eq!(u32::from_be_bytes(bytes[16..20].try_into().unwrap()), 96);
    assert_eq!(u32::from_be_bytes(bytes[20..24].try_into().unwrap()), 54);
    assert_eq!(bytes, std::fs::read(&b).unwrap(), "same pixels, same file, for any thread count");
}

#[test]
fn stats_json_has_the_contract_fields_and_exact_counts() {
    let out = softgpu(&["stats", "builtin:raster-smoke", "--json", "--size", "128x64", "--threads", "2"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in ["scene", "width", "height", "threads", "tiles_per_worker", "passes", "frame"] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["width"], 128);
    assert_eq!(v["threads"], 2);
    let tiles: u64 = v["tiles_per_worker"].as_array().unwrap().iter().map(|t| t.as_u64().unwrap()).sum();
    assert_eq!(tiles, 2, "a 128x64 target is two 64x64 tiles");
    let pass = &v["passes"][0];
    for key in [
        "name",
        "primitives_submitted",
        "primitives_culled",
        "primitives_clipped",
        "fragments_rasterized",
        "fragments_early_rejected",
        "fragments_shaded",
        "fragments_passed",
        "depth_fail",
        "stencil_writes",
        "blended_writes",
        "texel_fetches",
        "dependent_fetches",
        "bytes_read",
        "bytes_written",
        "ms",
    ] {
        assert!(pass.get(key).is_some(), "pass lacks {key}");
    }
    // The stencil-window pass draws one full-screen quad: exactly width × height fragments.
    let window = v["passes"].as_array().unwrap().iter().find(|p| p["name"] == "stencil-window").unwrap();
    assert_eq!(window["fragments_rasterized"], 128 * 64);
    // Its stencil test passes exactly where the stencil-mask pass wrote.
    let mask = v["passes"].as_array().unwrap().iter().find(|p| p["name"] == "stencil-mask").unwrap();
    assert_eq!(window["fragments_passed"], mask["stencil_writes"]);
}

#[test]
fn list_prints_name_tab_description() {
    let out = softgpu(&["list"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.lines().all(|l| l.split('\t').count() == 2), "{text}");
    assert!(text.lines().any(|l| l.starts_with("raster-smoke\t")));
}

#[test]
fn gallery_writes_every_scene_and_an_index() {
    let dir = temp_dir("gallery");
    let out = softgpu(&["gallery", "--out", dir.to_str().unwrap(), "--size", "64x36"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(dir.join("raster-smoke.png").exists());
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert!(html.contains("raster-smoke.png"));
}

#[test]
fn user_errors_exit_1_with_a_message_naming_the_value() {
    let dir = temp_dir("errors");
    let png = dir.join("x.png");
    let jpg = dir.join("x.jpg");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["render", "builtin:nope", "-o", png.to_str().unwrap()], "nope"),
        (vec!["render", "builtin:raster-smoke", "-o", png.to_str().unwrap(), "--size", "0x10"], "0x10"),
        (vec!["render", "builtin:raster-smoke", "-o", png.to_str().unwrap(), "--size", "99999x10"], "99999x10"),
        (vec!["render", "builtin:raster-smoke", "-o", png.to_str().unwrap(), "--size", "axb"], "axb"),
        (vec!["render", "/no/such/scene.toml", "-o", png.to_str().unwrap()], "/no/such/scene.toml"),
        (vec!["render", "builtin:raster-smoke", "-o", "/no/such/dir/out.png"], "/no/such/dir/out.png"),
        (vec!["render", "builtin:raster-smoke", "-o", jpg.to_str().unwrap()], "x.jpg"),
        (vec!["stats", "builtin:raster-smoke", "--threads", "0"], "--threads"),
    ];
    for (args, needle) in cases {
        let out = softgpu(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.starts_with("error: ") && stderr.contains(needle), "{args:?}: {stderr}");
    }
    assert!(!png.exists(), "no output file after an error");
    assert!(std::fs::read_dir(&dir).unwrap().next().is_none(), "no partial files left behind");
}

/// A glTF model is framed by the automatic camera and lit by the default rig: the Duck fills the
/// middle of the picture in its yellow, the corners keep the background.
#[test]
fn render_frames_a_gltf_model() {
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/assets");
    let assets = std::env::var("SOFTGPU_ASSETS").map(std::path::PathBuf::from).unwrap_or(assets);
    let duck = assets.join("Duck/glTF-Binary/Duck.glb");
    assert!(duck.exists(), "the shared assets are needed: {} (or set SOFTGPU_ASSETS)", duck.display());
    let dir = temp_dir("model");
    let out = dir.join("duck.png");
    let run = softgpu(&["render", duck.to_str().unwrap(), "-o", out.to_str().unwrap(), "--size", "160x120"]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let decoder = png::Decoder::new(std::fs::File::open(&out).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let px = |x: usize, y: usize| &buf[(y * info.width as usize + x) * 4..(y * info.width as usize + x) * 4 + 3];
    let corner = px(2, 2).to_vec();
    let centre = px(80, 60);
    assert_ne!(centre, corner.as_slice(), "the model covers the centre");
    assert!(centre[0] > centre[2] + 40 && centre[1] > centre[2] + 40, "duck yellow at the centre: {centre:?}");
    assert_eq!(px(157, 2), corner.as_slice(), "corners are background");
}

/// Animated built-ins are built per frame: the shadow-map bias scenes' light moves with the frame
/// number, so `--frames` writes different pictures; a still built-in writes the same one.
#[test]
fn render_frames_of_an_animated_builtin_differ() {
    let dir = temp_dir("animated");
    for (name, moves) in [("sm-bias-right", true), ("sm-gated", false)] {
        let pattern = dir.join(format!("{name}_%02d.png"));
        let args = ["render", &format!("builtin:{name}"), "-o", pattern.to_str().unwrap(), "--frames", "2"];
        let run = softgpu(&[args.as_slice(), &["--size", "64x36", "--threads", "1"]].concat());
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        let frame = |k: u32| std::fs::read(dir.join(format!("{name}_{k:02}.png"))).unwrap();
        assert_eq!(frame(0) != frame(1), moves, "{name}: frames differ only when the scene moves");
    }
}
