//! The viewer's UI, drawn with egui over the picture in the swapchain image (present.rs calls
//! back into `draw` inside its rendering of that image), so it never reaches the rendered
//! image, a saved PNG or the pixels compared in the tests. What it edits is the scene the
//! viewer shows: each light, each material, the global ambient, the viewer and sidedness, the
//! shading and the term; it plots the frame times and shows the explained pixel and the last
//! reload's error.

use std::sync::Arc;

use ash::vk;
use egui::{Color32, RichText};
use winit::window::Window;

use crate::error::{Error, Result};
use crate::gpu::Context;
use crate::gpu::present::{FRAMES_IN_FLIGHT, Presented, Presenter, Source};
use crate::gpu::swapchain::Swapchain;
use crate::scene::{Color, LightKind, Scene, Shading, Term};

/// What the UI shows and edits, borrowed from the viewer for one frame.
pub struct State<'a> {
    pub scene: &'a mut Scene,
    pub shading: &'a mut Shading,
    pub term: &'a mut Term,
    pub(crate) playing: &'a mut bool,
    /// The lights switched off (left out of the frame, kept for switching on again).
    pub(crate) lights_off: &'a mut std::collections::BTreeSet<usize>,
    pub(crate) error: Option<&'a str>,
    /// The last frames' render times, ms, oldest first.
    pub(crate) frame_ms: &'a [f64],
    pub device: &'a str,
    /// The swapchain: present mode and image count, as shown.
    pub(crate) swapchain: String,
    /// The explained pixel's text (a click on the picture), and whether to keep showing it.
    pub(crate) explained: &'a mut Option<String>,
    /// With a user's function: its file and which picture is shown (M cycles).
    pub(crate) picture: Option<(String, super::Picture)>,
}

pub struct Ui {
    egui: egui::Context,
    winit: egui_winit::State,
    renderer: egui_ash_renderer::Renderer,
    ctx: Arc<Context>,
    /// Textures egui freed, released once no frame in flight can use them.
    to_free: Vec<egui::TextureId>,
    /// Where the last frame's panels and windows are, in points.
    areas: Vec<egui::Rect>,
    pixels_per_point: f32,
    /// Draws egui-ash-renderer has recorded: it takes the vertex buffers of frame `draws %
    /// FRAMES_IN_FLIGHT` for the next (it counts only draws with something to draw).
    draws: usize,
}

fn ui_error(e: impl std::fmt::Display) -> Error {
    Error::runtime(format!("the UI's renderer (egui-ash-renderer): {e}"))
}

impl Ui {
    pub fn new(ctx: &Arc<Context>, window: &Window, format: vk::Format) -> Result<Ui> {
        let egui = egui::Context::default();
        let winit = egui_winit::State::new(
            egui.clone(),
            egui::ViewportId::ROOT,
            window,
            Some(window.scale_factor() as f32),
            None,
            Some(ctx.limits().max_image_dimension2_d as usize),
        );
        let renderer = egui_ash_renderer::Renderer::with_default_allocator(
            &ctx.instance.raw,
            ctx.physical,
            ctx.device.raw.clone(),
            egui_ash_renderer::DynamicRendering {
                color_attachment_format: format,
                depth_attachment_format: None,
            },
            egui_ash_renderer::Options {
                in_flight_frames: FRAMES_IN_FLIGHT,
                enable_depth_test: false,
                enable_depth_write: false,
                srgb_framebuffer: false,
            },
        )
        .map_err(ui_error)?;
        Ok(Ui {
            egui,
            winit,
            renderer,
            ctx: ctx.clone(),
            to_free: Vec::new(),
            areas: Vec::new(),
            pixels_per_point: window.scale_factor() as f32,
            draws: 0,
        })
    }

    /// Hand a window event to egui: whether egui took it (a click on a panel), and whether the
    /// UI wants to be drawn again.
    pub fn on_event(&mut self, window: &Window, event: &winit::event::WindowEvent) -> (bool, bool) {
        let r = self.winit.on_window_event(window, event);
        (r.consumed, r.repaint)
    }

    /// Whether window pixel (x, y) is under a panel or window of the UI as last drawn (a
    /// click there is the UI's, not the picture's).
    pub fn covers(&self, x: f64, y: f64) -> bool {
        let p = egui::pos2(x as f32, y as f32) / self.pixels_per_point;
        self.egui.wants_pointer_input() || self.areas.iter().any(|r| r.contains(p))
    }

