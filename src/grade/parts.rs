//! What `litmus grade` judges: each term of the equation in parts, each part a kind of probe
//! (conform/probe.rs) made of every base case it applies to. A part of a dependent term
//! (attenuation, spot, viewer, two_sided, sum) is judged only through components whose own
//! term passes: a wrong diffuse term is not also a wrong attenuation.

use std::collections::BTreeSet;

use crate::conform::probe::{Component, Lights, Probe};
use crate::scene::{LightKind, Prepared};

/// The terms, in the order the table lists them (their JSON names).
pub const TERMS: [&str; 9] = [
    "emissive",
    "ambient",
    "diffuse",
    "specular",
    "attenuation",
    "spot",
    "viewer",
    "two_sided",
    "sum",
];

/// How a part sets the viewer and two-sided lighting.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    /// Off: the infinite viewer, one-sided.
    Off,
    /// On: the local viewer (for `viewer`), two-sided (for `two_sided`).
    On,
    /// As the base case has it.
    Case,
}

/// One part of a term.
pub struct Part {
    pub term: &'static str,
    pub(crate) part: &'static str,
    /// What it shows, for the table and docs.
    pub(crate) what: &'static str,
    pub(crate) components: &'static [Component],
    pub lights: Lights,
    viewer: Mode,
    sides: Mode,
    /// Whether a base case has what the part probes.
    applies: fn(&Prepared) -> bool,
}

const LIGHT_TERMS: &[Component] = &[
    Component::LightAmbient,
    Component::Diffuse,
    Component::Specular,
];

fn always(_: &Prepared) -> bool {
    true
}

fn any_light(p: &Prepared) -> bool {
    !p.scene.lights.is_empty()
}

fn directional(p: &Prepared) -> bool {
    p.scene
        .lights
        .iter()
        .any(|l| l.kind == LightKind::Directional)
}

fn positional(p: &Prepared) -> bool {
    p.scene
        .lights
        .iter()
        .any(|l| l.kind != LightKind::Directional)
}

/// The attenuation coefficients of the attenuated positional lights: which are not zero, as
/// bits k0 = 1, k1 = 2, k2 = 4, over all of them (0: none attenuated).
fn attenuation_bits(p: &Prepared) -> u32 {
    p.scene
        .lights
        .iter()
        .filter(|l| l.kind != LightKind::Directional && l.attenuation != [1.0, 0.0, 0.0])
        .flat_map(|l| l.attenuation.iter().enumerate().filter(|(_, k)| **k != 0.0))
        .fold(0, |bits, (i, _)| bits | 1 << i)
}

fn spots(p: &Prepared) -> impl Iterator<Item = &crate::scene::Light> {
    p.scene.lights.iter().filter(|l| l.kind == LightKind::Spot)
}

/// The parts, term by term: (term, part, what it shows, the components it keeps, the lights,
/// the viewer, the sides, which cases it applies to).
#[rustfmt::skip]
pub const PARTS: [Part; 15] = [
    // term, part, what it shows, components, lights, viewer, sides, applies
    part("emissive", "emission", "e_mat alone", &[Component::Emission], Lights::None, Mode::Off, Mode::Off, always),
    part("ambient", "global", "a_global * a_mat", &[Component::GlobalAmbient], Lights::None, Mode::Off, Mode::Off, always),
    part("ambient", "per_light", "the sum of a_i * a_mat", &[Component::LightAmbient], Lights::Neutral, Mode::Off, Mode::Off, any_light),
    part("diffuse", "directional", "max(n.l, 0) d_i d_mat, directional lights", &[Component::Diffuse], Lights::Directional, Mode::Off, Mode::Off, directional),
    part("diffuse", "point", "max(n.l, 0) d_i d_mat, point lights (unattenuated)", &[Component::Diffuse], Lights::Point, Mode::Off, Mode::Off, positional),
    part("specular", "directional", "f max(n.h, 0)^S s_i s_mat, directional lights, infinite viewer", &[Component::Specular], Lights::Directional, Mode::Off, Mode::Off, directional),
    part("specular", "point", "f max(n.h, 0)^S s_i s_mat, point lights (unattenuated), infinite viewer", &[Component::Specular], Lights::Point, Mode::Off, Mode::Off, positional),
    part("attenuation", "constant", "1 / k0", LIGHT_TERMS, Lights::Attenuated, Mode::Off, Mode::Off, |p| attenuation_bits(p) == 1),
    part("attenuation", "linear", "1 / (k1 d)", LIGHT_TERMS, Lights::Attenuated, Mode::Off, Mode::Off, |p| attenuation_bits(p) == 2),
    part("attenuation", "quadratic", "1 / (k2 d^2)", LIGHT_TERMS, Lights::Attenuated, Mode::Off, Mode::Off, |p| attenuation_bits(p) == 4),
    part("attenuation", "mixed", "1 / (k0 + k1 d + k2 d^2)", LIGHT_TERMS, Lights::Attenuated, Mode::Off, Mode::Off, |p| ![0, 1, 2, 4].contains(&attenuation_bits(p))),
    part("spot", "cutoff", "the cone: 0 outside cos(cutoff), exponent 0", LIGHT_TERMS, Lights::Spot, Mode::Off, Mode::Off, |p| spots(p).next().is_some() && spots(p).all(|l| l.exponent == 0.0)),
    part("spot", "exponent", "max(-l.s, 0)^exponent inside the cone", LIGHT_TERMS, Lights::Spot, Mode::Off, Mode::Off, |p| spots(p).any(|l| l.exponent != 0.0)),
    part("viewer", "local", "the specular term with the local viewer: v toward the eye", &[Component::Specular], Lights::Neutral, Mode::On, Mode::Off, any_light),
    part("two_sided", "on", "back faces lit with -n", &[Component::Diffuse, Component::Specular], Lights::Neutral, Mode::Off, Mode::On, |p| p.scene.lighting.two_sided),
];

