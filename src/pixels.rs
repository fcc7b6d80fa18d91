//! Images in memory (RGBA8, row 0 at the top) and writing them as PNG files safely: encoded in
//! memory, written to a temporary file in the destination directory, then renamed into place, so
//! an interrupted or failed run never leaves a truncated file at the output path.

use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};

/// Float to UNORM8 as lavapipe converts: clamp, times 255 in f32, round to nearest with ties to
/// even (0.7 -> 178.5 -> 178): the CPU model's conversion, and the host's of float read-backs.
#[inline]
pub fn unorm8(x: f32) -> u8 {
    // NaN becomes 0, like the GPU's clamp.
    let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
    // Rounded to nearest, ties to even, as round_ties_even does, without its libm call: adding
    // 1.5 * 2^23 leaves no fraction bits, so the addition itself rounds (exact for 0..=255).
    const ROUND: f32 = 12_582_912.0;
    ((x * 255.0 + ROUND) - ROUND) as u8
}

#[cfg(test)]
mod unorm_tests {
    /// The fast rounding is round_ties_even's, for every f32 in [0, 1] around each step.
    #[test]
    fn unorm8_rounds_to_nearest_even() {
        let mut x = 0.0f32;
        let mut checked = 0u32;
        while x <= 1.0 {
            let expected = (x * 255.0).round_ties_even() as u8;
            assert_eq!(super::unorm8(x), expected, "{x}");
            checked += 1;
            // Every float near the half steps, a sample elsewhere.
            let frac = (x * 255.0).fract();
            x = if (frac - 0.5).abs() < 1e-3 {
                f32::from_bits(x.to_bits() + 1)
            } else {
                x + 1.0 / 65536.0
            };
        }
        assert!(checked > 65_000, "{checked}");
        assert_eq!(super::unorm8(0.5), 128, "127.5 rounds to even 128");
        assert_eq!(super::unorm8(1.5 / 255.0), 2, "1.5 rounds to even 2");
        assert_eq!(super::unorm8(2.5 / 255.0), 2, "2.5 rounds to even 2");
        assert_eq!(super::unorm8(f32::NAN), 0);
        assert_eq!(super::unorm8(7.0), 255);
        assert_eq!(super::unorm8(-1.0), 0);
    }
}

/// An RGBA image, 8 bits a channel, rows top to bottom: what a render returns, and what the
/// PNG files litmus writes hold.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rgba8 {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// width * height * 4 bytes, rows top to bottom.
    pub pixels: Vec<u8>,
}

impl Rgba8 {
    /// An image of transparent black.
    pub fn new(width: u32, height: u32) -> Rgba8 {
        Rgba8 {
            width,
            height,
            pixels: vec![0; width as usize * height as usize * 4],
        }
    }

    /// The pixel at column x, row y (from the top).
    pub fn get(&self, x: u32, y: u32) -> [u8; 4] {
        let i = (y as usize * self.width as usize + x as usize) * 4;
        self.pixels[i..i + 4].try_into().expect("4 bytes")
    }

    /// Set the pixel at column x, row y.
    pub fn put(&mut self, x: u32, y: u32, c: [u8; 4]) {
        let i = (y as usize * self.width as usize + x as usize) * 4;
        self.pixels[i..i + 4].copy_from_slice(&c);
    }

    /// The image as a PNG file's bytes (the settings `litmus render` writes with).
    pub fn encode_png(&self) -> Result<Vec<u8>> {
        encode_png(
            &self.pixels,
            self.width,
            self.height,
            png::ColorType::Rgba,
            png::BitDepth::Eight,
        )
    }

    /// A PNG file the command line names (`litmus compare a.png b.png`), read bounded.
    pub fn read_png(path: &Path) -> Result<Rgba8> {
        let shown = path.display();
        let bytes = crate::files::read_given(path, crate::files::Kind::Image)?;
        decode_png(&bytes).map_err(|e| Error::input(format!("{shown}: not a readable PNG: {e}")))
    }

    /// Encode and write atomically.
    pub fn write_png(&self, path: &Path) -> Result<()> {
        write_atomic(path, &self.encode_png()?)
    }
}

