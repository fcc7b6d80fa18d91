//! `litmus deqp`: dEQP's command line (src/conform/deqp.rs), so deqp-runner runs litmus as it
//! runs deqp-vk. dEQP's options are `--deqp-NAME=VALUE`; one litmus does not know is a warning
//! (dEQP has many that mean nothing here), any other unknown option an error as usual.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use super::GpuArgs;
use litmus::conform::deqp::{DeqpOptions, RunMode};
use litmus::error::{Error, Result};
use litmus::gpu::pipeline_cache::CacheAt;

/// The `--deqp-*` options `litmus deqp` takes (the others are warned about and dropped).
pub const KNOWN: [&str; 12] = [
    "--deqp-caselist-file",
    "--deqp-case",
    "--deqp-log-filename",
    "--deqp-log-flush",
    "--deqp-log-images",
    "--deqp-shadercache",
    "--deqp-shadercache-filename",
    "--deqp-shadercache-truncate",
    "--deqp-vk-device-id",
    "--deqp-runmode",
    "--deqp-surface-width",
    "--deqp-surface-height",
];

/// The command line with the `--deqp-*` options litmus does not take removed, each warned
/// about (only after the `deqp` command).
pub fn drop_unknown_deqp_options(args: Vec<std::ffi::OsString>) -> Vec<std::ffi::OsString> {
    let Some(at) = args.iter().position(|a| a == "deqp") else {
        return args;
    };
    let mut out = args[..=at].to_vec();
    for a in &args[at + 1..] {
        let name = a.to_str().and_then(|s| s.split('=').next()).unwrap_or("");
        if name.starts_with("--deqp-") && !KNOWN.contains(&name) {
            eprintln!("litmus: warning: {name}: a dEQP option litmus deqp does not use; ignored");
            continue;
        }
        out.push(a.clone());
    }
    out
}

/// How deqp-vk spells a switch's values.
const ON_OFF: &str = "enable|disable";

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum OnOff {
    Enable,
    Disable,
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum RunModeArg {
    Execute,
    TxtCaselist,
}

#[derive(Args, Debug)]
#[command(after_help = "\
deqp-runner runs litmus as it runs a dEQP binary: its arguments after `--` first, then its own.
`deqp` must be the first of them, since litmus is one binary with many commands:

  deqp-runner run --deqp $(which litmus) --caselist cases.txt --output out \\
      --baseline conform/lavapipe-failures.csv --jobs 2 -- deqp

The case list: `litmus deqp --deqp-runmode=txt-caselist` writes litmus-cases.txt (dEQP's GROUP
and TEST lines); `litmus conform --list` prints the names alone. deqp-runner asks for
litmus.info.renderer, litmus.info.version and litmus.info.extensions before a run, so its
--renderer-check, --version-check and --extensions-check work. docs/conformance.md has the
whole protocol and examples/ci/mesa/ a Mesa-style suite file and GitLab job.")]
pub struct DeqpArgs {
    /// A file of case names, one per line (what deqp-runner writes for each group).
    #[arg(long = "deqp-caselist-file", value_name = "FILE")]
    caselist_file: Vec<PathBuf>,
    /// Cases by dEQP pattern: `*` matches any run of characters; a comma separates patterns.
    #[arg(long = "deqp-case", value_name = "PATTERN")]
    case: Vec<String>,
    /// The QPA log (default: TestResults.qpa in the current folder, as dEQP).
    #[arg(long = "deqp-log-filename", value_name = "FILE")]
    log_filename: Option<PathBuf>,
    /// Flush the log after each case (so a crash leaves the cases before it).
    #[arg(long = "deqp-log-flush", value_enum, default_value = "enable", value_name = ON_OFF)]
    log_flush: OnOff,
    /// A failing case's images (result, reference, error mask) in the log.
    #[arg(long = "deqp-log-images", value_enum, default_value = "enable", value_name = ON_OFF)]
    log_images: OnOff,
    /// Use the pipeline cache (`disable`: as --no-pipeline-cache).
    #[arg(long = "deqp-shadercache", value_enum, default_value = "enable", value_name = ON_OFF)]
    shadercache: OnOff,
    /// The pipeline cache file (deqp-runner gives one per thread; the device's key is appended,
    /// as a suite gives every device the same name); default: litmus's own cache.
    #[arg(long = "deqp-shadercache-filename", value_name = "FILE")]
    shadercache_filename: Option<PathBuf>,
    /// Start from an empty cache file.
    #[arg(long = "deqp-shadercache-truncate", value_enum, default_value = "enable", value_name = ON_OFF)]
    shadercache_truncate: OnOff,
    /// The Vulkan device, counting from 1 as deqp-vk does (the same as --device N-1).
    #[arg(long = "deqp-vk-device-id", value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    vk_device_id: Option<u32>,
    /// `txt-caselist`: write litmus-cases.txt and run nothing.
    #[arg(
        long = "deqp-runmode",
        value_enum,
        default_value = "execute",
        value_name = "MODE"
    )]
    runmode: RunModeArg,
    /// Ignored: each case renders at its own size (a note says so).
    #[arg(long = "deqp-surface-width", value_name = "W")]
    surface_width: Option<u32>,
    /// Ignored: each case renders at its own size (a note says so).
    #[arg(long = "deqp-surface-height", value_name = "H")]
    surface_height: Option<u32>,
    /// Also the cases of this suite folder (repeatable), as `conform --suite`.
    #[arg(long, value_name = "DIR")]
    suite: Vec<PathBuf>,
    /// Only the suites' cases.
    #[arg(long)]
    no_builtin: bool,
    /// How the device is judged, as `conform --judge`.
    #[arg(long, value_enum, default_value_t)]
    judge: litmus::judge::Judge,
    /// Judge against this device's images instead of the CPU model, as `conform --reference-device`.
    #[arg(long, value_name = "NAME|INDEX")]
    reference_device: Option<String>,
}

