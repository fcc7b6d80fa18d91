//! How a device is judged: its profile (the rules of the CPU model it is held to) and `--judge`.
//! The subpixel precision comes from the device (subPixelPrecisionBits); the arithmetic
//! (snapping, clipping, coverage walk, attribute planes) from a small table keyed by VkDriverId,
//! for the drivers whose rasterizer the model reproduces bit for bit. Any other driver is judged
//! by the Vulkan spec's bounds instead of one exact image (docs/conformance.md). This module must
//! not render.

use ash::vk;

use crate::cpu::{Arithmetic, RasterRules};
use crate::gpu::DeviceReport;

/// How a device's images are judged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Profile {
    /// The profile's name, as `litmus info` and the reports show it.
    pub name: &'static str,
    /// The rules the CPU model renders the reference with.
    pub(crate) rules: RasterRules,
    /// True when the model reproduces this driver's rasterization exactly; false when only the
    /// spec's freedom bounds what the driver may do.
    pub exact: bool,
}

/// How to judge, as `--judge` says it (and a pool's request, by the same names).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Judge {
    /// Exact for a driver whose rasterizer the model knows, the spec's bounds otherwise.
    #[default]
    Auto,
    /// The model's exact image (for an unknown driver: lavapipe's arithmetic at the device's
    /// subpixel precision).
    Exact,
    /// The spec's bounds, for any conformant driver: pixels within the snapping band of an
    /// edge may differ in coverage and take a neighbouring primitive's color.
    Spec,
}

impl Judge {
    /// The judge's name, as `--judge` takes it.
    pub fn name(self) -> &'static str {
        match self {
            Judge::Auto => "auto",
            Judge::Exact => "exact",
            Judge::Spec => "spec",
        }
    }
}

impl Profile {
    /// This profile as `judge` asks.
    pub(crate) fn judged(self, judge: Judge) -> Profile {
        match judge {
            Judge::Auto => self,
            Judge::Exact => Profile {
                exact: true,
                ..self
            },
            Judge::Spec => Profile {
                name: "spec",
                rules: RasterRules {
                    subpixel_bits: self.rules.subpixel_bits,
                    arithmetic: Arithmetic::Lavapipe,
                },
                exact: false,
            },
        }
    }

    /// One line for people: the profile and what it means.
    pub fn describe(&self) -> String {
        if self.exact {
            format!(
                "{} (exact: {:?} arithmetic, {} subpixel bits)",
                self.name, self.rules.arithmetic, self.rules.subpixel_bits
            )
        } else {
            format!(
                "spec (bounds: {} subpixel bits, edge band {} units)",
                self.rules.subpixel_bits,
                crate::cpu::SPEC_SLACK
            )
        }
    }
}

/// The drivers whose rasterizer the model knows, by VkDriverId.
const KNOWN: [(vk::DriverId, &str, Arithmetic); 2] = [
    (
        vk::DriverId::MESA_LLVMPIPE,
        "lavapipe",
        Arithmetic::Lavapipe,
    ),
    (
        vk::DriverId::GOOGLE_SWIFTSHADER,
        "swiftshader",
        Arithmetic::SwiftShader,
    ),
];

/// The profile for a device: its own subpixel precision, and the arithmetic of its driver if
/// litmus knows it.
impl Profile {
    /// The rules `explain` walks a pixel of this device through, and a note when they are not
    /// the device's own: the explanation follows lavapipe's setup (explain/pixel.rs), so a driver
    /// the model reproduces another way (SwiftShader's spans) is explained by lavapipe's rules.
    pub fn explain_rules(&self, device: &str) -> (RasterRules, Option<String>) {
        match self.rules.arithmetic {
            Arithmetic::Lavapipe => (self.rules, None),
            _ => (
                RasterRules::LAVAPIPE,
                Some(format!(
                    "{device} sets triangles up its own way (the model's spans.rs); explain follows lavapipe's rules"
                )),
            ),
        }
    }
}

/// The tolerance the device's rasterizer calls for.
pub fn for_device(report: &DeviceReport) -> Profile {
    for_driver(report.driver_id, report.limits.sub_pixel_precision_bits)
}

/// The profile for a driver id and subpixel precision.
pub(crate) fn for_driver(id: vk::DriverId, subpixel_bits: u32) -> Profile {
    match KNOWN.iter().find(|k| k.0 == id) {
        Some(&(_, name, arithmetic)) => Profile {
            name,
            rules: RasterRules {
                subpixel_bits,
                arithmetic,
            },
            exact: true,
        },
        None => Profile {
            name: "spec",
            rules: RasterRules {
                subpixel_bits,
                arithmetic: Arithmetic::Lavapipe,
            },
            exact: false,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_drivers_get_their_arithmetic_and_the_device_precision() {
        let lvp = for_driver(vk::DriverId::MESA_LLVMPIPE, 8);
        assert_eq!(
            (lvp.name, lvp.rules, lvp.exact),
            ("lavapipe", RasterRules::LAVAPIPE, true)
        );
        let ss = for_driver(vk::DriverId::GOOGLE_SWIFTSHADER, 4);
        assert_eq!(ss.rules, RasterRules::SWIFTSHADER);
        // A SwiftShader built without legacy precision reports 8 bits and is modelled so.
        assert_eq!(
            for_driver(vk::DriverId::GOOGLE_SWIFTSHADER, 8)
                .rules
                .subpixel_bits,
            8
        );
        let other = for_driver(vk::DriverId::NVIDIA_PROPRIETARY, 8);
        assert_eq!((other.name, other.exact), ("spec", false));
    }
}
