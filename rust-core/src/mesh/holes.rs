//! Hole filling: a boundary loop of at most `max_edges` edges is closed,
//! by one of two patches ([`Patch`]):
//! - [`Patch::Refined`] (the default of [`FillParams`]): the loop triangulated
//!   to continue the surface around it, refined to the edge lengths there
//!   and faired ([`patch`], after Liepa 2003);
//! - [`Patch::Fan`]: a triangle hole by one face, a longer one by a fan
//!   around a new vertex at the loop's centroid (what [`fill_holes`] does).
//!
//! The new faces traverse the loop's edges against the faces beside them,
//! so orientation stays consistent. Meant for the holes of scans and
//! repaired meshes (the TOSCA cats' two 38-edge eye holes, the triangles a
//! non-manifold split leaves), not for open surfaces: [`FillParams`] leaves
//! every hole open when the patches would be more than
//! `max_area_fraction` of the surface (a grid, a half shell, a soup).

use super::{patch, Mesh, Topology, Vec3};

/// How a hole is patched.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Patch {
    /// A fan around the loop's centroid (one face for a triangle hole).
    Fan,
    /// Minimum-dihedral triangulation, refined to the surrounding edge
    /// length, faired; a fan when that fails (a loop longer than
    /// [`patch::MAX_TRIANGULATED`], or one that only closes by reusing an
    /// edge of the mesh or with a zero-area face).
    #[default]
    Refined,
}

/// Parameters of [`fill_holes_with`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FillParams {
    /// Close loops of at most this many edges (default 64; 0 = none).
    pub max_edges: usize,
    /// The patch (default [`Patch::Refined`]).
    pub patch: Patch,
    /// Leave every hole open when the patches would be more than this
    /// fraction of the filled surface's area (default 0.25; ≥ 1 = no limit,
    /// the patches being at most the whole surface): patches that big make
    /// flat or doubled volumes, not a mended surface.
    pub max_area_fraction: f64,
}

impl Default for FillParams {
    fn default() -> Self {
        FillParams {
            max_edges: 64,
            patch: Patch::Refined,
            max_area_fraction: 0.25,
        }
    }
}

/// What [`fill_holes_with`] (or [`fill_holes`]) did.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Filled {
    /// Boundary loops closed.
    pub holes: usize,
    /// Boundary loops left open (longer than `max_edges`; with no patch of
    /// faces of non-zero area — a crack whose corners lie in a line; or all
    /// of them when `too_large`).
    pub left: usize,
    /// Faces appended (after the input's; their `face_origin` is
    /// `u32::MAX`, no input polygon).
    pub faces_added: usize,
    /// Vertices appended (after the input's): fan centres, refined patches' insides.
    pub vertices_added: usize,
    /// The patches' share of the filled surface's area (also when they were
    /// left out for `too_large`).
    pub patch_area_fraction: f64,
    /// The patches were over [`FillParams::max_area_fraction`]: nothing was
    /// filled.
    pub too_large: bool,
    /// The boundary is not a set of separate loops ([`boundary_loops`]: a
    /// non-manifold mesh, holes meeting at a vertex): nothing was filled —
    /// split the mesh first.
    pub ambiguous: bool,
}

