//! Stencil shadow volumes (Heidmann; Everitt & Kilgard z-fail, infinite extrusion): geometry and stencil passes.
//!
//! A frame with shadow volumes is three passes:
//! 1. the scene with depth writes (ambient colour, or depth only), stencil cleared to 0;
//! 2. each occluder's [`shadow_volume`] with [`zfail_stencil_state`] (or [`zpass_stencil_state`]
//!    when the camera is known to be outside every volume): afterwards the stencil is non-zero
//!    exactly where the visible surface is in shadow;
//! 3. the scene lit, with [`unshadowed_stencil`] (stencil == 0) and an `EQUAL` depth test.
//!
//! **Infinity.** The far cap and the side quads reach infinity (homogeneous w = 0). Their depth
//! must not be clipped away by the far plane: [`zfail_stencil_state`] turns depth clamp on
//! (ARB_depth_clamp: no near/far clipping, window z clamped to the depth range, so points at
//! infinity land on depth 1 and fail `LESS` against every stored depth, the cleared 1.0
//! included). The alternative of Everitt & Kilgard is the [`infinite_perspective`] projection:
//! points at infinity map exactly to z_ndc = 1 and softgpu's inclusive far test keeps them, so
//! the volume pass may then run with `depth_clamp = false`.
//!
//! **Orientation.** Every face of a volume winds counter-clockwise seen from outside the volume
//! (GL's default front face), consistently with [`crate::mesh_tools::Adjacency::lit_faces`]: the
//! near cap is the light-facing triangles as given, the far cap the same triangles extruded and
//! reversed, and each silhouette edge `(a, b)` (running in its lit triangle's winding) gives the
//! quad `(b, a, a∞, b∞)`.

use std::collections::{HashMap, HashSet};

use glam::{Mat4, Vec4};
use softgpu::{
    BlendComponent, BlendEquation, BlendFactor, BlendState, ColorMask, CompareFunction, CullMode, DepthState,
    RenderState, StencilFaceState, StencilOperation, StencilState, Topology, VertexAttributes,
};

use crate::mesh_tools::{build_adjacency, MeshError};
use crate::Mesh;

/// How open (boundary) edges are treated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum OpenEdges {
    /// A mesh with open edges is [`MeshError::NotClosed`].
    #[default]
    Error,
    /// Open edges always count as silhouette edges. An open mesh is then capped on both sides
    /// (every triangle is a cap, turned to face the light) and each lit/unlit edge is extruded
    /// twice, so the volume is the union of the triangles' own volumes: the stencil counts the
    /// surfaces between a point and the light (non-zero exactly in shadow, up to wrapping at
    /// 2^s). A closed mesh gives the same volume as with [`OpenEdges::Error`].
    Silhouette,
}

/// A shadow volume: a homogeneous triangle mesh, closed (every edge used twice, in opposite
/// directions), faces wound counter-clockwise seen from outside.
///
/// Triangles come in order: `near_cap`, then `far_cap`, then `sides` triangles.
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowVolume {
    /// The volume: positions `[x, y, z, 1]` on the occluder and `[x, y, z, 0]` at infinity, an
    /// indexed triangle list, colours GL's current white.
    pub mesh: Mesh,
    /// Triangles of the near cap (the light-facing triangles of the occluder).
    pub near_cap: usize,
    /// Triangles of the far cap (the near cap extruded to infinity; 0 for a directional light,
    /// whose far cap degenerates to the single point −L at infinity and is omitted).
    pub far_cap: usize,
    /// Triangles of the side quads: 2 per extruded silhouette edge for a point light, 1 for a
    /// directional light (the quad's far edge degenerates to the point −L).
    pub sides: usize,
    /// Silhouette edges extruded (an open mesh's lit/unlit edges count twice, see
    /// [`OpenEdges::Silhouette`]).
    pub silhouette_edges: usize,
}

