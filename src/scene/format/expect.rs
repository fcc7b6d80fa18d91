//! The scene file's `[expect]` table: how a user case is judged (the compare, a golden image),
//! and what it requires of the device, read into scene/expect.rs's `Expect`.

use super::*;
use crate::scene::expect::{
    DEFAULT_REFERENCE_METHOD, DRIVER_PLACEHOLDER, Expect, Method, REFERENCE_EXTENSIONS, Reference,
    Requires,
};
use crate::scene::requirements;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(in crate::scene) struct FileExpect {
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

impl Cx<'_> {
    pub(in crate::scene) fn expect(&self, f: &FileExpect, base_dir: &Path) -> Result<Expect> {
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
            place: self.place(image.span()),
            key: key.to_string(),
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

/// "`x` is not a NAME litmus knows; did you mean `y`?", or with the known names listed when
/// none is near.
fn unknown(what: &str, name: &str, valid: &[&str]) -> String {
    let said = format!("`{name}` is not a {what} litmus knows");
    match nearest(name, valid) {
        Some(k) => format!("{said}; did you mean `{k}`?"),
        None => format!("{said} (known: {})", valid.join(", ")),
    }
}
