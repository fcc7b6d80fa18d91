//! Rasterization and shading on every core: triangles binned into TILE x TILE tiles in
//! submission order, each tile shaded by one thread in bands written in place, so the image is
//! the same for any thread count.

use super::*;

/// What every tile needs to draw itself.
pub(super) struct TileCtx<'a> {
    pub(super) setups: &'a [Setup],
    pub(super) bins: &'a [Vec<u32>],
    pub(super) materials: &'a [MaterialParams],
    pub(super) env: &'a Environment,
    pub(super) out: Outputs,
    pub(super) perspective: bool,
    pub(super) width: u32,
    pub(super) height: u32,
    pub(super) tiles_x: u32,
    pub(super) background: glam::Vec4,
    /// Keep float colors (HDR, the spec profile's bounds); otherwise each fragment's color is
    /// converted to 8 bits as it is written, and tiles hold bytes.
    pub(super) float: bool,
    /// The spec profile: how far the vertices may move; colors are bounded by sampling that
    /// far beside each centre, and near depth ties are open.
    pub(super) spec: Option<Slack>,
}

impl TileCtx<'_> {
    /// The attributes the fragment stage reads of `t`: Phong all, Gouraud the color of the side
    /// it shows, flat (its provoking colors) and unlit none.
    #[inline(always)]
    pub(super) fn needed(&self, t: &Setup) -> std::ops::Range<usize> {
        match self.out.shading {
            Shading::Phong => 0..self.out.n_attrs,
            Shading::Gouraud if t.front => 0..4,
            Shading::Gouraud => 4..8,
            Shading::Flat | Shading::Unlit => 0..0,
        }
    }
}

/// One tile's pixels, depth and counters.
pub(super) struct TileOut {
    pub(super) x0: u32,
    pub(super) y0: u32,
    /// Float colors (with `TileCtx::float`), else the 8-bit ones in `rgba`.
    pub(super) color: Vec<glam::Vec4>,
    pub(super) rgba: Vec<[u8; 4]>,
    pub(super) depth: Vec<f32>,
    pub(super) covered: u64,
    pub(super) shaded: u64,
    pub(super) blocks: u64,
    /// Spec profile only: per pixel the lowest and highest color of the winner, whether the
    /// pixel is open, and the range of the other primitives' colors there.
    pub(super) lo: Vec<glam::Vec4>,
    pub(super) hi: Vec<glam::Vec4>,
    pub(super) open: Vec<bool>,
    pub(super) olo: Vec<glam::Vec4>,
    pub(super) ohi: Vec<glam::Vec4>,
}

/// Draw one tile with the CPU's FMA instructions when it has them. `mul_add` is exactly rounded
/// either way (hardware or libm), so the pixels are the same; only the speed differs.
pub(super) fn shade_tile_dispatch(tc: &TileCtx, index: u32) -> TileOut {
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
pub(super) fn shade_tile(tc: &TileCtx, index: u32) -> TileOut {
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

/// A frame as 8-bit colors (and with `hdr` float colors), depth, counters, and in the spec
/// profile (lo, hi, open).
pub(super) struct Linear {
    pub(super) rgba: Rgba8,
    /// Only with `hdr`.
    pub(super) color: Vec<glam::Vec4>,
    pub(super) depth: Vec<f32>,
    pub(super) stats: Stats,
    pub(super) spec: Option<SpecLinear>,
}

/// Binning: each tile lists the triangles whose bounds, grown by `grow` pixels, touch it, in
/// submission order. Returns the bins and the tile grid's size.
pub(super) fn bin(
    setups: &[Setup],
    width: u32,
    height: u32,
    grow: u32,
) -> (Vec<Vec<u32>>, u32, u32) {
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
pub(super) fn render_linear(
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
pub(super) struct Buffers {
    pub(super) width: usize,
    pub(super) rgba: Vec<u8>,
    pub(super) float_color: Vec<glam::Vec4>,
    pub(super) depth: Vec<f32>,
    pub(super) spec: SpecLinear,
}

impl Buffers {
    pub(super) fn new(
        width: u32,
        height: u32,
        hdr: bool,
        spec: bool,
        background: glam::Vec4,
    ) -> Buffers {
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
    pub(super) fn bands(&mut self, tiles_y: u32) -> Vec<BandOut<'_>> {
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
pub(super) struct BandOut<'a> {
    pub(super) ty: u32,
    pub(super) rgba: &'a mut [u8],
    pub(super) float_color: &'a mut [glam::Vec4],
    pub(super) depth: &'a mut [f32],
    pub(super) lo: &'a mut [glam::Vec4],
    pub(super) hi: &'a mut [glam::Vec4],
    pub(super) open: &'a mut [bool],
    pub(super) olo: &'a mut [glam::Vec4],
    pub(super) ohi: &'a mut [glam::Vec4],
}

/// Draw the tiles of band `b` left to right and write their rows into it; returns the 4x4
/// blocks touched, the fragments covered and shaded.
pub(super) fn draw_band(tc: &TileCtx, b: &mut BandOut) -> (u64, u64, u64) {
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
