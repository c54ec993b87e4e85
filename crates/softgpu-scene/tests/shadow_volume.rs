//! Shadow volumes: the geometry (caps, sides, closedness) and the stencil passes rendered by softgpu against an analytic ray cast.

use std::collections::HashMap;

use glam::{DMat4, DVec3, DVec4, Mat4, Vec3, Vec4};
use softgpu::{
    ClearCommand, ColorMask, Command, CompareFunction, Draw, FixedFunction, FragmentStage, Framebuffer,
    FramebufferDescriptor, Light, LightingState, Material, RenderState, Renderer, VertexAttributes,
};
use softgpu_scene::mesh_tools::{self, MeshError, TriangleMesh};
use softgpu_scene::shadow_volume::{
    infinite_perspective, shadow_volume, unshadowed_stencil, zfail_stencil_state, zpass_stencil_state, OpenEdges,
    ShadowVolume,
};

const CUBE_CENTRE: [f32; 3] = [0.0, 1.5, 0.0];
const CUBE_SIZE: f32 = 1.0;
const GROUND_HALF: f32 = 12.0;

fn translated(mut mesh: TriangleMesh, offset: [f32; 3]) -> TriangleMesh {
    for p in &mut mesh.positions {
        for k in 0..3 {
            p[k] += offset[k];
        }
    }
    mesh
}

fn triangles(volume: &ShadowVolume) -> Vec<[[f32; 4]; 3]> {
    let p = &volume.mesh.attributes.positions;
    volume.mesh.indices.as_ref().unwrap().chunks(3).map(|t| [0, 1, 2].map(|k| p[t[k] as usize])).collect()
}

/// Every directed edge (by exact homogeneous position) is matched by its reverse, once.
fn assert_closed(volume: &ShadowVolume) {
    let key = |p: [f32; 4]| p.map(|c| if c == 0.0 { 0 } else { c.to_bits() });
    let mut directed: HashMap<([u32; 4], [u32; 4]), i32> = HashMap::new();
    for t in triangles(volume) {
        for k in 0..3 {
            *directed.entry((key(t[k]), key(t[(k + 1) % 3]))).or_default() += 1;
        }
    }
    for (&(a, b), &n) in &directed {
        let back = directed.get(&(b, a)).copied().unwrap_or(0);
        assert_eq!(n, back, "edge {a:?} → {b:?} used {n} times, reverse {back} times");
    }
}

#[derive(Debug, Default, PartialEq)]
struct Kinds {
    finite: usize,
    infinite: usize,
    mixed: usize,
}

fn kinds(volume: &ShadowVolume) -> Kinds {
    let mut k = Kinds::default();
    for t in triangles(volume) {
        for p in t {
            assert!(p.iter().all(|c| c.is_finite()), "non-finite vertex {p:?}");
            assert!(p[3] == 1.0 || (p[3] == 0.0 && p[..3] != [0.0; 3]), "vertex {p:?} neither finite nor at infinity");
        }
        match t.iter().filter(|p| p[3] == 0.0).count() {
            0 => k.finite += 1,
            3 => k.infinite += 1,
            _ => k.mixed += 1,
        }
    }
    k
}

