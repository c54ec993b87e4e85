//! Reference cases of the colour sum (GL 2.1 section 3.9), separate specular and fog (3.10).
//!
//! Colour sum: per-vertex secondary colours with COLOR_SUM, with and without textures, saturation,
//! flat shading, and the lit secondary colour of SEPARATE_SPECULAR_COLOR (one- and two-sided,
//! modulated by a texture). Fog: each equation with the FRAGMENT_DEPTH source on a perspective
//! floor, the FOG_COORD source, fog over textures and the colour sum, alpha left alone, and
//! primitives crossing the eye plane under an orthographic projection.

use glam::{Mat4, Vec3};
use softgpu::{
    BlendFactor, ClearCommand, CullMode, FogCoordinate, FogMode, FogState, Light, LightingState, MagFilter, Material,
    MinFilter, RenderState, SamplerState, ShadeModel, TexCoordUnit, TexEnv, TexEnvMode, TextureFormat, TextureTarget,
    WrapMode,
};

use crate::case::{Case, CaseCommand, CaseDraw, CaseImage, CaseTexture, CaseTextureUnit, CaseVertex};

use crate::texture_cases::{fb, pixels, SIZE, TEXTURE_TOLERANCE as TOLERANCE};

/// 60° vertical field of view, near 0.5, far 50.
fn perspective() -> [f32; 16] {
    Mat4::perspective_rh_gl(60f32.to_radians(), 1.0, 0.5, 50.0).to_cols_array()
}

fn k(v: u32) -> f32 {
    (v % 256) as f32 / 255.0
}

/// A smooth RGBA8-exact 8×8 texture (low contrast between neighbours, so that filtering of
/// slightly different coordinates stays within the tolerance).
fn texture(seed: u32) -> CaseTexture {
    let (w, h) = (8, 8);
    let texels = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            [k(60 + x * 20 + seed * 7), k(200 - y * 18 + seed * 3), k(90 + (x + y) * 9), k(255 - x * 6 - y * 5)]
        })
        .collect();
    CaseTexture {
        target: TextureTarget::D2,
        format: TextureFormat::Rgba8,
        width: w,
        height: h,
        depth: 1,
        images: vec![CaseImage { level: 0, face: 0, texels }],
        generate_mipmaps: false,
    }
}

fn linear_unit(env: TexEnvMode) -> CaseTextureUnit {
    CaseTextureUnit {
        texture: Some(0),
        sampler: SamplerState {
            min_filter: MinFilter::Linear,
            mag_filter: MagFilter::Linear,
            wrap_s: WrapMode::Repeat,
            wrap_t: WrapMode::Repeat,
            ..Default::default()
        },
        env: TexEnv { mode: env, ..Default::default() },
        coords: TexCoordUnit::default(),
        shader: Default::default(),
    }
}

fn case(mechanism: &str, name: &str, textures: Vec<CaseTexture>, draw: CaseDraw) -> Case {
    Case {
        name: format!("{mechanism}/{name}"),
        mechanism: mechanism.to_string(),
        framebuffer: fb(),
        tolerance: TOLERANCE,
        textures,
        commands: vec![
            CaseCommand::Clear(ClearCommand {
                color: Some([0.1, 0.15, 0.2, 1.0]),
                depth: Some(1.0),
                ..Default::default()
            }),
            CaseCommand::Draw(draw),
        ],
    }
}

fn depth_tested() -> RenderState {
    let mut s = RenderState::default();
    s.depth.test_enabled = true;
    s
}

/// One corner of a quad: position, primary colour, secondary colour, fog coordinate, (s, t).
type Corner = ([f32; 3], [f32; 4], [f32; 4], f32, [f32; 2]);

/// Two triangles (0, 1, 2) and (0, 2, 3) of four corners.
fn quad(corners: [Corner; 4]) -> Vec<CaseVertex> {
    [0, 1, 2, 0, 2, 3]
        .iter()
        .map(|&i| {
            let (p, color, secondary_color, fog_coordinate, [s, t]) = corners[i];
            CaseVertex {
                position: [p[0], p[1], p[2], 1.0],
                color,
                secondary_color,
                fog_coordinate,
                texcoords: vec![[s, t, 0.0, 1.0]],
                ..Default::default()
            }
        })
        .collect()
}

