//! The "Shading space" slide, measured: the same normal-mapped scene lit in eye, tangent and world
//! space agrees within a stated tolerance, each choice's transform counts, and per-vertex against
//! per-fragment shading of the same spheres.

use softgpu::Renderer;
use softgpu_scene::builtins::shading_space::{frequency_scene, space_scene, BACKGROUND};
use softgpu_scene::Scene;
use softgpu_techniques::shading_frequency::ShadingFrequency;
use softgpu_techniques::shading_space::{ShadingSpace, Space};

const W: u32 = 320;
const H: u32 = 180;

fn render(scene: &Scene, renderer: &Renderer) -> Vec<u8> {
    let (target, _) = scene.render(renderer).expect("renders");
    target.read_rgba8_top_down().expect("colour buffer")
}

fn background() -> [u8; 3] {
    [0, 1, 2].map(|c| (BACKGROUND[c] * 255.0).round() as u8)
}

/// Per-channel differences (8-bit units) over the pixels either image covers.
struct Difference {
    max: [u8; 3],
    mean: [f64; 3],
    /// Pixels with any channel more than 8/255 apart.
    over_8: usize,
    covered: usize,
}

fn difference(a: &[u8], b: &[u8]) -> Difference {
    let bg = background();
    let (mut max, mut sum, mut over_8, mut covered) = ([0u8; 3], [0u64; 3], 0, 0);
    for (pa, pb) in a.chunks(4).zip(b.chunks(4)) {
        if pa[..3] == bg && pb[..3] == bg {
            continue;
        }
        covered += 1;
        let mut big = false;
        for c in 0..3 {
            let d = pa[c].abs_diff(pb[c]);
            max[c] = max[c].max(d);
            sum[c] += d as u64;
            big |= d > 8;
        }
        over_8 += big as usize;
    }
    let mean = sum.map(|s| s as f64 / covered.max(1) as f64);
    Difference { max, mean, over_8, covered }
}

fn print_difference(label: &str, d: &Difference) {
    println!(
        "  {label:22} max R {:3} G {:3} B {:3}  mean R {:.3} G {:.3} B {:.3}  >8/255: {} of {} px",
        d.max[0], d.max[1], d.max[2], d.mean[0], d.mean[1], d.mean[2], d.over_8, d.covered
    );
}

#[test]
fn eye_tangent_and_world_space_images_agree() {
    let renderer = Renderer::new(2).unwrap();
    let images: Vec<Vec<u8>> =
        ShadingSpace::ALL.iter().map(|&s| render(&space_scene(s, W, H).unwrap(), &renderer)).collect();
    let (eye, tangent, world) = (&images[0], &images[1], &images[2]);
    println!("shading-space agreement, {W}×{H}, per channel in 1/255 over the objects' pixels:");
    let eye_world = difference(eye, world);
    let eye_tangent = difference(eye, tangent);
    let world_tangent = difference(world, tangent);
    print_difference("eye vs world", &eye_world);
    print_difference("eye vs tangent", &eye_tangent);
    print_difference("world vs tangent", &world_tangent);
    assert!(eye_world.covered > 12_000, "the objects cover the view ({} px)", eye_world.covered);
    // Eye and world space differ by a rigid motion of every vector: f32 rounding only (a step of
    // 1 where a value sits on a rounding boundary; measured: 0 everywhere).
    assert!(eye_world.max.iter().all(|&m| m <= 1), "eye vs world max {:?}", eye_world.max);
    assert!(eye_world.mean.iter().all(|&m| m < 0.02), "eye vs world mean {:?}", eye_world.mean);
    // Tangent space interpolates L and E projected onto each vertex's frame; where the frame
    // turns between vertices (the torus' inner ring, the sphere's poles) that differs from
    // projecting the interpolated L per fragment (measured: max 4, mean 0.2-0.3). Stated
    // tolerance: max ≤ 8/255 and mean ≤ 0.6/255 per channel.
    for d in [&eye_tangent, &world_tangent] {
        assert!(d.mean.iter().all(|&m| m <= 0.6), "tangent mean {:?}", d.mean);
        assert!(d.max.iter().all(|&m| m <= 8), "tangent max {:?}", d.max);
    }
    // The spaces do differ in the tangent case (the comparison can fail): not bit-identical.
    assert!(eye_tangent.mean.iter().any(|&m| m > 0.0));
}

