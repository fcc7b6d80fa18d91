//! The reference for any conformant driver (docs/conformance.md, "Verdicts for any driver"):
//! beside the model's exact image, per pixel the range of values a driver sampling within the
//! snapping slack of the pixel centre may give, and the pixels the spec leaves open (edge bands,
//! depth ties).

use super::*;

/// Subpixel units the spec's freedom lets a vertex move: the device may snap to its grid by
/// another rounding (1 unit), and clip and transform with other float arithmetic (far below a
/// unit); 3 units is that with room to spare, measured against two drivers
/// (docs/conformance.md, "Verdicts for any driver").
pub(crate) const SPEC_SLACK: i64 = 3;

/// How far the spec lets a vertex move, in the two units the bounds use.
#[derive(Clone, Copy, Debug)]
pub(super) struct Slack {
    /// Subpixel units (edge bands, in edge-function arithmetic).
    pub(super) units: i64,
    /// Pixels (sampling beside a centre, depth slopes).
    pub(super) pixels: f32,
}

/// The spec profile's second pass over a tile, once the winners are known: each winner's color
/// range (sampled `shift` pixels beside the centre), and the open pixels (edge bands and
/// depth ties) with the range of every color a primitive there could give.
pub(super) fn spec_pass(tc: &TileCtx, index: u32, slack: Slack, owner: &[u32], out: &mut TileOut) {
    let shift = slack.pixels;
    let (x0, y0) = (out.x0, out.y0);
    let (w, h) = (TILE.min(tc.width - x0), TILE.min(tc.height - y0));
    let n = (w * h) as usize;
    (out.lo, out.hi) = (out.color.clone(), out.color.clone());
    out.open = vec![false; n];
    (out.olo, out.ohi) = (
        vec![glam::Vec4::INFINITY; n],
        vec![glam::Vec4::NEG_INFINITY; n],
    );
    for &i in &tc.bins[index as usize] {
        let t = &tc.setups[i as usize];
        let m = &tc.materials[t.material];
        // One pixel around the bounds, more beside an edge the near or far plane made.
        let reach = 1 + (t.depth_band.iter().max().copied().unwrap_or(0) >> t.subpixel_bits) as u32;
        let (ya, yb) = (
            t.min_y.saturating_sub(reach).max(y0),
            t.max_y.saturating_add(reach).min(y0 + h - 1),
        );
        let (xa, xb) = (
            t.min_x.saturating_sub(reach).max(x0),
            t.max_x.saturating_add(reach).min(x0 + w - 1),
        );
        for py in ya..=yb {
            for px in xa..=xb {
                let k = ((py - y0) * w + (px - x0)) as usize;
                let band = t.uncertain(px as i64, py as i64, slack.units);
                // Against the cleared depth (1.0) a fragment at the far plane ties too: the
                // driver's last bit of depth decides whether it is drawn (where no nearer
                // fragment hides it).
                let far_tie = (owner[k] == i || owner[k] == u32::MAX)
                    && t.covers(px, py)
                    && 1.0 - t.depth_at(px, py) <= t.depth_slack(shift);
                if far_tie {
                    out.open[k] = true;
                    out.olo[k] = out.olo[k].min(tc.background);
                    out.ohi[k] = out.ohi[k].max(tc.background);
                }
                if owner[k] == i {
                    let (l, u) = spec_range(tc, t, m, px, py, shift, out.color[k]);
                    (out.lo[k], out.hi[k]) = (l, u);
                    if band || far_tie {
                        out.open[k] = true;
                        out.olo[k] = out.olo[k].min(l);
                        out.ohi[k] = out.ohi[k].max(u);
                    }
                    continue;
                }
                let tie = t.covers(px, py) && owner[k] != u32::MAX && {
                    let winner = &tc.setups[owner[k] as usize];
                    let s = t.depth_slack(shift) + winner.depth_slack(shift);
                    (t.depth_at(px, py) - out.depth[k]).abs() <= s
                };
                if band || tie || far_tie {
                    let a = t.attributes(px, py, tc.perspective);
                    let z = t.depth_at(px, py);
                    let c = fragment::shade_fragment(&a, &t.flat, t.front, z, tc.out, tc.env, m);
                    let (l, u) = spec_range(tc, t, m, px, py, shift, c);
                    out.open[k] = true;
                    out.olo[k] = out.olo[k].min(l);
                    out.ohi[k] = out.ohi[k].max(u);
                }
            }
        }
    }
}

