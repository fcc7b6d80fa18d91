//! The runner: selects cases, hands groups of them to worker processes (one lane per job),
//! enforces the per-case timeout, turns dead or hung workers into Crash and Timeout, reruns
//! failures once to find flakes, applies the baseline, shows progress, writes the outputs.

use std::collections::{HashMap, VecDeque};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::Status;
use super::protocol::{Answer, Ask, GpuConfig, Hello, WorkerConfig, WorkerProgram};
use super::report::{self, Meta, Row};
use super::selection::{RegexList, Selection, select};
use super::status::{Baseline, parse_baseline};
use super::worker::ImageMode;
use crate::backend::GpuOptions;
use crate::error::{Error, Result};
use crate::gpu::DeviceChoice;

/// What `litmus conform` runs and how: its options, as the command line gives them.
pub struct RunOptions {
    /// Which cases.
    pub selection: Selection,
    /// Exactly these cases instead of the selection's (`litmus grade`'s probes); the
    /// selection's suites still tell the workers where their base cases are.
    pub cases: Option<Vec<super::cases::Case>>,
    /// Regex files of known flaky cases: a failure of one is a Flake, not a failure.
    pub flakes: Vec<PathBuf>,
    /// Write the baseline this run implies here (entries of cases not run are kept).
    pub update_baseline: Option<PathBuf>,
    /// Rerun each failure once to tell flakes (`--no-rerun`: not).
    pub rerun: bool,
    /// Worker processes run at once.
    pub jobs: usize,
    /// (K, N), 1-based K.
    pub shard: Option<(usize, usize)>,
    /// A results.csv whose failures are expected (as deqp-runner's `--baseline`).
    pub baseline: Option<PathBuf>,
    /// How long one case may take before its worker is killed (Timeout).
    pub timeout: Duration,
    /// Which cases' images are written.
    pub images: ImageMode,
    /// The folder the results, the report and the images are written to.
    pub out: PathBuf,
    /// The program the workers are (the litmus binary by default).
    pub program: WorkerProgram,
    /// The device the workers open, as this process would (the lighting function among the
    /// options, sent to them as a value).
    pub gpu: GpuOptions,
    /// How the workers judge (exact profile or the spec's bounds).
    pub judge: crate::judge::Judge,
    /// A second device whose images are the reference (`--reference-device`).
    pub reference_device: Option<String>,
    /// A failure's metric names which terms' images fail too (`--diagnose-terms`).
    pub diagnose_terms: bool,
    /// No progress and no failure lines on stderr (the fuzzer's many small runs).
    pub quiet: bool,
    /// What the progress bar calls the run ("conform", "grade").
    pub label: &'static str,
    /// No case starts after this (an assignment's time limit): the cases not started have no
    /// row. A case running then ends by its own timeout.
    pub deadline: Option<Instant>,
}

impl Default for RunOptions {
    /// `litmus conform`'s defaults: every built-in case on the first device, a job a core,
    /// 60 s a case, failures rerun once, the failing cases' images kept in `conform-out`.
    fn default() -> RunOptions {
        RunOptions {
            selection: Selection::default(),
            cases: None,
            flakes: Vec::new(),
            update_baseline: None,
            rerun: true,
            jobs: std::thread::available_parallelism().map_or(2, |n| n.get()),
            shard: None,
            baseline: None,
            timeout: Duration::from_secs(60),
            images: ImageMode::Failed,
            out: PathBuf::from("conform-out"),
            program: WorkerProgram::default(),
            gpu: GpuOptions::default(),
            judge: crate::judge::Judge::default(),
            reference_device: None,
            diagnose_terms: false,
            quiet: false,
            label: "conform",
            deadline: None,
        }
    }
}

/// One case's outcome in one attempt.
#[derive(Clone, Debug)]
pub(super) struct Outcome {
    pub(super) case: String,
    pub(super) status: Status,
    pub(super) metric: String,
    pub(super) seconds: f64,
    /// The device's time for the frame (its timestamps), when the worker answered with it.
    pub(super) gpu_seconds: Option<f64>,
}

pub(super) struct WorkerProc {
    child: Child,
    stdin: ChildStdin,
    lines: Receiver<String>,
    log: PathBuf,
}

