//! The half of Vulkan that puts a picture on a screen (`litmus view`): the swapchain of images
//! the window system shows on the window's surface (surface.rs), made for the window's size and
//! remade when it changes or the surface says it is out of date.

use std::sync::Arc;

use ash::vk;

use super::device::Context;
use super::owned::Owned;
use super::surface::Surface;
use super::trace::h;
use crate::error::{Error, Result, VkContext};

/// The present modes `--present-mode` takes, by name.
pub const PRESENT_MODES: [(&str, vk::PresentModeKHR); 4] = [
    ("fifo", vk::PresentModeKHR::FIFO),
    ("mailbox", vk::PresentModeKHR::MAILBOX),
    ("immediate", vk::PresentModeKHR::IMMEDIATE),
    ("fifo-relaxed", vk::PresentModeKHR::FIFO_RELAXED),
];

/// The present mode's name, as `--present-mode` takes it.
pub fn present_mode_name(m: vk::PresentModeKHR) -> &'static str {
    PRESENT_MODES
        .iter()
        .find(|(_, v)| *v == m)
        .map_or("other", |(n, _)| n)
}

/// The formats the picture may be shown in: 8-bit UNORM, so a blit from litmus's RGBA8 image
/// only reorders the channels and the window shows the very bytes `litmus render` writes (an
/// sRGB format would re-encode them).
const FORMATS: [vk::Format; 2] = [vk::Format::B8G8R8A8_UNORM, vk::Format::R8G8B8A8_UNORM];

/// The swapchain and a view of each of its images (the UI draws into them).
pub struct Swapchain {
    ctx: Arc<Context>,
    loader: ash::khr::swapchain::Device,
    raw: vk::SwapchainKHR,
    /// The swapchain's images.
    pub images: Vec<vk::Image>,
    pub(crate) views: Vec<Owned<vk::ImageView>>,
    /// Their format.
    pub format: vk::Format,
    pub(crate) extent: vk::Extent2D,
    /// How they are presented.
    pub present_mode: vk::PresentModeKHR,
}

/// What a swapchain is made for.
#[derive(Clone, Copy, Debug)]
pub struct SwapchainDesc {
    /// The window's client area in pixels (used where the surface leaves the size to us).
    pub width: u32,
    /// The height asked for.
    pub height: u32,
    /// The present mode asked for (FIFO when the surface lacks it).
    pub present_mode: vk::PresentModeKHR,
}

/// What a swapchain for `desc` on this surface will be: the surface's capabilities, the first
/// of FORMATS it offers (and the device can blit to), the extent and the image count; an error
/// if the present mode asked for is not offered.
struct Choice {
    caps: vk::SurfaceCapabilitiesKHR,
    format: vk::Format,
    extent: vk::Extent2D,
    count: u32,
}

