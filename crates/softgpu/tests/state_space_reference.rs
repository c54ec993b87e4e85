//! Stencil, blend and colour-mask state spaces checked exhaustively against a GL 2.1 model.

// The reference below shares no code with the pipeline: it is written from glspec21 sections
// 4.1.5 (stencil test), 4.1.6 (depth test), 4.1.8 (blending, Tables 4.1 and 4.2), 4.2.2 (masks),
// 2.14.9 (float to fixed-point conversion) and EXT_stencil_wrap. The pipeline is driven only
// through its rendering API (Framebuffer, Renderer, Commands) and read back with `read_*`.

use glam::{Mat4, Vec4};
use softgpu::*;

// ------------------------------------------------------------------------------------------------
// Deterministic pseudo-random numbers (SplitMix64).
// ------------------------------------------------------------------------------------------------

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }

    fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[self.below(items.len() as u64) as usize]
    }

    /// A unorm8 channel, biased towards the edge cases of the blend arithmetic.
    fn unorm8(&mut self) -> u8 {
        const SPECIAL: [u8; 12] = [0, 255, 1, 254, 127, 128, 64, 192, 2, 253, 85, 170];
        if self.below(2) == 0 {
            self.pick(&SPECIAL)
        } else {
            self.below(256) as u8
        }
    }

    fn unorm8_color(&mut self) -> [u8; 4] {
        [self.unorm8(), self.unorm8(), self.unorm8(), self.unorm8()]
    }

    /// An unclamped float channel for float targets.
    fn float(&mut self) -> f32 {
        const SPECIAL: [f32; 12] = [0.0, 1.0, 2.5, -0.5, 0.25, -2.0, 1.75, 0.5, 3.0, -0.125, 0.75, -1.0];
        if self.below(2) == 0 {
            self.pick(&SPECIAL)
        } else {
            (self.below(1 << 24) as f32 / (1 << 24) as f32) * 7.0 - 3.0
        }
    }

    fn float_color(&mut self) -> [f32; 4] {
        [self.float(), self.float(), self.float(), self.float()]
    }
}

// ------------------------------------------------------------------------------------------------
// The reference model. Nothing here calls into softgpu; only its plain-data state types are read.
// ------------------------------------------------------------------------------------------------

/// `a FUNC b` (4.1.5: "passes ... if the masked reference value is less than ... the masked stored
/// value").
fn ref_compare(func: CompareFunction, a: u64, b: u64) -> bool {
    match func {
        CompareFunction::Never => false,
        CompareFunction::Always => true,
        CompareFunction::Less => a < b,
        CompareFunction::LessEqual => a <= b,
        CompareFunction::Equal => a == b,
        CompareFunction::GreaterEqual => a >= b,
        CompareFunction::Greater => a > b,
        CompareFunction::NotEqual => a != b,
    }
}

/// The largest value of an s-bit stencil buffer ("the maximum representable value").
fn ref_stencil_max(bits: u32) -> u64 {
    (1u64 << bits) - 1
}

/// The s least significant bits of a mask.
fn ref_low_bits(mask: u32, bits: u32) -> u64 {
    u64::from(mask) % (1u64 << bits)
}

/// The value a stencil action produces, before the write mask (4.1.5, EXT_stencil_wrap).
fn ref_stencil_action(op: StencilOperation, stored: u64, reference: u64, bits: u32) -> u64 {
    let max = ref_stencil_max(bits);
    let modulus = max + 1;
    match op {
        StencilOperation::Keep => stored,
        StencilOperation::Zero => 0,
        StencilOperation::Replace => reference,
        StencilOperation::IncrementClamp => {
            if stored == max {
                max
            } else {
                stored + 1
            }
        }
        StencilOperation::DecrementClamp => {
            if stored == 0 {
                0
            } else {
                stored - 1
            }
        }
        // Complementing every one of the s bits of an unsigned s-bit number is max − value.
        StencilOperation::Invert => max - stored,
        StencilOperation::IncrementWrap => (stored + 1) % modulus,
        StencilOperation::DecrementWrap => (stored + modulus - 1) % modulus,
    }
}

/// What one fragment does to the stencil buffer. `depth_passes` is `None` with the depth test
/// disabled (then the stencil is "modified as if the depth buffer test passed", 4.1.6). Returns
/// the new stored value and whether the fragment survives both tests.
fn ref_stencil_fragment(face: &StencilFaceState, stored: u64, bits: u32, depth_passes: Option<bool>) -> (u64, bool) {
    let max = ref_stencil_max(bits);
    let reference = u64::from(face.reference).min(max);
    let read_mask = ref_low_bits(face.read_mask, bits);
    let write_mask = ref_low_bits(face.write_mask, bits);
    let (op, survives) = if !ref_compare(face.compare, reference & read_mask, stored & read_mask) {
        (face.fail_op, false)
    } else if depth_passes == Some(false) {
        (face.depth_fail_op, false)
    } else {
        (face.pass_op, true)
    };
    let value = ref_stencil_action(op, stored, reference, bits);
    // 4.2.2: where the mask has a 1 the bit is written, where it has a 0 it is not.
    let mut out = 0u64;
    for bit in 0..bits {
        let b = 1u64 << bit;
        out |= if write_mask & b != 0 { value & b } else { stored & b };
    }
    (out, survives)
}

