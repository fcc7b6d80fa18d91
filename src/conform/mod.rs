//! The conformance runner: a suite of named light-and-material cases rendered on a Vulkan device
//! and on the CPU reference model, compared per case, reported the way VK-GL-CTS (compare
//! methods) and Mesa's deqp-runner (statuses, baselines, output files) do. docs/conformance.md.
//! The runner ([`runner::run`]) is what `litmus conform` runs: the cases a [`selection::Selection`]
//! picks, spread over worker processes (a crash or a hang costs one case and a fresh worker), each
//! case's [`Status`] in a [`report::Row`], and `results.csv`, `summary.json`, `junit.xml` and
//! `report.html` in the output folder. The workers are the `litmus` program
//! ([`protocol::WorkerProgram`]: this process if it is litmus, else a `litmus` beside it or on
//! `PATH`), spoken to in the types of [`protocol`]; [`worker::serve`] is a worker's whole life.
//!
//! ```no_run
//! use litmus::conform::{report, runner::{self, RunOptions}};
//!
//! let mut opts = RunOptions::default(); // `litmus conform`'s defaults
//! opts.selection.filters = vec!["litmus.lighting.spot.*".into()];
//! opts.out = "spot-out".into();
//! let (rows, meta) = runner::run(&opts)?;
//! println!("{:?}", report::counts(&rows)); // every status's count: "Pass": 48, ...
//! assert!(report::ok(&rows, &meta));
//! # Ok::<(), litmus::Error>(())
//! ```

pub mod cases;
pub mod deqp;
pub mod diff;
pub(crate) mod pool;
pub mod probe;
pub mod protocol;
pub mod report;
pub mod runner;
pub mod selection;
pub(crate) mod selftest;
pub(crate) mod status;
pub mod suite;
pub mod worker;

pub(crate) use crate::metrics::Method;
pub use status::Status;

use crate::metrics::{self, Coverage};
use crate::pixels::Rgba8;

/// The verdict of one compare.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Verdict {
    pub(crate) pass: bool,
    pub metric: String,
}

/// Judge `result` (GPU) against `reference` (CPU model); coverage is exact through `sentinel`.
/// With `spec` (the spec profile) the method's tolerance applies where the spec fixes the
/// result, and the pixels it leaves open take any nearby primitive's color.
pub(crate) fn evaluate(
    method: Method,
    result: &Rgba8,
    reference: &Rgba8,
    sentinel: u8,
    spec: Option<&crate::cpu::SpecReference>,
) -> crate::error::Result<Verdict> {
    let coverage = Coverage::Alpha(sentinel);
    let Some(u) = spec else {
        return by_method(method, result, reference, &coverage);
    };
    let base = base_metric(&metrics::compare(result, reference, &coverage)?);
    let t = match method {
        Method::Exact => 0,
        Method::Threshold(t) | Method::PositionDeviation { threshold: t, .. } => t,
        Method::Coverage => u8::MAX,
    };
    let b = metrics::bounds(result, u, sentinel, t);
    Ok(Verdict {
        pass: b.holds(t),
        metric: format!(
            "{base} spec: open={} certain_mismatches={} certain_max_diff={} open_unmatched={}",
            b.uncertain, b.certain_coverage_mismatches, b.certain_max_diff, b.uncertain_unmatched
        ),
    })
}

/// Judge `result` against a reference image file (a user case's golden image), which carries
/// no coverage sentinel: the colors are compared everywhere, and the coverage method takes
/// "covered" to mean "not the background color".
pub(crate) fn evaluate_image(
    method: Method,
    result: &Rgba8,
    reference: &Rgba8,
    background: [u8; 4],
) -> crate::error::Result<Verdict> {
    let everywhere = vec![true; result.pixels.len() / 4];
    let coverage = match method {
        Method::Coverage => Coverage::Background(background),
        _ => Coverage::Masks(&everywhere, &everywhere),
    };
    by_method(method, result, reference, &coverage)
}

fn base_metric(m: &metrics::Metrics) -> String {
    format!(
        "max_diff={} coverage_mismatches={} identical={:.3}%",
        m.max_diff,
        m.coverage_mismatches,
        m.covered_identical_percent()
    )
}

