//! Texturing through the whole pipeline: fragment programs that sample and discard, and dependent
//! reads (offset 2D, reflect cube map, normal index) against an f64 model written from
//! NV_texture_shader / ATI_envmap_bumpmap, sharing no code with the pipeline.

use softgpu::sampler::{sample, LodSource, SampleRequest};
use softgpu::*;

const N: u32 = 32;

fn ortho() -> FixedFunction {
    FixedFunction {
        clip_from_eye: glam::Mat4::orthographic_rh_gl(0.0, N as f32, 0.0, N as f32, -1.0, 1.0),
        texture_units: vec![TexCoordUnit::default(), TexCoordUnit::default()],
        ..Default::default()
    }
}

/// A full-target quad whose unit 0 and 1 coordinates are (x/N, y/N), with `r` on unit 1.
fn quad(r: f32) -> VertexAttributes {
    let n = N as f32;
    let corners = [[0.0, 0.0], [n, 0.0], [n, n], [0.0, n]];
    let mut a = VertexAttributes::from_positions(corners.iter().map(|c| [c[0], c[1], 0.0, 1.0]).collect());
    let tc: Vec<[f32; 4]> = corners.iter().map(|c| [c[0] / n, c[1] / n, r, 1.0]).collect();
    a.texcoords = vec![Attribute::PerVertex(tc.clone()), Attribute::PerVertex(tc)];
    a
}

fn float_target() -> Framebuffer {
    Framebuffer::new(FramebufferDescriptor {
        width: N,
        height: N,
        color: Some(ColorFormat::Rgba32F),
        depth: None,
        stencil_bits: 0,
    })
    .unwrap()
}

fn render(fragment: FragmentStage<'_>, attributes: &VertexAttributes) -> (Vec<[f32; 4]>, FrameStats) {
    let mut fb = float_target();
    let program = ortho();
    let stats = Renderer::new(2)
        .unwrap()
        .render(
            &mut fb,
            &[
                Command::Clear(ClearCommand { color: Some([0.25, 0.5, 0.75, 1.0]), ..Default::default() }),
                Command::Draw(Draw {
                    state: RenderState::default(),
                    vertex_program: &program,
                    fragment,
                    attributes,
                    topology: Topology::TriangleFan,
                    indices: None,
                }),
            ],
        )
        .unwrap();
    (fb.read_rgba_f32_bottom_up().unwrap(), stats)
}

fn pattern(w: u32, h: u32) -> Vec<[f32; 4]> {
    (0..w * h)
        .map(|i| [(i % w) as f32 / w as f32, (i / w) as f32 / h as f32, ((i * 7) % 11) as f32 / 11.0, 1.0])
        .collect()
}

fn nearest_repeat() -> SamplerState {
    SamplerState { min_filter: MinFilter::Nearest, mag_filter: MagFilter::Nearest, ..Default::default() }
}

/// Exact NEAREST + REPEAT fetch of a row-major texture at (s, t).
fn fetch_nearest(texels: &[[f32; 4]], w: u32, h: u32, s: f64, t: f64) -> [f32; 4] {
    let i = ((s - s.floor()) * w as f64).floor() as u32 % w;
    let j = ((t - t.floor()) * h as f64).floor() as u32 % h;
    texels[(j * w + i) as usize]
}

/// A fragment program that samples unit 0 at its projected coordinates and discards where s > ¾.
struct SampleAndDiscard<'a> {
    texture: &'a Texture,
    sampler: SamplerState,
}

impl FragmentProgram for SampleAndDiscard<'_> {
    fn varyings_read(&self) -> usize {
        TEXCOORD_VARYINGS + 4
    }
    fn may_discard(&self) -> bool {
        true
    }
    fn shade(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        let v = &stamp.varyings[TEXCOORD_VARYINGS..];
        let coords = [v[0], v[1], v[2]];
        let request =
            SampleRequest { coords: &coords, lanes: stamp.coverage, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
        let mut fetches = 0;
        out.color = sample(self.texture, &self.sampler, &request, &mut fetches);
        out.texel_fetches += fetches;
        for (lane, s) in coords[0].iter().enumerate() {
            if *s > 0.75 {
                out.discard |= 1 << lane;
            }
        }
    }
}

