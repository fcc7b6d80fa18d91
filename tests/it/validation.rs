//! The validation layer is really on in the tests: an invalid call is caught and counted.

use std::sync::Arc;

use ash::vk;
use litmus::gpu::{Context, DeviceChoice, ValidationLog};

#[test]
fn an_invalid_call_is_reported_and_counted() {
    let log = Arc::new(ValidationLog::default());
    {
        let ctx = Context::new(true, &DeviceChoice::First, log.clone()).expect("context");
        // size 0 violates VUID-VkBufferCreateInfo-size-00912.
        let info = vk::BufferCreateInfo::default()
            .size(0)
            .usage(vk::BufferUsageFlags::UNIFORM_BUFFER);
        // SAFETY: a live device; the invalid size is the point (the layer reports it).
        if let Ok(b) = unsafe { ctx.device.create_buffer(&info, None) } {
            // SAFETY: the buffer was just made and is in no use.
            unsafe { ctx.device.destroy_buffer(b, None) };
        }
    }
    assert!(log.count() >= 1, "the layer said nothing");
    assert!(
        log.messages().iter().any(|m| m.contains("00912")),
        "{:?}",
        log.messages()
    );
}

#[test]
fn a_clean_context_reports_nothing() {
    let log = Arc::new(ValidationLog::default());
    drop(Context::new(true, &DeviceChoice::First, log.clone()).expect("context"));
    assert_eq!(log.count(), 0, "{:?}", log.messages());
}
