//! Smoke tests of texturing through the GL reference: what Mesa llvmpipe does with the texture
//! state of a case, checked against values worked out by hand (not against softgpu).

use ref_gl::{with_reference, RefGlError};
use softgpu::{
    ClearCommand, ColorFormat, CombineFunction, CombineSource, CombineState, CompareFunction, FramebufferDescriptor,
    MagFilter, MinFilter, RenderState, SamplerState, TexCoordUnit, TexEnv, TexEnvMode, TexGen, TextureFormat,
    TextureShader, TextureTarget, Topology,
};
use softgpu_cases::{
    Case, CaseCommand, CaseDraw, CaseImage, CaseOutput, CaseTexture, CaseTextureUnit, CaseVertex, Tolerance,
};

const SIZE: u32 = 8;

fn framebuffer(width: u32, height: u32) -> FramebufferDescriptor {
    FramebufferDescriptor { width, height, color: Some(ColorFormat::Rgba8), depth: None, stencil_bits: 0 }
}

fn case(framebuffer: FramebufferDescriptor, textures: Vec<CaseTexture>, draws: Vec<CaseDraw>) -> Case {
    let mut commands = vec![CaseCommand::Clear(ClearCommand::all([0.0; 4], 1.0, 0))];
    commands.extend(draws.into_iter().map(CaseCommand::Draw));
    Case {
        name: "textures_smoke/test".into(),
        mechanism: "texturing".into(),
        framebuffer,
        tolerance: Tolerance::Exact,
        textures,
        commands,
    }
}

fn try_run(case: &Case) -> Result<CaseOutput, RefGlError> {
    with_reference(|gl| gl.run(case)).expect("OSMesa opens")
}

fn run(case: &Case) -> CaseOutput {
    try_run(case).expect("case runs")
}

/// The RGBA8 pixel at (x, y), y counted from the bottom.
fn pixel(output: &CaseOutput, x: u32, y: u32) -> [u8; 4] {
    let color = output.color_rgba8.as_ref().expect("colour buffer");
    let i = ((y * output.width + x) * 4) as usize;
    color[i..i + 4].try_into().unwrap()
}

fn unorm8(c: f32) -> u8 {
    (c.clamp(0.0, 1.0) * 255.0).round() as u8
}

fn texture_2d(format: TextureFormat, width: u32, height: u32, texels: Vec<[f32; 4]>) -> CaseTexture {
    CaseTexture {
        target: TextureTarget::D2,
        format,
        width,
        height,
        depth: 1,
        images: vec![CaseImage { level: 0, face: 0, texels }],
        generate_mipmaps: false,
    }
}

fn nearest() -> SamplerState {
    SamplerState { min_filter: MinFilter::Nearest, mag_filter: MagFilter::Nearest, ..Default::default() }
}

fn unit(texture: usize, sampler: SamplerState, mode: TexEnvMode) -> CaseTextureUnit {
    CaseTextureUnit {
        texture: Some(texture),
        sampler,
        env: TexEnv { mode, ..Default::default() },
        coords: TexCoordUnit::default(),
        shader: TextureShader::Standard,
    }
}

/// The rectangle `[x0, x1] × [y0, y1]` in NDC as two triangles, texture coordinates of unit 0
/// from `tex(x, y)` at each corner (x, y in 0..1 across the rectangle).
fn quad(
    [x0, y0, x1, y1]: [f32; 4],
    color: [f32; 4],
    normal: [f32; 3],
    units: Vec<CaseTextureUnit>,
    tex: impl Fn(f32, f32) -> [f32; 4],
) -> CaseDraw {
    let corners = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    CaseDraw {
        state: RenderState::default(),
        topology: Topology::TriangleList,
        vertices: corners
            .iter()
            .map(|&[u, v]| CaseVertex {
                position: [x0 + (x1 - x0) * u, y0 + (y1 - y0) * v, 0.0, 1.0],
                color,
                normal,
                texcoords: vec![tex(u, v)],
                ..Default::default()
            })
            .collect(),
        texture_units: units,
        ..Default::default()
    }
}

/// A full-screen quad with (s, t) = (0, 0) at the bottom left and (1, 1) at the top right.
fn full_screen(color: [f32; 4], units: Vec<CaseTextureUnit>) -> CaseDraw {
    quad([-1.0, -1.0, 1.0, 1.0], color, [0.0, 0.0, 1.0], units, |s, t| [s, t, 0.0, 1.0])
}