const PRIMARY: [[f32; 4]; 4] = [[0.9, 0.6, 0.3, 0.8], [0.4, 0.8, 0.2, 0.6], [0.2, 0.3, 0.9, 1.0], [1.0, 1.0, 1.0, 0.4]];
const SECONDARY: [[f32; 4]; 4] =
    [[0.05, 0.3, 0.0, 1.0], [0.3, 0.0, 0.2, 0.0], [0.0, 0.1, 0.4, 0.5], [0.25, 0.25, 0.25, 1.0]];

/// The whole target in pixel units, with the given per-corner colours and fog coordinates and
/// (s, t) over [0, 1]².
fn screen_quad(primary: [[f32; 4]; 4], secondary: [[f32; 4]; 4], fog: [f32; 4]) -> Vec<CaseVertex> {
    let n = SIZE as f32;
    let p = [[0.0, 0.0], [n, 0.0], [n, n], [0.0, n]];
    let st = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    quad(std::array::from_fn(|i| ([p[i][0], p[i][1], 0.0], primary[i], secondary[i], fog[i], st[i])))
}

/// A floor y = −1 from z = −0.6 to −40 (eye space) under [`perspective`]: the lower half of the
/// target, |z_e| from about 1.7 at the bottom row to 40 at the horizon. The fog coordinate of each
/// corner is `fog`, (s, t) runs over [0, 2] × [0, 6].
fn floor(fog: [f32; 4]) -> Vec<CaseVertex> {
    let p = [[-20.0, -1.0, -0.6], [20.0, -1.0, -0.6], [20.0, -1.0, -40.0], [-20.0, -1.0, -40.0]];
    let st = [[0.0, 0.0], [2.0, 0.0], [2.0, 6.0], [0.0, 6.0]];
    quad(std::array::from_fn(|i| (p[i], PRIMARY[i], SECONDARY[i], fog[i], st[i])))
}

fn floor_draw(fog: Option<FogState>, vertices: Vec<CaseVertex>, units: Vec<CaseTextureUnit>) -> CaseDraw {
    CaseDraw {
        state: depth_tested(),
        projection: perspective(),
        vertices,
        texture_units: units,
        fog,
        ..Default::default()
    }
}

fn fog(mode: FogMode, coordinate: FogCoordinate) -> Option<FogState> {
    Some(FogState { mode, color: [0.7, 0.75, 0.8, 0.3], coordinate })
}

/// A sphere of radius 0.9 at (0, 0, −3) in eye space, `n × n` quads, with normals and (s, t)
/// from longitude and latitude.
fn sphere(n: u32) -> (Vec<CaseVertex>, Vec<u32>) {
    let mut vertices = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let theta = std::f32::consts::PI * j as f32 / n as f32;
            let phi = std::f32::consts::TAU * i as f32 / n as f32;
            let normal = Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
            let p = normal * 0.9;
            vertices.push(CaseVertex {
                position: [p.x, p.y, p.z - 3.0, 1.0],
                color: [0.8, 0.5, 0.3, 1.0],
                normal: normal.to_array(),
                texcoords: vec![[2.0 * i as f32 / n as f32, j as f32 / n as f32, 0.0, 1.0]],
                ..Default::default()
            });
        }
    }
    let mut indices = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            indices.extend_from_slice(&[a, a + n + 1, a + 1, a + 1, a + n + 1, a + n + 2]);
        }
    }
    (vertices, indices)
}

