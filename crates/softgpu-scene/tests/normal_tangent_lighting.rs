//! NormalTangentTest / NormalTangentMirrorTest: normal-mapped cells light like the real-geometry cells beside them.

mod common;

// Both Khronos sample models are one primitive holding a grid of test cells in pairs: a cell of real
// geometry (a modelled bump, z up to 0.08) and flat quads (z = 0) that carry the same bump only in
// their normal map, each with its texture coordinates rotated or mirrored differently. Cells are
// found from the geometry alone: connected components of the triangle list, square in x/y, with a
// depth extent (geometric) or none (normal-mapped); each flat cell is paired with the nearest
// geometric cell to its left in the same row.
//
// Every cell is drawn with a per-fragment tangent-space normal-mapping program (N' = T·n.x + B·n.y
// + N·n.z, B = w·(N × T)) under two light rigs: three coloured directional lights (one per colour
// channel, so the colour encodes the normal), and a world-space reflection into an analytic
// horizon (bright sky above, dark ground below, tinted along x), seen from the front with an
// orthographic camera. The mean colour of 4×4 sub-blocks of a flat cell must agree with the same
// sub-blocks of its geometric partner. The broken pipelines (normal-map green flipped, a constant
// tangent instead of the generated/supplied one, the Mirror test's supplied w sign ignored) must
// fail the same check.

use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3, Vec4};
use softgpu::sampler::{sample, LodSource, SampleRequest};
use softgpu::vertex::{Attribute, ShadedVertex, VaryingLayout, VertexAttributes, VertexProgram};
use softgpu::{
    ClearCommand, Command, CompareFunction, DepthState, Draw, FragmentOutput, FragmentProgram, FragmentStage,
    FragmentStamp, Framebuffer, FramebufferDescriptor, RenderState, Renderer, SamplerState, Texture, Topology,
    STAMP_LANES,
};
use softgpu_scene::gltf_import::{self, ImportedScene};

const SIZE: u32 = 320;
/// Sub-blocks per cell side.
const BLOCKS: usize = 4;
/// Probe points per block side.
const SAMPLES: usize = 8;
/// Fraction of the cell side probed (the centre; the rim is left out so that edge pixels and the
/// bevel of the real-geometry tiles do not count).
const PROBED: f32 = 0.8;

fn assets() -> PathBuf {
    common::assets_with("NormalTangentTest")
}

fn load(name: &str) -> ImportedScene {
    let path = assets().join(name).join("glTF-Binary").join(format!("{name}.glb"));
    assert!(path.is_file(), "{} is missing", path.display());
    gltf_import::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn out_dir() -> PathBuf {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../target/normal-tangent"));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// How the tangent frame / normal map is (mis)handled.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Variant {
    /// glTF's convention: the primitive's tangents (supplied, or MikkTSpace) with their w sign.
    Correct,
    /// The normal map's green channel inverted (a left-handed, DirectX-style reading).
    FlippedGreen,
    /// The tangents ignored: T = world +x (orthogonalized against N), w = +1.
    ConstantTangent,
    /// The tangents' xyz kept but their w sign dropped (w = +1), as a generator that ignores
    /// mirrored texture coordinates would give.
    UnsignedBitangent,
}

/// The light rig.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Rig {
    /// Red, green and blue directional lights from three directions, diffuse only.
    Directional,
    /// Mirror reflection (view along −z) into an analytic horizon environment.
    Horizon,
}

/// World-space positions in, (s, t), N, T.xyz, T.w out.
struct WorldVertex {
    clip_from_world: Mat4,
}

const VARYINGS: usize = 9;

impl VertexProgram for WorldVertex {
    fn layout(&self) -> VaryingLayout {
        VaryingLayout { count: VARYINGS, color_components: 0, back_colors: None, clip_distances: 0 }
    }

    fn shade(&self, attributes: &VertexAttributes, index: usize, out: &mut ShadedVertex) {
        let p = attributes.positions[index];
        out.clip = (self.clip_from_world * Vec4::from(p)).to_array();
        let st = attributes.texcoords[0].get(index);
        let n = attributes.normals.get(index);
        let t = attributes.texcoords[1].get(index);
        out.varyings[..2].copy_from_slice(&st[..2]);
        out.varyings[2..5].copy_from_slice(&n);
        out.varyings[5..9].copy_from_slice(&t);
    }
}

const RIG_LIGHTS: [[f32; 3]; 3] = [[-0.6, 0.5, 0.62], [0.75, 0.15, 0.65], [0.1, -0.75, 0.65]];

