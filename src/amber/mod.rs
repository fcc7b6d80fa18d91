//! `litmus export amber`: a case as an Amber script, the format of Google's amber and of the
//! tests VK-GL-CTS runs as `dEQP-VK.CATEGORY.NAME`. The script draws what litmus draws for the
//! case, byte for byte: the SPIR-V modules litmus's pipelines were made from (with their
//! specialization constants), the frame and material blocks and each draw's push constants as
//! litmus packs them (gpu/uniforms.rs), the meshes as the renderer uploads them, the clear, the
//! depth test and the viewport; and it expects what the CPU model expects of the device it is
//! made for (expect.rs): that driver's model image where litmus reproduces its rasterizer, the
//! spec's bounds elsewhere, a user case's golden image. docs/conformance.md, "Amber scripts".

pub(crate) mod expect;
pub mod text;

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

use ash::vk;

use crate::conform::cases::Case;
use crate::error::{Error, Result};
use crate::gpu::DeviceReport;
use crate::gpu::layout::{self as gl, FrameUniforms, MaterialUniforms, ObjectPush};
use crate::gpu::pipeline::{self, LightConfig, Variant};
use crate::gpu::{LightingFunction, uniforms};
use crate::judge::{Judge, Profile};
use crate::pixels::{Rgba8, unorm8};
use crate::scene::{self, Mesh, Prepared, Shading, Vertex};
use crate::shader_interface::{
    LOCATION_NORMAL, LOCATION_POSITION, MAX_LIGHTS, SET_FRAME, SET_MATERIAL,
};
use expect::Expected;
use text::{Field, Layout, Ty};

/// The largest image a script holds the expectation of, pixel by pixel (it says every pixel's
/// range inline: a larger one would be a script of hundreds of megabytes).
pub const MAX_PIXELS: u64 = 1 << 22;
/// The most triangles a script draws (each vertex and index is text in it).
pub const MAX_TRIANGLES: usize = 1 << 20;

/// The device a script is made for: what it can run, and how its images are judged.
#[derive(Clone, Debug)]
pub struct Target {
    /// The device's properties and limits (what decides Skip).
    pub report: DeviceReport,
    /// How its images are compared with the model's (the tolerance in each script).
    pub judge: Judge,
}

impl Target {
    /// The device `opts` chooses, looked up without making a device (its properties, limits
    /// and features are what a script is made for), judged as `judge` says.
    pub fn lookup(opts: &crate::backend::GpuOptions, judge: Judge) -> Result<Target> {
        let report = crate::backend::with_validation(|log| {
            crate::gpu::physical::chosen_report(opts.validate, &opts.device, log.clone())
        })?;
        Ok(Target { report, judge })
    }

    /// The profile the script's expectations follow (`--judge` applied).
    pub fn profile(&self) -> Profile {
        crate::judge::for_device(&self.report).judged(self.judge)
    }

    /// The smallest image side limit of the device.
    fn max_side(&self) -> (u32, &'static str) {
        let l = &self.report.limits;
        let (a, b) = (
            crate::gpu::physical::max_side(l, 0),
            crate::gpu::physical::max_side(l, 1),
        );
        if a.0 <= b.0 { a } else { b }
    }
}

/// How scripts are written.
#[derive(Clone, Debug)]
pub struct ExportOptions {
    /// The lighting function the shaders are compiled with (litmus's, a user's `--shader`, a
    /// mistake).
    pub function: Arc<LightingFunction>,
    /// The generic pipelines (`--generic-pipelines`, what the fuzzer judges) instead of the
    /// specialized ones.
    pub generic: bool,
    /// Inline the GLSL (amber compiles it with its own glslang) instead of the SPIR-V.
    pub glsl: bool,
    /// For the CTS: nothing beside the script (the CTS's amber loads no PNG).
    pub cts: bool,
    /// The framebuffer's format (B8G8R8A8 is what amber's `-i` can write out).
    pub layout: Layout,
    /// The command that made the script, for its header.
    pub command: String,
    /// Each shader's text in a script, made once for every script that has it.
    pub shaders: ShaderCache,
}

/// Shader texts by (shader name, GLSL rather than SPIR-V).
type ShaderTexts = std::collections::HashMap<(String, bool), Arc<String>>;

/// The text of each shader as scripts hold it, by its name and form (GLSL or SPIR-V).
#[derive(Clone, Debug, Default)]
pub struct ShaderCache(Arc<std::sync::Mutex<ShaderTexts>>);

