//! GL's per-vertex lighting (2.14.1): ambient, diffuse and specular terms of up to eight lights,
//! local or infinite lights and viewer, attenuation, spot lights, colour material and two-sided
//! lighting.

use glam::{Vec3, Vec4};

/// One light source (glLight), in eye coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct Light {
    /// GL_LIGHTi enable.
    pub enabled: bool,
    /// GL_AMBIENT, default (0, 0, 0, 1).
    pub ambient: [f32; 4],
    /// GL_DIFFUSE, default (0, 0, 0, 1) (light 0 in GL defaults to white; set it explicitly).
    pub diffuse: [f32; 4],
    /// GL_SPECULAR, default (0, 0, 0, 1).
    pub specular: [f32; 4],
    /// GL_POSITION in eye coordinates; w = 0 is a directional (infinite) light.
    pub position: [f32; 4],
    /// GL_SPOT_DIRECTION in eye coordinates.
    pub spot_direction: [f32; 3],
    /// GL_SPOT_EXPONENT, 0..=128.
    pub spot_exponent: f32,
    /// GL_SPOT_CUTOFF in degrees: 0..=90, or 180 for no spot.
    pub spot_cutoff: f32,
    /// GL_CONSTANT_ATTENUATION.
    pub constant_attenuation: f32,
    /// GL_LINEAR_ATTENUATION.
    pub linear_attenuation: f32,
    /// GL_QUADRATIC_ATTENUATION.
    pub quadratic_attenuation: f32,
}

impl Default for Light {
    fn default() -> Self {
        Light {
            enabled: false,
            ambient: [0.0, 0.0, 0.0, 1.0],
            diffuse: [0.0, 0.0, 0.0, 1.0],
            specular: [0.0, 0.0, 0.0, 1.0],
            position: [0.0, 0.0, 1.0, 0.0],
            spot_direction: [0.0, 0.0, -1.0],
            spot_exponent: 0.0,
            spot_cutoff: 180.0,
            constant_attenuation: 1.0,
            linear_attenuation: 0.0,
            quadratic_attenuation: 0.0,
        }
    }
}

/// Material of one face (glMaterial).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct Material {
    /// GL_AMBIENT, default (0.2, 0.2, 0.2, 1).
    pub ambient: [f32; 4],
    /// GL_DIFFUSE, default (0.8, 0.8, 0.8, 1); its alpha is the lit alpha.
    pub diffuse: [f32; 4],
    /// GL_SPECULAR, default (0, 0, 0, 1).
    pub specular: [f32; 4],
    /// GL_EMISSION, default (0, 0, 0, 1).
    pub emission: [f32; 4],
    /// GL_SHININESS, 0..=128.
    pub shininess: f32,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            ambient: [0.2, 0.2, 0.2, 1.0],
            diffuse: [0.8, 0.8, 0.8, 1.0],
            specular: [0.0, 0.0, 0.0, 1.0],
            emission: [0.0, 0.0, 0.0, 1.0],
            shininess: 0.0,
        }
    }
}

/// Which faces glColorMaterial affects.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Face {
    /// The front material.
    Front,
    /// The back material.
    Back,
    /// Both materials.
    #[default]
    FrontAndBack,
}

/// Which material property tracks the vertex colour (glColorMaterial's mode).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum ColorMaterialMode {
    /// GL_AMBIENT.
    Ambient,
    /// GL_DIFFUSE.
    Diffuse,
    /// GL_SPECULAR.
    Specular,
    /// GL_EMISSION.
    Emission,
    /// GL_AMBIENT_AND_DIFFUSE (GL's default mode).
    #[default]
    AmbientAndDiffuse,
}

/// GL_COLOR_MATERIAL: the vertex colour replaces a material property.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct ColorMaterial {
    /// The faces affected.
    pub face: Face,
    /// The property replaced.
    pub mode: ColorMaterialMode,
}

/// Everything GL lighting reads.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct LightingState {
    /// GL_LIGHTING.
    pub enabled: bool,
    /// The lights, at most 8 (GL_MAX_LIGHTS); disabled ones contribute nothing.
    pub lights: Vec<Light>,
    /// GL_LIGHT_MODEL_AMBIENT, default (0.2, 0.2, 0.2, 1).
    pub model_ambient: [f32; 4],
    /// GL_LIGHT_MODEL_LOCAL_VIEWER: the viewer at the eye origin rather than at (0, 0, ∞).
    pub local_viewer: bool,
    /// GL_LIGHT_MODEL_TWO_SIDE: back faces lit with the back material and the negated normal.
    pub two_sided: bool,
    /// GL_LIGHT_MODEL_COLOR_CONTROL = SEPARATE_SPECULAR_COLOR: the specular terms go to the
    /// secondary colour instead of the primary (SINGLE_COLOR when false, GL's initial value).
    pub separate_specular: bool,
    /// GL_NORMALIZE: normalize eye-space normals before lighting.
    pub normalize: bool,
    /// The front material.
    pub front: Material,
    /// The back material.
    pub back: Material,
    /// GL_COLOR_MATERIAL, if enabled.
    pub color_material: Option<ColorMaterial>,
}

impl Default for LightingState {
    fn default() -> Self {
        LightingState {
            enabled: false,
            lights: Vec::new(),
            model_ambient: [0.2, 0.2, 0.2, 1.0],
            local_viewer: false,
            two_sided: false,
            separate_specular: false,
            normalize: false,
            front: Material::default(),
            back: Material::default(),
            color_material: None,
        }
    }
}

/// The lit colours of one vertex, each clamped to [0, 1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LitColors {
    /// Primary colour for front-facing polygons.
    pub front: [f32; 4],
    /// Primary colour for back-facing polygons (meaningful when two-sided lighting is on).
    pub back: [f32; 4],
    /// Secondary colour for front-facing polygons: the specular terms with
    /// [`LightingState::separate_specular`], else (0, 0, 0, 1); its alpha is always 1.
    pub front_secondary: [f32; 4],
    /// Secondary colour for back-facing polygons.
    pub back_secondary: [f32; 4],
}

