//! Reference cases of the texturing mechanisms (step 2), from state-space tables: environment
//! modes × base formats, combine functions × sources × operands, wrap × filter at edges, mipmap
//! filters and LOD, cube faces, projective coordinates, texgen, depth compare and PCF, formats,
//! multitexturing and crossbar.

use glam::{Mat4, Vec3};
use softgpu::{
    AlphaOperand, ClearCommand, ColorFormat, CombineFunction, CombineSource, CombineState, CompareFunction,
    DepthTextureMode, FramebufferDescriptor, MagFilter, MinFilter, RgbOperand, SamplerState, TexCoordUnit, TexEnv,
    TexEnvMode, TexGen, TextureFormat, TextureTarget, Topology, WrapMode,
};

use crate::case::{Case, CaseCommand, CaseDraw, CaseImage, CaseTexture, CaseTextureUnit, CaseVertex, Tolerance};

/// Filtering and combiner cases allow 2/255 per channel; edge pixels may differ (0.1 %).
pub(crate) const TEXTURE_TOLERANCE: Tolerance =
    Tolerance::EdgePixels { max_fraction: 0.001, max_channel_diff: 2, max_depth_diff: 8 };

/// Width and height of the texturing cases' targets.
pub(crate) const SIZE: u32 = 64;

/// RGBA8 with 24-bit depth, [`SIZE`] square.
pub(crate) fn fb() -> FramebufferDescriptor {
    FramebufferDescriptor {
        width: SIZE,
        height: SIZE,
        color: Some(ColorFormat::Rgba8),
        depth: Some(softgpu::DepthFormat::D24),
        stencil_bits: 0,
    }
}

/// Object units = window pixels.
pub(crate) fn pixels() -> [f32; 16] {
    Mat4::orthographic_rh_gl(0.0, SIZE as f32, 0.0, SIZE as f32, -1.0, 1.0).to_cols_array()
}

fn k(v: u32) -> f32 {
    (v % 256) as f32 / 255.0
}

/// A deterministic RGBA8-exact pattern of `w × h` texels: distinct values per texel.
fn pattern(w: u32, h: u32, seed: u32) -> Vec<[f32; 4]> {
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            [
                k(x * 37 + y * 11 + seed * 53 + 20),
                k(y * 41 + x * 7 + seed * 17 + 60),
                k((x ^ y) * 29 + seed * 5 + 100),
                k(x * 13 + y * 23 + 128 + seed * 31),
            ]
        })
        .collect()
}

fn texture_2d(format: TextureFormat, w: u32, h: u32, seed: u32, mipmaps: bool) -> CaseTexture {
    CaseTexture {
        target: TextureTarget::D2,
        format,
        width: w,
        height: h,
        depth: 1,
        images: vec![CaseImage { level: 0, face: 0, texels: pattern(w, h, seed) }],
        generate_mipmaps: mipmaps,
    }
}

/// A full-target quad with texture coordinates spanning `[s0, s1] × [t0, t1]` on every unit and
/// a primary colour that varies per corner.
fn quad(units: usize, s: [f32; 2], t: [f32; 2]) -> Vec<CaseVertex> {
    let n = SIZE as f32;
    let corners = [(0.0, 0.0, s[0], t[0]), (n, 0.0, s[1], t[0]), (n, n, s[1], t[1]), (0.0, n, s[0], t[1])];
    let colors = [[0.9, 0.6, 0.3, 0.8], [0.4, 0.8, 0.2, 0.6], [0.2, 0.3, 0.9, 1.0], [1.0, 1.0, 1.0, 0.4]];
    [0, 1, 2, 0, 2, 3]
        .iter()
        .map(|&i| {
            let (x, y, s, t) = corners[i];
            CaseVertex {
                position: [x, y, 0.0, 1.0],
                color: colors[i],
                texcoords: vec![[s, t, 0.0, 1.0]; units],
                ..Default::default()
            }
        })
        .collect()
}

fn unit(texture: usize, sampler: SamplerState, env: TexEnv) -> CaseTextureUnit {
    CaseTextureUnit {
        texture: Some(texture),
        sampler,
        env,
        coords: TexCoordUnit::default(),
        shader: Default::default(),
    }
}

fn nearest() -> SamplerState {
    SamplerState { min_filter: MinFilter::Nearest, mag_filter: MagFilter::Nearest, ..Default::default() }
}

fn linear() -> SamplerState {
    SamplerState { min_filter: MinFilter::Linear, mag_filter: MagFilter::Linear, ..Default::default() }
}

fn case(mechanism: &str, name: &str, textures: Vec<CaseTexture>, draw: CaseDraw) -> Case {
    Case {
        name: format!("{mechanism}/{name}"),
        mechanism: mechanism.to_string(),
        framebuffer: fb(),
        tolerance: TEXTURE_TOLERANCE,
        textures,
        commands: vec![
            CaseCommand::Clear(ClearCommand {
                color: Some([0.1, 0.1, 0.1, 1.0]),
                depth: Some(1.0),
                ..Default::default()
            }),
            CaseCommand::Draw(draw),
        ],
    }
}

fn depth_tested() -> softgpu::RenderState {
    let mut s = softgpu::RenderState::default();
    s.depth.test_enabled = true;
    s
}

fn draw(units: Vec<CaseTextureUnit>, vertices: Vec<CaseVertex>) -> CaseDraw {
    CaseDraw { projection: pixels(), vertices, texture_units: units, ..Default::default() }
}

/// Every texturing reference case.
pub fn texture_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    cases.extend(env_mode_cases());
    cases.extend(combine_cases());
    cases.extend(wrap_filter_cases());
    cases.extend(mip_cases());
    cases.extend(format_cases());
    cases.extend(cube_cases());
    cases.extend(projective_and_texgen_cases());
    cases.extend(depth_compare_cases());
    cases.extend(multitexture_cases());
    cases.extend(copy_cases());
    cases.extend(crate::fog_cases::fog_cases());
    cases
}

