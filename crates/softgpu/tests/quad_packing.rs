//! Quad packing (the back end runs the fragment stage once for the live quads of several partly
//! covered stamps) gives the bits and counters of stamps shaded one by one: random perspective
//! frames of overlapping, both-facing triangles with blending and depth/stencil tests, through a
//! fragment program that reads quad differences, window depth and facing, and through
//! multitextured fixed-function stages with per-quad LOD.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use softgpu::*;

const W: u32 = 150;
const H: u32 = 110;

fn pick<T: Copy>(rng: &mut ChaCha8Rng, values: &[T]) -> T {
    values[rng.gen_range(0..values.len())]
}

/// Pixel coordinates to clip space; texture units 0 and 1 pass their coordinates through.
fn ortho_pixels() -> FixedFunction {
    FixedFunction {
        clip_from_eye: glam::Mat4::orthographic_rh_gl(0.0, W as f32, 0.0, H as f32, -1.0, 1.0),
        texture_units: vec![TexCoordUnit::default(), TexCoordUnit::default()],
        ..Default::default()
    }
}

/// Draws of random triangles, small (a stamp or two) to large, each vertex with its own w
/// (perspective-correct varyings), colour and texture coordinates; random depth, stencil and
/// blend state, culling off so that both facings are drawn.
fn random_frame(seed: u64) -> Vec<(VertexAttributes, RenderState)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..4)
        .map(|_| {
            let mut positions = Vec::new();
            let mut colors = Vec::new();
            let mut texcoords = Vec::new();
            for _ in 0..rng.gen_range(4..24) {
                let (cx, cy) = (rng.gen_range(-10.0..W as f32 + 10.0), rng.gen_range(-10.0..H as f32 + 10.0));
                let size = pick(&mut rng, &[3.0f32, 8.0, 20.0, 60.0]);
                for _ in 0..3 {
                    let w = rng.gen_range(0.5f32..2.0);
                    let (x, y) = (cx + rng.gen_range(-size..size), cy + rng.gen_range(-size..size));
                    positions.push([x * w, y * w, rng.gen_range(-0.9f32..0.9) * w, w]);
                    colors.push([rng.gen(), rng.gen(), rng.gen(), rng.gen()]);
                    let scale = pick(&mut rng, &[0.01f32, 0.05, 0.3]);
                    texcoords.push([x * scale, y * scale, rng.gen(), 1.0]);
                }
            }
            let mut attributes = VertexAttributes::from_positions(positions);
            attributes.colors = Attribute::PerVertex(colors);
            attributes.texcoords = vec![Attribute::PerVertex(texcoords.clone()), Attribute::PerVertex(texcoords)];
            let mut state = RenderState::default();
            state.depth.test_enabled = rng.gen_bool(0.7);
            state.depth.compare =
                pick(&mut rng, &[CompareFunction::Less, CompareFunction::Always, CompareFunction::Greater]);
            state.depth.write_enabled = rng.gen_bool(0.7);
            if rng.gen_bool(0.3) {
                state.stencil.enabled = true;
                state.stencil.front.pass_op = StencilOperation::IncrementWrap;
                state.stencil.back.pass_op = StencilOperation::DecrementWrap;
            }
            if rng.gen_bool(0.5) {
                state.blend.enabled = true;
                state.blend.color = BlendComponent {
                    equation: BlendEquation::Add,
                    src_factor: BlendFactor::SrcAlpha,
                    dst_factor: BlendFactor::OneMinusSrcAlpha,
                };
            }
            (attributes, state)
        })
        .collect()
}

/// A program whose colour depends on everything of its lanes a misplaced quad would change:
/// the texture at implicit (per-quad) LOD, a quad difference, window depth and facing.
struct Probe {
    texture: StampSampler,
    packs_quads: bool,
    calls: AtomicU64,
}

impl FragmentProgram for Probe {
    fn varyings_read(&self) -> usize {
        TEXCOORD_VARYINGS + 4
    }

    fn packs_quads(&self) -> bool {
        self.packs_quads
    }

    fn shade(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        self.calls.fetch_add(1, Ordering::Relaxed);
        let v = stamp.varyings;
        let coords = [v[TEXCOORD_VARYINGS], v[TEXCOORD_VARYINGS + 1], [0.0; STAMP_LANES]];
        let mut fetches = 0;
        let texel = self.texture.sample(&coords, stamp.coverage, &mut fetches);
        let slope = FragmentStamp::ddx(&v[TEXCOORD_VARYINGS]);
        let facing = if stamp.front_facing { 1.0 } else { 0.25 };
        for lane in 0..STAMP_LANES {
            out.color[0][lane] = texel[0][lane] * v[0][lane];
            out.color[1][lane] = (slope[lane] * 20.0).fract().abs();
            out.color[2][lane] = stamp.depth[lane];
            out.color[3][lane] = facing * v[3][lane];
        }
        out.texel_fetches += fetches;
    }
}

