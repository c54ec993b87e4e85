//! `render --show` visualizations on small scenes with known answers: overdraw counts of two
//! overlapping layers, shadow-volume stencil counts against the ray-cast reference, the mip level
//! of a plane seen at a known scale, tangent frames where the vertices project, the shadow map's
//! checker; golden images of each on one built-in scene (320x180).

#[path = "common/raycast.rs"]
mod raycast;

use std::path::PathBuf;

use raycast::{compare, reference_mask, RefCamera, Visibility};
use softgpu::{
    Attribute, ClearCommand, DepthState, FixedFunction, FramebufferDescriptor, MagFilter, MinFilter, RenderState,
    Renderer, SamplerState, TexCoordUnit, TexEnv, Texture, TextureFormat, TextureShader, TextureTarget, Topology,
    VertexAttributes,
};
use softgpu_scene::builtin::builtin;
use softgpu_scene::builtins::shadow_volumes::rig;
use softgpu_scene::image::{read_png_rgba8, write_png_rgba8};
use softgpu_scene::visualize::{level_color, shadow_checker_texels, visualize, Show, VisualizeError};
use softgpu_scene::{Mesh, Scene, SceneTextureUnit, SceneTexturing, Step};

/// A fixed-function stage whose object space is window pixels of a `w`×`h` target.
fn window_program(w: u32, h: u32) -> FixedFunction {
    FixedFunction {
        clip_from_eye: glam::Mat4::orthographic_rh_gl(0.0, w as f32, 0.0, h as f32, -1.0, 1.0),
        texture_units: vec![TexCoordUnit::default()],
        ..Default::default()
    }
}

/// A rectangle [x0, x1) × [y0, y1) in window pixels at depth z, texcoords (s0..s1, t0..t1),
/// normal +z, grey.
fn rect(x0: f32, y0: f32, x1: f32, y1: f32, z: f32, st: [f32; 4]) -> Mesh {
    let corners = [[x0, y0, st[0], st[1]], [x1, y0, st[2], st[1]], [x1, y1, st[2], st[3]], [x0, y1, st[0], st[3]]];
    let mut attributes = VertexAttributes::from_positions(corners.iter().map(|c| [c[0], c[1], z, 1.0]).collect());
    attributes.colors = Attribute::Constant([0.5, 0.5, 0.5, 1.0]);
    attributes.normals = Attribute::PerVertex(vec![[0.0, 0.0, 1.0]; 4]);
    attributes.texcoords = vec![Attribute::PerVertex(corners.iter().map(|c| [c[2], c[3], 0.0, 1.0]).collect())];
    Mesh { attributes, indices: Some(vec![0, 1, 2, 0, 2, 3]), topology: Topology::TriangleList }
}

fn scene(w: u32, h: u32, meshes: Vec<Mesh>, textures: Vec<Texture>, draws: Vec<Step>) -> Scene {
    let mut steps = vec![Step::Pass("main".into()), Step::Clear(ClearCommand::all([0.1, 0.1, 0.1, 1.0], 1.0, 0))];
    steps.extend(draws);
    Scene {
        name: "test".into(),
        description: String::new(),
        framebuffer: FramebufferDescriptor::rgba8_d24_s8(w, h),
        meshes,
        programs: vec![window_program(w, h)],
        textures,
        steps,
    }
}

fn depth_tested() -> RenderState {
    RenderState { depth: DepthState { test_enabled: true, ..Default::default() }, ..Default::default() }
}

/// The value at window pixel (x, y) (y up) of a top-down grid `w` wide and `h` high.
fn at(values: &[i64], w: u32, h: u32, x: u32, y: u32) -> i64 {
    values[((h - 1 - y) * w + x) as usize]
}

#[test]
fn two_overlapping_layers_show_overdraw_two_exactly_where_they_overlap() {
    let (w, h) = (64, 64);
    // The second layer lies behind the first: depth-tested it would be rejected where they
    // overlap, but overdraw counts rasterized fragments.
    let meshes = vec![rect(8.0, 8.0, 40.0, 40.0, 0.0, [0.0; 4]), rect(24.0, 24.0, 56.0, 56.0, 0.5, [0.0; 4])];
    let draws = (0..2).map(|mesh| Step::Draw { mesh, program: 0, state: depth_tested(), texturing: None }).collect();
    let v = visualize(&scene(w, h, meshes, vec![], draws), Show::Overdraw, &Renderer::new(2).unwrap()).unwrap();
    let values = v.values.unwrap();
    for y in 0..h {
        for x in 0..w {
            let inside = |x0: u32, x1: u32| (x0..x1).contains(&x) && (x0..x1).contains(&y);
            let expected = inside(8, 40) as i64 + inside(24, 56) as i64;
            assert_eq!(at(&values, w, h, x, y), expected, "pixel ({x}, {y})");
        }
    }
}