    /// Run the UI on `state`, then present `source` with the UI over it. Returns what the
    /// presentation did, whether the UI changed the scene (a new frame is due), and when
    /// egui wants to be drawn again by itself (an animation of its own; None: not until an
    /// input).
    pub fn present(
        &mut self,
        window: &Window,
        presenter: &mut Presenter,
        chain: &Swapchain,
        source: Source,
        state: &mut State,
    ) -> Result<(Presented, bool, Option<std::time::Duration>)> {
        let input = self.winit.take_egui_input(window);
        let mut changed = false;
        let mut areas = Vec::new();
        let out = self
            .egui
            .run(input, |c| (changed, areas) = panels(c, state));
        self.areas = areas;
        self.winit
            .handle_platform_output(window, out.platform_output);
        let again = out
            .viewport_output
            .get(&egui::ViewportId::ROOT)
            .map(|v| v.repaint_delay)
            .filter(|d| *d < std::time::Duration::from_secs(3600));
        let ppp = out.pixels_per_point;
        self.pixels_per_point = ppp;
        let primitives = self.egui.tessellate(out.shapes, ppp);
        // egui's vertex buffers are per frame in flight, picked by its own count of draws: safe
        // while that count keeps step with the presenter's frames, whose fence `present` waits
        // for before recording; when it does not (a new UI, a frame with nothing drawn), the
        // presenter restarts at egui's frame once nothing is in flight. Textures freed or
        // uploaded also wait for every frame in flight.
        let drawing = !primitives.is_empty();
        let frame = self.draws % FRAMES_IN_FLIGHT;
        if drawing && presenter.next_frame() != frame {
            presenter.restart_at(frame)?;
        }
        if !self.to_free.is_empty() || !out.textures_delta.set.is_empty() {
            presenter.wait_all()?;
        }
        if !self.to_free.is_empty() {
            self.renderer
                .free_textures(&std::mem::take(&mut self.to_free))
                .map_err(ui_error)?;
        }
        if !out.textures_delta.set.is_empty() {
            self.renderer
                .set_textures(self.ctx.queue, presenter.pool(), &out.textures_delta.set)
                .map_err(ui_error)?;
        }
        self.to_free = out.textures_delta.free;
        let renderer = &mut self.renderer;
        // Counted only when egui really recorded (a present that found the swapchain out of
        // date records nothing), so the count stays egui's own.
        let mut recorded = false;
        let mut draw = |cb: vk::CommandBuffer, _view: vk::ImageView, extent: vk::Extent2D| {
            renderer
                .cmd_draw(cb, extent, ppp, &primitives)
                .map_err(ui_error)?;
            recorded = drawing;
            Ok(())
        };
        let presented = presenter.present(chain, source, Some(&mut draw))?;
        if recorded {
            self.draws += 1;
        }
        Ok((presented, changed, again))
    }
}

fn color_edit(ui: &mut egui::Ui, label: &str, c: &mut Color) -> bool {
    let mut rgb = [c[0], c[1], c[2]];
    let r = ui
        .horizontal(|ui| {
            let changed = ui.color_edit_button_rgb(&mut rgb).changed();
            ui.label(label);
            changed
        })
        .inner;
    if r {
        c[..3].copy_from_slice(&rgb);
    }
    r
}

fn vec3_edit(ui: &mut egui::Ui, label: &str, v: &mut glam::Vec3, speed: f32) -> bool {
    ui.horizontal(|ui| {
        let mut changed = false;
        for x in [&mut v.x, &mut v.y, &mut v.z] {
            changed |= ui.add(egui::DragValue::new(x).speed(speed)).changed();
        }
        ui.label(label);
        changed
    })
    .inner
}

/// The panels; whether the scene changed, and where the panels are.
fn panels(c: &egui::Context, s: &mut State) -> (bool, Vec<egui::Rect>) {
    let mut changed = false;
    let mut areas = Vec::new();
    let side = egui::SidePanel::left("scene")
        .resizable(true)
        .default_width(260.0)
        .show(c, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| changed = scene_panel(ui, s));
        });
    areas.push(side.response.rect);
    if let Some(e) = s.error {
        let bottom = egui::TopBottomPanel::bottom("error").show(c, |ui| {
            ui.label(
                RichText::new(format!("not reloaded: {e}")).color(Color32::from_rgb(255, 110, 90)),
            );
        });
        areas.push(bottom.response.rect);
    }
    let mut open = s.explained.is_some();
    if let Some(text) = s.explained.as_deref() {
        let window = egui::Window::new("explained pixel")
            .open(&mut open)
            .default_width(560.0)
            .show(c, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    ui.label(RichText::new(text).monospace().size(11.0));
                });
            });
        if let Some(w) = window {
            areas.push(w.response.rect);
        }
    }
    if !open {
        *s.explained = None;
    }
    (changed, areas)
}

