//! Segmentation invariants on real and synthetic meshes, and pose consistency.
#![allow(clippy::needless_range_loop)]

mod common;

use slicekit_core::io::read_mesh;
use slicekit_core::mesh::{geometry, shapes, Mesh, Topology, Vec3, NONE};
use slicekit_core::segment::{self, Params, Segmentation};
use std::collections::{HashMap, HashSet};

fn check_invariants(name: &str, m: &Mesh, t: &Topology, s: &Segmentation) {
    for (li, labels) in s.levels.iter().enumerate() {
        assert_eq!(labels.len(), m.n_faces());
        let k = s.parts(li);
        let used: HashSet<u32> = labels.iter().copied().collect();
        assert_eq!(used.len(), k, "{name} level {}: labels are 0..n-1", li + 1);
        // each label one connected patch of ≥ 3 faces
        for l in 0..k as u32 {
            let faces: Vec<usize> = (0..m.n_faces()).filter(|&f| labels[f] == l).collect();
            assert!(
                faces.len() >= 3,
                "{name} level {}: label {l} has {} faces",
                li + 1,
                faces.len()
            );
            let mut seen = HashSet::from([faces[0]]);
            let mut stack = vec![faces[0]];
            while let Some(f) = stack.pop() {
                for &g in &t.face_neighbors[f] {
                    if g != NONE && labels[g as usize] == l && seen.insert(g as usize) {
                        stack.push(g as usize);
                    }
                }
            }
            assert_eq!(
                seen.len(),
                faces.len(),
                "{name} level {}: label {l} is not connected",
                li + 1
            );
        }
        // nesting: every part of level k+1 lies inside one part of level k
        if li > 0 {
            let mut parent: HashMap<u32, u32> = HashMap::new();
            for f in 0..m.n_faces() {
                let p = *parent.entry(labels[f]).or_insert(s.levels[li - 1][f]);
                assert_eq!(
                    p,
                    s.levels[li - 1][f],
                    "{name}: level {} splits across level {} parts",
                    li + 1,
                    li
                );
            }
        }
    }
    // the tree: one node per part per level, parents one level up
    let total: usize = (0..s.levels.len()).map(|l| s.parts(l)).sum();
    assert_eq!(s.tree.len(), total);
    for n in &s.tree {
        if let Some(p) = n.parent {
            assert_eq!(s.tree[p].level + 1, n.level);
        } else {
            assert_eq!(n.level, 1);
        }
        assert!(n.area > 0.0 && n.faces >= 3);
    }
}

#[test]
fn dumbbell_splits_its_bulbs_apart() {
    // A closed cylinder along z with a radius profile: two bulbs and a thin neck.
    let c = shapes::cylinder(1.0, 8.0, 48, 96);
    let profile = |z: f64| {
        if z.abs() < 0.8 {
            0.25
        } else if z.abs() < 1.4 {
            0.25 + 0.75 * (z.abs() - 0.8) / 0.6
        } else {
            1.0
        }
    };
    let pos = c
        .positions
        .iter()
        .map(|p| Vec3::new(p.x * profile(p.z), p.y * profile(p.z), p.z))
        .collect();
    let (m, _) = Mesh::from_triangles(pos, &c.triangles).unwrap();
    let t = Topology::new(&m);
    let s = segment::segment(&m, &t, None, &Params::default()).unwrap();
    check_invariants("dumbbell", &m, &t, &s);
    let l1 = &s.levels[0];
    assert!(s.parts(0) >= 2, "{} parts", s.parts(0));
    let top = (0..m.n_faces())
        .find(|&f| m.corners(f).iter().all(|p| p.z > 3.0))
        .unwrap();
    let bottom = (0..m.n_faces())
        .find(|&f| m.corners(f).iter().all(|p| p.z < -3.0))
        .unwrap();
    assert_ne!(l1[top], l1[bottom], "the two bulbs are different parts");
}

#[test]
fn invariants_hold_on_benchmark_meshes() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    for id in [1, 61, 121, 181, 381] {
        let l = read_mesh(&dir.join(format!("psb/off/{id}.off"))).unwrap();
        let t = Topology::new(&l.mesh);
        let s = segment::segment(&l.mesh, &t, None, &Params::default()).unwrap();
        println!(
            "psb {id}: parts per level {:?}",
            (0..s.levels.len()).map(|i| s.parts(i)).collect::<Vec<_>>()
        );
        check_invariants(&format!("psb {id}"), &l.mesh, &t, &s);
    }
}

