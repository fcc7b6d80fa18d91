//! Physical device choice, the logical device, its queue, and the memory allocator; and the one
//! way objects and memory are made and released (`Context::create`/`destroy`,
//! `allocate_memory`/`free_memory`), so fault points, names, the ledger and the trace cannot be
//! forgotten at a site. No rendering here.

use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex, MutexGuard};

use ash::vk;
use gpu_allocator::AllocationError;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, Allocator, AllocatorCreateDesc};

use super::instance::{Instance, ValidationLog};
use super::ledger::Ledger;
use crate::error::{Error, Result, VkContext};

/// The formats of the offscreen targets.
pub const COLOR_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;
/// The float color target of HDR frame dumps (lighting left unclamped).
pub const HDR_COLOR_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// How to choose a device: the first suitable one, or by index or name (substring, any case).
#[derive(Clone, Debug, Default)]
pub enum DeviceChoice {
    #[default]
    First,
    Index(usize),
    Name(String),
}

impl DeviceChoice {
    pub fn parse(s: &str) -> DeviceChoice {
        s.parse()
            .map(DeviceChoice::Index)
            .unwrap_or_else(|_| DeviceChoice::Name(s.to_string()))
    }
}

/// What litmus needs of a device, and whether this one has it.
#[derive(Clone, Debug)]
pub struct DeviceReport {
    pub index: usize,
    pub name: String,
    pub kind: String,
    pub api_version: String,
    pub driver: String,
    /// VkDriverId: which implementation this is (the key of the model's driver profiles).
    pub driver_id: vk::DriverId,
    /// The Vulkan conformance test suite version the driver passed, e.g. "1.3.3.1".
    pub conformance: String,
    pub limits: vk::PhysicalDeviceLimits,
    /// The core features (a user case's `[expect.requires] features` are checked against them).
    pub features: vk::PhysicalDeviceFeatures,
    pub vendor_id: u32,
    pub device_id: u32,
    /// What the device's pipeline cache data is compatible with (its header carries it): the
    /// driver build's UUID for caches.
    pub pipeline_cache_uuid: [u8; vk::UUID_SIZE],
    pub dynamic_rendering: bool,
    pub synchronization2: bool,
    /// How those two are reached (core 1.3, or the KHR extensions on 1.2); None: neither.
    pub api: Option<super::dispatch::Api>,
    pub pipeline_statistics: bool,
    pub timestamps: bool,
    pub queue_family: Option<u32>,
    /// Why the device cannot be used, if it cannot.
    pub unsuitable: Option<String>,
}

pub fn describe_devices(instance: &Instance) -> Result<Vec<(vk::PhysicalDevice, DeviceReport)>> {
    let i = &instance.raw;
    // SAFETY: the instance is live; the query has no other precondition.
    let devices = unsafe { i.enumerate_physical_devices() }.ctx("vkEnumeratePhysicalDevices")?;
    Ok(devices
        .into_iter()
        .enumerate()
        .map(|(index, pd)| (pd, describe(i, index, pd)))
        .collect())
}

/// What litmus needs to know of one physical device.
fn describe(i: &ash::Instance, index: usize, pd: vk::PhysicalDevice) -> DeviceReport {
    // SAFETY: pd is a physical device enumerated from this live instance; the query has no other
    // precondition.
    let props = unsafe { i.get_physical_device_properties(pd) };
    let mut driver_props = vk::PhysicalDeviceDriverProperties::default();
    let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver_props);
    // SAFETY: as above; the chain holds one extension struct that outlives the call.
    unsafe { i.get_physical_device_properties2(pd, &mut props2) };
    let api = api_path(i, pd, props.api_version);
    // The features' own structs (not Vulkan13Features): valid on 1.3 and, with the
    // extensions, on 1.2 alike; not chained where the device has neither.
    let mut rendering = vk::PhysicalDeviceDynamicRenderingFeatures::default();
    let mut sync2 = vk::PhysicalDeviceSynchronization2Features::default();
    let mut f2 = vk::PhysicalDeviceFeatures2::default();
    if api.is_some() {
        f2 = f2.push_next(&mut rendering).push_next(&mut sync2);
    }
    // SAFETY: as above; the feature structs are chained only where the device's API version or
    // extensions define them.
    unsafe { i.get_physical_device_features2(pd, &mut f2) };
    let features = f2.features;
    let (dynamic_rendering, synchronization2) = (
        rendering.dynamic_rendering == vk::TRUE,
        sync2.synchronization2 == vk::TRUE,
    );
    // SAFETY: pd is a physical device enumerated from this live instance; the query has no other
    // precondition.
    let queues = unsafe { i.get_physical_device_queue_family_properties(pd) };
    let queue_family = queues
        .iter()
        .position(|q| q.queue_flags.contains(vk::QueueFlags::GRAPHICS))
        .map(|q| q as u32);
    let timestamps = queue_family.is_some_and(|q| queues[q as usize].timestamp_valid_bits > 0)
        && props.limits.timestamp_compute_and_graphics == vk::TRUE;
    let name = props
        .device_name_as_c_str()
        .unwrap_or(c"?")
        .to_string_lossy()
        .into_owned();
    let driver = format!(
        "{} {}",
        driver_props
            .driver_name_as_c_str()
            .unwrap_or(c"")
            .to_string_lossy(),
        driver_props
            .driver_info_as_c_str()
            .unwrap_or(c"")
            .to_string_lossy()
    );
    let unsuitable = why_unsuitable(
        i,
        pd,
        (props.api_version, api),
        dynamic_rendering && synchronization2,
        queue_family,
    );
    DeviceReport {
        index,
        name,
        kind: format!("{:?}", props.device_type)
            .to_lowercase()
            .replace('_', " "),
        api_version: version_string(props.api_version),
        driver: driver.trim().to_string(),
        driver_id: driver_props.driver_id,
        conformance: {
            let c = driver_props.conformance_version;
            format!("{}.{}.{}.{}", c.major, c.minor, c.subminor, c.patch)
        },
        limits: props.limits,
        features,
        vendor_id: props.vendor_id,
        device_id: props.device_id,
        pipeline_cache_uuid: props.pipeline_cache_uuid,
        dynamic_rendering,
        synchronization2,
        api,
        pipeline_statistics: features.pipeline_statistics_query == vk::TRUE,
        timestamps,
        queue_family,
        unsuitable,
    }
}

