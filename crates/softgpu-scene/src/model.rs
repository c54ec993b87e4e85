//! Models as scenes: a glTF, OBJ or procedural mesh framed by an automatic (or given) camera and
//! lit by a default light rig (per-vertex GL lighting), for `softgpu render model.gltf`.
//!
//! Materials map onto two fixed-function texture units:
//! * unit 0: the base-colour texture (on its TEXCOORD set), MODULATE with the lit colour;
//! * unit 1: the emissive texture, ADD (emission adds light whatever the lighting), with the
//!   emissive factor baked into its texels; when the material has no emissive texture, the
//!   occlusion texture, MODULATE (it darkens, as ambient occlusion would) — each on its own
//!   TEXCOORD set, so MultiUVTest's emissive texture on TEXCOORD_1 reads the second set.
//!
//! Texture images are shown "display-referred" (see [`display_referred`]), as GL 2.1 programs
//! drew without an sRGB framebuffer.

use std::path::Path;

use glam::{Mat4, Vec3};
use softgpu::{
    Attribute, ClearCommand, CullMode, FixedFunction, FramebufferDescriptor, Light, LightingState, Material,
    RenderState, SamplerState, TexCoordUnit, TexEnv, TexEnvMode, Texture, TextureShader, Topology, VertexAttributes,
};

use crate::gltf_import::{gl_texcoord, ImportedScene, TextureRef};
use crate::mesh_tools::TriangleMesh;
use crate::{Mesh, Scene, SceneTextureUnit, SceneTexturing, Step};

/// A camera given in world space (overrides the automatic framing).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelCamera {
    /// Eye position.
    pub eye: Vec3,
    /// The point looked at.
    pub target: Vec3,
    /// Up direction.
    pub up: Vec3,
    /// Vertical field of view, radians.
    pub fovy: f32,
    /// Near plane distance (> 0).
    pub near: f32,
    /// Far plane distance (> near).
    pub far: f32,
}

/// How a model is framed and shaded. `Default` is what `softgpu render` shows.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ModelOptions {
    /// Render size (default 640×480).
    pub size: Option<(u32, u32)>,
    /// For the automatic framing: the direction from the model's centre toward the eye (default
    /// (0.55, 0.45, 1)); the distance still fits the bounding sphere in a 40° field of view.
    pub view_direction: Option<Vec3>,
    /// A camera of its own instead of the automatic framing.
    pub camera: Option<ModelCamera>,
    /// Lighting off: each part shows its base colour factor times its textures exactly (for
    /// probing colours); the default rig otherwise.
    pub unlit: bool,
}

/// A texture on one unit of a part.
struct PartTexture {
    texture: Texture,
    sampler: SamplerState,
    /// Texcoords (s, t) in softgpu's convention.
    texcoords: Vec<[f32; 2]>,
    mode: TexEnvMode,
}

/// One drawable of a model in world space.
struct Part {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    indices: Vec<u32>,
    color: [f32; 4],
    /// Units 0 (base colour) and 1 (emissive or occlusion).
    textures: [Option<PartTexture>; 2],
    double_sided: bool,
}

/// The texture of a material reference with that primitive's texcoord set, if both exist.
fn part_texture(
    scene: &ImportedScene,
    p: &crate::gltf_import::ImportedPrimitive,
    r: Option<&TextureRef>,
    mode: TexEnvMode,
    factor: Option<[f32; 3]>,
) -> Option<PartTexture> {
    let r = r?;
    let uv = match r.texcoord {
        0 => p.texcoords0.as_ref()?,
        1 => p.texcoords1.as_ref()?,
        _ => return None,
    };
    let texture = scene.texture(r)?;
    let texture = match factor {
        Some(f) => scaled_display_referred(texture, f),
        None => display_referred(texture),
    };
    Some(PartTexture { texture, sampler: r.sampler, texcoords: uv.iter().map(|&t| gl_texcoord(t)).collect(), mode })
}

