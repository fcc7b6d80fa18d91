//! Comparing two images: channel differences, PSNR, coverage mismatches, and a heatmap a person
//! can read.

use crate::error::{Error, Result};
use crate::pixels::Rgba8;

/// Thresholds (in 8-bit levels) the pixel counts are reported for.
pub(crate) const THRESHOLDS: [u8; 4] = [0, 1, 2, 8];

/// How an image is judged (defined with the `[expect]` table that names it).
pub(crate) use crate::scene::expect::Method;

/// Which pixels a primitive covered, per image.
pub enum Coverage<'a> {
    /// Covered = not exactly this color.
    Background([u8; 4]),
    /// Covered = alpha differs from this value (a sentinel no material produces).
    Alpha(u8),
    /// Given masks, row-major.
    Masks(&'a [bool], &'a [bool]),
}

/// What a compare of two images found: the figures `litmus compare` prints.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Metrics {
    /// The images' width.
    pub width: u32,
    /// The images' height.
    pub height: u32,
    /// width * height.
    pub pixels: u64,
    /// Largest difference of any channel of any pixel.
    pub max_diff: u8,
    /// Mean absolute channel difference over all channels of all pixels.
    pub(crate) mean_diff: f64,
    /// For each of THRESHOLDS: pixels whose largest channel difference exceeds it.
    pub(crate) over: Vec<(u8, u64)>,
    /// Over the RGB channels; infinite for identical images.
    pub psnr_db: f64,
    /// Pixels the first image covered (not the background's color).
    pub(crate) covered_a: u64,
    /// Pixels the second image covered.
    pub(crate) covered_b: u64,
    /// Pixels covered in one image and background in the other.
    pub coverage_mismatches: u64,
    /// Pixels covered in both.
    pub covered_both: u64,
    /// Of those, pixels identical in every channel.
    pub covered_identical: u64,
    /// Largest channel difference among pixels covered in both.
    pub(crate) covered_max_diff: u8,
}

impl Metrics {
    /// Pixels over a threshold of THRESHOLDS.
    pub fn over(&self, threshold: u8) -> u64 {
        self.over
            .iter()
            .find(|(t, _)| *t == threshold)
            .map_or(0, |(_, n)| *n)
    }

    /// `n` as a percentage of the pixels.
    pub fn percent(&self, n: u64) -> f64 {
        100.0 * n as f64 / self.pixels.max(1) as f64
    }

    /// Percent of the pixels covered in both images that are identical.
    pub fn covered_identical_percent(&self) -> f64 {
        if self.covered_both == 0 {
            100.0
        } else {
            100.0 * self.covered_identical as f64 / self.covered_both as f64
        }
    }

    /// Coverage identical and no channel further apart than `tolerance` levels.
    pub fn agrees(&self, tolerance: u8) -> bool {
        self.coverage_mismatches == 0 && self.max_diff <= tolerance
    }

    /// The figures as `litmus compare` prints them, several lines.
    pub fn report(&self) -> String {
        let mut s = format!(
            "{}x{} pixels: max channel difference {}, mean {:.4}\n",
            self.width, self.height, self.max_diff, self.mean_diff
        );
        for (t, n) in &self.over {
            s += &format!(
                "  differing by more than {t}: {n} pixels ({:.3}%)\n",
                self.percent(*n)
            );
        }
        if self.psnr_db.is_finite() {
            s += &format!("  PSNR {:.2} dB\n", self.psnr_db);
        } else {
            s += "  PSNR inf (identical)\n";
        }
        s += &format!(
            "  coverage: {} / {} covered, {} mismatches; covered in both: {} ({:.3}% identical, max difference {})",
            self.covered_a,
            self.covered_b,
            self.coverage_mismatches,
            self.covered_both,
            self.covered_identical_percent(),
            self.covered_max_diff
        );
        s
    }
}

