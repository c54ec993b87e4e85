//! The step-5 techniques of scene files, measured through the file path: shadow maps against
//! shadow volumes of the same light (the volumes are exact for hard shadows), the gated form never
//! adds light, the stencil form draws the gated picture, the light passes run each frame, and the
//! `[lights.shadow_volume]` methods agree where they should and differ where the lecture says.

use std::path::PathBuf;

use softgpu::{FrameStats, Renderer};
use softgpu_scene::scene_file::SceneDocument;

const W: u32 = 256;
const H: u32 = 144;

fn render_with_stats(text: &str, renderer: &Renderer, frame: u32) -> (Vec<u8>, FrameStats) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes/test.toml");
    let document = SceneDocument::parse(text, &path).unwrap_or_else(|e| panic!("{e}"));
    let scene = document.scene(Some((W, H)), frame).unwrap_or_else(|e| panic!("{e}"));
    let (target, stats) = scene.render(renderer).expect("renders");
    (target.read_rgba8_top_down().expect("colour buffer"), stats)
}

fn render(text: &str, renderer: &Renderer) -> Vec<u8> {
    render_with_stats(text, renderer, 0).0
}

/// Fraction of pixels whose largest channel difference exceeds 8/255.
fn differing(a: &[u8], b: &[u8]) -> f64 {
    let n = a.chunks(4).zip(b.chunks(4)).filter(|(p, q)| (0..3).any(|c| p[c].abs_diff(q[c]) > 8)).count();
    n as f64 / (a.len() / 4) as f64
}

/// A ground, a box and a ball under one light (`light`, a `[[lights]]` table body) with `shadow`.
fn yard(light: &str, shadow: &str) -> String {
    format!(
        "[output]\nstencil = 8\nbackground = [0.5, 0.6, 0.8, 1.0]\n\n\
         [camera]\nposition = [0.0, 3.0, 5.8]\ntarget = [0.0, 0.3, 0.0]\nfov_y = 42.0\n\n\
         [[lights]]\nname = \"key\"\n{light}{shadow}\n\
         [[objects]]\nmesh.plane = {{ size = [8.0, 8.0], segments = 8 }}\ncast_shadows = false\n\n\
         [[objects]]\nmesh.cube = {{ size = 0.9 }}\ntranslate = [-1.0, 0.45, 0.3]\nrotate = [0.0, 28.0, 0.0]\n\n\
         [[objects]]\nmesh.sphere = {{ radius = 0.5 }}\ntranslate = [0.8, 0.6, -0.5]\n"
    )
}

const SPOT: &str = "type = \"spot\"\nposition = [3.0, 4.2, 2.4]\ndirection = [-3.0, -3.9, -2.4]\nspot_cutoff = 60.0\n";
const POINT: &str = "type = \"point\"\nposition = [0.5, 2.5, 1.5]\n";

#[test]
fn shadow_maps_agree_with_shadow_volumes() {
    let renderer = Renderer::new(2).unwrap();
    let volume = render(&yard(SPOT, "shadow = \"volume\"\n"), &renderer);
    let none = render(&yard(SPOT, ""), &renderer);
    let shadowed = differing(&volume, &none);
    println!("pixels the spot light's volumes shadow: {:.2} %", 100.0 * shadowed);
    assert!(shadowed > 0.01, "the volumes shadow {shadowed}");
    for (size, filter) in [(256, "nearest"), (1024, "nearest"), (2048, "nearest"), (1024, "hardware_2x2")] {
        let map = render(
            &yard(SPOT, &format!("shadow = \"map\"\n\n[lights.shadow_map]\nsize = {size}\nfilter = \"{filter}\"\n")),
            &renderer,
        );
        let d = differing(&map, &volume);
        println!("spot map {size}² {filter:<13} differs from the volumes in {:.3} % of pixels", 100.0 * d);
        assert!(d < 0.01, "{size} {filter}: {d}");
    }
    let volume = render(&yard(POINT, "shadow = \"volume\"\n"), &renderer);
    let cube = render(
        &yard(POINT, "shadow = \"map\"\n\n[lights.shadow_map]\nsize = 512\nbias = { constant = 0.0002 }\n"),
        &renderer,
    );
    let d = differing(&cube, &volume);
    println!("point cube map 512² differs from the volumes in {:.3} % of pixels", 100.0 * d);
    assert!(d < 0.01, "cube: {d}");
}

#[test]
fn gated_form_only_removes_light_and_stencil_form_matches_it() {
    let renderer = Renderer::new(2).unwrap();
    let none = render(&yard(SPOT, ""), &renderer);
    let gated = render(&yard(SPOT, "shadow = \"map\"\n"), &renderer);
    let brighter =
        none.chunks(4).zip(gated.chunks(4)).filter(|(n, g)| (0..3).any(|c| g[c] > n[c].saturating_add(1))).count();
    assert_eq!(brighter, 0, "the gated form added light to {brighter} pixels");
    let stencil = render(&yard(SPOT, "shadow = \"map\"\n\n[lights.shadow_map]\nform = \"stencil\"\n"), &renderer);
    let d = differing(&stencil, &gated);
    println!("stencil form differs from the gated form in {:.3} % of pixels", 100.0 * d);
    assert!(d < 0.002, "{d}");
    let williams = render(&yard(SPOT, "shadow = \"map\"\n\n[lights.shadow_map]\nform = \"williams\"\n"), &renderer);
    // Williams' shadows are black (the ambient light goes too); the gated shadows keep it.
    let black = |img: &[u8]| img.chunks(4).filter(|p| p[..3] == [0, 0, 0]).count();
    println!("black pixels: williams {}, gated {}", black(&williams), black(&gated));
    assert!(black(&williams) > 500 && black(&gated) == 0);
}

