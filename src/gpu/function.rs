//! The lighting function the pipelines are compiled with: litmus's own (shaders/lighting.glsl,
//! whose SPIR-V build.rs embedded), a user's file that replaces it whole (`--shader FILE`,
//! `litmus grade`), or a mistake of the catalogue (`--mistake NAME`, the grade's diagnosis,
//! LITMUS_MUTANT). The last two are compiled here at run time with shaderc, with the options
//! build.rs uses (glsl.rs), into the same vertex and fragment shaders as litmus's own: a
//! user's file is what lit.vert and lit.frag include as "lighting.glsl".
//!
//! A user's file is untrusted: bounded in size (files.rs), its `#include`s resolved beside it and
//! confined to its folder, its compile errors given as FILE:LINE:COL (input errors, exit 2). A
//! function that never returns is stopped by whoever waits for the frame (the conformance
//! workers' per-case timeout, the frame fence's deadline).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use ash::vk;

use super::device::Context;
use super::glsl;
use super::mutant::{self, ShaderMutant};
use super::owned::Owned;
use super::shaderc::{self, Compiler, Included, Stage};
use crate::error::{Error, Place, Result};
use crate::files::{self, Confine, Kind};

/// litmus's shader sources, embedded for compiling at run time, by the name `#include` uses.
const SOURCES: [(&str, &str); 5] = [
    ("lit.vert", include_str!("../../shaders/lit.vert")),
    ("lit.frag", include_str!("../../shaders/lit.frag")),
    ("layout.glsl", include_str!("../../shaders/layout.glsl")),
    ("lighting.glsl", include_str!("../../shaders/lighting.glsl")),
    ("varyings.glsl", include_str!("../../shaders/varyings.glsl")),
];

/// How litmus's own files are named in compile errors: never a path a user's file can have.
const OWN: &str = "litmus:shaders/";

/// Includes a user's file may nest, and the signature its file must define.
const MAX_INCLUDE_DEPTH: usize = 8;
pub(crate) const ENTRY_POINT: &str = "vec4 light_and_material(vec3 p, vec3 n, vec3 v)";

/// How long a frame drawn with a user's function may take before it is taken for one that never
/// returns (an endless loop): far longer than any frame litmus draws, short enough to wait for.
pub(crate) const USER_FRAME_DEADLINE: std::time::Duration = std::time::Duration::from_secs(20);

/// The shaders a user's file is first compiled into, to report its errors before any frame: a
/// vertex stage that lights (Gouraud) and a fragment stage that does (Phong).
const CHECKED: [&str; 2] = ["gouraud_perspective.vert", "phong_perspective.frag"];

enum Source {
    Builtin,
    Mistake(&'static ShaderMutant),
    User(UserFile),
}

#[derive(Clone)]
struct UserFile {
    /// As given: what messages name.
    path: PathBuf,
    text: String,
    /// Its folder, which includes must stay inside.
    folder: Confine,
    /// A hash of the text: a reloaded file is another function (other pipelines).
    digest: String,
}

/// A lighting function as a value: what a conformance worker is sent (conform/protocol.rs).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FunctionValue {
    /// litmus's own lighting.glsl.
    Builtin,
    /// The catalogue's mistake of this name.
    Mistake(String),
    /// A user's file: its path (what messages name), its text, the files it included by the
    /// names they were included as.
    User {
        /// Its path (what messages name).
        path: PathBuf,
        /// Its text.
        text: String,
        /// The files it included, by the names they were included as.
        included: BTreeMap<String, String>,
    },
}

/// A lighting function and the SPIR-V made of it so far.
pub struct LightingFunction {
    source: Source,
    /// `id()`, made once: pipelines are looked up by it at every draw.
    id: String,
    /// Compiled shaders by name ("phong_perspective.frag"), made on first use.
    compiled: Mutex<BTreeMap<String, Arc<Vec<u32>>>>,
    /// The files a user's file included, by the name they were included as: read once.
    included: Mutex<BTreeMap<String, Arc<String>>>,
    /// What a frame does after the function's value (nothing but for a grade's probes).
    after: After,
}