fn env_mode_cases() -> Vec<Case> {
    let formats = [
        ("alpha", TextureFormat::Alpha8),
        ("luminance", TextureFormat::Luminance8),
        ("luminance-alpha", TextureFormat::LuminanceAlpha8),
        ("intensity", TextureFormat::Intensity8),
        ("rgb", TextureFormat::Rgb8),
        ("rgba", TextureFormat::Rgba8),
    ];
    let modes = [
        ("replace", TexEnvMode::Replace),
        ("modulate", TexEnvMode::Modulate),
        ("decal", TexEnvMode::Decal),
        ("blend", TexEnvMode::Blend),
        ("add", TexEnvMode::Add),
    ];
    let mut cases = Vec::new();
    for (mode_name, mode) in modes {
        for (format_name, format) in formats {
            if mode == TexEnvMode::Decal && !matches!(format, TextureFormat::Rgb8 | TextureFormat::Rgba8) {
                continue; // undefined in GL (Table 3.22)
            }
            let env = TexEnv { mode, color: [0.2, 0.6, 1.0, 0.4], lod_bias: 0.0 };
            let d = draw(vec![unit(0, nearest(), env)], quad(1, [0.0, 1.0], [0.0, 1.0]));
            cases.push(case(
                "texenv",
                &format!("{mode_name}-{format_name}"),
                vec![texture_2d(format, 8, 8, 1, false)],
                d,
            ));
        }
    }
    cases
}

fn combine_cases() -> Vec<Case> {
    use CombineFunction::*;
    use CombineSource::*;
    let mut cases = Vec::new();
    let rgb_variants: [([CombineSource; 3], [RgbOperand; 3]); 3] = [
        ([Texture, Previous, Constant], [RgbOperand::SrcColor, RgbOperand::SrcColor, RgbOperand::SrcAlpha]),
        ([Constant, Texture, PrimaryColor], [RgbOperand::OneMinusSrcColor, RgbOperand::SrcAlpha, RgbOperand::SrcColor]),
        (
            [PrimaryColor, Constant, Texture],
            [RgbOperand::SrcAlpha, RgbOperand::OneMinusSrcAlpha, RgbOperand::OneMinusSrcColor],
        ),
    ];
    for function in [Replace, Modulate, Add, AddSigned, Interpolate, Subtract, Dot3Rgb, Dot3Rgba] {
        for (v, (sources, operands)) in rgb_variants.iter().enumerate() {
            let combine =
                CombineState { rgb: function, rgb_sources: *sources, rgb_operands: *operands, ..Default::default() };
            let env = TexEnv { mode: TexEnvMode::Combine(combine), color: [0.3, 0.7, 0.5, 0.25], lod_bias: 0.0 };
            let d = draw(vec![unit(0, nearest(), env)], quad(1, [0.0, 1.0], [0.0, 1.0]));
            cases.push(case(
                "combine",
                &format!("rgb-{function:?}-v{v}").to_lowercase(),
                vec![texture_2d(TextureFormat::Rgba8, 8, 8, 2, false)],
                d,
            ));
        }
    }
    let alpha_variants: [([CombineSource; 3], [AlphaOperand; 3]); 2] = [
        ([Texture, PrimaryColor, Constant], [AlphaOperand::SrcAlpha, AlphaOperand::SrcAlpha, AlphaOperand::SrcAlpha]),
        (
            [Constant, Texture, Previous],
            [AlphaOperand::OneMinusSrcAlpha, AlphaOperand::SrcAlpha, AlphaOperand::OneMinusSrcAlpha],
        ),
    ];
    for function in [Replace, Modulate, Add, AddSigned, Interpolate, Subtract] {
        for (v, (sources, operands)) in alpha_variants.iter().enumerate() {
            let combine = CombineState {
                alpha: function,
                alpha_sources: *sources,
                alpha_operands: *operands,
                ..Default::default()
            };
            let env = TexEnv { mode: TexEnvMode::Combine(combine), color: [0.3, 0.7, 0.5, 0.6], lod_bias: 0.0 };
            let d = draw(vec![unit(0, nearest(), env)], quad(1, [0.0, 1.0], [0.0, 1.0]));
            cases.push(case(
                "combine",
                &format!("alpha-{function:?}-v{v}").to_lowercase(),
                vec![texture_2d(TextureFormat::Rgba8, 8, 8, 3, false)],
                d,
            ));
        }
    }
    for (rgb_scale, alpha_scale, function) in [
        (2.0, 1.0, Modulate),
        (4.0, 2.0, Modulate),
        (2.0, 4.0, Add),
        (4.0, 4.0, Dot3Rgb),
        (2.0, 2.0, Dot3Rgba),
        (1.0, 4.0, AddSigned),
    ] {
        let combine = CombineState { rgb: function, alpha: Modulate, rgb_scale, alpha_scale, ..Default::default() };
        let env = TexEnv { mode: TexEnvMode::Combine(combine), color: [0.3, 0.7, 0.5, 0.6], lod_bias: 0.0 };
        let d = draw(vec![unit(0, nearest(), env)], quad(1, [0.0, 1.0], [0.0, 1.0]));
        cases.push(case(
            "combine",
            &format!("scale-{function:?}-rgb{rgb_scale}-alpha{alpha_scale}").to_lowercase(),
            vec![texture_2d(TextureFormat::Rgba8, 8, 8, 4, false)],
            d,
        ));
    }
    cases
}

fn wrap_filter_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    let wraps = [
        ("repeat", WrapMode::Repeat),
        ("mirrored-repeat", WrapMode::MirroredRepeat),
        ("clamp", WrapMode::Clamp),
        ("clamp-to-edge", WrapMode::ClampToEdge),
        ("clamp-to-border", WrapMode::ClampToBorder),
    ];
    for (name_s, wrap_s) in wraps {
        for (filter_name, base) in [("nearest", nearest()), ("linear", linear())] {
            let wrap_t = wraps[(wraps.iter().position(|w| w.1 == wrap_s).unwrap() + 2) % 5].1;
            let sampler = SamplerState { wrap_s, wrap_t, border_color: [0.9, 0.1, 0.5, 0.7], ..base };
            let env = TexEnv { mode: TexEnvMode::Replace, ..Default::default() };
            // Coordinates from −1.3 to 2.2 cross edges and corners.
            let d = draw(vec![unit(0, sampler, env)], quad(1, [-1.3, 2.2], [-0.7, 1.6]));
            cases.push(case(
                "wrap",
                &format!("{name_s}-{wrap_t:?}-{filter_name}").to_lowercase(),
                vec![texture_2d(TextureFormat::Rgba8, 4, 4, 5, false)],
                d,
            ));
        }
    }
    cases
}

