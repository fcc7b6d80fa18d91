//! `--stats`: what each backend's pipeline did in a frame, side by side, with the lighting
//! evaluations each shading mode performs (docs/frame-walkthrough.md explains the counters).

use crate::cpu::Stats;
use crate::gpu::{GpuTimes, PipelineStats};
use crate::scene::{Scene, Shading};

/// Lighting evaluations the GPU performed, from its counters: the shaders evaluate the model once
/// per vertex (twice with two-sided lighting) for flat and Gouraud, once per fragment for Phong.
pub fn gpu_lighting_evaluations(s: &PipelineStats, scene: &Scene) -> u64 {
    match scene.lighting.shading {
        Shading::Flat | Shading::Gouraud => {
            s.vertex_invocations * (1 + scene.lighting.two_sided as u64)
        }
        Shading::Phong => s.fragment_invocations,
        Shading::Unlit => 0,
    }
}

fn where_lit(scene: &Scene) -> &'static str {
    match scene.lighting.shading {
        Shading::Flat | Shading::Gouraud if scene.lighting.two_sided => {
            "per vertex, front and back"
        }
        Shading::Flat | Shading::Gouraud => "per vertex",
        Shading::Phong => "per fragment",
        Shading::Unlit => "not lit",
    }
}

/// A small table; either column may be missing.
pub fn table(
    scene: &Scene,
    gpu: Option<(&PipelineStats, Option<GpuTimes>)>,
    cpu: Option<(&Stats, f64)>,
) -> String {
    let g =
        |f: &dyn Fn(&PipelineStats) -> u64| gpu.map_or("-".to_string(), |(s, _)| f(s).to_string());
    let c = |f: &dyn Fn(&Stats) -> u64| cpu.map_or("-".to_string(), |(s, _)| f(s).to_string());
    let mut rows = vec![
        (
            "vertex shader invocations".to_string(),
            g(&|s| s.vertex_invocations),
            c(&|s| s.vertex_invocations),
        ),
        (
            "clipping: primitives in".to_string(),
            g(&|s| s.clipping_invocations),
            c(&|s| s.clipping_invocations),
        ),
        (
            "clipping: primitives out".to_string(),
            g(&|s| s.clipping_primitives),
            c(&|s| s.clipping_primitives),
        ),
        (
            "fragment shader invocations (16 per 4x4 block)".to_string(),
            g(&|s| s.fragment_invocations),
            c(&|s| s.fragment_invocations_4x4),
        ),
        (
            "fragments covered (before depth)".to_string(),
            "-".to_string(),
            c(&|s| s.fragments_covered),
        ),
        (
            "fragments shaded (after depth)".to_string(),
            "-".to_string(),
            c(&|s| s.fragments_shaded),
        ),
        (
            format!("lighting evaluations ({})", where_lit(scene)),
            g(&|s| gpu_lighting_evaluations(s, scene)),
            c(&|s| s.lighting_evaluations),
        ),
    ];
    if let Some((_, Some(t))) = gpu {
        rows.push((
            "time: clear + draw, copy (ms)".to_string(),
            format!("{:.2}, {:.2}", t.render_ns / 1e6, t.copy_ns / 1e6),
            "-".to_string(),
        ));
    }
    if let Some((_, ms)) = cpu {
        rows.push((
            "time: frame (ms)".to_string(),
            "-".to_string(),
            format!("{ms:.2}"),
        ));
    }
    // The name column as wide as its longest name, so every row lines up.
    let width = rows.iter().map(|(n, _, _)| n.len()).max().unwrap_or(0);
    let mut out = format!(
        "{:<w$} {:>14} {:>14}\n",
        format!("stats ({} shading)", scene.lighting.shading.name()),
        "GPU",
        "CPU model",
        w = width + 2
    );
    for (name, a, b) in rows {
        out += &format!("  {name:<width$} {a:>14} {b:>14}\n");
    }
    out
}
