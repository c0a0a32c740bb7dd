//! Welding open seams: boundary edges that lie at the same place are zipped
//! together.
//!
//! Exporters often repeat vertices per face, or along UV seams and hard
//! edges, so the surface arrives as patches whose boundaries run along the
//! seams: the MSP then reads every slice crossing a seam as open, the
//! skeleton refuses the mesh, and filling those "holes" would patch the
//! seams. Welding restores the connectivity.
//!
//! Only boundary edges are welded, and only to one another: boundary
//! vertices are grouped by position (exactly equal for tolerance 0, else
//! each joins the first group whose first vertex is within the tolerance),
//! and two or more boundary edges whose ends fall in the same two groups have
//! their ends merged. Unlike a plain merge by distance (Blender's, MeshLab's
//! Merge Close Vertices), vertices that merely coincide — two sheets touching
//! at a point, the copies [`split_non_manifold`](super::split_non_manifold)
//! made, a surface pinched at a vertex — stay apart, so welding after a split
//! does not undo it, and welding a welded mesh changes nothing.
//!
//! Kept vertices stay in input order (a merged group keeps its lowest
//! vertex). A face that loses a corner or its area is dropped, and so is a
//! face whose three vertices an earlier face already has; the others keep
//! their order, corners and `face_origin`.

use super::{Mesh, Topology};
use std::collections::{HashMap, HashSet};

/// What [`weld`] did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Welded {
    /// The output vertex of every input vertex.
    pub welded_to: Vec<u32>,
    /// The input vertex each output vertex is (the lowest of its group).
    pub kept_vertices: Vec<u32>,
    /// The input face each output face is.
    pub kept_faces: Vec<u32>,
    /// Input vertices merged into another one.
    pub merged: usize,
    /// Faces dropped because two of their corners merged (or the weld left
    /// them without area).
    pub collapsed_faces: usize,
    /// Faces dropped because an earlier face has the same three vertices.
    pub repeated_faces: usize,
}

/// The grid cell of `p` for cells of size `h` (`h = 0`: the exact bits, with
/// −0 read as 0).
fn cell(p: [f64; 3], h: f64) -> [i64; 3] {
    if h == 0.0 {
        p.map(|c| if c == 0.0 { 0 } else { c.to_bits() as i64 })
    } else {
        p.map(|c| (c / h).floor() as i64)
    }
}

fn root(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        parent[x as usize] = parent[parent[x as usize] as usize];
        x = parent[x as usize];
    }
    x
}

/// Position groups of the boundary vertices: `group[v]` for each vertex on a
/// boundary edge (`u32::MAX` elsewhere).
fn boundary_groups(mesh: &Mesh, topo: &Topology, h: f64) -> Vec<u32> {
    let mut group = vec![u32::MAX; mesh.n_vertices()];
    let mut on_boundary = vec![false; mesh.n_vertices()];
    for &e in &topo.boundary_edges {
        for v in topo.edges[e as usize] {
            on_boundary[v as usize] = true;
        }
    }
    // Group id = its first vertex; the grid holds the groups' first vertices.
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    for v in (0..mesh.n_vertices()).filter(|&v| on_boundary[v]) {
        let p = mesh.positions[v];
        let c = cell(p.to_array(), h);
        let mut found: Option<u32> = None;
        if h == 0.0 {
            found = grid.get(&c).map(|g| g[0]);
        } else {
            // The lowest group within reach, over the 27 cells around.
            for d in 0..27 {
                let k = [c[0] + d % 3 - 1, c[1] + d / 3 % 3 - 1, c[2] + d / 9 - 1];
                for &g in grid.get(&k).map_or(&[][..], |g| g.as_slice()) {
                    if (mesh.positions[g as usize] - p).length() <= h && found.is_none_or(|f| g < f)
                    {
                        found = Some(g);
                    }
                }
            }
        }
        group[v] = found.unwrap_or_else(|| {
            grid.entry(c).or_default().push(v as u32);
            v as u32
        });
    }
    group
}

