//! The renderer: runs frames of commands on a pool of workers.
/// Placeholder while the pipeline is written.
#[derive(Debug)]
pub struct Renderer;