#[test]
fn too_few_parts_retry_with_a_larger_area_fraction() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    // PSB 344 (a bearing): weak MSP steps, 2 parts at area fraction 0.20
    // (without slice closing, which finds a third).
    let l = read_mesh(&dir.join("psb/off/344.off")).unwrap();
    let t = Topology::new(&l.mesh);
    let msp = slicekit_core::msp::compute(&l.mesh, &t, &Default::default(), None)
        .unwrap()
        .values();
    let base = Params {
        area_fraction: 0.20,
        retry_area_fraction: Some(0.25),
        slice_closing: false,
        ..Params::default()
    };
    let off = Params {
        retry_area_fraction: None,
        ..base.clone()
    };
    let plain = segment::segment(&l.mesh, &t, Some(&msp), &off).unwrap();
    let retried = segment::segment(&l.mesh, &t, Some(&msp), &base).unwrap();
    let at_25 = Params {
        area_fraction: 0.25,
        ..off.clone()
    };
    let direct = segment::segment(&l.mesh, &t, Some(&msp), &at_25).unwrap();
    let finest = |s: &Segmentation| s.parts(s.levels.len() - 1);
    println!(
        "psb 344: {} parts without the retry, {} with it",
        finest(&plain),
        finest(&retried)
    );
    assert!(finest(&plain) < segment::RETRY_BELOW_PARTS);
    assert!(finest(&retried) > finest(&plain));
    assert_eq!(
        retried, direct,
        "the retry is the segmentation at the retry fraction"
    );
    check_invariants("psb 344 retried", &l.mesh, &t, &retried);
    // A segmentation with enough parts is left as it is.
    let l1 = read_mesh(&dir.join("psb/off/1.off")).unwrap();
    let t1 = Topology::new(&l1.mesh);
    let a = segment::segment(&l1.mesh, &t1, None, &Params::default()).unwrap();
    let no_retry = Params {
        retry_area_fraction: None,
        ..Params::default()
    };
    let b = segment::segment(&l1.mesh, &t1, None, &no_retry).unwrap();
    assert_eq!(a, b);
}

/// Fraction of the area whose label matches after the best one-to-one
/// assignment of labels (greedy on overlap area).
fn matched_fraction(m: &Mesh, a: &[u32], b: &[u32]) -> f64 {
    let area = geometry::face_areas(m);
    let total: f64 = area.iter().sum();
    let mut overlap: HashMap<(u32, u32), f64> = HashMap::new();
    for f in 0..a.len() {
        *overlap.entry((a[f], b[f])).or_insert(0.0) += area[f];
    }
    let mut pairs: Vec<((u32, u32), f64)> = overlap.into_iter().collect();
    pairs.sort_by(|x, y| y.1.total_cmp(&x.1).then(x.0.cmp(&y.0)));
    let (mut ua, mut ub, mut sum) = (HashSet::new(), HashSet::new(), 0.0);
    for ((x, y), w) in pairs {
        if !ua.contains(&x) && !ub.contains(&y) {
            ua.insert(x);
            ub.insert(y);
            sum += w;
        }
    }
    sum / total
}

/// The pose sets of `../shared/data/poses`: folder, reference pose, the others.
const POSE_SETS: &[(&str, &str, &[&str])] = &[
    (
        "sumner_lion",
        "lion-reference.obj.gz",
        &[
            "lion-01.obj.gz",
            "lion-02.obj.gz",
            "lion-03.obj.gz",
            "lion-04.obj.gz",
            "lion-05.obj.gz",
            "lion-06.obj.gz",
            "lion-07.obj.gz",
            "lion-08.obj.gz",
            "lion-09.obj.gz",
        ],
    ),
    (
        "sumner_cat",
        "cat-reference.obj.gz",
        &[
            "cat-01.obj.gz",
            "cat-02.obj.gz",
            "cat-03.obj.gz",
            "cat-04.obj.gz",
            "cat-05.obj.gz",
            "cat-06.obj.gz",
            "cat-07.obj.gz",
            "cat-08.obj.gz",
            "cat-09.obj.gz",
        ],
    ),
    (
        "tosca_cat",
        "cat0.off.gz",
        &[
            "cat1.off.gz",
            "cat2.off.gz",
            "cat3.off.gz",
            "cat4.off.gz",
            "cat5.off.gz",
            "cat6.off.gz",
            "cat7.off.gz",
            "cat8.off.gz",
            "cat9.off.gz",
            "cat10.off.gz",
        ],
    ),
    (
        "tosca_centaur",
        "centaur0.off.gz",
        &[
            "centaur1.off.gz",
            "centaur2.off.gz",
            "centaur3.off.gz",
            "centaur4.off.gz",
            "centaur5.off.gz",
        ],
    ),
    (
        "tosca_horse",
        "horse0.off.gz",
        &[
            "horse5.off.gz",
            "horse6.off.gz",
            "horse7.off.gz",
            "horse10.off.gz",
            "horse14.off.gz",
            "horse15.off.gz",
            "horse17.off.gz",
        ],
    ),
];

