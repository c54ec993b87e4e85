//! Builds one frame of a checked scene file into a [`Scene`]: the techniques' passes, or the file's
//! explicit passes, over the public pipeline API.

use std::collections::HashMap;

use glam::{Mat3, Mat4, Vec3, Vec4};
use softgpu::texenv::{AlphaOperand, CombineFunction, CombineSource, CombineState, RgbOperand};
use softgpu::{
    Attribute, ClearCommand, ColorFormat, CompareFunction, CullMode, DepthFormat, DepthState, FixedFunction,
    FramebufferDescriptor, Light, LightingState, MagFilter, Material, MinFilter, RegisterCombiners, RenderState,
    SamplerState, TexCoordUnit, TexEnv, TexEnvMode, TexGen, TextureShader, Topology, VertexAttributes, WrapMode,
};

use super::resources::{projector_of, ObjectResource, PartMaterial, Resources};
use super::schema::*;
use super::{SceneFileError, Source};
use crate::builtins::projection::{shade_first_steps, ShadeFirstDraw};
use crate::shadow_volume::{self, OpenEdges, StencilCounting, StencilSides, VolumeMethod, VolumeTest};
use crate::SampledFragmentProgram;
use crate::{Mesh, OffscreenPass, Scene, SceneTextureUnit, SceneTexturing, Shared, Step};
use softgpu::{
    BlendComponent, BlendEquation, BlendFactor, BlendState, StencilState, Texture, TextureFormat, TextureTarget,
};
use softgpu_techniques::bump_eye::BumpLight;
use softgpu_techniques::bump_filter::normals_from_height;
use softgpu_techniques::bump_tangent::{TangentSpaceBump, TangentSpaceVertex, TangentView};
use softgpu_techniques::derivative_map::{tangent_attributes, NormalSource, TangentVertex};
use softgpu_techniques::displacement::bump_program;
use softgpu_techniques::environment_map::CUBE_FACE_VIEWS;
use softgpu_techniques::normalize::{Normalization, Normalizer};
use softgpu_techniques::reflective_bump::{
    eye_vector_texgen, reflect_cube_shader, world_space_normal_map, ReflectiveBumpProgram, ReflectiveBumpVertexProgram,
};
use softgpu_techniques::shade_first::{tessellate_adaptive, tessellate_uniform, AdaptiveTarget, SurfaceShading, Torus};
use softgpu_techniques::shading_frequency::{BlinnPhongFragment, BlinnPhongVertex, ShadingFrequency};
use softgpu_techniques::shading_space::{NormalMapInput, ShadingSpace, ShadingSpacePrograms, SpaceLight};
use softgpu_techniques::{emboss, normal_index};
use std::sync::Arc;

mod projector;
mod shadow_map;

/// The view and projection of one rendering.
#[derive(Clone, Copy)]
struct View {
    eye_from_world: Mat4,
    clip_from_eye: Mat4,
    /// The target's size in pixels (adaptive tessellation measures in it).
    viewport: (u32, u32),
}

impl View {
    fn world_from_eye_rotation(&self) -> Mat4 {
        Mat4::from_mat3(Mat3::from_mat4(self.eye_from_world).transpose())
    }

    /// The eye's position in world space.
    fn eye_position(&self) -> Vec3 {
        self.eye_from_world.inverse().transform_point3(Vec3::ZERO)
    }
}

/// A world light's homogeneous vector for the techniques: a unit direction toward it (w = 0) or
/// its position (w = 1).
fn world_light_vector(position: Vec4) -> Vec4 {
    if position.w == 0.0 {
        position.truncate().normalize_or_zero().extend(0.0)
    } else {
        (position.truncate() / position.w).extend(1.0)
    }
}

/// A perspective projection in GL's clip conventions; `far = ∞` gives the infinite form, whose
/// far plane keeps points at infinity (w = 0) that shadow volumes extrude to.
fn perspective(fov_y_degrees: f32, aspect: f32, near: f32, far: f32) -> Mat4 {
    let fov = fov_y_degrees.to_radians();
    if far.is_infinite() {
        let f = 1.0 / (fov / 2.0).tan();
        Mat4::from_cols(
            Vec4::new(f / aspect, 0.0, 0.0, 0.0),
            Vec4::new(0.0, f, 0.0, 0.0),
            Vec4::new(0.0, 0.0, -1.0, -1.0),
            Vec4::new(0.0, 0.0, -2.0 * near, 0.0),
        )
    } else {
        Mat4::perspective_rh_gl(fov, aspect, near, far)
    }
}

/// How a part is shaded by the techniques.
struct Shading {
    material: Material,
    /// Lighting from the scene's lights (false: the colour is the material's emission only).
    lit: bool,
    texture: Option<(usize, SamplerState)>,
    reflectivity: Option<f32>,
    two_sided: bool,
}

/// Where a technique's program is not used (explicit passes): GL lighting with its colours.
fn lit_albedo(albedo: [f32; 3], specular: [f32; 3], shininess: f32) -> Shading {
    Shading {
        material: Material {
            ambient: rgba(albedo, 1.0),
            diffuse: rgba(albedo, 1.0),
            specular: rgba(specular, 1.0),
            emission: [0.0, 0.0, 0.0, 1.0],
            shininess: shininess.clamp(0.0, 128.0),
        },
        lit: true,
        texture: None,
        reflectivity: None,
        two_sided: false,
    }
}

fn trilinear_repeat() -> SamplerState {
    SamplerState { min_filter: MinFilter::LinearMipmapLinear, mag_filter: MagFilter::Linear, ..Default::default() }
}

fn rgba(c: [f32; 3], scale: f32) -> [f32; 4] {
    [c[0] * scale, c[1] * scale, c[2] * scale, 1.0]
}

struct Builder<'a> {
    source: &'a Source,
    file: &'a SceneFile,
    res: &'a Resources,
    frame: u32,
    scene: Scene,
    /// Mesh index of (object, part, texcoord sets per unit).
    mesh_cache: HashMap<(usize, usize, Vec<u32>), usize>,
    /// World-space lights: (homogeneous position, the GL light with world-space vectors).
    lights: Vec<(Vec4, Light)>,
    /// Offscreen passes at the start of `scene.steps` that later steps' textures come from
    /// (shade-first's texture-space shading), in the order they were made.
    texture_passes: usize,
}

