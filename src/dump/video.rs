//! A dump as a video: its frames, in order, handed to an encoder as raw RGBA as they render
//! (`dump --video FILE`), or read back from a finished folder (`dump video DIR`, `dump merge
//! --video`, and a resumed dump). MKV (FFV1, lossless), MP4 (H.264) and WebM (VP9) go through
//! an `ffmpeg` process reading the frames on a pipe, at a fixed rate, so the video is exactly
//! the sequence; APNG (lossless) and GIF (a palette a frame) are written by litmus itself.
//! Every video is written under a temporary name beside its destination and renamed when it is
//! complete: a killed dump leaves no half video under the final name.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

use crate::error::{Error, Result};

/// The containers `--video` writes, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VideoFormat {
    /// Matroska, lossless FFV1.
    Mkv,
    /// MP4, H.264 (not lossless).
    Mp4,
    /// WebM, VP9 lossless.
    Webm,
    /// Animated PNG (written by litmus, no ffmpeg).
    Apng,
    /// GIF (a 256-color palette per frame).
    Gif,
}

/// The file name extensions litmus recognizes, for messages.
pub const EXTENSIONS: &str =
    ".mkv (FFV1, lossless), .mp4 (H.264), .webm (VP9), .apng (lossless), .gif";

impl VideoFormat {
    /// The format `path`'s extension names; an input error listing them otherwise.
    pub fn of(option: &str, path: &Path) -> Result<VideoFormat> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_lowercase())
            .unwrap_or_default();
        Ok(match ext.as_str() {
            "mkv" => VideoFormat::Mkv,
            "mp4" => VideoFormat::Mp4,
            "webm" => VideoFormat::Webm,
            "apng" => VideoFormat::Apng,
            "gif" => VideoFormat::Gif,
            _ => {
                return Err(Error::input(format!(
                    "{option} {}: litmus writes videos as {EXTENSIONS}",
                    path.display()
                )));
            }
        })
    }

    /// ffmpeg's muxer and encoder arguments (None: written by litmus).
    fn ffmpeg_args(self) -> Option<&'static [&'static str]> {
        // yuv420p wants even sides: the last column and row are repeated where they are odd.
        const EVEN: &str = "pad=ceil(iw/2)*2:ceil(ih/2)*2";
        match self {
            // Range coder off and one context: FFV1's fastest settings, still lossless
            // (docs/performance.md has what each costs).
            VideoFormat::Mkv => Some(&[
                "-c:v", "ffv1", "-level", "3", "-coder", "0", "-context", "0", "-slices", "4",
                "-g", "1", "-threads", "2", "-f", "matroska",
            ]),
            VideoFormat::Mp4 => Some(&[
                "-vf",
                EVEN,
                "-c:v",
                "libx264",
                "-preset",
                "ultrafast",
                "-crf",
                "16",
                "-pix_fmt",
                "yuv420p",
                "-threads",
                "1",
                "-movflags",
                "+faststart",
                "-f",
                "mp4",
            ]),
            VideoFormat::Webm => Some(&[
                "-vf",
                EVEN,
                "-c:v",
                "libvpx-vp9",
                "-crf",
                "24",
                "-b:v",
                "0",
                "-deadline",
                "realtime",
                "-cpu-used",
                "8",
                "-row-mt",
                "1",
                "-threads",
                "2",
                "-pix_fmt",
                "yuv420p",
                "-f",
                "webm",
            ]),
            VideoFormat::Apng | VideoFormat::Gif => None,
        }
    }

    /// Whether writing the format needs ffmpeg.
    pub fn needs_ffmpeg(self) -> bool {
        self.ffmpeg_args().is_some()
    }
}

