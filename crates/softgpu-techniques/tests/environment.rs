//! Environment mapping, measured: texel density of cube and sphere maps over directions, per-vertex against per-fragment reflection, and the two reflective-bump implementations against each other.

use softgpu::Renderer;
use softgpu_scene::builtin::builtin;
use softgpu_techniques::environment_map::{
    cube_map_density, cube_solid_angle_ratio_exact, reflect, sphere_map_density, sphere_map_direction,
};

/// 1/(3√3): a cube-face corner direction (1, 1, 1)/√3 sees dω = dA/(1 + 1 + 1)^{3/2} against dA at
/// the face centre.
const CUBE_LIMIT: f64 = 0.19245008972987526;

#[test]
fn cube_maps_have_near_uniform_density_and_sphere_maps_do_not() {
    assert!((CUBE_LIMIT - 1.0 / (3.0 * 3f64.sqrt())).abs() < 1e-15);
    let n = 64;
    let cube = cube_map_density(n);
    let sphere = sphere_map_density(2 * n);
    let exact = cube_solid_angle_ratio_exact(n);
    println!("cube {n}^2 x 6: {cube:?}");
    println!(
        "cube: solid angle min/max {:.5} (exact corner/centre texel {:.5}, limit 1/(3*sqrt 3) = {CUBE_LIMIT:.5}), \
         extent min/max {:.4}, max anisotropy {:.4} (limit sqrt 3 = 1.7321), total {:.5} sr (4 pi = {:.5})",
        cube.solid_angle_ratio(),
        exact,
        cube.extent_ratio(),
        cube.max_anisotropy,
        cube.total_solid_angle,
        4.0 * std::f64::consts::PI
    );
    println!("sphere {}^2: {sphere:?}", 2 * n);
    println!(
        "sphere: solid angle min/max {:.5} (equal-area: dω = 4 dA), extent min/max {:.6}, max anisotropy {:.1}, \
         texels inside the disk cover {:.4} sr",
        sphere.solid_angle_ratio(),
        sphere.extent_ratio(),
        sphere.max_anisotropy,
        sphere.total_solid_angle
    );
    // Cube: the measured ratio is the exact one, which tends to 1/(3√3).
    assert!((cube.solid_angle_ratio() - exact).abs() < 1e-3 * exact, "{} vs {exact}", cube.solid_angle_ratio());
    assert!((exact - CUBE_LIMIT).abs() < 0.05 * CUBE_LIMIT, "{exact}");
    assert!((cube_solid_angle_ratio_exact(4096) - CUBE_LIMIT).abs() < 2e-3 * CUBE_LIMIT);
    assert!((cube.total_solid_angle - 4.0 * std::f64::consts::PI).abs() < 1e-6);
    assert!(cube.max_anisotropy < 3f64.sqrt() + 1e-3 && cube.max_anisotropy > 1.6, "{}", cube.max_anisotropy);
    // Sphere map: equal area per texel, but stretched without bound towards the rim.
    assert!(sphere.solid_angle_ratio() > 0.9, "{}", sphere.solid_angle_ratio());
    assert!(sphere.max_anisotropy > 10.0 * cube.max_anisotropy, "{}", sphere.max_anisotropy);
    assert!(sphere.extent_ratio() < 0.1 * cube.extent_ratio(), "{} vs {}", sphere.extent_ratio(), cube.extent_ratio());
    // The texels wholly inside the disk miss a band of directions behind the sphere.
    assert!(sphere.total_solid_angle < 4.0 * std::f64::consts::PI * 0.99);
}

#[test]
fn sphere_map_directions_invert_gl_sphere_map_texgen() {
    for &(s, t) in &[(0.5f32, 0.5f32), (0.8, 0.3), (0.1, 0.55), (0.6, 0.95)] {
        let Some(r) = sphere_map_direction(s, t) else { continue };
        let m = 2.0 * (r.x * r.x + r.y * r.y + (r.z + 1.0) * (r.z + 1.0)).sqrt();
        assert!((r.x / m + 0.5 - s).abs() < 1e-5 && (r.y / m + 0.5 - t).abs() < 1e-5, "{s},{t}: {r}");
    }
    let r = reflect(glam::Vec3::Y, glam::Vec3::new(0.0, 1.0, 1.0));
    assert!((r - glam::Vec3::new(0.0, 1.0, -1.0).normalize()).length() < 1e-6);
}

