//! The cost statistics: texture bytes are texel fetches times the format's bytes per texel, unit
//! by unit; stage timing is off by default and changes neither pixels nor counters when on.

use softgpu::*;

const N: u32 = 32;

fn ortho() -> FixedFunction {
    FixedFunction {
        clip_from_eye: glam::Mat4::orthographic_rh_gl(0.0, N as f32, 0.0, N as f32, -1.0, 1.0),
        texture_units: vec![TexCoordUnit::default(), TexCoordUnit::default()],
        ..Default::default()
    }
}

/// A full-target quad with unit 0 and 1 coordinates (x/N, y/N).
fn quad() -> VertexAttributes {
    let n = N as f32;
    let corners = [[0.0, 0.0], [n, 0.0], [n, n], [0.0, n]];
    let mut a = VertexAttributes::from_positions(corners.iter().map(|c| [c[0], c[1], 0.0, 1.0]).collect());
    let tc: Vec<[f32; 4]> = corners.iter().map(|c| [c[0] / n, c[1] / n, 0.0, 1.0]).collect();
    a.texcoords = vec![Attribute::PerVertex(tc.clone()), Attribute::PerVertex(tc)];
    a
}

fn texture(format: TextureFormat) -> Texture {
    Texture::from_rgba_2d(format, 8, 8, &vec![[0.5, 0.25, 0.75, 1.0]; 64]).unwrap()
}

fn render(renderer: &Renderer, stages: &TextureStages<'_>) -> (Vec<[f32; 4]>, FrameStats) {
    let mut fb = Framebuffer::new(FramebufferDescriptor {
        width: N,
        height: N,
        color: Some(ColorFormat::Rgba32F),
        depth: None,
        stencil_bits: 0,
    })
    .unwrap();
    let program = ortho();
    let attributes = quad();
    let stats = renderer
        .render(
            &mut fb,
            &[
                Command::Pass("textured"),
                Command::Clear(ClearCommand { color: Some([0.0; 4]), ..Default::default() }),
                Command::Draw(Draw {
                    state: RenderState::default(),
                    vertex_program: &program,
                    fragment: FragmentStage::Textured(stages),
                    attributes: &attributes,
                    topology: Topology::TriangleFan,
                    indices: None,
                }),
            ],
        )
        .unwrap();
    (fb.read_rgba_f32_bottom_up().unwrap(), stats)
}

fn unit(texture: &Texture, min: MinFilter, mag: MagFilter) -> Option<TextureUnit<'_>> {
    Some(TextureUnit {
        texture,
        sampler: SamplerState { min_filter: min, mag_filter: mag, ..Default::default() },
        env: TexEnv::default(),
        shader: TextureShader::Standard,
    })
}

#[test]
fn texture_bytes_are_fetches_times_each_units_format_size() {
    let luminance = texture(TextureFormat::Luminance8);
    let float = texture(TextureFormat::Rgba32F);
    // Magnified 4x: NEAREST reads 1 texel per fragment on unit 0, LINEAR 4 on unit 1.
    let stages = TextureStages {
        units: vec![
            unit(&luminance, MinFilter::Nearest, MagFilter::Nearest),
            unit(&float, MinFilter::Linear, MagFilter::Linear),
        ],
        ..Default::default()
    };
    let (_, stats) = render(&Renderer::new(2).unwrap(), &stages);
    let pass = stats.passes.iter().find(|p| p.name == "textured").unwrap();
    let pixels = (N * N) as u64;
    assert_eq!(pass.texel_fetches, vec![pixels, 4 * pixels]);
    let (luminance_bytes, rgba32f_bytes) = (1, 16);
    assert_eq!(pass.texture_bytes_read, pixels * luminance_bytes + 4 * pixels * rgba32f_bytes);
    // The colour buffer is RGBA32F: 16 bytes written per fragment and per cleared pixel.
    assert_eq!(pass.bytes_written, 2 * pixels * 16);
}

#[test]
fn stage_timing_is_off_by_default_and_changes_no_pixels_or_counters() {
    let texture = texture(TextureFormat::Rgba8);
    let stages =
        TextureStages { units: vec![unit(&texture, MinFilter::Linear, MagFilter::Linear)], ..Default::default() };
    let plain = Renderer::new(2).unwrap();
    let mut measuring = Renderer::new(2).unwrap();
    measuring.set_measure_stages(true);
    let (pixels_a, a) = render(&plain, &stages);
    let (pixels_b, b) = render(&measuring, &stages);
    assert_eq!(pixels_a, pixels_b);
    assert!(!a.stages_measured && b.stages_measured);
    let (ta, tb) = (a.total(), b.total());
    assert_eq!((ta.stage_ms.clear, ta.stage_ms.raster, ta.stage_ms.fragment), (0.0, 0.0, 0.0));
    assert!(tb.stage_ms.fragment > 0.0 && tb.stage_ms.raster > 0.0 && tb.stage_ms.clear > 0.0, "{:?}", tb.stage_ms);
    assert!(ta.stage_ms.front_end > 0.0, "the front end is always timed");
    let counters = |p: &PassStats| PassStats { ms: 0.0, stage_ms: StageTimes::default(), ..p.clone() };
    assert_eq!(counters(&ta), counters(&tb));
}
