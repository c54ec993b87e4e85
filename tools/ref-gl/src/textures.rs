//! Texturing through GL's fixed-function pipeline: the texture objects of a case (created once,
//! deleted after it) and, per draw, each unit's binding, sampler parameters, environment, texture
//! coordinate generation and texture matrix.

use softgpu::{
    AlphaOperand, CombineFunction, CombineSource, CombineState, DepthTextureMode, MagFilter, MinFilter, RgbOperand,
    SamplerState, TexCoordUnit, TexEnv, TexEnvMode, TexGen, TextureFormat, TextureShader, TextureTarget, WrapMode,
};
use softgpu_cases::{Case, CaseCommand, CaseDraw, CaseTexture};

use crate::exec::{check, compare};
use crate::gl::{self, GLenum, GLint, GLsizei, GLuint, Gl};
use crate::RefGlError;

/// Texture units ref-gl drives: softgpu's [`softgpu::MAX_TEXTURE_UNITS`], or fewer where GL has
/// fewer fixed-function units or coordinate sets.
pub(crate) fn unit_count(gl: &Gl) -> usize {
    let (mut units, mut coords) = (0, 0);
    // SAFETY: the context is current; the pointers are to locals.
    unsafe {
        gl.get_integerv(gl::MAX_TEXTURE_UNITS, &mut units);
        gl.get_integerv(gl::MAX_TEXTURE_COORDS, &mut coords);
    }
    (units.min(coords).max(0) as usize).min(softgpu::MAX_TEXTURE_UNITS)
}

/// True when GL has EXT_texture_filter_anisotropic (or its core form).
pub(crate) fn has_anisotropy(gl: &Gl) -> bool {
    // SAFETY: the context is current (a compatibility context, where GL_EXTENSIONS is valid).
    let extensions = unsafe { gl.string(gl::EXTENSIONS) };
    extensions
        .split_ascii_whitespace()
        .any(|e| e == "GL_EXT_texture_filter_anisotropic" || e == "GL_ARB_texture_filter_anisotropic")
}

/// GL's limits as far as texturing needs them, queried once per run.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Limits {
    /// Units set up (and reset) on every draw.
    pub(crate) units: usize,
    /// Whether TEXTURE_MAX_ANISOTROPY_EXT may be set.
    pub(crate) anisotropy: bool,
}

impl Limits {
    pub(crate) fn query(gl: &Gl) -> Limits {
        Limits { units: unit_count(gl), anisotropy: has_anisotropy(gl) }
    }
}

/// The GL internal format of a softgpu texture format.
fn internal_format(format: TextureFormat) -> Option<GLenum> {
    use TextureFormat::*;
    Some(match format {
        Rgba8 => gl::RGBA8,
        Rgb8 => gl::RGB8,
        Luminance8 => gl::LUMINANCE8,
        LuminanceAlpha8 => gl::LUMINANCE8_ALPHA8,
        Alpha8 => gl::ALPHA8,
        Intensity8 => gl::INTENSITY8,
        Srgb8Alpha8 => gl::SRGB8_ALPHA8,
        R16 => gl::R16,
        Rg16 => gl::RG16,
        Rg16Snorm => gl::RG16_SNORM,
        Rgba16F => gl::RGBA16F,
        R32F => gl::R32F,
        Rgba32F => gl::RGBA32F,
        Depth16 => gl::DEPTH_COMPONENT16,
        Depth24 => gl::DEPTH_COMPONENT24,
        Depth32F => gl::DEPTH_COMPONENT32F,
        Index16 => return None,
    })
}

fn bind_target(target: TextureTarget) -> GLenum {
    match target {
        TextureTarget::D1 => gl::TEXTURE_1D,
        TextureTarget::D2 => gl::TEXTURE_2D,
        TextureTarget::D3 => gl::TEXTURE_3D,
        TextureTarget::Cube => gl::TEXTURE_CUBE_MAP,
    }
}