fn mipmapped_texture(seed: u64) -> Texture {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let texels: Vec<[f32; 4]> = (0..64 * 64).map(|_| [rng.gen(), rng.gen(), rng.gen(), rng.gen()]).collect();
    let mut texture = Texture::from_rgba_2d(TextureFormat::Rgba8, 64, 64, &texels).unwrap();
    texture.generate_mipmaps(false);
    texture
}

fn trilinear() -> SamplerState {
    SamplerState { min_filter: MinFilter::LinearMipmapLinear, mag_filter: MagFilter::Linear, ..Default::default() }
}

type Buffers = (Option<Vec<[f32; 4]>>, Option<Vec<u32>>, Option<Vec<u32>>);

fn render(
    frame: &[(VertexAttributes, RenderState)],
    fragment: FragmentStage<'_>,
    descriptor: FramebufferDescriptor,
    renderer: &Renderer,
) -> (Buffers, FrameStats) {
    let program = ortho_pixels();
    let mut commands = vec![Command::Clear(ClearCommand::all([0.2, 0.3, 0.4, 0.5], 0.7, 1))];
    for (attributes, state) in frame {
        commands.push(Command::Draw(Draw {
            state: *state,
            vertex_program: &program,
            fragment,
            attributes,
            topology: Topology::TriangleList,
            indices: None,
        }));
    }
    let mut fb = Framebuffer::new(descriptor).unwrap();
    let stats = renderer.render(&mut fb, &commands).unwrap();
    let buffers = (fb.read_rgba_f32_bottom_up(), fb.read_depth_raw_bottom_up(), fb.read_stencil_bottom_up());
    (buffers, stats)
}

/// Every counter but the times.
fn counters(stats: &FrameStats) -> Vec<PassStats> {
    stats.passes.iter().map(|p| PassStats { ms: 0.0, stage_ms: Default::default(), ..p.clone() }).collect()
}

fn descriptors() -> [FramebufferDescriptor; 2] {
    let base = FramebufferDescriptor::rgba8_d24_s8(W, H);
    [base, FramebufferDescriptor { color: Some(ColorFormat::Rgba32F), depth: Some(DepthFormat::D32F), ..base }]
}

/// The specialized renderers (packing on) of every supported SIMD path with 1, 2 and 3 workers,
/// and the general scalar one (packing off).
fn renderers() -> (Vec<Renderer>, Renderer) {
    let specialized = SimdPath::ALL
        .iter()
        .zip([1, 2, 3])
        .filter(|(p, _)| p.is_supported())
        .map(|(p, t)| Renderer::new(t).unwrap().with_simd_path(*p))
        .collect();
    (specialized, Renderer::new(2).unwrap().with_specialized_kernels(false).with_simd_path(SimdPath::Scalar))
}

#[test]
fn packed_quads_give_a_programs_bits_and_counters() {
    let texture = Arc::new(mipmapped_texture(7));
    let probe = |packs_quads| Probe {
        texture: StampSampler::new(texture.clone(), trilinear()),
        packs_quads,
        calls: AtomicU64::new(0),
    };
    let (packable, one_by_one) = (probe(true), probe(false));
    let (renderers, general) = renderers();
    for seed in 0..25 {
        let frame = random_frame(seed);
        for descriptor in descriptors() {
            let (expected, expected_stats) = render(&frame, FragmentStage::Program(&one_by_one), descriptor, &general);
            for renderer in &renderers {
                for program in [&packable, &one_by_one] {
                    let (buffers, stats) = render(&frame, FragmentStage::Program(program), descriptor, renderer);
                    let path = (renderer.threads(), renderer.simd_path(), program.packs_quads);
                    assert!(buffers == expected, "seed {seed} {descriptor:?} {path:?}: buffers differ");
                    assert_eq!(counters(&stats), counters(&expected_stats), "seed {seed} {descriptor:?} {path:?}");
                }
            }
        }
    }
    // The packable program ran for fewer stamps: its quads were packed.
    let (packed, unpacked) = (packable.calls.load(Ordering::Relaxed), one_by_one.calls.load(Ordering::Relaxed));
    println!("program runs: packed {packed}, one by one {unpacked}");
    assert!(packed * 10 < unpacked * 9, "packed {packed}, one by one {unpacked}");
}

