//! The step-4 material techniques of scene files, measured through the file path: the bump
//! material's three shading spaces agree, the normalization choice, Blinn–Phong per vertex against
//! per fragment, the two forms of reflective bump mapping, emboss against normal-index maps, and
//! shade-first against its image-space reference.

use std::path::PathBuf;

use softgpu::Renderer;
use softgpu_scene::scene_file::SceneDocument;

const W: u32 = 192;
const H: u32 = 108;

/// Renders scene-file `text` as if it lived in examples/scenes (so asset paths resolve).
fn render(text: &str, renderer: &Renderer) -> Vec<u8> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes/test.toml");
    let document = SceneDocument::parse(text, &path).unwrap_or_else(|e| panic!("{e}"));
    let scene = document.scene(Some((W, H)), 0).unwrap_or_else(|e| panic!("{e}"));
    let (target, _) = scene.render(renderer).expect("renders");
    target.read_rgba8_top_down().expect("colour buffer")
}

/// (max, mean) per-channel difference in 1/255 over the pixels where either image is not the
/// background (pure black), and that pixel count.
fn difference(a: &[u8], b: &[u8]) -> (u8, f64, usize) {
    let (mut max, mut sum, mut n) = (0u8, 0u64, 0usize);
    for (pa, pb) in a.chunks(4).zip(b.chunks(4)) {
        if pa[..3] == [0, 0, 0] && pb[..3] == [0, 0, 0] {
            continue;
        }
        n += 1;
        for c in 0..3 {
            let d = pa[c].abs_diff(pb[c]);
            max = max.max(d);
            sum += d as u64;
        }
    }
    (max, sum as f64 / (3 * n.max(1)) as f64, n)
}

const LIGHT: &str = "[[lights]]\ntype = \"point\"\nposition = [-2.0, 3.0, 3.0]\n\n";

fn bump_scene(space: &str, normalize: &str) -> String {
    format!(
        "[camera]\nposition = [0.0, 1.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\n\n{LIGHT}\
         [textures.bumps]\nbricks_height = {{ size = 128, rows = 8, columns = 4 }}\nnormal_map = 4.0\n\n\
         [materials.m]\nbump = {{ normal_map = {{ name = \"bumps\" }}, shininess = 24.0, space = \"{space}\", normalize = \"{normalize}\" }}\n\n\
         [[objects]]\nmesh.torus = {{ major_radius = 0.8, minor_radius = 0.35, segments = 64, tube_segments = 32 }}\n\
         material = \"m\"\nrotate = [50.0, 0.0, 0.0]\n"
    )
}

#[test]
fn bump_material_spaces_agree() {
    let renderer = Renderer::new(2).unwrap();
    let tangent = render(&bump_scene("tangent", "exact"), &renderer);
    let eye = render(&bump_scene("eye", "exact"), &renderer);
    let world = render(&bump_scene("world", "exact"), &renderer);
    let (ew_max, ew_mean, n) = difference(&eye, &world);
    let (et_max, et_mean, _) = difference(&eye, &tangent);
    let (wt_max, wt_mean, _) = difference(&world, &tangent);
    println!("bump material, {W}×{H}, 1/255 per channel over {n} px:");
    println!("  eye vs world:     max {ew_max:3} mean {ew_mean:.3}");
    println!("  eye vs tangent:   max {et_max:3} mean {et_mean:.3}");
    println!("  world vs tangent: max {wt_max:3} mean {wt_mean:.3}");
    assert!(n > 3000, "the torus covers the view ({n} px)");
    // Eye and world space: a rigid motion apart, rounding only.
    assert!(ew_max <= 1 && ew_mean < 0.02, "eye vs world max {ew_max} mean {ew_mean}");
    // Tangent space (bump_tangent's L and H per vertex) against the per-fragment frame.
    assert!(et_max <= 8 && et_mean < 0.6, "eye vs tangent max {et_max} mean {et_mean}");
    assert!(wt_max <= 8 && wt_mean < 0.6, "world vs tangent max {wt_max} mean {wt_mean}");
}

#[test]
fn normalization_choice_applies_in_world_space() {
    let renderer = Renderer::new(2).unwrap();
    let exact = render(&bump_scene("world", "exact"), &renderer);
    let newton = render(&bump_scene("world", "newton_raphson"), &renderer);
    let cube = render(&bump_scene("world", "cube_map"), &renderer);
    let (n_max, n_mean, _) = difference(&exact, &newton);
    let (c_max, c_mean, _) = difference(&exact, &cube);
    println!("world-space bump, the normal renormalized: against exact, 1/255 per channel");
    println!("  newton_raphson: max {n_max:3} mean {n_mean:.3}");
    println!("  cube_map (32² RGBA8): max {c_max:3} mean {c_mean:.3}");
    // Both approximate the exact normalization of the normal moved by the interpolated frame
    // (whose length is near 1), and neither is exact.
    assert!(n_mean > 0.0 && c_mean > 0.0, "the choice changes the image");
    assert!(n_max <= 16 && n_mean < 1.0, "newton max {n_max} mean {n_mean}");
    assert!(c_max <= 48 && c_mean < 3.0, "cube map max {c_max} mean {c_mean}");
}