/// What lit.vert and lit.frag do with the function's value, for `litmus grade`'s probes.
#[derive(Clone, Copy, PartialEq)]
enum After {
    /// Nothing: the value is the color.
    Nothing,
    /// Where it is not finite replaces it (`reporting_nonfinite`, REPORT_NONFINITE).
    ReportNonfinite,
    /// Where a loop ran into lavapipe's limit replaces it (`reporting_loop_limit`,
    /// REPORT_LOOP_LIMIT and loop_limit.rs).
    ReportLoopLimit,
}

impl std::fmt::Debug for LightingFunction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.id)
    }
}

impl LightingFunction {
    fn new(source: Source) -> Arc<LightingFunction> {
        let id = match &source {
            Source::Builtin => "litmus".into(),
            Source::Mistake(m) => format!("mistake:{}", m.name),
            Source::User(u) => format!("user:{}@{}", u.path.display(), u.digest),
        };
        Arc::new(LightingFunction {
            source,
            id,
            compiled: Mutex::new(BTreeMap::new()),
            included: Mutex::new(BTreeMap::new()),
            after: After::Nothing,
        })
    }

    /// A user's function, its value replaced by where it is not finite (red: a NaN, green: an
    /// infinity, black: finite; REPORT_NONFINITE in shaders/varyings.glsl, after each call in
    /// lit.vert and lit.frag). What `litmus grade` draws a
    /// failing term's worst probe with, since an 8-bit image shows a NaN as black. None for
    /// litmus's function and the catalogue's, which return finite values.
    pub(crate) fn reporting_nonfinite(&self) -> Option<Arc<LightingFunction>> {
        self.reporting(After::ReportNonfinite, "nonfinite")
    }

    /// A user's function, its value replaced by where one of its loops ran into lavapipe's
    /// limit of 65,535 turns (blue; black elsewhere): REPORT_LOOP_LIMIT in shaders/varyings.glsl,
    /// every loop counted by loop_limit.rs. What `litmus grade` on lavapipe draws a slow
    /// function's slowest probes with, to tell a loop that never ends from a long one. None for
    /// litmus's function and the catalogue's.
    pub(crate) fn reporting_loop_limit(&self) -> Option<Arc<LightingFunction>> {
        self.reporting(After::ReportLoopLimit, "loop_limit")
    }

    /// This user's function drawn with `after` (its id tagged `+tag`, its includes kept); None
    /// for litmus's function and the catalogue's.
    fn reporting(&self, after: After, tag: &str) -> Option<Arc<LightingFunction>> {
        let Source::User(u) = &self.source else {
            return None;
        };
        Some(Arc::new(LightingFunction {
            source: Source::User(u.clone()),
            id: format!("{}+{tag}", self.id),
            compiled: Mutex::new(BTreeMap::new()),
            included: Mutex::new(lock(&self.included).clone()),
            after,
        }))
    }

    /// litmus's own lighting.glsl.
    pub fn builtin() -> Arc<LightingFunction> {
        LightingFunction::new(Source::Builtin)
    }

    /// The catalogue's mistake `name` (an input error naming the catalogue if there is none).
    pub fn mistake(name: &str) -> Result<Arc<LightingFunction>> {
        let m = mutant::shader_mutant(name).ok_or_else(|| {
            let names: Vec<&str> = mutant::SHADER_MUTANTS.iter().map(|m| m.name).collect();
            Error::input(format!(
                "--mistake {name}: no such mistake (one of: {}; docs/mistakes.md)",
                names.join(", ")
            ))
        })?;
        Ok(LightingFunction::new(Source::Mistake(m)))
    }

    /// A user's GLSL file, read by the untrusted-file rule and compiled into a vertex and a
    /// fragment stage at once, so a mistake in it is an input error before anything renders.
    pub fn user(path: &Path) -> Result<Arc<LightingFunction>> {
        let shown = path.display().to_string();
        let bytes = files::read_given(path, Kind::Shader)?;
        let text = String::from_utf8(bytes).map_err(|e| {
            Error::input(format!(
                "{shown}: not UTF-8 text (byte {}): expected GLSL defining {ENTRY_POINT}",
                e.utf8_error().valid_up_to()
            ))
        })?;
        LightingFunction::user_text(path, text, BTreeMap::new())
    }

