//! `softgpu bench`: the JSON schema and values of a short run on both sides (OSMesa needed, as for the ref-gl tests), the full protocol (runs, LP_NUM_THREADS, hashes, peak memory, S6's triangle rate), the run without llvmpipe, and bad input.

use std::path::PathBuf;
use std::process::{Command, Output};

use serde_json::Value;

fn softgpu(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_softgpu"));
    command.args(args);
    for (k, v) in env {
        command.env(k, v);
    }
    command.output().unwrap()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("softgpu-bench-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn number(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} is not a number: {v}"))
}

/// The fields of CLI.md's bench object, every one present.
const FIELDS: [&str; 14] = [
    "scene",
    "width",
    "height",
    "threads",
    "frames",
    "softgpu_ms_median",
    "softgpu_ms_min",
    "llvmpipe_ms_median",
    "llvmpipe_ms_min",
    "ratio",
    "images_match",
    "diff_fraction_8",
    "diff_fraction_2",
    "counters",
];

fn run_json(dir: &std::path::Path, args: &[&str], env: &[(&str, &str)]) -> (Output, Vec<Value>) {
    let json = dir.join("bench.json");
    let mut all: Vec<&str> = args.to_vec();
    all.extend(["--json", json.to_str().unwrap()]);
    let out = softgpu(&all, env);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&json).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    (out, v.as_array().expect("a JSON array").clone())
}

#[test]
fn bench_reports_both_sides_with_consistent_figures() {
    let dir = temp_dir("both");
    let png = dir.join("png");
    let args =
        ["bench", "--scenes", "S0,S5", "--size", "160x90", "--frames", "2", "--warmup", "1", "--threads", "2", "--png"];
    let mut args: Vec<&str> = args.to_vec();
    args.push(png.to_str().unwrap());
    let (out, scenes) = run_json(&dir, &args, &[]);
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert_eq!(scenes.len(), 2);
    for (v, id) in scenes.iter().zip(["S0", "S5"]) {
        for field in FIELDS {
            assert!(v.get(field).is_some(), "{id}: no {field}: {v}");
        }
        assert_eq!(v["scene"], id);
        assert_eq!((v["width"].as_u64(), v["height"].as_u64()), (Some(160), Some(90)));
        assert_eq!((v["threads"].as_u64(), v["frames"].as_u64()), (Some(2), Some(2)));
        let (median, min) = (number(v, "softgpu_ms_median"), number(v, "softgpu_ms_min"));
        let (gl_median, gl_min) = (number(v, "llvmpipe_ms_median"), number(v, "llvmpipe_ms_min"));
        assert!(0.0 < min && min <= median, "{id}: softgpu {min} .. {median}");
        assert!(0.0 < gl_min && gl_min <= gl_median, "{id}: llvmpipe {gl_min} .. {gl_median}");
        let ratio = number(v, "ratio");
        assert!(
            (ratio - median / gl_median).abs() <= 1e-9 * ratio,
            "{id}: ratio {ratio} is not {median} / {gl_median}"
        );
        let (over8, over2) = (number(v, "diff_fraction_8"), number(v, "diff_fraction_2"));
        assert!((0.0..=1.0).contains(&over8) && over8 <= over2 && over2 <= 1.0, "{id}: {over8} {over2}");
        let matched = v["images_match"].as_bool().expect("images_match is a boolean");
        assert_eq!(matched, over8 <= 0.01 && over2 <= 0.05, "{id}: images_match against {over8}, {over2}");
        assert_eq!(v["counters"]["name"], "frame");
        // The table names the scene with its ratio.
        let line = stdout.lines().find(|l| l.starts_with(id)).unwrap_or_else(|| panic!("{id} row in {stdout}"));
        assert!(line.contains(&format!("{ratio:.2}")), "{line}");
        for side in ["softgpu", "llvmpipe"] {
            assert!(png.join(format!("{id}_{side}.png")).exists(), "{id}_{side}.png");
        }
    }
    // S0 is the clear alone, identical on both sides; S5 is 16 full-screen blended quads.
    let (s0, s5) = (&scenes[0], &scenes[1]);
    assert_eq!((number(s0, "diff_fraction_8"), number(s0, "diff_fraction_2")), (0.0, 0.0));
    assert_eq!(s0["images_match"], true);
    assert_eq!(s0["counters"]["primitives_submitted"], 0);
    assert_eq!(s5["counters"]["blended_writes"], 16 * 160 * 90);
    assert_eq!(s5["counters"]["primitives_submitted"], 32);
}

#[test]
fn without_osmesa_the_softgpu_side_runs_and_llvmpipe_is_null() {
    let dir = temp_dir("no-osmesa");
    let args = ["bench", "--scenes", "S0,S3", "--size", "64x36", "--frames", "1", "--warmup", "0"];
    let (out, scenes) = run_json(&dir, &args, &[("SOFTGPU_OSMESA", "/nonexistent/libOSMesa.so")]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("llvmpipe is missing") && stderr.contains("/nonexistent/libOSMesa.so"), "{stderr}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("missing"));
    assert_eq!(scenes.len(), 2);
    for v in &scenes {
        assert!(number(v, "softgpu_ms_median") > 0.0);
        for field in
            ["llvmpipe_ms_median", "llvmpipe_ms_min", "ratio", "images_match", "diff_fraction_8", "diff_fraction_2"]
        {
            assert!(v[field].is_null(), "{field}: {v}");
        }
    }
    // S3 still does its work: the torus is shaded with three texture units.
    assert!(scenes[1]["counters"]["fragments_shaded"].as_u64().unwrap() > 0);
    assert_eq!(scenes[1]["counters"]["texel_fetches"].as_array().unwrap().len(), 3);
}

/// FNV-1a (64 bit), written out here from its definition.
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut hash: u64 = 0xcbf29ce484222325;
    for &b in bytes {
        hash ^= u64::from(b);
        hash = hash.wrapping_mul(0x100000001b3);
    }
    hash
}

