//! `litmus grade FILE.glsl`: a user's lighting function run against the model, term by term,
//! and the mistake named.
//!
//! The function replaces shaders/lighting.glsl (gpu/function.rs). Its terms are isolated by
//! input, not by its cooperation: each part of a term (parts.rs) is a kind of probe
//! (conform/probe.rs) that zeroes every input but that term's, made of the built-in lighting
//! cases (or a suite's), in each lit shading mode. The probes run as conformance cases in the
//! runner's worker processes (a crash or an endless loop costs a case, not the grade), judged
//! against the CPU model with the device's profile. A failing term's pixels are compared with
//! those of every catalogued mistake that touches it (diagnose.rs); the one that reproduces
//! them is named, none if none does.
//!
//! ```no_run
//! use litmus::grade::{self, GradeOptions, Verdict};
//!
//! let scratch = tempfile_dir(); // a folder for the probes' scene files
//! let g = grade::run(&GradeOptions::new("examples/grade/first.glsl", &scratch))?;
//! for t in g.terms.iter().filter(|t| t.verdict == Verdict::Fail) {
//!     println!("{} fails", t.term);
//! }
//! for d in &g.diagnosis {
//!     println!("{}: {}", d.term, d.mistake.unwrap_or("no catalogued mistake reproduces it"));
//! }
//! # fn tempfile_dir() -> std::path::PathBuf { std::env::temp_dir() }
//! # Ok::<(), litmus::Error>(())
//! ```

mod assignment;
pub mod autograder;
pub mod class;
mod diagnose;
mod parts;
mod pictures;
mod report;

pub use assignment::{Assignment, Credit, Feedback, Score, TermScore, Visibility, points};
pub use parts::{PARTS, SUM, TERMS, all_parts};
pub use pictures::pictures;
pub use report::{catalogue, html, json, table};

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::check::coverage_sentinel;
use crate::conform::cases::Case;
use crate::conform::pool::{Ask, Pool};
use crate::conform::worker::{ImageMode, image_dir};
use crate::conform::{Status, suite};
use crate::error::{Error, Result};
use crate::gpu::LightingFunction;
use crate::judge::Judge;
use crate::pixels::Rgba8;
use parts::Planned;

/// A channel difference the grade forgives: the built-in suite's (the rounding of the same
/// arithmetic written another way).
pub const TOLERANCE: u8 = 2;

/// What `litmus grade` is asked.
pub struct GradeOptions {
    /// The user's GLSL file.
    pub file: PathBuf,
    /// `--suite DIR`: its cases are the base cases instead of the built-in lighting cases.
    pub suites: Vec<PathBuf>,
    /// Worker processes run at once.
    pub jobs: usize,
    /// Per probe: a function that takes longer is taken for one that never returns.
    pub timeout: Duration,
    /// The program the workers are (the litmus binary by default).
    pub program: crate::conform::protocol::WorkerProgram,
    /// The device the workers open (`--driver-file` is in the environment); its lighting
    /// function is the file's, compiled here and sent to them.
    pub gpu: crate::backend::GpuOptions,
    /// How the function's images are compared with the model's.
    pub judge: Judge,
    /// Where the runs' outputs go (made here, removed by the caller).
    pub scratch: PathBuf,
    /// No progress line.
    pub quiet: bool,
    /// The whole grade's limit (an assignment's `time_limit`): no stage of probes starts past
    /// it, and each probe's timeout is cut to it; the terms not run earn nothing.
    pub time_limit: Option<Duration>,
    /// Only these terms (an assignment's), and the parts their probes are judged through; the
    /// other terms are not probed and not in the grade. None: every term.
    pub terms: Option<Vec<&'static str>>,
}

impl GradeOptions {
    /// `litmus grade FILE`'s defaults: the built-in lighting cases on the first device, a worker
    /// a core, 10 s a probe, the device's own judge; the probes' scene files go to `scratch`
    /// (a folder the caller owns and removes).
    pub fn new(file: impl Into<PathBuf>, scratch: impl Into<PathBuf>) -> GradeOptions {
        GradeOptions {
            file: file.into(),
            suites: Vec::new(),
            jobs: std::thread::available_parallelism().map_or(2, |n| n.get()),
            timeout: Duration::from_secs(10),
            program: Default::default(),
            gpu: Default::default(),
            judge: Judge::default(),
            scratch: scratch.into(),
            quiet: false,
            time_limit: None,
            terms: None,
        }
    }
}

/// A pixel of a probe: where, and the user's and the model's values.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Pixel {
    /// The probe's base case and part.
    pub case: String,
    pub(crate) probe: String,
    pub(crate) x: u32,
    pub(crate) y: u32,
    pub(crate) yours: [u8; 4],
    /// The model's pixel.
    pub model: [u8; 4],
    /// Largest channel difference (255 when only one covers the pixel).
    pub(crate) diff: u8,
    /// The model's equation at that pixel, one line per quantity.
    pub(crate) model_terms: Vec<String>,
}

/// How a part or a term came out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Every probe agrees.
    Pass,
    /// A probe differs.
    Fail,
    /// Every probe set aside: a term it depends on fails.
    NotJudged,
    /// No base case has what it probes (a suite without spot lights).
    Untested,
    /// Its probes did not run: the grade stopped first (a function that never returns).
    NotRun,
}

impl Verdict {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Verdict::Pass => "pass",
            Verdict::Fail => "fail",
            Verdict::NotJudged => "not_judged",
            Verdict::Untested => "untested",
            Verdict::NotRun => "not_run",
        }
    }
}

