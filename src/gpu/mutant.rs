//! Deliberate bugs, for measuring what the conformance suite catches: LITMUS_MUTANT=NAME makes
//! the renderer use a wrong shader (src/interface.rs SHADER_MUTANTS, `#if defined(MUTANT_*)` in
//! shaders/) or a wrong pipeline state. Debug builds only: in a release build the variable is
//! ignored and no mutant shader exists. The CPU model is never mutated: it is the reference the
//! mutant must be caught against. tests/mutants.rs runs the suite against each.

use ash::vk;

/// The pipeline-state mutants, beside the shader ones.
pub const PIPELINE_MUTANTS: [&str; 2] = ["depth_compare_always", "provoking_vertex_last"];

/// Every mutant's name.
pub fn all() -> Vec<&'static str> {
    crate::interface::SHADER_MUTANTS
        .iter()
        .map(|(n, _)| *n)
        .chain(PIPELINE_MUTANTS)
        .collect()
}

/// The mutant LITMUS_MUTANT names, if this is a debug build (an unknown name is an input error,
/// reported when a renderer is made).
pub fn active() -> Option<String> {
    if !cfg!(debug_assertions) {
        return None;
    }
    std::env::var("LITMUS_MUTANT")
        .ok()
        .filter(|v| !v.is_empty())
}

/// An input error for a name that is no mutant.
pub fn check() -> crate::error::Result<()> {
    match active() {
        Some(m) if !all().contains(&m.as_str()) => Err(crate::error::Error::input(format!(
            "LITMUS_MUTANT={m}: no such mutant (one of: {})",
            all().join(", ")
        ))),
        _ => Ok(()),
    }
}

/// The SPIR-V base name to use for `base`: its mutant variant under a shader mutant.
pub fn shader_name(base: &str) -> String {
    match active() {
        Some(m)
            if crate::interface::SHADER_MUTANTS
                .iter()
                .any(|(n, _)| *n == m) =>
        {
            format!("{base}.mutant_{m}")
        }
        _ => base.to_string(),
    }
}

/// The depth compare: LESS, or ALWAYS (the depth test disabled) under depth_compare_always.
pub fn depth_compare() -> vk::CompareOp {
    if active().as_deref() == Some("depth_compare_always") {
        vk::CompareOp::ALWAYS
    } else {
        vk::CompareOp::LESS
    }
}

/// Whether flat shading takes the last vertex (VK_EXT_provoking_vertex) instead of the first.
pub fn provoking_last() -> bool {
    active().as_deref() == Some("provoking_vertex_last")
}
