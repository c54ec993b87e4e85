//! The lecture's "Shading space" slide: the same normal-mapped Blinn–Phong lighting done in eye,
//! tangent or world space, with the transforms each choice costs per frame, per vertex and per
//! fragment as data.
//!
//! Every quantity has a definition space (E in eye space, L in light or world space, normal maps in
//! tangent space, environment maps in world space); shading needs them all in one space, and the
//! choice decides which vectors move and how often:
//!
//! - **eye**: the light moves to eye space once per frame; per vertex P, N and T move to eye space
//!   (P does anyway, for clipping); the frame rows T, B, N and P are interpolated; per fragment the
//!   fetched normal moves out of tangent space (one 3×3 product). E = −P is free.
//! - **tangent** (the lecture's fast algorithm): light and eye move to object space once per
//!   frame; per vertex the unit L and H are projected onto the vertex's frame (two 3×3 products);
//!   only L and H are interpolated and renormalized; per fragment nothing moves — the normal map is
//!   already in tangent space. Interpolating tangent-space unit vectors across vertices whose frames
//!   differ (and H rather than computing it per fragment) is an approximation: this is where its
//!   image departs from the other two.
//!
//! The normalization choice ([`Normalizer`]) applies to what is interpolated: the normal moved by
//! the interpolated frame rows (eye, world), or the interpolated L and H (tangent). Vectors computed
//! afresh per fragment from P (L and E in eye and world space) are normalized exactly: their length
//! is a distance, far from the unit length a Newton–Raphson step assumes.
//! - **world**: nothing moves per frame; per vertex P, N and T move to world space; like eye space
//!   the frame rows are interpolated and the normal moves out of tangent space per fragment. The
//!   environment map is defined here, so reflective bump mapping shades in world space.
//!
//! Eye and world space differ by a rigid motion of every vector, so their images agree to f32
//! rounding; tangent space agrees within the error of interpolating its vectors.

use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3, Vec4};
use softgpu::fragment::FragmentStamp;
use softgpu::sampler::{sample, LodSource, SampleRequest};
use softgpu::vertex::{ShadedVertex, VaryingLayout, VertexAttributes, VertexProgram};
use softgpu::{FragmentOutput, FragmentProgram, SamplerState, Texture, STAMP_LANES};

use crate::bump_eye::{lane_vec, normalize_stamp_vectors, write_opaque, BumpLight};
use crate::normalize::Normalizer;
use crate::tangent_space::Frame;

/// The space bump-mapped lighting is computed in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ShadingSpace {
    /// Eye (camera) space: the light moves once per frame, the normal per fragment.
    Eye,
    /// Tangent space: L and H move per vertex, the normal map is used as stored.
    Tangent,
    /// World space: P, N, T move per vertex, the normal per fragment.
    World,
}

impl ShadingSpace {
    /// All three, in the slide's order of discussion.
    pub const ALL: [ShadingSpace; 3] = [ShadingSpace::Eye, ShadingSpace::Tangent, ShadingSpace::World];

    /// "eye", "tangent" or "world".
    pub fn name(self) -> &'static str {
        match self {
            ShadingSpace::Eye => "eye",
            ShadingSpace::Tangent => "tangent",
            ShadingSpace::World => "world",
        }
    }

    /// What this choice moves between spaces, and how often.
    pub fn costs(self) -> TransformCounts {
        use Space::*;
        let t = |vector, from, to| Transform { vector, from, to };
        // Every choice also takes P from object to clip space for rasterization; that product is
        // common to all and not listed.
        match self {
            ShadingSpace::Eye => TransformCounts {
                per_frame: vec![t("light position", World, Eye)],
                per_vertex: vec![t("P", Object, Eye), t("N", Object, Eye), t("T", Object, Eye)],
                interpolated: vec!["P", "T", "B", "N", "(s, t)"],
                varyings: EYE_WORLD_VARYINGS,
                per_fragment: vec![t("normal-map normal", Tangent, Eye)],
            },
            ShadingSpace::Tangent => TransformCounts {
                per_frame: vec![t("light position", World, Object), t("eye position", World, Object)],
                per_vertex: vec![t("L", Object, Tangent), t("H", Object, Tangent)],
                interpolated: vec!["L", "H", "(s, t)"],
                varyings: TANGENT_VARYINGS,
                per_fragment: Vec::new(),
            },
            ShadingSpace::World => TransformCounts {
                per_frame: Vec::new(),
                per_vertex: vec![t("P", Object, World), t("N", Object, World), t("T", Object, World)],
                interpolated: vec!["P", "T", "B", "N", "(s, t)"],
                varyings: EYE_WORLD_VARYINGS,
                per_fragment: vec![t("normal-map normal", Tangent, World)],
            },
        }
    }
}

/// A coordinate space a vector is defined in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Space {
    /// The mesh's own coordinates.
    Object,
    /// The scene's coordinates (lights, environment maps).
    World,
    /// The camera's coordinates (E = −P).
    Eye,
    /// The surface's (T, B, N) frame (normal maps).
    Tangent,
}

