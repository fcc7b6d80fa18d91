// libshaderc's C API, the part litmus uses, bound here rather than through the shaderc crate:
// linked statically from the archives Debian's libshaderc-dev and glslang-dev ship, by these
// #[link] attributes and the search path build.rs prints, so a crate that depends on litmus
// links it with no file of litmus's (Debian's libshaderc.so leaves glslang's and SPIRV-Tools'
// symbols undefined, and the shaderc crate's build script can only be overridden from the
// depending crate's own .cargo/config.toml). Shared by build.rs (the embedded shaders) and the
// run-time compiler (src/gpu/function.rs): a leaf, std only, no inner attributes.

use std::ffi::{CStr, CString, c_char, c_int, c_void};

/// The stage a GLSL text is compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Stage {
    /// A vertex shader (shaderc_vertex_shader).
    Vertex = 0,
    /// A fragment shader (shaderc_fragment_shader).
    Fragment = 1,
}

/// How an `#include` names its file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Include {
    /// `#include "FILE"`.
    Relative,
    /// `#include <FILE>`.
    Standard,
}

/// An include's answer: the name errors give it, and its text.
pub(crate) struct Included {
    /// The unique name of the file (errors in it say `NAME:LINE:`).
    pub name: String,
    /// Its GLSL.
    pub text: String,
}

/// Resolves `#include`s: (requested name, its kind, the including file's name, depth).
pub(crate) type Includer<'a> = dyn Fn(&str, Include, &str, usize) -> Result<Included, String> + 'a;

/// Why a compile gave no output.
#[derive(Debug)]
pub(crate) enum Failure {
    /// The GLSL has errors: how many, and glslang's messages (`NAME:LINE: error: ...`).
    Errors(usize, String),
    /// Anything else (the compiler could not start, a name held a NUL, an internal error).
    Other(String),
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            Failure::Errors(n, text) => write!(f, "{n} compilation error(s):\n{text}"),
            Failure::Other(why) => f.write_str(why),
        }
    }
}

/// A compile's output (SPIR-V bytes, or preprocessed text) and its warnings.
pub(crate) struct Compiled {
    /// The output as shaderc returned it.
    pub(crate) bytes: Vec<u8>,
    /// Warnings, one a line (`NAME:LINE: warning: ...`); empty when there were none.
    pub(crate) warnings: String,
}

impl Compiled {
    /// SPIR-V words (the output of [`Compiler::spirv`]).
    pub(crate) fn words(&self) -> Vec<u32> {
        self.bytes
            .chunks_exact(4)
            .map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]))
            .collect()
    }

    /// Text (the output of [`Compiler::preprocess`]).
    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.bytes).into_owned()
    }
}

#[repr(C)]
struct RawInclude {
    source_name: *const c_char,
    source_name_length: usize,
    content: *const c_char,
    content_length: usize,
    user_data: *mut c_void,
}

type ResolveFn =
    extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, usize) -> *mut RawInclude;
type ReleaseFn = extern "C" fn(*mut c_void, *mut RawInclude);
/// shaderc_compile_into_spv and shaderc_compile_into_preprocessed_text: (compiler, source,
/// its length, stage, file name, entry point, options) -> result.
type CompileFn = unsafe extern "C" fn(
    *mut c_void,
    *const c_char,
    usize,
    c_int,
    *const c_char,
    *const c_char,
    *mut c_void,
) -> *mut c_void;

