//! The command line as a user types it: outputs, exit codes, messages, nothing half-written.

use crate::common;

use std::path::Path;
use std::process::{Command, Output};

use crate::common::temp_dir;

/// `litmus ARGS` in `dir`, on lavapipe unless ARGS name a device (`pin_device`).
fn pinned(dir: &Path, args: &[&str]) -> Output {
    pinned_env(dir, args, &[])
}

/// lavapipe unless a test names its device: tests/drivers has SwiftShader in the environment
/// (main.rs), and the default device would be whichever the loader lists first.
fn pin_device(c: &mut Command, args: &[&str]) {
    // compare, lint and info use no device (and refuse --device).
    let deviceless = args
        .iter()
        .any(|a| matches!(*a, "compare" | "lint" | "info"));
    if !deviceless
        && !args
            .iter()
            .any(|a| a.starts_with("--device") || *a == "--help")
    {
        c.args(["--device", "llvmpipe"]);
    }
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn no_arguments_renders_the_default_scene_to_litmus_png() {
    let dir = temp_dir("default");
    let o = pinned(&dir, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o), "", "no validation messages, no warnings");
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.starts_with("litmus.png: 640x480 phong (5 objects,"),
        "{out}"
    );
    let img = litmus::pixels::Rgba8::read_png(&dir.join("litmus.png")).unwrap();
    assert_eq!((img.width, img.height), (640, 480));
    // The shipped example is the embedded default: rendering it gives the same bytes.
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/default.toml");
    let o = pinned(
        &dir,
        &["render", example.to_str().unwrap(), "-o", "example.png"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(dir.join("litmus.png")).unwrap(),
        std::fs::read(dir.join("example.png")).unwrap()
    );
    assert_eq!(
        files_in(&dir),
        ["example.png", "litmus.png"],
        "no temporary files left behind"
    );
}

