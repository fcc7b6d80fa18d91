//! The frames' footprint: what a command will hold in memory, checked against the memory
//! budget (memory.rs) before it allocates anything.

use crate::backend::Backend;
use crate::error::{Error, Result};
use crate::memory::{gib, memory_budget};

/// What a command will hold in memory at once: frames of `width` x `height`, `slots` of them
/// (frames in flight and queued for encoding), with depth, float (EXR) targets, on a backend.
#[derive(Clone, Copy, Debug)]
pub struct Footprint {
    /// The image's width in pixels.
    pub width: u32,
    /// The image's height in pixels.
    pub height: u32,
    /// Frames in flight.
    pub slots: u64,
    /// Whether the depth buffer is read back.
    pub depth: bool,
    /// Whether the color target is float (EXR).
    pub hdr: bool,
    /// The device or the CPU model.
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
