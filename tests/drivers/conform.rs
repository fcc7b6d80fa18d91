//! The conformance runner, run as a user runs it: the whole suite against the lavapipe
//! baseline, and the runner's own behaviour on self-test cases (a failure, a crash, a hang, a
//! flake), baselines, shards and merging, and the HTML report in a real browser.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::common::{temp_dir, without_durations};

fn conform(dir: &Path, args: &[&str], selftest: bool) -> Output {
    conform_env(dir, args, selftest, &[])
}

/// `litmus conform ARGS` in `dir` with `env` (common::litmus has removed the job engines'
/// shard variables), the self-test cases added if `selftest`.
fn conform_env(dir: &Path, args: &[&str], selftest: bool, env: &[(&str, &str)]) -> Output {
    let mut c = crate::common::litmus();
    c.envs(env.iter().copied());
    c.arg("conform").args(args).current_dir(dir);
    // lavapipe unless a test names its device: tests/drivers has SwiftShader in the
    // environment (main.rs), and the default device would be whichever the loader lists first.
    if !args.contains(&"--device") {
        c.args(["--device", "llvmpipe"]);
    }
    if selftest {
        c.env("LITMUS_CONFORM_SELFTEST", "1");
    }
    c.output().expect("litmus runs")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// results.csv as (case, status) pairs.
fn statuses(out: &Path) -> Vec<(String, String)> {
    std::fs::read_to_string(out.join("results.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let mut f = l.split(',');
            (f.next().unwrap().to_string(), f.next().unwrap().to_string())
        })
        .collect()
}

fn status_of(out: &Path, case: &str) -> String {
    statuses(out)
        .into_iter()
        .find(|(c, _)| c == case)
        .map(|(_, s)| s)
        .unwrap_or_else(|| panic!("{case} not in results"))
}

fn baseline() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("conform/lavapipe-failures.csv")
}

/// The whole suite on a driver under a judge, with a baseline: the counts of ExpectedFail and
/// Skip, every other case a Pass, and the device named in summary.json.
fn whole_suite(dir: &Path, device: &str, judge: &str, baseline: &Path, fails: usize, skips: usize) {
    let out = format!("{device}-{judge}");
    let mut args = vec!["--driver-file", common::SWIFTSHADER_ICD];
    args.extend(["--device", device, "--judge", judge, "--out", &out]);
    args.extend(["--baseline", baseline.to_str().unwrap()]);
    let o = conform(dir, &args, false);
    assert!(o.status.success(), "{device} {judge}: {}", text(&o));
    let s = statuses(&dir.join(&out));
    let count = |st: &str| s.iter().filter(|(_, x)| x == st).count();
    assert_eq!(s.len(), 308);
    assert_eq!(count("ExpectedFail"), fails, "{device} {judge}");
    assert_eq!(count("Skip"), skips, "{device} {judge}: the wide images");
    assert_eq!(
        count("Pass"),
        308 - skips - fails,
        "{device} {judge}: {}",
        text(&o)
    );
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join(&out).join("summary.json")).unwrap(),
    )
    .unwrap();
    assert!(
        summary["device"].as_str().unwrap().contains(device),
        "{summary}"
    );
}

fn swiftshader_baseline() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("conform/swiftshader-failures.csv")
}

/// One driver against the other as the reference, on the cases `filters` select (all without):
/// lavapipe differs from SwiftShader beyond the spec's bounds in exactly its two known bugs,
/// and the other way round in nothing.
fn drivers_against_each_other(dir: &Path, filters: &[&str]) {
    let driver = ["--driver-file", common::SWIFTSHADER_ICD];
    let mut args = driver.to_vec();
    args.extend(["--device", "llvmpipe", "--reference-device", "SwiftShader"]);
    args.extend(["--out", "lvp-vs-ss", "--images", "none"]);
    args.extend(filters.iter().flat_map(|f| ["--filter", f]));
    let o = conform(dir, &args, false);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert_eq!(
        std::fs::read_to_string(dir.join("lvp-vs-ss/failures.csv")).unwrap(),
        "litmus.bug.noperspective_clip.borders,Fail\nlitmus.bug.noperspective_clip.near,Fail\n"
    );
    let mut args = driver.to_vec();
    args.extend(["--device", "SwiftShader", "--reference-device", "llvmpipe"]);
    args.extend(["--out", "ss-vs-lvp", "--images", "none"]);
    args.extend(filters.iter().flat_map(|f| ["--filter", f]));
    let o = conform(dir, &args, false);
    assert!(o.status.success(), "{}", text(&o));
    let passed = statuses(&dir.join("ss-vs-lvp"));
    assert!(
        passed.iter().any(|(c, _)| c.starts_with("litmus.bug.")) && passed.len() > 40,
        "{passed:?}"
    );
}

