//! `litmus export amber`, as a driver developer uses its scripts: run by Google's amber (no
//! litmus) on lavapipe and on SwiftShader, each driver's scripts giving conform's verdict case
//! by case, drawing litmus's device image byte for byte, failing under a deliberate bug, for a
//! user's lighting function as for litmus's, and for the CTS with nothing beside them.

use std::collections::BTreeMap;
use std::path::Path;

use crate::common::{
    self, LAVAPIPE_ICD, SWIFTSHADER_ICD, litmus_in, litmus_mutant, litmus_ok, run_amber, text,
};
use litmus::pixels::Rgba8;

/// The two drivers: the name `--device` takes and the ICD amber is given.
const DRIVERS: [(&str, &str); 2] = [("llvmpipe", LAVAPIPE_ICD), ("SwiftShader", SWIFTSHADER_ICD)];

/// Both drivers and amber, or the reason to skip (LITMUS_TEST_ALLOW_SKIP=1).
fn ready() -> bool {
    common::require_swiftshader() && common::require_amber()
}

/// conform's status of each case in `out/results.csv`.
fn statuses(out: &Path) -> BTreeMap<String, String> {
    let rows = std::fs::read_to_string(out.join("results.csv")).unwrap();
    rows.lines()
        .skip(1)
        .map(|l| {
            let mut f = l.split(',');
            (f.next().unwrap().to_string(), f.next().unwrap().to_string())
        })
        .collect()
}

/// The scripts in `dir`, by file name, sorted.
fn scripts(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".amber"))
        .collect();
    v.sort();
    v
}

/// The script file of a built-in case (`litmus.a.b` -> `a-b.amber`).
fn script_of(case: &str) -> String {
    format!("{}.amber", litmus::amber::stem(case))
}

/// The whole suite on `device` judged by `judge` twice: by `litmus conform` (each case's
/// status), and exported (what export said, the scripts) and run by amber on `icd`.
struct Both {
    verdicts: BTreeMap<String, String>,
    said: String,
    exported: Vec<String>,
    run: common::AmberRun,
}

fn conform_and_amber(dir: &Path, device: &str, icd: &str, judge: &str) -> Both {
    let c = format!("conform-{device}-{judge}");
    let args = [
        "--device",
        device,
        "conform",
        "--judge",
        judge,
        "--no-rerun",
        "--out",
        &c,
    ];
    let o = litmus_in(dir, &args);
    assert!(matches!(o.status.code(), Some(0 | 1)), "{}", text(&o));
    let e = format!("amber-{device}-{judge}");
    let args = [
        "--device", device, "export", "amber", "--judge", judge, "--out", &e,
    ];
    let said = text(&litmus_ok(dir, &args));
    let exported = scripts(&dir.join(&e));
    let run = run_amber(&dir.join(&e), icd, &exported, &[]);
    Both {
        verdicts: statuses(&dir.join(&c)),
        said,
        exported,
        run,
    }
}

/// Every built-in case exported for each driver and run by amber on it: amber passes exactly
/// the cases conform passes there, fails the ones it fails (lavapipe's noperspective bug), and
/// the cases a driver cannot run (an image side beyond its limit) are not exported, as conform
/// skips them.
#[test]
fn amber_gives_conform_s_verdict_on_every_case_on_both_drivers() {
    if !ready() {
        return;
    }
    let dir = common::temp_dir("amber-suite");
    for (device, icd) in DRIVERS {
        let Both {
            verdicts,
            said,
            exported,
            run,
        } = conform_and_amber(&dir, device, icd, "auto");
        let mut compared = 0;
        for (case, status) in &verdicts {
            let file = script_of(case);
            match status.as_str() {
                "Skip" => {
                    assert!(
                        !exported.contains(&file),
                        "{device}: {case} skipped, exported"
                    );
                    assert!(said.contains(&format!("{case}: not exported")), "{said}");
                }
                "Pass" => assert!(
                    !run.failed.contains(&file),
                    "{device}: {case} passes conform, fails amber:\n{}",
                    run.output
                ),
                _ => assert!(
                    run.failed.contains(&file),
                    "{device}: {case} is {status} in conform, passes amber"
                ),
            }
            compared += (status != "Skip") as usize;
        }
        assert_eq!(
            compared,
            exported.len(),
            "{device}: a script for every case run"
        );
        assert!(compared >= 300, "{device}: {compared}");
        let failing: Vec<&String> = verdicts
            .iter()
            .filter(|(_, s)| *s == "Fail")
            .map(|(c, _)| c)
            .collect();
        match device {
            "llvmpipe" => {
                // The known lavapipe bug fails under amber too.
                assert_eq!(failing.len(), 2, "{failing:?}");
                assert!(
                    failing
                        .iter()
                        .all(|c| c.starts_with("litmus.bug.noperspective_clip."))
                );
                assert_eq!(run.code, Some(1));
            }
            _ => {
                assert!(failing.is_empty(), "{failing:?}");
                assert_eq!(run.code, Some(0), "{}", run.output);
            }
        }
    }
}

