//! Frame dumping: an animation or a parameter sweep rendered to a folder of frames. It opens its
//! device through `backend` and must not write a file other than through `pixels::write_atomic`
//! (the manifest), `pixels::write_complete` (frames) and the journal.
//!
//! Pipelined: several frame slots are in flight on the GPU while worker threads encode and write
//! the frames already read back; a bounded queue keeps memory flat however long the run. Safe:
//! every file is written under a temporary name and renamed when complete, and a frame enters the
//! manifest (frames.csv) only after its file is in place, so `--resume` after a kill at any moment
//! finishes with exactly the files an uninterrupted run writes. Durable without a sync per frame:
//! the journal is synced every CHECKPOINT frames, and `--resume` checks every journaled file's
//! hash, so a file a power cut emptied is rendered again.
//!
//! This file owns the options and the run's plan (what to render, the checks, the video's
//! start and end); `dump/folder.rs` the folder's files (names, encodings, the journal),
//! `dump/work.rs` the rendering and writing, `dump/fingerprint.rs` what a folder was made
//! from, `dump/merge.rs` the joining of shards, `dump/video.rs` the videos.
//!
//! ```no_run
//! use litmus::dump::{DumpOptions, dump};
//! use litmus::scene::format::load_text;
//!
//! // A scene whose camera turns once around it: 60 frames, as PNGs, into ./frames.
//! let toml = r#"
//!     [animation]
//!     camera_orbit = 360.0
//!
//!     [[light]]
//!     type = "point"
//!     position = [2.0, 2.0, 3.0]
//!
//!     [[object]]
//!     mesh = { sphere = {} }
//! "#;
//! let scene = load_text(toml, "turn.toml", ".".into())?;
//! let report = dump(&scene, &scene.animation, &DumpOptions::new("frames", 60))?;
//! println!("{} frames, {:.1} frames/s", report.rendered, report.fps());
//! # Ok::<(), litmus::Error>(())
//! ```

mod fingerprint;
mod folder;
mod merge;
pub mod video;
mod work;

pub use merge::merge;

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::time::Instant;

pub(crate) use crate::backend::Backend;
use crate::backend::{self, GpuOptions};
use crate::error::{Error, Result};
use crate::gpu::{RenderDesc, Renderer};
use crate::pixels::{Rgba8, write_atomic, write_complete};
use crate::scene::animate::{self, Animation};
use crate::scene::{Prepared, Scene};
use folder::*;
pub use folder::{
    SUMS, decode_exr_rgba, encode_depth_png, encode_exr, encode_exr_depth, frame_name, sha256_hex,
};
use work::*;

/// Frame file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// 8-bit RGBA PNG, as `litmus render` writes; depth as 16-bit grayscale PNG.
    Png,
    /// 32-bit float RGBA OpenEXR of the unclamped lighting (a float color target); depth as a
    /// float EXR (the value in R, G and B).
    Exr,
}

impl Format {
    fn ext(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Exr => "exr",
        }
    }
}

/// How a dump shows its progress.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// A bar on a terminal, one summary line otherwise.
    Auto,
    /// Nothing but errors.
    Quiet,
}

/// What `litmus dump` writes and how.
pub struct DumpOptions {
    /// Frames to write.
    pub frames: u64,
    /// The folder the frames go to.
    pub out: PathBuf,
    /// The frames' file format.
    pub format: Format,
    /// Whether each frame's depth buffer is written too.
    pub depth: bool,
    /// The device or the CPU model.
    pub backend: Backend,
    /// Keep frames already written whose fingerprint matches, render only the rest.
    pub resume: bool,
    /// Remove a dump already in `out` first (litmus's own files only).
    pub force: bool,
    /// Frames A..B (B excluded).
    pub range: Option<(u64, u64)>,
    /// (K, N), 1-based K: frames with index % N == K - 1.
    pub shard: Option<(u64, u64)>,
    /// How progress is shown.
    pub progress: Progress,
    /// Capture this frame with RenderDoc (into `gpu.capture`).
    pub capture_frame: Option<u64>,
    /// The Vulkan device's options.
    pub gpu: GpuOptions,
    /// Overlap rendering, readback and encoding (false: the serial loop, for comparison).
    pub pipelined: bool,
    /// `--video FILE`: the frames also as a video, at this rate.
    pub video: Option<(PathBuf, f64)>,
}

