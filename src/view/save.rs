//! `S` in the viewer: the view as a scene file, and beside it the PNG that `litmus render` of
//! that file writes, made the same way (the file read back, prepared and rendered on a device
//! of its own), so the two agree by construction, byte for byte.

use std::path::{Path, PathBuf};

use super::ViewOptions;
use crate::error::{Error, Result};
use crate::pixels::write_atomic;
use crate::scene::{self, Scene, Term};

/// The first `view-NNN` name in `dir` with neither file taken.
fn free_names(dir: &Path) -> (PathBuf, PathBuf) {
    // In the current folder the names are said without `./`.
    let at = |name: String| {
        if dir == Path::new(".") {
            PathBuf::from(name)
        } else {
            dir.join(name)
        }
    };
    for n in 1.. {
        let toml = at(format!("view-{n:03}.toml"));
        let png = at(format!("view-{n:03}.png"));
        if !toml.exists() && !png.exists() {
            return (toml, png);
        }
    }
    unreachable!("some name is free")
}

/// Save `scene` (the frame shown) into the options' save folder; the note says what was written.
/// `function`: the user's lighting function the window draws with (`--shader`), if any.
pub fn save(
    scene: &Scene,
    from: Option<&Path>,
    opts: &ViewOptions,
    function: Option<&std::sync::Arc<crate::gpu::LightingFunction>>,
) -> Result<String> {
    let dir = &opts.save_dir;
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::runtime(format!("cannot create {}: {e}", dir.display())))?;
    let (toml, png) = free_names(dir);
    let term = scene.lighting.term;
    // The term is a command-line choice, not a scene-file key.
    let mut flag = match term {
        Term::Full => String::new(),
        t => format!(" --term {}", t.name()),
    };
    if let (Some(_), Some(shader)) = (function, &opts.shader) {
        flag += &format!(" --shader {}", shader.display());
    }
    let source = from.map_or("the built-in scene".into(), |p| p.display().to_string());
    let header = format!(
        "The view of {source} saved by `litmus view` (S).\n`litmus render {}{flag} -o x.png` writes {} byte for byte.",
        toml.display(),
        png.display()
    );
    let text = scene::write::to_toml(scene, &header, |p| {
        std::fs::canonicalize(p)
            .unwrap_or_else(|_| p.to_path_buf())
            .display()
            .to_string()
    });
    write_atomic(&toml, text.as_bytes())?;
    let mut back = scene::format::load(&toml)?;
    back.lighting.term = term;
    let mut prepared = scene::prepare(&back)?;
    let gpu = crate::backend::GpuOptions {
        function: function.cloned(),
        ..opts.gpu.clone()
    };
    if function.is_some() {
        // As `render --shader --term` does: the term isolated by input.
        crate::conform::probe::isolate_term(&mut prepared, term);
    }
    let rendered = crate::backend::render_gpu(&prepared, &gpu)?;
    rendered.image.write_png(&png)?;
    Ok(format!(
        "saved {} and {} ({}x{}; `litmus render {}{flag}` draws the same PNG)",
        toml.display(),
        png.display(),
        scene.image.width,
        scene.image.height,
        toml.display()
    ))
}
