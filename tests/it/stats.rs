//! `--stats`: the device's pipeline statistics against the CPU model's own counters.

use crate::common;

use litmus::backend::GpuOptions;
use litmus::check::check;
use litmus::scene::Shading;

const SCENE: &str = "[image]
width = 160
height = 120
[camera]
eye = [0.3, 0.4, 3.0]
near = 1.5
[[light]]
type = \"point\"
position = [1, 2, 3]
[[object]]
mesh = { sphere = { stacks = 14, slices = 28 } }
[[object]]
mesh = { torus = { rings = 24, sides = 12, minor_radius = 0.3 } }
translate = [0.8, -0.2, 0.6]
rotate = [70, 0, 0]
[[object]]
mesh = { cube = {} }
translate = [-2.4, 0, 0]
";

#[test]
fn device_counters_and_model_counters_agree_where_their_definitions_match() {
    let opts = GpuOptions {
        validate: true,
        ..Default::default()
    };
    for shading in Shading::ALL {
        for two_sided in [false, true] {
            let mut p = common::prepared(SCENE);
            p.scene.lighting.shading = shading;
            p.scene.lighting.two_sided = two_sided;
            let tris = p.triangle_count() as u64;
            let c = check(&p, &opts, litmus::judge::Judge::Auto).unwrap();
            let g = c.gpu_stats.expect("lavapipe has pipelineStatisticsQuery");
            let m = c.cpu_stats;
            let tag = format!("{} two_sided={two_sided}", shading.name());
            let distinct: u64 = p.draws.iter().map(|d| d.mesh.vertices.len() as u64).sum();
            if shading == Shading::Flat {
                // A list of corners: three vertex invocations per triangle, on both.
                assert_eq!(g.vertex_invocations, 3 * tris, "{tag}");
                assert_eq!(m.vertex_invocations, 3 * tris, "{tag}");
            } else {
                // Indexed: the model shades each distinct vertex once; a device may shade one
                // again when it falls out of its post-transform cache, never more than once a
                // corner (lavapipe: about 1.4 times the distinct count).
                assert_eq!(m.vertex_invocations, distinct, "{tag}");
                assert!(
                    g.vertex_invocations >= distinct && g.vertex_invocations < 3 * tris,
                    "{tag}: {} invocations, {distinct} distinct vertices, {tris} triangles",
                    g.vertex_invocations
                );
                assert!(distinct < tris, "{tag}: the meshes share their vertices");
            }
            assert_eq!(g.clipping_invocations, tris, "{tag}");
            assert_eq!(m.clipping_invocations, tris, "{tag}");
            // The scene crosses the near plane and the left border: clipping changes the count.
            assert_ne!(m.clipping_primitives, tris, "{tag}");
            assert_eq!(g.clipping_primitives, m.clipping_primitives, "{tag}");
            // Fragment shader invocations as lavapipe counts them (whole 4x4 blocks).
            assert_eq!(g.fragment_invocations, m.fragment_invocations_4x4, "{tag}");
            assert!(
                m.fragments_covered > m.fragments_shaded,
                "{tag}: some fragments are hidden"
            );
            let sides = 1 + two_sided as u64;
            let gpu_evals = litmus::stats::gpu_lighting_evaluations(&g, &p.scene);
            match shading {
                Shading::Phong => {
                    assert_eq!(gpu_evals, g.fragment_invocations, "{tag}");
                    assert_eq!(m.lighting_evaluations, m.fragments_shaded, "{tag}");
                }
                Shading::Gouraud => {
                    assert_eq!(gpu_evals, sides * g.vertex_invocations, "{tag}");
                    assert_eq!(
                        m.lighting_evaluations,
                        sides * m.vertex_invocations,
                        "{tag}"
                    );
                }
                Shading::Flat => {
                    // The device lights every corner; the model the provoking one it keeps.
                    assert_eq!(gpu_evals, sides * g.vertex_invocations, "{tag}");
                    assert_eq!(m.lighting_evaluations, sides * tris, "{tag}");
                }
                Shading::Unlit => {
                    assert_eq!(gpu_evals, 0);
                    assert_eq!(m.lighting_evaluations, 0);
                }
            }
        }
    }
}

