//! Hierarchical part segmentation from the MSP (thesis Ch. 4, METHOD.md §2),
//! and the benchmark metrics to judge it ([`metrics`]).

pub mod metrics;
