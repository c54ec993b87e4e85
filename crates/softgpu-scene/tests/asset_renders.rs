//! Renders of the shared Khronos test assets through `model::model_scene`, checked at probe pixels.

mod common;

use std::path::PathBuf;

use glam::{Vec3, Vec4};
use softgpu::WrapMode;
use softgpu_scene::gltf_import::{self, ImportedScene};
use softgpu_scene::model::{self, ModelCamera, ModelOptions};
use softgpu_scene::Scene;

fn assets() -> PathBuf {
    common::assets_with("Box")
}

fn asset(rel: &str) -> PathBuf {
    let p = assets().join(rel);
    assert!(p.is_file(), "asset missing: {}", p.display());
    p
}

/// A rendered image, rows top-down.
struct Image {
    width: u32,
    height: u32,
    rgba: Vec<u8>,
}

impl Image {
    fn at(&self, x: i32, y: i32) -> [u8; 4] {
        let (x, y) = (x.clamp(0, self.width as i32 - 1) as usize, y.clamp(0, self.height as i32 - 1) as usize);
        let i = (y * self.width as usize + x) * 4;
        [self.rgba[i], self.rgba[i + 1], self.rgba[i + 2], self.rgba[i + 3]]
    }
}

fn out_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../target")));
    let dir = target.join("asset-renders");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Renders on one worker and writes `target/asset-renders/<name>.png`.
fn render(name: &str, scene: &Scene) -> Image {
    let (target, _) = scene.render(&softgpu::Renderer::new(1).unwrap()).unwrap_or_else(|e| panic!("{name}: {e}"));
    let (width, height) = (target.width(), target.height());
    let rgba = target.read_rgba8_top_down().expect("an RGBA8 colour buffer");
    softgpu_scene::image::write_png_rgba8(&out_dir().join(format!("{name}.png")), width, height, &rgba).unwrap();
    Image { width, height, rgba }
}

/// The pixel (x right, y down) where the world point `p` lands with the first draw's matrices.
fn project(scene: &Scene, p: Vec3) -> (i32, i32) {
    let program = &scene.programs[0];
    let clip = program.clip_from_eye * program.eye_from_object * Vec4::new(p.x, p.y, p.z, 1.0);
    let ndc = clip / clip.w;
    let (w, h) = (scene.framebuffer.width as f32, scene.framebuffer.height as f32);
    (((ndc.x + 1.0) * 0.5 * w).floor() as i32, ((1.0 - ndc.y) * 0.5 * h).floor() as i32)
}

