//! The reference cases, generated from state-space tables: each case differs in state from every
//! other. Cases whose vertices lie on the subpixel grid (orthographic, power-of-two targets) are
//! compared exactly; cases with transformed geometry allow differences at edge pixels.

use glam::{Mat4, Vec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use softgpu::{
    BlendComponent, BlendEquation, BlendFactor, BlendState, ClearCommand, ColorFormat, ColorMask, ColorMaterial,
    ColorMaterialMode, CompareFunction, CullMode, DepthFormat, Face, FramebufferDescriptor, FrontFace, Light,
    LightingState, Material, PolygonOffsetState, Rect, RenderState, ShadeModel, StencilFaceState, StencilOperation,
    StencilState, Topology, Viewport,
};

use crate::case::{Case, CaseCommand, CaseDraw, CaseVertex, Tolerance};

/// Every reference case.
pub fn all_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    cases.extend(coverage_cases());
    cases.extend(clipping_cases());
    cases.extend(depth_cases());
    cases.extend(stencil_cases());
    cases.extend(polygon_offset_cases());
    cases.extend(blend_cases());
    cases.extend(alpha_test_cases());
    cases.extend(scissor_and_mask_cases());
    cases.extend(lighting_cases());
    cases
}

const EDGE_TOLERANCE: Tolerance = Tolerance::EdgePixels { max_fraction: 0.001, max_channel_diff: 2, max_depth_diff: 8 };
const IDENTITY: [f32; 16] = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];

/// Orthographic projection with object units = window pixels (exact for power-of-two sizes):
/// window z = 0.5 − 0.5·z.
fn pixels(width: u32, height: u32) -> [f32; 16] {
    Mat4::orthographic_rh_gl(0.0, width as f32, 0.0, height as f32, -1.0, 1.0).to_cols_array()
}

fn v(x: f32, y: f32, z: f32, color: [f32; 4]) -> CaseVertex {
    CaseVertex { position: [x, y, z, 1.0], color, ..Default::default() }
}

/// An axis-aligned rectangle as two CCW triangles.
fn rect(x0: f32, y0: f32, x1: f32, y1: f32, z: f32, color: [f32; 4]) -> Vec<CaseVertex> {
    vec![
        v(x0, y0, z, color),
        v(x1, y0, z, color),
        v(x1, y1, z, color),
        v(x0, y0, z, color),
        v(x1, y1, z, color),
        v(x0, y1, z, color),
    ]
}

fn draw(state: RenderState, projection: [f32; 16], vertices: Vec<CaseVertex>) -> CaseCommand {
    CaseCommand::Draw(CaseDraw {
        state,
        modelview: IDENTITY,
        projection,
        lighting: LightingState::default(),
        clip_planes: Vec::new(),
        topology: Topology::TriangleList,
        vertices,
        indices: None,
        texture_units: Vec::new(),
        ..Default::default()
    })
}

fn clear_all(color: [f32; 4], depth: f32, stencil: u32) -> CaseCommand {
    CaseCommand::Clear(ClearCommand::all(color, depth, stencil))
}

fn unorm(k: u8) -> f32 {
    k as f32 / 255.0
}

fn rgba(r: u8, g: u8, b: u8, a: u8) -> [f32; 4] {
    [unorm(r), unorm(g), unorm(b), unorm(a)]
}

fn case(
    name: &str,
    mechanism: &str,
    fb: FramebufferDescriptor,
    tolerance: Tolerance,
    commands: Vec<CaseCommand>,
) -> Case {
    Case {
        name: format!("{mechanism}/{name}"),
        mechanism: mechanism.to_string(),
        framebuffer: fb,
        tolerance,
        textures: Vec::new(),
        commands,
    }
}

fn depth_tested() -> RenderState {
    let mut s = RenderState::default();
    s.depth.test_enabled = true;
    s
}

fn counting() -> RenderState {
    RenderState {
        stencil: StencilState::both(StencilFaceState {
            pass_op: StencilOperation::IncrementClamp,
            ..Default::default()
        }),
        blend: BlendState::uniform(BlendComponent::ADDITIVE),
        ..Default::default()
    }
}