impl DumpOptions {
    /// `litmus dump --frames FRAMES --out OUT`'s defaults: PNG frames from the first Vulkan
    /// device, pipelined, a progress bar on a terminal, no depth, no video; a folder that holds
    /// a dump already is refused (set `resume` or `force`).
    pub fn new(out: impl Into<PathBuf>, frames: u64) -> DumpOptions {
        DumpOptions {
            frames,
            out: out.into(),
            format: Format::Png,
            depth: false,
            backend: Backend::Gpu,
            resume: false,
            force: false,
            range: None,
            shard: None,
            progress: Progress::Auto,
            capture_frame: None,
            gpu: GpuOptions::default(),
            pipelined: true,
            video: None,
        }
    }
}

/// What a dump did.
#[derive(Clone, Debug, PartialEq)]
pub struct DumpReport {
    /// The video written, if `--video` asked for one.
    pub video: Option<PathBuf>,
    /// Frames rendered and written.
    pub rendered: u64,
    /// Frames kept from an earlier run (`resume`).
    pub skipped: u64,
    /// Wall time.
    pub seconds: f64,
    /// The device's pipeline statistics, summed over the frames rendered (GPU backend).
    pub gpu_stats: Option<crate::gpu::PipelineStats>,
    /// The CPU model's counters, summed over the frames rendered (CPU backend).
    pub cpu_stats: Option<crate::cpu::Stats>,
}

impl DumpReport {
    /// Frames rendered per second.
    pub fn fps(&self) -> f64 {
        self.rendered as f64 / self.seconds.max(1e-9)
    }
}

pub(crate) use crate::pixels::fnv1a;

/// Render the frames the options select.
pub fn dump(scene: &Scene, anim: &Animation, opts: &DumpOptions) -> Result<DumpReport> {
    let start = Instant::now();
    check_options(scene, anim, opts)?;
    let out = &opts.out;
    prepare_out_dir(out)?;
    fingerprint::claim_folder(out, opts.resume, opts.force)?;
    let header = Manifest::header(anim, opts.depth);
    let manifest_path = out.join("frames.csv");
    let mut done = if opts.resume {
        valid_rows(out, &header)
    } else {
        BTreeMap::new()
    };
    let n = opts.frames;
    let (todo, skipped) = plan(opts, &done)?;
    note_size(scene, opts, todo.len() as u64);
    let base = crate::scene::prepare(scene)?;
    // The video is written as the frames render; a resumed dump, whose first frames are on
    // disk already, makes it from the folder at the end.
    let mut feed = match &opts.video {
        Some((path, fps)) if skipped == 0 => Some(start_video(scene, path, *fps, n)?),
        _ => None,
    };
    let frames = Frames {
        scene,
        anim,
        base: &base,
        n,
    };
    let mut bar = Bar::new(todo.len() as u64, opts.progress);
    let mut totals = Totals::default();
    // The session is torn down and its validation log checked on every way out.
    backend::run(opts.backend, &opts.gpu, |session| -> Result<()> {
        // What decides the pixels, checked against the folder's before anything is written.
        let print = fingerprint::Fingerprint::of(scene, anim, &base, opts, session);
        print.check_and_write(out, opts.resume)?;
        let mut journal = open_journal(&manifest_path, &header, &done)?;
        let (job_tx, rows, handles) = spawn_encoders(opts, out, n);
        let mut sink = Sink {
            tx: job_tx,
            rows,
            journal: &mut journal,
            done: &mut done,
            bar: &mut bar,
            out,
            frames: n,
            format: opts.format,
            unsynced: 0,
            video: feed.as_mut(),
        };
        let work = Work {
            frames: &frames,
            todo: &todo,
            opts,
        };
        let rendered = match opts.backend {
            Backend::Cpu => work.on_cpu(&mut sink, &mut totals),
            Backend::Gpu => work.on_gpu(session, &mut sink, &mut totals),
        };
        let finish = sink.finish();
        for h in handles {
            let _ = h.join();
        }
        rendered.and(finish)
    })?;
    bar.finish();
    write_final_manifest(out, &header, &done)?;
    let video = finish_video(feed, opts)?;
    Ok(DumpReport {
        video,
        rendered: todo.len() as u64,
        skipped,
        seconds: start.elapsed().as_secs_f64(),
        gpu_stats: totals.gpu,
        cpu_stats: totals.cpu,
    })
}

