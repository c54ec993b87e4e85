//! Tests of the mesh tools: procedural meshes, welding, tangents, adjacency and silhouettes.

use glam::Vec3;
use softgpu::Attribute;
use softgpu_scene::mesh_tools::*;

fn v(p: [f32; 3]) -> Vec3 {
    Vec3::from(p)
}

/// Every triangle of a convex (star-shaped about `centre`) mesh faces away from `centre`.
fn assert_convex_outward(name: &str, mesh: &TriangleMesh, centre: Vec3) {
    for t in mesh.indices.chunks(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| v(mesh.positions[i as usize]));
        let n = (b - a).cross(c - a);
        assert!(n.length() > 0.0, "{name}: degenerate triangle {t:?}");
        assert!(n.dot((a + b + c) / 3.0 - centre) > 0.0, "{name}: triangle {t:?} faces inward");
    }
}

/// The triangles' normals agree with the vertex normals (all > 0 dot) and the signed volume is positive.
fn assert_outward(name: &str, mesh: &TriangleMesh) {
    let mut volume = 0.0f32;
    for t in mesh.indices.chunks(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| v(mesh.positions[i as usize]));
        let n = (b - a).cross(c - a);
        volume += a.dot(b.cross(c));
        let vn = t.iter().map(|&i| v(mesh.normals[i as usize])).sum::<Vec3>();
        assert!(n.dot(vn) > 0.0, "{name}: triangle {t:?} disagrees with its vertex normals");
    }
    assert!(volume > 0.0, "{name}: signed volume {volume} is not positive");
}

fn assert_unit_normals(name: &str, mesh: &TriangleMesh) {
    assert_eq!(mesh.normals.len(), mesh.positions.len(), "{name}: normal count");
    assert_eq!(mesh.texcoords.len(), mesh.positions.len(), "{name}: texcoord count");
    for n in &mesh.normals {
        assert!((v(*n).length() - 1.0).abs() < 1e-5, "{name}: normal {n:?} not unit");
    }
}

fn closed_meshes() -> Vec<(&'static str, TriangleMesh, i64)> {
    vec![
        ("cube", cube(2.0), 2),
        ("uv_sphere", uv_sphere(1.0, 32, 16), 2),
        ("uv_sphere_welded", uv_sphere_welded(0.8, 32, 16), 2),
        ("torus_welded", torus_welded(1.0, 0.35, 48, 24), 0),
        ("torus_seamed", torus_seamed(1.0, 0.35, 48, 24, 8.0, 2.0), 0),
        ("cylinder", cylinder(0.5, 2.0, 20), 2),
    ]
}

#[test]
fn procedural_meshes_face_outward_with_unit_normals() {
    for (name, mesh, _) in closed_meshes() {
        assert_unit_normals(name, &mesh);
        assert_outward(name, &mesh);
    }
    for (name, mesh) in [("cube", cube(1.0)), ("uv_sphere", uv_sphere(2.0, 12, 7)), ("cylinder", cylinder(1.0, 3.0, 9))]
    {
        assert_convex_outward(name, &mesh, Vec3::ZERO);
    }
    assert_convex_outward("uv_sphere_welded", &uv_sphere_welded(1.0, 32, 16), Vec3::ZERO);
    let p = plane(4.0, 2.0, 5);
    assert_unit_normals("plane", &p);
    for t in p.indices.chunks(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| v(p.positions[i as usize]));
        assert!((b - a).cross(c - a).y > 0.0, "plane triangle {t:?} not CCW from +y");
    }
}

#[test]
fn torus_outward_per_triangle_about_its_tube() {
    // Each torus triangle faces away from the nearest point of the tube's core circle.
    for mesh in [torus_welded(1.0, 0.35, 48, 24), torus_seamed(1.0, 0.35, 16, 8, 1.0, 1.0)] {
        for t in mesh.indices.chunks(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| v(mesh.positions[i as usize]));
            let m = (a + b + c) / 3.0;
            let core = Vec3::new(m.x, m.y, 0.0).normalize();
            assert!((b - a).cross(c - a).dot(m - core) > 0.0, "torus triangle {t:?} faces inward");
        }
    }
}