#[test]
fn a_fragment_program_samples_like_the_fixed_stage_and_discards() {
    let texels = pattern(8, 8);
    let texture = Texture::from_rgba_2d(TextureFormat::Rgba32F, 8, 8, &texels).unwrap();
    let sampler = SamplerState { min_filter: MinFilter::Linear, ..Default::default() };
    let attributes = quad(0.0);
    let stages = TextureStages {
        units: vec![Some(TextureUnit {
            texture: &texture,
            sampler,
            env: TexEnv { mode: TexEnvMode::Replace, ..Default::default() },
            shader: TextureShader::Standard,
        })],
        precision: EnvPrecision::Float,
        register_combiners: None,
        ..Default::default()
    };
    let (fixed, fixed_stats) = render(FragmentStage::Textured(&stages), &attributes);
    let program = SampleAndDiscard { texture: &texture, sampler };
    let (programmed, program_stats) = render(FragmentStage::Program(&program), &attributes);
    for y in 0..N as usize {
        for x in 0..N as usize {
            let i = y * N as usize + x;
            let s = (x as f32 + 0.5) / N as f32;
            if s > 0.75 {
                assert_eq!(programmed[i], [0.25, 0.5, 0.75, 1.0], "({x},{y}) was discarded");
            } else {
                assert_eq!(programmed[i], fixed[i], "({x},{y})");
            }
        }
    }
    // LINEAR reads 4 texels per fragment; the program reports its own reads.
    assert_eq!(fixed_stats.total().texel_fetches, vec![4 * (N * N) as u64]);
    assert_eq!(program_stats.total().texel_fetches, vec![4 * (N * N) as u64]);
    assert_eq!(program_stats.total().fragments_discarded, (N * N / 4) as u64);
}

#[test]
fn offset_2d_reads_at_s_plus_matrix_times_ds_dt() {
    // The bump map: (ds, dt) per texel, signed.
    let bump: Vec<[f32; 4]> =
        (0..16).map(|i| [((i * 5) % 7) as f32 / 7.0 - 0.5, ((i * 3) % 5) as f32 / 5.0 - 0.4, 0.0, 1.0]).collect();
    let bump_texture = Texture::from_rgba_2d(TextureFormat::Rgba32F, 4, 4, &bump).unwrap();
    let target = pattern(8, 8);
    let target_texture = Texture::from_rgba_2d(TextureFormat::Rgba32F, 8, 8, &target).unwrap();
    let matrix = [0.3, -0.1, 0.2, 0.45];
    let stages = TextureStages {
        units: vec![
            Some(TextureUnit {
                texture: &bump_texture,
                sampler: nearest_repeat(),
                // The bump unit contributes nothing to the colour itself.
                env: TexEnv {
                    mode: TexEnvMode::Combine(CombineState {
                        rgb: CombineFunction::Replace,
                        rgb_sources: [CombineSource::Previous; 3],
                        alpha: CombineFunction::Replace,
                        alpha_sources: [CombineSource::Previous; 3],
                        ..Default::default()
                    }),
                    ..Default::default()
                },
                shader: TextureShader::Standard,
            }),
            Some(TextureUnit {
                texture: &target_texture,
                sampler: nearest_repeat(),
                env: TexEnv { mode: TexEnvMode::Replace, ..Default::default() },
                shader: TextureShader::Offset2D { previous: 0, matrix },
            }),
        ],
        precision: EnvPrecision::Float,
        register_combiners: None,
        ..Default::default()
    };
    let (image, stats) = render(FragmentStage::Textured(&stages), &quad(0.0));
    let mut checked = 0;
    for y in 0..N {
        for x in 0..N {
            let (s, t) = ((x as f64 + 0.5) / N as f64, (y as f64 + 0.5) / N as f64);
            let d = fetch_nearest(&bump, 4, 4, s, t);
            let (ds, dt) = (d[0] as f64, d[1] as f64);
            let s2 = s + matrix[0] as f64 * ds + matrix[2] as f64 * dt;
            let t2 = t + matrix[1] as f64 * ds + matrix[3] as f64 * dt;
            // Skip centres within float noise of a texel boundary.
            let near_edge = |c: f64| ((c * 8.0) - (c * 8.0).round()).abs() < 1e-4;
            if near_edge(s2) || near_edge(t2) {
                continue;
            }
            let expected = fetch_nearest(&target, 8, 8, s2, t2);
            assert_eq!(image[(y * N + x) as usize], expected, "({x},{y})");
            checked += 1;
        }
    }
    assert!(checked > (N * N * 9 / 10) as usize);
    assert_eq!(stats.total().dependent_fetches, (N * N) as u64);
}

