//! Benchmark scenes S3 and S4 of ../shared/bench/SCENES.md in OpenGL on Mesa (OSMesa), drawing the data softgpu-scene's `builtins::bench` generates.
//!
//! Each scene is set up once (static VBOs, textures, the GLSL program of S4) and drawn by
//! [`BenchRun::frame`], which does the per-frame work SCENES.md describes (S3 recomputes the
//! tangent-space light vectors on the CPU and uploads them with `glBufferSubData`). Choices
//! where SCENES.md leaves one open are those of `softgpu_scene::builtins::bench` (depth test
//! LESS with writes, white primary colour, alpha 1 everywhere); in addition, GL_DITHER is
//! disabled and GL_TEXTURE_CUBE_MAP_SEAMLESS disabled explicitly (the GL default).

use std::ffi::{c_void, CString};
use std::time::Instant;

use softgpu::FramebufferDescriptor;
use softgpu_scene::builtins::bench::{self as data, BenchTorus, Rgba8Level};

use crate::exec::{check, Target};
use crate::gl::{self, GLenum, GLint, GLsizei, GLsizeiptr, GLuint, Gl};
use crate::{GlReference, RefGlError};

/// The benchmark scenes this module draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchScene {
    /// S3 bump_dot3: fixed-function DOT3 bump mapping.
    S3,
    /// S4 reflective_bump: normal map → world-space reflection → cube environment (GLSL).
    S4,
}

impl BenchScene {
    /// The scene of a built-in name (`bench-s3`, `bench-s4`).
    pub fn from_name(name: &str) -> Option<BenchScene> {
        match name {
            "bench-s3" => Some(BenchScene::S3),
            "bench-s4" => Some(BenchScene::S4),
            _ => None,
        }
    }
}

/// One rendered frame, RGBA8 with row 0 at the top of the picture.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BenchImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// RGBA8 pixels, top row first.
    pub rgba: Vec<u8>,
}

const S4_VERTEX_SHADER: &str = "#version 120
varying vec3 P;
varying vec3 Nw;
varying vec3 Tw;
varying vec3 Bw;
varying vec2 uv;
void main() {
    P = gl_Vertex.xyz;
    Nw = gl_Normal;
    Tw = gl_MultiTexCoord1.xyz;
    Bw = gl_MultiTexCoord2.xyz;
    uv = gl_MultiTexCoord0.xy;
    gl_Position = gl_ModelViewProjectionMatrix * gl_Vertex;
}
";

const S4_FRAGMENT_SHADER: &str = "#version 120
uniform sampler2D normalMap;
uniform samplerCube env;
uniform vec3 eye;
varying vec3 P;
varying vec3 Nw;
varying vec3 Tw;
varying vec3 Bw;
varying vec2 uv;
void main() {
    vec3 n = texture2D(normalMap, uv).xyz * 2.0 - 1.0;
    vec3 N = normalize(n.x * Tw + n.y * Bw + n.z * Nw);
    vec3 E = normalize(eye - P);
    vec3 R = 2.0 * dot(N, E) * N - E;
    gl_FragColor = textureCube(env, R);
}
";

/// A scene set up in GL: its framebuffer object, buffers, textures and program.
pub struct BenchRun<'a> {
    reference: &'a GlReference,
    scene: BenchScene,
    width: u32,
    height: u32,
    torus: BenchTorus,
    target: Option<Target>,
    buffers: Vec<GLuint>,
    textures: Vec<GLuint>,
    program: GLuint,
    /// S3's buffer of tangent-space light vectors (0 for S4).
    lts_buffer: GLuint,
}

impl std::fmt::Debug for BenchRun<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BenchRun")
            .field("scene", &self.scene)
            .field("width", &self.width)
            .field("height", &self.height)
            .finish_non_exhaustive()
    }
}

impl<'a> BenchRun<'a> {
    /// Sets `scene` up at `width`×`height` (RGBA8, 24-bit depth, 8-bit stencil).
    pub fn new(reference: &'a mut GlReference, scene: BenchScene, width: u32, height: u32) -> Result<Self, RefGlError> {
        if !(1..=16384).contains(&width) || !(1..=16384).contains(&height) {
            return Err(RefGlError::InvalidCase(format!("benchmark size {width}x{height}")));
        }
        reference.context.make_current()?;
        crate::exec::clear_errors(&reference.gl);
        let reference: &'a GlReference = reference;
        let mut run = BenchRun {
            reference,
            scene,
            width,
            height,
            torus: data::bench_torus(),
            target: None,
            buffers: Vec::new(),
            textures: Vec::new(),
            program: 0,
            lts_buffer: 0,
        };
        // On failure `run` is dropped, which deletes what was made.
        run.setup()?;
        Ok(run)
    }

