//! Built-in projected-texture and shade-first scenes: the slide projector with and without its shadow map, and a torus shaded in texture space beside the same torus shaded in image space.
//!
//! The projector scenes are a room (floor, ceiling, back and side walls) with a sphere on a
//! pedestal and a teapot; the projector hangs in the middle of the room aiming at the left wall,
//! so the right wall and the ceiling lie behind it, where an ungated point lamp would throw the
//! mirrored slide ([`overview_camera`] sees them).

use super::opaque;
use std::sync::Arc;

use glam::{Mat4, Vec3};
use softgpu::{
    ClearCommand, ColorFormat, DepthFormat, FixedFunction, FragmentProgram, FramebufferDescriptor, Light,
    LightingState, MagFilter, Material, MinFilter, RenderState, SamplerState, TexCoordUnit, TexEnv, TexEnvMode,
    Texture, TextureFormat, TextureShader, TextureTarget, Topology, VertexProgram,
};
use softgpu_techniques::projector::{
    depth_pass_state, gate_sampler, gate_texture, pass_state, shadow_map_texture, shadow_sampler, slide_sampler,
    Projector, GATE_UNIT, SHADOW_UNIT, SLIDE_UNIT,
};
use softgpu_techniques::shade_first::{
    shaded_texture_sampler, tessellate_adaptive, texture_space_framebuffer, AdaptiveTarget, ParametricSurface,
    ShadeProgram, SurfaceShading, SurfaceVertexProgram, Tessellation, Torus, UvDomainVertexProgram,
};

use super::light_pass::depth_pass_step;
use super::push;
use crate::builtin::BuiltinInfo;
use crate::mesh_tools::{self, TriangleMesh};
use crate::{Mesh, OffscreenPass, Scene, SceneTextureUnit, SceneTexturing, Shared, Step};

const SIZE: (u32, u32) = (320, 180);

/// The scenes of this family.
pub const INFOS: &[BuiltinInfo] = &[
    BuiltinInfo {
        name: "projector",
        description: "A slide projector (Segal et al. 1992) hanging mid-room throws a coloured checker slide onto \
            the left wall, a sphere on a pedestal and a teapot: EYE_LINEAR texgen into the projector's light \
            space, the per-fragment divide by q, its lamp a spot light added over the dim room light. The cells \
            bend over the sphere and teapot and stay square on the wall; nothing behind the projector (its dark \
            body, right) is lit: a 1D gate texture on q stops back-projection. Without a shadow map the slide \
            also lands on the wall behind the objects.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "projector-shadowed",
        description: "The projector scene with a shadow map rendered from the projector (a depth pass, polygon \
            offset, the comparison of r/q with 2x2 PCF in the sampler): the sphere, pedestal and teapot now cast \
            slide-free shadows onto the left wall and floor, and the slide falls only on the lit sides.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "shade-first",
        description: "Shade-first: a torus tessellated adaptively by projected size (finer where it is near and \
            large on screen), shaded in its (u, v) domain by an offscreen pass into a 1024x256 texture \
            (Blinn-Phong, a point light, a smooth two-colour pattern), then the shaded texture warped onto the \
            surface in image space (REPLACE, bilinear). Compare with shade-first-reference: the same image \
            within a few 8-bit steps, slightly softer highlights.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "shade-first-reference",
        description: "The shade-first torus, same tessellation and lighting, shaded per pixel in image space (the \
            same shading function at each pixel's interpolated (u, v)): the reference for shade-first.",
        size: SIZE,
    },
];

/// Builds scene `name` of this family at `width`×`height`.
pub fn scene(name: &str, width: u32, height: u32) -> Option<Scene> {
    match name {
        "projector" => projector_scene(width, height, &ProjectorSetup::builtin(false, width, height)?),
        "projector-shadowed" => projector_scene(width, height, &ProjectorSetup::builtin(true, width, height)?),
        "shade-first" => shade_first_scene(width, height, false),
        "shade-first-reference" => shade_first_scene(width, height, true),
        _ => None,
    }
}

