//! The kernels specialized per draw (depth/stencil-only stamps, the premultiplied-over blend, ...)
//! and every instruction-set path (scalar, AVX2, AVX-512) give the same bits as the general scalar
//! path: random frames rendered with them on and off, with 1, 2 and 3 workers, compare every
//! buffer and every counter but the shading ones.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use softgpu::*;

const W: u32 = 150;
const H: u32 = 110;

fn ortho_pixels() -> FixedFunction {
    let projection = glam::Mat4::orthographic_rh_gl(0.0, W as f32, 0.0, H as f32, -1.0, 1.0);
    FixedFunction::new(glam::Mat4::IDENTITY, projection)
}

fn pick<T: Copy>(rng: &mut ChaCha8Rng, values: &[T]) -> T {
    values[rng.gen_range(0..values.len())]
}

fn random_face(rng: &mut ChaCha8Rng) -> StencilFaceState {
    StencilFaceState {
        compare: pick(rng, &CompareFunction::ALL),
        reference: rng.gen_range(0..6),
        read_mask: pick(rng, &[u32::MAX, 0x3, 0xfe]),
        write_mask: pick(rng, &[u32::MAX, 0x1, 0xf0, 0]),
        fail_op: pick(rng, &StencilOperation::ALL),
        depth_fail_op: pick(rng, &StencilOperation::ALL),
        pass_op: pick(rng, &StencilOperation::ALL),
    }
}

fn random_component(rng: &mut ChaCha8Rng) -> BlendComponent {
    BlendComponent {
        equation: pick(rng, &BlendEquation::ALL),
        src_factor: pick(rng, &BlendFactor::ALL),
        dst_factor: pick(rng, &BlendFactor::ALL),
    }
}

/// A random state, biased to the combinations the specialized kernels take.
fn random_state(rng: &mut ChaCha8Rng) -> RenderState {
    let mut s =
        RenderState { cull: pick(rng, &[CullMode::None, CullMode::None, CullMode::Back]), ..Default::default() };
    s.depth.test_enabled = rng.gen_bool(0.8);
    s.depth.compare = pick(rng, &CompareFunction::ALL);
    s.depth.write_enabled = rng.gen_bool(0.6);
    s.stencil.enabled = rng.gen_bool(0.6);
    s.stencil.front = random_face(rng);
    s.stencil.back = if rng.gen_bool(0.5) { s.stencil.front } else { random_face(rng) };
    s.color_mask = pick(
        rng,
        &[ColorMask::NONE, ColorMask::NONE, ColorMask::ALL, ColorMask { r: true, g: false, b: true, a: false }],
    );
    let premultiplied_over = BlendComponent {
        equation: BlendEquation::Add,
        src_factor: BlendFactor::One,
        dst_factor: BlendFactor::OneMinusSrcAlpha,
    };
    s.blend = match rng.gen_range(0..5) {
        0 => BlendState::default(),
        1 | 2 => BlendState::uniform(premultiplied_over),
        3 => BlendState::uniform(BlendComponent::ADDITIVE),
        _ => BlendState {
            enabled: true,
            color: random_component(rng),
            alpha: random_component(rng),
            constant: [rng.gen(), rng.gen(), rng.gen(), rng.gen()],
        },
    };
    if rng.gen_bool(0.15) {
        s.alpha_test = AlphaTestState { enabled: true, compare: CompareFunction::Greater, reference: 0.4 };
    }
    if rng.gen_bool(0.3) {
        s.polygon_offset = PolygonOffsetState { enabled: true, factor: 1.5, units: 2.0, clamp: 0.0 };
    }
    s
}

struct Frame {
    attributes: Vec<VertexAttributes>,
    states: Vec<RenderState>,
}

