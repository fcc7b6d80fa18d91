//! The viewer's event loop: the window, the device that draws into it, the scene being shown
//! and what changes it (keys, drags, saved files, the UI, the animation clock).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop, EventLoopProxy};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

use super::orbit::Orbit;
use super::ui::Ui;
use super::watch::Watch;
use super::{Picture, SHADING_KEYS, ViewOptions, next_term, no_display};
use crate::error::{Error, Result};
use crate::gpu::present::{Presented, Presenter};
use crate::gpu::surface::WindowHandles;
use crate::gpu::swapchain::{Swapchain, SwapchainDesc};
use crate::gpu::{Context, FrameOutput, LightingFunction, RenderDesc, Renderer, ValidationLog};
use crate::scene::{self, Prepared, Scene, Shading, Term};

/// How long after a file change the viewer waits for more before reloading: an editor's save
/// is often a write, a rename and a chmod within a few milliseconds.
const DEBOUNCE: Duration = Duration::from_millis(15);

/// Animation frames per second when playing, unless the scene's `animation.fps` says (a
/// scene's animation is its frame count long).
const ANIMATION_FPS: f32 = 30.0;

pub enum UserEvent {
    /// A watched file changed at this time.
    Changed(Instant),
}

/// The device side. Fields drop in order: frames in flight are waited for (presenter), the
/// UI's objects, the swapchain, the renderer, then the context (device, surface, instance).
struct Gpu {
    presenter: Presenter,
    ui: Option<Ui>,
    swapchain: Swapchain,
    renderer: Renderer,
    ctx: Arc<Context>,
    /// The renderer's size (it renders at the swapchain's).
    size: (u32, u32),
    /// The renderer holds the scene's meshes and slots for `size`.
    loaded: bool,
    /// The renderer's slot whose color target is on screen, and the slot the next frame
    /// renders in: with litmus's lighting, frames alternate between two slots, so a frame
    /// renders while the one before is blitted and presented.
    shown: usize,
    next: usize,
    /// The frame on screen read back, once a click asked for one of its pixels (or with a
    /// user's function, whose frames are compared on the host): None until then.
    last: Option<FrameOutput>,
    remake: bool,
}

impl Gpu {
    /// Wait for the renderer's frames in flight; their device times go to `times`.
    fn finish_frames(&mut self, times: &mut FrameTimes) -> Result<()> {
        for k in 0..self.renderer.slot_count() {
            if self.renderer.in_flight(k) {
                times.device(self.renderer.finish(k)?);
            }
        }
        Ok(())
    }
}

/// Where a frame's time goes, for the UI's plot and `--frames`'s report.
#[derive(Default)]
struct FrameTimes {
    /// The last frames' device render times (clear and draw, the driver's timestamps), ms.
    recent: std::collections::VecDeque<f64>,
    /// With `--frames`: every frame's interval (from the present before), its device render
    /// time, and the host's time recording and submitting it, and running the UI and
    /// presenting (on a CPU driver vkQueuePresentKHR waits for the queue, the render
    /// included, then copies the image to the window system), ms.
    intervals: Vec<f64>,
    device: Vec<f64>,
    submit: Vec<f64>,
    present: Vec<f64>,
    /// When the first frame began and the last was presented.
    first: Option<Instant>,
    last_present: Option<Instant>,
}

impl FrameTimes {
    fn device(&mut self, t: Option<crate::gpu::GpuTimes>) {
        let Some(t) = t else {
            return;
        };
        let ms = t.render_ns / 1e6;
        self.recent.push_back(ms);
        if self.recent.len() > 120 {
            self.recent.pop_front();
        }
        self.device.push(ms);
    }
}