fn choose(ctx: &Context, surface: &Surface, desc: &SwapchainDesc) -> Result<Choice> {
    let pd = ctx.physical;
    let (loader_s, s) = (&surface.loader, surface.raw);
    // SAFETY: the surface was made from this instance for a live window, and pd is a device of
    // the same instance.
    let caps = unsafe { loader_s.get_physical_device_surface_capabilities(pd, s) }
        .ctx("vkGetPhysicalDeviceSurfaceCapabilitiesKHR")?;
    // SAFETY: the surface was made from this instance for a live window, and pd is a device of
    // the same instance.
    let formats = unsafe { loader_s.get_physical_device_surface_formats(pd, s) }
        .ctx("vkGetPhysicalDeviceSurfaceFormatsKHR")?;
    // SAFETY: the surface was made from this instance for a live window, and pd is a device of
    // the same instance.
    let modes = unsafe { loader_s.get_physical_device_surface_present_modes(pd, s) }
        .ctx("vkGetPhysicalDeviceSurfacePresentModesKHR")?;
    let format = FORMATS
        .into_iter()
        .find(|f| {
            formats.iter().any(|sf| {
                sf.format == *f && sf.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR
            })
        })
        .ok_or_else(|| Error::Unsupported {
            feature: "VK_FORMAT_B8G8R8A8_UNORM or VK_FORMAT_R8G8B8A8_UNORM".into(),
            message: format!(
                "the window offers no 8-bit UNORM format to show litmus's pixels unchanged (it offers {:?})",
                formats.iter().map(|f| f.format).collect::<Vec<_>>()
            ),
        })?;
    // SAFETY: pd is a physical device of the live instance; the query has no other precondition.
    let props = unsafe {
        ctx.instance
            .raw
            .get_physical_device_format_properties(pd, format)
    };
    if !props
        .optimal_tiling_features
        .contains(vk::FormatFeatureFlags::BLIT_DST)
    {
        return Err(Error::Unsupported {
            feature: "VK_FORMAT_FEATURE_BLIT_DST_BIT".into(),
            message: format!(
                "{format:?} cannot be a blit destination on {}",
                ctx.device_name()
            ),
        });
    }
    if !modes.contains(&desc.present_mode) {
        return Err(Error::input(format!(
            "--present-mode {}: this window and device offer {}",
            present_mode_name(desc.present_mode),
            modes
                .iter()
                .map(|m| present_mode_name(*m))
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    let extent = if caps.current_extent.width != u32::MAX {
        caps.current_extent
    } else {
        vk::Extent2D {
            width: desc
                .width
                .clamp(caps.min_image_extent.width, caps.max_image_extent.width),
            height: desc
                .height
                .clamp(caps.min_image_extent.height, caps.max_image_extent.height),
        }
    };
    let mut count = caps.min_image_count + 1;
    if caps.max_image_count > 0 {
        count = count.min(caps.max_image_count);
    }
    Ok(Choice {
        caps,
        format,
        extent,
        count,
    })
}

impl Swapchain {
    /// Make a swapchain for the context's surface.
    pub fn new(ctx: &Arc<Context>, desc: &SwapchainDesc) -> Result<Swapchain> {
        Swapchain::create(ctx, desc, vk::SwapchainKHR::null())
    }

    /// Replace this swapchain with one for `desc` (a new size): the old one is handed to the
    /// driver as `oldSwapchain` (a window may have one swapchain at a time otherwise:
    /// ERROR_NATIVE_WINDOW_IN_USE_KHR) and destroyed once the new one exists. Nothing may be
    /// using its images (the caller waits).
    pub fn remake(&mut self, desc: &SwapchainDesc) -> Result<()> {
        let new = Swapchain::create(&self.ctx, desc, self.raw)?;
        *self = new;
        Ok(())
    }

    fn create(
        ctx: &Arc<Context>,
        desc: &SwapchainDesc,
        old_raw: vk::SwapchainKHR,
    ) -> Result<Swapchain> {
        let surface = ctx.surface.as_ref().ok_or_else(|| {
            Error::runtime("internal: a swapchain needs a context made for a window")
        })?;
        let s = surface.raw;
        let Choice {
            caps,
            format,
            extent,
            count,
        } = choose(ctx, surface, desc)?;
        let loader = ash::khr::swapchain::Device::new(&ctx.instance.raw, &ctx.device);
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(s)
            .min_image_count(count)
            .image_format(format)
            .image_color_space(vk::ColorSpaceKHR::SRGB_NONLINEAR)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::COLOR_ATTACHMENT)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(vk::CompositeAlphaFlagsKHR::OPAQUE)
            .present_mode(desc.present_mode)
            .clipped(true)
            .old_swapchain(old_raw);
        let raw = ctx.create(
            "SwapchainKHR",
            "vkCreateSwapchainKHR",
            // SAFETY: the surface is live and supported by the queue family (checked at open);
            // the old swapchain, if any, is retired by this call and destroyed only after the
            // device drained.
            |_| unsafe { loader.create_swapchain(&info, None) },
            || {
                format!(
                    "({}x{} {format:?}, {count} images, {})",
                    extent.width,
                    extent.height,
                    present_mode_name(desc.present_mode)
                )
            },
        )?;
        let mut chain = Swapchain {
            ctx: ctx.clone(),
            loader,
            raw,
            images: Vec::new(),
            views: Vec::new(),
            format,
            extent,
            present_mode: desc.present_mode,
        };
        chain.images =
            // SAFETY: raw is the swapchain just created.
            unsafe { chain.loader.get_swapchain_images(raw) }.ctx("vkGetSwapchainImagesKHR")?;
        for (i, &image) in chain.images.iter().enumerate() {
            let view_info = vk::ImageViewCreateInfo::default()
                .image(image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(format)
                .subresource_range(super::image::subresource_range(vk::ImageAspectFlags::COLOR));
            chain.views.push(Owned::create(
                ctx,
                "ImageView",
                format!("vkCreateImageView (swapchain image {i})"),
                // SAFETY: the image is one of this swapchain's, in the format the swapchain was
                // made with.
                |d| unsafe { d.create_image_view(&view_info, None) },
                || format!("(swapchain image {i})"),
                // SAFETY: the views are dropped before the swapchain, after the presenter drained
                // (Swapchain's Drop).
                |d, v| unsafe { d.destroy_image_view(v, None) },
            )?);
        }
        Ok(chain)
    }

    /// "swapchain: 3 images 800x600, present mode FIFO", for the viewer's panel.
    pub fn describe(&self) -> String {
        format!(
            "swapchain: {} images {}x{}, present mode {}",
            self.images.len(),
            self.extent.width,
            self.extent.height,
            present_mode_name(self.present_mode)
        )
    }

    /// The next image to draw into, signalling `acquired` when the window system is done with
    /// it; None when the swapchain is out of date (remake it).
    pub fn acquire(&self, acquired: vk::Semaphore) -> Result<Option<(u32, bool)>> {
        // SAFETY: the swapchain is live; the semaphore is unsignalled with no pending wait (the
        // frame's last use of it was waited for).
        let r = super::fault::point("acquire_next_image").and_then(|_| unsafe {
            self.loader
                .acquire_next_image(self.raw, u64::MAX, acquired, vk::Fence::null())
        });
        match r {
            Ok((index, suboptimal)) => Ok(Some((index, suboptimal))),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(None),
            Err(e) => Err(e).ctx("vkAcquireNextImageKHR"),
        }
    }

    /// Present image `index` once `rendered` is signalled; false when the swapchain is out of
    /// date or suboptimal (remake it).
    pub fn present(&self, index: u32, rendered: vk::Semaphore) -> Result<bool> {
        let waits = [rendered];
        let chains = [self.raw];
        let indices = [index];
        let info = vk::PresentInfoKHR::default()
            .wait_semaphores(&waits)
            .swapchains(&chains)
            .image_indices(&indices);
        super::trace::trace!("present SwapchainKHR {} image {index}", h(self.raw));
        // SAFETY: the image was acquired and the submission that signals rendered is queued
        // before; the queue is used from this thread only.
        match unsafe { self.loader.queue_present(self.ctx.queue, &info) } {
            Ok(suboptimal) => Ok(!suboptimal),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(false),
            Err(e) => Err(e).ctx("vkQueuePresentKHR"),
        }
    }
}

impl Drop for Swapchain {
    fn drop(&mut self) {
        // The views go first (they are of the swapchain's images), then the swapchain.
        self.views.clear();
        let loader = &self.loader;
        self.ctx
            // SAFETY: the presenter drained the device before the swapchain is dropped, and its
            // views are gone.
            .destroy("SwapchainKHR", &mut self.raw, "", |_, s| unsafe {
                loader.destroy_swapchain(s, None)
            });
    }
}
