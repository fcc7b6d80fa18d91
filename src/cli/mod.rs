//! The command line: a thin layer over the library: parse, call, print. It must not open
//! devices or measure anything itself (that is `backend`, `bench`, ...). Exit codes: 0 ok,
//! 1 runtime failure, 2 bad input (clap's usage errors are 2 as well).

mod baseline;
mod bench;
mod check;
mod compare;
mod conform;
mod deqp;
mod dump;
mod explain;
mod export;
mod figures;
mod fuzz;
mod gallery;
mod grade;
mod info;
mod lint;
mod progress;
mod render;
#[cfg(feature = "view")]
mod view;

use gallery::{GalleryArgs, gallery};
use lint::{LintArgs, lint};
use render::{RenderArgs, render};

use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, Parser, Subcommand, ValueEnum};

pub use litmus::backend::Backend;
use litmus::backend::GpuOptions;
use litmus::error::{Error, Result};
use litmus::footprint::Footprint;
use litmus::gpu::DeviceChoice;
use litmus::scene::{self, Scene, Shading, Term};

const ABOUT: &str = "An explicit Vulkan renderer of the OpenGL standard lighting model \
(emissive + ambient + diffuse + Blinn-Phong specular; directional, point and spot lights; \
flat, Gouraud and Phong shading), rendering offscreen to PNG.";

const AFTER_HELP: &str = "\
Examples:
  litmus                                   render the built-in scene to ./litmus.png
  litmus render examples/default.toml -o out.png --shading gouraud --size 1024x768
  litmus info                              list Vulkan devices and the limits litmus uses
  litmus render scene.toml --backend cpu   the same image from the CPU reference model
  litmus check scene.toml --diff heat.png  render on both backends, compare, exit 1 if they disagree
  litmus compare a.png b.png --json        differences between two images
  litmus dump examples/default.toml --frames 120 --orbit 360 --out frames
  litmus dump scene.toml --frames 64 --sweep material.brass.shininess=1:128 --out sweep
  litmus gallery --out gallery             the lecture's figures as contact sheets + index.html
  litmus conform --filter 'litmus.lighting.spot.*' --out out    a slice of the conformance suite
  litmus fuzz --out fz --cases 512         random scenes judged as cases; failures reduced to fz/findings/
  litmus dump --frames 48 --orbit 360 --out orbit --video orbit.mp4   the frames as a video too
  litmus grade --template > mine.glsl      a starting file for your own lighting function
  litmus grade mine.glsl --html report     your function judged term by term, its mistake named
  litmus export amber --out amber          every case as an Amber script (amber, the Vulkan CTS)
  litmus render --shader mine.glsl         any command, lit by your function (view: live)
  litmus bench                             init, first frame, steady frame, PNG encode; GPU vs CPU
  litmus bench examples/default.toml --json   the same figures for any scene file
  litmus --driver-file /usr/lib/chromium/vk_swiftshader_icd.json --device SwiftShader conform --out ss
                                           the suite on a second driver (SwiftShader, from chromium)
  litmus check scene.toml --device llvmpipe --device SwiftShader --diff heat.png   two devices compared
  litmus check scene.toml --judge spec     judged by the Vulkan spec's bounds, as for an unknown driver

Environment:
  LITMUS_VALIDATE=1   same as --validate
  VK_ADD_DRIVER_FILES=ICD.json   the Vulkan loader's: another driver (what --driver-file sets)
  LITMUS_FAULT_AT=N   testing: the N-th Vulkan creation or allocation fails (docs/errors.md)
  LITMUS_MISUSE=pipeline,leak   testing: a deliberate validation error or leak (docs/errors.md)
  LITMUS_STALL_LOADING=CASE   testing: a conformance worker hangs loading CASE (*SUFFIX: any ending so; docs/security.md)
  RUST_LOG=debug      more logging (warnings are shown by default)

Exit codes: 0 ok, 1 runtime failure (the message says what to install or do), 2 bad input
(the message names the file, line or key).";

#[derive(Parser, Debug)]
#[command(name = "litmus", version, about = ABOUT, after_help = AFTER_HELP)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    gpu: GpuArgs,
}

