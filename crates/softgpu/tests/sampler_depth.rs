//! The compared-depth kernel against the general per-lane path on random inputs: shadow maps in
//! D24 and D32F render targets (some tiles lazily filled) and stored depth textures, NEAREST and
//! LINEAR, every comparison and depth mode, references on stored depths exactly (ties) and NaN or
//! huge coordinates; `sample` and `sample_taps_sum` must give the bits and fetch counts of
//! `sample_general` (summed over the taps), and `sample_red` and `sample_taps_sum_red` those of
//! its red channel, on the detected SIMD variant and on the scalar one.

// Lane loops index several per-lane arrays at once (structure of arrays).
#![allow(clippy::needless_range_loop)]

use softgpu::sampler::{sample, sample_general, LodSource, SampleRequest};
use softgpu::sampler_depth::{covers, sample_red, sample_taps_sum, sample_taps_sum_red};
use softgpu::sampler_stamp::{set_kernel_path, KernelPath};
use softgpu::target::{DepthBuffer, DepthFormat, Framebuffer, FramebufferDescriptor};
use softgpu::{
    CompareFunction, DepthTextureMode, Lanes, MagFilter, MinFilter, SamplerState, Texture, TextureFormat,
    TextureTarget, WrapMode, STAMP_LANES,
};

mod common;
use common::Rng;

/// A shadow map and the depths it holds (row-major), so references can hit them exactly.
struct Map {
    texture: Texture,
    depths: Vec<f32>,
    size: u32,
}

/// A `size`² depth render target where about half the tiles are drawn (the others keep their
/// lazy fill, depth 1), with runs of equal depths.
fn target_map(rng: &mut Rng, size: u32, format: DepthFormat) -> Map {
    let descriptor =
        FramebufferDescriptor { width: size, height: size, color: None, depth: Some(format), stencil_bits: 0 };
    let mut fb = Framebuffer::new(descriptor).expect("valid framebuffer");
    let tiles = size.div_ceil(64);
    let drawn: Vec<bool> = (0..tiles * tiles).map(|_| rng.below(2) == 0).collect();
    let mut depths = vec![1.0f32; (size * size) as usize];
    let mut value = rng.unit();
    for y in 0..size {
        for x in 0..size {
            if !drawn[((y / 64) * tiles + x / 64) as usize] {
                continue;
            }
            if rng.below(3) == 0 {
                value = rng.unit();
            }
            let depth = match &mut fb.depth {
                Some(DepthBuffer::D24(s)) => {
                    let k = (value * 16_777_215.0) as u32;
                    s.set(x, y, k);
                    k as f32 / 16_777_215.0
                }
                Some(DepthBuffer::D32F(s)) => {
                    s.set(x, y, value);
                    value
                }
                None => unreachable!("a depth buffer was asked for"),
            };
            depths[(y * size + x) as usize] = depth;
        }
    }
    Map { texture: Texture::from_render_target(fb, true).expect("render target"), depths, size }
}

fn stored_map(rng: &mut Rng, size: u32, format: TextureFormat) -> Map {
    let mut texture = Texture::new(TextureTarget::D2, format, size, size, 1).expect("valid texture");
    let texels: Vec<[f32; 4]> = (0..size * size).map(|_| [rng.unit(); 4]).collect();
    texture.upload(0, 0, &texels).expect("level 0 fits");
    let depths = (0..size * size).map(|i| texture.level(0, 0).texel(i % size, i / size, 0)[0]).collect();
    Map { texture, depths, size }
}

/// A stamp's coordinates: a small patch of the map (one or a few texels a pixel), now and then
/// beyond the edges, a NaN, an infinity or a huge value; references mostly a stored depth
/// exactly, or just beside it, or anywhere in [−0.1, 1.1].
fn random_coords(rng: &mut Rng, map: &Map) -> [Lanes; 3] {
    let mut c = [[0.0f32; STAMP_LANES]; 3];
    let scale = 2f32.powf(rng.range(-3.0, 2.0)) / map.size as f32;
    let origin = [rng.range(-0.1, 1.1), rng.range(-0.1, 1.1)];
    for l in 0..STAMP_LANES {
        let (x, y) = ((l & 1) + (l >> 2 & 1) * 2, (l >> 1 & 1) + (l >> 3) * 2);
        c[0][l] = origin[0] + x as f32 * scale;
        c[1][l] = origin[1] + y as f32 * scale;
        let s = c[0][l].clamp(0.0, 1.0);
        let t = c[1][l].clamp(0.0, 1.0);
        let texel = |v: f32| ((v * map.size as f32) as u32).min(map.size - 1);
        let stored = map.depths[(texel(t) * map.size + texel(s)) as usize];
        c[2][l] = match rng.below(5) {
            0 | 1 => stored,
            2 => f32::from_bits(stored.to_bits().wrapping_add(rng.pick(&[1, u32::MAX]))),
            _ => rng.range(-0.1, 1.1),
        };
    }
    if rng.below(3) == 0 {
        let lane = rng.below(STAMP_LANES as u64) as usize;
        let axis = rng.below(3) as usize;
        c[axis][lane] = rng.pick(&[f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -1e9, 3e7, -0.0, 1.0, 0.0]);
    }
    c
}

