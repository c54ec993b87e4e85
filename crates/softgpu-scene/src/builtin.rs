//! Built-in scenes, by the names of the `softgpu` command's contract (CLI.md).

use glam::{Mat4, Vec3};
use softgpu::{
    BlendComponent, BlendState, ClearCommand, ColorMask, CompareFunction, CullMode, FixedFunction,
    FramebufferDescriptor, Light, LightingState, Material, RenderState, ShadeModel, StencilFaceState, StencilOperation,
    StencilState,
};

use crate::case_grid::case_grid;
use crate::mesh::{disc, ground_grid, quad, uv_sphere};
use crate::{Scene, Step};

/// A built-in scene's name and description.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BuiltinInfo {
    /// The name after `builtin:`.
    pub name: &'static str,
    /// What it shows and what to look for.
    pub description: &'static str,
    /// Default size.
    pub size: (u32, u32),
}

/// Every built-in scene, in gallery order: the step 1–2 scenes, then each family's.
pub fn builtins() -> Vec<BuiltinInfo> {
    let mut all = CORE.to_vec();
    for (infos, _) in crate::builtins::FAMILIES {
        all.extend_from_slice(infos);
    }
    all
}

/// The technique variants of built-in `name`: the names of its family (itself included), in
/// gallery order, or `None` for an unknown name. The step 1–2 scenes form one family.
pub fn builtin_variants(name: &str) -> Option<Vec<&'static str>> {
    let family = std::iter::once(CORE)
        .chain(crate::builtins::FAMILIES.iter().map(|(infos, _)| *infos))
        .find(|infos| infos.iter().any(|b| b.name == name))?;
    Some(family.iter().map(|b| b.name).collect())
}

/// The step 1–2 scenes.
const CORE: &[BuiltinInfo] = &[
    BuiltinInfo {
        name: "raster-smoke",
        description: "Clipping, depth, stencil and blending on simple geometry: a flat-shaded checker \
            ground clipped by the near plane, two quads interpenetrating along a straight depth-tested \
            seam, a lit sphere cut open by a user clip plane (two-sided lighting shows its orange inside), \
            a star-shaped stencil window tinting what is behind it, and three additive discs mixing to white.",
        size: (320, 180),
    },
    BuiltinInfo {
        name: "texenv-modes",
        description: "The texture environment: REPLACE, MODULATE, DECAL, BLEND and ADD on every base \
            format (alpha, luminance, luminance-alpha, intensity, RGB, RGBA) over a shaded quad; DECAL is \
            shown only for RGB and RGBA, where GL defines it.",
        size: (576, 540),
    },
    BuiltinInfo {
        name: "combine-modes",
        description: "ARB_texture_env_combine: every RGB function (REPLACE to DOT3_RGBA) with three \
            source/operand choices, the alpha functions, and RGB/alpha scale; DOT3 cells show expanded dot \
            products of the texture with the constant colour.",
        size: (672, 648),
    },
    BuiltinInfo {
        name: "wrap-modes",
        description: "Wrap modes beyond the edges with NEAREST and LINEAR: REPEAT, MIRRORED_REPEAT, CLAMP \
            (blends the magenta border under LINEAR), CLAMP_TO_EDGE and CLAMP_TO_BORDER (magenta beyond the image).",
        size: (480, 216),
    },
    BuiltinInfo {
        name: "mip-filters",
        description: "Minification along a receding plane: the six minification filters with both \
            magnification filters, LOD bias, LOD and level clamps; mipmapped cells blur with distance instead \
            of aliasing.",
        size: (480, 432),
    },
    BuiltinInfo {
        name: "cube-faces",
        description: "Cube maps on a sphere: given directions (NEAREST, LINEAR), NORMAL_MAP and \
            REFLECTION_MAP texture generation, and seamless LINEAR filtering (ARB_seamless_cube_map) that blends \
            across face edges; each face has its own hue.",
        size: (384, 216),
    },
    BuiltinInfo {
        name: "projective",
        description: "Projective texturing (s/q, t/q per fragment) with varying q, a texture matrix, \
            OBJECT_LINEAR, EYE_LINEAR and SPHERE_MAP coordinate generation.",
        size: (384, 216),
    },
    BuiltinInfo {
        name: "dependent-offset",
        description: "Dependent texturing: offset 2D reads with four bump matrices (the texture swims \
            by the bump map), a reflected cube map read through a normal map, and a normal-index lookup.",
        size: (576, 108),
    },
    BuiltinInfo {
        name: "register-combiners",
        description: "NV_register_combiners over a bumpy normal map and a colour texture: DOT3 diffuse \
            (N·L) and specular (N·H)^8 by repeated squaring, each in f32 and in the 9-bit fixed point of \
            2001 hardware (look for the banding), a mux on SPARE0's alpha stripes, a signed difference, \
            half-bias mapping with output bias and scale, and the final combiner's lerp.",
        size: (512, 264),
    },
    BuiltinInfo {
        name: "stencil-ops",
        description: "The stencil stage: every function and every operation in each of its three \
            slots over columns of stored values 0, 1, 5, 255, 200, 4, 254, 128, with the bottom half failing \
            the depth test; each cell shows the resulting stencil values as colours (black = 0, one hue \
            per value).",
        size: (672, 432),
    },
];

