//! A scene file's `[expect]` table: what makes it a conformance case of a user's suite
//! (`litmus conform --suite DIR`): how the device's image is judged, what the case needs of the
//! device, and optionally a golden reference image to judge it against instead of the CPU
//! model. docs/scene-format.md; the rest of the scene ignores it. The table is read by
//! scene/format/expect.rs, with the rest of the file.

use std::path::PathBuf;

use crate::error::Result;

/// How an image is judged against its reference (a conformance case's compare, a user case's
/// `[expect]`): VK-GL-CTS's compare methods.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Every channel of every pixel identical.
    Exact,
    /// Coverage identical and every channel within the threshold (8-bit levels).
    Threshold(u8),
    /// A pixel passes if a pixel of the other image within `radius` (Chebyshev distance) matches
    /// it within `threshold` on every channel, both ways (CTS's
    /// intThresholdPositionDeviationCompare).
    PositionDeviation { threshold: u8, radius: u32 },
    /// The same pixels covered; colors not compared.
    Coverage,
}

impl Method {
    pub fn describe(self) -> String {
        match self {
            Method::Exact => "exact".into(),
            Method::Threshold(t) => format!("threshold {t}"),
            Method::PositionDeviation { threshold, radius } => {
                format!("threshold {threshold} within {radius} px")
            }
            Method::Coverage => "coverage".into(),
        }
    }
}

/// The compare of a case without its own: the built-in suite's usual (2 levels absorb the
/// drivers' rounding of the lighting arithmetic).
pub(crate) const DEFAULT_MODEL_METHOD: Method = Method::Threshold(2);
/// The compare against a golden image without its own: the device's own image, blessed, again.
pub(crate) const DEFAULT_REFERENCE_METHOD: Method = Method::Exact;

/// The image file formats a reference may be in.
pub(crate) const REFERENCE_EXTENSIONS: [&str; 2] = ["png", "exr"];

/// In a reference's file name: the driver's name (`mesa_llvmpipe`, `google_swiftshader`), for
/// golden images that are each driver's own.
pub(crate) const DRIVER_PLACEHOLDER: &str = "{driver}";

#[cfg(test)]
mod tests {
    use ash::vk::DriverId;

    #[test]
    fn driver_keys_are_the_driver_ids_in_lower_case() {
        assert_eq!(super::driver_key(DriverId::MESA_LLVMPIPE), "mesa_llvmpipe");
        assert_eq!(
            super::driver_key(DriverId::GOOGLE_SWIFTSHADER),
            "google_swiftshader"
        );
        assert_eq!(super::driver_key(DriverId::from_raw(9999)), "driver_9999");
    }
}

/// What a case expects (Default: a scene file without `[expect]`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Expect {
    /// The compare against the CPU model (None: DEFAULT_MODEL_METHOD); unused with a reference.
    pub method: Option<Method>,
    pub(crate) requires: Requires,
    pub reference: Option<Reference>,
}

impl Expect {
    /// How the device's image is judged: against the reference if there is one, else the model.
    pub fn method(&self) -> Method {
        match &self.reference {
            Some(r) => r.method,
            None => self.method.unwrap_or(DEFAULT_MODEL_METHOD),
        }
    }
}

/// What a case needs of the device; a device without it skips the case.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Requires {
    /// VkPhysicalDeviceFeatures members, by their Vulkan names (`depthBounds`).
    pub(crate) features: Vec<String>,
    /// VkPhysicalDeviceLimits members and the least value each must have.
    pub limits: Vec<(String, u32)>,
    /// The least image side the device must render (besides the scene's own width and height).
    pub(crate) image_side: u32,
}

/// A golden image the device's image is compared against.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    /// Resolved against the scene file's directory.
    pub path: PathBuf,
    /// Where the scene file names it, for messages about the file.
    pub(crate) place: crate::error::Place,
    /// The key that names it (`expect.reference.image`).
    pub(crate) key: String,
    pub method: Method,
}

impl Reference {
    /// Whether the file is each driver's own (its name holds `{driver}`).
    pub(crate) fn per_driver(&self) -> bool {
        self.path.to_string_lossy().contains(DRIVER_PLACEHOLDER)
    }

    /// The file for the driver named `driver` (see `driver_key`).
    pub(crate) fn path_for(&self, driver: &str) -> PathBuf {
        PathBuf::from(
            self.path
                .to_string_lossy()
                .replace(DRIVER_PLACEHOLDER, driver),
        )
    }

    /// An error unless the reference file is there (a case is run against it); a per-driver
    /// file is looked for when the driver is known, by the worker.
    pub fn check_present(&self) -> Result<()> {
        if self.per_driver() || self.path.is_file() {
            return Ok(());
        }
        Err(self.place.error(Some(&self.key), format!(
            "{}: no such file (bless the case's current image with `litmus conform --suite DIR --update-references`)",
            self.path.display()
        )))
    }
}

/// A driver's name in per-driver reference files: its VkDriverId in lower case
/// (`mesa_llvmpipe`, `google_swiftshader`), or `driver_N` for an id ash does not name.
pub(crate) fn driver_key(id: ash::vk::DriverId) -> String {
    let name = format!("{id:?}");
    // ash prints an id it does not name as the bare number.
    let named = name.starts_with(|c: char| c.is_ascii_uppercase());
    if named
        && name
            .chars()
            .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
    {
        name.to_ascii_lowercase()
    } else {
        format!("driver_{}", id.as_raw())
    }
}