fn render(name: &str) -> (u32, u32, Vec<u8>) {
    let scene = builtin(name, None).unwrap_or_else(|| panic!("{name}"));
    let renderer = Renderer::new(2).expect("renderer");
    let (target, _) = scene.render(&renderer).expect("render");
    (scene.framebuffer.width, scene.framebuffer.height, target.read_rgba8_top_down().expect("rgba8"))
}

/// Per-pixel largest channel difference of two images over columns `x0..x1`.
fn differences(w: u32, a: &[u8], b: &[u8], x0: u32, x1: u32) -> Vec<u8> {
    a.chunks(4)
        .zip(b.chunks(4))
        .enumerate()
        .filter(|(i, _)| (x0..x1).contains(&(*i as u32 % w)))
        .map(|(_, (p, q))| (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap_or(0))
        .collect()
}

fn mean(d: &[u8]) -> f64 {
    d.iter().map(|&v| v as f64).sum::<f64>() / d.len().max(1) as f64
}

fn percentile(d: &[u8], p: f64) -> u8 {
    let mut s = d.to_vec();
    s.sort_unstable();
    s.get(((s.len() as f64 - 1.0) * p) as usize).copied().unwrap_or(0)
}

#[test]
fn per_vertex_and_per_fragment_reflection_differ_on_a_coarse_mesh_and_agree_on_a_fine_one() {
    let (w, _, vertex) = render("env-reflect-vertex");
    let (_, _, fragment) = render("env-reflect-fragment");
    // Left half: the 12x6 ball; right half: the 96x48 ball (the background is the same draw).
    let coarse = differences(w, &vertex, &fragment, 0, w / 2);
    let fine = differences(w, &vertex, &fragment, w / 2, w);
    let changed = |d: &[u8]| d.iter().filter(|&&v| v > 8).count();
    println!(
        "vertex vs fragment reflection, 8-bit steps: coarse ball mean {:.3} max {} (>8: {} px), fine ball mean {:.3} \
         max {} p99 {} (>8: {} px)",
        mean(&coarse),
        coarse.iter().max().copied().unwrap_or(0),
        changed(&coarse),
        mean(&fine),
        fine.iter().max().copied().unwrap_or(0),
        percentile(&fine, 0.99),
        changed(&fine)
    );
    assert!(mean(&coarse) > 4.0 * mean(&fine), "{} vs {}", mean(&coarse), mean(&fine));
    assert!(changed(&coarse) > 10 * changed(&fine).max(1), "{} vs {}", changed(&coarse), changed(&fine));
    assert!(mean(&fine) < 1.0 && percentile(&fine, 0.99) <= 12, "fine ball: mean {}", mean(&fine));
}

#[test]
fn reflective_bump_texture_shader_and_program_agree() {
    let (w, h, texshader) = render("reflective-bump-texshader");
    let (_, _, program) = render("reflective-bump-program");
    let all = differences(w, &texshader, &program, 0, w);
    // Rows of the floor (the lower half); the upper half is the shared background.
    let floor: Vec<u8> = all[(w * h / 2) as usize..].to_vec();
    println!(
        "reflective bump, texture shader vs program over the floor: mean {:.3}, p99 {}, max {} (8-bit steps)",
        mean(&floor),
        percentile(&floor, 0.99),
        floor.iter().max().copied().unwrap_or(0)
    );
    // Stated tolerance (measured: mean 2.1, p99 48, max 118 steps, isolated pixels at brick edges
    // near the camera and towards the horizon); a flipped bitangent measures mean 31, p99 127.
    assert!(mean(&floor) < 3.0, "{}", mean(&floor));
    assert!(percentile(&floor, 0.99) <= 64, "{}", percentile(&floor, 0.99));
    assert!(percentile(&floor, 0.9) <= 8, "{}", percentile(&floor, 0.9));
    assert!(floor.contains(&0), "the images must overlap");
}
