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
    // A killed grade cannot remove its scratch folder: it goes inside the test's.
    let tmp = dir.join("tmp");
    std::fs::create_dir_all(&tmp).unwrap();
    let mut child = common::litmus()
        .env("TMPDIR", &tmp)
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
            "--html, --json, --gradescope and --junit are one student's",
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

/// examples/gradescope/ on a fake /autograder tree laid out as Gradescope's "Autograder
/// Specifications" say: setup.sh installs litmus (apt-get faked), run_autograder grades the
/// student's lighting.glsl and writes results/results.json with every field checked, for a
/// submission with a mistake, one that does not compile and one with no file at all.
#[test]
fn gradescope_s_scripts_grade_a_submission_on_a_fake_autograder_tree() {
    let dir = common::temp_dir("gradescope");
    let root = dir.join("autograder");
    let source = root.join("source");
    for f in ["setup.sh", "run_autograder"] {
        write(
            &source.join(f),
            &read(&manifest().join("examples/gradescope").join(f)),
        );
    }
    // The example's assignment reads; the test's own counts two terms (fewer probes).
    litmus::grade::Assignment::load(&manifest().join("examples/gradescope/assignment.toml"))
        .unwrap();
    write(
        &source.join("assignment.toml"),
        "name = \"Week 1\"\n[points]\nemissive = 2\nambient = 3\n",
    );
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_litmus"), source.join("litmus")).unwrap();
    // apt-get, faked: what setup.sh asks for is written down.
    let bin = dir.join("bin");
    write(
        &bin.join("apt-get"),
        &format!(
            "#!/bin/sh\necho \"$@\" > {}\n",
            dir.join("apt.txt").display()
        ),
    );
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let chmod = |p: &Path| {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(p, std::fs::Permissions::from_mode(0o755)).unwrap();
    };
    for p in [
        bin.join("apt-get"),
        source.join("setup.sh"),
        source.join("run_autograder"),
    ] {
        chmod(&p);
    }
    let o = std::process::Command::new(source.join("setup.sh"))
        .env("AUTOGRADER", &root)
        .env("PREFIX", dir.join("usr"))
        .env("PATH", &path)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", common::text(&o));
    assert_eq!(
        read(&dir.join("apt.txt")).trim(),
        "install -y --no-install-recommends libvulkan1 mesa-vulkan-drivers"
    );
    let installed = dir.join("usr/bin/litmus");
    assert!(installed.is_file());

    let grade = |submission: &[(&str, &str)]| -> (Value, String) {
        let _ = std::fs::remove_dir_all(root.join("submission"));
        let _ = std::fs::remove_dir_all(root.join("results"));
        std::fs::create_dir_all(root.join("submission")).unwrap();
        for (name, text) in submission {
            write(&root.join("submission").join(name), text);
        }
        let o = std::process::Command::new(source.join("run_autograder"))
            .current_dir(&root)
            .env("AUTOGRADER", &root)
            .env("LITMUS", &installed)
            .env("LITMUS_VALIDATE", "1")
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", common::text(&o));
        let text = read(&root.join("results/results.json"));
        (serde_json::from_str(&text).unwrap(), text)
    };
    // emissive 2, ambient 3; no ambient term.
    let (r, _) = grade(&[(
        "lighting.glsl",
        &format!("#define MUTANT_NO_AMBIENT\n{}", lighting()),
    )]);
    let keys: Vec<&str> = r.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(
        keys,
        [
            "execution_time",
            "output",
            "output_format",
            "score",
            "stdout_visibility",
            "test_output_format",
            "tests",
            "visibility"
        ]
    );
    assert_eq!(r["score"].as_f64(), Some(2.0), "{r}");
    assert!(r["execution_time"].is_u64(), "{r}");
    assert!(
        r["output"]
            .as_str()
            .unwrap()
            .contains("Week 1: 2 of 5 points"),
        "{r}"
    );
    assert_eq!(
        (&r["output_format"], &r["test_output_format"]),
        (&Value::from("text"), &Value::from("text"))
    );
    assert_eq!(
        (&r["visibility"], &r["stdout_visibility"]),
        (&Value::from("visible"), &Value::from("hidden"))
    );
    let tests = r["tests"].as_array().unwrap();
    let expected = [
        ("emissive", "1", 2.0, 2.0, "passed"),
        ("ambient", "2", 0.0, 3.0, "failed"),
    ];
    assert_eq!(tests.len(), expected.len());
    for (t, (name, number, score, max, status)) in tests.iter().zip(expected) {
        let keys: Vec<&str> = t.as_object().unwrap().keys().map(String::as_str).collect();
        assert_eq!(
            keys,
            [
                "max_score",
                "name",
                "number",
                "output",
                "output_format",
                "score",
                "status",
                "visibility"
            ]
        );
        assert_eq!(t["name"], name);
        assert_eq!(t["number"], number);
        assert_eq!(t["score"].as_f64(), Some(score), "{t}");
        assert_eq!(t["max_score"].as_f64(), Some(max), "{t}");
        assert_eq!(t["status"], status);
        assert_eq!(t["visibility"], "visible");
        assert_eq!(t["output_format"], "text");
        assert!(
            t["output"]
                .as_str()
                .unwrap()
                .starts_with(&format!("{name}: ")),
            "{t}"
        );
    }
    let ambient = tests[1]["output"].as_str().unwrap();
    assert!(
        ambient.starts_with("ambient: fail (0 of 2 parts pass)\nworst pixel ("),
        "{ambient}"
    );
    assert!(
        ambient.contains("\nmistake: no_ambient: the ambient term left out"),
        "{ambient}"
    );
    let sum: f64 = tests.iter().map(|t| t["score"].as_f64().unwrap()).sum();
    assert_eq!(sum, r["score"].as_f64().unwrap());

    // A compile error: every test fails with the error, FILE:LINE, and the score is 0.
    let (r, _) = grade(&[(
        "mine.glsl",
        "vec4 light_and_material(vec3 p, vec3 n, vec3 v) {\n    return vec4(undeclared, 1.0);\n}\n",
    )]);
    assert_eq!(r["score"].as_f64(), Some(0.0), "{r}");
    for t in r["tests"].as_array().unwrap() {
        assert_eq!(t["status"], "failed");
        let out = t["output"].as_str().unwrap();
        assert!(
            out.starts_with("not graded: ") && out.contains("mine.glsl:2:"),
            "{out}"
        );
    }
    // No file: said, and 0.
    let (r, _) = grade(&[("README.txt", "forgot it")]);
    assert_eq!(r["score"].as_f64(), Some(0.0), "{r}");
    assert!(
        r["output"].as_str().unwrap().contains("lighting.glsl"),
        "{r}"
    );
}

