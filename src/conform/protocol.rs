//! How a conformance runner and its workers speak, in types. A worker is a child process that
//! keeps one Vulkan device and one renderer and judges the cases it is sent (worker.rs); a crash
//! or a hang there costs only the case in progress. The runner (runner.rs, and the pool that
//! keeps workers between runs, pool.rs) starts a [`WorkerProgram`] as `PROGRAM conform-worker`
//! and speaks JSON lines over its stdin and stdout:
//!
//! 1. the runner sends one [`WorkerConfig`]: everything the worker needs (its folders, the
//!    judge, the device options with the lighting function as a value), sent once;
//! 2. the worker answers one [`Hello`] (the device it opened) or exits 1 saying why on stderr;
//! 3. then one [`Ask`] a line (a case by name, or a case file under a [`Request`]'s judge),
//!    each answered by one [`Answer`];
//! 4. the end of its input ends the worker: it tears its device down and exits 0, or 1 when
//!    the validation layer or the leak check spoke outside any case.
//!
//! The worker's side is one library function, [`crate::conform::worker::serve`]; `litmus
//! conform-worker` calls it. A program of one's own that runs conformance cases on workers
//! starts the litmus binary as its workers ([`WorkerProgram::default`]), never itself.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::Status;
use crate::backend::GpuOptions;
use crate::error::{Error, Result};
use crate::gpu::pipeline_cache::CacheAt;
use crate::gpu::{DeviceChoice, FunctionValue, LightingFunction};
use crate::judge::Judge;

/// The first line a worker reads: what it is to do, all of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorkerConfig {
    /// The run's output folder (a case's images go to `images/CASE/` in it).
    pub out: PathBuf,
    /// The worker's scratch folder (its runner's choice, removed by it); None: one of its own.
    pub scratch: Option<PathBuf>,
    /// Which images it keeps.
    pub images: ImageMode,
    /// How it judges (exact profile, the spec's bounds).
    pub judge: Judge,
    /// The device under test, as the runner's process would open it.
    pub gpu: GpuConfig,
    /// A second device whose images are the reference instead of the model's.
    pub reference_device: Option<DeviceChoice>,
    /// The user suites whose cases it may be sent by name.
    pub suites: Vec<PathBuf>,
    /// `--update-references`: write golden cases' images instead of judging them.
    pub blessing: bool,
    /// A failure's metric names which terms' images fail too (the fuzzer's signatures).
    pub diagnose_terms: bool,
}

/// Device options as a value: [`GpuOptions`] with the lighting function sent as what it is
/// made of (compiled once by each worker).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GpuConfig {
    /// Whether the Khronos validation layer watches (any message fails the case).
    pub validate: bool,
    /// Which Vulkan device.
    pub device: DeviceChoice,
    /// The device memory a worker may allocate (`--max-memory`).
    pub max_memory: Option<u64>,
    /// One pipeline with the lighting switches as uniforms instead of a variant per scene.
    pub generic_pipelines: bool,
    /// Where the pipeline cache is kept, if anywhere.
    pub pipeline_cache: Option<CacheAt>,
    /// A RenderDoc capture of the first frame (of the device under test), into this file.
    pub capture: Option<PathBuf>,
    /// The lighting function the shaders call.
    pub function: FunctionValue,
}

impl GpuConfig {
    /// `o` as a value.
    pub fn of(o: &GpuOptions) -> GpuConfig {
        GpuConfig {
            validate: o.validate,
            device: o.device.clone(),
            max_memory: o.max_memory,
            generic_pipelines: o.generic_pipelines,
            pipeline_cache: o.pipeline_cache.clone(),
            capture: o.capture.clone(),
            function: match &o.function {
                Some(f) => f.value(),
                None => FunctionValue::Builtin,
            },
        }
    }

