//! A bundle: one failing case packed for the driver developer who receives it, to reproduce
//! without learning litmus and to look at in the tools they use. A folder holding the case's
//! scene (and the files it reads), the device's image, the reference image and their
//! difference, `explain` of the pixel that differs most, a RenderDoc capture of the device's
//! frame with a script that replays it through RenderDoc's Python module, the Vulkan devices
//! as `litmus info --json` lists them, and a README.txt with the commands. `litmus fuzz` writes
//! one per finding, `litmus conform --bundle DIR` one per failing case.
//!
//! The device is met only in child processes with a deadline (a conformance worker, then
//! `litmus explain`, `render --capture` and `info --json`): a case that crashes or hangs the
//! driver costs a missing file, noted in the README, not the run that bundles it. The folder is
//! built beside its place and renamed into it complete.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::backend::GpuOptions;
use crate::conform::protocol::WorkerProgram;
use crate::conform::report::Row;
use crate::conform::runner::{self, RunOptions};
use crate::conform::selection::Selection;
use crate::conform::worker::ImageMode;
use crate::error::{Error, Result};
use crate::files::{self, Kind, Scratch};
use crate::judge::Judge;
use crate::pixels::Rgba8;
use crate::scene::Scene;
use crate::scene::write::{self, Keys};

/// The script the bundle carries to replay its capture without litmus.
const REPLAY: &str = include_str!("replay.py");

/// The files a bundle writes itself (a file the scene reads by one of these names goes to
/// `files/`).
const OWN: [&str; 12] = [
    "case.toml",
    "case.amber",
    "case.expected.png",
    "device.png",
    "reference.png",
    "diff.png",
    "explain.txt",
    "capture.rdc",
    "info.json",
    "replay.py",
    "commands.txt",
    "README.txt",
];

/// What to bundle and how the device is chosen and judged.
pub struct BundleDesc<'a> {
    /// The folder to write (replaced when it holds an earlier bundle).
    pub(crate) dir: &'a Path,
    /// What the case is, the README's first line: "litmus fuzz finding color-specular-...".
    pub(crate) title: String,
    /// Lines on where it came from and what it showed, for the README and the scene's header.
    pub(crate) about: Vec<String>,
    /// The scene, as loaded (its files found from its `base_dir`, inside its `confine`), with
    /// the `[expect]` that judges it.
    pub scene: &'a Scene,
    /// How the bundle's replay judges the device's image against the model's.
    pub judge: Judge,
    /// The program the bundle's steps and workers run (the litmus binary by default).
    pub program: WorkerProgram,
    /// The device options of the run that failed (its device, `--generic-pipelines`, the
    /// lighting function...).
    pub gpu: GpuOptions,
    /// The second device the failure was compared with, when there was one.
    pub reference_device: Option<String>,
    /// Whether the run's failures named their terms.
    pub diagnose_terms: bool,
    /// How long each step on the device may take.
    pub timeout: Duration,
}

/// What a bundle holds, as made.
#[derive(Clone, Debug)]
pub struct Bundle {
    /// The case's row from the bundle's own run (None when the run could not start).
    pub(crate) row: Option<Row>,
    /// The pixel that differs most between the device's image and the reference, and by how
    /// much (its largest channel difference).
    pub(crate) worst: Option<(u32, u32, u8)>,
    /// Whether a capture is in the bundle...
    pub(crate) captured: bool,
    /// ... and if not, why the run capturing it failed.
    pub(crate) capture_failed: Option<String>,
    /// Why there is no case.amber, if there is none.
    pub(crate) amber_skipped: Option<String>,
    /// The device the failure was found on.
    pub device: String,
}

/// A child step's outcome: its exit, its stdout, its stderr's lines.
struct Step {
    ok: bool,
    exit: String,
    stdout: Vec<u8>,
    stderr: String,
}

