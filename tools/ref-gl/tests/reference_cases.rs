//! Every reference case, run live by softgpu and by Mesa llvmpipe (OSMesa), compared under the
//! case's tolerance. Mesa must be installed (Debian package libosmesa6): without it this fails.

use std::collections::BTreeMap;
use std::path::PathBuf;

mod exact;

use ref_gl::with_reference;
use softgpu::Renderer;
use softgpu_cases::generate::{all_cases, random_case};
use softgpu_cases::run::{diff_image, rgba8_top_down};
use softgpu_cases::{compare, run_softgpu, Case, CaseOutput, Comparison};

fn known_differences() -> BTreeMap<String, String> {
    let text = include_str!("../known-differences.txt");
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let (name, why) = l.split_once('\t').expect("known-differences lines are NAME<TAB>REASON");
            (name.to_string(), why.to_string())
        })
        .collect()
}

fn artifacts_dir() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/ref-cases");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write_png(path: &PathBuf, w: u32, h: u32, rgba: &[u8]) {
    let file = std::fs::File::create(path).unwrap();
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), w, h);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.write_header().unwrap().write_image_data(rgba).unwrap();
}

fn save_artifacts(case: &Case, ours: &CaseOutput, mesa: &CaseOutput) {
    let dir = artifacts_dir();
    let stem = case.name.replace('/', "__");
    if let (Some(a), Some(b), Some(d)) = (rgba8_top_down(ours), rgba8_top_down(mesa), diff_image(ours, mesa)) {
        write_png(&dir.join(format!("{stem}.softgpu.png")), ours.width, ours.height, &a);
        write_png(&dir.join(format!("{stem}.llvmpipe.png")), mesa.width, mesa.height, &b);
        write_png(&dir.join(format!("{stem}.diff.png")), ours.width, ours.height, &d);
    }
}

fn run_both(case: &Case, renderer: &Renderer) -> (CaseOutput, CaseOutput, Comparison) {
    let ours = run_softgpu(case, renderer).unwrap_or_else(|e| panic!("softgpu failed on {}: {e}", case.name));
    let mesa = with_reference(|gl| gl.run(case))
        .unwrap_or_else(|e| panic!("Mesa (OSMesa) is required for the reference tests: {e}"))
        .unwrap_or_else(|e| panic!("Mesa failed on {}: {e}", case.name));
    let comparison = compare(case, &ours, &mesa);
    (ours, mesa, comparison)
}

#[test]
fn every_reference_case_matches_mesa_within_tolerance() {
    check_cases(all_cases(), 80);
}

#[test]
fn every_texturing_case_matches_mesa_within_tolerance() {
    check_cases(softgpu_cases::texture_cases::texture_cases(), 120);
}

#[test]
fn the_combine_state_space_matches_mesa() {
    check_cases(softgpu_cases::texture_cases::combine_space_cases(), 400);
}

