//! `dump --video` and `dump video`: each format holds the dump's frames (MKV and APNG exactly,
//! MP4, WebM and GIF within a stated PSNR, with the frame count, size and rate asked); a killed
//! and resumed dump, and merged shards, give the video of one uninterrupted run; a format that
//! needs ffmpeg fails before rendering where there is none; a damaged frame is refused.

use crate::common;

use crate::common::{litmus_in as litmus, text};

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::temp_dir;
use litmus::pixels::Rgba8;

const SCENE: &str = "[image]\nwidth = 96\nheight = 72\n[[light]]\ntype = \"point\"\nposition = [1, 2, 3]\n[material.m]\ndiffuse = [0.8, 0.3, 0.2]\nspecular = [0.6, 0.6, 0.6]\nshininess = 20\n[[object]]\nmesh = { torus = { rings = 24, sides = 12, minor_radius = 0.4 } }\nmaterial = \"m\"\nrotate = [60, 0, 0]\n";

fn ffmpeg_present() -> bool {
    common::require(
        common::on_path("ffmpeg").is_some() && common::on_path("ffprobe").is_some(),
        "ffmpeg and ffprobe",
        "apt-get install ffmpeg",
    )
}

fn setup(tag: &str) -> crate::common::TempDir {
    let dir = temp_dir(tag);
    std::fs::write(dir.join("s.toml"), SCENE).unwrap();
    dir
}

/// A dump's PNG frames, in order.
fn frames(dir: &Path) -> Vec<Rgba8> {
    let mut names: Vec<PathBuf> = common::walk(dir)
        .into_iter()
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy();
            n.starts_with("frame_") && n.ends_with(".png")
        })
        .collect();
    names.sort();
    names.iter().map(|p| Rgba8::read_png(p).unwrap()).collect()
}

/// A video's frames as ffmpeg decodes them to RGBA.
fn decoded(video: &Path, w: u32, h: u32) -> Vec<Rgba8> {
    let o = Command::new("ffmpeg")
        .args(["-hide_banner", "-loglevel", "error", "-i"])
        .arg(video)
        .args(["-f", "rawvideo", "-pix_fmt", "rgba", "-"])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let size = (w * h * 4) as usize;
    assert_eq!(o.stdout.len() % size, 0, "whole frames");
    o.stdout
        .chunks_exact(size)
        .map(|c| Rgba8 {
            width: w,
            height: h,
            pixels: c.to_vec(),
        })
        .collect()
}

/// ffprobe's frame count, size and rate of the first video stream.
fn probe(video: &Path) -> (u64, u32, u32, String) {
    let o = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=nb_read_frames,width,height,r_frame_rate",
        ])
        .args(["-of", "csv=p=0"])
        .arg(video)
        .output()
        .unwrap();
    let line = String::from_utf8_lossy(&o.stdout).trim().to_string();
    let f: Vec<&str> = line.split(',').collect();
    (
        f[3].parse().unwrap(),
        f[0].parse().unwrap(),
        f[1].parse().unwrap(),
        f[2].to_string(),
    )
}

/// PSNR of `a` against `b` over the color channels, dB.
fn psnr(a: &Rgba8, b: &Rgba8) -> f64 {
    let mut sum = 0.0;
    let mut n = 0.0;
    for (p, q) in a.pixels.chunks_exact(4).zip(b.pixels.chunks_exact(4)) {
        for c in 0..3 {
            let d = p[c] as f64 - q[c] as f64;
            sum += d * d;
            n += 1.0;
        }
    }
    let mse = sum / n;
    if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (255.0f64 * 255.0 / mse).log10()
    }
}

const DUMP: [&str; 6] = ["dump", "s.toml", "--frames", "24", "--orbit", "360"];
/// The same with 60 frames (a run long enough to kill part-way).
const LONG: [&str; 6] = ["dump", "s.toml", "--frames", "60", "--orbit", "360"];

