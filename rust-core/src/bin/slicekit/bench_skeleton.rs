//! `slicekit bench skeleton`: ours (MSP included) vs CGAL's
//! `extract_mean_curvature_flow_skeleton` (Debian libcgal-dev, harness in
//! tests/peers), same mesh, same run.

use crate::peers;
use crate::CliResult;
use rayon::prelude::*;
use serde_json::json;
use slicekit_core::mesh::{geometry, Mesh, Topology, Vec3};
use slicekit_core::skeleton::{self, Params};
use std::path::PathBuf;
use std::time::Instant;

fn inside_fraction(mesh: &Mesh, pts: &[Vec3]) -> f64 {
    let inside = pts
        .par_iter()
        .filter(|&&p| geometry::winding_number(mesh, p) > 0.5)
        .count();
    inside as f64 / pts.len().max(1) as f64
}

/// CGAL's skeleton: (seconds, node positions, edge count).
fn cgal(mesh: &Mesh) -> Result<(f64, Vec<Vec3>, usize), String> {
    let inp = peers::temp_off(mesh)?;
    let out = peers::temp_path("obj");
    let kv = peers::run_peer(
        "cgal_peer",
        &[
            "skeleton",
            inp.to_str().unwrap_or_default(),
            out.to_str().unwrap_or_default(),
        ],
    );
    let _ = std::fs::remove_file(&inp);
    let kv = kv?;
    let secs = kv
        .iter()
        .find(|(k, _)| k == "skeleton_seconds")
        .and_then(|(_, v)| v.parse().ok())
        .ok_or("cgal_peer printed no skeleton_seconds")?;
    let text = std::fs::read_to_string(&out).map_err(|e| e.to_string())?;
    let _ = std::fs::remove_file(&out);
    let mut pts = Vec::new();
    let mut edges = 0;
    for l in text.lines() {
        let f: Vec<&str> = l.split_whitespace().collect();
        match f.first() {
            Some(&"v") if f.len() >= 4 => {
                let c: Vec<f64> = f[1..4].iter().filter_map(|x| x.parse().ok()).collect();
                if c.len() == 3 {
                    pts.push(Vec3::new(c[0], c[1], c[2]));
                }
            }
            Some(&"l") => edges += 1,
            _ => {}
        }
    }
    Ok((secs, pts, edges))
}

pub fn run(
    meshes: &[PathBuf],
    no_peer: bool,
    reps: usize,
    parts: bool,
    json_out: bool,
) -> CliResult {
    if !(1..=100).contains(&reps) {
        return Err(format!("--reps must be in 1..=100, got {reps}").into());
    }
    let threads = rayon::current_num_threads();
    let mut rows = Vec::new();
    if !json_out {
        outln!(
            "threads: {threads}; ours includes the MSP{}; inside = nodes with winding number > 0.5",
            if parts {
                " and, by --parts, the segmentation"
            } else {
                ""
            }
        );
        outln!(
            "{:<30} {:>7} | {:>7} {:>6} {:>7} {:>6} {:>7} {:>6} | {:>8} {:>6} {:>6} | {:>6}",
            "mesh",
            "faces",
            "ours s",
            "nodes",
            "kept %",
            "branch",
            "steps/V",
            "inside",
            "CGAL s",
            "nodes",
            "inside",
            "speed×"
        );
    }
    let params = Params {
        parts,
        ..Params::default()
    };
    for path in meshes {
        let mesh = crate::input::load(path)?.mesh;
        let name = path
            .file_name()
            .map_or("?".into(), |n| n.to_string_lossy().to_string());
        // Ours and CGAL's alternate, so that both see the machine alike.
        let (mut ours, mut theirs) = (Vec::new(), Vec::new());
        let mut last = None;
        let mut peer = Err("skipped".to_string());
        for _ in 0..reps {
            let t0 = Instant::now();
            let topo = Topology::new(&mesh);
            let s = skeleton::skeletonize(&mesh, &topo, &params, None)
                .map_err(|e| format!("{name}: {e}"))?;
            ours.push(t0.elapsed().as_secs_f64());
            last = Some(s);
            if !no_peer {
                peer = cgal(&mesh);
                match &peer {
                    Ok((secs, _, _)) => theirs.push(*secs),
                    Err(_) => break,
                }
            }
        }
        let Some(s) = last else {
            return Err(format!("{name}: no run").into());
        };
        let ours_s = crate::bench::median(ours);
        if let Ok(p) = &mut peer {
            p.0 = crate::bench::median(theirs);
        }
        let pts: Vec<Vec3> = s.nodes.iter().map(|n| Vec3::from_array(n.p)).collect();
        let inside = inside_fraction(&mesh, &pts);
        let nv = mesh.n_vertices().max(1);
        let (c_s, c_n, c_in) = match &peer {
            Ok((secs, p, _)) => (
                format!("{secs:.2}"),
                p.len().to_string(),
                format!("{:.1}", 100.0 * inside_fraction(&mesh, p)),
            ),
            Err(_) => ("n/a".into(), "".into(), "".into()),
        };
        let speedup = peer.as_ref().map_or(f64::NAN, |(secs, _, _)| secs / ours_s);
        if !json_out {
            outln!(
                "{:<30} {:>7} | {:>7.2} {:>6} {:>7.1} {:>6} {:>7.1} {:>6.1} | {:>8} {:>6} {:>6} | {:>6}",
                name,
                mesh.n_faces(),
                ours_s,
                s.nodes.len(),
                100.0 * s.nodes.len() as f64 / nv as f64,
                s.branches.len(),
                s.stats.steps as f64 / nv as f64,
                100.0 * inside,
                c_s,
                c_n,
                c_in,
                if speedup.is_finite() {
                    format!("{speedup:.1}")
                } else {
                    "n/a".into()
                }
            );
            if let Err(e) = &peer {
                if e != "skipped" {
                    outln!("  (CGAL: {e})");
                }
            }
        }
        rows.push(json!({
            "mesh": name, "faces": mesh.n_faces(), "seconds": ours_s, "nodes": s.nodes.len(),
            "kept_fraction": s.nodes.len() as f64 / nv as f64, "branches": s.branches.len(),
            "steps_per_vertex": s.stats.steps as f64 / nv as f64, "inside_fraction": inside,
            "cgal": peer.as_ref().map(|(secs, p, e)| json!({"seconds": secs, "nodes": p.len(), "edges": e,
                "inside_fraction": inside_fraction(&mesh, p)})).unwrap_or_else(|e| json!({"error": e})),
        }));
    }
    if json_out {
        crate::input::print_json(&json!({"threads": threads, "parts": parts, "meshes": rows}))?;
    }
    Ok(())
}
