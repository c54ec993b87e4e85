//! Smoke tests of the GL reference: clears, a full-screen quad, and llvmpipe's fill rule.

use ref_gl::{with_reference, RefGlError};
use softgpu::{ClearCommand, ColorFormat, DepthFormat, FramebufferDescriptor, RenderState, Topology};
use softgpu_cases::{Case, CaseCommand, CaseDraw, CaseOutput, CaseVertex, Tolerance};

const IDENTITY: [f32; 16] = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
const RED: [f32; 4] = [1.0, 0.0, 0.0, 1.0];

fn case(framebuffer: FramebufferDescriptor, commands: Vec<CaseCommand>) -> Case {
    Case {
        name: "smoke/test".into(),
        mechanism: "smoke".into(),
        framebuffer,
        tolerance: Tolerance::Exact,
        textures: Vec::new(),
        commands,
    }
}

fn run(case: &Case) -> CaseOutput {
    with_reference(|gl| gl.run(case)).expect("OSMesa opens").expect("case runs")
}

/// Triangles (window coordinates of a `size × size` target, three points each) drawn with
/// identity matrices and the full viewport.
fn triangles(size: f32, points: &[[f32; 2]], color: [f32; 4]) -> CaseDraw {
    let ndc = |w: f32| w / size * 2.0 - 1.0;
    CaseDraw {
        state: RenderState::default(),
        modelview: IDENTITY,
        projection: IDENTITY,
        lighting: Default::default(),
        clip_planes: Vec::new(),
        topology: Topology::TriangleList,
        vertices: points
            .iter()
            .map(|&[x, y]| CaseVertex { position: [ndc(x), ndc(y), 0.0, 1.0], color, ..Default::default() })
            .collect(),
        indices: None,
        texture_units: Vec::new(),
        ..Default::default()
    }
}

/// The rectangle `[x0, x1] × [y0, y1]` as two counter-clockwise triangles.
fn rectangle(size: f32, [x0, y0, x1, y1]: [f32; 4], color: [f32; 4]) -> CaseDraw {
    let points = [[x0, y0], [x1, y0], [x1, y1], [x0, y0], [x1, y1], [x0, y1]];
    triangles(size, &points, color)
}

/// Which pixels (`[row][column]`, row 0 at the bottom) of an 8×8 RGBA8 target `draw` covers.
fn coverage(draw: CaseDraw) -> Vec<Vec<bool>> {
    let output = run(&case(
        FramebufferDescriptor::rgba8_d24_s8(8, 8),
        vec![CaseCommand::Clear(ClearCommand::all([0.0; 4], 1.0, 0)), CaseCommand::Draw(draw)],
    ));
    let color = output.color_rgba8.expect("colour buffer");
    let covered: Vec<Vec<bool>> = (0..8).map(|y| (0..8).map(|x| color[(y * 8 + x) * 4] == 255).collect()).collect();
    let count = covered.iter().flatten().filter(|&&c| c).count() as u64;
    assert_eq!(output.samples_passed, vec![count], "the query counts the covered pixels");
    covered
}

fn rectangle_coverage(rect: [f32; 4]) -> Vec<Vec<bool>> {
    coverage(rectangle(8.0, rect, RED))
}

#[test]
fn opens_and_names_the_renderer() {
    let renderer = with_reference(|gl| gl.renderer_string()).expect("OSMesa opens");
    assert!(renderer.contains("llvmpipe"), "{renderer}");
}

#[test]
fn clear_reads_back_exactly() {
    let output = run(&case(
        FramebufferDescriptor::rgba8_d24_s8(8, 8),
        vec![CaseCommand::Clear(ClearCommand::all([0.2, 0.4, 0.6, 1.0], 0.5, 7))],
    ));
    assert_eq!((output.width, output.height), (8, 8));
    let color = output.color_rgba8.expect("colour");
    assert_eq!(color.len(), 8 * 8 * 4);
    assert!(color.chunks(4).all(|p| p == [51, 102, 153, 255]), "{:?}", &color[..4]);
    // Mesa rounds clear depth 0.5 to D24 0x800000 (0.5 · (2^24 − 1) = 8388607.5, rounded up).
    let depth = output.depth.expect("depth");
    assert!(depth.iter().all(|&d| d == 0x80_0000), "{:#x}", depth[0]);
    assert_eq!(output.stencil.expect("stencil"), vec![7; 64]);
    assert_eq!(output.samples_passed, vec![0], "an implicit pass for the clear");
    assert!(output.color_f32.is_none());
}

