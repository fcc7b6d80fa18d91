//! `check`: one scene on both backends, compared. It judges nothing itself: the metrics are
//! `compare`'s.
//!
//! Coverage is decided without guessing: the scene is rendered with a background alpha that no
//! material produces (a sentinel), so a pixel is covered exactly when its alpha differs from it.

use crate::backend::GpuOptions;
use crate::compare::{self, Coverage, Metrics};
use crate::cpu;
use crate::error::Result;
use crate::gpu::Renderer;
use crate::judge::{Judge, Profile};
use crate::pixels::Rgba8;
use crate::pixels::unorm8;
use crate::render::render_gpu;
use crate::scene::Prepared;

/// An 8-bit alpha no material of the scene writes: the scene's own background alpha if possible.
/// An input error naming the material if the materials use all 256 (scene::MAX_ALPHAS).
pub fn coverage_sentinel(p: &Prepared) -> Result<u8> {
    p.check_alphas()?;
    let used: Vec<u8> = p.materials.iter().map(|m| unorm8(m.diffuse[3])).collect();
    let own = unorm8(p.scene.image.background[3]);
    if !used.contains(&own) {
        return Ok(own);
    }
    (0..=255u8)
        .rev()
        .find(|a| !used.contains(a))
        .ok_or_else(|| crate::error::Error::runtime("internal: no free alpha after check_alphas"))
}

/// The scene with its background alpha set to the sentinel.
pub fn with_sentinel(p: &Prepared) -> Result<(Prepared, u8)> {
    let s = coverage_sentinel(p)?;
    let mut q = p.clone();
    q.scene.image.background[3] = s as f32 / 255.0;
    Ok((q, s))
}

pub struct Checked {
    pub gpu: Rgba8,
    pub cpu: Rgba8,
    pub gpu_stats: Option<crate::gpu::PipelineStats>,
    pub gpu_times: Option<crate::gpu::GpuTimes>,
    pub cpu_stats: crate::cpu::Stats,
    pub cpu_ms: f64,
    pub sentinel: u8,
    pub metrics: Metrics,
    /// The rules the reference was rendered with.
    pub profile: Profile,
    /// Under a spec profile: what the spec lets the device do.
    pub spec: Option<cpu::SpecReference>,
}

impl Checked {
    /// Inside the spec's bounds with `tolerance` at certain pixels (None under an exact profile).
    pub fn bounds(&self, tolerance: u8) -> Option<compare::Bounds> {
        let s = self.spec.as_ref()?;
        Some(compare::bounds(&self.gpu, s, self.sentinel, tolerance))
    }

    /// The verdict with `tolerance` levels: exact agreement, or inside the spec's bounds.
    pub fn agrees(&self, tolerance: u8) -> bool {
        match self.bounds(tolerance) {
            Some(b) => b.holds(tolerance),
            None => self.metrics.agrees(tolerance),
        }
    }
}

/// Render on both backends and compare.
pub fn check(p: &Prepared, opts: &GpuOptions, judge: Judge) -> Result<Checked> {
    let (q, sentinel) = with_sentinel(p)?;
    let r = render_gpu(&q, opts)?;
    finish(
        &q,
        sentinel,
        r.image,
        r.stats,
        r.gpu,
        r.profile.judged(judge),
    )
}

/// Two devices' images of one scene, compared: the first is the reference.
pub struct Differential {
    pub a: crate::render::Rendered,
    pub b: crate::render::Rendered,
    pub sentinel: u8,
    pub metrics: Metrics,
    /// Where the spec lets the two differ: the model's spec reference at the coarser device's
    /// precision with twice the slack (each may be off in its own direction), its image
    /// replaced by A's and its color range widened to hold the same range around A's value.
    pub spec: cpu::SpecReference,
}

impl Differential {
    pub fn bounds(&self, tolerance: u8) -> compare::Bounds {
        compare::bounds(&self.b.image, &self.spec, self.sentinel, tolerance)
    }
}

/// Render on two devices and compare them with each other (no model involved but for the
/// spec's band).
pub fn differential(p: &Prepared, a: &GpuOptions, b: &GpuOptions) -> Result<Differential> {
    let (q, sentinel) = with_sentinel(p)?;
    let ra = render_gpu(&q, a)?;
    let rb = render_gpu(&q, b)?;
    let bits = ra
        .profile
        .rules
        .subpixel_bits
        .min(rb.profile.rules.subpixel_bits);
    let spec = spec_around(&q, &ra.image, bits);
    let metrics = compare::compare(&rb.image, &ra.image, &Coverage::Alpha(sentinel))?;
    Ok(Differential {
        a: ra,
        b: rb,
        sentinel,
        metrics,
        spec,
    })
}

/// What the spec lets a device show when another device's `image` is the reference: the
/// model's spec reference at the coarser `subpixel_bits` with twice the slack (each device may
/// be off in its own direction), re-centred on `image` (its range widened to hold the same
/// range around the reference device's value).
pub fn spec_around(q: &Prepared, image: &Rgba8, subpixel_bits: u32) -> cpu::SpecReference {
    let rules = cpu::RasterRules {
        subpixel_bits,
        arithmetic: cpu::Arithmetic::Lavapipe,
    };
    let mut spec = cpu::render_spec_with_slack(q, rules, 2 * cpu::SPEC_SLACK);
    for i in 0..spec.image.pixels.len() {
        let (a, m) = (image.pixels[i], spec.image.pixels[i]);
        let (lo, hi) = (spec.lo.pixels[i], spec.hi.pixels[i]);
        let moved_lo = (lo as i16 - m as i16 + a as i16).clamp(0, a as i16) as u8;
        let moved_hi = (hi as i16 - m as i16 + a as i16).clamp(a as i16, 255) as u8;
        spec.lo.pixels[i] = lo.min(moved_lo);
        spec.hi.pixels[i] = hi.max(moved_hi);
    }
    spec.image = image.clone();
    spec
}

/// Render `frame` with an existing renderer (whose meshes `frame` draws) and on the CPU, and
/// compare: for many scenes over one device, as the tests and the conformance runner do.
pub fn check_with(renderer: &mut Renderer, frame: &Prepared, judge: Judge) -> Result<Checked> {
    let (q, sentinel) = with_sentinel(frame)?;
    let o = renderer.render(&q)?;
    let profile = crate::judge::for_device(&renderer.context().report).judged(judge);
    finish(&q, sentinel, o.image, o.stats, o.gpu, profile)
}

fn finish(
    q: &Prepared,
    sentinel: u8,
    gpu: Rgba8,
    gpu_stats: Option<crate::gpu::PipelineStats>,
    gpu_times: Option<crate::gpu::GpuTimes>,
    profile: Profile,
) -> Result<Checked> {
    let t = std::time::Instant::now();
    // Under a spec profile the bounds' render is the model's image too: rendered once.
    let (cpu, cpu_stats, spec) = if profile.exact {
        let (cpu, _, stats) = cpu::render_with_rules(q, profile.rules);
        (cpu, stats, None)
    } else {
        let s = cpu::render_spec(q, profile.rules);
        (s.image.clone(), s.stats, Some(s))
    };
    let cpu_ms = t.elapsed().as_secs_f64() * 1e3;
    let metrics = compare::compare(&gpu, &cpu, &Coverage::Alpha(sentinel))?;
    Ok(Checked {
        gpu,
        cpu,
        gpu_stats,
        gpu_times,
        cpu_stats,
        cpu_ms,
        sentinel,
        metrics,
        profile,
        spec,
    })
}
