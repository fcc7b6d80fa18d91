//! Clipping in clip space against Vulkan's view volume, before the perspective divide.
//!
//! The volume is -w <= x <= w, -w <= y <= w, 0 <= z <= w: six planes, each a signed distance
//! `dp` that is >= 0 inside. A triangle with every vertex inside passes untouched; one with all
//! vertices outside the same plane is dropped; any other is clipped plane by plane into a convex
//! polygon and emitted as a fan around its first vertex, which stays the provoking vertex.
//!
//! The order of planes and the arithmetic follow Mesa's draw module (draw_pipe_clip.c), which
//! lavapipe uses: new vertices are interpolated from the vertex nearer the plane, and
//! screen-linear attributes get their own interpolation factor. Matching it keeps the clipped
//! vertices, and so the covered pixels, the same on both backends. See docs/rasterization.md.

use glam::Vec4;

/// Most attributes a vertex carries between stages (two RGBA colors, or position + normal).
pub(crate) const MAX_ATTRS: usize = 8;

/// A vertex after the vertex stage: clip-space position and its outputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ClipVertex {
    pub(crate) clip: Vec4,
    pub(crate) attrs: [f32; MAX_ATTRS],
    /// Made by the clipper (a new vertex where an edge crosses a plane), not by the vertex
    /// stage: lavapipe computes the two kinds' window positions in different arithmetic
    /// (`raster::to_window`).
    pub(crate) from_clipper: bool,
}

/// How attributes are interpolated; decides how clipping computes new vertices' attributes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Interp {
    /// Perspective-correct: interpolated with the clip-space factor t.
    Perspective,
    /// Screen-linear (GLSL noperspective): interpolated with the factor t measured on screen.
    Linear,
    /// Flat: the provoking vertex's values are used; clipping copies them.
    Flat,
}

/// Signed distance to plane `i` (>= 0 inside), in Mesa's plane order and with its arithmetic.
pub(crate) fn plane_distance(p: Vec4, i: usize) -> f32 {
    match i {
        0 => p.w - p.x, // x <= w
        1 => p.x + p.w, // x >= -w
        2 => p.w - p.y, // y <= w
        3 => p.y + p.w, // y >= -w
        4 => p.z,       // z >= 0 (Vulkan's depth range)
        _ => p.w - p.z, // z <= w
    }
}

/// Bit i set: the vertex is outside plane i.
pub fn outcode(p: Vec4) -> u32 {
    (0..6)
        .filter(|&i| plane_distance(p, i) < 0.0)
        .fold(0, |m, i| m | (1 << i))
}

/// out + t * (in - out), per component: Mesa's LINTERP.
fn lerp(t: f32, out: f32, inn: f32) -> f32 {
    out + t * (inn - out)
}

/// The vertex at factor t from `out` toward `inn`.
fn interpolate(
    t: f32,
    out: &ClipVertex,
    inn: &ClipVertex,
    interp: Interp,
    n_attrs: usize,
) -> ClipVertex {
    let clip = Vec4::new(
        lerp(t, out.clip.x, inn.clip.x),
        lerp(t, out.clip.y, inn.clip.y),
        lerp(t, out.clip.z, inn.clip.z),
        lerp(t, out.clip.w, inn.clip.w),
    );
    let mut attrs = [0.0; MAX_ATTRS];
    let t_attr = match interp {
        Interp::Linear => {
            // The factor along the edge as seen on screen. Mesa measures it on x unless the clip
            // x values are equal; the model measures it on the axis where the edge is longer on
            // screen: the same factor wherever both are well defined, and better conditioned
            // for edges that are nearly vertical or horizontal on screen.
            let screen = |v: &ClipVertex, k: usize| v.clip[k] / v.clip.w;
            let (dx, dy) = (
                (screen(inn, 0) - screen(out, 0)).abs(),
                (screen(inn, 1) - screen(out, 1)).abs(),
            );
            let k = if dx >= dy { 0 } else { 1 };
            let (i, o, d) = (screen(inn, k), screen(out, k), clip[k] / clip.w);
            if i != o { (d - o) / (i - o) } else { t }
        }
        Interp::Perspective | Interp::Flat => t,
    };
    for (k, a) in attrs.iter_mut().enumerate().take(n_attrs) {
        *a = lerp(t_attr, out.attrs[k], inn.attrs[k]);
    }
    ClipVertex {
        clip,
        attrs,
        from_clipper: true,
    }
}

