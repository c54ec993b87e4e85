//! A scene: meshes, vertex programs and an ordered list of passes, clears and draws.

use softgpu::{
    ClearCommand, Command, Draw, EnvPrecision, FixedFunction, FragmentStage, FrameStats, Framebuffer,
    FramebufferDescriptor, RegisterCombiners, RenderError, RenderState, Renderer, SamplerState, TargetError, TexEnv,
    Texture, TextureShader, TextureStages, TextureUnit, Topology, VertexAttributes,
};
use thiserror::Error;

/// Errors rendering a scene.
#[derive(Debug, Error)]
pub enum SceneError {
    /// The render target could not be made.
    #[error("scene '{scene}': {source}")]
    Target {
        /// The scene.
        scene: String,
        /// Why.
        source: TargetError,
    },
    /// The renderer rejected the work.
    #[error("scene '{scene}': {source}")]
    Render {
        /// The scene.
        scene: String,
        /// Why.
        source: RenderError,
    },
}

/// Vertex arrays with optional indices.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// The vertices.
    pub attributes: VertexAttributes,
    /// Indices, or `None` to draw the vertices in order.
    pub indices: Option<Vec<u32>>,
    /// How the vertices form triangles.
    pub topology: Topology,
}

/// One texture unit of a scene draw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneTextureUnit {
    /// Index into [`Scene::textures`].
    pub texture: usize,
    /// Sampling state.
    pub sampler: SamplerState,
    /// Environment.
    pub env: TexEnv,
    /// Coordinate source (dependent texturing).
    pub shader: TextureShader,
}

/// Fixed-function texturing of a scene draw.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SceneTexturing {
    /// Units 0.. (`None`: disabled).
    pub units: Vec<Option<SceneTextureUnit>>,
    /// Combiner arithmetic.
    pub precision: EnvPrecision,
    /// NV_register_combiners in place of the environments.
    pub register_combiners: Option<RegisterCombiners>,
    /// COLOR_SUM: add the secondary colour after texturing (3.9).
    pub color_sum: bool,
    /// Fog (3.10).
    pub fog: Option<softgpu::fog::FogState>,
}

/// One step of a scene.
#[allow(clippy::large_enum_variant)] // scene steps are built once and read in order
#[derive(Clone, Debug, PartialEq)]
pub enum Step {
    /// A named pass.
    Pass(String),
    /// A clear.
    Clear(ClearCommand),
    /// Draws mesh `mesh` with fixed-function program `program` and `state`.
    Draw {
        /// Index into [`Scene::meshes`].
        mesh: usize,
        /// Index into [`Scene::programs`].
        program: usize,
        /// Raster and fragment state.
        state: RenderState,
        /// Texturing; `None` draws the interpolated colour.
        texturing: Option<SceneTexturing>,
    },
}

/// A renderable scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Name (the built-in name for built-ins).
    pub name: String,
    /// What it shows and what to look for.
    pub description: String,
    /// Render target formats and size.
    pub framebuffer: FramebufferDescriptor,
    /// The meshes.
    pub meshes: Vec<Mesh>,
    /// The fixed-function vertex stages.
    pub programs: Vec<FixedFunction>,
    /// The textures.
    pub textures: Vec<Texture>,
    /// What to do, in order.
    pub steps: Vec<Step>,
}

impl Scene {
    /// The texture stages of each step (`None` for steps without texturing).
    pub fn stages(&self) -> Vec<Option<TextureStages<'_>>> {
        self.steps
            .iter()
            .map(|step| match step {
                Step::Draw { texturing: Some(t), .. } => Some(TextureStages {
                    units: t
                        .units
                        .iter()
                        .map(|u| {
                            u.and_then(|u| {
                                self.textures.get(u.texture).map(|texture| TextureUnit {
                                    texture,
                                    sampler: u.sampler,
                                    env: u.env,
                                    shader: u.shader,
                                })
                            })
                        })
                        .collect(),
                    precision: t.precision,
                    register_combiners: t.register_combiners.clone(),
                    color_sum: t.color_sum,
                    fog: t.fog,
                }),
                _ => None,
            })
            .collect()
    }

    /// The pipeline commands of the scene, borrowing its data and the stages of [`Self::stages`].
    pub fn commands<'a>(&'a self, stages: &'a [Option<TextureStages<'a>>]) -> Vec<Command<'a>> {
        self.steps
            .iter()
            .zip(stages)
            .map(|(step, stage)| match step {
                Step::Pass(name) => Command::Pass(name),
                Step::Clear(clear) => Command::Clear(*clear),
                Step::Draw { mesh, program, state, .. } => {
                    let mesh = &self.meshes[*mesh];
                    Command::Draw(Draw {
                        state: *state,
                        vertex_program: &self.programs[*program],
                        fragment: match stage {
                            Some(s) => FragmentStage::Textured(s),
                            None => FragmentStage::Color,
                        },
                        attributes: &mesh.attributes,
                        topology: mesh.topology,
                        indices: mesh.indices.as_deref(),
                    })
                }
            })
            .collect()
    }

    /// Renders the scene once into a new framebuffer.
    pub fn render(&self, renderer: &Renderer) -> Result<(Framebuffer, FrameStats), SceneError> {
        let mut target = Framebuffer::new(self.framebuffer)
            .map_err(|source| SceneError::Target { scene: self.name.clone(), source })?;
        let stats = renderer
            .render(&mut target, &self.commands(&self.stages()))
            .map_err(|source| SceneError::Render { scene: self.name.clone(), source })?;
        Ok((target, stats))
    }
}
