//! `litmus view`: the lighting model live in a window. winit gives the window and its events;
//! the picture is the one `litmus render` makes (the same renderer, pipelines and image), shown
//! through a swapchain (gpu/surface.rs, gpu/present.rs); the scene's files are watched and
//! reloaded on save (watch.rs); a drag orbits the camera (orbit.rs); the UI (ui.rs, egui) is
//! drawn over the picture in the swapchain image only, never into what is rendered or saved.
//!
//! Nothing is rendered that would repeat the last frame: the event loop sleeps until an input,
//! a file change or the animation asks for a new one, and the window system's own redraws
//! present the last frame again without rendering it.
//!
//! ```no_run
//! use litmus::view::{ViewOptions, run};
//!
//! // The built-in scene in a window until it is closed (needs a display: X11 or Wayland).
//! run(ViewOptions::new(None))?;
//! # Ok::<(), litmus::Error>(())
//! ```

mod app;
mod orbit;
mod save;
mod ui;
mod watch;

use std::path::PathBuf;

use ash::vk;

use crate::backend::GpuOptions;
use crate::error::{Error, Result};
use crate::scene::{Scene, Shading, Term};

pub use orbit::Orbit;

/// What `litmus view` was asked for.
pub struct ViewOptions {
    /// The scene file (None: the built-in scene); hot reload watches it.
    pub scene: Option<PathBuf>,
    /// Load the scene (with the command line's overrides) again: at start and on each save.
    pub load: Box<dyn Fn() -> Result<Scene>>,
    /// Draw the UI over the picture (`--no-ui` turns it off; F1 toggles it).
    pub ui: bool,
    /// How frames are presented (`--present-mode`).
    pub present_mode: vk::PresentModeKHR,
    /// `--frames N`: render N frames as fast as presenting allows, print their times, exit.
    pub frames: Option<u32>,
    /// Where `S` writes its scene files and PNGs.
    pub save_dir: PathBuf,
    /// `--shader FILE`: the user's lighting function, watched and compiled again on save (the
    /// first compile is `gpu.function`).
    pub shader: Option<PathBuf>,
    /// The Vulkan device's options.
    pub gpu: GpuOptions,
}

impl ViewOptions {
    /// `litmus view [SCENE]`'s defaults: the file (or the built-in scene) read again on each
    /// save, the UI on, FIFO presentation (the display's rate), until the window is closed,
    /// saves into the current folder, the first Vulkan device.
    pub fn new(scene: Option<PathBuf>) -> ViewOptions {
        let path = scene.clone();
        ViewOptions {
            scene,
            load: Box::new(move || match &path {
                Some(p) => crate::scene::format::load(p),
                None => Ok(Scene::builtin_default()),
            }),
            ui: true,
            present_mode: vk::PresentModeKHR::FIFO,
            frames: None,
            save_dir: PathBuf::from("."),
            shader: None,
            gpu: GpuOptions::default(),
        }
    }
}

/// The keys, as `--help` lists them.
pub const KEYS: &str = "\
  left drag    orbit the camera about its target      wheel   move closer / farther
  1 2 3 4      flat, Gouraud, Phong, unlit shading      T       next term (full, emissive, ...)
  Space        play / pause the scene's animation       R       reset the camera
  S            save the view: a scene file and its PNG (litmus render of the file gives the PNG)
  F1           show / hide the UI                       click   explain that pixel (UI shown)
  M            with --shader: your function's picture, the model's, their difference
  Esc, Q       quit";

/// An error unless there is a display to open a window on.
fn require_display() -> Result<()> {
    let set = |v: &str| std::env::var_os(v).is_some_and(|x| !x.is_empty());
    if set("DISPLAY") || set("WAYLAND_DISPLAY") {
        Ok(())
    } else {
        Err(no_display("neither DISPLAY nor WAYLAND_DISPLAY is set"))
    }
}

fn no_display(why: impl std::fmt::Display) -> Error {
    Error::runtime(format!(
        "no display to open a window on ({why}): litmus view needs X11 or Wayland; `litmus render` writes the same picture to a PNG without one"
    ))
}

/// Open the window and run until it is closed.
pub fn run(opts: ViewOptions) -> Result<()> {
    require_display()?;
    let first = (opts.load)()?;
    crate::backend::with_validation(|log| app::run(opts, first, log.clone()))
}

/// The shading modes keys 1 to 4 choose.
const SHADING_KEYS: [(&str, Shading); 4] = [
    ("1", Shading::Flat),
    ("2", Shading::Gouraud),
    ("3", Shading::Phong),
    ("4", Shading::Unlit),
];

/// The term after `t` in `Term::ALL` (T cycles; unlit shading has only full and depth; a
/// user's function, whose terms are isolated by input, has no normal or n.l image).
fn next_term(t: Term, shading: Shading, users: bool) -> Term {
    let all = Term::ALL;
    let mut i = all.iter().position(|x| *x == t).unwrap_or(0);
    loop {
        i = (i + 1) % all.len();
        let next = all[i];
        let lit = shading != Shading::Unlit || matches!(next, Term::Full | Term::Depth);
        if lit && !(users && matches!(next, Term::Normal | Term::NDotL)) {
            return next;
        }
    }
}

/// What the window shows with a user's function (`M` cycles).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Picture {
    /// The user's function's frame.
    Yours,
    /// litmus's own lighting's frame (the model's twin on the device).
    Model,
    /// Where the two differ: `litmus compare`'s heatmap (gray where equal).
    Difference,
}

impl Picture {
    /// The picture's name, as the panel shows it.
    pub fn name(self) -> &'static str {
        match self {
            Picture::Yours => "yours",
            Picture::Model => "the model's",
            Picture::Difference => "the difference",
        }
    }

    fn next(self) -> Picture {
        match self {
            Picture::Yours => Picture::Model,
            Picture::Model => Picture::Difference,
            Picture::Difference => Picture::Yours,
        }
    }
}
