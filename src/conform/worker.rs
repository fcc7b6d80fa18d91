//! A conformance worker: a child process that keeps one Vulkan device and one renderer (so the
//! driver's compiled pipelines are reused) and runs the cases it is sent, as protocol.rs says:
//! its configuration, then one ask a line on stdin, one answer a line on stdout. A crash or a hang here costs only the
//! case in progress: the runner sees the pipe close or the timeout and starts a fresh worker.

use std::collections::HashMap;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use super::cases::Case;
use super::evaluate;
use super::protocol::{Answer, Ask, Hello, Request, WorkerConfig};
use super::{Status, Verdict, selftest, suite};
use crate::backend::GpuOptions;
use crate::backend::{Backend, Session};
use crate::check::check_with;
use crate::error::{Error, Result};
use crate::files;
use crate::gpu::{LightingFunction, RenderDesc, ValidationLog};
use crate::judge::Judge;
use crate::metrics::{self, Coverage};
use crate::pixels::{Rgba8, write_atomic, write_complete};
use crate::scene;
use crate::scene::expect::{self, Reference};
use crate::scene::requirements;

pub use super::protocol::ImageMode;

/// The files a case's image folder may hold: the images, and the caption saying what the
/// reference is (the CPU model, another device, a golden image).
pub const IMAGE_FILES: [&str; 4] = ["reference.png", "result.png", "diff.png", CAPTION_FILE];
pub(crate) const CAPTION_FILE: &str = "reference.txt";

/// Where a case's images go.
pub(crate) fn image_dir(out: &Path, case: &str) -> PathBuf {
    out.join("images").join(case)
}

pub(crate) struct Worker {
    pub(crate) session: Session,
    /// The device's limit on image sides.
    max_side: (u32, &'static str),
    log: Arc<ValidationLog>,
    /// Validation messages and leaks already charged to a case.
    charged: usize,
    out: PathBuf,
    images: ImageMode,
    scratch: crate::files::Scratch,
    judge: Judge,
    /// `--reference-device`: a second device whose images are the reference instead of the
    /// model's, judged within the spec's bounds.
    reference: Option<Session>,
    blessing: bool,
    /// The function the session was opened with, and the catalogue's mistakes that probes
    /// asked for so far (compiled once each).
    function: Arc<LightingFunction>,
    mistakes: HashMap<String, Arc<LightingFunction>>,
    /// On a failure judged against the model, judge each term's image too (`terms=` in the
    /// metric): the fuzzer tells bugs apart by it.
    diagnose_terms: bool,
    /// The looks a pool's request asks for beyond the first (`Request::rerun`, `spec`); off
    /// for a runner's cases.
    rerun: bool,
    spec_too: bool,
    /// The device's time for the last case's frame (its timestamps; the judged frame, not
    /// the second looks): the answer's `gpu_ms`.
    gpu_ms: Option<f64>,
    /// The case in progress was asked as `Ask::Timed`: its frame is drawn again for the time.
    warm_timing: bool,
}

/// `f` inside the RenderDoc capture the session was opened for (the worker's `--capture`), when
/// it is not made yet; the renderer is made before, so the capture holds the frame alone.
fn captured<T>(session: &mut Session, f: impl FnOnce(&mut Session) -> Result<T>) -> Result<T> {
    let capturing = session.capture_start();
    let out = f(session);
    if capturing {
        session.capture_finish()?;
    }
    out
}

/// The terms a failing case's images are judged by one at a time (`--diagnose-terms`): the
/// depth image, where what is drawn in front of what shows, then the equation's four in its
/// order. The first that fails is where the fuzzer says a bug shows (fuzz.rs, `bug`).
const DIAGNOSED: [crate::scene::Term; 5] = [
    crate::scene::Term::Depth,
    crate::scene::Term::Emissive,
    crate::scene::Term::Ambient,
    crate::scene::Term::Diffuse,
    crate::scene::Term::Specular,
];

/// What a worker is asked to do besides its device options.
pub struct WorkerDesc<'a> {
    /// The folder the case's images are written to.
    pub out: &'a Path,
    /// Which cases' images are written.
    pub images: ImageMode,
    /// How images are compared with the model's.
    pub judge: Judge,
    /// `--reference-device`.
    pub reference: Option<&'a GpuOptions>,
    /// The user suites whose cases it may be sent.
    pub suites: &'a [PathBuf],
    /// `--update-references`: write golden cases' images instead of judging them.
    pub blessing: bool,
    /// Where the worker's scratch folder is to be (its runner's choice); None: one of its own.
    pub scratch: Option<&'a Path>,
    /// `--diagnose-terms`: a failure's metric says which terms' images fail too.
    pub diagnose_terms: bool,
}