#[test]
fn spec_sizes() {
    let s = uv_sphere_welded(0.8, 32, 16);
    assert_eq!((s.positions.len(), s.triangle_count()), (482, 960));
    assert_eq!(s.positions[0], [0.0, 0.8, 0.0]);
    assert_eq!(s.positions[481], [0.0, -0.8, 0.0]);
    // Ring k, slice s at 1 + (k−1)·32 + s: p = r·(sin φ cos θ, cos φ, sin φ sin θ).
    let (phi, theta) = (std::f32::consts::PI * 5.0 / 16.0, 2.0 * std::f32::consts::PI * 7.0 / 32.0);
    let expected = 0.8 * Vec3::new(phi.sin() * theta.cos(), phi.cos(), phi.sin() * theta.sin());
    assert!((v(s.positions[1 + 4 * 32 + 7]) - expected).length() < 1e-6);
    let t = torus_welded(1.0, 0.35, 48, 24);
    assert_eq!((t.positions.len(), t.triangle_count()), (1152, 2304));
    let t = torus_seamed(1.0, 0.35, 48, 24, 4.0, 1.0);
    assert_eq!((t.positions.len(), t.triangle_count()), (49 * 25, 2304));
    assert_eq!(cube(1.0).positions.len(), 24);
}

#[test]
fn torus_welded_matches_formula() {
    let (major, minor, nu, nv) = (1.0f32, 0.35f32, 48u32, 24u32);
    let t = torus_welded(major, minor, nu, nv);
    for i in 0..nu {
        for j in 0..nv {
            let (u, w) =
                (2.0 * std::f32::consts::PI * i as f32 / nu as f32, 2.0 * std::f32::consts::PI * j as f32 / nv as f32);
            let p =
                Vec3::new((major + minor * w.cos()) * u.cos(), (major + minor * w.cos()) * u.sin(), minor * w.sin());
            assert!((v(t.positions[(i * nv + j) as usize]) - p).length() < 1e-5);
        }
    }
    // Quad (0, 0): (a, b, c), (a, c, d).
    assert_eq!(&t.indices[..6], &[0, nv, nv + 1, 0, nv + 1, 1]);
}

#[test]
fn closed_meshes_are_closed_with_expected_euler_characteristic() {
    for (name, mesh, chi) in closed_meshes() {
        let adjacency = build_adjacency(&mesh.positions, &mesh.indices).unwrap();
        assert!(adjacency.is_closed(), "{name}: {} open edges", adjacency.open_edges().len());
        assert_eq!(adjacency.degenerate_faces, 0, "{name}");
        assert_eq!(adjacency.euler_characteristic(), chi, "{name}");
        require_closed(&mesh, name).unwrap();
        // Same on the compacted position-welded arrays.
        let (p, i) = weld_positions(&mesh);
        let welded = build_adjacency(&p, &i).unwrap();
        assert_eq!(welded.vertex_count, p.len(), "{name}");
        assert_eq!(welded.euler_characteristic(), chi, "{name}");
        // Every edge of every triangle has a neighbour that shares it back.
        for f in 0..mesh.triangle_count() as u32 {
            for k in 0..3 {
                let g = adjacency.neighbor(f, k).unwrap();
                assert!((0..3).any(|m| adjacency.neighbor(g, m) == Some(f)), "{name}");
            }
        }
    }
}

#[test]
fn plane_is_open_with_boundary_edges() {
    for segments in [1, 3, 8] {
        let p = plane(2.0, 2.0, segments);
        let adjacency = build_adjacency(&p.positions, &p.indices).unwrap();
        assert!(!adjacency.is_closed());
        assert_eq!(adjacency.open_edges().len(), 4 * segments as usize);
        assert_eq!(adjacency.euler_characteristic(), 1);
    }
}

