//! `slicekit eval-seg` (and, with the segmentation, `slicekit segment`).

use crate::input::{load, print_json};
use crate::CliResult;
use clap::Args;
use serde_json::json;
use slicekit_core::io::{self, Attributes, Property, ScalarType};
use slicekit_core::mesh::{Mesh, Topology};
use slicekit_core::segment::{self, metrics};
use std::path::{Path, PathBuf};
use std::time::Instant;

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
    // Gunzipped by the magic bytes, as the mesh readers do.
    let bytes = io::read_file_bytes(path)?;
    let text = String::from_utf8(bytes).map_err(|e| format!("{}: {e}", path.display()))?;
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

/// Segmentation parameters shared by `segment` and `bench segment`.
#[derive(Args, Clone)]
pub struct SegParamArgs {
    /// Levels of the hierarchy.
    #[arg(long, default_value_t = 3)]
    pub levels: usize,
    /// Do not add a level with more parts than this.
    #[arg(long)]
    pub max_parts: Option<usize>,
    /// Fraction of the area above the gradient threshold τ.
    #[arg(long, default_value_t = 0.25)]
    pub area_fraction: f64,
    /// Parts below this fraction of the mesh area merge into a neighbour.
    #[arg(long, default_value_t = 0.005)]
    pub min_part: f64,
    /// Gradient radius, in mean edge lengths.
    #[arg(long, default_value_t = 3.0)]
    pub radius: f64,
    /// Drop boundaries below the largest gap in log-salience (Eq. 4.3).
    #[arg(long)]
    pub salience_gap: bool,
    /// When the finest level has fewer than 3 parts, rebuild with this area fraction (0 = never).
    #[arg(long, default_value_t = 0.30)]
    pub retry_area_fraction: f64,
    /// Adjacent parts whose mean MSP differ by less than this fraction merge (0 = never).
    #[arg(long, default_value_t = 0.03)]
    pub min_thickness_step: f64,
    /// Segment the refined MSP (Eq. 3.3–3.4): part counts nearer a human's, about 1.5× the time.
    #[arg(long)]
    pub refined_msp: bool,
    /// Parts narrower than this many mean edge lengths join a neighbour (0 = never).
    #[arg(long, default_value_t = 2.0)]
    pub min_part_width: f64,
    /// Parts whose shared boundary is less concave than this (mean dihedral, degrees) merge (0 = never).
    #[arg(long, default_value_t = 3.0)]
    pub min_boundary_concavity: f64,
    /// ... except between parts whose mean MSP differ by at least this fraction (0 = no exception).
    #[arg(long, default_value_t = 0.5)]
    pub keep_thickness_step: f64,
    /// Do not close a region that separates nothing along its thinnest vertex's minimum slice.
    #[arg(long)]
    pub no_slice_closing: bool,
    /// Level 1 = the finest level's parts merged below this thickness step (0 = level 1 split top-down).
    #[arg(long, default_value_t = 0.25)]
    pub coarse_step: f64,
    /// Level 1 as split by the coarse step, not as a core (the body) and its limbs.
    #[arg(long)]
    pub no_limbs: bool,
    /// Level 1's boundaries from the levels built at this larger area fraction and 0.05 above it (0 = from the finest level).
    #[arg(long, default_value_t = 0.35)]
    pub coarse_area_fraction: f64,
}

impl SegParamArgs {
    pub fn params(&self) -> segment::Params {
        segment::Params {
            levels: self.levels,
            max_parts: self.max_parts,
            area_fraction: self.area_fraction,
            min_part: self.min_part,
            radius: self.radius,
            salience_gap: self.salience_gap,
            retry_area_fraction: (self.retry_area_fraction > 0.0)
                .then_some(self.retry_area_fraction),
            min_thickness_step: self.min_thickness_step,
            refined_msp: self.refined_msp,
            min_part_width: self.min_part_width,
            min_boundary_concavity_deg: self.min_boundary_concavity,
            keep_thickness_step: self.keep_thickness_step,
            slice_closing: !self.no_slice_closing,
            coarse_step: self.coarse_step,
            core_and_limbs: !self.no_limbs,
            coarse_area_fraction: self.coarse_area_fraction,
            ..Default::default()
        }
    }
}

#[derive(Args)]
pub struct SegmentArgs {
    /// Mesh file (manifold).
    pub mesh: PathBuf,
    #[command(flatten)]
    pub params: SegParamArgs,
    /// Output: .seg (finest level, one label per line in face order) or a mesh
    /// (.ply: face properties `segment`, `quality` — MeshLab's face quality —,
    /// `segment_level_N` and a colour per segment).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// The part tree as JSON.
    #[arg(long)]
    pub tree: Option<PathBuf>,
    /// A folder for level1.seg … levelN.seg and tree.json.
    #[arg(long)]
    pub all_levels: Option<PathBuf>,
    #[command(flatten)]
    pub split: crate::input::SplitArg,
    /// Print a JSON summary.
    #[arg(long)]
    pub json: bool,
}

