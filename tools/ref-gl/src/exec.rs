//! Executing a case through GL: the framebuffer object, the commands (state, texture units (see
//! `textures`), colour sum and fog, transform, lighting, geometry, occlusion queries per pass) and
//! the readback.

use std::ffi::c_void;
use std::mem::{offset_of, size_of};

use softgpu::{
    BlendEquation, BlendFactor, ClearCommand, ColorFormat, ColorMask, ColorMaterialMode, CompareFunction, CullMode,
    DepthFormat, Face, FogCoordinate, FogMode, FramebufferDescriptor, FrontFace, Light, Material, Rect, RenderState,
    ShadeModel, StencilOperation, Topology, MAX_TARGET_SIZE,
};
use softgpu_cases::{Case, CaseCommand, CaseDraw, CaseOutput};

use crate::gl::{self, GLenum, GLint, GLsizei, GLuint, Gl};
use crate::textures::{self, Limits, Textures};
use crate::RefGlError;

/// GL_MAX_LIGHTS and GL_MAX_CLIP_PLANES of the fixed-function pipeline ref-gl drives.
const MAX_LIGHTS: usize = 8;
const MAX_CLIP_PLANES: usize = 8;

/// Reports the pending GL error, if any, as happening `during` something.
pub(crate) fn check(gl: &Gl, during: impl FnOnce() -> String) -> Result<(), RefGlError> {
    // SAFETY: the context is current (every caller runs inside a GlReference method).
    let code = unsafe { gl.get_error() };
    if code == gl::NO_ERROR {
        Ok(())
    } else {
        // Drain further flags so they are not blamed on a later command.
        clear_errors(gl);
        Err(RefGlError::Gl { during: during(), code })
    }
}

/// Discards every pending GL error flag.
pub(crate) fn clear_errors(gl: &Gl) {
    for _ in 0..16 {
        // SAFETY: the context is current.
        if unsafe { gl.get_error() } == gl::NO_ERROR {
            break;
        }
    }
}

/// Rejects what GL cannot run faithfully, before touching any GL state.
pub(crate) fn validate(gl: &Gl, case: &Case, limits: Limits) -> Result<(), RefGlError> {
    let desc = &case.framebuffer;
    if desc.width == 0 || desc.height == 0 || desc.width > MAX_TARGET_SIZE || desc.height > MAX_TARGET_SIZE {
        return Err(RefGlError::InvalidCase(format!(
            "target size {}x{} outside 1..={MAX_TARGET_SIZE}",
            desc.width, desc.height
        )));
    }
    if desc.stencil_bits != 0 && desc.stencil_bits != 8 {
        return Err(RefGlError::Unsupported(format!(
            "{} stencil bits (GL renderbuffers have 0 or 8)",
            desc.stencil_bits
        )));
    }
    for (index, command) in case.commands.iter().enumerate() {
        let CaseCommand::Draw(draw) = command else {
            continue;
        };
        let invalid = |what: String| RefGlError::InvalidCase(format!("command {index} (draw): {what}"));
        if draw.lighting.lights.len() > MAX_LIGHTS {
            return Err(RefGlError::Unsupported(format!(
                "command {index} (draw): {} lights, GL has {MAX_LIGHTS}",
                draw.lighting.lights.len()
            )));
        }
        if draw.clip_planes.len() > MAX_CLIP_PLANES {
            return Err(RefGlError::Unsupported(format!(
                "command {index} (draw): {} clip planes, GL has {MAX_CLIP_PLANES}",
                draw.clip_planes.len()
            )));
        }
        let offset = &draw.state.polygon_offset;
        if offset.enabled && offset.clamp != 0.0 && !gl.has_polygon_offset_clamp() {
            return Err(RefGlError::Unsupported(format!(
                "command {index} (draw): polygon offset clamp without glPolygonOffsetClampEXT"
            )));
        }
        if let Some(fog) = &draw.fog {
            if let FogMode::Exp { density } | FogMode::Exp2 { density } = fog.mode {
                if density < 0.0 || density.is_nan() {
                    return Err(invalid(format!("fog density {density} (GL: INVALID_VALUE below 0)")));
                }
            }
        }
        if let Some(indices) = &draw.indices {
            if let Some(&bad) = indices.iter().find(|&&i| i as usize >= draw.vertices.len()) {
                return Err(invalid(format!("index {bad} out of range for {} vertices", draw.vertices.len())));
            }
        }
        if draw.vertices.len() > i32::MAX as usize || draw.indices.as_ref().is_some_and(|i| i.len() > i32::MAX as usize)
        {
            return Err(invalid("too many vertices".into()));
        }
    }
    textures::validate(case, limits)
}

/// A framebuffer object with its renderbuffers, bound for drawing and reading.
pub(crate) struct Target {
    desc: FramebufferDescriptor,
    framebuffer: GLuint,
    renderbuffers: Vec<GLuint>,
}

impl Target {
    /// Creates and binds the framebuffer object of `desc` (validated by [`validate`]).
    pub(crate) fn create(gl: &Gl, desc: &FramebufferDescriptor) -> Result<Target, RefGlError> {
        let mut target = Target { desc: *desc, framebuffer: 0, renderbuffers: Vec::new() };
        // SAFETY: the context is current; the pointer is to a local.
        unsafe {
            gl.gen_framebuffers(1, &mut target.framebuffer);
            gl.bind_framebuffer(gl::FRAMEBUFFER, target.framebuffer);
        }
        match target.attach(gl) {
            Ok(()) => Ok(target),
            Err(e) => {
                target.delete(gl);
                Err(e)
            }
        }
    }