/// The boundary loops, each as its vertices in the hole's direction (against
/// the faces beside it: a face's boundary side `a → b` is the loop's
/// `b → a`; where those faces are flipped against each other, the direction
/// most of them give — the orientation repair then turns the rest). `None`
/// when they are ambiguous: a non-manifold mesh, or two holes meeting at a
/// vertex.
pub fn boundary_loops(mesh: &Mesh, topo: &Topology) -> Option<Vec<Vec<u32>>> {
    if !topo.is_manifold() {
        return None;
    }
    let nv = mesh.n_vertices();
    // Each boundary vertex's two neighbours along the boundary, and the hole
    // direction of each boundary edge.
    let mut nb = vec![[u32::MAX; 2]; nv];
    let mut hole_dir = rustc_hash::FxHashSet::default();
    for &e in &topo.boundary_edges {
        let f = topo.ef[topo.ef_start[e as usize] as usize] as usize;
        let side = (0..3).find(|&i| topo.face_edges[f][i] == e)?;
        let t = mesh.triangles[f];
        let (a, b) = (t[side], t[(side + 1) % 3]);
        hole_dir.insert((b, a));
        for (x, y) in [(a, b), (b, a)] {
            let slot = nb[x as usize].iter().position(|&z| z == u32::MAX)?; // two holes meet at x
            nb[x as usize][slot] = y;
        }
    }
    let mut seen = vec![false; nv];
    let mut loops = Vec::new();
    for &e in &topo.boundary_edges {
        let start = topo.edges[e as usize][0];
        if seen[start as usize] {
            continue;
        }
        let mut lp = vec![start];
        seen[start as usize] = true;
        let (mut prev, mut v) = (start, nb[start as usize][0]);
        while v != start {
            if v == u32::MAX || seen[v as usize] {
                return None;
            }
            seen[v as usize] = true;
            lp.push(v);
            let [x, y] = nb[v as usize];
            (prev, v) = (v, if x == prev { y } else { x });
        }
        let n = lp.len();
        let votes: i64 = (0..n)
            .map(|i| {
                let (u, w) = (lp[i], lp[(i + 1) % n]);
                i64::from(hole_dir.contains(&(u, w))) - i64::from(hole_dir.contains(&(w, u)))
            })
            .sum();
        if votes < 0 {
            lp[1..].reverse();
        }
        loops.push(lp);
    }
    Some(loops)
}

/// `mesh` with its boundary loops of at most `max_edges` edges closed by
/// fans, whatever their area: [`fill_holes_with`] with [`Patch::Fan`] and no
/// area limit (the C ABI's `sk_mesh_fill_holes`).
pub fn fill_holes(mesh: &Mesh, topo: &Topology, max_edges: usize) -> (Mesh, Filled) {
    fill_holes_with(
        mesh,
        topo,
        &FillParams {
            max_edges,
            patch: Patch::Fan,
            max_area_fraction: f64::INFINITY,
        },
    )
}