fn check_cases(cases: Vec<Case>, minimum: usize) {
    let known = known_differences();
    let renderer = Renderer::new(2).unwrap();
    let mut per_mechanism: BTreeMap<String, (usize, usize)> = BTreeMap::new();
    let mut failures = Vec::new();
    let mut stale_known = Vec::new();
    let mut names = std::collections::HashSet::new();
    for case in &cases {
        assert!(names.insert(case.name.clone()), "duplicate case name {}", case.name);
        let (ours, mesa, c) = run_both(case, &renderer);
        let entry = per_mechanism.entry(case.mechanism.clone()).or_default();
        entry.0 += 1;
        if c.within_tolerance {
            entry.1 += 1;
        }
        let line = format!(
            "{}: {} of {} pixels differ ({:.3} %), max channel diff {}, max depth diff {}, stencil diffs {}, samples {:?} vs {:?}",
            case.name,
            c.differing_pixels,
            c.pixels,
            c.fraction() * 100.0,
            c.max_channel_diff,
            c.max_depth_diff,
            c.stencil_diffs,
            c.samples_passed.0,
            c.samples_passed.1
        );
        match (c.within_tolerance, known.contains_key(&case.name)) {
            (true, false) => {}
            (false, true) => println!("known difference: {line}"),
            (false, false) => {
                save_artifacts(case, &ours, &mesa);
                failures.push(line);
            }
            (true, true) => stale_known.push(case.name.clone()),
        }
    }
    println!("reference cases per mechanism (matching / total):");
    for (mechanism, (total, ok)) in &per_mechanism {
        println!("  {mechanism:<16} {ok:>4} / {total}");
    }
    println!("  {:<16} {:>4} / {}", "all", per_mechanism.values().map(|v| v.1).sum::<usize>(), cases.len());
    assert!(cases.len() >= minimum, "only {} cases", cases.len());
    assert!(stale_known.is_empty(), "listed as known differences but now matching: {stale_known:?}");
    assert!(
        failures.is_empty(),
        "{} cases differ from Mesa (images in target/ref-cases):\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// Random state and random triangles through both; a bounded count in CI, more with
/// SOFTGPU_DIFFERENTIAL_CASES=N. Where the two disagree, an exact per-pixel model
/// (`exact::pixel`) decides: softgpu must agree with it everywhere, and every pixel where Mesa
/// does not is reported as a Mesa coverage departure (a pixel centre within a hair of an edge).
#[test]
fn live_differential_random_state() {
    let count: u64 = std::env::var("SOFTGPU_DIFFERENTIAL_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(200);
    let renderer = Renderer::new(2).unwrap();
    let mut softgpu_wrong = Vec::new();
    let mut mesa_departures = Vec::new();
    let mut differing_cases = 0;
    for seed in 0..count {
        let case = random_case(seed);
        let (ours, mesa, c) = run_both(&case, &renderer);
        if c.within_tolerance {
            continue;
        }
        differing_cases += 1;
        if c.differing_pixels == 0 {
            println!(
                "{}: identical pixels, samples passed {:?} vs Mesa {:?}",
                case.name, c.samples_passed.0, c.samples_passed.1
            );
        }
        save_artifacts(&case, &ours, &mesa);
        let w = ours.width as usize;
        let (oc, mc) = (ours.color_rgba8.as_ref().unwrap(), mesa.color_rgba8.as_ref().unwrap());
        let (os, ms) = (ours.stencil.as_ref().unwrap(), mesa.stencil.as_ref().unwrap());
        for i in 0..(ours.width * ours.height) as usize {
            if oc[i * 4..i * 4 + 4] == mc[i * 4..i * 4 + 4] && os[i] == ms[i] {
                continue;
            }
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            let (color, stencil) = exact::pixel(&case, x, y);
            let ours_px = ([0, 1, 2, 3].map(|k| oc[i * 4 + k] as u64), os[i] as u64);
            let mesa_px = ([0, 1, 2, 3].map(|k| mc[i * 4 + k] as u64), ms[i] as u64);
            if ours_px != (color, stencil) {
                softgpu_wrong.push(format!(
                    "{} ({x},{y}): softgpu {ours_px:?}, exact {:?}, mesa {mesa_px:?}",
                    case.name,
                    (color, stencil)
                ));
            } else {
                mesa_departures.push(format!("{} ({x},{y})", case.name));
            }
        }
    }
    println!(
        "{count} random cases: {} identical, {differing_cases} differ; Mesa departs from the exact model at {} pixels: {:?}",
        count - differing_cases,
        mesa_departures.len(),
        mesa_departures
    );
    assert!(softgpu_wrong.is_empty(), "softgpu differs from the exact model:\n{}", softgpu_wrong.join("\n"));
    assert!(differing_cases * 10 <= count, "{differing_cases} of {count} random cases differ from Mesa");
}

/// With depth clamp the floor of `clipping/depth-clamp-near` crosses the eye plane; both sides
/// are held to the exact f64 depth of the floor plane (D4: window z is linear in window
/// coordinates; ARB_depth_clamp: z clamped to the depth range).
#[test]
fn depth_clamp_near_plane_against_exact_depth() {
    let case = all_cases().into_iter().find(|c| c.name == "clipping/depth-clamp-near").unwrap();
    let renderer = Renderer::new(2).unwrap();
    let (ours, mesa, _) = run_both(&case, &renderer);
    let (n, f) = (1.0f64, 10.0f64);
    let tan = (30f64).to_radians().tan();
    let mut ours_max = 0u64;
    let mut mesa_max = 0u64;
    let (w, h) = (ours.width as usize, ours.height as usize);
    for py in 0..h {
        for px in 0..w {
            let i = py * w + px;
            let (a, b) = (ours.depth.as_ref().unwrap()[i], mesa.depth.as_ref().unwrap()[i]);
            if a == 0xff_ffff && b == 0xff_ffff {
                continue; // background
            }
            let x = ((px as f64 + 0.5) / w as f64 * 2.0 - 1.0) * tan;
            let y = ((py as f64 + 0.5) / h as f64 * 2.0 - 1.0) * tan;
            if y >= -1e-9 {
                continue;
            }
            let t = -1.0 / y; // the floor y = −1 along the ray (x, y, −1)
            let z_eye = -t;
            let _ = x;
            let z_clip = -(f + n) / (f - n) * z_eye - 2.0 * f * n / (f - n);
            let z_window = (0.5 * z_clip / -z_eye + 0.5).clamp(0.0, 1.0);
            let exact = (z_window * 16_777_215.0).round() as i64;
            ours_max = ours_max.max((a as i64 - exact).unsigned_abs());
            mesa_max = mesa_max.max((b as i64 - exact).unsigned_abs());
        }
    }
    println!("depth error against exact f64: softgpu {ours_max} steps, llvmpipe {mesa_max} steps");
    assert!(ours_max <= 2, "softgpu's depth is {ours_max} steps from exact");
    assert!(mesa_max <= 8, "llvmpipe's depth is {mesa_max} steps from exact");
}

/// `mip/nearest-mag-nearest` samples a receding plane NEAREST without mipmaps, so a tiny error in
/// the perspective-correct (s, t) picks a neighbouring texel. Both sides are held to the texel the
/// exact f64 coordinates select (3.8.8 eq. 3.23, i = ⌊u⌋; 3.5.1 eq. 3.8 interpolation), skipping
/// pixels whose exact coordinate lies within 1/1000 texel of a texel edge.
#[test]
fn nearest_minification_against_exact_coordinates() {
    let case = softgpu_cases::texture_cases::texture_cases()
        .into_iter()
        .find(|c| c.name == "mip/nearest-mag-nearest")
        .unwrap();
    let renderer = Renderer::new(2).unwrap();
    let (ours, mesa, _) = run_both(&case, &renderer);
    let texels = &case.textures[0].images[0].texels;
    let tan = 30f64.to_radians().tan();
    let (mut checked, mut ours_wrong, mut mesa_wrong) = (0, 0, 0);
    for py in 0..64usize {
        for px in 0..64usize {
            let x = ((px as f64 + 0.5) / 32.0 - 1.0) * tan;
            let y = ((py as f64 + 0.5) / 32.0 - 1.0) * tan;
            if y >= 0.0 {
                continue;
            }
            // The plane y = −1 from z = −1.2 to −30, x in [−1, 1], (s, t) = 6 repeats across.
            let k = -1.0 / y;
            let (wx, wz) = (k * x, -k);
            if wx.abs() > 1.0 || !(-30.0..=-1.2).contains(&wz) {
                continue;
            }
            let s = (wx + 1.0) / 2.0 * 6.0;
            let t = (-wz - 1.2) / 28.8 * 6.0;
            let (u, v) = ((s - s.floor()) * 32.0, (t - t.floor()) * 32.0);
            let edge = |c: f64| (c - c.round()).abs() < 1e-3;
            if edge(u) || edge(v) {
                continue;
            }
            let texel = texels[v.floor() as usize * 32 + u.floor() as usize];
            let expected: Vec<u8> = texel.iter().map(|c| (c * 255.0).round() as u8).collect();
            let i = (py * 64 + px) * 4;
            checked += 1;
            ours_wrong += (ours.color_rgba8.as_ref().unwrap()[i..i + 3] != expected[..3]) as usize;
            mesa_wrong += (mesa.color_rgba8.as_ref().unwrap()[i..i + 3] != expected[..3]) as usize;
        }
    }
    println!("NEAREST minification: {checked} pixels checked; softgpu picks another texel at {ours_wrong}, llvmpipe at {mesa_wrong}");
    assert!(checked > 500);
    assert!(ours_wrong * 100 <= checked, "softgpu misses the exact texel at {ours_wrong} of {checked}");
}

/// Unorm8 LINEAR filtering in fixed point (`FilterPrecision::Unorm8`, the default) gives Mesa's
/// pixels exactly; the same views filtered in f32 do not (so the cases can tell the two apart).
#[test]
fn fixed_point_filtering_matches_mesa_bit_for_bit() {
    let renderer = Renderer::new(2).unwrap();
    use softgpu::FilterPrecision;
    for case in softgpu_cases::texture_cases::filter_precision_cases(FilterPrecision::Unorm8) {
        let (ours, mesa, c) = run_both(&case, &renderer);
        if !c.within_tolerance {
            save_artifacts(&case, &ours, &mesa);
        }
        assert!(
            c.within_tolerance,
            "{}: {} of {} pixels differ, max channel diff {}",
            case.name, c.differing_pixels, c.pixels, c.max_channel_diff
        );
    }
    let float_differs = softgpu_cases::texture_cases::filter_precision_cases(FilterPrecision::Float)
        .iter()
        .filter(|case| !run_both(case, &renderer).2.within_tolerance)
        .count();
    assert!(float_differs >= 3, "only {float_differs} of the f32-filtered views differ from Mesa");
}