fn gltf_parts(scene: &ImportedScene) -> Vec<Part> {
    scene
        .meshes
        .iter()
        .map(|p| {
            let world = p.to_world_triangles();
            let material = p.material.and_then(|m| scene.materials.get(m));
            let base = material.and_then(|m| part_texture(scene, p, m.base_color.as_ref(), TexEnvMode::Modulate, None));
            let second = material.and_then(|m| match &m.emissive {
                Some(_) => part_texture(scene, p, m.emissive.as_ref(), TexEnvMode::Add, Some(m.emissive_factor)),
                None => part_texture(scene, p, m.occlusion.as_ref(), TexEnvMode::Modulate, None),
            });
            Part {
                positions: world.positions,
                normals: world.normals,
                indices: world.indices,
                color: material.map_or([1.0; 4], |m| m.base_color_factor),
                textures: [base, second],
                double_sided: material.is_some_and(|m| m.double_sided),
            }
        })
        .collect()
}

fn parts_of(path: &Path) -> Result<Vec<Part>, String> {
    let extension = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    match extension.as_str() {
        "gltf" | "glb" => {
            let scene = crate::gltf_import::load(path).map_err(|e| e.to_string())?;
            Ok(gltf_parts(&scene))
        }
        "obj" => {
            let obj = crate::obj::load(path).map_err(|e| e.to_string())?;
            let normals = obj.normals.clone().unwrap_or_else(|| flat_normals(&obj.positions, &obj.indices));
            Ok(vec![Part {
                positions: obj.positions,
                normals,
                indices: obj.indices,
                color: [0.8, 0.8, 0.8, 1.0],
                textures: [None, None],
                double_sided: false,
            }])
        }
        other => Err(format!("{}: unknown model format '.{other}' (expected .gltf, .glb or .obj)", path.display())),
    }
}

/// The lit colour is computed without an sRGB framebuffer (as GL 2.1 programs drew), so an
/// sRGB base-colour texture is shown as authored: its texels are re-encoded to sRGB values and
/// treated as plain RGBA8. The encoding inverts the texture's exact 8-bit decode.
pub(crate) fn display_referred(texture: &softgpu::Texture) -> softgpu::Texture {
    use softgpu::{TextureFormat, TextureTarget};
    if texture.format() != TextureFormat::Srgb8Alpha8 || texture.target() != TextureTarget::D2 {
        return texture.clone();
    }
    let encode = |c: f32| if c <= 0.003_130_8 { c * 12.92 } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
    let base = texture.level(0, 0);
    let texels: Vec<[f32; 4]> = (0..base.width * base.height)
        .map(|i| base.texel(i % base.width, i / base.width, 0))
        .collect::<Vec<_>>()
        .iter()
        .map(|t| [encode(t[0]), encode(t[1]), encode(t[2]), t[3]])
        .collect();
    match softgpu::Texture::from_rgba_2d(TextureFormat::Rgba8, base.width, base.height, &texels) {
        Ok(mut t) => {
            t.generate_mipmaps(false);
            t
        }
        Err(_) => texture.clone(),
    }
}

/// Area-weighted vertex normals from the triangles.
pub(crate) fn flat_normals(positions: &[[f32; 3]], indices: &[u32]) -> Vec<[f32; 3]> {
    let mut n = vec![Vec3::ZERO; positions.len()];
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| Vec3::from_array(positions[i as usize]));
        let face = (b - a).cross(c - a);
        for &i in t {
            n[i as usize] += face;
        }
    }
    n.into_iter().map(|v| v.normalize_or(Vec3::Z).to_array()).collect()
}

/// An emissive texture with its factor applied in linear light, then shown display-referred like
/// [`display_referred`] (emission = factor × texel, 2.1-style without an sRGB framebuffer).
fn scaled_display_referred(texture: &Texture, factor: [f32; 3]) -> Texture {
    use softgpu::{TextureFormat, TextureTarget};
    if factor == [1.0; 3] || texture.target() != TextureTarget::D2 {
        return display_referred(texture);
    }
    let srgb = texture.format() == TextureFormat::Srgb8Alpha8;
    let encode = |c: f32| {
        let c = c.clamp(0.0, 1.0);
        if !srgb {
            c
        } else if c <= 0.003_130_8 {
            c * 12.92
        } else {
            1.055 * c.powf(1.0 / 2.4) - 0.055
        }
    };
    let base = texture.level(0, 0);
    let texels: Vec<[f32; 4]> = (0..base.width * base.height)
        .map(|i| {
            let t = base.texel(i % base.width, i / base.width, 0);
            [encode(t[0] * factor[0]), encode(t[1] * factor[1]), encode(t[2] * factor[2]), t[3]]
        })
        .collect();
    match Texture::from_rgba_2d(TextureFormat::Rgba8, base.width, base.height, &texels) {
        Ok(mut t) => {
            t.generate_mipmaps(false);
            t
        }
        Err(_) => display_referred(texture),
    }
}