impl WorkerProc {
    /// Close the worker's input and wait for it to tear its device down. A worker that exits
    /// with an error here (validation messages or leaks outside any case) or does not exit
    /// within `limit` is an error of the run: its message, with the log that holds the details.
    pub(super) fn finish(self, limit: Duration) -> std::result::Result<(), String> {
        drop(self.stdin);
        let mut child = self.child;
        let start = Instant::now();
        let status = loop {
            match child.try_wait() {
                Ok(Some(s)) => break s,
                Ok(None) if start.elapsed() < limit => std::thread::sleep(Duration::from_millis(5)),
                Ok(None) => {
                    let _ = child.kill();
                    let _ = child.wait();
                    return Err(format!(
                        "a worker did not exit within {} s of its last case (see {})",
                        limit.as_secs_f64(),
                        self.log.display()
                    ));
                }
                Err(e) => return Err(format!("a worker could not be waited for: {e}")),
            }
        };
        if status.success() {
            return Ok(());
        }
        let said = std::fs::read_to_string(&self.log).unwrap_or_default();
        Err(format!(
            "a worker {} at teardown: {} (see {})",
            describe_exit(status),
            last_error(&said).unwrap_or("no error line"),
            self.log.display()
        ))
    }

    pub(super) fn kill(mut self) -> String {
        let _ = self.child.kill();
        match self.child.wait() {
            Ok(s) => describe_exit(s),
            Err(e) => format!("could not be waited for: {e}"),
        }
    }
}

/// The last `litmus: error:` line of a worker's log, without its prefix.
pub(crate) fn last_error(log: &str) -> Option<&str> {
    log.lines()
        .rev()
        .find_map(|l| l.strip_prefix("litmus: error: "))
}

pub(crate) fn describe_exit(s: std::process::ExitStatus) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(sig) = s.signal() {
            return format!("killed by signal {sig}");
        }
    }
    match s.code() {
        Some(c) => format!("exited with code {c}"),
        None => "exited".into(),
    }
}

pub(super) struct Spawner {
    /// The program started as `PROGRAM conform-worker`.
    pub(super) program: PathBuf,
    /// What every worker is sent first (its scratch folder set for each).
    pub(super) config: WorkerConfig,
    /// The function a worker started now is to draw with, when a pool was told another
    /// than `config`'s (`Pool::set_function`).
    pub(super) function: Mutex<Option<crate::gpu::FunctionValue>>,
    pub(super) timeout: Duration,
    /// No case starts after it (`RunOptions::deadline`).
    pub(super) deadline: Option<Instant>,
    pub(super) count: Mutex<usize>,
    pub(super) device_name: Mutex<Option<String>>,
    /// How the workers judge, as their greeting says.
    pub(super) profile: Mutex<Option<String>>,
    /// What went wrong outside any case (see `WorkerProc::finish`).
    pub(super) errors: Mutex<Vec<String>>,
    /// Cases with a deadline of their own (shorter than `timeout`).
    pub(super) deadlines: HashMap<String, Duration>,
    /// The workers' scratch folders, one inside it for each worker started: the runner's, so a
    /// worker it kills (a timeout, a crash) leaves nothing behind when the run ends.
    pub(super) scratch: crate::files::Scratch,
}

impl Spawner {
    fn deadline(&self, case: &str) -> Duration {
        self.deadlines
            .get(case)
            .map_or(self.timeout, |d| (*d).min(self.timeout))
    }
}

impl Spawner {
    /// What worker `n` is sent first: the run's configuration, with a scratch folder of its own.
    fn config(&self, n: usize) -> String {
        let mut config = WorkerConfig {
            scratch: Some(self.scratch.path().join(format!("worker-{n}"))),
            ..self.config.clone()
        };
        if let Some(f) = self
            .function
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
        {
            config.gpu.function = f;
        }
        serde_json::to_string(&config).expect("a configuration serializes")
    }

