//! The fog and colour-sum cases where Mesa llvmpipe departs from GL 2.1 (3.9, 3.10), held to f64 models.
//!
//! Each case is an orthographic (affine) quad, so every attribute of a pixel centre is the
//! barycentric blend of its triangle's vertex values. For each pixel the test computes the value
//! the specification gives and the value of llvmpipe's observed rule, and asserts that softgpu
//! matches the first, llvmpipe the second, and that the two differ visibly. Mesa must be installed.

use ref_gl::with_reference;
use softgpu::{FogMode, FogState, Renderer};
use softgpu_cases::{run_softgpu, Case, CaseCommand, CaseDraw, CaseOutput, CaseVertex};

/// Largest difference, in 1/255, allowed between a side and its f64 model.
const MODEL_TOLERANCE: f64 = 2.0;

fn fog_case(name: &str) -> Case {
    softgpu_cases::fog_cases::fog_cases().into_iter().find(|c| c.name == name).unwrap()
}

fn draw(case: &Case) -> &CaseDraw {
    case.commands
        .iter()
        .find_map(|c| match c {
            CaseCommand::Draw(d) => Some(d),
            _ => None,
        })
        .unwrap()
}

fn run_both(case: &Case) -> (CaseOutput, CaseOutput) {
    let renderer = Renderer::new(2).unwrap();
    let ours = run_softgpu(case, &renderer).unwrap();
    let mesa = with_reference(|gl| gl.run(case))
        .unwrap_or_else(|e| panic!("Mesa (OSMesa) is required for the reference tests: {e}"))
        .unwrap();
    (ours, mesa)
}

/// Where a pixel centre falls: the three vertices of its triangle and their barycentric weights.
struct Hit<'a> {
    vertices: [&'a CaseVertex; 3],
    weights: [f64; 3],
    /// Eye-space position of the pixel centre.
    eye: [f64; 3],
}

impl Hit<'_> {
    fn lerp(&self, value: impl Fn(&CaseVertex) -> f64) -> f64 {
        (0..3).map(|k| self.weights[k] * value(self.vertices[k])).sum()
    }
}

/// `m · v` for a column-major 4×4 matrix, in f64.
fn transform(m: &[f32; 16], v: [f64; 4]) -> [f64; 4] {
    std::array::from_fn(|row| (0..4).map(|col| f64::from(m[col * 4 + row]) * v[col]).sum())
}

/// The triangle of `draw` (a non-indexed list under an affine projection) covering the centre
/// of pixel (x, y) of a `size`-pixel-square target, if any.
fn hit(draw: &CaseDraw, size: u32, x: u32, y: u32) -> Option<Hit<'_>> {
    let half = f64::from(size) / 2.0;
    let (px, py) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
    for tri in draw.vertices.chunks(3) {
        let eye: Vec<_> = tri.iter().map(|v| transform(&draw.modelview, v.position.map(f64::from))).collect();
        let window: Vec<_> = eye
            .iter()
            .map(|e| {
                let c = transform(&draw.projection, *e);
                assert!((c[3] - 1.0).abs() < 1e-12, "affine projections only");
                ((c[0] + 1.0) * half, (c[1] + 1.0) * half)
            })
            .collect();
        let area = |a: (f64, f64), b: (f64, f64), c: (f64, f64)| (b.0 - a.0) * (c.1 - a.1) - (c.0 - a.0) * (b.1 - a.1);
        let total = area(window[0], window[1], window[2]);
        let p = (px, py);
        let w0 = area(p, window[1], window[2]) / total;
        let w1 = area(window[0], p, window[2]) / total;
        let w2 = area(window[0], window[1], p) / total;
        if w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0 {
            let e = std::array::from_fn(|k| eye[0][k] * w0 + eye[1][k] * w1 + eye[2][k] * w2);
            return Some(Hit { vertices: [&tri[0], &tri[1], &tri[2]], weights: [w0, w1, w2], eye: e });
        }
    }
    None
}

fn factor(mode: FogMode, c: f64) -> f64 {
    let f = match mode {
        FogMode::Linear { start, end } => (f64::from(end) - c) / (f64::from(end) - f64::from(start)),
        FogMode::Exp { density } => (-f64::from(density) * c).exp(),
        FogMode::Exp2 { density } => (-(f64::from(density) * c).powi(2)).exp(),
    };
    f.clamp(0.0, 1.0)
}

/// RGB after fog with factor `f` (3.10), in 1/255.
fn fogged(fog: &FogState, rgb: [f64; 3], f: f64) -> [f64; 3] {
    std::array::from_fn(|k| (f * rgb[k] + (1.0 - f) * f64::from(fog.color[k])).clamp(0.0, 1.0) * 255.0)
}

fn rgb(output: &CaseOutput, x: u32, y: u32) -> [f64; 3] {
    let i = ((y * output.width + x) * 4) as usize;
    let c = output.color_rgba8.as_ref().unwrap();
    [0, 1, 2].map(|k| f64::from(c[i + k]))
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max)
}

/// Over the pixels, the largest distance of softgpu from the first model (the spec's rule), of
/// llvmpipe from the second (its observed rule), and the number of pixels where the two models
/// differ by more than 4/255.
struct Tally {
    pixels: usize,
    ours_from_spec: f64,
    mesa_from_observed: f64,
    models_apart: usize,
}

