//! Built-in environment-mapping scenes: photographic, cross, HDR and dynamic cubes, sphere maps, reflection per vertex and fragment, reflective bump mapping.
//!
//! The photographs are embedded (`assets/`, see its README for attribution), so the scenes need
//! nothing outside the repository; they are decoded from memory and go through the same cube
//! builders as files ([`crate::environment`]'s `*_image` functions).

use super::opaque;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3, Vec4};
use softgpu::{
    Attribute, ClearCommand, ColorFormat, DepthFormat, FixedFunction, FragmentProgram, FramebufferDescriptor, Light,
    LightingState, MagFilter, Material, MinFilter, RenderState, SamplerState, TexCoordUnit, TexEnv, TexEnvMode,
    Texture, TextureFormat, TextureShader, TextureTarget, Topology, VertexAttributes, VertexProgram, WrapMode,
};
use softgpu_techniques::environment_map::{
    cube_sampler, reflection_map_texgen, sphere_map_from_cube, sphere_map_sampler, sphere_map_texgen,
    world_from_eye_rotation, ReflectFragmentProgram, ReflectVertexProgram, CUBE_FACE_VIEWS,
};
use softgpu_techniques::reflective_bump::{
    eye_vector_texgen, reflect_cube_shader, world_space_normal_map, ReflectiveBumpProgram, ReflectiveBumpVertexProgram,
};

use crate::builtin::BuiltinInfo;
use crate::environment::{cube_from_cross_image, cube_from_equirect_image, cube_from_face_images, FACE_NAMES};
use crate::image_io::{decode_image, DecodedImage, ImageOptions};
use crate::mesh_tools::{self, TriangleMesh};
use crate::{Mesh, OffscreenPass, Scene, SceneTextureUnit, SceneTexturing, Shared, Step};

const SIZE: (u32, u32) = (320, 180);

/// The scenes of this family.
pub const INFOS: &[BuiltinInfo] = &[
    BuiltinInfo {
        name: "env-cube-photo",
        description: "A cube environment map from six photographed faces (Humus 'Fisherman's Bastion', CC BY 3.0) \
            loaded through cube_from_faces: the background is the cube read along view directions (sky up, \
            towers upright, no seams at face edges); a chrome ball, a gold-tinted teapot and a chrome torus \
            reflect it along per-vertex REFLECTION_MAP vectors (sky on their tops, ground below).",
        size: SIZE,
    },
    BuiltinInfo {
        name: "env-cube-cross",
        description: "The same six faces assembled at build time into a horizontal cross (inset, top left: \
            . +Y . . / -X +Z +X -Z / . -Y . .) and loaded through cube_from_cross: background and reflections \
            must match env-cube-photo texel for texel; in the inset the cells' edges continue into each other.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "env-cube-hdr",
        description: "The Venice Sunset equirectangular HDR (Poly Haven, CC0) resampled to a 256-texel float \
            cube with cube_from_equirect, exposure 1.5 and the c/(1+c) tone map: the sunset sky and the bright \
            sun stay unclipped with a soft roll-off, the horizon is level; a chrome ball and teapot reflect it.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "env-cube-dynamic",
        description: "A cube map rendered every frame: six 90-degree offscreen passes from the mirror ball's \
            centre (GL's face orientations) of the checker floor and three lit objects orbiting it \
            (dynamic_scene(.., frame) moves them); the ball shows them upright, mirrored as in a mirror, on the \
            side facing them, and the floor's checker curving around its bottom.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "env-sphere-map",
        description: "A sphere map (inset, top left) resampled from the photographed cube for this view, on the \
            left ball through SPHERE_MAP texgen, beside the cube map itself on the right ball through \
            REFLECTION_MAP: the centres agree; towards the left ball's rim the sphere map's few, stretched \
            texels (the direction behind the ball is the whole rim circle) blur and smear the reflection.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "env-reflect-vertex",
        description: "Per-vertex reflection (REFLECTION_MAP texgen, vectors interpolated across triangles) on a \
            coarse 12x6 ball (left) and a fine 96x48 ball (right): the coarse ball's reflection bends at \
            every triangle edge and the horizon is a broken polyline; the fine ball's is smooth.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "env-reflect-fragment",
        description: "Per-fragment reflection (a fragment program: R = 2N(N.E) - E from interpolated N and E, then \
            the cube) on the same coarse and fine balls as env-reflect-vertex: inside its polygonal silhouette \
            the coarse ball now reflects a smooth curved horizon, like the fine one.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "reflective-bump-texshader",
        description: "Reflective bump mapping through the dependent read (TextureShader::ReflectCube, \
            NV_texture_shader's dot-product reflect cube map): a brick normal map on a floor, unit 0 fetching \
            the normal (moved to world space once, the frame being constant), unit 1 reflecting the \
            interpolated eye vector about it into the cube; brick edges catch the sky, mortar lines the \
            ground, and the reflected towers ripple.",
        size: SIZE,
    },
    BuiltinInfo {
        name: "reflective-bump-program",
        description: "Reflective bump mapping in a fragment program: per fragment the interpolated (T, B, N), the \
            tangent-space normal map, the normal moved to world space, R = -E + 2N(N.E), the cube; the same \
            floor as reflective-bump-texshader and the same image within a few 8-bit steps (tested).",
        size: SIZE,
    },
];