/// Coverage and the fill rule: exact, with a stencil count of hits per pixel.
fn coverage_cases() -> Vec<Case> {
    let fb = FramebufferDescriptor::rgba8_d24_s8(64, 64);
    let p = pixels(64, 64);
    let c = rgba(64, 32, 16, 255);
    let mut cases = Vec::new();
    let mut add =
        |name: &str, state: RenderState, verts: Vec<CaseVertex>, topology: Topology, indices: Option<Vec<u32>>| {
            let mut commands = vec![clear_all([0.0; 4], 1.0, 0)];
            commands.push(CaseCommand::Draw(CaseDraw {
                state,
                modelview: IDENTITY,
                projection: p,
                lighting: LightingState::default(),
                clip_planes: Vec::new(),
                topology,
                vertices: verts,
                indices,
                texture_units: Vec::new(),
                ..Default::default()
            }));
            cases.push(case(name, "coverage", fb, Tolerance::Exact, commands));
        };
    // Edges exactly through pixel centres, axis-aligned.
    let mut verts = rect(2.5, 1.5, 20.5, 9.5, 0.0, c);
    verts.extend(rect(20.5, 1.5, 40.5, 9.5, 0.0, c));
    verts.extend(rect(2.5, 9.5, 40.5, 30.5, 0.0, c));
    add("axis-edges-through-centres", counting(), verts, Topology::TriangleList, None);
    // Diagonal shared edges through centres: a fan of 16 wedges around a pixel centre.
    let mut fan = vec![v(32.5, 32.5, 0.0, c)];
    for k in 0..=16 {
        let a = k as f32 * std::f32::consts::TAU / 16.0;
        // Rim points snapped to the 1/256 grid.
        let snap = |x: f32| (x * 256.0).round() / 256.0;
        fan.push(v(snap(32.5 + 28.0 * a.cos()), snap(32.5 + 28.0 * a.sin()), 0.0, c));
    }
    add("fan-shared-centre", counting(), fan, Topology::TriangleFan, None);
    // Diagonals exactly through centres (slope 1 and −1).
    let verts = vec![
        v(4.5, 4.5, 0.0, c),
        v(40.5, 40.5, 0.0, c),
        v(4.5, 40.5, 0.0, c),
        v(4.5, 4.5, 0.0, c),
        v(40.5, 4.5, 0.0, c),
        v(40.5, 40.5, 0.0, c),
        v(44.5, 60.5, 0.0, c),
        v(60.5, 44.5, 0.0, c),
        v(60.5, 60.5, 0.0, c),
        v(44.5, 60.5, 0.0, c),
        v(44.5, 44.5, 0.0, c),
        v(60.5, 44.5, 0.0, c),
    ];
    add("diagonal-edges-through-centres", counting(), verts, Topology::TriangleList, None);
    // Slivers with subpixel offsets.
    let mut verts = Vec::new();
    for i in 0..12 {
        let x = 3.0 + i as f32 * 5.0 + i as f32 / 256.0;
        verts.extend([
            v(x, 2.0, 0.0, c),
            v(x + 0.75 + i as f32 / 64.0, 2.0 + 1.0 / 256.0, 0.0, c),
            v(x + 0.1, 61.0, 0.0, c),
        ]);
    }
    add("subpixel-slivers", counting(), verts, Topology::TriangleList, None);
    // Many tiny triangles, some smaller than a pixel.
    let mut verts = Vec::new();
    for j in 0..16 {
        for i in 0..16 {
            let (x, y) = (2.0 + i as f32 * 3.75, 2.0 + j as f32 * 3.75);
            let s = 0.25 + ((i * 7 + j * 3) % 11) as f32 * 0.25;
            verts.extend([v(x, y, 0.0, c), v(x + s, y + 0.125, 0.0, c), v(x + 0.5, y + s, 0.0, c)]);
        }
    }
    add("tiny-triangles", counting(), verts, Topology::TriangleList, None);
    // A strip of quads with shared edges on 1/8 pixel positions.
    let mut strip = Vec::new();
    for i in 0..=20 {
        let x = 2.0 + i as f32 * 2.875;
        let wobble = if i % 2 == 0 { 0.375 } else { -0.625 };
        strip.push(v(x, 10.0 + wobble, 0.0, c));
        strip.push(v(x + 0.5, 50.0 - wobble, 0.0, c));
    }
    add("strip-shared-edges", counting(), strip, Topology::TriangleStrip, None);
    // An indexed grid with jittered interior vertices on the 1/256 grid.
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let n = 8u32;
    let mut grid = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let border = i == 0 || j == 0 || i == n || j == n;
            let jx = if border { 0.0 } else { rng.gen_range(-640..640) as f32 / 256.0 };
            let jy = if border { 0.0 } else { rng.gen_range(-640..640) as f32 / 256.0 };
            grid.push(v(4.0 + i as f32 * 7.0 + jx, 4.0 + j as f32 * 7.0 + jy, 0.0, c));
        }
    }
    let mut indices = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            indices.extend_from_slice(&[a, a + 1, a + n + 2, a, a + n + 2, a + n + 1]);
        }
    }
    add("indexed-jittered-grid", counting(), grid.clone(), Topology::TriangleList, Some(indices.clone()));
    // Culling with both windings, both front-face conventions.
    let mut mixed = Vec::new();
    for i in 0..6 {
        let x = 2.0 + i as f32 * 10.0;
        if i % 2 == 0 {
            mixed.extend([v(x, 5.0, 0.0, c), v(x + 8.0, 5.0, 0.0, c), v(x + 4.0, 60.0, 0.0, c)]);
        } else {
            mixed.extend([v(x, 5.0, 0.0, c), v(x + 4.0, 60.0, 0.0, c), v(x + 8.0, 5.0, 0.0, c)]);
        }
    }
    for (name, cull, front_face) in [
        ("cull-back-ccw", CullMode::Back, FrontFace::CounterClockwise),
        ("cull-front-ccw", CullMode::Front, FrontFace::CounterClockwise),
        ("cull-back-cw", CullMode::Back, FrontFace::Clockwise),
        ("cull-both", CullMode::FrontAndBack, FrontFace::CounterClockwise),
    ] {
        add(name, RenderState { cull, front_face, ..counting() }, mixed.clone(), Topology::TriangleList, None);
    }
    // A triangle larger than a tile in a non-square target of several tiles.
    let big_fb = FramebufferDescriptor::rgba8_d24_s8(256, 128);
    let bp = pixels(256, 128);
    let verts = vec![
        v(3.25, 2.5, 0.0, c),
        v(250.75, 40.125, 0.0, c),
        v(100.5, 126.0, 0.0, c),
        v(3.25, 2.5, 0.0, c),
        v(100.5, 126.0, 0.0, c),
        v(1.0, 120.0, 0.0, c),
    ];
    cases.push(case(
        "across-tiles",
        "coverage",
        big_fb,
        Tolerance::Exact,
        vec![clear_all([0.0; 4], 1.0, 0), draw(counting(), bp, verts)],
    ));
    // Flat shading takes the provoking (last) vertex's colour.
    let verts = vec![
        v(4.0, 4.0, 0.0, rgba(255, 0, 0, 255)),
        v(60.0, 4.0, 0.0, rgba(0, 255, 0, 255)),
        v(30.0, 60.0, 0.0, rgba(0, 0, 255, 255)),
    ];
    cases.push(case(
        "flat-provoking-vertex",
        "coverage",
        fb,
        Tolerance::Exact,
        vec![
            clear_all([0.0; 4], 1.0, 0),
            draw(RenderState { shade_model: ShadeModel::Flat, ..Default::default() }, p, verts.clone()),
        ],
    ));
    let mut strip_fan = vec![];
    for (k, color) in [
        rgba(255, 0, 0, 255),
        rgba(0, 255, 0, 255),
        rgba(0, 0, 255, 255),
        rgba(255, 255, 0, 255),
        rgba(0, 255, 255, 255),
    ]
    .iter()
    .enumerate()
    {
        strip_fan.push(v(4.0 + k as f32 * 13.0, if k % 2 == 0 { 4.0 } else { 60.0 }, 0.0, *color));
    }
    cases.push(case(
        "flat-strip",
        "coverage",
        fb,
        Tolerance::Exact,
        vec![
            clear_all([0.0; 4], 1.0, 0),
            CaseCommand::Draw(CaseDraw {
                state: RenderState { shade_model: ShadeModel::Flat, ..Default::default() },
                modelview: IDENTITY,
                projection: p,
                lighting: LightingState::default(),
                clip_planes: Vec::new(),
                topology: Topology::TriangleStrip,
                vertices: strip_fan,
                indices: None,
                texture_units: Vec::new(),
                ..Default::default()
            }),
        ],
    ));
    cases
}

