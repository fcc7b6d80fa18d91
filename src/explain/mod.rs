//! One pixel explained: `litmus explain SCENE --pixel X,Y` and the viewer's explained pixel.
//!
//! [`explain_pixel`] runs the CPU model's own stages (vertex, clip, setup, fragment) for the
//! triangles over the pixel and keeps every step: which triangles cover its centre and which
//! wins the depth test, the snapped window vertices, the barycentric and perspective-correct
//! weights, the interpolated attributes, and the lighting equation term by term
//! ([`terms::explain`], built from `model::lighting`'s functions, so its sum is the model's
//! color bit for bit). [`text`] writes it as a worked example of the lecture's formulas.
//!
//! ```no_run
//! use litmus::cpu::raster::RasterRules;
//! use litmus::explain::{explain_pixel, text};
//! use litmus::scene;
//!
//! let scene = scene::Scene::builtin_default();
//! let prepared = scene::prepare(&scene)?;
//! let why = explain_pixel(&prepared, RasterRules::LAVAPIPE, 400, 300);
//! print!("{}", text(&why, "the built-in scene", &scene, None));
//! # Ok::<(), litmus::Error>(())
//! ```

pub mod pixel;
pub mod terms;
mod text;

pub use pixel::{PixelExplanation, explain_pixel};
pub use text::{DevicePixel, channel_difference, text};