/// Clip one triangle; appends the resulting triangles (provoking vertex first) to `out`.
/// Returns how many triangles were appended.
pub(crate) fn clip_triangle(
    tri: [ClipVertex; 3],
    interp: Interp,
    n_attrs: usize,
    out: &mut Vec<[ClipVertex; 3]>,
) -> usize {
    let codes = tri.map(|v| outcode(v.clip));
    if codes[0] | codes[1] | codes[2] == 0 {
        out.push(tri);
        return 1;
    }
    if codes[0] & codes[1] & codes[2] != 0 {
        return 0;
    }
    let mut mask = codes[0] | codes[1] | codes[2];
    let mut poly: Vec<ClipVertex> = tri.to_vec();
    let mut next: Vec<ClipVertex> = Vec::with_capacity(9);
    while mask != 0 && poly.len() >= 3 {
        let plane = mask.trailing_zeros() as usize;
        mask &= !(1 << plane);
        next.clear();
        let n = poly.len();
        let mut prev = poly[0];
        let mut dp_prev = plane_distance(prev.clip, plane);
        if !dp_prev.is_finite() {
            return 0;
        }
        for i in 1..=n {
            let v = poly[i % n];
            let dp = plane_distance(v.clip, plane);
            if !dp.is_finite() {
                return 0;
            }
            let crosses = if dp_prev >= 0.0 {
                next.push(prev);
                dp < 0.0
            } else {
                dp >= 0.0
            };
            if crosses {
                let denom = dp - dp_prev;
                // Interpolate from whichever end is nearer the plane.
                let new = if dp < 0.0 {
                    if -dp < dp_prev {
                        interpolate(dp / denom, &v, &prev, interp, n_attrs)
                    } else {
                        interpolate(-dp_prev / denom, &prev, &v, interp, n_attrs)
                    }
                } else if -dp_prev < dp {
                    interpolate(-dp_prev / denom, &prev, &v, interp, n_attrs)
                } else {
                    interpolate(dp / denom, &v, &prev, interp, n_attrs)
                };
                next.push(new);
            }
            prev = v;
            dp_prev = dp;
        }
        std::mem::swap(&mut poly, &mut next);
    }
    if poly.len() < 3 {
        return 0;
    }
    if interp == Interp::Flat && poly[0] != tri[0] {
        // Flat attributes come from the original provoking vertex.
        poly[0].attrs = tri[0].attrs;
    }
    for i in 2..poly.len() {
        out.push([poly[0], poly[i - 1], poly[i]]);
    }
    poly.len() - 2
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f32, y: f32, z: f32, w: f32) -> ClipVertex {
        ClipVertex {
            clip: Vec4::new(x, y, z, w),
            attrs: [x, y, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            from_clipper: false,
        }
    }

    #[test]
    fn inside_passes_untouched_and_outside_is_dropped() {
        let mut out = Vec::new();
        let tri = [
            v(0.0, 0.0, 0.5, 1.0),
            v(0.5, 0.0, 0.5, 1.0),
            v(0.0, 0.5, 0.5, 1.0),
        ];
        assert_eq!(clip_triangle(tri, Interp::Perspective, 2, &mut out), 1);
        assert_eq!(out[0], tri);
        out.clear();
        let far = [
            v(2.0, 0.0, 0.5, 1.0),
            v(3.0, 0.0, 0.5, 1.0),
            v(2.0, 0.5, 0.5, 1.0),
        ];
        assert_eq!(clip_triangle(far, Interp::Perspective, 2, &mut out), 0);
    }

    #[test]
    fn a_corner_out_of_one_plane_becomes_a_quad() {
        let mut out = Vec::new();
        let tri = [
            v(0.0, 0.0, 0.5, 1.0),
            v(2.0, 0.0, 0.5, 1.0),
            v(0.0, 0.5, 0.5, 1.0),
        ];
        assert_eq!(clip_triangle(tri, Interp::Perspective, 2, &mut out), 2);
        for t in &out {
            for p in t {
                assert!(p.clip.x <= p.clip.w + 1e-6);
                // Attributes follow the position (they were set equal to x, y).
                assert!((p.attrs[0] - p.clip.x).abs() < 1e-6);
            }
            assert_eq!(t[0].clip, tri[0].clip, "the provoking vertex stays first");
        }
    }

    #[test]
    fn near_plane_crossing_keeps_the_part_in_front() {
        let mut out = Vec::new();
        let tri = [
            v(0.0, 0.0, -0.5, 1.0),
            v(0.5, 0.0, 0.5, 1.0),
            v(0.0, 0.5, 0.5, 1.0),
        ];
        clip_triangle(tri, Interp::Flat, 2, &mut out);
        assert!(!out.is_empty());
        for t in &out {
            assert!(t.iter().all(|p| p.clip.z >= 0.0));
            assert_eq!(
                t[0].attrs, tri[0].attrs,
                "flat attributes come from the original first vertex"
            );
        }
    }
}
