//! Projected textures and shade-first, measured: texgen into light space against an f64 projection, nothing projected behind the projector, the projected checker's cells where the f64 projection puts them, the shadow map's dark where the sphere hides the projector, and shade-first against image-space shading with the triangle counts of uniform and adaptive tessellation.

use std::collections::HashMap;

use glam::{DVec3, DVec4, Mat4, Vec3, Vec4};
use softgpu::{
    ClearCommand, ColorFormat, DepthFormat, Framebuffer, FramebufferDescriptor, MagFilter, MinFilter, Renderer,
    SamplerState, ShadedVertex, TexEnv, TexEnvMode, Texture, TextureFormat, TextureShader, VertexAttributes,
    VertexProgram, WrapMode, TEXCOORD_VARYINGS,
};
use softgpu_scene::builtin::builtin;
use softgpu_scene::builtins::projection::{
    overview_camera, projector_camera, projector_scene, scene_projector, shade_first_scene_with, shade_first_setup,
    Camera, ProjectorSetup,
};
use softgpu_scene::{Mesh, Scene, SceneTextureUnit, SceneTexturing, Step};
use softgpu_techniques::projector::{slide_sampler, Projector, ProjectorCoords, ProjectorError};
use softgpu_techniques::shade_first::{
    tessellate_adaptive, tessellate_uniform, ParametricSurface, Tessellation, TessellationError, Torus,
};

/// The projector's (s, t, r, q) of world point `p`, written out from its parameters in f64:
/// the look-at frame, GL's perspective, then the bias ½·x + ½·w.
fn light_coords(projector: &Projector, p: DVec3) -> [f64; 4] {
    let (position, target, up) = (projector.position.as_dvec3(), projector.target.as_dvec3(), projector.up.as_dvec3());
    let f = (target - position).normalize();
    let s = f.cross(up).normalize();
    let u = s.cross(f);
    let d = p - position;
    let (xl, yl, zl) = (s.dot(d), u.dot(d), -f.dot(d));
    let cot = 1.0 / ((projector.fov_y_degrees as f64).to_radians() * 0.5).tan();
    let (n, fa) = (projector.near as f64, projector.far as f64);
    let xc = cot / projector.aspect as f64 * xl;
    let yc = cot * yl;
    let zc = (fa + n) / (n - fa) * zl + 2.0 * fa * n / (n - fa);
    let wc = -zl;
    [0.5 * xc + 0.5 * wc, 0.5 * yc + 0.5 * wc, 0.5 * zc + 0.5 * wc, wc]
}

/// World from window (pixel centre x + ½, y + ½, GL rows bottom-up, depth in [0, 1]) for `camera`.
fn unproject(camera: &Camera, width: u32, height: u32, x: u32, y: u32, depth: f64) -> DVec3 {
    let inverse = (camera.clip_from_eye.as_dmat4() * camera.eye_from_world.as_dmat4()).inverse();
    let ndc = DVec4::new(
        2.0 * (x as f64 + 0.5) / width as f64 - 1.0,
        2.0 * (y as f64 + 0.5) / height as f64 - 1.0,
        2.0 * depth - 1.0,
        1.0,
    );
    let p = inverse * ndc;
    p.truncate() / p.w
}

fn render(scene: &Scene) -> Framebuffer {
    let renderer = Renderer::new(2).expect("renderer");
    scene.render(&renderer).expect("render").0
}

fn test_projector() -> Projector {
    Projector {
        position: Vec3::new(1.0, 3.0, 2.0),
        target: Vec3::new(-0.5, 0.0, -1.0),
        up: Vec3::Y,
        fov_y_degrees: 40.0,
        aspect: 1.5,
        near: 0.5,
        far: 20.0,
    }
}