impl ShadowVolume {
    /// The number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.near_cap + self.far_cap + self.sides
    }

    fn empty() -> Self {
        ShadowVolume {
            mesh: Mesh {
                attributes: VertexAttributes::from_positions(Vec::new()),
                indices: Some(Vec::new()),
                topology: Topology::TriangleList,
            },
            near_cap: 0,
            far_cap: 0,
            sides: 0,
            silhouette_edges: 0,
        }
    }
}

/// A bit pattern key for exact comparison (−0 and +0 merged), as the mesh tools weld.
fn key3(p: [f32; 3]) -> [u32; 3] {
    p.map(|c| if c == 0.0 { 0 } else { c.to_bits() })
}

/// Output vertices: each occluder position once on the occluder and once at infinity.
struct Vertices<'a> {
    positions: &'a [[f32; 3]],
    light: [f32; 4],
    canonical: Vec<u32>,
    finite: Vec<u32>,
    infinite: Vec<u32>,
    out: Vec<[f32; 4]>,
}

impl Vertices<'_> {
    fn finite(&mut self, index: u32) -> u32 {
        let c = self.canonical[index as usize] as usize;
        if self.finite[c] == u32::MAX {
            let p = self.positions[c];
            self.finite[c] = self.out.len() as u32;
            self.out.push([p[0], p[1], p[2], 1.0]);
        }
        self.finite[c]
    }

    /// The extrusion of `index` away from the light: `L.w · p − L.xyz` at w = 0 (p − L for a
    /// point light, −L for a directional one, which all vertices share).
    fn infinite(&mut self, index: u32) -> u32 {
        let l = self.light;
        let c = if l[3] == 0.0 { 0 } else { self.canonical[index as usize] as usize };
        if self.infinite[c] == u32::MAX {
            let p = self.positions[c];
            self.infinite[c] = self.out.len() as u32;
            self.out.push([l[3] * p[0] - l[0], l[3] * p[1] - l[1], l[3] * p[2] - l[2], 0.0]);
        }
        self.infinite[c]
    }
}

