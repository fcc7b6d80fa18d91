//! Files from people you do not trust (docs/security.md), beyond the bad-input corpus: an input
//! that never ends, a process under an address-space limit, the shard folders every merge reads
//! back, blessing golden images only inside the suite and never through a link, and a worker
//! stuck loading a case. Each run is measured: exit code, message, wall time and peak resident
//! memory (wait4).

use std::os::unix::fs::symlink;
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use crate::common::{Measured, run_measured, temp_dir};

/// The command `litmus ARGS` in `dir`, to be measured.
fn command(dir: &Path, args: &[&str]) -> Command {
    let mut c = crate::common::litmus();
    c.args(args).current_dir(dir);
    c
}

/// Exit code, a message line, under 5 s, under `mib` of peak memory.
fn assert_refused(m: &Measured, code: i32, said: &str, mib: i64) {
    eprintln!(
        "exit {:?} in {:.3} s, peak {} MiB: {said}",
        m.code,
        m.elapsed.as_secs_f64(),
        m.max_rss_kib >> 10
    );
    assert_eq!(m.code, Some(code), "{}", m.stderr);
    assert!(
        m.stderr
            .lines()
            .any(|l| l.starts_with("litmus: ") && l.contains(said)),
        "no line says `{said}`:\n{}",
        m.stderr
    );
    assert!(!m.stderr.contains("panicked"), "{}", m.stderr);
    assert!(m.elapsed < Duration::from_secs(5), "{:?}", m.elapsed);
    assert!(m.max_rss_kib < mib << 10, "{} MiB", m.max_rss_kib >> 10);
}

/// Standard input that never ends (/dev/zero as the scene): cut at the scene file's bound.
#[test]
fn an_endless_input_is_cut_at_its_bound() {
    let dir = temp_dir("endless");
    let zero = std::fs::File::open("/dev/zero").unwrap();
    let m = run_measured(
        &mut command(&dir, &["render", "-", "-o", "out.png"]),
        zero.into(),
    );
    assert_refused(&m, 2, "<stdin>: more than 16.0 MiB", 128);
    assert!(!dir.join("out.png").exists());
}

/// A conformance worker's input that never ends (/dev/zero, no newline): its first line is cut
/// at the configuration's bound, an input error, without reading on.
#[test]
fn a_worker_s_endless_input_is_cut_at_its_bound() {
    let dir = temp_dir("endless-worker");
    let zero = std::fs::File::open("/dev/zero").unwrap();
    let m = run_measured(&mut command(&dir, &["conform-worker"]), zero.into());
    assert_refused(
        &m,
        2,
        "worker: a line of its input runs past 67108864 bytes",
        256,
    );
}

/// `ulimit -v`: the budget becomes a quarter of the limit, so what would have aborted the
/// process in an allocation is refused first with a message, and what fits still loads.
#[test]
fn under_an_address_space_limit_big_inputs_are_refused_not_aborted() {
    let dir = temp_dir("rlimit");
    // 100 MiB of mesh (sparse: the size decides), over 1/8 of a 2 GiB limit's 512 MiB budget.
    std::fs::File::create(dir.join("big.obj"))
        .unwrap()
        .set_len(100 << 20)
        .unwrap();
    std::fs::write(
        dir.join("big.toml"),
        "[[light]]\n[[object]]\nmesh = \"big.obj\"\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("small.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("small.toml"),
        "[[light]]\n[[object]]\nmesh = \"small.obj\"\n",
    )
    .unwrap();
    // 8M triangles, about 1 GiB, over the same budget.
    std::fs::write(
        dir.join("sphere.toml"),
        "[[light]]\n[[object]]\nmesh = { sphere = { stacks = 2000, slices = 2000 } }\n",
    )
    .unwrap();
    let limited = |args: &[&str]| {
        let mut c = command(&dir, args);
        // SAFETY: setrlimit is async-signal-safe; the child calls nothing else before exec.
        unsafe {
            c.pre_exec(|| {
                let r = libc::rlimit {
                    rlim_cur: 2 << 30,
                    rlim_max: 2 << 30,
                };
                if libc::setrlimit(libc::RLIMIT_AS, &r) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            })
        };
        run_measured(&mut c, Stdio::null())
    };
    let m = limited(&["lint", "big.toml"]);
    assert_refused(
        &m,
        2,
        "./big.obj: 100.0 MiB, over the 64.0 MiB a mesh file may have (1/8 of the memory budget of 512.0 MiB, a quarter of the address-space limit, ulimit -v",
        128,
    );
    let m = limited(&["lint", "sphere.toml"]);
    assert_refused(
        &m,
        2,
        "7996000 triangles need about 1.0 GiB, over the memory budget of 0.5 GiB",
        128,
    );
    let m = limited(&["lint", "small.toml"]);
    assert_eq!(m.code, Some(0), "{}", m.stderr);
}

