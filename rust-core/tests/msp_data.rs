//! MSP on the real meshes of shared/data: resolution and pose consistency,
//! agreement with SDF, and no failure other than a clear error anywhere.

mod common;

use slicekit_core::io::read_mesh;
use slicekit_core::mesh::{shapes, Mesh, Topology, Vec3};
use slicekit_core::{msp, sdf};
use std::collections::HashMap;
use std::path::Path;

fn load(p: &Path) -> Mesh {
    read_mesh(p)
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        .mesh
}

fn msp_values(m: &Mesh) -> Vec<f64> {
    msp::compute(m, &Topology::new(m), &msp::Params::default(), None)
        .unwrap()
        .values()
}

/// Ranks with ties averaged.
fn ranks(x: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut r = vec![0.0; x.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && x[idx[j + 1]] == x[idx[i]] {
            j += 1;
        }
        for &k in &idx[i..=j] {
            r[k] = (i + j) as f64 / 2.0;
        }
        i = j + 1;
    }
    r
}

/// Spearman's rank correlation.
pub fn spearman(x: &[f64], y: &[f64]) -> f64 {
    let (rx, ry) = (ranks(x), ranks(y));
    let n = x.len() as f64;
    let (mx, my) = (rx.iter().sum::<f64>() / n, ry.iter().sum::<f64>() / n);
    let cov: f64 = rx.iter().zip(&ry).map(|(a, b)| (a - mx) * (b - my)).sum();
    let vx: f64 = rx.iter().map(|a| (a - mx).powi(2)).sum();
    let vy: f64 = ry.iter().map(|b| (b - my).powi(2)).sum();
    cov / (vx * vy).sqrt()
}

/// Positions moved to bbox-min = 0 and scaled by the largest extent.
fn normalized(m: &Mesh) -> Vec<Vec3> {
    let (lo, hi) = slicekit_core::mesh::geometry::bounds(&m.positions);
    let s = (hi - lo).max_element();
    m.positions.iter().map(|p| (*p - lo) / s).collect()
}

/// For each point of `a`, the index of the nearest point of `b` (uniform grid).
fn nearest(a: &[Vec3], b: &[Vec3], cell: f64) -> Vec<usize> {
    let key = |p: Vec3| {
        (
            (p.x / cell).floor() as i64,
            (p.y / cell).floor() as i64,
            (p.z / cell).floor() as i64,
        )
    };
    let mut grid: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
    for (i, p) in b.iter().enumerate() {
        grid.entry(key(*p)).or_default().push(i);
    }
    a.iter()
        .map(|p| {
            let (x, y, z) = key(*p);
            let mut best = (f64::INFINITY, 0);
            for r in 1..=8i64 {
                for dx in -r..=r {
                    for dy in -r..=r {
                        for dz in -r..=r {
                            for &i in grid
                                .get(&(x + dx, y + dy, z + dz))
                                .map(|v| v.as_slice())
                                .unwrap_or(&[])
                            {
                                let d = (b[i] - *p).length_squared();
                                if d < best.0 {
                                    best = (d, i);
                                }
                            }
                        }
                    }
                }
                if best.0 < (r as f64 * cell).powi(2) {
                    break;
                }
            }
            best.1
        })
        .collect()
}

#[test]
fn two_resolutions_of_a_model_correlate_with_spearman_at_least_0_9() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    for (lo, hi) in [
        (
            "models/fertility_9k_libigl.off.gz",
            "models/fertility_36k_vmas.off.gz",
        ),
        (
            "models/armadillo_29k_odedstein.obj.gz",
            "models/armadillo_73k_vmas.off.gz",
        ),
    ] {
        let (a, b) = (load(&dir.join(lo)), load(&dir.join(hi)));
        let (fa, fb) = (msp_values(&a), msp_values(&b));
        let (pa, pb) = (normalized(&a), normalized(&b));
        // The two files may be mirrored copies: take the axis flips that fit best.
        let (lo_b, hi_b) = slicekit_core::mesh::geometry::bounds(&pb);
        let mut best = (f64::INFINITY, pb.clone());
        for flips in 0..8u32 {
            let q: Vec<Vec3> = pb
                .iter()
                .map(|p| {
                    let f = |i: usize, c: f64| {
                        if flips >> i & 1 == 1 {
                            lo_b[i] + hi_b[i] - c
                        } else {
                            c
                        }
                    };
                    Vec3::new(f(0, p.x), f(1, p.y), f(2, p.z))
                })
                .collect();
            let sample: Vec<Vec3> = pa.iter().step_by(50).copied().collect();
            let m = nearest(&sample, &q, 0.01);
            let d: f64 = sample
                .iter()
                .zip(&m)
                .map(|(p, &i)| (q[i] - *p).length())
                .sum::<f64>()
                / sample.len() as f64;
            if d < best.0 {
                best = (d, q);
            }
        }
        let pb = best.1;
        println!("{lo} vs {hi}: mean nearest-vertex distance after alignment {:.4} (unit = largest extent)", best.0);
        let map = nearest(&pa, &pb, 0.01);
        let mb: Vec<f64> = map.iter().map(|&i| fb[i]).collect();
        let rho = spearman(&fa, &mb);
        println!("resolution consistency {lo} vs {hi}: Spearman rho = {rho:.4}");
        assert!(rho >= 0.9, "{lo} vs {hi}: rho = {rho}");
    }
}

