//! The glTF importer against the real Khronos sample assets in `shared/assets` (beside the
//! repository, i.e. `<repo>/../shared/assets`; else the directory in `SOFTGPU_ASSETS`). Missing
//! assets fail the tests, they are never skipped.

mod common;

use common::png_chunk;

use std::path::PathBuf;

use glam::Vec3;
use softgpu::{TextureFormat, WrapMode};
use softgpu_scene::gltf_import::{self, gl_texcoord, ImportError, ImportedScene};

fn assets() -> PathBuf {
    common::assets_with("Box")
}

fn asset(rel: &str) -> PathBuf {
    let p = assets().join(rel);
    assert!(p.is_file(), "asset missing: {}", p.display());
    p
}

fn load(rel: &str) -> ImportedScene {
    let p = asset(rel);
    gltf_import::load(&p).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("softgpu-gltf-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn size(scene: &ImportedScene) -> Vec3 {
    let (lo, hi) = scene.world_bounds().expect("no geometry");
    hi - lo
}

#[test]
fn box_glb_and_gltf_have_the_same_geometry() {
    let glb = load("Box/glTF-Binary/Box.glb");
    let gltf = load("Box/glTF/Box.gltf");
    assert_eq!(glb.meshes.len(), 1);
    assert_eq!(gltf.meshes.len(), 1);
    let (a, b) = (&glb.meshes[0], &gltf.meshes[0]);
    assert_eq!(a.positions.len(), 24);
    assert_eq!(a.indices.len(), 36);
    assert_eq!(a.positions.len(), b.positions.len());
    assert_eq!(a.indices, b.indices);
    assert_eq!(a.positions, b.positions);
    assert_eq!(a.normals, b.normals);
    assert_eq!(glb.world_bounds(), gltf.world_bounds());
    let (lo, hi) = a.object_bounds().unwrap();
    assert_eq!((lo, hi), (Vec3::splat(-0.5), Vec3::splat(0.5)));
    // The root node rotates Z-up to Y-up: world bounds are still the unit cube.
    let (wlo, whi) = glb.world_bounds().unwrap();
    assert!((wlo + Vec3::splat(0.5)).abs().max_element() < 1e-6 && (whi - Vec3::splat(0.5)).abs().max_element() < 1e-6);
    assert_eq!(glb.materials.len(), 1);
    assert!(glb.materials[0].base_color.is_none());
    assert!(!a.flips_winding);
}

fn face_agrees_with_normals(w: &gltf_import::WorldTriangles) -> (usize, usize) {
    let (mut agree, mut disagree) = (0, 0);
    for t in w.indices.chunks_exact(3) {
        let p = |i: u32| Vec3::from(w.positions[i as usize]);
        let n = |i: u32| Vec3::from(w.normals[i as usize]);
        let face = (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0]));
        if face.length() < 1e-9 {
            continue;
        }
        if face.dot(n(t[0]) + n(t[1]) + n(t[2])) > 0.0 {
            agree += 1;
        } else {
            disagree += 1;
        }
    }
    (agree, disagree)
}

#[test]
fn negative_scale_flips_winding_and_world_triangles_stay_ccw_front() {
    for rel in ["NegativeScaleTest/glTF/NegativeScaleTest.gltf", "NegativeScaleTest/glTF-Binary/NegativeScaleTest.glb"]
    {
        let scene = load(rel);
        let flips = |node: &str| {
            let p = scene
                .meshes
                .iter()
                .find(|m| m.name.starts_with(&format!("{node}/")))
                .unwrap_or_else(|| panic!("{rel}: no primitive of node {node}"));
            p.flips_winding
        };
        // One negative scale flips; a negative child of a negative parent does not.
        assert!(flips("NegativeScaleFront"));
        assert!(flips("NotShinyMinus1"));
        assert!(!flips("NotShiny1"));
        assert!(flips("Shiny1"));
        assert!(!flips("ShinyMinus1"));
        assert!(flips("Dark1"));
        assert!(!flips("DarkMinus1"));
        assert!(!flips("PositiveScaleTest"));
        let mut flipped = 0;
        for m in &scene.meshes {
            assert_eq!(m.flips_winding, m.world_from_object.determinant() < 0.0);
            let w = m.to_world_triangles();
            let (agree, disagree) = face_agrees_with_normals(&w);
            assert!(agree > 0, "{rel} {}: no triangles", m.name);
            assert_eq!(disagree, 0, "{rel} {}: {disagree} of {} triangles are CW-front", m.name, agree + disagree);
            if m.flips_winding {
                flipped += 1;
                // Without the reversal, every triangle would face against its normals.
                let unreversed = gltf_import::WorldTriangles { indices: m.indices.clone(), ..w.clone() };
                let (a, d) = face_agrees_with_normals(&unreversed);
                assert_eq!((a, d), (0, agree), "{rel} {}", m.name);
                if let (Some(t0), Some(t1)) = (&m.tangents, &w.tangents) {
                    assert!(t0.iter().zip(t1).all(|(a, b)| a[3] == -b[3]), "tangent w must flip");
                }
            }
        }
        assert!(flipped >= 4, "{rel}: {flipped} flipped primitives");
    }
}