/// One part's result.
#[derive(Clone, Debug)]
pub struct PartResult {
    pub(crate) part: &'static str,
    /// Pass or Fail.
    pub verdict: Verdict,
    /// Probes run.
    pub probes: usize,
    pub(crate) failing_probes: usize,
    /// Probes not judged because a term they depend on fails.
    pub(crate) set_aside: usize,
    pub(crate) failing_pixels: u64,
}

/// One term's result.
#[derive(Clone, Debug)]
pub struct TermResult {
    /// The term's name (`ambient`, `diffuse`, ...).
    pub term: &'static str,
    /// Pass or Fail.
    pub verdict: Verdict,
    pub(crate) parts: Vec<PartResult>,
    /// The terms whose failure set some of its probes aside.
    pub(crate) set_aside_by: Vec<&'static str>,
    pub(crate) worst: Option<Pixel>,
    /// The probe holding the worst pixel (images for the HTML report).
    pub(crate) worst_probe: Option<String>,
}

impl TermResult {
    pub(crate) fn probes(&self) -> usize {
        self.parts.iter().map(|p| p.probes).sum()
    }
    pub(crate) fn failing_probes(&self) -> usize {
        self.parts.iter().map(|p| p.failing_probes).sum()
    }
    pub(crate) fn failing_pixels(&self) -> u64 {
        self.parts.iter().map(|p| p.failing_pixels).sum()
    }
}

/// A failing term's diagnosis.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Diagnosis {
    /// The term the mistake is in.
    pub term: &'static str,
    /// The catalogued mistake that reproduces the failing pixels; None: none does.
    pub mistake: Option<&'static str>,
    pub(crate) summary: Option<&'static str>,
    /// Of the pixels where yours or the mistake's differ from the model, the share where
    /// yours equals the mistake's within the tolerance.
    pub(crate) reproduced: f64,
    /// The catalogue entry closest when none reproduces the pixels, and its share.
    pub(crate) closest: Option<(&'static str, f64)>,
    /// Others that reproduce them as well.
    pub(crate) also: Vec<&'static str>,
    pub(crate) candidates: usize,
    /// The probes the share was measured on (a sample of the term's, its worst one first).
    pub probes: usize,
    /// The channels (`red`, `green`, `blue`, `alpha`) the failing pixels differ in.
    pub channels: Vec<&'static str>,
    /// The pixels of the worst probe where the function returned a NaN and an infinity, when
    /// it returned either (no catalogued mistake is tried then).
    pub nonfinite: Option<(u64, u64)>,
}

/// The whole grade.
pub struct Grade {
    /// The graded file.
    pub file: PathBuf,
    /// The device's name.
    pub device: String,
    pub(crate) profile: String,
    /// Probes run.
    pub probes: usize,
    /// Wall time.
    pub seconds: f64,
    /// Each term's verdict.
    pub terms: Vec<TermResult>,
    /// The catalogued mistakes that reproduce the failing probes.
    pub diagnosis: Vec<Diagnosis>,
    /// Probes that did not finish (crash, timeout), with the status and metric.
    pub broken: Vec<(String, Status, String)>,
    /// The run folders holding the probes' images (the user's first).
    pub(crate) runs: Vec<PathBuf>,
    /// Why the grade stopped before every probe ran, when it did (the time limit).
    pub stopped: Option<String>,
    /// Why a failing term's mistake may have gone unnamed: the time limit ended the diagnosis
    /// (the catalogue's probes not drawn), when it did. The points stand.
    pub undiagnosed: Option<String>,
    /// What the function costs against litmus's own on the same probes.
    pub cost: Option<Cost>,
}

/// A function's cost: the workers' time for a probe of each part with it, and with litmus's
/// own function (the same probes, the same pipelines).
#[derive(Clone, Debug, PartialEq)]
pub struct Cost {
    /// The probes timed.
    pub probes: usize,
    /// Their seconds with the user's function.
    pub seconds: f64,
    /// Their seconds with litmus's.
    pub litmus_seconds: f64,
    /// The seconds are the device's own (its timestamps: the frames alone); else the workers'
    /// wall time, in which the process, readback and the model's image hide a slow function.
    pub timestamps: bool,
    /// The probe the function took longest on, and its seconds.
    pub slowest: (String, f64),
    /// The probe litmus's own function took longest on, and its seconds.
    pub litmus_slowest: (String, f64),
    /// The driver ends every loop after 65,535 iterations (lavapipe) and the function loops:
    /// a loop that never ends returns there, slowly.
    pub loop_cap: bool,
    /// With `loop_cap` and a slow function: its slow probes drawn again with every loop
    /// counted (`PROBE@loop_limit`), each with its pixels where a loop ran into the limit.
    pub limited: Option<Vec<(String, u64)>>,
}

/// A function this many times slower than litmus's own on the same probes is flagged.
pub const SLOW: f64 = 10.0;

impl Cost {
    /// The function's slowest probe over litmus's slowest.
    pub fn ratio(&self) -> f64 {
        self.slowest.1 / self.litmus_slowest.1.max(1e-6)
    }

    /// Past `SLOW`.
    pub fn slow(&self) -> bool {
        self.ratio() > SLOW
    }

    /// The function's loops turned 65,534 times in all, where lavapipe ends them, on a probe
    /// counted (`loop_limit::LIMIT`):
    /// on another driver it would not return (or, a finite loop that long, return another
    /// value). The grade stops, as a timeout.
    pub fn capped(&self) -> bool {
        self.limited
            .as_ref()
            .is_some_and(|l| l.iter().any(|(_, px)| *px > 0))
    }

