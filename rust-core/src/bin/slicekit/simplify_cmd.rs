//! `slicekit simplify`: QEM progressive mesh with user weighting and local refinement.

use crate::input::{load, print_json};
use crate::msp_cmd::with_bar;
use crate::CliResult;
use clap::{Args, ValueEnum};
use serde_json::json;
use slicekit_core::io::{self, Attributes, Property, ScalarType};
use slicekit_core::mesh::{Mesh, Topology};
use slicekit_core::simplify::{self, refine::ActiveCut, Input, Metric, Params, Schedule, Sequence};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MetricArg {
    /// Garland–Heckbert quadric error on positions.
    Qem,
    /// Position + per-vertex UV quadric (PLY properties u,v / s,t / texture_u,texture_v).
    Attr,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SchemeArg {
    /// One weight ω for a region (Eq. 6.1–6.2).
    Uniform,
    /// Per-vertex weights through the vertex hierarchy (Eq. 6.3).
    Nonuniform,
    /// Baseline: quadrics multiplied by ω (Kho & Garland 2003; Blender/MeshLab behaviour).
    KhoGarland,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ScheduleArg {
    /// Exactly round(ω·n) region vertices at this target.
    Exact,
    /// One sequence for every resolution (≈ ω·n at any size).
    All,
}

#[derive(Args)]
#[command(group(clap::ArgGroup::new("size").required(true).args(["faces", "ratio"])))]
pub struct SimplifyArgs {
    /// Mesh file (manifold and orientable; may be open; flipped faces are turned).
    pub mesh: PathBuf,
    /// Target face count.
    #[arg(long)]
    pub faces: Option<usize>,
    /// Target as a fraction of the input faces (0 < R ≤ 1).
    #[arg(long)]
    pub ratio: Option<f64>,
    /// Error metric.
    #[arg(long, value_enum, default_value_t = MetricArg::Qem)]
    pub metric: MetricArg,
    /// One weight per vertex (1 = no change), one per line, in vertex order.
    #[arg(long, conflicts_with = "region")]
    pub weights: Option<PathBuf>,
    /// Region: vertex indices, one per line.
    #[arg(long, requires = "omega")]
    pub region: Option<PathBuf>,
    /// The region's weight ω ≥ 1: about ω× its vertices.
    #[arg(long)]
    pub omega: Option<f64>,
    /// Weighting scheme (default: uniform for --region, nonuniform for --weights).
    #[arg(long, value_enum)]
    pub scheme: Option<SchemeArg>,
    /// Uniform scheme's schedule.
    #[arg(long, value_enum, default_value_t = ScheduleArg::Exact)]
    pub schedule: ScheduleArg,
    /// Vertices to refine (indices, one per line): local refinement by vertex splits.
    #[arg(long)]
    pub refine: Option<PathBuf>,
    /// Vertex splits for --refine (default: the number of listed vertices).
    #[arg(long)]
    pub splits: Option<usize>,
    /// Never move or remove boundary vertices.
    #[arg(long)]
    pub preserve_boundary: bool,
    /// Output mesh (.obj .ply .off .stl); .ply adds the vertex property orig_id.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also save the progressive-mesh sequence (compact binary) for re-extraction.
    #[arg(long)]
    pub save_pm: Option<PathBuf>,
    /// Print faces, vertices, time (and region counts) as JSON.
    #[arg(long)]
    pub json: bool,
}

fn read_numbers(path: &Path) -> CliResult<Vec<f64>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|(i, l)| {
            l.trim().parse::<f64>().map_err(|_| {
                format!("{}:{}: not a number: {:?}", path.display(), i + 1, l.trim()).into()
            })
        })
        .collect()
}

/// Vertex indices from a file, checked against the vertex count.
pub fn read_indices(path: &Path, nv: usize) -> CliResult<Vec<u32>> {
    let mut out = Vec::new();
    for x in read_numbers(path)? {
        if x.fract() != 0.0 || x < 0.0 || x >= nv as f64 {
            return Err(format!(
                "{}: vertex index {x} out of range (mesh has {nv} vertices)",
                path.display()
            )
            .into());
        }
        out.push(x as u32);
    }
    Ok(out)
}

/// Per-vertex UVs from PLY properties.
fn uvs(attrs: &Attributes, nv: usize) -> Option<Vec<f64>> {
    for (a, b) in [("u", "v"), ("s", "t"), ("texture_u", "texture_v")] {
        if let (Some(u), Some(v)) = (attrs.vertex_property(a), attrs.vertex_property(b)) {
            if u.values.len() == nv && v.values.len() == nv {
                return Some(
                    u.values
                        .iter()
                        .zip(&v.values)
                        .flat_map(|(&x, &y)| [x, y])
                        .collect(),
                );
            }
        }
    }
    None
}

