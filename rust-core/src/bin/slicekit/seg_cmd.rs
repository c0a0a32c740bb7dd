//! `slicekit eval-seg` (and, with the segmentation, `slicekit segment`).

use crate::input::{load, print_json};
use crate::CliResult;
use clap::Args;
use serde_json::json;
use slicekit_core::mesh::{Mesh, Topology};
use slicekit_core::segment::metrics;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct EvalArgs {
    /// The mesh the segmentations label.
    #[arg(long)]
    pub mesh: PathBuf,
    /// The segmentation to judge (.seg: one integer per line, face order).
    #[arg(long)]
    pub pred: PathBuf,
    /// Ground-truth segmentations (averaged over).
    #[arg(required = true)]
    pub gt: Vec<PathBuf>,
}

/// Reads a `.seg` file: one integer label per input face, mapped to the
/// mesh's triangles through `face_origin`.
pub fn read_seg(path: &Path, mesh: &Mesh) -> CliResult<Vec<i64>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut labels = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        labels.push(t.parse::<i64>().map_err(|_| {
            format!(
                "{}: line {}: '{t}' is not an integer label",
                path.display(),
                i + 1
            )
        })?);
    }
    let polygons = mesh
        .face_origin
        .iter()
        .map(|&o| o as usize + 1)
        .max()
        .unwrap_or(0);
    if labels.len() != polygons {
        return Err(format!(
            "{}: {} labels for a mesh with {} faces",
            path.display(),
            labels.len(),
            polygons
        )
        .into());
    }
    Ok(mesh
        .face_origin
        .iter()
        .map(|&o| labels[o as usize])
        .collect())
}

pub fn eval(a: EvalArgs) -> CliResult {
    let l = load(&a.mesh)?;
    let topo = Topology::new(&l.mesh);
    let pred = read_seg(&a.pred, &l.mesh)?;
    let mut all = Vec::new();
    for g in &a.gt {
        let gt = read_seg(g, &l.mesh)?;
        all.push(metrics::compare(&l.mesh, &topo, &pred, &gt));
    }
    let avg = metrics::average(&all);
    let parts = |s: &[i64]| s.iter().collect::<std::collections::HashSet<_>>().len();
    print_json(&json!({
        "mesh": a.mesh,
        "ground_truths": a.gt.len(),
        "pred_parts": parts(&pred),
        "cut_discrepancy": avg.cut_discrepancy,
        "hamming": avg.hamming,
        "hamming_rm": avg.hamming_rm,
        "hamming_rf": avg.hamming_rf,
        "rand_index_error": avg.rand_index,
        "gce": avg.gce,
        "lce": avg.lce,
    }))
}
