//! Built-in bump-mapping scenes: eye space, tangent space (DOT3 and program), normalization.

use std::sync::Arc;

use glam::{Mat4, Vec3, Vec4};
use softgpu::{
    Attribute, ClearCommand, CullMode, DepthState, FixedFunction, FragmentProgram, FramebufferDescriptor, MagFilter,
    MinFilter, RenderState, SamplerState, TexCoordUnit, Texture, TextureFormat, TextureShader, VertexProgram, WrapMode,
};
use softgpu_techniques::bump_eye::{BumpLight, EyeSpaceBump, EyeSpaceVertex};
use softgpu_techniques::bump_tangent::{
    dot3_diffuse_envs, dot3_pass_states, dot3_specular_envs, tangent_space_texcoords, TangentSpaceBump,
    TangentSpaceVertex, TangentView,
};
use softgpu_techniques::normalize::{cube_map_sampler, Normalization, Normalizer};
use softgpu_techniques::tangent_space::vertex_frames;

use crate::builtin::BuiltinInfo;
use crate::mesh_tools::{generate_tangents, plane, torus_seamed, TriangleMesh};
use crate::procedural::{bricks_height, noise_height, normal_map_from_height};
use crate::{Mesh, Scene, SceneTextureUnit, SceneTexturing, Shared, Step};

const SIZE: (u32, u32) = (320, 180);

/// The scenes of this family.
pub const INFOS: &[BuiltinInfo] = &[
    BuiltinInfo {
        name: "bump-eye-space",
        description: "The lecture's basic algorithm (eye space): per fragment, Blinn's N' = N − h_u (P_v × N) − \
            h_v (N × P_u) from a brick height field (central differences of the heights), normalized, lit with \
            max(L·N', 0) and max(H·N', 0)^16. Left torus: infinite light and viewer; right: a local light in front \
            of it and a local viewer. Look for bevels lit on the side facing the light and dark on the far side, \
            following the light around both tori, the highlight smeared along lit bevels, no seams at s = 0 or t = 0.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "bump-tangent-dot3",
        description: "The fast algorithm (tangent space) as 2001 fixed function: the host moves L and H to tangent \
            space per vertex (MikkTSpace frames), unit 0 a 32² normalization cube map renormalizes the interpolated \
            vector, unit 1 DOT3_RGB with an RGB normal map gives max(N'·L, 0), then ambient and the vertex colour; a \
            second pass at depth EQUAL adds (N'·H)^16 by four squarings in the combiners. Left: infinite light and \
            viewer; right: local. It should match bump-tangent-program closely (slightly broader, 8-bit highlights).",
        size: SIZE,
    },
    BuiltinInfo {
        name: "bump-tangent-program",
        description: "The fast algorithm (tangent space) as a fragment program: L and H in tangent space per vertex, \
            interpolated, renormalized exactly per fragment, lit with the normal map of the same brick height field. \
            Left: infinite light and viewer; right: local. Compare with bump-eye-space: the same bricks lit the same \
            way (the bump height differs a little where |P_u| ≠ |P_v|: the Distortions slide).",
        size: SIZE,
    },
    BuiltinInfo {
        name: "normalize-cubemap",
        description: "Renormalizing the interpolated tangent-space L and H with an 8×8-per-face RGBA8 normalization \
            cube map, on a coarse 4×4-quad plane lit by a close local light. Left: the lit surface; right: the error \
            map of L (red: length error ×8, green: angle error ×8 in radians) over a dimmed image: green lines where \
            L crosses a cube-face edge (an 8² face clamped at its edge, not seamless: up to 3.9°, also visible as a \
            faint square in the highlight on the left) and a faint cell pattern of the texels elsewhere.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "normalize-newton",
        description: "Renormalizing with one Newton–Raphson reciprocal-square-root step from x0 = 1, \
            v·(3 − v·v)/2, on the same plane and light as normalize-cubemap. Left: lit; right: error map (red: length \
            error ×8, green: angle ×8): no angle error at all, a length error growing toward the middle of each \
            triangle where the interpolated vector is shortest, zero at the vertices.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "normalize-exact",
        description:
            "Renormalizing exactly (v/|v|), the reference for normalize-cubemap and normalize-newton: the same \
            plane and light; the error map on the right is black (dimmed image only).",
        size: SIZE,
    },
];