#[test]
fn require_closed_on_plane_names_the_mesh() {
    let p = plane(2.0, 2.0, 3);
    let err = require_closed(&p, "floor").unwrap_err();
    assert_eq!(err, MeshError::NotClosed { mesh: "floor".into(), open_edges: 12 });
    let message = err.to_string();
    assert!(message.contains("'floor'") && message.contains("12") && message.contains("fallback"), "{message}");
}

#[test]
fn non_manifold_and_inconsistent_edges_are_errors() {
    let positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]];
    // Three triangles on edge (0, 1).
    let err = build_adjacency(&positions, &[0, 1, 2, 1, 0, 3, 1, 0, 4]).unwrap_err();
    assert!(matches!(err, MeshError::NonManifoldEdge { faces: 3, .. }), "{err:?}");
    // Two triangles running 0 → 1 the same way.
    let err = build_adjacency(&positions, &[0, 1, 2, 0, 1, 3]).unwrap_err();
    assert!(matches!(err, MeshError::InconsistentWinding { .. }), "{err:?}");
    assert!(matches!(build_adjacency(&positions, &[0, 1]), Err(MeshError::BadIndices(_))));
    assert!(matches!(build_adjacency(&positions, &[0, 1, 9]), Err(MeshError::BadIndices(_))));
}

#[test]
fn sphere_silhouette_from_plus_x_is_the_x0_great_circle() {
    let (radius, slices, stacks) = (1.5f32, 32u32, 16u32);
    for (name, mesh) in
        [("welded", uv_sphere_welded(radius, slices, stacks)), ("seamed", uv_sphere(radius, slices, stacks))]
    {
        let adjacency = build_adjacency(&mesh.positions, &mesh.indices).unwrap();
        for light in [[1.0, 0.0, 0.0, 0.0], [1000.0, 0.0, 0.0, 1.0]] {
            let edges = adjacency.silhouette_edges(&mesh.positions, &mesh.indices, light);
            assert_eq!(edges.len(), slices as usize, "{name} {light:?}");
            for &(a, b) in &edges {
                for i in [a, b] {
                    assert!(mesh.positions[i as usize][0].abs() < 1e-3 * radius, "{name}: vertex {i} off x = 0");
                }
            }
            // A loop: every vertex has one outgoing and one incoming edge (positions compared).
            let key = |i: u32| mesh.positions[i as usize].map(f32::to_bits);
            for &(a, _) in &edges {
                assert_eq!(edges.iter().filter(|e| key(e.1) == key(a)).count(), 1, "{name}");
                assert_eq!(edges.iter().filter(|e| key(e.0) == key(a)).count(), 1, "{name}");
            }
            // Oriented as in the lit triangle: the lit triangle (x > 0 side) has a → b in its winding.
            let lit = adjacency.lit_faces(&mesh.positions, &mesh.indices, light);
            for &(a, b) in &edges {
                let found = mesh
                    .indices
                    .chunks(3)
                    .enumerate()
                    .any(|(f, t)| lit[f] && (0..3).any(|k| key(t[k]) == key(a) && key(t[(k + 1) % 3]) == key(b)));
                assert!(found, "{name}: edge ({a}, {b}) not in a lit triangle's winding");
            }
        }
    }
}

#[test]
fn open_edges_are_always_silhouettes() {
    let p = plane(2.0, 2.0, 2);
    let adjacency = build_adjacency(&p.positions, &p.indices).unwrap();
    // Lit from above: every triangle lit, only the 8 boundary edges, in the lit winding.
    let up = adjacency.silhouette_edges(&p.positions, &p.indices, [0.0, 1.0, 0.0, 0.0]);
    assert_eq!(up.len(), 8);
    for &(a, b) in &up {
        let in_winding = p.indices.chunks(3).any(|t| (0..3).any(|k| t[k] == a && t[(k + 1) % 3] == b));
        assert!(in_winding, "boundary edge ({a}, {b}) not in its lit triangle's winding");
    }
    // Lit from below: same edges, reversed.
    let down = adjacency.silhouette_edges(&p.positions, &p.indices, [0.0, -1.0, 0.0, 0.0]);
    assert_eq!(down, up.iter().map(|&(a, b)| (b, a)).collect::<Vec<_>>());
}

