//! Conformance workers that outlive one run: the fuzzer's. `litmus fuzz` judges thousands of
//! generated cases in batches and reduces each failure by trying smaller scenes one at a time;
//! with a runner a batch or a try, every batch and every try paid for a worker process, its
//! Vulkan device and its pipelines (a reduction's 60 tries, 60 processes). A pool starts its
//! workers once and sends them requests: a case file of any suite, judged as the request says
//! (worker.rs `run_request`). A worker that crashes or hangs on a case is stopped, the case
//! reported as the runner reports it (runner.rs `ask`), and a fresh worker takes the next.

use std::collections::{HashMap, VecDeque};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

pub(crate) use super::protocol::Ask;
pub(crate) use super::protocol::Request;
use super::protocol::{GpuConfig, WorkerConfig, WorkerProgram};
use super::report::Row;
use super::runner::{Spawner, WorkerProc, ask};
use super::worker::ImageMode;
use crate::backend::GpuOptions;
use crate::error::{Error, Result};
use crate::gpu::DeviceChoice;
use crate::judge::Judge;

/// How a pool's workers are started: the program, the device options (the lighting function
/// among them), a reference device, whether failures name their terms.
pub struct PoolOptions {
    pub program: WorkerProgram,
    pub gpu: GpuOptions,
    pub reference_device: Option<String>,
    pub diagnose_terms: bool,
    /// How long one case may take.
    pub timeout: Duration,
}

/// Where a pool's workers keep what they draw and how they judge, when not the fuzzer's
/// defaults (no images, judged as each request says): `litmus grade`'s, whose workers serve
/// every stage of one grade (its failing probes' images kept in `out`).
pub struct PoolOutput {
    pub out: PathBuf,
    pub images: ImageMode,
    pub judge: Judge,
    /// The user suites the cases named may come from.
    pub suites: Vec<PathBuf>,
    /// The folder the workers' scratch folders are made in (None: one in the temporary folder).
    pub scratch: Option<PathBuf>,
}

/// Workers kept between runs of requests. A clone shares the workers (a class's grades each
/// hold one); [`Pool::finish`] on any closes the idle ones.
#[derive(Clone)]
pub struct Pool {
    spawner: Arc<Spawner>,
    idle: Arc<Mutex<Vec<WorkerProc>>>,
}

impl Pool {
    pub fn new(o: &PoolOptions) -> Result<Pool> {
        Pool::writing(o, None)
    }

    /// A pool whose workers write and judge as `output` says (None: as [`Pool::new`]).
    pub fn writing(o: &PoolOptions, output: Option<PoolOutput>) -> Result<Pool> {
        let scratch = match output.as_ref().and_then(|w| w.scratch.as_deref()) {
            Some(dir) => crate::files::Scratch::at(dir)?,
            None => crate::files::Scratch::new("pool")?,
        };
        let output = output.unwrap_or_else(|| PoolOutput {
            out: scratch.path().join("out"),
            // Requests judge; the images of a failing case are made again where they are
            // wanted (a finding's bundle).
            images: ImageMode::None,
            judge: Judge::Auto,
            suites: Vec::new(),
            scratch: None,
        });
        std::fs::create_dir_all(&output.out)
            .map_err(|e| Error::runtime(format!("{}: {e}", output.out.display())))?;
        let spawner = Spawner {
            program: o.program.path()?,
            config: WorkerConfig {
                out: output.out,
                scratch: None,
                images: output.images,
                judge: output.judge,
                gpu: GpuConfig::of(&o.gpu),
                reference_device: o.reference_device.as_deref().map(DeviceChoice::parse),
                suites: output.suites,
                blessing: false,
                diagnose_terms: o.diagnose_terms,
            },
            function: Mutex::new(None),
            timeout: o.timeout,
            deadline: None,
            count: Mutex::new(0),
            device_name: Mutex::new(None),
            profile: Mutex::new(None),
            errors: Mutex::new(Vec::new()),
            deadlines: HashMap::new(),
            scratch,
        };
        Ok(Pool {
            spawner: Arc::new(spawner),
            idle: Arc::new(Mutex::new(Vec::new())),
        })
    }

    /// The device the workers opened (once one has).
    pub fn device(&self) -> String {
        self.spawner
            .device_name
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
            .unwrap_or_default()
    }

    /// The folder the workers write in (a failing case's images under `images/CASE/`).
    pub fn out(&self) -> PathBuf {
        self.spawner.config.out.clone()
    }

    /// How the workers judge, as their greeting said (once one has).
    pub fn profile(&self) -> Option<String> {
        lock(&self.spawner.profile).clone()
    }

    /// How many workers the pool has started (a crashed or hung one is replaced).
    pub fn started(&self) -> usize {
        *lock(&self.spawner.count)
    }

    /// Run `requests` on up to `jobs` workers at once: a row each, in the requests' order,
    /// named by the case each file is (`user.` and its path in its suite).
    pub fn run(&self, requests: &[Request], jobs: usize) -> Vec<Row> {
        let queue: VecDeque<(usize, Request)> = requests.iter().cloned().enumerate().collect();
        let lanes = jobs.max(1).min(queue.len());
        let queue = Arc::new(Mutex::new(queue));
        let results = Arc::new(Mutex::new(vec![None; requests.len()]));
        let handles: Vec<_> = (0..lanes)
            .map(|lane| {
                let (q, r, s, idle) = (
                    queue.clone(),
                    results.clone(),
                    self.spawner.clone(),
                    self.idle.clone(),
                );
                std::thread::spawn(move || {
                    let mut worker: Option<WorkerProc> = lock(&idle).pop();
                    loop {
                        let next = lock(&q).pop_front();
                        let Some((i, request)) = next else { break };
                        let row = one(&s, &mut worker, lane, &Ask::Request(request));
                        lock(&r)[i] = Some(row);
                    }
                    if let Some(w) = worker {
                        lock(&idle).push(w);
                    }
                })
            })
            .collect();
        for h in handles {
            let _ = h.join();
        }
        let results = std::mem::take(&mut *results.lock().unwrap_or_else(|p| p.into_inner()));
        results.into_iter().flatten().collect()
    }

