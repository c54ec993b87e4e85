//! Procedural textures: checkers, bricks, fractal noise and normal maps, checked texel by texel.

use softgpu::{Texture, TextureFormat, TextureTarget};
use softgpu_scene::procedural::{
    bricks, bricks_height, checker, noise_height, normal_map_from_height, ProceduralError,
};

const RED: [f32; 4] = [1.0, 0.0, 0.0, 1.0];
const WHITE: [f32; 4] = [1.0, 1.0, 1.0, 1.0];
const GREY: [f32; 4] = [0.4, 0.4, 0.4, 1.0];

fn at(t: &Texture, i: u32, j: u32) -> [f32; 4] {
    t.level(0, 0).texel(i, j, 0)
}

fn height_at(t: &Texture, i: u32, j: u32) -> f32 {
    at(t, i, j)[0]
}

fn grey8(c: f32) -> f32 {
    (c * 255.0).round() / 255.0
}

#[test]
fn checker_squares_fall_on_known_texels() {
    let t = checker(64, 8, RED, WHITE).unwrap();
    assert_eq!((t.target(), t.format(), t.levels()), (TextureTarget::D2, TextureFormat::Rgba8, 7));
    assert!(t.is_level_defined(6), "mipmapped");
    // 8 texels per square; square (0, 0) is `a`.
    for (i, j, want) in
        [(0, 0, RED), (7, 7, RED), (8, 0, WHITE), (0, 8, WHITE), (8, 8, RED), (63, 63, RED), (63, 0, WHITE)]
    {
        assert_eq!(at(&t, i, j), want, "({i},{j})");
    }
    // Each square is uniform.
    for j in 16..24 {
        for i in 40..48 {
            assert_eq!(at(&t, i, j), WHITE, "({i},{j})");
        }
    }
    // The 8×8 level of an 8-square board averages... nothing: each texel is one square.
    assert_eq!(t.level(0, 3).texel(0, 0, 0), RED);
    assert_eq!(t.level(0, 3).texel(1, 0, 0), WHITE);
    // The 4×4 level averages 2×2 squares into pink.
    assert_eq!(t.level(0, 4).texel(0, 0, 0), [1.0, grey8(0.5), grey8(0.5), 1.0]);
    // Squares that do not divide the size: still 5 squares, the boundary at ⌊i·5/64⌋.
    let odd = checker(64, 5, RED, WHITE).unwrap();
    assert_eq!(at(&odd, 12, 0), RED);
    assert_eq!(at(&odd, 13, 0), WHITE);
}

#[test]
fn bricks_have_mortar_and_offset_rows() {
    // 4 rows of 16 texels, 4 columns of 32 texels; mortar 2/16 of a brick height = 2 texels.
    let t = bricks(128, 8, 4, 0.125, RED, GREY).unwrap();
    let is_brick = |i, j| at(&t, i, j) == RED;
    let is_mortar = |i, j| at(&t, i, j) == [grey8(0.4), grey8(0.4), grey8(0.4), 1.0];
    assert!(is_brick(16, 8) && is_brick(48, 8), "row 0 brick centres");
    // Horizontal joints at j = 0 and j = 16 (one texel each side).
    assert!(is_mortar(16, 0) && is_mortar(16, 15) && is_mortar(16, 16) && is_brick(16, 14) && is_brick(16, 1));
    // Row 0: vertical joints at i = 0, 32, 64, 96; row 1 offset by half a brick (16 texels).
    assert!(is_mortar(32, 8) && is_mortar(31, 8) && is_brick(30, 8) && is_brick(33, 8));
    assert!(is_brick(32, 24), "row 1 has a brick where row 0 has a joint");
    assert!(is_mortar(16, 24) && is_mortar(15, 24) && is_mortar(48, 24), "row 1's joints are half a brick over");
    assert!(is_brick(32, 40) == is_brick(32, 8) && is_mortar(32, 40), "row 2 lines up with row 0");
    // The height field matches the colour layout: 1 on bricks, 0 in mortar, a bevel between.
    let h = bricks_height(128, 8, 4, 0.125, 0.25).unwrap();
    assert_eq!(h.format(), TextureFormat::R16);
    assert_eq!(height_at(&h, 16, 8), 1.0);
    assert_eq!(height_at(&h, 32, 8), 0.0);
    assert_eq!(height_at(&h, 16, 0), 0.0);
    let bevel = height_at(&h, 16, 2);
    assert!(bevel > 0.0 && bevel < 1.0, "a texel beside the joint is on the bevel: {bevel}");
    assert!(height_at(&h, 16, 3) > bevel, "the bevel rises into the brick");
    for j in 0..128 {
        for i in 0..128 {
            assert_eq!(height_at(&h, i, j) > 0.0, is_brick(i, j), "({i},{j})");
        }
    }
    let sharp = bricks_height(128, 8, 4, 0.125, 0.0).unwrap();
    assert_eq!(height_at(&sharp, 16, 2), 1.0);
}

