//! `litmus export amber`: cases as Amber scripts.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, Subcommand};

use super::GpuArgs;
use litmus::amber::{self, ExportOptions, Exports, Script, Target, text::Layout};
use litmus::conform::cases::Case;
use litmus::conform::selection::{Selection, select};
use litmus::error::{Error, Result};
use litmus::gpu::LightingFunction;

#[derive(Args, Debug)]
pub struct ExportArgs {
    #[command(subcommand)]
    format: ExportFormat,
}

#[derive(Subcommand, Debug)]
enum ExportFormat {
    /// Cases as Amber scripts (Google's amber; the Vulkan CTS runs them as dEQP-VK tests).
    Amber(AmberArgs),
}

#[derive(Args, Debug)]
#[command(after_help = "\
Each script draws what litmus draws for the case, byte for byte: the SPIR-V modules its
pipelines are made from (the GLSL beside them as a comment), the same specialization constants,
the frame and material blocks and each draw's push constants as litmus packs them, the meshes,
the clear, the depth test and the viewport, one RUN a draw. It expects what the CPU model
expects of the device named by --device (the first one by default): that driver's model image
for lavapipe and SwiftShader, whose rasterizers litmus reproduces (within the case's tolerance,
a whole-image EQ_BUFFER against NAME.expected.png where there is none), the Vulkan spec's
bounds for any other driver or with --judge spec. The pixels that decide the case are probed
first, then every pixel. amber exits 0 when the device drew what litmus expects, 1 otherwise.

