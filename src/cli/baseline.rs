//! `litmus bench --baseline OTHER`: this build against another build of litmus (the build
//! before yours), both run as fresh processes each round, the rounds alternating which goes
//! first: the frame benchmark's figures from each one's `bench --json`, one frame's whole
//! process from each one's `litmus render` of the same scene file, and those PNGs compared byte
//! for byte (a speed change must not change a pixel).

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use litmus::backend::GpuOptions;
use litmus::error::{Error, Result};
use litmus::scene::Scene;

/// One build's figures, per round, in milliseconds.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub(super) struct BuildFigures {
    /// The program run.
    pub program: String,
    /// Steady frame, render + readback (its `bench --json` `steady_frame_ms`).
    pub steady_ms: Vec<f64>,
    /// Instance, device, pipelines, upload and the first frame (`init_ms + first_frame_ms`).
    pub start_ms: Vec<f64>,
    /// The driver's timestamps for a frame (clear, draw, copy), where it has them.
    pub gpu_frame_ms: Vec<f64>,
    /// `litmus render SCENE -o PNG`, exec to exit.
    pub one_frame_process_ms: Vec<f64>,
}

/// This build against the build before (fields in alphabetical order, as the JSON lists them).
#[derive(Clone, Debug, serde::Serialize)]
pub(super) struct Baseline {
    pub before: BuildFigures,
    /// Rounds whose two PNGs were the same bytes.
    pub identical_pngs: u32,
    pub rounds: u32,
    pub this: BuildFigures,
}

/// Check `--baseline`'s file before anything runs: a user's mistake exits 2.
pub(super) fn check_program(other: &Path) -> Result<()> {
    match std::fs::metadata(other) {
        Ok(m) if m.is_file() => Ok(()),
        Ok(_) => Err(Error::input(format!(
            "--baseline {}: not a file; expected another build's litmus program (e.g. target/release/litmus built from the commit before)",
            other.display()
        ))),
        Err(e) => Err(Error::input(format!(
            "--baseline {}: {e}; expected another build's litmus program (e.g. target/release/litmus built from the commit before)",
            other.display()
        ))),
    }
}

