//! Runs a case through softgpu and compares two case outputs under the case's tolerance.

use glam::Mat4;
use softgpu::{
    Attribute, ColorBuffer, Command, Draw, FixedFunction, FragmentStage, FrameStats, Framebuffer, Renderer, Texture,
    TextureStages, TextureUnit, VertexAttributes,
};

use crate::case::{Case, CaseCommand, CaseOutput, Tolerance};

/// softgpu's inputs for a case, built once: one fixed-function program and one set of vertex
/// arrays per draw, and the textures. Benchmarks build them outside the timed loop.
#[derive(Debug, Clone)]
pub struct SoftgpuInputs {
    programs: Vec<FixedFunction>,
    arrays: Vec<VertexAttributes>,
    textures: Vec<Texture>,
}

impl SoftgpuInputs {
    /// Builds the programs, arrays and textures of `case`.
    pub fn new(case: &Case) -> Result<Self, String> {
        let mut textures = Vec::new();
        for (i, t) in case.textures.iter().enumerate() {
            let mut texture = Texture::new(t.target, t.format, t.width, t.height, t.depth)
                .map_err(|e| format!("{}: texture {i}: {e}", case.name))?;
            for image in &t.images {
                texture
                    .upload_face(image.face, image.level, &image.texels)
                    .map_err(|e| format!("{}: texture {i}: {e}", case.name))?;
            }
            if t.generate_mipmaps {
                texture.generate_mipmaps(false);
            }
            textures.push(texture);
        }
        let mut programs = Vec::new();
        let mut arrays = Vec::new();
        for command in &case.commands {
            if let CaseCommand::Draw(d) = command {
                programs.push(FixedFunction {
                    eye_from_object: Mat4::from_cols_array(&d.modelview),
                    clip_from_eye: Mat4::from_cols_array(&d.projection),
                    lighting: d.lighting.clone(),
                    clip_planes: d.clip_planes.clone(),
                    texture_units: d.texture_units.iter().map(|u| u.coords.clone()).collect(),
                });
                let mut a = VertexAttributes::from_positions(d.vertices.iter().map(|v| v.position).collect());
                a.colors = Attribute::PerVertex(d.vertices.iter().map(|v| v.color).collect());
                a.normals = Attribute::PerVertex(d.vertices.iter().map(|v| v.normal).collect());
                a.secondary_colors = Attribute::PerVertex(d.vertices.iter().map(|v| v.secondary_color).collect());
                a.fog_coordinates = Attribute::PerVertex(d.vertices.iter().map(|v| v.fog_coordinate).collect());
                a.texcoords = (0..d.texture_units.len())
                    .map(|unit| {
                        Attribute::PerVertex(
                            d.vertices
                                .iter()
                                .map(|v| v.texcoords.get(unit).copied().unwrap_or([0.0, 0.0, 0.0, 1.0]))
                                .collect(),
                        )
                    })
                    .collect();
                arrays.push(a);
            }
        }
        Ok(SoftgpuInputs { programs, arrays, textures })
    }

    /// The fixed-function texture stages of each draw (`None` for draws without texturing, colour
    /// sum or fog, which take the plain colour stage). GL sums the colours whenever lighting is
    /// on (3.9); only separate specular makes the lit secondary colour non-zero, so the sum is
    /// enabled for that or for COLOR_SUM.
    pub fn stages<'a>(&'a self, case: &Case) -> Vec<Option<TextureStages<'a>>> {
        case.commands
            .iter()
            .filter_map(|c| match c {
                CaseCommand::Draw(d) => Some(d),
                _ => None,
            })
            .map(|d| {
                let color_sum = d.color_sum || (d.lighting.enabled && d.lighting.separate_specular);
                (!d.texture_units.is_empty() || color_sum || d.fog.is_some()).then(|| TextureStages {
                    units: d
                        .texture_units
                        .iter()
                        .map(|u| {
                            u.texture.and_then(|t| self.textures.get(t)).map(|texture| TextureUnit {
                                texture,
                                sampler: u.sampler,
                                env: u.env,
                                shader: u.shader,
                            })
                        })
                        .collect(),
                    precision: Default::default(),
                    register_combiners: None,
                    color_sum,
                    fog: d.fog,
                })
            })
            .collect()
    }

    /// The pipeline commands of `case` (the case these inputs were built from), with the stages
    /// from [`Self::stages`]. Texture copies are not pipeline commands and are left out.
    pub fn commands<'a>(&'a self, case: &'a Case, stages: &'a [Option<TextureStages<'a>>]) -> Vec<Command<'a>> {
        self.commands_in(case, stages, 0..case.commands.len())
    }

    /// [`Self::commands`] for the case commands in `range` only.
    pub fn commands_in<'a>(
        &'a self,
        case: &'a Case,
        stages: &'a [Option<TextureStages<'a>>],
        range: std::ops::Range<usize>,
    ) -> Vec<Command<'a>> {
        let mut draw_index = 0;
        let mut out = Vec::new();
        for (index, command) in case.commands.iter().enumerate() {
            let inside = range.contains(&index);
            match command {
                CaseCommand::Pass { name } if inside => out.push(Command::Pass(name)),
                CaseCommand::Clear(c) if inside => out.push(Command::Clear(*c)),
                CaseCommand::Draw(d) => {
                    let i = draw_index;
                    draw_index += 1;
                    if inside {
                        out.push(Command::Draw(Draw {
                            state: d.state,
                            vertex_program: &self.programs[i],
                            fragment: match &stages[i] {
                                Some(s) => FragmentStage::Textured(s),
                                None => FragmentStage::Color,
                            },
                            attributes: &self.arrays[i],
                            topology: d.topology,
                            indices: d.indices.as_deref(),
                        }));
                    }
                }
                _ => {}
            }
        }
        out
    }
}

