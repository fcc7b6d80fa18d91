//! Primitive assembly and rasterization: viewport transform, snapping, facing, edge functions,
//! the top-left fill rule, and the attribute planes fragments are interpolated from.
//!
//! Rules (docs/rasterization.md), as lavapipe applies them:
//! - window coordinates: x_w = (x_c * (1 / w_c)) * (width / 2) + width / 2, likewise y; z_w = z_c / w_c;
//! - snapped to 1/256 pixel (8 subpixel bits) relative to pixel centres: X = round((x_w - 0.5) * 256),
//!   so the integer lattice X = 256 * i is the centre of pixel column i;
//! - 64-bit integer edge functions; a pixel is covered when it is inside all three edges, where
//!   "inside" includes the edge itself only for top and left edges (top-left rule, y down);
//! - zero-area triangles (in snapped coordinates) cover nothing;
//! - facing from the snapped signed area: counter-clockwise on screen is front-facing.

use super::clip::{ClipVertex, MAX_ATTRS};

/// How a driver rasterizes, as far as the model lets it vary: passed in, not built in, so the
/// model follows the device it judges. `subpixel_bits` is the device's reported
/// subPixelPrecisionBits; the arithmetic is a per-driver profile (docs/rasterization.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RasterRules {
    /// Bits of subpixel precision window coordinates snap to (the device's
    /// subPixelPrecisionBits).
    pub(crate) subpixel_bits: u32,
    /// Whose snapping, clipping, coverage and plane arithmetic the model reproduces.
    pub(crate) arithmetic: Arithmetic,
}

/// The two rasterizers whose arithmetic the model reproduces bit for bit. Both apply the
/// top-left fill rule to pixel centres; they differ in how they get there.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Arithmetic {
    /// Mesa's llvmpipe (lavapipe): Mesa's draw module clips each triangle into a fan with
    /// interpolated attributes; 64-bit edge functions; attribute planes from the unsnapped
    /// window coordinates, evaluated with fused multiply-adds.
    Lavapipe,
    /// Google's SwiftShader: positions alone are clipped, into one polygon; its edges are
    /// walked scanline by scanline (an exact integer DDA giving each row's span
    /// `left <= x < right`); attribute planes are set up once per original triangle from the
    /// snapped vertices in homogeneous form (the clipped vertices carry no attributes), and
    /// evaluated unfused relative to the vertex with the largest w.
    SwiftShader,
}

impl RasterRules {
    /// lavapipe (Mesa 22.3): 8 subpixel bits.
    pub const LAVAPIPE: RasterRules = RasterRules {
        subpixel_bits: 8,
        arithmetic: Arithmetic::Lavapipe,
    };
    /// SwiftShader as Chromium builds it (SWIFTSHADER_LEGACY_PRECISION): 4 subpixel bits.
    pub const SWIFTSHADER: RasterRules = RasterRules {
        subpixel_bits: 4,
        arithmetic: Arithmetic::SwiftShader,
    };

    /// One pixel in subpixel units.
    pub(crate) fn one(self) -> i64 {
        1 << self.subpixel_bits
    }

    /// Snap a window coordinate to the subpixel grid whose integer points are pixel centres.
    /// Rounds to nearest, ties to even (the x86 conversion lavapipe uses).
    pub(crate) fn snap(self, v: f32) -> i64 {
        ((v - 0.5) * self.one() as f32).round_ties_even() as i64
    }
}

/// A vertex in window coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct WindowVertex {
    pub(crate) x: f32,
    pub(crate) y: f32,
    pub(crate) z: f32,
    /// 1 / w_clip.
    pub(crate) oow: f32,
}

/// Viewport transform of a vertex for a width x height framebuffer, in the arithmetic of the
/// part of lavapipe that computes it. A vertex of the vertex stage gets its window position in
/// the vertex shader (Mesa's draw_llvm.c `generate_viewport`: `(x * (1 / w)) * scale +
/// translate` through llvm.fmuladd, one rounding on a CPU with FMA); a vertex the clipper made
/// gets it in draw_pipe_clip.c's C, each step rounded. Depth is `z * (1 / w)` either way (scale
/// 1, translate 0). The last bit matters: the planes are set up from these unsnapped positions,
/// and one ulp of x moves a steep depth plane's value by several (measured on lavapipe's depth
/// buffer: tests/drivers/depth.rs). Inlined: it is part of `setup`'s per-triangle work.
#[inline]
pub(crate) fn to_window(v: &ClipVertex, width: u32, height: u32) -> WindowVertex {
    let clip = v.clip;
    let oow = 1.0 / clip.w;
    let (sx, sy) = (width as f32 * 0.5, height as f32 * 0.5);
    if !v.from_clipper {
        return WindowVertex {
            x: (clip.x * oow).mul_add(sx, sx),
            y: (clip.y * oow).mul_add(sy, sy),
            z: clip.z * oow,
            oow,
        };
    }
    WindowVertex {
        x: clip.x * oow * sx + sx,
        y: clip.y * oow * sy + sy,
        z: clip.z * oow,
        oow,
    }
}

