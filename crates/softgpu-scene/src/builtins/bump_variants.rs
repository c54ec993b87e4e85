//! Built-in scenes of the bump representations, filtering and distortion: emboss, derivative and normal-index maps, filtering, displacement.

use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3};
use softgpu::{
    ClearCommand, FixedFunction, FramebufferDescriptor, RenderState, SamplerState, TexCoordUnit, TexEnv, TexEnvMode,
    Texture, TextureShader,
};
use softgpu_techniques::bump_filter::{filter_program, normals_from_height, FilterMethod};
use softgpu_techniques::derivative_map::{tangent_attributes, BumpProgram, NormalSource, TangentVertex, Terms};
use softgpu_techniques::displacement::bump_program;
use softgpu_techniques::{emboss, normal_index};

use crate::builtin::BuiltinInfo;
use crate::mesh_tools::{plane, torus_seamed, TriangleMesh};
use crate::procedural::{bricks, bricks_height, noise_height, normal_map_from_height};
use crate::{Mesh, Scene, SceneTextureUnit, SceneTexturing, Shared, Step};

/// The scenes of this family.
pub const INFOS: &[BuiltinInfo] = &[
    BuiltinInfo {
        name: "bump-emboss",
        description: "Embossing a brick height field (multipass): L_z per vertex, plus and reverse-minus 4x the \
            difference of the height and the height shifted toward the light (ARB combine SUBTRACT), times the \
            brick colour. Left: emboss; right: per-fragment normal-map shading of the same heights, for \
            comparison. The light is upper left: brick tops and left edges bright, lower right edges dark.",
        size: (320, 180),
    },
    BuiltinInfo {
        name: "bump-derivative-hilo",
        description: "Derivative maps: (dh/ds, dh/dt) of a noise height field in a signed 16-bit HILO pair, the \
            normal built per fragment as normalize(-k du, -k dv, 1). Three tori share one map with the scale \
            factor k at 0.5x, 1x and 2x: the bump height grows left to right while the map stays the same.",
        size: (320, 180),
    },
    BuiltinInfo {
        name: "bump-normal-index",
        description: "Normal-index maps: a 16-bit index per texel into a table of 4096 precomputed hemisphere \
            normals, read by the IndexLookup texture shader and lit by DOT3 with the per-vertex tangent-space \
            light, times the brick colour. Light from the upper left; the quantization (about 2 degrees) is \
            invisible.",
        size: (320, 180),
    },
    BuiltinInfo {
        name: "bump-filter-average",
        description: "Filtering bump maps by averaging: a bumpy ground receding to the horizon, trilinear \
            mipmaps of renormalized averaged normals, specular exponent 64. In the distance the bumps average \
            to a flat mirror: the highlight becomes a sharp, too-bright streak.",
        size: (320, 180),
    },
    BuiltinInfo {
        name: "bump-filter-toksvig",
        description: "Toksvig filtering of the same receding ground: the length of the unnormalized average \
            normal lowers the exponent (s' = ft s) and widens the highlight with distance, as the ground truth does.",
        size: (320, 180),
    },
    BuiltinInfo {
        name: "bump-filter-truth",
        description: "Ground truth for bump-map filtering: each pixel shades up to 12x12 samples of the level-0 \
            normals over its footprint and averages; a broad, dim highlight in the distance.",
        size: (320, 180),
    },
    BuiltinInfo {
        name: "bump-vs-displacement",
        description: "The same noise height field as bump mapping (left: a 48x24 torus, its silhouette smooth) \
            and as true displacement P' = P + hN (right: 384x192, 64x the triangles, a bumpy silhouette and \
            self-occlusion). Interior shading matches; both use the derivative map corrected by the parametrization.",
        size: (320, 180),
    },
    BuiltinInfo {
        name: "bump-distortion",
        description: "The Distortions slide, light from the left: columns are a reference square, the square \
            scaled 2x in x, and a square with s stretched 2x (bumps twice as narrow). Top row: slopes in texture \
            units (like a normal map), so the bumps look taller when scaled and flatter when the parametrization \
            is compressed; bottom row: slopes corrected by 1/|dP/ds|, 1/|dP/dt|, the bump height stays the same.",
        size: (320, 180),
    },
];