#[test]
fn depth_one_reads_as_all_ones_and_float_formats_round_trip() {
    let output = run(&case(
        FramebufferDescriptor {
            width: 4,
            height: 2,
            color: Some(ColorFormat::Rgba32F),
            depth: Some(DepthFormat::D32F),
            stencil_bits: 8,
        },
        vec![CaseCommand::Clear(ClearCommand::all([0.1, 2.5, -1.0, 0.75], 0.3, 0x1ff))],
    ));
    assert_eq!(output.color_f32.expect("float colour"), vec![[0.1, 2.5, -1.0, 0.75]; 8]);
    assert_eq!(output.depth.expect("depth"), vec![0.3f32.to_bits(); 8]);
    assert_eq!(output.stencil.expect("stencil"), vec![0xff; 8], "masked to 8 bits");
    assert!(output.samples_passed == vec![0] && output.color_rgba8.is_none());

    let mut d24 = FramebufferDescriptor::rgba8_d24_s8(2, 2);
    d24.stencil_bits = 0;
    let output = run(&case(d24, vec![CaseCommand::Clear(ClearCommand::all([0.0; 4], 1.0, 0))]));
    assert_eq!(output.depth.expect("depth"), vec![0xff_ffff; 4]);
    assert!(output.stencil.is_none());
}

#[test]
fn unsupported_stencil_bits_are_reported() {
    let mut desc = FramebufferDescriptor::rgba8_d24_s8(2, 2);
    desc.stencil_bits = 4;
    let result = with_reference(|gl| gl.run(&case(desc, Vec::new()))).expect("OSMesa opens");
    assert!(matches!(result, Err(RefGlError::Unsupported(_))), "{result:?}");
}

#[test]
fn full_screen_quad_passes_every_sample() {
    let output = run(&case(
        FramebufferDescriptor::rgba8_d24_s8(16, 16),
        vec![
            CaseCommand::Pass { name: "clear".into() },
            CaseCommand::Clear(ClearCommand::all([0.0, 0.0, 0.0, 0.0], 1.0, 0)),
            CaseCommand::Pass { name: "quad".into() },
            CaseCommand::Draw(rectangle(16.0, [0.0, 0.0, 16.0, 16.0], [0.0, 1.0, 0.0, 1.0])),
        ],
    ));
    assert_eq!(output.samples_passed, vec![0, 256]);
    let color = output.color_rgba8.expect("colour");
    assert!(color.chunks(4).all(|p| p == [0, 255, 0, 255]));
}

#[test]
fn timing_returns_one_time_per_frame() {
    let quad = case(
        FramebufferDescriptor::rgba8_d24_s8(16, 16),
        vec![
            CaseCommand::Clear(ClearCommand::all([0.0; 4], 1.0, 0)),
            CaseCommand::Draw(rectangle(16.0, [0.0, 0.0, 16.0, 16.0], RED)),
        ],
    );
    let times = with_reference(|gl| gl.time_case(&quad, 2, 3)).expect("opens").expect("times");
    assert_eq!(times.len(), 3);
    assert!(times.iter().all(|t| t.is_finite() && *t >= 0.0));
    // Buffers and queries were released cleanly: a normal run still works afterwards.
    assert_eq!(run(&quad).samples_passed, vec![256]);
}

// llvmpipe's fill rule for pixel centres exactly on an edge, in GL's window coordinates (y up,
// row 0 at the bottom), rendering into an FBO: a "bottom-left" rule. Centres on a left edge
// (interior to the right) or on a horizontal bottom edge (interior above) are covered; centres on
// a right edge or a horizontal top edge are not. It is D3D's top-left rule seen with y flipped.
#[test]
fn fill_rule_is_bottom_left_in_window_coordinates() {
    let row = |covered: &[Vec<bool>], y: usize| covered[y].clone();
    let column = |covered: &[Vec<bool>], x: usize| covered.iter().map(|r| r[x]).collect::<Vec<_>>();
    let all = vec![true; 8];
    let none = vec![false; 8];

    // Top edge at y = 4.5 through the centres of row 4: excluded.
    let top = rectangle_coverage([0.0, 0.0, 8.0, 4.5]);
    assert_eq!((row(&top, 3), row(&top, 4)), (all.clone(), none.clone()), "{top:?}");
    // Bottom edge at y = 1.5 through the centres of row 1: included.
    let bottom = rectangle_coverage([0.0, 1.5, 8.0, 8.0]);
    assert_eq!((row(&bottom, 0), row(&bottom, 1)), (none.clone(), all.clone()), "{bottom:?}");
    // Left edge at x = 2.5 through the centres of column 2: included.
    let left = rectangle_coverage([2.5, 0.0, 8.0, 8.0]);
    assert_eq!((column(&left, 1), column(&left, 2)), (none.clone(), all.clone()), "{left:?}");
    // Right edge at x = 5.5 through the centres of column 5: excluded.
    let right = rectangle_coverage([0.0, 0.0, 5.5, 8.0]);
    assert_eq!((column(&right, 4), column(&right, 5)), (all.clone(), none.clone()), "{right:?}");

    // The winding does not matter: the same rectangles drawn clockwise.
    let clockwise = |[x0, y0, x1, y1]: [f32; 4]| {
        let points = [[x0, y0], [x1, y1], [x1, y0], [x0, y0], [x0, y1], [x1, y1]];
        coverage(triangles(8.0, &points, RED))
    };
    assert_eq!(clockwise([0.0, 0.0, 8.0, 4.5]), top);
    assert_eq!(clockwise([0.0, 1.5, 8.0, 8.0]), bottom);
    assert_eq!(clockwise([2.5, 0.0, 8.0, 8.0]), left);
    assert_eq!(clockwise([0.0, 0.0, 5.5, 8.0]), right);

    // A sloped edge through the centres (i + 0.5, i + 0.5): covered when the interior lies to
    // its right (a left edge), not when the interior lies to its left (a right edge).
    let diagonal = |covered: &[Vec<bool>]| (0..8).map(|i| covered[i][i]).collect::<Vec<_>>();
    let below_right = coverage(triangles(8.0, &[[0.0, 0.0], [8.0, 0.0], [8.0, 8.0]], RED));
    assert_eq!(diagonal(&below_right), all, "{below_right:?}");
    let above_left = coverage(triangles(8.0, &[[0.0, 0.0], [8.0, 8.0], [0.0, 8.0]], RED));
    assert_eq!(diagonal(&above_left), none, "{above_left:?}");
}

