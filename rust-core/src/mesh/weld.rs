//! Welding: vertices at one position (or within a distance of each other)
//! become one vertex.
//!
//! Exporters often repeat a vertex per face, or along UV seams and hard
//! edges, so the surface arrives as patches whose boundaries run along the
//! seams: the MSP then reads every slice crossing a seam as open, the
//! skeleton refuses the mesh, and filling those "holes" would patch the
//! seams. Welding restores the connectivity (what Blender calls Merge by
//! Distance and MeshLab Merge Close Vertices).
//!
//! Vertices are visited in index order; each joins the first kept vertex
//! within `tolerance` of it (exactly the same position for 0), else it is
//! kept. Kept vertices stay in input order. A face that loses a corner (two
//! of its corners merged) is dropped, and so is a face whose three vertices
//! an earlier face already has; the others keep their order, corners and
//! `face_origin`.

use super::Mesh;
use std::collections::HashMap;

/// What [`weld`] did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Welded {
    /// The output vertex of every input vertex.
    pub welded_to: Vec<u32>,
    /// The input vertex each output vertex is (the first at its place).
    pub kept_vertices: Vec<u32>,
    /// The input face each output face is.
    pub kept_faces: Vec<u32>,
    /// Input vertices merged into another one.
    pub merged: usize,
    /// Faces dropped because two of their corners merged.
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

/// `mesh` with its vertices within `tolerance` of each other welded (see
/// the module docs). `tolerance` is a distance in mesh units, `0` welds
/// exactly coincident vertices only; `None` for a negative or non-finite one.
pub fn weld(mesh: &Mesh, tolerance: f64) -> Option<(Mesh, Welded)> {
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        return None;
    }
    let h = tolerance;
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::with_capacity(mesh.n_vertices());
    let mut welded_to = Vec::with_capacity(mesh.n_vertices());
    let mut positions: Vec<super::Vec3> = Vec::new();
    let mut kept_vertices = Vec::new();
    for (i, p) in mesh.positions.iter().enumerate() {
        let c = cell(p.to_array(), h);
        let mut found: Option<u32> = None;
        if h == 0.0 {
            found = grid.get(&c).map(|v| v[0]);
        } else {
            // The lowest kept vertex within reach, over the 27 cells around.
            for d in 0..27 {
                let k = [c[0] + d % 3 - 1, c[1] + d / 3 % 3 - 1, c[2] + d / 9 - 1];
                for &o in grid.get(&k).map_or(&[][..], |v| v.as_slice()) {
                    if (positions[o as usize] - *p).length() <= h && found.is_none_or(|f| o < f) {
                        found = Some(o);
                    }
                }
            }
        }
        let out = found.unwrap_or_else(|| {
            let o = positions.len() as u32;
            positions.push(*p);
            kept_vertices.push(i as u32);
            grid.entry(c).or_default().push(o);
            o
        });
        welded_to.push(out);
    }
    let merged = mesh.n_vertices() - positions.len();
    let mut triangles = Vec::with_capacity(mesh.n_faces());
    let mut face_origin = Vec::with_capacity(mesh.n_faces());
    let mut kept_faces = Vec::with_capacity(mesh.n_faces());
    let mut seen: HashMap<[u32; 3], ()> = HashMap::with_capacity(mesh.n_faces());
    let (mut collapsed_faces, mut repeated_faces) = (0, 0);
    for (f, t) in mesh.triangles.iter().enumerate() {
        let w = t.map(|v| welded_to[v as usize]);
        if w[0] == w[1] || w[1] == w[2] || w[0] == w[2] {
            collapsed_faces += 1;
            continue;
        }
        let mut key = w;
        key.sort_unstable();
        if seen.insert(key, ()).is_some() {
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

    #[test]
    fn a_soup_welds_back_into_the_sphere() {
        let sphere = shapes::icosphere(1.0, 3);
        let s = soup(&sphere);
        assert!(!Topology::new(&s).boundary_edges.is_empty());
        for tol in [0.0, 1e-9] {
            let (w, r) = weld(&s, tol).unwrap();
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
        }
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
        let (exact, r) = weld(&s, 0.0).unwrap();
        assert_eq!((exact.n_vertices(), r.merged), (s.n_vertices(), 0));
        let (near, _) = weld(&s, 1e-6).unwrap();
        assert_eq!(near.n_vertices(), sphere.n_vertices());
        // A tolerance of an edge length collapses faces.
        let (coarse, r) = weld(&sphere, 0.6).unwrap();
        assert!(coarse.n_vertices() < sphere.n_vertices() && r.collapsed_faces > 0);
        assert_eq!(
            coarse.n_faces() + r.collapsed_faces + r.repeated_faces,
            sphere.n_faces()
        );
        for t in &coarse.triangles {
            assert!(t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
        }
        assert!(weld(&sphere, -1.0).is_none() && weld(&sphere, f64::NAN).is_none());
    }
}