/// The folders a `merge` joins (`conform merge`, `dump merge`, `fuzz merge`): the parts are
/// found as shard::find_parts finds them, each read back as shard::read_part reads it.
#[derive(Args, Debug)]
struct MergeArgs {
    /// The merged folder (new, or empty).
    out: PathBuf,
    /// The parts' output folders, or folders holding them below (as CI artifacts arrive).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
}

#[derive(Args, Debug, Clone)]
struct GpuArgs {
    /// Enable the Khronos validation layer; any warning or error makes the command exit 1.
    #[arg(long, global = true)]
    validate: bool,
    /// Vulkan device to use: its index or part of its name (see `litmus info`). Default: the
    /// first suitable one. `check` takes it twice to compare two devices.
    #[arg(long, global = true, value_name = "NAME|INDEX")]
    device: Vec<String>,
    /// Add a Vulkan driver by its ICD manifest (repeatable), beside the system's: sets the
    /// loader's VK_ADD_DRIVER_FILES before it starts. SwiftShader from Debian's chromium:
    /// /usr/lib/chromium/vk_swiftshader_icd.json
    #[arg(long, global = true, value_name = "ICD.json")]
    driver_file: Vec<PathBuf>,
    /// Log every Vulkan object created and destroyed and every command recorded, in order, to
    /// FILE (stderr without one).
    #[arg(long, global = true, value_name = "FILE", num_args = 0..=1, default_missing_value = "-")]
    trace: Option<PathBuf>,
    /// Memory a render may use (e.g. 512M, 4G); a larger image fails at once with a message.
    /// Default: half of the available memory.
    #[arg(long, global = true, value_name = "SIZE", value_parser = litmus::memory::parse_bytes)]
    max_memory: Option<u64>,
    /// Draw with the generic pipelines, which loop over the lights the frame uniforms hold,
    /// instead of pipelines specialized to the scene's light configuration (count, kinds,
    /// viewer, two-sided). The same pixels, more shader work: for study and for checking.
    #[arg(long, global = true)]
    generic_pipelines: bool,
    /// Do not load or save the persistent pipeline cache (by default
    /// $XDG_CACHE_HOME/litmus/pipelines-*.bin, else ~/.cache/litmus/, one file per device and
    /// driver build). A damaged or foreign file is ignored with a warning either way.
    #[arg(long, global = true)]
    no_pipeline_cache: bool,
    /// Light with your own GLSL instead of litmus's: a file defining
    /// `vec4 light_and_material(vec3 p, vec3 n, vec3 v)` against litmus's uniforms (`litmus
    /// grade --template` prints one to start from; docs/grading.md). It replaces
    /// shaders/lighting.glsl in every shading mode; the CPU model stays litmus's, so `check`
    /// and `conform` judge your function against it.
    #[arg(
        long,
        global = true,
        value_name = "FILE.glsl",
        conflicts_with = "mistake"
    )]
    shader: Option<PathBuf>,
    /// Light with one of the catalogue's known mistakes instead (docs/mistakes.md; `litmus
    /// grade --catalogue` lists them): what the mistake looks like.
    #[arg(long, global = true, value_name = "NAME")]
    mistake: Option<String>,
    /// The function `--shader` or `--mistake` named, compiled (`load_function`).
    #[arg(skip)]
    function: Option<std::sync::Arc<litmus::gpu::LightingFunction>>,
}

impl GpuArgs {
    /// The options for a command that uses one device (the first `--device`; `one_device`
    /// has refused a second one).
    fn options(&self) -> GpuOptions {
        self.options_for(self.device.first().map(String::as_str))
    }

    fn options_for(&self, device: Option<&str>) -> GpuOptions {
        GpuOptions {
            validate: GpuOptions::validate_from_env(self.validate),
            device: device.map(DeviceChoice::parse).unwrap_or_default(),
            max_memory: self.max_memory,
            generic_pipelines: self.generic_pipelines,
            capture: None,
            function: self.function.clone(),
            pipeline_cache: if self.no_pipeline_cache {
                None
            } else {
                litmus::gpu::pipeline_cache::default_dir()
                    .map(litmus::gpu::pipeline_cache::CacheAt::Dir)
            },
        }
    }