impl ShaderCache {
    fn get(
        &self,
        key: (String, bool),
        make: impl FnOnce() -> Result<String>,
    ) -> Result<Arc<String>> {
        if let Some(t) = self.lock().get(&key) {
            return Ok(t.clone());
        }
        let t = Arc::new(make()?);
        self.lock().insert(key, t.clone());
        Ok(t)
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, ShaderTexts> {
        self.0.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// One case's script.
#[derive(Clone, Debug)]
pub struct Script {
    /// The case's name (`litmus.lighting.spot.cutoff_30.gouraud`).
    pub case: String,
    /// Its file's name without `.amber`, and its name in the CTS.
    pub(crate) stem: String,
    /// What it checks, in one line (the header, the CTS index).
    pub(crate) description: String,
    /// The script itself, as amber reads it.
    pub text: String,
    /// The expected image, when the script compares against it whole (EQ_BUFFER): written
    /// beside the script as `expected_file()`.
    pub(crate) expected: Option<Rgba8>,
    /// What the CTS index lists as the test's requirements (`Features.depthBounds`).
    pub(crate) requirements: Vec<String>,
}

impl Script {
    /// The file the expected image is written to, beside the script.
    pub fn expected_file(&self) -> String {
        expected_file(&self.stem)
    }
}

fn expected_file(stem: &str) -> String {
    format!("{stem}.expected.png")
}

/// Write `scripts` into `out` (which exists): each `STEM.amber` and its expected image, and
/// for the CTS (`cts`: the category) `index.txt`, the lines VK-GL-CTS reads from
/// `external/vulkancts/data/vulkan/amber/CATEGORY/`, and `mustpass.txt`, the `dEQP-VK.` names
/// they run as. Every file is written whole or not at all (a temporary name, then a rename).
pub fn write_scripts(out: &Path, scripts: &[Script], cts: Option<&str>) -> Result<()> {
    for s in scripts {
        crate::pixels::write_atomic(&out.join(format!("{}.amber", s.stem)), s.text.as_bytes())?;
        if let Some(img) = &s.expected {
            img.write_png(&out.join(s.expected_file()))?;
        }
    }
    if let Some(category) = cts {
        // No comment lines: not every CTS release's index parser skips them.
        let mut index = String::new();
        let mut names = String::new();
        for s in scripts {
            let mut fields = vec![
                quoted(&format!("{}.amber", s.stem)),
                quoted(&s.stem),
                quoted(&format!("{}: {}", s.case, s.description)),
            ];
            fields.extend(s.requirements.iter().map(|r| quoted(r)));
            let _ = writeln!(index, "{{\t{}\t}},", fields.join(",\t"));
            let _ = writeln!(names, "dEQP-VK.{category}.{}", s.stem);
        }
        crate::pixels::write_atomic(&out.join("index.txt"), index.as_bytes())?;
        crate::pixels::write_atomic(&out.join("mustpass.txt"), names.as_bytes())?;
    }
    Ok(())
}

/// A string as the CTS index quotes it (its parser takes no escapes: a quote becomes ').
fn quoted(s: &str) -> String {
    format!("\"{}\"", s.replace(['"', '\\'], "'"))
}

/// A case exported, or why the device cannot run it (as conform says Skip).
#[derive(Clone, Debug)]
pub enum Exported {
    /// The script of a case the device can run.
    Script(Box<Script>),
    /// Why the device cannot run the case.
    Skipped(String),
}

/// What `export_cases` made: the scripts, and the cases the device cannot run, with why.
#[derive(Clone, Debug, Default)]
pub struct Exports {
    /// The cases' scripts, in the selection's order.
    pub scripts: Vec<Script>,
    /// (case, why) for each case the device cannot run.
    pub skipped: Vec<(String, String)>,
}

/// The scripts of `cases` (in parallel: they are independent; in the cases' order), each named
/// by `stem`; a case the device cannot run is set aside with why. Two cases whose scripts would
/// have one name are refused.
pub fn export_cases(
    cases: &[Case],
    target: &Target,
    opts: &ExportOptions,
    probe: Option<[u32; 2]>,
    stem: &(dyn Fn(&Case) -> String + Sync),
) -> Result<Exports> {
    use rayon::prelude::*;
    let scratch = crate::files::Scratch::new("export")?;
    let results: Vec<Result<Exported>> = cases
        .par_iter()
        .map(|case| export(case, target, opts, probe, &stem(case), scratch.path()))
        .collect();
    let mut out = Exports::default();
    for (case, result) in cases.iter().zip(results) {
        match result? {
            Exported::Script(s) => {
                if let Some(other) = out.scripts.iter().find(|o| o.stem == s.stem) {
                    return Err(Error::input(format!(
                        "{} and {} would both be {}.amber: rename one of the files",
                        other.case, s.case, s.stem
                    )));
                }
                out.scripts.push(*s);
            }
            Exported::Skipped(why) => out.skipped.push((case.name.clone(), why)),
        }
    }
    Ok(out)
}

/// A CTS category as `--cts` takes it: a folder name of lowercase letters, digits and `_`.
pub fn check_category(c: &str) -> Result<()> {
    let ok = !c.is_empty()
        && c.chars()
            .all(|ch| ch.is_ascii_lowercase() || ch.is_ascii_digit() || ch == '_');
    match ok {
        true => Ok(()),
        false => Err(Error::input(format!(
            "--cts {c}: a CTS category is a folder name of lowercase letters, digits and _ (dEQP-VK.{c}.*)"
        ))),
    }
}

/// The file name (and CTS test name) of a case: its name without the first part, the dots
/// made dashes (a CTS name's dots are groups; an index names its tests flat).
pub fn stem(case: &str) -> String {
    let rest = case.split_once('.').map_or(case, |(_, r)| r);
    rest.replace('.', "-")
}

/// The script of `case` for `target`, to be written as `STEM.amber`. `worst`: the pixel that
/// differed most when the case failed (a bundle's), probed first. `scratch`: where a built-in
/// case's files are written to be read back, as a worker does.
pub fn export(
    case: &Case,
    target: &Target,
    opts: &ExportOptions,
    worst: Option<[u32; 2]>,
    stem: &str,
    scratch: &Path,
) -> Result<Exported> {
    let name = &case.name;
    // A user's case by its file, a built-in one by its name.
    let who = case
        .user
        .as_ref()
        .map_or_else(|| name.clone(), |u| u.file.display().to_string());
    let refuse = |why: String| Error::input(format!("{who}: not exported: {why}"));
    if let Some(why) = unrunnable(case, target).map_err(refuse)? {
        return Ok(Exported::Skipped(why));
    }
    let _ = std::fs::remove_dir_all(scratch.join(name));
    let scene = case.load(scratch)?;
    let prepared = scene::prepare(&scene)?;
    let _ = std::fs::remove_dir_all(scratch.join(name));
    if let Some(why) = unwritable(&prepared, target).map_err(refuse)? {
        return Ok(Exported::Skipped(why));
    }
    let (mut frame, expected, what) = expectation(case, target, &prepared)?;
    // Nothing drawn: the clear alone. amber clears through a pipeline, which needs its
    // shaders' inputs: a stand-in draw of one zero-area triangle, never run.
    let clear_only = frame.draws.is_empty();
    if clear_only {
        frame.materials.push(crate::scene::Material::default());
        frame.draws.push(scene::Draw {
            mesh: Arc::new(Mesh {
                vertices: vec![Vertex::default()],
                triangles: vec![[0, 0, 0]],
            }),
            object: 0,
            material: frame.materials.len() - 1,
            model: glam::Mat4::IDENTITY,
            normal_matrix: glam::Mat3::IDENTITY,
        });
    }
    let mut requirements = Vec::new();
    if let Some(u) = &case.user {
        requirements.extend(u.expect.requires.features.iter().cloned());
    }
    let description = match clear_only {
        true => describe(&frame).replace("1 triangles", "nothing drawn"),
        false => describe(&frame),
    };
    let stem = stem.to_string();
    let whole = expected.is_exact() && !opts.cts && opts.layout == Layout::Rgba;
    let s = ScriptText {
        case,
        frame: &frame,
        expected: &expected,
        what: &what,
        opts,
        target,
        worst,
        features: &requirements,
        stem: &stem,
        whole,
        description: &description,
        clear_only,
    };
    let text = s.write()?;
    Ok(Exported::Script(Box::new(Script {
        case: name.clone(),
        stem,
        description,
        text,
        expected: whole.then(|| expected.image.clone()),
        requirements: requirements
            .iter()
            .map(|f| format!("Features.{f}"))
            .collect(),
    })))
}

/// Why `case` is no script for `target`, before its scene is read: Err for what no script can
/// express (refused), Ok(Some) for what this device cannot run (skipped, as conform skips it).
fn unrunnable(case: &Case, target: &Target) -> std::result::Result<Option<String>, String> {
    if case.selftest.is_some() {
        return Err(
            "a self-test of litmus's runner (LITMUS_CONFORM_SELFTEST), not of a driver".into(),
        );
    }
    if case.probe.is_some() {
        return Err("a grading probe, not a case".into());
    }
    if crate::gpu::mutant::provoking_last() {
        return Err("LITMUS_MUTANT=provoking_vertex_last draws flat shading from the last vertex (VK_EXT_provoking_vertex), a pipeline state AmberScript cannot set".into());
    }
    let (max, limit) = target.max_side();
    if case.needs_image_side > max {
        return Ok(Some(format!(
            "needs an image side of {}, the device allows {max} ({limit})",
            case.needs_image_side
        )));
    }
    let report = &target.report;
    let unmet = case.user.as_ref().and_then(|u| {
        let r = &u.expect.requires;
        crate::scene::requirements::unmet(&report.features, &report.limits, &r.features, &r.limits)
    });
    Ok(unmet.map(|why| format!("{why} ({})", report.name)))
}

/// Why the prepared scene is no script for `target`: as `unrunnable`, for its image and meshes.
fn unwritable(p: &Prepared, target: &Target) -> std::result::Result<Option<String>, String> {
    let (max, limit) = target.max_side();
    let (w, h) = (p.scene.image.width, p.scene.image.height);
    if w.max(h) > max {
        return Ok(Some(format!(
            "a {w}x{h} image, the device allows {max} a side ({limit})"
        )));
    }
    if w as u64 * h as u64 > MAX_PIXELS {
        return Err(format!(
            "a {w}x{h} image: a script holds every pixel's expectation inline, at most {MAX_PIXELS} pixels"
        ));
    }
    if p.triangle_count() > MAX_TRIANGLES {
        return Err(format!(
            "{} triangles: a script holds every vertex as text, at most {MAX_TRIANGLES}",
            p.triangle_count()
        ));
    }
    Ok(None)
}

/// The frame the script draws (the scene with the coverage sentinel as its background alpha,
/// as conform renders it; a golden case's as it is), what every pixel may be, and a caption.
fn expectation(
    case: &Case,
    target: &Target,
    prepared: &Prepared,
) -> Result<(Prepared, Expected, String)> {
    let method = case
        .user
        .as_ref()
        .map_or(case.method, |u| u.expect.method());
    if let Some((u, golden)) = case
        .user
        .as_ref()
        .and_then(|u| u.expect.reference.as_ref().map(|g| (u, g)))
    {
        let path = golden.path_for(&crate::scene::expect::driver_key(target.report.driver_id));
        if !path.is_file() {
            return Err(Error::input(format!(
                "{}: not exported: no golden image for this driver: {} (bless it with `litmus conform --update-references`)",
                case.name,
                path.display()
            )));
        }
        let image = crate::conform::suite::read_reference(&path, &u.suite)?;
        let (w, h) = (prepared.scene.image.width, prepared.scene.image.height);
        if (image.width, image.height) != (w, h) {
            return Err(Error::input(format!(
                "{}: not exported: the golden image {} is {}x{}, the scene {w}x{h}",
                case.name,
                path.display(),
                image.width,
                image.height
            )));
        }
        let background = prepared.scene.image.background.map(unorm8);
        let e = expect::from_golden(&image, background, method)
            .map_err(|e| Error::input(format!("{}: not exported: {e}", case.name)))?;
        let what = format!(
            "the golden image {}, compared by {}",
            path.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            method.describe()
        );
        return Ok((prepared.clone(), e, what));
    }
    let (q, sentinel) = crate::check::with_sentinel(prepared)?;
    let profile = target.profile();
    if profile.exact {
        let (model, _, _) = crate::cpu::render_with_rules(&q, profile.rules);
        let what = format!(
            "the CPU model's image for {}, compared by {}",
            profile.describe(),
            method.describe()
        );
        Ok((q, expect::from_model(&model, sentinel, method), what))
    } else {
        let spec = crate::cpu::render_spec(&q, profile.rules);
        let what = format!(
            "the Vulkan spec's bounds around the CPU model's image, {}, compared by {}",
            profile.describe(),
            method.describe()
        );
        Ok((q, expect::from_spec(&spec, sentinel, method), what))
    }
}

/// One line saying what the case draws and how it is judged.
fn describe(p: &Prepared) -> String {
    let l = &p.scene.lighting;
    let shading = match l.shading {
        Shading::Gouraud | Shading::Phong => {
            format!(
                "{} shading, {} interpolation",
                l.shading.name(),
                l.interpolation.name()
            )
        }
        s => format!("{} shading", s.name()),
    };
    let term = match l.term {
        scene::Term::Full => String::new(),
        t => format!(", the {} term alone", t.name()),
    };
    let objects = p.scene.objects.len();
    format!(
        "{shading}{term}; {}; {objects} object{}, {} triangles; {}x{}",
        LightConfig::of(&p.scene).describe(),
        if objects == 1 { "" } else { "s" },
        p.triangle_count(),
        p.scene.image.width,
        p.scene.image.height,
    )
    .replace("0 lights []", "no lights")
}

/// Everything one script is written from.
struct ScriptText<'a> {
    case: &'a Case,
    frame: &'a Prepared,
    expected: &'a Expected,
    what: &'a str,
    opts: &'a ExportOptions,
    target: &'a Target,
    worst: Option<[u32; 2]>,
    features: &'a [String],
    stem: &'a str,
    /// Compare the framebuffer with the expected image whole (EQ_BUFFER) too.
    whole: bool,
    description: &'a str,
    /// The scene draws nothing: its one draw is a stand-in, not run.
    clear_only: bool,
}

/// A mesh's buffers in the script, by the draws' order of first use.
struct MeshData<'a> {
    mesh: &'a Arc<Mesh>,
    name: String,
    /// The first draw of it: later draws of the same mesh derive their pipeline from its.
    first_draw: usize,
}

impl ScriptText<'_> {
    fn write(&self) -> Result<String> {
        let mut s = String::new();
        self.header(&mut s);
        let variant = self.variant();
        self.shaders(&mut s, variant)?;
        let meshes = self.buffers(&mut s)?;
        self.pipelines(&mut s, variant, &meshes);
        self.runs(&mut s);
        self.expectations(&mut s);
        Ok(s)
    }