fn perspective(aspect: f32) -> [f32; 16] {
    Mat4::perspective_rh_gl(60f32.to_radians(), aspect, 1.0, 10.0).to_cols_array()
}

/// The Everitt–Kilgard projection with the far plane at infinity.
fn infinite_perspective(fovy: f32, aspect: f32, near: f32) -> [f32; 16] {
    let f = 1.0 / (fovy / 2.0).tan();
    [f / aspect, 0.0, 0.0, 0.0, 0.0, f, 0.0, 0.0, 0.0, 0.0, -1.0, -1.0, 0.0, 0.0, -2.0 * near, 0.0]
}

fn pdraw(
    state: RenderState,
    projection: [f32; 16],
    vertices: Vec<CaseVertex>,
    clip_planes: Vec<[f32; 4]>,
) -> CaseCommand {
    CaseCommand::Draw(CaseDraw {
        state,
        modelview: IDENTITY,
        projection,
        lighting: LightingState::default(),
        clip_planes,
        topology: Topology::TriangleList,
        vertices,
        indices: None,
        texture_units: Vec::new(),
        ..Default::default()
    })
}

/// Homogeneous clipping: near, far, w = 0, depth clamp, user planes, guard band.
fn clipping_cases() -> Vec<Case> {
    let fb = FramebufferDescriptor::rgba8_d24_s8(128, 128);
    let persp = perspective(1.0);
    let red = rgba(230, 40, 40, 255);
    let green = rgba(40, 200, 60, 255);
    let blue = rgba(40, 60, 230, 255);
    let mut cases = Vec::new();
    let mut add = |name: &str, commands: Vec<CaseCommand>| {
        let mut all = vec![clear_all(rgba(10, 10, 20, 255), 1.0, 0)];
        all.extend(commands);
        cases.push(case(name, "clipping", fb, EDGE_TOLERANCE, all));
    };
    // A floor from in front of the near plane to behind the eye.
    let floor = vec![
        v(-3.0, -1.0, 0.5, red),
        v(3.0, -1.0, 0.5, green),
        v(3.0, -1.0, -8.0, blue),
        v(-3.0, -1.0, 0.5, red),
        v(3.0, -1.0, -8.0, blue),
        v(-3.0, -1.0, -8.0, green),
    ];
    add("near-plane", vec![pdraw(depth_tested(), persp, floor.clone(), vec![])]);
    let deep = vec![
        v(-3.0, -1.0, -2.0, red),
        v(3.0, -1.0, -2.0, green),
        v(3.0, 2.0, -30.0, blue),
        v(-3.0, -1.0, -2.0, red),
        v(3.0, 2.0, -30.0, blue),
        v(-3.0, 2.0, -30.0, green),
    ];
    add("far-plane", vec![pdraw(depth_tested(), persp, deep.clone(), vec![])]);
    let clamp = RenderState { depth_clamp: true, ..depth_tested() };
    add("depth-clamp-near", vec![pdraw(clamp, persp, floor.clone(), vec![])]);
    add("depth-clamp-far", vec![pdraw(clamp, persp, deep, vec![])]);
    // Points at infinity under P∞: a quad extruded from z = −3 to infinity.
    let inf = infinite_perspective(60f32.to_radians(), 1.0, 1.0);
    let w0 = |x: f32, y: f32, z: f32, c| CaseVertex { position: [x, y, z, 0.0], color: c, ..Default::default() };
    let extruded = vec![
        v(-1.0, -1.0, -3.0, red),
        v(1.0, -1.0, -3.0, green),
        w0(0.3, 0.2, -1.0, blue),
        v(-1.0, -1.0, -3.0, red),
        w0(0.3, 0.2, -1.0, blue),
        w0(-0.3, 0.2, -1.0, green),
    ];
    add("points-at-infinity", vec![pdraw(depth_tested(), inf, extruded.clone(), vec![])]);
    let mut volume = counting();
    volume.depth = softgpu::DepthState { test_enabled: true, compare: CompareFunction::Less, write_enabled: false };
    add(
        "points-at-infinity-stencil",
        vec![
            pdraw(depth_tested(), inf, rect(-2.0, -2.0, 2.0, 2.0, -5.0, rgba(90, 90, 90, 255)), vec![]),
            pdraw(volume, inf, extruded, vec![]),
        ],
    );
    // A vertex behind the eye (w < 0) with two in front.
    let behind = vec![v(-1.0, -0.5, -2.0, red), v(1.0, -0.5, -2.0, green), v(0.0, 0.5, 3.0, blue)];
    add("vertex-behind-eye", vec![pdraw(depth_tested(), persp, behind, vec![])]);
    // Vertices with tiny positive w, directly in clip space.
    let tiny_w = vec![
        CaseVertex { position: [0.0, 0.0, 0.0, 1e-4], color: red, ..Default::default() },
        v(-0.8, -0.8, 0.0, green),
        v(0.8, -0.6, 0.0, blue),
    ];
    add("tiny-w", vec![pdraw(RenderState::default(), IDENTITY, tiny_w, vec![])]);
    // Guard band: vertices far outside the viewport.
    let huge = vec![v(-5000.0, -3000.0, 0.0, red), v(4000.0, -0.5, 0.0, green), v(0.2, 9000.0, 0.0, blue)];
    add("guard-band", vec![pdraw(RenderState::default(), IDENTITY, huge, vec![])]);
    // User clip planes, 1, 3 and 6 of them (eye space).
    let quad = rect(-3.0, -3.0, 3.0, 3.0, -4.0, green);
    let planes = [
        [1.0, 0.3, 0.0, 0.5],
        [-0.4, 1.0, 0.0, 0.6],
        [0.2, -1.0, 0.1, 1.2],
        [-1.0, -0.2, 0.0, 1.1],
        [0.7, 0.7, 0.0, 1.3],
        [-0.6, 0.8, 0.05, 1.4],
    ];
    add("user-plane-1", vec![pdraw(depth_tested(), persp, quad.clone(), planes[..1].to_vec())]);
    add("user-planes-3", vec![pdraw(depth_tested(), persp, quad.clone(), planes[..3].to_vec())]);
    add("user-planes-6", vec![pdraw(depth_tested(), persp, quad, planes.to_vec())]);
    // Smooth colours across a near-clipped strip of triangles.
    add("near-plane-colours", vec![pdraw(RenderState::default(), persp, floor, vec![])]);
    cases
}

