//! `slicekit bench msp`: MSP / refined MSP / SDF times and peak memory, and
//! CGAL's `sdf_values` on the same mesh in the same run when its harness exists.

use crate::bench::time;
use crate::input::load;
use crate::peers;
use crate::CliResult;
use serde_json::json;
use slicekit_core::mesh::{shapes, Mesh, Topology};
use slicekit_core::{msp, sdf};
use std::path::PathBuf;

pub struct Opts {
    pub meshes: Vec<PathBuf>,
    pub reps: usize,
    pub refine: bool,
    pub subdivide: u32,
    pub msp_only: bool,
    pub json: bool,
}

/// `VmRSS` and `VmHWM` (peak) of this process in bytes, from /proc.
fn rss() -> Option<(u64, u64)> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let field = |k: &str| {
        s.lines()
            .find(|l| l.starts_with(k))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse::<u64>().ok())
            .map(|kb| kb * 1024)
    };
    Some((field("VmRSS:")?, field("VmHWM:")?))
}

/// Resets the peak-RSS counter (Linux: `echo 5 > /proc/self/clear_refs`).
fn reset_peak() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// Peak bytes above the resident size before `f` ran.
fn peak_above<T>(f: impl FnOnce() -> T) -> (Option<u64>, T) {
    reset_peak();
    let before = rss();
    let r = f();
    let after = rss();
    (
        before
            .zip(after)
            .map(|((b, _), (_, hwm))| hwm.saturating_sub(b)),
        r,
    )
}

/// `slicekit bench msp-peak`: prints the MSP's peak bytes above the loaded
/// mesh (`subdivide` midpoint levels applied) and its topology.
pub fn peak_here(path: &std::path::Path, subdivide: u32) -> CliResult {
    let mut mesh = load(path)?.mesh;
    for _ in 0..subdivide.min(3) {
        mesh = shapes::subdivide_midpoint(&mesh);
    }
    let topo = Topology::new(&mesh);
    // Start the worker threads (stacks, malloc arenas) before measuring.
    rayon::broadcast(|_| std::hint::black_box(vec![0u8; 64]));
    let (peak, f) = peak_above(|| msp::compute(&mesh, &topo, &msp::Params::default(), None));
    f?;
    outln!("{}", peak.ok_or("no /proc/self/status")?);
    Ok(())
}

/// The MSP's peak memory above the loaded mesh, measured in a fresh process
/// (`slicekit bench msp-peak`). In this one, memory that earlier runs freed
/// is reused without raising the resident size: glibc's malloc raises its
/// mmap threshold to the largest block freed, so later large arrays come from
/// the heap, and the peak read 0–212 B/face for the same MSP depending on
/// what ran before. The child keeps the threshold fixed at its 128 KiB
/// default (`MALLOC_MMAP_THRESHOLD_`), so every large array is fresh pages.
fn peak_in_child(path: &std::path::Path, subdivide: u32) -> Option<u64> {
    let out = std::process::Command::new(std::env::current_exe().ok()?)
        .args(["bench", "msp-peak", "--subdivide", &subdivide.to_string()])
        .arg(path)
        .env("MALLOC_MMAP_THRESHOLD_", "131072")
        .env(
            "RAYON_NUM_THREADS",
            rayon::current_num_threads().to_string(),
        )
        .stderr(std::process::Stdio::null())
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    String::from_utf8(out.stdout).ok()?.trim().parse().ok()
}

/// Least-squares slope of log t against log F.
fn exponent(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (xs, ys): (Vec<f64>, Vec<f64>) = points.iter().map(|(f, t)| (f.ln(), t.ln())).unzip();
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let cov: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let var: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    cov / var
}

