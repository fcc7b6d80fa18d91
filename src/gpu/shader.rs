//! SPIR-V compiled by build.rs, embedded in the binary (function.rs makes modules of it).

use crate::error::{Error, Result};

mod table {
    include!(concat!(env!("OUT_DIR"), "/spirv_table.rs"));
}

/// The embedded SPIR-V of one shader variant, e.g. "phong_perspective.frag".
pub(crate) fn spirv(name: &str) -> Result<&'static [u8]> {
    table::SPIRV
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, s)| *s)
        .ok_or_else(|| {
            Error::runtime(format!(
                "internal: no shader variant {name} was built (see VARIANTS in build.rs)"
            ))
        })
}

/// Names of every embedded variant (the test that build.rs built each one the pipelines ask for).
#[cfg(test)]
pub(crate) fn variants() -> impl Iterator<Item = &'static str> {
    table::SPIRV.iter().map(|(n, _)| *n)
}
