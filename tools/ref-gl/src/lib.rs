//! ref-gl: runs softgpu reference cases ([`softgpu_cases::Case`]) through real OpenGL, Mesa
//! llvmpipe via OSMesa, and returns what GL produced ([`softgpu_cases::CaseOutput`]).
//!
//! ```no_run
//! # fn demo(case: &softgpu_cases::Case) -> Result<(), ref_gl::RefGlError> {
//! let output = ref_gl::with_reference(|gl| gl.run(case))??;
//! println!("{} passes", output.samples_passed.len());
//! # Ok(()) }
//! ```
//!
//! An OSMesa context belongs to the thread that made it current, so [`GlReference`] is neither
//! `Send` nor `Sync`; [`with_reference`] keeps one per thread for tests that run in parallel.
#![warn(missing_docs, missing_debug_implementations)]

pub mod bench_scenes;
mod error;
mod exec;
mod gl;
mod osmesa;
mod textures;

use std::cell::RefCell;
use std::fmt;
use std::time::Instant;

use softgpu_cases::{Case, CaseOutput};

pub use error::RefGlError;
use exec::{Queries, Resources, Target};
pub use osmesa::LIBRARY_VARIABLE;
use textures::{Limits, Textures};

/// An OSMesa (llvmpipe) context with its GL functions: the reference implementation.
pub struct GlReference {
    gl: gl::Gl,
    context: osmesa::Context,
    limits: Limits,
}

impl fmt::Debug for GlReference {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("GlReference").finish_non_exhaustive()
    }
}

impl GlReference {
    /// Loads libOSMesa (`libOSMesa.so.8`, else `libOSMesa.so`; or the library the environment
    /// variable [`LIBRARY_VARIABLE`] names), creates an RGBA context with
    /// 24 depth and 8 stencil bits, makes it current on this thread and loads the GL functions.
    pub fn open() -> Result<GlReference, RefGlError> {
        let context = osmesa::Context::new()?;
        // SAFETY: OSMesaGetProcAddress returns the GL entry points with GL's signatures.
        let gl = unsafe { gl::Gl::load(|name| context.proc_address(name))? };
        exec::clear_errors(&gl);
        let limits = Limits::query(&gl);
        exec::clear_errors(&gl);
        Ok(GlReference { gl, context, limits })
    }

    /// GL_RENDERER and GL_VERSION, e.g. "llvmpipe (LLVM 15.0.6, 256 bits); OpenGL 4.5 ...".
    pub fn renderer_string(&self) -> String {
        if self.context.make_current().is_err() {
            return String::from("(OSMesa context cannot be made current)");
        }
        // SAFETY: the context is current.
        let (renderer, version) = unsafe { (self.gl.string(gl::RENDERER), self.gl.string(gl::VERSION)) };
        format!("{renderer}; OpenGL {version}")
    }

    /// Runs `case` in a fresh framebuffer object and reads every buffer back.
    pub fn run(&mut self, case: &Case) -> Result<CaseOutput, RefGlError> {
        self.prepare(case)?;
        let gl = &self.gl;
        let target = Target::create(gl, &case.framebuffer)?;
        let textures = match Textures::create(gl, case) {
            Ok(textures) => textures,
            Err(e) => {
                target.delete(gl);
                return Err(e);
            }
        };
        let mut queries = Queries::default();
        let geometry = exec::client_geometry(case);
        let resources = Resources { target: &target, geometry: &geometry, textures: &textures, limits: self.limits };
        let output = exec::execute(gl, case, &resources, &mut queries).and_then(|passes| {
            let samples = queries.results(gl, passes)?;
            target.read_back(gl, samples)
        });
        queries.delete(gl);
        textures.delete(gl);
        target.delete(gl);
        output
    }

    /// Times `case`: sets its framebuffer up and uploads its textures and geometry (into buffer
    /// objects) once, runs the commands `warmup` times, then `frames` times each followed by
    /// `glFinish`, and returns each of those frames' wall time in milliseconds. Occlusion queries run as in
    /// [`GlReference::run`]; their results are not read.
    pub fn time_case(&mut self, case: &Case, warmup: usize, frames: usize) -> Result<Vec<f64>, RefGlError> {
        self.prepare(case)?;
        let gl = &self.gl;
        let limits = self.limits;
        let target = Target::create(gl, &case.framebuffer)?;
        let textures = match Textures::create(gl, case) {
            Ok(textures) => textures,
            Err(e) => {
                target.delete(gl);
                return Err(e);
            }
        };
        let mut queries = Queries::default();
        let result = exec::upload_geometry(gl, case).and_then(|geometry| {
            let resources = Resources { target: &target, geometry: &geometry, textures: &textures, limits };
            let timed = (|| {
                for _ in 0..warmup {
                    exec::execute(gl, case, &resources, &mut queries)?;
                }
                // SAFETY: the context is current.
                unsafe { gl.finish() };
                let mut times = Vec::with_capacity(frames);
                for _ in 0..frames {
                    let start = Instant::now();
                    exec::execute(gl, case, &resources, &mut queries)?;
                    // SAFETY: the context is current.
                    unsafe { gl.finish() };
                    times.push(start.elapsed().as_secs_f64() * 1000.0);
                }
                Ok(times)
            })();
            exec::release_geometry(gl, &geometry);
            timed
        });
        queries.delete(gl);
        textures.delete(gl);
        target.delete(gl);
        result
    }

    fn prepare(&self, case: &Case) -> Result<(), RefGlError> {
        self.context.make_current()?;
        exec::clear_errors(&self.gl);
        exec::validate(&self.gl, case, self.limits)
    }
}

thread_local! {
    static REFERENCE: RefCell<Option<GlReference>> = const { RefCell::new(None) };
}

/// Calls `f` with this thread's [`GlReference`], opening it on first use (a failed open is
/// retried on the next call). Not re-entrant: `f` must not call `with_reference` itself.
pub fn with_reference<R>(f: impl FnOnce(&mut GlReference) -> R) -> Result<R, RefGlError> {
    REFERENCE.with(|cell| {
        let mut slot = cell.borrow_mut();
        if slot.is_none() {
            *slot = Some(GlReference::open()?);
        }
        Ok(f(slot.as_mut().expect("opened above")))
    })
}
