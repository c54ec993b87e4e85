//! The texture sampler checked state space by state space against an f64 reference written from the GL 2.1 spec.

// The reference below shares no code with the pipeline. It is written from glspec21 3.8.6 (cube
// map selection, Table 3.19), 3.8.7 (wrap modes), 3.8.8 (equations 3.18–3.29), 3.8.9 (the
// switch point c), 3.8.14 (Table 3.26), 3.8.15 (sRGB, eq. 3.30), 2.15.4 (explicit LOD),
// ARB_texture_mirrored_repeat, ARB_texture_border_clamp and ARB_shadow. The pipeline is driven
// only through `softgpu::sampler::{sample, cube_face}` and the public texture types.
//
// Readings, tolerances and implementation choices the reference accepts:
// - Colour textures are RGBA32F so no quantization interferes; results must agree within 1e-5.
// - NEAREST selects ⌊u⌋ of the exact (f64) value of the f32 coordinate. Where u lies within 1e-5
//   of an integer without being one (e.g. f32(1/3) · 3), either neighbour is accepted: that is
//   f32 rounding inside the sampler, not a rule. Exact integers (dyadic coordinates) are strict.
// - NEAREST with CLAMP_TO_BORDER at exactly s = 1: eq. 3.23 says i = wt − 1 (the last texel);
//   GL 3.2+ (i = wrap(⌊u⌋) with wrap clamping to [−1, wt]) and Mesa read the border. Both are
//   accepted there; `clamp_to_border_at_one` reports which one the pipeline picks.
// - Implicit LOD is one λ per 2×2 quad from the differences at the quad's first lane:
//   ∂s/∂x = s[b+1] − s[b], ∂s/∂y = s[b+2] − s[b] (an allowed approximation of eq. 3.21), except
//   for cube maps, where each lane takes its own λ on its own face: ∂s = ½(Δsc·ma − sc·Δma)/ma²
//   from the direction's differences along the lane's quad row and column (llvmpipe's rule). Where
//   λ comes from non-dyadic derivatives, λ ± 1e-4 is accepted for the discontinuous level choices.
// - Cube-map ties between axes (implementation defined, 3.8.6) go to Z, then Y, then X; a zero
//   major coordinate counts as positive. Cube faces are addressed with the sampler's wrap modes
//   (GL 2.1 has no seamless filtering); λ comes from the face coordinates (s, t).
// - Depth texels are compared as the stored value (k / (2^n − 1) for D16/D24, rounded to the
//   nearest f32; D32F clamped to [0, 1]) against R = clamp(r, 0, 1) exactly; LINEAR compares each
//   texel, then filters the 0/1 results with the bilinear (and mipmap) weights.
// - Half floats round to nearest even; a finite value beyond the largest half may become +∞
//   (IEEE) or saturate to 65504; anything else is wrong.
//
// `explicit_lod_takes_the_biases_2_15_4` and `half_float_overflow_gives_a_half_value` found two
// pipeline bugs (explicit LOD skipped the biases; half-float rounding carried past 65504), since
// fixed.

use softgpu::sampler::{cube_face, sample, LodSource, SampleRequest, MAX_TEXTURE_LOD_BIAS};
use softgpu::{
    CompareFunction, DepthTextureMode, Lanes, MagFilter, MinFilter, SamplerState, Texture, TextureFormat,
    TextureTarget, WrapMode, STAMP_LANES,
};

const TOL: f64 = 1e-5;

const WRAPS: [WrapMode; 5] =
    [WrapMode::Repeat, WrapMode::MirroredRepeat, WrapMode::Clamp, WrapMode::ClampToEdge, WrapMode::ClampToBorder];

const MINS: [MinFilter; 6] = [
    MinFilter::Nearest,
    MinFilter::Linear,
    MinFilter::NearestMipmapNearest,
    MinFilter::LinearMipmapNearest,
    MinFilter::NearestMipmapLinear,
    MinFilter::LinearMipmapLinear,
];

const MAGS: [MagFilter; 2] = [MagFilter::Nearest, MagFilter::Linear];

const BORDER: [f32; 4] = [0.875, 0.125, 0.625, 0.375];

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

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[self.below(items.len() as u64) as usize]
    }

    /// A random texel colour with channels in [0, 1).
    fn color(&mut self) -> [f32; 4] {
        [self.unit() as f32, self.unit() as f32, self.unit() as f32, self.unit() as f32]
    }
}

// ------------------------------------------------------------------------------------------------
// Stamp geometry: lane = quad · 4 + (y & 1) · 2 + (x & 1), quads at (0,0), (2,0), (0,2), (2,2).
// ------------------------------------------------------------------------------------------------

const QUAD_ORIGIN: [(u32, u32); 4] = [(0, 0), (2, 0), (0, 2), (2, 2)];

fn lane_xy(lane: usize) -> (f64, f64) {
    let (qx, qy) = QUAD_ORIGIN[lane / 4];
    ((qx + (lane as u32 & 1)) as f64, (qy + ((lane as u32 >> 1) & 1)) as f64)
}

fn lanes_from(f: impl FnMut(usize) -> f32) -> Lanes {
    std::array::from_fn(f)
}

/// Runs the sampler on one stamp; returns RGBA per lane and the texels it reports.
fn run(
    texture: &Texture,
    sampler: &SamplerState,
    coords: &[Lanes; 3],
    lanes: u16,
    lod: LodSource<'_>,
    unit_lod_bias: f32,
) -> ([Lanes; 4], u64) {
    let mut fetches = 0;
    let request = SampleRequest { coords, lanes, lod, unit_lod_bias };
    let out = sample(texture, sampler, &request, &mut fetches);
    (out, fetches)
}

fn lane_rgba(out: &[Lanes; 4], lane: usize) -> [f32; 4] {
    [out[0][lane], out[1][lane], out[2][lane], out[3][lane]]
}

// ------------------------------------------------------------------------------------------------
// The reference texture: per face, per level, texels as f64 RGBA (depth in channel 0).
// ------------------------------------------------------------------------------------------------

#[derive(Clone, Debug)]
struct RefImage {
    size: [usize; 3],
    texels: Vec<[f64; 4]>,
}

impl RefImage {
    fn get(&self, i: [i64; 3]) -> Option<[f64; 4]> {
        let inside = (0..3).all(|a| i[a] >= 0 && (i[a] as usize) < self.size[a]);
        inside.then(|| {
            let [w, h, _] = self.size;
            self.texels[(i[2] as usize * h + i[1] as usize) * w + i[0] as usize]
        })
    }
}

#[derive(Clone, Debug)]
struct RefTexture {
    /// Coordinates used for addressing: 1, 2 or 3 (2 for cube maps).
    axes: usize,
    depth: bool,
    faces: Vec<Vec<RefImage>>,
}

/// Level sizes of a mipmap chain from level 0 (3.8.8): max(1, ⌊w/2^i⌋) until 1×1×1.
fn chain_sizes(size: [usize; 3]) -> Vec<[usize; 3]> {
    let mut out = vec![size];
    while out.last().unwrap().iter().any(|&n| n > 1) {
        let s = *out.last().unwrap();
        out.push(s.map(|n| (n / 2).max(1)));
    }
    out
}

/// The stored depth of a depth format (3.6.4: clamped to [0, 1]; 2.14.9: k / (2^n − 1)), as an f32.
fn ref_depth_store(format: TextureFormat, d: f32) -> f64 {
    let d = (d as f64).clamp(0.0, 1.0);
    let bits = match format {
        TextureFormat::Depth16 => 16,
        TextureFormat::Depth24 => 24,
        _ => return d,
    };
    let m = ((1u64 << bits) - 1) as f64;
    ((d * m).round() / m) as f32 as f64
}

/// A pipeline texture and its reference twin. `texel(face, level, index)` gives the RGBA floats
/// uploaded; `expand` is the reference's stored value of one texel.
fn build(
    target: TextureTarget,
    format: TextureFormat,
    size: [usize; 3],
    mut texel: impl FnMut(usize, usize, usize) -> [f32; 4],
    expand: impl Fn([f32; 4]) -> [f64; 4],
) -> (Texture, RefTexture) {
    let size = match target {
        TextureTarget::D1 => [size[0], 1, 1],
        TextureTarget::D2 | TextureTarget::Cube => [size[0], size[1], 1],
        TextureTarget::D3 => size,
    };
    let mut texture = Texture::new(target, format, size[0] as u32, size[1] as u32, size[2] as u32).unwrap();
    let sizes = chain_sizes(size);
    assert_eq!(texture.levels() as usize, sizes.len(), "levels of {size:?}");
    let face_count = if target == TextureTarget::Cube { 6 } else { 1 };
    let mut faces = Vec::new();
    for face in 0..face_count {
        let mut chain = Vec::new();
        for (level, &s) in sizes.iter().enumerate() {
            let l = texture.level(face, level as u32);
            assert_eq!([l.width as usize, l.height as usize, l.depth as usize], s, "level {level} size");
            let data: Vec<[f32; 4]> = (0..s[0] * s[1] * s[2]).map(|i| texel(face, level, i)).collect();
            texture.upload_face(face as u32, level as u32, &data).unwrap();
            chain.push(RefImage { size: s, texels: data.iter().map(|&t| expand(t)).collect() });
        }
        faces.push(chain);
    }
    let axes = match target {
        TextureTarget::D1 => 1,
        TextureTarget::D2 | TextureTarget::Cube => 2,
        TextureTarget::D3 => 3,
    };
    (texture, RefTexture { axes, depth: format.is_depth(), faces })
}

