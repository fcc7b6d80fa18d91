//! SwiftShader's primitive setup, as the model of that driver: clipping of positions into one
//! polygon, snapping, facing, the scanline walk of the polygon's edges, and the homogeneous
//! attribute planes of the original triangle. Read from google/swiftshader (Device/Clipper.cpp,
//! Device/Renderer.cpp, Pipeline/VertexRoutine.cpp, Pipeline/SetupRoutine.cpp,
//! Device/QuadRasterizer.cpp, Pipeline/PixelRoutine.cpp); the integer and float operations are
//! SwiftShader's, in its order, so the model covers the pixels it covers and interpolates what
//! it interpolates. See docs/rasterization.md.
//!
//! lavapipe's setup is raster.rs; the two share the `Setup` they produce and nothing else.

use glam::Vec4;

use super::clip::{ClipVertex, MAX_ATTRS};
use super::raster::{Cover, Plane, PlaneForm, RasterRules, Setup, Target};

/// Outcode bits, SwiftShader's names (Device/Clipper.hpp).
const CLIP_RIGHT: u32 = 1 << 0;
const CLIP_TOP: u32 = 1 << 1;
const CLIP_FAR: u32 = 1 << 2;
const CLIP_LEFT: u32 = 1 << 3;
const CLIP_BOTTOM: u32 = 1 << 4;
const CLIP_NEAR: u32 = 1 << 5;
const CLIP_FINITE: u32 = 1 << 7;

/// The vertex routine's clip flags: no guard band, and a NaN compares as outside.
fn clip_flags(p: Vec4) -> u32 {
    let mut f = 0;
    f |= if p.w < p.x { CLIP_RIGHT } else { 0 };
    f |= if p.w < p.y { CLIP_TOP } else { 0 };
    // CmpNLE: "not less or equal", so a NaN is outside.
    let nle = |a: f32, b: f32| a.partial_cmp(&b).is_none_or(|o| o.is_gt());
    f |= if nle(-p.w, p.x) { CLIP_LEFT } else { 0 };
    f |= if nle(-p.w, p.y) { CLIP_BOTTOM } else { 0 };
    f |= if p.w < p.z { CLIP_FAR } else { 0 };
    f |= if nle(0.0, p.z) { CLIP_NEAR } else { 0 };
    let finite = |v: f32| v.abs() <= f32::MAX;
    if finite(p.x) && finite(p.y) && finite(p.z) {
        f |= CLIP_FINITE;
    }
    f
}

/// Clipper.cpp's clipEdge: the point where the edge from `vi` (distance di) to `vj` (dj)
/// crosses the plane.
fn clip_edge(vi: Vec4, vj: Vec4, di: f32, dj: f32) -> Vec4 {
    let d = 1.0 / (dj - di);
    Vec4::new(
        (dj * vi.x - di * vj.x) * d,
        (dj * vi.y - di * vj.y) * d,
        (dj * vi.z - di * vj.z) * d,
        (dj * vi.w - di * vj.w) * d,
    )
}

/// One clipping stage (Sutherland-Hodgman with SwiftShader's inside test `d >= 0`).
fn clip_plane(poly: &[Vec4], dist: impl Fn(Vec4) -> f32) -> Vec<Vec4> {
    let mut out = Vec::with_capacity(poly.len() + 1);
    for i in 0..poly.len() {
        let j = if i == poly.len() - 1 { 0 } else { i + 1 };
        let (di, dj) = (dist(poly[i]), dist(poly[j]));
        if di >= 0.0 {
            out.push(poly[i]);
            if dj < 0.0 {
                out.push(clip_edge(poly[i], poly[j], di, dj));
            }
        } else if dj > 0.0 {
            out.push(clip_edge(poly[j], poly[i], dj, di));
        }
    }
    out
}