/// A perspective camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// The eye, world space.
    pub eye: Vec3,
    /// Eye from world.
    pub eye_from_world: Mat4,
    /// Clip from eye.
    pub clip_from_eye: Mat4,
}

impl Camera {
    fn new(eye: Vec3, target: Vec3, fov_y_degrees: f32, width: u32, height: u32) -> Camera {
        let aspect = width.max(1) as f32 / height.max(1) as f32;
        Camera {
            eye,
            eye_from_world: Mat4::look_at_rh(eye, target, Vec3::Y),
            clip_from_eye: Mat4::perspective_rh_gl(fov_y_degrees.to_radians(), aspect, 0.1, 100.0),
        }
    }
}

/// What a projector scene draws.
#[derive(Clone, Debug)]
pub struct ProjectorSetup {
    /// Add the projector's shadow map.
    pub shadowed: bool,
    /// Gate the projected light by q (off only to show the back-projection it prevents).
    pub gated: bool,
    /// Draw the dim room light first (off: only the projector's light, on black).
    pub base_pass: bool,
    /// The lamp is a spot light whose cone just covers the frustum (off: a point lamp lighting
    /// every direction, so that the gate alone keeps the light in front).
    pub spot: bool,
    /// The slide.
    pub slide: Texture,
    /// How the slide is sampled.
    pub slide_sampler: SamplerState,
    /// The camera.
    pub camera: Camera,
}

impl ProjectorSetup {
    /// The built-in scenes' setup at `width` × `height`: the coloured checker slide, trilinear.
    pub fn builtin(shadowed: bool, width: u32, height: u32) -> Option<ProjectorSetup> {
        Some(ProjectorSetup {
            shadowed,
            gated: true,
            base_pass: true,
            spot: true,
            slide: slide_texture()?,
            slide_sampler: slide_sampler(MagFilter::Linear, MinFilter::LinearMipmapLinear),
            camera: projector_camera(width, height),
        })
    }
}

/// The slide: 8 × 6 cells, coloured and white alternating, on 256 × 192 texels (mipmapped).
pub fn slide_texture() -> Option<Texture> {
    let (w, h) = (256u32, 192u32);
    let palette = [[0.95, 0.2, 0.15], [0.95, 0.75, 0.1], [0.2, 0.8, 0.25], [0.15, 0.45, 0.95], [0.7, 0.25, 0.9]];
    let texels: Vec<[f32; 4]> = (0..w * h)
        .map(|k| {
            let (i, j) = (k % w / 32, k / w / 32);
            if (i + j) % 2 == 0 {
                let c = palette[((i / 2 + j) % 5) as usize];
                [c[0], c[1], c[2], 1.0]
            } else {
                [1.0, 1.0, 1.0, 1.0]
            }
        })
        .collect();
    let mut slide = Texture::from_rgba_2d(TextureFormat::Rgba8, w, h, &texels).ok()?;
    slide.generate_mipmaps(false);
    Some(slide)
}

/// The projector of the projector scenes.
pub fn scene_projector() -> Projector {
    Projector {
        position: Vec3::new(0.9, 1.5, -0.2),
        target: Vec3::new(-3.0, 0.45, -1.5),
        up: Vec3::Y,
        fov_y_degrees: 38.0,
        aspect: 4.0 / 3.0,
        near: 0.3,
        far: 30.0,
    }
}

/// The camera of the projector scenes: towards the left wall, the slide and the objects.
pub fn projector_camera(width: u32, height: u32) -> Camera {
    Camera::new(Vec3::new(1.3, 1.7, 2.9), Vec3::new(-1.9, 1.0, -1.2), 55.0, width, height)
}

/// A camera that sees the whole room, the right wall behind the projector included.
pub fn overview_camera(width: u32, height: u32) -> Camera {
    Camera::new(Vec3::new(0.6, 1.9, 4.6), Vec3::new(-0.2, 1.1, -1.5), 60.0, width, height)
}

