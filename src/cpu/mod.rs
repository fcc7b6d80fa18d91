//! The CPU reference model: the whole pipeline of the lecture's "Rendering: from model to pixel"
//! in Rust, stage by stage, with the same lighting model as the shaders. It must not depend on
//! Vulkan or any device: it is what a device is judged against.
//!
//! vertex (vertex.rs) -> primitive assembly and clipping (clip.rs) -> rasterization with the
//! fill rule (raster.rs) -> fragment shading and depth test (fragment.rs, here) -> frame buffer.
//!
//! Rasterization runs on every core: triangles are set up in parallel, binned into 64x64 tiles
//! in submission order, and the tiles are shaded in parallel. Each tile owns its pixels and draws
//! its triangles in order, so the image is the same for any thread count.
//!
//! This file owns the vertex stage, primitive assembly and the entry points (render, with depth,
//! with counters, HDR); `tiles.rs` the binning and the tiles' shading, `spec.rs` the reference
//! for any conformant driver.

pub mod clip;
pub(crate) mod fragment;
pub mod raster;
pub(crate) mod spans;
mod spec;
mod tiles;
pub(crate) mod vertex;

use spec::*;
pub(crate) use spec::{SPEC_SLACK, SpecReference, render_spec, render_spec_with_slack};
use tiles::*;

use rayon::prelude::*;

use crate::model::lighting::{Environment, MaterialParams};
use crate::pixels::Rgba8;
use crate::scene::{Prepared, Shading};
use clip::{ClipVertex, Interp};
pub(crate) use raster::{Arithmetic, RasterRules};
use raster::{Setup, Target};
use vertex::Outputs;

/// Tile side in pixels.
pub(crate) const TILE: u32 = 64;
/// Triangles per unit of parallel vertex work.
const CHUNK: usize = 512;

/// What the model's pipeline did in one frame: the counters a GPU's pipeline statistics report,
/// with the same definitions where they exist, and the number of lighting evaluations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Stats {
    /// Vertices run through the vertex stage.
    pub vertex_invocations: u64,
    /// Triangles that reached clipping.
    pub clipping_invocations: u64,
    /// Triangles clipping emitted (clipped polygons count as their fans).
    pub clipping_primitives: u64,
    /// Pixel centres covered by a triangle, before the depth test.
    pub fragments_covered: u64,
    /// Fragments that passed the depth test and were shaded.
    pub fragments_shaded: u64,
    /// Fragment shader invocations as lavapipe counts them: 16 for every 4x4 pixel block (aligned
    /// to the framebuffer) in which a triangle covers at least one pixel centre, since llvmpipe
    /// shades whole blocks under a coverage mask.
    pub fragment_invocations_4x4: u64,
    /// Calls of the lighting equation (per vertex for flat and Gouraud, per fragment for Phong).
    pub lighting_evaluations: u64,
}

impl Stats {
    pub(crate) fn add(&mut self, o: &Stats) {
        self.vertex_invocations += o.vertex_invocations;
        self.clipping_invocations += o.clipping_invocations;
        self.clipping_primitives += o.clipping_primitives;
        self.fragments_covered += o.fragments_covered;
        self.fragments_shaded += o.fragments_shaded;
        self.fragment_invocations_4x4 += o.fragment_invocations_4x4;
        self.lighting_evaluations += o.lighting_evaluations;
    }
}

/// Everything the stages after setup need for one frame.
struct Frame {
    setups: Vec<Setup>,
    stats: Stats,
    env: Environment,
    pub(crate) out: Outputs,
    materials: Vec<MaterialParams>,
    perspective: bool,
    width: u32,
    height: u32,
}

/// Vertex stage, clipping and triangle setup, in parallel chunks, kept in submission order.
/// `spec`: the spec profile, which keeps triangles of zero snapped area for their edge bands.
fn assemble(prepared: &Prepared, hdr: bool, rules: RasterRules, spec: bool) -> Frame {
    let st = Staging::new(prepared, hdr, rules, spec);
    let mut setups: Vec<Setup> = Vec::new();
    let mut stats = Stats::default();
    for draw in &prepared.draws {
        for (c, counts) in st.stage(draw).setups(&st.target) {
            setups.extend(c);
            stats.add(&counts);
        }
    }
    Frame {
        setups,
        stats,
        perspective: st.out.interp == Interp::Perspective,
        width: st.target.width,
        height: st.target.height,
        env: st.env,
        out: st.out,
        materials: st.materials,
    }
}