/// Depth: every function on D24 and D32F with layered constant-depth quads; mask; range.
fn depth_cases() -> Vec<Case> {
    let p = pixels(64, 64);
    let mut cases = Vec::new();
    for format in [DepthFormat::D24, DepthFormat::D32F] {
        let fb = FramebufferDescriptor {
            width: 64,
            height: 64,
            color: Some(ColorFormat::Rgba8),
            depth: Some(format),
            stencil_bits: 8,
        };
        for compare in CompareFunction::ALL {
            let mut commands = vec![clear_all([0.0; 4], 1.0, 0)];
            // Background at window z 0.5 over the middle band.
            commands.push(draw(depth_tested(), p, rect(0.0, 16.0, 64.0, 48.0, 0.0, rgba(60, 60, 60, 255))));
            // Test quads nearer (0.25), equal (0.5) and farther (0.75), plus one over the cleared 1.0.
            let mut s = depth_tested();
            s.depth.compare = compare;
            let mut verts = rect(0.0, 0.0, 16.0, 64.0, 0.5, rgba(200, 40, 40, 255));
            verts.extend(rect(16.0, 0.0, 32.0, 64.0, 0.0, rgba(40, 200, 40, 255)));
            verts.extend(rect(32.0, 0.0, 48.0, 64.0, -0.5, rgba(40, 40, 200, 255)));
            verts.extend(rect(48.0, 0.0, 64.0, 64.0, -1.0, rgba(200, 200, 40, 255)));
            commands.push(draw(s, p, verts));
            let f = if format == DepthFormat::D24 { "d24" } else { "d32f" };
            cases.push(case(&format!("{f}-{compare:?}").to_lowercase(), "depth", fb, Tolerance::Exact, commands));
        }
    }
    let fb = FramebufferDescriptor::rgba8_d24_s8(64, 64);
    let no_write = RenderState {
        depth: softgpu::DepthState { test_enabled: true, compare: CompareFunction::Less, write_enabled: false },
        ..Default::default()
    };
    cases.push(case(
        "mask-off",
        "depth",
        fb,
        Tolerance::Exact,
        vec![
            clear_all([0.0; 4], 1.0, 0),
            draw(no_write, p, rect(4.0, 4.0, 40.0, 40.0, 0.5, rgba(200, 0, 0, 255))),
            draw(depth_tested(), p, rect(20.0, 20.0, 60.0, 60.0, 0.8, rgba(0, 200, 0, 255))),
        ],
    ));
    let no_test = RenderState::default();
    cases.push(case(
        "test-off-never-writes",
        "depth",
        fb,
        Tolerance::Exact,
        vec![
            clear_all([0.0; 4], 1.0, 0),
            draw(no_test, p, rect(4.0, 4.0, 40.0, 40.0, 0.5, rgba(200, 0, 0, 255))),
            draw(depth_tested(), p, rect(20.0, 20.0, 60.0, 60.0, -0.5, rgba(0, 200, 0, 255))),
        ],
    ));
    let ranged = RenderState {
        viewport: Some(Viewport { x: 0.0, y: 0.0, width: 64.0, height: 64.0, depth_near: 0.25, depth_far: 0.75 }),
        ..depth_tested()
    };
    cases.push(case(
        "range",
        "depth",
        fb,
        Tolerance::Exact,
        vec![
            clear_all([0.0; 4], 1.0, 0),
            draw(ranged, p, rect(4.0, 4.0, 40.0, 40.0, 0.5, rgba(200, 0, 0, 255))),
            draw(ranged, p, rect(20.0, 20.0, 60.0, 60.0, -1.0, rgba(0, 200, 0, 255))),
        ],
    ));
    cases
}