#[test]
fn texgen_into_light_space_matches_an_f64_projection_per_vertex_and_per_pixel() {
    let projector = test_projector();
    let camera_view = Mat4::look_at_rh(Vec3::new(0.0, 2.5, 5.0), Vec3::new(0.0, 0.0, -0.5), Vec3::Y);
    // Per vertex: both GL forms, under a model matrix of its own (which must cancel).
    let world_from_object = Mat4::from_translation(Vec3::new(0.3, -0.2, 0.1)) * Mat4::from_rotation_y(0.7);
    let program = softgpu::FixedFunction {
        eye_from_object: camera_view * world_from_object,
        clip_from_eye: Mat4::IDENTITY,
        texture_units: vec![
            projector.texgen(camera_view, ProjectorCoords::TexgenPlanes),
            projector.texgen(camera_view, ProjectorCoords::TextureMatrix),
        ],
        ..Default::default()
    };
    let objects: Vec<[f32; 4]> = (0..64)
        .map(|k| {
            let (i, j) = ((k % 8) as f32, (k / 8) as f32);
            [i * 0.4 - 1.4, (i * j * 0.37) % 1.3, j * 0.45 - 1.8, 1.0]
        })
        .collect();
    let attributes = VertexAttributes::from_positions(objects.clone());
    let mut max_error = [0.0f64; 2];
    for (index, object) in objects.iter().enumerate() {
        let mut out = ShadedVertex::default();
        program.shade(&attributes, index, &mut out);
        let world = (world_from_object * Vec4::from_array(*object)).truncate().as_dvec3();
        let expected = light_coords(&projector, world);
        for (form, error) in max_error.iter_mut().enumerate() {
            let base = TEXCOORD_VARYINGS + 4 * form;
            for (got, want) in out.varyings[base..base + 4].iter().zip(expected) {
                *error = error.max((*got as f64 - want).abs());
            }
        }
    }
    println!(
        "texgen per vertex, 64 points: max |(s,t,r,q) - f64| = {:.2e} (texgen planes), {:.2e} (texture matrix)",
        max_error[0], max_error[1]
    );
    assert!(max_error[0] < 1e-4 && max_error[1] < 1e-4, "{max_error:?}");

    // Per pixel: a floor drawn with the projector's coordinates on a float ramp (texel centre
    // values, bilinear: the sample is (s/q, t/q) itself) into a float target.
    let (w, h) = (160u32, 120u32);
    let camera = Camera {
        eye: Vec3::new(0.0, 2.5, 5.0),
        eye_from_world: camera_view,
        clip_from_eye: Mat4::perspective_rh_gl(50f32.to_radians(), w as f32 / h as f32, 0.1, 50.0),
    };
    let n = 64u32;
    let ramp: Vec<[f32; 4]> =
        (0..n * n).map(|k| [((k % n) as f32 + 0.5) / n as f32, ((k / n) as f32 + 0.5) / n as f32, 0.0, 1.0]).collect();
    let ramp = Texture::from_rgba_2d(TextureFormat::Rgba32F, n, n, &ramp).unwrap();
    let floor = [[-6.0, 0.0, 6.0, 1.0], [6.0, 0.0, 6.0, 1.0], [6.0, 0.0, -8.0, 1.0], [-6.0, 0.0, -8.0, 1.0]];
    let mut scene = Scene {
        name: "texgen ramp".into(),
        description: String::new(),
        framebuffer: FramebufferDescriptor {
            width: w,
            height: h,
            color: Some(ColorFormat::Rgba32F),
            depth: Some(DepthFormat::D24),
            stencil_bits: 0,
        },
        meshes: vec![Mesh {
            attributes: VertexAttributes::from_positions(floor.to_vec()),
            indices: Some(vec![0, 1, 2, 0, 2, 3]),
            topology: softgpu::Topology::TriangleList,
        }],
        programs: vec![softgpu::FixedFunction {
            eye_from_object: camera.eye_from_world,
            clip_from_eye: camera.clip_from_eye,
            texture_units: vec![projector.texgen(camera.eye_from_world, ProjectorCoords::TexgenPlanes)],
            ..Default::default()
        }],
        textures: vec![ramp],
        steps: vec![Step::Clear(ClearCommand { color: Some([-1.0; 4]), depth: Some(1.0), ..Default::default() })],
    };
    let sampler = SamplerState {
        wrap_s: WrapMode::ClampToEdge,
        wrap_t: WrapMode::ClampToEdge,
        min_filter: MinFilter::Linear,
        mag_filter: MagFilter::Linear,
        ..Default::default()
    };
    let unit = SceneTextureUnit {
        texture: 0,
        sampler,
        env: TexEnv { mode: TexEnvMode::Replace, ..Default::default() },
        shader: TextureShader::Standard,
    };
    scene.steps.push(Step::Draw {
        mesh: 0,
        program: 0,
        state: softgpu::RenderState::default(),
        texturing: Some(SceneTexturing { units: vec![Some(unit)], ..Default::default() }),
    });
    let target = render(&scene);
    let colors = target.read_rgba_f32_bottom_up().unwrap();
    let inverse = (camera.clip_from_eye.as_dmat4() * camera.eye_from_world.as_dmat4()).inverse();
    let (mut checked, mut worst) = (0, 0.0f64);
    let mut worst_pixel = (0, 0);
    for y in 0..h {
        for x in 0..w {
            // The pixel's ray meets the floor y = 0 at the f64 point P.
            let at = |z: f64| {
                let ndc = DVec4::new(
                    2.0 * (x as f64 + 0.5) / w as f64 - 1.0,
                    2.0 * (y as f64 + 0.5) / h as f64 - 1.0,
                    z,
                    1.0,
                );
                let p = inverse * ndc;
                p.truncate() / p.w
            };
            let (a, b) = (at(-1.0), at(1.0));
            if (a.y > 0.0) == (b.y > 0.0) {
                continue;
            }
            let p = a + (b - a) * (a.y / (a.y - b.y));
            let [s, t, _, q] = light_coords(&projector, p);
            let (s, t) = (s / q, t / q);
            let margin = 1.0 / n as f64;
            if q <= 0.0 || !(margin..1.0 - margin).contains(&s) || !(margin..1.0 - margin).contains(&t) {
                continue;
            }
            let c = colors[(y * w + x) as usize];
            let error = (c[0] as f64 - s).abs().max((c[1] as f64 - t).abs());
            checked += 1;
            if error > worst {
                worst = error;
                worst_pixel = (x, y);
            }
        }
    }
    println!("texgen per pixel: {checked} floor pixels inside the slide, max |(s/q, t/q) - f64| = {worst:.2e} at {worst_pixel:?}");
    assert!(checked > 2000, "{checked}");
    assert!(worst < 2e-3, "{worst} at {worst_pixel:?}");
}

