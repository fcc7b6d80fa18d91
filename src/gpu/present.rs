//! Showing a rendered frame in a window: the renderer's color target (the very image
//! `litmus render` reads back) is blitted into the swapchain image the window system gives,
//! the UI (if any) is drawn over it there, and the image is presented.
//!
//! Why a blit from litmus's own image rather than rendering into the swapchain image: the same
//! pipelines, formats and target as an offscreen render, so the window shows exactly the bytes
//! `litmus render` writes (a same-size blit between 8-bit UNORM formats only reorders the
//! channels); the swapchain's format (BGRA on X11) and size changes stay out of the renderer.
//! The cost is one 2 MB copy a frame at 800x600; measured at 1280x720, a vkCmdCopyImage
//! instead (channels swapped, a throwaway build) ran at the same frame rate.
//!
//! The frame to show is not waited for: its present is submitted after it on the one queue,
//! and the blit's barrier orders the two. On a CPU driver vkQueuePresentKHR itself waits for
//! the queue (the render included), then copies the image to the window system (X11 without
//! DRI3, as under Xvfb: PutImage through the socket, no MIT-SHM), so there the render and the
//! copy of the frame before do not overlap: one queue, held by the present meanwhile.
//!
//! Frames in flight: each has its command buffer, its fence and the semaphore its swapchain
//! image is acquired with; each swapchain image has the semaphore its presentation waits for
//! (reused only when that image is acquired again, which means its last presentation is done).

use std::sync::Arc;

use ash::vk;

use super::barrier::{self, Access};
use super::device::Context;
use super::owned::{CommandBuffer, Owned};
use super::swapchain::Swapchain;
use super::trace::h;
use crate::error::{Result, VkContext};

/// How many frames may be being presented at once.
pub const FRAMES_IN_FLIGHT: usize = 2;

struct InFlight {
    cmd: CommandBuffer,
    fence: Owned<vk::Fence>,
    acquired: Owned<vk::Semaphore>,
    busy: bool,
}

/// The present pass's objects. Fields drop in order: command buffers before their pool.
pub struct Presenter {
    frames: Vec<InFlight>,
    /// One per swapchain image, remade with the swapchain.
    rendered: Vec<Owned<vk::Semaphore>>,
    pool: Owned<vk::CommandPool>,
    ctx: Arc<Context>,
    next: usize,
}

/// A blit's source: the renderer's color target after its frame was collected (in
/// TRANSFER_SRC_OPTIMAL, written by rendering), and its size.
#[derive(Clone, Copy, Debug)]
pub struct Source {
    pub image: vk::Image,
    pub width: u32,
    pub height: u32,
}

/// What `present` did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Presented {
    Shown,
    /// The swapchain no longer matches the window (resized, or out of date): remake it and
    /// present again.
    Remake,
}

fn semaphore(ctx: &Arc<Context>, what: String) -> Result<Owned<vk::Semaphore>> {
    let info = vk::SemaphoreCreateInfo::default();
    Owned::create(
        ctx,
        "Semaphore",
        format!("vkCreateSemaphore ({what})"),
        // SAFETY: a default create info; the Presenter owns the semaphore.
        |d| unsafe { d.create_semaphore(&info, None) },
        || format!("({what})"),
        // SAFETY: destroyed only after drain(): the device is idle, so no submission or
        // presentation waits on it.
        |d, s| unsafe { d.destroy_semaphore(s, None) },
    )
}