/// Builds scene `name` of this family at `width`×`height`.
pub fn scene(name: &str, width: u32, height: u32) -> Option<Scene> {
    let info = INFOS.iter().find(|i| i.name == name)?;
    match name {
        "env-cube-photo" => cube_scene(info, width, height, photo_cube()?, None),
        "env-cube-cross" => {
            let (cube, cross) = cross_cube()?;
            cube_scene(info, width, height, cube, Some(cross))
        }
        "env-cube-hdr" => cube_scene(info, width, height, hdr_cube()?, None),
        "env-cube-dynamic" => dynamic_scene(width, height, 0),
        "env-sphere-map" => sphere_map_scene(info, width, height),
        "env-reflect-vertex" => reflect_scene(info, width, height, false),
        "env-reflect-fragment" => reflect_scene(info, width, height, true),
        "reflective-bump-texshader" => bump_scene(info, width, height, false),
        "reflective-bump-program" => bump_scene(info, width, height, true),
        _ => None,
    }
}

const FACES: [&[u8]; 6] = [
    include_bytes!("../../assets/fishermans_bastion/posx.jpg"),
    include_bytes!("../../assets/fishermans_bastion/negx.jpg"),
    include_bytes!("../../assets/fishermans_bastion/posy.jpg"),
    include_bytes!("../../assets/fishermans_bastion/negy.jpg"),
    include_bytes!("../../assets/fishermans_bastion/posz.jpg"),
    include_bytes!("../../assets/fishermans_bastion/negz.jpg"),
];

const VENICE_HDR: &[u8] = include_bytes!("../../assets/venice_sunset/venice_sunset_1k.hdr");

fn cube_options() -> ImageOptions {
    ImageOptions { srgb: false, mipmaps: true, flip_rows: false }
}

/// The photographed cube through [`cube_from_face_images`] (what [`crate::environment::cube_from_faces`] does after
/// reading the files).
pub fn photo_cube() -> Option<Texture> {
    let names: Vec<PathBuf> = FACE_NAMES.iter().map(|name| PathBuf::from(format!("embedded/{name}.jpg"))).collect();
    let images = FACES.iter().zip(&names).map(|(bytes, name)| decode_image(name, bytes).ok()).collect::<Option<_>>()?;
    let refs: [&Path; 6] = std::array::from_fn(|i| names[i].as_path());
    cube_from_face_images(refs, images, cube_options()).ok()
}

