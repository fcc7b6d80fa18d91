//! Synchronization2 barriers, described by what comes before and what comes after: each side is
//! an `Access` (the stages, the accesses they make, and for an image its layout), so a barrier
//! names exactly the work it orders, nothing broader. The accesses litmus uses are named here.

use ash::vk;

use super::image::subresource_range;

/// One side of a dependency: pipeline stages, the memory accesses they make, and (for an image)
/// the layout the image is in for them.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Access {
    pub(crate) stage: vk::PipelineStageFlags2,
    pub(crate) access: vk::AccessFlags2,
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

// The stages, accesses and layouts, short: each access below is one line of the table.
use vk::AccessFlags2 as A;
use vk::ImageLayout as L;
use vk::PipelineStageFlags2 as S;

/// A copy writing its destination (buffer uploads).
pub(crate) const COPY_WRITE: Access = access(S::COPY, A::TRANSFER_WRITE, L::TRANSFER_DST_OPTIMAL);
/// A copy reading its source (readbacks).
pub(crate) const COPY_READ: Access = access(S::COPY, A::TRANSFER_READ, L::TRANSFER_SRC_OPTIMAL);
/// The vertex input stage reading vertex and index buffers.
pub(crate) const VERTEX_INPUT: Access = access(
    S::from_raw(S::VERTEX_ATTRIBUTE_INPUT.as_raw() | S::INDEX_INPUT.as_raw()),
    A::from_raw(A::VERTEX_ATTRIBUTE_READ.as_raw() | A::INDEX_READ.as_raw()),
    L::UNDEFINED,
);
/// The host reading mapped memory.
pub(crate) const HOST_READ: Access = access(S::HOST, A::HOST_READ, L::UNDEFINED);
/// Rendering writing a color attachment.
pub(crate) const COLOR_WRITE: Access = access(
    S::COLOR_ATTACHMENT_OUTPUT,
    A::COLOR_ATTACHMENT_WRITE,
    L::COLOR_ATTACHMENT_OPTIMAL,
);
/// The depth test writing the depth attachment (late fragment tests: after shading).
pub(crate) const DEPTH_WRITE: Access = access(
    S::LATE_FRAGMENT_TESTS,
    A::DEPTH_STENCIL_ATTACHMENT_WRITE,
    L::DEPTH_ATTACHMENT_OPTIMAL,
);
/// The depth test reading and writing the depth attachment, early and late.
pub(crate) const DEPTH_TEST: Access = access(
    S::from_raw(S::EARLY_FRAGMENT_TESTS.as_raw() | S::LATE_FRAGMENT_TESTS.as_raw()),
    A::from_raw(
        A::DEPTH_STENCIL_ATTACHMENT_READ.as_raw() | A::DEPTH_STENCIL_ATTACHMENT_WRITE.as_raw(),
    ),
    L::DEPTH_ATTACHMENT_OPTIMAL,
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

/// The fields an image and a buffer barrier share (two ash types, no common trait): the scopes
/// of `before` and `after`, and no queue family transfer.
macro_rules! scoped {
    ($barrier:expr, $before:expr, $after:expr) => {
        $barrier
            .src_stage_mask($before.stage)
            .src_access_mask($before.access)
            .dst_stage_mask($after.stage)
            .dst_access_mask($after.access)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
    };
}

/// A layout transition (and memory dependency) for one whole image, from `before.layout` to
/// `after.layout`.
pub(crate) fn image(
    image: vk::Image,
    aspect: vk::ImageAspectFlags,
    before: Access,
    after: Access,
) -> vk::ImageMemoryBarrier2<'static> {
    super::trace::trace!(
        "    barrier image {}: {:?} -> {:?}, {}",
        super::trace::h(image),
        before.layout,
        after.layout,
        scopes(before, after)
    );
    let barrier = vk::ImageMemoryBarrier2::default()
        .image(image)
        .subresource_range(subresource_range(aspect))
        .old_layout(before.layout)
        .new_layout(after.layout);
    scoped!(barrier, before, after)
}

/// A memory dependency on a whole buffer (layouts do not apply).
pub(crate) fn buffer(
    buffer: vk::Buffer,
    before: Access,
    after: Access,
) -> vk::BufferMemoryBarrier2<'static> {
    super::trace::trace!(
        "    barrier buffer {}: {}",
        super::trace::h(buffer),
        scopes(before, after)
    );
    let barrier = vk::BufferMemoryBarrier2::default()
        .buffer(buffer)
        .offset(0)
        .size(vk::WHOLE_SIZE);
    scoped!(barrier, before, after)
}