    /// One line for the table: the ratio, and lavapipe's loop cap where it may have hidden an
    /// endless loop.
    pub fn text(&self) -> String {
        let mut s = format!(
            "cost: light_and_material's slowest probe took {:.1}x litmus's own function's slowest ({:.2} ms on {}, against {:.2} ms; {:.1}x over all {} probes timed, by {})",
            self.ratio(),
            self.slowest.1 * 1e3,
            self.slowest.0,
            self.litmus_slowest.1 * 1e3,
            self.seconds / self.litmus_seconds.max(1e-6),
            self.probes,
            match self.timestamps {
                true => "the device's timestamps",
                false => "the workers' wall time",
            }
        );
        if self.slow() {
            s += &format!(": flagged, past {SLOW}x");
            match &self.limited {
                Some(l) if self.capped() => {
                    s += &format!(
                        "; a loop ran into this driver's limit (lavapipe ends every loop after 65,535 turns; counted on {}, reached at {}): on another driver it would not return, so the grade stops there, as a timeout",
                        crate::progress::count(l.len(), "probe"),
                        crate::progress::count(l.iter().map(|(_, px)| *px as usize).sum(), "pixel")
                    )
                }
                Some(l) => {
                    s += &format!(
                        "; its loops end before this driver's limit of 65,535 turns (counted on {})",
                        crate::progress::count(l.len(), "probe")
                    )
                }
                None if self.loop_cap => {
                    s += "; this driver (lavapipe) ends every loop after 65,535 iterations, so a loop that never ends returns here, slowly: on another driver it would not return at all"
                }
                None => {}
            }
        }
        s
    }
}

impl Grade {
    /// What a student is shown with an assignment's `feedback = "verdicts"`: the verdicts,
    /// without the worst pixels and the mistakes named.
    pub fn verdicts_only(&mut self) {
        self.diagnosis.clear();
        self.undiagnosed = None;
        for t in &mut self.terms {
            t.worst = None;
            t.worst_probe = None;
        }
    }

    /// Every term passed (untested ones aside).
    pub fn pass(&self) -> bool {
        self.stopped.is_none()
            && self.broken.is_empty()
            && self
                .terms
                .iter()
                .all(|t| matches!(t.verdict, Verdict::Pass | Verdict::Untested))
    }
}

/// One probe's outcome for one function.
pub(crate) struct Outcome {
    status: Status,
    metric: String,
    /// The failing pixels when it failed.
    failing: Vec<Failing>,
    /// The worker's time for the probe.
    seconds: f64,
    /// The device's time for its frame (timestamps), where the device has them.
    gpu_seconds: Option<f64>,
}

/// A pixel where a function's image and the model's differ beyond the tolerance.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Failing {
    /// Row-major index.
    pub(crate) at: usize,
    pub(crate) value: [u8; 4],
    pub model: [u8; 4],
    /// Covered in one image only.
    pub(crate) coverage: bool,
}

impl Failing {
    /// How far apart: the largest channel difference, 255 for a coverage mismatch.
    fn distance(&self) -> u8 {
        if self.coverage {
            255
        } else {
            channel_diff(self.value, self.model)
        }
    }
}

/// The base cases: the built-in lighting cases, or the suites' cases.
fn base_cases(suites: &[PathBuf]) -> Result<Vec<Case>> {
    if suites.is_empty() {
        Ok(crate::conform::selection::all()
            .into_iter()
            .filter(|c| c.name.starts_with("litmus.lighting."))
            .collect())
    } else {
        suite::load(suites, false)
    }
}

/// Grade `opts.file`.
pub fn run(opts: &GradeOptions) -> Result<Grade> {
    run_on(opts, None)
}

/// The workers a grade runs on, made for `opts` (the generic pipelines; the function is set
/// by each grade): kept by a class for all its students, their failing probes' images in `out`.
pub(crate) fn workers(opts: &GradeOptions, out: &Path, scratch: &Path) -> Result<Pool> {
    let options = crate::conform::pool::PoolOptions {
        program: opts.program.clone(),
        // The probes have dozens of light configurations, a specialized pipeline each, which
        // a worker compiles for every function it draws (the user's, the mistakes'; none is
        // in the persistent cache). The generic pipelines, one a shading mode, draw the same
        // bytes and win on every driver: on lavapipe a correct function's grade took 2.4-2.7
        // s against 3.8-4.0 s, on SwiftShader 5.5-6.4 s against 15-16 s.
        gpu: crate::backend::GpuOptions {
            function: None,
            generic_pipelines: true,
            ..opts.gpu.clone()
        },
        reference_device: None,
        diagnose_terms: false,
        timeout: opts
            .time_limit
            .map_or(opts.timeout, |l| opts.timeout.min(l)),
    };
    let output = crate::conform::pool::PoolOutput {
        out: out.to_path_buf(),
        images: ImageMode::Failed,
        judge: opts.judge,
        suites: opts.suites.clone(),
        scratch: Some(scratch.to_path_buf()),
    };
    Pool::writing(&options, Some(output))
}