#[test]
fn multi_uv_uses_both_texcoord_sets() {
    for rel in ["MultiUVTest/glTF/MultiUVTest.gltf", "MultiUVTest/glTF-Binary/MultiUVTest.glb"] {
        let scene = load(rel);
        assert_eq!(scene.meshes.len(), 1);
        let m = &scene.meshes[0];
        let uv0 = m.texcoords0.as_ref().expect("TEXCOORD_0");
        let uv1 = m.texcoords1.as_ref().expect("TEXCOORD_1");
        assert_eq!(uv0.len(), m.positions.len());
        assert_eq!(uv1.len(), m.positions.len());
        let differing = uv0.iter().zip(uv1).filter(|(a, b)| a != b).count();
        assert!(differing > uv0.len() / 2, "{rel}: only {differing} of {} uvs differ", uv0.len());
        assert!(m.tangents.is_some() && !m.tangents_generated, "MultiUVTest supplies tangents");
        let mat = &scene.materials[m.material.expect("material")];
        let base = mat.base_color.as_ref().expect("base colour texture");
        let emissive = mat.emissive.as_ref().expect("emissive texture");
        assert_eq!(base.texcoord, 0);
        assert_eq!(emissive.texcoord, 1);
        assert_ne!(base.image, emissive.image);
        for r in [base, emissive] {
            // An empty sampler object: REPEAT and the LINEAR_MIPMAP_LINEAR / LINEAR default.
            assert_eq!((r.sampler.wrap_s, r.sampler.wrap_t), (WrapMode::Repeat, WrapMode::Repeat));
            assert_eq!(r.sampler.min_filter, softgpu::MinFilter::LinearMipmapLinear);
            assert_eq!(r.sampler.mag_filter, softgpu::MagFilter::Linear);
            let t = scene.texture(r).expect("decoded");
            assert_eq!(t.format(), TextureFormat::Srgb8Alpha8);
            assert!(t.levels() > 1, "default sampler is LINEAR_MIPMAP_LINEAR: mipmaps generated");
            assert!(t.is_level_defined(t.levels() - 1));
        }
    }
}

