//! `render --show KIND` and the cost fields of `stats` (CLI.md extensions in docs/CLI-extensions.md):
//! visualizations are written as PNGs, inapplicable kinds and bad options are user errors, and
//! `stats --json` carries target and texture bytes and per-stage times.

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
fn render_show_writes_each_visualization_and_refuses_what_does_not_apply() {
    let dir = temp_dir("show");
    for (kind, scene) in [
        ("overdraw", "builtin:raster-smoke"),
        ("stencil", "builtin:sv-zpass"),
        ("shadow-texels", "builtin:sm-williams"),
        ("mip-level", "builtin:bench-s3"),
        ("tangent-frames", "builtin:bump-tangent-dot3"),
    ] {
        let png = dir.join(format!("{kind}.png"));
        let out = softgpu(&["render", scene, "--show", kind, "-o", png.to_str().unwrap(), "--size", "96x54"]);
        assert!(out.status.success(), "{kind}: {}", String::from_utf8_lossy(&out.stderr));
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        assert_eq!(u32::from_be_bytes(bytes[16..20].try_into().unwrap()), 96);
    }
    let png = dir.join("x.png");
    let png = png.to_str().unwrap();
    for (args, needles) in [
        (vec!["render", "builtin:raster-smoke", "--show", "mip-level", "-o", png], vec!["raster-smoke", "texture"]),
        (vec!["render", "builtin:mip-filters", "--show", "stencil", "-o", png], vec!["mip-filters", "stencil"]),
        (vec!["render", "builtin:raster-smoke", "--show", "heat", "-o", png], vec!["heat", "overdraw"]),
        (vec!["render", "builtin:raster-smoke", "--show", "overdraw", "-o", "x.exr"], vec![".png"]),
        (vec!["render", "builtin:raster-smoke", "--show", "overdraw", "--frames", "2", "-o", png], vec!["--frames"]),
    ] {
        let out = softgpu(&args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.starts_with("error: "), "{err}");
        for n in needles {
            assert!(err.contains(n), "{args:?}: {err}");
        }
    }
}

#[test]
fn stats_json_has_target_and_texture_bytes_and_stage_times() {
    let out = softgpu(&["stats", "builtin:bench-s3", "--json", "--size", "160x90", "--threads", "2"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["stages_measured"], true);
    let frame = &v["frame"];
    assert_eq!(frame["target_bytes_read"], frame["bytes_read"]);
    assert_eq!(frame["target_bytes_written"], frame["bytes_written"]);
    let fetches: u64 = frame["texel_fetches"].as_array().unwrap().iter().map(|f| f.as_u64().unwrap()).sum();
    let texture_bytes = frame["texture_bytes_read"].as_u64().unwrap();
    // S3's textures are RGBA8 (4 bytes a texel).
    assert!(fetches > 0);
    assert_eq!(texture_bytes, 4 * fetches);
    for stage in ["front_end", "clear", "raster", "fragment"] {
        assert!(frame["stage_ms"][stage].as_f64().unwrap() > 0.0, "{stage}: {}", frame["stage_ms"]);
    }
    let table = softgpu(&["stats", "builtin:bench-s3", "--size", "160x90"]);
    let text = String::from_utf8(table.stdout).unwrap();
    assert!(text.contains("texture-rd") && text.contains("fragment"), "{text}");
}

#[test]
fn gallery_index_shows_each_scenes_per_pass_table() {
    let dir = temp_dir("gallery-stats");
    let out = softgpu(&["gallery", "--out", dir.to_str().unwrap(), "--size", "32x18"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    let figures = html.matches("<figure>").count();
    assert_eq!(html.matches("<table class=\"stats\">").count(), figures, "one table per scene");
    // bench-s1's passes by name, and its frame row.
    let s1 = &html[html.find("bench-s1.png").unwrap()..];
    let s1 = &s1[..s1.find("</figure>").unwrap()];
    for pass in ["ambient", "volumes", "lit", "frame"] {
        assert!(s1.contains(&format!("<td>{pass}</td>")), "{pass} in {s1}");
    }
}