const TEXELS_2X2: [[f32; 4]; 4] = [
    [1.0, 0.0, 0.0, 1.0], // (0, 0): red
    [0.0, 1.0, 0.0, 0.8], // (1, 0): green
    [0.0, 0.0, 1.0, 0.6], // (0, 1): blue
    [0.2, 0.4, 0.6, 0.4], // (1, 1): grey-blue
];

/// Texel row 0 (t near 0) lands at the bottom of the window (GL row 0) when t grows with y: the
/// texels come back exactly with REPLACE.
#[test]
fn replace_nearest_2x2_gives_the_texels_with_row_0_at_the_bottom() {
    let output = run(&case(
        framebuffer(SIZE, SIZE),
        vec![texture_2d(TextureFormat::Rgba8, 2, 2, TEXELS_2X2.to_vec())],
        vec![full_screen([0.5; 4], vec![unit(0, nearest(), TexEnvMode::Replace)])],
    ));
    for y in 0..SIZE {
        for x in 0..SIZE {
            let texel = TEXELS_2X2[((y / 4) * 2 + x / 4) as usize];
            assert_eq!(pixel(&output, x, y), texel.map(unorm8), "pixel ({x}, {y})");
        }
    }
    assert_eq!(output.samples_passed, vec![u64::from(SIZE * SIZE)]);
}

#[test]
fn modulate_multiplies_texel_and_colour() {
    let color = [0.5, 1.0, 0.25, 0.5];
    let output = run(&case(
        framebuffer(SIZE, SIZE),
        vec![texture_2d(TextureFormat::Rgba8, 2, 2, TEXELS_2X2.to_vec())],
        vec![full_screen(color, vec![unit(0, nearest(), TexEnvMode::Modulate)])],
    ));
    for y in 0..SIZE {
        for x in 0..SIZE {
            let texel = TEXELS_2X2[((y / 4) * 2 + x / 4) as usize];
            let got = pixel(&output, x, y);
            for ch in 0..4 {
                // Both quantized to 8 bits, multiplied: within one step of the exact product.
                let expected = f32::from(unorm8(texel[ch])) * f32::from(unorm8(color[ch])) / 255.0;
                assert!(
                    (f32::from(got[ch]) - expected).abs() <= 1.0,
                    "pixel ({x}, {y}) channel {ch}: {got:?}, expected {expected}"
                );
            }
        }
    }
}

/// GL_LUMINANCE8 from RGBA source data takes L from R (Table 3.15), not a weighted sum; REPLACE
/// of a luminance texture keeps the fragment's alpha.
#[test]
fn luminance_is_taken_from_red() {
    let texel = [0.2, 0.6, 0.9, 0.3];
    let output = run(&case(
        framebuffer(SIZE, SIZE),
        vec![texture_2d(TextureFormat::Luminance8, 1, 1, vec![texel])],
        vec![full_screen([1.0, 1.0, 1.0, 0.75], vec![unit(0, nearest(), TexEnvMode::Replace)])],
    ));
    assert_eq!(pixel(&output, 3, 3), [51, 51, 51, 191]);
}

/// Intensity (I from R into all four) and alpha (A only) textures with REPLACE.
#[test]
fn intensity_and_alpha_formats() {
    let texel = [0.2, 0.6, 0.9, 0.4];
    let color = [0.5, 0.25, 1.0, 0.75];
    let replace = |format| {
        let output = run(&case(
            framebuffer(SIZE, SIZE),
            vec![texture_2d(format, 1, 1, vec![texel])],
            vec![full_screen(color, vec![unit(0, nearest(), TexEnvMode::Replace)])],
        ));
        pixel(&output, 1, 6)
    };
    assert_eq!(replace(TextureFormat::Intensity8), [51; 4]);
    assert_eq!(replace(TextureFormat::Alpha8), [128, 64, 255, 102]);
    assert_eq!(replace(TextureFormat::LuminanceAlpha8), [51, 51, 51, 102]);
    assert_eq!(replace(TextureFormat::Rgb8), [51, 153, 230, 191]);
}

