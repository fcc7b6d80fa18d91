// How litmus compiles its GLSL to SPIR-V, defined once for both times it does: at build time
// (build.rs `include!`s this file for the embedded shaders) and at run time (a user's lighting
// function, `--shader`, and the catalogue's mistakes, src/gpu/function.rs). A leaf module: std
// and the shaderc bindings beside it only, nothing else of the crate, no inner attributes.

use super::shaderc;

/// The compile options of every litmus shader: Vulkan 1.2 / SPIR-V 1.5, unoptimised, with
/// `defines` (a program's SHADING_* and the like, each defined to nothing) and `macros` (the
/// constants src/shader_interface.rs shares, by name). The caller adds the include callback.
pub(crate) fn options<'a>(
    defines: &[&str],
    macros: &[(&str, i64)],
    warnings_as_errors: bool,
) -> Result<shaderc::Options<'a>, String> {
    let mut options = shaderc::Options::new()?;
    // SPIR-V 1.5, the newest a Vulkan 1.2 device takes: litmus also runs on 1.2 devices with
    // the dynamic rendering and synchronization2 extensions (src/gpu/dispatch.rs).
    options.target_vulkan((1 << 22) | (2 << 12));
    options.spirv_version(0x0001_0500);
    // Unoptimised on purpose: keeps OpName/OpMemberName for reflection; the driver optimises.
    options.unoptimised();
    if warnings_as_errors {
        options.warnings_as_errors();
    }
    for d in defines {
        options.define(d, None);
    }
    for (name, value) in macros {
        options.define(name, Some(&value.to_string()));
    }
    Ok(options)
}

/// The stage of a shader source file, by its extension.
pub(crate) fn stage_of(source: &str) -> shaderc::Stage {
    if source.ends_with(".vert") {
        shaderc::Stage::Vertex
    } else {
        shaderc::Stage::Fragment
    }
}