// The archives in the order they resolve one another (shaderc, then glslang's parts, then
// SPIRV-Tools), then the C++ runtime they need. `-bundle`: the final link names them, so
// litmus's rlib does not carry copies. (One #[link] a library: clippy takes their shared keys for
// duplicates.)
#[allow(clippy::duplicated_attributes)]
#[link(name = "shaderc_combined", kind = "static", modifiers = "-bundle")]
#[link(name = "glslang", kind = "static", modifiers = "-bundle")]
#[link(name = "MachineIndependent", kind = "static", modifiers = "-bundle")]
#[link(name = "OSDependent", kind = "static", modifiers = "-bundle")]
#[link(name = "GenericCodeGen", kind = "static", modifiers = "-bundle")]
#[link(name = "OGLCompiler", kind = "static", modifiers = "-bundle")]
#[link(name = "SPIRV", kind = "static", modifiers = "-bundle")]
#[link(name = "SPIRV-Tools-opt", kind = "static", modifiers = "-bundle")]
#[link(name = "SPIRV-Tools", kind = "static", modifiers = "-bundle")]
#[link(name = "stdc++")]
unsafe extern "C" {
    fn shaderc_compiler_initialize() -> *mut c_void;
    fn shaderc_compiler_release(compiler: *mut c_void);
    fn shaderc_compile_options_initialize() -> *mut c_void;
    fn shaderc_compile_options_release(options: *mut c_void);
    fn shaderc_compile_options_add_macro_definition(
        options: *mut c_void,
        name: *const c_char,
        name_length: usize,
        value: *const c_char,
        value_length: usize,
    );
    fn shaderc_compile_options_set_optimization_level(options: *mut c_void, level: c_int);
    fn shaderc_compile_options_set_target_env(options: *mut c_void, env: c_int, version: u32);
    fn shaderc_compile_options_set_target_spirv(options: *mut c_void, version: u32);
    fn shaderc_compile_options_set_warnings_as_errors(options: *mut c_void);
    fn shaderc_compile_options_set_include_callbacks(
        options: *mut c_void,
        resolver: ResolveFn,
        releaser: ReleaseFn,
        user_data: *mut c_void,
    );
    fn shaderc_compile_into_spv(
        compiler: *mut c_void,
        source: *const c_char,
        source_length: usize,
        kind: c_int,
        file_name: *const c_char,
        entry_point: *const c_char,
        options: *mut c_void,
    ) -> *mut c_void;
    fn shaderc_compile_into_preprocessed_text(
        compiler: *mut c_void,
        source: *const c_char,
        source_length: usize,
        kind: c_int,
        file_name: *const c_char,
        entry_point: *const c_char,
        options: *mut c_void,
    ) -> *mut c_void;
    fn shaderc_result_release(result: *mut c_void);
    fn shaderc_result_get_length(result: *mut c_void) -> usize;
    fn shaderc_result_get_num_errors(result: *mut c_void) -> usize;
    fn shaderc_result_get_compilation_status(result: *mut c_void) -> c_int;
    fn shaderc_result_get_bytes(result: *mut c_void) -> *const c_char;
    fn shaderc_result_get_error_message(result: *mut c_void) -> *const c_char;
}

/// shaderc_compilation_status_compilation_error.
const STATUS_COMPILATION_ERROR: c_int = 2;
/// shaderc_target_env_vulkan.
const TARGET_ENV_VULKAN: c_int = 0;
/// shaderc_optimization_level_zero.
const OPTIMIZATION_ZERO: c_int = 0;

/// A shaderc compiler. One may compile on several threads at once (shaderc.h: "a
/// shaderc_compiler_t can be used to compile multiple shaders ... in parallel").
pub(crate) struct Compiler {
    raw: *mut c_void,
}

// SAFETY: shaderc documents its compiler object as usable from several threads at once; litmus
// releases it only in Drop, when no compile can be running.
unsafe impl Send for Compiler {}
// SAFETY: as above: the compile functions take the compiler by const handle.
unsafe impl Sync for Compiler {}

impl Compiler {
    /// A new compiler, or why not.
    pub(crate) fn new() -> Result<Compiler, String> {
        // SAFETY: no arguments; a null result is checked.
        let raw = unsafe { shaderc_compiler_initialize() };
        if raw.is_null() {
            return Err("shaderc cannot start a compiler".to_string());
        }
        Ok(Compiler { raw })
    }

    /// `text` (named `name` in messages) compiled to SPIR-V.
    pub(crate) fn spirv(
        &self,
        text: &str,
        stage: Stage,
        name: &str,
        options: &Options,
    ) -> Result<Compiled, Failure> {
        self.run(shaderc_compile_into_spv, text, stage, name, options)
    }

