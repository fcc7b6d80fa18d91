//! A frame slot: everything one frame in flight owns, so several frames can be in flight at once
//! without sharing a target, a uniform buffer, a command buffer or a readback buffer.

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::buffer::{Buffer, BufferDesc};
use super::device::{Context, DEPTH_FORMAT, HDR_COLOR_FORMAT};
use super::image::{Image, ImageDesc};
use super::layout::{FrameUniforms, MaterialUniforms};
use super::trace::h;
use crate::error::{Result, VkContext};

/// Timestamps written per frame: start, after rendering, after the readback copy.
pub const TIMESTAMPS: u32 = 3;

/// The counters `--stats` reports, in the order the query returns them (bit order).
pub const PIPELINE_STATISTICS: vk::QueryPipelineStatisticFlags =
    vk::QueryPipelineStatisticFlags::from_raw(
        vk::QueryPipelineStatisticFlags::VERTEX_SHADER_INVOCATIONS.as_raw()
            | vk::QueryPipelineStatisticFlags::CLIPPING_INVOCATIONS.as_raw()
            | vk::QueryPipelineStatisticFlags::CLIPPING_PRIMITIVES.as_raw()
            | vk::QueryPipelineStatisticFlags::FRAGMENT_SHADER_INVOCATIONS.as_raw(),
    );

pub struct FrameSlot {
    pub color: Image,
    pub depth: Image,
    /// Host-visible copy of the color target, `row_pitch` bytes per row.
    pub readback: Buffer,
    pub row_pitch: u64,
    /// Host-visible copy of the depth target (f32 per pixel, tightly packed), when asked for.
    pub depth_readback: Option<Buffer>,
    pub frame_ubo: Buffer,
    /// Every material's uniforms, `material_stride` bytes apart.
    pub material_ubo: Buffer,
    pub frame_set: vk::DescriptorSet,
    pub material_sets: Vec<vk::DescriptorSet>,
    pub cmd: vk::CommandBuffer,
    pub fence: vk::Fence,
    pub timestamps: vk::QueryPool,
    /// Pipeline statistics of the frame's draws (where the device has pipelineStatisticsQuery).
    pub statistics: vk::QueryPool,
    /// Submitted and not yet collected.
    pub in_flight: bool,
}

pub struct SlotDesc {
    pub index: usize,
    pub width: u32,
    pub height: u32,
    pub materials: usize,
    pub material_stride: u64,
    /// Also read the depth buffer back.
    pub depth: bool,
    /// R8G8B8A8_UNORM, or R32G32B32A32_SFLOAT for HDR dumps.
    pub color_format: vk::Format,
    pub command_pool: vk::CommandPool,
    pub descriptor_pool: vk::DescriptorPool,
    pub frame_set_layout: vk::DescriptorSetLayout,
    pub material_set_layout: vk::DescriptorSetLayout,
}

fn write(
    set: vk::DescriptorSet,
    info: &[vk::DescriptorBufferInfo; 1],
) -> vk::WriteDescriptorSet<'_> {
    vk::WriteDescriptorSet::default()
        .dst_set(set)
        .dst_binding(0)
        .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
        .buffer_info(info)
}

impl FrameSlot {
    /// Create the slot's objects one by one; on an error everything made so far is destroyed.
    pub fn new(ctx: &Context, d: &SlotDesc) -> Result<FrameSlot> {
        let mut slot = FrameSlot {
            color: Image::null(),
            depth: Image::null(),
            readback: Buffer::null(),
            row_pitch: 0,
            depth_readback: None,
            frame_ubo: Buffer::null(),
            material_ubo: Buffer::null(),
            frame_set: vk::DescriptorSet::null(),
            material_sets: Vec::new(),
            cmd: vk::CommandBuffer::null(),
            fence: vk::Fence::null(),
            timestamps: vk::QueryPool::null(),
            statistics: vk::QueryPool::null(),
            in_flight: false,
        };
        match slot.fill(ctx, d) {
            Ok(()) => Ok(slot),
            Err(e) => {
                slot.destroy(ctx, d.command_pool);
                Err(e)
            }
        }
    }

