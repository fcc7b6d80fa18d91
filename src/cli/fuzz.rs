//! `litmus fuzz`: random scenes judged as conformance cases, failures reduced to suite cases.

use std::path::PathBuf;

use clap::{Args, Subcommand};

use super::GpuArgs;
use litmus::error::Result;
use litmus::fuzz::{FuzzOptions, fuzz};

#[derive(Args, Debug)]
#[command(after_help = "\
Each case is a scene generated from the seed and its number alone: the same seed makes the
same scenes on any machine. Batches of 64 are judged on worker processes that live for the
whole run (a crash or a hang costs one case and a fresh worker) as `litmus conform` judges
(exactly against the CPU model on lavapipe and SwiftShader, within the spec's bounds on other
drivers, or against --reference-device). A failure is shrunk while it fails the same way
(objects, lights, image size, then numbers rounded) and written to OUT/findings/SIGNATURE/,
one bundle per kind of failure (findings.json counts how often each was met): the case, the
device's, the model's and the difference image, the worst pixel explained, a RenderDoc
capture and a README.txt with the commands that reproduce it, with litmus and without:

  litmus fuzz --out fz --cases 500
  litmus fuzz --out fz --minutes 10 --seed 7 --jobs 2
  litmus conform --suite fz/findings --no-builtin --out rerun     the findings as regression cases
  litmus explain fz/findings/SIGNATURE/case.toml --pixel X,Y      a failing pixel, term by term

A failure the exact judge finds is judged again within the spec's bounds: one that passes there
is no driver bug but a gap in the model's imitation of the driver (a depth tie decided by the
last bit, say), written to OUT/model-gaps/ and not counted as a finding. A crash, a hang, a
validation message or a lost device is a finding whatever the bounds say. OUT/index.html shows
every finding with its images. Spread a long run over a CI engine's jobs and merge them:

  litmus fuzz --out fz-$CI_NODE_INDEX --shard auto --minutes 30
  litmus fuzz merge fz fz-1 fz-2 fz-3 fz-4

Pipelines: the cases are drawn with the generic pipelines (one per shading mode, looping over
the lights; the same pixels as the specialized ones), which the long-lived workers compile once
and reuse: every generated scene has a light configuration of its own, so specialized pipelines
are compiled nearly a case each (on SwiftShader 3/4 of the time; judging 5-8x slower there,
1.7x on lavapipe). --specialized-pipelines judges the pipelines `litmus render` draws with.")]
#[command(subcommand_negates_reqs = true)]
pub struct FuzzArgs {
    #[command(subcommand)]
    merge: Option<FuzzCommand>,
    /// Output folder: findings/ (one suite case per kind of failure), model-gaps/,
    /// findings.json and index.html.
    #[arg(long, value_name = "DIR", required = true)]
    out: Option<PathBuf>,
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
    judge: litmus::judge::Judge,
    /// A second device whose images are the reference (as `litmus conform`).
    #[arg(long, value_name = "NAME|INDEX")]
    reference_device: Option<String>,
    /// Run the K-th of N slices of the case numbers (case c where c % N = K - 1), e.g. 2/4;
    /// `auto` takes K and N from the job engine (as `litmus conform --shard`). --cases counts
    /// the cases of all shards.
    #[arg(long, value_name = "K/N|auto", value_parser = litmus::shard::parse)]
    shard: Option<litmus::shard::ShardArg>,
    /// Draw each case with pipelines specialized to its light configuration, as `litmus
    /// render` does, instead of the generic ones (slower: a pipeline compiled nearly a case).
    #[arg(long)]
    specialized_pipelines: bool,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// No progress lines.
    #[arg(long)]
    quiet: bool,
}

#[derive(Subcommand, Debug)]
enum FuzzCommand {
    /// Combine the output folders of a sharded run into one: each finding once, counts summed,
    /// the first case met kept; findings.json and index.html as one run writes them.
    Merge {
        #[command(flatten)]
        parts: super::MergeArgs,
        /// Print the merged report as JSON on stdout.
        #[arg(long)]
        json: bool,
    },
}

pub fn run(a: &FuzzArgs, gpu: &GpuArgs) -> Result<()> {
    if let Some(FuzzCommand::Merge {
        parts: super::MergeArgs { out, dirs },
        json,
    }) = &a.merge
    {
        let r = litmus::fuzz::merge(out, dirs)?;
        return report(&r, out, *json);
    }
    let out = a.out.clone().expect("clap requires --out");
    if a.specialized_pipelines && gpu.generic_pipelines {
        return Err(litmus::Error::input(
            "--specialized-pipelines and --generic-pipelines: give one (the generic ones are the default)",
        ));
    }
    if let Some(m) = a.minutes {
        if !(m > 0.0 && m.is_finite()) {
            return Err(litmus::Error::input(format!(
                "--minutes {m}: expected a positive number"
            )));
        }
    }
    let shard = a
        .shard
        .map(litmus::shard::resolve)
        .transpose()?
        .unwrap_or((1, 1));
    let opts = FuzzOptions {
        out: out.clone(),
        shard,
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
        program: Default::default(),
        gpu: gpu.options(),
        reference_device: a.reference_device.clone(),
        specialized_pipelines: a.specialized_pipelines,
        quiet: a.quiet,
    };
    let r = fuzz(&opts)?;
    report(&r, &out, a.json)
}

/// Print the report (text or JSON); exit 1 if it holds findings.
fn report(r: &litmus::fuzz::FuzzReport, out: &std::path::Path, json: bool) -> Result<()> {
    use litmus::fuzz::Class;
    let drivers = r.of(Class::Driver).count();
    if json {
        println!("{}", serde_json::to_string_pretty(r).expect("JSON"));
    } else {
        println!(
            "{}: {} cases (seed {}{}) on {} in {:.1} s: {} failed, {} flaky, {drivers} findings, {} model gaps (see {})",
            out.display(),
            r.cases,
            r.seed,
            r.shard
                .as_ref()
                .map(|k| format!(", shard {k}"))
                .unwrap_or_default(),
            r.device,
            r.seconds,
            r.failed,
            r.flaky,
            r.findings.len() - drivers,
            out.join("index.html").display()
        );
        let t = &r.times;
        if t.judging_s > 0.0 {
            println!(
                "  time: judging {:.1} s ({:.0} cases/s), reducing {:.1} s, bundles {:.1} s",
                t.judging_s,
                r.cases as f64 / t.judging_s,
                t.reducing_s,
                t.bundling_s
            );
        }
        for f in &r.findings {
            println!(
                "  {} x{}: {} (its case from seed {} case {}; {})",
                f.signature,
                f.count,
                out.join(&f.file).display(),
                f.seed,
                f.case,
                f.metric
            );
        }
    }
    if drivers == 0 {
        return Ok(());
    }
    Err(litmus::Error::runtime(format!(
        "{} (see {})",
        litmus::progress::count(drivers, "finding"),
        out.join("findings.json").display()
    )))
}
