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

/// The TOSCA poses with flipped triangles (MANIFEST: horse5/horse6 36
/// inconsistent edges, centaur3/centaur4 32 and 53) are oriented like their
/// clean poses: no inconsistent edge left, facing outward, and the MSP —
/// which orients by itself — equals the MSP of the oriented copy bit for bit.
#[test]
fn flipped_faces_of_real_poses_are_oriented_back() {
    use slicekit_core::mesh::orient;
    use slicekit_core::msp;
    let Some(dir) = common::data_dir() else {
        return;
    };
    for (name, edges, clean) in [
        (
            "poses/tosca_horse/horse5.off.gz",
            36,
            "poses/tosca_horse/horse0.off.gz",
        ),
        (
            "poses/tosca_centaur/centaur3.off.gz",
            32,
            "poses/tosca_centaur/centaur0.off.gz",
        ),
        (
            "poses/tosca_centaur/centaur4.off.gz",
            53,
            "poses/tosca_centaur/centaur0.off.gz",
        ),
    ] {
        let m = read_mesh(&dir.join(name)).unwrap().mesh;
        let c = read_mesh(&dir.join(clean)).unwrap().mesh;
        let t = Topology::new(&m);
        assert_eq!(t.inconsistent_edges.len(), edges, "{name}");
        let (o, r) = orient::orient(&m, &t, orient::Sense::Majority).unwrap();
        let to = Topology::new(&o);
        assert!(to.inconsistent_edges.is_empty(), "{name}");
        assert!(geometry::signed_volume(&o) > 0.0, "{name}");
        // A patch of faces turned (its rim is the inconsistent edges), no
        // component inside out as a whole, and the vertex and face ids kept.
        assert!(
            r.flipped_faces > 0 && r.flipped_faces < m.n_faces() / 20,
            "{name}: {r:?}"
        );
        assert_eq!(r.inverted_components, 0, "{name}");
        assert_eq!(o.positions, m.positions);
        // The poses of a set share their connectivity: the oriented faces
        // are the clean pose's, corner for corner (up to rotation).
        let canon = |t: [u32; 3]| {
            let i = (0..3).min_by_key(|&i| t[i]).unwrap();
            [t[i], t[(i + 1) % 3], t[(i + 2) % 3]]
        };
        let same = o
            .triangles
            .iter()
            .zip(&c.triangles)
            .filter(|(a, b)| canon(**a) == canon(**b))
            .count();
        assert_eq!(same, c.n_faces(), "{name} against {clean}");
        println!("{name}: {edges} inconsistent edges, {r:?}");
        let p = msp::Params::default();
        let a = msp::compute(&m, &t, &p, None).unwrap();
        let b = msp::compute(&o, &to, &p, None).unwrap();
        assert_eq!(a, b, "{name}");
    }
}

/// The two non-manifold models split by `split_non_manifold` (sheets that
/// touch along an edge get their own vertex copies): the dino becomes a
/// closed genus-0 manifold with 23 982 vertices — the counts of CGAL's
/// `diplodocus.off`, the same model repaired (MANIFEST). When Debian's
/// libcgal-demo is installed its faces are compared with ours by position:
/// the same 47 960 triangles, corner order included; the copies may sit at
/// the other end of each split edge (both are manifold). The dragon's
/// edges with three faces leave one face's side as boundary. The MSP runs
/// on both and every input vertex keeps its id and position.
#[test]
fn non_manifold_models_split_into_manifold_ones() {
    use slicekit_core::mesh::split_non_manifold;
    use slicekit_core::msp;
    let Some(dir) = common::data_dir() else {
        return;
    };
    for (name, added, boundary, genus) in [
        ("models/dino_48k_vhacd.off.gz", 2, 0, Some(0)),
        ("models/dragon_109k_vhacd.off.gz", 5, 6, None),
    ] {
        let m = read_mesh(&dir.join(name)).unwrap().mesh;
        let t = Topology::new(&m);
        let (s, r) = split_non_manifold(&m, &t);
        let ts = Topology::new(&s);
        assert!(ts.is_manifold(), "{name}");
        assert_eq!(r.edges, t.non_manifold_edges.len(), "{name}");
        assert_eq!(r.copied_from.len(), added, "{name}");
        assert_eq!(ts.boundary_edges.len(), boundary, "{name}");
        assert_eq!(ts.genus(&s), genus, "{name}");
        assert_eq!(&s.positions[..m.n_vertices()], &m.positions[..], "{name}");
        for (i, &v) in r.copied_from.iter().enumerate() {
            assert_eq!(s.positions[m.n_vertices() + i], m.positions[v as usize]);
        }
        assert_eq!(s.n_faces(), m.n_faces(), "{name}");
        let res = msp::compute(&s, &ts, &msp::Params::default(), None).unwrap();
        assert!(
            res.vertices
                .iter()
                .all(|x| x.msp.is_finite() && x.msp > 0.0),
            "{name}"
        );
        println!(
            "{name}: {} edges split, {} vertex copies of {:?}, {} boundary edges, genus {:?}",
            r.edges,
            r.copied_from.len(),
            r.copied_from,
            ts.boundary_edges.len(),
            ts.genus(&s)
        );
        if name.contains("dino") {
            compare_with_cgal_diplodocus(&s);
        }
    }
}

