//! The runner's own test cases, present only with LITMUS_CONFORM_SELFTEST=1: a case that fails
//! everywhere, one that crashes its worker, one that hangs it, one that is flaky. They exercise
//! the runner's statuses, reruns, timeouts and baselines (tests/drivers/conform.rs); this module is the
//! only place that knows what they do, so the worker's real path has no test hooks.

use std::path::Path;
use std::time::Duration;

use super::Verdict;
use super::cases::{Case, SelfTest};
use crate::check::with_sentinel;
use crate::pixels::Rgba8;
use crate::scene::Prepared;

/// Environment variable that adds the self-test cases to the suite.
pub(crate) const SELFTEST_ENV: &str = "LITMUS_CONFORM_SELFTEST";

pub(crate) fn enabled() -> bool {
    std::env::var(SELFTEST_ENV).is_ok_and(|v| v == "1")
}

/// The four cases, `litmus.selftest.{fail,crash,sleep,flaky}`, made from `base` (an ordinary case
/// whose scene and method they take).
pub(crate) fn cases(base: &Case) -> Vec<Case> {
    [
        ("fail", SelfTest::Fail),
        ("crash", SelfTest::Crash),
        ("sleep", SelfTest::Sleep),
        ("flaky", SelfTest::Flaky),
    ]
    .into_iter()
    .map(|(tag, t)| Case {
        name: format!("litmus.selftest.{tag}"),
        selftest: Some(t),
        timeout: (t == SelfTest::Sleep).then_some(Duration::from_secs(1)),
        ..base.clone()
    })
    .collect()
}

/// At the start of the case in the worker: the crash and the hang happen here.
pub(crate) fn on_start(t: SelfTest) {
    match t {
        SelfTest::Crash => std::process::abort(),
        SelfTest::Sleep => std::thread::sleep(Duration::from_secs(3600)),
        SelfTest::Fail | SelfTest::Flaky => {}
    }
}

/// The reference the case is judged against, if not the CPU model's render of its own scene:
/// for `Fail`, another scene's (green materials), so it fails on every device.
pub(crate) fn reference(t: SelfTest, prepared: &Prepared) -> Option<Rgba8> {
    if t != SelfTest::Fail {
        return None;
    }
    let mut other = prepared.clone();
    for m in &mut other.materials {
        m.diffuse = [0.1, 0.9, 0.1, 1.0];
    }
    // All one alpha: a sentinel is always free.
    with_sentinel(&other)
        .ok()
        .map(|(q, _)| crate::cpu::render(&q))
}

/// After the compare: `Flaky` fails the first time it runs in `out` (a marker file remembers).
pub(crate) fn adjust(t: SelfTest, out: &Path, case: &str, verdict: &mut Verdict) {
    if t != SelfTest::Flaky {
        return;
    }
    let marker = out.join(format!(".flaky-{case}"));
    if !marker.exists() {
        let _ = std::fs::write(&marker, b"first run fails");
        verdict.pass = false;
        verdict.metric = format!("selftest: first run fails; {}", verdict.metric);
    }
}