/// The case `name` names: one of `cases`, or a probe of one (`litmus grade`'s).
fn lookup(cases: &HashMap<String, Case>, name: &str) -> Option<Case> {
    if let Some(c) = cases.get(name) {
        return Some(c.clone());
    }
    let probe = super::probe::Probe::parse(name)?;
    Some(cases.get(&probe.base)?.probed(&probe))
}

/// A worker's life (protocol.rs): read its configuration, open the device, greet, answer each
/// ask, and at the end of the input tear the device down. What `litmus conform-worker` runs,
/// on its stdin and stdout.
pub fn serve(mut input: impl BufRead, mut output: impl Write) -> Result<()> {
    let first = read_line(&mut input, MAX_CONFIG_LINE)?
        .ok_or_else(|| Error::runtime("worker: no configuration on stdin (conform/protocol.rs)"))?;
    let config: WorkerConfig = serde_json::from_str(&first).map_err(|e| {
        Error::input(format!(
            "worker: the first line is not a worker configuration: {e}"
        ))
    })?;
    // The budget bounds the files the worker reads too (memory.rs, files.rs).
    crate::memory::set_max_memory(config.gpu.max_memory);
    let gpu = config.gpu.options()?;
    // The device under test is captured, not the reference device.
    let reference = config.reference_device.as_ref().map(|d| GpuOptions {
        device: d.clone(),
        capture: None,
        ..gpu.clone()
    });
    let desc = WorkerDesc {
        out: &config.out,
        images: config.images,
        judge: config.judge,
        reference: reference.as_ref(),
        suites: &config.suites,
        blessing: config.blessing,
        scratch: config.scratch.as_deref(),
        diagnose_terms: config.diagnose_terms,
    };
    let mut w = Worker::open(&desc, &gpu)?;
    let by_name: HashMap<String, Case> =
        super::selection::collect(desc.suites, true, desc.blessing)?
            .into_iter()
            .map(|c| (c.name.clone(), c))
            .collect();
    // The greeting tells the runner the worker is up, and on which device.
    let hello = Hello {
        device: w.device(),
        profile: w.session.profile().judged(w.judge).describe(),
        max_image_side: w.max_side.0,
    };
    send(&mut output, &hello).map_err(|e| Error::runtime(format!("worker: {e}")))?;
    while let Some(line) = read_line(&mut input, MAX_ASK_LINE)? {
        if line.trim().is_empty() {
            continue;
        }
        let start = Instant::now();
        let (case, (status, metric)) = match serde_json::from_str::<Ask>(&line) {
            Ok(ask) => {
                let id = ask.id();
                w.gpu_ms = None;
                let out = w.answer(&by_name, ask);
                if w.session.abandoned() {
                    // The case's frame never finished (a user's function that does not
                    // return): the worker ends in the case, which the runner sees as the
                    // case's crash, and the device is left to the process's end.
                    return Err(Error::runtime(
                        out.1.trim_start_matches("error: ").to_string(),
                    ));
                }
                (id, out)
            }
            Err(e) => (
                line.clone(),
                (
                    Status::Fail,
                    format!("error: a request the worker cannot read: {e}"),
                ),
            ),
        };
        let answer = Answer {
            case,
            status,
            metric,
            ms: start.elapsed().as_secs_f64() * 1e3,
            gpu_ms: w.gpu_ms.take(),
        };
        if send(&mut output, &answer).is_err() {
            break; // the runner went away
        }
    }
    w.finish()
}