Examples:
  litmus export amber examples/default.toml -o default.amber
  litmus export amber --out amber                                    every built-in case
  litmus export amber --case 'litmus.lighting.spot.*' --out spot
  litmus export amber fz/findings/color-emissive-gouraud-screen --out finding
  litmus --device SwiftShader export amber --out ss                  expectations for SwiftShader
  litmus export amber --judge spec --out any                         for a driver litmus does not know
  litmus export amber --out cts --cts litmus                         index.txt for VK-GL-CTS
  VK_ICD_FILENAMES=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json amber -v 1.2 amber/*.amber

amber: github.com/google/amber (`./tools/git-sync-deps`, then cmake); docs/conformance.md,
\"Amber scripts\", says how a script enters the CTS.")]
pub struct AmberArgs {
    /// A scene file (one case, named after the file) or a folder of case files (a user suite:
    /// a fuzz finding's or a conform bundle's folder, say). Without it: the built-in cases.
    path: Option<PathBuf>,
    /// The cases whose name matches (glob: *, ? and [...]); repeatable.
    #[arg(long = "case", value_name = "GLOB")]
    cases: Vec<String>,
    /// A user suite whose cases join the built-in ones (as `litmus conform --suite`); repeatable.
    #[arg(long, value_name = "DIR")]
    suite: Vec<PathBuf>,
    /// Leave out the built-in cases: the --suite cases alone.
    #[arg(long)]
    no_builtin: bool,
    /// Write NAME.amber (and NAME.expected.png) for each case into DIR (made if missing).
    #[arg(long, value_name = "DIR", conflicts_with = "output")]
    out: Option<PathBuf>,
    /// Write the one selected case's script to FILE.amber (its expected image beside it as
    /// FILE.expected.png). Without -o or --out (or with `-o -`), one case's script goes to
    /// stdout, without the image: its expectations are all inline.
    #[arg(short, long, value_name = "FILE.amber")]
    output: Option<PathBuf>,
    /// How the expectations judge the device (as `litmus conform --judge`): `exact`, the model's
    /// image of its driver; `spec`, the bounds the spec allows any driver; `auto`, exact for a
    /// driver litmus knows.
    #[arg(long, value_enum, default_value_t, value_name = "HOW")]
    judge: litmus::judge::Judge,
    /// For VK-GL-CTS's external/vulkancts/data/vulkan/amber/CATEGORY/: also write index.txt
    /// (the lines the CTS reads) and mustpass.txt (the dEQP-VK.CATEGORY.* names), and keep
    /// every expectation inline (the CTS's amber loads no PNG). Needs --out.
    #[arg(long, value_name = "CATEGORY", requires = "out")]
    cts: Option<String>,
    /// Inline the GLSL (amber compiles it with its own glslang, which may not give the same
    /// SPIR-V) instead of the SPIR-V litmus runs: for reading.
    #[arg(long)]
    glsl: bool,
    /// Probe this pixel first (from the left, from the top), with the others that decide the
    /// case: where a failure showed (a bundle gives its worst pixel). Needs one case.
    #[arg(long, value_name = "X,Y", value_parser = parse_pixel)]
    probe: Option<[u32; 2]>,
    /// A B8G8R8A8_UNORM framebuffer instead of litmus's R8G8B8A8_UNORM: the one format amber's
    /// `-I framebuffer -i out.png` writes, to look at what a driver drew. The same values.
    #[arg(long)]
    bgra: bool,
}

pub fn run(args: &ExportArgs, gpu: &GpuArgs) -> Result<()> {
    match &args.format {
        ExportFormat::Amber(a) => run_amber(a, gpu),
    }
}

fn run_amber(args: &AmberArgs, gpu: &GpuArgs) -> Result<()> {
    let started = Instant::now();
    if let Some(c) = &args.cts {
        amber::check_category(c)?;
    }
    // `-o -`: stdout, as without -o.
    let output = args.output.as_ref().filter(|o| o.as_os_str() != "-");
    if let Some(o) = output {
        super::check_output_file("-o", o, "amber", "an Amber script")?;
    }
    let cases = selected(args)?;
    check_count(args, cases.len())?;
    let opts = gpu.options();
    let target = Target::lookup(&opts, args.judge)?;
    let to_stdout = args.out.is_none() && output.is_none();
    let export = ExportOptions {
        function: opts
            .function
            .clone()
            .unwrap_or_else(LightingFunction::builtin),
        generic: opts.generic_pipelines,
        glsl: args.glsl,
        // A script on stdout has nothing beside it.
        cts: args.cts.is_some() || to_stdout,
        layout: if args.bgra {
            Layout::Bgra
        } else {
            Layout::Rgba
        },
        command: command_line(),
        shaders: Default::default(),
    };
    let stem_of = |case: &Case| match output {
        Some(o) => o
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| amber::stem(&case.name)),
        None => amber::stem(&case.name),
    };
    let Exports { scripts, skipped } =
        amber::export_cases(&cases, &target, &export, args.probe, &stem_of)?;
    for (name, why) in &skipped {
        eprintln!("litmus: note: {name}: not exported, the device cannot run it: {why}");
    }
    if scripts.is_empty() {
        let (name, why) = &skipped[0];
        return Err(Error::input(format!(
            "{name}: the device ({}) cannot run it: {why}",
            target.report.name
        )));
    }
    if to_stdout {
        print!("{}", scripts[0].text);
        return Ok(());
    }
    let (dir, name) = match (&args.out, output) {
        (Some(d), _) => (d.clone(), None),
        (None, Some(o)) => (
            o.parent()
                .filter(|p| !p.as_os_str().is_empty())
                .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
            Some(o.clone()),
        ),
        (None, None) => unreachable!("stdout above"),
    };
    std::fs::create_dir_all(&dir)
        .map_err(|e| Error::input(format!("--out {}: cannot create: {e}", dir.display())))?;
    amber::write_scripts(&dir, &scripts, args.cts.as_deref())?;
    let shown = match &name {
        Some(o) => o.display().to_string(),
        None => format!("{}/", dir.display()),
    };
    let took = started.elapsed().as_secs_f64();
    say_written(args, &scripts, skipped.len(), &target, &shown, took);
    Ok(())
}

/// An input error where the cases selected do not suit the options: none, several for one
/// probe or one file.
fn check_count(args: &AmberArgs, n: usize) -> Result<()> {
    if n == 0 {
        return Err(Error::input("no case selected"));
    }
    if args.probe.is_some() && n > 1 {
        return Err(Error::input(format!(
            "--probe: {n} cases selected; a pixel to probe is one case's"
        )));
    }
    if args.out.is_none() && n > 1 {
        return Err(Error::input(format!(
            "{n} cases selected: give --out DIR for their scripts (one case can go to -o FILE.amber or stdout)"
        )));
    }
    Ok(())
}

/// What was written where, and how to run it (or how it enters the CTS).
fn say_written(
    args: &AmberArgs,
    scripts: &[Script],
    skipped: usize,
    target: &Target,
    shown: &str,
    took: f64,
) {
    let bytes: usize = scripts.iter().map(|s| s.text.len()).sum();
    println!(
        "{} script{} ({:.1} MB), {skipped} skipped, into {shown} in {took:.2} s (expectations for {}: {})",
        scripts.len(),
        if scripts.len() == 1 { "" } else { "s" },
        bytes as f64 / 1e6,
        target.report.name,
        target.profile().describe()
    );
    match &args.cts {
        Some(c) => println!(
            "CTS: copy {shown}*.amber and index.txt into external/vulkancts/data/vulkan/amber/{c}/, mustpass.txt lists dEQP-VK.{c}.* (docs/conformance.md)"
        ),
        None if scripts.len() == 1 && args.out.is_none() => {
            println!("run: VK_ICD_FILENAMES=... amber -v 1.2 {shown}")
        }
        None => println!("run: VK_ICD_FILENAMES=... amber -v 1.2 {shown}*.amber"),
    }
}

/// The cases the arguments select.
fn selected(args: &AmberArgs) -> Result<Vec<Case>> {
    let mut sel = Selection {
        filters: args.cases.clone(),
        suites: args.suite.clone(),
        no_builtin: args.no_builtin,
        ..Selection::default()
    };
    match &args.path {
        Some(p) if p.is_dir() => {
            sel.suites.insert(0, p.clone());
            sel.no_builtin = true;
        }
        Some(p) => {
            // One scene file: a suite of one, in its own folder.
            let dir = match p.parent() {
                Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
                _ => PathBuf::from("."),
            };
            let suite = litmus::files::Confine::new(&dir)?;
            let case = litmus::conform::suite::user_case(&suite, p, false)?;
            return Ok(vec![case]);
        }
        None => {}
    }
    // The selection's filters are this command's --case globs.
    let named = |e: Error| match e {
        Error::Input { ref message, .. } if message.starts_with("--filter ") => {
            Error::input(message.replacen("--filter ", "--case ", 1))
        }
        e => e,
    };
    Ok(select(&sel, None).map_err(named)?.0)
}

/// The command line as typed, quoted where a shell would need it.
fn command_line() -> String {
    std::env::args()
        .enumerate()
        .map(|(i, a)| {
            let a = if i == 0 { "litmus".to_string() } else { a };
            if a.is_empty()
                || a.contains(|c: char| !(c.is_ascii_alphanumeric() || "-_./=:,@+".contains(c)))
            {
                format!("'{}'", a.replace('\'', "'\\''"))
            } else {
                a
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// `X,Y`: a pixel.
fn parse_pixel(s: &str) -> std::result::Result<[u32; 2], String> {
    let bad = || format!("expected X,Y (a pixel, from the left and the top), found `{s}`");
    let (x, y) = s.split_once(',').ok_or_else(bad)?;
    Ok([
        x.trim().parse().map_err(|_| bad())?,
        y.trim().parse().map_err(|_| bad())?,
    ])
}