/// Why litmus cannot render on the device, if it cannot.
fn why_unsuitable(
    i: &ash::Instance,
    pd: vk::PhysicalDevice,
    (version, api): (u32, Option<super::dispatch::Api>),
    features: bool,
    queue_family: Option<u32>,
) -> Option<String> {
    let format_ok = |f: vk::Format, need: vk::FormatFeatureFlags| {
        // SAFETY: pd is a physical device enumerated from this live instance; the query has no
        // other precondition.
        let p = unsafe { i.get_physical_device_format_properties(pd, f) };
        p.optimal_tiling_features.contains(need)
    };
    if api.is_none() {
        Some(format!(
            "Vulkan {}: litmus needs 1.3, or 1.2 with VK_KHR_dynamic_rendering and VK_KHR_synchronization2",
            version_string(version)
        ))
    } else if !features {
        Some("no dynamicRendering or synchronization2".to_string())
    } else if queue_family.is_none() {
        Some("no graphics queue".to_string())
    } else if !format_ok(
        COLOR_FORMAT,
        vk::FormatFeatureFlags::COLOR_ATTACHMENT | vk::FormatFeatureFlags::TRANSFER_SRC,
    ) {
        Some("R8G8B8A8_UNORM is not a color attachment".to_string())
    } else if !format_ok(
        DEPTH_FORMAT,
        vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT,
    ) {
        Some("D32_SFLOAT is not a depth attachment".to_string())
    } else {
        None
    }
}

/// How the device offers dynamic rendering and synchronization2, if it does.
fn api_path(
    i: &ash::Instance,
    pd: vk::PhysicalDevice,
    version: u32,
) -> Option<super::dispatch::Api> {
    use super::dispatch::Api;
    if version >= vk::API_VERSION_1_3 {
        return Some(Api::Core13);
    }
    if version < vk::API_VERSION_1_2 {
        return None;
    }
    // SAFETY: pd is a physical device enumerated from this live instance; the query has no other
    // precondition.
    let available = unsafe { i.enumerate_device_extension_properties(pd) }.unwrap_or_default();
    let has = |name: &std::ffi::CStr| {
        available
            .iter()
            .any(|e| e.extension_name_as_c_str() == Ok(name))
    };
    Api::Khr12
        .extensions()
        .iter()
        .all(|n| has(n))
        .then_some(Api::Khr12)
}

fn version_string(v: u32) -> String {
    format!(
        "{}.{}.{}",
        vk::api_version_major(v),
        vk::api_version_minor(v),
        vk::api_version_patch(v)
    )
}

/// The device `choice` names among `devices`: the first suitable one, an index, or a name.
fn choose(
    devices: &[(vk::PhysicalDevice, DeviceReport)],
    choice: &DeviceChoice,
) -> Result<(vk::PhysicalDevice, DeviceReport)> {
    let listing = || {
        devices
            .iter()
            .map(|(_, d)| format!("{}: {}", d.index, d.name))
            .collect::<Vec<_>>()
            .join("; ")
    };
    let chosen = match choice {
        DeviceChoice::First => devices
            .iter()
            .find(|(_, d)| d.unsuitable.is_none())
            .ok_or_else(|| {
                let why: Vec<String> = devices
                    .iter()
                    .map(|(_, d)| format!("{}: {}", d.name, d.unsuitable.as_deref().unwrap_or("ok")))
                    .collect();
                Error::no_device(format!(
                    "no suitable Vulkan device (need Vulkan 1.3, or 1.2 with VK_KHR_dynamic_rendering and VK_KHR_synchronization2): {}",
                    why.join("; ")
                ))
            })?,
        DeviceChoice::Index(i) => devices.get(*i).ok_or_else(|| {
            Error::input(format!(
                "--device {i}: no such device (devices: {})",
                listing()
            ))
        })?,
        DeviceChoice::Name(n) => {
            let lower = n.to_lowercase();
            devices
                .iter()
                .find(|(_, d)| d.name.to_lowercase().contains(&lower))
                .ok_or_else(|| {
                    Error::input(format!(
                        "--device {n}: no device name contains it (devices: {})",
                        listing()
                    ))
                })?
        }
    };
    Ok(chosen.clone())
}