/// Lighting with one directional white-specular light from the upper left and a shiny red
/// material (the scene ambient GL's default).
fn shiny(separate_specular: bool) -> LightingState {
    let light = Light {
        enabled: true,
        ambient: [0.1, 0.1, 0.1, 1.0],
        diffuse: [0.7, 0.65, 0.6, 1.0],
        specular: [1.0, 1.0, 1.0, 1.0],
        position: [-0.4, 0.5, 0.77, 0.0],
        ..Default::default()
    };
    let material = Material {
        ambient: [0.3, 0.1, 0.1, 1.0],
        diffuse: [0.8, 0.25, 0.2, 0.9],
        specular: [0.9, 0.9, 0.8, 1.0],
        emission: [0.0, 0.0, 0.0, 1.0],
        shininess: 12.0,
    };
    LightingState {
        enabled: true,
        lights: vec![light],
        separate_specular,
        front: material,
        back: Material { diffuse: [0.2, 0.5, 0.8, 0.7], specular: [0.6, 0.9, 0.6, 1.0], shininess: 6.0, ..material },
        ..Default::default()
    }
}

fn sphere_draw(lighting: LightingState, units: Vec<CaseTextureUnit>) -> CaseDraw {
    let (vertices, indices) = sphere(12);
    CaseDraw {
        state: depth_tested(),
        projection: perspective(),
        lighting,
        vertices,
        indices: Some(indices),
        texture_units: units,
        ..Default::default()
    }
}

/// A paraboloid sheet z = −2.6 − 0.3 (x² + y²) over [−1.2, 1.2]², `n × n` quads wound clockwise
/// on the screen (back-facing) and with normals pointing away from the viewer, so that two-sided
/// lighting lights it with the back material and the negated (viewer-facing) normal.
fn back_facing_sheet(n: u32) -> (Vec<CaseVertex>, Vec<u32>) {
    let mut vertices = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let x = -1.2 + 2.4 * i as f32 / n as f32;
            let y = -1.2 + 2.4 * j as f32 / n as f32;
            let z = -2.6 - 0.3 * (x * x + y * y);
            let towards_viewer = Vec3::new(0.6 * x, 0.6 * y, 1.0).normalize();
            vertices.push(CaseVertex {
                position: [x, y, z, 1.0],
                normal: (-towards_viewer).to_array(),
                ..Default::default()
            });
        }
    }
    let mut indices = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            // (a, a + 1, a + n + 2) is counter-clockwise in x-right, y-up: reverse it.
            indices.extend_from_slice(&[a, a + n + 2, a + 1, a, a + n + 1, a + n + 2]);
        }
    }
    (vertices, indices)
}

/// Every colour sum and fog reference case.
pub fn fog_cases() -> Vec<Case> {
    let mut cases = color_sum_cases();
    cases.extend(separate_specular_cases());
    cases.extend(fog_depth_cases());
    cases.extend(fog_coordinate_cases());
    cases.extend(fog_combined_cases());
    cases
}

fn color_sum_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    let no_fog = [0.0; 4];
    let untextured = |color_sum: bool, primary, secondary| CaseDraw {
        projection: pixels(),
        vertices: screen_quad(primary, secondary, no_fog),
        color_sum,
        ..Default::default()
    };
    cases.push(case("color_sum", "untextured", vec![], untextured(true, PRIMARY, SECONDARY)));
    // The secondary colour is given but COLOR_SUM is off: the fragment keeps the primary colour.
    cases.push(case("color_sum", "disabled-ignores-secondary", vec![], untextured(false, PRIMARY, SECONDARY)));
    // Sums above 1 clamp per channel; the secondary alpha never reaches the fragment.
    let bright = [[0.9, 0.5, 0.2, 1.0], [0.6, 0.9, 0.7, 0.0], [0.8, 0.8, 0.8, 0.5], [0.5, 0.7, 0.9, 0.2]];
    cases.push(case("color_sum", "saturates", vec![], untextured(true, PRIMARY, bright)));
    // After texturing: MODULATE then the sum; REPLACE takes the texel (with its alpha), then the sum.
    for (name, env) in [("modulate", TexEnvMode::Modulate), ("replace-alpha", TexEnvMode::Replace)] {
        let d = CaseDraw { texture_units: vec![linear_unit(env)], ..untextured(true, PRIMARY, SECONDARY) };
        cases.push(case("color_sum", name, vec![texture(1)], d));
    }
    // Flat shading takes both colours from the provoking (last) vertex of each triangle (2.14.7).
    let d = CaseDraw {
        state: RenderState { shade_model: ShadeModel::Flat, ..Default::default() },
        ..untextured(true, PRIMARY, SECONDARY)
    };
    cases.push(case("color_sum", "flat-shaded", vec![], d));
    cases
}

