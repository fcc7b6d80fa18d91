//! `litmus fuzz`: random scenes judged as conformance cases, failures reduced to suite cases.

use std::path::PathBuf;

use clap::Args;

use super::GpuArgs;
use litmus::backend::GpuOptions;
use litmus::error::Result;
use litmus::fuzz::{FuzzOptions, fuzz};

#[derive(Args, Debug)]
#[command(after_help = "\
Each case is a scene generated from the seed and its number alone: the same seed makes the
same scenes on any machine. Batches of 64 run as a suite through the conformance runner
(worker processes: a crash or a hang costs one case) and are judged as `litmus conform`
judges (exactly against the CPU model on lavapipe and SwiftShader, within the spec's bounds on
other drivers, or against --reference-device). A failure is shrunk while it fails the same way
(objects, lights, image size, then numbers rounded) and written to OUT/findings/SIGNATURE/,
one folder per kind of failure (findings.json counts how often each was met):

  litmus fuzz --out fz --cases 500
  litmus fuzz --out fz --minutes 10 --seed 7 --jobs 2
  litmus conform --suite fz/findings --no-builtin --out rerun     the findings as regression cases
  litmus explain fz/findings/SIGNATURE/case.toml --pixel X,Y      a failing pixel, term by term")]
pub struct FuzzArgs {
    /// Output folder: findings/ (one suite case per kind of failure) and findings.json.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// The seed the scenes are generated from.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Stop after this many cases (with --minutes: whichever comes first; without either: 256).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=100_000_000))]
    cases: Option<u64>,
    /// Stop after this many minutes (at the end of a batch).
    #[arg(long, value_name = "M")]
    minutes: Option<f64>,
    /// Worker processes (default: the number of cores).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=256))]
    jobs: Option<u32>,
    /// How to judge the device (as `litmus conform --judge`).
    #[arg(long, value_enum, default_value_t, value_name = "HOW")]
    judge: litmus::profile::Judge,
    /// A second device whose images are the reference (as `litmus conform`).
    #[arg(long, value_name = "NAME|INDEX")]
    reference_device: Option<String>,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// No progress lines.
    #[arg(long)]
    quiet: bool,
}

pub fn run(a: &FuzzArgs, gpu: &GpuArgs) -> Result<()> {
    if let Some(m) = a.minutes {
        if !(m > 0.0 && m.is_finite()) {
            return Err(litmus::Error::input(format!(
                "--minutes {m}: expected a positive number"
            )));
        }
    }
    let opts = FuzzOptions {
        out: a.out.clone(),
        seed: a.seed,
        cases: a
            .cases
            .or(if a.minutes.is_none() { Some(256) } else { None }),
        minutes: a.minutes,
        jobs: a
            .jobs
            .map(|j| j as usize)
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get())),
        judge: a.judge,
        device: gpu.device.first().cloned(),
        reference_device: a.reference_device.clone(),
        validate: GpuOptions::validate_from_env(gpu.validate),
        worker_switches: gpu.worker_switches(),
        quiet: a.quiet,
    };
    let r = fuzz(&opts)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&r).expect("JSON"));
    } else {
        println!(
            "{}: {} cases (seed {}) on {} in {:.1} s: {} failed, {} flaky, {} findings",
            a.out.display(),
            r.cases,
            r.seed,
            r.device,
            r.seconds,
            r.failed,
            r.flaky,
            r.findings.len()
        );
        for f in &r.findings {
            println!(
                "  {} x{}: {} (first: seed {} case {}; {})",
                f.signature,
                f.count,
                a.out.join(&f.file).display(),
                f.seed,
                f.case,
                f.metric
            );
        }
    }
    if r.findings.is_empty() {
        return Ok(());
    }
    Err(litmus::Error::runtime(format!(
        "{} (see {})",
        litmus::progress::count(r.findings.len(), "finding"),
        a.out.join("findings.json").display()
    )))
}
