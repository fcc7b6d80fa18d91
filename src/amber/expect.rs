//! What an exported script expects of every pixel: per pixel and channel the lowest and the
//! highest value the case's verdict allows, from the model's image (exact profiles), the spec's
//! bounds (any other driver) or a golden image, and the few pixels that decide the case, which
//! the script probes first so that its first failure names one of them.

use crate::cpu::SpecReference;
use crate::error::{Error, Result};
use crate::metrics::Method;
use crate::pixels::Rgba8;

/// The range every pixel may take, channel by channel (RGBA), and what it was made from.
#[derive(Clone, Debug)]
pub struct Expected {
    /// The image the ranges are around: the model's, the spec reference's or the golden one.
    pub image: Rgba8,
    pub(crate) lo: Rgba8,
    pub(crate) hi: Rgba8,
    /// Pixels something covers in `image` (probes sample both kinds).
    pub(crate) covered: Vec<bool>,
    /// Pixels whose every channel may take any value (the spec's open pixels).
    pub(crate) open: Vec<bool>,
    /// The method's tolerance in levels, for the header.
    pub tolerance: u8,
}

impl Expected {
    /// Every pixel exactly one value: `image` itself is the expectation (EQ_BUFFER applies).
    pub fn is_exact(&self) -> bool {
        self.lo.pixels == self.hi.pixels
    }

    fn new(image: &Rgba8, covered: Vec<bool>, tolerance: u8) -> Expected {
        Expected {
            image: image.clone(),
            lo: image.clone(),
            hi: image.clone(),
            open: vec![false; covered.len()],
            covered,
            tolerance,
        }
    }

    fn widen(&mut self, i: usize, k: usize, lo: u8, hi: u8) {
        self.lo.pixels[4 * i + k] = lo;
        self.hi.pixels[4 * i + k] = hi;
    }

    /// The range of pixel `i` (RGBA).
    pub fn range(&self, i: usize) -> ([u8; 4], [u8; 4]) {
        let at = |img: &Rgba8| -> [u8; 4] {
            img.pixels[4 * i..4 * i + 4]
                .try_into()
                .expect("four channels")
        };
        (at(&self.lo), at(&self.hi))
    }
}

/// The tolerance a method allows, in levels (all for coverage, whose colors are free).
pub fn tolerance(method: Method) -> u8 {
    match method {
        Method::Exact => 0,
        Method::Threshold(t) | Method::PositionDeviation { threshold: t, .. } => t,
        Method::Coverage => u8::MAX,
    }
}

/// Around the model's image, as conform judges an exact profile (`conform::evaluate` without
/// bounds): coverage is the sentinel alpha, which stays exact under every method (coverage
/// must be identical), and so is an uncovered pixel (the clear color); the colors of covered
/// pixels within the method's tolerance; under position deviation,
/// within the tolerance of the range of the pixels within its radius (a pixel may take its
/// neighbour's value, channel by channel: looser than CTS's compare, which wants one neighbour
/// matching on all four).
pub fn from_model(model: &Rgba8, sentinel: u8, method: Method) -> Expected {
    let covered: Vec<bool> = model
        .pixels
        .chunks_exact(4)
        .map(|p| p[3] != sentinel)
        .collect();
    let t = tolerance(method);
    let mut e = Expected::new(model, covered, t);
    let (w, h) = (model.width as i64, model.height as i64);
    for i in 0..e.covered.len() {
        let (x, y) = (i as i64 % w, i as i64 / w);
        for k in 0..4 {
            let v = model.pixels[4 * i + k];
            let (lo, hi) = match method {
                Method::PositionDeviation { radius, .. } => {
                    let r = radius as i64;
                    let (mut lo, mut hi) = (v, v);
                    for qy in (y - r).max(0)..=(y + r).min(h - 1) {
                        for qx in (x - r).max(0)..=(x + r).min(w - 1) {
                            let q = model.pixels[4 * (qy * w + qx) as usize + k];
                            lo = lo.min(q);
                            hi = hi.max(q);
                        }
                    }
                    (lo.saturating_sub(t), hi.saturating_add(t))
                }
                // Alpha says coverage: exact. An uncovered pixel is the clear color, which a
                // device writes exactly (nothing was drawn there): exact too.
                _ if k == 3 || !e.covered[i] => (v, v),
                _ => (v.saturating_sub(t), v.saturating_add(t)),
            };
            e.widen(i, k, lo, hi);
        }
    }
    e
}

