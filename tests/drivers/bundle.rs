//! Bundles, as the driver developer who receives one uses them: every file there, the worst
//! pixel's values true to the images, the capture replayed with RenderDoc's own Python module
//! (the bundle's replay.py, no litmus) giving the device's image pixel for pixel, and the
//! README's command reproducing the failure from a copy of the folder elsewhere. Made by `fuzz`
//! for a finding and by `conform --bundle` for failing cases, on both drivers.

use std::path::Path;

use crate::common::{self, PYTHON, litmus_in, text};
use litmus::pixels::Rgba8;

const FILES: [&str; 11] = [
    "README.txt",
    "case.toml",
    "case.amber",
    "device.png",
    "reference.png",
    "diff.png",
    "explain.txt",
    "capture.rdc",
    "info.json",
    "replay.py",
    "commands.txt",
];

/// A command line as the README spells it: words, some in single quotes.
fn words(line: &str) -> Vec<String> {
    let (mut out, mut word, mut quoted, mut any) = (Vec::new(), String::new(), false, false);
    for c in line.chars() {
        match c {
            '\'' => {
                quoted = !quoted;
                any = true;
            }
            ' ' if !quoted => {
                if any {
                    out.push(std::mem::take(&mut word));
                }
                any = false;
            }
            c => {
                word.push(c);
                any = true;
            }
        }
    }
    if any {
        out.push(word);
    }
    out
}

/// The command the README gives after the comment line starting `# {what}`.
fn command(readme: &str, what: &str) -> Vec<String> {
    let mut lines = readme.lines().map(str::trim);
    lines
        .find(|l| l.starts_with(&format!("# {what}")))
        .and_then(|_| lines.next())
        .map(words)
        .unwrap_or_else(|| panic!("no `# {what}` command in the README:\n{readme}"))
}

/// Check the bundle `dir` of a case the device `device` fails: its files, its worst pixel, its
/// capture replayed by RenderDoc, its reproduction from a copy elsewhere.
/// `env` is what the failure needs besides the bundle (a mutant), for the reproduction.
fn check_bundle(dir: &Path, device: &str, env: &[(&str, &str)]) {
    for f in FILES {
        assert!(dir.join(f).is_file(), "{}: no {f}", dir.display());
    }
    let readme = std::fs::read_to_string(dir.join("README.txt")).unwrap();
    assert!(readme.contains(&format!("run on {device}")), "{readme}");
    // The worst pixel as the README states it is the images' pixel, and explain's.
    let line = readme
        .lines()
        .find_map(|l| l.strip_prefix("The pixel that differs most: "))
        .unwrap_or_else(|| panic!("no worst pixel:\n{readme}"));
    let (xy, rest) = line.split_once(' ').unwrap();
    let (x, y) = xy.split_once(',').unwrap();
    let (x, y): (u32, u32) = (x.parse().unwrap(), y.parse().unwrap());
    let device_png = Rgba8::read_png(&dir.join("device.png")).unwrap();
    let reference = Rgba8::read_png(&dir.join("reference.png")).unwrap();
    let rgba = |p: [u8; 4]| format!("{} {} {} {}", p[0], p[1], p[2], p[3]);
    assert!(
        rest.contains(&format!(
            "the device wrote RGBA {}, the reference has {}.",
            rgba(device_png.get(x, y)),
            rgba(reference.get(x, y))
        )),
        "{line}"
    );
    assert_ne!(device_png.get(x, y), reference.get(x, y));
    let explain = std::fs::read_to_string(dir.join("explain.txt")).unwrap();
    assert!(
        explain.starts_with(&format!("pixel ({x}, {y}) of case.toml")),
        "{explain}"
    );
    // The devices as `info --json` lists them, the one judged among them.
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("info.json")).unwrap()).unwrap();
    let names: Vec<&str> = info["devices"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["name"].as_str().unwrap())
        .collect();
    assert!(names.contains(&device), "{names:?}");

    // RenderDoc replays the capture, without litmus, to the device's image.
    let o = std::process::Command::new(PYTHON)
        .args(["replay.py", "capture.rdc", &x.to_string(), &y.to_string()])
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "replay.py: {}", text(&o));
    let said: serde_json::Value = serde_json::from_slice(&o.stdout).expect("replay.py's JSON");
    let replayed = Rgba8::read_png(&dir.join("replayed.png")).unwrap();
    assert_eq!(
        (replayed.width, replayed.height),
        (device_png.width, device_png.height)
    );
    assert!(
        replayed.pixels == device_png.pixels,
        "{}: the replayed color target differs from device.png",
        dir.display()
    );
    assert_eq!(
        said["pixel"]["rgba8"],
        serde_json::json!(device_png.get(x, y))
    );
    assert!(
        !said["pixel"]["history"].as_array().unwrap().is_empty(),
        "{said}"
    );
    std::fs::remove_file(dir.join("replayed.png")).unwrap();

    // The case as an Amber script fails under amber on the device, naming the worst pixel
    // first, as the README says to run it.
    assert!(readme.contains("  amber -v 1.2 case.amber\n"), "{readme}");
    if common::require_amber() {
        let icd = match device.contains("llvmpipe") {
            true => common::LAVAPIPE_ICD,
            false => common::SWIFTSHADER_ICD,
        };
        let run = common::run_amber(dir, icd, &["case.amber".into()], &[]);
        assert_eq!(run.code, Some(1), "{}", run.output);
        assert!(
            run.output.contains(&format!("Probe failed at: {x}, {y}\n")),
            "{}",
            run.output
        );
    }

    // A copy of the folder elsewhere reproduces the failure by the README's command.
    let copy = common::temp_dir("bundle-copy");
    for entry in common::walk(dir) {
        let rel = entry.strip_prefix(dir).unwrap();
        std::fs::create_dir_all(copy.join(rel).parent().unwrap()).unwrap();
        std::fs::copy(&entry, copy.join(rel)).unwrap();
    }
    let args = command(&readme, "judge it again");
    assert_eq!(args[0], "litmus", "{args:?}");
    let args: Vec<&str> = args[1..].iter().map(String::as_str).collect();
    let o = common::litmus()
        .args(&args)
        .envs(env.iter().copied())
        .current_dir(&copy)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{args:?}: {}", text(&o));
    assert!(text(&o).contains("1 cases: Fail 1"), "{}", text(&o));
}

