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

mod fingerprint;
mod merge;
pub mod video;

pub use merge::merge;

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::time::Instant;

pub use crate::backend::Backend;
use crate::backend::{self, GpuOptions};
use crate::error::{Error, Result};
use crate::gpu::{RenderDesc, Renderer};
use crate::pixels::{Rgba8, write_atomic, write_complete};
use crate::scene::animate::{self, Animation};
use crate::scene::{Prepared, Scene};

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

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// A bar on a terminal, one summary line otherwise.
    Auto,
    Quiet,
}

pub struct DumpOptions {
    pub frames: u64,
    pub out: PathBuf,
    pub format: Format,
    pub depth: bool,
    pub backend: Backend,
    pub resume: bool,
    /// Remove a dump already in `out` first (litmus's own files only).
    pub force: bool,
    /// Frames A..B (B excluded).
    pub range: Option<(u64, u64)>,
    /// (K, N), 1-based K: frames with index % N == K - 1.
    pub shard: Option<(u64, u64)>,
    pub progress: Progress,
    /// Capture this frame with RenderDoc (into `gpu.capture`).
    pub capture_frame: Option<u64>,
    pub gpu: GpuOptions,
    /// Overlap rendering, readback and encoding (false: the serial loop, for comparison).
    pub pipelined: bool,
    /// `--video FILE`: the frames also as a video, at this rate.
    pub video: Option<(PathBuf, f64)>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct DumpReport {
    /// The video written, if `--video` asked for one.
    pub video: Option<PathBuf>,
    pub rendered: u64,
    pub skipped: u64,
    pub seconds: f64,
    /// The device's pipeline statistics, summed over the frames rendered (GPU backend).
    pub gpu_stats: Option<crate::gpu::PipelineStats>,
    /// The CPU model's counters, summed over the frames rendered (CPU backend).
    pub cpu_stats: Option<crate::cpu::Stats>,
}

impl DumpReport {
    pub fn fps(&self) -> f64 {
        self.rendered as f64 / self.seconds.max(1e-9)
    }
}

/// Name of frame i's file, zero-padded to the width of the frame count.
pub fn frame_name(prefix: &str, i: u64, frames: u64, ext: &str) -> String {
    let width = frames.to_string().len();
    format!("{prefix}_{i:0width$}.{ext}")
}

pub use crate::pixels::fnv1a;

/// A file's SHA-256 in hex, as frames.csv and SHA256SUMS hold it (so `sha256sum -c` checks a dump).
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    let digest = sha2::Sha256::digest(bytes);
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA256SUMS: every file frames.csv lists, in `sha256sum`'s format (hash, two spaces, name),
/// sorted by name.
fn write_sums(out: &Path, header: &str, rows: &BTreeMap<u64, String>) -> Result<()> {
    let depth = header.contains(",depth_file,");
    let mut sums: Vec<(String, String)> = Vec::new();
    for line in rows.values() {
        let f: Vec<&str> = line.split(',').collect();
        sums.push((f[1].to_string(), f[2].to_string()));
        if depth {
            sums.push((f[3].to_string(), f[4].to_string()));
        }
    }
    sums.sort();
    let text: String = sums.iter().map(|(n, h)| format!("{h}  {n}\n")).collect();
    write_atomic(&out.join(SUMS), text.as_bytes())
}

/// The checksum file beside frames.csv.
pub const SUMS: &str = "SHA256SUMS";

/// A 16-bit grayscale PNG of depth in [0, 1] (0 near, 65535 the far plane / background).
pub fn encode_depth_png(depth: &[f32], width: u32, height: u32) -> Result<Vec<u8>> {
    let words: Vec<u16> = depth
        .iter()
        .map(|d| (d.clamp(0.0, 1.0) * 65535.0).round() as u16)
        .collect();
    crate::pixels::encode_png(
        bytemuck::cast_slice(&words),
        width,
        height,
        png::ColorType::Grayscale,
        png::BitDepth::Sixteen,
    )
}

/// A float image as OpenEXR (RGBA, or RGB when `channels` is 3).
pub fn encode_exr(data: &[f32], width: u32, height: u32, channels: usize) -> Result<Vec<u8>> {
    use exr::prelude::{Image, SpecificChannels, Vec2, WritableImage};
    let w = width as usize;
    let size = (w, height as usize);
    let at = |p: Vec2<usize>| (p.1 * w + p.0) * channels;
    let mut out = std::io::Cursor::new(Vec::new());
    let written = if channels == 4 {
        let pixels = SpecificChannels::rgba(|p: Vec2<usize>| {
            let i = at(p);
            (data[i], data[i + 1], data[i + 2], data[i + 3])
        });
        Image::from_channels(size, pixels)
            .write()
            .to_buffered(&mut out)
    } else {
        let pixels = SpecificChannels::rgb(|p: Vec2<usize>| {
            let i = at(p);
            (data[i], data[i + 1], data[i + 2])
        });
        Image::from_channels(size, pixels)
            .write()
            .to_buffered(&mut out)
    };
    written.map_err(|e| Error::runtime(format!("EXR encoding failed: {e}")))?;
    Ok(out.into_inner())
}

/// A depth buffer as OpenEXR with one float channel, `Z` (OpenEXR's name for depth).
pub fn encode_exr_depth(depth: &[f32], width: u32, height: u32) -> Result<Vec<u8>> {
    use exr::prelude::{Image, SpecificChannels, Vec2, WritableImage};
    let w = width as usize;
    let pixels = SpecificChannels::build()
        .with_channel("Z")
        .with_pixel_fn(|p: Vec2<usize>| (depth[p.1 * w + p.0],));
    let image = Image::from_channels((w, height as usize), pixels);
    let mut out = std::io::Cursor::new(Vec::new());
    image
        .write()
        .to_buffered(&mut out)
        .map_err(|e| Error::runtime(format!("EXR encoding failed: {e}")))?;
    Ok(out.into_inner())
}

/// The first RGB(A) layer of an OpenEXR file as RGBA floats (alpha 1 where it has none), with
/// its width and height.
pub fn decode_exr_rgba(bytes: &[u8]) -> exr::error::Result<(u32, u32, Vec<f32>)> {
    use exr::prelude::{ReadChannels, ReadLayers, Vec2, read};
    use std::borrow::Cow;
    // The headers first: a small file may declare a huge image, refused before allocating
    // (the decoded image may take what an image file may, files.rs).
    let meta = exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(bytes), false)?;
    let limit = crate::files::Kind::Image.bound().0 as u128;
    for h in &meta.headers {
        let (w, hh) = (h.layer_size.0 as u128, h.layer_size.1 as u128);
        if w * hh * 16 > limit {
            return Err(exr::error::Error::Invalid(Cow::Owned(format!(
                "declares a {w}x{hh} image, over the {} MiB an image may take",
                limit >> 20
            ))));
        }
    }
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |size: Vec2<usize>, _| (size.0, vec![0.0f32; size.0 * size.1 * 4]),
            |(w, px): &mut (usize, Vec<f32>),
             p: Vec2<usize>,
             (r, g, b, a): (f32, f32, f32, f32)| {
                let i = (p.1 * *w + p.0) * 4;
                px[i..i + 4].copy_from_slice(&[r, g, b, a]);
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))?;
    let size = image.layer_data.size;
    let (_, pixels) = image.layer_data.channel_data.pixels;
    Ok((size.0 as u32, size.1 as u32, pixels))
}