#[test]
fn texture_coordinate_origin_is_top_left_and_rows_are_flipped() {
    let rel = "TextureCoordinateTest/glTF/TextureCoordinateTest.gltf";
    let scene = load(rel);
    let png = image::open(asset("TextureCoordinateTest/glTF/TextureCoordinateTemplate.png")).unwrap().into_rgba8();
    let (w, h) = png.dimensions();
    // The image is not symmetric top to bottom, so the flip is observable.
    let asymmetric = (0..h / 2)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| png.get_pixel(x, y) != png.get_pixel(x, h - 1 - y))
        .count();
    assert!(asymmetric > 1000, "{asymmetric} pixels differ from the vertical mirror");
    let top_right = scene.meshes.iter().find(|m| m.name.starts_with("TopRightObj/")).expect("TopRightObj");
    let mat = &scene.materials[top_right.material.unwrap()];
    let tex = scene.texture(mat.base_color.as_ref().unwrap()).unwrap();
    let level = tex.level(0, 0);
    assert_eq!((level.width, level.height), (w, h));
    // The vertex farthest up and right in the top-right quad has a uv at the image's top right
    // in glTF's convention: u near 1, v near 0 (v = 0 is the first image row).
    let uvs = top_right.texcoords0.as_ref().unwrap();
    let (i, _) = top_right
        .positions
        .iter()
        .enumerate()
        .map(|(i, p)| (i, p[0] + p[1]))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    let uv = uvs[i];
    assert!(uv[0] > 0.9 && uv[1] < 0.1, "top-right vertex uv {uv:?}");
    let st = gl_texcoord(uv);
    assert!(st[1] > 0.9, "flipped t {st:?}");
    // Every texel: softgpu row j holds image row h − 1 − j, so (s, t) = (u, 1 − v) samples the
    // image at (u, v).
    for j in (0..h).step_by(7) {
        for x in (0..w).step_by(5) {
            let p = png.get_pixel(x, h - 1 - j).0;
            let want = TextureFormat::Srgb8Alpha8.store(p.map(|c| c as f32 / 255.0));
            assert_eq!(level.texel(x, j, 0), want, "texel ({x}, {j})");
        }
    }
    // The known vertex's uv lands on the same colour in both conventions.
    let (px, py) = (((uv[0] * w as f32) as u32).min(w - 1), ((uv[1] * h as f32) as u32).min(h - 1));
    let (si, tj) = (((st[0] * w as f32) as u32).min(w - 1), ((st[1] * h as f32) as u32).min(h - 1));
    let want = TextureFormat::Srgb8Alpha8.store(png.get_pixel(px, py).0.map(|c| c as f32 / 255.0));
    assert_eq!(level.texel(si, tj, 0), want);
}

#[test]
fn texture_settings_samplers_map_to_wrap_modes() {
    use WrapMode::{ClampToEdge as C, MirroredRepeat as M, Repeat as R};
    for rel in
        ["TextureSettingsTest/glTF/TextureSettingsTest.gltf", "TextureSettingsTest/glTF-Binary/TextureSettingsTest.glb"]
    {
        let scene = load(rel);
        let wraps = |name: &str| {
            let m =
                scene.materials.iter().find(|m| m.name.as_deref() == Some(name)).unwrap_or_else(|| panic!("{name}"));
            let s = &m.base_color.as_ref().unwrap().sampler;
            // minFilter 9986 = NEAREST_MIPMAP_LINEAR, magFilter 9729 = LINEAR in every sampler.
            assert_eq!(s.min_filter, softgpu::MinFilter::NearestMipmapLinear);
            assert_eq!(s.mag_filter, softgpu::MagFilter::Linear);
            (s.wrap_s, s.wrap_t)
        };
        assert_eq!(wraps("TextureMirrorMaterialT"), (R, M));
        assert_eq!(wraps("TextureMirrorMaterialS"), (M, R));
        assert_eq!(wraps("TextureRepeatMaterialT"), (C, R));
        assert_eq!(wraps("TextureClampMaterialT"), (R, C));
        assert_eq!(wraps("TextureRepeatMaterialS"), (R, C));
        assert_eq!(wraps("TextureClampMaterialS"), (C, R));
        assert_eq!(wraps("DoubleSidedMaterial"), (R, R));
        let distinct: std::collections::HashSet<_> = scene
            .materials
            .iter()
            .filter_map(|m| m.base_color.as_ref())
            .map(|b| (b.sampler.wrap_s, b.sampler.wrap_t))
            .collect();
        assert_eq!(distinct.len(), 5, "five samplers, five wrap pairs");
        let double: Vec<_> = scene.materials.iter().filter(|m| m.double_sided).collect();
        assert!(!double.is_empty() && double.len() < scene.materials.len());
    }
}

