//! Issue 6, "Verify, with numbers": on one scene, the yard of the shadow-map built-ins, the
//! fraction of pixels where shadow volumes and shadow maps (several resolutions × biases)
//! disagree with the ray-cast reference, and the fill cost of the volume passes against the
//! shadow map's light pass and the eye passes; and, on the field of the animated bias scenes,
//! how their three biases hold up frame by frame.
//!
//! The volume render is a [`ShadowRig`] built from [`yard_world`]: the same meshes placed in
//! world space, the same camera, the spot light's position as the rig's point light. The map
//! render is [`shadow_mask_scene`]. Both are masks (lit white, shadowed black), compared pixel
//! by pixel with `reference_mask` over the same world triangles.

#[path = "common/raycast.rs"]
mod raycast;

use glam::{Mat3, Mat4, Vec3};
use raycast::{compare, reference_mask, Agreement, RefCamera, Visibility};
use softgpu::{PassStats, Renderer};
use softgpu_scene::builtin::builtin;
use softgpu_scene::builtins::shadow_maps::{
    field_mask_scene, field_world, shadow_mask_scene, yard_world, ShadowLight, ShadowWorld,
};
use softgpu_scene::builtins::shadow_volumes::{rig_scene, RigCamera, RigLight, RigObject, Shading, ShadowRig};
use softgpu_scene::mesh_tools::TriangleMesh;
use softgpu_scene::shadow_volume::{VolumeMethod, VolumeTest};
use softgpu_techniques::shadow_map::ShadowBias;

const W: u32 = 320;
const H: u32 = 180;

/// The yard's camera as a look-at (the matrices `yard_world` builds, from the same numbers).
const YARD_EYE: Vec3 = Vec3::new(0.0, 3.0, 5.8);
const YARD_TARGET: Vec3 = Vec3::new(0.0, 0.3, 0.0);

fn yard() -> ShadowWorld {
    yard_world(W as f32 / H as f32)
}

fn yard_light(world: &ShadowWorld) -> Vec3 {
    match world.light {
        ShadowLight::Spot { position, .. } => position,
        other => panic!("the yard's light is a spot light, not {other:?}"),
    }
}

/// `mesh` with positions transformed by `world` and normals by its inverse transpose.
fn transformed(mesh: &TriangleMesh, world: Mat4) -> TriangleMesh {
    let normal_matrix = Mat3::from_mat4(world).inverse().transpose();
    TriangleMesh {
        positions: mesh.positions.iter().map(|&p| world.transform_point3(Vec3::from(p)).to_array()).collect(),
        normals: mesh.normals.iter().map(|&n| (normal_matrix * Vec3::from(n)).normalize_or_zero().to_array()).collect(),
        texcoords: mesh.texcoords.clone(),
        tangents: None,
        indices: mesh.indices.clone(),
    }
}

/// The yard as a shadow-volume rig: the ground receives, every other object casts (each is
/// closed once welded by position, which `shadow_volume` does).
fn yard_rig(method: VolumeMethod) -> ShadowRig {
    let world = yard();
    let camera = RigCamera { eye: YARD_EYE, target: YARD_TARGET, fov_y_degrees: 42.0, near: 0.5, far: Some(30.0) };
    let aspect = W as f32 / H as f32;
    // The rig's camera must be the yard's: same view, same projection.
    assert!(camera.eye_from_world().abs_diff_eq(world.eye_from_world, 1e-6));
    assert!(camera.clip_from_eye(aspect).abs_diff_eq(world.clip_from_eye, 1e-6));
    let objects = world
        .objects
        .iter()
        .enumerate()
        .map(|(k, o)| RigObject {
            name: ["ground", "box", "ball", "ring", "post"].get(k).copied().unwrap_or("object"),
            mesh: transformed(&o.mesh, o.world_from_object),
            color: o.diffuse,
            caster: k > 0 && o.casts,
        })
        .collect();
    let light = yard_light(&world);
    ShadowRig {
        objects,
        lights: vec![RigLight { position: light.to_array(), color: [1.0; 4] }],
        camera,
        method,
        left_method: None,
        stencil_bits: 8,
        ambient: 0.22,
    }
}

/// The reference over the rig's world triangles (the same as the map scene's, placed in f32).
fn yard_reference(rig: &ShadowRig) -> Vec<Visibility> {
    let clip_from_world = rig.camera.clip_from_world(W as f32 / H as f32).as_dmat4().to_cols_array_2d();
    let camera = RefCamera { clip_from_world, viewport: [0, 0, W as i64, H as i64], width: W, height: H };
    reference_mask(&rig.world_triangles(), &camera, rig.lights[0].position.map(f64::from))
}

