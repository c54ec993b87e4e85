//! Built-in shadow-volume scenes: parity, z-pass, z-fail, two-sided stencil against two passes, the camera inside a volume, several lights, saturating counts.
//!
//! Every scene is a [`ShadowRig`] (plain data: world-space meshes, point lights, a camera and a
//! [`VolumeMethod`]) drawn by [`rig_scene`] as the lecture's passes: the ambient image with depth
//! writes; then per light the stencil cleared, each caster's [`shadow_volume`] drawn with the
//! method's volume states, and the light added (blending `ONE, ONE`) where the stencil says lit,
//! at depth `EQUAL`. [`Shading::Mask`] draws the same passes black and white for one light, so
//! tests can compare the stencil's verdict with a ray-cast reference.

use glam::{Mat3, Mat4, Vec3};
use softgpu::{
    ClearCommand, CompareFunction, DepthState, FixedFunction, FramebufferDescriptor, Light, LightingState, Material,
    Rect, RenderState,
};

use crate::builtin::BuiltinInfo;
use crate::mesh_tools::{cube, plane, torus_welded, uv_sphere_welded, MeshError, TriangleMesh};
use crate::shadow_volume::{
    infinite_perspective, lit_pass_state, shadow_volume, OpenEdges, StencilCounting, StencilSides, VolumeMethod,
    VolumeTest,
};
use crate::{Scene, Step};

const SIZE: (u32, u32) = (320, 180);

/// The scenes of this family.
pub const INFOS: &[BuiltinInfo] = &[
    BuiltinInfo {
        name: "sv-parity",
        description: "The lecture's single-volume algorithm: one floating cube's shadow volume drawn z-pass with \
            INVERT where the depth test passes (both faces, one pass); the light is added where bit 0 of the stencil \
            is clear (an even number of volume faces in front of the surface). Look for a sharp hexagonal shadow on \
            the ground matching the cube's silhouette from the light, and the cube's unlit sides dark.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "sv-zpass",
        description: "Z-pass counting (Heidmann) with a finite far plane: two-sided stencil, INCR_WRAP on front and \
            DECR_WRAP on back faces where the depth test passes. A high cube shadows most of a sphere and, with \
            it, the ground, where the two shadows overlap (count 2 there: still one shade of shadow, unlike \
            parity). Right because the camera is outside every volume.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "sv-zfail",
        description: "Z-fail counting (Carmack's reverse) on the sv-zpass set: two-sided stencil, INCR_WRAP on back \
            and DECR_WRAP on front faces where the depth test fails, with the far cap kept by an infinite far plane \
            (no depth clamp). It should look exactly like sv-zpass: the same shadows, counted behind the surfaces \
            instead of in front.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "sv-two-sided",
        description: "Z-fail in one pass with two-sided stencil (EXT_stencil_two_side: back faces INCR_WRAP, front \
            faces DECR_WRAP, no culling) and depth clamp keeping the far cap with a finite far plane. A tilted torus \
            (whose silhouette extrudes to a self-overlapping volume) and a sphere: the torus's ring shadow with its \
            hole lit, the sphere's shadow on the ground and on the torus. Bit-identical to sv-two-pass.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "sv-two-pass",
        description: "The same set and z-fail counts as sv-two-sided in two passes: the volumes' back faces (front \
            culled) incrementing, then their front faces (back culled) decrementing, as hardware without two-sided \
            stencil must. Wrapping counts do not depend on the order, so the image is bit-identical to \
            sv-two-sided (a test asserts it) at twice the volume primitives.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "sv-camera-inside",
        description: "The camera under a roof, inside the roof's shadow volume, looking out at the ground. Left half: \
            z-pass, which starts counting at 0 instead of 1 and so inverts the roof's shadow (the shaded ground under \
            the roof lit, the sunny ground beyond dark). Right half: z-fail with an infinite far plane, right: dark \
            under the roof, lit beyond its shadow edge, a cube in the sun casting its own shadow.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "sv-multi-light",
        description: "Three coloured point lights (red left, green behind, blue right), each with its own z-fail \
            volumes in a cleared stencil and its contribution added by blending: where one light is blocked the \
            ground takes the other two's colours (cyan, magenta, yellow shadows), black only where all three are.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "sv-saturate",
        description: "Wrapping against saturating stencil counts on the sv-zpass set, z-fail in one two-sided pass. \
            Left half: INCR/DECR saturating at 0 and 255, wrong wherever a front face decrements a pixel before \
            the back face that increments it is drawn (the decrement clamps at 0, the increment stays): a dark \
            wedge on the lit ground running to the bottom of the image, where the sphere's side quads reach below \
            the ground, and the casters' lit faces dark (their near cap, drawn first at the surface's own depth, \
            fails LESS and decrements). Right half: INCR_WRAP/DECR_WRAP, independent of the order and right.",
        size: SIZE,
    },
];

