//! One render from start to finish on the GPU.

use std::time::{Duration, Instant};

use crate::backend::{self, Backend, GpuOptions};
use crate::error::Result;
use crate::gpu::{GpuTimes, PipelineStats};
use crate::pixels::Rgba8;
use crate::scene::Prepared;

pub struct Rendered {
    pub image: Rgba8,
    pub gpu: Option<GpuTimes>,
    pub stats: Option<PipelineStats>,
    pub device: String,
    /// How the device is judged (the model's rules for it).
    pub profile: crate::judge::Profile,
    /// Wall time of the whole render: instance creation to teardown.
    pub elapsed: Duration,
}

/// Render `prepared` once on the GPU. With validation on, any validation message is an error.
pub fn render_gpu(prepared: &Prepared, opts: &GpuOptions) -> Result<Rendered> {
    let start = Instant::now();
    let (frame, device, profile) = backend::run(Backend::Gpu, opts, |s| {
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
