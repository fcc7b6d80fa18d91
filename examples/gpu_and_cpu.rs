//! A scene built in code, rendered on the Vulkan device and on the CPU reference model, and the
//! difference printed: the library's shortest path from a scene to two images and a verdict.
//!
//!     cargo run --release --example gpu_and_cpu [OUT_DIR]
//!
//! Writes gpu.png and cpu.png into OUT_DIR (default: the current folder).

use std::path::PathBuf;

use litmus::{Device, DeviceOptions, Light, Material, Object, Scene, Shading};

fn main() -> Result<(), litmus::Error> {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    let scene = Scene::builder()
        .size(320, 240)
        .camera([0.0, 1.2, 4.5], [0.0, 0.0, 0.0])
        .shading(Shading::Phong)
        .global_ambient([0.1, 0.1, 0.12])
        .light(Light::point([2.5, 3.0, 2.0]).attenuation(1.0, 0.05, 0.0))
        .light(
            Light::spot([-2.0, 3.0, 1.0], [0.5, -1.0, -0.2], 25.0)
                .diffuse([0.4, 0.5, 1.0])
                .exponent(8.0),
        )
        .material(
            "brass",
            Material::new()
                .ambient([0.33, 0.22, 0.03])
                .diffuse([0.78, 0.57, 0.11])
                .specular([0.99, 0.94, 0.81])
                .shininess(27.9),
        )
        .material("floor", Material::new().diffuse([0.5, 0.5, 0.5]))
        .object(
            Object::torus(48, 24, 0.35)
                .material("brass")
                .rotate([60.0, 0.0, 0.0]),
        )
        .object(
            Object::plane(16)
                .material("floor")
                .translate([0.0, -1.0, 0.0])
                .scale(3.0),
        )
        .build()?;

    let mut gpu = Device::open(&DeviceOptions::default())?;
    println!("device: {}", gpu.name());
    let on_gpu = gpu.render(&scene)?;
    gpu.close()?;
    let on_cpu = Device::cpu().render(&scene)?;

    on_gpu.write_png(&out.join("gpu.png"))?;
    on_cpu.write_png(&out.join("cpu.png"))?;
    let diff = litmus::compare(&on_gpu, &on_cpu)?;
    println!("{}", diff.report());
    println!(
        "wrote {} and {}",
        out.join("gpu.png").display(),
        out.join("cpu.png").display()
    );
    Ok(())
}
