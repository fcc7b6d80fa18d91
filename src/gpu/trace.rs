//! `--trace`: an ordered, readable log of every Vulkan object created and destroyed and every
//! command recorded (with sizes, formats, layouts and barriers). Quiet unless enabled.

use std::io::Write;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

static ENABLED: AtomicBool = AtomicBool::new(false);
static SINK: Mutex<Option<Box<dyn Write + Send>>> = Mutex::new(None);

/// Send the trace to `sink` (stderr, or a file) from now on.
pub fn enable(sink: Box<dyn Write + Send>) {
    *SINK.lock().unwrap_or_else(|p| p.into_inner()) = Some(sink);
    ENABLED.store(true, Ordering::SeqCst);
}

pub(crate) fn enabled() -> bool {
    ENABLED.load(Ordering::Relaxed)
}

/// Write one line (use the `trace!` macro).
pub(crate) fn line(args: std::fmt::Arguments) {
    if let Some(w) = SINK.lock().unwrap_or_else(|p| p.into_inner()).as_mut() {
        let _ = writeln!(w, "{args}");
        let _ = w.flush();
    }
}

/// `trace!("create Buffer {:#x} ...", ...)`: one line of the trace, formatted only when enabled.
/// The Vulkan code's own (`super::trace::trace!` in gpu/), not the library's API.
macro_rules! trace {
    ($($arg:tt)*) => {
        if $crate::gpu::trace::enabled() {
            $crate::gpu::trace::line(format_args!($($arg)*));
        }
    };
}
pub(crate) use trace;

/// A handle as the trace prints it.
pub(crate) fn h<H: ash::vk::Handle>(handle: H) -> String {
    format!("{:#x}", handle.as_raw())
}