/// Labels per input polygon (the mesh's triangles carry `face_origin`).
fn seg_text(mesh: &Mesh, labels: &[u32]) -> Vec<u8> {
    let n = mesh
        .face_origin
        .iter()
        .map(|&o| o as usize + 1)
        .max()
        .unwrap_or(0);
    let mut per = vec![0u32; n];
    for (t, &o) in mesh.face_origin.iter().enumerate() {
        per[o as usize] = labels[t];
    }
    let mut s = String::with_capacity(4 * n);
    for l in per {
        s.push_str(&l.to_string());
        s.push('\n');
    }
    s.into_bytes()
}

/// A distinct colour per label (golden-ratio hues).
pub fn label_colors(labels: &[u32]) -> [Property; 3] {
    let mut rgb = [Vec::new(), Vec::new(), Vec::new()];
    for &l in labels {
        let h = (l as f64 * 0.618_033_988_75).fract() * 6.0;
        let x = 1.0 - (h % 2.0 - 1.0).abs();
        let (r, g, b) = match h as u32 {
            0 => (1.0, x, 0.0),
            1 => (x, 1.0, 0.0),
            2 => (0.0, 1.0, x),
            3 => (0.0, x, 1.0),
            4 => (x, 0.0, 1.0),
            _ => (1.0, 0.0, x),
        };
        rgb[0].push((55.0 + 200.0 * r).round());
        rgb[1].push((55.0 + 200.0 * g).round());
        rgb[2].push((55.0 + 200.0 * b).round());
    }
    let [r, g, b] = rgb;
    [
        Property::new("red", ScalarType::U8, r),
        Property::new("green", ScalarType::U8, g),
        Property::new("blue", ScalarType::U8, b),
    ]
}

pub fn run_segment(a: SegmentArgs) -> CliResult {
    let params = a.params.params();
    crate::output::check(a.output.as_deref(), Some("seg"))?;
    let l = load(&a.mesh)?;
    let t0 = Instant::now();
    let topo = Topology::new(&l.mesh);
    // Faces keep their order in the split copy: its labels are the input's.
    let split = a.split.apply(&l.mesh, &topo);
    let (mesh, topo) = split.as_ref().map_or((&l.mesh, &topo), |(m, t)| (m, t));
    let seg = segment::segment(mesh, topo, None, &params)
        .map_err(|e| format!("{}: {e}", a.mesh.display()))?;
    let secs = t0.elapsed().as_secs_f64();
    let finest = seg.finest().to_vec();
    if let Some(o) = &a.output {
        if crate::output::text_ext(o, "seg") {
            io::write_file(o, &seg_text(&l.mesh, &finest))?;
        } else {
            let labels: Vec<f64> = finest.iter().map(|&x| x as f64).collect();
            let mut attrs = Attributes::default();
            attrs
                .face
                .push(Property::new("segment", ScalarType::I32, labels.clone()));
            attrs.face.push(crate::output::quality(labels));
            for (i, lv) in seg.levels.iter().enumerate() {
                attrs.face.push(Property::new(
                    format!("segment_level_{}", i + 1),
                    ScalarType::I32,
                    lv.iter().map(|&x| x as f64).collect(),
                ));
            }
            attrs.face.extend(label_colors(&finest));
            io::write_mesh(o, &l.mesh, &attrs)?;
        }
    }
    let tree_json = serde_json::to_vec_pretty(&seg.tree)?;
    if let Some(t) = &a.tree {
        io::write_file(t, &tree_json)?;
    }
    if let Some(d) = &a.all_levels {
        std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()))?;
        for (i, lv) in seg.levels.iter().enumerate() {
            io::write_atomic(
                &d.join(format!("level{}.seg", i + 1)),
                &seg_text(&l.mesh, lv),
            )?;
        }
        io::write_atomic(&d.join("tree.json"), &tree_json)?;
    }
    if a.json || (a.output.is_none() && a.tree.is_none() && a.all_levels.is_none()) {
        print_json(&json!({
            "faces": l.mesh.n_faces(),
            "levels": seg.levels.len(),
            "parts_per_level": (0..seg.levels.len()).map(|i| seg.parts(i)).collect::<Vec<_>>(),
            "time_s": secs,
        }))?;
    }
    Ok(())
}