    fn attach(&mut self, gl: &Gl) -> Result<(), RefGlError> {
        let desc = self.desc;
        if let Some(format) = desc.color {
            let internal = match format {
                ColorFormat::Rgba8 => gl::RGBA8,
                ColorFormat::Rgba32F => gl::RGBA32F,
            };
            self.renderbuffer(gl, internal, &[gl::COLOR_ATTACHMENT0]);
        }
        let stencil = desc.stencil_bits == 8;
        match (desc.depth, stencil) {
            (Some(DepthFormat::D24), true) => {
                self.renderbuffer(gl, gl::DEPTH24_STENCIL8, &[gl::DEPTH_ATTACHMENT, gl::STENCIL_ATTACHMENT])
            }
            (Some(DepthFormat::D32F), true) => {
                self.renderbuffer(gl, gl::DEPTH32F_STENCIL8, &[gl::DEPTH_ATTACHMENT, gl::STENCIL_ATTACHMENT])
            }
            (Some(DepthFormat::D24), false) => self.renderbuffer(gl, gl::DEPTH_COMPONENT24, &[gl::DEPTH_ATTACHMENT]),
            (Some(DepthFormat::D32F), false) => self.renderbuffer(gl, gl::DEPTH_COMPONENT32F, &[gl::DEPTH_ATTACHMENT]),
            (None, true) => self.renderbuffer(gl, gl::STENCIL_INDEX8, &[gl::STENCIL_ATTACHMENT]),
            (None, false) => {
                // No buffers at all: ARB_framebuffer_no_attachments gives the FBO its size.
                // SAFETY: the context is current and the framebuffer bound.
                unsafe {
                    gl.framebuffer_parameteri(gl::FRAMEBUFFER, gl::FRAMEBUFFER_DEFAULT_WIDTH, desc.width as GLint);
                    gl.framebuffer_parameteri(gl::FRAMEBUFFER, gl::FRAMEBUFFER_DEFAULT_HEIGHT, desc.height as GLint);
                }
            }
        }
        let buffer = if desc.color.is_some() { gl::COLOR_ATTACHMENT0 } else { gl::NONE };
        // SAFETY: the context is current and the framebuffer bound.
        let status = unsafe {
            gl.draw_buffer(buffer);
            gl.read_buffer(buffer);
            gl.check_framebuffer_status(gl::FRAMEBUFFER)
        };
        check(gl, || "framebuffer setup".into())?;
        if status != gl::FRAMEBUFFER_COMPLETE {
            return Err(RefGlError::IncompleteFramebuffer { status });
        }
        Ok(())
    }

    fn renderbuffer(&mut self, gl: &Gl, internal_format: GLenum, attachments: &[GLenum]) {
        let mut renderbuffer = 0;
        // SAFETY: the context is current and this target's framebuffer bound.
        unsafe {
            gl.gen_renderbuffers(1, &mut renderbuffer);
            gl.bind_renderbuffer(gl::RENDERBUFFER, renderbuffer);
            gl.renderbuffer_storage(
                gl::RENDERBUFFER,
                internal_format,
                self.desc.width as GLsizei,
                self.desc.height as GLsizei,
            );
            for &attachment in attachments {
                gl.framebuffer_renderbuffer(gl::FRAMEBUFFER, attachment, gl::RENDERBUFFER, renderbuffer);
            }
            gl.bind_renderbuffer(gl::RENDERBUFFER, 0);
        }
        self.renderbuffers.push(renderbuffer);
    }

    /// Binds the framebuffer object again (after drawing into another one).
    pub(crate) fn bind(&self, gl: &Gl) {
        // SAFETY: the context is current; the framebuffer was generated by it.
        unsafe { gl.bind_framebuffer(gl::FRAMEBUFFER, self.framebuffer) }
    }

    /// Unbinds and deletes the framebuffer object and its renderbuffers.
    pub(crate) fn delete(self, gl: &Gl) {
        // SAFETY: the context is current; the names were generated by it.
        unsafe {
            gl.bind_framebuffer(gl::FRAMEBUFFER, 0);
            gl.delete_framebuffers(1, &self.framebuffer);
            gl.delete_renderbuffers(self.renderbuffers.len() as GLsizei, self.renderbuffers.as_ptr());
        }
    }

