//! The GL entry points ref-gl calls, loaded through `OSMesaGetProcAddress`, and GL enum values.
//!
//! Every method is an `unsafe` call into GL: the context that owns the table must be current on
//! the calling thread, and pointer arguments must be valid for what GL reads or writes.

#![allow(clippy::too_many_arguments)]

use std::ffi::{c_void, CStr};

use crate::RefGlError;

pub type GLenum = u32;
pub type GLbitfield = u32;
pub type GLboolean = u8;
pub type GLint = i32;
pub type GLuint = u32;
pub type GLsizei = i32;
pub type GLsizeiptr = isize;
pub type GLfloat = f32;
pub type GLdouble = f64;

/// `glPolygonOffsetClampEXT`, which may be missing.
type PolygonOffsetClamp = unsafe extern "system" fn(GLfloat, GLfloat, GLfloat);
/// `glGetQueryObjectui64v`, which may be missing.
type GetQueryObjectUi64v = unsafe extern "system" fn(GLuint, GLenum, *mut u64);

/// Declares the function table: `"glName" fn method(args) -> ret;` becomes a private field holding
/// the pointer and a public `unsafe fn method` that calls it.
macro_rules! gl_api {
    ($( $gl_name:literal fn $method:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)?; )*) => {
        /// The loaded GL functions.
        pub struct Gl {
            $( $method: unsafe extern "system" fn($($ty),*) $(-> $ret)?, )*
            polygon_offset_clamp: Option<PolygonOffsetClamp>,
            get_query_object_ui64v: Option<GetQueryObjectUi64v>,
        }

        impl Gl {
            /// Loads every function with `get`, which maps a NUL-terminated name to its address
            /// (null when unknown). Fails naming the first function that is missing.
            ///
            /// # Safety
            /// `get` must return addresses of functions with GL's signatures.
            pub unsafe fn load(get: impl Fn(&CStr) -> *const c_void) -> Result<Gl, RefGlError> {
                let required = |name: &'static str| {
                    let c_name = CStr::from_bytes_with_nul(name.as_bytes());
                    let pointer = get(c_name.expect("NUL-terminated"));
                    if pointer.is_null() {
                        Err(RefGlError::MissingFunction(name.trim_end_matches('\0')))
                    } else {
                        Ok(pointer)
                    }
                };
                let optional = |name: &CStr| {
                    let pointer = get(name);
                    (!pointer.is_null()).then_some(pointer)
                };
                Ok(Gl {
                    $( $method: std::mem::transmute::<
                        *const c_void,
                        unsafe extern "system" fn($($ty),*) $(-> $ret)?,
                    >(required(concat!($gl_name, "\0"))?), )*
                    polygon_offset_clamp: optional(c"glPolygonOffsetClampEXT")
                        .or_else(|| optional(c"glPolygonOffsetClamp"))
                        .map(|p| std::mem::transmute::<*const c_void, PolygonOffsetClamp>(p)),
                    get_query_object_ui64v: optional(c"glGetQueryObjectui64v")
                        .map(|p| std::mem::transmute::<*const c_void, GetQueryObjectUi64v>(p)),
                })
            }

            $(
                #[doc = concat!("`", $gl_name, "`.")]
                #[inline]
                pub unsafe fn $method(&self, $($arg: $ty),*) $(-> $ret)? {
                    (self.$method)($($arg),*)
                }
            )*
        }
    };
}