    /// A user's function from its text (named `path`, whose folder its includes stay inside)
    /// and the includes already read, compiled as [`LightingFunction::user`] compiles it.
    fn user_text(
        path: &Path,
        text: String,
        included: BTreeMap<String, String>,
    ) -> Result<Arc<LightingFunction>> {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let folder = Confine::shader_folder(dir)?;
        let digest: String = {
            use sha2::Digest;
            let d = sha2::Sha256::digest(text.as_bytes());
            d.iter().take(6).map(|b| format!("{b:02x}")).collect()
        };
        let f = LightingFunction::new(Source::User(UserFile {
            path: path.to_path_buf(),
            text,
            folder,
            digest,
        }));
        *lock(&f.included) = included
            .into_iter()
            .map(|(name, text)| (name, Arc::new(text)))
            .collect();
        for shader in CHECKED {
            f.spirv(shader)?;
        }
        Ok(f)
    }

    /// The command line's switch for this function (`--shader` and the file's absolute path,
    /// or `--mistake NAME`); None for litmus's own.
    pub fn switch(&self) -> Option<(&'static str, String)> {
        match &self.source {
            Source::Builtin => None,
            Source::Mistake(m) => Some(("--mistake", m.name.to_string())),
            Source::User(u) => Some((
                "--shader",
                std::path::absolute(&u.path)
                    .unwrap_or_else(|_| u.path.clone())
                    .display()
                    .to_string(),
            )),
        }
    }

    /// This function as a value another process can make it from (a conformance worker's
    /// configuration): a user's file by its absolute path, with its text and the includes read
    /// so far, so the worker compiles what this process compiled without reading them again.
    pub fn value(&self) -> FunctionValue {
        match &self.source {
            Source::Builtin => FunctionValue::Builtin,
            Source::Mistake(m) => FunctionValue::Mistake(m.name.to_string()),
            Source::User(u) => FunctionValue::User {
                // Absolute: a worker's folder need not be ours.
                path: std::path::absolute(&u.path).unwrap_or_else(|_| u.path.clone()),
                text: u.text.clone(),
                // By the names the worker's includes will have: made from the absolute path.
                included: lock(&self.included)
                    .iter()
                    .map(|(n, t)| {
                        let n =
                            std::path::absolute(n).map_or(n.clone(), |a| a.display().to_string());
                        (n, t.as_str().to_string())
                    })
                    .collect(),
            },
        }
    }

    /// The function `value` describes, compiled here.
    pub fn from_value(value: &FunctionValue) -> Result<Arc<LightingFunction>> {
        match value {
            FunctionValue::Builtin => Ok(LightingFunction::builtin()),
            FunctionValue::Mistake(name) => LightingFunction::mistake(name),
            FunctionValue::User {
                path,
                text,
                included,
            } => LightingFunction::user_text(path, text.clone(), included.clone()),
        }
    }

    /// Names this function among others (pipelines are made per function).
    pub(crate) fn id(&self) -> &str {
        &self.id
    }

    /// For messages and captions: "litmus's lighting.glsl", "the mistake half_unnormalized",
    /// or the user's file.
    pub(crate) fn describe(&self) -> String {
        match &self.source {
            Source::Builtin => "litmus's lighting.glsl".into(),
            Source::Mistake(m) => format!("the mistake {}", m.name),
            Source::User(u) => u.path.display().to_string(),
        }
    }

    /// litmus's own function (the model's twin).
    pub fn is_builtin(&self) -> bool {
        matches!(self.source, Source::Builtin)
    }

    /// A user's file (not litmus's, not the catalogue's).
    pub fn is_user(&self) -> bool {
        matches!(self.source, Source::User(_))
    }