/// The case output of a rendered target: its buffers in GL row order and the samples passed
/// per pass.
pub fn output_of(target: &Framebuffer, stats: &FrameStats) -> CaseOutput {
    CaseOutput {
        width: target.width(),
        height: target.height(),
        color_rgba8: match &target.color {
            Some(ColorBuffer::Rgba8(s)) => Some(s.rows_bottom_up().into_iter().flatten().collect()),
            _ => None,
        },
        color_f32: match &target.color {
            Some(ColorBuffer::Rgba32F(s)) => Some(s.rows_bottom_up()),
            _ => None,
        },
        depth: target.read_depth_raw_bottom_up(),
        stencil: target.read_stencil_bottom_up(),
        samples_passed: stats.passes.iter().map(|p| p.fragments_passed).collect(),
    }
}

/// Runs `case` through softgpu with `renderer`. A texture copy splits the frame: the commands
/// before it are rendered, the texture is updated from the target, and rendering goes on with
/// the new texel values (passes continue across the split).
pub fn run_softgpu(case: &Case, renderer: &Renderer) -> Result<CaseOutput, String> {
    let mut target = Framebuffer::new(case.framebuffer).map_err(|e| format!("{}: {e}", case.name))?;
    let mut inputs = SoftgpuInputs::new(case)?;
    let n = case.commands.len();
    let mut samples: Vec<u64> = Vec::new();
    let mut start = 0;
    let mut last_stats: Option<FrameStats>;
    loop {
        let end = case.commands[start..]
            .iter()
            .position(|c| matches!(c, CaseCommand::CopyTexSubImage(_)))
            .map_or(n, |p| start + p);
        {
            let stages = inputs.stages(case);
            let commands = inputs.commands_in(case, &stages, start..end);
            let stats = renderer.render(&mut target, &commands).map_err(|e| format!("{}: {e}", case.name))?;
            let continues = start > 0 && !matches!(case.commands.get(start), Some(CaseCommand::Pass { .. }));
            for (k, pass) in stats.passes.iter().enumerate() {
                match samples.last_mut() {
                    Some(last) if k == 0 && continues => *last += pass.fragments_passed,
                    _ => samples.push(pass.fragments_passed),
                }
            }
            last_stats = Some(stats);
        }
        if end == n {
            break;
        }
        if let CaseCommand::CopyTexSubImage(copy) = &case.commands[end] {
            let texture = inputs
                .textures
                .get_mut(copy.texture)
                .ok_or_else(|| format!("{}: copy into texture {} which does not exist", case.name, copy.texture))?;
            texture
                .copy_from_framebuffer(copy.face, copy.level, copy.xoffset, copy.yoffset, &target, copy.rect)
                .map_err(|e| format!("{}: command {end}: {e}", case.name))?;
        }
        start = end + 1;
    }
    let mut output = output_of(&target, &last_stats.unwrap_or_default());
    output.samples_passed = samples;
    Ok(output)
}

/// The outcome of comparing two outputs of one case.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// Pixels that differ in any buffer beyond the per-value tolerances.
    pub differing_pixels: usize,
    /// All pixels.
    pub pixels: usize,
    /// Largest colour channel difference (in 1/255 for RGBA8).
    pub max_channel_diff: f64,
    /// Largest depth difference in units of the buffer's resolution (D24 steps, or f32 ULPs).
    pub max_depth_diff: u64,
    /// Number of pixels whose stencil differs.
    pub stencil_diffs: usize,
    /// Samples passed per pass on each side.
    pub samples_passed: (Vec<u64>, Vec<u64>),
    /// Whether the tolerance holds.
    pub within_tolerance: bool,
}