fn random_frame(seed: u64) -> Frame {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let draws = rng.gen_range(2..6);
    let mut attributes = Vec::new();
    let mut states = Vec::new();
    for _ in 0..draws {
        let triangles = rng.gen_range(1..60);
        let mut positions = Vec::new();
        let mut colors = Vec::new();
        for _ in 0..triangles {
            // Large and small triangles, some over the whole target.
            let scale = pick(&mut rng, &[0.2f32, 0.6, 1.5]);
            let (cx, cy) = (rng.gen_range(0.0..W as f32), rng.gen_range(0.0..H as f32));
            for _ in 0..3 {
                positions.push([
                    cx + rng.gen_range(-1.0..1.0) * scale * W as f32,
                    cy + rng.gen_range(-1.0..1.0) * scale * H as f32,
                    rng.gen_range(-1.0..1.0),
                    1.0,
                ]);
                colors.push([rng.gen(), rng.gen(), rng.gen(), rng.gen()]);
            }
        }
        let mut a = VertexAttributes::from_positions(positions);
        a.colors = Attribute::PerVertex(colors);
        attributes.push(a);
        states.push(random_state(&mut rng));
    }
    Frame { attributes, states }
}

fn descriptors() -> [FramebufferDescriptor; 4] {
    let base = FramebufferDescriptor::rgba8_d24_s8(W, H);
    [
        base,
        FramebufferDescriptor { color: None, stencil_bits: 3, ..base },
        FramebufferDescriptor { color: Some(ColorFormat::Rgba32F), depth: Some(DepthFormat::D32F), ..base },
        FramebufferDescriptor { depth: Some(DepthFormat::D32F), stencil_bits: 0, ..base },
    ]
}

type Buffers = (Option<Vec<[f32; 4]>>, Option<Vec<u32>>, Option<Vec<u32>>);

fn render(frame: &Frame, descriptor: FramebufferDescriptor, renderer: &Renderer) -> (Buffers, FrameStats) {
    let program = ortho_pixels();
    let mut commands = vec![Command::Clear(ClearCommand::all([0.2, 0.3, 0.4, 0.5], 0.7, 1))];
    for (i, (a, s)) in frame.attributes.iter().zip(&frame.states).enumerate() {
        if i == 2 {
            commands.push(Command::Pass("second"));
        }
        commands.push(Command::Draw(Draw {
            state: *s,
            vertex_program: &program,
            fragment: FragmentStage::Color,
            attributes: a,
            topology: Topology::TriangleList,
            indices: None,
        }));
    }
    let mut fb = Framebuffer::new(descriptor).unwrap();
    let stats = renderer.render(&mut fb, &commands).unwrap();
    let buffers = (fb.read_rgba_f32_bottom_up(), fb.read_depth_raw_bottom_up(), fb.read_stencil_bottom_up());
    (buffers, stats)
}

/// The counters that must agree whichever kernel ran: all but shading work and times.
fn comparable(stats: &FrameStats) -> Vec<PassStats> {
    stats
        .passes
        .iter()
        .map(|p| PassStats {
            fragments_shaded: 0,
            texel_fetches: Vec::new(),
            texture_bytes_read: 0,
            ms: 0.0,
            stage_ms: Default::default(),
            ..p.clone()
        })
        .collect()
}

#[test]
fn specialized_kernels_give_the_general_paths_bits() {
    let general = Renderer::new(2).unwrap().with_specialized_kernels(false).with_simd_path(SimdPath::Scalar);
    let mut specialized: Vec<Renderer> = [1, 2, 3].map(|t| Renderer::new(t).unwrap()).into();
    for (threads, path) in [(2, SimdPath::Scalar), (1, SimdPath::Avx2), (3, SimdPath::Avx512)] {
        specialized.push(Renderer::new(threads).unwrap().with_simd_path(path));
        specialized.push(Renderer::new(threads).unwrap().with_simd_path(path).with_specialized_kernels(false));
    }
    let mut depth_only_draws_skipped_shading = 0;
    for seed in 0..40 {
        let frame = random_frame(seed);
        for descriptor in descriptors() {
            let (expected, expected_stats) = render(&frame, descriptor, &general);
            for renderer in &specialized {
                let (buffers, stats) = render(&frame, descriptor, renderer);
                let threads = (renderer.threads(), renderer.simd_path());
                assert!(buffers.0 == expected.0, "seed {seed} {descriptor:?} threads {threads:?}: colour differs");
                assert!(buffers.1 == expected.1, "seed {seed} {descriptor:?} threads {threads:?}: depth differs");
                assert!(buffers.2 == expected.2, "seed {seed} {descriptor:?} threads {threads:?}: stencil differs");
                assert_eq!(comparable(&stats), comparable(&expected_stats), "seed {seed} {descriptor:?}");
                let shaded: u64 = stats.passes.iter().map(|p| p.fragments_shaded).sum();
                let general_shaded: u64 = expected_stats.passes.iter().map(|p| p.fragments_shaded).sum();
                assert!(shaded <= general_shaded);
                if shaded < general_shaded {
                    depth_only_draws_skipped_shading += 1;
                }
            }
        }
    }
    // The depth/stencil-only kernel ran (and so was compared) in many frames.
    assert!(depth_only_draws_skipped_shading > 50, "{depth_only_draws_skipped_shading}");
    println!("SIMD paths supported here: {:?}", SimdPath::ALL.map(|p| (p, p.is_supported())));
}