/// The clipped polygon of a triangle's positions: None when it is culled (all vertices out of
/// one plane, a non-finite coordinate, or nothing left), the triangle itself when no vertex is
/// outside. Planes in SwiftShader's order: near, far, left, right, top, bottom.
pub(crate) fn clip_positions(p: [Vec4; 3]) -> Option<Vec<Vec4>> {
    let f = p.map(clip_flags);
    if f[0] & f[1] & f[2] != CLIP_FINITE {
        return None;
    }
    let or = f[0] | f[1] | f[2];
    if or == CLIP_FINITE {
        return Some(p.to_vec());
    }
    type Distance = fn(Vec4) -> f32;
    let stages: [(u32, Distance); 6] = [
        (CLIP_NEAR, |v| v.z),
        (CLIP_FAR, |v| v.w - v.z),
        (CLIP_LEFT, |v| v.w + v.x),
        (CLIP_RIGHT, |v| v.w - v.x),
        (CLIP_TOP, |v| v.w - v.y),
        (CLIP_BOTTOM, |v| v.w + v.y),
    ];
    let mut poly = p.to_vec();
    for (bit, dist) in stages {
        if or & bit != 0 {
            poly = clip_plane(&poly, dist);
            if poly.len() < 3 {
                return None;
            }
        }
    }
    Some(poly)
}

/// The viewport transform in subpixel units, as DrawData holds it (Renderer.cpp).
#[derive(Clone, Copy, Debug)]
struct Viewport {
    wxf: f32,
    hxf: f32,
    x0xf: f32,
    y0xf: f32,
}

impl Viewport {
    fn new(width: u32, height: u32, rules: RasterRules) -> Viewport {
        let f = rules.one() as f32;
        let (w, h) = (0.5 * width as f32, 0.5 * height as f32);
        Viewport {
            wxf: w * f,
            hxf: h * f,
            x0xf: w * f - f / 2.0,
            y0xf: h * f - f / 2.0,
        }
    }

    /// Snapped subpixel position: RoundIntClamped(X0xF + x * rhw * WxF), w = 0 taken as 1.
    fn project(&self, p: Vec4) -> (i32, i32) {
        let w = if p.w == 0.0 { 1.0 } else { p.w };
        let rhw = 1.0 / w;
        let round = |v: f32| {
            // cvtps2dq after clamping to the largest float below 2^31: rounds to nearest
            // even; NaN and values below -2^31 give i32::MIN.
            let v = v.min(2_147_483_520.0);
            if v.is_nan() || v < -2_147_483_648.0 {
                i32::MIN
            } else {
                v.round_ties_even() as i32
            }
        };
        (
            round(self.x0xf + p.x * rhw * self.wxf),
            round(self.y0xf + p.y * rhw * self.hxf),
        )
    }
}

/// Rows `[y_min, y_max)` with their `(left, right)` bounds, SetupRoutine::edge for every edge.
struct Outline {
    y_min: i32,
    y_max: i32,
    left: Vec<i32>,
    right: Vec<i32>,
}

