//! Helpers shared by the integration tests: every GPU render runs with the validation layer on
//! and fails on any message.
#![allow(dead_code)]

use std::io::Read;
use std::path::PathBuf;
use std::process::Stdio;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use litmus::backend::GpuOptions;
use litmus::backend::render_gpu;
use litmus::pixels::Rgba8;
use litmus::scene::{self, Prepared, Scene};

pub fn scene(toml: &str) -> Scene {
    scene::format::parse_str(toml, "test.toml", PathBuf::from(".")).expect("test scene parses")
}

pub fn prepared(toml: &str) -> Prepared {
    scene::prepare(&scene(toml)).expect("test scene prepares")
}

/// Render on the GPU with validation on; panics on any validation message.
pub fn render_prepared(p: &Prepared) -> Rgba8 {
    let opts = GpuOptions {
        validate: true,
        ..Default::default()
    };
    match render_gpu(p, &opts) {
        Ok(r) => r.image,
        Err(e) => panic!("render failed: {e}"),
    }
}

pub fn render(toml: &str) -> Rgba8 {
    render_prepared(&prepared(toml))
}

/// Linear [0,1] to 8 bits as llvmpipe converts to UNORM: x * 255 in f32, rounded to nearest,
/// ties to even (0.7 -> 178.5 -> 178).
pub fn unorm(x: f32) -> u8 {
    (x.clamp(0.0, 1.0) * 255.0).round_ties_even() as u8
}

pub fn pixels(img: &Rgba8) -> impl Iterator<Item = (u32, u32, [u8; 4])> + '_ {
    (0..img.height).flat_map(move |y| (0..img.width).map(move |x| (x, y, img.get(x, y))))
}

/// A test's fresh empty folder under the system temp dir: removed when the test passes, kept
/// when it fails (its path printed), for a look at what the failure left.
pub struct TempDir(PathBuf);

impl std::ops::Deref for TempDir {
    type Target = std::path::Path;
    fn deref(&self) -> &std::path::Path {
        &self.0
    }
}

impl AsRef<std::path::Path> for TempDir {
    fn as_ref(&self) -> &std::path::Path {
        &self.0
    }
}

