//! `slicekit bench simplify`: ours vs OpenMesh (Decimater + ModQuadric +
//! ModNormalFlipping, Debian's libopenmesh-dev, harness in tests/peers) vs
//! meshoptimizer, same mesh, same face count, same run: time and the
//! two-sided surface distance to the input, sampled over both surfaces and
//! measured with a BVH.

use crate::bench::time;
use crate::peers;
use crate::CliResult;
use serde_json::json;
use slicekit_core::mesh::distance::surface_distance;
use slicekit_core::mesh::{shapes, Mesh, Topology};
use slicekit_core::simplify::{self, Input, Params};
use std::path::PathBuf;

fn openmesh(mesh: &Mesh, faces: usize) -> Result<(f64, Mesh), String> {
    let inp = peers::temp_off(mesh)?;
    let out = peers::temp_path("off");
    let kv = peers::run_peer(
        "openmesh_peer",
        &[
            "decimate",
            inp.to_str().unwrap_or_default(),
            &faces.to_string(),
            out.to_str().unwrap_or_default(),
        ],
    );
    let _ = std::fs::remove_file(&inp);
    let kv = kv?;
    let secs = kv
        .iter()
        .find(|(k, _)| k == "decimate_seconds")
        .and_then(|(_, v)| v.parse().ok())
        .ok_or("openmesh_peer printed no time")?;
    let m = slicekit_core::io::read_mesh(&out)
        .map_err(|e| e.to_string())?
        .mesh;
    let _ = std::fs::remove_file(&out);
    Ok((secs, m))
}

fn meshopt_run(mesh: &Mesh, faces: usize) -> (f64, Mesh) {
    let pos: Vec<[f32; 3]> = mesh
        .positions
        .iter()
        .map(|p| p.as_vec3().to_array())
        .collect();
    let idx: Vec<u32> = mesh.triangles.iter().flatten().copied().collect();
    let bytes: Vec<u8> = pos.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
    let (secs, out) = time(1, || {
        let Ok(adapter) = meshopt::VertexDataAdapter::new(&bytes, 12, 0) else {
            return Vec::new();
        };
        meshopt::simplify(
            &idx,
            &adapter,
            faces * 3,
            1.0,
            meshopt::SimplifyOptions::empty(),
            None,
        )
    });
    let tris: Vec<[u32; 3]> = out.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    let m = Mesh {
        positions: mesh.positions.clone(),
        face_origin: (0..tris.len() as u32).collect(),
        triangles: tris,
    };
    (secs, m)
}

pub fn run(
    meshes: &[PathBuf],
    ratio: f64,
    subdivide: u32,
    samples_n: usize,
    reps: usize,
    json_out: bool,
) -> CliResult {
    if !(ratio > 0.0 && ratio < 1.0) {
        return Err(format!("--ratio {ratio}: must be in (0, 1)").into());
    }
    let mut rows = Vec::new();
    let threads = rayon::current_num_threads();
    if !json_out {
        outln!("threads: {threads}; target {:.1} % of the faces; distances relative to the bbox diagonal, ×1e-4", ratio * 100.0);
        outln!(
            "{:<28} {:>8} | {:>8} {:>8} {:>8} {:>8} | {:>8} {:>7} {:>7} | {:>8} {:>7} {:>7} | {:>8} {:>7} {:>7}",
            "mesh", "faces", "seq s", "fresh s", "extr ms", "re-x ms", "ours d", "max", "", "OM s", "d", "max", "mopt s", "d", "max"
        );
    }
    for path in meshes {
        let base = crate::input::load(path)?.mesh;
        let mut variants = vec![(
            path.file_name()
                .map_or("?".into(), |n| n.to_string_lossy().to_string()),
            base.clone(),
        )];
        let mut m = base;
        for level in 1..=subdivide {
            m = shapes::subdivide_midpoint(&m);
            variants.push((format!("{} ×4^{level}", variants[0].0), m.clone()));
        }
        for (name, mesh) in variants {
            rows.push(bench_one(&name, &mesh, ratio, samples_n, reps, json_out)?);
        }
    }
    if json_out {
        crate::input::print_json(&json!({ "threads": threads, "ratio": ratio, "meshes": rows }))?;
    }
    Ok(())
}

