//! Shade-first (Catmull 1974; Catmull and Smith 1980, as the lecture puts it): tessellate a parametric surface uniformly or adaptively, shade it in its own (u, v) domain into a texture, then warp the shaded texture onto the surface in image space.
//!
//! **Tessellation.** The surface's (u, v) domain is cut into rectangular cells. Uniformly: a
//! 2^a × 2^b grid. Adaptively (Catmull's subdivision until the pieces are small on screen): a
//! cell is split in u when a u-running line across it (at its bottom, middle or top, each measured
//! through its midpoint) projects longer than `max_edge_pixels`, in v likewise, up to a
//! finest level; cells wholly outside one side of the view frustum (widened by half) are not split. Cells of
//! different sizes meet at T-junctions; each cell is therefore triangulated as a fan from its
//! centre through every cell corner that lies on its boundary, so neighbours share every edge
//! and vertex (no cracks), and a corner is evaluated from the same integer (u, v) in every cell
//! that uses it, so shared vertices are bit-identical. Periodic directions (a torus) wrap.
//!
//! **Shading in texture space.** An offscreen pass draws the tessellation at clip position
//! (2u − 1, 2v − 1): texel (i, j) of a W × H target is the fragment at u = (i + ½)/W,
//! v = (j + ½)/H, and [`ShadeProgram`] evaluates the lighting there from the analytic surface
//! (object-space point and normal moved to world space), which a texture then holds.
//! The final pass draws the same triangles in perspective with that texture REPLACEd onto them:
//! the warp. The reference ([`SurfaceVertexProgram`] with the same [`ShadeProgram`]) evaluates
//! the lighting at each pixel's interpolated (u, v), in image space; the two differ only by the
//! resampling of the shaded texture.

use std::collections::{BTreeSet, HashMap};

use glam::{Mat3, Mat4, Vec3, Vec4};
use softgpu::{
    Attribute, ColorFormat, FragmentOutput, FragmentProgram, FragmentStamp, FramebufferDescriptor, MagFilter,
    MinFilter, SamplerState, ShadedVertex, VaryingLayout, VertexAttributes, VertexProgram, WrapMode, STAMP_LANES,
};

use crate::bump_eye::write_opaque;

/// The finest subdivision level in either direction.
pub const MAX_LEVEL: u32 = 12;
/// Integer units across the domain: cell corners and centres down to [`MAX_LEVEL`] are integers.
const FINE: u32 = 1 << (MAX_LEVEL + 1);

/// A surface P(u, v) over [0, 1]², oriented so that ∂P/∂u × ∂P/∂v points out of it.
pub trait ParametricSurface: Send + Sync {
    /// The object-space point at (u, v).
    fn point(&self, u: f32, v: f32) -> Vec3;
    /// The object-space unit normal at (u, v).
    fn normal(&self, u: f32, v: f32) -> Vec3;
    /// Whether the surface wraps around in u and in v (P(0, v) = P(1, v)).
    fn periodic(&self) -> [bool; 2];
}

/// A torus around the y axis: u runs around the axis (radius `major`), v around the tube
/// (radius `minor`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Torus {
    /// Distance from the axis to the tube's centre.
    pub major: f32,
    /// The tube's radius.
    pub minor: f32,
}

impl ParametricSurface for Torus {
    fn point(&self, u: f32, v: f32) -> Vec3 {
        let (a, b) = (std::f32::consts::TAU * u, std::f32::consts::TAU * v);
        let rho = self.major + self.minor * b.cos();
        Vec3::new(rho * a.cos(), self.minor * b.sin(), -rho * a.sin())
    }

    fn normal(&self, u: f32, v: f32) -> Vec3 {
        let (a, b) = (std::f32::consts::TAU * u, std::f32::consts::TAU * v);
        Vec3::new(b.cos() * a.cos(), b.sin(), -b.cos() * a.sin())
    }

    fn periodic(&self) -> [bool; 2] {
        [true, true]
    }
}