impl AsRef<std::ffi::OsStr> for TempDir {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.as_os_str()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("the failed test's folder, kept: {}", self.0.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// A fresh empty directory under the system temp dir, the test's while it runs (`TempDir`).
pub fn temp_dir(tag: &str) -> TempDir {
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!(
        "litmus-test-{}-{tag}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::SeqCst)
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    TempDir(d)
}

/// Window coordinates (pixel units, y down) of a world point under the scene's camera.
pub fn project(s: &Scene, p: glam::Vec3) -> (f32, f32) {
    let (w, h) = (s.image.width as f32, s.image.height as f32);
    let clip = s.camera.projection(w / h) * s.camera.view() * p.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    ((ndc.x + 1.0) * 0.5 * w, (ndc.y + 1.0) * 0.5 * h)
}

/// The variable that lets a test whose environment is missing skip instead of failing. CI never
/// sets it; a developer without root or Chromium may (docs/conformance.md, README).
pub const ALLOW_SKIP: &str = "LITMUS_TEST_ALLOW_SKIP";

/// A test needs `what`: if `ok` is false the test fails with `how` (the package or permission to
/// get), unless LITMUS_TEST_ALLOW_SKIP=1, when it returns false and the caller skips, saying so.
pub fn require(ok: bool, what: &str, how: &str) -> bool {
    if ok {
        return true;
    }
    if std::env::var(ALLOW_SKIP).is_ok_and(|v| v == "1") {
        eprintln!("SKIPPED ({ALLOW_SKIP}=1): {what} is missing: {how}");
        return false;
    }
    panic!("{what} is missing: {how} (or set {ALLOW_SKIP}=1 to skip this test)");
}

/// SwiftShader's ICD file, from Debian's chromium package.
pub const SWIFTSHADER_ICD: &str = "/usr/lib/chromium/vk_swiftshader_icd.json";

/// lavapipe, chosen by name (with SwiftShader added it is no longer device 0).
pub fn lavapipe() -> litmus::gpu::DeviceChoice {
    litmus::gpu::DeviceChoice::Name("llvmpipe".into())
}

/// SwiftShader, chosen by name.
pub fn swiftshader() -> litmus::gpu::DeviceChoice {
    litmus::gpu::DeviceChoice::Name("SwiftShader".into())
}

/// Whether SwiftShader is here, for a test that needs it: if its ICD is absent the test fails
/// naming the package, unless LITMUS_TEST_ALLOW_SKIP=1, when it returns false and the caller
/// skips. The tests in tests/drivers see it already (its main.rs adds it to the loader before
/// any thread starts); a test elsewhere gives its command `--driver-file SWIFTSHADER_ICD`.
pub fn require_swiftshader() -> bool {
    require(
        std::path::Path::new(SWIFTSHADER_ICD).exists(),
        "SwiftShader (the second Vulkan driver)",
        &format!("apt-get install chromium (it provides {SWIFTSHADER_ICD})"),
    )
}

/// The Python that imports RenderDoc's replay module (Debian builds it for the system's).
pub const PYTHON: &str = "/usr/bin/python3";

/// Whether RenderDoc is here for a test that needs it (its library and its Python replay
/// module); as `require`, a failure naming the packages unless LITMUS_TEST_ALLOW_SKIP=1.
pub fn require_renderdoc() -> bool {
    let present = std::path::Path::new("/usr/lib/librenderdoc.so").exists()
        && std::process::Command::new(PYTHON)
            .args(["-c", "import renderdoc"])
            .output()
            .is_ok_and(|o| o.status.success());
    require(
        present,
        "RenderDoc (its library and Python replay module)",
        "apt-get install librenderdoc python3-renderdoc (.ci/run does)",
    )
}

/// A program found on PATH, as a shell would find it.
pub fn on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(name))
        .find(|p| {
            use std::os::unix::fs::PermissionsExt;
            p.metadata()
                .is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
        })
}

/// Every file below `dir` (none if it does not exist).
pub fn walk(dir: &std::path::Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

/// A file with the run-to-run varying parts (durations) blanked out.
pub fn without_durations(path: &std::path::Path) -> String {
    let t = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let name = path.file_name().unwrap().to_string_lossy();
    match name.as_ref() {
        "results.csv" => t
            .lines()
            .map(|l| {
                let f: Vec<&str> = l.splitn(4, ',').collect();
                format!("{},{},_,{}", f[0], f[1], f.get(3).unwrap_or(&""))
            })
            .collect::<Vec<_>>()
            .join("\n"),
        "junit.xml" => t
            .split("time=\"")
            .enumerate()
            .map(|(i, p)| {
                if i == 0 {
                    p.to_string()
                } else {
                    p.split_once('"')
                        .map_or(p.to_string(), |(_, r)| r.to_string())
                }
            })
            .collect(),
        "summary.json" => t
            .lines()
            .filter(|l| !l.contains("duration_s\""))
            .collect::<Vec<_>>()
            .join("\n"),
        "report.html" => t
            .split("</td><td>")
            .map(|p| {
                if p.split("</td>")
                    .next()
                    .is_some_and(|d| d.parse::<f64>().is_ok())
                {
                    p.split_once("</td>")
                        .map_or(p.to_string(), |(_, r)| r.to_string())
                } else {
                    p.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("|"),
        _ => t,
    }
}

/// What a finished child did: exit code, stderr, wall time and peak resident memory (KiB).
pub struct Measured {
    pub code: Option<i32>,
    pub stderr: String,
    pub elapsed: Duration,
    pub max_rss_kib: i64,
}

/// Run `cmd` to its end (killed after 60 s) with `stdin`, measuring it with wait4.
// The child is reaped by wait4, which std's Child does not know about.
#[allow(clippy::zombie_processes)]
pub fn run_measured(cmd: &mut std::process::Command, stdin: Stdio) -> Measured {
    let mut child = cmd
        .stdin(stdin)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut pipe = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = pipe.read_to_string(&mut s);
        s
    });
    let pid = child.id() as libc::pid_t;
    let start = Instant::now();
    let mut status = 0;
    // SAFETY: rusage is plain data, filled by wait4.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    loop {
        // SAFETY: waits for our own child, with valid pointers.
        let r = unsafe { libc::wait4(pid, &mut status, libc::WNOHANG, &mut usage) };
        if r == pid {
            break;
        }
        assert_eq!(r, 0, "wait4 failed");
        if start.elapsed() > Duration::from_secs(60) {
            child.kill().unwrap();
            panic!("{cmd:?}: hung for 60 s");
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let elapsed = start.elapsed();
    Measured {
        code: libc::WIFEXITED(status).then(|| libc::WEXITSTATUS(status)),
        stderr: reader.join().unwrap(),
        elapsed,
        max_rss_kib: usage.ru_maxrss,
    }
}

/// An APNG's frames, read with the png crate.
pub fn apng_frames(path: &std::path::Path) -> Vec<Rgba8> {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let n = reader
        .info()
        .animation_control()
        .expect("an APNG")
        .num_frames;
    let (w, h) = (reader.info().width, reader.info().height);
    let mut out = Vec::new();
    for _ in 0..n {
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (w, h), "whole frames");
        out.push(Rgba8 {
            width: w,
            height: h,
            pixels: buf[..info.buffer_size()].to_vec(),
        });
    }
    out
}

/// The litmus binary as every test runs it: under the validation layer (LITMUS_VALIDATE=1) and
/// without the variables a CI job or the runner's self-test sets (a GitLab or Slurm shard,
/// LITMUS_CONFORM_SELFTEST), so a test sees only what it sets itself. The test adds its
/// arguments, folder and environment (a later `env` or `env_remove` wins).
pub fn litmus() -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_litmus"));
    c.env("LITMUS_VALIDATE", "1");
    for v in [
        "CI_NODE_INDEX",
        "CI_NODE_TOTAL",
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_MAX",
        "SLURM_ARRAY_TASK_STEP",
        "SLURM_ARRAY_JOB_ID",
        "JOB_COMPLETION_INDEX",
        "LITMUS_CONFORM_SELFTEST",
    ] {
        c.env_remove(v);
    }
    c
}

/// `litmus ARGS` run in `dir` (see `litmus`).
pub fn litmus_in(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    litmus()
        .args(args)
        .current_dir(dir)
        .output()
        .expect("litmus runs")
}

/// `litmus ARGS` run in `dir` with the deliberate bug MUTANT (LITMUS_MUTANT: debug builds only,
/// the ones tests run).
pub fn litmus_mutant(dir: &std::path::Path, mutant: &str, args: &[&str]) -> std::process::Output {
    litmus()
        .args(args)
        .current_dir(dir)
        .env("LITMUS_MUTANT", mutant)
        .output()
        .expect("litmus runs")
}

/// `litmus ARGS` run in `dir`, which must succeed (the message shows its output).
pub fn litmus_ok(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    let o = litmus_in(dir, args);
    assert!(o.status.success(), "litmus {args:?}: {}", text(&o));
    o
}

/// A run's stdout and stderr together, for assertions and their messages.
pub fn text(o: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// The Vulkan drivers' ICD files, by the names the tests give them.
pub const LAVAPIPE_ICD: &str = "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json";

/// Google's amber: $LITMUS_AMBER, else the prebuilt one beside the checkout
/// (../shared/tools/amber/bin/amber), else `amber` on PATH.
pub fn amber() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("LITMUS_AMBER") {
        return Some(PathBuf::from(p));
    }
    let beside =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/tools/amber/bin/amber");
    if beside.is_file() {
        return Some(beside);
    }
    on_path("amber")
}

/// Whether amber is here, for a test that needs it (as `require`).
pub fn require_amber() -> bool {
    require(
        amber().is_some(),
        "amber (Google's Vulkan test-script runner)",
        "build it from github.com/google/amber (README, \"Amber scripts\"), or set LITMUS_AMBER to it",
    )
}

/// What amber said of some scripts run in one process on the driver `icd`, under the
/// validation layer: the scripts that failed, and all it printed.
pub struct AmberRun {
    pub failed: Vec<String>,
    pub output: String,
    pub code: Option<i32>,
}

/// Run amber on `scripts` (paths relative to `dir`) with the driver `icd` alone, the Khronos
/// validation layer on: a message of the layer fails the test.
pub fn run_amber(dir: &std::path::Path, icd: &str, scripts: &[String], extra: &[&str]) -> AmberRun {
    let o = std::process::Command::new(amber().expect("require_amber first"))
        .current_dir(dir)
        .env("VK_ICD_FILENAMES", icd)
        .env_remove("VK_ADD_DRIVER_FILES")
        .args(["-v", "1.2"])
        .args(extra)
        .args(scripts)
        .output()
        .expect("amber runs");
    let output = text(&o);
    assert!(
        !output.contains("validation layer"),
        "amber on {icd}: the validation layer spoke:\n{}",
        output.lines().take(20).collect::<Vec<_>>().join("\n")
    );
    // "Summary of Failures:" then one indented script a line.
    let failed = output
        .lines()
        .skip_while(|l| !l.starts_with("Summary of Failures:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .map(|l| l.trim().to_string())
        .collect();
    AmberRun {
        failed,
        output,
        code: o.status.code(),
    }
}

/// A conformance worker's configuration as a runner sends it first (conform/protocol.rs), for
/// the tests that speak to a worker themselves: its output in `dir`/o, no images kept, judged
/// by `judge`, on the first device under the validation layer with litmus's own function and
/// no pipeline cache; `adjust` changes the rest. One JSON line.
pub fn worker_config(
    dir: &std::path::Path,
    judge: litmus::judge::Judge,
    adjust: impl FnOnce(&mut litmus::conform::protocol::WorkerConfig),
) -> String {
    use litmus::conform::protocol::{GpuConfig, WorkerConfig};
    let mut c = WorkerConfig {
        out: dir.join("o"),
        scratch: None,
        images: litmus::conform::worker::ImageMode::None,
        judge,
        gpu: GpuConfig {
            validate: true,
            device: litmus::gpu::DeviceChoice::First,
            max_memory: None,
            generic_pipelines: false,
            pipeline_cache: None,
            capture: None,
            function: litmus::gpu::FunctionValue::Builtin,
        },
        reference_device: None,
        suites: Vec::new(),
        blessing: false,
        diagnose_terms: false,
    };
    adjust(&mut c);
    serde_json::to_string(&c).expect("a configuration serializes")
}