/// Minified and magnified views: a quad whose coordinates span several texture repeats along a
/// perspective plane, so LOD varies across the image.
fn mip_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    let projection = Mat4::perspective_rh_gl(60f32.to_radians(), 1.0, 0.5, 50.0).to_cols_array();
    let plane = |repeats: f32| -> Vec<CaseVertex> {
        let c = [1.0; 4];
        let p = [
            (-1.0, -1.0, -1.2, 0.0, 0.0),
            (1.0, -1.0, -1.2, repeats, 0.0),
            (1.0, -1.0, -30.0, repeats, repeats),
            (-1.0, -1.0, -30.0, 0.0, repeats),
        ];
        [0, 1, 2, 0, 2, 3]
            .iter()
            .map(|&i| {
                let (x, y, z, s, t) = p[i];
                CaseVertex {
                    position: [x, y, z, 1.0],
                    color: c,
                    texcoords: vec![[s, t, 0.0, 1.0]],
                    ..Default::default()
                }
            })
            .collect()
    };
    let filters = [
        ("nearest", MinFilter::Nearest),
        ("linear", MinFilter::Linear),
        ("nearest-mipmap-nearest", MinFilter::NearestMipmapNearest),
        ("linear-mipmap-nearest", MinFilter::LinearMipmapNearest),
        ("nearest-mipmap-linear", MinFilter::NearestMipmapLinear),
        ("linear-mipmap-linear", MinFilter::LinearMipmapLinear),
    ];
    for (name, min_filter) in filters {
        for (mag_name, mag_filter) in [("mag-nearest", MagFilter::Nearest), ("mag-linear", MagFilter::Linear)] {
            let sampler = SamplerState { min_filter, mag_filter, ..Default::default() };
            let env = TexEnv { mode: TexEnvMode::Replace, ..Default::default() };
            let d = CaseDraw {
                projection,
                vertices: plane(6.0),
                texture_units: vec![unit(0, sampler, env)],
                ..Default::default()
            };
            cases.push(case(
                "mip",
                &format!("{name}-{mag_name}"),
                vec![texture_2d(TextureFormat::Rgba8, 32, 32, 6, true)],
                d,
            ));
        }
    }
    for (name, sampler, unit_bias) in [
        (
            "lod-bias-plus-1",
            SamplerState { min_filter: MinFilter::LinearMipmapLinear, lod_bias: 1.0, ..Default::default() },
            0.0,
        ),
        (
            "unit-lod-bias-minus-1",
            SamplerState { min_filter: MinFilter::LinearMipmapLinear, ..Default::default() },
            -1.0,
        ),
        (
            "min-lod-2",
            SamplerState { min_filter: MinFilter::LinearMipmapLinear, min_lod: 2.0, ..Default::default() },
            0.0,
        ),
        (
            "max-lod-1",
            SamplerState { min_filter: MinFilter::LinearMipmapLinear, max_lod: 1.0, ..Default::default() },
            0.0,
        ),
        (
            "base-level-1",
            SamplerState { min_filter: MinFilter::NearestMipmapNearest, base_level: 1, ..Default::default() },
            0.0,
        ),
        (
            "max-level-2",
            SamplerState { min_filter: MinFilter::LinearMipmapNearest, max_level: 2, ..Default::default() },
            0.0,
        ),
    ] {
        let env = TexEnv { mode: TexEnvMode::Replace, lod_bias: unit_bias, ..Default::default() };
        let d = CaseDraw {
            projection,
            vertices: plane(6.0),
            texture_units: vec![unit(0, sampler, env)],
            ..Default::default()
        };
        cases.push(case("mip", name, vec![texture_2d(TextureFormat::Rgba8, 32, 32, 7, true)], d));
    }
    // Magnification of a 4×4 texture over the whole target, both filters.
    for (name, sampler) in [("magnified-linear", linear()), ("magnified-nearest", nearest())] {
        let env = TexEnv { mode: TexEnvMode::Replace, ..Default::default() };
        let d = draw(vec![unit(0, sampler, env)], quad(1, [0.0, 1.0], [0.0, 1.0]));
        cases.push(case("mip", name, vec![texture_2d(TextureFormat::Rgba8, 4, 4, 8, false)], d));
    }
    cases
}

fn format_cases() -> Vec<Case> {
    use TextureFormat::*;
    let mut cases = Vec::new();
    for format in [
        Rgba8,
        Rgb8,
        Luminance8,
        LuminanceAlpha8,
        Alpha8,
        Intensity8,
        Srgb8Alpha8,
        R16,
        Rg16,
        Rg16Snorm,
        Rgba16F,
        R32F,
        Rgba32F,
    ] {
        for (filter_name, sampler) in [("nearest", nearest()), ("linear", linear())] {
            let env = TexEnv { mode: TexEnvMode::Replace, ..Default::default() };
            let d = draw(vec![unit(0, sampler, env)], quad(1, [0.0, 1.0], [0.0, 1.0]));
            cases.push(case(
                "format",
                &format!("{format:?}-{filter_name}").to_lowercase(),
                vec![texture_2d(format, 8, 8, 9, false)],
                d,
            ));
        }
    }
    cases
}

fn cube_texture() -> CaseTexture {
    let size = 8;
    CaseTexture {
        target: TextureTarget::Cube,
        format: TextureFormat::Rgba8,
        width: size,
        height: size,
        depth: 1,
        images: (0..6).map(|face| CaseImage { level: 0, face, texels: pattern(size, size, 20 + face) }).collect(),
        generate_mipmaps: false,
    }
}

