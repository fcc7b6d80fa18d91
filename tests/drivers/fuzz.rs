//! `litmus fuzz` as a user runs it: on lavapipe it finds the driver's known bug (screen-space
//! interpolation of clipped triangles) and nothing else, reduces each finding to a suite case
//! that fails on lavapipe and passes on SwiftShader, and is reproducible; on SwiftShader it
//! finds nothing; with a mutant (a wrong shader) it finds that; a failure within the spec's
//! bounds is a model gap, not a finding; shards merge into the unsharded run; bad arguments are
//! named.

use crate::common;

use std::path::Path;

use crate::common::{litmus_in as litmus, text};

fn report(dir: &Path) -> serde_json::Value {
    let t = std::fs::read_to_string(dir.join("findings.json")).expect("findings.json");
    serde_json::from_str(&t).expect("JSON")
}

fn signatures(r: &serde_json::Value) -> Vec<String> {
    of_class(r, "driver")
}

/// The signatures of one class of findings (`driver`, `model-gap`).
fn of_class(r: &serde_json::Value, class: &str) -> Vec<String> {
    r["findings"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f["class"] == class)
        .map(|f| f["signature"].as_str().unwrap().to_string())
        .collect()
}

/// Each finding's (signature, count, seed, case).
fn counted(r: &serde_json::Value) -> Vec<(String, u64, u64, u64)> {
    r["findings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            (
                f["signature"].as_str().unwrap().to_string(),
                f["count"].as_u64().unwrap(),
                f["seed"].as_u64().unwrap(),
                f["case"].as_u64().unwrap(),
            )
        })
        .collect()
}

const SS: &str = "/usr/lib/chromium/vk_swiftshader_icd.json";