    /// Reads every buffer back (after `glFinish`), rows bottom-up.
    pub(crate) fn read_back(&self, gl: &Gl, samples_passed: Vec<u64>) -> Result<CaseOutput, RefGlError> {
        let FramebufferDescriptor { width, height, color, depth, stencil_bits } = self.desc;
        let pixels = width as usize * height as usize;
        let read = |format: GLenum, ty: GLenum, data: *mut c_void| {
            // SAFETY: `data` holds `pixels` elements of the size GL writes for format/type with
            // pack alignment 1.
            unsafe { gl.read_pixels(0, 0, width as GLsizei, height as GLsizei, format, ty, data) }
        };
        // SAFETY: the context is current.
        unsafe {
            gl.finish();
            gl.pixel_storei(gl::PACK_ALIGNMENT, 1);
        }
        let mut output = CaseOutput {
            width,
            height,
            color_rgba8: None,
            color_f32: None,
            depth: None,
            stencil: None,
            samples_passed,
        };
        match color {
            Some(ColorFormat::Rgba8) => {
                let mut data = vec![0u8; pixels * 4];
                read(gl::RGBA, gl::UNSIGNED_BYTE, data.as_mut_ptr().cast());
                output.color_rgba8 = Some(data);
            }
            Some(ColorFormat::Rgba32F) => {
                let mut data = vec![[0f32; 4]; pixels];
                read(gl::RGBA, gl::FLOAT, data.as_mut_ptr().cast());
                output.color_f32 = Some(data);
            }
            None => {}
        }
        match depth {
            Some(DepthFormat::D24) => {
                // GL scales depth to the full 32 bits; the top 24 are the stored value.
                let mut data = vec![0u32; pixels];
                read(gl::DEPTH_COMPONENT, gl::UNSIGNED_INT, data.as_mut_ptr().cast());
                output.depth = Some(data.into_iter().map(|d| d >> 8).collect());
            }
            Some(DepthFormat::D32F) => {
                let mut data = vec![0f32; pixels];
                read(gl::DEPTH_COMPONENT, gl::FLOAT, data.as_mut_ptr().cast());
                output.depth = Some(data.into_iter().map(f32::to_bits).collect());
            }
            None => {}
        }
        if stencil_bits > 0 {
            let mut data = vec![0u32; pixels];
            read(gl::STENCIL_INDEX, gl::UNSIGNED_INT, data.as_mut_ptr().cast());
            output.stencil = Some(data);
        }
        check(gl, || "readback".into())?;
        Ok(output)
    }
}

/// One vertex as GL reads it from the arrays.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub(crate) struct Vertex {
    position: [f32; 4],
    color: [f32; 4],
    normal: [f32; 3],
}

/// The secondary colour and fog coordinate of one vertex, in their own array: given only to draws
/// that read them (colour sum or fog), so other draws fetch what they did before.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub(crate) struct Extra {
    /// glSecondaryColorPointer takes 3 components (alpha is 1).
    secondary: [f32; 3],
    fog: f32,
}

const EXTRA_STRIDE: GLsizei = size_of::<Extra>() as GLsizei;

const STRIDE: GLsizei = size_of::<Vertex>() as GLsizei;
/// Bytes of one texture coordinate set (s, t, r, q).
const TEXCOORD_SIZE: usize = size_of::<[f32; 4]>();

fn vertices(draw: &CaseDraw) -> Vec<Vertex> {
    draw.vertices.iter().map(|v| Vertex { position: v.position, color: v.color, normal: v.normal }).collect()
}

/// The secondary colours and fog coordinates of `draw`, when the colour sum or fog may read them.
/// (Other draws leave the arrays disabled; GL's current values are then unused.)
fn extras(draw: &CaseDraw) -> Option<Vec<Extra>> {
    (draw.color_sum || draw.fog.is_some()).then(|| {
        draw.vertices
            .iter()
            .map(|v| {
                let [r, g, b, _] = v.secondary_color;
                Extra { secondary: [r, g, b], fog: v.fog_coordinate }
            })
            .collect()
    })
}

/// The texture coordinates of every unit of `draw`, interleaved per vertex (vertex-major, one
/// (s, t, r, q) per unit); units a vertex does not give get (0, 0, 0, 1).
fn texcoords(draw: &CaseDraw) -> Vec<[f32; 4]> {
    let units = draw.texture_units.len();
    draw.vertices
        .iter()
        .flat_map(|v| (0..units).map(|unit| v.texcoords.get(unit).copied().unwrap_or([0.0, 0.0, 0.0, 1.0])))
        .collect()
}

/// Where a draw's vertices come from.
pub(crate) enum Geometry {
    /// Client-side arrays (correctness runs).
    Client {
        /// The interleaved vertices.
        vertices: Vec<Vertex>,
        /// Texture coordinate sets, `units` per vertex.
        texcoords: Vec<[f32; 4]>,
        /// Texture units of the draw.
        units: usize,
        /// Secondary colours and fog coordinates, if the draw reads them.
        extras: Option<Vec<Extra>>,
        /// glDrawElements indices.
        indices: Option<Vec<u32>>,
    },
    /// Buffer objects uploaded once (timing runs).
    Buffers {
        /// GL_ARRAY_BUFFER with the interleaved vertices.
        vertex_buffer: GLuint,
        /// GL_ARRAY_BUFFER with the texture coordinate sets, `units` per vertex, when `units > 0`.
        texcoord_buffer: Option<GLuint>,
        /// Texture units of the draw.
        units: usize,
        /// GL_ARRAY_BUFFER with the secondary colours and fog coordinates, if the draw reads them.
        extra_buffer: Option<GLuint>,
        /// GL_ELEMENT_ARRAY_BUFFER, when the draw is indexed.
        index_buffer: Option<GLuint>,
        /// Vertices (glDrawArrays) or indices (glDrawElements) drawn.
        count: GLsizei,
    },
}

/// Client-array geometry of every draw of `case`, in command order.
pub(crate) fn client_geometry(case: &Case) -> Vec<Geometry> {
    draws(case)
        .map(|draw| Geometry::Client {
            vertices: vertices(draw),
            texcoords: texcoords(draw),
            units: draw.texture_units.len(),
            extras: extras(draw),
            indices: draw.indices.clone(),
        })
        .collect()
}

