//! The reference `litmus bench --gl` measures litmus against: OpenGL's fixed-function pipeline
//! on OSMesa (Mesa's off-screen GL, on the same llvmpipe as lavapipe), drawing the bench scene
//! as examples/gl/fixed_function.c does: glLight/glMaterial, the same sphere and lights, per-
//! vertex lighting, glReadPixels after every frame. The program is compiled here with the
//! system's C compiler (it is embedded, so an installed litmus needs no source tree).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use crate::error::{Error, Result};
use crate::pixels::Rgba8;

/// The program's source.
const SOURCE: &str = include_str!("../../examples/gl/fixed_function.c");

/// What the packages are, for the messages.
const NEEDS: &str = "the GL reference needs a C compiler and OSMesa (Debian: gcc and libosmesa6-dev; $CC picks the compiler)";

/// The program, compiled into a scratch folder removed with it.
pub struct GlProgram {
    dir: crate::files::Scratch,
    exe: PathBuf,
}

/// One run of the program.
#[derive(Clone, Debug, serde::Deserialize)]
pub struct GlRun {
    /// The context, the geometry and the state set up.
    pub setup_ms: f64,
    /// The first frame (draw + glReadPixels): Mesa compiles its programs there.
    pub first_frame_ms: f64,
    /// Triangles a frame.
    pub triangles: usize,
    /// Each steady frame: draw + glReadPixels.
    pub frames_ms: Vec<f64>,
    /// The whole process, start to exit, as this process saw it.
    #[serde(skip)]
    pub process_ms: f64,
}

impl GlProgram {
    /// Compile the program (`$CC`, else `cc`; -O2).
    pub fn build() -> Result<GlProgram> {
        let dir = crate::files::Scratch::new("gl-reference")?;
        let source = dir.path().join("fixed_function.c");
        std::fs::write(&source, SOURCE)
            .map_err(|e| Error::runtime(format!("cannot write {}: {e}", source.display())))?;
        let exe = dir.path().join("fixed_function");
        let cc = std::env::var_os("CC").unwrap_or_else(|| "cc".into());
        let out = Command::new(&cc)
            .args(["-O2", "-o"])
            .arg(&exe)
            .arg(&source)
            .args(["-lOSMesa", "-lm"])
            .output()
            .map_err(|e| Error::runtime(format!("{}: {e}: {NEEDS}", cc.to_string_lossy())))?;
        if !out.status.success() {
            let said = String::from_utf8_lossy(&out.stderr);
            let first = said
                .lines()
                .find(|l| l.contains("error"))
                .unwrap_or("")
                .trim();
            return Err(Error::runtime(format!(
                "{} could not build the GL reference ({first}): {NEEDS}",
                cc.to_string_lossy()
            )));
        }
        Ok(GlProgram { dir, exe })
    }

    /// Draw `frames` steady frames (after a first) at `width` x `height`; with `image`, the last
    /// frame is read back from the program's file.
    pub fn run(
        &self,
        width: u32,
        height: u32,
        frames: u32,
        image: bool,
    ) -> Result<(GlRun, Option<Rgba8>)> {
        let ppm = self.dir.path().join("frame.ppm");
        let mut cmd = Command::new(&self.exe);
        cmd.args([width.to_string(), height.to_string(), frames.to_string()]);
        if image {
            cmd.arg(&ppm);
        }
        let t = Instant::now();
        let out = cmd
            .output()
            .map_err(|e| Error::runtime(format!("{}: {e}", self.exe.display())))?;
        let process_ms = t.elapsed().as_secs_f64() * 1e3;
        if !out.status.success() {
            return Err(Error::runtime(format!(
                "the GL reference failed ({}): {}",
                out.status,
                String::from_utf8_lossy(&out.stderr).trim()
            )));
        }
        let mut run: GlRun = serde_json::from_slice(&out.stdout)
            .map_err(|e| Error::runtime(format!("the GL reference printed no figures ({e})")))?;
        run.process_ms = process_ms;
        let frame = match image {
            true => Some(read_ppm(&ppm, width, height)?),
            false => None,
        };
        Ok((run, frame))
    }
}

/// The program's binary PPM (P6, 8 bits, rows top first) as an opaque RGBA image.
fn read_ppm(path: &Path, width: u32, height: u32) -> Result<Rgba8> {
    let bytes = std::fs::read(path)
        .map_err(|e| Error::runtime(format!("cannot read {}: {e}", path.display())))?;
    let header = format!("P6\n{width} {height}\n255\n");
    let rgb = bytes
        .strip_prefix(header.as_bytes())
        .filter(|rgb| rgb.len() == width as usize * height as usize * 3)
        .ok_or_else(|| Error::runtime(format!("{}: not a {width}x{height} PPM", path.display())))?;
    let mut image = Rgba8::new(width, height);
    for (px, c) in image.pixels.chunks_exact_mut(4).zip(rgb.chunks_exact(3)) {
        px.copy_from_slice(&[c[0], c[1], c[2], 255]);
    }
    Ok(image)
}
