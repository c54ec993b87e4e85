//! libOSMesa: loading the library once per process and one off-screen context on a small buffer.

use std::ffi::{c_char, c_void, CStr};
use std::sync::OnceLock;

use libloading::Library;

use crate::gl::{self, GLboolean, GLenum, GLint, GLsizei};
use crate::RefGlError;

/// The libraries tried, in order.
const LIBRARY_NAMES: [&str; 2] = ["libOSMesa.so.8", "libOSMesa.so"];

/// OSMESA_RGBA is GL_RGBA.
const OSMESA_RGBA: GLenum = gl::RGBA;

/// Side of the (unused) window-system colour buffer the context is bound to.
const BUFFER_SIDE: usize = 16;

type OsMesaContext = *mut c_void;
type CreateContextExt = unsafe extern "C" fn(GLenum, GLint, GLint, GLint, OsMesaContext) -> OsMesaContext;
type MakeCurrent = unsafe extern "C" fn(OsMesaContext, *mut c_void, GLenum, GLsizei, GLsizei) -> GLboolean;
type DestroyContext = unsafe extern "C" fn(OsMesaContext);
type GetProcAddress = unsafe extern "C" fn(*const c_char) -> *const c_void;

/// The OSMesa entry points. The library is never unloaded: llvmpipe keeps worker threads running
/// inside it, and thread-local references are dropped late.
struct Api {
    _library: Library,
    create_context_ext: CreateContextExt,
    make_current: MakeCurrent,
    destroy_context: DestroyContext,
    get_proc_address: GetProcAddress,
}

static API: OnceLock<Result<Api, RefGlError>> = OnceLock::new();

fn api() -> Result<&'static Api, RefGlError> {
    API.get_or_init(load_api).as_ref().map_err(Clone::clone)
}

/// An environment variable naming the OSMesa library to load instead of [`LIBRARY_NAMES`] (a path
/// or a name for the dynamic loader).
pub const LIBRARY_VARIABLE: &str = "SOFTGPU_OSMESA";

fn load_api() -> Result<Api, RefGlError> {
    let chosen = std::env::var(LIBRARY_VARIABLE).ok().filter(|v| !v.is_empty());
    let names: Vec<String> = match &chosen {
        Some(name) => vec![name.clone()],
        None => LIBRARY_NAMES.iter().map(|n| n.to_string()).collect(),
    };
    let mut messages = Vec::new();
    for name in &names {
        // SAFETY: loading libOSMesa runs Mesa's initializers, which have no preconditions.
        match unsafe { Library::new(name) } {
            Ok(library) => return resolve(library, name),
            Err(e) => messages.push(e.to_string()),
        }
    }
    let tried = match chosen {
        Some(_) => format!("{} from {LIBRARY_VARIABLE}", names.join(", ")),
        None => names.join(", "),
    };
    Err(RefGlError::Library { tried, message: messages.join("; ") })
}

fn resolve(library: Library, name: &str) -> Result<Api, RefGlError> {
    let missing = |symbol: &str, e: libloading::Error| RefGlError::Library {
        tried: name.to_string(),
        message: format!("{symbol} not found: {e}"),
    };
    // SAFETY: the types are the prototypes of GL/osmesa.h; the library outlives the pointers
    // because it is stored next to them and the Api is never dropped (it lives in a static).
    unsafe {
        let create_context_ext = *library
            .get::<CreateContextExt>(b"OSMesaCreateContextExt\0")
            .map_err(|e| missing("OSMesaCreateContextExt", e))?;
        let make_current =
            *library.get::<MakeCurrent>(b"OSMesaMakeCurrent\0").map_err(|e| missing("OSMesaMakeCurrent", e))?;
        let destroy_context = *library
            .get::<DestroyContext>(b"OSMesaDestroyContext\0")
            .map_err(|e| missing("OSMesaDestroyContext", e))?;
        let get_proc_address = *library
            .get::<GetProcAddress>(b"OSMesaGetProcAddress\0")
            .map_err(|e| missing("OSMesaGetProcAddress", e))?;
        Ok(Api { _library: library, create_context_ext, make_current, destroy_context, get_proc_address })
    }
}

/// An OSMesa context with its colour buffer. Holds a raw pointer, so it is neither `Send` nor
/// `Sync`: it stays on the thread that created it.
pub(crate) struct Context {
    api: &'static Api,
    context: OsMesaContext,
    /// The buffer GL renders the default framebuffer into: owned, freed after the context.
    buffer: *mut [u8],
}

impl Context {
    /// Creates an RGBA context with 24 depth and 8 stencil bits and makes it current.
    pub(crate) fn new() -> Result<Context, RefGlError> {
        let api = api()?;
        // SAFETY: plain call with a null share list.
        let context = unsafe { (api.create_context_ext)(OSMESA_RGBA, 24, 8, 0, std::ptr::null_mut()) };
        if context.is_null() {
            return Err(RefGlError::Context("OSMesaCreateContextExt returned NULL".into()));
        }
        let buffer = Box::into_raw(vec![0u8; BUFFER_SIDE * BUFFER_SIDE * 4].into_boxed_slice());
        let context = Context { api, context, buffer };
        context.make_current()?;
        Ok(context)
    }

    /// Binds the context to this thread (again): cheap, and needed when several exist.
    pub(crate) fn make_current(&self) -> Result<(), RefGlError> {
        let side = BUFFER_SIDE as GLsizei;
        // SAFETY: the buffer holds side × side RGBA8 pixels and lives as long as the context.
        let ok = unsafe { (self.api.make_current)(self.context, self.buffer.cast(), gl::UNSIGNED_BYTE, side, side) };
        if ok == 0 {
            return Err(RefGlError::Context("OSMesaMakeCurrent failed".into()));
        }
        Ok(())
    }

    /// The address of a GL function (core or extension), null when unknown.
    pub(crate) fn proc_address(&self, name: &CStr) -> *const c_void {
        // SAFETY: `name` is NUL-terminated.
        unsafe { (self.api.get_proc_address)(name.as_ptr()) }
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: the context was created by this Api and is destroyed once; then nothing refers
        // to the buffer, which came from Box::into_raw.
        unsafe {
            (self.api.destroy_context)(self.context);
            drop(Box::from_raw(self.buffer));
        }
    }
}