/// Uploads every draw of `case` into buffer objects, in command order.
pub(crate) fn upload_geometry(gl: &Gl, case: &Case) -> Result<Vec<Geometry>, RefGlError> {
    let geometry: Vec<Geometry> = draws(case)
        .map(|draw| {
            let data = vertices(draw);
            let upload = |target: GLenum, bytes: usize, pointer: *const c_void| {
                let mut buffer = 0;
                // SAFETY: the context is current; `pointer` holds `bytes` bytes.
                unsafe {
                    gl.gen_buffers(1, &mut buffer);
                    gl.bind_buffer(target, buffer);
                    gl.buffer_data(target, bytes as isize, pointer, gl::STATIC_DRAW);
                    gl.bind_buffer(target, 0);
                }
                buffer
            };
            let vertex_buffer = upload(gl::ARRAY_BUFFER, data.len() * size_of::<Vertex>(), data.as_ptr().cast());
            let units = draw.texture_units.len();
            let texcoord_buffer = (units > 0).then(|| {
                let coords = texcoords(draw);
                upload(gl::ARRAY_BUFFER, coords.len() * TEXCOORD_SIZE, coords.as_ptr().cast())
            });
            let extra_buffer = extras(draw)
                .map(|extras| upload(gl::ARRAY_BUFFER, extras.len() * size_of::<Extra>(), extras.as_ptr().cast()));
            let index_buffer = draw
                .indices
                .as_ref()
                .map(|indices| upload(gl::ELEMENT_ARRAY_BUFFER, indices.len() * 4, indices.as_ptr().cast()));
            let count = draw.indices.as_ref().map_or(draw.vertices.len(), Vec::len) as GLsizei;
            Geometry::Buffers { vertex_buffer, texcoord_buffer, units, extra_buffer, index_buffer, count }
        })
        .collect();
    match check(gl, || "buffer upload".into()) {
        Ok(()) => Ok(geometry),
        Err(e) => {
            release_geometry(gl, &geometry);
            Err(e)
        }
    }
}

/// Deletes the buffer objects of [`upload_geometry`].
pub(crate) fn release_geometry(gl: &Gl, geometry: &[Geometry]) {
    for g in geometry {
        if let Geometry::Buffers { vertex_buffer, texcoord_buffer, extra_buffer, index_buffer, .. } = g {
            // SAFETY: the context is current; the names were generated by it.
            unsafe {
                gl.delete_buffers(1, vertex_buffer);
                if let Some(texcoord_buffer) = texcoord_buffer {
                    gl.delete_buffers(1, texcoord_buffer);
                }
                if let Some(extra_buffer) = extra_buffer {
                    gl.delete_buffers(1, extra_buffer);
                }
                if let Some(index_buffer) = index_buffer {
                    gl.delete_buffers(1, index_buffer);
                }
            }
        }
    }
}

fn draws(case: &Case) -> impl Iterator<Item = &CaseDraw> {
    case.commands.iter().filter_map(|c| match c {
        CaseCommand::Draw(draw) => Some(draw),
        _ => None,
    })
}

/// GL_SAMPLES_PASSED query objects, reused across runs of one case.
#[derive(Default)]
pub(crate) struct Queries {
    ids: Vec<GLuint>,
}

impl Queries {
    fn id(&mut self, gl: &Gl, pass: usize) -> GLuint {
        while self.ids.len() <= pass {
            let mut id = 0;
            // SAFETY: the context is current.
            unsafe { gl.gen_queries(1, &mut id) };
            self.ids.push(id);
        }
        self.ids[pass]
    }

    /// The results of the first `passes` queries (waits for them).
    pub(crate) fn results(&self, gl: &Gl, passes: usize) -> Result<Vec<u64>, RefGlError> {
        // SAFETY: the context is current and the queries have ended.
        let results = self.ids[..passes].iter().map(|&id| unsafe { gl.query_result(id) }).collect();
        check(gl, || "reading GL_SAMPLES_PASSED".into())?;
        Ok(results)
    }

    /// Deletes the query objects.
    pub(crate) fn delete(self, gl: &Gl) {
        // SAFETY: the context is current; the names were generated by it.
        unsafe { gl.delete_queries(self.ids.len() as GLsizei, self.ids.as_ptr()) };
    }
}

/// What [`execute`] draws with besides the case: its target, geometry, textures and GL limits.
pub(crate) struct Resources<'a> {
    /// The framebuffer object.
    pub(crate) target: &'a Target,
    /// Each draw's geometry, in command order.
    pub(crate) geometry: &'a [Geometry],
    /// The case's texture objects.
    pub(crate) textures: &'a Textures,
    /// GL's texturing limits.
    pub(crate) limits: Limits,
}