/// Level-0 size as the target uses it (softgpu's `Texture::new`: 1D ignores height and depth,
/// 2D and cube maps ignore depth).
fn level0_size(t: &CaseTexture) -> (u32, u32, u32) {
    match t.target {
        TextureTarget::D1 => (t.width, 1, 1),
        TextureTarget::D2 | TextureTarget::Cube => (t.width, t.height, 1),
        TextureTarget::D3 => (t.width, t.height, t.depth),
    }
}

/// Size of `level` (3.8.8: each side halves, at least 1).
fn level_size(t: &CaseTexture, level: u32) -> (u32, u32, u32) {
    let (w, h, d) = level0_size(t);
    let half = |n: u32| n.checked_shr(level).unwrap_or(0).max(1);
    (half(w), half(h), half(d))
}

/// Rejects textures and texture units GL cannot run faithfully (or at all), before any GL state
/// is touched: what softgpu rejects (sizes, faces, levels, lengths) is invalid; what GL cannot
/// express is unsupported.
pub(crate) fn validate(case: &Case, limits: Limits) -> Result<(), RefGlError> {
    for (index, t) in case.textures.iter().enumerate() {
        let invalid = |what: String| RefGlError::InvalidCase(format!("texture {index}: {what}"));
        if internal_format(t.format).is_none() {
            return Err(RefGlError::Unsupported(format!(
                "texture {index}: format {:?} (GL has no unnormalized 16-bit index texture for fixed-function \
                 texturing)",
                t.format
            )));
        }
        if t.format.is_depth() && t.target == TextureTarget::D3 {
            return Err(RefGlError::Unsupported(format!(
                "texture {index}: {} on a 3D texture (glTexImage3D gives GL_INVALID_OPERATION: depth textures are \
                 1D, 2D or cube maps)",
                format_name(t.format)
            )));
        }
        let (w, h, d) = level0_size(t);
        let max = softgpu::texture::MAX_TEXTURE_SIZE;
        if [w, h, d].iter().any(|&n| n == 0 || n > max) {
            return Err(invalid(format!("size {w}x{h}x{d} outside 1..={max}")));
        }
        if t.target == TextureTarget::Cube && w != h {
            return Err(invalid(format!("cube faces must be square, not {w}x{h}")));
        }
        let levels = softgpu::texture::level_count(w, h, d);
        let faces = if t.target == TextureTarget::Cube { 6 } else { 1 };
        for image in &t.images {
            if image.face >= faces {
                return Err(invalid(format!("face {} of a {:?} texture", image.face, t.target)));
            }
            if image.level >= levels {
                return Err(invalid(format!("level {} beyond the {levels} levels of the chain", image.level)));
            }
            let (lw, lh, ld) = level_size(t, image.level);
            let expected = lw as u64 * lh as u64 * ld as u64;
            if image.texels.len() as u64 != expected {
                return Err(invalid(format!(
                    "level {} face {}: {} texels given, {expected} expected",
                    image.level,
                    image.face,
                    image.texels.len()
                )));
            }
        }
    }
    for (index, command) in case.commands.iter().enumerate() {
        let CaseCommand::Draw(draw) = command else {
            continue;
        };
        validate_draw(case, draw, limits).map_err(|e| match e {
            RefGlError::InvalidCase(what) => RefGlError::InvalidCase(format!("command {index} (draw): {what}")),
            RefGlError::Unsupported(what) => RefGlError::Unsupported(format!("command {index} (draw): {what}")),
            other => other,
        })?;
    }
    Ok(())
}