    /// The options again, the function compiled (a user's file's errors are input errors).
    pub fn options(&self) -> Result<GpuOptions> {
        let function = match &self.function {
            FunctionValue::Builtin => None,
            f => Some(LightingFunction::from_value(f)?),
        };
        Ok(GpuOptions {
            validate: self.validate,
            device: self.device.clone(),
            max_memory: self.max_memory,
            generic_pipelines: self.generic_pipelines,
            pipeline_cache: self.pipeline_cache.clone(),
            capture: self.capture.clone(),
            function,
        })
    }
}

/// A worker's first answer: it is up, on this device.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Hello {
    /// The device's name (with the reference device's: "A against B").
    pub device: String,
    /// How it judges, in words (the profile of the device and the judge).
    pub(crate) profile: String,
    /// The largest image side the device (and the reference device) takes.
    pub(crate) max_image_side: u32,
}

/// One thing a worker is asked.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Ask {
    /// A case of the built-in suite or of the config's suites, or a probe of one (`litmus
    /// grade`'s), by name.
    Case(String),
    /// A case by name, its frame's device time (`Answer::gpu_ms`) measured on the frame drawn
    /// a second time: a pipeline's first frame holds the driver's own compile (llvmpipe's,
    /// 10-17 ms), which hides what the function costs. `litmus grade`'s cost.
    Timed(String),
    /// The lighting function the cases asked after it are drawn with (a class's next
    /// student, on the workers the class keeps): compiled by the worker, answered Pass, or
    /// Fail saying why.
    Function(FunctionValue),
    /// A case file of any suite, judged as the request says (the fuzzer's).
    Request(Request),
}

impl Ask {
    /// What the answer names: the case's name, or the request's file.
    pub fn id(&self) -> String {
        match self {
            Ask::Case(name) | Ask::Timed(name) => name.clone(),
            Ask::Function(_) => "function".to_string(),
            Ask::Request(r) => r.file.display().to_string(),
        }
    }
}

/// A case file of any suite for a pool's worker: the file, the suite folder its files must
/// stay inside (and which names it: `user.PATH`), the judge, and the looks wanted.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Request {
    /// The scene file to judge.
    pub file: PathBuf,
    pub(crate) suite: PathBuf,
    /// How its image is judged.
    pub judge: Judge,
    /// Name the terms whose images fail too (`terms=`, with a worker configured with
    /// `diagnose_terms`): five more renders a failure. A batch's first look and a reduction's
    /// tries need them (the signature names a term).
    pub terms: bool,
    /// A failing image is rendered once more on the device and judged against the same model
    /// image: a pass answers Flake, a failure ends the metric `rerun=fail`. A failure of any
    /// other kind (a crash, a hang, a validation message) has no `rerun=` and is the asker's
    /// to run again.
    #[serde(default)]
    pub rerun: bool,
    /// An image failing an exact judge is judged by the spec's bounds too, the same device
    /// image against the model's bounds: the metric ends `within_spec=yes` or `=no` (a model
    /// gap or a finding, for the fuzzer, without rendering the case again).
    #[serde(default)]
    pub(crate) spec: bool,
}

/// One case's answer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Answer {
    /// The [`Ask::id`] it answers.
    pub case: String,
    /// Pass, Fail or Skip: a worker never reports the runner's statuses (Crash, Timeout, ...).
    pub status: Status,
    /// The failure's measure in one line (`max_diff 3 at (12, 40)`), empty on a pass.
    pub metric: String,
    pub(crate) ms: f64,
    /// The device's own time for the case's frame (its timestamps), where it has them: what a
    /// user's function costs without the process, the readback and the model around it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) gpu_ms: Option<f64>,
}

/// Which images a run keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ImageMode {
    /// Write the images of failed cases only.
    Failed,
    /// Write every case's images.
    All,
    /// Write no images.
    None,
}

impl ImageMode {
    /// The mode's name, as `--images` takes it.
    pub fn name(self) -> &'static str {
        match self {
            ImageMode::Failed => "failed",
            ImageMode::All => "all",
            ImageMode::None => "none",
        }
    }

    /// The mode of `--images` NAME (`failed`, `all`, `none`).
    pub fn parse(s: &str) -> Option<ImageMode> {
        [ImageMode::Failed, ImageMode::All, ImageMode::None]
            .into_iter()
            .find(|m| m.name() == s)
    }
}

