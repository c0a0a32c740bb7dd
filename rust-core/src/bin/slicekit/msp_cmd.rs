//! `slicekit msp` (and the shared per-vertex output of `slicekit sdf`).

use crate::input::{load, print_json};
use crate::CliResult;
use clap::Args;
use serde_json::json;
use slicekit_core::io::{self, Attributes, Property, ScalarType};
use slicekit_core::mesh::{Mesh, Topology};
use slicekit_core::msp::{self, MspField};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Args)]
pub struct MspArgs {
    /// Mesh file (manifold; open meshes give flagged open slices).
    pub mesh: PathBuf,
    /// Slice planes per vertex (k, 1..=64).
    #[arg(long, default_value_t = 8)]
    pub slices: usize,
    /// Refine the slices (Eq. 3.3–3.4): slower, fewer artefacts at part tips.
    #[arg(long)]
    pub refine: bool,
    /// How the refinement searches each arc: `backtrack` (the whole step,
    /// then halvings; the first that lowers the objective) or `scan` (evenly
    /// spaced samples, the lowest: twice the slice walks for a 0.3–0.9 %
    /// lower mean objective).
    #[arg(long, value_enum, default_value_t = Search::Backtrack, requires = "refine")]
    pub refine_search: Search,
    #[command(flatten)]
    pub split: crate::input::SplitArg,
    /// Output: .csv (one row per vertex) or a mesh (.ply keeps the values as
    /// vertex properties, the MSP also as `quality` for MeshLab, plus a
    /// blue→red ramp).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Print summary statistics as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `--refine-search` ([`msp::RefineSearch`]).
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Search {
    Backtrack,
    Scan,
}

impl From<Search> for msp::RefineSearch {
    fn from(s: Search) -> Self {
        match s {
            Search::Backtrack => msp::RefineSearch::Backtrack,
            Search::Scan => msp::RefineSearch::Scan,
        }
    }
}

/// A progress bar on stderr when it is a terminal (nothing otherwise), fed by
/// the core's progress callback.
pub fn progress_bar(what: &str) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg:>8} [{bar:40}] {percent:>3}% {elapsed_precise}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    Some(bar)
}

/// Runs `run` with a progress bar (on a terminal) as its progress callback.
pub fn with_bar<T>(what: &str, run: impl FnOnce(Option<msp::Progress>) -> T) -> T {
    let bar = progress_bar(what);
    let tick = |f: f32| {
        if let Some(b) = &bar {
            b.set_position((f * 1000.0) as u64);
        }
        true
    };
    let r = run(bar.as_ref().map(|_| &tick as msp::Progress));
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    r
}

/// Summary statistics of a per-vertex field.
pub fn stats(values: &[f64]) -> serde_json::Value {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return json!(null);
    }
    let q = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
    json!({"min": v[0], "p05": q(0.05), "median": q(0.5), "p95": q(0.95), "max": v[v.len() - 1],
           "mean": v.iter().sum::<f64>() / v.len() as f64})
}

/// Blue → red ramp over [p05, p95] of `values` as uchar `red`, `green`, `blue`.
pub fn color_ramp(values: &[f64]) -> [Property; 3] {
    let mut s: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    s.sort_by(f64::total_cmp);
    let (lo, hi) = if s.is_empty() {
        (0.0, 1.0)
    } else {
        (s[s.len() / 20], s[(s.len() - 1) * 19 / 20])
    };
    let span = if hi > lo { hi - lo } else { 1.0 };
    let mut rgb = [Vec::new(), Vec::new(), Vec::new()];
    for &x in values {
        let t = if x.is_finite() {
            ((x - lo) / span).clamp(0.0, 1.0)
        } else {
            0.0
        };
        // blue (0) → cyan → green → yellow → red (1)
        let (r, g, b) = match t {
            t if t < 0.25 => (0.0, 4.0 * t, 1.0),
            t if t < 0.5 => (0.0, 1.0, 2.0 - 4.0 * t),
            t if t < 0.75 => (4.0 * t - 2.0, 1.0, 0.0),
            t => (1.0, 4.0 - 4.0 * t, 0.0),
        };
        rgb[0].push((r * 255.0f64).round());
        rgb[1].push((g * 255.0f64).round());
        rgb[2].push((b * 255.0f64).round());
    }
    let [r, g, b] = rgb;
    [
        Property::new("red", ScalarType::U8, r),
        Property::new("green", ScalarType::U8, g),
        Property::new("blue", ScalarType::U8, b),
    ]
}

fn check_output(o: Option<&Path>) -> CliResult {
    crate::output::check(o, Some("csv"))
}

fn is_csv(p: &Path) -> bool {
    crate::output::text_ext(p, "csv")
}

/// The MSP field as vertex properties (with a blue → red ramp).
pub fn field_attributes(field: &MspField, value_name: &str) -> Attributes {
    let col = |name: &str, f: &dyn Fn(&msp::VertexMsp) -> f64| {
        Property::new(
            name,
            ScalarType::F64,
            field.vertices.iter().map(f).collect(),
        )
    };
    let mut attrs = Attributes::default();
    attrs.vertex.push(col(value_name, &|v| v.msp));
    attrs.vertex.push(crate::output::quality(field.values()));
    attrs.vertex.push(col("msp_dev", &|v| v.dev));
    attrs.vertex.push(col("msp_nx", &|v| v.normal.x));
    attrs.vertex.push(col("msp_ny", &|v| v.normal.y));
    attrs.vertex.push(col("msp_nz", &|v| v.normal.z));
    attrs.vertex.push(col("msp_cx", &|v| v.centroid.x));
    attrs.vertex.push(col("msp_cy", &|v| v.centroid.y));
    attrs.vertex.push(col("msp_cz", &|v| v.centroid.z));
    attrs.vertex.push(Property::new(
        "msp_open",
        ScalarType::U8,
        field.vertices.iter().map(|v| v.open as u8 as f64).collect(),
    ));
    attrs.vertex.extend(color_ramp(&field.values()));
    attrs
}

