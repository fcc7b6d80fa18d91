//! The measurements behind `litmus bench`: on the bench scene (a 25,000-triangle sphere), both
//! backends in one run (init, first frame, steady frame against the driver's timestamps, PNG
//! encoding, the CPU model's frame), and the frame dumper serial against pipelined. Returns
//! figures; printing them is the command line's job.

pub mod gl;

use std::time::{Duration, Instant};

use glam::Vec3;

use crate::backend::{self, Backend, GpuOptions};
use crate::error::Result;
use crate::gpu::RenderDesc;
use crate::scene::{self, Light, LightKind, Material, MeshSource, Object, Scene};

/// The bench scene: a 25,000-triangle sphere (2 x 125 slices x 100 bands) filling the view,
/// lit by a directional and a point light.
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

/// The frame benchmark's figures, in milliseconds unless named otherwise. Fields in
/// alphabetical order: the JSON output lists them so.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FrameBench {
    /// The CPU model's first frame (its setup included).
    pub cpu_first_frame_ms: f64,
    /// The CPU model's steady frame over the GPU's.
    pub cpu_over_gpu: f64,
    /// The CPU model's steady frame, median.
    pub cpu_steady_frame_ms: f64,
    /// Threads the CPU model rendered with.
    pub cpu_threads: usize,
    /// The Vulkan device's name.
    pub device: String,
    /// The device's first frame: pipelines, upload, render and readback.
    pub first_frame_ms: f64,
    /// Steady frames timed (after the first).
    pub frames: u32,
    /// The driver's timestamps: clear + draw.
    pub gpu_draw_ms: Option<f64>,
    /// The driver's timestamps: clear + draw + copy.
    pub gpu_frame_ms: Option<f64>,
    /// The image's height in pixels.
    pub height: u32,
    /// Instance, device, pipeline layout, upload.
    pub init_ms: f64,
    /// Encoding the frame as a PNG.
    pub png_encode_ms: f64,
    /// The shading model (`flat`, `gouraud`, `phong`).
    pub shading: String,
    /// Render + readback, median.
    pub steady_frame_ms: f64,
    /// Wall time over the driver's timestamps for the same frames.
    pub(crate) steady_over_gpu: Option<f64>,
    /// Triangles drawn per frame.
    pub triangles: usize,
    /// The image's width in pixels.
    pub width: u32,
    /// CPU frames timed.
    #[serde(skip)]
    pub cpu_frames: u32,
}

/// Time `frames` steady frames of `scene` on the GPU, then on the CPU model (up to 10).
pub fn frames(scene: &Scene, frames: u32, opts: &GpuOptions) -> Result<FrameBench> {
    let prepared = scene::prepare(scene)?;
    let t = Instant::now();
    let gpu = backend::run(Backend::Gpu, opts, |session| {
        let device = session.device_name();
        let r = session.renderer(&prepared, &RenderDesc::single(scene))?;
        let init = ms(t.elapsed());
        let t = Instant::now();
        let mut last = r.render(&prepared)?.image;
        let first = ms(t.elapsed());
        let (mut wall, mut total, mut draw) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..frames {
            let t = Instant::now();
            let out = r.render(&prepared)?;
            wall.push(ms(t.elapsed()));
            if let Some(g) = out.gpu {
                total.push(g.total_ns() / 1e6);
                draw.push(g.render_ns / 1e6);
            }
            last = out.image;
        }
        let mut encode = Vec::new();
        for _ in 0..5 {
            let t = Instant::now();
            std::hint::black_box(last.encode_png()?);
            encode.push(ms(t.elapsed()));
        }
        let timestamps = (!total.is_empty()).then(|| (median(total), median(draw)));
        Ok((
            device,
            init,
            first,
            median(wall),
            timestamps,
            median(encode),
        ))
    })?;
    let (device, init, first, steady, timestamps, encode) = gpu;
    // The CPU reference model on the same frame, in the same run.
    let t = Instant::now();
    std::hint::black_box(crate::cpu::render(&prepared));
    let cpu_first = ms(t.elapsed());
    let cpu_frames = frames.min(10);
    let mut cpu = Vec::new();
    for _ in 0..cpu_frames {
        let t = Instant::now();
        std::hint::black_box(crate::cpu::render(&prepared));
        cpu.push(ms(t.elapsed()));
    }
    let cpu_steady = median(cpu);
    Ok(FrameBench {
        cpu_first_frame_ms: cpu_first,
        cpu_over_gpu: cpu_steady / steady,
        cpu_steady_frame_ms: cpu_steady,
        cpu_threads: rayon::current_num_threads(),
        device,
        first_frame_ms: first,
        frames,
        gpu_draw_ms: timestamps.map(|g| g.1),
        gpu_frame_ms: timestamps.map(|g| g.0),
        height: scene.image.height,
        init_ms: init,
        png_encode_ms: encode,
        shading: scene.lighting.shading.name().to_string(),
        steady_frame_ms: steady,
        steady_over_gpu: timestamps.map(|g| steady / g.0),
        triangles: prepared.triangle_count(),
        width: scene.image.width,
        cpu_frames,
    })
}