struct App {
    opts: ViewOptions,
    log: Arc<ValidationLog>,
    proxy: EventLoopProxy<UserEvent>,
    // Dropped before the window, whose surface it holds.
    gpu: Option<Gpu>,
    window: Option<Arc<Window>>,
    watch: Option<Watch>,
    /// The scene as last loaded without error, and its meshes.
    base: Scene,
    prepared: Prepared,
    orbit: Orbit,
    shading: Shading,
    term: Term,
    /// Animation time in [0, 1), and whether it runs.
    t: f32,
    playing: bool,
    clock: Instant,
    cursor: (f64, f64),
    dragging: bool,
    /// A new frame must be rendered / the last one presented again.
    render: bool,
    /// The meshes changed (a reload): the renderer uploads them again.
    meshes_changed: bool,
    present: bool,
    /// egui asked to be drawn again at this time (its own animations).
    ui_again: Option<Instant>,
    /// A reload is due at this time; the first change it answers happened at the second.
    reload_at: Option<(Instant, Instant)>,
    /// The change a frame on screen is waiting to answer (for the latency note).
    answering: Option<Instant>,
    /// The last reload's error, shown until a good save.
    error: Option<String>,
    /// Lights the UI switched off.
    lights_off: std::collections::BTreeSet<usize>,
    /// The explained pixel's text (a click on the picture with the UI shown).
    explained: Option<String>,
    /// Where the left button went down (a click, not a drag, explains a pixel).
    pressed_at: Option<(f64, f64)>,
    /// The frames' times: the UI plots the device's, `--frames` reports them all.
    times: FrameTimes,
    /// `--shader`: the user's function as last compiled without error, and which picture the
    /// window shows (M cycles yours, the model's, the difference).
    function: Option<Arc<LightingFunction>>,
    builtin: Arc<LightingFunction>,
    picture: Picture,
    /// What the last reload changed, for its note ("the scene", the shader's file).
    reloaded: String,
    result: Result<()>,
}

/// Run the viewer on `first` (the scene as first loaded).
pub fn run(opts: ViewOptions, first: Scene, log: Arc<ValidationLog>) -> Result<()> {
    let prepared = scene::prepare(&first)?;
    let event_loop = EventLoop::<UserEvent>::with_user_event()
        .build()
        .map_err(no_display)?;
    let proxy = event_loop.create_proxy();
    let (shading, term) = (first.lighting.shading, first.lighting.term);
    let function = opts.gpu.function.clone().filter(|f| f.is_user());
    if function.is_some() && matches!(term, Term::Normal | Term::NDotL) {
        return Err(Error::input(format!(
            "--term {} with --shader: your function's terms are isolated by input, which gives emissive, ambient, diffuse and specular (and depth)",
            term.name()
        )));
    }
    let mut app = App {
        opts,
        log,
        proxy,
        gpu: None,
        window: None,
        watch: None,
        base: first,
        prepared,
        orbit: Orbit::default(),
        shading,
        term,
        t: 0.0,
        playing: false,
        clock: Instant::now(),
        cursor: (0.0, 0.0),
        dragging: false,
        render: true,
        meshes_changed: false,
        ui_again: None,
        present: false,
        reload_at: None,
        answering: None,
        error: None,
        lights_off: Default::default(),
        explained: None,
        pressed_at: None,
        times: FrameTimes::default(),
        function: None,
        builtin: LightingFunction::builtin(),
        picture: Picture::Yours,
        reloaded: String::new(),
        result: Ok(()),
    };
    app.function = function;
    event_loop
        .run_app(&mut app)
        .map_err(|e| Error::runtime(format!("the window's event loop failed: {e}")))?;
    // Everything on the device goes before the log is read (with_validation reads it).
    app.gpu = None;
    app.window = None;
    app.result?;
    drop(app.function);
    if app.opts.frames.is_some() {
        crate::progress::note(&report_frames(&app.times));
    }
    Ok(())
}

/// The value at fraction `q` of `sorted` (nearest rank), 0 when empty.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let rank = (q * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

fn sorted(v: &[f64]) -> Vec<f64> {
    let mut t = v.to_vec();
    t.sort_by(f64::total_cmp);
    t
}

/// `--frames`: the frame-time distribution (a frame's time: from the present before it to its
/// own), the rate over the run, and where the time goes (medians).
fn report_frames(t: &FrameTimes) -> String {
    let n = t.intervals.len();
    let wall = match (t.first, t.last_present) {
        (Some(a), Some(b)) => b.duration_since(a).as_secs_f64(),
        _ => 0.0,
    };
    let f = sorted(&t.intervals);
    let median = |v: &[f64]| quantile(&sorted(v), 0.5);
    let device = if t.device.is_empty() {
        "the device has no timestamps".to_string()
    } else {
        format!("the device's render {:.1} ms", median(&t.device))
    };
    format!(
        "{n} frames in {wall:.2} s, {:.1} frames/s; a frame {:.1} ms median, p95 {:.1}, p99 {:.1} (range {:.1} to {:.1}); medians: {device} (clear and draw, the driver's timestamps), recording and submitting it {:.2} ms, the UI and presenting {:.2} ms (its waits included: for a swapchain image, and on a CPU driver for the render to end)",
        n as f64 / wall.max(1e-9),
        quantile(&f, 0.5),
        quantile(&f, 0.95),
        quantile(&f, 0.99),
        f.first().copied().unwrap_or(0.0),
        f.last().copied().unwrap_or(0.0),
        median(&t.submit),
        median(&t.present),
    )
}

