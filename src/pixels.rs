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

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rgba8 {
    pub width: u32,
    pub height: u32,
    /// width * height * 4 bytes, rows top to bottom.
    pub pixels: Vec<u8>,
}

impl Rgba8 {
    pub fn new(width: u32, height: u32) -> Rgba8 {
        Rgba8 {
            width,
            height,
            pixels: vec![0; width as usize * height as usize * 4],
        }
    }

    pub fn get(&self, x: u32, y: u32) -> [u8; 4] {
        let i = (y as usize * self.width as usize + x as usize) * 4;
        self.pixels[i..i + 4].try_into().expect("4 bytes")
    }

    pub fn put(&mut self, x: u32, y: u32, c: [u8; 4]) {
        let i = (y as usize * self.width as usize + x as usize) * 4;
        self.pixels[i..i + 4].copy_from_slice(&c);
    }

    pub fn encode_png(&self) -> Result<Vec<u8>> {
        let mut out = Vec::new();
        let encoder = image::codecs::png::PngEncoder::new(&mut out);
        image::ImageEncoder::write_image(
            encoder,
            &self.pixels,
            self.width,
            self.height,
            image::ExtendedColorType::Rgba8,
        )
        .map_err(|e| Error::runtime(format!("PNG encoding failed: {e}")))?;
        Ok(out)
    }

    pub fn read_png(path: &Path) -> Result<Rgba8> {
        let shown = path.display();
        let bytes =
            std::fs::read(path).map_err(|e| Error::input(format!("{shown}: cannot read: {e}")))?;
        let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
            .map_err(|e| Error::input(format!("{shown}: not a readable PNG: {e}")))?;
        let rgba = img.to_rgba8();
        Ok(Rgba8 {
            width: rgba.width(),
            height: rgba.height(),
            pixels: rgba.into_raw(),
        })
    }

    /// Encode and write atomically.
    pub fn write_png(&self, path: &Path) -> Result<()> {
        write_atomic(path, &self.encode_png()?)
    }
}

/// FNV-1a, 64 bits: a content fingerprint for files litmus writes and checks (frame manifests,
/// the pipeline cache), not a cryptographic hash.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Write `bytes` to `path` through a temporary file in the same directory and a rename, the
/// data synced to disk before the rename: the file is there whole or not at all, even after a
/// power cut.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_renamed(path, bytes, true)
}

/// `write_atomic` without the sync: complete or absent after a kill, but after a power cut the
/// renamed file may have lost its data. For frame dumps, whose journal records each file's hash
/// and whose `--resume` re-renders any file that no longer matches (dump.rs).
pub fn write_complete(path: &Path, bytes: &[u8]) -> Result<()> {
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