/// Stencil: every function and operation in every slot, references and masks; two-sided.
fn stencil_cases() -> Vec<Case> {
    let fb = FramebufferDescriptor::rgba8_d24_s8(64, 64);
    let p = pixels(64, 64);
    let mut cases = Vec::new();
    let replace = |reference: u32| RenderState {
        stencil: StencilState::both(StencilFaceState {
            reference,
            pass_op: StencilOperation::Replace,
            ..Default::default()
        }),
        color_mask: ColorMask::NONE,
        ..Default::default()
    };
    let refs = [0u32, 1, 5, 200];
    let read_masks = [0xffu32, 0x0f, 0xf0, 0x03];
    let write_masks = [0xffu32, 0x3c];
    for i in 0..24usize {
        let ops = StencilOperation::ALL;
        let face = StencilFaceState {
            compare: CompareFunction::ALL[i % 8],
            reference: refs[i % 4],
            read_mask: read_masks[(i / 4) % 4],
            write_mask: write_masks[(i / 2) % 2],
            fail_op: ops[(i * 3 + 1 + i / 8) % 8],
            depth_fail_op: ops[(i * 5 + 2 + 2 * (i / 8)) % 8],
            pass_op: ops[(i * 7 + 3 + 3 * (i / 8)) % 8],
        };
        let mut commands = vec![clear_all([0.0; 4], 1.0, 0)];
        // Stored stencil values per column: 0, 1, 5, 255, 200, 4, 254, 128.
        for (k, value) in [0u32, 1, 5, 255, 200, 4, 254, 128].iter().enumerate() {
            commands.push(draw(
                replace(*value),
                p,
                rect(k as f32 * 8.0, 0.0, k as f32 * 8.0 + 8.0, 64.0, 0.0, [0.0; 4]),
            ));
        }
        // Depth: the bottom half holds a nearer surface, so the test quad fails depth there.
        commands.push(draw(
            RenderState { color_mask: ColorMask::NONE, ..depth_tested() },
            p,
            rect(0.0, 0.0, 64.0, 32.0, 0.5, [0.0; 4]),
        ));
        let state = RenderState {
            stencil: StencilState::both(face),
            depth: softgpu::DepthState { test_enabled: true, compare: CompareFunction::Less, write_enabled: true },
            ..Default::default()
        };
        commands.push(draw(state, p, rect(0.0, 0.0, 64.0, 64.0, 0.0, rgba(255, 128, 0, 255))));
        let name = format!(
            "{:?}-ref{}-read{:x}-write{:x}-{:?}-{:?}-{:?}",
            face.compare,
            face.reference,
            face.read_mask,
            face.write_mask,
            face.fail_op,
            face.depth_fail_op,
            face.pass_op
        )
        .to_lowercase();
        cases.push(case(&name, "stencil", fb, Tolerance::Exact, commands));
    }
    // Two-sided stencil: overlapping CCW and CW triangles with separate front and back ops.
    let c = [0.0; 4];
    let mut tris = Vec::new();
    for k in 0..6 {
        let x = 4.0 + k as f32 * 6.0;
        if k % 2 == 0 {
            tris.extend([v(x, 4.0, 0.0, c), v(x + 30.0, 8.0, 0.0, c), v(x + 10.0, 60.0, 0.0, c)]);
        } else {
            tris.extend([v(x, 4.0, 0.0, c), v(x + 10.0, 60.0, 0.0, c), v(x + 30.0, 8.0, 0.0, c)]);
        }
    }
    for (name, front_op, back_op, start) in [
        ("two-sided-wrap", StencilOperation::IncrementWrap, StencilOperation::DecrementWrap, 0u32),
        ("two-sided-clamp", StencilOperation::IncrementClamp, StencilOperation::DecrementClamp, 2),
        ("two-sided-invert-replace", StencilOperation::Invert, StencilOperation::Replace, 3),
    ] {
        let state = RenderState {
            stencil: StencilState {
                enabled: true,
                front: StencilFaceState { pass_op: front_op, reference: 9, ..Default::default() },
                back: StencilFaceState { pass_op: back_op, reference: 77, ..Default::default() },
            },
            color_mask: ColorMask::NONE,
            ..Default::default()
        };
        cases.push(case(
            name,
            "stencil",
            fb,
            Tolerance::Exact,
            vec![clear_all([0.0; 4], 1.0, start), draw(state, p, tris.clone())],
        ));
    }
    // Two-sided with different functions per face.
    let state = RenderState {
        stencil: StencilState {
            enabled: true,
            front: StencilFaceState {
                compare: CompareFunction::Equal,
                reference: 1,
                pass_op: StencilOperation::IncrementWrap,
                fail_op: StencilOperation::Zero,
                ..Default::default()
            },
            back: StencilFaceState {
                compare: CompareFunction::NotEqual,
                reference: 1,
                pass_op: StencilOperation::Replace,
                fail_op: StencilOperation::Invert,
                write_mask: 0x0f,
                ..Default::default()
            },
        },
        ..Default::default()
    };
    let mut colored = tris.clone();
    for (k, vtx) in colored.iter_mut().enumerate() {
        vtx.color = rgba((k * 40 % 256) as u8, 100, 200, 255);
    }
    cases.push(case(
        "two-sided-functions",
        "stencil",
        fb,
        Tolerance::Exact,
        vec![clear_all([0.0; 4], 1.0, 1), draw(state, p, colored)],
    ));
    cases
}

/// Polygon offset on sloped geometry, for D24 and D32F.
fn polygon_offset_cases() -> Vec<Case> {
    let persp = perspective(1.0);
    let mut cases = Vec::new();
    for (format, factor, units, compare) in [
        (DepthFormat::D24, 0.0, 0.0, CompareFunction::Equal),
        (DepthFormat::D24, -1.0, -1.0, CompareFunction::Less),
        (DepthFormat::D24, 1.0, 1.0, CompareFunction::Greater),
        (DepthFormat::D24, -2.0, 0.0, CompareFunction::Less),
        (DepthFormat::D24, 0.0, -4.0, CompareFunction::Less),
        (DepthFormat::D32F, -1.0, -1.0, CompareFunction::Less),
        (DepthFormat::D32F, 0.0, -8.0, CompareFunction::Less),
    ] {
        let fb = FramebufferDescriptor {
            width: 128,
            height: 128,
            color: Some(ColorFormat::Rgba8),
            depth: Some(format),
            stencil_bits: 8,
        };
        let slope = vec![
            v(-2.0, -1.5, -2.5, rgba(80, 80, 80, 255)),
            v(2.0, -1.5, -2.5, rgba(80, 80, 80, 255)),
            v(2.0, 1.5, -7.0, rgba(80, 80, 80, 255)),
            v(-2.0, -1.5, -2.5, rgba(80, 80, 80, 255)),
            v(2.0, 1.5, -7.0, rgba(80, 80, 80, 255)),
            v(-2.0, 1.5, -7.0, rgba(80, 80, 80, 255)),
        ];
        let mut decal = slope.clone();
        for d in &mut decal {
            d.color = rgba(250, 200, 30, 255);
        }
        let state = RenderState {
            polygon_offset: PolygonOffsetState { enabled: true, factor, units, clamp: 0.0 },
            depth: softgpu::DepthState { test_enabled: true, compare, write_enabled: true },
            ..Default::default()
        };
        let f = if format == DepthFormat::D24 { "d24" } else { "d32f" };
        cases.push(case(
            &format!("{f}-factor{factor}-units{units}-{compare:?}").to_lowercase(),
            "polygon_offset",
            fb,
            EDGE_TOLERANCE,
            vec![
                clear_all([0.0; 4], 1.0, 0),
                pdraw(depth_tested(), persp, slope, vec![]),
                pdraw(state, persp, decal, vec![]),
            ],
        ));
    }
    cases
}