/// The room's objects: mesh, world matrix, diffuse colour.
fn room() -> Vec<(TriangleMesh, Mat4, [f32; 4])> {
    let t = |x: f32, y: f32, z: f32| Mat4::from_translation(Vec3::new(x, y, z));
    let quarter = std::f32::consts::FRAC_PI_2;
    vec![
        (mesh_tools::plane(6.0, 9.0, 24), t(0.0, 0.0, -0.5), [0.75, 0.7, 0.62, 1.0]),
        (
            mesh_tools::plane(6.0, 9.0, 24),
            t(0.0, 4.0, -0.5) * Mat4::from_rotation_x(2.0 * quarter),
            [0.8, 0.8, 0.8, 1.0],
        ),
        (
            mesh_tools::plane(4.0, 9.0, 24),
            t(-3.0, 2.0, -0.5) * Mat4::from_rotation_z(-quarter),
            [0.85, 0.85, 0.85, 1.0],
        ),
        (mesh_tools::plane(4.0, 9.0, 24), t(3.0, 2.0, -0.5) * Mat4::from_rotation_z(quarter), [0.85, 0.85, 0.85, 1.0]),
        (mesh_tools::plane(6.0, 4.0, 24), t(0.0, 2.0, -5.0) * Mat4::from_rotation_x(quarter), [0.8, 0.82, 0.85, 1.0]),
        (mesh_tools::cube(0.6), t(-1.6, 0.3, -1.4), [0.6, 0.6, 0.65, 1.0]),
        (mesh_tools::uv_sphere(0.55, 48, 24), t(-1.6, 1.15, -1.4), [0.95, 0.95, 0.95, 1.0]),
        (mesh_tools::teapot(1.8, 8), t(-1.3, 0.0, -0.15) * Mat4::from_rotation_y(0.8), [0.95, 0.92, 0.85, 1.0]),
    ]
}

fn modulate() -> TexEnv {
    TexEnv { mode: TexEnvMode::Modulate, ..Default::default() }
}

fn framebuffer(width: u32, height: u32) -> FramebufferDescriptor {
    FramebufferDescriptor {
        width,
        height,
        color: Some(ColorFormat::Rgba8),
        depth: Some(DepthFormat::D24),
        stencil_bits: 0,
    }
}

fn empty_scene(name: &str, width: u32, height: u32, clear: [f32; 4]) -> Scene {
    let description = INFOS.iter().find(|i| i.name == name).map_or("", |i| i.description);
    Scene {
        name: name.to_string(),
        description: description.to_string(),
        framebuffer: framebuffer(width, height),
        meshes: Vec::new(),
        programs: Vec::new(),
        textures: Vec::new(),
        steps: vec![Step::Clear(ClearCommand { color: Some(clear), depth: Some(1.0), ..Default::default() })],
    }
}