/// The verdict of `method` alone, coverage as `coverage` says.
fn by_method(
    method: Method,
    result: &Rgba8,
    reference: &Rgba8,
    coverage: &Coverage,
) -> crate::error::Result<Verdict> {
    let m = metrics::compare(result, reference, coverage)?;
    let base = base_metric(&m);
    Ok(match method {
        Method::Exact => Verdict {
            pass: m.max_diff == 0,
            metric: base,
        },
        Method::Threshold(t) => Verdict {
            pass: m.agrees(t),
            metric: format!("{base} over_{t}={}", over(result, reference, t)),
        },
        Method::Coverage => Verdict {
            pass: m.coverage_mismatches == 0,
            metric: base,
        },
        Method::PositionDeviation { threshold, radius } => {
            let bad = position_deviation_failures(result, reference, threshold, radius)
                + position_deviation_failures(reference, result, threshold, radius);
            Verdict {
                pass: bad == 0,
                metric: format!("{base} deviating_pixels={bad}"),
            }
        }
    })
}

fn over(a: &Rgba8, b: &Rgba8, t: u8) -> usize {
    a.pixels
        .chunks_exact(4)
        .zip(b.pixels.chunks_exact(4))
        .filter(|(p, q)| p.iter().zip(q.iter()).any(|(x, y)| x.abs_diff(*y) > t))
        .count()
}

/// Pixels of `a` with no pixel of `b` within `radius` matching within `threshold`.
pub fn position_deviation_failures(a: &Rgba8, b: &Rgba8, threshold: u8, radius: u32) -> usize {
    let (w, h) = (a.width as i64, a.height as i64);
    let r = radius as i64;
    let mut bad = 0;
    for y in 0..h {
        for x in 0..w {
            let p = a.get(x as u32, y as u32);
            let found = (-r..=r).any(|dy| {
                (-r..=r).any(|dx| {
                    let (qx, qy) = (x + dx, y + dy);
                    qx >= 0 && qy >= 0 && qx < w && qy < h && {
                        let q = b.get(qx as u32, qy as u32);
                        (0..4).all(|k| p[k].abs_diff(q[k]) <= threshold)
                    }
                })
            });
            bad += (!found) as usize;
        }
    }
    bad
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_suite_is_large_named_uniquely_and_sorted() {
        let all = selection::all();
        assert!(all.len() >= 300, "{} cases", all.len());
        for w in all.windows(2) {
            assert!(w[0].name < w[1].name, "{} / {}", w[0].name, w[1].name);
        }
        for c in &all {
            assert!(
                c.name.starts_with("litmus.") && !c.name.contains(' ') && !c.name.contains(','),
                "{}",
                c.name
            );
        }
        for group in [
            "litmus.lighting.term.",
            "litmus.lighting.spot.cutoff_",
            "litmus.lighting.shininess.s_0.",
            "litmus.lighting.shininess.s_128.",
            "litmus.lighting.viewer.infinite.",
            "litmus.lighting.two_sided.on.",
            "litmus.shading.unlit.screen.",
            "litmus.material.mtl.",
            "litmus.material.obj.",
            "litmus.lighting.lights.count_16.",
            "litmus.raster.shared_edge.",
            "litmus.raster.sliver.",
            "litmus.raster.subpixel.",
            "litmus.raster.clip.near.",
            "litmus.raster.clip.far.",
            "litmus.raster.depth.",
            "litmus.raster.huge.",
            "litmus.raster.size.1x1",
            "litmus.raster.size.97x61",
        ] {
            assert!(
                all.iter().any(|c| c.name.starts_with(group)),
                "no case in {group}"
            );
        }
    }

    #[test]
    fn every_case_is_a_valid_scene() {
        for c in selection::all() {
            let scratch = crate::files::Scratch::new("cases").unwrap();
            let scene = c
                .load(scratch.path())
                .unwrap_or_else(|e| panic!("{}: {e}\n{}", c.name, c.text()));
            crate::scene::prepare(&scene).unwrap_or_else(|e| panic!("{}: {e}", c.name));
        }
    }

    #[test]
    fn position_deviation_tolerates_a_one_pixel_shift() {
        let mut a = Rgba8::new(8, 8);
        let mut b = Rgba8::new(8, 8);
        a.put(3, 3, [200, 0, 0, 255]);
        b.put(4, 3, [200, 0, 0, 255]);
        assert_eq!(position_deviation_failures(&a, &b, 2, 1), 0);
        // Without the radius both the red pixel of a and the one of b have no match.
        assert_eq!(position_deviation_failures(&a, &b, 2, 0), 2);
        b.put(4, 3, [0, 0, 0, 0]);
        b.put(6, 3, [200, 0, 0, 255]);
        assert_eq!(position_deviation_failures(&a, &b, 2, 1), 1);
    }
}
