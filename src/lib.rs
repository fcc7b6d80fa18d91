//! litmus: an explicit Vulkan renderer of the OpenGL standard lighting model.
//!
//! The data's path: `scene` (format, loading, meshes) -> `model` (the lighting equation) ->
//! `gpu` (Vulkan, one file per concern) -> `pixels` (images, PNG) -> `cli`.

pub mod backend;
pub mod bench;
pub mod check;
pub mod cli;
pub mod compare;
pub mod conform;
pub mod cpu;
pub mod dump;
pub mod error;
pub mod files;
#[doc(hidden)]
pub mod fuzzing;
pub mod gallery;
pub mod gpu;
pub mod interface;
pub mod memory;
pub mod model;
pub mod pixels;
pub mod profile;
pub mod progress;
pub mod render;
pub mod scene;
pub mod shard;
pub mod stats;
pub mod view;

pub use error::{Error, Result};