/// `--deqp-shadercache-truncate=enable`: the cache files made from FILE (one per device) go.
fn truncate_caches(file: &std::path::Path) {
    let (Some(dir), Some(name)) = (file.parent(), file.file_name()) else {
        return;
    };
    let dir = if dir.as_os_str().is_empty() {
        std::path::Path::new(".")
    } else {
        dir
    };
    let prefix = format!("{}.", name.to_string_lossy());
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        if e.file_name().to_string_lossy().starts_with(&prefix) {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

pub fn run(a: &DeqpArgs, gpu: &GpuArgs) -> Result<()> {
    if a.surface_width.is_some() || a.surface_height.is_some() {
        eprintln!(
            "litmus: note: --deqp-surface-width/height ignored: each case renders at the size its scene file gives"
        );
    }
    if a.no_builtin && a.suite.is_empty() {
        return Err(Error::input(
            "--no-builtin: give the cases with --suite DIR",
        ));
    }
    let mut opts = gpu.options();
    if let Some(n) = a.vk_device_id {
        opts.device = litmus::gpu::DeviceChoice::Index(n as usize - 1);
    }
    opts.pipeline_cache = match (a.shadercache, &a.shadercache_filename) {
        (OnOff::Disable, _) => None,
        (OnOff::Enable, Some(f)) => {
            if a.shadercache_truncate == OnOff::Enable {
                truncate_caches(f);
            }
            Some(CacheAt::File(f.clone()))
        }
        (OnOff::Enable, None) => opts.pipeline_cache,
    };
    let reference = a
        .reference_device
        .as_deref()
        .map(|d| litmus::backend::GpuOptions {
            device: litmus::gpu::DeviceChoice::parse(d),
            ..opts.clone()
        });
    let o = DeqpOptions {
        caselist_files: a.caselist_file.clone(),
        patterns: a.case.clone(),
        log: a.log_filename.clone(),
        flush: a.log_flush == OnOff::Enable,
        images: a.log_images == OnOff::Enable,
        runmode: match a.runmode {
            RunModeArg::Execute => RunMode::Execute,
            RunModeArg::TxtCaselist => RunMode::TxtCaselist,
        },
        judge: a.judge,
        reference,
        suites: a.suite.clone(),
        builtin: !a.no_builtin,
        command_line: std::env::args().skip(1).collect::<Vec<_>>().join(" "),
    };
    litmus::conform::deqp::run(&o, &opts)
}