/// ffmpeg's version line, if it runs.
pub fn ffmpeg_version() -> Option<String> {
    let o = Command::new("ffmpeg")
        .args(["-hide_banner", "-version"])
        .stdin(Stdio::null())
        .output()
        .ok()?;
    let text = String::from_utf8_lossy(&o.stdout);
    // "ffmpeg version 5.1.9-0+deb12u1 Copyright (c) ...": the part before the copyright.
    let line = text.lines().next().unwrap_or("ffmpeg");
    let line = line.split(" Copyright").next().unwrap_or(line);
    o.status.success().then(|| line.to_string())
}

/// The ffmpeg a video would run: the first executable file of that name on PATH. Looked up, not
/// run: starting ffmpeg costs 50 ms (it links a hundred libraries), which a dump would wait for
/// before its first frame.
pub fn ffmpeg_on_path() -> Option<PathBuf> {
    use std::os::unix::fs::PermissionsExt;
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join("ffmpeg"))
        .find(|f| {
            std::fs::metadata(f).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
        })
}

/// A video's rate when neither the command line nor the scene (`animation.fps`) gives one.
pub const DEFAULT_FPS: f64 = 30.0;

/// An error unless `fps` is a rate a video can have.
pub fn check_fps(fps: f64) -> Result<()> {
    if !(fps.is_finite() && fps > 0.0 && fps <= 1000.0) {
        return Err(Error::input(format!(
            "--fps {fps}: expected a positive rate, at most 1000"
        )));
    }
    Ok(())
}

/// An error (runtime: something to install) unless `format` can be written here.
pub fn require(format: VideoFormat, path: &Path) -> Result<()> {
    if format.needs_ffmpeg() && ffmpeg_on_path().is_none() {
        return Err(Error::runtime(format!(
            "--video {}: writing this format needs ffmpeg, which is not on PATH: apt-get install ffmpeg (.apng and .gif need nothing)",
            path.display()
        )));
    }
    Ok(())
}

/// An error unless a video can be written at `path`: not a directory, in a folder that exists.
pub fn check_target(path: &Path) -> Result<()> {
    let shown = path.display();
    if path.is_dir() {
        return Err(Error::input(format!(
            "--video {shown}: is a directory; give a file name such as orbit.mkv"
        )));
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(Error::input(format!(
            "--video {shown}: the directory {} does not exist",
            dir.display()
        )));
    }
    Ok(())
}

/// What a video is made of.
#[derive(Clone, Debug)]
pub struct VideoDesc {
    /// The file to write.
    pub path: PathBuf,
    /// Its format.
    pub format: VideoFormat,
    /// The frames' width in pixels.
    pub width: u32,
    /// The frames' height in pixels.
    pub height: u32,
    /// Frames per second.
    pub fps: f64,
    /// Frames it will hold.
    pub frames: u64,
}

enum Encoder {
    Ffmpeg {
        child: Child,
        stdin: Option<ChildStdin>,
        stderr: std::thread::JoinHandle<String>,
    },
    Apng(png::Writer<std::io::BufWriter<std::fs::File>>),
    Gif(gif::Encoder<std::io::BufWriter<std::fs::File>>),
}

/// A video being written: frames in, then `finish` renames it into place.
pub struct Video {
    desc: VideoDesc,
    tmp: PathBuf,
    encoder: Option<Encoder>,
    written: u64,
}

/// The temporary name beside `path` (the pattern dump.rs removes after a kill).
fn temporary(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    dir.join(format!(".{name}.{}.tmp", std::process::id()))
}

