//! 2D images (the offscreen color and depth targets) with their views.

use ash::vk;
use gpu_allocator::MemoryLocation;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};

use std::sync::Arc;

use super::device::Context;
use crate::error::{Error, Result};

pub(crate) struct ImageDesc<'a> {
    pub name: &'a str,
    pub width: u32,
    pub height: u32,
    pub format: vk::Format,
    pub(crate) usage: vk::ImageUsageFlags,
    pub(crate) aspect: vk::ImageAspectFlags,
}

/// An image, its memory and its view, released on drop.
pub struct Image {
    pub(crate) raw: vk::Image,
    pub(crate) view: vk::ImageView,
    pub(crate) extent: vk::Extent2D,
    pub(crate) aspect: vk::ImageAspectFlags,
    pub name: String,
    allocation: Option<Allocation>,
    /// The context that made it (None for a placeholder).
    ctx: Option<Arc<Context>>,
}

impl Image {
    pub(crate) fn new(ctx: &Arc<Context>, desc: &ImageDesc) -> Result<Image> {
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
        let raw = ctx.create(
            "Image",
            format!("vkCreateImage ({})", desc.name),
            // SAFETY: the create info and everything it points to live until the call returns,
            // and the device outlives the object (its owner holds the Context).
            |d| unsafe { d.create_image(&info, None) },
            || {
                format!(
                    "{:?} {}x{} format={:?} usage={:?}",
                    desc.name, desc.width, desc.height, desc.format, desc.usage
                )
            },
        )?;
        // From here on, an error drops the image, which destroys what was made.
        let mut image = Image {
            raw,
            view: vk::ImageView::null(),
            extent: vk::Extent2D {
                width: desc.width,
                height: desc.height,
            },
            aspect: desc.aspect,
            name: desc.name.to_string(),
            allocation: None,
            ctx: Some(ctx.clone()),
        };
        image.back_and_view(ctx, desc)?;
        Ok(image)
    }

    /// Memory for the image, bound, and its view. On an error the caller destroys the image.
    fn back_and_view(&mut self, ctx: &Context, desc: &ImageDesc) -> Result<()> {
        let raw = self.raw;
        // SAFETY: raw is a live image of this device.
        let requirements = unsafe { ctx.device.get_image_memory_requirements(raw) };
        let allocation = ctx.allocate_memory(
            "image",
            raw,
            &AllocationCreateDesc {
                name: desc.name,
                requirements,
                location: MemoryLocation::GpuOnly,
                linear: false,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            },
        );
        let a = match allocation {
            Ok(a) => self.allocation.insert(a),
            Err(e) => {
                return Err(Error::runtime(format!(
                    "cannot allocate {} bytes for image {} ({}x{}): {e}; try a smaller --size",
                    requirements.size, desc.name, desc.width, desc.height
                )));
            }
        };
        super::fault::point("bind_image_memory")
            // SAFETY: the image is live and not yet bound; the allocation came from this device's
            // allocator for its requirements, and outlives the image (freed last in drop).
            .and_then(|_| unsafe { ctx.device.bind_image_memory(raw, a.memory(), a.offset()) })
            .map_err(|e| Error::Vulkan {
                what: format!("vkBindImageMemory ({})", desc.name),
                result: e,
            })?;
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(desc.format)
            .subresource_range(subresource_range(desc.aspect));
        self.view = ctx.create(
            "ImageView",
            format!("vkCreateImageView ({})", desc.name),
            // SAFETY: the image is live and bound to memory, and the view's format and aspect are
            // the image's own.
            |d| unsafe { d.create_image_view(&view_info, None) },
            || format!("of {} {:?}", super::trace::h(raw), desc.name),
        )?;
        Ok(())
    }
}

impl Drop for Image {
    /// Destroy the view and the image, then free the memory.
    fn drop(&mut self) {
        let Some(ctx) = self.ctx.take() else { return };
        let (raw, name) = (self.raw, format!("{:?}", self.name));
        // SAFETY: the handle is one this owner created and is about to forget; nothing in flight
        // uses it (the renderer waits for its frames before it releases their resources).
        ctx.destroy("ImageView", &mut self.view, &name, |d, v| unsafe {
            d.destroy_image_view(v, None)
        });
        // SAFETY: the view made of this image is destroyed just above; the image is this owner's
        // and idle.
        ctx.destroy("Image", &mut self.raw, &name, |d, i| unsafe {
            d.destroy_image(i, None)
        });
        if let Some(a) = self.allocation.take() {
            ctx.free_memory("image", raw, &self.name, a);
        }
    }
}

pub(crate) fn subresource_range(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange::default()
        .aspect_mask(aspect)
        .level_count(1)
        .layer_count(1)
}
