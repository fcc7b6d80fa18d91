//! Fault injection for the tests: with LITMUS_FAULT_AT=N in the environment, the N-th Vulkan
//! creation or allocation the process makes fails with ERROR_OUT_OF_DEVICE_MEMORY, so a test can
//! make every site fail in turn and check the error and the teardown (no leaked object). Without
//! the variable this is one relaxed atomic load per site.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

use ash::vk;

static HITS: AtomicU64 = AtomicU64::new(0);

fn fail_at() -> Option<u64> {
    static AT: OnceLock<Option<u64>> = OnceLock::new();
    *AT.get_or_init(|| {
        std::env::var("LITMUS_FAULT_AT")
            .ok()
            .and_then(|v| v.parse().ok())
    })
}

/// A creation or allocation site: fails if it is the one LITMUS_FAULT_AT names.
pub(crate) fn point(what: &str) -> Result<(), vk::Result> {
    let Some(at) = fail_at() else { return Ok(()) };
    let hit = HITS.fetch_add(1, Ordering::Relaxed) + 1;
    if hit == at {
        super::trace::trace!("fault injected at site {hit}: {what}");
        log::debug!("fault injected at site {hit}: {what}");
        return Err(vk::Result::ERROR_OUT_OF_DEVICE_MEMORY);
    }
    Ok(())
}

/// Deliberate API misuse for the tests, named by LITMUS_MISUSE (comma-separated): `pipeline`
/// makes every graphics pipeline invalid for the validation layer (lineWidth 0 without the
/// wideLines feature; drivers ignore it for triangles), `leak` leaves the renderer's command
/// pool alive at teardown. They prove that a message in pipeline creation and a leak at device
/// destruction are caught where they happen. Read once; without the variable, always false.
pub(crate) fn misuse(what: &str) -> bool {
    static MISUSE: OnceLock<Vec<String>> = OnceLock::new();
    MISUSE
        .get_or_init(|| {
            std::env::var("LITMUS_MISUSE")
                .map(|v| v.split(',').map(|s| s.trim().to_string()).collect())
                .unwrap_or_default()
        })
        .iter()
        .any(|m| m == what)
}

/// `LITMUS_CRASH_CASE=PART[@exact|@spec]`, for the tests: a conformance worker aborts when it
/// starts a case whose name holds PART, as a driver that crashes on it; with `@exact` only
/// when the case is judged exactly (`auto` or `exact`), with `@spec` only by the spec's bounds.
/// A crash met in the exact run and not in the spec's rerun is what must stay a finding.
/// `exactly`: the case is judged exactly (the worker's `--judge` is not `spec`).
pub(crate) fn crash_case(case: &str, exactly: bool) {
    let Ok(v) = std::env::var("LITMUS_CRASH_CASE") else {
        return;
    };
    let (part, when) = v.split_once('@').unwrap_or((&v, ""));
    let judged = match when {
        "exact" => exactly,
        "spec" => !exactly,
        _ => true,
    };
    if judged && !part.is_empty() && case.contains(part) {
        std::process::abort();
    }
}

/// `LITMUS_FLAKY_CASE=PART`, for the tests: true the first time a conformance worker judges an
/// image of a case whose name holds PART, which it then spoils, as a device that draws one frame
/// wrong; the image rendered again must pass, and the fuzzer count a flake, not a finding.
pub(crate) fn flaky_once(case: &str) -> bool {
    static SPOILED: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());
    let Ok(part) = std::env::var("LITMUS_FLAKY_CASE") else {
        return false;
    };
    let mut spoiled = SPOILED.lock().unwrap_or_else(|p| p.into_inner());
    if part.is_empty() || !case.contains(&part) || spoiled.iter().any(|c| c == case) {
        return false;
    }
    spoiled.push(case.to_string());
    true
}

/// LITMUS_STALL_LOADING=CASE, for the tests: a conformance worker stops answering while it
/// loads that case's files, as on a stuck network file system; the runner's per-case timeout
/// must end it and report the case (docs/security.md). `*SUFFIX`: every case ending so (a
/// grade's `*@nonfinite`, whose name depends on the worst pixel).
pub(crate) fn stall_loading(case: &str) {
    let stalls = |c: String| match c.strip_prefix('*') {
        Some(suffix) => case.ends_with(suffix),
        None => c == case,
    };
    if std::env::var("LITMUS_STALL_LOADING").is_ok_and(stalls) {
        loop {
            std::thread::sleep(std::time::Duration::from_secs(3600));
        }
    }
}