#[test]
fn normal_tangent_mirror_supplies_both_handednesses() {
    let rel = "NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb";
    let scene = load(rel);
    let ws: Vec<f32> =
        scene.meshes.iter().flat_map(|m| m.tangents.as_ref().expect("tangents").iter().map(|t| t[3])).collect();
    assert!(ws.contains(&1.0), "some w = +1");
    assert!(ws.contains(&-1.0), "some w = -1");
    assert!(ws.iter().all(|&w| w == 1.0 || w == -1.0));
    assert!(scene.meshes.iter().all(|m| !m.tangents_generated), "supplied tangents are not regenerated");
    // Bit-identical to the file's TANGENT accessors, read independently with the gltf crate.
    let (document, buffers, _) = gltf::import(asset(rel)).unwrap();
    let mut checked = 0;
    for mesh in document.meshes() {
        for primitive in mesh.primitives() {
            let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| &d[..]));
            let file: Vec<[f32; 4]> = reader.read_tangents().expect("TANGENT").collect();
            let suffix = format!("/{}#{}", mesh.name().unwrap_or("mesh"), primitive.index());
            for m in scene.meshes.iter().filter(|m| m.name.ends_with(&suffix)) {
                assert_eq!(m.tangents.as_ref(), Some(&file), "{}", m.name);
                checked += 1;
            }
        }
    }
    assert!(checked > 0 && checked == scene.meshes.len(), "{checked} of {} primitives compared", scene.meshes.len());
    let normal = scene.materials.iter().find_map(|m| m.normal.as_ref()).expect("normal map");
    assert_eq!(scene.texture(normal).unwrap().format(), TextureFormat::Rgba8);
}

/// dP/du and dP/dv of a triangle from its glTF (u, v); `None` when its uv area vanishes.
fn uv_gradients(p: [Vec3; 3], uv: [[f32; 2]; 3]) -> Option<(Vec3, Vec3)> {
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let (du1, dv1, du2, dv2) = (uv[1][0] - uv[0][0], uv[1][1] - uv[0][1], uv[2][0] - uv[0][0], uv[2][1] - uv[0][1]);
    let det = du1 * dv2 - du2 * dv1;
    if det.abs() < 1e-12 {
        return None;
    }
    Some(((e1 * dv2 - e2 * dv1) / det, (e2 * du1 - e1 * du2) / det))
}

/// Checks generated tangents: one per vertex, unit, orthogonal to the normals, w = ±1, and per
/// triangle corner T along +dP/du and the bitangent w·(N × T) along −dP/dv (up the image) for
/// at least `fraction` of the corners.
fn check_generated_tangents(what: &str, m: &gltf_import::ImportedPrimitive, fraction: f32) {
    assert!(m.tangents_generated, "{what}: tangents_generated");
    let tangents = m.tangents.as_ref().expect("generated tangents");
    assert_eq!(tangents.len(), m.positions.len(), "{what}");
    for (t, n) in tangents.iter().zip(&m.normals) {
        let (xyz, n) = (Vec3::new(t[0], t[1], t[2]), Vec3::from(*n));
        assert!((xyz.length() - 1.0).abs() < 1e-3, "{what}: |T| = {}", xyz.length());
        assert!(xyz.dot(n).abs() < 1e-3, "{what}: T · N = {}", xyz.dot(n));
        assert!(t[3] == 1.0 || t[3] == -1.0, "{what}: w = {}", t[3]);
    }
    let uv = m.texcoords0.as_ref().expect("TEXCOORD_0");
    let (mut along_u, mut up, mut corners) = (0, 0, 0);
    for tri in m.indices.chunks_exact(3) {
        let p = [0, 1, 2].map(|k| Vec3::from(m.positions[tri[k] as usize]));
        let Some((dpdu, dpdv)) = uv_gradients(p, [0, 1, 2].map(|k| uv[tri[k] as usize])) else { continue };
        for &i in tri {
            let t = tangents[i as usize];
            let (xyz, n) = (Vec3::new(t[0], t[1], t[2]), Vec3::from(m.normals[i as usize]));
            corners += 1;
            along_u += usize::from(xyz.dot(dpdu) > 0.0);
            up += usize::from((n.cross(xyz) * t[3]).dot(dpdv) < 0.0);
        }
    }
    assert!(corners > 0, "{what}: no triangles with uv area");
    assert!(along_u as f32 >= fraction * corners as f32, "{what}: T along +dP/du at {along_u} of {corners} corners");
    assert!(up as f32 >= fraction * corners as f32, "{what}: B along -dP/dv at {up} of {corners} corners");
}

