//! The Vulkan loader, the instance, and the validation layer's messenger.

use std::ffi::{CStr, c_void};
use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use ash::vk;

use crate::error::{Error, Result, VkContext};

pub(crate) const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Every validation message, printed as it arrives and counted, and every leak the device's
/// ledger found at teardown. Outlives the instance so the messages sent during teardown (leaked
/// objects) are counted too.
#[derive(Default, Debug)]
pub struct ValidationLog {
    count: AtomicUsize,
    leaks: AtomicUsize,
    messages: Mutex<Vec<String>>,
}

impl ValidationLog {
    /// Warnings and errors the layer reported.
    pub fn count(&self) -> usize {
        self.count.load(Ordering::SeqCst)
    }

    /// Devices destroyed with objects or allocations still alive (see `Ledger`). Counted with
    /// or without the validation layer: a leak is a litmus bug either way.
    pub(crate) fn leaks(&self) -> usize {
        self.leaks.load(Ordering::SeqCst)
    }

    /// Record a leak found at device teardown.
    pub(crate) fn leak(&self, what: &str) {
        let msg = format!("litmus: leak: the device was destroyed with {what} still alive");
        crate::progress::line(&msg);
        self.leaks.fetch_add(1, Ordering::SeqCst);
        if let Ok(mut m) = self.messages.lock() {
            m.push(msg);
        }
    }

    /// The messages so far.
    pub fn messages(&self) -> Vec<String> {
        self.messages.lock().map(|m| m.clone()).unwrap_or_default()
    }

    fn push(&self, msg: String) {
        crate::progress::line(&msg);
        self.count.fetch_add(1, Ordering::SeqCst);
        if let Ok(mut m) = self.messages.lock() {
            m.push(msg);
        }
    }
}

unsafe extern "system" fn on_validation_message(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: `user` is the `ValidationLog` the owning `Instance` keeps alive (an `Arc` leaked
    // into the messenger and reclaimed after the messenger is destroyed); `data` is valid for the call.
    let log = unsafe { &*(user as *const ValidationLog) };
    // SAFETY: the layer passes a callback data pointer (or null) valid for the duration of the
    // call, with a NUL-terminated message.
    let text = unsafe { data.as_ref().and_then(|d| d.message_as_c_str()) }
        .map(|m| m.to_string_lossy().into_owned())
        .unwrap_or_default();
    let level = if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        "error"
    } else {
        "warning"
    };
    log.push(format!("validation {level} ({types:?}): {text}"));
    vk::FALSE
}

/// The loader entry points, the instance, and (with validation) the debug messenger.
pub struct Instance {
    pub(crate) entry: ash::Entry,
    pub(crate) raw: ash::Instance,
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    log: Arc<ValidationLog>,
    /// The `Arc<ValidationLog>` handed to the messenger as user data; reclaimed on drop.
    log_ptr: *const ValidationLog,
}

// SAFETY: the raw pointer is only dereferenced by the messenger callback and reclaimed in Drop.
unsafe impl Send for Instance {}
// SAFETY: as for Send: no method reads the pointer, and the log it points to is itself Sync.
unsafe impl Sync for Instance {}

const LOADER_HELP: &str = "install the Vulkan loader and a driver: apt-get install libvulkan1 mesa-vulkan-drivers (lavapipe, a CPU driver)";

/// An error naming the first of `extra` (a window's surface extensions) no driver offers: the
/// loader would refuse it with a bare error code.
fn check_extensions(entry: &ash::Entry, extra: &[*const std::ffi::c_char]) -> Result<()> {
    if extra.is_empty() {
        return Ok(());
    }
    // SAFETY: the entry holds a loaded Vulkan loader; the query has no other precondition.
    let available = unsafe { entry.enumerate_instance_extension_properties(None) }
        .ctx("vkEnumerateInstanceExtensionProperties")?;
    for &name in extra {
        // SAFETY: the names are ash's (or ash-window's) static C strings.
        let name = unsafe { std::ffi::CStr::from_ptr(name) };
        if !available
            .iter()
            .any(|e| e.extension_name_as_c_str() == Ok(name))
        {
            return Err(Error::runtime(format!(
                "no Vulkan driver here offers {} (needed to show a window); litmus render works without one",
                name.to_string_lossy()
            )));
        }
    }
    Ok(())
}

impl Instance {
    /// The Vulkan instance (with the validation layer if `validate`, its messages to `log`).
    pub fn new(validate: bool, log: Arc<ValidationLog>) -> Result<Instance> {
        Instance::with_extensions(validate, log, &[])
    }