    /// Start a worker and wait for its greeting (the device it opened).
    pub(super) fn spawn(&self, lane: usize) -> std::result::Result<WorkerProc, String> {
        let n = {
            let mut c = self.count.lock().unwrap_or_else(|p| p.into_inner());
            *c += 1;
            *c
        };
        let logs = self.config.out.join("logs");
        let _ = std::fs::create_dir_all(&logs);
        let log_path = logs.join(format!("worker-{lane}-{n}.log"));
        let log = std::fs::File::create(&log_path)
            .map_err(|e| format!("cannot create a worker log: {e}"))?;
        let mut cmd = Command::new(&self.program);
        cmd.arg("conform-worker")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::from(log));
        let mut child = cmd
            .spawn()
            .map_err(|e| format!("cannot start a worker ({}): {e}", self.program.display()))?;
        let mut stdin = child.stdin.take().expect("piped");
        // A worker that died before reading it says why in its log, below.
        let _ = writeln!(stdin, "{}", self.config(n)).and_then(|_| stdin.flush());
        let stdout = child.stdout.take().expect("piped");
        let (tx, lines) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                match line {
                    Ok(l) => {
                        if tx.send(l).is_err() {
                            break;
                        }
                    }
                    Err(_) => break,
                }
            }
        });
        let w = WorkerProc {
            child,
            stdin,
            lines,
            log: log_path,
        };
        let hello = w
            .lines
            .recv_timeout(self.timeout.max(Duration::from_secs(30)));
        match hello
            .ok()
            .and_then(|h| serde_json::from_str::<Hello>(&h).ok())
        {
            Some(hello) => {
                *self.device_name.lock().unwrap_or_else(|p| p.into_inner()) = Some(hello.device);
                *self.profile.lock().unwrap_or_else(|p| p.into_inner()) = Some(hello.profile);
                Ok(w)
            }
            None => {
                let why = w.kill();
                Err(format!(
                    "the worker did not start ({why}; see {})",
                    logs.display()
                ))
            }
        }
    }
}

/// Run groups of cases on one lane (one worker process at a time).
fn lane(
    id: usize,
    queue: Arc<Mutex<VecDeque<Vec<String>>>>,
    spawner: Arc<Spawner>,
    tx: Sender<Outcome>,
) {
    let mut worker: Option<WorkerProc> = None;
    loop {
        let group = queue.lock().unwrap_or_else(|p| p.into_inner()).pop_front();
        let Some(group) = group else { break };
        for case in group {
            let start = Instant::now();
            if spawner.deadline.is_some_and(|d| start >= d) {
                break;
            }
            if worker.is_none() {
                match spawner.spawn(id) {
                    Ok(w) => worker = Some(w),
                    Err(why) => {
                        let _ = tx.send(Outcome {
                            case,
                            status: Status::Crash,
                            metric: why,
                            seconds: 0.0,
                            gpu_seconds: None,
                        });
                        continue;
                    }
                }
            }
            let limit = spawner.deadline(&case);
            let outcome = ask(&mut worker, &Ask::Case(case), limit, start);
            if tx.send(outcome).is_err() {
                break;
            }
        }
    }
    if let Some(w) = worker {
        if let Err(e) = w.finish(spawner.timeout.max(Duration::from_secs(30))) {
            spawner
                .errors
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .push(e);
        }
    }
}

/// Why a worker gave no answer.
enum NoAnswer {
    Timeout,
    Closed,
}

/// Send `case` to the (running) worker and wait up to `limit` for its answer. A worker that
/// hangs, dies or garbles its answer is stopped, and `worker` left empty for a fresh one.
pub(super) fn ask(
    worker: &mut Option<WorkerProc>,
    question: &Ask,
    limit: Duration,
    start: Instant,
) -> Outcome {
    let case = question.id();
    let w = worker.as_mut().expect("spawned");
    let line = serde_json::to_string(question).expect("an ask serializes");
    let answer = writeln!(w.stdin, "{line}")
        .and_then(|_| w.stdin.flush())
        .map_err(|_| NoAnswer::Closed)
        .and_then(|_| {
            w.lines.recv_timeout(limit).map_err(|e| match e {
                RecvTimeoutError::Timeout => NoAnswer::Timeout,
                RecvTimeoutError::Disconnected => NoAnswer::Closed,
            })
        });
    let mut stop = || worker.take().expect("alive").kill();
    let (status, metric) = match answer {
        Ok(line) => match serde_json::from_str::<Answer>(&line) {
            Ok(a) if a.case == case => {
                return Outcome {
                    case,
                    status: a.status,
                    metric: a.metric,
                    seconds: a.ms / 1e3,
                    gpu_seconds: a.gpu_ms.map(|ms| ms / 1e3),
                };
            }
            _ => (
                Status::Crash,
                format!("garbled answer from the worker ({})", stop()),
            ),
        },
        Err(NoAnswer::Timeout) => (
            Status::Timeout,
            format!(
                "no answer within {} s (the worker was stopped: {})",
                limit.as_secs_f64(),
                stop()
            ),
        ),
        Err(NoAnswer::Closed) => (
            Status::Crash,
            format!("the worker died during the case ({})", stop()),
        ),
    };
    Outcome {
        case,
        status,
        metric,
        seconds: start.elapsed().as_secs_f64(),
        gpu_seconds: None,
    }
}

