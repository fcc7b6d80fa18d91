//! The seam between the commands and the two implementations of the pipeline: which backend
//! renders (`Backend`), and a `Session` that owns the device choice, the Vulkan context and
//! renderer, and the validation count, and renders a frame on either backend. `run` is the one
//! way a command opens a device: it tears everything down before it reads the validation log,
//! so messages sent at teardown (leaks) are counted too. This module must not know about files,
//! images on disk or command-line parsing.

use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::error::{Error, Result};
use crate::gpu::{
    Context, DeviceChoice, GpuTimes, LightingFunction, PipelineStats, RenderDesc, Renderer,
    ValidationLog,
};
use crate::pixels::Rgba8;
use crate::scene::Prepared;

/// Which implementation renders.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Backend {
    /// The Vulkan device (see --device).
    #[default]
    Gpu,
    /// The CPU reference model (src/cpu), on every core (RAYON_NUM_THREADS to limit).
    Cpu,
}

/// How to open the Vulkan device.
#[derive(Clone, Debug, Default)]
pub struct GpuOptions {
    /// Enable VK_LAYER_KHRONOS_validation; any message makes the result an error.
    pub validate: bool,
    /// Which Vulkan device: the first, an index, or a name's substring.
    pub device: DeviceChoice,
    /// The memory budget in bytes (`--max-memory`); None: half of the available memory.
    pub max_memory: Option<u64>,
    /// `--generic-pipelines`: draw with the generic pipelines, not ones specialized to the
    /// scene's light configuration.
    pub generic_pipelines: bool,
    /// The folder of the persistent pipeline cache; None: no cache (`--no-pipeline-cache`, and
    /// the library's default).
    pub pipeline_cache: Option<crate::gpu::pipeline_cache::CacheAt>,
    /// Capture frames into this RenderDoc capture file (`--capture`): the first frame a session
    /// renders, or the one `Session::capture_next` names.
    pub capture: Option<std::path::PathBuf>,
    /// The lighting function the pipelines are compiled with (`--shader FILE`, `--mistake
    /// NAME`); None: litmus's own. The CPU model has only its own: a session on the CPU
    /// backend refuses another.
    pub function: Option<Arc<LightingFunction>>,
}

impl GpuOptions {
    /// The command line's global switches for these options beyond the device (a bundle's
    /// steps and README): `--shader FILE` (absolute) or `--mistake NAME`,
    /// `--generic-pipelines`, `--no-pipeline-cache`, `--max-memory BYTES`.
    pub fn switches(&self) -> Vec<String> {
        let mut v = Vec::new();
        if let Some((switch, value)) = self.function.as_ref().and_then(|f| f.switch()) {
            v.extend([switch.to_string(), value]);
        }
        if self.generic_pipelines {
            v.push("--generic-pipelines".to_string());
        }
        if self.pipeline_cache.is_none() {
            v.push("--no-pipeline-cache".to_string());
        }
        if let Some(m) = self.max_memory {
            v.extend(["--max-memory".to_string(), m.to_string()]);
        }
        v
    }

    /// `--validate` or the environment variable LITMUS_VALIDATE=1.
    pub fn validate_from_env(flag: bool) -> bool {
        flag || std::env::var("LITMUS_VALIDATE").is_ok_and(|v| !v.is_empty() && v != "0")
    }
}

/// One frame from either backend.
pub struct Frame {
    /// The frame's pixels.
    pub image: Rgba8,
    /// The device's timestamps (GPU).
    pub gpu: Option<GpuTimes>,
    /// The device's pipeline statistics (GPU, where supported).
    pub stats: Option<PipelineStats>,
    /// The CPU model's counters (CPU).
    pub counters: Option<crate::cpu::Stats>,
}

/// A backend opened for rendering: on the GPU a context and, once a frame asks for one, a
/// renderer that later frames reuse (reloaded with each scene's meshes).
pub struct Session {
    backend: Backend,
    // The renderer holds the context too; it is dropped first (field order).
    renderer: Option<Renderer>,
    ctx: Option<Arc<Context>>,
    generic_pipelines: bool,
    function: Arc<LightingFunction>,
    /// RenderDoc, loaded before the instance, and whether the next frame is captured.
    capture: Option<(crate::gpu::capture::Capture, bool)>,
}