/// A weighting factor of Table 4.2 for channel `ch` (3 = alpha).
fn ref_factor(f: BlendFactor, ch: usize, s: [f64; 4], d: [f64; 4], c: [f64; 4]) -> f64 {
    match f {
        BlendFactor::Zero => 0.0,
        BlendFactor::One => 1.0,
        BlendFactor::SrcColor => s[ch],
        BlendFactor::OneMinusSrcColor => 1.0 - s[ch],
        BlendFactor::DstColor => d[ch],
        BlendFactor::OneMinusDstColor => 1.0 - d[ch],
        BlendFactor::SrcAlpha => s[3],
        BlendFactor::OneMinusSrcAlpha => 1.0 - s[3],
        BlendFactor::DstAlpha => d[3],
        BlendFactor::OneMinusDstAlpha => 1.0 - d[3],
        BlendFactor::ConstantColor => c[ch],
        BlendFactor::OneMinusConstantColor => 1.0 - c[ch],
        BlendFactor::ConstantAlpha => c[3],
        BlendFactor::OneMinusConstantAlpha => 1.0 - c[3],
        BlendFactor::SrcAlphaSaturate => {
            if ch == 3 {
                1.0
            } else {
                let f = 1.0 - d[3];
                if s[3] < f {
                    s[3]
                } else {
                    f
                }
            }
        }
    }
}

/// Table 4.1 on already weighted terms (`ws = Cs·S`, `wd = Cd·D`) or the raw colours for MIN/MAX.
fn ref_equation(eq: BlendEquation, cs: f64, cd: f64, ws: f64, wd: f64) -> f64 {
    match eq {
        BlendEquation::Add => ws + wd,
        BlendEquation::Subtract => ws - wd,
        BlendEquation::ReverseSubtract => wd - ws,
        BlendEquation::Min => {
            if cs < cd {
                cs
            } else {
                cd
            }
        }
        BlendEquation::Max => {
            if cs > cd {
                cs
            } else {
                cd
            }
        }
    }
}

fn component_of(state: &BlendState, ch: usize) -> BlendComponent {
    if ch == 3 {
        state.alpha
    } else {
        state.color
    }
}

/// 4.1.8 in f64, nothing clamped: the float-target reference. Returns the result per channel and
/// the magnitude |Cs·S| + |Cd·D| of its terms (for the relative tolerance).
fn ref_blend_float(state: &BlendState, s: [f64; 4], d: [f64; 4]) -> ([f64; 4], [f64; 4]) {
    let c = state.constant.map(f64::from);
    let mut out = [0.0; 4];
    let mut scale = [0.0; 4];
    for ch in 0..4 {
        let comp = component_of(state, ch);
        let ws = s[ch] * ref_factor(comp.src_factor, ch, s, d, c);
        let wd = d[ch] * ref_factor(comp.dst_factor, ch, s, d, c);
        out[ch] = ref_equation(comp.equation, s[ch], d[ch], ws, wd);
        // MIN and MAX select an input: they must be exact.
        scale[ch] = match comp.equation {
            BlendEquation::Min | BlendEquation::Max => 0.0,
            _ => ws.abs() + wd.abs(),
        };
    }
    (out, scale)
}

/// The fixed-point value k of a unorm8 component as the float k / 255 (2.14.9).
fn ref_unorm_to_float(k: u8) -> f64 {
    f64::from(k) / 255.0
}

/// Float to unorm8 (2.14.9): clamp to [0, 1], then the nearest of the values k / 255.
fn ref_float_to_unorm(c: f64) -> u8 {
    let c = c.clamp(0.0, 1.0);
    (c * 255.0).round() as u8
}

/// Blending on an RGBA8 target in pure f64 (4.1.8): the result of each channel clamped to
/// [0, 1], in units of 1/255 and not yet rounded.
fn ref_blend_unorm8_float(state: &BlendState, src: [u8; 4], dst: [u8; 4]) -> [f64; 4] {
    let s = src.map(ref_unorm_to_float);
    let d = dst.map(ref_unorm_to_float);
    let constant = BlendState { constant: state.constant.map(|k| k.clamp(0.0, 1.0)), ..*state };
    let (out, _) = ref_blend_float(&constant, s, d);
    out.map(|v| v.clamp(0.0, 1.0) * 255.0)
}

/// Blending on an RGBA8 target in "unorm8 arithmetic": the same formulas with each weighted term
/// Cs·S and Cd·D converted to fixed point on its own (2.14.9), then combined and clamped.
fn ref_blend_unorm8_exact(state: &BlendState, src: [u8; 4], dst: [u8; 4]) -> [u8; 4] {
    let s = src.map(ref_unorm_to_float);
    let d = dst.map(ref_unorm_to_float);
    let k = state.constant.map(|c| ref_float_to_unorm(f64::from(c)));
    let c = k.map(ref_unorm_to_float);
    let mut out = [0u8; 4];
    for ch in 0..4 {
        let comp = component_of(state, ch);
        // Every factor of Table 4.2 is itself a unorm8 value j / 255 here.
        let fs = (ref_factor(comp.src_factor, ch, s, d, c) * 255.0).round();
        let fd = (ref_factor(comp.dst_factor, ch, s, d, c) * 255.0).round();
        let ws = (f64::from(src[ch]) * fs / 255.0).round();
        let wd = (f64::from(dst[ch]) * fd / 255.0).round();
        let v = ref_equation(comp.equation, f64::from(src[ch]), f64::from(dst[ch]), ws, wd);
        out[ch] = v.clamp(0.0, 255.0) as u8;
    }
    out
}