/// `state` made a stencil-only (shadow-volume) state: no colour, stencil ALWAYS on both faces
/// with random operations, a depth test without writes.
fn stencil_only_state(rng: &mut ChaCha8Rng, mut state: RenderState) -> RenderState {
    state.color_mask = ColorMask::NONE;
    state.alpha_test.enabled = false;
    state.stencil.enabled = true;
    state.depth.test_enabled = true;
    state.depth.write_enabled = false;
    for face in [&mut state.stencil.front, &mut state.stencil.back] {
        face.compare = CompareFunction::Always;
        face.depth_fail_op = pick(rng, &StencilOperation::ALL);
        face.pass_op = pick(rng, &StencilOperation::ALL);
    }
    state
}

#[test]
fn stencil_only_draws_give_the_general_paths_bits() {
    let general = Renderer::new(2).unwrap().with_specialized_kernels(false).with_simd_path(SimdPath::Scalar);
    let specialized: Vec<Renderer> =
        SimdPath::ALL.iter().zip([1, 2, 3]).map(|(p, t)| Renderer::new(t).unwrap().with_simd_path(*p)).collect();
    for seed in 0..40 {
        let mut frame = random_frame(500 + seed);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // Draws write depth first (so the depth test has something to fail against), then the
        // stencil-only draws, as a shadow-volume frame does.
        for (i, state) in frame.states.iter_mut().enumerate() {
            if i % 2 == 1 || rng.gen_bool(0.3) {
                *state = stencil_only_state(&mut rng, *state);
            }
        }
        for descriptor in descriptors() {
            let (expected, expected_stats) = render(&frame, descriptor, &general);
            for renderer in &specialized {
                let (buffers, stats) = render(&frame, descriptor, renderer);
                let path = (renderer.threads(), renderer.simd_path());
                assert!(buffers == expected, "seed {seed} {descriptor:?} {path:?}: buffers differ");
                assert_eq!(comparable(&stats), comparable(&expected_stats), "seed {seed} {descriptor:?} {path:?}");
            }
        }
    }
}

#[test]
fn a_depth_only_pass_shades_nothing_and_counts_its_tests() {
    let program = ortho_pixels();
    let quad = VertexAttributes::from_positions(vec![
        [0.0, 0.0, 0.0, 1.0],
        [W as f32, 0.0, 0.0, 1.0],
        [0.0, H as f32, 0.0, 1.0],
        [W as f32, H as f32, 0.0, 1.0],
    ]);
    let mut state = RenderState::default();
    state.depth.test_enabled = true;
    state.color_mask = ColorMask::NONE;
    let draw = Command::Draw(Draw {
        state,
        vertex_program: &program,
        fragment: FragmentStage::Color,
        attributes: &quad,
        topology: Topology::TriangleStrip,
        indices: None,
    });
    for specialized in [true, false] {
        let renderer = Renderer::new(2).unwrap().with_specialized_kernels(specialized);
        let mut fb = Framebuffer::new(FramebufferDescriptor::rgba8_d24_s8(W, H)).unwrap();
        let stats = renderer.render(&mut fb, &[Command::Clear(ClearCommand::all([0.0; 4], 1.0, 0)), draw]).unwrap();
        let total = stats.total();
        let pixels = (W * H) as u64;
        assert_eq!(total.fragments_rasterized, pixels);
        assert_eq!(total.fragments_passed, pixels);
        assert_eq!(total.fragments_shaded, if specialized { 0 } else { pixels });
        // Depth 0.5 everywhere: 0x800000 after the clear to 1.0.
        let depth = fb.read_depth_raw_bottom_up().unwrap();
        assert!(depth.iter().all(|&d| d == 0x80_0000), "specialized {specialized}");
    }
}