#[test]
fn light_passes_render_each_frame() {
    let renderer = Renderer::new(2).unwrap();
    let mut spot = yard(SPOT, "shadow = \"map\"\n");
    spot = spot.replace("rotate = [0.0, 28.0, 0.0]", "rotate = [0.0, 28.0, 0.0]\nspin = [0.0, 20.0, 0.0]");
    let (frame0, stats) = render_with_stats(&spot, &renderer, 0);
    let (frame1, _) = render_with_stats(&spot, &renderer, 1);
    let pass =
        stats.passes.iter().find(|p| p.name == "shadow map: key").expect("the light pass is in the frame's statistics");
    assert!(pass.fragments_passed > 1_000, "{}", pass.fragments_passed);
    assert!(differing(&frame0, &frame1) > 0.001, "the spinning box's shadow moves");
    let (_, stats) = render_with_stats(&yard(POINT, "shadow = \"map\"\n"), &renderer, 0);
    let faces = stats.passes.iter().filter(|p| p.name.starts_with("shadow map: key face")).count();
    assert_eq!(faces, 6);
    let (_, stats) =
        render_with_stats(&yard(SPOT, "shadow = \"map\"\n\n[lights.shadow_map]\nfilter = { pcf = 3 }\n"), &renderer, 0);
    assert!(stats.passes.iter().any(|p| p.name == "shadow map: key"));
}

#[test]
fn volume_method_table_selects_the_stencil_algorithm() {
    let renderer = Renderer::new(2).unwrap();
    let method =
        |m: &str| render(&yard(POINT, &format!("shadow = \"volume\"\n\n[lights.shadow_volume]\n{m}\n")), &renderer);
    let default = render(&yard(POINT, "shadow = \"volume\"\n"), &renderer);
    // The camera is outside every volume: z-pass and z-fail, one pass or two, wrap or saturate in
    // two passes (increments first) agree.
    for m in [
        "test = \"zpass\"",
        "sides = \"two_passes\"",
        "count = \"saturate\"\nsides = \"two_passes\"",
        "test = \"zpass\"\nsides = \"two_passes\"\ndepth_clamp = false",
    ] {
        let d = differing(&method(m), &default);
        println!("{:<50} differs from z-fail/wrap/two-sided in {:.3} % of pixels", m.replace('\n', ", "), 100.0 * d);
        assert!(d < 0.0005, "{m}: {d}");
    }
    // Saturating counts in one two-sided pass: a decrement that reaches a pixel before its
    // increment clamps at 0 and is lost (faces are drawn in mesh order).
    let saturate = differing(&method("count = \"saturate\""), &default);
    println!(
        "saturate, two-sided, differs in {:.3} % of pixels (decrements clamped before their increments)",
        100.0 * saturate
    );
    assert!(saturate > 0.01, "{saturate}");
    // Parity: where the box's and the ball's shadows overlap the two inversions cancel.
    let example = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes/shadow-volume-parity.toml"),
    )
    .unwrap();
    let wrap = example.replace("count = \"parity\"", "count = \"wrap\"");
    let parity = differing(&render(&example, &renderer), &render(&wrap, &renderer));
    println!("parity differs in {:.3} % of pixels (overlapping shadows lit again)", 100.0 * parity);
    assert!(parity > 0.001, "{parity}");
}

/// A wall and a ball lit dimly, and a projector at `intensity` aimed at the wall past the ball.
fn projector_room(intensity: f32, shadow: bool) -> String {
    format!(
        "[camera]\nposition = [3.0, 2.2, 4.5]\ntarget = [-0.5, 1.0, -1.0]\nfov_y = 50.0\n\n\
         [[lights]]\ntype = \"point\"\nposition = [0.0, 3.5, 2.0]\ncolor = [0.3, 0.3, 0.3]\n\n\
         [textures.slide]\nchecker = {{ size = 64, squares = 4 }}\n\n\
         [[projectors]]\nposition = [1.5, 1.6, 1.0]\ntarget = [-2.0, 1.2, -2.0]\nfov = 35.0\ntexture = \"slide\"\n\
         intensity = {intensity:.1}\nshadow = {shadow}\n\n\
         [[objects]]\nmesh.plane = {{ size = [8.0, 8.0], segments = 8 }}\n\n\
         [[objects]]\nmesh.plane = {{ size = [8.0, 4.0], segments = 8 }}\ntranslate = [-1.5, 2.0, -3.0]\nrotate = [90.0, 45.0, 0.0]\n\n\
         [[objects]]\nmesh.sphere = {{ radius = 0.45 }}\ntranslate = [-0.6, 1.1, -1.0]\n"
    )
}

#[test]
fn projector_adds_light_only_and_its_shadow_removes_some() {
    let renderer = Renderer::new(2).unwrap();
    let dark = render(&projector_room(0.0, false), &renderer);
    let lit = render(&projector_room(1.0, false), &renderer);
    let shadowed = render(&projector_room(1.0, true), &renderer);
    let darker =
        dark.chunks(4).zip(lit.chunks(4)).filter(|(d, l)| (0..3).any(|c| l[c].saturating_add(1) < d[c])).count();
    assert_eq!(darker, 0, "the projector pass only adds light");
    let slide = differing(&lit, &dark);
    let shadow = differing(&lit, &shadowed);
    println!("projector lights {:.2} % of pixels; its shadow map darkens {:.2} %", 100.0 * slide, 100.0 * shadow);
    assert!(slide > 0.05 && shadow > 0.005 && shadow < slide, "{slide} {shadow}");
}