/// Run `names` on `jobs` lanes in groups; report each outcome to `progress`.
fn execute(
    names: Vec<String>,
    jobs: usize,
    group: usize,
    spawner: &Arc<Spawner>,
    progress: &mut dyn FnMut(&Outcome),
) -> Vec<Outcome> {
    let total = names.len();
    let queue: VecDeque<Vec<String>> = names.chunks(group.max(1)).map(|c| c.to_vec()).collect();
    let lanes = jobs.max(1).min(queue.len().max(1));
    let queue = Arc::new(Mutex::new(queue));
    let (tx, rx) = mpsc::channel();
    let mut handles = Vec::new();
    for id in 0..lanes {
        let (q, s, t) = (queue.clone(), spawner.clone(), tx.clone());
        handles.push(std::thread::spawn(move || lane(id, q, s, t)));
    }
    drop(tx);
    let mut out = Vec::with_capacity(total);
    for o in rx {
        progress(&o);
        out.push(o);
    }
    for h in handles {
        let _ = h.join();
    }
    out
}

/// Progress on stderr: a bar on a terminal, plain lines otherwise. A failing case is printed
/// by its final status (ExpectedFail when the baseline lists it) and counted as a failure only
/// when it is not expected.
struct Progress<'a> {
    bar: crate::progress::Bar,
    failures: usize,
    expected_failures: usize,
    known_flakes: usize,
    baseline: &'a Baseline,
    flakes: &'a RegexList,
    quiet: bool,
}

impl<'a> Progress<'a> {
    fn new(
        total: usize,
        phase: &str,
        (baseline, flakes): (&'a Baseline, &'a RegexList),
        quiet: bool,
    ) -> Self {
        Progress {
            bar: crate::progress::Bar::new(total as u64, phase, "cases", !quiet, !quiet),
            quiet,
            failures: 0,
            expected_failures: 0,
            known_flakes: 0,
            baseline,
            flakes,
        }
    }

    /// "2 failures", with the expected ones and known flakes beside when there are any.
    fn failures(&self) -> String {
        let mut s = crate::progress::count(self.failures, "failure");
        let mut aside = Vec::new();
        if self.expected_failures > 0 {
            aside.push(format!("{} expected", self.expected_failures));
        }
        if self.known_flakes > 0 {
            aside.push(crate::progress::count(self.known_flakes, "known flake"));
        }
        if !aside.is_empty() {
            s += &format!(" ({})", aside.join(", "));
        }
        s
    }

    /// A case finished: failures are printed by the status the run will report for them.
    fn update(&mut self, o: &Outcome) {
        if o.status.is_failure() {
            let status = match self.flakes.matching(&o.case) {
                Some(_) => Status::Flake,
                None => o.status.with_baseline(self.baseline.get(&o.case).copied()),
            };
            match status {
                Status::Flake => self.known_flakes += 1,
                s if s.is_failure() => self.failures += 1,
                _ => self.expected_failures += 1,
            }
            if !self.quiet {
                self.bar
                    .println(&format!("{} {}: {}", status.name(), o.case, o.metric));
            }
        }
        let msg = self.failures();
        self.bar.inc(&msg);
    }
}

/// The baseline file, if one is given (none: an empty baseline).
fn read_baseline(path: Option<&Path>) -> Result<Baseline> {
    let Some(p) = path else {
        return Ok(Baseline::new());
    };
    let text = crate::files::read_option_text("--baseline", p, crate::files::Kind::List)?;
    parse_baseline(&text, &p.display().to_string())
}

/// The rows of a run, sorted by case: a failure that passed when rerun, or that a --flakes regex
/// matches, is a Flake; then the
/// baseline maps each status (`Status::with_baseline`).
fn judge(
    first: Vec<Outcome>,
    reruns: &[Outcome],
    expected: &Baseline,
    flakes: &RegexList,
) -> Vec<Row> {
    let mut rows: Vec<Row> = first
        .into_iter()
        .map(|o| {
            let mut raw = o.status;
            let mut metric = o.metric;
            let passed_again = reruns
                .iter()
                .any(|r| r.case == o.case && r.status == Status::Pass);
            if raw.is_failure() && passed_again {
                raw = Status::Flake;
                metric = format!(
                    "failed first ({} {metric}), passed when rerun",
                    o.status.name()
                );
            } else if let Some(at) = flakes.matching(&o.case).filter(|_| raw.is_failure()) {
                raw = Status::Flake;
                metric = format!("known flake ({at}): {} {metric}", o.status.name());
            }
            let status = raw.with_baseline(expected.get(&o.case).copied());
            Row {
                case: o.case,
                status,
                raw,
                seconds: o.seconds,
                gpu_seconds: o.gpu_seconds,
                metric,
            }
        })
        .collect();
    rows.sort_by(|a, b| a.case.cmp(&b.case));
    rows
}