/// The scene of a model file at `size` (default 640×480), framed and lit by default.
pub fn model_scene(path: &Path, size: Option<(u32, u32)>) -> Result<Scene, String> {
    model_scene_with(path, &ModelOptions { size, ..Default::default() })
}

/// The scene of a model file (.gltf, .glb, .obj) with `options`.
pub fn model_scene_with(path: &Path, options: &ModelOptions) -> Result<Scene, String> {
    let parts = parts_of(path)?;
    scene_of_parts(&path.display().to_string(), parts, options)
}

/// The scene of an already imported glTF scene (e.g. one whose materials a caller changed).
pub fn gltf_scene(name: &str, scene: &ImportedScene, options: &ModelOptions) -> Result<Scene, String> {
    scene_of_parts(name, gltf_parts(scene), options)
}

/// The scene of one mesh (e.g. [`crate::mesh_tools::teapot`]) in a single `color`, single-sided;
/// its texcoords are not used. Normals are computed from the faces when the mesh has none.
pub fn mesh_scene(name: &str, mesh: &TriangleMesh, color: [f32; 4], options: &ModelOptions) -> Result<Scene, String> {
    if !mesh.indices.len().is_multiple_of(3) || mesh.indices.iter().any(|&i| i as usize >= mesh.positions.len()) {
        return Err(format!("{name}: the indices are not a triangle list over the {} vertices", mesh.positions.len()));
    }
    let normals = if mesh.normals.len() == mesh.positions.len() {
        mesh.normals.clone()
    } else {
        flat_normals(&mesh.positions, &mesh.indices)
    };
    let part = Part {
        positions: mesh.positions.clone(),
        normals,
        indices: mesh.indices.clone(),
        color,
        textures: [None, None],
        double_sided: false,
    };
    scene_of_parts(name, vec![part], options)
}

/// The view and projection of `options` for bounds `lo..hi` at `aspect`.
fn camera_matrices(options: &ModelOptions, lo: Vec3, hi: Vec3, aspect: f32) -> Result<(Mat4, Mat4), String> {
    if let Some(c) = options.camera {
        let ok = c.eye.is_finite()
            && c.target.is_finite()
            && (c.target - c.eye).length() > 0.0
            && c.up.cross(c.target - c.eye).length() > 0.0
            && c.fovy > 0.0
            && c.fovy < std::f32::consts::PI
            && c.near > 0.0
            && c.far > c.near;
        if !ok {
            return Err(format!("invalid model camera {c:?}"));
        }
        return Ok((Mat4::look_at_rh(c.eye, c.target, c.up), Mat4::perspective_rh_gl(c.fovy, aspect, c.near, c.far)));
    }
    let center = (lo + hi) * 0.5;
    let radius = ((hi - lo).length() * 0.5).max(1e-6);
    let fovy = 40f32.to_radians();
    let distance = radius / (fovy * 0.5).sin() * 1.05;
    let direction = options.view_direction.unwrap_or(Vec3::new(0.55, 0.45, 1.0));
    let direction = direction.try_normalize().ok_or_else(|| format!("invalid view direction {direction}"))?;
    let up = if direction.cross(Vec3::Y).length() > 1e-3 { Vec3::Y } else { Vec3::NEG_Z };
    let eye = center + direction * distance;
    let view = Mat4::look_at_rh(eye, center, up);
    let projection =
        Mat4::perspective_rh_gl(fovy, aspect, (distance - radius).max(distance * 1e-3), distance + radius * 1.5);
    Ok((view, projection))
}