#[test]
fn closed_cube_volume_for_a_point_light() {
    let cube = mesh_tools::cube(1.0);
    // Above and to the +x, +z side: the top, +x and +z faces are lit, the silhouette a hexagon.
    let light = [2.0, 4.0, 1.5, 1.0];
    let volume = shadow_volume(&cube.positions, &cube.indices, light, OpenEdges::Error, "cube").unwrap();
    assert_eq!((volume.near_cap, volume.far_cap, volume.silhouette_edges, volume.sides), (6, 6, 6, 12));
    assert_eq!(volume.triangle_count(), volume.mesh.indices.as_ref().unwrap().len() / 3);
    assert_eq!(kinds(&volume), Kinds { finite: 6, infinite: 6, mixed: 12 });
    assert_closed(&volume);
    // Welded: 7 lit-side corners on the occluder, each once at infinity.
    assert_eq!(volume.mesh.attributes.positions.len(), 14);
    // The near cap faces the light (CCW seen from it), the far cap faces away from it.
    let tris = triangles(&volume);
    let l = Vec3::new(light[0], light[1], light[2]);
    for t in &tris[..6] {
        let [a, b, c] = t.map(|p| Vec3::new(p[0], p[1], p[2]));
        assert!((b - a).cross(c - a).dot(l - a) > 0.0);
    }
    for t in &tris[6..12] {
        // Directions from the light: the far cap's normal points along them (away from the light).
        let [a, b, c] = t.map(|p| Vec3::new(p[0], p[1], p[2]));
        assert!((b - a).cross(c - a).dot(a + b + c) > 0.0);
    }
    // Silhouette mode on a closed mesh is the same volume.
    let same = shadow_volume(&cube.positions, &cube.indices, light, OpenEdges::Silhouette, "cube").unwrap();
    assert_eq!(same, volume);
    // A homogeneous point with w < 0 is the same point.
    let negated = shadow_volume(&cube.positions, &cube.indices, light.map(|c| -2.0 * c), OpenEdges::Error, "cube");
    assert_eq!(negated.unwrap().mesh.indices, volume.mesh.indices);

    // Directly above: one lit face, four silhouette edges.
    let volume =
        shadow_volume(&cube.positions, &cube.indices, [0.1, 5.0, -0.2, 1.0], OpenEdges::Error, "cube").unwrap();
    assert_eq!((volume.near_cap, volume.far_cap, volume.silhouette_edges, volume.sides), (2, 2, 4, 8));
    assert_closed(&volume);
}

#[test]
fn directional_light_omits_the_far_cap() {
    let sphere = mesh_tools::uv_sphere(1.0, 16, 8);
    let volume =
        shadow_volume(&sphere.positions, &sphere.indices, [0.3, 1.0, 0.2, 0.0], OpenEdges::Error, "sphere").unwrap();
    assert_eq!(volume.far_cap, 0);
    assert!(volume.near_cap > 0);
    assert_eq!(volume.sides, volume.silhouette_edges);
    let k = kinds(&volume);
    assert_eq!((k.finite, k.infinite, k.mixed), (volume.near_cap, 0, volume.sides));
    // All extruded vertices are the one point −L at infinity.
    let at_infinity: Vec<_> = volume.mesh.attributes.positions.iter().filter(|p| p[3] == 0.0).collect();
    assert_eq!(at_infinity, vec![&[-0.3, -1.0, -0.2, 0.0]]);
    // (The seamed sphere welds into a closed mesh.)
    assert_closed(&volume);
}

#[test]
fn open_meshes_error_or_extrude_their_boundary() {
    let floor = mesh_tools::plane(2.0, 2.0, 1);
    let err = shadow_volume(&floor.positions, &floor.indices, [0.0, 3.0, 0.0, 1.0], OpenEdges::Error, "floor tile")
        .unwrap_err();
    assert_eq!(err, MeshError::NotClosed { mesh: "floor tile".into(), open_edges: 4 });
    assert!(err.to_string().contains("floor tile"), "{err}");

    for light in [[0.3, 3.0, 0.2, 1.0], [0.3, -3.0, 0.2, 1.0]] {
        // Lit from above (front side) or below (back side: the caps are turned to face the light).
        let volume =
            shadow_volume(&floor.positions, &floor.indices, light, OpenEdges::Silhouette, "floor tile").unwrap();
        assert_eq!((volume.near_cap, volume.far_cap, volume.silhouette_edges, volume.sides), (2, 2, 4, 8));
        assert_closed(&volume);
        let l = Vec3::new(light[0], light[1], light[2]);
        for t in &triangles(&volume)[..2] {
            let [a, b, c] = t.map(|p| Vec3::new(p[0], p[1], p[2]));
            assert!((b - a).cross(c - a).dot(l - a) > 0.0, "near cap must face the light {light:?}");
        }
    }

    // A box without its top, lit from the side: lit and unlit triangles meet along closed
    // edges (extruded twice) and along the open rim; the volume is still closed.
    let mut open_box = mesh_tools::cube(1.0);
    open_box.indices.drain(12..18); // the +y face
    let volume =
        shadow_volume(&open_box.positions, &open_box.indices, [3.0, 0.2, 0.4, 1.0], OpenEdges::Silhouette, "box")
            .unwrap();
    assert_eq!(volume.near_cap, 10);
    assert_closed(&volume);
    let err = shadow_volume(&open_box.positions, &open_box.indices, [3.0, 0.2, 0.4, 1.0], OpenEdges::Error, "box");
    assert!(matches!(err, Err(MeshError::NotClosed { open_edges: 4, .. })));
}

