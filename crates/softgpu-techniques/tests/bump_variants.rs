//! Checks of the bump representations with numbers: emboss against normal-map shading, bump-map
//! filtering error against a supersampled truth, displacement against bump mapping.

use std::sync::Arc;

use glam::{Mat4, Vec3};
use softgpu::{ClearCommand, FramebufferDescriptor, RenderState, Renderer};
use softgpu_scene::builtins::bump_variants::{displacement_torus, emboss_wall, EmbossShading};
use softgpu_scene::mesh_tools::plane;
use softgpu_scene::procedural::noise_height;
use softgpu_scene::{Mesh, Scene, Shared, Step};
use softgpu_techniques::bump_filter::{filter_program, normals_from_height, FilterMethod};
use softgpu_techniques::derivative_map::{tangent_attributes, TangentVertex, Terms};
use softgpu_techniques::displacement::cost;

const BACKGROUND: [u8; 3] = [15, 15, 20];

fn render(scene: &Scene, renderer: &Renderer) -> (Vec<u8>, softgpu::FrameStats) {
    let (target, stats) = scene.render(renderer).expect("renders");
    (target.read_rgba8_top_down().expect("colour buffer"), stats)
}

/// Mean and max absolute difference (8-bit units, over RGB) of the pixels where `mask` is set.
fn difference(a: &[u8], b: &[u8], mask: &[bool]) -> (f64, u8) {
    let (mut sum, mut max, mut n) = (0u64, 0u8, 0u64);
    for ((pa, pb), &m) in a.chunks(4).zip(b.chunks(4)).zip(mask) {
        if m {
            for c in 0..3 {
                let d = pa[c].abs_diff(pb[c]);
                sum += d as u64;
                max = max.max(d);
                n += 1;
            }
        }
    }
    (sum as f64 / n.max(1) as f64, max)
}

fn covered(p: &[u8]) -> Vec<bool> {
    p.chunks(4).map(|c| c[..3] != BACKGROUND).collect()
}

#[test]
fn emboss_is_closer_to_normal_map_shading_than_flat_shading_is() {
    let renderer = Renderer::new(2).unwrap();
    let (w, h) = (192, 108);
    let (emboss, _) = render(&emboss_wall(EmbossShading::Emboss, w, h, false).unwrap(), &renderer);
    let (normal, _) = render(&emboss_wall(EmbossShading::NormalMap, w, h, false).unwrap(), &renderer);
    let (flat, _) = render(&emboss_wall(EmbossShading::Flat, w, h, false).unwrap(), &renderer);
    let mask = covered(&flat);
    assert!(mask.iter().filter(|&&m| m).count() > 2000, "the wall covers the view's middle");
    let (e_mean, e_max) = difference(&emboss, &normal, &mask);
    let (f_mean, f_max) = difference(&flat, &normal, &mask);
    println!("emboss vs normal map: mean {e_mean:.2}, max {e_max} (8-bit units)");
    println!("flat   vs normal map: mean {f_mean:.2}, max {f_max}");
    // Emboss is the first-order term of N·L without the normalization 1/sqrt(1 + k²|∇h|²): on
    // the bevels the slope is k|∇h| = 0.02 / (0.12 × 0.25) ≈ 0.67, so N·L is 1/sqrt(1.44) ≈ 0.83 of
    // the emboss value there, up to 0.17 × 255 ≈ 43 units; flat brick faces and mortar give L_z
    // in both (difference ≈ 0) and bevels are about a quarter of the wall: a mean near 43/4 ≈ 11
    // at most, a max a little above 43 (8-bit quantization of the 4× scaled difference).
    assert!(e_mean < f_mean * 0.5, "emboss {e_mean} must be much closer than flat {f_mean}");
    assert!(e_mean < 12.0, "mean {e_mean}");
    assert!(e_max < 64, "max {e_max}");
}

