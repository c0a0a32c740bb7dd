//! Non-manifold splitting: where sheets of the surface touch along an edge
//! (three or more faces on it) or at a vertex (two or more fans), the
//! vertices are duplicated so that each sheet goes its own way — the repair
//! MeshLab calls "Repair non Manifold Edges/Vertices by splitting".
//!
//! 1. At an edge with more than two faces, the faces are sorted by angle
//!    about the edge and paired across the wedges the orientation says are
//!    solid: a face traversing the edge `b → a` faces away from the solid on
//!    its side of increasing angle, so it pairs with the next face, which
//!    traverses it `a → b` (two solids touching along an edge come apart;
//!    faces that do not alternate are paired in angular order, a last odd
//!    one is left as boundary).
//! 2. Around each vertex the faces form fans: faces joined across an edge at
//!    the vertex whose two faces are paired. The fan with the lowest face id
//!    keeps the vertex; every other fan gets a copy of it, appended after
//!    the input vertices.
//!
//! Vertex ids below the input count, face ids and corner order are kept, so
//! per-vertex results of the split mesh restrict to the input's. An edge whose
//! sheets share fans at both ends (the surface really is identified there)
//! cannot be split this way: the result is then still non-manifold and the
//! caller's manifold check reports it.

use super::{Mesh, Topology};

/// What [`split_non_manifold`] did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Split {
    /// Edges with three or more faces whose faces were paired.
    pub edges: usize,
    /// For each vertex copy appended (one per extra fan), the input vertex
    /// it copies: split vertex `n + i` is input vertex `copied_from[i]`.
    pub copied_from: Vec<u32>,
}

/// Angle of face `f`'s third corner about the edge `a → b`, in a frame
/// perpendicular to it.
fn angle_about(mesh: &Mesh, a: u32, b: u32, c: u32) -> f64 {
    let pa = mesh.positions[a as usize];
    let d = (mesh.positions[b as usize] - pa).normalize_or_zero();
    let e1 = d.any_orthonormal_vector();
    let e2 = d.cross(e1);
    let w = mesh.positions[c as usize] - pa;
    w.dot(e2).atan2(w.dot(e1))
}

