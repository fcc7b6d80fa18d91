//! Sensitivity: the conformance suite run against deliberately wrong renderers (mutants: a
//! lighting term missing or wrong, a wrong vector, attenuation or spot terms wrong, the two-sided
//! sign, the provoking vertex, a sub-pixel position offset, the depth compare), on both drivers.
//! Every mutant must make some case fail; the table printed says which.
//! Mutants exist in debug builds only (LITMUS_MUTANT, src/gpu/mutant.rs); a release build
//! ignores the variable, which is asserted too.
//!
//! `cargo test` runs three mutants of different kinds (a lighting term, a sub-pixel position,
//! a pipeline state) on both drivers; the second tier (`cargo test -- --ignored`, which CI runs)
//! runs every mutant on both drivers in their exact profiles and under the spec's bounds.

use crate::common;

use std::path::Path;

use litmus::gpu::mutant;

/// How a kill table runs the suite.
#[derive(Clone, Copy, PartialEq)]
enum Layer {
    /// Under the validation layer, as every test runs litmus.
    Validated,
    /// Without it: the tier-2 sweeps run the whole suite 88 times, and a mutant changes shader
    /// macros and two pipeline states, no API call; tier 1's sample of each kind runs validated
    /// and would fail on a message. Unvalidated, the sweeps take about 3 minutes less. They draw
    /// with the generic pipelines (the same pixels: tests/drivers/agreement.rs), compiled once a
    /// mutant rather than once a light configuration of the suite: about 100 s less; the sample
    /// draws as a user's run does.
    Sweep,
}

/// Run the suite with `mutant` on `device`; the cases that failed (baselined bugs excluded).
fn failing_cases(device: &str, judge: &str, mutant: &str, out: &Path, layer: Layer) -> Vec<String> {
    let _ = std::fs::remove_dir_all(out);
    let mut c = crate::common::litmus();
    if layer == Layer::Sweep {
        c.env_remove("LITMUS_VALIDATE").arg("--generic-pipelines");
    }
    let status = c
        .args(["--driver-file", common::SWIFTSHADER_ICD, "--device", device])
        // Most cases fail under a mutant: rerunning them to tell flakes would double the time.
        .args([
            "conform",
            "--judge",
            judge,
            "--images",
            "none",
            "--no-rerun",
            "--out",
        ])
        .arg(out)
        .env("LITMUS_MUTANT", mutant)
        .env_remove("LITMUS_CONFORM_SELFTEST")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .expect("litmus runs");
    let results = std::fs::read_to_string(out.join("results.csv"))
        .unwrap_or_else(|e| panic!("{mutant} on {device}: no results.csv ({e}; exit {status})"));
    results
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(1) == Some("Fail"))
        .map(|l| l.split(',').next().unwrap_or("").to_string())
        .filter(|c| !c.starts_with("litmus.bug."))
        .collect()
}

/// `mutants` on both drivers under `judge`: the kill table, asserted complete.
fn kill_table(judge: &str, mutants: &[&str], layer: Layer) {
    let dir = common::temp_dir(&format!("mutants-{judge}"));
    let mut survivors = Vec::new();
    let mut lines = Vec::new();
    for device in ["llvmpipe", "SwiftShader"] {
        for &m in mutants {
            let failed = failing_cases(device, judge, m, &dir.join(m), layer);
            if failed.is_empty() {
                survivors.push(format!("{m} on {device}"));
            }
            lines.push(format!(
                "{device:12} {m:22} {:4} cases fail, e.g. {}",
                failed.len(),
                failed.iter().take(2).cloned().collect::<Vec<_>>().join(" ")
            ));
        }
    }
    let total = 2 * mutants.len();
    eprintln!(
        "mutants ({judge}): {} of {total} caught\n{}",
        total - survivors.len(),
        lines.join("\n")
    );
    assert!(survivors.is_empty(), "mutants not caught: {survivors:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// One mutant of each kind: a lighting term in the shader, the vertices' sub-pixel position,
/// and a pipeline state rather than a shader.
const SAMPLE: [&str; 3] = ["no_specular", "subpixel_offset", "provoking_vertex_last"];

#[test]
fn a_mutant_of_each_kind_is_caught_on_both_drivers() {
    if !common::require_swiftshader() {
        return;
    }
    if !cfg!(debug_assertions) {
        // A release build has no mutant shaders and ignores the variable: the suite passes.
        let dir = common::temp_dir("mutants-release");
        assert!(failing_cases("llvmpipe", "auto", "no_ambient", &dir, Layer::Validated).is_empty());
        return;
    }
    for m in SAMPLE {
        assert!(mutant::all().contains(&m), "{m} is a mutant");
    }
    assert!(mutant::PIPELINE_MUTANTS.contains(&SAMPLE[2]));
    kill_table("auto", &SAMPLE, Layer::Validated);
}

#[test]
#[ignore = "tier 2 (CI): every mutant, both drivers, exact profiles (30 suite runs)"]
fn every_mutant_is_caught_on_both_drivers() {
    if !common::require_swiftshader() || !cfg!(debug_assertions) {
        return;
    }
    assert!(
        mutant::all().len() >= 12,
        "the issue asks for at least 12 mutants"
    );
    kill_table("auto", &mutant::all(), Layer::Sweep);
}

#[test]
#[ignore = "tier 2 (CI): every mutant, both drivers, judged by the spec's bounds (30 suite runs)"]
fn every_mutant_is_caught_within_the_spec_bounds() {
    if !common::require_swiftshader() || !cfg!(debug_assertions) {
        return;
    }
    kill_table("spec", &mutant::all(), Layer::Sweep);
}

#[test]
fn an_unknown_mutant_is_an_input_error() {
    if !cfg!(debug_assertions) {
        return;
    }
    let o = crate::common::litmus()
        .args(["check", "--size", "32x24"])
        .env("LITMUS_MUTANT", "no_such_bug")
        .output()
        .expect("litmus runs");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("LITMUS_MUTANT=no_such_bug: no such mutant (one of: no_emissive"),
        "{err}"
    );
}
