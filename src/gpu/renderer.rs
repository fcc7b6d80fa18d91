//! The GPU backend: uploads a prepared scene's meshes once, then records, submits and reads back
//! frames. `submit` and `collect` are separate so several frame slots can be in flight.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::barrier;
use super::buffer::{Buffer, BufferDesc};
use super::device::{COLOR_FORMAT, Context, HDR_COLOR_FORMAT};
use super::frame::{FrameSlot, SlotDesc, TIMESTAMPS};
use super::layout::{self, FrameUniforms, MaterialUniforms, ObjectPush};
use super::pipeline::{Pipelines, Variant};
use super::trace::h;
use crate::error::{Error, Result, VkContext};
use crate::model::lighting::{Environment, LightParams};
use crate::pixels::Rgba8;
use crate::scene::{LightKind, Mesh, Prepared, Vertex};

pub use super::submit::FENCE_TIMEOUT;

pub struct RenderDesc {
    pub width: u32,
    pub height: u32,
    /// Frames that may be in flight at once.
    pub slots: usize,
    /// Also read back the depth buffer of each frame.
    pub depth: bool,
    /// Render unclamped lighting into a float (R32G32B32A32) target (EXR frame dumps).
    pub hdr: bool,
}

impl RenderDesc {
    /// One frame at a time of the scene's image size, 8-bit, no depth readback.
    pub fn single(scene: &crate::scene::Scene) -> RenderDesc {
        RenderDesc {
            width: scene.image.width,
            height: scene.image.height,
            slots: 1,
            depth: false,
            hdr: false,
        }
    }
}

/// GPU time of one frame from timestamp queries, in nanoseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GpuTimes {
    /// Clear and draw.
    pub render_ns: f64,
    /// Copy of the color target into the readback buffer.
    pub copy_ns: f64,
}

impl GpuTimes {
    pub fn total_ns(&self) -> f64 {
        self.render_ns + self.copy_ns
    }
}

/// The device's pipeline statistics for one frame's draws.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct PipelineStats {
    pub vertex_invocations: u64,
    /// Primitives that reached the clipping stage.
    pub clipping_invocations: u64,
    /// Primitives the clipping stage emitted.
    pub clipping_primitives: u64,
    pub fragment_invocations: u64,
}

pub struct FrameOutput {
    pub image: Rgba8,
    pub stats: Option<PipelineStats>,
    /// Window-space depth per pixel, row 0 at the top (with `RenderDesc::depth`).
    pub depth: Option<Vec<f32>>,
    /// Unclamped linear RGBA per pixel (with `RenderDesc::hdr`); `image` is then its clamped
    /// 8-bit conversion.
    pub hdr: Option<Vec<f32>>,
    pub gpu: Option<GpuTimes>,
}

struct MeshRange {
    mesh: Arc<Mesh>,
    first: u32,
    count: u32,
}

pub struct Renderer {
    ctx: Arc<Context>,
    pipelines: Pipelines,
    command_pool: vk::CommandPool,
    descriptor_pool: vk::DescriptorPool,
    vertices: Buffer,
    meshes: Vec<MeshRange>,
    slots: Vec<FrameSlot>,
    material_stride: u64,
    materials: usize,
    width: u32,
    height: u32,
    hdr: bool,
}