/// `run` on `shared` workers when given (a class's, told this grade's function first; left
/// open), else on workers of its own (closed at the end).
pub(crate) fn run_on(opts: &GradeOptions, shared: Option<&Pool>) -> Result<Grade> {
    let start = Instant::now();
    // The file's own mistakes (FILE:LINE:COL) before any worker starts; the workers get it
    // as it was read and compiled here.
    let function = LightingFunction::user(&opts.file)?;
    let bases = base_cases(&opts.suites)?;
    let mut prepared = Vec::new();
    let load_dir = opts.scratch.join("cases");
    for c in &bases {
        let scene = c.load(&load_dir)?;
        let mut p = crate::scene::prepare(&scene)?;
        // The scene as the worker judges it, with the coverage sentinel's background.
        p = crate::check::with_sentinel(&p)?.0;
        prepared.push((c.name.clone(), p));
    }
    let by_name: BTreeMap<&str, &Case> = bases.iter().map(|c| (c.name.as_str(), c)).collect();
    let mut plan = parts::plan(&prepared);
    if let Some(terms) = &opts.terms {
        plan = parts::only(plan, terms);
    }
    if plan.is_empty() {
        return Err(Error::input(
            "--suite: no case lights anything the grade can probe (give scenes with lights and a lit shading mode)",
        ));
    }
    let case_of = |p: &Planned| by_name[p.probe.base.as_str()].probed(&p.probe);

    // First one probe, then one of each other part, then the rest: a function that never
    // returns stops the grade after one timeout (one a part, if only some parts loop) rather
    // than one a probe.
    let mut first: Vec<usize> = Vec::new();
    for (i, p) in plan.iter().enumerate() {
        if !first.iter().any(|&f| plan[f].part == p.part) {
            first.push(i);
        }
    }
    let rest: Vec<usize> = (0..plan.len()).filter(|i| !first.contains(i)).collect();
    // The first two are the probes the function's cost is measured on: timed warm.
    let stages: [(&[usize], &'static str, bool); 3] = [
        (&first[..1], "grade (a first probe)", true),
        (&first[1..], "grade (a probe of each part)", true),
        (&rest, "grade", false),
    ];
    let has_loop = function.has_loop();
    let runner = Runs::new(opts, function, start, shared)?;
    let mut outcomes = BTreeMap::new();
    let mut meta: Option<crate::conform::report::Meta> = None;
    let mut stopped = None;
    // The cost once the timed stages ran (None: not yet measured), before the rest: a function
    // that ran into lavapipe's loop limit is stopped there.
    let mut measured: Option<Option<Cost>> = None;
    for (stage, label, timed) in stages {
        let cases: Vec<Case> = stage.iter().map(|&i| case_of(&plan[i])).collect();
        if cases.is_empty() {
            continue;
        }
        if let (false, None, Some(m)) = (timed, &measured, &meta) {
            let c = cost(&first, &plan, &outcomes, &case_of, &runner, has_loop, m)?;
            if let Some(c) = c.as_ref().filter(|c| c.capped()) {
                stopped = Some(format!(
                    "a loop of light_and_material ran into lavapipe's limit of 65,535 turns (counted): on another driver it would not return, so the grade stopped there, as a timeout, before {} of {} probes ran",
                    plan.len() - outcomes.len(),
                    plan.len()
                ));
                // Those probes are what another driver's timeout stops: their pixels are where
                // lavapipe ended the loop, not the function's value.
                for (probe, px) in c.limited.iter().flatten().filter(|(_, px)| *px > 0) {
                    if let Some(o) = outcomes.get_mut(probe) {
                        o.status = Status::Timeout;
                        o.metric = format!(
                            "a loop ran into lavapipe's limit of 65,535 turns at {}",
                            crate::progress::count(*px as usize, "pixel")
                        );
                        o.failing.clear();
                    }
                }
                measured = Some(Some(c.clone()));
                break;
            }
            measured = Some(c);
        }
        if let Some(limit) = opts.time_limit.filter(|l| start.elapsed() >= *l) {
            stopped = Some(format!(
                "the time limit ({} s) ended the grade before {} of {} probes ran",
                limit.as_secs_f64(),
                plan.len() - outcomes.len(),
                plan.len()
            ));
            break;
        }
        let (done, m) = match timed {
            true => runner.run_timed(&cases, &plan, label)?,
            false => runner.run(&cases, &plan, label)?,
        };
        outcomes.extend(done);
        meta.get_or_insert(m);
        if outcomes
            .values()
            .any(|o| matches!(o.status, Status::Crash | Status::Timeout))
        {
            break;
        }
    }
    let meta = meta.expect("a first stage ran");
    if let Some(limit) = opts
        .time_limit
        .filter(|l| stopped.is_none() && start.elapsed() >= *l)
        && outcomes.len() < plan.len()
    {
        stopped = Some(format!(
            "the time limit ({} s) ended the grade before {} of {} probes ran",
            limit.as_secs_f64(),
            plan.len() - outcomes.len(),
            plan.len()
        ));
    }
    let cost = match measured {
        Some(c) => c,
        None => cost(&first, &plan, &outcomes, &case_of, &runner, has_loop, &meta)?,
    };
    let broken: Vec<(String, Status, String)> = outcomes
        .iter()
        .filter(|(_, o)| matches!(o.status, Status::Crash | Status::Timeout))
        .map(|(n, o)| (n.clone(), o.status, o.metric.clone()))
        .collect();
    let mut terms = judge_terms(&plan, &outcomes);
    if let Some(asked) = &opts.terms {
        // A term neither asked for nor needed by one that is: not probed, not in the grade.
        let planned: BTreeSet<&str> = plan.iter().map(|p| parts::term_of(p.part)).collect();
        terms.retain(|t| asked.contains(&t.term) || planned.contains(t.term));
    }
    let mut diagnosis = Vec::new();
    let cut = runner.cut.get();
    if broken.is_empty() {
        let failed = diagnose::failed_parts(&terms);
        let case_of = |p: &crate::conform::probe::Probe| by_name[p.base.as_str()].probed(p);
        let nonfinite = diagnose::nonfinite(&terms, &plan, &case_of, &runner)?;
        for t in &terms {
            if t.verdict == Verdict::Fail {
                let worst = t.worst_probe.as_deref();
                let failure = diagnose::Failure {
                    term: t.term,
                    worst,
                    nonfinite: nonfinite.get(t.term).copied(),
                };
                let d = diagnose::diagnose(failure, &plan, &outcomes, &failed, &case_of, &runner)?;
                diagnosis.push(d);
            }
        }
    }
    let undiagnosed = (runner.cut.get() > cut).then(|| {
        format!(
            "the time limit ({} s) ended the grade during the diagnosis: {} of the catalogue's mistakes did not run, so a failing term's mistake may go unnamed",
            opts.time_limit.unwrap_or_default().as_secs_f64(),
            crate::progress::count(runner.cut.get() - cut, "probe")
        )
    });
    runner.close()?;
    for t in &mut terms {
        explain_worst(t, &plan);
    }
    Ok(Grade {
        file: opts.file.clone(),
        device: meta.device,
        profile: meta.profile.unwrap_or_else(|| "unknown".into()),
        probes: plan.len(),
        seconds: start.elapsed().as_secs_f64(),
        terms,
        diagnosis,
        broken,
        runs: runner.dirs(),
        stopped,
        undiagnosed,
        cost,
    })
}

/// The cost of the function: the probes of the first stages (a probe of each part) drawn again
/// with litmus's own function, their workers' times summed. None when none of them finished.
fn cost(
    first: &[usize],
    plan: &[Planned],
    outcomes: &BTreeMap<String, Outcome>,
    case_of: &dyn Fn(&Planned) -> Case,
    runner: &Runs,
    has_loop: bool,
    meta: &crate::conform::report::Meta,
) -> Result<Option<Cost>> {
    let timed: Vec<&Planned> = first
        .iter()
        .map(|&i| &plan[i])
        .filter(|p| {
            outcomes
                .get(&p.probe.name())
                .is_some_and(|o| matches!(o.status, Status::Pass | Status::Fail))
        })
        .collect();
    if timed.is_empty() {
        return Ok(None);
    }
    let cases: Vec<Case> = timed.iter().map(|p| case_of(p)).collect();
    let theirs = runner.run_builtin(&cases, plan)?;
    let ran = |m: &BTreeMap<String, Outcome>, p: &Planned| {
        m.get(&p.probe.name())
            .is_some_and(|o| matches!(o.status, Status::Pass | Status::Fail))
    };
    let timed: Vec<&Planned> = timed.into_iter().filter(|p| ran(&theirs, p)).collect();
    if timed.is_empty() {
        return Ok(None);
    }
    let time_of = |o: &Outcome, gpu: bool| if gpu { o.gpu_seconds } else { Some(o.seconds) };
    let time = |m: &BTreeMap<String, Outcome>, p: &Planned, gpu: bool| -> Option<f64> {
        time_of(m.get(&p.probe.name())?, gpu)
    };
    // The frames' own times where the device gives them for every probe on both sides.
    let timestamps = timed
        .iter()
        .all(|p| time(outcomes, p, true).is_some() && time(&theirs, p, true).is_some());
    let mut pairs: Vec<(String, f64, f64)> = timed
        .iter()
        .map(|p| {
            let t = |m| time(m, p, timestamps).unwrap_or(0.0);
            (p.probe.name(), t(outcomes), t(&theirs))
        })
        .collect();
    // One frame the machine delayed (another process, a page-fault storm: 14x once in a class
    // of 60) is not a slow function: the function's slowest probe past the flag is timed
    // again, its least time kept, up to three times; a slow function stays slow.
    let litmus_max = pairs.iter().map(|p| p.2).fold(0.0, f64::max).max(1e-6);
    for _ in 0..3 {
        let Some(i) = (0..pairs.len()).max_by(|&a, &b| pairs[a].1.total_cmp(&pairs[b].1)) else {
            break;
        };
        if pairs[i].1 / litmus_max <= SLOW {
            break;
        }
        let again = runner.time_again(&case_of(timed[i]), plan)?;
        match again.get(&pairs[i].0).and_then(|o| time_of(o, timestamps)) {
            Some(t) if t < pairs[i].1 => pairs[i].1 = t,
            _ => break,
        }
    }
    // The slowest probe of each: a loop that runs long in one light configuration alone is not
    // averaged away by the others, and one frame the scheduler delayed (2-3 ms against 0.15
    // on this 2-core machine) is not a slow function.
    let slowest = |pick: fn(&(String, f64, f64)) -> f64| {
        pairs
            .iter()
            .max_by(|a, b| pick(a).total_cmp(&pick(b)))
            .map(|p| (p.0.clone(), pick(p)))
            .expect("a probe timed")
    };
    let lavapipe = meta
        .profile
        .as_deref()
        .is_some_and(|p| p.starts_with("lavapipe"));
    let mut cost = Cost {
        probes: timed.len(),
        seconds: pairs.iter().map(|p| p.1).sum(),
        litmus_seconds: pairs.iter().map(|p| p.2).sum(),
        timestamps,
        slowest: slowest(|p| p.1),
        litmus_slowest: slowest(|p| p.2),
        loop_cap: lavapipe && has_loop,
        limited: None,
    };
    // A slow function that loops, on lavapipe: its slow probes drawn with every loop counted,
    // to tell a loop that never ends from one that is merely long (a frame's time cannot: 3,000
    // turns of sin and cos cost what 65,535 of a multiply-add do).
    if cost.slow() && cost.loop_cap {
        let slow: Vec<&Planned> = timed
            .iter()
            .zip(&pairs)
            .filter(|(_, t)| t.1 / litmus_max > SLOW)
            .map(|(p, _)| *p)
            .collect();
        cost.limited = runner.loop_limit(&slow, plan)?;
    }
    Ok(Some(cost))
}

/// The runs of probes, every stage of a grade on the same workers (a pool): each worker opens
/// the device and compiles a pipeline once for the whole grade, not once a stage (a grade with
/// two failing terms had nine stages, each starting its workers and compiling their pipelines).
pub(crate) struct Runs<'a> {
    opts: &'a GradeOptions,
    /// The user's function, which the workers draw with.
    function: std::sync::Arc<LightingFunction>,
    /// The workers, started by the first run (or a class's, given).
    pool: std::cell::RefCell<Option<Pool>>,
    /// The workers are a class's: left open at the end.
    shared: bool,
    /// Where the workers keep failing probes' images.
    out: PathBuf,
    /// Probes asked for that did not run: the time limit came first.
    cut: std::cell::Cell<usize>,
    /// When the grade began (its time limit counts from it).
    start: Instant,
}

