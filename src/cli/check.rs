//! `litmus check`: one scene on both backends (or two devices), compared and judged.

use std::path::PathBuf;

use clap::Args;

use super::compare::print;
use super::{ShadingArg, check_output_path, scene_with_overrides};
use litmus::backend::Backend;
use litmus::backend::GpuOptions;
use litmus::check::check;
use litmus::error::{Error, Result};
use litmus::metrics::{self, Coverage, Metrics};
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
    /// Also read back both depth buffers and compare them bit for bit. Under an exact profile
    /// they must be identical (a depth tie between two surfaces turns on the last bit, so the
    /// model reproduces it); under the spec's bounds the agreement is reported, not judged.
    #[arg(long)]
    depth: bool,
    /// Write where the depth buffers differ as a picture (implies --depth): gray identical,
    /// red where the device's depth is farther, blue nearer, brighter the more ulps apart.
    #[arg(long, value_name = "HEAT.png")]
    depth_diff: Option<PathBuf>,
}

/// The output options checked before anything renders: `--diff`, `--depth-diff`, `--save`.
fn check_outputs(args: &CheckArgs) -> Result<()> {
    for p in args.diff.iter() {
        check_output_path("--diff", p)?;
    }
    for p in args.depth_diff.iter() {
        check_output_path("--depth-diff", p)?;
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
    Ok(())
}

pub fn run_check(args: &CheckArgs, opts: &GpuOptions, second: Option<GpuOptions>) -> Result<()> {
    check_outputs(args)?;
    let scene = scene_with_overrides(args.scene.as_ref(), args.shading, args.size, args.term)?;
    // Both backends render: the CPU model's footprint is the larger.
    litmus::footprint::Footprint::frame(scene.image.width, scene.image.height, Backend::Cpu)
        .check(opts.max_memory)?;
    let mut prepared = scene::prepare(&scene)?;
    super::term_for_function(&mut prepared, opts.function.as_deref())?;
    let depth = args.depth || args.depth_diff.is_some();
    if let Some(b) = second {
        if depth {
            return Err(Error::input(
                "--depth compares a device's depth with the model's; with two --device options there is no model",
            ));
        }
        return run_differential(args, &prepared, opts, &b);
    }
    let c = if depth {
        litmus::check::check_depth(&prepared, opts, args.judge)?
    } else {
        check(&prepared, opts, args.judge)?
    };
    let coverage = Coverage::Alpha(c.sentinel);
    if let Some(d) = &args.diff {
        metrics::heatmap(&c.gpu, &c.cpu, &coverage)?.write_png(d)?;
    }
    if let Some(dir) = &args.save {
        make_dir(dir)?;
        c.gpu.write_png(&dir.join("gpu.png"))?;
        c.cpu.write_png(&dir.join("cpu.png"))?;
    }
    if let (Some(p), Some(d)) = (&args.depth_diff, &c.depth) {
        let h = d.device.len() as u32 / d.width.max(1);
        litmus::check::depth_heatmap(&d.device, &d.model, d.width, h).write_png(p)?;
    }
    let depth_agreement = c.depth.as_ref().map(|d| d.agreement.clone());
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
            "depth": depth_agreement,
        }),
    );
    if !args.json {
        println!("  judged by: {}", c.profile.describe());
        if let Some(b) = &bounds {
            println!("{}", b.report(args.tolerance));
        }
        if let Some(d) = &depth_agreement {
            let judged = if c.profile.exact {
                ""
            } else {
                " (reported; the spec bounds depth only by its format's precision)"
            };
            println!("  {}{judged}", d.report());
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
    let depth_differs = match depth_agreement {
        Some(d) if c.profile.exact && !d.identical() => Some(format!(
            "the depth buffers differ: {} of {} pixels written are not the same bits, up to {} ulp (--depth-diff HEAT.png shows where)",
            d.written - d.identical,
            d.written,
            d.max_ulps
        )),
        _ => None,
    };
    match (
        verdict(args, &c.metrics, agrees, bounds.as_ref()),
        depth_differs,
    ) {
        (Err(e), Some(d)) => Err(Error::runtime(format!("{e}; {d}"))),
        (Ok(()), Some(d)) => Err(Error::runtime(d)),
        (v, None) => v,
    }
}

/// The exit of `check`: its one line on agreement (not with --json), or the error saying how it
/// disagreed, exactly or with the spec's bounds.
fn verdict(
    args: &CheckArgs,
    m: &Metrics,
    agrees: bool,
    bounds: Option<&metrics::Bounds>,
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
        metrics::heatmap(&d.b.image, &d.a.image, &coverage)?.write_png(p)?;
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