fn identity(t: [f32; 4]) -> [f64; 4] {
    t.map(|c| c as f64)
}

// ------------------------------------------------------------------------------------------------
// The reference sampler.
// ------------------------------------------------------------------------------------------------

/// One lookup: the face, the (face) coordinates, the depth reference r and λ (after 3.20).
#[derive(Clone, Copy, Debug)]
struct Query {
    face: usize,
    coord: [f64; 3],
    r: f64,
    lambda: f64,
}

fn frac(f: f64) -> f64 {
    f - f.floor()
}

/// 3.8.7 and ARB_texture_mirrored_repeat: the wrapped coordinate for a level of n texels.
fn wrap_coord(mode: WrapMode, s: f64, n: usize) -> f64 {
    let n = n as f64;
    let edge = |s: f64| s.clamp(1.0 / (2.0 * n), 1.0 - 1.0 / (2.0 * n));
    match mode {
        WrapMode::Repeat => frac(s),
        WrapMode::Clamp => s.clamp(0.0, 1.0),
        WrapMode::ClampToEdge => edge(s),
        WrapMode::ClampToBorder => s.clamp(-1.0 / (2.0 * n), 1.0 + 1.0 / (2.0 * n)),
        WrapMode::MirroredRepeat => {
            let mirrored = if (s.floor() as i64).rem_euclid(2) == 0 { frac(s) } else { 1.0 - frac(s) };
            edge(mirrored)
        }
    }
}

/// Eq. 3.23–3.25: i = ⌊u⌋ for s < 1, n − 1 for s = 1. `nudge` ±1 takes the neighbour where f32
/// rounding may land on the other side (see the header), and the border at s = 1 with
/// CLAMP_TO_BORDER.
fn nearest_index(mode: WrapMode, s: f64, n: usize, nudge: i32) -> i64 {
    let sw = wrap_coord(mode, s, n);
    let u = sw * n as f64;
    if sw == 1.0 {
        return if nudge > 0 && mode == WrapMode::ClampToBorder { n as i64 } else { n as i64 - 1 };
    }
    let r = u.round();
    if nudge != 0 && u != r && (u - r).abs() < 1e-5 {
        return if nudge > 0 { r as i64 } else { r as i64 - 1 };
    }
    u.floor() as i64
}

/// Taps (index, weight) along one axis for NEAREST or LINEAR (3.8.8).
fn axis_taps(mode: WrapMode, s: f64, n: usize, linear: bool, nudge: i32) -> [(i64, f64); 2] {
    if !linear {
        return [(nearest_index(mode, s, n, nudge), 1.0), (0, 0.0)];
    }
    let u = wrap_coord(mode, s, n) * n as f64;
    let i0 = (u - 0.5).floor() as i64;
    let alpha = frac(u - 0.5);
    let n = n as i64;
    if mode == WrapMode::Repeat {
        [(i0.rem_euclid(n), 1.0 - alpha), ((i0 + 1).rem_euclid(n), alpha)]
    } else {
        [(i0, 1.0 - alpha), (i0 + 1, alpha)]
    }
}

/// Table 3.26 with R and Dt as given.
fn ref_compare(f: CompareFunction, r: f64, dt: f64) -> f64 {
    let pass = match f {
        CompareFunction::Less => r < dt,
        CompareFunction::LessEqual => r <= dt,
        CompareFunction::Greater => r > dt,
        CompareFunction::GreaterEqual => r >= dt,
        CompareFunction::Equal => r == dt,
        CompareFunction::NotEqual => r != dt,
        CompareFunction::Always => true,
        CompareFunction::Never => false,
    };
    if pass {
        1.0
    } else {
        0.0
    }
}

/// The filtered value of one level; for depth textures the (compared) r in every channel.
fn ref_level(tex: &RefTexture, st: &SamplerState, q: &Query, level: usize, linear: bool, nudge: [i32; 3]) -> [f64; 4] {
    let image = &tex.faces[q.face][level];
    let modes = [st.wrap_s, st.wrap_t, st.wrap_r];
    let mut taps = [[(0i64, 1.0f64), (0, 0.0)]; 3];
    for axis in 0..tex.axes {
        taps[axis] = axis_taps(modes[axis], q.coord[axis], image.size[axis], linear, nudge[axis]);
    }
    let border = st.border_color.map(|c| c as f64);
    let mut sum = [0.0f64; 4];
    for &(k, wk) in &taps[2] {
        for &(j, wj) in &taps[1] {
            for &(i, wi) in &taps[0] {
                let w = wi * wj * wk;
                if w == 0.0 {
                    continue;
                }
                let texel = image.get([i, j, k]);
                let value = if tex.depth {
                    // 3.8.8: the first border component is a depth value.
                    let dt = texel.map_or(border[0], |t| t[0]);
                    let r = st.compare.map_or(dt, |f| ref_compare(f, q.r, dt));
                    [r; 4]
                } else {
                    texel.unwrap_or(border)
                };
                for c in 0..4 {
                    sum[c] += w * value[c];
                }
            }
        }
    }
    sum
}

/// q = min(p, level_max), p = ⌊log2(max size of level_base)⌋ + level_base (3.8.8).
fn ref_q(tex: &RefTexture, st: &SamplerState) -> usize {
    let base = st.base_level as usize;
    let m = tex.faces[0][base].size.iter().copied().max().unwrap();
    let p = (usize::BITS - 1 - m.leading_zeros()) as usize + base;
    p.min(st.max_level as usize)
}

/// The levels and weights 3.8.8/3.8.9 select for λ, and whether they are filtered LINEAR.
fn ref_levels(tex: &RefTexture, st: &SamplerState, lambda: f64) -> (Vec<(usize, f64)>, bool) {
    let base = st.base_level as usize;
    let q = ref_q(tex, st);
    let c = if st.mag_filter == MagFilter::Linear
        && matches!(st.min_filter, MinFilter::NearestMipmapNearest | MinFilter::NearestMipmapLinear)
    {
        0.5
    } else {
        0.0
    };
    if lambda <= c {
        return (vec![(base, 1.0)], st.mag_filter == MagFilter::Linear);
    }
    let linear =
        matches!(st.min_filter, MinFilter::Linear | MinFilter::LinearMipmapNearest | MinFilter::LinearMipmapLinear);
    let bl = base as f64 + lambda;
    let levels = match st.min_filter {
        MinFilter::Nearest | MinFilter::Linear => vec![(base, 1.0)],
        MinFilter::NearestMipmapNearest | MinFilter::LinearMipmapNearest => {
            // Eq. 3.27.
            let d = if lambda <= 0.5 {
                base
            } else if bl <= q as f64 + 0.5 {
                (bl + 0.5).ceil() as usize - 1
            } else {
                q
            };
            vec![(d, 1.0)]
        }
        MinFilter::NearestMipmapLinear | MinFilter::LinearMipmapLinear => {
            // Eqs. 3.28, 3.29 and τ = (1 − frac λ) τ1 + frac(λ) τ2.
            if bl >= q as f64 {
                vec![(q, 1.0)]
            } else {
                let d1 = bl.floor() as usize;
                vec![(d1, 1.0 - frac(lambda)), (d1 + 1, frac(lambda))]
            }
        }
    };
    (levels, linear)
}

/// The reference value of one lookup at λ, and the texels it reads.
fn ref_sample(tex: &RefTexture, st: &SamplerState, q: &Query, lambda: f64, nudge: [i32; 3]) -> ([f64; 4], u64) {
    let (levels, linear) = ref_levels(tex, st, lambda);
    let mut out = [0.0; 4];
    for &(level, w) in &levels {
        let v = ref_level(tex, st, q, level, linear, nudge);
        for c in 0..4 {
            out[c] += w * v[c];
        }
    }
    if tex.depth {
        // 3.8.14: r becomes L, I or A by DEPTH_TEXTURE_MODE; Table 3.20 expands those.
        let r = out[0];
        out = match st.depth_mode {
            DepthTextureMode::Luminance => [r, r, r, 1.0],
            DepthTextureMode::Intensity => [r; 4],
            DepthTextureMode::Alpha => [0.0, 0.0, 0.0, r],
        };
    }
    let taps = if linear { 1u64 << tex.axes } else { 1 };
    (out, levels.len() as u64 * taps)
}

fn close(got: [f32; 4], want: [f64; 4]) -> bool {
    (0..4).all(|c| (got[c] as f64 - want[c]).abs() <= TOL)
}

