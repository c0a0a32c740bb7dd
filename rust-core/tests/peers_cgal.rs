//! Cross-check with an independent implementation: CGAL's `sdf_values`
//! (Debian libcgal-dev, built by tests/peers/build.sh into target/peers/).
//! Per face, CGAL's SDF must rank like our SDF and like our MSP.

mod common;

use slicekit_core::io::read_mesh;
use slicekit_core::mesh::Topology;
use slicekit_core::{msp, sdf};
use std::path::PathBuf;
use std::process::Command;

fn cgal_peer() -> Option<PathBuf> {
    common::peer("cgal_peer")
}

fn spearman(x: &[f64], y: &[f64]) -> f64 {
    let rank = |v: &[f64]| {
        let mut i: Vec<usize> = (0..v.len()).collect();
        i.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
        let mut r = vec![0.0; v.len()];
        for (k, &j) in i.iter().enumerate() {
            r[j] = k as f64;
        }
        r
    };
    let (a, b) = (rank(x), rank(y));
    let n = a.len() as f64;
    let m = (n - 1.0) / 2.0;
    let cov: f64 = a.iter().zip(&b).map(|(p, q)| (p - m) * (q - m)).sum();
    let var: f64 = a.iter().map(|p| (p - m).powi(2)).sum();
    cov / var
}

#[test]
fn msp_and_our_sdf_rank_like_cgal_sdf_per_face() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    let Some(peer) = cgal_peer() else { return };
    let tmp = common::temp_dir("cgal");
    for file in [
        "psb/off/1.off",
        "psb/off/381.off",
        "models/camel_20k_vhacd.off.gz",
    ] {
        let l = read_mesh(&dir.join(file)).unwrap();
        let out = tmp.join("sdf.txt");
        run_on(&peer, "sdf", &l.mesh, &tmp, &out);
        let cgal: Vec<f64> = std::fs::read_to_string(&out)
            .unwrap()
            .lines()
            .map(|s| s.parse().unwrap())
            .collect();
        assert_eq!(cgal.len(), l.mesh.n_faces());
        let t = Topology::new(&l.mesh);
        let per_face = |v: &[f64]| -> Vec<f64> {
            l.mesh
                .triangles
                .iter()
                .map(|f| f.iter().map(|&i| v[i as usize]).sum::<f64>() / 3.0)
                .collect()
        };
        let m = per_face(
            &msp::compute(&l.mesh, &t, &Default::default(), None)
                .unwrap()
                .values(),
        );
        let s = sdf::compute(&l.mesh, &t, &Default::default(), None).unwrap();
        let s = per_face(
            &s.iter()
                .map(|v| if v.is_finite() { *v } else { 0.0 })
                .collect::<Vec<_>>(),
        );
        let (r_sdf, r_msp) = (spearman(&s, &cgal), spearman(&m, &cgal));
        println!("{file}: Spearman(our SDF, CGAL SDF) = {r_sdf:.3}, Spearman(MSP, CGAL SDF) = {r_msp:.3}");
        assert!(r_sdf > 0.85, "{file}: our SDF vs CGAL {r_sdf}");
        assert!(r_msp > 0.6, "{file}: MSP vs CGAL SDF {r_msp}");
    }
}

/// CGAL's `triangulate_refine_and_fair_hole` on `holed` (every hole), through the harness.
fn cgal_fill(
    peer: &std::path::Path,
    holed: &slicekit_core::Mesh,
    tmp: &std::path::Path,
) -> slicekit_core::Mesh {
    let output = tmp.join("filled.off");
    run_on(peer, "holes", holed, tmp, &output);
    read_mesh(&output).unwrap().mesh
}