#[test]
fn normal_tangent_test_gets_mikktspace_tangents() {
    for rel in ["NormalTangentTest/glTF/NormalTangentTest.gltf", "NormalTangentTest/glTF-Binary/NormalTangentTest.glb"]
    {
        let scene = load(rel);
        assert!(!scene.meshes.is_empty());
        assert!(scene.meshes.iter().all(|m| m.texcoords0.is_some()));
        for m in &scene.meshes {
            // The file has no TANGENT: every tangent comes from MikkTSpace.
            check_generated_tangents(&format!("{rel} {}", m.name), m, 0.98);
        }
        let normal = scene.materials.iter().find_map(|m| m.normal.as_ref()).expect("normal map");
        let t = scene.texture(normal).unwrap();
        assert_eq!((t.level(0, 0).width, t.level(0, 0).height), (2048, 2048));
        assert_eq!(t.format(), TextureFormat::Rgba8);
    }
}

fn base64(bytes: &[u8]) -> String {
    const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16 | (*c.get(1).unwrap_or(&0) as u32) << 8 | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            out.push(if k <= c.len() { A[(n >> (18 - 6 * k) & 63) as usize] as char } else { '=' });
        }
    }
    out
}

/// A unit quad in z = 0 (normal +z, CCW from +z) with TEXCOORD_0 and no TANGENT; `mirror_u`
/// runs u along −x instead of +x. v runs down the image: v = 0 at the top (y = 1).
fn quad_gltf(mirror_u: bool) -> String {
    let positions: [[f32; 3]; 4] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
    let u = |x: f32| if mirror_u { 1.0 - x } else { x };
    let uvs: Vec<[f32; 2]> = positions.iter().map(|p| [u(p[0]), 1.0 - p[1]]).collect();
    let mut bytes: Vec<u8> = positions.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
    bytes.extend([[0.0f32, 0.0, 1.0]; 4].iter().flatten().flat_map(|f| f.to_le_bytes()));
    bytes.extend(uvs.iter().flatten().flat_map(|f| f.to_le_bytes()));
    bytes.extend([0u16, 1, 2, 0, 2, 3].iter().flat_map(|i| i.to_le_bytes()));
    format!(
        r#"{{"asset":{{"version":"2.0"}},"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1,"TEXCOORD_0":2}},"indices":3}}]}}],
        "accessors":[
          {{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
          {{"bufferView":1,"componentType":5126,"count":4,"type":"VEC3"}},
          {{"bufferView":2,"componentType":5126,"count":4,"type":"VEC2"}},
          {{"bufferView":3,"componentType":5123,"count":6,"type":"SCALAR"}}],
        "bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":48}},{{"buffer":0,"byteOffset":48,"byteLength":48}},
          {{"buffer":0,"byteOffset":96,"byteLength":32}},{{"buffer":0,"byteOffset":128,"byteLength":12}}],
        "buffers":[{{"byteLength":140,"uri":"data:application/octet-stream;base64,{}"}}]}}"#,
        base64(&bytes)
    )
}

#[test]
fn generated_tangents_on_a_quad_point_along_plus_u() {
    for mirror_u in [false, true] {
        let doc = quad_gltf(mirror_u);
        let scene = gltf_import::load_from_bytes(std::path::Path::new("quad.gltf"), doc.as_bytes()).unwrap();
        let m = &scene.meshes[0];
        check_generated_tangents(&format!("quad mirror_u = {mirror_u}"), m, 1.0);
        let (t, uv) = (m.tangents.as_ref().unwrap(), m.texcoords0.as_ref().unwrap());
        for tri in m.indices.chunks_exact(3) {
            for k in 0..3 {
                let (i0, i1) = (tri[k] as usize, tri[(k + 1) % 3] as usize);
                let edge = Vec3::from(m.positions[i1]) - Vec3::from(m.positions[i0]);
                let du = uv[i1][0] - uv[i0][0];
                let dot = Vec3::new(t[i0][0], t[i0][1], t[i0][2]).dot(edge);
                assert!(du == 0.0 || dot.signum() == du.signum(), "T · (P1 - P0) = {dot}, u1 - u0 = {du}");
            }
        }
        // T = ±x, and the bitangent w·(N × T) = +y (up the image) in both cases: w flips with u.
        let expected = if mirror_u { [-1.0, 0.0, 0.0, -1.0] } else { [1.0, 0.0, 0.0, 1.0] };
        for tangent in t {
            assert!(tangent.iter().zip(expected).all(|(a, b)| (a - b).abs() < 1e-5), "{tangent:?} vs {expected:?}");
        }
    }
}

