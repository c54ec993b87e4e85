//! An exact per-pixel model of the random differential cases, written from the spec and sharing
//! no code with the pipeline: rational coverage (integer edge functions on the 8-bit subpixel
//! grid, GL's bottom-left tie rule as measured on Mesa), facing and culling, the stencil and depth
//! tests on constant-depth triangles, and unorm8 blending with each term rounded to nearest.
//! It decides which side is right when softgpu and Mesa disagree on a pixel.

use softgpu::{
    BlendComponent, BlendEquation, BlendFactor, CompareFunction, CullMode, FrontFace, StencilFaceState,
    StencilOperation,
};
use softgpu_cases::{Case, CaseCommand};

fn test(f: CompareFunction, a: u64, b: u64) -> bool {
    match f {
        CompareFunction::Never => false,
        CompareFunction::Less => a < b,
        CompareFunction::Equal => a == b,
        CompareFunction::LessEqual => a <= b,
        CompareFunction::Greater => a > b,
        CompareFunction::NotEqual => a != b,
        CompareFunction::GreaterEqual => a >= b,
        CompareFunction::Always => true,
    }
}

fn stencil_op(op: StencilOperation, s: u64, reference: u64) -> u64 {
    match op {
        StencilOperation::Keep => s,
        StencilOperation::Zero => 0,
        StencilOperation::Replace => reference,
        StencilOperation::IncrementClamp => (s + 1).min(255),
        StencilOperation::DecrementClamp => s.saturating_sub(1),
        StencilOperation::Invert => 255 - s,
        StencilOperation::IncrementWrap => (s + 1) % 256,
        StencilOperation::DecrementWrap => (s + 255) % 256,
    }
}

fn to_unorm(c: f32) -> u64 {
    (c.clamp(0.0, 1.0) as f64 * 255.0).round() as u64
}

fn factor(f: BlendFactor, ch: usize, s: [u64; 4], d: [u64; 4], k: [u64; 4]) -> u64 {
    match f {
        BlendFactor::Zero => 0,
        BlendFactor::One => 255,
        BlendFactor::SrcColor => s[ch],
        BlendFactor::OneMinusSrcColor => 255 - s[ch],
        BlendFactor::DstColor => d[ch],
        BlendFactor::OneMinusDstColor => 255 - d[ch],
        BlendFactor::SrcAlpha => s[3],
        BlendFactor::OneMinusSrcAlpha => 255 - s[3],
        BlendFactor::DstAlpha => d[3],
        BlendFactor::OneMinusDstAlpha => 255 - d[3],
        BlendFactor::ConstantColor => k[ch],
        BlendFactor::OneMinusConstantColor => 255 - k[ch],
        BlendFactor::ConstantAlpha => k[3],
        BlendFactor::OneMinusConstantAlpha => 255 - k[3],
        BlendFactor::SrcAlphaSaturate => {
            if ch == 3 {
                255
            } else {
                s[3].min(255 - d[3])
            }
        }
    }
}

fn blend(c: &BlendComponent, ch: usize, s: [u64; 4], d: [u64; 4], k: [u64; 4]) -> u64 {
    let term = |x: u64, f: u64| ((x * f) as f64 / 255.0).round() as i64;
    let ts = term(s[ch], factor(c.src_factor, ch, s, d, k));
    let td = term(d[ch], factor(c.dst_factor, ch, s, d, k));
    (match c.equation {
        BlendEquation::Add => ts + td,
        BlendEquation::Subtract => ts - td,
        BlendEquation::ReverseSubtract => td - ts,
        BlendEquation::Min => s[ch].min(d[ch]) as i64,
        BlendEquation::Max => s[ch].max(d[ch]) as i64,
    })
    .clamp(0, 255) as u64
}

