//! User suites (`litmus conform --suite DIR`), as a user runs them: examples/suite on lavapipe
//! and on SwiftShader, mixed with built-in cases and sharded, golden images blessed and a changed
//! image caught, and case files with mistakes getting located errors.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Output;

use crate::common::{litmus_in, temp_dir};

const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/suite");

/// `litmus conform ARGS` on lavapipe (unless ARGS name a device).
fn conform(dir: &Path, args: &[&str]) -> Output {
    let mut all = vec!["conform"];
    if !args.contains(&"--device") {
        all.extend(["--device", "llvmpipe"]);
    }
    all.extend(args);
    litmus_in(dir, &all)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// results.csv as (case, status, metric).
fn results(out: &Path) -> Vec<(String, String, String)> {
    let text = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let mut r = csv::Reader::from_reader(text.as_bytes());
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            (rec[0].to_string(), rec[1].to_string(), rec[3].to_string())
        })
        .collect()
}

fn row(out: &Path, case: &str) -> (String, String) {
    results(out)
        .into_iter()
        .find(|(c, _, _)| c == case)
        .map(|(_, s, m)| (s, m))
        .unwrap_or_else(|| panic!("{case} not in {}", out.display()))
}

/// A copy of examples/suite to change.
fn copy_of_example(tag: &str) -> (common::TempDir, PathBuf) {
    let root = temp_dir(tag);
    let dir = root.join("suite");
    for f in common::walk(Path::new(EXAMPLE)) {
        let rel = f.strip_prefix(EXAMPLE).unwrap();
        let to = dir.join(rel);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::copy(&f, &to).unwrap();
    }
    (root, dir)
}