#[test]
fn the_protocol_runs_twice_with_both_lp_settings_and_reports_hashes_memory_and_triangle_rates() {
    let dir = temp_dir("protocol");
    let png = dir.join("png");
    let args = ["bench", "--scenes", "S0,S6", "--size", "64x36", "--frames", "1", "--warmup", "0", "--threads", "2"];
    let mut args: Vec<&str> = args.to_vec();
    args.extend(["--protocol", "full", "--png", png.to_str().unwrap()]);
    let (out, scenes) = run_json(&dir, &args, &[("LP_NUM_THREADS", "3")]);
    let stdout = String::from_utf8(out.stdout).unwrap();
    // run 1 unset, run 1 LP_NUM_THREADS=1, run 2 unset, run 2 = 1; S0 then S6 in each.
    assert_eq!(scenes.len(), 8);
    for (k, v) in scenes.iter().enumerate() {
        let (run, lp, id) = (1 + k / 4, (k / 2) % 2, ["S0", "S6"][k % 2]);
        for field in FIELDS {
            assert!(v.get(field).is_some(), "{id}: no {field}: {v}");
        }
        assert_eq!((v["scene"].as_str(), v["run"].as_u64()), (Some(id), Some(run as u64)), "{v}");
        // `full` sets the variable for each side: unset (null), then 1; never the inherited 3.
        let expected_lp = if lp == 0 { Value::Null } else { Value::from(1) };
        assert_eq!(v["lp_num_threads"], expected_lp, "{v}");
        for side in ["softgpu", "llvmpipe"] {
            let hash = v[format!("hash_{side}")].as_str().unwrap_or_else(|| panic!("hash_{side}: {v}"));
            assert!(hash.len() == 16 && hash.chars().all(|c| c.is_ascii_hexdigit()), "{hash}");
            let mb = number(v, &format!("{side}_peak_mb"));
            assert!(mb > 1.0 && mb < 65536.0, "{id} {side}: {mb} MB");
        }
        let median = number(v, "softgpu_ms_median");
        let triangles = v["triangles"].as_u64().expect("triangles");
        assert_eq!(Some(triangles), v["counters"]["primitives_submitted"].as_u64());
        let rate = number(v, "mtri_per_s");
        assert!((rate - triangles as f64 / median / 1000.0).abs() <= 1e-9 * rate.max(1.0), "{v}");
        assert!(number(v, "softgpu_cpu_ms_median") >= 0.0);
        // Every run and thread setting gives the same image as the first.
        assert_eq!(v["hash_softgpu"], scenes[k % 2]["hash_softgpu"], "{id}: softgpu hash of run {run}");
        assert_eq!(v["hash_llvmpipe"], scenes[k % 2]["hash_llvmpipe"], "{id}: llvmpipe hash of run {run}");
    }
    let (s0, s6) = (&scenes[0], &scenes[1]);
    // S6: the million-triangle field, the same image on both sides.
    assert_eq!(s6["triangles"], 1_048_576);
    assert!(number(s6, "mtri_per_s") > 0.0 && number(s6, "llvmpipe_mtri_per_s") > 0.0);
    assert_eq!(s6["images_match"], true, "{s6}");
    // S0 is the clear alone: the same pixels, so the same hash on both sides.
    assert_eq!(s0["hash_softgpu"], s0["hash_llvmpipe"]);
    assert_eq!(s0["triangles"], 0);
    // The hash is FNV-1a of the RGBA buffer written as PNG (row 0 at the top).
    let image = image::open(png.join("S6_softgpu.png")).unwrap().to_rgba8();
    assert_eq!(format!("{:016x}", fnv1a(image.as_raw())), s6["hash_softgpu"].as_str().unwrap());
    assert!(stdout.contains("(all 4 equal)"), "{stdout}");
    let header = stdout.lines().next().unwrap();
    for column in ["run", "LP", "sg MB", "lp MB", "sg Mtri/s"] {
        assert!(header.contains(column), "{header}");
    }
}

#[test]
fn bad_bench_arguments_exit_1_with_a_clear_error() {
    let cases: [(&[&str], &str); 10] = [
        (&["bench", "--scenes", "S0,S9"], "unknown scene id 'S9'"),
        (&["bench", "--scenes", "s1"], "unknown scene id 's1'"),
        (&["bench", "--frames", "0"], "--frames must be 1..="),
        (&["bench", "--warmup", "100001"], "--warmup must be 0..="),
        (&["bench", "--size", "0x10"], "invalid --size '0x10'"),
        (&["bench", "--threads", "0"], "--threads must be at least 1"),
        (&["bench", "--runs", "0"], "--runs must be 1..="),
        (&["bench", "--lp-threads", "default,0"], "--lp-threads: '0'"),
        (&["bench", "--protocol", "fast"], "unknown protocol 'fast'"),
        (&["bench", "--internal-side", "gpu", "--scenes", "S0", "--internal-out", "/tmp"], "unknown side 'gpu'"),
    ];
    for (args, message) in cases {
        let out = softgpu(args, &[]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.starts_with("error: ") && stderr.contains(message), "{args:?}: {stderr}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}
