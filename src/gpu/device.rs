//! The logical device (on the physical device physical.rs chose), its queue, and the memory
//! allocator; and the one way objects and memory are made and released (`Context::create`/`destroy`,
//! `allocate_memory`/`free_memory`), so fault points, names, the ledger and the trace cannot be
//! forgotten at a site. No rendering here.

use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex, MutexGuard};

use ash::vk;
use gpu_allocator::AllocationError;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, Allocator, AllocatorCreateDesc};

use super::instance::{Instance, ValidationLog};
use super::ledger::Ledger;
pub use super::physical::{
    COLOR_FORMAT, DEPTH_FORMAT, DeviceChoice, DeviceReport, HDR_COLOR_FORMAT, max_side,
};
use super::physical::{choose, describe_devices};
use crate::error::{Error, Result, VkContext};

/// Instance, device, queue and allocator: what every GPU object is made from.
pub struct Context {
    /// The device's functions.
    pub device: super::dispatch::Device,
    pub(crate) physical: vk::PhysicalDevice,
    pub(crate) queue: vk::Queue,
    pub(crate) queue_family: u32,
    /// What the device offers (properties, limits, features).
    pub report: DeviceReport,
    allocator: ManuallyDrop<Mutex<Allocator>>,
    /// Live objects made on this device; empty at teardown, or a leak is logged.
    pub(crate) ledger: Ledger,
    /// The persistent pipeline cache, once `open_pipeline_cache` made it (pipeline_cache.rs).
    pipeline_cache: Mutex<Option<super::pipeline_cache::PipelineCache>>,
    /// The window's surface, for a context that presents (`litmus view`): after the device,
    /// before the instance.
    #[cfg(feature = "view")]
    pub(crate) surface: ManuallyDrop<Option<super::surface::Surface>>,
    // Dropped last, after the device.
    pub(crate) instance: ManuallyDrop<Instance>,
    /// Set when a submission will never finish (a user's function that does not return): from
    /// then on nothing is destroyed, freed or waited for (every call would wait on, or free
    /// what is used by, the work still running); the process is to end, and the OS takes back
    /// what it holds.
    abandoned: std::sync::atomic::AtomicBool,
}

/// What a context presents to: a window's handles with the `view` feature, nothing without.
#[cfg(feature = "view")]
type Window = super::surface::WindowHandles;
#[cfg(not(feature = "view"))]
type Window = std::convert::Infallible;

/// The logical device on `physical`: one graphics queue, dynamic rendering and
/// synchronization2 (core or by extension, as `report.api` says), pipeline statistics where
/// supported, and the swapchain extension for a window.
fn logical_device(
    instance: &Instance,
    physical: vk::PhysicalDevice,
    report: &DeviceReport,
    queue_family: u32,
    swapchain: bool,
) -> Result<ash::Device> {
    let priorities = [1.0];
    let queue_info = [vk::DeviceQueueCreateInfo::default()
        .queue_family_index(queue_family)
        .queue_priorities(&priorities)];
    let api = report.api.expect("suitable devices have an API path");
    let mut rendering =
        vk::PhysicalDeviceDynamicRenderingFeatures::default().dynamic_rendering(true);
    let mut sync2 = vk::PhysicalDeviceSynchronization2Features::default().synchronization2(true);
    let base =
        vk::PhysicalDeviceFeatures::default().pipeline_statistics_query(report.pipeline_statistics);
    let mut features = vk::PhysicalDeviceFeatures2::default()
        .features(base)
        .push_next(&mut rendering)
        .push_next(&mut sync2);
    let mut extensions: Vec<*const std::ffi::c_char> =
        api.extensions().iter().map(|n| n.as_ptr()).collect();
    // The provoking_vertex_last mutant (debug builds) needs an extension too.
    let mut provoking =
        vk::PhysicalDeviceProvokingVertexFeaturesEXT::default().provoking_vertex_last(true);
    if super::mutant::provoking_last() {
        features = features.push_next(&mut provoking);
        extensions.push(ash::ext::provoking_vertex::NAME.as_ptr());
    }
    if swapchain {
        extensions.push(ash::khr::swapchain::NAME.as_ptr());
    }
    let info = vk::DeviceCreateInfo::default()
        .queue_create_infos(&queue_info)
        .enabled_extension_names(&extensions)
        .push_next(&mut features);
    let device = super::fault::point("create_device")
        // SAFETY: the queue infos, extension names and feature chain live until the call returns;
        // the features enabled are those describe() found supported.
        .and_then(|_| unsafe { instance.raw.create_device(physical, &info, None) })
        .ctx(format!("vkCreateDevice ({})", report.name))?;
    super::trace::trace!(
        "create Device {} on {} (queue family {queue_family}; dynamicRendering, synchronization2: {})",
        super::trace::h(device.handle()),
        report.name,
        api.describe()
    );
    Ok(device)
}

