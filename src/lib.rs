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
//! and a user suite's) in the caller's process and returns each case's [`Status`];
//! [`conform::runner`] runs them on worker processes instead, in parallel, a crash or a hang
//! costing one case.
//!
//! Errors are [`Error`]s that say what failed: [`Error::Input`] for a mistake in what was given
//! (naming the key or file and what was expected), [`Error::Runtime`] and [`Error::Vulkan`]
//! for a failure while running (naming the call and the object, and what to do).
//!
//! # The modules: what the `litmus` program is built on
//!
//! The root's types are the way in. Every command of the program is a client of the modules
//! below, the same ones a Rust program can use; each says what it is for and shows its use.
//!
//! - The data's path: [`scene`] (the format, defaults, meshes, animation) -> [`model`] (the
//!   lighting equation, term by term) -> [`cpu`] (the reference model's stages: vertex, clip,
//!   raster, fragment) and [`gpu`] (Vulkan, one file per object), joined by [`backend`] ->
//!   [`metrics`] (two images compared), [`judge`] (which tolerance a device calls for),
//!   [`explain`] (one pixel, every step kept).
//! - The capabilities, one module each, named as the command is: [`check`] (both backends,
//!   compared), [`dump`] (frames and videos), [`conform`] (the conformance runner, its worker
//!   processes and protocol, and [`conform::deqp`], the suite as deqp-runner drives it),
//!   [`fuzz`] (scenes nobody wrote), [`grade`] (a student's lighting function), [`amber`]
//!   (cases as Amber scripts), [`bundle`] (a finding a driver developer can replay),
//!   [`gallery`] (the lecture's figures), [`bench`](mod@bench), and `view` (the window, the `view`
//!   feature).
//! - Beneath them: [`error`], [`files`] (bounded, confined reads; atomic writes),
//!   [`pixels`] (images and their files), [`progress`] (how the library reports; the program
//!   chooses how it is shown), [`memory`], [`shard`], [`stats`], [`footprint`],
//!   [`parser_fuzz`] (the scene parser's fuzz bodies).
//!
//! The library prints nothing and ends no process: lines and progress bars go through the
//! [`progress::Reporter`] a program installs (without one, to the `log` crate), and every
//! failure is an [`Error`].

#![deny(missing_docs)]
// The library says what it has to say through `progress::Reporter` (the program chooses how it
// is shown) and returns errors: it prints nothing and ends no process.
#![deny(clippy::print_stdout, clippy::print_stderr, clippy::exit)]

mod api;

pub use api::{
    Animation, CaseResult, Comparison, Conformance, Device, DeviceOptions, Image, Light, Material,
    Object, Scene, SceneBuilder, Shading, Status, Term, compare,
};
pub use error::{Error, Place, Result};

// Alphabetical: the crate page above groups them.
pub mod amber;
pub mod backend;
pub mod bench;
pub mod bundle;
pub mod check;
pub mod conform;
pub mod cpu;
pub mod dump;
pub mod error;
pub mod explain;
pub mod files;
pub mod footprint;
pub mod fuzz;
pub mod gallery;
pub mod gpu;
pub mod grade;
pub mod judge;
pub mod memory;
pub mod metrics;
pub mod model;
pub mod parser_fuzz;
pub mod pixels;
pub mod progress;
pub mod scene;
pub(crate) mod shader_interface;
pub mod shard;
pub mod stats;
#[cfg(feature = "view")]
pub mod view;