gl_api! {
    "glGetString" fn get_string(name: GLenum) -> *const u8;
    "glGetError" fn get_error() -> GLenum;
    "glFinish" fn finish();
    "glEnable" fn enable(cap: GLenum);
    "glDisable" fn disable(cap: GLenum);

    "glClearColor" fn clear_color(r: GLfloat, g: GLfloat, b: GLfloat, a: GLfloat);
    "glClearDepth" fn clear_depth(depth: GLdouble);
    "glClearStencil" fn clear_stencil(s: GLint);
    "glClear" fn clear(mask: GLbitfield);
    "glColorMask" fn color_mask(r: GLboolean, g: GLboolean, b: GLboolean, a: GLboolean);
    "glStencilMask" fn stencil_mask(mask: GLuint);
    "glDepthMask" fn depth_mask(flag: GLboolean);
    "glScissor" fn scissor(x: GLint, y: GLint, width: GLsizei, height: GLsizei);

    "glViewport" fn viewport(x: GLint, y: GLint, width: GLsizei, height: GLsizei);
    "glDepthRange" fn depth_range(near: GLdouble, far: GLdouble);
    "glFrontFace" fn front_face(mode: GLenum);
    "glCullFace" fn cull_face(mode: GLenum);
    "glShadeModel" fn shade_model(mode: GLenum);
    "glPolygonOffset" fn polygon_offset(factor: GLfloat, units: GLfloat);
    "glAlphaFunc" fn alpha_func(func: GLenum, reference: GLfloat);
    "glStencilFuncSeparate" fn stencil_func_separate(
        face: GLenum,
        func: GLenum,
        reference: GLint,
        mask: GLuint,
    );
    "glStencilOpSeparate" fn stencil_op_separate(
        face: GLenum,
        fail: GLenum,
        zfail: GLenum,
        zpass: GLenum,
    );
    "glStencilMaskSeparate" fn stencil_mask_separate(face: GLenum, mask: GLuint);
    "glDepthFunc" fn depth_func(func: GLenum);
    "glBlendFuncSeparate" fn blend_func_separate(
        src_rgb: GLenum,
        dst_rgb: GLenum,
        src_alpha: GLenum,
        dst_alpha: GLenum,
    );
    "glBlendEquationSeparate" fn blend_equation_separate(rgb: GLenum, alpha: GLenum);
    "glBlendColor" fn blend_color(r: GLfloat, g: GLfloat, b: GLfloat, a: GLfloat);

    "glMatrixMode" fn matrix_mode(mode: GLenum);
    "glLoadMatrixf" fn load_matrixf(m: *const GLfloat);
    "glLoadIdentity" fn load_identity();
    "glLightfv" fn lightfv(light: GLenum, name: GLenum, params: *const GLfloat);
    "glLightf" fn lightf(light: GLenum, name: GLenum, param: GLfloat);
    "glLightModelfv" fn light_modelfv(name: GLenum, params: *const GLfloat);
    "glLightModeli" fn light_modeli(name: GLenum, param: GLint);
    "glMaterialfv" fn materialfv(face: GLenum, name: GLenum, params: *const GLfloat);
    "glMaterialf" fn materialf(face: GLenum, name: GLenum, param: GLfloat);
    "glColorMaterial" fn color_material(face: GLenum, mode: GLenum);
    "glClipPlane" fn clip_plane(plane: GLenum, equation: *const GLdouble);

    "glEnableClientState" fn enable_client_state(array: GLenum);
    "glVertexPointer" fn vertex_pointer(
        size: GLint,
        ty: GLenum,
        stride: GLsizei,
        pointer: *const c_void,
    );
    "glColorPointer" fn color_pointer(
        size: GLint,
        ty: GLenum,
        stride: GLsizei,
        pointer: *const c_void,
    );
    "glNormalPointer" fn normal_pointer(ty: GLenum, stride: GLsizei, pointer: *const c_void);
    "glSecondaryColorPointer" fn secondary_color_pointer(
        size: GLint,
        ty: GLenum,
        stride: GLsizei,
        pointer: *const c_void,
    );
    "glFogCoordPointer" fn fog_coord_pointer(ty: GLenum, stride: GLsizei, pointer: *const c_void);
    "glFogi" fn fogi(name: GLenum, param: GLint);
    "glFogf" fn fogf(name: GLenum, param: GLfloat);
    "glFogfv" fn fogfv(name: GLenum, params: *const GLfloat);
    "glDrawArrays" fn draw_arrays(mode: GLenum, first: GLint, count: GLsizei);
    "glDrawElements" fn draw_elements(
        mode: GLenum,
        count: GLsizei,
        ty: GLenum,
        indices: *const c_void,
    );

    "glGenBuffers" fn gen_buffers(n: GLsizei, buffers: *mut GLuint);
    "glDeleteBuffers" fn delete_buffers(n: GLsizei, buffers: *const GLuint);
    "glBindBuffer" fn bind_buffer(target: GLenum, buffer: GLuint);
    "glBufferData" fn buffer_data(
        target: GLenum,
        size: GLsizeiptr,
        data: *const c_void,
        usage: GLenum,
    );

    "glGenFramebuffers" fn gen_framebuffers(n: GLsizei, framebuffers: *mut GLuint);
    "glDeleteFramebuffers" fn delete_framebuffers(n: GLsizei, framebuffers: *const GLuint);
    "glBindFramebuffer" fn bind_framebuffer(target: GLenum, framebuffer: GLuint);
    "glCheckFramebufferStatus" fn check_framebuffer_status(target: GLenum) -> GLenum;
    "glFramebufferRenderbuffer" fn framebuffer_renderbuffer(
        target: GLenum,
        attachment: GLenum,
        rb_target: GLenum,
        renderbuffer: GLuint,
    );
    "glGenRenderbuffers" fn gen_renderbuffers(n: GLsizei, renderbuffers: *mut GLuint);
    "glDeleteRenderbuffers" fn delete_renderbuffers(n: GLsizei, renderbuffers: *const GLuint);
    "glBindRenderbuffer" fn bind_renderbuffer(target: GLenum, renderbuffer: GLuint);
    "glRenderbufferStorage" fn renderbuffer_storage(
        target: GLenum,
        format: GLenum,
        width: GLsizei,
        height: GLsizei,
    );
    "glFramebufferParameteri" fn framebuffer_parameteri(target: GLenum, name: GLenum, param: GLint);
    "glDrawBuffer" fn draw_buffer(buffer: GLenum);
    "glReadBuffer" fn read_buffer(buffer: GLenum);

    "glGenQueries" fn gen_queries(n: GLsizei, ids: *mut GLuint);
    "glDeleteQueries" fn delete_queries(n: GLsizei, ids: *const GLuint);
    "glBeginQuery" fn begin_query(target: GLenum, id: GLuint);
    "glEndQuery" fn end_query(target: GLenum);
    "glGetQueryObjectuiv" fn get_query_objectuiv(id: GLuint, name: GLenum, params: *mut GLuint);

    "glGetIntegerv" fn get_integerv(name: GLenum, data: *mut GLint);

    "glGenTextures" fn gen_textures(n: GLsizei, textures: *mut GLuint);
    "glDeleteTextures" fn delete_textures(n: GLsizei, textures: *const GLuint);
    "glBindTexture" fn bind_texture(target: GLenum, texture: GLuint);
    "glCopyTexSubImage2D" fn copy_tex_sub_image_2d(
        target: GLenum,
        level: GLint,
        xoffset: GLint,
        yoffset: GLint,
        x: GLint,
        y: GLint,
        width: GLsizei,
        height: GLsizei,
    );
    "glTexImage1D" fn tex_image_1d(
        target: GLenum,
        level: GLint,
        internal_format: GLint,
        width: GLsizei,
        border: GLint,
        format: GLenum,
        ty: GLenum,
        pixels: *const c_void,
    );
    "glTexImage2D" fn tex_image_2d(
        target: GLenum,
        level: GLint,
        internal_format: GLint,
        width: GLsizei,
        height: GLsizei,
        border: GLint,
        format: GLenum,
        ty: GLenum,
        pixels: *const c_void,
    );
    "glTexImage3D" fn tex_image_3d(
        target: GLenum,
        level: GLint,
        internal_format: GLint,
        width: GLsizei,
        height: GLsizei,
        depth: GLsizei,
        border: GLint,
        format: GLenum,
        ty: GLenum,
        pixels: *const c_void,
    );
    "glGenerateMipmap" fn generate_mipmap(target: GLenum);
    "glTexParameteri" fn tex_parameteri(target: GLenum, name: GLenum, param: GLint);
    "glTexParameterf" fn tex_parameterf(target: GLenum, name: GLenum, param: GLfloat);
    "glTexParameterfv" fn tex_parameterfv(target: GLenum, name: GLenum, params: *const GLfloat);
    "glTexEnvi" fn tex_envi(target: GLenum, name: GLenum, param: GLint);
    "glTexEnvf" fn tex_envf(target: GLenum, name: GLenum, param: GLfloat);
    "glTexEnvfv" fn tex_envfv(target: GLenum, name: GLenum, params: *const GLfloat);
    "glTexGeni" fn tex_geni(coord: GLenum, name: GLenum, param: GLint);
    "glTexGenfv" fn tex_genfv(coord: GLenum, name: GLenum, params: *const GLfloat);
    "glActiveTexture" fn active_texture(texture: GLenum);
    "glClientActiveTexture" fn client_active_texture(texture: GLenum);
    "glTexCoordPointer" fn tex_coord_pointer(
        size: GLint,
        ty: GLenum,
        stride: GLsizei,
        pointer: *const c_void,
    );
    "glDisableClientState" fn disable_client_state(array: GLenum);

    "glPixelStorei" fn pixel_storei(name: GLenum, param: GLint);
    "glReadPixels" fn read_pixels(
        x: GLint,
        y: GLint,
        width: GLsizei,
        height: GLsizei,
        format: GLenum,
        ty: GLenum,
        pixels: *mut c_void,
    );

    // GLSL and buffer updates (the benchmark scenes, bench_scenes.rs).
    "glBufferSubData" fn buffer_sub_data(
        target: GLenum,
        offset: isize,
        size: GLsizeiptr,
        data: *const c_void,
    );
    "glCreateShader" fn create_shader(ty: GLenum) -> GLuint;
    "glShaderSource" fn shader_source(
        shader: GLuint,
        count: GLsizei,
        strings: *const *const std::ffi::c_char,
        lengths: *const GLint,
    );
    "glCompileShader" fn compile_shader(shader: GLuint);
    "glGetShaderiv" fn get_shaderiv(shader: GLuint, name: GLenum, params: *mut GLint);
    "glGetShaderInfoLog" fn get_shader_info_log(
        shader: GLuint,
        max_length: GLsizei,
        length: *mut GLsizei,
        log: *mut std::ffi::c_char,
    );
    "glDeleteShader" fn delete_shader(shader: GLuint);
    "glCreateProgram" fn create_program() -> GLuint;
    "glAttachShader" fn attach_shader(program: GLuint, shader: GLuint);
    "glLinkProgram" fn link_program(program: GLuint);
    "glGetProgramiv" fn get_programiv(program: GLuint, name: GLenum, params: *mut GLint);
    "glGetProgramInfoLog" fn get_program_info_log(
        program: GLuint,
        max_length: GLsizei,
        length: *mut GLsizei,
        log: *mut std::ffi::c_char,
    );
    "glUseProgram" fn use_program(program: GLuint);
    "glDeleteProgram" fn delete_program(program: GLuint);
    "glGetUniformLocation" fn get_uniform_location(program: GLuint, name: *const std::ffi::c_char) -> GLint;
    "glUniform1i" fn uniform_1i(location: GLint, v0: GLint);
    "glUniform3f" fn uniform_3f(location: GLint, v0: GLfloat, v1: GLfloat, v2: GLfloat);
    "glUniform1f" fn uniform_1f(location: GLint, v0: GLfloat);
    "glUniformMatrix4fv" fn uniform_matrix_4fv(
        location: GLint,
        count: GLsizei,
        transpose: GLboolean,
        value: *const GLfloat,
    );
    "glFramebufferTexture2D" fn framebuffer_texture_2d(
        target: GLenum,
        attachment: GLenum,
        textarget: GLenum,
        texture: GLuint,
        level: GLint,
    );
}

