//! litmus: an explicit Vulkan renderer of the OpenGL standard lighting model (emissive + ambient +
//! diffuse + specular with the Blinn-Phong half vector; directional, point and spot lights; flat,
//! Gouraud and Phong shading), checked against a CPU model of the same pipeline.
//!
//! # The data's path
//!
//! A [`Scene`] (a scene file, or built in code with [`Scene::builder`]) is rendered by a
//! [`Device`]: a Vulkan device ([`Device::open`]) or the CPU reference model ([`Device::cpu`]),
//! which runs the lecture's pipeline stages (vertex, clip, raster, fragment) in Rust. Each
//! returns an [`Image`]; [`compare`] gives the figures `litmus compare` prints. The same
//! lighting equation is written once in GLSL (`shaders/lighting.glsl`) and once in Rust, term
//! by term, so the two images agree: on lavapipe and SwiftShader, whose rasterizers the model
//! reproduces, the same pixels are covered and no channel differs by more than one level (the
//! rounding of float arithmetic done in another order).
//!
//! ```
//! use litmus::{Device, DeviceOptions, Light, Material, Object, Scene, Shading};
//!
//! let scene = Scene::builder()
//!     .size(96, 72)
//!     .camera([0.0, 0.6, 4.0], [0.0, 0.0, 0.0])
//!     .shading(Shading::Phong)
//!     .light(Light::point([2.0, 2.0, 3.0]))
//!     .material("brass", Material::new().diffuse([0.78, 0.57, 0.11]).specular([0.99, 0.94, 0.81]).shininess(27.9))
//!     .object(Object::sphere(24, 48).material("brass"))
//!     .build()?;
//! // The first Vulkan device, with the Khronos validation layer watching.
//! let mut gpu = Device::open(&DeviceOptions { validate: true, ..Default::default() })?;
//! let on_gpu = gpu.render(&scene)?;
//! let on_cpu = Device::cpu().render(&scene)?;
//! let diff = litmus::compare(&on_gpu, &on_cpu)?;
//! assert_eq!(diff.coverage_mismatches, 0);
//! assert!(diff.max_diff <= 1, "{}", diff.report());
//! gpu.close()?; // fails if the validation layer said anything, or something leaked
//! # Ok::<(), litmus::Error>(())
//! ```
//!
//! Beyond one frame: [`Device::render_frames`] renders an [`Animation`] (what `litmus dump`
//! writes to files), and [`Conformance`] runs the conformance suite (`litmus conform`'s cases,
//! and a user suite's) in the caller's process and returns each case's [`Status`].
//!
//! Errors are [`Error`]s that say what failed: [`Error::Input`] for a mistake in what was given
//! (naming the key or file and what was expected), [`Error::Runtime`] and [`Error::Vulkan`]
//! for a failure while running (naming the call and the object, and what to do).
//!
//! The modules below the surface (the Vulkan objects, the CPU model's stages, the command line)
//! are documented in the repository (README.md, docs/) and are not part of the library's API:
//! `litmus` the program and its tests use them, and they change without notice.

#![deny(missing_docs)]
// The library says what it has to say through `progress::Reporter` (the program chooses how it
// is shown) and returns errors: it prints nothing and ends no process.
#![deny(clippy::print_stdout, clippy::print_stderr, clippy::exit)]

mod api;

pub use api::{
    Animation, CaseResult, Comparison, Conformance, Device, DeviceOptions, Image, Light, Material,
    Object, Scene, SceneBuilder, Shading, Status, Term, compare,
};
pub use error::{Error, Result};

// The implementation: public for the `litmus` binary and the tests only (hidden from the docs,
// no stability promised). The order is the data's path.
#[doc(hidden)]
pub mod amber;
#[doc(hidden)]
pub mod backend;
#[doc(hidden)]
pub mod bench;
#[doc(hidden)]
pub mod bundle;
#[doc(hidden)]
pub mod check;
#[doc(hidden)]
pub mod compare;
#[doc(hidden)]
pub mod conform;
#[doc(hidden)]
pub mod cpu;
#[doc(hidden)]
pub mod dump;
#[doc(hidden)]
pub mod error;
#[doc(hidden)]
pub mod explain_text;
#[doc(hidden)]
pub mod files;
#[doc(hidden)]
pub mod footprint;
#[doc(hidden)]
pub mod fuzz;
#[doc(hidden)]
pub mod gallery;
#[doc(hidden)]
pub mod gpu;
#[doc(hidden)]
pub mod grade;
#[doc(hidden)]
pub mod judge;
#[doc(hidden)]
pub mod memory;
#[doc(hidden)]
pub mod model;
#[doc(hidden)]
pub mod parser_fuzz;
#[doc(hidden)]
pub mod pixels;
#[doc(hidden)]
pub mod progress;
#[doc(hidden)]
pub mod scene;
#[doc(hidden)]
pub mod shader_interface;
#[doc(hidden)]
pub mod shard;
#[doc(hidden)]
pub mod stats;
#[cfg(feature = "view")]
#[doc(hidden)]
pub mod view;
