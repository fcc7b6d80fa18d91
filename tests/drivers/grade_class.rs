//! `litmus grade --assignment A.toml --out DIR SUBMISSIONS/`: a class graded in one command
//! (grade.rs has one student's grade). The first tier grades a small class (a correct folder
//! submission with an include, a catalogued mistake, a compile error, an endless loop) on an
//! assignment of two terms: the gradebook's every cell, the reports, the summary's pictures, a
//! run killed midway and resumed, two shards merged. The second tier grades the 60 submissions
//! examples/grade/make-class.sh makes.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Output;

use serde_json::Value;

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn lighting() -> String {
    std::fs::read_to_string(manifest().join("shaders/lighting.glsl")).unwrap()
}

fn write(path: &Path, text: &str) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, text).unwrap();
}

const ENDLESS: &str = "vec4 light_and_material(vec3 p, vec3 n, vec3 v) {\n    vec3 c = material.emission.rgb;\n    for (int j = 0; j < 2000000000 + light_count(); j++) {\n        for (int i = 0; i < 2000000000 + light_count(); i++) { c = c * 0.5 + n * 0.001; }\n    }\n    return vec4(c, 1.0);\n}\n";

/// The small class: ann (a folder: her file includes her terms), bob (no emission: the
/// catalogue's no_emissive), cy (a compile error on line 2), dee (an endless loop, stopped by
/// the probes' timeout of 3 s).
fn small_class(dir: &Path) -> PathBuf {
    let subs = dir.join("submissions");
    write(&subs.join("ann/terms.glsl"), &lighting());
    write(
        &subs.join("ann/ann.glsl"),
        "// ann's lighting\n#include \"terms.glsl\"\n",
    );
    write(
        &subs.join("bob.glsl"),
        &format!("#define MUTANT_NO_EMISSIVE\n{}", lighting()),
    );
    write(
        &subs.join("cy.glsl"),
        "vec4 light_and_material(vec3 p, vec3 n, vec3 v) {\n    return vec4(undeclared, 1.0);\n}\n",
    );
    write(&subs.join("dee.glsl"), ENDLESS);
    write(&subs.join("notes.txt"), "not a submission");
    subs
}

fn assignment(dir: &Path) -> PathBuf {
    let a = dir.join("a.toml");
    write(
        &a,
        "name = \"Week 1\"\ntime_limit = 30\nfeedback = \"verdicts\"\n[points]\nemissive = 1\nambient = 2\n",
    );
    a
}

fn class(a: &Path, out: &Path, subs: &Path, extra: &[&str]) -> Output {
    common::litmus()
        .args(["grade", "--timeout", "3", "--assignment"])
        .arg(a)
        .arg("--out")
        .arg(out)
        .args(extra)
        .arg(subs)
        .output()
        .unwrap()
}