fn scene_of_parts(name: &str, parts: Vec<Part>, options: &ModelOptions) -> Result<Scene, String> {
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for p in parts.iter().flat_map(|p| &p.positions) {
        let v = Vec3::from_array(*p);
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if parts.is_empty() || !(lo.is_finite() && hi.is_finite()) {
        return Err(format!("{name}: the model has no geometry to frame"));
    }
    let (width, height) = options.size.unwrap_or((640, 480));
    let (view, projection) =
        camera_matrices(options, lo, hi, width as f32 / height.max(1) as f32).map_err(|e| format!("{name}: {e}"))?;
    // The default rig: a warm key light over the right shoulder and a cool fill from the left,
    // given in eye space.
    let lights = vec![
        Light {
            enabled: true,
            diffuse: [1.0, 0.96, 0.9, 1.0],
            specular: [0.4, 0.4, 0.4, 1.0],
            position: [0.5, 0.7, 0.6, 0.0],
            ..Default::default()
        },
        Light { enabled: true, diffuse: [0.3, 0.35, 0.45, 1.0], position: [-0.7, 0.1, 0.4, 0.0], ..Default::default() },
    ];
    let mut scene = Scene {
        name: name.to_string(),
        description: format!("{name} framed by an automatic camera, lit by the default rig"),
        framebuffer: FramebufferDescriptor::rgba8_d24_s8(width, height),
        meshes: Vec::new(),
        programs: Vec::new(),
        textures: Vec::new(),
        steps: vec![Step::Clear(ClearCommand::all([0.16, 0.17, 0.2, 1.0], 1.0, 0))],
    };
    for part in parts {
        let lighting = LightingState {
            enabled: !options.unlit,
            lights: lights.clone(),
            two_sided: part.double_sided,
            normalize: true,
            front: Material {
                diffuse: part.color,
                ambient: part.color,
                specular: [0.2, 0.2, 0.2, 1.0],
                shininess: 24.0,
                ..Default::default()
            },
            back: Material { diffuse: part.color, ambient: part.color, ..Default::default() },
            ..Default::default()
        };
        let mut attributes =
            VertexAttributes::from_positions(part.positions.iter().map(|p| [p[0], p[1], p[2], 1.0]).collect());
        attributes.normals = Attribute::PerVertex(part.normals);
        attributes.colors = Attribute::Constant(part.color);
        let n = part.positions.len();
        let used = part.textures.iter().rposition(|t| t.as_ref().is_some_and(|t| t.texcoords.len() == n));
        let mut units = Vec::new();
        for texture in part.textures.into_iter().take(used.map_or(0, |u| u + 1)) {
            match texture.filter(|t| t.texcoords.len() == n) {
                Some(t) => {
                    attributes
                        .texcoords
                        .push(Attribute::PerVertex(t.texcoords.iter().map(|c| [c[0], c[1], 0.0, 1.0]).collect()));
                    scene.textures.push(t.texture);
                    units.push(Some(SceneTextureUnit {
                        texture: scene.textures.len() - 1,
                        sampler: t.sampler,
                        env: TexEnv { mode: t.mode, ..Default::default() },
                        shader: TextureShader::Standard,
                    }));
                }
                None => {
                    attributes.texcoords.push(Attribute::Constant([0.0, 0.0, 0.0, 1.0]));
                    units.push(None);
                }
            }
        }
        scene.programs.push(FixedFunction {
            eye_from_object: view,
            clip_from_eye: projection,
            lighting,
            clip_planes: Vec::new(),
            texture_units: vec![TexCoordUnit::default(); units.len()],
        });
        let texturing = (!units.is_empty()).then(|| SceneTexturing { units, ..Default::default() });
        scene.meshes.push(Mesh { attributes, indices: Some(part.indices), topology: Topology::TriangleList });
        let mut state =
            RenderState { cull: if part.double_sided { CullMode::None } else { CullMode::Back }, ..Default::default() };
        state.depth.test_enabled = true;
        scene.steps.push(Step::Draw {
            mesh: scene.meshes.len() - 1,
            program: scene.programs.len() - 1,
            state,
            texturing,
        });
    }
    Ok(scene)
}
