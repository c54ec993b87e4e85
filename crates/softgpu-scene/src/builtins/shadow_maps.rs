//! Built-in shadow-map scenes: Williams' form against the gated and stencil forms, bias too small, too large and right (animated), hardware 2×2 and 4×4 PCF, an omnidirectional cube map, and PCSS soft shadows.
//!
//! Three worlds: the yard (a spot light, a point source at a finite position, over a ground and
//! four objects), the field (a directional light grazing the ground, which moves with the frame
//! number in the bias scenes and sm-pcf-4x4), and the ring (a point light among five objects, six
//! cube faces).
//! Every map is rendered straight into its depth texture by a [`Step::Offscreen`] light pass each
//! frame (six for the cube), so the light passes are in the frame's statistics and a moving light
//! moves its shadows. Fixed-function lookups sample it through a texture unit; the fragment
//! programs (4×4 PCF, PCSS, the cube) are [`Step::SampledProgramDraw`]s handed this frame's map.
//! (The lecture's other form, copying the depth buffer into the texture with glCopyTexSubImage, is
//! `shadow_map::render_depth_map`, tested against this one.)

use super::opaque;
use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3};
use softgpu::{
    Attribute, ClearCommand, CompareFunction, FixedFunction, FramebufferDescriptor, Light, LightingState, Material,
    SamplerState, TexCoordUnit, TexEnv, TextureShader, VertexProgram,
};
use softgpu_techniques::shadow_map::{
    ambient_of, depth_cube_texture, depth_map_texture, depth_pass_program, depth_pass_state, gated_env, matte_env,
    normal_offset_texcoords, omni_direction_texgen, shadow_lookup_from_texcoords, shadow_lookup_texgen, shadow_sampler,
    stencil_lit_state, stencil_mark_sampler, stencil_mark_state, williams_env, LightView, OmniShadowShading, Pcss,
    ProgramFilter, ShadowBias, ShadowFilter, ShadowedShading,
};

use super::light_pass::depth_pass_step;
use super::push;
use crate::builtin::BuiltinInfo;
use crate::mesh_tools::{self, TriangleMesh};
use crate::{Mesh, SampledFragmentProgram, Scene, SceneTextureUnit, SceneTexturing, Shared, Step};

const SIZE: (u32, u32) = (320, 180);

/// The scenes of this family.
pub const INFOS: &[BuiltinInfo] = &[
    BuiltinInfo {
        name: "sm-williams",
        description: "Williams' shadow map (1978) in its original form: the lit colour MODULATEd by the shadow \
            matte (a 1024² depth map rendered from the spot light into a depth texture, looked up through \
            EYE_LINEAR texgen and compared by the sampler). The shadows are pure black: the matte attenuates \
            after reflection, so it removes the ambient light too (compare sm-gated).",
        size: SIZE,
    },
    BuiltinInfo {
        name: "sm-gated",
        description: "The correct form: the shadow test gates only the light's contribution before it is \
            added, INTERPOLATE(lit, ambient, matte) in one combiner stage; the yard of sm-williams, identical \
            in lit pixels, while the shadows keep the ambient colour of what they fall on.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "sm-stencil",
        description: "The lecture's second algorithm: an ambient pass, then the shadow comparison (in alpha, \
            DEPTH_TEXTURE_MODE ALPHA) through the alpha test sets stencil where lit, then the lit pass draws \
            only there (depth EQUAL); the same picture as sm-gated in three passes.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "sm-bias-acne",
        description: "Too little bias (none): a directional light grazes the field and every lit surface \
            shadows itself in moire bands of acne, the lookup's depth landing on either side of the map's \
            quantized, texel-sized steps. Animated: the light circles with the frame number (--frames).",
        size: SIZE,
    },
    BuiltinInfo {
        name: "sm-bias-peter-pan",
        description: "Too much bias (a constant 0.05 of the depth range, one world unit): the acne is gone \
            but the shadows start too far back: where an occluder is thinner than the bias, light leaks \
            under it, so the ball's and the post's shadows detach from their bases and the objects seem to \
            float; the box's shadow shrinks by the bias. Animated like sm-bias-acne.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "sm-bias-right",
        description: "Just right: slope-scaled polygon offset in the light pass (factor 1.5, 4 units) and a \
            half-texel normal offset of the lookup: no acne on the lit ground or the objects, shadows \
            attached at the contact. Animated: as the light circles and rises the slope-scaled bias follows \
            the grazing angle.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "sm-pcf-2x2",
        description: "Hardware percentage-closer filtering: GL_LINEAR with comparison weighs the four nearest \
            texels' comparison results bilinearly; a coarse 256² map of the field, so the shadow edges are \
            stair-stepped with a one-texel soft ramp.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "sm-pcf-4x4",
        description: "Percentage-closer filtering with a 4x4 kernel (Reeves, Salesin and Cook): 16 NEAREST \
            comparisons averaged in a fragment program (the lecture's 11/16 example is its unit test), on the \
            same 256² map as sm-pcf-2x2: the edges become four-texel-wide ramps of 17 levels (the wider kernel \
            needs a wider slope-scaled bias, factor 4). Animated like sm-bias-acne: the program samples the map \
            its frame's light pass rendered.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "sm-omni",
        description: "An omnidirectional shadow map: six 90-degree depth passes from a point light into the \
            faces of a depth cube; a fragment program reads the face's depth along the light-to-fragment \
            direction and compares it with that direction's own face depth. Shadows radiate in every \
            direction from the light among five objects.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "sm-soft",
        description: "Soft shadows from an area light (PCSS): a blocker search in the map, the penumbra width \
            from the mean blocker depth and the light's size, then PCF that wide: shadows are hard where \
            objects touch the ground and widen with the distance from the occluder (the post's tip, the \
            ring).",
        size: SIZE,
    },
];