/// A square of bumps filling a 64×64 view, its noise repeated `repeats` times across (so
/// 128·repeats/64 texels per pixel), lit for a specular highlight; `method`'s specular term.
fn filter_render(method: FilterMethod, repeats: f32, renderer: &Renderer) -> Vec<u8> {
    let heights = noise_height(128, 5, 11, 8.0).unwrap();
    let (w, h, normals) = normals_from_height(&heights, 0.04);
    let program = filter_program(method, w, h, &normals, 64.0, Terms::Specular).unwrap();
    let mut square = plane(2.0, 2.0, 1);
    for t in &mut square.texcoords {
        *t = [t[0] * repeats, t[1] * repeats];
    }
    // Facing +z.
    let rotate = Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2);
    let positions: Vec<[f32; 3]> =
        square.positions.iter().map(|p| rotate.transform_point3(Vec3::from_array(*p)).to_array()).collect();
    let normals3: Vec<[f32; 3]> = square.normals.iter().map(|_| [0.0, 0.0, 1.0]).collect();
    let attributes = tangent_attributes(&positions, &normals3, &square.texcoords, &square.indices);
    let light = Vec3::new(0.3, 0.2, 1.0).normalize();
    let vertex = TangentVertex {
        world_from_object: Mat4::IDENTITY,
        clip_from_world: Mat4::orthographic_rh_gl(-1.0, 1.0, -1.0, 1.0, 0.1, 100.0)
            * Mat4::from_translation(Vec3::new(0.0, 0.0, -10.0)),
        light: [light.x, light.y, light.z, 0.0],
        eye: [0.0, 0.0, 1.0e4],
        displacement: None,
    };
    let scene = Scene {
        name: "filter".into(),
        description: String::new(),
        framebuffer: FramebufferDescriptor::rgba8_d24_s8(64, 64),
        meshes: vec![Mesh {
            attributes,
            indices: Some(square.indices.clone()),
            topology: softgpu::Topology::TriangleList,
        }],
        programs: Vec::new(),
        textures: Vec::new(),
        steps: vec![
            Step::Clear(ClearCommand::all([0.0, 0.0, 0.0, 1.0], 1.0, 0)),
            Step::ProgramDraw {
                mesh: 0,
                vertex: Shared::new(Arc::new(vertex)),
                fragment: Shared::new(Arc::new(program)),
                state: RenderState::default(),
            },
        ],
    };
    render(&scene, renderer).0
}

#[test]
fn toksvig_filters_the_specular_term_closer_to_the_truth_than_averaging() {
    let renderer = Renderer::new(2).unwrap();
    let mask = vec![true; 64 * 64];
    println!("texels/pixel | average mean  max | toksvig mean  max   (specular, 8-bit units vs supersampled truth)");
    let mut rows = Vec::new();
    for repeats in [0.5f32, 2.0, 8.0, 32.0] {
        let truth = filter_render(FilterMethod::Truth, repeats, &renderer);
        let average = filter_render(FilterMethod::Average, repeats, &renderer);
        let toksvig = filter_render(FilterMethod::Toksvig, repeats, &renderer);
        let (am, ax) = difference(&average, &truth, &mask);
        let (tm, tx) = difference(&toksvig, &truth, &mask);
        println!("{:>12} | {am:>12.2} {ax:>4} | {tm:>12.2} {tx:>4}", 128.0 * repeats / 64.0);
        rows.push((repeats, am, tm));
    }
    for &(repeats, average, toksvig) in &rows {
        if repeats >= 8.0 {
            assert!(toksvig < average, "at {repeats} repeats Toksvig {toksvig} must beat averaging {average}");
        }
    }
}

#[test]
fn displacement_changes_the_silhouette_and_keeps_the_interior_shading() {
    let renderer = Renderer::new(2).unwrap();
    let (w, h) = (192, 108);
    let (bump_scene, bump_triangles) = displacement_torus(w, h, 0.0, false).unwrap();
    let (disp_scene, disp_triangles) = displacement_torus(w, h, 0.0, true).unwrap();
    let (bump, bump_stats) = render(&bump_scene, &renderer);
    let (disp, disp_stats) = render(&disp_scene, &renderer);
    let (bm, dm) = (covered(&bump), covered(&disp));
    let silhouette = bm.iter().zip(&dm).filter(|(a, b)| a != b).count();
    let both: Vec<bool> = bm.iter().zip(&dm).map(|(a, b)| *a && *b).collect();
    let (mean, max) = difference(&bump, &disp, &both);
    let (bc, dc) = (cost(&bump_stats), cost(&disp_stats));
    println!("silhouette pixels that differ: {silhouette}; interior mean {mean:.2}, max {max} (8-bit units)");
    println!("bump: {bump_triangles} triangles, {} submitted, {} fragments shaded", bc.triangles, bc.fragments);
    println!("displacement: {disp_triangles} triangles, {} submitted, {} fragments shaded", dc.triangles, dc.fragments);
    assert!(silhouette > 50, "displacement must move the silhouette ({silhouette} pixels)");
    // Same normals to first order; the displaced surface shifts features by up to h = 0.05 and
    // occludes itself near grazing angles, so a mean of a few units and isolated large maxima.
    assert!(mean < 10.0, "interior mean {mean}");
    assert_eq!(disp_triangles, 64 * bump_triangles);
    assert!(dc.triangles > 10 * bc.triangles);
}
