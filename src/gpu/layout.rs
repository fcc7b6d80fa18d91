//! `#[repr(C)]` mirrors of the GLSL blocks in `shaders/layout.glsl`.
//!
//! The offsets and sizes are asserted at compile time against the SPIR-V reflection build.rs
//! performs (`layout_checks.rs`), so the two definitions cannot drift apart.

use bytemuck::{Pod, Zeroable};

/// Lights the per-frame block holds, and the `Light.kind` values: defined once in
/// src/shader_interface.rs, which build.rs passes to the shaders.
pub(crate) use crate::shader_interface::{LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT, MAX_LIGHTS};

/// GLSL `struct Light`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub(crate) struct Light {
    pub position: [f32; 4],
    pub direction: [f32; 4],
    pub ambient: [f32; 4],
    pub diffuse: [f32; 4],
    pub specular: [f32; 4],
    pub(crate) attenuation: [f32; 4],
    pub(crate) spot_cos_cutoff: f32,
    pub(crate) spot_exponent: f32,
    pub kind: i32,
    pub(crate) _pad0: i32,
}

/// GLSL `uniform FrameUniforms` (set 0, binding 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct FrameUniforms {
    pub(crate) view: [[f32; 4]; 4],
    pub projection: [[f32; 4]; 4],
    pub eye: [f32; 4],
    pub(crate) viewer_axis: [f32; 4],
    pub(crate) global_ambient: [f32; 4],
    /// Always 0: `config` is read through it (why: shaders/layout.glsl).
    pub(crate) config_index: i32,
    pub(crate) _pad0: i32,
    pub(crate) _pad1: i32,
    pub(crate) _pad2: i32,
    /// `config[0]`: the light count, local viewer and two-sided (0 or 1), 0; `config[1]` unused.
    pub(crate) config: [[i32; 4]; 2],
    pub lights: [Light; MAX_LIGHTS],
}

/// GLSL `uniform MaterialUniforms` (set 1, binding 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub(crate) struct MaterialUniforms {
    pub ambient: [f32; 4],
    pub diffuse: [f32; 4],
    pub specular: [f32; 4],
    pub emission: [f32; 4],
    pub shininess: f32,
    pub(crate) _pad0: f32,
    pub(crate) _pad1: f32,
    pub(crate) _pad2: f32,
}

/// GLSL `push_constant ObjectPush`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct ObjectPush {
    pub model: [[f32; 4]; 4],
    /// mat3: three columns, each padded to 16 bytes.
    pub normal_matrix: [[f32; 4]; 3],
}

include!(concat!(env!("OUT_DIR"), "/layout_checks.rs"));
