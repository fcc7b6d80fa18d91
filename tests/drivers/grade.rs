//! `litmus grade`: a user's lighting function judged term by term and its mistake named, and
//! the same function everywhere (`--shader`). The user's files are tests/grade/student.glsl (a
//! correct function written apart from litmus's) and each catalogued mistake made in it by one
//! edit; the mistakes that live in litmus's stages, which no user's file can make, are made by
//! LITMUS_MUTANT in a debug build. Every run has the validation layer on.
//!
//! The first tier grades litmus's own lighting.glsl on both drivers, the student's file, one
//! catalogued mistake, one outside the catalogue, a compile error, an endless loop, and checks
//! `render --shader`, `check`, `conform` and `dump` with a user's file. The second tier grades
//! every catalogued mistake.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Output;

use litmus::gpu::mutant::{Place, SHADER_MUTANTS};
use serde_json::Value;

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn student() -> String {
    std::fs::read_to_string(manifest().join("tests/grade/student.glsl")).unwrap()
}

/// The student's file with one mistake: each (find, replace) must match once.
fn with_mistake(edits: &[(&str, &str)]) -> String {
    let mut s = student();
    for (find, replace) in edits {
        assert_eq!(
            s.matches(find).count(),
            1,
            "`{find}` is in student.glsl once"
        );
        s = s.replace(find, replace);
    }
    s
}

/// Each catalogued mistake of the function, as a student makes it in student.glsl.
fn edits(mistake: &str) -> Vec<(&'static str, &'static str)> {
    match mistake {
        "no_emissive" => vec![(
            "material.emission.rgb + frame.global_ambient",
            "frame.global_ambient",
        )],
        "no_ambient" => vec![
            (" + frame.global_ambient.rgb * material.ambient.rgb;", ";"),
            (
                "vec3 a = frame.lights[i].ambient.rgb * material.ambient.rgb;",
                "vec3 a = vec3(0.0);",
            ),
        ],
        "no_diffuse" => vec![("vec3 dif = nl * frame", "vec3 dif = 0.0 * frame")],
        "no_specular" => vec![("(a + dif + spec)", "(a + dif)")],
        "specular_ungated" => vec![("if (dot(n, l) > 0.0) {", "if (true) {")],
        "reflection_vector" => vec![(
            "float nh = max(dot(n, h), 0.0);",
            "float nh = max(dot(reflect(-l, n), eye), 0.0);",
        )],
        "no_attenuation" => vec![("factor = attenuation_of(i, d);", "factor = 1.0;")],
        "spot_no_cutoff" => vec![("if (c < frame.lights[i].spot_cos_cutoff) {", "if (false) {")],
        "spot_no_exponent" => vec![(
            "return e == 0.0 ? 1.0 : pow(max(c, 0.0), e);",
            "return 1.0;",
        )],
        "infinite_viewer" => vec![("vec3 eye = v;", "vec3 eye = frame.viewer_axis.xyz;")],
        "half_unnormalized" => vec![("vec3 h = normalize(l + eye);", "vec3 h = l + eye;")],
        "directional_not_negated" => vec![(
            "l = -frame.lights[i].direction.xyz;",
            "l = frame.lights[i].direction.xyz;",
        )],
        "cutoff_angle" => vec![(
            "if (c < frame.lights[i].spot_cos_cutoff) {",
            "if (acos(c) > frame.lights[i].spot_cos_cutoff) {",
        )],
        "no_quadratic" => vec![(
            "return 1.0 / (k.x + k.y * d + k.z * d * d);",
            "return 1.0 / (k.x + k.y * d);",
        )],
        "no_spot" => vec![("factor *= spot_of(i, l);", "factor *= 1.0;")],
        "ndotl_unclamped" => vec![("float nl = max(dot(n, l), 0.0);", "float nl = dot(n, l);")],
        "view_from_origin" => vec![("vec3 eye = v;", "vec3 eye = normalize(-p);")],
        _ => Vec::new(),
    }
}

/// `litmus [DEVICE] grade FILE --json` with validation, and its JSON.
fn grade(device: &str, file: &Path, mutant: Option<&str>) -> (Output, Value) {
    grade_with(device, file, mutant, &[])
}

/// The same with more arguments to `grade`.
fn grade_with(device: &str, file: &Path, mutant: Option<&str>, extra: &[&str]) -> (Output, Value) {
    let mut cmd = crate::common::litmus();
    cmd.args([
        "--driver-file",
        common::SWIFTSHADER_ICD,
        "--device",
        device,
        "--validate",
    ])
    .arg("grade")
    .arg(file)
    .arg("--json")
    .args(extra)
    .env_remove("LITMUS_MUTANT");
    if let Some(m) = mutant {
        cmd.env("LITMUS_MUTANT", m);
    }
    let out = cmd.output().expect("litmus runs");
    let json = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "grade {}: not JSON ({e}): {}",
            file.display(),
            common::text(&out)
        )
    });
    (out, json)
}

fn term<'a>(json: &'a Value, name: &str) -> &'a Value {
    json["terms"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["term"] == name)
        .unwrap_or_else(|| panic!("no term {name} in {json}"))
}