/// The frames still to render (those selected and not journaled already), and how many of the
/// selected ones are done.
fn plan(opts: &DumpOptions, done: &BTreeMap<u64, String>) -> Result<(Vec<u64>, u64)> {
    let selected = selected(opts);
    let todo: Vec<u64> = selected
        .iter()
        .copied()
        .filter(|i| !done.contains_key(i))
        .collect();
    if let Some(c) = opts.capture_frame.filter(|c| !todo.contains(c)) {
        return Err(Error::input(format!(
            "--capture-frame {c}: frame {c} is complete already (--resume); render it again with --force"
        )));
    }
    let skipped = (selected.len() - todo.len()) as u64;
    Ok((todo, skipped))
}

/// The video a fresh dump writes while its frames render.
fn start_video(scene: &Scene, path: &Path, fps: f64, frames: u64) -> Result<video::Feed> {
    let desc = video::VideoDesc {
        path: path.to_path_buf(),
        format: video::VideoFormat::of("--video", path)?,
        width: scene.image.width,
        height: scene.image.height,
        fps,
        frames,
    };
    Ok(video::Feed::start(video::Video::create(desc)?))
}

/// The video, renamed into place: the one written while rendering, or (after `--resume`) one
/// made from the folder's frames now.
fn finish_video(feed: Option<video::Feed>, opts: &DumpOptions) -> Result<Option<PathBuf>> {
    Ok(match (feed, &opts.video) {
        (Some(f), _) => Some(f.finish()?),
        (None, Some((path, fps))) => {
            Some(video::from_folder(&opts.out, path, Some(*fps), opts.progress)?.0)
        }
        (None, None) => None,
    })
}

/// Before a large dump, say how much it may write: its frames' uncompressed sizes, an upper
/// bound (PNG compresses; EXR is stored so), from 512 MiB on.
fn note_size(scene: &Scene, opts: &DumpOptions, frames: u64) {
    let size = (scene.image.width, scene.image.height);
    let mut bytes = size_bound(size, opts.format, opts.depth, frames);
    // A lossless video holds the frames again (MP4, WebM and GIF much less).
    let lossless = opts.video.as_ref().is_some_and(|(p, _)| {
        matches!(
            video::VideoFormat::of("--video", p),
            Ok(video::VideoFormat::Mkv | video::VideoFormat::Apng)
        )
    });
    if lossless {
        bytes += size_bound(size, Format::Png, false, opts.frames);
    }
    if bytes >= 512 << 20 && opts.progress != Progress::Quiet {
        crate::progress::note(&format!(
            "this dump writes up to {} ({frames} frames of {}x{} {}{}{}, uncompressed)",
            crate::memory::gib(bytes),
            scene.image.width,
            scene.image.height,
            opts.format.ext().to_uppercase(),
            if opts.depth { " with depth" } else { "" },
            if lossless {
                " and the lossless video"
            } else {
                ""
            }
        ));
    }
}

