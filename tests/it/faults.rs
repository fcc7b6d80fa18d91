//! Fault injection: every Vulkan creation and allocation site of every command that makes
//! Vulkan objects (render, check, info, dump with depth in PNG and EXR and with a video, gallery, bench, a
//! conformance worker) is made to fail in turn (LITMUS_FAULT_AT=N). Each failure must be one clear error
//! line and nothing else on stderr: no validation message, no leak (litmus's own check of live
//! objects and of the allocator's live allocations at device teardown, or gpu-allocator's
//! warning), no panic; and no output file.
//!
//! `cargo test` fails a sample of each command's sites: the first three (instance, messenger,
//! device), six spread over the rest, and those a bisection for the number of sites visits (the
//! last site must fail and the one after it succeed, so the counts are asserted exactly). The
//! second tier (`cargo test -- --ignored`, which CI runs) fails every site.

use crate::common;

use std::io::Write;
use std::path::Path;
use std::process::{Output, Stdio};

/// Sites of a render of the built-in scene (the figure docs/guide.md gives).
const RENDER_SITES: usize = 53;

/// What stderr may hold after an injected fault: exactly one line, the error (after the
/// `litmus: note:` lines some commands start with).
fn assert_one_error_line(tag: &str, n: usize, err: &str) {
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| !l.starts_with("litmus: note:"))
        .collect();
    assert!(
        lines.len() == 1
            && lines[0].starts_with("litmus: error:")
            && (lines[0].contains("failed") || lines[0].contains("cannot allocate")),
        "{tag} fault {n}: stderr must be one error line, found:\n{err}"
    );
}

/// No temporary file anywhere below `dir`, every frame on disk is in its frames.csv, and every
/// file frames.csv lists is on disk.
fn assert_nothing_half_written(tag: &str, n: usize, dir: &Path) {
    for e in common::walk(dir) {
        let name = e.file_name().unwrap().to_string_lossy().into_owned();
        assert!(!name.ends_with(".tmp"), "{tag} fault {n}: left {name}");
        if name == "frames.csv" {
            let manifest = std::fs::read_to_string(&e).unwrap();
            for row in manifest.lines().skip(1) {
                let file = row.split(',').nth(1).unwrap_or("");
                assert!(
                    e.parent().unwrap().join(file).is_file(),
                    "{tag} fault {n}: frames.csv lists {file}, which is not on disk"
                );
            }
        }
        if name.starts_with("frame_") || name.starts_with("depth_") {
            let manifest =
                std::fs::read_to_string(e.parent().unwrap().join("frames.csv")).unwrap_or_default();
            assert!(
                manifest.contains(&name),
                "{tag} fault {n}: {name} is not in frames.csv"
            );
        }
    }
}

fn run(dir: &Path, args: &[&str], fault: usize, stdin: Option<&str>) -> Output {
    let mut c = crate::common::litmus();
    // A worker's validation is in its configuration.
    if args.first() != Some(&"conform-worker") {
        c.arg("--validate");
    }
    c.args(args)
        .current_dir(dir)
        .env("LITMUS_FAULT_AT", fault.to_string())
        .env_remove("LITMUS_MISUSE")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .stdin(if stdin.is_some() {
            Stdio::piped()
        } else {
            Stdio::null()
        });
    let mut child = c.spawn().expect("litmus runs");
    if let Some(text) = stdin {
        child
            .stdin
            .take()
            .unwrap()
            .write_all(text.as_bytes())
            .unwrap();
    }
    child.wait_with_output().unwrap()
}

/// How many of a command's fault sites a test makes fail.
#[derive(Clone, Copy, Debug)]
enum Sweep {
    /// Every site in turn until the command succeeds.
    Every,
    /// A sample (see the top of this file).
    Sample,
}

/// Find the number of fault sites with `probe(n)`, which runs the command with site n failing,
/// checks the failure, and says whether the command succeeded instead (n beyond the last
/// site). `every` lists the sites to try in turn under Sweep::Every; under Sweep::Sample the
/// count is bisected below `max` and a sample of sites is tried.
fn sites_of(
    tag: &str,
    sweep: Sweep,
    every: impl Iterator<Item = usize>,
    max: usize,
    mut probe: impl FnMut(usize) -> bool,
) -> usize {
    match sweep {
        Sweep::Every => {
            for n in every {
                if probe(n) {
                    return n - 1;
                }
            }
            panic!("{tag}: still failing after the last fault site tried");
        }
        Sweep::Sample => {
            // Invariant: `failing` fails (or is 0), `passing` succeeds.
            let (mut failing, mut passing) = (0, max);
            assert!(
                probe(passing),
                "{tag}: still failing with site {max} failing"
            );
            while passing - failing > 1 {
                let mid = (failing + passing) / 2;
                if probe(mid) {
                    passing = mid;
                } else {
                    failing = mid;
                }
            }
            let count = failing;
            let spread = (1..=6).map(|k| (count * k / 7).max(1));
            for n in (1..=3.min(count)).chain(spread) {
                assert!(!probe(n), "{tag}: site {n} of {count} did not fail");
            }
            count
        }
    }
}

