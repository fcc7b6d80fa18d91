//! The lecture's figures as labeled contact sheets, and an index.html that shows them with
//! captions: `litmus gallery --out DIR`. It renders through `backend::Session`, never a device
//! of its own.

use std::path::Path;

use font8x8::UnicodeFonts;

use crate::backend::{self, Backend, GpuOptions};
use crate::error::Result;
use crate::pixels::{Rgba8, write_atomic};
use crate::scene::write::{read_back, rounded};
use crate::scene::{
    self, Camera, Color, ImageDesc, Interpolation, Light, LightKind, Lighting, Material,
    MeshSource, Object, Prepared, Projection, Scene, Shading,
};
use glam::Vec3;

/// One cell's side lengths (pixels).
pub const CELL_W: u32 = 240;
/// A cell's height in pixels.
pub const CELL_H: u32 = 180;
const MARGIN: u32 = 8;
const LABEL_H: u32 = 22;
const TITLE_H: u32 = 30;

/// A figure: a title, a caption for the page, and cells (label, scene) in rows.
pub struct Sheet {
    /// The sheet's file name.
    pub file: &'static str,
    pub(crate) title: &'static str,
    /// The caption under it.
    pub caption: &'static str,
    pub(crate) columns: u32,
    /// (label, scene) of each cell, row by row.
    pub cells: Vec<(String, Scene)>,
}

impl Sheet {
    /// Top-left corner of cell i in the composed sheet.
    pub fn cell_origin(&self, i: usize) -> (u32, u32) {
        let (col, row) = (i as u32 % self.columns, i as u32 / self.columns);
        (
            MARGIN + col * (CELL_W + MARGIN),
            TITLE_H + row * (CELL_H + LABEL_H + MARGIN),
        )
    }

    /// The sheet's size in pixels.
    pub fn size(&self) -> (u32, u32) {
        let rows = (self.cells.len() as u32).div_ceil(self.columns);
        (
            MARGIN + self.columns * (CELL_W + MARGIN),
            TITLE_H + rows * (CELL_H + LABEL_H + MARGIN) + MARGIN,
        )
    }
}

/// RGB as the scene's RGBA.
fn rgb(r: f32, g: f32, b: f32) -> Color {
    [r, g, b, 1.0]
}

fn gray(v: f32) -> Color {
    rgb(v, v, v)
}

/// The figures' key light.
fn key_light() -> Light {
    Light {
        kind: LightKind::Directional,
        direction: Vec3::new(-0.5, -0.55, -0.67),
        ..Light::default()
    }
}

/// The figures' lighting: `shading`, and a dim global ambient light.
fn lit(shading: Shading) -> Lighting {
    Lighting {
        shading,
        global_ambient: gray(0.15),
        ..Lighting::default()
    }
}

/// A cell's scene: material `m` and the objects, lit and seen as given (the mistakes'
/// pictures are cells too).
pub(crate) fn scene(
    lighting: Lighting,
    lights: Vec<Light>,
    material: Material,
    objects: Vec<Object>,
    camera: Camera,
) -> Scene {
    Scene {
        image: ImageDesc {
            width: CELL_W,
            height: CELL_H,
            background: rgb(0.06, 0.06, 0.09),
        },
        camera,
        lighting,
        lights,
        materials: vec![("m".into(), material)],
        objects,
        ..Scene::default()
    }
}

fn object(mesh: MeshSource, material: &str) -> Object {
    Object {
        material: Some(material.into()),
        ..Object::new(mesh)
    }
}

fn sphere(stacks: u32, slices: u32) -> Object {
    object(MeshSource::Sphere { stacks, slices }, "m")
}

fn brass() -> Material {
    Material {
        ambient: rgb(0.33, 0.22, 0.03),
        diffuse: rgb(0.78, 0.57, 0.11),
        specular: rgb(0.99, 0.94, 0.81),
        shininess: 27.9,
        ..Material::default()
    }
}

fn camera(eye: [f32; 3]) -> Camera {
    Camera {
        eye: eye.into(),
        ..Camera::default()
    }
}

/// The usual camera.
fn front() -> Camera {
    camera([0.0, 0.4, 3.6])
}

