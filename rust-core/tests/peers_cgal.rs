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
        let off = tmp.join("m.off");
        slicekit_core::io::write_mesh(&off, &l.mesh, &Default::default()).unwrap();
        let out = tmp.join("sdf.txt");
        let st = Command::new(&peer)
            .arg("sdf")
            .arg(&off)
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            st.status.success(),
            "{}",
            String::from_utf8_lossy(&st.stderr)
        );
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
