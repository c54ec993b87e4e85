//! Built-in scenes of the "Shading space" slide: one normal-mapped scene lit in eye, tangent and
//! world space, and one smooth scene shaded per vertex and per fragment.

use std::sync::Arc;

use glam::{Mat4, Vec3, Vec4};
use softgpu::{
    ClearCommand, CullMode, DepthState, FragmentProgram, FramebufferDescriptor, MagFilter, MinFilter, RenderState,
    SamplerState, VertexProgram, WrapMode,
};
use softgpu_techniques::bump_eye::BumpLight;
use softgpu_techniques::normalize::{Normalization, Normalizer};
use softgpu_techniques::shading_frequency::{BlinnPhongFragment, BlinnPhongVertex, ShadingFrequency};
use softgpu_techniques::shading_space::{NormalMapInput, ShadingSpace, ShadingSpacePrograms, SpaceLight};

use crate::builtin::BuiltinInfo;
use crate::mesh_tools::{generate_tangents, torus_seamed, uv_sphere};
use crate::procedural::{bricks_height, normal_map_from_height};
use crate::{Scene, Shared, Step};

const SIZE: (u32, u32) = (320, 180);

/// The scenes of this family.
pub const INFOS: &[BuiltinInfo] = &[
    BuiltinInfo {
        name: "bump-space-eye",
        description: "Shading space: eye. The light moves to eye space once per frame; per vertex P, N and T move \
            to eye space; P and the frame rows T, B, N are interpolated (14 varyings) and per fragment the \
            normal-map normal moves out of tangent space. A brick normal map on a torus and a sphere, a local light \
            upper left: mortar grooves lit on the side facing the light. Identical to bump-space-world and within \
            4/255 of bump-space-tangent (measured).",
        size: SIZE,
    },
    BuiltinInfo {
        name: "bump-space-tangent",
        description: "Shading space: tangent (the lecture's fast algorithm). Light and eye move to object space \
            once per frame; per vertex the unit L and H are projected onto the vertex's frame; only L, H and (s, t) are \
            interpolated (8 varyings); per fragment nothing moves. The same torus, sphere and bricks as \
            bump-space-eye, and indistinguishable from it: interpolating L and H over vertices whose frames differ \
            changes pixels by at most 4/255 (measured), where the frame turns fast (inner ring, poles).",
        size: SIZE,
    },
    BuiltinInfo {
        name: "bump-space-world",
        description: "Shading space: world, where environment maps live. Nothing moves per frame; per vertex P, N \
            and T move to world space, the frame rows are interpolated and per fragment the normal moves out of \
            tangent space. Should look identical to bump-space-eye (the two differ by a rigid motion).",
        size: SIZE,
    },
    BuiltinInfo {
        name: "shade-per-vertex",
        description: "Per-vertex (Gouraud) Blinn–Phong, exponent 80, on two spheres: left 12×6 quads, right \
            24×12. The same equation as shade-per-fragment, evaluated at the vertices, clamped and interpolated: \
            on the left sphere the tight highlight falls between vertices and is gone (only a faint brightening \
            of the nearest triangles remains); on the right it is a smeared diamond along triangle edges; facets \
            show on the silhouettes and in the diffuse shading.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "shade-per-fragment",
        description: "Per-fragment (Phong) Blinn–Phong of the same two spheres: the normal interpolated and \
            renormalized per fragment, so both spheres show a small round highlight upper left; only the \
            polygonal silhouette of the coarse sphere remains.",
        size: SIZE,
    },
];

/// Builds scene `name` of this family at `width`×`height`.
pub fn scene(name: &str, width: u32, height: u32) -> Option<Scene> {
    INFOS.iter().find(|i| i.name == name)?;
    match name {
        "bump-space-eye" => space_scene(ShadingSpace::Eye, width, height),
        "bump-space-tangent" => space_scene(ShadingSpace::Tangent, width, height),
        "bump-space-world" => space_scene(ShadingSpace::World, width, height),
        "shade-per-vertex" => frequency_scene(ShadingFrequency::PerVertex, width, height),
        "shade-per-fragment" => frequency_scene(ShadingFrequency::PerFragment, width, height),
        _ => None,
    }
}

/// The background the scenes clear to.
pub const BACKGROUND: [f32; 4] = [0.06, 0.07, 0.09, 1.0];

fn empty_scene(name: &str, width: u32, height: u32) -> Scene {
    let info = INFOS.iter().find(|i| i.name == name).expect("a name of this family");
    Scene {
        name: info.name.to_string(),
        description: info.description.to_string(),
        framebuffer: FramebufferDescriptor::rgba8_d24_s8(width.max(1), height.max(1)),
        meshes: Vec::new(),
        programs: Vec::new(),
        textures: Vec::new(),
        steps: vec![Step::Clear(ClearCommand::all(BACKGROUND, 1.0, 0))],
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
        state: RenderState {
            cull: CullMode::Back,
            depth: DepthState { test_enabled: true, write_enabled: true, ..Default::default() },
            ..Default::default()
        },
    }
}

