//! `slicekit bench msp`: MSP / refined MSP / SDF times, and CGAL's
//! `sdf_values` on the same mesh in the same run when the harness exists.

use crate::bench::time;
use crate::input::load;
use crate::peers;
use crate::CliResult;
use serde_json::json;
use slicekit_core::mesh::Topology;
use slicekit_core::{msp, sdf};
use std::path::PathBuf;

pub fn run(meshes: Vec<PathBuf>, reps: usize, refine: bool, as_json: bool) -> CliResult {
    let threads = rayon::current_num_threads();
    let mut rows = Vec::new();
    if !as_json {
        println!(
            "{:<28} {:>8} {:>9} {:>10} {:>9} {:>10} {:>8} {:>7}",
            "mesh", "faces", "topo s", "MSP k=8 s", "refined s", "SDF s", "CGAL s", "threads"
        );
    }
    for path in &meshes {
        let l = load(path)?;
        let (t_topo, topo) = time(reps, || Topology::new(&l.mesh));
        let (t_msp, f) = time(reps, || {
            msp::compute(&l.mesh, &topo, &msp::Params::default(), None)
        });
        f.map_err(|e| format!("{}: {e}", path.display()))?;
        let t_ref = if refine {
            let (t, r) = time(reps, || {
                msp::compute(
                    &l.mesh,
                    &topo,
                    &msp::Params {
                        refine: true,
                        ..Default::default()
                    },
                    None,
                )
            });
            r?;
            Some(t)
        } else {
            None
        };
        let (t_sdf, s) = time(reps, || {
            sdf::compute(&l.mesh, &topo, &sdf::Params::default(), None)
        });
        s?;
        let cgal = peers::cgal_sdf_seconds(path);
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if !as_json {
            let opt = |t: Option<f64>| t.map_or("-".to_string(), |t| format!("{t:.3}"));
            println!(
                "{:<28} {:>8} {:>9.3} {:>10.3} {:>9} {:>10.3} {:>8} {:>7}",
                name,
                l.mesh.n_faces(),
                t_topo,
                t_msp,
                opt(t_ref),
                t_sdf,
                opt(cgal.as_ref().ok().copied()),
                threads
            );
            if let Err(e) = &cgal {
                println!("  (CGAL: {e})");
            }
        }
        rows.push(
            json!({"mesh": name, "faces": l.mesh.n_faces(), "topology_s": t_topo, "msp_s": t_msp,
            "refined_msp_s": t_ref, "sdf_s": t_sdf, "cgal_sdf_s": cgal.ok(), "threads": threads}),
        );
    }
    if as_json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        println!("median of {reps}; MSP times exclude reading and topology (shown apart)");
    }
    Ok(())
}
