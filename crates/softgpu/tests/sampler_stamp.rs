//! The stamp-wide sampler kernels against the general per-lane path on random inputs: for every
//! covered configuration (2D and cube, every filter, REPEAT and CLAMP_TO_EDGE, unorm8, float and
//! depth textures, stored or render targets, every comparison and depth mode) `sample` must give
//! the bits and the fetch counts of `sample_general`, on the detected SIMD variant and on the
//! scalar one; configurations the kernels leave to the general path must agree too. Unorm8
//! colour stamps whose lanes differ in level and face take the packed kernel and are checked too.

use softgpu::sampler::{sample, sample_general, sample_with_helpers, LodSource, SampleRequest};
use softgpu::sampler_stamp::{covers, set_kernel_path, KernelPath};
use softgpu::target::{ColorBuffer, ColorFormat, DepthBuffer, DepthFormat, Framebuffer, FramebufferDescriptor};
use softgpu::{
    CompareFunction, DepthTextureMode, FilterPrecision, Lanes, MagFilter, MinFilter, SamplerState, Texture,
    TextureFormat, TextureTarget, WrapMode, STAMP_LANES,
};

mod common;
use common::Rng;

const MINS: [MinFilter; 6] = [
    MinFilter::Nearest,
    MinFilter::Linear,
    MinFilter::NearestMipmapNearest,
    MinFilter::LinearMipmapNearest,
    MinFilter::NearestMipmapLinear,
    MinFilter::LinearMipmapLinear,
];
/// How the texture under test is made.
#[derive(Clone, Copy, Debug)]
enum Source {
    Stored(TextureFormat),
    /// A framebuffer's depth (D24 or D32F) or colour (RGBA8, RGBA32F) buffer read in place.
    DepthTarget(DepthFormat),
    ColorTarget(ColorFormat),
}

fn random_texel(rng: &mut Rng, format: TextureFormat) -> [f32; 4] {
    match format {
        // Values beyond [0, 1] and a few exactly representable depths that ties can hit.
        TextureFormat::Rgba32F | TextureFormat::Rgba16F => std::array::from_fn(|_| rng.range(-2.0, 3.0)),
        _ if format.is_depth() && rng.below(4) == 0 => [rng.pick(&[0.0, 0.25, 0.5, 1.0]); 4],
        _ => std::array::from_fn(|_| rng.unit()),
    }
}

fn framebuffer(rng: &mut Rng, size: u32, source: Source) -> Framebuffer {
    let descriptor = match source {
        Source::DepthTarget(d) => {
            FramebufferDescriptor { width: size, height: size, color: None, depth: Some(d), stencil_bits: 0 }
        }
        Source::ColorTarget(c) => {
            FramebufferDescriptor { width: size, height: size, color: Some(c), depth: None, stencil_bits: 0 }
        }
        Source::Stored(_) => unreachable!("stored textures have no framebuffer"),
    };
    let mut fb = Framebuffer::new(descriptor).expect("valid framebuffer");
    for y in 0..size {
        for x in 0..size {
            match (&mut fb.depth, &mut fb.color) {
                (Some(DepthBuffer::D24(s)), _) => s.set(x, y, rng.below(1 << 24) as u32),
                (Some(DepthBuffer::D32F(s)), _) => s.set(x, y, rng.unit()),
                (_, Some(ColorBuffer::Rgba8(s))) => s.set(x, y, std::array::from_fn(|_| rng.below(256) as u8)),
                (_, Some(ColorBuffer::Rgba32F(s))) => s.set(x, y, std::array::from_fn(|_| rng.range(-1.0, 2.0))),
                _ => unreachable!("one buffer was asked for"),
            }
        }
    }
    fb
}