const CUBE_FACES: [[f32; 4]; 6] = [
    [1.0, 0.0, 0.0, 1.0],
    [0.0, 1.0, 0.0, 1.0],
    [0.0, 0.0, 1.0, 1.0],
    [1.0, 1.0, 0.0, 1.0],
    [1.0, 0.0, 1.0, 1.0],
    [0.0, 1.0, 1.0, 1.0],
];

/// Draws six 2×2-pixel quads side by side into a 12×2 target, quad i with a normal near face i's
/// axis, sampling a cube map (face i filled with `CUBE_FACES[i]`) by NORMAL_MAP texgen on s, t
/// and r with the given q; returns the four pixels of each quad.
fn cube_faces_seen(q: f32) -> Vec<[[u8; 4]; 4]> {
    let cube = CaseTexture {
        target: TextureTarget::Cube,
        format: TextureFormat::Rgba8,
        width: 2,
        height: 2,
        depth: 1,
        images: (0..6).map(|face| CaseImage { level: 0, face, texels: vec![CUBE_FACES[face as usize]; 4] }).collect(),
        generate_mipmaps: false,
    };
    let normals: [[f32; 3]; 6] =
        [[1.0, 0.2, 0.1], [-1.0, 0.1, -0.2], [0.1, 1.0, 0.2], [-0.2, -1.0, 0.1], [0.2, -0.1, 1.0], [0.1, 0.2, -1.0]];
    let mut texcoord_unit = unit(0, nearest(), TexEnvMode::Replace);
    texcoord_unit.coords.texgen = [Some(TexGen::NormalMap), Some(TexGen::NormalMap), Some(TexGen::NormalMap), None];
    let draws = normals
        .iter()
        .enumerate()
        .map(|(i, &normal)| {
            let x0 = -1.0 + i as f32 / 3.0;
            let units = vec![texcoord_unit.clone()];
            quad([x0, -1.0, x0 + 1.0 / 3.0, 1.0], [0.5; 4], normal, units, |_, _| [0.0, 0.0, 0.0, q])
        })
        .collect();
    let output = run(&case(framebuffer(12, 2), vec![cube], draws));
    (0..6).map(|i| [(0, 0), (1, 0), (0, 1), (1, 1)].map(|(x, y)| pixel(&output, 2 * i + x, y))).collect()
}

/// A cube map sampled by NORMAL_MAP texgen on s, t and r: each quad's normal picks its face.
#[test]
fn cube_map_with_normal_map_texgen_picks_faces() {
    for (face, seen) in cube_faces_seen(1.0).iter().enumerate() {
        assert_eq!(seen, &[CUBE_FACES[face].map(unorm8); 4], "face {face}");
    }
}

/// Mesa divides cube-map coordinates by q like any others (the fixed-function TXP): a positive
/// q changes nothing, a negative q flips the direction to the opposite face. (softgpu ignores q
/// for cube maps, so the two differ for q < 0 and q = 0.)
#[test]
fn cube_map_coordinates_are_divided_by_q() {
    for (face, seen) in cube_faces_seen(2.0).iter().enumerate() {
        assert_eq!(seen, &[CUBE_FACES[face].map(unorm8); 4], "q = 2, face {face}");
    }
    for (face, seen) in cube_faces_seen(-1.0).iter().enumerate() {
        assert_eq!(seen, &[CUBE_FACES[face ^ 1].map(unorm8); 4], "q = -1, normal of face {face}");
    }
}

/// A depth texture with TEXTURE_COMPARE_MODE = COMPARE_R_TO_TEXTURE: r against the stored depth
/// gives 0 or 1 (as luminance, DEPTH_TEXTURE_MODE's initial value).
#[test]
fn depth_texture_compare_gives_zero_or_one() {
    for format in [TextureFormat::Depth16, TextureFormat::Depth24, TextureFormat::Depth32F] {
        let depth = texture_2d(format, 2, 1, vec![[0.25, 0.0, 0.0, 0.0], [0.75, 0.0, 0.0, 0.0]]);
        let sampler = SamplerState { compare: Some(CompareFunction::LessEqual), ..nearest() };
        let draw = quad(
            [-1.0, -1.0, 1.0, 1.0],
            [1.0, 1.0, 1.0, 0.5],
            [0.0, 0.0, 1.0],
            vec![unit(0, sampler, TexEnvMode::Replace)],
            |s, t| [s, t, 0.5, 1.0],
        );
        let output = run(&case(framebuffer(SIZE, SIZE), vec![depth], vec![draw]));
        for y in 0..SIZE {
            for x in 0..SIZE {
                // LEQUAL: passes (1) where r = 0.5 ≤ D, i.e. on the right texel (0.75).
                let expected = if x < SIZE / 2 { [0, 0, 0, 128] } else { [255, 255, 255, 128] };
                assert_eq!(pixel(&output, x, y), expected, "{format:?} pixel ({x}, {y})");
            }
        }
    }
}