/// Compare two images of the same size.
pub fn compare(a: &Rgba8, b: &Rgba8, coverage: &Coverage) -> Result<Metrics> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::input(format!(
            "the images differ in size: {}x{} and {}x{}",
            a.width, a.height, b.width, b.height
        )));
    }
    let n = a.width as usize * a.height as usize;
    let mut m = Metrics {
        width: a.width,
        height: a.height,
        pixels: n as u64,
        max_diff: 0,
        mean_diff: 0.0,
        over: THRESHOLDS.iter().map(|&t| (t, 0)).collect(),
        psnr_db: f64::INFINITY,
        covered_a: 0,
        covered_b: 0,
        coverage_mismatches: 0,
        covered_both: 0,
        covered_identical: 0,
        covered_max_diff: 0,
    };
    let mut sum = 0u64;
    let mut sq = 0u64;
    for i in 0..n {
        let pa = &a.pixels[i * 4..i * 4 + 4];
        let pb = &b.pixels[i * 4..i * 4 + 4];
        let mut d = 0u8;
        for k in 0..4 {
            let dk = pa[k].abs_diff(pb[k]);
            d = d.max(dk);
            sum += dk as u64;
            if k < 3 {
                sq += (dk as u64) * (dk as u64);
            }
        }
        m.max_diff = m.max_diff.max(d);
        for (t, count) in &mut m.over {
            if d > *t {
                *count += 1;
            }
        }
        let (ca, cb) = match coverage {
            Coverage::Background(bg) => (pa != bg, pb != bg),
            Coverage::Alpha(s) => (pa[3] != *s, pb[3] != *s),
            Coverage::Masks(ma, mb) => (ma[i], mb[i]),
        };
        m.covered_a += ca as u64;
        m.covered_b += cb as u64;
        if ca != cb {
            m.coverage_mismatches += 1;
        } else if ca {
            m.covered_both += 1;
            m.covered_identical += (d == 0) as u64;
            m.covered_max_diff = m.covered_max_diff.max(d);
        }
    }
    m.mean_diff = sum as f64 / (4 * n.max(1)) as f64;
    if sq > 0 {
        let mse = sq as f64 / (3 * n) as f64;
        m.psnr_db = 10.0 * (255.0f64 * 255.0 / mse).log10();
    }
    Ok(m)
}

/// A verdict within the spec's bounds (the "spec" profile): what the device did outside what a
/// conformant driver may do.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Bounds {
    /// Pixels whose coverage the spec leaves open (near an edge, within the snapping band).
    pub uncertain: u64,
    /// Coverage mismatches at pixels the spec does not leave open.
    pub certain_coverage_mismatches: u64,
    /// Largest distance of a channel outside the reference's [lo, hi] range, at pixels
    /// certainly covered by both.
    pub certain_max_diff: u8,
    /// Uncertain pixels whose color matches (within the tolerance) no pixel of the reference
    /// within one pixel: not a color any nearby primitive has.
    pub uncertain_unmatched: u64,
}

impl Bounds {
    /// Inside the bounds with `tolerance` levels at certain pixels.
    pub fn holds(&self, tolerance: u8) -> bool {
        self.certain_coverage_mismatches == 0
            && self.certain_max_diff <= tolerance
            && self.uncertain_unmatched == 0
    }

    /// The bounds as one line, naming the tolerance they were measured at.
    pub fn report(&self, tolerance: u8) -> String {
        format!(
            "  spec bounds: {} pixels open (edge bands, depth ties), {} coverage mismatches elsewhere, max difference elsewhere {} (tolerance {tolerance}), {} open pixels unlike any reference pixel within 1 px",
            self.uncertain,
            self.certain_coverage_mismatches,
            self.certain_max_diff,
            self.uncertain_unmatched
        )
    }
}