/// What every draw of a frame goes through the vertex stage and setup with, made once a frame
/// (for the frame, and for `explain`'s walk of one pixel).
pub(crate) struct Staging {
    env: Environment,
    /// The shader's `projection * view`, as the device computes it (vertex::mat4_mat4).
    view_projection: glam::Mat4,
    pub(crate) out: Outputs,
    materials: Vec<MaterialParams>,
    pub(crate) target: Target,
}

impl Staging {
    pub(crate) fn new(prepared: &Prepared, hdr: bool, rules: RasterRules, spec: bool) -> Staging {
        let s = &prepared.scene;
        let (width, height) = (s.image.width, s.image.height);
        let out = Outputs::new(s.lighting.shading, s.lighting.interpolation, hdr);
        Staging {
            env: Environment::from_scene(s),
            view_projection: vertex::mat4_mat4(
                &s.camera.projection(width as f32 / height as f32),
                &s.camera.view(),
                rules.arithmetic,
            ),
            out,
            materials: prepared
                .materials
                .iter()
                .map(MaterialParams::from)
                .collect(),
            target: Target::of(out, width, height, rules, spec),
        }
    }

    /// The vertex stage of one draw.
    pub(crate) fn stage<'a>(&'a self, draw: &'a crate::scene::Draw) -> VertexStage<'a> {
        VertexStage {
            draw,
            material: &self.materials[draw.material],
            view_projection: self.view_projection,
            env: &self.env,
            out: self.out,
            arithmetic: self.target.rules.arithmetic,
        }
    }
}

impl raster::Target {
    /// What a frame's triangles are set up for, by its outputs and rules (`spec`: keep
    /// zero-area triangles for their edge bands).
    fn of(out: Outputs, width: u32, height: u32, rules: RasterRules, spec: bool) -> Target {
        Target {
            // Flat reads the provoking vertex's values (Setup::flat), no interpolated ones.
            n_attrs: if out.interp == Interp::Flat {
                0
            } else {
                out.n_attrs
            },
            perspective: out.interp == Interp::Perspective,
            width,
            height,
            rules,
            keep_zero_area: spec,
            two_colors: out.shading == Shading::Gouraud,
        }
    }
}

/// One draw's way through the vertex stage, clipping and setup.
pub(crate) struct VertexStage<'a> {
    draw: &'a crate::scene::Draw,
    material: &'a MaterialParams,
    view_projection: glam::Mat4,
    env: &'a Environment,
    pub(crate) out: Outputs,
    arithmetic: Arithmetic,
}

impl VertexStage<'_> {
    pub(crate) fn shade(&self, v: &crate::scene::Vertex, out: Outputs) -> ClipVertex {
        let (d, vp, env, m) = (self.draw, &self.view_projection, self.env, self.material);
        vertex::shade_vertex(v, d, vp, env, m, out, self.arithmetic)
    }

    /// The draw's triangles set up for `target`, in chunks in submission order, with counts.
    /// Smooth modes shade each vertex once, as an indexed draw lets a GPU do; flat lights each
    /// triangle's provoking corner with the face normal.
    fn setups(&self, target: &raster::Target) -> Vec<(Vec<Setup>, Stats)> {
        let (mesh, out) = (&self.draw.mesh, self.out);
        let sides = 1 + self.env.two_sided as u64;
        let flat = out.shading == Shading::Flat;
        let mut first = Stats::default();
        let shaded: Vec<ClipVertex> = if flat {
            Vec::new()
        } else {
            first.vertex_invocations = mesh.vertices.len() as u64;
            if out.shading == Shading::Gouraud {
                first.lighting_evaluations = mesh.vertices.len() as u64 * sides;
            }
            let shade = |v: &crate::scene::Vertex| self.shade(v, out);
            mesh.vertices
                .par_iter()
                .with_min_len(CHUNK)
                .map(shade)
                .collect()
        };
        let n = mesh.triangle_count();
        let mut chunks: Vec<(Vec<Setup>, Stats)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut result = Vec::with_capacity(CHUNK);
                let mut st = Stats::default();
                let mut clipped = Vec::new();
                for t in c * CHUNK..n.min((c + 1) * CHUNK) {
                    let v = if flat {
                        st.vertex_invocations += 3;
                        st.lighting_evaluations += sides;
                        self.flat_corners(t)
                    } else {
                        mesh.triangles[t].map(|i| shaded[i as usize])
                    };
                    self.set_up(v, target, &mut clipped, &mut result, &mut st);
                }
                (result, st)
            })
            .collect();
        match chunks.first_mut() {
            Some((_, st)) => st.add(&first),
            None => chunks.push((Vec::new(), first)),
        }
        chunks
    }

    /// Triangle `t` for flat shading: only the provoking corner's color is kept, so it alone is
    /// lit (a GPU lights all three, not knowing), with the face normal; the others are placed.
    pub(crate) fn flat_corners(&self, t: usize) -> [ClipVertex; 3] {
        let mesh = &self.draw.mesh;
        let c = mesh.corners(t);
        let first = crate::scene::Vertex {
            normal: mesh.face_normal(t).to_array(),
            ..c[0]
        };
        let unlit = Outputs {
            shading: Shading::Unlit,
            ..self.out
        };
        [
            self.shade(&first, self.out),
            self.shade(&c[1], unlit),
            self.shade(&c[2], unlit),
        ]
    }

    /// Clip one shaded triangle and set up what remains (SwiftShader: its own polygon setup).
    /// `clipped` is scratch space, reused from triangle to triangle.
    fn set_up(
        &self,
        v: [ClipVertex; 3],
        target: &raster::Target,
        clipped: &mut Vec<[ClipVertex; 3]>,
        result: &mut Vec<Setup>,
        st: &mut Stats,
    ) {
        let material = self.draw.material;
        st.clipping_invocations += 1;
        if target.rules.arithmetic == Arithmetic::SwiftShader {
            if let Some((setup, fan)) = spans::setup(&v, material, target) {
                st.clipping_primitives += fan as u64;
                result.push(setup);
            }
            return;
        }
        clipped.clear();
        st.clipping_primitives +=
            clip::clip_triangle(v, self.out.interp, self.out.n_attrs, clipped) as u64;
        for t in clipped.iter() {
            result.extend(raster::setup(t, material, target));
        }
    }
}