fn horizon(r: Vec3) -> Vec3 {
    let x = r.x.clamp(-1.0, 1.0);
    let sky = Vec3::new(0.5 + 0.3 * x, 0.65 + 0.25 * r.y.max(0.0), 0.95);
    let ground = Vec3::new(0.3 + 0.15 * x, 0.2, 0.08);
    // A soft horizon: the flat parts of the cells reflect the horizon itself (R = +z), so a hard
    // line would turn the 8-bit quantization of the map into visible noise.
    let k = ((r.y + 0.25) / 0.5).clamp(0.0, 1.0);
    let k = k * k * (3.0 - 2.0 * k);
    ground.lerp(sky, k)
}

struct NormalMapped<'a> {
    normal_map: &'a Texture,
    sampler: SamplerState,
    variant: Variant,
    rig: Rig,
}

impl FragmentProgram for NormalMapped<'_> {
    fn varyings_read(&self) -> usize {
        VARYINGS
    }

    fn shade(&self, stamp: &FragmentStamp<'_>, out: &mut FragmentOutput) {
        let v = stamp.varyings;
        let coords = [v[0], v[1], [0.0; STAMP_LANES]];
        let request =
            SampleRequest { coords: &coords, lanes: stamp.coverage, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
        let mut fetches = 0;
        let texel = sample(self.normal_map, &self.sampler, &request, &mut fetches);
        for i in 0..STAMP_LANES {
            let mut n = Vec3::new(v[2][i], v[3][i], v[4][i]).normalize_or_zero();
            if !stamp.front_facing {
                n = -n;
            }
            let (mut t, mut w) = (Vec3::new(v[5][i], v[6][i], v[7][i]), if v[8][i] < 0.0 { -1.0 } else { 1.0 });
            match self.variant {
                Variant::ConstantTangent => (t, w) = (Vec3::X, 1.0),
                Variant::UnsignedBitangent => w = 1.0,
                Variant::Correct | Variant::FlippedGreen => {}
            }
            let t = (t - n * n.dot(t)).normalize_or_zero();
            let b = w * n.cross(t);
            let mut m = Vec3::new(2.0 * texel[0][i] - 1.0, 2.0 * texel[1][i] - 1.0, 2.0 * texel[2][i] - 1.0);
            if self.variant == Variant::FlippedGreen {
                m.y = -m.y;
            }
            let nm = (t * m.x + b * m.y + n * m.z).normalize_or_zero();
            let c = match self.rig {
                Rig::Directional => {
                    let d = |l: [f32; 3]| 0.05 + 0.9 * nm.dot(Vec3::from(l).normalize()).max(0.0);
                    Vec3::new(d(RIG_LIGHTS[0]), d(RIG_LIGHTS[1]), d(RIG_LIGHTS[2]))
                }
                Rig::Horizon => {
                    let view = Vec3::NEG_Z;
                    horizon(view - 2.0 * view.dot(nm) * nm)
                }
            };
            out.color[0][i] = c.x;
            out.color[1][i] = c.y;
            out.color[2][i] = c.z;
            out.color[3][i] = 1.0;
        }
        out.texel_fetches += fetches;
    }
}

/// An axis-aligned test cell in world x/y.
#[derive(Clone, Copy, Debug)]
struct Cell {
    lo: Vec3,
    hi: Vec3,
}

impl Cell {
    fn center(&self) -> Vec3 {
        (self.lo + self.hi) * 0.5
    }
    fn side(&self) -> f32 {
        (self.hi.x - self.lo.x).max(self.hi.y - self.lo.y)
    }
}

/// Connected components of the triangle list (vertices joined by index and by equal position),
/// merged while their x/y bounds overlap; returns their bounds.
fn components(positions: &[[f32; 3]], indices: &[u32]) -> Vec<Cell> {
    let mut parent: Vec<usize> = (0..positions.len()).collect();
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    let union = |parent: &mut Vec<usize>, a: usize, b: usize| {
        let (ra, rb) = (find(parent, a), find(parent, b));
        parent[ra] = rb;
    };
    let mut by_position = std::collections::HashMap::new();
    for (i, p) in positions.iter().enumerate() {
        if let Some(&j) = by_position.get(&p.map(f32::to_bits)) {
            union(&mut parent, i, j);
        } else {
            by_position.insert(p.map(f32::to_bits), i);
        }
    }
    for t in indices.chunks_exact(3) {
        union(&mut parent, t[0] as usize, t[1] as usize);
        union(&mut parent, t[0] as usize, t[2] as usize);
    }
    let mut bounds = std::collections::BTreeMap::<usize, Cell>::new();
    for &i in indices {
        let p = Vec3::from(positions[i as usize]);
        let root = find(&mut parent, i as usize);
        let c = bounds.entry(root).or_insert(Cell { lo: p, hi: p });
        c.lo = c.lo.min(p);
        c.hi = c.hi.max(p);
    }
    let mut cells: Vec<Cell> = bounds.into_values().collect();
    let overlaps = |a: &Cell, b: &Cell| {
        let e = 1e-4;
        a.lo.x < b.hi.x - e && b.lo.x < a.hi.x - e && a.lo.y < b.hi.y - e && b.lo.y < a.hi.y - e
    };
    'merge: loop {
        for i in 0..cells.len() {
            for j in i + 1..cells.len() {
                if overlaps(&cells[i], &cells[j]) {
                    let b = cells.swap_remove(j);
                    cells[i].lo = cells[i].lo.min(b.lo);
                    cells[i].hi = cells[i].hi.max(b.hi);
                    continue 'merge;
                }
            }
        }
        break cells;
    }
}