fn validate_draw(case: &Case, draw: &CaseDraw, limits: Limits) -> Result<(), RefGlError> {
    if draw.texture_units.len() > limits.units {
        return Err(RefGlError::Unsupported(format!(
            "{} texture units, GL (and softgpu) have {}",
            draw.texture_units.len(),
            limits.units
        )));
    }
    for (i, unit) in draw.texture_units.iter().enumerate() {
        let unsupported = |what: String| RefGlError::Unsupported(format!("texture unit {i}: {what}"));
        if let Some(t) = unit.texture {
            if t >= case.textures.len() {
                return Err(RefGlError::InvalidCase(format!(
                    "texture unit {i}: texture {t} of {}",
                    case.textures.len()
                )));
            }
            // The sampler state lives in the texture object: two units sharing a texture in one
            // draw must sample it alike.
            if let Some((j, _)) = draw.texture_units[..i]
                .iter()
                .enumerate()
                .find(|(_, other)| other.texture == Some(t) && other.sampler != unit.sampler)
            {
                return Err(unsupported(format!(
                    "texture {t} is also bound to unit {j} with other sampler state (GL keeps it in the texture \
                     object)"
                )));
            }
        }
        if unit.shader != TextureShader::Standard {
            return Err(unsupported(format!(
                "texture shader {:?} (GL's fixed-function pipeline has no dependent texture stage)",
                unit.shader
            )));
        }
        if unit.sampler.max_anisotropy != 1.0 && !limits.anisotropy {
            return Err(unsupported("max anisotropy without GL_EXT_texture_filter_anisotropic".into()));
        }
        if let TexEnvMode::Combine(combine) = unit.env.mode {
            if matches!(combine.alpha, CombineFunction::Dot3Rgb | CombineFunction::Dot3Rgba) {
                return Err(unsupported(format!(
                    "COMBINE_ALPHA {:?} (GL_INVALID_ENUM: DOT3 is an RGB function only)",
                    combine.alpha
                )));
            }
            for source in combine.rgb_sources.iter().chain(&combine.alpha_sources) {
                if let CombineSource::TextureUnit(n) = *source {
                    if n as usize >= limits.units {
                        return Err(unsupported(format!(
                            "combiner source GL_TEXTURE{n}, GL has {} units",
                            limits.units
                        )));
                    }
                }
            }
        }
        for (k, generation) in unit.coords.texgen.iter().enumerate() {
            let allowed = match generation {
                None | Some(TexGen::ObjectLinear(_) | TexGen::EyeLinear(_)) => true,
                Some(TexGen::SphereMap) => k < 2,
                Some(TexGen::ReflectionMap | TexGen::NormalMap) => k < 3,
            };
            if !allowed {
                return Err(unsupported(format!(
                    "texgen {generation:?} for coordinate {} (GL_INVALID_ENUM)",
                    ["s", "t", "r", "q"][k]
                )));
            }
        }
    }
    Ok(())
}

/// The texture objects of a case, by index.
#[derive(Debug, Default)]
pub(crate) struct Textures {
    names: Vec<GLuint>,
    targets: Vec<GLenum>,
}

impl Textures {
    /// glCopyTexSubImage2D of `copy` from the bound framebuffer into its texture (unit 0).
    pub(crate) fn copy_sub_image(&self, gl: &Gl, copy: &softgpu_cases::CaseCopy) -> Result<(), RefGlError> {
        let (Some(&name), Some(&target)) = (self.names.get(copy.texture), self.targets.get(copy.texture)) else {
            return Err(RefGlError::InvalidCase(format!("copy into texture {} which does not exist", copy.texture)));
        };
        let face_target =
            if target == gl::TEXTURE_CUBE_MAP { gl::TEXTURE_CUBE_MAP_POSITIVE_X + copy.face } else { target };
        // SAFETY: the context is current and the texture name is live.
        unsafe {
            gl.active_texture(gl::TEXTURE0);
            gl.bind_texture(target, name);
            gl.copy_tex_sub_image_2d(
                face_target,
                copy.level as GLint,
                copy.xoffset as GLint,
                copy.yoffset as GLint,
                copy.rect.x,
                copy.rect.y,
                copy.rect.width as GLsizei,
                copy.rect.height as GLsizei,
            );
        }
        Ok(())
    }