fn separate_specular_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    cases.push(case("color_sum", "separate-specular", vec![], sphere_draw(shiny(true), vec![])));
    // The classic use: the texture modulates the diffuse colour only; the highlight stays white.
    for (name, separate) in [("separate-specular-modulate", true), ("single-color-modulate", false)] {
        let d = sphere_draw(shiny(separate), vec![linear_unit(TexEnvMode::Modulate)]);
        cases.push(case("color_sum", name, vec![texture(2)], d));
    }
    // Lit with SINGLE_COLOR the secondary colour is (0, 0, 0, 1): the vertex secondary colours and
    // COLOR_SUM change nothing.
    let (mut vertices, indices) = sphere(12);
    for (i, v) in vertices.iter_mut().enumerate() {
        v.secondary_color = SECONDARY[i % 4];
    }
    let d = CaseDraw { vertices, indices: Some(indices), color_sum: true, ..sphere_draw(shiny(false), vec![]) };
    cases.push(case("color_sum", "single-color-lit-ignores-secondary", vec![], d));
    // Flat shading: the provoking vertex's primary and secondary colours.
    let mut d = sphere_draw(shiny(true), vec![]);
    d.state.shade_model = ShadeModel::Flat;
    cases.push(case("color_sum", "separate-specular-flat", vec![], d));
    // Two-sided: back faces use the back material's specular with the negated normal.
    let (vertices, indices) = back_facing_sheet(8);
    let lighting = LightingState { two_sided: true, ..shiny(true) };
    let d = CaseDraw {
        state: RenderState { cull: CullMode::None, ..depth_tested() },
        projection: perspective(),
        lighting,
        vertices,
        indices: Some(indices),
        ..Default::default()
    };
    cases.push(case("color_sum", "separate-specular-two-sided", vec![], d));
    cases
}

fn fog_depth_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    let depth = FogCoordinate::FragmentDepth;
    for (name, mode) in [
        ("linear-depth", FogMode::Linear { start: 2.0, end: 25.0 }),
        ("exp-depth", FogMode::Exp { density: 0.12 }),
        ("exp2-depth", FogMode::Exp2 { density: 0.09 }),
        // start > end: fog thins with distance.
        ("linear-reversed-depth", FogMode::Linear { start: 30.0, end: 3.0 }),
    ] {
        cases.push(case("fog", name, vec![], floor_draw(fog(mode, depth), floor([0.0; 4]), vec![])));
    }
    // Fog interpolates smoothly under flat shading (only colours are flat).
    let mut d = floor_draw(fog(FogMode::Linear { start: 1.0, end: 30.0 }, depth), floor([0.0; 4]), vec![]);
    d.state.shade_model = ShadeModel::Flat;
    cases.push(case("fog", "linear-flat-shaded", vec![], d));
    // An orthographic quad crossing the eye plane z_e = 0 (z_e from −0.9 on the left to 0.3 on
    // the right): c = |z_e| of each fragment.
    let corners = [[-1.0, -1.0, -0.9], [1.0, -1.0, 0.3], [1.0, 1.0, 0.3], [-1.0, 1.0, -0.9]];
    let st = [[0.0, 0.0]; 4];
    let vertices = quad(std::array::from_fn(|i| (corners[i], PRIMARY[i], SECONDARY[i], 0.0, st[i])));
    let d = CaseDraw { vertices, fog: fog(FogMode::Exp { density: 3.0 }, depth), ..Default::default() };
    cases.push(case("fog", "exp-ortho-eye-plane", vec![], d));
    cases
}

