//! `litmus dump`.

use std::path::PathBuf;

use clap::Args;
use glam::Vec3;

use super::{Backend, ShadingArg, parse_size, scene_with_overrides};
use litmus::backend::GpuOptions;
use litmus::dump::{self, DumpOptions, Progress};
use litmus::error::{Error, Result};
use litmus::scene::animate::{Orbit, Sweep, parse_sweep};

#[derive(Args, Debug)]
#[command(
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    after_help = "\
Animation comes from the scene's [animation] table (docs/scene-format.md) and from these options;
frame i of N takes the values at t = i / (N - 1). Sweep paths name any numeric scene value:
  material.NAME.shininess   material.NAME.diffuse.0   light.1.cutoff   light.1.position.2
  object.1.rotate.1   object.0.scale   camera.fov_y   camera.eye.0   lighting.global_ambient.2

Files: DIR/frame_00000.png ... (zero-padded to the width of the frame count), DIR/depth_*.png with
--depth (16-bit, 0 = near plane, 65535 = far plane), DIR/frames.csv: index, file, SHA-256, the
animated values, DIR/SHA256SUMS (check with `sha256sum -c SHA256SUMS`) and DIR/dump.json (what
the frames were made from). Files are written under a temporary name and renamed when complete; a
frame is in frames.csv only once its file is. --resume skips frames whose files match frames.csv.

Examples:
  litmus dump examples/default.toml --frames 120 --orbit 360 --out orbit
  litmus dump scene.toml --frames 64 --sweep material.brass.shininess=1:128 --sweep light.1.cutoff=5:60 --out sweep
  litmus dump scene.toml --frames 10000 --shard 2/8 --out part2      (frames 1, 9, 17, ...)
  litmus dump scene.toml --frames 10000 --shard auto --out parts/$SLURM_ARRAY_TASK_ID   (a job array)
  litmus dump merge all parts                                        (the parts as one dump)
  litmus dump examples/default.toml --frames 120 --orbit 360 --out orbit --video orbit.mp4
  litmus dump video orbit -o orbit.apng --fps 24                     (a video of a finished dump)"
)]
pub struct DumpArgs {
    #[command(subcommand)]
    merge: Option<MergeCommand>,
    /// Scene file (TOML). Default: the built-in scene.
    scene: Option<PathBuf>,
    /// Override lighting.shading for every frame.
    #[arg(long, value_enum, value_name = "MODE")]
    shading: Option<ShadingArg>,
    /// Override the image size, e.g. 320x240 (a small orbit for a README, a big one to print).
    #[arg(long, value_parser = parse_size, value_name = "WxH")]
    size: Option<(u32, u32)>,
    /// Number of frames in the whole sequence. Default: the scene's animation.frames.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=100_000_000))]
    frames: Option<u64>,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR", required = true)]
    out: Option<PathBuf>,
    /// png: 8-bit RGBA as `litmus render` writes. exr: 32-bit float RGBA of the unclamped lighting,
    /// rendered to a float color target, for HDR analysis.
    #[arg(long, default_value = "png", value_parser = ["png", "exr"])]
    format: String,
    /// Also write each frame's depth buffer: a 16-bit PNG (0 = near, 65535 = far) or a float EXR
    /// with one channel, Z.
    #[arg(long)]
    depth: bool,
    /// Which implementation renders.
    #[arg(long, value_enum, default_value = "gpu")]
    backend: Backend,
    /// Continue the dump in DIR: skip the frames already complete there (files matching
    /// frames.csv), render the rest. Refused when DIR's dump.json says its frames came from
    /// another scene, meshes, options, litmus version or device (the message says which).
    #[arg(long)]
    resume: bool,
    /// Replace the dump in DIR: remove litmus's own frame files, frames.csv and dump.json
    /// there first (nothing else). Without --force or --resume a DIR holding a dump is refused.
    #[arg(long, conflicts_with = "resume")]
    force: bool,
    /// Render only frames A..B (B excluded) of the sequence, with the same file names.
    #[arg(long, value_name = "A..B", value_parser = parse_range)]
    range: Option<(u64, u64)>,
    /// Render only every N-th frame starting at K-1 (1-based K), e.g. 2/8. `auto` takes K and N
    /// from the job engine (GitLab `parallel:`, a Slurm array, a Kubernetes Indexed Job with
    /// `auto/N`); `litmus dump merge` joins the parts.
    #[arg(long, value_name = "K/N|auto", value_parser = litmus::shard::parse)]
    shard: Option<litmus::shard::ShardArg>,
    /// Sweep a numeric scene value linearly over the run; repeat for several.
    #[arg(long, value_name = "PATH=FROM:TO", value_parser = parse_sweep)]
    sweep: Vec<Sweep>,
    /// Orbit the camera this many degrees about its target over the run.
    #[arg(long, value_name = "DEGREES", allow_hyphen_values = true)]
    orbit: Option<f32>,
    /// The camera orbit's axis.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_axis, default_value = "0,1,0")]
    orbit_axis: Vec3,
    /// Orbit light I this many degrees about the camera's target (axis Y); repeat for several.
    #[arg(long, value_name = "I:DEGREES", value_parser = parse_light_orbit)]
    light_orbit: Vec<(usize, f32)>,
    /// Whether the run is a loop. A loop's end is exclusive (frame i of N at i/N), so the last
    /// frame does not repeat the first and the sequence plays round without a stutter; otherwise
    /// the last frame is the end state (i/(N-1)). auto: a loop when the run is only orbits of
    /// whole turns (--orbit 360, 720, ...).
    #[arg(long = "loop", value_enum, default_value = "auto", value_name = "WHEN")]
    looped: LoopArg,
    /// Record frame N with RenderDoc (into --capture, default DIR/frame_N.rdc): the frames before
    /// it finish first, so the capture holds that frame alone. GPU backend only; RenderDoc's
    /// library (Debian: librenderdoc) is loaded at run time.
    #[arg(long, value_name = "N")]
    capture_frame: Option<u64>,
    /// Where --capture-frame writes its capture.
    #[arg(long, value_name = "FRAME.rdc", requires = "capture_frame")]
    capture: Option<PathBuf>,
    /// No progress bar and no summary line.
    #[arg(long)]
    quiet: bool,
    /// At the end, print the pipeline's counters summed over the frames rendered.
    #[arg(long)]
    stats: bool,
    /// Print the summary as one JSON object on stdout (the folder, frames written and skipped,
    /// time, frames/s; with --stats the counters); the progress bar stays on stderr.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    video: VideoArgs,
}