/// One vector moved from one space to another (a 3×3 or 4×4 matrix–vector product, or three dot
/// products with a frame).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Transform {
    /// What is moved.
    pub vector: &'static str,
    /// From.
    pub from: Space,
    /// To.
    pub to: Space,
}

/// The transforms a shading space costs (besides P to clip space, which every choice does).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TransformCounts {
    /// Once per frame (per object).
    pub per_frame: Vec<Transform>,
    /// At every vertex.
    pub per_vertex: Vec<Transform>,
    /// The vectors interpolated from the vertices to the fragments.
    pub interpolated: Vec<&'static str>,
    /// The varying floats those take.
    pub varyings: usize,
    /// At every fragment.
    pub per_fragment: Vec<Transform>,
}

/// Varyings of the eye- and world-space programs: (s, t), P, T, B, N.
pub const EYE_WORLD_VARYINGS: usize = 14;
/// Varyings of the tangent-space programs: (s, t), L, H.
pub const TANGENT_VARYINGS: usize = 8;

/// Where the light and the viewer are, in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpaceLight {
    /// The light: w = 0 a direction toward an infinite light, w = 1 a position.
    pub light: Vec4,
    /// The viewer's position (a local viewer).
    pub eye: Vec3,
    /// Colours and exponent; its `light` and `local_viewer` fields are not used.
    pub material: BumpLight,
}

/// The vertex and fragment programs lighting one object in `space`.
#[derive(Clone, Debug)]
pub struct ShadingSpacePrograms {
    /// The vertex stage.
    pub vertex: SpaceVertex,
    /// The fragment stage.
    pub fragment: SpaceFragment,
}

/// What a [`SpaceFragment`] needs besides its vertex stage's varyings.
#[derive(Clone, Debug)]
pub struct NormalMapInput {
    /// The tangent-space normal map (RGB = 0.5·n + 0.5).
    pub normal_map: Arc<Texture>,
    /// How it is sampled.
    pub sampler: SamplerState,
    /// How interpolated vectors are renormalized.
    pub normalize: Normalizer,
}

/// Moves the light (homogeneous) and the eye point by `m`.
fn moved(m: Mat4, light: &SpaceLight) -> (Vec4, Vec3) {
    (m * light.light, m.transform_point3(light.eye))
}

impl ShadingSpacePrograms {
    /// The programs for an object at `world_from_object`, seen through `eye_from_world` and
    /// `clip_from_eye`, with (s, t) in texture-coordinate set `texcoord_set` and the tangent
    /// `[x, y, z, w]` in set `tangent_set`. The per-frame transforms of [`ShadingSpace::costs`]
    /// happen here.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        space: ShadingSpace,
        world_from_object: Mat4,
        eye_from_world: Mat4,
        clip_from_eye: Mat4,
        light: &SpaceLight,
        input: NormalMapInput,
        texcoord_set: usize,
        tangent_set: usize,
    ) -> Self {
        let (to_space, (light_in_space, eye_in_space)) = match space {
            ShadingSpace::Eye => {
                let (l, _) = moved(eye_from_world, light);
                (eye_from_world * world_from_object, (l, Vec3::ZERO))
            }
            ShadingSpace::Tangent => (Mat4::IDENTITY, moved(world_from_object.inverse(), light)),
            ShadingSpace::World => (world_from_object, (light.light, light.eye)),
        };
        let vertex = SpaceVertex {
            space,
            space_from_object: to_space,
            clip_from_object: clip_from_eye * eye_from_world * world_from_object,
            light: light_in_space,
            eye: eye_in_space,
            texcoord_set,
            tangent_set,
        };
        let fragment =
            SpaceFragment { space, input, light: light_in_space, eye: eye_in_space, material: light.material };
        ShadingSpacePrograms { vertex, fragment }
    }
}

/// The vector from `p` toward the light (homogeneous: a direction when w = 0).
fn to_light(light: Vec4, p: Vec3) -> Vec3 {
    if light.w == 0.0 {
        light.truncate()
    } else {
        light.truncate() / light.w - p
    }
}

/// The vertex stage: for eye and world space P, T, B = w·(N × T) and N moved by
/// `space_from_object` (normals by its inverse transpose); for tangent space the object-space unit
/// L and H = (L + E)/|L + E| projected onto the vertex's frame. (s, t) first in every case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpaceVertex {
    /// The space lit in.
    pub space: ShadingSpace,
    /// Object to the shading space (identity for tangent space, which starts in object space).
    pub space_from_object: Mat4,
    /// Object to clip space.
    pub clip_from_object: Mat4,
    /// The light in the shading space (object space for tangent space).
    pub light: Vec4,
    /// The eye point in the shading space (object space for tangent space).
    pub eye: Vec3,
    /// Texture-coordinate set of (s, t).
    pub texcoord_set: usize,
    /// Texture-coordinate set of the tangent `[x, y, z, w]`.
    pub tangent_set: usize,
}

impl VertexProgram for SpaceVertex {
    fn layout(&self) -> VaryingLayout {
        let count = match self.space {
            ShadingSpace::Tangent => TANGENT_VARYINGS,
            _ => EYE_WORLD_VARYINGS,
        };
        VaryingLayout { count, color_components: 0, back_colors: None, clip_distances: 0 }
    }