#[allow(clippy::too_many_arguments)]
const fn part(
    term: &'static str,
    part: &'static str,
    what: &'static str,
    components: &'static [Component],
    lights: Lights,
    viewer: Mode,
    sides: Mode,
    applies: fn(&Prepared) -> bool,
) -> Part {
    Part {
        term,
        part,
        what,
        components,
        lights,
        viewer,
        sides,
        applies,
    }
}

/// `sum`, the last term: every third case as it is, judged once all the others pass (the terms
/// are judged apart already; this is how they add up).
pub const SUM: Part = part(
    "sum",
    "all",
    "the terms added and clamped: each case as it is",
    &[Component::All],
    Lights::AsIs,
    Mode::Case,
    Mode::Case,
    always,
);

/// Every part, `sum` last.
pub fn all_parts() -> impl Iterator<Item = &'static Part> {
    PARTS.iter().chain(std::iter::once(&SUM))
}

/// The index in `all_parts` of the part `term.part`.
pub fn index(term: &str, part: &str) -> Option<usize> {
    all_parts().position(|p| p.term == term && p.part == part)
}

/// One probe of the grade: which part it belongs to, the probe, and its scene.
pub struct Planned {
    pub(crate) part: usize,
    pub(crate) probe: Probe,
    pub(crate) prepared: Prepared,
    /// The parts this probe is judged through (set aside while one of them fails).
    pub(crate) owners: BTreeSet<usize>,
}

/// The probes of every part over `bases` (each a case's name and its prepared scene): one per
/// part, component and base case the part applies to, the same scene once per part.
pub fn plan(bases: &[(String, Prepared)]) -> Vec<Planned> {
    let mut out = Vec::new();
    for (pi, part) in all_parts().enumerate() {
        let mut seen = BTreeSet::new();
        let every = if part.term == SUM.term { 3 } else { 1 };
        for (name, base) in bases.iter().step_by(every) {
            if !(part.applies)(base) {
                continue;
            }
            for &component in part.components {
                let mode = |m: Mode, on: bool, case: bool| match m {
                    Mode::Off => false,
                    Mode::On => on,
                    Mode::Case => case,
                };
                let probe = Probe {
                    component,
                    lights: part.lights,
                    local_viewer: mode(part.viewer, true, base.scene.lighting.local_viewer),
                    two_sided: mode(part.sides, true, base.scene.lighting.two_sided),
                    base: name.clone(),
                    mistake: None,
                };
                let mut prepared = base.clone();
                if !probe.apply(&mut prepared) {
                    continue;
                }
                // The same scene twice in a part is one probe.
                let key = format!(
                    "{}{:?}",
                    crate::scene::write::to_toml(&prepared.scene, "", |p| p.display().to_string()),
                    prepared.materials
                );
                if !seen.insert(key) {
                    continue;
                }
                let owners = owners(pi, component, &prepared);
                out.push(Planned {
                    part: pi,
                    probe,
                    prepared,
                    owners,
                });
            }
        }
    }
    out
}

/// The term of part `pi` (an index into `all_parts`).
pub(crate) fn term_of(pi: usize) -> &'static str {
    all_parts().nth(pi).expect("a part").term
}

/// The probes of `plan` a grade of `terms` needs: theirs, and those of the parts they are
/// judged through (which may need others in turn).
pub(crate) fn only(plan: Vec<Planned>, terms: &[&str]) -> Vec<Planned> {
    let mut wanted: BTreeSet<usize> = (0..all_parts().count())
        .filter(|&i| terms.contains(&term_of(i)))
        .collect();
    loop {
        let more: BTreeSet<usize> = plan
            .iter()
            .filter(|p| wanted.contains(&p.part))
            .flat_map(|p| p.owners.iter().copied())
            .filter(|o| !wanted.contains(o))
            .collect();
        if more.is_empty() {
            break;
        }
        wanted.extend(more);
    }
    plan.into_iter()
        .filter(|p| wanted.contains(&p.part))
        .collect()
}

/// The parts a probe of part `pi` with `component` is judged through: the part that judges
/// that component under each kind of light the probe has (none for the parts that judge it).
fn owners(pi: usize, component: Component, p: &Prepared) -> BTreeSet<usize> {
    let part = all_parts().nth(pi).expect("a part");
    let mut owners = BTreeSet::new();
    if component == Component::All {
        owners.extend((0..PARTS.len()).filter(|&i| PARTS[i].term != part.term));
        return owners;
    }
    let kinds = |term: &str| {
        let mut v = Vec::new();
        if directional(p) {
            v.extend(index(term, "directional"));
        }
        if positional(p) {
            v.extend(index(term, "point"));
        }
        v
    };
    match component {
        Component::LightAmbient => owners.extend(index("ambient", "per_light")),
        Component::Diffuse => owners.extend(kinds("diffuse")),
        Component::Specular => owners.extend(kinds("specular")),
        _ => {}
    }
    // A part is not its own owner: the term that judges a component judges it directly.
    owners.retain(|&o| all_parts().nth(o).expect("a part").term != part.term);
    owners
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_part_belongs_to_a_listed_term_and_every_term_has_one() {
        for p in all_parts() {
            assert!(TERMS.contains(&p.term), "{}", p.term);
        }
        for t in TERMS {
            assert!(all_parts().any(|p| p.term == t), "{t}");
        }
        // Every term a catalogued mistake names is one grade judges.
        for m in crate::gpu::mutant::SHADER_MUTANTS {
            for t in m.terms {
                assert!(TERMS.contains(t), "{}: {t}", m.name);
            }
        }
    }
}