/// Runs the commands of `case` into the bound `target`; returns the number of passes.
pub(crate) fn execute(
    gl: &Gl,
    case: &Case,
    resources: &Resources<'_>,
    queries: &mut Queries,
) -> Result<usize, RefGlError> {
    let &Resources { target, geometry, textures, limits } = resources;
    let mut passes = 0;
    let mut result = Ok(());
    let mut draw_index = 0;
    // SAFETY (all blocks below): the context is current; pointers passed to GL are valid for the
    // duration of each call.
    unsafe {
        gl.bind_framebuffer(gl::FRAMEBUFFER, target.framebuffer);
        gl.disable(gl::DITHER);
        gl.enable_client_state(gl::VERTEX_ARRAY);
        gl.enable_client_state(gl::COLOR_ARRAY);
        gl.enable_client_state(gl::NORMAL_ARRAY);
    }
    for (index, command) in case.commands.iter().enumerate() {
        let kind = match command {
            CaseCommand::Pass { .. } => "pass",
            CaseCommand::Clear(_) => "clear",
            CaseCommand::Draw(_) => "draw",
            CaseCommand::CopyTexSubImage(_) => "copy",
        };
        let starts_pass = matches!(command, CaseCommand::Pass { .. }) || passes == 0;
        if starts_pass {
            unsafe {
                if passes > 0 {
                    gl.end_query(gl::SAMPLES_PASSED);
                }
                gl.begin_query(gl::SAMPLES_PASSED, queries.id(gl, passes));
            }
            passes += 1;
        }
        let outcome = match command {
            CaseCommand::Pass { .. } => Ok(()),
            CaseCommand::CopyTexSubImage(copy) => textures.copy_sub_image(gl, copy),
            CaseCommand::Clear(clear) => {
                apply_clear(gl, clear);
                Ok(())
            }
            CaseCommand::Draw(draw) => {
                let during = || format!("command {index} (draw)");
                let outcome = apply_draw(gl, draw, &geometry[draw_index], &target.desc, textures, limits, &during);
                draw_index += 1;
                outcome
            }
        };
        result = outcome.and_then(|()| check(gl, || format!("command {index} ({kind})")));
        if result.is_err() {
            break;
        }
    }
    if passes > 0 {
        unsafe { gl.end_query(gl::SAMPLES_PASSED) };
    }
    unsafe {
        gl.bind_buffer(gl::ARRAY_BUFFER, 0);
        gl.bind_buffer(gl::ELEMENT_ARRAY_BUFFER, 0);
        gl.active_texture(gl::TEXTURE0);
        gl.client_active_texture(gl::TEXTURE0);
    }
    result.map(|()| passes)
}

fn apply_clear(gl: &Gl, clear: &ClearCommand) {
    let mut bits = 0;
    // SAFETY: the context is current.
    unsafe {
        if let Some([r, g, b, a]) = clear.color {
            gl.clear_color(r, g, b, a);
            bits |= gl::COLOR_BUFFER_BIT;
        }
        if let Some(depth) = clear.depth {
            gl.clear_depth(f64::from(depth));
            gl.depth_mask(gl::boolean(true));
            bits |= gl::DEPTH_BUFFER_BIT;
        }
        if let Some(stencil) = clear.stencil {
            // Bit pattern: GL masks the value to the buffer's bits.
            gl.clear_stencil(stencil as GLint);
            bits |= gl::STENCIL_BUFFER_BIT;
        }
        set_color_mask(gl, clear.color_mask);
        gl.stencil_mask(clear.stencil_write_mask);
        set_scissor(gl, clear.scissor);
        if bits != 0 {
            gl.clear(bits);
        }
    }
}

fn apply_draw(
    gl: &Gl,
    draw: &CaseDraw,
    geometry: &Geometry,
    desc: &FramebufferDescriptor,
    textures: &Textures,
    limits: Limits,
    during: &dyn Fn() -> String,
) -> Result<(), RefGlError> {
    apply_state(gl, &draw.state, desc)?;
    check(gl, || format!("{}: state", during()))?;
    textures::apply_units(gl, draw, textures, limits, during)?;
    apply_color_sum_and_fog(gl, draw);
    apply_transform_and_lighting(gl, draw);
    submit(gl, draw.topology, geometry, limits.units);
    Ok(())
}

fn apply_state(gl: &Gl, state: &RenderState, desc: &FramebufferDescriptor) -> Result<(), RefGlError> {
    // SAFETY: the context is current.
    unsafe {
        match state.viewport {
            None => {
                gl.viewport(0, 0, desc.width as GLsizei, desc.height as GLsizei);
                gl.depth_range(0.0, 1.0);
            }
            Some(v) => {
                gl.viewport(
                    v.x.round() as GLint,
                    v.y.round() as GLint,
                    v.width.round() as GLsizei,
                    v.height.round() as GLsizei,
                );
                gl.depth_range(f64::from(v.depth_near), f64::from(v.depth_far));
            }
        }
        set_scissor(gl, state.scissor);
        gl.front_face(match state.front_face {
            FrontFace::CounterClockwise => gl::CCW,
            FrontFace::Clockwise => gl::CW,
        });
        let cull = match state.cull {
            CullMode::None => None,
            CullMode::Front => Some(gl::FRONT),
            CullMode::Back => Some(gl::BACK),
            CullMode::FrontAndBack => Some(gl::FRONT_AND_BACK),
        };
        set_enabled(gl, gl::CULL_FACE, cull.is_some());
        if let Some(face) = cull {
            gl.cull_face(face);
        }
        gl.shade_model(match state.shade_model {
            ShadeModel::Smooth => gl::SMOOTH,
            ShadeModel::Flat => gl::FLAT,
        });

        let offset = state.polygon_offset;
        set_enabled(gl, gl::POLYGON_OFFSET_FILL, offset.enabled);
        if offset.enabled && offset.clamp != 0.0 {
            if !gl.polygon_offset_clamp(offset.factor, offset.units, offset.clamp) {
                return Err(RefGlError::Unsupported("glPolygonOffsetClampEXT".into()));
            }
        } else {
            gl.polygon_offset(offset.factor, offset.units);
        }
        set_enabled(gl, gl::DEPTH_CLAMP, state.depth_clamp);

        set_enabled(gl, gl::ALPHA_TEST, state.alpha_test.enabled);
        gl.alpha_func(compare(state.alpha_test.compare), state.alpha_test.reference);

        set_enabled(gl, gl::STENCIL_TEST, state.stencil.enabled);
        for (face, s) in [(gl::FRONT, &state.stencil.front), (gl::BACK, &state.stencil.back)] {
            // GL clamps the (signed) reference to [0, 2^s - 1]; keep large values large.
            let reference = s.reference.min(i32::MAX as u32) as GLint;
            gl.stencil_func_separate(face, compare(s.compare), reference, s.read_mask);
            gl.stencil_op_separate(face, stencil_op(s.fail_op), stencil_op(s.depth_fail_op), stencil_op(s.pass_op));
            gl.stencil_mask_separate(face, s.write_mask);
        }

        set_enabled(gl, gl::DEPTH_TEST, state.depth.test_enabled);
        gl.depth_func(compare(state.depth.compare));
        gl.depth_mask(gl::boolean(state.depth.write_enabled));

        let blend = state.blend;
        set_enabled(gl, gl::BLEND, blend.enabled);
        gl.blend_func_separate(
            blend_factor(blend.color.src_factor),
            blend_factor(blend.color.dst_factor),
            blend_factor(blend.alpha.src_factor),
            blend_factor(blend.alpha.dst_factor),
        );
        gl.blend_equation_separate(blend_equation(blend.color.equation), blend_equation(blend.alpha.equation));
        let [r, g, b, a] = blend.constant;
        gl.blend_color(r, g, b, a);

        set_color_mask(gl, state.color_mask);
    }
    Ok(())
}