impl<'a> Runs<'a> {
    fn new(
        opts: &'a GradeOptions,
        function: std::sync::Arc<LightingFunction>,
        start: Instant,
        shared: Option<&Pool>,
    ) -> Result<Runs<'a>> {
        let out = match shared {
            Some(pool) => {
                pool.set_function(Some(&function));
                // The previous student's failing probes' images go: a picture is this grade's.
                let images = pool.out().join("images");
                if images.exists() {
                    std::fs::remove_dir_all(&images).map_err(|e| {
                        Error::runtime(format!("cannot clear {}: {e}", images.display()))
                    })?;
                }
                pool.out()
            }
            None => opts.scratch.join("run"),
        };
        Ok(Runs {
            opts,
            function,
            pool: std::cell::RefCell::new(shared.cloned()),
            shared: shared.is_some(),
            out,
            cut: std::cell::Cell::new(0),
            start,
        })
    }

    /// The folder the workers keep failing probes' images in.
    fn dir(&self) -> PathBuf {
        self.out.clone()
    }

    fn dirs(&self) -> Vec<PathBuf> {
        vec![self.dir()]
    }

    /// Close the workers: what went wrong outside any probe (a validation message at device
    /// teardown) is the grade's error.
    fn close(&self) -> Result<()> {
        match self.pool.borrow_mut().take().filter(|_| !self.shared) {
            Some(pool) => pool
                .finish()
                .map_err(|e| Error::runtime(format!("grade: {e}"))),
            None => Ok(()),
        }
    }

    /// Run `cases` (probes of `plan`) and read each one's outcome, by case name.
    fn run(
        &self,
        cases: &[Case],
        plan: &[Planned],
        label: &'static str,
    ) -> Result<(BTreeMap<String, Outcome>, crate::conform::report::Meta)> {
        let names = cases.iter().map(|c| Ask::Case(c.name.clone())).collect();
        self.run_asks(names, plan, label, self.deadline())
    }

    /// `run`, each frame also timed drawn again warm: the probes the cost compares.
    fn run_timed(
        &self,
        cases: &[Case],
        plan: &[Planned],
        label: &'static str,
    ) -> Result<(BTreeMap<String, Outcome>, crate::conform::report::Meta)> {
        let names = cases.iter().map(|c| Ask::Timed(c.name.clone())).collect();
        self.run_asks(names, plan, label, self.deadline())
    }

    /// One probe of the cost drawn and timed again (no deadline: it is part of the measure).
    fn time_again(&self, case: &Case, plan: &[Planned]) -> Result<BTreeMap<String, Outcome>> {
        let label = "grade (the slowest probe timed again)";
        Ok(self
            .run_asks(vec![Ask::Timed(case.name.clone())], plan, label, None)?
            .0)
    }

    /// `probes` drawn with the user's function's loops counted (`PROBE@loop_limit`): each
    /// one drawn with its covered pixels where the loops ran into lavapipe's limit (blue).
    fn loop_limit(
        &self,
        probes: &[&Planned],
        plan: &[Planned],
    ) -> Result<Option<Vec<(String, u64)>>> {
        let suffix = crate::conform::probe::LOOP_LIMIT;
        let asks = probes
            .iter()
            .map(|p| Ask::Case(p.probe.drawn_by(suffix).name()))
            .collect();
        let label = "grade (the slow probes' loops counted: lavapipe's limit)";
        let (drawn, _) = self.run_asks(asks, plan, label, self.deadline())?;
        let counted: Vec<(String, u64)> = probes
            .iter()
            .filter_map(|p| {
                let o = drawn.get(&p.probe.drawn_by(suffix).name())?;
                let px = o
                    .failing
                    .iter()
                    .filter(|f| !f.coverage && f.value[2] > 0)
                    .count();
                Some((p.probe.name(), px as u64))
            })
            .collect();
        // None drawn (the time limit came first): nothing known.
        Ok((!counted.is_empty()).then_some(counted))
    }

    /// `run_timed` with litmus's own function in the user's place (`PROBE@litmus`, on the
    /// same workers and pipelines): what the user's costs against. By the plain probe names.
    fn run_builtin(&self, cases: &[Case], plan: &[Planned]) -> Result<BTreeMap<String, Outcome>> {
        let suffix = format!("@{}", crate::conform::probe::LITMUS);
        let names = cases
            .iter()
            .map(|c| Ask::Timed(format!("{}{suffix}", c.name)))
            .collect();
        let label = "grade (litmus's own function, for the cost)";
        let (drawn, _) = self.run_asks(names, plan, label, None)?;
        Ok(drawn
            .into_iter()
            .map(|(name, o)| (name.strip_suffix(&suffix).unwrap_or(&name).to_string(), o))
            .collect())
    }

    /// No probe starts after the grade's time limit.
    fn deadline(&self) -> Option<Instant> {
        self.opts.time_limit.map(|l| self.start + l)
    }

    fn run_asks(
        &self,
        asks: Vec<Ask>,
        plan: &[Planned],
        label: &'static str,
        deadline: Option<Instant>,
    ) -> Result<(BTreeMap<String, Outcome>, crate::conform::report::Meta)> {
        let o = self.opts;
        let out = self.dir();
        if self.pool.borrow().is_none() {
            let pool = workers(o, &out, &o.scratch.join("workers"))?;
            pool.set_function(Some(&self.function));
            *self.pool.borrow_mut() = Some(pool);
        }
        let (rows, meta) = {
            let pool = self.pool.borrow();
            let pool = pool.as_ref().expect("just started");
            let rows = pool.run_cases(&asks, o.jobs, deadline, label, o.quiet);
            self.cut.set(self.cut.get() + asks.len() - rows.len());
            let meta = crate::conform::report::Meta {
                device: pool.device(),
                filters: Vec::new(),
                baseline: None,
                shard: None,
                errors: Vec::new(),
                wall_s: 0.0,
                profile: pool.profile(),
            };
            (rows, meta)
        };
        let sentinels: BTreeMap<String, u8> = plan
            .iter()
            .map(|p| Ok((p.probe.name(), coverage_sentinel(&p.prepared)?)))
            .collect::<Result<_>>()?;
        let mut outcomes = BTreeMap::new();
        for r in rows {
            let failing = if r.status == Status::Fail {
                // A mistake's probe is named for it; its scene (and sentinel) is the probe's.
                let base = r.case.split('@').next().unwrap_or(&r.case);
                let sentinel = sentinels.get(base).copied().unwrap_or(0);
                failing_pixels(&image_dir(&out, &r.case), sentinel)?
            } else {
                Vec::new()
            };
            outcomes.insert(
                r.case,
                Outcome {
                    status: r.status,
                    metric: r.metric,
                    failing,
                    seconds: r.seconds,
                    gpu_seconds: r.gpu_seconds,
                },
            );
        }
        Ok((outcomes, meta))
    }
}

