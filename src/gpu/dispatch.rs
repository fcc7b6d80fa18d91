//! The logical device and the four commands litmus uses that Vulkan 1.3 made core: dynamic
//! rendering (begin/end) and synchronization2 (barriers, submits). On a 1.3 device they are
//! the core entry points; on a device that reports 1.2 with VK_KHR_dynamic_rendering and
//! VK_KHR_synchronization2 (RenderDoc 1.24's capture layer presents lavapipe so, and older
//! drivers are so) they are the extensions' entry points: the same commands, so the same
//! pixels. Everything else goes to `ash::Device` through `Deref`.

use ash::prelude::VkResult;
use ash::vk;

/// Which entry points the four commands use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Api {
    /// Vulkan 1.3: the core commands.
    Core13,
    /// Vulkan 1.2 with VK_KHR_dynamic_rendering and VK_KHR_synchronization2.
    Khr12,
}

impl Api {
    /// The device extensions this path enables.
    pub(crate) fn extensions(self) -> &'static [&'static std::ffi::CStr] {
        match self {
            Api::Core13 => &[],
            Api::Khr12 => &[
                ash::khr::dynamic_rendering::NAME,
                ash::khr::synchronization2::NAME,
            ],
        }
    }

    /// The API's name, as `litmus info` prints it.
    pub fn describe(self) -> &'static str {
        match self {
            Api::Core13 => "Vulkan 1.3 core",
            Api::Khr12 => "Vulkan 1.2 with VK_KHR_dynamic_rendering and VK_KHR_synchronization2",
        }
    }
}

struct Khr {
    rendering: ash::khr::dynamic_rendering::Device,
    sync2: ash::khr::synchronization2::Device,
}

/// The device's functions, core or KHR, as the device's API version has them.
pub struct Device {
    pub(crate) raw: ash::Device,
    khr: Option<Khr>,
}

impl std::ops::Deref for Device {
    type Target = ash::Device;
    fn deref(&self) -> &ash::Device {
        &self.raw
    }
}

impl Device {
    pub(crate) fn new(instance: &ash::Instance, raw: ash::Device, api: Api) -> Device {
        let khr = (api == Api::Khr12).then(|| Khr {
            rendering: ash::khr::dynamic_rendering::Device::new(instance, &raw),
            sync2: ash::khr::synchronization2::Device::new(instance, &raw),
        });
        Device { raw, khr }
    }

    /// # Safety
    /// As vkCmdBeginRendering.
    pub(crate) unsafe fn cmd_begin_rendering(
        &self,
        cb: vk::CommandBuffer,
        info: &vk::RenderingInfo,
    ) {
        match &self.khr {
            // SAFETY: the caller keeps vkCmdBeginRendering's rules (this function's contract);
            // the KHR table exists exactly when the device was made with the extension instead of
            // core 1.3.
            Some(k) => unsafe { k.rendering.cmd_begin_rendering(cb, info) },
            // SAFETY: as above, through the core 1.3 entry point.
            None => unsafe { self.raw.cmd_begin_rendering(cb, info) },
        }
    }

    /// # Safety
    /// As vkCmdEndRendering.
    pub(crate) unsafe fn cmd_end_rendering(&self, cb: vk::CommandBuffer) {
        match &self.khr {
            // SAFETY: the caller keeps vkCmdEndRendering's rules (this function's contract); the
            // KHR table exists exactly when the device was made with the extension instead of
            // core 1.3.
            Some(k) => unsafe { k.rendering.cmd_end_rendering(cb) },
            // SAFETY: as above, through the core 1.3 entry point.
            None => unsafe { self.raw.cmd_end_rendering(cb) },
        }
    }

    /// # Safety
    /// As vkCmdPipelineBarrier2.
    pub(crate) unsafe fn cmd_pipeline_barrier2(
        &self,
        cb: vk::CommandBuffer,
        info: &vk::DependencyInfo,
    ) {
        match &self.khr {
            // SAFETY: the caller keeps vkCmdPipelineBarrier2's rules (this function's contract);
            // the KHR table exists exactly when the device was made with the extension instead of
            // core 1.3.
            Some(k) => unsafe { k.sync2.cmd_pipeline_barrier2(cb, info) },
            // SAFETY: as above, through the core 1.3 entry point.
            None => unsafe { self.raw.cmd_pipeline_barrier2(cb, info) },
        }
    }

    /// # Safety
    /// As vkQueueSubmit2.
    pub(crate) unsafe fn queue_submit2(
        &self,
        queue: vk::Queue,
        submits: &[vk::SubmitInfo2],
        fence: vk::Fence,
    ) -> VkResult<()> {
        match &self.khr {
            // SAFETY: the caller keeps vkQueueSubmit2's rules (this function's contract); the KHR
            // table exists exactly when the device was made with the extension instead of core
            // 1.3.
            Some(k) => unsafe { k.sync2.queue_submit2(queue, submits, fence) },
            // SAFETY: as above, through the core 1.3 entry point.
            None => unsafe { self.raw.queue_submit2(queue, submits, fence) },
        }
    }
}
