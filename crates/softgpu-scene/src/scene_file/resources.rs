//! What a scene file refers to, checked and loaded once: textures, the environment, object meshes.

use std::collections::BTreeMap;
use std::ops::Range;

use softgpu::{SamplerState, Texture, TextureFormat, TextureTarget};
use toml::Spanned;

use super::schema::*;
use super::{SceneFileError, Source};
use crate::environment;
use crate::image_io::{self, ImageOptions};
use crate::mesh_tools::{self, TriangleMesh};
use crate::procedural;

/// The most segments a procedural mesh may ask for per direction.
pub const MAX_SEGMENTS: u32 = 2048;

/// The most triangles one procedural mesh may have.
pub const MAX_MESH_TRIANGLES: u64 = 1 << 21;

/// The most texels (of the base level) a scene's texture may have: textures are stored as RGBA
/// f32, so 4096² texels take 256 MiB before mipmaps.
pub const MAX_TEXELS: u64 = 4096 * 4096;

/// The largest face of a cube environment made or rendered by a scene.
pub const MAX_CUBE_FACE: u32 = 1024;

/// The material of one part of an object.
#[derive(Clone, Debug)]
pub enum PartMaterial {
    /// A material of the file, by name.
    Named(String),
    /// A model's own base colour and texture (index into [`Resources::textures`]), lit.
    Model {
        /// Base colour factor.
        color: [f32; 4],
        /// Base colour texture and its sampler.
        texture: Option<(usize, SamplerState)>,
        /// Drawn without culling.
        double_sided: bool,
    },
    /// No material given: white, lit.
    Default,
}

/// One mesh of an object with its material.
#[derive(Clone, Debug)]
pub struct Part {
    /// Geometry in object space.
    pub mesh: TriangleMesh,
    /// How it is shaded.
    pub material: PartMaterial,
}

/// An object's loaded geometry.
#[derive(Clone, Debug)]
pub struct ObjectResource {
    /// Name for errors and passes.
    pub name: String,
    /// Its parts.
    pub parts: Vec<Part>,
    /// Welded positions and triangles of all parts, when it casts volume shadows.
    pub caster: Option<(Vec<[f32; 3]>, Vec<u32>)>,
}

/// The environment cube map.
#[derive(Clone, Copy, Debug)]
pub struct EnvironmentResource {
    /// Index into [`Resources::textures`].
    pub texture: usize,
    /// Rendered in the scene from this point into `size`² faces.
    pub dynamic: Option<DynamicEnvironment>,
    /// Drawn behind the objects.
    pub background: bool,
}

/// Everything a scene file refers to, loaded.
#[derive(Clone, Debug, Default)]
pub struct Resources {
    /// Textures: the file's named textures, then model textures, then the environment.
    pub textures: Vec<Texture>,
    /// Index of each named texture.
    pub texture_index: BTreeMap<String, usize>,
    /// The environment.
    pub environment: Option<EnvironmentResource>,
    /// One per `[[objects]]`, in order.
    pub objects: Vec<ObjectResource>,
}

fn finite(source: &Source, v: &Spanned<impl AsRef<[f32]>>, what: &str) -> Result<(), SceneFileError> {
    if v.get_ref().as_ref().iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(source.error(v.span(), format!("{what} must be finite, got `{}`", source.quote(v.span()))))
    }
}

fn unused<T>(source: &Source, v: &Option<Spanned<T>>, key: &str, kind: &str) -> Result<(), SceneFileError> {
    match v {
        Some(v) => Err(source.error(v.span(), format!("`{key}` is not used by a {kind} light"))),
        None => Ok(()),
    }
}

fn size_ok(source: &Source, span: Range<usize>, size: u32, what: &str) -> Result<(), SceneFileError> {
    if size == 0 || size > softgpu::MAX_TARGET_SIZE {
        return Err(
            source.error(span, format!("{what} {size} is out of range: it must be 1..={}", softgpu::MAX_TARGET_SIZE))
        );
    }
    Ok(())
}

impl Resources {
    /// Checks `file` and loads everything it refers to.
    pub(crate) fn load(source: &Source, file: &SceneFile) -> Result<Self, SceneFileError> {
        check_output(source, &file.output)?;
        check_camera(source, &file.camera)?;
        check_lights(source, file)?;
        let mut resources = Resources::default();
        for (name, def) in &file.textures {
            let texture = load_texture(source, name, def)?;
            resources.texture_index.insert(name.clone(), resources.textures.len());
            resources.textures.push(texture);
        }
        check_materials(source, file, &resources)?;
        let casts_volumes =
            file.lights.iter().any(|l| l.get_ref().shadow.as_ref().map(|s| *s.get_ref()) == Some(ShadowDef::Volume));
        for (i, object) in file.objects.iter().enumerate() {
            let resource = load_object(source, file, &mut resources, i, object, casts_volumes)?;
            resources.objects.push(resource);
        }
        if let Some(env) = &file.environment {
            let texture = load_environment(source, env)?;
            resources.environment = Some(EnvironmentResource {
                texture: resources.textures.len(),
                dynamic: env.get_ref().dynamic,
                background: env.get_ref().background,
            });
            resources.textures.push(texture);
        }
        check_passes(source, file, &resources)?;
        check_projectors(source, file, &resources)?;
        Ok(resources)
    }

    /// The index of the object named `name`.
    pub fn object(&self, name: &str) -> Option<usize> {
        self.objects.iter().position(|o| o.name == name)
    }
}

fn check_output(source: &Source, output: &Output) -> Result<(), SceneFileError> {
    let [w, h] = *output.size.get_ref();
    size_ok(source, output.size.span(), w, "output width")?;
    size_ok(source, output.size.span(), h, "output height")?;
    if *output.stencil.get_ref() > 32 {
        return Err(source
            .error(output.stencil.span(), format!("stencil must have 0..=32 bits, got {}", output.stencil.get_ref())));
    }
    if !output.background.iter().all(|c| c.is_finite()) {
        return Err(source.error(0..0, "output background must be finite"));
    }
    Ok(())
}

