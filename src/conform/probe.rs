//! Probes: a case whose inputs are changed so that its image shows one term of the equation
//! alone, under lights of one kind: `litmus grade`'s scenes. The model is linear in the
//! material's coefficients and the lights' colors, so zeroing all but one term's isolates that
//! term for any function that computes the model, however it is written: a mistake lands in the
//! term it belongs to, whoever wrote the function.
//!
//! A probe is named for what it changes and the case it changes (`probe.diffuse.point.infinite.
//! one.litmus.lighting.term.all.phong`, `@MISTAKE` at the end for the catalogue's mistake drawing
//! it), so a conformance worker rebuilds it from the name alone.

use crate::scene::{Color, LightKind, Prepared};

/// The `@` suffix that draws a probe with the run's own (a user's) function showing where its
/// value is not finite: red where it returns a NaN, green where an infinity, black elsewhere.
pub const NONFINITE: &str = "nonfinite";

/// The `@` suffix that draws a probe with litmus's own function in the run's (a user's) place:
/// what a grade measures the user's function's cost against, on the same workers.
pub const LITMUS: &str = "litmus";

/// The `@` suffix that draws a probe with the run's own (a user's) function showing where one
/// of its loops ran into lavapipe's limit of 65,535 turns: blue there, black elsewhere.
pub const LOOP_LIMIT: &str = "loop_limit";

/// The name's first word.
pub const PREFIX: &str = "probe";

/// Which term's inputs a probe keeps; the others are zeroed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Component {
    /// e_mat.
    Emission,
    /// a_global * a_mat.
    GlobalAmbient,
    /// The lights' a_i * a_mat.
    LightAmbient,
    /// The lights' max(n.l, 0) d_i d_mat.
    Diffuse,
    /// The lights' Blinn-Phong specular.
    Specular,
    /// Everything: the case as it is.
    All,
}

/// Which of the case's lights a probe keeps, and how.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Lights {
    /// All, as they are.
    AsIs,
    /// Directional lights only.
    Directional,
    /// Point and spot lights as unattenuated point lights (attenuation 1, no cone).
    Point,
    /// Point and spot lights whose attenuation is not 1, as point lights with it.
    Attenuated,
    /// Spot lights only, unattenuated.
    Spot,
    /// All: point and spot lights as unattenuated point lights, directional ones as they are.
    Neutral,
    /// None: the terms that need no light (the emission, the global ambient light).
    None,
}

/// A probe: what it keeps of which case, and which function draws it.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Probe {
    pub(crate) component: Component,
    /// Which lights are on.
    pub lights: Lights,
    pub(crate) local_viewer: bool,
    /// Whether back faces are lit with the flipped normal.
    pub two_sided: bool,
    /// The case it changes.
    pub(crate) base: String,
    /// A catalogued mistake drawing it instead of the run's function (or [`NONFINITE`]: the
    /// run's function, showing where its value is not finite).
    pub mistake: Option<String>,
}

const COMPONENTS: [(Component, &str); 6] = [
    (Component::Emission, "emission"),
    (Component::GlobalAmbient, "global_ambient"),
    (Component::LightAmbient, "light_ambient"),
    (Component::Diffuse, "diffuse"),
    (Component::Specular, "specular"),
    (Component::All, "all"),
];

const LIGHTS: [(Lights, &str); 7] = [
    (Lights::AsIs, "as_is"),
    (Lights::Directional, "directional"),
    (Lights::Point, "point"),
    (Lights::Attenuated, "attenuated"),
    (Lights::Spot, "spot"),
    (Lights::Neutral, "neutral"),
    (Lights::None, "none"),
];

