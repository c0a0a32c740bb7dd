//! `slicekit demo`: every capability on the bundled triceratops.

use crate::info::info_json;
use crate::input::print_json;
use crate::CliResult;
use clap::Args;
use serde_json::json;
use slicekit_core::io::{self, Format};
use slicekit_core::mesh::Topology;
use std::path::PathBuf;

/// The bundled default mesh: CGAL's triceratops (CC0; see assets/LICENSE-triceratops.txt).
pub const TRICERATOPS_OFF: &[u8] = include_bytes!("../../../assets/triceratops.off");

#[derive(Args)]
pub struct DemoArgs {
    /// Folder to write the demo's result files into (created if missing).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

pub fn run(a: DemoArgs) -> CliResult {
    let l = io::load_bytes(TRICERATOPS_OFF, Format::Off)?;
    let topo = Topology::new(&l.mesh);
    topo.require_closed_manifold()?;
    if let Some(dir) = &a.output {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        io::write_mesh(&dir.join("triceratops.ply"), &l.mesh, &l.attributes)?;
    }
    print_json(&json!({
        "mesh": "triceratops (bundled, CC0)",
        "info": info_json(&l, &topo),
    }))
}