/// Builds scene `name` of this family at `width`×`height`.
pub fn scene(name: &str, width: u32, height: u32) -> Option<Scene> {
    let info = INFOS.iter().find(|i| i.name == name)?;
    let rig = rig(name)?;
    rig_scene(&rig, info.name, info.description, width.max(1), height.max(1), Shading::Lit).ok()
}

/// A mesh of a rig, in world space.
#[derive(Clone, Debug, PartialEq)]
pub struct RigObject {
    /// Name (for errors).
    pub name: &'static str,
    /// World-space positions, normals and triangles.
    pub mesh: TriangleMesh,
    /// Diffuse and ambient reflectance.
    pub color: [f32; 4],
    /// Whether it casts a shadow volume (it must then be closed).
    pub caster: bool,
}

/// A point light of a rig.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigLight {
    /// World-space position.
    pub position: [f32; 3],
    /// Diffuse colour (specular is 0.3 of it).
    pub color: [f32; 4],
}

/// A look-at perspective camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigCamera {
    /// Eye position (world).
    pub eye: Vec3,
    /// Point looked at (world); up is +y.
    pub target: Vec3,
    /// Vertical field of view in degrees.
    pub fov_y_degrees: f32,
    /// Near plane distance.
    pub near: f32,
    /// Far plane distance, or `None` for [`infinite_perspective`].
    pub far: Option<f32>,
}

impl RigCamera {
    /// The view matrix.
    #[must_use]
    pub fn eye_from_world(&self) -> Mat4 {
        Mat4::look_at_rh(self.eye, self.target, Vec3::Y)
    }

    /// The projection for a target of `aspect` = width / height.
    #[must_use]
    pub fn clip_from_eye(&self, aspect: f32) -> Mat4 {
        let fov = self.fov_y_degrees.to_radians();
        match self.far {
            None => infinite_perspective(fov, aspect, self.near),
            Some(far) => Mat4::perspective_rh_gl(fov, aspect, self.near, far),
        }
    }

    /// Projection times view.
    #[must_use]
    pub fn clip_from_world(&self, aspect: f32) -> Mat4 {
        self.clip_from_eye(aspect) * self.eye_from_world()
    }
}

/// A shadow-volume scene as plain data.
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowRig {
    /// The meshes (the ground first).
    pub objects: Vec<RigObject>,
    /// Point lights, each with its own volumes and lit pass.
    pub lights: Vec<RigLight>,
    /// The camera.
    pub camera: RigCamera,
    /// How the volumes count (the right half when `left_method` is set).
    pub method: VolumeMethod,
    /// A second method for the left half of the image (scissored), for side-by-side comparison.
    pub left_method: Option<VolumeMethod>,
    /// Stencil bits of the target.
    pub stencil_bits: u32,
    /// GL_LIGHT_MODEL_AMBIENT grey level of the ambient pass.
    pub ambient: f32,
}

impl ShadowRig {
    /// Every triangle of the rig in world space (casters and receivers alike).
    #[must_use]
    pub fn world_triangles(&self) -> Vec<[[f32; 3]; 3]> {
        self.objects
            .iter()
            .flat_map(|o| o.mesh.indices.chunks(3).map(|t| [0, 1, 2].map(|k| o.mesh.positions[t[k] as usize])))
            .collect()
    }
}

/// How [`rig_scene`] shades.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shading {
    /// Ambient plus every light's diffuse and specular term where its stencil says lit.
    Lit,
    /// For light `light` only: surfaces black, white where lit, the background [`MASK_BACKGROUND`].
    Mask {
        /// Index into [`ShadowRig::lights`].
        light: usize,
    },
}

