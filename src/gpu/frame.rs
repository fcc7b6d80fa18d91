//! A frame slot: everything one frame in flight owns, so several frames can be in flight at once
//! without sharing a target, a uniform buffer, a command buffer or a readback buffer.

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::buffer::{Buffer, BufferDesc};
use std::sync::Arc;

use super::device::{Context, DEPTH_FORMAT, HDR_COLOR_FORMAT};
use super::image::{Image, ImageDesc};
use super::layout::{FrameUniforms, MaterialUniforms};
use super::owned::{CommandBuffer, Owned};
use super::trace::h;
use crate::error::{Result, VkContext};

/// Timestamps written per frame: start, after rendering, after the readback copy.
pub(crate) const TIMESTAMPS: u32 = 3;

/// The counters `--stats` reports, in the order the query returns them (bit order).
pub(crate) const PIPELINE_STATISTICS: vk::QueryPipelineStatisticFlags =
    vk::QueryPipelineStatisticFlags::from_raw(
        vk::QueryPipelineStatisticFlags::VERTEX_SHADER_INVOCATIONS.as_raw()
            | vk::QueryPipelineStatisticFlags::CLIPPING_INVOCATIONS.as_raw()
            | vk::QueryPipelineStatisticFlags::CLIPPING_PRIMITIVES.as_raw()
            | vk::QueryPipelineStatisticFlags::FRAGMENT_SHADER_INVOCATIONS.as_raw(),
    );

/// Everything one frame in flight owns. Fields drop in declaration order, the reverse of the
/// order they are made in, so a slot releases itself (the caller waits for its fence first).
pub(crate) struct FrameSlot {
    /// Pipeline statistics of the frame's draws (where the device has pipelineStatisticsQuery).
    pub(crate) statistics: Option<Owned<vk::QueryPool>>,
    pub timestamps: Option<Owned<vk::QueryPool>>,
    pub(crate) fence: Owned<vk::Fence>,
    pub(crate) cmd: CommandBuffer,
    /// Descriptor sets go with their pool.
    pub(crate) frame_set: vk::DescriptorSet,
    pub(crate) material_sets: Vec<vk::DescriptorSet>,
    /// Every material's uniforms, `material_stride` bytes apart.
    pub(crate) material_ubo: Buffer,
    pub(crate) frame_ubo: Buffer,
    /// Host-visible copy of the color target, `row_pitch` bytes per row.
    pub(crate) readback: Buffer,
    pub(crate) row_pitch: u64,
    /// Host-visible copy of the depth target (f32 per pixel, tightly packed), when asked for.
    pub(crate) depth_readback: Option<Buffer>,
    pub depth: Image,
    pub(crate) color: Image,
    /// Submitted and not yet collected.
    pub(crate) in_flight: bool,
    /// The frame in flight copies its targets into the readback buffers (else it is only shown).
    pub(crate) read_back: bool,
}

#[derive(Clone)]
pub(crate) struct SlotDesc {
    pub index: usize,
    pub width: u32,
    pub height: u32,
    pub materials: usize,
    pub(crate) material_stride: u64,
    /// Also read the depth buffer back.
    pub depth: bool,
    /// R8G8B8A8_UNORM, or R32G32B32A32_SFLOAT for HDR dumps.
    pub(crate) color_format: vk::Format,
    pub(crate) command_pool: vk::CommandPool,
    pub(crate) descriptor_pool: vk::DescriptorPool,
    pub(crate) frame_set_layout: vk::DescriptorSetLayout,
    pub(crate) material_set_layout: vk::DescriptorSetLayout,
}