impl App {
    fn title(&self) -> String {
        let name = match &self.opts.scene {
            Some(p) => p.display().to_string(),
            None => "built-in scene".to_string(),
        };
        let picture = match &self.function {
            Some(f) => format!(" [{}: {}]", f.describe(), self.picture.name()),
            None => String::new(),
        };
        match &self.error {
            Some(_) => format!("litmus: {name}{picture} (not reloaded: a file has an error)"),
            None => format!("litmus: {name}{picture}"),
        }
    }

    /// The scene shown now: the loaded one at the animation's time, the orbit applied, with
    /// the keys' shading and term, at the window's size.
    fn frame_scene(&self, width: u32, height: u32) -> Scene {
        let mut s = if self.t > 0.0 {
            scene::animate::apply(&self.base, &self.base.animation, self.t)
        } else {
            self.base.clone()
        };
        s.camera = self.orbit.apply(&s.camera);
        s.lights = s
            .lights
            .iter()
            .enumerate()
            .filter(|(i, _)| !self.lights_off.contains(i))
            .map(|(_, l)| *l)
            .collect();
        s.lighting.shading = self.shading;
        s.lighting.term = self.term;
        s.image.width = width;
        s.image.height = height;
        s
    }

    fn fail(&mut self, el: &ActiveEventLoop, e: Error) {
        if self.result.is_ok() {
            self.result = Err(e);
        }
        el.exit();
    }

    /// The window and the device drawing into it.
    fn open(&mut self, el: &ActiveEventLoop) -> Result<()> {
        let (w, h) = (self.base.image.width, self.base.image.height);
        let attrs = Window::default_attributes()
            .with_title(self.title())
            .with_inner_size(PhysicalSize::new(w, h));
        let window = Arc::new(
            el.create_window(attrs)
                .map_err(|e| no_display(format!("cannot open a window: {e}")))?,
        );
        use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
        let handles = WindowHandles {
            display: window
                .display_handle()
                .map_err(|e| no_display(format!("no display handle: {e}")))?
                .as_raw(),
            window: window
                .window_handle()
                .map_err(|e| no_display(format!("no window handle: {e}")))?
                .as_raw(),
        }
        .preferring_xcb()?;
        self.window = Some(window.clone());
        let g = &self.opts.gpu;
        let ctx = Arc::new(Context::for_window(
            g.validate,
            &g.device,
            self.log.clone(),
            handles,
        )?);
        if let Some(dir) = &g.pipeline_cache {
            ctx.open_pipeline_cache(dir)?;
        }
        let size = window.inner_size();
        let swapchain = Swapchain::new(
            &ctx,
            &SwapchainDesc {
                width: size.width.max(1),
                height: size.height.max(1),
                present_mode: self.opts.present_mode,
            },
        )?;
        let (sw, sh) = (swapchain.extent.width, swapchain.extent.height);
        let frame = self.prepared.with_scene(&self.frame_scene(sw, sh))?;
        let f = self
            .function
            .clone()
            .unwrap_or_else(|| self.builtin.clone());
        let renderer =
            Renderer::with_function(ctx.clone(), &frame, &desc(sw, sh, g.generic_pipelines), f)?;
        let presenter = Presenter::new(&ctx, &swapchain)?;
        let ui = if self.opts.ui {
            Some(Ui::new(&ctx, &window, swapchain.format)?)
        } else {
            None
        };
        log::info!(
            "{} on {}, {}x{sw}x{sh} swapchain, present mode {}",
            self.title(),
            ctx.device_name(),
            swapchain.images.len(),
            crate::gpu::swapchain::present_mode_name(swapchain.present_mode)
        );
        self.gpu = Some(Gpu {
            presenter,
            ui,
            swapchain,
            renderer,
            ctx,
            size: (sw, sh),
            loaded: false,
            shown: 0,
            next: 0,
            last: None,
            remake: false,
        });
        self.start_watching()?;
        self.render = true;
        window.request_redraw();
        Ok(())
    }