#[test]
fn packed_quads_give_the_texture_stages_bits_and_counters() {
    let (base, detail) = (mipmapped_texture(1), mipmapped_texture(2));
    let unit = |texture, env| Some(TextureUnit { texture, sampler: trilinear(), env, shader: TextureShader::Standard });
    let modulate = TexEnv { mode: TexEnvMode::Modulate, ..Default::default() };
    let dot3 = TexEnv {
        mode: TexEnvMode::Combine(CombineState { rgb: CombineFunction::Dot3Rgb, ..Default::default() }),
        ..Default::default()
    };
    // ADD takes the general path (the single-unit kernels, REPLACE and MODULATE, do not pack).
    let add = TexEnv { mode: TexEnvMode::Add, ..Default::default() };
    let one_unit = TextureStages { units: vec![unit(&base, add)], ..Default::default() };
    let two_units = TextureStages { units: vec![unit(&base, modulate), unit(&detail, dot3)], ..Default::default() };
    let (specialized, general) = renderers();
    for seed in 0..25 {
        let frame = random_frame(100 + seed);
        for stages in [&one_unit, &two_units] {
            for descriptor in descriptors() {
                let fragment = FragmentStage::Textured(stages);
                let (expected, expected_stats) = render(&frame, fragment, descriptor, &general);
                for renderer in &specialized {
                    let (buffers, stats) = render(&frame, fragment, descriptor, renderer);
                    let path = (renderer.threads(), renderer.simd_path(), stages.units.len());
                    assert!(buffers == expected, "seed {seed} {descriptor:?} {path:?}: buffers differ");
                    assert_eq!(counters(&stats), counters(&expected_stats), "seed {seed} {descriptor:?} {path:?}");
                }
            }
        }
    }
}

/// A program whose colour is a texel: as packed RGBA8 words (`StampSampler::sample_words`, which
/// the back end writes as they are) or as channels.
struct Texel {
    texture: StampSampler,
    words: bool,
    packs_quads: bool,
    word_runs: AtomicU64,
}

impl FragmentProgram for Texel {
    fn varyings_read(&self) -> usize {
        TEXCOORD_VARYINGS + 4
    }

    fn packs_quads(&self) -> bool {
        self.packs_quads
    }

    fn shade(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        let v = stamp.varyings;
        let coords = [v[TEXCOORD_VARYINGS], v[TEXCOORD_VARYINGS + 1], [0.0; STAMP_LANES]];
        let mut fetches = 0;
        let words = if self.words { self.texture.sample_words(&coords, stamp.coverage, &mut fetches) } else { None };
        match words {
            Some(words) => {
                out.color_words = Some(words);
                self.word_runs.fetch_add(1, Ordering::Relaxed);
            }
            None => out.color = self.texture.sample(&coords, stamp.coverage, &mut fetches),
        }
        out.texel_fetches += fetches;
    }
}

#[test]
fn colour_words_give_the_bits_of_colours() {
    let texture = Arc::new(mipmapped_texture(11));
    let texel = |words, packs_quads| Texel {
        texture: StampSampler::new(texture.clone(), trilinear()),
        words,
        packs_quads,
        word_runs: AtomicU64::new(0),
    };
    let channels = texel(false, false);
    let programs = [texel(true, true), texel(true, false), texel(false, true)];
    let (renderers, general) = renderers();
    for seed in 0..15 {
        let mut frame = random_frame(200 + seed);
        // Half the frames alpha-test the texel (late tests, which read the words' alpha).
        if seed % 2 == 1 {
            for (_, state) in &mut frame {
                state.alpha_test.enabled = true;
                state.alpha_test.compare = CompareFunction::Greater;
                state.alpha_test.reference = 0.5;
            }
        }
        for descriptor in descriptors() {
            let (expected, expected_stats) = render(&frame, FragmentStage::Program(&channels), descriptor, &general);
            for renderer in renderers.iter().chain([&general]) {
                for program in &programs {
                    let (buffers, stats) = render(&frame, FragmentStage::Program(program), descriptor, renderer);
                    let path = (renderer.threads(), renderer.simd_path(), program.words, program.packs_quads);
                    assert!(buffers == expected, "seed {seed} {descriptor:?} {path:?}: buffers differ");
                    assert_eq!(counters(&stats), counters(&expected_stats), "seed {seed} {descriptor:?} {path:?}");
                }
            }
        }
    }
    for program in &programs[..2] {
        assert!(program.word_runs.load(Ordering::Relaxed) > 1000, "the words path ran");
    }
}