/// One edge function E(p) = c - dcdx * px + dcdy * py (>= 0 covered, bias included).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Edge {
    pub(crate) c: i64,
    pub(crate) dcdx: i64,
    pub(crate) dcdy: i64,
}

impl Edge {
    /// Edge from (x0, y0) to (x1, y1) of a triangle in canonical orientation, with the
    /// top-left rule folded into c.
    pub(crate) fn new(x0: i64, y0: i64, x1: i64, y1: i64) -> Edge {
        let dcdx = y0 - y1;
        let dcdy = x0 - x1;
        let mut c = dcdx * x0 - dcdy * y0;
        if is_top_left(dcdx, dcdy) {
            c += 1;
        }
        // Covered when E - 1 >= 0: store c - 1 so the test is a plain sign check.
        Edge {
            c: c - 1,
            dcdx,
            dcdy,
        }
    }

    #[inline]
    pub(crate) fn eval(&self, px: i64, py: i64) -> i64 {
        self.c - self.dcdx * px + self.dcdy * py
    }
}

/// Top and left edges (y down, canonical orientation) include pixel centres exactly on them.
pub(crate) fn is_top_left(dcdx: i64, dcdy: i64) -> bool {
    dcdx < 0 || (dcdx == 0 && dcdy > 0)
}

/// Twice the signed area in snapped coordinates with lavapipe's sign: > 0 is the canonical
/// orientation (counter-clockwise on screen, front-facing).
pub(crate) fn area(x: [i64; 3], y: [i64; 3]) -> i64 {
    (x[0] - x[1]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[0] - y[1])
}

/// A plane a(x, y) = a0 + dadx * x + dady * y over pixel indices: the value at the centre of
/// pixel (x, y). Coefficients and evaluation follow lavapipe's setup (lp_state_setup.c) and
/// interpolation (lp_bld_interp.c), including the fused multiply-adds of the evaluation, so the
/// model rounds where the driver rounds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Plane {
    pub(crate) a0: f32,
    pub(crate) dadx: f32,
    pub(crate) dady: f32,
}

/// The triangle-wide factors every plane of a triangle shares.
#[derive(Clone, Copy, Debug)]
struct PlaneSetup {
    x0c: f32,
    y0c: f32,
    dx01: f32,
    dy01: f32,
    dx20: f32,
    dy20: f32,
}

impl PlaneSetup {
    fn new(v: &[WindowVertex; 3]) -> PlaneSetup {
        let (dx01, dy01) = (v[0].x - v[1].x, v[0].y - v[1].y);
        let (dx20, dy20) = (v[2].x - v[0].x, v[2].y - v[0].y);
        let ooa = 1.0 / (dx01 * dy20 - dy01 * dx20);
        PlaneSetup {
            x0c: v[0].x - 0.5,
            y0c: v[0].y - 0.5,
            dx01: dx01 * ooa,
            dy01: dy01 * ooa,
            dx20: dx20 * ooa,
            dy20: dy20 * ooa,
        }
    }

    fn plane(&self, a: [f32; 3]) -> Plane {
        let da01 = a[0] - a[1];
        let da20 = a[2] - a[0];
        let dadx = da01 * self.dy20 - da20 * self.dy01;
        let dady = da20 * self.dx01 - da01 * self.dx20;
        Plane {
            a0: a[0] - (dadx * self.x0c + dady * self.y0c),
            dadx,
            dady,
        }
    }
}

impl Plane {
    /// The value at the centre of pixel (px, py).
    #[inline(always)]
    pub(crate) fn at(&self, px: f32, py: f32) -> f32 {
        self.dady.mul_add(py, self.dadx.mul_add(px, self.a0))
    }
}

