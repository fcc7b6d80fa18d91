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

pub mod clip;
pub mod explain;
pub mod explain_text;
pub mod fragment;
pub mod raster;
pub mod spans;
pub mod vertex;

use rayon::prelude::*;

use crate::model::lighting::{Environment, MaterialParams};
use crate::pixels::Rgba8;
use crate::scene::{Prepared, Shading};
use clip::{ClipVertex, Interp};
pub use raster::{Arithmetic, RasterRules};
use raster::{Setup, Target};
use vertex::Outputs;

/// Tile side in pixels.
pub const TILE: u32 = 64;
/// Triangles per unit of parallel vertex work.
const CHUNK: usize = 512;

/// What the model's pipeline did in one frame: the counters a GPU's pipeline statistics report,
/// with the same definitions where they exist, and the number of lighting evaluations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Stats {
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
    pub fn add(&mut self, o: &Stats) {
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
    out: Outputs,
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
struct Staging {
    env: Environment,
    view_projection: glam::Mat4,
    out: Outputs,
    materials: Vec<MaterialParams>,
    target: Target,
}

impl Staging {
    fn new(prepared: &Prepared, hdr: bool, rules: RasterRules, spec: bool) -> Staging {
        let s = &prepared.scene;
        let (width, height) = (s.image.width, s.image.height);
        let out = Outputs::new(s.lighting.shading, s.lighting.interpolation, hdr);
        Staging {
            env: Environment::from_scene(s),
            view_projection: s.camera.projection(width as f32 / height as f32) * s.camera.view(),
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
    fn stage<'a>(&'a self, draw: &'a crate::scene::Draw) -> VertexStage<'a> {
        VertexStage {
            draw,
            material: &self.materials[draw.material],
            view_projection: self.view_projection,
            env: &self.env,
            out: self.out,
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
struct VertexStage<'a> {
    draw: &'a crate::scene::Draw,
    material: &'a MaterialParams,
    view_projection: glam::Mat4,
    env: &'a Environment,
    out: Outputs,
}

impl VertexStage<'_> {
    fn shade(&self, v: &crate::scene::Vertex, out: Outputs) -> ClipVertex {
        let (d, vp, env, m) = (self.draw, &self.view_projection, self.env, self.material);
        vertex::shade_vertex(v, d, vp, env, m, out)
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
    fn flat_corners(&self, t: usize) -> [ClipVertex; 3] {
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

/// Subpixel units the spec's freedom lets a vertex move: the device may snap to its grid by
/// another rounding (1 unit), and clip and transform with other float arithmetic (far below a
/// unit); 3 units is that with room to spare, measured against two drivers
/// (docs/conformance.md, "Verdicts for any driver").
pub const SPEC_SLACK: i64 = 3;

/// What every tile needs to draw itself.
struct TileCtx<'a> {
    setups: &'a [Setup],
    bins: &'a [Vec<u32>],
    materials: &'a [MaterialParams],
    env: &'a Environment,
    out: Outputs,
    perspective: bool,
    width: u32,
    height: u32,
    tiles_x: u32,
    background: glam::Vec4,
    /// Keep float colors (HDR, the spec profile's bounds); otherwise each fragment's color is
    /// converted to 8 bits as it is written, and tiles hold bytes.
    float: bool,
    /// The spec profile: how far the vertices may move; colors are bounded by sampling that
    /// far beside each centre, and near depth ties are open.
    spec: Option<Slack>,
}

impl TileCtx<'_> {
    /// The attributes the fragment stage reads of `t`: Phong all, Gouraud the color of the side
    /// it shows, flat (its provoking colors) and unlit none.
    #[inline(always)]
    fn needed(&self, t: &Setup) -> std::ops::Range<usize> {
        match self.out.shading {
            Shading::Phong => 0..self.out.n_attrs,
            Shading::Gouraud if t.front => 0..4,
            Shading::Gouraud => 4..8,
            Shading::Flat | Shading::Unlit => 0..0,
        }
    }
}

/// How far the spec lets a vertex move, in the two units the bounds use.
#[derive(Clone, Copy, Debug)]
struct Slack {
    /// Subpixel units (edge bands, in edge-function arithmetic).
    units: i64,
    /// Pixels (sampling beside a centre, depth slopes).
    pixels: f32,
}

/// One tile's pixels, depth and counters.
struct TileOut {
    x0: u32,
    y0: u32,
    /// Float colors (with `TileCtx::float`), else the 8-bit ones in `rgba`.
    color: Vec<glam::Vec4>,
    rgba: Vec<[u8; 4]>,
    depth: Vec<f32>,
    covered: u64,
    shaded: u64,
    blocks: u64,
    /// Spec profile only: per pixel the lowest and highest color of the winner, whether the
    /// pixel is open, and the range of the other primitives' colors there.
    lo: Vec<glam::Vec4>,
    hi: Vec<glam::Vec4>,
    open: Vec<bool>,
    olo: Vec<glam::Vec4>,
    ohi: Vec<glam::Vec4>,
}

/// Draw one tile with the CPU's FMA instructions when it has them. `mul_add` is exactly rounded
/// either way (hardware or libm), so the pixels are the same; only the speed differs.
fn shade_tile_dispatch(tc: &TileCtx, index: u32) -> TileOut {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU has FMA (checked just above).
            return unsafe { shade_tile_fma(tc, index) };
        }
    }
    shade_tile(tc, index)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
unsafe fn shade_tile_fma(tc: &TileCtx, index: u32) -> TileOut {
    shade_tile(tc, index)
}

/// Rasterize and shade every triangle binned to tile `index`, in submission order.
#[inline(always)]
fn shade_tile(tc: &TileCtx, index: u32) -> TileOut {
    let (tx, ty) = (index % tc.tiles_x, index / tc.tiles_x);
    let (x0, y0) = (tx * TILE, ty * TILE);
    let (w, h) = (TILE.min(tc.width - x0), TILE.min(tc.height - y0));
    let n = (w * h) as usize;
    let mut color = vec![tc.background; if tc.float { n } else { 0 }];
    let mut rgba = vec![fragment::to_rgba8(tc.background); if tc.float { 0 } else { n }];
    let mut depth = vec![1.0f32; n];
    // The spec profile needs to know which triangle won each pixel.
    let mut owner = vec![u32::MAX; if tc.spec.is_some() { n } else { 0 }];
    let (mut covered, mut shaded, mut blocks) = (0u64, 0u64, 0u64);
    for &i in &tc.bins[index as usize] {
        let t = &tc.setups[i as usize];
        let needed = tc.needed(t);
        // 4x4 blocks of this tile the triangle touches: a row of 16 bits per block row.
        let mut touched = [0u16; (TILE / 4) as usize];
        let m = &tc.materials[t.material];
        for py in t.min_y.max(y0)..=t.max_y.min(y0 + h - 1) {
            // The covered run of this row, clipped to the tile: no per-pixel coverage test.
            let (a, b) = t.row_span(py);
            let (a, b) = (a.max(x0), b.min(x0 + w));
            if a >= b {
                continue;
            }
            covered += (b - a) as u64;
            let (first, last) = ((a - x0) / 4, (b - 1 - x0) / 4);
            touched[((py - y0) / 4) as usize] |= ((2u32 << last) - (1u32 << first)) as u16;
            for px in a..b {
                let k = ((py - y0) * w + (px - x0)) as usize;
                let z = t.depth_at(px, py);
                if !fragment::depth_test(z, depth[k]) {
                    continue;
                }
                depth[k] = z;
                shaded += 1;
                let attrs = if needed.is_empty() {
                    [0.0; clip::MAX_ATTRS]
                } else {
                    t.attributes_in(px as f32, py as f32, tc.perspective, needed.clone())
                };
                let c = fragment::shade_fragment(&attrs, &t.flat, t.front, z, tc.out, tc.env, m);
                if tc.float {
                    color[k] = c;
                } else {
                    rgba[k] = fragment::to_rgba8(c);
                }
                if let Some(o) = owner.get_mut(k) {
                    *o = i;
                }
            }
        }
        blocks += touched.iter().map(|r| r.count_ones() as u64).sum::<u64>();
    }
    let mut out = TileOut {
        x0,
        y0,
        color,
        rgba,
        depth,
        covered,
        shaded,
        blocks,
        lo: Vec::new(),
        hi: Vec::new(),
        open: Vec::new(),
        olo: Vec::new(),
        ohi: Vec::new(),
    };
    if let Some(slack) = tc.spec {
        spec_pass(tc, index, slack, &owner, &mut out);
    }
    out
}

/// The spec profile's second pass over a tile, once the winners are known: each winner's color
/// range (sampled `shift` pixels beside the centre), and the open pixels (edge bands and
/// depth ties) with the range of every color a primitive there could give.
fn spec_pass(tc: &TileCtx, index: u32, slack: Slack, owner: &[u32], out: &mut TileOut) {
    let shift = slack.pixels;
    let (x0, y0) = (out.x0, out.y0);
    let (w, h) = (TILE.min(tc.width - x0), TILE.min(tc.height - y0));
    let n = (w * h) as usize;
    (out.lo, out.hi) = (out.color.clone(), out.color.clone());
    out.open = vec![false; n];
    (out.olo, out.ohi) = (
        vec![glam::Vec4::INFINITY; n],
        vec![glam::Vec4::NEG_INFINITY; n],
    );
    for &i in &tc.bins[index as usize] {
        let t = &tc.setups[i as usize];
        let m = &tc.materials[t.material];
        let (ya, yb) = (
            t.min_y.saturating_sub(1).max(y0),
            (t.max_y + 1).min(y0 + h - 1),
        );
        let (xa, xb) = (
            t.min_x.saturating_sub(1).max(x0),
            (t.max_x + 1).min(x0 + w - 1),
        );
        for py in ya..=yb {
            for px in xa..=xb {
                let k = ((py - y0) * w + (px - x0)) as usize;
                let band = t.uncertain(px as i64, py as i64, slack.units);
                if owner[k] == i {
                    let (l, u) = spec_range(tc, t, m, px, py, shift, out.color[k]);
                    (out.lo[k], out.hi[k]) = (l, u);
                    if band {
                        out.open[k] = true;
                        out.olo[k] = out.olo[k].min(l);
                        out.ohi[k] = out.ohi[k].max(u);
                    }
                    continue;
                }
                let tie = t.covers(px, py) && owner[k] != u32::MAX && {
                    let winner = &tc.setups[owner[k] as usize];
                    let s = t.depth_slack(shift) + winner.depth_slack(shift);
                    (t.depth_at(px, py) - out.depth[k]).abs() <= s
                };
                if band || tie {
                    let a = t.attributes(px, py, tc.perspective);
                    let z = t.depth_at(px, py);
                    let c = fragment::shade_fragment(&a, &t.flat, t.front, z, tc.out, tc.env, m);
                    let (l, u) = spec_range(tc, t, m, px, py, shift, c);
                    out.open[k] = true;
                    out.olo[k] = out.olo[k].min(l);
                    out.ohi[k] = out.ohi[k].max(u);
                }
            }
        }
    }
}

/// The spec profile's color bounds at a pixel: the lowest and highest of each channel over the
/// centre and four points `shift` pixels beside it, where a driver that snapped or
/// interpolated otherwise could have sampled.
#[inline(always)]
fn spec_range(
    tc: &TileCtx,
    t: &Setup,
    m: &MaterialParams,
    px: u32,
    py: u32,
    shift: f32,
    centre: glam::Vec4,
) -> (glam::Vec4, glam::Vec4) {
    let (mut lo, mut hi) = (centre, centre);
    if matches!(tc.out.shading, Shading::Flat | Shading::Unlit) {
        return (lo, hi);
    }
    let (fx, fy) = (px as f32, py as f32);
    for (dx, dy) in [(shift, 0.0), (-shift, 0.0), (0.0, shift), (0.0, -shift)] {
        let a = t.attributes_at(fx + dx, fy + dy, tc.perspective);
        let z = t.depth_at(px, py);
        let c = fragment::shade_fragment(&a, &t.flat, t.front, z, tc.out, tc.env, m);
        lo = lo.min(c);
        hi = hi.max(c);
    }
    (lo, hi)
}

/// Render a prepared scene on the CPU.
pub fn render(prepared: &Prepared) -> Rgba8 {
    render_with_depth(prepared).0
}

/// Render, and return the depth buffer too (window-space depth per pixel, rows top to bottom).
pub fn render_with_depth(prepared: &Prepared) -> (Rgba8, Vec<f32>) {
    let (image, depth, _) = render_with_stats(prepared);
    (image, depth)
}

/// Render, with the depth buffer and the pipeline's counters.
pub fn render_with_stats(prepared: &Prepared) -> (Rgba8, Vec<f32>, Stats) {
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

/// The reference for any conformant driver: the model's image, and what the spec lets a
/// driver do instead (docs/conformance.md, "Verdicts for any driver").
pub struct SpecReference {
    pub image: Rgba8,
    /// Per pixel and channel, the lowest and highest value a driver sampling within the
    /// snapping slack of the centre may give (before any tolerance).
    pub lo: Rgba8,
    pub hi: Rgba8,
    /// Pixels the spec leaves open: in an edge's snapping band, or where two fragments' depths
    /// are within what their interpolation may be off by.
    pub open: Vec<bool>,
    /// At open pixels, the range of the colors the primitives there give (empty, lo > hi,
    /// where none does); the background is allowed where the reference shows it within a
    /// pixel.
    pub open_lo: Rgba8,
    pub open_hi: Rgba8,
    /// The pipeline's counters (the same as the exact render's: the triangles kept only for
    /// their bands cover nothing).
    pub stats: Stats,
}

/// Render the spec reference with `rules`' precision (edge-function arithmetic), vertices free
/// to move by SPEC_SLACK subpixel units.
pub fn render_spec(prepared: &Prepared, rules: RasterRules) -> SpecReference {
    render_spec_with_slack(prepared, rules, SPEC_SLACK)
}

/// `render_spec` with another slack (twice SPEC_SLACK between two devices).
pub fn render_spec_with_slack(
    prepared: &Prepared,
    rules: RasterRules,
    slack: i64,
) -> SpecReference {
    let slack = Slack {
        units: slack,
        pixels: slack as f32 / rules.one() as f32,
    };
    let l = render_linear(prepared, false, rules, Some(slack));
    let spec = l.spec.expect("asked for");
    SpecReference {
        image: l.rgba,
        lo: to_image(prepared, &spec.lo),
        hi: to_image(prepared, &spec.hi),
        open: spec.open,
        open_lo: to_image(prepared, &spec.olo),
        open_hi: to_image(prepared, &spec.ohi),
        stats: l.stats,
    }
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

/// A frame as 8-bit colors (and with `hdr` float colors), depth, counters, and in the spec
/// profile (lo, hi, open).
struct Linear {
    rgba: Rgba8,
    /// Only with `hdr`.
    color: Vec<glam::Vec4>,
    depth: Vec<f32>,
    stats: Stats,
    spec: Option<SpecLinear>,
}

/// The spec profile's per-pixel bounds, as floats: see `SpecReference`.
struct SpecLinear {
    lo: Vec<glam::Vec4>,
    hi: Vec<glam::Vec4>,
    open: Vec<bool>,
    olo: Vec<glam::Vec4>,
    ohi: Vec<glam::Vec4>,
}

/// Binning: each tile lists the triangles whose bounds, grown by `grow` pixels, touch it, in
/// submission order. Returns the bins and the tile grid's size.
fn bin(setups: &[Setup], width: u32, height: u32, grow: u32) -> (Vec<Vec<u32>>, u32, u32) {
    let (tiles_x, tiles_y) = (width.div_ceil(TILE), height.div_ceil(TILE));
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); (tiles_x * tiles_y) as usize];
    for (i, t) in setups.iter().enumerate() {
        let (ya, yb) = (
            t.min_y.saturating_sub(grow),
            (t.max_y + grow).min(height - 1),
        );
        let (xa, xb) = (
            t.min_x.saturating_sub(grow),
            (t.max_x + grow).min(width - 1),
        );
        for ty in ya / TILE..=yb / TILE {
            for tx in xa / TILE..=xb / TILE {
                bins[(ty * tiles_x + tx) as usize].push(i as u32);
            }
        }
    }
    (bins, tiles_x, tiles_y)
}

/// The frame as float colors (clamped by the lighting unless `hdr`) and depth, row-major.
fn render_linear(
    prepared: &Prepared,
    hdr: bool,
    rules: RasterRules,
    spec: Option<Slack>,
) -> Linear {
    let Frame {
        setups,
        mut stats,
        env,
        out,
        materials,
        perspective,
        width,
        height,
    } = assemble(prepared, hdr, rules, spec.is_some());
    let s = &prepared.scene;

    // The spec profile looks one pixel beyond each triangle's bounds (its edge band).
    let (bins, tiles_x, tiles_y) = bin(&setups, width, height, spec.is_some() as u32);

    let background = glam::Vec4::from(s.image.background);
    let tc = TileCtx {
        setups: &setups,
        bins: &bins,
        materials: &materials,
        env: &env,
        out,
        perspective,
        width,
        height,
        tiles_x,
        background,
        float: hdr || spec.is_some(),
        spec,
    };
    let mut buffers = Buffers::new(width, height, hdr, spec.is_some(), background);
    let bands = buffers.bands(tiles_y);
    let counts: Vec<(u64, u64, u64)> = bands
        .into_par_iter()
        .map(|mut b| draw_band(&tc, &mut b))
        .collect();
    for (blocks, covered, shaded) in counts {
        stats.fragment_invocations_4x4 += 16 * blocks;
        stats.fragments_covered += covered;
        stats.fragments_shaded += shaded;
    }
    if out.shading == Shading::Phong {
        stats.lighting_evaluations += stats.fragments_shaded;
    }
    Linear {
        rgba: Rgba8 {
            width,
            height,
            pixels: buffers.rgba,
        },
        color: buffers.float_color,
        depth: buffers.depth,
        stats,
        spec: spec.map(|_| buffers.spec),
    }
}

/// The frame's outputs: 8-bit colors, depth, and where asked for float colors (HDR) and the
/// spec profile's bounds (empty otherwise).
struct Buffers {
    width: usize,
    rgba: Vec<u8>,
    float_color: Vec<glam::Vec4>,
    depth: Vec<f32>,
    spec: SpecLinear,
}

impl Buffers {
    fn new(width: u32, height: u32, hdr: bool, spec: bool, background: glam::Vec4) -> Buffers {
        let n = width as usize * height as usize;
        let s = if spec { n } else { 0 };
        Buffers {
            width: width as usize,
            rgba: vec![0u8; 4 * n],
            float_color: vec![glam::Vec4::ZERO; if hdr { n } else { 0 }],
            depth: vec![1.0f32; n],
            spec: SpecLinear {
                lo: vec![background; s],
                hi: vec![background; s],
                open: vec![false; s],
                olo: vec![glam::Vec4::INFINITY; s],
                ohi: vec![glam::Vec4::NEG_INFINITY; s],
            },
        }
    }

    /// Every output cut into bands of TILE rows: each band's tiles are drawn by one task and
    /// written straight into it (no whole-frame float image to copy or convert).
    fn bands(&mut self, tiles_y: u32) -> Vec<BandOut<'_>> {
        let band = self.width * TILE as usize;
        let mut rgba = self.rgba.chunks_mut(4 * band);
        let mut float_color = self.float_color.chunks_mut(band);
        let mut depth = self.depth.chunks_mut(band);
        let sl = &mut self.spec;
        let mut lo = sl.lo.chunks_mut(band);
        let mut hi = sl.hi.chunks_mut(band);
        let mut open = sl.open.chunks_mut(band);
        let mut olo = sl.olo.chunks_mut(band);
        let mut ohi = sl.ohi.chunks_mut(band);
        (0..tiles_y)
            .map(|ty| BandOut {
                ty,
                rgba: rgba.next().unwrap_or(&mut []),
                float_color: float_color.next().unwrap_or(&mut []),
                depth: depth.next().unwrap_or(&mut []),
                lo: lo.next().unwrap_or(&mut []),
                hi: hi.next().unwrap_or(&mut []),
                open: open.next().unwrap_or(&mut []),
                olo: olo.next().unwrap_or(&mut []),
                ohi: ohi.next().unwrap_or(&mut []),
            })
            .collect()
    }
}

/// One band of TILE rows of every output (slices of the frame's buffers; empty where unused).
struct BandOut<'a> {
    ty: u32,
    rgba: &'a mut [u8],
    float_color: &'a mut [glam::Vec4],
    depth: &'a mut [f32],
    lo: &'a mut [glam::Vec4],
    hi: &'a mut [glam::Vec4],
    open: &'a mut [bool],
    olo: &'a mut [glam::Vec4],
    ohi: &'a mut [glam::Vec4],
}

/// Draw the tiles of band `b` left to right and write their rows into it; returns the 4x4
/// blocks touched, the fragments covered and shaded.
fn draw_band(tc: &TileCtx, b: &mut BandOut) -> (u64, u64, u64) {
    let mut counts = (0, 0, 0);
    let width = tc.width as usize;
    for tx in 0..tc.tiles_x {
        let t = shade_tile_dispatch(tc, b.ty * tc.tiles_x + tx);
        counts.0 += t.blocks;
        counts.1 += t.covered;
        counts.2 += t.shaded;
        let w = TILE.min(tc.width - t.x0) as usize;
        for r in 0..t.depth.len() / w {
            let (src, dst) = (r * w..(r + 1) * w, r * width + t.x0 as usize);
            let dst = dst..dst + w;
            let rgba = &mut b.rgba[4 * dst.start..4 * dst.end];
            if tc.float {
                for (px, c) in rgba.chunks_exact_mut(4).zip(&t.color[src.clone()]) {
                    px.copy_from_slice(&fragment::to_rgba8(*c));
                }
            } else {
                rgba.copy_from_slice(t.rgba[src.clone()].as_flattened());
            }
            if !b.float_color.is_empty() {
                b.float_color[dst.clone()].copy_from_slice(&t.color[src.clone()]);
            }
            b.depth[dst.clone()].copy_from_slice(&t.depth[src.clone()]);
            if !b.lo.is_empty() {
                b.lo[dst.clone()].copy_from_slice(&t.lo[src.clone()]);
                b.hi[dst.clone()].copy_from_slice(&t.hi[src.clone()]);
                b.open[dst.clone()].copy_from_slice(&t.open[src.clone()]);
                b.olo[dst.clone()].copy_from_slice(&t.olo[src.clone()]);
                b.ohi[dst].copy_from_slice(&t.ohi[src]);
            }
        }
    }
    counts
}