/// Frame `frame` of the built-in scene `name` at `size`: the animated built-ins (the shadow-map
/// bias scenes, whose light moves) are built for that frame, every other one as [`builtin`].
pub fn builtin_frame(name: &str, size: Option<(u32, u32)>, frame: u32) -> Option<Scene> {
    use crate::builtins::shadow_maps;
    if shadow_maps::is_animated(name) {
        let info = shadow_maps::INFOS.iter().find(|b| b.name == name)?;
        let (w, h) = size.unwrap_or(info.size);
        return shadow_maps::scene_at_frame(name, w, h, frame);
    }
    builtin(name, size)
}

/// True when [`builtin_frame`] builds a different scene per frame.
pub fn is_animated_builtin(name: &str) -> bool {
    crate::builtins::shadow_maps::is_animated(name)
}

/// Builds the built-in scene `name` at `size` (its default size when `None`).
pub fn builtin(name: &str, size: Option<(u32, u32)>) -> Option<Scene> {
    for (infos, build) in crate::builtins::FAMILIES {
        if let Some(info) = infos.iter().find(|b| b.name == name) {
            let (w, h) = size.unwrap_or(info.size);
            return build(name, w, h);
        }
    }
    let info = CORE.iter().find(|b| b.name == name)?;
    let (w, h) = size.unwrap_or(info.size);
    let grid = |prefixes: &[&str], columns: u32, cases: Vec<softgpu_cases::Case>| {
        let selected: Vec<_> = cases.into_iter().filter(|c| prefixes.iter().any(|p| c.name.starts_with(p))).collect();
        let rows = (selected.len() as u32).div_ceil(columns).max(1);
        let cell = (w / columns).min((h / rows).saturating_sub(12)).max(8);
        case_grid(info.name, info.description, &selected, columns, cell)
    };
    let textured = softgpu_cases::texture_cases::texture_cases;
    match info.name {
        "raster-smoke" => Some(raster_smoke(info, w, h)),
        "texenv-modes" => Some(grid(&["texenv/"], 6, textured())),
        "combine-modes" => Some(grid(&["combine/"], 7, textured())),
        "wrap-modes" => Some(grid(&["wrap/"], 5, textured())),
        "mip-filters" => Some(grid(&["mip/"], 5, textured())),
        "cube-faces" => Some(grid(&["cube/"], 4, textured())),
        "projective" => Some(grid(&["projective/", "texgen/"], 4, textured())),
        "dependent-offset" => Some(grid(&["dependent/"], 6, softgpu_cases::texture_cases::dependent_cases())),
        "stencil-ops" => {
            let cases: Vec<_> =
                softgpu_cases::generate::all_cases().into_iter().filter(|c| c.name.starts_with("stencil/")).collect();
            let rows = (cases.len() as u32).div_ceil(7).max(1);
            let cell = (w / 7).min((h / rows).saturating_sub(12)).max(8);
            Some(crate::case_grid::case_grid_with(info.name, info.description, &cases, 7, cell, true))
        }
        "register-combiners" => Some(crate::combiners::register_combiners_scene(info.name, info.description, w, h)),
        _ => None,
    }
}

