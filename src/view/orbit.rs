//! The viewer's camera: the scene's camera turned about its target by a drag and moved closer
//! or farther by the wheel. Pure functions of the scene's camera and the orbit, so a view is
//! the scene file's camera plus three numbers, and `S` writes the camera they give.

use glam::{Quat, Vec3};

use crate::scene::Camera;

/// Degrees the camera turns per pixel dragged.
pub const DEGREES_PER_PIXEL: f32 = 0.4;
/// The distance factor per wheel step (closer when scrolling up).
pub const ZOOM_PER_STEP: f32 = 0.9;

/// How far the view has moved from the scene's camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    /// About the camera's up vector, degrees (dragging right turns the scene right).
    pub(crate) yaw: f32,
    /// About the camera's right vector, degrees, kept within +-89 of the start.
    pub(crate) pitch: f32,
    /// The eye's distance from the target, as a factor of the scene's.
    pub(crate) zoom: f32,
}

impl Default for Orbit {
    fn default() -> Self {
        Orbit {
            yaw: 0.0,
            pitch: 0.0,
            zoom: 1.0,
        }
    }
}

impl Orbit {
    /// A drag of (dx, dy) pixels, y down.
    pub fn drag(&mut self, dx: f32, dy: f32) {
        self.yaw -= dx * DEGREES_PER_PIXEL;
        self.pitch = (self.pitch + dy * DEGREES_PER_PIXEL).clamp(-89.0, 89.0);
    }

    /// `steps` wheel steps (positive: towards the target).
    pub fn wheel(&mut self, steps: f32) {
        self.zoom = (self.zoom * ZOOM_PER_STEP.powf(steps)).clamp(1e-3, 1e3);
    }

    /// The scene's camera moved by this orbit: the eye turned about the target (yaw about
    /// `up`, then pitch about the camera's right), at `zoom` times the distance. The identity
    /// orbit returns the camera unchanged, bit for bit.
    pub fn apply(&self, camera: &Camera) -> Camera {
        if *self == Orbit::default() {
            return *camera;
        }
        let offset = camera.eye - camera.target;
        let up = camera.up.normalize_or(Vec3::Y);
        let right = offset.cross(up).normalize_or(Vec3::X);
        let q = Quat::from_axis_angle(up, self.yaw.to_radians())
            * Quat::from_axis_angle(right, self.pitch.to_radians());
        Camera {
            eye: camera.target + q * offset * self.zoom,
            up: q * camera.up,
            ..*camera
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-4
    }

    #[test]
    fn the_identity_orbit_is_the_scene_camera() {
        let c = Camera::default();
        assert_eq!(Orbit::default().apply(&c), c);
    }

    #[test]
    fn a_drag_turns_the_eye_about_the_target() {
        // Eye on +Z looking at the origin; dragging 225 px right turns it 90 degrees about +Y,
        // to -X (the scene turns right under the cursor).
        let c = Camera::default();
        let mut o = Orbit::default();
        o.drag(90.0 / DEGREES_PER_PIXEL, 0.0);
        let moved = o.apply(&c);
        assert!(close(moved.eye, Vec3::new(-5.0, 0.0, 0.0)), "{}", moved.eye);
        assert_eq!(moved.target, c.target);
        // Pitch is clamped short of the pole, so `up` never lines up with the view.
        o.drag(0.0, 1e6);
        assert_eq!(o.pitch, 89.0);
    }

    #[test]
    fn the_wheel_scales_the_distance() {
        let c = Camera::default();
        let mut o = Orbit::default();
        o.wheel(2.0);
        let d = (o.apply(&c).eye - c.target).length();
        assert!((d - 5.0 * 0.81).abs() < 1e-5, "{d}");
    }
}
