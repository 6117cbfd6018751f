//! Frames (comment boxes) in the graph view: drawn behind their nodes, sized to them, with a
//! header that moves them together (drag), selects them (click), renames the frame (double
//! click) and offers its colour and removal (right click). Plain egui: the node rectangles come
//! from the graph view.

use crate::graph::{Frame, NodeId};
use eframe::egui::{self, Color32, Rect, Vec2};
use std::collections::HashMap;

/// Colours offered for a frame (sRGB), like Blender's and Material Maker's comment colours.
pub const PALETTE: [[f32; 3]; 8] = [
    [0.29, 0.33, 0.41],
    [0.42, 0.27, 0.27],
    [0.27, 0.40, 0.30],
    [0.42, 0.38, 0.24],
    [0.35, 0.28, 0.43],
    [0.24, 0.38, 0.42],
    [0.44, 0.33, 0.25],
    [0.33, 0.33, 0.33],
];

/// Space around a frame's nodes and the height of its header, at zoom 1 (graph units).
const PAD: f32 = 14.0;
const HEADER: f32 = 26.0;

/// What the user did to a frame this frame.
#[derive(Debug, Clone, PartialEq)]
pub enum FrameAction {
    /// The header was dragged by this much (screen points): move the frame's nodes.
    Drag(usize, Vec2),
    /// The header was clicked: select the frame's nodes.
    Select(usize),
    /// A new title was entered.
    Rename(usize, String),
    /// A colour was picked.
    Recolor(usize, [f32; 3]),
    /// "Remove frame" (the nodes stay).
    Remove(usize),
}

/// The frames' own view state: which title is being edited.
#[derive(Debug, Default)]
pub struct FrameView {
    renaming: Option<(usize, String)>,
}

/// A frame's colour as egui draws it.
fn color32(c: [f32; 3], alpha: u8) -> Color32 {
    let [r, g, b] = c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8);
    Color32::from_rgba_unmultiplied(r, g, b, alpha)
}

/// Each frame's body and header rectangles on screen, from its nodes' drawn rectangles; a
/// frame with no drawn node has none.
pub fn frame_rects(
    frames: &[Frame],
    node_rects: &HashMap<NodeId, Rect>,
    zoom: f32,
) -> Vec<Option<(Rect, Rect)>> {
    frames
        .iter()
        .map(|f| {
            let body = f
                .nodes
                .iter()
                .filter_map(|n| node_rects.get(n))
                .copied()
                .reduce(|a, b| a.union(b))?
                .expand(PAD * zoom);
            let header = Rect::from_min_max(
                body.min - Vec2::new(0.0, HEADER * zoom),
                egui::pos2(body.max.x, body.min.y),
            );
            Some((body.union(header), header))
        })
        .collect()
}

impl FrameView {
    /// Paints the frames into `slot` (a painter slot taken before the nodes were drawn, so they
    /// lie beneath) and handles their headers, which sit above the nodes for the pointer.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        slot: egui::layers::ShapeIdx,
        frames: &[Frame],
        node_rects: &HashMap<NodeId, Rect>,
        zoom: f32,
    ) -> Vec<FrameAction> {
        let mut out = Vec::new();
        let rects = frame_rects(frames, node_rects, zoom);
        let mut shapes = Vec::new();
        let font = egui::FontId::proportional((14.0 * zoom).clamp(6.0, 40.0));
        for (i, (frame, rect)) in frames.iter().zip(&rects).enumerate() {
            let Some((whole, header)) = *rect else {
                continue;
            };
            let radius = 6.0 * zoom;
            shapes.push(egui::Shape::rect_filled(
                whole,
                radius,
                color32(frame.color, 110),
            ));
            shapes.push(egui::Shape::rect_stroke(
                whole,
                radius,
                egui::Stroke::new(1.0, color32(frame.color, 230)),
                egui::StrokeKind::Inside,
            ));
            let id = ui.id().with(("frame", i));
            let r = ui.interact(header, id, egui::Sense::click_and_drag());
            let editing = self.renaming.as_ref().is_some_and(|(e, _)| *e == i);
            if editing {
                let text_rect = header.shrink2(Vec2::new(8.0 * zoom, 3.0 * zoom));
                if let Some((_, text)) = self.renaming.as_mut() {
                    let edit = ui.put(
                        text_rect,
                        egui::TextEdit::singleline(text).font(font.clone()),
                    );
                    edit.request_focus();
                    let done =
                        ui.input(|inp| inp.key_pressed(egui::Key::Enter)) || edit.lost_focus();
                    let cancel = ui.input(|inp| inp.key_pressed(egui::Key::Escape));
                    if cancel {
                        self.renaming = None;
                    } else if done {
                        let title: String = text.chars().filter(|c| !c.is_control()).collect();
                        out.push(FrameAction::Rename(i, title));
                        self.renaming = None;
                    }
                }
            } else {
                let title = if frame.title.is_empty() {
                    "Frame"
                } else {
                    &frame.title
                };
                shapes.push(ui.painter().fonts_mut(|f| {
                    egui::Shape::text(
                        f,
                        header.left_center() + Vec2::new(8.0 * zoom, 0.0),
                        egui::Align2::LEFT_CENTER,
                        title,
                        font.clone(),
                        Color32::from_gray(235),
                    )
                }));
            }
            if r.dragged() && r.drag_delta() != Vec2::ZERO {
                out.push(FrameAction::Drag(i, r.drag_delta()));
            }
            if r.double_clicked() {
                self.renaming = Some((i, frame.title.clone()));
            } else if r.clicked() {
                out.push(FrameAction::Select(i));
            }
            let r = r.on_hover_text(
                "Drag to move the frame; double-click to rename; right-click for colour",
            );
            r.context_menu(|ui| {
                if ui.button("Rename").clicked() {
                    self.renaming = Some((i, frame.title.clone()));
                    ui.close();
                }
                ui.horizontal(|ui| {
                    for c in PALETTE {
                        let (rect, resp) =
                            ui.allocate_exact_size(Vec2::splat(18.0), egui::Sense::click());
                        ui.painter().rect_filled(rect, 3.0, color32(c, 255));
                        if resp.clicked() {
                            out.push(FrameAction::Recolor(i, c));
                            ui.close();
                        }
                    }
                });
                if ui.button("Remove frame (keeps the nodes)").clicked() {
                    out.push(FrameAction::Remove(i));
                    ui.close();
                }
            });
        }
        ui.painter().set(slot, egui::Shape::Vec(shapes));
        out
    }
}
