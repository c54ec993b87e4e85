//! Benchmark scenes S0, S1, S1_2pass, S2a, S2b, S3, S4 and S5 of ../shared/bench/SCENES.md and S6 of docs/bench/S6.md in OpenGL on Mesa (OSMesa), drawing the data softgpu-scene's `builtins::bench`, `builtins::bench_shadows` and `builtins::bench_geometry` generate.
//!
//! Each scene is set up once (static VBOs, textures, GLSL programs) and drawn by
//! [`BenchRun::frame`], which does the per-frame work SCENES.md describes (S1 extrudes the shadow
//! volumes on the CPU and uploads them with `glBufferData(GL_STREAM_DRAW)`, S2 renders the shadow
//! map, S3 recomputes the tangent-space light vectors and uploads them with `glBufferSubData`).
//! Choices where SCENES.md leaves one open are those of the two softgpu-scene modules (depth test
//! LESS with writes, white primary colour, alpha 1 everywhere, S1's volume pass through the lit
//! passes' vertex shader); in addition, GL_DITHER is disabled and GL_TEXTURE_CUBE_MAP_SEAMLESS
//! disabled explicitly (the GL default).

use std::ffi::{c_void, CString};
use std::time::Instant;

use softgpu::FramebufferDescriptor;
use softgpu_scene::builtins::bench::{self as data, BenchTorus, Rgba8Level};
use softgpu_scene::builtins::bench_shadows::{self as shadows, Occluder};

use crate::exec::{check, Target};
use crate::gl::{self, GLenum, GLint, GLsizei, GLsizeiptr, GLuint, Gl};
use crate::{GlReference, RefGlError};

/// The benchmark scenes this module draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchScene {
    /// S0 clear_finish: the floor, a clear of colour, depth and stencil.
    S0,
    /// S3 bump_dot3: fixed-function DOT3 bump mapping.
    S3,
    /// S4 reflective_bump: normal map → world-space reflection → cube environment (GLSL).
    S4,
    /// S1 shadow_volumes: z-fail stencil volumes, two-sided stencil in one draw.
    S1,
    /// S1_2pass: the volumes in two draws (cull front INCR_WRAP, cull back DECR_WRAP).
    S1TwoPass,
    /// S2a: shadow map, one `shadow2DProj` (2x2 PCF) per fragment.
    S2a,
    /// S2b: shadow map, 16 `shadow2D` taps per fragment.
    S2b,
    /// S5 fill_overdraw: 16 full-screen premultiplied quads.
    S5,
    /// S6 geometry_field (docs/bench/S6.md): 256 tori, 1,048,576 triangles in one draw.
    S6,
}