/// Within the spec's bounds, as conform judges the spec profile (`compare::bounds`): a pixel
/// the spec leaves open may take any value; at a certain one coverage is exact (the
/// background, or a primitive's alpha) and each color channel within the sampled range
/// widened by the tolerance. Looser than conform at open pixels, where it also wants a color
/// some nearby primitive gives: a script cannot say "one of these".
pub fn from_spec(spec: &SpecReference, sentinel: u8, method: Method) -> Expected {
    let image = &spec.image;
    let covered: Vec<bool> = image
        .pixels
        .chunks_exact(4)
        .map(|p| p[3] != sentinel)
        .collect();
    let t = tolerance(method);
    let mut e = Expected::new(image, covered, t);
    e.open.clone_from(&spec.open);
    for i in 0..e.covered.len() {
        for k in 0..4 {
            let (lo, hi) = if spec.open[i] {
                (0, 255)
            } else if !e.covered[i] {
                let v = image.pixels[4 * i + k];
                (v, v)
            } else if k == 3 {
                (spec.lo.pixels[4 * i + k], spec.hi.pixels[4 * i + k])
            } else {
                (
                    spec.lo.pixels[4 * i + k].saturating_sub(t),
                    spec.hi.pixels[4 * i + k].saturating_add(t),
                )
            };
            e.widen(i, k, lo, hi);
        }
    }
    e
}

/// Around a golden image, as conform judges one (`conform::evaluate_image`): every channel of
/// every pixel, alpha too, within the method's tolerance (or the radius's range). A golden
/// image carries no coverage sentinel, so the coverage method (covered = not the background
/// color) is not a range of values: refused.
pub fn from_golden(golden: &Rgba8, background: [u8; 4], method: Method) -> Result<Expected> {
    if method == Method::Coverage {
        return Err(Error::input(
            "a golden image judged by coverage (covered = any color but the background) is no range of values an Amber script can check",
        ));
    }
    let covered: Vec<bool> = golden
        .pixels
        .chunks_exact(4)
        .map(|p| p != background)
        .collect();
    let mut e = from_model(golden, 0, method);
    // from_model keeps alpha exact as coverage; against a golden image alpha is a channel
    // like the others.
    let t = tolerance(method);
    if !matches!(method, Method::PositionDeviation { .. }) {
        for i in 0..covered.len() {
            let v = golden.pixels[4 * i + 3];
            e.widen(i, 3, v.saturating_sub(t), v.saturating_add(t));
        }
    }
    e.covered = covered;
    Ok(e)
}

/// A pixel the script probes first, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Probe {
    pub(crate) x: u32,
    pub(crate) y: u32,
    pub(crate) why: String,
}