/// The scenes that move with the frame number.
const ANIMATED: &[&str] = &["sm-bias-acne", "sm-bias-peter-pan", "sm-bias-right", "sm-pcf-4x4"];

/// Builds scene `name` of this family at `width`×`height` (frame 0).
pub fn scene(name: &str, width: u32, height: u32) -> Option<Scene> {
    scene_at_frame(name, width, height, 0)
}

/// True for the scenes of this family whose light moves with the frame number.
pub fn is_animated(name: &str) -> bool {
    ANIMATED.contains(&name)
}

/// Builds frame `frame` of scene `name` (only the field's scenes but sm-pcf-2x2 move).
pub fn scene_at_frame(name: &str, width: u32, height: u32, frame: u32) -> Option<Scene> {
    scene_in_world(name, width, height, frame, &|_| {})
}

/// Frame `frame` of scene `name` with its world changed by `adjust` before it is built (the
/// viewer moves the camera, `eye_from_world`, and turns the light, [`ShadowWorld::turn_light`]);
/// an `adjust` that changes nothing builds [`scene_at_frame`]'s scene.
pub fn scene_in_world(
    name: &str,
    width: u32,
    height: u32,
    frame: u32,
    adjust: &dyn Fn(&mut ShadowWorld),
) -> Option<Scene> {
    let info = INFOS.iter().find(|i| i.name == name)?;
    let aspect = width.max(1) as f32 / height.max(1) as f32;
    let turned = |mut world: ShadowWorld| {
        adjust(&mut world);
        world
    };
    let hard = ShadowBias { slope: 1.5, units: 4.0, ..ShadowBias::NONE };
    match name {
        "sm-williams" => fixed_scene(info, width, height, &turned(yard_world(aspect)), Form::Williams, 1024, hard),
        "sm-gated" => fixed_scene(info, width, height, &turned(yard_world(aspect)), Form::Gated, 1024, hard),
        "sm-stencil" => fixed_scene(info, width, height, &turned(yard_world(aspect)), Form::Stencil, 1024, hard),
        "sm-bias-acne" => {
            fixed_scene(info, width, height, &turned(field_world(aspect, frame)), Form::Gated, 1024, ShadowBias::NONE)
        }
        "sm-bias-peter-pan" => {
            fixed_scene(info, width, height, &turned(field_world(aspect, frame)), Form::Gated, 1024, PETER_PAN_BIAS)
        }
        "sm-bias-right" => {
            fixed_scene(info, width, height, &turned(field_world(aspect, frame)), Form::Gated, 1024, RIGHT_BIAS)
        }
        "sm-pcf-2x2" => {
            fixed_scene(info, width, height, &turned(field_world(aspect, 0)), Form::Linear, 256, RIGHT_BIAS)
        }
        "sm-pcf-4x4" => program_scene(
            info,
            width,
            height,
            &turned(field_world(aspect, frame)),
            ProgramKind::Pcf4,
            256,
            PCF_4X4_BIAS,
        ),
        "sm-omni" => omni_scene(info, width, height, &turned(ring_world(aspect))),
        "sm-soft" => program_scene(info, width, height, &turned(yard_world(aspect)), ProgramKind::Pcss, 1024, hard),
        _ => None,
    }
}