#[test]
fn transform_counts_per_space() {
    println!("transforms per choice (besides P object→clip):");
    println!("  {:8} {:>9} {:>10} {:>8} {:>12}", "space", "per frame", "per vertex", "varyings", "per fragment");
    for space in ShadingSpace::ALL {
        let c = space.costs();
        println!(
            "  {:8} {:>9} {:>10} {:>8} {:>12}",
            space.name(),
            c.per_frame.len(),
            c.per_vertex.len(),
            c.varyings,
            c.per_fragment.len()
        );
        let list = |v: &[softgpu_techniques::shading_space::Transform]| {
            v.iter().map(|t| format!("{} {:?}→{:?}", t.vector, t.from, t.to)).collect::<Vec<_>>().join(", ")
        };
        println!("      per frame: [{}]", list(&c.per_frame));
        println!("      per vertex: [{}]", list(&c.per_vertex));
        println!("      interpolated: {:?}", c.interpolated);
        println!("      per fragment: [{}]", list(&c.per_fragment));
    }
    let eye = ShadingSpace::Eye.costs();
    let tangent = ShadingSpace::Tangent.costs();
    let world = ShadingSpace::World.costs();
    // Tangent space moves nothing per fragment and interpolates least; eye and world move the
    // normal once per fragment; the normal-map normal always starts in tangent space.
    assert!(tangent.per_fragment.is_empty());
    assert_eq!((eye.per_fragment.len(), world.per_fragment.len()), (1, 1));
    assert!(eye.per_fragment.iter().chain(&world.per_fragment).all(|t| t.from == Space::Tangent));
    assert!(tangent.varyings < eye.varyings && eye.varyings == world.varyings);
    assert!(tangent.per_vertex.iter().all(|t| t.to == Space::Tangent));
    assert!(world.per_frame.is_empty() && !eye.per_frame.is_empty());
    // The counts are what the programs' varying layouts use.
    for space in ShadingSpace::ALL {
        let scene = space_scene(space, 16, 9).unwrap();
        let uses = scene.steps.iter().any(|s| match s {
            softgpu_scene::Step::ProgramDraw { fragment, .. } => fragment.0.varyings_read() == space.costs().varyings,
            _ => false,
        });
        assert!(uses, "{}: the fragment program reads the stated varyings", space.name());
    }
}

#[test]
fn per_vertex_and_per_fragment_shading_differ_in_the_highlight() {
    let renderer = Renderer::new(2).unwrap();
    let vertex = render(&frequency_scene(ShadingFrequency::PerVertex, W, H).unwrap(), &renderer);
    let fragment = render(&frequency_scene(ShadingFrequency::PerFragment, W, H).unwrap(), &renderer);
    // The two spheres: left (12×6 quads) is x < W/2, right (24×12) x ≥ W/2.
    let half = |image: &[u8], right: bool| -> Vec<u8> {
        image
            .chunks(4)
            .enumerate()
            .flat_map(|(i, p)| {
                let x = i as u32 % W;
                if (x >= W / 2) == right {
                    p.to_vec()
                } else {
                    let bg = background();
                    vec![bg[0], bg[1], bg[2], 255]
                }
            })
            .collect()
    };
    println!("per-vertex vs per-fragment Blinn–Phong (exponent 80), {W}×{H}, 1/255:");
    let coarse = difference(&half(&vertex, false), &half(&fragment, false));
    let fine = difference(&half(&vertex, true), &half(&fragment, true));
    print_difference("12×6 sphere", &coarse);
    print_difference("24×12 sphere", &fine);
    // Brightest pixel of each image: per fragment the highlight keeps its peak.
    let peak = |image: &[u8]| image.chunks(4).map(|p| p[0] as u32 + p[1] as u32 + p[2] as u32).max().unwrap();
    println!("  peak R+G+B: per vertex {}, per fragment {}", peak(&vertex), peak(&fragment));
    assert!(coarse.covered > 3000 && fine.covered > 3000);
    // Gouraud misses the tight highlight: a large difference that shrinks with tessellation.
    assert!(coarse.max.iter().any(|&m| m > 60), "coarse max {:?}", coarse.max);
    assert!(fine.mean.iter().sum::<f64>() < coarse.mean.iter().sum::<f64>());
    assert!(coarse.over_8 > fine.over_8);
}