fn fog_coordinate_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    let attribute = FogCoordinate::Attribute;
    let d = CaseDraw {
        projection: pixels(),
        vertices: screen_quad(PRIMARY, SECONDARY, [0.0, 6.0, 16.0, 10.0]),
        fog: fog(FogMode::Linear { start: 1.0, end: 14.0 }, attribute),
        ..Default::default()
    };
    cases.push(case("fog", "linear-coordinate", vec![], d));
    // The fog coordinate is interpolated perspective-correctly like any attribute.
    let d = floor_draw(fog(FogMode::Exp { density: 0.25 }, attribute), floor([0.5, 1.0, 12.0, 6.0]), vec![]);
    cases.push(case("fog", "exp-coordinate-perspective", vec![], d));
    // Negative coordinates: GL uses c as given (no absolute value), so f clamps to 1 below c = 0.
    let d = CaseDraw {
        projection: pixels(),
        vertices: screen_quad(PRIMARY, SECONDARY, [-10.0, 4.0, 10.0, -4.0]),
        fog: fog(FogMode::Linear { start: 0.0, end: 10.0 }, attribute),
        ..Default::default()
    };
    cases.push(case("fog", "linear-negative-coordinate", vec![], d));
    cases
}

fn fog_combined_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    let depth = FogCoordinate::FragmentDepth;
    // Fog after texturing.
    let d = floor_draw(
        fog(FogMode::Linear { start: 2.0, end: 30.0 }, depth),
        floor([0.0; 4]),
        vec![linear_unit(TexEnvMode::Modulate)],
    );
    cases.push(case("fog", "linear-modulate", vec![texture(3)], d));
    let d = floor_draw(
        fog(FogMode::Exp2 { density: 0.07 }, depth),
        floor([0.0; 4]),
        vec![linear_unit(TexEnvMode::Replace)],
    );
    cases.push(case("fog", "exp2-replace", vec![texture(4)], d));
    // Texturing, then the colour sum, then fog.
    let mut d =
        floor_draw(fog(FogMode::Exp { density: 0.1 }, depth), floor([0.0; 4]), vec![linear_unit(TexEnvMode::Modulate)]);
    d.color_sum = true;
    cases.push(case("fog", "color-sum-modulate", vec![texture(5)], d));
    // A lit sphere with separate specular and fog (|z_e| about 2.1 to 3.9); the specular is dim
    // enough that the colour sum stays below 1 (see `color-sum-saturated`).
    let mut lighting = shiny(true);
    lighting.front.specular = [0.35, 0.35, 0.3, 1.0];
    let mut d = sphere_draw(lighting, vec![linear_unit(TexEnvMode::Modulate)]);
    d.fog = fog(FogMode::Linear { start: 1.5, end: 4.5 }, depth);
    cases.push(case("fog", "separate-specular-linear", vec![texture(6)], d));
    // The colour sum saturates, then fog blends: 3.9 clamps the sum to [0, 1] before fog.
    let bright = [[0.9, 0.5, 0.2, 1.0], [0.6, 0.9, 0.7, 0.0], [0.8, 0.8, 0.8, 0.5], [0.5, 0.7, 0.9, 0.2]];
    let d = CaseDraw {
        projection: pixels(),
        vertices: screen_quad(PRIMARY, bright, [1.0, 3.0, 6.0, 2.0]),
        color_sum: true,
        fog: fog(FogMode::Linear { start: 0.0, end: 8.0 }, FogCoordinate::Attribute),
        ..Default::default()
    };
    cases.push(case("fog", "color-sum-saturated", vec![], d));
    // Fog leaves alpha alone: blended with SRC_ALPHA over the clear colour.
    let mut d = floor_draw(fog(FogMode::Exp { density: 0.15 }, depth), floor([0.0; 4]), vec![]);
    d.state.blend.enabled = true;
    d.state.blend.color.src_factor = BlendFactor::SrcAlpha;
    d.state.blend.color.dst_factor = BlendFactor::OneMinusSrcAlpha;
    cases.push(case("fog", "exp-alpha-blended", vec![], d));
    cases
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn at_least_twelve_uniquely_named_cases() {
        let cases = fog_cases();
        assert!(cases.len() >= 12);
        let mut names: Vec<&str> = cases.iter().map(|c| c.name.as_str()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), cases.len());
    }

    #[test]
    fn cases_round_trip_through_json() {
        for case in fog_cases() {
            let json = serde_json::to_string(&case).unwrap();
            let back: Case = serde_json::from_str(&json).unwrap();
            assert_eq!(back, case, "{}", case.name);
        }
    }
}