/// Judge `result` against a spec reference: at pixels it does not leave open coverage must
/// agree and each channel lie within [lo - tolerance, hi + tolerance]; at open ones anything a
/// primitive nearby could give (a reference color within one pixel, within `tolerance`, which
/// includes the background at a silhouette) is allowed. Coverage through the alpha `sentinel`.
pub(crate) fn bounds(
    result: &Rgba8,
    spec: &crate::cpu::SpecReference,
    sentinel: u8,
    tolerance: u8,
) -> Bounds {
    let reference = &spec.image;
    let uncertain = &spec.open;
    let (w, h) = (result.width as i64, result.height as i64);
    let mut b = Bounds::default();
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let (p, q) = (
                result.get(x as u32, y as u32),
                reference.get(x as u32, y as u32),
            );
            // p inside a [lo, hi] range widened by the tolerance, channel by channel.
            let t = tolerance as u16;
            let in_range = |l: [u8; 4], h: [u8; 4]| {
                (0..4).all(|k| p[k] as u16 + t >= l[k] as u16 && p[k] as u16 <= h[k] as u16 + t)
            };
            if uncertain[i] {
                b.uncertain += 1;
                // A reference pixel's range within one pixel (uncovered passes only where the
                // reference has background that near, a silhouette, so a hole inside a mesh is
                // still caught), or the range of the primitives whose band reaches this pixel.
                let found = (-1..=1).any(|dy| {
                    (-1..=1).any(|dx| {
                        let (qx, qy) = (x + dx, y + dy);
                        qx >= 0 && qy >= 0 && qx < w && qy < h && {
                            let (qx, qy) = (qx as u32, qy as u32);
                            in_range(spec.lo.get(qx, qy), spec.hi.get(qx, qy))
                        }
                    })
                });
                let (x, y) = (x as u32, y as u32);
                let candidate = in_range(spec.open_lo.get(x, y), spec.open_hi.get(x, y));
                if !found && !candidate {
                    b.uncertain_unmatched += 1;
                }
                continue;
            }
            let (cp, cq) = (p[3] != sentinel, q[3] != sentinel);
            if cp != cq {
                b.certain_coverage_mismatches += 1;
            } else if cp {
                // Distance outside [lo, hi], channel by channel.
                let (l, h) = (
                    spec.lo.get(x as u32, y as u32),
                    spec.hi.get(x as u32, y as u32),
                );
                let d = (0..4)
                    .map(|k| l[k].saturating_sub(p[k]).max(p[k].saturating_sub(h[k])))
                    .max()
                    .unwrap_or(0);
                b.certain_max_diff = b.certain_max_diff.max(d);
            }
        }
    }
    b
}

/// A heatmap: identical pixels show the first image dimmed to a quarter, differing pixels a
/// color by magnitude (blue 1 level, cyan 2, green 3-4, yellow 5-16, red above), coverage
/// mismatches magenta.
pub fn heatmap(a: &Rgba8, b: &Rgba8, coverage: &Coverage) -> Result<Rgba8> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::input("the images differ in size"));
    }
    let mut out = Rgba8::new(a.width, a.height);
    for i in 0..a.width as usize * a.height as usize {
        let pa = &a.pixels[i * 4..i * 4 + 4];
        let pb = &b.pixels[i * 4..i * 4 + 4];
        let (ca, cb) = match coverage {
            Coverage::Background(bg) => (pa != bg, pb != bg),
            Coverage::Alpha(s) => (pa[3] != *s, pb[3] != *s),
            Coverage::Masks(ma, mb) => (ma[i], mb[i]),
        };
        let d = (0..4).map(|k| pa[k].abs_diff(pb[k])).max().unwrap_or(0);
        let c = if ca != cb {
            [255, 0, 255, 255]
        } else if d == 0 {
            let luma = (pa[0] as u32 * 54 + pa[1] as u32 * 183 + pa[2] as u32 * 19) >> 8;
            let g = (luma / 4) as u8;
            [g, g, g, 255]
        } else {
            match d {
                1 => [40, 80, 255, 255],
                2 => [0, 220, 255, 255],
                3..=4 => [0, 230, 60, 255],
                5..=16 => [255, 230, 0, 255],
                _ => [255, 30, 0, 255],
            }
        };
        out.pixels[i * 4..i * 4 + 4].copy_from_slice(&c);
    }
    Ok(out)
}