#[test]
fn noise_is_deterministic_seeded_bounded_and_tileable() {
    let size = 128;
    let a = noise_height(size, 5, 42, 4.0).unwrap();
    let b = noise_height(size, 5, 42, 4.0).unwrap();
    let c = noise_height(size, 5, 43, 4.0).unwrap();
    assert_eq!(a.format(), TextureFormat::R16);
    assert!(a.is_level_defined(a.levels() - 1));
    assert_eq!(a, b, "the same seed gives the same texels");
    let values: Vec<f32> = a.level(0, 0).texels.iter().map(|t| t[0]).collect();
    let differ = values.iter().zip(&c.level(0, 0).texels).filter(|(x, y)| (**x - y[0]).abs() > 0.01).count();
    assert!(differ > values.len() / 2, "another seed gives another field ({differ} texels differ)");
    let (lo, hi) = values.iter().fold((f32::MAX, f32::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    assert!(lo >= 0.0 && hi <= 1.0, "range [{lo}, {hi}]");
    assert!(hi - lo > 0.3, "the field has contrast: [{lo}, {hi}]");
    let mean = values.iter().sum::<f32>() / values.len() as f32;
    assert!((mean - 0.5).abs() < 0.1, "mean {mean}");
    // Tileable: across the wrap (column size−1 → 0, row size−1 → 0) the field steps no more than
    // between neighbours inside.
    let step = |i0: u32, j0: u32, i1: u32, j1: u32| (height_at(&a, i0, j0) - height_at(&a, i1, j1)).abs();
    let interior = (0..size)
        .flat_map(|j| (0..size - 1).map(move |i| (i, j)))
        .map(|(i, j)| step(i, j, i + 1, j).max(step(j, i, j, i + 1)))
        .fold(0.0f32, f32::max);
    let wrap_x = (0..size).map(|j| step(size - 1, j, 0, j)).fold(0.0f32, f32::max);
    let wrap_y = (0..size).map(|i| step(i, size - 1, i, 0)).fold(0.0f32, f32::max);
    assert!(wrap_x <= interior * 1.01 && wrap_y <= interior * 1.01, "wrap {wrap_x}, {wrap_y}; interior {interior}");
    // Far apart columns are not alike: the wrap continuity is not a constant field.
    let far = (0..size).map(|j| step(0, j, size / 2, j)).fold(0.0f32, f32::max);
    assert!(far > 4.0 * wrap_x, "far {far}, wrap {wrap_x}");
    // The left column continues the right one smoothly: extrapolating the last two columns
    // predicts the first about as well as inside.
    let predict = |i: u32, j: u32| {
        let (p, q) = (height_at(&a, (i + size - 2) % size, j), height_at(&a, (i + size - 1) % size, j));
        (2.0 * q - p - height_at(&a, i, j)).abs()
    };
    let across = (0..size).map(|j| predict(0, j)).fold(0.0f32, f32::max);
    let inside =
        (0..size).flat_map(|j| (2..size).map(move |i| (i, j))).map(|(i, j)| predict(i, j)).fold(0.0f32, f32::max);
    assert!(across <= inside * 1.01, "second difference across the seam {across}, inside {inside}");
}

#[test]
fn normal_maps_of_flat_and_ramped_heights() {
    let flat = checker(16, 1, [0.3; 4], [0.3; 4]).unwrap();
    let n = normal_map_from_height(&flat, 4.0).unwrap();
    assert_eq!(n.format(), TextureFormat::Rgba8);
    for j in 0..16 {
        for i in 0..16 {
            assert_eq!(at(&n, i, j), [grey8(0.5), grey8(0.5), 1.0, 1.0], "({i},{j})");
        }
    }
    assert_eq!(n.level(0, n.levels() - 1).texel(0, 0, 0), [grey8(0.5), grey8(0.5), 1.0, 1.0]);
    // A height rising toward +s tilts the normal toward −s: red below ½, green ½.
    let size = 32;
    let ramp: Vec<[f32; 4]> = (0..size * size).map(|k| [(k % size) as f32 / size as f32, 0.0, 0.0, 1.0]).collect();
    let ramp_s = Texture::from_rgba_2d(TextureFormat::R16, size, size, &ramp).unwrap();
    let ns = normal_map_from_height(&ramp_s, 0.5).unwrap();
    let c = at(&ns, 10, 10);
    // ∂h/∂s = 1: n = normalize(−0.5, 0, 1).
    let want = glam::Vec3::new(-0.5, 0.0, 1.0).normalize();
    assert!((c[0] - (want.x * 0.5 + 0.5)).abs() < 2.0 / 255.0, "{c:?}");
    assert_eq!(c[1], grey8(0.5));
    assert!((c[2] - (want.z * 0.5 + 0.5)).abs() < 2.0 / 255.0, "{c:?}");
    // The same ramp along t (rows): +Y convention, the normal tilts toward −t (green below ½).
    let ramp_t: Vec<[f32; 4]> = (0..size * size).map(|k| [(k / size) as f32 / size as f32, 0.0, 0.0, 1.0]).collect();
    let nt =
        normal_map_from_height(&Texture::from_rgba_2d(TextureFormat::R16, size, size, &ramp_t).unwrap(), 0.5).unwrap();
    let c = at(&nt, 10, 10);
    assert!(c[1] < 0.5 && c[0] == grey8(0.5), "{c:?}");
    // Bricks: the left edge of a brick slopes up toward +s, so its normal leans toward −s.
    let h = bricks_height(128, 8, 4, 0.125, 0.25).unwrap();
    let nb = normal_map_from_height(&h, 0.05).unwrap();
    assert!(at(&nb, 34, 8)[0] < 0.5 && at(&nb, 61, 8)[0] > 0.5, "{:?} {:?}", at(&nb, 34, 8), at(&nb, 61, 8));
}

#[test]
fn invalid_arguments_are_errors_not_panics() {
    assert!(matches!(checker(0, 1, RED, WHITE), Err(ProceduralError::InvalidSize { size: 0, max: 16384 })));
    assert!(matches!(bricks(20000, 2, 2, 0.1, RED, GREY), Err(ProceduralError::InvalidSize { .. })));
    assert!(checker(8, 9, RED, WHITE).is_err());
    assert!(bricks(8, 0, 2, 0.1, RED, GREY).is_err());
    assert!(bricks(8, 2, 2, -0.1, RED, GREY).is_err());
    assert!(bricks_height(8, 2, 2, 0.1, 1.0).is_err());
    assert!(noise_height(0, 1, 1, 1.0).is_err());
    assert!(noise_height(8, 17, 1, 1.0).is_err());
    assert!(noise_height(8, 1, 1, 0.0).is_err());
    assert!(noise_height(8, 1, 1, f32::NAN).is_err());
    let e = noise_height(8, 1, 1, 100.0).unwrap_err();
    assert!(e.to_string().contains("frequency"), "{e}");
    let cube = Texture::new(TextureTarget::Cube, TextureFormat::R16, 4, 4, 1).unwrap();
    assert!(normal_map_from_height(&cube, 1.0).is_err());
    let flat = checker(4, 1, RED, RED).unwrap();
    assert!(normal_map_from_height(&flat, f32::INFINITY).is_err());
}