fn cube_from_faces(size: u32) -> (Texture, Vec<Vec<[f32; 4]>>) {
    let mut t = Texture::new(TextureTarget::Cube, TextureFormat::Rgba32F, size, size, 1).unwrap();
    let faces: Vec<Vec<[f32; 4]>> = (0..6)
        .map(|f| {
            (0..size * size)
                .map(|i| [f as f32 / 6.0, (i % size) as f32 / size as f32, (i / size) as f32 / size as f32, 1.0])
                .collect()
        })
        .collect();
    for (f, texels) in faces.iter().enumerate() {
        t.upload_face(f as u32, 0, texels).unwrap();
    }
    (t, faces)
}

/// Face and (s, t) by Table 3.19, written again here.
fn reference_cube(r: [f64; 3]) -> (usize, f64, f64) {
    let [x, y, z] = r;
    let (ax, ay, az) = (x.abs(), y.abs(), z.abs());
    let (face, sc, tc, ma) = if az >= ax && az >= ay {
        if z >= 0.0 {
            (4, x, -y, az)
        } else {
            (5, -x, -y, az)
        }
    } else if ay >= ax {
        if y >= 0.0 {
            (2, x, z, ay)
        } else {
            (3, x, -z, ay)
        }
    } else if x >= 0.0 {
        (0, -z, -y, ax)
    } else {
        (1, z, -y, ax)
    };
    (face, 0.5 * (sc / ma + 1.0), 0.5 * (tc / ma + 1.0))
}

#[test]
fn reflect_cube_reads_at_the_reflected_eye_vector() {
    // Normals vary per texel (unsigned, expanded by 2c − 1).
    let normals: Vec<[f32; 4]> = (0..16)
        .map(|i| {
            let n = glam::Vec3::new(((i % 4) as f32 - 1.5) * 0.3, ((i / 4) as f32 - 1.5) * 0.3, 1.0).normalize();
            [(n.x + 1.0) / 2.0, (n.y + 1.0) / 2.0, (n.z + 1.0) / 2.0, 1.0]
        })
        .collect();
    let normal_texture = Texture::from_rgba_2d(TextureFormat::Rgba32F, 4, 4, &normals).unwrap();
    let (cube, faces) = cube_from_faces(8);
    let stages = TextureStages {
        units: vec![
            Some(TextureUnit {
                texture: &normal_texture,
                sampler: nearest_repeat(),
                env: TexEnv { mode: TexEnvMode::Replace, ..Default::default() },
                shader: TextureShader::Standard,
            }),
            Some(TextureUnit {
                texture: &cube,
                sampler: SamplerState {
                    wrap_s: WrapMode::ClampToEdge,
                    wrap_t: WrapMode::ClampToEdge,
                    ..nearest_repeat()
                },
                env: TexEnv { mode: TexEnvMode::Replace, ..Default::default() },
                shader: TextureShader::ReflectCube { previous: 0, expand: true },
            }),
        ],
        precision: EnvPrecision::Float,
        register_combiners: None,
        ..Default::default()
    };
    // Unit 1's (s, t, r) is the eye vector: (x/N, y/N, 0.7).
    let (image, _) = render(FragmentStage::Textured(&stages), &quad(0.7));
    let mut checked = 0;
    for y in 0..N {
        for x in 0..N {
            let (s, t) = ((x as f64 + 0.5) / N as f64, (y as f64 + 0.5) / N as f64);
            let c = fetch_nearest(&normals, 4, 4, s, t);
            let n = [2.0 * c[0] as f64 - 1.0, 2.0 * c[1] as f64 - 1.0, 2.0 * c[2] as f64 - 1.0];
            let e = [s, t, 0.7];
            let ne = n[0] * e[0] + n[1] * e[1] + n[2] * e[2];
            let nn = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
            let r = [2.0 * n[0] * ne / nn - e[0], 2.0 * n[1] * ne / nn - e[1], 2.0 * n[2] * ne / nn - e[2]];
            let (face, fs, ft) = reference_cube(r);
            let near = |c: f64| ((c * 8.0) - (c * 8.0).round()).abs() < 1e-4;
            let sorted = {
                let mut a = r.map(f64::abs);
                a.sort_by(f64::total_cmp);
                a
            };
            if near(fs) || near(ft) || (sorted[2] - sorted[1]).abs() < 1e-5 {
                continue;
            }
            let i = ((fs * 8.0).floor() as usize).min(7);
            let j = ((ft * 8.0).floor() as usize).min(7);
            assert_eq!(image[(y * N + x) as usize], faces[face][j * 8 + i], "({x},{y}) r = {r:?}");
            checked += 1;
        }
    }
    assert!(checked > (N * N * 8 / 10) as usize, "{checked}");
}