/// Builds frame `frame` of `file`.
pub(crate) fn build(
    source: &Source,
    file: &SceneFile,
    res: &Resources,
    name: String,
    size: Option<(u32, u32)>,
    frame: u32,
) -> Result<Scene, SceneFileError> {
    let [fw, fh] = *file.output.size.get_ref();
    let (width, height) = size.unwrap_or((fw, fh));
    let framebuffer = FramebufferDescriptor {
        width,
        height,
        color: Some(match file.output.color {
            ColorFormatDef::Rgba8 => ColorFormat::Rgba8,
            ColorFormatDef::Rgba32f => ColorFormat::Rgba32F,
        }),
        depth: match file.output.depth {
            DepthFormatDef::D24 => Some(DepthFormat::D24),
            DepthFormatDef::D32f => Some(DepthFormat::D32F),
            DepthFormatDef::None => None,
        },
        stencil_bits: *file.output.stencil.get_ref(),
    };
    let mut b = Builder {
        source,
        file,
        res,
        frame,
        scene: Scene {
            name,
            description: file.description.clone(),
            framebuffer,
            meshes: Vec::new(),
            programs: Vec::new(),
            textures: res.textures.clone(),
            steps: Vec::new(),
        },
        mesh_cache: HashMap::new(),
        lights: file.lights.iter().map(|l| world_light(l.get_ref())).collect(),
        texture_passes: 0,
    };
    let volume_lights: Vec<usize> = file
        .lights
        .iter()
        .enumerate()
        .filter(|(_, l)| l.get_ref().shadow.as_ref().map(|s| *s.get_ref()) == Some(ShadowDef::Volume))
        .map(|(i, _)| i)
        .collect();
    let camera = &file.camera;
    let infinite = !volume_lights.is_empty() && file.passes.is_empty();
    let far = if infinite { f32::INFINITY } else { *camera.far.get_ref() };
    let view = View {
        eye_from_world: camera_view(camera, frame),
        clip_from_eye: perspective(*camera.fov_y.get_ref(), width as f32 / height as f32, *camera.near.get_ref(), far),
        viewport: (width, height),
    };
    if let Some(env) = res.environment {
        if let Some(dynamic) = env.dynamic {
            b.dynamic_environment(env.texture, dynamic)?;
        }
    }
    let clear = Step::Clear(ClearCommand {
        color: Some(file.output.background),
        depth: Some(1.0),
        stencil: Some(0),
        ..Default::default()
    });
    if !file.passes.is_empty() {
        b.scene.steps.push(Step::Pass("clear".into()));
        b.scene.steps.push(clear);
        for pass in &file.passes {
            b.explicit_pass(pass.get_ref(), &view)?;
        }
        return Ok(b.scene);
    }
    let all_lights: Vec<usize> = (0..b.lights.len()).collect();
    let technique = |i: usize| file.lights[i].get_ref().shadow.as_ref().map_or(ShadowDef::None, |s| *s.get_ref());
    let unshadowed: Vec<usize> = all_lights.iter().copied().filter(|&i| technique(i) == ShadowDef::None).collect();
    let shadowed = unshadowed.len() < all_lights.len();
    b.scene.steps.push(Step::Pass(if shadowed { "ambient" } else { "main" }.into()));
    b.scene.steps.push(clear);
    b.background(&view);
    let objects: Vec<usize> = (0..res.objects.len()).collect();
    b.technique_draws(&objects, &view, &unshadowed, true, None, false)?;
    for light in all_lights {
        let def = file.lights[light].get_ref();
        let light_name = def.name.clone().unwrap_or_else(|| format!("lights[{light}]"));
        match technique(light) {
            ShadowDef::None => {}
            ShadowDef::Volume => {
                let method = volume_method(def.shadow_volume.as_ref().map(|m| m.get_ref()));
                b.scene.steps.push(Step::Pass(format!("shadow volumes: {light_name}")));
                b.scene.steps.push(Step::Clear(ClearCommand { stencil: Some(0), ..Default::default() }));
                for state in method.volume_states() {
                    b.volume_draws(&objects, &view, light, state)?;
                }
                b.scene.steps.push(Step::Pass(format!("light: {light_name}")));
                let lit = shadow_volume::lit_pass_state(method.unshadowed());
                b.technique_draws(&objects, &view, &[light], false, Some(lit), false)?;
            }
            ShadowDef::Map => b.shadow_map_light(&objects, &view, light, &light_name)?,
        }
    }
    for projector in &file.projectors {
        b.projector(&objects, &view, projector.get_ref());
    }
    Ok(b.scene)
}

/// The stencil algorithm of `[lights.shadow_volume]` (default: z-fail, wrapping, two-sided, depth clamp).
fn volume_method(def: Option<&ShadowVolumeDef>) -> VolumeMethod {
    let default = ShadowVolumeDef::default();
    let d = def.unwrap_or(&default);
    VolumeMethod {
        test: match d.test {
            VolumeTestDef::Zfail => VolumeTest::ZFail,
            VolumeTestDef::Zpass => VolumeTest::ZPass,
        },
        counting: match d.count {
            VolumeCountDef::Wrap => StencilCounting::Wrap,
            VolumeCountDef::Saturate => StencilCounting::Saturate,
            VolumeCountDef::Parity => StencilCounting::Parity,
        },
        sides: match d.sides {
            VolumeSidesDef::TwoSided => StencilSides::TwoSided,
            VolumeSidesDef::TwoPasses => StencilSides::TwoPasses,
        },
        depth_clamp: d.depth_clamp,
    }
}

fn camera_view(camera: &Camera, frame: u32) -> Mat4 {
    let target = Vec3::from(*camera.target.get_ref());
    let up = Vec3::from(*camera.up.get_ref()).normalize();
    let angle = (camera.orbit.get_ref() * frame as f32).to_radians();
    let position = target + Mat3::from_axis_angle(up, angle) * (Vec3::from(*camera.position.get_ref()) - target);
    Mat4::look_at_rh(position, target, up)
}

fn world_light(l: &LightDef) -> (Vec4, Light) {
    let color = rgba(l.color, l.intensity);
    let position = match l.kind {
        LightKind::Directional => {
            let d = Vec3::from(*l.direction.as_ref().expect("checked").get_ref()).normalize();
            (-d).extend(0.0)
        }
        _ => Vec3::from(*l.position.as_ref().expect("checked").get_ref()).extend(1.0),
    };
    let attenuation = l.attenuation.as_ref().map_or([1.0, 0.0, 0.0], |a| *a.get_ref());
    let (spot_direction, spot_cutoff, spot_exponent) = match l.kind {
        LightKind::Spot => (
            Vec3::from(*l.direction.as_ref().expect("checked").get_ref()).normalize().to_array(),
            l.spot_cutoff.as_ref().map_or(30.0, |c| *c.get_ref()),
            l.spot_exponent.as_ref().map_or(0.0, |e| *e.get_ref()),
        ),
        _ => ([0.0, 0.0, -1.0], 180.0, 0.0),
    };
    let light = Light {
        enabled: true,
        ambient: [l.ambient[0], l.ambient[1], l.ambient[2], 1.0],
        diffuse: color,
        specular: color,
        position: position.to_array(),
        spot_direction,
        spot_exponent,
        spot_cutoff,
        constant_attenuation: attenuation[0],
        linear_attenuation: attenuation[1],
        quadratic_attenuation: attenuation[2],
    };
    (position, light)
}

