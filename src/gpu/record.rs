//! Recording one frame's command buffer: reset the queries, move the targets to their
//! attachment layouts, clear and draw with dynamic rendering, copy the targets into the
//! host-visible readback buffers, with timestamps between the passes. It records only: the
//! renderer packs the uniforms before and submits after.

use ash::vk;

use super::barrier;
use super::frame::{FrameSlot, TIMESTAMPS};
use super::geometry::Geometry;
use super::layout::ObjectPush;
use super::trace::h;
use crate::error::{Result, VkContext};
use crate::shader_interface::{SET_FRAME, SET_MATERIAL};

/// One draw: the object's push constants, its material's index, and its mesh's triangles.
pub(crate) struct DrawCall {
    pub(crate) push: ObjectPush,
    pub material: usize,
    pub(crate) geometry: Geometry,
}

/// Everything a frame's commands name.
pub(crate) struct FrameCommands<'a> {
    pub(crate) slot: &'a FrameSlot,
    pub(crate) slot_index: usize,
    pub(crate) pipeline: vk::Pipeline,
    /// The pipeline's shader variant, for the trace.
    pub(crate) variant: &'a str,
    pub layout: vk::PipelineLayout,
    pub vertices: vk::Buffer,
    /// Null when every draw is a corner list (flat shading).
    pub(crate) indices: vk::Buffer,
    pub draws: &'a [DrawCall],
    pub background: [f32; 4],
    pub width: u32,
    pub height: u32,
    /// Bytes per texel of the color target (4, or 16 for float targets).
    pub(crate) texel: u64,
    /// For the trace: the uniform bytes written (frame block, materials, material stride).
    pub(crate) uniform_bytes: (usize, usize, u64),
    /// Copy the targets into the readback buffers. Without, the color target is only handed
    /// on in TRANSFER_SRC_OPTIMAL for a window's blit (present.rs): a frame only shown.
    pub(crate) read_back: bool,
}

impl FrameCommands<'_> {
    fn extent(&self) -> vk::Extent2D {
        vk::Extent2D {
            width: self.width,
            height: self.height,
        }
    }
}

/// Record the whole frame into the slot's command buffer (reset first).
///
/// # Safety
/// The slot's command buffer must not be in use by the device (its fence has signalled).
pub(crate) unsafe fn record_frame(dev: &super::dispatch::Device, f: &FrameCommands) -> Result<()> {
    let (s, cb) = (f.slot, f.slot.cmd.raw());
    let (frame_bytes, materials, stride) = f.uniform_bytes;
    super::trace::trace!(
        "  record {} (frame, slot {}): write uniforms ({frame_bytes} + {materials} x {stride} bytes)",
        h(cb),
        f.slot_index
    );
    // SAFETY: the caller's contract: the slot's command buffer is not in use by the device, so
    // it may be reset and recorded; every handle recorded belongs to the slot or the renderer
    // and outlives the frame's submission.
    unsafe {
        dev.reset_command_buffer(cb, vk::CommandBufferResetFlags::empty())
            .ctx("vkResetCommandBuffer")?;
        dev.begin_command_buffer(
            cb,
            &vk::CommandBufferBeginInfo::default()
                .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
        )
        .ctx("vkBeginCommandBuffer (frame)")?;
        if let Some(pool) = s.timestamp_pool() {
            super::trace::trace!("    reset query pools");
            dev.cmd_reset_query_pool(cb, pool, 0, TIMESTAMPS);
        }
        if let Some(pool) = s.statistics_pool() {
            dev.cmd_reset_query_pool(cb, pool, 0, 1);
        }
        to_attachments(dev, s);
        timestamp(dev, s, vk::PipelineStageFlags2::TOP_OF_PIPE, 0);
        begin_rendering(dev, f);
        draw(dev, f);
        if let Some(pool) = s.statistics_pool() {
            dev.cmd_end_query(cb, pool, 0);
        }
        super::trace::trace!("    end rendering");
        dev.cmd_end_rendering(cb);
        timestamp(dev, s, vk::PipelineStageFlags2::ALL_COMMANDS, 1);
        if !f.read_back {
            hand_on(dev, cb, &s.color);
        } else {
            record_readback(
                dev,
                cb,
                &s.color,
                barrier::COLOR_WRITE,
                s.readback.raw,
                (s.row_pitch / f.texel) as u32,
            );
        }
        if let (Some(depth_buf), true) = (&s.depth_readback, f.read_back) {
            record_readback(
                dev,
                cb,
                &s.depth,
                barrier::DEPTH_WRITE,
                depth_buf.raw,
                f.width,
            );
        }
        timestamp(dev, s, vk::PipelineStageFlags2::ALL_COMMANDS, 2);
        dev.end_command_buffer(cb)
            .ctx("vkEndCommandBuffer (frame)")?;
    }
    Ok(())
}