fn raster_smoke(info: &BuiltinInfo, width: u32, height: u32) -> Scene {
    let aspect = width as f32 / height as f32;
    let projection = Mat4::perspective_rh_gl(45f32.to_radians(), aspect, 0.5, 50.0);
    let view = Mat4::look_at_rh(Vec3::new(0.0, 1.6, 4.2), Vec3::new(0.0, 0.4, 0.0), Vec3::Y);
    let screen = Mat4::orthographic_rh_gl(-aspect, aspect, -1.0, 1.0, -1.0, 1.0);

    let lighting = LightingState {
        enabled: true,
        lights: vec![
            Light {
                enabled: true,
                diffuse: [0.9, 0.9, 0.85, 1.0],
                specular: [1.0, 1.0, 1.0, 1.0],
                position: [0.4, 0.8, 0.6, 0.0],
                ..Default::default()
            },
            Light {
                enabled: true,
                diffuse: [0.3, 0.4, 0.9, 1.0],
                position: [-2.0, 0.5, 1.0, 1.0],
                linear_attenuation: 0.3,
                ..Default::default()
            },
        ],
        two_sided: true,
        front: Material {
            diffuse: [0.3, 0.75, 0.4, 1.0],
            specular: [0.6, 0.6, 0.6, 1.0],
            shininess: 32.0,
            ..Default::default()
        },
        back: Material { ambient: [0.6, 0.3, 0.1, 1.0], diffuse: [1.0, 0.5, 0.1, 1.0], ..Default::default() },
        ..Default::default()
    };
    let sphere_model = Mat4::from_translation(Vec3::new(-0.9, 0.6, 0.3));
    // Keep the part of the sphere below a tilted plane through its centre (eye coordinates).
    let plane_world = glam::Vec4::new(0.3, -1.0, -0.6, 0.0);
    let eye_from_world = view;
    let plane_object = plane_world; // through the sphere's centre in its own frame
    let eye_from_object = eye_from_world * sphere_model;
    let plane_eye = eye_from_object.inverse().transpose() * plane_object;

    let programs = vec![
        FixedFunction::new(view, projection),
        FixedFunction {
            eye_from_object,
            clip_from_eye: projection,
            lighting,
            clip_planes: vec![plane_eye.to_array()],
            texture_units: Vec::new(),
        },
        FixedFunction::new(Mat4::IDENTITY, screen),
    ];
    let meshes = vec![
        ground_grid(12.0, 24, |i, j| if (i + j) % 2 == 0 { [0.75, 0.72, 0.65, 1.0] } else { [0.25, 0.28, 0.33, 1.0] }),
        quad(
            [[0.2, 0.0, -0.6], [1.6, 0.0, 0.4], [1.6, 1.3, 0.4], [0.2, 1.3, -0.6]],
            [[0.9, 0.2, 0.2, 1.0], [0.9, 0.2, 0.2, 1.0], [1.0, 0.6, 0.5, 1.0], [1.0, 0.6, 0.5, 1.0]],
        ),
        quad(
            [[0.2, 0.0, 0.4], [1.6, 0.0, -0.6], [1.6, 1.3, -0.6], [0.2, 1.3, 0.4]],
            [[0.2, 0.3, 0.9, 1.0], [0.2, 0.3, 0.9, 1.0], [0.5, 0.7, 1.0, 1.0], [0.5, 0.7, 1.0, 1.0]],
        ),
        uv_sphere(0.6, 32, 16, [1.0; 4]),
        disc([-aspect + 0.45, 0.5], 0.38, 0.16, 5, 0.0, [1.0; 4]),
        quad(
            [[-aspect, -1.0, 0.0], [aspect, -1.0, 0.0], [aspect, 1.0, 0.0], [-aspect, 1.0, 0.0]],
            [[1.0, 0.85, 0.1, 0.55]; 4],
        ),
        disc([aspect - 0.55, 0.62], 0.22, 0.0, 48, 0.0, [0.8, 0.1, 0.1, 1.0]),
        disc([aspect - 0.43, 0.42], 0.22, 0.0, 48, 0.0, [0.1, 0.8, 0.1, 1.0]),
        disc([aspect - 0.67, 0.42], 0.22, 0.0, 48, 0.0, [0.1, 0.1, 0.8, 1.0]),
    ];

    let depth_tested = {
        let mut s = RenderState::default();
        s.depth.test_enabled = true;
        s
    };
    let ground = RenderState { shade_model: ShadeModel::Flat, cull: CullMode::Back, ..depth_tested };
    let sphere = RenderState { cull: CullMode::None, ..depth_tested };
    let stencil_mark = RenderState {
        color_mask: ColorMask::NONE,
        stencil: StencilState::both(StencilFaceState {
            compare: CompareFunction::Always,
            reference: 1,
            pass_op: StencilOperation::Replace,
            ..Default::default()
        }),
        ..Default::default()
    };
    let stencil_window = RenderState {
        stencil: StencilState::both(StencilFaceState {
            compare: CompareFunction::Equal,
            reference: 1,
            ..Default::default()
        }),
        blend: BlendState::uniform(BlendComponent::OVER),
        ..Default::default()
    };
    let additive = RenderState { blend: BlendState::uniform(BlendComponent::ADDITIVE), ..Default::default() };

    let steps = vec![
        Step::Pass("clear".into()),
        Step::Clear(ClearCommand::all([0.05, 0.05, 0.08, 1.0], 1.0, 0)),
        Step::Pass("ground".into()),
        Step::Draw { mesh: 0, program: 0, state: ground, texturing: None },
        Step::Pass("depth".into()),
        Step::Draw { mesh: 1, program: 0, state: depth_tested, texturing: None },
        Step::Draw { mesh: 2, program: 0, state: depth_tested, texturing: None },
        Step::Pass("lit-sphere".into()),
        Step::Draw { mesh: 3, program: 1, state: sphere, texturing: None },
        Step::Pass("stencil-mask".into()),
        Step::Draw { mesh: 4, program: 2, state: stencil_mark, texturing: None },
        Step::Pass("stencil-window".into()),
        Step::Draw { mesh: 5, program: 2, state: stencil_window, texturing: None },
        Step::Pass("blend".into()),
        Step::Draw { mesh: 6, program: 2, state: additive, texturing: None },
        Step::Draw { mesh: 7, program: 2, state: additive, texturing: None },
        Step::Draw { mesh: 8, program: 2, state: additive, texturing: None },
    ];
    Scene {
        name: info.name.to_string(),
        description: info.description.to_string(),
        framebuffer: FramebufferDescriptor::rgba8_d24_s8(width, height),
        meshes,
        programs,
        textures: Vec::new(),
        steps,
    }
}
