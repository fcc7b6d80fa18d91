//! Conformance cases and a grade on worker processes, from a program of one's own: what `litmus
//! conform` and `litmus grade` do, crash-proof and in parallel, as library calls. The workers
//! are the litmus binary (`litmus conform-worker`, found beside this program or on PATH, or
//! named as the first argument), spoken to in the types of `litmus::conform::protocol`; this
//! program is never started as one (if it were, it would say so and exit 3, and the run would
//! count crashed workers).
//!
//!     cargo build && cargo run --example workers [PATH/TO/litmus]
//!
//! Exits 1 if a case fails or the grade does not find the mistakes examples/grade/first.glsl
//! holds.

use litmus::backend::GpuOptions;
use litmus::conform::Status;
use litmus::conform::protocol::WorkerProgram;
use litmus::conform::runner::{self, RunOptions};
use litmus::conform::selection::Selection;
use litmus::grade::{GradeOptions, Verdict};

fn main() -> Result<(), litmus::Error> {
    let first = std::env::args().nth(1);
    if first.as_deref() == Some("conform-worker") {
        eprintln!("examples/workers was started as a conformance worker: it never should be");
        std::process::exit(3);
    }
    let program = match &first {
        Some(p) => WorkerProgram::at(std::path::Path::new(p)),
        None => WorkerProgram::default(),
    };
    println!("workers: {}", program.path()?.display());
    let scratch = litmus::files::Scratch::new("example-workers")?;

    // The spot light's cases, two workers at a time.
    let run = RunOptions {
        selection: Selection {
            filters: vec!["litmus.lighting.spot.*".into()],
            ..Selection::default()
        },
        jobs: 2,
        out: scratch.path().join("conform"),
        program: program.clone(),
        gpu: GpuOptions {
            validate: true,
            ..GpuOptions::default()
        },
        quiet: true,
        ..RunOptions::default()
    };
    let (rows, meta) = runner::run(&run)?;
    let passed = rows.iter().filter(|r| r.status == Status::Pass).count();
    println!(
        "conformance on {}: {passed}/{} passed",
        meta.device,
        rows.len()
    );

    // A student's function with three mistakes, graded on workers that compile it once each.
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/grade/first.glsl");
    let grade = litmus::grade::run(&GradeOptions {
        jobs: 2,
        program,
        gpu: GpuOptions {
            validate: true,
            ..GpuOptions::default()
        },
        quiet: true,
        ..GradeOptions::new(file, scratch.path().join("grade"))
    })?;
    let failing: Vec<&str> = grade
        .terms
        .iter()
        .filter(|t| t.verdict == Verdict::Fail)
        .map(|t| t.term)
        .collect();
    println!(
        "grade of examples/grade/first.glsl: {} probes, failing: {}",
        grade.probes,
        failing.join(", ")
    );
    if passed != rows.len() || rows.is_empty() || failing != ["specular", "attenuation", "spot"] {
        std::process::exit(1);
    }
    Ok(())
}