fn load(rel: &str) -> ImportedScene {
    gltf_import::load(&asset(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn render_imported(name: &str, scene: &ImportedScene, options: &ModelOptions) -> (Scene, Image) {
    let scene = model::gltf_scene(name, scene, options).unwrap_or_else(|e| panic!("{name}: {e}"));
    let image = render(name, &scene);
    (scene, image)
}

/// A pixel rectangle [x0, x1) × [y0, y1).
#[derive(Clone, Copy, Debug)]
struct Rect {
    x0: i32,
    y0: i32,
    x1: i32,
    y1: i32,
}

impl Rect {
    /// The projected bounds of world points.
    fn of(scene: &Scene, points: impl IntoIterator<Item = Vec3>) -> Rect {
        let mut r = Rect { x0: i32::MAX, y0: i32::MAX, x1: i32::MIN, y1: i32::MIN };
        for p in points {
            let (x, y) = project(scene, p);
            r = Rect { x0: r.x0.min(x), y0: r.y0.min(y), x1: r.x1.max(x + 1), y1: r.y1.max(y + 1) };
        }
        r
    }

    /// Shrunk by `f` of its size on every side.
    fn inset(self, f: f32) -> Rect {
        let (dx, dy) = (((self.x1 - self.x0) as f32 * f) as i32, ((self.y1 - self.y0) as f32 * f) as i32);
        Rect { x0: self.x0 + dx, y0: self.y0 + dy, x1: self.x1 - dx, y1: self.y1 - dy }
    }

    fn pixels(self) -> impl Iterator<Item = (i32, i32)> {
        (self.y0..self.y1).flat_map(move |y| (self.x0..self.x1).map(move |x| (x, y)))
    }
}

fn is_red(p: [u8; 4]) -> bool {
    p[0] > 150 && p[1] < 100 && p[2] < 100
}

fn is_green(p: [u8; 4]) -> bool {
    p[1] > 130 && p[0] < 110 && p[2] < 110
}

/// The fraction of the pixels of `rect` that satisfy `f`.
fn fraction(image: &Image, rect: Rect, f: impl Fn([u8; 4]) -> bool) -> f32 {
    let (mut hit, mut all) = (0, 0);
    for (x, y) in rect.pixels() {
        all += 1;
        hit += usize::from(f(image.at(x, y)));
    }
    assert!(all > 20, "probe rectangle {rect:?} is too small");
    hit as f32 / all as f32
}

fn world_points(p: &gltf_import::ImportedPrimitive) -> Vec<Vec3> {
    p.to_world_triangles().positions.into_iter().map(Vec3::from).collect()
}

/// The world vertices of a primitive's triangles whose centroid lies left (`left`) or right of
/// the middle of its x range: the two boxes of a row.
fn half(p: &gltf_import::ImportedPrimitive, left: bool) -> Vec<Vec3> {
    let w = p.to_world_triangles();
    let points: Vec<Vec3> = w.positions.iter().map(|&v| Vec3::from(v)).collect();
    let (lo, hi) = p.world_bounds().unwrap();
    let mid = 0.5 * (lo.x + hi.x);
    w.indices
        .chunks_exact(3)
        .filter(|t| ((t.iter().map(|&i| points[i as usize].x).sum::<f32>() / 3.0) < mid) == left)
        .flat_map(|t| t.iter().map(|&i| points[i as usize]).collect::<Vec<_>>())
        .collect()
}

fn primitive<'a>(scene: &'a ImportedScene, mesh: &str) -> &'a gltf_import::ImportedPrimitive {
    scene.meshes.iter().find(|m| m.name.contains(&format!("/{mesh}#"))).unwrap_or_else(|| panic!("no mesh {mesh}"))
}

const SIZE: Option<(u32, u32)> = Some((320, 240));

fn front(unlit: bool) -> ModelOptions {
    ModelOptions { size: SIZE, view_direction: Some(Vec3::Z), unlit, ..Default::default() }
}

/// TextureSettingsTest, unlit, seen from the front. Each row mesh has a "Test" box (left) and a
/// "Sample pass" box (right). With the file's wrap modes the clamp tests are solid green and the
/// repeat / mirror tests show green checks, never red. Forcing each other wrap mode onto the
/// tested axis turns red on in the Test box (clamp: the X of repeat/mirror; repeat and mirror:
/// the other's X or clamp's solid red), while the Sample box stays red-free.
#[test]
fn texture_settings_wrap_modes_at_probe_boxes() {
    let file = load("TextureSettingsTest/glTF/TextureSettingsTest.gltf");
    let rows = [
        ("TextureClampMeshS", WrapMode::ClampToEdge, true),
        ("TextureClampMeshT", WrapMode::ClampToEdge, false),
        ("TextureRepeatMeshS", WrapMode::Repeat, true),
        ("TextureRepeatMeshT", WrapMode::Repeat, false),
        ("TextureMirrorMeshS", WrapMode::MirroredRepeat, true),
        ("TextureMirrorMeshT", WrapMode::MirroredRepeat, false),
    ];
    let (scene, image) = render_imported("texture-settings", &file, &front(true));
    for (mesh, mode, on_s) in rows {
        let p = primitive(&file, mesh);
        let material = &file.materials[p.material.unwrap()];
        let sampler = material.base_color.as_ref().unwrap().sampler;
        assert_eq!(if on_s { sampler.wrap_s } else { sampler.wrap_t }, mode, "{mesh}: the file's mode");
        let test = Rect::of(&scene, half(p, true)).inset(0.12);
        let sample = Rect::of(&scene, half(p, false)).inset(0.12);
        for (what, rect) in [("test", test), ("sample", sample)] {
            let (green, red) = (fraction(&image, rect, is_green), fraction(&image, rect, is_red));
            assert!(red < 0.01, "{mesh} {what} box {rect:?}: {red} red");
            if mode == WrapMode::ClampToEdge {
                // The edge texels (a green bar) stretched over the whole box.
                assert!(green > 0.9, "{mesh} {what} box {rect:?}: only {green} green (solid green expected)");
            } else {
                assert!(green > 0.08 && green < 0.7, "{mesh} {what} box {rect:?}: {green} green (a check expected)");
            }
        }
    }
    for wrong in [WrapMode::ClampToEdge, WrapMode::Repeat, WrapMode::MirroredRepeat] {
        let mut changed = file.clone();
        for (mesh, _, on_s) in rows {
            let m = primitive(&file, mesh).material.unwrap();
            let sampler = &mut changed.materials[m].base_color.as_mut().unwrap().sampler;
            *(if on_s { &mut sampler.wrap_s } else { &mut sampler.wrap_t }) = wrong;
        }
        let name = format!("texture-settings-all-{wrong:?}").to_lowercase();
        let (scene, image) = render_imported(&name, &changed, &front(true));
        for (mesh, mode, _) in rows {
            let p = primitive(&file, mesh);
            let test = Rect::of(&scene, half(p, true)).inset(0.12);
            let sample = Rect::of(&scene, half(p, false)).inset(0.12);
            let (red_test, red_sample) = (fraction(&image, test, is_red), fraction(&image, sample, is_red));
            assert!(red_sample < 0.01, "{name}: {mesh} sample box turned red ({red_sample})");
            if wrong == mode {
                assert!(red_test < 0.01, "{name}: {mesh} test box: {red_test} red");
            } else {
                assert!(red_test > 0.05, "{name}: {mesh} test box {test:?} shows no red ({red_test}) with {wrong:?}");
            }
        }
    }
}

/// Mean luminance of a grid of offsets inside the disc of a sphere primitive.
fn disc_luminances(scene: &Scene, image: &Image, p: &gltf_import::ImportedPrimitive) -> Vec<f32> {
    let r = Rect::of(scene, world_points(p));
    let (cx, cy, radius) = ((r.x0 + r.x1) as f32 * 0.5, (r.y0 + r.y1) as f32 * 0.5, (r.x1 - r.x0) as f32 * 0.5);
    let mut out = Vec::new();
    for j in -4..=4 {
        for i in -4..=4 {
            let (dx, dy) = (i as f32 / 5.0, j as f32 / 5.0);
            if dx * dx + dy * dy > 0.7 {
                continue;
            }
            let px = image.at((cx + dx * radius) as i32, (cy + dy * radius) as i32);
            out.push(0.3 * px[0] as f32 + 0.59 * px[1] as f32 + 0.11 * px[2] as f32);
        }
    }
    out
}

fn mean_abs_difference(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f32>() / a.len() as f32
}

/// NegativeScaleTest, lit, from the front. The "scale 1.0" and "scale -1.0" rows (front, back and
/// sample boxes, single-sided) show green checks and no red: culling keeps the front faces of the
/// mirrored nodes. Ignoring the mirroring (`flips_winding` forced off) culls the wrong faces and
/// the -1.0 row shows red X marks. The double-sided spheres of the 1.0 and -1.0 columns are lit
/// the same (pixel luminances over each disc agree), and differ when the mirroring is ignored.
#[test]
fn negative_scale_keeps_front_faces_and_lighting() {
    let file = load("NegativeScaleTest/glTF/NegativeScaleTest.gltf");
    let (scene, image) = render_imported("negative-scale", &file, &front(false));
    let row =
        |names: &[&str]| Rect::of(&scene, names.iter().flat_map(|n| world_points(primitive(&file, n)))).inset(0.02);
    let positive = row(&["PositiveScaleTestMesh"]);
    let negative = row(&["NegativeScaleFrontMesh", "NegativeScaleBackMesh"]);
    for (what, rect) in [("scale 1.0", positive), ("scale -1.0", negative)] {
        let (green, red) = (fraction(&image, rect, is_green), fraction(&image, rect, is_red));
        assert!(red < 0.005, "{what} row {rect:?}: {red} red");
        assert!(green > 0.05, "{what} row {rect:?}: {green} green");
    }
    let spheres = |scene: &Scene, image: &Image, a: &str, b: &str| {
        let find = |node: &str| file.meshes.iter().find(|m| m.name.starts_with(&format!("{node}/"))).unwrap();
        (disc_luminances(scene, image, find(a)), disc_luminances(scene, image, find(b)))
    };
    for (a, b) in [("NotShiny1", "NotShinyMinus1"), ("Shiny1", "ShinyMinus1")] {
        let (la, lb) = spheres(&scene, &image, a, b);
        let d = mean_abs_difference(&la, &lb);
        assert!(d < 6.0, "{a} vs {b}: mean luminance difference {d}");
        assert!(la.iter().sum::<f32>() / la.len() as f32 > 60.0, "{a} is lit");
    }

    let mut ignored = file.clone();
    for m in &mut ignored.meshes {
        m.flips_winding = false;
    }
    let (scene, image) = render_imported("negative-scale-winding-ignored", &ignored, &front(false));
    assert!(fraction(&image, negative, is_red) > 0.02, "ignoring the mirroring must show red X marks");
    assert!(fraction(&image, positive, is_red) < 0.005);
    let (la, lb) = spheres(&scene, &image, "NotShiny1", "NotShinyMinus1");
    assert!(mean_abs_difference(&la, &lb) > 15.0, "ignoring the mirroring must change the sphere's lighting");
}

/// The eye position of a scene's first draw.
fn eye_of(scene: &Scene) -> Vec3 {
    scene.programs[0].eye_from_object.inverse().transform_point3(Vec3::ZERO)
}

/// MultiUVTest: the emissive texture (uv1.png: white text and a glTF logo on black) is read with
/// TEXCOORD_1 and ADDed on unit 1. Probes are points on the cube's visible faces where the
/// emissive image is bright (or black) over a 15×15-texel box around the point's TEXCOORD_1:
/// there every channel of the render is at least 60 brighter than the same scene without the
/// emissive texture, or saturated (≥ 250) (or equal within 6 per channel).
#[test]
fn multi_uv_emissive_uses_the_second_texcoord_set() {
    let file = load("MultiUVTest/glTF/MultiUVTest.gltf");
    let material = &file.materials[0];
    let emissive = material.emissive.as_ref().expect("emissive texture");
    assert_eq!(emissive.texcoord, 1, "MultiUVTest's emissive texture reads TEXCOORD_1");
    let options = ModelOptions { size: SIZE, ..Default::default() };
    let (scene, image) = render_imported("multi-uv", &file, &options);
    let mut plain = file.clone();
    plain.materials[0].emissive = None;
    let (_, base) = render_imported("multi-uv-no-emissive", &plain, &options);

    let (ew, eh, texels) = softgpu_scene::image::read_png_rgba8(&asset("MultiUVTest/glTF/uv1.png")).unwrap();
    let box_mean = |u: f32, v: f32| {
        let (cx, cy) = ((u * ew as f32) as i32, (v * eh as f32) as i32);
        let (mut sum, mut n) = (0.0, 0);
        for y in cy - 7..=cy + 7 {
            for x in cx - 7..=cx + 7 {
                let (x, y) = (x.clamp(0, ew as i32 - 1) as usize, y.clamp(0, eh as i32 - 1) as usize);
                let t = &texels[(y * ew as usize + x) * 4..][..3];
                sum += (t[0] as f32 + t[1] as f32 + t[2] as f32) / (3.0 * 255.0);
                n += 1;
            }
        }
        (sum / n as f32, sum == 0.0)
    };
    let p = &file.meshes[0];
    let w = p.to_world_triangles();
    let uv1 = p.texcoords1.as_ref().unwrap();
    let eye = eye_of(&scene);
    let (mut bright, mut bright_ok, mut dark, mut dark_ok) = (0, 0, 0, 0);
    for t in w.indices.chunks_exact(3) {
        let pos = [t[0], t[1], t[2]].map(|i| Vec3::from(w.positions[i as usize]));
        let face = (pos[1] - pos[0]).cross(pos[2] - pos[0]);
        if face.dot(eye - pos[0]) <= 0.0 {
            continue; // back face: hidden on the convex cube
        }
        for a in 1..24 {
            for b in 1..24 - a {
                let (fa, fb) = (a as f32 / 24.0, b as f32 / 24.0);
                let fc = 1.0 - fa - fb;
                if fc < 0.1 {
                    continue;
                }
                let point = pos[0] * fc + pos[1] * fa + pos[2] * fb;
                let uv = [0, 1]
                    .map(|k| uv1[t[0] as usize][k] * fc + uv1[t[1] as usize][k] * fa + uv1[t[2] as usize][k] * fb);
                let (mean, black) = box_mean(uv[0], uv[1]);
                let (x, y) = project(&scene, point);
                let (got, without) = (image.at(x, y), base.at(x, y));
                if mean > 0.5 {
                    bright += 1;
                    // ADD saturates: each channel gains 60 or reaches 250.
                    bright_ok += usize::from((0..3).all(|k| got[k] as i32 >= (without[k] as i32 + 60).min(250)));
                } else if black {
                    dark += 1;
                    dark_ok += usize::from((0..3).all(|k| (got[k] as i32 - without[k] as i32).abs() <= 6));
                }
            }
        }
    }
    assert!(bright >= 5 && dark >= 50, "too few probes: {bright} bright, {dark} dark");
    assert!(bright_ok as f32 >= 0.9 * bright as f32, "emissive shows at {bright_ok} of {bright} bright probes");
    assert!(dark_ok as f32 >= 0.95 * dark as f32, "black emissive changes {} of {dark} probes", dark - dark_ok);
}

/// TextureCoordinateTest, unlit, from the front: each of the four quads shows its corner of the
/// template image (glTF's top-left UV origin), upright. The checkerboard L of the image lies at the
/// quad's outer corner: a strip along the outer vertical edge (2–12 % in from that side, 12–35 % in
/// from the outer top or bottom edge) is over 15 % dark (black checks; the quads are otherwise
/// their bright material colour), the same strip at the diagonally opposite corner under 1 %.
#[test]
fn texture_coordinate_origin_shows_the_image_upright() {
    let file = load("TextureCoordinateTest/glTF/TextureCoordinateTest.gltf");
    let (scene, image) = render_imported("texture-coordinate", &file, &front(true));
    let dark = |p: [u8; 4]| p[0] as u32 + p[1] as u32 + p[2] as u32 <= 90;
    // (mesh, its outer corner: left?, top?)
    for (mesh, left, top) in [
        ("TopLeftMesh", true, true),
        ("TopRightMesh", false, true),
        ("BottomLeftMesh", true, false),
        ("BottomRightMesh", false, false),
    ] {
        let quad = Rect::of(&scene, world_points(primitive(&file, mesh))).inset(0.03);
        let (w, h) = ((quad.x1 - quad.x0) as f32, (quad.y1 - quad.y0) as f32);
        // The arm of the checker L along the vertical edge: 2–12 % in from the side `left`,
        // 12–35 % in from the edge `top` (clear of the small brackets at the corners).
        let arm = |left: bool, top: bool| {
            let (a, b) = ((w * 0.02) as i32, (w * 0.12) as i32);
            let (c, d) = ((h * 0.12) as i32, (h * 0.35) as i32);
            let (x0, x1) = if left { (quad.x0 + a, quad.x0 + b) } else { (quad.x1 - b, quad.x1 - a) };
            let (y0, y1) = if top { (quad.y0 + c, quad.y0 + d) } else { (quad.y1 - d, quad.y1 - c) };
            Rect { x0, y0, x1, y1 }
        };
        let (outer, inner) = (arm(left, top), arm(!left, !top));
        let (outer_dark, inner_dark) = (fraction(&image, outer, dark), fraction(&image, inner, dark));
        assert!(outer_dark > 0.15, "{mesh}: outer arm {outer:?} has {outer_dark} dark pixels");
        assert!(inner_dark < 0.01, "{mesh}: opposite arm {inner:?} has {inner_dark} dark pixels");
        // The middle shows the material colour (not the dark back plane).
        let (x, y) = ((quad.x0 + quad.x1) / 2, (quad.y0 + quad.y1) / 2 + (h * 0.1) as i32);
        let mid = image.at(x, y);
        assert!(mid.iter().take(3).any(|&c| c > 100), "{mesh}: middle {mid:?}");
    }
}

/// The pixels of an image that differ from the model scenes' clear colour.
fn object_mask(image: &Image) -> Vec<bool> {
    let clear = [41u8, 43, 51]; // (0.16, 0.17, 0.2) in unorm8
    image.rgba.chunks_exact(4).map(|p| (0..3).any(|k| (p[k] as i32 - clear[k] as i32).abs() > 2)).collect()
}

/// Avocado (about 6 cm): the automatic framing makes it cover 10–60 % of the picture, and a camera
/// at the same eye with a near plane 1000× closer and a far plane 1000× further sees exactly the
/// same silhouette (so no part was cut by the near or far plane).
#[test]
fn avocado_tiny_scale_is_framed_without_clipping() {
    let file = load("Avocado/glTF/Avocado.gltf");
    let options = ModelOptions { size: SIZE, ..Default::default() };
    let (scene, image) = render_imported("avocado", &file, &options);
    let mask = object_mask(&image);
    let covered = mask.iter().filter(|&&m| m).count() as f32 / mask.len() as f32;
    assert!(covered > 0.1 && covered < 0.6, "avocado covers {covered} of the picture");
    let (lo, hi) = file.world_bounds().unwrap();
    let eye = eye_of(&scene);
    let distance = (eye - (lo + hi) * 0.5).length();
    let camera = ModelCamera {
        eye,
        target: (lo + hi) * 0.5,
        up: Vec3::Y,
        fovy: 40f32.to_radians(),
        near: distance * 1e-3,
        far: distance * 1e3,
    };
    let (_, wide) =
        render_imported("avocado-wide-depth-range", &file, &ModelOptions { camera: Some(camera), ..options });
    let wide_mask = object_mask(&wide);
    let differ = mask.iter().zip(&wide_mask).filter(|(a, b)| a != b).count();
    assert_eq!(differ, 0, "{differ} pixels differ from the wide-depth-range render");
}

/// The teapot through `model::mesh_scene`: it covers a good part of the picture, the spout (+x)
/// is on the right of the body and the handle on the left.
#[test]
fn teapot_renders_upright() {
    let mesh = softgpu_scene::mesh_tools::teapot(2.0, 8);
    let options = ModelOptions { size: SIZE, view_direction: Some(Vec3::Z), ..Default::default() };
    let scene = model::mesh_scene("teapot", &mesh, [0.8, 0.5, 0.3, 1.0], &options).unwrap();
    let image = render("teapot-front", &scene);
    let mask = object_mask(&image);
    let covered = mask.iter().filter(|&&m| m).count() as f32 / mask.len() as f32;
    assert!(covered > 0.07 && covered < 0.7, "teapot covers {covered}");
    let at = |p: [f32; 3]| {
        let (x, y) = project(&scene, Vec3::from(p));
        mask[(y.clamp(0, 239) * 320 + x.clamp(0, 319)) as usize]
    };
    // Vertices at the middle of a body (4), handle (12) and spout (16) patch; empty space above
    // the spout tip, which is on the right (+x).
    let n = 8;
    let middle = |patch: usize| mesh.positions[patch * (n + 1) * (n + 1) + n / 2 * (n + 1) + n / 2];
    let (body, handle, spout) = (middle(4), middle(12), middle(16));
    assert!(handle[0] < -0.6 && spout[0] > 0.6, "handle at {handle:?}, spout at {spout:?}");
    assert!(at(body), "body");
    assert!(at(handle), "handle");
    assert!(at(spout), "spout");
    assert!(!at([0.95, 0.95, 0.0]), "above the spout");
}