fn make_texture(rng: &mut Rng, target: TextureTarget, source: Source, width: u32, height: u32) -> Texture {
    let faces = if target == TextureTarget::Cube { 6 } else { 1 };
    match source {
        Source::Stored(format) => {
            let mut t = Texture::new(target, format, width, height, 1).expect("valid texture");
            for face in 0..faces {
                let texels: Vec<[f32; 4]> = (0..width * height).map(|_| random_texel(rng, format)).collect();
                t.upload_face(face, 0, &texels).expect("level 0 fits");
            }
            t.generate_mipmaps(false);
            t
        }
        Source::DepthTarget(_) | Source::ColorTarget(_) => {
            let depth = matches!(source, Source::DepthTarget(_));
            if target == TextureTarget::D2 {
                Texture::from_render_target(framebuffer(rng, width, source), depth).expect("render target")
            } else {
                let format = match source {
                    Source::DepthTarget(DepthFormat::D24) => TextureFormat::Depth24,
                    Source::DepthTarget(_) => TextureFormat::Depth32F,
                    Source::ColorTarget(ColorFormat::Rgba8) => TextureFormat::Rgba8,
                    Source::ColorTarget(_) => TextureFormat::Rgba32F,
                    Source::Stored(_) => unreachable!(),
                };
                let mut t = Texture::new(TextureTarget::Cube, format, width, width, 1).expect("valid cube");
                for face in 0..6 {
                    t.set_face_from_render_target(face, framebuffer(rng, width, source), depth).expect("face");
                }
                t
            }
        }
    }
}

/// Coordinates of a stamp: each quad a smooth patch of random scale (so λ spans magnification to
/// the coarsest levels), with now and then a lane far outside, at a huge value, or NaN.
fn random_coords(rng: &mut Rng, target: TextureTarget) -> [Lanes; 3] {
    let mut c = [[0.0f32; STAMP_LANES]; 3];
    // Half the stamps are one patch (a face and often one level for every lane, as the stamp
    // kernels take them), the others a patch per quad.
    let coherent = rng.below(2) == 0;
    let patch = |rng: &mut Rng| {
        let scale = 2f32.powf(rng.range(-9.0, 3.0));
        let origin: [f32; 3] = std::array::from_fn(|_| rng.range(-2.5, 3.5));
        let dx: [f32; 3] = std::array::from_fn(|_| rng.range(-1.0, 1.0) * scale);
        let dy: [f32; 3] = std::array::from_fn(|_| rng.range(-1.0, 1.0) * scale);
        (origin, dx, dy)
    };
    let shared = patch(rng);
    for quad in 0..4 {
        let (origin, dx, dy) = if coherent { shared } else { patch(rng) };
        let (qx, qy) = if coherent { ((quad & 1) as f32 * 2.0, (quad >> 1) as f32 * 2.0) } else { (0.0, 0.0) };
        for k in 0..4 {
            let (x, y) = ((k & 1) as f32 + qx, (k >> 1) as f32 + qy);
            for a in 0..3 {
                c[a][quad * 4 + k] = origin[a] + x * dx[a] + y * dy[a];
            }
        }
    }
    if target == TextureTarget::D2 {
        // r is the depth reference: mostly within [0, 1].
        for r in c[2].iter_mut() {
            *r = rng.range(-0.1, 1.1);
        }
    }
    if rng.below(3) == 0 {
        let lane = rng.below(STAMP_LANES as u64) as usize;
        let axis = rng.below(3) as usize;
        c[axis][lane] = rng.pick(&[f32::NAN, f32::INFINITY, -1e9, 3e7, 8_388_607.5, -0.0, 1.0, 0.0]);
    }
    c
}

fn random_sampler(rng: &mut Rng, depth: bool, levels: u32) -> SamplerState {
    let wraps = [WrapMode::Repeat, WrapMode::ClampToEdge];
    SamplerState {
        wrap_s: rng.pick(&wraps),
        wrap_t: rng.pick(&wraps),
        wrap_r: rng.pick(&wraps),
        min_filter: rng.pick(&MINS),
        mag_filter: rng.pick(&[MagFilter::Nearest, MagFilter::Linear]),
        min_lod: if rng.below(4) == 0 { rng.range(-1.0, 2.0) } else { -1000.0 },
        max_lod: if rng.below(4) == 0 { rng.range(0.0, 4.0) } else { 1000.0 },
        lod_bias: if rng.below(3) == 0 { rng.range(-2.0, 2.0) } else { 0.0 },
        base_level: if rng.below(4) == 0 { rng.below(levels as u64) as u32 } else { 0 },
        max_level: if rng.below(4) == 0 { rng.below(levels as u64) as u32 } else { 1000 },
        compare: if depth { Some(rng.pick(&CompareFunction::ALL)) } else { None },
        depth_mode: rng.pick(&[DepthTextureMode::Luminance, DepthTextureMode::Intensity, DepthTextureMode::Alpha]),
        filter_precision: rng.pick(&[FilterPrecision::Unorm8, FilterPrecision::Float]),
        ..Default::default()
    }
}