/// The pixels of a failed probe where the result and the model's image differ by more than the
/// tolerance or in coverage (alpha against `sentinel`).
fn failing_pixels(dir: &Path, sentinel: u8) -> Result<Vec<Failing>> {
    let result = Rgba8::read_png(&dir.join("result.png"))?;
    let reference = Rgba8::read_png(&dir.join("reference.png"))?;
    let mut out = Vec::new();
    for (i, (a, b)) in result
        .pixels
        .chunks_exact(4)
        .zip(reference.pixels.chunks_exact(4))
        .enumerate()
    {
        let (a, b) = ([a[0], a[1], a[2], a[3]], [b[0], b[1], b[2], b[3]]);
        let coverage = (a[3] == sentinel) != (b[3] == sentinel);
        if coverage || channel_diff(a, b) > TOLERANCE {
            out.push(Failing {
                at: i,
                value: a,
                model: b,
                coverage,
            });
        }
    }
    Ok(out)
}

/// The largest channel difference of two pixels.
pub(crate) fn channel_diff(a: [u8; 4], b: [u8; 4]) -> u8 {
    (0..4).map(|c| a[c].abs_diff(b[c])).max().unwrap_or(0)
}

/// A part's pixel for the report so far: how it ranks, its probe and the pixel.
#[derive(Clone)]
struct Worst {
    /// Fewest lights, Phong before Gouraud before flat, seen from outside, farthest, most
    /// pixels wrong.
    key: (std::cmp::Reverse<usize>, u8, bool, u8, usize),
    probe: String,
    at: Failing,
}

