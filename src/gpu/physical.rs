//! The physical devices: what each offers (`DeviceReport`: limits, features, the driver and its
//! conformance version, why it cannot run litmus), and which one a run uses (`DeviceChoice`:
//! the first suitable one, or by index or name). Nothing is created here.

use std::sync::Arc;

use ash::vk;

use super::instance::{Instance, ValidationLog};
use crate::error::{Error, Result, VkContext};

/// The formats of the offscreen targets.
pub const COLOR_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;
/// The depth buffer's format.
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;
/// The float color target of HDR frame dumps (lighting left unclamped).
pub const HDR_COLOR_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// How to choose a device: the first suitable one, or by index or name (substring, any case).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum DeviceChoice {
    /// The first device.
    #[default]
    First,
    /// The device at this index (as `litmus info` lists them).
    Index(usize),
    /// The first device whose name holds this (case-insensitive).
    Name(String),
}

impl DeviceChoice {
    /// The choice `--device` S names: an index if it is a number, else a name.
    pub fn parse(s: &str) -> DeviceChoice {
        s.parse()
            .map(DeviceChoice::Index)
            .unwrap_or_else(|_| DeviceChoice::Name(s.to_string()))
    }

    /// As `--device` takes it; None for the first device.
    pub fn arg(&self) -> Option<String> {
        match self {
            DeviceChoice::First => None,
            DeviceChoice::Index(i) => Some(i.to_string()),
            DeviceChoice::Name(n) => Some(n.clone()),
        }
    }
}

/// What litmus needs of a device, and whether this one has it.
#[derive(Clone, Debug)]
pub struct DeviceReport {
    /// Its index among the instance's devices.
    pub index: usize,
    /// Its name.
    pub name: String,
    /// Its kind (`cpu`, `integrated`, `discrete`, ...).
    pub kind: String,
    /// The Vulkan version it offers.
    pub api_version: String,
    /// The driver's name and version.
    pub driver: String,
    /// VkDriverId: which implementation this is (the key of the model's driver profiles).
    pub driver_id: vk::DriverId,
    /// The Vulkan conformance test suite version the driver passed, e.g. "1.3.3.1".
    pub conformance: String,
    /// Its limits.
    pub limits: vk::PhysicalDeviceLimits,
    /// The core features (a user case's `[expect.requires] features` are checked against them).
    pub(crate) features: vk::PhysicalDeviceFeatures,
    pub(crate) vendor_id: u32,
    pub(crate) device_id: u32,
    /// What the device's pipeline cache data is compatible with (its header carries it): the
    /// driver build's UUID for caches.
    pub(crate) pipeline_cache_uuid: [u8; vk::UUID_SIZE],
    /// Whether it has dynamic rendering (Vulkan 1.3 or VK_KHR_dynamic_rendering).
    pub dynamic_rendering: bool,
    /// Whether it has synchronization2 (Vulkan 1.3 or VK_KHR_synchronization2).
    pub synchronization2: bool,
    /// How those two are reached (core 1.3, or the KHR extensions on 1.2); None: neither.
    pub api: Option<super::dispatch::Api>,
    /// Whether it has pipeline statistics queries.
    pub pipeline_statistics: bool,
    /// Whether its graphics queue has timestamps.
    pub timestamps: bool,
    pub(crate) queue_family: Option<u32>,
    /// Why the device cannot be used, if it cannot.
    pub unsuitable: Option<String>,
}

/// Every device the instance sees, with what it offers.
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
pub(super) fn choose(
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