#[test]
fn normal_index_maps_look_up_a_table() {
    let indices: Vec<[f32; 4]> = (0..16).map(|i| [((i * 5) % 16) as f32, 0.0, 0.0, 1.0]).collect();
    let index_texture = Texture::from_rgba_2d(TextureFormat::Index16, 4, 4, &indices).unwrap();
    let table: Vec<[f32; 4]> = (0..16).map(|i| [i as f32 / 16.0, 1.0 - i as f32 / 16.0, 0.5, 1.0]).collect();
    let table_texture = Texture::from_rgba_2d(TextureFormat::Rgba32F, 16, 1, &table).unwrap();
    let stages = TextureStages {
        units: vec![
            Some(TextureUnit {
                texture: &index_texture,
                sampler: nearest_repeat(),
                env: TexEnv { mode: TexEnvMode::Replace, ..Default::default() },
                shader: TextureShader::Standard,
            }),
            Some(TextureUnit {
                texture: &table_texture,
                sampler: nearest_repeat(),
                env: TexEnv { mode: TexEnvMode::Replace, ..Default::default() },
                shader: TextureShader::IndexLookup { previous: 0 },
            }),
        ],
        precision: EnvPrecision::Float,
        register_combiners: None,
        ..Default::default()
    };
    let (image, _) = render(FragmentStage::Textured(&stages), &quad(0.0));
    for y in 0..N {
        for x in 0..N {
            let (s, t) = ((x as f64 + 0.5) / N as f64, (y as f64 + 0.5) / N as f64);
            let index = fetch_nearest(&indices, 4, 4, s, t)[0] as usize;
            assert_eq!(image[(y * N + x) as usize], table[index], "({x},{y})");
        }
    }
}

#[test]
fn unorm8_precision_bands_where_float_does_not() {
    // Four units each halving the colour then doubling it back: in float the result is exact, in
    // 8-bit unsigned arithmetic the odd low bits are lost at every halving.
    let white = Texture::from_rgba_2d(TextureFormat::Rgba32F, 1, 1, &[[0.5, 0.5, 0.5, 1.0]]).unwrap();
    let halve = TexEnv { mode: TexEnvMode::Modulate, ..Default::default() };
    let double = TexEnv {
        mode: TexEnvMode::Combine(CombineState {
            rgb: CombineFunction::Replace,
            rgb_sources: [CombineSource::Previous; 3],
            rgb_scale: 2.0,
            ..Default::default()
        }),
        ..Default::default()
    };
    let unit =
        |env| Some(TextureUnit { texture: &white, sampler: nearest_repeat(), env, shader: TextureShader::Standard });
    let mut attributes = quad(0.0);
    let n = N as f32;
    attributes.colors = Attribute::PerVertex(vec![
        [0.0, 0.0, 0.0, 1.0],
        [1.0, 1.0, 1.0, 1.0],
        [1.0, 1.0, 1.0, 1.0],
        [0.0, 0.0, 0.0, 1.0],
    ]);
    let _ = n;
    let mut results = Vec::new();
    for precision in [EnvPrecision::Float, EnvPrecision::Unorm8] {
        let stages = TextureStages {
            units: vec![unit(halve), unit(double), unit(halve), unit(double)],
            precision,
            register_combiners: None,
            ..Default::default()
        };
        let mut program = ortho();
        program.texture_units = vec![TexCoordUnit::default(); 4];
        let mut fb = float_target();
        let mut a = attributes.clone();
        a.texcoords = vec![a.texcoords[0].clone(); 4];
        Renderer::new(1)
            .unwrap()
            .render(
                &mut fb,
                &[Command::Draw(Draw {
                    state: RenderState::default(),
                    vertex_program: &program,
                    fragment: FragmentStage::Textured(&stages),
                    attributes: &a,
                    topology: Topology::TriangleFan,
                    indices: None,
                })],
            )
            .unwrap();
        results.push(fb.read_rgba_f32_bottom_up().unwrap());
    }
    let distinct = |img: &Vec<[f32; 4]>| {
        let mut v: Vec<u32> = img.iter().take(N as usize).map(|p| (p[0] * 1e6) as u32).collect();
        v.sort();
        v.dedup();
        v.len()
    };
    // A ramp across 32 pixels keeps 32 distinct values in float; 8-bit rounding with a halving
    // keeps every value even, so steps merge pairwise and the ramp bands.
    assert_eq!(distinct(&results[0]), N as usize);
    assert!(results[1].iter().all(|p| ((p[0] * 255.0).round() as u32).is_multiple_of(2)));
}

