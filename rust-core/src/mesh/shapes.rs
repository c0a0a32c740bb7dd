//! Analytic test shapes with known answers (genus, slice perimeters):
//! icosphere, torus, capped cylinder, and a Möbius band (one-sided, for the
//! orientation checks). Used by tests, benches and examples.

use super::{Mesh, Vec3};
use std::collections::HashMap;
use std::f64::consts::TAU;

fn mesh(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Mesh {
    let face_origin = (0..triangles.len() as u32).collect();
    Mesh {
        positions,
        triangles,
        face_origin,
    }
}

/// An icosphere of radius `r`: the icosahedron subdivided `levels` times
/// (20·4^levels faces), every vertex projected onto the sphere.
pub fn icosphere(r: f64, levels: u32) -> Mesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut pos: Vec<Vec3> = [
        (-1., t, 0.),
        (1., t, 0.),
        (-1., -t, 0.),
        (1., -t, 0.),
        (0., -1., t),
        (0., 1., t),
        (0., -1., -t),
        (0., 1., -t),
        (t, 0., -1.),
        (t, 0., 1.),
        (-t, 0., -1.),
        (-t, 0., 1.),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut tris: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut m = |a: u32, b: u32, pos: &mut Vec<Vec3>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                pos.push(((pos[a as usize] + pos[b as usize]) * 0.5).normalize());
                pos.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(tris.len() * 4);
        for [a, b, c] in tris {
            let (ab, bc, ca) = (m(a, b, &mut pos), m(b, c, &mut pos), m(c, a, &mut pos));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    mesh(pos.into_iter().map(|p| p * r).collect(), tris)
}

/// A torus around the z axis: centre-line radius `big_r`, tube radius
/// `small_r`, `nu` segments around the axis and `nv` around the tube.
pub fn torus(big_r: f64, small_r: f64, nu: u32, nv: u32) -> Mesh {
    let mut pos = Vec::with_capacity((nu * nv) as usize);
    for i in 0..nu {
        let u = TAU * i as f64 / nu as f64;
        for j in 0..nv {
            let v = TAU * j as f64 / nv as f64;
            let rr = big_r + small_r * v.cos();
            pos.push(Vec3::new(rr * u.cos(), rr * u.sin(), small_r * v.sin()));
        }
    }
    let id = |i: u32, j: u32| (i % nu) * nv + (j % nv);
    let mut tris = Vec::with_capacity((2 * nu * nv) as usize);
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            tris.push([a, b, c]);
            tris.push([a, c, d]);
        }
    }
    mesh(pos, tris)
}

/// A closed cylinder along z: radius `r`, height `h`, `n` segments around,
/// `m` rings along, each cap a fan around a centre vertex.
pub fn cylinder(r: f64, h: f64, n: u32, m: u32) -> Mesh {
    let mut pos = Vec::new();
    for k in 0..=m {
        let z = h * k as f64 / m as f64 - h / 2.0;
        // Alternate rings by half a step for better-shaped triangles.
        let off = if k % 2 == 1 { 0.5 } else { 0.0 };
        for i in 0..n {
            let a = TAU * (i as f64 + off) / n as f64;
            pos.push(Vec3::new(r * a.cos(), r * a.sin(), z));
        }
    }
    let id = |k: u32, i: u32| k * n + (i % n);
    let mut tris = Vec::new();
    for k in 0..m {
        for i in 0..n {
            let (a, b) = (id(k, i), id(k, i + 1));
            let (c, d) = (id(k + 1, i), id(k + 1, i + 1));
            if k % 2 == 0 {
                tris.push([a, b, c]);
                tris.push([b, d, c]);
            } else {
                tris.push([a, d, c]);
                tris.push([a, b, d]);
            }
        }
    }
    let bottom = pos.len() as u32;
    pos.push(Vec3::new(0.0, 0.0, -h / 2.0));
    let top = pos.len() as u32;
    pos.push(Vec3::new(0.0, 0.0, h / 2.0));
    for i in 0..n {
        tris.push([bottom, id(0, i + 1), id(0, i)]);
        tris.push([top, id(m, i), id(m, i + 1)]);
    }
    mesh(pos, tris)
}

/// A Möbius band of `n` quads (two triangles each) around a circle of
/// radius 2, its ends joined with a half twist: open, manifold, one-sided.
pub fn moebius(n: u32) -> Mesh {
    let mut pos = Vec::new();
    for i in 0..n {
        let a = TAU * i as f64 / n as f64;
        let (c, s) = (a.cos(), a.sin());
        let tw = (a / 2.0).cos() * 0.3;
        let tz = (a / 2.0).sin() * 0.3;
        pos.push(Vec3::new(c * (2.0 + tw), s * (2.0 + tw), tz));
        pos.push(Vec3::new(c * (2.0 - tw), s * (2.0 - tw), -tz));
    }
    let mut tris = Vec::new();
    for i in 0..n {
        let (a, b) = (2 * i, 2 * i + 1);
        let (c, d) = if i + 1 < n {
            (2 * (i + 1), 2 * (i + 1) + 1)
        } else {
            (1, 0) // the half twist
        };
        tris.push([a, b, d]);
        tris.push([a, d, c]);
    }
    mesh(pos, tris)
}

/// Linear (midpoint) 1 → 4 subdivision: the same surface with 4× the faces.
/// The first `n_vertices` vertices keep their ids and positions.
pub fn subdivide_midpoint(m: &Mesh) -> Mesh {
    let mut pos = m.positions.clone();
    let mut mid: HashMap<(u32, u32), u32> = HashMap::with_capacity(m.n_faces() * 3 / 2);
    let mut tris = Vec::with_capacity(m.n_faces() * 4);
    let mut origin = Vec::with_capacity(m.n_faces() * 4);
    for (f, &[a, b, c]) in m.triangles.iter().enumerate() {
        let mut e = |u: u32, v: u32| {
            *mid.entry((u.min(v), u.max(v))).or_insert_with(|| {
                pos.push((pos[u as usize] + pos[v as usize]) * 0.5);
                pos.len() as u32 - 1
            })
        };
        let (ab, bc, ca) = (e(a, b), e(b, c), e(c, a));
        tris.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        origin.extend([m.face_origin[f]; 4]);
    }
    Mesh {
        positions: pos,
        triangles: tris,
        face_origin: origin,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Topology;

    #[test]
    fn analytic_shapes_have_the_right_topology() {
        for (m, genus) in [
            (icosphere(1.0, 3), 0),
            (torus(2.0, 0.5, 48, 24), 1),
            (cylinder(1.0, 4.0, 32, 16), 0),
        ] {
            let (m, report) = Mesh::from_triangles(m.positions, &m.triangles).unwrap();
            assert!(report.is_clean());
            let t = Topology::new(&m);
            assert!(t.is_closed_manifold());
            assert!(t.inconsistent_edges.is_empty());
            assert_eq!(t.genus(&m), Some(genus));
            // outward orientation: positive signed volume
            assert!(crate::mesh::geometry::signed_volume(&m) > 0.0);
        }
    }
}
