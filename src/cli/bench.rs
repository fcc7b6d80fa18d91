//! `litmus bench`: prints the figures `litmus::bench` measures, as a table or JSON.

use clap::Args;

use super::figures::{range, ratio};
use super::{ShadingArg, baseline};
use litmus::backend::GpuOptions;
use litmus::bench::{self, bench_scene};
use litmus::error::{Error, Result};
use std::path::Path;

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Scene file to benchmark (TOML). Default: the built-in 25,000-triangle sphere with two
    /// lights, at 1024x1024, Phong.
    scene: Option<std::path::PathBuf>,
    /// Image size. Default: the scene's (1024x1024 for the built-in sphere).
    #[arg(long, value_parser = super::parse_size, value_name = "WxH")]
    size: Option<(u32, u32)>,
    /// Steady-state frames to time (after the first).
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..=100000))]
    frames: u32,
    /// Override lighting.shading. Default: the scene's (phong for the built-in sphere).
    #[arg(long, value_enum, value_name = "MODE")]
    shading: Option<ShadingArg>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Benchmark `litmus dump` instead: a serial render -> readback -> encode -> write loop
    /// against the pipelined dump, to PNG, then the pipelined dump to EXR, on this many frames
    /// of an orbit (use --size 512x512).
    #[arg(long, value_name = "FRAMES")]
    dump: Option<u64>,
    /// Compare with OpenGL's fixed-function pipeline instead: the built-in sphere drawn by
    /// examples/gl/fixed_function.c (glLight/glMaterial, per-vertex lighting, glReadPixels) on
    /// OSMesa, Mesa's off-screen GL on the same llvmpipe, compiled here (needs gcc and
    /// libosmesa6-dev); litmus in Gouraud shading; both started afresh each round, the rounds
    /// alternating which goes first. Each figure is the range of the rounds' medians. With
    /// --dump: the dump of the sphere (Gouraud) against GL rendering and reading back as many
    /// frames without writing any, run before and after litmus's.
    #[arg(long, conflicts_with_all = ["scene", "shading"])]
    gl: bool,
    /// Compare with another build of litmus: the program at this path (the build before
    /// yours, e.g. `git worktree add /tmp/before HEAD~1 && cargo build --release` there). Both
    /// run afresh each round as processes, the rounds alternating which goes first: each
    /// one's `bench --json` on the scene (steady frame, start) and `litmus render` of it (one
    /// frame's whole process), and the two PNGs compared byte for byte. A SCENE file is read
    /// where it is by both, with --size and --shading passed on. With --gl: after GL's table,
    /// on the same sphere.
    #[arg(long, value_name = "LITMUS", conflicts_with = "dump")]
    baseline: Option<std::path::PathBuf>,
    /// Rounds of --gl and --baseline [default: 5].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100))]
    rounds: Option<u32>,
}

pub fn run(args: &BenchArgs, opts: &GpuOptions) -> Result<()> {
    if args.rounds.is_some() && !args.gl && args.baseline.is_none() {
        return Err(Error::input(
            "--rounds: only --gl and --baseline run rounds; add one of them",
        ));
    }
    if let Some(other) = &args.baseline {
        baseline::check_program(other)?;
    }
    if opts.validate {
        eprintln!("litmus: note: validation is on; timings include the layer's overhead");
    }
    let mut scene = match &args.scene {
        Some(p) => litmus::scene::format::load(p)?,
        None => bench_scene(1024, 1024),
    };
    if let Some((w, h)) = args.size {
        (scene.image.width, scene.image.height) = (w, h);
    }
    if let Some(s) = args.shading {
        scene.lighting.shading = s.into();
    }
    if let Some(frames) = args.dump {
        return dump(&scene, frames, args.json, args.gl, opts);
    }
    if args.gl || args.baseline.is_some() {
        return rounds(scene, args, opts);
    }
    let b = bench::frames(&scene, args.frames, opts)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&b).expect("JSON"));
        return Ok(());
    }
    let (w, h, steady) = (b.width, b.height, b.steady_frame_ms);
    println!(
        "bench: {} triangles, {w}x{h}, {}, {} timed frames on {}",
        b.triangles, b.shading, b.frames, b.device
    );
    println!(
        "  init (instance, device, pipelines' layout, upload)  {:8.2} ms",
        b.init_ms
    );
    println!(
        "  first frame (includes the driver's shader JIT)      {:8.2} ms",
        b.first_frame_ms
    );
    println!("  steady frame, render + readback (median)            {steady:8.2} ms");
    match (b.gpu_frame_ms, b.gpu_draw_ms) {
        (Some(total), Some(draw)) => println!(
            "  driver timestamps: clear+draw {draw:.2} ms, +copy {total:.2} ms; wall/timestamps = {:.3}",
            steady / total
        ),
        _ => println!("  driver timestamps: not supported on this device"),
    }
    println!(
        "  PNG encode (median of 5)                            {:8.2} ms",
        b.png_encode_ms
    );
    println!(
        "  CPU model, {} threads: first frame {:.2} ms, steady frame {:.2} ms (median of {}) = {:.2} x the GPU frame",
        b.cpu_threads, b.cpu_first_frame_ms, b.cpu_steady_frame_ms, b.cpu_frames, b.cpu_over_gpu
    );
    Ok(())
}