fn ref_mask(mask: ColorMask, ch: usize) -> bool {
    match ch {
        0 => mask.r,
        1 => mask.g,
        2 => mask.b,
        _ => mask.a,
    }
}

// ------------------------------------------------------------------------------------------------
// Driving the pipeline.
// ------------------------------------------------------------------------------------------------

fn ortho(width: u32, height: u32) -> Mat4 {
    Mat4::orthographic_rh_gl(0.0, width as f32, 0.0, height as f32, -1.0, 1.0)
}

/// A vertex program that passes the colour through unclamped, for float targets (the
/// fixed-function stage clamps colours to [0, 1] with lighting off).
struct UnclampedColor {
    clip_from_object: Mat4,
}

impl VertexProgram for UnclampedColor {
    fn layout(&self) -> VaryingLayout {
        VaryingLayout { count: 4, color_components: 4, back_colors: None, clip_distances: 0 }
    }

    fn shade(&self, attributes: &VertexAttributes, index: usize, out: &mut ShadedVertex) {
        out.clip = (self.clip_from_object * Vec4::from_array(attributes.positions[index])).to_array();
        out.varyings[..4].copy_from_slice(&attributes.colors.get(index));
    }
}

/// The fixed colour stage as a program that declares it may discard (it never does): depth and
/// stencil then run after the fragment stage instead of before it.
struct LateTests;

impl FragmentProgram for LateTests {
    fn varyings_read(&self) -> usize {
        4
    }

    fn may_discard(&self) -> bool {
        true
    }

    fn shade(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        for ch in 0..4 {
            out.color[ch] = stamp.varyings[ch];
        }
    }
}

/// Axis-aligned rectangles as independent triangles, every vertex of a rectangle one colour.
#[derive(Default)]
struct Rects {
    positions: Vec<[f32; 4]>,
    colors: Vec<[f32; 4]>,
}

impl Rects {
    /// Adds the rectangle [x0, x1] × [y0, y1] as two triangles wound counter-clockwise (in window
    /// coordinates, y up) or clockwise; returns its range of vertex indices.
    fn push(&mut self, x0: u32, y0: u32, x1: u32, y1: u32, color: [f32; 4], ccw: bool) -> [u32; 2] {
        let first = self.positions.len() as u32;
        let p = |x: u32, y: u32| [x as f32, y as f32, 0.0, 1.0];
        let (a, b, c, d) = (p(x0, y0), p(x1, y0), p(x1, y1), p(x0, y1));
        let corners = if ccw { [a, b, c, a, c, d] } else { [a, c, b, a, d, c] };
        self.positions.extend_from_slice(&corners);
        self.colors.extend_from_slice(&[color; 6]);
        [first, first + 6]
    }

    fn into_attributes(self) -> (VertexAttributes, Vec<u32>) {
        let n = self.positions.len() as u32;
        let mut attributes = VertexAttributes::from_positions(self.positions);
        attributes.colors = Attribute::PerVertex(self.colors);
        (attributes, (0..n).collect())
    }
}

fn draw<'a>(
    state: RenderState,
    program: &'a dyn VertexProgram,
    fragment: FragmentStage<'a>,
    attributes: &'a VertexAttributes,
    indices: &'a [u32],
) -> Command<'a> {
    Command::Draw(Draw {
        state,
        vertex_program: program,
        fragment,
        attributes,
        topology: Topology::TriangleList,
        indices: Some(indices),
    })
}

/// Counts mismatches and keeps the first few descriptions.
#[derive(Default)]
struct Mismatches {
    count: usize,
    first: Vec<String>,
}

impl Mismatches {
    fn push(&mut self, describe: impl FnOnce() -> String) {
        self.count += 1;
        if self.first.len() < 30 {
            self.first.push(describe());
        }
    }

    fn assert_none(&self, what: &str, checked: usize) {
        assert!(
            self.count == 0,
            "{what}: {} of {checked} values disagree with the reference; the first:\n{}",
            self.count,
            self.first.join("\n")
        );
    }
}

// ------------------------------------------------------------------------------------------------
// Stencil.
// ------------------------------------------------------------------------------------------------

/// Stored stencil values per render; column x holds `stored[x % 16]`.
const STORED_VALUES: u32 = 16;
/// Columns 0..16 pass the depth test, columns 16..32 fail it (when it is enabled).
const STENCIL_COLUMNS: u32 = 2 * STORED_VALUES;
/// The window depth of every stencil-test rectangle: object z 0 is window z 0.5.
const STENCIL_DRAW_DEPTH: f64 = 0.5;

#[derive(Clone, Copy, Debug)]
struct StencilVariant {
    reference: u32,
    read_mask: u32,
    write_mask: u32,
    depth_test: bool,
    late_tests: bool,
}

