//! `litmus bench`: the cost of both backends on the bench scene (a 25,000-triangle sphere),
//! measured in one run: init, first frame, steady-state frame (render + readback) against the
//! driver's own timestamps for the same frames, PNG encoding, and the CPU model's frame.

use std::sync::Arc;
use std::time::{Duration, Instant};

use clap::Args;
use glam::Vec3;

use super::ShadingArg;
use crate::error::Result;
use crate::gpu::{Context, RenderDesc, Renderer, ValidationLog};
use crate::render::{GpuOptions, validated};
use crate::scene::{self, Light, LightKind, Material, MeshSource, Object, Scene};

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Image size.
    #[arg(long, value_parser = super::parse_size, default_value = "1024x1024", value_name = "WxH")]
    size: (u32, u32),
    /// Steady-state frames to time (after the first).
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..=100000))]
    frames: u32,
    #[arg(long, value_enum, default_value = "phong", value_name = "MODE")]
    shading: ShadingArg,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Benchmark `litmus dump` instead: a serial render -> readback -> encode -> write loop
    /// against the pipelined dump, on this many frames of an orbit (use --size 512x512).
    #[arg(long, value_name = "FRAMES")]
    dump: Option<u64>,
}

/// Peak resident memory of this process so far, in MiB (Linux).
fn peak_rss_mib() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let kb: f64 = s
        .lines()
        .find(|l| l.starts_with("VmHWM:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()?;
    Some(kb / 1024.0)
}

fn run_dump_bench(args: &BenchArgs, frames: u64, opts: &GpuOptions) -> Result<()> {
    use crate::dump::{DumpOptions, Progress, dump};
    use crate::scene::animate::{Animation, Orbit};
    let mut scene = bench_scene(args.size.0, args.size.1);
    scene.lighting.shading = args.shading.into();
    let anim = Animation {
        camera_orbit: Some(Orbit {
            axis: Vec3::Y,
            degrees: 360.0,
        }),
        ..Animation::default()
    };
    let base = std::env::temp_dir().join(format!("litmus-dump-bench-{}", std::process::id()));
    let mut results = Vec::new();
    for pipelined in [false, true] {
        let out = base.join(if pipelined { "pipelined" } else { "serial" });
        let o = DumpOptions {
            frames,
            out: out.clone(),
            depth: false,
            format: crate::dump::Format::Png,
            backend: crate::dump::Backend::Gpu,
            resume: false,
            range: None,
            shard: None,
            progress: Progress::Quiet,
            gpu: opts.clone(),
            pipelined,
        };
        let r = dump(&scene, &anim, &o);
        let _ = std::fs::remove_dir_all(&out);
        let r = r?;
        results.push((r.fps(), r.seconds, peak_rss_mib()));
    }
    let _ = std::fs::remove_dir_all(&base);
    let (serial, pipelined) = (results[0], results[1]);
    let tris = crate::scene::prepare(&scene)?.triangle_count();
    if args.json {
        let v = serde_json::json!({
            "frames": frames, "width": args.size.0, "height": args.size.1, "triangles": tris,
            "serial_fps": serial.0, "pipelined_fps": pipelined.0, "speedup": pipelined.0 / serial.0,
            "serial_seconds": serial.1, "pipelined_seconds": pipelined.1,
            "peak_rss_mib_after_serial": serial.2, "peak_rss_mib_after_pipelined": pipelined.2,
        });
        println!("{}", serde_json::to_string_pretty(&v).expect("JSON"));
        return Ok(());
    }
    println!(
        "dump bench: {frames} frames of a {tris}-triangle sphere orbit, {}x{}, {}",
        args.size.0,
        args.size.1,
        scene.lighting.shading.name()
    );
    println!(
        "  serial loop (render, read back, encode, write; one slot)   {:7.1} frames/s  ({:.2} s)",
        serial.0, serial.1
    );
    println!(
        "  pipelined dump (3 slots in flight, encoder threads)        {:7.1} frames/s  ({:.2} s)",
        pipelined.0, pipelined.1
    );
    println!(
        "  speed-up {:.2}x; peak memory {:.0} MiB after the serial run, {:.0} MiB after the pipelined run",
        pipelined.0 / serial.0,
        serial.2.unwrap_or(0.0),
        pipelined.2.unwrap_or(0.0)
    );
    Ok(())
}

/// The bench scene: a 25,000-triangle sphere (2 x 125 slices x 100 bands) filling the view.
pub fn bench_scene(width: u32, height: u32) -> Scene {
    let mut s = Scene::default();
    s.image.width = width;
    s.image.height = height;
    s.camera.eye = Vec3::new(0.0, 0.0, 3.2);
    s.lights.push(Light {
        direction: Vec3::new(-0.4, -0.5, -0.77).normalize(),
        ..Light::default()
    });
    s.lights.push(Light {
        kind: LightKind::Point,
        position: Vec3::new(2.0, 2.0, 3.0),
        diffuse: [0.5, 0.5, 0.5, 1.0],
        attenuation: [1.0, 0.05, 0.0],
        ..Light::default()
    });
    s.materials.push((
        "shiny".into(),
        Material {
            specular: [0.8, 0.8, 0.8, 1.0],
            shininess: 40.0,
            ..Material::default()
        },
    ));
    let mut o = Object::new(MeshSource::Sphere {
        stacks: 101,
        slices: 125,
    });
    o.material = Some("shiny".into());
    s.objects.push(o);
    s
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

pub fn run(args: &BenchArgs, opts: &GpuOptions) -> Result<()> {
    if opts.validate {
        eprintln!("litmus: note: validation is on; timings include the layer's overhead");
    }
    if let Some(frames) = args.dump {
        return run_dump_bench(args, frames, opts);
    }
    let mut scene = bench_scene(args.size.0, args.size.1);
    scene.lighting.shading = args.shading.into();
    let prepared = scene::prepare(&scene)?;
    let log = Arc::new(ValidationLog::default());
    let result = (|| {
        let t = Instant::now();
        let ctx = Arc::new(Context::new(opts.validate, &opts.device, log.clone())?);
        let device = ctx.device_name().to_string();
        let desc = RenderDesc {
            width: scene.image.width,
            height: scene.image.height,
            slots: 1,
            depth: false,
            hdr: false,
        };
        let mut r = Renderer::new(ctx, &prepared, &desc)?;
        let init = ms(t.elapsed());
        let t = Instant::now();
        let first = r.render(&prepared)?;
        let first_ms = ms(t.elapsed());
        let mut frame = Vec::new();
        let mut gpu_total = Vec::new();
        let mut gpu_render = Vec::new();
        let mut last = first.image;
        for _ in 0..args.frames {
            let t = Instant::now();
            let out = r.render(&prepared)?;
            frame.push(ms(t.elapsed()));
            if let Some(g) = out.gpu {
                gpu_total.push(g.total_ns() / 1e6);
                gpu_render.push(g.render_ns / 1e6);
            }
            last = out.image;
        }
        let mut encode = Vec::new();
        for _ in 0..5 {
            let t = Instant::now();
            std::hint::black_box(last.encode_png()?);
            encode.push(ms(t.elapsed()));
        }
        Ok((
            device,
            init,
            first_ms,
            median(frame),
            (!gpu_total.is_empty()).then(|| (median(gpu_total), median(gpu_render))),
            median(encode),
        ))
    })();
    let (device, init, first, steady, gpu, encode) = validated(&log, result)?;
    // The CPU reference model on the same frame, in the same run.
    let t = Instant::now();
    let cpu_image = crate::cpu::render(&prepared);
    let cpu_first = ms(t.elapsed());
    let mut cpu_frames = Vec::new();
    for _ in 0..args.frames.min(10) {
        let t = Instant::now();
        std::hint::black_box(crate::cpu::render(&prepared));
        cpu_frames.push(ms(t.elapsed()));
    }
    let cpu_steady = median(cpu_frames);
    let threads = rayon::current_num_threads();
    drop(cpu_image);
    let tris = prepared.triangle_count();
    let (w, h) = args.size;
    let shading = scene.lighting.shading.name();
    if args.json {
        let v = serde_json::json!({
            "device": device, "width": w, "height": h, "triangles": tris, "shading": shading, "frames": args.frames,
            "init_ms": init, "first_frame_ms": first, "steady_frame_ms": steady,
            "gpu_frame_ms": gpu.map(|g| g.0), "gpu_draw_ms": gpu.map(|g| g.1),
            "steady_over_gpu": gpu.map(|g| steady / g.0), "png_encode_ms": encode,
            "cpu_threads": threads, "cpu_first_frame_ms": cpu_first, "cpu_steady_frame_ms": cpu_steady,
            "cpu_over_gpu": cpu_steady / steady,
        });
        println!("{}", serde_json::to_string_pretty(&v).expect("JSON"));
        return Ok(());
    }
    println!(
        "bench: {tris} triangles, {w}x{h}, {shading}, {} timed frames on {device}",
        args.frames
    );
    println!("  init (instance, device, pipelines' layout, upload)  {init:8.2} ms");
    println!("  first frame (includes the driver's shader JIT)      {first:8.2} ms");
    println!("  steady frame, render + readback (median)            {steady:8.2} ms");
    if let Some((total, draw)) = gpu {
        println!(
            "  driver timestamps: clear+draw {draw:.2} ms, +copy {total:.2} ms; wall/timestamps = {:.3}",
            steady / total
        );
    } else {
        println!("  driver timestamps: not supported on this device");
    }
    println!("  PNG encode (median of 5)                            {encode:8.2} ms");
    println!(
        "  CPU model, {threads} threads: first frame {cpu_first:.2} ms, steady frame {cpu_steady:.2} ms (median of {}) = {:.2} x the GPU frame",
        args.frames.min(10),
        cpu_steady / steady
    );
    Ok(())
}
