//! Models as scenes: a glTF or OBJ file framed by an automatic camera and lit by a default light
//! rig (per-vertex GL lighting, base-colour textures MODULATEd), for `softgpu render model.gltf`.

use std::path::Path;

use glam::{Mat4, Vec3};
use softgpu::{
    Attribute, ClearCommand, CullMode, FixedFunction, FramebufferDescriptor, Light, LightingState, Material,
    RenderState, TexCoordUnit, TexEnv, TexEnvMode, TextureShader, Topology, VertexAttributes,
};

use crate::{Mesh, Scene, SceneTextureUnit, SceneTexturing, Step};

/// One drawable of a model in world space.
struct Part {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    texcoords: Option<Vec<[f32; 2]>>,
    indices: Vec<u32>,
    color: [f32; 4],
    texture: Option<(softgpu::Texture, softgpu::SamplerState)>,
    double_sided: bool,
}

fn parts_of(path: &Path) -> Result<Vec<Part>, String> {
    let extension = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    match extension.as_str() {
        "gltf" | "glb" => {
            let scene = crate::gltf_import::load(path).map_err(|e| e.to_string())?;
            Ok(scene
                .meshes
                .iter()
                .map(|p| {
                    let world = p.to_world_triangles();
                    let material = p.material.and_then(|m| scene.materials.get(m));
                    let texture = material
                        .and_then(|m| m.base_color.as_ref())
                        .filter(|r| r.texcoord == 0)
                        .and_then(|r| scene.texture(r).map(|t| (display_referred(t), r.sampler)));
                    Part {
                        positions: world.positions,
                        normals: world.normals,
                        texcoords: p
                            .texcoords0
                            .as_ref()
                            .map(|t| t.iter().map(|&uv| crate::gltf_import::gl_texcoord(uv)).collect()),
                        indices: world.indices,
                        color: material.map_or([1.0; 4], |m| m.base_color_factor),
                        texture,
                        double_sided: material.is_some_and(|m| m.double_sided),
                    }
                })
                .collect())
        }
        "obj" => {
            let obj = crate::obj::load(path).map_err(|e| e.to_string())?;
            let normals = obj.normals.clone().unwrap_or_else(|| flat_normals(&obj.positions, &obj.indices));
            Ok(vec![Part {
                positions: obj.positions,
                normals,
                texcoords: obj.texcoords,
                indices: obj.indices,
                color: [0.8, 0.8, 0.8, 1.0],
                texture: None,
                double_sided: false,
            }])
        }
        other => Err(format!("{}: unknown model format '.{other}' (expected .gltf, .glb or .obj)", path.display())),
    }
}

/// The lit colour is computed without an sRGB framebuffer (as GL 2.1 programs drew), so an
/// sRGB base-colour texture is shown as authored: its texels are re-encoded to sRGB values and
/// treated as plain RGBA8. The encoding inverts the texture's exact 8-bit decode.
fn display_referred(texture: &softgpu::Texture) -> softgpu::Texture {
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
fn flat_normals(positions: &[[f32; 3]], indices: &[u32]) -> Vec<[f32; 3]> {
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

/// The scene of a model file at `size` (default 640×480).
pub fn model_scene(path: &Path, size: Option<(u32, u32)>) -> Result<Scene, String> {
    let parts = parts_of(path)?;
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for p in parts.iter().flat_map(|p| &p.positions) {
        let v = Vec3::from_array(*p);
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if parts.is_empty() || !(lo.is_finite() && hi.is_finite()) {
        return Err(format!("{}: the model has no geometry to frame", path.display()));
    }
    let (width, height) = size.unwrap_or((640, 480));
    let center = (lo + hi) * 0.5;
    let radius = ((hi - lo).length() * 0.5).max(1e-6);
    let fovy = 40f32.to_radians();
    let distance = radius / (fovy * 0.5).sin() * 1.05;
    let eye = center + Vec3::new(0.55, 0.45, 1.0).normalize() * distance;
    let view = Mat4::look_at_rh(eye, center, Vec3::Y);
    let projection = Mat4::perspective_rh_gl(
        fovy,
        width as f32 / height as f32,
        (distance - radius).max(distance * 1e-3),
        distance + radius * 1.5,
    );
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
        name: path.display().to_string(),
        description: format!("{} framed by an automatic camera, lit by the default rig", path.display()),
        framebuffer: FramebufferDescriptor::rgba8_d24_s8(width, height),
        meshes: Vec::new(),
        programs: Vec::new(),
        textures: Vec::new(),
        steps: vec![Step::Clear(ClearCommand::all([0.16, 0.17, 0.2, 1.0], 1.0, 0))],
    };
    for part in parts {
        let lighting = LightingState {
            enabled: true,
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
        let textured = part.texture.is_some() && part.texcoords.is_some();
        scene.programs.push(FixedFunction {
            eye_from_object: view,
            clip_from_eye: projection,
            lighting,
            clip_planes: Vec::new(),
            texture_units: if textured { vec![TexCoordUnit::default()] } else { Vec::new() },
        });
        let mut attributes =
            VertexAttributes::from_positions(part.positions.iter().map(|p| [p[0], p[1], p[2], 1.0]).collect());
        attributes.normals = Attribute::PerVertex(part.normals);
        let mut texturing = None;
        if let (Some((texture, sampler)), Some(texcoords)) = (part.texture, part.texcoords) {
            attributes.texcoords =
                vec![Attribute::PerVertex(texcoords.iter().map(|t| [t[0], t[1], 0.0, 1.0]).collect())];
            scene.textures.push(texture);
            texturing = Some(SceneTexturing {
                units: vec![Some(SceneTextureUnit {
                    texture: scene.textures.len() - 1,
                    sampler,
                    env: TexEnv { mode: TexEnvMode::Modulate, ..Default::default() },
                    shader: TextureShader::Standard,
                })],
                ..Default::default()
            });
        }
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