    fn fill(&mut self, ctx: &Context, d: &SlotDesc) -> Result<()> {
        let i = d.index;
        self.color = Image::new(
            ctx,
            &ImageDesc {
                name: &format!("slot{i} color target"),
                width: d.width,
                height: d.height,
                format: d.color_format,
                usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
                aspect: vk::ImageAspectFlags::COLOR,
            },
        )?;
        self.depth = Image::new(
            ctx,
            &ImageDesc {
                name: &format!("slot{i} depth target"),
                width: d.width,
                height: d.height,
                format: DEPTH_FORMAT,
                usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
                    | vk::ImageUsageFlags::TRANSFER_SRC,
                aspect: vk::ImageAspectFlags::DEPTH,
            },
        )?;
        // Rows padded to the device's preferred copy pitch; the reader honours it.
        let align = ctx
            .limits()
            .optimal_buffer_copy_row_pitch_alignment
            .max(4)
            .next_power_of_two();
        let texel = if d.color_format == HDR_COLOR_FORMAT {
            16
        } else {
            4
        };
        self.row_pitch = (d.width as u64 * texel).div_ceil(align) * align;
        self.readback = Buffer::new(
            ctx,
            &BufferDesc {
                name: &format!("slot{i} readback"),
                size: self.row_pitch * d.height as u64,
                usage: vk::BufferUsageFlags::TRANSFER_DST,
                location: MemoryLocation::GpuToCpu,
            },
        )?;
        if d.depth {
            self.depth_readback = Some(Buffer::new(
                ctx,
                &BufferDesc {
                    name: &format!("slot{i} depth readback"),
                    size: 4 * d.width as u64 * d.height as u64,
                    usage: vk::BufferUsageFlags::TRANSFER_DST,
                    location: MemoryLocation::GpuToCpu,
                },
            )?);
        }
        self.frame_ubo = Buffer::new(
            ctx,
            &BufferDesc {
                name: &format!("slot{i} frame uniforms"),
                size: size_of::<FrameUniforms>() as u64,
                usage: vk::BufferUsageFlags::UNIFORM_BUFFER,
                location: MemoryLocation::CpuToGpu,
            },
        )?;
        self.material_ubo = Buffer::new(
            ctx,
            &BufferDesc {
                name: &format!("slot{i} material uniforms"),
                size: d.material_stride * d.materials as u64,
                usage: vk::BufferUsageFlags::UNIFORM_BUFFER,
                location: MemoryLocation::CpuToGpu,
            },
        )?;

        let mut layouts = vec![d.frame_set_layout];
        layouts.extend(std::iter::repeat_n(d.material_set_layout, d.materials));
        let info = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(d.descriptor_pool)
            .set_layouts(&layouts);
        let sets = super::fault::point("allocate_descriptor_sets")
            .and_then(|_| unsafe { ctx.device.allocate_descriptor_sets(&info) })
            .ctx(format!("vkAllocateDescriptorSets (slot{i})"))?;
        self.frame_set = sets[0];
        self.material_sets = sets[1..].to_vec();
        for (k, s) in sets.iter().enumerate() {
            crate::trace!(
                "allocate DescriptorSet {} from pool {} (slot{i} {})",
                h(*s),
                h(d.descriptor_pool),
                if k == 0 {
                    "frame uniforms".to_string()
                } else {
                    format!("material {}", k - 1)
                }
            );
        }
        let frame_info = [vk::DescriptorBufferInfo::default()
            .buffer(self.frame_ubo.raw)
            .offset(0)
            .range(size_of::<FrameUniforms>() as u64)];
        let material_infos: Vec<[vk::DescriptorBufferInfo; 1]> = (0..d.materials)
            .map(|m| {
                [vk::DescriptorBufferInfo::default()
                    .buffer(self.material_ubo.raw)
                    .offset(m as u64 * d.material_stride)
                    .range(size_of::<MaterialUniforms>() as u64)]
            })
            .collect();
        let mut writes = vec![write(self.frame_set, &frame_info)];
        writes.extend(
            self.material_sets
                .iter()
                .zip(&material_infos)
                .map(|(&s, info)| write(s, info)),
        );
        unsafe { ctx.device.update_descriptor_sets(&writes, &[]) };
        crate::trace!(
            "update DescriptorSets: {} uniform-buffer writes (slot{i})",
            writes.len()
        );

        let info = vk::CommandBufferAllocateInfo::default()
            .command_pool(d.command_pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        self.cmd = super::fault::point("allocate_command_buffers")
            .and_then(|_| unsafe { ctx.device.allocate_command_buffers(&info) })
            .ctx(format!("vkAllocateCommandBuffers (slot{i})"))?[0];
        ctx.ledger.created("CommandBuffer");
        crate::trace!(
            "allocate CommandBuffer {} from pool {} (slot{i})",
            h(self.cmd),
            h(d.command_pool)
        );
        self.fence = super::fault::point("create_fence")
            .and_then(|_| unsafe {
                ctx.device
                    .create_fence(&vk::FenceCreateInfo::default(), None)
            })
            .ctx(format!("vkCreateFence (slot{i})"))?;
        ctx.ledger.created("Fence");
        crate::trace!("create Fence {} (slot{i})", h(self.fence));
        if ctx.report.pipeline_statistics {
            let info = vk::QueryPoolCreateInfo::default()
                .query_type(vk::QueryType::PIPELINE_STATISTICS)
                .query_count(1)
                .pipeline_statistics(PIPELINE_STATISTICS);
            self.statistics = super::fault::point("create_query_pool")
                .and_then(|_| unsafe { ctx.device.create_query_pool(&info, None) })
                .ctx(format!("vkCreateQueryPool (slot{i} pipeline statistics)"))?;
            ctx.ledger.created("QueryPool");
            crate::trace!(
                "create QueryPool {} pipeline statistics {PIPELINE_STATISTICS:?} (slot{i})",
                h(self.statistics)
            );
        }
        if ctx.report.timestamps {
            let info = vk::QueryPoolCreateInfo::default()
                .query_type(vk::QueryType::TIMESTAMP)
                .query_count(TIMESTAMPS);
            self.timestamps = super::fault::point("create_query_pool")
                .and_then(|_| unsafe { ctx.device.create_query_pool(&info, None) })
                .ctx(format!("vkCreateQueryPool (slot{i} timestamps)"))?;
            ctx.ledger.created("QueryPool");
            crate::trace!(
                "create QueryPool {} {TIMESTAMPS} timestamps (slot{i})",
                h(self.timestamps)
            );
        }
        Ok(())
    }

    /// Destroy every object of the slot. The caller has made sure the GPU is done with it.
    pub fn destroy(&mut self, ctx: &Context, command_pool: vk::CommandPool) {
        unsafe {
            if self.statistics != vk::QueryPool::null() {
                ctx.device.destroy_query_pool(self.statistics, None);
                ctx.ledger.destroyed("QueryPool");
                crate::trace!("destroy QueryPool {}", h(self.statistics));
                self.statistics = vk::QueryPool::null();
            }
            if self.timestamps != vk::QueryPool::null() {
                ctx.device.destroy_query_pool(self.timestamps, None);
                ctx.ledger.destroyed("QueryPool");
                crate::trace!("destroy QueryPool {}", h(self.timestamps));
                self.timestamps = vk::QueryPool::null();
            }
            if self.fence != vk::Fence::null() {
                ctx.device.destroy_fence(self.fence, None);
                ctx.ledger.destroyed("Fence");
                crate::trace!("destroy Fence {}", h(self.fence));
                self.fence = vk::Fence::null();
            }
            if self.cmd != vk::CommandBuffer::null() {
                ctx.device.free_command_buffers(command_pool, &[self.cmd]);
                ctx.ledger.destroyed("CommandBuffer");
                crate::trace!("free CommandBuffer {}", h(self.cmd));
                self.cmd = vk::CommandBuffer::null();
            }
        }
        // Descriptor sets go with their pool.
        self.material_ubo.destroy(ctx);
        self.frame_ubo.destroy(ctx);
        self.readback.destroy(ctx);
        if let Some(mut b) = self.depth_readback.take() {
            b.destroy(ctx);
        }
        self.depth.destroy(ctx);
        self.color.destroy(ctx);
    }
}