/// Checks one lane: the exact reference, else (f32 rounding, see the header) any nudge of the
/// NEAREST texel choice and any of the alternative λs. Returns the exact reference on failure.
fn check_lane(
    tex: &RefTexture,
    st: &SamplerState,
    q: &Query,
    alt_lambdas: &[f64],
    got: [f32; 4],
) -> Result<(), [f64; 4]> {
    let want = ref_sample(tex, st, q, q.lambda, [0; 3]).0;
    if close(got, want) {
        return Ok(());
    }
    let patterns = 3usize.pow(tex.axes as u32);
    for &lambda in std::iter::once(&q.lambda).chain(alt_lambdas) {
        for p in 0..patterns {
            let nudge: [i32; 3] = std::array::from_fn(|a| ((p / 3usize.pow(a as u32)) % 3) as i32 - 1);
            if close(got, ref_sample(tex, st, q, lambda, nudge).0) {
                return Ok(());
            }
        }
    }
    Err(want)
}

/// λ after eq. 3.19 and 3.20 for a given λbase.
fn ref_lambda(st: &SamplerState, lambda_base: f64, unit_bias: f32) -> f64 {
    let bias_max = MAX_TEXTURE_LOD_BIAS as f64;
    let bias = (st.lod_bias as f64 + unit_bias as f64).clamp(-bias_max, bias_max);
    (lambda_base + bias).clamp(st.min_lod as f64, st.max_lod as f64)
}

/// Eq. 3.21 at a quad's first lane, u = wt · s etc. over the used axes, from the given face coordinates.
fn ref_rho(tex: &RefTexture, st: &SamplerState, coords: &[[f64; STAMP_LANES]; 3], quad: usize) -> f64 {
    let b = quad * 4;
    let size = tex.faces[0][st.base_level as usize].size;
    let (mut x2, mut y2) = (0.0, 0.0);
    for axis in 0..tex.axes {
        let n = size[axis] as f64;
        x2 += ((coords[axis][b + 1] - coords[axis][b]) * n).powi(2);
        y2 += ((coords[axis][b + 2] - coords[axis][b]) * n).powi(2);
    }
    x2.sqrt().max(y2.sqrt())
}

// ------------------------------------------------------------------------------------------------
// Failure bookkeeping.
// ------------------------------------------------------------------------------------------------

struct Tally {
    name: &'static str,
    checked: u64,
    failed: u64,
    examples: Vec<String>,
}

impl Tally {
    fn new(name: &'static str) -> Self {
        Tally { name, checked: 0, failed: 0, examples: Vec::new() }
    }

    fn record(&mut self, ok: bool, message: impl FnOnce() -> String) {
        self.checked += 1;
        if !ok {
            self.failed += 1;
            if self.examples.len() < 12 {
                self.examples.push(message());
            }
        }
    }

    fn finish(self) {
        eprintln!("{}: {} checks, {} failed", self.name, self.checked, self.failed);
        assert!(
            self.failed == 0,
            "{}: {} of {} checks failed; first ones:\n{}",
            self.name,
            self.failed,
            self.checked,
            self.examples.join("\n")
        );
    }
}

fn sampler_brief(st: &SamplerState) -> String {
    format!(
        "wrap ({:?}, {:?}, {:?}) min {:?} mag {:?} lod [{}, {}] bias {} base {} max {} compare {:?} mode {:?}",
        st.wrap_s,
        st.wrap_t,
        st.wrap_r,
        st.min_filter,
        st.mag_filter,
        st.min_lod,
        st.max_lod,
        st.lod_bias,
        st.base_level,
        st.max_level,
        st.compare,
        st.depth_mode
    )
}

/// Samples `queries` (coordinates as f32) over stamps and checks every lane and the fetch count.
/// With `lambda = None` each quad holds one coordinate (implicit LOD: ρ = 0, λ = −∞, so the
/// texture is magnified); with `Some(λ)` every lane holds its own coordinate at explicit λ.
#[allow(clippy::too_many_arguments)]
fn check_points(
    tally: &mut Tally,
    fetch_tally: &mut Tally,
    texture: &Texture,
    tex: &RefTexture,
    st: &SamplerState,
    points: &[[f32; 3]],
    lambda: Option<f32>,
    what: &str,
) {
    let per_stamp = if lambda.is_some() { STAMP_LANES } else { 4 };
    for chunk in points.chunks(per_stamp) {
        let point = |lane: usize| if lambda.is_some() { lane } else { lane / 4 };
        let active: u16 = (0..STAMP_LANES).filter(|&l| point(l) < chunk.len()).fold(0, |m, l| m | 1 << l);
        let coords: [Lanes; 3] = std::array::from_fn(|a| lanes_from(|l| chunk.get(point(l)).map_or(0.5, |p| p[a])));
        let explicit = lanes_from(|_| lambda.unwrap_or(0.0));
        let lod = if lambda.is_some() { LodSource::Explicit(&explicit) } else { LodSource::Implicit };
        let (out, fetches) = run(texture, st, &coords, active, lod, 0.0);
        let mut expected_fetches = 0;
        for lane in (0..STAMP_LANES).filter(|&l| active & (1 << l) != 0) {
            let p = chunk[point(lane)];
            let l = lambda.map_or(f64::NEG_INFINITY, |l| ref_lambda(st, l as f64, 0.0));
            let q = Query { face: 0, coord: p.map(|c| c as f64), r: (p[2] as f64).clamp(0.0, 1.0), lambda: l };
            expected_fetches += ref_sample(tex, st, &q, l, [0; 3]).1;
            let got = lane_rgba(&out, lane);
            let result = check_lane(tex, st, &q, &[], got);
            tally.record(result.is_ok(), || {
                format!("{what} {} coord {p:?} λ {l}: got {got:?}, want {:?}", sampler_brief(st), result.unwrap_err())
            });
        }
        fetch_tally.record(fetches == expected_fetches, || {
            format!("{what} {}: {fetches} fetches, want {expected_fetches}", sampler_brief(st))
        });
    }
}

/// Coordinates along an axis of n texels: −2.3 .. 3.1 in steps of `step`, texel boundaries and
/// centres from −2 to 3 images, the clamp limits and values next to 0 and 1.
fn axis_coords(n: usize, step: f64) -> Vec<f32> {
    let nf = n as f64;
    let mut v: Vec<f64> = Vec::new();
    let steps = (5.4 / step).round() as i64;
    v.extend((0..=steps).map(|k| -2.3 + k as f64 * step));
    for i in -2 * n as i64..=3 * n as i64 {
        v.push(i as f64 / nf);
        v.push((i as f64 + 0.5) / nf);
    }
    v.extend([0.0, 1.0, -1.0, 2.0, -1e-7, 1e-7, 1.0 + 1e-7, 1.0 - 6e-8, 0.5 / nf, 1.0 - 0.5 / nf, 1.0 + 0.5 / nf]);
    v.extend([-0.5 / nf, 1.0 + 0.75 / nf, -0.75 / nf, 0.25 / nf, 1.0 - 0.25 / nf]);
    let mut out: Vec<f32> = v.into_iter().map(|x| x as f32).collect();
    out.sort_by(f32::total_cmp);
    out.dedup();
    out
}

/// A few telling coordinates per axis (edges, corners, beyond) for cross products.
fn axis_subset(n: usize) -> Vec<f32> {
    let nf = n as f64;
    [
        -1.1,
        -0.5 / nf,
        -0.25 / nf,
        0.0,
        0.5 / nf,
        1.0 / nf,
        0.3,
        0.5,
        1.0 - 1.0 / nf,
        1.0 - 0.5 / nf,
        1.0,
        1.0 + 0.25 / nf,
        1.05,
        2.7,
    ]
    .map(|x| x as f32)
    .to_vec()
}

// ------------------------------------------------------------------------------------------------
// 1. Wrap modes × NEAREST/LINEAR on the base level, 1D/2D/3D.
// ------------------------------------------------------------------------------------------------

