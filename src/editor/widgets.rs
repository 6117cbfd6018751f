//! Small widgets shared by the graph view and the inspector: param editors (drag values with the
//! param's range, vector rows, colour pickers) and the colours of port types.

use crate::nodes::{ParamDef, ParamType, PortType};
use eframe::egui;

/// The colour of a socket / wire of type `ty` (as in Blender: grey scalars, purple vectors,
/// yellow colours).
pub fn port_color(ty: PortType) -> egui::Color32 {
    match ty {
        PortType::Scalar => egui::Color32::from_rgb(161, 161, 161),
        PortType::Vec2 => egui::Color32::from_rgb(80, 170, 220),
        PortType::Vec3 => egui::Color32::from_rgb(99, 99, 199),
        PortType::Color => egui::Color32::from_rgb(199, 199, 41),
    }
}

/// Drag speed that crosses the param's range in about 300 pixels; half a degree a pixel for a
/// rotation (whose range is two turns).
fn speed(p: &ParamDef) -> f64 {
    if p.ty == ParamType::Rotation {
        return 0.5;
    }
    let span = (p.max - p.min) as f64;
    if span.is_finite() && span > 0.0 {
        span / 300.0
    } else {
        0.01
    }
}

/// Editor for one param value. `value` holds the components; returns true when the user
/// changed them this frame.
pub fn param_editor(ui: &mut egui::Ui, p: &ParamDef, value: &mut Vec<f32>) -> bool {
    value.resize(p.ty.components(), 0.0);
    let range = p.min..=p.max;
    let mut changed = false;
    let response = match p.ty {
        ParamType::Scalar => {
            let r = ui.add(
                egui::DragValue::new(&mut value[0])
                    .range(range)
                    .speed(speed(p))
                    .max_decimals(4),
            );
            changed |= r.changed();
            r
        }
        ParamType::Int => {
            let mut v = value[0].round() as i64;
            let r = ui.add(
                egui::DragValue::new(&mut v)
                    .range(p.min.ceil() as i64..=p.max.floor() as i64)
                    .speed(0.1),
            );
            if r.changed() {
                value[0] = v as f32;
                changed = true;
            }
            r
        }
        ParamType::Vec2 | ParamType::Vec3 | ParamType::Rotation => {
            let names = ["x", "y", "z"];
            let unit = if p.ty == ParamType::Rotation {
                "°"
            } else {
                ""
            };
            let inner = ui.horizontal(|ui| {
                ui.spacing_mut().item_spacing.x = 2.0;
                for (i, c) in value.iter_mut().enumerate() {
                    let r = ui.add(
                        egui::DragValue::new(c)
                            .range(range.clone())
                            .speed(speed(p))
                            .max_decimals(3)
                            .prefix(format!("{}: ", names[i]))
                            .suffix(unit),
                    );
                    changed |= r.changed();
                }
            });
            inner.response
        }
        ParamType::Color => {
            let mut rgb = [value[0], value[1], value[2]];
            let r = ui.color_edit_button_rgb(&mut rgb);
            if r.changed() {
                for (dst, src) in value.iter_mut().zip(rgb) {
                    *dst = src.clamp(p.min, p.max);
                }
                changed = true;
            }
            r
        }
    };
    if !p.doc.is_empty() {
        response.on_hover_text(&p.doc);
    }
    changed
}