/// The seed's figures, in the lecture's order.
pub fn sheets() -> Vec<Sheet> {
    vec![
        light_simulation(),
        shading_comparison(),
        shininess(),
        reflection_terms(),
        spot_and_directional(),
        gouraud_interpolation(),
        local_and_infinite_viewer(),
    ]
}

fn light_simulation() -> Sheet {
    let torus = Object {
        rotate: Vec3::new(55.0, 0.0, 0.0),
        ..object(
            MeshSource::Torus {
                rings: 48,
                sides: 24,
                minor_radius: 0.35,
            },
            "m",
        )
    };
    let cell = |shading| {
        scene(
            lit(shading),
            vec![key_light()],
            brass(),
            vec![torus.clone()],
            front(),
        )
    };
    Sheet {
        file: "1-light-simulation.png",
        title: "Why do we need light?",
        caption: "The same model without light simulation (unlit: the diffuse color) and with it (Phong shading, one directional light).",
        columns: 2,
        cells: vec![
            ("without light simulation".into(), cell(Shading::Unlit)),
            ("with light simulation".into(), cell(Shading::Phong)),
        ],
    }
}

fn shading_comparison() -> Sheet {
    // 80, 2,500 and 25,000 triangles (2 x slices x (stacks - 1)); the lecture's 81 is a quad count.
    let counts = [(5, 10, "80"), (26, 50, "2,500"), (101, 125, "25,000")];
    let mut cells = Vec::new();
    for (stacks, slices, label) in counts {
        for mode in [Shading::Flat, Shading::Gouraud, Shading::Phong] {
            cells.push((
                format!("{}, {label} triangles", mode.name()),
                scene(
                    lit(mode),
                    vec![key_light()],
                    brass(),
                    vec![sphere(stacks, slices)],
                    front(),
                ),
            ));
        }
    }
    Sheet {
        file: "2-shading-comparison.png",
        title: "Flat, Gouraud and Phong shading",
        caption: "Flat: one color per triangle; Gouraud: lit per vertex, colors interpolated; Phong: lit per pixel. Rows: 80, 2,500 and 25,000 triangles, as on the lecture's comparison slide.",
        columns: 3,
        cells,
    }
}

/// Figure 3's red plastic at shininess `s`.
fn shiny(s: f32) -> Material {
    Material {
        ambient: rgb(0.1, 0.05, 0.05),
        diffuse: rgb(0.6, 0.1, 0.1),
        specular: gray(1.0),
        shininess: s,
        ..Material::default()
    }
}

fn shininess() -> Sheet {
    Sheet {
        file: "3-shininess.png",
        title: "The shininess S sets the highlight's size",
        caption: "specular = max(h.n, 0)^S * I_s * C_s with S = 10, 20 and 50 (the lecture's d1, d2, d3).",
        columns: 3,
        cells: [10, 20, 50]
            .iter()
            .map(|&s| {
                (
                    format!("S = {s}"),
                    scene(
                        lit(Shading::Phong),
                        vec![key_light()],
                        shiny(s as f32),
                        vec![sphere(48, 96)],
                        front(),
                    ),
                )
            })
            .collect(),
    }
}

fn reflection_terms() -> Sheet {
    let term = |name: &str, m: Material, ambient: f32| {
        let lighting = Lighting {
            global_ambient: gray(ambient),
            ..lit(Shading::Phong)
        };
        let light = Light {
            ambient: gray(0.2),
            ..key_light()
        };
        (
            name.to_string(),
            scene(lighting, vec![light], m, vec![sphere(48, 96)], front()),
        )
    };
    let black = gray(0.0);
    let alone = Material {
        ambient: black,
        diffuse: black,
        ..Material::default()
    };
    let orange = rgb(0.8, 0.5, 0.2);
    let glow = rgb(0.1, 0.2, 0.35);
    Sheet {
        file: "4-reflection-terms.png",
        title: "Specular + Diffuse + Ambient + Emissive",
        caption: "Each reflection term alone, and their sum: the OpenGL standard lighting model.",
        columns: 5,
        cells: vec![
            term(
                "emissive",
                Material {
                    emission: glow,
                    ..alone
                },
                0.0,
            ),
            term(
                "ambient",
                Material {
                    ambient: orange,
                    ..alone
                },
                0.3,
            ),
            term(
                "diffuse",
                Material {
                    diffuse: orange,
                    ..alone
                },
                0.0,
            ),
            term(
                "specular",
                Material {
                    specular: gray(1.0),
                    shininess: 30.0,
                    ..alone
                },
                0.0,
            ),
            term(
                "sum",
                Material {
                    ambient: orange,
                    diffuse: orange,
                    specular: gray(1.0),
                    emission: glow,
                    shininess: 30.0,
                },
                0.3,
            ),
        ],
    }
}