    /// Creates and fills every texture of `case` (validated by [`validate`]).
    pub(crate) fn create(gl: &Gl, case: &Case) -> Result<Textures, RefGlError> {
        let mut textures = Textures::default();
        // SAFETY: the context is current.
        unsafe {
            gl.active_texture(gl::TEXTURE0);
            gl.pixel_storei(gl::UNPACK_ALIGNMENT, 1);
        }
        for (index, texture) in case.textures.iter().enumerate() {
            let mut name = 0;
            // SAFETY: the context is current; the pointer is to a local.
            unsafe { gl.gen_textures(1, &mut name) };
            textures.names.push(name);
            textures.targets.push(bind_target(texture.target));
            if let Err(e) = upload(gl, name, texture, index) {
                textures.delete(gl);
                return Err(e);
            }
        }
        Ok(textures)
    }

    /// Deletes the texture objects (which unbinds them from every unit).
    pub(crate) fn delete(self, gl: &Gl) {
        // SAFETY: the context is current; the names were generated by it.
        unsafe { gl.delete_textures(self.names.len() as GLsizei, self.names.as_ptr()) };
    }
}

/// Uploads the images of `texture` into the texture object `name`, then generates mipmaps if asked.
fn upload(gl: &Gl, name: GLuint, texture: &CaseTexture, index: usize) -> Result<(), RefGlError> {
    let target = bind_target(texture.target);
    let internal = internal_format(texture.format).expect("validated") as GLint;
    let depth = texture.format.is_depth();
    // SAFETY: the context is current.
    unsafe { gl.bind_texture(target, name) };
    for image in &texture.images {
        let (w, h, d) = level_size(texture, image.level);
        let (w, h, d) = (w as GLsizei, h as GLsizei, d as GLsizei);
        let level = image.level as GLint;
        // Depth formats take the red channel as DEPTH_COMPONENT; every other format takes RGBA,
        // from which GL picks the components of the base format (L and I from R).
        let reds: Vec<f32>;
        let (format, pixels) = if depth {
            reds = image.texels.iter().map(|t| t[0]).collect();
            (gl::DEPTH_COMPONENT, reds.as_ptr().cast())
        } else {
            (gl::RGBA, image.texels.as_ptr().cast())
        };
        // SAFETY: the context is current and the texture bound; `pixels` holds w·h·d texels of
        // `format`/FLOAT (validated), read with unpack alignment 1.
        unsafe {
            match texture.target {
                TextureTarget::D1 => gl.tex_image_1d(target, level, internal, w, 0, format, gl::FLOAT, pixels),
                TextureTarget::D2 => gl.tex_image_2d(target, level, internal, w, h, 0, format, gl::FLOAT, pixels),
                TextureTarget::Cube => gl.tex_image_2d(
                    gl::TEXTURE_CUBE_MAP_POSITIVE_X + image.face,
                    level,
                    internal,
                    w,
                    h,
                    0,
                    format,
                    gl::FLOAT,
                    pixels,
                ),
                TextureTarget::D3 => gl.tex_image_3d(target, level, internal, w, h, d, 0, format, gl::FLOAT, pixels),
            }
        }
        check(gl, || {
            format!(
                "texture {index} setup: glTexImage of level {} face {} ({:?} {:?} as {})",
                image.level,
                image.face,
                texture.target,
                texture.format,
                format_name(texture.format)
            )
        })?;
    }
    if texture.generate_mipmaps {
        // SAFETY: the context is current and the texture bound.
        unsafe { gl.generate_mipmap(target) };
        check(gl, || format!("texture {index} setup: glGenerateMipmap"))?;
    }
    // SAFETY: the context is current.
    unsafe { gl.bind_texture(target, 0) };
    Ok(())
}

