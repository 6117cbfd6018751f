//! The orbit camera: yaw and pitch around a target, a distance, a vertical field of view; and
//! its plain form in a graph file ([`crate::graph::ViewCamera`]).

use crate::graph::ViewCamera;
use glam::{Mat4, Vec3};

/// Vertical field of view of every camera made here, radians (40 degrees).
pub const FOV_Y_RAD: f32 = 40.0 * std::f32::consts::PI / 180.0;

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
        let fov_y = FOV_Y_RAD;
        Camera {
            target: center,
            yaw: 0.6,
            pitch: 0.12,
            distance: radius / (0.5 * fov_y).sin(),
            fov_y,
        }
    }

    /// The camera a graph file names as its default view.
    pub fn from_view(v: &ViewCamera) -> Self {
        Camera {
            target: Vec3::from(v.target),
            yaw: v.yaw,
            pitch: v.pitch,
            distance: v.distance,
            fov_y: FOV_Y_RAD,
        }
    }

    /// This camera as a graph file stores it (the pitch and distance brought within the
    /// file's limits, the yaw into [-pi, pi], each number rounded to 3 decimals so a saved
    /// view reads well).
    pub fn to_view(&self) -> ViewCamera {
        use crate::graph::{MAX_CAMERA_DISTANCE, MAX_CAMERA_PITCH_RAD};
        let round = |x: f32| (x * 1000.0).round() / 1000.0 + 0.0;
        let yaw = (self.yaw + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU)
            - std::f32::consts::PI;
        ViewCamera {
            target: self.target.to_array().map(round),
            yaw: round(yaw),
            pitch: round(
                self.pitch
                    .clamp(-MAX_CAMERA_PITCH_RAD, MAX_CAMERA_PITCH_RAD),
            ),
            distance: round(self.distance).clamp(0.001, MAX_CAMERA_DISTANCE),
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