/// Run `litmus ARGS` in `cwd` with a deadline; its output gathered in files (a pipe that fills
/// would stall a chatty child).
fn litmus_step(
    exe: &Path,
    args: &[String],
    cwd: &Path,
    validate: bool,
    timeout: Duration,
) -> Result<Step> {
    let logs = Scratch::new("bundle-step")?;
    let (out, err) = (logs.path().join("stdout"), logs.path().join("stderr"));
    let create = |p: &Path| {
        std::fs::File::create(p).map_err(|e| Error::runtime(format!("{}: {e}", p.display())))
    };
    let mut cmd = Command::new(exe);
    cmd.args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(create(&out)?)
        .stderr(create(&err)?);
    if validate {
        cmd.env("LITMUS_VALIDATE", "1");
    }
    let mut child = cmd
        .spawn()
        .map_err(|e| Error::runtime(format!("cannot start litmus {}: {e}", args[0])))?;
    let start = Instant::now();
    let exit = loop {
        match child.try_wait() {
            Ok(Some(s)) => break Ok(s),
            Ok(None) if start.elapsed() < timeout => std::thread::sleep(Duration::from_millis(5)),
            Ok(None) => {
                let _ = child.kill();
                let _ = child.wait();
                break Err(format!("did not finish in {} s", timeout.as_secs()));
            }
            Err(e) => break Err(format!("could not be waited for: {e}")),
        }
    };
    let stdout = std::fs::read(&out).unwrap_or_default();
    let stderr = String::from_utf8_lossy(&std::fs::read(&err).unwrap_or_default()).into_owned();
    Ok(match exit {
        Ok(s) => Step {
            ok: s.success(),
            exit: runner::describe_exit(s),
            stdout,
            stderr,
        },
        Err(why) => Step {
            ok: false,
            exit: why,
            stdout,
            stderr,
        },
    })
}

/// `"word"` quoted for a POSIX shell when it needs it.
fn shell(word: &str) -> String {
    let plain = !word.is_empty()
        && word
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=,:+@".contains(c));
    match plain {
        true => word.to_string(),
        false => format!("'{}'", word.replace('\'', r"'\''")),
    }
}

/// The scene's files (meshes, material libraries, a golden image) copied into `dir` by their
/// path below the scene's root (its suite, else its own folder), so the links between them hold;
/// the scene's names for them, mapped to those paths.
fn copy_files(scene: &Scene, dir: &Path) -> Result<BTreeMap<PathBuf, String>> {
    let confine = scene.confine.as_ref();
    let root = match confine {
        Some(c) => c.root.clone(),
        None => std::fs::canonicalize(&scene.base_dir).unwrap_or_else(|_| scene.base_dir.clone()),
    };
    let mut named: Vec<(PathBuf, Kind)> = crate::scene::named_files(scene)
        .into_iter()
        .map(|p| {
            let kind = match p.extension().is_some_and(|e| e.eq_ignore_ascii_case("mtl")) {
                true => Kind::Mtl,
                false => Kind::Mesh,
            };
            (p, kind)
        })
        .collect();
    if let Some(r) = scene.expect.as_ref().and_then(|e| e.reference.as_ref()) {
        named.push((r.path.clone(), Kind::Image));
    }
    let mut map = BTreeMap::new();
    for (path, kind) in named {
        let bytes = files::read_named(&path, kind, confine)?;
        let real = std::fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
        let rel = match real.strip_prefix(&root) {
            Ok(r) => r.to_path_buf(),
            Err(_) => PathBuf::from(path.file_name().unwrap_or_default()),
        };
        let rel = match OWN.iter().any(|o| rel == Path::new(o)) {
            true => Path::new("files").join(rel),
            false => rel,
        };
        let target = dir.join(&rel);
        if let Some(parent) = target.parent() {
            std::fs::create_dir_all(parent)
                .map_err(|e| Error::runtime(format!("{}: {e}", parent.display())))?;
        }
        std::fs::write(&target, bytes)
            .map_err(|e| Error::runtime(format!("{}: {e}", target.display())))?;
        let name = rel.display().to_string();
        map.insert(path.clone(), name.clone());
        map.insert(scene.base_dir.join(&path), name);
    }
    Ok(map)
}