/// The bias of sm-bias-peter-pan: a constant 0.05 of the depth range (one world unit).
pub const PETER_PAN_BIAS: ShadowBias = ShadowBias { constant: 0.05, slope: 0.0, units: 0.0, normal_offset: 0.0 };

/// The bias of sm-bias-right: polygon offset (1.5, 4) and a normal offset of half a texel of the
/// field's 1024² map (12 world units wide).
pub const RIGHT_BIAS: ShadowBias = ShadowBias { constant: 0.0, slope: 1.5, units: 4.0, normal_offset: 0.006 };

/// The bias of sm-pcf-4x4: taps up to two texels from the lookup need the slope term twice as
/// wide as one texel's (polygon offset factor 4, 4 units), with the same normal offset.
pub const PCF_4X4_BIAS: ShadowBias = ShadowBias { constant: 0.0, slope: 4.0, units: 4.0, normal_offset: 0.006 };

/// An object of a shadow world.
#[derive(Clone, Debug)]
pub struct ShadowObject {
    /// Its triangles (object space, with normals).
    pub mesh: TriangleMesh,
    /// World from object (rigid).
    pub world_from_object: Mat4,
    /// Diffuse (and ambient) colour.
    pub diffuse: [f32; 4],
    /// False for things that are drawn but cast no shadow (the light's marker).
    pub casts: bool,
}

/// The light of a shadow world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShadowLight {
    /// A spot light: a point source at `position` aimed at `target`, GL spot cutoff `cutoff`°.
    Spot {
        /// World position.
        position: Vec3,
        /// Where it points.
        target: Vec3,
        /// GL_SPOT_CUTOFF, degrees.
        cutoff: f32,
    },
    /// A directional light: `towards_light` is the unit vector to the light.
    Directional {
        /// Towards the light.
        towards_light: Vec3,
    },
    /// A point light at `position` shining everywhere.
    Point {
        /// World position.
        position: Vec3,
    },
}

/// A world for shadow scenes: objects, the eye and the light with the view its map uses.
#[derive(Clone, Debug)]
pub struct ShadowWorld {
    /// What is drawn.
    pub objects: Vec<ShadowObject>,
    /// Eye from world (the camera).
    pub eye_from_world: Mat4,
    /// Clip from eye.
    pub clip_from_eye: Mat4,
    /// The light.
    pub light: ShadowLight,
    /// The view its 2D map is rendered with (unused for point lights).
    pub light_view: LightView,
    /// The sky.
    pub clear: [f32; 4],
}

impl ShadowWorld {
    /// Turns the light, and the view its map is rendered with, by `degrees` about the world's y
    /// axis (a point light on the axis stays where it is).
    pub fn turn_light(&mut self, degrees: f32) {
        let turn = Mat4::from_rotation_y(degrees.to_radians());
        self.light = match self.light {
            ShadowLight::Spot { position, target, cutoff } => ShadowLight::Spot {
                position: turn.transform_point3(position),
                target: turn.transform_point3(target),
                cutoff,
            },
            ShadowLight::Directional { towards_light } => {
                ShadowLight::Directional { towards_light: turn.transform_vector3(towards_light) }
            }
            ShadowLight::Point { position } => ShadowLight::Point { position: turn.transform_point3(position) },
        };
        self.light_view.light_from_world *= turn.inverse();
    }
}

fn translate(x: f32, y: f32, z: f32) -> Mat4 {
    Mat4::from_translation(Vec3::new(x, y, z))
}

fn object(mesh: TriangleMesh, world_from_object: Mat4, diffuse: [f32; 3]) -> ShadowObject {
    ShadowObject { mesh, world_from_object, diffuse: [diffuse[0], diffuse[1], diffuse[2], 1.0], casts: true }
}