#[test]
fn poses_get_similar_parts() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    // The default hierarchy (3 levels); level 1 is compared.
    let params = Params::default();
    for &(name, reference, others) in POSE_SETS {
        let set = dir.join(format!("poses/{name}"));
        let reference = read_mesh(&set.join(reference)).unwrap().mesh;
        let t = Topology::new(&reference);
        let r = segment::segment(&reference, &t, None, &params).unwrap();
        let mut fractions = Vec::new();
        let mut counts = vec![r.parts(0)];
        for other in others {
            let m = read_mesh(&set.join(other)).unwrap().mesh;
            let tm = Topology::new(&m);
            let s = segment::segment(&m, &tm, None, &params).unwrap();
            counts.push(s.parts(0));
            fractions.push(matched_fraction(&reference, &r.levels[0], &s.levels[0]));
        }
        let mean = fractions.iter().sum::<f64>() / fractions.len() as f64;
        let same = counts.iter().filter(|&&c| c == counts[0]).count() - 1;
        let mode = counts
            .iter()
            .map(|&c| counts.iter().filter(|&&d| d == c).count())
            .max()
            .unwrap_or(0);
        println!(
            "{name} poses: level-1 part counts {counts:?} ({same} of {} as the reference, \
             {mode} of {} at the most common count); \
             matched area after best assignment {fractions:.3?}, mean {mean:.3}",
            others.len(),
            counts.len()
        );
        // Matched ≥ 0.9 on every set (the lowest, the Sumner cat, 0.921;
        // its curled cat-07 alone 0.752: the head keeps a piece of the chest).
        assert!(mean >= 0.9, "{name}: mean matched fraction {mean}");
        // Every pose at its reference's count.
        assert_eq!(same, others.len(), "{name}: level-1 counts {counts:?}");
    }
}

#[test]
fn a_cancel_during_the_levels_stops_both_threads() {
    // A torus, cancelled once the MSP is done (60 %) and the levels begin:
    // the call returns Cancelled, and the callback stays on this thread.
    let m = shapes::torus(3.0, 1.0, 80, 40);
    let t = Topology::new(&m);
    let me = std::thread::current().id();
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let stop = |f: f32| {
        assert_eq!(
            std::thread::current().id(),
            me,
            "progress off the calling thread"
        );
        calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        f <= 0.6
    };
    let r = segment::segment_with_progress(&m, &t, None, &Params::default(), Some(&stop));
    assert_eq!(r, Err(segment::SegError::Cancelled));
    assert!(calls.load(std::sync::atomic::Ordering::Relaxed) > 1);
}

#[test]
fn separate_components_are_separate_parts() {
    let a = shapes::icosphere(1.0, 3);
    let n = a.n_vertices() as u32;
    let mut pos = a.positions.clone();
    pos.extend(a.positions.iter().map(|p| *p + Vec3::new(5.0, 0.0, 0.0)));
    let mut tris = a.triangles.clone();
    tris.extend(a.triangles.iter().map(|t| t.map(|v| v + n)));
    let (m, _) = Mesh::from_triangles(pos, &tris).unwrap();
    let t = Topology::new(&m);
    assert_eq!(t.n_components, 2);
    let s = segment::segment(&m, &t, None, &Params::default()).unwrap();
    check_invariants("two spheres", &m, &t, &s);
    assert!(s.parts(0) >= 2);
    assert_ne!(s.levels[0][0], s.levels[0][a.n_faces()]);
}