/// The clear colour of [`Shading::Mask`]: pure blue (a surface is black or white).
pub const MASK_BACKGROUND: [f32; 4] = [0.0, 0.0, 1.0, 1.0];
const BACKGROUND: [f32; 4] = [0.09, 0.1, 0.14, 1.0];

/// The rig of built-in `name` of this family.
#[must_use]
pub fn rig(name: &str) -> Option<ShadowRig> {
    let zfail_infinite = VolumeMethod { depth_clamp: false, ..VolumeMethod::ZFAIL };
    let outside = RigCamera {
        eye: Vec3::new(4.6, 3.9, 6.2),
        target: Vec3::new(0.2, 1.3, -0.2),
        fov_y_degrees: 42.0,
        near: 0.2,
        far: Some(40.0),
    };
    let white = [1.0, 1.0, 1.0, 1.0];
    let rig = |objects, lights, camera, method| ShadowRig {
        objects,
        lights,
        camera,
        method,
        left_method: None,
        stencil_bits: 8,
        ambient: 0.22,
    };
    let overlap = || {
        vec![
            ground(),
            caster(
                "high cube",
                transformed(&cube(0.8), translation(1.75, 3.3, 0.75) * Mat4::from_rotation_y(-0.6)),
                RED,
            ),
            caster("sphere", transformed(&uv_sphere_welded(0.75, 24, 12), translation(0.2, 1.0, 0.0)), BLUE),
        ]
    };
    let overlap_light = RigLight { position: [3.0, 5.5, 0.5], color: white };
    Some(match name {
        "sv-parity" => {
            let placed = Mat4::from_translation(Vec3::new(-0.3, 1.3, 0.3)) * Mat4::from_rotation_y(-0.5);
            let method = VolumeMethod {
                test: VolumeTest::ZPass,
                counting: StencilCounting::Parity,
                sides: StencilSides::TwoSided,
                depth_clamp: false,
            };
            rig(
                vec![ground(), caster("cube", transformed(&cube(1.4), placed), RED)],
                vec![overlap_light],
                outside,
                method,
            )
        }
        "sv-zpass" => {
            rig(overlap(), vec![overlap_light], outside, VolumeMethod { depth_clamp: false, ..VolumeMethod::ZPASS })
        }
        "sv-zfail" => rig(overlap(), vec![overlap_light], RigCamera { far: None, ..outside }, zfail_infinite),
        "sv-two-sided" | "sv-two-pass" => {
            let torus = Mat4::from_translation(Vec3::new(-0.6, 1.6, 0.2))
                * Mat4::from_rotation_y(0.7)
                * Mat4::from_rotation_x(-0.9);
            let sides = if name == "sv-two-sided" { StencilSides::TwoSided } else { StencilSides::TwoPasses };
            rig(
                vec![
                    ground(),
                    caster("torus", transformed(&torus_welded(1.0, 0.3, 32, 12), torus), GOLD),
                    caster("sphere", transformed(&uv_sphere_welded(0.5, 24, 12), translation(0.8, 2.1, -0.7)), BLUE),
                ],
                vec![RigLight { position: [-3.0, 5.5, 2.0], color: white }],
                outside,
                VolumeMethod { sides, ..VolumeMethod::ZFAIL },
            )
        }
        "sv-camera-inside" => {
            let roof = Mat4::from_translation(Vec3::new(0.0, 2.6, 0.0)) * Mat4::from_scale(Vec3::new(5.0, 0.25, 3.0));
            let mut inside = rig(
                vec![
                    ground(),
                    caster("roof", transformed(&cube(1.0), roof), GREY),
                    caster("sphere", transformed(&uv_sphere_welded(0.5, 20, 10), translation(1.0, 0.5, 1.2)), BLUE),
                    caster("cube", transformed(&cube(1.0), translation(1.6, 0.55, 4.6)), RED),
                ],
                vec![RigLight { position: [0.3, 7.0, 0.0], color: white }],
                RigCamera {
                    eye: Vec3::new(-0.5, 1.3, -0.8),
                    target: Vec3::new(1.6, 0.4, 4.0),
                    fov_y_degrees: 60.0,
                    near: 0.1,
                    far: None,
                },
                zfail_infinite,
            );
            inside.left_method = Some(VolumeMethod { depth_clamp: false, ..VolumeMethod::ZPASS });
            inside
        }
        "sv-multi-light" => rig(
            vec![
                ground(),
                caster("cube", transformed(&cube(1.0), Mat4::from_translation(Vec3::new(-0.9, 1.2, 0.4))), GREY),
                caster("sphere", transformed(&uv_sphere_welded(0.6, 24, 12), translation(1.0, 1.1, -0.5)), GREY),
            ],
            vec![
                RigLight { position: [-3.5, 5.5, 1.5], color: [0.75, 0.12, 0.12, 1.0] },
                RigLight { position: [0.3, 6.0, -3.5], color: [0.12, 0.75, 0.12, 1.0] },
                RigLight { position: [3.5, 5.5, 2.0], color: [0.12, 0.12, 0.75, 1.0] },
            ],
            RigCamera { far: None, ..outside },
            zfail_infinite,
        ),
        "sv-saturate" => {
            let mut saturate = rig(overlap(), vec![overlap_light], RigCamera { far: None, ..outside }, zfail_infinite);
            saturate.left_method = Some(VolumeMethod { counting: StencilCounting::Saturate, ..zfail_infinite });
            saturate
        }
        _ => return None,
    })
}

