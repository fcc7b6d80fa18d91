//! The persistent pipeline cache: one `VkPipelineCache` per device, loaded from a file in the
//! user's cache directory when the device opens and written back when it closes, so a driver that
//! serializes its compiled pipelines compiles each variant once, not once a process (every
//! `litmus render`, every conformance worker).
//!
//! The file is `$XDG_CACHE_HOME/litmus/` (or `~/.cache/litmus/`) `pipelines-VENDOR-DEVICE-UUID.bin`,
//! keyed by the device and its driver's pipelineCacheUUID. It wraps the driver's data in a small
//! header of litmus's own (magic, format, length, FNV-1a hash), so a truncated, corrupt or foreign
//! file is recognised before the driver sees it: it is ignored with a warning and rewritten.
//! Workers sharing the file merge what is on disk into their own cache before writing, and write
//! through a temporary file and a rename, so a reader never sees half a file.
//!
//! On lavapipe (Mesa 22.3) and SwiftShader the driver's data is its 32-byte header alone: neither
//! serializes compiled code. Mesa keeps llvmpipe's compiled shaders in its own disk cache
//! (`~/.cache/mesa_shader_cache`, MESA_SHADER_CACHE_DIR), which is what makes a warm start fast
//! there (docs/performance.md).

use std::path::{Path, PathBuf};

use ash::vk;

use super::physical::DeviceReport;
use super::trace::h;
use crate::pixels::{fnv1a, write_complete};

const MAGIC: &[u8; 8] = b"LITMUSPC";
const FORMAT: u32 = 1;
/// magic, format, reserved, blob length, blob hash.
const HEADER: usize = 8 + 4 + 4 + 8 + 8;

/// The user's cache directory for litmus: $XDG_CACHE_HOME/litmus, else $HOME/.cache/litmus.
pub fn default_dir() -> Option<PathBuf> {
    let base = std::env::var_os("XDG_CACHE_HOME")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("HOME")
                .filter(|v| !v.is_empty())
                .map(|h| PathBuf::from(h).join(".cache"))
        })?;
    Some(base.join("litmus"))
}

/// Where a cache lives: a folder (the file in it named by the device and driver build), or a
/// file named by its caller (`litmus deqp --deqp-shadercache-filename`: deqp-runner gives one
/// per thread, the same to every device of a suite, so the device's key is appended to it).
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum CacheAt {
    /// A folder holding a cache file per device and driver.
    Dir(PathBuf),
    /// This file.
    File(PathBuf),
}

impl CacheAt {
    /// The file for `report`'s device.
    pub(crate) fn file(&self, report: &DeviceReport) -> PathBuf {
        match self {
            CacheAt::Dir(d) => file_for(d, report),
            CacheAt::File(f) => {
                let key = file_for(Path::new(""), report);
                let key = key.to_string_lossy();
                let key = key
                    .trim_start_matches("pipelines-")
                    .trim_end_matches(".bin");
                PathBuf::from(format!("{}.{key}", f.display()))
            }
        }
    }
}

/// The cache file of a device in `dir`.
pub fn file_for(dir: &Path, report: &DeviceReport) -> PathBuf {
    let uuid: String = report
        .pipeline_cache_uuid
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    dir.join(format!(
        "pipelines-{:04x}-{:04x}-{uuid}.bin",
        report.vendor_id, report.device_id
    ))
}

/// The file's bytes for the driver's `blob`.
pub(crate) fn wrap(blob: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER + blob.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT.to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes());
    out.extend_from_slice(&(blob.len() as u64).to_le_bytes());
    out.extend_from_slice(&fnv1a(blob).to_le_bytes());
    out.extend_from_slice(blob);
    out
}

fn le_u32(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().expect("4 bytes"))
}

fn le_u64(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"))
}