fn stencil_variants(bits: u32, rng: &mut Rng) -> Vec<StencilVariant> {
    let max = ref_stencil_max(bits) as u32;
    // A bit the buffer does not have (none at 32 bits).
    let above = if bits < 32 { 1u32 << bits } else { 0 };
    let v = |reference, read_mask, write_mask, depth_test, late_tests| StencilVariant {
        reference,
        read_mask,
        write_mask,
        depth_test,
        late_tests,
    };
    vec![
        v(0, u32::MAX, u32::MAX, true, false),
        v(1, max, max, true, true),
        v(max / 2 + 1, 0xA5A5_A5A5 | above, 0x5A5A_5A5A | above, true, false),
        v(u32::MAX, 0xFFFF_FFFE, 0xF0F0_F0F1, true, true),
        v(max.saturating_sub(1), 0, 0, true, false),
        v(above | 3, u32::MAX, u32::MAX, false, false),
        v(rng.next() as u32, rng.next() as u32, rng.next() as u32, false, true),
        v(rng.next() as u32 & max, rng.next() as u32 | above, rng.next() as u32 | above, true, false),
    ]
}

fn stored_values(bits: u32, variant: &StencilVariant, rng: &mut Rng) -> [u64; 16] {
    let max = ref_stencil_max(bits);
    let r = u64::from(variant.reference).min(max);
    let rm = ref_low_bits(variant.read_mask, bits);
    let wrap = |v: u64| v % (max + 1);
    [
        0,
        1,
        2,
        max,
        max + max,
        max / 2,
        max / 2 + 1,
        r,
        r + max,
        r + 1,
        r & rm,
        (r & rm) ^ 1,
        rng.next(),
        rng.next(),
        rng.next(),
        rng.next(),
    ]
    .map(wrap)
}

/// One render of a 32 × 4096 target: row `func·512 + fail·64 + zfail·8 + zpass` is drawn with
/// that combination of compare function and the three operations, over 16 stored stencil values
/// that each meet a passing and a failing depth test. Returns (pixels checked, mismatches).
fn stencil_render(bits: u32, variant: &StencilVariant, stored: &[u64; 16]) -> (usize, Mismatches) {
    const OPS: usize = 8;
    let rows = (8 * OPS * OPS * OPS) as u32;
    let (w, h) = (STENCIL_COLUMNS, rows);
    let mut fb = Framebuffer::new(FramebufferDescriptor {
        width: w,
        height: h,
        color: Some(ColorFormat::Rgba8),
        depth: Some(DepthFormat::D24),
        stencil_bits: bits,
    })
    .unwrap();

    let mut rects = Rects::default();
    let ranges: Vec<[u32; 2]> = (0..rows).map(|y| rects.push(0, y, w, y + 1, [1.0; 4], true)).collect();
    let (attributes, indices) = rects.into_attributes();
    let program = FixedFunction::new(Mat4::IDENTITY, ortho(w, h));
    let late = LateTests;
    let fragment = if variant.late_tests { FragmentStage::Program(&late) } else { FragmentStage::Color };

    let mut commands = vec![
        Command::Clear(ClearCommand::all([0.0; 4], 1.0, 0)),
        Command::Clear(ClearCommand {
            depth: Some(0.0),
            scissor: Some(Rect::new(STORED_VALUES as i32, 0, STORED_VALUES, h)),
            ..Default::default()
        }),
    ];
    for x in 0..w {
        commands.push(Command::Clear(ClearCommand {
            stencil: Some(stored[(x % STORED_VALUES) as usize] as u32),
            scissor: Some(Rect::new(x as i32, 0, 1, h)),
            ..Default::default()
        }));
    }
    let face_of_row = |y: u32| {
        let y = y as usize;
        StencilFaceState {
            compare: CompareFunction::ALL[y / (OPS * OPS * OPS)],
            reference: variant.reference,
            read_mask: variant.read_mask,
            write_mask: variant.write_mask,
            fail_op: StencilOperation::ALL[(y / (OPS * OPS)) % OPS],
            depth_fail_op: StencilOperation::ALL[(y / OPS) % OPS],
            pass_op: StencilOperation::ALL[y % OPS],
        }
    };
    for (y, range) in ranges.iter().enumerate() {
        let state = RenderState {
            stencil: StencilState::both(face_of_row(y as u32)),
            depth: DepthState { test_enabled: variant.depth_test, compare: CompareFunction::Less, write_enabled: true },
            ..Default::default()
        };
        commands.push(draw(state, &program, fragment, &attributes, &indices[range[0] as usize..range[1] as usize]));
    }
    Renderer::new(1).unwrap().render(&mut fb, &commands).unwrap();

    let stencil = fb.read_stencil_bottom_up().unwrap();
    let depth = fb.read_depth_bottom_up().unwrap();
    let color = fb.read_rgba_f32_bottom_up().unwrap();
    let mut bad = Mismatches::default();
    for y in 0..h {
        let face = face_of_row(y);
        for x in 0..w {
            let i = (y * w + x) as usize;
            let old = stored[(x % STORED_VALUES) as usize];
            let depth_before = if x < STORED_VALUES { 1.0 } else { 0.0 };
            let depth_passes = variant.depth_test.then_some(STENCIL_DRAW_DEPTH < depth_before);
            let (want, survives) = ref_stencil_fragment(&face, old, bits, depth_passes);
            let got = u64::from(stencil[i]);
            let want_depth = if survives && variant.depth_test { STENCIL_DRAW_DEPTH } else { depth_before };
            let want_color = if survives { 1.0 } else { 0.0 };
            if got != want || (depth[i] - want_depth).abs() > 1e-6 || color[i] != [want_color; 4] {
                bad.push(|| {
                    format!(
                        "s={bits} {variant:?} func={:?} ops=({:?}, {:?}, {:?}) stored={old} \
                         depth_passes={depth_passes:?}: stencil {got} (want {want}), depth {} \
                         (want {want_depth}), colour {:?} (want {want_color}) at ({x}, {y})",
                        face.compare, face.fail_op, face.depth_fail_op, face.pass_op, depth[i], color[i]
                    )
                });
            }
        }
    }
    ((w * h) as usize, bad)
}