/// Encode 8-bit RGBA or 16-bit grayscale (`data` native-endian) as PNG: fast deflate with
/// adaptive filters, the settings litmus's files have always had (byte-identical output).
pub(crate) fn encode_png(
    data: &[u8],
    width: u32,
    height: u32,
    color: png::ColorType,
    depth: png::BitDepth,
) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(color);
    encoder.set_depth(depth);
    encoder.set_compression(png::Compression::Fast);
    encoder.set_filter(png::Filter::Adaptive);
    // PNG samples are big-endian.
    let swapped: Vec<u8>;
    let data = if depth == png::BitDepth::Sixteen && cfg!(target_endian = "little") {
        swapped = data.chunks_exact(2).flat_map(|w| [w[1], w[0]]).collect();
        &swapped
    } else {
        data
    };
    let fail = |e: png::EncodingError| Error::runtime(format!("PNG encoding failed: {e}"));
    let mut writer = encoder.write_header().map_err(fail)?;
    writer.write_image_data(data).map_err(fail)?;
    writer.finish().map_err(fail)?;
    Ok(out)
}

/// Any PNG (grey, grey-alpha, RGB, RGBA, palette; 1 to 16 bits) as 8-bit RGBA: 16-bit samples
/// rounded to the nearest 8-bit value, a missing alpha 255.
pub fn decode_png(bytes: &[u8]) -> std::result::Result<Rgba8, png::DecodingError> {
    // The decoded image may take what an image file may (files.rs: at most 512 MiB, less on a
    // small memory budget): a tiny file declaring a huge image is refused before allocating.
    let limit = crate::files::Kind::Image.bound().0 as usize;
    let mut decoder =
        png::Decoder::new_with_limits(std::io::Cursor::new(bytes), png::Limits { bytes: limit });
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info()?;
    let size = reader
        .output_buffer_size()
        .ok_or(png::DecodingError::LimitsExceeded)?;
    let mut buf = vec![0; size];
    let info = reader.next_frame(&mut buf)?;
    buf.truncate(info.buffer_size());
    let samples: Vec<u8> = match info.bit_depth {
        png::BitDepth::Sixteen => buf
            .chunks_exact(2)
            .map(|w| ((u16::from_be_bytes([w[0], w[1]]) as u32 + 128) / 257) as u8)
            .collect(),
        _ => buf,
    };
    let pixels = match info.color_type {
        png::ColorType::Rgba => samples,
        png::ColorType::Rgb => samples
            .chunks_exact(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect(),
        png::ColorType::GrayscaleAlpha => samples
            .chunks_exact(2)
            .flat_map(|p| [p[0], p[0], p[0], p[1]])
            .collect(),
        png::ColorType::Grayscale => samples.iter().flat_map(|&g| [g, g, g, 255]).collect(),
        // EXPAND turns a palette into RGB(A).
        png::ColorType::Indexed => {
            return Err(png::DecodingError::IoError(std::io::Error::other(
                "palette left unexpanded",
            )));
        }
    };
    Ok(Rgba8 {
        width: info.width,
        height: info.height,
        pixels,
    })
}

/// FNV-1a, 64 bits: a content fingerprint for files litmus writes and checks (frame manifests,
/// the pipeline cache), not a cryptographic hash.
pub(crate) fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Write `bytes` to `path` through a temporary file in the same directory and a rename, the
/// data synced to disk before the rename: the file is there whole or not at all, even after a
/// power cut.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_renamed(path, bytes, true)
}

/// `write_atomic` without the sync: complete or absent after a kill, but after a power cut the
/// renamed file may have lost its data. For frame dumps, whose journal records each file's hash
/// and whose `--resume` re-renders any file that no longer matches (dump.rs).
pub(crate) fn write_complete(path: &Path, bytes: &[u8]) -> Result<()> {
    write_renamed(path, bytes, false)
}

fn write_renamed(path: &Path, bytes: &[u8], sync: bool) -> Result<()> {
    let shown = path.display();
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if path.is_dir() {
        return Err(Error::input(format!(
            "{shown}: is a directory; give a file name such as out.png"
        )));
    }
    // The rename below would put a regular file in place of a device or a FIFO (as root,
    // `--gradescope /dev/null` replaced /dev/null): only files are written over.
    if let Ok(m) = std::fs::metadata(path)
        && !m.is_file()
    {
        return Err(Error::input(format!(
            "{shown}: is a device, FIFO or socket, not a file: litmus writes its outputs as files (give a file name such as out.png)"
        )));
    }
    if !dir.is_dir() {
        return Err(Error::input(format!(
            "{shown}: the directory {} does not exist",
            dir.display()
        )));
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        if sync {
            f.sync_all()?;
        }
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::runtime(format!("cannot write {shown}: {e}")));
    }
    Ok(())
}