/// The projector scene: base pass (dim room light), optional depth pass from the projector, then
/// the projector pass added at depth EQUAL.
pub fn projector_scene(width: u32, height: u32, setup: &ProjectorSetup) -> Option<Scene> {
    let name = if setup.shadowed { "projector-shadowed" } else { "projector" };
    let mut scene = empty_scene(name, width, height, [0.0, 0.0, 0.0, 1.0]);
    let camera = setup.camera;
    let projector = scene_projector();
    projector.validate().ok()?;
    let objects = room();
    let meshes: Vec<usize> = objects.iter().map(|(m, _, _)| push(&mut scene.meshes, m.to_mesh())).collect();
    let slide = push(&mut scene.textures, setup.slide.clone());
    let gate = push(&mut scene.textures, gate_texture().ok()?);
    let shadow = if setup.shadowed {
        let size = 512;
        let map = push(&mut scene.textures, shadow_map_texture(size).ok()?);
        let draws = objects
            .iter()
            .zip(&meshes)
            .map(|((_, world, _), &mesh)| Step::Draw {
                mesh,
                program: push(&mut scene.programs, projector.depth_pass_program(*world)),
                state: depth_pass_state(1.5, 2.0),
                texturing: None,
            })
            .collect();
        scene.steps.push(depth_pass_step("projector depth", size, map, 0, draws));
        Some(map)
    } else {
        None
    };
    scene.steps.push(Step::Pass("room light".to_string()));
    let room_light = Light {
        enabled: true,
        diffuse: [0.4, 0.4, 0.42, 1.0],
        position: (camera.eye_from_world * Vec3::new(0.0, 3.8, 1.0).extend(1.0)).to_array(),
        ..Default::default()
    };
    for ((_, world, diffuse), &mesh) in objects.iter().zip(&meshes) {
        let material =
            Material { ambient: *diffuse, diffuse: *diffuse, specular: [0.0, 0.0, 0.0, 1.0], ..Default::default() };
        let lighting = LightingState {
            enabled: setup.base_pass,
            lights: vec![room_light],
            model_ambient: [0.22, 0.22, 0.24, 1.0],
            normalize: true,
            front: material,
            back: material,
            ..Default::default()
        };
        let mut program = FixedFunction::new(camera.eye_from_world * *world, camera.clip_from_eye);
        program.lighting = lighting;
        let program = push(&mut scene.programs, program);
        // Without the base pass the objects only lay down depth, in black.
        let mut state = opaque();
        if !setup.base_pass {
            state.color_mask = softgpu::ColorMask::NONE;
        }
        scene.steps.push(Step::Draw { mesh, program, state, texturing: None });
    }
    scene.steps.push(Step::Pass("projector".to_string()));
    let mut lamp = projector.spot_light(camera.eye_from_world, [1.0, 1.0, 1.0, 1.0], 4.0, 1.0);
    if !setup.spot {
        lamp.spot_cutoff = 180.0;
    }
    for ((_, world, diffuse), &mesh) in objects.iter().zip(&meshes) {
        let program = projector.pass_program(
            camera.eye_from_world,
            *world,
            camera.clip_from_eye,
            lamp,
            *diffuse,
            [0.25, 0.25, 0.25, 1.0],
            24.0,
            shadow.is_some(),
        );
        let program = push(&mut scene.programs, program);
        let mut units = vec![None; 2];
        units[SLIDE_UNIT] = Some(SceneTextureUnit {
            texture: slide,
            sampler: setup.slide_sampler,
            env: modulate(),
            shader: TextureShader::Standard,
        });
        if setup.gated {
            units[GATE_UNIT] = Some(SceneTextureUnit {
                texture: gate,
                sampler: gate_sampler(),
                env: modulate(),
                shader: TextureShader::Standard,
            });
        }
        if let Some(map) = shadow {
            units.resize(SHADOW_UNIT + 1, None);
            units[SHADOW_UNIT] = Some(SceneTextureUnit {
                texture: map,
                sampler: shadow_sampler(),
                env: modulate(),
                shader: TextureShader::Standard,
            });
        }
        scene.steps.push(Step::Draw {
            mesh,
            program,
            state: pass_state(),
            texturing: Some(SceneTexturing { units, ..Default::default() }),
        });
    }
    if !setup.base_pass {
        return Some(scene);
    }
    // The projector's body, a dark box just behind the lens (in neither projector pass).
    let axis = (projector.target - projector.position).normalize();
    let body = Mat4::from_translation(projector.position - 0.18 * axis);
    let mesh = push(&mut scene.meshes, mesh_tools::cube(0.25).to_mesh());
    let mut program = FixedFunction::new(camera.eye_from_world * body, camera.clip_from_eye);
    program.lighting = LightingState {
        enabled: true,
        lights: vec![room_light],
        model_ambient: [0.2, 0.2, 0.2, 1.0],
        normalize: true,
        front: Material { ambient: [0.25, 0.22, 0.2, 1.0], diffuse: [0.25, 0.22, 0.2, 1.0], ..Default::default() },
        ..Default::default()
    };
    let program = push(&mut scene.programs, program);
    scene.steps.push(Step::Draw { mesh, program, state: opaque(), texturing: None });
    Some(scene)
}