const RED: [f32; 4] = [0.85, 0.3, 0.25, 1.0];
const BLUE: [f32; 4] = [0.3, 0.45, 0.85, 1.0];
const GOLD: [f32; 4] = [0.9, 0.7, 0.25, 1.0];
const GREY: [f32; 4] = [0.7, 0.7, 0.7, 1.0];

fn ground() -> RigObject {
    RigObject { name: "ground", mesh: plane(16.0, 16.0, 16), color: [0.8, 0.8, 0.76, 1.0], caster: false }
}

fn caster(name: &'static str, mesh: TriangleMesh, color: [f32; 4]) -> RigObject {
    RigObject { name, mesh, color, caster: true }
}

fn translation(x: f32, y: f32, z: f32) -> Mat4 {
    Mat4::from_translation(Vec3::new(x, y, z))
}

/// `mesh` with positions transformed by `world` and normals by its inverse transpose.
fn transformed(mesh: &TriangleMesh, world: Mat4) -> TriangleMesh {
    let normal_matrix = Mat3::from_mat4(world).inverse().transpose();
    TriangleMesh {
        positions: mesh.positions.iter().map(|&p| world.transform_point3(Vec3::from(p)).to_array()).collect(),
        normals: mesh.normals.iter().map(|&n| (normal_matrix * Vec3::from(n)).normalize_or_zero().to_array()).collect(),
        texcoords: mesh.texcoords.clone(),
        tangents: None,
        indices: mesh.indices.clone(),
    }
}

/// A colour-only material: `emission` glows, `color` reflects ambient and diffuse light.
fn material(color: [f32; 4], emission: [f32; 4], specular: [f32; 4]) -> Material {
    Material { ambient: color, diffuse: color, specular, emission, shininess: 24.0 }
}

fn lighting(lights: Vec<Light>, ambient: f32, front: Material) -> LightingState {
    LightingState {
        enabled: true,
        lights,
        model_ambient: [ambient, ambient, ambient, 1.0],
        normalize: true,
        front,
        back: front,
        ..LightingState::default()
    }
}