impl Outline {
    /// Walk one edge from (xa, ya) to (xb, yb): an exact integer DDA giving, for each row whose
    /// centre lies in [top, bottom), the first pixel column whose centre is on or right of the
    /// edge. A downward edge bounds the span on the left, an upward one on the right.
    fn edge(&mut self, (xa, ya): (i32, i32), (xb, yb): (i32, i32), bits: u32, width: i32) {
        if ya == yb {
            return;
        }
        let swap = yb < ya;
        let (x1, x2, y1, y2) = if swap {
            (xb as i64, xa as i64, yb as i64, ya as i64)
        } else {
            (xa as i64, xb as i64, ya as i64, yb as i64)
        };
        let mask = (1i64 << bits) - 1;
        let (r1, r2) = ((y1 + mask) >> bits, (y2 + mask) >> bits);
        let (lo, hi) = (r1.max(self.y_min as i64), r2.min(self.y_max as i64));
        if lo >= hi {
            return;
        }
        let (dx, dy) = (x2 - x1, y2 - y1);
        let (fdx, fdy) = (dx << bits, dy << bits);
        let big_x = dx * ((r1 << bits) - y1) + (x1 & mask) * dy;
        // Rust's / and % truncate toward zero, as C's do.
        let mut x = (x1 >> bits) + big_x / fdy;
        let mut d = big_x % fdy;
        if d > 0 {
            x += 1; // ceiling division
            d -= fdy;
        }
        let (mut q, mut r) = (fdx / fdy, fdx % fdy);
        if r < 0 {
            q -= 1; // flooring division
            r += fdy;
        }
        let bound = if swap {
            &mut self.right
        } else {
            &mut self.left
        };
        for y in r1..r2 {
            if y >= lo && y < hi {
                bound[(y - self.y_min as i64) as usize] = x.clamp(0, width as i64) as i32;
            }
            x += q;
            d += r;
            if d > 0 {
                d -= fdy;
                x += 1;
            }
        }
    }
}

/// The rows the polygon covers, or None if it covers no pixel centre.
fn outline(
    poly: &[(i32, i32)],
    front_d: bool,
    rules: RasterRules,
    w: u32,
    h: u32,
) -> Option<Cover> {
    let bits = rules.subpixel_bits;
    let mask = (1i32 << bits) - 1;
    let ys = poly.iter().map(|p| p.1);
    let y_min = ((ys.clone().min()? as i64 + mask as i64) >> bits).max(0) as i32;
    let y_max = ((ys.max()? as i64 + mask as i64) >> bits).min(h as i64) as i32;
    if y_min >= y_max {
        return None;
    }
    let rows = (y_max - y_min) as usize;
    let mut o = Outline {
        y_min,
        y_max,
        left: vec![0; rows],
        right: vec![0; rows],
    };
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        // d = 1 walks the polygon forwards, d = 0 backwards (SetupRoutine's Xq[i + 1 - d]).
        let (from, to) = if front_d { (a, b) } else { (b, a) };
        o.edge(from, to, bits, w as i32);
    }
    // Empty rows at either end are dropped (SetupRoutine trims them).
    let mut first = 0;
    while first < rows && o.left[first] == o.right[first] {
        first += 1;
    }
    let mut last = rows;
    while last > first && o.left[last - 1] == o.right[last - 1] {
        last -= 1;
    }
    if first == last {
        return None;
    }
    let spans = (first..last)
        .map(|i| {
            let (l, r) = (o.left[i].max(0) as u32, o.right[i].max(0) as u32);
            (l, r.max(l))
        })
        .collect();
    Some(Cover::Spans {
        first: (y_min as usize + first) as u32,
        rows: spans,
    })
}

/// SetupRoutine's conditional rotations: the vertex with the smallest y first, then the one
/// with the largest w, keeping the winding.
fn plane_order(v: &[ClipVertex; 3]) -> [usize; 3] {
    let mut o = [0usize, 1, 2];
    let rotate1 = |o: [usize; 3]| [o[1], o[2], o[0]];
    let rotate2 = |o: [usize; 3]| [o[2], o[0], o[1]];
    let y = [v[0].clip.y, v[1].clip.y, v[2].clip.y];
    let y_min = y[0].min(y[1]).min(y[2]);
    if y_min == y[1] {
        o = rotate1(o);
    }
    if y_min == y[2] {
        o = rotate2(o);
    }
    let w = o.map(|i| v[i].clip.w);
    let w_max = w[0].max(w[1]).max(w[2]);
    if w_max == w[1] {
        o = rotate1(o);
    }
    if w_max == w[2] {
        o = rotate2(o);
    }
    o
}

/// The planes of one original triangle: the homogeneous matrix M of SetupRoutine, applied to
/// each attribute, and the depth plane in unscaled pixel units.
struct Planes {
    x0: f32,
    y0: f32,
    m: [[f32; 3]; 3],
    w: [f32; 3],
    depth: Plane,
}