/// The pixel whose largest channel difference is largest (the first in reading order of
/// equals), and that difference; None for images that do not differ or differ in size.
pub fn worst_pixel(device: &Rgba8, reference: &Rgba8) -> Option<(u32, u32, u8)> {
    if (device.width, device.height) != (reference.width, reference.height) {
        return None;
    }
    let mut worst: Option<(u32, u32, u8)> = None;
    for y in 0..device.height {
        for x in 0..device.width {
            let (a, b) = (device.get(x, y), reference.get(x, y));
            let d = (0..4).map(|i| a[i].abs_diff(b[i])).max().unwrap_or(0);
            if d > 0 && worst.is_none_or(|w| d > w.2) {
                worst = Some((x, y, d));
            }
        }
    }
    worst
}

/// `--driver-file` for each driver the loader was given (what `--driver-file` sets).
fn driver_switches() -> Vec<String> {
    let mut out = Vec::new();
    if let Some(files) = std::env::var_os("VK_ADD_DRIVER_FILES") {
        for f in std::env::split_paths(&files) {
            out.push("--driver-file".to_string());
            out.push(f.display().to_string());
        }
    }
    out
}

/// The global switches that draw the case as the run did, for the children and the README:
/// the drivers, `--device`, and the run's device options as switches (`--generic-pipelines`,
/// `--shader FILE`...).
fn gpu_switches(device: &str, gpu: &GpuOptions) -> Vec<String> {
    let mut out = driver_switches();
    if !device.is_empty() {
        out.push("--device".to_string());
        out.push(device.to_string());
    }
    out.extend(gpu.switches());
    out
}

/// The last error a worker of the run in `out` logged (logs/), if any: why it could not
/// capture (RenderDoc's library missing, say), which the run's row only calls a worker that did
/// not start.
fn worker_error(out: &Path) -> Option<String> {
    let mut logs: Vec<PathBuf> = std::fs::read_dir(out.join("logs"))
        .ok()?
        .flatten()
        .map(|e| e.path())
        .collect();
    logs.sort();
    logs.iter().rev().find_map(|log| {
        let text = std::fs::read_to_string(log).ok()?;
        runner::last_error(&text).map(str::to_string)
    })
}

/// Judge the bundle's case (the suite `dir`) into `out`, capturing the device's frame into
/// `capture`: the worker captures the frame it judges, whose background has the judge's
/// coverage sentinel for an alpha (`render` would draw it opaque).
fn judge(d: &BundleDesc, dir: &Path, out: &Path, capture: Option<&Path>) -> Result<Option<Row>> {
    let opts = RunOptions {
        cases: None,
        label: "bundle",
        deadline: None,
        selection: Selection {
            filters: Vec::new(),
            caselists: Vec::new(),
            skips: Vec::new(),
            suites: vec![dir.to_path_buf()],
            no_builtin: true,
            blessing: false,
            fraction: None,
        },
        flakes: Vec::new(),
        update_baseline: None,
        rerun: false,
        jobs: 1,
        shard: None,
        baseline: None,
        timeout: d.timeout,
        images: ImageMode::All,
        out: out.to_path_buf(),
        program: d.program.clone(),
        gpu: GpuOptions {
            capture: capture.map(Path::to_path_buf),
            ..d.gpu.clone()
        },
        judge: d.judge,
        reference_device: d.reference_device.clone(),
        diagnose_terms: d.diagnose_terms,
        quiet: true,
    };
    Ok(runner::run(&opts)?.0.into_iter().next())
}

/// Make the bundle `d` describes.
pub fn make(d: &BundleDesc) -> Result<Bundle> {
    let name = d
        .dir
        .file_name()
        .ok_or_else(|| Error::input(format!("{}: not a folder name", d.dir.display())))?
        .to_string_lossy()
        .into_owned();
    let parent = d.dir.parent().unwrap_or(Path::new("."));
    if d.dir.exists() && !d.dir.join("README.txt").is_file() {
        return Err(Error::input(format!(
            "{}: exists and is not a litmus bundle (no README.txt): give another folder",
            d.dir.display()
        )));
    }
    let staging = parent.join(format!(".{name}.partial"));
    let _ = std::fs::remove_dir_all(&staging);
    std::fs::create_dir_all(&staging)
        .map_err(|e| Error::runtime(format!("{}: {e}", staging.display())))?;
    let made = fill(d, &staging);
    if made.is_err() {
        let _ = std::fs::remove_dir_all(&staging);
        return made;
    }
    let _ = std::fs::remove_dir_all(d.dir);
    std::fs::rename(&staging, d.dir)
        .map_err(|e| Error::runtime(format!("{}: {e}", d.dir.display())))?;
    made
}