/// The yard: a spot light (a point source at (3, 4.2, 2.4), cos⁸ falloff) over a ground with a box, a ball, an
/// upright ring and a post; the world of sm-williams, sm-gated, sm-stencil, sm-soft and
/// [`shadow_mask_scene`].
pub fn yard_world(aspect: f32) -> ShadowWorld {
    let position = Vec3::new(3.0, 4.2, 2.4);
    let target = Vec3::new(0.0, 0.3, 0.0);
    ShadowWorld {
        objects: vec![
            object(mesh_tools::plane(9.0, 9.0, 48), Mat4::IDENTITY, [0.75, 0.72, 0.65]),
            object(mesh_tools::cube(0.9), translate(-1.0, 0.45, 0.3) * Mat4::from_rotation_y(0.5), [0.8, 0.3, 0.22]),
            object(mesh_tools::uv_sphere(0.5, 48, 24), translate(0.8, 0.5, -0.5), [0.3, 0.7, 0.35]),
            object(mesh_tools::torus_welded(0.45, 0.14, 48, 24), translate(0.6, 0.59, 1.3), [0.3, 0.45, 0.9]),
            object(mesh_tools::cylinder(0.14, 1.8, 32), translate(-0.5, 0.9, -1.5), [0.9, 0.8, 0.25]),
        ],
        eye_from_world: Mat4::look_at_rh(Vec3::new(0.0, 3.0, 5.8), Vec3::new(0.0, 0.3, 0.0), Vec3::Y),
        clip_from_eye: Mat4::perspective_rh_gl(42f32.to_radians(), aspect, 0.5, 30.0),
        light: ShadowLight::Spot { position, target, cutoff: 90.0 },
        light_view: LightView::spot(position, target, Vec3::Y, 80.0, 2.0, 12.0),
        clear: [0.55, 0.66, 0.82, 1.0],
    }
}

/// The field at frame `frame`: a directional light grazing a ground with a box, a post and a
/// ball; it circles by 12° a frame and its elevation swings between 18° and 38°.
pub fn field_world(aspect: f32, frame: u32) -> ShadowWorld {
    let f = frame as f32;
    let azimuth = (-120.0 + 12.0 * f).to_radians();
    let elevation = (28.0 + 10.0 * (0.4 * f).sin()).to_radians();
    let towards_light =
        Vec3::new(elevation.cos() * azimuth.cos(), elevation.sin(), elevation.cos() * azimuth.sin()).normalize();
    ShadowWorld {
        objects: vec![
            object(mesh_tools::plane(9.0, 9.0, 16), Mat4::IDENTITY, [0.72, 0.74, 0.62]),
            object(mesh_tools::cube(1.0), translate(0.0, 0.5, 0.0), [0.82, 0.35, 0.22]),
            object(mesh_tools::cylinder(0.22, 1.6, 32), translate(1.6, 0.8, -0.9), [0.9, 0.8, 0.3]),
            object(mesh_tools::uv_sphere(0.45, 48, 24), translate(-1.6, 0.45, 0.7), [0.3, 0.55, 0.85]),
        ],
        eye_from_world: Mat4::look_at_rh(Vec3::new(0.0, 3.2, 6.0), Vec3::new(0.0, 0.4, 0.0), Vec3::Y),
        clip_from_eye: Mat4::perspective_rh_gl(45f32.to_radians(), aspect, 0.5, 30.0),
        light: ShadowLight::Directional { towards_light },
        light_view: LightView::directional(-towards_light, Vec3::ZERO, 6.0, 10.0),
        clear: [0.6, 0.7, 0.85, 1.0],
    }
}

/// The point light of the ring, its faces' near and far distances.
const RING_LIGHT: Vec3 = Vec3::new(0.0, 1.2, 0.0);
const RING_NEAR: f32 = 0.1;
const RING_FAR: f32 = 12.0;