/// Run the suite; returns the rows (sorted by case) and what the outputs say about the run.
pub fn run(opts: &RunOptions) -> Result<(Vec<Row>, Meta)> {
    let (selected, skipped) = match &opts.cases {
        Some(cases) => (cases.clone(), 0),
        None => select(&opts.selection, opts.shard)?,
    };
    if skipped > 0 {
        crate::progress::note(&format!(
            "--skips: {} left out",
            crate::progress::count(skipped, "case")
        ));
    }
    let flakes = RegexList::read(&opts.flakes, "--flakes")?;
    let expected = read_baseline(opts.baseline.as_deref())?;
    prepare_out_dir(&opts.out)?;
    let spawner = Arc::new(Spawner {
        program: opts.program.path()?,
        config: WorkerConfig {
            out: opts.out.clone(),
            scratch: None,
            images: opts.images,
            judge: opts.judge,
            gpu: GpuConfig::of(&opts.gpu),
            reference_device: opts.reference_device.as_deref().map(DeviceChoice::parse),
            suites: opts.selection.suites.clone(),
            blessing: opts.selection.blessing,
            diagnose_terms: opts.diagnose_terms,
        },
        function: Mutex::new(None),
        timeout: opts.timeout,
        deadline: opts.deadline,
        count: Mutex::new(0),
        device_name: Mutex::new(None),
        profile: Mutex::new(None),
        errors: Mutex::new(Vec::new()),
        deadlines: selected
            .iter()
            .filter_map(|c| Some((c.name.clone(), c.timeout?)))
            .collect(),
        scratch: crate::files::Scratch::new("conform-workers")?,
    });
    let names: Vec<String> = selected.iter().map(|c| c.name.clone()).collect();
    let jobs = opts.jobs.max(1);
    // A group per worker: a few groups per lane keep the lanes balanced.
    let group = names.len().div_ceil(jobs * 4).max(1);
    let start = Instant::now();
    let mut progress = Progress::new(names.len(), opts.label, (&expected, &flakes), opts.quiet);
    let first = execute(names, jobs, group, &spawner, &mut |o| progress.update(o));
    progress.bar.finish();

    // Rerun every failure once (unless --no-rerun): one that passes now is a flake.
    let failed: Vec<String> = first
        .iter()
        .filter(|o| opts.rerun && o.status.is_failure())
        .map(|o| o.case.clone())
        .collect();
    let mut reruns = Vec::new();
    if !failed.is_empty() {
        let mut p = Progress::new(
            failed.len(),
            "rerun of failures",
            (&expected, &flakes),
            opts.quiet,
        );
        reruns = execute(failed, jobs, 1, &spawner, &mut |o| p.update(o));
        p.bar.finish();
    }

    let rows = judge(first, &reruns, &expected, &flakes);
    let device = spawner
        .device_name
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .clone()
        .unwrap_or_else(|| "unknown device".into());
    let meta = Meta {
        device,
        filters: opts.selection.filters.clone(),
        baseline: opts.baseline.as_ref().map(|p| p.display().to_string()),
        shard: opts.shard.map(|(k, n)| format!("{k}/{n}")),
        errors: std::mem::take(&mut *spawner.errors.lock().unwrap_or_else(|p| p.into_inner())),
        wall_s: start.elapsed().as_secs_f64(),
        profile: spawner
            .profile
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone(),
    };
    report::write_all(&opts.out, &rows, &meta)?;
    if let Some(file) = &opts.update_baseline {
        update_baseline(file, &rows)?;
    }
    Ok((rows, meta))
}