/// GL_COLOR_SUM (3.9) and GL_FOG with its equation, colour and coordinate source (3.10).
fn apply_color_sum_and_fog(gl: &Gl, draw: &CaseDraw) {
    // SAFETY: the context is current; the colour pointer is to a live local array.
    unsafe {
        set_enabled(gl, gl::COLOR_SUM, draw.color_sum);
        set_enabled(gl, gl::FOG, draw.fog.is_some());
        if let Some(fog) = &draw.fog {
            match fog.mode {
                FogMode::Linear { start, end } => {
                    gl.fogi(gl::FOG_MODE, gl::LINEAR as GLint);
                    gl.fogf(gl::FOG_START, start);
                    gl.fogf(gl::FOG_END, end);
                }
                FogMode::Exp { density } => {
                    gl.fogi(gl::FOG_MODE, gl::EXP as GLint);
                    gl.fogf(gl::FOG_DENSITY, density);
                }
                FogMode::Exp2 { density } => {
                    gl.fogi(gl::FOG_MODE, gl::EXP2 as GLint);
                    gl.fogf(gl::FOG_DENSITY, density);
                }
            }
            gl.fogfv(gl::FOG_COLOR, fog.color.as_ptr());
            let source = match fog.coordinate {
                FogCoordinate::FragmentDepth => gl::FRAGMENT_DEPTH,
                FogCoordinate::Attribute => gl::FOG_COORD,
            };
            gl.fogi(gl::FOG_COORD_SRC, source as GLint);
        }
    }
}

/// Lights and clip planes under an identity modelview (they are given in eye space), then the
/// draw's matrices.
fn apply_transform_and_lighting(gl: &Gl, draw: &CaseDraw) {
    let lighting = &draw.lighting;
    // SAFETY: the context is current; every pointer is to a live local array.
    unsafe {
        gl.matrix_mode(gl::MODELVIEW);
        gl.load_identity();

        // Colour material off while the materials are set, so that tracking of an earlier draw's
        // colours is overwritten; it is re-enabled (after glColorMaterial) below.
        gl.disable(gl::COLOR_MATERIAL);
        for i in 0..MAX_LIGHTS {
            let name = gl::LIGHT0 + i as GLenum;
            match lighting.lights.get(i) {
                Some(light) => {
                    set_light(gl, name, light);
                    set_enabled(gl, name, light.enabled);
                }
                None => gl.disable(name),
            }
        }
        gl.light_modelfv(gl::LIGHT_MODEL_AMBIENT, lighting.model_ambient.as_ptr());
        gl.light_modeli(gl::LIGHT_MODEL_LOCAL_VIEWER, GLint::from(lighting.local_viewer));
        gl.light_modeli(gl::LIGHT_MODEL_TWO_SIDE, GLint::from(lighting.two_sided));
        let color_control = if lighting.separate_specular { gl::SEPARATE_SPECULAR_COLOR } else { gl::SINGLE_COLOR };
        gl.light_modeli(gl::LIGHT_MODEL_COLOR_CONTROL, color_control as GLint);
        set_enabled(gl, gl::NORMALIZE, lighting.normalize);
        set_material(gl, gl::FRONT, &lighting.front);
        set_material(gl, gl::BACK, &lighting.back);
        if let Some(cm) = lighting.color_material {
            let face = match cm.face {
                Face::Front => gl::FRONT,
                Face::Back => gl::BACK,
                Face::FrontAndBack => gl::FRONT_AND_BACK,
            };
            let mode = match cm.mode {
                ColorMaterialMode::Ambient => gl::AMBIENT,
                ColorMaterialMode::Diffuse => gl::DIFFUSE,
                ColorMaterialMode::Specular => gl::SPECULAR,
                ColorMaterialMode::Emission => gl::EMISSION,
                ColorMaterialMode::AmbientAndDiffuse => gl::AMBIENT_AND_DIFFUSE,
            };
            gl.color_material(face, mode);
            gl.enable(gl::COLOR_MATERIAL);
        }
        set_enabled(gl, gl::LIGHTING, lighting.enabled);

        for i in 0..MAX_CLIP_PLANES {
            let name = gl::CLIP_PLANE0 + i as GLenum;
            match draw.clip_planes.get(i) {
                Some(plane) => {
                    let equation = plane.map(f64::from);
                    gl.clip_plane(name, equation.as_ptr());
                    gl.enable(name);
                }
                None => gl.disable(name),
            }
        }

        gl.load_matrixf(draw.modelview.as_ptr());
        gl.matrix_mode(gl::PROJECTION);
        gl.load_matrixf(draw.projection.as_ptr());
        gl.matrix_mode(gl::MODELVIEW);
    }
}