/// Lights one vertex: `eye` is its eye-space position, `normal` its eye-space normal (normalized
/// here if `state.normalize`), `color` the vertex's current colour (used by colour material).
///
/// This is the RGBA lighting equation of the GL 2.1 specification, section 2.14.1, evaluated in
/// `f32`. With `SINGLE_COLOR`:
///
/// ```text
/// c_pri = e_cm + a_cm * a_cs
///   + Σ_i att_i spot_i [ a_cm * a_cli + (n ⊙ VP_pli) d_cm * d_cli + f_i (n ⊙ ĥ_i)^s_rm s_cm * s_cli ]
/// c_sec = (0, 0, 0, 1)
/// ```
///
/// With `SEPARATE_SPECULAR_COLOR` ([`LightingState::separate_specular`]) the specular summands
/// `att_i spot_i f_i (n ⊙ ĥ_i)^s_rm s_cm * s_cli` form `c_sec` (alpha 1) and leave `c_pri`.
///
/// with `x ⊙ y = max(x · y, 0)`, `f_i = 1` exactly when `n ⊙ VP_pli ≠ 0`, `ĥ_i` the normalized
/// `VP_pli + VP_e` (local viewer) or `VP_pli + (0, 0, 1)` (infinite viewer), the attenuation
/// `1 / (k0 + k1 d + k2 d²)` of a local light (position `w ≠ 0`, `d = ‖VP_pli‖`) and 1 for a
/// directional one, and the spotlight factor of equation 2.5. The alpha is that of `d_cm`. The
/// colours are clamped to [0, 1] (2.14.6). With two-sided lighting the back colour uses the back
/// material and `-n`; otherwise it equals the front colour. Colour material substitutes `color`
/// for the selected property of the selected face(s) (2.14.3).
///
/// With `state.enabled` false the primary result is the current colour, clamped (2.14.1, 2.14.6),
/// and the secondary (0, 0, 0, 1): the caller assigns the current secondary colour instead.
///
/// Degenerate input (a zero normal or spot direction, a vertex at a local light, a light at the
/// eye with a local viewer, zero attenuation factors, an eye `w` of 0) gives finite colours: zero
/// vectors stay zero instead of normalizing to NaN, an infinite attenuation saturates to
/// `f32::MAX`, and any NaN left clamps to 0.
pub fn light_vertex(state: &LightingState, eye: Vec4, normal: Vec3, color: [f32; 4]) -> LitColors {
    const NO_SECONDARY: [f32; 4] = [0.0, 0.0, 0.0, 1.0];
    if !state.enabled {
        let c = clamp_color(color);
        return LitColors { front: c, back: c, front_secondary: NO_SECONDARY, back_secondary: NO_SECONDARY };
    }

    let n = if state.normalize { unit(normal).0 } else { normal };
    let two_sided = state.two_sided;
    let front_material = tracked_material(&state.front, state.color_material, Face::Front, color);
    let back_material =
        if two_sided { tracked_material(&state.back, state.color_material, Face::Back, color) } else { front_material };

    // V, the vertex, as a 3D point. GL leaves lighting undefined for w_e = 0; use xyz then.
    let v = if eye.w != 0.0 { eye.truncate() / eye.w } else { eye.truncate() };
    // VP_e, the unit vector from V to the eye (0, 0, 0, 1), or (0, 0, 1) for the viewer at
    // (0, 0, ∞) (equation 2.3).
    let vp_e = if state.local_viewer { unit(-v).0 } else { Vec3::Z };

    let separate = state.separate_specular;
    let mut front = scene_color(&front_material, state.model_ambient);
    let mut back = if two_sided { scene_color(&back_material, state.model_ambient) } else { front };
    let mut front_specular = Vec3::ZERO;
    let mut back_specular = Vec3::ZERO;

    for light in state.lights.iter().filter(|light| light.enabled) {
        let geometry = LightGeometry::new(light, v, vp_e);
        if geometry.scale == 0.0 {
            // att · spot = 0: the whole i-th term vanishes (and 0 · ∞ must not make a NaN).
            continue;
        }
        let add = |primary: &mut Vec3, secondary: &mut Vec3, n: Vec3, m: &Material| {
            let (ambient_diffuse, specular) = light_term(light, &geometry, n, m);
            if separate {
                *primary += geometry.scale * ambient_diffuse;
                *secondary += geometry.scale * specular;
            } else {
                *primary += geometry.scale * (ambient_diffuse + specular);
            }
        };
        add(&mut front, &mut front_specular, n, &front_material);
        if two_sided {
            add(&mut back, &mut back_specular, -n, &back_material);
        }
    }

    let front = clamp_color(front.extend(front_material.diffuse[3]).to_array());
    let back = if two_sided { clamp_color(back.extend(back_material.diffuse[3]).to_array()) } else { front };
    let front_secondary = clamp_color(front_specular.extend(1.0).to_array());
    let back_secondary = if two_sided { clamp_color(back_specular.extend(1.0).to_array()) } else { front_secondary };
    LitColors { front, back, front_secondary, back_secondary }
}

/// The per-light quantities that do not depend on the normal or the material, shared by the front
/// and back colours.
struct LightGeometry {
    /// VP_pli, the unit vector from the vertex to the light (zero if they coincide).
    vp: Vec3,
    /// ĥ_i, the normalized half vector (equation 2.3).
    h: Vec3,
    /// att_i · spot_i (equations 2.4 and 2.5).
    scale: f32,
}

impl LightGeometry {
    fn new(light: &Light, v: Vec3, vp_e: Vec3) -> Self {
        let p = Vec4::from_array(light.position);
        let (vp, att) = if p.w != 0.0 {
            // A local light: VP_pli points from V to the light's 3D position P/w.
            let (vp, distance) = unit(p.truncate() / p.w - v);
            let k = light.constant_attenuation
                + light.linear_attenuation * distance
                + light.quadratic_attenuation * distance * distance;
            (vp, saturating_reciprocal(k))
        } else {
            // A directional light: VP_pli is its direction; no attenuation.
            (unit(p.truncate()).0, 1.0)
        };
        let spot = spot_factor(light, vp);
        let h = unit(vp + vp_e).0;
        LightGeometry { vp, h, scale: att * spot }
    }
}

/// The i-th summand of the lighting equation for normal `n` and material `m`, RGB only and
/// before the factor att_i · spot_i: the ambient and diffuse part, and the specular part.
fn light_term(light: &Light, geometry: &LightGeometry, n: Vec3, m: &Material) -> (Vec3, Vec3) {
    let n_dot_vp = n.dot(geometry.vp);
    let term = rgb(m.ambient) * rgb(light.ambient) + n_dot_vp.max(0.0) * (rgb(m.diffuse) * rgb(light.diffuse));
    // f_i = 1 iff n ⊙ VP_pli ≠ 0, i.e. n · VP_pli > 0 (equation 2.2).
    let specular = if n_dot_vp > 0.0 {
        let n_dot_h = n.dot(geometry.h).max(0.0);
        n_dot_h.powf(m.shininess) * (rgb(m.specular) * rgb(light.specular))
    } else {
        Vec3::ZERO
    };
    (term, specular)
}

/// e_cm + a_cm * a_cs, the part of the colour that does not depend on the lights.
fn scene_color(m: &Material, model_ambient: [f32; 4]) -> Vec3 {
    rgb(m.emission) + rgb(m.ambient) * rgb(model_ambient)
}

/// spot_i, equation 2.5: 1 for a cutoff of 180°; otherwise `(PV ⊙ ŝ)^s_rl` for a vertex inside the
/// cone (`PV · ŝ ≥ cos c_rl`) and 0 outside it, where PV = -VP_pli points from the light to the
/// vertex.
///
/// The cone test uses the unclamped cosine. This differs from the letter of equation 2.5, which
/// compares the clamped `PV ⊙ ŝ`, only for a 90° cutoff, where the letter would put the whole
/// half-space behind the light inside the cone (lit with spot = 0⁰ = 1 for exponent 0); here, as in
/// Mesa, a vertex more than 90° off the spot axis is outside.
fn spot_factor(light: &Light, vp: Vec3) -> f32 {
    if light.spot_cutoff == 180.0 {
        return 1.0;
    }
    let s = unit(Vec3::from_array(light.spot_direction)).0;
    let pv_dot_s = (-vp).dot(s);
    if pv_dot_s >= cos_degrees(light.spot_cutoff) {
        pv_dot_s.max(0.0).powf(light.spot_exponent)
    } else {
        // Outside the cone, or NaN from undefined input.
        0.0
    }
}

