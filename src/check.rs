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
use crate::pixels::Rgba8;
use crate::pixels::unorm8;
use crate::profile::Profile;
use crate::render::render_gpu;
use crate::scene::Prepared;

/// An 8-bit alpha no material of the scene writes: the scene's own background alpha if possible.
pub fn coverage_sentinel(p: &Prepared) -> u8 {
    let used: Vec<u8> = p.materials.iter().map(|m| unorm8(m.diffuse[3])).collect();
    let own = unorm8(p.scene.image.background[3]);
    if !used.contains(&own) {
        return own;
    }
    (0..=255u8)
        .rev()
        .find(|a| !used.contains(a))
        .expect("at most 256 - 1 alphas are used by any scene")
}

/// The scene with its background alpha set to the sentinel.
pub fn with_sentinel(p: &Prepared) -> (Prepared, u8) {
    let s = coverage_sentinel(p);
    let mut q = p.clone();
    q.scene.image.background[3] = s as f32 / 255.0;
    (q, s)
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
}

/// Render on both backends and compare.
pub fn check(p: &Prepared, opts: &GpuOptions) -> Result<Checked> {
    let (q, sentinel) = with_sentinel(p);
    let r = render_gpu(&q, opts)?;
    finish(&q, sentinel, r.image, r.stats, r.gpu, r.profile)
}

/// Render `frame` with an existing renderer (whose meshes `frame` draws) and on the CPU, and
/// compare: for many scenes over one device, as the tests and the conformance runner do.
pub fn check_with(renderer: &mut Renderer, frame: &Prepared) -> Result<Checked> {
    let (q, sentinel) = with_sentinel(frame);
    let o = renderer.render(&q)?;
    let profile = crate::profile::for_device(&renderer.context().report);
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
    let (cpu, _, cpu_stats) = cpu::render_with_rules(q, profile.rules);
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
    })
}