/// The temporary files a killed run left for the video at `path` (`.NAME.PID.tmp`).
fn remove_stale(path: &Path) {
    let Some(name) = path.file_name().map(|n| n.to_string_lossy().into_owned()) else {
        return;
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let prefix = format!(".{name}.");
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let n = e.file_name().to_string_lossy().into_owned();
        let pid = n.strip_prefix(&prefix).and_then(|r| r.strip_suffix(".tmp"));
        if pid.is_some_and(|p| !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit())) {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// APNG's frame delay as the fraction it wants (two u16s), as close to 1/fps as they allow.
fn delay(fps: f64) -> (u16, u16) {
    let mut num = 1000u32;
    while num > 1 && fps * num as f64 > 65535.0 {
        num /= 10;
    }
    (
        num as u16,
        (fps * num as f64).round().clamp(1.0, 65535.0) as u16,
    )
}

/// ffmpeg started on `desc`, writing to `tmp`, its stdin the frames' pipe.
fn spawn_ffmpeg(desc: &VideoDesc, tmp: &Path, args: &[&str]) -> Result<Encoder> {
    let (w, h) = (desc.width, desc.height);
    let mut child = Command::new("ffmpeg")
        .args(["-hide_banner", "-loglevel", "error", "-f", "rawvideo"])
        .args(["-pix_fmt", "rgba", "-s", &format!("{w}x{h}")])
        .args(["-r", &format!("{}", desc.fps), "-i", "-"])
        .args(args)
        // No date, random segment id or version string: the same frames make the
        // same bytes (with the thread counts fixed above, on any machine).
        .args(["-fflags", "+bitexact", "-flags:v", "+bitexact"])
        .arg("-y")
        .arg(tmp)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| {
            Error::runtime(format!("cannot start ffmpeg ({e}): apt-get install ffmpeg"))
        })?;
    let stdin = child.stdin.take();
    if let Some(pipe) = &stdin {
        // A frame is megabytes: a pipe of 1 MiB (the unprivileged maximum) rather
        // than 64 KiB takes it in a few writes, not dozens of wake-ups. Best effort.
        use std::os::fd::AsRawFd;
        // SAFETY: fcntl on a descriptor this process owns; no memory is passed.
        unsafe { libc::fcntl(pipe.as_raw_fd(), libc::F_SETPIPE_SZ, 1 << 20) };
    }
    let mut pipe = child.stderr.take().expect("piped");
    let stderr = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut pipe, &mut s);
        s
    });
    Ok(Encoder::Ffmpeg {
        child,
        stdin,
        stderr,
    })
}

impl Video {
    /// Start writing the video (ffmpeg started, or the APNG file opened).
    pub fn create(desc: VideoDesc) -> Result<Video> {
        remove_stale(&desc.path);
        let tmp = temporary(&desc.path);
        let cannot = |e: std::io::Error| {
            Error::runtime(format!("cannot write {}: {e}", desc.path.display()))
        };
        let (w, h) = (desc.width, desc.height);
        let encoder = match desc.format.ffmpeg_args() {
            Some(args) => spawn_ffmpeg(&desc, &tmp, args)?,
            None => {
                let file = std::io::BufWriter::new(std::fs::File::create(&tmp).map_err(cannot)?);
                if desc.format == VideoFormat::Apng {
                    let mut e = png::Encoder::new(file, w, h);
                    e.set_color(png::ColorType::Rgba);
                    e.set_depth(png::BitDepth::Eight);
                    e.set_compression(png::Compression::Fast);
                    e.set_filter(png::Filter::Adaptive);
                    let fail = |e: png::EncodingError| Error::runtime(format!("APNG: {e}"));
                    e.set_animated(desc.frames as u32, 0).map_err(fail)?;
                    let (num, den) = delay(desc.fps);
                    e.set_frame_delay(num, den).map_err(fail)?;
                    Encoder::Apng(e.write_header().map_err(fail)?)
                } else {
                    if w > u16::MAX as u32 || h > u16::MAX as u32 {
                        return Err(Error::input(format!(
                            "--video {}: GIF frames are at most 65535 pixels a side",
                            desc.path.display()
                        )));
                    }
                    let mut g = gif::Encoder::new(file, w as u16, h as u16, &[])
                        .map_err(|e| Error::runtime(format!("GIF: {e}")))?;
                    g.set_repeat(gif::Repeat::Infinite)
                        .map_err(|e| Error::runtime(format!("GIF: {e}")))?;
                    Encoder::Gif(g)
                }
            }
        };
        Ok(Video {
            desc,
            tmp,
            encoder: Some(encoder),
            written: 0,
        })
    }