unsafe fn set_light(gl: &Gl, name: GLenum, light: &Light) {
    gl.lightfv(name, gl::AMBIENT, light.ambient.as_ptr());
    gl.lightfv(name, gl::DIFFUSE, light.diffuse.as_ptr());
    gl.lightfv(name, gl::SPECULAR, light.specular.as_ptr());
    gl.lightfv(name, gl::POSITION, light.position.as_ptr());
    gl.lightfv(name, gl::SPOT_DIRECTION, light.spot_direction.as_ptr());
    gl.lightf(name, gl::SPOT_EXPONENT, light.spot_exponent);
    gl.lightf(name, gl::SPOT_CUTOFF, light.spot_cutoff);
    gl.lightf(name, gl::CONSTANT_ATTENUATION, light.constant_attenuation);
    gl.lightf(name, gl::LINEAR_ATTENUATION, light.linear_attenuation);
    gl.lightf(name, gl::QUADRATIC_ATTENUATION, light.quadratic_attenuation);
}

unsafe fn set_material(gl: &Gl, face: GLenum, material: &Material) {
    gl.materialfv(face, gl::AMBIENT, material.ambient.as_ptr());
    gl.materialfv(face, gl::DIFFUSE, material.diffuse.as_ptr());
    gl.materialfv(face, gl::SPECULAR, material.specular.as_ptr());
    gl.materialfv(face, gl::EMISSION, material.emission.as_ptr());
    gl.materialf(face, gl::SHININESS, material.shininess);
}

/// Points unit `unit`'s texture coordinate array at `base` + 16·unit with `units` sets a vertex,
/// for every unit GL has (`units` and beyond: array disabled). Leaves unit 0 client-active.
unsafe fn texcoord_arrays(gl: &Gl, base: *const u8, units: usize, gl_units: usize) {
    let stride = (units * TEXCOORD_SIZE) as GLsizei;
    for unit in 0..gl_units {
        gl.client_active_texture(gl::TEXTURE0 + unit as GLenum);
        if unit < units {
            gl.enable_client_state(gl::TEXTURE_COORD_ARRAY);
            gl.tex_coord_pointer(4, gl::FLOAT, stride, base.wrapping_add(unit * TEXCOORD_SIZE).cast());
        } else {
            gl.disable_client_state(gl::TEXTURE_COORD_ARRAY);
        }
    }
    gl.client_active_texture(gl::TEXTURE0);
}

/// Points the secondary colour and fog coordinate arrays at `base` (an [`Extra`] per vertex, an
/// offset into the bound GL_ARRAY_BUFFER when one is bound), or disables them.
unsafe fn extra_arrays(gl: &Gl, base: Option<*const u8>) {
    match base {
        Some(base) => {
            gl.enable_client_state(gl::SECONDARY_COLOR_ARRAY);
            gl.enable_client_state(gl::FOG_COORD_ARRAY);
            let secondary = base.wrapping_add(offset_of!(Extra, secondary));
            let fog = base.wrapping_add(offset_of!(Extra, fog));
            gl.secondary_color_pointer(3, gl::FLOAT, EXTRA_STRIDE, secondary.cast());
            gl.fog_coord_pointer(gl::FLOAT, EXTRA_STRIDE, fog.cast());
        }
        None => {
            gl.disable_client_state(gl::SECONDARY_COLOR_ARRAY);
            gl.disable_client_state(gl::FOG_COORD_ARRAY);
        }
    }
}

