//! `slicekit demo`: every capability that has landed, on the bundled triceratops.

use crate::info::info_json;
use crate::input::print_json;
use crate::msp_cmd::{stats, write_field};
use crate::CliResult;
use clap::Args;
use serde_json::json;
use slicekit_core::io::{self, Format};
use slicekit_core::mesh::Topology;
use slicekit_core::{msp, sdf};
use std::path::PathBuf;
use std::time::Instant;

/// The bundled default mesh: CGAL's triceratops (CC0; see assets/LICENSE-triceratops.txt).
pub const TRICERATOPS_OFF: &[u8] = include_bytes!("../../../assets/triceratops.off");

#[derive(Args)]
pub struct DemoArgs {
    /// Folder for the result files (default: slicekit-demo/ in the current folder).
    #[arg(short, long, default_value = "slicekit-demo")]
    pub output: PathBuf,
}

pub fn run(a: DemoArgs) -> CliResult {
    let l = io::load_bytes(TRICERATOPS_OFF, Format::Off)?;
    let topo = Topology::new(&l.mesh);
    topo.require_closed_manifold()?;
    let dir = &a.output;
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;

    let t = Instant::now();
    let field = msp::compute(&l.mesh, &topo, &msp::Params::default(), None)?;
    let t_msp = t.elapsed().as_secs_f64();
    write_field(&dir.join("triceratops_msp.ply"), &l.mesh, &field, "msp")?;
    write_field(&dir.join("triceratops_msp.csv"), &l.mesh, &field, "msp")?;

    let t = Instant::now();
    let refined = msp::compute(
        &l.mesh,
        &topo,
        &msp::Params {
            refine: true,
            ..Default::default()
        },
        None,
    )?;
    let t_ref = t.elapsed().as_secs_f64();
    write_field(
        &dir.join("triceratops_msp_refined.ply"),
        &l.mesh,
        &refined,
        "msp",
    )?;

    let t = Instant::now();
    let sdf = sdf::compute(&l.mesh, &topo, &sdf::Params::default(), None)?;
    let t_sdf = t.elapsed().as_secs_f64();

    print_json(&json!({
        "mesh": "triceratops (bundled, CC0, from CGAL's example data)",
        "info": info_json(&l, &topo),
        "msp": {"stats": stats(&field.values()), "time_s": t_msp, "file": dir.join("triceratops_msp.ply")},
        "msp_refined": {"stats": stats(&refined.values()), "time_s": t_ref, "file": dir.join("triceratops_msp_refined.ply")},
        "sdf": {"stats": stats(&sdf), "time_s": t_sdf},
        "next": "open the .ply files in MeshLab or Blender: vertex colours show MSP, blue = thin, red = thick",
    }))
}