#[test]
fn every_format_holds_the_dumps_frames() {
    if !ffmpeg_present() {
        return;
    }
    let dir = setup("video-formats");
    let mut args = DUMP.to_vec();
    args.extend(["--out", "d", "--video", "streamed.mkv", "--fps", "24"]);
    let o = litmus(&dir, &args);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("video: streamed.mkv"), "{}", text(&o));
    let want = frames(&dir.join("d"));
    assert_eq!(want.len(), 24);
    // Lossless, written while rendering: every frame exactly.
    assert_eq!(decoded(&dir.join("streamed.mkv"), 96, 72), want);
    assert_eq!(
        probe(&dir.join("streamed.mkv")),
        (24, 96, 72, "24/1".to_string())
    );
    for ext in ["mkv", "mp4", "webm", "apng", "gif"] {
        let name = format!("from-folder.{ext}");
        let o = litmus(&dir, &["dump", "video", "d", "-o", &name, "--fps", "24"]);
        assert!(o.status.success(), "{ext}: {}", text(&o));
        let path = dir.join(&name);
        // Deterministic: the same frames make the same bytes (no date, random id or thread
        // split in the file); for MKV, streamed during the dump or made from its folder.
        let again = format!("again.{ext}");
        let o = litmus(&dir, &["dump", "video", "d", "-o", &again, "--fps", "24"]);
        assert!(o.status.success(), "{ext}: {}", text(&o));
        let bytes = std::fs::read(&path).unwrap();
        assert!(
            bytes == std::fs::read(dir.join(&again)).unwrap(),
            "{ext}: two encodes of the same frames differ"
        );
        if ext == "mkv" {
            assert!(bytes == std::fs::read(dir.join("streamed.mkv")).unwrap());
        }
        match ext {
            "apng" => {
                assert_eq!(common::apng_frames(&path), want, "APNG is lossless");
                // And as a decoder other than the encoder's own crate reads it.
                assert_eq!(decoded(&path, 96, 72), want, "ffmpeg reads the same APNG");
            }
            "mkv" => assert_eq!(decoded(&path, 96, 72), want, "FFV1 is lossless"),
            _ => {
                let (count, w, h, rate) = probe(&path);
                assert_eq!((count, w, h), (24, 96, 72), "{ext}");
                // GIF counts in hundredths of a second: 24 frames/s is 4 hundredths a frame.
                let rate_want = if ext == "gif" { "25/1" } else { "24/1" };
                assert_eq!(rate, rate_want, "{ext}");
                // H.264 (CRF 16) and VP9 (CRF 24) with half-resolution color (yuv420p), and
                // GIF's 256 colors a frame; measured worst frames on these 96x72 frames of
                // sharp edges: 35.9, 35.0 and 35.0 dB.
                let least = match ext {
                    "mp4" => 32.0,
                    "webm" => 32.0,
                    _ => 30.0,
                };
                let worst = decoded(&path, 96, 72)
                    .iter()
                    .zip(&want)
                    .map(|(got, w)| psnr(got, w))
                    .fold(f64::INFINITY, f64::min);
                eprintln!("{ext}: the worst frame's PSNR {worst:.1} dB");
                assert!(worst >= least, "{ext}: PSNR {worst:.1} dB < {least}");
            }
        }
    }
}

#[test]
fn a_killed_dump_resumes_to_the_video_of_an_uninterrupted_run() {
    if !ffmpeg_present() {
        return;
    }
    let dir = setup("video-resume");
    let mut whole = LONG.to_vec();
    whole.extend(["--out", "whole", "--video", "whole.mkv"]);
    let o = litmus(&dir, &whole);
    assert!(o.status.success(), "{}", text(&o));
    let mut part = LONG.to_vec();
    part.extend(["--out", "part", "--video", "part.mkv"]);
    let mut child = crate::common::litmus()
        .args(&part)
        .current_dir(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        let rows = std::fs::read_to_string(dir.join("part/frames.csv"))
            .map(|t| t.matches('\n').count().saturating_sub(1))
            .unwrap_or(0);
        if rows >= 10 {
            break;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the dump ended before 10 frames"
        );
        assert!(start.elapsed() < Duration::from_secs(120));
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        !dir.join("part.mkv").exists(),
        "no half video under the final name"
    );
    part.push("--resume");
    let o = litmus(&dir, &part);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        decoded(&dir.join("part.mkv"), 96, 72),
        decoded(&dir.join("whole.mkv"), 96, 72)
    );
    let left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
}