#[test]
fn duck_and_avocado_sizes_and_textures() {
    for rel in ["Duck/glTF/Duck.gltf", "Duck/glTF-Binary/Duck.glb"] {
        let duck = load(rel);
        // The Duck has NORMAL and TEXCOORD_0 but no TANGENT: MikkTSpace fills them in.
        check_generated_tangents(rel, &duck.meshes[0], 0.95);
        let s = size(&duck);
        // The duck is about 1.3 × 1.2 × 0.9 units after its root scale of 0.01.
        assert!(s.x > 1.0 && s.x < 2.0 && s.y > 1.0 && s.y < 2.0 && s.z > 0.5 && s.z < 1.5, "{rel}: {s}");
        let base = duck.materials[0].base_color.as_ref().expect("DuckCM");
        let t = duck.texture(base).unwrap();
        assert_eq!((t.level(0, 0).width, t.level(0, 0).height), (512, 512));
        assert_eq!(t.format(), TextureFormat::Srgb8Alpha8);
        assert_eq!(duck.meshes[0].indices.len() % 3, 0);
        assert_eq!(duck.cameras.len(), 1, "Duck has one perspective camera");
        assert!(matches!(duck.cameras[0].projection, gltf_import::Projection::Perspective { .. }));
    }
    let avocado = load("Avocado/glTF/Avocado.gltf");
    let s = size(&avocado);
    assert!(s.max_element() > 0.04 && s.max_element() < 0.08, "avocado about 6 cm: {s}");
    let m = &avocado.materials[0];
    for (r, format) in [
        (m.base_color.as_ref(), TextureFormat::Srgb8Alpha8),
        (m.normal.as_ref(), TextureFormat::Rgba8),
        (m.metallic_roughness.as_ref(), TextureFormat::Rgba8),
    ] {
        let t = avocado.texture(r.expect("texture")).unwrap();
        assert_eq!((t.level(0, 0).width, t.level(0, 0).height), (2048, 2048));
        assert_eq!(t.format(), format);
    }
    assert!(avocado.meshes[0].tangents.is_some() && !avocado.meshes[0].tangents_generated, "Avocado supplies them");
}

fn copy_duck(name: &str) -> PathBuf {
    let dir = temp_dir(name);
    for f in ["Duck.gltf", "Duck0.bin", "DuckCM.png"] {
        std::fs::copy(asset(&format!("Duck/glTF/{f}")), dir.join(f)).unwrap();
    }
    dir
}

fn msg(e: &ImportError) -> String {
    eprintln!("error as reported: {e}");
    e.to_string()
}