#[test]
fn render_with_shading_and_size_overrides() {
    let dir = temp_dir("overrides");
    let o = pinned(
        &dir,
        &[
            "render",
            "--shading",
            "flat",
            "--size",
            "120x90",
            "-o",
            "flat.png",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("flat.png: 120x90 flat"));
    let img = litmus::pixels::Rgba8::read_png(&dir.join("flat.png")).unwrap();
    assert_eq!((img.width, img.height), (120, 90));
}

#[test]
fn relative_obj_paths_resolve_against_the_scene_file() {
    let dir = temp_dir("obj");
    std::fs::create_dir(dir.join("models")).unwrap();
    std::fs::write(
        dir.join("models/tri.obj"),
        "mtllib tri.mtl\nv -1 -1 0\nv 1 -1 0\nv 0 1 0\nusemtl glow\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("models/tri.mtl"),
        "newmtl glow\nKa 0 0 0\nKd 0 0 0\nKe 0.2 0.4 0.6\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("scene.toml"),
        "[image]\nwidth = 32\nheight = 32\n[lighting]\nglobal_ambient = [0, 0, 0]\n[camera]\northo_height = 3.0\n[[object]]\nmesh = \"models/tri.obj\"\n",
    )
    .unwrap();
    let o = pinned(
        Path::new("/"),
        &[
            "render",
            dir.join("scene.toml").to_str().unwrap(),
            "-o",
            dir.join("t.png").to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let img = litmus::pixels::Rgba8::read_png(&dir.join("t.png")).unwrap();
    // The MTL's Ke is the emission: the triangle's centre shows exactly it.
    assert_eq!(img.get(16, 17), [51, 102, 153, 255]);
    assert_eq!(img.get(1, 1), [0, 0, 0, 255]);
}

/// Bad input: exit 2, one line naming the place, and no output file.
fn bad_input(tag: &str, scene: Option<&str>, extra: &[&str], expect: &str) {
    let dir = temp_dir(tag);
    let mut args = vec!["render".to_string()];
    if let Some(text) = scene {
        std::fs::write(dir.join("s.toml"), text).unwrap();
        args.push("s.toml".into());
    }
    args.extend(extra.iter().map(|s| s.to_string()));
    if !extra.contains(&"-o") {
        args.extend(["-o".to_string(), "out.png".to_string()]);
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = pinned(&dir, &args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{tag}: {err}");
    assert!(err.contains(expect), "{tag}: expected `{expect}` in: {err}");
    assert!(!err.contains("panicked"), "{tag}: {err}");
    assert!(!dir.join("out.png").exists(), "{tag}: wrote an output file");
    assert_eq!(
        files_in(&dir).iter().filter(|f| *f != "s.toml").count(),
        0,
        "{tag}: left files behind"
    );
}

#[test]
fn bad_input_exits_2_names_the_place_and_writes_nothing() {
    bad_input(
        "missing",
        None,
        &["nope.toml"],
        "nope.toml: cannot read the scene file",
    );
    bad_input("toml", Some("[image\nwidth = 3\n"), &[], "s.toml:1:");
    bad_input(
        "unknown",
        Some("[camera]\nfov = 30\n"),
        &[],
        "s.toml:2:1: [camera] fov: unknown field `fov`",
    );
    bad_input(
        "shininess",
        Some("[material.m]\nshininess = -2\n"),
        &[],
        "s.toml:2:13: material.m.shininess: expected a number in 0..=128, found -2",
    );
    bad_input(
        "nan",
        Some("[camera]\nfov_y = nan\n"),
        &[],
        "s.toml:2:9: camera.fov_y: expected degrees in (0, 180), found NaN",
    );
    bad_input(
        "zero",
        Some("[image]\nwidth = 0\n"),
        &[],
        "s.toml:2:9: image.width: expected an integer in 1..=32768, found 0",
    );
    bad_input(
        "zero-cli",
        None,
        &["--size", "0x10"],
        "each side must be in 1..=32768",
    );
    bad_input(
        "device-max",
        Some("[image]\nwidth = 20000\nheight = 2\n"),
        &[],
        "image.width = 20000: this device",
    );
    bad_input(
        "lights",
        Some(&"[[light]]\n".repeat(17)),
        &[],
        "s.toml:17:1: light: too many lights: at most 16",
    );
    bad_input(
        "shading",
        None,
        &["--shading", "gourad"],
        "invalid value 'gourad'",
    );
    bad_input("dir-output", None, &["-o", "."], "is a directory");
}

#[test]
fn info_lists_the_device_and_its_limits() {
    let dir = temp_dir("info");
    let o = pinned(&dir, &["info", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let d = &v["devices"][0];
    assert_eq!(d["suitable"], true);
    assert!(d["limits"]["max_image_dimension_2d"].as_u64().unwrap() >= 4096);
    assert_eq!(d["features"]["dynamic_rendering"], true);
    let o = pinned(&dir, &["info"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("maxImageDimension2D"));
}

#[test]
fn help_explains_commands_and_exit_codes() {
    let o = pinned(Path::new("/"), &["--help"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "render",
        "info",
        "bench",
        "fuzz",
        "view",
        "deqp",
        "--video",
        "--validate",
        "Exit codes",
    ] {
        assert!(text.contains(needle), "--help lacks {needle}");
    }
}

/// The GPU options are global, but a command lists and takes only those it uses.
#[test]
fn each_command_lists_and_takes_only_the_gpu_options_it_uses() {
    let help = |cmd: &str| {
        let o = pinned(Path::new("/"), &[cmd, "--help"]);
        assert!(o.status.success());
        String::from_utf8(o.stdout).unwrap()
    };
    let (compare, info, render) = (help("compare"), help("info"), help("render"));
    let merge = {
        let o = pinned(Path::new("/"), &["dump", "merge", "--help"]);
        String::from_utf8(o.stdout).unwrap()
    };
    assert!(
        merge.contains("--json") && !merge.contains("--device"),
        "{merge}"
    );
    for flag in ["--device", "--validate", "--trace", "--driver-file"] {
        assert!(!compare.contains(flag), "compare --help lists {flag}");
        assert!(render.contains(flag), "render --help lacks {flag}");
    }
    // The budget bounds the images compare reads (files.rs), as it bounds a render.
    assert!(compare.contains("--max-memory") && render.contains("--max-memory"));
    for flag in ["--device", "--trace", "--max-memory", "--generic-pipelines"] {
        assert!(!info.contains(flag), "info --help lists {flag}");
    }
    assert!(info.contains("--driver-file") && info.contains("--validate"));
    for (args, said) in [
        (
            &["compare", "a.png", "b.png", "--device", "0"][..],
            "`litmus compare` does not use --device",
        ),
        (
            &["--trace", "t.log", "info"][..],
            "`litmus info` does not use --trace",
        ),
        (
            &["info", "--max-memory", "1G", "--device", "0"][..],
            "`litmus info` does not use --device, --max-memory",
        ),
        (
            &["lint", "x.toml", "--validate"][..],
            "`litmus lint` does not use --validate",
        ),
        (
            &["dump", "merge", "out", "parts", "--device", "0"][..],
            "`litmus dump merge` does not use --device",
        ),
        (
            &["--generic-pipelines", "conform", "diff", "a", "b"][..],
            "`litmus conform diff` does not use --generic-pipelines",
        ),
    ] {
        let dir = temp_dir("refused");
        let o = crate::common::litmus()
            .args(args)
            .current_dir(&dir)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(
            stderr(&o).starts_with(&format!("litmus: error: {said}")),
            "{}",
            stderr(&o)
        );
        assert!(o.stdout.is_empty());
        // Refused before anything is written: no trace file.
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            0,
            "{args:?} wrote a file"
        );
    }
}

/// `render --term`: one term as the image, on either backend; refused where nothing is lit.
#[test]
fn term_images_come_from_the_command_line() {
    let dir = temp_dir("term");
    for backend in ["gpu", "cpu"] {
        let out = format!("spec-{backend}.png");
        let o = pinned(
            &dir,
            &[
                "render",
                "--term",
                "specular",
                "--backend",
                backend,
                "-o",
                &out,
            ],
        );
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let gpu = litmus::pixels::Rgba8::read_png(&dir.join("spec-gpu.png")).unwrap();
    let cpu = litmus::pixels::Rgba8::read_png(&dir.join("spec-cpu.png")).unwrap();
    let full = {
        let o = pinned(&dir, &["render", "-o", "full.png"]);
        assert!(o.status.success());
        litmus::pixels::Rgba8::read_png(&dir.join("full.png")).unwrap()
    };
    // Specular alone is darker than the picture everywhere, and mostly black.
    let dark = common::pixels(&gpu)
        .filter(|(_, _, p)| p[..3] == [0, 0, 0])
        .count();
    assert!(dark > 100_000, "{dark} black pixels");
    assert!(
        common::pixels(&gpu)
            .all(|(x, y, p)| (0..3).all(|c| p[c] <= full.get(x, y)[c] || full.get(x, y)[c] == 255))
    );
    let same = common::pixels(&gpu)
        .filter(|(x, y, p)| *p == cpu.get(*x, *y))
        .count();
    assert!(same as f64 > 0.9999 * (640.0 * 480.0), "{same}");
    let o = pinned(
        &dir,
        &[
            "render",
            "--term",
            "diffuse",
            "--shading",
            "unlit",
            "-o",
            "u.png",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o)
            .starts_with("litmus: error: --term diffuse: unlit shading evaluates no lighting"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("u.png").exists());
}

/// `litmus conform --list | head -1`: the reader closing the pipe ends litmus quietly, as
/// SIGPIPE would, not with a panic. The pipe's reading end is closed before litmus starts, so
/// its first line already meets the closed pipe (the whole list would fit the pipe's buffer).
#[test]
fn a_closed_stdout_ends_quietly() {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let o = crate::common::litmus()
        .args(["conform", "--list"])
        .stdout(writer)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(141), "{}", stderr(&o));
    assert_eq!(stderr(&o), "");
}

/// `pinned` with `env` added.
fn pinned_env(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = common::litmus();
    c.args(args).current_dir(dir);
    pin_device(&mut c, args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("litmus runs")
}

#[test]
fn output_is_byte_identical_for_any_thread_count_on_both_backends() {
    let dir = temp_dir("threads");
    let mut gpu = Vec::new();
    for n in ["0", "1", "4"] {
        let out = format!("gpu{n}.png");
        let o = pinned_env(&dir, &["render", "-o", &out], &[("LP_NUM_THREADS", n)]);
        assert!(o.status.success(), "{}", stderr(&o));
        gpu.push(std::fs::read(dir.join(out)).unwrap());
    }
    assert!(
        gpu.windows(2).all(|w| w[0] == w[1]),
        "lavapipe output depends on LP_NUM_THREADS"
    );
    let mut cpu = Vec::new();
    for n in ["1", "2", "5"] {
        let out = format!("cpu{n}.png");
        let o = pinned_env(
            &dir,
            &["render", "--backend", "cpu", "-o", &out],
            &[("RAYON_NUM_THREADS", n)],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(
            String::from_utf8_lossy(&o.stdout).contains(&format!("the CPU model ({n} threads)"))
        );
        cpu.push(std::fs::read(dir.join(out)).unwrap());
    }
    assert!(
        cpu.windows(2).all(|w| w[0] == w[1]),
        "the CPU model's output depends on the thread count"
    );
}

#[test]
fn check_agrees_on_the_default_scene_and_writes_the_heatmap() {
    let dir = temp_dir("check");
    let o = pinned(
        &dir,
        &["check", "--json", "--diff", "heat.png", "--save", "."],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["agrees"], true);
    assert_eq!(v["coverage_mismatches"], 0);
    assert!(v["max_diff"].as_u64().unwrap() <= 2);
    assert!(
        v["covered_identical"].as_f64().unwrap() / v["covered_both"].as_f64().unwrap() >= 0.999
    );
    assert_eq!(files_in(&dir), ["cpu.png", "gpu.png", "heat.png"]);
    let heat = litmus::pixels::Rgba8::read_png(&dir.join("heat.png")).unwrap();
    assert_eq!((heat.width, heat.height), (640, 480));
    // The text report names its figures.
    let o = pinned(
        &dir,
        &["check", "--shading", "gouraud", "--size", "200x150"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("PSNR") && text.contains("agree: coverage identical"),
        "{text}"
    );
}

#[test]
fn compare_reports_known_differences_and_fails_past_the_tolerance() {
    let dir = temp_dir("compare");
    let mut a = litmus::pixels::Rgba8::new(20, 10);
    for p in a.pixels.chunks_mut(4) {
        p.copy_from_slice(&[10, 20, 30, 255]);
    }
    let mut b = a.clone();
    a.put(3, 3, [200, 200, 200, 255]);
    b.put(3, 3, [203, 200, 200, 255]);
    b.put(7, 7, [90, 90, 90, 255]);
    a.write_png(&dir.join("a.png")).unwrap();
    b.write_png(&dir.join("b.png")).unwrap();
    let o = pinned(
        &dir,
        &["compare", "a.png", "b.png", "--json", "--diff", "d.png"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["max_diff"], 80);
    assert_eq!(v["coverage_mismatches"], 1);
    assert_eq!(v["covered_both"], 1);
    assert_eq!(v["background"], serde_json::json!([10, 20, 30, 255]));
    assert_eq!(
        v["over"],
        serde_json::json!([[0, 2], [1, 2], [2, 2], [8, 1]])
    );
    let d = litmus::pixels::Rgba8::read_png(&dir.join("d.png")).unwrap();
    assert_eq!(d.get(7, 7), [255, 0, 255, 255]);
    assert_eq!(d.get(3, 3), [0, 230, 60, 255]);
    let o = pinned(&dir, &["compare", "a.png", "b.png", "--tolerance", "2"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("the images disagree"));
    let o = pinned(&dir, &["compare", "a.png", "missing.png"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("missing.png: cannot read"));
}

/// `--validate` makes any validation message an error (exit 1, no output), and it is the layer
/// that catches it: the same deliberate misuse (LITMUS_MISUSE=pipeline: lineWidth 0, which the
/// driver ignores for triangles) renders without it.
#[test]
fn validate_turns_a_validation_message_into_exit_1() {
    let dir = temp_dir("validate");
    let run = |validate: bool| {
        let mut c = crate::common::litmus();
        if validate {
            c.arg("--validate");
        }
        c.args(["render", "--size", "32x32", "-o", "out.png"])
            .current_dir(&dir)
            .env("LITMUS_MISUSE", "pipeline")
            .env_remove("LITMUS_VALIDATE")
            .output()
            .unwrap()
    };
    let o = run(true);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 2, "{err}");
    assert!(
        lines[0].starts_with("validation error (VALIDATION)")
            && lines[0].contains("VUID-VkGraphicsPipelineCreateInfo-pDynamicStates-00749"),
        "{err}"
    );
    assert_eq!(
        lines[1],
        "litmus: error: the Vulkan validation layer reported 1 message(s) (printed above); this is a litmus bug or a driver bug"
    );
    assert!(!dir.join("out.png").exists());
    let o = run(false);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("out.png").is_file());
}

/// `litmus bench` reports its figures: the sphere's size, the frame count, positive times, and
/// the ratios computed from them.
#[test]
fn bench_reports_its_figures() {
    let dir = temp_dir("bench");
    let o = pinned(
        &dir,
        &[
            "bench",
            "--size",
            "64x48",
            "--frames",
            "3",
            "--shading",
            "gouraud",
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("bench --json is JSON");
    assert_eq!(v["triangles"], 25000);
    assert_eq!(v["frames"], 3);
    assert_eq!(
        (v["width"].as_u64(), v["height"].as_u64()),
        (Some(64), Some(48))
    );
    assert_eq!(v["shading"], "gouraud");
    let ms = |k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k} missing: {v}"));
    for k in [
        "init_ms",
        "first_frame_ms",
        "steady_frame_ms",
        "gpu_frame_ms",
        "gpu_draw_ms",
        "cpu_steady_frame_ms",
        "png_encode_ms",
    ] {
        assert!(ms(k) > 0.0 && ms(k) < 60_000.0, "{k} = {}", ms(k));
    }
    // The driver's draw is part of its frame, and the ratios are the ones the figures give.
    assert!(ms("gpu_draw_ms") <= ms("gpu_frame_ms"));
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    assert!(close(
        ms("steady_over_gpu"),
        ms("steady_frame_ms") / ms("gpu_frame_ms")
    ));
    assert!(close(
        ms("cpu_over_gpu"),
        ms("cpu_steady_frame_ms") / ms("steady_frame_ms")
    ));
    // The human form carries the same figures.
    let o = pinned(&dir, &["bench", "--size", "64x48", "--frames", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.starts_with("bench: 25000 triangles, 64x48, phong, 2 timed frames on "),
        "{text}"
    );
    for row in [
        "init",
        "first frame",
        "steady frame",
        "driver timestamps",
        "CPU model",
    ] {
        assert!(text.contains(row), "no `{row}` row: {text}");
    }
}

/// A second driver through --driver-file: both devices listed with their profiles, chosen by
/// name, two devices compared, and the option's mistakes as located input errors.
#[test]
fn a_driver_file_adds_a_device_that_info_lists_with_its_profile() {
    if !common::require_swiftshader() {
        return;
    }
    let dir = temp_dir("drivers");
    let icd = common::SWIFTSHADER_ICD;
    let o = pinned(&dir, &["--driver-file", icd, "info", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let devices = v["devices"].as_array().unwrap();
    let find = |id: &str| {
        devices
            .iter()
            .find(|d| d["driver_id"] == id)
            .unwrap_or_else(|| panic!("no {id} in {v}"))
    };
    let (ss, lvp) = (find("GOOGLE_SWIFTSHADER"), find("MESA_LLVMPIPE"));
    assert_eq!(ss["limits"]["sub_pixel_precision_bits"], 4);
    assert_eq!(lvp["limits"]["sub_pixel_precision_bits"], 8);
    assert!(
        ss["profile"]
            .as_str()
            .unwrap()
            .starts_with("swiftshader (exact")
    );
    assert!(
        lvp["profile"]
            .as_str()
            .unwrap()
            .starts_with("lavapipe (exact")
    );
    assert_eq!(ss["conformance_version"], "1.3.3.1");
}

#[test]
fn a_second_driver_is_judged_by_its_own_profile() {
    if !common::require_swiftshader() {
        return;
    }
    let dir = temp_dir("second-driver");
    let icd = common::SWIFTSHADER_ICD;
    // The model follows the device: SwiftShader agrees with its own profile, exactly...
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/default.toml");
    let scene = scene.to_str().unwrap();
    let on_swiftshader = |extra: &[&str]| {
        let mut args = vec![
            "--driver-file",
            icd,
            "--device",
            "SwiftShader",
            "check",
            scene,
        ];
        args.extend(extra);
        pinned(&dir, &args)
    };
    let o = on_swiftshader(&[]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}{}", stderr(&o));
    assert!(
        out.contains("0 mismatches") && out.contains("judged by: swiftshader (exact"),
        "{out}"
    );
    // ... and inside the spec's bounds.
    let o = on_swiftshader(&["--judge", "spec"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}{}", stderr(&o));
    assert!(out.contains("agree: inside the spec's bounds"), "{out}");
}

#[test]
fn two_devices_checked_against_each_other_differ_only_where_the_spec_lets_them() {
    if !common::require_swiftshader() {
        return;
    }
    let dir = temp_dir("two-devices");
    let icd = common::SWIFTSHADER_ICD;
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/default.toml");
    let scene = scene.to_str().unwrap();
    // They differ (3 silhouette pixels, the spot cone's edge), but only where the spec lets them.
    let heat = dir.join("heat.png");
    let args = [
        "--driver-file",
        icd,
        "check",
        scene,
        "--device",
        "llvmpipe",
        "--device",
        "SwiftShader",
        "--diff",
        heat.to_str().unwrap(),
        "--json",
    ];
    let o = pinned(&dir, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["agrees"], true);
    assert_eq!(v["coverage_mismatches"], 3);
    assert!(v["max_diff"].as_u64().unwrap() > 100, "{v}");
    assert_eq!(v["spec_bounds"]["certain_coverage_mismatches"], 0);
    assert!(v["device_b"].as_str().unwrap().contains("SwiftShader"));
    assert!(heat.is_file());
}

#[test]
fn a_bad_driver_file_or_device_choice_exits_2_naming_the_option() {
    let dir = temp_dir("bad-drivers");
    let bad = dir.join("bad.json");
    std::fs::write(&bad, "{\"file_format_version\": \"1.0.0\"}").unwrap();
    for (args, expect) in [
        (
            vec!["--driver-file", "/no/such.json", "info"],
            "--driver-file /no/such.json: cannot read",
        ),
        (
            vec!["--driver-file", bad.to_str().unwrap(), "info"],
            "not a Vulkan ICD manifest",
        ),
        (
            vec!["--device", "0", "--device", "1", "render"],
            "--device given 2 times: `render` uses one device",
        ),
    ] {
        let o = pinned(&dir, &args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.starts_with("litmus: error: ") && err.contains(expect),
            "{err}"
        );
    }
}

/// `litmus bench SCENE` measures any scene file at its own size and shading unless told
/// otherwise, with the same figures as the built-in sphere.
#[test]
fn bench_takes_any_scene_file() {
    let dir = temp_dir("bench-scene");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/default.toml");
    let o = pinned(
        &dir,
        &["bench", scene.to_str().unwrap(), "--frames", "2", "--json"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        (v["width"].as_u64(), v["height"].as_u64()),
        (Some(640), Some(480))
    );
    assert_eq!(v["shading"], "phong");
    assert_eq!(v["frames"], 2);
    // The default scene's four objects: the same triangle count `render --stats` reports.
    assert_eq!(v["triangles"], 14_604);
    assert!(v["steady_frame_ms"].as_f64().unwrap() > 0.0);
    let args = [
        "bench",
        scene.to_str().unwrap(),
        "--frames",
        "1",
        "--json",
        "--size",
        "64x48",
    ];
    let o = pinned(&dir, &[&args[..], &["--shading", "flat"]].concat());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        (v["width"].as_u64(), v["shading"].as_str()),
        (Some(64), Some("flat"))
    );
    let o = pinned(&dir, &["bench", "no_such.toml"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    let errors: Vec<&str> = err
        .lines()
        .filter(|l| !l.starts_with("litmus: note:"))
        .collect();
    assert_eq!(errors.len(), 1, "{err}");
    assert!(
        errors[0].starts_with("litmus: error: no_such.toml: cannot read"),
        "{err}"
    );
}

/// `litmus ARGS` on lavapipe in `dir` with its cache in `dir/cache` (XDG_CACHE_HOME); lavapipe
/// by name: tests/drivers has SwiftShader in the environment too (main.rs).
fn with_cache(dir: &Path, args: &[&str]) -> Output {
    crate::common::litmus()
        .args(args)
        .args(["--device", "llvmpipe"])
        .current_dir(dir)
        .env("XDG_CACHE_HOME", dir.join("cache"))
        .output()
        .expect("litmus runs")
}

#[test]
fn no_pipeline_cache_writes_no_cache() {
    let dir = temp_dir("pipeline-cache-off");
    let o = with_cache(
        &dir,
        &[
            "render",
            "--size",
            "64x48",
            "-o",
            "a.png",
            "--no-pipeline-cache",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // (Mesa and the validation layer keep their own caches beside it.)
    assert!(
        !dir.join("cache/litmus").exists(),
        "--no-pipeline-cache wrote a cache"
    );
}

/// The persistent pipeline cache: written to $XDG_CACHE_HOME/litmus, a damaged file ignored with
/// a warning naming it and rewritten whole.
#[test]
fn a_damaged_pipeline_cache_is_ignored_with_a_warning_and_rewritten() {
    let dir = temp_dir("pipeline-cache");
    let cache_dir = dir.join("cache/litmus");
    let o = with_cache(&dir, &["render", "--size", "64x48", "-o", "a.png"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o), "");
    let files = files_in(&cache_dir);
    assert_eq!(files.len(), 1, "{files:?}");
    assert!(
        files[0].starts_with("pipelines-10005-") && files[0].ends_with(".bin"),
        "lavapipe's cache, named by vendor, device and UUID: {files:?}"
    );
    let file = cache_dir.join(&files[0]);
    let good = std::fs::read(&file).unwrap();
    assert_eq!(&good[..8], b"LITMUSPC");
    // The driver's own header follows litmus's 32 bytes: version 1, Mesa's vendor id.
    assert_eq!(good[32 + 4], 1);
    assert_eq!(&good[32 + 8..32 + 12], &0x10005u32.to_le_bytes());
    for damaged in [&good[..good.len() - 3], b"garbage".as_slice()] {
        std::fs::write(&file, damaged).unwrap();
        let o = with_cache(&dir, &["render", "--size", "64x48", "-o", "b.png"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let err = stderr(&o);
        assert!(
            err.starts_with("litmus: warning: pipeline cache ")
                && err.contains(&files[0])
                && err.contains("ignored"),
            "a warning naming the file: {err}"
        );
        assert_eq!(err.lines().count(), 1, "one line: {err}");
        assert_eq!(
            std::fs::read(dir.join("a.png")).unwrap(),
            std::fs::read(dir.join("b.png")).unwrap(),
            "the same image"
        );
        assert_eq!(std::fs::read(&file).unwrap(), good, "rewritten whole");
    }
    assert_eq!(files_in(&cache_dir), files, "no temporary file left");
}

/// SwiftShader hands back its header followed by the data it was given: the cache file must not
/// grow by a header each run.
#[test]
fn the_pipeline_cache_does_not_grow_on_a_driver_that_echoes_its_data() {
    if !common::require_swiftshader() {
        return;
    }
    let dir = temp_dir("pipeline-cache-echo");
    let mut sizes = Vec::new();
    for _ in 0..3 {
        let o = crate::common::litmus()
            .args([
                "render",
                "--size",
                "32x24",
                "-o",
                "a.png",
                "--device",
                "swiftshader",
            ])
            .current_dir(&dir)
            .env("LITMUS_VALIDATE", "1")
            .env("XDG_CACHE_HOME", dir.join("cache"))
            .output()
            .expect("litmus runs");
        assert!(o.status.success(), "{}", stderr(&o));
        let files = files_in(&dir.join("cache/litmus"));
        assert_eq!(files.len(), 1, "{files:?}");
        sizes.push(
            std::fs::metadata(dir.join("cache/litmus").join(&files[0]))
                .unwrap()
                .len(),
        );
    }
    // litmus's 32-byte header and SwiftShader's 32-byte one, every time.
    assert_eq!(sizes, [64, 64, 64]);
}

/// `--json`: stdout holds one JSON document and nothing else, for render, dump and gallery;
/// the human lines go to stderr (`--quiet` silences them); counts are singular where they are 1.
#[test]
fn json_output_is_alone_on_stdout() {
    let dir = temp_dir("json-stdout");
    let parse = |o: &Output| -> serde_json::Value {
        assert!(o.status.success(), "{}", stderr(o));
        serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
            panic!(
                "stdout is not JSON ({e}): {}",
                String::from_utf8_lossy(&o.stdout)
            )
        })
    };
    let o = pinned(
        &dir,
        &[
            "render", "--json", "--stats", "--size", "64x48", "-o", "r.png",
        ],
    );
    let v = parse(&o);
    assert_eq!(v["output"], "r.png");
    assert_eq!(
        (v["width"].as_u64(), v["height"].as_u64()),
        (Some(64), Some(48))
    );
    assert_eq!(v["triangles"], 14_604);
    assert_eq!(v["pipeline_statistics"]["clipping_invocations"], 14_604);
    assert!(stderr(&o).starts_with("r.png: 64x48 phong (5 objects, 14604 triangles)"));
    let o = pinned(
        &dir,
        &[
            "render", "--json", "--quiet", "--size", "64x48", "-o", "q.png",
        ],
    );
    assert_eq!(parse(&o)["objects"], 5);
    assert_eq!(stderr(&o), "", "--quiet");
    // One object, one light: the status line says so in the singular.
    std::fs::write(
        dir.join("one.toml"),
        "[image]\nwidth = 32\nheight = 24\n[[object]]\nmesh = { cube = {} }\n",
    )
    .unwrap();
    let o = pinned(&dir, &["render", "one.toml", "-o", "one.png"]);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("(1 object, 12 triangles)"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let o = pinned(
        &dir,
        &["dump", "one.toml", "--frames", "2", "--out", "d", "--json"],
    );
    let v = parse(&o);
    assert_eq!(v["frames_written"], 2);
    assert_eq!(v["frames_skipped"], 0);
    assert!(v["frames_per_second"].as_f64().unwrap() > 0.0);
    let o = pinned(&dir, &["gallery", "--out", "g", "--json"]);
    let v = parse(&o);
    // The seven figures and the shininess clip.
    assert_eq!(v["sheets"].as_array().unwrap().len(), 8);
    assert!(dir.join("g/index.html").is_file());
    assert!(stderr(&o).contains("index.html: open it in a browser"));
}

/// The sweep example `dump --help` gives works on the built-in scene (light 1 is its spot).
#[test]
fn the_dump_help_sweep_example_runs_on_the_default_scene() {
    let dir = temp_dir("dump-help-example");
    let help = pinned(&dir, &["dump", "--help"]);
    let text = String::from_utf8_lossy(&help.stdout).into_owned();
    let sweep = text
        .split_whitespace()
        .skip_while(|w| *w != "--sweep")
        .find(|w| w.starts_with("light.") && w.contains('='))
        .expect("a light sweep in the examples")
        .to_string();
    let o = pinned(
        &dir,
        &[
            "dump", "--frames", "2", "--sweep", &sweep, "--out", "sw", "--quiet",
        ],
    );
    assert!(o.status.success(), "{sweep}: {}", stderr(&o));
    assert!(dir.join("sw/frames.csv").is_file());
}

/// Only PNG is written where a PNG is asked for, `-o -` writes it to stdout, a scene `-` is read
/// from stdin, and an output error names the option it is about.
#[test]
fn an_image_output_that_is_not_png_or_has_no_folder_names_its_option() {
    let dir = temp_dir("png-outputs");
    let o = pinned(&dir, &["render", "-o", "out.jpg"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).starts_with("litmus: error: -o out.jpg: litmus writes PNG images here; give a name ending .png (or - for stdout)"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("out.jpg").exists());
    let o = pinned(&dir, &["render", "--size", "32x24", "-o", "a.png"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for args in [
        vec!["compare", "a.png", "a.png", "--diff", "nodir/h.png"],
        vec!["check", "--size", "32x24", "--diff", "nodir/h.png"],
    ] {
        let o = pinned(&dir, &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(
            stderr(&o).starts_with(
                "litmus: error: --diff nodir/h.png: the directory nodir does not exist"
            ),
            "{args:?}: {}",
            stderr(&o)
        );
    }
    let o = pinned(&dir, &["check", "--size", "32x24", "--diff", "h.bmp"]);
    assert!(
        stderr(&o).contains("--diff h.bmp: litmus writes PNG images here"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_scene_from_stdin_renders_to_stdout_the_bytes_files_get() {
    let dir = temp_dir("stdio");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/default.toml");
    let mut c = crate::common::litmus();
    c.args([
        "render", "-", "--size", "32x24", "-o", "-", "--device", "llvmpipe",
    ])
    .current_dir(&dir)
    .env("LITMUS_VALIDATE", "1")
    .stdin(std::fs::File::open(&scene).unwrap());
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).starts_with("-: 32x24 phong"),
        "the status line on stderr"
    );
    let f = pinned(
        &dir,
        &[
            "render",
            scene.to_str().unwrap(),
            "--size",
            "32x24",
            "-o",
            "f.png",
        ],
    );
    assert!(f.status.success());
    assert_eq!(o.stdout, std::fs::read(dir.join("f.png")).unwrap());
    let o = pinned(&dir, &["render", "-o", "-", "--json"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("both want stdout"));
}

/// One rule for output folders: `check --save`, like `dump --out`, makes a missing one; a file
/// in its place is an input error.
#[test]
fn output_folders_are_made_when_missing() {
    let dir = temp_dir("save-dir");
    let o = pinned(&dir, &["check", "--size", "32x24", "--save", "new/deeper"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("new/deeper/gpu.png").is_file() && dir.join("new/deeper/cpu.png").is_file());
    std::fs::write(dir.join("afile"), "x").unwrap();
    let o = pinned(&dir, &["check", "--size", "32x24", "--save", "afile"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--save afile: is a file; expected a folder"),
        "{}",
        stderr(&o)
    );
}

/// `litmus lint` checks scene files without rendering: valid ones say what they hold (with the
/// warnings a render gives), a bad one exits 2 naming its line, and nothing is written.
#[test]
fn lint_validates_scene_files_without_rendering() {
    let dir = temp_dir("lint");
    std::fs::write(dir.join("cube.toml"), "[[object]]\nmesh = { cube = {} }\n").unwrap();
    std::fs::write(dir.join("bad.toml"), "[image]\nwidth = -3\n").unwrap();
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/default.toml");
    let o = pinned(&dir, &["lint", example.to_str().unwrap(), "cube.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("default.toml: ok (5 objects, 14604 triangles, 2 lights)"),
        "{out}"
    );
    assert!(
        out.contains("cube.toml: ok (1 object, 12 triangles, 0 lights)"),
        "{out}"
    );
    assert!(
        stderr(&o).starts_with("litmus: warning: cube.toml: no [[light]]"),
        "{}",
        stderr(&o)
    );
    let o = pinned(&dir, &["lint", "bad.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).starts_with("litmus: error: bad.toml:2:9: image.width"),
        "{}",
        stderr(&o)
    );
    assert_eq!(stderr(&o).lines().count(), 1);
    let o = pinned(&dir, &["lint", "cube.toml", "bad.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("1 of 2 scene files have errors: bad.toml"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        files_in(&dir),
        ["bad.toml", "cube.toml"],
        "lint writes nothing"
    );
}
