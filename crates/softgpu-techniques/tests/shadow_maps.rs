//! Shadow maps: the lecture's 11/16 PCF example, the sampler's comparison against an f64
//! evaluation, Williams' form against the gated and stencil forms, acne and peter-panning by
//! bias, the rendered and copied maps (and the programs owning or handed them), the cube faces'
//! depth, a program-filtered shadow following an animated light, and the fill cost of every
//! scene's light and eye passes.

use std::sync::Arc;

use glam::Vec3;
use softgpu::fragment::{FragmentOutput, FragmentStamp};
use softgpu::sampler::{sample, LodSource, SampleRequest};
use softgpu::{
    ClearCommand, Command, CompareFunction, Draw, FragmentProgram, FragmentStage, FrameStats, Framebuffer, Lanes,
    Renderer, Texture, TextureFormat, TextureTarget, Topology, STAMP_LANES, TEXCOORD_VARYINGS,
};
use softgpu_scene::builtin::{builtin, builtin_frame};
use softgpu_scene::builtins::shadow_maps::{
    field_mask_scene, field_world, ring_world, shadow_mask_scene, ShadowLight, ShadowWorld, PETER_PAN_BIAS, RIGHT_BIAS,
};
use softgpu_scene::Scene;
use softgpu_techniques::shadow_map::{
    copy_depth_texture, cube_face_depth, depth_pass_framebuffer, depth_pass_program, depth_pass_state, pcf,
    reference_compare, render_depth_cube, shadow_sampler, Caster, LightView, Pcss, ProgramFilter, ShadowBias,
    ShadowFilter, ShadowedProgram, ShadowedShading,
};

/// A small deterministic generator (xorshift), so the cases are the same every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn depth_texture(format: TextureFormat, w: u32, h: u32, depths: &[f64]) -> Texture {
    let mut texture = Texture::new(TextureTarget::D2, format, w, h, 1).unwrap();
    let texels: Vec<[f32; 4]> = depths.iter().map(|&d| [d as f32, 0.0, 0.0, 1.0]).collect();
    texture.upload_face(0, 0, &texels).unwrap();
    texture
}

fn stored_depths(texture: &Texture) -> Vec<f64> {
    let level = texture.level(0, 0);
    let mut out = Vec::new();
    for j in 0..level.height {
        for i in 0..level.width {
            out.push(level.texel(i, j, 0)[0] as f64);
        }
    }
    out
}

fn stamp(f: impl FnMut(usize) -> f32) -> Lanes {
    std::array::from_fn(f)
}

#[test]
fn pcf_4x4_gives_the_lectures_11_16() {
    // The slide's comparison results, top row first: 1 1 1 1 / 1 1 1 1 / 1 1 0 0 / 1 0 0 0.
    let slide = [[1, 1, 1, 1], [1, 1, 1, 1], [1, 1, 0, 0], [1, 0, 0, 0]];
    let fragment_z = 0.5;
    // Texture row 0 is the bottom row; lit texels are farther than the fragment, shadowing ones nearer.
    let depths: Vec<f64> =
        (0..4).flat_map(|j| (0..4).map(move |i| if slide[3 - j][i] == 1 { 0.9 } else { 0.2 })).collect();
    let map = depth_texture(TextureFormat::Depth24, 4, 4, &depths);
    let coords = [[0.5f32; STAMP_LANES], [0.5; STAMP_LANES], [fragment_z; STAMP_LANES]];
    let sampler = shadow_sampler(ShadowFilter::Nearest, CompareFunction::LessEqual);
    let mut fetches = 0;
    let result = pcf(&map, &sampler, &coords, 0xffff, 4, &mut fetches);
    for lane in result {
        assert_eq!(lane, 11.0 / 16.0);
    }
    assert_eq!(fetches, 16 * 16, "16 NEAREST taps for each of 16 lanes");
    // The same fraction from the f64 comparisons at the 16 texel centres.
    let stored = stored_depths(&map);
    let reference: f64 = (0..4)
        .flat_map(|j| (0..4).map(move |i| (i, j)))
        .map(|(i, j)| {
            let (s, t) = ((i as f64 + 0.5) / 4.0, (j as f64 + 0.5) / 4.0);
            reference_compare(
                &stored,
                (4, 4),
                [s, t, fragment_z as f64],
                CompareFunction::LessEqual,
                ShadowFilter::Nearest,
                1.0,
            )
        })
        .sum::<f64>()
        / 16.0;
    assert_eq!(reference, 11.0 / 16.0);
}