fn bench_one(
    name: &str,
    mesh: &Mesh,
    ratio: f64,
    samples_n: usize,
    reps: usize,
    json_out: bool,
) -> CliResult<serde_json::Value> {
    let target = ((mesh.n_faces() as f64 * ratio).round() as usize).max(4);
    let topo = Topology::new(mesh);
    let input = Input::new(mesh, &topo);
    let params = Params::default();
    let (seq_s, seq) = time(reps, || simplify::build(&input, &params, None));
    let seq = seq?;
    let (fresh_s, _) = time(reps, || simplify::decimate(&input, &params, target, None));
    let k = seq.steps_for_faces(target);
    let (extract_s, ours) = time(reps.max(3), || seq.extract(k));
    let k2 = seq.steps_for_faces(target * 2);
    let (reextract_s, _) = time(reps.max(3), || seq.extract(k2));
    let diag = slicekit_core::mesh::geometry::bbox_diagonal(mesh);
    let rel = |d: f64| d / diag * 1e4;
    let (d_ours, max_ours) = surface_distance(mesh, &ours.mesh, samples_n);
    let om = openmesh(mesh, target);
    let om_row = match &om {
        Ok((s, m)) => {
            let (d, mx) = surface_distance(mesh, m, samples_n);
            json!({"seconds": s, "faces": m.n_faces(), "mean_distance": d, "max_distance": mx})
        }
        Err(e) => json!({"error": e}),
    };
    let (mo_s, mo) = meshopt_run(mesh, target);
    let (d_mo, max_mo) = surface_distance(mesh, &mo, samples_n);
    if !json_out {
        let (om_s, om_d, om_max) = match &om_row.get("seconds") {
            Some(_) => (
                format!("{:.3}", om_row["seconds"].as_f64().unwrap_or(f64::NAN)),
                format!(
                    "{:.2}",
                    rel(om_row["mean_distance"].as_f64().unwrap_or(f64::NAN))
                ),
                format!(
                    "{:.1}",
                    rel(om_row["max_distance"].as_f64().unwrap_or(f64::NAN))
                ),
            ),
            None => ("n/a".into(), "n/a".into(), "".into()),
        };
        outln!(
            "{:<28} {:>8} | {:>8.3} {:>8.3} {:>8.2} {:>8.2} | {:>8.2} {:>7.1} {:>7} | {:>8} {:>7} {:>7} | {:>8.3} {:>7.2} {:>7.1}",
            name,
            mesh.n_faces(),
            seq_s,
            fresh_s,
            extract_s * 1e3,
            reextract_s * 1e3,
            rel(d_ours),
            rel(max_ours),
            "",
            om_s,
            om_d,
            om_max,
            mo_s,
            rel(d_mo),
            rel(max_mo)
        );
        if let Err(e) = &om {
            outln!("  (OpenMesh: {e})");
        }
        outln!(
            "  faces at target: ours {} / OpenMesh {} / meshopt {}; re-extraction is {:.0}× faster than a fresh decimation",
            ours.mesh.n_faces(),
            om.as_ref().map_or("n/a".to_string(), |(_, m)| m.n_faces().to_string()),
            mo.n_faces(),
            fresh_s / reextract_s.max(1e-9)
        );
    }
    Ok(json!({
        "mesh": name,
        "faces": mesh.n_faces(),
        "target_faces": target,
        "ours": {
            "sequence_seconds": seq_s,
            "fresh_decimation_seconds": fresh_s,
            "extract_seconds": extract_s,
            "reextract_seconds": reextract_s,
            "faces": ours.mesh.n_faces(),
            "mean_distance": d_ours,
            "max_distance": max_ours,
            "collapses": seq.len(),
        },
        "openmesh": om_row,
        "meshopt": {"seconds": mo_s, "faces": mo.n_faces(), "mean_distance": d_mo, "max_distance": max_mo},
        "bbox_diagonal": diag,
    }))
}
