//! The integration tests that run on lavapipe alone (the loader's system drivers), one module a
//! concern, all in one binary: one link for the lot. Beside it: tests/drivers (SwiftShader
//! visible to the whole process) and tests/measured (the peak memory of each litmus started).
//! Helpers: tests/common.
//!
//! `cargo test --test it MODULE::` runs one module's tests, `cargo test --test it NAME` one test.

#[path = "../common/mod.rs"]
mod common;

mod bench;
mod capture;
mod dump;
mod explain;
mod faults;
mod gallery;
mod gpu_lighting;
mod layering;
mod parser_fuzz_seeds;
mod raster;
mod reference;
mod slurm;
mod stats;
mod terms;
mod trace;
mod validation;
mod video;
mod view;