    fn variant(&self) -> Variant {
        let l = &self.frame.scene.lighting;
        let v = Variant::new(l.shading, l.interpolation, false).writing(l.term);
        if self.opts.generic {
            v
        } else {
            v.specialized(LightConfig::of(&self.frame.scene))
        }
    }

    fn header(&self, s: &mut String) {
        let (w, h) = (self.frame.scene.image.width, self.frame.scene.image.height);
        let _ = writeln!(s, "#!amber");
        let _ = writeln!(s, "# {}: {}", self.case.name, self.description);
        if let Some(u) = &self.case.user {
            // The case file's own opening comment (a fuzz finding's seed and traits, say).
            let lead: Vec<&str> = u
                .text
                .lines()
                .take_while(|l| l.starts_with('#'))
                .take(12)
                .collect();
            for l in lead {
                let _ = writeln!(s, "#   | {}", l.trim_start_matches('#').trim());
            }
        }
        let _ = writeln!(s, "# Expected: {}.", self.what);
        let _ = writeln!(
            s,
            "# Made for {} ({:?}, Vulkan {}) by litmus {}:",
            self.target.report.name,
            self.target.report.driver_id,
            self.target.report.api_version,
            env!("CARGO_PKG_VERSION")
        );
        let _ = writeln!(s, "#   {}", self.opts.command);
        let _ = writeln!(
            s,
            "# Run: amber -v 1.2 {}.amber  (exit 0: the device drew what litmus expects; the modules",
            self.stem
        );
        let _ = writeln!(
            s,
            "# are SPIR-V 1.5, so Vulkan 1.2 at least; VK_ICD_FILENAMES picks the driver)."
        );
        let _ = writeln!(
            s,
            "# litmus's pipeline: {w}x{h} R8G8B8A8_UNORM color and D32_SFLOAT depth cleared to 1.0, depth test {} with writes, no culling, counter-clockwise front faces (amber's defaults), triangle lists, one draw a RUN in litmus's order.",
            compare_op(crate::gpu::mutant::depth_compare())
        );
        if self.opts.layout == Layout::Bgra {
            let _ = writeln!(
                s,
                "# The framebuffer here is B8G8R8A8_UNORM (--bgra), so `amber -I framebuffer -i out.png` can write it; the same values."
            );
        }
        for f in self.features {
            let _ = writeln!(s, "DEVICE_FEATURE {f}");
        }
        if let Some(u) = &self.case.user
            && !u.expect.requires.limits.is_empty()
        {
            let limits: Vec<String> = u
                .expect
                .requires
                .limits
                .iter()
                .map(|(k, v)| format!("{k} >= {v}"))
                .collect();
            let _ = writeln!(
                s,
                "# Needs {} (amber cannot require a limit: a device without it fails).",
                limits.join(", ")
            );
        }
        s.push('\n');
    }