#[test]
fn the_example_suite_runs_on_lavapipe_with_a_skip_for_the_missing_feature() {
    let dir = temp_dir("suite-example");
    let o = conform(
        &dir,
        &[
            "--suite",
            EXAMPLE,
            "--no-builtin",
            "--out",
            "out",
            "--images",
            "all",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.join("out");
    let names: Vec<String> = results(&out).into_iter().map(|r| r.0).collect();
    assert_eq!(
        names,
        [
            "user.device.depth_bounds",
            "user.golden.spot_floor",
            "user.lighting.attenuation",
            "user.lighting.spot_cone",
            "user.lighting.two_sided",
        ]
    );
    let (status, metric) = row(&out, "user.device.depth_bounds");
    assert_eq!(status, "Skip");
    assert!(
        metric.starts_with("needs the feature depthBounds, which the device lacks (llvmpipe"),
        "{metric}"
    );
    // The golden image was blessed on lavapipe: the same image again.
    let (status, metric) = row(&out, "user.golden.spot_floor");
    assert_eq!(status, "Pass");
    assert!(metric.contains("spot_floor.png max_diff=0 "), "{metric}");
    assert!(metric.ends_with("deviating_pixels=0"), "{metric}");
    for case in ["attenuation", "spot_cone"] {
        let (status, metric) = row(&out, &format!("user.lighting.{case}"));
        assert_eq!(status, "Pass", "{case}: {metric}");
        assert!(metric.ends_with("over_2=0"), "{case}: {metric}");
    }
    // The report says what each reference is.
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("reference (golden image "), "golden caption");
    assert!(html.contains("reference (CPU model)"), "model caption");
    let golden_dir = out.join("images/user.golden.spot_floor");
    let reference = std::fs::read(golden_dir.join("reference.png")).unwrap();
    assert_eq!(
        litmus::pixels::Rgba8::read_png(&golden_dir.join("reference.png")).unwrap(),
        litmus::pixels::Rgba8::read_png(&Path::new(EXAMPLE).join("golden/spot_floor.png")).unwrap(),
        "{} bytes",
        reference.len()
    );
}

#[test]
fn the_example_suite_passes_on_swiftshader_with_builtin_cases_and_the_feature_there() {
    if !common::require_swiftshader() {
        return;
    }
    let dir = temp_dir("suite-swiftshader");
    let o = litmus_in(
        &dir,
        &[
            "--driver-file",
            common::SWIFTSHADER_ICD,
            "--device",
            "SwiftShader",
            "conform",
            "--suite",
            EXAMPLE,
            "--filter",
            "litmus.lighting.term.*",
            "--filter",
            "user.*",
            "--out",
            "out",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // With the built-in cases of the terms: all pass, the depthBounds case too.
    let rows = results(&dir.join("out"));
    assert_eq!(rows.len(), 15 + 5);
    assert!(rows.iter().all(|r| r.1 == "Pass"), "{rows:?}");
    // The lavapipe-blessed golden image holds within its position-deviation tolerance.
    let (_, metric) = row(&dir.join("out"), "user.golden.spot_floor");
    assert!(metric.ends_with("deviating_pixels=0"), "{metric}");
}

#[test]
fn suite_cases_are_listed_and_filtered_among_the_builtin_ones() {
    let dir = temp_dir("suite-list");
    let list = |extra: &[&str]| {
        let mut args = vec!["--suite", EXAMPLE, "--list"];
        args.extend(extra);
        let o = conform(&dir, &args);
        assert!(o.status.success(), "{}", stderr(&o));
        String::from_utf8(o.stdout).unwrap()
    };
    let all = list(&[]);
    let lines: Vec<&str> = all.lines().collect();
    assert_eq!(lines.iter().filter(|l| l.starts_with("user.")).count(), 5);
    assert!(lines.iter().filter(|l| l.starts_with("litmus.")).count() >= 300);
    assert_eq!(
        list(&["--filter", "user.lighting.*"]),
        "user.lighting.attenuation\nuser.lighting.spot_cone\nuser.lighting.two_sided\n"
    );
    // --show prints the case file.
    let o = conform(
        &dir,
        &["--suite", EXAMPLE, "--show", "user.lighting.spot_cone"],
    );
    let shown = String::from_utf8(o.stdout).unwrap();
    let file = std::fs::read_to_string(Path::new(EXAMPLE).join("lighting/spot_cone.toml")).unwrap();
    assert!(shown.ends_with(&file), "{shown}");
}

#[test]
fn suite_and_builtin_cases_in_two_merged_shards_are_one_run() {
    let dir = temp_dir("suite-shards");
    let filters = [
        "--suite",
        EXAMPLE,
        "--filter",
        "litmus.lighting.term.ambient.*",
        "--filter",
        "user.*",
    ];
    let run = |out: &str, shard: Option<&str>| {
        let mut args = filters.to_vec();
        args.extend(["--out", out]);
        if let Some(s) = shard {
            args.extend(["--shard", s]);
        }
        let o = conform(&dir, &args);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    run("whole", None);
    run("s1", Some("1/2"));
    run("s2", Some("2/2"));
    let o = litmus_in(&dir, &["conform", "merge", "merged", "s1", "s2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let strip = |rows: Vec<(String, String, String)>| -> Vec<(String, String)> {
        rows.into_iter().map(|(c, s, _)| (c, s)).collect()
    };
    let whole = strip(results(&dir.join("whole")));
    assert_eq!(whole.len(), 8);
    assert_eq!(whole, strip(results(&dir.join("merged"))));
    assert_eq!(
        whole
            .iter()
            .filter(|(c, _)| c.starts_with("litmus."))
            .count(),
        3
    );
}

#[test]
fn a_golden_image_is_blessed_then_a_changed_image_is_caught() {
    let (root, suite) = copy_of_example("suite-bless");
    let dir = root.to_path_buf();
    let case = suite.join("golden/spot_floor.toml");
    let golden = suite.join("golden/spot_floor.png");
    std::fs::remove_file(&golden).unwrap();
    let s = suite.to_str().unwrap();
    let only = ["--suite", s, "--no-builtin", "--filter", "user.golden.*"];
    let with = |extra: &[&str]| {
        let mut a = only.to_vec();
        a.extend(extra);
        conform(&dir, &a)
    };

    // Without its reference the case file is a mistake, located.
    let o = with(&["--out", "out"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("golden/spot_floor.toml:")
            && err.contains(": expect.reference.image: ")
            && err.contains("no such file")
            && err.contains("--update-references"),
        "{err}"
    );
    assert_eq!(
        err.lines().filter(|l| l.contains("error")).count(),
        1,
        "{err}"
    );
    let o = litmus_in(&dir, &["lint", case.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "lint: {}", stderr(&o));

    // Blessing writes the device's image: the bytes `litmus render` writes for the file.
    let o = with(&["--update-references", "--out", "bless"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (status, metric) = row(&dir.join("bless"), "user.golden.spot_floor");
    assert_eq!(
        (status.as_str(), metric.starts_with("reference written: ")),
        ("Pass", true)
    );
    let o = litmus_in(
        &dir,
        &[
            "render",
            "--device",
            "llvmpipe",
            case.to_str().unwrap(),
            "-o",
            "rendered.png",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&golden).unwrap(),
        std::fs::read(dir.join("rendered.png")).unwrap()
    );
    let o = with(&["--update-references", "--out", "bless2"]);
    assert!(o.status.success());
    let (_, metric) = row(&dir.join("bless2"), "user.golden.spot_floor");
    assert!(metric.starts_with("reference unchanged: "), "{metric}");
    let o = with(&["--out", "same"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        row(&dir.join("same"), "user.golden.spot_floor")
            .1
            .contains(" max_diff=0 ")
    );

    // The material changes: the run fails, with the three images and the golden caption.
    let text = std::fs::read_to_string(&case).unwrap();
    let changed = text.replace(
        "diffuse = [0.78, 0.57, 0.11]",
        "diffuse = [0.78, 0.30, 0.11]",
    );
    assert_ne!(text, changed);
    std::fs::write(&case, &changed).unwrap();
    let o = with(&["--out", "moved"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let (status, metric) = row(&dir.join("moved"), "user.golden.spot_floor");
    assert_eq!(status, "Fail");
    let deviating: u64 = metric
        .rsplit("deviating_pixels=")
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(deviating > 1000, "{metric}");
    let images = dir.join("moved/images/user.golden.spot_floor");
    for f in ["reference.png", "result.png", "diff.png"] {
        assert!(images.join(f).is_file(), "{f}");
    }
    assert_eq!(
        std::fs::read(images.join("reference.png")).unwrap(),
        std::fs::read(&golden).unwrap(),
        "the report shows the golden image as the reference"
    );
    let html = std::fs::read_to_string(dir.join("moved/report.html")).unwrap();
    assert!(html.contains("reference (golden image "), "{html}");

    // An EXR reference holds the same 8-bit values.
    std::fs::write(
        &case,
        text.replace("\"spot_floor.png\"", "\"spot_floor.exr\""),
    )
    .unwrap();
    let o = with(&["--update-references", "--out", "exr"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(suite.join("golden/spot_floor.exr").is_file());
    let o = with(&["--out", "exr-check"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        row(&dir.join("exr-check"), "user.golden.spot_floor")
            .1
            .contains(" max_diff=0 ")
    );
}

#[test]
fn golden_images_with_edges_are_blessed_per_driver() {
    if !common::require_swiftshader() {
        return;
    }
    let dir = temp_dir("suite-per-driver");
    std::fs::create_dir_all(dir.join("cases")).unwrap();
    let sphere = "[image]\nwidth = 64\nheight = 64\n[[light]]\ndirection = [-0.4, -0.5, -0.77]\n\
[material.m]\ndiffuse = [0.8, 0.5, 0.2]\nspecular = [0.9, 0.9, 0.9]\nshininess = 20.0\n\
[camera]\neye = [0.0, 0.0, 3.2]\n[[object]]\nmesh = { sphere = {} }\nmaterial = \"m\"\n\
[expect.reference]\nimage = \"golden/sphere.{driver}.png\"\n";
    std::fs::write(dir.join("cases/sphere.toml"), sphere).unwrap();
    let on = |device: &str, extra: &[&str]| {
        let mut args = vec!["--driver-file", common::SWIFTSHADER_ICD, "--device", device];
        args.extend(["conform", "--suite", "cases", "--no-builtin"]);
        args.extend(extra);
        litmus_in(&dir, &args)
    };
    let lavapipe = dir.join("cases/golden/sphere.mesa_llvmpipe.png");
    let swiftshader = dir.join("cases/golden/sphere.google_swiftshader.png");
    // The suite loads without the images: each driver's is looked for when it runs.
    let o = on("llvmpipe", &["--update-references", "--out", "bless-lp"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(lavapipe.is_file() && !swiftshader.exists());
    let o = on("SwiftShader", &["--out", "ss-unblessed"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let (status, metric) = row(&dir.join("ss-unblessed"), "user.sphere");
    assert_eq!(status, "Fail");
    assert!(
        metric.starts_with(
            "no golden image for this driver: cases/golden/sphere.google_swiftshader.png"
        ),
        "{metric}"
    );
    let o = on("SwiftShader", &["--update-references", "--out", "bless-ss"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The drivers rasterize the silhouette differently: their golden images differ.
    let (a, b) = (
        litmus::pixels::Rgba8::read_png(&lavapipe).unwrap(),
        litmus::pixels::Rgba8::read_png(&swiftshader).unwrap(),
    );
    assert_ne!(a, b);
    for (device, out) in [("llvmpipe", "lp"), ("SwiftShader", "ss")] {
        let o = on(device, &["--out", out]);
        assert!(o.status.success(), "{device}: {}", stderr(&o));
        let (status, metric) = row(&dir.join(out), "user.sphere");
        assert_eq!(status, "Pass");
        assert!(metric.contains(" max_diff=0 "), "{device}: {metric}");
    }
}

/// A suite of one case file with `text` (and a second file if given), and the error its run
/// gives: exit 2, one line.
fn mistake(files: &[(&str, &str)], extra: &[&str]) -> String {
    let dir = temp_dir("suite-mistake");
    for (name, text) in files {
        let p = dir.join("cases").join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
    let mut args = vec!["--suite", "cases", "--no-builtin", "--list"];
    args.extend(extra);
    let o = conform(&dir, &args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    err.trim_end()
        .strip_prefix("litmus: error: ")
        .unwrap_or_else(|| panic!("{err}"))
        .to_string()
}

const CUBE: &str = "[[light]]\n[[object]]\nmesh = { cube = {} }\n";

#[test]
fn case_files_with_mistakes_get_located_errors() {
    let case = |expect: &str| format!("{CUBE}{expect}");
    let one = |expect: &str| mistake(&[("a/c.toml", &case(expect))], &[]);
    let e = one("[expect]\ncompare = \"treshold\"\n");
    assert!(
        e.starts_with("cases/a/c.toml:5:11: expect.compare: expected one of exact, threshold, position-deviation, coverage, found \"treshold\""),
        "{e}"
    );
    let e = one("[expect]\nthreshhold = 2\n");
    assert!(
        e.starts_with("cases/a/c.toml:5:1: ") && e.contains("did you mean `threshold`?"),
        "{e}"
    );
    let e = one("[expect]\nthreshold = 3\n");
    assert!(
        e.contains("expect.threshold: applies to compare = \"threshold\""),
        "{e}"
    );
    let e = one("[expect]\ncompare = \"threshold\"\nthreshold = 300\n");
    assert!(
        e.contains("6:13: expect.threshold: expected an integer in 0..=255, found 300"),
        "{e}"
    );
    let e = one("[expect.requires]\nfeatures = [\"depthBound\"]\n");
    assert!(
        e.starts_with("cases/a/c.toml:5:13: expect.requires.features: `depthBound` is not a VkPhysicalDeviceFeatures member litmus knows; did you mean `depthBounds`?"),
        "{e}"
    );
    let e = one("[expect.requires]\nlimits = { maxImageDimension2d = 4096 }\n");
    assert!(e.contains("did you mean `maxImageDimension2D`?"), "{e}");
    let e = one("[expect.requires]\nlimits = { maxImageDimension2D = -1 }\n");
    assert!(
        e.contains("expect.requires.limits.maxImageDimension2D: expected the least value"),
        "{e}"
    );
    let e = one("[expect.reference]\nimage = \"g.{drivers}.png\"\n");
    assert!(
        e.contains("the only placeholder a file name may hold is {driver}"),
        "{e}"
    );
    let e = one("[expect.reference]\nimage = \"g.jpg\"\n");
    assert!(
        e.contains("expect.reference.image: expected a .png or .exr file, found \"g.jpg\""),
        "{e}"
    );
    let e = one("[expect.reference]\ncompare = \"exact\"\n");
    assert!(e.contains("expect.reference: expected `image = "), "{e}");
    let e = one("[expect]\ncompare = \"exact\"\n[expect.reference]\nimage = \"g.png\"\n");
    assert!(
        e.contains("5:11: expect.compare: a case with a reference image is judged against it"),
        "{e}"
    );
    let e = mistake(&[("c.toml", "[[object]]\nmesh = \"missing.obj\"\n")], &[]);
    assert!(e.starts_with("cases/c.toml:2:8: object[0].mesh: "), "{e}");
    let e = mistake(&[("my.case.toml", CUBE)], &[]);
    assert!(
        e.contains("my.case.toml: a case's file and folder names may hold only letters"),
        "{e}"
    );
    let e = mistake(&[("c.toml", "[expect\n")], &[]);
    assert!(e.starts_with("cases/c.toml:1:"), "{e}");

    // Suites that name a case twice, a folder that is not one, an empty one, no suite at all.
    let dir = temp_dir("suite-twice");
    for s in ["one/x", "two/x"] {
        std::fs::create_dir_all(dir.join(s)).unwrap();
        std::fs::write(dir.join(s).join("c.toml"), CUBE).unwrap();
    }
    let o = conform(&dir, &["--suite", "one", "--suite", "two", "--list"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("two/x/c.toml: names the case user.x.c, as one/x/c.toml does"),
        "{err}"
    );
    for (args, says) in [
        (
            vec!["--suite", "nowhere"],
            "--suite nowhere: cannot read the folder",
        ),
        (
            vec!["--suite", "one/x/c.toml"],
            "--suite one/x/c.toml: not a folder",
        ),
        (
            vec!["--no-builtin"],
            "--no-builtin: give the cases to run with --suite DIR",
        ),
    ] {
        let mut a = args.clone();
        a.push("--list");
        let o = conform(&dir, &a);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
    }
    std::fs::create_dir_all(dir.join("empty/sub")).unwrap();
    let o = conform(&dir, &["--suite", "empty", "--list"]);
    assert!(
        stderr(&o).contains("--suite empty: no *.toml case files below it"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_plain_scene_file_is_a_case_with_the_default_compare() {
    let dir = temp_dir("suite-plain");
    std::fs::create_dir_all(dir.join("cases")).unwrap();
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/examples/default.toml"),
        dir.join("cases/default.toml"),
    )
    .unwrap();
    let o = conform(&dir, &["--suite", "cases", "--no-builtin", "--out", "out"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (status, metric) = row(&dir.join("out"), "user.default");
    assert_eq!(status, "Pass");
    // Threshold 2 against the CPU model, as the built-in suite's usual.
    assert!(metric.contains(" over_2=0"), "{metric}");
    let o = litmus_in(&dir, &["lint", "cases/default.toml"]);
    let said = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        said.starts_with("cases/default.toml: ok (") && !said.contains("conformance case"),
        "{said}"
    );
}