impl Gl {
    /// True when `glPolygonOffsetClampEXT` (or the core `glPolygonOffsetClamp`) exists.
    pub fn has_polygon_offset_clamp(&self) -> bool {
        self.polygon_offset_clamp.is_some()
    }

    /// `glPolygonOffsetClampEXT`; returns false (and does nothing) where it does not exist.
    pub unsafe fn polygon_offset_clamp(&self, factor: GLfloat, units: GLfloat, clamp: GLfloat) -> bool {
        match self.polygon_offset_clamp {
            Some(f) => {
                f(factor, units, clamp);
                true
            }
            None => false,
        }
    }

    /// The result of a query object: `glGetQueryObjectui64v` where present, else the 32-bit call.
    pub unsafe fn query_result(&self, id: GLuint) -> u64 {
        match self.get_query_object_ui64v {
            Some(f) => {
                let mut value = 0u64;
                f(id, QUERY_RESULT, &mut value);
                value
            }
            None => {
                let mut value = 0u32;
                self.get_query_objectuiv(id, QUERY_RESULT, &mut value);
                u64::from(value)
            }
        }
    }

    /// A string from `glGetString`, empty when GL returns null.
    pub unsafe fn string(&self, name: GLenum) -> String {
        let pointer = self.get_string(name);
        if pointer.is_null() {
            String::new()
        } else {
            CStr::from_ptr(pointer.cast()).to_string_lossy().into_owned()
        }
    }
}

