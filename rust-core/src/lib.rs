//! # slicekit-core
//!
//! Slice-driven shape analysis (after the thesis digested in `shared/spec`):
//! a flat indexed triangle mesh with connectivity built once ([`mesh`]),
//! file I/O for OBJ/PLY/OFF/STL ([`io`]), and the algorithms built on them.
//!
//! Positions are `glam::DVec3` (f64): the MSP must be rotation invariant to
//! 1e-9 relative and binary PLY doubles must round-trip bit-exactly, which
//! f32 (`Vec3A`) cannot give. Memory is 24 bytes a vertex, small next to the
//! connectivity.

/// `PartialEq`, `Eq` and `PartialOrd` derived from a type's own `Ord`: the
/// heap keys of the algorithms order f64 costs by `total_cmp`, which
/// `#[derive]` cannot express.
macro_rules! order_from_cmp {
    ($($t:ty),+ $(,)?) => {$(
        impl PartialEq for $t {
            fn eq(&self, o: &Self) -> bool {
                self.cmp(o) == std::cmp::Ordering::Equal
            }
        }
        impl Eq for $t {}
        impl PartialOrd for $t {
            fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
                Some(self.cmp(o))
            }
        }
    )+};
}
pub(crate) use order_from_cmp;

/// A xorshift64 generator from `seed` (nonzero): reproducible random unit
/// tests (the integration tests' `common::xorshift` is the same).
#[cfg(test)]
pub(crate) fn xorshift(mut state: u64) -> impl FnMut() -> u64 {
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    }
}

pub mod io;
pub mod mesh;
pub mod msp;
pub mod sdf;
pub mod segment;
pub mod simplify;
pub mod skeleton;

pub use mesh::{Mesh, MeshError, Report, Topology};
