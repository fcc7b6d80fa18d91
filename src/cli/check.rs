//! `litmus check`: one scene on both backends (or two devices), compared and judged.

use std::path::PathBuf;

use clap::Args;

use super::compare::print;
use super::{ShadingArg, check_output_path, scene_with_overrides};
use litmus::backend::Backend;
use litmus::backend::GpuOptions;
use litmus::check::check;
use litmus::compare::{self, Coverage, Metrics};
use litmus::error::{Error, Result};
use litmus::scene;

#[derive(Args, Debug)]
pub struct CheckArgs {
    /// Scene file (TOML). Default: the built-in scene.
    scene: Option<PathBuf>,
    /// Largest channel difference (in 8-bit levels) that still agrees.
    #[arg(long, default_value_t = 2, value_name = "N")]
    tolerance: u8,
    /// Write a difference heatmap (see `litmus compare --help`).
    #[arg(long, value_name = "HEAT.png")]
    diff: Option<PathBuf>,
    /// Also write the two renders: DIR/gpu.png and DIR/cpu.png (DIR is made if missing, as
    /// every output folder is). Their background alpha is a
    /// sentinel no material writes (the scene's own when possible), which makes coverage exact.
    #[arg(long, value_name = "DIR")]
    save: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Override lighting.shading.
    #[arg(long, value_enum, value_name = "MODE")]
    shading: Option<ShadingArg>,
    /// Override the image size.
    #[arg(long, value_parser = super::parse_size, value_name = "WxH")]
    size: Option<(u32, u32)>,
    /// Compare one term of the lighting equation instead of the lit color (see `render --term`).
    #[arg(long, value_enum, value_name = "TERM")]
    term: Option<litmus::scene::Term>,
    /// Also print both pipelines' counters side by side (pipeline statistics, lighting
    /// evaluations, time per pass).
    #[arg(long)]
    stats: bool,
    /// How to judge the device: `exact` against the model's image of its driver, `spec` within
    /// the bounds the Vulkan spec allows any conformant driver. Default `auto`: exact for a
    /// driver the model knows (lavapipe, SwiftShader), spec otherwise.
    #[arg(long, value_enum, default_value_t, value_name = "HOW")]
    judge: litmus::judge::Judge,
}

pub fn run_check(args: &CheckArgs, opts: &GpuOptions, second: Option<GpuOptions>) -> Result<()> {
    for p in args.diff.iter() {
        check_output_path("--diff", p)?;
    }
    if let Some(dir) = &args.save {
        // The rule for every output folder (dump --out, conform --out): made if missing.
        if dir.exists() && !dir.is_dir() {
            return Err(Error::input(format!(
                "--save {}: is a file; expected a folder (made if missing)",
                dir.display()
            )));
        }
    }
    let scene = scene_with_overrides(args.scene.as_ref(), args.shading, args.size, args.term)?;
    // Both backends render: the CPU model's footprint is the larger.
    litmus::footprint::Footprint::frame(scene.image.width, scene.image.height, Backend::Cpu)
        .check(opts.max_memory)?;
    let mut prepared = scene::prepare(&scene)?;
    super::term_for_function(&mut prepared, opts.function.as_deref())?;
    if let Some(b) = second {
        return run_differential(args, &prepared, opts, &b);
    }
    let c = check(&prepared, opts, args.judge)?;
    let coverage = Coverage::Alpha(c.sentinel);
    if let Some(d) = &args.diff {
        compare::heatmap(&c.gpu, &c.cpu, &coverage)?.write_png(d)?;
    }
    if let Some(dir) = &args.save {
        make_dir(dir)?;
        c.gpu.write_png(&dir.join("gpu.png"))?;
        c.cpu.write_png(&dir.join("cpu.png"))?;
    }
    let bounds = c.bounds(args.tolerance);
    let agrees = c.agrees(args.tolerance);
    let stats = args.stats.then(|| {
        serde_json::json!({
            "gpu": c.gpu_stats,
            "gpu_lighting_evaluations": c.gpu_stats.as_ref().map(|s| litmus::stats::gpu_lighting_evaluations(s, &scene)),
            "cpu": c.cpu_stats,
        })
    });
    print(
        &c.metrics,
        args.json,
        serde_json::json!({
            "tolerance": args.tolerance, "agrees": agrees, "stats": stats,
            "profile": c.profile.describe(), "spec_bounds": bounds,
        }),
    );
    if !args.json {
        println!("  judged by: {}", c.profile.describe());
        if let Some(b) = &bounds {
            println!("{}", b.report(args.tolerance));
        }
    }
    if args.stats && !args.json {
        print!(
            "{}",
            litmus::stats::table(
                &scene,
                c.gpu_stats.as_ref().map(|s| (s, c.gpu_times)),
                Some((&c.cpu_stats, c.cpu_ms))
            )
        );
    }
    verdict(args, &c.metrics, agrees, bounds.as_ref())
}