/// The camera of both scenes: world → eye, eye → clip, and the eye's world position.
fn camera(width: u32, height: u32) -> (Mat4, Mat4, Vec3) {
    let eye = Vec3::new(0.0, 1.4, 4.6);
    let eye_from_world = Mat4::look_at_rh(eye, Vec3::new(0.0, -0.1, 0.0), Vec3::Y);
    let aspect = width.max(1) as f32 / height.max(1) as f32;
    (eye_from_world, Mat4::perspective_rh_gl(40f32.to_radians(), aspect, 0.5, 30.0), eye)
}

/// The normal-mapped scene lit in `space` at `width`×`height` (`bump-space-*` at 320×180).
pub fn space_scene(space: ShadingSpace, width: u32, height: u32) -> Option<Scene> {
    let name = match space {
        ShadingSpace::Eye => "bump-space-eye",
        ShadingSpace::Tangent => "bump-space-tangent",
        ShadingSpace::World => "bump-space-world",
    };
    let mut scene = empty_scene(name, width, height);
    let mut torus = torus_seamed(1.0, 0.4, 48, 24, 6.0, 3.0);
    torus.tangents = None;
    generate_tangents(&mut torus).ok()?;
    let mut sphere = uv_sphere(0.8, 32, 16);
    for st in &mut sphere.texcoords {
        st[0] *= 2.0; // bricks about twice as wide as tall, as on the torus
    }
    sphere.tangents = None;
    generate_tangents(&mut sphere).ok()?;
    scene.meshes = vec![torus.to_mesh(), sphere.to_mesh()];
    let heights = bricks_height(256, 8, 4, 0.08, 0.35).ok()?;
    let normal_map = Arc::new(normal_map_from_height(&heights, 0.03).ok()?);
    let (eye_from_world, clip_from_eye, eye) = camera(width, height);
    let light = SpaceLight {
        light: Vec4::new(-2.5, 3.0, 3.0, 1.0),
        eye,
        material: BumpLight {
            albedo: Vec3::new(0.78, 0.6, 0.45),
            ambient: 0.1,
            specular: Vec3::splat(0.45),
            shininess: 24.0,
            ..Default::default()
        },
    };
    let sampler = SamplerState {
        wrap_s: WrapMode::Repeat,
        wrap_t: WrapMode::Repeat,
        min_filter: MinFilter::LinearMipmapLinear,
        mag_filter: MagFilter::Linear,
        ..Default::default()
    };
    let models = [
        Mat4::from_translation(Vec3::new(-1.25, 0.0, 0.0))
            * Mat4::from_rotation_y(0.5)
            * Mat4::from_rotation_x(60f32.to_radians()),
        Mat4::from_translation(Vec3::new(1.45, 0.05, 0.2)) * Mat4::from_rotation_y(-0.6),
    ];
    for (mesh, world_from_object) in models.into_iter().enumerate() {
        let input = NormalMapInput {
            normal_map: Arc::clone(&normal_map),
            sampler,
            normalize: Normalizer::new(Normalization::Exact, 32).ok()?,
        };
        let programs =
            ShadingSpacePrograms::new(space, world_from_object, eye_from_world, clip_from_eye, &light, input, 0, 1);
        scene.steps.push(program_step(mesh, programs.vertex, programs.fragment));
    }
    Some(scene)
}

/// The two smooth spheres shaded at `frequency` (`shade-per-*` at 320×180).
pub fn frequency_scene(frequency: ShadingFrequency, width: u32, height: u32) -> Option<Scene> {
    let name = match frequency {
        ShadingFrequency::PerVertex => "shade-per-vertex",
        ShadingFrequency::PerFragment => "shade-per-fragment",
    };
    let mut scene = empty_scene(name, width, height);
    scene.meshes = vec![uv_sphere(1.0, 12, 6).to_mesh(), uv_sphere(1.0, 24, 12).to_mesh()];
    let (eye_from_world, clip_from_eye, eye) = camera(width, height);
    let light = SpaceLight {
        light: Vec4::new(-3.0, 4.0, 4.0, 1.0),
        eye,
        material: BumpLight {
            albedo: Vec3::new(0.25, 0.42, 0.75),
            ambient: 0.12,
            specular: Vec3::splat(0.9),
            shininess: 80.0,
            ..Default::default()
        },
    };
    let clip_from_world = clip_from_eye * eye_from_world;
    let models = [
        Mat4::from_translation(Vec3::new(-1.3, 0.0, 0.0)) * Mat4::from_rotation_y(0.3),
        Mat4::from_translation(Vec3::new(1.3, 0.0, 0.0)) * Mat4::from_rotation_y(0.3),
    ];
    for (mesh, world_from_object) in models.into_iter().enumerate() {
        let vertex = BlinnPhongVertex { frequency, world_from_object, clip_from_world, light };
        let fragment = BlinnPhongFragment { frequency, light };
        scene.steps.push(program_step(mesh, vertex, fragment));
    }
    Some(scene)
}
