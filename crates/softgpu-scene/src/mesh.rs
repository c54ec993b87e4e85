//! Procedural meshes: UV sphere, grid, quad and disc, with normals and colours.

use std::f32::consts::PI;

use softgpu::{Attribute, Topology, VertexAttributes};

use crate::Mesh;

/// A UV sphere (y up) of `slices` × `stacks`, with unit normals; triangles are CCW from outside.
pub fn uv_sphere(radius: f32, slices: u32, stacks: u32, color: [f32; 4]) -> Mesh {
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    for k in 0..=stacks {
        let phi = PI * k as f32 / stacks as f32;
        for s in 0..=slices {
            let theta = 2.0 * PI * s as f32 / slices as f32;
            let n = [phi.sin() * theta.cos(), phi.cos(), phi.sin() * theta.sin()];
            positions.push([radius * n[0], radius * n[1], radius * n[2], 1.0]);
            normals.push(n);
        }
    }
    let row = slices + 1;
    let mut indices = Vec::new();
    for k in 0..stacks {
        for s in 0..slices {
            let a = k * row + s;
            let b = a + row;
            // Seen from outside, with theta growing toward −z from +x, (a, a+1, b) winds clockwise;
            // emit (a, b, a+1) and (a+1, b, b+1).
            if k != 0 {
                indices.extend_from_slice(&[a, a + 1, b]);
            }
            if k != stacks - 1 {
                indices.extend_from_slice(&[a + 1, b + 1, b]);
            }
        }
    }
    let mut attributes = VertexAttributes::from_positions(positions);
    attributes.normals = Attribute::PerVertex(normals);
    attributes.colors = Attribute::Constant(color);
    Mesh { attributes, indices: Some(indices), topology: Topology::TriangleList }
}

/// A grid of `n × n` quads on the plane y = 0 spanning [−half, half]² in x and z, normals +y, CCW
/// seen from above. Quad (i, j) takes `color(i, j)`; draw it flat-shaded for solid quads (each
/// quad's provoking vertices carry its colour).
pub fn ground_grid(half: f32, n: u32, color: impl Fn(u32, u32) -> [f32; 4]) -> Mesh {
    let mut positions = Vec::new();
    let mut colors = Vec::new();
    let step = 2.0 * half / n as f32;
    for j in 0..n {
        for i in 0..n {
            let x0 = -half + i as f32 * step;
            let z0 = -half + j as f32 * step;
            let (x1, z1) = (x0 + step, z0 + step);
            let c = color(i, j);
            // Two triangles, CCW seen from +y: (x0,z1) (x1,z1) (x1,z0) and (x0,z1) (x1,z0) (x0,z0).
            for p in [[x0, z1], [x1, z1], [x1, z0], [x0, z1], [x1, z0], [x0, z0]] {
                positions.push([p[0], 0.0, p[1], 1.0]);
                colors.push(c);
            }
        }
    }
    let mut attributes = VertexAttributes::from_positions(positions);
    attributes.colors = Attribute::PerVertex(colors);
    attributes.normals = Attribute::Constant([0.0, 1.0, 0.0]);
    Mesh { attributes, indices: None, topology: Topology::TriangleList }
}

/// A quad as a triangle fan from four corners (CCW as given) with one colour each.
pub fn quad(corners: [[f32; 3]; 4], colors: [[f32; 4]; 4]) -> Mesh {
    let positions = corners.iter().map(|c| [c[0], c[1], c[2], 1.0]).collect();
    let mut attributes = VertexAttributes::from_positions(positions);
    attributes.colors = Attribute::PerVertex(colors.to_vec());
    Mesh { attributes, indices: None, topology: Topology::TriangleFan }
}

/// A regular polygon (a disc) in the z = `z` plane as a fan around its centre; with
/// `inner_radius` > 0 every other rim vertex is pulled in, making a star.
pub fn disc(center: [f32; 2], radius: f32, inner_radius: f32, points: u32, z: f32, color: [f32; 4]) -> Mesh {
    let mut positions = vec![[center[0], center[1], z, 1.0]];
    let rim = if inner_radius > 0.0 { points * 2 } else { points };
    for k in 0..=rim {
        let a = 2.0 * PI * k as f32 / rim as f32 + PI / 2.0;
        let r = if inner_radius > 0.0 && k % 2 == 1 { inner_radius } else { radius };
        positions.push([center[0] + r * a.cos(), center[1] + r * a.sin(), z, 1.0]);
    }
    let mut attributes = VertexAttributes::from_positions(positions);
    attributes.colors = Attribute::Constant(color);
    Mesh { attributes, indices: None, topology: Topology::TriangleFan }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_triangles_face_outward() {
        let mesh = uv_sphere(1.0, 16, 8, [1.0; 4]);
        let p = &mesh.attributes.positions;
        for t in mesh.indices.as_ref().unwrap().chunks(3) {
            let [a, b, c] =
                [p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]].map(|v| glam::Vec3::new(v[0], v[1], v[2]));
            let n = (b - a).cross(c - a);
            assert!(n.dot(a + b + c) > 0.0, "triangle {t:?} faces inward");
        }
    }
}