fn sphere_scene(frequency: &str) -> String {
    format!(
        "[camera]\nposition = [0.0, 0.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\n\n{LIGHT}\
         [materials.m]\nblinn_phong = {{ albedo = [0.25, 0.42, 0.75], specular = [0.9, 0.9, 0.9], shininess = 80.0, frequency = \"{frequency}\" }}\n\n\
         [[objects]]\nmesh.sphere = {{ radius = 1.0, slices = 12, stacks = 6 }}\nmaterial = \"m\"\n"
    )
}

#[test]
fn blinn_phong_per_vertex_against_per_fragment() {
    let renderer = Renderer::new(2).unwrap();
    let vertex = render(&sphere_scene("per_vertex"), &renderer);
    let fragment = render(&sphere_scene("per_fragment"), &renderer);
    let (max, mean, n) = difference(&vertex, &fragment);
    let peak = |image: &[u8]| image.chunks(4).map(|p| p[..3].iter().map(|&c| c as u32).sum::<u32>()).max().unwrap();
    println!("blinn_phong 12×6 sphere, exponent 80, {W}×{H}: per vertex vs per fragment max {max} mean {mean:.3} over {n} px");
    println!("  peak R+G+B: per vertex {}, per fragment {}", peak(&vertex), peak(&fragment));
    assert!(n > 2000);
    assert!(max > 60, "the highlight differs: max {max}");
    assert!(peak(&fragment) > peak(&vertex), "per fragment keeps the highlight's peak");
}

fn reflective_scene(form: &str) -> String {
    let face = |f: &str| format!("\"../../../shared/assets/cubemap_humus_fishermans_bastion/{f}.jpg\"");
    let faces = ["posx", "negx", "posy", "negy", "posz", "negz"].map(face).join(", ");
    format!(
        "[camera]\nposition = [0.0, 1.3, 3.6]\ntarget = [0.0, 0.3, -1.0]\nfov_y = 55.0\n\n\
         [environment]\nfaces = [{faces}]\nbackground = false\n\n\
         [textures.bumps]\nbricks_height = {{ size = 256, rows = 16, columns = 8 }}\nnormal_map = 3.0\n\n\
         [materials.m]\nreflective_bump = {{ normal_map = {{ name = \"bumps\" }}, form = \"{form}\" }}\n\n\
         [[objects]]\nmesh.plane = {{ size = [6.0, 6.0], segments = 8 }}\nmaterial = \"m\"\n"
    )
}

#[test]
fn reflective_bump_forms_agree_on_a_plane() {
    let renderer = Renderer::new(2).unwrap();
    let shader = render(&reflective_scene("texture_shader"), &renderer);
    let program = render(&reflective_scene("program"), &renderer);
    let (max, mean, n) = difference(&shader, &program);
    let over = shader.chunks(4).zip(program.chunks(4)).filter(|(a, b)| (0..3).any(|c| a[c].abs_diff(b[c]) > 8)).count();
    println!(
        "reflective_bump on a plane, texture shader vs program: max {max} mean {mean:.3}, {over} of {n} px over 8/255"
    );
    assert!(n > 8000, "the floor covers the lower view ({n} px)");
    // The same normals and reflection; the texture shader reads a normal map rotated texel by
    // texel (8-bit, filtered after the rotation) and reflects about the unrenormalized filtered
    // texel, the program renormalizes the normal and the eye vector per fragment; the brick
    // bevels reflect very different directions for a small change of normal, so the difference
    // lives on the bevels (measured: mean 1.76, 7.5 % of the pixels over 8/255, max 47).
    assert!(mean < 2.5, "mean {mean}");
    assert!((over as f64) < 0.1 * n as f64, "{over} px over 8/255");
    assert!(max < 96, "max {max}");
}

