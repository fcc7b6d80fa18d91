//! One pixel through the model's stages, every step kept: which triangles cover its centre (in
//! submission order, with the depth test each passes or fails), the winner's snapped window
//! vertices, the barycentric and perspective-correct weights, the interpolated attributes, and
//! the lighting equation term by term (`explain::terms`). What `litmus explain` prints. It runs
//! the model's own functions (vertex stage, clipping, `raster::setup`, the fragment stage) for
//! the triangles whose bounds hold the pixel, so its color is the rendered image's.

use glam::{Vec3, Vec4};

use super::terms::{Terms, explain};
use crate::cpu::clip::{self, ClipVertex};
use crate::cpu::fragment;
use crate::cpu::raster::{self, Arithmetic, RasterRules, Setup};
use crate::cpu::vertex;
use crate::model::lighting::{Environment, MaterialParams};
use crate::scene::{Prepared, Shading};

/// A triangle (after clipping) whose coverage holds the pixel centre.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Candidate {
    /// The object's index in the scene.
    pub object: usize,
    /// The triangle's index in its object's mesh (a mesh of several OBJ parts: in its part).
    pub(crate) triangle: usize,
    /// Which piece of the clipped triangle (0 unless the near or far plane cut it).
    pub(crate) piece: usize,
    pub(crate) front: bool,
    /// The triangle's depth at the pixel's centre.
    pub depth: f32,
    /// The depth test (LESS) against what the pixel held when this one came.
    pub(crate) passed: bool,
    pub(crate) held: f32,
}

/// The winning triangle in window space and the weights at the pixel centre.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Geometry {
    /// Window positions as the rasterizer snapped them (pixels, y down), depth, 1/w.
    pub vertices: [[f64; 4]; 3],
    pub(crate) subpixel_bits: u32,
    /// Barycentric weights of the pixel centre in window space (screen-linear).
    pub(crate) barycentric: [f64; 3],
    /// Perspective-correct weights: barycentric_i / w_i, normalized.
    pub(crate) perspective: [f64; 3],
    pub(crate) perspective_correct: bool,
}

/// How the winner's color came about, by shading mode.
#[derive(Clone, Debug, serde::Serialize)]
#[serde(tag = "shading", rename_all = "lowercase")]
pub enum Shade {
    /// Lit at the pixel: the interpolated position and normal (renormalized).
    Phong {
        /// The normal interpolated at the pixel, before renormalizing.
        interpolated_normal: [f32; 3],
        /// The lighting equation at the pixel.
        terms: Box<Terms>,
    },
    /// Lit at the vertices, colors interpolated: the corners' colors (the side shown) and the
    /// lighting at each corner of the triangle before clipping.
    Gouraud {
        /// The three corners' colors.
        vertex_colors: [[f32; 4]; 3],
        /// The lighting equation at each corner.
        corners: Vec<Terms>,
    },
    /// Lit once, at the provoking vertex with the face normal.
    Flat {
        /// The lighting equation at the provoking vertex.
        terms: Box<Terms>,
    },
    /// The diffuse color, no lighting.
    Unlit {
        /// The material's diffuse color.
        diffuse: [f32; 4],
    },
}

/// One pixel through the model's stages, every step kept (what `litmus explain` prints).
#[derive(Clone, Debug, serde::Serialize)]
pub struct PixelExplanation {
    pub(crate) x: u32,
    pub(crate) y: u32,
    /// The background color (what an uncovered pixel shows).
    pub background: [f32; 4],
    pub(crate) candidates: Vec<Candidate>,
    /// Index into `candidates` of the one whose color the pixel holds.
    pub(crate) winner: Option<usize>,
    pub(crate) geometry: Option<Geometry>,
    pub(crate) shade: Option<Shade>,
    /// The fragment's color as the fragment stage writes it (before UNORM conversion).
    pub(crate) color: [f32; 4],
    /// The 8-bit value in the image.
    pub rgba8: [u8; 4],
}

