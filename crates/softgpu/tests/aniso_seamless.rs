//! Anisotropic filtering against the bounds of EXT_texture_filter_anisotropic, and seamless cube
//! filtering against ARB_seamless_cube_map, through the public sampler.

use softgpu::sampler::{sample, LodSource, SampleRequest};
use softgpu::*;

/// A texture whose mipmap level l is uniformly (l, 0, 0, 1): sampling reads λ back directly.
fn level_coded(size: u32) -> Texture {
    let mut t = Texture::new(TextureTarget::D2, TextureFormat::Rgba32F, size, size, 1).unwrap();
    for l in 0..t.levels() {
        let n = (t.level(0, l).width * t.level(0, l).height) as usize;
        t.upload(0, l, &vec![[l as f32, 0.0, 0.0, 1.0]; n]).unwrap();
    }
    t
}

/// Coordinates of a stamp with ds/dx = a and dt/dy = b per pixel (lanes as in target::LANE_XY).
fn stamp(a: f32, b: f32) -> [Lanes; 3] {
    let mut c = [[0.0f32; STAMP_LANES]; 3];
    for (lane, &(x, y)) in softgpu::target::LANE_XY.iter().enumerate() {
        c[0][lane] = 0.3 + a * x as f32;
        c[1][lane] = 0.4 + b * y as f32;
    }
    c
}

#[test]
fn anisotropic_lod_is_log2_of_pmax_over_n() {
    let size = 256;
    let texture = level_coded(size);
    for max_anisotropy in [1.0f32, 2.0, 4.0, 8.0, 16.0] {
        let sampler = SamplerState { min_filter: MinFilter::NearestMipmapLinear, max_anisotropy, ..Default::default() };
        for (px, py) in [(8.0f32, 1.0f32), (1.0, 8.0), (32.0, 2.0), (4.0, 4.0), (64.0, 1.5), (3.0, 1.0)] {
            let coords = stamp(px / size as f32, py / size as f32);
            let request =
                SampleRequest { coords: &coords, lanes: 0xffff, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
            let mut fetches = 0;
            let out = sample(&texture, &sampler, &request, &mut fetches);
            let (pmax, pmin) = (px.max(py), px.min(py));
            let n = (pmax / pmin).ceil().min(max_anisotropy);
            let expected = (pmax / n).log2().max(0.0);
            // The spec's bounds: between log2(Pmax / maxAniso) and log2(Pmax).
            let lambda = out[0][0];
            assert!(
                (lambda - expected).abs() < 1e-5,
                "aniso {max_anisotropy} P=({px},{py}): λ' {lambda}, want {expected}"
            );
            assert!(lambda >= (pmax / max_anisotropy).log2().max(0.0) - 1e-5 && lambda <= pmax.log2() + 1e-5);
            // N probes, each a 2-level NEAREST blend (2 fetches) where λ' is fractional.
            assert!(fetches >= 16 * n as u64, "{fetches} fetches for N = {n}");
        }
    }
}

#[test]
fn anisotropic_probes_average_along_the_major_axis() {
    // Vertical stripes, minified 8× in x only: isotropic filtering at λ = 3 blurs them into
    // the level-3 average; 8 probes at level 0 along x average the stripes themselves.
    let size = 64;
    let texels: Vec<[f32; 4]> =
        (0..size * size).map(|i| if (i % size) % 2 == 0 { [1.0; 4] } else { [0.0, 0.0, 0.0, 1.0] }).collect();
    let mut texture = Texture::from_rgba_2d(TextureFormat::Rgba32F, size, size, &texels).unwrap();
    texture.generate_mipmaps(false);
    let coords = stamp(8.0 / size as f32, 1.0 / size as f32);
    let request = SampleRequest { coords: &coords, lanes: 0xffff, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
    let aniso = SamplerState { min_filter: MinFilter::LinearMipmapLinear, max_anisotropy: 8.0, ..Default::default() };
    let mut fetches = 0;
    let out = sample(&texture, &aniso, &request, &mut fetches);
    for (lane, red) in out[0].iter().enumerate() {
        assert!((red - 0.5).abs() < 0.07, "lane {lane}: {red}");
    }
}

#[test]
fn seamless_linear_cube_filtering_crosses_face_edges() {
    let size = 4;
    let mut cube = Texture::new(TextureTarget::Cube, TextureFormat::Rgba32F, size, size, 1).unwrap();
    for face in 0..6u32 {
        cube.upload_face(face, 0, &vec![[face as f32, 0.0, 0.0, 1.0]; 16]).unwrap();
    }
    let sampler = SamplerState {
        min_filter: MinFilter::Linear,
        mag_filter: MagFilter::Linear,
        wrap_s: WrapMode::ClampToEdge,
        wrap_t: WrapMode::ClampToEdge,
        ..Default::default()
    };
    let seamless = SamplerState { seamless_cube: true, ..sampler };
    let read = |s: &SamplerState, dir: [f32; 3]| {
        let coords = [[dir[0]; STAMP_LANES], [dir[1]; STAMP_LANES], [dir[2]; STAMP_LANES]];
        let request = SampleRequest {
            coords: &coords,
            lanes: 1,
            lod: LodSource::Explicit(&[0.0; STAMP_LANES]),
            unit_lod_bias: 0.0,
        };
        sample(&cube, s, &request, &mut 0)[0][0]
    };
    // On the +X/+Z edge: +X (face 0) and +Z (face 4) share it. Without seamless only face 4's
    // texels are read (the direction selects +Z on the tie); seamless blends half and half.
    let edge = [1.0, 0.0, 1.0];
    assert_eq!(read(&sampler, edge), 4.0);
    assert!((read(&seamless, edge) - 2.0).abs() < 1e-5, "{}", read(&seamless, edge));
    // At a cube corner, three faces meet: the missing fourth texel is the average of the three.
    let corner = [1.0, 1.0, 1.0]; // selects +Z (ties go to Z); +X = 0, +Y = 2, +Z = 4
    let value = read(&seamless, corner);
    assert!((value - 2.0).abs() < 1e-5, "corner {value}");
    // Inside a face nothing changes.
    assert_eq!(read(&seamless, [0.1, 0.2, 1.0]), 4.0);
}