/// `--junit FILE`: read back with an XML parser as a CI's test reporter reads it: a testsuite,
/// a testcase a counted term, a failure where one earned less, the points as properties.
#[test]
fn junit_xml_has_a_testcase_a_term_and_a_failure_where_points_were_lost() {
    let dir = common::temp_dir("junit");
    let file = dir.join("bob.glsl");
    write(
        &file,
        &format!("#define MUTANT_NO_EMISSIVE\n{}", lighting()),
    );
    let a = assignment(&dir);
    let junit = dir.join("junit.xml");
    let o = common::litmus()
        .args(["grade", "-q", "--assignment"])
        .arg(&a)
        .arg("--junit")
        .arg(&junit)
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", common::text(&o));
    let text = read(&junit);
    let mut reader = quick_xml::Reader::from_str(&text);
    let (mut suites, mut cases, mut failures) = (Vec::new(), Vec::new(), Vec::new());
    let mut scores = Vec::new();
    loop {
        match reader.read_event().unwrap() {
            quick_xml::events::Event::Eof => break,
            quick_xml::events::Event::Start(e) | quick_xml::events::Event::Empty(e) => {
                let attr = |n: &str| {
                    e.try_get_attribute(n).unwrap().map(|a| {
                        a.normalized_value(quick_xml::XmlVersion::Explicit1_0)
                            .unwrap()
                            .to_string()
                    })
                };
                match e.name().as_ref() {
                    b"testsuite" => suites.push((attr("name"), attr("tests"), attr("failures"))),
                    b"testcase" => cases.push(attr("name").unwrap()),
                    b"failure" => failures.push(attr("message").unwrap()),
                    b"property" => scores.push((attr("name").unwrap(), attr("value").unwrap())),
                    _ => {}
                }
            }
            _ => {}
        }
    }
    assert_eq!(
        suites,
        [(Some("bob".into()), Some("2".into()), Some("1".into()))]
    );
    assert_eq!(cases, ["emissive", "ambient"]);
    assert_eq!(failures, ["emissive: fail (0 of 1 parts pass)"]);
    let s = |n: &str, v: &str| (n.to_string(), v.to_string());
    assert_eq!(
        scores,
        [
            s("score", "0"),
            s("max_score", "1"),
            s("score", "2"),
            s("max_score", "2")
        ]
    );
}
