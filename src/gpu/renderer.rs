//! The GPU backend's orchestration: uploads a prepared scene's meshes once (geometry.rs), then packs, records,
//! submits and reads back frames. `submit` and `collect` are separate so several frame slots can
//! be in flight. Packing (uniforms.rs), recording (record.rs) and reading back (readback.rs)
//! live in their own files; this one must not grow their details back.

use std::sync::Arc;

use ash::vk;

use super::device::{COLOR_FORMAT, Context, HDR_COLOR_FORMAT};
use super::frame::{FrameSlot, SlotDesc};
use super::function::LightingFunction;
use super::geometry::MeshBuffers;
use super::layout::{FrameUniforms, MaterialUniforms};
use super::owned::Owned;
use super::pipeline::{LightConfig, Pipelines, Variant};
use super::readback::read_frame;
pub use super::readback::{FrameOutput, GpuTimes, PipelineStats};
use super::record::{FrameCommands, draw_calls, record_frame};
use super::trace::h;
use crate::error::{Error, Result, VkContext};
use crate::scene::{Mesh, Prepared, Shading};

pub(crate) use super::submit::FENCE_TIMEOUT;

/// What a renderer is made for: the image's size.
#[derive(Clone, Copy, Debug)]
pub struct RenderDesc {
    /// The image's width in pixels.
    pub width: u32,
    /// The image's height in pixels.
    pub height: u32,
    /// Frames that may be in flight at once.
    pub slots: usize,
    /// Also read back the depth buffer of each frame.
    pub depth: bool,
    /// Render unclamped lighting into a float (R32G32B32A32) target (EXR frame dumps).
    pub hdr: bool,
    /// Draw with the generic pipelines (lights read from the uniforms) instead of pipelines
    /// specialized to the scene's light configuration: the same pixels, more shader work.
    pub generic: bool,
}

impl RenderDesc {
    /// One frame at a time of the scene's image size, 8-bit, no depth readback.
    pub(crate) fn single(scene: &crate::scene::Scene) -> RenderDesc {
        RenderDesc {
            width: scene.image.width,
            height: scene.image.height,
            slots: 1,
            depth: false,
            hdr: false,
            generic: false,
        }
    }
}

/// Fields drop in declaration order: the scene's objects (slots, descriptor pool, vertex
/// buffer), then the command pool, then the pipelines (`Drop` waits for frames in flight first).
pub struct Renderer {
    slots: Vec<FrameSlot>,
    descriptor_pool: Option<Owned<vk::DescriptorPool>>,
    /// The scene's distinct meshes, and their buffers as each kind of draw needs them (made
    /// on first use: a renderer drawing only Phong never makes the flat corners).
    meshes: Vec<Arc<Mesh>>,
    indexed: Option<MeshBuffers>,
    corners: Option<MeshBuffers>,
    command_pool: Owned<vk::CommandPool>,
    pipelines: Pipelines,
    ctx: Arc<Context>,
    material_stride: u64,
    materials: usize,
    width: u32,
    height: u32,
    hdr: bool,
    generic: bool,
    /// The meshes' host copies were let go of (`release_meshes`): `meshes` holds stand-ins.
    released: bool,
}

impl Renderer {
    /// A renderer of litmus's own lighting function.
    pub fn new(ctx: Arc<Context>, prepared: &Prepared, desc: &RenderDesc) -> Result<Renderer> {
        Renderer::with_function(ctx, prepared, desc, LightingFunction::builtin())
    }

