//! `slicekit bench …`: speed numbers printed from one run, peers beside ours
//! where a peer exists. Targets live here, never in timed unit tests.

use crate::CliResult;
use clap::{Args, Subcommand};
use serde_json::json;
use slicekit_core::io::{self, Attributes, Format, PlyEncoding};
use slicekit_core::mesh::{shapes, Topology};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub what: BenchWhat,
}

#[derive(Subcommand)]
pub enum BenchWhat {
    /// MSP, refined MSP and SDF times per mesh (and CGAL's SDF when its harness is built).
    Msp {
        /// Mesh files.
        #[arg(required = true)]
        meshes: Vec<PathBuf>,
        /// Repetitions (the median is reported).
        #[arg(long, default_value_t = 3)]
        reps: usize,
        /// Skip the refined MSP.
        #[arg(long)]
        no_refine: bool,
        /// Also time midpoint subdivisions of each mesh (1..=3 levels: 4×, 16×, 64× faces)
        /// and fit the scaling exponent of MSP time in the face count.
        #[arg(long, default_value_t = 0)]
        subdivide: u32,
        /// Skip SDF and CGAL (MSP only).
        #[arg(long)]
        msp_only: bool,
        #[arg(long)]
        json: bool,
    },
    /// The MSP's peak memory on one mesh, in this fresh process: bytes above
    /// the loaded mesh and topology (`bench msp` runs it per mesh).
    #[command(hide = true)]
    MspPeak {
        mesh: PathBuf,
        /// Midpoint subdivisions applied first.
        #[arg(long, default_value_t = 0)]
        subdivide: u32,
    },
    /// Segmentation on a Princeton-benchmark folder (off/, seg/): the four metrics per
    /// category and overall, and CGAL's SDF segmentation beside it.
    Segment {
        /// Folder with `off/<id>.off` and `seg/<id>/*.seg`.
        dir: PathBuf,
        #[command(flatten)]
        params: crate::seg_cmd::SegParamArgs,
        #[arg(long)]
        json: bool,
    },
    /// Simplification: our sequence build, fresh decimation and re-extraction vs OpenMesh
    /// and meshoptimizer at the same face count, with two-sided surface distances.
    Simplify {
        /// Mesh files.
        #[arg(required = true)]
        meshes: Vec<PathBuf>,
        /// Target as a fraction of the faces.
        #[arg(long, default_value_t = 0.01)]
        ratio: f64,
        /// Also run midpoint subdivisions (1..=3 levels: 4×, 16×, 64× faces).
        #[arg(long, default_value_t = 0)]
        subdivide: u32,
        /// Sample points per surface for the distance.
        #[arg(long, default_value_t = 100_000)]
        samples: usize,
        /// Repetitions (the median is reported).
        #[arg(long, default_value_t = 1)]
        reps: usize,
        #[arg(long)]
        json: bool,
    },
    /// Skeletons: ours (MSP included) vs CGAL's mean-curvature-flow skeleton, same run:
    /// time, nodes, branches, fraction of nodes inside the surface.
    Skeleton {
        /// Mesh files.
        #[arg(required = true)]
        meshes: Vec<PathBuf>,
        /// Skip CGAL.
        #[arg(long)]
        no_peer: bool,
        /// Repetitions, ours and CGAL's alternating (the medians are reported).
        #[arg(long, default_value_t = 1)]
        reps: usize,
        /// Ours with one branch per limb (`slicekit skeleton --parts`: the
        /// segmentation beside the degeneration) instead of the threshold.
        #[arg(long)]
        parts: bool,
        #[arg(long)]
        json: bool,
    },
    /// Hole filling: caps cut off unit icospheres (68 to 698 rim edges), each closed by a fan,
    /// by a refined patch and, when its harness is built, by CGAL's
    /// `triangulate_refine_and_fair_hole`: time, new vertices, smallest angle, mean radius of
    /// the new vertices (1 = the sphere restored).
    Holes {
        /// Repetitions (the median is reported).
        #[arg(long, default_value_t = 1)]
        reps: usize,
        #[arg(long)]
        json: bool,
    },
    /// Read speed: a generated 1.3 M-face binary PLY (and any meshes given).
    Io {
        /// Extra mesh files to time.
        meshes: Vec<PathBuf>,
        /// Repetitions (the median is reported).
        #[arg(long, default_value_t = 5)]
        reps: usize,
        #[arg(long)]
        json: bool,
    },
}

pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Median wall time of `reps` calls of `f`, in seconds.
pub fn time<T>(reps: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..reps.max(1) {
        let t = Instant::now();
        last = Some(f());
        times.push(t.elapsed().as_secs_f64());
    }
    (median(times), last.unwrap())
}

pub fn run(a: BenchArgs) -> CliResult {
    match a.what {
        BenchWhat::Io { meshes, reps, json } => bench_io(meshes, reps, json),
        BenchWhat::Holes { reps, json } => bench_holes(reps, json),
        BenchWhat::Skeleton {
            meshes,
            no_peer,
            reps,
            parts,
            json,
        } => crate::bench_skeleton::run(&meshes, no_peer, reps, parts, json),
        BenchWhat::Simplify {
            meshes,
            ratio,
            subdivide,
            samples,
            reps,
            json,
        } => crate::bench_simplify::run(&meshes, ratio, subdivide.min(3), samples, reps, json),
        BenchWhat::MspPeak { mesh, subdivide } => crate::bench_msp::peak_here(&mesh, subdivide),
        BenchWhat::Segment { dir, params, json } => {
            crate::bench_seg::run(dir, params.params(), json)
        }
        BenchWhat::Msp {
            meshes,
            reps,
            no_refine,
            subdivide,
            msp_only,
            json,
        } => crate::bench_msp::run(crate::bench_msp::Opts {
            meshes,
            reps,
            refine: !no_refine,
            subdivide,
            msp_only,
            json,
        }),
    }
}

fn bench_holes(reps: usize, as_json: bool) -> CliResult {
    use slicekit_core::mesh::{fill_holes_with, FillParams, Patch};
    let mut rows = Vec::new();
    let mut cgal_error = None;
    for (level, z) in [(4u32, 0.7), (5, 0.5), (6, 0.5), (7, 0.7), (7, 0.3)] {
        let s = shapes::icosphere(1.0, level);
        let (m, _) = s.select_faces(|f| s.corners(f).iter().all(|p| p.z <= z));
        let topo = Topology::new(&m);
        for (kind, patch) in [("fan", Patch::Fan), ("refined", Patch::Refined)] {
            let params = FillParams {
                max_edges: 100_000,
                patch,
                max_area_fraction: f64::INFINITY,
            };
            let (t, (f, _)) = time(reps, || fill_holes_with(&m, &topo, &params));
            rows.push(hole_row(&m, &f, topo.boundary_edges.len(), kind, t));
        }
        // CGAL in the same run (its new faces and vertices are appended too).
        // Once it has failed (not built, say) it is not tried again.
        if cgal_error.is_none() {
            match cgal_holes(&m) {
                Ok((t, f)) => rows.push(hole_row(&m, &f, topo.boundary_edges.len(), "CGAL", t)),
                Err(e) => cgal_error = Some(e),
            }
        }
    }
    if as_json {
        outln!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        outln!(
            "{:>9} {:>8} {:>9} {:>9} {:>10} {:>11} {:>9}",
            "rim edges",
            "patch",
            "faces+",
            "vertices+",
            "min angle",
            "mean radius",
            "s"
        );
        for r in &rows {
            outln!(
                "{:>9} {:>8} {:>9} {:>9} {:>9.1}° {:>11.3} {:>9.3}",
                r["rim_edges"].as_u64().unwrap_or(0),
                r["patch"].as_str().unwrap_or(""),
                r["faces_added"].as_u64().unwrap_or(0),
                r["vertices_added"].as_u64().unwrap_or(0),
                r["smallest_angle_deg"].as_f64().unwrap_or(f64::NAN),
                r["mean_radius"].as_f64().unwrap_or(f64::NAN),
                r["seconds"].as_f64().unwrap_or(f64::NAN)
            );
        }
        outln!("ours: median of {reps}, CGAL (triangulate_refine_and_fair_hole, its defaults): one run; a unit sphere's cap above z (0.7, 0.5, 0.5, 0.7, 0.3 at subdivision levels 4–7) removed");
        if let Some(e) = cgal_error {
            outln!("(CGAL: {e})");
        }
    }
    Ok(())
}