/// The longest first line a worker reads: a configuration, a user's function and its includes
/// with it (each file bounded far below this by files.rs).
const MAX_CONFIG_LINE: u64 = 64 << 20;
/// The longest ask: a case name or a request (two paths and a few flags).
const MAX_ASK_LINE: u64 = 1 << 20;

/// The next line of `input` without its newline (None at the end), an error if it runs past
/// `limit` bytes: a worker's input ends somewhere, whatever is sent to it.
fn read_line(input: &mut impl BufRead, limit: u64) -> Result<Option<String>> {
    let mut bytes = Vec::new();
    let n = std::io::Read::take(&mut *input, limit + 1)
        .read_until(b'\n', &mut bytes)
        .map_err(|e| Error::runtime(format!("worker: reading stdin: {e}")))?;
    if n == 0 {
        return Ok(None);
    }
    if bytes.len() as u64 > limit {
        return Err(Error::input(format!(
            "worker: a line of its input runs past {limit} bytes (conform/protocol.rs)"
        )));
    }
    if bytes.last() == Some(&b'\n') {
        bytes.pop();
    }
    String::from_utf8(bytes)
        .map(Some)
        .map_err(|_| Error::input("worker: a line of its input is not UTF-8"))
}

/// One JSON line, flushed.
fn send(output: &mut impl Write, message: &impl serde::Serialize) -> std::io::Result<()> {
    let text = serde_json::to_string(message).expect("a message serializes");
    writeln!(output, "{text}").and_then(|_| output.flush())
}

impl Worker {
    /// The device (and the reference device) a worker judges cases on, as `desc` says.
    pub(crate) fn open(desc: &WorkerDesc, opts: &GpuOptions) -> Result<Worker> {
        let WorkerDesc {
            out,
            images,
            judge,
            reference,
            ..
        } = *desc;
        let log = Arc::new(ValidationLog::default());
        let session = Session::open(Backend::Gpu, opts, &log)?;
        let reference = match reference {
            Some(r) => Some(Session::open(Backend::Gpu, r, &log)?),
            None => None,
        };
        // The smallest side limit of the device (and of the reference device).
        let max_side = session
            .context()
            .into_iter()
            .chain(reference.as_ref().and_then(|r| r.context()))
            .flat_map(|c| [c.max_side(0), c.max_side(1)])
            .min_by_key(|(v, _)| *v)
            .expect("a GPU session");
        let scratch = match desc.scratch {
            Some(p) => crate::files::Scratch::at(p)?,
            None => crate::files::Scratch::new("conform")?,
        };
        let function = session.function().clone();
        Ok(Worker {
            function,
            mistakes: HashMap::new(),
            judge,
            reference,
            session,
            max_side,
            log,
            charged: 0,
            out: out.to_path_buf(),
            images,
            scratch,
            blessing: desc.blessing,
            diagnose_terms: desc.diagnose_terms,
            warm_timing: false,
            rerun: false,
            spec_too: false,
            gpu_ms: None,
        })
    }

    /// The device's name (with the reference device's).
    pub fn device(&self) -> String {
        match &self.reference {
            Some(r) => format!("{} against {}", self.session.device_name(), r.device_name()),
            None => self.session.device_name(),
        }
    }

    /// The device's session.
    pub fn session(&self) -> &Session {
        &self.session
    }

    /// Run one case: its status and metric (an error is the case's Fail).
    pub(crate) fn run(&mut self, case: &Case) -> (Status, String) {
        match self.run_case(case) {
            Ok(v) => v,
            Err(e) => (Status::Fail, format!("error: {e}")),
        }
    }