    /// Compile the function `--shader` or `--mistake` names (its errors are the user's: a
    /// FILE:LINE:COL input error), before any device is opened.
    fn load_function(&mut self) -> Result<()> {
        self.function = match (&self.shader, &self.mistake) {
            (Some(file), _) => Some(litmus::gpu::LightingFunction::user(file)?),
            (None, Some(name)) => Some(litmus::gpu::LightingFunction::mistake(name)?),
            (None, None) => None,
        };
        Ok(())
    }

    /// An input error if `--device` was given more than once to a command that uses one.
    fn one_device(&self, command: &str) -> Result<()> {
        if self.device.len() > 1 {
            return Err(Error::input(format!(
                "--device given {} times: `{command}` uses one device (only `check` compares two)",
                self.device.len()
            )));
        }
        Ok(())
    }
}

/// Make each `--driver-file` known to the Vulkan loader before anything starts it: prepended
/// to VK_ADD_DRIVER_FILES (which conformance workers inherit). Input errors for a file that is
/// missing or is not an ICD manifest.
fn add_driver_files(files: &[PathBuf]) -> Result<()> {
    if files.is_empty() {
        return Ok(());
    }
    let mut paths = Vec::new();
    for f in files {
        let shown = f.display();
        let text = litmus::files::read_option_text("--driver-file", f, litmus::files::Kind::List)?;
        let json: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
            Error::input(format!(
                "--driver-file {shown}: not JSON (line {}): {e}; expected a Vulkan ICD manifest",
                e.line()
            ))
        })?;
        if json
            .get("ICD")
            .and_then(|i| i.get("library_path"))
            .is_none()
        {
            return Err(Error::input(format!(
                "--driver-file {shown}: not a Vulkan ICD manifest (no \"ICD\": {{ \"library_path\": ... }})"
            )));
        }
        // The loader resolves relative library paths against the manifest's folder; an
        // absolute manifest path keeps that true for workers started elsewhere.
        let abs = std::fs::canonicalize(f)
            .map_err(|e| Error::input(format!("--driver-file {shown}: {e}")))?;
        paths.push(abs.into_os_string());
    }
    if let Some(old) = std::env::var_os("VK_ADD_DRIVER_FILES").filter(|v| !v.is_empty()) {
        paths.push(old);
    }
    let joined =
        std::env::join_paths(paths).map_err(|e| Error::input(format!("--driver-file: {e}")))?;
    // SAFETY: called from main before any thread is started or the loader is loaded.
    unsafe { std::env::set_var("VK_ADD_DRIVER_FILES", joined) };
    Ok(())
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Render a scene file to a PNG (no SCENE: the built-in default scene).
    Render(RenderArgs),
    /// List Vulkan devices with the properties, limits and features litmus relies on.
    Info(info::InfoArgs),
    /// Benchmark both backends on a scene (default: a 25,000-triangle sphere): init, first frame, steady frame, PNG.
    Bench(bench::BenchArgs),
    /// Compare two PNG images: channel differences, PSNR, coverage mismatches, a heatmap.
    Compare(compare::CompareArgs),
    /// Render a scene on the GPU and on the CPU reference model and check that they agree.
    Check(check::CheckArgs),
    /// Render an animation or parameter sweep to a folder of frames (pipelined, resumable).
    Dump(dump::DumpArgs),
    /// Render the lecture's figures as labeled contact sheets with an index.html.
    Gallery(GalleryArgs),
    /// Check scene files without rendering (exit 2 on an error).
    ///
    /// Syntax, keys, ranges, meshes and MTL files, with the warnings a render would give. No
    /// device is opened (its limits are checked when rendering). Exit 0 when every file is
    /// valid, 2 otherwise.
    Lint(LintArgs),
    /// Explain one pixel term by term: coverage, depth test, snapping, weights, the lighting
    /// equation light by light, the UNORM value, and the device's pixel beside the model's.
    Explain(explain::ExplainArgs),
    /// Run the conformance suite: named cases on the device and the CPU model, CTS-style
    /// compares, deqp-runner-style statuses, baselines and outputs (`conform merge` for shards).
    Conform(conform::ConformArgs),
    /// Run conformance cases as a dEQP binary does (deqp-runner's protocol): `Test case` lines
    /// and statuses on stdout, a QPA log; deqp-runner runs it as it runs deqp-vk.
    Deqp(deqp::DeqpArgs),
    /// Show a scene live in a window: orbit, hot reload on save, shading keys, a UI to edit the
    /// lights and materials, any pixel explained with a click.
    #[cfg(feature = "view")]
    View(view::ViewArgs),
    /// Generate random scenes, judge each as a conformance case, and reduce every failure to
    /// a small suite case in OUT/findings/.
    Fuzz(fuzz::FuzzArgs),
    /// Grade your own lighting function (GLSL) against the model, term by term, and name the
    /// mistake of a failing term.
    Grade(grade::GradeArgs),
    /// Write cases as scripts other tools run: `export amber`, Amber scripts (Google's amber,
    /// the Vulkan CTS's dEQP-VK amber tests) that draw what litmus draws and expect what the
    /// model expects.
    Export(export::ExportArgs),
    /// (internal) A conformance worker process, started by `litmus conform`, `grade` and
    /// `fuzz`: it reads its configuration and then its cases on stdin (conform/protocol.rs).
    #[command(hide = true)]
    ConformWorker,
}