/// The ring: a point light at (0, 1.2, 0) among five objects on a ground, and a small unlit
/// marker at the light.
pub fn ring_world(aspect: f32) -> ShadowWorld {
    let mut objects = vec![object(mesh_tools::plane(10.0, 10.0, 20), Mat4::IDENTITY, [0.72, 0.7, 0.66])];
    let colours = [[0.85, 0.3, 0.25], [0.3, 0.7, 0.35], [0.3, 0.45, 0.9], [0.9, 0.8, 0.3], [0.7, 0.4, 0.8]];
    for (k, colour) in colours.into_iter().enumerate() {
        let a = (k as f32 / 5.0) * std::f32::consts::TAU + 0.3;
        let (x, z) = (1.5 * a.cos(), 1.5 * a.sin());
        let (mesh, y) = match k % 3 {
            0 => (mesh_tools::cube(0.6), 0.3),
            1 => (mesh_tools::cylinder(0.2, 1.4, 32), 0.7),
            _ => (mesh_tools::uv_sphere(0.35, 32, 16), 0.6),
        };
        objects.push(object(mesh, translate(x, y, z) * Mat4::from_rotation_y(-a), colour));
    }
    objects.push(ShadowObject {
        mesh: mesh_tools::uv_sphere(0.06, 16, 8),
        world_from_object: Mat4::from_translation(RING_LIGHT),
        diffuse: [1.0, 0.95, 0.7, 1.0],
        casts: false,
    });
    ShadowWorld {
        objects,
        eye_from_world: Mat4::look_at_rh(Vec3::new(0.0, 4.6, 5.4), Vec3::new(0.0, 0.2, 0.0), Vec3::Y),
        clip_from_eye: Mat4::perspective_rh_gl(48f32.to_radians(), aspect, 0.5, 30.0),
        light: ShadowLight::Point { position: RING_LIGHT },
        light_view: LightView::cube_face(RING_LIGHT, 0, RING_NEAR, RING_FAR),
        clear: [0.08, 0.09, 0.12, 1.0],
    }
}

/// How the eye pass applies the map.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Form {
    /// MODULATE by the NEAREST matte.
    Williams,
    /// INTERPOLATE(lit, ambient, NEAREST matte).
    Gated,
    /// Gated with the LINEAR (2×2 PCF) matte.
    Linear,
    /// Ambient, stencil marking, lit where marked.
    Stencil,
    /// The matte alone (white lit, black shadow).
    Mask,
}

/// What a fragment program does with its map.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ProgramKind {
    Pcf4,
    Pcss,
}

/// GL lighting of `object` by the world's light (light ambient 0, model ambient 0.35).
fn lighting(world: &ShadowWorld, object: &ShadowObject, lit: bool) -> LightingState {
    let eye = world.eye_from_world;
    let rotation = Mat3::from_mat4(eye);
    let mut light =
        Light { enabled: lit, diffuse: [1.0, 0.97, 0.9, 1.0], specular: [0.5, 0.5, 0.5, 1.0], ..Default::default() };
    match world.light {
        ShadowLight::Spot { position, target, cutoff } => {
            light.position = (eye * position.extend(1.0)).to_array();
            light.spot_direction = (rotation * (target - position).normalize()).to_array();
            // A wide cone with a smooth cos⁸ falloff: a hard GL cutoff is a per-vertex step.
            light.spot_cutoff = cutoff;
            light.spot_exponent = 8.0;
        }
        ShadowLight::Directional { towards_light } => {
            light.position = (rotation * towards_light).extend(0.0).to_array();
        }
        ShadowLight::Point { position } => {
            light.position = (eye * position.extend(1.0)).to_array();
            light.linear_attenuation = 0.12;
        }
    }
    let d = object.diffuse;
    let material =
        Material { ambient: d, diffuse: d, specular: [0.25, 0.25, 0.25, 1.0], shininess: 24.0, ..Default::default() };
    LightingState {
        enabled: true,
        lights: vec![light],
        model_ambient: [0.35, 0.35, 0.35, 1.0],
        normalize: true,
        front: material,
        back: material,
        ..Default::default()
    }
}

/// The object's mesh with unit 0's texture coordinates the normal-offset positions.
fn lookup_mesh(object: &ShadowObject, bias: &ShadowBias) -> Mesh {
    let mut mesh = object.mesh.to_mesh();
    let coords = normal_offset_texcoords(&object.mesh.positions, &object.mesh.normals, bias.normal_offset);
    mesh.attributes.texcoords = vec![Attribute::PerVertex(coords)];
    mesh
}