    /// The answer to `ask`: a case by name (of `cases`, or a probe of one), or a request.
    fn answer(&mut self, cases: &HashMap<String, Case>, ask: Ask) -> (Status, String) {
        match ask {
            Ask::Case(name) => match lookup(cases, &name) {
                None => (Status::Fail, format!("error: no case named {name}")),
                Some(case) => self.run(&case),
            },
            Ask::Timed(name) => match lookup(cases, &name) {
                None => (Status::Fail, format!("error: no case named {name}")),
                Some(case) => {
                    self.warm_timing = true;
                    let out = self.run(&case);
                    self.warm_timing = false;
                    out
                }
            },
            Ask::Function(f) => match self.switch_function(&f) {
                Ok(()) => (Status::Pass, String::new()),
                Err(e) => (Status::Fail, format!("error: {e}")),
            },
            Ask::Request(r) => self.run_request(&r),
        }
    }

    /// Draw the cases from now on with `f` (a class's next student): the previous function's
    /// NaN-reporting variant is dropped, the catalogue's mistakes (and their pipelines) kept.
    fn switch_function(&mut self, f: &crate::gpu::FunctionValue) -> Result<()> {
        let function = match f {
            crate::gpu::FunctionValue::Builtin => LightingFunction::builtin(),
            f => LightingFunction::from_value(f)?,
        };
        self.mistakes.remove(super::probe::NONFINITE);
        self.mistakes.remove(super::probe::LOOP_LIMIT);
        self.session.set_function(function.clone());
        self.function = function;
        Ok(())
    }

    /// Run a pool's request: the case file it names, read from its suite as the runner reads
    /// one, under the judge it asks for. A file the suite's rules refuse is a Skip saying why
    /// (the fuzzer's reducer tries candidates the format may refuse).
    fn run_request(&mut self, request: &Request) -> (Status, String) {
        let case = crate::files::Confine::new(&request.suite)
            .and_then(|suite| suite::user_case(&suite, &request.file, false));
        let case = match case {
            Ok(c) => c,
            Err(e) => return (Status::Skip, format!("not a case: {e}")),
        };
        let judge = std::mem::replace(&mut self.judge, request.judge);
        let wanted = self.diagnose_terms && request.terms;
        let terms = std::mem::replace(&mut self.diagnose_terms, wanted);
        (self.rerun, self.spec_too) = (request.rerun, request.spec);
        let out = self.run(&case);
        self.judge = judge;
        self.diagnose_terms = terms;
        (self.rerun, self.spec_too) = (false, false);
        out
    }

    /// Tear the device down, so its messages (leaks are reported when the device goes) are
    /// counted with those of device creation: whatever no case was charged with is an error.
    pub(crate) fn finish(self) -> Result<()> {
        let (charged, log) = (self.charged, self.log.clone());
        drop(self);
        let outside = said(&log) - charged;
        if outside > 0 {
            return Err(Error::runtime(format!(
                "the validation layer or the leak check reported {outside} message(s) outside any case (device creation or teardown; printed above)"
            )));
        }
        Ok(())
    }
}

/// What a failing case was judged on: the device's image, the reference, the coverage
/// sentinel, the spec's bounds.
struct Judged<'a> {
    gpu: &'a Rgba8,
    reference: &'a Rgba8,
    sentinel: u8,
    spec: Option<&'a crate::cpu::SpecReference>,
}

/// Validation messages and leaks so far.
fn said(log: &ValidationLog) -> usize {
    log.count() + log.leaks()
}

impl Worker {
    /// Run a case; every validation message from here until its answer, in scene loading,
    /// pipeline creation, upload or rendering, is charged to it (and fails it).
    fn run_case(&mut self, case: &Case) -> Result<(Status, String)> {
        let before = said(&self.log);
        let result = self.run_case_inner(case);
        let messages = said(&self.log) - before;
        self.charged += messages;
        let (status, metric) = result?;
        if messages > 0 {
            return Ok((
                Status::Fail,
                format!("validation: {messages} messages; {metric}"),
            ));
        }
        Ok((status, metric))
    }