/// A sphere of `n × n` quads facing the viewer, with normals and (s, t, r) = normal.
fn sphere(n: u32) -> (Vec<CaseVertex>, Vec<u32>) {
    let mut vertices = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let theta = std::f32::consts::PI * j as f32 / n as f32;
            let phi = std::f32::consts::TAU * i as f32 / n as f32;
            let normal = Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
            let p = normal * 0.9;
            vertices.push(CaseVertex {
                position: [p.x, p.y, p.z - 3.0, 1.0],
                normal: normal.to_array(),
                texcoords: vec![[normal.x, normal.y, normal.z, 1.0]],
                ..Default::default()
            });
        }
    }
    let mut indices = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            indices.extend_from_slice(&[a, a + n + 1, a + 1, a + 1, a + n + 1, a + n + 2]);
        }
    }
    (vertices, indices)
}

fn cube_cases() -> Vec<Case> {
    let projection = Mat4::perspective_rh_gl(40f32.to_radians(), 1.0, 1.0, 10.0).to_cols_array();
    let (vertices, indices) = sphere(24);
    let mut cases = Vec::new();
    for (name, texgen, sampler, modelview) in [
        ("given-directions-nearest", [None; 4], nearest(), Mat4::IDENTITY),
        (
            "given-directions-linear",
            [None; 4],
            SamplerState { wrap_s: WrapMode::ClampToEdge, wrap_t: WrapMode::ClampToEdge, ..linear() },
            Mat4::IDENTITY,
        ),
        (
            "normal-map-texgen",
            [Some(TexGen::NormalMap), Some(TexGen::NormalMap), Some(TexGen::NormalMap), None],
            nearest(),
            Mat4::from_rotation_y(0.7),
        ),
        (
            "reflection-map-texgen",
            [Some(TexGen::ReflectionMap), Some(TexGen::ReflectionMap), Some(TexGen::ReflectionMap), None],
            nearest(),
            Mat4::IDENTITY,
        ),
        (
            "seamless-linear",
            [None; 4],
            SamplerState {
                wrap_s: WrapMode::ClampToEdge,
                wrap_t: WrapMode::ClampToEdge,
                seamless_cube: true,
                ..linear()
            },
            Mat4::IDENTITY,
        ),
        (
            "seamless-linear-rotated",
            [None; 4],
            SamplerState { seamless_cube: true, ..linear() },
            Mat4::from_rotation_y(0.6) * Mat4::from_rotation_x(0.5),
        ),
    ] {
        let env = TexEnv { mode: TexEnvMode::Replace, ..Default::default() };
        let mut u = unit(0, sampler, env);
        u.coords.texgen = texgen;
        let mv = (Mat4::from_translation(Vec3::new(0.0, 0.0, -3.0))
            * modelview
            * Mat4::from_translation(Vec3::new(0.0, 0.0, 3.0)))
        .to_cols_array();
        let d = CaseDraw {
            state: depth_tested(),
            projection,
            modelview: mv,
            topology: Topology::TriangleList,
            vertices: vertices.clone(),
            indices: Some(indices.clone()),
            texture_units: vec![u],
            ..Default::default()
        };
        cases.push(case("cube", name, vec![cube_texture()], d));
    }
    cases
}

fn projective_and_texgen_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    let env = TexEnv { mode: TexEnvMode::Replace, ..Default::default() };
    // Projective coordinates: q varies per vertex, so s/q and t/q are not affine.
    for (name, qs) in
        [("q-varying", [1.0, 2.0, 0.5, 1.5]), ("q-uniform-2", [2.0; 4]), ("q-steep", [0.25, 4.0, 1.0, 0.5])]
    {
        let mut verts = quad(1, [0.0, 1.0], [0.0, 1.0]);
        let corner_q = [qs[0], qs[1], qs[2], qs[0], qs[2], qs[3]];
        for (v, q) in verts.iter_mut().zip(corner_q) {
            let tc = v.texcoords[0];
            v.texcoords[0] = [tc[0] * q, tc[1] * q, 0.0, q];
        }
        let d = draw(vec![unit(0, linear(), env)], verts);
        cases.push(case("projective", name, vec![texture_2d(TextureFormat::Rgba8, 8, 8, 10, false)], d));
    }
    // A texture matrix that scales and rotates.
    let mut u = unit(0, linear(), env);
    u.coords.matrix = Mat4::from_rotation_z(0.3) * Mat4::from_scale(Vec3::new(1.7, 0.8, 1.0));
    cases.push(case(
        "texgen",
        "texture-matrix",
        vec![texture_2d(TextureFormat::Rgba8, 8, 8, 11, false)],
        draw(vec![u], quad(1, [0.0, 1.0], [0.0, 1.0])),
    ));
    // OBJECT_LINEAR and EYE_LINEAR planes, SPHERE_MAP on a sphere.
    for (name, texgen) in [
        (
            "object-linear",
            [
                Some(TexGen::ObjectLinear([1.0 / 32.0, 0.005, 0.0, 0.1])),
                Some(TexGen::ObjectLinear([-0.004, 1.0 / 24.0, 0.0, 0.0])),
                None,
                None,
            ],
        ),
        (
            "eye-linear",
            [
                Some(TexGen::EyeLinear([0.02, 0.01, 0.0, 0.0])),
                Some(TexGen::EyeLinear([0.0, 0.03, 0.0, -0.2])),
                None,
                None,
            ],
        ),
    ] {
        let mut u = unit(0, linear(), env);
        u.coords.texgen = texgen;
        cases.push(case(
            "texgen",
            name,
            vec![texture_2d(TextureFormat::Rgba8, 8, 8, 12, false)],
            draw(vec![u], quad(1, [0.0, 1.0], [0.0, 1.0])),
        ));
    }
    let projection = Mat4::perspective_rh_gl(40f32.to_radians(), 1.0, 1.0, 10.0).to_cols_array();
    let (vertices, indices) = sphere(24);
    let mut u = unit(0, linear(), env);
    u.coords.texgen = [Some(TexGen::SphereMap), Some(TexGen::SphereMap), None, None];
    let d = CaseDraw {
        state: depth_tested(),
        projection,
        vertices,
        indices: Some(indices),
        texture_units: vec![u],
        ..Default::default()
    };
    cases.push(case("texgen", "sphere-map", vec![texture_2d(TextureFormat::Rgba8, 16, 16, 13, false)], d));
    cases
}