#[test]
fn every_framebuffer_layout_and_state_runs() {
    use softgpu::{
        BlendComponent, BlendState, ColorMaterial, CullMode, Light, LightingState, PolygonOffsetState, Rect,
        ShadeModel, StencilFaceState, StencilOperation, StencilState, Viewport,
    };
    // A full-screen quad as an indexed strip of the corners (0,0) (8,0) (8,8) (0,8): front-facing.
    let corners = [[0.0, 0.0], [8.0, 0.0], [8.0, 8.0], [0.0, 8.0]];
    let mut draw = triangles(8.0, &corners, [0.5, 0.5, 0.5, 0.5]);
    draw.topology = Topology::TriangleStrip;
    draw.indices = Some(vec![0, 1, 3, 2]);
    draw.state.viewport = Some(Viewport { depth_near: 0.2, depth_far: 0.8, ..Viewport::full(8, 8) });
    draw.state.scissor = Some(Rect::new(1, 1, 6, 6));
    draw.state.cull = CullMode::Front;
    draw.state.shade_model = ShadeModel::Flat;
    draw.state.polygon_offset = PolygonOffsetState { enabled: true, factor: 1.0, units: 2.0, clamp: 0.0 };
    draw.state.depth_clamp = true;
    draw.state.alpha_test.enabled = true;
    draw.state.stencil = StencilState::both(StencilFaceState {
        pass_op: StencilOperation::IncrementWrap,
        reference: u32::MAX,
        ..Default::default()
    });
    draw.state.depth.test_enabled = true;
    draw.state.blend = BlendState::uniform(BlendComponent::OVER);
    draw.lighting = LightingState {
        enabled: true,
        lights: vec![Light { enabled: true, diffuse: [1.0; 4], ..Default::default() }; 3],
        two_sided: true,
        local_viewer: true,
        normalize: true,
        color_material: Some(ColorMaterial::default()),
        ..Default::default()
    };
    draw.clip_planes = vec![[0.0, 0.0, 1.0, 1.0]; 2];
    // The same quad wound clockwise: back-facing, lit with the back material.
    let mut back_facing = draw.clone();
    back_facing.state.cull = CullMode::None;
    back_facing.indices = Some(vec![0, 3, 1, 2]);

    for color in [None, Some(ColorFormat::Rgba8), Some(ColorFormat::Rgba32F)] {
        for depth in [None, Some(DepthFormat::D24), Some(DepthFormat::D32F)] {
            for stencil_bits in [0, 8] {
                let desc = FramebufferDescriptor { width: 8, height: 8, color, depth, stencil_bits };
                let output = run(&case(
                    desc,
                    vec![
                        CaseCommand::Clear(ClearCommand::all([0.0; 4], 1.0, 0)),
                        CaseCommand::Pass { name: "culled".into() },
                        CaseCommand::Draw(draw.clone()),
                        CaseCommand::Pass { name: "drawn".into() },
                        CaseCommand::Draw(back_facing.clone()),
                    ],
                ));
                // The scissor box leaves 6 × 6 pixels; the first draw is culled.
                assert_eq!(output.samples_passed, vec![0, 0, 36], "{desc:?}");
                assert_eq!(output.color_rgba8.is_some(), color == Some(ColorFormat::Rgba8));
                assert_eq!(output.color_f32.is_some(), color == Some(ColorFormat::Rgba32F));
                assert_eq!(output.depth.is_some(), depth.is_some());
                if let Some(stencil) = output.stencil {
                    assert_eq!(stencil.iter().filter(|&&s| s == 1).count(), 36, "{desc:?}");
                }
            }
        }
    }
}

