//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// `../shared/data` beside the checkout (or `$SLICEKIT_DATA`), if present.
/// Tests that need it print a SKIP line and return when it is missing.
pub fn data_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("SLICEKIT_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/data"));
    if dir.join("MANIFEST.md").exists() {
        Some(dir)
    } else {
        eprintln!(
            "SKIP: shared data not found at {} (set SLICEKIT_DATA)",
            dir.display()
        );
        None
    }
}

/// A fresh temporary directory for one test.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("slicekit-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A reference harness built by tests/peers/build.sh into target/peers/, if built.
pub fn peer(name: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../target/peers")
        .join(name);
    if p.exists() {
        Some(p)
    } else {
        eprintln!(
            "SKIP: {} not built (bash tests/peers/build.sh)",
            p.display()
        );
        None
    }
}

/// A xorshift64 generator from `seed` (nonzero): reproducible random tests.
pub fn xorshift(mut state: u64) -> impl FnMut() -> u64 {
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    }
}