/// Luminance-free "lit" test: any channel above `level` / 255.
fn lit(c: [f32; 4], level: f32) -> bool {
    c[..3].iter().any(|&v| v > level / 255.0)
}

/// World points of the covered pixels (`None` where the depth is the clear value).
fn world_points(target: &Framebuffer, camera: &Camera) -> Vec<Option<DVec3>> {
    let (w, h) = (target.width(), target.height());
    let depth = target.read_depth_bottom_up().unwrap();
    (0..w * h)
        .map(|k| {
            let d = depth[k as usize];
            (d < 1.0).then(|| unproject(camera, w, h, k % w, k / w, d))
        })
        .collect()
}

#[test]
fn nothing_is_projected_behind_the_projector() {
    let (w, h) = (320, 180);
    let camera = overview_camera(w, h);
    let projector = scene_projector();
    // The built-in lamp is a spot light whose cone already darkens what lies behind; a point lamp
    // leaves the q gate as the only guard.
    let setup = |gated, spot| ProjectorSetup {
        gated,
        spot,
        base_pass: false,
        camera,
        ..ProjectorSetup::builtin(false, w, h).unwrap()
    };
    let renders: Vec<Vec<[f32; 4]>> = [(true, false), (false, false), (true, true), (false, true)]
        .iter()
        .map(|&(gated, spot)| {
            render(&projector_scene(w, h, &setup(gated, spot)).unwrap()).read_rgba_f32_bottom_up().unwrap()
        })
        .collect();
    let depth_target = render(&projector_scene(w, h, &setup(true, true)).unwrap());
    let points = world_points(&depth_target, &camera);
    let (mut behind, mut behind_lit, mut front_lit) = (0, [0usize; 4], 0);
    for (k, p) in points.iter().enumerate() {
        let Some(p) = p else { continue };
        let q = light_coords(&projector, *p)[3];
        if q < -0.05 {
            behind += 1;
            for (count, image) in behind_lit.iter_mut().zip(&renders) {
                *count += usize::from(lit(image[k], 0.0));
            }
        } else if q > projector.near as f64 {
            front_lit += usize::from(lit(renders[0][k], 8.0));
        }
    }
    println!(
        "behind the projector (q < -0.05): {behind} pixels; lit with a point lamp: gated {}, ungated \
         (back-projection) {}; with the spot lamp: gated {}, ungated {}; lit in front (point lamp, gated): {front_lit}",
        behind_lit[0], behind_lit[1], behind_lit[2], behind_lit[3]
    );
    assert!(behind > 5000, "{behind}");
    assert_eq!(behind_lit[0], 0);
    assert_eq!(behind_lit[2], 0);
    assert!(behind_lit[1] > 200, "the ungated point lamp should back-project: {}", behind_lit[1]);
    assert!(front_lit > 2000, "{front_lit}");
}