#[test]
fn mikktspace_on_flat_plane() {
    let mut p = plane(2.0, 2.0, 4);
    generate_tangents(&mut p).unwrap();
    for t in p.tangents.as_ref().unwrap() {
        assert!((v([t[0], t[1], t[2]]) - Vec3::X).length() < 1e-4, "tangent {t:?}");
        assert_eq!(t[3], 1.0);
    }
    // Mirrored s: T = −x and the handedness flips.
    let mut m = plane(2.0, 2.0, 4);
    for st in &mut m.texcoords {
        st[0] = 1.0 - st[0];
    }
    generate_tangents(&mut m).unwrap();
    for t in m.tangents.as_ref().unwrap() {
        assert!((v([t[0], t[1], t[2]]) + Vec3::X).length() < 1e-4, "tangent {t:?}");
        assert_eq!(t[3], -1.0);
    }
    // Mirrored t: T stays +x, w flips.
    let mut m = plane(2.0, 2.0, 4);
    for st in &mut m.texcoords {
        st[1] = 1.0 - st[1];
    }
    generate_tangents(&mut m).unwrap();
    for t in m.tangents.as_ref().unwrap() {
        assert!((v([t[0], t[1], t[2]]) - Vec3::X).length() < 1e-4, "tangent {t:?}");
        assert_eq!(t[3], -1.0);
    }
}

#[test]
fn mikktspace_on_sphere_and_cube_is_right_handed() {
    for (name, mut mesh) in
        [("sphere", uv_sphere(1.0, 16, 8)), ("cube", cube(1.0)), ("cylinder", cylinder(1.0, 1.0, 12))]
    {
        generate_tangents(&mut mesh).unwrap();
        for (i, t) in mesh.tangents.as_ref().unwrap().iter().enumerate() {
            let n = v(mesh.normals[i]);
            let tv = v([t[0], t[1], t[2]]);
            assert!((tv.length() - 1.0).abs() < 1e-3 && tv.dot(n).abs() < 1e-3, "{name}: tangent {t:?}");
            assert_eq!(t[3], 1.0, "{name}: vertex {i} mirrored");
        }
    }
}

#[test]
fn supplied_tangents_are_kept() {
    let mut p = plane(1.0, 1.0, 1);
    let supplied: Vec<[f32; 4]> =
        (0..p.positions.len()).map(|i| [0.0, 0.0, 1.0, if i % 2 == 0 { -1.0 } else { 1.0 }]).collect();
    p.tangents = Some(supplied.clone());
    generate_tangents(&mut p).unwrap();
    assert_eq!(p.tangents, Some(supplied));
}

#[test]
fn tangents_need_texcoords() {
    let mut p = plane(1.0, 1.0, 2);
    p.texcoords.clear();
    let err = generate_tangents(&mut p).unwrap_err();
    assert_eq!(err, MeshError::MissingTexcoords { vertices: 9, texcoords: 0 });
    assert!(err.to_string().contains("texcoords"));
    assert!(p.tangents.is_none());
}