fn empty_scene(info: &BuiltinInfo, width: u32, height: u32, world: &ShadowWorld, stencil_bits: u32) -> Scene {
    Scene {
        name: info.name.to_string(),
        description: info.description.to_string(),
        framebuffer: FramebufferDescriptor { stencil_bits, ..FramebufferDescriptor::rgba8_d24_s8(width, height) },
        meshes: Vec::new(),
        programs: Vec::new(),
        textures: Vec::new(),
        steps: vec![
            Step::Pass("clear".to_string()),
            Step::Clear(ClearCommand {
                color: Some(world.clear),
                depth: Some(1.0),
                stencil: Some(0),
                ..Default::default()
            }),
        ],
    }
}

/// The depth draws of `world`'s casters (mesh `meshes[k]` for object `k`) seen by `light`.
fn caster_draws(
    scene: &mut Scene,
    world: &ShadowWorld,
    meshes: &[usize],
    light: &LightView,
    bias: &ShadowBias,
) -> Vec<Step> {
    world
        .objects
        .iter()
        .zip(meshes)
        .filter(|(object, _)| object.casts)
        .map(|(object, &mesh)| Step::Draw {
            mesh,
            program: push(&mut scene.programs, depth_pass_program(light, object.world_from_object)),
            state: depth_pass_state(bias),
            texturing: None,
        })
        .collect()
}

/// Every object's [`lookup_mesh`] into the scene, their indices in object order.
fn lookup_meshes(scene: &mut Scene, world: &ShadowWorld, bias: &ShadowBias) -> Vec<usize> {
    world.objects.iter().map(|o| push(&mut scene.meshes, lookup_mesh(o, bias))).collect()
}

/// A 2D map of `map_size`² rendered from the world's light view this frame: its texture index
/// and the meshes of the objects (shared by the light pass and the eye passes).
fn with_light_pass(
    scene: &mut Scene,
    world: &ShadowWorld,
    map_size: u32,
    bias: &ShadowBias,
) -> Option<(usize, Vec<usize>)> {
    let texture = push(&mut scene.textures, depth_map_texture(map_size).ok()?);
    let meshes = lookup_meshes(scene, world, bias);
    let draws = caster_draws(scene, world, &meshes, &world.light_view, bias);
    scene.steps.push(depth_pass_step("shadow map", map_size, texture, 0, draws));
    Some((texture, meshes))
}

fn unit(texture: usize, sampler: SamplerState, env: TexEnv) -> SceneTexturing {
    SceneTexturing {
        units: vec![Some(SceneTextureUnit { texture, sampler, env, shader: TextureShader::Standard })],
        ..Default::default()
    }
}

