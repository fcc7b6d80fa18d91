//! `litmus conform` and `litmus conform merge`.

use std::path::PathBuf;
use std::time::Duration;

use clap::{Args, Subcommand};

use super::GpuArgs;
use litmus::conform::report::{counts, ok};
use litmus::conform::runner::{self, RunOptions};
use litmus::conform::selection::{Selection, select};
use litmus::conform::worker::ImageMode;
use litmus::error::{Error, Result};

#[derive(Args, Debug)]
#[command(
    args_conflicts_with_subcommands = true,
    after_help = "\
Statuses: Pass, Fail, Crash, Timeout, Skip (unsupported on this device), ExpectedFail (failed and
listed in --baseline), UnexpectedPass (passed but listed), Flake (failed, passed when rerun once).
Exit code 0 only when nothing unexpected happened (no Fail, Crash, Timeout or UnexpectedPass).

Outputs in --out: results.csv, failures.csv (use it as a --baseline), junit.xml, summary.json,
report.html (open in a browser), images/CASE/{reference,result,diff}.png, logs/ (worker stderr).

Examples:
  litmus conform --list --filter 'litmus.raster.*'
  litmus conform --baseline conform/lavapipe-failures.csv --out out
  litmus conform --shard 1/4 --out shard1    ...    litmus conform merge all shard1 shard2 shard3 shard4
  litmus conform --shard auto --out shards/$CI_NODE_INDEX     (GitLab parallel:; Slurm arrays too)
  litmus conform --caselist cases.txt --skips skips.txt --flakes flakes.txt
  litmus conform diff yesterday/ today/                       (exit 1 on regressions)
  litmus conform --filter 'litmus.bug.*' --bundle bundles      (each failing case packed to hand over)
  litmus conform --update-baseline conform/lavapipe-failures.csv
  litmus conform --suite examples/suite --out out             (your own case files, docs/scene-format.md)
  litmus conform --suite examples/suite --update-references   (bless the suite's golden images)"
)]
pub struct ConformArgs {
    #[command(subcommand)]
    merge: Option<MergeCommand>,
    /// How to judge the device: `exact` against the model's image of its driver (lavapipe,
    /// SwiftShader), `spec` within the bounds the Vulkan spec allows any conformant driver
    /// (docs/conformance.md). Default `auto`: exact for a known driver, spec otherwise.
    #[arg(long, value_enum, default_value_t, value_name = "HOW")]
    judge: litmus::judge::Judge,
    /// Judge the device (`--device`) against another device's images instead of the CPU
    /// model's, within the spec's bounds: where two drivers differ beyond what the spec allows.
    #[arg(long, value_name = "NAME|INDEX")]
    reference_device: Option<String>,
    /// A user suite: every *.toml scene file below DIR is a case named by its path
    /// (`lighting/my_spot.toml` is `user.lighting.my_spot`), judged as its [expect] table says
    /// (docs/scene-format.md). Repeatable; the built-in cases run too unless --no-builtin.
    #[arg(long, value_name = "DIR")]
    suite: Vec<PathBuf>,
    /// Leave out the built-in cases: run the --suite cases alone.
    #[arg(long)]
    no_builtin: bool,
    /// Bless: write each selected suite case's device image as its reference image (only the
    /// cases whose [expect.reference] names one), instead of judging it. Review the images,
    /// commit them, and later runs fail where the device's image moved.
    #[arg(long)]
    update_references: bool,
    /// Run only cases whose name matches (glob: *, ? and [...]); repeat to add more.
    #[arg(long, value_name = "GLOB")]
    filter: Vec<String>,
    /// Run only the cases this file names, one a line (deqp-runner's caselist; # comments).
    /// Repeatable; with --filter, the cases both select.
    #[arg(long, value_name = "FILE")]
    caselist: Vec<PathBuf>,
    /// Leave out (not run, not reported) cases matching any regex of this file, one a line,
    /// matched anywhere in the name, as deqp-runner and Mesa's CI *-skips.txt. Repeatable.
    #[arg(long, value_name = "FILE")]
    skips: Vec<PathBuf>,
    /// Known flaky cases (regexes, as --skips): a failure of one is a Flake, which does not
    /// fail the run. Repeatable.
    #[arg(long, value_name = "FILE")]
    flakes: Vec<PathBuf>,
    /// Do not rerun failures once to tell flakes from failures: for runs whose failures come
    /// in bulk (a new driver's first run, a sensitivity measurement), where the reruns would
    /// double the time and find nothing.
    #[arg(long)]
    no_rerun: bool,
    /// On a failure, judge the case's emissive, ambient, diffuse, specular and depth images too,
    /// each against the model's: the metric ends `terms=specular+depth` (what `litmus fuzz`
    /// tells bugs apart by).
    #[arg(long)]
    diagnose_terms: bool,
    /// After the run, write a bundle for each failing case (Fail, Crash, Timeout) into
    /// DIR/CASE: the scene and its files, the device's, the reference's and the difference
    /// image, the worst pixel explained, a RenderDoc capture of the device's frame, `info
    /// --json` and a README.txt with the commands that reproduce it, with litmus and without.
    #[arg(long, value_name = "DIR")]
    bundle: Option<PathBuf>,
    /// With --bundle, bundle at most N failing cases (the first, by name).
    #[arg(long, value_name = "N", default_value_t = 20, requires = "bundle")]
    bundle_max: usize,
    /// After the run, write the baseline it implies to FILE: each failing case with its status.
    /// FILE's entries for cases this run did not select are kept. The run's own verdict is
    /// still judged against --baseline.
    #[arg(long, value_name = "FILE")]
    update_baseline: Option<PathBuf>,
    /// Worker processes running at once. Default: the number of cores.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=256))]
    jobs: Option<u32>,
    /// Run the K-th of N deterministic slices of the (filtered) case list, e.g. 2/4. `auto`
    /// takes K and N from the job engine: GitLab `parallel:`, a Slurm job array, or a
    /// Kubernetes Indexed Job (`auto/N`, N = its completions). See docs/conformance.md.
    #[arg(long, value_name = "K/N|auto", value_parser = litmus::shard::parse)]
    shard: Option<litmus::shard::ShardArg>,
    /// Expected failures, in deqp-runner's failures.csv format (`case,Status` per line).
    #[arg(long, value_name = "FILE")]
    baseline: Option<PathBuf>,
    /// Seconds one case may take before it is a Timeout.
    #[arg(long, default_value_t = 60.0, value_name = "S")]
    timeout: f64,
    /// Which cases keep their reference, result and diff images.
    #[arg(long, default_value = "failed", value_parser = ["failed", "all", "none"])]
    images: String,
    /// Output directory.
    #[arg(long, default_value = "conform-out", value_name = "DIR")]
    out: PathBuf,
    /// Print the selected case names and exit.
    #[arg(long)]
    list: bool,
    /// Print one case's scene file (to run it with `litmus check`) and exit.
    #[arg(long, value_name = "CASE")]
    show: Option<String>,
    /// Run every N-th case of the selection (deqp-runner's --fraction): a quick, deterministic
    /// subset, e.g. for a pre-merge job.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    fraction: Option<u32>,
    /// With --fraction, start at the K-th case (1-based; deqp-runner's --fraction-start).
    #[arg(long, value_name = "K", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    fraction_start: u32,
    /// Before running, the device's name must match REGEX (deqp-runner's --renderer-check): a
    /// lavapipe baseline never runs on another driver by mistake.
    #[arg(long, value_name = "REGEX")]
    renderer_check: Option<String>,
    /// The device's API and driver version (`Vulkan 1.3.230 llvmpipe Mesa 22.3.6 ...`) must
    /// match REGEX (deqp-runner's --version-check).
    #[arg(long, value_name = "REGEX")]
    version_check: Option<String>,
    /// The device's extensions must be exactly those FILE lists, one a line (deqp-runner's
    /// --extensions-check).
    #[arg(long, value_name = "FILE")]
    extensions_check: Option<PathBuf>,
}