#[test]
fn wrap_and_filter_1d_2d_3d() {
    let mut rng = Rng(1);
    let mut tally = Tally::new("wrap_and_filter_1d_2d_3d");
    let mut fetch_tally = Tally::new("wrap_and_filter_1d_2d_3d fetches");
    // (mag filter via implicit ρ = 0) or (min filter on the base level via explicit λ = 1.5).
    let filters: [(Option<f32>, MinFilter, MagFilter); 4] = [
        (None, MinFilter::LinearMipmapLinear, MagFilter::Nearest),
        (None, MinFilter::NearestMipmapNearest, MagFilter::Linear),
        (Some(1.5), MinFilter::Nearest, MagFilter::Linear),
        (Some(1.5), MinFilter::Linear, MagFilter::Nearest),
    ];
    let cases: [(TextureTarget, [usize; 3]); 14] = [
        (TextureTarget::D1, [1, 1, 1]),
        (TextureTarget::D1, [3, 1, 1]),
        (TextureTarget::D1, [4, 1, 1]),
        (TextureTarget::D1, [5, 1, 1]),
        (TextureTarget::D1, [16, 1, 1]),
        (TextureTarget::D2, [1, 1, 1]),
        (TextureTarget::D2, [3, 4, 1]),
        (TextureTarget::D2, [4, 4, 1]),
        (TextureTarget::D2, [5, 3, 1]),
        (TextureTarget::D2, [1, 5, 1]),
        (TextureTarget::D3, [3, 4, 5]),
        (TextureTarget::D3, [4, 1, 2]),
        (TextureTarget::D3, [1, 3, 1]),
        (TextureTarget::D3, [2, 2, 2]),
    ];
    let mut combos = 0;
    for (target, size) in cases {
        let (texture, tex) = build(target, TextureFormat::Rgba32F, size, |_, _, _| rng.color(), identity);
        let axes = tex.axes;
        let wrap_combos = 5usize.pow(axes as u32);
        // The coordinate set: every axis swept finely in 1D, cross products in 2D and 3D.
        let points: Vec<[f32; 3]> = match axes {
            1 => axis_coords(size[0], 0.05).into_iter().map(|s| [s, 0.5, 0.5]).collect(),
            2 => {
                let (ss, ts) = (axis_coords(size[0], 0.1), axis_coords(size[1], 0.1));
                let (s_sub, t_sub) = (axis_subset(size[0]), axis_subset(size[1]));
                let mut p: Vec<[f32; 3]> = ss.iter().flat_map(|&s| t_sub.iter().map(move |&t| [s, t, 0.5])).collect();
                p.extend(s_sub.iter().flat_map(|&s| ts.iter().map(move |&t| [s, t, 0.5])));
                p
            }
            _ => {
                let subs = [axis_subset(size[0]), axis_subset(size[1]), axis_subset(size[2])];
                let mut p = Vec::new();
                for &s in &subs[0] {
                    for &t in &subs[1] {
                        for &r in &subs[2] {
                            p.push([s, t, r]);
                        }
                    }
                }
                p
            }
        };
        for wc in 0..wrap_combos {
            let wrap = |a: usize| if a < axes { WRAPS[(wc / 5usize.pow(a as u32)) % 5] } else { WrapMode::Repeat };
            for &(lambda, min_filter, mag_filter) in &filters {
                let st = SamplerState {
                    wrap_s: wrap(0),
                    wrap_t: wrap(1),
                    wrap_r: wrap(2),
                    min_filter,
                    mag_filter,
                    border_color: BORDER,
                    ..SamplerState::default()
                };
                let what = format!("{target:?} {size:?}");
                check_points(&mut tally, &mut fetch_tally, &texture, &tex, &st, &points, lambda, &what);
                combos += 1;
            }
        }
    }
    eprintln!("wrap_and_filter_1d_2d_3d: {combos} (size, wrap, filter) combinations");
    tally.finish();
    fetch_tally.finish();
}

/// Which reading of eq. 3.23 at s = 1 with CLAMP_TO_BORDER the pipeline takes (both accepted).
#[test]
fn clamp_to_border_at_one() {
    let (texture, _) = build(
        TextureTarget::D1,
        TextureFormat::Rgba32F,
        [4, 1, 1],
        |_, _, i| [i as f32 * 0.25, 0.0, 0.0, 1.0],
        identity,
    );
    let st = SamplerState {
        wrap_s: WrapMode::ClampToBorder,
        mag_filter: MagFilter::Nearest,
        min_filter: MinFilter::Nearest,
        border_color: BORDER,
        ..SamplerState::default()
    };
    let coords = [[1.0f32; STAMP_LANES], [0.5; STAMP_LANES], [0.5; STAMP_LANES]];
    let (out, _) = run(&texture, &st, &coords, 1, LodSource::Implicit, 0.0);
    let got = lane_rgba(&out, 0);
    let last = [0.75, 0.0, 0.0, 1.0];
    eprintln!(
        "CLAMP_TO_BORDER NEAREST at s = 1 on 4 texels reads {}: {got:?}",
        if got == last { "the last texel (GL 2.1 eq. 3.23)" } else { "the border (GL 3.2+, Mesa)" }
    );
    assert!(got == last || got == BORDER, "{got:?}");
}

// ------------------------------------------------------------------------------------------------
// 2. Mipmap level selection.
// ------------------------------------------------------------------------------------------------

#[test]
fn mipmap_level_selection() {
    let mut rng = Rng(2);
    let mut tally = Tally::new("mipmap_level_selection");
    let mut fetch_tally = Tally::new("mipmap_level_selection fetches");
    // 16×8: levels 16×8, 8×4, 4×2, 2×1, 1×1.
    let (texture, tex) = build(TextureTarget::D2, TextureFormat::Rgba32F, [16, 8, 1], |_, _, _| rng.color(), identity);
    let levels = tex.faces[0].len() as f64;
    // Explicit λ: −2 .. levels + 2 in steps of 1/8, plus values next to 0, ½ and the integers.
    let mut lambdas: Vec<f32> = (0..=((levels + 4.0) * 8.0) as i32).map(|k| -2.0 + k as f32 / 8.0).collect();
    for b in 0..=9 {
        let b = b as f32 / 2.0;
        lambdas.extend([b - 1.0 / 65536.0, b + 1.0 / 65536.0]);
    }
    let lod_ranges: [(f32, f32); 5] = [(-1000.0, 1000.0), (0.25, 2.5), (-0.5, 0.75), (1.0, 1.0), (3.0, 1000.0)];
    let (mut configs, mut explicit_lanes, mut implicit_lanes) = (0, 0, 0);
    for (ci, (&min_filter, &mag_filter)) in MINS.iter().flat_map(|m| MAGS.iter().map(move |g| (m, g))).enumerate() {
        for base_level in [0u32, 1, 3] {
            for max_level in [base_level, base_level + 1, base_level + 2, 1000] {
                for (li, &(min_lod, max_lod)) in lod_ranges.iter().enumerate() {
                    configs += 1;
                    let wrap = WRAPS[(ci + li + base_level as usize) % 5];
                    let mut st = SamplerState {
                        wrap_s: wrap,
                        wrap_t: WRAPS[(ci + li + 2) % 5],
                        min_filter,
                        mag_filter,
                        min_lod,
                        max_lod,
                        base_level,
                        max_level,
                        border_color: BORDER,
                        ..SamplerState::default()
                    };
                    let what = format!("config {configs}");
                    // Explicit λ, one per lane, random coordinates and lane masks.
                    for chunk in lambdas.chunks(STAMP_LANES) {
                        let explicit = lanes_from(|l| chunk.get(l).copied().unwrap_or(0.0));
                        let mut active: u16 = (0..chunk.len()).fold(0, |m, l| m | 1 << l);
                        if rng.below(3) == 0 {
                            active &= rng.next() as u16 | 1;
                        }
                        let coords: [Lanes; 3] = std::array::from_fn(|_| lanes_from(|_| rng.range(-0.5, 1.5) as f32));
                        let (out, fetches) = run(&texture, &st, &coords, active, LodSource::Explicit(&explicit), 0.0);
                        let mut want_fetches = 0;
                        for lane in (0..STAMP_LANES).filter(|&l| active & (1 << l) != 0) {
                            let lambda = ref_lambda(&st, explicit[lane] as f64, 0.0);
                            let coord = [coords[0][lane] as f64, coords[1][lane] as f64, 0.0];
                            let q = Query { face: 0, coord, r: 0.0, lambda };
                            want_fetches += ref_sample(&tex, &st, &q, lambda, [0; 3]).1;
                            let got = lane_rgba(&out, lane);
                            let result = check_lane(&tex, &st, &q, &[], got);
                            explicit_lanes += 1;
                            tally.record(result.is_ok(), || {
                                format!(
                                    "{what} {} explicit λ {} coord {coord:?}: got {got:?}, want {:?}",
                                    sampler_brief(&st),
                                    explicit[lane],
                                    result.unwrap_err()
                                )
                            });
                        }
                        fetch_tally.record(fetches == want_fetches, || {
                            format!("{what} {}: {fetches} fetches, want {want_fetches}", sampler_brief(&st))
                        });
                    }
                    // Implicit λ with exact ρ = 2^k per quad, and the texture's and unit's biases.
                    let base_size = tex.faces[0][base_level as usize].size;
                    for (object_bias, unit_bias) in
                        [(0.0, 0.0), (-0.625, 0.125), (0.375, 1.5), (17.0, 0.0), (-2.0, -18.0)]
                    {
                        st.lod_bias = object_bias;
                        let ks: Vec<i32> = (-3..=6).collect();
                        for chunk in ks.chunks(4) {
                            let k = |l: usize| chunk.get(l / 4).copied().unwrap_or(0);
                            let origin: [f32; 2] = std::array::from_fn(|_| (rng.below(3072) as f32 - 1024.0) / 1024.0);
                            let coords: [Lanes; 3] = std::array::from_fn(|a| {
                                lanes_from(|l| {
                                    let (x, y) = lane_xy(l);
                                    let step = 2f32.powi(k(l)) / base_size[a.min(1)] as f32;
                                    match a {
                                        0 => origin[0] + x as f32 * step,
                                        1 => origin[1] + y as f32 * step,
                                        _ => 0.0,
                                    }
                                })
                            });
                            let active: u16 =
                                (0..STAMP_LANES).filter(|&l| l / 4 < chunk.len()).fold(0, |m, l| m | 1 << l);
                            let (out, fetches) = run(&texture, &st, &coords, active, LodSource::Implicit, unit_bias);
                            let mut want_fetches = 0;
                            for lane in (0..STAMP_LANES).filter(|&l| active & (1 << l) != 0) {
                                let lambda = ref_lambda(&st, k(lane) as f64, unit_bias);
                                let coord = [coords[0][lane] as f64, coords[1][lane] as f64, 0.0];
                                let q = Query { face: 0, coord, r: 0.0, lambda };
                                want_fetches += ref_sample(&tex, &st, &q, lambda, [0; 3]).1;
                                let got = lane_rgba(&out, lane);
                                let result = check_lane(&tex, &st, &q, &[], got);
                                implicit_lanes += 1;
                                tally.record(result.is_ok(), || {
                                    format!(
                                        "{what} {} implicit ρ = 2^{} unit bias {unit_bias} coord {coord:?}: got {got:?}, want {:?}",
                                        sampler_brief(&st),
                                        k(lane),
                                        result.unwrap_err()
                                    )
                                });
                            }
                            fetch_tally.record(fetches == want_fetches, || {
                                format!("{what} {}: {fetches} fetches, want {want_fetches}", sampler_brief(&st))
                            });
                        }
                    }
                }
            }
        }
    }
    eprintln!(
        "mipmap_level_selection: {configs} configurations, {} explicit λ each; {explicit_lanes} explicit and {implicit_lanes} implicit lanes",
        lambdas.len()
    );
    tally.finish();
    fetch_tally.finish();
}