/// GL: levels that are not given are undefined, so the initial NEAREST_MIPMAP_LINEAR filter finds
/// the texture incomplete and the unit passes the fragment colour through.
#[test]
fn a_missing_mipmap_chain_disables_the_unit_unless_generated() {
    let color = [0.25, 0.5, 0.75, 1.0];
    let only_level_0 = texture_2d(TextureFormat::Rgba8, 2, 2, TEXELS_2X2.to_vec());
    let output = run(&case(
        framebuffer(SIZE, SIZE),
        vec![only_level_0.clone()],
        vec![full_screen(color, vec![unit(0, SamplerState::default(), TexEnvMode::Replace)])],
    ));
    assert_eq!(pixel(&output, 0, 0), color.map(unorm8));

    let generated = CaseTexture { generate_mipmaps: true, ..only_level_0 };
    let output = run(&case(
        framebuffer(SIZE, SIZE),
        vec![generated],
        vec![full_screen(color, vec![unit(0, nearest(), TexEnvMode::Replace)])],
    ));
    assert_eq!(pixel(&output, 0, 0), TEXELS_2X2[0].map(unorm8));
}

/// Two units: unit 1 combines unit 0's result with its own texture and reads unit 0's texture
/// through the crossbar; a third, untextured draw afterwards is not textured.
#[test]
fn combine_with_crossbar_and_state_reset_between_draws() {
    let a = texture_2d(TextureFormat::Rgba8, 1, 1, vec![[0.5, 0.25, 1.0, 1.0]]);
    let b = texture_2d(TextureFormat::Rgba8, 1, 1, vec![[0.5, 0.5, 0.5, 1.0]]);
    let combine = CombineState {
        rgb: CombineFunction::Add,
        rgb_sources: [CombineSource::Texture, CombineSource::TextureUnit(0), CombineSource::Constant],
        ..Default::default()
    };
    let units = vec![unit(0, nearest(), TexEnvMode::Replace), unit(1, nearest(), TexEnvMode::Combine(combine))];
    let color = [0.2, 0.4, 0.6, 1.0];
    let mut multi = full_screen(color, units);
    for v in &mut multi.vertices {
        v.texcoords.push([0.5, 0.5, 0.0, 1.0]);
    }
    let left = quad([-1.0, -1.0, 0.0, 1.0], color, [0.0, 0.0, 1.0], Vec::new(), |_, _| [0.0; 4]);
    let output = run(&case(framebuffer(SIZE, SIZE), vec![a, b], vec![multi, left]));
    // Right half: B + A of the 8-bit texels = (128 + 128, 128 + 64, 128 + 255) / 255, saturated;
    // alpha = B·previous = 1.
    assert_eq!(pixel(&output, 6, 3), [255, 192, 255, 255]);
    // Left half: the untextured draw.
    assert_eq!(pixel(&output, 1, 3), color.map(unorm8));
}

/// OBJECT_LINEAR texgen and the texture matrix replace the given coordinates.
#[test]
fn object_linear_texgen_and_texture_matrix() {
    let mut u = unit(0, nearest(), TexEnvMode::Replace);
    // s = x and t = y (NDC −1..1; object and eye space agree under the identity modelview), then
    // the matrix maps them to (s + 1) / 2 and (t + 1) / 2.
    u.coords = with_matrix([0.5, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.5, 0.5, 0.0, 1.0]);
    u.coords.texgen =
        [Some(TexGen::ObjectLinear([1.0, 0.0, 0.0, 0.0])), Some(TexGen::EyeLinear([0.0, 1.0, 0.0, 0.0])), None, None];
    let draw = quad([-1.0, -1.0, 1.0, 1.0], [0.5; 4], [0.0, 0.0, 1.0], vec![u], |_, _| [9.0, 9.0, 0.0, 1.0]);
    let output = run(&case(
        framebuffer(SIZE, SIZE),
        vec![texture_2d(TextureFormat::Rgba8, 2, 2, TEXELS_2X2.to_vec())],
        vec![draw],
    ));
    for y in 0..SIZE {
        for x in 0..SIZE {
            let texel = TEXELS_2X2[((y / 4) * 2 + x / 4) as usize];
            assert_eq!(pixel(&output, x, y), texel.map(unorm8), "pixel ({x}, {y})");
        }
    }
}