    fn gl(&self) -> &'a Gl {
        &self.reference.gl
    }

    fn setup(&mut self) -> Result<(), RefGlError> {
        let gl = self.gl();
        self.target = Some(Target::create(gl, &FramebufferDescriptor::rgba8_d24_s8(self.width, self.height))?);
        let vertices = self.torus.interleaved();
        let vbo = self.buffer(gl::ARRAY_BUFFER, &vertices, gl::STATIC_DRAW);
        let ibo = self.buffer(gl::ELEMENT_ARRAY_BUFFER, &self.torus.indices.clone(), gl::STATIC_DRAW);
        let stride = (data::VERTEX_FLOATS * 4) as GLsizei;
        let offset = |floats: usize| (floats * 4) as *const c_void;
        // SAFETY: the context is current; the pointers are offsets into the bound VBO.
        unsafe {
            gl.bind_buffer(gl::ARRAY_BUFFER, vbo);
            gl.bind_buffer(gl::ELEMENT_ARRAY_BUFFER, ibo);
            gl.enable_client_state(gl::VERTEX_ARRAY);
            gl.vertex_pointer(3, gl::FLOAT, stride, offset(0));
            gl.enable_client_state(gl::NORMAL_ARRAY);
            gl.normal_pointer(gl::FLOAT, stride, offset(3));
            gl.pixel_storei(gl::UNPACK_ALIGNMENT, 1);
            gl.disable(gl::DITHER);
            gl.disable(gl::TEXTURE_CUBE_MAP_SEAMLESS);
            gl.viewport(0, 0, self.width as GLsizei, self.height as GLsizei);
            gl.matrix_mode(gl::PROJECTION);
            gl.load_matrixf(data::projection_matrix(self.width, self.height).as_ptr());
            gl.matrix_mode(gl::MODELVIEW);
            gl.load_matrixf(data::view_matrix().as_ptr());
            gl.enable(gl::CULL_FACE);
            gl.cull_face(gl::BACK);
            gl.front_face(gl::CCW);
            gl.enable(gl::DEPTH_TEST);
            gl.depth_func(gl::LESS);
            gl.depth_mask(1);
        }
        let trilinear = |target| (target, gl::LINEAR_MIPMAP_LINEAR, gl::REPEAT);
        match self.scene {
            BenchScene::S3 => {
                let lts = flatten(&data::s3_light_vectors(&self.torus));
                let lts_vbo = self.buffer(gl::ARRAY_BUFFER, &lts, gl::STREAM_DRAW);
                self.lts_buffer = lts_vbo;
                let faces: Vec<Vec<Rgba8Level>> = data::normalization_cube().into_iter().map(|f| vec![f]).collect();
                let cube = self.texture(gl::TEXTURE_CUBE_MAP, &faces, gl::LINEAR, gl::CLAMP_TO_EDGE);
                let (t, f, w) = trilinear(gl::TEXTURE_2D);
                let normal = self.texture(t, &[data::brick_normal_map()], f, w);
                let base = self.texture(t, &[data::brick_base()], f, w);
                // SAFETY: the context is current; texcoord pointers are offsets into bound VBOs.
                unsafe {
                    // Unit 0: the normalization cube map, REPLACE, reading Lts as (s, t, r).
                    gl.active_texture(gl::TEXTURE0);
                    gl.enable(gl::TEXTURE_CUBE_MAP);
                    gl.bind_texture(gl::TEXTURE_CUBE_MAP, cube);
                    gl.tex_envi(gl::TEXTURE_ENV, gl::TEXTURE_ENV_MODE, gl::REPLACE as GLint);
                    gl.client_active_texture(gl::TEXTURE0);
                    gl.bind_buffer(gl::ARRAY_BUFFER, lts_vbo);
                    gl.enable_client_state(gl::TEXTURE_COORD_ARRAY);
                    gl.tex_coord_pointer(3, gl::FLOAT, 12, std::ptr::null());
                    gl.bind_buffer(gl::ARRAY_BUFFER, vbo);
                    // Unit 1: normal map, DOT3_RGB(PREVIOUS, TEXTURE); unit 2: base, MODULATE.
                    for (unit, texture, function) in [(1, normal, gl::DOT3_RGB), (2, base, gl::MODULATE)] {
                        gl.active_texture(gl::TEXTURE0 + unit);
                        gl.enable(gl::TEXTURE_2D);
                        gl.bind_texture(gl::TEXTURE_2D, texture);
                        gl.tex_envi(gl::TEXTURE_ENV, gl::TEXTURE_ENV_MODE, gl::COMBINE as GLint);
                        gl.tex_envi(gl::TEXTURE_ENV, gl::COMBINE_RGB, function as GLint);
                        gl.tex_envi(gl::TEXTURE_ENV, gl::SOURCE0_RGB, gl::PREVIOUS as GLint);
                        gl.tex_envi(gl::TEXTURE_ENV, gl::OPERAND0_RGB, gl::SRC_COLOR as GLint);
                        gl.tex_envi(gl::TEXTURE_ENV, gl::SOURCE1_RGB, gl::TEXTURE as GLint);
                        gl.tex_envi(gl::TEXTURE_ENV, gl::OPERAND1_RGB, gl::SRC_COLOR as GLint);
                        gl.client_active_texture(gl::TEXTURE0 + unit);
                        gl.enable_client_state(gl::TEXTURE_COORD_ARRAY);
                        gl.tex_coord_pointer(2, gl::FLOAT, stride, offset(6));
                    }
                }
            }
            BenchScene::S4 => {
                let (t, f, w) = trilinear(gl::TEXTURE_2D);
                let normal = self.texture(t, &[data::brick_normal_map()], f, w);
                let env = self.texture(gl::TEXTURE_CUBE_MAP, &data::environment_cube(), f, gl::CLAMP_TO_EDGE);
                self.program = self.link_program()?;
                let program = self.program;
                let uniform = |name: &str| {
                    let name = CString::new(name).expect("no NUL");
                    // SAFETY: the context is current and the name NUL-terminated.
                    unsafe { gl.get_uniform_location(program, name.as_ptr()) }
                };
                let eye = data::EYE;
                // SAFETY: the context is current; texcoord pointers are offsets into the bound VBO.
                unsafe {
                    gl.use_program(program);
                    gl.uniform_1i(uniform("normalMap"), 0);
                    gl.uniform_1i(uniform("env"), 1);
                    gl.uniform_3f(uniform("eye"), eye[0], eye[1], eye[2]);
                    gl.active_texture(gl::TEXTURE0);
                    gl.bind_texture(gl::TEXTURE_2D, normal);
                    gl.active_texture(gl::TEXTURE0 + 1);
                    gl.bind_texture(gl::TEXTURE_CUBE_MAP, env);
                    // uv as gl_MultiTexCoord0, T as 1, B as 2.
                    for (unit, size, floats) in [(0, 2, 6), (1, 3, 8), (2, 3, 11)] {
                        gl.client_active_texture(gl::TEXTURE0 + unit);
                        gl.enable_client_state(gl::TEXTURE_COORD_ARRAY);
                        gl.tex_coord_pointer(size, gl::FLOAT, stride, offset(floats));
                    }
                }
            }
        }
        check(gl, || format!("{:?} setup", self.scene))
    }

    fn buffer<T>(&mut self, target: GLenum, values: &[T], usage: GLenum) -> GLuint {
        let gl = self.gl();
        let mut name = 0;
        // SAFETY: the context is current; `values` is valid for its byte size.
        unsafe {
            gl.gen_buffers(1, &mut name);
            gl.bind_buffer(target, name);
            gl.buffer_data(target, std::mem::size_of_val(values) as GLsizeiptr, values.as_ptr().cast(), usage);
        }
        self.buffers.push(name);
        name
    }

    /// A texture of `faces[face][level]` (one face for 2D) with its sampler state.
    fn texture(&mut self, target: GLenum, faces: &[Vec<Rgba8Level>], min_filter: GLenum, wrap: GLenum) -> GLuint {
        let gl = self.gl();
        let mut name = 0;
        let levels = faces.first().map_or(0, Vec::len);
        // SAFETY: the context is current; every level holds width×height RGBA8 texels.
        unsafe {
            gl.gen_textures(1, &mut name);
            gl.bind_texture(target, name);
            for (face, chain) in faces.iter().enumerate() {
                let image_target = if target == gl::TEXTURE_CUBE_MAP {
                    gl::TEXTURE_CUBE_MAP_POSITIVE_X + face as GLenum
                } else {
                    target
                };
                for (level, l) in chain.iter().enumerate() {
                    gl.tex_image_2d(
                        image_target,
                        level as GLint,
                        gl::RGBA8 as GLint,
                        l.width as GLsizei,
                        l.height as GLsizei,
                        0,
                        gl::RGBA,
                        gl::UNSIGNED_BYTE,
                        l.texels.as_ptr().cast(),
                    );
                }
            }
            gl.tex_parameteri(target, gl::TEXTURE_MIN_FILTER, min_filter as GLint);
            gl.tex_parameteri(target, gl::TEXTURE_MAG_FILTER, gl::LINEAR as GLint);
            gl.tex_parameteri(target, gl::TEXTURE_WRAP_S, wrap as GLint);
            gl.tex_parameteri(target, gl::TEXTURE_WRAP_T, wrap as GLint);
            gl.tex_parameteri(target, gl::TEXTURE_WRAP_R, wrap as GLint);
            gl.tex_parameteri(target, gl::TEXTURE_MAX_LEVEL, levels.saturating_sub(1) as GLint);
        }
        self.textures.push(name);
        name
    }

    fn link_program(&self) -> Result<GLuint, RefGlError> {
        let gl = self.gl();
        let version = {
            // SAFETY: the context is current.
            let v = unsafe { gl.string(gl::SHADING_LANGUAGE_VERSION) };
            let mut parts = v.split(|c: char| !c.is_ascii_digit());
            let major: u32 = parts.next().and_then(|p| p.parse().ok()).unwrap_or(0);
            let minor: u32 = parts.next().and_then(|p| p.parse().ok()).unwrap_or(0);
            (major, minor, v)
        };
        if (version.0, version.1) < (1, 20) {
            return Err(RefGlError::Unsupported(format!("GLSL 1.20 (this context has '{}')", version.2)));
        }
        let vs = compile(gl, gl::VERTEX_SHADER, S4_VERTEX_SHADER)?;
        let fs = match compile(gl, gl::FRAGMENT_SHADER, S4_FRAGMENT_SHADER) {
            Ok(fs) => fs,
            Err(e) => {
                // SAFETY: the context is current; the shader was created above.
                unsafe { gl.delete_shader(vs) };
                return Err(e);
            }
        };
        // SAFETY: the context is current; the shaders were created above.
        unsafe {
            let program = gl.create_program();
            gl.attach_shader(program, vs);
            gl.attach_shader(program, fs);
            gl.link_program(program);
            gl.delete_shader(vs);
            gl.delete_shader(fs);
            let mut ok = 0;
            gl.get_programiv(program, gl::LINK_STATUS, &mut ok);
            if ok == 0 {
                let mut log = vec![0u8; 4096];
                let mut len = 0;
                gl.get_program_info_log(program, log.len() as GLsizei, &mut len, log.as_mut_ptr().cast());
                gl.delete_program(program);
                log.truncate(len.max(0) as usize);
                return Err(RefGlError::Unsupported(format!(
                    "S4 program does not link: {}",
                    String::from_utf8_lossy(&log)
                )));
            }
            Ok(program)
        }
    }

    /// One frame: the per-frame CPU work, clear, the draw. Call [`Self::finish`] (glFinish) to
    /// complete it.
    pub fn frame(&mut self) -> Result<(), RefGlError> {
        let gl = self.gl();
        if self.scene == BenchScene::S3 {
            let lts = flatten(&data::s3_light_vectors(&self.torus));
            let lts_vbo = self.lts_buffer;
            // SAFETY: the context is current; the buffer was sized for these vertices at setup.
            unsafe {
                gl.bind_buffer(gl::ARRAY_BUFFER, lts_vbo);
                gl.buffer_sub_data(
                    gl::ARRAY_BUFFER,
                    0,
                    std::mem::size_of_val(&lts[..]) as GLsizeiptr,
                    lts.as_ptr().cast(),
                );
            }
        }
        let c = data::CLEAR_COLOR;
        // SAFETY: the context is current; indices come from the bound element buffer.
        unsafe {
            gl.clear_color(c[0], c[1], c[2], c[3]);
            gl.clear_depth(1.0);
            gl.clear_stencil(0);
            gl.clear(gl::COLOR_BUFFER_BIT | gl::DEPTH_BUFFER_BIT | gl::STENCIL_BUFFER_BIT);
            gl.draw_elements(gl::TRIANGLES, self.torus.indices.len() as GLsizei, gl::UNSIGNED_INT, std::ptr::null());
        }
        check(gl, || format!("{:?} frame", self.scene))
    }

    /// `glFinish`.
    pub fn finish(&self) {
        // SAFETY: the context is current.
        unsafe { self.gl().finish() }
    }

    /// Reads the colour buffer back, top row first.
    pub fn read_back(&self) -> Result<BenchImage, RefGlError> {
        let Some(target) = &self.target else {
            return Err(RefGlError::Context("benchmark target missing".into()));
        };
        let output = target.read_back(self.gl(), Vec::new())?;
        let rgba = output.color_rgba8.ok_or_else(|| RefGlError::Context("no colour buffer".into()))?;
        let row = self.width as usize * 4;
        let top_down = rgba.chunks_exact(row).rev().flatten().copied().collect();
        Ok(BenchImage { width: self.width, height: self.height, rgba: top_down })
    }
}