/// litmus against GL's fixed-function pipeline on the bench scene (`gl.rs`), Gouraud: both
/// started afresh each round, rounds alternating which goes first (fields in alphabetical
/// order, as the JSON lists them). Each per-round figure is that round's median.
#[derive(Clone, Debug, serde::Serialize)]
pub struct VsGl {
    /// The share of pixels (percent) whose channels all differ by at most 2 levels between
    /// the two last frames, and the largest difference: the two draw the same picture.
    pub agree_within_2_percent: f64,
    /// litmus's device.
    pub device: String,
    /// litmus's clear + readback frame of the same size without the sphere (the floor a frame
    /// cannot go under), per round.
    pub floor_ms: Vec<f64>,
    /// Steady frames a round, each side.
    pub frames: u32,
    /// GL's whole process for one frame (exec to exit: its context, setup, one frame read
    /// back), per round.
    pub gl_one_frame_process_ms: Vec<f64>,
    /// GL's context, setup and first frame, per round.
    pub gl_start_ms: Vec<f64>,
    /// GL's steady frame (draw + glReadPixels), per round.
    pub gl_steady_ms: Vec<f64>,
    /// litmus's frame as the driver's timestamps measure it (clear, draw, copy), per round.
    pub gpu_frame_ms: Vec<f64>,
    /// The image's height.
    pub height: u32,
    /// `litmus render` of the same scene (written to a scene file) to a PNG, exec to exit,
    /// per round.
    pub litmus_one_frame_process_ms: Vec<f64>,
    /// litmus's instance, device, pipelines, upload and first frame, per round.
    pub litmus_start_ms: Vec<f64>,
    /// litmus's steady frame (render + readback), per round.
    pub litmus_steady_ms: Vec<f64>,
    /// The largest channel difference between the two last frames.
    pub max_difference: u8,
    /// Rounds.
    pub rounds: u32,
    /// Triangles a frame (both).
    pub triangles: usize,
    /// The image's width.
    pub width: u32,
}

/// `scene` as a scene file at `path` (what another process renders: `litmus render`, the build
/// before's), its paths as they are.
pub fn write_scene_file(scene: &Scene, path: &std::path::Path) -> Result<()> {
    let text = crate::scene::write::to_toml(scene, "# litmus bench's scene\n", |p| {
        p.display().to_string()
    });
    std::fs::write(path, text)
        .map_err(|e| crate::error::Error::runtime(format!("cannot write {}: {e}", path.display())))
}

/// How a litmus process renders a scene file to a PNG (`litmus render SCENE -o PNG`), timed in
/// milliseconds: the caller's, which knows its program (the library starts none but its
/// workers).
pub type RenderProcess<'a> = &'a dyn Fn(&std::path::Path, &std::path::Path) -> Result<f64>;