/// A fixed-function scene: the map rendered straight into a depth texture each frame, then the
/// eye pass(es) in `form`. The yard looks up through EYE_LINEAR texgen; the field (and every
/// bias with a normal offset) through its texcoords and the texture matrix.
fn fixed_scene(
    info: &BuiltinInfo,
    width: u32,
    height: u32,
    world: &ShadowWorld,
    form: Form,
    map_size: u32,
    bias: ShadowBias,
) -> Option<Scene> {
    let mut scene = empty_scene(info, width, height, world, if form == Form::Stencil { 8 } else { 0 });
    let (texture, meshes) = with_light_pass(&mut scene, world, map_size, &bias)?;
    let texcoord_lookup = bias.normal_offset != 0.0 || matches!(world.light, ShadowLight::Directional { .. });
    let lookup = |o: &ShadowObject| -> TexCoordUnit {
        if texcoord_lookup {
            shadow_lookup_from_texcoords(&world.light_view, o.world_from_object, &bias)
        } else {
            shadow_lookup_texgen(&world.light_view, world.eye_from_world, &bias)
        }
    };
    let nearest = shadow_sampler(ShadowFilter::Nearest, CompareFunction::LessEqual);
    let linear = shadow_sampler(ShadowFilter::Linear, CompareFunction::LessEqual);
    let program = |scene: &mut Scene, o: &ShadowObject, lit: bool, lighting_on: bool, textured: bool| {
        let mut lighting = lighting(world, o, lit);
        lighting.enabled = lighting_on;
        let program = FixedFunction {
            eye_from_object: world.eye_from_world * o.world_from_object,
            clip_from_eye: world.clip_from_eye,
            lighting,
            clip_planes: Vec::new(),
            texture_units: if textured { vec![lookup(o)] } else { Vec::new() },
        };
        push(&mut scene.programs, program)
    };
    scene.steps.push(Step::Pass("eye".to_string()));
    for (o, &mesh) in world.objects.iter().zip(&meshes) {
        if !o.casts {
            // The light's marker: unlit, untextured.
            let p = program(&mut scene, o, false, false, false);
            scene.meshes[mesh].attributes.colors = Attribute::Constant(o.diffuse);
            scene.steps.push(Step::Draw { mesh, program: p, state: opaque(), texturing: None });
            continue;
        }
        let ambient = ambient_of(&lighting(world, o, true));
        // Per form: the light on, lighting on, and the shadow unit's sampler and environment.
        let (light_on, lighting_on, shadow_unit) = match form {
            Form::Williams => (true, true, Some((nearest, williams_env()))),
            Form::Gated => (true, true, Some((nearest, gated_env(ambient)))),
            Form::Linear => (true, true, Some((linear, gated_env(ambient)))),
            Form::Mask => (true, false, Some((nearest, matte_env()))),
            // The ambient pass: the light disabled.
            Form::Stencil => (false, true, None),
        };
        let p = program(&mut scene, o, light_on, lighting_on, shadow_unit.is_some());
        let texturing = shadow_unit.map(|(sampler, env)| unit(texture, sampler, env));
        scene.steps.push(Step::Draw { mesh, program: p, state: opaque(), texturing });
    }
    if form == Form::Stencil {
        scene.steps.push(Step::Pass("eye stencil".to_string()));
        for (o, &mesh) in world.objects.iter().zip(&meshes).filter(|(o, _)| o.casts) {
            let p = program(&mut scene, o, false, false, true);
            scene.steps.push(Step::Draw {
                mesh,
                program: p,
                state: stencil_mark_state(),
                texturing: Some(unit(texture, stencil_mark_sampler(), matte_env())),
            });
        }
        scene.steps.push(Step::Pass("eye lit".to_string()));
        for (o, &mesh) in world.objects.iter().zip(&meshes).filter(|(o, _)| o.casts) {
            let p = program(&mut scene, o, true, true, false);
            scene.steps.push(Step::Draw { mesh, program: p, state: stencil_lit_state(), texturing: None });
        }
    }
    Some(scene)
}

/// Lit program draws of every object (mesh `meshes[k]` for object `k`) with `fragment(ambient)`
/// handed texture `map`, and unit 0 from `lookup`.
fn program_draws(
    scene: &mut Scene,
    world: &ShadowWorld,
    meshes: &[usize],
    map: usize,
    lookup: &dyn Fn(&ShadowObject) -> TexCoordUnit,
    fragment: &dyn Fn([f32; 4]) -> Arc<dyn SampledFragmentProgram + Send>,
) {
    scene.steps.push(Step::Pass("eye".to_string()));
    for (o, &mesh) in world.objects.iter().zip(meshes) {
        let mut lit = lighting(world, o, true);
        let ambient = ambient_of(&lit);
        if !o.casts {
            lit.enabled = false;
            scene.meshes[mesh].attributes.colors = Attribute::Constant(o.diffuse);
        }
        let vertex = FixedFunction {
            eye_from_object: world.eye_from_world * o.world_from_object,
            clip_from_eye: world.clip_from_eye,
            lighting: lit,
            clip_planes: Vec::new(),
            texture_units: vec![lookup(o)],
        };
        // The marker is drawn by the same program with a matte of 1 (its colour is its ambient).
        let ambient = if o.casts { ambient } else { o.diffuse };
        scene.steps.push(Step::SampledProgramDraw {
            mesh,
            vertex: Shared::new(Arc::new(vertex) as Arc<dyn VertexProgram + Send>),
            fragment: Shared::new(fragment(ambient)),
            textures: vec![map],
            state: opaque(),
        });
    }
}