    fn run_case_inner(&mut self, case: &Case) -> Result<(Status, String)> {
        if let Some(t) = case.selftest {
            selftest::on_start(t);
        }
        let max = self.max_side;
        if case.needs_image_side > max.0 {
            return Ok((
                Status::Skip,
                format!(
                    "needs an image side of {}, the device allows {} ({})",
                    case.needs_image_side, max.0, max.1
                ),
            ));
        }
        if let Some(why) = case.user.as_ref().and_then(|u| self.unmet(&u.expect)) {
            return Ok((Status::Skip, why));
        }
        crate::gpu::fault::stall_loading(&case.name);
        crate::gpu::fault::crash_case(&case.name, self.judge != Judge::Spec);
        let scene = case.load(self.scratch.path())?;
        let mut prepared = scene::prepare(&scene)?;
        let _ = std::fs::remove_dir_all(self.scratch.path().join(&case.name));
        let function = match case.probe.as_ref().and_then(|p| p.mistake.as_ref()) {
            Some(m) => self.mistake(m)?,
            None => self.function.clone(),
        };
        self.session.set_function(function);
        if let Some(p) = &case.probe {
            p.apply(&mut prepared);
        }
        let scene = prepared.scene.clone();
        if let Some(golden) = case.user.as_ref().and_then(|u| u.expect.reference.as_ref()) {
            return self.run_golden(case, golden, &prepared);
        }
        let (gpu, sentinel, reference, spec) = self.images_of(case, &prepared, &scene)?;
        let mut verdict = evaluate(case.method, &gpu, &reference, sentinel, spec.as_ref())?;
        if let Some(t) = case.selftest {
            selftest::adjust(t, &self.out, &case.name, &mut verdict);
        }
        let judged_by_model = self.reference.is_none() && case.selftest.is_none();
        if !verdict.pass && judged_by_model && (self.rerun || self.spec_too) {
            let judged = Judged {
                gpu: &gpu,
                reference: &reference,
                sentinel,
                spec: spec.as_ref(),
            };
            if let Some(flake) = self.second_looks(case, &prepared, &judged, &mut verdict)? {
                return Ok(flake);
            }
        }
        if !verdict.pass && self.diagnose_terms && judged_by_model {
            let terms = self.failing_terms(case, &prepared)?;
            verdict.metric += &format!(" terms={terms}");
        }
        if self.images == ImageMode::All || (self.images == ImageMode::Failed && !verdict.pass) {
            let caption = match &self.reference {
                Some(other) => format!("device {}", other.device_name()),
                None => "CPU model".to_string(),
            };
            let coverage = Coverage::Alpha(sentinel);
            self.keep_images(case, &reference, &gpu, &coverage, &caption)?;
        }
        Ok((
            if verdict.pass {
                Status::Pass
            } else {
                Status::Fail
            },
            verdict.metric,
        ))
    }

    /// The device's image, the reference it is judged against (another device's, or the CPU
    /// model's), the coverage sentinel, and what the spec allows around that reference when it
    /// is judged by bounds.
    fn images_of(
        &mut self,
        case: &Case,
        prepared: &crate::scene::Prepared,
        scene: &crate::scene::Scene,
    ) -> Result<(Rgba8, u8, Rgba8, Option<crate::cpu::SpecReference>)> {
        // The device's image, the reference it is judged against (another device's, or the CPU
        // model's), and what the spec allows around that reference when it is judged by bounds.
        let desc = RenderDesc::single(scene);
        Ok(match self.reference.as_mut() {
            Some(other) => {
                let (q, sentinel) = crate::check::with_sentinel(prepared)?;
                let bits = self.session.profile().rules.subpixel_bits;
                let bits = bits.min(other.profile().rules.subpixel_bits);
                self.session.renderer(prepared, &desc)?;
                let gpu = captured(&mut self.session, |s| {
                    s.current_renderer().expect("just made").render(&q)
                })?
                .image;
                let image = other.renderer(prepared, &desc)?.render(&q)?.image;
                let spec = crate::check::spec_around(&q, &image, bits);
                (gpu, sentinel, image, Some(spec))
            }
            None => {
                self.session.renderer(prepared, &desc)?;
                let judge = self.judge;
                let checked = captured(&mut self.session, |s| {
                    check_with(s.current_renderer().expect("just made"), prepared, judge)
                })?;
                let reference = case
                    .selftest
                    .and_then(|t| selftest::reference(t, prepared))
                    .unwrap_or(checked.cpu);
                // Self-tests bring their own reference and are judged exactly against it.
                let spec = checked.spec.filter(|_| case.selftest.is_none());
                self.gpu_ms = checked.gpu_times.map(|t| t.render_ns / 1e6);
                if self.warm_timing && self.gpu_ms.is_some() {
                    let (q, _) = crate::check::with_sentinel(prepared)?;
                    let again = self.session.current_renderer().expect("made").render(&q)?;
                    self.gpu_ms = again.gpu.map(|t| t.render_ns / 1e6);
                }
                let mut gpu = checked.gpu;
                if crate::gpu::fault::flaky_once(&case.name) {
                    gpu.pixels[3] ^= 0x80;
                }
                (gpu, checked.sentinel, reference, spec)
            }
        })
    }