#[test]
fn depth_comparison_matches_an_f64_evaluation() {
    let compares = [
        CompareFunction::Never,
        CompareFunction::Less,
        CompareFunction::Equal,
        CompareFunction::LessEqual,
        CompareFunction::Greater,
        CompareFunction::NotEqual,
        CompareFunction::GreaterEqual,
        CompareFunction::Always,
    ];
    let (w, h) = (8u32, 8u32);
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for format in [TextureFormat::Depth24, TextureFormat::Depth32F] {
        let depths: Vec<f64> = (0..w * h).map(|_| rng.next()).collect();
        let map = depth_texture(format, w, h, &depths);
        let stored = stored_depths(&map);
        let mut worst = 0.0f64;
        let mut cases = 0;
        for filter in [ShadowFilter::Nearest, ShadowFilter::Linear] {
            for compare in compares {
                let sampler = shadow_sampler(filter, compare);
                for _ in 0..16 {
                    // s, t from −0.1 to 1.1 (the border beyond), r from −0.1 to 1.1 (clamped), and
                    // a quarter of the references exactly a stored depth (EQUAL and the ties).
                    let s = stamp(|_| (rng.next() * 1.2 - 0.1) as f32);
                    let t = stamp(|_| (rng.next() * 1.2 - 0.1) as f32);
                    let r = stamp(|l| {
                        if l % 4 == 0 {
                            stored[(rng.next() * stored.len() as f64) as usize % stored.len()] as f32
                        } else {
                            (rng.next() * 1.2 - 0.1) as f32
                        }
                    });
                    let coords = [s, t, r];
                    let request =
                        SampleRequest { coords: &coords, lanes: 0xffff, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
                    let mut fetches = 0;
                    let got = sample(&map, &sampler, &request, &mut fetches)[0];
                    for lane in 0..STAMP_LANES {
                        let expected = reference_compare(
                            &stored,
                            (w, h),
                            [s[lane] as f64, t[lane] as f64, r[lane] as f64],
                            compare,
                            filter,
                            1.0,
                        );
                        worst = worst.max((got[lane] as f64 - expected).abs());
                        cases += 1;
                    }
                }
            }
        }
        println!("{format:?}: {cases} lookups, largest difference from f64 {worst:.2e}");
        assert!(worst < 1e-5, "{format:?}: comparison differs from the f64 evaluation by {worst}");
    }
}

/// Pixels (x, y from the top) of `p` in `world` at `size`, if in front of the camera and inside.
fn pixel_of(world: &ShadowWorld, size: (u32, u32), p: Vec3) -> Option<(u32, u32)> {
    let clip = world.clip_from_eye * world.eye_from_world * p.extend(1.0);
    if clip.w <= 0.0 {
        return None;
    }
    let ndc = clip.truncate() / clip.w;
    let x = ((ndc.x * 0.5 + 0.5) * size.0 as f32).floor();
    let y = ((ndc.y * 0.5 + 0.5) * size.1 as f32).floor();
    if x < 0.0 || y < 0.0 || x >= size.0 as f32 || y >= size.1 as f32 {
        return None;
    }
    Some((x as u32, size.1 - 1 - y as u32))
}

/// Bounding spheres (centre, radius) of the objects other than the ground (object 0).
fn bounds(world: &ShadowWorld) -> Vec<(Vec3, f32)> {
    world.objects[1..]
        .iter()
        .map(|o| {
            let points: Vec<Vec3> =
                o.mesh.positions.iter().map(|p| o.world_from_object.transform_point3(Vec3::from_array(*p))).collect();
            let centre = points.iter().copied().sum::<Vec3>() / points.len() as f32;
            let radius = points.iter().map(|p| p.distance(centre)).fold(0.0f32, f32::max);
            (centre, radius)
        })
        .collect()
}

/// True when the segment from `a` along `direction` (length `length`) stays `margin` clear of every sphere.
fn clear_of(spheres: &[(Vec3, f32)], a: Vec3, direction: Vec3, length: f32, margin: f32) -> bool {
    let d = direction.normalize();
    spheres.iter().all(|&(c, r)| {
        let t = (c - a).dot(d).clamp(0.0, length);
        (a + d * t).distance(c) > r + margin
    })
}

/// Ground points of the field, visible and with nothing near their path to the light: truly lit.
fn lit_ground_pixels(world: &ShadowWorld, size: (u32, u32)) -> Vec<(u32, u32)> {
    let ShadowLight::Directional { towards_light } = world.light else { panic!("the field has a directional light") };
    let spheres = bounds(world);
    let eye = world.eye_from_world.inverse().transform_point3(Vec3::ZERO);
    let mut pixels = Vec::new();
    for j in 0..80 {
        for i in 0..80 {
            let p = Vec3::new(-4.0 + 8.0 * i as f32 / 79.0, 0.0, -4.0 + 8.0 * j as f32 / 79.0);
            let to_eye = eye - p;
            if clear_of(&spheres, p, towards_light, 20.0, 0.3) && clear_of(&spheres, p, to_eye, to_eye.length(), 0.1) {
                pixels.extend(pixel_of(world, size, p));
            }
        }
    }
    pixels
}

fn render_rgba(scene: &softgpu_scene::Scene, renderer: &Renderer) -> (Vec<u8>, FrameStats) {
    let (target, stats) = scene.render(renderer).unwrap();
    (target.read_rgba8_top_down().unwrap(), stats)
}

fn value_at(image: &[u8], width: u32, (x, y): (u32, u32)) -> u8 {
    image[((y * width + x) * 4) as usize]
}

#[test]
fn acne_appears_without_bias_and_not_with_the_right_bias() {
    let renderer = Renderer::new(2).unwrap();
    let size = (320u32, 180u32);
    let aspect = size.0 as f32 / size.1 as f32;
    println!("{:<5} {:>6} {:<13} {:>8} {:>16}", "frame", "light", "bias", "lit pts", "shadowed (acne)");
    for frame in [0u32, 2, 4, 6, 8, 10] {
        let world = field_world(aspect, frame);
        let pixels = lit_ground_pixels(&world, size);
        assert!(pixels.len() > 2000, "frame {frame}: {} lit ground points", pixels.len());
        let mut fractions = Vec::new();
        // A small constant alone (0.01 world units) is shown beside them: it holds at some
        // elevations and not at others.
        let constant = ShadowBias { constant: 0.0005, ..ShadowBias::NONE };
        for (label, bias) in [("none", ShadowBias::NONE), ("right", RIGHT_BIAS), ("const 0.0005", constant)] {
            let scene = field_mask_scene(size.0, size.1, 1024, bias, frame).unwrap();
            let (image, _) = render_rgba(&scene, &renderer);
            let shadowed = pixels.iter().filter(|&&p| value_at(&image, size.0, p) < 128).count();
            let fraction = shadowed as f64 / pixels.len() as f64;
            let ShadowLight::Directional { towards_light } = world.light else { unreachable!() };
            let elevation = towards_light.y.asin().to_degrees();
            println!("{frame:<5} {elevation:>5.1}° {label:<13} {:>8} {:>15.2}%", pixels.len(), 100.0 * fraction);
            fractions.push(fraction);
        }
        assert!(fractions[0] > 0.2, "frame {frame}: no bias should give acne, got {:.3}", fractions[0]);
        assert!(fractions[1] < 0.002, "frame {frame}: the right bias should give no acne, got {:.4}", fractions[1]);
        // The constant that holds with the light at its highest (38°, frame 4) fails at its lowest
        // (20°, frame 10): a fixed bias does not follow the grazing angle.
        match frame {
            4 => assert!(fractions[2] < 0.002, "the small constant holds at 38°: {:.4}", fractions[2]),
            10 => assert!(fractions[2] > 0.05, "the small constant fails at 20°: {:.4}", fractions[2]),
            _ => {}
        }
    }
}

#[test]
fn peter_panning_detaches_the_shadow_at_the_contact() {
    let renderer = Renderer::new(2).unwrap();
    let size = (320u32, 180u32);
    let world = field_world(size.0 as f32 / size.1 as f32, 0);
    let ShadowLight::Directional { towards_light } = world.light else { panic!("directional") };
    // The ball (object 3) rests on the ground: ground points near its contact whose path to the
    // light crosses it (f64 ray–sphere) and leaves it within 0.1–0.5 units (where the map stores
    // the ball's light-facing surface) are in its shadow, close to the occluder.
    let ball = &world.objects[3];
    let centre = ball.world_from_object.transform_point3(Vec3::ZERO).as_dvec3();
    let radius = 0.45f64;
    let l = towards_light.as_dvec3();
    let mut points = Vec::new();
    for j in 0..60 {
        for i in 0..60 {
            let p =
                glam::DVec3::new(centre.x - 1.2 + 2.4 * i as f64 / 59.0, 0.0, centre.z - 1.2 + 2.4 * j as f64 / 59.0);
            let oc = p - centre;
            let (b, c) = (oc.dot(l), oc.length_squared() - radius * radius);
            let disc = b * b - c;
            if disc <= 0.0 {
                continue;
            }
            let t_far = -b + disc.sqrt();
            if (0.1..0.5).contains(&t_far) && -b - disc.sqrt() > 0.0 {
                points.extend(pixel_of(&world, size, p.as_vec3()));
            }
        }
    }
    points.sort_unstable();
    points.dedup();
    println!("{:<12} {:>14} {:>12}", "bias", "contact pixels", "lit (leak)");
    let mut lit = Vec::new();
    for (label, bias) in [("right", RIGHT_BIAS), ("peter-pan", PETER_PAN_BIAS)] {
        let (image, _) = render_rgba(&field_mask_scene(size.0, size.1, 1024, bias, 0).unwrap(), &renderer);
        let count = points.iter().filter(|&&p| value_at(&image, size.0, p) > 128).count();
        println!("{label:<12} {:>14} {:>11.1}%", points.len(), 100.0 * count as f64 / points.len() as f64);
        lit.push(count as f64 / points.len() as f64);
    }
    assert!(points.len() >= 20, "{} contact pixels", points.len());
    assert!(lit[0] < 0.1, "the right bias keeps the shadow at the contact: {:.3} lit", lit[0]);
    assert!(lit[1] > 0.9, "too much bias detaches the shadow: only {:.3} lit", lit[1]);
}

#[test]
fn gated_differs_from_williams_only_in_the_ambient_of_shadowed_pixels() {
    let renderer = Renderer::new(2).unwrap();
    let (williams, _) = render_rgba(&builtin("sm-williams", None).unwrap(), &renderer);
    let (gated, _) = render_rgba(&builtin("sm-gated", None).unwrap(), &renderer);
    let (stencil, _) = render_rgba(&builtin("sm-stencil", None).unwrap(), &renderer);
    let hard = ShadowBias { slope: 1.5, units: 4.0, ..ShadowBias::NONE };
    let (mask, _) = render_rgba(&shadow_mask_scene(320, 180, 1024, hard).unwrap(), &renderer);
    let (mut lit, mut shadowed, mut background, mut stencil_off) = (0, 0, 0, 0);
    for (((w, g), s), m) in williams.chunks(4).zip(gated.chunks(4)).zip(stencil.chunks(4)).zip(mask.chunks(4)) {
        match m[0] {
            255 => {
                assert_eq!(w, g, "lit pixels are the same in both forms");
                lit += 1;
            }
            0 => {
                assert_eq!(&w[..3], &[0, 0, 0], "Williams' shadow takes the ambient away");
                assert!(g[..3].iter().any(|&c| c > 20), "the gated form keeps the ambient: {g:?}");
                shadowed += 1;
            }
            _ => {
                assert_eq!(w, g, "background");
                background += 1;
            }
        }
        let most = g.iter().zip(s).map(|(&a, &b)| (a as i32 - b as i32).abs()).max().unwrap();
        assert!(most <= 1, "the stencil form matches the gated form within one step: {g:?} {s:?}");
        stencil_off += (most > 0) as u32;
    }
    println!("lit {lit}, shadowed {shadowed}, background {background}; stencil form off by one step in {stencil_off}");
    assert!(shadowed > 2000 && lit > 10000, "lit {lit}, shadowed {shadowed}");
}

#[test]
fn a_depth_map_rendered_into_the_texture_equals_the_copied_one() {
    let renderer = Renderer::new(2).unwrap();
    let world = field_world(16.0 / 9.0, 0);
    let meshes: Vec<_> = world.objects.iter().map(|o| (o.mesh.to_mesh(), o.world_from_object)).collect();
    let programs: Vec<_> = meshes.iter().map(|(_, m)| depth_pass_program(&world.light_view, *m)).collect();
    let mut target = Framebuffer::new(depth_pass_framebuffer(256)).unwrap();
    let mut commands = vec![Command::Clear(ClearCommand { depth: Some(1.0), ..Default::default() })];
    for ((mesh, _), program) in meshes.iter().zip(&programs) {
        commands.push(Command::Draw(Draw {
            state: depth_pass_state(&RIGHT_BIAS),
            vertex_program: program,
            fragment: FragmentStage::Color,
            attributes: &mesh.attributes,
            topology: Topology::TriangleList,
            indices: mesh.indices.as_deref(),
        }));
    }
    renderer.render(&mut target, &commands).unwrap();
    let copied = copy_depth_texture(&target).unwrap();
    let in_place = Texture::from_render_target(target, true).unwrap();
    let (a, b) = (stored_depths(&copied), stored_depths(&in_place));
    assert_eq!(a, b, "glCopyTexSubImage and render-to-texture give the same depths");
    let covered = b.iter().filter(|&&d| d < 1.0).count();
    assert!(covered > 256 * 256 / 5, "the field covers a fifth of the map: {covered} texels");
    // The programs that own the copied map (the lecture's form) shade every stamp as those handed
    // the rendered map do (the scenes' form), for both filters.
    let copied = Arc::new(copied);
    let ambient = [0.2, 0.25, 0.3, 1.0];
    let pcss = Pcss { light_size: 0.05, near: 1.0, far: 20.0, search_kernel: 4, filter_kernel: 4, max_texels: 16.0 };
    let mut rng = Rng(0x5eed);
    let (mut lit, mut shadowed) = (0, 0);
    for filter in [ProgramFilter::Pcf(4), ProgramFilter::Pcss(pcss)] {
        let owning = ShadowedProgram { map: Arc::clone(&copied), filter, ambient };
        let handed = ShadowedShading { filter, ambient };
        for _ in 0..64 {
            // Lit colours, then unit 0's (s, t, r, q) with q in [0.5, 2] and r near a stored depth.
            let mut varyings = vec![[0.0f32; STAMP_LANES]; TEXCOORD_VARYINGS + 4];
            let q = stamp(|_| 0.5 + 1.5 * rng.next() as f32);
            for colour in &mut varyings[..4] {
                *colour = stamp(|_| 0.4 + 0.6 * rng.next() as f32);
            }
            varyings[TEXCOORD_VARYINGS] = stamp(|l| q[l] * rng.next() as f32);
            varyings[TEXCOORD_VARYINGS + 1] = stamp(|l| q[l] * rng.next() as f32);
            varyings[TEXCOORD_VARYINGS + 2] =
                stamp(|l| q[l] * (b[(rng.next() * b.len() as f64) as usize % b.len()] as f32 + 0.002));
            varyings[TEXCOORD_VARYINGS + 3] = q;
            let depth = [0.5f32; STAMP_LANES];
            let fragment =
                FragmentStamp { x: 0, y: 0, coverage: 0xffff, front_facing: true, varyings: &varyings, depth: &depth };
            let (mut a, mut h) = (FragmentOutput::default(), FragmentOutput::default());
            owning.shade(&fragment, &mut a);
            handed.shade(&in_place, &fragment, &mut h);
            assert_eq!((a.color, a.texel_fetches), (h.color, h.texel_fetches), "{filter:?}");
            for (&out, &colour) in a.color[0].iter().zip(&varyings[0]) {
                lit += (out == colour) as u32;
                shadowed += (out == ambient[0]) as u32;
            }
        }
    }
    println!("owning and handed programs agree on 2 × 64 stamps: {lit} lanes lit, {shadowed} shadowed");
    assert!(lit > 100 && shadowed > 100, "both outcomes occur: {lit} lit, {shadowed} shadowed");
}

#[test]
fn cube_face_depth_is_the_depth_each_face_renders() {
    let position = Vec3::new(0.3, 1.2, -0.4);
    let (near, far) = (0.1, 12.0);
    let mut rng = Rng(12345);
    for _ in 0..200 {
        let d = Vec3::new(rng.next() as f32 - 0.5, rng.next() as f32 - 0.5, rng.next() as f32 - 0.5) * 8.0;
        let axis = d.abs().max_element();
        if axis < 0.2 {
            continue;
        }
        let face = if d.x.abs() == axis {
            if d.x > 0.0 {
                0
            } else {
                1
            }
        } else if d.y.abs() == axis {
            if d.y > 0.0 {
                2
            } else {
                3
            }
        } else if d.z > 0.0 {
            4
        } else {
            5
        };
        let clip = LightView::cube_face(position, face, near, far).clip_from_world() * (position + d).extend(1.0);
        let ndc = clip / clip.w;
        assert!(ndc.x.abs() <= 1.0001 && ndc.y.abs() <= 1.0001, "{d} is seen by face {face}");
        let window = 0.5 * ndc.z + 0.5;
        assert!(
            (cube_face_depth(d, near, far) - window).abs() < 1e-5,
            "{d}: {} vs {window}",
            cube_face_depth(d, near, far)
        );
    }
}

#[test]
fn the_bias_scenes_move_with_the_frame_number() {
    let a = builtin_frame("sm-bias-right", None, 0).unwrap();
    let b = builtin_frame("sm-bias-right", None, 3).unwrap();
    assert_eq!(a, builtin("sm-bias-right", None).unwrap(), "frame 0 is the built-in");
    assert_ne!(a.programs, b.programs, "the light moves");
    let still = builtin_frame("sm-gated", None, 3).unwrap();
    assert_eq!(still.programs, builtin("sm-gated", None).unwrap().programs, "sm-gated does not move");
}

/// True when the block of radius `r` around pixel `k` of `mask` (the red channel) is all `value`.
fn block_is(mask: &[u8], (w, h): (u32, u32), k: usize, r: i64, value: u8) -> bool {
    let (x, y) = ((k as u32 % w) as i64, (k as u32 / w) as i64);
    (-r..=r).all(|dy| {
        (-r..=r).all(|dx| {
            let (u, v) = (x + dx, y + dy);
            u >= 0 && v >= 0 && u < w as i64 && v < h as i64 && mask[((v * w as i64 + u) * 4) as usize] == value
        })
    })
}

#[test]
fn the_program_filtered_shadow_follows_an_animated_light() {
    // sm-pcf-4x4's fragment program samples the map its own frame rendered. Where the field's
    // circling light has moved a shadow onto ground that was lit at frame 0 (the NEAREST masks of
    // both frames, away from their edges), it shows the ambient colour of the fixed-function
    // sm-bias-right of the same frame; frame 0's map, looked up with this frame's light, gets many
    // of them wrong.
    // The 4×4 kernel's penumbra reaches two 256² texels (0.09 world units) past the edge.
    const RADIUS: i64 = 3;
    let renderer = Renderer::new(2).unwrap();
    let size = (320u32, 180u32);
    let first = render_rgba(&field_mask_scene(size.0, size.1, 1024, RIGHT_BIAS, 0).unwrap(), &renderer).0;
    println!(
        "{:<6} {:>16} {:>22} {:>13} {:>22}",
        "frame", "newly shadowed", "unlike sm-bias-right", "", "with frame 0's map"
    );
    let stale_pass = builtin_frame("sm-pcf-4x4", None, 0).unwrap();
    for frame in [3u32, 6, 9] {
        let scene = builtin_frame("sm-pcf-4x4", None, frame).unwrap();
        let (pcf, stats) = render_rgba(&scene, &renderer);
        // The same frame with frame 0's light pass (its only fixed-function programs are the
        // light pass's): the map a build-time render would have left.
        let stale = Scene { programs: stale_pass.programs.clone(), ..scene };
        let (stale, _) = render_rgba(&stale, &renderer);
        let (nearest, _) = render_rgba(&builtin_frame("sm-bias-right", None, frame).unwrap(), &renderer);
        let mask = render_rgba(&field_mask_scene(size.0, size.1, 1024, RIGHT_BIAS, frame).unwrap(), &renderer).0;
        assert!(fill(&stats).0 > 0, "frame {frame}: the light pass is in the frame");
        let moved: Vec<usize> = (0..pcf.len() / 4)
            .filter(|&k| block_is(&mask, size, k, RADIUS, 0) && block_is(&first, size, k, 1, 255))
            .collect();
        let differs = |image: &[u8], k: usize| {
            image[4 * k..4 * k + 3].iter().zip(&nearest[4 * k..4 * k + 3]).any(|(a, b)| a.abs_diff(*b) > 2)
        };
        let unlike = moved.iter().filter(|&&k| differs(&pcf, k)).count();
        let unlike_stale = moved.iter().filter(|&&k| differs(&stale, k)).count();
        let worst = moved
            .iter()
            .map(|&k| (0..3).map(|c| pcf[4 * k + c].abs_diff(nearest[4 * k + c])).max().unwrap())
            .max()
            .unwrap_or(0);
        println!("{frame:<6} {:>16} {unlike:>22} (largest {worst}) {unlike_stale:>22}", moved.len());
        assert!(moved.len() > 300, "frame {frame}: {} newly shadowed pixels", moved.len());
        assert!(unlike * 10 < moved.len(), "frame {frame}: {unlike} of {} are not in shadow", moved.len());
        assert!(unlike_stale > 5 * unlike, "frame {frame}: frame 0's map gets {unlike_stale} of them wrong");
    }
}

/// Fragments rasterized by the passes whose name starts with "shadow" and by the others.
fn fill(stats: &FrameStats) -> (u64, u64) {
    let map = stats.passes.iter().filter(|p| p.name.starts_with("shadow")).map(|p| p.fragments_rasterized).sum();
    let eye = stats.passes.iter().filter(|p| !p.name.starts_with("shadow")).map(|p| p.fragments_rasterized).sum();
    (map, eye)
}

#[test]
fn fill_cost_of_the_shadow_map_passes_against_the_eye_passes() {
    let renderer = Renderer::new(2).unwrap();
    println!("{:<20} {:>10} {:>14} {:>12} {:>8}", "scene", "map size", "map fragments", "eye fragments", "map/eye");
    let mut rows = Vec::new();
    for (name, map) in [
        ("sm-williams", "1024²"),
        ("sm-gated", "1024²"),
        ("sm-stencil", "1024²"),
        ("sm-bias-right", "1024²"),
        ("sm-pcf-2x2", "256²"),
        ("sm-pcf-4x4", "256²"),
        ("sm-soft", "1024²"),
        ("sm-omni", "6×512²"),
    ] {
        let (_, stats) = render_rgba(&builtin(name, None).unwrap(), &renderer);
        let (m, e) = fill(&stats);
        println!("{name:<20} {map:>10} {m:>14} {e:>12} {:>8.2}", m as f64 / e as f64);
        assert!(m > 0 && e > 0, "{name}: {m} / {e}");
        rows.push((name, m, e, stats));
    }
    let find = |n: &str| rows.iter().find(|r| r.0 == n).unwrap();
    let (williams, gated, stencil) = (find("sm-williams"), find("sm-gated"), find("sm-stencil"));
    assert_eq!(williams.1, gated.1, "the same light pass");
    assert_eq!(stencil.1, gated.1, "the same light pass");
    assert_eq!(stencil.2, 3 * gated.2, "the stencil form rasterizes the eye view three times");
    assert_eq!(find("sm-soft").1, gated.1, "PCSS renders the yard's light pass of the fixed-function forms");
    assert_eq!(find("sm-pcf-4x4").1, find("sm-pcf-2x2").1, "the same 256² light pass (only its offset differs)");
    // The cube's six light passes are the frame's; the build-time copy path (render_depth_cube,
    // glCopyTexSubImage into each face) rasterizes the same fragments pass by pass.
    let omni = &find("sm-omni").3;
    let face_passes: Vec<_> = omni.passes.iter().filter(|p| p.name.starts_with("shadow cube face")).collect();
    assert_eq!(face_passes.len(), 6, "six light passes in sm-omni's frame");
    let world = ring_world(16.0 / 9.0);
    let meshes: Vec<_> =
        world.objects.iter().filter(|o| o.casts).map(|o| (o.mesh.to_mesh(), o.world_from_object)).collect();
    let casters: Vec<Caster<'_>> = meshes
        .iter()
        .map(|(m, w)| Caster { attributes: &m.attributes, indices: m.indices.as_deref(), world_from_object: *w })
        .collect();
    let bias = ShadowBias { slope: 2.0, units: 4.0, ..ShadowBias::NONE };
    let (_, copied) = render_depth_cube(&renderer, 512, Vec3::new(0.0, 1.2, 0.0), 0.1, 12.0, &casters, &bias).unwrap();
    assert_eq!(copied.passes.len(), 6);
    for (frame, copy) in face_passes.iter().zip(&copied.passes) {
        assert_eq!(frame.name, copy.name);
        assert_eq!(frame.fragments_rasterized, copy.fragments_rasterized, "{}", frame.name);
        assert_eq!(frame.fragments_passed, copy.fragments_passed, "{}", frame.name);
    }
}

/// The window depth of a perspective map at distance `z` (the inverse of `linear_depth`).
fn window_depth(z: f32, near: f32, far: f32) -> f32 {
    (far - near * far / z) / (far - near)
}

#[test]
fn pcss_penumbra_widens_with_the_distance_from_the_blocker() {
    use softgpu_techniques::shadow_map::{linear_depth, pcss, Pcss};
    let (near, far, size) = (1.0f32, 12.0f32, 256u32);
    let params = Pcss { light_size: 0.42, near, far, search_kernel: 6, filter_kernel: 6, max_texels: 64.0 };
    let receiver = 8.0f32;
    // The blocker's edge halfway across s; the receiver is everywhere behind it.
    let width_for = |blocker: f32| -> usize {
        let depths: Vec<f64> = (0..size * size)
            .map(|k| if (k % size) < size / 2 { window_depth(blocker, near, far) as f64 } else { 1.0 })
            .collect();
        let map = depth_texture(TextureFormat::Depth32F, size, size, &depths);
        let r = window_depth(receiver, near, far);
        assert!((linear_depth(r, near, far) - receiver).abs() < 1e-3);
        let mut soft = 0;
        let mut previous = 0.0f32;
        for chunk in 0..16 {
            let s = stamp(|l| 0.3 + 0.4 * (chunk * 16 + l) as f32 / 256.0);
            let coords = [s, [0.5; STAMP_LANES], [r; STAMP_LANES]];
            let mut fetches = 0;
            let lit = pcss(&map, &params, &coords, 0xffff, &mut fetches);
            for v in lit {
                assert!(v >= previous - 1e-4, "the matte rises monotonically across the edge");
                previous = v;
                soft += (0.02 < v && v < 0.98) as usize;
            }
        }
        soft
    };
    let (near_blocker, far_blocker) = (width_for(3.0), width_for(7.0));
    // Expected penumbra light_size·(z_r − z_b)/(z_b z_r) of the map: 22 texels against 1.9.
    println!("penumbra samples (0.4 texel apart): blocker at 3: {near_blocker}, blocker at 7: {far_blocker}");
    assert!(near_blocker > 4 * far_blocker.max(1), "{near_blocker} vs {far_blocker}");
    assert!(far_blocker >= 1, "a blocker near the receiver still gives a (narrow) soft edge");
}

#[test]
fn bad_map_sizes_are_errors_not_panics() {
    use softgpu_techniques::shadow_map::{render_depth_map, ShadowMapError};
    assert!(shadow_mask_scene(320, 180, 0, ShadowBias::NONE).is_none(), "a 0² map cannot be made");
    assert!(shadow_mask_scene(320, 180, 1 << 20, ShadowBias::NONE).is_none(), "a 2^20² map cannot be made");
    let renderer = Renderer::new(1).unwrap();
    let light = LightView::spot(Vec3::new(0.0, 5.0, 0.0), Vec3::ZERO, Vec3::Z, 60.0, 1.0, 10.0);
    for size in [0, 1 << 20] {
        let result = render_depth_map(&renderer, size, &light, &[], &ShadowBias::NONE);
        let error = result.expect_err("an error");
        assert!(matches!(error, ShadowMapError::Target(_)), "{size}: {error}");
        assert!(error.to_string().contains("shadow map target"), "{error}");
    }
    // One texel and no casters: a map of the far plane, everything lit.
    let (map, stats) = render_depth_map(&renderer, 1, &light, &[], &ShadowBias::NONE).unwrap();
    assert_eq!(stored_depths(&map), vec![1.0]);
    assert_eq!(stats.total().fragments_rasterized, 0);
}