/// Builds scene `name` of this family at `width`×`height`.
pub fn scene(name: &str, width: u32, height: u32) -> Option<Scene> {
    let info = INFOS.iter().find(|i| i.name == name)?;
    let (width, height) = (width.max(1), height.max(1));
    match name {
        "bump-eye-space" => torus_scene(info, width, height, Variant::Eye),
        "bump-tangent-dot3" => torus_scene(info, width, height, Variant::Dot3),
        "bump-tangent-program" => torus_scene(info, width, height, Variant::Program),
        "normalize-cubemap" => normalize_scene(info, width, height, Normalization::CubeMap),
        "normalize-newton" => normalize_scene(info, width, height, Normalization::NewtonRaphson),
        "normalize-exact" => normalize_scene(info, width, height, Normalization::Exact),
        _ => None,
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Variant {
    Eye,
    Dot3,
    Program,
}

/// Normal-map strength: the height of h = 1 in texture widths.
const STRENGTH: f32 = 0.025;
/// Torus texture repeats around the tube's long way (s) and around the tube (t).
const REP: (f32, f32) = (6.0, 3.0);

fn repeat_sampler(min_filter: MinFilter) -> SamplerState {
    SamplerState {
        wrap_s: WrapMode::Repeat,
        wrap_t: WrapMode::Repeat,
        min_filter,
        mag_filter: MagFilter::Linear,
        ..Default::default()
    }
}

fn empty_scene(info: &BuiltinInfo, width: u32, height: u32) -> Scene {
    Scene {
        name: info.name.to_string(),
        description: info.description.to_string(),
        framebuffer: FramebufferDescriptor::rgba8_d24_s8(width, height),
        meshes: Vec::new(),
        programs: Vec::new(),
        textures: Vec::new(),
        steps: vec![Step::Clear(ClearCommand::all([0.07, 0.08, 0.1, 1.0], 1.0, 0))],
    }
}

fn base_state() -> RenderState {
    RenderState {
        cull: CullMode::Back,
        depth: DepthState { test_enabled: true, write_enabled: true, ..Default::default() },
        ..Default::default()
    }
}

fn program_step(
    mesh: usize,
    vertex: impl VertexProgram + Send + 'static,
    fragment: impl FragmentProgram + Send + 'static,
) -> Step {
    Step::ProgramDraw {
        mesh,
        vertex: Shared::new(Arc::new(vertex)),
        fragment: Shared::new(Arc::new(fragment)),
        state: base_state(),
    }
}

/// Replaces the texture-coordinate sets after (s, t) of `mesh` with `sets`.
fn with_sets(mesh: &Mesh, sets: Vec<Vec<[f32; 4]>>) -> Mesh {
    let mut out = mesh.clone();
    out.attributes.texcoords.truncate(1);
    out.attributes.texcoords.extend(sets.into_iter().map(Attribute::PerVertex));
    out
}

fn torus_scene(info: &BuiltinInfo, width: u32, height: u32, variant: Variant) -> Option<Scene> {
    let mut torus: TriangleMesh = torus_seamed(1.0, 0.42, 72, 36, REP.0, REP.1);
    // MikkTSpace frames (the torus' analytic ones are dropped), as an imported asset would get.
    torus.tangents = None;
    generate_tangents(&mut torus).ok()?;
    let base = torus.to_mesh();
    let heights = bricks_height(256, 8, 4, 0.06, 0.3).ok()?;
    let normal_map = normal_map_from_height(&heights, STRENGTH).ok()?;

    let aspect = width as f32 / height as f32;
    let projection = Mat4::perspective_rh_gl(38f32.to_radians(), aspect, 0.5, 30.0);
    let tilt = Mat4::from_rotation_x(-55f32.to_radians());
    let models = [
        Mat4::from_translation(Vec3::new(-1.5, 0.0, -5.6)) * Mat4::from_rotation_y(0.35) * tilt,
        Mat4::from_translation(Vec3::new(1.5, 0.0, -5.6)) * Mat4::from_rotation_y(-0.35) * tilt,
    ];
    let lights = [
        BumpLight { light: Vec4::new(-0.5, 0.6, 0.65, 0.0), local_viewer: false, ..Default::default() },
        BumpLight { light: Vec4::new(1.2, 1.1, -3.9, 1.0), local_viewer: true, ..Default::default() },
    ];
    let mut scene = empty_scene(info, width, height);
    match variant {
        Variant::Eye => {
            let frames = vertex_frames(&torus.positions, &torus.normals, &torus.texcoords, &torus.indices);
            let to4 = |v: &[[f32; 3]]| v.iter().map(|p| [p[0], p[1], p[2], 0.0]).collect::<Vec<_>>();
            scene.meshes.push(with_sets(&base, vec![to4(&frames.p_u), to4(&frames.p_v)]));
            let heights = Arc::new(heights);
            // The normal map's strength is in texture widths; eye space needs eye units: |P_u|
            // averaged over the torus, 2π·R/rep_s.
            let height_scale = STRENGTH * 2.0 * std::f32::consts::PI / REP.0;
            for (model, light) in models.iter().zip(lights) {
                let vertex = EyeSpaceVertex {
                    eye_from_object: *model,
                    clip_from_eye: projection,
                    texcoord_set: 0,
                    p_u_set: 1,
                    p_v_set: 2,
                };
                let fragment = EyeSpaceBump {
                    height: Arc::clone(&heights),
                    sampler: repeat_sampler(MinFilter::LinearMipmapNearest),
                    height_scale,
                    light,
                    normalize: Normalizer::new(Normalization::Exact, 32).ok()?,
                };
                scene.steps.push(program_step(0, vertex, fragment));
            }
        }
        Variant::Program => {
            scene.meshes.push(base);
            let normal_map = Arc::new(normal_map);
            for (model, light) in models.iter().zip(lights) {
                let vertex = TangentSpaceVertex {
                    eye_from_object: *model,
                    clip_from_eye: projection,
                    light,
                    texcoord_set: 0,
                    tangent_set: 1,
                };
                let fragment = TangentSpaceBump {
                    normal_map: Arc::clone(&normal_map),
                    sampler: repeat_sampler(MinFilter::LinearMipmapLinear),
                    light,
                    normalize: Normalizer::new(Normalization::Exact, 32).ok()?,
                    view: TangentView::Lit,
                };
                scene.steps.push(program_step(0, vertex, fragment));
            }
        }
        Variant::Dot3 => {
            let cube = softgpu_techniques::normalize::normalization_cube_map(32, TextureFormat::Rgba8).ok()?;
            let white = Texture::from_rgba_2d(TextureFormat::Rgba8, 1, 1, &[[1.0; 4]]).ok()?;
            scene.textures = vec![cube, normal_map, white];
            let (diffuse_state, specular_state) = dot3_pass_states(base_state());
            let squarings = 4; // (N'·H)^16, the exponent of the other two scenes
            for (model, light) in models.iter().zip(lights) {
                let (l, h) = tangent_space_texcoords(&base.attributes, 1, *model, &light);
                let st: Vec<[f32; 4]> = match &base.attributes.texcoords[0] {
                    Attribute::PerVertex(v) => v.clone(),
                    Attribute::Constant(c) => vec![*c; base.attributes.len()],
                };
                for (vectors, envs, state) in [
                    (l, dot3_diffuse_envs(light.ambient).to_vec(), diffuse_state),
                    (h, dot3_specular_envs(light.specular, squarings), specular_state),
                ] {
                    let mut mesh = base.clone();
                    mesh.attributes.colors = Attribute::Constant([light.albedo.x, light.albedo.y, light.albedo.z, 1.0]);
                    let mut sets = vec![Attribute::PerVertex(vectors)];
                    sets.extend((1..envs.len()).map(|_| Attribute::PerVertex(st.clone())));
                    mesh.attributes.texcoords = sets;
                    scene.meshes.push(mesh);
                    let units = envs.len();
                    scene.programs.push(FixedFunction {
                        eye_from_object: *model,
                        clip_from_eye: projection,
                        texture_units: vec![TexCoordUnit::default(); units],
                        ..Default::default()
                    });
                    let texturing = SceneTexturing {
                        units: envs
                            .iter()
                            .enumerate()
                            .map(|(u, env)| {
                                let (texture, sampler) = match u {
                                    0 => (0, cube_map_sampler()),
                                    1 => (1, repeat_sampler(MinFilter::LinearMipmapLinear)),
                                    _ => (2, repeat_sampler(MinFilter::Nearest)),
                                };
                                Some(SceneTextureUnit { texture, sampler, env: *env, shader: TextureShader::Standard })
                            })
                            .collect(),
                        ..Default::default()
                    };
                    scene.steps.push(Step::Draw {
                        mesh: scene.meshes.len() - 1,
                        program: scene.programs.len() - 1,
                        state,
                        texturing: Some(texturing),
                    });
                }
            }
        }
    }
    Some(scene)
}

fn normalize_scene(info: &BuiltinInfo, width: u32, height: u32, method: Normalization) -> Option<Scene> {
    let mut quad = plane(2.0, 2.0, 4);
    generate_tangents(&mut quad).ok()?;
    let heights = noise_height(128, 4, 7, 4.0).ok()?;
    let normal_map = Arc::new(normal_map_from_height(&heights, 0.01).ok()?);
    let aspect = width as f32 / height as f32;
    let projection = Mat4::perspective_rh_gl(40f32.to_radians(), aspect, 0.5, 30.0);
    // Two copies of the plane side by side, tilted toward the viewer.
    let tilt = Mat4::from_rotation_x(50f32.to_radians());
    let models = [
        Mat4::from_translation(Vec3::new(-1.15, -0.1, -3.6)) * tilt,
        Mat4::from_translation(Vec3::new(1.15, -0.1, -3.6)) * tilt,
    ];
    let mut scene = empty_scene(info, width, height);
    scene.meshes.push(quad.to_mesh());
    for (k, model) in models.iter().enumerate() {
        // A local light just above the middle of each plane, a local viewer, a sharp highlight.
        let centre = *model * Vec4::new(0.0, 0.0, 0.0, 1.0);
        let up = (*model * Vec4::new(0.0, 1.0, 0.0, 0.0)).truncate();
        let light_pos = centre.truncate() + up * 0.35 + Vec3::new(-0.2, 0.1, 0.0);
        let light = BumpLight {
            light: light_pos.extend(1.0),
            local_viewer: true,
            albedo: Vec3::new(0.55, 0.6, 0.7),
            ambient: 0.08,
            specular: Vec3::splat(0.6),
            shininess: 48.0,
        };
        let vertex = TangentSpaceVertex {
            eye_from_object: *model,
            clip_from_eye: projection,
            light,
            texcoord_set: 0,
            tangent_set: 1,
        };
        let fragment = TangentSpaceBump {
            normal_map: Arc::clone(&normal_map),
            sampler: repeat_sampler(MinFilter::LinearMipmapLinear),
            light,
            normalize: Normalizer::new(method, 8).ok()?,
            view: if k == 0 { TangentView::Lit } else { TangentView::NormalizationError { scale: 8.0 } },
        };
        scene.steps.push(program_step(0, vertex, fragment));
    }
    Some(scene)
}