/// Blending: every equation × source factor, with every destination factor in its own column,
/// over four destination colours and four source colours per column.
fn blend_cases() -> Vec<Case> {
    let fb =
        FramebufferDescriptor { width: 64, height: 64, color: Some(ColorFormat::Rgba8), depth: None, stencil_bits: 0 };
    let p = pixels(64, 64);
    let destinations = [rgba(51, 102, 153, 0), rgba(255, 128, 0, 128), rgba(77, 77, 77, 255), rgba(204, 26, 230, 64)];
    let sources = [rgba(255, 255, 255, 255), rgba(128, 64, 32, 200), rgba(10, 200, 90, 30), rgba(0, 0, 0, 0)];
    let dst_factors: Vec<BlendFactor> =
        BlendFactor::ALL.into_iter().filter(|f| *f != BlendFactor::SrcAlphaSaturate).collect();
    let constant = rgba(51, 153, 255, 102);
    let build = |color: BlendComponent, alpha: Option<BlendComponent>| {
        let mut commands = vec![CaseCommand::Clear(ClearCommand { color: Some([0.0; 4]), ..Default::default() })];
        for (row, d) in destinations.iter().enumerate() {
            commands.push(draw(
                RenderState::default(),
                p,
                rect(0.0, row as f32 * 16.0, 64.0, row as f32 * 16.0 + 16.0, 0.0, *d),
            ));
        }
        for (col, dst_factor) in dst_factors.iter().enumerate() {
            let c = BlendComponent { dst_factor: *dst_factor, ..color };
            let state = RenderState {
                blend: BlendState { enabled: true, color: c, alpha: alpha.unwrap_or(c), constant },
                ..Default::default()
            };
            let mut verts = Vec::new();
            for cell in 0..16 {
                let s = sources[cell % 4];
                let y = cell as f32 * 4.0;
                verts.extend(rect(col as f32 * 4.0, y, col as f32 * 4.0 + 4.0, y + 4.0, 0.0, s));
            }
            commands.push(draw(state, p, verts));
        }
        commands
    };
    let mut cases = Vec::new();
    for equation in [BlendEquation::Add, BlendEquation::Subtract, BlendEquation::ReverseSubtract] {
        for src_factor in BlendFactor::ALL {
            let color = BlendComponent { src_factor, dst_factor: BlendFactor::Zero, equation };
            cases.push(case(
                &format!("{equation:?}-{src_factor:?}").to_lowercase(),
                "blend",
                fb,
                Tolerance::Exact,
                build(color, None),
            ));
        }
    }
    for equation in [BlendEquation::Min, BlendEquation::Max] {
        let color = BlendComponent { src_factor: BlendFactor::One, dst_factor: BlendFactor::One, equation };
        cases.push(case(&format!("{equation:?}").to_lowercase(), "blend", fb, Tolerance::Exact, build(color, None)));
    }
    // Separate alpha equations and factors.
    for (name, color, alpha) in [
        ("separate-over-additive-alpha", BlendComponent::OVER, BlendComponent::ADDITIVE),
        (
            "separate-add-revsub-alpha",
            BlendComponent {
                src_factor: BlendFactor::DstColor,
                dst_factor: BlendFactor::Zero,
                equation: BlendEquation::Add,
            },
            BlendComponent {
                src_factor: BlendFactor::One,
                dst_factor: BlendFactor::SrcAlpha,
                equation: BlendEquation::ReverseSubtract,
            },
        ),
        (
            "separate-max-alpha",
            BlendComponent {
                src_factor: BlendFactor::ConstantColor,
                dst_factor: BlendFactor::One,
                equation: BlendEquation::Subtract,
            },
            BlendComponent { src_factor: BlendFactor::One, dst_factor: BlendFactor::One, equation: BlendEquation::Max },
        ),
    ] {
        // The alpha component keeps its own destination factor in every column.
        cases.push(case(name, "blend", fb, Tolerance::Exact, build(color, Some(alpha))));
    }
    cases
}

/// The alpha test: every function against a reference equal to one of the cells' alphas.
fn alpha_test_cases() -> Vec<Case> {
    let fb = FramebufferDescriptor::rgba8_d24_s8(64, 64);
    let p = pixels(64, 64);
    let mut cases = Vec::new();
    for (k, compare) in CompareFunction::ALL.iter().enumerate() {
        let reference = [unorm(136), unorm(0), unorm(255), unorm(85)][k % 4];
        let state = RenderState {
            alpha_test: softgpu::AlphaTestState { enabled: true, compare: *compare, reference },
            ..depth_tested()
        };
        let mut verts = Vec::new();
        for cell in 0..16u32 {
            let a = (cell * 17) as u8;
            let (x, y) = ((cell % 4) as f32 * 16.0, (cell / 4) as f32 * 16.0);
            verts.extend(rect(x, y, x + 16.0, y + 16.0, 0.0, rgba(255, a, 255 - a, a)));
        }
        cases.push(case(
            &format!("{compare:?}-ref{:.3}", reference).to_lowercase(),
            "alpha_test",
            fb,
            Tolerance::Exact,
            vec![clear_all([0.0; 4], 1.0, 0), draw(state, p, verts)],
        ));
    }
    cases
}

