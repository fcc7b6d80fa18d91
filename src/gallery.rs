//! The lecture's figures as labeled contact sheets, and an index.html that shows them with
//! captions: `litmus gallery --out DIR`. It renders through `backend::Session`, never a device
//! of its own.

use std::path::Path;

use font8x8::UnicodeFonts;

use crate::backend::{self, Backend, GpuOptions};
use crate::error::Result;
use crate::pixels::{Rgba8, write_atomic};
use crate::scene::{self, Prepared};

/// One cell's side lengths (pixels).
pub const CELL_W: u32 = 240;
pub const CELL_H: u32 = 180;
const MARGIN: u32 = 8;
const LABEL_H: u32 = 22;
const TITLE_H: u32 = 30;

/// A figure: a title, a caption for the page, and cells (label, scene) in rows.
pub struct Sheet {
    pub file: &'static str,
    pub title: &'static str,
    pub caption: &'static str,
    pub columns: u32,
    pub cells: Vec<(String, String)>,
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

    pub fn size(&self) -> (u32, u32) {
        let rows = (self.cells.len() as u32).div_ceil(self.columns);
        (
            MARGIN + self.columns * (CELL_W + MARGIN),
            TITLE_H + rows * (CELL_H + LABEL_H + MARGIN) + MARGIN,
        )
    }
}

const LIGHTS: &str = "[[light]]\ntype = \"directional\"\ndirection = [-0.5, -0.55, -0.67]\n";

fn scene(lighting: &str, lights: &str, material: &str, objects: &str, camera: &str) -> String {
    format!(
        "[image]\nwidth = {CELL_W}\nheight = {CELL_H}\nbackground = [0.06, 0.06, 0.09]\n{camera}\n[lighting]\nglobal_ambient = [0.15, 0.15, 0.15]\n{lighting}\n{lights}\n{material}\n{objects}"
    )
}

fn sphere(stacks: u32, slices: u32) -> String {
    format!(
        "[[object]]\nmesh = {{ sphere = {{ stacks = {stacks}, slices = {slices} }} }}\nmaterial = \"m\"\n"
    )
}

const BRASS: &str = "[material.m]\nambient = [0.33, 0.22, 0.03]\ndiffuse = [0.78, 0.57, 0.11]\nspecular = [0.99, 0.94, 0.81]\nshininess = 27.9\n";
const CAMERA: &str = "[camera]\neye = [0.0, 0.4, 3.6]\n";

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
    let torus = "[[object]]\nmesh = { torus = { rings = 48, sides = 24, minor_radius = 0.35 } }\nmaterial = \"m\"\nrotate = [55, 0, 0]\n";
    Sheet {
        file: "1-light-simulation.png",
        title: "Why do we need light?",
        caption: "The same model without light simulation (unlit: the diffuse color) and with it (Phong shading, one directional light).",
        columns: 2,
        cells: vec![
            (
                "without light simulation".into(),
                scene("shading = \"unlit\"", LIGHTS, BRASS, torus, CAMERA),
            ),
            (
                "with light simulation".into(),
                scene("shading = \"phong\"", LIGHTS, BRASS, torus, CAMERA),
            ),
        ],
    }
}

