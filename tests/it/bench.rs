//! `litmus bench --gl`: GL's fixed-function reference (examples/gl/fixed_function.c) compiled,
//! run beside litmus, and drawing the picture litmus draws.

use serde_json::Value;

use crate::common;

/// The reference builds where gcc and OSMesa are (Debian: gcc, libosmesa6-dev; .ci/run
/// installs them).
fn require_osmesa() -> bool {
    common::require(
        std::path::Path::new("/usr/include/GL/osmesa.h").exists()
            && common::on_path("cc").is_some(),
        "a C compiler and OSMesa",
        "apt-get install gcc libosmesa6-dev",
    )
}

#[test]
fn bench_gl_runs_the_same_sphere_in_gl_and_both_draw_the_same_picture() {
    if !require_osmesa() {
        return;
    }
    let o = common::litmus()
        .args([
            "bench", "--gl", "--size", "96x96", "--frames", "2", "--rounds", "2", "--json",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", common::text(&o));
    let b: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        (&b["triangles"], &b["rounds"], &b["width"]),
        (&25000.into(), &2.into(), &96.into()),
        "{b}"
    );
    for key in [
        "litmus_steady_ms",
        "gl_steady_ms",
        "litmus_start_ms",
        "gl_start_ms",
        "gl_one_frame_process_ms",
        "litmus_one_frame_process_ms",
        "floor_ms",
    ] {
        let v = b[key].as_array().unwrap_or_else(|| panic!("{key}: {b}"));
        assert_eq!(v.len(), 2, "{key}: {b}");
        assert!(v.iter().all(|x| x.as_f64().unwrap() > 0.0), "{key}: {b}");
    }
    // Per-vertex lighting both, the same sphere, lights and material: the last frames agree
    // (measured at 96x96, 512x512 and 1024x1024: every pixel within 2 levels, at most 1 apart).
    assert!(b["agree_within_2_percent"].as_f64().unwrap() > 99.0, "{b}");
    assert!(b["max_difference"].as_u64().unwrap() <= 4, "{b}");
}

#[test]
fn bench_gl_without_a_compiler_says_what_to_install() {
    let o = common::litmus()
        .env("CC", "/nonexistent/cc")
        .args([
            "bench", "--gl", "--size", "32x32", "--frames", "1", "--rounds", "1",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", common::text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("/nonexistent/cc") && err.contains("libosmesa6-dev"),
        "{err}"
    );
}

#[test]
fn bench_gl_draws_its_own_scene_only() {
    let o = common::litmus()
        .args(["bench", "--gl", "scene.toml"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", common::text(&o));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("--gl"),
        "{}",
        common::text(&o)
    );
}

#[test]
fn bench_dump_gl_puts_gl_s_loop_beside_the_dump() {
    if !require_osmesa() {
        return;
    }
    let o = common::litmus()
        .args(["bench", "--dump", "4", "--gl", "--size", "64x64", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", common::text(&o));
    let b: Value = serde_json::from_slice(&o.stdout).unwrap();
    let fps: Vec<f64> = b["gl_fps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(fps.len() == 2 && fps[0] > 0.0 && fps[0] <= fps[1], "{b}");
    let over: Vec<f64> = b["pipelined_over_gl"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let pipelined = b["pipelined_fps"].as_f64().unwrap();
    assert!(
        (over[0] - pipelined / fps[1]).abs() < 1e-9 && (over[1] - pipelined / fps[0]).abs() < 1e-9,
        "{b}"
    );
    assert_eq!(
        (&b["frames"], &b["triangles"]),
        (&4.into(), &25000.into()),
        "{b}"
    );
    // The same frames dumped to EXR, pipelined.
    assert!(b["exr_fps"].as_f64().unwrap() > 0.0, "{b}");
}

/// `--baseline`: another build run beside this one, both as processes each round. This
/// program as its own baseline draws the same bytes; a "build" that draws a known mistake (a
/// script running this program with `--mistake no_specular`) is caught by the byte compare.
#[test]
fn bench_baseline_times_both_builds_and_compares_their_pngs_byte_for_byte() {
    let dir = common::temp_dir("bench-baseline");
    let this = env!("CARGO_BIN_EXE_litmus");
    let mistaken = dir.join("mistaken-build");
    std::fs::write(
        &mistaken,
        format!("#!/bin/sh\nexec '{this}' --mistake no_specular \"$@\"\n"),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&mistaken, std::fs::Permissions::from_mode(0o755)).unwrap();
    let args = [
        "--size",
        "48x48",
        "--shading",
        "gouraud",
        "--frames",
        "2",
        "--rounds",
        "2",
    ];
    for (other, identical) in [(std::path::PathBuf::from(this), 2), (mistaken, 0)] {
        let o = common::litmus()
            .arg("bench")
            .arg("--baseline")
            .arg(&other)
            .args(args)
            .arg("--json")
            .current_dir(&*dir)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", common::text(&o));
        let b: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(
            (&b["rounds"], &b["identical_pngs"]),
            (&2.into(), &identical.into()),
            "{other:?}: {b}"
        );
        assert_eq!(b["before"]["program"], other.display().to_string(), "{b}");
        for side in ["this", "before"] {
            for key in ["steady_ms", "start_ms", "one_frame_process_ms"] {
                let v = b[side][key]
                    .as_array()
                    .unwrap_or_else(|| panic!("{key}: {b}"));
                assert_eq!(v.len(), 2, "{side}.{key}: {b}");
                assert!(v.iter().all(|x| x.as_f64().unwrap() > 0.0), "{b}");
            }
        }
        // Nothing is left beside the user's files: the scene file and PNGs were scratch.
        let left: Vec<_> = std::fs::read_dir(&*dir).unwrap().collect();
        assert_eq!(left.len(), 1, "{left:?}");
    }
    // The table says which rounds matched and, when not, what to do.
    let o = common::litmus()
        .arg("bench")
        .arg("--baseline")
        .arg(dir.join("mistaken-build"))
        .args(args)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", common::text(&o));
    assert!(
        out.contains("steady frame, with its readback")
            && out.contains("one frame, the whole process")
            && out.contains(
                "litmus render's PNGs: 0 of 2 rounds the same bytes (the builds draw differently"
            ),
        "{out}"
    );
}

/// `--baseline` on the user's own scene file: both builds read it where it is (its OBJ found
/// beside it, not in a copy elsewhere), with the command line's size and shading, and nothing
/// is written beside it.
#[test]
fn bench_baseline_reads_a_users_scene_where_it_is() {
    let dir = common::temp_dir("bench-baseline-file");
    let sub = dir.join("scenes");
    std::fs::create_dir(&sub).unwrap();
    std::fs::write(
        sub.join("tri.obj"),
        "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n",
    )
    .unwrap();
    std::fs::write(
        sub.join("s.toml"),
        "[image]\nwidth = 64\nheight = 64\n[[light]]\ndirection = [0, 0, -1]\n[[object]]\nmesh = \"tri.obj\"\n",
    )
    .unwrap();
    let o = common::litmus()
        .args(["bench", "scenes/s.toml", "--baseline"])
        .arg(env!("CARGO_BIN_EXE_litmus"))
        .args([
            "--size",
            "40x30",
            "--shading",
            "phong",
            "--frames",
            "1",
            "--rounds",
            "1",
            "--json",
        ])
        .current_dir(&*dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", common::text(&o));
    let b: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(b["identical_pngs"], 1, "{b}");
    let mut left: Vec<String> = std::fs::read_dir(&sub)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["s.toml", "tri.obj"]);
}