    /// Watch the scene file and every file it reads, and the user's shader and its includes.
    fn start_watching(&mut self) -> Result<()> {
        let mut files: Vec<PathBuf> = Vec::new();
        if let Some(file) = self.opts.scene.clone().filter(|f| f.as_os_str() != "-") {
            files.push(file);
            files.extend(scene::named_files(&self.base));
        }
        if let Some(f) = &self.function {
            files.extend(f.files());
        } else if let Some(shader) = &self.opts.shader {
            files.push(shader.clone());
        }
        if files.is_empty() {
            return Ok(());
        }
        if self.watch.is_none() {
            let proxy = self.proxy.clone();
            self.watch = Some(Watch::new(move |at| {
                let _ = proxy.send_event(UserEvent::Changed(at));
            })?);
        }
        self.watch.as_mut().expect("made above").set(&files)
    }

    /// Compile the user's shader again if its file changed: true if the function did (a new
    /// picture), an error (FILE:LINE:COL) keeping the last good one.
    fn reload_shader(&mut self) -> Result<bool> {
        let Some(path) = self.opts.shader.clone() else {
            return Ok(false);
        };
        let f = LightingFunction::user(&path)?;
        if self.function.as_ref().is_some_and(|old| old.id() == f.id()) {
            return Ok(false);
        }
        if let Some(gpu) = &mut self.gpu {
            gpu.renderer.set_function(f.clone());
        }
        self.function = Some(f);
        self.reloaded = path.display().to_string();
        Ok(true)
    }

    /// Load the scene file (and the user's shader) again; a broken file keeps the last good
    /// scene and function and says why.
    fn reload(&mut self) {
        let loaded = (self.opts.load)().and_then(|s| {
            let p = scene::prepare(&s)?;
            Ok((s, p))
        });
        let shader = match &loaded {
            Ok(_) => self.reload_shader(),
            Err(_) => Ok(false),
        };
        let loaded = match (loaded, shader) {
            (Ok(l), Ok(changed)) => Ok((l, changed)),
            (Err(e), _) | (_, Err(e)) => Err(e),
        };
        match loaded {
            Ok(((s, p), shader_changed)) => {
                if !shader_changed {
                    self.reloaded = self
                        .opts
                        .scene
                        .as_ref()
                        .map_or("the scene".into(), |p| p.display().to_string());
                }
                // The same picture: the scene, and what its files gave (meshes, MTL materials).
                let same = !shader_changed
                    && s == self.base
                    && self.error.is_none()
                    && p.materials == self.prepared.materials
                    && p.draws.len() == self.prepared.draws.len()
                    && p.draws.iter().zip(&self.prepared.draws).all(|(a, b)| {
                        a.material == b.material
                            && (Arc::ptr_eq(&a.mesh, &b.mesh) || a.mesh == b.mesh)
                    });
                self.base = s;
                self.prepared = p;
                self.meshes_changed = true;
                self.error = None;
                if let Err(e) = self.start_watching() {
                    log::warn!("{e}");
                }
                // A save that changed nothing the picture shows renders nothing.
                if !same {
                    self.render = true;
                } else {
                    self.answering = None;
                }
            }
            Err(e) => {
                let message = e.to_string();
                if self.error.as_deref() != Some(message.as_str()) {
                    crate::progress::line(&format!("litmus: error: {message}"));
                }
                self.error = Some(message);
                self.answering = None;
                // The UI shows the error; without it the title does.
                self.present = true;
            }
        }
        if let Some(w) = &self.window {
            w.set_title(&self.title());
            w.request_redraw();
        }
    }