/// The UI over swapchain image `target` (just blitted to): a barrier from the blit's write
/// to color writes, and `draw` inside dynamic rendering on the image's `view`.
///
/// # Safety
/// `cb` is recording; `target` and `view` are the swapchain image being presented.
unsafe fn record_overlay(
    dev: &super::dispatch::Device,
    cb: vk::CommandBuffer,
    (target, index): (vk::Image, u32),
    view: vk::ImageView,
    extent: vk::Extent2D,
    draw: &mut dyn FnMut(vk::CommandBuffer, vk::ImageView, vk::Extent2D) -> Result<()>,
) -> Result<()> {
    let to_draw = [barrier::image(
        target,
        vk::ImageAspectFlags::COLOR,
        BLIT_WRITE,
        barrier::COLOR_WRITE,
    )];
    let color = [vk::RenderingAttachmentInfo::default()
        .image_view(view)
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::LOAD)
        .store_op(vk::AttachmentStoreOp::STORE)];
    let rendering = vk::RenderingInfo::default()
        .render_area(vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent,
        })
        .layer_count(1)
        .color_attachments(&color);
    // SAFETY: the caller's contract: cb is recording and target/view are the swapchain image
    // being presented; the barrier moves it from the blit's write to color writes before the UI
    // draws.
    unsafe {
        dev.cmd_pipeline_barrier2(
            cb,
            &vk::DependencyInfo::default().image_memory_barriers(&to_draw),
        );
        super::trace::trace!("    begin rendering: the UI over swapchain image {index}");
        dev.cmd_begin_rendering(cb, &rendering);
        let drawn = draw(cb, view, extent);
        dev.cmd_end_rendering(cb);
        drawn
    }
}