/// GL_TRUE or GL_FALSE.
pub fn boolean(value: bool) -> GLboolean {
    GLboolean::from(value)
}

/// The symbolic name of a `glGetError` code.
pub fn error_name(code: GLenum) -> &'static str {
    match code {
        NO_ERROR => "GL_NO_ERROR",
        INVALID_ENUM => "GL_INVALID_ENUM",
        INVALID_VALUE => "GL_INVALID_VALUE",
        INVALID_OPERATION => "GL_INVALID_OPERATION",
        STACK_OVERFLOW => "GL_STACK_OVERFLOW",
        STACK_UNDERFLOW => "GL_STACK_UNDERFLOW",
        OUT_OF_MEMORY => "GL_OUT_OF_MEMORY",
        INVALID_FRAMEBUFFER_OPERATION => "GL_INVALID_FRAMEBUFFER_OPERATION",
        _ => "unknown GL error",
    }
}

// Errors.
pub const NO_ERROR: GLenum = 0;
pub const INVALID_ENUM: GLenum = 0x0500;
pub const INVALID_VALUE: GLenum = 0x0501;
pub const INVALID_OPERATION: GLenum = 0x0502;
pub const STACK_OVERFLOW: GLenum = 0x0503;
pub const STACK_UNDERFLOW: GLenum = 0x0504;
pub const OUT_OF_MEMORY: GLenum = 0x0505;
pub const INVALID_FRAMEBUFFER_OPERATION: GLenum = 0x0506;