/// The pixels that decide the case: the worst pixel of a failure when known, then among the
/// pixels the expectation fixes (not open) the covered pixel nearest the centre of the
/// coverage, the brightest and the darkest covered pixels, and an uncovered pixel beside the
/// coverage (nearest its centre).
pub fn probes(e: &Expected, worst: Option<[u32; 2]>) -> Vec<Probe> {
    let (w, h) = (e.image.width, e.image.height);
    let mut out: Vec<Probe> = Vec::new();
    let mut add = |x: u32, y: u32, why: String| {
        if !out.iter().any(|p| (p.x, p.y) == (x, y)) {
            out.push(Probe { x, y, why });
        }
    };
    if let Some([x, y]) = worst.filter(|&[x, y]| x < w && y < h) {
        add(
            x,
            y,
            "the pixel that differed most when the case failed".into(),
        );
    }
    let fixed = |i: usize| !e.open[i];
    let n = e.covered.len();
    let covered: Vec<usize> = (0..n).filter(|&i| e.covered[i] && fixed(i)).collect();
    let (cx, cy) = if covered.is_empty() {
        (w as f64 / 2.0, h as f64 / 2.0)
    } else {
        let sx: f64 = covered.iter().map(|&i| (i as u32 % w) as f64).sum();
        let sy: f64 = covered.iter().map(|&i| (i as u32 / w) as f64).sum();
        (sx / covered.len() as f64, sy / covered.len() as f64)
    };
    let distance = |i: usize| {
        let (x, y) = ((i as u32 % w) as f64, (i as u32 / w) as f64);
        (x - cx).powi(2) + (y - cy).powi(2)
    };
    let nearest = |of: &[usize]| {
        of.iter()
            .copied()
            .min_by(|&a, &b| distance(a).total_cmp(&distance(b)).then(a.cmp(&b)))
    };
    let brightness = |i: usize| -> u32 {
        e.image.pixels[4 * i..4 * i + 3]
            .iter()
            .map(|&v| v as u32)
            .sum()
    };
    let at = |i: usize| (i as u32 % w, i as u32 / w);
    if let Some(i) = nearest(&covered) {
        let (x, y) = at(i);
        add(x, y, "covered, nearest the centre of what is drawn".into());
    }
    // The first of equals, so the choice is the same on every run.
    if let Some(i) = covered
        .iter()
        .copied()
        .max_by_key(|&i| (brightness(i), std::cmp::Reverse(i)))
    {
        let (x, y) = at(i);
        add(x, y, "covered, the brightest".into());
    }
    if let Some(i) = covered.iter().copied().min_by_key(|&i| (brightness(i), i)) {
        let (x, y) = at(i);
        add(x, y, "covered, the darkest".into());
    }
    let uncovered: Vec<usize> = (0..n).filter(|&i| !e.covered[i] && fixed(i)).collect();
    if let Some(i) = nearest(&uncovered) {
        let (x, y) = at(i);
        add(
            x,
            y,
            "not covered: the background, nearest the centre".into(),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(pixels: &[[u8; 4]], width: u32) -> Rgba8 {
        Rgba8 {
            width,
            height: pixels.len() as u32 / width,
            pixels: pixels.iter().flatten().copied().collect(),
        }
    }

    #[test]
    fn the_model_range_keeps_coverage_exact_and_widens_colors() {
        let m = image(&[[10, 250, 1, 255], [5, 5, 5, 254]], 2);
        let e = from_model(&m, 254, Method::Threshold(2));
        assert_eq!(e.covered, [true, false]);
        assert_eq!(e.range(0), ([8, 248, 0, 255], [12, 252, 3, 255]));
        // The background (the clear color) exact.
        assert_eq!(e.range(1), ([5, 5, 5, 254], [5, 5, 5, 254]));
        assert!(!e.is_exact());
        let exact = from_model(&m, 254, Method::Exact);
        assert!(exact.is_exact());
        let coverage = from_model(&m, 254, Method::Coverage);
        assert_eq!(coverage.range(0), ([0, 0, 0, 255], [255, 255, 255, 255]));
    }

    #[test]
    fn position_deviation_takes_the_neighbours_range() {
        let m = image(&[[0, 0, 0, 255], [100, 0, 0, 254], [200, 0, 0, 254]], 3);
        let e = from_model(
            &m,
            254,
            Method::PositionDeviation {
                threshold: 1,
                radius: 1,
            },
        );
        // Pixel 1 sees 0..=200 in red and 254..=255 in alpha (coverage may move one pixel).
        assert_eq!(e.range(1), ([0, 0, 0, 253], [201, 1, 1, 255]));
        assert_eq!(e.range(2).0[0], 99);
    }

    #[test]
    fn probes_sample_covered_and_uncovered_pixels_and_the_worst_first() {
        // 4x1: background, dark, bright, background.
        let m = image(
            &[
                [1, 1, 1, 0],
                [20, 20, 20, 255],
                [200, 200, 200, 255],
                [1, 1, 1, 0],
            ],
            4,
        );
        let e = from_model(&m, 0, Method::Threshold(2));
        let p = probes(&e, Some([3, 0]));
        let at: Vec<(u32, u32)> = p.iter().map(|p| (p.x, p.y)).collect();
        assert_eq!(at, [(3, 0), (1, 0), (2, 0), (0, 0)]);
        assert!(p[0].why.contains("differed most"));
    }
}
