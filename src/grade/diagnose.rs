//! Naming a failing term's mistake: every catalogued mistake that touches the term
//! (gpu/mutant.rs) draws the term's probes too, and the one whose pixels are the user's is it.
//! "The user's" means: of the pixels where either image differs from the model beyond the
//! tolerance, at least 99% hold the same color in both (within the tolerance) and the same
//! coverage. That asks the mistake to be wrong where the user is and right where the user is,
//! so a mistake that merely touches the same pixels is not named. None that does: none named.

use std::collections::{BTreeMap, BTreeSet};

use super::parts::{Planned, all_parts};
use super::{Diagnosis, Failing, Outcome, Runs, TOLERANCE, TermResult, Verdict, channel_diff};
use crate::check::coverage_sentinel;
use crate::conform::cases::Case;
use crate::conform::probe::Probe;
use crate::error::Result;
use crate::gpu::mutant::{SHADER_MUTANTS, ShaderMutant};

/// The share of shared pixels a mistake must reproduce to be named.
pub const REPRODUCED: f64 = 0.99;
/// The share on the first few probes that earns a mistake the larger sample.
const CLOSE: f64 = 0.9;
/// Probes: the first look, and the sample (failing and passing ones).
const SCREEN: usize = 4;
const SAMPLE_FAILING: usize = 24;
const SAMPLE_PASSING: usize = 8;

/// At most `n` of `probes`, spread over parts and shading modes: one of each in turn, the
/// one with the most failing pixels first.
fn spread<'p>(
    probes: &[&'p Planned],
    outcomes: &BTreeMap<String, Outcome>,
    n: usize,
) -> Vec<&'p Planned> {
    let failing = |p: &Planned| outcomes.get(&p.probe.name()).map_or(0, |o| o.failing.len());
    let mut groups: BTreeMap<(usize, String), Vec<&'p Planned>> = BTreeMap::new();
    for p in probes {
        let mode = p.prepared.scene.lighting.shading.name().to_string();
        groups.entry((p.part, mode)).or_default().push(p);
    }
    for g in groups.values_mut() {
        g.sort_by_key(|p| std::cmp::Reverse(failing(p)));
    }
    let mut out = Vec::new();
    let mut round = 0;
    while out.len() < n && groups.values().any(|g| g.len() > round) {
        for g in groups.values() {
            if let Some(p) = g.get(round)
                && out.len() < n
            {
                out.push(*p);
            }
        }
        round += 1;
    }
    out
}

/// The parts that failed, by index into `all_parts`.
pub(super) fn failed_parts(terms: &[TermResult]) -> BTreeSet<usize> {
    all_parts()
        .enumerate()
        .filter(|(_, p)| {
            terms.iter().any(|t| {
                t.term == p.term
                    && t.parts
                        .iter()
                        .any(|r| r.part == p.part && r.verdict == Verdict::Fail)
            })
        })
        .map(|(i, _)| i)
        .collect()
}

/// The judged probes of `term`: its parts' probes whose owners all pass.
fn judged<'p>(term: &str, plan: &'p [Planned], failed: &BTreeSet<usize>) -> Vec<&'p Planned> {
    let parts: Vec<_> = all_parts().collect();
    plan.iter()
        .filter(|p| parts[p.part].term == term && p.owners.is_disjoint(failed))
        .collect()
}

/// The channels in which the term's failing pixels differ from the model's beyond the
/// tolerance, over its judged probes (pixels covered in one image only aside): what the report
/// names when no catalogued mistake explains them.
fn channels(probes: &[&Planned], outcomes: &BTreeMap<String, Outcome>) -> Vec<&'static str> {
    const NAMES: [&str; 4] = ["red", "green", "blue", "alpha"];
    let mut seen = [false; 4];
    for p in probes {
        for f in outcomes
            .get(&p.probe.name())
            .map_or(&[][..], |o| &o.failing)
        {
            if f.coverage {
                continue;
            }
            for (c, s) in seen.iter_mut().enumerate() {
                *s |= f.value[c].abs_diff(f.model[c]) > TOLERANCE;
            }
        }
    }
    NAMES
        .iter()
        .zip(seen)
        .filter(|(_, s)| *s)
        .map(|(n, _)| *n)
        .collect()
}