/// Our split dino against CGAL's `diplodocus.off` from libcgal-demo's
/// data archive: every triangle the same by corner positions (within 1e-6;
/// the files print different digits), corners in the same cyclic order.
fn compare_with_cgal_diplodocus(ours: &slicekit_core::mesh::Mesh) {
    let archive = std::path::Path::new("/usr/share/doc/libcgal-dev/data.tar.gz");
    if !archive.exists() {
        println!(
            "SKIP: libcgal-demo not installed (no {})",
            archive.display()
        );
        return;
    }
    let tmp = std::env::temp_dir().join(format!("slicekit-diplodocus-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let ok = std::process::Command::new("tar")
        .arg("-xzf")
        .arg(archive)
        .arg("-C")
        .arg(&tmp)
        .arg("data/meshes/diplodocus.off")
        .status()
        .unwrap()
        .success();
    assert!(ok, "tar could not extract diplodocus.off");
    let theirs = read_mesh(&tmp.join("data/meshes/diplodocus.off"))
        .unwrap()
        .mesh;
    let _ = std::fs::remove_dir_all(&tmp);
    assert_eq!(theirs.n_vertices(), ours.n_vertices());
    assert_eq!(theirs.n_faces(), ours.n_faces());
    // Position classes: our lowest vertex id at each position; theirs mapped
    // to the nearest of ours through a grid of 1e-5 cells.
    let cell = |p: slicekit_core::mesh::Vec3| (p / 1e-5).floor().as_i64vec3().to_array();
    let mut grid: std::collections::HashMap<[i64; 3], Vec<u32>> = Default::default();
    for (i, p) in ours.positions.iter().enumerate() {
        grid.entry(cell(*p)).or_default().push(i as u32);
    }
    let class_of = |p: slicekit_core::mesh::Vec3| -> u32 {
        let c = cell(p);
        let mut best = (f64::INFINITY, u32::MAX);
        for d in 0..27 {
            let k = [c[0] + d % 3 - 1, c[1] + d / 3 % 3 - 1, c[2] + d / 9 - 1];
            for &j in grid.get(&k).into_iter().flatten() {
                let dist = ours.positions[j as usize].distance(p);
                if dist < best.0 || (dist == best.0 && j < best.1) {
                    best = (dist, j);
                }
            }
        }
        assert!(best.0 < 1e-6, "no vertex of ours at {p:?}");
        best.1
    };
    let ours_class: Vec<u32> = ours.positions.iter().map(|&p| class_of(p)).collect();
    let theirs_class: Vec<u32> = theirs.positions.iter().map(|&p| class_of(p)).collect();
    let canon = |t: [u32; 3]| {
        let i = (0..3).min_by_key(|&i| t[i]).unwrap();
        [t[i], t[(i + 1) % 3], t[(i + 2) % 3]]
    };
    let mut a: Vec<[u32; 3]> = ours
        .triangles
        .iter()
        .map(|t| canon(t.map(|v| ours_class[v as usize])))
        .collect();
    let mut b: Vec<[u32; 3]> = theirs
        .triangles
        .iter()
        .map(|t| canon(t.map(|v| theirs_class[v as usize])))
        .collect();
    a.sort_unstable();
    b.sort_unstable();
    assert_eq!(
        a, b,
        "the split dino's triangles differ from CGAL's diplodocus"
    );
    println!(
        "dino split = CGAL's diplodocus.off: all {} triangles by position and corner order",
        a.len()
    );
}

/// Small holes filled (`fill_holes`): the TOSCA cats' two 38-edge holes
/// get a fan each and every cat becomes a closed genus-0 manifold; the
/// dragon, split, has two triangle holes whose vertices already make a
/// face, so they get fans too, and it closes into three genus-0 shells.
/// A limit below the loop length leaves the holes.
#[test]
fn small_holes_fill_into_closed_meshes() {
    use slicekit_core::mesh::{fill_holes, fill_holes_with, split_non_manifold, FillParams};
    let Some(dir) = common::data_dir() else {
        return;
    };
    for i in 0..=10 {
        let name = format!("poses/tosca_cat/cat{i}.off.gz");
        let m = read_mesh(&dir.join(&name)).unwrap().mesh;
        let t = Topology::new(&m);
        let (f, r) = fill_holes(&m, &t, 40);
        assert_eq!(
            (r.holes, r.left, r.vertices_added, r.faces_added),
            (2, 0, 2, 76),
            "{name}"
        );
        let tf = Topology::new(&f);
        assert!(tf.is_manifold() && tf.boundary_edges.is_empty(), "{name}");
        assert!(tf.inconsistent_edges.is_empty(), "{name}");
        assert_eq!(tf.genus(&f), Some(0), "{name}");
        assert!(geometry::signed_volume(&f) > 0.0, "{name}");
        let (_, r) = fill_holes(&m, &t, 37);
        assert_eq!((r.holes, r.left), (0, 2), "{name}");
        // The refined patches: closed the same way, better shaped, near
        // the rims.
        let (g, r) = fill_holes_with(&m, &t, &FillParams::default());
        assert_eq!((r.holes, r.too_large), (2, false), "{name}");
        let tg = Topology::new(&g);
        assert!(tg.is_manifold() && tg.boundary_edges.is_empty(), "{name}");
        assert!(tg.inconsistent_edges.is_empty(), "{name}");
        assert_eq!(tg.genus(&g), Some(0), "{name}");
        assert!(geometry::signed_volume(&g) > 0.0, "{name}");
        let rim: Vec<_> = t
            .boundary_edges
            .iter()
            .flat_map(|&e| t.edges[e as usize])
            .map(|v| m.positions[v as usize])
            .collect();
        // Near the eyes: within the rims' box grown by a quarter of its
        // diagonal (the bi-Laplacian bulges the patch with the socket).
        let (lo, hi) = geometry::bounds(&rim);
        let pad = 0.25 * (hi - lo).length();
        assert!(g.positions[m.n_vertices()..]
            .iter()
            .all(|p| p.cmpge(lo - pad).all() && p.cmple(hi + pad).all()));
        let min_angle =
            |x: &slicekit_core::Mesh| geometry::smallest_angle(x, m.n_faces()..x.n_faces());
        assert!(min_angle(&g) > min_angle(&f), "{name}");
    }
    let m = read_mesh(&dir.join("models/dragon_109k_vhacd.off.gz"))
        .unwrap()
        .mesh;
    let (s, _) = split_non_manifold(&m, &Topology::new(&m));
    let (f, r) = fill_holes(&s, &Topology::new(&s), 3);
    assert_eq!((r.holes, r.left), (2, 0));
    let tf = Topology::new(&f);
    assert!(tf.is_manifold() && tf.boundary_edges.is_empty());
    assert_eq!((tf.n_components, tf.genus(&f)), (3, Some(0)));
    println!("dragon: split and filled: {r:?}, 3 closed genus-0 components");
}

/// Real meshes taken apart into triangle soups (every face its own three
/// vertices, as some exporters write them) weld back into the originals:
/// the same vertices and faces by position, closed with the same genus, and
/// the same MSP at every vertex. The STL reader, which welds corners by exact
/// f32 position in its own code, gives the same mesh from the soup's file.
#[test]
fn triangle_soups_of_real_meshes_weld_back() {
    use slicekit_core::io::{self, Format};
    use slicekit_core::mesh::{split_non_manifold, weld, Mesh};
    use slicekit_core::msp;
    use std::collections::HashMap;
    let Some(dir) = common::data_dir() else {
        return;
    };
    for name in [
        "models/cow_6k_libigl.off.gz",
        "models/armadillo_29k_odedstein.obj.gz",
        "models/neptune_30k_vmas.off.gz",
    ] {
        let mut m = read_mesh(&dir.join(name)).unwrap().mesh;
        // f32 coordinates, so that the STL file holds them exactly.
        for p in &mut m.positions {
            *p = p.as_vec3().as_dvec3();
        }
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for t in &m.triangles {
            let b = positions.len() as u32;
            positions.extend(t.map(|v| m.positions[v as usize]));
            triangles.push([b, b + 1, b + 2]);
        }
        let (soup, _) = Mesh::from_triangles(positions, &triangles).unwrap();
        let ts = Topology::new(&soup);
        assert_eq!(ts.boundary_edges.len(), 3 * m.n_faces(), "{name}");
        let key = |q: &glam::DVec3| q.to_array().map(f64::to_bits);
        let mut count: HashMap<[u64; 3], usize> = HashMap::new();
        for q in &m.positions {
            *count.entry(key(q)).or_default() += 1;
        }
        // Vertices the original itself has at one position (the cow's 621
        // and 2761, where two sheets touch) weld into one.
        let coincident = m.n_vertices() - count.len();
        let (w, r) = weld(&soup, &ts, 0.0).unwrap();
        assert_eq!(w.n_vertices(), m.n_vertices() - coincident, "{name}");
        assert_eq!((r.collapsed_faces, r.repeated_faces), (0, 0), "{name}");
        let at = |m: &Mesh, t: &[u32; 3]| t.map(|v| key(&m.positions[v as usize]));
        // The STL reader's weld of the same soup.
        let bytes = io::encode(&soup, &Default::default(), Format::Stl { binary: true }).unwrap();
        let s = io::load_bytes(&bytes, Format::Stl { binary: true })
            .unwrap()
            .mesh;
        assert_eq!(s.n_vertices(), w.n_vertices(), "{name}");
        for (a, b) in s.triangles.iter().zip(&w.triangles) {
            assert_eq!(at(&s, a), at(&w, b), "{name}");
        }
        // There the welded surface touches itself (the cow's two vertices
        // share a neighbour: one edge with four faces); splitting it gives
        // the original back.
        let tw = Topology::new(&w);
        let nm = tw.non_manifold_vertices.len() + tw.non_manifold_edges.len();
        assert_eq!(nm == 0, coincident == 0, "{name}");
        let w = if coincident > 0 {
            split_non_manifold(&w, &tw).0
        } else {
            w
        };
        assert_eq!(w.n_vertices(), m.n_vertices(), "{name}");
        for (a, b) in w.triangles.iter().zip(&m.triangles) {
            assert_eq!(at(&w, a), at(&m, b), "{name}");
        }
        let (tw, tm) = (Topology::new(&w), Topology::new(&m));
        assert!(tw.is_closed_manifold(), "{name}");
        assert_eq!(tw.genus(&w), tm.genus(&m), "{name}");
        // MSP, vertex by vertex (matched by position).
        let p = msp::Params::default();
        let mw = msp::compute(&w, &tw, &p, None).unwrap();
        let mm = msp::compute(&m, &tm, &p, None).unwrap();
        let index: HashMap<[u64; 3], usize> = m
            .positions
            .iter()
            .enumerate()
            .map(|(i, q)| (q.to_array().map(f64::to_bits), i))
            .collect();
        let (mut same, mut compared) = (0, 0);
        for (i, q) in w.positions.iter().enumerate() {
            if count[&key(q)] > 1 {
                continue; // which of the two is which is not fixed by position
            }
            compared += 1;
            let j = index[&key(q)];
            same += usize::from(mw.vertices[i].msp == mm.vertices[j].msp);
        }
        println!("{name}: {same} of {compared} vertices with the same MSP bits ({coincident} coincident pairs)");
        assert_eq!(same, compared, "{name}");
    }
}

/// Every mesh file in shared/data (98: models, poses, the Princeton subset)
/// goes through the four repairs in `convert`'s order — weld open seams,
/// split non-manifold elements, fill holes of up to 64 edges, orient
/// outward — into a closed, consistently oriented manifold with outward
/// faces; the meshes that were closed manifolds already come back with
/// their faces as they were (or turned, for the flipped TOSCA poses).
#[test]
fn every_data_mesh_repairs_into_a_closed_manifold() {
    use slicekit_core::mesh::{fill_holes_with, orient, split_non_manifold, weld, FillParams};
    let Some(dir) = common::data_dir() else {
        return;
    };
    let mut files = Vec::new();
    let mut stack = vec![dir.clone()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if p.is_dir() {
                stack.push(p);
            } else if [".off", ".obj", ".ply"].iter().any(|x| name.contains(x)) {
                files.push(p);
            }
        }
    }
    files.sort();
    let (mut repaired, mut untouched) = (0, 0);
    let mut patched = Vec::new();
    for p in &files {
        let m = read_mesh(p).unwrap().mesh;
        let t = Topology::new(&m);
        let was_closed = t.is_closed_manifold();
        let (m2, _) = weld(&m, &t, 0.0).unwrap();
        let t2 = Topology::new(&m2);
        let (m3, _) = split_non_manifold(&m2, &t2);
        let t3 = Topology::new(&m3);
        let (m4, filled) = fill_holes_with(&m3, &t3, &FillParams::default());
        let t4 = Topology::new(&m4);
        if filled.holes > 0 {
            patched.push((
                p.file_name().unwrap().to_string_lossy().into_owned(),
                filled,
            ));
        }
        let (m5, _) = orient::orient(&m4, &t4, orient::Sense::Outward).unwrap();
        let t5 = Topology::new(&m5);
        assert!(t5.is_closed_manifold(), "{}", p.display());
        assert!(t5.inconsistent_edges.is_empty(), "{}", p.display());
        assert!(geometry::signed_volume(&m5) > 0.0, "{}", p.display());
        if was_closed {
            // Nothing to weld, split or fill: the same vertices and faces.
            assert_eq!(
                (m5.positions.len(), m5.n_faces()),
                (m.positions.len(), m.n_faces()),
                "{}",
                p.display()
            );
            untouched += 1;
        } else {
            repaired += 1;
        }
    }
    println!(
        "{} files: {untouched} closed manifolds kept, {repaired} repaired",
        files.len()
    );
    for (name, f) in &patched {
        println!(
            "  {name}: {} hole(s), {} faces and {} vertices added ({:.3} % of the area)",
            f.holes,
            f.faces_added,
            f.vertices_added,
            100.0 * f.patch_area_fraction
        );
    }
    assert_eq!(files.len(), 98);
}

/// Random holes in the bundled triceratops (one to four, 2–12 % of the
/// diagonal across, some meeting, some cutting a leg or a horn off): every
/// fill — refined and fan — gives a valid mesh (no zero-area or repeated
/// face), manifold, and closed wherever the loops were unambiguous, each
/// piece of genus 0.
#[test]
fn random_holes_in_the_triceratops_fill_into_valid_closed_meshes() {
    use slicekit_core::mesh::{boundary_loops, fill_holes_with, FillParams, Patch, Vec3};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/triceratops.off");
    let tri = read_mesh(&path).unwrap().mesh;
    let diag = geometry::bbox_diagonal(&tri);
    let mut next = common::xorshift(0x2545_f491_4f6c_dd1du64);
    let (mut filled_runs, mut skipped, mut holes) = (0, 0, 0);
    for _ in 0..120 {
        let centres = random_balls(&tri, &mut next, 4, (0.02, 0.10), diag);
        let (m, _) = tri.select_faces(|f| {
            let c = tri.corners(f).iter().sum::<Vec3>() / 3.0;
            centres.iter().all(|&(p, r)| c.distance(p) >= r)
        });
        let t = Topology::new(&m);
        if m.n_faces() == 0 || !t.is_manifold() || boundary_loops(&m, &t).is_none() {
            skipped += 1; // two holes touch at a vertex: refused as ambiguous
            continue;
        }
        holes += boundary_loops(&m, &t).unwrap().len();
        for patch in [Patch::Refined, Patch::Fan] {
            let p = FillParams {
                max_edges: 1000,
                patch,
                max_area_fraction: f64::INFINITY,
            };
            let (f, r) = fill_holes_with(&m, &t, &p);
            let tf = Topology::new(&f);
            assert!(tf.is_closed_manifold(), "{patch:?} {r:?}");
            assert!(tf.inconsistent_edges.is_empty(), "{patch:?}");
            assert!(
                tf.components(&f).iter().all(|c| c.genus == Some(0)),
                "{patch:?}"
            );
            let min2 = geometry::zero_area_cross2(&tri.positions);
            let mut seen = std::collections::HashSet::new();
            for k in 0..f.n_faces() {
                assert!(
                    geometry::face_normal_raw(&f, k).length_squared() > min2,
                    "{patch:?}: face {k} has no area"
                );
                let mut key = f.triangles[k];
                key.sort_unstable();
                assert!(seen.insert(key), "{patch:?}: face {k} repeats another");
            }
        }
        filled_runs += 1;
    }
    println!("{filled_runs} cut meshes filled ({holes} holes), {skipped} refused as ambiguous");
    assert!(filled_runs > 60, "{filled_runs}");
}

/// 1 to `most` balls around random vertices of `m`, of radii `r.0 + r.1 · u`
/// times `diag` (u uniform in [0, 1)).
fn random_balls(
    m: &slicekit_core::mesh::Mesh,
    next: &mut impl FnMut() -> u64,
    most: u64,
    r: (f64, f64),
    diag: f64,
) -> Vec<(slicekit_core::mesh::Vec3, f64)> {
    (0..1 + next() % most)
        .map(|_| {
            let v = (next() % m.n_vertices() as u64) as usize;
            let radius = (r.0 + r.1 * (next() % 1000) as f64 / 1000.0) * diag;
            (m.positions[v], radius)
        })
        .collect()
}

/// Random holes (balls of faces and single faces) in five data models, some
/// with their first rim flattened onto a plane or a line, two rim vertices
/// at one place, or the rim pinched to a point: every mesh either fill
/// returns passes the loader again with all its faces (no zero-area face,
/// none repeated), and closes wherever no loop was left open.
#[test]
fn filled_meshes_load_again_even_when_the_rims_are_degenerate() {
    use slicekit_core::mesh::{boundary_loops, build, fill_holes_with, FillParams, Patch};
    use slicekit_core::mesh::{Mesh, PolygonSoup, Vec3};
    let Some(dir) = common::data_dir() else {
        return;
    };
    let reload = |m: &Mesh| {
        let mut soup = PolygonSoup::new();
        soup.positions = m.positions.clone();
        for t in &m.triangles {
            soup.indices.extend(t.iter().map(|&i| i as i64));
            soup.offsets.push(soup.indices.len());
        }
        build(soup)
    };
    let mut next = common::xorshift(0x9e37_79b9_7f4a_7c15u64);
    let (mut runs, mut closed, mut left) = (0, 0, 0);
    for file in [
        "models/cow_6k_libigl.off.gz",
        "models/camel_20k_vhacd.off.gz",
        "models/octopus_14k_vmas.off.gz",
        "models/elk_vhacd.off.gz",
        "models/fertility_9k_libigl.off.gz",
    ] {
        let src = read_mesh(&dir.join(file)).unwrap().mesh;
        let diag = geometry::bbox_diagonal(&src);
        for _ in 0..60 {
            let balls = random_balls(&src, &mut next, 5, (0.005, 0.08), diag);
            let singles: Vec<usize> = (0..next() % 6)
                .map(|_| (next() % src.n_faces() as u64) as usize)
                .collect();
            let (mut m, _) = src.select_faces(|f| {
                let c = src.corners(f).iter().sum::<Vec3>() / 3.0;
                !singles.contains(&f) && balls.iter().all(|&(p, r)| c.distance(p) >= r)
            });
            let mode = next() % 8;
            if let Some(lp) =
                boundary_loops(&m, &Topology::new(&m)).and_then(|l| l.first().cloned())
            {
                let a = m.positions[lp[0] as usize];
                let c = lp.iter().map(|&v| m.positions[v as usize]).sum::<Vec3>() / lp.len() as f64;
                for (i, &v) in lp.iter().enumerate() {
                    let p = &mut m.positions[v as usize];
                    match mode {
                        0 => p.z = a.z,
                        1 => (p.y, p.z) = (a.y, a.z),
                        2 if i == 1 => *p = a,
                        3 => *p = c + (*p - c) * 1e-7,
                        _ => {}
                    }
                }
            }
            // Moving the rim can flatten faces beside it: the loader drops them.
            let Ok((m, _)) = reload(&m) else { continue };
            let t = Topology::new(&m);
            for patch in [Patch::Refined, Patch::Fan] {
                let p = FillParams {
                    max_edges: 400,
                    patch,
                    max_area_fraction: f64::INFINITY,
                };
                let (f, r) = fill_holes_with(&m, &t, &p);
                let (g, report) = reload(&f).unwrap_or_else(|e| panic!("{file} {patch:?}: {e}"));
                assert_eq!(
                    g.n_faces(),
                    f.n_faces(),
                    "{file} {patch:?}: {report:?} {r:?}"
                );
                assert!(f.positions.iter().all(|p| p.is_finite()));
                if r.ambiguous || !t.is_manifold() {
                    continue;
                }
                let tf = Topology::new(&f);
                assert!(tf.is_manifold(), "{file} {patch:?}: {r:?}");
                if r.left == 0 {
                    assert!(tf.boundary_edges.is_empty(), "{file} {patch:?}: {r:?}");
                    closed += 1;
                } else {
                    left += 1;
                }
            }
            runs += 1;
        }
    }
    println!("{runs} cut meshes, fills that closed them {closed}, that left loops open {left}");
    assert!(closed > runs, "{closed} of {runs}");
}
