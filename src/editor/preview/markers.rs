//! The waterfalls on the preview's picture. In "Add waterfall" mode (the header's button, or
//! holding W over the picture) a click casts the camera ray through the pointer into a density
//! read-back and adds a waterfall where it meets the rock. Each waterfall's source is marked
//! with a ring and its number: drag a marker to move the waterfall over the rock (one read-back
//! at the start of the drag, the camera stays put, one undo step), or press Delete / Backspace
//! over it to remove the waterfall.

use super::Preview;
use crate::editor::error::EditorError;
use crate::editor::live_scene::Outcome;
use crate::editor::state::EditorState;
use crate::volume::Volume;
use eframe::egui;

/// How close (in points) the pointer must be to a waterfall's marker to grab it.
const MARKER_REACH: f32 = 8.0;

/// A camera ray: origin and direction.
type Ray = (glam::Vec3, glam::Vec3);

/// A waterfall's marker held with the primary button.
struct MarkerDrag {
    /// Which waterfall.
    index: usize,
    /// The camera ray through the pointer, not yet applied.
    ray: Option<Ray>,
    /// The density the rays are cast into, read back once when the drag starts.
    density: Option<Volume>,
    /// The button is up: the gesture ends on the next update.
    released: bool,
}

/// What the pointer did to the waterfalls this frame, applied in [`Preview::update`].
#[derive(Default)]
pub(super) struct Markers {
    /// Clicks in "Add waterfall" mode: rays to add a waterfall along.
    clicks: Vec<Ray>,
    /// The marker being dragged.
    drag: Option<MarkerDrag>,
    /// The waterfall to remove.
    remove: Option<usize>,
}

impl Preview {
    /// Whether a waterfall's marker is held (the camera does not orbit meanwhile).
    pub(super) fn dragging_marker(&self) -> bool {
        self.markers.drag.is_some()
    }

    /// A click in "Add waterfall" mode (or with W held) queues a ray to add a waterfall along.
    pub(super) fn handle_placing(&mut self, ui: &egui::Ui, response: &egui::Response) {
        let holding_w = response.hovered()
            && !ui.ctx().egui_wants_keyboard_input()
            && ui.input(|i| i.key_down(egui::Key::W));
        if !(self.placing || holding_w) {
            return;
        }
        if response.hovered() {
            ui.ctx().set_cursor_icon(egui::CursorIcon::Crosshair);
        }
        // A click that let go of a marker adds nothing.
        if response.clicked_by(egui::PointerButton::Primary) && self.markers.drag.is_none() {
            if let Some(p) = response.interact_pointer_pos() {
                let ray = self.ray_at(self.picture, p);
                self.markers.clicks.push(ray);
                // One waterfall per press of the button; Shift+click keeps placing.
                if !ui.input(|i| i.modifiers.shift) {
                    self.placing = false;
                }
            }
        }
    }

    /// The waterfalls' markers: a primary press near one starts dragging it (the moves are
    /// applied in [`Preview::update`]), Delete or Backspace over one removes it.
    pub(super) fn handle_markers(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        st: &EditorState,
    ) {
        if let Some(mut drag) = self.markers.drag.take() {
            ui.ctx().set_cursor_icon(egui::CursorIcon::Grabbing);
            if !ui.input(|i| i.pointer.primary_down()) {
                drag.released = true;
            } else if response.dragged_by(egui::PointerButton::Primary)
                && response.drag_delta() != egui::Vec2::ZERO
            {
                if let Some(p) = response.interact_pointer_pos() {
                    drag.ray = Some(self.ray_at(self.picture, p));
                }
            }
            self.markers.drag = Some(drag);
            return;
        }
        let Some(index) = response.hover_pos().and_then(|p| self.marker_at(st, p)) else {
            return;
        };
        ui.ctx().set_cursor_icon(egui::CursorIcon::Grab);
        response
            .clone()
            .on_hover_text_at_pointer(format!("Waterfall {index}: drag to move, Delete to remove"));
        if ui.input(|i| i.pointer.primary_pressed()) {
            self.markers.drag = Some(MarkerDrag {
                index,
                ray: None,
                density: None,
                released: false,
            });
        } else if !ui.ctx().egui_wants_keyboard_input() {
            // Consumed, so the graph view does not also delete its selected nodes.
            let none = egui::Modifiers::NONE;
            let delete = ui.ctx().input_mut(|i| {
                i.consume_key(none, egui::Key::Delete) | i.consume_key(none, egui::Key::Backspace)
            });
            if delete {
                self.markers.remove = Some(index);
            }
        }
    }

