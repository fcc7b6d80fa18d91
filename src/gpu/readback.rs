//! Reading a finished frame back on the host: the color target's rows out of the pitched
//! readback buffer (float targets also converted to 8 bits), the depth buffer, the timestamps
//! and the pipeline statistics. The frame's fence has signalled before any of this runs.

use ash::vk;

use super::device::Context;
use super::frame::{FrameSlot, TIMESTAMPS};
use crate::error::{Result, VkContext};
use crate::pixels::Rgba8;

/// GPU time of one frame from timestamp queries, in nanoseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GpuTimes {
    /// Clear and draw.
    pub render_ns: f64,
    /// Copy of the color target into the readback buffer.
    pub copy_ns: f64,
}

impl GpuTimes {
    /// The whole frame's time in nanoseconds.
    pub fn total_ns(&self) -> f64 {
        self.render_ns + self.copy_ns
    }
}

/// The device's pipeline statistics for one frame's draws.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct PipelineStats {
    /// Vertex shader invocations.
    pub vertex_invocations: u64,
    /// Primitives that reached the clipping stage.
    pub clipping_invocations: u64,
    /// Primitives the clipping stage emitted.
    pub clipping_primitives: u64,
    /// Fragment shader invocations.
    pub fragment_invocations: u64,
}

/// A frame read back.
pub struct FrameOutput {
    /// Its pixels.
    pub image: Rgba8,
    /// The pipeline statistics, where the device has them.
    pub stats: Option<PipelineStats>,
    /// Window-space depth per pixel, row 0 at the top (with `RenderDesc::depth`).
    pub depth: Option<Vec<f32>>,
    /// Unclamped linear RGBA per pixel (with `RenderDesc::hdr`); `image` is then its clamped
    /// 8-bit conversion.
    pub hdr: Option<Vec<f32>>,
    /// The driver's timestamps, where the device has them.
    pub gpu: Option<GpuTimes>,
}

/// The frame in `s`, `width` x `height`, from an 8-bit or (with `hdr_target`) a float target.
pub(crate) fn read_frame(
    ctx: &Context,
    s: &FrameSlot,
    width: u32,
    height: u32,
    hdr_target: bool,
) -> Result<FrameOutput> {
    let dev = &ctx.device;
    s.readback.invalidate(ctx)?;
    let (w, h) = (width as usize, height as usize);
    let pitch = s.row_pitch as usize;
    let src = s.readback.mapped();
    let texel = if hdr_target { 16 } else { 4 };
    let mut bytes = Vec::with_capacity(w * h * texel);
    for row in 0..h {
        bytes.extend_from_slice(&src[row * pitch..row * pitch + w * texel]);
    }
    let (pixels, hdr) = if hdr_target {
        let floats: Vec<f32> = bytemuck::pod_collect_to_vec(&bytes);
        (
            floats.iter().map(|&x| crate::pixels::unorm8(x)).collect(),
            Some(floats),
        )
    } else {
        (bytes, None)
    };
    let gpu = read_times(ctx, s)?;
    let depth = match &s.depth_readback {
        Some(b) => {
            b.invalidate(ctx)?;
            Some(bytemuck::pod_collect_to_vec::<u8, f32>(b.mapped()))
        }
        None => None,
    };
    let stats = if let Some(pool) = s.statistics_pool() {
        // One query holding four counters: the element type is the whole query's result.
        let mut q = [[0u64; 4]; 1];
        // SAFETY: the frame's fence has signalled; one query of four 64-bit counters, the pool's
        // own layout (pipelineStatistics with four bits set).
        unsafe { dev.get_query_pool_results(pool, 0, &mut q, vk::QueryResultFlags::TYPE_64) }
            .ctx("vkGetQueryPoolResults (pipeline statistics)")?;
        let v = q[0];
        Some(PipelineStats {
            vertex_invocations: v[0],
            clipping_invocations: v[1],
            clipping_primitives: v[2],
            fragment_invocations: v[3],
        })
    } else {
        None
    };
    Ok(FrameOutput {
        depth,
        hdr,
        stats,
        image: Rgba8 {
            width,
            height,
            pixels,
        },
        gpu,
    })
}

/// The frame's timestamps in `s` (its fence has signalled), where the device has them.
pub(crate) fn read_times(ctx: &Context, s: &FrameSlot) -> Result<Option<GpuTimes>> {
    let dev = &ctx.device;
    let times = if let Some(pool) = s.timestamp_pool() {
        let mut ts = [0u64; TIMESTAMPS as usize];
        // SAFETY: the frame's fence has signalled, so the queries were written; the array holds
        // exactly the pool's query count of 64-bit results.
        unsafe { dev.get_query_pool_results(pool, 0, &mut ts, vk::QueryResultFlags::TYPE_64) }
            .ctx("vkGetQueryPoolResults (timestamps)")?;
        let period = ctx.limits().timestamp_period as f64;
        let ns = |a: u64, b: u64| b.wrapping_sub(a) as f64 * period;
        Some(GpuTimes {
            render_ns: ns(ts[0], ts[1]),
            copy_ns: ns(ts[1], ts[2]),
        })
    } else {
        None
    };
    Ok(times)
}