/// 4×4 PCF or PCSS in a fragment program over this frame's map.
fn program_scene(
    info: &BuiltinInfo,
    width: u32,
    height: u32,
    world: &ShadowWorld,
    kind: ProgramKind,
    map_size: u32,
    bias: ShadowBias,
) -> Option<Scene> {
    let mut scene = empty_scene(info, width, height, world, 0);
    let (map, meshes) = with_light_pass(&mut scene, world, map_size, &bias)?;
    let filter = match kind {
        ProgramKind::Pcf4 => ProgramFilter::Pcf(4),
        // A 0.7-unit-wide light at the spot, seen through the 80° frustum.
        ProgramKind::Pcss => ProgramFilter::Pcss(Pcss {
            light_size: 0.7 / (2.0 * 40f32.to_radians().tan()),
            near: 2.0,
            far: 12.0,
            search_kernel: 6,
            filter_kernel: 6,
            max_texels: 48.0,
        }),
    };
    let lookup = |o: &ShadowObject| shadow_lookup_from_texcoords(&world.light_view, o.world_from_object, &bias);
    let fragment =
        |ambient: [f32; 4]| -> Arc<dyn SampledFragmentProgram + Send> { Arc::new(ShadowedShading { filter, ambient }) };
    program_draws(&mut scene, world, &meshes, map, &lookup, &fragment);
    Some(scene)
}

/// The ring's omnidirectional map (six 512² faces rendered this frame) and the gated program.
fn omni_scene(info: &BuiltinInfo, width: u32, height: u32, world: &ShadowWorld) -> Option<Scene> {
    const FACE_SIZE: u32 = 512;
    let mut scene = empty_scene(info, width, height, world, 0);
    let cube = push(&mut scene.textures, depth_cube_texture(FACE_SIZE).ok()?);
    let meshes = lookup_meshes(&mut scene, world, &ShadowBias::NONE);
    let bias = ShadowBias { slope: 2.0, units: 4.0, ..ShadowBias::NONE };
    for face in 0..6 {
        let light = LightView::cube_face(RING_LIGHT, face, RING_NEAR, RING_FAR);
        let draws = caster_draws(&mut scene, world, &meshes, &light, &bias);
        let pass = format!("shadow cube face {face}");
        scene.steps.push(depth_pass_step(&pass, FACE_SIZE, cube, face as u32, draws));
    }
    let eye = world.eye_from_world;
    let lookup = |_: &ShadowObject| omni_direction_texgen(RING_LIGHT, eye);
    let fragment = |ambient: [f32; 4]| -> Arc<dyn SampledFragmentProgram + Send> {
        Arc::new(OmniShadowShading { near: RING_NEAR, far: RING_FAR, bias: 1e-4, ambient })
    };
    program_draws(&mut scene, world, &meshes, cube, &lookup, &fragment);
    Some(scene)
}

/// A shadow-mask scene of the yard (its spot light is a point source at (3, 4.2, 2.4)): white
/// where the `map_size`² map's NEAREST test says lit, black where shadowed, grey 0.5 where no
/// surface is; `bias` as the scenes apply it (constant and normal offset in the lookup, slope
/// and units in the light pass). For accuracy against a ray-cast reference of [`yard_world`].
pub fn shadow_mask_scene(width: u32, height: u32, map_size: u32, bias: ShadowBias) -> Option<Scene> {
    let aspect = width.max(1) as f32 / height.max(1) as f32;
    mask_scene(width, height, &yard_world(aspect), map_size, bias)
}

/// The same mask for the field at frame `frame` (the bias scenes' world, [`field_world`]).
pub fn field_mask_scene(width: u32, height: u32, map_size: u32, bias: ShadowBias, frame: u32) -> Option<Scene> {
    let aspect = width.max(1) as f32 / height.max(1) as f32;
    mask_scene(width, height, &field_world(aspect, frame), map_size, bias)
}

fn mask_scene(width: u32, height: u32, world: &ShadowWorld, map_size: u32, bias: ShadowBias) -> Option<Scene> {
    const INFO: BuiltinInfo = BuiltinInfo {
        name: "sm-mask",
        description: "The shadow matte: white lit, black shadowed, grey 0.5 where there is no surface.",
        size: SIZE,
    };
    let mut world = world.clone();
    world.clear = [0.5, 0.5, 0.5, 1.0];
    let mut scene = fixed_scene(&INFO, width, height, &world, Form::Mask, map_size, bias)?;
    scene.name = format!("sm-mask-{map_size}");
    Some(scene)
}