#[test]
fn bad_input_is_an_error_or_skipped_never_a_panic() {
    let cube = mesh_tools::cube(1.0);
    let light = [0.2, 3.0, 0.1, 1.0];
    let bad = shadow_volume(&cube.positions, &cube.indices[..5], light, OpenEdges::Error, "cube");
    assert!(matches!(bad, Err(MeshError::BadIndices(_))));
    let bad = shadow_volume(&cube.positions, &[0, 1, 99], light, OpenEdges::Error, "cube");
    assert!(matches!(bad, Err(MeshError::BadIndices(_))));

    // A NaN corner drops its triangles: the cube opens (an error) or is extruded along the hole.
    let mut nan = cube.clone();
    nan.positions[0][1] = f32::NAN; // a corner of the +x face only (4 vertices per face)
    let err = shadow_volume(&nan.positions, &nan.indices, light, OpenEdges::Error, "nan cube").unwrap_err();
    assert!(matches!(err, MeshError::NotClosed { ref mesh, .. } if mesh == "nan cube"));
    let volume = shadow_volume(&nan.positions, &nan.indices, light, OpenEdges::Silhouette, "nan cube").unwrap();
    assert_closed(&volume);
    kinds(&volume);

    // A non-finite or zero light shadows nothing.
    for light in [[f32::NAN, 1.0, 0.0, 1.0], [0.0; 4], [f32::INFINITY, 0.0, 0.0, 0.0]] {
        let volume = shadow_volume(&cube.positions, &cube.indices, light, OpenEdges::Error, "cube").unwrap();
        assert_eq!(volume.triangle_count(), 0);
    }
    // An empty mesh is closed and casts nothing.
    let volume = shadow_volume(&[], &[], light, OpenEdges::Error, "empty").unwrap();
    assert_eq!(volume.triangle_count(), 0);
    // Bad projections do not panic.
    let _ = infinite_perspective(0.0, 0.0, -1.0);
}

#[test]
fn infinite_perspective_maps_infinity_to_the_far_plane() {
    let p = infinite_perspective(1.0, 1.5, 0.25);
    let near = p * Vec4::new(0.0, 0.0, -0.25, 1.0);
    assert!((near.z / near.w + 1.0).abs() < 1e-6);
    let inf = p * Vec4::new(0.3, -0.2, -1.0, 0.0);
    assert_eq!(inf.z / inf.w, 1.0);
    let finite = Mat4::perspective_rh_gl(1.0, 1.5, 0.25, 1e9);
    let (a, b) = (p * Vec4::new(0.4, 0.3, -5.0, 1.0), finite * Vec4::new(0.4, 0.3, -5.0, 1.0));
    assert!((a - b).abs().max_element() < 1e-5, "{a} vs {b}");
}

// ---------------------------------------------------------------------------------------------
// Rendering
// ---------------------------------------------------------------------------------------------

const W: u32 = 256;
const H: u32 = 192;

struct Camera {
    eye: Vec3,
    target: Vec3,
    projection: Mat4,
}

impl Camera {
    fn finite(eye: Vec3, target: Vec3) -> Self {
        Camera { eye, target, projection: Mat4::perspective_rh_gl(65f32.to_radians(), W as f32 / H as f32, 0.05, 60.0) }
    }