/// Where the user's function is not finite on each failing term's worst probe: the probe drawn
/// again with the function wrapped to show it (`@nonfinite`, gpu/function.rs), and its pixels
/// counted, by term: (NaN pixels, infinite pixels). Terms without a worst probe are left out.
pub(super) fn nonfinite(
    terms: &[TermResult],
    plan: &[Planned],
    case_of: &dyn Fn(&Probe) -> Case,
    runs: &Runs,
) -> Result<BTreeMap<&'static str, (u64, u64)>> {
    let worst: Vec<(&'static str, &Planned)> = terms
        .iter()
        .filter(|t| t.verdict == Verdict::Fail)
        .filter_map(|t| {
            let w = t.worst_probe.as_deref()?;
            Some((t.term, plan.iter().find(|p| p.probe.name() == w)?))
        })
        .collect();
    if worst.is_empty() {
        return Ok(BTreeMap::new());
    }
    let mut cases: Vec<Case> = Vec::new();
    for (_, p) in &worst {
        let probe = p.probe.drawn_by(crate::conform::probe::NONFINITE);
        if !cases.iter().any(|c| c.name == probe.name()) {
            cases.push(case_of(&probe));
        }
    }
    let (drawn, _) = runs.run(&cases, plan, "grade (where the function is not finite)")?;
    Ok(worst
        .iter()
        .map(|(term, p)| {
            let name = p.probe.drawn_by(crate::conform::probe::NONFINITE).name();
            let failing = drawn.get(&name).map_or(&[][..], |o| &o.failing[..]);
            // Red where a NaN, green where an infinity (covered pixels only).
            let nan = failing
                .iter()
                .filter(|f| !f.coverage && f.value[0] > 0)
                .count();
            let inf = failing
                .iter()
                .filter(|f| !f.coverage && f.value[1] > 0)
                .count();
            (*term, (nan as u64, inf as u64))
        })
        .collect())
}

/// The mistake that reproduces the failing pixels of `term`, if one does.
/// A failing term, as the diagnosis starts from it: its worst probe, and where the function was
/// not finite on it (NaN pixels, infinite pixels).
pub(super) struct Failure<'a> {
    pub(super) term: &'static str,
    pub(super) worst: Option<&'a str>,
    pub(super) nonfinite: Option<(u64, u64)>,
}

