//! Consistent orientation: faces flipped so that every interior edge is
//! traversed once in each direction, each component turned the way most of
//! its faces had it or, on request, each closed one facing outward.
//!
//! Scanned and hand-modelled meshes often carry a few flipped triangles
//! (the TOSCA horse5 has 36 such edges); the skeleton needs the solid's
//! inside, and hosts show flipped faces dark. Blender's "Recalculate
//! Outside" and MeshLab's "Re-Orient all faces coherently" do the same.

use super::{geometry, Mesh, MeshError, Topology, NONE};

/// What [`orient`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Orientation {
    /// Faces whose corner order was reversed.
    pub flipped_faces: usize,
    /// Components turned against the orientation most of their faces had
    /// (closed ones facing inward, with [`Sense::Outward`]).
    pub inverted_components: usize,
}

/// Which way [`orient`] turns a component once its faces agree.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sense {
    /// The orientation most of its faces had (ties: its first face's). A
    /// consistent component is left as it is — an inner shell facing
    /// inward stays so. What the algorithms use.
    Majority,
    /// A closed component faces outward (positive signed volume), an open
    /// one as [`Sense::Majority`]. What `slicekit convert --orient` does.
    Outward,
}

/// `mesh` with its faces oriented consistently within each edge-connected
/// component, each component turned as `sense` says. Vertex and face ids are
/// unchanged; a flipped face `[a, b, c]` becomes `[a, c, b]`.
///
/// Errors: non-manifold edges (a face has no single neighbour to agree
/// with), or a non-orientable component (a Möbius-like strip).
pub fn orient(
    mesh: &Mesh,
    topo: &Topology,
    sense: Sense,
) -> Result<(Mesh, Orientation), MeshError> {
    topo.require_manifold()?;
    let nf = mesh.n_faces();
    // flip[f]: reverse face f. Faces are visited component by component,
    // breadth first from the lowest face id.
    let mut flip = vec![false; nf];
    let mut seen = vec![false; nf];
    let mut queue = Vec::new();
    let mut report = Orientation::default();
    for seed in 0..nf {
        if seen[seed] {
            continue;
        }
        seen[seed] = true;
        queue.clear();
        queue.push(seed as u32);
        let mut head = 0;
        let (mut closed, mut kept) = (true, 0usize);
        while head < queue.len() {
            let f = queue[head] as usize;
            head += 1;
            if !flip[f] {
                kept += 1;
            }
            let t = mesh.triangles[f];
            for (side, &g) in topo.face_neighbors[f].iter().enumerate() {
                if g == NONE {
                    closed = false;
                    continue;
                }
                // Side `side` runs a → b; the neighbour traverses it the
                // same way when it too has a followed by b.
                let (a, b) = (t[side], t[(side + 1) % 3]);
                let u = mesh.triangles[g as usize];
                let same = (0..3).any(|i| u[i] == a && u[(i + 1) % 3] == b);
                let want = flip[f] ^ same;
                if !seen[g as usize] {
                    seen[g as usize] = true;
                    flip[g as usize] = want;
                    queue.push(g);
                } else if flip[g as usize] != want {
                    return Err(MeshError::NonOrientable {
                        component: topo.face_component[f],
                        face: g,
                    });
                }
            }
        }
        // The component's faces are `queue`; choose its global sense.
        let minority = 2 * kept < queue.len();
        let invert = if closed && sense == Sense::Outward {
            let (lo, hi) = geometry::bounds(&mesh.positions);
            let about = (lo + hi) * 0.5;
            let volume: f64 = queue
                .iter()
                .map(|&f| {
                    let v = geometry::face_volume6(mesh, f as usize, about);
                    if flip[f as usize] {
                        -v
                    } else {
                        v
                    }
                })
                .sum();
            volume < 0.0
        } else {
            minority
        };
        if invert && !minority {
            report.inverted_components += 1;
        }
        if invert {
            for &f in &queue {
                flip[f as usize] = !flip[f as usize];
            }
        }
    }
    let mut out = mesh.clone();
    for (t, &fl) in out.triangles.iter_mut().zip(&flip) {
        if fl {
            t.swap(1, 2);
            report.flipped_faces += 1;
        }
    }
    Ok((out, report))
}

/// An oriented copy of `mesh` and its topology when some of its edges are
/// traversed twice the same way and [`orient`] ([`Sense::Majority`]) can
/// mend that; `None` when
/// the mesh is consistent already or cannot be oriented (non-manifold,
/// one-sided — the caller's own checks then speak). For the algorithms that
/// read face or vertex normals (MSP planes, SDF rays, dihedral angles, the
/// skeleton's solid): results are per vertex and per face, whose ids
/// orientation does not change.
///
/// ```ignore
/// let fixed = orient::if_inconsistent(mesh, topo);
/// let (mesh, topo) = fixed.as_ref().map_or((mesh, topo), |(m, t)| (m, t));
/// ```
pub fn if_inconsistent(mesh: &Mesh, topo: &Topology) -> Option<(Mesh, Topology)> {
    if topo.inconsistent_edges.is_empty() {
        return None;
    }
    let (m, _) = orient(mesh, topo, Sense::Majority).ok()?;
    let t = Topology::new(&m);
    Some((m, t))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;
    use geometry::signed_volume;

    fn flipped(m: &Mesh, faces: impl IntoIterator<Item = usize>) -> Mesh {
        let mut m = m.clone();
        for f in faces {
            m.triangles[f].swap(1, 2);
        }
        m
    }

    #[test]
    fn flipped_faces_are_turned_back_and_the_solid_faces_outward() {
        let m = shapes::torus(3.0, 1.0, 24, 12);
        let v = signed_volume(&m);
        assert!(v > 0.0);
        // A few faces flipped, then every face flipped (inside out).
        for bad in [
            flipped(&m, [0, 5, 77, 300]),
            flipped(&m, 0..m.n_faces()),
            flipped(&m, (0..m.n_faces()).filter(|f| f % 3 != 0)),
        ] {
            let topo = Topology::new(&bad);
            assert!(!topo.inconsistent_edges.is_empty() || signed_volume(&bad) < 0.0);
            let (fixed, r) = orient(&bad, &topo, Sense::Outward).unwrap();
            assert_eq!(fixed, m, "{r:?}");
            assert!(Topology::new(&fixed).inconsistent_edges.is_empty());
        }
        // By majority: a few flipped faces are turned back, an inside-out
        // torus stays inside out, and so does one with two thirds flipped.
        let inside_out = flipped(&m, 0..m.n_faces());
        for (bad, want) in [
            (flipped(&m, [0, 5, 77, 300]), &m),
            (inside_out.clone(), &inside_out),
            (
                flipped(&m, (0..m.n_faces()).filter(|f| f % 3 != 0)),
                &inside_out,
            ),
        ] {
            let (fixed, r) = orient(&bad, &Topology::new(&bad), Sense::Majority).unwrap();
            assert_eq!(&fixed, want, "{r:?}");
            assert_eq!(r.inverted_components, 0);
        }
        // A good mesh is returned unchanged.
        for sense in [Sense::Majority, Sense::Outward] {
            let (same, r) = orient(&m, &Topology::new(&m), sense).unwrap();
            assert_eq!((same, r), (m.clone(), Orientation::default()));
        }
    }

    #[test]
    fn a_moebius_strip_is_refused() {
        let m = shapes::moebius(8);
        let topo = Topology::new(&m);
        assert!(matches!(
            orient(&m, &topo, Sense::Majority),
            Err(MeshError::NonOrientable { .. })
        ));
    }
}