// Strings.
pub const RENDERER: GLenum = 0x1F01;
pub const VERSION: GLenum = 0x1F02;
pub const EXTENSIONS: GLenum = 0x1F03;

// Capabilities.
pub const CULL_FACE: GLenum = 0x0B44;
pub const LIGHTING: GLenum = 0x0B50;
pub const COLOR_MATERIAL: GLenum = 0x0B57;
pub const NORMALIZE: GLenum = 0x0BA1;
pub const DEPTH_TEST: GLenum = 0x0B71;
pub const STENCIL_TEST: GLenum = 0x0B90;
pub const ALPHA_TEST: GLenum = 0x0BC0;
pub const DITHER: GLenum = 0x0BD0;
pub const BLEND: GLenum = 0x0BE2;
pub const SCISSOR_TEST: GLenum = 0x0C11;
pub const POLYGON_OFFSET_FILL: GLenum = 0x8037;
pub const DEPTH_CLAMP: GLenum = 0x864F;
pub const LIGHT0: GLenum = 0x4000;
pub const CLIP_PLANE0: GLenum = 0x3000;

// Faces, winding, shading.
pub const FRONT: GLenum = 0x0404;
pub const BACK: GLenum = 0x0405;
pub const FRONT_AND_BACK: GLenum = 0x0408;
pub const CW: GLenum = 0x0900;
pub const CCW: GLenum = 0x0901;
pub const FLAT: GLenum = 0x1D00;
pub const SMOOTH: GLenum = 0x1D01;

// Comparison functions, GL_NEVER + i.
pub const NEVER: GLenum = 0x0200;

// Stencil operations.
pub const ZERO: GLenum = 0;
pub const KEEP: GLenum = 0x1E00;
pub const REPLACE: GLenum = 0x1E01;
pub const INCR: GLenum = 0x1E02;
pub const DECR: GLenum = 0x1E03;
pub const INVERT: GLenum = 0x150A;
pub const INCR_WRAP: GLenum = 0x8507;
pub const DECR_WRAP: GLenum = 0x8508;

// Blend factors and equations.
pub const ONE: GLenum = 1;
pub const SRC_COLOR: GLenum = 0x0300;
pub const ONE_MINUS_SRC_COLOR: GLenum = 0x0301;
pub const SRC_ALPHA: GLenum = 0x0302;
pub const ONE_MINUS_SRC_ALPHA: GLenum = 0x0303;
pub const DST_ALPHA: GLenum = 0x0304;
pub const ONE_MINUS_DST_ALPHA: GLenum = 0x0305;
pub const DST_COLOR: GLenum = 0x0306;
pub const ONE_MINUS_DST_COLOR: GLenum = 0x0307;
pub const SRC_ALPHA_SATURATE: GLenum = 0x0308;
pub const CONSTANT_COLOR: GLenum = 0x8001;
pub const ONE_MINUS_CONSTANT_COLOR: GLenum = 0x8002;
pub const CONSTANT_ALPHA: GLenum = 0x8003;
pub const ONE_MINUS_CONSTANT_ALPHA: GLenum = 0x8004;
pub const FUNC_ADD: GLenum = 0x8006;
pub const MIN: GLenum = 0x8007;
pub const MAX: GLenum = 0x8008;
pub const FUNC_SUBTRACT: GLenum = 0x800A;
pub const FUNC_REVERSE_SUBTRACT: GLenum = 0x800B;