fn depth_compare_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    let depth_texture = |format| {
        let (w, h) = (8, 8);
        CaseTexture {
            target: TextureTarget::D2,
            format,
            width: w,
            height: h,
            depth: 1,
            images: vec![CaseImage {
                level: 0,
                face: 0,
                texels: (0..w * h).map(|i| [((i * 37) % 64) as f32 / 63.0, 0.0, 0.0, 1.0]).collect(),
            }],
            generate_mipmaps: false,
        }
    };
    // r (the reference) rises from 0 to 1 across the quad, diagonally.
    let with_reference = |mut verts: Vec<CaseVertex>| {
        for v in &mut verts {
            let tc = v.texcoords[0];
            v.texcoords[0] = [tc[0], tc[1], (tc[0] + tc[1]) * 0.5, 1.0];
        }
        verts
    };
    let env = TexEnv { mode: TexEnvMode::Replace, ..Default::default() };
    for compare in CompareFunction::ALL {
        let sampler = SamplerState { compare: Some(compare), ..nearest() };
        let d = draw(vec![unit(0, sampler, env)], with_reference(quad(1, [0.0, 1.0], [0.0, 1.0])));
        cases.push(case(
            "depth_compare",
            &format!("{compare:?}").to_lowercase(),
            vec![depth_texture(TextureFormat::Depth24)],
            d,
        ));
    }
    for (name, mode, format) in [
        ("pcf-2x2-luminance", DepthTextureMode::Luminance, TextureFormat::Depth24),
        ("pcf-2x2-intensity", DepthTextureMode::Intensity, TextureFormat::Depth16),
        ("pcf-2x2-alpha-d32f", DepthTextureMode::Alpha, TextureFormat::Depth32F),
    ] {
        let sampler = SamplerState { compare: Some(CompareFunction::LessEqual), depth_mode: mode, ..linear() };
        let d = draw(
            vec![unit(0, sampler, TexEnv { mode: TexEnvMode::Modulate, ..Default::default() })],
            with_reference(quad(1, [0.0, 1.0], [0.0, 1.0])),
        );
        cases.push(case("depth_compare", name, vec![depth_texture(format)], d));
    }
    cases
}

fn multitexture_cases() -> Vec<Case> {
    use CombineSource::*;
    let mut cases = Vec::new();
    let textures: Vec<CaseTexture> = (0..4).map(|i| texture_2d(TextureFormat::Rgba8, 8, 8, 30 + i, false)).collect();
    let modes = [TexEnvMode::Modulate, TexEnvMode::Add, TexEnvMode::Decal, TexEnvMode::Blend];
    let units: Vec<CaseTextureUnit> = (0..4)
        .map(|i| {
            unit(
                i,
                if i % 2 == 0 { nearest() } else { linear() },
                TexEnv { mode: modes[i], color: [0.5, 0.2, 0.7, 0.5], lod_bias: 0.0 },
            )
        })
        .collect();
    cases.push(case(
        "multitexture",
        "four-units-classic",
        textures.clone(),
        draw(units, quad(4, [0.0, 1.0], [0.0, 1.0])),
    ));
    // A 4-unit combine chain: interpolate, dot3, add-signed, modulate.
    let chain = [
        CombineState {
            rgb: CombineFunction::Interpolate,
            rgb_sources: [Texture, PrimaryColor, Constant],
            ..Default::default()
        },
        CombineState {
            rgb: CombineFunction::AddSigned,
            rgb_sources: [Previous, Texture, Constant],
            ..Default::default()
        },
        CombineState {
            rgb: CombineFunction::Modulate,
            rgb_sources: [Previous, Texture, Constant],
            alpha: CombineFunction::Add,
            ..Default::default()
        },
        CombineState {
            rgb: CombineFunction::Dot3Rgb,
            rgb_sources: [Previous, Texture, Constant],
            ..Default::default()
        },
    ];
    let units: Vec<CaseTextureUnit> = (0..4)
        .map(|i| {
            unit(
                i,
                nearest(),
                TexEnv { mode: TexEnvMode::Combine(chain[i]), color: [0.5, 0.6, 0.7, 0.3], lod_bias: 0.0 },
            )
        })
        .collect();
    cases.push(case(
        "multitexture",
        "four-unit-combine-chain",
        textures.clone(),
        draw(units, quad(4, [0.0, 1.0], [0.0, 1.0])),
    ));
    // Crossbar: unit 1 reads unit 0's and unit 2's textures.
    let crossbar = CombineState {
        rgb: CombineFunction::Interpolate,
        rgb_sources: [TextureUnit(0), TextureUnit(2), PrimaryColor],
        rgb_operands: [RgbOperand::SrcColor, RgbOperand::SrcColor, RgbOperand::SrcAlpha],
        ..Default::default()
    };
    let units = vec![
        unit(0, nearest(), TexEnv { mode: TexEnvMode::Replace, ..Default::default() }),
        unit(1, nearest(), TexEnv { mode: TexEnvMode::Combine(crossbar), ..Default::default() }),
        unit(2, nearest(), TexEnv { mode: TexEnvMode::Modulate, ..Default::default() }),
    ];
    cases.push(case("multitexture", "crossbar", textures.clone(), draw(units, quad(3, [0.0, 1.0], [0.0, 1.0]))));
    // Eight units, each modulating.
    let textures8: Vec<CaseTexture> = (0..8).map(|i| texture_2d(TextureFormat::Rgba8, 4, 4, 40 + i, false)).collect();
    let units: Vec<CaseTextureUnit> = (0..8)
        .map(|i| {
            unit(
                i,
                nearest(),
                TexEnv { mode: if i == 0 { TexEnvMode::Replace } else { TexEnvMode::Add }, ..Default::default() },
            )
        })
        .collect();
    cases.push(case("multitexture", "eight-units", textures8, draw(units, quad(8, [0.0, 1.0], [0.0, 1.0]))));
    cases
}

