//! Per-pass pipeline statistics.
/// Placeholder.
#[derive(Debug, Default, Clone)]
pub struct PassStats;
/// Placeholder.
#[derive(Debug, Default, Clone)]
pub struct FrameStats;