#[test]
fn buffers_a_draw_does_not_touch_keep_their_clear_values() {
    // A draw without depth or stencil test leaves those buffers lazily filled; a depth-only draw
    // leaves the colour so; later draws that test them read the clear values.
    let program = ortho_pixels();
    let quad = VertexAttributes::from_positions(vec![
        [0.0, 0.0, 0.0, 1.0],
        [W as f32, 0.0, 0.0, 1.0],
        [0.0, H as f32, 0.0, 1.0],
        [W as f32, H as f32, 0.0, 1.0],
    ]);
    let draw = |state: RenderState| {
        Command::Draw(Draw {
            state,
            vertex_program: &program,
            fragment: FragmentStage::Color,
            attributes: &quad,
            topology: Topology::TriangleStrip,
            indices: None,
        })
    };
    let colour_only = RenderState::default();
    let mut depth_only = RenderState { color_mask: ColorMask::NONE, ..Default::default() };
    depth_only.depth.test_enabled = true;
    let mut stencil_tested = RenderState::default();
    stencil_tested.stencil.enabled = true;
    stencil_tested.stencil.front = StencilFaceState {
        compare: CompareFunction::Equal,
        reference: 3,
        pass_op: StencilOperation::IncrementClamp,
        ..Default::default()
    };
    stencil_tested.stencil.back = stencil_tested.stencil.front;
    let clear = Command::Clear(ClearCommand::all([0.0, 0.5, 1.0, 1.0], 0.75, 3));
    for specialized in [true, false] {
        let renderer = Renderer::new(2).unwrap().with_specialized_kernels(specialized);
        let mut fb = Framebuffer::new(FramebufferDescriptor::rgba8_d24_s8(W, H)).unwrap();
        renderer.render(&mut fb, &[clear, draw(colour_only)]).unwrap();
        let d24 = |z: f64| (z * 16_777_215.0).round() as u32;
        assert!(fb.read_depth_raw_bottom_up().unwrap().iter().all(|&d| d == d24(0.75)), "{specialized}");
        assert!(fb.read_stencil_bottom_up().unwrap().iter().all(|&s| s == 3), "{specialized}");
        let mut fb = Framebuffer::new(FramebufferDescriptor::rgba8_d24_s8(W, H)).unwrap();
        renderer.render(&mut fb, &[clear, draw(depth_only), draw(stencil_tested)]).unwrap();
        // The depth-only draw wrote 0.5 (window z of 0 → 0.5) where 0.75 was; the stencil draw
        // found 3 everywhere and incremented it.
        assert!(fb.read_depth_raw_bottom_up().unwrap().iter().all(|&d| d == 0x80_0000), "{specialized}");
        assert!(fb.read_stencil_bottom_up().unwrap().iter().all(|&s| s == 4), "{specialized}");
        let colour = fb.read_rgba_f32_bottom_up().unwrap();
        assert!(colour.iter().all(|&c| c == [1.0; 4]), "{specialized}: {:?}", colour[0]);
    }
}

