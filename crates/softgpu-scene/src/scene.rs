//! A scene: meshes, vertex programs and an ordered list of passes, clears and draws.

use softgpu::{
    ClearCommand, Command, Draw, EnvPrecision, FixedFunction, FragmentStage, FrameStats, Framebuffer,
    FramebufferDescriptor, RegisterCombiners, RenderError, RenderState, Renderer, SamplerState, TargetError, TexEnv,
    Texture, TextureShader, TextureStages, TextureUnit, Topology, VertexAttributes,
};
use std::borrow::Cow;
use std::sync::Arc;

use softgpu::fragment::{FragmentOutput, FragmentStamp};
use softgpu::{FragmentProgram, VertexProgram};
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
    /// A texture could not take an offscreen image.
    #[error("scene '{scene}': {message}")]
    Texture {
        /// The scene.
        scene: String,
        /// Why.
        message: String,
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
    /// Draws mesh `mesh` with Rust programs (a [`FixedFunction`] is a vertex program too).
    ProgramDraw {
        /// Index into [`Scene::meshes`].
        mesh: usize,
        /// The vertex stage.
        vertex: Shared<dyn VertexProgram + Send>,
        /// The fragment stage.
        fragment: Shared<dyn FragmentProgram + Send>,
        /// Raster and fragment state.
        state: RenderState,
    },
    /// Draws mesh `mesh` with a Rust vertex program and a fragment program that samples scene
    /// textures: `textures` (indices into [`Scene::textures`]) as this frame has them, render-to-
    /// texture results of earlier [`Step::Offscreen`] passes included (shadow maps).
    SampledProgramDraw {
        /// Index into [`Scene::meshes`].
        mesh: usize,
        /// The vertex stage.
        vertex: Shared<dyn VertexProgram + Send>,
        /// The fragment stage; it receives the textures in the order of `textures`.
        fragment: Shared<dyn SampledFragmentProgram + Send>,
        /// Indices into [`Scene::textures`].
        textures: Vec<usize>,
        /// Raster and fragment state.
        state: RenderState,
    },
    /// Renders `steps` into a framebuffer of its own and makes the result texture `texture`'s face
    /// `face` (render to texture: dynamic environments, shadow maps). Later steps sample it.
    Offscreen(OffscreenPass),
}

/// A fragment program that samples textures it is handed per draw (GL's sampler uniforms bound to
/// texture units), so it can read what this frame rendered into a texture.
pub trait SampledFragmentProgram: Sync {
    /// Number of varyings read (the rasterizer interpolates only these).
    fn varyings_read(&self) -> usize;
    /// True if the program can discard lanes.
    fn may_discard(&self) -> bool {
        false
    }
    /// True if the program may be handed packed stamps (`FragmentProgram::packs_quads`).
    fn packs_quads(&self) -> bool {
        false
    }
    /// Shades the covered lanes of `stamp` into `out`, sampling `textures`.
    fn shade(&self, textures: &[&Texture], stamp: &FragmentStamp<'_>, out: &mut FragmentOutput);
}

/// A [`SampledFragmentProgram`] with its textures bound: a pipeline [`FragmentProgram`].
pub struct BoundProgram<'a> {
    program: &'a dyn SampledFragmentProgram,
    textures: Vec<&'a Texture>,
}

impl FragmentProgram for BoundProgram<'_> {
    fn varyings_read(&self) -> usize {
        self.program.varyings_read()
    }

    fn may_discard(&self) -> bool {
        self.program.may_discard()
    }

    fn packs_quads(&self) -> bool {
        self.program.packs_quads()
    }

    fn shade(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        self.program.shade(&self.textures, stamp, out);
    }

    /// The largest format size among the bound textures (exact when they share a format).
    fn bytes_per_texel(&self) -> u32 {
        self.textures.iter().map(|t| t.format().bytes_per_texel()).max().unwrap_or(4)
    }
}

/// A program shared by the steps that use it; equal when it is the same program.
pub struct Shared<T: ?Sized>(pub Arc<T>);

impl<T: ?Sized> Clone for Shared<T> {
    fn clone(&self) -> Self {
        Shared(Arc::clone(&self.0))
    }
}

impl<T: ?Sized> Shared<T> {
    /// Wraps a program.
    pub fn new(program: Arc<T>) -> Self {
        Shared(program)
    }
}