#[test]
fn overdraw_sums_to_the_frames_rasterized_fragments() {
    let renderer = Renderer::new(2).unwrap();
    let scene = builtin("sv-zfail", Some((160, 90))).unwrap();
    let (_, stats) = scene.render(&renderer).unwrap();
    let v = visualize(&scene, Show::Overdraw, &renderer).unwrap();
    let sum: i64 = v.values.unwrap().iter().sum();
    assert_eq!(sum as u64, stats.total().fragments_rasterized);
    assert!(sum > 2 * 160 * 90, "shadow volumes add fill: {sum}");
}

#[test]
fn shadow_volume_stencil_counts_match_the_ray_cast_shadows() {
    // sv-zfail: two casters whose shadows overlap, z-fail counting with wrap.
    let renderer = Renderer::new(2).unwrap();
    let (w, h) = (320u32, 180u32);
    let mut r = rig("sv-zfail").unwrap();
    r.left_method = None;
    let scene = softgpu_scene::builtins::shadow_volumes::rig_scene(
        &r,
        "sv-zfail",
        "",
        w,
        h,
        softgpu_scene::builtins::shadow_volumes::Shading::Lit,
    )
    .unwrap();
    let v = visualize(&scene, Show::Stencil, &renderer).unwrap();
    let values = v.values.unwrap();
    let clip_from_world = r.camera.clip_from_world(w as f32 / h as f32).as_dmat4().to_cols_array_2d();
    let camera = RefCamera { clip_from_world, viewport: [0, 0, w as i64, h as i64], width: w, height: h };
    let reference = reference_mask(&r.world_triangles(), &camera, r.lights[0].position.map(f64::from));
    let mask: Vec<Visibility> = values
        .iter()
        .zip(&reference)
        .map(|(&v, &r)| match (r, v) {
            (Visibility::Background, _) => Visibility::Background,
            (_, 0) => Visibility::Lit,
            _ => Visibility::Shadowed,
        })
        .collect();
    let a = compare(&mask, &reference, w as usize, h as usize);
    assert!(a.shadowed > 1000, "{a:?}");
    assert_eq!(a.interior_disagree, 0, "{a:?}");
    assert!(a.edge_disagree <= a.pixels / 1000, "{a:?}");
    // Inside one shadow the z-fail count is 1, where the two shadows overlap 2; never negative.
    let count = |n: i64| values.iter().filter(|&&v| v == n).count();
    assert!(count(1) > 1000 && count(2) > 100, "1: {}, 2: {}", count(1), count(2));
    assert!(values.iter().all(|&v| (0..=2).contains(&v)));
}

#[test]
fn a_plane_seen_at_a_known_scale_samples_the_expected_mip_level() {
    let (w, h) = (128, 64);
    // A 256² texture over 64 pixels (4 texels a pixel: level 2) and half of it over 64 pixels
    // (level 1), NEAREST_MIPMAP_NEAREST.
    let mut texture = Texture::new(TextureTarget::D2, TextureFormat::Rgba8, 256, 256, 1).unwrap();
    texture.upload(0, 0, &vec![[1.0; 4]; 256 * 256]).unwrap();
    texture.generate_mipmaps(false);
    let sampler = SamplerState {
        min_filter: MinFilter::NearestMipmapNearest,
        mag_filter: MagFilter::Nearest,
        ..Default::default()
    };
    let unit = SceneTextureUnit { texture: 0, sampler, env: TexEnv::default(), shader: TextureShader::Standard };
    let texturing = SceneTexturing { units: vec![Some(unit)], ..Default::default() };
    let meshes = vec![
        rect(0.0, 0.0, 64.0, 64.0, 0.0, [0.0, 0.0, 1.0, 1.0]),
        rect(64.0, 0.0, 128.0, 64.0, 0.0, [0.0, 0.0, 0.5, 0.5]),
    ];
    let draws = (0..2)
        .map(|mesh| Step::Draw { mesh, program: 0, state: RenderState::default(), texturing: Some(texturing.clone()) })
        .collect();
    let v = visualize(&scene(w, h, meshes, vec![texture], draws), Show::MipLevel, &Renderer::new(2).unwrap()).unwrap();
    let values = v.values.unwrap();
    // Above the legend strip (the bottom 11 rows).
    for y in 12..h {
        for x in 0..w {
            assert_eq!(at(&values, w, h, x, y), if x < 64 { 2 } else { 1 }, "pixel ({x}, {y})");
            let i = (((h - 1 - y) * w + x) * 4) as usize;
            assert_eq!(v.rgba[i..i + 4], level_color(if x < 64 { 2 } else { 1 }));
        }
    }
}