/// `count` frame slots alike (`desc`, with each one's index and the pool), and the descriptor
/// pool their sets come from: a frame set and a material set a material, a slot.
pub(crate) fn frame_slots(
    ctx: &Arc<Context>,
    count: usize,
    desc: SlotDesc,
) -> Result<(Owned<vk::DescriptorPool>, Vec<FrameSlot>)> {
    let sets = (count * (1 + desc.materials)) as u32;
    let sizes = [vk::DescriptorPoolSize::default()
        .ty(vk::DescriptorType::UNIFORM_BUFFER)
        .descriptor_count(sets)];
    let info = vk::DescriptorPoolCreateInfo::default()
        .max_sets(sets)
        .pool_sizes(&sizes);
    let pool = Owned::create(
        ctx,
        "DescriptorPool",
        "vkCreateDescriptorPool",
        // SAFETY: the create info and everything it points to live until the call returns,
        // and the device outlives the object (its owner holds the Context).
        |d| unsafe { d.create_descriptor_pool(&info, None) },
        || format!("({sets} sets, {sets} uniform buffers)"),
        // SAFETY: dropped with the frame slots, after their frames completed: no pending
        // command buffer uses its sets.
        |d, p| unsafe { d.destroy_descriptor_pool(p, None) },
    )?
    .noted("(and its sets)");
    let mut slots = Vec::with_capacity(count);
    for index in 0..count {
        let d = SlotDesc {
            index,
            descriptor_pool: pool.raw(),
            ..desc.clone()
        };
        slots.push(FrameSlot::new(ctx, &d)?);
    }
    Ok((pool, slots))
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
    /// The frame's uniforms (`frame` drawn at `size`) and its materials (`stride` bytes
    /// apart) written into the slot's uniform buffers, and flushed for the device.
    pub(crate) fn write_uniforms(
        &mut self,
        ctx: &Context,
        frame: &crate::scene::Prepared,
        size: (u32, u32),
        stride: u64,
    ) -> Result<()> {
        let uniforms = super::uniforms::frame_uniforms(frame, size.0, size.1);
        self.frame_ubo
            .mapped_mut()
            .copy_from_slice(bytemuck::bytes_of(&uniforms));
        self.frame_ubo.flush(ctx)?;
        super::uniforms::write_materials(
            self.material_ubo.mapped_mut(),
            stride as usize,
            &frame.materials,
        );
        self.material_ubo.flush(ctx)
    }

    /// Submit the slot's recorded command buffer, signalling its fence: the slot is in flight
    /// until its frame is collected.
    pub(crate) fn submit(&mut self, ctx: &Context) -> Result<()> {
        let (cb, fence) = (self.cmd.raw(), self.fence.raw());
        let cbs = [vk::CommandBufferSubmitInfo::default().command_buffer(cb)];
        let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cbs)];
        super::trace::trace!("  end; submit {} signalling fence {}", h(cb), h(fence));
        super::fault::point("queue_submit2")
            // SAFETY: the command buffer is fully recorded and not pending (the slot was not in
            // flight), the fence is unsignalled (reset after its last wait), and the queue is
            // used from this thread only.
            .and_then(|_| unsafe { ctx.device.queue_submit2(ctx.queue, &submit, fence) })
            .ctx("vkQueueSubmit2 (frame)")?;
        self.in_flight = true;
        Ok(())
    }

    pub(crate) fn timestamp_pool(&self) -> Option<vk::QueryPool> {
        self.timestamps.as_ref().map(Owned::raw)
    }

    pub(crate) fn statistics_pool(&self) -> Option<vk::QueryPool> {
        self.statistics.as_ref().map(Owned::raw)
    }

    /// Make the slot's objects one after another; on an error those made so far are dropped,
    /// which destroys them.
    pub(crate) fn new(ctx: &Arc<Context>, d: &SlotDesc) -> Result<FrameSlot> {
        let i = d.index;
        let (color, depth) = targets(ctx, d)?;
        let (readback, row_pitch, depth_readback) = readbacks(ctx, d)?;
        let (frame_ubo, material_ubo) = uniform_buffers(ctx, d)?;
        let (frame_set, material_sets) = descriptor_sets(ctx, d, &frame_ubo, &material_ubo)?;
        let cmd = CommandBuffer::allocate(ctx, d.command_pool, &format!("slot{i}"))?;
        let fence = Owned::create(
            ctx,
            "Fence",
            format!("vkCreateFence (slot{i})"),
            // SAFETY: a default create info; the slot owns the fence.
            |d| unsafe { d.create_fence(&vk::FenceCreateInfo::default(), None) },
            || format!("(slot{i})"),
            // SAFETY: the slot is dropped after its last frame was waited for, so no submission
            // will signal it.
            |d, f| unsafe { d.destroy_fence(f, None) },
        )?;
        let (statistics, timestamps) = query_pools(ctx, i)?;
        Ok(FrameSlot {
            statistics,
            timestamps,
            fence,
            cmd,
            frame_set,
            material_sets,
            material_ubo,
            frame_ubo,
            readback,
            row_pitch,
            depth_readback,
            depth,
            color,
            in_flight: false,
            read_back: false,
        })
    }
}

