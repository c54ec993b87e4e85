//! The sv-* built-ins: shadow masks against the ray-cast reference, z-pass failing with the camera inside a volume, two-sided against two-pass stencil, parity and saturating counts, and the fill cost of the volume passes.

#[path = "common/raycast.rs"]
mod raycast;

use raycast::{compare, reference_mask, Agreement, RefCamera, Visibility};
use softgpu::{
    ClearCommand, Command, CompareFunction, DepthState, Draw, FixedFunction, FragmentStage, Framebuffer,
    FramebufferDescriptor, PassStats, Rect, RenderState, Renderer, Topology, VertexAttributes,
};
use softgpu_scene::builtin::builtin;
use softgpu_scene::builtins::shadow_volumes::{rig, rig_scene, Shading, ShadowRig, INFOS};
use softgpu_scene::shadow_volume::{StencilCounting, StencilSides, VolumeMethod};

const W: u32 = 320;
const H: u32 = 180;

/// The pipeline's mask for light `light` of `rig` (rows top-down) and the number of pixels that
/// are neither black, white nor the mask background.
fn pipeline_mask(rig: &ShadowRig, light: usize, renderer: &Renderer) -> (Vec<Visibility>, usize) {
    let scene = rig_scene(rig, "mask", "", W, H, Shading::Mask { light }).unwrap();
    let (target, _) = scene.render(renderer).unwrap();
    let mut other = 0;
    let mask = target
        .read_rgba8_top_down()
        .unwrap()
        .chunks(4)
        .map(|p| match [p[0], p[1], p[2]] {
            [255, 255, 255] => Visibility::Lit,
            [0, 0, 0] => Visibility::Shadowed,
            [0, 0, 255] => Visibility::Background,
            _ => {
                other += 1;
                Visibility::Background
            }
        })
        .collect();
    (mask, other)
}

fn reference(rig: &ShadowRig, light: usize) -> Vec<Visibility> {
    let clip_from_world = rig.camera.clip_from_world(W as f32 / H as f32).as_dmat4().to_cols_array_2d();
    let camera = RefCamera { clip_from_world, viewport: [0, 0, W as i64, H as i64], width: W, height: H };
    reference_mask(&rig.world_triangles(), &camera, rig.lights[light].position.map(f64::from))
}

fn agreement(rig: &ShadowRig, light: usize, renderer: &Renderer) -> Agreement {
    let (mask, other) = pipeline_mask(rig, light, renderer);
    assert_eq!(other, 0, "mask pixels neither black, white nor background");
    compare(&mask, &reference(rig, light), W as usize, H as usize)
}

fn method_name(m: &VolumeMethod) -> String {
    format!("{:?} {:?} {:?}{}", m.test, m.counting, m.sides, if m.depth_clamp { " clamp" } else { "" })
}

fn row(label: &str, a: &Agreement) {
    eprintln!(
        "{label:<44} {:>6} {:>7} {:>8} {:>6} {:>9} {:>9} {:>9.4}% {:>8.4}%",
        a.pixels,
        a.surface,
        a.shadowed,
        a.edge,
        a.interior_disagree,
        a.edge_disagree,
        100.0 * a.interior_fraction(),
        100.0 * a.total_fraction()
    );
}

fn header() {
    eprintln!(
        "{:<44} {:>6} {:>7} {:>8} {:>6} {:>9} {:>9} {:>10} {:>9}",
        "scene / light / method", "pixels", "surface", "shadowed", "edge", "wrong-in", "wrong-edge", "in %", "all %"
    );
}

/// The rig of `name` drawn whole with its main method (the right half's, for split scenes).
fn whole(name: &str) -> ShadowRig {
    let mut r = rig(name).unwrap();
    r.left_method = None;
    r
}

#[test]
fn shadow_masks_agree_with_the_ray_cast_reference() {
    let renderer = Renderer::new(2).unwrap();
    header();
    for info in INFOS {
        let rig = whole(info.name);
        for light in 0..rig.lights.len() {
            let a = agreement(&rig, light, &renderer);
            row(&format!("{} / {light} / {}", info.name, method_name(&rig.method)), &a);
            assert!(a.shadowed > 1000, "{}: the scene should show shadow ({} px)", info.name, a.shadowed);
            // Away from silhouette and shadow edges the volumes are exact. On edges the
            // pipeline's 1/256-pixel snapping and f32 setup may decide a pixel centre the f64
            // ray grazes the other way (none does today).
            assert_eq!(a.interior_disagree, 0, "{}: {a:?}", info.name);
            assert!(a.edge_disagree <= a.pixels / 1000, "{}: {a:?}", info.name);
        }
    }
}

