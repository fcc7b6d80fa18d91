//! The seed's shininess figure as a sweep: the same sphere at eight shininess values S, rendered
//! as one animation on the CPU model (or the GPU with `--gpu`), laid out as a contact sheet.
//!
//!     cargo run --release --example shininess_sweep [--gpu] [SHEET.png]
//!
//! Prints each frame's S and how many pixels the highlight covers (near-white pixels), which
//! shrinks as S grows: specular = max(n.h, 0)^S * I_s * C_s.

use litmus::{Animation, Device, DeviceOptions, Image, Light, Material, Object, Scene};

const FRAMES: u64 = 8;
const COLUMNS: u32 = 4;

fn main() -> Result<(), litmus::Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let gpu = args.iter().any(|a| a == "--gpu");
    let sheet_path = args
        .iter()
        .find(|a| !a.starts_with("--"))
        .cloned()
        .unwrap_or_else(|| "shininess-sheet.png".into());

    let scene = Scene::builder()
        .size(160, 120)
        .camera([0.0, 0.4, 3.6], [0.0, 0.0, 0.0])
        .light(Light::directional([-0.5, -0.55, -0.67]))
        .material(
            "red",
            Material::new()
                .ambient([0.1, 0.05, 0.05])
                .diffuse([0.6, 0.1, 0.1])
                .specular([1.0, 1.0, 1.0]),
        )
        .object(Object::sphere(48, 96).material("red"))
        .build()?;
    // S from 1 to 128 over the frames: frame i at S = 1 + 127 i / (FRAMES - 1).
    let sweep = Animation::new().sweep("material.red.shininess", 1.0, 128.0);

    let mut device = if gpu {
        Device::open(&DeviceOptions::default())?
    } else {
        Device::cpu()
    };
    println!("on {}", device.name());
    let (w, h) = (scene.width(), scene.height());
    let rows = (FRAMES as u32).div_ceil(COLUMNS);
    let mut sheet = Image::new(w * COLUMNS, h * rows);
    device.render_frames(&scene, &sweep, FRAMES, |i, frame| {
        let s = 1.0 + 127.0 * i as f32 / (FRAMES - 1) as f32;
        let highlight = frame
            .pixels
            .chunks(4)
            .filter(|p| p[..3].iter().all(|&c| c > 200))
            .count();
        println!("frame {i}: S = {s:6.2}, highlight {highlight:5} pixels");
        let (x0, y0) = ((i as u32 % COLUMNS) * w, (i as u32 / COLUMNS) * h);
        for y in 0..h {
            for x in 0..w {
                sheet.put(x0 + x, y0 + y, frame.get(x, y));
            }
        }
        Ok(())
    })?;
    device.close()?;
    sheet.write_png(std::path::Path::new(&sheet_path))?;
    println!("wrote {sheet_path} ({}x{})", sheet.width, sheet.height);
    Ok(())
}