/// Make the command's sites fail as `sweep` says; returns the number of sites. `done` is a
/// file a successful run writes last; after a fault it must not exist.
fn sweep(tag: &str, args: &[&str], done: Option<&str>, sweep: Sweep) -> usize {
    sweep_sites(tag, args, done, sweep, 1..=400, 400)
}

fn sweep_sites(
    tag: &str,
    args: &[&str],
    done: Option<&str>,
    sweep: Sweep,
    every: impl Iterator<Item = usize>,
    max: usize,
) -> usize {
    let dir = common::temp_dir(tag);
    sites_of(tag, sweep, every, max, |n| {
        let o = run(&dir, args, n, None);
        let err = String::from_utf8_lossy(&o.stderr);
        if o.status.success() {
            assert!(
                err.lines().all(|l| l.starts_with("litmus: note:")),
                "{tag}: a clean run printed:\n{err}"
            );
            if let Some(d) = done {
                assert!(dir.join(d).exists(), "{tag}: no {d} after success");
                // The next probe starts from nothing again.
                let _ = std::fs::remove_file(dir.join(d));
            }
            return true;
        }
        assert_eq!(o.status.code(), Some(1), "{tag} fault {n}: {err}");
        assert_one_error_line(tag, n, &err);
        if let Some(d) = done {
            assert!(!dir.join(d).exists(), "{tag} fault {n}: wrote {d}");
        }
        assert_nothing_half_written(tag, n, &dir);
        false
    })
}

fn render_sites(s: Sweep) {
    let render = sweep(
        "render",
        &["render", "--size", "64x48", "-o", "out.png"],
        Some("out.png"),
        s,
    );
    assert_eq!(render, RENDER_SITES, "fault sites in a render");
}

#[test]
fn a_sample_of_the_sites_of_a_render_fails_cleanly() {
    render_sites(Sweep::Sample);
}

#[test]
#[ignore = "tier 2 (CI): every fault site"]
fn every_site_of_a_render_fails_cleanly() {
    render_sites(Sweep::Every);
}

fn check_and_info_sites(s: Sweep) {
    let check = sweep(
        "check",
        &["check", "--size", "64x48", "--diff", "heat.png"],
        Some("heat.png"),
        s,
    );
    assert_eq!(check, RENDER_SITES, "check renders once on the device");
    // info makes an instance only: its creation and the validation messenger's.
    let info = sweep("info", &["info"], None, s);
    assert_eq!(info, 2, "fault sites of info");
}

#[test]
fn a_sample_of_the_sites_of_check_and_info_fails_cleanly() {
    check_and_info_sites(Sweep::Sample);
}

#[test]
#[ignore = "tier 2 (CI): every fault site"]
fn every_site_of_check_and_info_fails_cleanly() {
    check_and_info_sites(Sweep::Every);
}

fn dump_sites(s: Sweep) {
    let png = sweep(
        "dump",
        &[
            "dump", "--frames", "2", "--depth", "--out", "frames", "--force",
        ],
        // frames.csv is a journal, written as frames complete: checked for half-written files.
        None,
        s,
    );
    // Three slots, each with a depth readback: more sites than a render.
    assert!(png > RENDER_SITES, "{png} sites in a dump");
    let exr = sweep(
        "dump-exr",
        &[
            "dump", "--frames", "2", "--depth", "--format", "exr", "--out", "frames", "--force",
        ],
        None,
        s,
    );
    assert_eq!(
        exr, png,
        "the EXR dump creates the same objects (float formats)"
    );
    // A video beside the frames: a dump that fails leaves neither the video nor its temporary
    // file (the encoder is told a video is complete, never assumes it).
    let video = sweep(
        "dump-video",
        &[
            "dump",
            "--frames",
            "2",
            "--depth",
            "--out",
            "frames",
            "--force",
            "--video",
            "clip.apng",
        ],
        Some("clip.apng"),
        s,
    );
    assert_eq!(video, png, "the video makes no Vulkan objects");
}

#[test]
fn a_sample_of_the_sites_of_a_dump_with_depth_fails_cleanly() {
    dump_sites(Sweep::Sample);
}

#[test]
#[ignore = "tier 2 (CI): every fault site"]
fn every_site_of_a_dump_with_depth_fails_cleanly() {
    dump_sites(Sweep::Every);
}

fn gallery_sites(s: Sweep) {
    // 3,115 sites: about 750 for the sheets' cells, then the shininess clip's 48 renders and
    // its APNG. Every one through the first cells and the first scene reloads, every 31st
    // through the sheets (the same creation sites again, one scene later each time), every
    // 97th through the clip.
    let every = (1..=90)
        .chain((91..1000).step_by(31))
        .chain((1000..8000).step_by(97));
    let n = sweep_sites(
        "gallery",
        &["gallery", "--out", "g"],
        Some("g/index.html"),
        s,
        every,
        8000,
    );
    assert!(n > 3000, "{n} sites in the gallery");
}