fn verdicts(json: &Value) -> Vec<(String, String)> {
    json["terms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| {
            (
                t["term"].as_str().unwrap().to_string(),
                t["verdict"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

/// The diagnosis: (term, the mistake named) a failing term.
fn diagnosed(json: &Value) -> Vec<(&str, Option<&str>)> {
    json["diagnosis"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| (d["term"].as_str().unwrap(), d["mistake"].as_str()))
        .collect()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A mistake's grade: it fails exactly its own terms, every other term passes or is not judged
/// because one of those fails, and the diagnosis of each failing term names it.
fn assert_diagnosed(json: &Value, mistake: &str, own: &[&str]) {
    assert_all_diagnosed(json, &[(mistake, own)]);
}

/// The grade of a file with several mistakes, of distinct terms: each fails its own terms
/// and is named for them; the other terms pass or are not judged because one of those fails.
fn assert_all_diagnosed(json: &Value, mistakes: &[(&str, &[&str])]) {
    let what: Vec<&str> = mistakes.iter().map(|(m, _)| *m).collect();
    let owner = |t: &str| {
        mistakes
            .iter()
            .find(|(_, terms)| terms.contains(&t))
            .map(|(m, _)| *m)
    };
    assert_eq!(json["pass"], false, "{what:?}: {json}");
    for (t, v) in verdicts(json) {
        if let Some(m) = owner(&t) {
            assert_eq!(v, "fail", "{m} fails {t}: {json}");
            continue;
        }
        match v.as_str() {
            "pass" => {}
            "not_judged" => {
                let by: Vec<&str> = term(json, &t)["set_aside_by"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|b| b.as_str().unwrap())
                    .collect();
                assert!(
                    by.iter().all(|b| owner(b).is_some()),
                    "{what:?}: {t} set aside by {by:?}"
                );
            }
            other => panic!("{what:?}: {t} is {other}, expected pass: {json}"),
        }
    }
    let named = diagnosed(json);
    let failing: usize = mistakes.iter().map(|(_, terms)| terms.len()).sum();
    assert_eq!(named.len(), failing, "{what:?}: {named:?}");
    for (t, m) in named {
        assert_eq!(m, owner(t), "{what:?}: the diagnosis of {t}: {json}");
    }
}

#[test]
fn litmus_own_lighting_grades_all_pass_on_both_drivers() {
    if !common::require_swiftshader() {
        return;
    }
    let file = manifest().join("shaders/lighting.glsl");
    for device in ["llvmpipe", "SwiftShader"] {
        let (out, json) = grade(device, &file, None);
        assert!(out.status.success(), "{device}: {}", common::text(&out));
        assert_eq!(json["pass"], true, "{device}: {json}");
        let names: Vec<String> = verdicts(&json).into_iter().map(|(t, _)| t).collect();
        assert_eq!(names, litmus::grade::TERMS, "{device}");
        for (t, v) in verdicts(&json) {
            assert_eq!(v, "pass", "{device}: {t}");
            assert!(
                term(&json, &t)["probes"].as_u64().unwrap() >= 18,
                "{device}: {t}"
            );
        }
        assert!(json["probes"].as_u64().unwrap() > 900, "{json}");
        assert!(json["diagnosis"].as_array().unwrap().is_empty());
        // Its cost against itself: not flagged; lavapipe's loop cap noted as possible (the
        // file loops over the lights), SwiftShader has none.
        let cost = &json["cost"];
        assert_eq!(cost["slow"], false, "{device}: {cost}");
        assert!(cost["probes"].as_u64().unwrap() >= 10, "{device}: {cost}");
        assert_eq!(cost["loop_cap"], device == "llvmpipe", "{device}: {cost}");
    }
}

#[test]
fn a_students_function_passes_and_its_mistake_is_named_with_pictures() {
    let dir = common::temp_dir("grade-student");
    let (out, json) = grade(
        "llvmpipe",
        &manifest().join("tests/grade/student.glsl"),
        None,
    );
    assert!(out.status.success(), "{}", common::text(&out));
    assert_eq!(json["pass"], true, "{json}");

    let file = write(
        &dir,
        "mine.glsl",
        &with_mistake(&edits("reflection_vector")),
    );
    let html = dir.join("report");
    let (out, json) = grade_with("llvmpipe", &file, None, &["--html", html.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", common::text(&out));
    assert_diagnosed(&json, "reflection_vector", &["specular"]);
    let s = term(&json, "specular");
    assert!(s["failing_pixels"].as_u64().unwrap() > 1000, "{s}");
    // The worst pixel: the user's value beside the model's, with the model's numbers.
    let w = &s["worst"];
    assert_ne!(w["yours"], w["model"], "{w}");
    let lines: Vec<&str> = w["model_terms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l.as_str().unwrap())
        .collect();
    assert!(lines.iter().any(|l| l.contains("n.h = ")), "{lines:?}");
    // The stderr line says what failed (the table's rows: the unit test of report.rs).
    assert!(common::text(&out).contains("failing: specular (reflection_vector)"));
    let page = std::fs::read_to_string(html.join("index.html")).unwrap();
    for img in [
        "specular-result.png",
        "specular-reference.png",
        "specular-diff.png",
        "specular-mistake.png",
    ] {
        assert!(page.contains(img), "{img} on the page");
        let png = litmus::pixels::Rgba8::read_png(&html.join(img)).unwrap();
        assert_eq!((png.width, png.height), (96, 72), "{img}");
    }
    // The mistake's picture is the user's, pixel for pixel within the tolerance.
    let a = litmus::pixels::Rgba8::read_png(&html.join("specular-result.png")).unwrap();
    let b = litmus::pixels::Rgba8::read_png(&html.join("specular-mistake.png")).unwrap();
    let m = litmus::metrics::compare(&a, &b, &litmus::metrics::Coverage::Alpha(0)).unwrap();
    assert!(m.max_diff <= litmus::grade::TOLERANCE, "{}", m.report());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_mistake_outside_the_catalogue_fails_its_term_and_is_unknown() {
    let dir = common::temp_dir("grade-unknown");
    // A headlight: the diffuse term's cosine taken with the view vector instead of the light's.
    let text = with_mistake(&[(
        "float nl = max(dot(n, l), 0.0);",
        "float nl = max(dot(n, eye), 0.0);",
    )]);
    let (out, json) = grade("llvmpipe", &write(&dir, "headlight.glsl", &text), None);
    assert_eq!(out.status.code(), Some(1), "{}", common::text(&out));
    assert_eq!(term(&json, "diffuse")["verdict"], "fail");
    for t in ["emissive", "ambient", "specular"] {
        assert_eq!(term(&json, t)["verdict"], "pass", "{t}");
    }
    let d = &json["diagnosis"][0];
    assert_eq!(
        (d["term"].as_str(), d["mistake"].as_str()),
        (Some("diffuse"), None),
        "{d}"
    );
    assert!(d["candidates"].as_u64().unwrap() >= 4, "{d}");
    assert!(d["reproduced"].as_f64().unwrap() < 0.99, "{d}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_compile_error_is_file_line_col_and_exits_2() {
    let dir = common::temp_dir("grade-errors");
    let cases = [
        (
            "typo.glsl",
            "vec4 light_and_material(vec3 p, vec3 n, vec3 v) {\n    vec3 c = material.emission.rgb;\n    return vec4(c * nrm, 1.0);\n}\n",
            "typo.glsl:3:21: 'nrm' : undeclared identifier",
        ),
        (
            "named.glsl",
            "vec4 light_and_materal(vec3 p, vec3 n, vec3 v) {\n    return vec4(1.0);\n}\n",
            "named.glsl:1:1: no vec4 light_and_material(vec3 p, vec3 n, vec3 v) defined",
        ),
        (
            "vec3.glsl",
            "// returns the emission\nvec3 light_and_material(vec3 p, vec3 n, vec3 v) {\n    return material.emission.rgb;\n}\n",
            "vec3.glsl:2:6: litmus calls vec4 light_and_material(vec3 p, vec3 n, vec3 v)",
        ),
    ];
    // As many `../` as reach `/` from the test's folder, wherever TMPDIR puts it.
    let up = "../".repeat(dir.canonicalize().unwrap().components().count() - 1);
    let escape = (
        format!("#include \"{up}etc/passwd\"\n"),
        format!(
            "escape.glsl:1:1: {up}etc/passwd: resolves to /etc/passwd, outside the shader's folder"
        ),
    );
    let cases = cases
        .iter()
        .map(|(n, t, e)| (*n, t.to_string(), e.to_string()))
        .chain([("escape.glsl", escape.0, escape.1)]);
    for (name, text, expected) in cases {
        let file = write(&dir, name, &text);
        for args in [
            vec!["grade", name],
            vec!["render", "--shader", name, "-o", "x.png"],
        ] {
            let o = common::litmus_in(&dir, &args);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {}", common::text(&o));
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(
                err.starts_with(&format!("litmus: error: {expected}")),
                "{args:?}: {err}"
            );
            assert_eq!(err.lines().count(), 1, "one line: {err}");
        }
        assert!(file.is_file() && !dir.join("x.png").exists());
    }
    // An include beside the file is fine; the template compiles and returns the emission alone.
    write(
        &dir,
        "helpers.glsl",
        "vec3 emission() { return material.emission.rgb; }\n",
    );
    write(
        &dir,
        "main.glsl",
        "#include \"helpers.glsl\"\nvec4 light_and_material(vec3 p, vec3 n, vec3 v) { return vec4(emission(), 1.0); }\n",
    );
    let o = common::litmus_in(
        &dir,
        &[
            "render",
            "--shader",
            "main.glsl",
            "--size",
            "32x24",
            "-o",
            "a.png",
        ],
    );
    assert!(o.status.success(), "{}", common::text(&o));
    let template = common::litmus_in(&dir, &["grade", "--template"]);
    assert!(template.status.success());
    std::fs::write(dir.join("t.glsl"), &template.stdout).unwrap();
    let text = String::from_utf8_lossy(&template.stdout);
    for name in [
        "frame.lights[i]",
        "light_count()",
        "light_kind(i)",
        "spot_cos_cutoff",
        "material.shininess",
        "frame.global_ambient",
    ] {
        assert!(text.contains(name), "the template documents {name}");
    }
    let o = common::litmus_in(
        &dir,
        &[
            "render", "--shader", "t.glsl", "--size", "32x24", "-o", "b.png",
        ],
    );
    assert!(o.status.success(), "{}", common::text(&o));
    let o = common::litmus_in(
        &dir,
        &[
            "render",
            "--mistake",
            "no_ambient",
            "--size",
            "32x24",
            "-o",
            "c.png",
            "--term",
            "emissive",
        ],
    );
    assert!(o.status.success(), "{}", common::text(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_endless_loop_is_stopped_by_the_timeout() {
    if !common::require_swiftshader() {
        return;
    }
    let dir = common::temp_dir("grade-loop");
    // lavapipe ends every loop after 65,535 turns; SwiftShader runs this one for ever.
    let file = write(
        &dir,
        "loop.glsl",
        "vec4 light_and_material(vec3 p, vec3 n, vec3 v) {\n    vec3 c = material.emission.rgb;\n    for (int j = 0; j < 2000000000 + light_count(); j++) {\n        for (int i = 0; i < 2000000000 + light_count(); i++) { c = c * 0.5 + n * 0.001; }\n    }\n    return vec4(c, 1.0);\n}\n",
    );
    let start = std::time::Instant::now();
    let o = crate::common::litmus()
        .args([
            "--driver-file",
            common::SWIFTSHADER_ICD,
            "--device",
            "SwiftShader",
        ])
        .args(["grade", "--timeout", "3", "--json"])
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", common::text(&o));
    assert!(
        start.elapsed().as_secs() < 30,
        "stopped after one timeout: {:?}",
        start.elapsed()
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("light_and_material did not finish on 1 probe (an endless loop?)"),
        "{err}"
    );
    let json: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(json["broken"][0]["status"], "Timeout", "{json}");
    assert_eq!(json["pass"], false);
    assert!(
        verdicts(&json).iter().any(|(_, v)| v == "not_run"),
        "{json}"
    );
    // A single render stops too, after its frame's deadline, exit 1 and one line.
    let o = crate::common::litmus()
        .args([
            "--driver-file",
            common::SWIFTSHADER_ICD,
            "--device",
            "SwiftShader",
            "render",
            "--size",
            "16x12",
            "--shader",
        ])
        .arg(&file)
        .arg("-o")
        .arg(dir.join("x.png"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", common::text(&o));
    // The library returns the error; the device is abandoned, not torn down under the work.
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("a frame did not finish within 20 s"), "{err}");
    assert!(err.contains("not torn down: end the process"), "{err}");
    assert_eq!(err.matches("error:").count(), 1, "one line: {err}");
    assert!(!dir.join("x.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The PNG `litmus render ARGS` writes, as bytes.
fn render_bytes(dir: &Path, args: &[&str]) -> Vec<u8> {
    let mut a = vec!["render"];
    a.extend_from_slice(args);
    a.extend(["--size", "160x120", "-o", "out.png"]);
    let o = common::litmus_in(dir, &a);
    assert!(o.status.success(), "{a:?}: {}", common::text(&o));
    std::fs::read(dir.join("out.png")).unwrap()
}

#[test]
fn the_same_function_everywhere_render_check_conform_dump() {
    let dir = common::temp_dir("grade-everywhere");
    let lighting = manifest().join("shaders/lighting.glsl");
    let lighting = lighting.to_str().unwrap();
    // litmus's own file as a user's: the very bytes of litmus's render, in every mode.
    for shading in ["flat", "gouraud", "phong", "unlit"] {
        let own = render_bytes(&dir, &["--shading", shading]);
        let theirs = render_bytes(&dir, &["--shading", shading, "--shader", lighting]);
        assert!(
            own == theirs,
            "{shading}: render --shader lighting.glsl differs from render"
        );
    }
    let mine = write(&dir, "mine.glsl", &with_mistake(&edits("no_specular")));
    let mine = mine.to_str().unwrap();
    // A mistake changes the picture; --term isolates a term by input for a user's function.
    assert!(render_bytes(&dir, &["--shader", mine]) != render_bytes(&dir, &[]));
    assert!(
        render_bytes(&dir, &["--shader", mine, "--term", "diffuse"])
            == render_bytes(&dir, &["--term", "diffuse"])
    );
    let o = common::litmus_in(
        &dir,
        &[
            "render", "--shader", mine, "--term", "normal", "-o", "n.png",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", common::text(&o));
    // check judges the user's function against the model.
    let ok = common::litmus_in(&dir, &["check", "--shader", lighting, "--size", "160x120"]);
    assert!(ok.status.success(), "{}", common::text(&ok));
    let bad = common::litmus_in(&dir, &["check", "--shader", mine, "--size", "160x120"]);
    assert_eq!(bad.status.code(), Some(1), "{}", common::text(&bad));
    // conform: a driver tester's shaders through the suite.
    let student = manifest().join("tests/grade/student.glsl");
    let conform = |shader: &str, out: &str| {
        common::litmus_in(
            &dir,
            &[
                "conform",
                "--shader",
                shader,
                "--filter",
                "litmus.lighting.spot.*",
                "--no-rerun",
                "--out",
                out,
            ],
        )
    };
    let o = conform(student.to_str().unwrap(), "c1");
    assert!(o.status.success(), "{}", common::text(&o));
    let o = conform(mine, "c2");
    assert_eq!(o.status.code(), Some(1), "{}", common::text(&o));
    // The CPU backend has only the model's own lighting.
    let o = common::litmus_in(
        &dir,
        &[
            "render",
            "--backend",
            "cpu",
            "--shader",
            mine,
            "-o",
            "cpu.png",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", common::text(&o));
    // dump: every frame drawn with the user's function.
    let o = common::litmus_in(
        &dir,
        &[
            "dump", "--shader", mine, "--frames", "2", "--orbit", "90", "--size", "160x120",
            "--out", "frames",
        ],
    );
    assert!(o.status.success(), "{}", common::text(&o));
    let first = std::fs::read(dir.join("frames/frame_0.png")).unwrap();
    assert!(
        first == render_bytes(&dir, &["--shader", mine]),
        "a dump's first frame is render's"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The catalogue in ten files, each with mistakes of terms that do not hide each other
/// (a dependent term, such as attenuation, stays judged through the terms that pass), so each
/// failing term is named for its own mistake; the stages' mistakes by LITMUS_MUTANT.
const CATALOGUE: [(&[&str], Option<&str>); 10] = [
    (
        &["no_emissive", "no_attenuation", "spot_no_cutoff"],
        Some("two_sided_sign"),
    ),
    (
        &[
            "no_ambient",
            "no_quadratic",
            "spot_no_exponent",
            "infinite_viewer",
        ],
        None,
    ),
    (&["no_diffuse", "view_from_origin", "cutoff_angle"], None),
    (&["ndotl_unclamped", "reflection_vector", "no_spot"], None),
    (&["specular_ungated", "no_attenuation"], None),
    (&["half_unnormalized", "spot_no_cutoff"], None),
    (&["no_specular", "no_quadratic"], None),
    (&["directional_not_negated", "no_emissive"], None),
    (&["no_emissive"], Some("unnormalized_normal")),
    (&[], Some("subpixel_offset")),
];

#[test]
#[ignore = "tier 2 (CI): every catalogued mistake graded and named (10 grades)"]
fn every_catalogued_mistake_fails_its_own_terms_and_is_named() {
    // Every mistake is in some file.
    for m in SHADER_MUTANTS {
        let placed = CATALOGUE
            .iter()
            .any(|(edited, env)| edited.contains(&m.name) || *env == Some(m.name));
        assert!(placed, "{} is in no file of CATALOGUE", m.name);
        if m.place == Place::Function {
            assert!(!edits(m.name).is_empty(), "{}: no student's edit", m.name);
        }
    }
    if !cfg!(debug_assertions) {
        return; // the stages' mistakes need LITMUS_MUTANT
    }
    let dir = common::temp_dir("grade-catalogue");
    let next = std::sync::Mutex::new(CATALOGUE.iter().enumerate());
    // Two grades at a time: a grade's stages leave one of the two cores idle now and then.
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    let Some((i, (edited, env))) = next.lock().unwrap().next() else {
                        break;
                    };
                    let all: Vec<(&str, &str)> = edited.iter().flat_map(|m| edits(m)).collect();
                    let file = write(&dir, &format!("mistakes-{i}.glsl"), &with_mistake(&all));
                    let (out, json) = grade("llvmpipe", &file, *env);
                    assert_eq!(
                        out.status.code(),
                        Some(1),
                        "{edited:?}: {}",
                        common::text(&out)
                    );
                    let terms = |m: &str| litmus::gpu::mutant::shader_mutant(m).unwrap().terms;
                    let expected: Vec<(&str, &[&str])> = edited
                        .iter()
                        .copied()
                        .chain(*env)
                        .map(|m| (m, terms(m)))
                        .collect();
                    assert_all_diagnosed(&json, &expected);
                    eprintln!("{expected:?}: {:?}", verdicts(&json));
                }
            });
        }
    });
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
#[ignore = "tier 2 (CI): docs/grading.md's walk-through files (two grades)"]
fn the_walkthroughs_files_grade_as_docs_grading_md_says() {
    let examples = manifest().join("examples/grade");
    let (out, json) = grade("llvmpipe", &examples.join("first.glsl"), None);
    assert_eq!(out.status.code(), Some(1), "{}", common::text(&out));
    let named = diagnosed(&json);
    assert_eq!(
        named,
        [
            ("specular", Some("reflection_vector")),
            ("attenuation", Some("no_attenuation")),
            ("spot", Some("no_spot"))
        ],
        "{json}"
    );
    for t in ["emissive", "ambient", "diffuse", "two_sided"] {
        assert_eq!(term(&json, t)["verdict"], "pass", "{t}");
    }
    let (out, json) = grade("llvmpipe", &examples.join("second.glsl"), None);
    assert!(out.status.success(), "{}", common::text(&out));
    assert_eq!(json["pass"], true, "{json}");
}

#[test]
fn a_suite_is_graded_on_its_own_cases() {
    let dir = common::temp_dir("grade-suite");
    let suite = manifest().join("examples/suite");
    let suite = suite.to_str().unwrap();
    let (out, json) = grade_with(
        "llvmpipe",
        &manifest().join("shaders/lighting.glsl"),
        None,
        &["--suite", suite],
    );
    assert!(out.status.success(), "{}", common::text(&out));
    let probes = json["probes"].as_u64().unwrap();
    assert!(
        (20..200).contains(&probes),
        "the suite's few cases: {probes} probes"
    );
    let file = write(&dir, "noatt.glsl", &with_mistake(&edits("no_attenuation")));
    let (out, json) = grade_with("llvmpipe", &file, None, &["--suite", suite]);
    assert_eq!(out.status.code(), Some(1), "{}", common::text(&out));
    assert_diagnosed(&json, "no_attenuation", &["attenuation"]);
    // The suite has mixed attenuation only: the single-coefficient parts have no case.
    let parts: Vec<(&str, &str)> = term(&json, "attenuation")["parts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["part"].as_str().unwrap(), p["verdict"].as_str().unwrap()))
        .collect();
    assert_eq!(
        parts,
        [
            ("constant", "untested"),
            ("linear", "untested"),
            ("quadratic", "untested"),
            ("mixed", "fail")
        ]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// An assignment scores the grade: a part's share of a term's points, a term set aside earning
/// nothing, a required term first, verdicts without the mistakes when the assignment says so,
/// the points in the JSON and on exit 1's one line; a mistake in the assignment is exit 2 at
/// its place, before any probe runs.
#[test]
fn an_assignment_scores_parts_and_shows_only_what_it_says() {
    let dir = common::temp_dir("grade-assignment");
    // Every term right but the spot exponent (spot_no_exponent): spot's cutoff part passes,
    // its exponent part fails, and `sum` is set aside by spot.
    let second = std::fs::read_to_string(manifest().join("examples/grade/second.glsl")).unwrap();
    let edited = second.replace("pow(max(c, 0.0), L.spot_exponent)", "1.0");
    assert_ne!(edited, second);
    let file = write(&dir, "noexp.glsl", &edited);
    let assignment = write(
        &dir,
        "a.toml",
        "required = [\"specular\"]\nfeedback = \"verdicts\"\n[points]\nspot = 4\ntwo_sided = 2\nsum = 1\n",
    );
    let o = crate::common::litmus()
        .args(["grade", "--json", "--assignment"])
        .arg(&assignment)
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", common::text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("noexp.glsl: 4 of 7 points"), "{err}");
    assert_eq!(err.matches("error:").count(), 1, "{err}");
    let json: Value = serde_json::from_slice(&o.stdout).unwrap();
    let a = &json["assignment"];
    assert_eq!(
        (a["score"].as_f64(), a["max_score"].as_f64()),
        (Some(4.0), Some(7.0)),
        "{a}"
    );
    let terms: Vec<(String, f64, String)> = a["terms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| {
            (
                t["term"].as_str().unwrap().to_string(),
                t["points"].as_f64().unwrap(),
                t["why"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    assert_eq!(
        terms,
        [
            ("spot".to_string(), 2.0, "1 of 2 parts pass".to_string()),
            ("two_sided".to_string(), 2.0, String::new()),
            ("sum".to_string(), 0.0, "not judged: needs spot".to_string()),
        ]
    );
    // Verdicts only: no mistake named, no worst pixel shown.
    assert_eq!(
        json["diagnosis"].as_array().map(Vec::len),
        Some(0),
        "{json}"
    );
    assert!(
        json["terms"]
            .as_array()
            .unwrap()
            .iter()
            .all(|t| t["worst"].is_null())
    );
    assert!(!String::from_utf8_lossy(&o.stdout).contains("spot_no_exponent"));

    // The assignment's time limit cuts the probes' --timeout: a function that does not return
    // (two nested loops: lavapipe's cap of 65,535 turns a loop leaves 4e9) stops at 2 s, not 30.
    let endless = write(
        &dir,
        "loop.glsl",
        "vec4 light_and_material(vec3 p, vec3 n, vec3 v) {\n    vec3 c = material.emission.rgb;\n    for (int j = 0; j < 2000000000 + light_count(); j++) {\n        for (int i = 0; i < 2000000000 + light_count(); i++) { c = c * 0.5 + n * 0.001; }\n    }\n    return vec4(c, 1.0);\n}\n",
    );
    let limited = write(
        &dir,
        "limited.toml",
        "time_limit = 2\n[points]\ndiffuse = 1\n",
    );
    let start = std::time::Instant::now();
    let o = crate::common::litmus()
        .args(["grade", "--json", "--timeout", "30", "--assignment"])
        .arg(&limited)
        .arg(&endless)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", common::text(&o));
    assert!(start.elapsed().as_secs() < 20, "{:?}", start.elapsed());
    let json: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(json["broken"][0]["status"], "Timeout", "{json}");
    assert_eq!(json["assignment"]["score"].as_f64(), Some(0.0), "{json}");

    let bad = write(&dir, "bad.toml", "[points]\nspot = 4\nshine = 1\n");
    let o = crate::common::litmus()
        .args(["grade", "--assignment"])
        .arg(&bad)
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", common::text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.toml:3:1: points: `shine` is not a term: expected one of emissive,"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A function with the right colors and a wrong alpha: each failing term says the alpha is what
/// differs and what the model's alpha is, and shows it (not two equal colors); no catalogued
/// mistake is tried, as none changes the alpha alone.
#[test]
fn a_wrong_alpha_is_named_as_the_alpha() {
    let dir = common::temp_dir("grade-alpha");
    let second = std::fs::read_to_string(manifest().join("examples/grade/second.glsl")).unwrap();
    let edited = second.replace(
        "return vec4(clamp(color, 0.0, 1.0), material.diffuse.a);",
        "return vec4(clamp(color, 0.0, 1.0), 0.5);",
    );
    assert_ne!(edited, second);
    let file = write(&dir, "alpha.glsl", &edited);
    let o = crate::common::litmus()
        .args(["grade", "--json", "-q"])
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", common::text(&o));
    let json: Value = serde_json::from_slice(&o.stdout).unwrap();
    let failing: Vec<String> = verdicts(&json)
        .into_iter()
        .filter(|(_, v)| v == "fail")
        .map(|(t, _)| t)
        .collect();
    assert_eq!(
        failing,
        ["emissive", "ambient", "diffuse", "specular"],
        "{json}"
    );
    for d in json["diagnosis"].as_array().unwrap() {
        assert_eq!(d["channels"], serde_json::json!(["alpha"]), "{d}");
        assert!(d["mistake"].is_null() && d["candidates"] == 0, "{d}");
    }
    let worst = &json["terms"][0]["worst"];
    assert_eq!(
        (worst["yours"][3].as_u64(), worst["model"][3].as_u64()),
        (Some(128), Some(255))
    );
    let rgb = |v: &Value| v.as_array().unwrap()[..3].to_vec();
    assert_eq!(rgb(&worst["yours"]), rgb(&worst["model"]), "{worst}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A function right in every term but with a loop that never ends: lavapipe's loop limiter
/// ends it after 65,535 turns, so it returns, slowly. The grade flags it against litmus's own
/// function on the same probes, counts its loops' turns on the slow probes (the SPIR-V pass of
/// src/gpu/loop_limit.rs) and, as they reached the limit, stops as another driver's timeout
/// would: those probes time out, the terms not run earn nothing.
#[test]
fn an_endless_loop_on_lavapipe_is_counted_and_stopped_as_a_timeout() {
    let dir = common::temp_dir("grade-slow");
    let file = write(&dir, "slow.glsl", &busy_loop("2000000000"));
    let limited = write(&dir, "a.toml", "time_limit = 30\n[points]\ndiffuse = 1\n");
    let start = std::time::Instant::now();
    let o = crate::common::litmus()
        .args(["--device", "llvmpipe", "grade", "--json", "--assignment"])
        .arg(&limited)
        .arg(&file)
        .output()
        .unwrap();
    let json: Value =
        serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}", common::text(&o)));
    assert_eq!(o.status.code(), Some(1), "{}", common::text(&o));
    assert!(start.elapsed().as_secs() < 30, "{:?}", start.elapsed());
    let cost = &json["cost"];
    assert_eq!(
        (&cost["slow"], &cost["loop_cap"], &cost["capped"]),
        (&Value::Bool(true), &Value::Bool(true), &Value::Bool(true)),
        "{cost}"
    );
    assert!(cost["ratio"].as_f64().unwrap() > 10.0, "{cost}");
    // Measured by lavapipe's timestamps on warm frames, the slowest probe of each side named.
    assert_eq!(cost["timestamps"], true, "{cost}");
    let (slowest, litmus) = (&cost["slowest"], &cost["litmus_slowest"]);
    assert!(
        slowest["probe"]
            .as_str()
            .unwrap()
            .starts_with("probe.diffuse."),
        "{cost}"
    );
    let ratio = slowest["seconds"].as_f64().unwrap() / litmus["seconds"].as_f64().unwrap();
    assert!(
        (ratio - cost["ratio"].as_f64().unwrap()).abs() < 1e-6,
        "{cost}"
    );
    // Every covered pixel of a counted probe ran into the limit; each such probe is a timeout.
    let counted = cost["loop_limit"].as_array().expect("probes counted");
    let limited: Vec<&str> = counted
        .iter()
        .filter(|c| c["pixels"].as_u64().unwrap() > 100)
        .map(|c| c["probe"].as_str().unwrap())
        .collect();
    assert!(!limited.is_empty(), "{cost}");
    let broken: Vec<&str> = json["broken"]
        .as_array()
        .unwrap()
        .iter()
        .inspect(|b| assert_eq!(b["status"], "Timeout", "{b}"))
        .map(|b| b["probe"].as_str().unwrap())
        .collect();
    assert_eq!(broken, limited, "{json}");
    assert!(
        json["stopped"].as_str().is_some_and(|s| s.starts_with(
            "a loop of light_and_material ran into lavapipe's limit of 65,535 turns (counted)"
        )),
        "{json}"
    );
    assert_eq!(json["pass"], false);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A loop that ends, but turns 5,000 times a light doing sin and cos: far slower than
/// litmus's function (flagged), its frames as long as an endless loop's on lavapipe, yet its
/// turns counted stay under the limit: graded to the end, every term passing.
#[test]
fn a_long_loop_that_ends_is_flagged_slow_and_graded_to_the_end() {
    let dir = common::temp_dir("grade-long");
    let file = write(&dir, "long.glsl", &busy_loop("5000"));
    let assignment = write(&dir, "a.toml", "[points]\ndiffuse = 1\n");
    let o = crate::common::litmus()
        .args(["--device", "llvmpipe", "grade", "--json", "--assignment"])
        .arg(&assignment)
        .arg(&file)
        .output()
        .unwrap();
    let json: Value =
        serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}", common::text(&o)));
    assert!(o.status.success(), "{}", common::text(&o));
    let cost = &json["cost"];
    assert_eq!(
        (&cost["slow"], &cost["capped"]),
        (&Value::Bool(true), &Value::Bool(false)),
        "{cost}"
    );
    let counted = cost["loop_limit"].as_array().expect("probes counted");
    assert!(
        !counted.is_empty() && counted.iter().all(|c| c["pixels"] == 0),
        "{cost}"
    );
    assert!(
        json["stopped"].is_null() && json["broken"] == serde_json::json!([]),
        "{json}"
    );
    assert_eq!(json["pass"], true, "{json}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// examples/grade/second.glsl with a loop of `turns` (plus the lights) of sin and cos before
/// it returns, its result kept (so the compiler keeps the loop).
fn busy_loop(turns: &str) -> String {
    let second = std::fs::read_to_string(manifest().join("examples/grade/second.glsl")).unwrap();
    let end = "    return vec4(clamp(color, 0.0, 1.0), material.diffuse.a);";
    let busy = format!(
        "    float k = 0.0;\n    for (int i = 0; i < {turns} + light_count(); i++) {{ k = fract(sin(k * 1.618 + p.x) * 43758.5 + cos(k + p.y) * 0.5); }}\n    if (k > 2.0) {{ color = vec3(1.0); }}\n{end}"
    );
    let edited = second.replace(end, &busy);
    assert_ne!(edited, second);
    edited
}

/// A function that returns a NaN (or an infinity): an 8-bit image shows it as black (or full),
/// so the grade draws the worst probe again with the function's value read where it is not
/// finite, and names it: the table's `(NaN)`, the diagnosis's pixel counts, no catalogued
/// mistake tried.
#[test]
fn a_nan_or_an_infinity_is_named_as_such() {
    let dir = common::temp_dir("grade-nan");
    let second = std::fs::read_to_string(manifest().join("examples/grade/second.glsl")).unwrap();
    let end = "return vec4(clamp(color, 0.0, 1.0), material.diffuse.a);";
    let assignment = write(&dir, "a.toml", "[points]\nemissive = 1\nambient = 1\n");
    let grade = |name: &str, ret: &str| -> (Output, Value) {
        let file = write(&dir, name, &second.replace(end, ret));
        let o = crate::common::litmus()
            .args(["grade", "--json", "-q", "--assignment"])
            .arg(&assignment)
            .arg(&file)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{}", common::text(&o));
        let json: Value = serde_json::from_slice(&o.stdout).unwrap();
        (o, json)
    };
    // sqrt of a negative number everywhere.
    let (_, json) = grade(
        "nan.glsl",
        "return vec4(clamp(color, 0.0, 1.0), material.diffuse.a) + vec4(sqrt(-1.0 - dot(n, n)));",
    );
    let d = json["diagnosis"].as_array().unwrap();
    assert_eq!(d.len(), 2, "{json}");
    for d in d {
        assert!(d["mistake"].is_null() && d["candidates"] == 0, "{d}");
        let nan = d["nonfinite"]["nan_pixels"].as_u64().unwrap();
        assert!(nan > 100, "{d}");
        assert_eq!(d["nonfinite"]["infinite_pixels"], 0, "{d}");
    }
    let o = crate::common::litmus()
        .args(["grade", "-q", "--assignment"])
        .arg(&assignment)
        .arg(dir.join("nan.glsl"))
        .output()
        .unwrap();
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("(NaN)"), "{table}");
    assert!(
        table.contains("light_and_material returns NaN (not a number) at "),
        "{table}"
    );
    // An infinity where the emission's red is high: the emissive term only.
    let (_, json) = grade(
        "inf.glsl",
        "vec4 c = vec4(clamp(color, 0.0, 1.0), material.diffuse.a);\n    return material.emission.r > 0.3 ? vec4(1.0 / (c.r - c.r)) : c;",
    );
    let d = &json["diagnosis"][0];
    assert_eq!(d["term"], "emissive", "{json}");
    assert!(
        d["nonfinite"]["infinite_pixels"].as_u64().unwrap() > 0,
        "{d}"
    );
    // A finite mistake is diagnosed as before: no `nonfinite`.
    let (_, json) = grade(
        "dark.glsl",
        "return vec4(clamp(color * 0.5, 0.0, 1.0), material.diffuse.a);",
    );
    for d in json["diagnosis"].as_array().unwrap() {
        assert!(d["nonfinite"].is_null(), "{d}");
    }
}

/// The time limit runs out during the diagnosis (the worst probe's NaN check hangs until the
/// probe's timeout, which ends past the limit): the points stand, and the grade says a
/// mistake may have gone unnamed instead of naming none silently.
#[test]
fn a_time_limit_that_ends_the_diagnosis_says_so() {
    let dir = common::temp_dir("grade-undiagnosed");
    let second = std::fs::read_to_string(manifest().join("examples/grade/second.glsl")).unwrap();
    let end = "return vec4(clamp(color, 0.0, 1.0), material.diffuse.a);";
    let file = write(
        &dir,
        "dark.glsl",
        &second.replace(
            end,
            "return vec4(clamp(color * 0.5, 0.0, 1.0), material.diffuse.a);",
        ),
    );
    let assignment = write(&dir, "a.toml", "time_limit = 12\n[points]\nemissive = 1\n");
    let o = crate::common::litmus()
        .args(["grade", "--json", "-q", "--timeout", "12", "--assignment"])
        .arg(&assignment)
        .arg(&file)
        .env("LITMUS_STALL_LOADING", "*@nonfinite")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", common::text(&o));
    let json: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(json["stopped"].is_null(), "{json}");
    assert_eq!(json["assignment"]["score"].as_f64(), Some(0.0), "{json}");
    let why = json["undiagnosed"].as_str().unwrap_or_default();
    assert!(
        why.starts_with("the time limit (12 s) ended the grade during the diagnosis: ")
            && why.ends_with("so a failing term's mistake may go unnamed"),
        "{json}"
    );
    for d in json["diagnosis"].as_array().unwrap() {
        assert!(d["mistake"].is_null(), "{d}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