/// Timestamp `index` after `stage`, where the device has timestamps.
unsafe fn timestamp(
    dev: &super::dispatch::Device,
    s: &FrameSlot,
    stage: vk::PipelineStageFlags2,
    index: u32,
) {
    let Some(pool) = s.timestamp_pool() else {
        return;
    };
    if index == 0 {
        super::trace::trace!("    write timestamp 0 (TOP_OF_PIPE)");
    }
    // SAFETY: the caller's contract: the command buffer is recording; the pool has this index and
    // was reset at the frame's start.
    unsafe { dev.cmd_write_timestamp2(s.cmd.raw(), stage, pool, index) };
}

/// Targets start UNDEFINED every frame: their old contents are cleared anyway. The source scopes
/// order this frame after the previous frame's copy (color) and depth writes.
unsafe fn to_attachments(dev: &super::dispatch::Device, s: &FrameSlot) {
    let previous_copy = barrier::Access {
        access: vk::AccessFlags2::NONE,
        layout: vk::ImageLayout::UNDEFINED,
        ..barrier::COPY_READ
    };
    // The previous frame's depth writes and (with depth readback) its copy.
    let previous_depth = barrier::Access {
        stage: barrier::DEPTH_WRITE.stage | vk::PipelineStageFlags2::COPY,
        layout: vk::ImageLayout::UNDEFINED,
        ..barrier::DEPTH_WRITE
    };
    let to_attachment = [
        barrier::image(
            s.color.raw,
            vk::ImageAspectFlags::COLOR,
            previous_copy,
            barrier::COLOR_WRITE,
        ),
        barrier::image(
            s.depth.raw,
            vk::ImageAspectFlags::DEPTH,
            previous_depth,
            barrier::DEPTH_TEST,
        ),
    ];
    // SAFETY: the caller's contract (the slot's command buffer is recording and not in use by the
    // device); every handle recorded belongs to the slot or the renderer and outlives the frame.
    unsafe {
        dev.cmd_pipeline_barrier2(
            s.cmd.raw(),
            &vk::DependencyInfo::default().image_memory_barriers(&to_attachment),
        )
    };
}

