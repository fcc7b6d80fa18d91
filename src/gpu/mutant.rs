//! The catalogue of known mistakes, and the deliberate bugs made of it. Each shader mistake is a
//! `MUTANT_*` macro in shaders/ (lighting.glsl for the lighting function's, layout.glsl,
//! lit.vert and lit.frag for the stages around it), compiled at run time into a wrong lighting
//! function (src/gpu/function.rs): `litmus grade` compares a user's pixels with each, and
//! `--mistake NAME` renders one. LITMUS_MUTANT=NAME makes a debug build's renderer use one (or a
//! wrong pipeline state) to measure what the conformance suite catches; a release build ignores
//! the variable. The CPU model is never mutated: it is the reference a mistake is caught against.
//! tests/drivers/mutants.rs runs the suite against each; docs/mistakes.md shows each one.

use ash::vk;

/// Where a mistake lives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Place {
    /// In the lighting function (lighting.glsl, or a user's file that replaces it).
    Function,
    /// In litmus's stages around it (the vertex and fragment shaders' own code): no user's file
    /// can make it, a broken pipeline or driver can.
    Stage,
}

/// One catalogued mistake.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShaderMutant {
    /// Its name (`--mistake NAME`, LITMUS_MUTANT=NAME, the grade's diagnosis).
    pub name: &'static str,
    /// The macro that makes it, in shaders/.
    pub(crate) define: &'static str,
    /// What it gets wrong, in a line.
    pub(crate) summary: &'static str,
    /// Where in the shaders the mutation is made.
    pub place: Place,
    /// The terms `litmus grade` finds failing when a function makes this mistake (its JSON
    /// names; tests/drivers/grade.rs checks each): where the diagnosis looks for it.
    pub terms: &'static [&'static str],
}

const fn m(
    name: &'static str,
    define: &'static str,
    summary: &'static str,
    place: Place,
    terms: &'static [&'static str],
) -> ShaderMutant {
    ShaderMutant {
        name,
        define,
        summary,
        place,
        terms,
    }
}

use Place::{Function, Stage};

/// Every shader mistake: litmus's own mutants first, then the classic students' ones.
pub const SHADER_MUTANTS: &[ShaderMutant] = &[
    m(
        "no_emissive",
        "MUTANT_NO_EMISSIVE",
        "the emission e_mat left out",
        Function,
        &["emissive"],
    ),
    m(
        "no_ambient",
        "MUTANT_NO_AMBIENT",
        "the ambient term left out (global and per light)",
        Function,
        &["ambient"],
    ),
    m(
        "no_diffuse",
        "MUTANT_NO_DIFFUSE",
        "the diffuse term left out",
        Function,
        &["diffuse"],
    ),
    m(
        "no_specular",
        "MUTANT_NO_SPECULAR",
        "the specular term left out",
        Function,
        &["specular"],
    ),
    m(
        "specular_ungated",
        "MUTANT_SPECULAR_UNGATED",
        "specular not gated by n.l: highlights where the light is behind the surface",
        Function,
        &["specular"],
    ),
    m(
        "reflection_vector",
        "MUTANT_REFLECTION",
        "Phong's reflection vector r.v for Blinn's half vector n.h",
        Function,
        &["specular"],
    ),
    m(
        "unnormalized_normal",
        "MUTANT_UNNORMALIZED_NORMAL",
        "the normal not renormalized after interpolation and transform",
        Stage,
        &["diffuse", "specular"],
    ),
    m(
        "no_attenuation",
        "MUTANT_NO_ATTENUATION",
        "attenuation left out (always 1)",
        Function,
        &["attenuation"],
    ),
    m(
        "spot_no_cutoff",
        "MUTANT_SPOT_NO_CUTOFF",
        "the spotlight's cutoff ignored: no cone",
        Function,
        &["spot"],
    ),
    m(
        "spot_no_exponent",
        "MUTANT_SPOT_NO_EXPONENT",
        "the spot exponent ignored",
        Function,
        &["spot"],
    ),
    m(
        "infinite_viewer",
        "MUTANT_INFINITE_VIEWER",
        "v is the camera's axis even for the local viewer",
        Stage,
        &["viewer"],
    ),
    m(
        "two_sided_sign",
        "MUTANT_TWO_SIDED_SIGN",
        "back faces lit with the front's normal under two-sided lighting",
        Stage,
        &["two_sided"],
    ),
    m(
        "subpixel_offset",
        "MUTANT_SUBPIXEL_OFFSET",
        "every vertex a third of a pixel to the right (at 640 wide)",
        Stage,
        &["emissive", "ambient", "diffuse", "specular"],
    ),
    m(
        "half_unnormalized",
        "MUTANT_HALF_UNNORMALIZED",
        "the half vector l + v not normalized",
        Function,
        &["specular"],
    ),
    m(
        "directional_not_negated",
        "MUTANT_DIRECTIONAL_NOT_NEGATED",
        "a directional light's l is its direction, not the negated direction toward the light",
        Function,
        &["diffuse", "specular"],
    ),
    m(
        "cutoff_angle",
        "MUTANT_CUTOFF_ANGLE",
        "the spot cutoff compared with the angle (acos) instead of its cosine",
        Function,
        &["spot"],
    ),
    m(
        "no_quadratic",
        "MUTANT_NO_QUADRATIC",
        "the quadratic attenuation k2*d^2 dropped",
        Function,
        &["attenuation"],
    ),
    m(
        "no_spot",
        "MUTANT_NO_SPOT",
        "the spot factor left out: a spotlight lights as a point light",
        Function,
        &["spot"],
    ),
    m(
        "ndotl_unclamped",
        "MUTANT_NDOTL_UNCLAMPED",
        "n.l not clamped at 0: a light behind the surface subtracts",
        Function,
        &["diffuse"],
    ),
    m(
        "view_from_origin",
        "MUTANT_VIEW_FROM_ORIGIN",
        "v from the origin (eye space's eye) instead of from the eye: normalize(-p)",
        Function,
        &["specular"],
    ),
];