/// (geometric, normal-mapped) cell pairs of a scene.
fn cell_pairs(scene: &ImportedScene) -> Vec<(Cell, Cell)> {
    let mut geometric = Vec::new();
    let mut flat = Vec::new();
    for prim in &scene.meshes {
        let wt = prim.to_world_triangles();
        for c in components(&wt.positions, &wt.indices) {
            let (w, h, d) = (c.hi.x - c.lo.x, c.hi.y - c.lo.y, c.hi.z - c.lo.z);
            if (w - h).abs() > 0.1 * w.max(h) {
                continue; // labels
            }
            if d > 0.2 * w {
                geometric.push(c);
            } else if d < 0.01 * w {
                flat.push(c);
            }
        }
    }
    flat.iter()
        .map(|f| {
            let fc = f.center();
            let partner = geometric
                .iter()
                .filter(|g| (g.center().y - fc.y).abs() < 0.25 * g.side() && g.center().x < fc.x)
                .min_by(|a, b| (fc.x - a.center().x).total_cmp(&(fc.x - b.center().x)))
                .unwrap_or_else(|| panic!("normal-mapped cell at {fc} has no geometric cell to its left"));
            (*partner, *f)
        })
        .collect()
}

/// The orthographic front view: world x/y of the image's centre and half its extent.
struct View {
    center: Vec3,
    half: f32,
    depth: f32,
}

impl View {
    fn front(scene: &ImportedScene) -> View {
        let (lo, hi) = scene.world_bounds().expect("the model has geometry");
        let center = (lo + hi) * 0.5;
        let half = 0.5 * (hi.x - lo.x).max(hi.y - lo.y) * 1.05;
        View { center, half, depth: (hi.z - lo.z) + 2.0 }
    }
    fn clip_from_world(&self) -> Mat4 {
        let eye = self.center + Vec3::Z * self.depth;
        let view = Mat4::look_at_rh(eye, self.center, Vec3::Y);
        let proj = Mat4::orthographic_rh_gl(-self.half, self.half, -self.half, self.half, 0.5, 2.0 * self.depth);
        proj * view
    }
    /// The image (bottom-up) at world x/y, bilinear between pixel centres.
    fn bilinear(&self, image: &[[f32; 4]], wx: f32, wy: f32) -> [f32; 3] {
        let f = |w: f32, c: f32| ((w - c) / self.half + 1.0) * 0.5 * SIZE as f32 - 0.5;
        let (px, py) = (f(wx, self.center.x), f(wy, self.center.y));
        let (x0, y0) = (px.floor(), py.floor());
        let (fx, fy) = (px - x0, py - y0);
        let at = |x: f32, y: f32| {
            let (x, y) = ((x as i64).clamp(0, SIZE as i64 - 1), (y as i64).clamp(0, SIZE as i64 - 1));
            image[(y as u32 * SIZE + x as u32) as usize]
        };
        let mut out = [0.0; 3];
        for (k, o) in out.iter_mut().enumerate() {
            let bottom = at(x0, y0)[k] * (1.0 - fx) + at(x0 + 1.0, y0)[k] * fx;
            let top = at(x0, y0 + 1.0)[k] * (1.0 - fx) + at(x0 + 1.0, y0 + 1.0)[k] * fx;
            *o = bottom * (1.0 - fy) + top * fy;
        }
        out
    }
}