#[test]
fn camera_inside_a_volume_breaks_zpass_not_zfail() {
    let renderer = Renderer::new(2).unwrap();
    let split = rig("sv-camera-inside").unwrap();
    let zpass = split.left_method.expect("the left half is z-pass");
    header();
    let mut results = Vec::new();
    for method in [zpass, split.method] {
        let rig = ShadowRig { method, left_method: None, ..split.clone() };
        let a = agreement(&rig, 0, &renderer);
        row(&format!("sv-camera-inside / 0 / {}", method_name(&method)), &a);
        results.push(a);
    }
    let (zpass, zfail) = (results[0], results[1]);
    // Z-pass inverts the shadow of the volume around the eye: most surface pixels are wrong.
    assert!(zpass.interior_disagree as f64 > 0.5 * zpass.surface as f64, "{zpass:?}");
    assert!(zfail.interior_disagree == 0 && zfail.edge_disagree <= zfail.pixels / 1000, "{zfail:?}");
}

fn render_rgba(rig: &ShadowRig, renderer: &Renderer) -> Vec<u8> {
    let scene = rig_scene(rig, "image", "", W, H, Shading::Lit).unwrap();
    scene.render(renderer).unwrap().0.read_rgba8_top_down().unwrap()
}

#[test]
fn two_sided_stencil_and_two_passes_give_bit_identical_images() {
    let renderer = Renderer::new(2).unwrap();
    let one = builtin("sv-two-sided", None).unwrap().render(&renderer).unwrap().0.read_rgba8_top_down().unwrap();
    let two = builtin("sv-two-pass", None).unwrap().render(&renderer).unwrap().0.read_rgba8_top_down().unwrap();
    assert!(one == two, "sv-two-sided and sv-two-pass differ in {} pixels", differing(&one, &two));
    // The same for every rig and counting that does not depend on the order (wrap, parity).
    for name in ["sv-parity", "sv-zpass", "sv-zfail", "sv-multi-light", "sv-camera-inside"] {
        let two_sided = whole(name);
        let two_passes = ShadowRig {
            method: VolumeMethod { sides: StencilSides::TwoPasses, ..two_sided.method },
            ..two_sided.clone()
        };
        let (a, b) = (render_rgba(&two_sided, &renderer), render_rgba(&two_passes, &renderer));
        assert!(a == b, "{name}: one and two passes differ in {} pixels", differing(&a, &b));
    }
    // The comparison can fail: saturating counts in one two-sided pass depend on the order.
    let wrap = whole("sv-saturate");
    let saturate =
        ShadowRig { method: VolumeMethod { counting: StencilCounting::Saturate, ..wrap.method }, ..wrap.clone() };
    assert!(render_rgba(&wrap, &renderer) != render_rgba(&saturate, &renderer));
}

fn differing(a: &[u8], b: &[u8]) -> usize {
    a.chunks(4).zip(b.chunks(4)).filter(|(x, y)| x != y).count()
}

#[test]
fn parity_and_saturating_counts_fail_where_the_lecture_says() {
    let renderer = Renderer::new(2).unwrap();
    header();
    let base = whole("sv-saturate"); // the overlapping cube and sphere, z-fail wrapping
    let variant = |counting, sides, bits| ShadowRig {
        method: VolumeMethod { counting, sides, ..base.method },
        stencil_bits: bits,
        ..base.clone()
    };
    let cases = [
        ("wrap, two-sided, 8 bits", variant(StencilCounting::Wrap, StencilSides::TwoSided, 8)),
        ("saturate, two-sided, 8 bits", variant(StencilCounting::Saturate, StencilSides::TwoSided, 8)),
        ("saturate, two passes, 8 bits", variant(StencilCounting::Saturate, StencilSides::TwoPasses, 8)),
        ("parity, two-sided, 8 bits", variant(StencilCounting::Parity, StencilSides::TwoSided, 8)),
        ("wrap, two-sided, 1 bit", variant(StencilCounting::Wrap, StencilSides::TwoSided, 1)),
        ("saturate, two passes, 1 bit", variant(StencilCounting::Saturate, StencilSides::TwoPasses, 1)),
    ];
    let results: Vec<Agreement> = cases
        .iter()
        .map(|(label, rig)| {
            let a = agreement(rig, 0, &renderer);
            row(&format!("sv-saturate / 0 / {label}"), &a);
            a
        })
        .collect();
    let exact = |a: &Agreement| a.interior_disagree == 0;
    assert!(exact(&results[0]) && exact(&results[2]), "wrapping and two-pass saturating are right: {results:?}");
    // One two-sided pass with saturating ops clamps decrements that come before their increments.
    assert!(results[1].interior_disagree > 200, "{:?}", results[1]);
    // Parity and a 1-bit stencil cancel where two volumes overlap (count 2); saturating at 1
    // loses the second increment.
    for a in &results[3..] {
        assert!(a.interior_disagree > 200, "{a:?}");
    }
}

/// Sums the passes whose names start with `prefix`.
fn sum(passes: &[PassStats], prefix: &str) -> PassStats {
    let mut total = PassStats::named(prefix);
    for p in passes.iter().filter(|p| p.name.starts_with(prefix)) {
        total.accumulate(p);
    }
    total
}