fn wall_scene(material: &str) -> String {
    format!(
        "[camera]\nposition = [0.0, 0.0, 2.0]\ntarget = [0.0, 0.0, 0.0]\nfov_y = 50.0\n\n\
         [[lights]]\ntype = \"directional\"\ndirection = [0.55, -0.5, -0.67]\n\n\
         [textures.h]\nbricks_height = {{ size = 128, rows = 4, columns = 2, mortar = 0.2 }}\n\n\
         [materials.m]\n{material}\n\n\
         [[objects]]\nmesh.plane = {{ size = [1.6, 1.6], segments = 8 }}\nmaterial = \"m\"\nrotate = [90.0, 0.0, 0.0]\n"
    )
}

#[test]
fn emboss_and_normal_index_shade_the_same_bricks() {
    let renderer = Renderer::new(2).unwrap();
    let emboss = render(&wall_scene("emboss = { height = { name = \"h\" }, strength = 0.02 }"), &renderer);
    let index = render(&wall_scene("normal_index = { height = { name = \"h\" }, strength = 0.02 }"), &renderer);
    let flat = render(&wall_scene("emboss = { height = { name = \"h\" }, strength = 0.0 }"), &renderer);
    let (e_max, e_mean, n) = difference(&emboss, &index);
    let (f_max, f_mean, _) = difference(&flat, &index);
    println!("brick wall, {W}×{H}, over {n} px: emboss vs normal_index max {e_max} mean {e_mean:.3}");
    println!("  flat (strength 0) vs normal_index max {f_max} mean {f_mean:.3}");
    assert!(n > 6000, "the wall covers the view ({n} px)");
    // Both see the bevels (flat shading does not): emboss is the first-order term of N·L, without
    // its normalization, so it overshoots on steep bevels (and saturates at strength 0.04), and
    // the normal-index path quantizes normals and clamps DOT3 (measured: mean 11.5 against 22.9
    // for flat shading). A reversed shift would light the far bevels: twice flat's error.
    assert!(e_mean < 0.6 * f_mean, "emboss {e_mean} against flat {f_mean}");
}

/// A shade-first torus lit by a point light; `extra` adds keys to its material.
fn shade_first_scene(extra: &str) -> String {
    format!(
        "[camera]\nposition = [0.0, 1.1, 2.7]\ntarget = [0.0, -0.15, 0.0]\nfov_y = 52.0\n\n\
         [[lights]]\ntype = \"point\"\nposition = [1.5, 3.0, 2.5]\n\n\
         [materials.m]\nshade_first = {{ texture_size = [1024, 256], max_edge_pixels = 8.0{extra} }}\n\n\
         [[objects]]\nname = \"ring\"\nmesh.torus = {{ major_radius = 1.0, minor_radius = 0.42 }}\n\
         material = \"m\"\nrotate = [25.0, 17.0, 0.0]\n"
    )
}

#[test]
fn shade_first_material_matches_its_image_space_reference() {
    let (w, h) = (320, 180);
    let renderer = Renderer::new(2).unwrap();
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes/test.toml");
    let build = |extra: &str| {
        let document = SceneDocument::parse(&shade_first_scene(extra), &path).unwrap_or_else(|e| panic!("{e}"));
        document.scene(Some((w, h)), 0).unwrap_or_else(|e| panic!("{e}"))
    };
    let first = build("");
    // The texture-space pass is an offscreen step into a 1024x256 texture; the reference has none.
    let offscreen: Vec<_> = first
        .steps
        .iter()
        .filter_map(|s| match s {
            softgpu_scene::Step::Offscreen(p) => Some((p.framebuffer.width, p.framebuffer.height)),
            _ => None,
        })
        .collect();
    assert_eq!(offscreen, vec![(1024, 256)]);
    let reference = build(", image_space = true");
    assert!(!reference.steps.iter().any(|s| matches!(s, softgpu_scene::Step::Offscreen(_))));
    for (name, a, b) in [
        ("adaptive", first, reference),
        ("uniform 2^8 x 2^7", build(", tessellation = \"uniform\", levels = [8, 7]"), {
            build(", tessellation = \"uniform\", levels = [8, 7], image_space = true")
        }),
    ] {
        let (ta, _) = a.render(&renderer).unwrap();
        let (tb, _) = b.render(&renderer).unwrap();
        let (ca, cb) = (ta.read_rgba8_top_down().unwrap(), tb.read_rgba8_top_down().unwrap());
        let (da, db) = (ta.read_depth_raw_bottom_up().unwrap(), tb.read_depth_raw_bottom_up().unwrap());
        let (mut covered, mut coverage_differs, mut sum, mut max) = (0usize, 0usize, [0u64; 3], [0u8; 3]);
        for k in 0..(w * h) as usize {
            let bottom_up = (h as usize - 1 - k / w as usize) * w as usize + k % w as usize;
            let (ba, bb) = (da[bottom_up] == (1 << 24) - 1, db[bottom_up] == (1 << 24) - 1);
            coverage_differs += usize::from(ba != bb);
            if ba && bb {
                continue;
            }
            covered += 1;
            for c in 0..3 {
                let d = ca[4 * k + c].abs_diff(cb[4 * k + c]);
                sum[c] += d as u64;
                max[c] = max[c].max(d);
            }
        }
        let mean = sum.map(|s| s as f64 / covered.max(1) as f64);
        println!(
            "scene-file shade_first ({name}, 1024x256 texture) vs image_space = true over {covered} torus pixels: \
             mean |diff| (R, G, B) = [{:.3}, {:.3}, {:.3}] /255, max = {max:?} /255, {coverage_differs} pixels \
             covered by one only",
            mean[0], mean[1], mean[2]
        );
        assert!(covered > 10_000, "{name}: {covered}");
        assert_eq!(coverage_differs, 0, "{name}");
        // The technique's own tolerance (softgpu-techniques tests/projection.rs).
        for c in 0..3 {
            assert!(mean[c] < 0.5, "{name}: channel {c}: mean {}", mean[c]);
            assert!(max[c] <= 12, "{name}: channel {c}: max {}", max[c]);
        }
    }
}

