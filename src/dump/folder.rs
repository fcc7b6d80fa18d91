//! The files of a dump folder: frame names, the frames' encodings (PNG, 16-bit depth PNG, EXR),
//! the journal (frames.csv, appended as frames complete, and its final sorted form), SHA256SUMS,
//! and which journaled frames are still intact for `--resume`.

use super::*;

/// Name of frame i's file, zero-padded to the width of the frame count.
pub fn frame_name(prefix: &str, i: u64, frames: u64, ext: &str) -> String {
    let width = frames.to_string().len();
    format!("{prefix}_{i:0width$}.{ext}")
}

/// A file's SHA-256 in hex, as frames.csv and SHA256SUMS hold it (so `sha256sum -c` checks a dump).
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    let digest = sha2::Sha256::digest(bytes);
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA256SUMS: every file frames.csv lists, in `sha256sum`'s format (hash, two spaces, name),
/// sorted by name.
pub(super) fn write_sums(out: &Path, header: &str, rows: &BTreeMap<u64, String>) -> Result<()> {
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
pub(super) struct Row {
    pub(super) index: u64,
    pub(super) line: String,
}

/// The manifest's columns and values (frames.csv).
pub(super) struct Manifest;

impl Manifest {
    pub(super) fn header(anim: &Animation, depth: bool) -> String {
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
    pub(super) fn values(anim: &Animation, t: f32) -> String {
        anim.values(t)
            .iter()
            .map(|(_, v)| format!(",{v}"))
            .collect()
    }
}

pub(super) struct Job {
    pub(super) index: u64,
    pub(super) image: Rgba8,
    /// Unclamped RGBA (EXR).
    pub(super) hdr: Option<Vec<f32>>,
    pub(super) depth: Option<Vec<f32>>,
}

/// Encode and write one frame (and its depth); returns its manifest row.
pub(super) fn write_frame(
    out: &Path,
    frames: u64,
    format: Format,
    job: &Job,
    values: &str,
) -> Result<Row> {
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
    let Ok(text) = crate::shard::read_part(out, "frames.csv") else {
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
            !name.contains('/') && read_frame(&out.join(name)).is_ok_and(|b| sha256_hex(&b) == hash)
        };
        if !file_ok(f[1], f[2]) || (header.contains(",depth_file,") && !file_ok(f[3], f[4])) {
            continue;
        }
        rows.insert(index, line.to_string());
    }
    rows
}

/// The final frames.csv, every completed frame sorted by index, and SHA256SUMS beside it.
pub(super) fn write_final_manifest(
    out: &Path,
    header: &str,
    done: &BTreeMap<u64, String>,
) -> Result<()> {
    let mut text = header.to_string();
    text.push('\n');
    for line in done.values() {
        text += line;
        text.push('\n');
    }
    write_atomic(&out.join("frames.csv"), text.as_bytes())?;
    write_sums(out, header, done)
}

/// The journal: valid old rows first, then (appended as frames complete) one line per frame.
pub(super) fn open_journal(
    path: &Path,
    header: &str,
    done: &BTreeMap<u64, String>,
) -> Result<std::fs::File> {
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

/// Remove temporary files an interrupted run left (`.NAME.PID.tmp`).
pub(super) fn remove_temporaries(out: &Path) {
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

/// A frame file of a dump folder, read by the one rule for files litmus did not just write
/// (files.rs): a regular file, links followed, opened without blocking, bounded; a FIFO or a
/// link to a device in a folder from elsewhere (a shard's artifact) is refused, not waited on.
pub(crate) fn read_frame(path: &Path) -> Result<Vec<u8>> {
    crate::files::read_named(path, crate::files::Kind::Frame, None)
}