#[test]
fn copy_tex_sub_image_reads_the_framebuffer_in_gl_orientation() {
    let mut fb = Framebuffer::new(FramebufferDescriptor::rgba8_d24_s8(8, 8)).unwrap();
    let program =
        FixedFunction::new(glam::Mat4::IDENTITY, glam::Mat4::orthographic_rh_gl(0.0, 8.0, 0.0, 8.0, -1.0, 1.0));
    // The bottom half red, the top half green, at depth 0.25.
    let mut a = VertexAttributes::from_positions(vec![
        [0.0, 0.0, 0.5, 1.0],
        [8.0, 0.0, 0.5, 1.0],
        [8.0, 4.0, 0.5, 1.0],
        [0.0, 4.0, 0.5, 1.0],
        [0.0, 4.0, 0.5, 1.0],
        [8.0, 4.0, 0.5, 1.0],
        [8.0, 8.0, 0.5, 1.0],
        [0.0, 8.0, 0.5, 1.0],
    ]);
    a.colors = Attribute::PerVertex([[1.0, 0.0, 0.0, 1.0]; 4].into_iter().chain([[0.0, 1.0, 0.0, 1.0]; 4]).collect());
    let indices = [0u32, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7];
    let mut state = RenderState::default();
    state.depth.test_enabled = true;
    Renderer::new(1)
        .unwrap()
        .render(
            &mut fb,
            &[
                Command::Clear(ClearCommand::all([0.0; 4], 1.0, 0)),
                Command::Draw(Draw {
                    state,
                    vertex_program: &program,
                    fragment: FragmentStage::Color,
                    attributes: &a,
                    topology: Topology::TriangleList,
                    indices: Some(&indices),
                }),
            ],
        )
        .unwrap();
    let mut color = Texture::new(TextureTarget::D2, TextureFormat::Rgba8, 4, 4, 1).unwrap();
    color.copy_from_framebuffer(0, 0, 0, 0, &fb, Rect::new(2, 2, 4, 4)).unwrap();
    // Texel row 0 comes from window row 2 (red), row 3 from window row 5 (green).
    assert_eq!(color.level(0, 0).texel(0, 0, 0), [1.0, 0.0, 0.0, 1.0]);
    assert_eq!(color.level(0, 0).texel(3, 3, 0), [0.0, 1.0, 0.0, 1.0]);
    let mut depth = Texture::new(TextureTarget::D2, TextureFormat::Depth24, 8, 8, 1).unwrap();
    depth.copy_from_framebuffer(0, 0, 0, 0, &fb, Rect::new(0, 0, 8, 8)).unwrap();
    assert!((depth.level(0, 0).texel(5, 5, 0)[0] - 0.25).abs() < 1e-6);
    assert!(color.copy_from_framebuffer(0, 0, 2, 2, &fb, Rect::new(0, 0, 4, 4)).is_err());
}

