//! `slicekit bench segment DIR`: MSP segmentation on every mesh with ground
//! truth in a folder laid out like the Princeton benchmark (`off/<id>.off`,
//! `seg/<id>/*.seg`), with CGAL's `segmentation_from_sdf_values` at the same
//! part count beside it when the peer is built.

use crate::bench::time;
use crate::peers;
use crate::seg_cmd::read_seg;
use crate::CliResult;
use serde_json::json;
use slicekit_core::io::read_mesh;
use slicekit_core::mesh::Topology;
use slicekit_core::segment::{self, metrics};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const CATEGORIES: [&str; 20] = [
    "Human",
    "Cup",
    "Glasses",
    "Airplane",
    "Ant",
    "Chair",
    "Octopus",
    "Table",
    "Teddy",
    "Hand",
    "Plier",
    "Fish",
    "Bird",
    "Spring",
    "Armadillo",
    "Bust",
    "Mech",
    "Bearing",
    "Vase",
    "Fourleg",
];

struct Row {
    category: &'static str,
    ours: metrics::SegMetrics,
    cgal: Option<metrics::SegMetrics>,
    parts: usize,
    human_parts: f64,
    secs: f64,
}

fn gts(dir: &Path, id: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir.join("seg").join(id))
        .map(|r| {
            r.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == "seg"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

pub fn run(dir: PathBuf, params: segment::Params, as_json: bool) -> CliResult {
    let mut ids: Vec<(u32, String)> = std::fs::read_dir(dir.join("off"))
        .map_err(|e| format!("{}: {e}", dir.join("off").display()))?
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.strip_suffix(".off")
                .and_then(|s| s.parse::<u32>().ok())
                .map(|i| (i, n))
        })
        .collect();
    ids.sort();
    let mut rows = Vec::new();
    let mut out = Vec::new();
    for (id, name) in &ids {
        let g = gts(&dir, &id.to_string());
        if g.is_empty() {
            continue;
        }
        let path = dir.join("off").join(name);
        let l = read_mesh(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let topo = Topology::new(&l.mesh);
        let (secs, seg) = time(1, || segment::segment(&l.mesh, &topo, None, &params));
        let seg = seg.map_err(|e| format!("{}: {e}", path.display()))?;
        let pred: Vec<i64> = seg.finest().iter().map(|&x| x as i64).collect();
        let parts = seg.parts(seg.levels.len() - 1);
        let humans: Vec<Vec<i64>> = g
            .iter()
            .map(|p| read_seg(p, &l.mesh))
            .collect::<CliResult<_>>()?;
        let human_parts = humans
            .iter()
            .map(|h| h.iter().collect::<std::collections::HashSet<_>>().len() as f64)
            .sum::<f64>()
            / humans.len() as f64;
        let ours = metrics::average(
            &humans
                .iter()
                .map(|h| metrics::compare(&l.mesh, &topo, &pred, h))
                .collect::<Vec<_>>(),
        );
        let cgal = peers::cgal_segment(&path, parts.max(2)).ok().map(|labels| {
            metrics::average(
                &humans
                    .iter()
                    .map(|h| metrics::compare(&l.mesh, &topo, &labels, h))
                    .collect::<Vec<_>>(),
            )
        });
        let category = CATEGORIES[((id - 1) / 20) as usize % 20];
        out.push(json!({"id": id, "category": category, "faces": l.mesh.n_faces(), "parts": parts, "human_parts": human_parts,
            "time_s": secs, "ours": ours, "cgal": cgal}));
        rows.push(Row {
            category,
            ours,
            cgal,
            parts,
            human_parts,
            secs,
        });
    }
    if as_json {
        outln!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    let mut by_cat: BTreeMap<&str, Vec<&Row>> = BTreeMap::new();
    for r in &rows {
        by_cat.entry(r.category).or_default().push(r);
    }
    outln!(
        "{:<10} {:>3} | {:>6} {:>6} {:>6} {:>6} {:>6} {:>5} {:>5} {:>6} | {:>6} {:>6} {:>6} {:>6}",
        "category",
        "n",
        "1-RI",
        "HD",
        "CD",
        "GCE",
        "LCE",
        "parts",
        "human",
        "time s",
        "CGAL RI",
        "HD",
        "CD",
        "GCE"
    );
    let line = |name: &str, rs: &[&Row]| {
        let n = rs.len() as f64;
        let m = |f: &dyn Fn(&Row) -> f64| rs.iter().map(|r| f(r)).sum::<f64>() / n;
        let cg: Vec<&metrics::SegMetrics> = rs.iter().filter_map(|r| r.cgal.as_ref()).collect();
        let c = |f: &dyn Fn(&metrics::SegMetrics) -> f64| {
            if cg.is_empty() {
                "-".to_string()
            } else {
                format!(
                    "{:.3}",
                    cg.iter().map(|x| f(x)).sum::<f64>() / cg.len() as f64
                )
            }
        };
        outln!(
            "{:<10} {:>3} | {:>6.3} {:>6.3} {:>6.3} {:>6.3} {:>6.3} {:>5.1} {:>5.1} {:>6.2} | {:>6} {:>6} {:>6} {:>6}",
            name,
            rs.len(),
            m(&|r| r.ours.rand_index),
            m(&|r| r.ours.hamming),
            m(&|r| r.ours.cut_discrepancy.unwrap_or(0.0)),
            m(&|r| r.ours.gce),
            m(&|r| r.ours.lce),
            m(&|r| r.parts as f64),
            m(&|r| r.human_parts),
            m(&|r| r.secs),
            c(&|x| x.rand_index),
            c(&|x| x.hamming),
            c(&|x| x.cut_discrepancy.unwrap_or(0.0)),
            c(&|x| x.gce),
        );
    };
    for (cat, rs) in &by_cat {
        line(cat, rs);
    }
    let all: Vec<&Row> = rows.iter().collect();
    line("overall", &all);
    outln!("metrics averaged over each model's human segmentations, then over models; CGAL = segmentation_from_sdf_values with our part count");
    Ok(())
}