/// `bench --dump FRAMES`: the dump benchmark, as a table or JSON.
fn dump(
    scene: &litmus::scene::Scene,
    frames: u64,
    json: bool,
    gl: bool,
    opts: &GpuOptions,
) -> Result<()> {
    let (w, h) = (scene.image.width, scene.image.height);
    let b = match gl {
        true => bench::dump_against_gl(w, h, frames, opts)?,
        false => bench::dump(scene, frames, opts)?,
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&b).expect("JSON"));
        return Ok(());
    }
    println!(
        "dump bench: {frames} frames of a {}-triangle orbit, {}x{}, {}",
        b.triangles,
        b.width,
        b.height,
        match gl {
            true => "gouraud",
            false => scene.lighting.shading.name(),
        }
    );
    println!(
        "  render + read back only (3 slots in flight, no files)      {:7.1} frames/s",
        b.render_only_fps
    );
    println!(
        "  serial loop (render, read back, encode, write; one slot)   {:7.1} frames/s  ({:.2} s)",
        b.serial_fps, b.serial_seconds
    );
    println!(
        "  pipelined dump (3 slots in flight, encoder threads)        {:7.1} frames/s  ({:.2} s)",
        b.pipelined_fps, b.pipelined_seconds
    );
    println!(
        "  pipelined dump to EXR (float target, unclamped)            {:7.1} frames/s",
        b.exr_fps
    );
    println!(
        "  pipelined / render-only {:.2}; speed-up over serial {:.2}x; peak memory {:.0} MiB after the serial run, {:.0} MiB after the pipelined run",
        b.pipelined_over_render_only,
        b.speedup,
        b.peak_rss_mib_after_serial.unwrap_or(0.0),
        b.peak_rss_mib_after_pipelined.unwrap_or(0.0)
    );
    if let (Some(fps), Some(over)) = (b.gl_fps, b.pipelined_over_gl) {
        println!(
            "  GL's fixed-function loop (draw, glReadPixels, no files)    {:.1}-{:.1} frames/s (before, after); the pipelined dump {:.2}-{:.2}x it",
            fps[0], fps[1], over[0], over[1]
        );
    }
    Ok(())
}

