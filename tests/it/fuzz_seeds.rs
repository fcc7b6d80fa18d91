//! Every fuzz seed and every crash the fuzzers found (fuzz/seeds/), replayed through the fuzz
//! targets' own bodies (litmus::fuzzing): none may panic, and the known outcomes hold.

use crate::common;

use std::path::Path;

const SCENE_SEEDS: usize = 63;
const OBJ_SEEDS: usize = 14;
/// The seeds the parser accepts (the OBJ ones are not loaded here: their errors come when the
/// files are read, and `width_device` is refused by the device, not the parser).
const ACCEPTED_SCENES: &[&str] = &[
    "bad_index.toml",
    "default.toml",
    "degenerate.toml",
    "empty_obj.toml",
    // [expect] tables (a golden image outside a suite folder is refused when a suite loads
    // the case, not by the parser).
    "expect_golden.toml",
    "expect_golden_outside.toml",
    "expect_requires.toml",
    "expect_spot_cone.toml",
    "good.toml",
    "malformed_face.toml",
    "missing_mtl.toml",
    "missing_obj.toml",
    "nan_vertex.toml",
    "obj_is_dir.toml",
    "two_vertex_face.toml",
    "width_device.toml",
    "zero_index.toml",
    "zero_normal.toml",
];

fn seeds(kind: &str) -> Vec<(String, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/seeds")
        .join(kind);
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn every_scene_seed_is_parsed_without_a_panic() {
    let all = seeds("scene");
    assert_eq!(all.len(), SCENE_SEEDS, "files in fuzz/seeds/scene");
    let mut accepted = Vec::new();
    for (name, data) in &all {
        // A panic here fails the test with the seed's name in the backtrace's message.
        let r = std::panic::catch_unwind(|| litmus::fuzzing::scene_input(data))
            .unwrap_or_else(|_| panic!("fuzz/seeds/scene/{name} panicked"));
        match r {
            Ok(()) => accepted.push(name.as_str()),
            Err(e) => assert!(
                e.to_string().contains("fuzz.toml") || e.to_string().contains("not UTF-8"),
                "{name}: an input error names the file: {e}"
            ),
        }
    }
    // The valid seeds, and only they, are accepted.
    assert_eq!(accepted, ACCEPTED_SCENES, "{accepted:?}");
}

#[test]
fn every_obj_seed_and_crash_is_loaded_without_a_panic() {
    let dir = common::temp_dir("fuzz-obj");
    let all = seeds("obj");
    assert_eq!(all.len(), OBJ_SEEDS, "files in fuzz/seeds/obj");
    for (name, data) in &all {
        let r = std::panic::catch_unwind(|| litmus::fuzzing::obj_input(data, &dir))
            .unwrap_or_else(|_| panic!("fuzz/seeds/obj/{name} panicked"));
        if name.starts_with("crash-") {
            // The tobj panic the fuzzer found (an MTL line `Kd` without numbers): now an input
            // error that names the MTL file and line.
            let e = r.expect_err("the crash input is an error");
            assert!(e.to_string().contains("m.mtl:"), "{name}: {e}");
        }
    }
}
