//! `litmus view [SCENE]`: the command line of the viewer (src/view/).

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use super::{GpuArgs, ShadingArg, parse_size, scene_with_overrides};
use litmus::error::Result;
use litmus::gpu::swapchain::PRESENT_MODES;
use litmus::scene::Term;

#[derive(Clone, Copy, Debug, Default, ValueEnum)]
pub enum PresentModeArg {
    /// Wait for the display's refresh: no tearing, no frame drawn that is not shown.
    #[default]
    Fifo,
    /// Replace the frame waiting to be shown with a newer one.
    Mailbox,
    /// Show each frame at once (may tear).
    Immediate,
    /// FIFO, but a late frame is shown at once.
    FifoRelaxed,
}

#[derive(Args, Debug)]
#[command(after_help = concat!("\
The window shows what `litmus render` writes for the same scene, size, shading and camera, byte
for byte (the same renderer draws it offscreen and it is copied into the window's swapchain
image; the UI is drawn over the copy only). The scene file, its meshes and their MTL files are
watched: a save shows within a frame or two; a broken save keeps the last good picture and
prints the error (and shows it in the window); a fixed save resumes.

Keys and mouse:
", "  left drag    orbit the camera about its target      wheel   move closer / farther
  1 2 3 4      flat, Gouraud, Phong, unlit shading      T       next term (full, emissive, ...)
  Space        play / pause the scene's animation       R       reset the camera
  S            save the view: a scene file and its PNG (litmus render of the file gives the PNG)
  F1           show / hide the UI                       click   explain that pixel (UI shown)
  M            with --shader: your function's picture, the model's, their difference
  Esc, Q       quit", "

With --shader FILE your lighting function draws the picture and FILE is watched like the scene:
a save shows within a frame or two; a compile error keeps the last picture and shows
FILE:LINE:COL in the window and on stderr.

Needs a display (X11 or Wayland); without one it exits 1 saying so.

Examples:
  litmus view                                   the built-in scene
  litmus view examples/default.toml --shading gouraud
  litmus view scene.toml --no-ui --size 800x600 the picture alone, as litmus render draws it
  litmus view --frames 300 --no-ui              a benchmark: frame times, then exit
  litmus view --shader mine.glsl                your lighting function, live; M compares it"))]
pub struct ViewArgs {
    /// Scene file (TOML; watched and reloaded on save). Default: the built-in scene.
    scene: Option<PathBuf>,
    /// Override lighting.shading (keys 1-4 change it in the window).
    #[arg(long, value_enum, value_name = "MODE")]
    shading: Option<ShadingArg>,
    /// The window's starting size, e.g. 800x600 (default: the scene's image size).
    #[arg(long, value_parser = parse_size, value_name = "WxH")]
    size: Option<(u32, u32)>,
    /// Show one term of the lighting equation (T cycles them in the window).
    #[arg(long, value_enum, value_name = "TERM")]
    term: Option<Term>,
    /// No UI over the picture (F1 shows it).
    #[arg(long)]
    no_ui: bool,
    /// How frames reach the screen.
    #[arg(long, value_enum, default_value = "fifo", value_name = "MODE")]
    present_mode: PresentModeArg,
    /// A benchmark: render and present N frames back to back (the same frame), print the
    /// frames per second, a frame's median, p95, p99 and range, and where the time goes (the
    /// device's render by its timestamps, recording and submitting, the UI and presenting),
    /// then exit.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    frames: Option<u32>,
    /// Where S saves its scene files and PNGs (view-001.toml, view-001.png, ...).
    #[arg(long, default_value = ".", value_name = "DIR")]
    save_dir: PathBuf,
}

pub fn run(a: &ViewArgs, gpu: &GpuArgs) -> Result<()> {
    let (path, shading, size, term) = (a.scene.clone(), a.shading, a.size, a.term);
    let name = match a.present_mode {
        PresentModeArg::Fifo => "fifo",
        PresentModeArg::Mailbox => "mailbox",
        PresentModeArg::Immediate => "immediate",
        PresentModeArg::FifoRelaxed => "fifo-relaxed",
    };
    let mode = PRESENT_MODES
        .iter()
        .find(|(n, _)| *n == name)
        .expect("every mode is in the table")
        .1;
    litmus::view::run(litmus::view::ViewOptions {
        scene: a.scene.clone(),
        load: Box::new(move || scene_with_overrides(path.as_ref(), shading, size, term)),
        ui: !a.no_ui,
        present_mode: mode,
        frames: a.frames,
        save_dir: a.save_dir.clone(),
        shader: gpu.shader.clone(),
        gpu: gpu.options(),
    })
}