fn spot_and_directional() -> Sheet {
    let floor = Object {
        translate: Vec3::new(0.0, -1.0, 0.0),
        scale: Vec3::splat(4.0),
        ..object(MeshSource::Plane { divisions: 32 }, "f")
    };
    let gray_floor = Material {
        diffuse: gray(0.6),
        specular: gray(0.3),
        shininess: 10.0,
        ..Material::default()
    };
    let spot = Light {
        kind: LightKind::Spot,
        position: Vec3::new(1.5, 3.0, 1.5),
        direction: Vec3::new(-0.4, -0.85, -0.35),
        cutoff: 25.0,
        exponent: 6.0,
        diffuse: rgb(1.0, 0.85, 0.6),
        ..Light::default()
    };
    let dir = Light {
        kind: LightKind::Directional,
        direction: Vec3::new(0.6, -0.5, -0.6),
        diffuse: rgb(0.35, 0.45, 0.6),
        specular: rgb(0.5, 0.5, 0.6),
        ..Light::default()
    };
    let cam = Camera {
        target: Vec3::new(0.0, -0.3, 0.0),
        ..camera([0.0, 1.8, 5.0])
    };
    let cell = |lights: Vec<Light>| {
        let mut s = scene(
            lit(Shading::Phong),
            lights,
            brass(),
            vec![sphere(48, 96), floor.clone()],
            cam,
        );
        s.materials.push(("f".into(), gray_floor));
        s
    };
    Sheet {
        file: "5-spot-and-directional.png",
        title: "A spotlight and a directional light",
        caption: "The lecture's specular example: an object lit by a spotlight (warm, from above right) and a directional light (cool, from the left), alone and together.",
        columns: 3,
        cells: vec![
            ("spotlight".into(), cell(vec![spot])),
            ("directional light".into(), cell(vec![dir])),
            ("both".into(), cell(vec![spot, dir])),
        ],
    }
}

fn gouraud_interpolation() -> Sheet {
    // A long floor in perspective under a near point light: screen-space interpolation of the
    // big triangles' vertex colors visibly skews.
    let coarse = Object {
        scale: Vec3::new(1.0, 1.0, 3.5),
        translate: Vec3::new(0.0, -0.6, -4.0),
        ..object(MeshSource::Plane { divisions: 1 }, "m")
    };
    let point = Light {
        kind: LightKind::Point,
        position: Vec3::new(0.6, -0.3, -1.0),
        attenuation: [0.05, 0.5, 0.5],
        ..Light::default()
    };
    let white = Material {
        ambient: gray(0.1),
        diffuse: gray(0.9),
        ..Material::default()
    };
    let low = Camera {
        target: Vec3::new(0.0, -0.6, -3.0),
        ..camera([0.0, 0.9, 2.2])
    };
    let cell = |interpolation| {
        let lighting = Lighting {
            interpolation,
            ..lit(Shading::Gouraud)
        };
        scene(lighting, vec![point], white, vec![coarse.clone()], low)
    };
    Sheet {
        file: "6-gouraud-interpolation.png",
        title: "Gouraud: perspective-correct or screen-space",
        caption: "The same Gouraud-shaded floor (four big triangles) with perspective-correct interpolation and with the lecture's scanline formulas, linear in screen space (interpolation = \"screen\").",
        columns: 2,
        cells: vec![
            (
                "perspective-correct".into(),
                cell(Interpolation::Perspective),
            ),
            ("screen-space".into(), cell(Interpolation::Screen)),
        ],
    }
}