impl Session {
    /// Open `backend`; on the GPU the device `opts` names, reporting to `log`.
    pub(crate) fn open(
        backend: Backend,
        opts: &GpuOptions,
        log: &Arc<ValidationLog>,
    ) -> Result<Session> {
        let capture = match (&opts.capture, backend) {
            (Some(out), Backend::Gpu) => Some((crate::gpu::capture::Capture::load(out)?, true)),
            (Some(_), Backend::Cpu) => {
                return Err(Error::input(
                    "--capture: RenderDoc captures Vulkan frames; the CPU backend has none (use --backend gpu)",
                ));
            }
            (None, _) => None,
        };
        if let (Some(f), Backend::Cpu) = (&opts.function, backend) {
            return Err(Error::input(format!(
                "{}: a lighting function of GLSL runs on the Vulkan device; the CPU backend is litmus's model (use --backend gpu)",
                f.describe()
            )));
        }
        let ctx = match backend {
            Backend::Cpu => None,
            Backend::Gpu => {
                let mut ctx = Context::new(opts.validate, &opts.device, log.clone())?;
                if capture.is_some() {
                    // A captured frame holds no queries: RenderDoc 1.24's replay on lavapipe
                    // crashed (SIGSEGV) replaying a frame with both a pipeline-statistics and
                    // a timestamp query again, at the second event chosen (0 of 16 stress runs
                    // lived; either query alone, or none, 16 of 16). --stats has no device
                    // counters then.
                    ctx.report.pipeline_statistics = false;
                    ctx.report.timestamps = false;
                }
                if let Some(dir) = &opts.pipeline_cache {
                    ctx.open_pipeline_cache(dir)?;
                }
                Some(Arc::new(ctx))
            }
        };
        Ok(Session {
            backend,
            renderer: None,
            ctx,
            generic_pipelines: opts.generic_pipelines,
            function: opts
                .function
                .clone()
                .unwrap_or_else(LightingFunction::builtin),
            capture,
        })
    }

    /// The backend this session renders with.
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// The device's name, or the CPU model with its thread count.
    pub fn device_name(&self) -> String {
        match &self.ctx {
            Some(c) => c.device_name().to_string(),
            None => format!("the CPU model ({} threads)", rayon::current_num_threads()),
        }
    }

    /// How the device's images are judged (the CPU model is judged as lavapipe's twin).
    pub fn profile(&self) -> crate::judge::Profile {
        match &self.ctx {
            Some(c) => crate::judge::for_device(&c.report),
            None => crate::judge::for_driver(ash::vk::DriverId::MESA_LLVMPIPE, 8),
        }
    }

    /// The Vulkan context (GPU sessions only).
    /// Whether the device was given up (a user's function that never returned): nothing more
    /// can run on it, and the process is to end.
    pub fn abandoned(&self) -> bool {
        self.ctx.as_ref().is_some_and(|c| c.abandoned())
    }

    pub(crate) fn context(&self) -> Option<&Arc<Context>> {
        self.ctx.as_ref()
    }

    /// The Vulkan renderer for frames like `desc` with `prepared`'s meshes: made the first time,
    /// reloaded after. An error on a CPU session.
    pub(crate) fn renderer(
        &mut self,
        prepared: &Prepared,
        desc: &RenderDesc,
    ) -> Result<&mut Renderer> {
        let Some(ctx) = &self.ctx else {
            return Err(Error::runtime(
                "internal: a Vulkan renderer was asked of the CPU backend",
            ));
        };
        let desc = &RenderDesc {
            generic: desc.generic || self.generic_pipelines,
            ..*desc
        };
        match &mut self.renderer {
            Some(r) => r.load(prepared, desc)?,
            None => {
                let f = self.function.clone();
                self.renderer = Some(Renderer::with_function(ctx.clone(), prepared, desc, f)?)
            }
        }
        Ok(self.renderer.as_mut().expect("just made"))
    }

    /// The lighting function the device's pipelines are compiled with.
    pub(crate) fn function(&self) -> &Arc<LightingFunction> {
        &self.function
    }

    /// Compile later frames' pipelines with `function` (a worker switching cases' functions).
    pub(crate) fn set_function(&mut self, function: Arc<LightingFunction>) {
        if let Some(r) = &mut self.renderer {
            r.set_function(function.clone());
        }
        self.function = function;
    }

    /// The renderer made by the last `renderer` call, if any (to render more frames of the
    /// same scene without reloading its meshes).
    pub(crate) fn current_renderer(&mut self) -> Option<&mut Renderer> {
        self.renderer.as_mut()
    }

    /// Start the RenderDoc capture `GpuOptions::capture` asked for, unless one was made
    /// already; returns whether it started (then `capture_finish` must follow).
    pub(crate) fn capture_start(&mut self) -> bool {
        let instance = self.ctx.as_ref().map(|c| c.instance.raw.handle());
        match (&mut self.capture, instance) {
            (Some((c, pending @ true)), Some(i)) => {
                *pending = false;
                c.start(i);
                true
            }
            _ => false,
        }
    }

    /// End the capture `capture_start` began and write its file; returns its path.
    pub(crate) fn capture_finish(&mut self) -> Result<std::path::PathBuf> {
        let instance = self.ctx.as_ref().map(|c| c.instance.raw.handle());
        match (&mut self.capture, instance) {
            (Some((c, false)), Some(i)) => c.finish(i),
            _ => Err(Error::runtime("internal: no capture was started")),
        }
    }