/// Coordinates with the texture matrix `columns` (column-major) and no texgen. ref-gl does not
/// depend on glam, so the matrix comes through the case format's JSON (16 floats, column-major).
fn with_matrix(columns: [f32; 16]) -> TexCoordUnit {
    serde_json::from_value(serde_json::json!({ "matrix": columns })).expect("a TexCoordUnit")
}

#[test]
fn textured_cases_time_through_buffer_objects() {
    let c = case(
        framebuffer(SIZE, SIZE),
        vec![texture_2d(TextureFormat::Rgba8, 2, 2, TEXELS_2X2.to_vec())],
        vec![full_screen([0.5; 4], vec![unit(0, nearest(), TexEnvMode::Replace)])],
    );
    let times = with_reference(|gl| gl.time_case(&c, 1, 2)).expect("OSMesa opens").expect("case times");
    assert_eq!(times.len(), 2);
}

#[test]
fn index16_is_unsupported_and_bad_images_are_invalid() {
    let index = texture_2d(TextureFormat::Index16, 1, 1, vec![[1.0; 4]]);
    let draw = full_screen([1.0; 4], vec![unit(0, nearest(), TexEnvMode::Replace)]);
    let err = try_run(&case(framebuffer(SIZE, SIZE), vec![index], vec![draw.clone()])).unwrap_err();
    assert!(matches!(err, RefGlError::Unsupported(_)), "{err}");

    let short = texture_2d(TextureFormat::Rgba8, 2, 2, vec![[1.0; 4]; 3]);
    let err = try_run(&case(framebuffer(SIZE, SIZE), vec![short], vec![draw.clone()])).unwrap_err();
    assert!(matches!(err, RefGlError::InvalidCase(_)), "{err}");

    let err = try_run(&case(framebuffer(SIZE, SIZE), Vec::new(), vec![draw])).unwrap_err();
    assert!(matches!(err, RefGlError::InvalidCase(_)), "{err}");
}

/// Renders one texel of `format` on `target` with REPLACE into an RGBA32F target over a fragment
/// colour (1, 1, 1, 0.75): what the unit produced from the texel.
fn replaced_texel(format: TextureFormat, target: TextureTarget, texel: [f32; 4]) -> Result<[f32; 4], RefGlError> {
    let faces = if target == TextureTarget::Cube { 6 } else { 1 };
    let texture = CaseTexture {
        target,
        format,
        width: 1,
        height: 1,
        depth: 1,
        images: (0..faces).map(|face| CaseImage { level: 0, face, texels: vec![texel] }).collect(),
        generate_mipmaps: false,
    };
    let fb = FramebufferDescriptor { color: Some(ColorFormat::Rgba32F), ..framebuffer(2, 2) };
    let units = vec![unit(0, nearest(), TexEnvMode::Replace)];
    let draw = quad([-1.0, -1.0, 1.0, 1.0], [1.0, 1.0, 1.0, 0.75], [0.0, 0.0, 1.0], units, |_, _| [0.5, 0.5, 0.5, 1.0]);
    Ok(try_run(&case(fb, vec![texture], vec![draw]))?.color_f32.expect("float colour")[0])
}