/// `--video` and `--fps`, of `dump` and `dump merge`.
#[derive(clap::Args, Debug)]
struct VideoArgs {
    /// Also write the frames as a video: .mkv (FFV1, lossless), .mp4 (H.264, plays in a
    /// browser), .webm (VP9) through ffmpeg; .apng (lossless) and .gif by litmus. Written
    /// while the frames render (a --resume'd dump and a merge: from the folder's frames at the
    /// end), under a temporary name renamed when complete.
    #[arg(long, value_name = "FILE")]
    video: Option<PathBuf>,
    /// The video's frames per second (default: the scene's animation.fps, which dump.json
    /// records, else 30).
    #[arg(long, value_name = "N")]
    fps: Option<f64>,
}

fn parse_range(s: &str) -> std::result::Result<(u64, u64), String> {
    let bad = || format!("expected A..B such as 0..100, found `{s}`");
    let (a, b) = s.split_once("..").ok_or_else(bad)?;
    Ok((
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    ))
}

fn parse_axis(s: &str) -> std::result::Result<Vec3, String> {
    let v: std::result::Result<Vec<f32>, _> =
        s.split(',').map(|p| p.trim().parse::<f32>()).collect();
    match v {
        Ok(v) if v.len() == 3 && v.iter().all(|x| x.is_finite()) => Vec3::new(v[0], v[1], v[2])
            .try_normalize()
            .ok_or_else(|| "the axis must not be zero".to_string()),
        _ => Err(format!("expected X,Y,Z such as 0,1,0, found `{s}`")),
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum LoopArg {
    Auto,
    Always,
    Never,
}

fn parse_light_orbit(s: &str) -> std::result::Result<(usize, f32), String> {
    let bad = || format!("expected I:DEGREES such as 0:90, found `{s}`");
    let (i, d) = s.split_once(':').ok_or_else(bad)?;
    let d: f32 = d.trim().parse().map_err(|_| bad())?;
    if !d.is_finite() {
        return Err(bad());
    }
    Ok((i.trim().parse().map_err(|_| bad())?, d))
}

#[derive(clap::Subcommand, Debug)]
enum MergeCommand {
    /// Join the parts of a dump split with --shard or --range into the folder one whole dump
    /// writes, byte for byte (frames, frames.csv, SHA256SUMS, dump.json). Each DIR is a part or
    /// holds parts in folders below it (CI artifacts); all must have the same fingerprint and
    /// together hold every frame.
    Merge {
        #[command(flatten)]
        parts: super::MergeArgs,
        /// Print the result as JSON on stdout.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        video: VideoArgs,
    },
    /// A video of a finished or merged dump folder, its frames checked against SHA256SUMS
    /// first: .mkv (FFV1, lossless), .mp4 (H.264), .webm (VP9) through ffmpeg, .apng (lossless)
    /// and .gif by litmus itself.
    Video {
        /// The dump folder.
        dir: PathBuf,
        /// The video file; its extension picks the format.
        #[arg(short, long, value_name = "FILE")]
        output: PathBuf,
        /// Frames per second. Default: the scene's animation.fps (dump.json records it), else
        /// 30.
        #[arg(long, value_name = "N")]
        fps: Option<f64>,
        /// No progress bar and no summary line.
        #[arg(long)]
        quiet: bool,
    },
}

pub fn run(a: &DumpArgs, gpu: &GpuOptions) -> Result<()> {
    if let Some(sub) = &a.merge {
        return subcommand(sub);
    }
    let out = a
        .out
        .clone()
        .expect("clap requires --out without a subcommand");
    let scene = scene_with_overrides(a.scene.as_ref(), a.shading, a.size, None)?;
    let anim = animation(a, &scene);
    let frames = a.frames.or(anim.frames.map(u64::from)).ok_or_else(|| {
        Error::input("--frames: give the number of frames (or set animation.frames in the scene)")
    })?;
    if let Some(c) = &a.capture {
        super::check_output_file("--capture", c, "rdc", "RenderDoc captures")?;
    }
    let opts = DumpOptions {
        frames,
        out: out.clone(),
        format: if a.format == "exr" {
            dump::Format::Exr
        } else {
            dump::Format::Png
        },
        depth: a.depth,
        backend: a.backend,
        resume: a.resume,
        force: a.force,
        range: a.range,
        shard: a.shard.map(litmus::shard::resolve).transpose()?,
        progress: if a.quiet {
            Progress::Quiet
        } else {
            Progress::Auto
        },
        capture_frame: a.capture_frame,
        gpu: GpuOptions {
            capture: a.capture_frame.map(|i| {
                a.capture
                    .clone()
                    .unwrap_or_else(|| out.join(dump::frame_name("frame", i, frames, "rdc")))
            }),
            ..gpu.clone()
        },
        pipelined: true,
        video: a.video.video.clone().map(|v| {
            let fps = a
                .video
                .fps
                .or(scene.animation.fps.map(f64::from))
                .unwrap_or(dump::video::DEFAULT_FPS);
            (v, fps)
        }),
    };
    let report = dump::dump(&scene, &anim, &opts)?;
    print_report(a, &scene, &out, &opts, &report);
    Ok(())
}

/// The scene's animation with the command line's additions.
fn animation(a: &DumpArgs, scene: &litmus::scene::Scene) -> litmus::scene::animate::Animation {
    let mut anim = scene.animation.clone();
    anim.sweeps.extend(a.sweep.iter().cloned());
    anim.looped = match a.looped {
        LoopArg::Auto => None,
        LoopArg::Always => Some(true),
        LoopArg::Never => Some(false),
    };
    if let Some(deg) = a.orbit {
        anim.camera_orbit = Some(Orbit {
            axis: a.orbit_axis,
            degrees: deg,
        });
    }
    for &(i, degrees) in &a.light_orbit {
        anim.light_orbits.push((
            i,
            Orbit {
                axis: Vec3::Y,
                degrees,
            },
        ));
    }
    anim
}

/// `dump merge` and `dump video`.
fn subcommand(sub: &MergeCommand) -> Result<()> {
    match sub {
        MergeCommand::Merge {
            parts: super::MergeArgs { out, dirs },
            json,
            video: VideoArgs { video, fps },
        } => {
            if let Some(v) = video {
                dump::video::VideoFormat::of("--video", v)?;
                dump::video::check_target(v)?;
            }
            merge(out, dirs, *json)?;
            if let Some(v) = video {
                let (path, n, fps) = dump::video::from_folder(out, v, *fps, Progress::Auto)?;
                if !*json {
                    println!("{}: {n} frames at {fps} frames/s", path.display());
                }
            }
            Ok(())
        }
        MergeCommand::Video {
            dir,
            output,
            fps,
            quiet,
        } => {
            let progress = if *quiet {
                Progress::Quiet
            } else {
                Progress::Auto
            };
            let (path, n, fps) = dump::video::from_folder(dir, output, *fps, progress)?;
            if !quiet {
                println!("{}: {n} frames at {fps} frames/s", path.display());
            }
            Ok(())
        }
    }
}

/// `dump merge`.
fn merge(out: &std::path::Path, dirs: &[PathBuf], json: bool) -> Result<()> {
    let r = dump::merge(out, dirs)?;
    if json {
        let v = serde_json::json!({ "out": out.display().to_string(), "parts": r.parts, "frames": r.frames });
        println!("{}", serde_json::to_string_pretty(&v).expect("JSON"));
    } else {
        println!(
            "{}: {} merged from {}",
            out.display(),
            super::count(r.frames as usize, "frame"),
            super::count(r.parts, "part")
        );
    }
    Ok(())
}

/// What the dump did: JSON alone on stdout with --json, else the counters (--stats), the
/// capture and the summary line (none with --quiet).
fn print_report(
    a: &DumpArgs,
    scene: &litmus::scene::Scene,
    out: &std::path::Path,
    opts: &DumpOptions,
    report: &dump::DumpReport,
) {
    if a.json {
        let json = serde_json::json!({
            "out": out.display().to_string(),
            "frames_written": report.rendered,
            "frames_skipped": report.skipped,
            "seconds": report.seconds,
            "frames_per_second": report.fps(),
            "capture": opts.gpu.capture.as_ref().map(|c| c.display().to_string()),
            "video": report.video.as_ref().map(|v| v.display().to_string()),
            "pipeline_statistics": if a.stats { serde_json::json!(report.gpu_stats) } else { serde_json::Value::Null },
            "counters": if a.stats { serde_json::json!(report.cpu_stats) } else { serde_json::Value::Null },
        });
        println!("{}", serde_json::to_string_pretty(&json).expect("JSON"));
        return;
    }
    if a.stats {
        let ms = report.seconds * 1e3 / report.rendered.max(1) as f64;
        print!(
            "{}",
            litmus::stats::table(
                scene,
                report.gpu_stats.as_ref().map(|s| (s, None)),
                report.cpu_stats.as_ref().map(|s| (s, ms))
            )
        );
    }
    if let (false, Some(c)) = (a.quiet, &opts.gpu.capture) {
        println!(
            "capture: {} (open it with qrenderdoc; docs/study.md)",
            c.display()
        );
    }
    if let (false, Some(v)) = (a.quiet, &report.video) {
        println!("video: {}", v.display());
    }
    if !a.quiet {
        println!(
            "{}: {} frames written{}, {:.2} s, {:.1} frames/s",
            out.display(),
            report.rendered,
            if report.skipped > 0 {
                format!(" ({} already complete, skipped)", report.skipped)
            } else {
                String::new()
            },
            report.seconds,
            report.fps()
        );
    }
}