/// Which pixel centres a primitive covers.
#[derive(Clone, Debug)]
pub(crate) enum Cover {
    /// Inside all three edge functions (lavapipe).
    Edges([Edge; 3]),
    /// Row `first + i` covers `left <= x < right` for `(left, right) = rows[i]` (SwiftShader).
    Spans { first: u32, rows: Vec<(u32, u32)> },
    /// Nothing: a triangle of zero snapped area, kept by the spec profile for its edge band.
    Band([Edge; 3]),
}

/// How a plane is evaluated at a pixel centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum PlaneForm {
    /// a0 + dadx * x + dady * y over pixel indices, with fused multiply-adds (lavapipe).
    Fused,
    /// (x - x0) * dadx + (a0 + (y - y0) * dady), unfused, relative to a snapped vertex
    /// (SwiftShader; a0 is the value at that vertex).
    Offset { x0: f32, y0: f32 },
}

/// A triangle ready to rasterize: coverage, bounding box, facing and interpolation planes.
#[derive(Clone, Debug)]
pub(crate) struct Setup {
    pub(crate) cover: Cover,
    pub(crate) form: PlaneForm,
    /// Inclusive pixel bounds, clamped to the framebuffer.
    pub(crate) min_x: u32,
    pub(crate) min_y: u32,
    pub(crate) max_x: u32,
    pub(crate) max_y: u32,
    pub(crate) front: bool,
    pub depth: Plane,
    /// 1/w, for perspective-correct interpolation.
    pub(crate) oow: Plane,
    /// Each attribute (multiplied by 1/w when perspective-correct).
    pub(crate) attrs: [Plane; MAX_ATTRS],
    pub(crate) n_attrs: usize,
    /// The provoking vertex's attributes (flat shading).
    pub(crate) flat: [f32; MAX_ATTRS],
    pub material: usize,
    /// The subpixel bits the edges are in (pixel centres are at multiples of 1 << this).
    pub(crate) subpixel_bits: u32,
    /// Extra band (subpixel units) of each edge for the spec profile: an edge the near or far
    /// plane made lies where depth crosses 0 or 1, which a driver's last bit of depth moves by
    /// DEPTH_EPSILON / the depth slope (far, for a triangle grazing the plane). 0 otherwise.
    pub(crate) depth_band: [i64; 3],
    /// What the driver's clamp of depth to [0, 1] makes of a NaN (a plane set up from a
    /// triangle whose snapped area is zero divides by it): lavapipe's min-then-max gives 1.0,
    /// which never passes LESS; SwiftShader's compare-and-select max gives 0.0, which does.
    pub(crate) depth_nan: f32,
}

/// What every triangle of a frame is set up for: its attributes, the framebuffer and the rules.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Target {
    /// Attributes each vertex carries.
    pub(crate) n_attrs: usize,
    /// Perspective-correct interpolation (the planes hold a / w).
    pub(crate) perspective: bool,
    pub width: u32,
    pub height: u32,
    pub(crate) rules: RasterRules,
    /// The spec profile: a triangle that covers no pixel centre here (zero snapped area, kept
    /// as a `Cover::Band`, or no centre inside its bounds) is kept for its edge band, since
    /// another driver's snapping may make it cover pixels.
    pub(crate) keep_zero_area: bool,
    /// The attributes are a front and a back RGBA color (Gouraud) and only the side a triangle
    /// shows is read: the other side's planes are not set up.
    pub(crate) two_colors: bool,
}