#[test]
fn fill_cost_of_the_volume_passes_against_the_lit_passes() {
    let renderer = Renderer::new(2).unwrap();
    eprintln!(
        "{:<18} {:>10} {:>12} {:>12} {:>12} {:>12} {:>8}",
        "scene", "ambient fr", "volume prims", "volume fr", "stencil wr", "lit fr", "vol/lit"
    );
    for info in INFOS {
        let (_, stats) = builtin(info.name, None).unwrap().render(&renderer).unwrap();
        let (ambient, volume, lit) =
            (sum(&stats.passes, "ambient"), sum(&stats.passes, "shadow volumes"), sum(&stats.passes, "light:"));
        let ratio = volume.fragments_rasterized as f64 / lit.fragments_rasterized as f64;
        eprintln!(
            "{:<18} {:>10} {:>12} {:>12} {:>12} {:>12} {:>8.2}",
            info.name,
            ambient.fragments_rasterized,
            volume.primitives_submitted,
            volume.fragments_rasterized,
            volume.stencil_writes,
            lit.fragments_rasterized,
            ratio
        );
        // The volume passes only count: stencil writes, never colour or depth.
        assert!(volume.fragments_rasterized > 0 && volume.stencil_writes > 0, "{}: {volume:?}", info.name);
        assert_eq!(volume.blended_writes, 0, "{}", info.name);
        // The lit passes redraw what the ambient pass drew, once per light (halves add up).
        let redraws = rig(info.name).unwrap().lights.len() as u64;
        assert_eq!(lit.fragments_rasterized, redraws * ambient.fragments_rasterized, "{}", info.name);
    }
}

/// GL 2.1's invariance rule 2 (appendix A: "Scissor parameters (other than enable)" are state
/// whose changes have no side effects): the same triangle under two scissor boxes gets the same
/// depth in the pixels both keep, so a depth-`EQUAL` pass under another box hits every pixel.
/// (softgpu once referenced the planes to the scissored bounds; 317 of 2687 pixels differed.)
#[test]
fn scissor_box_does_not_change_depth() {
    let positions = vec![[-0.9, -0.8, -0.3, 1.0], [0.95, -0.7, 0.6, 1.0], [-0.2, 0.9, 0.05, 1.0]];
    let attributes = VertexAttributes::from_positions(positions);
    let program = FixedFunction::new(glam::Mat4::IDENTITY, glam::Mat4::IDENTITY);
    let depth_of = |scissor: Option<Rect>| {
        let state = RenderState {
            scissor,
            depth: DepthState { test_enabled: true, compare: CompareFunction::Always, write_enabled: true },
            ..Default::default()
        };
        let commands = [
            Command::Clear(ClearCommand { depth: Some(1.0), ..Default::default() }),
            Command::Draw(Draw {
                state,
                vertex_program: &program,
                fragment: FragmentStage::Color,
                attributes: &attributes,
                topology: Topology::TriangleList,
                indices: None,
            }),
        ];
        let mut target = Framebuffer::new(FramebufferDescriptor::rgba8_d24_s8(W, H)).unwrap();
        Renderer::new(1).unwrap().render(&mut target, &commands).unwrap();
        target.read_depth_raw_bottom_up().unwrap()
    };
    let (left, narrow) = (Rect { x: 0, y: 0, width: W / 2, height: H }, Rect { x: 40, y: 30, width: 60, height: 50 });
    let (a, b) = (depth_of(Some(left)), depth_of(Some(narrow)));
    let inside = |x: u32, y: u32| (40..100).contains(&x) && (30..80).contains(&y);
    let (mut covered, mut differ) = (0, 0);
    for y in 0..H {
        for x in 0..W {
            let i = (y * W + x) as usize;
            if inside(x, y) && b[i] != 0x00ff_ffff {
                covered += 1;
                differ += (a[i] != b[i]) as usize;
            }
        }
    }
    eprintln!("one triangle under two scissor boxes: {differ} of {covered} pixels differ in depth");
    assert!(covered > 2000);
    assert_eq!(differ, 0, "the scissor box changed the depth of {differ} kept pixels");
}

#[test]
fn the_reference_bvh_finds_the_same_hits_as_a_linear_scan() {
    let triangles = whole("sv-two-sided").world_triangles();
    let bvh = raycast::Bvh::new(&triangles);
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut hits = 0;
    for _ in 0..3000 {
        let origin = [6.0 * next() - 3.0, 4.0 * next(), 6.0 * next() - 3.0];
        let dir = [next() - 0.5, next() - 0.5, next() - 0.5];
        let fast = bvh.first_hit(origin, dir, 0.0, f64::INFINITY);
        let slow = raycast::first_hit_linear(&triangles, origin, dir, 0.0, f64::INFINITY);
        assert_eq!(fast, slow, "ray {origin:?} {dir:?}");
        assert_eq!(bvh.occluded(origin, dir, 0.0, f64::INFINITY), slow.is_some());
        hits += slow.is_some() as usize;
    }
    assert!(hits > 500, "{hits} of 3000 rays hit");
}