#[test]
fn a_sample_of_the_sites_of_the_gallery_fails_cleanly() {
    gallery_sites(Sweep::Sample);
}

#[test]
#[ignore = "tier 2 (CI): every fault site"]
fn every_site_of_the_gallery_fails_cleanly() {
    gallery_sites(Sweep::Every);
}

fn bench_sites(s: Sweep) {
    let n = sweep(
        "bench",
        &["bench", "--size", "48x48", "--frames", "1"],
        None, // bench writes no file; success is exit 0 with a clean stderr
        s,
    );
    assert!(n >= RENDER_SITES - 2, "{n} sites in bench");
}

#[test]
fn a_sample_of_the_sites_of_bench_fails_cleanly() {
    bench_sites(Sweep::Sample);
}

#[test]
#[ignore = "tier 2 (CI): every fault site"]
fn every_site_of_bench_fails_cleanly() {
    bench_sites(Sweep::Every);
}

/// A conformance worker: device creation faults are its exit 1; faults inside a case are that
/// case's Fail answer naming the failure, and the worker then tears down cleanly (exit 0).
fn worker_sites(s: Sweep) {
    let dir = common::temp_dir("worker");
    let config = crate::common::worker_config(&dir, litmus::judge::Judge::Auto, |c| {
        c.gpu.validate = true;
    });
    let input = format!("{config}\n{{\"case\":\"litmus.raster.fan.n_8\"}}\n");
    let args = ["conform-worker"];
    let n = sites_of("worker", s, 1..=200, 200, |n| {
        let o = run(&dir, &args, n, Some(&input));
        let err = String::from_utf8_lossy(&o.stderr);
        let out = String::from_utf8_lossy(&o.stdout);
        let answer: Option<serde_json::Value> = out
            .lines()
            .nth(1)
            .and_then(|l| serde_json::from_str(l).ok());
        match answer {
            None => {
                // Nothing was answered: the device could not be made.
                assert_eq!(o.status.code(), Some(1), "worker fault {n}: {err}");
                assert_one_error_line("worker", n, &err);
                false
            }
            Some(a) if a["status"] == "Pass" => {
                assert!(o.status.success() && err.is_empty(), "worker: {err}");
                true
            }
            Some(a) => {
                assert_eq!(a["status"], "Fail", "worker fault {n}: {a}");
                let metric = a["metric"].as_str().unwrap();
                assert!(
                    metric.starts_with("error: ")
                        && (metric.contains("failed") || metric.contains("cannot allocate")),
                    "worker fault {n}: {metric}"
                );
                // Torn down without a message or a leak.
                assert!(
                    o.status.success() && err.is_empty(),
                    "worker fault {n} left something behind: {err}"
                );
                false
            }
        }
    });
    assert!(n >= 10, "only {n} sites in a worker");
}

#[test]
fn a_sample_of_the_sites_of_a_conformance_worker_fails_cleanly() {
    worker_sites(Sweep::Sample);
}

#[test]
#[ignore = "tier 2 (CI): every fault site"]
fn every_site_of_a_conformance_worker_fails_cleanly() {
    worker_sites(Sweep::Every);
}

#[test]
fn no_driver_is_a_runtime_error_that_says_what_to_install() {
    let dir = common::temp_dir("nodriver");
    let o = crate::common::litmus()
        .args(["render", "-o", "out.png"])
        .current_dir(&dir)
        // The loader finds no driver at all.
        .env("VK_ICD_FILENAMES", dir.join("no-such-icd.json"))
        .env("VK_DRIVER_FILES", dir.join("no-such-icd.json"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("no Vulkan 1.3 driver found")
            && err.contains("apt-get install libvulkan1 mesa-vulkan-drivers"),
        "{err}"
    );
    assert!(!dir.join("out.png").exists());
    // The CPU backend needs no Vulkan driver at all.
    let o = crate::common::litmus()
        .args(["render", "--backend", "cpu", "-o", "cpu.png"])
        .current_dir(&dir)
        .env("VK_ICD_FILENAMES", dir.join("no-such-icd.json"))
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "the CPU model needs no Vulkan driver: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A leak is an error even without the validation layer: litmus's own ledger names it.
#[test]
fn a_leaked_object_fails_the_command_with_its_name() {
    let dir = common::temp_dir("leak");
    let o = crate::common::litmus()
        .args(["render", "--size", "32x32", "-o", "out.png"])
        .current_dir(&dir)
        .env("LITMUS_MISUSE", "leak")
        .env_remove("LITMUS_VALIDATE")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(
        err.lines().collect::<Vec<_>>(),
        [
            "litmus: leak: the device was destroyed with 1 CommandPool still alive",
            "litmus: error: Vulkan objects or memory were still alive when the device was destroyed (printed above); this is a litmus bug"
        ]
    );
    assert!(!dir.join("out.png").exists(), "no output after a leak");
}
