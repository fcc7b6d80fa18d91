//! The fragment stage: the CPU twin of shaders/lit.frag, the depth test, and the conversion to
//! the 8-bit target. Per fragment only: it knows nothing of triangles or tiles.

use glam::{Vec3, Vec4};

use super::clip::MAX_ATTRS;
use super::vertex::Outputs;
use crate::model::lighting::{Environment, MaterialParams, light_and_material, unclamped};
use crate::scene::Shading;

/// The color one fragment writes, before conversion to UNORM.
pub fn shade_fragment(
    attrs: &[f32; MAX_ATTRS],
    flat: &[f32; MAX_ATTRS],
    front: bool,
    out: Outputs,
    env: &Environment,
    m: &MaterialParams,
) -> Vec4 {
    match out.shading {
        Shading::Phong => {
            let p = Vec3::new(attrs[0], attrs[1], attrs[2]);
            let mut n = Vec3::new(attrs[3], attrs[4], attrs[5]).normalize();
            // Two-sided lighting: back faces (clockwise in window space) are lit with -n.
            if env.two_sided && !front {
                n = -n;
            }
            let v = env.view_vector(p);
            if out.hdr {
                unclamped(env, m, p, n, v).extend(m.diffuse.w)
            } else {
                light_and_material(env, m, p, n, v)
            }
        }
        Shading::Gouraud => pick(attrs, front),
        Shading::Flat => pick(flat, front),
        Shading::Unlit => m.diffuse,
    }
}

fn pick(a: &[f32; MAX_ATTRS], front: bool) -> Vec4 {
    let k = if front { 0 } else { 4 };
    Vec4::new(a[k], a[k + 1], a[k + 2], a[k + 3])
}

use crate::pixels::unorm8;

/// The depth test, LESS against a buffer cleared to 1.0: the fragment at depth `z` passes when
/// it is nearer than what is `stored` (a NaN on either side fails, as on the GPU).
#[inline]
pub fn depth_test(z: f32, stored: f32) -> bool {
    z.partial_cmp(&stored) == Some(std::cmp::Ordering::Less)
}

pub fn to_rgba8(c: Vec4) -> [u8; 4] {
    [unorm8(c.x), unorm8(c.y), unorm8(c.z), unorm8(c.w)]
}

#[cfg(test)]
mod tests {
    use super::depth_test;

    #[test]
    fn depth_test_is_less_and_fails_on_nan() {
        assert!(depth_test(0.5, 1.0));
        assert!(!depth_test(1.0, 1.0), "LESS: equal depth fails");
        assert!(!depth_test(0.7, 0.5));
        assert!(!depth_test(f32::NAN, 1.0));
        assert!(!depth_test(0.5, f32::NAN));
    }
}