/// Assemble and set up one post-clip triangle; None if it has zero area after snapping (unless
/// `target.keep_zero_area`; then only if it has no area at all) or is entirely off the
/// framebuffer.
pub(crate) fn setup(tri: &[ClipVertex; 3], material: usize, target: &Target) -> Option<Setup> {
    let (n_attrs, rules) = (target.n_attrs, target.rules);
    let (width, height, keep_zero_area) = (target.width, target.height, target.keep_zero_area);
    let mut win = tri.map(|v| to_window(&v, width, height));
    let mut x = win.map(|w| rules.snap(w.x));
    let mut y = win.map(|w| rules.snap(w.y));
    let a = area(x, y);
    let band_only = a == 0;
    if band_only && !keep_zero_area {
        return None;
    }
    // Facing from the snapped area, or for a band from the unsnapped one.
    let unsnapped = (win[0].x - win[1].x) * (win[2].y - win[0].y)
        - (win[2].x - win[0].x) * (win[0].y - win[1].y);
    if band_only && !(unsnapped != 0.0 && unsnapped.is_finite()) {
        return None;
    }
    let front = if band_only { unsnapped > 0.0 } else { a > 0 };
    let mut order = [0, 1, 2];
    if !front {
        // Canonical orientation, keeping vertex 0 (the provoking vertex) first.
        x.swap(1, 2);
        y.swap(1, 2);
        win.swap(1, 2);
        order.swap(1, 2);
    }
    let edges = [
        Edge::new(x[0], y[0], x[1], y[1]),
        Edge::new(x[1], y[1], x[2], y[2]),
        Edge::new(x[2], y[2], x[0], y[0]),
    ];
    // Pixel i's centre is at one * i: the covered columns lie in [ceil(min/one), floor(max/one)].
    let one = rules.one();
    let lo = |m: i64| m.div_euclid(one) + i64::from(m.rem_euclid(one) != 0);
    let hi = |m: i64| m.div_euclid(one);
    let (xmin, xmax) = (*x.iter().min().expect("3"), *x.iter().max().expect("3"));
    let (ymin, ymax) = (*y.iter().min().expect("3"), *y.iter().max().expect("3"));
    let (mut min_x, mut max_x) = (lo(xmin), hi(xmax));
    let (mut min_y, mut max_y) = (lo(ymin), hi(ymax));
    if keep_zero_area && (min_x > max_x || min_y > max_y) {
        // No pixel centre inside the bounds: for the spec profile kept with the pixels around
        // it, which it does not cover, because another driver's snapping might give it one.
        (min_x, max_x, min_y, max_y) = (hi(xmin), lo(xmax), hi(ymin), lo(ymax));
    }
    let (min_x, max_x) = (min_x.max(0), max_x.min(width as i64 - 1));
    let (min_y, max_y) = (min_y.max(0), max_y.min(height as i64 - 1));
    if min_x > max_x || min_y > max_y {
        return None;
    }
    let ps = PlaneSetup::new(&win);
    let attrs = attribute_planes(tri, &win, order, &ps, target, front);
    let depth = ps.plane(win.map(|w| w.z));
    let depth_band = if keep_zero_area {
        clip_plane_bands(&win, &depth, one)
    } else {
        [0; 3]
    };
    Some(Setup {
        cover: if band_only {
            Cover::Band(edges)
        } else {
            Cover::Edges(edges)
        },
        form: PlaneForm::Fused,
        min_x: min_x as u32,
        min_y: min_y as u32,
        max_x: max_x as u32,
        max_y: max_y as u32,
        front,
        depth,
        oow: ps.plane(win.map(|w| w.oow)),
        attrs,
        n_attrs,
        flat: tri[0].attrs,
        material,
        subpixel_bits: rules.subpixel_bits,
        depth_band,
        // lp_build_depth_clamp: min(z, 1) then max(z, 0), SSE's minps returning its second
        // operand for a NaN.
        depth_nan: 1.0,
    })
}

/// How far depth may be off where it meets the clip volume's near or far plane: a few units in
/// the last place of 1.0, the float arithmetic of another clipper and vertex transform.
pub(crate) const DEPTH_EPSILON: f32 = 1e-6;

/// The widest band a clip-plane edge gets, in pixels: a triangle all but parallel to the plane
/// would otherwise leave its whole interior open.
const MAX_DEPTH_BAND_PIXELS: f32 = 64.0;

/// The extra band of each edge (vertices in canonical order, edge i from vertex i to i+1) that
/// lies on the near or far plane (both ends at depth 0 or 1): DEPTH_EPSILON over the depth
/// slope, in subpixel units (`one` a pixel).
fn clip_plane_bands(win: &[WindowVertex; 3], depth: &Plane, one: i64) -> [i64; 3] {
    let on_plane = |z: f32| (1.0 - z).abs() <= DEPTH_EPSILON || z.abs() <= DEPTH_EPSILON;
    let slope = depth.dadx.abs().max(depth.dady.abs());
    let pixels = if slope > 0.0 {
        (DEPTH_EPSILON / slope).min(MAX_DEPTH_BAND_PIXELS)
    } else {
        MAX_DEPTH_BAND_PIXELS
    };
    [0, 1, 2].map(|i| {
        let (a, b) = (win[i].z, win[(i + 1) % 3].z);
        if on_plane(a) && on_plane(b) {
            (pixels * one as f32).ceil() as i64
        } else {
            0
        }
    })
}