/// Bytes `frames` frames of `size` take uncompressed: RGBA8 PNG (and 16-bit depth), or RGBA32F
/// EXR (and one f32 channel of depth).
fn size_bound(size: (u32, u32), format: Format, depth: bool, frames: u64) -> u64 {
    let px = size.0 as u64 * size.1 as u64;
    let (color, z) = match format {
        Format::Png => (4, 2),
        Format::Exr => (16, 4),
    };
    frames * px * (color + if depth { z } else { 0 })
}

/// Input errors before anything is touched: frame count, range, animated lights and sweep
/// paths, and the memory the frames in flight need.
/// The frames the options select (range, shard), in order.
fn selected(opts: &DumpOptions) -> Vec<u64> {
    (0..opts.frames)
        .filter(|i| opts.range.is_none_or(|(a, b)| (a..b).contains(i)))
        .filter(|i| opts.shard.is_none_or(|(k, m)| i % m == k - 1))
        .collect()
}

fn check_options(scene: &Scene, anim: &Animation, opts: &DumpOptions) -> Result<()> {
    let n = opts.frames;
    if n == 0 {
        return Err(Error::input("--frames: expected at least 1 frame"));
    }
    if let Some((a, b)) = opts.range {
        if a >= b || b > n {
            return Err(Error::input(format!(
                "--range {a}..{b}: expected A..B with A < B <= {n} (the frame count)"
            )));
        }
    }
    if let Some(c) = opts.capture_frame.filter(|c| !selected(opts).contains(c)) {
        return Err(Error::input(format!(
            "--capture-frame {c}: not a frame this run renders (frames 0..{n}{})",
            match (opts.range, opts.shard) {
                (Some((a, b)), _) => format!(", --range {a}..{b}"),
                (_, Some((k, m))) => format!(", --shard {k}/{m}"),
                _ => String::new(),
            }
        )));
    }
    if let Some((path, fps)) = &opts.video {
        let format = video::VideoFormat::of("--video", path)?;
        if opts.range.is_some() || opts.shard.is_some() {
            return Err(Error::input(format!(
                "--video {}: a part of a dump (--range, --shard) writes no video; make it from the merged folder: litmus dump merge OUT PARTS --video {}",
                path.display(),
                path.display()
            )));
        }
        if opts.format == Format::Exr {
            return Err(Error::input(format!(
                "--video {}: the video is of the 8-bit frames; give --format png",
                path.display()
            )));
        }
        video::check_fps(*fps)?;
        video::check_target(path)?;
        // Before anything renders: a missing ffmpeg is found now, not after the frames.
        video::require(format, path)?;
    }
    for (i, _) in &anim.light_orbits {
        animate::check_light_orbit(scene, *i)?;
    }
    for sw in &anim.sweeps {
        animate::check_sweep(scene, sw)?;
    }
    // Three slots in flight and up to eight frames queued for the encoders.
    crate::footprint::Footprint {
        slots: 3 + 8,
        depth: opts.depth,
        hdr: opts.format == Format::Exr,
        ..crate::footprint::Footprint::frame(scene.image.width, scene.image.height, opts.backend)
    }
    .check(opts.gpu.max_memory)
}

/// The output directory, made if missing, without the temporary files an interrupted run left.
fn prepare_out_dir(out: &Path) -> Result<()> {
    if out.exists() && !out.is_dir() {
        return Err(Error::input(format!(
            "--out {}: exists and is not a directory",
            out.display()
        )));
    }
    std::fs::create_dir_all(out).map_err(|e| {
        Error::input(format!(
            "--out {}: cannot create the directory: {e}",
            out.display()
        ))
    })?;
    remove_temporaries(out);
    Ok(())
}

#[cfg(test)]
mod size_tests {
    #[test]
    fn the_size_bound_counts_each_frame_and_its_depth() {
        use super::{Format, size_bound};
        // The README's 240-frame EXR example: 1024x768, RGBA f32 and one f32 depth channel.
        assert_eq!(
            size_bound((1024, 768), Format::Exr, true, 240),
            240 * 786_432 * 20
        );
        assert_eq!(
            size_bound((640, 480), Format::Png, false, 10),
            10 * 307_200 * 4
        );
    }
}