/// `mesh` with its non-manifold edges and vertices split (see the module
/// docs). A manifold mesh comes back unchanged.
pub fn split_non_manifold(mesh: &Mesh, topo: &Topology) -> (Mesh, Split) {
    let nf = mesh.n_faces();
    let nv = mesh.n_vertices();
    let mut report = Split::default();
    // partner[f][side]: the face paired with f across that side, or NONE.
    let mut partner = topo.face_neighbors.clone();
    for &e in &topo.non_manifold_edges {
        report.edges += 1;
        let [a, b] = topo.edges[e as usize];
        let faces =
            &topo.ef[topo.ef_start[e as usize] as usize..topo.ef_start[e as usize + 1] as usize];
        // (angle, face, side, traverses a → b)
        let mut around: Vec<(f64, u32, usize, bool)> = faces
            .iter()
            .map(|&f| {
                let t = mesh.triangles[f as usize];
                let side = (0..3)
                    .find(|&i| topo.face_edges[f as usize][i] == e)
                    .unwrap_or(0);
                let forward = t[side] == a;
                let c = t[(side + 2) % 3];
                (angle_about(mesh, a, b, c), f, side, forward)
            })
            .collect();
        around.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let m = around.len();
        let mut paired = vec![false; m];
        let link = |i: usize, j: usize, partner: &mut Vec<[u32; 3]>| {
            let (fi, si) = (around[i].1, around[i].2);
            let (fj, sj) = (around[j].1, around[j].2);
            partner[fi as usize][si] = fj;
            partner[fj as usize][sj] = fi;
        };
        // Across the solid wedges: b → a at i, a → b next.
        for i in 0..m {
            let j = (i + 1) % m;
            if !paired[i] && !paired[j] && !around[i].3 && around[j].3 {
                paired[i] = true;
                paired[j] = true;
                link(i, j, &mut partner);
            }
        }
        // What does not alternate: in angular order.
        let rest: Vec<usize> = (0..m).filter(|&i| !paired[i]).collect();
        for pair in rest.chunks(2) {
            if let [i, j] = *pair {
                link(i, j, &mut partner);
            } else {
                let (f, s) = (around[pair[0]].1, around[pair[0]].2);
                partner[f as usize][s] = super::NONE;
            }
        }
    }
    // Fans around each vertex, through the sides at the vertex.
    let mut out = mesh.clone();
    let mut fan_of = vec![u32::MAX; nf];
    let mut stack = Vec::new();
    for v in 0..nv as u32 {
        let vf =
            &topo.vf[topo.vf_start[v as usize] as usize..topo.vf_start[v as usize + 1] as usize];
        let mut first = true;
        for &seed in vf {
            if fan_of[seed as usize] == v {
                continue;
            }
            let id = if first {
                first = false;
                v
            } else {
                report.copied_from.push(v);
                out.positions.push(mesh.positions[v as usize]);
                (out.positions.len() - 1) as u32
            };
            fan_of[seed as usize] = v;
            stack.push(seed);
            while let Some(f) = stack.pop() {
                let t = mesh.triangles[f as usize];
                let k = (0..3).find(|&k| t[k] == v).unwrap_or(0);
                out.triangles[f as usize][k] = id;
                // The sides at v: k → k+1 and k−1 → k.
                for side in [k, (k + 2) % 3] {
                    let g = partner[f as usize][side];
                    if g != super::NONE && fan_of[g as usize] != v {
                        fan_of[g as usize] = v;
                        stack.push(g);
                    }
                }
            }
        }
    }
    (out, report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Vec3;

    fn tetra(offset: Vec3) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p = vec![offset, offset + Vec3::X, offset + Vec3::Y, offset + Vec3::Z];
        (p, vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    }

    #[test]
    fn two_tetrahedra_on_one_edge_come_apart() {
        // Tetra A on edge (0, 1); tetra B its mirror below z = 0 sharing
        // the edge 0–1: four faces on that edge.
        let pos = vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(0.3, 1.0, 0.2),
            Vec3::new(0.3, 0.2, 1.0),
            Vec3::new(0.3, -1.0, -0.2),
            Vec3::new(0.3, -0.2, -1.0),
        ];
        // Each tetra outward: (0,1,2,3) and (0,1,4,5).
        let a = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        let b = [[0, 4, 1], [0, 1, 5], [0, 5, 4], [1, 4, 5]];
        let orient_out = |t: [u32; 3], p: &[Vec3], centre: Vec3| {
            let n =
                (p[t[1] as usize] - p[t[0] as usize]).cross(p[t[2] as usize] - p[t[0] as usize]);
            if n.dot(p[t[0] as usize] - centre) < 0.0 {
                [t[0], t[2], t[1]]
            } else {
                t
            }
        };
        let ca = (pos[0] + pos[1] + pos[2] + pos[3]) / 4.0;
        let cb = (pos[0] + pos[1] + pos[4] + pos[5]) / 4.0;
        let mut tris: Vec<[u32; 3]> = a.iter().map(|&t| orient_out(t, &pos, ca)).collect();
        tris.extend(b.iter().map(|&t| orient_out(t, &pos, cb)));
        let (m, _) = Mesh::from_triangles(pos, &tris).unwrap();
        let t = Topology::new(&m);
        assert_eq!(t.non_manifold_edges.len(), 1);
        let (s, r) = split_non_manifold(&m, &t);
        assert_eq!(
            r,
            Split {
                edges: 1,
                copied_from: vec![0, 1]
            }
        );
        let ts = Topology::new(&s);
        assert!(ts.is_manifold() && ts.boundary_edges.is_empty());
        assert!(ts.inconsistent_edges.is_empty());
        assert_eq!(ts.n_components, 2);
        assert_eq!(&s.positions[..6], &m.positions[..]);
        assert_eq!(s.positions[6], m.positions[0]);
        assert_eq!(s.positions[7], m.positions[1]);
        // The first tetrahedron keeps the edge's vertices, the second gets
        // the copies, corner order kept.
        assert_eq!(&s.triangles[..4], &m.triangles[..4]);
        for f in 4..8 {
            let want = m.triangles[f].map(|v| match v {
                0 => 6,
                1 => 7,
                v => v,
            });
            assert_eq!(s.triangles[f], want);
        }
    }

    #[test]
    fn a_bow_tie_vertex_gets_a_copy_and_a_manifold_mesh_is_unchanged() {
        let (mut p, mut t) = tetra(Vec3::ZERO);
        let (q, u) = tetra(Vec3::new(-1.0, -1.0, -1.0));
        // Second tetra shares vertex 0 of the first at its corner 3 (0,0,0).
        let base = p.len() as u32;
        p.extend(q.into_iter().take(3));
        t.extend(
            u.into_iter()
                .map(|f| f.map(|i| if i == 3 { 0 } else { base + i })),
        );
        let (m, _) = Mesh::from_triangles(p, &t).unwrap();
        let topo = Topology::new(&m);
        assert_eq!(topo.non_manifold_vertices, vec![0]);
        let (s, r) = split_non_manifold(&m, &topo);
        assert_eq!(
            r,
            Split {
                edges: 0,
                copied_from: vec![0]
            }
        );
        let ts = Topology::new(&s);
        assert!(ts.is_manifold() && ts.non_manifold_vertices.is_empty());
        let (gp, gt) = tetra(Vec3::ZERO);
        let (g, _) = Mesh::from_triangles(gp, &gt).unwrap();
        let (same, r) = split_non_manifold(&g, &Topology::new(&g));
        assert_eq!((same, r), (g, Split::default()));
    }
}