/// Judged by the spec's bounds (for a driver litmus does not know), the scripts pass on both
/// drivers wherever conform's spec judge passes.
#[test]
#[ignore = "tier 2 (CI): the whole suite again, twice, within the spec's bounds"]
fn spec_scripts_pass_where_the_spec_judge_does() {
    if !ready() {
        return;
    }
    let dir = common::temp_dir("amber-spec");
    for (device, icd) in DRIVERS {
        let both = conform_and_amber(&dir, device, icd, "spec");
        let (run, e) = (&both.run, format!("amber-{device}-spec"));
        let mut passed = 0;
        for (case, status) in &both.verdicts {
            if status == "Pass" {
                assert!(
                    !run.failed.contains(&script_of(case)),
                    "{device}: {case}:\n{}",
                    run.output
                );
                passed += 1;
            }
        }
        assert!(passed >= 300, "{device}: {passed}");
        let header =
            std::fs::read_to_string(dir.join(&e).join("shading-phong-screen-torus.amber")).unwrap();
        assert!(header.contains("the Vulkan spec's bounds"), "{device}");
    }
}

/// amber's framebuffer (written by `-I framebuffer -i`, which takes B8G8R8A8: `--bgra`) is the
/// device image conform judged, byte for byte, for every shading mode and interpolation on
/// four meshes, on both drivers.
#[test]
fn amber_draws_the_device_image_byte_for_byte() {
    if !ready() {
        return;
    }
    let dir = common::temp_dir("amber-dump");
    let filter = "litmus.shading.*";
    for (device, icd) in DRIVERS {
        let c = format!("conform-{device}");
        litmus_ok(
            &dir,
            &[
                "--device", device, "conform", "--filter", filter, "--images", "all", "--out", &c,
            ],
        );
        let e = format!("bgra-{device}");
        litmus_ok(
            &dir,
            &[
                "--device", device, "export", "amber", "--case", filter, "--bgra", "--out", &e,
            ],
        );
        let mut same = 0;
        for script in scripts(&dir.join(&e)) {
            let png = script.replace(".amber", ".png");
            let run = run_amber(
                &dir.join(&e),
                icd,
                std::slice::from_ref(&script),
                &["-I", "framebuffer", "-i", &png],
            );
            assert_eq!(run.code, Some(0), "{device} {script}: {}", run.output);
            let amber = Rgba8::read_png(&dir.join(&e).join(&png)).unwrap();
            let case = format!(
                "litmus.{}",
                script.trim_end_matches(".amber").replace('-', ".")
            );
            let device_image =
                Rgba8::read_png(&dir.join(&c).join("images").join(&case).join("result.png"))
                    .unwrap();
            assert_eq!(
                (amber.width, amber.height),
                (device_image.width, device_image.height)
            );
            assert!(
                amber.pixels == device_image.pixels,
                "{device} {case}: amber's image differs from litmus's"
            );
            same += 1;
        }
        assert_eq!(same, 32, "{device}");
    }
}

