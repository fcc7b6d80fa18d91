//! Every parser-fuzzing seed and every crash the fuzzers found, replayed through the cargo-fuzz
//! targets' own bodies (litmus::parser_fuzz): none may panic, and the known outcomes hold. The
//! scene target's corpus is one: the bad-input corpus's scene files (tests/bad/*.toml) and the
//! valid scenes only the fuzzer needs (fuzz/seeds/scene).

use crate::common;

use std::path::Path;

const SCENE_SEEDS: usize = 79;
const OBJ_SEEDS: usize = 14;
/// The seeds the parser accepts: their errors, if any, come when the files they name are read
/// (the OBJ and MTL cases, the FIFOs and links the bad-input test makes), when the device is
/// asked (`width_device`), when a suite loads the case (a golden image outside its folder, or
/// missing), when `check` needs a free alpha (`alphas_256`) or when `export amber` writes every
/// pixel of it (`export_huge`); or they only warn.
const ACCEPTED_SCENES: &[&str] = &[
    "tests/bad/alphas_256.toml",
    "tests/bad/bad_index.toml",
    "tests/bad/degenerate.toml",
    "tests/bad/empty_obj.toml",
    "tests/bad/expect_reference_missing.toml",
    "tests/bad/export_huge.toml",
    "tests/bad/fuzz_kd.toml",
    "tests/bad/good.toml",
    "tests/bad/malformed_face.toml",
    "tests/bad/mesh_dev_zero.toml",
    "tests/bad/mesh_fifo.toml",
    "tests/bad/mesh_sparse.toml",
    "tests/bad/mesh_zero_link.toml",
    "tests/bad/missing_mtl.toml",
    "tests/bad/missing_obj.toml",
    "tests/bad/mtl_dev_zero.toml",
    "tests/bad/mtl_fifo.toml",
    "tests/bad/nan_vertex.toml",
    "tests/bad/no_lights.toml",
    "tests/bad/no_objects.toml",
    "tests/bad/obj_is_dir.toml",
    "tests/bad/two_vertex_face.toml",
    "tests/bad/width_device.toml",
    "tests/bad/zero_index.toml",
    "tests/bad/zero_normal.toml",
    "fuzz/seeds/scene/default.toml",
    "fuzz/seeds/scene/expect_golden.toml",
    "fuzz/seeds/scene/expect_golden_outside.toml",
    "fuzz/seeds/scene/expect_requires.toml",
    "fuzz/seeds/scene/expect_spot_cone.toml",
];

/// The files of `dir` (below the manifest) whose name ends with `ext`, named `dir/name`, sorted.
fn files(dir: &str, ext: &str) -> Vec<(String, Vec<u8>)> {
    let full = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(&full)
        .unwrap()
        .flatten()
        .filter(|e| e.path().is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(ext))
        .map(|n| {
            let data = std::fs::read(full.join(&n)).unwrap();
            (format!("{dir}/{n}"), data)
        })
        .collect();
    v.sort();
    v
}

/// The scene target's seeds: the bad-input corpus's scenes, then the fuzzer's own.
fn scene_seeds() -> Vec<(String, Vec<u8>)> {
    let mut v = files("tests/bad", ".toml");
    v.extend(files("fuzz/seeds/scene", ".toml"));
    v
}

#[test]
fn every_scene_seed_is_parsed_without_a_panic() {
    let all = scene_seeds();
    assert_eq!(
        all.len(),
        SCENE_SEEDS,
        "tests/bad/*.toml and fuzz/seeds/scene"
    );
    let mut accepted = Vec::new();
    for (name, data) in &all {
        // A panic here fails the test with the seed's name in the backtrace's message.
        let r = std::panic::catch_unwind(|| litmus::parser_fuzz::scene_input(data))
            .unwrap_or_else(|_| panic!("{name} panicked"));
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
    let all = files("fuzz/seeds/obj", "");
    assert_eq!(all.len(), OBJ_SEEDS, "files in fuzz/seeds/obj");
    for (name, data) in &all {
        let r = std::panic::catch_unwind(|| litmus::parser_fuzz::obj_input(data, &dir))
            .unwrap_or_else(|_| panic!("{name} panicked"));
        if name.starts_with("fuzz/seeds/obj/crash-") {
            // The tobj panic the fuzzer found (an MTL line `Kd` without numbers): now an input
            // error that names the MTL file and line.
            let e = r.expect_err("the crash input is an error");
            assert!(e.to_string().contains("m.mtl:"), "{name}: {e}");
        }
    }
}