/// Write the bundle's files into `dir`.
fn fill(d: &BundleDesc, dir: &Path) -> Result<Bundle> {
    let write = |file: &str, bytes: &[u8]| {
        std::fs::write(dir.join(file), bytes)
            .map_err(|e| Error::runtime(format!("{}: {e}", dir.join(file).display())))
    };
    // The scene, its files beside it.
    let map = copy_files(d.scene, dir)?;
    let header = std::iter::once(d.title.clone())
        .chain(d.about.iter().cloned())
        .chain(std::iter::once(
            "README.txt beside this file says how to reproduce it".to_string(),
        ))
        .collect::<Vec<_>>()
        .join("\n");
    let text = write::write(d.scene, &header, Keys::Changed, |p| {
        map.get(p)
            .cloned()
            .unwrap_or_else(|| p.display().to_string())
    });
    write("case.toml", text.as_bytes())?;
    write("replay.py", REPLAY.as_bytes())?;

    // The case judged again as a one-case suite: its row, its three images and the capture.
    let run = Scratch::new("bundle-run")?;
    let (out, row, capture_failed) = judged_again(d, dir, &run)?;
    let summary = crate::shard::read_part_json::<serde_json::Value>(
        &out,
        "summary.json",
        "a litmus conformance summary",
    );
    let device = summary
        .ok()
        .and_then(|v| v["device"].as_str().map(str::to_string))
        .or_else(|| d.gpu.device.arg())
        .unwrap_or_default();
    let images = out.join("images/user.case");
    for (from, to) in [
        ("result.png", "device.png"),
        ("reference.png", "reference.png"),
        ("diff.png", "diff.png"),
    ] {
        let _ = std::fs::copy(images.join(from), dir.join(to));
    }
    let read = |f: &str| Rgba8::read_png(&dir.join(f)).ok();
    let worst = match (read("device.png"), read("reference.png")) {
        (Some(a), Some(b)) => worst_pixel(&a, &b),
        _ => None,
    };

    // The device's steps, each a child with a deadline.
    let gpu = gpu_switches(&device, &d.gpu);
    let exe = d.program.path()?;
    let mut log = String::new();
    let mut step = |what: &str, args: Vec<String>| -> Result<Step> {
        // `info` lists every device: the driver files alone.
        let chosen = match args[0] == "info" {
            true => driver_switches(),
            false => gpu.clone(),
        };
        let all = [&chosen[..], &args[..]].concat();
        let s = litmus_step(&exe, &all, dir, d.gpu.validate, d.timeout)?;
        let words: Vec<String> = all.iter().map(|w| shell(w)).collect();
        let _ = writeln!(log, "$ litmus {}\n# {what}: {}", words.join(" "), s.exit);
        for line in s.stderr.lines().take(40) {
            let _ = writeln!(log, "  {line}");
        }
        Ok(s)
    };
    let strings = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    if let Some((x, y, _)) = worst {
        let pixel = format!("{x},{y}");
        let s = step(
            "the worst pixel explained",
            strings(&["explain", "case.toml", "--pixel", &pixel]),
        )?;
        if s.ok {
            write("explain.txt", &s.stdout)?;
        }
    }
    let info = step("the Vulkan devices", strings(&["info", "--json"]))?;
    if info.ok {
        write("info.json", &info.stdout)?;
    }
    let amber_skipped = amber_script(d, worst, &mut step)?;
    write("commands.txt", log.as_bytes())?;
    let captured = dir.join("capture.rdc").is_file();
    let bundle = Bundle {
        row,
        worst,
        captured,
        capture_failed,
        amber_skipped,
        device,
    };
    let readme = readme(d, &bundle, &gpu, dir);
    write("README.txt", readme.as_bytes())?;
    Ok(bundle)
}