/// A candidate with what is needed to explain it if it wins.
struct Covering {
    c: Candidate,
    tri: [ClipVertex; 3],
    setup: Setup,
    draw: usize,
}

/// Walk every triangle of `prepared` through the vertex stage, clipping and setup with `rules`,
/// keeping those that cover pixel (x, y) (x from the left, y from the top).
fn coverings(prepared: &Prepared, rules: RasterRules, x: u32, y: u32) -> Vec<Covering> {
    let st = crate::cpu::Staging::new(prepared, false, rules, false);
    let (out, target) = (st.out, &st.target);
    let mut found = Vec::new();
    let mut clipped = Vec::new();
    for (di, draw) in prepared.draws.iter().enumerate() {
        let stage = st.stage(draw);
        for t in 0..draw.mesh.triangle_count() {
            let v = if out.shading == Shading::Flat {
                stage.flat_corners(t)
            } else {
                draw.mesh.corners(t).map(|c| stage.shade(&c, out))
            };
            clipped.clear();
            clip::clip_triangle(v, out.interp, out.n_attrs, &mut clipped);
            for (piece, tri) in clipped.iter().enumerate() {
                let Some(setup) = raster::setup(tri, draw.material, target) else {
                    continue;
                };
                if x < setup.min_x || x > setup.max_x || y < setup.min_y || y > setup.max_y {
                    continue;
                }
                if !setup.covers(x, y) {
                    continue;
                }
                found.push(Covering {
                    c: Candidate {
                        object: draw.object,
                        triangle: t,
                        piece,
                        front: setup.front,
                        depth: setup.depth_at(x, y),
                        passed: false,
                        held: 1.0,
                    },
                    tri: *tri,
                    setup,
                    draw: di,
                });
            }
        }
    }
    found
}

/// Snapped window vertices and the weights of the pixel centre, in the setup's vertex order.
fn geometry(
    tri: &[ClipVertex; 3],
    rules: RasterRules,
    width: u32,
    height: u32,
    x: u32,
    y: u32,
    perspective: bool,
) -> Geometry {
    let one = rules.one() as f64;
    let win = tri.map(|v| raster::to_window(&v, width, height));
    let snapped = win.map(|w| {
        [
            rules.snap(w.x) as f64 / one + 0.5,
            rules.snap(w.y) as f64 / one + 0.5,
            w.z as f64,
            w.oow as f64,
        ]
    });
    let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
    let area = |a: [f64; 4], b: [f64; 4], cx: f64, cy: f64| {
        (b[0] - a[0]) * (cy - a[1]) - (b[1] - a[1]) * (cx - a[0])
    };
    let total = area(snapped[0], snapped[1], snapped[2][0], snapped[2][1]);
    let bary = [
        area(snapped[1], snapped[2], px, py) / total,
        area(snapped[2], snapped[0], px, py) / total,
        area(snapped[0], snapped[1], px, py) / total,
    ];
    let weighted: Vec<f64> = (0..3).map(|i| bary[i] * snapped[i][3]).collect();
    let sum: f64 = weighted.iter().sum();
    Geometry {
        vertices: snapped,
        subpixel_bits: rules.subpixel_bits,
        barycentric: bary,
        perspective: [weighted[0] / sum, weighted[1] / sum, weighted[2] / sum],
        perspective_correct: perspective,
    }
}

/// The world position and normal of one corner as the vertex stage computes them.
fn corner_terms(
    prepared: &Prepared,
    draw: usize,
    triangle: usize,
    env: &Environment,
    m: &MaterialParams,
    front: bool,
    a: Arithmetic,
) -> Vec<Terms> {
    let d = &prepared.draws[draw];
    d.mesh
        .corners(triangle)
        .iter()
        .map(|c| {
            let p = vertex::world_position(d, c.position, a).truncate();
            let mut n = vertex::world_normal(d, Vec3::from(c.normal), a).normalize();
            if !front && env.two_sided {
                n = -n;
            }
            explain(env, m, p, n, env.view_vector(p))
        })
        .collect()
}

