//! `litmus fuzz` as a user runs it: on lavapipe it finds the driver's known bug (screen-space
//! interpolation of clipped triangles) and nothing else, reduces each finding to a suite case
//! that fails on lavapipe and passes on SwiftShader, and is reproducible; on SwiftShader it
//! finds nothing; with a mutant (a wrong shader) it finds that; bad arguments are named.

mod common;

use std::path::Path;

use common::{litmus_in as litmus, text};

fn report(dir: &Path) -> serde_json::Value {
    let t = std::fs::read_to_string(dir.join("findings.json")).expect("findings.json");
    serde_json::from_str(&t).expect("JSON")
}

fn signatures(r: &serde_json::Value) -> Vec<String> {
    r["findings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["signature"].as_str().unwrap().to_string())
        .collect()
}

const SS: &str = "/usr/lib/chromium/vk_swiftshader_icd.json";

#[test]
fn on_lavapipe_it_finds_the_noperspective_bug_reduced_to_cases_swiftshader_passes() {
    // Both drivers visible to every test of this file (set before any Vulkan work), so each
    // command names its device.
    let ss = common::add_swiftshader();
    let dir = common::temp_dir("fuzz-lavapipe");
    let args = [
        "--device", "llvmpipe", "fuzz", "--out", "a", "--cases", "64", "--seed", "1", "--jobs", "2",
    ];
    let o = litmus(&dir, &args);
    // Findings are failures: exit 1, as conform with unexpected results.
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).contains("64 cases (seed 1) on llvmpipe"),
        "{}",
        text(&o)
    );
    let r = report(&dir.join("a"));
    assert_eq!(r["cases"], 64);
    let sigs = signatures(&r);
    assert!(!sigs.is_empty(), "no finding");
    // Every one is the known lavapipe bug: screen-space (noperspective) interpolation.
    assert!(sigs.iter().all(|s| s.ends_with("-screen")), "{sigs:?}");
    for s in &sigs {
        let case =
            std::fs::read_to_string(dir.join("a/findings").join(s).join("case.toml")).unwrap();
        assert!(case.starts_with("# litmus fuzz finding "), "{s}");
        assert!(case.contains("interpolation = \"screen\""), "{s}");
        assert!(case.contains("[expect]\ncompare = \"threshold\""), "{s}");
        // Reduced: one object is enough to show it.
        assert_eq!(case.matches("[[object]]").count(), 1, "{s}:\n{case}");
        for img in ["result.png", "reference.png", "diff.png"] {
            assert!(
                dir.join("a/findings").join(s).join(img).is_file(),
                "{s}: {img}"
            );
        }
    }
    // The findings are regression cases: they fail on lavapipe...
    let o = litmus(
        &dir,
        &[
            "--device",
            "llvmpipe",
            "conform",
            "--suite",
            "a/findings",
            "--no-builtin",
            "--out",
            "r1",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).contains(&format!("{} cases: Fail {}", sigs.len(), sigs.len())),
        "{}",
        text(&o)
    );
    // ... and pass on a driver without the bug: the model was right.
    if ss {
        let o = litmus(
            &dir,
            &[
                "--driver-file",
                SS,
                "--device",
                "SwiftShader",
                "conform",
                "--suite",
                "a/findings",
                "--no-builtin",
                "--out",
                "r2",
            ],
        );
        assert!(o.status.success(), "{}", text(&o));
        assert!(text(&o).contains(&format!("{} cases: Pass {}", sigs.len(), sigs.len())));
    }
    // Reproducible: the same seed makes the same findings, byte for byte; into the same folder
    // again, each is counted once more, not reduced again.
    let again = [
        "--device", "llvmpipe", "fuzz", "--out", "b", "--cases", "64", "--seed", "1", "--jobs", "1",
    ];
    assert_eq!(litmus(&dir, &again).status.code(), Some(1));
    assert_eq!(signatures(&report(&dir.join("b"))), sigs);
    for s in &sigs {
        let f = |d: &str| {
            std::fs::read(dir.join(d).join("findings").join(s).join("case.toml")).unwrap()
        };
        assert!(f("a") == f("b"), "{s} differs between runs");
    }
    let before: Vec<u64> = report(&dir.join("a"))["findings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["count"].as_u64().unwrap())
        .collect();
    assert_eq!(litmus(&dir, &args).status.code(), Some(1));
    let after: Vec<u64> = report(&dir.join("a"))["findings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["count"].as_u64().unwrap())
        .collect();
    assert_eq!(after, before.iter().map(|c| c * 2).collect::<Vec<_>>());
}

#[test]
fn on_swiftshader_it_finds_nothing_and_a_mutant_is_found() {
    if !common::require_swiftshader() {
        return;
    }
    let dir = common::temp_dir("fuzz-swiftshader");
    let o = litmus(
        &dir,
        &[
            "--driver-file",
            SS,
            "--device",
            "SwiftShader",
            "fuzz",
            "--out",
            "clean",
            "--cases",
            "64",
            "--jobs",
            "2",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("0 failed, 0 flaky, 0 findings"),
        "{}",
        text(&o)
    );
    assert_eq!(
        report(&dir.join("clean"))["findings"]
            .as_array()
            .unwrap()
            .len(),
        0
    );
    // The mutants exist in debug builds (the ones tests run).
    if !cfg!(debug_assertions) {
        return;
    }
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_litmus"))
        .args([
            "--driver-file",
            SS,
            "--device",
            "SwiftShader",
            "fuzz",
            "--out",
            "m",
            "--cases",
            "16",
            "--jobs",
            "2",
            "--quiet",
        ])
        .current_dir(&dir)
        .env("LITMUS_MUTANT", "no_specular")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let r = report(&dir.join("m"));
    let kinds: Vec<&str> = r["findings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["kind"].as_str().unwrap())
        .collect();
    // Specular highlights missing: colors wrong where the coverage is right.
    assert!(
        !kinds.is_empty() && kinds.iter().all(|k| *k == "color"),
        "{kinds:?}"
    );
}

#[test]
fn bad_arguments_are_named() {
    common::add_swiftshader();
    let dir = common::temp_dir("fuzz-args");
    // A folder of the user's inside --out is left alone (the fuzzer works in one of its own).
    std::fs::create_dir_all(dir.join("mine/work")).unwrap();
    std::fs::write(dir.join("mine/work/keep"), "x").unwrap();
    let o = litmus(
        &dir,
        &[
            "--device", "llvmpipe", "fuzz", "--out", "mine", "--cases", "2", "--quiet",
        ],
    );
    assert!(matches!(o.status.code(), Some(0 | 1)), "{}", text(&o));
    assert!(dir.join("mine/work/keep").is_file());
    assert!(
        !dir.join("mine/.litmus-fuzz-work").exists(),
        "its work folder is removed"
    );
    for (args, said) in [
        (
            vec!["fuzz", "--out", "x", "--minutes", "0"],
            "--minutes 0: expected a positive number",
        ),
        (vec!["fuzz", "--cases", "3"], "--out <DIR>"),
        (vec!["fuzz", "--out", "x", "--cases", "0"], "--cases"),
    ] {
        let o = litmus(&dir, &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(text(&o).contains(said), "{args:?}: {}", text(&o));
        assert!(!dir.join("x").exists(), "{args:?} wrote");
    }
}
