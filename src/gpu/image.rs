//! 2D images (the offscreen color and depth targets) with their views.

use ash::vk;
use gpu_allocator::MemoryLocation;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};

use super::device::Context;
use super::trace::h;
use crate::error::{Error, Result, VkContext};

pub struct ImageDesc<'a> {
    pub name: &'a str,
    pub width: u32,
    pub height: u32,
    pub format: vk::Format,
    pub usage: vk::ImageUsageFlags,
    pub aspect: vk::ImageAspectFlags,
}

pub struct Image {
    pub raw: vk::Image,
    pub view: vk::ImageView,
    pub format: vk::Format,
    pub extent: vk::Extent2D,
    pub aspect: vk::ImageAspectFlags,
    pub name: String,
    allocation: Option<Allocation>,
}

impl Image {
    /// A placeholder that owns nothing (destroying it does nothing).
    pub fn null() -> Image {
        Image {
            raw: vk::Image::null(),
            view: vk::ImageView::null(),
            format: vk::Format::UNDEFINED,
            extent: vk::Extent2D::default(),
            aspect: vk::ImageAspectFlags::empty(),
            name: String::new(),
            allocation: None,
        }
    }

    pub fn new(ctx: &Context, desc: &ImageDesc) -> Result<Image> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(vk::Extent3D {
                width: desc.width,
                height: desc.height,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        let raw = super::fault::point("create_image")
            .and_then(|_| unsafe { ctx.device.create_image(&info, None) })
            .ctx(format!("vkCreateImage ({})", desc.name))?;
        crate::trace!(
            "create Image {} {:?} {}x{} format={:?} usage={:?}",
            h(raw),
            desc.name,
            desc.width,
            desc.height,
            desc.format,
            desc.usage
        );
        ctx.ledger.created("Image");
        let mut image = Image {
            raw,
            view: vk::ImageView::null(),
            format: desc.format,
            extent: vk::Extent2D {
                width: desc.width,
                height: desc.height,
            },
            aspect: desc.aspect,
            name: desc.name.to_string(),
            allocation: None,
        };
        let requirements = unsafe { ctx.device.get_image_memory_requirements(raw) };
        // An injected fault stands in for the allocator's answer: nothing is allocated then.
        let allocation = super::fault::point("allocate image memory")
            .map_err(|e| gpu_allocator::AllocationError::Internal(e.to_string()))
            .and_then(|_| {
                ctx.allocator().allocate(&AllocationCreateDesc {
                    name: desc.name,
                    requirements,
                    location: MemoryLocation::GpuOnly,
                    linear: false,
                    allocation_scheme: AllocationScheme::GpuAllocatorManaged,
                })
            });
        match allocation {
            Ok(a) => {
                crate::trace!(
                    "allocate Memory for image {} {:?} size={} (gpu-allocator)",
                    h(raw),
                    desc.name,
                    a.size()
                );
                image.allocation = Some(a);
            }
            Err(e) => {
                image.destroy(ctx);
                return Err(Error::runtime(format!(
                    "cannot allocate {} bytes for image {} ({}x{}): {e}; try a smaller --size",
                    requirements.size, desc.name, desc.width, desc.height
                )));
            }
        }
        let a = image.allocation.as_ref().expect("just set");
        if let Err(e) = super::fault::point("bind_image_memory")
            .and_then(|_| unsafe { ctx.device.bind_image_memory(raw, a.memory(), a.offset()) })
        {
            image.destroy(ctx);
            return Err(Error::Vulkan {
                what: format!("vkBindImageMemory ({})", desc.name),
                result: e,
            });
        }
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(desc.format)
            .subresource_range(subresource_range(desc.aspect));
        match super::fault::point("create_image_view")
            .and_then(|_| unsafe { ctx.device.create_image_view(&view_info, None) })
        {
            Ok(v) => {
                ctx.ledger.created("ImageView");
                crate::trace!("create ImageView {} of {} {:?}", h(v), h(raw), desc.name);
                image.view = v;
            }
            Err(e) => {
                image.destroy(ctx);
                return Err(Error::Vulkan {
                    what: format!("vkCreateImageView ({})", desc.name),
                    result: e,
                });
            }
        }
        Ok(image)
    }

    /// Destroy view, image and memory. Safe to call twice.
    pub fn destroy(&mut self, ctx: &Context) {
        let raw = self.raw;
        unsafe {
            if self.view != vk::ImageView::null() {
                ctx.device.destroy_image_view(self.view, None);
                ctx.ledger.destroyed("ImageView");
                crate::trace!("destroy ImageView {} {:?}", h(self.view), self.name);
                self.view = vk::ImageView::null();
            }
            if self.raw != vk::Image::null() {
                ctx.device.destroy_image(self.raw, None);
                ctx.ledger.destroyed("Image");
                crate::trace!("destroy Image {} {:?}", h(self.raw), self.name);
                self.raw = vk::Image::null();
            }
        }
        if let Some(a) = self.allocation.take() {
            if let Err(e) = ctx.allocator().free(a) {
                log::error!("freeing image {}: {e}", self.name);
            }
            crate::trace!("free Memory for image {} {:?}", h(raw), self.name);
        }
    }
}

pub fn subresource_range(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange::default()
        .aspect_mask(aspect)
        .level_count(1)
        .layer_count(1)
}
