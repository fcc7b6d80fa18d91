//! The vertex stage: the CPU twin of shaders/lit.vert.
//!
//! Positions go through the same matrices in the same order as the shader:
//! gl_Position = (projection * view) * (model * position). Flat and Gouraud light each vertex
//! here; Phong passes the world position and the (unnormalised) world normal on.

use glam::{Mat4, Vec3};

use super::clip::{ClipVertex, Interp, MAX_ATTRS};
use crate::model::lighting::{Environment, MaterialParams, light_and_material, unclamped};
use crate::scene::{Draw, Interpolation, Shading, Vertex};

/// What one shading mode's vertices carry to the fragment stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Outputs {
    pub shading: Shading,
    pub interp: Interp,
    pub n_attrs: usize,
    /// Lighting left unclamped (HDR dumps), as the shaders' UNCLAMPED variants.
    pub hdr: bool,
}

impl Outputs {
    pub fn new(shading: Shading, interpolation: Interpolation, hdr: bool) -> Outputs {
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

/// Run the vertex stage on one vertex of `draw`.
pub fn shade_vertex(
    v: &Vertex,
    draw: &Draw,
    view_projection: &Mat4,
    env: &Environment,
    material: &MaterialParams,
    out: Outputs,
) -> ClipVertex {
    let world = draw.model * Vec3::from(v.position).extend(1.0);
    let clip = *view_projection * world;
    let p = world.truncate();
    let mut attrs = [0.0; MAX_ATTRS];
    match out.shading {
        Shading::Phong => {
            let n = draw.normal_matrix * Vec3::from(v.normal);
            attrs[..3].copy_from_slice(&p.to_array());
            attrs[3..6].copy_from_slice(&n.to_array());
        }
        Shading::Gouraud | Shading::Flat => {
            // Flat: the corner carries its triangle's face normal (Mesh::flat_corners).
            let n = (draw.normal_matrix * Vec3::from(v.normal)).normalize();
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
    ClipVertex { clip, attrs }
}