/// Begin dynamic rendering (clear color and depth), start the statistics query, set the
/// viewport and scissor to the whole target.
unsafe fn begin_rendering(dev: &super::dispatch::Device, f: &FrameCommands) {
    let (s, cb) = (f.slot, f.slot.cmd.raw());
    let store_depth = s.depth_readback.is_some();
    let color = [vk::RenderingAttachmentInfo::default()
        .image_view(s.color.view)
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue {
            color: vk::ClearColorValue {
                float32: f.background,
            },
        })];
    let depth = vk::RenderingAttachmentInfo::default()
        .image_view(s.depth.view)
        .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(if store_depth {
            vk::AttachmentStoreOp::STORE
        } else {
            vk::AttachmentStoreOp::DONT_CARE
        })
        .clear_value(vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: 1.0,
                stencil: 0,
            },
        });
    let whole = vk::Rect2D {
        offset: vk::Offset2D::default(),
        extent: f.extent(),
    };
    let rendering = vk::RenderingInfo::default()
        .render_area(whole)
        .layer_count(1)
        .color_attachments(&color)
        .depth_attachment(&depth);
    super::trace::trace!(
        "    begin rendering {}x{}: color {} load CLEAR {:?} store STORE; depth {} load CLEAR 1.0 store {}",
        f.width,
        f.height,
        h(s.color.view),
        f.background,
        h(s.depth.view),
        if store_depth { "STORE" } else { "DONT_CARE" }
    );
    let viewport = vk::Viewport {
        x: 0.0,
        y: 0.0,
        width: f.width as f32,
        height: f.height as f32,
        min_depth: 0.0,
        max_depth: 1.0,
    };
    // SAFETY: the caller's contract (the slot's command buffer is recording and not in use by the
    // device); every handle recorded belongs to the slot or the renderer and outlives the frame.
    unsafe {
        dev.cmd_begin_rendering(cb, &rendering);
        if let Some(pool) = s.statistics_pool() {
            dev.cmd_begin_query(cb, pool, 0, vk::QueryControlFlags::empty());
        }
        super::trace::trace!(
            "    set viewport 0,0 {}x{} depth 0..1, scissor the same",
            f.width,
            f.height
        );
        dev.cmd_set_viewport(cb, 0, &[viewport]);
        dev.cmd_set_scissor(cb, 0, &[whole]);
    }
}

/// Bind the pipeline, the vertex buffer and the frame's set once, then per draw the material's
/// set and the object's push constants.
unsafe fn draw(dev: &super::dispatch::Device, f: &FrameCommands) {
    if f.draws.is_empty() {
        return;
    }
    let (s, cb) = (f.slot, f.slot.cmd.raw());
    let graphics = vk::PipelineBindPoint::GRAPHICS;
    super::trace::trace!("    bind Pipeline {} ({})", h(f.pipeline), f.variant);
    // SAFETY: the caller's contract (the slot's command buffer is recording and not in use by the
    // device); every handle recorded belongs to the slot or the renderer and outlives the frame.
    unsafe {
        dev.cmd_bind_pipeline(cb, graphics, f.pipeline);
        dev.cmd_bind_descriptor_sets(cb, graphics, f.layout, SET_FRAME, &[s.frame_set], &[]);
        super::trace::trace!(
            "    bind vertex buffer {}; bind DescriptorSet {} at set 0 (frame)",
            h(f.vertices),
            h(s.frame_set)
        );
        dev.cmd_bind_vertex_buffers(cb, 0, &[f.vertices], &[0]);
        if f.indices != vk::Buffer::null() {
            super::trace::trace!("    bind index buffer {} (uint32)", h(f.indices));
            dev.cmd_bind_index_buffer(cb, f.indices, 0, vk::IndexType::UINT32);
        }
        for DrawCall {
            push,
            material,
            geometry,
        } in f.draws
        {
            let set = s.material_sets[*material];
            super::trace::trace!(
                "    bind DescriptorSet {} at set 1 (material {material})",
                h(set)
            );
            dev.cmd_bind_descriptor_sets(cb, graphics, f.layout, SET_MATERIAL, &[set], &[]);
            super::trace::trace!(
                "    push constants: {} bytes (model, normal matrix)",
                size_of::<ObjectPush>()
            );
            dev.cmd_push_constants(
                cb,
                f.layout,
                vk::ShaderStageFlags::VERTEX,
                0,
                bytemuck::bytes_of(push),
            );
            match *geometry {
                Geometry::Indexed {
                    first_index,
                    index_count,
                    vertex_offset,
                } => {
                    super::trace::trace!(
                        "    draw indexed: {index_count} indices from {first_index}, vertex offset {vertex_offset}"
                    );
                    dev.cmd_draw_indexed(cb, index_count, 1, first_index, vertex_offset, 0);
                }
                Geometry::Corners {
                    first_vertex,
                    vertex_count,
                } => {
                    super::trace::trace!("    draw {vertex_count} vertices from {first_vertex}");
                    dev.cmd_draw(cb, vertex_count, 1, first_vertex, 0);
                }
            }
        }
    }
}

