//! Fault injection: every Vulkan creation and allocation site made to fail in turn
//! (LITMUS_FAULT_AT=N). Each failure is a clear error (exit 1), the teardown leaves nothing
//! behind (the validation layer, which reports leaked objects at device destruction, says
//! nothing), and no output file is written.

mod common;

use std::process::Command;

fn sweep(tag: &str, args: &[&str], output: &str) -> usize {
    let dir = common::temp_dir(tag);
    for n in 1..=200 {
        let o = Command::new(env!("CARGO_BIN_EXE_litmus"))
            .arg("--validate")
            .args(args)
            .current_dir(&dir)
            .env("LITMUS_FAULT_AT", n.to_string())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        if o.status.success() {
            assert!(dir.join(output).exists(), "{tag}: no output after success");
            return n - 1;
        }
        assert_eq!(o.status.code(), Some(1), "{tag} fault {n}: {err}");
        assert!(
            err.contains("litmus: error:") && err.contains("failed"),
            "{tag} fault {n}: {err}"
        );
        assert!(
            !err.contains("validation"),
            "{tag} fault {n} left something behind: {err}"
        );
        assert!(!err.contains("panicked"), "{tag} fault {n}: {err}");
        if !output.contains('/') {
            assert!(
                !dir.join(output).exists(),
                "{tag} fault {n}: wrote {output}"
            );
        }
        // Nothing half-written: no temporary file is left, and every frame on disk is in the manifest.
        for sub in [dir.clone(), dir.join("frames")] {
            for e in std::fs::read_dir(&sub).into_iter().flatten().flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                assert!(!name.ends_with(".tmp"), "{tag} fault {n}: left {name}");
                if name.starts_with("frame_") {
                    let manifest =
                        std::fs::read_to_string(sub.join("frames.csv")).unwrap_or_default();
                    assert!(
                        manifest.contains(&name),
                        "{tag} fault {n}: {name} is not in frames.csv"
                    );
                }
            }
        }
    }
    panic!("{tag}: still failing after 200 faults");
}

#[test]
fn every_creation_and_allocation_site_fails_cleanly() {
    let render = sweep(
        "render",
        &["render", "--size", "64x48", "-o", "out.png"],
        "out.png",
    );
    assert!(render >= 40, "only {render} fault sites in a render");
    let dump = sweep(
        "dump",
        &["dump", "--frames", "2", "--depth", "--out", "frames"],
        "frames/frame_0.png",
    );
    assert!(
        dump > render,
        "a dump with three slots and depth has more sites ({dump}) than a render ({render})"
    );
}

#[test]
fn no_driver_is_a_runtime_error_that_says_what_to_install() {
    let dir = common::temp_dir("nodriver");
    let o = Command::new(env!("CARGO_BIN_EXE_litmus"))
        .args(["render", "-o", "out.png"])
        .current_dir(&dir)
        // The loader finds no driver at all.
        .env("VK_ICD_FILENAMES", dir.join("no-such-icd.json"))
        .env("VK_DRIVER_FILES", dir.join("no-such-icd.json"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("no Vulkan 1.3 driver found")
            && err.contains("apt-get install libvulkan1 mesa-vulkan-drivers"),
        "{err}"
    );
    assert!(!dir.join("out.png").exists());
    // The CPU backend needs no Vulkan driver at all.
    let o = Command::new(env!("CARGO_BIN_EXE_litmus"))
        .args(["render", "--backend", "cpu", "-o", "cpu.png"])
        .current_dir(&dir)
        .env("VK_ICD_FILENAMES", dir.join("no-such-icd.json"))
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "the CPU model needs no Vulkan driver: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}
