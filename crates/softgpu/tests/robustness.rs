//! Bad input never panics: NaN, infinite and huge coordinates, degenerate triangles, indices out
//! of range, invalid programs and viewports. GL drops what it leaves undefined; so does softgpu.

use softgpu::*;

fn run(positions: Vec<[f32; 4]>, indices: Option<&[u32]>, state: RenderState) -> Result<FrameStats, RenderError> {
    let mut fb = Framebuffer::new(FramebufferDescriptor::rgba8_d24_s8(32, 32)).unwrap();
    let program = FixedFunction::default();
    let attributes = VertexAttributes::from_positions(positions);
    Renderer::new(2).unwrap().render(
        &mut fb,
        &[Command::Draw(Draw {
            state,
            vertex_program: &program,
            fragment: FragmentStage::Color,
            attributes: &attributes,
            topology: Topology::TriangleList,
            indices,
        })],
    )
}

#[test]
fn non_finite_positions_drop_the_triangle() {
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let stats =
            run(vec![[0.0, 0.0, 0.0, 1.0], [bad, 0.5, 0.0, 1.0], [0.0, 0.5, 0.0, 1.0]], None, RenderState::default())
                .unwrap();
        assert_eq!(stats.total().primitives_dropped, 1);
        assert_eq!(stats.total().fragments_rasterized, 0);
    }
}

#[test]
fn huge_coordinates_are_clipped_not_overflowed() {
    // A triangle reaching a million viewports out covers the target exactly once.
    let big = 1e6;
    let stats =
        run(vec![[-big, -big, 0.0, 1.0], [big, -big, 0.0, 1.0], [0.0, big, 0.0, 1.0]], None, RenderState::default())
            .unwrap();
    assert_eq!(stats.total().fragments_rasterized, 32 * 32);
    assert_eq!(stats.total().primitives_clipped, 1);
    // Absurd magnitudes (up to f32::MAX, and w near the smallest normal) must neither panic nor
    // write outside the target; GL promises nothing about their pixels.
    let stats = run(
        vec![
            [-1e30, -1e30, 0.0, 1.0],
            [1e30, -1e30, 0.0, 1.0],
            [0.0, 1e30, 0.0, 1.0],
            [f32::MAX, f32::MAX, 0.0, 1e-30],
            [-f32::MAX, 0.0, 0.0, 1.0],
            [0.0, f32::MAX, 0.0, f32::MIN_POSITIVE],
        ],
        None,
        RenderState::default(),
    )
    .unwrap();
    assert!(stats.total().fragments_rasterized <= 2 * 32 * 32);
}

#[test]
fn out_of_range_indices_drop_their_triangles() {
    let positions = vec![[0.0, 0.0, 0.0, 1.0], [0.5, 0.0, 0.0, 1.0], [0.0, 0.5, 0.0, 1.0]];
    let stats = run(positions, Some(&[0, 1, 2, 0, 1, 3, u32::MAX, 0, 1]), RenderState::default()).unwrap();
    assert_eq!(stats.total().primitives_submitted, 3);
    assert_eq!(stats.total().primitives_dropped, 2);
}

