//! The per-face MSP gradient (Eq. 4.1, METHOD.md §1).

use crate::mesh::{Mesh, Topology, Vec3, NONE};
use rayon::prelude::*;

/// Per face, at its centroid `x`: the mean over the mesh edges `(v_i, v_j)`
/// whose midpoint lies within `radius` of `x` (reached by flood fill over
/// faces from the face) of `(f(v_i) − f(v_j))·ê`, `ê` the unit vector from
/// `v_j` to `v_i`. Returns the vectors; see [`face_gradient_magnitude`].
pub fn face_gradient(mesh: &Mesh, topo: &Topology, values: &[f64], radius: f64) -> Vec<Vec3> {
    let r2 = radius * radius;
    let centroid = |f: usize| {
        let [a, b, c] = mesh.corners(f);
        (a + b + c) / 3.0
    };
    (0..mesh.n_faces())
        .into_par_iter()
        .map_init(
            || (Vec::<u32>::new(), Vec::<u32>::new(), Vec::<u32>::new()),
            |(stack, faces, edges), f0| {
                let x = centroid(f0);
                stack.clear();
                faces.clear();
                edges.clear();
                stack.push(f0 as u32);
                faces.push(f0 as u32);
                while let Some(f) = stack.pop() {
                    for s in 0..3 {
                        let e = topo.face_edges[f as usize][s];
                        if !edges.contains(&e) {
                            edges.push(e);
                        }
                        let g = topo.face_neighbors[f as usize][s];
                        if g != NONE
                            && !faces.contains(&g)
                            && (centroid(g as usize) - x).length_squared() <= r2
                        {
                            faces.push(g);
                            stack.push(g);
                        }
                    }
                }
                let mut sum = Vec3::ZERO;
                let mut n = 0usize;
                for &e in edges.iter() {
                    let [i, j] = topo.edges[e as usize];
                    let (pi, pj) = (mesh.positions[i as usize], mesh.positions[j as usize]);
                    if ((pi + pj) * 0.5 - x).length_squared() > r2 {
                        continue;
                    }
                    let dir = (pi - pj).normalize_or_zero();
                    sum += dir * (values[i as usize] - values[j as usize]);
                    n += 1;
                }
                if n == 0 {
                    Vec3::ZERO
                } else {
                    sum / n as f64
                }
            },
        )
        .collect()
}

/// `|∇f|` per face (Eq. 4.1).
pub fn face_gradient_magnitude(
    mesh: &Mesh,
    topo: &Topology,
    values: &[f64],
    radius: f64,
) -> Vec<f64> {
    face_gradient(mesh, topo, values, radius)
        .iter()
        .map(|g| g.length())
        .collect()
}