fn format_name(format: TextureFormat) -> &'static str {
    use TextureFormat::*;
    match format {
        Rgba8 => "GL_RGBA8",
        Rgb8 => "GL_RGB8",
        Luminance8 => "GL_LUMINANCE8",
        LuminanceAlpha8 => "GL_LUMINANCE8_ALPHA8",
        Alpha8 => "GL_ALPHA8",
        Intensity8 => "GL_INTENSITY8",
        Srgb8Alpha8 => "GL_SRGB8_ALPHA8",
        R16 => "GL_R16",
        Rg16 => "GL_RG16",
        Rg16Snorm => "GL_RG16_SNORM",
        Rgba16F => "GL_RGBA16F",
        R32F => "GL_R32F",
        Rgba32F => "GL_RGBA32F",
        Depth16 => "GL_DEPTH_COMPONENT16",
        Depth24 => "GL_DEPTH_COMPONENT24",
        Depth32F => "GL_DEPTH_COMPONENT32F",
        Index16 => "(none)",
    }
}

const ALL_TARGETS: [GLenum; 4] = [gl::TEXTURE_1D, gl::TEXTURE_2D, gl::TEXTURE_3D, gl::TEXTURE_CUBE_MAP];

/// Sets up every texture unit GL has for `draw` (validated by [`validate`]): units of the draw
/// with a texture get it bound and enabled with their sampler, environment, coordinate generation
/// and matrix; all others get every target and texgen disabled and an identity matrix.
/// Leaves GL_MODELVIEW current (loaded with the identity) and unit 0 active.
pub(crate) fn apply_units(
    gl: &Gl,
    draw: &CaseDraw,
    textures: &Textures,
    limits: Limits,
    during: &dyn Fn() -> String,
) -> Result<(), RefGlError> {
    // SAFETY: the context is current; every pointer is to a live local array.
    unsafe {
        // EYE_PLANE is transformed by the inverse modelview when set: set it under the identity.
        gl.matrix_mode(gl::MODELVIEW);
        gl.load_identity();
        // ARB_seamless_cube_map is one global enable in GL; softgpu keeps it per sampler, so a draw
        // enables it when any of its units asks.
        if draw.texture_units.iter().any(|u| u.sampler.seamless_cube) {
            gl.enable(gl::TEXTURE_CUBE_MAP_SEAMLESS);
        } else {
            gl.disable(gl::TEXTURE_CUBE_MAP_SEAMLESS);
        }
        for i in 0..limits.units {
            gl.active_texture(gl::TEXTURE0 + i as GLenum);
            let unit = draw.texture_units.get(i);
            let bound = unit.and_then(|u| u.texture.map(|t| (u, t)));
            let enabled_target = bound.map(|(_, t)| textures.targets[t]);
            for target in ALL_TARGETS {
                if Some(target) != enabled_target {
                    gl.disable(target);
                }
            }
            let coords = match bound {
                Some((u, t)) => {
                    let target = textures.targets[t];
                    gl.bind_texture(target, textures.names[t]);
                    gl.enable(target);
                    set_sampler(gl, target, &u.sampler, limits.anisotropy);
                    set_env(gl, &u.env);
                    Some(&u.coords)
                }
                None => None,
            };
            set_coords(gl, coords);
            check(gl, || match bound {
                Some((_, t)) => format!("{}: texture unit {i} setup (texture {t})", during()),
                None => format!("{}: texture unit {i} setup (disabled)", during()),
            })?;
        }
        gl.active_texture(gl::TEXTURE0);
        gl.matrix_mode(gl::MODELVIEW);
    }
    Ok(())
}