    /// The second looks a pool asks for at a failure, on this device image and this model
    /// image (the same case rendered again would make them again): rendered once more (a pass
    /// is a Flake, returned), and judged by the spec's bounds (said in the metric).
    fn second_looks(
        &mut self,
        case: &Case,
        prepared: &crate::scene::Prepared,
        judged: &Judged,
        verdict: &mut Verdict,
    ) -> Result<Option<(Status, String)>> {
        let (q, _) = crate::check::with_sentinel(prepared)?;
        if self.rerun {
            let again = self.session.current_renderer().expect("made").render(&q)?;
            let v = evaluate(
                case.method,
                &again.image,
                judged.reference,
                judged.sentinel,
                judged.spec,
            )?;
            if v.pass {
                return Ok(Some((
                    Status::Flake,
                    format!("{} rerun: {}", verdict.metric, v.metric),
                )));
            }
            verdict.metric += " rerun=fail";
        }
        if self.spec_too && judged.spec.is_none() {
            let profile = self.session.profile().judged(Judge::Spec);
            let bounds = crate::cpu::render_spec(&q, profile.rules);
            let v = evaluate(
                case.method,
                judged.gpu,
                &bounds.image,
                judged.sentinel,
                Some(&bounds),
            )?;
            verdict.metric += if v.pass {
                " within_spec=yes"
            } else {
                " within_spec=no"
            };
        }
        Ok(None)
    }

    /// The terms whose images alone fail as the case's failed ("diffuse+specular", "none"):
    /// each judged against the model's image of the same term, by the case's compare.
    fn failing_terms(&mut self, case: &Case, prepared: &scene::Prepared) -> Result<String> {
        let mut failing = Vec::new();
        for term in DIAGNOSED {
            let mut p = prepared.clone();
            p.scene.lighting.term = term;
            let desc = RenderDesc::single(&p.scene);
            let renderer = self.session.renderer(&p, &desc)?;
            let c = check_with(renderer, &p, self.judge)?;
            let v = evaluate(case.method, &c.gpu, &c.cpu, c.sentinel, c.spec.as_ref())?;
            if !v.pass {
                failing.push(term.name());
            }
        }
        Ok(if failing.is_empty() {
            "none".to_string()
        } else {
            failing.join("+")
        })
    }

    /// The catalogue's mistake `name`, compiled the first time a probe asks for it.
    fn mistake(&mut self, name: &str) -> Result<Arc<LightingFunction>> {
        if let Some(f) = self.mistakes.get(name) {
            return Ok(f.clone());
        }
        let f = if name == super::probe::LITMUS {
            LightingFunction::builtin()
        } else if name == super::probe::LOOP_LIMIT {
            self.function.reporting_loop_limit().ok_or_else(|| {
                Error::input(format!(
                    "@{name}: shows where a user's function's loop ran into lavapipe's limit; this run draws litmus's or a mistake's"
                ))
            })?
        } else if name == super::probe::NONFINITE {
            self.function.reporting_nonfinite().ok_or_else(|| {
                Error::input(format!(
                    "@{name}: shows where a user's function is not finite; this run draws litmus's or a mistake's"
                ))
            })?
        } else {
            LightingFunction::mistake(name)?
        };
        self.mistakes.insert(name.to_string(), f.clone());
        Ok(f)
    }