fn submit(gl: &Gl, topology: Topology, geometry: &Geometry, gl_units: usize) {
    let mode = match topology {
        Topology::TriangleList => gl::TRIANGLES,
        Topology::TriangleStrip => gl::TRIANGLE_STRIP,
        Topology::TriangleFan => gl::TRIANGLE_FAN,
    };
    let position = offset_of!(Vertex, position);
    let color = offset_of!(Vertex, color);
    let normal = offset_of!(Vertex, normal);
    // SAFETY: the context is current. Client pointers point into live vectors whose indices
    // were validated against the vertex count; buffer offsets lie within the uploaded data.
    unsafe {
        match geometry {
            Geometry::Client { vertices, texcoords, units, extras, indices } => {
                let count = indices.as_ref().map_or(vertices.len(), Vec::len);
                if count == 0 || vertices.is_empty() {
                    return;
                }
                gl.bind_buffer(gl::ARRAY_BUFFER, 0);
                gl.bind_buffer(gl::ELEMENT_ARRAY_BUFFER, 0);
                texcoord_arrays(gl, texcoords.as_ptr().cast(), *units, gl_units);
                let base = vertices.as_ptr().cast::<u8>();
                gl.vertex_pointer(4, gl::FLOAT, STRIDE, base.add(position).cast());
                gl.color_pointer(4, gl::FLOAT, STRIDE, base.add(color).cast());
                gl.normal_pointer(gl::FLOAT, STRIDE, base.add(normal).cast());
                extra_arrays(gl, extras.as_ref().map(|e| e.as_ptr().cast()));
                match indices {
                    None => gl.draw_arrays(mode, 0, count as GLsizei),
                    Some(indices) => {
                        gl.draw_elements(mode, count as GLsizei, gl::UNSIGNED_INT, indices.as_ptr().cast())
                    }
                }
            }
            &Geometry::Buffers { vertex_buffer, texcoord_buffer, units, extra_buffer, index_buffer, count } => {
                if count == 0 {
                    return;
                }
                gl.bind_buffer(gl::ARRAY_BUFFER, texcoord_buffer.unwrap_or(0));
                // Offsets into the bound buffer (null-based), as GL reads them.
                texcoord_arrays(gl, std::ptr::null(), units, gl_units);
                gl.bind_buffer(gl::ARRAY_BUFFER, vertex_buffer);
                gl.vertex_pointer(4, gl::FLOAT, STRIDE, position as *const c_void);
                gl.color_pointer(4, gl::FLOAT, STRIDE, color as *const c_void);
                gl.normal_pointer(gl::FLOAT, STRIDE, normal as *const c_void);
                if let Some(extra_buffer) = extra_buffer {
                    gl.bind_buffer(gl::ARRAY_BUFFER, extra_buffer);
                }
                extra_arrays(gl, extra_buffer.map(|_| std::ptr::null()));
                gl.bind_buffer(gl::ARRAY_BUFFER, vertex_buffer);
                match index_buffer {
                    None => {
                        gl.bind_buffer(gl::ELEMENT_ARRAY_BUFFER, 0);
                        gl.draw_arrays(mode, 0, count);
                    }
                    Some(index_buffer) => {
                        gl.bind_buffer(gl::ELEMENT_ARRAY_BUFFER, index_buffer);
                        gl.draw_elements(mode, count, gl::UNSIGNED_INT, std::ptr::null());
                    }
                }
            }
        }
    }
}

unsafe fn set_enabled(gl: &Gl, capability: GLenum, enabled: bool) {
    if enabled {
        gl.enable(capability);
    } else {
        gl.disable(capability);
    }
}

unsafe fn set_scissor(gl: &Gl, scissor: Option<Rect>) {
    match scissor {
        Some(rect) => {
            gl.enable(gl::SCISSOR_TEST);
            gl.scissor(
                rect.x,
                rect.y,
                rect.width.min(i32::MAX as u32) as GLsizei,
                rect.height.min(i32::MAX as u32) as GLsizei,
            );
        }
        None => gl.disable(gl::SCISSOR_TEST),
    }
}

unsafe fn set_color_mask(gl: &Gl, mask: ColorMask) {
    let b = gl::boolean;
    gl.color_mask(b(mask.r), b(mask.g), b(mask.b), b(mask.a));
}

pub(crate) fn compare(function: CompareFunction) -> GLenum {
    gl::NEVER
        + match function {
            CompareFunction::Never => 0,
            CompareFunction::Less => 1,
            CompareFunction::Equal => 2,
            CompareFunction::LessEqual => 3,
            CompareFunction::Greater => 4,
            CompareFunction::NotEqual => 5,
            CompareFunction::GreaterEqual => 6,
            CompareFunction::Always => 7,
        }
}

fn stencil_op(op: StencilOperation) -> GLenum {
    match op {
        StencilOperation::Keep => gl::KEEP,
        StencilOperation::Zero => gl::ZERO,
        StencilOperation::Replace => gl::REPLACE,
        StencilOperation::IncrementClamp => gl::INCR,
        StencilOperation::DecrementClamp => gl::DECR,
        StencilOperation::Invert => gl::INVERT,
        StencilOperation::IncrementWrap => gl::INCR_WRAP,
        StencilOperation::DecrementWrap => gl::DECR_WRAP,
    }
}

fn blend_factor(factor: BlendFactor) -> GLenum {
    match factor {
        BlendFactor::Zero => gl::ZERO,
        BlendFactor::One => gl::ONE,
        BlendFactor::SrcColor => gl::SRC_COLOR,
        BlendFactor::OneMinusSrcColor => gl::ONE_MINUS_SRC_COLOR,
        BlendFactor::DstColor => gl::DST_COLOR,
        BlendFactor::OneMinusDstColor => gl::ONE_MINUS_DST_COLOR,
        BlendFactor::SrcAlpha => gl::SRC_ALPHA,
        BlendFactor::OneMinusSrcAlpha => gl::ONE_MINUS_SRC_ALPHA,
        BlendFactor::DstAlpha => gl::DST_ALPHA,
        BlendFactor::OneMinusDstAlpha => gl::ONE_MINUS_DST_ALPHA,
        BlendFactor::ConstantColor => gl::CONSTANT_COLOR,
        BlendFactor::OneMinusConstantColor => gl::ONE_MINUS_CONSTANT_COLOR,
        BlendFactor::ConstantAlpha => gl::CONSTANT_ALPHA,
        BlendFactor::OneMinusConstantAlpha => gl::ONE_MINUS_CONSTANT_ALPHA,
        BlendFactor::SrcAlphaSaturate => gl::SRC_ALPHA_SATURATE,
    }
}

fn blend_equation(equation: BlendEquation) -> GLenum {
    match equation {
        BlendEquation::Add => gl::FUNC_ADD,
        BlendEquation::Subtract => gl::FUNC_SUBTRACT,
        BlendEquation::ReverseSubtract => gl::FUNC_REVERSE_SUBTRACT,
        BlendEquation::Min => gl::MIN,
        BlendEquation::Max => gl::MAX,
    }
}