/// GL 2.1 2.15.4: an explicit level of detail l replaces λbase (eq. 3.18), so eq. 3.19 still adds
/// the texture object's and the unit's TEXTURE_LOD_BIAS.
#[test]
fn explicit_lod_takes_the_biases_2_15_4() {
    // Uniform levels: level l has red = l, so NEAREST_MIPMAP_LINEAR reads base + λ directly.
    let (texture, tex) =
        build(TextureTarget::D2, TextureFormat::Rgba32F, [16, 16, 1], |_, l, _| [l as f32, 0.0, 0.0, 1.0], identity);
    let mut tally = Tally::new("explicit_lod_takes_the_biases_2_15_4");
    for (object_bias, unit_bias) in [(1.0f32, 0.0f32), (0.0, 1.25), (-0.5, 2.0), (30.0, 0.0)] {
        let st = SamplerState {
            min_filter: MinFilter::LinearMipmapLinear,
            mag_filter: MagFilter::Nearest,
            lod_bias: object_bias,
            ..SamplerState::default()
        };
        let explicit = lanes_from(|l| 0.25 + l as f32 * 0.125);
        let coords = [[0.5f32; STAMP_LANES]; 3];
        let (out, _) = run(&texture, &st, &coords, 0xffff, LodSource::Explicit(&explicit), unit_bias);
        for (lane, &l) in explicit.iter().enumerate() {
            let lambda = ref_lambda(&st, l as f64, unit_bias);
            let q = Query { face: 0, coord: [0.5, 0.5, 0.0], r: 0.0, lambda };
            let got = lane_rgba(&out, lane);
            let result = check_lane(&tex, &st, &q, &[], got);
            tally.record(result.is_ok(), || {
                format!(
                    "explicit l {l} texture bias {object_bias} unit bias {unit_bias}: got {got:?}, want {:?} (λ {lambda})",
                    result.unwrap_err()
                )
            });
        }
    }
    tally.finish();
}

// ------------------------------------------------------------------------------------------------
// 3. Implicit LOD from quad derivatives.
// ------------------------------------------------------------------------------------------------

/// Face coordinates of a cube direction by Table 3.19; ties go to Z, then Y, then X.
fn ref_cube(r: [f64; 3]) -> (usize, f64, f64) {
    let a = r.map(f64::abs);
    let mut major = 0;
    for axis in 1..3 {
        if a[axis] >= a[major] {
            major = axis;
        }
    }
    let positive = r[major] >= 0.0;
    let face = 2 * major + usize::from(!positive);
    let (sc, tc, ma) = ref_face_terms(face, r);
    (face, 0.5 * (sc / ma + 1.0), 0.5 * (tc / ma + 1.0))
}

/// Table 3.19's (sc, tc, ma) of face `face` for the vector `r` (linear in r on a fixed face).
fn ref_face_terms(face: usize, r: [f64; 3]) -> (f64, f64, f64) {
    let [x, y, z] = r;
    match face {
        0 => (-z, -y, x),
        1 => (z, -y, -x),
        2 => (x, z, y),
        3 => (x, -z, -y),
        4 => (x, -y, z),
        _ => (-x, -y, -z),
    }
}

/// ρ of one lane of a cube lookup: on the lane's own face, the derivatives of s = ½(sc/ma + 1)
/// (and t) by the chain rule, ½(Δsc·ma − sc·Δma)/ma², from the direction's differences along the
/// lane's quad row (∂/∂x) and column (∂/∂y).
fn ref_cube_rho(size: f64, dirs: &[[f64; 3]; STAMP_LANES], lane: usize) -> f64 {
    let b = lane / 4 * 4;
    let k = lane % 4;
    let (face, _, _) = ref_cube(dirs[lane]);
    let (sc, tc, ma) = ref_face_terms(face, dirs[lane]);
    let derivative = |from: usize, to: usize| {
        let delta: [f64; 3] = std::array::from_fn(|c| dirs[to][c] - dirs[from][c]);
        let (dsc, dtc, dma) = ref_face_terms(face, delta);
        let d = |c: f64, dc: f64| 0.5 * (dc * ma - c * dma) / (ma * ma) * size;
        (d(sc, dsc), d(tc, dtc))
    };
    let row = b + (k & 2);
    let column = b + (k & 1);
    let (xs, xt) = derivative(row, row + 1);
    let (ys, yt) = derivative(column, column + 2);
    (xs * xs + xt * xt).sqrt().max((ys * ys + yt * yt).sqrt())
}

