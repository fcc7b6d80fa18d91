//! RenderDoc frame captures (`render --capture FRAME.rdc`, `dump --capture-frame N`) through
//! RenderDoc's in-application API. litmus neither links nor requires RenderDoc: the library
//! (Debian's librenderdoc) is loaded at run time, before the Vulkan instance exists, so the
//! loader enables RenderDoc's implicit capture layer (VK_LAYER_RENDERDOC_Capture) for it; the
//! `renderdoc` crate then wraps the API. Without the library a capture is a clear error.

use std::path::{Path, PathBuf};

use ash::vk;
use ash::vk::Handle;
use renderdoc::{RenderDoc, V141};

use crate::error::{Error, Result};

/// The library loaded; LITMUS_RENDERDOC names another (RenderDoc's release tarball unpacked
/// elsewhere: /opt/renderdoc/lib/librenderdoc.so).
const LIBRARY: &str = "librenderdoc.so";

pub(crate) struct Capture {
    api: RenderDoc<V141>,
    /// Where RenderDoc writes (its own names, `litmus_frameN.rdc`); the capture is moved to
    /// `out` when complete. Removed when the capture is dropped.
    _staging: crate::files::Scratch,
    out: PathBuf,
}

/// RenderDoc's device pointer for a Vulkan instance (RENDERDOC_DEVICEPOINTER_FROM_VKINSTANCE):
/// the dispatch table pointer a dispatchable handle points to.
fn device_pointer(instance: vk::Instance) -> *const std::ffi::c_void {
    let handle = instance.as_raw() as *const *const std::ffi::c_void;
    // SAFETY: a live VkInstance is a pointer to its loader dispatch table pointer.
    unsafe { *handle }
}

impl Capture {
    /// Load RenderDoc into this process, to capture one frame into `out`. Must be called before
    /// the Vulkan instance is created.
    pub(crate) fn load(out: &Path) -> Result<Capture> {
        let library = std::env::var("LITMUS_RENDERDOC").unwrap_or_else(|_| LIBRARY.into());
        // SAFETY: loading RenderDoc runs its initialisers, which install its hooks: that is
        // what it is for. The library stays loaded for the life of the process.
        let lib = unsafe { libloading::Library::new(&library) }.map_err(|e| {
            Error::runtime(format!(
                "--capture: cannot load RenderDoc ({e}); apt-get install librenderdoc (and qrenderdoc or renderdoccmd to open captures), or set LITMUS_RENDERDOC to its librenderdoc.so"
            ))
        })?;
        std::mem::forget(lib);
        let mut api = RenderDoc::<V141>::new().map_err(|e| {
            Error::runtime(format!(
                "--capture: {LIBRARY} loaded but its API did not: {e}"
            ))
        })?;
        let staging = crate::files::Scratch::new("capture")?;
        api.set_capture_file_path_template(staging.path().join("litmus"));
        Ok(Capture {
            api,
            _staging: staging,
            out: out.to_path_buf(),
        })
    }

    /// Begin capturing: the Vulkan calls from here to `finish` are recorded.
    pub(crate) fn start(&mut self, instance: vk::Instance) {
        self.api
            .start_frame_capture(device_pointer(instance), std::ptr::null());
    }

    /// End the capture, write it to the output path (atomically: RenderDoc writes its own file,
    /// which is renamed into place) and return the path.
    pub(crate) fn finish(&mut self, instance: vk::Instance) -> Result<PathBuf> {
        self.api
            .end_frame_capture(device_pointer(instance), std::ptr::null());
        let n = self.api.get_num_captures();
        let Some((path, _)) = n.checked_sub(1).and_then(|i| self.api.get_capture(i)) else {
            return Err(Error::runtime(
                "--capture: RenderDoc recorded no capture (is its capture layer enabled? see docs/study.md)",
            ));
        };
        let bytes = std::fs::read(&path)
            .map_err(|e| Error::runtime(format!("--capture: {}: {e}", path.display())))?;
        crate::pixels::write_complete(&self.out, &bytes)?;
        let _ = std::fs::remove_file(&path);
        Ok(self.out.clone())
    }
}
