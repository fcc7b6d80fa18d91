//! One render from start to finish on the GPU, and the memory budget every command checks
//! before it allocates anything.

use std::time::{Duration, Instant};

use crate::backend::{self, Backend, GpuOptions};
use crate::error::{Error, Result};
use crate::gpu::{GpuTimes, PipelineStats};
use crate::pixels::Rgba8;
use crate::scene::Prepared;

pub struct Rendered {
    pub image: Rgba8,
    pub gpu: Option<GpuTimes>,
    pub stats: Option<PipelineStats>,
    pub device: String,
    /// How the device is judged (the model's rules for it).
    pub profile: crate::profile::Profile,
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

/// What a command will hold in memory at once: frames of `width` x `height`, `slots` of them
/// (frames in flight and queued for encoding), with depth, float (EXR) targets, on a backend.
#[derive(Clone, Copy, Debug)]
pub struct Footprint {
    pub width: u32,
    pub height: u32,
    pub slots: u64,
    pub depth: bool,
    pub hdr: bool,
    pub backend: Backend,
}

impl Footprint {
    /// One frame of the given size, no depth, 8-bit.
    pub fn frame(width: u32, height: u32, backend: Backend) -> Footprint {
        Footprint {
            width,
            height,
            slots: 1,
            depth: false,
            hdr: false,
            backend,
        }
    }

    /// Fail fast, before any allocation, when the frames would not fit the budget.
    pub fn check(&self, max: Option<u64>) -> Result<()> {
        let need = self.bytes();
        let (budget, source) = memory_budget(max);
        if need > budget {
            let (w, h) = (self.width, self.height);
            return Err(Error::input(format!(
                "image {w}x{h}: rendering needs about {}, over the memory budget of {} ({source}); use a smaller --size, or raise --max-memory",
                gib(need),
                gib(budget)
            )));
        }
        Ok(())
    }

    /// Bytes the frames need, roughly: on the GPU per frame slot a color target, a depth
    /// target, a readback buffer (and depth readback); on the host the read-back copy and the
    /// encoded file; for the CPU model its float tiles and depth buffer.
    pub fn bytes(&self) -> u64 {
        let px = self.width as u64 * self.height as u64;
        let texel = if self.hdr { 16 } else { 4 };
        let per_slot = px * (texel + 4 + texel + if self.depth { 8 } else { 0 });
        let host = px * (texel + 4) * 2;
        let model = if self.backend == Backend::Cpu {
            px * (16 + 4 + 4)
        } else {
            0
        };
        self.slots * per_slot + host + model
    }
}

/// The memory budget: `--max-memory`, else half of the memory the system has available.
pub fn memory_budget(max: Option<u64>) -> (u64, &'static str) {
    if let Some(m) = max {
        return (m, "--max-memory");
    }
    let available = std::fs::read_to_string("/proc/meminfo").ok().and_then(|s| {
        let line = s
            .lines()
            .find(|l| l.starts_with("MemAvailable:"))?
            .to_string();
        line.split_whitespace().nth(1)?.parse::<u64>().ok()
    });
    match available {
        Some(kb) => (kb * 1024 / 2, "half of the available memory"),
        None => (4 << 30, "the default of 4 GiB"),
    }
}

/// A byte count in GiB, one decimal.
pub fn gib(b: u64) -> String {
    format!("{:.1} GiB", b as f64 / (1u64 << 30) as f64)
}

/// Parse a byte count such as 512M, 2G, 1.5GiB or 1000000.
pub fn parse_bytes(s: &str) -> std::result::Result<u64, String> {
    let t = s.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let n: f64 = num
        .parse()
        .map_err(|_| format!("expected a size such as 512M or 2G, found `{s}`"))?;
    let mult: f64 = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1.0,
        "k" | "kb" | "kib" => 1024.0,
        "m" | "mb" | "mib" => 1024.0 * 1024.0,
        "g" | "gb" | "gib" => 1024.0 * 1024.0 * 1024.0,
        "t" | "tb" | "tib" => 1024.0 * 1024.0 * 1024.0 * 1024.0,
        _ => return Err(format!("expected a size such as 512M or 2G, found `{s}`")),
    };
    let v = n * mult;
    if !(v.is_finite() && v >= 1.0) {
        return Err(format!("expected a positive size, found `{s}`"));
    }
    Ok(v as u64)
}