/// The z-fail shadow volume of a triangle mesh for a light at `light` (object space,
/// homogeneous: w = 1 a point, w = 0 a direction towards the light; a negative w is the same
/// point negated).
///
/// The volume is the light-facing triangles as the near cap, the same triangles extruded to
/// infinity (w = 0) as the far cap — omitted for a directional light, where it degenerates to a
/// point — and, for each silhouette edge, the quad from the edge to its extrusion (see the
/// module documentation for orientation). Vertices with bit-identical positions are merged, so
/// seams do not open the mesh and the volume's vertices are shared.
///
/// Errors: [`MeshError::BadIndices`] for an index list that is not triangles over `positions`;
/// [`MeshError::NonManifoldEdge`] and [`MeshError::InconsistentWinding`] from
/// [`build_adjacency`]; with [`OpenEdges::Error`], [`MeshError::NotClosed`] naming `name` for a
/// mesh with open edges. Triangles with a non-finite corner are skipped (which opens a closed
/// mesh); a non-finite or all-zero light gives an empty volume (nothing is shadowed).
pub fn shadow_volume(
    positions: &[[f32; 3]],
    indices: &[u32],
    light: [f32; 4],
    open_edges: OpenEdges,
    name: &str,
) -> Result<ShadowVolume, MeshError> {
    if !indices.len().is_multiple_of(3) {
        return Err(MeshError::BadIndices(format!("{} indices is not a multiple of 3", indices.len())));
    }
    if let Some(&i) = indices.iter().find(|&&i| i as usize >= positions.len()) {
        return Err(MeshError::BadIndices(format!("index {i} out of range for {} vertices", positions.len())));
    }
    let finite = |i: &u32| positions[*i as usize].iter().all(|c| c.is_finite());
    let indices: Vec<u32> =
        indices.chunks(3).filter(|t| t.iter().all(finite)).flat_map(|t| t.iter().copied()).collect();
    let adjacency = build_adjacency(positions, &indices)?;
    let closed = adjacency.is_closed();
    if open_edges == OpenEdges::Error {
        adjacency.require_closed(name)?;
    }
    let light = if light[3] < 0.0 { light.map(|c| -c) } else { light };
    if !light.iter().all(|c| c.is_finite()) || light == [0.0; 4] {
        return Ok(ShadowVolume::empty());
    }

    let mut first: HashMap<[u32; 3], u32> = HashMap::new();
    let canonical = positions.iter().enumerate().map(|(i, &p)| *first.entry(key3(p)).or_insert(i as u32)).collect();
    let mut vertices = Vertices {
        positions,
        light,
        canonical,
        finite: vec![u32::MAX; positions.len()],
        infinite: vec![u32::MAX; positions.len().max(1)],
        out: Vec::new(),
    };
    let point = light[3] != 0.0;
    let lit = adjacency.lit_faces(positions, &indices, light);

    // Caps: the lit triangles; for an open mesh also the unlit ones, reversed to face the light.
    let mut caps: Vec<[u32; 3]> = Vec::new();
    for (f, t) in indices.chunks(3).enumerate() {
        let degenerate = adjacency.face_edges[f][0] == u32::MAX;
        // A closed mesh is capped by its lit triangles only.
        if degenerate || (closed && !lit[f]) {
            continue;
        }
        caps.push(if lit[f] { [t[0], t[1], t[2]] } else { [t[0], t[2], t[1]] });
    }
    let mut near = Vec::with_capacity(caps.len() * 3);
    let mut far = Vec::new();
    for c in &caps {
        near.extend(c.map(|i| vertices.finite(i)));
        if point {
            far.extend([c[0], c[2], c[1]].map(|i| vertices.infinite(i)));
        }
    }

    // Sides: silhouette edges, oriented as in their light-facing (cap) triangle.
    let open: HashSet<(u32, u32)> = adjacency.open_edges().iter().map(|e| (e.v0.min(e.v1), e.v0.max(e.v1))).collect();
    let mut edges = Vec::new();
    for (a, b) in adjacency.silhouette_edges(positions, &indices, light) {
        edges.push((a, b));
        if !closed && !open.contains(&(a.min(b), a.max(b))) {
            // Both the lit triangle and the reversed unlit one run a → b.
            edges.push((a, b));
        }
    }
    let mut sides = Vec::with_capacity(edges.len() * 6);
    for &(a, b) in &edges {
        let (fa, fb) = (vertices.finite(a), vertices.finite(b));
        let (ia, ib) = (vertices.infinite(a), vertices.infinite(b));
        sides.extend([fb, fa, ia]);
        if point {
            sides.extend([fb, ia, ib]);
        }
    }

    let (near_cap, far_cap, side_count) = (near.len() / 3, far.len() / 3, sides.len() / 3);
    let mut all = near;
    all.extend(far);
    all.extend(sides);
    Ok(ShadowVolume {
        mesh: Mesh {
            attributes: VertexAttributes::from_positions(vertices.out),
            indices: Some(all),
            topology: Topology::TriangleList,
        },
        near_cap,
        far_cap,
        sides: side_count,
        silhouette_edges: edges.len(),
    })
}

/// Which fragments of a volume face change the count: those in front of the visible surface
/// (z-pass) or behind it (z-fail).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VolumeTest {
    /// Heidmann: count where the depth test passes, front faces +1, back faces −1. Wrong when
    /// the camera is inside a volume (the count then starts at the number of volumes around the
    /// eye, not 0) or the near plane cuts one.
    ZPass,
    /// Carmack's reverse (Everitt & Kilgard): count where the depth test fails, back faces +1,
    /// front faces −1. Robust with the eye inside a volume; needs closed volumes (caps) and the
    /// far cap kept: an infinite far plane or depth clamp.
    ZFail,
}