/// SwiftShader in its exact profile with its (empty) baseline; the two drivers as each other's
/// reference on the bugs, shading and material cases.
#[test]
fn the_whole_suite_passes_on_swiftshader_and_the_drivers_agree_with_each_other() {
    if !common::require_swiftshader() {
        return;
    }
    let dir = temp_dir("swiftshader");
    // SwiftShader skips two: images of 16384 and 32768 pixels exceed its 8192-pixel
    // framebuffers (maxFramebufferWidth); lavapipe skips the 32768 one.
    whole_suite(&dir, "SwiftShader", "auto", &swiftshader_baseline(), 0, 2);
    let some = ["litmus.bug.*", "litmus.shading.*", "litmus.material.*"];
    drivers_against_each_other(&dir, &some);
}

/// Both drivers judged by the spec's bounds (the verdict litmus gives a driver it does not
/// know), and each driver the other's reference on the whole suite.
#[test]
#[ignore = "tier 2 (CI): the whole suite judged by the spec on both drivers, and each the other's reference"]
fn the_whole_suite_is_inside_the_spec_bounds_on_both_drivers_and_against_each_other() {
    if !common::require_swiftshader() {
        return;
    }
    let dir = temp_dir("spec");
    whole_suite(&dir, "SwiftShader", "spec", &swiftshader_baseline(), 0, 2);
    whole_suite(&dir, "llvmpipe", "spec", &baseline(), 2, 1);
    drivers_against_each_other(&dir, &[]);
}

#[test]
fn the_whole_suite_passes_on_lavapipe_with_its_baseline() {
    let dir = temp_dir("suite");
    let o = conform(
        &dir,
        &["--baseline", baseline().to_str().unwrap(), "--out", "out"],
        false,
    );
    assert!(o.status.success(), "{}", text(&o));
    let out = dir.join("out");
    let s = statuses(&out);
    assert_eq!(s.len(), 308, "the suite the README describes");
    let count = |st: &str| s.iter().filter(|(_, x)| x == st).count();
    assert_eq!(count("ExpectedFail"), 2, "the two known lavapipe bugs");
    assert_eq!(
        count("Skip"),
        1,
        "32768-wide image: above lavapipe's maxImageDimension2D"
    );
    assert_eq!(count("Pass"), s.len() - 3, "{}", text(&o));
    for f in [
        "results.csv",
        "failures.csv",
        "junit.xml",
        "summary.json",
        "report.html",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["ok"], true);
    assert_eq!(summary["cases"], s.len());
    // Each status by its final name, and only unexpected ones counted as failures.
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.lines()
            .any(|l| l.starts_with("ExpectedFail litmus.bug.noperspective_clip.near: ")),
        "{err}"
    );
    assert!(!err.lines().any(|l| l.starts_with("Fail ")), "{err}");
    assert!(
        err.contains("308/308 done, 0 failures (2 expected)"),
        "{err}"
    );
    // duration_s is the run's wall clock (the progress line's); the cases' own, summed, beside.
    let wall = summary["duration_s"].as_f64().unwrap();
    assert!(wall > 0.0 && wall < 120.0, "{wall}");
    assert!(summary["cases_duration_s"].as_f64().unwrap() > 0.0);
    // failures.csv lists the expected failures with their raw status: ready to be the baseline.
    assert_eq!(
        std::fs::read_to_string(out.join("failures.csv")).unwrap(),
        "litmus.bug.noperspective_clip.borders,Fail\nlitmus.bug.noperspective_clip.near,Fail\n"
    );
    // Without the baseline the same run exits 1.
    let o = conform(&dir, &["--filter", "litmus.bug.*", "--out", "bare"], false);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("2 unexpected results"));
}