/// The exact colour (RGBA8) and stencil of pixel (px, py) after the case, for the random cases'
/// subset of state: pixel-space orthographic draws, constant z and colour per draw.
pub fn pixel(case: &Case, px: i64, py: i64) -> ([u64; 4], u64) {
    let mut color = [0u64; 4];
    let mut depth = 0u64;
    let mut stencil = 0u64;
    // The pixel centre in 1/256 pixel units.
    let (cx, cy) = (px * 256 + 128, py * 256 + 128);
    for command in &case.commands {
        match command {
            CaseCommand::Pass { .. } | CaseCommand::CopyTexSubImage(_) => {}
            CaseCommand::Clear(c) => {
                if let Some(v) = c.color {
                    color = v.map(to_unorm);
                }
                if let Some(z) = c.depth {
                    depth = (z.clamp(0.0, 1.0) as f64 * 16_777_215.0).round() as u64;
                }
                if let Some(s) = c.stencil {
                    stencil = (s & 255) as u64;
                }
            }
            CaseCommand::Draw(d) => {
                let st = &d.state;
                if let Some(r) = st.scissor {
                    let outside = px < r.x as i64
                        || py < r.y as i64
                        || px >= r.x as i64 + r.width as i64
                        || py >= r.y as i64 + r.height as i64;
                    if outside {
                        continue;
                    }
                }
                for tri in d.vertices.chunks_exact(3) {
                    let p: Vec<(i64, i64)> = tri
                        .iter()
                        .map(|v| ((v.position[0] as f64 * 256.0) as i64, (v.position[1] as f64 * 256.0) as i64))
                        .collect();
                    let area = (p[1].0 - p[0].0) * (p[2].1 - p[0].1) - (p[2].0 - p[0].0) * (p[1].1 - p[0].1);
                    if area == 0 {
                        continue;
                    }
                    let front = (area > 0) == (st.front_face == FrontFace::CounterClockwise);
                    let culled = match st.cull {
                        CullMode::None => false,
                        CullMode::Front => front,
                        CullMode::Back => !front,
                        CullMode::FrontAndBack => true,
                    };
                    if culled {
                        continue;
                    }
                    let order = if area > 0 { [0, 1, 2] } else { [0, 2, 1] };
                    let inside = (0..3).all(|k| {
                        let (a, b) = (p[order[k]], p[order[(k + 1) % 3]]);
                        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
                        let e = dx * (cy - a.1) - dy * (cx - a.0);
                        e > 0 || (e == 0 && (dy < 0 || (dy == 0 && dx > 0)))
                    });
                    if !inside {
                        continue;
                    }
                    let z_window = 0.5 - 0.5 * tri[0].position[2] as f64;
                    let z = (z_window * 16_777_215.0).round() as u64;
                    let face: &StencilFaceState = if front { &st.stencil.front } else { &st.stencil.back };
                    let reference = (face.reference as u64).min(255);
                    let mask = face.read_mask as u64 & 255;
                    let write = face.write_mask as u64 & 255;
                    let apply = |s: u64, op| (s & !write) | (stencil_op(op, s, reference) & write);
                    if st.stencil.enabled && !test(face.compare, reference & mask, stencil & mask) {
                        stencil = apply(stencil, face.fail_op);
                        continue;
                    }
                    let depth_pass = !st.depth.test_enabled || test(st.depth.compare, z, depth);
                    if st.stencil.enabled {
                        stencil = apply(stencil, if depth_pass { face.pass_op } else { face.depth_fail_op });
                    }
                    if !depth_pass {
                        continue;
                    }
                    if st.depth.test_enabled && st.depth.write_enabled {
                        depth = z;
                    }
                    let src = tri[2].color.map(to_unorm);
                    let out = if st.blend.enabled {
                        let k = st.blend.constant.map(to_unorm);
                        [0, 1, 2, 3]
                            .map(|ch| blend(if ch == 3 { &st.blend.alpha } else { &st.blend.color }, ch, src, color, k))
                    } else {
                        src
                    };
                    let m = st.color_mask.channels();
                    for ch in 0..4 {
                        if m[ch] {
                            color[ch] = out[ch];
                        }
                    }
                }
            }
        }
    }
    (color, stencil)
}