impl BenchScene {
    /// The scene of a built-in name (`bench-s3`, `bench-s4`).
    pub fn from_name(name: &str) -> Option<BenchScene> {
        match name {
            "bench-s0" => Some(BenchScene::S0),
            "bench-s3" => Some(BenchScene::S3),
            "bench-s4" => Some(BenchScene::S4),
            "bench-s1" => Some(BenchScene::S1),
            "bench-s1-2pass" => Some(BenchScene::S1TwoPass),
            "bench-s2a" => Some(BenchScene::S2a),
            "bench-s2b" => Some(BenchScene::S2b),
            "bench-s5" => Some(BenchScene::S5),
            "bench-s6" => Some(BenchScene::S6),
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

/// The vertex shader of S1 (all three passes: the volumes go through it too, so their front caps
/// get exactly the depth of the surface).
const S1_VERTEX_SHADER: &str = "#version 120
varying vec3 P;
varying vec3 Nw;
void main() {
    P = gl_Vertex.xyz;
    Nw = gl_Normal;
    gl_Position = gl_ModelViewProjectionMatrix * gl_Vertex;
}
";

/// The vertex shader of S2's eye pass: S1's with the shadow-map coordinates.
const S2_VERTEX_SHADER: &str = "#version 120
uniform mat4 shadowMatrix;
varying vec3 P;
varying vec3 Nw;
varying vec4 sc;
void main() {
    P = gl_Vertex.xyz;
    Nw = gl_Normal;
    sc = shadowMatrix * gl_Vertex;
    gl_Position = gl_ModelViewProjectionMatrix * gl_Vertex;
}
";

/// The lighting model of SCENES.md with the ground's checker; `term` 0 writes `ambient`, 1
/// `direct`, 2 `ambient + direct·spot·shadow` (S2, with `shadowFactor` appended).
const LIT_FRAGMENT_SHADER: &str = "#version 120
uniform vec3 albedo;
uniform int checker;
uniform int term;
uniform vec3 lightPos;
uniform vec3 eye;
uniform vec3 spotDir;
uniform float cosOuter;
uniform float cosInner;
varying vec3 P;
varying vec3 Nw;
float shadowFactor();
void main() {
    vec3 a = albedo;
    if (checker != 0) {
        a *= 1.0 - 0.3 * mod(floor(P.x) + floor(P.z), 2.0);
    }
    vec3 ambient = 0.2 * a;
    if (term == 0) {
        gl_FragColor = vec4(ambient, 1.0);
        return;
    }
    vec3 N = normalize(Nw);
    vec3 L = normalize(lightPos - P);
    vec3 V = normalize(eye - P);
    vec3 H = normalize(L + V);
    float d = max(dot(N, L), 0.0);
    float s = d > 0.0 ? pow(max(dot(N, H), 0.0), 48.0) : 0.0;
    vec3 direct = 0.9 * d * a + 0.5 * s;
    if (term == 1) {
        gl_FragColor = vec4(direct, 1.0);
        return;
    }
    float spot = smoothstep(cosOuter, cosInner, dot(-L, spotDir));
    gl_FragColor = vec4(ambient + direct * spot * shadowFactor(), 1.0);
}
";

/// S1's shadow factor: none.
const NO_SHADOW: &str = "#version 120
float shadowFactor() { return 1.0; }
";

/// S2a's shadow factor: one projective lookup, the hardware 2x2 PCF.
const S2A_SHADOW: &str = "#version 120
uniform sampler2DShadow map;
varying vec4 sc;
float shadowFactor() { return shadow2DProj(map, sc).r; }
";

/// S2b's shadow factor: 16 taps one texel apart, each a 2x2 PCF.
const S2B_SHADOW: &str = "#version 120
uniform sampler2DShadow map;
varying vec4 sc;
float shadowFactor() {
    vec3 p = sc.xyz / sc.w;
    float sum = 0.0;
    for (int i = 0; i < 4; i++) {
        for (int j = 0; j < 4; j++) {
            sum += shadow2D(map, vec3(p.xy + (vec2(float(i), float(j)) - 1.5) / 1024.0, p.z)).r;
        }
    }
    return sum / 16.0;
}
";

/// S6's vertex shader: world P, N and the per-vertex albedo (`gl_Color`).
const S6_VERTEX_SHADER: &str = "#version 120
varying vec3 P;
varying vec3 Nw;
varying vec3 albedo;
void main() {
    P = gl_Vertex.xyz;
    Nw = gl_Normal;
    albedo = gl_Color.rgb;
    gl_Position = gl_ModelViewProjectionMatrix * gl_Vertex;
}
";

/// S6's fragment shader: `ambient + direct` of SCENES.md's lighting model.
const S6_FRAGMENT_SHADER: &str = "#version 120
uniform vec3 lightPos;
uniform vec3 eye;
varying vec3 P;
varying vec3 Nw;
varying vec3 albedo;
void main() {
    vec3 N = normalize(Nw);
    vec3 L = normalize(lightPos - P);
    vec3 V = normalize(eye - P);
    vec3 H = normalize(L + V);
    float d = max(dot(N, L), 0.0);
    float s = d > 0.0 ? pow(max(dot(N, H), 0.0), 48.0) : 0.0;
    vec3 direct = 0.9 * d * albedo + 0.5 * s;
    gl_FragColor = vec4(0.2 * albedo + direct, 1.0);
}
";

/// The fragment shader of S1's volume pass (colour writes are off).
const VOLUME_FRAGMENT_SHADER: &str = "#version 120
void main() { gl_FragColor = vec4(1.0); }
";

/// One object of S1/S2: its static buffers and material.
struct ObjectDraw {
    vbo: GLuint,
    ibo: GLuint,
    count: GLsizei,
    albedo: [f32; 3],
    ground: bool,
}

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
    /// S1/S2's objects in table order.
    objects: Vec<ObjectDraw>,
    /// S1's occluders (adjacency and face normals precomputed).
    occluders: Vec<Occluder>,
    /// S1's per-frame volume buffer.
    volume_buffer: GLuint,
    /// S1's volume program (the lit passes use `program`).
    volume_program: GLuint,
    /// S2's shadow map and its framebuffer object.
    shadow_map: GLuint,
    shadow_framebuffer: GLuint,
    /// S5's (and S6's) index count.
    quad_indices: GLsizei,
    /// S1's instrumented frame: GL_SAMPLES_PASSED queries (volumes z-pass, volumes rasterized,
    /// lit pass), or none.
    queries: Option<[GLuint; 3]>,
}

/// S1's instrumented frame (GL_SAMPLES_PASSED), as SCENES.md measures it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VolumeCounters {
    /// Volume fragments rasterized (the volumes drawn again with depth test ALWAYS).
    pub volume_fragments: u64,
    /// Volume fragments that pass the depth test (z-pass); the rest are the stencil updates.
    pub volume_depth_pass: u64,
    /// Fragments the lit pass writes.
    pub lit_fragments: u64,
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
            torus: if matches!(scene, BenchScene::S3 | BenchScene::S4) {
                data::bench_torus()
            } else {
                BenchTorus {
                    positions: Vec::new(),
                    normals: Vec::new(),
                    uvs: Vec::new(),
                    tangents: Vec::new(),
                    bitangents: Vec::new(),
                    indices: Vec::new(),
                }
            },
            target: None,
            buffers: Vec::new(),
            textures: Vec::new(),
            program: 0,
            lts_buffer: 0,
            objects: Vec::new(),
            occluders: Vec::new(),
            volume_buffer: 0,
            volume_program: 0,
            shadow_map: 0,
            shadow_framebuffer: 0,
            quad_indices: 0,
            queries: None,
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
        // SAFETY: the context is current.
        unsafe {
            gl.pixel_storei(gl::UNPACK_ALIGNMENT, 1);
            gl.disable(gl::DITHER);
            gl.disable(gl::TEXTURE_CUBE_MAP_SEAMLESS);
            gl.viewport(0, 0, self.width as GLsizei, self.height as GLsizei);
            gl.front_face(gl::CCW);
        }
        match self.scene {
            BenchScene::S3 | BenchScene::S4 => self.setup_torus()?,
            BenchScene::S1 | BenchScene::S1TwoPass | BenchScene::S2a | BenchScene::S2b => self.setup_shadows()?,
            BenchScene::S5 => self.setup_fill()?,
            BenchScene::S6 => self.setup_field()?,
            BenchScene::S0 => {}
        }
        check(gl, || format!("{:?} setup", self.scene))
    }