/// Builds scene `name` of this family at `width`×`height`.
pub fn scene(name: &str, width: u32, height: u32) -> Option<Scene> {
    let info = INFOS.iter().find(|i| i.name == name)?;
    let mut b = Builder::new(info, width, height);
    match name {
        "bump-emboss" => emboss_scene(&mut b, &[(-0.82, EmbossShading::Emboss), (0.82, EmbossShading::NormalMap)])?,
        "bump-derivative-hilo" => derivative_scene(&mut b)?,
        "bump-normal-index" => normal_index_scene(&mut b)?,
        "bump-filter-average" => filter_scene(&mut b, FilterMethod::Average)?,
        "bump-filter-toksvig" => filter_scene(&mut b, FilterMethod::Toksvig)?,
        "bump-filter-truth" => filter_scene(&mut b, FilterMethod::Truth)?,
        "bump-vs-displacement" => displacement_scene(&mut b)?,
        "bump-distortion" => distortion_scene(&mut b)?,
        _ => return None,
    }
    Some(b.scene)
}

/// How [`emboss_wall`] shades the brick wall.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EmbossShading {
    /// The emboss passes.
    Emboss,
    /// Per-fragment normal-map diffuse shading of the same heights.
    NormalMap,
    /// The geometric normal only (L_z).
    Flat,
}

/// Height of the bricks' h = 1, in texture widths.
pub const EMBOSS_STRENGTH: f32 = 0.02;
/// The light of the emboss and normal-index walls (a direction, world coordinates).
pub const WALL_LIGHT: [f32; 4] = [-0.55, 0.5, 0.67, 0.0];

/// One brick wall filling the view, shaded `shading`, with (`base`) or without the brick colour
/// pass: the emboss comparison of `softgpu-techniques/tests/bump_variants.rs`.
pub fn emboss_wall(shading: EmbossShading, width: u32, height: u32, base: bool) -> Option<Scene> {
    let info = BuiltinInfo { name: "emboss-wall", description: "one emboss wall", size: (width, height) };
    let mut b = Builder::new(&info, width, height);
    b.camera(Vec3::new(0.0, 0.0, 1.75), Vec3::ZERO, 60.0);
    emboss_panels(&mut b, &[(0.0, shading)], 1.0, base)?;
    Some(b.scene)
}

struct Builder {
    scene: Scene,
    view: Mat4,
    projection: Mat4,
    eye: Vec3,
}

impl Builder {
    fn new(info: &BuiltinInfo, width: u32, height: u32) -> Self {
        let mut b = Builder {
            scene: Scene {
                name: info.name.to_string(),
                description: info.description.to_string(),
                framebuffer: FramebufferDescriptor::rgba8_d24_s8(width.max(1), height.max(1)),
                meshes: Vec::new(),
                programs: Vec::new(),
                textures: Vec::new(),
                steps: vec![
                    Step::Pass("clear".into()),
                    Step::Clear(ClearCommand::all([0.06, 0.06, 0.08, 1.0], 1.0, 0)),
                ],
            },
            view: Mat4::IDENTITY,
            projection: Mat4::IDENTITY,
            eye: Vec3::ZERO,
        };
        b.camera(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, 40.0);
        b
    }

    fn camera(&mut self, eye: Vec3, target: Vec3, fov: f32) {
        let aspect = self.scene.framebuffer.width as f32 / self.scene.framebuffer.height as f32;
        self.view = Mat4::look_at_rh(eye, target, Vec3::Y);
        self.projection = Mat4::perspective_rh_gl(fov.to_radians(), aspect, 0.05, 200.0);
        self.eye = eye;
    }

    fn texture(&mut self, t: Texture) -> usize {
        self.scene.textures.push(t);
        self.scene.textures.len() - 1
    }

    fn mesh(&mut self, m: Mesh) -> usize {
        self.scene.meshes.push(m);
        self.scene.meshes.len() - 1
    }

    /// A fixed-function transform with `units` pass-through coordinate sets (meshes are in world
    /// coordinates).
    fn fixed(&mut self, units: usize) -> usize {
        let mut program = FixedFunction::new(self.view, self.projection);
        program.texture_units = vec![TexCoordUnit::default(); units];
        self.scene.programs.push(program);
        self.scene.programs.len() - 1
    }

    fn tangent_vertex(
        &self,
        light: [f32; 4],
        world_from_object: Mat4,
        displacement: Option<(Texture, f32)>,
    ) -> TangentVertex {
        TangentVertex {
            world_from_object,
            clip_from_world: self.projection * self.view,
            light,
            eye: self.eye.to_array(),
            displacement,
        }
    }