// Lighting.
pub const AMBIENT: GLenum = 0x1200;
pub const DIFFUSE: GLenum = 0x1201;
pub const SPECULAR: GLenum = 0x1202;
pub const POSITION: GLenum = 0x1203;
pub const SPOT_DIRECTION: GLenum = 0x1204;
pub const SPOT_EXPONENT: GLenum = 0x1205;
pub const SPOT_CUTOFF: GLenum = 0x1206;
pub const CONSTANT_ATTENUATION: GLenum = 0x1207;
pub const LINEAR_ATTENUATION: GLenum = 0x1208;
pub const QUADRATIC_ATTENUATION: GLenum = 0x1209;
pub const EMISSION: GLenum = 0x1600;
pub const SHININESS: GLenum = 0x1601;
pub const AMBIENT_AND_DIFFUSE: GLenum = 0x1602;
pub const LIGHT_MODEL_LOCAL_VIEWER: GLenum = 0x0B51;
pub const LIGHT_MODEL_TWO_SIDE: GLenum = 0x0B52;
pub const LIGHT_MODEL_AMBIENT: GLenum = 0x0B53;
pub const LIGHT_MODEL_COLOR_CONTROL: GLenum = 0x81F8;
pub const SINGLE_COLOR: GLenum = 0x81F9;
pub const SEPARATE_SPECULAR_COLOR: GLenum = 0x81FA;

// Colour sum and fog.
pub const COLOR_SUM: GLenum = 0x8458;
pub const SECONDARY_COLOR_ARRAY: GLenum = 0x845E;
pub const FOG: GLenum = 0x0B60;
pub const FOG_DENSITY: GLenum = 0x0B62;
pub const FOG_START: GLenum = 0x0B63;
pub const FOG_END: GLenum = 0x0B64;
pub const FOG_MODE: GLenum = 0x0B65;
pub const FOG_COLOR: GLenum = 0x0B66;
pub const EXP: GLenum = 0x0800;
pub const EXP2: GLenum = 0x0801;
pub const FOG_COORD_SRC: GLenum = 0x8450;
pub const FOG_COORD: GLenum = 0x8451;
pub const FRAGMENT_DEPTH: GLenum = 0x8452;
pub const FOG_COORD_ARRAY: GLenum = 0x8457;

// Matrices.
pub const MODELVIEW: GLenum = 0x1700;
pub const PROJECTION: GLenum = 0x1701;
/// GL_TEXTURE: the texture matrix mode, and the combiner source "this unit's texture".
pub const TEXTURE: GLenum = 0x1702;

// Vertex arrays and buffers.
pub const VERTEX_ARRAY: GLenum = 0x8074;
pub const NORMAL_ARRAY: GLenum = 0x8075;
pub const COLOR_ARRAY: GLenum = 0x8076;
pub const TEXTURE_COORD_ARRAY: GLenum = 0x8078;
pub const UNSIGNED_BYTE: GLenum = 0x1401;
pub const UNSIGNED_INT: GLenum = 0x1405;
pub const FLOAT: GLenum = 0x1406;
pub const TRIANGLES: GLenum = 0x0004;
pub const TRIANGLE_STRIP: GLenum = 0x0005;
pub const TRIANGLE_FAN: GLenum = 0x0006;
pub const ARRAY_BUFFER: GLenum = 0x8892;
pub const ELEMENT_ARRAY_BUFFER: GLenum = 0x8893;
pub const STATIC_DRAW: GLenum = 0x88E4;

// Clearing.
pub const DEPTH_BUFFER_BIT: GLbitfield = 0x0000_0100;
pub const STENCIL_BUFFER_BIT: GLbitfield = 0x0000_0400;
pub const COLOR_BUFFER_BIT: GLbitfield = 0x0000_4000;