/// `--update-baseline FILE`: the baseline this run implies (each failing case with its raw
/// status, as failures.csv), keeping FILE's entries for cases this run did not cover (other
/// filters, shards), so blessing a part of the suite does not forget the rest.
fn update_baseline(file: &Path, rows: &[Row]) -> Result<()> {
    // A new baseline starts empty; one that is there is read as any file an option names.
    let mut kept = if file.exists() {
        let text =
            crate::files::read_option_text("--update-baseline", file, crate::files::Kind::List)?;
        parse_baseline(&text, &file.display().to_string())?
    } else {
        Baseline::new()
    };
    for r in rows {
        kept.remove(&r.case);
        if r.raw.is_failure() {
            kept.insert(r.case.clone(), r.raw);
        }
    }
    let text: String = kept
        .iter()
        .map(|(case, status)| format!("{case},{}\n", status.name()))
        .collect();
    crate::pixels::write_atomic(file, text.as_bytes())?;
    crate::progress::note(&format!(
        "--update-baseline: {} lists {}",
        file.display(),
        crate::progress::count(kept.len(), "expected failure")
    ));
    Ok(())
}

/// Make the output directory and clear what a previous run left that would be taken for this
/// run's (images, flaky markers, worker logs).
fn prepare_out_dir(out: &Path) -> Result<()> {
    std::fs::create_dir_all(out)
        .map_err(|e| Error::input(format!("--out {}: cannot create: {e}", out.display())))?;
    for sub in ["images", "logs"] {
        let p = out.join(sub);
        if p.exists() {
            std::fs::remove_dir_all(&p)
                .map_err(|e| Error::runtime(format!("cannot clear {}: {e}", p.display())))?;
        }
    }
    if let Ok(entries) = std::fs::read_dir(out) {
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().starts_with(".flaky-") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
    Ok(())
}

/// A JSON array of strings (anything else: empty).
fn strings(v: &serde_json::Value) -> Vec<String> {
    v.as_array()
        .map(|a| {
            a.iter()
                .filter_map(|v| v.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default()
}

/// `litmus conform merge OUT DIR...`: the outputs one full run would have written. Each DIR is
/// a shard's output folder or holds such folders below it (CI artifacts).
pub fn merge(out: &Path, dirs: &[PathBuf]) -> Result<(Vec<Row>, Meta)> {
    let mut rows: Vec<Row> = Vec::new();
    let mut meta: Option<Meta> = None;
    for d in &crate::shard::find_parts(dirs, "results.csv")? {
        let text = crate::shard::read_part(d, "results.csv")?;
        let part = report::parse_results(&text, &d.join("results.csv").display().to_string())?;
        let s: serde_json::Value =
            crate::shard::read_part_json(d, "summary.json", "a litmus conformance summary")?;
        let m = Meta {
            device: s["device"].as_str().unwrap_or("unknown device").to_string(),
            filters: strings(&s["filters"]),
            baseline: s["baseline"].as_str().map(String::from),
            shard: None,
            errors: strings(&s["errors"]),
            wall_s: s["duration_s"].as_f64().unwrap_or(0.0),
            profile: None,
        };
        if let Some(prev) = &mut meta {
            prev.errors.extend(m.errors);
            prev.wall_s = prev.wall_s.max(m.wall_s);
            if prev.filters != m.filters {
                return Err(Error::input(format!(
                    "{}: run with other filters than the first directory",
                    d.display()
                )));
            }
        } else {
            meta = Some(m);
        }
        for r in &part {
            let src = super::worker::image_dir(d, &r.case);
            if src.is_dir() {
                let dst = super::worker::image_dir(out, &r.case);
                std::fs::create_dir_all(&dst)
                    .map_err(|e| Error::runtime(format!("{}: {e}", dst.display())))?;
                for f in super::worker::IMAGE_FILES {
                    if src.join(f).is_file() {
                        std::fs::copy(src.join(f), dst.join(f)).map_err(|e| {
                            Error::runtime(format!("copying {}: {e}", src.join(f).display()))
                        })?;
                    }
                }
            }
        }
        rows.extend(part);
    }
    let meta =
        meta.ok_or_else(|| Error::input("conform merge: give at least one shard directory"))?;
    rows.sort_by(|a, b| a.case.cmp(&b.case));
    for w in rows.windows(2) {
        if w[0].case == w[1].case {
            return Err(Error::input(format!(
                "conform merge: {} appears in more than one directory",
                w[0].case
            )));
        }
    }
    std::fs::create_dir_all(out)
        .map_err(|e| Error::input(format!("{}: cannot create: {e}", out.display())))?;
    report::write_all(out, &rows, &meta)?;
    Ok((rows, meta))
}