fn check_camera(source: &Source, camera: &Camera) -> Result<(), SceneFileError> {
    finite(source, &camera.position, "camera position")?;
    finite(source, &camera.target, "camera target")?;
    finite(source, &camera.up, "camera up")?;
    let fov = *camera.fov_y.get_ref();
    if !(fov > 0.0 && fov < 180.0) {
        return Err(source.error(camera.fov_y.span(), format!("fov_y must be between 0 and 180 degrees, got {fov}")));
    }
    let (near, far) = (*camera.near.get_ref(), *camera.far.get_ref());
    if !(near > 0.0 && near.is_finite()) {
        return Err(source.error(camera.near.span(), format!("near must be positive and finite, got {near}")));
    }
    if far.is_nan() || far <= near {
        return Err(source.error(camera.far.span(), format!("far must be greater than near ({near}), got {far}")));
    }
    if !camera.orbit.get_ref().is_finite() {
        return Err(source.error(camera.orbit.span(), "orbit must be finite"));
    }
    let forward = glam::Vec3::from(*camera.target.get_ref()) - glam::Vec3::from(*camera.position.get_ref());
    let up = glam::Vec3::from(*camera.up.get_ref());
    if forward.length() < 1e-6 || forward.cross(up).length() < 1e-6 * forward.length() * up.length().max(1e-30) {
        return Err(source.error(
            camera.target.span().start.min(camera.up.span().start)..camera.up.span().end.max(camera.target.span().end),
            "the camera needs a target away from its position and an up direction not along the view",
        ));
    }
    Ok(())
}

fn check_lights(source: &Source, file: &SceneFile) -> Result<(), SceneFileError> {
    if file.lights.len() > 8 {
        return Err(
            source.error(file.lights[8].span(), format!("at most 8 lights (GL_MAX_LIGHTS), got {}", file.lights.len()))
        );
    }
    for light in &file.lights {
        let l = light.get_ref();
        let kind = match l.kind {
            LightKind::Point => "point",
            LightKind::Spot => "spot",
            LightKind::Directional => "directional",
        };
        let require = |v: &Option<Spanned<[f32; 3]>>, key: &str| match v {
            Some(v) => finite(source, v, key),
            None => Err(source.error(light.span(), format!("a {kind} light needs `{key}`"))),
        };
        match l.kind {
            LightKind::Point => {
                require(&l.position, "position")?;
                unused(source, &l.direction, "direction", kind)?;
                unused(source, &l.spot_cutoff, "spot_cutoff", kind)?;
                unused(source, &l.spot_exponent, "spot_exponent", kind)?;
            }
            LightKind::Spot => {
                require(&l.position, "position")?;
                require(&l.direction, "direction")?;
            }
            LightKind::Directional => {
                require(&l.direction, "direction")?;
                unused(source, &l.position, "position", kind)?;
                unused(source, &l.attenuation, "attenuation", kind)?;
                unused(source, &l.spot_cutoff, "spot_cutoff", kind)?;
                unused(source, &l.spot_exponent, "spot_exponent", kind)?;
            }
        }
        if let Some(d) = &l.direction {
            if glam::Vec3::from(*d.get_ref()).length() < 1e-12 {
                return Err(source.error(d.span(), "direction must not be zero"));
            }
        }
        if let Some(a) = &l.attenuation {
            finite(source, a, "attenuation")?;
            if a.get_ref().iter().any(|&x| x < 0.0) || a.get_ref().iter().all(|&x| x == 0.0) {
                return Err(source.error(a.span(), "attenuation factors must be non-negative and not all zero"));
            }
        }
        if let Some(c) = &l.spot_cutoff {
            if !(0.0..=90.0).contains(c.get_ref()) {
                return Err(source.error(c.span(), format!("spot_cutoff must be 0..=90 degrees, got {}", c.get_ref())));
            }
        }
        if let Some(e) = &l.spot_exponent {
            if !(0.0..=128.0).contains(e.get_ref()) {
                return Err(source.error(e.span(), format!("spot_exponent must be 0..=128, got {}", e.get_ref())));
            }
        }
        if !(l.color.iter().chain(&l.ambient).all(|c| c.is_finite()) && l.intensity.is_finite()) {
            return Err(source.error(light.span(), "light colours and intensity must be finite"));
        }
        let technique = l.shadow.as_ref().map_or(ShadowDef::None, |s| *s.get_ref());
        if let Some(shadow) = &l.shadow {
            if technique == ShadowDef::Volume && *file.output.stencil.get_ref() == 0 {
                return Err(
                    source.error(shadow.span(), "volume shadows need a stencil buffer, but [output] has stencil = 0")
                );
            }
        }
        if let Some(options) = &l.shadow_volume {
            if technique != ShadowDef::Volume {
                return Err(source.error(options.span(), "[lights.shadow_volume] needs shadow = \"volume\""));
            }
        }
        if let Some(options) = &l.shadow_map {
            if technique != ShadowDef::Map {
                return Err(source.error(options.span(), "[lights.shadow_map] needs shadow = \"map\""));
            }
        }
        if technique == ShadowDef::Map {
            let default = ShadowMapDef {
                size: Spanned::new(0..0, 1024),
                bias: ShadowBiasDef::default(),
                filter: Spanned::new(0..0, ShadowFilterDef::default()),
                form: Spanned::new(0..0, ShadowFormDef::default()),
                fov: None,
                light_size: Spanned::new(0..0, 0.5),
            };
            let options = l.shadow_map.as_ref().map_or(&default, |m| m.get_ref());
            check_shadow_map(source, file, l.kind, options)?;
        }
    }
    Ok(())
}