impl Presenter {
    pub fn new(ctx: &Arc<Context>, chain: &Swapchain) -> Result<Presenter> {
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(ctx.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        let pool = Owned::create(
            ctx,
            "CommandPool",
            "vkCreateCommandPool (present)",
            // SAFETY: the create info lives until the call returns; the Presenter owns the pool.
            |d| unsafe { d.create_command_pool(&info, None) },
            || "(present, resettable buffers)".into(),
            // SAFETY: destroyed after drain(): none of its command buffers is pending.
            |d, p| unsafe { d.destroy_command_pool(p, None) },
        )?;
        let mut p = Presenter {
            frames: Vec::new(),
            rendered: Vec::new(),
            pool,
            ctx: ctx.clone(),
            next: 0,
        };
        for i in 0..FRAMES_IN_FLIGHT {
            let fence_info = vk::FenceCreateInfo::default();
            p.frames.push(InFlight {
                cmd: CommandBuffer::allocate(ctx, p.pool.raw(), &format!("present {i}"))?,
                fence: Owned::create(
                    ctx,
                    "Fence",
                    format!("vkCreateFence (present {i})"),
                    // SAFETY: the create info lives until the call returns; the frame owns the
                    // fence.
                    |d| unsafe { d.create_fence(&fence_info, None) },
                    || format!("(present {i})"),
                    // SAFETY: destroyed after drain(): no submission will signal it.
                    |d, f| unsafe { d.destroy_fence(f, None) },
                )?,
                acquired: semaphore(ctx, format!("image acquired, frame {i}"))?,
                busy: false,
            });
        }
        p.swapchain_changed(chain)?;
        Ok(p)
    }

    /// The command pool the UI's texture uploads use.
    pub fn pool(&self) -> vk::CommandPool {
        self.pool.raw()
    }

    /// Remake the per-image semaphores for a new swapchain (after `drain`).
    pub fn swapchain_changed(&mut self, chain: &Swapchain) -> Result<()> {
        self.rendered.clear();
        for i in 0..chain.images.len() {
            self.rendered.push(semaphore(
                &self.ctx,
                format!("rendered, swapchain image {i}"),
            )?);
        }
        Ok(())
    }

    /// Wait for every frame in flight (before the swapchain or the UI's buffers change).
    pub fn wait_all(&mut self) -> Result<()> {
        for f in &mut self.frames {
            if f.busy {
                self.ctx.wait_fence(f.fence.raw(), "present")?;
                // SAFETY: the fence has just signalled and is not in use by any submission.
                unsafe { self.ctx.device.reset_fences(&[f.fence.raw()]) }.ctx("vkResetFences")?;
                f.busy = false;
            }
        }
        Ok(())
    }

    /// The frame in flight the next `present` records in.
    pub fn next_frame(&self) -> usize {
        self.next
    }

    /// Make frame `k` the next `present`'s, once every frame in flight is done (the UI's
    /// buffers, which are per frame, keep step with the frames so).
    pub fn restart_at(&mut self, k: usize) -> Result<()> {
        self.wait_all()?;
        self.next = k % FRAMES_IN_FLIGHT;
        Ok(())
    }

    /// Blit `source` into the next swapchain image, let `overlay` record drawing over it (the
    /// UI: called inside dynamic rendering on that image, with its view and extent), present.
    pub fn present(
        &mut self,
        chain: &Swapchain,
        source: Source,
        overlay: Option<
            &mut dyn FnMut(vk::CommandBuffer, vk::ImageView, vk::Extent2D) -> Result<()>,
        >,
    ) -> Result<Presented> {
        let k = self.next;
        let ctx = self.ctx.clone();
        {
            let f = &mut self.frames[k];
            if f.busy {
                ctx.wait_fence(f.fence.raw(), "present")?;
                // SAFETY: the fence has just signalled and is not in use by any submission.
                unsafe { ctx.device.reset_fences(&[f.fence.raw()]) }.ctx("vkResetFences")?;
                f.busy = false;
            }
        }
        let f = &self.frames[k];
        let Some((index, _suboptimal)) = chain.acquire(f.acquired.raw())? else {
            return Ok(Presented::Remake);
        };
        let target = chain.images[index as usize];
        let cb = f.cmd.raw();
        let dev = &ctx.device;
        super::trace::trace!(
            "  record {} (present, frame {k}, swapchain image {index})",
            h(cb)
        );
        // SAFETY: the frame's fence has signalled (waited for above), so cb is not pending and
        // may be reset and recorded; the swapchain image was just acquired and stays this frame's
        // until presented.
        unsafe {
            dev.reset_command_buffer(cb, vk::CommandBufferResetFlags::empty())
                .ctx("vkResetCommandBuffer (present)")?;
            dev.begin_command_buffer(
                cb,
                &vk::CommandBufferBeginInfo::default()
                    .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )
            .ctx("vkBeginCommandBuffer (present)")?;
            record_blit(dev, cb, source, target, chain.extent);
            match overlay {
                Some(draw) => {
                    let view = chain.views[index as usize].raw();
                    record_overlay(dev, cb, (target, index), view, chain.extent, draw)?;
                    to_present(dev, cb, target, barrier::COLOR_WRITE);
                }
                None => to_present(dev, cb, target, BLIT_WRITE),
            }
            dev.end_command_buffer(cb)
                .ctx("vkEndCommandBuffer (present)")?;
        }
        let rendered = self.rendered[index as usize].raw();
        let waits = [vk::SemaphoreSubmitInfo::default()
            .semaphore(f.acquired.raw())
            .stage_mask(vk::PipelineStageFlags2::BLIT)];
        let signals = [vk::SemaphoreSubmitInfo::default()
            .semaphore(rendered)
            .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)];
        let cbs = [vk::CommandBufferSubmitInfo::default().command_buffer(cb)];
        let submit = [vk::SubmitInfo2::default()
            .wait_semaphore_infos(&waits)
            .command_buffer_infos(&cbs)
            .signal_semaphore_infos(&signals)];
        super::trace::trace!(
            "  submit {} waiting for Semaphore {} (acquired), signalling {} and Fence {}",
            h(cb),
            h(f.acquired.raw()),
            h(rendered),
            h(f.fence.raw())
        );
        super::fault::point("queue_submit2")
            // SAFETY: the command buffer is recorded and not pending, the fence unsignalled, the
            // semaphores are this frame's (waited on once per acquire), and the queue is used
            // from this thread only.
            .and_then(|_| unsafe { dev.queue_submit2(ctx.queue, &submit, f.fence.raw()) })
            .ctx("vkQueueSubmit2 (present)")?;
        self.frames[k].busy = true;
        self.next = (k + 1) % FRAMES_IN_FLIGHT;
        Ok(if chain.present(index, rendered)? {
            Presented::Shown
        } else {
            Presented::Remake
        })
    }
}

impl Presenter {
    /// Wait until nothing uses the present pass's objects, presentations included: a
    /// presentation has no fence (without VK_EXT_swapchain_maintenance1), so only the device
    /// going idle says its wait on a `rendered` semaphore is over. For the rare moments the
    /// semaphores are destroyed: a new swapchain, and the end.
    pub fn drain(&mut self) -> Result<()> {
        self.wait_all()?;
        // SAFETY: waiting for idle has no precondition.
        unsafe { self.ctx.device.device_wait_idle() }.ctx("vkDeviceWaitIdle (present)")
    }
}

impl Drop for Presenter {
    fn drop(&mut self) {
        // Nothing may be in use when the objects go.
        let _ = self.drain();
    }
}