#[test]
fn stencil_every_op_func_mask_and_depth() {
    let mut rng = Rng(0x5EED_0001);
    let mut checked = 0;
    let mut combos = 0;
    let mut bad = Mismatches::default();
    for bits in [1, 8, 16, 32] {
        for variant in stencil_variants(bits, &mut rng) {
            let stored = stored_values(bits, &variant, &mut rng);
            let (n, b) = stencil_render(bits, &variant, &stored);
            checked += n;
            combos += 8 * 8 * 8 * 8;
            bad.count += b.count;
            bad.first.extend(b.first);
            bad.first.truncate(30);
        }
    }
    println!("stencil: {combos} (func, fail, zfail, zpass, ref/mask variant, bits) combinations, {checked} pixels");
    bad.assert_none("stencil", checked);
}

/// A random face state; two of these for front and back almost always differ.
fn random_face(rng: &mut Rng, bits: u32) -> StencilFaceState {
    let max = ref_stencil_max(bits) as u32;
    let masks = [u32::MAX, max, 0x0F, 0xF0, 0x3C, 0, 1, 0x80];
    StencilFaceState {
        compare: rng.pick(&CompareFunction::ALL),
        reference: if rng.below(2) == 0 {
            rng.below(u64::from(max) + 1) as u32
        } else {
            rng.pick(&[0, 1, max, max - 1, u32::MAX, 0x80])
        },
        read_mask: rng.pick(&masks),
        write_mask: rng.pick(&masks),
        fail_op: rng.pick(&StencilOperation::ALL),
        depth_fail_op: rng.pick(&StencilOperation::ALL),
        pass_op: rng.pick(&StencilOperation::ALL),
    }
}

#[test]
fn stencil_two_sided() {
    const BITS: u32 = 8;
    const DRAWS: u32 = 256;
    const ROWS_PER_DRAW: u32 = 4;
    let mut rng = Rng(0x5EED_0002);
    let (w, h) = (STENCIL_COLUMNS, DRAWS * ROWS_PER_DRAW);
    let mut checked = 0;
    let mut sensitive = 0;
    let mut bad = Mismatches::default();
    for front_face in [FrontFace::CounterClockwise, FrontFace::Clockwise] {
        for late_tests in [false, true] {
            let stored: Vec<u64> = (0..w).map(|_| rng.below(256)).collect();
            let faces: Vec<(StencilFaceState, StencilFaceState)> =
                (0..DRAWS).map(|_| (random_face(&mut rng, BITS), random_face(&mut rng, BITS))).collect();
            // Every draw holds both windings: rows 0 and 1 of each draw are CCW and CW.
            let ccw: Vec<bool> = (0..h)
                .map(|y| match y % ROWS_PER_DRAW {
                    0 => true,
                    1 => false,
                    _ => rng.below(2) == 0,
                })
                .collect();
            let mut rects = Rects::default();
            for (y, &ccw) in ccw.iter().enumerate() {
                rects.push(0, y as u32, w, y as u32 + 1, [1.0; 4], ccw);
            }
            let (attributes, indices) = rects.into_attributes();
            let program = FixedFunction::new(Mat4::IDENTITY, ortho(w, h));
            let late = LateTests;
            let fragment = if late_tests { FragmentStage::Program(&late) } else { FragmentStage::Color };
            let mut fb = Framebuffer::new(FramebufferDescriptor::rgba8_d24_s8(w, h)).unwrap();
            let mut commands = vec![
                Command::Clear(ClearCommand::all([0.0; 4], 1.0, 0)),
                Command::Clear(ClearCommand {
                    depth: Some(0.0),
                    scissor: Some(Rect::new(STORED_VALUES as i32, 0, STORED_VALUES, h)),
                    ..Default::default()
                }),
            ];
            for (x, &value) in stored.iter().enumerate() {
                commands.push(Command::Clear(ClearCommand {
                    stencil: Some(value as u32),
                    scissor: Some(Rect::new(x as i32, 0, 1, h)),
                    ..Default::default()
                }));
            }
            let per_draw = (6 * ROWS_PER_DRAW) as usize;
            for (d, &(front, back)) in faces.iter().enumerate() {
                let state = RenderState {
                    front_face,
                    stencil: StencilState { enabled: true, front, back },
                    depth: DepthState { test_enabled: true, compare: CompareFunction::Less, write_enabled: true },
                    ..Default::default()
                };
                let range = &indices[d * per_draw..(d + 1) * per_draw];
                commands.push(draw(state, &program, fragment, &attributes, range));
            }
            Renderer::new(1).unwrap().render(&mut fb, &commands).unwrap();

            let stencil = fb.read_stencil_bottom_up().unwrap();
            let color = fb.read_rgba_f32_bottom_up().unwrap();
            for y in 0..h {
                let (front, back) = faces[(y / ROWS_PER_DRAW) as usize];
                // Window y points up, so a CCW rectangle in object space is CCW on screen.
                let front_facing = ccw[y as usize] == (front_face == FrontFace::CounterClockwise);
                let (face, other) = if front_facing { (front, back) } else { (back, front) };
                for x in 0..w {
                    let i = (y * w + x) as usize;
                    let old = stored[x as usize];
                    let depth_passes = Some(x < STORED_VALUES);
                    let (want, survives) = ref_stencil_fragment(&face, old, BITS, depth_passes);
                    let wrong_face = ref_stencil_fragment(&other, old, BITS, depth_passes);
                    sensitive += usize::from(wrong_face != (want, survives));
                    let want_color = if survives { 1.0 } else { 0.0 };
                    checked += 1;
                    let got = u64::from(stencil[i]);
                    if got != want || color[i] != [want_color; 4] {
                        bad.push(|| {
                            format!(
                                "{front_face:?} late={late_tests} front_facing={front_facing} \
                                 face={face:?} stored={old} depth_passes={depth_passes:?}: \
                                 stencil {got} (want {want}), colour {:?} (want {want_color}) \
                                 at ({x}, {y})",
                                color[i]
                            )
                        });
                    }
                }
            }
        }
    }
    println!("two-sided stencil: {checked} pixels, {sensitive} of them would differ with the other face");
    assert!(sensitive > checked / 4, "the test barely distinguishes the faces");
    bad.assert_none("two-sided stencil", checked);
}