fn tally(case: &Case, names: [&str; 2], model: impl Fn(&Hit<'_>) -> ([f64; 3], [f64; 3])) -> Tally {
    let (ours, mesa) = run_both(case);
    let d = draw(case);
    let mut t = Tally { pixels: 0, ours_from_spec: 0.0, mesa_from_observed: 0.0, models_apart: 0 };
    for y in 0..ours.height {
        for x in 0..ours.width {
            let Some(h) = hit(d, ours.width, x, y) else { continue };
            // Skip centres within a hair of the shared diagonal, whichever triangle takes them.
            if h.weights.iter().any(|w| w.abs() < 1e-9) {
                continue;
            }
            let (spec, observed) = model(&h);
            t.pixels += 1;
            t.ours_from_spec = t.ours_from_spec.max(distance(rgb(&ours, x, y), spec));
            t.mesa_from_observed = t.mesa_from_observed.max(distance(rgb(&mesa, x, y), observed));
            t.models_apart += (distance(spec, observed) > 4.0) as usize;
        }
    }
    let [a, b] = names;
    println!(
        "{}: {} pixels; softgpu within {:.2}/255 of {a}, llvmpipe within {:.2}/255 of {b}; {a} and {b} differ at {} pixels",
        case.name, t.pixels, t.ours_from_spec, t.mesa_from_observed, t.models_apart
    );
    t
}

fn assert_departure(t: &Tally, min_apart: usize) {
    assert!(t.pixels > 3000);
    assert!(t.ours_from_spec <= MODEL_TOLERANCE, "softgpu departs from the spec by {}", t.ours_from_spec);
    assert!(t.mesa_from_observed <= MODEL_TOLERANCE, "llvmpipe departs from its rule by {}", t.mesa_from_observed);
    assert!(t.models_apart >= min_apart, "the rules differ at only {} pixels", t.models_apart);
}

fn primary(h: &Hit<'_>) -> [f64; 3] {
    std::array::from_fn(|k| h.lerp(|v| f64::from(v.color[k])))
}

/// 3.10 with FOG_COORD: "c is the interpolated value of the fog coordinate". llvmpipe fogs with
/// the interpolated absolute values of the vertices' coordinates.
#[test]
fn fog_coordinate_is_used_as_given() {
    let case = fog_case("fog/linear-negative-coordinate");
    let fog = draw(&case).fog.unwrap();
    let t = tally(&case, ["c as given", "|c| per vertex"], |h| {
        let spec = factor(fog.mode, h.lerp(|v| f64::from(v.fog_coordinate)));
        let observed = factor(fog.mode, h.lerp(|v| f64::from(v.fog_coordinate).abs()));
        (fogged(&fog, primary(h), spec), fogged(&fog, primary(h), observed))
    });
    assert_departure(&t, 2000);
}

/// 3.10 with FRAGMENT_DEPTH: c is the eye distance of the fragment, which "an implementation may
/// choose to approximate ... by |z_e|" (of the fragment); f may instead be computed at the
/// vertices and interpolated. llvmpipe interpolates the vertices' |z_e| and evaluates f per
/// fragment from that, which is none of these where the quad crosses the eye plane z_e = 0.
#[test]
fn fragment_depth_fog_across_the_eye_plane() {
    let case = fog_case("fog/exp-ortho-eye-plane");
    let fog = draw(&case).fog.unwrap();
    let z = |v: &CaseVertex| f64::from(v.position[2]);
    let t = tally(&case, ["|z_e| per fragment", "|z_e| per vertex"], |h| {
        let spec = factor(fog.mode, h.eye[2].abs());
        let observed = factor(fog.mode, h.lerp(|v| z(v).abs()));
        (fogged(&fog, primary(h), spec), fogged(&fog, primary(h), observed))
    });
    assert_departure(&t, 1000);
    // llvmpipe's rule is not one of the other two the spec allows either: the exact eye distance
    // per fragment, or f computed per vertex and interpolated.
    let t = tally(&case, ["the eye distance", "|z_e| per vertex"], |h| {
        let radial = factor(fog.mode, h.eye.iter().map(|e| e * e).sum::<f64>().sqrt());
        let observed = factor(fog.mode, h.lerp(|v| z(v).abs()));
        (fogged(&fog, primary(h), radial), fogged(&fog, primary(h), observed))
    });
    assert!(t.models_apart >= 1000, "llvmpipe's rule matches the radial distance");
    let t = tally(&case, ["f per vertex", "|z_e| per vertex"], |h| {
        let per_vertex = h.lerp(|v| factor(fog.mode, z(v).abs()));
        let observed = factor(fog.mode, h.lerp(|v| z(v).abs()));
        (fogged(&fog, primary(h), per_vertex), fogged(&fog, primary(h), observed))
    });
    assert!(t.models_apart >= 1000, "llvmpipe's rule matches per-vertex fog factors");
}

/// 3.9: the colour sum's components "are then clamped to the range [0, 1]", before fog (3.10)
/// blends. llvmpipe fogs the unclamped sum (the framebuffer write clamps it later).
#[test]
fn colour_sum_clamps_before_fog() {
    let case = fog_case("fog/color-sum-saturated");
    let fog = draw(&case).fog.unwrap();
    let t = tally(&case, ["the clamped sum", "the unclamped sum"], |h| {
        let f = factor(fog.mode, h.lerp(|v| f64::from(v.fog_coordinate)));
        let sum: [f64; 3] = std::array::from_fn(|k| h.lerp(|v| f64::from(v.color[k] + v.secondary_color[k])));
        (fogged(&fog, sum.map(|c| c.clamp(0.0, 1.0)), f), fogged(&fog, sum, f))
    });
    assert_departure(&t, 500);
}
