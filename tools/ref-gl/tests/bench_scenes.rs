//! Benchmark scenes S3 and S4 (../shared/bench/SCENES.md) rendered by softgpu (`bench-s3`, `bench-s4`) and by Mesa llvmpipe, checked by SCENES.md's acceptance rule (images and counters).
//!
//! Writes `target/bench_scenes/NAME.{softgpu,mesa,diff}.png` for looking at.

use std::path::PathBuf;

use ref_gl::bench_scenes::BenchScene;
use softgpu::{PassStats, Renderer};
use softgpu_scene::builtins::bench::{CLEAR_COLOR, TORUS_COVERED_PIXELS};
use softgpu_scene::image::write_png_rgba8;

const WIDTH: u32 = 1280;
const HEIGHT: u32 = 720;

/// Per-pixel comparison of two RGBA8 images: fractions of pixels whose largest channel
/// difference exceeds 8/255 and 2/255, and the diff image.
fn compare(a: &[u8], b: &[u8]) -> (f64, f64, Vec<u8>) {
    let pixels = (a.len() / 4) as f64;
    let (mut over8, mut over2) = (0u64, 0u64);
    let mut diff = Vec::with_capacity(a.len());
    for (pa, pb) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        let d = pa.iter().zip(pb).map(|(x, y)| x.abs_diff(*y)).max().unwrap_or(0);
        over8 += u64::from(d > 8);
        over2 += u64::from(d > 2);
        // Grey: the softgpu image dimmed; yellow: > 2/255; red: > 8/255.
        diff.extend_from_slice(&match d {
            0..=2 => [pa[0] / 4, pa[1] / 4, pa[2] / 4, 255],
            3..=8 => [255, 220, 0, 255],
            _ => [255, 0, 0, 255],
        });
    }
    (over8 as f64 / pixels, over2 as f64 / pixels, diff)
}

/// Pixels that are not the (quantized) clear colour.
fn covered(rgba: &[u8]) -> u64 {
    let clear = CLEAR_COLOR.map(|c| (c * 255.0).round() as u8);
    rgba.chunks_exact(4).filter(|p| *p != clear).count() as u64
}

struct Rendered {
    softgpu: Vec<u8>,
    mesa: Vec<u8>,
    frame: PassStats,
}

fn render_both(name: &str, scene: BenchScene) -> Rendered {
    let built = softgpu_scene::builtin::builtin(name, None).expect("registered built-in");
    assert_eq!((built.framebuffer.width, built.framebuffer.height), (WIDTH, HEIGHT), "{name}: default size");
    let renderer = Renderer::new(2).expect("renderer");
    let (target, stats) = built.render(&renderer).expect("softgpu renders");
    let softgpu = target.read_rgba8_top_down().expect("colour buffer");
    let mesa = ref_gl::with_reference(|gl| gl.render_bench(scene, WIDTH, HEIGHT))
        .expect("OSMesa opens")
        .unwrap_or_else(|e| panic!("{name} through Mesa: {e}"));
    assert_eq!((mesa.width, mesa.height), (WIDTH, HEIGHT));
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/bench_scenes");
    std::fs::create_dir_all(&out).expect("output folder");
    let (_, _, diff) = compare(&softgpu, &mesa.rgba);
    for (suffix, image) in [("softgpu", &softgpu), ("mesa", &mesa.rgba), ("diff", &diff)] {
        write_png_rgba8(&out.join(format!("{name}.{suffix}.png")), WIDTH, HEIGHT, image).expect("PNG written");
    }
    let mut frame = PassStats::named("frame");
    for pass in &stats.passes {
        frame.accumulate(pass);
    }
    Rendered { softgpu, mesa: mesa.rgba, frame }
}

/// SCENES.md's image rule: at most 1 % of pixels differ by more than 8/255, at most 5 % by more than 2/255.
const RULE: (f64, f64) = (0.01, 0.05);