    /// Rings and numbers where the waterfalls are born.
    pub(super) fn paint_markers(&self, painter: &egui::Painter, st: &EditorState) {
        let blue = egui::Color32::from_rgb(90, 190, 255);
        for (i, at) in self.waterfall_markers(st) {
            painter.circle_stroke(at, 5.0, egui::Stroke::new(1.5, blue));
            painter.text(
                at + egui::vec2(7.0, -7.0),
                egui::Align2::LEFT_BOTTOM,
                i.to_string(),
                egui::FontId::proportional(11.0),
                blue,
            );
        }
    }

    /// The waterfalls' markers on the picture, in points, with the waterfalls' indices: where
    /// their sources are seen from the camera, leaving out those behind it or off the picture.
    pub fn waterfall_markers(&self, st: &EditorState) -> Vec<(usize, egui::Pos2)> {
        let rect = self.picture;
        let vp = self.camera.view_proj(rect.width() / rect.height().max(1.0));
        st.graph
            .waterfalls
            .iter()
            .enumerate()
            .filter_map(|(i, w)| {
                let c = vp * glam::Vec3::from(w.position).extend(1.0);
                if c.w <= 0.0 {
                    return None;
                }
                let n = c.truncate() / c.w;
                let at = egui::pos2(
                    rect.left() + (n.x * 0.5 + 0.5) * rect.width(),
                    rect.top() + (0.5 - n.y * 0.5) * rect.height(),
                );
                rect.contains(at).then_some((i, at))
            })
            .collect()
    }

    /// The waterfall whose marker is nearest `p`, if one is within [`MARKER_REACH`] of it.
    fn marker_at(&self, st: &EditorState, p: egui::Pos2) -> Option<usize> {
        self.waterfall_markers(st)
            .into_iter()
            .map(|(i, at)| (i, at.distance(p)))
            .filter(|&(_, d)| d <= MARKER_REACH)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }

    /// Adds a waterfall where the ray meets the rock, on the next [`Preview::update`] (what a
    /// click in "Add waterfall" mode does).
    pub fn place_waterfall_along(&mut self, origin: glam::Vec3, dir: glam::Vec3) {
        self.markers.clicks.push((origin, dir));
    }

    /// What the markers did that needs no GPU: a removal, the end of a drag.
    pub(super) fn apply_marker_edits(&mut self, st: &mut EditorState) {
        if let Some(i) = self.markers.remove.take() {
            st.remove_waterfall(i);
        }
        if self.markers.drag.as_ref().is_some_and(|d| d.released) {
            self.markers.drag = None;
            st.end_gesture();
        }
    }

    /// Casts this frame's rays into a density read-back, once the volume is whole (a rebuild
    /// spread over frames waits for its last piece): each click adds a waterfall (one read-back
    /// per click); a dragged marker follows the pointer over the rock (the density is read back
    /// once, when the drag starts, and every move is cast into it).
    pub(super) fn apply_rays(&mut self, st: &mut EditorState, out: &mut Outcome) {
        let Some(live) = self.gpu.as_ref().map(|g| &g.live) else {
            return;
        };
        if live.busy() {
            return;
        }
        let read = |what: &'static str| match live.read_density()? {
            Ok(vol) => Some(Ok(vol)),
            Err(e) => Some(Err(EditorError::Preview {
                what,
                source: Box::new(e),
            })),
        };
        for (origin, dir) in std::mem::take(&mut self.markers.clicks) {
            match read("add waterfall") {
                Some(Ok(vol)) => {
                    st.add_waterfall_at_ray(&vol, origin, dir);
                }
                Some(Err(e)) => out.errors.push(e),
                None => {}
            }
        }
        if let Some(drag) = self.markers.drag.as_mut() {
            if drag.density.is_none() {
                match read("move waterfall") {
                    Some(Ok(vol)) => drag.density = Some(vol),
                    Some(Err(e)) => out.errors.push(e),
                    None => {}
                }
            }
            if let (Some(vol), Some((origin, dir))) = (&drag.density, drag.ray.take()) {
                st.move_waterfall_to_ray(drag.index, vol, origin, dir);
            }
        }
    }
}