/// How many triangles cover each pixel centre (row-major), before any depth test: for checking
/// the fill rule (a closed mesh covers each interior pixel exactly once).
pub fn coverage_counts(prepared: &Prepared) -> Vec<u32> {
    let f = assemble(prepared, false, RasterRules::LAVAPIPE, false);
    let mut counts = vec![0u32; (f.width * f.height) as usize];
    for t in &f.setups {
        for py in t.min_y..=t.max_y {
            for px in t.min_x..=t.max_x {
                if t.covers(px, py) {
                    counts[(py * f.width + px) as usize] += 1;
                }
            }
        }
    }
    counts
}

/// Render a prepared scene on the CPU.
pub fn render(prepared: &Prepared) -> Rgba8 {
    render_with_depth(prepared).0
}

/// Render, and return the depth buffer too (window-space depth per pixel, rows top to bottom).
pub(crate) fn render_with_depth(prepared: &Prepared) -> (Rgba8, Vec<f32>) {
    let (image, depth, _) = render_with_stats(prepared);
    (image, depth)
}

/// Render, with the depth buffer and the pipeline's counters.
pub(crate) fn render_with_stats(prepared: &Prepared) -> (Rgba8, Vec<f32>, Stats) {
    render_with_rules(prepared, RasterRules::LAVAPIPE)
}

/// Render following another driver's rasterization rules: the image, depth and counters.
pub fn render_with_rules(prepared: &Prepared, rules: RasterRules) -> (Rgba8, Vec<f32>, Stats) {
    let l = render_linear(prepared, false, rules, None);
    (l.rgba, l.depth, l.stats)
}

fn to_image(prepared: &Prepared, color: &[glam::Vec4]) -> Rgba8 {
    let (w, h) = (prepared.scene.image.width, prepared.scene.image.height);
    let mut image = Rgba8::new(w, h);
    let row = 4 * w as usize;
    image
        .pixels
        .par_chunks_mut(row)
        .zip(color.par_chunks(w as usize))
        .for_each(|(out, colors)| {
            for (px, c) in out.chunks_exact_mut(4).zip(colors) {
                px.copy_from_slice(&fragment::to_rgba8(*c));
            }
        });
    image
}

/// Render with the lighting left unclamped (HDR): linear RGBA per pixel, and depth.
pub fn render_hdr(prepared: &Prepared) -> (Vec<f32>, Vec<f32>, Stats) {
    let l = render_linear(prepared, true, RasterRules::LAVAPIPE, None);
    (
        l.color.iter().flat_map(|c| c.to_array()).collect(),
        l.depth,
        l.stats,
    )
}