/// Decodes a mask image: `lit` and `shadowed` RGB, anything else `background` (counted when it
/// is not the expected background either).
fn decode(rgba: &[u8], background: [u8; 3]) -> (Vec<Visibility>, usize) {
    let mut other = 0;
    let mask = rgba
        .chunks(4)
        .map(|p| match [p[0], p[1], p[2]] {
            [255, 255, 255] => Visibility::Lit,
            [0, 0, 0] => Visibility::Shadowed,
            rgb => {
                other += (rgb != background) as usize;
                Visibility::Background
            }
        })
        .collect();
    (mask, other)
}

fn volume_agreement(rig: &ShadowRig, reference: &[Visibility], renderer: &Renderer) -> Agreement {
    let scene =
        rig_scene(rig, "yard volumes", "", W, H, Shading::Mask { light: 0 }).expect("the yard's casters are closed");
    let rgba = scene.render(renderer).unwrap().0.read_rgba8_top_down().unwrap();
    let (mask, other) = decode(&rgba, [0, 0, 255]);
    assert_eq!(other, 0, "volume mask pixels neither black, white nor blue");
    compare(&mask, reference, W as usize, H as usize)
}

/// The mask's background as stored: the top-left pixel, which is sky, grey 0.5 in unorm8.
fn sky_grey(rgba: &[u8]) -> [u8; 3] {
    let grey = [rgba[0], rgba[1], rgba[2]];
    assert!(grey[0] == grey[1] && grey[1] == grey[2] && (127..=128).contains(&grey[0]), "sky {grey:?}");
    grey
}

fn map_agreement(map_size: u32, bias: ShadowBias, reference: &[Visibility], renderer: &Renderer) -> Agreement {
    let scene = shadow_mask_scene(W, H, map_size, bias).unwrap();
    let rgba = scene.render(renderer).unwrap().0.read_rgba8_top_down().unwrap();
    let grey = sky_grey(&rgba);
    let (mask, other) = decode(&rgba, grey);
    assert_eq!(other, 0, "map mask pixels neither black, white nor grey {grey:?}");
    compare(&mask, reference, W as usize, H as usize)
}

fn header(title: &str) {
    eprintln!(
        "{title:<52} {:>6} {:>7} {:>8} {:>6} {:>9} {:>10} {:>9} {:>8}",
        "pixels", "surface", "shadowed", "edge", "wrong-in", "wrong-edge", "in %", "all %"
    );
}