/// A random texture of `format` (some levels, some filters) for the textured frames.
fn random_texture(rng: &mut ChaCha8Rng, format: TextureFormat) -> (Texture, SamplerState) {
    let (w, h) = (pick(rng, &[4u32, 16, 64]), pick(rng, &[4u32, 32]));
    let texels: Vec<[f32; 4]> = (0..w * h).map(|_| [rng.gen(), rng.gen(), rng.gen(), rng.gen()]).collect();
    let mut texture = Texture::from_rgba_2d(format, w, h, &texels).unwrap();
    let mipmapped = rng.gen_bool(0.4);
    if mipmapped {
        texture.generate_mipmaps(false);
    }
    let sampler = SamplerState {
        min_filter: if mipmapped {
            pick(rng, &[MinFilter::LinearMipmapLinear, MinFilter::NearestMipmapNearest])
        } else {
            pick(rng, &[MinFilter::Linear, MinFilter::Nearest])
        },
        mag_filter: pick(rng, &[MagFilter::Linear, MagFilter::Nearest]),
        wrap_s: pick(rng, &[WrapMode::Repeat, WrapMode::ClampToEdge]),
        wrap_t: pick(rng, &[WrapMode::Repeat, WrapMode::ClampToEdge]),
        filter_precision: pick(rng, &[FilterPrecision::Unorm8, FilterPrecision::Float]),
        ..Default::default()
    };
    (texture, sampler)
}

/// Random texture stages, biased to the single-unit REPLACE and MODULATE stages that have a kernel
/// of their own, with the states that must leave it (colour sum, fog, two units, other modes).
fn random_stages<'a>(rng: &mut ChaCha8Rng, textures: &'a [(Texture, SamplerState)]) -> TextureStages<'a> {
    let units = if rng.gen_bool(0.75) { 1 } else { 2 };
    let modes = [TexEnvMode::Replace, TexEnvMode::Modulate, TexEnvMode::Decal, TexEnvMode::Add];
    let unit = |rng: &mut ChaCha8Rng, i: usize| {
        let (texture, sampler) = &textures[(i + rng.gen_range(0..textures.len())) % textures.len()];
        let mode = if rng.gen_bool(0.8) { modes[rng.gen_range(0..2)] } else { pick(rng, &modes) };
        Some(TextureUnit {
            texture,
            sampler: *sampler,
            env: TexEnv { mode, color: [0.3, 0.6, 0.9, 0.5], lod_bias: pick(rng, &[0.0, 0.7]) },
            shader: TextureShader::Standard,
        })
    };
    TextureStages {
        units: (0..units).map(|i| unit(rng, i)).collect(),
        precision: if rng.gen_bool(0.1) { EnvPrecision::Unorm8 } else { EnvPrecision::Float },
        register_combiners: None,
        color_sum: rng.gen_bool(0.2),
        fog: rng.gen_bool(0.2).then_some(FogState {
            mode: FogMode::Linear { start: 1.0, end: 6.0 },
            color: [0.9, 0.1, 0.4, 1.0],
            coordinate: FogCoordinate::FragmentDepth,
        }),
    }
}

