//! Slice-plane frames (METHOD.md §1): plane `i` through `p` has normal
//! `n_i = cos θ_i·t1 + sin θ_i·t2`, `θ_i = iπ/k`, so it contains the vertex
//! normal. `t1` comes from the mesh, never from world axes (rotation
//! invariance), and not along an edge (a neighbour exactly in a plane would
//! make its side rounding noise): it is the direction from `p` to the midpoint
//! of the edge opposite `p` in `p`'s first incident face, projected onto the
//! tangent plane.

use crate::mesh::{Mesh, Topology, Vec3};

/// Tangent frame `(n, t1, t2)` at vertex `v`, or `None` for an unreferenced
/// vertex or a degenerate normal.
pub fn tangent_frame(
    mesh: &Mesh,
    topo: &Topology,
    normal: Vec3,
    v: usize,
) -> Option<(Vec3, Vec3, Vec3)> {
    let f = *topo.vertex_faces(v).first()? as usize;
    if normal == Vec3::ZERO {
        return None;
    }
    let t = mesh.triangles[f];
    let i = t.iter().position(|&x| x as usize == v)?;
    let p = mesh.positions[v];
    let m =
        0.5 * (mesh.positions[t[(i + 1) % 3] as usize] + mesh.positions[t[(i + 2) % 3] as usize]);
    let d = m - p;
    let t1 = (d - normal * d.dot(normal))
        .try_normalize()
        .unwrap_or_else(|| normal.any_orthonormal_vector());
    let t2 = normal.cross(t1);
    Some((normal, t1, t2))
}

/// Normal of slice plane `i` of `k` in the frame `(t1, t2)`.
#[inline]
pub fn plane_normal(t1: Vec3, t2: Vec3, i: usize, k: usize) -> Vec3 {
    let theta = i as f64 * std::f64::consts::PI / k as f64;
    let (s, c) = theta.sin_cos();
    c * t1 + s * t2
}