/// How the stencil counts volume crossings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StencilCounting {
    /// The lecture's single-volume algorithm: INVERT on every counted face, odd (bit 0 set)
    /// means shadow. Exact for one volume; two overlapping volumes cancel.
    Parity,
    /// INCR_WRAP / DECR_WRAP (EXT_stencil_wrap): the count modulo 2^s, independent of the
    /// order of the faces; wrong only where 2^s volumes overlap exactly.
    Wrap,
    /// INCR / DECR, saturating at 2^s − 1 and 0: wrong where a decrement reaches a pixel before
    /// the increment it cancels (one two-sided pass draws faces in mesh order), and where more
    /// than 2^s − 1 volumes overlap.
    Saturate,
}

/// One pass with two-sided stencil (EXT_stencil_two_side) or two passes with face culling.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StencilSides {
    /// Both faces in one pass, each with its own stencil operation; no culling.
    TwoSided,
    /// The volumes twice: first the faces that increment (the others culled), then the faces
    /// that decrement.
    TwoPasses,
}

/// A shadow-volume stencil algorithm, as plain data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VolumeMethod {
    /// Z-pass or z-fail.
    pub test: VolumeTest,
    /// Parity, wrapping or saturating counts.
    pub counting: StencilCounting,
    /// One two-sided pass or two culled passes.
    pub sides: StencilSides,
    /// ARB_depth_clamp in the volume passes (keeps the far cap at infinity with a finite far
    /// plane; not needed with [`infinite_perspective`]).
    pub depth_clamp: bool,
}

impl VolumeMethod {
    /// Z-fail, wrapping, two-sided, depth clamp: what [`zfail_stencil_state`] draws.
    pub const ZFAIL: VolumeMethod = VolumeMethod {
        test: VolumeTest::ZFail,
        counting: StencilCounting::Wrap,
        sides: StencilSides::TwoSided,
        depth_clamp: true,
    };
    /// Z-pass, wrapping, two-sided, depth clamp: what [`zpass_stencil_state`] draws.
    pub const ZPASS: VolumeMethod = VolumeMethod { test: VolumeTest::ZPass, ..VolumeMethod::ZFAIL };

    /// The render states of the volume passes, in order (one for [`StencilSides::TwoSided`],
    /// two for [`StencilSides::TwoPasses`]): stencil always passing, the counting operation
    /// where the depth test passes (z-pass) or fails (z-fail), depth `LESS` without writes, no
    /// colour writes.
    #[must_use]
    pub fn volume_states(&self) -> Vec<RenderState> {
        let (increment, decrement) = match self.counting {
            StencilCounting::Parity => (StencilOperation::Invert, StencilOperation::Invert),
            StencilCounting::Wrap => (StencilOperation::IncrementWrap, StencilOperation::DecrementWrap),
            StencilCounting::Saturate => (StencilOperation::IncrementClamp, StencilOperation::DecrementClamp),
        };
        let face = |op| match self.test {
            VolumeTest::ZPass => {
                StencilFaceState { compare: CompareFunction::Always, pass_op: op, ..Default::default() }
            }
            VolumeTest::ZFail => {
                StencilFaceState { compare: CompareFunction::Always, depth_fail_op: op, ..Default::default() }
            }
        };
        // Z-pass increments on front faces, z-fail on back faces.
        let (front, back) = match self.test {
            VolumeTest::ZPass => (face(increment), face(decrement)),
            VolumeTest::ZFail => (face(decrement), face(increment)),
        };
        let state = |front, back, cull| RenderState {
            cull,
            depth_clamp: self.depth_clamp,
            stencil: StencilState { enabled: true, front, back },
            depth: DepthState { test_enabled: true, compare: CompareFunction::Less, write_enabled: false },
            color_mask: ColorMask::NONE,
            ..Default::default()
        };
        match self.sides {
            StencilSides::TwoSided => vec![state(front, back, CullMode::None)],
            StencilSides::TwoPasses => {
                let keep = StencilFaceState::default();
                let (first, second) = match self.test {
                    // Increments first: front faces (back culled), then back faces.
                    VolumeTest::ZPass => (state(front, keep, CullMode::Back), state(keep, back, CullMode::Front)),
                    VolumeTest::ZFail => (state(keep, back, CullMode::Front), state(front, keep, CullMode::Back)),
                };
                vec![first, second]
            }
        }
    }