/// The program a runner starts as its workers (`PROGRAM conform-worker`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WorkerProgram {
    /// None: the litmus binary, found as [`WorkerProgram::path`] says.
    pub path: Option<PathBuf>,
}

impl WorkerProgram {
    /// These workers.
    pub fn at(path: &Path) -> WorkerProgram {
        WorkerProgram {
            path: Some(path.to_path_buf()),
        }
    }

    /// The program to start: the one named, else this process when it is the litmus binary,
    /// else a `litmus` beside this program or one folder up (cargo puts examples in
    /// `target/*/examples/`), else the first `litmus` on PATH. A program that uses the library
    /// is never started as a worker.
    pub fn path(&self) -> Result<PathBuf> {
        if let Some(p) = &self.path {
            return Ok(p.clone());
        }
        let exe = std::env::current_exe().ok();
        if let Some(e) = exe
            .as_ref()
            .filter(|e| e.file_stem().is_some_and(|s| s == "litmus"))
        {
            return Ok(e.clone());
        }
        let beside = exe
            .iter()
            .flat_map(|e| e.ancestors().skip(1).take(2))
            .map(|d| d.join("litmus"));
        let on_path = std::env::var_os("PATH")
            .map(|p| {
                std::env::split_paths(&p)
                    .map(|d| d.join("litmus"))
                    .collect::<Vec<_>>()
            })
            .unwrap_or_default();
        beside
            .chain(on_path)
            .find(|p| p.is_file())
            .ok_or_else(|| {
                Error::runtime(
                    "no litmus program to start as a conformance worker: build it (cargo build --features cli) and put it on PATH, or name it (WorkerProgram::at)",
                )
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_message_reads_back_as_it_was_sent() {
        let config = WorkerConfig {
            out: "out".into(),
            scratch: Some("s/worker-1".into()),
            images: ImageMode::Failed,
            judge: Judge::Exact,
            gpu: GpuConfig {
                validate: true,
                device: DeviceChoice::Name("llvmpipe".into()),
                max_memory: Some(1 << 30),
                generic_pipelines: true,
                pipeline_cache: Some(CacheAt::Dir("cache".into())),
                capture: None,
                function: FunctionValue::User {
                    path: "/home/s/student.glsl".into(),
                    text: "vec4 light_and_material(vec3 p, vec3 n, vec3 v) { return vec4(1); }"
                        .into(),
                    included: [("/home/s/h.glsl".to_string(), "// h".to_string())].into(),
                },
            },
            reference_device: Some(DeviceChoice::Index(1)),
            suites: vec!["suite".into()],
            blessing: false,
            diagnose_terms: true,
        };
        let line = serde_json::to_string(&config).unwrap();
        assert!(!line.contains('\n'));
        assert_eq!(serde_json::from_str::<WorkerConfig>(&line).unwrap(), config);
        let ask = Ask::Request(Request {
            file: "suite/a.toml".into(),
            suite: "suite".into(),
            judge: Judge::Spec,
            terms: true,
            rerun: false,
            spec: true,
        });
        let line = serde_json::to_string(&ask).unwrap();
        assert_eq!(serde_json::from_str::<Ask>(&line).unwrap(), ask);
        assert_eq!(ask.id(), "suite/a.toml");
        let case = serde_json::to_string(&Ask::Case("litmus.raster.fan.n_8".into())).unwrap();
        assert_eq!(case, r#"{"case":"litmus.raster.fan.n_8"}"#);
    }

    #[test]
    fn a_named_program_is_the_one_started() {
        let p = WorkerProgram::at(Path::new("/opt/litmus/bin/litmus"));
        assert_eq!(p.path().unwrap(), Path::new("/opt/litmus/bin/litmus"));
    }
}