    fn program_draw(&mut self, mesh: usize, vertex: TangentVertex, fragment: BumpProgram) {
        let mut state = RenderState::default();
        state.depth.test_enabled = true;
        self.scene.steps.push(Step::ProgramDraw {
            mesh,
            vertex: Shared::new(Arc::new(vertex)),
            fragment: Shared::new(Arc::new(fragment)),
            state,
        });
    }

    fn pass(&mut self, name: &str) {
        self.scene.steps.push(Step::Pass(name.into()));
    }
}

/// `mesh` moved by `m` (positions and normals), so that object = world coordinates.
fn transformed(mesh: &TriangleMesh, m: Mat4) -> TriangleMesh {
    let normal = Mat3::from_mat4(m).inverse().transpose();
    let mut out = mesh.clone();
    for p in &mut out.positions {
        *p = m.transform_point3(Vec3::from_array(*p)).to_array();
    }
    for n in &mut out.normals {
        *n = (normal * Vec3::from_array(*n)).normalize_or(Vec3::Z).to_array();
    }
    out.tangents = None;
    out
}

fn tangent_mesh(mesh: &TriangleMesh) -> Mesh {
    Mesh {
        attributes: tangent_attributes(&mesh.positions, &mesh.normals, &mesh.texcoords, &mesh.indices),
        indices: Some(mesh.indices.clone()),
        topology: softgpu::Topology::TriangleList,
    }
}

/// A square wall of side `side` centred at (x, 0, 0) facing +z, texcoords 0..1 (s along +x, t up).
fn wall(x: f32, side: f32) -> TriangleMesh {
    transformed(
        &plane(side, side, 8),
        Mat4::from_translation(Vec3::new(x, 0.0, 0.0)) * Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2),
    )
}

fn linear_mipmap() -> SamplerState {
    SamplerState { min_filter: softgpu::MinFilter::LinearMipmapLinear, ..Default::default() }
}

fn emboss_scene(b: &mut Builder, panels: &[(f32, EmbossShading)]) -> Option<()> {
    b.camera(Vec3::new(0.0, 0.0, 3.3), Vec3::ZERO, 40.0);
    emboss_panels(b, panels, 1.5, true)
}

fn emboss_panels(b: &mut Builder, panels: &[(f32, EmbossShading)], side: f32, base: bool) -> Option<()> {
    let heights = bricks_height(128, 4, 2, 0.08, 0.12).ok()?;
    let grey = b.texture(emboss::grey_height(&heights).ok()?);
    let colors = b.texture(bricks(128, 4, 2, 0.08, [0.78, 0.42, 0.3, 1.0], [0.7, 0.7, 0.66, 1.0]).ok()?);
    let normal_map = normal_map_from_height(&heights, EMBOSS_STRENGTH).ok()?;
    let fixed2 = b.fixed(2);
    let [first, add, subtract, modulate] = emboss::pass_states(RenderState::default());
    let unit = |texture, env| {
        Some(SceneTextureUnit { texture, sampler: linear_mipmap(), env, shader: TextureShader::Standard })
    };
    for &(x, shading) in panels {
        let geometry = wall(x, side);
        let tangent = tangent_mesh(&geometry);
        let embossed = emboss::emboss_attributes(&tangent.attributes, WALL_LIGHT, EMBOSS_STRENGTH);
        let mesh = b.mesh(Mesh { attributes: embossed, indices: tangent.indices.clone(), topology: tangent.topology });
        match shading {
            EmbossShading::Emboss | EmbossShading::Flat => {
                b.pass("emboss-lz");
                b.scene.steps.push(Step::Draw { mesh, program: fixed2, state: first, texturing: None });
                if shading == EmbossShading::Emboss {
                    for (name, toward, state) in [("emboss-plus", true, add), ("emboss-minus", false, subtract)] {
                        let [e0, e1] = emboss::difference_envs(toward);
                        b.pass(name);
                        b.scene.steps.push(Step::Draw {
                            mesh,
                            program: fixed2,
                            state,
                            texturing: Some(SceneTexturing {
                                units: vec![unit(grey, e0), unit(grey, e1)],
                                ..Default::default()
                            }),
                        });
                    }
                }
            }
            EmbossShading::NormalMap => {
                b.pass("normal-map");
                let tmesh = b.mesh(tangent.clone());
                let vertex = b.tangent_vertex(WALL_LIGHT, Mat4::IDENTITY, None);
                let fragment = BumpProgram {
                    normals: NormalSource::NormalMap { texture: normal_map.clone(), sampler: linear_mipmap() },
                    albedo: [1.0; 3],
                    ambient: [0.0; 3],
                    specular: [0.0; 3],
                    shininess: 0.0,
                    terms: Terms::Diffuse,
                };
                b.program_draw(tmesh, vertex, fragment);
            }
        }
        if base {
            b.pass("base-colour");
            let replace = TexEnv { mode: TexEnvMode::Replace, ..Default::default() };
            b.scene.steps.push(Step::Draw {
                mesh,
                program: fixed2,
                state: modulate,
                texturing: Some(SceneTexturing { units: vec![unit(colors, replace)], ..Default::default() }),
            });
        }
    }
    Some(())
}