// ------------------------------------------------------------------------------------------------
// Blending and colour masks.
// ------------------------------------------------------------------------------------------------

/// A region is 16 × 16 pixels: pixel (col, row) blends `src[row]` onto `dst[col]`.
const REGION: u32 = 16;
/// Every (src factor, dst factor, equation).
const COMPONENT_COMBOS: usize = 15 * 15 * 5;

fn component(index: usize) -> BlendComponent {
    BlendComponent {
        src_factor: BlendFactor::ALL[index % 15],
        dst_factor: BlendFactor::ALL[(index / 15) % 15],
        equation: BlendEquation::ALL[index / 225],
    }
}

/// The alpha combination paired with colour combination `index`: a permutation of all 1125
/// without fixed points (7i + 13 ≡ i has no solution mod 1125).
fn alpha_component(index: usize) -> BlendComponent {
    component((7 * index + 13) % COMPONENT_COMBOS)
}

struct Region {
    state: BlendState,
    mask: ColorMask,
    src: [[f32; 4]; REGION as usize],
    dst: [[f32; 4]; REGION as usize],
}

/// Renders every region: the destination colours drawn first without blending (one column strip
/// per colour), then one draw per region with its blend state and mask (one row per source
/// colour), all flat shaded.
fn render_regions(format: ColorFormat, across: u32, regions: &[Region]) -> Framebuffer {
    let down = (regions.len() as u32).div_ceil(across);
    let (w, h) = (across * REGION, down * REGION);
    let mut fb = Framebuffer::new(FramebufferDescriptor {
        width: w,
        height: h,
        color: Some(format),
        depth: None,
        stencil_bits: 0,
    })
    .unwrap();
    let fixed = FixedFunction::new(Mat4::IDENTITY, ortho(w, h));
    let unclamped = UnclampedColor { clip_from_object: ortho(w, h) };
    let program: &dyn VertexProgram = match format {
        ColorFormat::Rgba8 => &fixed,
        ColorFormat::Rgba32F => &unclamped,
    };
    let mut rects = Rects::default();
    for (i, r) in regions.iter().enumerate() {
        let (x0, y0) = region_origin(i, across);
        for (col, &c) in r.dst.iter().enumerate() {
            let x = x0 + col as u32;
            rects.push(x, y0, x + 1, y0 + REGION, c, true);
        }
    }
    let prefill_end = rects.positions.len();
    let mut ranges = Vec::new();
    for (i, r) in regions.iter().enumerate() {
        let (x0, y0) = region_origin(i, across);
        let first = rects.positions.len();
        for (row, &c) in r.src.iter().enumerate() {
            let y = y0 + row as u32;
            rects.push(x0, y, x0 + REGION, y + 1, c, row % 2 == 0);
        }
        ranges.push(first..rects.positions.len());
    }
    let (attributes, indices) = rects.into_attributes();
    let flat = RenderState { shade_model: ShadeModel::Flat, ..Default::default() };
    let mut commands = vec![
        Command::Clear(ClearCommand { color: Some([0.0; 4]), ..Default::default() }),
        draw(flat, program, FragmentStage::Color, &attributes, &indices[..prefill_end]),
    ];
    for (r, range) in regions.iter().zip(ranges) {
        let state = RenderState { blend: r.state, color_mask: r.mask, ..flat };
        commands.push(draw(state, program, FragmentStage::Color, &attributes, &indices[range]));
    }
    Renderer::new(1).unwrap().render(&mut fb, &commands).unwrap();
    fb
}

fn region_origin(i: usize, across: u32) -> (u32, u32) {
    ((i as u32 % across) * REGION, (i as u32 / across) * REGION)
}

