//! SPIR-V compiled by build.rs, embedded in the binary, turned into shader modules.

use ash::vk;

use std::sync::Arc;

use super::device::Context;
use super::owned::Owned;
use crate::error::{Error, Result};

mod table {
    include!(concat!(env!("OUT_DIR"), "/spirv_table.rs"));
}

/// The embedded SPIR-V of one shader variant, e.g. "phong_perspective.frag".
pub fn spirv(name: &str) -> Result<&'static [u8]> {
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

/// Names of every embedded variant.
pub fn variants() -> impl Iterator<Item = &'static str> {
    table::SPIRV.iter().map(|(n, _)| *n)
}

/// The shader module of the embedded variant `name`, destroyed when dropped.
pub fn module(ctx: &Arc<Context>, name: &str) -> Result<Owned<vk::ShaderModule>> {
    // include_bytes! gives no 4-byte alignment; read_spv copies into u32 words.
    let words = ash::util::read_spv(&mut std::io::Cursor::new(spirv(name)?))
        .map_err(|e| Error::runtime(format!("internal: shader {name} is not SPIR-V: {e}")))?;
    let info = vk::ShaderModuleCreateInfo::default().code(&words);
    Owned::create(
        ctx,
        "ShaderModule",
        format!("vkCreateShaderModule ({name})"),
        |d| unsafe { d.create_shader_module(&info, None) },
        || format!("{name} ({} bytes of SPIR-V)", words.len() * 4),
        |d, m| unsafe { d.destroy_shader_module(m, None) },
    )
}
