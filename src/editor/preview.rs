//! The preview panel: an orbit camera around the rock (drag to orbit, right/middle-drag to pan,
//! wheel to zoom, Shift+wheel or the slider to travel along Y, where the rock roams).

use super::state::EditorState;
use eframe::egui;

/// An orbit camera in the rock's world (Y up; X and Z span [-1, 1]).
#[derive(Debug, Clone, PartialEq)]
pub struct OrbitCamera {
    /// Angle around Y, radians.
    pub yaw: f32,
    /// Angle above the XZ plane, radians.
    pub pitch: f32,
    /// Distance from the target.
    pub distance: f32,
    /// The point looked at.
    pub target: [f32; 3],
}

impl Default for OrbitCamera {
    fn default() -> Self {
        OrbitCamera {
            yaw: 0.6,
            pitch: 0.35,
            distance: 4.2,
            target: [0.0, 0.0, 0.0],
        }
    }
}

impl OrbitCamera {
    /// The eye position.
    pub fn eye(&self) -> [f32; 3] {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        [
            self.target[0] + self.distance * cp * sy,
            self.target[1] + self.distance * sp,
            self.target[2] + self.distance * cp * cy,
        ]
    }

    /// Applies pointer input over the preview; returns true when the camera moved.
    pub fn handle_input(&mut self, ui: &egui::Ui, response: &egui::Response) -> bool {
        let before = self.clone();
        if response.dragged_by(egui::PointerButton::Primary) {
            let d = response.drag_delta();
            self.yaw -= d.x * 0.01;
            self.pitch = (self.pitch + d.y * 0.01).clamp(-1.5, 1.5);
        }
        if response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
        {
            let d = response.drag_delta() * 0.003 * self.distance;
            let (sy, cy) = self.yaw.sin_cos();
            // Screen right is (cos yaw, 0, -sin yaw); screen up is roughly +Y.
            self.target[0] -= d.x * cy;
            self.target[2] += d.x * sy;
            self.target[1] += d.y;
        }
        if response.hovered() {
            let (scroll, shift) = ui.input(|i| (i.smooth_scroll_delta.y, i.modifiers.shift));
            if scroll != 0.0 {
                if shift {
                    self.target[1] += scroll * 0.004;
                } else {
                    self.distance = (self.distance * (-scroll * 0.002).exp()).clamp(0.3, 30.0);
                }
            }
        }
        if response.double_clicked() {
            *self = OrbitCamera {
                target: [0.0, self.target[1], 0.0],
                ..OrbitCamera::default()
            };
        }
        *self != before
    }
}

/// The preview panel's state.
#[derive(Default)]
pub struct Preview {
    /// The camera.
    pub camera: OrbitCamera,
    /// Why there is no picture, if there is none.
    pub unavailable: Option<String>,
}

impl Preview {
    /// Draws the preview into `ui`'s available rectangle.
    pub fn ui(&mut self, ui: &mut egui::Ui, st: &EditorState) {
        let size = ui.available_size();
        let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
        self.camera.handle_input(ui, &response);
        ui.painter()
            .rect_filled(rect, 4.0, egui::Color32::from_rgb(24, 26, 30));
        let text = match (&self.unavailable, &st.compiled) {
            (Some(why), _) => format!("No preview: {why}"),
            (None, None) => "No preview: the graph has not compiled yet".into(),
            (None, Some(c)) => format!("{}: {} nodes compiled", c.name, c.live.len()),
        };
        ui.painter().text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            text,
            egui::FontId::proportional(14.0),
            egui::Color32::GRAY,
        );
    }
}