/// `mesh` with its open seams welded (see the module docs). `tolerance` is a
/// distance in mesh units, `0` welds boundary edges at exactly the same
/// place only; `None` for a negative or non-finite one.
pub fn weld(mesh: &Mesh, topo: &Topology, tolerance: f64) -> Option<(Mesh, Welded)> {
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        return None;
    }
    let nv = mesh.n_vertices();
    let group = boundary_groups(mesh, topo, tolerance);
    // Boundary edges by the (unordered) pair of groups of their ends; the
    // ends of edges sharing a pair merge, end with end of the same group.
    let mut by_pair: HashMap<(u32, u32), Vec<[u32; 2]>> = HashMap::new();
    for &e in &topo.boundary_edges {
        let [a, b] = topo.edges[e as usize];
        let (ga, gb) = (group[a as usize], group[b as usize]);
        if ga == gb {
            continue; // an edge shorter than the tolerance: nothing to zip
        }
        let key = (ga.min(gb), ga.max(gb));
        let ends = if ga < gb { [a, b] } else { [b, a] };
        by_pair.entry(key).or_default().push(ends);
    }
    let mut parent: Vec<u32> = (0..nv as u32).collect();
    // Any order: a group's root is always its lowest vertex.
    for edges in by_pair.values().filter(|v| v.len() > 1) {
        for e in &edges[1..] {
            for k in 0..2 {
                let (x, y) = (root(&mut parent, edges[0][k]), root(&mut parent, e[k]));
                // The lower vertex stays the root: a group keeps its lowest vertex.
                if x != y {
                    parent[x.max(y) as usize] = x.min(y);
                }
            }
        }
    }
    let mut welded_to = vec![0u32; nv];
    let mut kept_vertices = Vec::new();
    let mut positions = Vec::new();
    for v in 0..nv {
        let r = root(&mut parent, v as u32) as usize;
        if r == v {
            welded_to[v] = kept_vertices.len() as u32;
            kept_vertices.push(v as u32);
            positions.push(mesh.positions[v]);
        } else {
            welded_to[v] = welded_to[r]; // r < v: already numbered
        }
    }
    let merged = nv - positions.len();
    let mut triangles = Vec::with_capacity(mesh.n_faces());
    let mut face_origin = Vec::with_capacity(mesh.n_faces());
    let mut kept_faces = Vec::with_capacity(mesh.n_faces());
    let mut seen: HashSet<[u32; 3]> = HashSet::with_capacity(mesh.n_faces());
    let (mut collapsed_faces, mut repeated_faces) = (0, 0);
    // Zero area as the mesh builder has it (relative to the bounding box).
    let eps = super::geometry::zero_area_cross2(&positions);
    for (f, t) in mesh.triangles.iter().enumerate() {
        let w = t.map(|v| welded_to[v as usize]);
        if w[0] == w[1]
            || w[1] == w[2]
            || w[0] == w[2]
            || !super::geometry::has_area(w.map(|v| positions[v as usize]), eps)
        {
            collapsed_faces += 1;
            continue;
        }
        let mut key = w;
        key.sort_unstable();
        if !seen.insert(key) {
            repeated_faces += 1;
            continue;
        }
        triangles.push(w);
        kept_faces.push(f as u32);
        face_origin.push(mesh.face_origin.get(f).copied().unwrap_or(f as u32));
    }
    Some((
        Mesh {
            positions,
            triangles,
            face_origin,
        },
        Welded {
            welded_to,
            kept_vertices,
            kept_faces,
            merged,
            collapsed_faces,
            repeated_faces,
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{shapes, Topology};

    /// Every face with its own three vertices (a triangle soup).
    fn soup(m: &Mesh) -> Mesh {
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for t in &m.triangles {
            let base = positions.len() as u32;
            positions.extend(t.map(|v| m.positions[v as usize]));
            triangles.push([base, base + 1, base + 2]);
        }
        Mesh {
            positions,
            face_origin: (0..triangles.len() as u32).collect(),
            triangles,
        }
    }

    fn weld0(m: &Mesh, tol: f64) -> (Mesh, Welded) {
        weld(m, &Topology::new(m), tol).unwrap()
    }

    #[test]
    fn a_soup_welds_back_into_the_sphere() {
        let sphere = shapes::icosphere(1.0, 3);
        let s = soup(&sphere);
        assert!(!Topology::new(&s).boundary_edges.is_empty());
        for tol in [0.0, 1e-9] {
            let (w, r) = weld0(&s, tol);
            assert_eq!(w.n_vertices(), sphere.n_vertices(), "tolerance {tol}");
            assert_eq!(r.merged, s.n_vertices() - sphere.n_vertices());
            assert_eq!((r.collapsed_faces, r.repeated_faces), (0, 0));
            // The same triangles as the sphere's, vertex by position.
            for (a, b) in w.triangles.iter().zip(&sphere.triangles) {
                assert_eq!(
                    a.map(|v| w.positions[v as usize]),
                    b.map(|v| sphere.positions[v as usize])
                );
            }
            let topo = Topology::new(&w);
            assert!(topo.is_closed_manifold());
            assert_eq!(topo.genus(&w), Some(0));
            // Welding again changes nothing; so does welding a closed mesh.
            let (again, r) = weld0(&w, tol);
            assert_eq!((again.triangles, r.merged), (w.triangles.clone(), 0));
        }
        let (same, r) = weld0(&sphere, 0.6);
        assert_eq!((same.triangles, r.merged), (sphere.triangles, 0));
    }

    #[test]
    fn vertices_that_only_touch_stay_apart() {
        // Two tetrahedra sharing a vertex, split apart: the copy coincides
        // with its original but no boundary edge does — nothing is welded.
        let p = [[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]];
        let q = p.map(|c| c.map(|x: f64| -x));
        let mut positions: Vec<crate::mesh::Vec3> = p.iter().chain(&q).map(|&c| c.into()).collect();
        positions[4] = positions[0]; // the copy
        let t = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        let triangles: Vec<[u32; 3]> = t
            .iter()
            .copied()
            .chain(t.iter().map(|f| f.map(|v| v + 4)))
            .collect();
        let m = Mesh {
            positions,
            face_origin: (0..8).collect(),
            triangles,
        };
        let (w, r) = weld0(&m, 0.0);
        assert_eq!((w.n_vertices(), r.merged), (8, 0));
        // Two open patches touching at one corner: neither.
        let mut open = m.clone();
        open.triangles
            .retain(|t| !t.contains(&3) && !t.contains(&7));
        let (w, r) = weld0(&open, 0.0);
        assert_eq!((w.n_vertices(), r.merged), (8, 0));
    }

    #[test]
    fn a_tolerance_merges_near_vertices_and_drops_what_collapses() {
        let sphere = shapes::icosphere(1.0, 2);
        let mut s = soup(&sphere);
        // Move every corner by its own amount below 2e-7: exact welding keeps the soup.
        let n = s.n_vertices() as f64;
        for (i, p) in s.positions.iter_mut().enumerate() {
            p.x += 1e-7 * (1.0 + i as f64 / n);
        }
        let (exact, r) = weld0(&s, 0.0);
        assert_eq!((exact.n_vertices(), r.merged), (s.n_vertices(), 0));
        let (near, _) = weld0(&s, 1e-6);
        assert_eq!(near.n_vertices(), sphere.n_vertices());
        assert!(Topology::new(&near).is_closed_manifold());
        // An absurd tolerance (twice the edge length): whatever merges, no
        // face keeps a repeated corner and every face is accounted for.
        let (coarse, r) = weld0(&s, 0.6);
        assert!(coarse.n_vertices() <= s.n_vertices());
        assert_eq!(
            coarse.n_faces() + r.collapsed_faces + r.repeated_faces,
            sphere.n_faces()
        );
        for t in &coarse.triangles {
            assert!(t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
        }
        let topo = Topology::new(&sphere);
        assert!(weld(&sphere, &topo, -1.0).is_none() && weld(&sphere, &topo, f64::NAN).is_none());
    }
}