impl Builder<'_> {
    fn world_from_object(&self, object: usize) -> Mat4 {
        let o = self.file.objects[object].get_ref();
        let v = |s: &Option<toml::Spanned<[f32; 3]>>| s.as_ref().map_or(Vec3::ZERO, |s| Vec3::from(*s.get_ref()));
        let rotate = v(&o.rotate) + v(&o.spin) * self.frame as f32;
        let scale = match o.scale.as_ref().map(|s| *s.get_ref()) {
            None => Vec3::ONE,
            Some(ScaleDef::Uniform(s)) => Vec3::splat(s),
            Some(ScaleDef::Axes(a)) => Vec3::from(a),
        };
        let r = Mat4::from_rotation_z(rotate.z.to_radians())
            * Mat4::from_rotation_y(rotate.y.to_radians())
            * Mat4::from_rotation_x(rotate.x.to_radians());
        Mat4::from_translation(v(&o.translate)) * r * Mat4::from_scale(scale)
    }

    /// The GL lights `indices` as specified under the view (eye-space vectors).
    fn eye_lights(&self, indices: &[usize], view: &View) -> Vec<Light> {
        indices
            .iter()
            .map(|&i| {
                let (_, mut light) = self.lights[i];
                light.position = (view.eye_from_world * Vec4::from(light.position)).to_array();
                light.spot_direction =
                    view.eye_from_world.transform_vector3(Vec3::from(light.spot_direction)).to_array();
                light
            })
            .collect()
    }

    fn shading(&self, material: &PartMaterial) -> Shading {
        let named = match material {
            PartMaterial::Named(n) => self.file.materials.get(n).map(|m| m.get_ref()),
            _ => None,
        };
        let texture_of = |t: &Option<TextureUse>| {
            t.as_ref().and_then(|t| {
                let index = *self.res.texture_index.get(t.name.get_ref())?;
                Some((index, t.sampler.unwrap_or_else(trilinear_repeat)))
            })
        };
        match (named, material) {
            (Some(MaterialDef::Unlit(u)), _) => Shading {
                material: Material {
                    ambient: [0.0, 0.0, 0.0, 1.0],
                    diffuse: [0.0, 0.0, 0.0, u.color[3]],
                    specular: [0.0, 0.0, 0.0, 1.0],
                    emission: u.color,
                    shininess: 0.0,
                },
                lit: false,
                texture: texture_of(&u.texture),
                reflectivity: None,
                two_sided: false,
            },
            (Some(MaterialDef::Lit(l)), _) => Shading {
                material: Material {
                    ambient: l.ambient,
                    diffuse: l.diffuse,
                    specular: l.specular,
                    emission: l.emission,
                    shininess: l.shininess.as_ref().map_or(0.0, |s| *s.get_ref()),
                },
                lit: true,
                texture: texture_of(&l.texture),
                reflectivity: None,
                two_sided: l.two_sided,
            },
            (Some(MaterialDef::Bump(b)), _) => Shading {
                // Where the bump program is not used (explicit passes): lit with its albedo.
                material: Material {
                    ambient: rgba(b.albedo, 1.0),
                    diffuse: rgba(b.albedo, 1.0),
                    specular: rgba(b.specular, 1.0),
                    emission: [0.0, 0.0, 0.0, 1.0],
                    shininess: *b.shininess.get_ref(),
                },
                lit: true,
                texture: None,
                reflectivity: None,
                two_sided: false,
            },
            (Some(MaterialDef::BlinnPhong(b)), _) => lit_albedo(b.albedo, b.specular, *b.shininess.get_ref()),
            (Some(MaterialDef::DerivativeMap(d)), _) => lit_albedo(d.albedo, d.specular, *d.shininess.get_ref()),
            (Some(MaterialDef::Emboss(e)), _) => lit_albedo(e.color, [0.0; 3], 0.0),
            (Some(MaterialDef::NormalIndex(n)), _) => lit_albedo(n.color, [0.0; 3], 0.0),
            (Some(MaterialDef::ShadeFirst(f)), _) => lit_albedo(f.albedo[0], [f.specular; 3], *f.shininess.get_ref()),
            (Some(MaterialDef::ReflectiveBump(_)), _) => Shading {
                material: Material {
                    ambient: [0.0, 0.0, 0.0, 1.0],
                    diffuse: [0.0, 0.0, 0.0, 1.0],
                    ..Material::default()
                },
                lit: true,
                texture: None,
                reflectivity: Some(1.0),
                two_sided: false,
            },
            (Some(MaterialDef::Reflect(r)), _) => Shading {
                material: Material {
                    ambient: r.base,
                    diffuse: r.base,
                    specular: [0.0, 0.0, 0.0, 1.0],
                    emission: [0.0, 0.0, 0.0, 1.0],
                    shininess: 0.0,
                },
                lit: true,
                texture: None,
                reflectivity: Some(*r.reflectivity.get_ref()),
                two_sided: false,
            },
            (None, PartMaterial::Model { color, texture, double_sided }) => Shading {
                material: Material { ambient: *color, diffuse: *color, ..Material::default() },
                lit: true,
                texture: *texture,
                reflectivity: None,
                two_sided: *double_sided,
            },
            (None, _) => Shading {
                material: Material { ambient: [1.0; 4], diffuse: [0.8, 0.8, 0.8, 1.0], ..Material::default() },
                lit: true,
                texture: None,
                reflectivity: None,
                two_sided: false,
            },
        }
    }

    /// The mesh of `object`'s `part` whose texture coordinate set k is the part's set `sets[k]`
    /// (0: texcoords, 1: tangents).
    fn mesh(&mut self, object: usize, part: usize, sets: &[u32]) -> usize {
        let key = (object, part, sets.to_vec());
        if let Some(&i) = self.mesh_cache.get(&key) {
            return i;
        }
        let mut mesh = self.res.objects[object].parts[part].mesh.to_mesh();
        if sets != [0] && !sets.is_empty() {
            let original = std::mem::take(&mut mesh.attributes.texcoords);
            let set = |s: u32| original.get(s as usize).cloned().unwrap_or(Attribute::Constant([0.0, 0.0, 0.0, 1.0]));
            mesh.attributes.texcoords = sets.iter().map(|&s| set(s)).collect();
        }
        self.scene.meshes.push(mesh);
        self.mesh_cache.insert(key, self.scene.meshes.len() - 1);
        self.scene.meshes.len() - 1
    }

    fn program(&mut self, program: FixedFunction) -> usize {
        self.scene.programs.push(program);
        self.scene.programs.len() - 1
    }

    fn lighting(&self, shading: &Shading, lights: Vec<Light>, ambient: bool) -> LightingState {
        let mut material = shading.material;
        if !ambient {
            material.ambient = [0.0, 0.0, 0.0, 1.0];
            material.emission = [0.0, 0.0, 0.0, 1.0];
        }
        LightingState {
            enabled: true,
            lights: if shading.lit { lights } else { Vec::new() },
            model_ambient: if ambient && shading.lit { [0.2, 0.2, 0.2, 1.0] } else { [0.0, 0.0, 0.0, 1.0] },
            two_sided: shading.two_sided,
            separate_specular: shading.texture.is_some(),
            normalize: true,
            front: material,
            back: material,
            ..LightingState::default()
        }
    }

    /// The techniques' draws of `objects`: lit by `lights`, with or without ambient and emitted
    /// light, under `state` (default: depth-tested opaque). `offscreen` leaves out reflective
    /// objects (a dynamic environment does not see them).
    fn technique_draws(
        &mut self,
        objects: &[usize],
        view: &View,
        lights: &[usize],
        ambient: bool,
        state: Option<RenderState>,
        offscreen: bool,
    ) -> Result<(), SceneFileError> {
        let steps = self.technique_steps(objects, view, lights, ambient, state, offscreen)?;
        self.scene.steps.extend(steps);
        Ok(())
    }

    fn technique_steps(
        &mut self,
        objects: &[usize],
        view: &View,
        lights: &[usize],
        ambient: bool,
        state: Option<RenderState>,
        offscreen: bool,
    ) -> Result<Vec<Step>, SceneFileError> {
        let eye_lights = self.eye_lights(lights, view);
        let mut steps = Vec::new();
        for &object in objects {
            let world = self.world_from_object(object);
            let parts = self.res.objects[object].parts.len();
            for part in 0..parts {
                let shading = self.shading(&self.res.objects[object].parts[part].material);
                if offscreen && shading.reflectivity.is_some() {
                    continue;
                }
                if !ambient && !shading.lit {
                    continue; // unlit colour was drawn whole in the first pass
                }
                if let Some(step) = self.bump_step(object, part, view, lights, ambient, state) {
                    steps.push(step);
                    continue;
                }
                if let Some(technique) = self.technique_material_steps(object, part, view, lights, ambient, state) {
                    steps.extend(technique);
                    continue;
                }
                let mut shading = shading;
                let mut units = Vec::new();
                let mut texture_units = Vec::new();
                if let (Some(r), true) = (shading.reflectivity, ambient) {
                    let env = self.res.environment.expect("checked: reflect needs an environment");
                    let reflect = Some(TexGen::ReflectionMap);
                    texture_units.push(TexCoordUnit {
                        texgen: [reflect, reflect, reflect, None],
                        matrix: view.world_from_eye_rotation(),
                    });
                    units.push(Some(SceneTextureUnit {
                        texture: env.texture,
                        sampler: self.environment_sampler(),
                        env: interpolate_by(r),
                        shader: TextureShader::Standard,
                    }));
                } else if let Some(r) = shading.reflectivity {
                    let scale = 1.0 - r;
                    shading.material.diffuse = shading.material.diffuse.map(|c| c * scale);
                } else if let Some((texture, sampler)) = shading.texture {
                    texture_units.push(TexCoordUnit::default());
                    units.push(Some(SceneTextureUnit {
                        texture,
                        sampler,
                        env: TexEnv { mode: TexEnvMode::Modulate, ..Default::default() },
                        shader: TextureShader::Standard,
                    }));
                }
                let mesh = self.mesh(object, part, &[0]);
                let color_sum = shading.texture.is_some() && shading.lit;
                let program = self.program(FixedFunction {
                    eye_from_object: view.eye_from_world * world,
                    clip_from_eye: view.clip_from_eye,
                    lighting: self.lighting(&shading, eye_lights.clone(), ambient),
                    clip_planes: Vec::new(),
                    texture_units,
                });
                let state = state.unwrap_or(RenderState {
                    depth: DepthState { test_enabled: true, compare: CompareFunction::Less, write_enabled: true },
                    ..Default::default()
                });
                let state =
                    RenderState { cull: if shading.two_sided { CullMode::None } else { CullMode::Back }, ..state };
                let texturing =
                    (!units.is_empty() || color_sum).then(|| SceneTexturing { units, color_sum, ..Default::default() });
                steps.push(Step::Draw { mesh, program, state, texturing });
            }
        }
        Ok(steps)
    }

    /// The draw of a part whose material is `bump`: the tangent-space program lit by the first
    /// of `lights` (no draw when there is none).
    fn bump_step(
        &mut self,
        object: usize,
        part: usize,
        view: &View,
        lights: &[usize],
        ambient: bool,
        state: Option<RenderState>,
    ) -> Option<Step> {
        let PartMaterial::Named(name) = &self.res.objects[object].parts[part].material else {
            return None;
        };
        let Some(MaterialDef::Bump(b)) = self.file.materials.get(name).map(|m| m.get_ref()) else {
            return None;
        };
        let &light = lights.first()?;
        let (position, gl_light) = self.lights[light];
        let eye_light = view.eye_from_world * position;
        let color = Vec3::new(gl_light.diffuse[0], gl_light.diffuse[1], gl_light.diffuse[2]);
        let bump_light = BumpLight {
            light: if eye_light.w == 0.0 { eye_light.truncate().normalize_or_zero().extend(0.0) } else { eye_light },
            local_viewer: b.local_viewer,
            albedo: Vec3::from(b.albedo) * color,
            ambient: if ambient { b.ambient } else { 0.0 },
            specular: Vec3::from(b.specular) * color,
            shininess: *b.shininess.get_ref(),
        };
        let texture = self.res.texture_index[b.normal_map.name.get_ref()];
        let method = match b.normalize {
            NormalizeDef::CubeMap => Normalization::CubeMap,
            NormalizeDef::NewtonRaphson => Normalization::NewtonRaphson,
            NormalizeDef::Exact => Normalization::Exact,
        };
        let normalize = Normalizer::new(method, 32).ok()?;
        let world = self.world_from_object(object);
        let mesh = self.mesh(object, part, &[0, 1]);
        let state = state.unwrap_or(RenderState {
            depth: DepthState { test_enabled: true, compare: CompareFunction::Less, write_enabled: true },
            ..Default::default()
        });
        let state = RenderState { cull: CullMode::Back, ..state };
        let space = match b.space.get_ref() {
            SpaceDef::Tangent => None,
            SpaceDef::Eye => Some(ShadingSpace::Eye),
            SpaceDef::World => Some(ShadingSpace::World),
        };
        if let Some(space) = space {
            let light =
                SpaceLight { light: world_light_vector(position), eye: view.eye_position(), material: bump_light };
            let input = NormalMapInput {
                normal_map: Arc::new(self.scene.textures[texture].clone()),
                sampler: b.normal_map.sampler.unwrap_or_else(trilinear_repeat),
                normalize,
            };
            let programs =
                ShadingSpacePrograms::new(space, world, view.eye_from_world, view.clip_from_eye, &light, input, 0, 1);
            return Some(Step::ProgramDraw {
                mesh,
                vertex: Shared::new(Arc::new(programs.vertex)),
                fragment: Shared::new(Arc::new(programs.fragment)),
                state,
            });
        }
        let vertex = TangentSpaceVertex {
            eye_from_object: view.eye_from_world * world,
            clip_from_eye: view.clip_from_eye,
            light: bump_light,
            texcoord_set: 0,
            tangent_set: 1,
        };
        let fragment = TangentSpaceBump {
            normal_map: Arc::new(self.scene.textures[texture].clone()),
            sampler: b.normal_map.sampler.unwrap_or_else(trilinear_repeat),
            light: bump_light,
            normalize,
            view: TangentView::Lit,
        };
        Some(Step::ProgramDraw {
            mesh,
            vertex: Shared::new(Arc::new(vertex)),
            fragment: Shared::new(Arc::new(fragment)),
            state,
        })
    }

    /// The steps of a part whose material is one of the step-4 techniques beyond `bump` (none
    /// when it is not): lit by the first of `lights`. The fixed-function multipass techniques
    /// (emboss, normal-index maps) and reflective bump mapping draw in the pass with ambient light
    /// only; the programs also in additive per-light passes.
    fn technique_material_steps(
        &mut self,
        object: usize,
        part: usize,
        view: &View,
        lights: &[usize],
        ambient: bool,
        state: Option<RenderState>,
    ) -> Option<Vec<Step>> {
        let PartMaterial::Named(name) = &self.res.objects[object].parts[part].material else {
            return None;
        };
        let file = self.file;
        let material = file.materials.get(name).map(|m| m.get_ref())?;
        let opaque = RenderState {
            cull: CullMode::Back,
            ..state.unwrap_or(RenderState {
                depth: DepthState { test_enabled: true, compare: CompareFunction::Less, write_enabled: true },
                ..Default::default()
            })
        };
        let world = self.world_from_object(object);
        let light = lights.first().map(|&l| self.lights[l]);
        let colored = |c: [f32; 3], light: &Light| {
            Vec3::from(c) * Vec3::new(light.diffuse[0], light.diffuse[1], light.diffuse[2])
        };
        let program_draw = |mesh: usize,
                            vertex: Shared<dyn softgpu::VertexProgram + Send>,
                            fragment: Shared<dyn softgpu::FragmentProgram + Send>| {
            Step::ProgramDraw { mesh, vertex, fragment, state: opaque }
        };
        match material {
            MaterialDef::BlinnPhong(b) => {
                let Some((position, gl_light)) = light else { return Some(Vec::new()) };
                let frequency = match b.frequency {
                    FrequencyDef::PerVertex => ShadingFrequency::PerVertex,
                    FrequencyDef::PerFragment => ShadingFrequency::PerFragment,
                };
                let light = SpaceLight {
                    light: world_light_vector(position),
                    eye: view.eye_position(),
                    material: BumpLight {
                        albedo: colored(b.albedo, &gl_light),
                        ambient: if ambient { b.ambient } else { 0.0 },
                        specular: colored(b.specular, &gl_light),
                        shininess: *b.shininess.get_ref(),
                        ..Default::default()
                    },
                };
                let mesh = self.mesh(object, part, &[0]);
                let vertex = BlinnPhongVertex {
                    frequency,
                    world_from_object: world,
                    clip_from_world: view.clip_from_eye * view.eye_from_world,
                    light,
                };
                let fragment = BlinnPhongFragment { frequency, light };
                Some(vec![program_draw(mesh, Shared::new(Arc::new(vertex)), Shared::new(Arc::new(fragment)))])
            }
            MaterialDef::DerivativeMap(d) => {
                let Some((position, gl_light)) = light else { return Some(Vec::new()) };
                let heights = &self.scene.textures[self.res.texture_index[d.height.name.get_ref()]];
                let mut program = bump_program(heights, *d.bump_height.get_ref(), true).ok()?;
                let albedo = colored(d.albedo, &gl_light);
                program.albedo = albedo.to_array();
                program.ambient = if ambient { (albedo * d.ambient).to_array() } else { [0.0; 3] };
                program.specular = colored(d.specular, &gl_light).to_array();
                program.shininess = *d.shininess.get_ref();
                if let (NormalSource::Derivative { sampler, .. }, Some(s)) = (&mut program.normals, d.height.sampler) {
                    *sampler = s;
                }
                let mesh = self.tangent_attribute_mesh(object, part);
                let vertex = TangentVertex {
                    world_from_object: world,
                    clip_from_world: view.clip_from_eye * view.eye_from_world,
                    light: world_light_vector(position).to_array(),
                    eye: view.eye_position().to_array(),
                    displacement: None,
                };
                Some(vec![program_draw(mesh, Shared::new(Arc::new(vertex)), Shared::new(Arc::new(program)))])
            }
            MaterialDef::ReflectiveBump(r) => {
                if !ambient {
                    return Some(Vec::new());
                }
                let env = self.res.environment.expect("checked: reflective_bump needs an environment");
                let normal_map = self.scene.textures[self.res.texture_index[r.normal_map.name.get_ref()]].clone();
                let normal_sampler = r.normal_map.sampler.unwrap_or_else(trilinear_repeat);
                match r.form.get_ref() {
                    ReflectiveBumpForm::Program => {
                        let mesh = self.mesh(object, part, &[0, 1]);
                        let vertex = ReflectiveBumpVertexProgram {
                            world_from_object: world,
                            clip_from_world: view.clip_from_eye * view.eye_from_world,
                            eye: view.eye_position(),
                        };
                        let fragment = ReflectiveBumpProgram {
                            normal_map: Arc::new(normal_map),
                            normal_sampler,
                            cube: Arc::new(self.scene.textures[env.texture].clone()),
                            cube_sampler: self.environment_sampler(),
                        };
                        Some(vec![program_draw(mesh, Shared::new(Arc::new(vertex)), Shared::new(Arc::new(fragment)))])
                    }
                    ReflectiveBumpForm::TextureShader => {
                        // A plane (checked): its frame T = +x, B = −z, N = +y moved to world space once.
                        let m = Mat3::from_mat4(world);
                        let n = (m.inverse().transpose() * Vec3::Y).normalize_or_zero();
                        let t = (m * Vec3::X).normalize_or_zero();
                        let b = n.cross(t);
                        let world_normals = world_space_normal_map(&normal_map, t, b, n).ok()?;
                        self.scene.textures.push(world_normals);
                        let normals = self.scene.textures.len() - 1;
                        let mesh = self.mesh(object, part, &[0]);
                        let program = self.program(FixedFunction {
                            eye_from_object: view.eye_from_world * world,
                            clip_from_eye: view.clip_from_eye,
                            texture_units: vec![
                                TexCoordUnit::default(),
                                eye_vector_texgen(Mat3::from_mat4(view.world_from_eye_rotation())),
                            ],
                            ..Default::default()
                        });
                        let replace = TexEnv { mode: TexEnvMode::Replace, ..Default::default() };
                        let units = vec![
                            Some(SceneTextureUnit {
                                texture: normals,
                                sampler: normal_sampler,
                                env: replace,
                                shader: TextureShader::Standard,
                            }),
                            Some(SceneTextureUnit {
                                texture: env.texture,
                                sampler: self.environment_sampler(),
                                env: replace,
                                shader: reflect_cube_shader(0),
                            }),
                        ];
                        let texturing = Some(SceneTexturing { units, ..Default::default() });
                        Some(vec![Step::Draw { mesh, program, state: opaque, texturing }])
                    }
                }
            }
            MaterialDef::Emboss(e) => {
                let Some((position, gl_light)) = light.filter(|_| ambient) else { return Some(Vec::new()) };
                let heights = &self.scene.textures[self.res.texture_index[e.height.name.get_ref()]];
                let grey = emboss::grey_height(heights).ok()?;
                let height_sampler = e.height.sampler.unwrap_or_else(trilinear_repeat);
                let (base, base_sampler) = self.base_color(&e.texture, colored(e.color, &gl_light))?;
                self.scene.textures.push(grey);
                let grey = self.scene.textures.len() - 1;
                let tangent = self.tangent_attribute_mesh(object, part);
                let light_object = (world.inverse() * world_light_vector(position)).to_array();
                let mut embossed = self.scene.meshes[tangent].clone();
                embossed.attributes =
                    emboss::emboss_attributes(&embossed.attributes, light_object, *e.strength.get_ref());
                self.scene.meshes.push(embossed);
                let mesh = self.scene.meshes.len() - 1;
                let program = self.program(FixedFunction {
                    eye_from_object: view.eye_from_world * world,
                    clip_from_eye: view.clip_from_eye,
                    texture_units: vec![TexCoordUnit::default(); 2],
                    ..Default::default()
                });
                let [first, add, subtract, modulate] = emboss::pass_states(opaque);
                let unit = |texture, sampler, env| {
                    Some(SceneTextureUnit { texture, sampler, env, shader: TextureShader::Standard })
                };
                let mut steps = vec![Step::Draw { mesh, program, state: first, texturing: None }];
                for (toward, state) in [(true, add), (false, subtract)] {
                    let [e0, e1] = emboss::difference_envs(toward);
                    let units = vec![unit(grey, height_sampler, e0), unit(grey, height_sampler, e1)];
                    steps.push(Step::Draw {
                        mesh,
                        program,
                        state,
                        texturing: Some(SceneTexturing { units, ..Default::default() }),
                    });
                }
                let replace = TexEnv { mode: TexEnvMode::Replace, ..Default::default() };
                steps.push(Step::Draw {
                    mesh,
                    program,
                    state: modulate,
                    texturing: Some(SceneTexturing {
                        units: vec![unit(base, base_sampler, replace)],
                        ..Default::default()
                    }),
                });
                Some(steps)
            }
            MaterialDef::ShadeFirst(f) => {
                let Some((position, gl_light)) = light.filter(|_| ambient) else { return Some(Vec::new()) };
                let MeshDef::Torus(t) = &file.objects[object].get_ref().mesh else {
                    return None; // checked: shade_first objects are tori
                };
                let torus = Torus { major: t.major_radius, minor: t.minor_radius };
                let eye_from_object = view.eye_from_world * world;
                let [lu, lv] = *f.levels.get_ref();
                let tessellation = match f.tessellation.get_ref() {
                    TessellationDef::Uniform => tessellate_uniform(&torus, [lu, lv]),
                    TessellationDef::Adaptive => tessellate_adaptive(
                        &torus,
                        &AdaptiveTarget {
                            clip_from_object: view.clip_from_eye * eye_from_object,
                            viewport: view.viewport,
                            max_edge_pixels: *f.max_edge_pixels.get_ref(),
                            min_levels: *f.min_levels.get_ref(),
                            max_levels: [lu, lv],
                        },
                    )
                    .ok()?, // checked: a positive edge bound and a non-empty target
                };
                let shading = SurfaceShading {
                    world_from_object: world,
                    light_position: position.truncate() / position.w,
                    light_color: Vec3::new(gl_light.diffuse[0], gl_light.diffuse[1], gl_light.diffuse[2]),
                    eye: view.eye_position(),
                    ambient: f.ambient,
                    albedo: f.albedo.map(Vec3::from),
                    pattern: f.pattern,
                    specular: f.specular,
                    shininess: *f.shininess.get_ref(),
                };
                let [tw, th] = *f.texture_size.get_ref();
                let draw = ShadeFirstDraw {
                    surface: torus,
                    shading,
                    eye_from_object,
                    clip_from_eye: view.clip_from_eye,
                    texture_size: (tw, th),
                    reference: f.image_space,
                    state: opaque,
                };
                let steps = shade_first_steps(&mut self.scene, &tessellation, &draw)?;
                if let Some(mut pass) = steps.texture_pass {
                    if let Step::Offscreen(offscreen) = &mut pass {
                        let object_name = &self.res.objects[object].name;
                        offscreen.steps[0] = Step::Pass(format!("shade-first texture: {object_name}"));
                    }
                    self.scene.steps.insert(self.texture_passes, pass);
                    self.texture_passes += 1;
                }
                Some(vec![steps.draw])
            }
            MaterialDef::NormalIndex(n) => {
                let Some((position, gl_light)) = light.filter(|_| ambient) else { return Some(Vec::new()) };
                let heights = &self.scene.textures[self.res.texture_index[n.height.name.get_ref()]];
                let (w, h, normals) = normals_from_height(heights, *n.strength.get_ref());
                let index = normal_index::normal_index_map(w, h, &normals).ok()?;
                let table = normal_index::normal_table().ok()?;
                let (base, base_sampler) = self.base_color(&n.texture, colored(n.color, &gl_light))?;
                self.scene.textures.push(index);
                self.scene.textures.push(table);
                let (index, table) = (self.scene.textures.len() - 2, self.scene.textures.len() - 1);
                let tangent = self.tangent_attribute_mesh(object, part);
                let light_object = (world.inverse() * world_light_vector(position)).to_array();
                let mut mesh = self.scene.meshes[tangent].clone();
                mesh.attributes = normal_index::light_vector_attributes(&mesh.attributes, light_object);
                self.scene.meshes.push(mesh);
                let mesh = self.scene.meshes.len() - 1;
                let program = self.program(FixedFunction {
                    eye_from_object: view.eye_from_world * world,
                    clip_from_eye: view.clip_from_eye,
                    texture_units: vec![TexCoordUnit::default(); 3],
                    ..Default::default()
                });
                let [(e0, s0), (e1, s1), (e2, s2)] = normal_index::units();
                let nearest = normal_index::nearest();
                let units = vec![
                    Some(SceneTextureUnit { texture: index, sampler: nearest, env: e0, shader: s0 }),
                    Some(SceneTextureUnit { texture: table, sampler: nearest, env: e1, shader: s1 }),
                    Some(SceneTextureUnit { texture: base, sampler: base_sampler, env: e2, shader: s2 }),
                ];
                let texturing = Some(SceneTexturing { units, ..Default::default() });
                Some(vec![Step::Draw { mesh, program, state: opaque, texturing }])
            }
            _ => None,
        }
    }

    /// The base colour of emboss and normal-index materials as a texture: the named texture
    /// (its colours times `color` folded in by a copy) or a 1×1 texture of `color`.
    fn base_color(&mut self, texture: &Option<TextureUse>, color: Vec3) -> Option<(usize, SamplerState)> {
        let tint = |c: [f32; 4]| [c[0] * color.x, c[1] * color.y, c[2] * color.z, c[3]];
        let (image, sampler) = match texture {
            Some(t) => {
                let source = &self.scene.textures[self.res.texture_index[t.name.get_ref()]];
                let level = source.level(0, 0);
                let texels: Vec<[f32; 4]> = level.texels.iter().map(|&c| tint(c)).collect();
                let mut image =
                    softgpu::Texture::from_rgba_2d(softgpu::TextureFormat::Rgba8, level.width, level.height, &texels)
                        .ok()?;
                image.generate_mipmaps(false);
                (image, t.sampler.unwrap_or_else(trilinear_repeat))
            }
            None => {
                let image =
                    softgpu::Texture::from_rgba_2d(softgpu::TextureFormat::Rgba8, 1, 1, &[tint([1.0; 4])]).ok()?;
                (
                    image,
                    SamplerState {
                        min_filter: MinFilter::Nearest,
                        mag_filter: MagFilter::Nearest,
                        ..Default::default()
                    },
                )
            }
        };
        self.scene.textures.push(image);
        Some((self.scene.textures.len() - 1, sampler))
    }

    /// The part's mesh with the arrays of `derivative_map::tangent_attributes`: (s, t) in set 0,
    /// P_s and P_t (object space) in sets 1 and 2.
    fn tangent_attribute_mesh(&mut self, object: usize, part: usize) -> usize {
        let key = (object, part, vec![u32::MAX]);
        if let Some(&i) = self.mesh_cache.get(&key) {
            return i;
        }
        let m = &self.res.objects[object].parts[part].mesh;
        let attributes = tangent_attributes(&m.positions, &m.normals, &m.texcoords, &m.indices);
        self.scene.meshes.push(Mesh { attributes, indices: Some(m.indices.clone()), topology: Topology::TriangleList });
        self.mesh_cache.insert(key, self.scene.meshes.len() - 1);
        self.scene.meshes.len() - 1
    }

    fn environment_sampler(&self) -> SamplerState {
        let dynamic = self.res.environment.is_some_and(|e| e.dynamic.is_some());
        SamplerState {
            wrap_s: WrapMode::ClampToEdge,
            wrap_t: WrapMode::ClampToEdge,
            wrap_r: WrapMode::ClampToEdge,
            min_filter: if dynamic { MinFilter::Linear } else { MinFilter::LinearMipmapLinear },
            mag_filter: MagFilter::Linear,
            seamless_cube: true,
            ..Default::default()
        }
    }

    /// The environment behind everything: a full-screen quad whose texture coordinates are the
    /// world-space view directions of its corners (exact under interpolation: they are linear
    /// in window position up to scale, and a cube lookup ignores scale).
    fn background(&mut self, view: &View) {
        let Some(env) = self.res.environment.filter(|e| e.background) else {
            return;
        };
        let quad = full_screen_quad(view, [1.0; 4], 1.0);
        self.scene.meshes.push(quad);
        let mesh = self.scene.meshes.len() - 1;
        let program =
            self.program(FixedFunction { texture_units: vec![TexCoordUnit::default(); 2], ..Default::default() });
        let sampler = self.environment_sampler();
        self.scene.steps.push(Step::Draw {
            mesh,
            program,
            state: RenderState::default(),
            texturing: Some(SceneTexturing {
                units: vec![
                    None,
                    Some(SceneTextureUnit {
                        texture: env.texture,
                        sampler,
                        env: TexEnv { mode: TexEnvMode::Replace, ..Default::default() },
                        shader: TextureShader::Standard,
                    }),
                ],
                ..Default::default()
            }),
        });
    }

    /// Six offscreen passes rendering the non-reflective objects from `dynamic.position` into the
    /// environment cube, each face with GL's cube orientation (Table 3.19).
    fn dynamic_environment(&mut self, texture: usize, dynamic: DynamicEnvironment) -> Result<(), SceneFileError> {
        let eye = Vec3::from(dynamic.position);
        let objects: Vec<usize> = (0..self.res.objects.len()).collect();
        let lights: Vec<usize> = (0..self.lights.len()).collect();
        for (face, &(forward, up)) in CUBE_FACE_VIEWS.iter().enumerate() {
            let view = View {
                eye_from_world: Mat4::look_at_rh(eye, eye + forward, up),
                clip_from_eye: perspective(
                    90.0,
                    1.0,
                    *self.file.camera.near.get_ref(),
                    *self.file.camera.far.get_ref(),
                ),
                viewport: (dynamic.size, dynamic.size),
            };
            let mut steps = vec![
                Step::Pass(format!("environment face {face}")),
                Step::Clear(ClearCommand {
                    color: Some(self.file.output.background),
                    depth: Some(1.0),
                    ..Default::default()
                }),
            ];
            steps.extend(self.technique_steps(&objects, &view, &lights, true, None, true)?);
            self.scene.steps.push(Step::Offscreen(OffscreenPass {
                framebuffer: FramebufferDescriptor {
                    width: dynamic.size,
                    height: dynamic.size,
                    color: Some(ColorFormat::Rgba8),
                    depth: Some(DepthFormat::D24),
                    stencil_bits: 0,
                },
                steps,
                texture,
                face: face as u32,
                depth: false,
            }));
        }
        Ok(())
    }

    /// The shadow volumes of the casters among `objects` for light `light`, drawn under `state`.
    fn volume_draws(
        &mut self,
        objects: &[usize],
        view: &View,
        light: usize,
        state: RenderState,
    ) -> Result<(), SceneFileError> {
        let (light_world, _) = self.lights[light];
        for &object in objects {
            let ObjectResource { caster: Some((positions, indices)), name, .. } = &self.res.objects[object] else {
                continue;
            };
            let world = self.world_from_object(object);
            let light_object = world.inverse() * light_world;
            let open = match self.file.objects[object].get_ref().open_edges {
                OpenEdgesDef::Error => OpenEdges::Error,
                OpenEdgesDef::Silhouette => OpenEdges::Silhouette,
            };
            let volume = shadow_volume::shadow_volume(positions, indices, light_object.to_array(), open, name)
                .map_err(|e| self.source.error(self.file.objects[object].span(), e.to_string()))?;
            self.scene.meshes.push(volume.mesh);
            let mesh = self.scene.meshes.len() - 1;
            let program = self.program(FixedFunction {
                eye_from_object: view.eye_from_world * world,
                clip_from_eye: view.clip_from_eye,
                ..Default::default()
            });
            self.scene.steps.push(Step::Draw { mesh, program, state, texturing: None });
        }
        Ok(())
    }

    fn explicit_pass(&mut self, pass: &PassDef, view: &View) -> Result<(), SceneFileError> {
        self.scene.steps.push(Step::Pass(pass.name.clone()));
        if let Some(clear) = pass.clear {
            self.scene.steps.push(Step::Clear(clear));
        }
        let light_index = |name: &str| self.file.lights.iter().position(|l| l.get_ref().name.as_deref() == Some(name));
        let lights: Vec<usize> = match &pass.lights {
            None => (0..self.lights.len()).collect(),
            Some(names) => names.iter().filter_map(|n| light_index(n.get_ref())).collect(),
        };
        let objects: Vec<usize> = match &pass.objects {
            None => (0..self.res.objects.len()).collect(),
            Some(names) => names.iter().filter_map(|n| self.res.object(n.get_ref())).collect(),
        };
        let mut units = Vec::new();
        let mut texture_units = Vec::new();
        let sets: Vec<u32> = pass.units.iter().map(|u| u.coords).collect();
        for unit in &pass.units {
            let name = unit.texture.get_ref();
            let texture = if name == "environment" {
                self.res.environment.expect("checked").texture
            } else {
                self.res.texture_index[name]
            };
            let matrix = match &unit.matrix {
                None => Mat4::IDENTITY,
                Some(TextureMatrixDef::Named(_)) => view.world_from_eye_rotation(),
                Some(TextureMatrixDef::Matrix(m)) => Mat4::from_cols_array(m),
            };
            let g = &unit.texgen;
            texture_units.push(TexCoordUnit { texgen: [g.s, g.t, g.r, g.q], matrix });
            units.push(Some(SceneTextureUnit { texture, sampler: unit.sampler, env: unit.env, shader: unit.shader }));
        }
        let texturing =
            (!units.is_empty() || pass.color_sum || pass.fog.is_some() || pass.register_combiners.is_some()).then(
                || SceneTexturing {
                    units,
                    precision: pass.precision,
                    register_combiners: pass
                        .register_combiners
                        .clone()
                        .map(|state| RegisterCombiners { state, precision: pass.combiner_precision.into() }),
                    color_sum: pass.color_sum,
                    fog: pass.fog,
                },
            );
        match pass.draw {
            PassGeometry::ShadowVolumes => {
                let light = light_index(pass.light.as_ref().expect("checked").get_ref()).expect("checked");
                self.volume_draws(&objects, view, light, pass.state)?;
            }
            PassGeometry::FullScreen => {
                let mut quad = full_screen_quad(view, pass.color.unwrap_or([1.0; 4]), 0.0);
                if !sets.is_empty() {
                    let original = std::mem::take(&mut quad.attributes.texcoords);
                    quad.attributes.texcoords = sets.iter().map(|&s| original[s as usize].clone()).collect();
                }
                self.scene.meshes.push(quad);
                let mesh = self.scene.meshes.len() - 1;
                let program = self.program(FixedFunction { texture_units, ..Default::default() });
                self.scene.steps.push(Step::Draw { mesh, program, state: pass.state, texturing });
            }
            PassGeometry::Objects => {
                let eye_lights = self.eye_lights(&lights, view);
                for object in objects {
                    let world = self.world_from_object(object);
                    for part in 0..self.res.objects[object].parts.len() {
                        let mut shading = self.shading(&self.res.objects[object].parts[part].material);
                        if let Some(color) = pass.color {
                            shading.lit = false;
                            shading.material = Material {
                                ambient: [0.0, 0.0, 0.0, 1.0],
                                diffuse: [0.0, 0.0, 0.0, color[3]],
                                specular: [0.0, 0.0, 0.0, 1.0],
                                emission: color,
                                shininess: 0.0,
                            };
                        }
                        shading.texture = None; // explicit passes name their textures
                        let mesh = self.mesh(object, part, if sets.is_empty() { &[0] } else { &sets });
                        let mut lighting = self.lighting(&shading, eye_lights.clone(), pass.ambient);
                        lighting.separate_specular = pass.color_sum;
                        let program = self.program(FixedFunction {
                            eye_from_object: view.eye_from_world * world,
                            clip_from_eye: view.clip_from_eye,
                            lighting,
                            clip_planes: Vec::new(),
                            texture_units: texture_units.clone(),
                        });
                        self.scene.steps.push(Step::Draw {
                            mesh,
                            program,
                            state: pass.state,
                            texturing: texturing.clone(),
                        });
                    }
                }
            }
        }
        Ok(())
    }
}

