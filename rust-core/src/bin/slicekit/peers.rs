//! Reference implementations run as separate programs (built from `tests/`
//! against Debian's libcgal-dev / libopenmesh-dev), found beside the
//! workspace's `target/` or through `$SLICEKIT_PEERS`.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Where the peer harness binaries live.
pub fn peer_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("SLICEKIT_PEERS") {
        return PathBuf::from(d);
    }
    // target/<profile>/slicekit → target/peers
    std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().and_then(|p| p.parent()).map(|t| t.join("peers")))
        .unwrap_or_else(|| PathBuf::from("target/peers"))
}

/// Runs a peer: `prog ARGS…`, which prints `key value` lines; returns them.
pub fn run_peer(prog: &str, args: &[&str]) -> Result<Vec<(String, String)>, String> {
    let exe = peer_dir().join(prog);
    if !exe.exists() {
        return Err(format!(
            "{} not built (bash tests/peers/build.sh)",
            exe.display()
        ));
    }
    let out = Command::new(&exe)
        .args(args)
        .output()
        .map_err(|e| format!("{}: {e}", exe.display()))?;
    if !out.status.success() {
        return Err(format!(
            "{prog} failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    Ok(String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| {
            l.split_once(' ')
                .map(|(k, v)| (k.to_string(), v.trim().to_string()))
        })
        .collect())
}

/// CGAL's `sdf_values` time (seconds, computation only) on a mesh file.
pub fn cgal_sdf_seconds(mesh: &Path) -> Result<f64, String> {
    let tmp = crate::peers::plain_off(mesh)?;
    let kv = run_peer("cgal_peer", &["sdf", tmp.to_str().unwrap_or_default()])?;
    let _ = std::fs::remove_file(&tmp);
    kv.iter()
        .find(|(k, _)| k == "sdf_seconds")
        .and_then(|(_, v)| v.parse().ok())
        .ok_or_else(|| "cgal_peer printed no sdf_seconds".to_string())
}

/// The mesh file as a plain OFF file in the temp dir (peers read OFF only).
pub fn plain_off(mesh: &Path) -> Result<PathBuf, String> {
    let l = slicekit_core::io::read_mesh(mesh).map_err(|e| e.to_string())?;
    temp_off(&l.mesh)
}

/// A fresh temp-dir path for a peer's file, e.g. `temp_path("off")`.
pub fn temp_path(ext: &str) -> PathBuf {
    std::env::temp_dir().join(format!(
        "slicekit-peer-{}-{}.{ext}",
        std::process::id(),
        rand_suffix()
    ))
}

/// An in-memory mesh as a plain OFF file in the temp dir.
pub fn temp_off(mesh: &slicekit_core::Mesh) -> Result<PathBuf, String> {
    let p = temp_path("off");
    slicekit_core::io::write_mesh(&p, mesh, &Default::default()).map_err(|e| e.to_string())?;
    Ok(p)
}

fn rand_suffix() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// CGAL's SDF segmentation with `k` clusters and the smoothing strength whose
/// segment count comes closest to `k` (from a grid): a label per face.
pub fn cgal_segment(mesh: &Path, k: usize) -> Result<Vec<i64>, String> {
    let tmp = plain_off(mesh)?;
    let out = tmp.with_extension("seg");
    let r = run_peer(
        "cgal_peer",
        &[
            "segment",
            tmp.to_str().unwrap_or_default(),
            &k.to_string(),
            out.to_str().unwrap_or_default(),
            "match",
        ],
    );
    let _ = std::fs::remove_file(&tmp);
    r?;
    let text = std::fs::read_to_string(&out).map_err(|e| e.to_string())?;
    let _ = std::fs::remove_file(&out);
    text.lines()
        .map(|l| l.trim().parse::<i64>().map_err(|e| e.to_string()))
        .collect()
}