    /// Whether a user's file (or a file it included) writes a loop: `for`, `while` or `do` as
    /// words outside `//` comments. What a slow grade on lavapipe is then said about (its loop
    /// limiter ends every loop after 65,535 iterations).
    pub fn has_loop(&self) -> bool {
        let Source::User(u) = &self.source else {
            return false;
        };
        let loops = |text: &str| {
            text.lines().any(|l| {
                let code = l.split("//").next().unwrap_or("");
                code.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                    .any(|w| matches!(w, "for" | "while" | "do"))
            })
        };
        loops(&u.text) || lock(&self.included).values().any(|t| loops(t))
    }

    /// Wait for the frame `fence` signals, drawn with this function: a user's function may
    /// never return, so its frame gets a deadline of its own (`never_returned` past it).
    pub(crate) fn wait_frame(&self, ctx: &Context, fence: vk::Fence) -> Result<()> {
        super::trace::trace!(
            "wait Fence {} (timeout {} s)",
            super::trace::h(fence),
            super::submit::FENCE_TIMEOUT.as_secs()
        );
        if !self.is_user() {
            return ctx.wait_fence(fence, "frame");
        }
        match ctx.wait_fence_within(fence, "frame", USER_FRAME_DEADLINE)? {
            true => Ok(()),
            false => Err(self.never_returned(ctx, USER_FRAME_DEADLINE)),
        }
    }

    /// A frame drawn with this (a user's) function did not finish within `limit`: the device
    /// still runs it and its queue never idles, so the context is abandoned (nothing made on it
    /// is destroyed or waited for again) and the error says the process is to end.
    fn never_returned(&self, ctx: &Context, limit: std::time::Duration) -> Error {
        let why = format!(
            "{}: a frame did not finish within {} s: light_and_material does not return (an endless loop?)",
            self.describe(),
            limit.as_secs()
        );
        ctx.abandon(&why);
        Error::runtime(format!(
            "{why}; the device is left running it, not torn down: end the process"
        ))
    }

    /// The user's file and the files it included so far (what `view` watches).
    pub fn files(&self) -> Vec<PathBuf> {
        let Source::User(u) = &self.source else {
            return Vec::new();
        };
        let mut v = vec![u.path.clone()];
        v.extend(lock(&self.included).keys().map(PathBuf::from));
        v
    }

    /// The shader name's suffix in pipeline names and traces: "" for litmus's own,
    /// ".mutant_NAME" under LITMUS_MUTANT, " (FILE)" for a user's or a mistake's.
    pub(crate) fn label(&self) -> String {
        let mutants = mutant::active_shaders();
        match &self.source {
            Source::Builtin if mutants.is_empty() => String::new(),
            Source::Builtin => mutants
                .iter()
                .map(|m| format!(".mutant_{}", m.name))
                .collect(),
            Source::Mistake(m) => format!(" (mistake {})", m.name),
            Source::User(u) => format!(" ({})", u.path.display()),
        }
    }

    /// The SPIR-V of `shader` ("phong_perspective_hdr.frag"): embedded for litmus's own
    /// function, compiled on first use otherwise.
    pub(crate) fn spirv(&self, shader: &str) -> Result<Arc<Vec<u32>>> {
        if let Some(w) = lock(&self.compiled).get(shader) {
            return Ok(w.clone());
        }
        let words = match &self.source {
            Source::Builtin if mutant::active_shaders().is_empty() => {
                let bytes = super::shader::spirv(shader)?;
                // include_bytes! gives no 4-byte alignment; read_spv copies into u32 words.
                ash::util::read_spv(&mut std::io::Cursor::new(bytes)).map_err(|e| {
                    Error::runtime(format!("internal: shader {shader} is not SPIR-V: {e}"))
                })?
            }
            _ => self.compile(shader)?,
        };
        let words = Arc::new(words);
        lock(&self.compiled).insert(shader.to_string(), words.clone());
        Ok(words)
    }

