//! A scene file's `[expect]` table: what makes it a conformance case of a user's suite
//! (`litmus conform --suite DIR`): how the device's image is judged, what the case needs of the
//! device, and optionally a golden reference image to judge it against instead of the CPU
//! model. docs/scene-format.md; the rest of the scene ignores it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use super::format::{Cx, MAX_IMAGE_SIDE};
use super::requirements;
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

type S<T> = Option<Spanned<T>>;

/// The compare of a case without its own: the built-in suite's usual (2 levels absorb the
/// drivers' rounding of the lighting arithmetic).
pub const DEFAULT_MODEL_METHOD: Method = Method::Threshold(2);
/// The compare against a golden image without its own: the device's own image, blessed, again.
pub const DEFAULT_REFERENCE_METHOD: Method = Method::Exact;

/// The image file formats a reference may be in.
pub const REFERENCE_EXTENSIONS: [&str; 2] = ["png", "exr"];

/// In a reference's file name: the driver's name (`mesa_llvmpipe`, `google_swiftshader`), for
/// golden images that are each driver's own.
pub const DRIVER_PLACEHOLDER: &str = "{driver}";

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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileExpect {
    compare: S<String>,
    threshold: S<i64>,
    radius: S<i64>,
    requires: Option<FileRequires>,
    reference: Option<Spanned<FileReference>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileRequires {
    features: S<Vec<Spanned<String>>>,
    limits: Option<BTreeMap<Spanned<String>, Spanned<i64>>>,
    image_side: S<i64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileReference {
    image: S<String>,
    compare: S<String>,
    threshold: S<i64>,
    radius: S<i64>,
}

/// What a case expects (Default: a scene file without `[expect]`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Expect {
    /// The compare against the CPU model (None: DEFAULT_MODEL_METHOD); unused with a reference.
    pub method: Option<Method>,
    pub requires: Requires,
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
    pub features: Vec<String>,
    /// VkPhysicalDeviceLimits members and the least value each must have.
    pub limits: Vec<(String, u32)>,
    /// The least image side the device must render (besides the scene's own width and height).
    pub image_side: u32,
}

/// A golden image the device's image is compared against.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    /// Resolved against the scene file's directory.
    pub path: PathBuf,
    /// `FILE:LINE:COL: expect.reference.image`, for messages about the file.
    pub origin: String,
    pub method: Method,
}

impl Reference {
    /// Whether the file is each driver's own (its name holds `{driver}`).
    pub fn per_driver(&self) -> bool {
        self.path.to_string_lossy().contains(DRIVER_PLACEHOLDER)
    }

    /// The file for the driver named `driver` (see `driver_key`).
    pub fn path_for(&self, driver: &str) -> PathBuf {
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
        Err(crate::error::Error::input(format!(
            "{}: {}: no such file (bless the case's current image with `litmus conform --suite DIR --update-references`)",
            self.origin,
            self.path.display()
        )))
    }
}