impl Drop for BenchRun<'_> {
    fn drop(&mut self) {
        let gl = self.gl();
        // SAFETY: the context is current (nothing else runs on this thread in between); the
        // names were generated by it.
        unsafe {
            gl.use_program(0);
            if self.program != 0 {
                gl.delete_program(self.program);
            }
            for unit in (0..3).rev() {
                gl.active_texture(gl::TEXTURE0 + unit);
                gl.disable(gl::TEXTURE_2D);
                gl.disable(gl::TEXTURE_CUBE_MAP);
                gl.tex_envi(gl::TEXTURE_ENV, gl::TEXTURE_ENV_MODE, gl::MODULATE as GLint);
                gl.client_active_texture(gl::TEXTURE0 + unit);
                gl.disable_client_state(gl::TEXTURE_COORD_ARRAY);
            }
            gl.disable_client_state(gl::NORMAL_ARRAY);
            gl.disable_client_state(gl::VERTEX_ARRAY);
            gl.bind_buffer(gl::ARRAY_BUFFER, 0);
            gl.bind_buffer(gl::ELEMENT_ARRAY_BUFFER, 0);
            gl.delete_buffers(self.buffers.len() as GLsizei, self.buffers.as_ptr());
            gl.delete_textures(self.textures.len() as GLsizei, self.textures.as_ptr());
            gl.disable(gl::CULL_FACE);
            gl.disable(gl::DEPTH_TEST);
            gl.enable(gl::DITHER);
        }
        if let Some(target) = self.target.take() {
            target.delete(gl);
        }
        crate::exec::clear_errors(gl);
    }
}