pub fn run(o: Opts) -> CliResult {
    let mut rows = Vec::new();
    if !o.json {
        outln!(
            "{:<30} {:>8} {:>8} {:>10} {:>9} {:>10} {:>8} {:>8} {:>9} {:>4}",
            "mesh",
            "faces",
            "topo s",
            "MSP k=8 s",
            "perim. s",
            "refined s",
            "SDF s",
            "CGAL s",
            "MSP B/face",
            "thr"
        );
    }
    for path in &o.meshes {
        let base = load(path)?.mesh;
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut scaling = Vec::new();
        let mut mesh = base;
        for level in 0..=o.subdivide.min(3) {
            if level > 0 {
                mesh = shapes::subdivide_midpoint(&mesh);
            }
            let label = if level == 0 {
                name.clone()
            } else {
                format!("{name} ÷{}", 4u32.pow(level))
            };
            let row = bench_one(&mesh, &label, path, level, !o.msp_only, &o)?;
            scaling.push((
                mesh.n_faces() as f64,
                row["msp_s"].as_f64().unwrap_or(f64::NAN),
            ));
            rows.push(row);
        }
        if scaling.len() > 1 && !o.json {
            outln!(
                "  {name}: MSP time ∝ F^{:.2} over {} sizes",
                exponent(&scaling),
                scaling.len()
            );
        }
    }
    if o.json {
        outln!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        outln!("median of {}; times exclude reading; MSP B/face = peak memory above the loaded mesh and topology, in a fresh process", o.reps);
    }
    Ok(())
}

fn bench_one(
    mesh: &Mesh,
    label: &str,
    path: &std::path::Path,
    level: u32,
    peers: bool,
    o: &Opts,
) -> CliResult<serde_json::Value> {
    let threads = rayon::current_num_threads();
    let peers_too = peers && level == 0;
    let (t_topo, topo) = time(o.reps, || Topology::new(mesh));
    let peak = peak_in_child(path, level);
    // One untimed run first, as when the peak was read in this process: the
    // timed runs then all find the allocator warm.
    let _ = msp::compute(mesh, &topo, &msp::Params::default(), None);
    let (t_msp, f) = time(o.reps, || {
        msp::compute(mesh, &topo, &msp::Params::default(), None)
    });
    f.map_err(|e| format!("{label}: {e}"))?;
    // The perimeters, plane normals and open flags alone (no second walk for
    // centroids and c_dev): what the segmentation computes.
    let (t_perim, f) = time(o.reps, || {
        msp::compute(
            mesh,
            &topo,
            &msp::Params {
                slice_stats: false,
                ..Default::default()
            },
            None,
        )
    });
    f.map_err(|e| format!("{label}: {e}"))?;
    let t_ref = if o.refine {
        let (t, r) = time(o.reps, || {
            msp::compute(
                mesh,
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
    let t_sdf = if o.msp_only {
        None
    } else {
        let (t, s) = time(o.reps, || {
            sdf::compute(mesh, &topo, &sdf::Params::default(), None)
        });
        s?;
        Some(t)
    };
    let cgal = if peers_too {
        Some(peers::cgal_sdf_seconds(path))
    } else {
        None
    };
    let bpf = peak.map(|b| b as f64 / mesh.n_faces() as f64);
    if !o.json {
        let opt = |t: Option<f64>| t.map_or("-".to_string(), |t| format!("{t:.3}"));
        outln!(
            "{:<30} {:>8} {:>8.3} {:>10.3} {:>9.3} {:>10} {:>8} {:>8} {:>9} {:>4}",
            label,
            mesh.n_faces(),
            t_topo,
            t_msp,
            t_perim,
            opt(t_ref),
            opt(t_sdf),
            opt(cgal.as_ref().and_then(|c| c.as_ref().ok().copied())),
            bpf.map_or("-".into(), |b| format!("{b:.0}")),
            threads
        );
        if let Some(Err(e)) = &cgal {
            outln!("  (CGAL: {e})");
        }
    }
    Ok(
        json!({"mesh": label, "faces": mesh.n_faces(), "topology_s": t_topo, "msp_s": t_msp,
        "msp_perimeters_only_s": t_perim, "refined_msp_s": t_ref, "sdf_s": t_sdf, "cgal_sdf_s": cgal.and_then(|c| c.ok()),
        "msp_peak_bytes_per_face": bpf, "threads": threads}),
    )
}