#[test]
fn implicit_lod_from_quad_derivatives() {
    let mut rng = Rng(3);
    let mut tally = Tally::new("implicit_lod_from_quad_derivatives");
    // Each level uniform (red = level, green = face) so λ shows in the colour, plus one textured
    // 2D chain for the filters.
    let uniform = |face: usize, level: usize, _| [level as f32, face as f32 * 0.125, 1.0 - 0.0625 * level as f32, 0.5];
    let mut textures = vec![
        build(TextureTarget::D1, TextureFormat::Rgba32F, [64, 1, 1], uniform, identity),
        build(TextureTarget::D2, TextureFormat::Rgba32F, [32, 8, 1], uniform, identity),
        build(TextureTarget::D3, TextureFormat::Rgba32F, [8, 4, 16], uniform, identity),
        build(TextureTarget::Cube, TextureFormat::Rgba32F, [16, 16, 1], uniform, identity),
    ];
    textures.push(build(TextureTarget::D2, TextureFormat::Rgba32F, [16, 32, 1], |_, _, _| rng.color(), identity));
    let lod_ranges: [(f32, f32); 4] = [(-1000.0, 1000.0), (0.5, 3.25), (-0.25, 1.0), (2.0, 2.0)];
    let biases: [(f32, f32); 4] = [(0.0, 0.0), (-0.75, 0.5), (1.25, -1.5), (9.0, 10.0)];
    let mut quads = 0;
    for (ti, (texture, tex)) in textures.iter().enumerate() {
        let cube = texture.target() == TextureTarget::Cube;
        let levels = tex.faces[0].len() as i32;
        for stamp in 0..1200 {
            let base_level = rng.below(2) as u32;
            let (min_lod, max_lod) = rng.pick(&lod_ranges);
            let (lod_bias, unit_bias) = rng.pick(&biases);
            let st = SamplerState {
                wrap_s: rng.pick(&WRAPS),
                wrap_t: rng.pick(&WRAPS),
                wrap_r: rng.pick(&WRAPS),
                min_filter: MINS[stamp % 6],
                mag_filter: MAGS[(stamp / 6) % 2],
                min_lod,
                max_lod,
                lod_bias,
                base_level,
                max_level: if rng.below(2) == 0 { 1000 } else { base_level + 2 },
                border_color: BORDER,
                ..SamplerState::default()
            };
            let base_size = tex.faces[0][base_level as usize].size;
            // Per quad and axis: ∂/∂x and ∂/∂y in texels (0, or ±2^[−4, levels + 1]), a bilinear
            // term that only the quad's last lane sees, and a random origin. Cube directions stay
            // on +X (s = ½(1 − rz), t = ½(1 − ry)) with |ry|, |rz| < 0.7.
            let mut coords = [[0.0f32; STAMP_LANES]; 3];
            for (quad, &(qx, qy)) in QUAD_ORIGIN.iter().enumerate() {
                let (qx, qy) = (qx as f64, qy as f64);
                for (axis, lanes) in coords.iter_mut().enumerate() {
                    let mut deriv = |lo: f64, hi: f64| {
                        if rng.below(4) == 0 {
                            0.0
                        } else {
                            let sign = if rng.below(2) == 0 { -1.0 } else { 1.0 };
                            sign * 2f64.powf(rng.range(lo, hi))
                        }
                    };
                    let (dx, dy) = if cube {
                        (deriv(-8.0, -1.6), deriv(-8.0, -1.6))
                    } else {
                        (deriv(-4.0, levels as f64 + 1.0), deriv(-4.0, levels as f64 + 1.0))
                    };
                    let n = base_size[axis.min(tex.axes - 1)] as f64;
                    let origin = if cube { rng.range(-0.05, 0.05) } else { rng.range(-1.0, 2.0) };
                    let twist = rng.range(-0.5, 0.5) / n;
                    for (lane, value) in lanes.iter_mut().enumerate().skip(quad * 4).take(4) {
                        let (x, y) = lane_xy(lane);
                        let v = if cube {
                            if axis == 0 {
                                // The major axis varies too (so ma, and with it ρ, differs
                                // from lane to lane), staying major.
                                1.0 + 0.25 * (dx * (x - qx) + dy * (y - qy)) + twist * n * (x - qx) * (y - qy)
                            } else {
                                origin + dx * (x - qx) + dy * (y - qy)
                            }
                        } else if axis >= tex.axes {
                            // Unused axes (t of 1D, r of 2D) must not count: make them wild.
                            (lane as f64 * 7.3).sin() * 5.0
                        } else {
                            origin + (dx * x + dy * y) / n + twist * x * y
                        };
                        *value = v as f32;
                    }
                }
            }
            // Face coordinates the way the reference sees them.
            let mut face_coords = [[0.0f64; STAMP_LANES]; 3];
            let mut faces = [0usize; STAMP_LANES];
            for lane in 0..STAMP_LANES {
                let c = [coords[0][lane] as f64, coords[1][lane] as f64, coords[2][lane] as f64];
                if cube {
                    let (face, s, t) = ref_cube(c);
                    faces[lane] = face;
                    face_coords[0][lane] = s;
                    face_coords[1][lane] = t;
                } else {
                    for a in 0..3 {
                        face_coords[a][lane] = c[a];
                    }
                }
            }
            let (out, _) = run(texture, &st, &coords, 0xffff, LodSource::Implicit, unit_bias);
            let dirs: [[f64; 3]; STAMP_LANES] = std::array::from_fn(|lane| [0, 1, 2].map(|a| coords[a][lane] as f64));
            for quad in 0..4 {
                quads += 1;
                for lane in quad * 4..quad * 4 + 4 {
                    let rho = if cube {
                        ref_cube_rho(base_size[0] as f64, &dirs, lane)
                    } else {
                        ref_rho(tex, &st, &face_coords, quad)
                    };
                    let lambda = ref_lambda(&st, rho.log2(), unit_bias);
                    let alts = [lambda - 1e-4, lambda + 1e-4];
                    let coord = [face_coords[0][lane], face_coords[1][lane], face_coords[2][lane]];
                    let q = Query { face: faces[lane], coord, r: 0.0, lambda };
                    let got = lane_rgba(&out, lane);
                    let result = check_lane(tex, &st, &q, &alts, got);
                    tally.record(result.is_ok(), || {
                        format!(
                            "texture {ti} {:?} {} unit bias {unit_bias} lane {lane} ρ {rho} λ {lambda} coord {coord:?}: got {got:?}, want {:?}",
                            texture.target(),
                            sampler_brief(&st),
                            result.unwrap_err()
                        )
                    });
                }
            }
        }
    }
    eprintln!("implicit_lod_from_quad_derivatives: {quads} quads over 1D, 2D, 3D, cube and a textured 2D chain");
    tally.finish();
}

// ------------------------------------------------------------------------------------------------
// 4. Cube face selection and per-face sampling.
// ------------------------------------------------------------------------------------------------

#[test]
fn cube_face_selection() {
    let mut rng = Rng(4);
    let mut tally = Tally::new("cube_face_selection");
    // Directions: a grid over [−1, 1]³ including ±0 and all ties, scaled, plus random ones.
    let grid = [-1.0, -0.75, -0.5, -0.3, -0.0, 0.0, 0.3, 0.5, 0.75, 1.0, 0.999_999, -0.999_999];
    let mut dirs: Vec<[f32; 3]> = Vec::new();
    for &x in &grid {
        for &y in &grid {
            for &z in &grid {
                if [x, y, z].iter().any(|&c: &f32| c.abs() >= 0.5) {
                    dirs.push([x, y, z]);
                    dirs.push([x * 3.5, y * 3.5, z * 3.5]);
                }
            }
        }
    }
    for _ in 0..4000 {
        dirs.push(std::array::from_fn(|_| rng.range(-2.0, 2.0) as f32));
    }
    let mut ties = 0;
    for d in &dirs {
        let r = d.map(|c| c as f64);
        let a = r.map(f64::abs);
        let max = a.iter().copied().fold(0.0, f64::max);
        if a.iter().filter(|&&c| c == max).count() > 1 {
            ties += 1;
        }
        let (face, s, t) = ref_cube(r);
        let got = cube_face(*d);
        let ok = got.0 == face && (got.1 as f64 - s).abs() <= 1e-6 && (got.2 as f64 - t).abs() <= 1e-6;
        tally.record(ok, || format!("cube_face({d:?}) = {got:?}, want ({face}, {s}, {t})"));
    }
    eprintln!("cube_face_selection: {} directions, {ties} with tied major axes", dirs.len());

    // Sampling: each face textured differently; wrap modes per face; NEAREST and LINEAR.
    let mut combos = 0;
    for n in [4usize, 5] {
        let (texture, tex) =
            build(TextureTarget::Cube, TextureFormat::Rgba32F, [n, n, 1], |_, _, _| rng.color(), identity);
        // Near edges and corners of every face, at texel boundaries, and the sampled directions.
        let mut points: Vec<[f32; 3]> = dirs.iter().step_by(7).copied().collect();
        for major in 0..3 {
            for sign in [-1.0f32, 1.0] {
                for &u in &axis_subset(n) {
                    for &v in &axis_subset(n) {
                        let (a, b) = (u.clamp(-0.1, 1.1) * 2.0 - 1.0, v.clamp(-0.1, 1.1) * 2.0 - 1.0);
                        let mut p = [0.0; 3];
                        p[major] = sign;
                        p[(major + 1) % 3] = a;
                        p[(major + 2) % 3] = b;
                        points.push(p);
                    }
                }
            }
        }
        for &wrap_s in &WRAPS {
            for &wrap_t in &WRAPS {
                for (mag_filter, min_filter, lambda) in [
                    (MagFilter::Nearest, MinFilter::Linear, None),
                    (MagFilter::Linear, MinFilter::Nearest, None),
                    (MagFilter::Nearest, MinFilter::LinearMipmapLinear, Some(0.625f32)),
                ] {
                    combos += 1;
                    let st = SamplerState {
                        wrap_s,
                        wrap_t,
                        mag_filter,
                        min_filter,
                        border_color: BORDER,
                        ..SamplerState::default()
                    };
                    let per_stamp = if lambda.is_some() { STAMP_LANES } else { 4 };
                    for chunk in points.chunks(per_stamp) {
                        let point = |lane: usize| if lambda.is_some() { lane } else { lane / 4 };
                        let active: u16 =
                            (0..STAMP_LANES).filter(|&l| point(l) < chunk.len()).fold(0, |m, l| m | 1 << l);
                        let coords: [Lanes; 3] =
                            std::array::from_fn(|a| lanes_from(|l| chunk.get(point(l)).map_or(1.0, |p| p[a])));
                        let explicit = lanes_from(|_| lambda.unwrap_or(0.0));
                        let lod = if lambda.is_some() { LodSource::Explicit(&explicit) } else { LodSource::Implicit };
                        let (out, _) = run(&texture, &st, &coords, active, lod, 0.0);
                        for lane in (0..STAMP_LANES).filter(|&l| active & (1 << l) != 0) {
                            let p = chunk[point(lane)];
                            let (face, s, t) = ref_cube(p.map(|c| c as f64));
                            let l = lambda.map_or(f64::NEG_INFINITY, |l| l as f64);
                            let q = Query { face, coord: [s, t, 0.0], r: 0.0, lambda: l };
                            let got = lane_rgba(&out, lane);
                            let result = check_lane(&tex, &st, &q, &[], got);
                            tally.record(result.is_ok(), || {
                                format!(
                                    "cube {n} {} dir {p:?} face {face} ({s}, {t}): got {got:?}, want {:?}",
                                    sampler_brief(&st),
                                    result.unwrap_err()
                                )
                            });
                        }
                    }
                }
            }
        }
    }
    eprintln!("cube_face_selection: {combos} (size, wrap, filter) sampling combinations");
    tally.finish();
}