#[test]
fn poses_give_similar_per_vertex_msp() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    for (set, reference) in [
        ("poses/sumner_cat", "cat-reference.obj.gz"),
        ("poses/tosca_horse", "horse0.off.gz"),
    ] {
        let r = msp_values(&load(&dir.join(set).join(reference)));
        let mut names: Vec<String> = std::fs::read_dir(dir.join(set))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n != reference)
            .collect();
        names.sort();
        let mut all = Vec::new();
        for n in &names {
            let v = msp_values(&load(&dir.join(set).join(n)));
            let rel: Vec<f64> = r
                .iter()
                .zip(&v)
                .map(|(a, b)| (a - b).abs() / a.max(1e-12))
                .collect();
            let mean = rel.iter().sum::<f64>() / rel.len() as f64;
            let mut s = rel.clone();
            s.sort_by(f64::total_cmp);
            println!("pose consistency {set}/{n}: mean relative difference {mean:.4}, median {:.4}, rho {:.4}", s[s.len() / 2], spearman(&r, &v));
            all.push(mean);
        }
        let overall = all.iter().sum::<f64>() / all.len() as f64;
        println!("pose consistency {set}: mean over poses {overall:.4}");
        assert!(overall < 0.25, "{set}: {overall}");
    }
}

#[test]
fn msp_and_sdf_correlate_positively_on_articulated_models() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    for file in [
        "models/armadillo_29k_odedstein.obj.gz",
        "models/camel_20k_vhacd.off.gz",
        "models/octopus_14k_vmas.off.gz",
        "psb/off/1.off",
        "psb/off/381.off",
    ] {
        let m = load(&dir.join(file));
        let t = Topology::new(&m);
        let a = msp::compute(&m, &t, &msp::Params::default(), None)
            .unwrap()
            .values();
        let b = sdf::compute(&m, &t, &sdf::Params::default(), None).unwrap();
        let (x, y): (Vec<f64>, Vec<f64>) = a
            .iter()
            .zip(&b)
            .filter(|(_, s)| s.is_finite())
            .map(|(a, b)| (*a, *b))
            .unzip();
        let rho = spearman(&x, &y);
        println!("MSP vs SDF {file}: Spearman rho = {rho:.4}");
        assert!(rho > 0.3, "{file}: {rho}");
    }
}

#[test]
fn on_a_palm_like_slab_msp_exceeds_sdf_times_pi() {
    // A flattened ellipsoid (semi-axes 2, 1, 0.2): a palm-like, non-cylindrical part.
    let s = shapes::icosphere(1.0, 5);
    let m = Mesh {
        positions: s
            .positions
            .iter()
            .map(|p| Vec3::new(2.0 * p.x, p.y, 0.2 * p.z))
            .collect(),
        ..s
    };
    let t = Topology::new(&m);
    let a = msp::compute(&m, &t, &msp::Params::default(), None)
        .unwrap()
        .values();
    let b = sdf::compute(&m, &t, &sdf::Params::default(), None).unwrap();
    // vertices on the flat faces, away from the rim
    let flat: Vec<usize> = (0..m.n_vertices())
        .filter(|&v| m.positions[v].z.abs() > 0.18 && m.positions[v].truncate().length() < 0.8)
        .collect();
    assert!(flat.len() > 50);
    for &v in &flat {
        assert!(
            a[v] > b[v] * std::f64::consts::PI,
            "vertex {v}: MSP {} SDF {}",
            a[v],
            b[v]
        );
        // SDF sees the thickness (0.4; the 120° cone lengthens it a little), not the width (2).
        assert!(
            b[v] > 0.3 && b[v] < 0.6,
            "SDF measures the thickness: {}",
            b[v]
        );
    }
}

