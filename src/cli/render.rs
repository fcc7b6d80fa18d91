//! `litmus render`: one frame of a scene to a PNG (or stdout), with its status line and `--stats`.

use super::*;

#[derive(Args, Debug, Default)]
pub(super) struct RenderArgs {
    /// Scene file (TOML, see docs/scene-format.md; `-` reads it from stdin). Default: the
    /// built-in scene (examples/default.toml).
    pub(super) scene: Option<PathBuf>,
    /// Output PNG path (`-`: write the PNG to stdout, the status line then goes to stderr).
    #[arg(short, long, default_value = "litmus.png", value_name = "OUT.png")]
    pub(super) output: PathBuf,
    /// Override lighting.shading.
    #[arg(long, value_enum, value_name = "MODE")]
    pub(super) shading: Option<ShadingArg>,
    /// Override the image size, e.g. 1024x768.
    #[arg(long, value_parser = parse_size, value_name = "WxH")]
    pub(super) size: Option<(u32, u32)>,
    /// Write one term of the lighting equation as the image instead of the lit color,
    /// evaluated where the shading mode lights (per vertex for flat and Gouraud, per fragment
    /// for Phong): the seed's term-by-term figure for any scene. Both backends.
    #[arg(long, value_enum, value_name = "TERM")]
    pub(super) term: Option<Term>,
    /// Which implementation renders: the Vulkan device, or the CPU reference model.
    #[arg(long, value_enum, default_value = "gpu")]
    pub(super) backend: Backend,
    /// Print what the pipeline did: vertex and fragment invocations, clipping, lighting
    /// evaluations, time per pass (the device's pipeline statistics and timestamp queries, or
    /// the CPU model's own counters).
    #[arg(long)]
    pub(super) stats: bool,
    /// Print the result as one JSON object on stdout (the output, its size, mode, device and
    /// time; with --stats the counters too) and the human status line on stderr, so stdout
    /// can go straight to a JSON parser.
    #[arg(long)]
    pub(super) json: bool,
    /// Print nothing on success (errors and warnings still go to stderr).
    #[arg(long, short)]
    pub(super) quiet: bool,
    /// Record the frame with RenderDoc into FRAME.rdc (open it with qrenderdoc or renderdoccmd):
    /// RenderDoc's library (Debian: librenderdoc) is loaded at run time, GPU backend only.
    #[arg(long, value_name = "FRAME.rdc")]
    pub(super) capture: Option<PathBuf>,
}

pub(super) fn render(args: &RenderArgs, gpu: &GpuArgs) -> Result<()> {
    let start = Instant::now();
    let scene = scene_with_overrides(args.scene.as_ref(), args.shading, args.size, args.term)?;
    let to_stdout = args.output.as_os_str() == "-";
    if !to_stdout {
        check_output_path("-o", &args.output)?;
    } else if args.json {
        return Err(Error::input(
            "-o - and --json both want stdout: write the image to a file, or leave out --json",
        ));
    }
    if let Some(c) = &args.capture {
        check_output_file("--capture", c, "rdc", "RenderDoc captures")?;
    }
    Footprint::frame(scene.image.width, scene.image.height, args.backend).check(gpu.max_memory)?;
    let mut prepared = scene::prepare(&scene)?;
    super::term_for_function(&mut prepared, gpu.function.as_deref())?;
    let opts = GpuOptions {
        capture: args.capture.clone(),
        ..gpu.options()
    };
    // Counted now: the render lets go of the meshes once the device has them.
    let (objects, triangles) = (scene.objects.len(), prepared.triangle_count());
    let (frame, device, ms) = litmus::backend::run(args.backend, &opts, |s| {
        let t = Instant::now();
        let frame = s.render_only_frame(&mut prepared)?;
        Ok((frame, s.device_name(), t.elapsed().as_secs_f64() * 1e3))
    })?;
    let (table, json) = frame_stats(&scene, &frame, &device, ms);
    write_image(&frame.image, &args.output, to_stdout)?;
    let seconds = start.elapsed().as_secs_f64();
    let status = status_line(args, &scene, triangles, &device, seconds);
    if args.json {
        if !args.quiet {
            eprintln!("{status}");
        }
        let mut out = serde_json::json!({
            "output": args.output.display().to_string(),
            "width": scene.image.width,
            "height": scene.image.height,
            "shading": scene.lighting.shading.name(),
            "objects": objects,
            "triangles": triangles,
            "device": device,
            "seconds": seconds,
            "capture": args.capture.as_ref().map(|c| c.display().to_string()),
            // The process's peak so far, the PNG encoded and written.
            "peak_memory_mib": litmus::memory::peak_resident_mib(),
        });
        if let (true, serde_json::Value::Object(stats)) = (args.stats, json) {
            out.as_object_mut().expect("an object").extend(stats);
        }
        println!("{}", serde_json::to_string_pretty(&out).expect("JSON"));
        return Ok(());
    }
    if !args.quiet {
        if to_stdout {
            eprintln!("{status}");
        } else {
            println!("{status}");
        }
    }
    if args.stats {
        let table =
            table.unwrap_or_else(|| "stats: this device has no pipelineStatisticsQuery\n".into());
        if to_stdout {
            eprint!("{table}");
        } else {
            print!("{table}");
        }
    }
    Ok(())
}

/// `render`'s one-line summary (and where the capture went).
pub(super) fn status_line(
    args: &RenderArgs,
    scene: &scene::Scene,
    triangles: usize,
    device: &str,
    seconds: f64,
) -> String {
    let mut status = format!(
        "{}: {}x{} {} ({}, {}) on {device} in {seconds:.3} s",
        args.output.display(),
        scene.image.width,
        scene.image.height,
        scene.lighting.shading.name(),
        count(scene.objects.len(), "object"),
        count(triangles, "triangle"),
    );
    if let Some(c) = &args.capture {
        status += &format!(
            "\ncapture: {} (open it with qrenderdoc; docs/study.md)",
            c.display()
        );
    }
    status
}

/// A frame's counters, as the `--stats` table (None: the device has no pipeline statistics)
/// and as JSON.
pub(super) fn frame_stats(
    scene: &scene::Scene,
    frame: &litmus::backend::Frame,
    device: &str,
    ms: f64,
) -> (Option<String>, serde_json::Value) {
    match (&frame.counters, &frame.stats) {
        (Some(counters), _) => (
            Some(litmus::stats::table(scene, None, Some((counters, ms)))),
            serde_json::json!({ "backend": "cpu", "counters": counters, "frame_ms": ms }),
        ),
        (None, stats) => (
            stats
                .as_ref()
                .map(|s| litmus::stats::table(scene, Some((s, frame.gpu)), None)),
            serde_json::json!({
                "backend": "gpu", "device": device, "pipeline_statistics": stats,
                "lighting_evaluations": stats.as_ref().map(|s| litmus::stats::gpu_lighting_evaluations(s, scene)),
                "gpu_render_ms": frame.gpu.map(|t| t.render_ns / 1e6), "gpu_copy_ms": frame.gpu.map(|t| t.copy_ns / 1e6),
            }),
        ),
    }
}

/// The PNG to `path`, or to stdout.
pub(super) fn write_image(
    image: &litmus::pixels::Rgba8,
    path: &std::path::Path,
    to_stdout: bool,
) -> Result<()> {
    if !to_stdout {
        return image.write_png(path);
    }
    use std::io::Write;
    let bytes = image.encode_png()?;
    std::io::stdout()
        .lock()
        .write_all(&bytes)
        .map_err(|e| Error::runtime(format!("cannot write the PNG to stdout: {e}")))
}