#[test]
fn tangent_frames_are_drawn_where_the_vertices_project() {
    let (w, h) = (128, 128);
    // u along +x, v along +y: T = +x (red), B = +y (green) from each corner; N = +z is seen end-on.
    let meshes = vec![rect(8.0, 8.0, 120.0, 120.0, 0.0, [0.0, 0.0, 1.0, 1.0])];
    let draws = vec![Step::Draw { mesh: 0, program: 0, state: depth_tested(), texturing: None }];
    let v = visualize(&scene(w, h, meshes, vec![], draws), Show::TangentFrames, &Renderer::new(2).unwrap()).unwrap();
    let pixel = |x: u32, y: u32| {
        let i = (((h - 1 - y) * w + x) * 4) as usize;
        [v.rgba[i], v.rgba[i + 1], v.rgba[i + 2]]
    };
    // Segment length: 5 % of the mesh's diagonal (158 px): 7.9 px.
    let (red, green, grey) = ([255, 26, 26], [26, 255, 26], [128, 128, 128]);
    for (cx, cy) in [(8u32, 120u32), (120, 8), (120, 120)] {
        // Along +x from a corner (the segment straddles the row y = cy).
        if cx + 5 < w {
            assert_eq!(pixel(cx + 4, cy), red, "T at ({cx}, {cy})");
        }
        if cy + 5 < h {
            assert_eq!(pixel(cx, cy + 4), green, "B at ({cx}, {cy})");
        }
    }
    assert_eq!(pixel(64, 64), grey, "the surface away from vertices");
    assert_eq!(pixel(30, 30), grey);
}

#[test]
fn shadow_texels_draw_the_maps_checker_and_others_say_why_not() {
    let renderer = Renderer::new(2).unwrap();
    let scene = builtin("sm-williams", Some((160, 90))).unwrap();
    let plain = scene.render(&renderer).unwrap().0.read_rgba8_top_down().unwrap();
    let v = visualize(&scene, Show::ShadowTexels, &renderer).unwrap();
    let changed = plain.chunks(4).zip(v.rgba.chunks(4)).filter(|(a, b)| a != b).count();
    assert!(changed > 160 * 90 / 4, "the checker shows on the lit surfaces: {changed} pixels changed");
    assert_eq!(shadow_checker_texels(1024, 1024), 16);
    assert_eq!(shadow_checker_texels(32, 32), 1);
    // Scenes a kind does not apply to: a clear error naming the scene and why.
    let smoke = builtin("raster-smoke", None).unwrap();
    for (show, why) in
        [(Show::ShadowTexels, "shadow map"), (Show::MipLevel, "2D colour texture"), (Show::TangentFrames, "normals")]
    {
        match visualize(&smoke, show, &renderer) {
            Err(e @ VisualizeError::NotApplicable { .. }) => {
                let text = e.to_string();
                assert!(text.contains("raster-smoke") && text.contains(why), "{text}");
            }
            other => panic!("{show:?} on raster-smoke: {other:?}"),
        }
    }
    let no_stencil = builtin("mip-filters", None).unwrap();
    let e = visualize(&no_stencil, Show::Stencil, &renderer).unwrap_err().to_string();
    assert!(e.contains("mip-filters") && e.contains("stencil"), "{e}");
}

/// Golden images of each visualization on one built-in scene at 320x180 (bless with
/// SOFTGPU_BLESS=1 or SOFTGPU_BLESS=show-KIND; mismatches go to target/golden/).
#[test]
fn visualizations_match_their_golden_images() {
    let renderer = Renderer::new(2).unwrap();
    let golden_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let out_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/golden");
    std::fs::create_dir_all(&out_dir).unwrap();
    let cases = [
        (Show::Overdraw, "bench-s1"),
        (Show::Stencil, "sv-zfail"),
        (Show::ShadowTexels, "sm-williams"),
        (Show::MipLevel, "bench-s3"),
        (Show::TangentFrames, "bump-tangent-dot3"),
    ];
    let mut failures = Vec::new();
    for (show, scene) in cases {
        let name = format!("show-{}", show.name());
        let v = visualize(&builtin(scene, Some((320, 180))).unwrap(), show, &renderer).unwrap();
        let golden = golden_dir.join(format!("{name}.png"));
        let bless = std::env::var("SOFTGPU_BLESS").is_ok_and(|b| b == "1" || b.split(',').any(|n| n == name));
        if bless {
            write_png_rgba8(&golden, v.width, v.height, &v.rgba).unwrap();
            continue;
        }
        let (gw, gh, expected) = read_png_rgba8(&golden)
            .unwrap_or_else(|e| panic!("{}: {e} (bless with SOFTGPU_BLESS=1)", golden.display()));
        assert_eq!((gw, gh), (v.width, v.height), "{name}: golden size");
        let differing = v.rgba.chunks(4).zip(expected.chunks(4)).filter(|(a, b)| a != b).count();
        if differing > 0 {
            write_png_rgba8(&out_dir.join(format!("{name}.actual.png")), v.width, v.height, &v.rgba).unwrap();
            failures.push(format!("{name} ({scene}): {differing} pixels differ"));
        }
    }
    assert!(failures.is_empty(), "golden mismatches (see target/golden): {failures:?}");
}
