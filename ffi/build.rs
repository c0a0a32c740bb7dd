//! Gives the cdylib a SONAME (`libslicekit.so`), so hosts that link it (the
//! MeshLab plugin, C programs) record that name instead of the build path and
//! find it next to themselves through `$ORIGIN`.
fn main() {
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libslicekit.so");
    }
}
