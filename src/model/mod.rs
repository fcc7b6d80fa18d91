//! The lighting model in Rust: the CPU twin of shaders/lighting.glsl.
pub mod lighting;