fn scene_panel(ui: &mut egui::Ui, s: &mut State) -> bool {
    let mut changed = false;
    ui.heading("litmus view");
    ui.label(s.device);
    ui.label(&s.swapchain);
    if let Some((file, picture)) = &s.picture {
        ui.label(format!("lighting: {file}"));
        ui.label(format!(
            "picture: {} (M: yours, the model's, the difference)",
            picture.name()
        ));
    }
    frame_plot(ui, s.frame_ms);
    ui.separator();
    ui.horizontal(|ui| {
        ui.label("shading");
        for m in Shading::ALL {
            changed |= ui.selectable_value(s.shading, m, m.name()).changed();
        }
    });
    egui::ComboBox::from_label("term")
        .selected_text(s.term.name())
        .show_ui(ui, |ui| {
            for t in Term::ALL {
                let allowed = *s.shading != Shading::Unlit || matches!(t, Term::Full | Term::Depth);
                ui.add_enabled_ui(allowed, |ui| {
                    changed |= ui.selectable_value(s.term, t, t.name()).changed();
                });
            }
        });
    if s.scene.animation.frames.is_some_and(|f| f > 1) {
        ui.checkbox(s.playing, "play the animation (Space)");
    }
    let l = &mut s.scene.lighting;
    changed |= color_edit(ui, "global ambient", &mut l.global_ambient);
    changed |= ui.checkbox(&mut l.local_viewer, "local viewer").changed();
    changed |= ui
        .checkbox(&mut l.two_sided, "two-sided lighting")
        .changed();
    ui.separator();
    for (i, light) in s.scene.lights.iter_mut().enumerate() {
        changed |= light_panel(ui, i, light, s.lights_off);
    }
    ui.separator();
    for (name, m) in s.scene.materials.iter_mut() {
        egui::CollapsingHeader::new(format!("material {name}"))
            .id_salt(("material", name.clone()))
            .show(ui, |ui| {
                changed |= color_edit(ui, "ambient", &mut m.ambient);
                changed |= color_edit(ui, "diffuse", &mut m.diffuse);
                changed |= color_edit(ui, "specular", &mut m.specular);
                changed |= color_edit(ui, "emission", &mut m.emission);
                changed |= ui
                    .add(egui::Slider::new(&mut m.shininess, 0.0..=128.0).text("shininess"))
                    .changed();
            });
    }
    ui.separator();
    ui.label("click the picture: explain that pixel; F1: hide this");
    changed
}

/// One light's section: on/off, kind, colors, and the position, attenuation, direction and
/// cone its kind has. Whether anything changed.
fn light_panel(
    ui: &mut egui::Ui,
    i: usize,
    light: &mut crate::scene::Light,
    lights_off: &mut std::collections::BTreeSet<usize>,
) -> bool {
    let mut changed = false;
    egui::CollapsingHeader::new(format!("light {i}: {}", light.kind.name()))
        .id_salt(("light", i))
        .show(ui, |ui| {
            let mut on = !lights_off.contains(&i);
            if ui.checkbox(&mut on, "on").changed() {
                if on {
                    lights_off.remove(&i);
                } else {
                    lights_off.insert(i);
                }
                changed = true;
            }
            ui.horizontal(|ui| {
                for k in [LightKind::Directional, LightKind::Point, LightKind::Spot] {
                    changed |= ui.selectable_value(&mut light.kind, k, k.name()).changed();
                }
            });
            changed |= color_edit(ui, "ambient", &mut light.ambient);
            changed |= color_edit(ui, "diffuse", &mut light.diffuse);
            changed |= color_edit(ui, "specular", &mut light.specular);
            if light.kind != LightKind::Directional {
                changed |= vec3_edit(ui, "position", &mut light.position, 0.05);
                ui.horizontal(|ui| {
                    for k in &mut light.attenuation {
                        changed |= ui
                            .add(egui::DragValue::new(k).speed(0.01).range(0.0..=10.0))
                            .changed();
                    }
                    ui.label("attenuation k0 k1 k2");
                });
            }
            if light.kind != LightKind::Point
                && vec3_edit(ui, "direction", &mut light.direction, 0.02)
            {
                light.direction = light.direction.try_normalize().unwrap_or(glam::Vec3::NEG_Z);
                changed = true;
            }
            if light.kind == LightKind::Spot {
                changed |= ui
                    .add(egui::Slider::new(&mut light.cutoff, 0.0..=90.0).text("cutoff"))
                    .changed();
                changed |= ui
                    .add(egui::Slider::new(&mut light.exponent, 0.0..=128.0).text("exponent"))
                    .changed();
            }
        });
    changed
}

/// The last frames' render times as a small line plot, with the latest and the median.
fn frame_plot(ui: &mut egui::Ui, ms: &[f64]) {
    let Some(&latest) = ms.last() else { return };
    let mut sorted = ms.to_vec();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    ui.label(format!(
        "render {latest:.1} ms on the device (median {median:.1} of the last {})",
        ms.len()
    ));
    let (rect, _) =
        ui.allocate_exact_size(egui::vec2(ui.available_width(), 40.0), egui::Sense::hover());
    let top = sorted.last().copied().unwrap_or(1.0).max(1.0);
    let n = ms.len().max(2) as f32 - 1.0;
    let points: Vec<egui::Pos2> = ms
        .iter()
        .enumerate()
        .map(|(i, t)| {
            egui::pos2(
                rect.left() + rect.width() * i as f32 / n,
                rect.bottom() - rect.height() * (*t / top) as f32,
            )
        })
        .collect();
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, Color32::from_gray(30));
    painter.add(egui::Shape::line(
        points,
        egui::Stroke::new(1.5, Color32::from_rgb(120, 200, 120)),
    ));
}
