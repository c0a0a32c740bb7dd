//! Fuzz the STL reader: parse + validate + topology + re-encode must never panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use slicekit_core::io::{encode, load_bytes, Format};

fuzz_target!(|data: &[u8]| {
    if let Ok(l) = load_bytes(data, Format::Stl { binary: true }) {
        let _ = slicekit_core::mesh::Topology::new(&l.mesh);
        let _ = encode(&l.mesh, &l.attributes, Format::Stl { binary: true });
    }
});