/// Scissor on draws and clears; colour, depth and stencil write masks.
fn scissor_and_mask_cases() -> Vec<Case> {
    let fb = FramebufferDescriptor::rgba8_d24_s8(64, 64);
    let p = pixels(64, 64);
    let full = rect(0.0, 0.0, 64.0, 64.0, 0.0, rgba(200, 100, 50, 255));
    let mut cases = vec![
        case(
            "draw",
            "scissor",
            fb,
            Tolerance::Exact,
            vec![
                clear_all([0.0; 4], 1.0, 0),
                draw(RenderState { scissor: Some(Rect::new(5, 9, 30, 17)), ..Default::default() }, p, full.clone()),
            ],
        ),
        case(
            "clear",
            "scissor",
            fb,
            Tolerance::Exact,
            vec![
                clear_all(rgba(0, 0, 255, 255), 1.0, 3),
                CaseCommand::Clear(ClearCommand {
                    scissor: Some(Rect::new(10, 20, 40, 12)),
                    ..ClearCommand::all(rgba(255, 255, 0, 255), 0.25, 200)
                }),
            ],
        ),
        case(
            "outside-target",
            "scissor",
            fb,
            Tolerance::Exact,
            vec![
                clear_all([0.0; 4], 1.0, 0),
                draw(RenderState { scissor: Some(Rect::new(50, 50, 100, 100)), ..Default::default() }, p, full.clone()),
                draw(
                    RenderState { scissor: Some(Rect::new(-10, -10, 15, 20)), ..Default::default() },
                    p,
                    rect(0.0, 0.0, 64.0, 64.0, 0.0, rgba(0, 255, 0, 255)),
                ),
            ],
        ),
    ];
    for (name, mask) in [
        ("color-red-only", ColorMask { r: true, g: false, b: false, a: false }),
        ("color-green-alpha", ColorMask { r: false, g: true, b: false, a: true }),
        ("color-none", ColorMask::NONE),
    ] {
        cases.push(case(
            name,
            "masks",
            fb,
            Tolerance::Exact,
            vec![
                clear_all(rgba(20, 40, 60, 80), 1.0, 0),
                draw(RenderState { color_mask: mask, ..depth_tested() }, p, full.clone()),
            ],
        ));
    }
    cases.push(case(
        "clear-color-and-stencil-masks",
        "masks",
        fb,
        Tolerance::Exact,
        vec![
            clear_all(rgba(20, 40, 60, 80), 1.0, 0xff),
            CaseCommand::Clear(ClearCommand {
                color: Some(rgba(255, 255, 255, 255)),
                stencil: Some(0x0f),
                color_mask: ColorMask { r: false, g: true, b: true, a: false },
                stencil_write_mask: 0x3c,
                ..Default::default()
            }),
        ],
    ));
    cases
}

/// Per-vertex lighting on perspective spheres.
fn lighting_cases() -> Vec<Case> {
    let fb = FramebufferDescriptor::rgba8_d24_s8(128, 128);
    let projection = Mat4::perspective_rh_gl(40f32.to_radians(), 1.0, 1.0, 20.0).to_cols_array();
    let sphere = |slices: u32, stacks: u32| {
        let mut verts = Vec::new();
        let point = |k: u32, s: u32| {
            let phi = std::f32::consts::PI * k as f32 / stacks as f32;
            let theta = std::f32::consts::TAU * s as f32 / slices as f32;
            let n = Vec3::new(phi.sin() * theta.cos(), phi.cos(), -phi.sin() * theta.sin());
            (n, n * 1.2)
        };
        let mut indices = Vec::new();
        for k in 0..=stacks {
            for s in 0..=slices {
                let (n, p) = point(k, s);
                let c = rgba(200, (100 + 10 * k) as u8, (50 + 5 * s) as u8, 255);
                verts.push(CaseVertex {
                    position: [p.x, p.y, p.z, 1.0],
                    color: c,
                    normal: n.to_array(),
                    ..Default::default()
                });
            }
        }
        let row = slices + 1;
        for k in 0..stacks {
            for s in 0..slices {
                let a = k * row + s;
                let b = a + row;
                indices.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
            }
        }
        (verts, indices)
    };
    let (verts, indices) = sphere(24, 12);
    let modelview = (Mat4::from_translation(Vec3::new(0.0, 0.0, -5.0)) * Mat4::from_rotation_x(0.4)).to_cols_array();
    let white = Light {
        enabled: true,
        diffuse: [1.0; 4],
        specular: [1.0; 4],
        position: [0.5, 0.7, 1.0, 0.0],
        ..Default::default()
    };
    let shiny = Material {
        diffuse: [0.2, 0.5, 0.8, 1.0],
        specular: [0.9, 0.9, 0.9, 1.0],
        shininess: 24.0,
        ..Default::default()
    };
    let base = LightingState { enabled: true, lights: vec![white], front: shiny, ..Default::default() };
    let variants: Vec<(&str, LightingState, Vec<[f32; 4]>, CullMode)> = vec![
        ("directional-diffuse", LightingState { front: Material::default(), ..base.clone() }, vec![], CullMode::Back),
        ("directional-specular", base.clone(), vec![], CullMode::Back),
        ("local-viewer", LightingState { local_viewer: true, ..base.clone() }, vec![], CullMode::Back),
        (
            "point-attenuated",
            LightingState {
                lights: vec![Light {
                    position: [1.5, 1.0, -3.0, 1.0],
                    constant_attenuation: 0.5,
                    linear_attenuation: 0.3,
                    quadratic_attenuation: 0.1,
                    ..white
                }],
                ..base.clone()
            },
            vec![],
            CullMode::Back,
        ),
        (
            "spot",
            LightingState {
                lights: vec![Light {
                    position: [0.0, 2.0, -2.0, 1.0],
                    spot_direction: [0.0, -0.8, -0.6],
                    spot_cutoff: 25.0,
                    spot_exponent: 8.0,
                    ..white
                }],
                ..base.clone()
            },
            vec![],
            CullMode::Back,
        ),
        (
            "color-material-ambient-diffuse",
            LightingState {
                color_material: Some(ColorMaterial {
                    face: Face::FrontAndBack,
                    mode: ColorMaterialMode::AmbientAndDiffuse,
                }),
                ..base.clone()
            },
            vec![],
            CullMode::Back,
        ),
        (
            "color-material-emission",
            LightingState {
                color_material: Some(ColorMaterial { face: Face::Front, mode: ColorMaterialMode::Emission }),
                ..base.clone()
            },
            vec![],
            CullMode::Back,
        ),
        (
            "two-sided",
            LightingState {
                two_sided: true,
                back: Material { diffuse: [1.0, 0.5, 0.1, 1.0], ambient: [0.5, 0.2, 0.0, 1.0], ..Default::default() },
                ..base.clone()
            },
            vec![[0.0, -1.0, 0.3, -5.0 * 0.3]],
            CullMode::None,
        ),
        (
            "emission-and-scene-ambient",
            LightingState {
                model_ambient: [0.1, 0.3, 0.2, 1.0],
                front: Material { emission: [0.2, 0.0, 0.1, 1.0], ambient: [0.5, 0.5, 0.5, 1.0], ..shiny },
                ..base.clone()
            },
            vec![],
            CullMode::Back,
        ),
        (
            "four-lights",
            LightingState {
                lights: vec![
                    white,
                    Light { diffuse: [0.8, 0.2, 0.2, 1.0], position: [-2.0, 0.0, -3.0, 1.0], ..white },
                    Light {
                        diffuse: [0.1, 0.6, 0.2, 1.0],
                        specular: [0.0; 4],
                        position: [0.0, -1.0, 0.2, 0.0],
                        ..white
                    },
                    Light {
                        ambient: [0.1, 0.1, 0.3, 1.0],
                        diffuse: [0.2, 0.2, 0.9, 1.0],
                        position: [2.0, 2.0, -4.0, 1.0],
                        linear_attenuation: 0.5,
                        ..white
                    },
                ],
                ..base.clone()
            },
            vec![],
            CullMode::Back,
        ),
    ];
    let mut cases = Vec::new();
    for (name, lighting, clip_planes, cull) in variants {
        let state = RenderState { cull, ..depth_tested() };
        cases.push(case(
            name,
            "lighting",
            fb,
            EDGE_TOLERANCE,
            vec![
                clear_all(rgba(10, 10, 20, 255), 1.0, 0),
                CaseCommand::Draw(CaseDraw {
                    state,
                    modelview,
                    projection,
                    lighting,
                    clip_planes,
                    topology: Topology::TriangleList,
                    vertices: verts.clone(),
                    indices: Some(indices.clone()),
                    texture_units: Vec::new(),
                    ..Default::default()
                }),
            ],
        ));
    }
    // GL_NORMALIZE under a scaling modelview.
    let scaled = (Mat4::from_translation(Vec3::new(0.0, 0.0, -5.0)) * Mat4::from_scale(Vec3::new(1.3, 0.7, 1.0)))
        .to_cols_array();
    cases.push(case(
        "normalize-scaled",
        "lighting",
        fb,
        EDGE_TOLERANCE,
        vec![
            clear_all(rgba(10, 10, 20, 255), 1.0, 0),
            CaseCommand::Draw(CaseDraw {
                state: RenderState { cull: CullMode::Back, ..depth_tested() },
                modelview: scaled,
                projection,
                lighting: LightingState { normalize: true, ..base },
                clip_planes: vec![],
                topology: Topology::TriangleList,
                vertices: verts,
                indices: Some(indices),
                texture_units: Vec::new(),
                ..Default::default()
            }),
        ],
    ));
    cases
}