fn flatten(v: &[[f32; 3]]) -> Vec<f32> {
    v.iter().flatten().copied().collect()
}

fn compile(gl: &Gl, ty: GLenum, source: &str) -> Result<GLuint, RefGlError> {
    let source = CString::new(source).map_err(|_| RefGlError::InvalidCase("shader source holds NUL".into()))?;
    // SAFETY: the context is current; the source is NUL-terminated (length pointer null).
    unsafe {
        let shader = gl.create_shader(ty);
        let pointer = source.as_ptr();
        gl.shader_source(shader, 1, &pointer, std::ptr::null());
        gl.compile_shader(shader);
        let mut ok = 0;
        gl.get_shaderiv(shader, gl::COMPILE_STATUS, &mut ok);
        if ok == 0 {
            let mut log = vec![0u8; 4096];
            let mut len = 0;
            gl.get_shader_info_log(shader, log.len() as GLsizei, &mut len, log.as_mut_ptr().cast());
            gl.delete_shader(shader);
            log.truncate(len.max(0) as usize);
            return Err(RefGlError::Unsupported(format!(
                "S4 shader does not compile: {}",
                String::from_utf8_lossy(&log)
            )));
        }
        Ok(shader)
    }
}

impl GlReference {
    /// Renders one frame of `scene` at `width`×`height` and reads it back (top row first).
    pub fn render_bench(&mut self, scene: BenchScene, width: u32, height: u32) -> Result<BenchImage, RefGlError> {
        let mut run = BenchRun::new(self, scene, width, height)?;
        run.frame()?;
        run.finish();
        run.read_back()
    }

    /// The timing protocol of SCENES.md: `warmup` frames each followed by `glFinish`, then
    /// `frames` timed frames (per-frame work, draw and `glFinish`); milliseconds per timed frame.
    pub fn time_bench(
        &mut self,
        scene: BenchScene,
        width: u32,
        height: u32,
        warmup: usize,
        frames: usize,
    ) -> Result<Vec<f64>, RefGlError> {
        let mut run = BenchRun::new(self, scene, width, height)?;
        for _ in 0..warmup {
            run.frame()?;
            run.finish();
        }
        let mut times = Vec::with_capacity(frames);
        for _ in 0..frames {
            let start = Instant::now();
            run.frame()?;
            run.finish();
            times.push(start.elapsed().as_secs_f64() * 1000.0);
        }
        Ok(times)
    }
}
