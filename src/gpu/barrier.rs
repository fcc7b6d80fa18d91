//! Synchronization2 barriers, described by what comes before and what comes after: each side is
//! an `Access` (the stages, the accesses they make, and for an image its layout), so a barrier
//! names exactly the work it orders, nothing broader. The accesses litmus uses are named here.

use ash::vk;

use super::image::subresource_range;

/// One side of a dependency: pipeline stages, the memory accesses they make, and (for an image)
/// the layout the image is in for them.
#[derive(Clone, Copy, Debug)]
pub struct Access {
    pub stage: vk::PipelineStageFlags2,
    pub access: vk::AccessFlags2,
    pub layout: vk::ImageLayout,
}

const fn access(
    stage: vk::PipelineStageFlags2,
    access: vk::AccessFlags2,
    layout: vk::ImageLayout,
) -> Access {
    Access {
        stage,
        access,
        layout,
    }
}

/// A copy writing its destination (buffer uploads).
pub const COPY_WRITE: Access = access(
    vk::PipelineStageFlags2::COPY,
    vk::AccessFlags2::TRANSFER_WRITE,
    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
);
/// A copy reading its source (readbacks).
pub const COPY_READ: Access = access(
    vk::PipelineStageFlags2::COPY,
    vk::AccessFlags2::TRANSFER_READ,
    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
);
/// The vertex input stage reading vertex and index buffers.
pub const VERTEX_INPUT: Access = access(
    vk::PipelineStageFlags2::from_raw(
        vk::PipelineStageFlags2::VERTEX_ATTRIBUTE_INPUT.as_raw()
            | vk::PipelineStageFlags2::INDEX_INPUT.as_raw(),
    ),
    vk::AccessFlags2::from_raw(
        vk::AccessFlags2::VERTEX_ATTRIBUTE_READ.as_raw() | vk::AccessFlags2::INDEX_READ.as_raw(),
    ),
    vk::ImageLayout::UNDEFINED,
);
/// The host reading mapped memory.
pub const HOST_READ: Access = access(
    vk::PipelineStageFlags2::HOST,
    vk::AccessFlags2::HOST_READ,
    vk::ImageLayout::UNDEFINED,
);
/// Rendering writing a color attachment.
pub const COLOR_WRITE: Access = access(
    vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
    vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
    vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
);
/// The depth test writing the depth attachment (late fragment tests: after shading).
pub const DEPTH_WRITE: Access = access(
    vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
    vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
    vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
);
/// The depth test reading and writing the depth attachment, early and late.
pub const DEPTH_TEST: Access = access(
    vk::PipelineStageFlags2::from_raw(
        vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS.as_raw()
            | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS.as_raw(),
    ),
    vk::AccessFlags2::from_raw(
        vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ.as_raw()
            | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE.as_raw(),
    ),
    vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
);

/// Flags for the trace: `NONE` rather than an empty string.
fn flags(f: impl std::fmt::Debug) -> String {
    let s = format!("{f:?}");
    if s.is_empty() { "NONE".into() } else { s }
}

fn scopes(before: Access, after: Access) -> String {
    format!(
        "{}/{} -> {}/{}",
        flags(before.stage),
        flags(before.access),
        flags(after.stage),
        flags(after.access)
    )
}

/// A layout transition (and memory dependency) for one whole image, from `before.layout` to
/// `after.layout`.
pub fn image(
    image: vk::Image,
    aspect: vk::ImageAspectFlags,
    before: Access,
    after: Access,
) -> vk::ImageMemoryBarrier2<'static> {
    crate::trace!(
        "    barrier image {}: {:?} -> {:?}, {}",
        super::trace::h(image),
        before.layout,
        after.layout,
        scopes(before, after)
    );
    vk::ImageMemoryBarrier2::default()
        .image(image)
        .subresource_range(subresource_range(aspect))
        .old_layout(before.layout)
        .new_layout(after.layout)
        .src_stage_mask(before.stage)
        .src_access_mask(before.access)
        .dst_stage_mask(after.stage)
        .dst_access_mask(after.access)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
}

/// A memory dependency on a whole buffer (layouts do not apply).
pub fn buffer(
    buffer: vk::Buffer,
    before: Access,
    after: Access,
) -> vk::BufferMemoryBarrier2<'static> {
    crate::trace!(
        "    barrier buffer {}: {}",
        super::trace::h(buffer),
        scopes(before, after)
    );
    vk::BufferMemoryBarrier2::default()
        .buffer(buffer)
        .offset(0)
        .size(vk::WHOLE_SIZE)
        .src_stage_mask(before.stage)
        .src_access_mask(before.access)
        .dst_stage_mask(after.stage)
        .dst_access_mask(after.access)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
}
