//! Exact raster tests: coverage counts, watertight shared edges, determinism across thread counts.

use softgpu::*;

fn ortho_pixels(width: u32, height: u32) -> FixedFunction {
    // Object coordinates are window pixels: x in [0, w], y in [0, h].
    let projection = glam::Mat4::orthographic_rh_gl(0.0, width as f32, 0.0, height as f32, -1.0, 1.0);
    FixedFunction::new(glam::Mat4::IDENTITY, projection)
}

fn draw<'a>(
    program: &'a FixedFunction,
    attributes: &'a VertexAttributes,
    state: RenderState,
    topology: Topology,
    indices: Option<&'a [u32]>,
) -> Command<'a> {
    Command::Draw(Draw {
        state,
        vertex_program: program,
        fragment: FragmentStage::Color,
        attributes,
        topology,
        indices,
    })
}

#[test]
fn a_full_screen_quad_rasterizes_every_pixel_once() {
    let (w, h) = (97, 61);
    let mut fb = Framebuffer::new(FramebufferDescriptor::rgba8_d24_s8(w, h)).unwrap();
    let program = ortho_pixels(w, h);
    let quad = VertexAttributes::from_positions(vec![
        [0.0, 0.0, 0.0, 1.0],
        [w as f32, 0.0, 0.0, 1.0],
        [w as f32, h as f32, 0.0, 1.0],
        [0.0, h as f32, 0.0, 1.0],
    ]);
    let renderer = Renderer::new(2).unwrap();
    let stats = renderer
        .render(&mut fb, &[draw(&program, &quad, RenderState::default(), Topology::TriangleFan, None)])
        .unwrap();
    let total = stats.total();
    assert_eq!(total.primitives_submitted, 2);
    assert_eq!(total.fragments_rasterized, (w * h) as u64);
    assert_eq!(total.fragments_passed, (w * h) as u64);
    let pixels = fb.read_rgba8_top_down().unwrap();
    assert!(pixels.chunks(4).all(|p| p == [255, 255, 255, 255]));
}

/// A grid of triangles with shared, jittered vertices drawn with INCR: every covered pixel must
/// hold exactly 1 (no gaps, no double hits), and the inside of the grid is fully covered.
#[test]
fn shared_edges_are_watertight() {
    let (w, h) = (128, 128);
    let mut fb = Framebuffer::new(FramebufferDescriptor::rgba8_d24_s8(w, h)).unwrap();
    let program = ortho_pixels(w, h);
    let n = 9;
    let mut positions = Vec::new();
    let mut seed = 12345u32;
    let mut jitter = || {
        seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
        (seed >> 8) as f32 / (1u32 << 24) as f32 - 0.5
    };
    for j in 0..=n {
        for i in 0..=n {
            let edge = i == 0 || j == 0 || i == n || j == n;
            let (jx, jy) = if edge { (0.0, 0.0) } else { (jitter() * 7.0, jitter() * 7.0) };
            positions.push([4.0 + i as f32 * 13.3 + jx, 4.0 + j as f32 * 13.3 + jy, 0.0, 1.0]);
        }
    }
    let mut indices = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            let (b, c, d) = (a + 1, a + n + 2, a + n + 1);
            if (i + j) % 2 == 0 {
                indices.extend_from_slice(&[a, b, c, a, c, d]);
            } else {
                indices.extend_from_slice(&[a, b, d, b, c, d]);
            }
        }
    }
    let attributes = VertexAttributes::from_positions(positions);
    let state = RenderState {
        stencil: StencilState::both(StencilFaceState {
            pass_op: StencilOperation::IncrementClamp,
            ..Default::default()
        }),
        ..Default::default()
    };
    let renderer = Renderer::new(2).unwrap();
    renderer
        .render(
            &mut fb,
            &[
                Command::Clear(ClearCommand::all([0.0; 4], 1.0, 0)),
                draw(&program, &attributes, state, Topology::TriangleList, Some(&indices)),
            ],
        )
        .unwrap();
    let stencil = fb.read_stencil_bottom_up().unwrap();
    assert!(stencil.iter().all(|&s| s <= 1), "a pixel was hit twice");
    // Inside the grid's outer boundary, from (4, 4) to (4 + 9·13.3) = 123.7, every centre is hit.
    for y in 4..123 {
        for x in 4..123 {
            assert_eq!(stencil[y * w as usize + x], 1, "gap at ({x}, {y})");
        }
    }
}

#[test]
fn pixels_do_not_depend_on_the_thread_count() {
    let (w, h) = (200, 150);
    let program = ortho_pixels(w, h);
    let mut positions = Vec::new();
    let mut colors = Vec::new();
    let mut seed = 7u32;
    let mut next = || {
        seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
        (seed >> 8) as f32 / (1u32 << 24) as f32
    };
    for _ in 0..3 * 400 {
        positions.push([next() * w as f32, next() * h as f32, next() * 2.0 - 1.0, 1.0]);
        colors.push([next(), next(), next(), next()]);
    }
    let mut attributes = VertexAttributes::from_positions(positions);
    attributes.colors = Attribute::PerVertex(colors);
    let mut state = RenderState::default();
    state.depth.test_enabled = true;
    state.blend = BlendState::uniform(BlendComponent::OVER);
    let mut images = Vec::new();
    for threads in [1, 2, 3] {
        let mut fb = Framebuffer::new(FramebufferDescriptor::rgba8_d24_s8(w, h)).unwrap();
        Renderer::new(threads)
            .unwrap()
            .render(
                &mut fb,
                &[
                    Command::Clear(ClearCommand::all([0.1, 0.2, 0.3, 1.0], 1.0, 0)),
                    draw(&program, &attributes, state, Topology::TriangleList, None),
                ],
            )
            .unwrap();
        images.push((fb.read_rgba8_top_down().unwrap(), fb.read_depth_raw_bottom_up().unwrap()));
    }
    assert!(images[0] == images[1] && images[1] == images[2]);
}
