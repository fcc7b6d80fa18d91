//! One render from start to finish on the GPU: context, renderer, frame, teardown, and the
//! validation messages counted over all of it (teardown included, where leaks are reported).

use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::error::{Error, Result};
use crate::gpu::{Context, DeviceChoice, GpuTimes, RenderDesc, Renderer, ValidationLog};
use crate::pixels::Rgba8;
use crate::scene::Prepared;

#[derive(Clone, Debug, Default)]
pub struct GpuOptions {
    /// Enable VK_LAYER_KHRONOS_validation; any message makes the result an error.
    pub validate: bool,
    pub device: DeviceChoice,
}

impl GpuOptions {
    /// `--validate` or the environment variable LITMUS_VALIDATE=1.
    pub fn validate_from_env(flag: bool) -> bool {
        flag || std::env::var("LITMUS_VALIDATE").is_ok_and(|v| !v.is_empty() && v != "0")
    }
}

pub struct Rendered {
    pub image: Rgba8,
    pub gpu: Option<GpuTimes>,
    pub stats: Option<crate::gpu::PipelineStats>,
    pub device: String,
    /// Wall time of the whole render: instance creation to teardown.
    pub elapsed: Duration,
}

/// Render `prepared` once. With validation on, any validation message is an error (exit 1).
pub fn render_gpu(prepared: &Prepared, opts: &GpuOptions) -> Result<Rendered> {
    let start = Instant::now();
    let log = Arc::new(ValidationLog::default());
    let result = (|| {
        let ctx = Arc::new(Context::new(opts.validate, &opts.device, log.clone())?);
        let device = ctx.device_name().to_string();
        let desc = RenderDesc {
            width: prepared.scene.image.width,
            height: prepared.scene.image.height,
            slots: 1,
            depth: false,
            hdr: false,
        };
        let mut renderer = Renderer::new(ctx, prepared, &desc)?;
        let out = renderer.render(prepared)?;
        Ok((out, device))
        // renderer and then the context drop here, before the log is read.
    })();
    check_validation(&log)?;
    let (out, device) = result?;
    Ok(Rendered {
        image: out.image,
        gpu: out.gpu,
        stats: out.stats,
        device,
        elapsed: start.elapsed(),
    })
}

/// An error if the validation layer said anything.
pub fn check_validation(log: &ValidationLog) -> Result<()> {
    match log.count() {
        0 => Ok(()),
        n => Err(Error::runtime(format!(
            "the Vulkan validation layer reported {n} message(s) (printed above); this is a litmus bug or a driver bug"
        ))),
    }
}