fn random_sampler(rng: &mut Rng) -> SamplerState {
    let (min_filter, mag_filter) =
        rng.pick(&[(MinFilter::Linear, MagFilter::Linear), (MinFilter::Nearest, MagFilter::Nearest)]);
    SamplerState {
        wrap_s: WrapMode::ClampToEdge,
        wrap_t: WrapMode::ClampToEdge,
        wrap_r: rng.pick(&[WrapMode::ClampToEdge, WrapMode::Repeat]),
        min_filter,
        mag_filter,
        lod_bias: if rng.below(3) == 0 { rng.range(-2.0, 2.0) } else { 0.0 },
        compare: Some(rng.pick(&CompareFunction::ALL)),
        depth_mode: rng.pick(&[DepthTextureMode::Luminance, DepthTextureMode::Intensity, DepthTextureMode::Alpha]),
        ..Default::default()
    }
}

fn bits(v: &[Lanes; 4]) -> Vec<u32> {
    v.iter().flat_map(|ch| ch.iter().map(|x| x.to_bits())).collect()
}

fn bits1(v: &Lanes) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// The general path's sum over taps, as a program's loop would add them.
fn general_sum(
    map: &Map,
    sampler: &SamplerState,
    request: &SampleRequest<'_>,
    offsets: &[[f32; 2]],
) -> ([Lanes; 4], u64) {
    let (mut sum, mut fetches) = ([[0.0f32; STAMP_LANES]; 4], 0);
    for &[dx, dy] in offsets {
        let mut coords = *request.coords;
        for l in 0..STAMP_LANES {
            coords[0][l] = request.coords[0][l] + dx;
            coords[1][l] = request.coords[1][l] + dy;
        }
        let tap = sample_general(&map.texture, sampler, &SampleRequest { coords: &coords, ..*request }, &mut fetches);
        for ch in 0..4 {
            for l in 0..STAMP_LANES {
                sum[ch][l] += tap[ch][l];
            }
        }
    }
    (sum, fetches)
}