/// A blit writing its destination.
const BLIT_WRITE: Access = Access {
    stage: vk::PipelineStageFlags2::BLIT,
    access: vk::AccessFlags2::TRANSFER_WRITE,
    layout: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
};
/// A blit reading its source.
const BLIT_READ: Access = Access {
    stage: vk::PipelineStageFlags2::BLIT,
    access: vk::AccessFlags2::TRANSFER_READ,
    layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
};

/// The blit and its barriers: the source's rendering writes made visible to the blit; the
/// swapchain image from UNDEFINED (after the acquire semaphore, waited at the blit stage) to
/// TRANSFER_DST; after the blit, the source handed on to the COPY stage, which the renderer's
/// next frame waits for before it writes the image again.
unsafe fn record_blit(
    dev: &super::dispatch::Device,
    cb: vk::CommandBuffer,
    s: Source,
    target: vk::Image,
    extent: vk::Extent2D,
) {
    let rendered = Access {
        stage: vk::PipelineStageFlags2::from_raw(
            vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT.as_raw()
                | vk::PipelineStageFlags2::COPY.as_raw(),
        ),
        access: vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
        layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
    };
    let acquired = Access {
        stage: vk::PipelineStageFlags2::BLIT,
        access: vk::AccessFlags2::NONE,
        layout: vk::ImageLayout::UNDEFINED,
    };
    let before = [
        barrier::image(s.image, vk::ImageAspectFlags::COLOR, rendered, BLIT_READ),
        barrier::image(target, vk::ImageAspectFlags::COLOR, acquired, BLIT_WRITE),
    ];
    let layers = vk::ImageSubresourceLayers::default()
        .aspect_mask(vk::ImageAspectFlags::COLOR)
        .layer_count(1);
    // The same size (the swapchain is made for the renderer's size); a window the surface
    // gave another size gets the picture at its top left, scaled by nothing.
    let w = s.width.min(extent.width) as i32;
    let hgt = s.height.min(extent.height) as i32;
    let corners = [vk::Offset3D::default(), vk::Offset3D { x: w, y: hgt, z: 1 }];
    let region = [vk::ImageBlit::default()
        .src_subresource(layers)
        .src_offsets(corners)
        .dst_subresource(layers)
        .dst_offsets(corners)];
    let handed_on = Access {
        stage: vk::PipelineStageFlags2::COPY,
        access: vk::AccessFlags2::NONE,
        layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
    };
    let after = [barrier::image(
        s.image,
        vk::ImageAspectFlags::COLOR,
        BLIT_READ,
        handed_on,
    )];
    super::trace::trace!(
        "    blit Image {} -> swapchain Image {}: {w}x{hgt}, NEAREST",
        h(s.image),
        h(target)
    );
    // SAFETY: the caller's contract: cb is recording; the source target and the acquired
    // swapchain image are live, and the barriers put each in the layout the blit needs.
    unsafe {
        dev.cmd_pipeline_barrier2(
            cb,
            &vk::DependencyInfo::default().image_memory_barriers(&before),
        );
        dev.cmd_blit_image(
            cb,
            s.image,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            target,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            &region,
            vk::Filter::NEAREST,
        );
        dev.cmd_pipeline_barrier2(
            cb,
            &vk::DependencyInfo::default().image_memory_barriers(&after),
        );
    }
}

/// The swapchain image to PRESENT_SRC after its last write (the presentation engine waits for
/// the semaphore, so no later stage is named).
unsafe fn to_present(
    dev: &super::dispatch::Device,
    cb: vk::CommandBuffer,
    target: vk::Image,
    written: Access,
) {
    let present = Access {
        stage: vk::PipelineStageFlags2::NONE,
        access: vk::AccessFlags2::NONE,
        layout: vk::ImageLayout::PRESENT_SRC_KHR,
    };
    let b = [barrier::image(
        target,
        vk::ImageAspectFlags::COLOR,
        written,
        present,
    )];
    // SAFETY: the caller's contract: cb is recording and target is the swapchain image it last
    // wrote.
    unsafe {
        dev.cmd_pipeline_barrier2(cb, &vk::DependencyInfo::default().image_memory_barriers(&b))
    };
}