#[derive(Subcommand, Debug)]
enum MergeCommand {
    /// Combine shard output directories into exactly what one full run writes.
    Merge(super::MergeArgs),
    /// List every case whose status moved between two runs (regressions, fixes, other
    /// changes, new and removed cases) with both metrics. Exit 1 if any regressed: a case that
    /// now fails the run (Fail, Crash, Timeout, UnexpectedPass, UnexpectedImprovement) and did
    /// not before, or a new case that does.
    Diff {
        /// The earlier run: its output folder or its results.csv.
        old: PathBuf,
        /// The later run.
        new: PathBuf,
        /// Print the moves as JSON on stdout.
        #[arg(long)]
        json: bool,
    },
}

pub fn run(a: &ConformArgs, gpu: &GpuArgs) -> Result<()> {
    match &a.merge {
        Some(MergeCommand::Merge(super::MergeArgs { out, dirs })) => {
            let (rows, meta) = runner::merge(out, dirs)?;
            return finish(&rows, &meta, out);
        }
        Some(MergeCommand::Diff { old, new, json }) => return diff(old, new, *json),
        None => {}
    }
    let selection = Selection {
        filters: a.filter.clone(),
        caselists: a.caselist.clone(),
        skips: a.skips.clone(),
        suites: a.suite.clone(),
        no_builtin: a.no_builtin,
        blessing: a.update_references,
        fraction: a.fraction.map(|n| (n as usize, a.fraction_start as usize)),
    };
    if a.update_references && a.suite.is_empty() {
        return Err(Error::input(
            "--update-references: blesses the golden images of user suites; give them with --suite DIR",
        ));
    }
    if let Some(name) = &a.show {
        return show(&selection, name);
    }
    if !(a.timeout > 0.0 && a.timeout.is_finite()) {
        return Err(Error::input(format!(
            "--timeout {}: expected a positive number of seconds",
            a.timeout
        )));
    }
    let shard = a
        .shard
        .map(litmus::shard::resolve)
        .transpose()?
        .map(|(k, n)| (k as usize, n as usize));
    let (selected, _) = select(&selection, shard)?;
    if a.list {
        for c in &selected {
            println!("{}", c.name);
        }
        return Ok(());
    }
    check_driver(a, gpu)?;
    if let Some(dir) = &a.bundle {
        // Before the run: a mistake here should not cost one.
        if std::fs::symlink_metadata(dir).is_ok_and(|m| !m.is_dir()) {
            return Err(Error::input(format!(
                "--bundle {}: not a folder (give a folder to write the bundles into; it is made if missing)",
                dir.display()
            )));
        }
    }
    let opts = RunOptions {
        cases: None,
        label: "conform",
        deadline: None,
        selection,
        flakes: a.flakes.clone(),
        update_baseline: a.update_baseline.clone(),
        rerun: !a.no_rerun,
        jobs: a
            .jobs
            .map(|j| j as usize)
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get())),
        shard,
        baseline: a.baseline.clone(),
        timeout: Duration::from_secs_f64(a.timeout),
        images: ImageMode::parse(&a.images).expect("clap checked"),
        out: a.out.clone(),
        program: Default::default(),
        gpu: gpu.options(),
        judge: a.judge,
        reference_device: a.reference_device.clone(),
        diagnose_terms: a.diagnose_terms,
        quiet: false,
    };
    let (rows, meta) = runner::run(&opts)?;
    if let Some(dir) = &a.bundle {
        let failing = rows.iter().filter(|r| r.status.is_failure()).count();
        if failing > 0 {
            eprintln!(
                "litmus: note: bundling {} of {failing} failing cases into {}",
                failing.min(a.bundle_max),
                dir.display()
            );
        }
        let (made, left) =
            litmus::bundle::conform_failures(&selected, &rows, &opts, dir, a.bundle_max)?;
        for b in &made {
            println!("bundle: {}", b.join("README.txt").display());
        }
        if left > 0 {
            println!("bundles: {left} more failing cases not bundled (--bundle-max)");
        }
    }
    finish(&rows, &meta, &a.out)
}

