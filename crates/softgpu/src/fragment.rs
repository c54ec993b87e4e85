//! The programmable fragment stage: a Rust program shades one 4×4 stamp (four 2×2 quads) at a time,
//! so that screen-space derivatives exist for every lane.

/// Lanes in a stamp.
pub const STAMP_LANES: usize = 16;

/// A 16-lane float vector, one value per stamp lane (lane order of [`crate::target::LANE_XY`]).
pub type Lanes = [f32; STAMP_LANES];

/// What a fragment program sees of one stamp.
#[derive(Debug)]
pub struct FragmentStamp<'a> {
    /// Window x of the stamp's lower-left pixel (a multiple of 4); in a packed stamp (see
    /// [`FragmentProgram::packs_quads`]), that of the stamp of its first quad.
    pub x: i32,
    /// Window y of the stamp's lower-left pixel (a multiple of 4), as `x`.
    pub y: i32,
    /// Covered lanes, bit i for lane i. Uncovered lanes hold interpolated values too (helper
    /// lanes), so that quad differences are defined.
    pub coverage: u16,
    /// True when the primitive is front-facing.
    pub front_facing: bool,
    /// Perspective-correct varyings, `varyings[k][lane]`.
    pub varyings: &'a [Lanes],
    /// Window depth in [0, 1] per lane (after polygon offset).
    pub depth: &'a Lanes,
}

impl FragmentStamp<'_> {
    /// d/dx of `values` per lane, from the difference across each 2×2 quad.
    pub fn ddx(values: &Lanes) -> Lanes {
        let mut out = [0.0; STAMP_LANES];
        for quad in 0..4 {
            let b = quad * 4;
            let bottom = values[b + 1] - values[b];
            let top = values[b + 3] - values[b + 2];
            out[b] = bottom;
            out[b + 1] = bottom;
            out[b + 2] = top;
            out[b + 3] = top;
        }
        out
    }

    /// d/dy of `values` per lane, from the difference across each 2×2 quad.
    pub fn ddy(values: &Lanes) -> Lanes {
        let mut out = [0.0; STAMP_LANES];
        for quad in 0..4 {
            let b = quad * 4;
            let left = values[b + 2] - values[b];
            let right = values[b + 3] - values[b + 1];
            out[b] = left;
            out[b + 1] = right;
            out[b + 2] = left;
            out[b + 3] = right;
        }
        out
    }
}

/// What a fragment program writes for one stamp.
#[derive(Clone, Debug)]
pub struct FragmentOutput {
    /// RGBA colour, `color[channel][lane]`.
    pub color: [Lanes; 4],
    /// The colour as packed RGBA8 words instead, where the program has it so: byte c of a lane's
    /// word is channel c as k / 255 (what [`crate::StampSampler::sample_words`] returns). When
    /// set, the back end reads it and not `color`; an RGBA8 target then takes the words as they
    /// are, the same bits as the colours k / 255 would give, without converting.
    pub color_words: Option<[u32; STAMP_LANES]>,
    /// Lanes discarded by the program (GLSL `discard`, texkill).
    pub discard: u16,
    /// Texels the program read (add the `fetches` that [`crate::sampler::sample`] reports), for
    /// the pass statistics.
    pub texel_fetches: u64,
    /// Of those, texels read at coordinates computed from earlier texels.
    pub dependent_fetches: u64,
}

impl Default for FragmentOutput {
    fn default() -> Self {
        FragmentOutput {
            color: [[0.0; STAMP_LANES]; 4],
            color_words: None,
            discard: 0,
            texel_fetches: 0,
            dependent_fetches: 0,
        }
    }
}

impl FragmentOutput {
    /// The colour as channels: `color`, or [`FragmentOutput::color_words`]' bytes k as k / 255
    /// (which then replace `color`).
    #[inline(always)]
    pub fn resolve_color(&mut self) -> &[Lanes; 4] {
        if let Some(words) = self.color_words.take() {
            self.color = crate::sampler_stamp::word_channels(&words);
        }
        &self.color
    }
}

/// A programmable fragment stage written in Rust. It must be pure; it runs on any worker.
pub trait FragmentProgram: Sync {
    /// Number of varyings read (the rasterizer interpolates only these).
    fn varyings_read(&self) -> usize;
    /// True if the program can discard lanes; early depth/stencil then waits for the program.
    fn may_discard(&self) -> bool {
        false
    }
    /// True if the program may be handed packed stamps: the live quads of up to four partly
    /// covered stamps of one draw in one stamp, each quad whole (its lanes' differences intact),
    /// so that the program runs once for all of them. Only a program that does not read the
    /// stamp's window position ([`FragmentStamp::x`] and `y`, which are then the first quad's)
    /// may say yes; it pays where a run costs much more than moving a stamp's varyings (texture
    /// lookups), and costs a few percent where it does not. Off by default.
    fn packs_quads(&self) -> bool {
        false
    }
    /// Shades the covered lanes of `stamp` into `out` (uncovered lanes are ignored).
    fn shade(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput);
    /// Bytes one of its texel fetches reads, for the texture-bytes statistic: the format size of
    /// the textures it samples (default 4, an RGBA8 or 24-bit depth texel).
    fn bytes_per_texel(&self) -> u32 {
        4
    }
}