    fn shaders(&self, s: &mut String, variant: Variant) -> Result<()> {
        let base = variant.shader_name();
        for stage in ["vert", "frag"] {
            let shader = format!("{base}.{stage}");
            let glsl = self.opts.glsl;
            let block = self
                .opts
                .shaders
                .get((shader.clone(), glsl), || self.shader(&shader, glsl))?;
            s.push_str(&block);
        }
        Ok(())
    }

    /// One shader's part of a script: its GLSL (preprocessed), then its SPIR-V, or with
    /// `glsl` the GLSL alone, for amber to compile.
    fn shader(&self, shader: &str, glsl: bool) -> Result<String> {
        let f = &self.opts.function;
        let (stage, kind) = match shader.ends_with(".vert") {
            true => ("vert", "vertex"),
            false => ("frag", "fragment"),
        };
        let text = f.glsl(shader)?;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# {kind} shader: litmus's {shader}{} ({}), the GLSL preprocessed:",
            f.label(),
            f.describe()
        );
        if glsl {
            if text.contains("END") {
                return Err(Error::input(format!(
                    "{}: --glsl: the GLSL of {shader} holds the word END, where amber would end the shader; export the SPIR-V (without --glsl)",
                    self.case.name
                )));
            }
            let _ = writeln!(s, "SHADER {kind} {stage} GLSL TARGET_ENV spv1.5");
            s.push_str(text.trim_end());
            s.push_str("\nEND\n\n");
            return Ok(s);
        }
        for line in text.lines().filter(|l| !l.trim().is_empty()) {
            let _ = writeln!(s, "#   {}", line.trim_end());
        }
        let words = f.spirv(shader)?;
        let _ = writeln!(
            s,
            "# The SPIR-V litmus's pipelines are made from ({} bytes):",
            words.len() * 4
        );
        let _ = writeln!(s, "SHADER {kind} {stage} SPIRV-HEX TARGET_ENV spv1.5");
        s.push_str(&text::spirv_hex(&words));
        s.push('\n');
        Ok(s)
    }

    /// The uniform blocks, push constants, meshes, framebuffer and depth buffer.
    fn buffers(&self, s: &mut String) -> Result<Vec<MeshData<'_>>> {
        let p = self.frame;
        let (w, h) = (p.scene.image.width, p.scene.image.height);
        let frame = uniforms::frame_uniforms(p, w, h);
        let _ = writeln!(
            s,
            "# Set {SET_FRAME}: the frame block (shaders/layout.glsl FrameUniforms, std140), as litmus packs it."
        );
        let _ = writeln!(s, "BUFFER frame DATA_TYPE uint32 STD140 DATA");
        s.push_str(&text::words_block(
            bytemuck::bytes_of(&frame),
            &frame_fields(),
        ));
        s.push_str("END\n\n");
        let mut used: Vec<usize> = p.draws.iter().map(|d| d.material).collect();
        used.sort_unstable();
        used.dedup();
        for m in used {
            let u = uniforms::material_uniforms(&p.materials[m]);
            let label = p
                .scene
                .materials
                .get(m)
                .map(|(n, _)| format!("material `{n}`"))
                .unwrap_or_else(|| format!("material {m} (from an OBJ file, or the default)"));
            let _ = writeln!(
                s,
                "# Set {SET_MATERIAL}: {label} (MaterialUniforms, std140)."
            );
            let _ = writeln!(s, "BUFFER material_{m} DATA_TYPE uint32 STD140 DATA");
            s.push_str(&text::words_block(
                bytemuck::bytes_of(&u),
                &material_fields(),
            ));
            s.push_str("END\n\n");
        }
        let flat = p.scene.lighting.shading == Shading::Flat;
        let mut meshes: Vec<MeshData> = Vec::new();
        for (k, d) in p.draws.iter().enumerate() {
            let push = uniforms::object_push(d);
            let _ = writeln!(
                s,
                "# Draw {k}: object {} (push constants ObjectPush: model and normal matrices).",
                d.object
            );
            let _ = writeln!(s, "BUFFER push_{k} DATA_TYPE uint32 DATA");
            s.push_str(&text::words_block(
                bytemuck::bytes_of(&push),
                &push_fields(),
            ));
            s.push_str("END\n\n");
            if meshes.iter().any(|m| Arc::ptr_eq(m.mesh, &d.mesh)) {
                continue;
            }
            let name = format!("mesh_{}", meshes.len());
            self.mesh(s, &name, &d.mesh, flat)?;
            meshes.push(MeshData {
                mesh: &d.mesh,
                name,
                first_draw: k,
            });
        }
        let layout = self.opts.layout;
        let _ = writeln!(
            s,
            "BUFFER framebuffer FORMAT {}\nBUFFER depth FORMAT D32_SFLOAT\n# The framebuffer's bytes, copied after the draws for the byte ranges below.\nBUFFER framebuffer_bytes FORMAT {}",
            layout.unorm(),
            layout.uint()
        );
        if self.whole {
            let _ = writeln!(
                s,
                "# The expected image, beside this file.\nBUFFER expected FORMAT R8G8B8A8_UNORM FILE PNG {}",
                expected_file(self.stem)
            );
        }
        s.push('\n');
        Ok(meshes)
    }

    /// A mesh as the renderer uploads it: its vertices (position, normal) and indices, or for
    /// flat shading a list of corners carrying their triangle's face normal (geometry.rs).
    fn mesh(&self, s: &mut String, name: &str, mesh: &Mesh, flat: bool) -> Result<()> {
        let vertices: Vec<Vertex> = if flat {
            mesh.flat_corners(0..mesh.triangle_count())
        } else {
            mesh.vertices.clone()
        };
        if vertices
            .iter()
            .any(|v| !v.position.iter().chain(&v.normal).all(|x| x.is_finite()))
        {
            return Err(Error::input(format!(
                "{}: not exported: a vertex of the mesh is not a finite number",
                self.case.name
            )));
        }
        let _ = writeln!(
            s,
            "# {name}: {} vertices (position xyz, normal xyz){}.",
            vertices.len(),
            if flat {
                ", three corners a triangle with its face normal (flat shading)"
            } else {
                ""
            }
        );
        let _ = writeln!(s, "BUFFER {name}_vertices DATA_TYPE float DATA");
        for v in &vertices {
            for (k, &x) in v.position.iter().chain(&v.normal).enumerate() {
                if k > 0 {
                    s.push(' ');
                }
                text::push_float(s, x);
            }
            s.push('\n');
        }
        s.push_str("END\n");
        if !flat {
            let _ = writeln!(s, "BUFFER {name}_indices DATA_TYPE uint32 DATA");
            for t in &mesh.triangles {
                let _ = writeln!(s, "{} {} {}", t[0], t[1], t[2]);
            }
            s.push_str("END\n");
        }
        s.push('\n');
        Ok(())
    }

    fn pipelines(&self, s: &mut String, variant: Variant, meshes: &[MeshData]) {
        let p = self.frame;
        let (w, h) = (p.scene.image.width, p.scene.image.height);
        let constants: Vec<String> = variant
            .constants()
            .iter()
            .map(|(id, v)| format!(" SPECIALIZE {id} AS int32 {v}"))
            .collect();
        let constants = constants.concat();
        let _ = writeln!(
            s,
            "# One pipeline a draw ({}; specialization constants as litmus's pipeline has them); a later draw of a mesh derives from its first.",
            variant.describe()
        );
        let stride = size_of::<Vertex>();
        for (k, d) in p.draws.iter().enumerate() {
            let m = meshes
                .iter()
                .find(|m| Arc::ptr_eq(m.mesh, &d.mesh))
                .expect("every draw's mesh is written");
            if m.first_draw != k {
                let _ = writeln!(s, "DERIVE_PIPELINE draw_{k} FROM draw_{}", m.first_draw);
            } else {
                let _ = writeln!(s, "PIPELINE graphics draw_{k}");
                let _ = writeln!(s, "  ATTACH vert{constants}");
                let _ = writeln!(s, "  ATTACH frag{constants}");
                for (location, offset) in [
                    (LOCATION_POSITION, std::mem::offset_of!(Vertex, position)),
                    (LOCATION_NORMAL, std::mem::offset_of!(Vertex, normal)),
                ] {
                    let _ = writeln!(
                        s,
                        "  VERTEX_DATA {}_vertices LOCATION {location} FORMAT R32G32B32_SFLOAT OFFSET {offset} STRIDE {stride}",
                        m.name
                    );
                }
                if p.scene.lighting.shading != Shading::Flat {
                    let _ = writeln!(s, "  INDEX_DATA {}_indices", m.name);
                }
                let _ = writeln!(
                    s,
                    "  BIND BUFFER frame AS uniform DESCRIPTOR_SET {SET_FRAME} BINDING 0"
                );
                let _ = writeln!(s, "  FRAMEBUFFER_SIZE {w} {h}");
                let _ = writeln!(s, "  VIEWPORT 0 0 SIZE {w} {h} MIN_DEPTH 0.0 MAX_DEPTH 1.0");
                let _ = writeln!(s, "  BIND BUFFER framebuffer AS color LOCATION 0");
                let _ = writeln!(s, "  BIND BUFFER depth AS depth_stencil");
                let _ = writeln!(
                    s,
                    "  DEPTH\n    TEST on\n    WRITE on\n    COMPARE_OP {}\n  END",
                    compare_op(crate::gpu::mutant::depth_compare())
                );
            }
            let _ = writeln!(
                s,
                "  BIND BUFFER material_{} AS uniform DESCRIPTOR_SET {SET_MATERIAL} BINDING 0",
                d.material
            );
            let _ = writeln!(s, "  BIND BUFFER push_{k} AS push_constant");
            let _ = writeln!(s, "END");
        }
        s.push('\n');
    }

    fn runs(&self, s: &mut String) {
        let p = self.frame;
        let c = p.scene.image.background.map(unorm8);
        let _ = writeln!(
            s,
            "# The clear (the background; its alpha, {}, is what no material writes: coverage), then the draws.",
            c[3]
        );
        let _ = writeln!(s, "CLEAR_COLOR draw_0 {} {} {} {}", c[0], c[1], c[2], c[3]);
        let _ = writeln!(s, "CLEAR_DEPTH draw_0 1.0\nCLEAR draw_0");
        let flat = p.scene.lighting.shading == Shading::Flat;
        if self.clear_only {
            let _ = writeln!(s, "# No draw: the scene has nothing to draw.");
            return;
        }
        for (k, d) in p.draws.iter().enumerate() {
            let count = 3 * d.mesh.triangle_count();
            if flat {
                let _ = writeln!(
                    s,
                    "RUN draw_{k} DRAW_ARRAY AS TRIANGLE_LIST START_IDX 0 COUNT {count}"
                );
            } else {
                let _ = writeln!(
                    s,
                    "RUN draw_{k} DRAW_ARRAY AS TRIANGLE_LIST INDEXED START_IDX 0 COUNT {count}"
                );
            }
        }
        s.push('\n');
    }

    fn expectations(&self, s: &mut String) {
        let e = self.expected;
        let layout = self.opts.layout;
        let probes = expect::probes(e, self.worst);
        let _ = writeln!(
            s,
            "# The pixels that decide the case, first (TOLERANCE in amber's [0, 1] units: half a level more than the levels allowed)."
        );
        for p in &probes {
            let i = (p.y * e.image.width + p.x) as usize;
            let (lo, hi) = e.range(i);
            let mid: Vec<u8> = (0..4)
                .map(|k| ((lo[k] as u16 + hi[k] as u16) / 2) as u8)
                .collect();
            let levels = [0, 1, 2, 3].map(|k| (mid[k] - lo[k]).max(hi[k] - mid[k]));
            let _ = writeln!(s, "# {},{}: {}", p.x, p.y, p.why);
            let _ = writeln!(
                s,
                "EXPECT framebuffer IDX {} {} SIZE 1 1 EQ_RGBA {} {} {} {} TOLERANCE {}",
                p.x,
                p.y,
                mid[0],
                mid[1],
                mid[2],
                mid[3],
                text::tolerance(levels)
            );
        }
        let _ = writeln!(
            s,
            "\n# Every pixel: one color over a rectangle, else byte ranges of the framebuffer's copy ({} order; a failure's index / 4 is the pixel from the line's x).",
            match layout {
                Layout::Rgba => "R, G, B, A",
                Layout::Bgra => "B, G, R, A",
            }
        );
        let _ = writeln!(s, "COPY framebuffer TO framebuffer_bytes");
        s.push_str(&text::every_pixel(
            e,
            "framebuffer",
            "framebuffer_bytes",
            layout,
        ));
        if self.whole {
            let _ = writeln!(
                s,
                "\n# And the whole image against the expected one ({}).",
                expected_file(self.stem)
            );
            let _ = writeln!(s, "EXPECT framebuffer EQ_BUFFER expected");
        }
    }
}