/// The color and depth targets.
fn targets(ctx: &Arc<Context>, d: &SlotDesc) -> Result<(Image, Image)> {
    let i = d.index;
    let color = Image::new(
        ctx,
        &ImageDesc {
            name: &format!("slot{i} color target"),
            width: d.width,
            height: d.height,
            format: d.color_format,
            // TRANSFER_DST: the viewer may write a picture made on the CPU into it
            // (upload.rs `image_pixels`).
            usage: vk::ImageUsageFlags::COLOR_ATTACHMENT
                | vk::ImageUsageFlags::TRANSFER_SRC
                | vk::ImageUsageFlags::TRANSFER_DST,
            aspect: vk::ImageAspectFlags::COLOR,
        },
    )?;
    let depth = Image::new(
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
    Ok((color, depth))
}

/// The host-visible buffers the targets are copied into, and the color rows' pitch.
fn readbacks(ctx: &Arc<Context>, d: &SlotDesc) -> Result<(Buffer, u64, Option<Buffer>)> {
    let i = d.index;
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
    let row_pitch = (d.width as u64 * texel).div_ceil(align) * align;
    let readback = Buffer::new(
        ctx,
        &BufferDesc {
            name: &format!("slot{i} readback"),
            size: row_pitch * d.height as u64,
            usage: vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryLocation::GpuToCpu,
        },
    )?;
    let depth_readback = if d.depth {
        Some(Buffer::new(
            ctx,
            &BufferDesc {
                name: &format!("slot{i} depth readback"),
                size: 4 * d.width as u64 * d.height as u64,
                usage: vk::BufferUsageFlags::TRANSFER_DST,
                location: MemoryLocation::GpuToCpu,
            },
        )?)
    } else {
        None
    };
    Ok((readback, row_pitch, depth_readback))
}

/// The frame's and the materials' uniform buffers.
fn uniform_buffers(ctx: &Arc<Context>, d: &SlotDesc) -> Result<(Buffer, Buffer)> {
    let i = d.index;
    let frame_ubo = Buffer::new(
        ctx,
        &BufferDesc {
            name: &format!("slot{i} frame uniforms"),
            size: size_of::<FrameUniforms>() as u64,
            usage: vk::BufferUsageFlags::UNIFORM_BUFFER,
            location: MemoryLocation::CpuToGpu,
        },
    )?;
    let material_ubo = Buffer::new(
        ctx,
        &BufferDesc {
            name: &format!("slot{i} material uniforms"),
            size: d.material_stride * d.materials as u64,
            usage: vk::BufferUsageFlags::UNIFORM_BUFFER,
            location: MemoryLocation::CpuToGpu,
        },
    )?;

    Ok((frame_ubo, material_ubo))
}

/// The descriptor sets (from the renderer's pool), pointed at the uniform buffers.
fn descriptor_sets(
    ctx: &Context,
    d: &SlotDesc,
    frame_ubo: &Buffer,
    material_ubo: &Buffer,
) -> Result<(vk::DescriptorSet, Vec<vk::DescriptorSet>)> {
    let i = d.index;
    let mut layouts = vec![d.frame_set_layout];
    layouts.extend(std::iter::repeat_n(d.material_set_layout, d.materials));
    let info = vk::DescriptorSetAllocateInfo::default()
        .descriptor_pool(d.descriptor_pool)
        .set_layouts(&layouts);
    let sets = super::fault::point("allocate_descriptor_sets")
        // SAFETY: the pool was sized for these sets and their layouts are live; only this thread
        // uses the pool.
        .and_then(|_| unsafe { ctx.device.allocate_descriptor_sets(&info) })
        .ctx(format!("vkAllocateDescriptorSets (slot{i})"))?;
    let (frame_set, material_sets) = (sets[0], sets[1..].to_vec());
    for (k, s) in sets.iter().enumerate() {
        super::trace::trace!(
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
        .buffer(frame_ubo.raw)
        .offset(0)
        .range(size_of::<FrameUniforms>() as u64)];
    let material_infos: Vec<[vk::DescriptorBufferInfo; 1]> = (0..d.materials)
        .map(|m| {
            [vk::DescriptorBufferInfo::default()
                .buffer(material_ubo.raw)
                .offset(m as u64 * d.material_stride)
                .range(size_of::<MaterialUniforms>() as u64)]
        })
        .collect();
    let mut writes = vec![write(frame_set, &frame_info)];
    writes.extend(
        material_sets
            .iter()
            .zip(&material_infos)
            .map(|(&s, info)| write(s, info)),
    );
    // SAFETY: the sets were just allocated and no command buffer uses them yet; each write names
    // a live uniform buffer and a range inside it.
    unsafe { ctx.device.update_descriptor_sets(&writes, &[]) };
    super::trace::trace!(
        "update DescriptorSets: {} uniform-buffer writes (slot{i})",
        writes.len()
    );
    Ok((frame_set, material_sets))
}

/// The query pools the device supports: pipeline statistics, timestamps.
#[allow(clippy::type_complexity)]
fn query_pools(
    ctx: &Arc<Context>,
    i: usize,
) -> Result<(Option<Owned<vk::QueryPool>>, Option<Owned<vk::QueryPool>>)> {
    let statistics = if ctx.report.pipeline_statistics {
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::PIPELINE_STATISTICS)
            .query_count(1)
            .pipeline_statistics(PIPELINE_STATISTICS);
        let what = format!("pipeline statistics {PIPELINE_STATISTICS:?}");
        Some(query_pool(ctx, &info, i, "pipeline statistics", what)?)
    } else {
        None
    };
    let timestamps = if ctx.report.timestamps {
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(TIMESTAMPS);
        let what = format!("{TIMESTAMPS} timestamps");
        Some(query_pool(ctx, &info, i, "timestamps", what)?)
    } else {
        None
    };
    Ok((statistics, timestamps))
}

/// One query pool of slot `i`: `kind` names it in errors, `detail` on the trace line.
fn query_pool(
    ctx: &Arc<Context>,
    info: &vk::QueryPoolCreateInfo,
    i: usize,
    kind: &str,
    detail: String,
) -> Result<Owned<vk::QueryPool>> {
    Owned::create(
        ctx,
        "QueryPool",
        format!("vkCreateQueryPool (slot{i} {kind})"),
        // SAFETY: the create info and everything it points to live until the call returns, and
        // the device outlives the object (its owner holds the Context).
        |d| unsafe { d.create_query_pool(info, None) },
        || format!("{detail} (slot{i})"),
        // SAFETY: the slot is dropped after its last frame completed, so no query is active.
        |d, p| unsafe { d.destroy_query_pool(p, None) },
    )
}
