// How litmus compiles its GLSL to SPIR-V, defined once for both times it does: at build time
// (build.rs `include!`s this file for the embedded shaders) and at run time (a user's lighting
// function, `--shader`, and the catalogue's mistakes, src/gpu/function.rs). A leaf module: std
// and shaderc only, nothing of the crate, no inner attributes.

/// The compile options of every litmus shader: Vulkan 1.2 / SPIR-V 1.5, unoptimised, with
/// `defines` (a program's SHADING_* and the like, each defined to nothing) and `macros` (the
/// constants src/shader_interface.rs shares, by name). The caller adds the include callback.
pub fn options<'a>(
    defines: &[&str],
    macros: &[(&str, i64)],
    warnings_as_errors: bool,
) -> Result<shaderc::CompileOptions<'a>, String> {
    let mut options = shaderc::CompileOptions::new()
        .map_err(|e| format!("shaderc: cannot create options: {e}"))?;
    // SPIR-V 1.5, the newest a Vulkan 1.2 device takes: litmus also runs on 1.2 devices with
    // the dynamic rendering and synchronization2 extensions (src/gpu/dispatch.rs).
    options.set_target_env(
        shaderc::TargetEnv::Vulkan,
        shaderc::EnvVersion::Vulkan1_2 as u32,
    );
    options.set_target_spirv(shaderc::SpirvVersion::V1_5);
    // Unoptimised on purpose: keeps OpName/OpMemberName for reflection; the driver optimises.
    options.set_optimization_level(shaderc::OptimizationLevel::Zero);
    if warnings_as_errors {
        options.set_warnings_as_errors();
    }
    for d in defines {
        options.add_macro_definition(d, None);
    }
    for (name, value) in macros {
        options.add_macro_definition(name, Some(&value.to_string()));
    }
    Ok(options)
}

/// The stage of a shader source file, by its extension.
pub fn stage_of(source: &str) -> shaderc::ShaderKind {
    if source.ends_with(".vert") {
        shaderc::ShaderKind::Vertex
    } else {
        shaderc::ShaderKind::Fragment
    }
}