    fn setup_torus(&mut self) -> Result<(), RefGlError> {
        let gl = self.gl();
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
                self.program = self.link_program(S4_VERTEX_SHADER, &[S4_FRAGMENT_SHADER])?;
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
            _ => {}
        }
        Ok(())
    }

    /// S1 and S2: the six objects' static buffers, the programs, and S2's shadow map.
    fn setup_shadows(&mut self) -> Result<(), RefGlError> {
        let gl = self.gl();
        let objects = shadows::shadow_scene_objects();
        self.occluders = shadows::occluders(&objects);
        for o in &objects {
            let vbo = self.buffer(gl::ARRAY_BUFFER, &o.interleaved(), gl::STATIC_DRAW);
            let ibo = self.buffer(gl::ELEMENT_ARRAY_BUFFER, &o.indices, gl::STATIC_DRAW);
            let count = o.indices.len() as GLsizei;
            self.objects.push(ObjectDraw { vbo, ibo, count, albedo: o.albedo, ground: o.ground });
        }
        let shadow = match self.scene {
            BenchScene::S2a => Some(S2A_SHADOW),
            BenchScene::S2b => Some(S2B_SHADOW),
            _ => None,
        };
        match shadow {
            None => {
                self.volume_buffer = self.buffer::<f32>(gl::ARRAY_BUFFER, &[], gl::STREAM_DRAW);
                self.program = self.link_program(S1_VERTEX_SHADER, &[LIT_FRAGMENT_SHADER, NO_SHADOW])?;
                self.volume_program = self.link_program(S1_VERTEX_SHADER, &[VOLUME_FRAGMENT_SHADER])?;
            }
            Some(lookup) => {
                self.program = self.link_program(S2_VERTEX_SHADER, &[LIT_FRAGMENT_SHADER, lookup])?;
                let size = shadows::SHADOW_MAP_SIZE as GLsizei;
                // SAFETY: the context is current; the texture has no data (null pointer).
                unsafe {
                    let mut texture = 0;
                    gl.gen_textures(1, &mut texture);
                    self.textures.push(texture);
                    self.shadow_map = texture;
                    gl.bind_texture(gl::TEXTURE_2D, texture);
                    gl.tex_image_2d(
                        gl::TEXTURE_2D,
                        0,
                        gl::DEPTH_COMPONENT24 as GLint,
                        size,
                        size,
                        0,
                        gl::DEPTH_COMPONENT,
                        gl::UNSIGNED_INT,
                        std::ptr::null(),
                    );
                    for (name, value) in [
                        (gl::TEXTURE_MIN_FILTER, gl::LINEAR),
                        (gl::TEXTURE_MAG_FILTER, gl::LINEAR),
                        (gl::TEXTURE_WRAP_S, gl::CLAMP_TO_EDGE),
                        (gl::TEXTURE_WRAP_T, gl::CLAMP_TO_EDGE),
                        (gl::TEXTURE_COMPARE_MODE, gl::COMPARE_R_TO_TEXTURE),
                        (gl::TEXTURE_COMPARE_FUNC, gl::LEQUAL),
                        (gl::TEXTURE_MAX_LEVEL, 0),
                    ] {
                        gl.tex_parameteri(gl::TEXTURE_2D, name, value as GLint);
                    }
                    gl.bind_texture(gl::TEXTURE_2D, 0);
                    let mut framebuffer = 0;
                    gl.gen_framebuffers(1, &mut framebuffer);
                    self.shadow_framebuffer = framebuffer;
                    gl.bind_framebuffer(gl::FRAMEBUFFER, framebuffer);
                    gl.framebuffer_texture_2d(gl::FRAMEBUFFER, gl::DEPTH_ATTACHMENT, gl::TEXTURE_2D, texture, 0);
                    gl.draw_buffer(gl::NONE);
                    gl.read_buffer(gl::NONE);
                    let status = gl.check_framebuffer_status(gl::FRAMEBUFFER);
                    if status != gl::FRAMEBUFFER_COMPLETE {
                        return Err(RefGlError::IncompleteFramebuffer { status });
                    }
                }
                if let Some(target) = &self.target {
                    target.bind(gl);
                }
            }
        }
        let program = self.program;
        let uniform = |name: &str| uniform_location(gl, program, name);
        let (eye, light, aim) = (shadows::EYE, shadows::LIGHT, shadows::SPOT_AIM);
        let spot = {
            let d = [aim[0] - light[0], aim[1] - light[1], aim[2] - light[2]];
            let len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let inv = 1.0 / len2.sqrt();
            d.map(|c| c * inv)
        };
        let shadow_matrix = shadows::shadow_matrix();
        // SAFETY: the context is current; the matrix is 16 floats.
        unsafe {
            gl.use_program(program);
            gl.uniform_3f(uniform("eye"), eye[0], eye[1], eye[2]);
            gl.uniform_3f(uniform("lightPos"), light[0], light[1], light[2]);
            gl.uniform_3f(uniform("spotDir"), spot[0], spot[1], spot[2]);
            gl.uniform_1f(uniform("cosOuter"), 36f32.to_radians().cos());
            gl.uniform_1f(uniform("cosInner"), 28f32.to_radians().cos());
            gl.uniform_1i(uniform("map"), 0);
            gl.uniform_matrix_4fv(uniform("shadowMatrix"), 1, 0, shadow_matrix.as_ptr());
            gl.use_program(0);
            gl.enable_client_state(gl::VERTEX_ARRAY);
            gl.enable_client_state(gl::NORMAL_ARRAY);
        }
        Ok(())
    }

    /// S5: the quads and the premultiplied texture.
    fn setup_fill(&mut self) -> Result<(), RefGlError> {
        let gl = self.gl();
        let (quads, indices) = shadows::s5_quads();
        let vbo = self.buffer(gl::ARRAY_BUFFER, &quads, gl::STATIC_DRAW);
        let ibo = self.buffer(gl::ELEMENT_ARRAY_BUFFER, &indices, gl::STATIC_DRAW);
        self.quad_indices = indices.len() as GLsizei;
        let texture = self.texture(gl::TEXTURE_2D, &[vec![shadows::s5_texture()]], gl::LINEAR, gl::REPEAT);
        // SAFETY: the context is current; the pointers are offsets into the bound VBO.
        unsafe {
            gl.bind_buffer(gl::ARRAY_BUFFER, vbo);
            gl.bind_buffer(gl::ELEMENT_ARRAY_BUFFER, ibo);
            gl.enable_client_state(gl::VERTEX_ARRAY);
            gl.vertex_pointer(2, gl::FLOAT, 16, std::ptr::null());
            gl.active_texture(gl::TEXTURE0);
            gl.client_active_texture(gl::TEXTURE0);
            gl.enable_client_state(gl::TEXTURE_COORD_ARRAY);
            gl.tex_coord_pointer(2, gl::FLOAT, 16, 8 as *const c_void);
            gl.enable(gl::TEXTURE_2D);
            gl.bind_texture(gl::TEXTURE_2D, texture);
            gl.tex_envi(gl::TEXTURE_ENV, gl::TEXTURE_ENV_MODE, gl::REPLACE as GLint);
            gl.matrix_mode(gl::PROJECTION);
            gl.load_identity();
            gl.matrix_mode(gl::MODELVIEW);
            gl.load_identity();
            gl.disable(gl::DEPTH_TEST);
            gl.disable(gl::CULL_FACE);
            gl.enable(gl::BLEND);
            gl.blend_func_separate(gl::ONE, gl::ONE_MINUS_SRC_ALPHA, gl::ONE, gl::ONE_MINUS_SRC_ALPHA);
        }
        Ok(())
    }

    /// S6: the field in one static VBO (pos3, nrm3, rgb3) and index buffer, its program and
    /// matrices.
    fn setup_field(&mut self) -> Result<(), RefGlError> {
        use softgpu_scene::builtins::bench_geometry as field;
        let gl = self.gl();
        let geometry = field::geometry_field();
        let vbo = self.buffer(gl::ARRAY_BUFFER, &geometry.interleaved(), gl::STATIC_DRAW);
        let ibo = self.buffer(gl::ELEMENT_ARRAY_BUFFER, &geometry.indices, gl::STATIC_DRAW);
        self.quad_indices = geometry.indices.len() as GLsizei;
        self.program = self.link_program(S6_VERTEX_SHADER, &[S6_FRAGMENT_SHADER])?;
        let program = self.program;
        let uniform = |name: &str| uniform_location(gl, program, name);
        let stride = (field::VERTEX_FLOATS * 4) as GLsizei;
        let (eye, light) = (field::EYE, field::LIGHT);
        // SAFETY: the context is current; the pointers are offsets into the bound VBO and local
        // matrices of 16 floats.
        unsafe {
            gl.bind_buffer(gl::ARRAY_BUFFER, vbo);
            gl.bind_buffer(gl::ELEMENT_ARRAY_BUFFER, ibo);
            gl.enable_client_state(gl::VERTEX_ARRAY);
            gl.vertex_pointer(3, gl::FLOAT, stride, std::ptr::null());
            gl.enable_client_state(gl::NORMAL_ARRAY);
            gl.normal_pointer(gl::FLOAT, stride, 12 as *const c_void);
            gl.enable_client_state(gl::COLOR_ARRAY);
            gl.color_pointer(3, gl::FLOAT, stride, 24 as *const c_void);
            gl.matrix_mode(gl::PROJECTION);
            gl.load_matrixf(field::projection_matrix(self.width, self.height).as_ptr());
            gl.matrix_mode(gl::MODELVIEW);
            gl.load_matrixf(field::view_matrix().as_ptr());
            gl.enable(gl::CULL_FACE);
            gl.cull_face(gl::BACK);
            gl.enable(gl::DEPTH_TEST);
            gl.depth_func(gl::LESS);
            gl.depth_mask(1);
            gl.use_program(program);
            gl.uniform_3f(uniform("eye"), eye[0], eye[1], eye[2]);
            gl.uniform_3f(uniform("lightPos"), light[0], light[1], light[2]);
        }
        Ok(())
    }

    /// Draws the six objects of S1/S2 with `program` (`term` as in the lit shader).
    fn draw_objects(&self, term: GLint) {
        let gl = self.gl();
        let program = self.program;
        let (albedo, checker, term_location) = (
            uniform_location(gl, program, "albedo"),
            uniform_location(gl, program, "checker"),
            uniform_location(gl, program, "term"),
        );
        let stride = (shadows::VERTEX_FLOATS * 4) as GLsizei;
        // SAFETY: the context is current; the pointers are offsets into the bound buffers.
        unsafe {
            gl.use_program(program);
            gl.uniform_1i(term_location, term);
            for o in &self.objects {
                gl.uniform_3f(albedo, o.albedo[0], o.albedo[1], o.albedo[2]);
                gl.uniform_1i(checker, GLint::from(o.ground));
                gl.bind_buffer(gl::ARRAY_BUFFER, o.vbo);
                gl.vertex_pointer(3, gl::FLOAT, stride, std::ptr::null());
                gl.normal_pointer(gl::FLOAT, stride, 12 as *const c_void);
                gl.bind_buffer(gl::ELEMENT_ARRAY_BUFFER, o.ibo);
                gl.draw_elements(gl::TRIANGLES, o.count, gl::UNSIGNED_INT, std::ptr::null());
            }
        }
    }

    /// S1's frame after the clear: ambient + depth, the volumes into stencil, the lit pass.
    fn frame_volumes(&mut self) {
        let gl = self.gl();
        let volumes = shadows::shadow_volumes(&self.occluders, shadows::LIGHT);
        let vertices = &volumes.vertices[..];
        // SAFETY: the context is current; buffers and pointers are valid for the sizes given.
        unsafe {
            gl.matrix_mode(gl::PROJECTION);
            gl.load_matrixf(shadows::infinite_projection_matrix(self.width, self.height).as_ptr());
            gl.matrix_mode(gl::MODELVIEW);
            gl.load_matrixf(shadows::view_matrix().as_ptr());
            // Pass 1: ambient and depth.
            gl.enable(gl::CULL_FACE);
            gl.cull_face(gl::BACK);
            gl.enable(gl::DEPTH_TEST);
            gl.depth_func(gl::LESS);
            gl.depth_mask(1);
            gl.disable(gl::STENCIL_TEST);
            gl.disable(gl::BLEND);
            gl.color_mask(1, 1, 1, 1);
        }
        self.draw_objects(0);
        // SAFETY: as above.
        unsafe {
            // Pass 2: the volumes, z-fail.
            gl.bind_buffer(gl::ARRAY_BUFFER, self.volume_buffer);
            gl.buffer_data(
                gl::ARRAY_BUFFER,
                std::mem::size_of_val(vertices) as GLsizeiptr,
                vertices.as_ptr().cast(),
                gl::STREAM_DRAW,
            );
            gl.disable_client_state(gl::NORMAL_ARRAY);
            gl.vertex_pointer(4, gl::FLOAT, 16, std::ptr::null());
            gl.use_program(self.volume_program);
            gl.color_mask(0, 0, 0, 0);
            gl.depth_mask(0);
            gl.enable(gl::STENCIL_TEST);
            gl.stencil_func_separate(gl::FRONT_AND_BACK, gl::ALWAYS, 0, !0);
            let count = volumes.triangle_count() as GLsizei * 3;
            if let Some(q) = self.queries {
                gl.begin_query(gl::SAMPLES_PASSED, q[0]);
            }
            if self.scene == BenchScene::S1 {
                gl.disable(gl::CULL_FACE);
                gl.stencil_op_separate(gl::BACK, gl::KEEP, gl::INCR_WRAP, gl::KEEP);
                gl.stencil_op_separate(gl::FRONT, gl::KEEP, gl::DECR_WRAP, gl::KEEP);
                gl.draw_arrays(gl::TRIANGLES, 0, count);
            } else {
                gl.cull_face(gl::FRONT);
                gl.stencil_op_separate(gl::FRONT_AND_BACK, gl::KEEP, gl::INCR_WRAP, gl::KEEP);
                gl.draw_arrays(gl::TRIANGLES, 0, count);
                gl.cull_face(gl::BACK);
                gl.stencil_op_separate(gl::FRONT_AND_BACK, gl::KEEP, gl::DECR_WRAP, gl::KEEP);
                gl.draw_arrays(gl::TRIANGLES, 0, count);
            }
            if let Some(q) = self.queries {
                gl.end_query(gl::SAMPLES_PASSED);
                // Every volume fragment: the volumes again, depth test ALWAYS, stencil kept.
                gl.disable(gl::CULL_FACE);
                gl.stencil_op_separate(gl::FRONT_AND_BACK, gl::KEEP, gl::KEEP, gl::KEEP);
                gl.depth_func(gl::ALWAYS);
                gl.begin_query(gl::SAMPLES_PASSED, q[1]);
                gl.draw_arrays(gl::TRIANGLES, 0, count);
                gl.end_query(gl::SAMPLES_PASSED);
            }
            gl.enable_client_state(gl::NORMAL_ARRAY);
            // Pass 3: lit where stencil = 0, added.
            gl.enable(gl::CULL_FACE);
            gl.cull_face(gl::BACK);
            gl.color_mask(1, 1, 1, 1);
            gl.stencil_func_separate(gl::FRONT_AND_BACK, gl::EQUAL, 0, !0);
            gl.stencil_op_separate(gl::FRONT_AND_BACK, gl::KEEP, gl::KEEP, gl::KEEP);
            gl.depth_func(gl::LEQUAL);
            gl.enable(gl::BLEND);
            gl.blend_func_separate(gl::ONE, gl::ONE, gl::ONE, gl::ONE);
            if let Some(q) = self.queries {
                gl.begin_query(gl::SAMPLES_PASSED, q[2]);
            }
        }
        self.draw_objects(1);
        // SAFETY: as above.
        unsafe {
            if self.queries.is_some() {
                gl.end_query(gl::SAMPLES_PASSED);
            }
            gl.disable(gl::BLEND);
            gl.disable(gl::STENCIL_TEST);
            gl.depth_func(gl::LESS);
            gl.depth_mask(1);
        }
    }

    /// S2's frame: the shadow map, then (after the clear of the caller's `clear`) the eye pass.
    fn frame_shadow_map(&mut self) {
        let gl = self.gl();
        let size = shadows::SHADOW_MAP_SIZE as GLsizei;
        let (factor, units) = shadows::SHADOW_OFFSET;
        // SAFETY: the context is current; pointers are to local matrices.
        unsafe {
            gl.bind_framebuffer(gl::FRAMEBUFFER, self.shadow_framebuffer);
            gl.viewport(0, 0, size, size);
            gl.clear_depth(1.0);
            gl.clear(gl::DEPTH_BUFFER_BIT);
            gl.matrix_mode(gl::PROJECTION);
            gl.load_matrixf(shadows::light_projection_matrix().as_ptr());
            gl.matrix_mode(gl::MODELVIEW);
            gl.load_matrixf(shadows::light_view_matrix().as_ptr());
            gl.enable(gl::CULL_FACE);
            gl.cull_face(gl::FRONT);
            gl.enable(gl::DEPTH_TEST);
            gl.depth_func(gl::LESS);
            gl.depth_mask(1);
            gl.enable(gl::POLYGON_OFFSET_FILL);
            gl.polygon_offset(factor, units);
            gl.use_program(0);
            let stride = (shadows::VERTEX_FLOATS * 4) as GLsizei;
            for o in &self.objects {
                gl.bind_buffer(gl::ARRAY_BUFFER, o.vbo);
                gl.vertex_pointer(3, gl::FLOAT, stride, std::ptr::null());
                gl.normal_pointer(gl::FLOAT, stride, 12 as *const c_void);
                gl.bind_buffer(gl::ELEMENT_ARRAY_BUFFER, o.ibo);
                gl.draw_elements(gl::TRIANGLES, o.count, gl::UNSIGNED_INT, std::ptr::null());
            }
            gl.disable(gl::POLYGON_OFFSET_FILL);
            gl.cull_face(gl::BACK);
        }
        if let Some(target) = &self.target {
            target.bind(gl);
        }
        // SAFETY: as above.
        unsafe {
            gl.viewport(0, 0, self.width as GLsizei, self.height as GLsizei);
            gl.matrix_mode(gl::PROJECTION);
            gl.load_matrixf(shadows::s2_projection_matrix(self.width, self.height).as_ptr());
            gl.matrix_mode(gl::MODELVIEW);
            gl.load_matrixf(shadows::view_matrix().as_ptr());
        }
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

    /// Links a program of one vertex shader and the fragment shaders `fragment` (one `main`).
    fn link_program(&self, vertex: &str, fragment: &[&str]) -> Result<GLuint, RefGlError> {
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
        let mut shaders = vec![compile(gl, gl::VERTEX_SHADER, vertex)?];
        for source in fragment {
            match compile(gl, gl::FRAGMENT_SHADER, source) {
                Ok(fs) => shaders.push(fs),
                Err(e) => {
                    // SAFETY: the context is current; the shaders were created above.
                    unsafe { shaders.iter().for_each(|&s| gl.delete_shader(s)) };
                    return Err(e);
                }
            }
        }
        // SAFETY: the context is current; the shaders were created above.
        unsafe {
            let program = gl.create_program();
            for &shader in &shaders {
                gl.attach_shader(program, shader);
            }
            gl.link_program(program);
            for &shader in &shaders {
                gl.delete_shader(shader);
            }
            let mut ok = 0;
            gl.get_programiv(program, gl::LINK_STATUS, &mut ok);
            if ok == 0 {
                let log = info_log(|size, len, buf| gl.get_program_info_log(program, size, len, buf));
                gl.delete_program(program);
                return Err(RefGlError::Unsupported(format!("benchmark program does not link: {log}")));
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
        if matches!(self.scene, BenchScene::S2a | BenchScene::S2b) {
            self.frame_shadow_map();
        }
        let c = data::CLEAR_COLOR;
        // SAFETY: the context is current.
        unsafe {
            gl.clear_color(c[0], c[1], c[2], c[3]);
            gl.clear_depth(1.0);
            gl.clear_stencil(0);
            gl.clear(gl::COLOR_BUFFER_BIT | gl::DEPTH_BUFFER_BIT | gl::STENCIL_BUFFER_BIT);
        }
        match self.scene {
            BenchScene::S3 | BenchScene::S4 => {
                let count = self.torus.indices.len() as GLsizei;
                // SAFETY: the context is current; indices come from the bound element buffer.
                unsafe { gl.draw_elements(gl::TRIANGLES, count, gl::UNSIGNED_INT, std::ptr::null()) }
            }
            BenchScene::S1 | BenchScene::S1TwoPass => self.frame_volumes(),
            BenchScene::S2a | BenchScene::S2b => {
                // SAFETY: the context is current; the shadow map was made at setup.
                unsafe {
                    gl.active_texture(gl::TEXTURE0);
                    gl.bind_texture(gl::TEXTURE_2D, self.shadow_map);
                }
                self.draw_objects(2);
                // SAFETY: the context is current.
                unsafe { gl.bind_texture(gl::TEXTURE_2D, 0) };
            }
            BenchScene::S0 => {}
            BenchScene::S5 | BenchScene::S6 => {
                let count = self.quad_indices;
                // SAFETY: the context is current; indices come from the bound element buffer.
                unsafe { gl.draw_elements(gl::TRIANGLES, count, gl::UNSIGNED_INT, std::ptr::null()) }
            }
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
            for program in [self.program, self.volume_program] {
                if program != 0 {
                    gl.delete_program(program);
                }
            }
            if self.shadow_framebuffer != 0 {
                gl.bind_framebuffer(gl::FRAMEBUFFER, 0);
                gl.delete_framebuffers(1, &self.shadow_framebuffer);
            }
            gl.disable(gl::BLEND);
            gl.disable(gl::STENCIL_TEST);
            gl.disable(gl::POLYGON_OFFSET_FILL);
            gl.stencil_func_separate(gl::FRONT_AND_BACK, gl::ALWAYS, 0, !0);
            gl.stencil_op_separate(gl::FRONT_AND_BACK, gl::KEEP, gl::KEEP, gl::KEEP);
            gl.blend_func_separate(gl::ONE, gl::ZERO, gl::ONE, gl::ZERO);
            gl.color_mask(1, 1, 1, 1);
            gl.depth_mask(1);
            gl.depth_func(gl::LESS);
            gl.cull_face(gl::BACK);
            gl.matrix_mode(gl::PROJECTION);
            gl.load_identity();
            gl.matrix_mode(gl::MODELVIEW);
            gl.load_identity();
            for unit in (0..3).rev() {
                gl.active_texture(gl::TEXTURE0 + unit);
                gl.disable(gl::TEXTURE_2D);
                gl.disable(gl::TEXTURE_CUBE_MAP);
                gl.tex_envi(gl::TEXTURE_ENV, gl::TEXTURE_ENV_MODE, gl::MODULATE as GLint);
                gl.client_active_texture(gl::TEXTURE0 + unit);
                gl.disable_client_state(gl::TEXTURE_COORD_ARRAY);
            }
            gl.disable_client_state(gl::COLOR_ARRAY);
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

fn uniform_location(gl: &Gl, program: GLuint, name: &str) -> GLint {
    let name = CString::new(name).expect("no NUL");
    // SAFETY: the context is current and the name NUL-terminated.
    unsafe { gl.get_uniform_location(program, name.as_ptr()) }
}

/// A shader's or program's info log, read through `get` (glGetShaderInfoLog or
/// glGetProgramInfoLog with the object bound in).
///
/// # Safety
/// The context is current and `get` names a live object.
unsafe fn info_log(get: impl FnOnce(GLsizei, &mut GLsizei, *mut std::ffi::c_char)) -> String {
    let mut log = vec![0u8; 4096];
    let mut len = 0;
    get(log.len() as GLsizei, &mut len, log.as_mut_ptr().cast());
    log.truncate(len.max(0) as usize);
    String::from_utf8_lossy(&log).into_owned()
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
            let log = info_log(|size, len, buf| gl.get_shader_info_log(shader, size, len, buf));
            gl.delete_shader(shader);
            return Err(RefGlError::Unsupported(format!("benchmark shader does not compile: {log}")));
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

    /// S1's (or S1_2pass's) instrumented frame at `width`×`height`: GL_SAMPLES_PASSED around the
    /// volume pass (z-pass), around the volumes drawn again with depth test ALWAYS (all volume
    /// fragments) and around the lit pass.
    pub fn bench_volume_counters(
        &mut self,
        scene: BenchScene,
        width: u32,
        height: u32,
    ) -> Result<VolumeCounters, RefGlError> {
        if !matches!(scene, BenchScene::S1 | BenchScene::S1TwoPass) {
            return Err(RefGlError::InvalidCase(format!("{scene:?} has no shadow volumes")));
        }
        let mut run = BenchRun::new(self, scene, width, height)?;
        let gl = run.gl();
        let mut q = [0; 3];
        // SAFETY: the context is current; the queries are written into a local array.
        unsafe { gl.gen_queries(3, q.as_mut_ptr()) };
        run.queries = Some(q);
        let result = run.frame();
        run.finish();
        // SAFETY: the context is current; the queries have ended (glFinish above).
        let counts = unsafe { q.map(|id| gl.query_result(id)) };
        // SAFETY: the names were generated above.
        unsafe { gl.delete_queries(3, q.as_ptr()) };
        result?;
        Ok(VolumeCounters { volume_depth_pass: counts[0], volume_fragments: counts[1], lit_fragments: counts[2] })
    }

    /// The timing protocol of SCENES.md: the scene set up once (static buffers, textures,
    /// programs), `warmup` frames each followed by `glFinish`, then `frames` timed frames, each
    /// `t = now(); frame(); glFinish(); dt` (per-frame CPU work, uploads, draws, `glFinish`). The
    /// last timed frame is read back after the timed loop.
    pub fn time_bench(
        &mut self,
        scene: BenchScene,
        width: u32,
        height: u32,
        warmup: usize,
        frames: usize,
    ) -> Result<BenchTiming, RefGlError> {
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
        Ok(BenchTiming { frame_ms: times, last_frame: run.read_back()? })
    }
}

/// What [`GlReference::time_bench`] measured.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchTiming {
    /// Wall time of each timed frame in milliseconds, in order.
    pub frame_ms: Vec<f64>,
    /// The last timed frame (empty pixels when no frame was timed).
    pub last_frame: BenchImage,
}

/// SCENES.md's image rule: at most 1 % of pixels differ by more than 8/255 in some channel, at
/// most 5 % by more than 2/255.
pub const ACCEPTANCE_RULE: (f64, f64) = (0.01, 0.05);

/// Two RGBA8 images compared pixel by pixel (largest channel difference).
#[derive(Clone, Debug, PartialEq)]
pub struct ImageComparison {
    /// Fraction of pixels differing by more than 8/255.
    pub over_8: f64,
    /// Fraction of pixels differing by more than 2/255.
    pub over_2: f64,
    /// A diff image: grey where within 2/255 (the first image dimmed), yellow over 2/255, red over 8/255.
    pub diff: Vec<u8>,
}

impl ImageComparison {
    /// True when the images meet SCENES.md's acceptance rule ([`ACCEPTANCE_RULE`]).
    pub fn images_match(&self) -> bool {
        self.over_8 <= ACCEPTANCE_RULE.0 && self.over_2 <= ACCEPTANCE_RULE.1
    }
}

/// Compares two RGBA8 images of the same size (`None` when their lengths differ or are not whole
/// pixels; two empty images compare as equal).
pub fn compare_images(a: &[u8], b: &[u8]) -> Option<ImageComparison> {
    if a.len() != b.len() || !a.len().is_multiple_of(4) {
        return None;
    }
    let pixels = (a.len() / 4).max(1) as f64;
    let (mut over8, mut over2) = (0u64, 0u64);
    let mut diff = Vec::with_capacity(a.len());
    for (pa, pb) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        let d = pa.iter().zip(pb).map(|(x, y)| x.abs_diff(*y)).max().unwrap_or(0);
        over8 += u64::from(d > 8);
        over2 += u64::from(d > 2);
        diff.extend_from_slice(&match d {
            0..=2 => [pa[0] / 4, pa[1] / 4, pa[2] / 4, 255],
            3..=8 => [255, 220, 0, 255],
            _ => [255, 0, 0, 255],
        });
    }
    Some(ImageComparison { over_8: over8 as f64 / pixels, over_2: over2 as f64 / pixels, diff })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compare_counts_pixels_over_each_threshold() {
        let a = [10u8, 10, 10, 255, 10, 10, 10, 255, 10, 10, 10, 255, 10, 10, 10, 255];
        let mut b = a;
        b[0] = 13; // pixel 0: 3 over, > 2 only
        b[6] = 19; // pixel 1: 9 over, > 8 and > 2
        b[8] = 12; // pixel 2: 2, within
        let c = compare_images(&a, &b).expect("same size");
        assert_eq!((c.over_8, c.over_2), (0.25, 0.5));
        assert!(!c.images_match());
        assert_eq!(&c.diff[0..4], &[255, 220, 0, 255]);
        assert_eq!(&c.diff[4..8], &[255, 0, 0, 255]);
        assert!(compare_images(&a, &a).expect("same").images_match());
        assert!(compare_images(&a, &a[..8]).is_none());
    }
}