/// A deliberate bug in litmus's shaders (LITMUS_MUTANT, debug builds) or in its pipeline
/// state goes into the scripts: on a correct driver they fail exactly where conform fails
/// under the same bug.
#[test]
fn a_deliberate_bug_s_scripts_fail_where_conform_does() {
    if !cfg!(debug_assertions) || !common::require_amber() {
        return;
    }
    let dir = common::temp_dir("amber-mutant");
    for (mutant, filter) in [
        ("no_specular", "litmus.lighting.term.*"),
        ("depth_compare_always", "litmus.raster.depth.*"),
    ] {
        let c = format!("conform-{mutant}");
        let args = [
            "--device",
            "llvmpipe",
            "conform",
            "--filter",
            filter,
            "--no-rerun",
            "--out",
            &c,
        ];
        let o = litmus_mutant(&dir, mutant, &args);
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        let verdicts = statuses(&dir.join(&c));
        let e = format!("amber-{mutant}");
        let args = [
            "--device", "llvmpipe", "export", "amber", "--case", filter, "--out", &e,
        ];
        let o = litmus_mutant(&dir, mutant, &args);
        assert!(o.status.success(), "{}", text(&o));
        let run = run_amber(&dir.join(&e), LAVAPIPE_ICD, &scripts(&dir.join(&e)), &[]);
        let failing: Vec<String> = verdicts
            .iter()
            .filter(|(_, s)| *s == "Fail")
            .map(|(c, _)| script_of(c))
            .collect();
        assert!(!failing.is_empty(), "{mutant}: no case fails");
        assert_eq!(
            run.failed, failing,
            "{mutant}: amber's failures against conform's"
        );
        if mutant == "depth_compare_always" {
            let s = std::fs::read_to_string(dir.join(&e).join(&failing[0])).unwrap();
            assert!(
                s.contains("COMPARE_OP always"),
                "the state goes into the script"
            );
        }
    }
    // A pipeline state AmberScript has no word for is refused by name, nothing written.
    let o = litmus_mutant(
        &dir,
        "provoking_vertex_last",
        &[
            "export",
            "amber",
            "--case",
            "litmus.shading.flat.*",
            "--out",
            "pv",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("VK_EXT_provoking_vertex"), "{}", text(&o));
    assert!(!dir.join("pv").exists());
}

/// A scene whose background alpha no material writes (so conform's coverage sentinel is its
/// own alpha, and `render` draws what the judge draws).
const OWN_SENTINEL: &str = r#"
[image]
width = 64
height = 48
background = [0.1, 0.1, 0.2, 0.0]

[lighting]
shading = "gouraud"

[[light]]
type = "point"
position = [2.0, 2.0, 3.0]

[material.m]
diffuse = [0.7, 0.4, 0.3]
specular = [0.5, 0.5, 0.5]
shininess = 20

[[object]]
mesh = { sphere = { stacks = 12, slices = 24 } }
material = "m"
"#;

/// A user's lighting function (`--shader`) exported and run by amber draws what `litmus render
/// --shader` draws, on both drivers; and the script says whose function it is.
#[test]
fn a_user_s_function_draws_under_amber_what_render_draws() {
    if !ready() {
        return;
    }
    let dir = common::temp_dir("amber-shader");
    std::fs::write(dir.join("scene.toml"), OWN_SENTINEL).unwrap();
    // Not the lighting model: the normal as a color.
    std::fs::write(
        dir.join("normals.glsl"),
        "vec4 light_and_material(vec3 p, vec3 n, vec3 v) {\n    return vec4(n * 0.5 + 0.5, material.diffuse.a);\n}\n",
    )
    .unwrap();
    let shader = "normals.glsl";
    for (device, icd) in DRIVERS {
        let (r, a) = (
            format!("render-{device}.png"),
            format!("amber-{device}.png"),
        );
        let s = format!("scene-{device}.amber");
        litmus_ok(
            &dir,
            &[
                "--device",
                device,
                "--shader",
                shader,
                "render",
                "scene.toml",
                "-o",
                &r,
            ],
        );
        litmus_ok(
            &dir,
            &[
                "--device",
                device,
                "--shader",
                shader,
                "export",
                "amber",
                "scene.toml",
                "--bgra",
                "-o",
                &s,
            ],
        );
        let script = std::fs::read_to_string(dir.join(&s)).unwrap();
        assert!(
            script.contains("(normals.glsl)"),
            "the script names the function"
        );
        // The expectations are the model's, of litmus's function: the user's fails them...
        let run = run_amber(
            &dir,
            icd,
            std::slice::from_ref(&s),
            &["-I", "framebuffer", "-i", &a],
        );
        assert_eq!(run.code, Some(1), "{}", run.output);
        assert!(run.output.contains("Probe failed at"), "{}", run.output);
        let (rendered, drawn) = (
            Rgba8::read_png(&dir.join(&r)).unwrap(),
            Rgba8::read_png(&dir.join(&a)).unwrap(),
        );
        // ... and draws what litmus draws with it, not litmus's function.
        assert!(
            rendered.pixels == drawn.pixels,
            "{device}: amber's image of the user's function differs from render's"
        );
        litmus_ok(
            &dir,
            &["--device", device, "render", "scene.toml", "-o", "own.png"],
        );
        assert!(
            Rgba8::read_png(&dir.join("own.png")).unwrap().pixels != drawn.pixels,
            "{device}"
        );
    }
}

/// `--cts`: the scripts hold every expectation inline (the CTS's amber loads no PNG), and
/// index.txt and mustpass.txt name them as VK-GL-CTS reads them; copied alone into another
/// folder, they run.
#[test]
fn cts_scripts_are_self_contained_and_indexed() {
    if !common::require_amber() {
        return;
    }
    let dir = common::temp_dir("amber-cts");
    let filter = "litmus.lighting.term.*";
    let o = litmus_ok(
        &dir,
        &[
            "--device", "llvmpipe", "export", "amber", "--case", filter, "--cts", "litmus",
            "--out", "cts",
        ],
    );
    assert!(
        text(&o).contains("external/vulkancts/data/vulkan/amber/litmus/"),
        "{}",
        text(&o)
    );
    let names = std::fs::read_to_string(dir.join("cts/mustpass.txt")).unwrap();
    let index = std::fs::read_to_string(dir.join("cts/index.txt")).unwrap();
    let files = scripts(&dir.join("cts"));
    assert_eq!(files.len(), 15);
    assert_eq!(names.lines().count(), 15);
    assert!(
        names
            .lines()
            .any(|l| l == "dEQP-VK.litmus.lighting-term-specular-phong"),
        "{names}"
    );
    for (line, file) in index.lines().zip(&files) {
        let stem = file.trim_end_matches(".amber");
        assert!(
            line.starts_with(&format!("{{\t\"{file}\",\t\"{stem}\",\t\"litmus."))
                && line.ends_with("\t},"),
            "{line}"
        );
    }
    assert!(
        !std::fs::read_dir(dir.join("cts")).unwrap().any(|e| e
            .unwrap()
            .path()
            .extension()
            .is_some_and(|x| x == "png"))
    );
    let alone = dir.join("alone");
    std::fs::create_dir_all(&alone).unwrap();
    for f in &files {
        let s = std::fs::read_to_string(dir.join("cts").join(f)).unwrap();
        assert!(!s.contains("FILE PNG") && s.contains("SPIRV-HEX"), "{f}");
        std::fs::write(alone.join(f), s).unwrap();
    }
    let run = run_amber(&alone, LAVAPIPE_ICD, &files, &[]);
    assert_eq!(run.code, Some(0), "{}", run.output);
    // Outside the CTS, an exact case compares the whole image too, against the PNG beside it.
    let args = [
        "--device",
        "llvmpipe",
        "export",
        "amber",
        "--case",
        "litmus.raster.fan.*",
        "--out",
        "fan",
    ];
    litmus_ok(&dir, &args);
    let s = std::fs::read_to_string(dir.join("fan/raster-fan-n_8.amber")).unwrap();
    assert!(s.contains("\nEXPECT framebuffer EQ_BUFFER expected\n"));
    assert!(
        s.contains("BUFFER expected FORMAT R8G8B8A8_UNORM FILE PNG raster-fan-n_8.expected.png\n")
    );
    let expected = Rgba8::read_png(&dir.join("fan/raster-fan-n_8.expected.png")).unwrap();
    assert_eq!((expected.width, expected.height), (64, 64));
    let run = run_amber(
        &dir.join("fan"),
        LAVAPIPE_ICD,
        &scripts(&dir.join("fan")),
        &[],
    );
    assert_eq!(run.code, Some(0), "{}", run.output);
}

/// A user suite's case that needs a device feature says so in its script (DEVICE_FEATURE) and
/// in the CTS index; a device without it is not given the script (conform's Skip).
#[test]
fn a_case_s_required_feature_is_in_its_script() {
    if !ready() {
        return;
    }
    let dir = common::temp_dir("amber-feature");
    let suite = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/suite");
    let suite = suite.to_str().unwrap();
    let o = litmus_ok(
        &dir,
        &[
            "--device",
            "SwiftShader",
            "export",
            "amber",
            suite,
            "--cts",
            "suite",
            "--out",
            "ss",
        ],
    );
    assert!(text(&o).contains("5 scripts"), "{}", text(&o));
    let s = std::fs::read_to_string(dir.join("ss/device-depth_bounds.amber")).unwrap();
    assert!(s.contains("\nDEVICE_FEATURE depthBounds\n"));
    let index = std::fs::read_to_string(dir.join("ss/index.txt")).unwrap();
    assert!(index.contains("\"Features.depthBounds\""), "{index}");
    let run = run_amber(
        &dir.join("ss"),
        SWIFTSHADER_ICD,
        &scripts(&dir.join("ss")),
        &[],
    );
    assert_eq!(run.code, Some(0), "{}", run.output);
    // lavapipe lacks depthBounds: that case is left out, said so; the golden case is the
    // driver's own golden image.
    let o = litmus_ok(
        &dir,
        &[
            "--device", "llvmpipe", "export", "amber", suite, "--out", "lvp",
        ],
    );
    assert!(text(&o).contains("user.device.depth_bounds: not exported, the device cannot run it: needs the feature depthBounds"), "{}", text(&o));
    let files = scripts(&dir.join("lvp"));
    assert_eq!(files.len(), 4, "{files:?}");
    assert_eq!(
        run_amber(&dir.join("lvp"), LAVAPIPE_ICD, &files, &[]).code,
        Some(0)
    );
}