/// `rounds` rounds of litmus and GL's fixed-function reference (compiled here, gl.rs) on the
/// bench scene at `width` x `height`, Gouraud, `frames` steady frames each; one frame's whole
/// process timed by `render_process`.
pub fn against_gl(
    width: u32,
    height: u32,
    frames: u32,
    rounds: u32,
    opts: &GpuOptions,
    render_process: RenderProcess,
) -> Result<VsGl> {
    let mut scene = bench_scene(width, height);
    scene.lighting.shading = scene::Shading::Gouraud;
    let prepared = scene::prepare(&scene)?;
    let mut empty = scene.clone();
    empty.objects.clear();
    let bare = scene::prepare(&empty)?;
    let program = gl::GlProgram::build()?;
    // The scene as a file, for `litmus render`'s whole process.
    let scratch = crate::files::Scratch::new("bench-gl")?;
    let scene_file = scratch.path().join("bench.toml");
    let png = scratch.path().join("frame.png");
    write_scene_file(&scene, &scene_file)?;
    let mut v = VsGl {
        agree_within_2_percent: 0.0,
        device: String::new(),
        floor_ms: Vec::new(),
        frames,
        gl_one_frame_process_ms: Vec::new(),
        gl_start_ms: Vec::new(),
        gl_steady_ms: Vec::new(),
        gpu_frame_ms: Vec::new(),
        height,
        litmus_one_frame_process_ms: Vec::new(),
        litmus_start_ms: Vec::new(),
        litmus_steady_ms: Vec::new(),
        max_difference: 0,
        rounds,
        triangles: prepared.triangle_count(),
        width,
    };
    let (mut ours, mut theirs) = (None, None);
    for round in 0..rounds {
        let last = round + 1 == rounds;
        for side in [round % 2, 1 - round % 2] {
            if side == 1 {
                let (run, image) = program.run(width, height, frames, last)?;
                if run.triangles != v.triangles {
                    return Err(crate::error::Error::runtime(format!(
                        "the GL reference drew {} triangles, litmus {}",
                        run.triangles, v.triangles
                    )));
                }
                v.gl_start_ms.push(run.setup_ms + run.first_frame_ms);
                v.gl_steady_ms.push(median(run.frames_ms));
                theirs = image.or(theirs);
                v.gl_one_frame_process_ms
                    .push(program.run(width, height, 0, false)?.0.process_ms);
                continue;
            }
            v.litmus_one_frame_process_ms
                .push(render_process(&scene_file, &png)?);
            let t = Instant::now();
            let (device, first, steady, gpu, floor, image) =
                backend::run(Backend::Gpu, opts, |session| {
                    let r = session.renderer(&prepared, &RenderDesc::single(&scene))?;
                    let mut image = r.render(&prepared)?.image;
                    let first = ms(t.elapsed());
                    let (mut wall, mut gpu) = (Vec::new(), Vec::new());
                    for _ in 0..frames {
                        let t = Instant::now();
                        let out = r.render(&prepared)?;
                        wall.push(ms(t.elapsed()));
                        gpu.extend(out.gpu.map(|g| g.total_ns() / 1e6));
                        image = out.image;
                    }
                    let f = session.renderer(&bare, &RenderDesc::single(&empty))?;
                    f.render(&bare)?;
                    let mut floor = Vec::new();
                    for _ in 0..frames {
                        let t = Instant::now();
                        f.render(&bare)?;
                        floor.push(ms(t.elapsed()));
                    }
                    let gpu = (!gpu.is_empty()).then(|| median(gpu));
                    Ok((
                        session.device_name(),
                        first,
                        median(wall),
                        gpu,
                        median(floor),
                        image,
                    ))
                })?;
            v.device = device;
            v.litmus_start_ms.push(first);
            v.litmus_steady_ms.push(steady);
            v.gpu_frame_ms.extend(gpu);
            v.floor_ms.push(floor);
            ours = Some(image);
        }
    }
    if let (Some(a), Some(b)) = (&ours, &theirs) {
        let mut within = 0usize;
        for (p, q) in a.pixels.chunks_exact(4).zip(b.pixels.chunks_exact(4)) {
            let d = (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap_or(0);
            v.max_difference = v.max_difference.max(d);
            within += usize::from(d <= 2);
        }
        v.agree_within_2_percent = 100.0 * within as f64 / (a.pixels.len() / 4) as f64;
    }
    Ok(v)
}

/// The dump benchmark's figures (fields in alphabetical order, as the JSON lists them).
#[derive(Clone, Debug, serde::Serialize)]
pub struct DumpBench {
    /// Frames per second of the pipelined dump to 32-bit float EXR (a float target, the
    /// unclamped lighting, the encoders off the render path as for PNG).
    pub exr_fps: f64,
    /// Frames dumped by each run.
    pub frames: u64,
    /// GL's fixed-function pipeline drawing as many frames of the bench scene and reading each
    /// back, writing no file (gl.rs), frames per second: one run before litmus's, one after
    /// (`dump_against_gl` only).
    pub gl_fps: Option<[f64; 2]>,
    /// The frames' height in pixels.
    pub height: u32,
    /// The process's peak resident memory after the pipelined run (Linux only).
    pub peak_rss_mib_after_pipelined: Option<f64>,
    /// The process's peak resident memory after the serial run (Linux only).
    pub peak_rss_mib_after_serial: Option<f64>,
    /// Frames per second of the pipelined dump (frames in flight, encoders off the render thread).
    pub pipelined_fps: f64,
    /// The pipelined dump's rate over GL's loop's, the two runs' range (`dump_against_gl`).
    pub pipelined_over_gl: Option<[f64; 2]>,
    /// The pipelined dump's rate over `render_only_fps`: 1 when encoding and writing are hidden.
    pub pipelined_over_render_only: f64,
    /// Wall time of the pipelined dump.
    pub pipelined_seconds: f64,
    /// The same frames rendered and read back only (three slots in flight, nothing encoded or
    /// written): the rate a dump could at best reach.
    pub render_only_fps: f64,
    /// Frames per second with one frame at a time, encoded and written before the next.
    pub serial_fps: f64,
    /// Wall time of the serial dump.
    pub serial_seconds: f64,
    /// The pipelined rate over the serial one.
    pub speedup: f64,
    /// Triangles drawn per frame.
    pub triangles: usize,
    /// The frames' width in pixels.
    pub width: u32,
}

/// `frames` frames of a camera orbit of `scene` through `litmus dump` on the GPU: serially
/// (one slot, encoding inline), then pipelined (three slots, encoder threads), to PNG; then
/// pipelined to EXR.
pub fn dump(scene: &Scene, frames: u64, opts: &GpuOptions) -> Result<DumpBench> {
    use crate::dump::{DumpOptions, Format, Progress};
    use crate::scene::animate::{Animation, Orbit};
    let anim = Animation {
        camera_orbit: Some(Orbit {
            axis: Vec3::Y,
            degrees: 360.0,
        }),
        ..Animation::default()
    };
    let render_only = render_only_fps(scene, &anim, frames, opts)?;
    let base = crate::files::Scratch::new("dump-bench")?;
    let mut results = Vec::new();
    for (pipelined, format) in [
        (false, Format::Png),
        (true, Format::Png),
        (true, Format::Exr),
    ] {
        let out = base
            .path()
            .join(if pipelined { "pipelined" } else { "serial" });
        let o = DumpOptions {
            frames,
            out: out.clone(),
            depth: false,
            format,
            backend: Backend::Gpu,
            resume: false,
            force: true,
            range: None,
            shard: None,
            progress: Progress::Quiet,
            capture_frame: None,
            gpu: opts.clone(),
            pipelined,
            video: None,
        };
        let r = crate::dump::dump(scene, &anim, &o);
        let _ = std::fs::remove_dir_all(&out);
        let r = r?;
        results.push((r.fps(), r.seconds, crate::memory::peak_resident_mib()));
    }
    let (serial, pipelined, exr) = (results[0], results[1], results[2]);
    Ok(DumpBench {
        exr_fps: exr.0,
        frames,
        gl_fps: None,
        height: scene.image.height,
        peak_rss_mib_after_pipelined: pipelined.2,
        peak_rss_mib_after_serial: serial.2,
        pipelined_fps: pipelined.0,
        pipelined_over_gl: None,
        pipelined_over_render_only: pipelined.0 / render_only,
        pipelined_seconds: pipelined.1,
        render_only_fps: render_only,
        serial_fps: serial.0,
        serial_seconds: serial.1,
        speedup: pipelined.0 / serial.0,
        triangles: scene::prepare(scene)?.triangle_count(),
        width: scene.image.width,
    })
}

/// `dump` of the bench scene at `width` x `height` in Gouraud against GL's fixed-function
/// reference (gl.rs) rendering and reading back as many frames without writing any, run just
/// before and just after litmus's runs.
pub fn dump_against_gl(
    width: u32,
    height: u32,
    frames: u64,
    opts: &GpuOptions,
) -> Result<DumpBench> {
    let mut scene = bench_scene(width, height);
    scene.lighting.shading = scene::Shading::Gouraud;
    let program = gl::GlProgram::build()?;
    let n = u32::try_from(frames).unwrap_or(u32::MAX);
    let gl_fps = || -> Result<f64> {
        let (run, _) = program.run(width, height, n, false)?;
        Ok(run.frames_ms.len() as f64 / (run.frames_ms.iter().sum::<f64>() / 1e3).max(1e-9))
    };
    let before = gl_fps()?;
    let mut b = dump(&scene, frames, opts)?;
    let after = gl_fps()?;
    let (lo, hi) = (before.min(after), before.max(after));
    b.gl_fps = Some([lo, hi]);
    b.pipelined_over_gl = Some([b.pipelined_fps / hi, b.pipelined_fps / lo]);
    Ok(b)
}

/// Frames per second of the orbit rendered and read back with three slots in flight, no encoding,
/// no files: what the GPU and the readback alone allow.
fn render_only_fps(
    scene: &Scene,
    anim: &crate::scene::animate::Animation,
    frames: u64,
    opts: &GpuOptions,
) -> Result<f64> {
    use crate::scene::animate;
    let prepared = scene::prepare(scene)?;
    let slots = 3;
    let desc = RenderDesc {
        slots,
        ..RenderDesc::single(scene)
    };
    backend::run(Backend::Gpu, opts, |session| {
        let r = session.renderer(&prepared, &desc)?;
        // One frame first, so the driver's compile is not timed (as in the dump runs, whose
        // pipelines the driver's disk cache then holds).
        r.render(&prepared)?;
        let t = Instant::now();
        for i in 0..frames + slots as u64 {
            let slot = (i % slots as u64) as usize;
            if i >= slots as u64 {
                std::hint::black_box(r.collect(slot)?);
            }
            if i < frames {
                let f =
                    prepared.with_scene(&animate::apply(scene, anim, anim.frame_t(i, frames)))?;
                r.submit(slot, &f)?;
            }
        }
        Ok(frames as f64 / t.elapsed().as_secs_f64())
    })
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}
