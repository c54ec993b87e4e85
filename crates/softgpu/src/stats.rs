//! Pipeline statistics per pass: counted per batch and per tile (no shared counters on hot
//! paths), then summed in a fixed order so that the totals do not depend on scheduling.

/// The counters of one pass (or of a whole frame).
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PassStats {
    /// The pass's name.
    pub name: String,
    /// Triangles assembled from the draws.
    pub primitives_submitted: u64,
    /// Triangles removed by face culling, by lying wholly outside the view volume, or by having
    /// no area.
    pub primitives_culled: u64,
    /// Triangles that crossed a clip plane and were clipped.
    pub primitives_clipped: u64,
    /// Triangles dropped as invalid: an index out of range or a non-finite position.
    pub primitives_dropped: u64,
    /// Fragments produced by rasterization (covered pixel centres inside target and scissor).
    pub fragments_rasterized: u64,
    /// Fragments removed by early depth/stencil tests, before shading.
    pub fragments_early_rejected: u64,
    /// Fragments the fragment stage ran for.
    pub fragments_shaded: u64,
    /// Fragments that passed every test (GL_SAMPLES_PASSED).
    pub fragments_passed: u64,
    /// Fragments that failed the depth test.
    pub depth_fail: u64,
    /// Fragments that failed the stencil test.
    pub stencil_fail: u64,
    /// Fragments removed by the alpha test or by the fragment program.
    pub fragments_discarded: u64,
    /// Fragments whose stencil value was written.
    pub stencil_writes: u64,
    /// Fragments written with blending on.
    pub blended_writes: u64,
    /// Texel fetches per texture unit.
    pub texel_fetches: Vec<u64>,
    /// Texture reads whose coordinates came from an earlier texture read.
    pub dependent_fetches: u64,
    /// Framebuffer (target) bytes read: depth, stencil, and colour for blending.
    pub bytes_read: u64,
    /// Framebuffer (target) bytes written.
    pub bytes_written: u64,
    /// Texture bytes read: each texel fetch costs its texture format's
    /// [`crate::TextureFormat::bytes_per_texel`] (a fragment program's fetches cost its
    /// [`crate::FragmentProgram::bytes_per_texel`]).
    pub texture_bytes_read: u64,
    /// Worker time spent on the pass, summed over workers, in milliseconds.
    pub ms: f64,
    /// Worker time per pipeline stage, in milliseconds (the back-end stages only when the
    /// renderer measures stages: [`crate::Renderer::set_measure_stages`]).
    pub stage_ms: StageTimes,
}

/// Worker time per pipeline stage, summed over workers, in milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StageTimes {
    /// The front end, per batch: vertex stage, assembly, clipping, setup and binning (always
    /// measured: one clock read per batch).
    pub front_end: f64,
    /// Clears, per tile (measured stages only).
    pub clear: f64,
    /// Rasterization, per bin: walking the tile in stamps and their coverage masks (measured
    /// stages only; includes the clock reads around each stamp).
    pub raster: f64,
    /// The fragment pipeline, per covered stamp: depth and stencil, interpolation, texturing or
    /// the program, blending and the writes (measured stages only).
    pub fragment: f64,
}

impl StageTimes {
    fn accumulate(&mut self, other: &StageTimes) {
        self.front_end += other.front_end;
        self.clear += other.clear;
        self.raster += other.raster;
        self.fragment += other.fragment;
    }
}

impl PassStats {
    /// A zeroed counter set with a name.
    pub fn named(name: &str) -> Self {
        PassStats { name: name.to_string(), ..Default::default() }
    }

    /// Adds another counter set into this one (the name stays).
    pub fn accumulate(&mut self, other: &PassStats) {
        self.primitives_submitted += other.primitives_submitted;
        self.primitives_culled += other.primitives_culled;
        self.primitives_clipped += other.primitives_clipped;
        self.primitives_dropped += other.primitives_dropped;
        self.fragments_rasterized += other.fragments_rasterized;
        self.fragments_early_rejected += other.fragments_early_rejected;
        self.fragments_shaded += other.fragments_shaded;
        self.fragments_passed += other.fragments_passed;
        self.depth_fail += other.depth_fail;
        self.stencil_fail += other.stencil_fail;
        self.fragments_discarded += other.fragments_discarded;
        self.stencil_writes += other.stencil_writes;
        self.blended_writes += other.blended_writes;
        if self.texel_fetches.len() < other.texel_fetches.len() {
            self.texel_fetches.resize(other.texel_fetches.len(), 0);
        }
        for (a, b) in self.texel_fetches.iter_mut().zip(&other.texel_fetches) {
            *a += b;
        }
        self.dependent_fetches += other.dependent_fetches;
        self.bytes_read += other.bytes_read;
        self.bytes_written += other.bytes_written;
        self.texture_bytes_read += other.texture_bytes_read;
        self.ms += other.ms;
        self.stage_ms.accumulate(&other.stage_ms);
    }
}

/// The statistics of one rendered frame.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FrameStats {
    /// Worker threads used.
    pub threads: usize,
    /// Tiles rendered by each worker, indexed by worker.
    pub tiles_per_worker: Vec<u64>,
    /// One entry per pass, in order (work before the first named pass is pass "default").
    pub passes: Vec<PassStats>,
    /// Wall-clock time of the frame in milliseconds.
    pub wall_ms: f64,
    /// Whether the back-end stages were timed ([`StageTimes`]: clear, raster, fragment).
    pub stages_measured: bool,
}

impl FrameStats {
    /// All passes summed, named "frame".
    pub fn total(&self) -> PassStats {
        let mut total = PassStats::named("frame");
        for p in &self.passes {
            total.accumulate(p);
        }
        total
    }
}