/// The photographed faces assembled into a horizontal cross (RGBA8, top row first) and the cube
/// loaded from it through [`cube_from_cross_image`] (the builder of [`crate::environment::cube_from_cross`]); returns the cube and the cross as a 2D texture.
pub fn cross_cube() -> Option<(Texture, Texture)> {
    let faces: Vec<image::RgbaImage> =
        FACES.iter().map(|b| image::load_from_memory(b).ok().map(|i| i.into_rgba8())).collect::<Option<_>>()?;
    let n = faces[0].width();
    let (w, h) = (4 * n, 3 * n);
    let mut cross = image::RgbaImage::new(w, h);
    let cells = [(2, 1), (0, 1), (1, 0), (1, 2), (1, 1), (3, 1)];
    for (face, &(cx, cy)) in faces.iter().zip(cells.iter()) {
        if face.width() != n || face.height() != n {
            return None;
        }
        image::imageops::replace(&mut cross, face, (cx * n) as i64, (cy * n) as i64);
    }
    let decoded = DecodedImage {
        width: w,
        height: h,
        rgba: cross.pixels().map(|p| p.0.map(|c| c as f32 / 255.0)).collect(),
        float: false,
    };
    let cube = cube_from_cross_image(Path::new("embedded/cross.png"), &decoded, cube_options()).ok()?;
    // The inset: bottom row at t = 0, cells outside the cross dark grey.
    let texels: Vec<[f32; 4]> = (0..h)
        .rev()
        .flat_map(|y| {
            let cross = &cross;
            (0..w).map(move |x| {
                let p = cross.get_pixel(x, y).0;
                if p[3] == 0 {
                    [0.15, 0.15, 0.15, 1.0]
                } else {
                    [p[0] as f32 / 255.0, p[1] as f32 / 255.0, p[2] as f32 / 255.0, 1.0]
                }
            })
        })
        .collect();
    let mut inset = Texture::from_rgba_2d(TextureFormat::Rgba8, w, h, &texels).ok()?;
    inset.generate_mipmaps(false);
    Some((cube, inset))
}

/// The Venice HDR as a 256-texel float cube through [`cube_from_equirect_image`], exposure 1.5 and
/// c/(1 + c) applied to level 0, mipmaps rebuilt.
pub fn hdr_cube() -> Option<Texture> {
    let name = Path::new("embedded/venice_sunset_1k.hdr");
    let panorama = decode_image(name, VENICE_HDR).ok()?;
    let cube =
        cube_from_equirect_image(name, &panorama, 256, ImageOptions { mipmaps: false, ..cube_options() }).ok()?;
    let n = cube.level(0, 0).width;
    let mut mapped = Texture::new(TextureTarget::Cube, cube.format(), n, n, 1).ok()?;
    for face in 0..6 {
        let texels: Vec<[f32; 4]> = cube
            .level(face, 0)
            .texels
            .iter()
            .map(|c| {
                let m = |v: f32| {
                    let v = (v * 1.5).max(0.0);
                    v / (1.0 + v)
                };
                [m(c[0]), m(c[1]), m(c[2]), 1.0]
            })
            .collect();
        mapped.upload_face(face as u32, 0, &texels).ok()?;
    }
    mapped.generate_mipmaps(false);
    Some(mapped)
}

/// A perspective view.
#[derive(Clone, Copy)]
struct View {
    eye: Vec3,
    eye_from_world: Mat4,
    clip_from_eye: Mat4,
}

impl View {
    fn new(eye: Vec3, target: Vec3, up: Vec3, fov_y: f32, aspect: f32) -> View {
        View {
            eye,
            eye_from_world: Mat4::look_at_rh(eye, target, up),
            clip_from_eye: Mat4::perspective_rh_gl(fov_y.to_radians(), aspect, 0.1, 100.0),
        }
    }

    fn world_from_eye(&self) -> Mat3 {
        world_from_eye_rotation(self.eye_from_world)
    }

    fn clip_from_world(&self) -> Mat4 {
        self.clip_from_eye * self.eye_from_world
    }
}

struct Builder {
    scene: Scene,
}

fn replace() -> TexEnv {
    TexEnv { mode: TexEnvMode::Replace, ..Default::default() }
}

fn modulate() -> TexEnv {
    TexEnv { mode: TexEnvMode::Modulate, ..Default::default() }
}

impl Builder {
    fn new(info: &BuiltinInfo, width: u32, height: u32) -> Builder {
        Builder {
            scene: Scene {
                name: info.name.to_string(),
                description: info.description.to_string(),
                framebuffer: framebuffer(width, height),
                meshes: Vec::new(),
                programs: Vec::new(),
                textures: Vec::new(),
                steps: vec![Step::Clear(ClearCommand {
                    color: Some([0.0, 0.0, 0.0, 1.0]),
                    depth: Some(1.0),
                    ..Default::default()
                })],
            },
        }
    }