/// The verdict of every part and term, each part judged through the probes whose owners pass.
fn judge_terms(plan: &[Planned], outcomes: &BTreeMap<String, Outcome>) -> Vec<TermResult> {
    let parts: Vec<&parts::Part> = all_parts().collect();
    let mut judged: Vec<JudgedPart> = Vec::new();
    for pi in 0..parts.len() {
        let part = judge_part(pi, &parts, plan, outcomes, &judged);
        judged.push(part);
    }
    TERMS
        .iter()
        .map(|&term| term_result(term, &parts, &judged, plan))
        .collect()
}

/// A part as judged: its result, the terms that set probes of it aside, its worst pixel.
struct JudgedPart {
    result: PartResult,
    aside_by: Vec<&'static str>,
    worst: Option<Worst>,
}

/// Part `pi` judged through its probes, the parts before it judged already (`before`): a probe
/// whose owner fails is set aside.
fn judge_part(
    pi: usize,
    parts: &[&parts::Part],
    plan: &[Planned],
    outcomes: &BTreeMap<String, Outcome>,
    before: &[JudgedPart],
) -> JudgedPart {
    let mut r = PartResult {
        part: parts[pi].part,
        verdict: Verdict::Untested,
        probes: 0,
        failing_probes: 0,
        set_aside: 0,
        failing_pixels: 0,
    };
    let mut by = Vec::new();
    let mut w: Option<Worst> = None;
    let (mut not_run, mut skipped) = (0, 0);
    for p in plan.iter().filter(|p| p.part == pi) {
        r.probes += 1;
        let failing: Vec<usize> = p
            .owners
            .iter()
            .copied()
            .filter(|&o| before.get(o).map(|j| j.result.verdict) == Some(Verdict::Fail))
            .collect();
        if !failing.is_empty() {
            r.set_aside += 1;
            for o in failing {
                if !by.contains(&parts[o].term) {
                    by.push(parts[o].term);
                }
            }
            continue;
        }
        let name = p.probe.name();
        // Not run: the grade stopped first.
        let Some(o) = outcomes.get(&name) else {
            not_run += 1;
            continue;
        };
        // Skipped: the device cannot (a suite's case may ask for a feature).
        if o.status == Status::Skip {
            skipped += 1;
            continue;
        }
        if o.status.is_failure() {
            r.failing_probes += 1;
            r.failing_pixels += o.failing.len() as u64;
            if let Some(c) = worst_of(p, o, &name)
                && w.as_ref().is_none_or(|old| c.key > old.key)
            {
                w = Some(c);
            }
        }
    }
    let judged = r.probes - r.set_aside;
    r.verdict = match (r.probes - skipped, judged, r.failing_probes) {
        (0, _, _) => Verdict::Untested,
        (_, 0, _) => Verdict::NotJudged,
        (_, _, 0) if not_run > 0 => Verdict::NotRun,
        (_, _, 0) => Verdict::Pass,
        _ => Verdict::Fail,
    };
    JudgedPart {
        result: r,
        aside_by: by,
        worst: w,
    }
}