/// Renders the scene with the variant and rig; pixels bottom-up.
fn render(scene: &ImportedScene, view: &View, variant: Variant, rig: Rig) -> Vec<[f32; 4]> {
    let program = WorldVertex { clip_from_world: view.clip_from_world() };
    let mut draws = Vec::new();
    for prim in &scene.meshes {
        let material = &scene.materials[prim.material.expect("the models have a material")];
        let normal = material.normal.as_ref().expect("the models have a normal map");
        let texture = scene.texture(normal).expect("the normal map is decoded");
        let wt = prim.to_world_triangles();
        let tangents = wt.tangents.clone().expect("tangents (supplied or generated)");
        let uv = prim.texcoords0.as_ref().expect("TEXCOORD_0");
        let mut attributes =
            VertexAttributes::from_positions(wt.positions.iter().map(|p| [p[0], p[1], p[2], 1.0]).collect());
        attributes.normals = Attribute::PerVertex(wt.normals.clone());
        attributes.texcoords = vec![
            Attribute::PerVertex(
                uv.iter()
                    .map(|&c| {
                        let st = gltf_import::gl_texcoord(c);
                        [st[0], st[1], 0.0, 1.0]
                    })
                    .collect(),
            ),
            Attribute::PerVertex(tangents),
        ];
        let fragment = NormalMapped { normal_map: texture, sampler: normal.sampler, variant, rig };
        draws.push((attributes, wt.indices, fragment));
    }
    let state = RenderState {
        depth: DepthState { test_enabled: true, compare: CompareFunction::Less, write_enabled: true },
        ..Default::default()
    };
    let mut commands = vec![Command::Clear(ClearCommand::all([0.15, 0.15, 0.25, 1.0], 1.0, 0))];
    for (attributes, indices, fragment) in &draws {
        commands.push(Command::Draw(Draw {
            state,
            vertex_program: &program,
            fragment: FragmentStage::Program(fragment),
            attributes,
            topology: Topology::TriangleList,
            indices: Some(indices),
        }));
    }
    let mut target = Framebuffer::new(FramebufferDescriptor::rgba8_d24_s8(SIZE, SIZE)).unwrap();
    Renderer::new(2).unwrap().render(&mut target, &commands).unwrap();
    target.read_rgba_f32_bottom_up().unwrap()
}

fn save(path: &Path, bottom_up: &[[f32; 4]]) {
    let mut bytes = Vec::with_capacity(bottom_up.len() * 4);
    for row in bottom_up.chunks_exact(SIZE as usize).rev() {
        bytes.extend(row.iter().flat_map(|p| p.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8)));
    }
    softgpu_scene::image::write_png_rgba8(path, SIZE, SIZE, &bytes).unwrap();
}

/// Mean RGB of the BLOCKS×BLOCKS sub-blocks of the probed centre of `cell`: each block the mean
/// of SAMPLES×SAMPLES points at the same cell-local positions in every cell, read bilinearly from
/// the image, so that cells at different sub-pixel offsets are probed at the same places.
fn block_means(image: &[[f32; 4]], view: &View, cell: &Cell) -> Vec<[f32; 3]> {
    let c = cell.center();
    let half = 0.5 * PROBED * cell.side();
    let n = BLOCKS * SAMPLES;
    let mut means = vec![[0.0f32; 3]; BLOCKS * BLOCKS];
    for j in 0..n {
        for i in 0..n {
            let wx = c.x - half + 2.0 * half * (i as f32 + 0.5) / n as f32;
            let wy = c.y - half + 2.0 * half * (j as f32 + 0.5) / n as f32;
            let p = view.bilinear(image, wx, wy);
            let b = (j / SAMPLES) * BLOCKS + i / SAMPLES;
            for k in 0..3 {
                means[b][k] += p[k] / (SAMPLES * SAMPLES) as f32;
            }
        }
    }
    means
}

/// Per pair: the largest difference of a block-mean channel between the geometric and the
/// normal-mapped cell.
fn pair_errors(image: &[[f32; 4]], view: &View, pairs: &[(Cell, Cell)]) -> Vec<f32> {
    pairs
        .iter()
        .map(|(g, f)| {
            let (a, b) = (block_means(image, view, g), block_means(image, view, f));
            a.iter().zip(&b).flat_map(|(p, q)| (0..3).map(move |k| (p[k] - q[k]).abs())).fold(0.0, f32::max)
        })
        .collect()
}

/// The bump must be visible at all: the geometric cell's blocks must differ among themselves by
/// much more than the tolerance (otherwise agreement would prove nothing).
fn contrast(image: &[[f32; 4]], view: &View, cell: &Cell) -> f32 {
    let m = block_means(image, view, cell);
    (0..3)
        .map(|k| {
            let (lo, hi) = m.iter().fold((f32::MAX, f32::MIN), |(lo, hi), p| (lo.min(p[k]), hi.max(p[k])));
            hi - lo
        })
        .fold(0.0, f32::max)
}