/// A black-and-white 8 × 6 checker slide on 256 × 192 texels, or all white.
fn binary_slide(white: bool) -> Texture {
    let (w, h) = (256u32, 192u32);
    let texels: Vec<[f32; 4]> = (0..w * h)
        .map(|k| {
            let (i, j) = (k % w / 32, k / w / 32);
            if white || (i + j) % 2 == 1 {
                [1.0; 4]
            } else {
                [0.0, 0.0, 0.0, 1.0]
            }
        })
        .collect();
    Texture::from_rgba_2d(TextureFormat::Rgba8, w, h, &texels).unwrap()
}

#[test]
fn the_projected_checker_lands_where_the_f64_projection_says() {
    let (w, h) = (320u32, 180u32);
    let camera = projector_camera(w, h);
    let projector = scene_projector();
    let nearest = slide_sampler(MagFilter::Nearest, MinFilter::Nearest);
    let setup = |white| ProjectorSetup {
        shadowed: false,
        gated: true,
        base_pass: false,
        spot: true,
        slide: binary_slide(white),
        slide_sampler: nearest,
        camera,
    };
    let checker = render(&projector_scene(w, h, &setup(false)).unwrap());
    let white = render(&projector_scene(w, h, &setup(true)).unwrap());
    let points = world_points(&checker, &camera);
    // The f64 cell of each pixel: Some(white?) inside the slide, None outside or uncovered.
    let cells: Vec<Option<(i64, i64)>> = points
        .iter()
        .map(|p| {
            let [s, t, _, q] = light_coords(&projector, (*p)?);
            let (s, t) = (s / q, t / q);
            (q > projector.near as f64 && (0.0..1.0).contains(&s) && (0.0..1.0).contains(&t))
                .then(|| ((s * 8.0).floor() as i64, (t * 6.0).floor() as i64))
        })
        .collect();
    let (c, l) = (checker.read_rgba_f32_bottom_up().unwrap(), white.read_rgba_f32_bottom_up().unwrap());
    let (mut inside, mut edges, mut mismatches) = (0, 0, 0);
    let mut first = None;
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let k = (y * w + x) as usize;
            let Some(cell) = cells[k] else { continue };
            if !lit(l[k], 16.0) {
                continue;
            }
            inside += 1;
            let neighbours = [k - 1, k + 1, k - w as usize, k + w as usize];
            if neighbours.iter().any(|&n| cells[n] != Some(cell)) {
                edges += 1;
                continue;
            }
            let expect_white = (cell.0 + cell.1) % 2 == 1;
            let ok = if expect_white {
                (0..3).all(|ch| (c[k][ch] - l[k][ch]).abs() <= 1.0 / 255.0)
            } else {
                !lit(c[k], 0.0)
            };
            if !ok {
                mismatches += 1;
                first.get_or_insert((x, y, cell, c[k], l[k]));
            }
        }
    }
    println!(
        "projected checker: {inside} lit pixels inside the slide, {edges} within a pixel of an f64 cell edge (skipped), \
         {mismatches} of the rest in the wrong cell"
    );
    assert!(inside > 3000, "{inside}");
    assert_eq!(mismatches, 0, "first: {first:?}");
}