impl Context {
    /// Open the chosen device (with the validation layer if `validate`, its messages to `log`).
    pub fn new(validate: bool, choice: &DeviceChoice, log: Arc<ValidationLog>) -> Result<Context> {
        Context::create_with(validate, choice, log, None)
    }

    /// A context that can present to `window` (litmus view): the instance has the surface
    /// extensions the window system needs, the device VK_KHR_swapchain, and its queue family
    /// can present to the window's surface, which the context owns.
    #[cfg(feature = "view")]
    pub fn for_window(
        validate: bool,
        choice: &DeviceChoice,
        log: Arc<ValidationLog>,
        window: super::surface::WindowHandles,
    ) -> Result<Context> {
        Context::create_with(validate, choice, log, Some(window))
    }

    fn create_with(
        validate: bool,
        choice: &DeviceChoice,
        log: Arc<ValidationLog>,
        window: Option<Window>,
    ) -> Result<Context> {
        #[cfg(feature = "view")]
        let surface_extensions = match window {
            Some(w) => super::surface::instance_extensions(w)?,
            None => &[],
        };
        #[cfg(not(feature = "view"))]
        let surface_extensions = match window {
            None => &[],
        };
        let instance = super::mutant::check()
            .and_then(|()| Instance::with_extensions(validate, log, surface_extensions))?;
        // Dropped before `instance` on an error below (locals drop in reverse order).
        #[cfg(feature = "view")]
        let surface = match window {
            Some(w) => Some(super::surface::Surface::new(&instance, w)?),
            None => None,
        };
        let devices = describe_devices(&instance)?;
        if devices.is_empty() {
            return Err(Error::no_device(
                "no Vulkan device found: apt-get install mesa-vulkan-drivers (lavapipe, a CPU driver)",
            ));
        }
        let (physical, report) = choose(&devices, choice)?;
        if let Some(why) = &report.unsuitable {
            return Err(Error::no_device(format!(
                "device {} ({}) cannot be used: {why}",
                report.index, report.name
            )));
        }
        let queue_family = report
            .queue_family
            .expect("suitable devices have a graphics queue");
        #[cfg(feature = "view")]
        if let Some(surface) = &surface {
            surface.check_support(physical, queue_family, &report.name)?;
        }
        #[cfg(feature = "view")]
        let presents = surface.is_some();
        #[cfg(not(feature = "view"))]
        let presents = false;
        let api = report.api.expect("suitable devices have an API path");
        let device = logical_device(&instance, physical, &report, queue_family, presents)?;
        let device = super::dispatch::Device::new(&instance.raw, device, api);
        // SAFETY: the device was created with one queue of this family.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.raw.clone(),
            device: device.raw.clone(),
            physical_device: physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        });
        let allocator = match allocator {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: nothing was created from the device yet: the allocator failed to start.
                unsafe { device.destroy_device(None) };
                super::trace::trace!("destroy Device {}", super::trace::h(device.handle()));
                return Err(Error::runtime(format!(
                    "cannot create the memory allocator: {e}"
                )));
            }
        };
        Ok(Context {
            device,
            physical,
            queue,
            queue_family,
            report,
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            ledger: Ledger::default(),
            pipeline_cache: Mutex::new(None),
            #[cfg(feature = "view")]
            surface: ManuallyDrop::new(surface),
            instance: ManuallyDrop::new(instance),
            abandoned: Default::default(),
        })
    }

    /// Give the device up: a submission will never finish (`why`), so nothing made on it may be
    /// destroyed, freed or waited for. Every owner's drop then releases nothing, the context's
    /// own drop leaves the device, the allocator and the instance as they are, and the process
    /// is to end (a worker stops after the case).
    pub(crate) fn abandon(&self, why: &str) {
        log::debug!("abandoning the device {}: {why}", self.report.name);
        self.abandoned
            .store(true, std::sync::atomic::Ordering::SeqCst);
    }

    /// Whether the device was given up (`abandon`).
    pub fn abandoned(&self) -> bool {
        self.abandoned.load(std::sync::atomic::Ordering::SeqCst)
    }

    pub(crate) fn allocator(&self) -> MutexGuard<'_, Allocator> {
        // A panic while holding the lock cannot leave the allocator half-updated in a way that
        // matters for teardown, so a poisoned lock is still used.
        self.allocator.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Make one Vulkan object of `kind` ("Fence", "Buffer", ...): the fault point, the call, an
    /// error naming `what` (`vkCreateFence (slot0)`), the ledger entry and the trace line
    /// (`create Fence 0x.. {detail}`), once for every creation site.
    pub(crate) fn create<H: vk::Handle + Copy>(
        &self,
        kind: &'static str,
        what: impl std::fmt::Display,
        make: impl FnOnce(&ash::Device) -> ash::prelude::VkResult<H>,
        detail: impl FnOnce() -> String,
    ) -> Result<H> {
        let handle = super::fault::point(kind)
            .and_then(|_| make(&self.device))
            .ctx(what)?;
        self.ledger.created(kind);
        if super::trace::enabled() {
            let detail = detail();
            let sep = if detail.is_empty() { "" } else { " " };
            super::trace::trace!("create {kind} {}{sep}{detail}", super::trace::h(handle));
        }
        Ok(handle)
    }

    /// Destroy an object `create` made and set the handle to null; a null handle is skipped, so
    /// an owner can release whatever it got to before an error. `note` goes on the trace line.
    pub(crate) fn destroy<H: vk::Handle + Copy + PartialEq>(
        &self,
        kind: &'static str,
        handle: &mut H,
        note: &str,
        destroy: impl FnOnce(&ash::Device, H),
    ) {
        let h = std::mem::replace(handle, H::from_raw(0));
        if h.as_raw() == 0 || self.abandoned() {
            return;
        }
        destroy(&self.device, h);
        self.ledger.destroyed(kind);
        let sep = if note.is_empty() { "" } else { " " };
        super::trace::trace!("destroy {kind} {}{sep}{note}", super::trace::h(h));
    }

    /// Memory for the buffer or image (`of`) `handle`, named `desc.name`: the fault point (an
    /// injected fault stands in for the allocator's answer and allocates nothing), the
    /// allocator, the trace line. The caller binds it, and frees it with `free_memory`.
    pub(crate) fn allocate_memory(
        &self,
        of: &str,
        handle: impl vk::Handle,
        desc: &AllocationCreateDesc,
    ) -> std::result::Result<Allocation, AllocationError> {
        let a = super::fault::point("allocate memory")
            .map_err(|e| AllocationError::Internal(e.to_string()))
            .and_then(|_| self.allocator().allocate(desc))?;
        super::trace::trace!(
            "allocate Memory for {of} {} {:?} size={} (gpu-allocator)",
            super::trace::h(handle),
            desc.name,
            a.size()
        );
        Ok(a)
    }

    /// Return an allocation `allocate_memory` made.
    pub(crate) fn free_memory(&self, of: &str, handle: impl vk::Handle, name: &str, a: Allocation) {
        if self.abandoned() {
            // The running submission may still use it.
            std::mem::forget(a);
            return;
        }
        if let Err(e) = self.allocator().free(a) {
            log::error!("freeing {of} {name}: {e}");
        }
        super::trace::trace!("free Memory for {of} {} {name:?}", super::trace::h(handle));
    }

    /// What is alive on the device: objects by kind (the ledger) and allocations by name (the
    /// allocator's own report, so an allocation that escaped the ledger is seen too).
    pub(crate) fn outstanding(&self) -> Vec<String> {
        let mut out = self.ledger.outstanding();
        out.extend(
            self.allocator()
                .generate_report()
                .allocations
                .iter()
                .map(|a| format!("allocation {:?} ({} bytes)", a.name, a.size)),
        );
        out
    }

    pub(crate) fn validation(&self) -> &Arc<ValidationLog> {
        self.instance.validation()
    }

    pub(crate) fn limits(&self) -> &vk::PhysicalDeviceLimits {
        &self.report.limits
    }

    /// The largest image side litmus can render along `axis` (0 = width, 1 = height) and the
    /// limit that decides it: an image must fit maxImageDimension2D, and as a render target
    /// maxFramebufferWidth/Height and maxViewportDimensions too (SwiftShader: 16384 images, but
    /// 8192 framebuffers).
    pub fn max_side(&self, axis: usize) -> (u32, &'static str) {
        max_side(&self.report.limits, axis)
    }

    /// The device's name.
    pub fn device_name(&self) -> &str {
        &self.report.name
    }
}