/// The driver's data inside a cache file, if the file is whole and was made for this device;
/// otherwise why not.
pub(crate) fn unwrap<'a>(file: &'a [u8], report: &DeviceReport) -> Result<&'a [u8], String> {
    if file.len() < HEADER || &file[..8] != MAGIC {
        return Err("not a litmus pipeline cache".into());
    }
    if le_u32(file, 8) != FORMAT {
        return Err(format!(
            "format {} (this litmus reads {FORMAT})",
            le_u32(file, 8)
        ));
    }
    let blob = &file[HEADER..];
    if le_u64(file, 16) != blob.len() as u64 || le_u64(file, 24) != fnv1a(blob) {
        return Err("truncated or corrupt (length or checksum mismatch)".into());
    }
    // VkPipelineCacheHeaderVersionOne: length, version, vendor, device, UUID.
    if blob.len() < 32 || (le_u32(blob, 0) as usize) < 32 || (le_u32(blob, 0) as usize) > blob.len()
    {
        return Err("the driver's header is missing".into());
    }
    let version = le_u32(blob, 4);
    if version != vk::PipelineCacheHeaderVersion::ONE.as_raw() as u32 {
        return Err(format!("driver header version {version}, expected 1"));
    }
    if le_u32(blob, 8) != report.vendor_id
        || le_u32(blob, 12) != report.device_id
        || blob[16..32] != report.pipeline_cache_uuid
    {
        return Err("made by another device or driver version".into());
    }
    Ok(blob)
}

/// The part of the driver's `data` worth keeping. SwiftShader returns its header followed by the
/// initial data it was given, whole, so saving that would grow the file by a header a run (the
/// 64-byte file reached 1,632 bytes in 50 runs before this rule); its header alone is then what
/// the cache holds.
pub(crate) fn new_data<'a>(data: &'a [u8], loaded: &[u8]) -> &'a [u8] {
    if data.len() >= 32 && !loaded.is_empty() && data[32..] == *loaded {
        &data[..32]
    } else {
        data
    }
}

/// The device's pipeline cache and the file it came from. Destroyed (after saving) by the
/// context before the device.
pub(crate) struct PipelineCache {
    pub(crate) raw: vk::PipelineCache,
    file: PathBuf,
    /// The driver's data as loaded: nothing to write when it has not changed.
    loaded: Vec<u8>,
}

fn create(device: &ash::Device, data: &[u8]) -> Result<vk::PipelineCache, vk::Result> {
    let info = vk::PipelineCacheCreateInfo::default().initial_data(data);
    // SAFETY: initial data is either empty or bytes whose header read_valid checked against this
    // device; a driver must reject, not crash on, data it cannot use.
    unsafe { device.create_pipeline_cache(&info, None) }
}

/// The valid driver data in `file`, or empty (with `warn`, a warning for a file that is there
/// but bad).
fn read_valid(file: &Path, report: &DeviceReport, warn: bool) -> Vec<u8> {
    let why = match std::fs::read(file) {
        Ok(bytes) => match unwrap(&bytes, report) {
            Ok(blob) => return blob.to_vec(),
            Err(why) => format!("ignored: {why}; it is rewritten when litmus exits"),
        },
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Vec::new(),
        Err(e) => format!("cannot read ({e}); starting empty"),
    };
    if warn {
        log::warn!("pipeline cache {}: {why}", file.display());
    }
    Vec::new()
}

impl PipelineCache {
    /// Open the cache of `report`'s device from `at` (created on save). A bad file is ignored
    /// with a warning; only the driver failing to make a cache is an error.
    pub(crate) fn open(
        device: &ash::Device,
        report: &DeviceReport,
        at: &CacheAt,
    ) -> Result<PipelineCache, vk::Result> {
        let file = at.file(report);
        let loaded = read_valid(&file, report, true);
        // Data the driver finds incompatible despite the header checks makes an empty cache
        // (the spec's rule), so only a real failure is an error here.
        let raw =
            super::fault::point("create_pipeline_cache").and_then(|_| create(device, &loaded))?;
        super::trace::trace!(
            "create PipelineCache {} from {} ({} bytes)",
            h(raw),
            file.display(),
            loaded.len()
        );
        Ok(PipelineCache { raw, file, loaded })
    }

    /// The file this cache is saved to.
    pub fn file(&self) -> &Path {
        &self.file
    }

    /// The driver's data, with what it only echoes dropped (see `new_data`).
    fn data(&self, device: &ash::Device) -> Option<Vec<u8>> {
        // SAFETY: the cache is live and not used by another thread while saved (saving happens at
        // teardown).
        let data = unsafe { device.get_pipeline_cache_data(self.raw) }.ok()?;
        Some(new_data(&data, &self.loaded).to_vec())
    }