#[test]
fn the_projector_shadow_map_darkens_what_the_sphere_hides() {
    let (w, h) = (320u32, 180u32);
    let camera = projector_camera(w, h);
    let projector = scene_projector();
    let setup =
        |shadowed| ProjectorSetup { shadowed, base_pass: false, ..ProjectorSetup::builtin(false, w, h).unwrap() };
    let shadowed = render(&projector_scene(w, h, &setup(true)).unwrap());
    let plain = render(&projector_scene(w, h, &setup(false)).unwrap());
    let points = world_points(&shadowed, &camera);
    let (a, b) = (shadowed.read_rgba_f32_bottom_up().unwrap(), plain.read_rgba_f32_bottom_up().unwrap());
    // The sphere of the projector scenes: centre (-1.6, 1.15, -1.4), radius 0.55.
    let (centre, radius) = (DVec3::new(-1.6, 1.15, -1.4), 0.55);
    let light = projector.position.as_dvec3();
    let (mut hidden, mut hidden_dark, mut hidden_lit_without) = (0, 0, 0);
    for (k, p) in points.iter().enumerate() {
        let Some(p) = p else { continue };
        if (*p - centre).length() < radius + 0.05 {
            continue; // the sphere itself
        }
        // Does the segment from P to the projector pass well inside the sphere?
        let d = light - *p;
        let t = ((centre - *p).dot(d) / d.length_squared()).clamp(0.0, 1.0);
        if (*p + d * t - centre).length() > 0.8 * radius {
            continue;
        }
        hidden += 1;
        hidden_dark += usize::from(!lit(a[k], 2.0));
        hidden_lit_without += usize::from(lit(b[k], 8.0));
    }
    println!(
        "shadow map: {hidden} pixels whose f64 segment to the projector passes inside the sphere; dark with the \
         map: {hidden_dark}; lit without it: {hidden_lit_without}"
    );
    assert!(hidden > 300, "{hidden}");
    assert_eq!(hidden_dark, hidden);
    assert!(hidden_lit_without * 2 > hidden, "{hidden_lit_without} of {hidden}");
}

/// Every undirected edge of a closed tessellation, welded by position, is used by exactly two
/// triangles, once each way (no T-junction cracks).
fn is_closed(t: &Tessellation) -> bool {
    let mut id: HashMap<[u32; 3], u32> = HashMap::new();
    let weld: Vec<u32> = t
        .attributes
        .positions
        .iter()
        .map(|p| {
            let key = [p[0].to_bits(), p[1].to_bits(), p[2].to_bits()];
            let n = id.len() as u32;
            *id.entry(key).or_insert(n)
        })
        .collect();
    let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
    for tri in t.indices.chunks(3) {
        for k in 0..3 {
            let (a, b) = (weld[tri[k] as usize], weld[tri[(k + 1) % 3] as usize]);
            *directed.entry((a, b)).or_default() += 1;
        }
    }
    directed.iter().all(|(&(a, b), &n)| n == 1 && directed.get(&(b, a)) == Some(&1))
}

/// Longest projected edge (pixels) of the triangles wholly in front of the camera and touching the viewport.
fn longest_visible_edge(t: &Tessellation, clip_from_object: Mat4, w: u32, h: u32) -> f32 {
    let window: Vec<Option<glam::Vec2>> = t
        .attributes
        .positions
        .iter()
        .map(|p| {
            let c = clip_from_object * Vec4::from_array(*p);
            (c.w > 1e-3)
                .then(|| glam::Vec2::new((c.x / c.w + 1.0) * 0.5 * w as f32, (c.y / c.w + 1.0) * 0.5 * h as f32))
        })
        .collect();
    let mut longest = 0.0f32;
    for tri in t.indices.chunks(3) {
        let Some(v) = tri.iter().map(|&i| window[i as usize]).collect::<Option<Vec<_>>>() else { continue };
        let on_screen = v.iter().any(|p| (0.0..w as f32).contains(&p.x) && (0.0..h as f32).contains(&p.y));
        if !on_screen {
            continue;
        }
        for k in 0..3 {
            longest = longest.max(v[k].distance(v[(k + 1) % 3]));
        }
    }
    longest
}

