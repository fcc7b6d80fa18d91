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

    /// Make the slot's objects in order; on an error the caller destroys what was made.
    fn fill(&mut self, ctx: &Context, d: &SlotDesc) -> Result<()> {
        self.fill_targets(ctx, d)?;
        self.fill_uniforms(ctx, d)?;
        self.fill_commands(ctx, d)
    }

    /// The color and depth targets and the host-visible buffers they are copied into.
    fn fill_targets(&mut self, ctx: &Context, d: &SlotDesc) -> Result<()> {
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
        Ok(())
    }

    /// The uniform buffers and the descriptor sets that point at them.
    fn fill_uniforms(&mut self, ctx: &Context, d: &SlotDesc) -> Result<()> {
        let i = d.index;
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
        Ok(())
    }

    /// The command buffer, its fence, and the query pools the device supports.
    fn fill_commands(&mut self, ctx: &Context, d: &SlotDesc) -> Result<()> {
        let i = d.index;
        self.cmd = ctx.allocate_command_buffer(d.command_pool, &format!("slot{i}"))?;
        self.fence = ctx.create(
            "Fence",
            format!("vkCreateFence (slot{i})"),
            |d| unsafe { d.create_fence(&vk::FenceCreateInfo::default(), None) },
            || format!("(slot{i})"),
        )?;
        if ctx.report.pipeline_statistics {
            let info = vk::QueryPoolCreateInfo::default()
                .query_type(vk::QueryType::PIPELINE_STATISTICS)
                .query_count(1)
                .pipeline_statistics(PIPELINE_STATISTICS);
            self.statistics = ctx.create(
                "QueryPool",
                format!("vkCreateQueryPool (slot{i} pipeline statistics)"),
                |d| unsafe { d.create_query_pool(&info, None) },
                || format!("pipeline statistics {PIPELINE_STATISTICS:?} (slot{i})"),
            )?;
        }
        if ctx.report.timestamps {
            let info = vk::QueryPoolCreateInfo::default()
                .query_type(vk::QueryType::TIMESTAMP)
                .query_count(TIMESTAMPS);
            self.timestamps = ctx.create(
                "QueryPool",
                format!("vkCreateQueryPool (slot{i} timestamps)"),
                |d| unsafe { d.create_query_pool(&info, None) },
                || format!("{TIMESTAMPS} timestamps (slot{i})"),
            )?;
        }
        Ok(())
    }

    /// Destroy every object of the slot. The caller has made sure the GPU is done with it.
    pub fn destroy(&mut self, ctx: &Context, command_pool: vk::CommandPool) {
        unsafe {
            for pool in [&mut self.statistics, &mut self.timestamps] {
                ctx.destroy("QueryPool", pool, "", |d, p| d.destroy_query_pool(p, None));
            }
            ctx.destroy("Fence", &mut self.fence, "", |d, f| {
                d.destroy_fence(f, None)
            });
            ctx.free_command_buffer(command_pool, &mut self.cmd);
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