#[test]
fn seamed_torus_tangent_matches_analytic_formula() {
    let (nu, nv) = (24u32, 12u32);
    let t = torus_seamed(1.0, 0.35, nu, nv, 4.0, 2.0);
    let tangents = t.tangents.as_ref().unwrap();
    for i in 0..=nu {
        for j in 0..=nv {
            let k = (i * (nv + 1) + j) as usize;
            let u = 2.0 * std::f32::consts::PI * i as f32 / nu as f32;
            let expected = Vec3::new(-u.sin(), u.cos(), 0.0);
            let tv = v([tangents[k][0], tangents[k][1], tangents[k][2]]);
            assert!((tv - expected).length() < 1e-5);
            assert_eq!(tangents[k][3], 1.0);
            assert!((t.texcoords[k][0] - 4.0 * i as f32 / nu as f32).abs() < 1e-6);
            assert!((t.texcoords[k][1] - 2.0 * j as f32 / nv as f32).abs() < 1e-6);
            // T × B = N with B = N × T: the frame is right-handed and orthonormal.
            let n = v(t.normals[k]);
            assert!(tv.dot(n).abs() < 1e-5);
        }
    }
    // MikkTSpace agrees with the analytic tangent on the seamed torus (away from nothing: it is smooth).
    let mut g = t.clone();
    g.tangents = None;
    generate_tangents(&mut g).unwrap();
    for (a, b) in g.tangents.as_ref().unwrap().iter().zip(tangents) {
        assert!(v([a[0], a[1], a[2]]).dot(v([b[0], b[1], b[2]])) > 0.99, "{a:?} vs {b:?}");
        assert_eq!(a[3], b[3]);
    }
}

#[test]
fn welding() {
    let c = cube(1.0);
    let (positions, indices) = weld_positions(&c);
    assert_eq!(positions.len(), 8);
    assert_eq!(indices.len(), 36);
    // Full weld keeps the 24 (normals differ); position-only data welds to 8.
    assert_eq!(weld(&c, 1e-6).positions.len(), 24);
    let bare = TriangleMesh { positions: c.positions.clone(), indices: c.indices.clone(), ..Default::default() };
    let w = weld(&bare, 1e-6);
    assert_eq!(w.positions.len(), 8);
    assert_eq!(w.triangle_count(), 12);
    // Welding within epsilon merges near-duplicates, not far ones.
    let mut jittered = bare.clone();
    jittered.positions[0][0] += 1e-5;
    assert_eq!(weld(&jittered, 1e-4).positions.len(), 8);
    assert_eq!(weld(&jittered, 1e-7).positions.len(), 9);
    // The seamed torus' seam vertices differ in texcoord: a full weld keeps them.
    let t = torus_seamed(1.0, 0.35, 8, 6, 1.0, 1.0);
    assert_eq!(weld(&t, 1e-6).positions.len(), 9 * 7);
    assert_eq!(weld_positions(&t).0.len(), 8 * 6);
    // The welded mesh renders the same triangles.
    let welded = weld(&bare, 0.0);
    for (a, b) in c.indices.iter().zip(&welded.indices) {
        assert_eq!(c.positions[*a as usize], welded.positions[*b as usize]);
    }
}

#[test]
fn to_mesh_layout() {
    let mut t = torus_seamed(1.0, 0.35, 6, 4, 1.0, 1.0);
    t.tangents.as_mut().unwrap()[3] = [0.0, 0.0, 1.0, -1.0];
    let mesh = t.to_mesh();
    assert_eq!(mesh.attributes.positions.len(), t.positions.len());
    assert_eq!(mesh.attributes.positions[5][3], 1.0);
    assert_eq!(mesh.indices.as_deref(), Some(&t.indices[..]));
    assert_eq!(mesh.attributes.normals, Attribute::PerVertex(t.normals.clone()));
    let st = t.texcoords[7];
    assert_eq!(mesh.attributes.texcoords[0].get(7), [st[0], st[1], 0.0, 1.0]);
    assert_eq!(mesh.attributes.texcoords[1].get(3), [0.0, 0.0, 1.0, -1.0]);
    assert_eq!(plane(1.0, 1.0, 1).to_mesh().attributes.texcoords.len(), 1);
}