impl Cx<'_> {
    pub(super) fn expect(&self, f: &FileExpect, base_dir: &Path) -> Result<Expect> {
        let method = self.method(&f.compare, &f.threshold, &f.radius, "expect", None)?;
        let reference = match &f.reference {
            None => None,
            Some(r) => {
                if let Some(m) = f.compare.as_ref() {
                    return Err(self.err(
                        m.span(),
                        "expect.compare",
                        "a case with a reference image is judged against it, not the CPU model: give the compare in [expect.reference]",
                    ));
                }
                Some(self.reference(r, base_dir)?)
            }
        };
        let requires = match &f.requires {
            None => Requires::default(),
            Some(r) => self.requires(r)?,
        };
        Ok(Expect {
            method,
            requires,
            reference,
        })
    }

    fn reference(&self, r: &Spanned<FileReference>, base_dir: &Path) -> Result<Reference> {
        let f = r.get_ref();
        let Some(image) = &f.image else {
            return Err(self.err(
                r.span(),
                "expect.reference",
                "expected `image = \"FILE.png\"` (or .exr): the golden image, relative to the scene file",
            ));
        };
        let key = "expect.reference.image";
        let written = image.get_ref();
        let ext = Path::new(written)
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        if !ext
            .as_deref()
            .is_some_and(|e| REFERENCE_EXTENSIONS.contains(&e))
        {
            return Err(self.err(
                image.span(),
                key,
                format!("expected a .png or .exr file, found \"{written}\""),
            ));
        }
        let braces = written.replace(DRIVER_PLACEHOLDER, "");
        if braces.contains('{') || braces.contains('}') {
            return Err(self.err(
                image.span(),
                key,
                format!("the only placeholder a file name may hold is {DRIVER_PLACEHOLDER}, found \"{written}\""),
            ));
        }
        let default = Some(DEFAULT_REFERENCE_METHOD);
        let method = self.method(
            &f.compare,
            &f.threshold,
            &f.radius,
            "expect.reference",
            default,
        )?;
        Ok(Reference {
            path: base_dir.join(written),
            origin: self.at(image.span(), key),
            method: method.expect("a default"),
        })
    }

    /// A compare method and its parameters, each allowed only where the method takes it.
    fn method(
        &self,
        compare: &S<String>,
        threshold: &S<i64>,
        radius: &S<i64>,
        table: &str,
        default: Option<Method>,
    ) -> Result<Option<Method>> {
        let name = compare.as_ref().map(|c| c.get_ref().as_str());
        let takes_threshold = matches!(name, Some("threshold" | "position-deviation"));
        if let Some(t) = threshold.as_ref().filter(|_| !takes_threshold) {
            return Err(self.err(
                t.span(),
                &format!("{table}.threshold"),
                "applies to compare = \"threshold\" or \"position-deviation\" (give the compare too)",
            ));
        }
        if let Some(r) = radius
            .as_ref()
            .filter(|_| name != Some("position-deviation"))
        {
            return Err(self.err(
                r.span(),
                &format!("{table}.radius"),
                "applies to compare = \"position-deviation\" (give the compare too)",
            ));
        }
        let level = |key: &str, v: &S<i64>, d: u32, lo: i64, hi: i64| {
            self.int(v, &format!("{table}.{key}"), d, lo, hi)
        };
        let Some(c) = compare else { return Ok(default) };
        Ok(Some(match c.get_ref().as_str() {
            "exact" => Method::Exact,
            "coverage" => Method::Coverage,
            "threshold" => Method::Threshold(level("threshold", threshold, 2, 0, 255)? as u8),
            "position-deviation" => Method::PositionDeviation {
                threshold: level("threshold", threshold, 2, 0, 255)? as u8,
                radius: level("radius", radius, 1, 1, 16)?,
            },
            other => {
                return Err(self.err(
                    c.span(),
                    &format!("{table}.compare"),
                    format!(
                        "expected one of exact, threshold, position-deviation, coverage, found \"{other}\""
                    ),
                ));
            }
        }))
    }

    fn requires(&self, f: &FileRequires) -> Result<Requires> {
        let mut out = Requires {
            image_side: self.int(
                &f.image_side,
                "expect.requires.image_side",
                0,
                1,
                MAX_IMAGE_SIDE,
            )?,
            ..Requires::default()
        };
        for name in f.features.as_ref().map_or(&[][..], |v| v.get_ref()) {
            let n = name.get_ref();
            if requirements::feature(n).is_none() {
                return Err(self.err(
                    name.span(),
                    "expect.requires.features",
                    unknown(
                        "VkPhysicalDeviceFeatures member",
                        n,
                        requirements::FEATURE_NAMES,
                    ),
                ));
            }
            out.features.push(n.clone());
        }
        for (name, value) in f.limits.iter().flatten() {
            let n = name.get_ref();
            let key = format!("expect.requires.limits.{n}");
            if requirements::limit(n).is_none() {
                return Err(self.err(
                    name.span(),
                    &key,
                    unknown(
                        "VkPhysicalDeviceLimits member",
                        n,
                        requirements::LIMIT_NAMES,
                    ),
                ));
            }
            let v = *value.get_ref();
            if !(0..=u32::MAX as i64).contains(&v) {
                return Err(self.err(
                    value.span(),
                    &key,
                    format!(
                        "expected the least value the limit must have, 0..={}, found {v}",
                        u32::MAX
                    ),
                ));
            }
            out.limits.push((n.clone(), v as u32));
        }
        Ok(out)
    }
}

/// A driver's name in per-driver reference files: its VkDriverId in lower case
/// (`mesa_llvmpipe`, `google_swiftshader`), or `driver_N` for an id ash does not name.
pub fn driver_key(id: ash::vk::DriverId) -> String {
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

/// "`x` is not a NAME litmus knows; did you mean `y`?", or with the known names listed when
/// none is near.
fn unknown(what: &str, name: &str, valid: &[&str]) -> String {
    let said = format!("`{name}` is not a {what} litmus knows");
    match super::format::nearest(name, valid) {
        Some(k) => format!("{said}; did you mean `{k}`?"),
        None => format!("{said} (known: {})", valid.join(", ")),
    }
}