/// A frame only shown: its color target moved to TRANSFER_SRC_OPTIMAL after the rendering's
/// writes, with the COPY stage as the barrier's destination, as the readback's copy leaves it
/// (the window's blit and the next frame's barrier both chain from there).
unsafe fn hand_on(
    dev: &super::dispatch::Device,
    cb: vk::CommandBuffer,
    image: &super::image::Image,
) {
    let to_src = [barrier::image(
        image.raw,
        image.aspect,
        barrier::COLOR_WRITE,
        barrier::COPY_READ,
    )];
    super::trace::trace!(
        "    Image {} to TRANSFER_SRC (shown, not read back: {})",
        h(image.raw),
        image.name
    );
    // SAFETY: the caller's contract (the slot's command buffer is recording and not in use by the
    // device); the image is the slot's color target.
    unsafe {
        dev.cmd_pipeline_barrier2(
            cb,
            &vk::DependencyInfo::default().image_memory_barriers(&to_src),
        )
    };
}

/// Record the copy of a whole target into a host-visible buffer: the target to TRANSFER_SRC after
/// the writes `written` names, the copy, then the buffer made visible to the host.
unsafe fn record_readback(
    dev: &super::dispatch::Device,
    cb: vk::CommandBuffer,
    image: &super::image::Image,
    written: barrier::Access,
    buffer: vk::Buffer,
    row_length: u32,
) {
    let to_copy = [barrier::image(
        image.raw,
        image.aspect,
        written,
        barrier::COPY_READ,
    )];
    let (width, height) = (image.extent.width, image.extent.height);
    let region = vk::BufferImageCopy::default()
        .buffer_row_length(row_length)
        .buffer_image_height(height)
        .image_subresource(
            vk::ImageSubresourceLayers::default()
                .aspect_mask(image.aspect)
                .layer_count(1),
        )
        .image_extent(vk::Extent3D {
            width,
            height,
            depth: 1,
        });
    let to_host = [barrier::buffer(
        buffer,
        barrier::COPY_WRITE,
        barrier::HOST_READ,
    )];
    super::trace::trace!(
        "    copy Image {} {} -> Buffer {}: {width}x{height}, row length {row_length} texels ({})",
        h(image.raw),
        format!("{:?}", image.aspect).to_lowercase(),
        h(buffer),
        image.name
    );
    // SAFETY: the caller's contract (the slot's command buffer is recording and not in use by the
    // device); every handle recorded belongs to the slot or the renderer and outlives the frame.
    unsafe {
        dev.cmd_pipeline_barrier2(
            cb,
            &vk::DependencyInfo::default().image_memory_barriers(&to_copy),
        );
        dev.cmd_copy_image_to_buffer(
            cb,
            image.raw,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            buffer,
            &[region],
        );
        dev.cmd_pipeline_barrier2(
            cb,
            &vk::DependencyInfo::default().buffer_memory_barriers(&to_host),
        );
    }
}

/// Each draw of `frame`: its push constants, material, and where its mesh lies in `buffers`.
pub(crate) fn draw_calls(
    buffers: &super::geometry::MeshBuffers,
    frame: &crate::scene::Prepared,
) -> Result<Vec<DrawCall>> {
    frame
        .draws
        .iter()
        .map(|d| {
            let geometry = buffers.find(&d.mesh).ok_or_else(|| {
                crate::error::Error::runtime(
                    "internal: a frame drew a mesh that was not uploaded when the renderer was made",
                )
            })?;
            Ok(DrawCall {
                push: super::uniforms::object_push(d),
                material: d.material,
                geometry,
            })
        })
        .collect()
}
