//! The fragment stage: the CPU twin of shaders/lit.frag, the depth test, and the conversion to
//! the 8-bit target. Per fragment only: it knows nothing of triangles or tiles.

use glam::{Vec3, Vec4};

use super::clip::MAX_ATTRS;
use super::vertex::Outputs;
use crate::model::lighting::{Environment, MaterialParams, light_and_material, unclamped};
use crate::scene::Shading;

/// The color one fragment writes, before conversion to UNORM. Always inlined: it runs in the
/// FMA-enabled tile loop (cpu/mod.rs), once per fragment.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn shade_fragment(
    attrs: &[f32; MAX_ATTRS],
    flat: &[f32; MAX_ATTRS],
    front: bool,
    z: f32,
    out: Outputs,
    env: &Environment,
    m: &MaterialParams,
) -> Vec4 {
    if env.term == crate::scene::Term::Depth {
        return Vec4::new(z, z, z, 1.0);
    }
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

/// The depth test, LESS against a buffer cleared to 1.0: the fragment at depth `z` passes when
/// it is nearer than what is `stored` (a NaN on either side fails, as on the GPU).
#[inline]
pub(crate) fn depth_test(z: f32, stored: f32) -> bool {
    z.partial_cmp(&stored) == Some(std::cmp::Ordering::Less)
}

/// `unorm8` of each channel, four at once (the same operations in each lane, so the same bytes).
#[inline(always)]
pub(crate) fn to_rgba8(c: Vec4) -> [u8; 4] {
    const ROUND: Vec4 = Vec4::splat(12_582_912.0);
    // NaN becomes 0; then clamp, scale and round to nearest even as unorm8 does.
    let c = Vec4::select(c.cmpeq(c), c, Vec4::ZERO);
    let c = c.max(Vec4::ZERO).min(Vec4::ONE);
    let r = (c * 255.0 + ROUND) - ROUND;
    pack_bytes(r)
}

/// Four floats holding integers 0..=255 as bytes.
#[inline(always)]
fn pack_bytes(r: Vec4) -> [u8; 4] {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{
            _mm_cvtsi128_si32, _mm_cvttps_epi32, _mm_packs_epi32, _mm_packus_epi16,
        };
        // The values are exact integers in range, so truncation and saturating packs change
        // nothing; per-lane `as u8` would test each lane for range.
        #[allow(unused_unsafe)]
        // SAFETY: SSE2 is part of x86_64 (this block is compiled only there), and the
        // intrinsics only read the registers they are given.
        let word = unsafe {
            let i = _mm_cvttps_epi32(r.into());
            let w = _mm_packs_epi32(i, i);
            _mm_cvtsi128_si32(_mm_packus_epi16(w, w))
        };
        (word as u32).to_le_bytes()
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        [r.x as u8, r.y as u8, r.z as u8, r.w as u8]
    }
}

#[cfg(test)]
mod tests {
    use super::depth_test;

    #[test]
    fn to_rgba8_is_unorm8_of_each_channel() {
        use crate::pixels::unorm8;
        let specials = [
            f32::NAN,
            -0.0,
            -1.0,
            2.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            0.5,
        ];
        let mut x = 0x1234_5678u32;
        for i in 0..200_000u32 {
            // A simple LCG over values in [-0.25, 1.25], and the special values.
            let mut v = [0.0f32; 4];
            for c in &mut v {
                x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                *c = (x >> 8) as f32 / (1u32 << 24) as f32 * 1.5 - 0.25;
            }
            v[(i % 4) as usize] = specials[(i % 7) as usize];
            let c = glam::Vec4::from_array(v);
            assert_eq!(super::to_rgba8(c), v.map(unorm8), "{v:?}");
        }
    }

    #[test]
    fn depth_test_is_less_and_fails_on_nan() {
        assert!(depth_test(0.5, 1.0));
        assert!(!depth_test(1.0, 1.0), "LESS: equal depth fails");
        assert!(!depth_test(0.7, 0.5));
        assert!(!depth_test(f32::NAN, 1.0));
        assert!(!depth_test(0.5, f32::NAN));
    }
}