/// One manifest row.
#[derive(Clone, Debug, PartialEq)]
struct Row {
    index: u64,
    line: String,
}

/// The manifest's columns and values (frames.csv).
struct Manifest;

impl Manifest {
    fn header(anim: &Animation, depth: bool) -> String {
        let mut h = String::from("index,file,sha256");
        if depth {
            h += ",depth_file,depth_sha256";
        }
        for (name, _) in anim.values(0.0) {
            h += &format!(",{name}");
        }
        h
    }

    /// The row for frame i (without the file hashes, which come after writing).
    fn values(anim: &Animation, t: f32) -> String {
        anim.values(t)
            .iter()
            .map(|(_, v)| format!(",{v}"))
            .collect()
    }
}

struct Job {
    index: u64,
    image: Rgba8,
    /// Unclamped RGBA (EXR).
    hdr: Option<Vec<f32>>,
    depth: Option<Vec<f32>>,
}

/// Encode and write one frame (and its depth); returns its manifest row.
fn write_frame(out: &Path, frames: u64, format: Format, job: &Job, values: &str) -> Result<Row> {
    let (w, h) = (job.image.width, job.image.height);
    let name = frame_name("frame", job.index, frames, format.ext());
    let bytes = match (&job.hdr, format) {
        (Some(hdr), Format::Exr) => encode_exr(hdr, w, h, 4)?,
        _ => job.image.encode_png()?,
    };
    write_complete(&out.join(&name), &bytes)?;
    let mut line = format!("{},{name},{}", job.index, sha256_hex(&bytes));
    if let Some(d) = &job.depth {
        let dname = frame_name("depth", job.index, frames, format.ext());
        let bytes = match format {
            Format::Png => encode_depth_png(d, w, h)?,
            Format::Exr => encode_exr_depth(d, w, h)?,
        };
        write_complete(&out.join(&dname), &bytes)?;
        line += &format!(",{dname},{}", sha256_hex(&bytes));
    }
    line += values;
    Ok(Row {
        index: job.index,
        line,
    })
}