fn local_and_infinite_viewer() -> Sheet {
    let wall = Object {
        rotate: Vec3::new(90.0, 0.0, 0.0),
        scale: Vec3::splat(2.2),
        ..object(MeshSource::Plane { divisions: 64 }, "m")
    };
    let glossy = Material {
        ambient: rgb(0.05, 0.05, 0.1),
        diffuse: rgb(0.2, 0.25, 0.5),
        specular: gray(0.8),
        shininess: 20.0,
        ..Material::default()
    };
    let head_on = Light {
        kind: LightKind::Directional,
        direction: Vec3::new(-0.643, 0.0, -0.766),
        ..Light::default()
    };
    let near = Camera {
        projection: Projection::Perspective { fov_y: 80.0 },
        ..camera([0.0, 0.0, 2.2])
    };
    let cell = |local_viewer| {
        let lighting = Lighting {
            local_viewer,
            ..lit(Shading::Phong)
        };
        scene(lighting, vec![head_on], glossy, vec![wall.clone()], near)
    };
    Sheet {
        file: "7-local-and-infinite-viewer.png",
        title: "Local and infinite viewer",
        caption: "A flat glossy wall: with a local viewer v points at the eye from every point and the highlight is a spot; with an infinite viewer v is constant, so the highlight spreads evenly (OpenGL's default, cheaper).",
        columns: 2,
        cells: vec![
            ("local viewer".into(), cell(true)),
            ("infinite viewer".into(), cell(false)),
        ],
    }
}

/// The shininess sweep as a clip beside figure 3: S from 1 to 128 and back in geometric steps (the
/// highlight shrinks by about the same amount each frame), one cell-sized APNG that loops.
pub const CLIP_FILE: &str = "3-shininess-sweep.apng";
/// Frames in the clip.
pub const CLIP_FRAMES: u32 = 48;
const CLIP_FPS: f64 = 16.0;

/// The shininess of clip frame `f`: 1 at frame 0, 128 at the middle frame.
pub fn clip_shininess(f: u32) -> f64 {
    let half = CLIP_FRAMES / 2;
    let step = if f <= half { f } else { CLIP_FRAMES - f };
    128f64.powf(f64::from(step) / f64::from(half))
}

/// Clip frame `f`'s scene: figure 3's sphere and material at `clip_shininess(f)` (to 3
/// decimals, as the frame's label is a rounding of it).
pub fn clip_scene(f: u32) -> Scene {
    scene(
        lit(Shading::Phong),
        vec![key_light()],
        shiny(rounded(clip_shininess(f), 3)),
        vec![sphere(48, 96)],
        front(),
    )
}

/// Draw `text` with the 8x8 font at `scale`, top-left at (x, y).
pub(crate) fn draw_text(img: &mut Rgba8, x: u32, y: u32, text: &str, scale: u32, color: [u8; 4]) {
    let mut cx = x;
    for ch in text.chars() {
        let glyph = font8x8::BASIC_FONTS
            .get(ch)
            .or_else(|| font8x8::LATIN_FONTS.get(ch))
            .unwrap_or([0; 8]);
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits & (1 << col) != 0 {
                    for dy in 0..scale {
                        for dx in 0..scale {
                            let (px, py) = (cx + col * scale + dx, y + row as u32 * scale + dy);
                            if px < img.width && py < img.height {
                                img.put(px, py, color);
                            }
                        }
                    }
                }
            }
        }
        cx += 8 * scale;
    }
}

/// Compose a sheet from rendered cells.
pub(crate) fn compose(sheet: &Sheet, cells: &[Rgba8]) -> Rgba8 {
    let (w, h) = sheet.size();
    let mut img = Rgba8::new(w, h);
    for p in img.pixels.chunks_mut(4) {
        p.copy_from_slice(&[250, 250, 248, 255]);
    }
    // Titles too long for the sheet at double size are drawn at single size.
    let scale = if sheet.title.len() as u32 * 16 + 2 * MARGIN <= w {
        2
    } else {
        1
    };
    draw_text(
        &mut img,
        MARGIN,
        if scale == 2 { 8 } else { 12 },
        sheet.title,
        scale,
        [20, 20, 20, 255],
    );
    for (i, (cell, (label, _))) in cells.iter().zip(&sheet.cells).enumerate() {
        let (x0, y0) = sheet.cell_origin(i);
        for y in 0..CELL_H.min(cell.height) {
            for x in 0..CELL_W.min(cell.width) {
                img.put(x0 + x, y0 + y, cell.get(x, y));
            }
        }
        draw_text(&mut img, x0, y0 + CELL_H + 7, label, 1, [40, 40, 40, 255]);
    }
    img
}