impl Planes {
    fn new(v: [&ClipVertex; 3], proj: [(i32, i32); 3], rules: RasterRules) -> Planes {
        let inv = 1.0 / rules.one() as f32;
        let w = v.map(|v| v.clip.w);
        let rhw0 = 1.0 / if w[0] == 0.0 { 1.0 } else { w[0] };
        let (big_x0, big_y0) = proj[0];
        let dx = |k: usize| proj[k].0.wrapping_sub(big_x0);
        let dy = |k: usize| proj[k].1.wrapping_sub(big_y0);
        let (x1, y1) = (w[1] * inv * dx(1) as f32, w[1] * inv * dy(1) as f32);
        let (x2, y2) = (w[2] * inv * dx(2) as f32, w[2] * inv * dy(2) as f32);
        let a = x1 * y2 - x2 * y1;
        let mut m = [[0.0, 0.0, rhw0], [0.0; 3], [0.0; 3]];
        if a != 0.0 {
            let aa = 1.0 / a;
            let d = aa * rhw0;
            m[0][0] = (y1 * w[2] - y2 * w[1]) * d;
            m[0][1] = (x2 * w[1] - x1 * w[2]) * d;
            m[1] = [y2 * aa, -x2 * aa, 0.0];
            m[2] = [-y1 * aa, x1 * aa, 0.0];
        }
        // Depth: z/w at the snapped vertices, in pixel units (depthRange 1, depthNear 0).
        let z = v.map(|v| v.clip.z * (1.0 / if v.clip.w == 0.0 { 1.0 } else { v.clip.w }));
        let (z1, z2) = (z[1] - z[0], z[2] - z[0]);
        let (px1, py1) = (dx(1) as f32 * inv, dy(1) as f32 * inv);
        let (px2, py2) = (dx(2) as f32 * inv, dy(2) as f32 * inv);
        let dd = 1.0 / (px1 * py2 - px2 * py1);
        let depth = Plane {
            a0: z[0],
            dadx: (py2 * z1 - py1 * z2) * dd,
            dady: (px1 * z2 - px2 * z1) * dd,
        };
        Planes {
            x0: big_x0 as f32 * inv,
            y0: big_y0 as f32 * inv,
            m,
            w,
            depth,
        }
    }

    /// setupGradient: the plane of values `a` at the three vertices.
    fn plane(&self, a: [f32; 3], perspective: bool) -> Plane {
        let i = if perspective {
            a
        } else {
            [a[0] * self.w[0], a[1] * self.w[1], a[2] * self.w[2]]
        };
        let m = &self.m;
        let c = |k: usize| (i[0] * m[0][k] + i[1] * m[1][k]) + i[2] * m[2][k];
        Plane {
            a0: c(2),
            dadx: c(0),
            dady: c(1),
        }
    }
}

