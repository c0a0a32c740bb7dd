//! Hole filling: a boundary loop of at most `max_edges` edges is closed —
//! a triangle hole by one face, a longer one by a fan around a new vertex
//! at the loop's centroid. The new faces traverse the loop's edges against
//! the faces beside them, so orientation stays consistent. Meant for the
//! small holes of scans and repaired meshes (the TOSCA cats' two 38-edge
//! holes, the triangles a non-manifold split leaves), not for open
//! surfaces: a long loop's fan is a poor patch.

use super::{Mesh, Topology, Vec3};

/// What [`fill_holes`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Filled {
    /// Boundary loops closed.
    pub holes: usize,
    /// Boundary loops left open (longer than `max_edges`).
    pub left: usize,
    /// Faces appended (after the input's; their `face_origin` is
    /// `u32::MAX`, no input polygon).
    pub faces_added: usize,
    /// Centroid vertices appended (after the input's).
    pub vertices_added: usize,
}

/// The boundary loops, each as its vertices in the hole's direction (against
/// the faces beside it: a face's boundary side `a → b` is the loop's
/// `b → a`). `None` when they are ambiguous: a non-manifold mesh, or two
/// holes meeting at a vertex.
pub fn boundary_loops(mesh: &Mesh, topo: &Topology) -> Option<Vec<Vec<u32>>> {
    if !topo.is_manifold() {
        return None;
    }
    let nv = mesh.n_vertices();
    let mut next = vec![u32::MAX; nv];
    for &e in &topo.boundary_edges {
        let f = topo.ef[topo.ef_start[e as usize] as usize] as usize;
        let side = (0..3).find(|&i| topo.face_edges[f][i] == e)?;
        let t = mesh.triangles[f];
        let (a, b) = (t[side], t[(side + 1) % 3]);
        if next[b as usize] != u32::MAX {
            return None; // two holes meet at b
        }
        next[b as usize] = a;
    }
    let mut seen = vec![false; nv];
    let mut loops = Vec::new();
    for &e in &topo.boundary_edges {
        let start = topo.edges[e as usize][0];
        if seen[start as usize] {
            continue;
        }
        let mut lp = Vec::new();
        let mut v = start;
        while v != u32::MAX && !seen[v as usize] {
            seen[v as usize] = true;
            lp.push(v);
            v = next[v as usize];
        }
        if v != start {
            return None;
        }
        loops.push(lp);
    }
    Some(loops)
}

/// `mesh` with its boundary loops of at most `max_edges` edges closed (see
/// the module docs). Input vertex and face ids are kept. When the loops are
/// ambiguous ([`boundary_loops`]: a non-manifold mesh, holes meeting at a
/// vertex) it is returned unchanged with no loop counted.
pub fn fill_holes(mesh: &Mesh, topo: &Topology, max_edges: usize) -> (Mesh, Filled) {
    let mut out = mesh.clone();
    let mut report = Filled::default();
    let Some(loops) = boundary_loops(mesh, topo) else {
        return (out, report);
    };
    for lp in loops {
        if lp.len() > max_edges || lp.len() < 3 {
            report.left += 1;
            continue;
        }
        // lp[i] → lp[i+1] is the hole's direction: a new face traverses
        // lp[i] → lp[i+1] too (the face beside it traverses lp[i+1] → lp[i]).
        // A triangle hole whose three vertices already make a face (a
        // pillow) gets the fan instead: one face would duplicate it.
        let exists = lp.len() == 3
            && topo.vf[topo.vf_start[lp[0] as usize] as usize
                ..topo.vf_start[lp[0] as usize + 1] as usize]
                .iter()
                .any(|&f| {
                    let t = mesh.triangles[f as usize];
                    t.contains(&lp[1]) && t.contains(&lp[2])
                });
        if lp.len() == 3 && !exists {
            out.triangles.push([lp[0], lp[1], lp[2]]);
            report.faces_added += 1;
        } else {
            let c = lp.iter().map(|&v| mesh.positions[v as usize]).sum::<Vec3>() / lp.len() as f64;
            let ci = out.positions.len() as u32;
            out.positions.push(c);
            report.vertices_added += 1;
            for i in 0..lp.len() {
                out.triangles.push([lp[i], lp[(i + 1) % lp.len()], ci]);
                report.faces_added += 1;
            }
        }
        report.holes += 1;
    }
    out.face_origin.resize(out.triangles.len(), u32::MAX);
    (out, report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    fn without_faces_at(m: &Mesh, v: u32) -> Mesh {
        let mut m = m.clone();
        let keep: Vec<usize> = (0..m.n_faces())
            .filter(|&f| !m.triangles[f].contains(&v))
            .collect();
        m.triangles = keep.iter().map(|&f| m.triangles[f]).collect();
        m.face_origin = keep.iter().map(|&f| m.face_origin[f]).collect();
        m
    }

    #[test]
    fn holes_close_consistently_and_long_ones_stay() {
        let s = shapes::icosphere(1.0, 2);
        // One vertex's fan removed (a hole of 5 or 6 edges) and one face
        // (a triangle hole).
        let mut m = without_faces_at(&s, 0);
        m.triangles.remove(100);
        m.face_origin.remove(100);
        let t = Topology::new(&m);
        assert_eq!(
            t.boundary_edges.len(),
            3 + Topology::new(&without_faces_at(&s, 0)).boundary_edges.len()
        );
        let (f, r) = fill_holes(&m, &t, 8);
        assert_eq!((r.holes, r.left, r.vertices_added), (2, 0, 1));
        let tf = Topology::new(&f);
        assert!(tf.boundary_edges.is_empty() && tf.inconsistent_edges.is_empty());
        assert_eq!(tf.genus(&f), Some(0));
        assert_eq!(&f.triangles[..m.n_faces()], &m.triangles[..]);
        assert!(f.face_origin[m.n_faces()..].iter().all(|&o| o == u32::MAX));
        // Only the triangle hole at max_edges 3.
        let (g, r) = fill_holes(&m, &t, 3);
        assert_eq!(
            (r.holes, r.left, r.vertices_added, r.faces_added),
            (1, 1, 0, 1)
        );
        assert!(!Topology::new(&g).boundary_edges.is_empty());
        // Two triangle holes meeting at one vertex: ambiguous, left alone.
        let v = 0u32;
        let around: Vec<usize> = (0..s.n_faces())
            .filter(|&f| s.triangles[f].contains(&v))
            .collect();
        let (f0, t0) = (around[0], s.triangles[around[0]]);
        let f1 = *around
            .iter()
            .find(|&&f| {
                let t = s.triangles[f];
                t.iter().filter(|&&x| t0.contains(&x)).count() == 1
            })
            .unwrap();
        let mut pinched = s.clone();
        for f in [f0.max(f1), f0.min(f1)] {
            pinched.triangles.remove(f);
            pinched.face_origin.remove(f);
        }
        let tp = Topology::new(&pinched);
        assert!(boundary_loops(&pinched, &tp).is_none());
        let (same, r) = fill_holes(&pinched, &tp, 8);
        assert_eq!((same, r), (pinched, Filled::default()));
        // A closed mesh is returned as it is.
        let (same, r) = fill_holes(&s, &Topology::new(&s), 8);
        assert_eq!((same, r), (s, Filled::default()));
    }
}