fn word<T: Copy + PartialEq>(table: &[(T, &'static str)], v: T) -> &'static str {
    table
        .iter()
        .find(|(t, _)| *t == v)
        .map(|(_, w)| *w)
        .expect("listed")
}

fn parse<T: Copy>(table: &[(T, &'static str)], w: &str) -> Option<T> {
    table.iter().find(|(_, n)| *n == w).map(|(t, _)| *t)
}

impl Component {
    /// The component's name in case names (`ambient`, `diffuse`, ...).
    pub fn name(self) -> &'static str {
        word(&COMPONENTS, self)
    }
}

impl Lights {
    /// The light set's name in case names (`directional`, `point`, ...).
    pub fn name(self) -> &'static str {
        word(&LIGHTS, self)
    }
}

/// The values a probe gives an input its term needs when the case leaves it zero (a case of
/// the diffuse term has no specular color; its specular probe needs one), chosen so no probe
/// saturates: a clamped channel would hide a wrong value.
const PROBE_EMISSION: [f32; 3] = [0.35, 0.6, 0.2];
const PROBE_AMBIENT: [f32; 3] = [0.6, 0.4, 0.3];
const PROBE_GLOBAL: [f32; 3] = [0.3, 0.3, 0.3];
const PROBE_LIGHT_AMBIENT: [f32; 3] = [0.45, 0.35, 0.25];
const PROBE_DIFFUSE: [f32; 3] = [0.7, 0.45, 0.3];
const PROBE_SPECULAR: [f32; 3] = [0.8, 0.8, 0.8];
const PROBE_SHININESS: f32 = 24.0;

fn black(c: &Color) -> bool {
    c[0] == 0.0 && c[1] == 0.0 && c[2] == 0.0
}

/// `c`'s color set to `rgb` (alpha kept).
fn set(c: &mut Color, rgb: [f32; 3]) {
    c[..3].copy_from_slice(&rgb);
}

impl Probe {
    /// The probe's case name.
    pub fn name(&self) -> String {
        let mut n = format!(
            "{PREFIX}.{}.{}.{}.{}.{}",
            self.component.name(),
            self.lights.name(),
            if self.local_viewer {
                "local"
            } else {
                "infinite"
            },
            if self.two_sided { "two" } else { "one" },
            self.base
        );
        if let Some(m) = &self.mistake {
            n.push('@');
            n.push_str(m);
        }
        n
    }

    /// The probe a case name names, if it names one.
    pub fn parse(name: &str) -> Option<Probe> {
        let (name, mistake) = match name.split_once('@') {
            Some((n, m)) => (n, Some(m.to_string())),
            None => (name, None),
        };
        let mut w = name.splitn(6, '.');
        if w.next()? != PREFIX {
            return None;
        }
        let component = parse(&COMPONENTS, w.next()?)?;
        let lights = parse(&LIGHTS, w.next()?)?;
        let local_viewer = match w.next()? {
            "local" => true,
            "infinite" => false,
            _ => return None,
        };
        let two_sided = match w.next()? {
            "two" => true,
            "one" => false,
            _ => return None,
        };
        let base = w.next().filter(|b| !b.is_empty())?.to_string();
        Some(Probe {
            component,
            lights,
            local_viewer,
            two_sided,
            base,
            mistake,
        })
    }

    /// The same probe drawn by the catalogue's mistake `m`.
    pub fn drawn_by(&self, m: &str) -> Probe {
        Probe {
            mistake: Some(m.to_string()),
            ..self.clone()
        }
    }

    /// Change `p`'s inputs as the probe says. False when nothing of what it probes is left
    /// (a light term with none of its lights in the case): such a probe shows nothing.
    pub(crate) fn apply(&self, p: &mut Prepared) -> bool {
        let s = &mut p.scene;
        s.lighting.local_viewer = self.local_viewer;
        s.lighting.two_sided = self.two_sided;
        let lights = std::mem::take(&mut s.lights);
        s.lights = lights
            .into_iter()
            .filter_map(|mut l| {
                let positional = l.kind != LightKind::Directional;
                let unattenuated = l.attenuation == [1.0, 0.0, 0.0];
                let keep = match self.lights {
                    Lights::AsIs | Lights::Neutral => true,
                    Lights::Directional => !positional,
                    Lights::Point => positional,
                    Lights::Attenuated => positional && !unattenuated,
                    Lights::Spot => l.kind == LightKind::Spot,
                    Lights::None => false,
                };
                if !keep {
                    return None;
                }
                if matches!(self.lights, Lights::Point | Lights::Neutral | Lights::Spot) {
                    l.attenuation = [1.0, 0.0, 0.0];
                }
                if positional
                    && matches!(
                        self.lights,
                        Lights::Point | Lights::Neutral | Lights::Attenuated
                    )
                {
                    l.kind = LightKind::Point;
                }
                Some(l)
            })
            .collect();
        if self.component == Component::All {
            return true;
        }
        let needs_lights = !matches!(
            self.component,
            Component::Emission | Component::GlobalAmbient
        );
        if needs_lights && s.lights.is_empty() {
            return false;
        }
        keep_only(p, &[self.component], true);
        true
    }
}

/// Zero every input of the equation but those of `keep`: the material's other coefficients,
/// the global ambient light, the lights' other colors (so a function that takes one term's
/// color for another's shows it in the term it got wrong). With `fill`, an input `keep` needs
/// that the case leaves zero gets a probe's value (PROBE_*), so the term is not black.
pub(crate) fn keep_only(p: &mut Prepared, keep: &[Component], fill: bool) {
    let has = |c: Component| keep.contains(&c) || keep.contains(&Component::All);
    let s = &mut p.scene;
    let count = s.lights.len() as f32;
    let value = |c: &mut Color, kept: bool, probe: [f32; 3]| {
        if !kept {
            set(c, [0.0; 3]);
        } else if fill && black(c) {
            set(c, probe);
        }
    };
    for l in &mut s.lights {
        let ambient = PROBE_LIGHT_AMBIENT.map(|c| c / count);
        value(&mut l.ambient, has(Component::LightAmbient), ambient);
        if !has(Component::Diffuse) {
            set(&mut l.diffuse, [0.0; 3]);
        }
        if !has(Component::Specular) {
            set(&mut l.specular, [0.0; 3]);
        }
    }
    value(
        &mut s.lighting.global_ambient,
        has(Component::GlobalAmbient),
        PROBE_GLOBAL,
    );
    let ambient = has(Component::GlobalAmbient) || has(Component::LightAmbient);
    let materials = s
        .materials
        .iter_mut()
        .map(|(_, m)| m)
        .chain(p.materials.iter_mut());
    for m in materials {
        value(&mut m.emission, has(Component::Emission), PROBE_EMISSION);
        value(&mut m.ambient, ambient, PROBE_AMBIENT);
        // The diffuse alpha is the output alpha: kept.
        value(&mut m.diffuse, has(Component::Diffuse), PROBE_DIFFUSE);
        let no_specular = black(&m.specular);
        value(&mut m.specular, has(Component::Specular), PROBE_SPECULAR);
        if fill && has(Component::Specular) && no_specular && m.shininess == 0.0 {
            m.shininess = PROBE_SHININESS;
        }
    }
}

/// `--term` for a function that is not litmus's own (it has no SPEC_TERM switch): the term
/// isolated by its inputs, as a probe does but with nothing filled in. False for the terms
/// inputs cannot isolate (the normal, n.l).
pub fn isolate_term(p: &mut Prepared, term: crate::scene::Term) -> bool {
    use crate::scene::Term;
    let keep: &[Component] = match term {
        Term::Full | Term::Depth => return true,
        Term::Emissive => &[Component::Emission],
        Term::Ambient => &[Component::GlobalAmbient, Component::LightAmbient],
        Term::Diffuse => &[Component::Diffuse],
        Term::Specular => &[Component::Specular],
        Term::Normal | Term::NDotL => return false,
    };
    keep_only(p, keep, false);
    p.scene.lighting.term = Term::Full;
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_probe_is_named_and_read_back() {
        let p = Probe {
            component: Component::Specular,
            lights: Lights::Point,
            local_viewer: false,
            two_sided: true,
            base: "litmus.lighting.term.all.phong".into(),
            mistake: None,
        };
        assert_eq!(
            p.name(),
            "probe.specular.point.infinite.two.litmus.lighting.term.all.phong"
        );
        assert_eq!(Probe::parse(&p.name()), Some(p.clone()));
        let m = p.drawn_by("half_unnormalized");
        assert!(m.name().ends_with("phong@half_unnormalized"));
        assert_eq!(Probe::parse(&m.name()), Some(m));
        assert_eq!(Probe::parse("litmus.lighting.term.all.phong"), None);
        assert_eq!(Probe::parse("probe.specular.point.infinite.two."), None);
    }
}