impl Renderer {
    pub fn new(ctx: Arc<Context>, prepared: &Prepared, desc: &RenderDesc) -> Result<Renderer> {
        let align = ctx.limits().min_uniform_buffer_offset_alignment.max(1);
        let mut r = Renderer {
            pipelines: Pipelines::new(&ctx)?,
            command_pool: vk::CommandPool::null(),
            descriptor_pool: vk::DescriptorPool::null(),
            vertices: Buffer::null(),
            meshes: Vec::new(),
            slots: Vec::new(),
            material_stride: (size_of::<MaterialUniforms>() as u64).div_ceil(align) * align,
            materials: 0,
            width: 0,
            height: 0,
            hdr: false,
            ctx,
        };
        // From here on, an error drops `r`, and Drop destroys whatever was created.
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(r.ctx.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        r.command_pool = r.ctx.create(
            "CommandPool",
            "vkCreateCommandPool",
            |d| unsafe { d.create_command_pool(&info, None) },
            || format!("(queue family {}, resettable buffers)", r.ctx.queue_family),
        )?;
        r.load(prepared, desc)?;
        Ok(r)
    }

    /// Replace the scene: upload its meshes and make frame slots for its size and materials.
    /// Pipelines stay (and with them the driver's compiled shaders), so one renderer can draw
    /// many scenes, as the conformance runner does.
    pub fn load(&mut self, prepared: &Prepared, desc: &RenderDesc) -> Result<()> {
        let max = self.ctx.limits().max_image_dimension2_d;
        for (key, v) in [("image.width", desc.width), ("image.height", desc.height)] {
            if v == 0 || v > max {
                return Err(Error::input(format!(
                    "{key} = {v}: this device ({}) supports 1..={max} (maxImageDimension2D)",
                    self.ctx.device_name()
                )));
            }
        }
        self.release_scene();
        let materials = prepared.materials.len().max(1);
        let slots = desc.slots.max(1);
        self.materials = materials;
        self.width = desc.width;
        self.height = desc.height;
        self.hdr = desc.hdr;
        self.upload_meshes(prepared)?;
        let sets = (slots * (1 + materials)) as u32;
        let sizes = [vk::DescriptorPoolSize::default()
            .ty(vk::DescriptorType::UNIFORM_BUFFER)
            .descriptor_count(sets)];
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(sets)
            .pool_sizes(&sizes);
        self.descriptor_pool = self.ctx.create(
            "DescriptorPool",
            "vkCreateDescriptorPool",
            |d| unsafe { d.create_descriptor_pool(&info, None) },
            || format!("({sets} sets, {sets} uniform buffers)"),
        )?;
        for index in 0..slots {
            let slot = FrameSlot::new(
                &self.ctx,
                &SlotDesc {
                    index,
                    width: desc.width,
                    height: desc.height,
                    materials,
                    material_stride: self.material_stride,
                    depth: desc.depth,
                    color_format: if desc.hdr {
                        HDR_COLOR_FORMAT
                    } else {
                        COLOR_FORMAT
                    },
                    command_pool: self.command_pool,
                    descriptor_pool: self.descriptor_pool,
                    frame_set_layout: self.pipelines.frame_set_layout,
                    material_set_layout: self.pipelines.material_set_layout,
                },
            )?;
            self.slots.push(slot);
        }
        Ok(())
    }

    /// Destroy the scene's objects (slots, descriptor pool, vertex buffer), waiting for frames
    /// still in flight first.
    fn release_scene(&mut self) {
        let ctx = self.ctx.clone();
        let fences: Vec<vk::Fence> = self
            .slots
            .iter()
            .filter(|s| s.in_flight)
            .map(|s| s.fence)
            .collect();
        if !fences.is_empty() {
            let _ = unsafe {
                ctx.device
                    .wait_for_fences(&fences, true, FENCE_TIMEOUT.as_nanos() as u64)
            };
        }
        for mut s in std::mem::take(&mut self.slots) {
            s.destroy(&ctx, self.command_pool);
        }
        ctx.destroy(
            "DescriptorPool",
            &mut self.descriptor_pool,
            "(and its sets)",
            |d, p| unsafe { d.destroy_descriptor_pool(p, None) },
        );
        self.vertices.destroy(&ctx);
        self.vertices = Buffer::null();
        self.meshes.clear();
    }

    pub fn context(&self) -> &Arc<Context> {
        &self.ctx
    }

    pub fn slot_count(&self) -> usize {
        self.slots.len()
    }

    /// Copy every distinct mesh into one device-local vertex buffer through a staging buffer.
    fn upload_meshes(&mut self, prepared: &Prepared) -> Result<()> {
        let mut data: Vec<Vertex> = Vec::new();
        for draw in &prepared.draws {
            if self.meshes.iter().any(|m| Arc::ptr_eq(&m.mesh, &draw.mesh)) {
                continue;
            }
            let first = data.len();
            data.extend_from_slice(&draw.mesh.vertices);
            let count = data.len() - first;
            if data.len() > u32::MAX as usize {
                return Err(Error::input("the scene has more than 2^32 vertices"));
            }
            self.meshes.push(MeshRange {
                mesh: draw.mesh.clone(),
                first: first as u32,
                count: count as u32,
            });
        }
        if data.is_empty() {
            return Ok(());
        }
        let bytes: &[u8] = bytemuck::cast_slice(&data);
        let size = bytes.len() as u64;
        self.vertices = Buffer::new(
            &self.ctx,
            &BufferDesc {
                name: "vertex buffer",
                size,
                usage: vk::BufferUsageFlags::VERTEX_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
                location: MemoryLocation::GpuOnly,
            },
        )?;
        let mut staging = Buffer::new(
            &self.ctx,
            &BufferDesc {
                name: "vertex staging",
                size,
                usage: vk::BufferUsageFlags::TRANSFER_SRC,
                location: MemoryLocation::CpuToGpu,
            },
        )?;
        let result = (|| {
            staging.mapped_mut().copy_from_slice(bytes);
            staging.flush(&self.ctx)?;
            self.ctx
                .one_time_commands(self.command_pool, "vertex upload", |dev, cb| unsafe {
                    crate::trace!(
                        "    copy Buffer {} -> Buffer {}: {size} bytes",
                        h(staging.raw),
                        h(self.vertices.raw)
                    );
                    dev.cmd_copy_buffer(
                        cb,
                        staging.raw,
                        self.vertices.raw,
                        &[vk::BufferCopy {
                            src_offset: 0,
                            dst_offset: 0,
                            size,
                        }],
                    );
                    let b = [barrier::buffer(
                        self.vertices.raw,
                        barrier::COPY_WRITE,
                        barrier::VERTEX_INPUT,
                    )];
                    dev.cmd_pipeline_barrier2(
                        cb,
                        &vk::DependencyInfo::default().buffer_memory_barriers(&b),
                    );
                })
        })();
        staging.destroy(&self.ctx);
        result
    }

    /// Render one frame in slot 0 and read it back.
    pub fn render(&mut self, frame: &Prepared) -> Result<FrameOutput> {
        self.submit(0, frame)?;
        self.collect(0)
    }

    /// Write the frame's uniforms, record its commands and submit them in `slot`.
    /// A slot still in flight is collected (waited for) by the caller first.
    pub fn submit(&mut self, slot: usize, frame: &Prepared) -> Result<()> {
        if self.slots[slot].in_flight {
            return Err(Error::runtime(format!(
                "internal: frame slot {slot} submitted twice without collect"
            )));
        }
        if frame.materials.len() > self.materials {
            return Err(Error::runtime(
                "internal: the frame has more materials than the renderer was built for",
            ));
        }
        let variant = Variant::new(
            frame.scene.lighting.shading,
            frame.scene.lighting.interpolation,
            self.hdr,
        );
        let pipeline = self.pipelines.get(&self.ctx, variant)?;
        let mut draws = Vec::with_capacity(frame.draws.len());
        for d in &frame.draws {
            let range = self.meshes.iter().find(|m| Arc::ptr_eq(&m.mesh, &d.mesh)).ok_or_else(|| {
                Error::runtime("internal: a frame drew a mesh that was not uploaded when the renderer was made")
            })?;
            let n = d.normal_matrix;
            let push = ObjectPush {
                model: d.model.to_cols_array_2d(),
                normal_matrix: [
                    n.x_axis.extend(0.0).to_array(),
                    n.y_axis.extend(0.0).to_array(),
                    n.z_axis.extend(0.0).to_array(),
                ],
            };
            draws.push((push, d.material, range.first, range.count));
        }

        let s = &mut self.slots[slot];
        let uniforms = frame_uniforms(frame, self.width, self.height);
        s.frame_ubo
            .mapped_mut()
            .copy_from_slice(bytemuck::bytes_of(&uniforms));
        s.frame_ubo.flush(&self.ctx)?;
        let stride = self.material_stride as usize;
        let mats = s.material_ubo.mapped_mut();
        for (i, m) in frame.materials.iter().enumerate() {
            let u = material_uniforms(m);
            mats[i * stride..i * stride + size_of::<MaterialUniforms>()]
                .copy_from_slice(bytemuck::bytes_of(&u));
        }
        s.material_ubo.flush(&self.ctx)?;

        let dev = &self.ctx.device;
        let cb = s.cmd;
        let bg = frame.scene.image.background;
        let extent = vk::Extent2D {
            width: self.width,
            height: self.height,
        };
        unsafe {
            crate::trace!(
                "  record {} (frame, slot {slot}): write uniforms ({} + {} x {} bytes)",
                h(cb),
                size_of::<FrameUniforms>(),
                frame.materials.len(),
                self.material_stride
            );
            dev.reset_command_buffer(cb, vk::CommandBufferResetFlags::empty())
                .ctx("vkResetCommandBuffer")?;
            dev.begin_command_buffer(
                cb,
                &vk::CommandBufferBeginInfo::default()
                    .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )
            .ctx("vkBeginCommandBuffer (frame)")?;
            if s.timestamps != vk::QueryPool::null() {
                crate::trace!("    reset query pools");
                dev.cmd_reset_query_pool(cb, s.timestamps, 0, TIMESTAMPS);
            }
            if s.statistics != vk::QueryPool::null() {
                dev.cmd_reset_query_pool(cb, s.statistics, 0, 1);
            }
            // Targets start UNDEFINED every frame: their old contents are cleared anyway. The source
            // scopes order this frame after the previous frame's copy (color) and depth writes.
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
            dev.cmd_pipeline_barrier2(
                cb,
                &vk::DependencyInfo::default().image_memory_barriers(&to_attachment),
            );
            if s.timestamps != vk::QueryPool::null() {
                crate::trace!("    write timestamp 0 (TOP_OF_PIPE)");
                dev.cmd_write_timestamp2(cb, vk::PipelineStageFlags2::TOP_OF_PIPE, s.timestamps, 0);
            }
            let color = [vk::RenderingAttachmentInfo::default()
                .image_view(s.color.view)
                .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                .clear_value(vk::ClearValue {
                    color: vk::ClearColorValue { float32: bg },
                })];
            let depth = vk::RenderingAttachmentInfo::default()
                .image_view(s.depth.view)
                .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(if s.depth_readback.is_some() {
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
            let rendering = vk::RenderingInfo::default()
                .render_area(vk::Rect2D {
                    offset: vk::Offset2D::default(),
                    extent,
                })
                .layer_count(1)
                .color_attachments(&color)
                .depth_attachment(&depth);
            crate::trace!(
                "    begin rendering {}x{}: color {} load CLEAR {:?} store STORE; depth {} load CLEAR 1.0 store {}",
                self.width,
                self.height,
                h(s.color.view),
                bg,
                h(s.depth.view),
                if s.depth_readback.is_some() {
                    "STORE"
                } else {
                    "DONT_CARE"
                }
            );
            dev.cmd_begin_rendering(cb, &rendering);
            if s.statistics != vk::QueryPool::null() {
                dev.cmd_begin_query(cb, s.statistics, 0, vk::QueryControlFlags::empty());
            }
            let viewport = vk::Viewport {
                x: 0.0,
                y: 0.0,
                width: self.width as f32,
                height: self.height as f32,
                min_depth: 0.0,
                max_depth: 1.0,
            };
            crate::trace!(
                "    set viewport 0,0 {}x{} depth 0..1, scissor the same",
                self.width,
                self.height
            );
            dev.cmd_set_viewport(cb, 0, &[viewport]);
            dev.cmd_set_scissor(
                cb,
                0,
                &[vk::Rect2D {
                    offset: vk::Offset2D::default(),
                    extent,
                }],
            );
            if !draws.is_empty() {
                crate::trace!(
                    "    bind Pipeline {} ({})",
                    h(pipeline),
                    variant.shader_name()
                );
                dev.cmd_bind_pipeline(cb, vk::PipelineBindPoint::GRAPHICS, pipeline);
                dev.cmd_bind_descriptor_sets(
                    cb,
                    vk::PipelineBindPoint::GRAPHICS,
                    self.pipelines.layout,
                    0,
                    &[s.frame_set],
                    &[],
                );
                crate::trace!(
                    "    bind vertex buffer {}; bind DescriptorSet {} at set 0 (frame)",
                    h(self.vertices.raw),
                    h(s.frame_set)
                );
                dev.cmd_bind_vertex_buffers(cb, 0, &[self.vertices.raw], &[0]);
                for (push, material, first, count) in &draws {
                    crate::trace!(
                        "    bind DescriptorSet {} at set 1 (material {material})",
                        h(s.material_sets[*material])
                    );
                    dev.cmd_bind_descriptor_sets(
                        cb,
                        vk::PipelineBindPoint::GRAPHICS,
                        self.pipelines.layout,
                        1,
                        &[s.material_sets[*material]],
                        &[],
                    );
                    crate::trace!(
                        "    push constants: {} bytes (model, normal matrix)",
                        size_of::<ObjectPush>()
                    );
                    dev.cmd_push_constants(
                        cb,
                        self.pipelines.layout,
                        vk::ShaderStageFlags::VERTEX,
                        0,
                        bytemuck::bytes_of(push),
                    );
                    crate::trace!("    draw {count} vertices from {first}");
                    dev.cmd_draw(cb, *count, 1, *first, 0);
                }
            }
            if s.statistics != vk::QueryPool::null() {
                dev.cmd_end_query(cb, s.statistics, 0);
            }
            crate::trace!("    end rendering");
            dev.cmd_end_rendering(cb);
            if s.timestamps != vk::QueryPool::null() {
                dev.cmd_write_timestamp2(
                    cb,
                    vk::PipelineStageFlags2::ALL_COMMANDS,
                    s.timestamps,
                    1,
                );
            }
            let texel = if self.hdr { 16 } else { 4 };
            record_readback(
                dev,
                cb,
                &s.color,
                barrier::COLOR_WRITE,
                s.readback.raw,
                (s.row_pitch / texel) as u32,
            );
            if let Some(depth_buf) = &s.depth_readback {
                record_readback(
                    dev,
                    cb,
                    &s.depth,
                    barrier::DEPTH_WRITE,
                    depth_buf.raw,
                    self.width,
                );
            }
            if s.timestamps != vk::QueryPool::null() {
                dev.cmd_write_timestamp2(
                    cb,
                    vk::PipelineStageFlags2::ALL_COMMANDS,
                    s.timestamps,
                    2,
                );
            }
            dev.end_command_buffer(cb)
                .ctx("vkEndCommandBuffer (frame)")?;
            let cbs = [vk::CommandBufferSubmitInfo::default().command_buffer(cb)];
            let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cbs)];
            crate::trace!("  end; submit {} signalling fence {}", h(cb), h(s.fence));
            super::fault::point("queue_submit2")
                .and_then(|_| dev.queue_submit2(self.ctx.queue, &submit, s.fence))
                .ctx("vkQueueSubmit2 (frame)")?;
        }
        s.in_flight = true;
        Ok(())
    }

    /// Wait for the frame in `slot` and read its pixels and timestamps.
    pub fn collect(&mut self, slot: usize) -> Result<FrameOutput> {
        let s = &mut self.slots[slot];
        if !s.in_flight {
            return Err(Error::runtime(format!(
                "internal: frame slot {slot} collected without a submit"
            )));
        }
        let dev = &self.ctx.device;
        crate::trace!(
            "wait Fence {} (timeout {} s)",
            h(s.fence),
            FENCE_TIMEOUT.as_secs()
        );
        self.ctx.wait_fence(s.fence, "frame")?;
        s.in_flight = false;
        crate::trace!(
            "reset Fence {}; read back {} rows of {} bytes (pitch {})",
            h(s.fence),
            self.height,
            self.width as usize * if self.hdr { 16 } else { 4 },
            s.row_pitch
        );
        unsafe { dev.reset_fences(&[s.fence]) }.ctx("vkResetFences")?;
        s.readback.invalidate(&self.ctx)?;
        let (w, h) = (self.width as usize, self.height as usize);
        let pitch = s.row_pitch as usize;
        let src = s.readback.mapped();
        let texel = if self.hdr { 16 } else { 4 };
        let mut bytes = Vec::with_capacity(w * h * texel);
        for row in 0..h {
            bytes.extend_from_slice(&src[row * pitch..row * pitch + w * texel]);
        }
        let (pixels, hdr) = if self.hdr {
            let floats: Vec<f32> = bytemuck::pod_collect_to_vec(&bytes);
            (
                floats.iter().map(|&x| crate::pixels::unorm8(x)).collect(),
                Some(floats),
            )
        } else {
            (bytes, None)
        };
        let gpu = if s.timestamps != vk::QueryPool::null() {
            let mut ts = [0u64; TIMESTAMPS as usize];
            unsafe {
                dev.get_query_pool_results(s.timestamps, 0, &mut ts, vk::QueryResultFlags::TYPE_64)
            }
            .ctx("vkGetQueryPoolResults (timestamps)")?;
            let period = self.ctx.limits().timestamp_period as f64;
            let ns = |a: u64, b: u64| b.wrapping_sub(a) as f64 * period;
            Some(GpuTimes {
                render_ns: ns(ts[0], ts[1]),
                copy_ns: ns(ts[1], ts[2]),
            })
        } else {
            None
        };
        let depth = match &s.depth_readback {
            Some(b) => {
                b.invalidate(&self.ctx)?;
                Some(bytemuck::pod_collect_to_vec::<u8, f32>(b.mapped()))
            }
            None => None,
        };
        let stats = if s.statistics != vk::QueryPool::null() {
            // One query holding four counters: the element type is the whole query's result.
            let mut q = [[0u64; 4]; 1];
            unsafe {
                dev.get_query_pool_results(s.statistics, 0, &mut q, vk::QueryResultFlags::TYPE_64)
            }
            .ctx("vkGetQueryPoolResults (pipeline statistics)")?;
            let v = q[0];
            Some(PipelineStats {
                vertex_invocations: v[0],
                clipping_invocations: v[1],
                clipping_primitives: v[2],
                fragment_invocations: v[3],
            })
        } else {
            None
        };
        Ok(FrameOutput {
            depth,
            hdr,
            stats,
            image: Rgba8 {
                width: self.width,
                height: self.height,
                pixels,
            },
            gpu,
        })
    }
}

/// Record the copy of a whole target into a host-visible buffer: the target to TRANSFER_SRC after
/// the writes `written` names, the copy, then the buffer made visible to the host.
unsafe fn record_readback(
    dev: &ash::Device,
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
    crate::trace!(
        "    copy Image {} {} -> Buffer {}: {width}x{height}, row length {row_length} texels ({})",
        h(image.raw),
        format!("{:?}", image.aspect).to_lowercase(),
        h(buffer),
        image.name
    );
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

/// The per-frame uniform block for a prepared scene.
pub fn frame_uniforms(frame: &Prepared, width: u32, height: u32) -> FrameUniforms {
    let s = &frame.scene;
    let env = Environment::from_scene(s);
    let mut lights = [layout::Light::default(); layout::MAX_LIGHTS];
    for (dst, l) in lights.iter_mut().zip(&env.lights) {
        *dst = light_uniforms(l);
    }
    FrameUniforms {
        view: s.camera.view().to_cols_array_2d(),
        projection: s
            .camera
            .projection(width as f32 / height as f32)
            .to_cols_array_2d(),
        eye: env.eye.extend(1.0).to_array(),
        viewer_axis: env.viewer_axis.extend(0.0).to_array(),
        global_ambient: s.lighting.global_ambient,
        light_count: env.lights.len() as i32,
        local_viewer: env.local_viewer as i32,
        two_sided: env.two_sided as i32,
        _pad0: 0,
        lights,
    }
}

fn light_uniforms(l: &LightParams) -> layout::Light {
    layout::Light {
        position: l.position.extend(1.0).to_array(),
        direction: l.direction.extend(0.0).to_array(),
        ambient: l.ambient.extend(1.0).to_array(),
        diffuse: l.diffuse.extend(1.0).to_array(),
        specular: l.specular.extend(1.0).to_array(),
        attenuation: l.attenuation.extend(0.0).to_array(),
        spot_cos_cutoff: l.spot_cos_cutoff,
        spot_exponent: l.spot_exponent,
        kind: match l.kind {
            LightKind::Directional => layout::LIGHT_DIRECTIONAL,
            LightKind::Point => layout::LIGHT_POINT,
            LightKind::Spot => layout::LIGHT_SPOT,
        },
        _pad0: 0,
    }
}

fn material_uniforms(m: &crate::scene::Material) -> MaterialUniforms {
    MaterialUniforms {
        ambient: m.ambient,
        diffuse: m.diffuse,
        specular: m.specular,
        emission: m.emission,
        shininess: m.shininess,
        ..Default::default()
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        self.release_scene();
        let ctx = self.ctx.clone();
        if !super::fault::misuse("leak") {
            ctx.destroy("CommandPool", &mut self.command_pool, "", |d, p| unsafe {
                d.destroy_command_pool(p, None)
            });
        }
        self.pipelines.destroy(&ctx);
    }
}