    fn view(&self) -> Mat4 {
        Mat4::look_at_rh(self.eye, self.target, Vec3::Y)
    }
}

struct World {
    ground: softgpu_scene::Mesh,
    cube: softgpu_scene::Mesh,
    cube_mesh: TriangleMesh,
}

fn world() -> World {
    let cube_mesh = translated(mesh_tools::cube(CUBE_SIZE), CUBE_CENTRE);
    World {
        ground: mesh_tools::plane(2.0 * GROUND_HALF, 2.0 * GROUND_HALF, 48).to_mesh(),
        cube: cube_mesh.to_mesh(),
        cube_mesh,
    }
}

fn draw<'a>(
    state: RenderState,
    program: &'a FixedFunction,
    attributes: &'a VertexAttributes,
    indices: &'a [u32],
) -> Command<'a> {
    Command::Draw(Draw {
        state,
        vertex_program: program,
        fragment: FragmentStage::Color,
        attributes,
        topology: softgpu::Topology::TriangleList,
        indices: Some(indices),
    })
}

fn depth_state() -> RenderState {
    let mut s = RenderState::default();
    s.depth.test_enabled = true;
    s
}

/// Pass 1 depth only, pass 2 the volume with `volume_state`; the stencil, rows bottom-up.
fn render_stencil(world: &World, volume: &ShadowVolume, camera: &Camera, volume_state: RenderState) -> Vec<u32> {
    let program = FixedFunction::new(camera.view(), camera.projection);
    let depth_only = RenderState { color_mask: ColorMask::NONE, ..depth_state() };
    let commands = [
        Command::Pass("clear"),
        Command::Clear(ClearCommand::all([0.0; 4], 1.0, 0)),
        Command::Pass("depth"),
        draw(depth_only, &program, &world.ground.attributes, world.ground.indices.as_deref().unwrap()),
        draw(depth_only, &program, &world.cube.attributes, world.cube.indices.as_deref().unwrap()),
        Command::Pass("volume"),
        draw(volume_state, &program, &volume.mesh.attributes, volume.mesh.indices.as_deref().unwrap()),
    ];
    let mut target = Framebuffer::new(FramebufferDescriptor::rgba8_d24_s8(W, H)).unwrap();
    Renderer::new(2).unwrap().render(&mut target, &commands).unwrap();
    target.read_stencil_bottom_up().unwrap()
}