impl Command {
    fn name(&self) -> &'static str {
        match self {
            Command::Render(_) => "render",
            Command::Info(_) => "info",
            Command::Bench(_) => "bench",
            Command::Compare(_) => "compare",
            Command::Check(_) => "check",
            Command::Dump(_) => "dump",
            Command::Gallery(_) => "gallery",
            Command::Lint(_) => "lint",
            Command::Explain(_) => "explain",
            #[cfg(feature = "view")]
            Command::View(_) => "view",
            Command::Deqp(_) => "deqp",
            Command::Conform(_) => "conform",
            Command::Fuzz(_) => "fuzz",
            Command::Grade(_) => "grade",
            Command::Export(_) => "export",
            Command::ConformWorker => "conform-worker",
        }
    }
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub(super) enum ShadingArg {
    /// One color per triangle, lit at its first vertex with the face normal.
    Flat,
    /// Lit per vertex, colors interpolated.
    Gouraud,
    /// Lit per fragment with the interpolated normal.
    Phong,
    /// The diffuse color, no lighting.
    Unlit,
}

impl From<ShadingArg> for Shading {
    fn from(s: ShadingArg) -> Shading {
        match s {
            ShadingArg::Flat => Shading::Flat,
            ShadingArg::Gouraud => Shading::Gouraud,
            ShadingArg::Phong => Shading::Phong,
            ShadingArg::Unlit => Shading::Unlit,
        }
    }
}

pub(super) fn parse_size(s: &str) -> std::result::Result<(u32, u32), String> {
    let bad = || format!("expected WIDTHxHEIGHT such as 640x480, found `{s}`");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    let max = scene::format::MAX_IMAGE_SIDE as u32;
    if w == 0 || h == 0 || w > max || h > max {
        return Err(format!("each side must be in 1..={max}, found {w}x{h}"));
    }
    Ok((w, h))
}

/// Parse the command line, run, print errors; returns the process exit code.
/// Every message litmus prints on stderr starts `litmus: LEVEL:` (error, warning, note), so a
/// log scanner or a user's grep finds them alike (docs/errors.md).
fn init_logging() {
    use std::io::Write;
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn"))
        .format(|buf, record| {
            let level = match record.level() {
                log::Level::Error => "error",
                log::Level::Warn => "warning",
                log::Level::Info => "note",
                log::Level::Debug => "debug",
                log::Level::Trace => "trace",
            };
            writeln!(buf, "litmus: {level}: {}", record.args())
        })
        .init();
}

