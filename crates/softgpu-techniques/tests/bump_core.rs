//! Bump-mapping core, measured: eye space against tangent space (program and DOT3), the three
//! normalizations against exact, and the lecture's tangent frame against MikkTSpace.

use std::sync::Arc;

use glam::{Mat4, Vec2, Vec3, Vec4};
use softgpu::{
    Attribute, ClearCommand, DepthState, FixedFunction, FragmentProgram, FramebufferDescriptor, MagFilter, MinFilter,
    RenderState, Renderer, SamplerState, TexCoordUnit, Texture, TextureFormat, TextureShader, VertexProgram, WrapMode,
};
use softgpu_scene::mesh_tools::{generate_tangents, plane, torus_seamed, uv_sphere, TriangleMesh};
use softgpu_scene::procedural::{noise_height, normal_map_from_height};
use softgpu_scene::{Mesh, Scene, SceneTextureUnit, SceneTexturing, Shared, Step};
use softgpu_techniques::bump_eye::{BumpLight, EyeSpaceBump, EyeSpaceVertex};
use softgpu_techniques::bump_tangent::{
    dot3_diffuse_envs, dot3_pass_states, dot3_specular_envs, tangent_space_texcoords, vertex_tangent_vectors,
    TangentSpaceBump, TangentSpaceVertex, TangentView,
};
use softgpu_techniques::normalize::{
    cube_map_sampler, error_map, measure, newton_raphson, normalization_cube_map, sphere_directions, Normalization,
    Normalizer,
};
use softgpu_techniques::tangent_space::{angle_between, triangle_frame, vertex_frames, Frame};

const W: u32 = 192;
const H: u32 = 192;
/// Normal-map strength (height of h = 1 in texture widths) and the plane's side (|P_u| = |P_v|).
const STRENGTH: f32 = 0.02;
const SIDE: f32 = 2.0;

fn sampler(min_filter: MinFilter) -> SamplerState {
    SamplerState {
        wrap_s: WrapMode::Repeat,
        wrap_t: WrapMode::Repeat,
        min_filter,
        mag_filter: MagFilter::Linear,
        ..Default::default()
    }
}

fn state() -> RenderState {
    RenderState {
        depth: DepthState { test_enabled: true, write_enabled: true, ..Default::default() },
        ..Default::default()
    }
}

fn scene(meshes: Vec<Mesh>, programs: Vec<FixedFunction>, textures: Vec<Texture>, steps: Vec<Step>) -> Scene {
    let mut all = vec![Step::Clear(ClearCommand::all([0.0, 0.0, 0.0, 1.0], 1.0, 0))];
    all.extend(steps);
    Scene {
        name: "bump-core".into(),
        description: String::new(),
        framebuffer: FramebufferDescriptor::rgba8_d24_s8(W, H),
        meshes,
        programs,
        textures,
        steps: all,
    }
}

fn render(scene: &Scene) -> Vec<u8> {
    let renderer = Renderer::new(2).unwrap();
    let (target, _) = scene.render(&renderer).unwrap();
    target.read_rgba8_top_down().unwrap()
}

fn program_step(vertex: impl VertexProgram + Send + 'static, fragment: impl FragmentProgram + Send + 'static) -> Step {
    Step::ProgramDraw {
        mesh: 0,
        vertex: Shared::new(Arc::new(vertex)),
        fragment: Shared::new(Arc::new(fragment)),
        state: state(),
    }
}

struct Setup {
    mesh: TriangleMesh,
    heights: Texture,
    normal_map: Texture,
    model: Mat4,
    projection: Mat4,
}

/// A 2×2 plane (|P_u| = |P_v| = 2, so eye-space height = strength·2), tilted toward the viewer,
/// with a noise height field and its normal map.
fn setup() -> Setup {
    let mut mesh = plane(SIDE, SIDE, 8);
    generate_tangents(&mut mesh).unwrap();
    let heights = noise_height(64, 3, 11, 3.0).unwrap();
    let normal_map = normal_map_from_height(&heights, STRENGTH).unwrap();
    let model = Mat4::from_translation(Vec3::new(0.0, 0.0, -2.6)) * Mat4::from_rotation_x(60f32.to_radians());
    let projection = Mat4::perspective_rh_gl(45f32.to_radians(), 1.0, 0.5, 10.0);
    Setup { mesh, heights, normal_map, model, projection }
}