    /// The shader module of `shader`, destroyed when dropped.
    pub(crate) fn module(
        &self,
        ctx: &Arc<Context>,
        shader: &str,
    ) -> Result<Owned<vk::ShaderModule>> {
        let words = self.spirv(shader)?;
        let info = vk::ShaderModuleCreateInfo::default().code(&words);
        let name = format!("{shader}{}", self.label());
        Owned::create(
            ctx,
            "ShaderModule",
            format!("vkCreateShaderModule ({name})"),
            // SAFETY: the SPIR-V words are aligned u32s that shaderc or build.rs produced and
            // that outlive the call.
            |d| unsafe { d.create_shader_module(&info, None) },
            || format!("{name} ({} bytes of SPIR-V)", words.len() * 4),
            // SAFETY: a shader module is needed only while pipelines are created from it; none is
            // pending when it is dropped.
            |d, m| unsafe { d.destroy_shader_module(m, None) },
        )
    }

    /// The macros `shader` is compiled with: its program's, UNCLAMPED for `_hdr`, and the
    /// mistake's (a mistake's own, or LITMUS_MUTANT's in a debug build for litmus's and a
    /// user's function: the stages' mutants apply to any function).
    fn defines(&self, shader: &str) -> Result<(Vec<&'static str>, &'static str)> {
        let internal = || Error::runtime(format!("internal: no shader program {shader}"));
        let (base, stage) = shader.rsplit_once('.').ok_or_else(internal)?;
        let (program, hdr) = match base.strip_suffix("_hdr") {
            Some(p) => (p, true),
            None => (base, false),
        };
        let (_, program_defines) = crate::shader_interface::PROGRAMS
            .iter()
            .find(|(n, _)| *n == program)
            .ok_or_else(internal)?;
        let mut defines = program_defines.to_vec();
        if hdr {
            defines.push("UNCLAMPED");
        }
        match &self.source {
            Source::Mistake(m) => defines.push(m.define),
            _ => defines.extend(mutant::active_shaders().iter().map(|m| m.define)),
        }
        match self.after {
            After::Nothing => {}
            After::ReportNonfinite => defines.push("REPORT_NONFINITE"),
            After::ReportLoopLimit => defines.push("REPORT_LOOP_LIMIT"),
        }
        let source = match stage {
            "vert" => "lit.vert",
            "frag" => "lit.frag",
            _ => return Err(internal()),
        };
        Ok((defines, source))
    }

    fn compile(&self, shader: &str) -> Result<Vec<u32>> {
        let started = std::time::Instant::now();
        let words = self.compile_now(shader);
        log::debug!(
            "compiled {shader}{} in {:.1} ms",
            self.label(),
            started.elapsed().as_secs_f64() * 1e3
        );
        words
    }

    /// The GLSL `shader` is compiled from as one text: litmus's stage with its includes (and
    /// the lighting function: litmus's, a user's or a mistake's) resolved and the program's
    /// macros expanded by shaderc's preprocessor. What `litmus export amber` shows beside the
    /// SPIR-V, and inlines with `--glsl`.
    pub fn glsl(&self, shader: &str) -> Result<String> {
        self.with_compiler(
            shader,
            |compiler, text, stage, main, options| match compiler
                .preprocess(text, stage, main, options)
            {
                Ok(out) => Ok(out.text()),
                Err(failure) => Err(self.failed(failure)),
            },
        )
    }

    /// `f` with the process's compiler, `shader`'s source text, stage, name and options (its
    /// macros and the include callback that resolves its includes).
    fn with_compiler<T>(
        &self,
        shader: &str,
        f: impl FnOnce(&Compiler, &str, Stage, &str, &shaderc::Options) -> Result<T>,
    ) -> Result<T> {
        let (defines, source) = self.defines(shader)?;
        let fail = |e: String| Error::runtime(format!("shaderc: {e}"));
        // Declared before the options that borrow it.
        let state = IncludeState {
            budget: Mutex::new(Kind::Shader.bound().0),
            failed: Mutex::new(None),
        };
        let compiler = compiler().map_err(fail)?;
        let mut options =
            glsl::options(&defines, crate::shader_interface::MACROS, false).map_err(fail)?;
        options.includes(|requested, ty, requester, depth| {
            self.include(requested, ty, requester, depth, &state)
        });
        let main = format!("{OWN}{source}");
        f(
            compiler,
            own_source(source),
            glsl::stage_of(source),
            &main,
            &options,
        )
    }