/// Render to texture: a rendered framebuffer's colour and depth buffers become textures read in
/// place, and sample exactly like the same pixels copied with CopyTexSubImage.
#[test]
fn render_to_texture_reads_the_target_in_place() {
    let render = || {
        let mut fb = Framebuffer::new(FramebufferDescriptor::rgba8_d24_s8(16, 16)).unwrap();
        let program =
            FixedFunction::new(glam::Mat4::IDENTITY, glam::Mat4::orthographic_rh_gl(0.0, 16.0, 0.0, 16.0, -1.0, 1.0));
        let mut a = VertexAttributes::from_positions(vec![
            [1.0, 1.0, 0.5, 1.0],
            [15.0, 3.0, -0.25, 1.0],
            [6.0, 14.0, 0.0, 1.0],
        ]);
        a.colors = Attribute::PerVertex(vec![[1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 0.5], [0.0, 0.0, 1.0, 0.25]]);
        let mut state = RenderState::default();
        state.depth.test_enabled = true;
        Renderer::new(1)
            .unwrap()
            .render(
                &mut fb,
                &[
                    Command::Clear(ClearCommand::all([0.2, 0.3, 0.4, 1.0], 1.0, 0)),
                    Command::Draw(Draw {
                        state,
                        vertex_program: &program,
                        fragment: FragmentStage::Color,
                        attributes: &a,
                        topology: Topology::TriangleList,
                        indices: None,
                    }),
                ],
            )
            .unwrap();
        fb
    };
    let fb = render();
    let mut copied = Texture::new(TextureTarget::D2, TextureFormat::Rgba8, 16, 16, 1).unwrap();
    copied.upload(0, 0, &vec![[0.0; 4]; 256]).unwrap();
    copied.copy_from_framebuffer(0, 0, 0, 0, &fb, Rect::new(0, 0, 16, 16)).unwrap();
    let mut copied_depth = Texture::new(TextureTarget::D2, TextureFormat::Depth24, 16, 16, 1).unwrap();
    copied_depth.upload(0, 0, &vec![[0.0; 4]; 256]).unwrap();
    copied_depth.copy_from_framebuffer(0, 0, 0, 0, &fb, Rect::new(0, 0, 16, 16)).unwrap();
    let in_place = Texture::from_render_target(fb.clone(), false).unwrap();
    let in_place_depth = Texture::from_render_target(fb, true).unwrap();
    assert!(in_place.level(0, 0).is_render_target() && in_place_depth.level(0, 0).is_render_target());
    assert_eq!((in_place.format(), in_place_depth.format()), (TextureFormat::Rgba8, TextureFormat::Depth24));
    for j in 0..16 {
        for i in 0..16 {
            assert_eq!(in_place.level(0, 0).texel(i, j, 0), copied.level(0, 0).texel(i, j, 0), "({i},{j})");
            assert_eq!(
                in_place_depth.level(0, 0).texel(i, j, 0)[0],
                copied_depth.level(0, 0).texel(i, j, 0)[0],
                "depth ({i},{j})"
            );
        }
    }
    // Sampled through the pipeline, with LINEAR and depth comparison, both give the same image.
    let sample_with = |texture: &Texture, sampler: SamplerState| {
        let stages = TextureStages {
            units: vec![Some(TextureUnit {
                texture,
                sampler,
                env: TexEnv { mode: TexEnvMode::Replace, ..Default::default() },
                shader: TextureShader::Standard,
            })],
            ..Default::default()
        };
        render_image(FragmentStage::Textured(&stages), &quad(0.4))
    };
    let linear = SamplerState { min_filter: MinFilter::Linear, ..Default::default() };
    assert_eq!(sample_with(&in_place, linear), sample_with(&copied, linear));
    let shadow = SamplerState { compare: Some(CompareFunction::LessEqual), ..linear };
    assert_eq!(sample_with(&in_place_depth, shadow), sample_with(&copied_depth, shadow));
    // Writing into a render-target level turns it into ordinary texels first.
    let mut written = in_place.clone();
    written.upload(0, 0, &vec![[0.5; 4]; 256]).unwrap();
    assert!(!written.level(0, 0).is_render_target());
    // One cube face from a render target of the right size and format.
    let mut cube = Texture::new(TextureTarget::Cube, TextureFormat::Rgba8, 16, 16, 1).unwrap();
    cube.set_face_from_render_target(3, render(), false).unwrap();
    assert_eq!(cube.level(3, 0).texel(5, 5, 0), copied.level(0, 0).texel(5, 5, 0));
    assert!(cube
        .set_face_from_render_target(2, Framebuffer::new(FramebufferDescriptor::rgba8_d24_s8(8, 8)).unwrap(), false)
        .is_err());
}

fn render_image(fragment: FragmentStage<'_>, attributes: &VertexAttributes) -> Vec<[f32; 4]> {
    render(fragment, attributes).0
}