    /// Draw every case asked from now on with `function` (None: litmus's own): the idle
    /// workers are told (each compiles it once; one that cannot is stopped), a worker started
    /// later is started with it. A class's workers go from one student to the next this way,
    /// their device, and the catalogue's mistakes' pipelines, kept.
    pub fn set_function(&self, function: Option<&crate::gpu::LightingFunction>) {
        let value = function.map_or(crate::gpu::FunctionValue::Builtin, |f| f.value());
        *lock(&self.spawner.function) = Some(value.clone());
        let workers = std::mem::take(&mut *lock(&self.idle));
        for w in workers {
            let mut slot = Some(w);
            let o = ask(
                &mut slot,
                &Ask::Function(value.clone()),
                self.spawner.timeout,
                Instant::now(),
            );
            match (o.status, slot) {
                (super::status::Status::Pass, Some(w)) => lock(&self.idle).push(w),
                (_, Some(w)) => {
                    let _ = w.kill();
                }
                (_, None) => {}
            }
        }
    }

    /// Run the cases `asks` name (by name, or timed warm) on up to `jobs` workers, none
    /// started after `deadline`: a row for each that ran, in the asks' order, counted on a
    /// progress bar labelled `label` (drawn unless `quiet`).
    pub fn run_cases(
        &self,
        asks: &[Ask],
        jobs: usize,
        deadline: Option<Instant>,
        label: &str,
        quiet: bool,
    ) -> Vec<Row> {
        let queue: VecDeque<(usize, Ask)> = asks.iter().cloned().enumerate().collect();
        let lanes = jobs.max(1).min(queue.len().max(1));
        let queue = Arc::new(Mutex::new(queue));
        let (tx, rx) = std::sync::mpsc::channel::<(usize, Row)>();
        let handles: Vec<_> = (0..lanes)
            .map(|lane| {
                let (q, s, idle, tx) = (
                    queue.clone(),
                    self.spawner.clone(),
                    self.idle.clone(),
                    tx.clone(),
                );
                std::thread::spawn(move || {
                    let mut worker: Option<WorkerProc> = lock(&idle).pop();
                    loop {
                        if deadline.is_some_and(|d| Instant::now() >= d) {
                            break;
                        }
                        let next = lock(&q).pop_front();
                        let Some((i, ask)) = next else { break };
                        if tx.send((i, one(&s, &mut worker, lane, &ask))).is_err() {
                            break;
                        }
                    }
                    if let Some(w) = worker {
                        lock(&idle).push(w);
                    }
                })
            })
            .collect();
        drop(tx);
        let mut bar = crate::progress::Bar::new(asks.len() as u64, label, "cases", !quiet, !quiet);
        let mut results: Vec<Option<Row>> = vec![None; asks.len()];
        let mut failures = 0;
        for (i, row) in rx {
            failures += usize::from(row.status.is_failure());
            bar.inc(&crate::progress::count(failures, "failure"));
            results[i] = Some(row);
        }
        bar.finish();
        for h in handles {
            let _ = h.join();
        }
        results.into_iter().flatten().collect()
    }

    /// Close the workers: what went wrong outside any case (a validation message at device
    /// teardown, a worker that would not exit) is the error.
    pub fn finish(self) -> Result<()> {
        let limit = self.spawner.timeout.max(Duration::from_secs(30));
        let idle = std::mem::take(&mut *self.idle.lock().unwrap_or_else(|p| p.into_inner()));
        let mut errors: Vec<String> = idle
            .into_iter()
            .filter_map(|w| w.finish(limit).err())
            .collect();
        errors.extend(std::mem::take(
            &mut *self
                .spawner
                .errors
                .lock()
                .unwrap_or_else(|p| p.into_inner()),
        ));
        match errors.is_empty() {
            true => Ok(()),
            false => Err(Error::runtime(errors.join("; "))),
        }
    }
}

/// A lock, whether or not a thread panicked holding it (the data is plain).
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// One ask on `worker` (started if there is none): its row, named by the case (a request:
/// by the case its file is, `user.` and its path in its suite).
fn one(s: &Spawner, worker: &mut Option<WorkerProc>, lane: usize, a: &Ask) -> Row {
    let name = match a {
        Ask::Request(r) => super::suite::case_name(&r.suite, &r.file).unwrap_or_default(),
        other => other.id(),
    };
    let start = Instant::now();
    if worker.is_none() {
        match s.spawn(lane) {
            Ok(w) => *worker = Some(w),
            Err(why) => return row(name, super::status::Status::Crash, why, 0.0, None),
        }
    }
    let o = ask(worker, a, s.timeout, start);
    row(name, o.status, o.metric, o.seconds, o.gpu_seconds)
}

fn row(
    case: String,
    status: super::status::Status,
    metric: String,
    seconds: f64,
    gpu_seconds: Option<f64>,
) -> Row {
    Row {
        case,
        status,
        raw: status,
        seconds,
        gpu_seconds,
        metric,
    }
}