fn derivative_scene(b: &mut Builder) -> Option<()> {
    b.camera(Vec3::new(0.0, 1.6, 3.4), Vec3::new(0.0, 0.0, 0.0), 40.0);
    let heights = noise_height(128, 4, 7, 4.0).ok()?;
    let light = [0.4, 0.8, 0.6, 0.0];
    for (i, factor) in [0.5f32, 1.0, 2.0].into_iter().enumerate() {
        let x = (i as f32 - 1.0) * 1.45;
        let geometry = transformed(
            &torus_seamed(0.48, 0.2, 64, 32, 3.0, 1.0),
            Mat4::from_translation(Vec3::new(x, 0.0, 0.0)) * Mat4::from_rotation_x(-1.1),
        );
        let mesh = b.mesh(tangent_mesh(&geometry));
        // The height of h = 1: 0.012 texture widths × the factor.
        let mut program = bump_program(&heights, 0.012 * factor, false).ok()?;
        program.albedo = [0.35, 0.55, 0.8];
        b.pass(&format!("derivative-k{factor}"));
        let vertex = b.tangent_vertex(light, Mat4::IDENTITY, None);
        b.program_draw(mesh, vertex, program);
    }
    Some(())
}

fn normal_index_scene(b: &mut Builder) -> Option<()> {
    b.camera(Vec3::new(0.0, 0.0, 1.75), Vec3::ZERO, 60.0);
    let heights = bricks_height(128, 4, 2, 0.08, 0.12).ok()?;
    let (w, h, normals) = normals_from_height(&heights, EMBOSS_STRENGTH);
    let index = b.texture(normal_index::normal_index_map(w, h, &normals).ok()?);
    let table = b.texture(normal_index::normal_table().ok()?);
    let colors = b.texture(bricks(128, 4, 2, 0.08, [0.78, 0.42, 0.3, 1.0], [0.7, 0.7, 0.66, 1.0]).ok()?);
    let geometry = tangent_mesh(&wall(0.0, 2.0));
    let attributes = normal_index::light_vector_attributes(&geometry.attributes, WALL_LIGHT);
    let mesh = b.mesh(Mesh { attributes, indices: geometry.indices, topology: geometry.topology });
    let program = b.fixed(3);
    let [(e0, s0), (e1, s1), (e2, s2)] = normal_index::units();
    let n = normal_index::nearest();
    let units = vec![
        Some(SceneTextureUnit { texture: index, sampler: n, env: e0, shader: s0 }),
        Some(SceneTextureUnit { texture: table, sampler: n, env: e1, shader: s1 }),
        Some(SceneTextureUnit { texture: colors, sampler: linear_mipmap(), env: e2, shader: s2 }),
    ];
    let mut state = RenderState::default();
    state.depth.test_enabled = true;
    b.pass("normal-index");
    b.scene.steps.push(Step::Draw {
        mesh,
        program,
        state,
        texturing: Some(SceneTexturing { units, ..Default::default() }),
    });
    Some(())
}

