//! The orbit camera: yaw and pitch around a target, a distance, a vertical field of view.

use glam::{Mat4, Vec3};

/// An orbit camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// The point orbited.
    pub target: Vec3,
    /// Angle about +Y, radians.
    pub yaw: f32,
    /// Angle above the horizon, radians (kept inside (-pi/2, pi/2)).
    pub pitch: f32,
    /// Distance from the target.
    pub distance: f32,
    /// Vertical field of view, radians.
    pub fov_y: f32,
}

impl Camera {
    /// A camera that frames the box `min..max` from a three-quarter view.
    pub fn framing(min: Vec3, max: Vec3) -> Self {
        let center = 0.5 * (min + max);
        let radius = 0.5 * (max - min).length();
        let fov_y = 40f32.to_radians();
        Camera {
            target: center,
            yaw: 0.6,
            pitch: 0.12,
            distance: radius / (0.5 * fov_y).sin(),
            fov_y,
        }
    }

    /// The eye position.
    pub fn eye(&self) -> Vec3 {
        let dir = Vec3::new(
            self.pitch.cos() * self.yaw.sin(),
            self.pitch.sin(),
            self.pitch.cos() * self.yaw.cos(),
        );
        self.target + dir * self.distance
    }

    /// Projection times view for an aspect ratio (width / height).
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        let view = Mat4::look_at_rh(self.eye(), self.target, Vec3::Y);
        let near = (self.distance * 0.01).max(1e-3);
        let proj = Mat4::perspective_rh(
            self.fov_y,
            aspect.max(1e-3),
            near,
            self.distance * 10.0 + 10.0,
        );
        proj * view
    }

    /// Orbits by a drag of `dx`, `dy` radians.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        self.yaw += dx;
        self.pitch = (self.pitch + dy).clamp(-1.5, 1.5);
    }

    /// Pans the target in the view plane by `dx`, `dy` (fractions of the distance).
    pub fn pan(&mut self, dx: f32, dy: f32) {
        let forward = (self.target - self.eye()).normalize_or_zero();
        let right = forward.cross(Vec3::Y).normalize_or_zero();
        let up = right.cross(forward);
        self.target += (right * dx + up * dy) * self.distance;
    }

    /// Zooms by a factor (> 1 moves away).
    pub fn zoom(&mut self, factor: f32) {
        self.distance = (self.distance * factor).clamp(0.05, 1000.0);
    }
}