/// A suite of one golden case whose reference is `image`, in `dir/suite`.
fn golden_suite(dir: &Path, image: &str) -> std::path::PathBuf {
    let suite = dir.join("suite");
    std::fs::create_dir_all(&suite).unwrap();
    std::fs::write(
        suite.join("case.toml"),
        format!(
            "[image]\nwidth = 32\nheight = 24\n[[light]]\n[[object]]\nmesh = {{ cube = {{}} }}\n[expect.reference]\nimage = \"{image}\"\n"
        ),
    )
    .unwrap();
    suite
}

fn bless(dir: &Path) -> Measured {
    let mut c = command(
        dir,
        &[
            "--device",
            "llvmpipe",
            "conform",
            "--suite",
            "suite",
            "--no-builtin",
            "--update-references",
            "--out",
            "out",
        ],
    );
    run_measured(&mut c, Stdio::null())
}

#[test]
fn blessing_writes_inside_the_suite_only_and_never_through_a_link() {
    // Missing folders inside the suite are made, and the image is written there.
    let dir = temp_dir("bless-inside");
    let suite = golden_suite(&dir, "golden/new/case.png");
    let m = bless(&dir);
    assert_eq!(m.code, Some(0), "{}", m.stderr);
    let png = std::fs::read(suite.join("golden/new/case.png")).unwrap();
    assert_eq!(litmus::pixels::decode_png(&png).unwrap().width, 32);

    // An absolute path outside: refused when the suite is loaded, nothing written there.
    let dir = temp_dir("bless-absolute");
    let outside = temp_dir("bless-target").join("blessed.png");
    golden_suite(&dir, outside.to_str().unwrap());
    let m = bless(&dir);
    assert_refused(&m, 2, "outside the suite folder suite", 256);
    assert!(!outside.exists(), "wrote {}", outside.display());
    assert!(!dir.join("out").exists(), "the run started");

    // A link inside the suite to another file of it: the link resolves inside, so the case
    // loads, but blessing refuses to write through it, and the file it points to is unchanged.
    let dir = temp_dir("bless-link");
    let suite = golden_suite(&dir, "golden.png");
    std::fs::write(suite.join("other.png"), b"not touched").unwrap();
    symlink("other.png", suite.join("golden.png")).unwrap();
    let m = bless(&dir);
    assert_eq!(m.code, Some(1), "{}", m.stderr);
    let results = std::fs::read_to_string(dir.join("out/results.csv")).unwrap();
    assert!(
        results.contains("user.case,Fail") && results.contains("is a symbolic link"),
        "{results}"
    );
    assert_eq!(
        std::fs::read(suite.join("other.png")).unwrap(),
        b"not touched"
    );
    assert!(
        std::fs::symlink_metadata(suite.join("golden.png"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
}

/// A worker that stops answering while it loads a case's files (a stuck network file system,
/// LITMUS_STALL_LOADING) is stopped by the per-case timeout; the case is a Timeout and the run
/// goes on with the next case in a fresh worker.
#[test]
fn a_worker_stuck_loading_a_case_is_stopped_by_the_timeout() {
    let dir = temp_dir("stall");
    let suite = dir.join("suite");
    std::fs::create_dir_all(&suite).unwrap();
    for name in ["a_stuck", "b_fine"] {
        std::fs::write(
            suite.join(format!("{name}.toml")),
            "[image]\nwidth = 32\nheight = 24\n[[light]]\n[[object]]\nmesh = { cube = {} }\n",
        )
        .unwrap();
    }
    let mut c = command(
        &dir,
        &[
            "--device",
            "llvmpipe",
            "conform",
            "--suite",
            "suite",
            "--no-builtin",
            "--timeout",
            "2",
            "--jobs",
            "1",
            "--no-rerun",
            "--out",
            "out",
        ],
    );
    c.env("LITMUS_STALL_LOADING", "user.a_stuck");
    let m = run_measured(&mut c, Stdio::null());
    assert_eq!(m.code, Some(1), "{}", m.stderr);
    let results = std::fs::read_to_string(dir.join("out/results.csv")).unwrap();
    assert!(
        results.contains("user.a_stuck,Timeout") && results.contains("no answer within 2 s"),
        "{results}"
    );
    assert!(results.contains("user.b_fine,Pass"), "{results}");
    eprintln!(
        "stalled worker: the run took {:.2} s",
        m.elapsed.as_secs_f64()
    );
    assert!(m.elapsed < Duration::from_secs(20), "{:?}", m.elapsed);
}

/// A shard's folder arrives as a CI artifact: what the merges read back (results.csv,
/// summary.json, frames.csv, findings.json) is read as any untrusted file, so a part whose
/// report is a 2 GiB file or a FIFO is refused by name, quickly, before OUT is written.
#[test]
fn every_merge_reads_its_parts_as_untrusted_files() {
    let dir = temp_dir("merge-parts");
    let huge = |path: &Path| {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::File::create(path)
            .unwrap()
            .set_len(2 << 30)
            .unwrap();
    };
    huge(&dir.join("conform/results.csv"));
    huge(&dir.join("dump/frames.csv"));
    std::fs::write(dir.join("dump/dump.json"), "{}").unwrap();
    huge(&dir.join("fuzz/findings.json"));
    // A results.csv that is fine beside a summary.json that is a FIFO: opening it must not wait.
    std::fs::create_dir_all(dir.join("fifo")).unwrap();
    std::fs::write(
        dir.join("fifo/results.csv"),
        "case,status,duration,metric\n",
    )
    .unwrap();
    let fifo = std::ffi::CString::new(dir.join("fifo/summary.json").to_str().unwrap()).unwrap();
    // SAFETY: a valid NUL-terminated path; mkfifo only creates a file.
    let made = unsafe { libc::mkfifo(fifo.as_ptr(), 0o600) };
    assert_eq!(made, 0);
    for (args, said) in [
        (
            &["conform", "merge", "out1", "conform"][..],
            "conform/results.csv: 2.0 GiB, over the",
        ),
        (
            &["dump", "merge", "out2", "dump"][..],
            "dump/dump.json: not a litmus dump fingerprint",
        ),
        (
            &["fuzz", "merge", "out3", "fuzz"][..],
            "fuzz/findings.json: 2.0 GiB, over the",
        ),
        (
            &["conform", "merge", "out4", "fifo"][..],
            "fifo/summary.json: is a FIFO (named pipe), not a file",
        ),
    ] {
        let m = run_measured(&mut command(&dir, args), Stdio::null());
        assert_refused(&m, 2, said, 128);
        assert!(!dir.join(args[2]).exists(), "{args:?} wrote {}", args[2]);
    }
    // The dump's fingerprint read, its manifest is next: 2 GiB is refused the same way.
    let print = crate::common::litmus()
        .args(["dump", "--frames", "2", "--size", "8x8", "--out", "real"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(print.status.success(), "{print:?}");
    std::fs::copy(dir.join("real/dump.json"), dir.join("dump/dump.json")).unwrap();
    let m = run_measured(
        &mut command(&dir, &["dump", "merge", "out5", "dump"]),
        Stdio::null(),
    );
    assert_refused(&m, 2, "dump/frames.csv: 2.0 GiB, over the", 128);
}