#[test]
fn shade_first_matches_image_space_shading_and_adaptive_tessellation_saves_triangles() {
    let (w, h) = (320u32, 180u32);
    let setup = shade_first_setup(w, h);
    let adaptive = setup.tessellation().unwrap();
    let uniform = tessellate_uniform(&setup.torus, adaptive.levels);
    let clip_from_object = setup.adaptive.clip_from_object;
    let (la, lu) = (
        longest_visible_edge(&adaptive, clip_from_object, w, h),
        longest_visible_edge(&uniform, clip_from_object, w, h),
    );
    println!(
        "tessellation at most {} px per cell line: uniform 2^{} x 2^{} = {} triangles (longest visible edge {lu:.1} px), \
         adaptive {} cells = {} triangles (longest visible edge {la:.1} px)",
        setup.adaptive.max_edge_pixels,
        adaptive.levels[0],
        adaptive.levels[1],
        uniform.triangle_count(),
        adaptive.cells,
        adaptive.triangle_count()
    );
    assert!(is_closed(&adaptive), "the adaptive tessellation has cracks");
    assert!(is_closed(&uniform));
    assert!(adaptive.triangle_count() * 2 < uniform.triangle_count());
    // A leaf's u and v lines are at most max_edge_pixels on screen, so a triangle's diagonal is at
    // most their sum (sheared cells near the silhouette come close to it).
    assert!(la <= setup.adaptive.max_edge_pixels * 2.0, "{la}");

    let render_builtin = |name: &str| {
        let scene = builtin(name, Some((w, h))).unwrap();
        let target = render(&scene);
        (target.read_rgba8_top_down().unwrap(), target.read_depth_raw_bottom_up().unwrap())
    };
    let (first, first_depth) = render_builtin("shade-first");
    let (reference, reference_depth) = render_builtin("shade-first-reference");
    let (mut covered, mut coverage_differs) = (0usize, 0usize);
    let mut sum = [0u64; 3];
    let mut max = [0u8; 3];
    let mut over_8 = 0usize;
    // Coverage from the depth buffers (the same pixels either way: bottom-up rows, flipped).
    let background = |depth: &[u32], k: usize| {
        let (x, y) = (k % w as usize, h as usize - 1 - k / w as usize);
        depth[y * w as usize + x] == (1 << 24) - 1
    };
    for (k, (a, b)) in first.chunks(4).zip(reference.chunks(4)).enumerate() {
        let (ba, bb) = (background(&first_depth, k), background(&reference_depth, k));
        if ba != bb {
            coverage_differs += 1;
        }
        if ba && bb {
            continue;
        }
        covered += 1;
        let mut worst = 0;
        for c in 0..3 {
            let d = a[c].abs_diff(b[c]);
            sum[c] += d as u64;
            max[c] = max[c].max(d);
            worst = worst.max(d);
        }
        over_8 += usize::from(worst > 8);
    }
    let mean: Vec<String> = sum.iter().map(|s| format!("{:.3}", *s as f64 / covered as f64)).collect();
    println!(
        "shade-first vs image-space reference over {covered} torus pixels ({}x{} shaded texture): mean |diff| per \
         channel (R, G, B) = {mean:?} /255, max = {max:?} /255, {over_8} pixels over 8/255, {coverage_differs} \
         pixels covered by one only",
        setup.texture_size.0, setup.texture_size.1
    );
    assert!(covered > 10_000, "{covered}");
    assert_eq!(coverage_differs, 0);
    // Tolerance: mean below 0.5/255 in every channel, no pixel more than 12/255 off.
    for c in 0..3 {
        assert!((sum[c] as f64 / covered as f64) < 0.5, "channel {c}: mean {}", sum[c] as f64 / covered as f64);
        assert!(max[c] <= 12, "channel {c}: max {}", max[c]);
    }
}

