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

use super::report::Row;
use super::runner::{Spawner, WorkerProc, ask};
use super::worker::ImageMode;
use crate::error::{Error, Result};
use crate::judge::Judge;

/// One case for a pool's worker: the case file, the suite folder its files must stay inside
/// (and which names it: `user.PATH`), the judge, and whether a failure's terms are wanted.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Request {
    pub file: PathBuf,
    pub suite: PathBuf,
    pub judge: Judge,
    /// Name the terms whose images fail too (`terms=`, with a worker started with
    /// `--diagnose-terms`): five more renders a failure. A batch's first look and a reduction's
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
    pub spec: bool,
}

/// How a pool's workers are started: the device, the validation layer, their switches.
pub struct PoolOptions {
    pub validate: bool,
    pub device: Option<String>,
    pub reference_device: Option<String>,
    pub worker_switches: Vec<String>,
    /// How long one case may take.
    pub timeout: Duration,
}

/// Workers kept between runs of requests.
pub struct Pool {
    spawner: Arc<Spawner>,
    idle: Arc<Mutex<Vec<WorkerProc>>>,
}

impl Pool {
    pub fn new(o: &PoolOptions) -> Result<Pool> {
        let exe = std::env::current_exe()
            .map_err(|e| Error::runtime(format!("cannot find the litmus executable: {e}")))?;
        let scratch = crate::files::Scratch::new("pool")?;
        let out = scratch.path().join("out");
        std::fs::create_dir_all(&out)
            .map_err(|e| Error::runtime(format!("{}: {e}", out.display())))?;
        let spawner = Spawner {
            exe,
            out,
            // Requests judge; the images of a failing case are made again where they are
            // wanted (a finding's bundle).
            images: ImageMode::None,
            validate: o.validate,
            device: o.device.clone(),
            judge: Judge::Auto,
            reference_device: o.reference_device.clone(),
            worker_switches: o.worker_switches.clone(),
            suites: Vec::new(),
            blessing: false,
            timeout: o.timeout,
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
                        let row = one(&s, &mut worker, lane, &request);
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

/// One request on `worker` (started if there is none): its row.
fn one(s: &Spawner, worker: &mut Option<WorkerProc>, lane: usize, r: &Request) -> Row {
    let name = super::suite::case_name(&r.suite, &r.file).unwrap_or_default();
    let start = Instant::now();
    if worker.is_none() {
        match s.spawn(lane) {
            Ok(w) => *worker = Some(w),
            Err(why) => return row(name, super::status::Status::Crash, why, 0.0),
        }
    }
    let line = serde_json::to_string(r).expect("a request serializes");
    let o = ask(worker, line, s.timeout, start);
    row(name, o.status, o.metric, o.seconds)
}

fn row(case: String, status: super::status::Status, metric: String, seconds: f64) -> Row {
    Row {
        case,
        status,
        raw: status,
        seconds,
        metric,
    }
}