/// The device's full name, as `info --json` lists it.
fn device_named(part: &str) -> String {
    let o = common::litmus_ok(Path::new("."), &["info", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    v["devices"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["name"].as_str().unwrap().to_string())
        .find(|n| n.contains(part))
        .unwrap_or_else(|| panic!("no device named {part}: {v}"))
}

#[test]
fn a_fuzz_finding_is_a_bundle_whose_capture_replays_to_the_device_image() {
    if !common::require_renderdoc() {
        return;
    }
    let dir = common::temp_dir("bundle-fuzz");
    // Seed 1's case 20 shows lavapipe's screen-space interpolation bug (the first to).
    let o = litmus_in(
        &dir,
        &[
            "--device", "llvmpipe", "fuzz", "--out", "f", "--cases", "21", "--seed", "1", "--quiet",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let findings: Vec<_> = std::fs::read_dir(dir.join("f/findings"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(findings.len(), 1, "{findings:?}");
    let device = device_named("llvmpipe");
    assert!(device.starts_with("llvmpipe"), "{device}");
    check_bundle(&findings[0], &device, &[]);
    // The page links the bundle's README and capture.
    let page = std::fs::read_to_string(dir.join("f/index.html")).unwrap();
    let name = findings[0]
        .file_name()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    for f in ["README.txt", "capture.rdc", "device.png"] {
        assert!(
            page.contains(&format!("findings/{name}/{f}")),
            "{f} not on the page"
        );
    }
}

#[test]
fn conform_bundles_failing_cases_up_to_its_limit() {
    if !common::require_renderdoc() {
        return;
    }
    let dir = common::temp_dir("bundle-conform");
    let o = litmus_in(
        &dir,
        &[
            "--device",
            "llvmpipe",
            "conform",
            "--filter",
            "litmus.bug.*",
            "--out",
            "o",
            "--bundle",
            "b",
            "--bundle-max",
            "1",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let out = text(&o);
    assert!(
        out.contains("bundle: b/litmus.bug.noperspective_clip.borders/README.txt"),
        "{out}"
    );
    assert!(
        out.contains("bundles: 1 more failing cases not bundled (--bundle-max)"),
        "{out}"
    );
    let made: Vec<_> = std::fs::read_dir(dir.join("b")).unwrap().collect();
    assert_eq!(made.len(), 1, "one bundle and nothing else in b/");
    let device = device_named("llvmpipe");
    check_bundle(
        &dir.join("b/litmus.bug.noperspective_clip.borders"),
        &device,
        &[],
    );
    // Run again into the same folder: the bundle is replaced, a folder of the user's is not.
    std::fs::create_dir_all(dir.join("b2/litmus.bug.noperspective_clip.borders")).unwrap();
    let o = litmus_in(
        &dir,
        &[
            "--device",
            "llvmpipe",
            "conform",
            "--filter",
            "litmus.bug.noperspective_clip.borders",
            "--out",
            "o2",
            "--bundle",
            "b2",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("exists and is not a litmus bundle"),
        "{}",
        text(&o)
    );
}

/// With a mutant (a wrong shader, in debug builds): a bundle on SwiftShader, and one of a
/// user's case whose mesh and material library lie in other folders of its suite.
#[test]
fn bundles_of_a_mutant_on_swiftshader_and_of_a_user_case_with_its_files() {
    if !cfg!(debug_assertions) || !common::require_renderdoc() || !common::require_swiftshader() {
        return;
    }
    let dir = common::temp_dir("bundle-mutant");
    let suite = dir.join("suite");
    std::fs::create_dir_all(suite.join("meshes/mats")).unwrap();
    std::fs::create_dir_all(suite.join("cases")).unwrap();
    std::fs::write(
        suite.join("meshes/tri.obj"),
        "mtllib mats/tri.mtl\nv -1 -1 0\nv 1 -1 0\nv 0 1 0\nvn 0 0 1\nusemtl shiny\nf 1//1 2//1 3//1\n",
    )
    .unwrap();
    std::fs::write(
        suite.join("meshes/mats/tri.mtl"),
        "newmtl shiny\nKa 0.2 0.2 0.2\nKd 0.6 0.3 0.2\nKs 1 1 1\nNs 40\n",
    )
    .unwrap();
    std::fs::write(
        suite.join("cases/tri.toml"),
        "[image]\nwidth = 48\nheight = 40\n[[light]]\ntype = \"point\"\nposition = [0, 0, 3]\n[[object]]\nmesh = \"../meshes/tri.obj\"\n",
    )
    .unwrap();
    let (ss, lavapipe) = (device_named("SwiftShader"), device_named("llvmpipe"));
    let mutant = [("LITMUS_MUTANT", "no_specular")];
    for (device, args) in [
        (
            &ss,
            vec!["--filter", "litmus.lighting.shininess.s_10.phong"],
        ),
        (&lavapipe, vec!["--suite", "suite", "--no-builtin"]),
    ] {
        let o = common::litmus()
            .args(["--device", device, "conform", "--out", "o", "--bundle", "b"])
            .args(&args)
            .envs(mutant)
            .current_dir(&dir)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        let made: Vec<_> = std::fs::read_dir(dir.join("b"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        assert_eq!(made.len(), 1, "{made:?}");
        let bundle = &made[0];
        if device == &lavapipe {
            // The mesh and its material library, by their places in the suite.
            let case = std::fs::read_to_string(bundle.join("case.toml")).unwrap();
            assert!(case.contains("mesh = \"meshes/tri.obj\""), "{case}");
            assert!(bundle.join("meshes/mats/tri.mtl").is_file());
        }
        // The mutant is what fails: the copy's reproduction needs it too.
        check_bundle(bundle, device, &mutant);
        std::fs::remove_dir_all(dir.join("b")).unwrap();
    }
}

/// Without RenderDoc (LITMUS_RENDERDOC naming no library) a bundle has everything but the
/// capture and says why; a --bundle that is not a folder is refused before anything runs.
#[test]
fn without_renderdoc_a_bundle_says_why_and_a_bad_folder_is_refused_first() {
    let dir = common::temp_dir("bundle-no-renderdoc");
    let case = "litmus.bug.noperspective_clip.near";
    let o = common::litmus()
        .args(["--device", "llvmpipe", "conform", "--filter", case])
        .args(["--out", "o", "--bundle", "b"])
        .env("LITMUS_RENDERDOC", "/nonexistent/librenderdoc.so")
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let bundle = dir.join("b").join(case);
    for f in FILES.iter().filter(|f| **f != "capture.rdc") {
        assert!(bundle.join(f).is_file(), "no {f}");
    }
    assert!(!bundle.join("capture.rdc").exists());
    let readme = std::fs::read_to_string(bundle.join("README.txt")).unwrap();
    assert!(
        readme.contains(
            "No capture: judging the case under RenderDoc failed: --capture: cannot load RenderDoc"
        ),
        "{readme}"
    );
    assert!(readme.contains("The pixel that differs most: "), "{readme}");
    std::fs::write(dir.join("plain"), "x").unwrap();
    let o = litmus_in(
        &dir,
        &[
            "--device", "llvmpipe", "conform", "--filter", case, "--out", "o2", "--bundle", "plain",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("--bundle plain: not a folder"),
        "{}",
        text(&o)
    );
    assert!(!dir.join("o2").exists(), "the run went ahead");
}
