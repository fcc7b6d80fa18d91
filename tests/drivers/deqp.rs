//! `litmus deqp`, the dEQP protocol: through the command line (the first tier), and driven by
//! the real deqp-runner 0.24 (the second tier: a tool from crates.io, which .ci/run installs):
//! the whole suite with the lavapipe baseline equals `litmus conform`'s statuses, without it
//! the two known bugs fail with their QPA logs and images, the Mesa-style suite file runs both
//! drivers, and a crash, a hang and a flake are reported as deqp-runner reports dEQP's.

use crate::common;

use crate::common::text;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::common::{litmus_in, temp_dir};
use base64::Engine;

fn manifest(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// `case -> status` of a results.csv (litmus's or deqp-runner's: both start `case,status`).
fn statuses(file: &Path) -> BTreeMap<String, String> {
    std::fs::read_to_string(file)
        .unwrap_or_else(|e| panic!("{}: {e}", file.display()))
        .lines()
        .filter(|l| !l.starts_with("case,"))
        .map(|l| {
            let mut f = l.split(',');
            (f.next().unwrap().to_string(), f.next().unwrap().to_string())
        })
        .collect()
}

/// Every case of a QPA log: its name, its status code and the images it holds (decoded).
fn qpa_cases(qpa: &str) -> Vec<(String, String, Vec<litmus::pixels::Rgba8>)> {
    let mut out = Vec::new();
    for part in qpa.split("#beginTestCaseResult ").skip(1) {
        let (name, rest) = part.split_once('\n').unwrap();
        let xml = rest.split("#endTestCaseResult").next().unwrap();
        let mut reader = quick_xml::Reader::from_str(xml);
        let (mut status, mut images, mut in_image) = (String::new(), Vec::new(), false);
        loop {
            match reader
                .read_event()
                .unwrap_or_else(|e| panic!("{name}: bad XML: {e}"))
            {
                quick_xml::events::Event::Start(e) if e.name().as_ref() == b"Image" => {
                    in_image = true
                }
                quick_xml::events::Event::Start(e) if e.name().as_ref() == b"Result" => {
                    let code = e.try_get_attribute("StatusCode").unwrap().unwrap();
                    status = String::from_utf8(code.value.to_vec()).unwrap();
                }
                quick_xml::events::Event::Text(t) if in_image => {
                    let png = base64::engine::general_purpose::STANDARD
                        .decode::<&[u8]>(&t)
                        .unwrap();
                    images.push(litmus::pixels::decode_png(&png).unwrap());
                    in_image = false;
                }
                quick_xml::events::Event::Eof => break,
                _ => {}
            }
        }
        out.push((name.to_string(), status, images));
    }
    out
}

/// The command line as dEQP's: the status lines, DONE! with the totals, the QPA, a warning for a
/// dEQP option litmus does not take and an error for any other unknown option.
#[test]
fn litmus_deqp_speaks_deqps_command_line_stdout_and_log() {
    let dir = temp_dir("deqp-cli");
    let o = litmus_in(
        &dir,
        &[
            "--device",
            "llvmpipe",
            "deqp",
            "--deqp-case=litmus.raster.fan.*,litmus.bug.noperspective_clip.near,litmus.raster.size.32768x1,litmus.info.renderer",
            "--deqp-log-filename=log.qpa",
            "--deqp-visibility=hidden",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(
            "litmus: warning: --deqp-visibility: a dEQP option litmus deqp does not use; ignored"
        ),
        "{err}"
    );
    for (case, status) in [
        ("litmus.raster.fan.n_8", "  Pass (max_diff=0"),
        ("litmus.bug.noperspective_clip.near", "  Fail (max_diff=255"),
        (
            "litmus.raster.size.32768x1",
            "  NotSupported (needs an image side of 32768",
        ),
        ("litmus.info.renderer", "  Pass (renderer of llvmpipe"),
    ] {
        let at = out
            .find(&format!("Test case '{case}'..\n"))
            .unwrap_or_else(|| panic!("no {case}: {out}"));
        let next = out[at..].lines().nth(1).unwrap();
        assert!(next.starts_with(status), "{case}: {next}");
    }
    assert!(out.contains("\nDONE!\n\nTest run totals:\n  Passed:        3/5 (60.0%)\n  Failed:        1/5 (20.0%)\n  Not supported: 1/5 (20.0%)\n"), "{out}");
    let qpa = std::fs::read_to_string(dir.join("log.qpa")).unwrap();
    assert!(qpa.starts_with("#sessionInfo releaseName litmus-"), "{qpa}");
    assert!(qpa.contains("#sessionInfo renderer \"llvmpipe"));
    assert!(qpa.contains("\n#beginSession\n") && qpa.trim_end().ends_with("#endSession"));
    let cases = qpa_cases(&qpa);
    assert_eq!(cases.len(), 5);
    for (name, status, images) in &cases {
        match name.as_str() {
            "litmus.bug.noperspective_clip.near" => {
                assert_eq!(status, "Fail");
                // Result, Reference, ErrorMask: the case's 160x120 images.
                assert_eq!(images.len(), 3, "{name}");
                assert!(images.iter().all(|i| (i.width, i.height) == (160, 120)));
                assert_ne!(
                    images[0], images[1],
                    "the device's image is not the model's"
                );
            }
            "litmus.raster.size.32768x1" => assert_eq!(status, "NotSupported"),
            _ => assert_eq!((status.as_str(), images.len()), ("Pass", 0), "{name}"),
        }
    }
    assert!(qpa.contains("<Text>llvmpipe (LLVM"), "the renderer's text");
    // No image folders are left beside the log.
    assert!(!dir.join("images").exists());

    // A mistake that is not a dEQP option is an error, as elsewhere.
    let o = litmus_in(&dir, &["deqp", "--deqp-case=x", "--frobnicate"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    // Without images the log has none; device ids count from 1.
    let o = litmus_in(
        &dir,
        &[
            "deqp",
            "--deqp-vk-device-id=1",
            "--deqp-case=litmus.bug.noperspective_clip.near",
            "--deqp-log-images=disable",
            "--deqp-log-filename=plain.qpa",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let plain = std::fs::read_to_string(dir.join("plain.qpa")).unwrap();
    assert_eq!(qpa_cases(&plain)[0].2.len(), 0);
    let o = litmus_in(&dir, &["deqp", "--deqp-vk-device-id=9", "--deqp-case=x"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

/// The case list as dEQP writes it, and the one examples/ci/mesa/ keeps, are the suite's cases.
#[test]
fn the_txt_caselist_and_the_mesa_caselist_are_the_suite() {
    let dir = temp_dir("deqp-caselist");
    let o = litmus_in(&dir, &["deqp", "--deqp-runmode=txt-caselist"]);
    assert!(o.status.success(), "{}", text(&o));
    let written = std::fs::read_to_string(dir.join("litmus-cases.txt")).unwrap();
    assert!(
        written.starts_with("GROUP: litmus\nGROUP: litmus.bug\n"),
        "{written}"
    );
    let tests: Vec<&str> = written
        .lines()
        .filter_map(|l| l.strip_prefix("TEST: "))
        .collect();
    let listed = litmus_in(&dir, &["conform", "--list"]);
    let listed = String::from_utf8(listed.stdout).unwrap();
    assert_eq!(tests, listed.lines().collect::<Vec<_>>());
    assert_eq!(tests.len(), 308);
    let kept = std::fs::read_to_string(manifest("examples/ci/mesa/litmus-cases.txt")).unwrap();
    assert_eq!(
        kept, listed,
        "examples/ci/mesa/litmus-cases.txt is stale: regenerate it with `litmus conform --list`"
    );
}

/// `conform` makes deqp-runner's driver checks and takes its fractions.
#[test]
fn conform_checks_the_driver_and_runs_fractions() {
    let dir = temp_dir("deqp-checks");
    let o = litmus_in(
        &dir,
        &[
            "--device",
            "llvmpipe",
            "conform",
            "--renderer-check",
            "SwiftShader",
            "--out",
            "o",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).contains("--renderer-check SwiftShader: the device says `llvmpipe"),
        "{}",
        text(&o)
    );
    assert!(!dir.join("o").exists(), "nothing ran");
    std::fs::write(dir.join("exts.txt"), "VK_KHR_swapchain\n").unwrap();
    let o = litmus_in(
        &dir,
        &[
            "--device",
            "llvmpipe",
            "conform",
            "--extensions-check",
            "exts.txt",
            "--out",
            "o",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("unexpected [\"VK_"), "{}", text(&o));
    let o = litmus_in(
        &dir,
        &[
            "--device",
            "llvmpipe",
            "conform",
            "--renderer-check",
            "llvmpipe",
            "--version-check",
            "^Vulkan 1\\.3",
            "--fraction",
            "10",
            "--fraction-start",
            "3",
            "--out",
            "f",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let s = statuses(&dir.join("f/results.csv"));
    // Cases 3, 13, ..., 303 of the 308.
    assert_eq!(s.len(), 31);
    let all = String::from_utf8(litmus_in(&dir, &["conform", "--list"]).stdout).unwrap();
    let third = all.lines().nth(2).unwrap();
    assert!(s.contains_key(third), "{third}");
}

fn deqp_runner() -> Option<PathBuf> {
    let found = common::on_path("deqp-runner");
    common::require(
        found.is_some(),
        "deqp-runner",
        "cargo install --locked deqp-runner --version 0.24.0",
    )
    .then(|| found.unwrap())
}

fn run_deqp_runner(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Output {
    let runner = deqp_runner().expect("checked by the caller");
    Command::new(runner)
        .args(args)
        .current_dir(dir)
        .envs(env.iter().copied())
        .env_remove("LITMUS_VALIDATE")
        .output()
        .expect("deqp-runner runs")
}

/// The summary line deqp-runner prints last before its slowest tests.
fn summary(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .rfind(|l| l.starts_with("Pass: "))
        .unwrap_or("")
        .to_string()
}

#[test]
#[ignore = "tier 2 (CI): the real deqp-runner, from crates.io"]
fn deqp_runner_runs_the_suite_as_litmus_conform_does() {
    if deqp_runner().is_none() {
        return;
    }
    let dir = temp_dir("deqp-runner");
    let bin = env!("CARGO_BIN_EXE_litmus");
    let cases = manifest("examples/ci/mesa/litmus-cases.txt");
    let baseline = manifest("conform/lavapipe-failures.csv");
    let (cases, baseline) = (cases.to_str().unwrap(), baseline.to_str().unwrap());
    // With the baseline: exit 0, the statuses `litmus conform` gives.
    let o = run_deqp_runner(
        &dir,
        &[
            "run",
            "--deqp",
            bin,
            "--caselist",
            cases,
            "--output",
            "with",
            "--baseline",
            baseline,
            "--jobs",
            "2",
            "--renderer-check",
            "llvmpipe",
            "--",
            "deqp",
            "--device",
            "llvmpipe",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", text(&o));
    eprintln!("deqp-runner, lavapipe baseline: {}", summary(&o));
    let conform = litmus_in(
        &dir,
        &[
            "--device",
            "llvmpipe",
            "conform",
            "--baseline",
            baseline,
            "--out",
            "conform",
        ],
    );
    assert!(conform.status.success(), "{}", text(&conform));
    assert_eq!(
        statuses(&dir.join("with/results.csv")),
        statuses(&dir.join("conform/results.csv"))
    );
    // Without it: exit 1, the two known bugs fail, with their QPA logs and images kept.
    let o = run_deqp_runner(
        &dir,
        &[
            "run",
            "--deqp",
            bin,
            "--caselist",
            cases,
            "--output",
            "without",
            "--jobs",
            "2",
            "--",
            "deqp",
            "--device",
            "llvmpipe",
        ],
        &[],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    eprintln!("deqp-runner, no baseline: {}", summary(&o));
    assert_eq!(
        std::fs::read_to_string(dir.join("without/failures.csv")).unwrap(),
        "litmus.bug.noperspective_clip.borders,Fail\nlitmus.bug.noperspective_clip.near,Fail\n"
    );
    for bug in ["borders", "near"] {
        let name = format!("litmus.bug.noperspective_clip.{bug}");
        let qpa = std::fs::read_to_string(dir.join(format!("without/{name}.qpa"))).unwrap();
        let cases = qpa_cases(&qpa);
        let (_, status, images) = cases.iter().find(|(n, ..)| *n == name).unwrap();
        assert_eq!((status.as_str(), images.len()), ("Fail", 3), "{name}");
    }
}

#[test]
#[ignore = "tier 2 (CI): the real deqp-runner, from crates.io"]
fn the_mesa_suite_file_runs_both_drivers_side_by_side() {
    if deqp_runner().is_none() || !common::require_swiftshader() {
        return;
    }
    let dir = temp_dir("deqp-suite");
    // The example names the installed binary; this run names the one just built.
    let toml = std::fs::read_to_string(manifest("examples/ci/mesa/litmus.toml"))
        .unwrap()
        .replace("/usr/local/bin/litmus", env!("CARGO_BIN_EXE_litmus"));
    std::fs::write(dir.join("litmus.toml"), toml).unwrap();
    let o = Command::new(deqp_runner().unwrap())
        .args(["suite", "--suite"])
        .arg(dir.join("litmus.toml"))
        .args(["--output"])
        .arg(dir.join("results"))
        .args(["--jobs", "2"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env_remove("LITMUS_VALIDATE")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    eprintln!(
        "deqp-runner suite, lavapipe and SwiftShader: {}",
        summary(&o)
    );
    let s = statuses(&dir.join("results/results.csv"));
    assert_eq!(s.len(), 616);
    let count = |prefix: &str, status: &str| {
        s.iter()
            .filter(|(c, st)| c.starts_with(prefix) && *st == status)
            .count()
    };
    // lavapipe: its two bugs expected; SwiftShader: everything passes but its two skips.
    assert_eq!(count("litmus.", "ExpectedFail"), 2);
    assert_eq!(count("litmus.", "Skip"), 1);
    assert_eq!(count("swiftshader-litmus.", "Pass"), 306);
    assert_eq!(count("swiftshader-litmus.", "Skip"), 2);
    assert!(!text(&o).contains("ERROR"), "{}", text(&o));
}

#[test]
#[ignore = "tier 2 (CI): the real deqp-runner, from crates.io"]
fn a_crash_a_hang_and_a_flake_are_reported_and_the_rest_still_runs() {
    if deqp_runner().is_none() {
        return;
    }
    let dir = temp_dir("deqp-crash");
    let cases = [
        "litmus.raster.fan.n_8",
        "litmus.selftest.crash",
        "litmus.raster.fan.n_37",
        "litmus.selftest.sleep",
        "litmus.selftest.flaky",
        "litmus.selftest.fail",
        "litmus.shading.flat.first_vertex_plane",
    ];
    std::fs::write(dir.join("cases.txt"), cases.join("\n")).unwrap();
    let o = run_deqp_runner(
        &dir,
        &[
            "run",
            "--deqp",
            env!("CARGO_BIN_EXE_litmus"),
            "--caselist",
            "cases.txt",
            "--output",
            "out",
            "--jobs",
            "1",
            "--timeout",
            "3",
            "--",
            "deqp",
            "--device",
            "llvmpipe",
        ],
        &[("LITMUS_CONFORM_SELFTEST", "1")],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let s = statuses(&dir.join("out/results.csv"));
    assert_eq!(s["litmus.selftest.crash"], "Crash");
    assert_eq!(s["litmus.selftest.sleep"], "Timeout");
    assert_eq!(s["litmus.selftest.flaky"], "Flake");
    assert_eq!(s["litmus.selftest.fail"], "Fail");
    // The cases after the crash and the hang ran, in new processes.
    assert_eq!(s["litmus.raster.fan.n_8"], "Pass");
    assert_eq!(s["litmus.raster.fan.n_37"], "Pass");
    // A name no case has is a failure, not silence.
    assert_eq!(s["litmus.shading.flat.first_vertex_plane"], "Fail");
}