/// Set up one triangle as SwiftShader does, with the number of triangles its clipped polygon
/// makes: None if clipping culls it or it covers no pixel centre. `tri` are the vertex stage's
/// outputs; attributes are never clipped.
pub(crate) fn setup(
    tri: &[ClipVertex; 3],
    material: usize,
    target: &Target,
) -> Option<(Setup, usize)> {
    let (width, height, rules) = (target.width, target.height, target.rules);
    let (n_attrs, perspective) = (target.n_attrs, target.perspective);
    let poly = clip_positions(tri.map(|v| v.clip))?;
    let vp = Viewport::new(width, height, rules);
    let proj = tri.map(|v| vp.project(v.clip));
    // Facing from the original triangle's snapped area, its sign flipped when an odd number
    // of vertices has w < 0 (homogeneous rasterization).
    let f = proj.map(|(x, y)| (x as f32, y as f32));
    let mut area =
        (f[0].1 - f[2].1) * f[1].0 + (f[2].1 - f[1].1) * f[0].0 + (f[1].1 - f[0].1) * f[2].0;
    let signs = tri
        .iter()
        .fold(0u32, |s, v| s ^ v.clip.w.to_bits())
        .leading_zeros();
    if signs == 0 {
        area = -area;
    }
    let front = area >= 0.0;
    let poly_proj: Vec<(i32, i32)> = poly.iter().map(|&p| vp.project(p)).collect();
    let cover = outline(&poly_proj, area > 0.0, rules, width, height)?;
    let Cover::Spans { first, rows } = &cover else {
        unreachable!("outline makes spans")
    };
    let min_x = rows.iter().map(|r| r.0).min()?;
    let max_x = rows.iter().map(|r| r.1).max()?;
    if min_x >= max_x {
        return None;
    }
    let (min_y, max_y) = (*first, first + rows.len() as u32 - 1);

    let order = plane_order(tri);
    let v = order.map(|i| &tri[i]);
    let planes = Planes::new(v, order.map(|i| proj[i]), rules);
    let mut attrs = [Plane::default(); MAX_ATTRS];
    for (k, plane) in attrs.iter_mut().enumerate().take(n_attrs) {
        *plane = planes.plane(v.map(|v| v.attrs[k]), perspective);
    }
    let setup = Setup {
        min_x,
        min_y,
        max_x: max_x - 1,
        max_y,
        cover,
        form: PlaneForm::Offset {
            x0: planes.x0,
            y0: planes.y0,
        },
        front,
        depth: planes.depth,
        oow: planes.plane([1.0; 3], true),
        attrs,
        n_attrs,
        flat: tri[0].attrs,
        material,
        subpixel_bits: rules.subpixel_bits,
        depth_band: [0; 3],
        // PixelRoutine::clampDepth: Min(Max(z, 0), 1), Max a select on z > 0 (maxps in LLVM
        // builds, likewise), so a NaN (the depth plane of a triangle whose snapped area is
        // zero, drawn because its clipped polygon's is not) becomes 0.0 and passes LESS.
        depth_nan: 0.0,
    };
    Some((setup, poly.len() - 2))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cpu::raster::tests::{SPLIT_SQUARE, assert_split_square};

    fn at(x: f32, y: f32, w: u32, h: u32) -> ClipVertex {
        ClipVertex {
            clip: Vec4::new(2.0 * x / w as f32 - 1.0, 2.0 * y / h as f32 - 1.0, 0.5, 1.0),
            attrs: [0.0; MAX_ATTRS],
            from_clipper: false,
        }
    }

    #[test]
    fn spans_follow_the_top_left_rule() {
        // A square through pixel centres split on its diagonal: each pixel once; the left and
        // top edges are in, the right and bottom out.
        let (w, h) = (16, 16);
        let tri = |p: [(f32, f32); 3]| {
            let target = crate::cpu::raster::tests::target(w, h, RasterRules::SWIFTSHADER);
            setup(&p.map(|(x, y)| at(x, y, w, h)), 0, &target)
                .expect("covers pixels")
                .0
        };
        let a = tri(SPLIT_SQUARE[0]);
        let b = tri(SPLIT_SQUARE[1]);
        assert_split_square(&a, &b);
        assert!(a.front && b.front == a.front);
    }

    #[test]
    fn snapping_is_to_a_sixteenth_relative_to_pixel_centres() {
        let vp = Viewport::new(16, 16, RasterRules::SWIFTSHADER);
        let p = |x: f32| at(x, 0.5, 16, 16).clip;
        assert_eq!(vp.project(p(0.5)).0, 0);
        assert_eq!(vp.project(p(1.5)).0, 16);
        assert_eq!(vp.project(p(0.5 + 1.0 / 32.0)).0, 0, "a tie rounds to even");
        assert_eq!(vp.project(p(0.5 + 3.0 / 32.0)).0, 2);
    }

    #[test]
    fn the_edge_walk_is_the_exact_ceiling() {
        // Each row's bound is the first column whose centre is on or right of the edge:
        // ceil(x at the row's centre), checked against exact rational arithmetic.
        for &(xa, ya, xb, yb) in &[
            (3, 0, 40, 64),
            (3, 5, -77, 123),
            (-20, -9, 1000, 37),
            (250, 16, 250, 200),
        ] {
            let mut o = Outline {
                y_min: -2,
                y_max: 14,
                left: vec![i32::MIN; 16],
                right: vec![i32::MIN; 16],
            };
            o.edge((xa, ya), (xb, yb), 4, 1 << 20);
            for (i, &x) in o.left.iter().enumerate() {
                let row = i as i64 - 2;
                let (ya, yb, xa, xb) = (ya as i64, yb as i64, xa as i64, xb as i64);
                if 16 * row < ya || 16 * row >= yb {
                    assert_eq!(x, i32::MIN, "row {row} is outside the edge");
                    continue;
                }
                // x at the row's centre, in subpixels: xa + (xb - xa) (16 row - ya) / (yb - ya).
                let num = xa * (yb - ya) + (xb - xa) * (16 * row - ya);
                let den = 16 * (yb - ya);
                let want = num.div_euclid(den) + i64::from(num.rem_euclid(den) != 0);
                assert_eq!(
                    x as i64,
                    want.max(0),
                    "edge {xa},{ya} -> {xb},{yb}, row {row}"
                );
            }
            assert!(
                o.right.iter().all(|&x| x == i32::MIN),
                "a downward edge bounds the left"
            );
        }
    }

    #[test]
    fn a_zero_area_triangle_clipped_to_a_polygon_draws_at_depth_zero() {
        // litmus fuzz --seed 12, case 1442 (tests/depth/zero_area_clipped_swiftshader.toml):
        // the far plane cuts a triangle whose three vertices snap onto one line; the clipped
        // polygon's do not, and its span covers the centre of the 1x1 image. The depth plane,
        // set up from the original snapped triangle, divides by its zero area: NaN, which
        // SwiftShader's clamp makes 0.0 (the device wrote 0.0 there).
        let v = |x, y, z, w| ClipVertex {
            clip: Vec4::new(x, y, z, w),
            attrs: [0.0; MAX_ATTRS],
            from_clipper: false,
        };
        let tri = [
            v(1.3610004, 2.6101742, 29.013779, 29.017708),
            v(0.27194804, 2.1179032, 30.271965, 30.271729),
            v(1.9532412, 0.8637005, 29.92704, 29.927946),
        ];
        let target = crate::cpu::raster::tests::target(1, 1, RasterRules::SWIFTSHADER);
        let (s, triangles) = setup(&tri, 0, &target).expect("the clipped polygon covers");
        assert_eq!(triangles, 2, "the far plane made a quadrilateral");
        assert_eq!(s.row_span(0), (0, 1));
        assert!(s.eval(&s.depth, 0.0, 0.0).is_nan());
        assert_eq!(s.depth_at(0, 0).to_bits(), 0.0f32.to_bits());
    }

    #[test]
    fn clipping_keeps_the_polygon_inside_the_volume() {
        let p = [
            Vec4::new(0.0, 0.0, 0.5, 1.0),
            Vec4::new(3.0, 0.0, 0.5, 1.0),
            Vec4::new(0.0, 0.5, -0.5, 1.0),
        ];
        let poly = clip_positions(p).expect("part is inside");
        assert_ne!(poly, p.to_vec(), "clipped");
        assert!(poly.len() >= 3);
        for v in &poly {
            assert!(v.x <= v.w + 1e-6 && v.z >= -1e-6, "{v:?}");
        }
        assert!(
            clip_positions(p.map(|v| v + Vec4::new(5.0, 0.0, 1.0, 0.0))).is_none(),
            "all right of the volume"
        );
    }
}