// Framebuffer objects.
pub const FRAMEBUFFER: GLenum = 0x8D40;
pub const RENDERBUFFER: GLenum = 0x8D41;
pub const FRAMEBUFFER_COMPLETE: GLenum = 0x8CD5;
pub const COLOR_ATTACHMENT0: GLenum = 0x8CE0;
pub const DEPTH_ATTACHMENT: GLenum = 0x8D00;
pub const STENCIL_ATTACHMENT: GLenum = 0x8D20;
pub const NONE: GLenum = 0;
pub const RGBA8: GLenum = 0x8058;
pub const RGBA32F: GLenum = 0x8814;
pub const DEPTH_COMPONENT24: GLenum = 0x81A6;
pub const DEPTH_COMPONENT32F: GLenum = 0x8CAC;
pub const DEPTH24_STENCIL8: GLenum = 0x88F0;
pub const DEPTH32F_STENCIL8: GLenum = 0x8CAD;
pub const STENCIL_INDEX8: GLenum = 0x8D48;
pub const FRAMEBUFFER_DEFAULT_WIDTH: GLenum = 0x9310;
pub const FRAMEBUFFER_DEFAULT_HEIGHT: GLenum = 0x9311;

// Queries.
pub const SAMPLES_PASSED: GLenum = 0x8914;
pub const QUERY_RESULT: GLenum = 0x8866;

// Pixel transfer.
pub const PACK_ALIGNMENT: GLenum = 0x0D05;
pub const UNPACK_ALIGNMENT: GLenum = 0x0CF5;
pub const STENCIL_INDEX: GLenum = 0x1901;
pub const DEPTH_COMPONENT: GLenum = 0x1902;
pub const RGBA: GLenum = 0x1908;
pub const ALPHA: GLenum = 0x1906;
pub const LUMINANCE: GLenum = 0x1909;
pub const INTENSITY: GLenum = 0x8049;

// Limits.
pub const MAX_TEXTURE_UNITS: GLenum = 0x84E2;
pub const MAX_TEXTURE_COORDS: GLenum = 0x8871;

// Texture targets and units.
pub const TEXTURE_1D: GLenum = 0x0DE0;
pub const TEXTURE_2D: GLenum = 0x0DE1;
pub const TEXTURE_3D: GLenum = 0x806F;
pub const TEXTURE_CUBE_MAP: GLenum = 0x8513;
pub const TEXTURE_CUBE_MAP_POSITIVE_X: GLenum = 0x8515;
pub const TEXTURE0: GLenum = 0x84C0;

// Texture internal formats.
pub const RGB8: GLenum = 0x8051;
pub const ALPHA8: GLenum = 0x803C;
pub const LUMINANCE8: GLenum = 0x8040;
pub const LUMINANCE8_ALPHA8: GLenum = 0x8045;
pub const INTENSITY8: GLenum = 0x804B;
pub const SRGB8_ALPHA8: GLenum = 0x8C43;
pub const R16: GLenum = 0x822A;
pub const RG16: GLenum = 0x822C;
pub const RG16_SNORM: GLenum = 0x8F99;
pub const RGBA16F: GLenum = 0x881A;
pub const R32F: GLenum = 0x822E;
pub const DEPTH_COMPONENT16: GLenum = 0x81A5;