#[test]
fn textured_draws_give_the_general_paths_bits() {
    // Perspective, so 1/w and q vary across each triangle; some vertices have q = 0 or 1.
    let program = FixedFunction {
        clip_from_eye: glam::Mat4::perspective_rh_gl(1.0, W as f32 / H as f32, 0.5, 20.0),
        texture_units: vec![TexCoordUnit::default(); 2],
        ..Default::default()
    };
    let formats = [
        TextureFormat::Rgba8,
        TextureFormat::Rgb8,
        TextureFormat::Luminance8,
        TextureFormat::LuminanceAlpha8,
        TextureFormat::Alpha8,
        TextureFormat::Intensity8,
        TextureFormat::Rgba32F,
    ];
    let general = Renderer::new(2).unwrap().with_specialized_kernels(false).with_simd_path(SimdPath::Scalar);
    let specialized: Vec<Renderer> =
        SimdPath::ALL.iter().zip([1, 2, 3]).map(|(p, t)| Renderer::new(t).unwrap().with_simd_path(*p)).collect();
    for seed in 0..60 {
        let mut rng = ChaCha8Rng::seed_from_u64(1000 + seed);
        let textures: Vec<_> = (0..3)
            .map(|_| {
                let format = pick(&mut rng, &formats);
                random_texture(&mut rng, format)
            })
            .collect();
        let mut draws = Vec::new();
        for _ in 0..rng.gen_range(1..4) {
            let mut positions = Vec::new();
            for _ in 0..rng.gen_range(1..12) {
                let centre = [rng.gen_range(-3.0..3.0), rng.gen_range(-2.0..2.0), -rng.gen_range(2.0..8.0)];
                for _ in 0..3 {
                    let d = pick(&mut rng, &[0.3f32, 1.5, 6.0]);
                    positions.push([
                        centre[0] + rng.gen_range(-d..d),
                        centre[1] + rng.gen_range(-d..d),
                        centre[2] + rng.gen_range(-1.0..1.0),
                        1.0,
                    ]);
                }
            }
            let n = positions.len();
            let mut attributes = VertexAttributes::from_positions(positions);
            attributes.colors =
                Attribute::PerVertex((0..n).map(|_| [rng.gen(), rng.gen(), rng.gen(), rng.gen()]).collect());
            attributes.secondary_colors =
                Attribute::PerVertex((0..n).map(|_| [rng.gen(), rng.gen(), rng.gen(), 1.0]).collect());
            let q_one = rng.gen_bool(0.5);
            let coords = |rng: &mut ChaCha8Rng| {
                let q = if q_one { 1.0 } else { pick(rng, &[1.0, 0.5, 2.0, 0.0, -1.0]) };
                [rng.gen_range(-2.0..2.0), rng.gen_range(-2.0..2.0), rng.gen(), q]
            };
            attributes.texcoords =
                (0..2).map(|_| Attribute::PerVertex((0..n).map(|_| coords(&mut rng)).collect())).collect();
            let mut state = random_state(&mut rng);
            state.cull = CullMode::None;
            // Colour written, so that both paths shade (and fetch texels for) the same fragments.
            if state.color_mask == ColorMask::NONE {
                state.color_mask = ColorMask::ALL;
            }
            draws.push((attributes, state, random_stages(&mut rng, &textures)));
        }
        for descriptor in [descriptors()[0], descriptors()[2]] {
            let run = |renderer: &Renderer| {
                let mut commands = vec![Command::Clear(ClearCommand::all([0.2, 0.3, 0.4, 0.5], 0.9, 1))];
                for (attributes, state, stages) in &draws {
                    commands.push(Command::Draw(Draw {
                        state: *state,
                        vertex_program: &program,
                        fragment: FragmentStage::Textured(stages),
                        attributes,
                        topology: Topology::TriangleList,
                        indices: None,
                    }));
                }
                let mut fb = Framebuffer::new(descriptor).unwrap();
                let stats = renderer.render(&mut fb, &commands).unwrap();
                let buffers =
                    (fb.read_rgba_f32_bottom_up(), fb.read_depth_raw_bottom_up(), fb.read_stencil_bottom_up());
                (buffers, stats)
            };
            let (expected, expected_stats) = run(&general);
            for renderer in &specialized {
                let (buffers, stats) = run(renderer);
                let path = renderer.simd_path();
                // Bit patterns, so that NaN colours compare too.
                let bits = |c: &Option<Vec<[f32; 4]>>| {
                    c.as_ref().map(|v| v.iter().map(|p| p.map(f32::to_bits)).collect::<Vec<_>>())
                };
                assert!(bits(&buffers.0) == bits(&expected.0), "seed {seed} {descriptor:?} {path:?}: colour differs");
                assert!(buffers.1 == expected.1, "seed {seed} {descriptor:?} {path:?}: depth differs");
                assert!(buffers.2 == expected.2, "seed {seed} {descriptor:?} {path:?}: stencil differs");
                assert_eq!(comparable(&stats), comparable(&expected_stats), "seed {seed} {descriptor:?} {path:?}");
                // A textured draw is shaded by either path, and reads the same texels.
                for (a, b) in stats.passes.iter().zip(&expected_stats.passes) {
                    assert_eq!(a.texel_fetches, b.texel_fetches, "seed {seed} {descriptor:?} {path:?}");
                }
            }
        }
    }
}