    /// Why the device (and the reference device) cannot run a case expecting `e`, if so.
    fn unmet(&self, e: &crate::scene::expect::Expect) -> Option<String> {
        let r = &e.requires;
        let sessions = std::iter::once(&self.session).chain(self.reference.as_ref());
        sessions.filter_map(|s| s.context()).find_map(|c| {
            let report = &c.report;
            let why = requirements::unmet(&report.features, &report.limits, &r.features, &r.limits);
            why.map(|w| format!("{w} ({})", report.name))
        })
    }

    /// A case judged against its golden image (or, blessing, whose image becomes it).
    fn run_golden(
        &mut self,
        case: &Case,
        golden: &Reference,
        prepared: &scene::Prepared,
    ) -> Result<(Status, String)> {
        let image = self.session.render(prepared)?.image;
        let path = match self.session.context() {
            Some(c) => golden.path_for(&expect::driver_key(c.report.driver_id)),
            None => golden.path.clone(),
        };
        let shown = path.display();
        let suite = &case.user.as_ref().expect("a golden case is a user's").suite;
        if self.blessing {
            let bytes = suite::encode_reference(&image, &path)?;
            let unchanged = files::read_named(&path, files::Kind::Image, Some(suite))
                .is_ok_and(|old| old == bytes);
            if unchanged {
                return Ok((Status::Pass, format!("reference unchanged: {shown}")));
            }
            // Inside the suite, its folders made there, never through a link.
            let target = files::write_target(&path, suite)?;
            write_atomic(&target, &bytes)?;
            return Ok((Status::Pass, format!("reference written: {shown}")));
        }
        if !path.is_file() {
            return Ok((
                Status::Fail,
                format!(
                    "no golden image for this driver: {shown} (bless it on this driver with --update-references)"
                ),
            ));
        }
        let reference = suite::read_reference(&path, suite)?;
        if (reference.width, reference.height) != (image.width, image.height) {
            return Ok((
                Status::Fail,
                format!(
                    "reference={shown} is {}x{}, the result {}x{} (bless it again with --update-references)",
                    reference.width, reference.height, image.width, image.height
                ),
            ));
        }
        let background = prepared.scene.image.background.map(crate::pixels::unorm8);
        let verdict = super::evaluate_image(golden.method, &image, &reference, background)?;
        if self.images == ImageMode::All || (self.images == ImageMode::Failed && !verdict.pass) {
            let coverage = Coverage::Background(background);
            let caption = format!("golden image {shown}");
            self.keep_images(case, &reference, &image, &coverage, &caption)?;
        }
        let status = if verdict.pass {
            Status::Pass
        } else {
            Status::Fail
        };
        Ok((status, format!("reference={shown} {}", verdict.metric)))
    }

    /// A case's reference, result and difference images, and what the reference is.
    fn keep_images(
        &self,
        case: &Case,
        reference: &crate::pixels::Rgba8,
        result: &crate::pixels::Rgba8,
        coverage: &Coverage,
        caption: &str,
    ) -> Result<()> {
        let dir = image_dir(&self.out, &case.name);
        std::fs::create_dir_all(&dir)
            .map_err(|e| Error::runtime(format!("{}: {e}", dir.display())))?;
        // Complete or absent after a kill, but not synced: a failing run keeps hundreds of
        // them (a grade's failing probes: 4 syncs each were most of its time on ext4), and
        // results.csv, which is synced, is the run's record.
        let keep = |name: &str, image: &crate::pixels::Rgba8| {
            write_complete(&dir.join(name), &image.encode_png()?)
        };
        keep("reference.png", reference)?;
        keep("result.png", result)?;
        keep("diff.png", &metrics::heatmap(result, reference, coverage)?)?;
        write_complete(&dir.join(CAPTION_FILE), caption.as_bytes())
    }
}