/// The passes of `rig` as a scene at `width`×`height` (see the module documentation). Pass
/// names: `ambient`, then per light `shadow volumes: light N` and `light: light N` (with
/// ` (left)` / ` (right)` when the rig splits the image).
///
/// Errors: a caster that is not a closed manifold mesh.
pub fn rig_scene(
    rig: &ShadowRig,
    name: &str,
    description: &str,
    width: u32,
    height: u32,
    shading: Shading,
) -> Result<Scene, MeshError> {
    let eye_from_world = rig.camera.eye_from_world();
    let clip_from_eye = rig.camera.clip_from_eye(width as f32 / height as f32);
    let mut scene = Scene {
        name: name.to_string(),
        description: description.to_string(),
        framebuffer: FramebufferDescriptor {
            stencil_bits: rig.stencil_bits,
            ..FramebufferDescriptor::rgba8_d24_s8(width, height)
        },
        meshes: rig.objects.iter().map(|o| o.mesh.to_mesh()).collect(),
        programs: Vec::new(),
        textures: Vec::new(),
        steps: Vec::new(),
    };
    let mask = matches!(shading, Shading::Mask { .. });
    let black = [0.0, 0.0, 0.0, 1.0];
    let program = |scene: &mut Scene, lighting| {
        scene.programs.push(FixedFunction {
            eye_from_object: eye_from_world,
            clip_from_eye,
            lighting,
            ..Default::default()
        });
        scene.programs.len() - 1
    };

    scene.steps.push(Step::Pass("ambient".into()));
    scene.steps.push(Step::Clear(ClearCommand {
        color: Some(if mask { MASK_BACKGROUND } else { BACKGROUND }),
        depth: Some(1.0),
        stencil: Some(0),
        ..Default::default()
    }));
    let opaque = RenderState {
        depth: DepthState { test_enabled: true, compare: CompareFunction::Less, write_enabled: true },
        ..Default::default()
    };
    let halves: Vec<(VolumeMethod, Option<Rect>, &str)> = match rig.left_method {
        None => vec![(rig.method, None, "")],
        Some(left) => {
            let half = width / 2;
            vec![
                (left, Some(Rect { x: 0, y: 0, width: half, height }), " (left)"),
                (rig.method, Some(Rect { x: half as i32, y: 0, width: width - half, height }), " (right)"),
            ]
        }
    };
    // The ambient pass draws once over the whole image; the halves' lit passes (depth EQUAL)
    // find the same depths under their scissor boxes (GL's invariance rule 2).
    for (mesh, object) in rig.objects.iter().enumerate() {
        let front = if mask { material(black, black, black) } else { material(object.color, black, black) };
        let program = program(&mut scene, lighting(Vec::new(), if mask { 0.0 } else { rig.ambient }, front));
        scene.steps.push(Step::Draw { mesh, program, state: opaque, texturing: None });
    }

    let lights: Vec<usize> = match shading {
        Shading::Lit => (0..rig.lights.len()).collect(),
        Shading::Mask { light } => (light < rig.lights.len()).then_some(light).into_iter().collect(),
    };
    let volume_program = program(&mut scene, LightingState::default());
    for light in lights {
        let RigLight { position, color } = rig.lights[light];
        let mut volumes = Vec::new();
        for object in rig.objects.iter().filter(|o| o.caster) {
            let p = &object.mesh.positions;
            let volume = shadow_volume(
                p,
                &object.mesh.indices,
                [position[0], position[1], position[2], 1.0],
                OpenEdges::Error,
                object.name,
            )?;
            scene.meshes.push(volume.mesh);
            volumes.push(scene.meshes.len() - 1);
        }
        let eye_position = eye_from_world * glam::Vec4::new(position[0], position[1], position[2], 1.0);
        let lamp = Light {
            enabled: true,
            diffuse: color,
            specular: color.map(|c| 0.3 * c),
            position: eye_position.to_array(),
            ..Light::default()
        };
        for &(method, scissor, side) in &halves {
            scene.steps.push(Step::Pass(format!("shadow volumes: light {light}{side}")));
            scene.steps.push(Step::Clear(ClearCommand { stencil: Some(0), scissor, ..Default::default() }));
            for state in method.volume_states() {
                for &mesh in &volumes {
                    let state = RenderState { scissor, ..state };
                    scene.steps.push(Step::Draw { mesh, program: volume_program, state, texturing: None });
                }
            }
            scene.steps.push(Step::Pass(format!("light: light {light}{side}")));
            let state = RenderState { scissor, ..lit_pass_state(method.unshadowed()) };
            for (mesh, object) in rig.objects.iter().enumerate() {
                let lighting = if mask {
                    lighting(Vec::new(), 0.0, material(black, [1.0; 4], black))
                } else {
                    lighting(vec![lamp], 0.0, material(object.color, black, [1.0; 4]))
                };
                let program = program(&mut scene, lighting);
                scene.steps.push(Step::Draw { mesh, program, state, texturing: None });
            }
        }
    }
    if !mask && rig.left_method.is_some() {
        // A thin divider between the halves.
        let divider = Rect { x: (width / 2) as i32 - 1, y: 0, width: 2.min(width), height };
        scene.steps.push(Step::Pass("divider".into()));
        scene.steps.push(Step::Clear(ClearCommand {
            color: Some([1.0; 4]),
            scissor: Some(divider),
            ..Default::default()
        }));
    }
    Ok(scene)
}