/// A random case for the live differential test: random state and triangles, drawn from `seed`.
pub fn random_case(seed: u64) -> Case {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let fb = FramebufferDescriptor::rgba8_d24_s8(64, 64);
    let p = pixels(64, 64);
    let mut commands = vec![clear_all(rgba(rng.gen(), rng.gen(), rng.gen(), rng.gen()), 1.0, rng.gen_range(0..4))];
    let pick = |rng: &mut ChaCha8Rng| {
        let mut s = RenderState::default();
        s.depth.test_enabled = rng.gen_bool(0.7);
        s.depth.compare = CompareFunction::ALL[rng.gen_range(0..8)];
        s.depth.write_enabled = rng.gen_bool(0.7);
        if rng.gen_bool(0.5) {
            let face = |rng: &mut ChaCha8Rng| StencilFaceState {
                compare: CompareFunction::ALL[rng.gen_range(0..8)],
                reference: rng.gen_range(0..4),
                read_mask: [0xff, 0x01, 0x03][rng.gen_range(0..3)],
                write_mask: [0xff, 0x01, 0x06][rng.gen_range(0..3)],
                fail_op: StencilOperation::ALL[rng.gen_range(0..8)],
                depth_fail_op: StencilOperation::ALL[rng.gen_range(0..8)],
                pass_op: StencilOperation::ALL[rng.gen_range(0..8)],
            };
            s.stencil = StencilState { enabled: true, front: face(rng), back: face(rng) };
        }
        if rng.gen_bool(0.5) {
            let comp = |rng: &mut ChaCha8Rng| BlendComponent {
                src_factor: BlendFactor::ALL[rng.gen_range(0..15)],
                dst_factor: BlendFactor::ALL[rng.gen_range(0..14)],
                equation: BlendEquation::ALL[rng.gen_range(0..5)],
            };
            s.blend = BlendState {
                enabled: true,
                color: comp(rng),
                alpha: comp(rng),
                constant: rgba(rng.gen(), rng.gen(), rng.gen(), rng.gen()),
            };
        }
        s.cull = [CullMode::None, CullMode::Back, CullMode::Front][rng.gen_range(0..3)];
        s.shade_model = if rng.gen_bool(0.5) { ShadeModel::Flat } else { ShadeModel::Smooth };
        if rng.gen_bool(0.2) {
            s.scissor =
                Some(Rect::new(rng.gen_range(0..40), rng.gen_range(0..40), rng.gen_range(1..40), rng.gen_range(1..40)));
        }
        s
    };
    for _ in 0..rng.gen_range(1..5) {
        let state = pick(&mut rng);
        let mut verts = Vec::new();
        for _ in 0..rng.gen_range(1..6) * 3 {
            // Vertices on the 1/16 pixel grid at one of four depths, constant colour per draw.
            let x = rng.gen_range(-64..64 * 16 + 64) as f32 / 16.0;
            let y = rng.gen_range(-64..64 * 16 + 64) as f32 / 16.0;
            verts.push(v(x, y, 0.0, [0.0; 4]));
        }
        let z = [0.5f32, 0.0, -0.5, 0.25][rng.gen_range(0..4)];
        let color = rgba(rng.gen(), rng.gen(), rng.gen(), rng.gen());
        for vtx in &mut verts {
            vtx.position[2] = z;
            vtx.color = color;
        }
        commands.push(draw(state, p, verts));
    }
    case(&format!("seed-{seed}"), "random", fb, Tolerance::Exact, commands)
}