#[test]
fn no_rerun_leaves_a_flaky_failure_a_failure() {
    let dir = temp_dir("no-rerun");
    let args = [
        "--filter",
        "litmus.selftest.flaky",
        "--no-rerun",
        "--out",
        "a",
    ];
    let o = conform(&dir, &args, true);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert_eq!(status_of(&dir.join("a"), "litmus.selftest.flaky"), "Fail");
    assert!(!text(&o).contains("rerun of failures"), "{}", text(&o));
    // Rerun (the default), the same case is a Flake.
    let o = conform(&dir, &args[..2], true);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        status_of(&dir.join("conform-out"), "litmus.selftest.flaky"),
        "Flake"
    );
}

#[test]
fn failures_crashes_hangs_and_flakes_are_reported_and_the_run_goes_on() {
    let dir = temp_dir("selftest");
    let args = [
        "--filter",
        "litmus.selftest.*",
        "--filter",
        "litmus.raster.fan.*",
        // Generous for real cases on a loaded machine; the self-test hang has its own 1 s deadline.
        "--timeout",
        "120",
        "--jobs",
        "1",
        "--out",
        "a",
    ];
    // The scratch folders in a TMPDIR of the test's own, to see what is left in it.
    let tmp = dir.join("tmp");
    std::fs::create_dir(&tmp).unwrap();
    let o = conform_env(&dir, &args, true, &[("TMPDIR", tmp.to_str().unwrap())]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    // The crashed worker and the one killed for its timeout left nothing: the runner owns
    // every worker's scratch folder.
    let left: Vec<_> = std::fs::read_dir(&tmp)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert!(left.is_empty(), "scratch left behind: {left:?}");
    let a = dir.join("a");
    assert_eq!(status_of(&a, "litmus.selftest.fail"), "Fail");
    assert_eq!(status_of(&a, "litmus.selftest.crash"), "Crash");
    assert_eq!(status_of(&a, "litmus.selftest.sleep"), "Timeout");
    let results = std::fs::read_to_string(a.join("results.csv")).unwrap();
    let sleep = results
        .lines()
        .find(|l| l.starts_with("litmus.selftest.sleep,"))
        .unwrap();
    assert!(
        sleep.contains("no answer within 1 s"),
        "the hang's own deadline: {sleep}"
    );
    assert_eq!(status_of(&a, "litmus.selftest.flaky"), "Flake");
    // The cases after the crash and the hang still ran, in fresh workers.
    assert_eq!(status_of(&a, "litmus.raster.fan.n_37"), "Pass");
    assert_eq!(status_of(&a, "litmus.raster.fan.n_8"), "Pass");
    let failures = std::fs::read_to_string(a.join("failures.csv")).unwrap();
    assert_eq!(
        failures,
        "litmus.selftest.crash,Crash\nlitmus.selftest.fail,Fail\nlitmus.selftest.sleep,Timeout\n"
    );
    // The failing case kept its images, and the report shows them.
    for f in ["reference.png", "result.png", "diff.png"] {
        assert!(a.join("images/litmus.selftest.fail").join(f).is_file());
    }
    let junit = std::fs::read_to_string(a.join("junit.xml")).unwrap();
    assert!(
        junit.contains("tests=\"6\" failures=\"1\" errors=\"2\" skipped=\"0\""),
        "{junit}"
    );

    // With that failures.csv as the baseline, the same run is clean.
    let mut args2 = args.to_vec();
    args2.extend(["--baseline", "a/failures.csv"]);
    *args2.iter_mut().find(|s| **s == "a").unwrap() = "b";
    let o = conform(&dir, &args2, true);
    assert!(o.status.success(), "{}", text(&o));
    let b = dir.join("b");
    for c in [
        "litmus.selftest.fail",
        "litmus.selftest.crash",
        "litmus.selftest.sleep",
    ] {
        assert_eq!(status_of(&b, c), "ExpectedFail", "{c}");
    }

    // deqp-runner's rules: a case listed as Fail that crashes stays a Crash; one listed as
    // Crash that fails is an UnexpectedImprovement; both make the run exit 1.
    std::fs::write(
        dir.join("kinds.csv"),
        "litmus.selftest.crash,Fail\nlitmus.selftest.fail,Crash\n",
    )
    .unwrap();
    let o = conform(
        &dir,
        &[
            "--filter",
            "litmus.selftest.crash",
            "--filter",
            "litmus.selftest.fail",
            "--baseline",
            "kinds.csv",
            "--out",
            "k",
        ],
        true,
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let k = dir.join("k");
    assert_eq!(status_of(&k, "litmus.selftest.crash"), "Crash");
    assert_eq!(
        status_of(&k, "litmus.selftest.fail"),
        "UnexpectedImprovement"
    );

    // A baseline entry for a case that passes is an UnexpectedPass, and exits 1.
    std::fs::write(
        dir.join("stale.csv"),
        "# stale\nlitmus.raster.fan.n_8,Fail\n",
    )
    .unwrap();
    let o = conform(
        &dir,
        &[
            "--filter",
            "litmus.raster.fan.*",
            "--baseline",
            "stale.csv",
            "--out",
            "c",
        ],
        false,
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert_eq!(
        status_of(&dir.join("c"), "litmus.raster.fan.n_8"),
        "UnexpectedPass"
    );
    assert_eq!(status_of(&dir.join("c"), "litmus.raster.fan.n_37"), "Pass");
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v = Vec::new();
    for e in common::walk(dir) {
        v.push(e.strip_prefix(dir).unwrap().display().to_string());
    }
    v.sort();
    v
}

#[test]
fn merged_shards_equal_a_full_run() {
    let dir = temp_dir("shards");
    let filters = [
        "--filter",
        "litmus.lighting.spot.*",
        "--filter",
        "litmus.selftest.fail",
        "--filter",
        "litmus.raster.size.*",
    ];
    let run = |out: &str, extra: &[&str], env: &[(&str, &str)]| {
        let mut a: Vec<&str> = filters.to_vec();
        a.extend(["--images", "all", "--out", out]);
        a.extend(extra);
        conform_env(&dir, &a, true, env)
    };
    assert_eq!(run("full", &[], &[]).status.code(), Some(1));
    // Each shard as a job engine starts it, `--shard auto` reading its variables; the outputs in
    // nested folders, as CI artifacts arrive.
    type Vars<'a> = &'a [(&'a str, &'a str)];
    let engines: [(&str, &str, Vars); 3] = [
        (
            "artifacts/gitlab/shard1",
            "auto",
            &[("CI_NODE_INDEX", "1"), ("CI_NODE_TOTAL", "3")],
        ),
        (
            "artifacts/k8s/pod-1/shard2",
            "auto/3",
            &[("JOB_COMPLETION_INDEX", "1")],
        ),
        (
            "artifacts/slurm/shard3",
            "auto",
            &[
                ("SLURM_ARRAY_JOB_ID", "41"),
                ("SLURM_ARRAY_TASK_ID", "7"),
                ("SLURM_ARRAY_TASK_MIN", "5"),
                ("SLURM_ARRAY_TASK_MAX", "7"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
            ],
        ),
    ];
    for (k, (out, shard, env)) in engines.iter().enumerate() {
        let o = run(out, &["--shard", shard], env);
        assert!(
            o.status.code() == Some(0) || o.status.code() == Some(1),
            "{}",
            text(&o)
        );
        let said = String::from_utf8_lossy(&o.stderr);
        assert!(
            said.contains(&format!("--shard auto: shard {}/3 from the", k + 1)),
            "{said}"
        );
    }
    // Partly set or missing variables: refused before anything is written.
    for (env, expect) in [
        (&[("CI_NODE_INDEX", "2")][..], "CI_NODE_TOTAL is not"),
        (&[("JOB_COMPLETION_INDEX", "0")][..], "auto/N"),
        (&[][..], "no job engine"),
    ] {
        let o = run("refused", &["--shard", "auto"], env);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains(expect), "{}", text(&o));
        assert!(!dir.join("refused").exists());
    }
    let shards: Vec<usize> = engines
        .iter()
        .map(|(out, _, _)| statuses(&dir.join(out)).len())
        .collect();
    let full = statuses(&dir.join("full"));
    assert_eq!(
        shards.iter().sum::<usize>(),
        full.len(),
        "the shards partition the cases"
    );
    assert!(shards.iter().all(|&n| n > 0));
    let o = crate::common::litmus()
        .args(["conform", "merge", "merged", "artifacts"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(1),
        "the merged run has the selftest failure: {}",
        text(&o)
    );
    for f in [
        "results.csv",
        "failures.csv",
        "junit.xml",
        "summary.json",
        "report.html",
    ] {
        assert_eq!(
            without_durations(&dir.join("merged").join(f)),
            without_durations(&dir.join("full").join(f)),
            "{f} differs"
        );
    }
    let images = |d: &str| listing(&dir.join(d).join("images"));
    assert_eq!(images("merged"), images("full"));
    // --images all: reference, result, difference and the reference's caption (reference.txt)
    // for every case that ran (not the skips).
    let ran = full.iter().filter(|(_, st)| st != "Skip").count();
    assert!(ran > 10, "{ran} cases ran");
    assert_eq!(images("full").len(), 4 * ran, "{:?}", images("full"));
    for f in images("full") {
        let a = std::fs::read(dir.join("full/images").join(&f)).unwrap();
        let b = std::fs::read(dir.join("merged/images").join(&f)).unwrap();
        assert!(a == b, "image {f} differs");
    }
}

#[test]
fn the_report_references_only_existing_images_and_renders_in_a_browser() {
    let dir = temp_dir("report");
    let o = conform(
        &dir,
        &[
            "--filter",
            "litmus.selftest.fail",
            "--filter",
            "litmus.raster.fan.*",
            "--images",
            "all",
            "--out",
            "r",
        ],
        true,
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let r = dir.join("r");
    let html = std::fs::read_to_string(r.join("report.html")).unwrap();
    let srcs: Vec<&str> = html
        .split("src=\"")
        .skip(1)
        .map(|p| p.split('"').next().unwrap())
        .collect();
    assert_eq!(srcs.len(), 9, "three cases x reference, result, diff");
    for s in &srcs {
        assert!(r.join(s).is_file(), "report.html references missing {s}");
    }
    for case in [
        "litmus.selftest.fail",
        "litmus.raster.fan.n_8",
        "litmus.raster.fan.n_37",
    ] {
        assert!(
            html.contains(&format!("<td><a href=\"#{case}\">{case}</a></td>")),
            "no table row linking {case}"
        );
    }
    assert!(html.contains("<button data-status=\"Fail\">Fail (1)</button>"));
    // The failing case comes first among the images.
    let first = html.find("<section id=\"litmus.selftest.fail\"").unwrap();
    assert!(first < html.find("<section id=\"litmus.raster.fan.n_37\"").unwrap());

    let chromium = ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .find_map(|n| common::on_path(n));
    if !common::require(
        chromium.is_some(),
        "a Chromium browser on PATH (chromium, chromium-browser or google-chrome)",
        "apt-get install chromium",
    ) {
        return;
    }
    let chromium = chromium.expect("required");
    let profile = dir.join("profile");
    let mut child = Command::new(&chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(format!("file://{}", r.join("report.html").display()))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("chromium runs");
    // Never let a stuck browser hang the test suite.
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > std::time::Duration::from_secs(90) {
            let _ = child.kill();
            panic!("chromium did not finish within 90 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let o = child.wait_with_output().unwrap();
    let dom = String::from_utf8_lossy(&o.stdout);
    // The page's script records, after load, how many images decoded.
    assert!(
        dom.contains("data-images-loaded=\"9/9\""),
        "images did not load in chromium: {}",
        dom.lines().find(|l| l.contains("<body")).unwrap_or("")
    );
}

#[test]
fn list_prints_the_names_a_filter_and_a_shard_select() {
    let dir = temp_dir("list");
    let o = conform(
        &dir,
        &["--list", "--filter", "litmus.lighting.spot.cutoff_30.*"],
        false,
    );
    assert!(o.status.success());
    assert_eq!(
        String::from_utf8_lossy(&o.stdout),
        "litmus.lighting.spot.cutoff_30.flat\nlitmus.lighting.spot.cutoff_30.gouraud\nlitmus.lighting.spot.cutoff_30.phong\n"
    );
    let o = conform(&dir, &["--list", "--shard", "2/2"], false);
    let second = String::from_utf8_lossy(&o.stdout).lines().count();
    let o = conform(&dir, &["--list"], false);
    let all = String::from_utf8_lossy(&o.stdout).lines().count();
    assert_eq!(second, all / 2);
}

#[test]
fn show_prints_a_scene_file_that_check_accepts() {
    let dir = temp_dir("show");
    let o = conform(
        &dir,
        &["--show", "litmus.lighting.spot.cutoff_30.gouraud"],
        false,
    );
    assert!(o.status.success());
    let shown = String::from_utf8_lossy(&o.stdout).to_string();
    // The keys the case's table sets, spelled as a person would (scene/write.rs).
    assert!(
        shown.starts_with("# litmus.lighting.spot.cutoff_30.gouraud (compare: threshold 2)\n"),
        "{shown}"
    );
    assert!(shown.contains("\n[[light]]\ntype = \"spot\"\n"), "{shown}");
    assert!(shown.contains("cutoff = 30.0\n"), "{shown}");
    assert!(shown.contains("shading = \"gouraud\"\n"), "{shown}");
    std::fs::write(dir.join("case.toml"), &o.stdout).unwrap();
    let o = crate::common::litmus_in(&dir, &["check", "case.toml"]);
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn bad_conform_arguments_exit_2_naming_the_option() {
    let dir = temp_dir("bad-args");
    for (args, expect) in [
        (
            vec!["--filter", "nothing.*"],
            "--filter nothing.*: matches no case",
        ),
        (vec!["--shard", "3/2"], "expected K/N with 1 <= K <= N"),
        (
            vec!["--baseline", "missing.csv"],
            "--baseline missing.csv: cannot read",
        ),
        (
            vec!["--show", "litmus.nope"],
            "--show litmus.nope: no such case",
        ),
        (
            vec!["--timeout", "0"],
            "--timeout 0: expected a positive number",
        ),
    ] {
        let o = conform(&dir, &args, false);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(text(&o).contains(expect), "{args:?}: {}", text(&o));
    }
}

/// Validation messages are counted over a worker's whole life: one in pipeline creation (the
/// first thing a case does on a fresh worker) fails that case; a leak at the worker's device
/// teardown, outside any case, fails the run.
#[test]
fn validation_messages_anywhere_in_a_worker_fail_the_case_or_the_run() {
    let dir = temp_dir("worker-validation");
    let run = |misuse: &str, out: &str| {
        crate::common::litmus()
            .args(["conform", "--filter", "litmus.raster.fan.*", "--out", out])
            .current_dir(&dir)
            .env("LITMUS_VALIDATE", "1")
            .env("LITMUS_MISUSE", misuse)
            .env_remove("LITMUS_CONFORM_SELFTEST")
            .output()
            .unwrap()
    };
    let o = run("pipeline", "p");
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let rows = std::fs::read_to_string(dir.join("p/results.csv")).unwrap();
    let rows: Vec<&str> = rows.lines().skip(1).collect();
    assert_eq!(rows.len(), 2, "{rows:?}");
    for r in &rows {
        assert!(
            r.contains(",Fail,") && r.contains("validation: 1 messages"),
            "{r}"
        );
    }

    let o = run("leak", "l");
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert_eq!(status_of(&dir.join("l"), "litmus.raster.fan.n_8"), "Pass");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("l/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["ok"], false);
    let errors = summary["errors"].as_array().unwrap();
    assert!(!errors.is_empty());
    for e in errors {
        let e = e.as_str().unwrap();
        assert!(
            e.starts_with("a worker exited with code 1 at teardown: the validation layer or the leak check reported 2 message(s) outside any case"),
            "{e}"
        );
    }
    assert!(
        text(&o).contains("error(s) outside the cases"),
        "{}",
        text(&o)
    );
    let html = std::fs::read_to_string(dir.join("l/report.html")).unwrap();
    assert!(html.contains("Run error: a worker exited with code 1 at teardown"));
}

/// deqp-runner's case files (--caselist names, --skips regexes), a flakes list, a baseline
/// written from a run (--update-baseline), and `conform diff` between runs, through the CLI.
/// A folder with a caselist of three cases (one the self-test's failure, one skipped) and the
/// skips that leave one out.
fn lists(name: &str) -> crate::common::TempDir {
    let dir = temp_dir(name);
    let w = |file: &str, text: &str| std::fs::write(dir.join(file), text).unwrap();
    w(
        "cases.txt",
        "# the cases of this test\nlitmus.selftest.fail\nlitmus.lighting.spot.cutoff_30.gouraud\n\nlitmus.lighting.spot.cutoff_30.phong\nlitmus.raster.size.1x1\n",
    );
    w("skips.txt", "# slow here\nsize\\.1x1$\n");
    dir
}

/// `conform` of the caselist minus the skips into `out`, with `extra`.
fn run_lists(dir: &Path, out: &str, extra: &[&str]) -> Output {
    let mut a = vec![
        "--caselist",
        "cases.txt",
        "--skips",
        "skips.txt",
        "--out",
        out,
    ];
    a.extend(extra);
    conform(dir, &a, true)
}

#[test]
fn a_caselist_minus_its_skips_is_what_runs() {
    let dir = lists("caselist");
    let listed = |extra: &[&str]| {
        let mut a = vec!["--list", "--caselist", "cases.txt", "--skips", "skips.txt"];
        a.extend(extra);
        let o = conform(&dir, &a, true);
        assert!(o.status.success(), "{}", text(&o));
        String::from_utf8(o.stdout).unwrap()
    };
    assert_eq!(
        listed(&[]),
        "litmus.lighting.spot.cutoff_30.gouraud\nlitmus.lighting.spot.cutoff_30.phong\nlitmus.selftest.fail\n"
    );
    assert_eq!(
        listed(&["--filter", "*.phong"]),
        "litmus.lighting.spot.cutoff_30.phong\n"
    );
    let o = run_lists(&dir, "before", &[]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("litmus: note: --skips: 1 case left out"));
    assert_eq!(
        status_of(&dir.join("before"), "litmus.selftest.fail"),
        "Fail"
    );
    assert_eq!(statuses(&dir.join("before")).len(), 3);
}

#[test]
fn a_mistake_in_a_list_file_names_its_file_and_line() {
    let dir = lists("list-mistakes");
    let w = |file: &str, text: &str| std::fs::write(dir.join(file), text).unwrap();
    w(
        "bad-cases.txt",
        "litmus.selftest.fail\nlitmus.no.such.case\n",
    );
    w("bad-skips.txt", "ok\n# fine\n(unclosed\n");
    for (args, said) in [
        (
            ["--caselist", "bad-cases.txt"],
            "bad-cases.txt:2: no case named `litmus.no.such.case`",
        ),
        (
            ["--skips", "bad-skips.txt"],
            "bad-skips.txt:3: `(unclosed` is not a regular expression: unclosed group",
        ),
        (
            ["--flakes", "missing.txt"],
            "--flakes missing.txt: cannot read",
        ),
    ] {
        let o = conform(&dir, &[&args[..], &["--out", "x"]].concat(), true);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(&format!("litmus: error: {said}")), "{err}");
    }
}

#[test]
fn a_known_flake_is_reported_as_a_flake_and_fails_nothing() {
    let dir = lists("flakes");
    std::fs::write(dir.join("flakes.txt"), "selftest\\.fa\n").unwrap();
    let o = run_lists(&dir, "after", &["--flakes", "flakes.txt"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("Flake litmus.selftest.fail:"), "{err}");
    assert!(!err.contains("Fail litmus.selftest.fail"), "{err}");
    assert!(err.contains("1 known flake"), "{err}");
    let rows = std::fs::read_to_string(dir.join("after/results.csv")).unwrap();
    assert!(
        rows.contains("litmus.selftest.fail,Flake,")
            && rows.contains("known flake (flakes.txt:1): Fail"),
        "{rows}"
    );
}

#[test]
fn update_baseline_writes_this_runs_failures_over_the_cases_it_ran() {
    let dir = lists("baseline-update");
    std::fs::write(dir.join("flakes.txt"), "selftest\\.fa\n").unwrap();
    std::fs::write(
        dir.join("base.csv"),
        "litmus.other.case,Crash\nlitmus.lighting.spot.cutoff_30.phong,Fail\n",
    )
    .unwrap();
    let o = run_lists(
        &dir,
        "after",
        &["--flakes", "flakes.txt", "--update-baseline", "base.csv"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    // The cases run that failed (none: the flake is not one), those the run did not cover
    // kept, the phong case (run, passed) dropped.
    assert_eq!(
        std::fs::read_to_string(dir.join("base.csv")).unwrap(),
        "litmus.other.case,Crash\n"
    );
    let o = run_lists(&dir, "blessed", &["--update-baseline", "base2.csv"]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        std::fs::read_to_string(dir.join("base2.csv")).unwrap(),
        "litmus.selftest.fail,Fail\n"
    );
    assert!(
        run_lists(&dir, "green", &["--baseline", "base2.csv"])
            .status
            .success()
    );
}

#[test]
fn conform_diff_lists_what_moved_and_exits_1_on_a_regression() {
    let dir = lists("diff");
    std::fs::write(dir.join("flakes.txt"), "selftest\\.fa\n").unwrap();
    assert_eq!(run_lists(&dir, "before", &[]).status.code(), Some(1));
    let o = run_lists(&dir, "after", &["--flakes", "flakes.txt"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let diff = |a: &str, b: &str, json: bool| {
        let mut c = crate::common::litmus();
        c.args(["conform", "diff", a, b]).current_dir(&dir);
        if json {
            c.arg("--json");
        }
        c.output().unwrap()
    };
    let o = diff("before", "after", false);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.starts_with("3 cases before, 3 after: 0 regressions, 1 fix, 0 other changes, 0 new cases, 0 removed cases\n"),
        "{out}"
    );
    assert!(
        out.contains("Fail -> Flake         litmus.selftest.fail\n"),
        "{out}"
    );
    let o = diff("after", "before/results.csv", false);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stdout).contains("1 regression,"));
    assert!(text(&o).contains("litmus: error: 1 regression from after to before/results.csv"));
    // A new failing case is a regression; a removed one is listed.
    let full = std::fs::read_to_string(dir.join("before/results.csv")).unwrap();
    let fewer: String = full
        .lines()
        .filter(|l| !l.starts_with("litmus.selftest.fail,"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(dir.join("fewer.csv"), &fewer).unwrap();
    let o = diff("fewer.csv", "before", true);
    assert_eq!(o.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("stdout is JSON alone");
    assert_eq!(v.as_array().unwrap().len(), 1);
    assert_eq!(v[0]["case"], "litmus.selftest.fail");
    assert_eq!(v[0]["kind"], "regression");
    assert_eq!(v[0]["old"], serde_json::Value::Null);
    assert_eq!(v[0]["new"], "Fail");
    let o = diff("before", "fewer.csv", true);
    assert_eq!(o.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v[0]["kind"], "removed");
    let o = diff("before", "nowhere", false);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("nowhere: cannot read"), "{}", text(&o));
}