/// cos of an angle in degrees, computed in f64 and rounded, so that cos 60° is exactly 0.5 and
/// cos 90° exactly 0 (the vertices at exactly 90° off the spot axis are on the cone).
fn cos_degrees(degrees: f32) -> f32 {
    if degrees == 90.0 {
        0.0
    } else {
        f64::from(degrees).to_radians().cos() as f32
    }
}

/// The unit vector in `v`'s direction and `v`'s length; a zero (or non-finite-length) vector gives
/// the zero vector rather than NaN.
fn unit(v: Vec3) -> (Vec3, f32) {
    let length = v.length();
    if length > 0.0 && length.is_finite() {
        (v / length, length)
    } else {
        (Vec3::ZERO, length)
    }
}

/// 1 / x, with an infinite result (x = 0, from zero attenuation factors or a vertex at the light)
/// saturated to `f32::MAX` and a NaN one (from undefined input) replaced by 0.
fn saturating_reciprocal(x: f32) -> f32 {
    let r = 1.0 / x;
    if r.is_nan() {
        0.0
    } else {
        r.clamp(-f32::MAX, f32::MAX)
    }
}

/// The material of `face` with colour material applied: `color` replaces the tracked property
/// when `color_material` selects this face.
fn tracked_material(
    material: &Material,
    color_material: Option<ColorMaterial>,
    face: Face,
    color: [f32; 4],
) -> Material {
    let mut m = *material;
    if let Some(cm) = color_material {
        if cm.face == face || cm.face == Face::FrontAndBack {
            match cm.mode {
                ColorMaterialMode::Ambient => m.ambient = color,
                ColorMaterialMode::Diffuse => m.diffuse = color,
                ColorMaterialMode::Specular => m.specular = color,
                ColorMaterialMode::Emission => m.emission = color,
                ColorMaterialMode::AmbientAndDiffuse => {
                    m.ambient = color;
                    m.diffuse = color;
                }
            }
        }
    }
    m
}

/// The RGB part of an RGBA colour.
fn rgb(c: [f32; 4]) -> Vec3 {
    Vec3::new(c[0], c[1], c[2])
}

/// Clamps each component to [0, 1] (2.14.6); NaN becomes 0.
fn clamp_color(c: [f32; 4]) -> [f32; 4] {
    // Written out rather than `clamp`, which keeps NaN (and -0.0).
    c.map(|x| if x > 0.0 { x.min(1.0) } else { 0.0 })
}

#[cfg(test)]
mod tests {
    //! Each expected value is worked out by hand from the 2.14.1 equation with explicit numbers.

    use super::*;

    const EPS: f32 = 1e-6;

    fn assert_color(actual: [f32; 4], expected: [f32; 4]) {
        for (a, e) in actual.iter().zip(expected) {
            assert!(a.is_finite(), "non-finite component in {actual:?}");
            assert!((a - e).abs() <= EPS, "got {actual:?}, expected {expected:?}");
        }
    }

    fn assert_in_unit_range(c: [f32; 4]) {
        for x in c {
            assert!(x.is_finite() && (0.0..=1.0).contains(&x), "{c:?} is not a clamped colour");
        }
    }

    /// A material with every term zero and the given diffuse alpha.
    fn black_material(alpha: f32) -> Material {
        Material {
            ambient: [0.0, 0.0, 0.0, 1.0],
            diffuse: [0.0, 0.0, 0.0, alpha],
            specular: [0.0, 0.0, 0.0, 1.0],
            emission: [0.0, 0.0, 0.0, 1.0],
            shininess: 0.0,
        }
    }

    /// Lighting on, no scene ambient, the given material on both faces and the given lights.
    fn state(material: Material, lights: Vec<Light>) -> LightingState {
        LightingState {
            enabled: true,
            lights,
            model_ambient: [0.0, 0.0, 0.0, 1.0],
            front: material,
            back: material,
            ..Default::default()
        }
    }

    fn light(position: [f32; 4]) -> Light {
        Light { enabled: true, position, ..Default::default() }
    }

    /// An enabled light with white diffuse only.
    fn diffuse_light(position: [f32; 4]) -> Light {
        Light { diffuse: [1.0, 1.0, 1.0, 1.0], ..light(position) }
    }

    /// An enabled light with white specular only.
    fn specular_light(position: [f32; 4]) -> Light {
        Light { specular: [1.0, 1.0, 1.0, 1.0], ..light(position) }
    }

    const ORIGIN: Vec4 = Vec4::new(0.0, 0.0, 0.0, 1.0);
    const WHITE: [f32; 4] = [1.0, 1.0, 1.0, 1.0];

    fn front(s: &LightingState, eye: Vec4, normal: Vec3) -> [f32; 4] {
        light_vertex(s, eye, normal, WHITE).front
    }

    #[test]
    fn lighting_disabled_passes_the_clamped_current_colour() {
        let s = LightingState::default();
        let lit = light_vertex(&s, ORIGIN, Vec3::Z, [1.5, -0.5, 0.25, 2.0]);
        assert_color(lit.front, [1.0, 0.0, 0.25, 1.0]);
        assert_color(lit.back, [1.0, 0.0, 0.25, 1.0]);
    }

    #[test]
    fn no_lights_gives_emission_plus_scene_ambient() {
        // c = e_cm + a_cm * a_cs = (0.1, 0.2, 0.3) + (0.5, 0.5, 0.5) * (0.2, 0.4, 0.6).
        let m = Material {
            ambient: [0.5, 0.5, 0.5, 1.0],
            diffuse: [0.8, 0.8, 0.8, 0.75],
            emission: [0.1, 0.2, 0.3, 1.0],
            ..Default::default()
        };
        let s = LightingState { model_ambient: [0.2, 0.4, 0.6, 1.0], ..state(m, vec![]) };
        assert_color(front(&s, ORIGIN, Vec3::Z), [0.2, 0.4, 0.6, 0.75]);
    }

    #[test]
    fn gl_defaults_with_one_white_light() {
        // Default material and scene ambient, light 0's GL defaults (white diffuse and specular),
        // n facing the light: c = 0.2 · 0.2 + 0.8 · 1 + (n ⊙ ĥ)^0 · 0 = 0.84, alpha 1.
        let l = Light { diffuse: WHITE, specular: WHITE, ..light([0.0, 0.0, 1.0, 0.0]) };
        let s = LightingState { enabled: true, lights: vec![l], ..Default::default() };
        assert_color(front(&s, ORIGIN, Vec3::Z), [0.84, 0.84, 0.84, 1.0]);
    }

    #[test]
    fn directional_light_facing_the_normal() {
        // e + a_cm * a_cs + [a_cm * a_cl + 1 · d_cm * d_cl]:
        // (0.1, 0, 0) + (0.2, 0.2, 0.2) * 0.5 + [(0.2, 0.2, 0.2) * (0.25, 0.5, 1)
        //   + (0.8, 0.6, 0.4) * (0.5, 1, 0.25)] = (0.1 + 0.1 + 0.05 + 0.4, 0.1 + 0.1 + 0.6,
        //   0.1 + 0.2 + 0.1).
        let m = Material {
            ambient: [0.2, 0.2, 0.2, 1.0],
            diffuse: [0.8, 0.6, 0.4, 0.5],
            emission: [0.1, 0.0, 0.0, 1.0],
            ..Default::default()
        };
        let l = Light { ambient: [0.25, 0.5, 1.0, 1.0], diffuse: [0.5, 1.0, 0.25, 1.0], ..light([0.0, 0.0, 1.0, 0.0]) };
        let s = LightingState { model_ambient: [0.5, 0.5, 0.5, 1.0], ..state(m, vec![l]) };
        assert_color(front(&s, ORIGIN, Vec3::Z), [0.65, 0.8, 0.4, 0.5]);
    }