fn check_shadow_map(
    source: &Source,
    file: &SceneFile,
    kind: LightKind,
    m: &ShadowMapDef,
) -> Result<(), SceneFileError> {
    let size = *m.size.get_ref();
    if size == 0 || size > MAX_SHADOW_MAP {
        return Err(source
            .error(m.size.span(), format!("shadow map size {size} is out of range: it must be 1..={MAX_SHADOW_MAP}")));
    }
    if kind == LightKind::Point && size > MAX_SHADOW_CUBE {
        return Err(source.error(
            m.size.span(),
            format!("a point light's cube map face size {size} is out of range: it must be 1..={MAX_SHADOW_CUBE}"),
        ));
    }
    let b = &m.bias;
    for (v, key) in
        [(&b.constant, "constant"), (&b.slope, "slope"), (&b.units, "units"), (&b.normal_offset, "normal_offset")]
    {
        if !v.get_ref().is_finite() {
            return Err(source.error(v.span(), format!("bias {key} must be finite, got `{}`", source.quote(v.span()))));
        }
    }
    let filter = *m.filter.get_ref();
    let form = *m.form.get_ref();
    if let ShadowFilterDef::Pcf(n) = filter {
        if !(1..=16).contains(&n) {
            return Err(source.error(m.filter.span(), format!("pcf kernel {n} is out of range: it must be 1..=16")));
        }
    }
    let program = matches!(filter, ShadowFilterDef::Pcf(_) | ShadowFilterDef::Pcss) || kind == LightKind::Point;
    if program && form != ShadowFormDef::Gated {
        return Err(source.error(
            m.form.span(),
            format!(
                "form = {} is not available with the fragment-program filters (pcf, pcss) and point lights' \
                 cube maps: they draw the gated form only (use form = \"gated\")",
                source.quote(m.form.span())
            ),
        ));
    }
    if kind == LightKind::Point && filter != ShadowFilterDef::Nearest {
        return Err(source.error(m.filter.span(), "a point light's cube map is filtered \"nearest\" only"));
    }
    if filter == ShadowFilterDef::Pcss && kind != LightKind::Spot {
        return Err(source.error(m.filter.span(), "filter = \"pcss\" needs a spot light (a perspective map)"));
    }
    let w = *m.light_size.get_ref();
    if !(w > 0.0 && w.is_finite()) {
        return Err(source.error(m.light_size.span(), format!("light_size must be positive and finite, got {w}")));
    }
    if let Some(fov) = &m.fov {
        if kind != LightKind::Spot {
            return Err(source.error(fov.span(), "`fov` of a shadow map is for spot lights"));
        }
        let f = *fov.get_ref();
        if !(f > 0.0 && f < 180.0) {
            return Err(source.error(fov.span(), format!("shadow map fov must be between 0 and 180 degrees, got {f}")));
        }
    }
    if form == ShadowFormDef::Stencil && *file.output.stencil.get_ref() == 0 {
        return Err(
            source.error(m.form.span(), "form = \"stencil\" needs a stencil buffer, but [output] has stencil = 0")
        );
    }
    Ok(())
}

/// The largest shadow map side.
const MAX_SHADOW_MAP: u32 = 8192;

/// The largest face of a point light's depth cube (six faces: 6 × 2048² × 4 bytes = 96 MiB).
const MAX_SHADOW_CUBE: u32 = 2048;

fn check_projectors(source: &Source, file: &SceneFile, resources: &Resources) -> Result<(), SceneFileError> {
    for p in &file.projectors {
        let d = p.get_ref();
        finite(source, &d.position, "projector position")?;
        finite(source, &d.target, "projector target")?;
        finite(source, &d.up, "projector up")?;
        let fov = *d.fov.get_ref();
        if !(fov > 0.0 && fov < 180.0) {
            return Err(
                source.error(d.fov.span(), format!("projector fov must be between 0 and 180 degrees, got {fov}"))
            );
        }
        let Some(&texture) = resources.texture_index.get(d.texture.get_ref()) else {
            return Err(source.error(
                d.texture.span(),
                format!(
                    "no texture named '{}' (known: {})",
                    d.texture.get_ref(),
                    names(resources.texture_index.keys())
                ),
            ));
        };
        if let Some(a) = &d.aspect {
            if !(*a.get_ref() > 0.0 && a.get_ref().is_finite()) {
                return Err(source.error(a.span(), format!("projector aspect must be positive, got {}", a.get_ref())));
            }
        }
        let (near, far) = (*d.near.get_ref(), *d.far.get_ref());
        if !(near > 0.0 && near.is_finite()) {
            return Err(source.error(d.near.span(), format!("projector near must be positive and finite, got {near}")));
        }
        if !(far > near && far.is_finite()) {
            return Err(source.error(
                d.far.span(),
                format!("projector far must be finite and greater than near ({near}), got {far}"),
            ));
        }
        let i = *d.intensity.get_ref();
        if !(i >= 0.0 && i.is_finite()) {
            return Err(source.error(d.intensity.span(), format!("projector intensity must be non-negative, got {i}")));
        }
        let size = *d.shadow_size.get_ref();
        if size == 0 || size > MAX_SHADOW_MAP {
            return Err(source.error(
                d.shadow_size.span(),
                format!("projector shadow_size {size} is out of range: it must be 1..={MAX_SHADOW_MAP}"),
            ));
        }
        let level = resources.textures[texture].level(0, 0);
        let projector = projector_of(d, level.width as f32 / level.height.max(1) as f32);
        projector.validate().map_err(|e| source.error(p.span(), e.to_string()))?;
    }
    Ok(())
}

/// The technique's projector of `d`, with `image_aspect` where `aspect` is not given.
pub(crate) fn projector_of(d: &ProjectorDef, image_aspect: f32) -> softgpu_techniques::projector::Projector {
    softgpu_techniques::projector::Projector {
        position: glam::Vec3::from(*d.position.get_ref()),
        target: glam::Vec3::from(*d.target.get_ref()),
        up: glam::Vec3::from(*d.up.get_ref()),
        fov_y_degrees: *d.fov.get_ref(),
        aspect: d.aspect.as_ref().map_or(image_aspect, |a| *a.get_ref()),
        near: *d.near.get_ref(),
        far: *d.far.get_ref(),
    }
}

