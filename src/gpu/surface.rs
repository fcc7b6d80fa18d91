//! A window's surface (`litmus view`): an instance object, owned by the context, made from the
//! window's handles with the instance extensions its window system needs. The swapchain shown
//! on it is swapchain.rs's.

use ash::vk;
use raw_window_handle::{RawDisplayHandle, RawWindowHandle};

use super::instance::Instance;
use super::trace::h;
use crate::error::{Error, Result, VkContext};

/// A window's handles, as winit gives them.
#[derive(Clone, Copy, Debug)]
pub struct WindowHandles {
    pub(crate) display: RawDisplayHandle,
    pub(crate) window: RawWindowHandle,
}

impl WindowHandles {
    /// The same window through XCB where winit gave Xlib handles: both drivers here offer
    /// VK_KHR_xcb_surface, SwiftShader (Chromium's build) no xlib one, and an Xlib display
    /// has an XCB connection underneath (XGetXCBConnection, libX11-xcb, which winit loads too).
    pub fn preferring_xcb(self) -> Result<WindowHandles> {
        use raw_window_handle::{XcbDisplayHandle, XcbWindowHandle};
        let (RawDisplayHandle::Xlib(d), RawWindowHandle::Xlib(w)) = (self.display, self.window)
        else {
            return Ok(self);
        };
        let (Some(display), Some(window)) = (d.display, std::num::NonZeroU32::new(w.window as u32))
        else {
            return Ok(self);
        };
        type GetConnection = unsafe extern "C" fn(*mut std::ffi::c_void) -> *mut std::ffi::c_void;
        static LIB: std::sync::OnceLock<std::result::Result<libloading::Library, String>> =
            std::sync::OnceLock::new();
        let lib = LIB
            .get_or_init(|| {
                // SAFETY: loading a system library (libX11's own, with no initialisers that
                // matter); it stays loaded for the process (static).
                unsafe { libloading::Library::new("libX11-xcb.so.1") }.map_err(|e| e.to_string())
            })
            .as_ref()
            .map_err(|e| {
                Error::runtime(format!(
                    "cannot load libX11-xcb.so.1 ({e}): apt-get install libx11-xcb1"
                ))
            })?;
        // SAFETY: XGetXCBConnection takes the Display* winit made and returns its connection.
        let connection = unsafe {
            let get: libloading::Symbol<GetConnection> = lib
                .get(b"XGetXCBConnection\0")
                .map_err(|e| Error::runtime(format!("libX11-xcb has no XGetXCBConnection: {e}")))?;
            get(display.as_ptr())
        };
        let Some(connection) = std::ptr::NonNull::new(connection) else {
            return Ok(self);
        };
        Ok(WindowHandles {
            display: RawDisplayHandle::Xcb(XcbDisplayHandle::new(Some(connection), d.screen)),
            window: RawWindowHandle::Xcb(XcbWindowHandle::new(window)),
        })
    }
}

/// The instance extensions a surface for this display needs (VK_KHR_surface and the window
/// system's own: xlib, xcb or wayland).
pub(crate) fn instance_extensions(w: WindowHandles) -> Result<&'static [*const std::ffi::c_char]> {
    ash_window::enumerate_required_extensions(w.display).map_err(|e| {
        Error::runtime(format!(
            "this window system has no Vulkan surface extension ({e}); litmus render works without a window"
        ))
    })
}

/// The window's VkSurfaceKHR, destroyed with it.
pub struct Surface {
    pub(crate) loader: ash::khr::surface::Instance,
    pub(crate) raw: vk::SurfaceKHR,
}

impl Surface {
    pub(crate) fn new(instance: &Instance, w: WindowHandles) -> Result<Surface> {
        let loader = ash::khr::surface::Instance::new(&instance.entry, &instance.raw);
        let raw = super::fault::point("create_surface")
            // SAFETY: the handles are the live window's, which outlives the context (view.rs).
            .and_then(|_| unsafe {
                ash_window::create_surface(
                    &instance.entry,
                    &instance.raw,
                    w.display,
                    w.window,
                    None,
                )
            })
            .ctx("vkCreate*SurfaceKHR (the window)")?;
        super::trace::trace!("create SurfaceKHR {} (the window)", h(raw));
        Ok(Surface { loader, raw })
    }

    /// An error unless the device's queue family can present to this surface.
    pub(crate) fn check_support(
        &self,
        pd: vk::PhysicalDevice,
        family: u32,
        name: &str,
    ) -> Result<()> {
        // SAFETY: the surface was made from this instance for a live window, and pd is a device
        // of the same instance.
        let ok = unsafe {
            self.loader
                .get_physical_device_surface_support(pd, family, self.raw)
        }
        .ctx("vkGetPhysicalDeviceSurfaceSupportKHR")?;
        if ok {
            Ok(())
        } else {
            Err(Error::Unsupported {
                feature: "vkGetPhysicalDeviceSurfaceSupportKHR".into(),
                message: format!(
                    "device {name} cannot present to this window (its queue family {family} has no surface support); choose another with --device"
                ),
            })
        }
    }
}

impl Drop for Surface {
    fn drop(&mut self) {
        // SAFETY: the Context that used the surface (its swapchains included) is dropped before
        // the Surface it owns; the instance outlives both.
        unsafe { self.loader.destroy_surface(self.raw, None) };
        super::trace::trace!("destroy SurfaceKHR {}", h(self.raw));
    }
}