fn bits(v: &[Lanes; 4]) -> Vec<u32> {
    v.iter().flat_map(|ch| ch.iter().map(|x| x.to_bits())).collect()
}

/// Runs `stamps` random lookups per texture and sampler and checks the three paths agree.
fn check(rng: &mut Rng, target: TextureTarget, source: Source, width: u32, height: u32, samplers: usize) {
    let texture = make_texture(rng, target, source, width, height);
    let depth = texture.format().is_depth();
    for _ in 0..samplers {
        let sampler = random_sampler(rng, depth, texture.levels());
        assert!(covers(&texture, &sampler), "{target:?} {source:?} {sampler:?} must take the stamp kernels");
        for _ in 0..12 {
            let coords = random_coords(rng, target);
            let lanes = if rng.below(2) == 0 { u16::MAX } else { rng.next() as u16 };
            let explicit: Lanes = std::array::from_fn(|_| rng.range(-2.0, 6.0));
            let lod = if rng.below(4) == 0 { LodSource::Explicit(&explicit) } else { LodSource::Implicit };
            let unit_lod_bias = if rng.below(4) == 0 { rng.range(-1.0, 1.0) } else { 0.0 };
            let request = SampleRequest { coords: &coords, lanes, lod, unit_lod_bias };
            let context = || format!("{target:?} {source:?} {width}x{height} {sampler:?} lanes {lanes:#x} {coords:?}");
            assert_paths_agree(&texture, &sampler, &request, context);
        }
    }
}

/// `sample` on the detected and on the scalar kernels against `sample_general`: bits and fetches.
fn assert_paths_agree(
    texture: &Texture,
    sampler: &SamplerState,
    request: &SampleRequest<'_>,
    context: impl Fn() -> String,
) {
    let (mut n_general, mut n_fast, mut n_scalar) = (0, 0, 0);
    let general = sample_general(texture, sampler, request, &mut n_general);
    set_kernel_path(KernelPath::Detect);
    let fast = sample(texture, sampler, request, &mut n_fast);
    set_kernel_path(KernelPath::Scalar);
    let scalar = sample(texture, sampler, request, &mut n_scalar);
    set_kernel_path(KernelPath::Detect);
    assert_eq!(bits(&fast), bits(&general), "stamp kernel vs general: {}\n{fast:?}\n{general:?}", context());
    assert_eq!(bits(&scalar), bits(&general), "scalar kernel vs general: {}", context());
    assert_eq!((n_fast, n_scalar), (n_general, n_general), "fetch counts: {}", context());
}

#[test]
fn packed_kernel_matches_the_general_path_with_levels_and_faces_per_lane() {
    // Unorm8 textures take the packed kernel whatever the lanes' levels and faces: every quad its
    // own patch (per-quad λ), cube directions jittered per pixel (per-pixel λ, faces mixed within
    // quads), and few lanes (implicit LOD takes the kernel from one lane on).
    let mut rng = Rng(0x9ac4ed);
    let sparse = [0x1u16, 0x8, 0x3, 0x6, 0x7, 0x1001, 0x8421, 0xf0, 0xffff];
    for (target, w, h) in [
        (TextureTarget::D2, 64, 64),
        (TextureTarget::D2, 37, 20),
        (TextureTarget::D2, 256, 4),
        (TextureTarget::Cube, 32, 32),
        (TextureTarget::Cube, 7, 7),
    ] {
        for format in [TextureFormat::Rgba8, TextureFormat::Luminance8] {
            let texture = make_texture(&mut rng, target, Source::Stored(format), w, h);
            for _ in 0..30 {
                let mut sampler = random_sampler(&mut rng, false, texture.levels());
                if rng.below(2) == 0 {
                    sampler.min_filter = MinFilter::LinearMipmapLinear;
                }
                for _ in 0..16 {
                    let mut coords = random_coords(&mut rng, target);
                    if target == TextureTarget::Cube && rng.below(2) == 0 {
                        for axis in coords.iter_mut() {
                            for c in axis.iter_mut() {
                                *c += rng.range(-0.3, 0.3);
                            }
                        }
                    }
                    let lanes = if rng.below(3) == 0 { rng.next() as u16 } else { rng.pick(&sparse) };
                    let explicit: Lanes = std::array::from_fn(|_| rng.range(-2.0, 6.0));
                    let lod = if rng.below(4) == 0 { LodSource::Explicit(&explicit) } else { LodSource::Implicit };
                    let request = SampleRequest { coords: &coords, lanes, lod, unit_lod_bias: 0.0 };
                    let context = || format!("{target:?} {format:?} {w}x{h} {sampler:?} lanes {lanes:#x} {coords:?}");
                    assert_paths_agree(&texture, &sampler, &request, context);
                }
            }
        }
    }
}

