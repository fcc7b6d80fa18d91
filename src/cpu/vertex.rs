//! The vertex stage: the CPU twin of shaders/lit.vert.
//!
//! Positions go through the same matrices in the same order as the shader:
//! gl_Position = (projection * view) * (model * position), each product summed as the driver's
//! shader compiler sums it (`product`). Flat and Gouraud light each vertex here; Phong passes
//! the world position and the (unnormalised) world normal on.

use glam::{Mat3, Mat4, Vec3, Vec4};

use super::raster::Arithmetic;

/// `m * v` (N columns), summed as the driver's compiled shader sums it, so clip coordinates
/// agree to the last bit (a depth tie or an edge pixel turns on it). Mesa's SPIR-V front end
/// (vtn's matrix_multiply) starts from the last column and adds each earlier one with NIR's
/// ffma, which llvmpipe's NIR options lower to a multiply and an add, each rounded:
/// m[N-1] * v[N-1], then sum + m[j] * v[j] for j down to 0. (Fused, or in column order, 4 of
/// the 5 depth ties 2,048 generated cases of seed 11 met stay; so, all 4 agree.) SwiftShader
/// multiplies and adds in column order, each step rounded, as glam does.
fn product<const N: usize>(m: [[f32; N]; N], v: [f32; N], a: Arithmetic) -> [f32; N] {
    std::array::from_fn(|r| match a {
        Arithmetic::Lavapipe => {
            let mut sum = m[N - 1][r] * v[N - 1];
            for j in (0..N - 1).rev() {
                sum += m[j][r] * v[j];
            }
            sum
        }
        Arithmetic::SwiftShader => {
            let mut sum = m[0][r] * v[0];
            for j in 1..N {
                sum += m[j][r] * v[j];
            }
            sum
        }
    })
}

/// `m * v` for a 4x4 matrix, as the device computes it (`product`).
pub(crate) fn mat4_vec4(m: &Mat4, v: Vec4, a: Arithmetic) -> Vec4 {
    Vec4::from_array(product(m.to_cols_array_2d(), v.to_array(), a))
}

/// `m * v` for a 3x3 matrix, as the device computes it (`product`).
pub(crate) fn mat3_vec3(m: &Mat3, v: Vec3, a: Arithmetic) -> Vec3 {
    Vec3::from_array(product(m.to_cols_array_2d(), v.to_array(), a))
}

/// `a * b`, column by column as the device computes it (the shader's `projection * view`).
pub(crate) fn mat4_mat4(a: &Mat4, b: &Mat4, arith: Arithmetic) -> Mat4 {
    let c = |i: usize| mat4_vec4(a, b.col(i), arith);
    Mat4::from_cols(c(0), c(1), c(2), c(3))
}

/// A vertex's world position, `model * (position, 1)`, as the device computes it.
pub(crate) fn world_position(draw: &Draw, position: [f32; 3], a: Arithmetic) -> Vec4 {
    mat4_vec4(&draw.model, Vec3::from(position).extend(1.0), a)
}

/// A vertex's world normal, `normal_matrix * normal` (not normalised), as the device computes
/// it.
pub(crate) fn world_normal(draw: &Draw, normal: Vec3, a: Arithmetic) -> Vec3 {
    mat3_vec3(&draw.normal_matrix, normal, a)
}

use super::clip::{ClipVertex, Interp, MAX_ATTRS};
use crate::model::lighting::{Environment, MaterialParams, light_and_material, unclamped};
use crate::scene::{Draw, Interpolation, Shading, Vertex};

/// What one shading mode's vertices carry to the fragment stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Outputs {
    pub shading: Shading,
    pub(crate) interp: Interp,
    pub(crate) n_attrs: usize,
    /// Lighting left unclamped (HDR dumps), as the shaders' UNCLAMPED variants.
    pub hdr: bool,
}

impl Outputs {
    pub(crate) fn new(shading: Shading, interpolation: Interpolation, hdr: bool) -> Outputs {
        let smooth = match interpolation {
            Interpolation::Perspective => Interp::Perspective,
            Interpolation::Screen => Interp::Linear,
        };
        match shading {
            // world position (3) + normal (3)
            Shading::Phong => Outputs {
                shading,
                interp: smooth,
                n_attrs: 6,
                hdr,
            },
            // front color (4) + back color (4)
            Shading::Gouraud => Outputs {
                shading,
                interp: smooth,
                n_attrs: 8,
                hdr,
            },
            Shading::Flat => Outputs {
                shading,
                interp: Interp::Flat,
                n_attrs: 8,
                hdr,
            },
            Shading::Unlit => Outputs {
                shading,
                interp: Interp::Perspective,
                n_attrs: 0,
                hdr,
            },
        }
    }
}

/// Run the vertex stage on one vertex of `draw`; `view_projection` as `mat4_mat4` made it with
/// the same arithmetic `a`.
pub(crate) fn shade_vertex(
    v: &Vertex,
    draw: &Draw,
    view_projection: &Mat4,
    env: &Environment,
    material: &MaterialParams,
    out: Outputs,
    a: Arithmetic,
) -> ClipVertex {
    let world = world_position(draw, v.position, a);
    let clip = mat4_vec4(view_projection, world, a);
    let p = world.truncate();
    let mut attrs = [0.0; MAX_ATTRS];
    match out.shading {
        Shading::Phong => {
            let n = world_normal(draw, Vec3::from(v.normal), a);
            attrs[..3].copy_from_slice(&p.to_array());
            attrs[3..6].copy_from_slice(&n.to_array());
        }
        Shading::Gouraud | Shading::Flat => {
            // Flat: the corner carries its triangle's face normal (Mesh::flat_corners).
            let n = world_normal(draw, Vec3::from(v.normal), a).normalize();
            let view = env.view_vector(p);
            let light = |n: Vec3| {
                if out.hdr {
                    unclamped(env, material, p, n, view).extend(material.diffuse.w)
                } else {
                    light_and_material(env, material, p, n, view)
                }
            };
            let front = light(n);
            let back = if env.two_sided { light(-n) } else { front };
            attrs[..4].copy_from_slice(&front.to_array());
            attrs[4..8].copy_from_slice(&back.to_array());
        }
        Shading::Unlit => {}
    }
    ClipVertex {
        clip,
        attrs,
        from_clipper: false,
    }
}