impl Comparison {
    /// Fraction of differing pixels.
    pub fn fraction(&self) -> f64 {
        self.differing_pixels as f64 / self.pixels.max(1) as f64
    }
}

/// Compares two outputs of `case`.
pub fn compare(case: &Case, a: &CaseOutput, b: &CaseOutput) -> Comparison {
    let pixels = (a.width * a.height) as usize;
    let (channel_tol, depth_tol, max_fraction) = match case.tolerance {
        Tolerance::Exact => (0.0, 0, 0.0),
        Tolerance::EdgePixels { max_fraction, max_channel_diff, max_depth_diff } => {
            (max_channel_diff as f64, max_depth_diff as u64, max_fraction)
        }
    };
    let mut differs = vec![false; pixels];
    let mut max_channel_diff = 0.0f64;
    let mut max_depth_diff = 0u64;
    let mut stencil_diffs = 0;
    let sizes_match = a.width == b.width && a.height == b.height;
    if sizes_match {
        if let (Some(ca), Some(cb)) = (&a.color_rgba8, &b.color_rgba8) {
            for (i, (pa, pb)) in ca.chunks(4).zip(cb.chunks(4)).enumerate() {
                let d = pa.iter().zip(pb).map(|(x, y)| x.abs_diff(*y) as f64).fold(0.0, f64::max);
                max_channel_diff = max_channel_diff.max(d);
                differs[i] |= d > channel_tol;
            }
        }
        if let (Some(ca), Some(cb)) = (&a.color_f32, &b.color_f32) {
            for (i, (pa, pb)) in ca.iter().zip(cb).enumerate() {
                let d = pa.iter().zip(pb).map(|(x, y)| ((x - y).abs() * 255.0) as f64).fold(0.0, f64::max);
                max_channel_diff = max_channel_diff.max(d);
                differs[i] |= d.is_nan() || d > channel_tol.max(1e-3);
            }
        }
        if let (Some(da), Some(db)) = (&a.depth, &b.depth) {
            for (i, (x, y)) in da.iter().zip(db).enumerate() {
                // D24 values and f32 bit patterns of values in [0, 1] both order as integers.
                let d = (*x as i64 - *y as i64).unsigned_abs();
                max_depth_diff = max_depth_diff.max(d);
                differs[i] |= d > depth_tol;
            }
        }
        if let (Some(sa), Some(sb)) = (&a.stencil, &b.stencil) {
            for (i, (x, y)) in sa.iter().zip(sb).enumerate() {
                if x != y {
                    stencil_diffs += 1;
                    differs[i] = true;
                }
            }
        }
    }
    let buffers_match = a.color_rgba8.is_some() == b.color_rgba8.is_some()
        && a.color_f32.is_some() == b.color_f32.is_some()
        && a.depth.is_some() == b.depth.is_some()
        && a.stencil.is_some() == b.stencil.is_some();
    let differing_pixels = if sizes_match { differs.iter().filter(|&&d| d).count() } else { pixels };
    let samples_ok = a.samples_passed.len() == b.samples_passed.len()
        && a.samples_passed
            .iter()
            .zip(&b.samples_passed)
            .all(|(x, y)| x.abs_diff(*y) as f64 <= max_fraction * pixels as f64);
    let within_tolerance =
        sizes_match && buffers_match && samples_ok && differing_pixels as f64 <= max_fraction * pixels as f64;
    Comparison {
        differing_pixels,
        pixels,
        max_channel_diff,
        max_depth_diff,
        stencil_diffs,
        samples_passed: (a.samples_passed.clone(), b.samples_passed.clone()),
        within_tolerance,
    }
}

/// An image of the differences between two RGBA8 outputs (rows top-down): differing pixels red
/// on a darkened copy of `a`.
pub fn diff_image(a: &CaseOutput, b: &CaseOutput) -> Option<Vec<u8>> {
    let (ca, cb) = (a.color_rgba8.as_ref()?, b.color_rgba8.as_ref()?);
    let (w, h) = (a.width as usize, a.height as usize);
    let mut out = vec![0u8; w * h * 4];
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) * 4;
            let o = ((h - 1 - y) * w + x) * 4;
            let same = ca[i..i + 4] == cb[i..i + 4];
            out[o..o + 4].copy_from_slice(&if same {
                [ca[i] / 3, ca[i + 1] / 3, ca[i + 2] / 3, 255]
            } else {
                [255, 0, 0, 255]
            });
        }
    }
    Some(out)
}

/// RGBA8 rows of an output flipped to top-down order, for writing images.
pub fn rgba8_top_down(output: &CaseOutput) -> Option<Vec<u8>> {
    let c = output.color_rgba8.as_ref()?;
    let row = output.width as usize * 4;
    Some(c.chunks(row).rev().flatten().copied().collect())
}
