//! The per-face MSP gradient (Eq. 4.1, METHOD.md §1).

use crate::mesh::{Mesh, Topology, Vec3, NONE};
use rayon::prelude::*;

/// Per face, at its centroid `x`: the mean over the mesh edges `(v_i, v_j)`
/// whose midpoint lies within `radius` of `x` (reached by flood fill over
/// faces from the face) of `(f(v_i) − f(v_j))·ê`, `ê` the unit vector from
/// `v_j` to `v_i`. Returns the vectors; see [`face_gradient_magnitude`].
///
/// The flood fill marks the faces and edges it has met with a stamp per
/// start face (one array per rayon split) instead of searching the lists it
/// builds: at 3 mean edge lengths those hold ~60 faces and ~100 edges, and
/// the searches were half of the segmentation's time on neptune. The lists
/// keep their order, so the sums are the same bits. Face centroids and each
/// edge's midpoint and term are computed once, not per start face.
pub fn face_gradient(mesh: &Mesh, topo: &Topology, values: &[f64], radius: f64) -> Vec<Vec3> {
    let r2 = radius * radius;
    let centroid: Vec<Vec3> = (0..mesh.n_faces())
        .into_par_iter()
        .map(|f| {
            let [a, b, c] = mesh.corners(f);
            (a + b + c) / 3.0
        })
        .collect();
    // Per edge: its midpoint and its term `(f(v_i) − f(v_j))·ê`.
    let edge_terms: Vec<(Vec3, Vec3)> = topo
        .edges
        .par_iter()
        .map(|&[i, j]| {
            let (pi, pj) = (mesh.positions[i as usize], mesh.positions[j as usize]);
            let dir = (pi - pj).normalize_or_zero();
            (
                (pi + pj) * 0.5,
                dir * (values[i as usize] - values[j as usize]),
            )
        })
        .collect();
    let (nf, ne) = (mesh.n_faces(), topo.edges.len());
    (0..nf)
        .into_par_iter()
        .with_min_len(1024)
        .map_init(
            || Fill {
                stack: Vec::new(),
                edges: Vec::new(),
                face_mark: vec![0; nf],
                edge_mark: vec![0; ne],
                stamp: 0,
            },
            |w, f0| {
                let x = centroid[f0];
                w.stamp += 1;
                let stamp = w.stamp;
                w.stack.clear();
                w.edges.clear();
                w.stack.push(f0 as u32);
                w.face_mark[f0] = stamp;
                while let Some(f) = w.stack.pop() {
                    for s in 0..3 {
                        let e = topo.face_edges[f as usize][s];
                        if w.edge_mark[e as usize] != stamp {
                            w.edge_mark[e as usize] = stamp;
                            w.edges.push(e);
                        }
                        let g = topo.face_neighbors[f as usize][s];
                        if g != NONE
                            && w.face_mark[g as usize] != stamp
                            && (centroid[g as usize] - x).length_squared() <= r2
                        {
                            w.face_mark[g as usize] = stamp;
                            w.stack.push(g);
                        }
                    }
                }
                let mut sum = Vec3::ZERO;
                let mut n = 0usize;
                for &e in w.edges.iter() {
                    let (mid, term) = edge_terms[e as usize];
                    if (mid - x).length_squared() > r2 {
                        continue;
                    }
                    sum += term;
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

/// The flood fill's state for one rayon split: the faces to visit, the
/// edges met in order, and which faces and edges the current start face's
/// fill has met (`mark == stamp`).
struct Fill {
    stack: Vec<u32>,
    edges: Vec<u32>,
    face_mark: Vec<u32>,
    edge_mark: Vec<u32>,
    stamp: u32,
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Eq. 4.1 as written: the fill's faces and edges kept in lists that are
    /// searched, every centroid and edge term computed where it is needed.
    fn reference(mesh: &Mesh, topo: &Topology, values: &[f64], radius: f64) -> Vec<Vec3> {
        let r2 = radius * radius;
        let centroid = |f: usize| {
            let [a, b, c] = mesh.corners(f);
            (a + b + c) / 3.0
        };
        (0..mesh.n_faces())
            .map(|f0| {
                let x = centroid(f0);
                let (mut stack, mut faces, mut edges) = (vec![f0 as u32], vec![f0 as u32], vec![]);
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
                let (mut sum, mut n) = (Vec3::ZERO, 0usize);
                for e in edges {
                    let [i, j] = topo.edges[e as usize];
                    let (pi, pj) = (mesh.positions[i as usize], mesh.positions[j as usize]);
                    if ((pi + pj) * 0.5 - x).length_squared() <= r2 {
                        sum += (pi - pj).normalize_or_zero()
                            * (values[i as usize] - values[j as usize]);
                        n += 1;
                    }
                }
                if n == 0 {
                    Vec3::ZERO
                } else {
                    sum / n as f64
                }
            })
            .collect()
    }

    #[test]
    fn the_stamped_fill_gives_the_listed_fill_bit_for_bit() {
        // With holes too: fills that stop at the boundary.
        let (closed, open) = crate::msp::tests::bumpy_tori();
        for m in [&closed, &open] {
            let topo = Topology::new(m);
            let values: Vec<f64> = (m.positions.iter())
                .map(|p| (p.x * 1.7).sin() + p.y * p.z)
                .collect();
            for radius in [0.0, 0.3, 0.9] {
                let got = face_gradient(m, &topo, &values, radius);
                let want = reference(m, &topo, &values, radius);
                assert!(
                    got.iter()
                        .zip(&want)
                        .all(|(a, b)| a.to_array().map(f64::to_bits)
                            == b.to_array().map(f64::to_bits))
                );
                assert!(radius == 0.0 || got.iter().any(|g| g.length() > 0.0));
            }
        }
    }
}