// Texture parameters.
pub const TEXTURE_MAG_FILTER: GLenum = 0x2800;
pub const TEXTURE_MIN_FILTER: GLenum = 0x2801;
pub const TEXTURE_WRAP_S: GLenum = 0x2802;
pub const TEXTURE_WRAP_T: GLenum = 0x2803;
pub const TEXTURE_WRAP_R: GLenum = 0x8072;
pub const TEXTURE_BORDER_COLOR: GLenum = 0x1004;
pub const TEXTURE_MIN_LOD: GLenum = 0x813A;
pub const TEXTURE_MAX_LOD: GLenum = 0x813B;
pub const TEXTURE_BASE_LEVEL: GLenum = 0x813C;
pub const TEXTURE_MAX_LEVEL: GLenum = 0x813D;
pub const TEXTURE_LOD_BIAS: GLenum = 0x8501;
pub const TEXTURE_COMPARE_MODE: GLenum = 0x884C;
pub const TEXTURE_COMPARE_FUNC: GLenum = 0x884D;
pub const COMPARE_R_TO_TEXTURE: GLenum = 0x884E;
pub const DEPTH_TEXTURE_MODE: GLenum = 0x884B;
pub const TEXTURE_MAX_ANISOTROPY_EXT: GLenum = 0x84FE;
/// ARB_seamless_cube_map.
pub const TEXTURE_CUBE_MAP_SEAMLESS: GLenum = 0x884F;
pub const REPEAT: GLenum = 0x2901;
pub const CLAMP: GLenum = 0x2900;
pub const CLAMP_TO_EDGE: GLenum = 0x812F;
pub const CLAMP_TO_BORDER: GLenum = 0x812D;
pub const MIRRORED_REPEAT: GLenum = 0x8370;
pub const NEAREST: GLenum = 0x2600;
pub const LINEAR: GLenum = 0x2601;
pub const NEAREST_MIPMAP_NEAREST: GLenum = 0x2700;
pub const LINEAR_MIPMAP_NEAREST: GLenum = 0x2701;
pub const NEAREST_MIPMAP_LINEAR: GLenum = 0x2702;
pub const LINEAR_MIPMAP_LINEAR: GLenum = 0x2703;

// Texture environment.
pub const TEXTURE_ENV: GLenum = 0x2300;
pub const TEXTURE_ENV_MODE: GLenum = 0x2200;
pub const TEXTURE_ENV_COLOR: GLenum = 0x2201;
pub const TEXTURE_FILTER_CONTROL: GLenum = 0x8500;
pub const MODULATE: GLenum = 0x2100;
pub const DECAL: GLenum = 0x2101;
pub const ADD: GLenum = 0x0104;
pub const COMBINE: GLenum = 0x8570;
pub const COMBINE_RGB: GLenum = 0x8571;
pub const COMBINE_ALPHA: GLenum = 0x8572;
pub const RGB_SCALE: GLenum = 0x8573;
pub const ALPHA_SCALE: GLenum = 0x0D1C;
pub const ADD_SIGNED: GLenum = 0x8574;
pub const INTERPOLATE: GLenum = 0x8575;
pub const SUBTRACT: GLenum = 0x84E7;
pub const DOT3_RGB: GLenum = 0x86AE;
pub const DOT3_RGBA: GLenum = 0x86AF;
pub const CONSTANT: GLenum = 0x8576;
pub const PRIMARY_COLOR: GLenum = 0x8577;
pub const PREVIOUS: GLenum = 0x8578;
pub const SOURCE0_RGB: GLenum = 0x8580;
pub const SOURCE0_ALPHA: GLenum = 0x8588;
pub const OPERAND0_RGB: GLenum = 0x8590;
pub const OPERAND0_ALPHA: GLenum = 0x8598;

// Texture coordinate generation.
pub const S: GLenum = 0x2000;
pub const TEXTURE_GEN_MODE: GLenum = 0x2500;
pub const OBJECT_PLANE: GLenum = 0x2501;
pub const EYE_PLANE: GLenum = 0x2502;
pub const EYE_LINEAR: GLenum = 0x2400;
pub const OBJECT_LINEAR: GLenum = 0x2401;
pub const SPHERE_MAP: GLenum = 0x2402;
pub const NORMAL_MAP: GLenum = 0x8511;
pub const REFLECTION_MAP: GLenum = 0x8512;
pub const TEXTURE_GEN_S: GLenum = 0x0C60;

// GLSL, buffer updates and combiner sources (the benchmark scenes, bench_scenes.rs).
pub const FRAGMENT_SHADER: GLenum = 0x8B30;
pub const VERTEX_SHADER: GLenum = 0x8B31;
pub const COMPILE_STATUS: GLenum = 0x8B81;
pub const LINK_STATUS: GLenum = 0x8B82;
pub const SHADING_LANGUAGE_VERSION: GLenum = 0x8B8C;
pub const STREAM_DRAW: GLenum = 0x88E0;
pub const LESS: GLenum = 0x0201;
pub const EQUAL: GLenum = 0x0202;
pub const LEQUAL: GLenum = 0x0203;
pub const ALWAYS: GLenum = 0x0207;
pub const SOURCE1_RGB: GLenum = 0x8581;
pub const OPERAND1_RGB: GLenum = 0x8591;