#[cfg(test)]
mod png_tests {
    use super::*;

    /// A 2x1 PNG of `color`/`depth` holding `data` (big-endian samples), with `palette` if given.
    fn png_of(color: png::ColorType, depth: png::BitDepth, data: &[u8], palette: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        let mut e = png::Encoder::new(&mut out, 2, 1);
        e.set_color(color);
        e.set_depth(depth);
        if !palette.is_empty() {
            e.set_palette(palette.to_vec());
        }
        let mut w = e.write_header().unwrap();
        w.write_image_data(data).unwrap();
        w.finish().unwrap();
        out
    }

    #[test]
    fn every_png_colour_type_reads_as_rgba8() {
        use png::{BitDepth::*, ColorType::*};
        // Colour type, bit depth, samples, palette, the RGBA8 expected.
        type Case = (
            png::ColorType,
            png::BitDepth,
            &'static [u8],
            &'static [u8],
            [u8; 8],
        );
        let cases: [Case; 7] = [
            (
                Rgba,
                Eight,
                &[1, 2, 3, 4, 5, 6, 7, 8],
                &[],
                [1, 2, 3, 4, 5, 6, 7, 8],
            ),
            (
                Rgb,
                Eight,
                &[1, 2, 3, 4, 5, 6],
                &[],
                [1, 2, 3, 255, 4, 5, 6, 255],
            ),
            (
                Grayscale,
                Eight,
                &[9, 200],
                &[],
                [9, 9, 9, 255, 200, 200, 200, 255],
            ),
            (
                GrayscaleAlpha,
                Eight,
                &[9, 10, 11, 12],
                &[],
                [9, 9, 9, 10, 11, 11, 11, 12],
            ),
            // 16 bits: (v + 128) / 257 in integers (0x7f80 = 32640: 32768 / 257 = 127.5, so 127).
            (
                Grayscale,
                Sixteen,
                &[0xff, 0xff, 0x7f, 0x80],
                &[],
                [255, 255, 255, 255, 127, 127, 127, 255],
            ),
            (
                Rgba,
                Sixteen,
                &[
                    0, 0, 1, 0, 0x80, 0x80, 0xff, 0xff, 0, 129, 0, 128, 0, 0, 0, 0,
                ],
                &[],
                [0, 1, 128, 255, 1, 0, 0, 0],
            ),
            // A 4-bit palette: indices 1 and 0 in one byte.
            (
                Indexed,
                Four,
                &[0x10],
                &[10, 20, 30, 40, 50, 60],
                [40, 50, 60, 255, 10, 20, 30, 255],
            ),
        ];
        for (color, depth, data, palette, want) in cases {
            let img = decode_png(&png_of(color, depth, data, palette)).unwrap();
            assert_eq!((img.width, img.height), (2, 1));
            assert_eq!(img.pixels, want, "{color:?} {depth:?}");
        }
    }

    #[test]
    fn a_device_or_a_fifo_is_never_written_over() {
        use std::os::unix::fs::FileTypeExt;
        let e = write_atomic(Path::new("/dev/null"), b"x").unwrap_err();
        assert!(e.is_input(), "{e}");
        assert!(e.to_string().contains("is a device, FIFO or socket"), "{e}");
        let t = std::fs::metadata("/dev/null").unwrap().file_type();
        assert!(t.is_char_device(), "/dev/null is still the device");
        let dir = crate::files::Scratch::new("fifo-write").unwrap();
        let fifo = dir.path().join("out.png");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: a NUL-terminated path that outlives the call.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        assert!(write_complete(&fifo, b"x").unwrap_err().is_input());
        assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    }

    #[test]
    fn encoded_pngs_read_back_and_garbage_is_an_error() {
        let mut img = Rgba8::new(5, 3);
        for (i, v) in img.pixels.iter_mut().enumerate() {
            *v = (i * 37 % 256) as u8;
        }
        assert_eq!(decode_png(&img.encode_png().unwrap()).unwrap(), img);
        let bytes = img.encode_png().unwrap();
        assert!(decode_png(&bytes[..bytes.len() / 2]).is_err(), "truncated");
        assert!(decode_png(b"not a png").is_err());
    }
}