/// Rows of an existing manifest whose files are complete and match (for --resume).
pub(crate) fn valid_rows(out: &Path, header: &str) -> BTreeMap<u64, String> {
    let mut rows = BTreeMap::new();
    let Ok(text) = std::fs::read_to_string(out.join("frames.csv")) else {
        return rows;
    };
    let mut lines = text.lines();
    if lines.next() != Some(header) {
        return rows; // another animation: nothing can be reused
    }
    let columns = header.split(',').count();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != columns {
            continue;
        }
        let Ok(index) = f[0].parse::<u64>() else {
            continue;
        };
        let file_ok = |name: &str, hash: &str| {
            !name.contains('/')
                && std::fs::read(out.join(name)).is_ok_and(|b| sha256_hex(&b) == hash)
        };
        if !file_ok(f[1], f[2]) || (header.contains(",depth_file,") && !file_ok(f[3], f[4])) {
            continue;
        }
        rows.insert(index, line.to_string());
    }
    rows
}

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
    note_size(scene, opts, todo.len() as u64);
    let base = crate::scene::prepare(scene)?;
    // The video is written as the frames render; a resumed dump, whose first frames are on
    // disk already, makes it from the folder at the end.
    let mut feed = match &opts.video {
        Some((path, fps)) if skipped == 0 => Some(video::Feed::start(video::Video::create(
            video::VideoDesc {
                path: path.clone(),
                format: video::VideoFormat::of("--video", path)?,
                width: scene.image.width,
                height: scene.image.height,
                fps: *fps,
                frames: n,
            },
        )?)),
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
    // The final manifest: every completed frame, sorted by index.
    let mut text = header.clone();
    text.push('\n');
    for line in done.values() {
        text += line;
        text.push('\n');
    }
    write_atomic(&manifest_path, text.as_bytes())?;
    write_sums(out, &header, &done)?;
    let video = match (feed, &opts.video) {
        (Some(f), _) => Some(f.finish()?),
        (None, Some((path, fps))) => {
            Some(video::from_folder(out, path, Some(*fps), opts.progress)?.0)
        }
        (None, None) => None,
    };
    Ok(DumpReport {
        video,
        rendered: todo.len() as u64,
        skipped,
        seconds: start.elapsed().as_secs_f64(),
        gpu_stats: totals.gpu,
        cpu_stats: totals.cpu,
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
        eprintln!(
            "litmus: note: this dump writes up to {} ({frames} frames of {}x{} {}{}{}, uncompressed)",
            crate::render::gib(bytes),
            scene.image.width,
            scene.image.height,
            opts.format.ext().to_uppercase(),
            if opts.depth { " with depth" } else { "" },
            if lossless {
                " and the lossless video"
            } else {
                ""
            }
        );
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
    crate::render::Footprint {
        slots: 3 + 8,
        depth: opts.depth,
        hdr: opts.format == Format::Exr,
        ..crate::render::Footprint::frame(scene.image.width, scene.image.height, opts.backend)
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

/// The journal: valid old rows first, then (appended as frames complete) one line per frame.
fn open_journal(path: &Path, header: &str, done: &BTreeMap<u64, String>) -> Result<std::fs::File> {
    let mut journal = String::from(header);
    journal.push('\n');
    for line in done.values() {
        journal += line;
        journal.push('\n');
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    write_atomic(path, journal.as_bytes()).map_err(|e| match e {
        Error::Runtime(m) => Error::input(format!("--out {}: not writable: {m}", dir.display())),
        e => e,
    })?;
    std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(|e| Error::runtime(format!("{}: {e}", path.display())))
}

/// Encoder threads behind a bounded queue (none when not pipelined: frames are then encoded
/// inline). Returns the queue's sender, the receiver of finished rows, and the threads.
#[allow(clippy::type_complexity)]
fn spawn_encoders(
    opts: &DumpOptions,
    out: &Path,
    n: u64,
) -> (
    Option<SyncSender<(Job, String)>>,
    Receiver<Result<Row>>,
    Vec<std::thread::JoinHandle<()>>,
) {
    let encoders = if opts.pipelined {
        std::thread::available_parallelism()
            .map_or(2, |n| n.get())
            .clamp(1, 4)
    } else {
        0
    };
    let (job_tx, job_rx) = sync_channel::<(Job, String)>(encoders * 2);
    let job_rx = Arc::new(std::sync::Mutex::new(job_rx));
    let (row_tx, row_rx) = std::sync::mpsc::channel::<Result<Row>>();
    let format = opts.format;
    let handles = (0..encoders)
        .map(|_| {
            let (rx, tx, out) = (job_rx.clone(), row_tx.clone(), out.to_path_buf());
            std::thread::spawn(move || {
                loop {
                    let next = rx.lock().unwrap_or_else(|p| p.into_inner()).recv();
                    let Ok((job, values)) = next else { break };
                    if tx
                        .send(write_frame(&out, n, format, &job, &values))
                        .is_err()
                    {
                        break;
                    }
                }
            })
        })
        .collect();
    (opts.pipelined.then_some(job_tx), row_rx, handles)
}

/// The animated scene's frames.
struct Frames<'a> {
    scene: &'a Scene,
    anim: &'a Animation,
    base: &'a Prepared,
    n: u64,
}

impl Frames<'_> {
    fn at(&self, i: u64) -> Result<Prepared> {
        let t = self.anim.frame_t(i, self.n);
        self.base
            .with_scene(&animate::apply(self.scene, self.anim, t))
    }

    /// The animated values of frame i, for its journal row.
    fn values(&self, i: u64) -> String {
        Manifest::values(self.anim, self.anim.frame_t(i, self.n))
    }
}

/// Counters summed over the frames rendered.
#[derive(Default)]
struct Totals {
    gpu: Option<crate::gpu::PipelineStats>,
    cpu: Option<crate::cpu::Stats>,
}

/// The frames to render, and how.
struct Work<'a> {
    frames: &'a Frames<'a>,
    todo: &'a [u64],
    opts: &'a DumpOptions,
}

impl Work<'_> {
    /// The frames on the CPU model, one after another.
    fn on_cpu(&self, sink: &mut Sink, totals: &mut Totals) -> Result<()> {
        let (frames, opts) = (self.frames, self.opts);
        for &i in self.todo {
            let frame = frames.at(i)?;
            let (image, hdr, depth, stats) = if opts.format == Format::Exr {
                let (hdr, depth, st) = crate::cpu::render_hdr(&frame);
                let pixels = hdr.iter().map(|&x| crate::pixels::unorm8(x)).collect();
                let image = Rgba8 {
                    width: frame.scene.image.width,
                    height: frame.scene.image.height,
                    pixels,
                };
                (image, Some(hdr), depth, st)
            } else {
                let (image, depth, st) = crate::cpu::render_with_stats(&frame);
                (image, None, depth, st)
            };
            totals.cpu.get_or_insert_with(Default::default).add(&stats);
            let job = Job {
                index: i,
                image,
                hdr,
                depth: opts.depth.then_some(depth),
            };
            sink.push(job, frames.values(i))?;
        }
        Ok(())
    }

    /// The frames on the Vulkan device, with up to three in flight (one when not pipelined): a
    /// slot's frame is collected just before the slot is submitted again.
    fn on_gpu(
        &self,
        session: &mut backend::Session,
        sink: &mut Sink,
        totals: &mut Totals,
    ) -> Result<()> {
        let (frames, opts) = (self.frames, self.opts);
        let slots = if opts.pipelined { 3 } else { 1 };
        let desc = RenderDesc {
            slots,
            depth: opts.depth,
            hdr: opts.format == Format::Exr,
            ..RenderDesc::single(frames.scene)
        };
        session.renderer(frames.base, &desc)?;
        let mut in_flight: std::collections::VecDeque<(usize, u64)> = Default::default();
        for (k, &i) in self.todo.iter().enumerate() {
            let slot = k % slots;
            // The captured frame alone between the capture's start and end: the frames before
            // it finished first, the ones after it submitted after.
            let capture = opts.capture_frame == Some(i);
            let r = session.current_renderer().expect("made above");
            if in_flight.len() == slots || capture {
                while let Some((s, j)) = in_flight.pop_front() {
                    collect_into(r, s, j, sink, &mut totals.gpu, frames.values(j))?;
                    if !capture {
                        break;
                    }
                }
            }
            if capture && !session.capture_start() {
                return Err(Error::runtime(
                    "internal: --capture-frame without a capture",
                ));
            }
            let r = session.current_renderer().expect("made above");
            r.submit(slot, &frames.at(i)?)?;
            if capture {
                collect_into(r, slot, i, sink, &mut totals.gpu, frames.values(i))?;
                session.capture_finish()?;
            } else {
                in_flight.push_back((slot, i));
            }
        }
        let r = session.current_renderer().expect("made above");
        while let Some((s, j)) = in_flight.pop_front() {
            collect_into(r, s, j, sink, &mut totals.gpu, frames.values(j))?;
        }
        Ok(())
    }
}

/// Wait for the frame in `slot` (frame index `index`) and hand it to the encoders.
fn collect_into(
    r: &mut Renderer,
    slot: usize,
    index: u64,
    sink: &mut Sink,
    total: &mut Option<crate::gpu::PipelineStats>,
    values: String,
) -> Result<()> {
    let o = r.collect(slot)?;
    add_gpu(total, o.stats);
    sink.push(
        Job {
            index,
            image: o.image,
            hdr: o.hdr,
            depth: o.depth,
        },
        values,
    )
}

fn add_gpu(total: &mut Option<crate::gpu::PipelineStats>, s: Option<crate::gpu::PipelineStats>) {
    if let Some(s) = s {
        let t = total.get_or_insert_with(Default::default);
        t.vertex_invocations += s.vertex_invocations;
        t.clipping_invocations += s.clipping_invocations;
        t.clipping_primitives += s.clipping_primitives;
        t.fragment_invocations += s.fragment_invocations;
    }
}

/// Where finished frames go: the encoder queue (or inline encoding), then the journal.
struct Sink<'a> {
    tx: Option<SyncSender<(Job, String)>>,
    rows: Receiver<Result<Row>>,
    journal: &'a mut std::fs::File,
    done: &'a mut BTreeMap<u64, String>,
    bar: &'a mut Bar,
    out: &'a Path,
    frames: u64,
    format: Format,
    /// Rows appended since the journal was last synced.
    unsynced: u32,
    /// The video being written as the frames render, in order.
    video: Option<&'a mut video::Feed>,
}