    /// The next frame: width * height * 4 bytes of RGBA, rows top to bottom.
    pub fn frame(&mut self, rgba: &[u8]) -> Result<()> {
        let fps = self.desc.fps;
        let (w, h) = (self.desc.width, self.desc.height);
        match self.encoder.as_mut().expect("not finished") {
            Encoder::Ffmpeg { stdin, .. } => {
                let wrote = stdin.as_mut().expect("open until finish").write_all(rgba);
                if let Err(e) = wrote {
                    // ffmpeg ended early: what it said is the reason (a full disk, a bad option).
                    let Some(Encoder::Ffmpeg { child, stderr, .. }) = self.encoder.take() else {
                        unreachable!("matched above")
                    };
                    let said = ended(child, stderr);
                    return Err(Error::runtime(format!(
                        "ffmpeg stopped taking frames ({e}){said}"
                    )));
                }
            }
            Encoder::Apng(w) => w
                .write_image_data(rgba)
                .map_err(|e| Error::runtime(format!("APNG: {e}")))?,
            Encoder::Gif(g) => {
                let mut pixels = rgba.to_vec();
                let mut frame = gif::Frame::from_rgba_speed(w as u16, h as u16, &mut pixels, 10);
                // GIF counts in hundredths of a second.
                frame.delay = (100.0 / fps).round().clamp(1.0, 65535.0) as u16;
                g.write_frame(&frame)
                    .map_err(|e| Error::runtime(format!("GIF: {e}")))?;
            }
        }
        self.written += 1;
        Ok(())
    }

    /// End the video and rename it into place; its path.
    pub fn finish(mut self) -> Result<PathBuf> {
        let encoder = self.encoder.take().expect("finished once");
        let done = match encoder {
            Encoder::Ffmpeg {
                mut child,
                stdin,
                stderr,
            } => {
                drop(stdin);
                let status = child
                    .wait()
                    .map_err(|e| Error::runtime(format!("ffmpeg: {e}")))?;
                let said = stderr.join().unwrap_or_default();
                if status.success() {
                    Ok(())
                } else {
                    Err(Error::runtime(format!(
                        "ffmpeg failed ({status}){}",
                        one_line(&said)
                    )))
                }
            }
            Encoder::Apng(w) => w.finish().map_err(|e| Error::runtime(format!("APNG: {e}"))),
            Encoder::Gif(g) => g
                .into_inner()
                .map_err(|e| Error::runtime(format!("GIF: {e}")))
                .and_then(|mut f| f.flush().map_err(|e| Error::runtime(format!("GIF: {e}")))),
        };
        done?;
        if self.written != self.desc.frames {
            return Err(Error::runtime(format!(
                "internal: {} frames for a video of {}",
                self.written, self.desc.frames
            )));
        }
        std::fs::rename(&self.tmp, &self.desc.path).map_err(|e| {
            Error::runtime(format!("cannot write {}: {e}", self.desc.path.display()))
        })?;
        Ok(self.desc.path.clone())
    }
}

impl Drop for Video {
    fn drop(&mut self) {
        // Not finished (an error on the way): no half video stays behind.
        if let Some(Encoder::Ffmpeg { mut child, .. }) = self.encoder.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
        let _ = std::fs::remove_file(&self.tmp);
    }
}

/// Wait for an ffmpeg that stopped early; what it printed, as `: ...` on one line.
fn ended(mut child: std::process::Child, stderr: std::thread::JoinHandle<String>) -> String {
    let _ = child.kill();
    let status = child.wait().map(|s| format!(", {s}")).unwrap_or_default();
    let said = stderr.join().unwrap_or_default();
    format!("{status}{}", one_line(&said))
}

