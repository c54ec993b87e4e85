//! The error type of ref-gl.

use std::fmt;

use crate::gl;

/// Why a case could not be run through OpenGL.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RefGlError {
    /// libOSMesa could not be loaded, or lacks an OSMesa entry point.
    Library {
        /// The libraries tried, in order.
        tried: String,
        /// The loader's message.
        message: String,
    },
    /// A GL function that ref-gl needs is not exported.
    MissingFunction(&'static str),
    /// OSMesa could not create or bind its context.
    Context(String),
    /// The case uses something this GL cannot express (e.g. 4 stencil bits).
    Unsupported(String),
    /// The case is malformed (e.g. an index past the last vertex).
    InvalidCase(String),
    /// `glCheckFramebufferStatus` did not return GL_FRAMEBUFFER_COMPLETE.
    IncompleteFramebuffer {
        /// The status returned.
        status: u32,
    },
    /// `glGetError` reported an error.
    Gl {
        /// Where: "command 3 (draw)", "framebuffer setup", "readback", ...
        during: String,
        /// The error code.
        code: u32,
    },
}

impl fmt::Display for RefGlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RefGlError::Library { tried, message } => write!(
                f,
                "cannot load the OSMesa library ({tried}): {message}; install the Debian package \
                 libosmesa6 (Mesa's off-screen GL with llvmpipe)"
            ),
            RefGlError::MissingFunction(name) => {
                write!(f, "the GL function {name} is not available through OSMesaGetProcAddress")
            }
            RefGlError::Context(message) => write!(f, "OSMesa context: {message}"),
            RefGlError::Unsupported(what) => write!(f, "unsupported by the GL reference: {what}"),
            RefGlError::InvalidCase(what) => write!(f, "invalid case: {what}"),
            RefGlError::IncompleteFramebuffer { status } => {
                write!(f, "framebuffer object incomplete: glCheckFramebufferStatus = {status:#06x}")
            }
            RefGlError::Gl { during, code } => {
                write!(f, "{} ({code:#06x}) in {during}", gl::error_name(*code))
            }
        }
    }
}

impl std::error::Error for RefGlError {}