/// A tessellated surface: vertex arrays (positions, normals, unit 0 = (u, v, 0, 1)) and an
/// indexed triangle list, CCW seen from outside.
#[derive(Clone, Debug, PartialEq)]
pub struct Tessellation {
    /// The vertices.
    pub attributes: VertexAttributes,
    /// Three indices per triangle.
    pub indices: Vec<u32>,
    /// Cells of the (u, v) domain.
    pub cells: usize,
    /// The finest level reached in u and in v.
    pub levels: [u32; 2],
}

impl Tessellation {
    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }
}

/// A cell [u0, u1] × [v0, v1] of the domain in integer units.
#[derive(Clone, Copy, Debug)]
struct Cell {
    u0: u32,
    u1: u32,
    v0: u32,
    v1: u32,
}

/// The uniform 2^`levels[0]` × 2^`levels[1]` grid (levels at most [`MAX_LEVEL`]).
pub fn tessellate_uniform(surface: &dyn ParametricSurface, levels: [u32; 2]) -> Tessellation {
    let [lu, lv] = levels.map(|l| l.min(MAX_LEVEL));
    let (du, dv) = (FINE >> lu, FINE >> lv);
    let mut cells = Vec::new();
    for j in 0..(1u32 << lv) {
        for i in 0..(1u32 << lu) {
            cells.push(Cell { u0: i * du, u1: (i + 1) * du, v0: j * dv, v1: (j + 1) * dv });
        }
    }
    triangulate(surface, &cells, [lu, lv])
}

/// How adaptive tessellation measures the screen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveTarget {
    /// Clip from object space of the final view.
    pub clip_from_object: Mat4,
    /// The viewport's size in pixels.
    pub viewport: (u32, u32),
    /// Lines across a cell longer than this on screen split it.
    pub max_edge_pixels: f32,
    /// Levels every cell reaches in u and v before measuring (the coarsest grid).
    pub min_levels: [u32; 2],
    /// The finest levels in u and v (at most [`MAX_LEVEL`]).
    pub max_levels: [u32; 2],
}

/// Adaptive tessellation that cannot be done.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum TessellationError {
    /// The edge bound is not a positive number of pixels.
    #[error("adaptive tessellation: max_edge_pixels {0} is not positive")]
    EdgeLength(f32),
    /// The viewport is empty.
    #[error("adaptive tessellation: viewport {0}x{1} is empty")]
    Viewport(u32, u32),
}

/// Adaptive tessellation by projected size (see the module docs).
pub fn tessellate_adaptive(
    surface: &dyn ParametricSurface,
    target: &AdaptiveTarget,
) -> Result<Tessellation, TessellationError> {
    if target.max_edge_pixels.is_nan() || target.max_edge_pixels <= 0.0 {
        return Err(TessellationError::EdgeLength(target.max_edge_pixels));
    }
    if target.viewport.0 == 0 || target.viewport.1 == 0 {
        return Err(TessellationError::Viewport(target.viewport.0, target.viewport.1));
    }
    let max = target.max_levels.map(|l| l.min(MAX_LEVEL));
    let min = [target.min_levels[0].min(max[0]), target.min_levels[1].min(max[1])];
    let (du, dv) = (FINE >> min[0], FINE >> min[1]);
    let mut stack = Vec::new();
    for j in 0..(1u32 << min[1]) {
        for i in 0..(1u32 << min[0]) {
            stack.push(Cell { u0: i * du, u1: (i + 1) * du, v0: j * dv, v1: (j + 1) * dv });
        }
    }
    let (min_du, min_dv) = (FINE >> max[0], FINE >> max[1]);
    let mut leaves = Vec::new();
    let mut reached = min;
    while let Some(c) = stack.pop() {
        let (split_u, split_v) = measure(surface, target, c);
        let split_u = split_u && c.u1 - c.u0 > min_du;
        let split_v = split_v && c.v1 - c.v0 > min_dv;
        let um = (c.u0 + c.u1) / 2;
        let vm = (c.v0 + c.v1) / 2;
        match (split_u, split_v) {
            (false, false) => {
                reached[0] = reached[0].max((FINE / (c.u1 - c.u0)).trailing_zeros());
                reached[1] = reached[1].max((FINE / (c.v1 - c.v0)).trailing_zeros());
                leaves.push(c);
            }
            (true, false) => {
                stack.push(Cell { u1: um, ..c });
                stack.push(Cell { u0: um, ..c });
            }
            (false, true) => {
                stack.push(Cell { v1: vm, ..c });
                stack.push(Cell { v0: vm, ..c });
            }
            (true, true) => {
                stack.push(Cell { u1: um, v1: vm, ..c });
                stack.push(Cell { u0: um, v1: vm, ..c });
                stack.push(Cell { u1: um, v0: vm, ..c });
                stack.push(Cell { u0: um, v0: vm, ..c });
            }
        }
    }
    leaves.sort_by_key(|c| (c.v0, c.u0));
    Ok(triangulate(surface, &leaves, reached))
}