/// The scene file draws the built-in's technique: set up as `shade_first_scene` is (same torus,
/// world matrix, camera, light and adaptive target), the built-in gives the same image.
#[test]
fn shade_first_material_draws_what_the_builtin_draws() {
    use glam::{Mat4, Vec3};
    use softgpu_scene::builtins::projection::{shade_first_scene_with, shade_first_setup, Camera, ShadeFirstSetup};
    let (w, h) = (320u32, 180u32);
    let renderer = Renderer::new(2).unwrap();
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes/test.toml");
    let document = SceneDocument::parse(&shade_first_scene(""), &path).unwrap_or_else(|e| panic!("{e}"));
    let file = document.scene(Some((w, h)), 0).unwrap();
    // The file's transform (rotate = [25, 17, 0]: about x, then y) and camera.
    let world = Mat4::from_rotation_z(0.0)
        * Mat4::from_rotation_y(17f32.to_radians())
        * Mat4::from_rotation_x(25f32.to_radians());
    let (eye, target) = (Vec3::new(0.0, 1.1, 2.7), Vec3::new(0.0, -0.15, 0.0));
    let camera = Camera {
        eye,
        eye_from_world: Mat4::look_at_rh(eye, target, Vec3::Y),
        clip_from_eye: Mat4::perspective_rh_gl(52f32.to_radians(), w as f32 / h as f32, 0.1, 100.0),
    };
    let base = shade_first_setup(w, h);
    let setup = ShadeFirstSetup {
        world_from_object: world,
        camera,
        shading: softgpu_techniques::shade_first::SurfaceShading {
            world_from_object: world,
            light_position: Vec3::new(1.5, 3.0, 2.5),
            eye,
            ..base.shading
        },
        adaptive: softgpu_techniques::shade_first::AdaptiveTarget {
            clip_from_object: camera.clip_from_eye * camera.eye_from_world * world,
            max_levels: [10, 9],
            ..base.adaptive
        },
        ..base
    };
    let builtin = shade_first_scene_with(w, h, false, &setup).unwrap();
    let (a, _) = file.render(&renderer).unwrap();
    let (b, _) = builtin.render(&renderer).unwrap();
    let (ca, cb) = (a.read_rgba8_top_down().unwrap(), b.read_rgba8_top_down().unwrap());
    let (da, db) = (a.read_depth_raw_bottom_up().unwrap(), b.read_depth_raw_bottom_up().unwrap());
    let coverage_differs = da.iter().zip(&db).filter(|(x, y)| (**x == (1 << 24) - 1) != (**y == (1 << 24) - 1)).count();
    let covered = da.iter().filter(|&&d| d != (1 << 24) - 1).count();
    // Over the torus (depth rows are bottom-up, colour rows top-down; the backgrounds differ).
    let max = (0..(w * h) as usize)
        .filter(|k| da[(h as usize - 1 - k / w as usize) * w as usize + k % w as usize] != (1 << 24) - 1)
        .flat_map(|k| (0..3).map(move |c| (k, c)))
        .map(|(k, c)| ca[4 * k + c].abs_diff(cb[4 * k + c]))
        .max()
        .unwrap();
    println!("scene-file shade_first vs the built-in set up alike: {covered} torus pixels, max |diff| {max}/255, {coverage_differs} pixels covered by one only");
    assert!(covered > 10_000);
    assert_eq!(coverage_differs, 0);
    // The file recovers the eye from the inverted view matrix: allow one 8-bit step.
    assert!(max <= 1, "max {max}");
}