/// `mesh` with its boundary loops of at most `params.max_edges` edges closed
/// (see the module docs). Input vertex and face ids are kept; new vertices
/// and faces are appended (the faces' `face_origin` is `u32::MAX`). When the
/// loops are ambiguous ([`boundary_loops`]: a non-manifold mesh, holes
/// meeting at a vertex) it is returned unchanged with no loop counted and
/// `ambiguous` set (unless it has no boundary); when the patches are too
/// large, unchanged with every loop `left`.
pub fn fill_holes_with(mesh: &Mesh, topo: &Topology, params: &FillParams) -> (Mesh, Filled) {
    let mut out = mesh.clone();
    let mut report = Filled::default();
    let Some(loops) = boundary_loops(mesh, topo) else {
        report.ambiguous = !topo.boundary_edges.is_empty();
        return (out, report);
    };
    // The mesh's zero-area rule (`build`), for the refined patches' faces.
    let min_cross2 = super::geometry::zero_area_cross2(&mesh.positions);
    let n_loops = loops.len();
    for lp in loops {
        if lp.len() > params.max_edges || lp.len() < 3 {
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
        let first_new = out.positions.len() as u32;
        let refined = (params.patch == Patch::Refined && !exists)
            .then(|| patch::refined(mesh, topo, &lp, first_new, min_cross2))
            .flatten();
        let at = |v: u32| mesh.positions[v as usize];
        let has_area = |t: [Vec3; 3]| super::geometry::has_area(t, min_cross2);
        if let Some(p) = refined {
            report.vertices_added += p.positions.len();
            report.faces_added += p.triangles.len();
            out.positions.extend(p.positions);
            out.triangles.extend(p.triangles);
        } else if lp.len() == 3 && !exists {
            if !has_area([at(lp[0]), at(lp[1]), at(lp[2])]) {
                // A crack (its corners in a line): no face closes it.
                report.left += 1;
                continue;
            }
            out.triangles.push([lp[0], lp[1], lp[2]]);
            report.faces_added += 1;
        } else {
            let c = lp.iter().map(|&v| at(v)).sum::<Vec3>() / lp.len() as f64;
            let n = lp.len();
            if !(0..n).all(|i| has_area([at(lp[i]), at(lp[(i + 1) % n]), c])) {
                // The centroid lies on the line of a rim edge (a crack, a
                // loop folded on itself): the fan would have a zero-area face.
                report.left += 1;
                continue;
            }
            out.positions.push(c);
            report.vertices_added += 1;
            for i in 0..n {
                out.triangles.push([lp[i], lp[(i + 1) % n], first_new]);
                report.faces_added += 1;
            }
        }
        report.holes += 1;
    }
    out.face_origin.resize(out.triangles.len(), u32::MAX);
    if report.holes > 0 {
        let areas = super::geometry::face_areas(&out);
        let total: f64 = areas.iter().sum();
        let added: f64 = areas[mesh.n_faces()..].iter().sum();
        report.patch_area_fraction = if total > 0.0 { added / total } else { 1.0 };
        if report.patch_area_fraction > params.max_area_fraction {
            let fraction = report.patch_area_fraction;
            return (
                mesh.clone(),
                Filled {
                    left: n_loops,
                    patch_area_fraction: fraction,
                    too_large: true,
                    ..Filled::default()
                },
            );
        }
    }
    (out, report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{geometry, shapes};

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
    fn a_crack_is_left_open_not_closed_by_a_zero_area_face() {
        // A triangle hole whose corners are put in a line (a T-junction
        // crack), and a longer hole folded flat onto a line.
        let s = shapes::icosphere(1.0, 2);
        let mut m = s.clone();
        let [a, b, c] = m.triangles.remove(7);
        m.face_origin.remove(7);
        m.positions[c as usize] = 0.5 * (m.positions[a as usize] + m.positions[b as usize]);
        let t = Topology::new(&m);
        for patch in [Patch::Refined, Patch::Fan] {
            let p = FillParams {
                patch,
                ..Default::default()
            };
            let (f, r) = fill_holes_with(&m, &t, &p);
            assert_eq!((r.holes, r.left, r.faces_added), (0, 1, 0), "{patch:?}");
            assert_eq!(f.triangles, m.triangles);
        }
        let mut m = without_faces_at(&s, 0);
        let t = Topology::new(&m);
        let lp = boundary_loops(&m, &t).unwrap().remove(0);
        let (p0, p1) = (m.positions[lp[0] as usize], m.positions[lp[1] as usize]);
        for (i, &v) in lp.iter().enumerate() {
            m.positions[v as usize] = p0 + (p1 - p0) * i as f64;
        }
        let (_, r) = fill_holes_with(&m, &t, &FillParams::default());
        assert_eq!((r.holes, r.left), (0, 1));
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
        let refused = Filled {
            ambiguous: true,
            ..Filled::default()
        };
        assert_eq!((same, r), (pinched, refused));
        // A closed mesh is returned as it is.
        let (same, r) = fill_holes(&s, &Topology::new(&s), 8);
        assert_eq!((same, r), (s, Filled::default()));
    }

    /// The faces of `m` with no corner above `z` (unused vertices dropped).
    fn cut_above(m: &Mesh, z: f64) -> Mesh {
        m.select_faces(|f| m.corners(f).iter().all(|p| p.z <= z)).0
    }

    fn min_angle_deg(m: &Mesh, faces: std::ops::Range<usize>) -> f64 {
        crate::mesh::geometry::smallest_angle(m, faces).to_degrees()
    }

    #[test]
    fn huge_caps_come_back_as_domes_without_folding_where_the_bi_laplacian_does_not() {
        let params = FillParams {
            max_edges: 1000,
            max_area_fraction: f64::INFINITY,
            ..Default::default()
        };
        // (level, cut height, least mean radius, the patch's faces that may face inwards)
        for (level, z, radius, inward) in [(6u32, 0.5, 0.94, 0), (7, 0.3, 0.78, 10)] {
            let s = shapes::icosphere(1.0, level);
            let m = cut_above(&s, z);
            let t = Topology::new(&m);
            let (f, r) = fill_holes_with(&m, &t, &params);
            assert_eq!((r.holes, r.left), (1, 0));
            let tf = Topology::new(&f);
            assert!(tf.is_manifold() && tf.boundary_edges.is_empty());
            let new = &f.positions[m.n_vertices()..];
            let mean_r = new.iter().map(|p| p.length()).sum::<f64>() / new.len() as f64;
            let normals = geometry::face_normals(&f);
            let turned = (m.n_faces()..f.n_faces())
                .filter(|&k| normals[k].dot(f.corners(k).iter().sum::<Vec3>()) < 0.0)
                .count();
            // The membrane across the 698-edge rim at z ≈ 0.3 reaches 0.70 only.
            assert!(mean_r > radius, "level {level}: {mean_r}");
            assert!(turned <= inward, "level {level}: {turned} faces turned");
        }
    }

    #[test]
    fn a_refined_patch_restores_a_spheres_cap_at_the_surrounding_edge_length() {
        let s = shapes::icosphere(1.0, 4);
        let m = cut_above(&s, 0.8);
        let t = Topology::new(&m);
        let loops = boundary_loops(&m, &t).unwrap();
        assert_eq!(loops.len(), 1);
        let n = loops[0].len();
        assert!(n > 30, "{n}");
        let z_loop: Vec<f64> = loops[0]
            .iter()
            .map(|&v| m.positions[v as usize].z)
            .collect();
        let (zlo, zhi) = z_loop
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &z| (a.min(z), b.max(z)));
        let boundary_len = (0..n)
            .map(|i| {
                (m.positions[loops[0][i] as usize] - m.positions[loops[0][(i + 1) % n] as usize])
                    .length()
            })
            .sum::<f64>()
            / n as f64;

        let (f, r) = fill_holes_with(&m, &t, &FillParams::default());
        assert_eq!((r.holes, r.left, r.too_large), (1, 0, false));
        assert_eq!(f.n_vertices(), m.n_vertices() + r.vertices_added);
        assert_eq!(f.n_faces(), m.n_faces() + r.faces_added);
        let tf = Topology::new(&f);
        assert!(
            tf.is_manifold() && tf.boundary_edges.is_empty() && tf.inconsistent_edges.is_empty()
        );
        assert_eq!(tf.genus(&f), Some(0));
        assert!(r.vertices_added > n / 4, "{r:?}");
        // The cap comes back nearly spherical: the membrane across the rim
        // (at z ≈ 0.76–0.79) would reach only 0.78 from the centre.
        let radii: Vec<f64> = f.positions[m.n_vertices()..]
            .iter()
            .map(|p| p.length())
            .collect();
        let mean_r = radii.iter().sum::<f64>() / radii.len() as f64;
        let (rlo, rhi) = radii
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &r| (a.min(r), b.max(r)));
        assert!(zlo > 0.75 && zhi < 0.8, "{zlo} {zhi}");
        assert!(
            rlo > 0.9 && rhi < 1.01 && mean_r > 0.95,
            "{rlo} {rhi} {mean_r}"
        );
        // Edges like the surrounding ones, triangles not slivers.
        let mut lens = Vec::new();
        for tri in &f.triangles[m.n_faces()..] {
            for k in 0..3 {
                lens.push(
                    (f.positions[tri[k] as usize] - f.positions[tri[(k + 1) % 3] as usize])
                        .length(),
                );
            }
        }
        let mean = lens.iter().sum::<f64>() / lens.len() as f64;
        assert!(
            (0.6..1.5).contains(&(mean / boundary_len)),
            "{mean} vs {boundary_len}"
        );
        let refined_min = min_angle_deg(&f, m.n_faces()..f.n_faces());
        let (g, rf) = fill_holes(&m, &t, 64);
        let fan_min = min_angle_deg(&g, m.n_faces()..g.n_faces());
        eprintln!(
            "n {n} added {} ratio {:.3} min angle {refined_min:.1} fan {fan_min:.1}; radii {rlo:.3}–{rhi:.3}, mean {mean_r:.3}",
            r.vertices_added,
            mean / boundary_len
        );
        assert!(
            refined_min > 15.0 && refined_min > 2.0 * fan_min,
            "{refined_min} vs fan {fan_min}"
        );
        assert_eq!((rf.vertices_added, rf.faces_added), (1, n));
        // The same patch every time.
        assert_eq!(fill_holes_with(&m, &t, &FillParams::default()).0, f);
    }

    #[test]
    fn a_refined_patch_follows_a_skew_loop_and_big_patches_are_refused() {
        // A cylinder's top cap removed and its top ring tilted: a skew loop.
        let mut c = shapes::cylinder(1.0, 4.0, 24, 8);
        let top = c.n_vertices() as u32 - 1;
        c = without_faces_at(&c, top);
        c.positions.pop();
        for p in &mut c.positions {
            if p.z > 1.99 {
                p.z += 0.4 * p.x;
            }
        }
        let t = Topology::new(&c);
        let (f, r) = fill_holes_with(&c, &t, &FillParams::default());
        assert_eq!((r.holes, r.too_large), (1, false));
        let tf = Topology::new(&f);
        assert!(
            tf.boundary_edges.is_empty() && tf.inconsistent_edges.is_empty() && tf.is_manifold()
        );
        // A dome over the tilted plane z = 2 + 0.4x (the walls rise into
        // it), inside the tube, lower than its radius.
        for p in &f.positions[c.n_vertices()..] {
            let above = p.z - 2.0 - 0.4 * p.x;
            assert!(above > 0.0 && above < 1.0 && p.x.hypot(p.y) < 1.0, "{p}");
        }
        // The cylinder's outward normals: the patch's point up.
        let up = (c.n_faces()..f.n_faces())
            .map(|k| {
                let [a, b, cc] = f.corners(k);
                (b - a).cross(cc - a).z
            })
            .fold(f64::INFINITY, f64::min);
        assert!(up > 0.0);
        // Both caps gone: the patches are 2 · π / (2π · 4 + 2π) = 20 % of the
        // area: filled at the default 25 %, left open at 10 %.
        let bottom = c.n_vertices() as u32 - 1;
        let mut tube = without_faces_at(&c, bottom);
        tube.positions.pop();
        let tt = Topology::new(&tube);
        let (_, r) = fill_holes_with(&tube, &tt, &FillParams::default());
        assert_eq!((r.holes, r.too_large), (2, false));
        assert!((0.15..0.25).contains(&r.patch_area_fraction), "{r:?}");
        let strict = FillParams {
            max_area_fraction: 0.1,
            ..FillParams::default()
        };
        let (same, r2) = fill_holes_with(&tube, &tt, &strict);
        assert_eq!(same, tube);
        assert_eq!((r2.holes, r2.left, r2.too_large), (0, 2, true));
        assert_eq!(r2.patch_area_fraction, r.patch_area_fraction);
    }

    #[test]
    fn a_hole_beside_flipped_faces_is_filled_and_orientation_mends_it() {
        let s = shapes::icosphere(1.0, 3);
        let mut m = cut_above(&s, 0.8);
        let t = Topology::new(&m);
        // Two faces on the rim turned over.
        let lp = &boundary_loops(&m, &t).unwrap()[0];
        let beside: Vec<usize> = (0..m.n_faces())
            .filter(|&f| {
                let tr = m.triangles[f];
                (0..3).any(|k| lp.contains(&tr[k]) && lp.contains(&tr[(k + 1) % 3]))
            })
            .take(2)
            .collect();
        assert_eq!(beside.len(), 2);
        for &f in &beside {
            m.triangles[f].swap(1, 2);
        }
        let t = Topology::new(&m);
        assert!(!t.inconsistent_edges.is_empty());
        let loops = boundary_loops(&m, &t).unwrap();
        assert_eq!((loops.len(), &loops[0]), (1, lp));
        for patch in [Patch::Refined, Patch::Fan] {
            let p = FillParams {
                patch,
                ..FillParams::default()
            };
            let (f, r) = fill_holes_with(&m, &t, &p);
            assert_eq!(r.holes, 1, "{patch:?}");
            let tf = Topology::new(&f);
            assert!(
                tf.boundary_edges.is_empty() && tf.is_manifold(),
                "{patch:?}"
            );
            let (o, _) = crate::mesh::orient(&f, &tf, crate::mesh::Sense::Outward).unwrap();
            let to = Topology::new(&o);
            assert!(
                to.inconsistent_edges.is_empty() && to.is_closed_manifold(),
                "{patch:?}"
            );
            assert_eq!(to.genus(&o), Some(0));
        }
    }
}