/// `--show NAME`: the case's scene file, and the files it needs.
fn show(selection: &Selection, name: &str) -> Result<()> {
    let case = selection
        .cases()?
        .into_iter()
        .find(|c| c.name == name)
        .ok_or_else(|| Error::input(format!("--show {name}: no such case (see --list)")))?;
    match &case.user {
        Some(u) => println!("# {}: {}", case.name, u.file.display()),
        None => println!("# {} (compare: {})", case.name, case.method.describe()),
    }
    for (file, text) in &case.files {
        println!(
            "# needs {file} next to the scene:\n# {}",
            text.trim_end().replace('\n', "\n# ")
        );
    }
    print!("{}", case.text());
    Ok(())
}

/// `--renderer-check`, `--version-check`, `--extensions-check`: the driver is the one meant.
fn check_driver(a: &ConformArgs, gpu: &GpuArgs) -> Result<()> {
    if a.renderer_check.is_none() && a.version_check.is_none() && a.extensions_check.is_none() {
        return Ok(());
    }
    let opts = gpu.options();
    litmus::backend::with_validation(|log| {
        let ctx = litmus::gpu::Context::new(opts.validate, &opts.device, log.clone())?;
        let info = litmus::conform::deqp::driver_info(&ctx);
        println!("renderer: {}", info.renderer);
        println!("version: {}", info.version);
        litmus::conform::deqp::check_driver(
            &info,
            a.renderer_check.as_deref(),
            a.version_check.as_deref(),
            a.extensions_check.as_deref(),
        )
    })
}

fn diff(old: &std::path::Path, new: &std::path::Path, json: bool) -> Result<()> {
    use litmus::conform::diff::{self, Kind};
    let moved = diff::diff(old, new)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&moved).expect("JSON"));
    } else {
        print!("{}", diff::text(&moved, diff::sizes(old, new)?));
    }
    let regressions = moved.iter().filter(|m| m.kind == Kind::Regression).count();
    match regressions {
        0 => Ok(()),
        n => Err(Error::runtime(format!(
            "{} from {} to {}",
            super::count(n, "regression"),
            old.display(),
            new.display()
        ))),
    }
}

fn finish(
    rows: &[litmus::conform::report::Row],
    meta: &litmus::conform::report::Meta,
    out: &std::path::Path,
) -> Result<()> {
    let c = counts(rows);
    let parts: Vec<String> = c
        .iter()
        .filter(|(_, n)| **n > 0)
        .map(|(k, n)| format!("{k} {n}"))
        .collect();
    println!("{} cases: {}", rows.len(), parts.join(", "));
    println!("results: {}", out.join("report.html").display());
    for e in &meta.errors {
        eprintln!("litmus: error: {e}");
    }
    if ok(rows, meta) {
        Ok(())
    } else if !meta.errors.is_empty() {
        Err(Error::runtime(format!(
            "{} error(s) outside the cases (printed above; see {})",
            meta.errors.len(),
            out.join("summary.json").display()
        )))
    } else {
        let n = rows.iter().filter(|r| r.status.is_unexpected()).count();
        Err(Error::runtime(format!(
            "{n} unexpected results (see {})",
            out.join("failures.csv").display()
        )))
    }
}