    /// A renderer whose pipelines are compiled with `function` (a user's `--shader`, a mistake).
    pub(crate) fn with_function(
        ctx: Arc<Context>,
        prepared: &Prepared,
        desc: &RenderDesc,
        function: Arc<LightingFunction>,
    ) -> Result<Renderer> {
        let align = ctx.limits().min_uniform_buffer_offset_alignment.max(1);
        let pipelines = Pipelines::new(&ctx, function)?;
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(ctx.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        let command_pool = Owned::create(
            &ctx,
            "CommandPool",
            "vkCreateCommandPool",
            // SAFETY: the create info and everything it points to live until the call returns,
            // and the device outlives the object (its owner holds the Context).
            |d| unsafe { d.create_command_pool(&info, None) },
            || format!("(queue family {}, resettable buffers)", ctx.queue_family),
            // SAFETY: dropped after the renderer has waited for every frame in flight, so none of
            // the pool's command buffers is pending.
            |d, p| unsafe { d.destroy_command_pool(p, None) },
        )?;
        // From here on, an error drops `r`, which releases whatever was made.
        let mut r = Renderer {
            pipelines,
            command_pool,
            descriptor_pool: None,
            meshes: Vec::new(),
            indexed: None,
            corners: None,
            slots: Vec::new(),
            material_stride: (size_of::<MaterialUniforms>() as u64).div_ceil(align) * align,
            materials: 0,
            width: 0,
            height: 0,
            hdr: false,
            generic: false,
            released: false,
            ctx,
        };
        r.load(prepared, desc)?;
        Ok(r)
    }

    /// The lighting function the pipelines are compiled with.
    pub fn function(&self) -> &Arc<LightingFunction> {
        self.pipelines.function()
    }

    /// Draw later frames with `function` (its pipelines made on first use, the others kept;
    /// those of a user's function another user's replaces are destroyed, once no frame in
    /// flight uses them).
    pub(crate) fn set_function(&mut self, function: Arc<LightingFunction>) {
        if self.pipelines.replaces(&function) {
            self.wait_in_flight();
        }
        self.pipelines.set_function(function);
    }

    /// Wait for every frame still in flight.
    fn wait_in_flight(&self) {
        let fences: Vec<vk::Fence> = self
            .slots
            .iter()
            .filter(|s| s.in_flight)
            .map(|s| s.fence.raw())
            .collect();
        // An abandoned device's frame never finishes (Context::abandon).
        if !fences.is_empty() && !self.ctx.abandoned() {
            // SAFETY: the fences are live fences of this device, each submitted with the slot's
            // frame.
            let _ = unsafe {
                self.ctx
                    .device
                    .wait_for_fences(&fences, true, FENCE_TIMEOUT.as_nanos() as u64)
            };
        }
    }

    /// Replace the scene: upload its meshes and make frame slots for its size and materials.
    /// Pipelines stay (and with them the driver's compiled shaders), so one renderer can draw
    /// many scenes, as the conformance runner does.
    pub fn load(&mut self, prepared: &Prepared, desc: &RenderDesc) -> Result<()> {
        let p = &prepared.scene.provenance;
        for (axis, key, what, v, origin) in [
            (0, "image.width", "width", desc.width, &p.width),
            (1, "image.height", "height", desc.height, &p.height),
        ] {
            let (max, limit) = self.ctx.max_side(axis);
            if v == 0 || v > max {
                return Err(origin.error_about(
                    key,
                    what,
                    v,
                    &format!(
                        "this device ({}) supports 1..={max} ({limit})",
                        self.ctx.device_name()
                    ),
                ));
            }
        }
        self.release_scene();
        self.released = false;
        let materials = prepared.materials.len().max(1);
        let slots = desc.slots.max(1);
        self.materials = materials;
        self.width = desc.width;
        self.height = desc.height;
        self.hdr = desc.hdr;
        self.generic = desc.generic;
        for d in &prepared.draws {
            if !self.meshes.iter().any(|m| Arc::ptr_eq(m, &d.mesh)) {
                self.meshes.push(d.mesh.clone());
            }
        }
        self.mesh_buffers(prepared.scene.lighting.shading == Shading::Flat)?;
        let (pool, slots) = super::frame::frame_slots(
            &self.ctx,
            slots,
            SlotDesc {
                index: 0,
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
                command_pool: self.command_pool.raw(),
                descriptor_pool: vk::DescriptorPool::null(),
                frame_set_layout: self.pipelines.frame_set_layout(),
                material_set_layout: self.pipelines.material_set_layout(),
            },
        )?;
        self.descriptor_pool = Some(pool);
        self.slots = slots;
        Ok(())
    }

    /// Destroy the scene's objects (slots, descriptor pool, vertex buffer), waiting for frames
    /// still in flight first.
    fn release_scene(&mut self) {
        self.wait_in_flight();
        // Each slot releases its objects when dropped, in order.
        self.slots.clear();
        // Its sets go with it.
        self.descriptor_pool = None;
        self.indexed = None;
        self.corners = None;
        self.meshes.clear();
    }

    pub(crate) fn context(&self) -> &Arc<Context> {
        &self.ctx
    }

    /// Frames in flight.
    pub fn slot_count(&self) -> usize {
        self.slots.len()
    }

    /// The color target of `slot`, for a window to show once its frame is collected (it is
    /// then in TRANSFER_SRC_OPTIMAL; present.rs).
    #[cfg(feature = "view")]
    pub fn color_target(&self, slot: usize) -> super::present::Source {
        super::present::Source {
            image: self.slots[slot].color.raw,
            width: self.width,
            height: self.height,
        }
    }

    /// Show `image` (the renderer's size) in slot `slot`'s color target instead of its last
    /// frame (`color_target` then gives it): the viewer's difference of two frames. The
    /// frame in the slot must have been collected, and nothing may still be reading it.
    pub fn show(&mut self, slot: usize, image: &crate::pixels::Rgba8) -> Result<()> {
        if (image.width, image.height) != (self.width, self.height) || self.hdr {
            return Err(Error::runtime(format!(
                "internal: a {}x{} picture shown in a {}x{} target",
                image.width, image.height, self.width, self.height
            )));
        }
        let target = self.slots[slot].color.raw;
        super::upload::image_pixels(
            &self.ctx,
            self.command_pool.raw(),
            target,
            (self.width, self.height),
            &image.pixels,
            "picture shown",
        )
    }

    /// The meshes' buffers for flat shading (corners) or any other mode (indexed), uploaded
    /// the first time a frame needs them.
    fn mesh_buffers(&mut self, flat: bool) -> Result<&MeshBuffers> {
        let (ctx, pool) = (&self.ctx, self.command_pool.raw());
        let slot = if flat {
            &mut self.corners
        } else {
            &mut self.indexed
        };
        if slot.is_none() {
            if self.released {
                return Err(Error::runtime(
                    "internal: a frame in another shading mode after the meshes' host copies were released",
                ));
            }
            *slot = Some(MeshBuffers::upload(ctx, pool, &self.meshes, flat)?);
        }
        Ok(slot.as_ref().expect("just made"))
    }

    /// Let go of the meshes' host copies once the device has them (a 4M-triangle mesh is 92
    /// MiB of the process's peak, which comes in the draw): `prepared`'s draws and the buffers'
    /// ranges then name stand-ins, empty meshes the buffers know by, so later frames of
    /// `prepared` in the shading mode it was loaded for draw as before. Another mode's buffers,
    /// never uploaded, can no longer be (an error says so).
    pub(crate) fn release_meshes(&mut self, prepared: &mut Prepared) {
        let swaps: Vec<(Arc<Mesh>, Arc<Mesh>)> = self
            .meshes
            .iter()
            .map(|m| (m.clone(), Arc::new(Mesh::default())))
            .collect();
        let stand_in = |m: &Arc<Mesh>| {
            swaps
                .iter()
                .find(|(old, _)| Arc::ptr_eq(old, m))
                .map(|(_, new)| new.clone())
        };
        for d in &mut prepared.draws {
            if let Some(s) = stand_in(&d.mesh) {
                d.mesh = s;
            }
        }
        for b in [&mut self.indexed, &mut self.corners].into_iter().flatten() {
            b.rekey(&stand_in);
        }
        self.meshes = swaps.into_iter().map(|(_, new)| new).collect();
        self.released = true;
    }

    /// Render one frame in slot 0 and read it back.
    pub fn render(&mut self, frame: &Prepared) -> Result<FrameOutput> {
        self.submit(0, frame)?;
        self.collect(0)
    }

    /// Write the frame's uniforms, record its commands and submit them in `slot`.
    /// A slot still in flight is collected (waited for) by the caller first.
    pub(crate) fn submit(&mut self, slot: usize, frame: &Prepared) -> Result<()> {
        self.submit_frame(slot, frame, true)
    }

    /// As `submit`, for a frame only shown in a window: nothing is copied for the host, its
    /// color target is left for `color_target`'s blit; `finish` waits for it. Its pixels are
    /// the bytes `submit` then `collect` give for the same frame.
    #[cfg(feature = "view")]
    pub(crate) fn submit_shown(&mut self, slot: usize, frame: &Prepared) -> Result<()> {
        self.submit_frame(slot, frame, false)
    }

    fn submit_frame(&mut self, slot: usize, frame: &Prepared, read_back: bool) -> Result<()> {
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
        let mut variant = Variant::new(
            frame.scene.lighting.shading,
            frame.scene.lighting.interpolation,
            self.hdr,
        )
        .writing(frame.scene.lighting.term);
        if !self.generic {
            variant = variant.specialized(LightConfig::of(&frame.scene));
        }
        let pipeline = self.pipelines.get(&self.ctx, variant)?;
        let buffers = self.mesh_buffers(variant.shading == Shading::Flat)?;
        let (vertices, indices) = (buffers.vertices.raw, buffers.indices.raw);
        let draws = draw_calls(buffers, frame)?;

        let s = &mut self.slots[slot];
        s.write_uniforms(
            &self.ctx,
            frame,
            (self.width, self.height),
            self.material_stride,
        )?;

        let texel = if self.hdr { 16 } else { 4 };
        let commands = FrameCommands {
            slot: s,
            slot_index: slot,
            pipeline,
            variant: &variant.describe(),
            layout: self.pipelines.layout(),
            vertices,
            indices,
            draws: &draws,
            background: frame.scene.image.background,
            width: self.width,
            height: self.height,
            texel,
            uniform_bytes: (
                size_of::<FrameUniforms>(),
                frame.materials.len(),
                self.material_stride,
            ),
            read_back,
        };
        // SAFETY: the slot is not in flight (checked above), so its command buffer is idle.
        unsafe { record_frame(&self.ctx.device, &commands)? };
        s.read_back = read_back;
        s.submit(&self.ctx)
    }

    /// Whether `slot` has a frame submitted and not yet collected or finished.
    #[cfg(feature = "view")]
    pub(crate) fn in_flight(&self, slot: usize) -> bool {
        self.slots[slot].in_flight
    }

    /// Wait for the frame in `slot` without reading its pixels: its timestamps.
    #[cfg(feature = "view")]
    pub(crate) fn finish(&mut self, slot: usize) -> Result<Option<GpuTimes>> {
        self.wait_slot(slot)?;
        super::readback::read_times(&self.ctx, &self.slots[slot])
    }

    /// Wait for `slot`'s frame and make its fence and command buffer free again.
    fn wait_slot(&mut self, slot: usize) -> Result<()> {
        let s = &mut self.slots[slot];
        if !s.in_flight {
            return Err(Error::runtime(format!(
                "internal: frame slot {slot} collected without a submit"
            )));
        }
        self.pipelines
            .function()
            .wait_frame(&self.ctx, s.fence.raw())?;
        s.in_flight = false;
        super::trace::trace!("reset Fence {}", h(s.fence.raw()));
        // SAFETY: the fence has just signalled and no submission uses it until the slot's next
        // frame.
        unsafe { self.ctx.device.reset_fences(&[s.fence.raw()]) }.ctx("vkResetFences")
    }

    /// Wait for the frame in `slot` and read its pixels and timestamps.
    pub(crate) fn collect(&mut self, slot: usize) -> Result<FrameOutput> {
        let shown = self.slots[slot].in_flight && !self.slots[slot].read_back;
        self.wait_slot(slot)?;
        if shown {
            return Err(Error::runtime(format!(
                "internal: frame slot {slot} was submitted to be shown, not read back"
            )));
        }
        let s = &self.slots[slot];
        super::trace::trace!(
            "read back {} rows of {} bytes (pitch {})",
            self.height,
            self.width as usize * if self.hdr { 16 } else { 4 },
            s.row_pitch
        );
        read_frame(&self.ctx, s, self.width, self.height, self.hdr)
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        self.release_scene();
        if super::fault::misuse("leak") {
            self.command_pool.leak();
        }
        // The command pool and then the pipelines are released after this, as fields.
    }
}