/// How the winner's mode came to its color.
fn shade_of(
    prepared: &Prepared,
    f: &Covering,
    env: &Environment,
    m: &MaterialParams,
    attrs: &[f32; clip::MAX_ATTRS],
    shading: Shading,
    a: Arithmetic,
) -> Shade {
    match shading {
        Shading::Phong => {
            let p = Vec3::new(attrs[0], attrs[1], attrs[2]);
            let raw = Vec3::new(attrs[3], attrs[4], attrs[5]);
            let mut n = raw.normalize();
            if env.two_sided && !f.setup.front {
                n = -n;
            }
            Shade::Phong {
                interpolated_normal: raw.to_array(),
                terms: Box::new(explain(env, m, p, n, env.view_vector(p))),
            }
        }
        Shading::Gouraud => {
            let k = if f.setup.front { 0 } else { 4 };
            Shade::Gouraud {
                vertex_colors: f
                    .tri
                    .map(|v| [v.attrs[k], v.attrs[k + 1], v.attrs[k + 2], v.attrs[k + 3]]),
                corners: corner_terms(prepared, f.draw, f.c.triangle, env, m, f.setup.front, a),
            }
        }
        Shading::Flat => {
            let d = &prepared.draws[f.draw];
            let first = d.mesh.corners(f.c.triangle)[0];
            let p = vertex::world_position(d, first.position, a).truncate();
            let mut n = vertex::world_normal(d, d.mesh.face_normal(f.c.triangle), a).normalize();
            if env.two_sided && !f.setup.front {
                n = -n;
            }
            Shade::Flat {
                terms: Box::new(explain(env, m, p, n, env.view_vector(p))),
            }
        }
        Shading::Unlit => Shade::Unlit {
            diffuse: m.diffuse.to_array(),
        },
    }
}

/// Explain pixel (x, y) of `prepared` as the model renders it with `rules`.
pub fn explain_pixel(prepared: &Prepared, rules: RasterRules, x: u32, y: u32) -> PixelExplanation {
    let s = &prepared.scene;
    let (width, height) = (s.image.width, s.image.height);
    let env = Environment::from_scene(s);
    let out = vertex::Outputs::new(s.lighting.shading, s.lighting.interpolation, false);
    let mut found = coverings(prepared, rules, x, y);
    // The depth test in submission order against a buffer cleared to 1.0.
    let mut held = 1.0f32;
    let mut winner = None;
    for (i, f) in found.iter_mut().enumerate() {
        f.c.held = held;
        f.c.passed = fragment::depth_test(f.c.depth, held);
        if f.c.passed {
            held = f.c.depth;
            winner = Some(i);
        }
    }
    let bg = Vec4::from(s.image.background);
    let (mut geometry_out, mut shade, mut color) = (None, None, bg);
    if let Some(w) = winner {
        let f = &found[w];
        let m = MaterialParams::from(&prepared.materials[f.setup.material]);
        let perspective = out.interp == clip::Interp::Perspective;
        let attrs = f.setup.attributes(x, y, perspective);
        color = fragment::shade_fragment(
            &attrs,
            &f.setup.flat,
            f.setup.front,
            f.c.depth,
            out,
            &env,
            &m,
        );
        geometry_out = Some(geometry(&f.tri, rules, width, height, x, y, perspective));
        shade = Some(shade_of(
            prepared,
            f,
            &env,
            &m,
            &attrs,
            out.shading,
            rules.arithmetic,
        ));
    }
    PixelExplanation {
        x,
        y,
        background: bg.to_array(),
        candidates: found.into_iter().map(|f| f.c).collect(),
        winner,
        geometry: geometry_out,
        shade,
        color: color.to_array(),
        rgba8: fragment::to_rgba8(color),
    }
}
