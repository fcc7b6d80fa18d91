//! Synchronization2 barriers: each names the stages and accesses it orders, nothing broader.

use ash::vk;

use super::image::subresource_range;

/// Flags for the trace: `NONE` rather than an empty string.
fn flags(f: impl std::fmt::Debug) -> String {
    let s = format!("{f:?}");
    if s.is_empty() { "NONE".into() } else { s }
}

/// A layout transition (and memory dependency) for one whole image.
#[allow(clippy::too_many_arguments)]
pub fn image(
    image: vk::Image,
    aspect: vk::ImageAspectFlags,
    old: vk::ImageLayout,
    new: vk::ImageLayout,
    src_stage: vk::PipelineStageFlags2,
    src_access: vk::AccessFlags2,
    dst_stage: vk::PipelineStageFlags2,
    dst_access: vk::AccessFlags2,
) -> vk::ImageMemoryBarrier2<'static> {
    crate::trace!(
        "    barrier image {}: {old:?} -> {new:?}, {}/{} -> {}/{}",
        super::trace::h(image),
        flags(src_stage),
        flags(src_access),
        flags(dst_stage),
        flags(dst_access)
    );
    vk::ImageMemoryBarrier2::default()
        .image(image)
        .subresource_range(subresource_range(aspect))
        .old_layout(old)
        .new_layout(new)
        .src_stage_mask(src_stage)
        .src_access_mask(src_access)
        .dst_stage_mask(dst_stage)
        .dst_access_mask(dst_access)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
}

/// A memory dependency on a whole buffer.
pub fn buffer(
    buffer: vk::Buffer,
    src_stage: vk::PipelineStageFlags2,
    src_access: vk::AccessFlags2,
    dst_stage: vk::PipelineStageFlags2,
    dst_access: vk::AccessFlags2,
) -> vk::BufferMemoryBarrier2<'static> {
    crate::trace!(
        "    barrier buffer {}: {}/{} -> {}/{}",
        super::trace::h(buffer),
        flags(src_stage),
        flags(src_access),
        flags(dst_stage),
        flags(dst_access)
    );
    vk::BufferMemoryBarrier2::default()
        .buffer(buffer)
        .offset(0)
        .size(vk::WHOLE_SIZE)
        .src_stage_mask(src_stage)
        .src_access_mask(src_access)
        .dst_stage_mask(dst_stage)
        .dst_access_mask(dst_access)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
}