/// ffmpeg's messages joined into one line (the error format is one line), after `: `.
fn one_line(said: &str) -> String {
    let lines: Vec<&str> = said
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    if lines.is_empty() {
        String::new()
    } else {
        format!(": {}", lines.join("; "))
    }
}

/// A video written on a thread of its own, fed frames in order as they render: a slow encoder
/// holds the renderer back by a few frames at most.
pub struct Feed {
    tx: Option<std::sync::mpsc::SyncSender<Message>>,
    handle: Option<std::thread::JoinHandle<Result<PathBuf>>>,
}

/// What the dump says to the encoder thread: a video is complete only when told so, so a dump
/// that stops on an error (the channel closed without `Finish`) leaves no video behind.
enum Message {
    Frame(Vec<u8>),
    Finish,
}

impl Feed {
    /// Write the video's frames on a thread of their own.
    pub fn start(mut video: Video) -> Feed {
        let (tx, rx) = std::sync::mpsc::sync_channel::<Message>(3);
        let handle = std::thread::spawn(move || {
            for message in rx {
                match message {
                    Message::Frame(frame) => video.frame(&frame)?,
                    Message::Finish => return video.finish(),
                }
            }
            // Dropped: `video`'s Drop removes the temporary file.
            Err(Error::runtime("the dump stopped before its last frame"))
        });
        Feed {
            tx: Some(tx),
            handle: Some(handle),
        }
    }

    /// The next frame's RGBA; an encoder that failed says why.
    pub fn send(&mut self, rgba: Vec<u8>) -> Result<()> {
        let sent = self
            .tx
            .as_ref()
            .expect("open until finish")
            .send(Message::Frame(rgba));
        if sent.is_err() {
            // The thread ended early: its error.
            self.tx = None;
            return match self.handle.take().map(|h| h.join()) {
                Some(Ok(Err(e))) => Err(e),
                _ => Err(Error::runtime("the video encoder stopped")),
            };
        }
        Ok(())
    }

    /// Every frame sent: the video, renamed into place.
    pub fn finish(mut self) -> Result<PathBuf> {
        if let Some(tx) = self.tx.take() {
            // A thread that already ended reports its error at the join below.
            let _ = tx.send(Message::Finish);
        }
        match self.handle.take().map(|h| h.join()) {
            Some(Ok(r)) => r,
            _ => Err(Error::runtime("the video encoder stopped")),
        }
    }
}

