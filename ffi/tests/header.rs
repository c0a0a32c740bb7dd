//! The checked-in header must be what cbindgen generates from the sources.
//! `SLICEKIT_BLESS=1 cargo test -p slicekit-ffi --test header` rewrites it.

use std::path::PathBuf;

#[test]
fn checked_in_header_is_fresh() {
    let crate_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(crate_dir.join("cbindgen.toml")).unwrap();
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_crate(&crate_dir)
        .with_config(config)
        .generate()
        .expect("cbindgen runs")
        .write(&mut generated);
    let path = crate_dir.join("include/slicekit.h");
    if std::env::var_os("SLICEKIT_BLESS").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let on_disk = std::fs::read(&path).unwrap_or_default();
    assert!(
        on_disk == generated,
        "ffi/include/slicekit.h is stale: run `SLICEKIT_BLESS=1 cargo test -p slicekit-ffi --test header` and commit it"
    );
}
