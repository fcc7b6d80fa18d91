//! Filling device-local buffers through one bounded staging buffer: the data arrives as slices,
//! is gathered into the staging buffer and copied over a chunk at a time, so an upload of any
//! size needs its source data plus at most STAGING_BYTES more, never a second copy of it all.
//! And writing a picture into a color target (`image_pixels`).

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::barrier;
use super::buffer::{Buffer, BufferDesc};
use super::device::Context;
use super::trace::h;
use crate::error::Result;

/// The staging buffer's size: large enough that a chunk's copy costs far more than its submit.
pub(crate) const STAGING_BYTES: u64 = 8 << 20;

/// One upload into `dst`, in order, from byte 0.
pub(crate) struct Upload<'a> {
    ctx: &'a Arc<Context>,
    pool: vk::CommandPool,
    dst: vk::Buffer,
    what: &'a str,
    staging: Buffer,
    /// Bytes gathered in the staging buffer, not yet copied.
    filled: usize,
    /// Bytes of `dst` written so far.
    written: u64,
}

impl<'a> Upload<'a> {
    /// An upload of `total` bytes into `dst`; `what` names it in errors and the trace.
    pub(crate) fn new(
        ctx: &'a Arc<Context>,
        pool: vk::CommandPool,
        dst: &Buffer,
        total: u64,
        what: &'a str,
    ) -> Result<Upload<'a>> {
        let staging = Buffer::new(
            ctx,
            &BufferDesc {
                name: &format!("{what} staging"),
                size: total.clamp(1, STAGING_BYTES),
                usage: vk::BufferUsageFlags::TRANSFER_SRC,
                location: MemoryLocation::CpuToGpu,
            },
        )?;
        Ok(Upload {
            ctx,
            pool,
            dst: dst.raw,
            what,
            staging,
            filled: 0,
            written: 0,
        })
    }

    /// Append `bytes` to the upload, copying whole chunks as the staging buffer fills.
    pub(crate) fn push(&mut self, mut bytes: &[u8]) -> Result<()> {
        while !bytes.is_empty() {
            let room = self.staging.mapped().len() - self.filled;
            let n = room.min(bytes.len());
            self.staging.mapped_mut()[self.filled..self.filled + n].copy_from_slice(&bytes[..n]);
            self.filled += n;
            bytes = &bytes[n..];
            if self.filled == self.staging.mapped().len() {
                self.copy()?;
            }
        }
        Ok(())
    }

    /// Copy what is gathered, then order it before the vertex input stage's reads. The fence
    /// wait lets the staging buffer be refilled; the barrier makes the data visible to draws.
    fn copy(&mut self) -> Result<()> {
        if self.filled == 0 {
            return Ok(());
        }
        self.staging.flush(self.ctx)?;
        let (size, dst_offset) = (self.filled as u64, self.written);
        let (src, dst) = (self.staging.raw, self.dst);
        self.ctx
            // SAFETY: cb is in the recording state for the duration of the closure; both buffers
            // are live, the copy's range lies inside both, and one_time_commands waits for the
            // submission before either can be dropped.
            .one_time_commands(self.pool, self.what, |dev, cb| unsafe {
                super::trace::trace!(
                    "    copy Buffer {} -> Buffer {} at {dst_offset}: {size} bytes",
                    h(src),
                    h(dst)
                );
                let region = vk::BufferCopy {
                    src_offset: 0,
                    dst_offset,
                    size,
                };
                dev.cmd_copy_buffer(cb, src, dst, &[region]);
                let b = [barrier::buffer(
                    dst,
                    barrier::COPY_WRITE,
                    barrier::VERTEX_INPUT,
                )];
                dev.cmd_pipeline_barrier2(
                    cb,
                    &vk::DependencyInfo::default().buffer_memory_barriers(&b),
                );
            })?;
        self.written += size;
        self.filled = 0;
        Ok(())
    }

    /// Copy the last chunk; the staging buffer is released.
    pub(crate) fn finish(mut self) -> Result<()> {
        self.copy()
    }
}

/// Between frames a color target is read: by the readback's copy and by the viewer's blit.
const TARGET_READ: barrier::Access = barrier::Access {
    stage: vk::PipelineStageFlags2::from_raw(
        vk::PipelineStageFlags2::COPY.as_raw() | vk::PipelineStageFlags2::BLIT.as_raw(),
    ),
    access: vk::AccessFlags2::TRANSFER_READ,
    layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
};

/// Write RGBA8 `pixels` (`width` x `height`, rows packed) into the color target `image`, which
/// is in TRANSFER_SRC_OPTIMAL between frames and stays so: a picture made on the CPU (the
/// viewer's difference of two frames) shown through the renderer's own target. The caller has
/// waited for every frame and blit that uses the image.
pub fn image_pixels(
    ctx: &Arc<Context>,
    pool: vk::CommandPool,
    image: vk::Image,
    (width, height): (u32, u32),
    pixels: &[u8],
    what: &str,
) -> Result<()> {
    let mut staging = Buffer::new(
        ctx,
        &BufferDesc {
            name: &format!("{what} staging"),
            size: pixels.len().max(1) as u64,
            usage: vk::BufferUsageFlags::TRANSFER_SRC,
            location: MemoryLocation::CpuToGpu,
        },
    )?;
    staging.mapped_mut()[..pixels.len()].copy_from_slice(pixels);
    staging.flush(ctx)?;
    let src = staging.raw;
    // SAFETY: cb is recording for the duration of the closure; the staging buffer holds the whole
    // image's pixels, the barriers move the image between the layouts the copy needs, and
    // one_time_commands waits before staging is dropped.
    ctx.one_time_commands(pool, what, |dev, cb| unsafe {
        super::trace::trace!(
            "    copy Buffer {} -> Image {}: {width}x{height} RGBA8",
            h(src),
            h(image)
        );
        let color = vk::ImageAspectFlags::COLOR;
        let before = [barrier::image(
            image,
            color,
            TARGET_READ,
            barrier::COPY_WRITE,
        )];
        dev.cmd_pipeline_barrier2(
            cb,
            &vk::DependencyInfo::default().image_memory_barriers(&before),
        );
        let region = vk::BufferImageCopy::default()
            .image_subresource(
                vk::ImageSubresourceLayers::default()
                    .aspect_mask(color)
                    .layer_count(1),
            )
            .image_extent(vk::Extent3D {
                width,
                height,
                depth: 1,
            });
        dev.cmd_copy_buffer_to_image(
            cb,
            src,
            image,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            &[region],
        );
        let after = [barrier::image(
            image,
            color,
            barrier::COPY_WRITE,
            TARGET_READ,
        )];
        dev.cmd_pipeline_barrier2(
            cb,
            &vk::DependencyInfo::default().image_memory_barriers(&after),
        );
    })
}