/// Frames between syncs of the journal (see `Sink::checkpoint`).
const CHECKPOINT: u32 = 32;

impl Sink<'_> {
    fn push(&mut self, job: Job, values: String) -> Result<()> {
        if let Some(v) = self.video.as_mut() {
            v.send(job.image.pixels.clone())?;
        }
        match &self.tx {
            Some(tx) => {
                tx.send((job, values))
                    .map_err(|_| Error::runtime("an encoder thread stopped"))?;
                while let Ok(row) = self.rows.try_recv() {
                    self.record(row?)?;
                }
                Ok(())
            }
            None => {
                let row = write_frame(self.out, self.frames, self.format, &job, &values)?;
                self.record(row)
            }
        }
    }

    fn record(&mut self, row: Row) -> Result<()> {
        writeln!(self.journal, "{}", row.line)
            .map_err(|e| Error::runtime(format!("cannot append to frames.csv: {e}")))?;
        self.done.insert(row.index, row.line);
        self.bar.tick();
        self.unsynced += 1;
        if self.unsynced >= CHECKPOINT {
            self.checkpoint()?;
        }
        Ok(())
    }

    /// Make the journal and the renames so far durable: one sync per CHECKPOINT frames rather
    /// than one per file (about 5 ms a frame here). Frames are written without a sync
    /// (`write_complete`); a power cut can lose a journaled file's data, which `--resume`
    /// sees by its hash and renders again.
    fn checkpoint(&mut self) -> Result<()> {
        self.unsynced = 0;
        self.journal
            .sync_data()
            .and_then(|()| std::fs::File::open(self.out)?.sync_all())
            .map_err(|e| Error::runtime(format!("cannot sync {}: {e}", self.out.display())))
    }

    /// Close the queue and record what the encoders still finish.
    fn finish(&mut self) -> Result<()> {
        drop(self.tx.take());
        let mut first_error = None;
        while let Ok(row) = self.rows.recv() {
            match row {
                Ok(r) => self.record(r)?,
                Err(e) => {
                    first_error.get_or_insert(e);
                }
            }
        }
        match first_error {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

/// Remove temporary files an interrupted run left (`.NAME.PID.tmp`).
fn remove_temporaries(out: &Path) {
    if let Ok(entries) = std::fs::read_dir(out) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with('.')
                && name.ends_with(".tmp")
                && (name.contains("frame_")
                    || name.contains("depth_")
                    || name.contains("frames.csv"))
            {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// The dump's progress: frames, rate and ETA on a terminal; nothing otherwise (the summary line
/// says it at the end).
struct Bar(crate::progress::Bar);

impl Bar {
    fn new(total: u64, mode: Progress) -> Bar {
        Bar(crate::progress::Bar::new(
            total,
            "dump",
            "frames",
            mode == Progress::Auto,
            false,
        ))
    }

    fn tick(&mut self) {
        self.0.inc("");
    }

    fn finish(&mut self) {
        self.0.finish();
    }
}
