//! One picture per catalogued mistake, for docs/mistakes.md (`litmus grade --catalogue
//! --pictures DIR`): the model's frame, the mistake's, and their difference, side by side on a
//! scene that shows what the mistake gets wrong. Drawn through one `backend::Session`, the
//! lighting function switched between them.

use std::path::{Path, PathBuf};

use crate::backend::{self, Backend, GpuOptions};
use crate::compare::{Coverage, heatmap};
use crate::error::Result;
use crate::gallery::{CELL_H, CELL_W, Sheet, compose};
use crate::gpu::LightingFunction;
use crate::gpu::mutant::{SHADER_MUTANTS, ShaderMutant};
use crate::pixels::{Rgba8, unorm8, write_atomic};
use crate::scene;

const IMAGE: &str = "[image]\nbackground = [0.06, 0.06, 0.09]\n";

/// The scene that shows a mistake: by the first term it touches.
fn scene_for(m: &ShaderMutant) -> String {
    let size = format!("width = {CELL_W}\nheight = {CELL_H}\n");
    let image = IMAGE.replace("[image]\n", &format!("[image]\n{size}"));
    let material = "[material.m]\nambient = [0.2, 0.15, 0.1]\ndiffuse = [0.7, 0.45, 0.3]\nspecular = [0.8, 0.8, 0.8]\nemission = [0.08, 0.04, 0.0]\nshininess = 24.0\n";
    let camera = "[camera]\neye = [0.0, 0.8, 4.0]\ntarget = [0.0, 0.0, 0.0]\n";
    let quad = "[[object]]\nmesh = { plane = { divisions = 16 } }\nmaterial = \"m\"\nrotate = [90, 0, 0]\nscale = 2.2\n";
    let term = m.terms.first().copied().unwrap_or("specular");
    let (lighting, lights, objects, camera) = match term {
        "attenuation" => (
            "",
            "[[light]]\ntype = \"point\"\nposition = [0.0, 0.0, 1.2]\nattenuation = [0.2, 0.3, 0.6]\n".to_string(),
            quad.to_string(),
            "[camera]\neye = [0.0, 0.0, 4.0]\n",
        ),
        "spot" => (
            "",
            "[[light]]\ntype = \"spot\"\nposition = [0.0, 0.0, 2.0]\ndirection = [0.2, 0.0, -1.0]\ncutoff = 25.0\nexponent = 12.0\n".to_string(),
            quad.to_string(),
            "[camera]\neye = [0.0, 0.0, 4.0]\n",
        ),
        "two_sided" => (
            "two_sided = true\n",
            "[[light]]\ntype = \"point\"\nposition = [1.5, 2.0, 2.5]\n".to_string(),
            "[[object]]\nmesh = { sphere = { stacks = 24, slices = 48 } }\nmaterial = \"m\"\nscale = 6.0\n".to_string(),
            camera,
        ),
        _ => (
            "",
            // A key light, and a point light from the other side: a light behind the surface
            // (n.l < 0) is where the clamping and gating mistakes show.
            "[[light]]\ntype = \"directional\"\ndirection = [-0.5, -0.55, -0.67]\n[[light]]\ntype = \"point\"\nposition = [2.5, -0.5, -1.0]\ndiffuse = [0.5, 0.6, 0.9]\nspecular = [0.5, 0.6, 0.9]\n".to_string(),
            // Scaled, so a normal left unnormalized after the transform is not unit.
            "[[object]]\nmesh = { sphere = { stacks = 32, slices = 64 } }\nmaterial = \"m\"\nscale = 0.7\ntranslate = [0.0, 0.0, 1.0]\n".to_string(),
            camera,
        ),
    };
    format!(
        "{image}{camera}[lighting]\nshading = \"phong\"\nglobal_ambient = [0.15, 0.15, 0.15]\n{lighting}{lights}{material}{objects}"
    )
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
            let scene = scene::format::parse_str(&scene_for(m), m.name, PathBuf::from("."))?;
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
                    ("the model".into(), String::new()),
                    (m.name.to_string(), String::new()),
                    ("difference".into(), String::new()),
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