#[test]
fn render_stats_prints_the_table_and_json() {
    let dir = common::temp_dir("stats");
    let run = |args: &[&str]| {
        let o = crate::common::litmus()
            .args(args)
            .current_dir(&dir)
            .env("LITMUS_VALIDATE", "1")
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let table = run(&["render", "--stats", "--shading", "gouraud"]);
    assert!(
        table.contains("vertex shader invocations")
            && table.contains("lighting evaluations (per vertex)"),
        "{table}"
    );
    // Every row of the table lines up with the header (after the status line).
    let lengths: Vec<usize> = table.lines().skip(1).map(|l| l.chars().count()).collect();
    assert!(
        lengths.len() > 5 && lengths.iter().all(|&n| n == lengths[0]),
        "misaligned:\n{table}"
    );
    // With --json stdout holds the JSON alone (the status line goes to stderr).
    let json_after_status_line =
        |out: &str| -> serde_json::Value { serde_json::from_str(out).unwrap() };
    let json = run(&["render", "--stats", "--json", "--backend", "cpu"]);
    let v = json_after_status_line(&json);
    assert_eq!(v["backend"], "cpu");
    assert_eq!(
        v["counters"]["lighting_evaluations"], v["counters"]["fragments_shaded"],
        "phong by default"
    );
    // The default scene's figures docs/frame-walkthrough.md gives, on both backends.
    let c = &v["counters"];
    assert_eq!(c["vertex_invocations"], 7_768);
    assert_eq!(c["clipping_invocations"], 14_604);
    assert_eq!(c["clipping_primitives"], 14_367);
    assert_eq!(c["fragment_invocations_4x4"], 737_232);
    assert_eq!(c["lighting_evaluations"], 270_485);
    let json = run(&["render", "--stats", "--json"]);
    let v = json_after_status_line(&json);
    // The process's peak memory (Linux's VmHWM): the default scene under the validation layer
    // measured about 150 MiB; under 10 would be no process at all.
    let peak = v["peak_memory_mib"].as_f64().expect("peak_memory_mib");
    assert!((10.0..1024.0).contains(&peak), "{peak}");
    let g = &v["pipeline_statistics"];
    // lavapipe's post-transform cache shades some of the 7,768 vertices again.
    assert_eq!(g["vertex_invocations"], 10_759);
    assert_eq!(g["clipping_invocations"], 14_604);
    assert_eq!(g["clipping_primitives"], 14_367);
    assert_eq!(g["fragment_invocations"], 737_232);
    assert_eq!(v["lighting_evaluations"], 737_232);
    // Gouraud lights each vertex the device shades: the 10,759 the walkthrough gives, not a
    // restated formula; flat lights every corner of its corner list, 3 x 14,604.
    let json = run(&["render", "--stats", "--json", "--shading", "gouraud"]);
    let v = json_after_status_line(&json);
    assert_eq!(v["lighting_evaluations"], 10_759);
    let json = run(&["render", "--stats", "--json", "--shading", "flat"]);
    let v = json_after_status_line(&json);
    assert_eq!(v["lighting_evaluations"], 43_812);
}

#[test]
fn dump_stats_sum_the_frames_on_both_backends() {
    let dir = common::temp_dir("dumpstats");
    std::fs::write(dir.join("s.toml"), SCENE).unwrap();
    let mut rows = Vec::new();
    for backend in ["gpu", "cpu"] {
        let o = crate::common::litmus()
            .args([
                "dump",
                "s.toml",
                "--frames",
                "3",
                "--orbit",
                "30",
                "--stats",
                "--quiet",
                "--backend",
                backend,
                "--out",
                backend,
            ])
            .current_dir(&dir)
            .env("LITMUS_VALIDATE", "1")
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = String::from_utf8_lossy(&o.stdout).into_owned();
        let value = |name: &str| -> u64 {
            let line = text
                .lines()
                .find(|l| l.trim_start().starts_with(name))
                .unwrap_or_else(|| panic!("{name} missing: {text}"));
            line.split_whitespace()
                .filter_map(|w| w.parse().ok())
                .next()
                .unwrap()
        };
        rows.push((
            value("vertex shader invocations"),
            value("clipping: primitives out"),
            value("fragment shader invocations"),
        ));
    }
    let p = common::prepared(SCENE);
    let tris = p.triangle_count() as u64;
    let distinct: u64 = p.draws.iter().map(|d| d.mesh.vertices.len() as u64).sum();
    // Phong draws indexed: the model shades each distinct vertex once a frame, the device at
    // least that (it may shade a vertex again), never more than once a corner.
    assert_eq!(
        rows[1].0,
        3 * distinct,
        "three frames of each distinct vertex"
    );
    assert!(
        rows[0].0 >= rows[1].0 && rows[0].0 < 3 * 3 * tris,
        "{} device invocations, {} the model's",
        rows[0].0,
        rows[1].0
    );
    assert_eq!(
        (rows[0].1, rows[0].2),
        (rows[1].1, rows[1].2),
        "GPU and CPU model sums agree"
    );
}