// ------------------------------------------------------------------------------------------------
// 5. Depth comparison and percentage-closer filtering.
// ------------------------------------------------------------------------------------------------

#[test]
fn depth_compare_and_pcf() {
    let mut rng = Rng(5);
    let mut tally = Tally::new("depth_compare_and_pcf");
    let mut fetch_tally = Tally::new("depth_compare_and_pcf fetches");
    let compares: Vec<Option<CompareFunction>> =
        std::iter::once(None).chain(CompareFunction::ALL.iter().copied().map(Some)).collect();
    let modes = [DepthTextureMode::Luminance, DepthTextureMode::Intensity, DepthTextureMode::Alpha];
    let filters: [(MagFilter, MinFilter, Option<f32>); 6] = [
        (MagFilter::Nearest, MinFilter::Nearest, None),
        (MagFilter::Linear, MinFilter::Nearest, None),
        (MagFilter::Nearest, MinFilter::NearestMipmapNearest, Some(1.25)),
        (MagFilter::Nearest, MinFilter::LinearMipmapLinear, Some(0.625)),
        (MagFilter::Linear, MinFilter::Linear, Some(2.0)),
        (MagFilter::Nearest, MinFilter::NearestMipmapLinear, Some(0.375)),
    ];
    let wraps = [
        (WrapMode::Repeat, WrapMode::Repeat),
        (WrapMode::Clamp, WrapMode::Clamp),
        (WrapMode::ClampToEdge, WrapMode::ClampToEdge),
        (WrapMode::ClampToBorder, WrapMode::ClampToBorder),
        (WrapMode::MirroredRepeat, WrapMode::MirroredRepeat),
        (WrapMode::ClampToBorder, WrapMode::Repeat),
        (WrapMode::Clamp, WrapMode::ClampToEdge),
    ];
    let mut combos = 0;
    for format in [TextureFormat::Depth16, TextureFormat::Depth24, TextureFormat::Depth32F] {
        for size in [[4usize, 4, 1], [3, 5, 1]] {
            // Depths in [−0.1, 1.1] (clamped on upload), avoiding exact rounding ties, plus 0, 1.
            let depth = |_: usize, _: usize, i: usize| {
                let d = match i % 7 {
                    0 => 0.0,
                    3 => 1.0,
                    _ => loop {
                        let d = rng.range(-0.1, 1.1) as f32;
                        let scaled = d as f64 * 65535.0;
                        let scaled24 = d as f64 * 16_777_215.0;
                        if (frac(scaled) - 0.5).abs() > 1e-3 && (frac(scaled24) - 0.5).abs() > 1e-3 {
                            break d;
                        }
                    },
                };
                [d, rng.unit() as f32, rng.unit() as f32, rng.unit() as f32]
            };
            let (texture, tex) =
                build(TextureTarget::D2, format, size, depth, |t| [ref_depth_store(format, t[0]), 0.0, 0.0, 1.0]);
            // References: every stored depth, its f32 neighbours, 0, 1, beyond [0, 1], the border.
            let mut refs: Vec<f32> = Vec::new();
            for t in &tex.faces[0][0].texels {
                let d = t[0] as f32;
                refs.extend([
                    d,
                    f32::from_bits(d.to_bits() + 1),
                    if d > 0.0 { f32::from_bits(d.to_bits() - 1) } else { -1e-3 },
                ]);
            }
            refs.extend([0.0, 1.0, -0.0, -0.5, 1.5, 2.0, -3.0, BORDER[0], 0.5]);
            let (s_sub, t_sub) = (axis_subset(size[0]), axis_subset(size[1]));
            let points: Vec<[f32; 2]> = s_sub.iter().flat_map(|&s| t_sub.iter().map(move |&t| [s, t])).collect();
            for &compare in &compares {
                for &depth_mode in &modes {
                    for &(mag_filter, min_filter, lambda) in &filters {
                        for &(wrap_s, wrap_t) in &wraps {
                            combos += 1;
                            let st = SamplerState {
                                wrap_s,
                                wrap_t,
                                mag_filter,
                                min_filter,
                                compare,
                                depth_mode,
                                border_color: BORDER,
                                ..SamplerState::default()
                            };
                            let per_stamp = if lambda.is_some() { STAMP_LANES } else { 4 };
                            for chunk in points.chunks(per_stamp) {
                                let point = |lane: usize| if lambda.is_some() { lane } else { lane / 4 };
                                let active: u16 =
                                    (0..STAMP_LANES).filter(|&l| point(l) < chunk.len()).fold(0, |m, l| m | 1 << l);
                                // r varies per lane (it does not feed λ on 2D textures).
                                let r_lanes = lanes_from(|_| rng.pick(&refs));
                                let coords: [Lanes; 3] = [
                                    lanes_from(|l| chunk.get(point(l)).map_or(0.5, |p| p[0])),
                                    lanes_from(|l| chunk.get(point(l)).map_or(0.5, |p| p[1])),
                                    r_lanes,
                                ];
                                let explicit = lanes_from(|_| lambda.unwrap_or(0.0));
                                let lod =
                                    if lambda.is_some() { LodSource::Explicit(&explicit) } else { LodSource::Implicit };
                                let (out, fetches) = run(&texture, &st, &coords, active, lod, 0.0);
                                let mut want_fetches = 0;
                                for lane in (0..STAMP_LANES).filter(|&l| active & (1 << l) != 0) {
                                    let p = chunk[point(lane)];
                                    let l = lambda.map_or(f64::NEG_INFINITY, |l| l as f64);
                                    let r = (r_lanes[lane] as f64).clamp(0.0, 1.0);
                                    let q = Query { face: 0, coord: [p[0] as f64, p[1] as f64, 0.0], r, lambda: l };
                                    want_fetches += ref_sample(&tex, &st, &q, l, [0; 3]).1;
                                    let got = lane_rgba(&out, lane);
                                    let result = check_lane(&tex, &st, &q, &[], got);
                                    tally.record(result.is_ok(), || {
                                        format!(
                                            "{format:?} {size:?} {} coord {p:?} R {}: got {got:?}, want {:?}",
                                            sampler_brief(&st),
                                            r_lanes[lane],
                                            result.unwrap_err()
                                        )
                                    });
                                }
                                fetch_tally.record(fetches == want_fetches, || {
                                    format!("{format:?} {}: {fetches} fetches, want {want_fetches}", sampler_brief(&st))
                                });
                            }
                        }
                    }
                }
            }
        }
    }
    eprintln!("depth_compare_and_pcf: {combos} (format, size, compare, mode, filter, wrap) combinations");
    tally.finish();
    fetch_tally.finish();
}

// ------------------------------------------------------------------------------------------------
// 6. Formats: stored and sampled values against the spec's conversions and expansions.
// ------------------------------------------------------------------------------------------------

/// round(c · m) of a value clamped to [lo, 1], or None within 1e-4 of a rounding tie (where
/// round-half-up and round-half-even readings differ, or f32 products may land either side).
fn ref_round(c: f32, lo: f64, m: f64) -> Option<f64> {
    let x = (c as f64).clamp(lo, 1.0) * m;
    ((frac(x) - 0.5).abs() > 1e-4).then(|| x.round())
}

/// IEEE binary16 round to nearest even, as the set of acceptable results (overflow: +∞ or 65504).
fn ref_half(c: f32) -> Vec<f64> {
    let x = c as f64;
    if x == 0.0 || !x.is_finite() {
        return vec![x];
    }
    let a = x.abs();
    let mut e = a.log2().floor() as i32;
    while 2f64.powi(e) > a {
        e -= 1;
    }
    while 2f64.powi(e + 1) <= a {
        e += 1;
    }
    let quantum = 2f64.powi(e.max(-14) - 10);
    let rounded = (a / quantum).round_ties_even() * quantum;
    let sign = x.signum();
    if rounded > 65504.0 {
        vec![sign * f64::INFINITY, sign * 65504.0]
    } else {
        vec![sign * rounded]
    }
}

/// Eq. 3.30.
fn ref_srgb_decode(cs: f64) -> f64 {
    if cs <= 0.04045 {
        cs / 12.92
    } else {
        ((cs + 0.055) / 1.055).powf(2.4)
    }
}