impl<T: ?Sized> PartialEq for Shared<T> {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

impl<T: ?Sized> std::fmt::Debug for Shared<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("<program>")
    }
}

/// Steps rendered into their own target, whose colour (or depth) buffer becomes a texture image.
#[derive(Clone, Debug, PartialEq)]
pub struct OffscreenPass {
    /// The target's formats and size (the size of the texture's base level).
    pub framebuffer: FramebufferDescriptor,
    /// What to draw (no nested offscreen passes).
    pub steps: Vec<Step>,
    /// Index into [`Scene::textures`] of the texture that receives the image.
    pub texture: usize,
    /// Cube face 0..6 (+X, −X, +Y, −Y, +Z, −Z), or 0 for a 2D texture.
    pub face: u32,
    /// Take the depth buffer instead of the colour buffer.
    pub depth: bool,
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
        stages_for(&self.steps, &|i| self.textures.get(i))
    }

    /// The fragment programs of each [`Step::SampledProgramDraw`] bound to the scene's textures
    /// (`None` for other steps); an error names a texture index out of range.
    pub fn bound_programs(&self) -> Result<Vec<Option<BoundProgram<'_>>>, SceneError> {
        bound_for(&self.name, &self.steps, &|i| self.textures.get(i))
    }

    /// The pipeline commands of the scene, borrowing its data, the stages of [`Self::stages`] and
    /// the programs of [`Self::bound_programs`]. Offscreen passes are not among them
    /// ([`Self::render`] runs those).
    pub fn commands<'a>(
        &'a self,
        stages: &'a [Option<TextureStages<'a>>],
        bound: &'a [Option<BoundProgram<'a>>],
    ) -> Vec<Command<'a>> {
        self.commands_for(&self.steps, stages, bound)
    }

    fn commands_for<'a>(
        &'a self,
        steps: &'a [Step],
        stages: &'a [Option<TextureStages<'a>>],
        bound: &'a [Option<BoundProgram<'a>>],
    ) -> Vec<Command<'a>> {
        steps
            .iter()
            .zip(stages)
            .zip(bound)
            .filter_map(|((step, stage), bound)| match step {
                Step::Offscreen(_) => None,
                Step::SampledProgramDraw { mesh, vertex, state, .. } => {
                    let mesh = &self.meshes[*mesh];
                    Some(Command::Draw(Draw {
                        state: *state,
                        vertex_program: &*vertex.0,
                        fragment: FragmentStage::Program(bound.as_ref()?),
                        attributes: &mesh.attributes,
                        topology: mesh.topology,
                        indices: mesh.indices.as_deref(),
                    }))
                }
                Step::ProgramDraw { mesh, vertex, fragment, state } => {
                    let mesh = &self.meshes[*mesh];
                    Some(Command::Draw(Draw {
                        state: *state,
                        vertex_program: &*vertex.0,
                        fragment: FragmentStage::Program(&*fragment.0),
                        attributes: &mesh.attributes,
                        topology: mesh.topology,
                        indices: mesh.indices.as_deref(),
                    }))
                }
                Step::Pass(name) => Some(Command::Pass(name)),
                Step::Clear(clear) => Some(Command::Clear(*clear)),
                Step::Draw { mesh, program, state, .. } => {
                    let mesh = &self.meshes[*mesh];
                    Some(Command::Draw(Draw {
                        state: *state,
                        vertex_program: &self.programs[*program],
                        fragment: match stage {
                            Some(s) => FragmentStage::Textured(s),
                            None => FragmentStage::Color,
                        },
                        attributes: &mesh.attributes,
                        topology: mesh.topology,
                        indices: mesh.indices.as_deref(),
                    }))
                }
            })
            .collect()
    }

    /// Renders the scene once into a new framebuffer. Offscreen passes render into their own
    /// targets in step order; the textures they fill are this frame's copies (only those are
    /// copied), so the scene itself
    /// is never changed.
    pub fn render(&self, renderer: &Renderer) -> Result<(Framebuffer, FrameStats), SceneError> {
        let target_error = |source| SceneError::Target { scene: self.name.clone(), source };
        let mut target = Framebuffer::new(self.framebuffer).map_err(target_error)?;
        if !self.steps.iter().any(|s| matches!(s, Step::Offscreen(_))) {
            let stats = self.render_steps(renderer, &mut target, &self.steps, &|i| self.textures.get(i))?;
            return Ok((target, stats));
        }
        let mut textures: Vec<Cow<'_, Texture>> = self.textures.iter().map(Cow::Borrowed).collect();
        let mut total: Option<FrameStats> = None;
        let mut pending: Vec<Step> = Vec::new();
        let merge = |total: &mut Option<FrameStats>, stats: FrameStats| match total {
            None => *total = Some(stats),
            Some(t) => {
                t.passes.extend(stats.passes);
                for (a, b) in t.tiles_per_worker.iter_mut().zip(&stats.tiles_per_worker) {
                    *a += b;
                }
                t.wall_ms += stats.wall_ms;
            }
        };
        for step in &self.steps {
            let Step::Offscreen(pass) = step else {
                pending.push(step.clone());
                continue;
            };
            if !pending.is_empty() {
                merge(
                    &mut total,
                    self.render_steps(renderer, &mut target, &pending, &|i| textures.get(i).map(|t| &**t))?,
                );
                pending.clear();
            }
            let mut offscreen = Framebuffer::new(pass.framebuffer).map_err(target_error)?;
            merge(
                &mut total,
                self.render_steps(renderer, &mut offscreen, &pass.steps, &|i| textures.get(i).map(|t| &**t))?,
            );
            let texture = textures.get_mut(pass.texture).ok_or_else(|| SceneError::Texture {
                scene: self.name.clone(),
                message: format!("offscreen pass names texture {} of {}", pass.texture, self.textures.len()),
            })?;
            let texture_error = |e: softgpu::texture::TextureError| SceneError::Texture {
                scene: self.name.clone(),
                message: e.to_string(),
            };
            match texture {
                // The scene's own texture: a copy that does not clone the level being replaced.
                Cow::Borrowed(original) => {
                    *texture = Cow::Owned(
                        original
                            .with_face_from_render_target(pass.face, offscreen, pass.depth)
                            .map_err(texture_error)?,
                    );
                }
                Cow::Owned(owned) => {
                    owned.set_face_from_render_target(pass.face, offscreen, pass.depth).map_err(texture_error)?
                }
            }
        }
        if !pending.is_empty() || total.is_none() {
            merge(&mut total, self.render_steps(renderer, &mut target, &pending, &|i| textures.get(i).map(|t| &**t))?);
        }
        Ok((target, total.expect("at least one render")))
    }

    fn render_steps<'t>(
        &self,
        renderer: &Renderer,
        target: &mut Framebuffer,
        steps: &'t [Step],
        textures: &dyn Fn(usize) -> Option<&'t Texture>,
    ) -> Result<FrameStats, SceneError> {
        let stages = stages_for(steps, textures);
        let bound = bound_for(&self.name, steps, textures)?;
        renderer
            .render(target, &self.commands_for(steps, &stages, &bound))
            .map_err(|source| SceneError::Render { scene: self.name.clone(), source })
    }
}