/// The planes of the attributes a triangle's fragments read (Gouraud: the side it shows), the
/// vertices in `order`, multiplied by 1/w when perspective-correct.
fn attribute_planes(
    tri: &[ClipVertex; 3],
    win: &[WindowVertex; 3],
    order: [usize; 3],
    ps: &PlaneSetup,
    target: &Target,
    front: bool,
) -> [Plane; MAX_ATTRS] {
    let mut attrs = [Plane::default(); MAX_ATTRS];
    let used = match (target.two_colors, front) {
        (true, true) => 0..4,
        (true, false) => 4..8,
        (false, _) => 0..target.n_attrs,
    };
    for (k, plane) in attrs.iter_mut().enumerate().take(target.n_attrs) {
        if !used.contains(&k) {
            continue;
        }
        let values = [0, 1, 2].map(|i| {
            let v = tri[order[i]].attrs[k];
            if target.perspective {
                v * win[i].oow
            } else {
                v
            }
        });
        *plane = ps.plane(values);
    }
    attrs
}

impl Setup {
    /// Is the centre of pixel (px, py) covered?
    #[inline(always)]
    pub(crate) fn covers(&self, px: u32, py: u32) -> bool {
        match &self.cover {
            Cover::Edges(edges) => {
                let (sx, sy) = (
                    (px as i64) << self.subpixel_bits,
                    (py as i64) << self.subpixel_bits,
                );
                edges.iter().all(|e| e.eval(sx, sy) >= 0)
            }
            Cover::Spans { first, rows } => py
                .checked_sub(*first)
                .and_then(|i| rows.get(i as usize))
                .is_some_and(|&(l, r)| l <= px && px < r),
            Cover::Band(_) => false,
        }
    }

    /// The pixels of row `py` this triangle covers, as a half-open range of columns within its
    /// bounds: the same pixels `covers` accepts, found per row instead of per pixel (each edge
    /// function is linear along the row, so its sign changes once).
    #[inline(always)]
    pub(crate) fn row_span(&self, py: u32) -> (u32, u32) {
        let (lo, hi) = (self.min_x as i64, self.max_x as i64 + 1);
        match &self.cover {
            Cover::Edges(edges) => {
                let sy = (py as i64) << self.subpixel_bits;
                let one = 1i64 << self.subpixel_bits;
                let (mut a, mut b) = (lo, hi);
                for e in edges {
                    // Covered where k - d * px >= 0, with k = c + dcdy * sy and d = dcdx * one.
                    let (k, d) = (e.c + e.dcdy * sy, e.dcdx * one);
                    if d > 0 {
                        b = b.min(floor_div(k, d) + 1);
                    } else if d < 0 {
                        // px >= -k / m with m = -d > 0, rounded up: -floor(k / m).
                        a = a.max(-floor_div(k, -d));
                    } else if k < 0 {
                        return (0, 0);
                    }
                }
                if a >= b { (0, 0) } else { (a as u32, b as u32) }
            }
            Cover::Spans { first, rows } => {
                match py.checked_sub(*first).and_then(|i| rows.get(i as usize)) {
                    Some(&(l, r)) if l < r => (l.max(self.min_x), r.min(self.max_x + 1)),
                    _ => (0, 0),
                }
            }
            Cover::Band(_) => (0, 0),
        }
    }

    /// Could another conformant rasterizer cover (px, py) differently? True when the centre is
    /// inside the triangle grown by `slack` subpixel units and outside it shrunk by as much:
    /// the band in which a driver snapping the vertices differently (by up to about a subpixel
    /// unit each, which the spec's subPixelPrecisionBits allows), or breaking a tie otherwise,
    /// may flip the pixel. For edge-function setups only (the "spec" profile renders so).
    pub(crate) fn uncertain(&self, px: i64, py: i64, slack: i64) -> bool {
        let (Cover::Edges(edges) | Cover::Band(edges)) = &self.cover else {
            return false;
        };
        let (sx, sy) = (px << self.subpixel_bits, py << self.subpixel_bits);
        let mut near = false;
        for (e, extra) in edges.iter().zip(self.depth_band) {
            if e.dcdx == 0 && e.dcdy == 0 {
                continue; // a zero-length edge (two vertices snapped together) bounds nothing
            }
            let band = slack.max(extra) * (e.dcdx.abs() + e.dcdy.abs());
            let v = e.eval(sx, sy);
            if v < -band {
                return false;
            }
            near |= v <= band;
        }
        near
    }

    /// A plane's value at the centre of pixel (px, py), in this setup's form.
    #[inline(always)]
    pub(crate) fn eval(&self, p: &Plane, px: f32, py: f32) -> f32 {
        match self.form {
            PlaneForm::Fused => p.at(px, py),
            PlaneForm::Offset { x0, y0 } => (px - x0) * p.dadx + (p.a0 + (py - y0) * p.dady),
        }
    }