/// Visits every pixel of every region with (region, src, dst, x, y).
fn for_each_pixel(regions: &[Region], across: u32, mut f: impl FnMut(&Region, [f32; 4], [f32; 4], u32, u32)) {
    for (i, r) in regions.iter().enumerate() {
        let (x0, y0) = region_origin(i, across);
        for (row, &src) in r.src.iter().enumerate() {
            for (col, &dst) in r.dst.iter().enumerate() {
                f(r, src, dst, x0 + col as u32, y0 + row as u32);
            }
        }
    }
}

fn unorm8_as_f32(c: [u8; 4]) -> [f32; 4] {
    c.map(|k| k as f32 / 255.0)
}

/// The unorm8 value of a colour made by [`unorm8_as_f32`].
fn unorm8_of(c: [f32; 4]) -> [u8; 4] {
    c.map(|v| ref_float_to_unorm(f64::from(v)))
}

fn unorm8_regions(rng: &mut Rng, states: &[(BlendState, ColorMask)]) -> Vec<Region> {
    states
        .iter()
        .map(|&(state, mask)| Region {
            state,
            mask,
            src: std::array::from_fn(|_| unorm8_as_f32(rng.unorm8_color())),
            dst: std::array::from_fn(|_| unorm8_as_f32(rng.unorm8_color())),
        })
        .collect()
}

fn float_regions(rng: &mut Rng, states: &[(BlendState, ColorMask)]) -> Vec<Region> {
    states
        .iter()
        .map(|&(state, mask)| Region {
            state,
            mask,
            src: std::array::from_fn(|_| rng.float_color()),
            dst: std::array::from_fn(|_| rng.float_color()),
        })
        .collect()
}

/// Every colour combination, each with a different alpha combination and its own constant.
fn every_blend_state(rng: &mut Rng, float_constant: bool) -> Vec<(BlendState, ColorMask)> {
    (0..COMPONENT_COMBOS)
        .map(|i| {
            let constant = if float_constant {
                let mut c = || {
                    if rng.below(3) == 0 {
                        rng.pick(&[0.0, 1.0, 0.5, 0.25])
                    } else {
                        rng.below(1 << 24) as f32 / (1 << 24) as f32
                    }
                };
                [c(), c(), c(), c()]
            } else {
                unorm8_as_f32(rng.unorm8_color())
            };
            let state = BlendState { enabled: true, color: component(i), alpha: alpha_component(i), constant };
            (state, ColorMask::ALL)
        })
        .collect()
}

/// How an RGBA8 render compares with the pure-float reference.
#[derive(Default)]
struct FloatDeviation {
    /// Channels compared.
    checked: usize,
    /// Channels where softgpu is round(f64 reference) − 1 and + 1.
    below: usize,
    above: usize,
    /// Regions (blend state combinations) with at least one such channel.
    regions: usize,
    /// Largest |softgpu − f64 reference| in units of 1/255, and where.
    worst: f64,
    worst_at: String,
}

/// Compares an RGBA8 render with both unorm8 references: exactly with the per-term rounded one,
/// within 1/255 with the pure f64 one.
fn check_unorm8(what: &str, fb: &Framebuffer, regions: &[Region], across: u32) -> FloatDeviation {
    let w = fb.width();
    let h = fb.height();
    let pixels = fb.read_rgba8_top_down().unwrap();
    let mut bad_exact = Mismatches::default();
    let mut bad_float = Mismatches::default();
    let mut dev = FloatDeviation::default();
    let mut region_differs = vec![false; regions.len()];
    let region_index = |x: u32, y: u32| ((y / REGION) * across + x / REGION) as usize;
    for_each_pixel(regions, across, |r, src, dst, x, y| {
        let (src, dst) = (unorm8_of(src), unorm8_of(dst));
        let i = (((h - 1 - y) * w + x) * 4) as usize;
        let got: [u8; 4] = pixels[i..i + 4].try_into().unwrap();
        let (exact, float) = if r.state.enabled {
            (ref_blend_unorm8_exact(&r.state, src, dst), ref_blend_unorm8_float(&r.state, src, dst))
        } else {
            (src, src.map(f64::from))
        };
        for ch in 0..4 {
            dev.checked += 1;
            let written = ref_mask(r.mask, ch);
            let want = if written { exact[ch] } else { dst[ch] };
            let want_float = if written { float[ch] } else { f64::from(dst[ch]) };
            let g = got[ch];
            if g != want {
                bad_exact.push(|| {
                    format!(
                        "{:?} mask={:?} src={src:?} dst={dst:?} channel {ch}: {g}, unorm8 \
                         reference {want}",
                        r.state, r.mask
                    )
                });
            }
            let deviation = (f64::from(g) - want_float).abs();
            if deviation > dev.worst {
                dev.worst = deviation;
                dev.worst_at =
                    format!("{:?} src={src:?} dst={dst:?} channel {ch}: softgpu {g}, f64 {want_float:.6}", r.state);
            }
            let rounded = want_float.round();
            if f64::from(g) != rounded {
                region_differs[region_index(x, y)] = true;
                if f64::from(g) < rounded {
                    dev.below += 1;
                } else {
                    dev.above += 1;
                }
            }
            if deviation > 1.0 + 1e-9 {
                bad_float.push(|| {
                    format!(
                        "{:?} mask={:?} src={src:?} dst={dst:?} channel {ch}: {g}, f64 \
                         reference {want_float}",
                        r.state, r.mask
                    )
                });
            }
        }
    });
    dev.regions = region_differs.iter().filter(|&&d| d).count();
    bad_float.assert_none(&format!("{what} (f64 reference, ±1)"), dev.checked);
    bad_exact.assert_none(&format!("{what} (exact unorm8 reference)"), dev.checked);
    dev
}