    /// Write the cache back if the driver's data changed: first merge what another process
    /// saved meanwhile, then write a temporary file and rename it over the old one. Failures
    /// are warnings: the cache only saves time.
    pub(crate) fn save(&self, device: &ash::Device, report: &DeviceReport) {
        if self.data(device).is_none_or(|d| d == self.loaded) {
            return;
        }
        // Warned about at open already, if it was bad then.
        let on_disk = read_valid(&self.file, report, false);
        if !on_disk.is_empty() && on_disk != self.loaded {
            if let Ok(other) = create(device, &on_disk) {
                // SAFETY: both caches are live caches of this device and other is not the
                // destination.
                let _ = unsafe { device.merge_pipeline_caches(self.raw, &[other]) };
                // SAFETY: other was made above for the merge only and nothing else holds it.
                unsafe { device.destroy_pipeline_cache(other, None) };
            }
        }
        let Some(data) = self.data(device) else {
            return;
        };
        // Complete or absent, through a temporary file and a rename; not synced: a cache
        // lost to a power cut costs a compile, and a damaged one is caught by its checksum.
        let dir = self.file.parent().unwrap_or(Path::new("."));
        let written = std::fs::create_dir_all(dir)
            .map_err(|e| e.to_string())
            .and_then(|()| write_complete(&self.file, &wrap(&data)).map_err(|e| e.to_string()));
        if let Err(e) = written {
            log::warn!("pipeline cache {}: not saved: {e}", self.file.display());
        }
    }

    pub(crate) fn destroy(&mut self, device: &ash::Device) {
        super::trace::trace!("destroy PipelineCache {}", h(self.raw));
        // SAFETY: called once at teardown, after every pipeline creation that used the cache has
        // returned.
        unsafe { device.destroy_pipeline_cache(self.raw, None) };
        self.raw = vk::PipelineCache::null();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report() -> DeviceReport {
        DeviceReport {
            index: 0,
            name: "test".into(),
            kind: "cpu".into(),
            api_version: "1.3".into(),
            driver: String::new(),
            driver_id: vk::DriverId::MESA_LLVMPIPE,
            conformance: String::new(),
            limits: Default::default(),
            features: Default::default(),
            vendor_id: 0x10005,
            device_id: 0,
            pipeline_cache_uuid: [7; 16],
            dynamic_rendering: true,
            synchronization2: true,
            api: Some(crate::gpu::dispatch::Api::Core13),
            pipeline_statistics: true,
            timestamps: true,
            queue_family: Some(0),
            unsuitable: None,
        }
    }

    fn driver_blob(r: &DeviceReport) -> Vec<u8> {
        let mut b = Vec::new();
        for v in [32u32, 1, r.vendor_id, r.device_id] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b.extend_from_slice(&r.pipeline_cache_uuid);
        b.extend_from_slice(b"compiled pipelines");
        b
    }

    #[test]
    fn an_echo_of_the_loaded_data_is_not_saved_again() {
        let header = [1u8; 32];
        let loaded = [header, header].concat();
        // A driver that prepends its header to the initial data: the header alone is kept.
        let echoed = [&header[..], &loaded].concat();
        assert_eq!(new_data(&echoed, &loaded), &header[..]);
        // A driver that returns new pipelines is kept whole; so is a first save.
        let grown = [&loaded[..], b"new pipeline"].concat();
        assert_eq!(new_data(&grown, &loaded), &grown[..]);
        assert_eq!(new_data(&header, &[]), &header[..]);
    }

    #[test]
    fn a_wrapped_blob_comes_back_and_any_damage_is_named() {
        let r = report();
        let blob = driver_blob(&r);
        let file = wrap(&blob);
        assert_eq!(unwrap(&file, &r).unwrap(), &blob[..]);
        // Truncated: the length no longer matches.
        let err = unwrap(&file[..file.len() - 1], &r).unwrap_err();
        assert!(err.contains("truncated or corrupt"), "{err}");
        // One flipped bit in the driver's data: the checksum catches it.
        let mut bad = file.clone();
        *bad.last_mut().unwrap() ^= 1;
        assert!(unwrap(&bad, &r).unwrap_err().contains("corrupt"));
        // Not ours at all.
        assert_eq!(
            unwrap(b"\x7fELF and more bytes than a header has", &r).unwrap_err(),
            "not a litmus pipeline cache"
        );
        // Whole, but from another driver build.
        let other = DeviceReport {
            pipeline_cache_uuid: [8; 16],
            ..report()
        };
        assert!(
            unwrap(&file, &other)
                .unwrap_err()
                .contains("another device")
        );
        // The file name carries the device and the UUID.
        let name = file_for(Path::new("/c"), &r);
        assert_eq!(
            name,
            Path::new("/c/pipelines-10005-0000-07070707070707070707070707070707.bin")
        );
    }
}
