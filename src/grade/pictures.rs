//! One picture per catalogued mistake, for docs/mistakes.md (`litmus grade --catalogue
//! --pictures DIR`): the model's frame, the mistake's, and their difference, side by side on a
//! scene that shows what the mistake gets wrong. Drawn through one `backend::Session`, the
//! lighting function switched between them.

use std::path::{Path, PathBuf};

use crate::backend::{self, Backend, GpuOptions};
use crate::error::Result;
use crate::gallery::{Sheet, compose};
use crate::gpu::LightingFunction;
use crate::gpu::mutant::{SHADER_MUTANTS, ShaderMutant};
use crate::metrics::{Coverage, heatmap};
use crate::pixels::{Rgba8, unorm8, write_atomic};
use crate::scene::{
    self, Camera, Light, LightKind, Lighting, Material, MeshSource, Object, Scene, Shading,
    write::read_back,
};
use glam::Vec3;

/// The scene that shows a mistake: by the first term it touches.
fn scene_for(m: &ShaderMutant) -> Scene {
    let rgb = |r, g, b| [r, g, b, 1.0];
    let camera = |z: f32, y: f32| Camera {
        eye: Vec3::new(0.0, y, z),
        ..Camera::default()
    };
    let object = |mesh, scale: f32| Object {
        material: Some("m".into()),
        scale: Vec3::splat(scale),
        ..Object::new(mesh)
    };
    let quad = Object {
        rotate: Vec3::new(90.0, 0.0, 0.0),
        ..object(MeshSource::Plane { divisions: 16 }, 2.2)
    };
    let light = |kind| Light {
        kind,
        ..Light::default()
    };
    let mut two_sided = false;
    let term = m.terms.first().copied().unwrap_or("specular");
    let (lights, objects, camera) = match term {
        "attenuation" => (
            vec![Light {
                position: Vec3::new(0.0, 0.0, 1.2),
                attenuation: [0.2, 0.3, 0.6],
                ..light(LightKind::Point)
            }],
            quad,
            camera(4.0, 0.0),
        ),
        "spot" => (
            vec![Light {
                position: Vec3::new(0.0, 0.0, 2.0),
                direction: Vec3::new(0.2, 0.0, -1.0),
                cutoff: 25.0,
                exponent: 12.0,
                ..light(LightKind::Spot)
            }],
            quad,
            camera(4.0, 0.0),
        ),
        "two_sided" => {
            two_sided = true;
            (
                vec![Light {
                    position: Vec3::new(1.5, 2.0, 2.5),
                    ..light(LightKind::Point)
                }],
                object(
                    MeshSource::Sphere {
                        stacks: 24,
                        slices: 48,
                    },
                    6.0,
                ),
                camera(4.0, 0.8),
            )
        }
        _ => (
            // A key light, and a point light from the other side: a light behind the surface
            // (n.l < 0) is where the clamping and gating mistakes show.
            vec![
                Light {
                    direction: Vec3::new(-0.5, -0.55, -0.67),
                    ..light(LightKind::Directional)
                },
                Light {
                    position: Vec3::new(2.5, -0.5, -1.0),
                    diffuse: rgb(0.5, 0.6, 0.9),
                    specular: rgb(0.5, 0.6, 0.9),
                    ..light(LightKind::Point)
                },
            ],
            // Scaled, so a normal left unnormalized after the transform is not unit.
            Object {
                translate: Vec3::new(0.0, 0.0, 1.0),
                ..object(
                    MeshSource::Sphere {
                        stacks: 32,
                        slices: 64,
                    },
                    0.7,
                )
            },
            camera(4.0, 0.8),
        ),
    };
    let lighting = Lighting {
        shading: Shading::Phong,
        global_ambient: rgb(0.15, 0.15, 0.15),
        two_sided,
        ..Lighting::default()
    };
    crate::gallery::scene(lighting, lights, material(), vec![objects], camera)
}

/// The material every picture of the catalogue shows: a warm surface with a white highlight.
fn material() -> Material {
    let rgb = |r, g, b| [r, g, b, 1.0];
    Material {
        ambient: rgb(0.2, 0.15, 0.1),
        diffuse: rgb(0.7, 0.45, 0.3),
        specular: rgb(0.8, 0.8, 0.8),
        emission: rgb(0.08, 0.04, 0.0),
        shininess: 24.0,
    }
}

/// Write DIR/NAME.png for every catalogued mistake; their paths.
pub fn pictures(dir: &Path, opts: &GpuOptions) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| {
        crate::error::Error::input(format!("--pictures {}: cannot create: {e}", dir.display()))
    })?;
    let model = LightingFunction::builtin();
    backend::run(Backend::Gpu, opts, |session| {
        let mut out = Vec::new();
        for m in SHADER_MUTANTS {
            let scene = read_back(&scene_for(m), m.name, PathBuf::from("."))?;
            let prepared = scene::prepare(&scene)?;
            session.set_function(model.clone());
            let a = session.render(&prepared)?.image;
            session.set_function(LightingFunction::mistake(m.name)?);
            let b = session.render(&prepared)?.image;
            let bg = scene.image.background.map(unorm8);
            let diff = heatmap(&b, &a, &Coverage::Background(bg))?;
            let sheet = Sheet {
                file: "",
                title: m.name,
                caption: m.summary,
                columns: 3,
                cells: vec![
                    ("the model".into(), Scene::default()),
                    (m.name.to_string(), Scene::default()),
                    ("difference".into(), Scene::default()),
                ],
            };
            let img: Rgba8 = compose(&sheet, &[a, b, diff]);
            let path = dir.join(format!("{}.png", m.name));
            write_atomic(&path, &img.encode_png()?)?;
            out.push(path);
        }
        Ok(out)
    })
}