/// The global GPU options (clap ids) each command uses; any other given to it is refused, and
/// hidden from its --help. Commands not listed use them all.
const GPU_OPTIONS_USED: [(&[&str], &[&str]); 10] = [
    // A worker's device options come in its configuration (conform/protocol.rs).
    (&["conform-worker"], &["trace"]),
    (&["compare"], &["max_memory"]),
    (&["lint"], &["max_memory"]),
    (&["info"], &["validate", "driver_file"]),
    (&["dump", "merge"], &[]),
    (&["conform", "merge"], &[]),
    (&["grade", "merge"], &[]),
    (&["conform", "diff"], &[]),
    // export opens no device (it reads the chosen one's properties and compiles the shaders):
    // it takes the switches the conformance workers are given, --no-pipeline-cache to no effect.
    (
        &["export", "amber"],
        &[
            "validate",
            "device",
            "driver_file",
            "max_memory",
            "generic_pipelines",
            "no_pipeline_cache",
            "shader",
            "mistake",
        ],
    ),
    // grade's own FILE is the lighting function: not --shader or --mistake.
    (&["grade"], GPU_OPTION_IDS.split_at(7).0),
];

const GPU_OPTION_IDS: [&str; 9] = [
    "validate",
    "device",
    "driver_file",
    "trace",
    "max_memory",
    "generic_pipelines",
    "no_pipeline_cache",
    "shader",
    "mistake",
];

/// The option of a GPU argument id, as typed.
fn gpu_flag(id: &str) -> &'static str {
    match id {
        "validate" => "validate",
        "device" => "device",
        "driver_file" => "driver-file",
        "trace" => "trace",
        "max_memory" => "max-memory",
        "generic_pipelines" => "generic-pipelines",
        "shader" => "shader",
        "mistake" => "mistake",
        _ => "no-pipeline-cache",
    }
}

/// The command line's definition, with the GPU options a command does not use hidden from its
/// help. They are global, so clap would list them under every command; a command that has an
/// argument of the same id keeps its own (clap does not propagate a global over it), so each
/// unused one gets a hidden stand-in, which `refuse_unused_gpu_options` then refuses.
fn command() -> clap::Command {
    use clap::{Arg, ArgAction, CommandFactory};
    let mut cmd = Cli::command();
    for (path, used) in GPU_OPTIONS_USED {
        let stand_ins: Vec<Arg> = GPU_OPTION_IDS
            .iter()
            .filter(|id| !used.contains(id))
            .map(|id| {
                let a = Arg::new(*id).long(gpu_flag(id)).hide(true);
                match *id {
                    "validate" | "generic_pipelines" | "no_pipeline_cache" => {
                        a.action(ArgAction::SetTrue)
                    }
                    // The same value types as the globals': clap hands a value given here on
                    // to the global of the same id.
                    "trace" => a
                        .num_args(0..=1)
                        .default_missing_value("-")
                        .value_parser(clap::value_parser!(PathBuf))
                        .action(ArgAction::Set),
                    "max_memory" => a
                        .value_parser(litmus::memory::parse_bytes)
                        .action(ArgAction::Set),
                    "shader" => a
                        .value_parser(clap::value_parser!(PathBuf))
                        .action(ArgAction::Set),
                    "mistake" => a.action(ArgAction::Set),
                    "driver_file" => a
                        .value_parser(clap::value_parser!(PathBuf))
                        .action(ArgAction::Append),
                    _ => a.action(ArgAction::Append),
                }
            })
            .collect();
        cmd = match path {
            [name] => cmd.mut_subcommand(*name, |sub| sub.args(stand_ins)),
            [name, inner] => cmd.mut_subcommand(*name, |sub| {
                sub.mut_subcommand(*inner, |sub| sub.args(stand_ins))
            }),
            _ => unreachable!("commands are one or two words"),
        };
    }
    cmd
}

/// An input error for a GPU option given to a command that does not use it, before the
/// command's name (`cli.gpu`) or after it (the hidden stand-ins, in its matches).
fn refuse_unused_gpu_options(cli: &Cli, matches: &clap::ArgMatches) -> Result<()> {
    // The command's words, as matched: `dump merge`, `info`, ...
    let mut path = Vec::new();
    let mut m = matches;
    while let Some((name, sub)) = m.subcommand() {
        path.push(name);
        m = sub;
    }
    let Some((_, used)) = GPU_OPTIONS_USED.iter().find(|(p, _)| *p == path.as_slice()) else {
        return Ok(());
    };
    // Given before the command's name or after it (to a stand-in), the value is in `cli.gpu`.
    let g = &cli.gpu;
    let given = [
        g.validate,
        !g.device.is_empty(),
        !g.driver_file.is_empty(),
        g.trace.is_some(),
        g.max_memory.is_some(),
        g.generic_pipelines,
        g.no_pipeline_cache,
        g.shader.is_some(),
        g.mistake.is_some(),
    ];
    let unused: Vec<String> = GPU_OPTION_IDS
        .iter()
        .zip(given)
        .filter(|(id, given)| *given && !used.contains(id))
        .map(|(id, _)| format!("--{}", gpu_flag(id)))
        .collect();
    let name = path.join(" ");
    match unused.as_slice() {
        [] => Ok(()),
        flags => Err(Error::input(format!(
            "`litmus {name}` does not use {} (see `litmus {name} --help`)",
            flags.join(", ")
        ))),
    }
}