#[test]
fn teapot_counts_normals_winding_and_bounds() {
    for (size, n) in [(2.0f32, 8u32), (1.0, 3), (10.0, 1)] {
        let mesh = teapot(size, n);
        let name = format!("teapot({size}, {n})");
        assert_eq!(mesh.triangle_count(), (32 * n * n * 2) as usize, "{name}");
        assert_eq!(mesh.positions.len(), (32 * (n + 1) * (n + 1)) as usize, "{name}");
        assert_unit_normals(&name, &mesh);
        mesh.normals.iter().chain(mesh.positions.iter()).for_each(|p| assert!(p.iter().all(|c| c.is_finite())));
        // Area-weighted face normal · vertex normals: positive for (nearly) every triangle.
        let (mut agree, mut total, mut degenerate) = (0, 0, 0);
        for t in mesh.indices.chunks(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| v(mesh.positions[i as usize]));
            let face = (b - a).cross(c - a);
            if face.length() <= 1e-7 * size * size {
                degenerate += 1;
                continue;
            }
            total += 1;
            if t.iter().all(|&i| face.dot(v(mesh.normals[i as usize])) > 0.0) {
                agree += 1;
            }
        }
        // Only the knob top and bottom centre collapse: 8 patches × n triangles at most.
        // (At n = 1 the spout tip's two patches are flat quads along a line as well.)
        let allowed = 8 * n as usize + if n == 1 { 4 } else { 0 };
        assert!(degenerate <= allowed, "{name}: {degenerate} degenerate triangles");
        if n > 1 {
            assert!(agree as f32 > 0.99 * total as f32, "{name}: only {agree} of {total} triangles agree");
        }
        let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        for p in &mesh.positions {
            lo = lo.min(v(*p));
            hi = hi.max(v(*p));
        }
        let eps = 1e-5 * size;
        assert!(lo.y.abs() <= eps, "{name}: bottom at {}", lo.y);
        assert!(((hi - lo).max_element() - size).abs() <= eps, "{name}: extent {}", hi - lo);
        assert!((lo.x + hi.x).abs() <= eps && (lo.z + hi.z).abs() <= eps, "{name}: not centred: {lo} {hi}");
        // The spout and handle run along x: the longest side; the pot is taller than half its length.
        assert!((hi.x - lo.x - size).abs() <= eps && hi.y > 0.4 * size && hi.z - lo.z > 0.55 * size, "{name}");
        for t in &mesh.texcoords {
            assert!(t.iter().all(|c| (0.0..=1.0).contains(c)));
        }
    }
    // The poles: patches 20..24 (lid) and 28..32 (bottom) collapse their first row (v = 0) to one
    // point on the body's axis; its normals are +y at the knob top, -y at the bottom centre.
    let n = 6u32;
    let mesh = teapot(1.0, n);
    let per_patch = ((n + 1) * (n + 1)) as usize;
    let axis = v(mesh.positions[20 * per_patch]);
    let top = mesh.positions.iter().map(|p| p[1]).fold(0.0f32, f32::max);
    assert!(axis.y == top && axis.z.abs() < 1e-6 && axis.x.abs() < 0.05, "knob top at {axis}");
    for (patches, y, ny) in [(20..24, axis.y, 1.0f32), (28..32, 0.0, -1.0)] {
        for patch in patches {
            for j in 0..=n as usize {
                let k = patch * per_patch + j;
                let (p, nrm) = (v(mesh.positions[k]), v(mesh.normals[k]));
                assert!((p - Vec3::new(axis.x, y, 0.0)).length() < 1e-5, "patch {patch} pole at {p}");
                assert!(nrm.y * ny > 0.9999, "patch {patch} pole normal {nrm}");
            }
        }
    }
}

#[test]
fn teapot_tangents_are_right_handed() {
    let mut mesh = teapot(1.0, 4);
    generate_tangents(&mut mesh).unwrap();
    let tangents = mesh.tangents.as_ref().unwrap();
    let plus = tangents.iter().filter(|t| t[3] == 1.0).count();
    assert!(plus as f32 > 0.95 * tangents.len() as f32, "{plus} of {} tangents have w = +1", tangents.len());
}
