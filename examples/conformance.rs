//! Run a filtered set of litmus's conformance cases on the Vulkan device, in this process, and
//! print each case's status: what `litmus conform --filter PATTERN` does, as a library call.
//!
//!     cargo run --release --example conformance ['litmus.lighting.spot.*'] [--suite DIR]
//!
//! Exits 1 if any case fails.

use litmus::{Conformance, DeviceOptions, Status};

fn main() -> Result<(), litmus::Error> {
    let mut args = std::env::args().skip(1);
    let mut pattern = "litmus.lighting.spot.*".to_string();
    let mut suite = None;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--suite" => suite = args.next().map(std::path::PathBuf::from),
            _ => pattern = a,
        }
    }
    let mut run = Conformance::open(&DeviceOptions::default(), suite.as_deref())?;
    println!("{} cases known", run.case_names().len());
    let results = run.run(&pattern)?;
    run.close()?;
    let mut failed = 0;
    for r in &results {
        println!(
            "{:<5} {}  ({})",
            format!("{:?}", r.status),
            r.name,
            r.detail
        );
        failed += usize::from(r.status == Status::Fail);
    }
    let passed = results.iter().filter(|r| r.status == Status::Pass).count();
    println!(
        "{pattern}: {} cases, {passed} passed, {failed} failed, {} skipped",
        results.len(),
        results.len() - passed - failed
    );
    if failed > 0 {
        std::process::exit(1);
    }
    Ok(())
}