fn eye_image(s: &Setup, light: BumpLight) -> Vec<u8> {
    let frames = vertex_frames(&s.mesh.positions, &s.mesh.normals, &s.mesh.texcoords, &s.mesh.indices);
    let mut mesh = s.mesh.to_mesh();
    mesh.attributes.texcoords.truncate(1);
    for set in [&frames.p_u, &frames.p_v] {
        mesh.attributes.texcoords.push(Attribute::PerVertex(set.iter().map(|p| [p[0], p[1], p[2], 0.0]).collect()));
    }
    let vertex = EyeSpaceVertex {
        eye_from_object: s.model,
        clip_from_eye: s.projection,
        texcoord_set: 0,
        p_u_set: 1,
        p_v_set: 2,
    };
    let fragment = EyeSpaceBump {
        height: Arc::new(s.heights.clone()),
        sampler: sampler(MinFilter::Linear),
        height_scale: STRENGTH * SIDE,
        light,
        normalize: Normalizer::new(Normalization::Exact, 32).unwrap(),
    };
    render(&scene(vec![mesh], vec![], vec![], vec![program_step(vertex, fragment)]))
}

fn tangent_image(s: &Setup, light: BumpLight, method: Normalization) -> Vec<u8> {
    let vertex = TangentSpaceVertex {
        eye_from_object: s.model,
        clip_from_eye: s.projection,
        light,
        texcoord_set: 0,
        tangent_set: 1,
    };
    let fragment = TangentSpaceBump {
        normal_map: Arc::new(s.normal_map.clone()),
        sampler: sampler(MinFilter::Linear),
        light,
        normalize: Normalizer::new(method, 32).unwrap(),
        view: TangentView::Lit,
    };
    render(&scene(vec![s.mesh.to_mesh()], vec![], vec![], vec![program_step(vertex, fragment)]))
}

fn dot3_image(s: &Setup, light: BumpLight) -> Vec<u8> {
    let base = s.mesh.to_mesh();
    let cube = normalization_cube_map(32, TextureFormat::Rgba8).unwrap();
    let white = Texture::from_rgba_2d(TextureFormat::Rgba8, 1, 1, &[[1.0; 4]]).unwrap();
    let (l, h) = tangent_space_texcoords(&base.attributes, 1, s.model, &light);
    let Attribute::PerVertex(st) = base.attributes.texcoords[0].clone() else { panic!("plane has texcoords") };
    let (diffuse_state, specular_state) = dot3_pass_states(state());
    let (mut meshes, mut programs, mut steps) = (vec![], vec![], vec![]);
    for (vectors, envs, pass_state) in [
        (l, dot3_diffuse_envs(light.ambient).to_vec(), diffuse_state),
        (h, dot3_specular_envs(light.specular, 4), specular_state),
    ] {
        let mut mesh = base.clone();
        mesh.attributes.colors = Attribute::Constant([light.albedo.x, light.albedo.y, light.albedo.z, 1.0]);
        mesh.attributes.texcoords = vec![Attribute::PerVertex(vectors)];
        mesh.attributes.texcoords.extend((1..envs.len()).map(|_| Attribute::PerVertex(st.clone())));
        meshes.push(mesh);
        programs.push(FixedFunction {
            eye_from_object: s.model,
            clip_from_eye: s.projection,
            texture_units: vec![TexCoordUnit::default(); envs.len()],
            ..Default::default()
        });
        let units = envs
            .iter()
            .enumerate()
            .map(|(u, env)| {
                let (texture, sampler) = match u {
                    0 => (0, cube_map_sampler()),
                    1 => (1, sampler(MinFilter::Linear)),
                    _ => (2, sampler(MinFilter::Nearest)),
                };
                Some(SceneTextureUnit { texture, sampler, env: *env, shader: TextureShader::Standard })
            })
            .collect();
        steps.push(Step::Draw {
            mesh: meshes.len() - 1,
            program: programs.len() - 1,
            state: pass_state,
            texturing: Some(SceneTexturing { units, ..Default::default() }),
        });
    }
    render(&scene(meshes, programs, vec![cube, s.normal_map.clone(), white], steps))
}