    /// Render if needed, then present.
    fn redraw(&mut self) -> Result<()> {
        let Some(window) = self.window.clone() else {
            return Ok(());
        };
        let size = window.inner_size();
        if size.width == 0 || size.height == 0 {
            return Ok(());
        }
        if self.gpu.is_none() {
            // The window opened but its device did not (the error ends the loop).
            return Ok(());
        }
        self.remake_if_resized(size.width, size.height)?;
        let gpu = self.gpu.as_mut().expect("open made it");
        let (w, h) = (gpu.swapchain.extent.width, gpu.swapchain.extent.height);
        let started = Instant::now();
        self.times.first.get_or_insert(started);
        if self.render {
            self.render_frame(w, h)?;
        }
        let submitted = Instant::now();
        let App {
            gpu,
            base,
            shading,
            term,
            playing,
            lights_off,
            error,
            explained,
            times,
            function,
            picture,
            ..
        } = self;
        let gpu = gpu.as_mut().expect("open made it");
        let source = gpu.renderer.color_target(gpu.shown);
        let (presented, edited, again) = match gpu.ui.as_mut() {
            Some(ui) => {
                let recent = times.recent.make_contiguous();
                let mut state = super::ui::State {
                    scene: base,
                    shading,
                    term,
                    playing,
                    lights_off,
                    error: error.as_deref(),
                    frame_ms: recent,
                    device: gpu.ctx.device_name(),
                    swapchain: gpu.swapchain.describe(),
                    explained,
                    picture: function.as_ref().map(|f| (f.describe(), *picture)),
                };
                ui.present(
                    &window,
                    &mut gpu.presenter,
                    &gpu.swapchain,
                    source,
                    &mut state,
                )?
            }
            None => (
                gpu.presenter.present(&gpu.swapchain, source, None)?,
                false,
                None,
            ),
        };
        self.present = false;
        self.ui_again = again.map(|d| Instant::now() + d);
        if edited {
            self.render = true;
            window.request_redraw();
        }
        if presented == Presented::Remake {
            self.gpu.as_mut().expect("open made it").remake = true;
            window.request_redraw();
            return Ok(());
        }
        self.after_present(started, submitted);
        Ok(())
    }

    /// A new swapchain when the window's size changed or the last present said so.
    fn remake_if_resized(&mut self, width: u32, height: u32) -> Result<()> {
        let gpu = self.gpu.as_mut().expect("open made it");
        let extent = gpu.swapchain.extent;
        if gpu.remake || (extent.width, extent.height) != (width, height) {
            // The swapchain's images may still be being presented: everything drains first
            // (a resize is rare; frames otherwise wait only for their own fences).
            gpu.presenter.drain()?;
            gpu.swapchain.remake(&SwapchainDesc {
                width,
                height,
                present_mode: self.opts.present_mode,
            })?;
            gpu.presenter.swapchain_changed(&gpu.swapchain)?;
            gpu.remake = false;
            self.render = true;
        }
        Ok(())
    }

    /// Render the frame the view shows at w x h into the renderer's target.
    fn render_frame(&mut self, w: u32, h: u32) -> Result<()> {
        let scene = self.frame_scene(w, h);
        let frame = self.prepared.with_scene(&scene)?;
        let gpu = self.gpu.as_mut().expect("open made it");
        if gpu.size != (w, h) || !gpu.loaded || self.meshes_changed {
            // The frames being presented blit from the target `load` replaces.
            gpu.presenter.wait_all()?;
            gpu.finish_frames(&mut self.times)?;
            gpu.renderer
                .load(&frame, &desc(w, h, self.opts.gpu.generic_pipelines))?;
            gpu.size = (w, h);
            gpu.loaded = true;
            self.meshes_changed = false;
        }
        gpu.last = None;
        match (&self.function, self.picture) {
            (None, _) => {
                // No wait for the frame and no readback: the present after it is ordered
                // after it on the queue (present.rs), and its slot is waited for only when
                // the frame after next renders there.
                let k = gpu.next;
                if gpu.renderer.in_flight(k) {
                    self.times.device(gpu.renderer.finish(k)?);
                }
                gpu.renderer.submit_shown(k, &frame)?;
                gpu.shown = k;
                gpu.next = (k + 1) % gpu.renderer.slot_count();
            }
            (Some(f), picture) => {
                gpu.finish_frames(&mut self.times)?;
                gpu.shown = 0;
                // The user's function's terms are isolated by input (it has no term switch).
                let mut yours = frame.clone();
                crate::conform::probe::isolate_term(&mut yours, self.term);
                let image = draw(&mut gpu.renderer, f, &yours)?;
                // The target the window shows holds the last frame drawn.
                match picture {
                    Picture::Yours => {}
                    Picture::Model => {
                        draw(&mut gpu.renderer, &self.builtin, &frame)?;
                    }
                    Picture::Difference => {
                        let model = draw(&mut gpu.renderer, &self.builtin, &frame)?;
                        let bg = frame.scene.image.background.map(crate::pixels::unorm8);
                        let coverage = crate::metrics::Coverage::Background(bg);
                        let heat = crate::metrics::heatmap(&image.image, &model.image, &coverage)?;
                        gpu.renderer.show(0, &heat)?;
                    }
                }
                self.times.device(image.gpu);
                gpu.last = Some(image);
            }
        }
        self.render = false;
        Ok(())
    }