#[test]
fn bad_projectors_and_tessellation_targets_are_errors() {
    let good = test_projector();
    assert_eq!(good.validate(), Ok(()));
    assert_eq!(Projector { fov_y_degrees: 0.0, ..good }.validate(), Err(ProjectorError::FieldOfView(0.0)));
    assert_eq!(
        Projector { aspect: f32::NAN, ..good }.validate().map_err(|e| matches!(e, ProjectorError::Aspect(_))),
        Err(true)
    );
    assert_eq!(
        Projector { near: 2.0, far: 1.0, ..good }.validate(),
        Err(ProjectorError::DepthRange { near: 2.0, far: 1.0 })
    );
    assert!(matches!(Projector { target: good.position, ..good }.validate(), Err(ProjectorError::View { .. })));
    let looking_up = Projector { target: good.position + Vec3::Y, ..good };
    assert!(matches!(looking_up.validate(), Err(ProjectorError::View { .. })));
    let message = Projector { near: 0.0, ..good }.validate().unwrap_err().to_string();
    assert!(message.contains("near 0"), "{message}");

    let setup = shade_first_setup(320, 180);
    for bad in [0.0, -1.0, f32::NAN] {
        let target = softgpu_techniques::shade_first::AdaptiveTarget { max_edge_pixels: bad, ..setup.adaptive };
        assert!(matches!(tessellate_adaptive(&setup.torus, &target), Err(TessellationError::EdgeLength(_))));
    }
    let target = softgpu_techniques::shade_first::AdaptiveTarget { viewport: (0, 180), ..setup.adaptive };
    assert_eq!(tessellate_adaptive(&setup.torus, &target), Err(TessellationError::Viewport(0, 180)));
}

#[test]
fn the_torus_faces_outwards_and_uniform_grids_have_two_triangles_a_cell() {
    let torus = Torus { major: 1.0, minor: 0.4 };
    let h = 1e-3f32;
    for &(u, v) in &[(0.1f32, 0.2f32), (0.4, 0.7), (0.8, 0.55), (0.65, 0.05)] {
        let pu = (torus.point(u + h, v) - torus.point(u - h, v)) / (2.0 * h);
        let pv = (torus.point(u, v + h) - torus.point(u, v - h)) / (2.0 * h);
        let n = torus.normal(u, v);
        assert!(pu.cross(pv).normalize().dot(n) > 0.999, "{u},{v}");
        assert!((n.length() - 1.0).abs() < 1e-5);
    }
    let grid = tessellate_uniform(&torus, [4, 3]);
    assert_eq!(grid.cells, 128);
    assert_eq!(grid.triangle_count(), 256);
    // (16 + 1) × (8 + 1) vertices: the seams carry their own texture coordinates.
    assert_eq!(grid.attributes.positions.len(), 17 * 9);
    assert!(is_closed(&grid));
}

/// Mean and largest per-channel difference (in 8-bit steps) between two renders over the pixels
/// either covers (depth below the clear value).
fn torus_difference(a: &Framebuffer, b: &Framebuffer) -> (f64, u8) {
    let (ca, cb) = (a.read_rgba8_top_down().unwrap(), b.read_rgba8_top_down().unwrap());
    let (da, db) = (a.read_depth_raw_bottom_up().unwrap(), b.read_depth_raw_bottom_up().unwrap());
    let (w, h) = (a.width() as usize, a.height() as usize);
    let (mut sum, mut n, mut max) = (0u64, 0u64, 0u8);
    for k in 0..w * h {
        let bottom_up = (h - 1 - k / w) * w + k % w;
        if da[bottom_up] == (1 << 24) - 1 && db[bottom_up] == (1 << 24) - 1 {
            continue;
        }
        for c in 0..3 {
            let d = ca[4 * k + c].abs_diff(cb[4 * k + c]);
            sum += d as u64;
            max = max.max(d);
            n += 1;
        }
    }
    (sum as f64 / n.max(1) as f64, max)
}

#[test]
fn shade_first_converges_to_the_reference_as_the_shaded_texture_grows() {
    let (w, h) = (320u32, 180u32);
    let base = shade_first_setup(w, h);
    let reference = render(&shade_first_scene_with(w, h, true, &base).unwrap());
    let mut means = Vec::new();
    for size in [(128u32, 32u32), (256, 64), (512, 128), (1024, 256), (2048, 512)] {
        let setup = softgpu_scene::builtins::projection::ShadeFirstSetup { texture_size: size, ..base };
        let first = render(&shade_first_scene_with(w, h, false, &setup).unwrap());
        let (mean, max) = torus_difference(&first, &reference);
        println!("shade-first with a {}x{} shaded texture: mean |diff| {mean:.3} /255, max {max} /255", size.0, size.1);
        means.push(mean);
    }
    // Resampling a coarse shaded texture blurs the pattern and the highlight; the difference
    // falls as the texture grows.
    assert!(means.windows(2).all(|m| m[0] > m[1]), "{means:?}");
    assert!(means[0] > 10.0 * means[4], "{means:?}");
}