/// (max, mean over covered pixels, covered pixels) of the per-channel difference in 8-bit units.
fn compare(a: &[u8], b: &[u8]) -> (u8, f64, usize) {
    let (mut max, mut sum, mut n) = (0u8, 0u64, 0usize);
    for (pa, pb) in a.chunks(4).zip(b.chunks(4)) {
        if pa[..3] == [0, 0, 0] && pb[..3] == [0, 0, 0] {
            continue; // background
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

fn lights() -> [(&'static str, BumpLight); 2] {
    let base = BumpLight { ambient: 0.1, shininess: 16.0, ..Default::default() };
    [
        ("infinite", BumpLight { light: Vec4::new(-0.4, 0.5, 0.75, 0.0), local_viewer: false, ..base }),
        ("local", BumpLight { light: Vec4::new(0.5, 0.9, -1.6, 1.0), local_viewer: true, ..base }),
    ]
}

#[test]
fn eye_space_and_tangent_space_bump_mapping_agree() {
    let s = setup();
    println!("agreement on a 2×2 plane, {W}×{H}, 8-bit units (max / mean over the plane's pixels)");
    for (name, light) in lights() {
        let eye = eye_image(&s, light);
        let program = tangent_image(&s, light, Normalization::Exact);
        let dot3 = dot3_image(&s, light);
        let (max_p, mean_p, n) = compare(&eye, &program);
        let (max_d, mean_d, _) = compare(&program, &dot3);
        let (max_e, mean_e, _) = compare(&eye, &dot3);
        println!("  {name:8} eye vs program: max {max_p:3} mean {mean_p:.3}  ({n} px)");
        println!("  {name:8} program vs dot3: max {max_d:3} mean {mean_d:.3}");
        println!("  {name:8} eye vs dot3:     max {max_e:3} mean {mean_e:.3}");
        assert!(n > 10_000, "the plane covers the image ({n} px)");
        // Eye space differentiates bilinear heights; the normal map filters 8-bit unit normals of
        // the same central differences (measured: max 2-3, mean 0.3-0.4): bound max 6, mean 1.
        assert!(mean_p < 1.0 && max_p <= 6, "{name}: eye vs program max {max_p} mean {mean_p}");
        // DOT3: a 32² RGBA8 cube map (≤ 1.3° on L and H), 8-bit normal map, (N·H)^16 by squaring
        // and no clamp of the specular where N·L < 0 differs in f32 rounding only; the highlight's
        // steep flank turns the cube map's angle error into up to 20 units (local light).
        assert!(mean_d < 3.0 && max_d <= 32, "{name}: program vs dot3 max {max_d} mean {mean_d}");
    }
}

#[test]
fn bump_mapping_follows_the_light() {
    // A light from the left and one from the right give images that differ strongly on the bumps.
    let s = setup();
    let [(_, left), _] = lights();
    let right = BumpLight { light: Vec4::new(0.4, 0.5, 0.75, 0.0), ..left };
    let a = tangent_image(&s, left, Normalization::Exact);
    let b = tangent_image(&s, right, Normalization::Exact);
    let (max, mean, _) = compare(&a, &b);
    println!("left vs right light: max {max} mean {mean:.2}");
    assert!(max > 25 && mean > 4.0);
}

#[test]
fn normalization_errors_against_exact() {
    let directions = sphere_directions(4000);
    let lengths: Vec<f32> = (0..13).map(|k| 0.7 + 0.05 * k as f32).collect();
    println!("normalization over 4000 directions × lengths 0.70..1.30 (unit length only in brackets)");
    println!("  {:28} {:>10} {:>10} {:>10} {:>10}", "method", "max angle°", "mean°", "max |len-1|", "mean");
    let row = |label: &str, n: &Normalizer, lens: &[f32]| {
        let e = measure(n, &directions, lens);
        println!(
            "  {label:28} {:10.4} {:10.4} {:10.5} {:10.5}",
            e.max_angle_deg, e.mean_angle_deg, e.max_length_error, e.mean_length_error
        );
        e
    };
    let exact = Normalizer::new(Normalization::Exact, 1).unwrap();
    let e = row("exact", &exact, &lengths);
    assert!(e.max_angle_deg < 0.05 && e.max_length_error < 1e-6);

    let newton = Normalizer::new(Normalization::NewtonRaphson, 1).unwrap();
    let e = row("newton-raphson 1 step", &newton, &lengths);
    let bound = |l: f32| (l - 1.0).powi(2) * (l + 2.0) / 2.0;
    assert!(e.max_angle_deg < 0.05, "Newton keeps the direction");
    let worst = lengths.iter().map(|&l| bound(l)).fold(0.0f32, f32::max);
    assert!((e.max_length_error - worst).abs() < 1e-4, "worst {worst}: {}", e.max_length_error);
    let e1 = row("  [newton at |v| = 1]", &newton, &[1.0]);
    assert!(e1.max_length_error < 1e-6);
    let e95 = row("  [newton at |v| = 0.95]", &newton, &[0.95]);
    assert!((e95.max_length_error - bound(0.95)).abs() < 1e-5);

    let mut previous_angle = f32::INFINITY;
    for size in [8, 16, 32, 64, 128] {
        let n = Normalizer::new(Normalization::CubeMap, size).unwrap();
        let e = row(&format!("cube map {size}² RGBA8"), &n, &lengths);
        // Independent of the length; bilinear between texel centres plus 8-bit rounding.
        assert!(e.max_angle_deg < 200.0 / size as f32 + 0.6, "{size}: {}", e.max_angle_deg);
        assert!(e.max_angle_deg <= previous_angle + 0.05);
        previous_angle = e.max_angle_deg;
        assert!(e.max_length_error < 0.03 + 2.0 / (size * size) as f32, "{size}: {}", e.max_length_error);
    }
    let float = Normalizer {
        method: Normalization::CubeMap,
        cube: Arc::new(normalization_cube_map(32, TextureFormat::Rgba32F).unwrap()),
        sampler: cube_map_sampler(),
    };
    let e = row("cube map 32² RGBA32F", &float, &lengths);
    assert!(e.max_length_error < 0.01);

    // Error map of the +Z face of a 16² RGBA8 cube sampled at 64² directions: print a 8×8 digest.
    let n16 = Normalizer::new(Normalization::CubeMap, 16).unwrap();
    let map = error_map(&n16, 4, 64, 1.0);
    println!("error map, +Z face of the 16² RGBA8 cube (angle in 0.1°, 8×8 of 64² directions, max per block):");
    for bj in 0..8 {
        let line: Vec<String> = (0..8)
            .map(|bi| {
                let m = (0..8)
                    .flat_map(|j| (0..8).map(move |i| (bj * 8 + j) * 64 + bi * 8 + i))
                    .map(|k| map[k].0)
                    .fold(0.0f32, f32::max);
                format!("{:4.0}", m * 10.0)
            })
            .collect();
        println!("  {}", line.join(""));
    }
    assert!(map.iter().all(|(a, l)| a.is_finite() && l.is_finite()));
}

#[test]
fn newton_raphson_is_the_lecture_step() {
    let v = Vec3::new(0.3, 0.4, 0.0); // |v| = 0.5
    let n = newton_raphson(v);
    assert!((n.length() - 0.5 * (3.0 - 0.25) / 2.0).abs() < 1e-6);
    assert!(angle_between(n, v) < 1e-4);
}

fn frame_statistics(label: &str, mut mesh: TriangleMesh) -> (f32, f32, f32, f32) {
    mesh.tangents = None;
    generate_tangents(&mut mesh).unwrap();
    let mikk = mesh.tangents.clone().unwrap();
    let lecture = vertex_frames(&mesh.positions, &mesh.normals, &mesh.texcoords, &mesh.indices);
    let mut angles: Vec<f32> = Vec::new();
    let mut handedness_agree = 0;
    for (i, (a, b)) in lecture.tangents.iter().zip(&mikk).enumerate() {
        let ta = Vec3::new(a[0], a[1], a[2]);
        let tb = Vec3::new(b[0], b[1], b[2]);
        angles.push(angle_between(ta, tb).to_degrees());
        if a[3] == b[3] {
            handedness_agree += 1;
        }
        let _ = i;
    }
    let mut sorted = angles.clone();
    sorted.sort_by(f32::total_cmp);
    let mean = angles.iter().sum::<f32>() / angles.len() as f32;
    let p99 = sorted[(sorted.len() * 99) / 100];
    let median = sorted[sorted.len() / 2];
    let max = *sorted.last().unwrap();
    println!(
        "  {label:28} {} vertices: T angle mean {mean:.4}° median {median:.4}° p99 {p99:.4}° max {max:.3}°, \
         handedness agrees {handedness_agree}/{}",
        angles.len(),
        angles.len()
    );
    assert_eq!(handedness_agree, angles.len(), "{label}: handedness");
    (mean, median, p99, max)
}

#[test]
fn lecture_frame_against_mikktspace() {
    println!("lecture frame (T = P_u/|P_u| area-weighted per vertex, B = N × T) vs MikkTSpace:");
    let (mean, _, p99, _) = frame_statistics("torus 1, 0.4, 48×24", torus_seamed(1.0, 0.4, 48, 24, 1.0, 1.0));
    assert!(mean < 0.5 && p99 < 2.0);
    let (mean, median, _, _) = frame_statistics("uv sphere r=1 48×24", uv_sphere(1.0, 48, 24));
    assert!(mean < 2.0 && median < 0.5);
    let (_, _, _, max) = frame_statistics("plane 2×2, 4 segments", plane(2.0, 2.0, 4));
    assert!(max < 0.01);
}

#[test]
fn r_maps_both_directions() {
    let frame = Frame::from_tangent(Vec3::new(0.0, 0.0, 2.0), [1.0, 0.2, 0.3, -1.0]).unwrap();
    for v in [Vec3::X, Vec3::new(0.3, -0.7, 0.2), Vec3::new(-2.0, 1.0, 5.0)] {
        let back = frame.to_object(frame.to_tangent(v));
        assert!((back - v).length() < 1e-5);
        let forth = frame.to_tangent(frame.to_object(v));
        assert!((forth - v).length() < 1e-5);
    }
    // R's columns are T, B, N; with w = −1, B = −(N × T).
    assert!((frame.to_object(Vec3::Z) - Vec3::Z).length() < 1e-6);
    assert!((frame.b - -(frame.n.cross(frame.t))).length() < 1e-6);
    // A triangle in the xy plane with s along x and t along y: P_u = x, P_v = y, frame = identity.
    let f = triangle_frame(
        [Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 4.0, 0.0)],
        [Vec2::ZERO, Vec2::new(1.0, 0.0), Vec2::new(0.0, 1.0)],
    )
    .unwrap();
    assert!((f.p_u - Vec3::new(2.0, 0.0, 0.0)).length() < 1e-6 && (f.p_v - Vec3::new(0.0, 4.0, 0.0)).length() < 1e-6);
    assert!((f.frame.b - Vec3::Y).length() < 1e-6 && f.handedness == 1.0);
    // Degenerate or non-finite input gives None, not a panic.
    assert!(triangle_frame([Vec3::ZERO; 3], [Vec2::ZERO; 3]).is_none());
    assert!(Frame::from_tangent(Vec3::Z, [0.0, 0.0, 1.0, 1.0]).is_none());
    assert!(Frame::from_tangent(Vec3::Z, [f32::NAN, 0.0, 0.0, 1.0]).is_none());
    // The per-vertex vectors of the fast algorithm are unit and in the frame.
    let (l, h) = vertex_tangent_vectors(
        Mat4::IDENTITY,
        &BumpLight::default(),
        [0.0, 0.0, -3.0, 1.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0, 1.0],
    );
    assert!((l.length() - 1.0).abs() < 1e-5 && (h.length() - 1.0).abs() < 1e-5);
}