impl Context {
    /// Load this device's pipeline cache from `at` (see pipeline_cache.rs); pipelines made
    /// after this use it, and it is saved when the context is dropped.
    pub(crate) fn open_pipeline_cache(&self, at: &super::pipeline_cache::CacheAt) -> Result<()> {
        let cache = super::pipeline_cache::PipelineCache::open(&self.device, &self.report, at)
            .ctx("vkCreatePipelineCache")?;
        let mut slot = self
            .pipeline_cache
            .lock()
            .unwrap_or_else(|p| p.into_inner());
        if let Some(mut old) = slot.replace(cache) {
            old.save(&self.device, &self.report);
            old.destroy(&self.device);
        }
        Ok(())
    }

    /// The pipeline cache pipelines are made with (null without one).
    pub(crate) fn pipeline_cache(&self) -> vk::PipelineCache {
        let slot = self
            .pipeline_cache
            .lock()
            .unwrap_or_else(|p| p.into_inner());
        slot.as_ref().map_or(vk::PipelineCache::null(), |c| c.raw)
    }

    /// The file the pipeline cache is saved to, if there is one.
    pub fn pipeline_cache_file(&self) -> Option<std::path::PathBuf> {
        let slot = self
            .pipeline_cache
            .lock()
            .unwrap_or_else(|p| p.into_inner());
        slot.as_ref().map(|c| c.file().to_path_buf())
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        if self.abandoned() {
            // Waiting for the device would never end, and destroying it (or its memory, its
            // surface, its instance) under the running work is undefined: all are left to the
            // process's end.
            return;
        }
        // SAFETY: the Context is the last owner (every buffer, image, pipeline and renderer
        // holds an Arc of it), so only the cache, the allocator's blocks and the device remain;
        // the device is idle before they go, in that order.
        unsafe {
            let _ = self.device.device_wait_idle();
            let cache = self
                .pipeline_cache
                .get_mut()
                .unwrap_or_else(|p| p.into_inner());
            if let Some(mut c) = cache.take() {
                c.save(&self.device, &self.report);
                c.destroy(&self.device);
            }
            // Checked before the allocator goes, so its own leak report (a log warning) is
            // never the only sign: a leak counts like a validation message.
            let leaked = self.outstanding();
            if !leaked.is_empty() {
                self.validation().leak(&leaked.join(", "));
            }
            // gpu-allocator frees its memory blocks when dropped: before the device goes.
            ManuallyDrop::drop(&mut self.allocator);
            self.device.destroy_device(None);
            super::trace::trace!("destroy Device {}", super::trace::h(self.device.handle()));
            // The surface after the device that presented to it, the instance last.
            #[cfg(feature = "view")]
            ManuallyDrop::drop(&mut self.surface);
            ManuallyDrop::drop(&mut self.instance);
        }
    }
}