    fn compile_now(&self, shader: &str) -> Result<Vec<u32>> {
        self.with_compiler(
            shader,
            |compiler, text, stage, main, options| match compiler.spirv(text, stage, main, options)
            {
                Ok(out) => {
                    self.warn(shader, &out.warnings);
                    match self.after {
                        After::ReportLoopLimit => super::loop_limit::count_loops(&out.words())
                            .map_err(|e| Error::runtime(format!("internal: {shader}: {e}"))),
                        _ => Ok(out.words()),
                    }
                }
                Err(failure) => Err(self.failed(failure)),
            },
        )
    }

    /// A user's file's warnings logged, located.
    fn warn(&self, shader: &str, warnings: &str) {
        if self.is_user() && !warnings.trim().is_empty() && CHECKED.contains(&shader) {
            for w in warnings.lines().filter(|l| l.contains(": warning:")) {
                let (place, msg) = self.located(w);
                match place {
                    Some(p) => log::warn!("{p}: {msg} (a warning)"),
                    None => log::warn!("{msg} (a warning)"),
                }
            }
        }
    }

    /// A compile's failure: errors in the GLSL located, anything else a runtime error.
    fn failed(&self, failure: shaderc::Failure) -> Error {
        match failure {
            shaderc::Failure::Errors(n, text) => self.compile_error(n, &text),
            shaderc::Failure::Other(why) => Error::runtime(format!("shaderc: {why}")),
        }
    }

    /// The text of the lighting function (what lit.vert and lit.frag include as lighting.glsl)
    /// and the name errors give it.
    fn lighting(&self) -> (String, Arc<String>) {
        match &self.source {
            Source::User(u) => (u.path.display().to_string(), Arc::new(u.text.clone())),
            _ => (
                format!("{OWN}lighting.glsl"),
                Arc::new(own_source("lighting.glsl").to_string()),
            ),
        }
    }

    /// Resolve an `#include`: litmus's files include theirs (and the function); a user's file
    /// includes files beside it, inside its folder, bounded in depth and in total size.
    fn include(
        &self,
        requested: &str,
        ty: shaderc::Include,
        requester: &str,
        depth: usize,
        state: &IncludeState,
    ) -> std::result::Result<Included, String> {
        if requester.starts_with(OWN) {
            if requested == "lighting.glsl" {
                let (name, text) = self.lighting();
                return Ok(resolved(name, text));
            }
            return match SOURCES.iter().find(|(n, _)| *n == requested) {
                Some((n, t)) => Ok(resolved(format!("{OWN}{n}"), Arc::new(t.to_string()))),
                None => Err(format!("internal: litmus has no shader file {requested}")),
            };
        }
        let Source::User(u) = &self.source else {
            return Err(format!("internal: {requester} is not litmus's"));
        };
        if ty == shaderc::Include::Standard {
            // glslang asks for "FILE" as <FILE> again when the first answer was an error: that
            // error is the one to give.
            if let Some((r, why)) = lock(&state.failed).take()
                && r == requested
            {
                return Err(why);
            }
            return Err(format!(
                "#include <{requested}> names no file: litmus includes its header (layout.glsl) before your file; include your own files as #include \"FILE\", beside {}",
                u.path.display()
            ));
        }
        let result = self.include_user(u, requested, requester, depth, state);
        if let Err(why) = &result {
            *lock(&state.failed) = Some((requested.to_string(), why.clone()));
        }
        result
    }