/// The gradebook without its `seconds` column (the one measurement in it).
fn without_seconds(csv: &str) -> String {
    csv.lines()
        .map(|l| {
            let mut cells: Vec<&str> = l.split(',').collect();
            cells.remove(5);
            cells.join(",")
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn a_class_is_graded_into_a_gradebook_resumed_after_a_kill_and_merged_from_shards() {
    let dir = common::temp_dir("grade-class");
    let subs = small_class(&dir);
    let a = assignment(&dir);
    let full = dir.join("full");
    let o = class(&a, &full, &subs, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", common::text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(
            "4 submissions: 2 graded, 1 compile_error, 1 timeout, 0 crash; mean 1.25 of 3 points"
        ),
        "{err}"
    );
    let book = read(&full.join("gradebook.csv"));
    assert_eq!(
        without_seconds(&book),
        "student,score,max_score,status,mistakes,emissive,ambient,flags\n\
         ann,3,3,graded,,1,2,\n\
         bob,2,3,graded,no_emissive,0,2,\n\
         cy,0,3,compile_error,,0,0,\n\
         dee,0,3,timeout,,0,0,",
        "{book}"
    );
    // Every second figure is a number.
    for row in book.lines().skip(1) {
        let s: f64 = row.split(',').nth(5).unwrap().parse().unwrap();
        assert!((0.0..60.0).contains(&s), "{row}");
    }

    // Each student's report: what the assignment shows them (verdicts: no mistake named).
    let bob: Value = serde_json::from_str(&read(&full.join("students/bob/grade.json"))).unwrap();
    assert_eq!(bob["assignment"]["score"].as_f64(), Some(2.0), "{bob}");
    assert_eq!(bob["diagnosis"], serde_json::json!([]), "{bob}");
    let terms: Vec<&str> = bob["terms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["term"].as_str().unwrap())
        .collect();
    assert_eq!(
        terms,
        ["emissive", "ambient"],
        "only the terms the assignment counts"
    );
    assert!(!read(&full.join("students/bob/index.html")).contains("no_emissive"));
    let cy: Value = serde_json::from_str(&read(&full.join("students/cy/grade.json"))).unwrap();
    assert_eq!(cy["status"], "compile_error");
    assert!(
        cy["error"].as_str().unwrap().contains("cy.glsl:2:"),
        "the compile error is FILE:LINE: {cy}"
    );
    assert!(read(&full.join("students/cy/index.html")).contains("undeclared"));
    let dee: Value = serde_json::from_str(&read(&full.join("records/dee/record.json"))).unwrap();
    assert_eq!(dee["status"], "timeout", "{dee}");

    // The class summary: the mistake with its count and bob's pictures, which exist.
    let index = read(&full.join("index.html"));
    assert!(index.contains("<h1>Week 1: 4 students</h1>"), "{index}");
    assert!(
        index.contains("<tr><td><code>no_emissive</code></td><td class=\"n\">1</td>"),
        "{index}"
    );
    assert!(
        index.contains("2 graded, 1 timeout, 1 compile_error")
            || index.contains("1 compile_error, 2 graded, 1 timeout"),
        "{index}"
    );
    for file in [
        "emissive-result.png",
        "emissive-reference.png",
        "emissive-diff.png",
    ] {
        assert!(
            index.contains(&format!("records/bob/{file}")),
            "{file}: {index}"
        );
        let png = litmus::pixels::Rgba8::read_png(&full.join("records/bob").join(file)).unwrap();
        assert!(png.width > 0);
    }

    // An existing class is not overwritten unasked.
    let o = class(&a, &full, &subs, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", common::text(&o));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains(
            "holds a class already; continue it with --resume, or replace it with --force"
        ),
        "{}",
        common::text(&o)
    );

    // Killed after its first records: resumed, the finished students are kept (their rows to
    // the byte, seconds too) and the gradebook is the full run's.
    let killed = dir.join("killed");
    let mut child = common::litmus()
        .args(["grade", "-q", "--timeout", "3", "--assignment"])
        .arg(&a)
        .arg("--out")
        .arg(&killed)
        .arg(&subs)
        .spawn()
        .unwrap();
    let records = |d: &Path| {
        std::fs::read_dir(d.join("records"))
            .map(|r| {
                r.flatten()
                    .filter(|e| e.path().join("record.json").is_file())
                    .count()
            })
            .unwrap_or(0)
    };
    let start = std::time::Instant::now();
    while records(&killed) < 2 && start.elapsed().as_secs() < 120 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = records(&killed);
    assert!((2..4).contains(&before), "killed with {before} records");
    assert!(!killed.join("gradebook.csv").exists());
    let kept: Vec<(String, String)> = std::fs::read_dir(killed.join("records"))
        .unwrap()
        .flatten()
        .filter(|e| e.path().join("record.json").is_file())
        .map(|e| {
            let r: Value = serde_json::from_str(&read(&e.path().join("record.json"))).unwrap();
            (
                r["student"].as_str().unwrap().to_string(),
                format!("{:.1}", r["seconds"].as_f64().unwrap()),
            )
        })
        .collect();
    let o = class(&a, &killed, &subs, &["--resume"]);
    assert_eq!(o.status.code(), Some(0), "{}", common::text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&format!("({before} kept)")), "{err}");
    let resumed = read(&killed.join("gradebook.csv"));
    assert_eq!(without_seconds(&resumed), without_seconds(&book));
    for (student, seconds) in &kept {
        assert!(
            resumed
                .lines()
                .any(|l| l.starts_with(&format!("{student},"))
                    && l.split(',').nth(5) == Some(seconds)),
            "{student} kept with {seconds} s: {resumed}"
        );
    }
    // Resumed again with nothing to do: the same bytes.
    let o = class(&a, &killed, &subs, &["--resume"]);
    assert_eq!(o.status.code(), Some(0), "{}", common::text(&o));
    assert_eq!(read(&killed.join("gradebook.csv")), resumed);
    // A changed submission is graded again on resume.
    write(&subs.join("cy.glsl"), &lighting());
    let o = class(&a, &killed, &subs, &["--resume"]);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("1 grade in"),
        "{}",
        common::text(&o)
    );
    assert!(read(&killed.join("gradebook.csv")).contains("\ncy,3,3,graded,"));
    std::fs::write(
        subs.join("cy.glsl"),
        "vec4 light_and_material(vec3 p, vec3 n, vec3 v) {\n    return vec4(undeclared, 1.0);\n}\n",
    )
    .unwrap();

    // Two shards, merged: the full run's gradebook; the summary and reports are there too.
    for k in ["1/2", "2/2"] {
        let part = dir.join(format!("part{}", &k[..1]));
        let o = class(&a, &part, &subs, &["--shard", k]);
        assert_eq!(o.status.code(), Some(0), "{}", common::text(&o));
    }
    let part1 = read(&dir.join("part1/gradebook.csv"));
    assert_eq!(part1.lines().count(), 3, "ann and cy: {part1}");
    let merged = dir.join("merged");
    let o = common::litmus()
        .args(["grade", "merge"])
        .arg(&merged)
        .arg(dir.join("part1"))
        .arg(dir.join("part2"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", common::text(&o));
    assert_eq!(
        without_seconds(&read(&merged.join("gradebook.csv"))),
        without_seconds(&book)
    );
    assert!(merged.join("students/dee/index.html").is_file());
    assert!(merged.join("records/bob/emissive-result.png").is_file());
    // One part alone is not the class.
    let o = common::litmus()
        .args(["grade", "merge"])
        .arg(dir.join("merged1"))
        .arg(dir.join("part1"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", common::text(&o));
    assert!(
        String::from_utf8_lossy(&o.stderr)
            .contains("the parts grade 2 of the class's 4 students; missing: bob, dee"),
        "{}",
        common::text(&o)
    );
}

#[test]
fn a_class_command_s_mistakes_are_one_line_each() {
    let dir = common::temp_dir("grade-class-errors");
    let subs = small_class(&dir);
    let a = assignment(&dir);
    let cases: [(&[&str], &str); 4] = [
        (
            &["grade", "--out", "x", "SUBS"],
            "a folder of submissions is graded with --assignment FILE.toml (the points) and --out DIR",
        ),
        (
            &["grade", "--assignment", "A", "SUBS"],
            "a folder of submissions is graded with --assignment FILE.toml (the points) and --out DIR",
        ),
        (
            &["grade", "--assignment", "A", "--out", "x", "SUBS/bob.glsl"],
            "--out: for a folder of submissions;",
        ),
        (
            &["grade", "--assignment", "A", "--out", "x", "--json", "SUBS"],
            "--html and --json are one student's",
        ),
    ];
    for (args, expected) in cases {
        let args: Vec<String> = args
            .iter()
            .map(|s| match *s {
                "A" => a.display().to_string(),
                "SUBS" => subs.display().to_string(),
                "SUBS/bob.glsl" => subs.join("bob.glsl").display().to_string(),
                s => s.to_string(),
            })
            .collect();
        let o = common::litmus()
            .args(&args)
            .current_dir(&dir)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", common::text(&o));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(expected), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(!dir.join("x").exists());
    }
    let empty = dir.join("empty");
    std::fs::create_dir(&empty).unwrap();
    let o = class(&a, &dir.join("out"), &empty, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", common::text(&o));
    assert!(
        String::from_utf8_lossy(&o.stderr)
            .contains("no submissions: expected NAME.glsl files or NAME/ folders")
    );
}