    /// One frame of `prepared` at its image size.
    pub fn render(&mut self, prepared: &Prepared) -> Result<Frame> {
        match self.backend {
            Backend::Cpu => {
                let (image, _, counters) = crate::cpu::render_with_stats(prepared);
                Ok(Frame {
                    image,
                    gpu: None,
                    stats: None,
                    counters: Some(counters),
                })
            }
            Backend::Gpu => {
                // The renderer (and its pipelines) first, so a capture holds the frame alone.
                self.renderer(prepared, &RenderDesc::single(&prepared.scene))?;
                self.render_loaded(prepared)
            }
        }
    }

    /// One frame of `prepared`, the only one it will draw: on the GPU the meshes' host copies
    /// are let go of once uploaded, before the draw (a 4M-triangle sphere's peak 92 MiB lower);
    /// `prepared`'s draws then name empty stand-ins (count its triangles before).
    pub fn render_only_frame(&mut self, prepared: &mut Prepared) -> Result<Frame> {
        if self.backend == Backend::Cpu {
            return self.render(prepared);
        }
        self.renderer(prepared, &RenderDesc::single(&prepared.scene))?
            .release_meshes(prepared);
        self.render_loaded(prepared)
    }

    /// The frame of `prepared` drawn by the renderer loaded with it.
    fn render_loaded(&mut self, prepared: &Prepared) -> Result<Frame> {
        let capturing = self.capture_start();
        let out = self
            .current_renderer()
            .expect("loaded by the caller")
            .render(prepared);
        if capturing {
            self.capture_finish()?;
        }
        let out = out?;
        Ok(Frame {
            image: out.image,
            gpu: out.gpu,
            stats: out.stats,
            counters: None,
        })
    }
}

/// Open a session on `backend`, run `f` with it, tear it down, and check the validation log:
/// the work's own error first, then any validation message or leak (see `validated`).
pub fn run<T>(
    backend: Backend,
    opts: &GpuOptions,
    f: impl FnOnce(&mut Session) -> Result<T>,
) -> Result<T> {
    with_validation(|log| {
        let mut session = Session::open(backend, opts, log)?;
        f(&mut session)
        // The session (renderer, then context) is dropped here, before the log is read.
    })
}

/// Run `f` with a fresh validation log, then check the log (for work that makes its own
/// Vulkan objects, such as `litmus info`'s instance).
pub fn with_validation<T>(f: impl FnOnce(&Arc<ValidationLog>) -> Result<T>) -> Result<T> {
    let log = Arc::new(ValidationLog::default());
    let result = f(&log);
    validated(&log, result)
}

/// `result`, checked against the validation log: the work's own error comes first (the
/// messages are on stderr already), then any validation message or leak.
pub(crate) fn validated<T>(log: &ValidationLog, result: Result<T>) -> Result<T> {
    let value = result?;
    check_validation(log)?;
    Ok(value)
}

/// An error if the validation layer said anything, or a device was torn down with something
/// still alive.
pub(crate) fn check_validation(log: &ValidationLog) -> Result<()> {
    match (log.count(), log.leaks()) {
        (0, 0) => Ok(()),
        (n, 0) => Err(Error::runtime(format!(
            "the Vulkan validation layer reported {n} message(s) (printed above); this is a litmus bug or a driver bug"
        ))),
        _ => Err(Error::runtime(
            "Vulkan objects or memory were still alive when the device was destroyed (printed above); this is a litmus bug",
        )),
    }
}

/// One render from start to finish on the GPU ([`render_gpu`]): what `render`, `check` and the
/// viewer's save show.
pub struct Rendered {
    /// The frame's pixels.
    pub image: Rgba8,
    /// The driver's timestamps for the frame, where the device has them.
    pub gpu: Option<GpuTimes>,
    /// The pipeline statistics queries' counts, where the device has them.
    pub stats: Option<PipelineStats>,
    /// The device's name, as messages give it.
    pub device: String,
    /// How the device is judged (the model's rules for it).
    pub(crate) profile: crate::judge::Profile,
    /// Wall time of the whole render: instance creation to teardown.
    pub elapsed: Duration,
}

/// Render `prepared` once on the GPU. With validation on, any validation message is an error.
pub fn render_gpu(prepared: &Prepared, opts: &GpuOptions) -> Result<Rendered> {
    let start = Instant::now();
    let (frame, device, profile) = run(Backend::Gpu, opts, |s| {
        Ok((s.render(prepared)?, s.device_name(), s.profile()))
    })?;
    Ok(Rendered {
        image: frame.image,
        gpu: frame.gpu,
        stats: frame.stats,
        device,
        profile,
        elapsed: start.elapsed(),
    })
}