    /// The frame on screen, read back: rendered again into the slot it is shown from (the
    /// same frame gives the same bytes), with its copy for the host this time.
    fn read_back_shown(&mut self) -> Result<()> {
        let (w, h) = self.gpu.as_ref().expect("open made it").size;
        let frame = self.prepared.with_scene(&self.frame_scene(w, h))?;
        let gpu = self.gpu.as_mut().expect("open made it");
        if gpu.last.is_some() || !gpu.loaded {
            return Ok(());
        }
        gpu.finish_frames(&mut self.times)?;
        gpu.renderer.submit(gpu.shown, &frame)?;
        gpu.last = Some(gpu.renderer.collect(gpu.shown)?);
        Ok(())
    }

    /// After a frame was shown: the reload's note, the frame's times (`--frames`).
    fn after_present(&mut self, started: Instant, submitted: Instant) {
        if let Some(changed) = self.answering.take() {
            crate::progress::note(&format!(
                "reloaded {} ({} ms after the change)",
                self.reloaded,
                changed.elapsed().as_millis()
            ));
        }
        if self.opts.frames.is_some() {
            let now = Instant::now();
            let t = &mut self.times;
            let since = t.last_present.unwrap_or(started);
            t.intervals
                .push(now.duration_since(since).as_secs_f64() * 1e3);
            t.submit
                .push(submitted.duration_since(started).as_secs_f64() * 1e3);
            t.present
                .push(now.duration_since(submitted).as_secs_f64() * 1e3);
            t.last_present = Some(now);
        }
    }

    /// A click on the picture: that pixel of the frame shown, walked through the model
    /// (explain/pixel.rs) beside the device's pixel.
    fn explain(&mut self, x: u32, y: u32) -> Result<()> {
        if self.gpu.is_none() {
            return Ok(());
        }
        self.read_back_shown()?;
        let Some(gpu) = self.gpu.as_ref() else {
            return Ok(());
        };
        let Some(last) = &gpu.last else {
            return Ok(());
        };
        let (w, h) = gpu.size;
        if x >= w || y >= h {
            return Ok(());
        }
        let scene = self.frame_scene(w, h);
        let prepared = self.prepared.with_scene(&scene)?;
        let name = gpu.ctx.device_name().to_string();
        let profile = crate::judge::for_device(&gpu.ctx.report);
        let (rules, note) = profile.explain_rules(&name);
        let e = crate::explain::pixel::explain_pixel(&prepared, rules, x, y);
        let device = crate::explain::DevicePixel {
            name,
            pixel: last.image.get(x, y),
            note,
        };
        log::info!(
            "explained pixel {x},{y}: model {:?}, device {:?}",
            e.rgba8,
            device.pixel
        );
        let shown = self
            .opts
            .scene
            .as_ref()
            .map_or("the built-in scene".into(), |p| p.display().to_string());
        self.explained = Some(crate::explain::text(&e, &shown, &scene, Some(&device)));
        self.present = true;
        Ok(())
    }

    fn key(&mut self, el: &ActiveEventLoop, key: &Key) {
        log::debug!("key {key:?}");
        let text = match key {
            Key::Character(c) => c.to_lowercase(),
            _ => String::new(),
        };
        match (key, text.as_str()) {
            (Key::Named(NamedKey::Escape), _) | (_, "q") => el.exit(),
            (_, k) if SHADING_KEYS.iter().any(|(n, _)| *n == k) => {
                let shading = SHADING_KEYS.iter().find(|(n, _)| *n == k).expect("found").1;
                self.shading = shading;
                if shading == Shading::Unlit && !matches!(self.term, Term::Full | Term::Depth) {
                    self.term = Term::Full;
                }
                self.render = true;
            }
            (_, "t") => {
                self.term = next_term(self.term, self.shading, self.function.is_some());
                self.render = true;
            }
            (_, "m") => {
                if self.function.is_some() {
                    self.picture = self.picture.next();
                    self.render = true;
                    if let Some(w) = &self.window {
                        w.set_title(&self.title());
                    }
                } else {
                    crate::progress::note(
                        "M compares your lighting function with the model's: start with --shader FILE",
                    );
                }
            }
            (Key::Named(NamedKey::Space), _) | (_, " ") => {
                self.playing = !self.playing;
                self.clock = Instant::now();
            }
            (_, "r") => {
                self.orbit = Orbit::default();
                self.render = true;
            }
            (_, "s") => match self.save() {
                Ok(note) => crate::progress::note(&note),
                Err(e) => crate::progress::line(&format!("litmus: error: {e}")),
            },
            (Key::Named(NamedKey::F1), _) => {
                if let Err(e) = self.toggle_ui() {
                    self.fail(el, e);
                    return;
                }
                self.present = true;
            }
            _ => {}
        }
        if self.render || self.present {
            if let Some(w) = &self.window {
                w.request_redraw();
            }
        }
    }