    /// `#include "requested"` in a user's file `requester`.
    fn include_user(
        &self,
        u: &UserFile,
        requested: &str,
        requester: &str,
        depth: usize,
        state: &IncludeState,
    ) -> std::result::Result<Included, String> {
        if depth > MAX_INCLUDE_DEPTH {
            return Err(format!(
                "#include \"{requested}\": includes nest more than {MAX_INCLUDE_DEPTH} deep"
            ));
        }
        let base = Path::new(requester).parent().unwrap_or(Path::new("."));
        let path = base.join(requested);
        let name = path.display().to_string();
        if let Some(t) = lock(&self.included).get(&name) {
            return Ok(resolved(name, t.clone()));
        }
        let bytes =
            files::read_named(&path, Kind::Shader, Some(&u.folder)).map_err(|e| e.to_string())?;
        {
            let mut left = lock(&state.budget);
            if bytes.len() as u64 > *left {
                return Err(format!(
                    "#include \"{requested}\": the included files exceed the {} bytes a GLSL file may have with its includes",
                    Kind::Shader.bound().0
                ));
            }
            *left -= bytes.len() as u64;
        }
        let text = String::from_utf8(bytes).map_err(|_| format!("{name}: not UTF-8 text"))?;
        let text = Arc::new(text);
        lock(&self.included).insert(name.clone(), text.clone());
        Ok(resolved(name, text))
    }

    /// shaderc's errors as an input error: the first as FILE:LINE:COL: message (a column found
    /// from the token glslang quotes), and how many more there were.
    fn compile_error(&self, count: usize, text: &str) -> Error {
        let errors: Vec<&str> = text.lines().filter(|l| l.contains(": error: ")).collect();
        let Some(first) = errors.first() else {
            return Error::input(format!("{}: {}", self.describe(), text.trim()));
        };
        let (place, mut msg) = self.located(first);
        let more = count.max(errors.len()) - 1;
        // After an include that failed, the rest follow from it.
        if more > 0 && !first.contains("'#include' : ") {
            msg += &format!(" (and {more} more)");
        }
        match place {
            Some(p) => p.error(None, msg),
            None => Error::input(msg),
        }
    }

    /// One line of shaderc's (`NAME:LINE: error: 'TOKEN' : what`): its place, with the column
    /// of TOKEN in that line of the file, and what it says. An error inside litmus's own
    /// shaders (the function missing, or of another signature) is put on the user's file,
    /// saying what litmus calls.
    fn located(&self, line: &str) -> (Option<Place>, String) {
        let Some((name, line_no, rest)) = split_message(line) else {
            return (None, format!("{}: {line}", self.describe()));
        };
        if let Some(own) = name.strip_prefix(OWN) {
            return self.about_entry_point(own, line_no, rest);
        }
        let text = match &self.source {
            Source::User(u) if u.path.display().to_string() == name => Some(u.text.clone()),
            _ => lock(&self.included)
                .get(name)
                .map(|t| t.as_str().to_string()),
        };
        let col = text
            .as_deref()
            .and_then(|t| t.lines().nth(line_no.saturating_sub(1)))
            .map_or(1, |l| column(l, rest));
        (
            Some(Place::at(name, line_no as u32, col as u32)),
            strip_level(rest),
        )
    }

    /// An error in litmus's own shader `file` at `line`: the function is missing or has
    /// another signature. Put on the function's definition in the user's file if it has one.
    fn about_entry_point(&self, file: &str, line: usize, rest: &str) -> (Option<Place>, String) {
        let (user, text) = self.lighting();
        let said = format!("shaders/{file}:{line} says {}", strip_level(rest));
        let found = text.lines().enumerate().find_map(|(i, l)| {
            let code = l.split("//").next().unwrap_or("");
            code.find("light_and_material")
                .map(|c| (i + 1, code[..c].chars().count() + 1))
        });
        match found {
            Some((l, c)) => (
                Some(Place::at(user, l as u32, c as u32)),
                format!("litmus calls {ENTRY_POINT} (its {said})"),
            ),
            None => (
                Some(Place::at(user, 1, 1)),
                format!(
                    "no {ENTRY_POINT} defined (litmus's {said}); `litmus grade --template` prints a file to start from"
                ),
            ),
        }
    }
}