    /// The stencil test of the lit pass: stencil = 0, or bit 0 clear for parity.
    #[must_use]
    pub fn unshadowed(&self) -> StencilState {
        let read_mask = if self.counting == StencilCounting::Parity { 1 } else { !0 };
        StencilState::both(StencilFaceState {
            compare: CompareFunction::Equal,
            reference: 0,
            read_mask,
            ..Default::default()
        })
    }
}

/// The z-fail ("Carmack's reverse", Everitt & Kilgard) volume pass: two-sided stencil, always
/// passing; back faces INCR_WRAP and front faces DECR_WRAP where the depth test fails; depth test
/// `LESS` without depth writes, no colour writes, no culling, and depth clamp on so the far cap at
/// infinity is not clipped (with [`infinite_perspective`] it may be turned off). Correct with the
/// camera inside a volume. [`VolumeMethod::ZFAIL`]'s single pass.
pub fn zfail_stencil_state() -> RenderState {
    VolumeMethod::ZFAIL.volume_states()[0]
}

/// The z-pass (Heidmann) volume pass: front faces INCR_WRAP and back faces DECR_WRAP where the
/// depth test passes, otherwise as [`zfail_stencil_state`]. Wrong when the camera is inside a
/// volume (the count then starts at the number of volumes around the eye, not 0).
pub fn zpass_stencil_state() -> RenderState {
    VolumeMethod::ZPASS.volume_states()[0]
}

/// The stencil state of the lit pass: draw where the stencil is 0 (not in shadow), keep it.
pub fn unshadowed_stencil() -> StencilState {
    StencilState::both(StencilFaceState { compare: CompareFunction::Equal, reference: 0, ..Default::default() })
}

/// The state of a light's additive pass over the ambient image: depth `EQUAL` without writes
/// (the surfaces the ambient pass left), `stencil` (e.g. [`unshadowed_stencil`]), and blending
/// `ONE, ONE` so the contributions of several lights add.
pub fn lit_pass_state(stencil: StencilState) -> RenderState {
    let one =
        BlendComponent { src_factor: BlendFactor::One, dst_factor: BlendFactor::One, equation: BlendEquation::Add };
    RenderState {
        depth: DepthState { test_enabled: true, compare: CompareFunction::Equal, write_enabled: false },
        stencil,
        blend: BlendState { enabled: true, color: one, alpha: one, constant: [0.0; 4] },
        ..Default::default()
    }
}

/// A right-handed OpenGL perspective projection with the far plane at infinity (Everitt &
/// Kilgard, epsilon-free): `f = 1 / tan(fov_y / 2)`, rows `(f/aspect, 0, 0, 0)`, `(0, f, 0, 0)`,
/// `(0, 0, −1, −2·near)`, `(0, 0, −1, 0)`. Points at infinity in front of the eye get z_ndc = 1
/// exactly, which softgpu's inclusive far test keeps. Invalid arguments (non-positive `near`,
/// `aspect` or `fov_y_radians`) give a non-finite or degenerate matrix, whose triangles the
/// pipeline drops or clips; nothing panics.
pub fn infinite_perspective(fov_y_radians: f32, aspect: f32, near: f32) -> Mat4 {
    let f = 1.0 / (0.5 * fov_y_radians).tan();
    Mat4::from_cols(
        Vec4::new(f / aspect, 0.0, 0.0, 0.0),
        Vec4::new(0.0, f, 0.0, 0.0),
        Vec4::new(0.0, 0.0, -1.0, -1.0),
        Vec4::new(0.0, 0.0, -2.0 * near, 0.0),
    )
}