unsafe fn set_sampler(gl: &Gl, target: GLenum, s: &SamplerState, anisotropy: bool) {
    let int = |name: GLenum, value: GLenum| gl.tex_parameteri(target, name, value as GLint);
    int(gl::TEXTURE_WRAP_S, wrap(s.wrap_s));
    int(gl::TEXTURE_WRAP_T, wrap(s.wrap_t));
    int(gl::TEXTURE_WRAP_R, wrap(s.wrap_r));
    int(gl::TEXTURE_MIN_FILTER, min_filter(s.min_filter));
    int(
        gl::TEXTURE_MAG_FILTER,
        match s.mag_filter {
            MagFilter::Nearest => gl::NEAREST,
            MagFilter::Linear => gl::LINEAR,
        },
    );
    gl.tex_parameterf(target, gl::TEXTURE_MIN_LOD, s.min_lod);
    gl.tex_parameterf(target, gl::TEXTURE_MAX_LOD, s.max_lod);
    gl.tex_parameterf(target, gl::TEXTURE_LOD_BIAS, s.lod_bias);
    gl.tex_parameteri(target, gl::TEXTURE_BASE_LEVEL, s.base_level.min(i32::MAX as u32) as GLint);
    gl.tex_parameteri(target, gl::TEXTURE_MAX_LEVEL, s.max_level.min(i32::MAX as u32) as GLint);
    gl.tex_parameterfv(target, gl::TEXTURE_BORDER_COLOR, s.border_color.as_ptr());
    match s.compare {
        Some(function) => {
            int(gl::TEXTURE_COMPARE_MODE, gl::COMPARE_R_TO_TEXTURE);
            int(gl::TEXTURE_COMPARE_FUNC, compare(function));
        }
        None => int(gl::TEXTURE_COMPARE_MODE, gl::NONE),
    }
    int(
        gl::DEPTH_TEXTURE_MODE,
        match s.depth_mode {
            DepthTextureMode::Luminance => gl::LUMINANCE,
            DepthTextureMode::Intensity => gl::INTENSITY,
            DepthTextureMode::Alpha => gl::ALPHA,
        },
    );
    if anisotropy {
        gl.tex_parameterf(target, gl::TEXTURE_MAX_ANISOTROPY_EXT, s.max_anisotropy);
    }
}

fn wrap(mode: WrapMode) -> GLenum {
    match mode {
        WrapMode::Repeat => gl::REPEAT,
        WrapMode::MirroredRepeat => gl::MIRRORED_REPEAT,
        WrapMode::Clamp => gl::CLAMP,
        WrapMode::ClampToEdge => gl::CLAMP_TO_EDGE,
        WrapMode::ClampToBorder => gl::CLAMP_TO_BORDER,
    }
}

fn min_filter(filter: MinFilter) -> GLenum {
    match filter {
        MinFilter::Nearest => gl::NEAREST,
        MinFilter::Linear => gl::LINEAR,
        MinFilter::NearestMipmapNearest => gl::NEAREST_MIPMAP_NEAREST,
        MinFilter::LinearMipmapNearest => gl::LINEAR_MIPMAP_NEAREST,
        MinFilter::NearestMipmapLinear => gl::NEAREST_MIPMAP_LINEAR,
        MinFilter::LinearMipmapLinear => gl::LINEAR_MIPMAP_LINEAR,
    }
}

/// The active unit's environment: mode, colour, unit LOD bias and, for COMBINE, the combiner.
unsafe fn set_env(gl: &Gl, env: &TexEnv) {
    let mode = match env.mode {
        TexEnvMode::Replace => gl::REPLACE,
        TexEnvMode::Modulate => gl::MODULATE,
        TexEnvMode::Decal => gl::DECAL,
        TexEnvMode::Blend => gl::BLEND,
        TexEnvMode::Add => gl::ADD,
        TexEnvMode::Combine(_) => gl::COMBINE,
    };
    gl.tex_envi(gl::TEXTURE_ENV, gl::TEXTURE_ENV_MODE, mode as GLint);
    gl.tex_envfv(gl::TEXTURE_ENV, gl::TEXTURE_ENV_COLOR, env.color.as_ptr());
    gl.tex_envf(gl::TEXTURE_FILTER_CONTROL, gl::TEXTURE_LOD_BIAS, env.lod_bias);
    if let TexEnvMode::Combine(combine) = env.mode {
        set_combine(gl, &combine);
    }
}