/// Everything the shade-first scenes share: the surface, its placement and lighting, the camera,
/// the adaptive tessellation's target and the texture-space resolution.
#[derive(Clone, Copy, Debug)]
pub struct ShadeFirstSetup {
    /// The surface.
    pub torus: Torus,
    /// Its world matrix.
    pub world_from_object: Mat4,
    /// The camera.
    pub camera: Camera,
    /// The lighting.
    pub shading: SurfaceShading,
    /// How adaptive tessellation measures the screen.
    pub adaptive: AdaptiveTarget,
    /// The shaded texture's size.
    pub texture_size: (u32, u32),
}

/// The shade-first scenes' setup at `width` × `height`.
pub fn shade_first_setup(width: u32, height: u32) -> ShadeFirstSetup {
    let torus = Torus { major: 1.0, minor: 0.42 };
    let world_from_object = Mat4::from_rotation_x(0.45) * Mat4::from_rotation_y(0.3);
    let camera = Camera::new(Vec3::new(0.0, 1.1, 2.7), Vec3::new(0.0, -0.15, 0.0), 52.0, width, height);
    let shading = SurfaceShading {
        world_from_object,
        light_position: Vec3::new(1.5, 3.0, 2.5),
        light_color: Vec3::ONE,
        eye: camera.eye,
        ambient: 0.12,
        albedo: [Vec3::new(0.85, 0.3, 0.12), Vec3::new(0.15, 0.45, 0.55)],
        pattern: [12.0, 4.0],
        specular: 0.6,
        shininess: 40.0,
    };
    let adaptive = AdaptiveTarget {
        clip_from_object: camera.clip_from_eye * camera.eye_from_world * world_from_object,
        viewport: (width, height),
        max_edge_pixels: 8.0,
        min_levels: [3, 2],
        max_levels: [10, 9],
    };
    ShadeFirstSetup { torus, world_from_object, camera, shading, adaptive, texture_size: (1024, 256) }
}

impl ShadeFirstSetup {
    /// The adaptive tessellation both scenes draw (`None` for a degenerate viewport).
    pub fn tessellation(&self) -> Option<Tessellation> {
        tessellate_adaptive(&self.torus, &self.adaptive).ok()
    }
}

/// `shade-first` (texture-space shading, then the warp) or `shade-first-reference` (image space).
pub fn shade_first_scene(width: u32, height: u32, reference: bool) -> Option<Scene> {
    let setup = shade_first_setup(width, height);
    shade_first_scene_with(width, height, reference, &setup)
}

/// One shade-first surface as a scene draws it: the texture-space pass and the warp, or the
/// image-space reference.
#[derive(Clone, Copy, Debug)]
pub struct ShadeFirstDraw<S> {
    /// The surface.
    pub surface: S,
    /// The lighting (its `world_from_object` places the surface).
    pub shading: SurfaceShading,
    /// Eye from object space of the final view.
    pub eye_from_object: Mat4,
    /// Clip from eye space of the final view.
    pub clip_from_eye: Mat4,
    /// The shaded texture's size.
    pub texture_size: (u32, u32),
    /// Shade per pixel in image space instead (the reference).
    pub reference: bool,
    /// The final pass's state.
    pub state: RenderState,
}

/// The steps of one shade-first draw.
#[derive(Clone, Debug)]
pub struct ShadeFirstSteps {
    /// The offscreen pass shading the surface in its (u, v) domain (`None` for the reference); it
    /// depends on nothing else drawn, so it may run anywhere before `draw`.
    pub texture_pass: Option<Step>,
    /// The warp (the shaded texture REPLACEd onto the surface) or the image-space shading.
    pub draw: Step,
}