#[test]
fn on_lavapipe_it_finds_the_noperspective_bug_reduced_to_cases_swiftshader_passes() {
    // Both drivers are visible to every test of tests/drivers (main.rs), so each command names
    // its device.
    let ss = common::require_swiftshader();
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
    // The same two workers judged every batch, rerun and reduction try (the pool), where a
    // runner a batch and a try started dozens.
    assert_eq!(r["workers_started"], 2, "{r}");
    // The page shows each finding with its three images.
    let page = std::fs::read_to_string(dir.join("a/index.html")).unwrap();
    for s in &sigs {
        assert!(
            page.contains(&format!("<h3>{s}</h3>")),
            "{s} not on the page"
        );
        for img in ["device.png", "reference.png", "diff.png"] {
            assert!(
                page.contains(&format!("src=\"findings/{s}/{img}\"")),
                "{s}: {img}"
            );
        }
    }
    // Every one is the known lavapipe bug: screen-space (noperspective) interpolation of an
    // edge the clipper made, one finding for the near plane and one for the others at most,
    // whatever terms and shading the generated cases lit it with (`met`).
    assert!(sigs.len() <= 2, "{sigs:?}");
    assert!(
        sigs.iter()
            .all(|s| s == "color-screen-clip_near" || s == "color-screen-clip_sides"),
        "{sigs:?}"
    );
    let met: usize = r["findings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["met"].as_array().unwrap().len())
        .sum();
    assert!(met > sigs.len(), "met looking one way each: {r}");
    for s in &sigs {
        let case =
            std::fs::read_to_string(dir.join("a/findings").join(s).join("case.toml")).unwrap();
        assert!(case.starts_with("# litmus fuzz finding "), "{s}");
        assert!(case.contains("interpolation = \"screen\""), "{s}");
        assert!(case.contains("[expect]\ncompare = \"threshold\""), "{s}");
        // Reduced: one object is enough to show it.
        assert_eq!(case.matches("[[object]]").count(), 1, "{s}:\n{case}");
        for img in ["device.png", "reference.png", "diff.png"] {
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
    // Each finding's bundle holds it as an Amber script: amber fails it on lavapipe, naming
    // the worst pixel first; exported for SwiftShader, it passes there.
    if ss && common::require_amber() {
        for s in &sigs {
            let finding = dir.join("a/findings").join(s);
            let run =
                common::run_amber(&finding, common::LAVAPIPE_ICD, &["case.amber".into()], &[]);
            assert_eq!(run.code, Some(1), "{s}: {}", run.output);
            let readme = std::fs::read_to_string(finding.join("README.txt")).unwrap();
            let worst = readme
                .lines()
                .find_map(|l| l.strip_prefix("The pixel that differs most: "))
                .and_then(|l| l.split_once(' '))
                .map(|(xy, _)| xy.replace(',', ", "))
                .unwrap();
            assert!(
                run.output.contains(&format!("Probe failed at: {worst}")),
                "{s}: {}",
                run.output
            );
            assert!(readme.contains("amber -v 1.2 case.amber"), "{readme}");
            let o = litmus(
                &finding,
                &[
                    "--device",
                    "SwiftShader",
                    "--generic-pipelines",
                    "export",
                    "amber",
                    "case.toml",
                    "-o",
                    "ss.amber",
                ],
            );
            assert!(o.status.success(), "{}", text(&o));
            let run = common::run_amber(&finding, SS, &["ss.amber".into()], &[]);
            assert_eq!(run.code, Some(0), "{s} on SwiftShader: {}", run.output);
            std::fs::remove_file(finding.join("ss.amber")).unwrap();
        }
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
    // Two shards cover the run's cases between them; merged, they are the run.
    for k in ["1/2", "2/2"] {
        let out = format!("s{}", &k[..1]);
        let o = litmus(
            &dir,
            &[
                "--device", "llvmpipe", "fuzz", "--out", &out, "--cases", "64", "--seed", "1",
                "--shard", k, "--jobs", "2", "--quiet",
            ],
        );
        assert!(matches!(o.status.code(), Some(0 | 1)), "{}", text(&o));
        assert_eq!(report(&dir.join(&out))["cases"], 32, "{k}");
        assert_eq!(report(&dir.join(&out))["shard"], k);
    }
    let o = litmus(&dir, &["fuzz", "merge", "m", "s1", "s2", "--json"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let m = report(&dir.join("m"));
    assert_eq!(m["cases"], 64);
    assert_eq!(m["failed"], r["failed"]);
    // The same findings and counts; each keeps the smallest case a shard reduced, which may be
    // one the unsharded run only counted (it reduces a bug's first case of each look).
    let (one, merged) = (counted(&r), counted(&m));
    let names =
        |v: &[(String, u64, u64, u64)]| v.iter().map(|f| (f.0.clone(), f.1)).collect::<Vec<_>>();
    assert_eq!(
        names(&merged),
        names(&one),
        "merged shards against the unsharded run"
    );
    let sizes = |r: &serde_json::Value| -> Vec<u64> {
        r["findings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f["size"][0].as_u64().unwrap())
            .collect()
    };
    for (m, o) in sizes(&m).iter().zip(sizes(&r)) {
        assert!(*m <= o, "merged kept a larger case: {m} > {o}");
    }
    for s in &sigs {
        assert!(dir.join("m/findings").join(s).join("case.toml").is_file());
    }
    let o = litmus(&dir, &["fuzz", "merge", "s1", "s1", "s2"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("is the --out folder"), "{}", text(&o));
    // A shard's folder from elsewhere is read only inside: a finding naming a path out of it,
    // or a finding folder that is a link, is refused before anything is written.
    let (t, l) = (dir.join("t"), dir.join("l"));
    std::fs::create_dir_all(&t).unwrap();
    let mut forged = r.clone();
    forged["findings"][0]["file"] = "../../a/findings.json".into();
    std::fs::write(t.join("findings.json"), forged.to_string()).unwrap();
    std::fs::create_dir_all(l.join("findings")).unwrap();
    std::fs::copy(dir.join("a/findings.json"), l.join("findings.json")).unwrap();
    for s in &sigs {
        std::os::unix::fs::symlink(dir.join("a/findings").join(s), l.join("findings").join(s))
            .unwrap();
    }
    for (part, said) in [
        ("t", "is not inside findings/ or model-gaps/"),
        ("l", "not a folder of the shard's own"),
    ] {
        let o = litmus(&dir, &["fuzz", "merge", "m2", part]);
        assert_eq!(o.status.code(), Some(2), "{part}: {}", text(&o));
        assert!(text(&o).contains(said), "{part}: {}", text(&o));
        assert!(!dir.join("m2").exists(), "{part}: wrote");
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
    let o = common::litmus_mutant(
        &dir,
        "no_specular",
        &[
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
        ],
    );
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
        (
            vec![
                "--generic-pipelines",
                "fuzz",
                "--out",
                "x",
                "--specialized-pipelines",
            ],
            "--specialized-pipelines and --generic-pipelines: give one",
        ),
    ] {
        let o = litmus(&dir, &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(text(&o).contains(said), "{args:?}: {}", text(&o));
        assert!(!dir.join("x").exists(), "{args:?} wrote");
    }
}

/// The far-plane ties the fuzzer met on lavapipe (tests/far_plane/, reduced by it): a fragment
/// whose depth is within a unit in the last place of the cleared 1.0 is drawn or not by the
/// driver's last bit. The spec's bounds leave those pixels open, so lavapipe passes them there;
/// and since the model sums the vertex transform as lavapipe's shader compiler does
/// (cpu/vertex.rs `product`), the exact profile draws them as lavapipe does (with the sums in
/// column order, as glam makes them, all four failed exactly); SwiftShader agrees exactly.
#[test]
fn far_plane_ties_are_open_in_the_spec_bounds_and_exact_on_both_drivers() {
    let dir = common::temp_dir("fuzz-far");
    let suite = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/far_plane");
    let suite = suite.to_str().unwrap();
    let run = |extra: &[&str], out: &str| {
        let mut args = vec![
            "--device",
            "llvmpipe",
            "conform",
            "--suite",
            suite,
            "--no-builtin",
        ];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--no-rerun", "--out", out]);
        litmus(&dir, &args)
    };
    let o = run(&["--judge", "spec"], "spec");
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("4 cases: Pass 4"), "{}", text(&o));
    let o = run(&["--judge", "exact"], "exact");
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("4 cases: Pass 4"), "{}", text(&o));
    if common::require_swiftshader() {
        let o = litmus(
            &dir,
            &[
                "--driver-file",
                SS,
                "--device",
                "SwiftShader",
                "conform",
                "--suite",
                suite,
                "--no-builtin",
                "--out",
                "ss",
            ],
        );
        assert!(o.status.success(), "{}", text(&o));
        assert!(text(&o).contains("4 cases: Pass 4"), "{}", text(&o));
    }
}

/// A longer seeded run (tier 2): on lavapipe every finding is the noperspective bug and no
/// case is a model gap (seed 4 met a depth tie the model rounded apart until the window
/// positions took lavapipe's arithmetic, cpu/raster.rs `to_window`). A device the spec's bounds
/// hold but the exact profile does not still gives model gaps: the subpixel mutant (every
/// vertex a third of a pixel off) does, and each of them passes within the spec's bounds and
/// fails the exact profile, as it says.
#[test]
#[ignore = "tier 2 (CI): 256 fuzz cases and their reductions"]
fn a_longer_run_finds_the_bug_and_tells_model_gaps_apart() {
    let dir = common::temp_dir("fuzz-long");
    let o = litmus(
        &dir,
        &[
            "--device", "llvmpipe", "fuzz", "--out", "f", "--cases", "256", "--seed", "4",
            "--quiet",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let r = report(&dir.join("f"));
    assert_eq!(r["cases"], 256);
    let (sigs, gaps) = (signatures(&r), of_class(&r, "model-gap"));
    assert!(
        !sigs.is_empty() && sigs.iter().all(|s| s.starts_with("color-screen-clip_")),
        "{sigs:?}"
    );
    assert!(gaps.is_empty(), "{gaps:?}");
    assert!(!dir.join("f/model-gaps").exists());
    // The mutants exist in debug builds (the ones tests run).
    if !cfg!(debug_assertions) {
        return;
    }
    let o = common::litmus_mutant(
        &dir,
        "subpixel_offset",
        &[
            "--device", "llvmpipe", "fuzz", "--out", "m", "--cases", "26", "--seed", "4", "--quiet",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let r = report(&dir.join("m"));
    let gaps = of_class(&r, "model-gap");
    assert!(!gaps.is_empty(), "the subpixel mutant within the spec: {r}");
    assert!(
        gaps.iter().all(|s| s.starts_with("within-spec-")),
        "{gaps:?}"
    );
    let n = gaps.len();
    for (judge, code, said) in [
        ("spec", 0, format!("{n} cases: Pass {n}")),
        ("exact", 1, format!("{n} cases: Fail {n}")),
    ] {
        let o = common::litmus_mutant(
            &dir,
            "subpixel_offset",
            &[
                "--device",
                "llvmpipe",
                "conform",
                "--suite",
                "m/model-gaps",
                "--no-builtin",
                "--judge",
                judge,
                "--no-rerun",
                "--out",
                judge,
            ],
        );
        assert_eq!(o.status.code(), Some(code), "{judge}: {}", text(&o));
        assert!(text(&o).contains(&said), "{judge}: {}", text(&o));
    }
}

/// A crash is a finding whatever the spec's bounds say of an image: a case whose worker aborts
/// in the exact runs (LITMUS_CRASH_CASE, the fault injection) and passes the spec's rerun is a
/// `crash-` finding, never a `within-spec-crash-` model gap, and the run fails.
#[test]
fn a_crash_that_the_spec_rerun_does_not_meet_is_still_a_finding() {
    let dir = common::temp_dir("fuzz-crash");
    let o = crate::common::litmus()
        .args([
            "--device", "llvmpipe", "fuzz", "--out", "c", "--cases", "4", "--seed", "1",
        ])
        .current_dir(&dir)
        .env("LITMUS_CRASH_CASE", "c0000002@exact")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let r = report(&dir.join("c"));
    let crashes: Vec<_> = r["findings"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f["kind"] == "crash")
        .collect();
    assert_eq!(crashes.len(), 1, "{r}");
    let f = crashes[0];
    assert_eq!(f["class"], "driver", "{f}");
    assert_eq!(f["case"], 2, "{f}");
    let sig = f["signature"].as_str().unwrap();
    assert!(sig.starts_with("crash-"), "{sig}");
    assert!(
        of_class(&r, "model-gap")
            .iter()
            .all(|s| !s.contains("crash")),
        "{r}"
    );
    assert!(dir.join("c/findings").join(sig).join("case.toml").is_file());
}

/// The first term of the `terms=` word of a metric (`--diagnose-terms`): where a bug shows.
fn terms_in(metric: &str) -> String {
    metric
        .split_whitespace()
        .find_map(|w| w.strip_prefix("terms="))
        .and_then(|t| t.split('+').next())
        .unwrap_or("")
        .to_string()
}

/// Two different bugs at once (a shader mutant and a pipeline mutant, LITMUS_MUTANT) give
/// findings apart: each finding's reduced case fails as it was found (its bug shows first in
/// the same term) with exactly one of them alone, and each of them has a finding.
#[test]
fn two_bugs_at_once_are_two_findings_each_reproducing_one_bug_alone() {
    if !common::require_swiftshader() {
        return;
    }
    let dir = common::temp_dir("fuzz-two-bugs");
    let on_swiftshader = |mutants: &str, args: &[&str]| {
        let all = [&["--driver-file", SS, "--device", "SwiftShader"], args].concat();
        common::litmus_mutant(&dir, mutants, &all)
    };
    let bugs = ["no_specular", "provoking_vertex_last"];
    let o = on_swiftshader(
        &bugs.join(","),
        &[
            "fuzz", "--out", "m", "--cases", "24", "--seed", "2", "--jobs", "2", "--quiet",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let r = report(&dir.join("m"));
    let findings = r["findings"].as_array().unwrap();
    let mut reproduced = [0; 2];
    for f in findings {
        let sig = f["signature"].as_str().unwrap();
        let found = terms_in(f["metric"].as_str().unwrap());
        assert!(!found.is_empty(), "{sig}: no terms in {f}");
        let file = dir.join("m").join(f["file"].as_str().unwrap());
        let suite = file.parent().unwrap().to_str().unwrap().to_string();
        let alone: Vec<String> = bugs
            .iter()
            .map(|bug| {
                let out = format!("o-{sig}-{bug}");
                let args = [
                    "conform",
                    "--suite",
                    &suite,
                    "--no-builtin",
                    "--diagnose-terms",
                    "--out",
                    &out,
                ];
                let o = on_swiftshader(bug, &args);
                assert!(matches!(o.status.code(), Some(0 | 1)), "{}", text(&o));
                let rows = std::fs::read_to_string(dir.join(&out).join("results.csv")).unwrap();
                rows.lines().nth(1).map(terms_in).unwrap_or_default()
            })
            .collect();
        let same: Vec<bool> = alone.iter().map(|t| *t == found).collect();
        assert_eq!(
            same.iter().filter(|x| **x).count(),
            1,
            "{sig} (terms {found}): alone, {bugs:?} fail with terms {alone:?}"
        );
        reproduced[same.iter().position(|x| *x).unwrap()] += 1;
    }
    assert!(
        reproduced.iter().all(|n| *n > 0),
        "{reproduced:?} of {bugs:?}: {r}"
    );
    // One finding a bug, named by what it needs.
    let mut sigs = signatures(&r);
    sigs.sort();
    assert_eq!(sigs, ["color-flat", "color-specular"], "{r}");
}

/// Three seeds meet lavapipe's noperspective bug looking many ways (the terms, shadings and
/// lights of the generated cases); each gives it as two findings at most, named by what the
/// bug needs: screen interpolation and the clipping (at the near plane, or at another).
#[test]
#[ignore = "tier 2 (CI): 3 x 256 fuzz cases and their reductions"]
fn three_seeds_give_the_noperspective_bug_as_two_findings_at_most() {
    let dir = common::temp_dir("fuzz-three-seeds");
    for seed in ["1", "2", "3"] {
        let out = format!("s{seed}");
        let o = litmus(
            &dir,
            &[
                "--device", "llvmpipe", "fuzz", "--out", &out, "--cases", "256", "--seed", seed,
                "--quiet",
            ],
        );
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        let r = report(&dir.join(&out));
        let sigs = of_class(&r, "driver");
        assert!(!sigs.is_empty() && sigs.len() <= 2, "seed {seed}: {sigs:?}");
        for s in &sigs {
            assert!(
                s == "color-screen-clip_near" || s == "color-screen-clip_sides",
                "seed {seed}: {sigs:?}"
            );
        }
        let met: usize = r["findings"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|f| f["class"] == "driver")
            .map(|f| f["met"].as_array().unwrap().len())
            .sum();
        assert!(
            met > sigs.len(),
            "seed {seed}: met looking one way each: {r}"
        );
    }
}

/// Two deliberate bugs of different kinds at once (a shader mutant and a pipeline mutant),
/// beside lavapipe's own noperspective bug: one finding each, named by what it needs (the
/// specular term; flat shading), and the noperspective bug's one or two (the clipping planes).
#[test]
fn two_bugs_beside_lavapipe_s_own_are_one_finding_each() {
    if !cfg!(debug_assertions) {
        return;
    }
    let dir = common::temp_dir("fuzz-three-bugs");
    let o = common::litmus_mutant(
        &dir,
        "no_specular,provoking_vertex_last",
        &[
            "--device", "llvmpipe", "fuzz", "--out", "m", "--cases", "128", "--seed", "2",
            "--jobs", "2", "--quiet",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let r = report(&dir.join("m"));
    let mut sigs = signatures(&r);
    sigs.sort();
    assert_eq!(
        sigs,
        [
            "color-flat",
            "color-screen-clip_near",
            "color-screen-clip_sides",
            "color-specular"
        ],
        "{r}"
    );
}

/// The model gap 2,048 generated cases of other seeds still meet (tests/model_gaps/, reduced by
/// the fuzzer; seeds 11 and 12 meet none on either driver): lavapipe's noperspective bug, small
/// enough to pass the spec's bounds. It fails lavapipe's exact profile, passes the bounds there,
/// and agrees exactly on SwiftShader, which makes it lavapipe's own arithmetic; the file says
/// why the model does not imitate it.
#[test]
fn the_model_gap_left_is_lavapipes_own_and_within_the_bounds() {
    if !common::require_swiftshader() {
        return;
    }
    let dir = common::temp_dir("fuzz-gaps");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/model_gaps");
    let names: Vec<_> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["noperspective_clip_factor_lavapipe.toml"]);
    let case = root.join("noperspective_clip_factor_lavapipe.toml");
    let case = case.to_str().unwrap();
    let check = |device: &[&str], judge: &str| {
        let mut args = device.to_vec();
        args.extend(["check", case, "--judge", judge, "--json"]);
        let o = litmus(&dir, &args);
        let v: serde_json::Value = serde_json::from_slice(&o.stdout)
            .unwrap_or_else(|e| panic!("{args:?}: {e}: {}", text(&o)));
        (o.status.code().unwrap(), v)
    };
    let lavapipe = ["--device", "llvmpipe"];
    let (code, v) = check(&lavapipe, "exact");
    assert_eq!((code, v["max_diff"].as_u64()), (1, Some(14)), "{v}");
    let (code, v) = check(&lavapipe, "spec");
    assert_eq!(code, 0, "within the bounds: {v}");
    let (code, v) = check(&["--driver-file", SS, "--device", "SwiftShader"], "exact");
    assert_eq!(
        (code, v["max_diff"].as_u64()),
        (0, Some(0)),
        "elsewhere: {v}"
    );
}

/// A conformance worker as a pool starts it (its configuration's `diagnose_terms` set, `env`
/// set), sent `requests` (conform/protocol.rs `Request`, as JSON) one at a time: each answer's
/// status and metric.
fn ask_worker(
    dir: &Path,
    env: &[(&str, &str)],
    requests: &[serde_json::Value],
) -> Vec<(String, String)> {
    use std::io::{BufRead, BufReader, Write};
    let config = crate::common::worker_config(dir, litmus::judge::Judge::Exact, |c| {
        c.gpu.device = litmus::gpu::DeviceChoice::Name("llvmpipe".into());
        c.gpu.generic_pipelines = true;
        c.diagnose_terms = true;
    });
    let mut worker = crate::common::litmus()
        .arg("conform-worker")
        .envs(env.iter().copied())
        .current_dir(dir)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut to = worker.stdin.take().unwrap();
    let mut from = BufReader::new(worker.stdout.take().unwrap());
    writeln!(to, "{config}").unwrap();
    let mut line = String::new();
    from.read_line(&mut line).unwrap();
    let hello: litmus::conform::protocol::Hello = serde_json::from_str(&line).expect(&line);
    assert!(hello.device.contains("llvmpipe"), "the greeting: {line}");
    let mut answers = Vec::new();
    for request in requests {
        writeln!(to, "{}", serde_json::json!({ "request": request })).unwrap();
        line.clear();
        from.read_line(&mut line).unwrap();
        let a: serde_json::Value = serde_json::from_str(&line).expect(&line);
        answers.push((
            a["status"].as_str().unwrap().to_string(),
            a["metric"].as_str().unwrap().to_string(),
        ));
    }
    drop(to);
    assert!(worker.wait().unwrap().success());
    answers
}

/// The pool's request protocol (conform/pool.rs `Request`, worker.rs `run_request`), as the
/// fuzzer speaks it to a worker started with `--diagnose-terms`: a failing case judged with
/// `terms` names the terms whose images fail too (a batch's first look, a reduction's try);
/// without, the status alone; with `rerun` and `spec` the worker renders the failing image once
/// more and judges the one that failed by the spec's bounds too (a batch's look: one request a
/// case); the spec's judge passes this case. Each answer is one JSON line.
#[test]
fn a_worker_names_a_failures_terms_only_when_the_request_asks() {
    let dir = common::temp_dir("fuzz-requests");
    let suite = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/model_gaps");
    let case = suite.join("noperspective_clip_factor_lavapipe.toml");
    let request = |judge: &str, terms: bool, rerun: bool, spec: bool| {
        serde_json::json!({
            "file": case, "suite": suite, "judge": judge, "terms": terms,
            "rerun": rerun, "spec": spec,
        })
    };
    let answers = ask_worker(
        &dir,
        &[],
        &[
            request("exact", true, false, false),
            request("exact", false, false, false),
            request("spec", false, false, false),
            request("exact", true, true, true),
        ],
    );
    let (status, metric) = &answers[0];
    assert_eq!(status, "Fail", "{metric}");
    assert!(metric.ends_with(" terms=diffuse"), "{metric}");
    let (status, metric) = &answers[1];
    assert_eq!(status, "Fail", "{metric}");
    assert!(
        metric.starts_with("max_diff=14 ") && !metric.contains("terms="),
        "{metric}"
    );
    assert_eq!(answers[2].0, "Pass", "{}", answers[2].1);
    // The batch's look: failing again when rendered again, within the bounds (a model gap).
    let (status, metric) = &answers[3];
    assert_eq!(status, "Fail", "{metric}");
    assert!(
        metric.starts_with("max_diff=14 ")
            && metric.ends_with(" rerun=fail within_spec=yes terms=diffuse"),
        "{metric}"
    );
}

/// A device that draws one frame wrong (LITMUS_FLAKY_CASE, the fault injection, spoils the first
/// image of the case): a request with `rerun` renders it again and answers Flake, one without
/// answers Fail; the fuzzer counts the flake and files no finding.
#[test]
fn an_image_wrong_once_is_a_flake_not_a_finding() {
    let dir = common::temp_dir("fuzz-flake");
    let suite = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/depth");
    let case = suite.join("near_plane_floor.toml");
    let request = |rerun: bool| {
        serde_json::json!({
            "file": case, "suite": suite, "judge": "exact", "terms": true,
            "rerun": rerun, "spec": true,
        })
    };
    let flaky = [("LITMUS_FLAKY_CASE", "near_plane_floor")];
    let answers = ask_worker(&dir, &flaky, &[request(true), request(true)]);
    let (status, metric) = &answers[0];
    assert_eq!(status, "Flake", "{metric}");
    assert!(metric.contains(" rerun: max_diff=0 "), "{metric}");
    assert_eq!(answers[1].0, "Pass", "spoiled once: {}", answers[1].1);
    let answers = ask_worker(&dir, &flaky, &[request(false)]);
    let (status, metric) = &answers[0];
    assert_eq!(status, "Fail", "{metric}");
    assert!(
        metric.starts_with("max_diff=128 "),
        "one channel 128 off: {metric}"
    );
    // The fuzzer: case 5 of seed 1 drawn wrong once is a flake, no failure and no finding.
    let o = litmus(
        &dir,
        &["--device", "llvmpipe", "fuzz", "--out", "f", "--cases", "8"],
    );
    let plain = report(&dir.join("f"));
    let o2 = crate::common::litmus()
        .args(["--device", "llvmpipe", "fuzz", "--out", "g", "--cases", "8"])
        .env("LITMUS_FLAKY_CASE", "c0000005")
        .current_dir(&dir)
        .output()
        .unwrap();
    let flaked = report(&dir.join("g"));
    assert_eq!(plain["flaky"], 0, "{}", text(&o));
    assert_eq!(flaked["flaky"], 1, "{}", text(&o2));
    assert_eq!(flaked["failed"], plain["failed"], "{}", text(&o2));
    assert_eq!(signatures(&flaked), signatures(&plain), "{}", text(&o2));
}
