//! The corpus of bad inputs in tests/bad/ (cases.tsv: name, arguments, exit code, text the
//! message must contain): each gives its exit code and message, with no panic, no hang, no
//! validation message, and nothing written at the output path.

mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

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

/// Rows of tests/bad/cases.tsv (the README gives this figure).
const BAD_INPUTS: usize = 82;

#[test]
fn every_bad_input_in_the_corpus_is_reported_and_harmless() {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad");
    let table = std::fs::read_to_string(corpus.join("cases.tsv")).unwrap();
    let mut count = 0;
    let mut failures = Vec::new();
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
        let before: Vec<String> = list(&dir);
        let mut child = Command::new(env!("CARGO_BIN_EXE_litmus"))
            .args(args.split_whitespace())
            .current_dir(&dir)
            .env("LITMUS_VALIDATE", "1")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let start = Instant::now();
        while child.try_wait().unwrap().is_none() {
            if start.elapsed() > Duration::from_secs(60) {
                child.kill().unwrap();
                panic!("{name}: hung for 60 s");
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        count += 1;
        let mut problems = Vec::new();
        if o.status.code() != Some(code) {
            problems.push(format!("exit {:?}, expected {code}", o.status.code()));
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