/// What `choice` picks, without making a device: its properties, limits and features (what
/// `litmus export amber` writes a script for).
pub fn chosen_report(
    validate: bool,
    choice: &DeviceChoice,
    log: Arc<ValidationLog>,
) -> Result<DeviceReport> {
    let instance = Instance::new(validate, log)?;
    let devices = describe_devices(&instance)?;
    Ok(choose(&devices, choice)?.1)
}

/// See `Context::max_side`.
pub fn max_side(l: &vk::PhysicalDeviceLimits, axis: usize) -> (u32, &'static str) {
    let (fb, fb_name) = if axis == 0 {
        (l.max_framebuffer_width, "maxFramebufferWidth")
    } else {
        (l.max_framebuffer_height, "maxFramebufferHeight")
    };
    [
        (l.max_image_dimension2_d, "maxImageDimension2D"),
        (fb, fb_name),
        (l.max_viewport_dimensions[axis], "maxViewportDimensions"),
    ]
    .into_iter()
    .min_by_key(|(v, _)| *v)
    .expect("three limits")
}

/// Instance, device, queue and allocator: what every GPU object is made from.
pub struct Context {
    pub device: super::dispatch::Device,
    pub physical: vk::PhysicalDevice,
    pub queue: vk::Queue,
    pub queue_family: u32,
    pub report: DeviceReport,
    allocator: ManuallyDrop<Mutex<Allocator>>,
    /// Live objects made on this device; empty at teardown, or a leak is logged.
    pub ledger: Ledger,
    /// The persistent pipeline cache, once `open_pipeline_cache` made it (pipeline_cache.rs).
    pipeline_cache: Mutex<Option<super::pipeline_cache::PipelineCache>>,
    /// The window's surface, for a context that presents (`litmus view`): after the device,
    /// before the instance.
    #[cfg(feature = "view")]
    pub surface: Option<super::surface::Surface>,
    // Dropped last, after the device.
    pub instance: Instance,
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
    crate::trace!(
        "create Device {} on {} (queue family {queue_family}; dynamicRendering, synchronization2: {})",
        super::trace::h(device.handle()),
        report.name,
        api.describe()
    );
    Ok(device)
}

impl Context {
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
                crate::trace!("destroy Device {}", super::trace::h(device.handle()));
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
            surface,
            instance,
        })
    }

    pub fn allocator(&self) -> MutexGuard<'_, Allocator> {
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
            crate::trace!("create {kind} {}{sep}{detail}", super::trace::h(handle));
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
        if h.as_raw() == 0 {
            return;
        }
        destroy(&self.device, h);
        self.ledger.destroyed(kind);
        let sep = if note.is_empty() { "" } else { " " };
        crate::trace!("destroy {kind} {}{sep}{note}", super::trace::h(h));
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
        crate::trace!(
            "allocate Memory for {of} {} {:?} size={} (gpu-allocator)",
            super::trace::h(handle),
            desc.name,
            a.size()
        );
        Ok(a)
    }

    /// Return an allocation `allocate_memory` made.
    pub(crate) fn free_memory(&self, of: &str, handle: impl vk::Handle, name: &str, a: Allocation) {
        if let Err(e) = self.allocator().free(a) {
            log::error!("freeing {of} {name}: {e}");
        }
        crate::trace!("free Memory for {of} {} {name:?}", super::trace::h(handle));
    }

    /// What is alive on the device: objects by kind (the ledger) and allocations by name (the
    /// allocator's own report, so an allocation that escaped the ledger is seen too).
    pub fn outstanding(&self) -> Vec<String> {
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

    pub fn validation(&self) -> &Arc<ValidationLog> {
        self.instance.validation()
    }

    pub fn limits(&self) -> &vk::PhysicalDeviceLimits {
        &self.report.limits
    }

    /// The largest image side litmus can render along `axis` (0 = width, 1 = height) and the
    /// limit that decides it: an image must fit maxImageDimension2D, and as a render target
    /// maxFramebufferWidth/Height and maxViewportDimensions too (SwiftShader: 16384 images, but
    /// 8192 framebuffers).
    pub fn max_side(&self, axis: usize) -> (u32, &'static str) {
        max_side(&self.report.limits, axis)
    }

    pub fn device_name(&self) -> &str {
        &self.report.name
    }
}

impl Context {
    /// Load this device's pipeline cache from `at` (see pipeline_cache.rs); pipelines made
    /// after this use it, and it is saved when the context is dropped.
    pub fn open_pipeline_cache(&self, at: &super::pipeline_cache::CacheAt) -> Result<()> {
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
    pub fn pipeline_cache(&self) -> vk::PipelineCache {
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
            crate::trace!("destroy Device {}", super::trace::h(self.device.handle()));
        }
    }
}