/// The exit of `check`: its one line on agreement (not with --json), or the error saying how it
/// disagreed, exactly or with the spec's bounds.
fn verdict(
    args: &CheckArgs,
    m: &Metrics,
    agrees: bool,
    bounds: Option<&compare::Bounds>,
) -> Result<()> {
    match (agrees, bounds) {
        (true, _) if args.json => Ok(()),
        (true, None) => {
            println!(
                "agree: coverage identical, every channel within {} levels",
                args.tolerance
            );
            Ok(())
        }
        (true, Some(_)) => {
            println!(
                "agree: inside the spec's bounds (coverage and colors within {} levels away from edges)",
                args.tolerance
            );
            Ok(())
        }
        (false, None) => Err(Error::runtime(format!(
            "GPU and CPU disagree: {} coverage mismatches, max channel difference {} (tolerance {})",
            m.coverage_mismatches, m.max_diff, args.tolerance
        ))),
        (false, Some(b)) => Err(Error::runtime(format!(
            "the device is outside the spec's bounds: {} coverage mismatches away from edges, max difference there {} (tolerance {}), {} edge pixels unlike any nearby reference pixel",
            b.certain_coverage_mismatches,
            b.certain_max_diff,
            args.tolerance,
            b.uncertain_unmatched
        ))),
    }
}

/// `check --device A --device B`: the two devices against each other, A the reference.
fn run_differential(
    args: &CheckArgs,
    prepared: &scene::Prepared,
    a: &GpuOptions,
    b: &GpuOptions,
) -> Result<()> {
    if args.stats {
        return Err(Error::input(
            "--stats compares a device with the model; with two --device options there is no model",
        ));
    }
    let d = litmus::check::differential(prepared, a, b)?;
    let coverage = Coverage::Alpha(d.sentinel);
    if let Some(p) = &args.diff {
        compare::heatmap(&d.b.image, &d.a.image, &coverage)?.write_png(p)?;
    }
    if let Some(dir) = &args.save {
        make_dir(dir)?;
        d.a.image.write_png(&dir.join("a.png"))?;
        d.b.image.write_png(&dir.join("b.png"))?;
    }
    let bounds = d.bounds(args.tolerance);
    let holds = bounds.holds(args.tolerance);
    print(
        &d.metrics,
        args.json,
        serde_json::json!({
            "tolerance": args.tolerance, "agrees": holds, "spec_bounds": bounds,
            "device_a": d.a.device, "device_b": d.b.device,
        }),
    );
    if !args.json {
        println!("  A (reference): {}; B: {}", d.a.device, d.b.device);
        println!("{}", bounds.report(args.tolerance));
    }
    if holds {
        if !args.json {
            println!(
                "agree within the spec: the devices differ only where the spec lets them ({} coverage mismatches, all near edges)",
                d.metrics.coverage_mismatches
            );
        }
        Ok(())
    } else {
        Err(Error::runtime(format!(
            "{} and {} differ beyond the spec's bounds: {} coverage mismatches away from edges, max difference there {} (tolerance {})",
            d.a.device,
            d.b.device,
            bounds.certain_coverage_mismatches,
            bounds.certain_max_diff,
            args.tolerance
        )))
    }
}

/// `--save DIR`, made (with its parents) when it does not exist yet.
fn make_dir(dir: &std::path::Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| {
        Error::runtime(format!(
            "--save {}: cannot make the folder: {e}",
            dir.display()
        ))
    })
}
