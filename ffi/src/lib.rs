//! C ABI over `slicekit-core` (issue: C ABI for hosts). Only the version
//! entry point exists so far; the full surface lands with its issue.

/// ABI version of this library; bumped on any incompatible change.
pub const SK_ABI_VERSION: u32 = 1;

/// Returns the ABI version (`SK_ABI_VERSION`).
#[no_mangle]
pub extern "C" fn sk_abi_version() -> u32 {
    SK_ABI_VERSION
}