    /// `text` preprocessed: includes resolved, macros expanded.
    pub fn preprocess(
        &self,
        text: &str,
        stage: Stage,
        name: &str,
        options: &Options,
    ) -> Result<Compiled, Failure> {
        self.run(
            shaderc_compile_into_preprocessed_text,
            text,
            stage,
            name,
            options,
        )
    }

    fn run(
        &self,
        entry: CompileFn,
        text: &str,
        stage: Stage,
        name: &str,
        options: &Options,
    ) -> Result<Compiled, Failure> {
        let c_name = CString::new(name)
            .map_err(|_| Failure::Other(format!("{name:?}: a NUL in the name")))?;
        let main = c"main";
        // SAFETY: the compiler and options are live handles; `text` is passed with its length
        // (no NUL needed), the names as NUL-terminated strings that outlive the call; the
        // include callback's data lives in `options`, borrowed for the call.
        let result = unsafe {
            entry(
                self.raw,
                text.as_ptr().cast(),
                text.len(),
                stage as c_int,
                c_name.as_ptr(),
                main.as_ptr(),
                options.raw,
            )
        };
        if result.is_null() {
            return Err(Failure::Other("shaderc returned no result".to_string()));
        }
        // SAFETY: `result` is a live result until released below; its bytes and message are
        // valid for its lifetime and copied out before.
        unsafe {
            let status = shaderc_result_get_compilation_status(result);
            let message = CStr::from_ptr(shaderc_result_get_error_message(result))
                .to_string_lossy()
                .into_owned();
            let out = if status == 0 {
                let (bytes, length) = (
                    shaderc_result_get_bytes(result),
                    shaderc_result_get_length(result),
                );
                let bytes = if length == 0 {
                    Vec::new()
                } else {
                    std::slice::from_raw_parts(bytes.cast::<u8>(), length).to_vec()
                };
                Ok(Compiled {
                    bytes,
                    warnings: message,
                })
            } else if status == STATUS_COMPILATION_ERROR {
                Err(Failure::Errors(
                    shaderc_result_get_num_errors(result),
                    message,
                ))
            } else {
                Err(Failure::Other(format!(
                    "shaderc failed (status {status}): {message}"
                )))
            };
            shaderc_result_release(result);
            out
        }
    }
}

impl Drop for Compiler {
    fn drop(&mut self) {
        // SAFETY: the handle is live and released once.
        unsafe { shaderc_compiler_release(self.raw) }
    }
}

/// A compile's options, and the include callback they hold.
pub(crate) struct Options<'a> {
    raw: *mut c_void,
    // Boxed twice: the C side holds a thin pointer to the (fat) callback.
    includer: Option<Box<Box<Includer<'a>>>>,
}