/// The catalogued mistake called `name`.
pub fn shader_mutant(name: &str) -> Option<&'static ShaderMutant> {
    SHADER_MUTANTS.iter().find(|m| m.name == name)
}

/// The pipeline-state mutants, beside the shader ones (LITMUS_MUTANT only).
pub const PIPELINE_MUTANTS: [&str; 2] = ["depth_compare_always", "provoking_vertex_last"];

/// Every mutant's name.
pub fn all() -> Vec<&'static str> {
    SHADER_MUTANTS
        .iter()
        .map(|m| m.name)
        .chain(PIPELINE_MUTANTS)
        .collect()
}

/// The mutants LITMUS_MUTANT names (comma-separated: several bugs at once, for the fuzzer's
/// test that tells them apart), if this is a debug build; an unknown name is an input error,
/// reported when a renderer is made.
pub(crate) fn active() -> Vec<String> {
    if !cfg!(debug_assertions) {
        return Vec::new();
    }
    std::env::var("LITMUS_MUTANT")
        .map(|v| {
            v.split(',')
                .map(|m| m.trim().to_string())
                .filter(|m| !m.is_empty())
                .collect()
        })
        .unwrap_or_default()
}

/// Whether LITMUS_MUTANT names `name`.
fn is_active(name: &str) -> bool {
    active().iter().any(|m| m == name)
}

/// An input error for a name that is no mutant.
pub(crate) fn check() -> crate::error::Result<()> {
    match active().into_iter().find(|m| !all().contains(&m.as_str())) {
        Some(m) => Err(crate::error::Error::input(format!(
            "LITMUS_MUTANT={m}: no such mutant (one of: {})",
            all().join(", ")
        ))),
        None => Ok(()),
    }
}

/// The shader mutants LITMUS_MUTANT names.
pub(crate) fn active_shaders() -> Vec<&'static ShaderMutant> {
    active().iter().filter_map(|m| shader_mutant(m)).collect()
}

/// The depth compare: LESS, or ALWAYS (the depth test disabled) under depth_compare_always.
pub(crate) fn depth_compare() -> vk::CompareOp {
    if is_active("depth_compare_always") {
        vk::CompareOp::ALWAYS
    } else {
        vk::CompareOp::LESS
    }
}

/// Whether flat shading takes the last vertex (VK_EXT_provoking_vertex) instead of the first.
pub(crate) fn provoking_last() -> bool {
    is_active("provoking_vertex_last")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every macro is one the shaders test, and no two mistakes share a name or a macro.
    #[test]
    fn every_mistake_has_its_macro_in_the_shaders() {
        let sources = [
            include_str!("../../shaders/lighting.glsl"),
            include_str!("../../shaders/layout.glsl"),
            include_str!("../../shaders/lit.vert"),
            include_str!("../../shaders/lit.frag"),
        ]
        .concat();
        for (i, a) in SHADER_MUTANTS.iter().enumerate() {
            assert!(sources.contains(a.define), "{} is in no shader", a.define);
            assert!(!a.terms.is_empty(), "{} touches no term", a.name);
            for b in &SHADER_MUTANTS[i + 1..] {
                assert!(a.name != b.name && a.define != b.define, "{}", a.name);
            }
        }
    }
}