/// Dependent-texturing cases (no Mesa counterpart: NV_texture_shader; checked against f64 models
/// in crates/softgpu/tests/texturing.rs and shown by the `dependent-offset` scene).
pub fn dependent_cases() -> Vec<Case> {
    use softgpu::TextureShader;
    let bump = |seed: u32| CaseTexture {
        target: TextureTarget::D2,
        format: TextureFormat::Rg16Snorm,
        width: 16,
        height: 16,
        depth: 1,
        images: vec![CaseImage {
            level: 0,
            face: 0,
            texels: (0..256)
                .map(|i| {
                    let (x, y) = ((i % 16) as f32, (i / 16) as f32);
                    let a = (x * 0.8 + seed as f32).sin();
                    let b = (y * 0.6 + x * 0.3).cos();
                    [a, b, 0.0, 1.0]
                })
                .collect(),
        }],
        generate_mipmaps: false,
    };
    let pass_through = TexEnv {
        mode: TexEnvMode::Combine(CombineState {
            rgb: CombineFunction::Replace,
            rgb_sources: [CombineSource::Previous; 3],
            alpha: CombineFunction::Replace,
            alpha_sources: [CombineSource::Previous; 3],
            ..Default::default()
        }),
        ..Default::default()
    };
    let mut cases = Vec::new();
    for (name, matrix) in [
        ("offset-identity-0.05", [0.05, 0.0, 0.0, 0.05]),
        ("offset-0.15", [0.15, 0.0, 0.0, 0.15]),
        ("offset-rotated", [0.0, 0.1, -0.1, 0.0]),
        ("offset-sheared", [0.12, 0.05, 0.0, 0.02]),
    ] {
        let units = vec![
            unit(0, linear(), pass_through),
            CaseTextureUnit {
                shader: TextureShader::Offset2D { previous: 0, matrix },
                ..unit(
                    1,
                    SamplerState { min_filter: MinFilter::LinearMipmapLinear, ..Default::default() },
                    TexEnv { mode: TexEnvMode::Replace, ..Default::default() },
                )
            },
        ];
        cases.push(case(
            "dependent",
            name,
            vec![bump(1), texture_2d(TextureFormat::Rgba8, 16, 16, 50, true)],
            draw(units, quad(2, [0.0, 1.0], [0.0, 1.0])),
        ));
    }
    // Reflect a cube map through a normal map; the eye vector rides in unit 1's coordinates.
    let normals = CaseTexture {
        target: TextureTarget::D2,
        format: TextureFormat::Rgba8,
        width: 8,
        height: 8,
        depth: 1,
        images: vec![CaseImage {
            level: 0,
            face: 0,
            texels: (0..64)
                .map(|i| {
                    let n = Vec3::new(((i % 8) as f32 - 3.5) * 0.15, ((i / 8) as f32 - 3.5) * 0.15, 1.0).normalize();
                    [(n.x + 1.0) / 2.0, (n.y + 1.0) / 2.0, (n.z + 1.0) / 2.0, 1.0]
                })
                .collect(),
        }],
        generate_mipmaps: false,
    };
    let mut verts = quad(2, [0.0, 1.0], [0.0, 1.0]);
    for v in &mut verts {
        let tc = v.texcoords[0];
        v.texcoords[1] = [tc[0] - 0.5, tc[1] - 0.5, 1.0, 1.0];
    }
    let units = vec![
        unit(0, nearest(), pass_through),
        CaseTextureUnit {
            shader: TextureShader::ReflectCube { previous: 0, expand: true },
            ..unit(1, nearest(), TexEnv { mode: TexEnvMode::Replace, ..Default::default() })
        },
    ];
    cases.push(case("dependent", "reflect-cube", vec![normals, cube_texture()], draw(units, verts)));
    // Normal-index: an index map selects colours from a 16-entry table.
    let index = CaseTexture {
        target: TextureTarget::D2,
        format: TextureFormat::Index16,
        width: 8,
        height: 8,
        depth: 1,
        images: vec![CaseImage {
            level: 0,
            face: 0,
            texels: (0..64).map(|i| [((i * 7 + i / 8) % 16) as f32, 0.0, 0.0, 1.0]).collect(),
        }],
        generate_mipmaps: false,
    };
    let table = texture_2d(TextureFormat::Rgba8, 16, 1, 60, false);
    let units = vec![
        unit(0, nearest(), pass_through),
        CaseTextureUnit {
            shader: TextureShader::IndexLookup { previous: 0 },
            ..unit(1, nearest(), TexEnv { mode: TexEnvMode::Replace, ..Default::default() })
        },
    ];
    cases.push(case("dependent", "normal-index", vec![index, table], draw(units, quad(2, [0.0, 1.0], [0.0, 1.0]))));
    cases
}

/// Inputs for register-combiner demonstrations: unit 0 a bumpy normal map (unsigned, n = 2c − 1)
/// with alpha stripes, unit 1 a colour texture; `count` identical cases, one per configuration.
pub fn combiner_input_cases(names: &[&str]) -> Vec<Case> {
    let normals = CaseTexture {
        target: TextureTarget::D2,
        format: TextureFormat::Rgba8,
        width: 32,
        height: 32,
        depth: 1,
        images: vec![CaseImage {
            level: 0,
            face: 0,
            texels: (0..32 * 32)
                .map(|i| {
                    let (x, y) = ((i % 32) as f32 / 32.0, (i / 32) as f32 / 32.0);
                    let (hx, hy) = ((x * 12.0).cos() * 0.5, (y * 9.0).sin() * 0.5);
                    let n = Vec3::new(-hx, -hy, 1.0).normalize();
                    let stripe = if ((x * 8.0) as u32 + (y * 8.0) as u32).is_multiple_of(2) { 0.25 } else { 0.75 };
                    [(n.x + 1.0) / 2.0, (n.y + 1.0) / 2.0, (n.z + 1.0) / 2.0, stripe]
                })
                .collect(),
        }],
        generate_mipmaps: false,
    };
    let env = TexEnv { mode: TexEnvMode::Replace, ..Default::default() };
    names
        .iter()
        .map(|name| {
            let units = vec![unit(0, linear(), env), unit(1, linear(), env)];
            case(
                "combiners",
                name,
                vec![normals.clone(), texture_2d(TextureFormat::Rgba8, 8, 8, 70, false)],
                draw(units, quad(2, [0.0, 1.0], [0.0, 1.0])),
            )
        })
        .collect()
}