#[test]
fn merged_shards_make_the_video_of_one_run() {
    if !ffmpeg_present() {
        return;
    }
    let dir = setup("video-shards");
    let mut one = DUMP.to_vec();
    one.extend(["--out", "one", "--video", "one.mkv"]);
    assert!(litmus(&dir, &one).status.success());
    for k in ["1/2", "2/2"] {
        let out = format!("p{}", &k[..1]);
        let mut a = DUMP.to_vec();
        a.extend(["--shard", k, "--out", &out]);
        let o = litmus(&dir, &a);
        assert!(o.status.success(), "{}", text(&o));
    }
    let o = litmus(
        &dir,
        &["dump", "merge", "all", "p1", "p2", "--video", "merged.mkv"],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        decoded(&dir.join("merged.mkv"), 96, 72),
        decoded(&dir.join("one.mkv"), 96, 72)
    );
    // A shard itself writes no video: it says how to make one.
    let mut a = DUMP.to_vec();
    a.extend(["--shard", "1/2", "--out", "p3", "--video", "p.mkv"]);
    let o = litmus(&dir, &a);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("dump merge OUT PARTS --video p.mkv"),
        "{}",
        text(&o)
    );
}

#[test]
fn without_ffmpeg_a_format_that_needs_it_fails_before_rendering() {
    let dir = setup("video-no-ffmpeg");
    let empty = temp_dir("empty-path");
    let run = |args: &[&str]| {
        crate::common::litmus()
            .args(args)
            .current_dir(&dir)
            .env("PATH", &empty)
            .output()
            .unwrap()
    };
    let mut a = DUMP.to_vec();
    a.extend(["--out", "d", "--video", "x.mp4"]);
    let o = run(&a);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--video x.mp4: writing this format needs ffmpeg, which is not on PATH: apt-get install ffmpeg"),
        "{err}"
    );
    assert!(!dir.join("d").exists(), "nothing rendered");
    assert!(!dir.join("x.mp4").exists());
    // APNG and GIF need nothing.
    let mut a = DUMP.to_vec();
    a.extend(["--out", "d", "--video", "x.apng"]);
    let o = run(&a);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        common::apng_frames(&dir.join("x.apng")),
        frames(&dir.join("d"))
    );
    // info says so.
    let o = run(&["info"]);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("ffmpeg: not found"),
        "{}",
        text(&o)
    );
}

#[test]
fn a_video_of_a_folder_with_damaged_or_missing_frames_is_refused() {
    let dir = setup("video-damaged");
    let mut a = DUMP.to_vec();
    a.extend(["--out", "d"]);
    assert!(litmus(&dir, &a).status.success());
    std::fs::write(dir.join("d/frame_03.png"), b"not the frame").unwrap();
    std::fs::remove_file(dir.join("d/frame_10.png")).unwrap();
    let o = litmus(&dir, &["dump", "video", "d", "-o", "v.apng"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains(
            "d: 2 of its 24 frames are missing or do not match SHA256SUMS (frames 3, 10)"
        ),
        "{}",
        text(&o)
    );
    assert!(!dir.join("v.apng").exists());
    // A frame swapped for a FIFO or a link to a device (a folder from elsewhere) is refused at
    // once, not waited on or read forever.
    let mut a = DUMP.to_vec();
    a.extend(["--out", "f"]);
    assert!(litmus(&dir, &a).status.success());
    std::fs::remove_file(dir.join("f/frame_03.png")).unwrap();
    let made = std::process::Command::new("mkfifo")
        .arg(dir.join("f/frame_03.png"))
        .status()
        .unwrap();
    assert!(made.success());
    std::fs::remove_file(dir.join("f/frame_05.png")).unwrap();
    std::os::unix::fs::symlink("/dev/zero", dir.join("f/frame_05.png")).unwrap();
    let started = Instant::now();
    let o = litmus(&dir, &["dump", "video", "f", "-o", "v.apng"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o)
            .contains("f: 2 of its 24 frames are missing or do not match SHA256SUMS (frames 3, 5)"),
        "{}",
        text(&o)
    );
    assert!(started.elapsed() < Duration::from_secs(10));
}

#[test]
fn bad_video_arguments_exit_2_naming_the_option() {
    let dir = setup("video-arguments");
    std::fs::create_dir(dir.join("empty")).unwrap();
    for (folder, said) in [
        ("nodir", "nodir: no such folder (give the --out folder"),
        ("empty", "empty: not a litmus dump folder (no dump.json)"),
    ] {
        let o = litmus(&dir, &["dump", "video", folder, "-o", "v.apng"]);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains(said), "{}", text(&o));
    }
    for (extra, said) in [
        (
            vec!["--video", "v.avi"],
            "--video v.avi: litmus writes videos as .mkv (FFV1, lossless), .mp4",
        ),
        (
            vec!["--video", "v.apng", "--format", "exr"],
            "the video is of the 8-bit frames; give --format png",
        ),
        (
            vec!["--video", "v.apng", "--fps", "0"],
            "--fps 0: expected a positive rate, at most 1000",
        ),
        (
            vec!["--video", "nodir/v.apng"],
            "--video nodir/v.apng: the directory nodir does not exist",
        ),
        (
            vec!["--video", "v.apng", "--range", "0..4"],
            "a part of a dump (--range, --shard) writes no video",
        ),
    ] {
        let mut a = DUMP.to_vec();
        a.extend(["--out", "e"]);
        a.extend(extra.iter().copied());
        let o = litmus(&dir, &a);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", text(&o));
        assert!(text(&o).contains(said), "{extra:?}: {}", text(&o));
    }
}