#[test]
fn polygon_offset_clamp_is_available() {
    let mut draw = rectangle(8.0, [0.0, 0.0, 8.0, 8.0], RED);
    draw.state.polygon_offset.enabled = true;
    // Unclamped this would be about 100000 · 2^-23 ≈ 0.012 (llvmpipe's unit on D24 is 2^-23).
    draw.state.polygon_offset.units = 100_000.0;
    draw.state.polygon_offset.clamp = 1e-3;
    draw.state.depth.test_enabled = true;
    draw.state.depth.compare = softgpu::CompareFunction::Always;
    let mut desc = FramebufferDescriptor::rgba8_d24_s8(8, 8);
    desc.stencil_bits = 0;
    let output = run(&case(desc, vec![CaseCommand::Draw(draw)]));
    // Window z 0.5, offset by the clamp 0.001.
    let depth = output.depth.expect("depth")[0] as f64 / 16_777_215.0;
    assert!((depth - 0.501).abs() < 1e-6, "{depth}");
}

#[test]
fn colour_material_does_not_leak_into_later_draws() {
    use softgpu::{ColorMaterial, Light, LightingState};
    let lit = |color_material| {
        let mut draw = rectangle(4.0, [0.0, 0.0, 4.0, 4.0], RED);
        draw.lighting = LightingState {
            enabled: true,
            lights: vec![Light { enabled: true, diffuse: [1.0; 4], ..Default::default() }],
            color_material,
            ..Default::default()
        };
        draw
    };
    let pixel = |commands: Vec<CaseCommand>| {
        let output = run(&case(FramebufferDescriptor::rgba8_d24_s8(4, 4), commands));
        output.color_rgba8.expect("colour")[..4].to_vec()
    };
    // Ambient and diffuse track red: 0.2·0.2·(1, 0, 0) + (1, 0, 0), clamped.
    let tracked = pixel(vec![CaseCommand::Draw(lit(Some(ColorMaterial::default())))]);
    assert_eq!(tracked, [255, 0, 0, 255]);
    // The default material afterwards: 0.2·0.2 + 0.8 = 0.84 → 214 in every channel.
    let later = pixel(vec![CaseCommand::Draw(lit(Some(ColorMaterial::default()))), CaseCommand::Draw(lit(None))]);
    assert_eq!(later, [214, 214, 214, 255]);
}

#[test]
fn gl_errors_name_the_command_and_do_not_poison_later_cases() {
    use softgpu::Light;
    let mut draw = rectangle(4.0, [0.0, 0.0, 4.0, 4.0], RED);
    // GL_SPOT_CUTOFF must be in [0, 90] or 180.
    draw.lighting.lights = vec![Light { spot_cutoff: 100.0, ..Default::default() }];
    let bad = case(
        FramebufferDescriptor::rgba8_d24_s8(4, 4),
        vec![
            CaseCommand::Pass { name: "p".into() },
            CaseCommand::Clear(ClearCommand::all([0.0; 4], 1.0, 0)),
            CaseCommand::Draw(draw),
        ],
    );
    let result = with_reference(|gl| gl.run(&bad)).expect("OSMesa opens");
    let Err(RefGlError::Gl { during, code }) = &result else { panic!("{result:?}") };
    assert_eq!((during.as_str(), *code), ("command 2 (draw)", 0x0501));
    assert_eq!(result.unwrap_err().to_string(), "GL_INVALID_VALUE (0x0501) in command 2 (draw)");
    let quad = case(
        FramebufferDescriptor::rgba8_d24_s8(4, 4),
        vec![CaseCommand::Draw(rectangle(4.0, [0.0, 0.0, 4.0, 4.0], RED))],
    );
    assert_eq!(run(&quad).samples_passed, vec![16]);
}

#[test]
fn several_references_on_one_thread_take_turns() {
    let mut first = ref_gl::GlReference::open().expect("opens");
    let mut second = ref_gl::GlReference::open().expect("opens");
    let clear = |c: f32| {
        case(
            FramebufferDescriptor::rgba8_d24_s8(2, 2),
            vec![CaseCommand::Clear(ClearCommand::all([c, c, c, 1.0], 1.0, 0))],
        )
    };
    for _ in 0..2 {
        let a = first.run(&clear(1.0)).expect("runs").color_rgba8.expect("colour");
        let b = second.run(&clear(0.0)).expect("runs").color_rgba8.expect("colour");
        assert_eq!((a[0], b[0]), (255, 0));
    }
}
