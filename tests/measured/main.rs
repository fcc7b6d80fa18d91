//! The integration tests that measure each litmus they start: exit code, time and peak memory
//! (tests/common's run_measured). They have a binary of their own because the peak wait4
//! reports for a child counts the memory the test process had resident when it started the
//! child: beside the tests that render in-process (tests/it), a refused input's 20 MiB read as
//! 300. This binary does no Vulkan or image work of its own.
//!
//! `cargo test --test measured MODULE::` runs one module's tests.

#[path = "../common/mod.rs"]
mod common;

mod bad_input;
mod untrusted;