pub fn main() -> i32 {
    init_logging();
    litmus::progress::set_reporter(Box::new(progress::Stderr));
    let args = deqp::drop_unknown_deqp_options(std::env::args_os().collect());
    let parsed = command()
        .try_get_matches_from(args)
        .and_then(|m| <Cli as clap::FromArgMatches>::from_arg_matches(&m).map(|c| (c, m)));
    let (mut cli, matches) = match parsed {
        Ok(c) => c,
        Err(e) if e.use_stderr() => {
            // clap's message starts `error: `; the usage and the hint follow it.
            eprint!("litmus: {}", e.render());
            return 2;
        }
        Err(e) => {
            // --help and --version, on stdout.
            let _ = e.print();
            return 0;
        }
    };
    litmus::memory::set_max_memory(cli.gpu.max_memory);
    // An option the command does not take is refused before anything is written (the trace
    // file among them).
    if let Err(e) = refuse_unused_gpu_options(&cli, &matches) {
        eprintln!("litmus: error: {e}");
        return e.exit_code();
    }
    if let Some(path) = &cli.gpu.trace {
        if path.as_os_str() == "-" {
            litmus::gpu::trace::enable(Box::new(std::io::stderr()));
        } else {
            match std::fs::File::create(path) {
                Ok(f) => litmus::gpu::trace::enable(Box::new(std::io::BufWriter::new(f))),
                Err(e) => {
                    eprintln!(
                        "litmus: error: --trace {}: cannot create: {e}",
                        path.display()
                    );
                    return 2;
                }
            }
        }
    }
    let result = add_driver_files(&cli.gpu.driver_file)
        .and_then(|()| cli.gpu.load_function())
        .and_then(|()| match &cli.command {
            Some(Command::Check(_)) => Ok(()),
            Some(Command::Render(_)) | None => cli.gpu.one_device("render"),
            Some(c) => cli.gpu.one_device(c.name()),
        });
    let result = result.and_then(|()| match cli.command {
        None => render(
            &RenderArgs {
                output: PathBuf::from("litmus.png"),
                ..Default::default()
            },
            &cli.gpu,
        ),
        Some(Command::Render(ref a)) => render(a, &cli.gpu),
        Some(Command::Info(ref a)) => info::run(a, &cli.gpu.options()),
        Some(Command::Bench(ref a)) => bench::run(a, &cli.gpu.options()),
        Some(Command::Compare(ref a)) => compare::run_compare(a),
        Some(Command::Check(ref a)) => check::run_check(
            a,
            &cli.gpu.options(),
            cli.gpu.device.get(1).map(|d| cli.gpu.options_for(Some(d))),
        ),
        Some(Command::Conform(ref a)) => conform::run(a, &cli.gpu),
        Some(Command::Fuzz(ref a)) => fuzz::run(a, &cli.gpu),
        Some(Command::Grade(ref a)) => grade::run(a, &cli.gpu),
        Some(Command::Export(ref a)) => export::run(a, &cli.gpu),
        Some(Command::Dump(ref a)) => dump::run(a, &cli.gpu.options()),
        Some(Command::Gallery(ref a)) => gallery(a, &cli.gpu.options()),
        Some(Command::Lint(ref a)) => lint(a),
        Some(Command::Explain(ref a)) => explain::run(a, &cli.gpu.options()),
        #[cfg(feature = "view")]
        Some(Command::View(ref a)) => view::run(a, &cli.gpu),
        Some(Command::Deqp(ref a)) => deqp::run(a, &cli.gpu),
        Some(Command::ConformWorker) => {
            litmus::conform::worker::serve(std::io::stdin().lock(), std::io::stdout().lock())
        }
    });
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("litmus: error: {e}");
            e.exit_code()
        }
    }
}

