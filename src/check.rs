//! `check`: one scene on both backends, compared. It judges nothing itself: the metrics are
//! `metrics`'s.
//!
//! Coverage is decided without guessing: the scene is rendered with a background alpha that no
//! material produces (a sentinel), so a pixel is covered exactly when its alpha differs from it.

use crate::backend::GpuOptions;
use crate::backend::render_gpu;
use crate::cpu;
use crate::error::Result;
use crate::gpu::Renderer;
use crate::judge::{Judge, Profile};
use crate::metrics::{self, Coverage, Metrics};
use crate::pixels::Rgba8;
use crate::pixels::unorm8;
use crate::scene::Prepared;

/// An 8-bit alpha no material of the scene writes: the scene's own background alpha if possible.
/// An input error naming the material if the materials use all 256 (scene::MAX_ALPHAS).
pub(crate) fn coverage_sentinel(p: &Prepared) -> Result<u8> {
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

/// One scene rendered by the device and by the CPU model, compared.
pub struct Checked {
    /// The device's image.
    pub gpu: Rgba8,
    /// The CPU model's image.
    pub cpu: Rgba8,
    /// The device's pipeline statistics, where it has the queries.
    pub gpu_stats: Option<crate::gpu::PipelineStats>,
    /// The device's timestamps, where it has them.
    pub gpu_times: Option<crate::gpu::GpuTimes>,
    /// What the CPU model counted (triangles, fragments).
    pub cpu_stats: crate::cpu::Stats,
    /// The CPU model's wall time.
    pub cpu_ms: f64,
    /// The background alpha no material produces, which tells covered pixels from the rest.
    pub sentinel: u8,
    /// The comparison of the two images.
    pub metrics: Metrics,
    /// The rules the reference was rendered with.
    pub profile: Profile,
    /// Under a spec profile: what the spec lets the device do.
    pub(crate) spec: Option<cpu::SpecReference>,
    /// The two depth buffers compared (`check_depth`).
    pub depth: Option<Depths>,
}

/// The device's and the model's depth buffers of one frame (window-space depth per pixel, rows
/// top to bottom; 1.0, the clear value, where nothing was drawn).
pub struct Depths {
    /// The device's depth buffer, row by row.
    pub device: Vec<f32>,
    /// The CPU model's depth buffer, row by row.
    pub model: Vec<f32>,
    /// Both buffers' width in pixels.
    pub width: u32,
    /// How far the two buffers agree.
    pub agreement: DepthAgreement,
}

/// How far two depth buffers agree, bit for bit. Depth never shows in an image but where two
/// surfaces meet, so an image can agree while the depths a tie turns on do not: this is the
/// measure that found the lavapipe profile's window-position arithmetic (docs/rasterization.md).
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct DepthAgreement {
    /// Pixels either buffer wrote (a depth below the clear value).
    pub written: usize,
    /// Of those, the pixels whose two 32-bit depths are the same bits.
    pub identical: usize,
    /// The largest difference in units in the last place (the distance of the two floats' bit
    /// patterns; a pixel one side did not write counts its distance from 1.0).
    pub max_ulps: u32,
    /// The first pixel (x from the left, y from the top) with the largest difference.
    pub(crate) worst: Option<[u32; 2]>,
}

impl DepthAgreement {
    /// Whether every depth is the same, bit for bit.
    pub fn identical(&self) -> bool {
        self.identical == self.written
    }

    /// One line for people.
    pub fn report(&self) -> String {
        let mut s = format!(
            "depth: {} of {} pixels written identical to the bit",
            self.identical, self.written
        );
        if let Some([x, y]) = self.worst {
            s += &format!(
                "; largest difference {} ulp, first at pixel {x},{y}",
                self.max_ulps
            );
        }
        s
    }
}

/// Compare two depth buffers of `width` columns bit for bit.
pub(crate) fn compare_depth(device: &[f32], model: &[f32], width: u32) -> DepthAgreement {
    let mut a = DepthAgreement {
        written: 0,
        identical: 0,
        max_ulps: 0,
        worst: None,
    };
    for (i, (&d, &m)) in device.iter().zip(model).enumerate() {
        if d >= 1.0 && m >= 1.0 {
            continue;
        }
        a.written += 1;
        let ulps = ulps_apart(d, m);
        if ulps == 0 {
            a.identical += 1;
        } else if ulps > a.max_ulps {
            a.max_ulps = ulps;
            a.worst = Some([i as u32 % width, i as u32 / width]);
        }
    }
    a
}

/// Units in the last place between two depths (both in [0, 1], so their bit patterns are ordered
/// as the values are).
fn ulps_apart(a: f32, b: f32) -> u32 {
    let (a, b) = (a.clamp(0.0, 1.0).to_bits(), b.clamp(0.0, 1.0).to_bits());
    a.abs_diff(b)
}

/// Where two depth buffers differ, as a picture: gray where they are the same bits (darker where
/// nothing was drawn), red where the device's depth is farther, blue where it is nearer, brighter
/// the more units in the last place apart (1, 2, 3-4, more).
pub fn depth_heatmap(device: &[f32], model: &[f32], width: u32, height: u32) -> Rgba8 {
    let mut img = Rgba8::new(width, height);
    for (i, (&d, &m)) in device.iter().zip(model).enumerate() {
        let ulps = ulps_apart(d, m);
        let level = match ulps {
            0 => 0,
            1 => 110,
            2 => 160,
            3..=4 => 210,
            _ => 255,
        };
        let c = if ulps == 0 {
            if d >= 1.0 {
                [40, 40, 40]
            } else {
                [120, 120, 120]
            }
        } else if d > m {
            [level, 0, 0]
        } else {
            [0, level / 2, level]
        };
        img.pixels[4 * i..4 * i + 4].copy_from_slice(&[c[0], c[1], c[2], 255]);
    }
    img
}

impl Checked {
    /// Inside the spec's bounds with `tolerance` at certain pixels (None under an exact profile).
    pub fn bounds(&self, tolerance: u8) -> Option<metrics::Bounds> {
        let s = self.spec.as_ref()?;
        Some(metrics::bounds(&self.gpu, s, self.sentinel, tolerance))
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
        None,
    )
}

/// `check`, with the depth buffers read back from both and compared too (`Checked::depth`).
pub fn check_depth(p: &Prepared, opts: &GpuOptions, judge: Judge) -> Result<Checked> {
    let (q, sentinel) = with_sentinel(p)?;
    let (o, profile) = crate::backend::run(crate::backend::Backend::Gpu, opts, |s| {
        let desc = crate::gpu::RenderDesc {
            depth: true,
            ..crate::gpu::RenderDesc::single(&q.scene)
        };
        // The renderer (and its pipelines) first, so a capture (`--capture`) holds the frame.
        s.renderer(&q, &desc)?;
        let capturing = s.capture_start();
        let o = s.current_renderer().expect("just made").render(&q);
        if capturing {
            s.capture_finish()?;
        }
        Ok((o?, s.profile()))
    })?;
    let depth = o
        .depth
        .ok_or_else(|| crate::error::Error::runtime("internal: no depth was read back"))?;
    finish(
        &q,
        sentinel,
        o.image,
        o.stats,
        o.gpu,
        profile.judged(judge),
        Some(depth),
    )
}

/// Two devices' images of one scene, compared: the first is the reference.
pub struct Differential {
    /// The first device's frame.
    pub a: crate::backend::Rendered,
    /// The second device's frame.
    pub b: crate::backend::Rendered,
    /// The background alpha that tells covered pixels from the rest.
    pub sentinel: u8,
    /// The comparison of the two images.
    pub metrics: Metrics,
    /// Where the spec lets the two differ: the model's spec reference at the coarser device's
    /// precision with twice the slack (each may be off in its own direction), its image
    /// replaced by A's and its color range widened to hold the same range around A's value.
    pub(crate) spec: cpu::SpecReference,
}

impl Differential {
    /// The bounds of the two devices' difference at `tolerance` levels, for its message.
    pub fn bounds(&self, tolerance: u8) -> metrics::Bounds {
        metrics::bounds(&self.b.image, &self.spec, self.sentinel, tolerance)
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
    let metrics = metrics::compare(&rb.image, &ra.image, &Coverage::Alpha(sentinel))?;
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
pub(crate) fn spec_around(q: &Prepared, image: &Rgba8, subpixel_bits: u32) -> cpu::SpecReference {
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
    finish(&q, sentinel, o.image, o.stats, o.gpu, profile, None)
}

fn finish(
    q: &Prepared,
    sentinel: u8,
    gpu: Rgba8,
    gpu_stats: Option<crate::gpu::PipelineStats>,
    gpu_times: Option<crate::gpu::GpuTimes>,
    profile: Profile,
    device_depth: Option<Vec<f32>>,
) -> Result<Checked> {
    let t = std::time::Instant::now();
    // Under a spec profile the bounds' render is the model's image too: rendered once.
    let (cpu, cpu_stats, spec, model_depth) = if profile.exact {
        let (cpu, depth, stats) = cpu::render_with_rules(q, profile.rules);
        (cpu, stats, None, Some(depth))
    } else {
        let s = cpu::render_spec(q, profile.rules);
        (s.image.clone(), s.stats, Some(s), None)
    };
    let cpu_ms = t.elapsed().as_secs_f64() * 1e3;
    let depth = device_depth.map(|device| {
        // The spec bounds depth by the format's precision alone: the model's exact depth (of
        // the driver it resembles most) is the one to measure against.
        let model = model_depth.unwrap_or_else(|| cpu::render_with_rules(q, profile.rules).1);
        let width = q.scene.image.width;
        let agreement = compare_depth(&device, &model, width);
        Depths {
            device,
            model,
            width,
            agreement,
        }
    });
    let metrics = metrics::compare(&gpu, &cpu, &Coverage::Alpha(sentinel))?;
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
        depth,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_agreement_counts_bits_and_names_the_worst_pixel() {
        let next = |d: f32, k: u32| f32::from_bits(d.to_bits() + k);
        // 3 columns x 2 rows: nothing drawn, the same, 1 ulp, 3 ulp; one side only (from 1.0).
        let model = [1.0, 0.5, 0.25, 0.75, 0.75, 1.0];
        let device = [
            1.0,
            0.5,
            next(0.25, 1),
            next(0.75, 3),
            next(0.75, 3),
            0.999_999_94,
        ];
        let a = compare_depth(&device, &model, 3);
        assert_eq!(
            a,
            DepthAgreement {
                written: 5,
                identical: 1,
                max_ulps: 3,
                worst: Some([0, 1]),
            }
        );
        assert!(!a.identical());
        assert_eq!(
            a.report(),
            "depth: 1 of 5 pixels written identical to the bit; largest difference 3 ulp, first at pixel 0,1"
        );
        let same = compare_depth(&model, &model, 3);
        assert!(same.identical() && same.worst.is_none() && same.written == 4);
        let heat = depth_heatmap(&device, &model, 3, 2);
        assert_eq!(&heat.pixels[..8], &[40, 40, 40, 255, 120, 120, 120, 255]);
        assert_eq!(&heat.pixels[8..12], &[110, 0, 0, 255]);
        // The last pixel: the device nearer than the model's 1.0 (not drawn there).
        assert_eq!(&heat.pixels[20..24], &[0, 55, 110, 255]);
    }
}