/// The scene both builds draw.
pub(super) enum Source<'a> {
    /// The user's file (its meshes found beside it), with the command line's overrides
    /// (`--size`, `--shading`), given to both as they were given here.
    File(&'a Path, Vec<String>),
    /// A scene made here (the built-in sphere), written to a scratch file.
    Made(&'a Scene),
}

/// `rounds` rounds of this program and `other` on the scene, `frames` steady frames each.
pub(super) fn run(
    source: Source,
    other: &Path,
    frames: u32,
    rounds: u32,
    opts: &GpuOptions,
) -> Result<Baseline> {
    check_program(other)?;
    let this = std::env::current_exe()
        .map_err(|e| Error::runtime(format!("cannot find this program: {e}")))?;
    let scratch = litmus::files::Scratch::new("bench-baseline")?;
    let (scene_file, overrides) = match source {
        Source::File(path, overrides) => (path.to_path_buf(), overrides),
        Source::Made(scene) => {
            let file = scratch.path().join("bench.toml");
            litmus::bench::write_scene_file(scene, &file)?;
            (file, Vec::new())
        }
    };
    let scene = (scene_file.as_path(), overrides.as_slice());
    let programs = [this, other.to_path_buf()];
    let mut figures = [BuildFigures::default(), BuildFigures::default()];
    for (f, p) in figures.iter_mut().zip(&programs) {
        f.program = p.display().to_string();
    }
    let mut identical = 0;
    for round in 0..rounds {
        let first = (round % 2) as usize;
        let mut pngs: [Vec<u8>; 2] = Default::default();
        for side in [first, 1 - first] {
            let exe = &programs[side];
            let f = &mut figures[side];
            let b = bench_json(exe, scene, frames, opts)?;
            f.steady_ms.push(b.steady);
            f.start_ms.push(b.start);
            f.gpu_frame_ms.extend(b.gpu);
            let png = scratch.path().join(format!("frame-{side}.png"));
            f.one_frame_process_ms
                .push(render_process(exe, scene, &png, opts)?);
            pngs[side] = std::fs::read(&png)
                .map_err(|e| Error::runtime(format!("cannot read back {}: {e}", png.display())))?;
        }
        identical += u32::from(pngs[0] == pngs[1]);
    }
    let [this, before] = figures;
    Ok(Baseline {
        before,
        identical_pngs: identical,
        rounds,
        this,
    })
}

/// What `bench --json` reported.
struct FrameFigures {
    steady: f64,
    start: f64,
    gpu: Option<f64>,
}

/// `exe`'s own options for the device `opts` names, then its GPU switches.
fn command(exe: &Path, opts: &GpuOptions) -> Command {
    let mut cmd = Command::new(exe);
    match &opts.device {
        litmus::gpu::DeviceChoice::First => {}
        litmus::gpu::DeviceChoice::Index(i) => {
            cmd.args(["--device", &i.to_string()]);
        }
        litmus::gpu::DeviceChoice::Name(n) => {
            cmd.args(["--device", n]);
        }
    }
    cmd.args(opts.switches());
    cmd
}

fn failed(exe: &Path, what: &str, detail: impl std::fmt::Display) -> Error {
    Error::runtime(format!("{} {what}: {detail}", exe.display()))
}

/// A scene file and the options that go with it.
pub(super) type SceneArgs<'a> = (&'a Path, &'a [String]);

fn bench_json(
    exe: &Path,
    scene: SceneArgs,
    frames: u32,
    opts: &GpuOptions,
) -> Result<FrameFigures> {
    let out = command(exe, opts)
        .arg("bench")
        .arg(scene.0)
        .args(scene.1)
        .args(["--json", "--frames", &frames.to_string()])
        .output()
        .map_err(|e| failed(exe, "bench", e))?;
    if !out.status.success() {
        return Err(failed(
            exe,
            "bench --json failed",
            String::from_utf8_lossy(&out.stderr).trim(),
        ));
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout)
        .map_err(|e| failed(exe, "bench --json printed no JSON", e))?;
    let number = |key: &str| {
        v[key]
            .as_f64()
            .ok_or_else(|| failed(exe, "bench --json", format!("no number `{key}`")))
    };
    Ok(FrameFigures {
        steady: number("steady_frame_ms")?,
        start: number("init_ms")? + number("first_frame_ms")?,
        gpu: v["gpu_frame_ms"].as_f64(),
    })
}

/// `exe render SCENE -o PNG` (this program's for `bench --gl`, or another build's): its wall time, exec to exit, in milliseconds.
pub(super) fn render_process(
    exe: &Path,
    scene: SceneArgs,
    png: &Path,
    opts: &GpuOptions,
) -> Result<f64> {
    let mut cmd = command(exe, opts);
    cmd.arg("render")
        .arg(scene.0)
        .args(scene.1)
        .arg("-o")
        .arg(png);
    let t = Instant::now();
    let out = cmd.output().map_err(|e| failed(exe, "render", e))?;
    let took = t.elapsed().as_secs_f64() * 1e3;
    if !out.status.success() {
        return Err(failed(
            exe,
            "render of the bench scene failed",
            String::from_utf8_lossy(&out.stderr).trim(),
        ));
    }
    Ok(took)
}

/// The comparison as a table.
pub(super) fn print(b: &Baseline) {
    use super::figures::{range, ratio};
    println!(
        "bench --baseline: {} rounds, alternating; this build {}, the build before {}",
        b.rounds, b.this.program, b.before.program
    );
    println!("                                     this build (ms)  before (ms)    this / before");
    for (name, a, z) in [
        (
            "steady frame, with its readback",
            &b.this.steady_ms,
            &b.before.steady_ms,
        ),
        (
            "start: setup and the first frame",
            &b.this.start_ms,
            &b.before.start_ms,
        ),
        (
            "one frame, the whole process",
            &b.this.one_frame_process_ms,
            &b.before.one_frame_process_ms,
        ),
    ] {
        println!(
            "  {name:<33}{:>14} {:>14} {:>14}",
            range(a),
            range(z),
            ratio(a, z)
        );
    }
    if !b.this.gpu_frame_ms.is_empty() && !b.before.gpu_frame_ms.is_empty() {
        println!(
            "  the driver's timestamps for a frame {} ms against {} ms",
            range(&b.this.gpu_frame_ms),
            range(&b.before.gpu_frame_ms)
        );
    }
    println!(
        "  litmus render's PNGs: {} of {} rounds the same bytes{}",
        b.identical_pngs,
        b.rounds,
        if b.identical_pngs == b.rounds {
            ""
        } else {
            " (the builds draw differently: render the scene with each and `litmus compare` the two)"
        }
    );
}