/// `bench --gl` and `--baseline`: litmus against GL's fixed-function pipeline, then against
/// the build before, as tables or as one JSON object.
fn rounds(mut scene: litmus::scene::Scene, args: &BenchArgs, opts: &GpuOptions) -> Result<()> {
    let rounds = args.rounds.unwrap_or(5);
    let gl = match args.gl {
        true => Some(gl(&scene, args.frames, rounds, args.json, opts)?),
        false => None,
    };
    let before = match &args.baseline {
        Some(other) => {
            if args.gl {
                // The sphere GL drew, in the shading it drew.
                scene.lighting.shading = litmus::scene::Shading::Gouraud;
            }
            if !args.json {
                eprintln!(
                    "bench --baseline: {rounds} round(s) of {} frames, each build's bench --json and render",
                    args.frames
                );
            }
            let source = match &args.scene {
                Some(file) => {
                    let mut overrides = Vec::new();
                    if let Some((w, h)) = args.size {
                        overrides.extend(["--size".to_string(), format!("{w}x{h}")]);
                    }
                    if args.shading.is_some() {
                        let name = scene.lighting.shading.name().to_string();
                        overrides.extend(["--shading".to_string(), name]);
                    }
                    baseline::Source::File(file, overrides)
                }
                None => baseline::Source::Made(&scene),
            };
            let b = baseline::run(source, other, args.frames, rounds, opts)?;
            if !args.json {
                baseline::print(&b);
            }
            Some(b)
        }
        None => None,
    };
    if args.json {
        let json = match (gl, before) {
            (Some(g), None) => serde_json::to_value(g),
            (None, Some(b)) => serde_json::to_value(b),
            (g, b) => Ok(serde_json::json!({ "gl": g, "baseline": b })),
        };
        println!(
            "{}",
            serde_json::to_string_pretty(&json.expect("JSON")).expect("JSON")
        );
    }
    Ok(())
}

/// `bench --gl`: litmus against GL's fixed-function pipeline; its table unless `json`.
fn gl(
    scene: &litmus::scene::Scene,
    frames: u32,
    rounds: u32,
    json: bool,
    opts: &GpuOptions,
) -> Result<bench::VsGl> {
    let (w, h) = (scene.image.width, scene.image.height);
    if !json {
        eprintln!(
            "bench --gl: compiling examples/gl/fixed_function.c, then {rounds} rounds of {frames} frames a side"
        );
    }
    let render = |scene: &Path, png: &Path| render_process(scene, png, opts);
    let b = bench::against_gl(w, h, frames, rounds, opts, &render)?;
    if json {
        return Ok(b);
    }
    println!(
        "bench --gl: {} triangles, {w}x{h}, Gouraud, {} rounds of {} frames, alternating; litmus on {}, GL's fixed-function pipeline on OSMesa",
        b.triangles, b.rounds, b.frames, b.device
    );
    println!("                                        litmus (ms)       GL (ms)       litmus / GL");
    println!(
        "  steady frame, with its readback    {:>14} {:>14} {:>14}",
        range(&b.litmus_steady_ms),
        range(&b.gl_steady_ms),
        ratio(&b.litmus_steady_ms, &b.gl_steady_ms)
    );
    println!(
        "  start: setup and the first frame   {:>14} {:>14} {:>14}",
        range(&b.litmus_start_ms),
        range(&b.gl_start_ms),
        ratio(&b.litmus_start_ms, &b.gl_start_ms)
    );
    println!(
        "  one frame, the whole process       {:>14} {:>14} {:>14}",
        range(&b.litmus_one_frame_process_ms),
        range(&b.gl_one_frame_process_ms),
        ratio(&b.litmus_one_frame_process_ms, &b.gl_one_frame_process_ms)
    );
    let gpu = match b.gpu_frame_ms.is_empty() {
        true => "no timestamps on this device".to_string(),
        false => format!(
            "the driver's timestamps for litmus's frame {} ms",
            range(&b.gpu_frame_ms)
        ),
    };
    println!(
        "  the floor: a clear and its readback, no sphere, {} ms; {gpu}",
        range(&b.floor_ms)
    );
    println!(
        "  the last frames agree: {:.1}% of pixels within 2 levels, at most {} apart",
        b.agree_within_2_percent, b.max_difference
    );
    Ok(b)
}

/// `litmus render SCENE -o PNG` run as a process of this program, on the device `opts` names: its wall time,
/// exec to exit, in milliseconds.
fn render_process(
    scene: &std::path::Path,
    png: &std::path::Path,
    opts: &GpuOptions,
) -> Result<f64> {
    let exe = std::env::current_exe()
        .map_err(|e| Error::runtime(format!("cannot find this program: {e}")))?;
    baseline::render_process(&exe, (scene, &[]), png, opts)
}