/// AmberScript's name of a compare op.
fn compare_op(op: vk::CompareOp) -> &'static str {
    match op {
        vk::CompareOp::NEVER => "never",
        vk::CompareOp::LESS => "less",
        vk::CompareOp::EQUAL => "equal",
        vk::CompareOp::LESS_OR_EQUAL => "less_or_equal",
        vk::CompareOp::GREATER => "greater",
        vk::CompareOp::NOT_EQUAL => "not_equal",
        vk::CompareOp::GREATER_OR_EQUAL => "greater_or_equal",
        _ => "always",
    }
}

// The fixed state a script does not state, leaving it to amber's defaults: no culling,
// counter-clockwise front faces, triangle lists (as RUN says).
const _: () = assert!(pipeline::CULL_MODE.as_raw() == vk::CullModeFlags::NONE.as_raw());
const _: () = assert!(pipeline::FRONT_FACE.as_raw() == vk::FrontFace::COUNTER_CLOCKWISE.as_raw());
const _: () = assert!(pipeline::TOPOLOGY.as_raw() == vk::PrimitiveTopology::TRIANGLE_LIST.as_raw());

/// FrameUniforms's fields (gpu/layout.rs, asserted against the GLSL block at compile time).
fn frame_fields() -> Vec<Field> {
    use std::mem::offset_of;
    type F = FrameUniforms;
    let mut v = vec![
        Field::new("view", offset_of!(F, view), 16, Ty::F32),
        Field::new("projection", offset_of!(F, projection), 16, Ty::F32),
        Field::new("eye", offset_of!(F, eye), 4, Ty::F32),
        Field::new("viewer_axis", offset_of!(F, viewer_axis), 4, Ty::F32),
        Field::new("global_ambient", offset_of!(F, global_ambient), 4, Ty::F32),
        Field::new("config_index, pad", offset_of!(F, config_index), 4, Ty::I32),
        Field::new(
            "config[0] (lights, local viewer, two-sided, 0)",
            offset_of!(F, config),
            4,
            Ty::I32,
        ),
        Field::new("config[1]", offset_of!(F, config) + 16, 4, Ty::I32),
    ];
    for i in 0..MAX_LIGHTS {
        let base = offset_of!(F, lights) + i * size_of::<gl::Light>();
        let f = |name: &str, off: usize, words: usize, ty: Ty| {
            Field::new(format!("lights[{i}].{name}"), base + off, words, ty)
        };
        type L = gl::Light;
        v.extend([
            f("position", offset_of!(L, position), 4, Ty::F32),
            f("direction", offset_of!(L, direction), 4, Ty::F32),
            f("ambient", offset_of!(L, ambient), 4, Ty::F32),
            f("diffuse", offset_of!(L, diffuse), 4, Ty::F32),
            f("specular", offset_of!(L, specular), 4, Ty::F32),
            f("attenuation", offset_of!(L, attenuation), 4, Ty::F32),
            f(
                "spot_cos_cutoff, spot_exponent",
                offset_of!(L, spot_cos_cutoff),
                2,
                Ty::F32,
            ),
            f("kind, pad", offset_of!(L, kind), 2, Ty::I32),
        ]);
    }
    v
}