/// The bundle's case judged in `run` as a one-case suite, capturing the device's frame into
/// `dir`/capture.rdc: the run's output folder, its row, and why there is no capture (the case
/// then judged again without one).
fn judged_again(
    d: &BundleDesc,
    dir: &Path,
    run: &Scratch,
) -> Result<(PathBuf, Option<Row>, Option<String>)> {
    let capture = dir.join("capture.rdc");
    Ok({
        let first_out = run.path().join("out");
        let first = judge(d, dir, &first_out, Some(&capture));
        match (first, capture.is_file()) {
            (Ok(row), true) => (first_out, row, None),
            // Without RenderDoc, or where it fails (a worker that cannot load it does not
            // start; a crash ends the frame), the case is judged again without a capture.
            (first, false) => {
                let why = worker_error(&first_out).unwrap_or_else(|| match first {
                    Ok(Some(r)) => format!("{}: {}", r.status.name(), r.metric),
                    Ok(None) => "the run gave no row".to_string(),
                    Err(e) => e.to_string(),
                });
                let out = run.path().join("again");
                let row = judge(d, dir, &out, None).ok().flatten();
                (out, row, Some(why))
            }
            (Err(e), true) => return Err(e),
        }
    })
}

/// What the README says of the Amber script and how to run it.
const AMBER_FILE: &str = "the case as an Amber script: the same draw (litmus's SPIR-V, buffers and state), what the judge expects of every pixel inline";
const AMBER_EXPECTED: &str =
    "the image case.amber also compares the device's with whole (EQ_BUFFER)";
const AMBER_RUN: &str = "the case under Google's amber (github.com/google/amber), as the Vulkan CTS runs its amber tests: exit 1 while it fails, the first failing pixel named; VK_ICD_FILENAMES picks the driver";

/// The case as an Amber script (`case.amber`, by a child `litmus export amber`), expecting
/// what the judge expects, its worst pixel probed first; or why there is none (a reference
/// device's image is none a script can hold; the export's error).
fn amber_script(
    d: &BundleDesc,
    worst: Option<(u32, u32, u8)>,
    step: &mut dyn FnMut(&str, Vec<String>) -> Result<Step>,
) -> Result<Option<String>> {
    if let Some(r) = &d.reference_device {
        return Ok(Some(format!(
            "the case is judged against another device ({r}), whose image no script holds"
        )));
    }
    let mut args: Vec<String> = ["export", "amber", "case.toml", "-o", "case.amber"]
        .map(String::from)
        .to_vec();
    if d.judge != Judge::Auto {
        args.extend(["--judge".to_string(), d.judge.name().to_string()]);
    }
    if let Some((x, y, _)) = worst {
        args.extend(["--probe".to_string(), format!("{x},{y}")]);
    }
    let s = step("the case as an Amber script", args)?;
    Ok((!s.ok).then(|| {
        s.stderr
            .lines()
            .rev()
            .find(|l| l.contains("error:"))
            .unwrap_or(&s.exit)
            .to_string()
    }))
}

/// The README: what failed, the files, the commands with litmus and without it.
fn readme(d: &BundleDesc, b: &Bundle, gpu: &[String], dir: &Path) -> String {
    let mut t = String::new();
    readme_outcome(&mut t, d, b, dir);
    readme_files(&mut t, d, b, dir);
    readme_reproduce(&mut t, d, b, gpu);
    readme_elsewhere(&mut t, b, dir);
    t
}

/// A README's command: what it does, then the line to type.
fn command(t: &mut String, what: &str, line: String) {
    let _ = writeln!(t, "  # {what}\n  {line}");
}

/// The README's opening: the case, where it came from, this bundle's run and its worst pixel.
fn readme_outcome(t: &mut String, d: &BundleDesc, b: &Bundle, dir: &Path) {
    let _ = writeln!(t, "{}\n", d.title);
    for line in &d.about {
        let _ = writeln!(t, "{line}");
    }
    match &b.row {
        Some(r) => {
            let _ = writeln!(
                t,
                "\nThis bundle's run on {}: {} ({}).",
                b.device,
                r.status.name(),
                r.metric
            );
            if !r.status.is_failure() {
                let _ = writeln!(
                    t,
                    "It passed this time: the failure it was made for did not come back (a flaky case)."
                );
            }
        }
        None => {
            let _ = writeln!(
                t,
                "\nThis bundle's run could not be made (commands.txt says why)."
            );
        }
    }
    if let Some((x, y, _)) = b.worst {
        let at = |f: &str| {
            Rgba8::read_png(&dir.join(f)).map_or("?".to_string(), |i| {
                let p = i.get(x, y);
                format!("{} {} {} {}", p[0], p[1], p[2], p[3])
            })
        };
        let _ = writeln!(
            t,
            "The pixel that differs most: {x},{y} (from the left, from the top): the device wrote RGBA {}, the reference has {}.",
            at("device.png"),
            at("reference.png")
        );
    }
}

