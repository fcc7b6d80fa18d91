//! Command buffers and submission on the device: allocating and freeing command buffers (with
//! the fault point, ledger and trace every creation site has), waiting on a fence with a
//! timeout, and one-time submissions (uploads at start-up). Frames are recorded elsewhere
//! (`renderer.rs`); this owns only the mechanics every submission shares.

use std::time::Duration;

use ash::vk;

use super::device::Context;
use super::trace::h;
use crate::error::{Error, Result, VkContext};

/// How long a fence wait may take before the device counts as hung.
pub(crate) const FENCE_TIMEOUT: Duration = Duration::from_secs(120);

impl Context {
    /// One primary command buffer from `pool`; `what` names it in errors and the trace.
    pub(crate) fn allocate_command_buffer(
        &self,
        pool: vk::CommandPool,
        what: &str,
    ) -> Result<vk::CommandBuffer> {
        let info = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        let cb = super::fault::point("CommandBuffer")
            // SAFETY: the pool is a live pool of this device, used from this thread only.
            .and_then(|_| unsafe { self.device.allocate_command_buffers(&info) })
            .ctx(format!("vkAllocateCommandBuffers ({what})"))?[0];
        self.ledger.created("CommandBuffer");
        super::trace::trace!(
            "allocate CommandBuffer {} from pool {} ({what})",
            h(cb),
            h(pool)
        );
        Ok(cb)
    }

    /// Free a command buffer `allocate_command_buffer` made and null the handle (null: nothing).
    pub(crate) fn free_command_buffer(&self, pool: vk::CommandPool, cb: &mut vk::CommandBuffer) {
        let b = std::mem::replace(cb, vk::CommandBuffer::null());
        if b == vk::CommandBuffer::null() || self.abandoned() {
            return;
        }
        // SAFETY: b came from pool and is not pending: its submission was waited for, or it was
        // never submitted.
        unsafe { self.device.free_command_buffers(pool, &[b]) };
        self.ledger.destroyed("CommandBuffer");
        super::trace::trace!("free CommandBuffer {}", h(b));
    }

    /// Wait for `fence`; a wait past `FENCE_TIMEOUT` is reported as a hung device.
    pub(crate) fn wait_fence(&self, fence: vk::Fence, what: &str) -> Result<()> {
        if self.wait_fence_within(fence, what, FENCE_TIMEOUT)? {
            return Ok(());
        }
        Err(Error::Timeout {
            what: what.to_string(),
            after: FENCE_TIMEOUT,
            message: format!(
                "the GPU did not finish the {what} within {} s: the device or driver is hung",
                FENCE_TIMEOUT.as_secs()
            ),
        })
    }

    /// Wait for `fence` at most `limit`: false if it did not signal in time.
    pub(crate) fn wait_fence_within(
        &self,
        fence: vk::Fence,
        what: &str,
        limit: Duration,
    ) -> Result<bool> {
        // SAFETY: the fence is a live fence of this device.
        match unsafe {
            self.device
                .wait_for_fences(&[fence], true, limit.as_nanos() as u64)
        } {
            Ok(()) => Ok(true),
            Err(vk::Result::TIMEOUT) => Ok(false),
            Err(e) => Err(e).ctx(format!("vkWaitForFences ({what})")),
        }
    }

    /// Record a short command buffer from `pool`, submit it and wait for it (uploads at
    /// start-up only). Everything it made is released on every way out.
    pub(crate) fn one_time_commands(
        &self,
        pool: vk::CommandPool,
        what: &str,
        record: impl FnOnce(&super::dispatch::Device, vk::CommandBuffer),
    ) -> Result<()> {
        let mut cb = self.allocate_command_buffer(pool, what)?;
        let mut fence = match self.create(
            "Fence",
            format!("vkCreateFence ({what})"),
            // SAFETY: a default create info; the fence is destroyed below on every way out.
            |d| unsafe { d.create_fence(&vk::FenceCreateInfo::default(), None) },
            || format!("({what})"),
        ) {
            Ok(f) => f,
            Err(e) => {
                self.free_command_buffer(pool, &mut cb);
                return Err(e);
            }
        };
        let dev = &self.device;
        // SAFETY: cb was just allocated from pool and is recorded, submitted and waited for here
        // alone; the fence is unsignalled and the queue is used from this thread only.
        let result = (|| unsafe {
            dev.begin_command_buffer(
                cb,
                &vk::CommandBufferBeginInfo::default()
                    .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )
            .ctx(format!("vkBeginCommandBuffer ({what})"))?;
            super::trace::trace!("  record {} ({what}):", h(cb));
            record(dev, cb);
            dev.end_command_buffer(cb)
                .ctx(format!("vkEndCommandBuffer ({what})"))?;
            let cbs = [vk::CommandBufferSubmitInfo::default().command_buffer(cb)];
            let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cbs)];
            super::fault::point("queue_submit2")
                .and_then(|_| dev.queue_submit2(self.queue, &submit, fence))
                .ctx(format!("vkQueueSubmit2 ({what})"))?;
            super::trace::trace!("submit {} signalling fence {}; wait", h(cb), h(fence));
            self.wait_fence(fence, what)
        })();
        if result.is_err() {
            // The submission may still be running: wait before freeing what it uses.
            // SAFETY: waiting has no precondition; it makes sure nothing still uses what is freed
            // next.
            let _ = unsafe { dev.device_wait_idle() };
        }
        // SAFETY: the submission that signals the fence has completed or never happened.
        self.destroy("Fence", &mut fence, "", |d, f| unsafe {
            d.destroy_fence(f, None)
        });
        self.free_command_buffer(pool, &mut cb);
        result
    }
}