/// (u, v) of integer coordinates.
fn domain(i: u32, j: u32) -> (f32, f32) {
    (i as f32 / FINE as f32, j as f32 / FINE as f32)
}

/// The object-space point at integer (i, j), wrapped where the surface is periodic, so that both
/// ends of a period give the same bits.
fn point_at(surface: &dyn ParametricSurface, i: u32, j: u32) -> (Vec3, Vec3) {
    let [pu, pv] = surface.periodic();
    let i = if pu { i % FINE } else { i };
    let j = if pv { j % FINE } else { j };
    let (u, v) = domain(i, j);
    (surface.point(u, v), surface.normal(u, v))
}

/// Whether a cell is too long on screen in u and in v.
fn measure(surface: &dyn ParametricSurface, target: &AdaptiveTarget, c: Cell) -> (bool, bool) {
    let us = [c.u0, (c.u0 + c.u1) / 2, c.u1];
    let vs = [c.v0, (c.v0 + c.v1) / 2, c.v1];
    let mut clip = [[Vec4::ZERO; 3]; 3];
    for (b, &v) in vs.iter().enumerate() {
        for (a, &u) in us.iter().enumerate() {
            clip[b][a] = target.clip_from_object * point_at(surface, u, v).0.extend(1.0);
        }
    }
    let all: Vec<Vec4> = clip.iter().flatten().copied().collect();
    // Wholly outside one side of the frustum widened by half (a guard band, as the samples miss
    // the bulge of a curved cell between them): stays coarse.
    let outside = |f: &dyn Fn(Vec4) -> bool| all.iter().all(|&p| f(p));
    let guard = 1.5;
    if outside(&|p| p.x > guard * p.w)
        || outside(&|p| p.x < -guard * p.w)
        || outside(&|p| p.y > guard * p.w)
        || outside(&|p| p.y < -guard * p.w)
        || outside(&|p| p.z > p.w)
        || outside(&|p| p.z < -p.w)
    {
        return (false, false);
    }
    if all.iter().any(|p| p.w <= 1e-6) {
        return (true, true);
    }
    let (w, h) = (target.viewport.0 as f32, target.viewport.1 as f32);
    let window = |p: Vec4| glam::Vec2::new((p.x / p.w + 1.0) * 0.5 * w, (p.y / p.w + 1.0) * 0.5 * h);
    let polyline = |a: Vec4, m: Vec4, b: Vec4| window(a).distance(window(m)) + window(m).distance(window(b));
    let along_u = (0..3).map(|b| polyline(clip[b][0], clip[b][1], clip[b][2])).fold(0.0, f32::max);
    let along_v = (0..3).map(|a| polyline(clip[0][a], clip[1][a], clip[2][a])).fold(0.0, f32::max);
    (along_u > target.max_edge_pixels, along_v > target.max_edge_pixels)
}