#[test]
fn truncated_glb_names_the_file() {
    let bytes = std::fs::read(asset("Box/glTF-Binary/Box.glb")).unwrap();
    let dir = temp_dir("truncated");
    for len in [bytes.len() / 2, bytes.len() - 1, 30, 5] {
        let p = dir.join(format!("Box-{len}.glb"));
        std::fs::write(&p, &bytes[..len]).unwrap();
        let e = gltf_import::load(&p).expect_err("truncated glb must fail");
        assert!(matches!(e, ImportError::TruncatedGlb { .. }), "{len}: {e}");
        assert!(msg(&e).contains(&format!("Box-{len}.glb")), "{e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn garbage_png_names_the_image() {
    let dir = copy_duck("garbage");
    std::fs::write(dir.join("DuckCM.png"), b"this is not a PNG at all, just bytes").unwrap();
    let e = gltf_import::load(&dir.join("Duck.gltf")).expect_err("garbage image must fail");
    assert!(matches!(e, ImportError::BadImage { .. }), "{e}");
    assert!(msg(&e).contains("DuckCM.png") && msg(&e).contains("Duck.gltf"), "{e}");
    // A JPEG behind a .png name is not the format it claims.
    let jpeg = std::fs::read(asset("cubemap_humus_park/posx.jpg")).unwrap();
    std::fs::write(dir.join("DuckCM.png"), &jpeg).unwrap();
    let e = gltf_import::load(&dir.join("Duck.gltf")).expect_err("JPEG named .png must fail");
    assert!(msg(&e).contains("DuckCM.png") && msg(&e).contains("Png"), "{e}");
    // A real PNG whose data is cut off is also an error, not a panic.
    let real = std::fs::read(asset("Duck/glTF/DuckCM.png")).unwrap();
    std::fs::write(dir.join("DuckCM.png"), &real[..real.len() / 2]).unwrap();
    let e = gltf_import::load(&dir.join("Duck.gltf")).expect_err("truncated image must fail");
    assert!(msg(&e).contains("DuckCM.png"), "{e}");
    // A missing image names the path tried.
    std::fs::remove_file(dir.join("DuckCM.png")).unwrap();
    let e = gltf_import::load(&dir.join("Duck.gltf")).expect_err("missing image must fail");
    assert!(matches!(e, ImportError::MissingImage { .. }) && msg(&e).contains("DuckCM.png"), "{e}");
    // A missing buffer too.
    std::fs::remove_file(dir.join("Duck0.bin")).unwrap();
    let e = gltf_import::load(&dir.join("Duck.gltf")).expect_err("missing buffer must fail");
    assert!(matches!(e, ImportError::MissingBuffer { .. }) && msg(&e).contains("Duck0.bin"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn absurd_png_dimensions_are_an_error_not_an_allocation() {
    let dir = copy_duck("huge");
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend(100_000u32.to_be_bytes());
    ihdr.extend(100_000u32.to_be_bytes());
    ihdr.extend([8, 6, 0, 0, 0]); // 8-bit RGBA: 40 GB if believed
    png_chunk(&mut png, b"IHDR", &ihdr);
    png_chunk(&mut png, b"IDAT", &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01]);
    png_chunk(&mut png, b"IEND", &[]);
    std::fs::write(dir.join("DuckCM.png"), &png).unwrap();
    let e = gltf_import::load(&dir.join("Duck.gltf")).expect_err("absurd image must fail");
    assert!(matches!(e, ImportError::BadImage { .. }), "{e}");
    assert!(msg(&e).contains("DuckCM.png") && msg(&e).contains("100000×100000"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
    let e = gltf_import::decode_image(&png, Some("image/png"), TextureFormat::Rgba8).unwrap_err();
    assert!(e.contains("100000×100000"), "{e}");
}

#[test]
fn every_sample_model_loads_with_consistent_primitives() {
    let mut files = Vec::new();
    for model in std::fs::read_dir(assets()).unwrap() {
        let model = model.unwrap().path();
        for variant in ["glTF", "glTF-Binary"] {
            let Ok(dir) = std::fs::read_dir(model.join(variant)) else { continue };
            for f in dir {
                let f = f.unwrap().path();
                if matches!(f.extension().and_then(|e| e.to_str()), Some("gltf" | "glb")) {
                    files.push(f);
                }
            }
        }
    }
    files.sort();
    assert!(files.len() >= 20, "{} glTF files found", files.len());
    for f in &files {
        let scene = gltf_import::load(f).unwrap_or_else(|e| panic!("{e}"));
        assert!(!scene.meshes.is_empty(), "{}", f.display());
        for m in &scene.meshes {
            let n = m.positions.len();
            assert!(n > 0 && m.indices.len() % 3 == 0 && !m.indices.is_empty(), "{}: {}", f.display(), m.name);
            assert!(m.indices.iter().all(|&i| (i as usize) < n));
            assert_eq!(m.normals.len(), n);
            assert!(m.normals.iter().all(|v| (Vec3::from(*v).length() - 1.0).abs() < 0.02 || *v == [0.0; 3]));
            if let Some(mat) = m.material {
                let mat = &scene.materials[mat];
                for r in [&mat.base_color, &mat.normal, &mat.occlusion, &mat.emissive, &mat.metallic_roughness]
                    .into_iter()
                    .flatten()
                {
                    assert!(scene.texture(r).is_some(), "{}: image {} not decoded", f.display(), r.image);
                    let set = if r.texcoord == 0 { &m.texcoords0 } else { &m.texcoords1 };
                    assert!(set.is_some(), "{}: {} lacks TEXCOORD_{}", f.display(), m.name, r.texcoord);
                }
            }
        }
    }
}