/// CopyTexSubImage: the framebuffer copied into 2D levels, a depth texture and a cube face, then
/// sampled by a later draw.
fn copy_cases() -> Vec<Case> {
    use crate::case::CaseCopy;
    use softgpu::Rect;
    let blank = |format: TextureFormat, target: TextureTarget, size: u32, levels: bool| CaseTexture {
        target,
        format,
        width: size,
        height: size,
        depth: 1,
        images: if target == TextureTarget::Cube {
            (0..6).map(|face| CaseImage { level: 0, face, texels: pattern(size, size, 80 + face) }).collect()
        } else {
            let mut images = vec![CaseImage { level: 0, face: 0, texels: pattern(size, size, 81) }];
            if levels {
                let mut l = 1;
                while (size >> l) > 0 {
                    let n = size >> l;
                    images.push(CaseImage { level: l, face: 0, texels: pattern(n, n, 82 + l) });
                    l += 1;
                }
            }
            images
        },
        generate_mipmaps: false,
    };
    // A picture to copy: three overlapping flat triangles over the cleared background, at depths.
    let picture = || {
        let tri = |pts: [(f32, f32); 3], z: f32, c: [f32; 4]| -> Vec<CaseVertex> {
            pts.iter().map(|&(x, y)| CaseVertex { position: [x, y, z, 1.0], color: c, ..Default::default() }).collect()
        };
        let mut v = tri([(4.0, 4.0), (60.0, 10.0), (20.0, 58.0)], 0.5, [0.9, 0.2, 0.1, 1.0]);
        v.extend(tri([(10.0, 50.0), (40.0, 2.0), (62.0, 62.0)], 0.0, [0.1, 0.8, 0.3, 0.5]));
        v.extend(tri([(30.0, 30.0), (63.0, 20.0), (50.0, 63.0)], -0.5, [0.2, 0.3, 0.9, 0.8]));
        CaseCommand::Draw(CaseDraw { state: depth_tested(), projection: pixels(), vertices: v, ..Default::default() })
    };
    let clear = || {
        CaseCommand::Clear(ClearCommand { color: Some([0.1, 0.1, 0.1, 1.0]), depth: Some(1.0), ..Default::default() })
    };
    let show = |sampler: SamplerState, env_bias: f32| {
        CaseCommand::Draw(draw(
            vec![unit(0, sampler, TexEnv { mode: TexEnvMode::Replace, lod_bias: env_bias, ..Default::default() })],
            quad(1, [0.0, 1.0], [0.0, 1.0]),
        ))
    };
    let copy = |texture, level, face, xoffset, yoffset, rect| {
        CaseCommand::CopyTexSubImage(CaseCopy { texture, level, face, xoffset, yoffset, rect })
    };
    let make = |name: &str, textures: Vec<CaseTexture>, commands: Vec<CaseCommand>| Case {
        name: format!("copy/{name}"),
        mechanism: "copy".into(),
        framebuffer: fb(),
        tolerance: TEXTURE_TOLERANCE,
        textures,
        commands,
    };
    let mut cases = vec![
        make(
            "color-2d",
            vec![blank(TextureFormat::Rgba8, TextureTarget::D2, 32, false)],
            vec![clear(), picture(), copy(0, 0, 0, 0, 0, Rect::new(8, 8, 32, 32)), clear(), show(nearest(), 0.0)],
        ),
        make(
            "color-offset-partial",
            vec![blank(TextureFormat::Rgba8, TextureTarget::D2, 32, false)],
            vec![clear(), picture(), copy(0, 0, 0, 8, 4, Rect::new(20, 24, 16, 20)), clear(), show(nearest(), 0.0)],
        ),
        make(
            "color-level-1",
            vec![blank(TextureFormat::Rgba8, TextureTarget::D2, 32, true)],
            vec![
                clear(),
                picture(),
                copy(0, 1, 0, 0, 0, Rect::new(16, 16, 16, 16)),
                clear(),
                show(
                    SamplerState {
                        min_filter: MinFilter::NearestMipmapNearest,
                        mag_filter: MagFilter::Nearest,
                        min_lod: 1.0,
                        ..Default::default()
                    },
                    0.0,
                ),
            ],
        ),
    ];
    // Depth: the picture's depths copied into a depth texture, then compared with r rising
    // across the quad (a projected-shadow test in miniature).
    let mut depth_show = draw(
        vec![unit(
            0,
            SamplerState { compare: Some(CompareFunction::LessEqual), ..nearest() },
            TexEnv { mode: TexEnvMode::Replace, ..Default::default() },
        )],
        quad(1, [0.0, 1.0], [0.0, 1.0]),
    );
    for v in &mut depth_show.vertices {
        let tc = v.texcoords[0];
        v.texcoords[0] = [tc[0], tc[1], 0.2 + 0.5 * tc[0], 1.0];
    }
    cases.push(make(
        "depth",
        vec![CaseTexture {
            images: vec![CaseImage { level: 0, face: 0, texels: vec![[1.0, 0.0, 0.0, 1.0]; 64 * 64] }],
            ..blank(TextureFormat::Depth24, TextureTarget::D2, 64, false)
        }],
        vec![clear(), picture(), copy(0, 0, 0, 0, 0, Rect::new(0, 0, 64, 64)), clear(), CaseCommand::Draw(depth_show)],
    ));
    // One cube face replaced by a copy, seen through NORMAL_MAP texgen on a sphere.
    let projection = Mat4::perspective_rh_gl(40f32.to_radians(), 1.0, 1.0, 10.0).to_cols_array();
    let (vertices, indices) = sphere(24);
    let mut u = unit(0, nearest(), TexEnv { mode: TexEnvMode::Replace, ..Default::default() });
    u.coords.texgen = [Some(TexGen::NormalMap), Some(TexGen::NormalMap), Some(TexGen::NormalMap), None];
    let mv = (Mat4::from_translation(Vec3::new(0.0, 0.0, -3.0))
        * Mat4::from_rotation_x(0.6)
        * Mat4::from_translation(Vec3::new(0.0, 0.0, 3.0)))
    .to_cols_array();
    let sphere_draw = CaseDraw {
        state: depth_tested(),
        projection,
        modelview: mv,
        vertices,
        indices: Some(indices),
        texture_units: vec![u],
        ..Default::default()
    };
    cases.push(make(
        "cube-face",
        vec![blank(TextureFormat::Rgba8, TextureTarget::Cube, 16, false)],
        vec![
            clear(),
            picture(),
            copy(0, 0, 2, 0, 0, Rect::new(20, 20, 16, 16)),
            clear(),
            CaseCommand::Draw(sphere_draw),
        ],
    ));
    cases
}