/// The ray parameter where `o + t·d` enters the cube, if it does with `t` in `[t_min, t_max]`.
fn hit_cube(o: DVec3, d: DVec3, t_min: f64, t_max: f64) -> Option<f64> {
    let c = DVec3::from(CUBE_CENTRE.map(f64::from));
    let h = 0.5 * CUBE_SIZE as f64;
    let (mut t0, mut t1) = (t_min, t_max);
    for k in 0..3 {
        if d[k].abs() < 1e-300 {
            if (o[k] - c[k]).abs() > h {
                return None;
            }
            continue;
        }
        let (a, b) = ((c[k] - h - o[k]) / d[k], (c[k] + h - o[k]) / d[k]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    (t0 <= t1).then_some(t0)
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Class {
    Sky,
    Occluder,
    Lit,
    Shadow,
}

/// What each pixel centre sees, ray-cast in f64: the cube, the sky, or the ground lit or shadowed.
fn classify(camera: &Camera, light: [f32; 4]) -> Vec<Class> {
    let inverse = (camera.projection.as_dmat4() * camera.view().as_dmat4()).inverse();
    let unproject = |m: &DMat4, x: f64, y: f64, z: f64| {
        let p = *m * DVec4::new(x, y, z, 1.0);
        p.truncate() / p.w
    };
    let l = DVec4::from(light.map(f64::from));
    let mut out = Vec::with_capacity((W * H) as usize);
    for y in 0..H {
        for x in 0..W {
            let (nx, ny) = (2.0 * (x as f64 + 0.5) / W as f64 - 1.0, 2.0 * (y as f64 + 0.5) / H as f64 - 1.0);
            // From the eye through the pixel (z_ndc = 0 is finite for the infinite projection too).
            let a = camera.eye.as_dvec3();
            let d = unproject(&inverse, nx, ny, 0.0) - a;
            let t_ground = if d.y < 0.0 { -a.y / d.y } else { f64::INFINITY };
            let g = a + t_ground * d;
            let on_ground = t_ground.is_finite() && g.x.abs() <= GROUND_HALF as f64 && g.z.abs() <= GROUND_HALF as f64;
            let t_far = if on_ground { t_ground } else { f64::INFINITY };
            out.push(if hit_cube(a, d, 0.0, t_far).is_some() {
                Class::Occluder
            } else if !on_ground {
                Class::Sky
            } else {
                // Towards the light: the segment to a point light, the ray along a direction.
                let (to_light, t_max) =
                    if l.w != 0.0 { (l.truncate() / l.w - g, 1.0) } else { (l.truncate(), f64::INFINITY) };
                if hit_cube(g, to_light, 1e-9, t_max).is_some() {
                    Class::Shadow
                } else {
                    Class::Lit
                }
            });
        }
    }
    out
}

struct Comparison {
    checked: usize,
    shadowed: usize,
    mismatches: usize,
    values: Vec<u32>,
}

/// Compares `stencil != 0` with the ray-cast shadow on ground pixels whose 3×3 neighbourhood has
/// one class (skipping the shadow boundary, the cube's outline and the sky).
fn compare(stencil: &[u32], classes: &[Class]) -> Comparison {
    let mut c = Comparison { checked: 0, shadowed: 0, mismatches: 0, values: Vec::new() };
    for y in 0..H as i64 {
        for x in 0..W as i64 {
            let i = (y * W as i64 + x) as usize;
            let class = classes[i];
            if !matches!(class, Class::Lit | Class::Shadow) {
                continue;
            }
            let uniform = (-1..=1).all(|dy| {
                (-1..=1).all(|dx| {
                    let (nx, ny) = (x + dx, y + dy);
                    nx < 0
                        || ny < 0
                        || nx >= W as i64
                        || ny >= H as i64
                        || classes[(ny * W as i64 + nx) as usize] == class
                })
            });
            if !uniform {
                continue;
            }
            c.checked += 1;
            let shadow = class == Class::Shadow;
            c.shadowed += shadow as usize;
            if (stencil[i] != 0) != shadow {
                c.mismatches += 1;
            }
            if !c.values.contains(&stencil[i]) {
                c.values.push(stencil[i]);
            }
        }
    }
    c.values.sort_unstable();
    eprintln!(
        "checked {} ground pixels, {} shadowed, {} mismatches, stencil values {:?}",
        c.checked, c.shadowed, c.mismatches, c.values
    );
    c
}

const POINT_LIGHT: [f32; 4] = [0.9, 4.0, 0.6, 1.0];

fn outside_camera() -> Camera {
    Camera::finite(Vec3::new(-4.5, 4.5, -4.0), Vec3::new(-0.4, 0.4, -0.3))
}

/// Under the cube, in its shadow, looking down past the shadow's edge.
fn inside_camera() -> Camera {
    Camera::finite(Vec3::new(0.0, 0.6, 0.0), Vec3::new(-2.5, 0.0, -1.5))
}

#[test]
fn zfail_stencil_matches_the_ray_cast_shadow_from_outside() {
    let world = world();
    let volume =
        shadow_volume(&world.cube_mesh.positions, &world.cube_mesh.indices, POINT_LIGHT, OpenEdges::Error, "cube")
            .unwrap();
    let camera = outside_camera();
    let classes = classify(&camera, POINT_LIGHT);
    let zfail = compare(&render_stencil(&world, &volume, &camera, zfail_stencil_state()), &classes);
    assert!(zfail.checked > (W * H / 2) as usize && zfail.shadowed > 300, "{} {}", zfail.checked, zfail.shadowed);
    assert_eq!(zfail.mismatches, 0);
    // One convex volume, outward faces: counts are exactly 0 or 1 (an inverted volume gives 255).
    assert_eq!(zfail.values, vec![0, 1]);

    let zpass = compare(&render_stencil(&world, &volume, &camera, zpass_stencil_state()), &classes);
    assert_eq!((zpass.checked, zpass.shadowed, zpass.mismatches), (zfail.checked, zfail.shadowed, 0));
    assert_eq!(zpass.values, vec![0, 1]);

    // The infinite projection instead of depth clamp.
    let camera = Camera { projection: infinite_perspective(65f32.to_radians(), W as f32 / H as f32, 0.05), ..camera };
    let state = RenderState { depth_clamp: false, ..zfail_stencil_state() };
    let classes = classify(&camera, POINT_LIGHT);
    let infinite = compare(&render_stencil(&world, &volume, &camera, state), &classes);
    assert!(infinite.checked > (W * H / 2) as usize && infinite.shadowed > 300);
    assert_eq!(infinite.mismatches, 0);
    assert_eq!(infinite.values, vec![0, 1]);
}

#[test]
fn zfail_is_right_with_the_camera_inside_the_volume_and_zpass_is_not() {
    let world = world();
    let volume =
        shadow_volume(&world.cube_mesh.positions, &world.cube_mesh.indices, POINT_LIGHT, OpenEdges::Error, "cube")
            .unwrap();
    let camera = inside_camera();
    let classes = classify(&camera, POINT_LIGHT);
    let zfail = compare(&render_stencil(&world, &volume, &camera, zfail_stencil_state()), &classes);
    let lit = zfail.checked - zfail.shadowed;
    assert!(zfail.shadowed > 1000 && lit > 1000, "shadowed {} lit {}", zfail.shadowed, lit);
    assert_eq!(zfail.mismatches, 0);
    assert_eq!(zfail.values, vec![0, 1]);
    // z-pass counts from 0 although the eye starts inside one volume: everything is off by one.
    let zpass = compare(&render_stencil(&world, &volume, &camera, zpass_stencil_state()), &classes);
    assert!(
        zpass.mismatches * 20 > zpass.checked * 19,
        "z-pass should be wrong (almost) everywhere with the eye inside: {} of {}",
        zpass.mismatches,
        zpass.checked
    );
}

#[test]
fn zfail_for_a_directional_light_and_an_open_occluder() {
    let world = world();
    let camera = outside_camera();
    let sun = [0.35, 1.0, 0.25, 0.0];
    let volume =
        shadow_volume(&world.cube_mesh.positions, &world.cube_mesh.indices, sun, OpenEdges::Error, "cube").unwrap();
    let classes = classify(&camera, sun);
    let c = compare(&render_stencil(&world, &volume, &camera, zfail_stencil_state()), &classes);
    assert!(c.shadowed > 300);
    assert_eq!(c.mismatches, 0);
    assert_eq!(c.values, vec![0, 1]);

    // The cube as an open mesh (its bottom face removed) with open edges as silhouettes: the
    // shadow is the same, the counts are the surfaces crossed towards the light (1 or 2).
    let mut open = world.cube_mesh.clone();
    open.indices.drain(18..24); // the −y face
    let volume =
        shadow_volume(&open.positions, &open.indices, POINT_LIGHT, OpenEdges::Silhouette, "open cube").unwrap();
    let classes = classify(&camera, POINT_LIGHT);
    let c = compare(&render_stencil(&world, &volume, &camera, zfail_stencil_state()), &classes);
    assert!(c.shadowed > 300);
    assert_eq!(c.mismatches, 0);
    assert!(c.values.iter().all(|&v| v <= 2), "{:?}", c.values);
}

#[test]
fn final_image_ambient_everywhere_lit_outside_the_shadow() {
    final_image(outside_camera(), "shadow_volume_zfail.png");
    final_image(inside_camera(), "shadow_volume_zfail_inside.png");
}

/// Ambient pass with depth, z-fail volume pass, lit pass where stencil == 0; written to `file`
/// under Cargo's test temporary directory (in the target directory).
fn final_image(camera: Camera, file: &str) {
    let world = world();
    let volume =
        shadow_volume(&world.cube_mesh.positions, &world.cube_mesh.indices, POINT_LIGHT, OpenEdges::Error, "cube")
            .unwrap();
    let view = camera.view();
    let eye_light = view * Vec4::from(POINT_LIGHT);
    let material = |rgb: [f32; 3]| Material {
        ambient: [rgb[0], rgb[1], rgb[2], 1.0],
        diffuse: [rgb[0], rgb[1], rgb[2], 1.0],
        ..Default::default()
    };
    let lighting = |rgb: [f32; 3], light_on: bool| LightingState {
        enabled: true,
        lights: vec![Light {
            enabled: light_on,
            diffuse: [1.0, 0.95, 0.85, 1.0],
            position: eye_light.to_array(),
            ..Default::default()
        }],
        model_ambient: [0.25, 0.25, 0.3, 1.0],
        front: material(rgb),
        back: material(rgb),
        ..Default::default()
    };
    let program = |rgb, light_on| FixedFunction {
        lighting: lighting(rgb, light_on),
        ..FixedFunction::new(view, camera.projection)
    };
    let (ground_rgb, cube_rgb) = ([0.75, 0.72, 0.62], [0.85, 0.3, 0.25]);
    let programs =
        [program(ground_rgb, false), program(cube_rgb, false), program(ground_rgb, true), program(cube_rgb, true)];
    let plain = FixedFunction::new(view, camera.projection);
    let lit_state = RenderState {
        stencil: unshadowed_stencil(),
        depth: softgpu::DepthState { test_enabled: true, compare: CompareFunction::Equal, write_enabled: false },
        ..Default::default()
    };
    let ground = (&world.ground.attributes, world.ground.indices.as_deref().unwrap());
    let cube = (&world.cube.attributes, world.cube.indices.as_deref().unwrap());
    let commands = [
        Command::Pass("clear"),
        Command::Clear(ClearCommand::all([0.05, 0.06, 0.1, 1.0], 1.0, 0)),
        Command::Pass("ambient"),
        draw(depth_state(), &programs[0], ground.0, ground.1),
        draw(depth_state(), &programs[1], cube.0, cube.1),
        Command::Pass("volume"),
        draw(zfail_stencil_state(), &plain, &volume.mesh.attributes, volume.mesh.indices.as_deref().unwrap()),
        Command::Pass("lit"),
        draw(lit_state, &programs[2], ground.0, ground.1),
        draw(lit_state, &programs[3], cube.0, cube.1),
    ];
    let mut target = Framebuffer::new(FramebufferDescriptor::rgba8_d24_s8(W, H)).unwrap();
    Renderer::new(2).unwrap().render(&mut target, &commands).unwrap();
    let rgba = target.read_rgba8_top_down().unwrap();
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(file);
    softgpu_scene::image::write_png_rgba8(&path, W, H, &rgba).unwrap();

    // Shadowed ground is ambient only, lit ground brighter (rows of `rgba` are top-down).
    let classes = classify(&camera, POINT_LIGHT);
    let stencil = target.read_stencil_bottom_up().unwrap();
    let (mut shadow_max, mut lit_min) = (0u32, u32::MAX);
    for (i, &class) in classes.iter().enumerate() {
        let (x, y) = (i as u32 % W, i as u32 / W);
        let p = ((H - 1 - y) * W + x) as usize * 4;
        let luma = rgba[p] as u32 + rgba[p + 1] as u32 + rgba[p + 2] as u32;
        match class {
            Class::Shadow if stencil[i] != 0 => shadow_max = shadow_max.max(luma),
            Class::Lit if stencil[i] == 0 => lit_min = lit_min.min(luma),
            _ => {}
        }
    }
    assert!(shadow_max < lit_min, "shadow up to {shadow_max}, lit from {lit_min} ({})", path.display());
}