/// The bump-filter ground: a 40×40 plane with the noise tiled 40 times, the camera low, the light
/// behind the ground so the highlight runs toward the horizon.
fn filter_scene(b: &mut Builder, method: FilterMethod) -> Option<()> {
    b.camera(Vec3::new(0.0, 0.9, 6.0), Vec3::new(0.0, 0.0, -10.0), 50.0);
    let heights = noise_height(128, 5, 11, 8.0).ok()?;
    let (w, h, normals) = normals_from_height(&heights, 0.04);
    let mut ground = plane(40.0, 40.0, 16);
    for t in &mut ground.texcoords {
        *t = [t[0] * 40.0, t[1] * 40.0];
    }
    let mesh = b.mesh(tangent_mesh(&ground));
    let program = filter_program(method, w, h, &normals, 64.0, Terms::All).ok()?;
    b.pass(match method {
        FilterMethod::Average => "average",
        FilterMethod::Toksvig => "toksvig",
        FilterMethod::Truth => "truth",
    });
    let vertex = b.tangent_vertex([0.0, 0.35, -1.0, 0.0], Mat4::IDENTITY, None);
    b.program_draw(mesh, vertex, program);
    Some(())
}

/// Object-space height of the displacement torus's h = 1.
pub const DISPLACEMENT_HEIGHT: f32 = 0.05;

/// One torus of the displacement comparison at (x, 0, 0): bump mapped (`displaced` false, 48×24)
/// or displaced (384×192); the tessellation is returned for the cost.
pub fn displacement_torus(b_width: u32, b_height: u32, x: f32, displaced: bool) -> Option<(Scene, usize)> {
    let info = BuiltinInfo { name: "displacement-torus", description: "one torus", size: (b_width, b_height) };
    let mut b = Builder::new(&info, b_width, b_height);
    b.camera(Vec3::new(0.0, 0.0, 2.2), Vec3::ZERO, 40.0);
    let triangles = torus(&mut b, x, displaced)?;
    Some((b.scene, triangles))
}

fn torus(b: &mut Builder, x: f32, displaced: bool) -> Option<usize> {
    let heights = noise_height(128, 3, 5, 4.0).ok()?;
    let (nu, nv) = if displaced { (384, 192) } else { (48, 24) };
    let geometry = transformed(&torus_seamed(0.5, 0.22, nu, nv, 2.0, 1.0), Mat4::from_rotation_x(-0.9));
    let triangles = geometry.triangle_count();
    let mesh = b.mesh(tangent_mesh(&geometry));
    let program = bump_program(&heights, DISPLACEMENT_HEIGHT, true).ok()?;
    let displacement = displaced.then(|| (heights.clone(), DISPLACEMENT_HEIGHT));
    b.pass(if displaced { "displaced" } else { "bump" });
    let vertex = b.tangent_vertex([0.3, 0.7, 0.65, 0.0], Mat4::from_translation(Vec3::new(x, 0.0, 0.0)), displacement);
    b.program_draw(mesh, vertex, program);
    Some(triangles)
}

fn displacement_scene(b: &mut Builder) -> Option<()> {
    b.camera(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, 40.0);
    torus(b, -0.8, false)?;
    torus(b, 0.8, true)?;
    Some(())
}

fn distortion_scene(b: &mut Builder) -> Option<()> {
    b.camera(Vec3::new(0.0, 0.0, 3.2), Vec3::ZERO, 40.0);
    let heights = bricks_height(64, 2, 1, 0.1, 0.45).ok()?;
    let light = [-0.8, 0.15, 0.58, 0.0];
    let side = 0.8;
    // Columns: (centre x, object scale in x, texture stretch in s).
    let columns = [(-1.55, 1.0, 1.0), (-0.15, 2.0, 1.0), (1.3, 1.0, 2.0)];
    for (row, (y, geometric)) in [(0.5f32, false), (-0.5, true)].into_iter().enumerate() {
        for (col, &(x, scale, stretch)) in columns.iter().enumerate() {
            let mut square = plane(side, side, 4);
            for t in &mut square.texcoords {
                t[0] *= stretch;
            }
            let world_from_object = Mat4::from_translation(Vec3::new(x, y, 0.0))
                * Mat4::from_scale(Vec3::new(scale, 1.0, 1.0))
                * Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2);
            let mesh = b.mesh(tangent_mesh(&square));
            // h = 1 is 0.02 object units (0.025 texture widths of the reference square).
            let height = if geometric { 0.02 } else { 0.02 / side };
            let program = bump_program(&heights, height, geometric).ok()?;
            b.pass(&format!("distortion-r{row}c{col}"));
            let vertex = b.tangent_vertex(light, world_from_object, None);
            b.program_draw(mesh, vertex, program);
        }
    }
    Some(())
}
