//! The Vulkan backend, one file per concern: instance (loader, validation), physical (what each
//! device offers, which is chosen), device (the logical device, queue, allocator, the one creation helper), ledger (live objects), submit (command
//! buffers, fences), buffer, upload (bounded staging), geometry (the meshes' buffers), image, shader (the embedded SPIR-V), glsl and function (the lighting function compiled at run
//! time: a user's `--shader`, the catalogue's mistakes), pipeline, pipeline_cache (persistent, per device), barrier, frame (per-frame-slot resources),
//! uniforms (packing), record (a frame's commands), readback, renderer (orchestration), layout
//! (the uniform blocks); surface (a window's surface), swapchain and present (showing a
//! rendered frame in it) for `litmus view`. It must not know about files, the command line or the CPU model; it
//! takes a `Prepared` scene and gives back pixels.

pub(crate) mod barrier;
pub(crate) mod buffer;
pub(crate) mod capture;
pub(crate) mod device;
pub mod dispatch;
pub(crate) mod fault;
pub(crate) mod frame;
pub(crate) mod function;
pub(crate) mod geometry;
pub(crate) mod glsl;
pub(crate) mod image;
pub mod instance;
pub(crate) mod layout;
pub(crate) mod ledger;
pub(crate) mod loop_limit;
pub mod mutant;
pub(crate) mod owned;
pub mod physical;
pub(crate) mod pipeline;
pub mod pipeline_cache;
#[cfg(feature = "view")]
pub(crate) mod present;
pub(crate) mod readback;
pub(crate) mod record;
pub(crate) mod renderer;
pub(crate) mod shader;
pub(crate) mod shaderc;
pub(crate) mod submit;
#[cfg(feature = "view")]
pub(crate) mod surface;
#[cfg(feature = "view")]
pub mod swapchain;
pub mod trace;
pub(crate) mod uniforms;
pub(crate) mod upload;

pub use device::{Context, DeviceChoice, DeviceReport};
pub use function::{FunctionValue, LightingFunction};
pub use instance::ValidationLog;
pub use renderer::{FrameOutput, GpuTimes, PipelineStats, RenderDesc, Renderer};