    #[test]
    fn directional_light_direction_is_normalized() {
        // P = (0, 3, 4, 0): VP = (0, 0.6, 0.8), n · VP = 0.8, c = 0.8 · d_cm = 0.8 · 0.5.
        let m = Material { diffuse: [0.5, 0.5, 0.5, 1.0], ..black_material(1.0) };
        let s = state(m, vec![diffuse_light([0.0, 3.0, 4.0, 0.0])]);
        assert_color(front(&s, ORIGIN, Vec3::Z), [0.4, 0.4, 0.4, 1.0]);
        // The vertex position does not matter for a directional light.
        assert_color(front(&s, Vec4::new(5.0, -7.0, 2.0, 1.0), Vec3::Z), [0.4, 0.4, 0.4, 1.0]);
    }

    #[test]
    fn light_at_90_degrees_gives_no_diffuse_and_no_specular() {
        // n · VP = 0, so the diffuse term is 0 and f = 0 kills the specular term even though
        // (n ⊙ ĥ)^0 would be 1. The light's ambient term remains: 0.5 · 0.25.
        let m = Material {
            ambient: [0.5, 0.5, 0.5, 1.0],
            diffuse: [1.0, 1.0, 1.0, 1.0],
            specular: [1.0, 1.0, 1.0, 1.0],
            ..black_material(1.0)
        };
        let l =
            Light { ambient: [0.25, 0.25, 0.25, 1.0], diffuse: WHITE, specular: WHITE, ..light([1.0, 0.0, 0.0, 0.0]) };
        let s = state(m, vec![l]);
        assert_color(front(&s, ORIGIN, Vec3::Z), [0.125, 0.125, 0.125, 1.0]);
    }

    #[test]
    fn light_behind_the_surface_gives_ambient_only() {
        let m = Material {
            ambient: [1.0, 1.0, 1.0, 1.0],
            diffuse: [1.0, 1.0, 1.0, 1.0],
            specular: [1.0, 1.0, 1.0, 1.0],
            ..black_material(1.0)
        };
        let l =
            Light { ambient: [0.1, 0.2, 0.3, 1.0], diffuse: WHITE, specular: WHITE, ..light([0.0, 0.0, -1.0, 0.0]) };
        let s = state(m, vec![l]);
        assert_color(front(&s, ORIGIN, Vec3::Z), [0.1, 0.2, 0.3, 1.0]);
    }