/// An ffmpeg that fails part-way (a stand-in on PATH that takes one frame, then says the disk is
/// full and exits): the dump fails with exit 1 and ffmpeg's words on one line, and neither the
/// video nor its temporary file stays behind.
#[test]
fn an_encoder_that_fails_mid_video_leaves_no_video() {
    use std::os::unix::fs::PermissionsExt;
    let dir = setup("video-ffmpeg-fails");
    let bin = dir.join("bin");
    std::fs::create_dir(&bin).unwrap();
    let fake = bin.join("ffmpeg");
    std::fs::write(
        &fake,
        "#!/bin/sh\n[ \"$2\" = -version ] && { echo 'ffmpeg version 0.0-stand-in'; exit 0; }\n\
         head -c 27648 >/dev/null\necho 'o.mkv: No space left on device' >&2\n\
         echo 'Conversion failed!' >&2\nexit 1\n",
    )
    .unwrap();
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = format!("{}:/usr/bin:/bin", bin.display());
    let mut a = DUMP.to_vec();
    a.extend(["--out", "d", "--video", "x.mkv"]);
    let o = crate::common::litmus()
        .args(&a)
        .current_dir(&dir)
        .env("PATH", &path)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let err: Vec<String> = String::from_utf8_lossy(&o.stderr)
        .lines()
        .filter(|l| !l.starts_with("litmus: note:"))
        .map(str::to_string)
        .collect();
    assert_eq!(err.len(), 1, "{err:?}");
    assert!(
        err[0].starts_with("litmus: error: ffmpeg")
            && err[0].contains("o.mkv: No space left on device; Conversion failed!"),
        "{err:?}"
    );
    let left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("x.mkv"))
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

/// Without --fps, a video plays at the scene's animation.fps: streamed during the dump, and made
/// later from the folder (dump.json records the rate); --fps overrides both.
#[test]
fn the_scenes_rate_is_the_videos_unless_fps_says() {
    if !ffmpeg_present() {
        return;
    }
    let dir = setup("video-rate");
    let scene = format!("{SCENE}[animation]\nfps = 12\ncamera_orbit = 90\n");
    std::fs::write(dir.join("rated.toml"), scene).unwrap();
    let o = litmus(
        &dir,
        &[
            "dump",
            "rated.toml",
            "--frames",
            "6",
            "--out",
            "d",
            "--video",
            "s.mkv",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(probe(&dir.join("s.mkv")), (6, 96, 72, "12/1".to_string()));
    let o = litmus(&dir, &["dump", "video", "d", "-o", "later.mkv"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("later.mkv: 6 frames at 12 frames/s"),
        "{}",
        text(&o)
    );
    assert_eq!(probe(&dir.join("later.mkv")).3, "12/1");
    let o = litmus(
        &dir,
        &["dump", "video", "d", "-o", "fast.mkv", "--fps", "50"],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(probe(&dir.join("fast.mkv")).3, "50/1");
    let o = litmus(
        &dir,
        &["dump", "video", "d", "-o", "x.mkv", "--fps", "2000"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--fps 2000: expected a positive rate, at most 1000"));
}
