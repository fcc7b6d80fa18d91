//! `litmus explain SCENE --pixel X,Y`: one pixel as a worked example of the lecture's formulas,
//! from the CPU model (explain/pixel.rs), beside the device's pixel.

use std::path::PathBuf;

use clap::Args;

use super::{ShadingArg, scene_with_overrides};
use litmus::backend::{self, Backend, GpuOptions};
use litmus::cpu::raster::RasterRules;
use litmus::error::{Error, Result};
use litmus::explain::explain_pixel;
use litmus::explain::{DevicePixel, channel_difference, text};

#[derive(Args, Debug)]
#[command(after_help = "\
For the pixel: the triangles that cover its centre in submission order and the depth test each
passes or fails; the winner's window-space vertices as the rasterizer snapped them; the
barycentric and perspective-correct weights; the interpolated position and normal (Phong), the
vertex colors (Gouraud) or the provoking vertex (flat); then the lighting equation light by
light (l, h, v, n.l, n.h, attenuation, spot factor, each term), the sum, the clamp and the UNORM
value; and the device's pixel beside the model's.

Examples:
  litmus explain --pixel 320,240                       the built-in scene's centre
  litmus explain examples/default.toml --pixel 470,135 --shading gouraud
  litmus explain scene.toml --pixel 10,20 --json | python3 -m json.tool")]
pub struct ExplainArgs {
    /// Scene file (TOML). Default: the built-in scene.
    scene: Option<PathBuf>,
    /// The pixel: X from the left, Y from the top (row 0 is the PNG's first row).
    #[arg(long, value_name = "X,Y", value_parser = parse_pixel)]
    pixel: (u32, u32),
    /// Override lighting.shading.
    #[arg(long, value_enum, value_name = "MODE")]
    shading: Option<ShadingArg>,
    /// Override the image size.
    #[arg(long, value_parser = super::parse_size, value_name = "WxH")]
    size: Option<(u32, u32)>,
    /// The model alone: do not render on the device.
    #[arg(long)]
    no_device: bool,
    /// Print the explanation as JSON on stdout.
    #[arg(long)]
    json: bool,
}

fn parse_pixel(s: &str) -> std::result::Result<(u32, u32), String> {
    let bad = || format!("expected X,Y such as 320,240, found `{s}`");
    let (x, y) = s.split_once(',').ok_or_else(bad)?;
    Ok((
        x.trim().parse().map_err(|_| bad())?,
        y.trim().parse().map_err(|_| bad())?,
    ))
}

/// What the device drew at the pixel, and by which rules the model follows it.
struct Device {
    shown: DevicePixel,
    rules: RasterRules,
}

fn on_device(
    prepared: &litmus::scene::Prepared,
    gpu: &GpuOptions,
    x: u32,
    y: u32,
) -> Result<Device> {
    backend::run(Backend::Gpu, gpu, |s| {
        let profile = s.profile();
        let frame = s.render(prepared)?;
        let (rules, note) = profile.explain_rules(&s.device_name());
        Ok(Device {
            shown: DevicePixel {
                name: s.device_name(),
                pixel: frame.image.get(x, y),
                note,
            },
            rules,
        })
    })
}

pub fn run(a: &ExplainArgs, gpu: &GpuOptions) -> Result<()> {
    let scene = scene_with_overrides(a.scene.as_ref(), a.shading, a.size, None)?;
    let (x, y) = a.pixel;
    let (w, h) = (scene.image.width, scene.image.height);
    if x >= w || y >= h {
        return Err(Error::input(format!(
            "--pixel {x},{y}: outside the {w}x{h} image (X in 0..{w}, Y in 0..{h}, row 0 at the top)"
        )));
    }
    let prepared = litmus::scene::prepare(&scene)?;
    let device = match a.no_device {
        true => None,
        false => Some(on_device(&prepared, gpu, x, y)?),
    };
    let rules = device.as_ref().map_or(RasterRules::LAVAPIPE, |d| d.rules);
    let e = explain_pixel(&prepared, rules, x, y);
    // The explanation runs the model's stages for this pixel alone; the whole image must agree.
    let image = litmus::cpu::render_with_rules(&prepared, rules).0;
    if image.get(x, y) != e.rgba8 {
        return Err(Error::runtime(format!(
            "internal: the explanation gives {:?} but the model's image holds {:?} at {x},{y}",
            e.rgba8,
            image.get(x, y)
        )));
    }
    let name = a
        .scene
        .as_ref()
        .map_or("the built-in scene".to_string(), |p| {
            p.display().to_string()
        });
    if a.json {
        let v = serde_json::json!({
            "scene": name,
            "width": w,
            "height": h,
            "shading": scene.lighting.shading.name(),
            "model": e,
            "device": device.as_ref().map(|d| serde_json::json!({
                "name": d.shown.name, "rgba8": d.shown.pixel,
                "difference": channel_difference(d.shown.pixel, e.rgba8),
            })),
        });
        println!("{}", serde_json::to_string_pretty(&v).expect("JSON"));
        return Ok(());
    }
    print!(
        "{}",
        text(&e, &name, &scene, device.as_ref().map(|d| &d.shown))
    );
    Ok(())
}