fn material_fields() -> Vec<Field> {
    use std::mem::offset_of;
    type M = MaterialUniforms;
    vec![
        Field::new("ambient", offset_of!(M, ambient), 4, Ty::F32),
        Field::new("diffuse", offset_of!(M, diffuse), 4, Ty::F32),
        Field::new("specular", offset_of!(M, specular), 4, Ty::F32),
        Field::new("emission", offset_of!(M, emission), 4, Ty::F32),
        Field::new("shininess, pad", offset_of!(M, shininess), 4, Ty::F32),
    ]
}

fn push_fields() -> Vec<Field> {
    use std::mem::offset_of;
    type P = ObjectPush;
    vec![
        Field::new("model", offset_of!(P, model), 16, Ty::F32),
        Field::new(
            "normal_matrix (mat3, columns padded)",
            offset_of!(P, normal_matrix),
            12,
            Ty::F32,
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fields tile each block: every word is in exactly one, in order.
    #[test]
    fn the_fields_cover_each_block_exactly() {
        for (fields, size) in [
            (frame_fields(), size_of::<FrameUniforms>()),
            (material_fields(), size_of::<MaterialUniforms>()),
            (push_fields(), size_of::<ObjectPush>()),
        ] {
            let mut at = 0;
            for f in &fields {
                assert_eq!(f.offset, at, "{} starts at {}", f.name, f.offset);
                at += 4 * f.words;
            }
            assert_eq!(at, size);
        }
    }

    #[test]
    fn stems_drop_the_prefix_and_dot_groups() {
        assert_eq!(
            stem("litmus.lighting.spot.cutoff_30.gouraud"),
            "lighting-spot-cutoff_30-gouraud"
        );
        assert_eq!(stem("user.case"), "case");
    }
}