/// Runs `cgal_peer MODE mesh.off OUT` on `mesh` (written to `tmp` as OFF); fails the
/// test with the harness's stderr if it fails.
fn run_on(
    peer: &std::path::Path,
    mode: &str,
    mesh: &slicekit_core::Mesh,
    tmp: &std::path::Path,
    out: &std::path::Path,
) {
    let input = tmp.join(format!("{mode}-in.off"));
    slicekit_core::io::write_mesh(&input, mesh, &Default::default()).unwrap();
    let st = Command::new(peer)
        .arg(mode)
        .arg(&input)
        .arg(out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
}

/// Area of the faces of `m` from `first` on (a fill appends its patches).
fn area_from(m: &slicekit_core::Mesh, first: usize) -> f64 {
    slicekit_core::mesh::geometry::face_areas(m)[first..]
        .iter()
        .sum()
}

/// Hole patches against CGAL's refine-and-fair (Liepa 2003 too, cotangent fairing): on a
/// sphere cap both bring the sphere back (new vertices at radius ≈ 1, area near the cut cap's)
/// with comparable densities, ours with the better smallest angle; on holes cut into the
/// triceratops both patches close the mesh with the same area and lie on each other.
#[test]
fn hole_patches_agree_with_cgal_refine_and_fair() {
    use slicekit_core::mesh::{fill_holes_with, geometry, shapes, FillParams, Vec3};
    let Some(peer) = cgal_peer() else { return };
    let tmp = common::temp_dir("cgal-holes");
    let params = FillParams {
        max_edges: 1000,
        max_area_fraction: f64::INFINITY,
        ..Default::default()
    };
    // A unit sphere without its cap above z = 0.5 (162 rim edges).
    let s = shapes::icosphere(1.0, 5);
    let keep = |f: usize| s.corners(f).iter().all(|p| p.z <= 0.5);
    let cut_area: f64 = (0..s.n_faces())
        .filter(|&f| !keep(f))
        .map(|f| geometry::face_areas(&s)[f])
        .sum();
    let (m, _) = s.select_faces(keep);
    let t = Topology::new(&m);
    let (ours, _) = fill_holes_with(&m, &t, &params);
    let cgal = cgal_fill(&peer, &m, &tmp);
    let mean_radius = |f: &slicekit_core::Mesh| {
        let new = &f.positions[m.n_vertices()..];
        new.iter().map(|p| p.length()).sum::<f64>() / new.len() as f64
    };
    let (ro, rc) = (mean_radius(&ours), mean_radius(&cgal));
    let (ao, ac) = (area_from(&ours, m.n_faces()), area_from(&cgal, m.n_faces()));
    let (no, nc) = (
        ours.n_vertices() - m.n_vertices(),
        cgal.n_vertices() - m.n_vertices(),
    );
    let angle = |f: &slicekit_core::Mesh| {
        geometry::smallest_angle(f, m.n_faces()..f.n_faces()).to_degrees()
    };
    println!(
        "sphere cap: mean radius ours {ro:.3} CGAL {rc:.3}; area ours {ao:.3} CGAL {ac:.3} cut {cut_area:.3}; new vertices {no} / {nc}; smallest angle {:.1}° / {:.1}°",
        angle(&ours),
        angle(&cgal)
    );
    assert!(Topology::new(&ours).is_closed_manifold());
    assert!(Topology::new(&cgal).is_closed_manifold());
    assert!(
        (ro - 1.0).abs() < 0.06 && (rc - 1.0).abs() < 0.06,
        "{ro} {rc}"
    );
    assert!((ro - rc).abs() < 0.03, "{ro} {rc}");
    // Both fairings come back a little flatter than the sphere (both about 8 % short).
    for a in [ao, ac] {
        assert!((0.85..1.02).contains(&(a / cut_area)), "{a} vs {cut_area}");
    }
    assert!((ao / ac - 1.0).abs() < 0.05, "{ao} {ac}");
    assert!((0.8..1.25).contains(&(no as f64 / nc as f64)), "{no} {nc}");
    assert!(angle(&ours) > angle(&cgal));

    // Three holes cut into the bundled triceratops (rims of 20 to 60 edges).
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/triceratops.off");
    let tri = read_mesh(&path).unwrap().mesh;
    let diag = geometry::bbox_diagonal(&tri);
    let centres: Vec<Vec3> = [100usize, 1500, 2500]
        .iter()
        .map(|&v| tri.positions[v * tri.n_vertices() / 2800])
        .collect();
    let (m, _) = tri.select_faces(|f| {
        let c = tri.corners(f).iter().sum::<Vec3>() / 3.0;
        centres.iter().all(|p| c.distance(*p) >= 0.05 * diag)
    });
    let t = Topology::new(&m);
    assert!(t.boundary_edges.len() > 30, "{}", t.boundary_edges.len());
    let (ours, report) = fill_holes_with(&m, &t, &params);
    let cgal = cgal_fill(&peer, &m, &tmp);
    assert!(Topology::new(&ours).is_closed_manifold(), "{report:?}");
    assert!(Topology::new(&cgal).is_closed_manifold());
    let (ao, ac) = (area_from(&ours, m.n_faces()), area_from(&cgal, m.n_faces()));
    // Mean distance of a fill's new vertices to a surface.
    let mean_distance = |f: &slicekit_core::Mesh, to: &slicekit_core::Mesh| {
        let bvh = slicekit_core::sdf::bvh::Bvh::new(to);
        let new = &f.positions[m.n_vertices()..];
        new.iter()
            .map(|&p| bvh.closest(p).unwrap().0.sqrt())
            .sum::<f64>()
            / new.len().max(1) as f64
            / diag
    };
    let (cgal_patch, _) = cgal.select_faces(|k| k >= m.n_faces());
    let (ours_patch, _) = ours.select_faces(|k| k >= m.n_faces());
    let (to_cgal, to_ours) = (
        mean_distance(&ours, &cgal_patch),
        mean_distance(&cgal, &ours_patch),
    );
    let (ours_off, cgal_off) = (mean_distance(&ours, &tri), mean_distance(&cgal, &tri));
    println!(
        "triceratops, {} rim edges: patch area ours {ao:.4} CGAL {ac:.4}; mean distance (diagonals) of our new vertices to CGAL's patch {to_cgal:.4}, of CGAL's to ours {to_ours:.4}; to the cut surface: ours {ours_off:.4}, CGAL {cgal_off:.4}",
        t.boundary_edges.len(),
    );
    assert!((ao / ac - 1.0).abs() < 0.1, "{ao} {ac}");
    assert!(to_cgal < 0.005 && to_ours < 0.005, "{to_cgal} {to_ours}");
    assert!(ours_off < 1.5 * cgal_off + 0.001, "{ours_off} {cgal_off}");
}