    fn texture(&mut self, texture: Texture) -> usize {
        self.scene.textures.push(texture);
        self.scene.textures.len() - 1
    }

    fn mesh(&mut self, mesh: Mesh) -> usize {
        self.scene.meshes.push(mesh);
        self.scene.meshes.len() - 1
    }

    fn program(&mut self, program: FixedFunction) -> usize {
        self.scene.programs.push(program);
        self.scene.programs.len() - 1
    }

    /// The environment behind everything: a full-screen quad whose texture set 1 holds the world
    /// directions of its corners (a cube lookup ignores their scale, so interpolation is exact).
    fn background(&mut self, view: &View, cube: usize, sampler: SamplerState) -> Step {
        let corners = [[-1.0f32, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
        let clip_to_eye = view.clip_from_eye.inverse();
        let world_from_eye = view.world_from_eye();
        let directions: Vec<[f32; 4]> = corners
            .iter()
            .map(|&[x, y]| {
                let e = clip_to_eye * Vec4::new(x, y, 1.0, 1.0);
                let d = world_from_eye * (e.truncate() / e.w);
                let d = d.normalize_or(Vec3::NEG_Z);
                [d.x, d.y, d.z, 1.0]
            })
            .collect();
        let mut attributes =
            VertexAttributes::from_positions(corners.iter().map(|&[x, y]| [x, y, 1.0, 1.0]).collect::<Vec<_>>());
        attributes.texcoords = vec![Attribute::Constant([0.0, 0.0, 0.0, 1.0]), Attribute::PerVertex(directions)];
        let mesh =
            self.mesh(Mesh { attributes, indices: Some(vec![0, 1, 2, 0, 2, 3]), topology: Topology::TriangleList });
        let program =
            self.program(FixedFunction { texture_units: vec![TexCoordUnit::default(); 2], ..Default::default() });
        let unit = SceneTextureUnit { texture: cube, sampler, env: replace(), shader: TextureShader::Standard };
        Step::Draw {
            mesh,
            program,
            state: RenderState::default(),
            texturing: Some(SceneTexturing { units: vec![None, Some(unit)], ..Default::default() }),
        }
    }

    /// A textured screen-space inset in the corner at pixel rectangle (x, y, w, h) from the top left.
    fn inset(&mut self, texture: usize, rect: (f32, f32, f32, f32)) -> Step {
        let (fw, fh) = (self.scene.framebuffer.width as f32, self.scene.framebuffer.height as f32);
        let (x0, x1) = (2.0 * rect.0 / fw - 1.0, 2.0 * (rect.0 + rect.2) / fw - 1.0);
        let (y1, y0) = (1.0 - 2.0 * rect.1 / fh, 1.0 - 2.0 * (rect.1 + rect.3) / fh);
        let positions = vec![[x0, y0, -1.0, 1.0], [x1, y0, -1.0, 1.0], [x1, y1, -1.0, 1.0], [x0, y1, -1.0, 1.0]];
        let mut attributes = VertexAttributes::from_positions(positions);
        attributes.texcoords = vec![Attribute::PerVertex(vec![
            [0.0, 0.0, 0.0, 1.0],
            [1.0, 0.0, 0.0, 1.0],
            [1.0, 1.0, 0.0, 1.0],
            [0.0, 1.0, 0.0, 1.0],
        ])];
        let mesh =
            self.mesh(Mesh { attributes, indices: Some(vec![0, 1, 2, 0, 2, 3]), topology: Topology::TriangleList });
        let program =
            self.program(FixedFunction { texture_units: vec![TexCoordUnit::default()], ..Default::default() });
        let sampler = SamplerState {
            wrap_s: WrapMode::ClampToEdge,
            wrap_t: WrapMode::ClampToEdge,
            min_filter: MinFilter::LinearMipmapLinear,
            mag_filter: MagFilter::Linear,
            ..Default::default()
        };
        let unit = SceneTextureUnit { texture, sampler, env: replace(), shader: TextureShader::Standard };
        Step::Draw {
            mesh,
            program,
            state: RenderState::default(),
            texturing: Some(SceneTexturing { units: vec![Some(unit)], ..Default::default() }),
        }
    }

    /// A mirror object reflecting `cube` per vertex (REFLECTION_MAP), its colour MODULATEd by `tint`.
    fn mirror(&mut self, mesh: &TriangleMesh, world: Mat4, view: &View, cube: usize, tint: [f32; 4]) -> Step {
        self.mirror_with(mesh, world, view, cube, tint, cube_sampler(true))
    }

    fn mirror_with(
        &mut self,
        mesh: &TriangleMesh,
        world: Mat4,
        view: &View,
        cube: usize,
        tint: [f32; 4],
        sampler: SamplerState,
    ) -> Step {
        let mut m = mesh.to_mesh();
        m.attributes.colors = Attribute::Constant(tint);
        let mesh = self.mesh(m);
        let program = self.program(FixedFunction {
            eye_from_object: view.eye_from_world * world,
            clip_from_eye: view.clip_from_eye,
            texture_units: vec![reflection_map_texgen(view.world_from_eye())],
            ..Default::default()
        });
        let unit = SceneTextureUnit { texture: cube, sampler, env: modulate(), shader: TextureShader::Standard };
        Step::Draw {
            mesh,
            program,
            state: opaque(),
            texturing: Some(SceneTexturing { units: vec![Some(unit)], ..Default::default() }),
        }
    }

    /// A GL-lit object (one white light at `light`, world space), optionally MODULATEd by `texture`.
    fn lit(
        &mut self,
        mesh: &TriangleMesh,
        world: Mat4,
        view: &View,
        diffuse: [f32; 4],
        light: Vec3,
        texture: Option<usize>,
    ) -> Step {
        let mesh = self.mesh(mesh.to_mesh());
        let p = view.eye_from_world * light.extend(1.0);
        let material = Material {
            ambient: [diffuse[0] * 0.3, diffuse[1] * 0.3, diffuse[2] * 0.3, 1.0],
            diffuse,
            specular: [0.4, 0.4, 0.4, 1.0],
            shininess: 30.0,
            ..Default::default()
        };
        let lighting = LightingState {
            enabled: true,
            lights: vec![Light {
                enabled: true,
                diffuse: [1.0; 4],
                specular: [1.0; 4],
                position: p.to_array(),
                ..Default::default()
            }],
            model_ambient: [0.3, 0.3, 0.3, 1.0],
            normalize: true,
            front: material,
            back: material,
            ..Default::default()
        };
        let program = self.program(FixedFunction {
            eye_from_object: view.eye_from_world * world,
            clip_from_eye: view.clip_from_eye,
            lighting,
            texture_units: if texture.is_some() { vec![TexCoordUnit::default()] } else { Vec::new() },
            ..Default::default()
        });
        let texturing = texture.map(|texture| SceneTexturing {
            units: vec![Some(SceneTextureUnit {
                texture,
                sampler: SamplerState {
                    min_filter: MinFilter::LinearMipmapLinear,
                    mag_filter: MagFilter::Linear,
                    ..Default::default()
                },
                env: modulate(),
                shader: TextureShader::Standard,
            })],
            ..Default::default()
        });
        Step::Draw { mesh, program, state: opaque(), texturing }
    }

    fn program_draw(
        &mut self,
        mesh: Mesh,
        vertex: impl VertexProgram + Send + 'static,
        fragment: impl FragmentProgram + Send + 'static,
    ) -> Step {
        let mesh = self.mesh(mesh);
        Step::ProgramDraw {
            mesh,
            vertex: Shared::new(Arc::new(vertex) as Arc<dyn VertexProgram + Send>),
            fragment: Shared::new(Arc::new(fragment) as Arc<dyn FragmentProgram + Send>),
            state: opaque(),
        }
    }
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

fn aspect(width: u32, height: u32) -> f32 {
    width.max(1) as f32 / height.max(1) as f32
}

fn translate(x: f32, y: f32, z: f32) -> Mat4 {
    Mat4::from_translation(Vec3::new(x, y, z))
}

/// Background and three mirrors (ball, tinted teapot, torus) around `cube`; `cross` adds the
/// cross image as an inset.
fn cube_scene(info: &BuiltinInfo, width: u32, height: u32, cube: Texture, cross: Option<Texture>) -> Option<Scene> {
    let mut b = Builder::new(info, width, height);
    let view = View::new(Vec3::new(0.0, 0.7, 4.2), Vec3::new(0.0, 0.3, 0.0), Vec3::Y, 50.0, aspect(width, height));
    let cube = b.texture(cube);
    let bg = b.background(&view, cube, cube_sampler(true));
    b.scene.steps.push(bg);
    let ball = mesh_tools::uv_sphere(0.7, 64, 32);
    let teapot = mesh_tools::teapot(1.1, 8);
    let torus = mesh_tools::torus_seamed(0.5, 0.2, 64, 32, 1.0, 1.0);
    let steps = [
        b.mirror(&ball, translate(0.0, 0.45, 0.0), &view, cube, [1.0; 4]),
        b.mirror(&teapot, translate(-1.55, -0.3, 0.2) * Mat4::from_rotation_y(0.6), &view, cube, [1.0, 0.8, 0.45, 1.0]),
        b.mirror(&torus, translate(1.55, 0.2, 0.2) * Mat4::from_rotation_x(1.1), &view, cube, [1.0; 4]),
    ];
    b.scene.steps.extend(steps);
    if let Some(cross) = cross {
        let inset = b.texture(cross);
        let (w, h) = (width as f32 * 0.3, width as f32 * 0.3 * 0.75);
        let step = b.inset(inset, (4.0, 4.0, w, h));
        b.scene.steps.push(step);
    }
    Some(b.scene)
}

/// `env-cube-dynamic` at frame `frame`: the three objects orbit the ball by 15° a frame, and the
/// six offscreen passes re-render the cube from the ball's centre.
pub fn dynamic_scene(width: u32, height: u32, frame: u32) -> Option<Scene> {
    let info = INFOS.iter().find(|i| i.name == "env-cube-dynamic")?;
    let mut b = Builder::new(info, width, height);
    let sky = [0.35, 0.5, 0.75, 1.0];
    if let Some(Step::Clear(clear)) = b.scene.steps.first_mut() {
        clear.color = Some(sky);
    }
    let size = 128;
    let cube = b.texture(Texture::new(TextureTarget::Cube, TextureFormat::Rgba8, size, size, 1).ok()?);
    let centre = Vec3::new(0.0, 0.8, 0.0);
    let light = Vec3::new(2.0, 5.0, 3.0);
    let mut floor = mesh_tools::plane(8.0, 8.0, 4);
    for t in &mut floor.texcoords {
        *t = [t[0] * 4.0, t[1] * 4.0];
    }
    let checker = crate::procedural::checker(64, 2, [0.9, 0.9, 0.9, 1.0], [0.15, 0.3, 0.6, 1.0]).ok()?;
    let checker = b.texture(checker);
    let angle = frame as f32 * 15f32.to_radians();
    let orbit = |phase: f32, radius: f32, y: f32| {
        let a = angle + phase;
        translate(radius * a.sin(), y, radius * a.cos())
    };
    let box_mesh = mesh_tools::cube(0.6);
    let cylinder = mesh_tools::cylinder(0.3, 1.2, 32);
    let small_ball = mesh_tools::uv_sphere(0.35, 32, 16);
    // Objects the cube sees: (mesh, world, colour).
    let objects: Vec<(&TriangleMesh, Mat4, [f32; 4])> = vec![
        (&box_mesh, orbit(-1.0, 1.8, 0.3) * Mat4::from_rotation_y(angle), [0.9, 0.15, 0.1, 1.0]),
        (&cylinder, orbit(1.2, 1.7, 0.6), [0.1, 0.8, 0.2, 1.0]),
        (&small_ball, orbit(2.4, 1.9, 0.9), [0.95, 0.8, 0.1, 1.0]),
    ];
    for (face, &(forward, up)) in CUBE_FACE_VIEWS.iter().enumerate() {
        let view = View::new(centre, centre + forward, up, 90.0, 1.0);
        let mut steps = vec![
            Step::Pass(format!("environment face {face}")),
            Step::Clear(ClearCommand { color: Some(sky), depth: Some(1.0), ..Default::default() }),
        ];
        steps.push(b.lit(&floor, Mat4::IDENTITY, &view, [1.0; 4], light, Some(checker)));
        for (mesh, world, colour) in &objects {
            steps.push(b.lit(mesh, *world, &view, *colour, light, None));
        }
        b.scene.steps.push(Step::Offscreen(OffscreenPass {
            framebuffer: FramebufferDescriptor { width: size, height: size, ..framebuffer(size, size) },
            steps,
            texture: cube,
            face: face as u32,
            depth: false,
        }));
    }
    let view = View::new(Vec3::new(0.0, 1.7, 4.6), Vec3::new(0.0, 0.7, 0.0), Vec3::Y, 45.0, aspect(width, height));
    b.scene.steps.push(Step::Pass("main".to_string()));
    let floor_step = b.lit(&floor, Mat4::IDENTITY, &view, [1.0; 4], light, Some(checker));
    b.scene.steps.push(floor_step);
    for (mesh, world, colour) in &objects {
        let step = b.lit(mesh, *world, &view, *colour, light, None);
        b.scene.steps.push(step);
    }
    let ball = mesh_tools::uv_sphere(0.8, 64, 32);
    let step =
        b.mirror_with(&ball, Mat4::from_translation(centre), &view, cube, [0.95, 0.95, 0.95, 1.0], cube_sampler(false));
    b.scene.steps.push(step);
    Some(b.scene)
}

/// A sphere map made from the photographed cube for this view (left ball, inset) beside the cube.
fn sphere_map_scene(info: &BuiltinInfo, width: u32, height: u32) -> Option<Scene> {
    let mut b = Builder::new(info, width, height);
    let view = View::new(Vec3::new(0.0, 0.3, 4.0), Vec3::new(0.0, 0.3, 0.0), Vec3::Y, 45.0, aspect(width, height));
    let cube_texture = photo_cube()?;
    let sphere = sphere_map_from_cube(&cube_texture, 128, view.world_from_eye()).ok()?;
    let cube = b.texture(cube_texture);
    let sphere = b.texture(sphere);
    let bg = b.background(&view, cube, cube_sampler(true));
    b.scene.steps.push(bg);
    let ball = mesh_tools::uv_sphere(0.85, 64, 32);
    let mesh = b.mesh(ball.to_mesh());
    let program = b.program(FixedFunction {
        eye_from_object: view.eye_from_world * translate(-1.0, 0.3, 0.0),
        clip_from_eye: view.clip_from_eye,
        texture_units: vec![sphere_map_texgen()],
        ..Default::default()
    });
    let unit = SceneTextureUnit {
        texture: sphere,
        sampler: sphere_map_sampler(),
        env: replace(),
        shader: TextureShader::Standard,
    };
    b.scene.steps.push(Step::Draw {
        mesh,
        program,
        state: opaque(),
        texturing: Some(SceneTexturing { units: vec![Some(unit)], ..Default::default() }),
    });
    let right = b.mirror(&ball, translate(1.0, 0.3, 0.0), &view, cube, [1.0; 4]);
    b.scene.steps.push(right);
    let side = height as f32 * 0.36;
    let inset = b.inset(sphere, (4.0, 4.0, side, side));
    b.scene.steps.push(inset);
    Some(b.scene)
}

/// A coarse and a fine ball reflecting the photographed cube per vertex or per fragment.
fn reflect_scene(info: &BuiltinInfo, width: u32, height: u32, per_fragment: bool) -> Option<Scene> {
    let mut b = Builder::new(info, width, height);
    let view = View::new(Vec3::new(0.0, 0.6, 4.0), Vec3::new(0.0, 0.3, 0.0), Vec3::Y, 45.0, aspect(width, height));
    let cube_texture = Arc::new(photo_cube()?);
    let cube = b.texture((*cube_texture).clone());
    let bg = b.background(&view, cube, cube_sampler(true));
    b.scene.steps.push(bg);
    let balls = [
        (mesh_tools::uv_sphere(0.85, 12, 6), translate(-1.0, 0.3, 0.0)),
        (mesh_tools::uv_sphere(0.85, 96, 48), translate(1.0, 0.3, 0.0)),
    ];
    for (ball, world) in &balls {
        let step = if per_fragment {
            reflect_fragment_step(&mut b, ball, *world, &view, &cube_texture)
        } else {
            b.mirror(ball, *world, &view, cube, [1.0; 4])
        };
        b.scene.steps.push(step);
    }
    Some(b.scene)
}

fn reflect_fragment_step(b: &mut Builder, mesh: &TriangleMesh, world: Mat4, view: &View, cube: &Arc<Texture>) -> Step {
    let vertex =
        ReflectVertexProgram { world_from_object: world, clip_from_world: view.clip_from_world(), eye: view.eye };
    let fragment = ReflectFragmentProgram {
        cube: Arc::clone(cube),
        sampler: cube_sampler(true),
        base: [0.0; 4],
        reflectivity: 1.0,
    };
    b.program_draw(mesh.to_mesh(), vertex, fragment)
}

/// The tiled brick normal map of the bump scenes (tangent space, RGB = (n + 1)/2).
pub fn brick_normal_map() -> Option<Texture> {
    let height = crate::procedural::bricks_height(256, 8, 4, 0.08, 0.06).ok()?;
    crate::procedural::normal_map_from_height(&height, 3.0).ok()
}

/// The floor of the bump scenes: 8×8 at y = 0, texture repeated 3 times, MikkTSpace tangents
/// (T = +x, B = −z, N = +y).
pub fn bump_floor() -> Option<TriangleMesh> {
    let mut floor = mesh_tools::plane(8.0, 8.0, 8);
    for t in &mut floor.texcoords {
        *t = [t[0] * 3.0, t[1] * 3.0];
    }
    mesh_tools::generate_tangents(&mut floor).ok()?;
    Some(floor)
}

/// The camera of the bump scenes: low over the floor, looking at the horizon.
fn bump_view(width: u32, height: u32) -> View {
    View::new(Vec3::new(0.0, 1.3, 3.6), Vec3::new(0.0, 0.2, -1.0), Vec3::Y, 55.0, aspect(width, height))
}

fn normal_sampler() -> SamplerState {
    SamplerState { min_filter: MinFilter::LinearMipmapLinear, mag_filter: MagFilter::Linear, ..Default::default() }
}

/// Reflective bump mapping on the floor, through the texture shader or the program.
fn bump_scene(info: &BuiltinInfo, width: u32, height: u32, program: bool) -> Option<Scene> {
    let mut b = Builder::new(info, width, height);
    let view = bump_view(width, height);
    let cube_texture = Arc::new(photo_cube()?);
    let cube = b.texture((*cube_texture).clone());
    let bg = b.background(&view, cube, cube_sampler(true));
    b.scene.steps.push(bg);
    let floor = bump_floor()?;
    let normals = brick_normal_map()?;
    let step = if program {
        let vertex = ReflectiveBumpVertexProgram {
            world_from_object: Mat4::IDENTITY,
            clip_from_world: view.clip_from_world(),
            eye: view.eye,
        };
        let fragment = ReflectiveBumpProgram {
            normal_map: Arc::new(normals),
            normal_sampler: normal_sampler(),
            cube: Arc::clone(&cube_texture),
            cube_sampler: cube_sampler(true),
        };
        b.program_draw(floor.to_mesh(), vertex, fragment)
    } else {
        let world_normals = world_space_normal_map(&normals, Vec3::X, Vec3::NEG_Z, Vec3::Y).ok()?;
        let normal_unit = b.texture(world_normals);
        let mut mesh = floor.to_mesh();
        mesh.attributes.texcoords.truncate(1);
        let mesh = b.mesh(mesh);
        let program = b.program(FixedFunction {
            eye_from_object: view.eye_from_world,
            clip_from_eye: view.clip_from_eye,
            texture_units: vec![TexCoordUnit::default(), eye_vector_texgen(view.world_from_eye())],
            ..Default::default()
        });
        let units = vec![
            Some(SceneTextureUnit {
                texture: normal_unit,
                sampler: normal_sampler(),
                env: replace(),
                shader: TextureShader::Standard,
            }),
            Some(SceneTextureUnit {
                texture: cube,
                sampler: cube_sampler(true),
                env: replace(),
                shader: reflect_cube_shader(0),
            }),
        ];
        Step::Draw { mesh, program, state: opaque(), texturing: Some(SceneTexturing { units, ..Default::default() }) }
    };
    b.scene.steps.push(step);
    Some(b.scene)
}