    fn shade(&self, attributes: &VertexAttributes, index: usize, out: &mut ShadedVertex) {
        let position = Vec4::from(attributes.positions[index]);
        out.clip = (self.clip_from_object * position).to_array();
        let st = attributes.texcoords.get(self.texcoord_set).map_or([0.0; 4], |a| a.get(index));
        out.varyings[..2].copy_from_slice(&st[..2]);
        let tangent = attributes.texcoords.get(self.tangent_set).map_or([1.0, 0.0, 0.0, 1.0], |a| a.get(index));
        let m = Mat3::from_mat4(self.space_from_object);
        let p = self.space_from_object * position;
        let p = if p.w != 0.0 { p.truncate() / p.w } else { p.truncate() };
        let n = m.inverse().transpose() * Vec3::from(attributes.normals.get(index));
        let t = m * Vec3::new(tangent[0], tangent[1], tangent[2]);
        let frame = Frame::from_tangent(n, [t.x, t.y, t.z, tangent[3]]).unwrap_or(Frame {
            t: Vec3::X,
            b: Vec3::Y,
            n: n.try_normalize().unwrap_or(Vec3::Z),
        });
        match self.space {
            ShadingSpace::Tangent => {
                let l = to_light(self.light, p).normalize_or_zero();
                let h = (l + (self.eye - p).normalize_or_zero()).normalize_or_zero();
                out.varyings[2..5].copy_from_slice(&frame.to_tangent(l).to_array());
                out.varyings[5..8].copy_from_slice(&frame.to_tangent(h).to_array());
            }
            ShadingSpace::Eye | ShadingSpace::World => {
                for (k, v) in [p, frame.t, frame.b, frame.n].iter().enumerate() {
                    out.varyings[2 + 3 * k..5 + 3 * k].copy_from_slice(&v.to_array());
                }
            }
        }
    }
}

/// The fragment stage: the normal fetched from the map (2c − 1, renormalized). Eye and world
/// space: moved out of tangent space by the interpolated frame rows and renormalized by the input's
/// normalizer; L and E from P, normalized exactly, H = (L + E)/|L + E|. Tangent space: the
/// interpolated L and H renormalized by the normalizer. Then [`BumpLight::shade`].
#[derive(Clone, Debug)]
pub struct SpaceFragment {
    /// The space lit in.
    pub space: ShadingSpace,
    /// Normal map and normalization.
    pub input: NormalMapInput,
    /// The light in the shading space (unused for tangent space: L is interpolated).
    pub light: Vec4,
    /// The eye point in the shading space (unused for tangent space).
    pub eye: Vec3,
    /// Colours and exponent.
    pub material: BumpLight,
}

impl FragmentProgram for SpaceFragment {
    fn varyings_read(&self) -> usize {
        match self.space {
            ShadingSpace::Tangent => TANGENT_VARYINGS,
            _ => EYE_WORLD_VARYINGS,
        }
    }

    fn shade(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        let v = stamp.varyings;
        let coords = [v[0], v[1], [0.0; STAMP_LANES]];
        let request =
            SampleRequest { coords: &coords, lanes: stamp.coverage, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
        let mut fetches = 0;
        let texel = sample(&self.input.normal_map, &self.input.sampler, &request, &mut fetches);
        let mut n = [Vec3::ZERO; STAMP_LANES];
        let mut l = [Vec3::ZERO; STAMP_LANES];
        let mut h = [Vec3::ZERO; STAMP_LANES];
        for i in 0..STAMP_LANES {
            let mapped = Vec3::new(2.0 * texel[0][i] - 1.0, 2.0 * texel[1][i] - 1.0, 2.0 * texel[2][i] - 1.0)
                .normalize_or_zero();
            match self.space {
                ShadingSpace::Tangent => {
                    n[i] = mapped;
                    l[i] = lane_vec(v, 2, i);
                    h[i] = lane_vec(v, 5, i);
                }
                ShadingSpace::Eye | ShadingSpace::World => {
                    let p = lane_vec(v, 2, i);
                    let (t, b, normal) = (lane_vec(v, 5, i), lane_vec(v, 8, i), lane_vec(v, 11, i));
                    n[i] = t * mapped.x + b * mapped.y + normal * mapped.z;
                    l[i] = to_light(self.light, p).normalize_or_zero();
                    h[i] = (l[i] + (self.eye - p).normalize_or_zero()).normalize_or_zero();
                }
            }
        }
        let normalize = &self.input.normalize;
        if self.space == ShadingSpace::Tangent {
            fetches += normalize_stamp_vectors(normalize, &mut l, stamp.coverage);
            fetches += normalize_stamp_vectors(normalize, &mut h, stamp.coverage);
        } else {
            fetches += normalize_stamp_vectors(normalize, &mut n, stamp.coverage);
        }
        for i in 0..STAMP_LANES {
            let c = self.material.shade(n[i], l[i], h[i]);
            write_opaque(out, i, c);
        }
        out.texel_fetches += fetches;
    }
}