/// The stored RGBA of `format` for RGBA floats: the internal components Table 3.15 takes (L = R,
/// I = R, A = A), quantized, then expanded to RGBA as Table 3.20 (and RED/RG as (R, 0, 0, 1),
/// (R, G, 0, 1)); None where the reference does not decide (a rounding tie). Rgba16F channels
/// may have two acceptable values; the second set holds those alternatives.
fn ref_format(format: TextureFormat, t: [f32; 4]) -> Option<([f64; 4], [f64; 4])> {
    use TextureFormat::*;
    let u8n = |c: f32| ref_round(c, 0.0, 255.0).map(|k| k / 255.0);
    let u16n = |c: f32| ref_round(c, 0.0, 65535.0).map(|k| k / 65535.0);
    let s16n = |c: f32| ref_round(c, -1.0, 32767.0).map(|k| (k / 32767.0).max(-1.0));
    let [r, g, b, a] = t;
    let v = match format {
        Rgba8 => [u8n(r)?, u8n(g)?, u8n(b)?, u8n(a)?],
        Rgb8 => [u8n(r)?, u8n(g)?, u8n(b)?, 1.0],
        Luminance8 => [u8n(r)?, u8n(r)?, u8n(r)?, 1.0],
        LuminanceAlpha8 => [u8n(r)?, u8n(r)?, u8n(r)?, u8n(a)?],
        Alpha8 => [0.0, 0.0, 0.0, u8n(a)?],
        Intensity8 => [u8n(r)?; 4],
        Srgb8Alpha8 => [ref_srgb_decode(u8n(r)?), ref_srgb_decode(u8n(g)?), ref_srgb_decode(u8n(b)?), u8n(a)?],
        R16 => [u16n(r)?, 0.0, 0.0, 1.0],
        Rg16 => [u16n(r)?, u16n(g)?, 0.0, 1.0],
        Rg16Snorm => [s16n(r)?, s16n(g)?, 0.0, 1.0],
        Rgba16F => {
            let h = t.map(ref_half);
            let first = std::array::from_fn(|c| h[c][0]);
            let second = std::array::from_fn(|c| *h[c].last().unwrap());
            return Some((first, second));
        }
        R32F => [r as f64, 0.0, 0.0, 1.0],
        Rgba32F => t.map(|c| c as f64),
        Depth16 | Depth24 | Depth32F => {
            if format != Depth32F && ref_round(r, 0.0, if format == Depth16 { 65535.0 } else { 16_777_215.0 }).is_none()
            {
                return None;
            }
            let d = ref_depth_store(format, r);
            [d, d, d, 1.0]
        }
        Index16 => {
            let x = (r as f64).clamp(0.0, 65535.0);
            if (frac(x) - 0.5).abs() <= 1e-4 {
                return None;
            }
            [x.round(), 0.0, 0.0, 1.0]
        }
    };
    Some((v, v))
}

/// Agreement within `tol` (0: exactly; infinities always exactly).
fn same(got: f32, want: f64, tol: f64) -> bool {
    if tol == 0.0 || want.is_infinite() {
        got as f64 == want
    } else {
        (got as f64 - want).abs() <= tol
    }
}

#[test]
fn formats_expand_per_table_3_21() {
    use TextureFormat::*;
    let mut rng = Rng(6);
    let mut tally = Tally::new("formats_expand_per_table_3_21");
    let formats = [
        Rgba8,
        Rgb8,
        Luminance8,
        LuminanceAlpha8,
        Alpha8,
        Intensity8,
        Srgb8Alpha8,
        R16,
        Rg16,
        Rg16Snorm,
        Rgba16F,
        R32F,
        Rgba32F,
        Depth16,
        Depth24,
        Depth32F,
        Index16,
    ];
    let mut special: Vec<f32> = vec![
        -0.5,
        -0.0,
        0.0,
        1e-8,
        0.5 / 255.0,
        1.0 / 255.0,
        0.25,
        1.0 / 3.0,
        0.5,
        2.0 / 3.0,
        0.999,
        1.0,
        1.5,
        2.0,
        -1.0,
        -1.5,
        -0.25,
        1.0 / 32767.0,
        -1.0 / 32767.0,
        0.04045,
        0.04,
        0.05,
    ];
    // Half-float edges: ties, subnormals, the largest finite values and beyond.
    special.extend([
        1.0 + 2f32.powi(-11),
        1.0 + 3.0 * 2f32.powi(-11),
        2f32.powi(-24),
        2f32.powi(-25),
        3.0 * 2f32.powi(-25),
        2f32.powi(-14),
        2f32.powi(-14) - 2f32.powi(-25),
        65504.0,
        65519.0,
        65519.99,
        65520.0,
        65535.0,
        70000.0,
        1e9,
        -65520.0,
        -70000.0,
        2048.0,
        2049.0,
        4097.0,
        300.0,
        65535.4,
        12345.6,
    ]);
    let mut values: Vec<f32> = (0..=1023).map(|k| k as f32 / 1023.0).collect();
    values.extend((0..=512).map(|k| k as f32 / 256.0 - 1.0));
    values.extend(&special);
    for _ in 0..1500 {
        let e = rng.range(-26.0, 17.0);
        let sign = if rng.below(2) == 0 { -1.0 } else { 1.0 };
        values.push((sign * 2f64.powf(e)) as f32);
        values.push(rng.range(-0.2, 1.2) as f32);
    }
    let mut texel_count = 0;
    for format in formats {
        // Texels mix the values across channels; each format sees every value in every channel.
        let n = values.len();
        let texels: Vec<[f32; 4]> = (0..n).map(|i| std::array::from_fn(|c| values[(i + c * 97) % n])).collect();
        let (texture, _) = build(
            TextureTarget::D1,
            format,
            [n, 1, 1],
            |_, level, i| {
                if level == 0 {
                    texels[i]
                } else {
                    [0.0; 4]
                }
            },
            identity,
        );
        // Float, index and depth values are exact; fixed point within f32 rounding of k / (2^n − 1)
        // (a tenth of a 16-bit step); sRGB within f32 powf error.
        let tol = match format {
            Rgba16F | Rgba32F | R32F | Index16 | Depth16 | Depth24 | Depth32F => 0.0,
            Srgb8Alpha8 => 2e-6,
            _ => 1e-7,
        };
        let st =
            SamplerState { min_filter: MinFilter::Nearest, mag_filter: MagFilter::Nearest, ..SamplerState::default() };
        for chunk_start in (0..n).step_by(4) {
            let count = (n - chunk_start).min(4);
            // Texel centres, one per quad (magnified).
            let coords: [Lanes; 3] = [
                lanes_from(|l| ((chunk_start + (l / 4).min(count - 1)) as f64 + 0.5) as f32 / n as f32),
                [0.5; STAMP_LANES],
                [0.5; STAMP_LANES],
            ];
            let (out, _) = run(&texture, &st, &coords, 0xffff, LodSource::Implicit, 0.0);
            for quad in 0..count {
                let i = chunk_start + quad;
                let input = texels[i];
                if format == Rgba16F && input.iter().any(|c| (65520.0..65536.0).contains(&c.abs())) {
                    // See `half_float_overflow_gives_a_half_value`.
                    continue;
                }
                let Some((want, alt)) = ref_format(format, input) else { continue };
                texel_count += 1;
                let stored = format.store(input);
                // Depth texels keep the depth (channel 0); DEPTH_TEXTURE_MODE expands it when sampled.
                let stored_channels = if format.is_depth() { 1 } else { 4 };
                let ok_stored =
                    (0..stored_channels).all(|c| same(stored[c], want[c], tol) || same(stored[c], alt[c], tol));
                tally.record(ok_stored, || {
                    format!("{format:?}.store({input:?}) = {stored:?}, want {want:?} or {alt:?}")
                });
                let got = lane_rgba(&out, quad * 4);
                let ok_sampled = (0..4).all(|c| same(got[c], want[c], tol) || same(got[c], alt[c], tol));
                tally.record(ok_sampled, || {
                    format!("{format:?} sampled texel {input:?} = {got:?}, want {want:?} or {alt:?}")
                });
            }
        }
    }
    // sRGB decodes before filtering (3.8.15, "ideally"): LINEAR between encoded 0 and 1 is ½.
    let (texture, _) =
        build(TextureTarget::D1, Srgb8Alpha8, [2, 1, 1], |_, _, i| [i as f32, 0.5, 1.0, i as f32], identity);
    let st = SamplerState { wrap_s: WrapMode::ClampToEdge, min_filter: MinFilter::Linear, ..SamplerState::default() };
    let coords = [[0.5f32; STAMP_LANES]; 3];
    let (out, _) = run(&texture, &st, &coords, 1, LodSource::Implicit, 0.0);
    let got = lane_rgba(&out, 0);
    let want = [0.5, ref_srgb_decode(128.0 / 255.0), 1.0, 0.5];
    tally.record(close(got, want), || format!("sRGB LINEAR midway: got {got:?}, want {want:?}"));
    eprintln!("formats_expand_per_table_3_21: {} formats, {texel_count} texels", formats.len());
    tally.finish();
}

/// A finite value beyond the largest half float (65504) rounds to +∞ (IEEE round to nearest
/// even: everything from 65520 up) or, saturating, to 65504; never to a value that is no half.
#[test]
fn half_float_overflow_gives_a_half_value() {
    let mut tally = Tally::new("half_float_overflow_gives_a_half_value");
    let values = [65504.0f32, 65519.99, 65520.0, 65535.0, 65535.99, 65536.0, 1e6, -65520.0, -65535.0, -1e6];
    for v in values {
        let stored = TextureFormat::Rgba16F.store([v, 0.0, 0.0, 1.0])[0];
        let want = ref_half(v);
        tally.record(want.iter().any(|&w| same(stored, w, 0.0)), || {
            format!("Rgba16F.store({v}) = {stored}, want one of {want:?}")
        });
    }
    tally.finish();
}
