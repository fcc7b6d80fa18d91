//! Owned Vulkan handles: an object destroyed when its owner is dropped, through the context
//! that made it (so the ledger and the trace hear of it), which lets constructors make one
//! object after another with `?`: on an error, what was made so far is dropped, and destroyed.

use std::sync::Arc;

use ash::vk;

use super::device::Context;
use crate::error::Result;

/// A Vulkan object of `kind`, destroyed with `destroy` on drop.
pub struct Owned<H: vk::Handle + Copy + PartialEq> {
    ctx: Arc<Context>,
    kind: &'static str,
    /// Said on the trace line when destroyed.
    note: &'static str,
    raw: H,
    destroy: fn(&ash::Device, H),
}

impl<H: vk::Handle + Copy + PartialEq> Owned<H> {
    /// `Context::create`, owned: `destroy` releases it when dropped.
    pub(crate) fn create(
        ctx: &Arc<Context>,
        kind: &'static str,
        what: impl std::fmt::Display,
        make: impl FnOnce(&ash::Device) -> ash::prelude::VkResult<H>,
        detail: impl FnOnce() -> String,
        destroy: fn(&ash::Device, H),
    ) -> Result<Owned<H>> {
        let raw = ctx.create(kind, what, make, detail)?;
        Ok(Owned {
            ctx: ctx.clone(),
            kind,
            note: "",
            raw,
            destroy,
        })
    }

    /// The same, with `note` on the trace line of its destruction.
    pub(crate) fn noted(mut self, note: &'static str) -> Owned<H> {
        self.note = note;
        self
    }

    pub(crate) fn raw(&self) -> H {
        self.raw
    }

    /// Forget the object without destroying it: a deliberate leak (LITMUS_MISUSE=leak), which
    /// the ledger then reports at device teardown.
    pub(crate) fn leak(&mut self) {
        self.raw = H::from_raw(0);
    }
}

impl<H: vk::Handle + Copy + PartialEq> Drop for Owned<H> {
    fn drop(&mut self) {
        self.ctx
            .destroy(self.kind, &mut self.raw, self.note, self.destroy);
    }
}

/// A primary command buffer from a pool, freed on drop (before its pool is destroyed: the owner
/// must drop it first).
pub(crate) struct CommandBuffer {
    ctx: Arc<Context>,
    pool: vk::CommandPool,
    raw: vk::CommandBuffer,
}

impl CommandBuffer {
    pub(crate) fn allocate(
        ctx: &Arc<Context>,
        pool: vk::CommandPool,
        what: &str,
    ) -> Result<CommandBuffer> {
        let raw = ctx.allocate_command_buffer(pool, what)?;
        Ok(CommandBuffer {
            ctx: ctx.clone(),
            pool,
            raw,
        })
    }

    pub(crate) fn raw(&self) -> vk::CommandBuffer {
        self.raw
    }
}

impl Drop for CommandBuffer {
    fn drop(&mut self) {
        self.ctx.free_command_buffer(self.pool, &mut self.raw);
    }
}