fn load_texture(source: &Source, name: &str, def: &Spanned<TextureDef>) -> Result<Texture, SceneFileError> {
    let d = def.get_ref();
    let sources =
        [d.file.is_some(), d.checker.is_some(), d.bricks.is_some(), d.noise.is_some(), d.bricks_height.is_some()];
    if sources.iter().filter(|&&s| s).count() != 1 {
        return Err(source.error(
            def.span(),
            format!("texture '{name}' needs exactly one of `file`, `checker`, `bricks`, `noise`, `bricks_height`"),
        ));
    }
    let procedural_error = |e: procedural::ProceduralError| source.error(def.span(), format!("texture '{name}': {e}"));
    let max_side = (MAX_TEXELS as f64).sqrt() as u32;
    let check_size = |size: u32| {
        if size == 0 || size > max_side {
            Err(source.error(def.span(), format!("texture '{name}': size {size} is out of range 1..={max_side}")))
        } else {
            Ok(())
        }
    };
    let texture = if let Some(file) = &d.file {
        let path = source.resolve(file.get_ref());
        check_image_texels(source, file.span(), &path)?;
        image_io::load_texture(&path, ImageOptions { srgb: d.srgb, mipmaps: d.mipmaps, flip_rows: true })
            .map_err(|e| source.error(file.span(), e.to_string()))?
    } else if let Some(c) = d.checker {
        check_size(c.size)?;
        procedural::checker(c.size, c.squares, c.colors[0], c.colors[1]).map_err(procedural_error)?
    } else if let Some(b) = d.bricks {
        check_size(b.size)?;
        procedural::bricks(b.size, b.rows, b.columns, b.mortar, b.color, b.mortar_color).map_err(procedural_error)?
    } else if let Some(b) = d.bricks_height {
        check_size(b.size)?;
        procedural::bricks_height(b.size, b.rows, b.columns, b.mortar, b.mortar / 2.0).map_err(procedural_error)?
    } else if let Some(n) = d.noise {
        check_size(n.size)?;
        procedural::noise_height(n.size, n.octaves, n.seed, n.frequency).map_err(procedural_error)?
    } else {
        unreachable!("exactly one source was checked")
    };
    match &d.normal_map {
        Some(strength) if !strength.get_ref().is_finite() => {
            Err(source
                .error(strength.span(), format!("normal_map strength must be finite, got {}", strength.get_ref())))
        }
        Some(strength) => procedural::normal_map_from_height(&texture, *strength.get_ref()).map_err(procedural_error),
        None => Ok(texture),
    }
}

/// An error if the image at `path` (read from its header only) has more than [`MAX_TEXELS`].
fn check_image_texels(source: &Source, span: Range<usize>, path: &std::path::Path) -> Result<(), SceneFileError> {
    let Ok((w, h)) = image::ImageReader::open(path)
        .and_then(|r| r.with_guessed_format())
        .map_err(|_| ())
        .and_then(|r| r.into_dimensions().map_err(|_| ()))
    else {
        return Ok(()); // unreadable: the loader reports why
    };
    if w as u64 * h as u64 > MAX_TEXELS {
        return Err(source.error(
            span,
            format!("{}: {w}x{h} is more than the {MAX_TEXELS} texels a scene texture may have", path.display()),
        ));
    }
    Ok(())
}

fn load_environment(source: &Source, env: &Spanned<EnvironmentDef>) -> Result<Texture, SceneFileError> {
    let e = env.get_ref();
    let count = [e.faces.is_some(), e.cross.is_some(), e.equirect.is_some(), e.dynamic.is_some()];
    if count.iter().filter(|&&s| s).count() != 1 {
        return Err(
            source.error(env.span(), "[environment] needs exactly one of `faces`, `cross`, `equirect`, `dynamic`")
        );
    }
    let options = ImageOptions { srgb: e.srgb, mipmaps: true, flip_rows: false };
    if !(e.exposure.is_finite() && e.exposure >= 0.0) {
        return Err(source.error(env.span(), format!("exposure must be finite and non-negative, got {}", e.exposure)));
    }
    let cube_face = |size: u32, what: &str| {
        if size == 0 || size > MAX_CUBE_FACE {
            Err(source.error(env.span(), format!("{what} {size} is out of range 1..={MAX_CUBE_FACE}")))
        } else {
            Ok(())
        }
    };
    let texture = if let Some(faces) = &e.faces {
        if faces.get_ref().len() != 6 {
            return Err(source.error(
                faces.span(),
                format!("`faces` needs six images (+X, -X, +Y, -Y, +Z, -Z), got {}", faces.get_ref().len()),
            ));
        }
        let paths: Vec<_> = faces.get_ref().iter().map(|f| source.resolve(f.get_ref())).collect();
        for (face, path) in faces.get_ref().iter().zip(&paths) {
            check_image_texels(source, face.span(), path)?;
        }
        let refs: [&std::path::Path; 6] = std::array::from_fn(|i| paths[i].as_path());
        environment::cube_from_faces(refs, options).map_err(|err| {
            let span = faces
                .get_ref()
                .iter()
                .zip(&paths)
                .find(|(_, p)| err.to_string().contains(&p.display().to_string()))
                .map_or(faces.span(), |(f, _)| f.span());
            source.error(span, err.to_string())
        })?
    } else if let Some(cross) = &e.cross {
        check_image_texels(source, cross.span(), &source.resolve(cross.get_ref()))?;
        environment::cube_from_cross(&source.resolve(cross.get_ref()), options)
            .map_err(|err| source.error(cross.span(), err.to_string()))?
    } else if let Some(equirect) = &e.equirect {
        cube_face(e.face_size, "face_size")?;
        check_image_texels(source, equirect.span(), &source.resolve(equirect.get_ref()))?;
        environment::cube_from_equirect(&source.resolve(equirect.get_ref()), e.face_size, options)
            .map_err(|err| source.error(equirect.span(), err.to_string()))?
    } else {
        let d = e.dynamic.expect("the one source");
        cube_face(d.size, "dynamic environment size")?;
        if !d.position.iter().all(|c| c.is_finite()) {
            return Err(source.error(env.span(), "the dynamic environment's position must be finite"));
        }
        return Texture::new(TextureTarget::Cube, TextureFormat::Rgba8, d.size, d.size, 1)
            .map_err(|err| source.error(env.span(), err.to_string()));
    };
    let float = texture.format() == TextureFormat::Rgba32F;
    let tone_map = e.tone_map.unwrap_or(float);
    if e.exposure == 1.0 && !tone_map {
        return Ok(texture);
    }
    display_mapped(&texture, e.exposure, tone_map).map_err(|err| source.error(env.span(), err))
}

