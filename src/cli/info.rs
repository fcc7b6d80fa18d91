//! `litmus info`: the Vulkan devices, and the properties, limits and features litmus relies on.

use clap::Args;

use litmus::backend::{GpuOptions, with_validation};
use litmus::error::Result;
use litmus::gpu::instance::Instance;
use litmus::gpu::physical::{DeviceReport, describe_devices};

#[derive(Args, Debug)]
pub struct InfoArgs {
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(args: &InfoArgs, opts: &GpuOptions) -> Result<()> {
    let reports = with_validation(|log| {
        let instance = Instance::new(opts.validate, log.clone())?;
        let devices = describe_devices(&instance)?;
        Ok(devices.into_iter().map(|(_, r)| r).collect::<Vec<_>>())
    })?;
    let ffmpeg = litmus::dump::video::ffmpeg_version();
    if args.json {
        let list: Vec<_> = reports.iter().map(to_json).collect();
        let v = serde_json::json!({ "devices": list, "ffmpeg": ffmpeg });
        println!("{}", serde_json::to_string_pretty(&v).expect("JSON"));
        return Ok(());
    }
    if reports.is_empty() {
        println!("no Vulkan devices (install mesa-vulkan-drivers for lavapipe, a CPU driver)");
    }
    let first_suitable = reports
        .iter()
        .find(|r| r.unsuitable.is_none())
        .map(|r| r.index);
    for r in &reports {
        print_device(r, Some(r.index) == first_suitable);
    }
    match ffmpeg {
        Some(v) => println!("ffmpeg: {v} (dump --video .mkv, .mp4, .webm)"),
        None => println!(
            "ffmpeg: not found (dump --video .mkv, .mp4 and .webm need it: apt-get install ffmpeg; .apng and .gif do not)"
        ),
    }
    Ok(())
}

/// One device as `litmus info` lists it; `default` marks the one litmus picks.
fn print_device(r: &DeviceReport, default: bool) {
    {
        let l = &r.limits;
        let yes = |b: bool| if b { "yes" } else { "no" };
        let mark = if default { "  <- default" } else { "" };
        println!("device {}: {} ({}){mark}", r.index, r.name, r.kind);
        println!(
            "  Vulkan {}, driver {} ({:?}), conformance {}",
            r.api_version, r.driver, r.driver_id, r.conformance
        );
        println!(
            "  judged by: {}  (see --judge; docs/conformance.md)",
            litmus::judge::for_device(r).describe()
        );
        match &r.unsuitable {
            None => println!(
                "  usable by litmus: yes ({})",
                r.api.map_or("?", litmus::gpu::dispatch::Api::describe)
            ),
            Some(why) => println!("  usable by litmus: no ({why})"),
        }
        println!(
            "  features: dynamicRendering {}, synchronization2 {}, pipelineStatisticsQuery {}, timestamps {}",
            yes(r.dynamic_rendering),
            yes(r.synchronization2),
            yes(r.pipeline_statistics),
            yes(r.timestamps)
        );
        println!(
            "  maxImageDimension2D {}  (largest --size side)",
            l.max_image_dimension2_d
        );
        println!(
            "  maxUniformBufferRange {}, minUniformBufferOffsetAlignment {}",
            l.max_uniform_buffer_range, l.min_uniform_buffer_offset_alignment
        );
        println!(
            "  maxPushConstantsSize {}, maxBoundDescriptorSets {}",
            l.max_push_constants_size, l.max_bound_descriptor_sets
        );
        println!(
            "  rasterization: subPixelPrecisionBits {}, viewportSubPixelBits {}, subTexelPrecisionBits {}, strictLines {}, standardSampleLocations {}",
            l.sub_pixel_precision_bits,
            l.viewport_sub_pixel_bits,
            l.sub_texel_precision_bits,
            yes(l.strict_lines == ash::vk::TRUE),
            yes(l.standard_sample_locations == ash::vk::TRUE)
        );
        println!(
            "  timestampPeriod {} ns, optimalBufferCopyRowPitchAlignment {}",
            l.timestamp_period, l.optimal_buffer_copy_row_pitch_alignment
        );
        match cache_file(r) {
            Some((path, Some(bytes))) => {
                println!("  pipeline cache: {} ({bytes} bytes)", path.display())
            }
            Some((path, None)) => println!("  pipeline cache: {} (not made yet)", path.display()),
            None => println!("  pipeline cache: none (no $XDG_CACHE_HOME or $HOME)"),
        }
    }
}

/// The device's persistent pipeline cache file and its size, if it exists.
fn cache_file(r: &DeviceReport) -> Option<(std::path::PathBuf, Option<u64>)> {
    let path =
        litmus::gpu::pipeline_cache::file_for(&litmus::gpu::pipeline_cache::default_dir()?, r);
    let bytes = std::fs::metadata(&path).ok().map(|m| m.len());
    Some((path, bytes))
}

fn to_json(r: &DeviceReport) -> serde_json::Value {
    let l = &r.limits;
    serde_json::json!({
        "index": r.index,
        "name": r.name,
        "type": r.kind,
        "api_version": r.api_version,
        "driver": r.driver,
        "driver_id": format!("{:?}", r.driver_id),
        "conformance_version": r.conformance,
        "profile": litmus::judge::for_device(r).describe(),
        "profile_exact": litmus::judge::for_device(r).exact,
        "suitable": r.unsuitable.is_none(),
        "api": r.api.map(litmus::gpu::dispatch::Api::describe),
        "pipeline_cache": cache_file(r).map(|(p, bytes)| serde_json::json!({
            "file": p.display().to_string(),
            "bytes": bytes,
        })),
        "unsuitable_reason": r.unsuitable,
        "features": {
            "dynamic_rendering": r.dynamic_rendering,
            "synchronization2": r.synchronization2,
            "pipeline_statistics_query": r.pipeline_statistics,
            "timestamps": r.timestamps,
        },
        "limits": {
            "max_image_dimension_2d": l.max_image_dimension2_d,
            "max_uniform_buffer_range": l.max_uniform_buffer_range,
            "min_uniform_buffer_offset_alignment": l.min_uniform_buffer_offset_alignment,
            "max_push_constants_size": l.max_push_constants_size,
            "max_bound_descriptor_sets": l.max_bound_descriptor_sets,
            "sub_pixel_precision_bits": l.sub_pixel_precision_bits,
            "viewport_sub_pixel_bits": l.viewport_sub_pixel_bits,
            "sub_texel_precision_bits": l.sub_texel_precision_bits,
            "strict_lines": l.strict_lines == ash::vk::TRUE,
            "standard_sample_locations": l.standard_sample_locations == ash::vk::TRUE,
            "timestamp_period_ns": l.timestamp_period,
            "optimal_buffer_copy_row_pitch_alignment": l.optimal_buffer_copy_row_pitch_alignment,
        },
    })
}