/// The README's list of the bundle's files, each that is there with what it holds.
fn readme_files(t: &mut String, d: &BundleDesc, b: &Bundle, dir: &Path) {
    let has = |f: &str| dir.join(f).is_file();
    let _ = writeln!(t, "\nFiles");
    let mut file = |name: &str, what: String| {
        if has(name) {
            let _ = writeln!(t, "  {name:<14} {what}");
        }
    };
    file(
        "case.toml",
        "the scene, in litmus's scene format (docs/scene-format.md); the files it reads beside it"
            .into(),
    );
    file("device.png", format!("the device's image ({})", b.device));
    let reference = match (
        &d.reference_device,
        d.scene.expect.as_ref().and_then(|e| e.reference.as_ref()),
    ) {
        (Some(r), _) => format!("the reference device's image ({r})"),
        (None, Some(_)) => "the golden image the case names".to_string(),
        (None, None) => {
            "the image litmus's CPU model of the pipeline computes (what the judge expects)"
                .to_string()
        }
    };
    file("reference.png", reference);
    file(
        "diff.png",
        "where they differ: blue 1, cyan 2, green 3-4, yellow 5-16, red more, magenta coverage"
            .into(),
    );
    if let Some((x, y, diff)) = b.worst {
        file(
            "explain.txt",
            format!(
                "pixel {x},{y}, the worst (a channel off by {diff}), worked through the lighting equation term by term, the device's value beside the model's"
            ),
        );
    }
    file(
        "capture.rdc",
        "a RenderDoc capture of the device's frame: every Vulkan call, buffer and shader".into(),
    );
    file(
        "replay.py",
        "replays the capture with RenderDoc's Python module, without litmus".into(),
    );
    file("case.amber", AMBER_FILE.into());
    file("case.expected.png", AMBER_EXPECTED.into());
    file(
        "info.json",
        "the Vulkan devices and drivers of the machine (litmus info --json)".into(),
    );
    file(
        "commands.txt",
        "the commands that made this bundle, and what each said".into(),
    );
    if !b.captured {
        let why = b.capture_failed.as_deref().unwrap_or("the run made none");
        let _ = writeln!(
            t,
            "\nNo capture: judging the case under RenderDoc failed: {why}\n(RenderDoc: apt-get install librenderdoc python3-renderdoc; qrenderdoc opens captures)"
        );
    }
}

/// The README's commands that judge, explain and capture the case again with litmus.
fn readme_reproduce(t: &mut String, d: &BundleDesc, b: &Bundle, gpu: &[String]) {
    let judged = match d.judge {
        Judge::Auto => String::new(),
        j => format!(" --judge {}", j.name()),
    };
    let words = |a: &[&str]| {
        gpu.iter()
            .map(String::as_str)
            .chain(a.iter().copied())
            .map(shell)
            .collect::<Vec<_>>()
            .join(" ")
    };
    let _ = writeln!(t, "\nReproduce it with litmus, in this folder");
    command(
        t,
        "judge it again: exit 1 while it fails, the three images in run/images/user.case/",
        format!(
            "litmus {}{judged}",
            words(&[
                "conform",
                "--suite",
                ".",
                "--no-builtin",
                "--images",
                "all",
                "--out",
                "run"
            ])
        ),
    );
    if let Some((x, y, _)) = b.worst {
        command(
            t,
            "the worst pixel, term by term",
            format!(
                "litmus {}",
                words(&["explain", "case.toml", "--pixel", &format!("{x},{y}")])
            ),
        );
    }
    command(
        t,
        "the frame captured again (its background opaque: litmus's judge draws it at an alpha no material writes, to tell covered pixels; device.png shows that alpha)",
        format!(
            "litmus {}",
            words(&[
                "render",
                "case.toml",
                "-o",
                "frame.png",
                "--capture",
                "frame.rdc"
            ])
        ),
    );
}