    #[test]
    fn specular_needs_f_even_when_the_half_vector_faces_the_normal() {
        // VP = (0.6, 0, -0.8): n · VP = -0.8 < 0 so f = 0, although ĥ ∝ (0.6, 0, 0.2) has
        // n · ĥ > 0.
        let m = Material { specular: [1.0, 1.0, 1.0, 1.0], shininess: 1.0, ..black_material(1.0) };
        let s = state(m, vec![specular_light([0.6, 0.0, -0.8, 0.0])]);
        assert_color(front(&s, ORIGIN, Vec3::Z), [0.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn specular_with_infinite_viewer() {
        // VP = (0, 0.6, 0.8), h = VP + (0, 0, 1) = (0, 0.6, 1.8), |h|² = 3.6,
        // (n · ĥ)² = 1.8² / 3.6 = 0.9; s_cm = (1, 0.5, 0.25).
        let m = Material { specular: [1.0, 0.5, 0.25, 1.0], shininess: 2.0, ..black_material(0.5) };
        let s = state(m, vec![specular_light([0.0, 0.6, 0.8, 0.0])]);
        assert_color(front(&s, ORIGIN, Vec3::Z), [0.9, 0.45, 0.225, 0.5]);
        // The infinite viewer ignores the vertex position.
        let eye = Vec4::new(-3.0, 0.0, -4.0, 1.0);
        assert_color(front(&s, eye, Vec3::Z), [0.9, 0.45, 0.225, 0.5]);
    }

    #[test]
    fn specular_with_local_viewer() {
        // Light along +z: VP = (0, 0, 1). Vertex V = (-3, 0, -4): VP_e = (0.6, 0, 0.8),
        // h = (0.6, 0, 1.8), (n · ĥ)² = 0.9. With the infinite viewer h = (0, 0, 2), n · ĥ = 1.
        let m = Material { specular: [1.0, 1.0, 1.0, 1.0], shininess: 2.0, ..black_material(1.0) };
        let infinite = state(m, vec![specular_light([0.0, 0.0, 1.0, 0.0])]);
        let local = LightingState { local_viewer: true, ..infinite.clone() };
        let eye = Vec4::new(-3.0, 0.0, -4.0, 1.0);
        assert_color(front(&infinite, eye, Vec3::Z), [1.0, 1.0, 1.0, 1.0]);
        assert_color(front(&local, eye, Vec3::Z), [0.9, 0.9, 0.9, 1.0]);
        // The vertex is a homogeneous point: (-6, 0, -8, 2) is the same vertex.
        let eye2 = Vec4::new(-6.0, 0.0, -8.0, 2.0);
        assert_color(front(&local, eye2, Vec3::Z), [0.9, 0.9, 0.9, 1.0]);
    }

    #[test]
    fn specular_exponent_zero_gives_full_specular_when_lit() {
        // n · VP = 0.5 > 0 so f = 1 and (n ⊙ ĥ)^0 = 1: c = s_cm * s_cl = 0.3.
        let m = Material { specular: [0.3, 0.3, 0.3, 1.0], shininess: 0.0, ..black_material(1.0) };
        let p = [0.75f32.sqrt(), 0.0, 0.5, 0.0];
        let s = state(m, vec![specular_light(p)]);
        assert_color(front(&s, ORIGIN, Vec3::Z), [0.3, 0.3, 0.3, 1.0]);
    }

    #[test]
    fn local_light_attenuation() {
        // Light at (0, 0, 2), vertex at the origin: d = 2, k = (1, 0.5, 0.25),
        // att = 1 / (1 + 0.5 · 2 + 0.25 · 4) = 1/3, applied to the ambient term too:
        // [(0.6, 0.6, 0.6) * 0.5 + 1 · (0.9, 0.6, 0.3)] / 3 = (1.2, 0.9, 0.6) / 3.
        let m = Material { ambient: [0.6, 0.6, 0.6, 1.0], diffuse: [0.9, 0.6, 0.3, 1.0], ..black_material(1.0) };
        let l = Light {
            ambient: [0.5, 0.5, 0.5, 1.0],
            constant_attenuation: 1.0,
            linear_attenuation: 0.5,
            quadratic_attenuation: 0.25,
            ..diffuse_light([0.0, 0.0, 2.0, 1.0])
        };
        let s = state(m, vec![l]);
        assert_color(front(&s, ORIGIN, Vec3::Z), [0.4, 0.3, 0.2, 1.0]);
        // The light position is homogeneous: (0, 0, 4, 2) is the same point.
        let s2 = state(m, vec![Light { position: [0.0, 0.0, 4.0, 2.0], ..l }]);
        assert_color(front(&s2, ORIGIN, Vec3::Z), [0.4, 0.3, 0.2, 1.0]);
        // So is the vertex: the light at (0, 0, 2) seen from (0, 0, -2, 2) ~ (0, 0, -1) is at
        // d = 3: att = 1 / (1 + 1.5 + 2.25) = 1 / 4.75.
        let eye = Vec4::new(0.0, 0.0, -2.0, 2.0);
        let expected = [1.2 / 4.75, 0.9 / 4.75, 0.6 / 4.75, 1.0];
        assert_color(front(&s, eye, Vec3::Z), expected);
    }

    #[test]
    fn local_light_direction_and_diffuse_angle() {
        // Light at (3, 0, 4), vertex at the origin: VP = (0.6, 0, 0.8), n · VP = 0.8; no
        // attenuation with the default k = (1, 0, 0).
        let m = Material { diffuse: [1.0, 0.5, 0.25, 1.0], ..black_material(1.0) };
        let s = state(m, vec![diffuse_light([3.0, 0.0, 4.0, 1.0])]);
        assert_color(front(&s, ORIGIN, Vec3::Z), [0.8, 0.4, 0.2, 1.0]);
    }

    #[test]
    fn directional_light_is_not_attenuated() {
        let l = Light {
            constant_attenuation: 1.0,
            linear_attenuation: 0.5,
            quadratic_attenuation: 0.25,
            ..diffuse_light([0.0, 0.0, 2.0, 0.0])
        };
        let m = Material { diffuse: [0.5, 0.5, 0.5, 1.0], ..black_material(1.0) };
        let s = state(m, vec![l]);
        assert_color(front(&s, ORIGIN, Vec3::Z), [0.5, 0.5, 0.5, 1.0]);
    }

    /// A white diffuse spot at (0, 0, 1) pointing down -z (given unnormalized).
    fn spot(cutoff: f32, exponent: f32) -> Light {
        Light {
            ambient: [0.5, 0.5, 0.5, 1.0],
            spot_direction: [0.0, 0.0, -2.0],
            spot_cutoff: cutoff,
            spot_exponent: exponent,
            ..diffuse_light([0.0, 0.0, 1.0, 1.0])
        }
    }

    fn spot_material() -> Material {
        Material { diffuse: [1.0, 1.0, 1.0, 1.0], ..black_material(1.0) }
    }

    #[test]
    fn spot_inside_the_cone_uses_the_exponent() {
        // Vertex (0.75, 0, 0): PV = (0.75, 0, -1) / 1.25, PV · ŝ = 0.8 ≥ cos 45°, spot = 0.8².
        // n · VP = 0.8, so c = 0.64 · 0.8 = 0.512 (the material ambient is 0).
        let s = state(spot_material(), vec![spot(45.0, 2.0)]);
        let v = Vec4::new(0.75, 0.0, 0.0, 1.0);
        assert_color(front(&s, v, Vec3::Z), [0.512, 0.512, 0.512, 1.0]);
        // Exponent 0: spot = 1, c = 0.8.
        let s = state(spot_material(), vec![spot(45.0, 0.0)]);
        assert_color(front(&s, v, Vec3::Z), [0.8, 0.8, 0.8, 1.0]);
    }

    #[test]
    fn spot_outside_the_cone_removes_the_whole_term() {
        // PV · ŝ = 0.8 < cos 30° ≈ 0.866: spot = 0, which also removes the light's ambient
        // term; only e + a_cm * a_cs = 0.25 · 0.4 is left.
        let m = Material { ambient: [0.25, 0.25, 0.25, 1.0], ..spot_material() };
        let s = LightingState { model_ambient: [0.4, 0.4, 0.4, 1.0], ..state(m, vec![spot(30.0, 2.0)]) };
        let v = Vec4::new(0.75, 0.0, 0.0, 1.0);
        assert_color(front(&s, v, Vec3::Z), [0.1, 0.1, 0.1, 1.0]);
    }

    #[test]
    fn spot_on_the_cone_edge_is_inside() {
        // cos 60° = 0.5: vertex (√3, 0, 0) gives PV = (√3, 0, -1) / 2, PV · ŝ = 0.5 exactly.
        // spot = 0.5^1 and n · VP = 0.5: c = 0.25.
        let s = state(spot_material(), vec![spot(60.0, 1.0)]);
        let v = Vec4::new(3.0f32.sqrt(), 0.0, 0.0, 1.0);
        let c = front(&s, v, Vec3::Z);
        assert!((c[0] - 0.25).abs() < 1e-5, "{c:?}");
    }

    #[test]
    fn spot_cutoff_180_is_no_spot() {
        // The exponent is ignored with cutoff 180: c = n · VP = 0.8.
        let s = state(spot_material(), vec![spot(180.0, 50.0)]);
        let v = Vec4::new(0.75, 0.0, 0.0, 1.0);
        assert_color(front(&s, v, Vec3::Z), [0.8, 0.8, 0.8, 1.0]);
    }

    #[test]
    fn spot_applies_to_directional_lights() {
        // Directional light along +z: PV = (0, 0, -1). Spot along -z: PV · ŝ = 1, spot = 1.
        let l = Light {
            spot_direction: [0.0, 0.0, -1.0],
            spot_cutoff: 10.0,
            spot_exponent: 3.0,
            ..diffuse_light([0.0, 0.0, 1.0, 0.0])
        };
        let s = state(spot_material(), vec![l]);
        assert_color(front(&s, ORIGIN, Vec3::Z), [1.0, 1.0, 1.0, 1.0]);
        // Spot along +x: PV · ŝ = 0 < cos 10°, spot = 0.
        let s = state(spot_material(), vec![Light { spot_direction: [1.0, 0.0, 0.0], ..l }]);
        assert_color(front(&s, ORIGIN, Vec3::Z), [0.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn spot_cutoff_90_lights_one_half_space() {
        // The light at (0, 0, 1) points down -z with cutoff 90° and exponent 0; the material is
        // ambient-only so the light's ambient term (0.5) shows spot directly.
        let m = Material { ambient: [1.0, 1.0, 1.0, 1.0], ..black_material(1.0) };
        let s = state(m, vec![spot(90.0, 0.0)]);
        // Below the light: inside, spot = 1.
        assert_color(front(&s, ORIGIN, Vec3::Z), [0.5, 0.5, 0.5, 1.0]);
        // Exactly level with the light (PV · ŝ = 0 = cos 90°): on the cone, spot = 0⁰ = 1.
        assert_color(front(&s, Vec4::new(1.0, 0.0, 1.0, 1.0), Vec3::Z), [0.5, 0.5, 0.5, 1.0]);
        // Above it (PV · ŝ < 0): outside, spot = 0.
        assert_color(front(&s, Vec4::new(0.0, 0.0, 2.0, 1.0), Vec3::Z), [0.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn disabled_lights_contribute_nothing_and_enabled_ones_add_up() {
        // Two lights along +z with diffuse 0.25 and 0.5, one disabled light with diffuse 1.
        let a = Light { diffuse: [0.25, 0.25, 0.25, 1.0], ..light([0.0, 0.0, 1.0, 0.0]) };
        let b = Light { diffuse: [0.5, 0.5, 0.5, 1.0], ..light([0.0, 0.0, 1.0, 0.0]) };
        let off = Light { enabled: false, ..diffuse_light([0.0, 0.0, 1.0, 0.0]) };
        let s = state(spot_material(), vec![a, off, b]);
        assert_color(front(&s, ORIGIN, Vec3::Z), [0.75, 0.75, 0.75, 1.0]);
    }

    #[test]
    fn alpha_is_the_diffuse_material_alpha() {
        // Emission and ambient alphas are ignored; the light colours' alphas too.
        let m = Material {
            ambient: [0.0, 0.0, 0.0, 0.1],
            diffuse: [0.0, 0.0, 0.0, 0.3],
            specular: [0.0, 0.0, 0.0, 0.7],
            emission: [0.0, 0.0, 0.0, 0.9],
            shininess: 0.0,
        };
        let l = Light { diffuse: [1.0, 1.0, 1.0, 0.5], ..light([0.0, 0.0, 1.0, 0.0]) };
        let s = state(m, vec![l]);
        assert_color(front(&s, ORIGIN, Vec3::Z), [0.0, 0.0, 0.0, 0.3]);
    }

    fn color_material(face: Face, mode: ColorMaterialMode) -> Option<ColorMaterial> {
        Some(ColorMaterial { face, mode })
    }

    #[test]
    fn colour_material_ambient_and_diffuse() {
        // The vertex colour (0.5, 0.25, 1, 0.5) replaces a_cm and d_cm:
        // c = col * a_cs + col * a_cl + 1 · col * d_cl = col · (0.2 + 0.2 + 1) = col · 1.4,
        // alpha = the colour's alpha.
        let l = Light { ambient: [0.2, 0.2, 0.2, 1.0], diffuse: WHITE, ..light([0.0, 0.0, 1.0, 0.0]) };
        let s = LightingState {
            model_ambient: [0.2, 0.2, 0.2, 1.0],
            color_material: color_material(Face::FrontAndBack, ColorMaterialMode::AmbientAndDiffuse),
            ..state(Material::default(), vec![l])
        };
        let lit = light_vertex(&s, ORIGIN, Vec3::Z, [0.5, 0.25, 1.0, 0.5]);
        assert_color(lit.front, [0.7, 0.35, 1.0, 0.5]);
    }

    #[test]
    fn colour_material_single_properties() {
        let col = [0.5, 0.25, 0.125, 0.5];
        // The light has ambient 0.5, diffuse 1, specular 1; the scene ambient is 0.
        let l = Light { ambient: [0.5, 0.5, 0.5, 1.0], diffuse: WHITE, specular: WHITE, ..light([0.0, 0.0, 1.0, 0.0]) };
        let base = black_material(0.75);
        let lit = |mode| {
            let s = LightingState { color_material: color_material(Face::Front, mode), ..state(base, vec![l]) };
            light_vertex(&s, ORIGIN, Vec3::Z, col).front
        };
        // Ambient: col * 0.5; the alpha stays the diffuse material's.
        assert_color(lit(ColorMaterialMode::Ambient), [0.25, 0.125, 0.0625, 0.75]);
        // Diffuse: col * 1, alpha from the colour.
        assert_color(lit(ColorMaterialMode::Diffuse), [0.5, 0.25, 0.125, 0.5]);
        // Specular: f = 1, (n ⊙ ĥ)^0 = 1: col * 1.
        assert_color(lit(ColorMaterialMode::Specular), [0.5, 0.25, 0.125, 0.75]);
        // Emission: col.
        assert_color(lit(ColorMaterialMode::Emission), [0.5, 0.25, 0.125, 0.75]);
    }

    #[test]
    fn colour_material_tracks_the_unclamped_colour() {
        // Emission tracking a colour of 2 and -1: clamping happens only after lighting, so a
        // negative diffuse light term can bring 2 back into range.
        let l = Light { diffuse: [-1.5, 0.0, 0.0, 1.0], ..light([0.0, 0.0, 1.0, 0.0]) };
        let m = Material { diffuse: [1.0, 1.0, 1.0, 1.0], ..black_material(1.0) };
        let s = LightingState {
            color_material: color_material(Face::Front, ColorMaterialMode::Emission),
            ..state(m, vec![l])
        };
        let lit = light_vertex(&s, ORIGIN, Vec3::Z, [2.0, -1.0, 0.5, 1.0]);
        assert_color(lit.front, [0.5, 0.0, 0.5, 1.0]);
    }

    #[test]
    fn colour_material_face_selection() {
        // Two-sided, ambient-only light; the back face sees the negated normal.
        let l = Light { ambient: WHITE, ..light([0.0, 0.0, 1.0, 0.0]) };
        let m = Material { ambient: [0.5, 0.5, 0.5, 1.0], ..black_material(1.0) };
        let col = [0.25, 0.25, 0.25, 1.0];
        let with_face = |face| LightingState {
            two_sided: true,
            color_material: color_material(face, ColorMaterialMode::Ambient),
            ..state(m, vec![l])
        };
        let lit = light_vertex(&with_face(Face::Front), ORIGIN, Vec3::Z, col);
        assert_color(lit.front, [0.25, 0.25, 0.25, 1.0]);
        assert_color(lit.back, [0.5, 0.5, 0.5, 1.0]);
        let lit = light_vertex(&with_face(Face::Back), ORIGIN, Vec3::Z, col);
        assert_color(lit.front, [0.5, 0.5, 0.5, 1.0]);
        assert_color(lit.back, [0.25, 0.25, 0.25, 1.0]);
        let lit = light_vertex(&with_face(Face::FrontAndBack), ORIGIN, Vec3::Z, col);
        assert_color(lit.front, [0.25, 0.25, 0.25, 1.0]);
        assert_color(lit.back, [0.25, 0.25, 0.25, 1.0]);
    }

    #[test]
    fn two_sided_back_colour_uses_the_back_material_and_negated_normal() {
        // Light along +z, normal (0, 0, -1) facing away. Front: n · VP = -1, only the ambient
        // terms: 0.5 · 0.2 (scene) + 0.5 · 0.4 (light). Back: -n · VP = 1:
        // 0.25 · 0.2 + 0.25 · 0.4 + 1 · (0.3, 0.6, 0.9) · 1, alpha 0.25.
        let l = Light { ambient: [0.4, 0.4, 0.4, 1.0], diffuse: WHITE, ..light([0.0, 0.0, 1.0, 0.0]) };
        let front_m =
            Material { ambient: [0.5, 0.5, 0.5, 1.0], diffuse: [1.0, 1.0, 1.0, 0.75], ..black_material(0.75) };
        let back_m =
            Material { ambient: [0.25, 0.25, 0.25, 1.0], diffuse: [0.3, 0.6, 0.9, 0.25], ..black_material(0.25) };
        let s = LightingState {
            two_sided: true,
            model_ambient: [0.2, 0.2, 0.2, 1.0],
            front: front_m,
            back: back_m,
            ..state(front_m, vec![l])
        };
        let lit = light_vertex(&s, ORIGIN, -Vec3::Z, WHITE);
        assert_color(lit.front, [0.3, 0.3, 0.3, 0.75]);
        assert_color(lit.back, [0.45, 0.75, 1.0, 0.25]);
    }

    #[test]
    fn two_sided_specular_on_the_back() {
        // Light at (0, 0.6, 0.8, 0), n = (0, 0, -1) (facing away): the front has n · VP = -0.8,
        // so f = 0 and no specular; the back normal (0, 0, 1) has f = 1 and, as in the
        // infinite-viewer test, (n · ĥ)² = 0.9.
        let m = Material { specular: [1.0, 1.0, 1.0, 1.0], shininess: 2.0, ..black_material(1.0) };
        let s = LightingState { two_sided: true, ..state(m, vec![specular_light([0.0, 0.6, 0.8, 0.0])]) };
        let lit = light_vertex(&s, ORIGIN, -Vec3::Z, WHITE);
        assert_color(lit.front, [0.0, 0.0, 0.0, 1.0]);
        assert_color(lit.back, [0.9, 0.9, 0.9, 1.0]);
        // The back uses the back material's shininess and specular colour:
        // (n · ĥ)⁴ s_cm = 0.81 · (0.5, 0.25, 1).
        let back = Material { specular: [0.5, 0.25, 1.0, 1.0], shininess: 4.0, ..black_material(0.5) };
        let s = LightingState { back, ..s };
        let lit = light_vertex(&s, ORIGIN, -Vec3::Z, WHITE);
        assert_color(lit.front, [0.0, 0.0, 0.0, 1.0]);
        assert_color(lit.back, [0.405, 0.2025, 0.81, 0.5]);
        // With n = (0, 0, 1) the roles swap: the front gets 0.9 from the front material.
        let lit = light_vertex(&s, ORIGIN, Vec3::Z, WHITE);
        assert_color(lit.front, [0.9, 0.9, 0.9, 1.0]);
        assert_color(lit.back, [0.0, 0.0, 0.0, 0.5]);
    }

    #[test]
    fn one_sided_back_colour_equals_front() {
        let m = Material { diffuse: [0.5, 0.5, 0.5, 1.0], ..black_material(1.0) };
        let s = LightingState { back: black_material(0.0), ..state(m, vec![diffuse_light([0.0, 0.0, 1.0, 0.0])]) };
        let lit = light_vertex(&s, ORIGIN, Vec3::Z, WHITE);
        assert_color(lit.front, [0.5, 0.5, 0.5, 1.0]);
        assert_eq!(lit.back, lit.front);
    }

    #[test]
    fn results_are_clamped_to_unit_range() {
        // Emission 0.75 + diffuse 0.5 · 1 per channel, red overflows; a negative light
        // diffuse drives blue below 0; alpha 1.5 clamps to 1.
        let m = Material { diffuse: [0.5, 0.5, 0.5, 1.5], emission: [0.75, 0.25, 0.0, 1.0], ..black_material(1.5) };
        let l = Light { diffuse: [1.0, 1.0, -2.0, 1.0], ..light([0.0, 0.0, 1.0, 0.0]) };
        let s = state(m, vec![l]);
        let lit = light_vertex(&s, ORIGIN, Vec3::Z, WHITE);
        assert_color(lit.front, [1.0, 0.75, 0.0, 1.0]);
        // Negative diffuse alpha clamps to 0.
        let s = state(Material { diffuse: [0.5, 0.5, 0.5, -0.5], ..m }, vec![l]);
        assert_color(light_vertex(&s, ORIGIN, Vec3::Z, WHITE).front, [1.0, 0.75, 0.0, 0.0]);
    }

    #[test]
    fn normalize_flag() {
        // Normal (0, 0, 2): unnormalized, n · VP = 2 doubles the diffuse term (0.25 → 0.5);
        // GL_NORMALIZE restores 0.25.
        let m = Material { diffuse: [0.25, 0.25, 0.25, 1.0], ..black_material(1.0) };
        let s = state(m, vec![diffuse_light([0.0, 0.0, 1.0, 0.0])]);
        let n = Vec3::new(0.0, 0.0, 2.0);
        assert_color(front(&s, ORIGIN, n), [0.5, 0.5, 0.5, 1.0]);
        let s = LightingState { normalize: true, ..s };
        assert_color(front(&s, ORIGIN, n), [0.25, 0.25, 0.25, 1.0]);
        // A normal of (0, 3, 4) normalizes to (0, 0.6, 0.8): n · VP = 0.8.
        assert_color(front(&s, ORIGIN, Vec3::new(0.0, 3.0, 4.0)), [0.2, 0.2, 0.2, 1.0]);
    }

    #[test]
    fn zero_normal_is_nan_free() {
        let m = Material {
            ambient: [0.5, 0.5, 0.5, 1.0],
            diffuse: [1.0, 1.0, 1.0, 1.0],
            specular: [1.0, 1.0, 1.0, 1.0],
            ..black_material(1.0)
        };
        let l = Light { ambient: [0.5, 0.5, 0.5, 1.0], diffuse: WHITE, specular: WHITE, ..light([0.0, 0.0, 1.0, 0.0]) };
        for normalize in [false, true] {
            let s = LightingState { normalize, two_sided: true, ..state(m, vec![l]) };
            let lit = light_vertex(&s, ORIGIN, Vec3::ZERO, WHITE);
            // n · VP = 0: diffuse 0, f = 0; the ambient term 0.5 · 0.5 stays.
            assert_color(lit.front, [0.25, 0.25, 0.25, 1.0]);
            assert_color(lit.back, [0.25, 0.25, 0.25, 1.0]);
        }
    }

    #[test]
    fn vertex_at_a_local_light_is_nan_free() {
        // V = P: VP is undefined (taken as 0), d = 0.
        let m = Material {
            ambient: [1.0, 1.0, 1.0, 1.0],
            diffuse: [1.0, 1.0, 1.0, 1.0],
            specular: [1.0, 1.0, 1.0, 1.0],
            ..black_material(1.0)
        };
        let p = [1.0, 2.0, 3.0, 1.0];
        let eye = Vec4::from_array(p);
        // With k0 = 1: att = 1, only the ambient term (0.5) survives.
        let l = Light { ambient: [0.5, 0.5, 0.5, 1.0], diffuse: WHITE, specular: WHITE, ..light(p) };
        let s = LightingState { local_viewer: true, ..state(m, vec![l]) };
        assert_color(front(&s, eye, Vec3::Z), [0.5, 0.5, 0.5, 1.0]);
        // With k = (0, 1, 0): 1 / (k1 · 0) is infinite; a black ambient light still gives 0
        // (no ∞ · 0 = NaN) and a non-black one saturates.
        let l0 = Light { constant_attenuation: 0.0, linear_attenuation: 1.0, ambient: [0.0, 0.0, 0.0, 1.0], ..l };
        let s = state(m, vec![l0]);
        assert_color(front(&s, eye, Vec3::Z), [0.0, 0.0, 0.0, 1.0]);
        let s = state(m, vec![Light { ambient: [0.5, -0.5, 0.0, 1.0], ..l0 }]);
        assert_color(front(&s, eye, Vec3::Z), [1.0, 0.0, 0.0, 1.0]);
        // With a spot too (PV = 0 is on a 90° cone and outside a narrower one).
        for cutoff in [0.0, 45.0, 90.0] {
            let s = state(m, vec![Light { spot_cutoff: cutoff, spot_exponent: 2.0, ..l0 }]);
            assert_in_unit_range(front(&s, eye, Vec3::Z));
        }
    }

    #[test]
    fn zero_attenuation_factors_are_nan_free() {
        // k = (0, 0, 0) is in GL's range: att = 1/0. Diffuse-lit vertex at distance 1.
        let m = Material { diffuse: [0.5, 0.0, 0.5, 1.0], ..black_material(1.0) };
        let l = Light { constant_attenuation: 0.0, diffuse: [1.0, 1.0, -1.0, 1.0], ..light([0.0, 0.0, 1.0, 1.0]) };
        let s = state(m, vec![l]);
        assert_color(front(&s, ORIGIN, Vec3::Z), [1.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn degenerate_vectors_are_nan_free() {
        let m = Material {
            ambient: [0.5, 0.5, 0.5, 1.0],
            diffuse: [1.0, 1.0, 1.0, 1.0],
            specular: [1.0, 1.0, 1.0, 1.0],
            shininess: 10.0,
            ..Default::default()
        };
        let all = Light { ambient: WHITE, diffuse: WHITE, specular: WHITE, ..light([0.0; 4]) };
        let lights = vec![
            // A directional light with a zero direction.
            all,
            // A spot with a zero direction.
            Light { position: [0.0, 0.0, 1.0, 1.0], spot_direction: [0.0; 3], spot_cutoff: 30.0, ..all },
            // A light at the eye, seen by a local viewer from the eye.
            Light { position: [0.0, 0.0, 0.0, 1.0], ..all },
            // A directional light opposite the infinite viewer: h = VP + (0, 0, 1) = 0.
            Light { position: [0.0, 0.0, -1.0, 0.0], ..all },
        ];
        for local_viewer in [false, true] {
            for normalize in [false, true] {
                let s = LightingState { local_viewer, normalize, two_sided: true, ..state(m, lights.clone()) };
                for eye in [ORIGIN, Vec4::ZERO, Vec4::new(1.0, 2.0, 3.0, 0.0)] {
                    for n in [Vec3::ZERO, Vec3::Z, -Vec3::Z, Vec3::X] {
                        let lit = light_vertex(&s, eye, n, WHITE);
                        assert_in_unit_range(lit.front);
                        assert_in_unit_range(lit.back);
                    }
                }
            }
        }
    }

    #[test]
    fn single_colour_secondary_is_black_with_alpha_one() {
        // 2.14.1: with SINGLE_COLOR, c_sec = (0, 0, 0, 1) whatever the lights; with lighting
        // disabled the secondary is the caller's (reported as (0, 0, 0, 1) here).
        let m = Material { specular: WHITE, shininess: 2.0, ..black_material(0.5) };
        let s = state(m, vec![specular_light([0.0, 0.6, 0.8, 0.0])]);
        let lit = light_vertex(&s, ORIGIN, Vec3::Z, WHITE);
        assert_color(lit.front, [0.9, 0.9, 0.9, 0.5]);
        assert_eq!(lit.front_secondary, [0.0, 0.0, 0.0, 1.0]);
        assert_eq!(lit.back_secondary, [0.0, 0.0, 0.0, 1.0]);
        let off = light_vertex(&LightingState::default(), ORIGIN, Vec3::Z, WHITE);
        assert_eq!(off.front_secondary, [0.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn separate_specular_moves_the_specular_terms_to_the_secondary_colour() {
        // Light at (0, 0.6, 0.8, 0) with diffuse 0.5 and specular (1, 0.5, 0.25); material
        // diffuse 1 (alpha 0.5), specular 1, shininess 2, n = (0, 0, 1): n · VP = 0.8 and, as in
        // the infinite-viewer test, (n · ĥ)² = 0.9. SINGLE_COLOR: 0.4 + 0.9 · s_cl in the primary;
        // SEPARATE_SPECULAR_COLOR: 0.4 in the primary and 0.9 · s_cl, alpha 1, in the secondary.
        let l = Light { diffuse: [0.5, 0.5, 0.5, 1.0], specular: [1.0, 0.5, 0.25, 1.0], ..light([0.0, 0.6, 0.8, 0.0]) };
        let m = Material { diffuse: [1.0, 1.0, 1.0, 0.5], specular: WHITE, shininess: 2.0, ..black_material(0.5) };
        let single = state(m, vec![l]);
        let lit = light_vertex(&single, ORIGIN, Vec3::Z, WHITE);
        assert_color(lit.front, [1.0, 0.85, 0.625, 0.5]);
        let separate = LightingState { separate_specular: true, ..single };
        let lit = light_vertex(&separate, ORIGIN, Vec3::Z, WHITE);
        assert_color(lit.front, [0.4, 0.4, 0.4, 0.5]);
        assert_color(lit.front_secondary, [0.9, 0.45, 0.225, 1.0]);
        // One-sided: the back colours are the front ones.
        assert_eq!(lit.back, lit.front);
        assert_eq!(lit.back_secondary, lit.front_secondary);
    }

    #[test]
    fn separate_specular_two_sided_and_attenuated() {
        // n = (0, 0, -1) faces away from the light at (0, 0.6, 0.8, 0): the front has f = 0 (no
        // specular); the back (normal (0, 0, 1), back material) gets (n · ĥ)⁴ s_cm = 0.81 · s_cm.
        let m = Material { specular: WHITE, shininess: 4.0, ..black_material(1.0) };
        let back = Material { specular: [0.5, 0.25, 1.0, 1.0], shininess: 4.0, ..black_material(0.5) };
        let s = LightingState {
            two_sided: true,
            separate_specular: true,
            back,
            ..state(m, vec![specular_light([0.0, 0.6, 0.8, 0.0])])
        };
        let lit = light_vertex(&s, ORIGIN, -Vec3::Z, WHITE);
        assert_color(lit.front, [0.0, 0.0, 0.0, 1.0]);
        assert_color(lit.back, [0.0, 0.0, 0.0, 0.5]);
        assert_color(lit.front_secondary, [0.0, 0.0, 0.0, 1.0]);
        assert_color(lit.back_secondary, [0.405, 0.2025, 0.81, 1.0]);
        // A local light at distance 2 with k2 = 1: att = 1/4 scales the secondary too, and the
        // sum saturates at 1 per channel.
        let l = Light {
            specular: [8.0, 2.0, 1.0, 1.0],
            quadratic_attenuation: 1.0,
            constant_attenuation: 0.0,
            ..light([0.0, 0.0, 2.0, 1.0])
        };
        let m = Material { specular: WHITE, ..black_material(1.0) };
        let s = LightingState { separate_specular: true, ..state(m, vec![l]) };
        let lit = light_vertex(&s, ORIGIN, Vec3::Z, WHITE);
        assert_color(lit.front, [0.0, 0.0, 0.0, 1.0]);
        assert_color(lit.front_secondary, [1.0, 0.5, 0.25, 1.0]);
    }

    #[test]
    fn nan_inputs_give_clamped_finite_colours() {
        let nan = f32::NAN;
        let s = state(Material::default(), vec![diffuse_light([nan, 0.0, 1.0, 1.0])]);
        let lit = light_vertex(&s, Vec4::new(nan, nan, nan, 1.0), Vec3::new(nan, 0.0, 1.0), WHITE);
        assert_in_unit_range(lit.front);
        let lit = light_vertex(&LightingState::default(), ORIGIN, Vec3::Z, [nan; 4]);
        assert_color(lit.front, [0.0; 4]);
    }
}