/// The spec profile's color bounds at a pixel: the lowest and highest of each channel over the
/// centre and four points `shift` pixels beside it, where a driver that snapped or
/// interpolated otherwise could have sampled.
#[inline(always)]
pub(super) fn spec_range(
    tc: &TileCtx,
    t: &Setup,
    m: &MaterialParams,
    px: u32,
    py: u32,
    shift: f32,
    centre: glam::Vec4,
) -> (glam::Vec4, glam::Vec4) {
    let (mut lo, mut hi) = (centre, centre);
    if matches!(tc.out.shading, Shading::Flat | Shading::Unlit) {
        return (lo, hi);
    }
    let (fx, fy) = (px as f32, py as f32);
    for (dx, dy) in [(shift, 0.0), (-shift, 0.0), (0.0, shift), (0.0, -shift)] {
        let a = t.attributes_at(fx + dx, fy + dy, tc.perspective);
        let z = t.depth_at(px, py);
        let c = fragment::shade_fragment(&a, &t.flat, t.front, z, tc.out, tc.env, m);
        lo = lo.min(c);
        hi = hi.max(c);
    }
    (lo, hi)
}

/// The reference for any conformant driver: the model's image, and what the spec lets a
/// driver do instead (docs/conformance.md, "Verdicts for any driver").
pub struct SpecReference {
    pub image: Rgba8,
    /// Per pixel and channel, the lowest and highest value a driver sampling within the
    /// snapping slack of the centre may give (before any tolerance).
    pub(crate) lo: Rgba8,
    pub(crate) hi: Rgba8,
    /// Pixels the spec leaves open: in an edge's snapping band, or where two fragments' depths
    /// are within what their interpolation may be off by.
    pub(crate) open: Vec<bool>,
    /// At open pixels, the range of the colors the primitives there give (empty, lo > hi,
    /// where none does); the background is allowed where the reference shows it within a
    /// pixel.
    pub(crate) open_lo: Rgba8,
    pub(crate) open_hi: Rgba8,
    /// The pipeline's counters (the same as the exact render's: the triangles kept only for
    /// their bands cover nothing).
    pub stats: Stats,
}

/// Render the spec reference with `rules`' precision (edge-function arithmetic), vertices free
/// to move by SPEC_SLACK subpixel units.
pub(crate) fn render_spec(prepared: &Prepared, rules: RasterRules) -> SpecReference {
    render_spec_with_slack(prepared, rules, SPEC_SLACK)
}

/// `render_spec` with another slack (twice SPEC_SLACK between two devices).
pub(crate) fn render_spec_with_slack(
    prepared: &Prepared,
    rules: RasterRules,
    slack: i64,
) -> SpecReference {
    let slack = Slack {
        units: slack,
        pixels: slack as f32 / rules.one() as f32,
    };
    let l = render_linear(prepared, false, rules, Some(slack));
    let spec = l.spec.expect("asked for");
    SpecReference {
        image: l.rgba,
        lo: to_image(prepared, &spec.lo),
        hi: to_image(prepared, &spec.hi),
        open: spec.open,
        open_lo: to_image(prepared, &spec.olo),
        open_hi: to_image(prepared, &spec.ohi),
        stats: l.stats,
    }
}

/// The spec profile's per-pixel bounds, as floats: see `SpecReference`.
pub(super) struct SpecLinear {
    pub(super) lo: Vec<glam::Vec4>,
    pub(super) hi: Vec<glam::Vec4>,
    pub(super) open: Vec<bool>,
    pub(super) olo: Vec<glam::Vec4>,
    pub(super) ohi: Vec<glam::Vec4>,
}