pub fn run(a: SimplifyArgs) -> CliResult {
    let loaded = load(&a.mesh)?;
    let mesh = &loaded.mesh;
    let nv = mesh.n_vertices();
    let target = match (a.faces, a.ratio) {
        (Some(f), _) => {
            if f == 0 {
                return Err("--faces must be ≥ 1".into());
            }
            f
        }
        (None, Some(r)) => {
            if !(r.is_finite() && r > 0.0 && r <= 1.0) {
                return Err(format!("--ratio {r}: must be in (0, 1]").into());
            }
            ((mesh.n_faces() as f64 * r).round() as usize).max(1)
        }
        _ => unreachable!("clap requires one of --faces/--ratio"),
    };
    let uv = uvs(&loaded.attributes, nv);
    let params = Params {
        metric: match a.metric {
            MetricArg::Qem => Metric::Qem,
            MetricArg::Attr => Metric::Attr,
        },
        preserve_boundary: a.preserve_boundary,
        ..Params::default()
    };
    if params.metric == Metric::Attr && uv.is_none() {
        return Err(format!(
            "{}: --metric attr needs per-vertex UVs (PLY vertex properties u,v / s,t / texture_u,texture_v)",
            a.mesh.display()
        )
        .into());
    }
    // Read every side input before the expensive work.
    let region = match &a.region {
        Some(p) => {
            let mut r = vec![false; nv];
            for v in read_indices(p, nv)? {
                r[v as usize] = true;
            }
            Some(r)
        }
        None => None,
    };
    let weights = match &a.weights {
        Some(p) => {
            let w = read_numbers(p)?;
            if w.len() != nv {
                return Err(
                    format!("{}: {} weights for {nv} vertices", p.display(), w.len()).into(),
                );
            }
            Some(w)
        }
        None => None,
    };
    let refine = match &a.refine {
        Some(p) => Some(read_indices(p, nv)?),
        None => None,
    };
    let scheme = a.scheme.unwrap_or(if weights.is_some() {
        SchemeArg::Nonuniform
    } else {
        SchemeArg::Uniform
    });
    if a.omega.is_some() && region.is_none() {
        return Err("--omega needs --region".into());
    }
    if scheme == SchemeArg::Uniform && weights.is_some() {
        return Err("--scheme uniform takes --region R.txt --omega W, not --weights".into());
    }

    let t0 = Instant::now();
    let topo = Topology::new(mesh);
    let mut input = Input::new(mesh, &topo);
    if let Some(uv) = &uv {
        input = input.with_attributes(uv, 2);
    }
    let build = |what: &str| with_bar(what, |p| simplify::build(&input, &params, p));
    let mut info = json!(null);
    let weighted_w: Option<Vec<f64>> = match (&region, &weights) {
        (Some(r), _) => {
            let om = a.omega.unwrap_or(1.0);
            Some(r.iter().map(|&x| if x { om } else { 1.0 }).collect())
        }
        (None, Some(w)) => Some(w.clone()),
        _ => None,
    };
    let (seq, steps): (Sequence, usize) = match (&weighted_w, scheme) {
        (None, _) => {
            let s = build("simplify")?;
            let k = s.steps_for_faces(target);
            (s, k)
        }
        (Some(w), SchemeArg::KhoGarland) => {
            let s = with_bar("simplify", |p| simplify::kho_garland(&input, &params, w, p))?;
            let k = s.steps_for_faces(target);
            (s, k)
        }
        (Some(w), SchemeArg::Nonuniform) => {
            let base = build("base")?;
            let s = with_bar("weighted", |p| {
                simplify::nonuniform(&input, &params, &base, w, p)
            })?;
            let k = s.steps_for_faces(target);
            (s, k)
        }
        (Some(_), SchemeArg::Uniform) => {
            let r = region.as_ref().ok_or("--scheme uniform needs --region")?;
            let base = build("base")?;
            let schedule = match a.schedule {
                ScheduleArg::Exact => Schedule::Exact { faces: target },
                ScheduleArg::All => Schedule::AllResolutions,
            };
            let om = a.omega.unwrap_or(1.0);
            let (s, ui) = with_bar("weighted", |p| {
                simplify::uniform(&input, &params, &base, r, om, schedule, p)
            })?;
            info = serde_json::to_value(&ui)?;
            let k = s.steps_for_faces(target);
            (s, k)
        }
    };
    let build_s = t0.elapsed().as_secs_f64();
    let mut splits_done = 0;
    let ex = match &refine {
        None => seq.extract(steps),
        Some(sel) => {
            let mut cut = ActiveCut::new(&seq, steps);
            splits_done = cut.refine(sel, a.splits.unwrap_or(sel.len()));
            cut.extract()
        }
    };
    let total_s = t0.elapsed().as_secs_f64();
    write(
        &a.output,
        &ex.mesh,
        &ex.orig_id,
        &ex.attributes,
        uv.is_some(),
    )?;
    if let Some(p) = &a.save_pm {
        io::write_atomic(p, &seq.to_bytes())?;
    }
    if a.json {
        let in_region = region
            .as_ref()
            .map(|r| ex.orig_id.iter().filter(|&&v| r[v as usize]).count());
        print_json(&json!({
            "faces": ex.mesh.n_faces(),
            "vertices": ex.mesh.n_vertices(),
            "input_faces": mesh.n_faces(),
            "target_faces": target,
            "sequence_collapses": seq.len(),
            "build_seconds": build_s,
            "seconds": total_s,
            "region_vertices": in_region,
            "region": info,
            "splits": splits_done,
        }))?;
    }
    Ok(())
}

fn write(path: &Path, mesh: &Mesh, orig_id: &[u32], attributes: &[f64], has_uv: bool) -> CliResult {
    let mut attrs = Attributes::default();
    if matches!(io::Format::from_path(path), Ok(io::Format::Ply(_))) {
        attrs.vertex.push(Property::new(
            "orig_id",
            ScalarType::I32,
            orig_id.iter().map(|&v| v as f64).collect(),
        ));
        if has_uv && attributes.len() == 2 * mesh.n_vertices() {
            attrs.vertex.push(Property::new(
                "u",
                ScalarType::F32,
                attributes.iter().step_by(2).copied().collect(),
            ));
            attrs.vertex.push(Property::new(
                "v",
                ScalarType::F32,
                attributes.iter().skip(1).step_by(2).copied().collect(),
            ));
        }
    }
    io::write_mesh(path, mesh, &attrs)?;
    Ok(())
}