    /// How far depth may be off at a pixel when the vertices move by `shift` pixels: the
    /// depth test is open between fragments closer than the sum of theirs.
    pub(crate) fn depth_slack(&self, shift: f32) -> f32 {
        (self.depth.dadx.abs() + self.depth.dady.abs()) * shift + 1e-6
    }

    /// Interpolated attributes at the centre of pixel (px, py): a / (1/w) for perspective-correct
    /// attributes, as the driver does (one division, then a multiply per attribute).
    #[inline(always)]
    pub(crate) fn attributes(&self, px: u32, py: u32, perspective: bool) -> [f32; MAX_ATTRS] {
        self.attributes_at(px as f32, py as f32, perspective)
    }

    /// Interpolated attributes at any point (pixel units, pixel centres at integers): the spec
    /// profile samples beside the centre to bound what other interpolation may give.
    // Always inlined: called from the FMA-enabled tile loop, where mul_add must become the
    // instruction rather than a call to libm's fmaf (cpu/tiles.rs, shade_tile_fma).
    #[inline(always)]
    pub(crate) fn attributes_at(&self, px: f32, py: f32, perspective: bool) -> [f32; MAX_ATTRS] {
        self.attributes_in(px, py, perspective, 0..self.n_attrs)
    }

    /// Only the attributes `range` (the others 0): the fragment stage may need just some, as
    /// Gouraud needs the front or the back color. Each is computed as `attributes_at` would.
    #[inline(always)]
    pub(crate) fn attributes_in(
        &self,
        px: f32,
        py: f32,
        perspective: bool,
        range: std::ops::Range<usize>,
    ) -> [f32; MAX_ATTRS] {
        // The form is chosen once, outside the loop over planes, so each loop is as tight as
        // a single form's would be.
        match self.form {
            PlaneForm::Fused => self.interpolate(|p| p.at(px, py), perspective, range),
            PlaneForm::Offset { x0, y0 } => {
                let (dx, dy) = (px - x0, py - y0);
                self.interpolate(|p| dx * p.dadx + (p.a0 + dy * p.dady), perspective, range)
            }
        }
    }

    #[inline(always)]
    fn interpolate(
        &self,
        eval: impl Fn(&Plane) -> f32,
        perspective: bool,
        range: std::ops::Range<usize>,
    ) -> [f32; MAX_ATTRS] {
        let mut out = [0.0; MAX_ATTRS];
        let w = if perspective {
            1.0 / eval(&self.oow)
        } else {
            1.0
        };
        // One RGBA color (Gouraud's side): four planes with a fixed count, which the compiler
        // turns into one vector operation of each kind; the same operations lane by lane.
        if range.len() == 4 && range.end <= self.n_attrs {
            let k = range.start;
            let p = &self.attrs[k..k + 4];
            let a = [eval(&p[0]), eval(&p[1]), eval(&p[2]), eval(&p[3])];
            let a = if perspective { a.map(|a| a * w) } else { a };
            out[k..k + 4].copy_from_slice(&a);
            return out;
        }
        // Phong's position and normal: six, likewise.
        if range == (0..6) && self.n_attrs >= 6 {
            let p = &self.attrs[..6];
            let a = [
                eval(&p[0]),
                eval(&p[1]),
                eval(&p[2]),
                eval(&p[3]),
                eval(&p[4]),
                eval(&p[5]),
            ];
            let a = if perspective { a.map(|a| a * w) } else { a };
            out[..6].copy_from_slice(&a);
            return out;
        }
        let end = range.end.min(self.n_attrs);
        let range = range.start.min(end)..end;
        for (o, plane) in out[range.clone()].iter_mut().zip(&self.attrs[range]) {
            let a = eval(plane);
            *o = if perspective { a * w } else { a };
        }
        out
    }

    /// Window-space depth at the centre of pixel (px, py), clamped to the viewport's [0, 1].
    #[inline(always)]
    pub(crate) fn depth_at(&self, px: u32, py: u32) -> f32 {
        let z = self.eval(&self.depth, px as f32, py as f32);
        if z.is_nan() {
            self.depth_nan
        } else {
            z.clamp(0.0, 1.0)
        }
    }
}