    fn toggle_ui(&mut self) -> Result<()> {
        let (Some(gpu), Some(window)) = (self.gpu.as_mut(), self.window.as_ref()) else {
            return Ok(());
        };
        gpu.presenter.wait_all()?;
        gpu.ui = match gpu.ui.take() {
            Some(_) => None,
            None => Some(Ui::new(&gpu.ctx, window, gpu.swapchain.format)?),
        };
        Ok(())
    }

    /// `S`: the view as a scene file and the PNG `litmus render` makes of that file.
    fn save(&mut self) -> Result<String> {
        let gpu = self.gpu.as_ref().expect("open made it");
        let (w, h) = gpu.size;
        let scene = self.frame_scene(w, h);
        super::save::save(
            &scene,
            self.opts.scene.as_deref(),
            &self.opts,
            self.function.as_ref(),
        )
    }

    /// Advance the animation clock; whether a new frame is due.
    fn tick(&mut self) -> bool {
        if !self.playing {
            return false;
        }
        let frames = self.base.animation.frames.unwrap_or(0);
        if frames < 2 {
            return false;
        }
        let now = Instant::now();
        let dt = now.duration_since(self.clock).as_secs_f32();
        self.clock = now;
        let fps = self.base.animation.fps.unwrap_or(ANIMATION_FPS);
        self.t = (self.t + dt * fps / frames as f32).fract();
        true
    }
}

/// One frame of `frame` drawn with `function`, read back.
fn draw(
    r: &mut Renderer,
    function: &Arc<LightingFunction>,
    frame: &Prepared,
) -> Result<FrameOutput> {
    r.set_function(function.clone());
    r.submit(0, frame)?;
    r.collect(0)
}

fn desc(width: u32, height: u32, generic: bool) -> RenderDesc {
    RenderDesc {
        width,
        height,
        slots: 2,
        depth: false,
        hdr: false,
        generic,
    }
}

impl App {
    /// The left button: a press starts a drag (orbit); a release where it went down is a
    /// click, which explains that pixel.
    fn left_button(&mut self, el: &ActiveEventLoop, state: ElementState) {
        self.dragging = state == ElementState::Pressed;
        if self.dragging {
            self.pressed_at = Some(self.cursor);
        } else if let Some((px, py)) = self.pressed_at.take() {
            // A click (the button let go where it went down) explains the pixel.
            let (x, y) = self.cursor;
            let ui_shown = self
                .gpu
                .as_ref()
                .and_then(|g| g.ui.as_ref())
                .is_some_and(|ui| !ui.covers(x, y));
            if ui_shown && (x - px).abs() + (y - py).abs() < 3.0 {
                if let Err(e) = self.explain(x as u32, y as u32) {
                    self.fail(el, e);
                }
                if let Some(w) = &self.window {
                    w.request_redraw();
                }
            }
        }
    }
}

