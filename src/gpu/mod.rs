//! The Vulkan backend, one file per concern: instance (loader, validation), physical (what each
//! device offers, which is chosen), device (the logical device, queue, allocator, the one creation helper), ledger (live objects), submit (command
//! buffers, fences), buffer, upload (bounded staging), geometry (the meshes' buffers), image, shader (the embedded SPIR-V), glsl and function (the lighting function compiled at run
//! time: a user's `--shader`, the catalogue's mistakes), pipeline, pipeline_cache (persistent, per device), barrier, frame (per-frame-slot resources),
//! uniforms (packing), record (a frame's commands), readback, renderer (orchestration), layout
//! (the uniform blocks); surface (a window's surface), swapchain and present (showing a
//! rendered frame in it) for `litmus view`. It must not know about files, the command line or the CPU model; it
//! takes a `Prepared` scene and gives back pixels.

pub mod barrier;
pub mod buffer;
pub mod capture;
pub mod device;
pub mod dispatch;
pub mod fault;
pub mod frame;
pub mod function;
pub mod geometry;
pub mod glsl;
pub mod image;
pub mod instance;
pub mod layout;
pub mod ledger;
pub mod mutant;
pub mod owned;
pub mod physical;
pub mod pipeline;
pub mod pipeline_cache;
#[cfg(feature = "view")]
pub mod present;
pub mod readback;
pub mod record;
pub mod renderer;
pub mod shader;
pub mod shaderc;
pub mod submit;
#[cfg(feature = "view")]
pub mod surface;
#[cfg(feature = "view")]
pub mod swapchain;
pub mod trace;
pub mod uniforms;
pub mod upload;

pub use device::{Context, DeviceChoice, DeviceReport};
pub use function::{FunctionValue, LightingFunction};
pub use instance::ValidationLog;
pub use renderer::{FrameOutput, GpuTimes, PipelineStats, RenderDesc, Renderer};
