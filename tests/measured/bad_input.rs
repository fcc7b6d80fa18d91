//! The corpus of bad inputs in tests/bad/ (cases.tsv: name, arguments, exit code, text the
//! message must contain): each gives its exit code and message, with no panic, no hang, no
//! validation message, and nothing written at the output path, in under 5 s and with a peak
//! resident memory (the child's, from wait4) under 512 MiB.

use crate::common;

use std::os::unix::fs::symlink;
use std::path::Path;
use std::process::Stdio;
use std::time::Duration;

use crate::common::run_measured;

/// The files git cannot hold, made in each case's folder: FIFOs, symbolic links (to a device,
/// out of a suite), a 3 GiB sparse file; and the suite whose one case is alphas_256.toml (a
/// copy made here, so the corpus holds the 256 materials once).
fn make_special_files(dir: &Path) {
    std::fs::create_dir_all(dir.join("suites/alphas_256")).unwrap();
    std::fs::copy(
        dir.join("alphas_256.toml"),
        dir.join("suites/alphas_256/case.toml"),
    )
    .unwrap();
    for fifo in ["fifo.obj", "fifo.mtl", "suites/mesh_fifo/fifo.obj"] {
        let c = std::ffi::CString::new(dir.join(fifo).to_str().unwrap()).unwrap();
        // SAFETY: a valid NUL-terminated path.
        let made = unsafe { libc::mkfifo(c.as_ptr(), 0o644) };
        assert_eq!(made, 0, "mkfifo {fifo}");
    }
    symlink("/dev/zero", dir.join("zero.obj")).unwrap();
    symlink("../../tri.obj", dir.join("suites/mesh_link/link.obj")).unwrap();
    symlink("../../good.png", dir.join("suites/golden_link/golden.png")).unwrap();
    symlink("../../good.toml", dir.join("suites/case_link/case.toml")).unwrap();
    std::fs::File::create(dir.join("sparse.obj"))
        .unwrap()
        .set_len(3 << 30)
        .unwrap();
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}

/// Rows of tests/bad/cases.tsv (docs/guide.md and docs/errors.md give this figure).
const BAD_INPUTS: usize = 113;

#[test]
fn every_bad_input_in_the_corpus_is_reported_and_harmless() {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad");
    let table = std::fs::read_to_string(corpus.join("cases.tsv")).unwrap();
    let mut count = 0;
    let mut failures = Vec::new();
    let (mut slowest, mut largest) = (Duration::ZERO, 0);
    for line in table
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let f: Vec<&str> = line.split('\t').collect();
        let (name, args, code, expect) = (
            f[0],
            f[1],
            f[2].parse::<i32>().unwrap(),
            f.get(3).copied().unwrap_or(""),
        );
        let dir = common::temp_dir(name);
        copy_dir(&corpus, &dir);
        // Two small PNGs for the compare cases.
        let mut a = litmus::pixels::Rgba8::new(4, 3);
        a.put(1, 1, [200, 10, 10, 255]);
        a.write_png(&dir.join("good.png")).unwrap();
        litmus::pixels::Rgba8::new(3, 4)
            .write_png(&dir.join("other.png"))
            .unwrap();
        make_special_files(&dir);
        let before: Vec<String> = list(&dir);
        let m = run_measured(
            crate::common::litmus()
                .args(args.split_whitespace())
                .current_dir(&dir)
                .env("LITMUS_VALIDATE", "1"),
            Stdio::null(),
        );
        eprintln!(
            "{name}: exit {:?} in {:.3} s, peak {} MiB",
            m.code,
            m.elapsed.as_secs_f64(),
            m.max_rss_kib >> 10
        );
        let err = &m.stderr;
        count += 1;
        slowest = slowest.max(m.elapsed);
        largest = largest.max(m.max_rss_kib);
        let mut problems = Vec::new();
        if m.elapsed > Duration::from_secs(5) {
            problems.push(format!("took {:.1} s", m.elapsed.as_secs_f64()));
        }
        if m.max_rss_kib > 512 << 10 {
            problems.push(format!("peak memory {} MiB", m.max_rss_kib >> 10));
        }
        if m.code != Some(code) {
            problems.push(format!("exit {:?}, expected {code}", m.code));
        }
        if code == 0 && expect.is_empty() {
            // An unusual but valid input: it renders, and says nothing.
            if !err.is_empty() {
                problems.push("exit 0 with no expected text must leave stderr empty".into());
            }
        } else if expect.is_empty() {
            problems.push("a failing case must name the text its message contains".into());
        } else if !err.contains(expect) {
            problems.push(format!("message lacks `{expect}`"));
        }
        if err.contains("panicked") || err.contains("validation") {
            problems.push("panic or validation message".to_string());
        }
        // One format for every message (docs/errors.md): errors, clap's included, start
        // `litmus: error:`, warnings `litmus: warning:`.
        let prefix = if code == 0 {
            "litmus: warning:"
        } else {
            "litmus: error:"
        };
        if !expect.is_empty()
            && !err
                .lines()
                .any(|l| l.starts_with(prefix) && l.contains(expect))
        {
            problems.push(format!("no line starting `{prefix}` names `{expect}`"));
        }
        if code != 0 {
            if err
                .lines()
                .filter(|l| l.starts_with("litmus: error:"))
                .count()
                > 1
            {
                problems.push("more than one error line".to_string());
            }
            let after = list(&dir);
            let new: Vec<&String> = after.iter().filter(|f| !before.contains(f)).collect();
            if !new.is_empty() {
                problems.push(format!("wrote {new:?}"));
            }
        } else if !dir.join("out.png").is_file() {
            problems.push("exit 0 but no out.png".to_string());
        }
        if !problems.is_empty() {
            failures.push(format!(
                "{name} ({args}): {}\n    stderr: {}",
                problems.join("; "),
                err.trim()
            ));
        }
    }
    eprintln!(
        "{count} bad inputs: the slowest took {:.2} s, the largest peak memory {} MiB",
        slowest.as_secs_f64(),
        largest >> 10
    );
    assert_eq!(count, BAD_INPUTS, "cases in tests/bad/cases.tsv");
    assert!(
        failures.is_empty(),
        "{} of {count} cases:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

fn list(dir: &Path) -> Vec<String> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        v.push(e.file_name().to_string_lossy().into_owned());
        if e.path().is_dir() {
            for s in std::fs::read_dir(e.path()).unwrap().flatten() {
                v.push(format!(
                    "{}/{}",
                    e.file_name().to_string_lossy(),
                    s.file_name().to_string_lossy()
                ));
            }
        }
    }
    v.sort();
    v
}
