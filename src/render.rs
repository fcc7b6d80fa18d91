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
    /// The memory budget in bytes (`--max-memory`); None: half of the available memory.
    pub max_memory: Option<u64>,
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
    let (out, device) = validated(&log, result)?;
    Ok(Rendered {
        image: out.image,
        gpu: out.gpu,
        stats: out.stats,
        device,
        elapsed: start.elapsed(),
    })
}

/// `result`, checked against the validation log: the work's own error comes first (the
/// messages are on stderr already), then any validation message or leak.
pub fn validated<T>(log: &ValidationLog, result: Result<T>) -> Result<T> {
    let value = result?;
    check_validation(log)?;
    Ok(value)
}

/// An error if the validation layer said anything, or a device was torn down with something
/// still alive.
pub fn check_validation(log: &ValidationLog) -> Result<()> {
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

/// Bytes a frame of `width` x `height` needs, roughly: on the GPU per frame slot a color target,
/// a depth target, a readback buffer (and depth readback); on the host the read-back copy and
/// the encoded file; for the CPU model its float tiles and depth buffer.
pub fn estimate_bytes(
    width: u32,
    height: u32,
    slots: u64,
    depth: bool,
    hdr: bool,
    cpu: bool,
) -> u64 {
    let px = width as u64 * height as u64;
    let texel = if hdr { 16 } else { 4 };
    let per_slot = px * (texel + 4 + texel + if depth { 8 } else { 0 });
    let host = px * (texel + 4) * 2;
    let model = if cpu { px * (16 + 4 + 4) } else { 0 };
    slots * per_slot + host + model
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

fn gib(b: u64) -> String {
    format!("{:.1} GiB", b as f64 / (1u64 << 30) as f64)
}

/// Fail fast, before any allocation, when a frame would not fit the budget.
pub fn check_memory(
    width: u32,
    height: u32,
    slots: u64,
    depth: bool,
    hdr: bool,
    cpu: bool,
    max: Option<u64>,
) -> Result<()> {
    let need = estimate_bytes(width, height, slots, depth, hdr, cpu);
    let (budget, source) = memory_budget(max);
    if need > budget {
        return Err(Error::input(format!(
            "image {width}x{height}: rendering needs about {}, over the memory budget of {} ({source}); use a smaller --size, or raise --max-memory",
            gib(need),
            gib(budget)
        )));
    }
    Ok(())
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