/// floor(k / d) for d > 0, exactly as `k.div_euclid(d)`, through a float division and a one-step
/// correction: an i64 division costs several times more, and this runs per row and edge.
#[inline(always)]
fn floor_div(k: i64, d: i64) -> i64 {
    const EXACT: u64 = 1 << 52;
    if k.unsigned_abs() >= EXACT || d as u64 >= EXACT {
        return k.div_euclid(d);
    }
    // Both are exact as f64 and the quotient is correctly rounded, so its floor is off by at
    // most one where k / d is within an ulp of an integer.
    let q = (k as f64 / d as f64).floor() as i64;
    if q * d > k {
        q - 1
    } else if (q + 1) * d <= k {
        q + 1
    } else {
        q
    }
}

#[cfg(test)]
pub(crate) mod tests {
    #[test]
    fn floor_div_is_div_euclid() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for i in 0..1_000_000 {
            let bits = 8 + (i % 48) as u32;
            let k = (next() >> (64 - bits)) as i64 - (1i64 << (bits - 1));
            let d = 1 + (next() >> (64 - bits.min(40))) as i64;
            // Near-integer quotients too: k a multiple of d, give or take one.
            let k = if i % 3 == 0 {
                (k / d) * d + (i % 5) as i64 - 2
            } else {
                k
            };
            assert_eq!(super::floor_div(k, d), k.div_euclid(d), "{k} / {d}");
        }
        assert_eq!(
            super::floor_div(i64::MIN + 1, 3),
            (i64::MIN + 1).div_euclid(3)
        );
    }

    use super::*;
    use glam::Vec4;

    #[test]
    fn window_positions_round_as_the_stage_that_makes_them() {
        // Seed 11 case 864 of `litmus fuzz`: x_c * 151 + 151 is 209.1208114... exactly, which
        // one rounding (the vertex shader's fused multiply-add) takes to 209.12080 and two
        // (the clipper's C) to 209.12082: one ulp, and that triangle's depth plane, set up from
        // it, moved the depth at pixel 208,227 by 3 ulp, enough to turn a depth tie.
        let mut v = ClipVertex {
            clip: Vec4::new(f32::from_bits(0x3ec5_1267), 0.965_919_1, 0.401_795_1, 1.0),
            attrs: [0.0; MAX_ATTRS],
            from_clipper: false,
        };
        let shader = to_window(&v, 302, 231);
        v.from_clipper = true;
        let clipper = to_window(&v, 302, 231);
        assert_eq!(shader.x, 209.120_8);
        assert_eq!(shader.x.to_bits() + 1, clipper.x.to_bits());
        assert_eq!(clipper.x, (v.clip.x * 151.0) + 151.0);
        assert_eq!(shader.z, clipper.z);
    }

    /// A target without attributes.
    pub(crate) fn target(width: u32, height: u32, rules: RasterRules) -> Target {
        Target {
            n_attrs: 0,
            perspective: true,
            width,
            height,
            rules,
            keep_zero_area: false,
            two_colors: false,
        }
    }

    fn tri_px(pts: [(f32, f32); 3], w: u32, h: u32) -> Option<Setup> {
        // Window coordinates given directly: clip = ((2x/w - 1), (2y/h - 1), 0.5, 1).
        let v = pts.map(|(x, y)| ClipVertex {
            clip: Vec4::new(2.0 * x / w as f32 - 1.0, 2.0 * y / h as f32 - 1.0, 0.5, 1.0),
            attrs: [0.0; MAX_ATTRS],
            from_clipper: false,
        });
        setup(&v, 0, &target(w, h, RasterRules::LAVAPIPE))
    }

    /// Every pixel a setup covers, row by row.
    pub(crate) fn coverage(s: &Setup) -> Vec<(u32, u32)> {
        let mut v = Vec::new();
        for y in s.min_y..=s.max_y {
            for x in s.min_x..=s.max_x {
                if s.covers(x, y) {
                    v.push((x, y));
                }
            }
        }
        v
    }

    #[test]
    fn snapping_puts_pixel_centres_on_the_lattice() {
        let snap = |v| RasterRules::LAVAPIPE.snap(v);
        assert_eq!(snap(0.5), 0);
        assert_eq!(snap(1.5), 256);
        assert_eq!(snap(0.5 + 1.0 / 512.0), 0, "a tie rounds to even");
        assert_eq!(snap(0.5 + 3.0 / 512.0), 2);
    }

    #[test]
    fn fewer_subpixel_bits_snap_coarser_and_cover_differently() {
        let four = RasterRules {
            subpixel_bits: 4,
            ..RasterRules::LAVAPIPE
        };
        assert_eq!(four.snap(1.5), 16);
        assert_eq!(
            four.snap(0.5 + 1.0 / 32.0),
            0,
            "a tie at 1/32 rounds to even"
        );
        assert_eq!(RasterRules::LAVAPIPE.snap(0.5 + 1.0 / 32.0), 8);
        // A sliver a third of a pixel wide across the centre of column 2 (x = 2.5): 8 bits
        // keep its edges apart and cover the centre; with 1 bit both edges snap onto the
        // same half-pixel grid and the sliver has no area left.
        let v = [(2.4f32, 0.5f32), (2.7, 0.5), (2.4, 3.5)].map(|(x, y)| ClipVertex {
            clip: Vec4::new(2.0 * x / 8.0 - 1.0, 2.0 * y / 8.0 - 1.0, 0.5, 1.0),
            attrs: [0.0; MAX_ATTRS],
            from_clipper: false,
        });
        let fine = setup(&v, 0, &target(8, 8, RasterRules::LAVAPIPE)).expect("has area");
        assert!(fine.covers(2, 1));
        assert!(
            setup(
                &v,
                0,
                &target(
                    8,
                    8,
                    RasterRules {
                        subpixel_bits: 1,
                        ..RasterRules::LAVAPIPE
                    }
                )
            )
            .is_none()
        );
    }

    #[test]
    fn row_spans_are_exactly_the_covered_pixels() {
        // Pseudo-random triangles, both windings, subpixel positions, partly off screen.
        let mut seed = 12345u32;
        let mut next = || {
            seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
            (seed >> 8) as f32 / (1 << 24) as f32
        };
        for _ in 0..400 {
            let p = [0, 1, 2].map(|_| (next() * 40.0 - 4.0, next() * 30.0 - 3.0));
            let Some(s) = tri_px(p, 32, 24) else { continue };
            for y in s.min_y..=s.max_y {
                let (a, b) = s.row_span(y);
                for x in s.min_x..=s.max_x {
                    assert_eq!(s.covers(x, y), a <= x && x < b, "{p:?} at {x},{y}");
                }
            }
        }
    }

    #[test]
    fn a_square_split_in_two_covers_each_pixel_once() {
        // Two triangles sharing the diagonal of an 8x8 square whose edges run through pixel centres.
        let (w, h) = (16, 16);
        let a = tri_px(SPLIT_SQUARE[0], w, h).unwrap();
        let b = tri_px(SPLIT_SQUARE[1], w, h).unwrap();
        assert_split_square(&a, &b);
    }

    /// An 8x8 square whose edges run through pixel centres, split on its diagonal.
    pub(crate) const SPLIT_SQUARE: [Tri; 2] = [
        [(2.5, 2.5), (2.5, 10.5), (10.5, 10.5)],
        [(2.5, 2.5), (10.5, 10.5), (10.5, 2.5)],
    ];
    type Tri = [(f32, f32); 3];

    /// The two halves of SPLIT_SQUARE cover each pixel once, and by the top-left rule the
    /// centres on the left and top edges are in, those on the right and bottom out.
    pub(crate) fn assert_split_square(a: &Setup, b: &Setup) {
        let mut all = coverage(a);
        all.extend(coverage(b));
        let n = all.len();
        all.sort();
        all.dedup();
        assert_eq!(all.len(), n, "a pixel on the shared edge was covered twice");
        assert_eq!(n, 64);
        assert!(all.contains(&(2, 2)) && !all.contains(&(10, 2)) && !all.contains(&(2, 10)));
    }

    #[test]
    fn facing_follows_the_screen_winding() {
        // Counter-clockwise on screen (y down): (0,0) -> (0,8) -> (8,0).
        assert!(
            tri_px([(1.0, 1.0), (1.0, 9.0), (9.0, 1.0)], 16, 16)
                .unwrap()
                .front
        );
        assert!(
            !tri_px([(1.0, 1.0), (9.0, 1.0), (1.0, 9.0)], 16, 16)
                .unwrap()
                .front
        );
    }

    #[test]
    fn zero_area_and_offscreen_triangles_cover_nothing() {
        assert!(tri_px([(1.0, 1.0), (5.0, 5.0), (9.0, 9.0)], 16, 16).is_none());
        // A sub-pixel triangle between pixel centres.
        let s = tri_px([(2.6, 2.6), (2.9, 2.6), (2.6, 2.9)], 16, 16);
        assert!(s.is_none_or(|s| coverage(&s).is_empty()));
    }
}