/// The most frequent color on the image's border: the background, unless something covers most
/// of the border.
pub fn guess_background(img: &Rgba8) -> [u8; 4] {
    let mut counts: std::collections::BTreeMap<[u8; 4], usize> = Default::default();
    let (w, h) = (img.width, img.height);
    for x in 0..w {
        *counts.entry(img.get(x, 0)).or_default() += 1;
        *counts.entry(img.get(x, h - 1)).or_default() += 1;
    }
    for y in 0..h {
        *counts.entry(img.get(0, y)).or_default() += 1;
        *counts.entry(img.get(w - 1, y)).or_default() += 1;
    }
    counts
        .into_iter()
        .max_by_key(|(c, n)| (*n, std::cmp::Reverse(*c)))
        .map_or([0, 0, 0, 255], |(c, _)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(w: u32, h: u32, c: [u8; 4]) -> Rgba8 {
        let mut i = Rgba8::new(w, h);
        for p in i.pixels.chunks_mut(4) {
            p.copy_from_slice(&c);
        }
        i
    }

    #[test]
    fn known_differences_are_counted() {
        let bg = [0, 0, 0, 255];
        let mut a = img(10, 10, bg);
        let mut b = img(10, 10, bg);
        // 20 covered pixels in both: 10 identical, 5 off by 1, 4 off by 3, 1 off by 9.
        for i in 0..20 {
            a.put(i % 10, i / 10, [100, 100, 100, 255]);
            let d = match i {
                0..=9 => 0,
                10..=14 => 1,
                15..=18 => 3,
                _ => 9,
            };
            b.put(i % 10, i / 10, [100 + d, 100, 100, 255]);
        }
        // One coverage mismatch.
        a.put(5, 5, [7, 7, 7, 255]);
        let m = compare(&a, &b, &Coverage::Background(bg)).unwrap();
        assert_eq!(m.max_diff, 9);
        assert_eq!(m.over(0), 11);
        assert_eq!(m.over(1), 6);
        assert_eq!(m.over(2), 6);
        assert_eq!(m.over(8), 1);
        assert_eq!(m.coverage_mismatches, 1);
        assert_eq!(m.covered_both, 20);
        assert_eq!(m.covered_identical, 10);
        assert_eq!(m.covered_max_diff, 9);
        assert!((m.mean_diff - (5.0 + 12.0 + 9.0 + 21.0) / 400.0).abs() < 1e-12);
        let mse = (5.0 + 4.0 * 9.0 + 81.0 + 3.0 * 49.0) / 300.0;
        assert!((m.psnr_db - 10.0 * (65025.0f64 / mse).log10()).abs() < 1e-9);
        assert!(!m.agrees(2));
        let h = heatmap(&a, &b, &Coverage::Background(bg)).unwrap();
        assert_eq!(h.get(5, 5), [255, 0, 255, 255]);
        assert_eq!(h.get(9, 1), [255, 230, 0, 255]);
        assert_eq!(h.get(0, 1), [40, 80, 255, 255]);
        assert_eq!(h.get(0, 0), [25, 25, 25, 255]);
    }

    #[test]
    fn identical_images_agree_with_infinite_psnr() {
        let a = img(4, 3, [1, 2, 3, 4]);
        let m = compare(&a, &a.clone(), &Coverage::Alpha(0)).unwrap();
        assert!(m.agrees(0) && m.psnr_db.is_infinite() && m.over(0) == 0);
        assert_eq!(m.covered_both, 12);
        assert!(compare(&a, &img(3, 4, [0; 4]), &Coverage::Alpha(0)).is_err());
    }
}
