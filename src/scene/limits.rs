//! Every range a scene value must lie in, defined once: the parser (`format.rs`) and the sweeps
//! of `litmus dump` (`animate.rs`) check against these and say the same `expected` words. Owns
//! the numbers only; it reads no file and knows no Vulkan.

/// A range a number must lie in, and how an error message says so ("expected ...").
#[derive(Clone, Copy)]
pub(crate) struct Limit {
    ok: fn(f64) -> bool,
    pub(crate) expected: &'static str,
}

impl Limit {
    /// Finite and within the range.
    pub(crate) fn contains(&self, x: f64) -> bool {
        x.is_finite() && (self.ok)(x)
    }
}

/// Lights a scene may have: the size of the shaders' light array (src/shader_interface.rs).
pub(crate) const MAX_LIGHTS: usize = crate::shader_interface::MAX_LIGHTS;

/// An animation's rate (frames per second): its videos' and the viewer's playback.
pub(crate) const FPS: Limit = Limit {
    ok: |x| x > 0.0 && x <= 1000.0,
    expected: "frames per second in (0, 1000]",
};
/// A color component.
pub(crate) const COLOR: Limit = Limit {
    ok: |x| (0.0..=1.0).contains(&x),
    expected: "a color component in 0..=1",
};
/// The vertical field of view, degrees.
pub(crate) const FOV_Y: Limit = Limit {
    ok: |x| x > 0.0 && x < 180.0,
    expected: "degrees in (0, 180)",
};
/// The orthographic view's height, world units.
pub(crate) const ORTHO_HEIGHT: Limit = Limit {
    ok: |x| x > 0.0 && x < 1e30,
    expected: "a positive number",
};
/// A spot light's cone half-angle, degrees.
pub(crate) const CUTOFF: Limit = Limit {
    ok: |x| x > 0.0 && x <= 90.0,
    expected: "degrees with 0 < cutoff <= 90",
};
/// A spot light's exponent.
pub(crate) const EXPONENT: Limit = Limit {
    ok: |x| (0.0..=128.0).contains(&x),
    expected: "a number in 0..=128",
};
/// A material's shininess (the specular exponent S).
pub(crate) const SHININESS: Limit = Limit {
    ok: |x| (0.0..=128.0).contains(&x),
    expected: "a number in 0..=128",
};
/// An orbit's angle over the whole animation, degrees (either way round).
pub(crate) const ORBIT_DEGREES: Limit = Limit {
    ok: |x| x.abs() <= 1e6,
    expected: "degrees",
};
/// One attenuation factor (constant, linear or quadratic); not all three may be 0.
pub(crate) const ATTENUATION: Limit = Limit {
    ok: |x| (0.0..1e30).contains(&x),
    expected: "an attenuation factor >= 0",
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_include_and_exclude_their_ends_as_documented() {
        assert!(CUTOFF.contains(90.0) && !CUTOFF.contains(0.0) && !CUTOFF.contains(90.5));
        assert!(FOV_Y.contains(179.0) && !FOV_Y.contains(180.0) && !FOV_Y.contains(0.0));
        assert!(SHININESS.contains(0.0) && SHININESS.contains(128.0) && !SHININESS.contains(128.5));
        assert!(EXPONENT.contains(0.0) && !EXPONENT.contains(-1.0));
        assert!(COLOR.contains(1.0) && !COLOR.contains(1.01) && !COLOR.contains(f64::NAN));
        assert!(ATTENUATION.contains(0.0) && !ATTENUATION.contains(-0.1));
        assert!(ORTHO_HEIGHT.contains(4.0) && !ORTHO_HEIGHT.contains(0.0));
        assert!(!ORTHO_HEIGHT.contains(f64::INFINITY));
    }
}