/// A `bench holes` row: `filled` is `holed` with the patch appended.
fn hole_row(
    holed: &slicekit_core::Mesh,
    filled: &slicekit_core::Mesh,
    rim_edges: usize,
    patch: &str,
    seconds: f64,
) -> serde_json::Value {
    let new = &filled.positions[holed.n_vertices()..];
    let faces = holed.n_faces()..filled.n_faces();
    json!({
        "rim_edges": rim_edges, "patch": patch, "seconds": seconds,
        "faces_added": faces.len(), "vertices_added": new.len(),
        "smallest_angle_deg": slicekit_core::mesh::geometry::smallest_angle(filled, faces).to_degrees(),
        "mean_radius": new.iter().map(|p| p.length()).sum::<f64>() / new.len().max(1) as f64,
    })
}

/// CGAL's hole filling of `holed` (all holes): its time and the filled mesh.
fn cgal_holes(holed: &slicekit_core::Mesh) -> Result<(f64, slicekit_core::Mesh), String> {
    let input = crate::peers::temp_off(holed)?;
    let output = crate::peers::temp_path("off");
    let kv = crate::peers::run_peer(
        "cgal_peer",
        &[
            "holes",
            input.to_str().unwrap_or_default(),
            output.to_str().unwrap_or_default(),
        ],
    );
    let filled = io::read_mesh(&output).map_err(|e| e.to_string());
    let _ = (std::fs::remove_file(&input), std::fs::remove_file(&output));
    let t = kv?
        .iter()
        .find(|(k, _)| k == "holes_seconds")
        .and_then(|(_, v)| v.parse().ok())
        .ok_or("cgal_peer printed no holes_seconds")?;
    Ok((t, filled?.mesh))
}

fn bench_io(meshes: Vec<PathBuf>, reps: usize, as_json: bool) -> CliResult {
    let dir = std::env::temp_dir().join(format!("slicekit-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let big = shapes::icosphere(1.0, 8);
    let mut files = Vec::new();
    for (name, format) in [
        (
            "icosphere_1m_binary.ply",
            Format::Ply(PlyEncoding::BinaryLittleEndian),
        ),
        ("icosphere_1m_ascii.ply", Format::Ply(PlyEncoding::Ascii)),
        ("icosphere_1m.off", Format::Off),
        ("icosphere_1m.obj", Format::Obj),
        ("icosphere_1m.stl", Format::Stl { binary: true }),
    ] {
        let p = dir.join(name);
        io::write_atomic(&p, &io::encode(&big, &Attributes::default(), format)?)?;
        files.push(p);
    }
    files.extend(meshes);
    let mut rows = Vec::new();
    for p in &files {
        let bytes = std::fs::metadata(p)?.len();
        let (t_read, l) = time(reps, || io::read_mesh(p));
        let l = l?;
        let (t_topo, _) = time(reps, || Topology::new(&l.mesh));
        rows.push(json!({
            "file": p.file_name().map(|n| n.to_string_lossy().into_owned()),
            "faces": l.mesh.n_faces(),
            "bytes": bytes,
            "read_validate_s": t_read,
            "topology_s": t_topo,
            "mb_per_s": bytes as f64 / 1e6 / t_read,
        }));
    }
    let _ = std::fs::remove_dir_all(&dir);
    if as_json {
        outln!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        outln!(
            "{:<32} {:>9} {:>11} {:>13} {:>11} {:>8}",
            "file",
            "faces",
            "bytes",
            "read+valid s",
            "topology s",
            "MB/s"
        );
        for r in &rows {
            outln!(
                "{:<32} {:>9} {:>11} {:>13.3} {:>11.3} {:>8.0}",
                r["file"].as_str().unwrap_or(""),
                r["faces"],
                r["bytes"],
                r["read_validate_s"].as_f64().unwrap_or(0.0),
                r["topology_s"].as_f64().unwrap_or(0.0),
                r["mb_per_s"].as_f64().unwrap_or(0.0)
            );
        }
        outln!(
            "threads: {}, median of {reps}",
            rayon::current_num_threads()
        );
    }
    Ok(())
}