/// The scene file at `path` (`-`: standard input, relative paths from the current folder), or
/// the built-in scene.
pub(crate) fn load_scene(path: Option<&PathBuf>) -> Result<Scene> {
    match path {
        Some(p) if p.as_os_str() == "-" => {
            let bytes = litmus::files::read_stdin(litmus::files::Kind::Scene)?;
            let text = String::from_utf8(bytes).map_err(|e| {
                Error::input(format!(
                    "<stdin>: not UTF-8 text (byte {}): expected a TOML scene",
                    e.utf8_error().valid_up_to()
                ))
            })?;
            let here = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
            scene::format::load_text(&text, "<stdin>", here)
        }
        Some(p) => scene::format::load(p),
        None => Ok(Scene::builtin_default()),
    }
}

/// Load a scene (or the built-in one) and apply the command line's overrides.
pub(super) fn scene_with_overrides(
    path: Option<&PathBuf>,
    shading: Option<ShadingArg>,
    size: Option<(u32, u32)>,
    term: Option<Term>,
) -> Result<Scene> {
    let mut scene = load_scene(path)?;
    if let Some(s) = shading {
        scene.lighting.shading = s.into();
    }
    if let Some(term) = term {
        if scene.lighting.shading == Shading::Unlit && !matches!(term, Term::Depth | Term::Full) {
            return Err(Error::input(format!(
                "--term {}: unlit shading evaluates no lighting; give --shading flat, gouraud or phong (or --term depth)",
                term.name()
            )));
        }
        scene.lighting.term = term;
    }
    if let Some((w, h)) = size {
        scene.image.width = w;
        scene.image.height = h;
        let given = scene::Origin::Option(format!("--size {w}x{h}"));
        scene.provenance.width = given.clone();
        scene.provenance.height = given;
    }
    Ok(scene)
}

/// `--term` with a user's function (`--shader`), which has no switch for one term: the term
/// isolated by its inputs instead (every other coefficient zeroed), for the model too, so both
/// backends show the same quantity. The normal and n.l cannot be isolated so: an input error.
pub(super) fn term_for_function(
    prepared: &mut litmus::scene::Prepared,
    function: Option<&litmus::gpu::LightingFunction>,
) -> Result<()> {
    let term = prepared.scene.lighting.term;
    match function {
        Some(f) if f.is_user() => {
            if litmus::conform::probe::isolate_term(prepared, term) {
                Ok(())
            } else {
                Err(Error::input(format!(
                    "--term {} with --shader: your function computes the color only; litmus shows it term by term by zeroing the other terms' inputs, which gives emissive, ambient, diffuse and specular (and depth), not {}",
                    term.name(),
                    term.name()
                )))
            }
        }
        _ => Ok(()),
    }
}

pub(crate) use litmus::progress::count;

/// Fail before rendering when the output cannot be written where asked.
pub(crate) fn check_output_path(option: &str, path: &std::path::Path) -> Result<()> {
    check_output_file(option, path, "png", "PNG images")
}

/// An output file's path: not a directory, named `*.EXT` (litmus writes `what` there), in a
/// directory that exists.
pub(crate) fn check_output_file(
    option: &str,
    path: &std::path::Path,
    ext: &str,
    what: &str,
) -> Result<()> {
    let shown = path.display();
    let named = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext));
    if path.is_dir() {
        return Err(Error::input(format!(
            "{option} {shown}: is a directory; give a file name such as out.{ext}"
        )));
    }
    if !named {
        return Err(Error::input(format!(
            "{option} {shown}: litmus writes {what} here; give a name ending .{ext}{}",
            if option == "-o" {
                " (or - for stdout)"
            } else {
                ""
            }
        )));
    }
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    if !dir.is_dir() {
        return Err(Error::input(format!(
            "{option} {shown}: the directory {} does not exist",
            dir.display()
        )));
    }
    Ok(())
}