/// A failing probe's candidate for the report's picture. Of the failing probes, one with the
/// fewest lights (the easiest to follow through the model's numbers), in Phong shading if it
/// can (the clearest picture), an object seen from outside (a probe wrong nearly everywhere is
/// a view from inside a sphere), then the farthest pixel, then the most pixels wrong.
fn worst_of(p: &Planned, o: &Outcome, name: &str) -> Option<Worst> {
    let far = o
        .failing
        .iter()
        .max_by_key(|f| (f.distance(), std::cmp::Reverse(f.at)))?;
    let rank = match p.prepared.scene.lighting.shading {
        crate::scene::Shading::Phong => 2,
        crate::scene::Shading::Gouraud => 1,
        _ => 0,
    };
    let lights = p.prepared.scene.lights.len();
    let image = &p.prepared.scene.image;
    let outside = o.failing.len() * 10 < (image.width * image.height) as usize * 6;
    Some(Worst {
        key: (
            std::cmp::Reverse(lights),
            rank,
            outside,
            far.distance(),
            o.failing.len(),
        ),
        probe: name.to_string(),
        at: *far,
    })
}

/// A term's result from its parts': the worst verdict, who set probes aside, the worst pixel.
fn term_result(
    term: &'static str,
    parts: &[&parts::Part],
    judged: &[JudgedPart],
    plan: &[Planned],
) -> TermResult {
    let idx: Vec<usize> = (0..parts.len())
        .filter(|&i| parts[i].term == term)
        .collect();
    let vs: Vec<Verdict> = idx.iter().map(|&i| judged[i].result.verdict).collect();
    let verdict = [
        Verdict::Fail,
        Verdict::NotRun,
        Verdict::NotJudged,
        Verdict::Pass,
    ]
    .into_iter()
    .find(|v| vs.contains(v))
    .unwrap_or(Verdict::Untested);
    let mut set_aside_by: Vec<&'static str> = Vec::new();
    for &i in &idx {
        for t in &judged[i].aside_by {
            if !set_aside_by.contains(t) {
                set_aside_by.push(t);
            }
        }
    }
    let w = idx
        .iter()
        .filter_map(|&i| judged[i].worst.clone())
        .max_by_key(|w| w.key);
    let (worst, worst_probe) = match w {
        Some(Worst { probe, at, .. }) => {
            let (diff, i, yours, model) = (at.distance(), at.at, at.value, at.model);
            let planned = plan.iter().find(|p| p.probe.name() == probe);
            let width = planned.map_or(1, |p| p.prepared.scene.image.width);
            let pixel = Pixel {
                case: planned.map(|p| p.probe.base.clone()).unwrap_or_default(),
                probe: probe.clone(),
                x: i as u32 % width,
                y: i as u32 / width,
                yours,
                model,
                diff,
                model_terms: Vec::new(),
            };
            (Some(pixel), Some(probe))
        }
        None => (None, None),
    };
    TermResult {
        term,
        verdict,
        parts: idx.iter().map(|&i| judged[i].result.clone()).collect(),
        set_aside_by,
        worst,
        worst_probe,
    }
}

/// The model's numbers at a term's worst pixel.
fn explain_worst(t: &mut TermResult, plan: &[Planned]) {
    let Some(w) = &mut t.worst else { return };
    let Some(p) = plan.iter().find(|p| p.probe.name() == w.probe) else {
        return;
    };
    let e = crate::explain::pixel::explain_pixel(
        &p.prepared,
        crate::cpu::RasterRules::LAVAPIPE,
        w.x,
        w.y,
    );
    w.model_terms = report::model_numbers(&e, t.term);
}

/// The starting file `litmus grade --template` prints.
pub const TEMPLATE: &str = include_str!("../../shaders/template.glsl");
