//! Flat face records with twins: the walking structure of the slice walker.
//! A step is a chain of dependent loads (face → twin → vertex), so each face
//! keeps its corners and its three twins (`neighbour face << 2 | slot`) in one
//! 24-byte record.

use crate::mesh::{Mesh, Topology, Vec3, NONE};

#[derive(Clone, Copy, Debug)]
pub(crate) struct FaceRec {
    /// Corners, counter-clockwise.
    pub v: [u32; 3],
    /// Twin of side `i` (corner `i` → `i+1`): `g << 2 | slot in g`, or [`NONE`].
    pub adj: [u32; 3],
}

/// What the walker needs of a mesh, built once per MSP run.
pub struct SliceSurface<'a> {
    pub(crate) pos: &'a [Vec3],
    pub(crate) faces: Vec<FaceRec>,
    pub(crate) topo: &'a Topology,
}

impl<'a> SliceSurface<'a> {
    pub fn new(mesh: &'a Mesh, topo: &'a Topology) -> Self {
        let faces = mesh
            .triangles
            .iter()
            .enumerate()
            .map(|(f, t)| {
                let mut adj = [NONE; 3];
                for (s, a) in adj.iter_mut().enumerate() {
                    let g = topo.face_neighbors[f][s];
                    if g == NONE {
                        continue;
                    }
                    let (u, w) = (t[s], t[(s + 1) % 3]);
                    let tg = mesh.triangles[g as usize];
                    let slot = (0..3)
                        .find(|&k| {
                            let (x, y) = (tg[k], tg[(k + 1) % 3]);
                            (x == u && y == w) || (x == w && y == u)
                        })
                        .expect("twin shares the edge");
                    *a = g << 2 | slot as u32;
                }
                FaceRec { v: *t, adj }
            })
            .collect();
        SliceSurface {
            pos: &mesh.positions,
            faces,
            topo,
        }
    }

    pub fn n_faces(&self) -> usize {
        self.faces.len()
    }
}