/// Adds `tessellation` (as a mesh), the shaded texture and the warp's program to `scene` and
/// returns the steps that draw `draw` (`None` when the texture cannot be made).
pub fn shade_first_steps<S: ParametricSurface + Copy + 'static>(
    scene: &mut Scene,
    tessellation: &Tessellation,
    draw: &ShadeFirstDraw<S>,
) -> Option<ShadeFirstSteps> {
    let mesh = push(
        &mut scene.meshes,
        Mesh {
            attributes: tessellation.attributes.clone(),
            indices: Some(tessellation.indices.clone()),
            topology: Topology::TriangleList,
        },
    );
    let shade: Arc<dyn FragmentProgram + Send> =
        Arc::new(ShadeProgram { surface: draw.surface, shading: draw.shading });
    if draw.reference {
        let vertex: Arc<dyn VertexProgram + Send> =
            Arc::new(SurfaceVertexProgram { eye_from_object: draw.eye_from_object, clip_from_eye: draw.clip_from_eye });
        let draw =
            Step::ProgramDraw { mesh, vertex: Shared::new(vertex), fragment: Shared::new(shade), state: draw.state };
        return Some(ShadeFirstSteps { texture_pass: None, draw });
    }
    let (tw, th) = draw.texture_size;
    let shaded = push(&mut scene.textures, Texture::new(TextureTarget::D2, TextureFormat::Rgba8, tw, th, 1).ok()?);
    let uv_pass: Arc<dyn VertexProgram + Send> = Arc::new(UvDomainVertexProgram);
    let texture_pass = Step::Offscreen(OffscreenPass {
        framebuffer: texture_space_framebuffer(tw, th),
        steps: vec![
            Step::Pass("shade in texture space".to_string()),
            Step::Clear(ClearCommand { color: Some([0.0; 4]), ..Default::default() }),
            Step::ProgramDraw {
                mesh,
                vertex: Shared::new(uv_pass),
                fragment: Shared::new(shade),
                state: RenderState::default(),
            },
        ],
        texture: shaded,
        face: 0,
        depth: false,
    });
    let program = push(
        &mut scene.programs,
        FixedFunction {
            eye_from_object: draw.eye_from_object,
            clip_from_eye: draw.clip_from_eye,
            texture_units: vec![TexCoordUnit::default()],
            ..Default::default()
        },
    );
    let unit = SceneTextureUnit {
        texture: shaded,
        sampler: shaded_texture_sampler(draw.surface.periodic()),
        env: TexEnv { mode: TexEnvMode::Replace, ..Default::default() },
        shader: TextureShader::Standard,
    };
    let draw = Step::Draw {
        mesh,
        program,
        state: draw.state,
        texturing: Some(SceneTexturing { units: vec![Some(unit)], ..Default::default() }),
    };
    Some(ShadeFirstSteps { texture_pass: Some(texture_pass), draw })
}

/// The shade-first scenes for a given setup (another texture size, tessellation target, ...).
pub fn shade_first_scene_with(width: u32, height: u32, reference: bool, setup: &ShadeFirstSetup) -> Option<Scene> {
    let name = if reference { "shade-first-reference" } else { "shade-first" };
    let mut scene = empty_scene(name, width, height, [0.08, 0.1, 0.16, 1.0]);
    let tessellation = setup.tessellation()?;
    let draw = ShadeFirstDraw {
        surface: setup.torus,
        shading: setup.shading,
        eye_from_object: setup.camera.eye_from_world * setup.world_from_object,
        clip_from_eye: setup.camera.clip_from_eye,
        texture_size: setup.texture_size,
        reference,
        state: opaque(),
    };
    let steps = shade_first_steps(&mut scene, &tessellation, &draw)?;
    scene.steps.extend(steps.texture_pass);
    let pass = if reference { "shade in image space" } else { "warp to image space" };
    scene.steps.push(Step::Pass(pass.to_string()));
    scene.steps.push(steps.draw);
    Some(scene)
}