impl<'a> Options<'a> {
    /// Options with shaderc's defaults, or why not.
    pub(crate) fn new() -> Result<Options<'a>, String> {
        // SAFETY: no arguments; a null result is checked.
        let raw = unsafe { shaderc_compile_options_initialize() };
        if raw.is_null() {
            return Err("shaderc cannot create compile options".to_string());
        }
        Ok(Options {
            raw,
            includer: None,
        })
    }

    /// SPIR-V under Vulkan semantics, for the Vulkan `version` (VK_MAKE_API_VERSION's form).
    pub(crate) fn target_vulkan(&mut self, version: u32) {
        // SAFETY: a live options handle.
        unsafe { shaderc_compile_options_set_target_env(self.raw, TARGET_ENV_VULKAN, version) }
    }

    /// The SPIR-V version to emit (word 1 of a module: 0x00MMmm00).
    pub(crate) fn spirv_version(&mut self, version: u32) {
        // SAFETY: a live options handle.
        unsafe { shaderc_compile_options_set_target_spirv(self.raw, version) }
    }

    /// No optimisation.
    pub(crate) fn unoptimised(&mut self) {
        // SAFETY: a live options handle.
        unsafe { shaderc_compile_options_set_optimization_level(self.raw, OPTIMIZATION_ZERO) }
    }

    /// Warnings fail the compile.
    pub(crate) fn warnings_as_errors(&mut self) {
        // SAFETY: a live options handle.
        unsafe { shaderc_compile_options_set_warnings_as_errors(self.raw) }
    }

    /// `#define name value` (or `name` alone) before the text.
    pub(crate) fn define(&mut self, name: &str, value: Option<&str>) {
        let value = value.unwrap_or("");
        // SAFETY: a live options handle; both strings passed with their lengths, and shaderc
        // copies them.
        unsafe {
            shaderc_compile_options_add_macro_definition(
                self.raw,
                name.as_ptr().cast(),
                name.len(),
                value.as_ptr().cast(),
                value.len(),
            )
        }
    }

    /// `#include`s resolved by `f`; a panic in it is an include error.
    pub(crate) fn includes(
        &mut self,
        f: impl Fn(&str, Include, &str, usize) -> Result<Included, String> + 'a,
    ) {
        let boxed: Box<Box<Includer<'a>>> = Box::new(Box::new(f));
        let data = (&*boxed as *const Box<Includer<'a>>)
            .cast_mut()
            .cast::<c_void>();
        self.includer = Some(boxed);
        // SAFETY: a live options handle; `data` points at the callback `self` owns, which lives
        // as long as the options (every compile borrows them).
        unsafe { shaderc_compile_options_set_include_callbacks(self.raw, resolve, release, data) }
    }
}

impl Drop for Options<'_> {
    fn drop(&mut self) {
        // SAFETY: the handle is live and released once; the includer is dropped after it.
        unsafe { shaderc_compile_options_release(self.raw) }
    }
}

/// An include's answer as shaderc holds it until [`release`]: the strings it points into.
struct Answer {
    raw: RawInclude,
    name: String,
    text: String,
}

extern "C" fn resolve(
    data: *mut c_void,
    requested: *const c_char,
    kind: c_int,
    requester: *const c_char,
    depth: usize,
) -> *mut RawInclude {
    let answer = std::panic::catch_unwind(|| {
        // SAFETY: `data` is the callback Options::includes registered, alive while a compile
        // with those options runs; shaderc passes NUL-terminated names.
        let (f, requested, requester) = unsafe {
            (
                &*(data as *const Box<Includer>),
                CStr::from_ptr(requested).to_string_lossy(),
                CStr::from_ptr(requester).to_string_lossy(),
            )
        };
        let kind = if kind == 1 {
            Include::Standard
        } else {
            Include::Relative
        };
        f(&requested, kind, &requester, depth)
    });
    // A failure is an empty name, the message as the text (shaderc.h).
    let (name, text) = match answer {
        Ok(Ok(i)) if !i.name.is_empty() => (i.name, i.text),
        Ok(Ok(_)) => (
            String::new(),
            "an include resolved to an empty name".to_string(),
        ),
        Ok(Err(why)) => (String::new(), why),
        Err(_) => (String::new(), "the include callback panicked".to_string()),
    };
    let mut answer = Box::new(Answer {
        raw: RawInclude {
            source_name: std::ptr::null(),
            source_name_length: 0,
            content: std::ptr::null(),
            content_length: 0,
            user_data: std::ptr::null_mut(),
        },
        name,
        text,
    });
    answer.raw.source_name = answer.name.as_ptr().cast();
    answer.raw.source_name_length = answer.name.len();
    answer.raw.content = answer.text.as_ptr().cast();
    answer.raw.content_length = answer.text.len();
    let answer = Box::into_raw(answer);
    // SAFETY: just allocated; the strings' buffers do not move with the box.
    unsafe {
        (*answer).raw.user_data = answer.cast();
        &raw mut (*answer).raw
    }
}

extern "C" fn release(_data: *mut c_void, result: *mut RawInclude) {
    // SAFETY: `result` is what `resolve` returned; its user_data is the box it came from,
    // released once.
    unsafe { drop(Box::from_raw((*result).user_data.cast::<Answer>())) }
}