/// The combine state space: every function × every argument slot it reads × every source
/// (including the crossbar) × every operand, RGB and alpha, with the other arguments fixed.
pub fn combine_space_cases() -> Vec<Case> {
    use CombineFunction::*;
    use CombineSource::*;
    let sources = [Texture, TextureUnit(1), Constant, PrimaryColor, Previous];
    let source_name = |s: CombineSource| match s {
        Texture => "texture".to_string(),
        TextureUnit(n) => format!("texture{n}"),
        Constant => "constant".into(),
        PrimaryColor => "primary".into(),
        Previous => "previous".into(),
    };
    let args = |f: CombineFunction| match f {
        Replace => 1,
        Interpolate => 3,
        _ => 2,
    };
    let pass_through = TexEnv {
        mode: TexEnvMode::Combine(CombineState {
            rgb: Replace,
            rgb_sources: [Previous; 3],
            alpha: Replace,
            alpha_sources: [Previous; 3],
            ..Default::default()
        }),
        ..Default::default()
    };
    let textures =
        vec![texture_2d(TextureFormat::Rgba8, 8, 8, 90, false), texture_2d(TextureFormat::Rgba8, 8, 8, 91, false)];
    let build = |name: String, combine: CombineState| {
        let env = TexEnv { mode: TexEnvMode::Combine(combine), color: [0.3, 0.8, 0.45, 0.35], lod_bias: 0.0 };
        let units = vec![unit(0, nearest(), env), unit(1, nearest(), pass_through)];
        case("combine_space", &name, textures.clone(), draw(units, quad(2, [0.0, 1.0], [0.0, 1.0])))
    };
    let mut cases = Vec::new();
    for function in [Replace, Modulate, Add, AddSigned, Interpolate, Subtract, Dot3Rgb, Dot3Rgba] {
        for slot in 0..args(function) {
            for source in sources {
                for operand in [
                    RgbOperand::SrcColor,
                    RgbOperand::OneMinusSrcColor,
                    RgbOperand::SrcAlpha,
                    RgbOperand::OneMinusSrcAlpha,
                ] {
                    let mut combine = CombineState { rgb: function, ..Default::default() };
                    combine.rgb_sources = [Texture, Previous, Constant];
                    combine.rgb_sources[slot] = source;
                    combine.rgb_operands[slot] = operand;
                    let name = format!("rgb-{function:?}-arg{slot}-{}-{operand:?}", source_name(source)).to_lowercase();
                    cases.push(build(name, combine));
                }
            }
        }
    }
    for function in [Replace, Modulate, Add, AddSigned, Interpolate, Subtract] {
        for slot in 0..args(function) {
            for source in sources {
                for operand in [AlphaOperand::SrcAlpha, AlphaOperand::OneMinusSrcAlpha] {
                    let mut combine = CombineState { alpha: function, ..Default::default() };
                    combine.alpha_sources = [Texture, Previous, Constant];
                    combine.alpha_sources[slot] = source;
                    combine.alpha_operands[slot] = operand;
                    let name =
                        format!("alpha-{function:?}-arg{slot}-{}-{operand:?}", source_name(source)).to_lowercase();
                    cases.push(build(name, combine));
                }
            }
        }
    }
    cases
}

/// Magnified LINEAR views of unorm8 textures whose every pixel Mesa must match exactly: REPEAT and
/// CLAMP_TO_EDGE, power-of-two and other sizes, RGBA8, RGB8 and LUMINANCE8, with REPLACE (the
/// filtered texel itself; MODULATE's float product may differ by 1/255 in a few pixels).
/// `precision` picks the sampler's filter arithmetic (the reference test also runs them in f32 to
/// show that the fixed-point rule is what matches).
pub fn filter_precision_cases(precision: softgpu::FilterPrecision) -> Vec<Case> {
    let configurations = [
        (
            "repeat-16x16-rgba",
            TextureFormat::Rgba8,
            16,
            16,
            WrapMode::Repeat,
            TexEnvMode::Replace,
            [0.13, 1.41],
            [-0.27, 0.96],
        ),
        (
            "clamp-13x7-rgb",
            TextureFormat::Rgb8,
            13,
            7,
            WrapMode::ClampToEdge,
            TexEnvMode::Replace,
            [-0.1037, 1.1113],
            [0.0519, 0.9173],
        ),
        (
            "repeat-10x6-luminance",
            TextureFormat::Luminance8,
            10,
            6,
            WrapMode::Repeat,
            TexEnvMode::Replace,
            [-1.3071, 0.4093],
            [0.2117, 1.7231],
        ),
        (
            "repeat-32x8-rgba-skewed",
            TextureFormat::Rgba8,
            32,
            8,
            WrapMode::Repeat,
            TexEnvMode::Replace,
            [0.7, 1.9],
            [2.1, 2.6],
        ),
        (
            "clamp-16x16-rgba",
            TextureFormat::Rgba8,
            16,
            16,
            WrapMode::ClampToEdge,
            TexEnvMode::Replace,
            [-0.1, 1.1],
            [0.05, 0.9],
        ),
    ];
    configurations
        .into_iter()
        .map(|(name, format, w, h, wrap, mode, s, t)| {
            let sampler = SamplerState { wrap_s: wrap, wrap_t: wrap, filter_precision: precision, ..linear() };
            let env = TexEnv { mode, ..Default::default() };
            let d = draw(vec![unit(0, sampler, env)], quad(1, s, t));
            let mut c = case("filter", name, vec![texture_2d(format, w, h, 3, false)], d);
            // Every pixel identical. The coordinate ranges are irregular on purpose: where
            // s·n·256 lands within an ulp of a rounding tie, the two sides' interpolated
            // coordinates (which may differ in the last bit) could round either way.
            c.tolerance = Tolerance::Exact;
            c
        })
        .collect()
}