fn check(rng: &mut Rng, map: &Map, samplers: usize) {
    for _ in 0..samplers {
        let sampler = random_sampler(rng);
        assert!(covers(&map.texture, &sampler), "{sampler:?} must take the compared-depth kernel");
        for _ in 0..16 {
            let coords = random_coords(rng, map);
            let lanes = match rng.below(4) {
                0 => rng.next() as u16,
                1 => 1 << rng.below(16),
                _ => u16::MAX,
            };
            let request = SampleRequest { coords: &coords, lanes, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
            let texel = 1.0 / map.size as f32;
            let offsets: Vec<[f32; 2]> = (0..rng.below(17))
                .map(|k| [(k / 4) as f32 - 1.5, (k % 4) as f32 - 1.5].map(|o| o * texel * rng.pick(&[1.0, 0.7, 3.0])))
                .collect();
            let context = || format!("{sampler:?} lanes {lanes:#x} {coords:?} offsets {offsets:?}");
            let mut n_general = 0;
            let general = sample_general(&map.texture, &sampler, &request, &mut n_general);
            let (general_taps, n_general_taps) = general_sum(map, &sampler, &request, &offsets);
            for path in [KernelPath::Detect, KernelPath::Scalar] {
                set_kernel_path(path);
                let (mut n, mut n_taps) = (0, 0);
                let one = sample(&map.texture, &sampler, &request, &mut n);
                let taps = sample_taps_sum(&map.texture, &sampler, &request, &offsets, &mut n_taps);
                let (mut n_red, mut n_taps_red) = (0, 0);
                let one_red = sample_red(&map.texture, &sampler, &request, &mut n_red);
                let taps_red = sample_taps_sum_red(&map.texture, &sampler, &request, &offsets, &mut n_taps_red);
                set_kernel_path(KernelPath::Detect);
                assert_eq!(bits1(&one_red), bits1(&general[0]), "{path:?} red lookup: {}", context());
                assert_eq!(bits1(&taps_red), bits1(&general_taps[0]), "{path:?} red taps: {}", context());
                assert_eq!(
                    (n_red, n_taps_red),
                    (n_general, n_general_taps),
                    "{path:?} red fetch counts: {}",
                    context()
                );
                assert_eq!(bits(&one), bits(&general), "{path:?} lookup: {}\n{one:?}\n{general:?}", context());
                assert_eq!(
                    bits(&taps),
                    bits(&general_taps),
                    "{path:?} taps: {}\n{taps:?}\n{general_taps:?}",
                    context()
                );
                assert_eq!((n, n_taps), (n_general, n_general_taps), "{path:?} fetch counts: {}", context());
            }
        }
    }
}

#[test]
fn the_kernel_matches_the_general_path_on_render_targets() {
    let mut rng = Rng(0x5ad0);
    for format in [DepthFormat::D24, DepthFormat::D32F] {
        for size in [1, 7, 64, 67, 130, 200] {
            let map = target_map(&mut rng, size, format);
            check(&mut rng, &map, 30);
        }
    }
}

#[test]
fn the_kernel_matches_the_general_path_on_stored_depth_textures() {
    let mut rng = Rng(0x570d);
    for format in [TextureFormat::Depth16, TextureFormat::Depth24, TextureFormat::Depth32F] {
        for size in [1, 9, 32] {
            let map = stored_map(&mut rng, size, format);
            check(&mut rng, &map, 20);
        }
    }
}

#[test]
fn other_configurations_are_left_to_the_sampler() {
    let mut rng = Rng(0x07e4);
    let map = target_map(&mut rng, 64, DepthFormat::D24);
    let base = random_sampler(&mut rng);
    let uncovered = [
        SamplerState { wrap_s: WrapMode::ClampToBorder, ..base },
        SamplerState { wrap_t: WrapMode::Repeat, ..base },
        SamplerState { min_filter: MinFilter::LinearMipmapLinear, ..base },
        SamplerState { min_filter: MinFilter::Nearest, mag_filter: MagFilter::Linear, ..base },
        SamplerState { max_anisotropy: 4.0, ..base },
        SamplerState { compare: None, ..base },
    ];
    for sampler in uncovered {
        assert!(!covers(&map.texture, &sampler), "{sampler:?}");
        // The taps still sum what the sampler gives.
        let coords = random_coords(&mut rng, &map);
        let request = SampleRequest { coords: &coords, lanes: u16::MAX, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
        let offsets = [[0.01, -0.02], [0.0, 0.03]];
        let (general, n_general) = general_sum(&map, &sampler, &request, &offsets);
        let mut n = 0;
        assert_eq!(bits(&sample_taps_sum(&map.texture, &sampler, &request, &offsets, &mut n)), bits(&general));
        assert_eq!(n, n_general);
        let mut n_red = 0;
        let red = sample_taps_sum_red(&map.texture, &sampler, &request, &offsets, &mut n_red);
        assert_eq!((bits1(&red), n_red), (bits1(&general[0]), n_general), "{sampler:?}");
        let (mut n_one, mut n_one_red) = (0, 0);
        let one = sample_general(&map.texture, &sampler, &request, &mut n_one);
        let one_red = sample_red(&map.texture, &sampler, &request, &mut n_one_red);
        assert_eq!((bits1(&one_red), n_one_red), (bits1(&one[0]), n_one), "{sampler:?}");
    }
}

#[test]
fn stamps_straddling_stored_and_lazily_filled_tiles_agree() {
    // A 256² map whose tiles alternate drawn and lazily filled, over storage recycled from an
    // earlier map of the same size (as frames reuse it), so a filled tile's storage holds stale
    // depths; stamps centred where four tiles meet, on edges between two, and inside one.
    const SIZE: u32 = 256;
    let descriptor = FramebufferDescriptor {
        width: SIZE,
        height: SIZE,
        color: None,
        depth: Some(DepthFormat::D24),
        stencil_bits: 0,
    };
    let mut rng = Rng(0x7113);
    let mut earlier = Framebuffer::new(descriptor).expect("valid framebuffer");
    if let Some(DepthBuffer::D24(s)) = &mut earlier.depth {
        for y in 0..SIZE {
            for x in 0..SIZE {
                s.set(x, y, rng.below(1 << 24) as u32);
            }
        }
    }
    drop(earlier);
    let mut fb = Framebuffer::new(descriptor).expect("valid framebuffer");
    let mut depths = vec![1.0f32; (SIZE * SIZE) as usize];
    if let Some(DepthBuffer::D24(s)) = &mut fb.depth {
        for y in 0..SIZE {
            for x in 0..SIZE {
                if (x / 64 + y / 64) % 2 == 0 {
                    let k = rng.below(1 << 24) as u32;
                    s.set(x, y, k);
                    depths[(y * SIZE + x) as usize] = k as f32 / 16_777_215.0;
                }
            }
        }
    }
    let map = Map { texture: Texture::from_render_target(fb, true).expect("render target"), depths, size: SIZE };
    let texel = 1.0 / SIZE as f32;
    let centres =
        [(64.0, 64.0), (128.0, 192.0), (64.0, 100.0), (100.0, 128.0), (30.0, 30.0), (96.0, 32.0), (160.0, 96.0)];
    for &(cx, cy) in &centres {
        for _ in 0..20 {
            let sampler = random_sampler(&mut rng);
            let mut coords = [[0.0f32; STAMP_LANES]; 3];
            for l in 0..STAMP_LANES {
                coords[0][l] = (cx + rng.range(-3.0, 3.0)) * texel;
                coords[1][l] = (cy + rng.range(-3.0, 3.0)) * texel;
                coords[2][l] = rng.range(0.0, 1.0);
            }
            let request =
                SampleRequest { coords: &coords, lanes: u16::MAX, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
            let offsets: Vec<[f32; 2]> =
                (0..16).map(|k| [((k / 4) as f32 - 1.5) * texel, ((k % 4) as f32 - 1.5) * texel]).collect();
            let mut n = 0;
            let general = sample_general(&map.texture, &sampler, &request, &mut n);
            let (general_taps, _) = general_sum(&map, &sampler, &request, &offsets);
            let (mut a, mut b) = (0, 0);
            assert_eq!(
                bits(&sample(&map.texture, &sampler, &request, &mut a)),
                bits(&general),
                "{sampler:?} at {cx} {cy}"
            );
            let taps = sample_taps_sum(&map.texture, &sampler, &request, &offsets, &mut b);
            assert_eq!(bits(&taps), bits(&general_taps), "{sampler:?} taps at {cx} {cy}");
            let one_red = sample_red(&map.texture, &sampler, &request, &mut a);
            let taps_red = sample_taps_sum_red(&map.texture, &sampler, &request, &offsets, &mut b);
            assert_eq!(bits1(&one_red), bits1(&general[0]), "{sampler:?} red at {cx} {cy}");
            assert_eq!(bits1(&taps_red), bits1(&general_taps[0]), "{sampler:?} red taps at {cx} {cy}");
        }
    }
}

#[test]
fn each_tap_sum_reads_only_its_own_window() {
    // The taps' window is kept per thread between calls: a wide pattern (up to six lines per
    // axis), then narrower ones elsewhere on the map, must each give the general path's bits, as
    // if the window were new (nothing of the wider call's lines or results may be read).
    let mut rng = Rng(0x3a1d);
    let map = target_map(&mut rng, 200, DepthFormat::D24);
    let sampler = SamplerState {
        wrap_s: WrapMode::ClampToEdge,
        wrap_t: WrapMode::ClampToEdge,
        min_filter: MinFilter::Linear,
        mag_filter: MagFilter::Linear,
        compare: Some(CompareFunction::LessEqual),
        ..Default::default()
    };
    let texel = 1.0 / map.size as f32;
    let pattern = |n: usize| -> Vec<[f32; 2]> {
        let centre = (n as f32 - 1.0) / 2.0;
        (0..n * n).map(|k| [(k / n) as f32 - centre, (k % n) as f32 - centre].map(|o| o * texel)).collect()
    };
    for round in 0..60 {
        let offsets = pattern([5, 4, 1, 2, 3][round % 5]);
        let coords = random_coords(&mut rng, &map);
        let request = SampleRequest { coords: &coords, lanes: u16::MAX, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
        let (general, n_general) = general_sum(&map, &sampler, &request, &offsets);
        let mut n = 0;
        let red = sample_taps_sum_red(&map.texture, &sampler, &request, &offsets, &mut n);
        assert_eq!((bits1(&red), n), (bits1(&general[0]), n_general), "round {round}: {coords:?} {offsets:?}");
    }
}