fn shading_comparison() -> Sheet {
    // 80, 2,500 and 25,000 triangles (2 x slices x (stacks - 1)); the lecture's 81 is a quad count.
    let counts = [(5, 10, "80"), (26, 50, "2,500"), (101, 125, "25,000")];
    let mut cells = Vec::new();
    for (stacks, slices, label) in counts {
        for mode in ["flat", "gouraud", "phong"] {
            cells.push((
                format!("{mode}, {label} triangles"),
                scene(
                    &format!("shading = \"{mode}\""),
                    LIGHTS,
                    BRASS,
                    &sphere(stacks, slices),
                    CAMERA,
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

fn shininess() -> Sheet {
    let shiny = |s: u32| {
        format!(
            "[material.m]\nambient = [0.1, 0.05, 0.05]\ndiffuse = [0.6, 0.1, 0.1]\nspecular = [1.0, 1.0, 1.0]\nshininess = {s}.0\n"
        )
    };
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
                        "shading = \"phong\"",
                        LIGHTS,
                        &shiny(s),
                        &sphere(48, 96),
                        CAMERA,
                    ),
                )
            })
            .collect(),
    }
}

fn reflection_terms() -> Sheet {
    let term = |name: &str, m: &str, ambient: &str| {
        (
            name.to_string(),
            scene(
                &format!("shading = \"phong\"\nglobal_ambient = {ambient}"),
                &format!("{LIGHTS}ambient = [0.2, 0.2, 0.2]\n"),
                m,
                &sphere(48, 96),
                CAMERA,
            )
            .replace("global_ambient = [0.15, 0.15, 0.15]\n", ""),
        )
    };
    Sheet {
        file: "4-reflection-terms.png",
        title: "Specular + Diffuse + Ambient + Emissive",
        caption: "Each reflection term alone, and their sum: the OpenGL standard lighting model.",
        columns: 5,
        cells: vec![
            term(
                "emissive",
                "[material.m]\nambient = [0, 0, 0]\ndiffuse = [0, 0, 0]\nemission = [0.1, 0.2, 0.35]\n",
                "[0, 0, 0]",
            ),
            term(
                "ambient",
                "[material.m]\nambient = [0.8, 0.5, 0.2]\ndiffuse = [0, 0, 0]\n",
                "[0.3, 0.3, 0.3]",
            ),
            term(
                "diffuse",
                "[material.m]\nambient = [0, 0, 0]\ndiffuse = [0.8, 0.5, 0.2]\n",
                "[0, 0, 0]",
            ),
            term(
                "specular",
                "[material.m]\nambient = [0, 0, 0]\ndiffuse = [0, 0, 0]\nspecular = [1, 1, 1]\nshininess = 30\n",
                "[0, 0, 0]",
            ),
            term(
                "sum",
                "[material.m]\nambient = [0.8, 0.5, 0.2]\ndiffuse = [0.8, 0.5, 0.2]\nspecular = [1, 1, 1]\nemission = [0.1, 0.2, 0.35]\nshininess = 30\n",
                "[0.3, 0.3, 0.3]",
            ),
        ],
    }
}

fn spot_and_directional() -> Sheet {
    let floor = "[[object]]\nmesh = { plane = { divisions = 32 } }\nmaterial = \"f\"\ntranslate = [0, -1, 0]\nscale = 4\n[material.f]\ndiffuse = [0.6, 0.6, 0.6]\nspecular = [0.3, 0.3, 0.3]\nshininess = 10\n";
    let spot = "[[light]]\ntype = \"spot\"\nposition = [1.5, 3.0, 1.5]\ndirection = [-0.4, -0.85, -0.35]\ncutoff = 25.0\nexponent = 6.0\ndiffuse = [1.0, 0.85, 0.6]\n";
    let dir = "[[light]]\ntype = \"directional\"\ndirection = [0.6, -0.5, -0.6]\ndiffuse = [0.35, 0.45, 0.6]\nspecular = [0.5, 0.5, 0.6]\n";
    let objects = format!("{}{floor}", sphere(48, 96));
    let cam = "[camera]\neye = [0.0, 1.8, 5.0]\ntarget = [0.0, -0.3, 0.0]\n";
    Sheet {
        file: "5-spot-and-directional.png",
        title: "A spotlight and a directional light",
        caption: "The lecture's specular example: an object lit by a spotlight (warm, from above right) and a directional light (cool, from the left), alone and together.",
        columns: 3,
        cells: vec![
            (
                "spotlight".into(),
                scene("shading = \"phong\"", spot, BRASS, &objects, cam),
            ),
            (
                "directional light".into(),
                scene("shading = \"phong\"", dir, BRASS, &objects, cam),
            ),
            (
                "both".into(),
                scene(
                    "shading = \"phong\"",
                    &format!("{spot}{dir}"),
                    BRASS,
                    &objects,
                    cam,
                ),
            ),
        ],
    }
}

fn gouraud_interpolation() -> Sheet {
    // A long floor in perspective under a near point light: screen-space interpolation of the
    // big triangles' vertex colors visibly skews.
    let coarse = "[[object]]\nmesh = { plane = { divisions = 1 } }\nmaterial = \"m\"\nscale = [1.0, 1.0, 3.5]\ntranslate = [0, -0.6, -4.0]\n";
    let point = "[[light]]\ntype = \"point\"\nposition = [0.6, -0.3, -1.0]\nattenuation = [0.05, 0.5, 0.5]\n";
    let white = "[material.m]\nambient = [0.1, 0.1, 0.1]\ndiffuse = [0.9, 0.9, 0.9]\n";
    let low = "[camera]\neye = [0.0, 0.9, 2.2]\ntarget = [0.0, -0.6, -3.0]\n";
    Sheet {
        file: "6-gouraud-interpolation.png",
        title: "Gouraud: perspective-correct or screen-space",
        caption: "The same Gouraud-shaded floor (four big triangles) with perspective-correct interpolation and with the lecture's scanline formulas, linear in screen space (interpolation = \"screen\").",
        columns: 2,
        cells: vec![
            (
                "perspective-correct".into(),
                scene(
                    "shading = \"gouraud\"\ninterpolation = \"perspective\"",
                    point,
                    white,
                    coarse,
                    low,
                ),
            ),
            (
                "screen-space".into(),
                scene(
                    "shading = \"gouraud\"\ninterpolation = \"screen\"",
                    point,
                    white,
                    coarse,
                    low,
                ),
            ),
        ],
    }
}

fn local_and_infinite_viewer() -> Sheet {
    let wall = "[[object]]\nmesh = { plane = { divisions = 64 } }\nmaterial = \"m\"\nrotate = [90, 0, 0]\nscale = 2.2\n";
    let glossy = "[material.m]\nambient = [0.05, 0.05, 0.1]\ndiffuse = [0.2, 0.25, 0.5]\nspecular = [0.8, 0.8, 0.8]\nshininess = 20\n";
    let head_on = "[[light]]\ntype = \"directional\"\ndirection = [-0.643, 0.0, -0.766]\n";
    let near = "[camera]\neye = [0.0, 0.0, 2.2]\nfov_y = 80\n";
    Sheet {
        file: "7-local-and-infinite-viewer.png",
        title: "Local and infinite viewer",
        caption: "A flat glossy wall: with a local viewer v points at the eye from every point and the highlight is a spot; with an infinite viewer v is constant, so the highlight spreads evenly (OpenGL's default, cheaper).",
        columns: 2,
        cells: vec![
            (
                "local viewer".into(),
                scene(
                    "shading = \"phong\"\nlocal_viewer = true",
                    head_on,
                    glossy,
                    wall,
                    near,
                ),
            ),
            (
                "infinite viewer".into(),
                scene(
                    "shading = \"phong\"\nlocal_viewer = false",
                    head_on,
                    glossy,
                    wall,
                    near,
                ),
            ),
        ],
    }
}

/// The shininess sweep as a clip beside figure 3: S from 1 to 128 and back in geometric steps (the
/// highlight shrinks by about the same amount each frame), one cell-sized APNG that loops.
pub const CLIP_FILE: &str = "3-shininess-sweep.apng";
pub const CLIP_FRAMES: u32 = 48;
const CLIP_FPS: f64 = 16.0;

/// The shininess of clip frame `f`: 1 at frame 0, 128 at the middle frame.
pub fn clip_shininess(f: u32) -> f64 {
    let half = CLIP_FRAMES / 2;
    let step = if f <= half { f } else { CLIP_FRAMES - f };
    128f64.powf(f64::from(step) / f64::from(half))
}

/// Clip frame `f`'s scene: figure 3's sphere and material at `clip_shininess(f)`.
pub fn clip_scene(f: u32) -> String {
    let material = format!(
        "[material.m]\nambient = [0.1, 0.05, 0.05]\ndiffuse = [0.6, 0.1, 0.1]\nspecular = [1.0, 1.0, 1.0]\nshininess = {:.3}\n",
        clip_shininess(f)
    );
    scene(
        "shading = \"phong\"",
        LIGHTS,
        &material,
        &sphere(48, 96),
        CAMERA,
    )
}

/// Draw `text` with the 8x8 font at `scale`, top-left at (x, y).
pub fn draw_text(img: &mut Rgba8, x: u32, y: u32, text: &str, scale: u32, color: [u8; 4]) {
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
pub fn compose(sheet: &Sheet, cells: &[Rgba8]) -> Rgba8 {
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
    std::fs::create_dir_all(out)
        .map_err(|e| crate::Error::input(format!("--out {}: cannot create: {e}", out.display())))?;
    let sheets = sheets();
    backend::run(backend, opts, |session| {
        let source = match session.context() {
            Some(c) => format!("the Vulkan device {}", c.device_name()),
            None => "the CPU reference model".to_string(),
        };
        let mut written = Vec::new();
        for sh in &sheets {
            let mut cells = Vec::new();
            for (label, text) in &sh.cells {
                let s = scene::format::parse_str(text, label, ".".into())?;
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
        let text = clip_scene(f);
        let s = scene::format::parse_str(&text, CLIP_FILE, ".".into())?;
        let mut img = session.render(&scene::prepare(&s)?)?.image;
        let label = format!("S = {:.1}", clip_shininess(f));
        draw_text(&mut img, 6, 6, &label, 1, [235, 235, 235, 255]);
        video.frame(&img.pixels)?;
    }
    video.finish()?;
    Ok(())
}