/// The image and coverage part of the acceptance rule, with the image limits `(over 8/255, over
/// 2/255)`; returns the two diff fractions.
fn check_images(name: &str, r: &Rendered, limits: (f64, f64)) -> (f64, f64) {
    let (over8, over2, _) = compare(&r.softgpu, &r.mesa);
    let (soft_cov, mesa_cov) = (covered(&r.softgpu), covered(&r.mesa));
    println!(
        "{name}: {:.4} % of pixels differ by > 8/255, {:.4} % by > 2/255; covered: softgpu {soft_cov}, Mesa {mesa_cov}, \
         SCENES.md {TORUS_COVERED_PIXELS}",
        over8 * 100.0,
        over2 * 100.0
    );
    let within = |n: u64| (n as f64 - TORUS_COVERED_PIXELS as f64).abs() <= 0.005 * TORUS_COVERED_PIXELS as f64;
    assert!(within(soft_cov), "{name}: softgpu covers {soft_cov} pixels, SCENES.md {TORUS_COVERED_PIXELS}");
    assert!(within(mesa_cov), "{name}: Mesa covers {mesa_cov} pixels, SCENES.md {TORUS_COVERED_PIXELS}");
    assert!(
        within(r.frame.fragments_shaded),
        "{name}: {} fragments shaded, SCENES.md {TORUS_COVERED_PIXELS}",
        r.frame.fragments_shaded
    );
    assert!(
        over8 <= limits.0,
        "{name}: {:.4} % of pixels differ by more than 8/255 (at most {} %)",
        over8 * 100.0,
        limits.0 * 100.0
    );
    assert!(
        over2 <= limits.1,
        "{name}: {:.4} % of pixels differ by more than 2/255 (at most {} %)",
        over2 * 100.0,
        limits.1 * 100.0
    );
    (over8, over2)
}

/// Texels per lookup: 4 for a bilinear lookup (also a magnified trilinear one: λ ≤ 0 reads one
/// level bilinearly), 8 for a minified trilinear one.
const BILINEAR: u64 = 4;
const TRILINEAR: u64 = 8;

#[test]
fn bench_s3_matches_mesa_by_the_acceptance_rule() {
    let r = render_both("bench-s3", BenchScene::S3);
    check_images("bench-s3", &r, RULE);
    let f = r.frame.fragments_shaded;
    let fetches = &r.frame.texel_fetches;
    println!("bench-s3: {f} fragments shaded, texel fetches per unit {fetches:?}");
    assert_eq!(fetches.len(), 3, "three texture units");
    // Unit 0, the normalization cube (GL_LINEAR, no mips): exactly one bilinear lookup each.
    assert_eq!(fetches[0], BILINEAR * f, "unit 0: one bilinear lookup per fragment");
    // Units 1 and 2 (trilinear): one lookup each, of 8 texels where minified and 4 where magnified.
    for (unit, &n) in fetches.iter().enumerate().skip(1) {
        assert!((BILINEAR * f..=TRILINEAR * f).contains(&n), "unit {unit}: {n} texels is not one lookup per fragment");
    }
    // Units 1 and 2 read the same coordinates from textures of the same size: the same lookups.
    assert_eq!(fetches[1], fetches[2], "units 1 and 2 make the same lookups");
    let minified = (fetches[1] - BILINEAR * f) as f64 / ((TRILINEAR - BILINEAR) * f) as f64;
    let per_fragment = fetches.iter().sum::<u64>() as f64 / f as f64;
    println!(
        "bench-s3: {per_fragment:.3} texels per fragment (3 lookups: 4 + 4..8 + 4..8); {:.1} % of the \
         trilinear lookups minified",
        minified * 100.0
    );
    assert_eq!(r.frame.dependent_fetches, 0);
}

#[test]
fn bench_s4_matches_mesa_by_the_acceptance_rule() {
    let r = render_both("bench-s4", BenchScene::S4);
    // The dependent cube lookup's λ is taken per pixel, each on its own face, as llvmpipe does
    // for cube maps (it varies within 38 % of the covered quads there). With one λ per quad from
    // the first pixel, as for 2D textures, this scene differed in 4.03 % / 9.96 % of pixels.
    check_images("bench-s4", &r, RULE);
    let f = r.frame.fragments_shaded;
    let total: u64 = r.frame.texel_fetches.iter().sum();
    let dependent = r.frame.dependent_fetches;
    println!("bench-s4: {f} fragments shaded, {total} texels fetched, {dependent} of them dependent (cube)");
    // Two lookups per fragment: the normal map, then the dependent cube lookup, each trilinear
    // (8 texels, 4 where magnified).
    let normal = total - dependent;
    assert!((BILINEAR * f..=TRILINEAR * f).contains(&normal), "normal map: {normal} texels is not one lookup each");
    assert!((BILINEAR * f..=TRILINEAR * f).contains(&dependent), "cube: {dependent} texels is not one lookup each");
    let per_fragment = total as f64 / f as f64;
    println!("bench-s4: {per_fragment:.3} texels per fragment (2 lookups of 4..8 texels)");
}