    /// An instance that also enables `extra` instance extensions (a window's surface ones).
    pub(crate) fn with_extensions(
        validate: bool,
        log: Arc<ValidationLog>,
        extra: &[*const std::ffi::c_char],
    ) -> Result<Instance> {
        // SAFETY: loading libvulkan.so.1 runs its initialisers; that is what it is for.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| {
            Error::no_device(format!(
                "cannot load the Vulkan loader libvulkan.so.1 ({e}): {LOADER_HELP}"
            ))
        })?;

        check_extensions(&entry, extra)?;
        let mut layers = Vec::new();
        let mut extensions = extra.to_vec();
        if validate {
            require_validation_layer(&entry)?;
            layers.push(VALIDATION_LAYER.as_ptr());
            extensions.push(ash::ext::debug_utils::NAME.as_ptr());
        }

        let app = vk::ApplicationInfo::default()
            .application_name(c"litmus")
            .application_version(vk::make_api_version(0, 0, 1, 0))
            .engine_name(c"litmus")
            .api_version(vk::API_VERSION_1_3);
        let severity = vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
            | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR;
        let types = vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
            | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
            | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE;
        let log_ptr = Arc::into_raw(log.clone());
        let mut messenger_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
            .message_severity(severity)
            .message_type(types)
            .pfn_user_callback(Some(on_validation_message))
            .user_data(log_ptr as *mut c_void);
        // Synchronization validation catches missing barriers; it is off by default in the layer.
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        let mut info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layers)
            .enabled_extension_names(&extensions);
        if validate {
            // Chained into instance creation so messages from vkCreateInstance itself are caught.
            info = info.push_next(&mut messenger_info).push_next(&mut features);
        }
        let raw = match super::fault::point("create_instance")
            // SAFETY: the create info's names, layers and chained structs (messenger info,
            // validation features) all live until the call returns.
            .and_then(|_| unsafe { entry.create_instance(&info, None) })
        {
            Ok(i) => i,
            Err(e) => {
                // SAFETY: no messenger holds the pointer (instance creation failed).
                drop(unsafe { Arc::from_raw(log_ptr) });
                return Err(instance_error(e));
            }
        };
        let with_layer = if validate {
            ", VK_LAYER_KHRONOS_validation"
        } else {
            ""
        };
        super::trace::trace!(
            "create Instance {} (Vulkan 1.3{with_layer})",
            super::trace::h(raw.handle())
        );
        let mut instance = Instance {
            entry,
            raw,
            debug: None,
            log,
            log_ptr,
        };
        if validate {
            instance.attach_messenger(&messenger_info)?;
        }
        Ok(instance)
    }

    /// The messenger that hands the layer's messages to the log, for the instance's lifetime
    /// (creation's messages came through the chained create info).
    fn attach_messenger(&mut self, info: &vk::DebugUtilsMessengerCreateInfoEXT) -> Result<()> {
        let du = ash::ext::debug_utils::Instance::new(&self.entry, &self.raw);
        let messenger = super::fault::point("create_debug_utils_messenger")
            // SAFETY: the instance is live and the callback's user data is the log this Instance
            // keeps alive until after the messenger is destroyed (see Drop).
            .and_then(|_| unsafe { du.create_debug_utils_messenger(info, None) })
            .ctx("vkCreateDebugUtilsMessengerEXT")?;
        super::trace::trace!(
            "create DebugUtilsMessengerEXT {} (warnings and errors)",
            super::trace::h(messenger)
        );
        self.debug = Some((du, messenger));
        Ok(())
    }

    pub(crate) fn validation(&self) -> &Arc<ValidationLog> {
        &self.log
    }

    /// Whether the validation layer is on.
    pub fn validating(&self) -> bool {
        self.debug.is_some()
    }
}

/// The validation layer is installed, or an error that says which package provides it.
fn require_validation_layer(entry: &ash::Entry) -> Result<()> {
    // SAFETY: the entry holds a loaded Vulkan loader; the query has no other precondition.
    let available = unsafe { entry.enumerate_instance_layer_properties() }
        .ctx("vkEnumerateInstanceLayerProperties")?;
    if available
        .iter()
        .any(|l| l.layer_name_as_c_str() == Ok(VALIDATION_LAYER))
    {
        return Ok(());
    }
    Err(Error::runtime(
        "validation requested but VK_LAYER_KHRONOS_validation is not installed: apt-get install vulkan-validationlayers",
    ))
}

/// vkCreateInstance's failure, with what to install when there is no driver at all.
fn instance_error(e: vk::Result) -> Error {
    match e {
        vk::Result::ERROR_INCOMPATIBLE_DRIVER => Error::no_device(format!(
            "no Vulkan 1.3 driver found (vkCreateInstance: {e}): {LOADER_HELP}"
        )),
        e => Error::Vulkan {
            what: "vkCreateInstance".into(),
            result: e,
        },
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: every device made from this instance is gone (a Context holds its Instance
        // and destroys its device first); the messenger goes before the instance it belongs to.
        unsafe {
            if let Some((du, m)) = self.debug.take() {
                du.destroy_debug_utils_messenger(m, None);
                super::trace::trace!("destroy DebugUtilsMessengerEXT {}", super::trace::h(m));
            }
            self.raw.destroy_instance(None);
            super::trace::trace!("destroy Instance {}", super::trace::h(self.raw.handle()));
            // SAFETY: the messenger that held this pointer is gone, and so is the instance.
            drop(Arc::from_raw(self.log_ptr));
        }
    }
}