/// Every format on every target samples (through REPLACE) as softgpu's `TextureFormat::store`
/// converts the RGBA float input, e.g. L and I from R, RG formats with blue 0 and alpha 1, depth
/// as luminance; depth formats cannot be 3D.
#[test]
fn every_format_samples_as_softgpu_stores_it() {
    use softgpu::BaseFormat;
    use TextureFormat::*;
    let texel = [0.2, 0.6, 0.9, 0.4];
    let formats = [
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
        Depth16,
        Depth24,
        Depth32F,
    ];
    for format in formats {
        let s = format.store(texel);
        let expected = match format.base() {
            BaseFormat::Alpha => [1.0, 1.0, 1.0, s[3]],
            BaseFormat::Luminance | BaseFormat::Rgb => [s[0], s[1], s[2], 0.75],
            BaseFormat::Depth => [s[0], s[0], s[0], 0.75],
            BaseFormat::LuminanceAlpha | BaseFormat::Intensity | BaseFormat::Rgba => s,
        };
        for target in [TextureTarget::D1, TextureTarget::D2, TextureTarget::D3, TextureTarget::Cube] {
            let got = replaced_texel(format, target, texel);
            if format.is_depth() && target == TextureTarget::D3 {
                assert!(matches!(got, Err(RefGlError::Unsupported(_))), "{format:?} {target:?}: {got:?}");
                continue;
            }
            let got = got.unwrap_or_else(|e| panic!("{format:?} {target:?}: {e}"));
            // llvmpipe decodes sRGB with an approximation of its own, off by up to ~1.1e-3
            // (0.28/255) from the exact EXT_texture_sRGB curve softgpu uses.
            // Mesa converts float to half toward zero (0.6 → 0.59961), softgpu to nearest even
            // (0.60010): one half-float step, 2^-11 at 0.5..1.
            let tolerance = match format {
                Srgb8Alpha8 => 1.5e-3,
                Rgba16F => 2f32.powi(-11),
                _ => 1e-4,
            };
            let close = got.iter().zip(expected).all(|(g, e)| (g - e).abs() <= tolerance);
            assert!(close, "{format:?} {target:?}: GL {got:?}, softgpu stores {expected:?}");
        }
    }
}

/// Mesa converts float depth to DEPTH_COMPONENT16/24 by truncation (k + 0.6 steps is stored as
/// k), where softgpu's `TextureFormat::store` rounds to nearest; DEPTH_COMPONENT32F is clamped to
/// [0, 1].
#[test]
fn depth_texels_are_truncated_and_float_depth_clamped() {
    for (format, steps) in [(TextureFormat::Depth16, 65535.0f64), (TextureFormat::Depth24, 16_777_215.0)] {
        for fraction in [0.4, 0.6] {
            let d = ((12345.0 + fraction) / steps) as f32;
            let got = replaced_texel(format, TextureTarget::D2, [d, 0.0, 0.0, 0.0]).expect("runs");
            assert_eq!((f64::from(got[0]) * steps).round(), 12345.0, "{format:?} 12345 + {fraction} steps");
        }
    }
    for (d, stored) in [(1.5, 1.0), (-0.5, 0.0)] {
        let got = replaced_texel(TextureFormat::Depth32F, TextureTarget::D2, [d, 0.0, 0.0, 0.0]).expect("runs");
        assert_eq!(got[0], stored, "Depth32F from {d}");
    }
}

/// GL has (at least) softgpu's 8 fixed-function units, and EXT_texture_filter_anisotropic.
#[test]
fn eight_units_and_anisotropy() {
    let t = texture_2d(TextureFormat::Rgba8, 1, 1, vec![[1.0, 0.5, 1.0, 1.0]]);
    let mut units: Vec<_> = (0..8).map(|_| unit(0, nearest(), TexEnvMode::Modulate)).collect();
    for u in &mut units {
        u.sampler.max_anisotropy = 4.0;
    }
    let output = run(&case(framebuffer(2, 2), vec![t.clone()], vec![full_screen([1.0; 4], units.clone())]));
    // 0.5 (128/255) modulated eight times.
    let expected = (0..8).fold(1.0f32, |g, _| g * 128.0 / 255.0);
    let got = pixel(&output, 0, 0);
    assert_eq!([got[0], got[2], got[3]], [255; 3]);
    assert!((f32::from(got[1]) - expected * 255.0).abs() <= 1.0, "{got:?}");
    units.push(unit(0, nearest(), TexEnvMode::Modulate));
    let err = try_run(&case(framebuffer(2, 2), vec![t], vec![full_screen([1.0; 4], units)])).unwrap_err();
    assert!(matches!(err, RefGlError::Unsupported(_)), "{err}");
}