fn html(sheets: &[Sheet], backend: &str) -> String {
    let mut s = String::from(
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>litmus gallery</title>\n\
<style>body{font:15px system-ui,sans-serif;margin:2em;max-width:1300px;color:#222}figure{margin:0 0 2.5em 0}img{max-width:100%;border:1px solid #ddd}figcaption{margin-top:.4em}</style></head><body>\n",
    );
    s += &format!(
        "<h1>litmus gallery: the figures of <i>Light and Material</i></h1>\n<p>Rendered by {backend}. Every cell is an ordinary scene; <code>litmus gallery --out DIR</code> makes this page.</p>\n"
    );
    for sh in sheets {
        s += &format!(
            "<figure><img src=\"{}\" alt=\"{}\"><figcaption><b>{}</b> {}</figcaption></figure>\n",
            sh.file, sh.title, sh.title, sh.caption
        );
        if sh.file == "3-shininess.png" {
            s += &format!(
                "<figure><img src=\"{CLIP_FILE}\" alt=\"The shininess swept\"><figcaption><b>The shininess swept</b> S from 1 to 128 and back, {CLIP_FRAMES} frames in geometric steps (an animated PNG, lossless).</figcaption></figure>\n"
            );
        }
    }
    s += "</body></html>\n";
    s
}

/// Render every sheet into `out` on the GPU (or the CPU model), with index.html.
pub fn make(out: &Path, backend: Backend, opts: &GpuOptions) -> Result<Vec<(String, u32, u32)>> {
    std::fs::create_dir_all(out).map_err(|e| {
        crate::error::Error::input(format!("--out {}: cannot create: {e}", out.display()))
    })?;
    let sheets = sheets();
    backend::run(backend, opts, |session| {
        let source = match session.context() {
            Some(c) => format!("the Vulkan device {}", c.device_name()),
            None => "the CPU reference model".to_string(),
        };
        let mut written = Vec::new();
        for sh in &sheets {
            let mut cells = Vec::new();
            for (label, cell) in &sh.cells {
                let s = read_back(cell, label, ".".into())?;
                let p: Prepared = scene::prepare(&s)?;
                cells.push(session.render(&p)?.image);
            }
            let img = compose(sh, &cells);
            img.write_png(&out.join(sh.file))?;
            written.push((sh.file.to_string(), img.width, img.height));
        }
        clip(session, &out.join(CLIP_FILE))?;
        written.push((CLIP_FILE.to_string(), CELL_W, CELL_H));
        write_atomic(&out.join("index.html"), html(&sheets, &source).as_bytes())?;
        Ok(written)
    })
}

/// Render the shininess clip, each frame labeled with its S, into an APNG at `path` (written
/// under a temporary name and renamed, as every video).
fn clip(session: &mut backend::Session, path: &Path) -> Result<()> {
    use crate::dump::video::{Video, VideoDesc, VideoFormat};
    let mut video = Video::create(VideoDesc {
        path: path.to_path_buf(),
        format: VideoFormat::Apng,
        width: CELL_W,
        height: CELL_H,
        fps: CLIP_FPS,
        frames: u64::from(CLIP_FRAMES),
    })?;
    for f in 0..CLIP_FRAMES {
        let s = read_back(&clip_scene(f), CLIP_FILE, ".".into())?;
        let mut img = session.render(&scene::prepare(&s)?)?.image;
        let label = format!("S = {:.1}", clip_shininess(f));
        draw_text(&mut img, 6, 6, &label, 1, [235, 235, 235, 255]);
        video.frame(&img.pixels)?;
    }
    video.finish()?;
    Ok(())
}