/// Fans every cell from its centre through the cell corners on its boundary (two triangles when
/// there are only its own four).
fn triangulate(surface: &dyn ParametricSurface, cells: &[Cell], levels: [u32; 2]) -> Tessellation {
    let [pu, pv] = surface.periodic();
    let wrap_u = |i: u32| if pu { i % FINE } else { i };
    let wrap_v = |j: u32| if pv { j % FINE } else { j };
    // Corners on each line of constant v (their u) and constant u (their v).
    let mut rows: HashMap<u32, BTreeSet<u32>> = HashMap::new();
    let mut columns: HashMap<u32, BTreeSet<u32>> = HashMap::new();
    for c in cells {
        for (i, j) in [(c.u0, c.v0), (c.u1, c.v0), (c.u1, c.v1), (c.u0, c.v1)] {
            rows.entry(wrap_v(j)).or_default().insert(wrap_u(i));
            columns.entry(wrap_u(i)).or_default().insert(wrap_v(j));
        }
    }
    let between = |set: Option<&BTreeSet<u32>>, lo: u32, hi: u32| -> Vec<u32> {
        set.map(|s| s.range(lo + 1..hi).copied().collect()).unwrap_or_default()
    };
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut texcoords = Vec::new();
    let mut index: HashMap<(u32, u32), u32> = HashMap::new();
    let mut vertex = |i: u32, j: u32| -> u32 {
        *index.entry((i, j)).or_insert_with(|| {
            let (p, n) = point_at(surface, i, j);
            let (u, v) = domain(i, j);
            positions.push([p.x, p.y, p.z, 1.0]);
            normals.push(n.to_array());
            texcoords.push([u, v, 0.0, 1.0]);
            positions.len() as u32 - 1
        })
    };
    let mut indices = Vec::new();
    for c in cells {
        let mut boundary = vec![(c.u0, c.v0)];
        boundary.extend(between(rows.get(&wrap_v(c.v0)), c.u0, c.u1).into_iter().map(|i| (i, c.v0)));
        boundary.push((c.u1, c.v0));
        boundary.extend(between(columns.get(&wrap_u(c.u1)), c.v0, c.v1).into_iter().map(|j| (c.u1, j)));
        boundary.push((c.u1, c.v1));
        boundary.extend(between(rows.get(&wrap_v(c.v1)), c.u0, c.u1).into_iter().rev().map(|i| (i, c.v1)));
        boundary.push((c.u0, c.v1));
        boundary.extend(between(columns.get(&wrap_u(c.u0)), c.v0, c.v1).into_iter().rev().map(|j| (c.u0, j)));
        let ids: Vec<u32> = boundary.iter().map(|&(i, j)| vertex(i, j)).collect();
        if ids.len() == 4 {
            indices.extend_from_slice(&[ids[0], ids[1], ids[2], ids[0], ids[2], ids[3]]);
        } else {
            let centre = vertex((c.u0 + c.u1) / 2, (c.v0 + c.v1) / 2);
            for k in 0..ids.len() {
                indices.extend_from_slice(&[centre, ids[k], ids[(k + 1) % ids.len()]]);
            }
        }
    }
    let mut attributes = VertexAttributes::from_positions(positions);
    attributes.normals = Attribute::PerVertex(normals);
    attributes.texcoords = vec![Attribute::PerVertex(texcoords)];
    Tessellation { attributes, indices, cells: cells.len(), levels }
}

/// The lighting evaluated on the surface: a point light, Blinn–Phong, and a smooth procedural
/// albedo pattern in (u, v), all in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceShading {
    /// World from object space of the surface.
    pub world_from_object: Mat4,
    /// The light's world position.
    pub light_position: Vec3,
    /// The light's colour.
    pub light_color: Vec3,
    /// The viewer's world position (the specular term depends on it).
    pub eye: Vec3,
    /// Ambient light, as a fraction of the albedo.
    pub ambient: f32,
    /// The two albedos the pattern blends.
    pub albedo: [Vec3; 2],
    /// Pattern frequency in u and v (cycles over the domain).
    pub pattern: [f32; 2],
    /// Specular reflectance.
    pub specular: f32,
    /// Blinn–Phong exponent.
    pub shininess: f32,
}