/// The bound fragment programs of each step (`None` for steps that are not
/// [`Step::SampledProgramDraw`]), with texture `i` from `textures(i)`.
fn bound_for<'a>(
    scene: &str,
    steps: &'a [Step],
    textures: &dyn Fn(usize) -> Option<&'a Texture>,
) -> Result<Vec<Option<BoundProgram<'a>>>, SceneError> {
    steps
        .iter()
        .map(|step| match step {
            Step::SampledProgramDraw { fragment, textures: indices, .. } => {
                let bound: Option<Vec<&Texture>> = indices.iter().map(|&i| textures(i)).collect();
                let textures = bound.ok_or_else(|| SceneError::Texture {
                    scene: scene.to_string(),
                    message: format!("a sampled program draw names textures {indices:?}, not all of which exist"),
                })?;
                Ok(Some(BoundProgram { program: &*fragment.0, textures }))
            }
            _ => Ok(None),
        })
        .collect()
}

/// The texture stages of each step (`None` for steps without texturing), with texture `i` from
/// `textures(i)`.
fn stages_for<'a>(steps: &[Step], textures: &dyn Fn(usize) -> Option<&'a Texture>) -> Vec<Option<TextureStages<'a>>> {
    steps
        .iter()
        .map(|step| match step {
            Step::Draw { texturing: Some(t), .. } => Some(TextureStages {
                units: t
                    .units
                    .iter()
                    .map(|u| {
                        u.and_then(|u| {
                            textures(u.texture).map(|texture| TextureUnit {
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