impl Drop for Feed {
    fn drop(&mut self) {
        // Not finished: the thread sees the channel close without `Finish` and leaves nothing.
        drop(self.tx.take());
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

/// The fingerprint of the dump folder `dir`, or what is wrong with the folder.
fn read_folder(dir: &Path) -> Result<super::fingerprint::Fingerprint> {
    if !dir.is_dir() {
        return Err(Error::input(format!(
            "{}: no such folder (give the --out folder of a finished or merged `litmus dump`)",
            dir.display()
        )));
    }
    if !dir.join("dump.json").is_file() {
        return Err(Error::input(format!(
            "{}: not a litmus dump folder (no dump.json)",
            dir.display()
        )));
    }
    super::fingerprint::Fingerprint::read(dir)
}

/// The PNG files of frames 0..frames of `dir`, in order, each listed in frames.csv with the
/// SHA-256 SHA256SUMS gives and its file matching it; an error naming the frames that are not.
fn checked_frames(dir: &Path, frames: u64) -> Result<Vec<String>> {
    let text = crate::shard::read_part(dir, "frames.csv")?;
    let header = text.lines().next().unwrap_or_default();
    let rows = super::valid_rows(dir, header);
    let sums_text = crate::shard::read_part(dir, super::SUMS)?;
    let sums: std::collections::HashMap<&str, &str> = sums_text
        .lines()
        .filter_map(|l| l.split_once("  "))
        .map(|(h, n)| (n, h))
        .collect();
    let mut bad = Vec::new();
    let mut files = Vec::new();
    for i in 0..frames {
        let ok = rows.get(&i).and_then(|row| {
            let f: Vec<&str> = row.split(',').collect();
            (sums.get(f[1]) == Some(&f[2])).then(|| f[1].to_string())
        });
        match ok {
            Some(name) if name.ends_with(".png") => files.push(name),
            Some(name) => {
                return Err(Error::input(format!(
                    "{}: the frames are {name} and the like; a video is made of 8-bit PNG frames",
                    dir.display()
                )));
            }
            None => bad.push(i),
        }
    }
    if !bad.is_empty() {
        let shown: Vec<String> = bad.iter().take(8).map(|i| i.to_string()).collect();
        let more = if bad.len() > 8 { ", ..." } else { "" };
        return Err(Error::input(format!(
            "{}: {} of its {frames} frames are missing or do not match SHA256SUMS (frames {}{more}); finish the dump with `litmus dump --resume` first",
            dir.display(),
            bad.len(),
            shown.join(", ")
        )));
    }
    Ok(files)
}

/// The video of the finished (or merged) dump in `dir`, after checking it: every frame of the
/// sequence listed in frames.csv, its file's SHA-256 that of SHA256SUMS and of its row. A
/// missing or damaged frame is refused, naming the first few. Returns the video, its frame
/// count and its rate.
pub fn from_folder(
    dir: &Path,
    path: &Path,
    fps: Option<f64>,
    progress: super::Progress,
) -> Result<(PathBuf, u64, f64)> {
    let format = VideoFormat::of("--video", path)?;
    check_target(path)?;
    if let Some(f) = fps {
        check_fps(f)?;
    }
    require(format, path)?;
    let print = read_folder(dir)?;
    // The scene's rate, as the dump recorded it, unless the command line gives one.
    let fps = fps
        .or(print.fps.as_deref().and_then(|f| f.parse().ok()))
        .unwrap_or(DEFAULT_FPS);
    let files = checked_frames(dir, print.frames)?;
    let mut bar = crate::progress::Bar::new(
        files.len() as u64,
        "video",
        "frames",
        progress == super::Progress::Auto,
        false,
    );
    let mut video: Option<Video> = None;
    for name in &files {
        let bytes = super::read_frame(&dir.join(name))?;
        let img = crate::pixels::decode_png(&bytes).map_err(|e| {
            Error::input(format!(
                "{}: not a readable PNG: {e}",
                dir.join(name).display()
            ))
        })?;
        if video.is_none() {
            video = Some(Video::create(VideoDesc {
                path: path.to_path_buf(),
                format,
                width: img.width,
                height: img.height,
                fps,
                frames: files.len() as u64,
            })?);
        }
        video.as_mut().expect("made above").frame(&img.pixels)?;
        bar.inc("");
    }
    bar.finish();
    let video = video.ok_or_else(|| Error::input(format!("{}: no frames", dir.display())))?;
    Ok((video.finish()?, files.len() as u64, fps))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_come_from_the_extension() {
        assert_eq!(
            VideoFormat::of("--video", Path::new("a.MKV")).unwrap(),
            VideoFormat::Mkv
        );
        assert_eq!(
            VideoFormat::of("--video", Path::new("a.apng")).unwrap(),
            VideoFormat::Apng
        );
        let e = VideoFormat::of("--video", Path::new("a.avi"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--video a.avi: litmus writes videos as .mkv"),
            "{e}"
        );
        assert!(!VideoFormat::Gif.needs_ffmpeg() && VideoFormat::Webm.needs_ffmpeg());
    }

    #[test]
    fn apng_delays_are_the_rate_as_two_u16s() {
        assert_eq!(delay(30.0), (1000, 30000));
        assert_eq!(delay(24.0), (1000, 24000));
        assert_eq!(delay(120.0), (100, 12000));
        assert_eq!(delay(29.97), (1000, 29970));
    }
}