/// INTERPOLATE between the texture and the incoming colour by `r`: r·texture + (1 − r)·colour.
fn interpolate_by(r: f32) -> TexEnv {
    TexEnv {
        mode: TexEnvMode::Combine(CombineState {
            rgb: CombineFunction::Interpolate,
            alpha: CombineFunction::Replace,
            rgb_sources: [CombineSource::Texture, CombineSource::Previous, CombineSource::Constant],
            rgb_operands: [RgbOperand::SrcColor, RgbOperand::SrcColor, RgbOperand::SrcColor],
            alpha_sources: [CombineSource::Previous, CombineSource::Previous, CombineSource::Previous],
            alpha_operands: [AlphaOperand::SrcAlpha; 3],
            rgb_scale: 1.0,
            alpha_scale: 1.0,
        }),
        color: [r, r, r, r],
        lod_bias: 0.0,
    }
}

/// A quad covering the viewport at window depth `z` (NDC), colour `color`, texture coordinate
/// set 0 its (0..1)² position and set 1 the world-space view direction of each corner.
fn full_screen_quad(view: &View, color: [f32; 4], z: f32) -> Mesh {
    let corners = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
    let clip_to_eye = view.clip_from_eye.inverse();
    let world_from_eye = view.world_from_eye_rotation();
    let directions: Vec<[f32; 4]> = corners
        .iter()
        .map(|&[x, y]| {
            let eye = clip_to_eye * Vec4::new(x, y, 1.0, 1.0);
            let direction = Vec3::new(eye.x, eye.y, eye.z) / if eye.w.abs() > 1e-20 { eye.w } else { 1.0 };
            let d = world_from_eye.transform_vector3(direction);
            let d = if d.is_finite() && d.length() > 0.0 { d.normalize() } else { Vec3::NEG_Z };
            [d.x, d.y, d.z, 1.0]
        })
        .collect();
    let mut attributes =
        VertexAttributes::from_positions(corners.iter().map(|&[x, y]| [x, y, z, 1.0]).collect::<Vec<_>>());
    attributes.colors = Attribute::Constant(color);
    attributes.texcoords = vec![
        Attribute::PerVertex(corners.iter().map(|&[x, y]| [(x + 1.0) / 2.0, (y + 1.0) / 2.0, 0.0, 1.0]).collect()),
        Attribute::PerVertex(directions),
    ];
    Mesh { attributes, indices: Some(vec![0, 1, 2, 0, 2, 3]), topology: Topology::TriangleList }
}