pub(super) fn diagnose(
    failure: Failure,
    plan: &[Planned],
    outcomes: &BTreeMap<String, Outcome>,
    failed: &BTreeSet<usize>,
    case_of: &dyn Fn(&Probe) -> Case,
    runs: &Runs,
) -> Result<Diagnosis> {
    let Failure {
        term,
        worst,
        nonfinite,
    } = failure;
    let probes = judged(term, plan, failed);
    let channels = channels(&probes, outcomes);
    if channels == ["alpha"] || nonfinite.is_some_and(|(nan, inf)| nan + inf > 0) {
        // The colors agree: no mistake of the catalogue's (each changes a color) is this one.
        return Ok(Diagnosis {
            term,
            mistake: None,
            summary: None,
            reproduced: 0.0,
            closest: None,
            also: Vec::new(),
            candidates: 0,
            probes: probes.len(),
            channels,
            nonfinite: nonfinite.filter(|(nan, inf)| nan + inf > 0),
        });
    }
    let candidates: Vec<&'static ShaderMutant> = SHADER_MUTANTS
        .iter()
        .filter(|m| m.terms.contains(&term))
        .collect();
    let failed_here = |p: &&Planned| {
        outcomes
            .get(&p.probe.name())
            .is_some_and(|o| !o.failing.is_empty())
    };
    let (failing, passing): (Vec<&Planned>, Vec<&Planned>) =
        probes.iter().copied().partition(failed_here);
    // First every candidate on a few of the failing probes, then those that came close on a
    // sample of the rest: failing probes across parts and modes, and passing ones (where a
    // mistake must be right too).
    let mut screen = spread(&failing, outcomes, SCREEN);
    // The probe of the term's worst pixel, the one the report shows, is always looked at.
    if let Some(w) = worst.and_then(|w| failing.iter().find(|p| p.probe.name() == w))
        && !screen.iter().any(|s| s.probe == w.probe)
    {
        screen.insert(0, w);
    }
    let cases = |ms: &[&ShaderMutant], ps: &[&Planned]| -> Vec<Case> {
        ms.iter()
            .flat_map(|m| ps.iter().map(|p| case_of(&p.probe.drawn_by(m.name))))
            .collect()
    };
    let (mut drawn, _) = runs.run(
        &cases(&candidates, &screen),
        plan,
        "grade (the catalogue's mistakes)",
    )?;
    let close: Vec<&ShaderMutant> = candidates
        .iter()
        .copied()
        .filter(|m| share(&screen, outcomes, &drawn, m.name) >= CLOSE)
        .collect();
    let mut sample: Vec<&Planned> = screen.clone();
    for p in spread(&failing, outcomes, SAMPLE_FAILING) {
        if !sample.iter().any(|s| s.probe == p.probe) {
            sample.push(p);
        }
    }
    sample.extend(spread(&passing, outcomes, SAMPLE_PASSING));
    let more: Vec<&Planned> = sample
        .iter()
        .copied()
        .filter(|p| !screen.iter().any(|s| s.probe == p.probe))
        .collect();
    if !close.is_empty() && !more.is_empty() {
        let (rest, _) = runs.run(&cases(&close, &more), plan, "grade (the closest mistakes)")?;
        drawn.extend(rest);
    }
    let on = |m: &ShaderMutant| if close.contains(&m) { &sample } else { &screen };
    let mut scored: Vec<(&'static ShaderMutant, f64)> = candidates
        .iter()
        .map(|m| (*m, share(on(m), outcomes, &drawn, m.name)))
        .collect();
    // Best first; the catalogue's order among equals.
    scored.sort_by(|a, b| b.1.total_cmp(&a.1));
    let named: Vec<&(&ShaderMutant, f64)> =
        scored.iter().filter(|(_, s)| *s >= REPRODUCED).collect();
    let best = scored.first().copied();
    Ok(match named.first() {
        Some((m, s)) => Diagnosis {
            term,
            mistake: Some(m.name),
            summary: Some(m.summary),
            reproduced: *s,
            closest: None,
            also: named[1..].iter().map(|(m, _)| m.name).collect(),
            candidates: candidates.len(),
            probes: on(m).len(),
            channels,
            nonfinite: None,
        },
        None => Diagnosis {
            term,
            mistake: None,
            summary: None,
            reproduced: best.map_or(0.0, |b| b.1),
            closest: best.map(|(m, s)| (m.name, s)),
            also: Vec::new(),
            candidates: candidates.len(),
            probes: best.map_or(0, |(m, _)| on(m).len()),
            channels,
            nonfinite: None,
        },
    })
}

/// Of the pixels where the user's or mistake `m`'s image differ from the model, the share where
/// the two agree within the tolerance and in coverage.
fn share(
    probes: &[&Planned],
    user: &BTreeMap<String, Outcome>,
    drawn: &BTreeMap<String, Outcome>,
    m: &str,
) -> f64 {
    let (mut all, mut same) = (0u64, 0u64);
    let none: Vec<Failing> = Vec::new();
    for p in probes {
        let name = p.probe.name();
        let theirs = drawn.get(&p.probe.drawn_by(m).name());
        let ours = user.get(&name).map_or(&none, |o| &o.failing);
        let Some(theirs) = theirs else { continue };
        if !matches!(
            theirs.status,
            crate::conform::Status::Pass | crate::conform::Status::Fail
        ) {
            // A mistake that crashed or hung reproduces nothing of this probe.
            all += ours.len() as u64;
            continue;
        }
        // Every probe's scene had its sentinel made when the grade began.
        let Ok(sentinel) = coverage_sentinel(&p.prepared) else {
            continue;
        };
        let covered = |px: [u8; 4]| px[3] != sentinel;
        let a: BTreeMap<usize, &Failing> = ours.iter().map(|f| (f.at, f)).collect();
        let b: BTreeMap<usize, &Failing> = theirs.failing.iter().map(|f| (f.at, f)).collect();
        let at: BTreeSet<usize> = a.keys().chain(b.keys()).copied().collect();
        for i in at {
            // Where one of them agrees with the model, its value is the model's (within the
            // tolerance): the other image's model value stands in for it.
            let (x, y) = match (a.get(&i), b.get(&i)) {
                (Some(f), Some(g)) => (f.value, g.value),
                (Some(f), None) => (f.value, f.model),
                (None, Some(g)) => (g.model, g.value),
                (None, None) => unreachable!("a pixel of one of the sets"),
            };
            all += 1;
            if covered(x) == covered(y) && channel_diff(x, y) <= TOLERANCE {
                same += 1;
            }
        }
    }
    if all == 0 {
        0.0
    } else {
        same as f64 / all as f64
    }
}
