//! Buffers with gpu-allocator memory. Every buffer and allocation carries a name.

use ash::vk;
use gpu_allocator::MemoryLocation;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};

use std::sync::Arc;

use super::device::Context;
use crate::error::{Error, Result, VkContext};

/// What a buffer is for and where its memory lives.
pub(crate) struct BufferDesc<'a> {
    pub name: &'a str,
    pub(crate) size: u64,
    pub(crate) usage: vk::BufferUsageFlags,
    pub(crate) location: MemoryLocation,
}

/// A buffer and its memory, released on drop.
pub(crate) struct Buffer {
    pub(crate) raw: vk::Buffer,
    pub(crate) size: u64,
    pub name: String,
    allocation: Option<Allocation>,
    /// The context that made it (None for a placeholder).
    ctx: Option<Arc<Context>>,
}

impl Buffer {
    /// A placeholder that owns nothing (destroying it does nothing).
    pub(crate) fn null() -> Buffer {
        Buffer {
            raw: vk::Buffer::null(),
            size: 0,
            name: String::new(),
            allocation: None,
            ctx: None,
        }
    }

    pub(crate) fn new(ctx: &Arc<Context>, desc: &BufferDesc) -> Result<Buffer> {
        let info = vk::BufferCreateInfo::default()
            .size(desc.size)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        let raw = ctx.create(
            "Buffer",
            format!("vkCreateBuffer ({})", desc.name),
            // SAFETY: the create info and everything it points to live until the call returns,
            // and the device outlives the object (its owner holds the Context).
            |d| unsafe { d.create_buffer(&info, None) },
            || {
                format!(
                    "{:?} size={} usage={:?} memory={:?}",
                    desc.name, desc.size, desc.usage, desc.location
                )
            },
        )?;
        // From here on, an error drops the buffer, which destroys what was made.
        let mut buffer = Buffer {
            raw,
            size: desc.size,
            name: desc.name.to_string(),
            allocation: None,
            ctx: Some(ctx.clone()),
        };
        buffer.back(ctx, desc)?;
        Ok(buffer)
    }

    /// Memory for the buffer, bound. On an error the caller destroys the buffer.
    fn back(&mut self, ctx: &Context, desc: &BufferDesc) -> Result<()> {
        let raw = self.raw;
        // SAFETY: raw is a live buffer of this device.
        let requirements = unsafe { ctx.device.get_buffer_memory_requirements(raw) };
        let allocation = ctx.allocate_memory(
            "buffer",
            raw,
            &AllocationCreateDesc {
                name: desc.name,
                requirements,
                location: desc.location,
                linear: true,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            },
        );
        let a = match allocation {
            Ok(a) => self.allocation.insert(a),
            Err(e) => {
                return Err(Error::runtime(format!(
                    "cannot allocate {} bytes for buffer {}: {e}",
                    desc.size, desc.name
                )));
            }
        };
        super::fault::point("bind_buffer_memory")
            // SAFETY: the buffer is live and not yet bound; the allocation came from this
            // device's allocator for its requirements, and outlives the buffer (freed first in
            // drop, after the GPU is done).
            .and_then(|_| unsafe { ctx.device.bind_buffer_memory(raw, a.memory(), a.offset()) })
            .map_err(|e| Error::Vulkan {
                what: format!("vkBindBufferMemory ({})", desc.name),
                result: e,
            })
    }

    /// Host-visible memory as bytes (the allocation's whole mapped range may exceed `size`).
    pub(crate) fn mapped(&self) -> &[u8] {
        let a = self.allocation.as_ref().expect("buffer used after destroy");
        &a.mapped_slice().expect("buffer memory is host-visible")[..self.size as usize]
    }

    pub(crate) fn mapped_mut(&mut self) -> &mut [u8] {
        let size = self.size as usize;
        let a = self.allocation.as_mut().expect("buffer used after destroy");
        &mut a.mapped_slice_mut().expect("buffer memory is host-visible")[..size]
    }

    /// Make host writes visible to the device on memory that is not host-coherent.
    pub(crate) fn flush(&self, ctx: &Context) -> Result<()> {
        self.range_op(ctx, true)
    }

    /// Make device writes visible to the host on memory that is not host-coherent.
    pub(crate) fn invalidate(&self, ctx: &Context) -> Result<()> {
        self.range_op(ctx, false)
    }

    fn range_op(&self, ctx: &Context, flush: bool) -> Result<()> {
        let a = self.allocation.as_ref().expect("buffer used after destroy");
        if a.memory_properties()
            .contains(vk::MemoryPropertyFlags::HOST_COHERENT)
        {
            return Ok(());
        }
        let atom = ctx.limits().non_coherent_atom_size.max(1);
        let start = a.offset() / atom * atom;
        let end = (a.offset() + a.size()).div_ceil(atom) * atom;
        let range = [vk::MappedMemoryRange::default()
            // SAFETY: the memory handle is only passed to a flush or invalidate of this
            // allocation's own range, while the allocation is alive.
            .memory(unsafe { a.memory() })
            .offset(start)
            .size(end - start)];
        // SAFETY: the range covers this allocation, rounded out to nonCoherentAtomSize as the
        // flush and invalidate calls require; the block stays mapped while the allocation lives.
        unsafe {
            if flush {
                ctx.device
                    .flush_mapped_memory_ranges(&range)
                    .ctx(format!("vkFlushMappedMemoryRanges ({})", self.name))
            } else {
                ctx.device
                    .invalidate_mapped_memory_ranges(&range)
                    .ctx(format!("vkInvalidateMappedMemoryRanges ({})", self.name))
            }
        }
    }
}

impl Drop for Buffer {
    /// Free the memory, then destroy the buffer.
    fn drop(&mut self) {
        let Some(ctx) = self.ctx.take() else { return };
        if let Some(a) = self.allocation.take() {
            ctx.free_memory("buffer", self.raw, &self.name, a);
        }
        let name = format!("{:?}", self.name);
        // SAFETY: the handle is one this owner created and is about to forget; nothing in flight
        // uses it (the renderer waits for its frames before it releases their resources).
        ctx.destroy("Buffer", &mut self.raw, &name, |d, b| unsafe {
            d.destroy_buffer(b, None)
        });
    }
}