/// Compares an RGBA32F render with the f64 reference within 1e-6 relative.
fn check_float(what: &str, fb: &Framebuffer, regions: &[Region], across: u32) -> (usize, f64) {
    let w = fb.width();
    let pixels = fb.read_rgba_f32_bottom_up().unwrap();
    let mut bad = Mismatches::default();
    let (mut checked, mut worst) = (0, 0.0f64);
    for_each_pixel(regions, across, |r, src, dst, x, y| {
        let got = pixels[(y * w + x) as usize];
        let (s, d) = (src.map(f64::from), dst.map(f64::from));
        let (blended, scale) = if r.state.enabled { ref_blend_float(&r.state, s, d) } else { (s, [0.0; 4]) };
        for ch in 0..4 {
            checked += 1;
            let (want, scale) = if ref_mask(r.mask, ch) { (blended[ch], scale[ch]) } else { (d[ch], 0.0) };
            let g = f64::from(got[ch]);
            let error = (g - want).abs();
            if scale > 0.0 {
                worst = worst.max(error / scale);
            }
            if error.is_nan() || error > 1e-6 * scale {
                bad.push(|| {
                    format!(
                        "{:?} mask={:?} src={src:?} dst={dst:?} channel {ch}: {g}, f64 \
                         reference {want}",
                        r.state, r.mask
                    )
                });
            }
        }
    });
    bad.assert_none(what, checked);
    (checked, worst)
}

#[test]
fn blend_every_factor_and_equation_rgba8() {
    let mut rng = Rng(0x5EED_0003);
    let states = every_blend_state(&mut rng, false);
    let regions = unorm8_regions(&mut rng, &states);
    let across = 45;
    let fb = render_regions(ColorFormat::Rgba8, across, &regions);
    let dev = check_unorm8("RGBA8 blending", &fb, &regions, across);
    println!(
        "RGBA8 blending: {COMPONENT_COMBOS} colour and {COMPONENT_COMBOS} alpha (src, dst, \
         equation) combinations, {} channels; softgpu = round(f64 reference) - 1 in {} and + 1 in \
         {} channels, in {} of the {COMPONENT_COMBOS} states; largest |softgpu - f64| = {:.4}/255 \
         ({})",
        dev.checked, dev.below, dev.above, dev.regions, dev.worst, dev.worst_at
    );
}

#[test]
fn blend_float_target() {
    let mut rng = Rng(0x5EED_0004);
    let states = every_blend_state(&mut rng, true);
    let regions = float_regions(&mut rng, &states);
    let across = 45;
    let fb = render_regions(ColorFormat::Rgba32F, across, &regions);
    let (checked, worst) = check_float("RGBA32F blending", &fb, &regions, across);
    println!(
        "RGBA32F blending: {COMPONENT_COMBOS} combinations, {checked} channels, largest relative \
         error {worst:e}"
    );
}

#[test]
fn color_mask_after_blend() {
    let mut rng = Rng(0x5EED_0005);
    let c = |src_factor, dst_factor, equation| BlendComponent { src_factor, dst_factor, equation };
    use BlendEquation as E;
    use BlendFactor as F;
    let blends = [
        BlendState::default(),
        BlendState::uniform(BlendComponent::OVER),
        BlendState {
            enabled: true,
            color: c(F::SrcAlphaSaturate, F::DstAlpha, E::Add),
            alpha: c(F::One, F::OneMinusSrcAlpha, E::Subtract),
            constant: [0.0; 4],
        },
        BlendState {
            enabled: true,
            color: c(F::DstColor, F::ConstantColor, E::ReverseSubtract),
            alpha: c(F::Zero, F::Zero, E::Max),
            constant: unorm8_as_f32([200, 17, 128, 255]),
        },
        BlendState {
            enabled: true,
            color: c(F::OneMinusDstAlpha, F::One, E::Min),
            alpha: c(F::OneMinusConstantAlpha, F::SrcColor, E::Add),
            constant: unorm8_as_f32([3, 99, 254, 60]),
        },
    ];
    let mut states = Vec::new();
    for bits in 0..16u32 {
        let mask = ColorMask { r: bits & 1 != 0, g: bits & 2 != 0, b: bits & 4 != 0, a: bits & 8 != 0 };
        for &blend in &blends {
            states.push((blend, mask));
        }
    }
    let across = 16;
    let regions = unorm8_regions(&mut rng, &states);
    let fb = render_regions(ColorFormat::Rgba8, across, &regions);
    let checked8 = check_unorm8("RGBA8 colour mask", &fb, &regions, across).checked;
    let regions = float_regions(&mut rng, &states);
    let fb = render_regions(ColorFormat::Rgba32F, across, &regions);
    let (checked32, _) = check_float("RGBA32F colour mask", &fb, &regions, across);
    println!(
        "colour mask: 16 masks × {} blend states on RGBA8 ({checked8} channels) and RGBA32F \
         ({checked32} channels)",
        blends.len()
    );
}