/// shaderc's `error: ` or `warning: ` taken off a message (the caller says which it is), and
/// glslang's words around an include callback's own message.
fn strip_level(m: &str) -> String {
    let m = m.strip_prefix("error: ").unwrap_or(m).trim();
    match m.strip_prefix("'#include' : ") {
        Some(inc) => inc
            .rsplit_once(" for header name: ")
            .map_or(inc, |(why, _)| why)
            .to_string(),
        None => m.to_string(),
    }
}

/// The process's one compiler. Kept alive: releasing the last one makes glslang free its
/// built-in symbol tables, which the next compile would build again (about 100 ms a compile
/// instead of a few).
fn compiler() -> std::result::Result<&'static Compiler, String> {
    static COMPILER: std::sync::OnceLock<Option<Compiler>> = std::sync::OnceLock::new();
    COMPILER
        .get_or_init(|| Compiler::new().ok())
        .as_ref()
        .ok_or_else(|| "cannot start the compiler".to_string())
}

/// An include's answer: the name errors give it and its text.
fn resolved(name: String, content: Arc<String>) -> Included {
    Included {
        name,
        text: content.as_str().to_string(),
    }
}

/// What one compile's include callback keeps between its calls.
struct IncludeState {
    /// The bytes a user's includes may still add.
    budget: Mutex<u64>,
    /// The last include that failed, and why.
    failed: Mutex<Option<(String, String)>>,
}

/// litmus's shader source called `name`.
fn own_source(name: &str) -> &'static str {
    SOURCES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| *t)
        .expect("one of SOURCES")
}

/// `NAME:LINE: error: ...` split into the name, the line and `error: ...`.
fn split_message(line: &str) -> Option<(&str, usize, &str)> {
    let at = line
        .find(": error: ")
        .or_else(|| line.find(": warning: "))?;
    let (head, rest) = (&line[..at], &line[at + 2..]);
    let (name, n) = head.rsplit_once(':')?;
    Some((name, n.trim().parse().ok()?, rest))
}

/// The 1-based column of the token glslang quotes in `message` ('foo' : ...), within `line`;
/// else the first column that is not blank.
fn column(line: &str, message: &str) -> usize {
    let quoted = message
        .split_once('\'')
        .and_then(|(_, r)| r.split_once('\''))
        .map(|(t, _)| t.trim())
        .filter(|t| !t.is_empty());
    let at = quoted
        .and_then(|t| line.find(t))
        .or_else(|| line.find(|c: char| !c.is_whitespace()))
        .unwrap_or(0);
    line[..at].chars().count() + 1
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_are_split_and_located_at_the_quoted_token() {
        let (name, line, rest) =
            split_message("dir/my file.glsl:12: error: 'nrm' : undeclared identifier").unwrap();
        assert_eq!((name, line), ("dir/my file.glsl", 12));
        assert_eq!(rest, "error: 'nrm' : undeclared identifier");
        assert_eq!(column("    float x = dot(nrm, l);", rest), 19);
        // No token: the first column with text.
        assert_eq!(column("  }", "error: '' : syntax error"), 3);
    }

    #[test]
    fn a_loop_is_seen_as_a_word_outside_comments() {
        let dir = std::env::temp_dir().join(format!("litmus-has-loop-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let body = |extra: &str| {
            format!(
                "vec4 light_and_material(vec3 p, vec3 n, vec3 v) {{\n    vec3 c = material.emission.rgb;\n{extra}\n    return vec4(c, 1.0);\n}}\n"
            )
        };
        for (extra, loops) in [
            (
                "    for (int i = 0; i < light_count(); i++) { c += n * 0.0; }",
                true,
            ),
            ("    int k = 0; while (k < 2) { k++; }", true),
            ("    // for each light: nothing", false),
            ("    float fortune = 1.0; c *= fortune;", false),
        ] {
            let path = dir.join("f.glsl");
            std::fs::write(&path, body(extra)).unwrap();
            let f = LightingFunction::user(&path).unwrap();
            assert_eq!(f.has_loop(), loops, "{extra}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