/// The README's commands that open the capture and the Amber script without litmus.
fn readme_elsewhere(t: &mut String, b: &Bundle, dir: &Path) {
    let has = |f: &str| dir.join(f).is_file();
    let _ = writeln!(t, "\nOpen it without litmus");
    match b.worst {
        Some((x, y, _)) => {
            command(
                t,
                &format!(
                    "RenderDoc's UI: the Texture Viewer shows the color target; right-click pixel {x},{y} for its history"
                ),
                "qrenderdoc capture.rdc".into(),
            );
            command(
                t,
                "replay the frame on this machine's driver with RenderDoc's Python module: writes replayed.png, prints the pixel and which draws wrote it",
                format!("/usr/bin/python3 replay.py capture.rdc {x} {y}"),
            );
        }
        None => {
            command(
                t,
                "RenderDoc's UI: the Texture Viewer shows the color target",
                "qrenderdoc capture.rdc".into(),
            );
            command(
                t,
                "replay the frame on this machine's driver with RenderDoc's Python module: writes replayed.png",
                "/usr/bin/python3 replay.py capture.rdc".into(),
            );
        }
    }
    command(
        t,
        "every call and its parameters, as XML",
        "renderdoccmd convert -f capture.rdc -o capture.xml -c xml".into(),
    );
    match (has("case.amber"), &b.amber_skipped) {
        (true, _) => command(t, AMBER_RUN, "amber -v 1.2 case.amber".into()),
        (false, Some(why)) => {
            let _ = writeln!(t, "\nNo case.amber: {why}");
        }
        (false, None) => {}
    }
    let _ = writeln!(
        t,
        "\nRenderDoc replays the recorded calls on the driver it runs on: on the driver that made the\ncapture the replay shows the failure; on another driver it shows what that one draws."
    );
}

/// `conform --bundle DIR`: a bundle in `dir/CASE` for each case of `rows` that failed (Fail,
/// Crash or Timeout: an ExpectedFail is known already), at most `max` of them, in the run's
/// order. The cases' scenes as the workers read them; judged, devices and switches as `run`
/// was. Returns the bundles' folders and how many failures were left out.
pub fn conform_failures(
    cases: &[crate::conform::cases::Case],
    rows: &[Row],
    run: &RunOptions,
    dir: &Path,
    max: usize,
) -> Result<(Vec<PathBuf>, usize)> {
    use crate::scene::expect::Expect;
    let failed: Vec<&Row> = rows.iter().filter(|r| r.status.is_failure()).collect();
    let mut made = Vec::new();
    if failed.is_empty() {
        return Ok((made, 0));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::input(format!("--bundle {}: {e}", dir.display())))?;
    let scratch = Scratch::new("bundle-cases")?;
    for row in failed.iter().take(max) {
        let Some(case) = cases.iter().find(|c| c.name == row.case) else {
            continue;
        };
        if case.selftest.is_some() {
            // Its failure is injected by the runner's self-test, not shown by its scene.
            continue;
        }
        let mut scene = case.load(scratch.path())?;
        if case.user.is_none() {
            scene.expect = Some(Expect {
                method: Some(case.method),
                ..Expect::default()
            });
        }
        let target = dir.join(&case.name);
        let desc = BundleDesc {
            dir: &target,
            title: format!(
                "litmus conformance case {}: {}",
                case.name,
                row.status.name()
            ),
            about: vec![
                format!("the run's metric: {}", row.metric),
                format!("compared by: {}", case.method.describe()),
                match &case.user {
                    Some(u) => format!(
                        "in its suite: litmus conform --suite {} --filter {}",
                        u.suite.given.display(),
                        case.name
                    ),
                    None => format!("in the suite: litmus conform --filter {}", case.name),
                },
            ],
            scene: &scene,
            judge: run.judge,
            program: run.program.clone(),
            gpu: run.gpu.clone(),
            reference_device: run.reference_device.clone(),
            diagnose_terms: run.diagnose_terms,
            timeout: run.timeout,
        };
        make(&desc)?;
        made.push(target);
    }
    Ok((made, failed.len().saturating_sub(max)))
}