unsafe fn set_combine(gl: &Gl, c: &CombineState) {
    let env = |name: GLenum, value: GLenum| gl.tex_envi(gl::TEXTURE_ENV, name, value as GLint);
    env(gl::COMBINE_RGB, combine_function(c.rgb));
    env(gl::COMBINE_ALPHA, combine_function(c.alpha));
    for k in 0..3 {
        let k_enum = k as GLenum;
        env(gl::SOURCE0_RGB + k_enum, combine_source(c.rgb_sources[k]));
        env(gl::SOURCE0_ALPHA + k_enum, combine_source(c.alpha_sources[k]));
        env(
            gl::OPERAND0_RGB + k_enum,
            match c.rgb_operands[k] {
                RgbOperand::SrcColor => gl::SRC_COLOR,
                RgbOperand::OneMinusSrcColor => gl::ONE_MINUS_SRC_COLOR,
                RgbOperand::SrcAlpha => gl::SRC_ALPHA,
                RgbOperand::OneMinusSrcAlpha => gl::ONE_MINUS_SRC_ALPHA,
            },
        );
        env(
            gl::OPERAND0_ALPHA + k_enum,
            match c.alpha_operands[k] {
                AlphaOperand::SrcAlpha => gl::SRC_ALPHA,
                AlphaOperand::OneMinusSrcAlpha => gl::ONE_MINUS_SRC_ALPHA,
            },
        );
    }
    gl.tex_envf(gl::TEXTURE_ENV, gl::RGB_SCALE, c.rgb_scale);
    gl.tex_envf(gl::TEXTURE_ENV, gl::ALPHA_SCALE, c.alpha_scale);
}

fn combine_function(function: CombineFunction) -> GLenum {
    match function {
        CombineFunction::Replace => gl::REPLACE,
        CombineFunction::Modulate => gl::MODULATE,
        CombineFunction::Add => gl::ADD,
        CombineFunction::AddSigned => gl::ADD_SIGNED,
        CombineFunction::Interpolate => gl::INTERPOLATE,
        CombineFunction::Subtract => gl::SUBTRACT,
        CombineFunction::Dot3Rgb => gl::DOT3_RGB,
        CombineFunction::Dot3Rgba => gl::DOT3_RGBA,
    }
}

fn combine_source(source: CombineSource) -> GLenum {
    match source {
        CombineSource::Texture => gl::TEXTURE,
        CombineSource::TextureUnit(n) => gl::TEXTURE0 + GLenum::from(n),
        CombineSource::Constant => gl::CONSTANT,
        CombineSource::PrimaryColor => gl::PRIMARY_COLOR,
        CombineSource::Previous => gl::PREVIOUS,
    }
}

/// The active unit's texgen per coordinate and texture matrix (`None`: texgen off, identity).
/// GL_MODELVIEW must be current and the identity.
unsafe fn set_coords(gl: &Gl, coords: Option<&TexCoordUnit>) {
    for k in 0..4 {
        let coord = gl::S + k as GLenum;
        let enable = gl::TEXTURE_GEN_S + k as GLenum;
        let Some(generation) = coords.and_then(|c| c.texgen[k]) else {
            gl.disable(enable);
            continue;
        };
        let mode = |mode: GLenum| gl.tex_geni(coord, gl::TEXTURE_GEN_MODE, mode as GLint);
        match generation {
            TexGen::ObjectLinear(plane) => {
                mode(gl::OBJECT_LINEAR);
                gl.tex_genfv(coord, gl::OBJECT_PLANE, plane.as_ptr());
            }
            TexGen::EyeLinear(plane) => {
                mode(gl::EYE_LINEAR);
                gl.tex_genfv(coord, gl::EYE_PLANE, plane.as_ptr());
            }
            TexGen::SphereMap => mode(gl::SPHERE_MAP),
            TexGen::ReflectionMap => mode(gl::REFLECTION_MAP),
            TexGen::NormalMap => mode(gl::NORMAL_MAP),
        }
        gl.enable(enable);
    }
    let matrix = coords.map_or(softgpu_cases::IDENTITY, |c| c.matrix.to_cols_array());
    gl.matrix_mode(gl::TEXTURE);
    gl.load_matrixf(matrix.as_ptr());
    gl.matrix_mode(gl::MODELVIEW);
}
