//! `info`-level facts on real meshes: counts and genus as in shared/data/MANIFEST.md.

mod common;

use slicekit_core::io::read_mesh;
use slicekit_core::mesh::{geometry, Topology};

/// (file, vertices, faces, genus or None for open/non-manifold, boundary, non-manifold edges)
type Known = (&'static str, usize, usize, Option<i64>, usize, usize);

const KNOWN: &[Known] = &[
    ("models/cow_6k_libigl.off.gz", 2762, 5520, Some(0), 0, 0),
    ("models/elk_vhacd.off.gz", 5194, 10388, Some(1), 0, 0),
    (
        "models/feline_100k_vhacd.off.gz",
        49864,
        99732,
        Some(2),
        0,
        0,
    ),
    (
        "models/neptune_30k_vmas.off.gz",
        14814,
        29636,
        Some(3),
        0,
        0,
    ),
    (
        "models/fertility_9k_libigl.off.gz",
        4494,
        9000,
        Some(4),
        0,
        0,
    ),
    (
        "models/armadillo_29k_odedstein.obj.gz",
        14587,
        29170,
        Some(0),
        0,
        0,
    ),
    (
        "models/horse_97k_cyberware.ply.gz",
        48485,
        96966,
        Some(0),
        0,
        0,
    ),
    ("models/dino_48k_vhacd.off.gz", 23980, 47960, None, 0, 2),
    ("models/dragon_109k_vhacd.off.gz", 54296, 108588, None, 3, 3),
    ("psb/off/107.off", 11421, 22854, Some(4), 0, 0),
    ("psb/off/361.off", 14859, 29734, Some(5), 0, 0),
    ("poses/tosca_cat/cat0.off.gz", 27894, 55712, None, 76, 0),
    (
        "poses/sumner_lion/lion-01.obj.gz",
        5000,
        9996,
        Some(0),
        0,
        0,
    ),
];

#[test]
fn counts_and_genus_match_the_manifest() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    for &(file, nv, nf, genus, boundary, nm) in KNOWN {
        let l = read_mesh(&dir.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        let t = Topology::new(&l.mesh);
        assert_eq!(l.mesh.n_vertices(), nv, "{file} vertices");
        assert_eq!(l.mesh.n_faces(), nf, "{file} faces");
        assert_eq!(t.genus(&l.mesh), genus, "{file} genus");
        assert_eq!(t.boundary_edges.len(), boundary, "{file} boundary edges");
        assert_eq!(t.non_manifold_edges.len(), nm, "{file} non-manifold edges");
        assert_eq!(t.n_components, 1, "{file} components");
        assert!(geometry::bbox_diagonal(&l.mesh) > 0.0);
    }
}

#[test]
fn every_psb_mesh_is_closed_manifold_single_component() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    let mut n = 0;
    for e in std::fs::read_dir(dir.join("psb/off")).unwrap() {
        let p = e.unwrap().path();
        let l = read_mesh(&p).unwrap();
        let t = Topology::new(&l.mesh);
        assert!(t.is_closed_manifold(), "{}", p.display());
        assert!(t.inconsistent_edges.is_empty(), "{}", p.display());
        assert!(t.genus(&l.mesh).is_some());
        n += 1;
    }
    assert_eq!(n, 38);
}

#[test]
fn non_manifold_message_names_the_elements() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    let l = read_mesh(&dir.join("models/dino_48k_vhacd.off.gz")).unwrap();
    let err = Topology::new(&l.mesh)
        .require_manifold()
        .unwrap_err()
        .to_string();
    assert!(err.contains("2 non-manifold edge(s)"), "{err}");
    assert!(err.contains('-'), "vertex pairs are named: {err}");
}

#[test]
fn bow_tie_and_two_components() {
    use slicekit_core::mesh::{Mesh, Vec3};
    // Two triangles sharing only vertex 0: a non-manifold vertex.
    let p = |x: f64, y: f64| Vec3::new(x, y, 0.0);
    let (m, _) = Mesh::from_triangles(
        vec![p(0., 0.), p(1., 0.), p(1., 1.), p(-1., 0.), p(-1., -1.)],
        &[[0, 1, 2], [0, 3, 4]],
    )
    .unwrap();
    let t = Topology::new(&m);
    assert_eq!(t.non_manifold_vertices, vec![0]);
    assert_eq!(t.n_components, 2);
    assert_eq!(t.boundary_edges.len(), 6);
    assert_eq!(t.genus(&m), None);
    assert!(t
        .require_manifold()
        .unwrap_err()
        .to_string()
        .contains("non-manifold vertex"));
}
