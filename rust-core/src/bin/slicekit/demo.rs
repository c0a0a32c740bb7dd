//! `slicekit demo`: every capability that has landed, on the bundled triceratops.

use crate::info::info_json;
use crate::input::print_json;
use crate::msp_cmd::{field_attributes, stats, write_field};
use crate::render::render_png;
use crate::seg_cmd::label_colors;
use crate::CliResult;
use clap::Args;
use serde_json::json;
use slicekit_core::io::{self, Format};
use slicekit_core::io::{Attributes, Property, ScalarType};
use slicekit_core::mesh::Topology;
use slicekit_core::segment;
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

    let t = Instant::now();
    let seg = segment::segment(
        &l.mesh,
        &topo,
        Some(&field.values()),
        &segment::Params::default(),
    )?;
    let t_seg = t.elapsed().as_secs_f64();
    let finest: Vec<u32> = seg.finest().to_vec();
    let mut seg_attrs = Attributes::default();
    seg_attrs.face.push(Property::new(
        "segment",
        ScalarType::I32,
        finest.iter().map(|&x| x as f64).collect(),
    ));
    seg_attrs.face.extend(label_colors(&finest));
    io::write_mesh(&dir.join("triceratops_segments.ply"), &l.mesh, &seg_attrs)?;

    for (name, attrs) in [
        ("triceratops_msp.png", field_attributes(&field, "msp")),
        (
            "triceratops_msp_refined.png",
            field_attributes(&refined, "msp"),
        ),
        ("triceratops_segments.png", seg_attrs),
    ] {
        io::write_atomic(&dir.join(name), &render_png(&l.mesh, &attrs, 700, None)?)?;
    }

    print_json(&json!({
        "mesh": "triceratops (bundled, CC0, from CGAL's example data)",
        "info": info_json(&l, &topo),
        "msp": {"stats": stats(&field.values()), "time_s": t_msp, "file": dir.join("triceratops_msp.ply")},
        "msp_refined": {"stats": stats(&refined.values()), "time_s": t_ref, "file": dir.join("triceratops_msp_refined.ply")},
        "sdf": {"stats": stats(&sdf), "time_s": t_sdf},
        "segmentation": {"parts_per_level": (0..seg.levels.len()).map(|i| seg.parts(i)).collect::<Vec<_>>(), "time_s": t_seg,
            "file": dir.join("triceratops_segments.ply")},
        "pictures": [dir.join("triceratops_msp.png"), dir.join("triceratops_msp_refined.png"), dir.join("triceratops_segments.png")],
        "next": "look at the .png pictures, or open the .ply files in MeshLab or Blender: MSP colours run blue (thin) to red (thick)",
    }))
}