/// Magnified stamps of mipmap-free LINEAR lookups (the AVX-512 pair-gather kernel's case, as S5
/// draws them): smooth patches a few texels wide across REPEAT seams and CLAMP_TO_EDGE edges, on
/// any base level, with sparse lanes and now and then a NaN or huge coordinate.
#[test]
fn single_level_bilinear_matches_the_general_path() {
    let mut rng = Rng(0x0b11_1ea5);
    for (w, h) in [(64, 64), (37, 20), (512, 8), (1, 1), (2, 1), (1, 3), (5, 2)] {
        for format in [TextureFormat::Rgba8, TextureFormat::Rgb8, TextureFormat::Luminance8, TextureFormat::Alpha8] {
            let texture = make_texture(&mut rng, TextureTarget::D2, Source::Stored(format), w, h);
            for _ in 0..12 {
                let wraps = [WrapMode::Repeat, WrapMode::ClampToEdge];
                let sampler = SamplerState {
                    wrap_s: rng.pick(&wraps),
                    wrap_t: rng.pick(&wraps),
                    min_filter: MinFilter::Linear,
                    mag_filter: MagFilter::Linear,
                    base_level: if rng.below(3) == 0 { rng.below(texture.levels() as u64) as u32 } else { 0 },
                    ..Default::default()
                };
                for _ in 0..40 {
                    let scale = 2f32.powf(rng.range(-12.0, -4.0));
                    let origin = [rng.range(-2.5, 3.5), rng.range(-2.5, 3.5)];
                    // Now and then exactly on a texel centre or edge of the base level.
                    let origin = if rng.below(4) == 0 {
                        origin.map(|o| (o * 2.0 * w as f32).round() / (2.0 * w as f32))
                    } else {
                        origin
                    };
                    let (dx, dy) = (rng.range(0.0, 1.0) * scale, rng.range(-0.2, 0.2) * scale);
                    // Lane (x, y) of the stamp's 2×2 quads.
                    let xy = |lane: usize| {
                        let (x, y) = ((lane & 1) + 2 * ((lane >> 2) & 1), ((lane >> 1) & 1) + 2 * (lane >> 3));
                        (x as f32, y as f32)
                    };
                    let mut coords = [[0.0f32; STAMP_LANES]; 3];
                    coords[0] = std::array::from_fn(|lane| origin[0] + xy(lane).0 * dx + xy(lane).1 * dy);
                    coords[1] = std::array::from_fn(|lane| origin[1] + xy(lane).1 * dx - xy(lane).0 * dy);
                    if rng.below(8) == 0 {
                        let lane = rng.below(STAMP_LANES as u64) as usize;
                        coords[rng.below(2) as usize][lane] =
                            rng.pick(&[f32::NAN, f32::INFINITY, -1e9, 3e7, 8_388_607.5, -0.0, 1.0]);
                    }
                    let lanes = if rng.below(3) == 0 { rng.next() as u16 } else { u16::MAX };
                    let request =
                        SampleRequest { coords: &coords, lanes, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
                    let context = || format!("{format:?} {w}x{h} {sampler:?} lanes {lanes:#x} {coords:?}");
                    assert_paths_agree(&texture, &sampler, &request, context);
                }
            }
        }
    }
}

#[test]
fn helper_lanes_sampled_together_give_each_lanes_bits_and_count_nothing() {
    // `sample_with_helpers` against the covered lanes and the helper lanes sampled on their own
    // (the helpers' reads not counted), on the packed kernel and the other paths.
    let mut rng = Rng(0x4e1b3a);
    for (target, w, h, format) in [
        (TextureTarget::D2, 64, 64, TextureFormat::Rgba8),
        (TextureTarget::D2, 37, 20, TextureFormat::Luminance8),
        (TextureTarget::Cube, 32, 32, TextureFormat::Rgba8),
        (TextureTarget::D2, 16, 16, TextureFormat::Rgba32F),
    ] {
        let texture = make_texture(&mut rng, target, Source::Stored(format), w, h);
        for _ in 0..30 {
            let sampler = random_sampler(&mut rng, false, texture.levels());
            for _ in 0..16 {
                let coords = random_coords(&mut rng, target);
                let covered = (rng.next() as u16).max(1);
                // Helpers: the rest of each quad with a covered lane, sometimes more.
                let quads = (0..4).filter(|q| covered & (0xf << (4 * q)) != 0).fold(0u16, |m, q| m | (0xf << (4 * q)));
                let helpers = if rng.below(4) == 0 { rng.next() as u16 } else { quads & !covered };
                let request =
                    SampleRequest { coords: &coords, lanes: covered, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
                let (mut n_together, mut n_apart) = (0, 0);
                let together = sample_with_helpers(&texture, &sampler, &request, helpers, &mut n_together);
                let mut apart = sample(&texture, &sampler, &request, &mut n_apart);
                let helper_request = SampleRequest { lanes: helpers & !covered, ..request };
                let helper = sample(&texture, &sampler, &helper_request, &mut 0);
                for lane in (0..STAMP_LANES).filter(|l| helper_request.lanes & (1 << l) != 0) {
                    for ch in 0..4 {
                        apart[ch][lane] = helper[ch][lane];
                    }
                }
                let context = format!("{target:?} {format:?} {sampler:?} covered {covered:#x} helpers {helpers:#x}");
                assert_eq!(bits(&together), bits(&apart), "{context}");
                assert_eq!(n_together, n_apart, "{context}");
            }
        }
    }
}

#[test]
fn stamp_kernels_match_the_general_path_on_2d_colour_textures() {
    let mut rng = Rng(0x5a3b1e);
    for format in [TextureFormat::Rgba8, TextureFormat::Luminance8, TextureFormat::Alpha8, TextureFormat::Rgba32F] {
        for (w, h) in [(16, 8), (13, 7), (1, 1), (64, 64)] {
            check(&mut rng, TextureTarget::D2, Source::Stored(format), w, h, 40);
        }
    }
    for color in [ColorFormat::Rgba8, ColorFormat::Rgba32F] {
        check(&mut rng, TextureTarget::D2, Source::ColorTarget(color), 70, 70, 40);
    }
}

#[test]
fn stamp_kernels_match_the_general_path_on_cube_maps() {
    let mut rng = Rng(0xc0be);
    for format in [TextureFormat::Rgba8, TextureFormat::Rgb8, TextureFormat::Rgba16F, TextureFormat::Depth24] {
        for size in [8, 5, 32] {
            check(&mut rng, TextureTarget::Cube, Source::Stored(format), size, size, 40);
        }
    }
    check(&mut rng, TextureTarget::Cube, Source::ColorTarget(ColorFormat::Rgba8), 16, 16, 40);
    check(&mut rng, TextureTarget::Cube, Source::DepthTarget(DepthFormat::D24), 16, 16, 40);
}

#[test]
fn stamp_kernels_match_the_general_path_on_depth_comparison() {
    let mut rng = Rng(0xdeb7);
    for format in [TextureFormat::Depth16, TextureFormat::Depth24, TextureFormat::Depth32F] {
        for (w, h) in [(32, 32), (9, 12)] {
            check(&mut rng, TextureTarget::D2, Source::Stored(format), w, h, 40);
        }
    }
    for depth in [DepthFormat::D24, DepthFormat::D32F] {
        for size in [64, 67, 130] {
            check(&mut rng, TextureTarget::D2, Source::DepthTarget(depth), size, size, 60);
        }
    }
}

#[test]
fn configurations_left_to_the_general_path_still_agree() {
    // Mirrored repeat, clamp to border, anisotropy and seamless cubes fall back; the result must
    // not change with the dispatch.
    let mut rng = Rng(0xfa11);
    let texture = make_texture(&mut rng, TextureTarget::D2, Source::Stored(TextureFormat::Rgba8), 16, 16);
    for wrap in [WrapMode::MirroredRepeat, WrapMode::ClampToBorder, WrapMode::Clamp] {
        let sampler = SamplerState { wrap_s: wrap, min_filter: MinFilter::LinearMipmapLinear, ..Default::default() };
        let aniso = SamplerState { max_anisotropy: 8.0, ..sampler };
        assert!(!covers(&texture, &sampler));
        for s in [sampler, aniso] {
            let coords = random_coords(&mut rng, TextureTarget::D2);
            let request =
                SampleRequest { coords: &coords, lanes: u16::MAX, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
            let (mut a, mut b) = (0, 0);
            assert_eq!(
                bits(&sample(&texture, &s, &request, &mut a)),
                bits(&sample_general(&texture, &s, &request, &mut b))
            );
            assert_eq!(a, b);
        }
    }
}

/// Fixed-point filtering (the default for unorm8 textures) is the byte rule of `FilterPrecision::
/// Unorm8`: taps and weights from s·n·256 rounded, each level's texels mixed per byte along s then
/// t, the two levels mixed with ⌊frac(λ)·256⌋, on the stamp kernels and the general path alike.
#[test]
fn fixed_point_trilinear_is_the_byte_rule() {
    let mut rng = Rng(0xf1_7ed);
    let (w, h) = (16u32, 8u32);
    let texture = make_texture(&mut rng, TextureTarget::D2, Source::Stored(TextureFormat::Rgba8), w, h);
    let byte = |v: f32| (v * 255.0).round() as i32;
    let texel = |level: u32, i: i32, j: i32| -> [i32; 4] {
        let l = texture.level(0, level);
        l.texel(i.rem_euclid(l.width as i32) as u32, j.rem_euclid(l.height as i32) as u32, 0).map(byte)
    };
    let lerp = |a: i32, b: i32, w: i32| a + ((w * (b - a) + 128) >> 8);
    let bilinear = |level: u32, s: f32, t: f32| -> [i32; 4] {
        let (lw, lh) = (texture.level(0, level).width as f32, texture.level(0, level).height as f32);
        let us = ((s - s.floor()) * lw * 256.0).round_ties_even() as i32 - 128;
        let ut = ((t - t.floor()) * lh * 256.0).round_ties_even() as i32 - 128;
        let (i, j, a, b) = (us >> 8, ut >> 8, us & 255, ut & 255);
        std::array::from_fn(|c| {
            let row0 = lerp(texel(level, i, j)[c], texel(level, i + 1, j)[c], a);
            let row1 = lerp(texel(level, i, j + 1)[c], texel(level, i + 1, j + 1)[c], a);
            lerp(row0, row1, b)
        })
    };
    let sampler = SamplerState { min_filter: MinFilter::LinearMipmapLinear, ..Default::default() };
    assert_eq!(sampler.filter_precision, FilterPrecision::Unorm8);
    for _ in 0..200 {
        let coords: [Lanes; 3] = [
            std::array::from_fn(|_| rng.range(-2.0, 3.0)),
            std::array::from_fn(|_| rng.range(-2.0, 3.0)),
            [0.0; STAMP_LANES],
        ];
        let lambda: Lanes = std::array::from_fn(|_| rng.range(0.05, 2.95));
        let request =
            SampleRequest { coords: &coords, lanes: u16::MAX, lod: LodSource::Explicit(&lambda), unit_lod_bias: 0.0 };
        for result in
            [sample(&texture, &sampler, &request, &mut 0), sample_general(&texture, &sampler, &request, &mut 0)]
        {
            for lane in 0..STAMP_LANES {
                let (s, t, l) = (coords[0][lane], coords[1][lane], lambda[lane]);
                let (d1, f) = (l.floor() as u32, l - l.floor());
                let (c1, c2) = (bilinear(d1, s, t), bilinear(d1 + 1, s, t));
                let weight = (f * 256.0) as i32;
                for ch in 0..4 {
                    let expected = lerp(c1[ch], c2[ch], weight) as f32 / 255.0;
                    assert_eq!(result[ch][lane].to_bits(), expected.to_bits(), "lane {lane} s {s} t {t} λ {l} ch {ch}");
                }
            }
        }
    }
}