#[test]
fn degenerate_triangles_produce_nothing() {
    let stats = run(
        vec![
            [0.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, 0.0, 1.0],
            [0.1, 0.1, 0.0, 1.0],
            [0.2, 0.2, 0.0, 1.0],
            [0.3, 0.3, 0.0, 1.0],
            [0.0, 0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
        ],
        None,
        RenderState::default(),
    )
    .unwrap();
    assert_eq!(stats.total().fragments_rasterized, 0);
}

#[test]
fn invalid_viewports_are_typed_errors() {
    for viewport in [
        Viewport { width: f32::NAN, ..Viewport::full(32, 32) },
        Viewport { width: -5.0, ..Viewport::full(32, 32) },
        Viewport { depth_near: f32::INFINITY, ..Viewport::full(32, 32) },
    ] {
        let state = RenderState { viewport: Some(viewport), ..Default::default() };
        let err = run(vec![[0.0; 4]; 3], None, state).unwrap_err();
        assert!(matches!(err, RenderError::InvalidDraw { draw: 0, .. }), "{err}");
    }
}

#[test]
fn absurd_scissors_and_viewports_do_not_overflow() {
    let tri = vec![[-1.0, -1.0, 0.0, 1.0], [1.0, -1.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0]];
    for (scissor, viewport) in [
        (Some(Rect::new(i32::MAX - 1, i32::MAX - 1, u32::MAX, u32::MAX)), None),
        (Some(Rect::new(i32::MIN, i32::MIN, u32::MAX, u32::MAX)), None),
        (None, Some(Viewport { x: 1e9, y: -1e9, width: 1e9, height: 1e9, depth_near: 0.0, depth_far: 1.0 })),
    ] {
        let state = RenderState { scissor, viewport, ..Default::default() };
        run(tri.clone(), None, state).unwrap();
    }
}

/// The occlusion count (fragments passing every test) is exact on a known overlap.
#[test]
fn samples_passed_counts_exactly() {
    let mut fb = Framebuffer::new(FramebufferDescriptor::rgba8_d24_s8(64, 64)).unwrap();
    let program =
        FixedFunction::new(glam::Mat4::IDENTITY, glam::Mat4::orthographic_rh_gl(0.0, 64.0, 0.0, 64.0, -1.0, 1.0));
    let square = |x0: f32, y0: f32, x1: f32, y1: f32, z: f32| {
        VertexAttributes::from_positions(vec![[x0, y0, z, 1.0], [x1, y0, z, 1.0], [x1, y1, z, 1.0], [x0, y1, z, 1.0]])
    };
    let near = square(0.0, 0.0, 40.0, 40.0, 0.5);
    let far = square(20.0, 20.0, 60.0, 60.0, -0.5);
    let mut state = RenderState::default();
    state.depth.test_enabled = true;
    let draw = |a| {
        Command::Draw(Draw {
            state,
            vertex_program: &program,
            fragment: FragmentStage::Color,
            attributes: a,
            topology: Topology::TriangleFan,
            indices: None,
        })
    };
    let stats = Renderer::new(3)
        .unwrap()
        .render(
            &mut fb,
            &[
                Command::Clear(ClearCommand::all([0.0; 4], 1.0, 0)),
                Command::Pass("near"),
                draw(&near),
                Command::Pass("far"),
                draw(&far),
            ],
        )
        .unwrap();
    assert_eq!(stats.passes[1].fragments_passed, 40 * 40);
    assert_eq!(stats.passes[2].fragments_rasterized, 40 * 40);
    assert_eq!(stats.passes[2].depth_fail, 20 * 20);
    assert_eq!(stats.passes[2].fragments_passed, 40 * 40 - 20 * 20);
    assert_eq!(stats.passes[2].fragments_early_rejected, 20 * 20);
    assert_eq!(stats.tiles_per_worker.iter().sum::<u64>(), 1);
}

/// A target with 0 stencil bits: the stencil test always passes and nothing is stored (4.1.5).
#[test]
fn zero_stencil_bits_pass_every_test() {
    let descriptor = FramebufferDescriptor { stencil_bits: 0, ..FramebufferDescriptor::rgba8_d24_s8(16, 16) };
    let mut fb = Framebuffer::new(descriptor).unwrap();
    assert!(fb.stencil.is_none() && fb.read_stencil_bottom_up().is_none());
    let program = FixedFunction::default();
    let quad = VertexAttributes::from_positions(vec![
        [-1.0, -1.0, 0.0, 1.0],
        [1.0, -1.0, 0.0, 1.0],
        [1.0, 1.0, 0.0, 1.0],
        [-1.0, 1.0, 0.0, 1.0],
    ]);
    let state = RenderState {
        stencil: StencilState::both(StencilFaceState { compare: CompareFunction::Never, ..Default::default() }),
        ..Default::default()
    };
    let stats = Renderer::new(1)
        .unwrap()
        .render(
            &mut fb,
            &[Command::Draw(Draw {
                state,
                vertex_program: &program,
                fragment: FragmentStage::Color,
                attributes: &quad,
                topology: Topology::TriangleFan,
                indices: None,
            })],
        )
        .unwrap();
    assert_eq!(stats.total().fragments_passed, 256);
    assert_eq!(stats.total().stencil_fail, 0);
}