impl Rig {
    /// Agreement of a normal-mapped cell with its geometric partner: every sub-block mean within
    /// this of the partner's, per channel (0–1). The normal map is an 8-bit, filtered bake of the
    /// faceted bump, so the two never match exactly: at 320 px the correct pipeline's worst pair
    /// is 0.019 (NormalTangentTest) / 0.027 (Mirror, smaller cells) with the directional rig, and
    /// 0.052 / 0.084 with the horizon, whose colour changes by 0.6 over ΔR.y = 0.5 (a gain about
    /// 2.5 times the diffuse rig's 0.9 per unit of normal tilt), so the same normal discrepancy
    /// costs 2.5 times more colour there. The tolerances leave about 1.5 times the worst case.
    fn tolerance(self) -> f32 {
        match self {
            Rig::Directional => 0.05,
            Rig::Horizon => 0.12,
        }
    }

    /// A broken variant's cell counts as broken when it misses by more than this; the bump's own
    /// contrast (≥ 0.57 within a geometric cell) must exceed it too.
    fn broken(self) -> f32 {
        2.0 * self.tolerance()
    }
}

fn check(model: &str, cells: (usize, usize), variants: &[(Variant, usize)]) {
    let scene = load(model);
    let view = View::front(&scene);
    let pairs = cell_pairs(&scene);
    let geometric = {
        let mut c: Vec<[i32; 2]> =
            pairs.iter().map(|(g, _)| [(g.center().x * 100.0) as i32, (g.center().y * 100.0) as i32]).collect();
        c.sort();
        c.dedup();
        c.len()
    };
    println!("{model}: {} normal-mapped cells paired with {geometric} geometric cells", pairs.len());
    assert_eq!((pairs.len(), geometric), cells, "{model}: (normal-mapped, geometric) cells found");
    let mut failures = Vec::new();
    for rig in [Rig::Directional, Rig::Horizon] {
        for &(variant, min_failing) in variants {
            let image = render(&scene, &view, variant, rig);
            save(&out_dir().join(format!("{model}-{rig:?}-{variant:?}.png").to_lowercase()), &image);
            let errors = pair_errors(&image, &view, &pairs);
            let worst = errors.iter().copied().fold(0.0, f32::max);
            let mean = errors.iter().sum::<f32>() / errors.len() as f32;
            let failing = errors.iter().filter(|&&e| e > rig.tolerance()).count();
            println!(
                "  {rig:?} {variant:?}: max {worst:.3} mean {mean:.3}, {failing}/{} pairs over {}; per pair {:?}",
                errors.len(),
                rig.tolerance(),
                errors.iter().map(|e| (e * 1000.0).round() / 1000.0).collect::<Vec<_>>()
            );
            if variant == Variant::Correct {
                let c = pairs.iter().map(|(g, _)| contrast(&image, &view, g)).fold(f32::MAX, f32::min);
                println!("  {rig:?}: least contrast within a geometric cell {c:.3}");
                if c < rig.broken() {
                    failures.push(format!("{model} {rig:?}: the bump is barely visible ({c:.3})"));
                }
                if failing > 0 {
                    failures.push(format!("{model} {rig:?}: {failing} normal-mapped cells disagree (max {worst:.3})"));
                }
            } else {
                let broken = errors.iter().filter(|&&e| e > rig.broken()).count();
                if broken < min_failing {
                    failures.push(format!(
                        "{model} {rig:?} {variant:?}: only {broken} cells miss by more than {} (want {min_failing})",
                        rig.broken()
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn normal_tangent_test_generated_tangents() {
    let scene = load("NormalTangentTest");
    assert!(scene.meshes.iter().all(|m| m.tangents_generated), "the file has no TANGENT: MikkTSpace must supply them");
    check(
        "NormalTangentTest",
        (15, 15),
        &[(Variant::Correct, 0), (Variant::FlippedGreen, 15), (Variant::ConstantTangent, 8)],
    );
}

#[test]
fn normal_tangent_mirror_test_supplied_tangents() {
    let scene = load("NormalTangentMirrorTest");
    assert!(scene.meshes.iter().all(|m| !m.tangents_generated && m.tangents.is_some()), "the file supplies TANGENT");
    check(
        "NormalTangentMirrorTest",
        (30, 10),
        &[
            (Variant::Correct, 0),
            (Variant::FlippedGreen, 30),
            (Variant::ConstantTangent, 28),
            (Variant::UnsignedBitangent, 20),
        ],
    );
}