/// Writes the MSP field: CSV rows or a mesh with vertex properties.
pub fn write_field(out: &Path, mesh: &Mesh, field: &MspField, value_name: &str) -> CliResult {
    if is_csv(out) {
        let mut s = Vec::with_capacity(96 * field.vertices.len());
        writeln!(s, "vertex,{value_name},dev,nx,ny,nz,cx,cy,cz,open")?;
        for (i, v) in field.vertices.iter().enumerate() {
            writeln!(
                s,
                "{i},{},{},{},{},{},{},{},{},{}",
                v.msp,
                v.dev,
                v.normal.x,
                v.normal.y,
                v.normal.z,
                v.centroid.x,
                v.centroid.y,
                v.centroid.z,
                v.open as u8
            )?;
        }
        io::write_file(out, &s)?;
        return Ok(());
    }
    io::Format::from_path(out)?;
    let attrs = field_attributes(field, value_name);
    io::write_mesh(out, mesh, &attrs)?;
    Ok(())
}

pub fn run(a: MspArgs) -> CliResult {
    let params = msp::Params {
        slices: a.slices,
        refine: a.refine,
        refine_search: a.refine_search.into(),
        ..Default::default()
    };
    params.validate()?;
    check_output(a.output.as_deref())?;
    let l = load(&a.mesh)?;
    let t0 = Instant::now();
    let topo = Topology::new(&l.mesh);
    let split = a.split.apply(&l.mesh, &topo);
    let (mesh, topo) = split.as_ref().map_or((&l.mesh, &topo), |(m, t)| (m, t));
    let mut field = with_bar("MSP", |p| msp::compute(mesh, topo, &params, p))
        .map_err(|e| format!("{}: {e}", a.mesh.display()))?;
    field.vertices.truncate(l.mesh.n_vertices());
    let secs = t0.elapsed().as_secs_f64();
    if let Some(o) = &a.output {
        write_field(o, &l.mesh, &field, "msp")?;
    }
    if a.json || a.output.is_none() {
        let values = field.values();
        let devs: Vec<f64> = field.vertices.iter().map(|v| v.dev).collect();
        print_json(&json!({
            "vertices": l.mesh.n_vertices(),
            "faces": l.mesh.n_faces(),
            "slices": a.slices,
            "refined": a.refine,
            "open_slices": field.vertices.iter().filter(|v| v.open).count(),
            "msp": stats(&values),
            "dev": stats(&devs),
            "time_s": secs,
            "threads": rayon::current_num_threads(),
        }))?;
    }
    Ok(())
}

#[derive(Args)]
pub struct SdfArgs {
    /// Mesh file (closed manifold for meaningful values).
    pub mesh: PathBuf,
    /// Rays per vertex.
    #[arg(long, default_value_t = 30)]
    pub rays: usize,
    /// Cone opening angle, degrees.
    #[arg(long, default_value_t = 120.0)]
    pub cone: f64,
    #[command(flatten)]
    pub split: crate::input::SplitArg,
    /// Output: .csv (`vertex,sdf`) or a mesh (.ply: `sdf` and `quality` properties + ramp).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Print summary statistics as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run_sdf(a: SdfArgs) -> CliResult {
    let params = slicekit_core::sdf::Params {
        rays: a.rays,
        cone_deg: a.cone,
    };
    check_output(a.output.as_deref())?;
    let l = load(&a.mesh)?;
    let t0 = Instant::now();
    let topo = Topology::new(&l.mesh);
    let split = a.split.apply(&l.mesh, &topo);
    let (mesh, topo) = split.as_ref().map_or((&l.mesh, &topo), |(m, t)| (m, t));
    let mut sdf = with_bar("SDF", |p| {
        slicekit_core::sdf::compute(mesh, topo, &params, p)
    })
    .map_err(|e| format!("{}: {e}", a.mesh.display()))?;
    sdf.truncate(l.mesh.n_vertices());
    let secs = t0.elapsed().as_secs_f64();
    if let Some(o) = &a.output {
        if is_csv(o) {
            let mut s = Vec::with_capacity(24 * sdf.len());
            writeln!(s, "vertex,sdf")?;
            for (i, v) in sdf.iter().enumerate() {
                writeln!(s, "{i},{v}")?;
            }
            io::write_file(o, &s)?;
        } else {
            let mut attrs = Attributes::default();
            attrs
                .vertex
                .push(Property::new("sdf", ScalarType::F64, sdf.clone()));
            attrs
                .vertex
                .push(crate::output::quality(sdf.iter().copied()));
            attrs.vertex.extend(color_ramp(&sdf));
            io::write_mesh(o, &l.mesh, &attrs)?;
        }
    }
    if a.json || a.output.is_none() {
        print_json(&json!({
            "vertices": l.mesh.n_vertices(),
            "faces": l.mesh.n_faces(),
            "rays": a.rays,
            "missed": sdf.iter().filter(|v| !v.is_finite()).count(),
            "sdf": stats(&sdf),
            "time_s": secs,
            "threads": rayon::current_num_threads(),
        }))?;
    }
    Ok(())
}