#[test]
fn every_shared_mesh_gives_msp_or_a_clear_error() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    let mut files: Vec<std::path::PathBuf> = Vec::new();
    for sub in ["models", "psb/off"] {
        for e in std::fs::read_dir(dir.join(sub)).unwrap() {
            files.push(e.unwrap().path());
        }
    }
    for set in std::fs::read_dir(dir.join("poses")).unwrap() {
        let set = set.unwrap().path();
        let mut f: Vec<_> = std::fs::read_dir(&set)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        f.sort();
        files.push(f[0].clone());
    }
    // A pose with self-crossing slices (area centroids far off before the fix).
    files.push(dir.join("poses/tosca_horse/horse10.off.gz"));
    files.sort();
    let (mut ok, mut refused) = (0, 0);
    for f in &files {
        let m = load(f);
        let t = Topology::new(&m);
        match msp::compute(&m, &t, &msp::Params::default(), None) {
            Ok(field) => {
                ok += 1;
                let open = field.vertices.iter().filter(|v| v.open).count();
                assert_eq!(
                    open > 0,
                    !t.boundary_edges.is_empty() && open > 0,
                    "{}",
                    f.display()
                );
                assert!(
                    field
                        .vertices
                        .iter()
                        .all(|v| v.msp.is_finite() && v.dev.is_finite() && v.centroid.is_finite()),
                    "{}",
                    f.display()
                );
                if t.boundary_edges.is_empty() {
                    assert_eq!(open, 0, "{}: closed mesh with open slices", f.display());
                }
                // A slice through p lies within its length of p; so must its centroid.
                let far = (field.vertices.iter().zip(&m.positions))
                    .filter(|(v, p)| v.centroid.distance(**p) > v.msp * (1.0 + 1e-9))
                    .count();
                assert_eq!(
                    far,
                    0,
                    "{}: centroids farther than the slice length",
                    f.display()
                );
            }
            Err(msp::MspError::Mesh(e)) => {
                refused += 1;
                assert!(!t.is_manifold(), "{}: {e}", f.display());
                println!("refused {}: {e}", f.display());
            }
            Err(e) => panic!("{}: {e}", f.display()),
        }
    }
    println!("{ok} meshes computed, {refused} refused with a message");
    assert!(ok >= 50);
}

/// Eq. 3.4's objective `O = perimeter/(2π r_M) + c_dev/(π/2)`, `r_M` half
/// the bounding-box diagonal.
fn objective(v: &msp::VertexMsp, r_m: f64) -> f64 {
    v.msp / (std::f64::consts::TAU * r_m) + v.dev / std::f64::consts::FRAC_PI_2
}

/// The default (backtracking) refinement against the evenly spaced scan on
/// real meshes: it never raises a vertex's objective above its MSP slice's,
/// ends within 1.5 % of the scan's mean objective, and ranks the vertices
/// alike (Spearman ρ ≥ 0.98 between the two refined fields).
#[test]
fn backtracking_refinement_stays_close_to_the_scan() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    for name in [
        "models/cow_6k_libigl.off.gz",
        "models/octopus_14k_vmas.off.gz",
    ] {
        let m = load(&dir.join(name));
        let t = Topology::new(&m);
        let r_m = slicekit_core::mesh::geometry::bbox_diagonal(&m) / 2.0;
        let run = |refine: bool, refine_search: msp::RefineSearch| {
            let p = msp::Params {
                refine,
                refine_search,
                ..Default::default()
            };
            msp::compute(&m, &t, &p, None).unwrap().vertices
        };
        let plain = run(false, msp::RefineSearch::Backtrack);
        let back = run(true, msp::RefineSearch::Backtrack);
        let scan = run(true, msp::RefineSearch::Scan);
        let mean = |f: &[msp::VertexMsp]| {
            f.iter().map(|v| objective(v, r_m)).sum::<f64>() / f.len() as f64
        };
        for (v, (a, b)) in plain.iter().zip(&back).enumerate() {
            // (The refinement measures its start slice with normalised
            // normals, pass 2 without: c_dev differs in the last bits, which
            // acos near 1 turns into up to ~1e-8.)
            let (oa, ob) = (objective(a, r_m), objective(b, r_m));
            assert!(ob <= oa + 1e-7, "{name} vertex {v}: O {oa} → {ob}");
        }
        let (op, ob, os) = (mean(&plain), mean(&back), mean(&scan));
        let values = |f: &[msp::VertexMsp]| f.iter().map(|v| v.msp).collect::<Vec<_>>();
        let rho = spearman(&values(&back), &values(&scan));
        println!("{name}: mean O plain {op:.5}, backtrack {ob:.5}, scan {os:.5}; ρ {rho:.4}");
        assert!(ob <= 1.015 * os && ob < 0.9 * op, "{name}: {op} {ob} {os}");
        assert!(rho >= 0.98, "{name}: ρ = {rho}");
    }
}