fn row(label: &str, a: &Agreement) {
    eprintln!(
        "{label:<52} {:>6} {:>7} {:>8} {:>6} {:>9} {:>10} {:>8.3}% {:>7.3}%",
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

/// One world unit of the spot's map at `map_size`: the frustum's width at the aim point
/// (80° wide, |target − light| away) over the texels.
fn texel_world(map_size: u32) -> f32 {
    let world = yard();
    let ShadowLight::Spot { position, target, .. } = world.light else { unreachable!() };
    2.0 * (position - target).length() * 40f32.to_radians().tan() / map_size as f32
}

/// The biases of the table: none, then too small, right and too large of each kind. The slope
/// term follows the map's resolution by itself, so its numbers are fixed; the right constant is
/// tuned per resolution: 1e-3 of the depth range from 1024² up, grown with the texel below (the
/// last row keeps 1e-3 at every size, too small at 256²; halving it at 2048² was worse, 219
/// wrong pixels against 115); the normal offset is given in texels of the map.
fn biases(map_size: u32) -> Vec<(String, &'static str, ShadowBias)> {
    let none = ShadowBias::NONE;
    let texel = texel_world(map_size);
    let right_constant = 1e-3 * (1024.0 / map_size as f32).max(1.0);
    let constant = |c| ShadowBias { constant: c, ..none };
    let slope = |factor, units| ShadowBias { slope: factor, units, ..none };
    let normal = |texels: f32| ShadowBias { normal_offset: texels * texel, ..none };
    vec![
        ("none".into(), "none", none),
        ("constant 1e-5".into(), "small", constant(1e-5)),
        (format!("constant {right_constant:.1e}"), "right", constant(right_constant)),
        ("constant 0.05".into(), "large", constant(0.05)),
        ("slope (0.25, 1)".into(), "small", slope(0.25, 1.0)),
        ("slope (1.5, 4)".into(), "right", slope(1.5, 4.0)),
        ("slope (30, 2000)".into(), "large", slope(30.0, 2000.0)),
        ("normal 0.1 texel".into(), "small", normal(0.1)),
        ("normal 1.5 texels".into(), "right", normal(1.5)),
        ("normal 40 texels".into(), "large", normal(40.0)),
        (
            "slope (1.5, 4) + normal 0.5 tx".into(),
            "right",
            ShadowBias { normal_offset: 0.5 * texel, ..slope(1.5, 4.0) },
        ),
        ("constant 1e-3 at every size".into(), "1024's", constant(1e-3)),
    ]
}

const MAP_SIZES: [u32; 4] = [256, 512, 1024, 2048];

fn wrong(a: &Agreement) -> usize {
    a.interior_disagree + a.edge_disagree
}

#[test]
fn shadow_volumes_and_maps_against_the_ray_cast_reference() {
    let renderer = Renderer::new(2).unwrap();
    let zfail = yard_rig(VolumeMethod::ZFAIL);
    let reference = yard_reference(&zfail);
    header("yard: method / bias");
    let mut volumes = Vec::new();
    for method in [VolumeMethod::ZFAIL, VolumeMethod::ZPASS] {
        let a = volume_agreement(&yard_rig(method), &reference, &renderer);
        let name = if method.test == VolumeTest::ZFail { "z-fail" } else { "z-pass" };
        row(&format!("volumes, {name} (wrap, two-sided)"), &a);
        assert!(a.shadowed > 2000, "the yard should show shadow: {a:?}");
        // Exact but for one isolated pixel today, (99, 70), whose centre lies 0.00015 px from
        // the box's far top edge as the eye sees it, an edge that is also a silhouette from the
        // light. The reference's ray passes just beyond it to the lit ground; the pipeline
        // (vertices snapped to 1/256 px) finds the box's top there, where the side quad of its
        // volume leaving that edge counts (drawn alone, it sets the stencil there). An edge
        // pixel in truth, which `compare` counts as interior because both sides are lit.
        assert!(a.interior_disagree <= 1, "{name}: {a:?}");
        assert!(a.edge_disagree <= a.pixels / 1000, "{name}: {a:?}");
        volumes.push(a);
    }
    let mut right_slope = Vec::new();
    for map_size in MAP_SIZES {
        let rows: Vec<(String, &str, Agreement)> = biases(map_size)
            .into_iter()
            .map(|(label, role, bias)| {
                let a = map_agreement(map_size, bias, &reference, &renderer);
                row(&format!("map {map_size}, {label} ({role})"), &a);
                (label, role, a)
            })
            .collect();
        let none = rows[0].2;
        // No bias: acne over a good part of the lit surfaces, whatever the resolution.
        assert!(none.interior_fraction() > 0.2, "{map_size}: {none:?}");
        // Per kind (small, right, large in rows 1 + 3k ..): right beats none and too large.
        for kind in rows[1..10].chunks(3) {
            let (right, large) = (&kind[1], &kind[2]);
            assert!(wrong(&right.2) < wrong(&none), "{map_size}: {} against none", right.0);
            assert!(wrong(&right.2) < wrong(&large.2), "{map_size}: {} against {}", right.0, large.0);
            assert!(wrong(&right.2) < wrong(&kind[0].2), "{map_size}: {} against {}", right.0, kind[0].0);
        }
        // Even the best map is wrong on more pixels than the volumes.
        for (label, _, a) in &rows {
            assert!(wrong(a) > 10 * wrong(&volumes[0]).max(1), "{map_size}, {label}: {a:?}");
        }
        right_slope.push(wrong(&rows[5].2));
        if map_size == 256 {
            // One constant does not suit every resolution: 1024's right value acnes at 256².
            assert!(wrong(&rows[11].2) > 10 * wrong(&rows[2].2), "{:?} against {:?}", rows[11], rows[2]);
        }
    }
    // The right slope-scaled bias improves with the resolution (edge texels shrink).
    assert!(right_slope.windows(2).all(|w| w[1] <= w[0]), "{right_slope:?}");
}

/// How the three bias settings of the animated scenes (sm-bias-acne, sm-bias-peter-pan,
/// sm-bias-right: none, a constant 0.05, polygon offset (1.5, 4) with a half-texel normal
/// offset) hold up as the field's directional light moves: each frame's 1024² mask against the
/// reference, whose light stands in for the directional one 2000 units away along it (the
/// shadow rays' 1e-6 start is 2 mm; the rays' directions differ by at most 2.5 mrad).
#[test]
fn animated_biases_against_the_ray_cast_reference() {
    use softgpu_scene::builtins::shadow_maps::{PETER_PAN_BIAS, RIGHT_BIAS};
    let renderer = Renderer::new(2).unwrap();
    let aspect = W as f32 / H as f32;
    let settings =
        [("none (acne)", ShadowBias::NONE), ("constant 0.05 (peter-pan)", PETER_PAN_BIAS), ("right", RIGHT_BIAS)];
    header("field (animated light): frame, map, bias");
    let mut worst = [0usize; 3];
    let mut shadowed = 0; // reference pixels in shadow, over the frames (fewest at frame 18, lit from behind the camera)
    for frame in [0, 3, 6, 9, 12, 15, 18, 21] {
        let world = field_world(aspect, frame);
        let ShadowLight::Directional { towards_light } = world.light else {
            panic!("the field's light is directional")
        };
        let triangles: Vec<[[f32; 3]; 3]> = world
            .objects
            .iter()
            .flat_map(|o| {
                o.mesh.indices.chunks(3).map(move |t| {
                    [0, 1, 2].map(|k| {
                        o.world_from_object.transform_point3(Vec3::from(o.mesh.positions[t[k] as usize])).to_array()
                    })
                })
            })
            .collect();
        let clip_from_world = (world.clip_from_eye * world.eye_from_world).as_dmat4().to_cols_array_2d();
        let camera = RefCamera { clip_from_world, viewport: [0, 0, W as i64, H as i64], width: W, height: H };
        let light = (towards_light.as_dvec3().normalize() * 2000.0).to_array();
        let reference = reference_mask(&triangles, &camera, light);
        let mut wrongs = Vec::new();
        for (k, (label, bias)) in settings.iter().enumerate() {
            let rgba = field_mask_scene(W, H, 1024, *bias, frame)
                .unwrap()
                .render(&renderer)
                .unwrap()
                .0
                .read_rgba8_top_down()
                .unwrap();
            let grey = sky_grey(&rgba);
            let (mask, other) = decode(&rgba, grey);
            assert_eq!(other, 0, "frame {frame}: mask pixels neither black, white nor grey {grey:?}");
            let a = compare(&mask, &reference, W as usize, H as usize);
            row(&format!("field frame {frame:>2}, map 1024, {label}"), &a);
            shadowed += (k == 0) as usize * a.shadowed;
            worst[k] = worst[k].max(wrong(&a));
            wrongs.push(wrong(&a));
        }
        // The light grazes: no bias acnes a good part of the lit ground at every frame; the
        // right bias beats none and too much at every frame.
        assert!(wrongs[0] > 10_000, "frame {frame}: {wrongs:?}");
        assert!(wrongs[2] < wrongs[0] && wrongs[2] < wrongs[1], "frame {frame}: {wrongs:?}");
    }
    eprintln!("worst frame: none {} px, peter-pan {} px, right {} px", worst[0], worst[1], worst[2]);
    assert!(shadowed > 10_000, "the field should show shadow: {shadowed} px over the frames");
}

/// Sums the passes whose names start with one of `prefixes`.
fn sum(passes: &[PassStats], prefixes: &[&str]) -> PassStats {
    let mut total = PassStats::named(prefixes[0]);
    for p in passes.iter().filter(|p| prefixes.iter().any(|prefix| p.name.starts_with(prefix))) {
        total.accumulate(p);
    }
    total
}

fn fill_header(first: &str) {
    eprintln!("{first:<40} {:>9} {:>11} {:>12} {:>12} {:>10}", "eye", "eye fr", "shadow fr", "shadow/eye", "fr/eye px");
}

fn fill_row(label: &str, (w, h): (u32, u32), eye: u64, shadow: u64) {
    eprintln!(
        "{label:<40} {:>9} {eye:>11} {shadow:>12} {:>12.2} {:>10.2}",
        format!("{w}x{h}"),
        shadow as f64 / eye.max(1) as f64,
        shadow as f64 / (w * h) as f64
    );
}

/// Fragments rasterized by the shadow passes (the volumes' stencil passes, the map's light
/// pass) against the eye passes (ambient and lit passes, or the map's eye pass), for the yard
/// at three eye sizes and, for the map's light pass, four map sizes.
#[test]
fn fill_cost_of_volumes_against_the_map_and_eye_passes() {
    let renderer = Renderer::new(2).unwrap();
    let eye_sizes = [(320, 180), (640, 360), (1280, 720)];
    fill_header("yard: technique (shadow passes)");
    let mut volume_fill = Vec::new();
    let mut map_fill: Vec<(u64, u64)> = Vec::new();
    for (w, h) in eye_sizes {
        let scene = rig_scene(&yard_rig(VolumeMethod::ZFAIL), "yard volumes", "", w, h, Shading::Lit).unwrap();
        let (_, stats) = scene.render(&renderer).unwrap();
        let eye = sum(&stats.passes, &["ambient", "light:"]).fragments_rasterized;
        let volume = sum(&stats.passes, &["shadow volumes"]).fragments_rasterized;
        let ambient = sum(&stats.passes, &["ambient"]).fragments_rasterized;
        fill_row("volumes z-fail (stencil passes)", (w, h), eye, volume);
        volume_fill.push((ambient, volume));
    }
    for (w, h) in eye_sizes {
        let (_, stats) = builtin("sm-gated", Some((w, h))).unwrap().render(&renderer).unwrap();
        let eye = sum(&stats.passes, &["eye"]).fragments_rasterized;
        let map = sum(&stats.passes, &["shadow map"]).fragments_rasterized;
        fill_row("sm-gated, 1024² map (light pass)", (w, h), eye, map);
        map_fill.push((eye, map));
    }
    let mut by_map_size = Vec::new();
    for map_size in MAP_SIZES {
        let scene =
            shadow_mask_scene(W, H, map_size, ShadowBias { slope: 1.5, units: 4.0, ..ShadowBias::NONE }).unwrap();
        let (_, stats) = scene.render(&renderer).unwrap();
        let eye = sum(&stats.passes, &["eye"]).fragments_rasterized;
        let map = sum(&stats.passes, &["shadow map"]).fragments_rasterized;
        fill_row(&format!("mask, {map_size}² map (light pass)"), (W, H), eye, map);
        by_map_size.push(map);
    }
    let about_4x = |a: u64, b: u64| (3.8..4.2).contains(&(b as f64 / a as f64));
    // The volumes' fill follows the eye image (1.44 fragments per eye pixel today), more than
    // one eye pass redrawn (the ambient pass: 1.75 times today)...
    for (&(ambient, volume), &(w, h)) in volume_fill.iter().zip(&eye_sizes) {
        assert!(volume > ambient, "{w}x{h}: volumes {volume} fragments, ambient pass {ambient}");
    }
    assert!(volume_fill.windows(2).all(|p| about_4x(p[0].1, p[1].1)), "{volume_fill:?}");
    // ...the map's light pass follows the map, whatever the eye size...
    assert!(map_fill.iter().all(|&(_, map)| map == map_fill[0].1), "{map_fill:?}");
    assert_eq!(by_map_size[2], map_fill[0].1, "the mask scene's 1024² light pass is sm-gated's");
    assert!(by_map_size.windows(2).all(|p| about_4x(p[0], p[1])), "{by_map_size:?}");
    // ...so a 1024² map costs more fill than the volumes at 320x180, less at 1280x720.
    assert!(map_fill[0].1 > volume_fill[0].1, "{map_fill:?} {volume_fill:?}");
    assert!(map_fill[2].1 < volume_fill[2].1, "{map_fill:?} {volume_fill:?}");
}

/// The same split for every sv-* and sm-* built-in at its own size: volume passes against the
/// ambient and lit passes, the map's light pass against the eye passes (0 where the scene
/// renders its map when it is built, outside the frame's statistics).
#[test]
fn fill_cost_per_built_in() {
    let renderer = Renderer::new(2).unwrap();
    fill_header("built-in (shadow passes)");
    for info in softgpu_scene::builtins::shadow_volumes::INFOS.iter().chain(softgpu_scene::builtins::shadow_maps::INFOS)
    {
        let (_, stats) = builtin(info.name, None).unwrap().render(&renderer).unwrap();
        let volumes = info.name.starts_with("sv-");
        let (eye, shadow) = if volumes {
            (sum(&stats.passes, &["ambient", "light:"]), sum(&stats.passes, &["shadow volumes"]))
        } else {
            (sum(&stats.passes, &["eye"]), sum(&stats.passes, &["shadow map"]))
        };
        let kind = if volumes {
            "volumes"
        } else if stats.passes.iter().any(|p| p.name.starts_with("shadow map")) {
            "light pass"
        } else {
            "map built with the scene"
        };
        fill_row(&format!("{} ({kind})", info.name), info.size, eye.fragments_rasterized, shadow.fragments_rasterized);
        assert!(eye.fragments_rasterized > 0, "{}", info.name);
        if volumes || stats.passes.iter().any(|p| p.name.starts_with("shadow map")) {
            assert!(shadow.fragments_rasterized > 0, "{}: {shadow:?}", info.name);
        }
    }
}