/// The cube with every texel scaled by `exposure` and, with `tone_map`, mapped by c / (1 + c), as
/// RGBA8 with mipmaps: an HDR environment shown on an 8-bit target.
fn display_mapped(cube: &Texture, exposure: f32, tone_map: bool) -> Result<Texture, String> {
    let size = cube.level(0, 0).width;
    let mut out = Texture::new(TextureTarget::Cube, TextureFormat::Rgba8, size, size, 1).map_err(|e| e.to_string())?;
    for face in 0..6 {
        let level = cube.level(face, 0);
        let texels: Vec<[f32; 4]> = (0..size * size)
            .map(|i| {
                let t = level.texel(i % size, i / size, 0);
                let map = |c: f32| {
                    let c = (c * exposure).max(0.0);
                    if tone_map {
                        c / (1.0 + c)
                    } else {
                        c
                    }
                };
                [map(t[0]), map(t[1]), map(t[2]), t[3]]
            })
            .collect();
        out.upload_face(face as u32, 0, &texels).map_err(|e| e.to_string())?;
    }
    out.generate_mipmaps(false);
    Ok(out)
}

fn check_materials(source: &Source, file: &SceneFile, resources: &Resources) -> Result<(), SceneFileError> {
    let texture = |t: &Option<TextureUse>| match t {
        Some(t) if !resources.texture_index.contains_key(t.name.get_ref()) => Err(source.error(
            t.name.span(),
            format!("no texture named '{}' (known: {})", t.name.get_ref(), names(resources.texture_index.keys())),
        )),
        _ => Ok(()),
    };
    let shininess = |s: &f32, span: Range<usize>| {
        if (0.0..=128.0).contains(s) {
            Ok(())
        } else {
            Err(source.error(span, format!("shininess must be 0..=128, got {s}")))
        }
    };
    let finite_strength = |v: &Spanned<f32>, key: &str| {
        if v.get_ref().is_finite() {
            Ok(())
        } else {
            Err(source.error(v.span(), format!("{key} must be finite, got `{}`", source.quote(v.span()))))
        }
    };
    for (name, def) in &file.materials {
        let needs_light = |name: &str| {
            if file.lights.is_empty() {
                Err(source
                    .error(def.span(), format!("material '{name}' is lit by the first light, but the scene has none")))
            } else {
                Ok(())
            }
        };
        // The fixed-function multipass techniques draw in the first pass only, lit by its first
        // light: one without volume shadows.
        let needs_unshadowed_light = |name: &str| {
            let unshadowed = file
                .lights
                .iter()
                .any(|l| l.get_ref().shadow.as_ref().map_or(ShadowDef::None, |s| *s.get_ref()) == ShadowDef::None);
            if unshadowed {
                Ok(())
            } else {
                Err(source.error(
                    def.span(),
                    format!(
                        "material '{name}' is lit by the first light without volume or map shadows (its passes are \
                         not repeated per shadowing light), but the scene has none"
                    ),
                ))
            }
        };
        let finite_values = |name: &str, values: Vec<f32>| {
            if values.iter().all(|v| v.is_finite()) {
                Ok(())
            } else {
                Err(source.error(def.span(), format!("material '{name}': colours must be finite")))
            }
        };
        match def.get_ref() {
            MaterialDef::Unlit(u) => texture(&u.texture)?,
            MaterialDef::Lit(l) => {
                texture(&l.texture)?;
                if let Some(s) = &l.shininess {
                    if !(0.0..=128.0).contains(s.get_ref()) {
                        return Err(source.error(s.span(), format!("shininess must be 0..=128, got {}", s.get_ref())));
                    }
                }
            }
            MaterialDef::Bump(b) => {
                texture(&Some(TextureUse { name: b.normal_map.name.clone(), sampler: None }))?;
                if !(0.0..=128.0).contains(b.shininess.get_ref()) {
                    return Err(source.error(
                        b.shininess.span(),
                        format!("shininess must be 0..=128, got {}", b.shininess.get_ref()),
                    ));
                }
                if file.lights.is_empty() {
                    return Err(source.error(def.span(), format!("bump material '{name}' needs a light")));
                }
                if *b.space.get_ref() != SpaceDef::Tangent && !b.local_viewer {
                    return Err(source.error(
                        b.space.span(),
                        format!(
                            "bump material '{name}': space = \"{}\" lights with a local viewer; remove `local_viewer = false` or use space = \"tangent\"",
                            source.quote(b.space.span()).trim_matches('"')
                        ),
                    ));
                }
                let values = b.albedo.iter().chain(&b.specular).chain([&b.ambient]);
                if !values.into_iter().all(|v| v.is_finite()) {
                    return Err(source.error(def.span(), format!("bump material '{name}': colours must be finite")));
                }
            }
            MaterialDef::BlinnPhong(b) => {
                shininess(b.shininess.get_ref(), b.shininess.span())?;
                needs_light(name)?;
                finite_values(name, [b.albedo, b.specular, [b.ambient; 3]].concat())?;
            }
            MaterialDef::Emboss(e) => {
                texture(&Some(TextureUse { name: e.height.name.clone(), sampler: None }))?;
                texture(&e.texture)?;
                finite_strength(&e.strength, "strength")?;
                needs_unshadowed_light(name)?;
                finite_values(name, e.color.to_vec())?;
            }
            MaterialDef::DerivativeMap(d) => {
                texture(&Some(TextureUse { name: d.height.name.clone(), sampler: None }))?;
                finite_strength(&d.bump_height, "bump_height")?;
                shininess(d.shininess.get_ref(), d.shininess.span())?;
                needs_light(name)?;
                finite_values(name, [d.albedo, d.specular, [d.ambient; 3]].concat())?;
            }
            MaterialDef::NormalIndex(n) => {
                texture(&Some(TextureUse { name: n.height.name.clone(), sampler: None }))?;
                texture(&n.texture)?;
                finite_strength(&n.strength, "strength")?;
                needs_unshadowed_light(name)?;
                finite_values(name, n.color.to_vec())?;
            }
            MaterialDef::ReflectiveBump(r) => {
                texture(&Some(TextureUse { name: r.normal_map.name.clone(), sampler: None }))?;
                if file.environment.is_none() {
                    return Err(source.error(
                        def.span(),
                        format!("material '{name}' reflects the environment, but the scene has no [environment]"),
                    ));
                }
                let dynamic = file.environment.as_ref().is_some_and(|e| e.get_ref().dynamic.is_some());
                if dynamic && *r.form.get_ref() == ReflectiveBumpForm::Program {
                    return Err(source.error(
                        def.span(),
                        format!(
                            "material '{name}': reflective_bump with form = \"program\" reads the cube when the \
                             frame is built, before a dynamic environment is rendered into it; use a cube from \
                             images, or form = \"texture_shader\" on a plane"
                        ),
                    ));
                }
            }
            MaterialDef::ShadeFirst(f) => check_shade_first(source, file, name, def.span(), f)?,
            MaterialDef::Reflect(r) => {
                if file.environment.is_none() {
                    return Err(source.error(
                        def.span(),
                        format!("material '{name}' reflects the environment, but the scene has no [environment]"),
                    ));
                }
                if !(0.0..=1.0).contains(r.reflectivity.get_ref()) {
                    return Err(source.error(
                        r.reflectivity.span(),
                        format!("reflectivity must be 0..=1, got {}", r.reflectivity.get_ref()),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// The shaded texture's largest side.
const MAX_SHADE_FIRST_TEXTURE: u32 = 4096;

/// The most cells (2^levels[0] · 2^levels[1]) a shade-first tessellation may reach.
const MAX_SHADE_FIRST_LEVELS: u32 = 20;

fn check_shade_first(
    source: &Source,
    file: &SceneFile,
    name: &str,
    span: Range<usize>,
    f: &ShadeFirstDef,
) -> Result<(), SceneFileError> {
    let [tw, th] = *f.texture_size.get_ref();
    if !(1..=MAX_SHADE_FIRST_TEXTURE).contains(&tw) || !(1..=MAX_SHADE_FIRST_TEXTURE).contains(&th) {
        return Err(source.error(
            f.texture_size.span(),
            format!(
                "material '{name}': shade_first texture_size {tw}x{th} is out of range: each side must be \
                 1..={MAX_SHADE_FIRST_TEXTURE}"
            ),
        ));
    }
    let edge = *f.max_edge_pixels.get_ref();
    if !(edge > 0.0 && edge.is_finite()) {
        return Err(source.error(
            f.max_edge_pixels.span(),
            format!("material '{name}': max_edge_pixels must be a positive, finite number of pixels, got {edge}"),
        ));
    }
    let max = softgpu_techniques::shade_first::MAX_LEVEL;
    for (levels, key) in [(&f.levels, "levels"), (&f.min_levels, "min_levels")] {
        let [lu, lv] = *levels.get_ref();
        if lu > max || lv > max || lu + lv > MAX_SHADE_FIRST_LEVELS {
            return Err(source.error(
                levels.span(),
                format!(
                    "material '{name}': {key} [{lu}, {lv}] is out of range: each 0..={max}, together at most \
                     {MAX_SHADE_FIRST_LEVELS} (2^{MAX_SHADE_FIRST_LEVELS} cells)"
                ),
            ));
        }
    }
    let s = *f.shininess.get_ref();
    if !(0.0..=128.0).contains(&s) {
        return Err(source.error(f.shininess.span(), format!("shininess must be 0..=128, got {s}")));
    }
    let values = f.albedo.iter().flatten().chain(&f.pattern).chain([&f.ambient, &f.specular]);
    if !values.into_iter().all(|v| v.is_finite()) {
        return Err(source.error(span, format!("material '{name}': colours and pattern must be finite")));
    }
    match file.lights.first().map(|l| l.get_ref()) {
        Some(l)
            if l.kind == LightKind::Point
                && l.shadow.as_ref().map_or(ShadowDef::None, |s| *s.get_ref()) == ShadowDef::None =>
        {
            Ok(())
        }
        _ => Err(source.error(
            span,
            format!(
                "material '{name}' (shade_first) is lit by the scene's first light, which must be a point light \
                 without shadows"
            ),
        )),
    }
}

fn mesh_kind(mesh: &MeshDef) -> &'static str {
    match mesh {
        MeshDef::Plane(_) => "plane",
        MeshDef::Cube(_) => "cube",
        MeshDef::Sphere(_) => "sphere",
        MeshDef::Torus(_) => "torus",
        MeshDef::Cylinder(_) => "cylinder",
        MeshDef::Teapot(_) => "teapot",
        MeshDef::File(_) => "model file",
    }
}

fn names<'a>(it: impl Iterator<Item = &'a String>) -> String {
    let v: Vec<&str> = it.map(String::as_str).collect();
    if v.is_empty() {
        "none".to_string()
    } else {
        v.join(", ")
    }
}

fn segments(source: &Source, span: Range<usize>, what: &str, n: u32, min: u32) -> Result<(), SceneFileError> {
    if n < min || n > MAX_SEGMENTS {
        return Err(source.error(span, format!("{what} must be {min}..={MAX_SEGMENTS}, got {n}")));
    }
    Ok(())
}

fn positive(source: &Source, span: Range<usize>, what: &str, v: f32) -> Result<(), SceneFileError> {
    if !(v.is_finite() && v > 0.0) {
        return Err(source.error(span, format!("{what} must be positive and finite, got {v}")));
    }
    Ok(())
}

fn load_object(
    source: &Source,
    file: &SceneFile,
    resources: &mut Resources,
    index: usize,
    object: &Spanned<ObjectDef>,
    casts_volumes: bool,
) -> Result<ObjectResource, SceneFileError> {
    let o = object.get_ref();
    let name = o.name.clone().unwrap_or_else(|| format!("objects[{index}]"));
    for (v, what) in [(&o.translate, "translate"), (&o.rotate, "rotate"), (&o.spin, "spin")] {
        if let Some(v) = v {
            finite(source, v, what)?;
        }
    }
    if let Some(scale) = &o.scale {
        let axes = match *scale.get_ref() {
            ScaleDef::Uniform(s) => [s; 3],
            ScaleDef::Axes(a) => a,
        };
        if !axes.iter().all(|s| s.is_finite() && *s != 0.0) {
            return Err(source.error(
                scale.span(),
                format!("scale must be finite and non-zero, got `{}`", source.quote(scale.span())),
            ));
        }
    }
    if let Some(m) = &o.material {
        if !file.materials.contains_key(m.get_ref()) {
            return Err(source.error(
                m.span(),
                format!("no material named '{}' (known: {})", m.get_ref(), names(file.materials.keys())),
            ));
        }
    }
    let material = o.material.as_ref().map_or(PartMaterial::Default, |m| PartMaterial::Named(m.get_ref().clone()));
    let span = object.span();
    let n = |v: u32| v as u64;
    let triangles = match &o.mesh {
        MeshDef::Plane(p) => 2 * n(p.segments).pow(2),
        MeshDef::Cube(_) => 12,
        MeshDef::Sphere(s) => 2 * n(s.slices) * n(s.stacks),
        MeshDef::Torus(t) => 2 * n(t.segments) * n(t.tube_segments),
        MeshDef::Cylinder(c) => 4 * n(c.segments),
        MeshDef::Teapot(t) => 64 * n(t.subdivisions).pow(2),
        MeshDef::File(_) => 0,
    };
    if triangles > MAX_MESH_TRIANGLES {
        return Err(source.error(
            span.clone(),
            format!(
                "object '{name}' would have {triangles} triangles; a procedural mesh may have at most {MAX_MESH_TRIANGLES}"
            ),
        ));
    }
    let procedural = |mesh: TriangleMesh| vec![Part { mesh, material: material.clone() }];
    let parts = match &o.mesh {
        MeshDef::Plane(p) => {
            positive(source, span.clone(), "plane size", p.size[0].min(p.size[1]))?;
            segments(source, span.clone(), "plane segments", p.segments, 1)?;
            procedural(mesh_tools::plane(p.size[0], p.size[1], p.segments))
        }
        MeshDef::Cube(c) => {
            positive(source, span.clone(), "cube size", c.size)?;
            procedural(mesh_tools::cube(c.size))
        }
        MeshDef::Sphere(s) => {
            positive(source, span.clone(), "sphere radius", s.radius)?;
            segments(source, span.clone(), "sphere slices", s.slices, 3)?;
            segments(source, span.clone(), "sphere stacks", s.stacks, 2)?;
            procedural(mesh_tools::uv_sphere(s.radius, s.slices, s.stacks))
        }
        MeshDef::Torus(t) => {
            positive(source, span.clone(), "torus major_radius", t.major_radius)?;
            positive(source, span.clone(), "torus minor_radius", t.minor_radius)?;
            segments(source, span.clone(), "torus segments", t.segments, 3)?;
            segments(source, span.clone(), "torus tube_segments", t.tube_segments, 3)?;
            procedural(mesh_tools::torus_seamed(t.major_radius, t.minor_radius, t.segments, t.tube_segments, 1.0, 1.0))
        }
        MeshDef::Cylinder(c) => {
            positive(source, span.clone(), "cylinder radius", c.radius)?;
            positive(source, span.clone(), "cylinder height", c.height)?;
            segments(source, span.clone(), "cylinder segments", c.segments, 3)?;
            procedural(mesh_tools::cylinder(c.radius, c.height, c.segments))
        }
        MeshDef::Teapot(t) => {
            positive(source, span.clone(), "teapot size", t.size)?;
            segments(source, span.clone(), "teapot subdivisions", t.subdivisions, 1)?;
            procedural(mesh_tools::teapot(t.size, t.subdivisions))
        }
        MeshDef::File(f) => load_model(source, resources, f, &o.material)?,
    };
    let mut parts = parts;
    let named = |part: &Part| match &part.material {
        PartMaterial::Named(n) => file.materials.get(n).map(|m| m.get_ref()),
        _ => None,
    };
    for part in &mut parts {
        let material = named(part);
        // Materials that read a tangent-space map need texture coordinates; those whose
        // programs read the tangent attribute also need tangents.
        let needs_tangents = matches!(material, Some(MaterialDef::Bump(_) | MaterialDef::ReflectiveBump(_)));
        let needs_texcoords = needs_tangents
            || matches!(
                material,
                Some(MaterialDef::Emboss(_) | MaterialDef::DerivativeMap(_) | MaterialDef::NormalIndex(_))
            );
        if needs_texcoords && part.mesh.texcoords.is_empty() {
            return Err(source.error(
                span.clone(),
                format!("object '{name}' has a bump material but its mesh has no texture coordinates"),
            ));
        }
        if let (Some(MaterialDef::ShadeFirst(_)), Some(m)) = (material, &o.material) {
            if !matches!(o.mesh, MeshDef::Torus(_)) {
                return Err(source.error(
                    m.span(),
                    format!(
                        "object '{name}': material '{}' is shade_first, which shades a parametric surface in its \
                         (u, v) domain: only mesh.torus objects can use it, not a {}",
                        m.get_ref(),
                        mesh_kind(&o.mesh)
                    ),
                ));
            }
        }
        if let Some(MaterialDef::ReflectiveBump(r)) = material {
            if *r.form.get_ref() == ReflectiveBumpForm::TextureShader && !matches!(o.mesh, MeshDef::Plane(_)) {
                return Err(source.error(
                    r.form.span(),
                    format!(
                        "object '{name}': reflective_bump with form = \"texture_shader\" needs a constant tangent \
                         frame, so only a plane mesh; use form = \"program\" on other meshes"
                    ),
                ));
            }
        }
        if needs_tangents && part.mesh.tangents.is_none() {
            mesh_tools::generate_tangents(&mut part.mesh)
                .map_err(|e| source.error(span.clone(), format!("object '{name}': tangents: {e}")))?;
        }
    }
    let volume_caster = casts_volumes && o.cast_shadows;
    let caster = if volume_caster {
        let mut all = TriangleMesh::default();
        for p in &parts {
            let base = all.positions.len() as u32;
            all.positions.extend(&p.mesh.positions);
            all.indices.extend(p.mesh.indices.iter().map(|i| i + base));
        }
        let (positions, indices) = mesh_tools::weld_positions(&all);
        if o.open_edges == OpenEdgesDef::Error {
            let adjacency = mesh_tools::build_adjacency(&positions, &indices)
                .map_err(|e| source.error(span.clone(), format!("object '{name}': {e}")))?;
            adjacency.require_closed(&name).map_err(|e| {
                source.error(
                    span.clone(),
                    format!(
                        "{e}; it casts a volume shadow, which needs a closed mesh \
                         (set `open_edges = \"silhouette\"` to count open edges as silhouettes, or `cast_shadows = false`)"
                    ),
                )
            })?;
        }
        Some((positions, indices))
    } else {
        None
    };
    Ok(ObjectResource { name, parts, caster })
}

fn load_model(
    source: &Source,
    resources: &mut Resources,
    file: &Spanned<String>,
    material: &Option<Spanned<String>>,
) -> Result<Vec<Part>, SceneFileError> {
    let path = source.resolve(file.get_ref());
    let at = |message: String| source.error(file.span(), message);
    if !path.exists() {
        return Err(at(format!("model file '{}' not found (tried {})", file.get_ref(), path.display())));
    }
    let extension = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let named = material.as_ref().map(|m| PartMaterial::Named(m.get_ref().clone()));
    match extension.as_str() {
        "gltf" | "glb" => {
            let scene = crate::gltf_import::load(&path).map_err(|e| at(e.to_string()))?;
            let mut image_texture: BTreeMap<usize, usize> = BTreeMap::new();
            let mut parts = Vec::new();
            for p in &scene.meshes {
                let world = p.to_world_triangles();
                let m = p.material.and_then(|m| scene.materials.get(m));
                let part_material = match &named {
                    Some(n) => n.clone(),
                    None => {
                        let texture = m.and_then(|m| m.base_color.as_ref()).filter(|r| r.texcoord == 0).and_then(|r| {
                            let texture = scene.texture(r)?;
                            let index = *image_texture.entry(r.image).or_insert_with(|| {
                                resources.textures.push(crate::model::display_referred(texture));
                                resources.textures.len() - 1
                            });
                            Some((index, r.sampler))
                        });
                        PartMaterial::Model {
                            color: m.map_or([1.0; 4], |m| m.base_color_factor),
                            texture,
                            double_sided: m.is_some_and(|m| m.double_sided),
                        }
                    }
                };
                let texcoords = p
                    .texcoords0
                    .as_ref()
                    .map(|t| t.iter().map(|&uv| crate::gltf_import::gl_texcoord(uv)).collect())
                    .unwrap_or_default();
                let mesh = TriangleMesh {
                    positions: world.positions,
                    normals: world.normals,
                    texcoords,
                    tangents: world.tangents,
                    indices: world.indices,
                };
                parts.push(Part { mesh, material: part_material });
            }
            Ok(parts)
        }
        "obj" => {
            let obj = crate::obj::load(&path).map_err(|e| at(e.to_string()))?;
            let mut mesh = TriangleMesh {
                positions: obj.positions,
                normals: obj.normals.unwrap_or_default(),
                texcoords: obj.texcoords.unwrap_or_default(),
                tangents: None,
                indices: obj.indices,
            };
            if mesh.normals.is_empty() {
                mesh.normals = crate::model::flat_normals(&mesh.positions, &mesh.indices);
            }
            Ok(vec![Part { mesh, material: named.unwrap_or(PartMaterial::Default) }])
        }
        other => {
            Err(at(format!("'{}': unknown model format '.{other}' (expected .gltf, .glb or .obj)", file.get_ref())))
        }
    }
}

fn check_passes(source: &Source, file: &SceneFile, resources: &Resources) -> Result<(), SceneFileError> {
    let light_names: Vec<String> = file.lights.iter().filter_map(|l| l.get_ref().name.clone()).collect();
    for pass in &file.passes {
        let p = pass.get_ref();
        for o in p.objects.iter().flatten() {
            if resources.object(o.get_ref()).is_none() {
                let known = names(resources.objects.iter().map(|o| &o.name));
                return Err(source.error(o.span(), format!("no object named '{}' (known: {known})", o.get_ref())));
            }
        }
        for l in p.lights.iter().flatten().chain(&p.light) {
            if !light_names.contains(l.get_ref()) {
                return Err(source.error(
                    l.span(),
                    format!("no light named '{}' (known: {})", l.get_ref(), names(light_names.iter())),
                ));
            }
        }
        if p.draw == PassGeometry::ShadowVolumes {
            match &p.light {
                None => {
                    return Err(source
                        .error(pass.span(), format!("pass '{}' draws shadow volumes but names no `light`", p.name)))
                }
                Some(_) if !resources.objects.iter().any(|o| o.caster.is_some()) => {
                    return Err(source.error(
                        pass.span(),
                        format!("pass '{}' draws shadow volumes, but no light has shadow = \"volume\"", p.name),
                    ))
                }
                _ => {}
            }
        }
        if p.units.len() > softgpu::MAX_TEXTURE_UNITS {
            return Err(source.error(
                pass.span(),
                format!(
                    "pass '{}' uses {} texture units; at most {}",
                    p.name,
                    p.units.len(),
                    softgpu::MAX_TEXTURE_UNITS
                ),
            ));
        }
        for unit in &p.units {
            let t = unit.texture.get_ref();
            let known =
                t == "environment" && resources.environment.is_some() || resources.texture_index.contains_key(t);
            if !known {
                let mut all: Vec<String> = resources.texture_index.keys().cloned().collect();
                if resources.environment.is_some() {
                    all.push("environment".into());
                }
                return Err(
                    source.error(unit.texture.span(), format!("no texture named '{t}' (known: {})", names(all.iter())))
                );
            }
            if unit.coords > 1 {
                return Err(source.error(
                    unit.texture.span(),
                    format!(
                        "coords must be 0 (the mesh's texture coordinates) or 1 (its tangents), got {}",
                        unit.coords
                    ),
                ));
            }
            match &unit.matrix {
                Some(TextureMatrixDef::Named(n)) if n != "world_from_eye" => {
                    return Err(source.error(
                        unit.texture.span(),
                        format!("unknown texture matrix '{n}': give 16 numbers or \"world_from_eye\""),
                    ));
                }
                Some(TextureMatrixDef::Matrix(m)) if !m.iter().all(|x| x.is_finite()) => {
                    return Err(source.error(unit.texture.span(), "the texture matrix must be finite"));
                }
                _ => {}
            }
        }
    }
    Ok(())
}