impl SurfaceShading {
    /// The shaded colour of `surface` at (u, v), each channel in [0, 1].
    pub fn shade(&self, surface: &dyn ParametricSurface, u: f32, v: f32) -> Vec3 {
        let p = self.world_from_object.transform_point3(surface.point(u, v));
        let normal_matrix = Mat3::from_mat4(self.world_from_object).inverse().transpose();
        let n = (normal_matrix * surface.normal(u, v)).normalize_or_zero();
        let l = (self.light_position - p).normalize_or_zero();
        let e = (self.eye - p).normalize_or_zero();
        let h = (l + e).normalize_or_zero();
        let tau = std::f32::consts::TAU;
        let f = 0.5 + 0.5 * (tau * self.pattern[0] * u).sin() * (tau * self.pattern[1] * v).sin();
        let x = ((f - 0.3) / 0.4).clamp(0.0, 1.0);
        let blend = x * x * (3.0 - 2.0 * x);
        let albedo = self.albedo[0].lerp(self.albedo[1], blend);
        let diffuse = n.dot(l).max(0.0);
        let specular = if diffuse > 0.0 { self.specular * n.dot(h).max(0.0).powf(self.shininess) } else { 0.0 };
        (albedo * (self.ambient + diffuse * self.light_color) + specular * self.light_color)
            .clamp(Vec3::ZERO, Vec3::ONE)
    }
}

/// The shading as a fragment program: varyings 0 and 1 are (u, v); alpha 1.
#[derive(Clone, Debug)]
pub struct ShadeProgram<S> {
    /// The surface.
    pub surface: S,
    /// The lighting.
    pub shading: SurfaceShading,
}

impl<S: ParametricSurface> FragmentProgram for ShadeProgram<S> {
    fn varyings_read(&self) -> usize {
        2
    }

    fn shade(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        for lane in 0..STAMP_LANES {
            if stamp.coverage & (1 << lane) == 0 {
                continue;
            }
            let c = self.shading.shade(&self.surface, stamp.varyings[0][lane], stamp.varyings[1][lane]);
            write_opaque(out, lane, c);
        }
    }
}

const UV_LAYOUT: VaryingLayout = VaryingLayout { count: 2, color_components: 0, back_colors: None, clip_distances: 0 };

/// The texture-space pass: each vertex at clip (2u − 1, 2v − 1, 0, 1), (u, v) from unit 0 as
/// varyings 0 and 1.
#[derive(Clone, Copy, Debug, Default)]
pub struct UvDomainVertexProgram;

impl VertexProgram for UvDomainVertexProgram {
    fn layout(&self) -> VaryingLayout {
        UV_LAYOUT
    }

    fn shade(&self, attributes: &VertexAttributes, index: usize, out: &mut ShadedVertex) {
        let [u, v, ..] = attributes.texcoords.first().map_or([0.0, 0.0, 0.0, 1.0], |t| t.get(index));
        out.clip = [2.0 * u - 1.0, 2.0 * v - 1.0, 0.0, 1.0];
        out.varyings[0] = u;
        out.varyings[1] = v;
    }
}

/// The image-space reference: the vertex in perspective, computed as the fixed-function stage
/// does (eye, then clip) so that coverage matches the warp pass exactly; (u, v) as varyings.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceVertexProgram {
    /// Eye from object space.
    pub eye_from_object: Mat4,
    /// Clip from eye space.
    pub clip_from_eye: Mat4,
}

impl VertexProgram for SurfaceVertexProgram {
    fn layout(&self) -> VaryingLayout {
        UV_LAYOUT
    }

    fn shade(&self, attributes: &VertexAttributes, index: usize, out: &mut ShadedVertex) {
        let eye = self.eye_from_object * Vec4::from_array(attributes.positions[index]);
        out.clip = (self.clip_from_eye * eye).to_array();
        let [u, v, ..] = attributes.texcoords.first().map_or([0.0, 0.0, 0.0, 1.0], |t| t.get(index));
        out.varyings[0] = u;
        out.varyings[1] = v;
    }
}

/// The texture-space target: `width` × `height` RGBA8, no depth.
pub fn texture_space_framebuffer(width: u32, height: u32) -> FramebufferDescriptor {
    FramebufferDescriptor { width, height, color: Some(ColorFormat::Rgba8), depth: None, stencil_bits: 0 }
}

/// The warp's sampler: bilinear, wrapping in the surface's periodic directions.
pub fn shaded_texture_sampler(periodic: [bool; 2]) -> SamplerState {
    let wrap = |p: bool| if p { WrapMode::Repeat } else { WrapMode::ClampToEdge };
    SamplerState {
        wrap_s: wrap(periodic[0]),
        wrap_t: wrap(periodic[1]),
        min_filter: MinFilter::Linear,
        mag_filter: MagFilter::Linear,
        ..Default::default()
    }
}