impl ApplicationHandler<UserEvent> for App {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        if self.window.is_none() {
            if let Err(e) = self.open(el) {
                self.fail(el, e);
            }
        }
    }

    fn user_event(&mut self, _el: &ActiveEventLoop, event: UserEvent) {
        let UserEvent::Changed(at) = event;
        let first = self.reload_at.map_or(at, |(_, first)| first);
        self.reload_at = Some((Instant::now() + DEBOUNCE, first));
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        log::trace!("window event {event:?}");
        if let (Some(gpu), Some(window)) = (self.gpu.as_mut(), self.window.as_ref()) {
            // A redraw is the window system's, not an input: egui would ask for another
            // one each time, and the viewer would never sleep.
            if let Some(ui) = gpu
                .ui
                .as_mut()
                .filter(|_| event != WindowEvent::RedrawRequested)
            {
                let (consumed, repaint) = ui.on_event(window, &event);
                if repaint {
                    self.present = true;
                    window.request_redraw();
                }
                if consumed {
                    return;
                }
            }
        }
        match event {
            WindowEvent::CloseRequested => el.exit(),
            WindowEvent::Resized(_) => {
                if let Some(w) = &self.window {
                    w.request_redraw();
                }
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw() {
                    self.fail(el, e);
                }
            }
            // Synthetic presses come with a focus change (keys held then), not from the user.
            WindowEvent::KeyboardInput {
                event,
                is_synthetic: false,
                ..
            } if event.state == ElementState::Pressed && !event.repeat => {
                self.key(el, &event.logical_key);
            }
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => self.left_button(el, state),
            WindowEvent::CursorMoved { position, .. } => {
                let (x, y) = (position.x, position.y);
                if self.dragging {
                    self.orbit
                        .drag((x - self.cursor.0) as f32, (y - self.cursor.1) as f32);
                    self.render = true;
                    if let Some(w) = &self.window {
                        w.request_redraw();
                    }
                }
                self.cursor = (x, y);
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => (p.y / 40.0) as f32,
                };
                self.orbit.wheel(steps);
                self.render = true;
                if let Some(w) = &self.window {
                    w.request_redraw();
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, el: &ActiveEventLoop) {
        if let Some((at, first)) = self.reload_at {
            if Instant::now() >= at {
                self.reload_at = None;
                self.answering = Some(first);
                self.reload();
            }
        }
        if self.tick() {
            self.render = true;
        }
        if self.ui_again.is_some_and(|at| Instant::now() >= at) {
            self.ui_again = None;
            self.present = true;
        }
        if let Some(n) = self.opts.frames {
            if self.times.intervals.len() as u32 >= n {
                el.exit();
                return;
            }
            self.render = true;
        }
        if self.render || self.present {
            if let Some(w) = &self.window {
                w.request_redraw();
            }
        }
        let wake = [self.reload_at.map(|(at, _)| at), self.ui_again]
            .into_iter()
            .flatten()
            .min();
        el.set_control_flow(match wake {
            _ if self.playing || self.opts.frames.is_some() => ControlFlow::Poll,
            Some(at) => ControlFlow::WaitUntil(at),
            None => ControlFlow::Wait,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_are_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(quantile(&v, 0.5), 50.0);
        assert_eq!(quantile(&v, 0.95), 95.0);
        assert_eq!(quantile(&v, 0.99), 99.0);
        assert_eq!(quantile(&v, 1.0), 100.0);
        assert_eq!(quantile(&[7.0], 0.99), 7.0);
        assert_eq!(quantile(&[], 0.5), 0.0);
    }

    #[test]
    fn the_frames_report_gives_the_distribution_and_where_the_time_goes() {
        let start = Instant::now();
        let mut t = FrameTimes {
            first: Some(start),
            last_present: Some(start + Duration::from_millis(2000)),
            ..FrameTimes::default()
        };
        for i in 0..100 {
            t.intervals.push(if i == 99 { 90.0 } else { 20.0 });
            t.submit.push(0.5);
            t.present.push(4.0);
            t.device(Some(crate::gpu::GpuTimes {
                render_ns: 15e6,
                copy_ns: 0.0,
            }));
        }
        assert_eq!(t.recent.len(), 100);
        assert_eq!(
            report_frames(&t),
            "100 frames in 2.00 s, 50.0 frames/s; a frame 20.0 ms median, p95 20.0, p99 20.0 (range 20.0 to 90.0); medians: the device's render 15.0 ms (clear and draw, the driver's timestamps), recording and submitting it 0.50 ms, the UI and presenting 4.00 ms (its waits included: for a swapchain image, and on a CPU driver for the render to end)"
        );
        // The UI's plot keeps the last 120.
        for _ in 0..30 {
            t.device(Some(crate::gpu::GpuTimes::default()));
        }
        assert_eq!(t.recent.len(), 120);
        t.device.clear();
        assert!(report_frames(&t).contains("the device has no timestamps"));
    }
}
