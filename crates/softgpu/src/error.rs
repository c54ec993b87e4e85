//! Typed errors of the pipeline: every bad input is one of these, never a panic.

use thiserror::Error;

/// Errors creating render targets.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum TargetError {
    /// Zero or too large a size.
    #[error("invalid render target size {width}x{height}: each side must be 1..={max} pixels")]
    InvalidSize {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// The limit, [`crate::MAX_TARGET_SIZE`].
        max: u32,
    },
    /// More stencil bits than supported.
    #[error("invalid stencil depth {bits} bits: supported are 0..=32")]
    InvalidStencilBits {
        /// Requested bits.
        bits: u32,
    },
}

/// Errors submitting work to the renderer.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RenderError {
    /// A draw's state or inputs are invalid.
    #[error("draw {draw}: {reason}")]
    InvalidDraw {
        /// Index of the draw command in the frame.
        draw: usize,
        /// What is wrong, with the value.
        reason: String,
    },
    /// The thread pool could not be created.
    #[error("cannot start {threads} worker threads: {reason}")]
    Threads {
        /// Requested threads.
        threads: usize,
        /// The operating system's reason.
        reason: String,
    },
}
