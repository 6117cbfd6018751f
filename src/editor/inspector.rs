//! The inspector: the selected node's params with their docs, its ports, its error; and the
//! graph settings (volume dims, seed, quality presets, the swarm) and the waterfalls.

use super::state::EditorState;
use super::widgets::{param_editor, port_color};
use crate::graph::{PortRef, Settings, Waterfall, MAX_WATERFALL_RATE};
use eframe::egui;

/// Volume presets: (label, dims).
pub const QUALITY_PRESETS: [(&str, [u32; 3]); 4] = [
    ("Draft (64 x 64 x 64)", [64, 64, 64]),
    ("Preview (64 x 160 x 64)", [64, 160, 64]),
    ("Default (96 x 256 x 96)", crate::graph::DEFAULT_DIMS),
    ("High (128 x 384 x 128)", [128, 384, 128]),
];

/// Largest seed the noise volumes take.
const MAX_SEED: u32 = (1 << 24) - 1;

/// Draws the inspector.
pub fn ui(ui: &mut egui::Ui, st: &mut EditorState) {
    egui::ScrollArea::vertical().show(ui, |ui| {
        node_ui(ui, st);
        ui.separator();
        settings_ui(ui, st);
        ui.separator();
        waterfalls_ui(ui, st);
        if let Some(e) = st.library_error.clone() {
            ui.separator();
            ui.colored_label(egui::Color32::LIGHT_RED, "Node or shader library error:");
            ui.label(e);
            ui.label("The last good library stays in use until the file is fixed.");
        }
    });
}

fn node_ui(ui: &mut egui::Ui, st: &mut EditorState) {
    let Some(id) = st.selection.first().copied() else {
        ui.heading("No node selected");
        ui.label("Click a node to edit it here. Right-click the graph to add one.");
        return;
    };
    let Some(node) = st.graph.nodes.get(&id).cloned() else {
        return;
    };
    let Some(def) = st.registry.get(&node.kind).cloned() else {
        ui.heading(format!("{} (unknown type)", node.kind));
        ui.label("This node type is not in the library; it is kept as it is.");
        return;
    };
    ui.heading(&def.title);
    ui.label(egui::RichText::new(format!("{} / {} · node {id}", def.category, def.id)).weak());
    ui.add(egui::Label::new(&def.doc).wrap());
    if let Some(err) = st.node_error(id) {
        ui.colored_label(egui::Color32::from_rgb(255, 110, 110), err.to_owned());
    }
    if !def.role.is_output() && !def.role.is_group_port() {
        let mut muted = node.muted;
        if ui
            .checkbox(&mut muted, "Muted")
            .on_hover_text("A muted node passes its first input of each output's type through (M)")
            .changed()
        {
            let cmd = crate::graph::Command::SetMuted { node: id, muted };
            if let Err(e) = st.apply(cmd) {
                st.report(e);
            }
        }
    }
    super::group_panel::ui(ui, st, id, &def);
    let inside = st.current_group().is_some() && !def.role.is_group_port();
    if !def.params.is_empty() {
        ui.add_space(6.0);
        ui.strong("Parameters");
        if inside {
            ui.label(
                egui::RichText::new("Tick ⇧ to expose a param on the group node.")
                    .small()
                    .weak(),
            );
        }
        for p in &def.params {
            ui.horizontal(|ui| {
                ui.allocate_ui_with_layout(
                    egui::vec2(90.0, 18.0),
                    egui::Layout::left_to_right(egui::Align::Center),
                    |ui| {
                        ui.set_min_width(90.0);
                        ui.add(egui::Label::new(&p.name).truncate())
                            .on_hover_text(&p.doc);
                    },
                );
                let mut value = node
                    .param(&def, &p.name)
                    .map(|v| v.components().to_vec())
                    .unwrap_or_default();
                if param_editor(ui, p, &mut value) {
                    let v = crate::nodes::ParamValue::from_components(&value);
                    if let Err(e) = st.set_param(id, &p.name, v) {
                        st.report(e);
                    }
                }
                let is_default = !node.params.contains_key(&p.name);
                if ui
                    .add_enabled(!is_default, egui::Button::new("↺").small())
                    .on_hover_text(format!("Reset to {}", p.default))
                    .clicked()
                {
                    if let Err(e) = st.reset_param(id, &p.name) {
                        st.report(e);
                    }
                }
                if inside {
                    let was = st.exposed_name(id, &p.name);
                    let mut on = was.is_some();
                    let hint = match &was {
                        Some(name) => format!("Exposed on the group node as '{name}'"),
                        None => "Expose on the group node".into(),
                    };
                    if ui.checkbox(&mut on, "⇧").on_hover_text(hint).changed() {
                        if let Err(e) = st.set_exposed(id, &p.name, on) {
                            st.notify(e);
                        }
                    }
                }
            });
            let range = format!("[{}, {}]", p.min, p.max);
            let doc = if p.doc.is_empty() {
                range
            } else {
                format!("{} {range}", p.doc)
            };
            ui.add(egui::Label::new(egui::RichText::new(doc).small().weak()).wrap());
        }
    }
    if !def.inputs.is_empty() {
        ui.add_space(6.0);
        ui.strong("Inputs");
        let connected = |name: &str| st.graph.edge_into(&PortRef::new(id, name)).is_some();
        for name in def.input_names(connected) {
            let Some(i) = def.input(&name) else {
                continue;
            };
            let to = PortRef::new(id, &name);
            let source = st.graph.edge_into(&to).map(|e| {
                format!(
                    "from {} '{}'.{}",
                    e.from.node,
                    st.graph.title(&st.registry, e.from.node),
                    e.from.port
                )
            });
            let extra = def.variadic && def.input_rank(&name).is_some_and(|r| r >= 2);
            let state = source.unwrap_or_else(|| match &i.default {
                _ if extra => "not connected (left out)".into(),
                Some(d) => format!("default {}", default_text(d)),
                None => "required, not connected".into(),
            });
            ui.horizontal(|ui| {
                dot(ui, port_color(i.ty));
                ui.label(format!("{name} ({})", i.ty)).on_hover_text(&i.doc);
                ui.label(egui::RichText::new(state).weak());
            });
        }
    }
    if !def.outputs.is_empty() && !def.role.is_output() {
        ui.add_space(6.0);
        ui.strong("Outputs");
        for o in &def.outputs {
            ui.horizontal(|ui| {
                dot(ui, port_color(o.ty));
                ui.label(format!("{} ({})", o.name, o.ty));
                let port = PortRef::new(id, &o.name);
                let on = st.preview.as_ref() == Some(&port);
                if ui
                    .selectable_label(on, "Preview")
                    .on_hover_text("Show this output's field as the rock")
                    .clicked()
                {
                    if on {
                        st.set_preview(None);
                    } else {
                        st.set_preview(Some(port));
                    }
                }
            });
        }
    }
}

fn settings_ui(ui: &mut egui::Ui, st: &mut EditorState) {
    ui.strong("Graph settings");
    let mut s: Settings = st.graph.settings.clone();
    egui::Grid::new("settings").num_columns(2).show(ui, |ui| {
        ui.label("Name");
        ui.label(&st.graph.name);
        ui.end_row();
        ui.label("Volume").on_hover_text(
            "Density samples along X, Y, Z (cell corners). X and Z span [-1, 1]; cells are cubes.",
        );
        ui.horizontal(|ui| {
            for d in &mut s.dims {
                ui.add(egui::DragValue::new(d).range(8..=512).speed(1.0));
            }
        });
        ui.end_row();
        ui.label("Quality");
        let current = QUALITY_PRESETS
            .iter()
            .find(|(_, d)| *d == s.dims)
            .map_or("Custom", |(l, _)| *l);
        egui::ComboBox::from_id_salt("quality")
            .selected_text(current)
            .show_ui(ui, |ui| {
                for (label, dims) in QUALITY_PRESETS {
                    ui.selectable_value(&mut s.dims, dims, label);
                }
            });
        ui.end_row();
        ui.label("Seed")
            .on_hover_text("Seeds the random noise volumes (below 2^24).");
        ui.add(egui::DragValue::new(&mut s.seed).range(0..=MAX_SEED));
        ui.end_row();
    });
    if s != st.graph.settings {
        st.set_settings(s);
    }
    swarm_ui(ui, st);
}

/// Dragonfly counts the inspector offers (the file may ask for up to `MAX_DRAGONFLIES`).
const MAX_EDITOR_DRAGONFLIES: u32 = 100_000;

fn swarm_ui(ui: &mut egui::Ui, st: &mut EditorState) {
    let mut sw = st.graph.swarm_or_default();
    let before = sw.clone();
    egui::Grid::new("swarm").num_columns(2).show(ui, |ui| {
        ui.label("Dragonflies")
            .on_hover_text("How many dragonflies fly around the rock; 0 switches the swarm off.");
        ui.add(
            egui::DragValue::new(&mut sw.count)
                .range(0..=MAX_EDITOR_DRAGONFLIES)
                .speed(10.0),
        );
        ui.end_row();
        ui.label("Speed")
            .on_hover_text("Top speed of a dragonfly, world units per second (0, 10].");
        ui.add(
            egui::DragValue::new(&mut sw.speed)
                .range(0.01..=10.0)
                .speed(0.01)
                .max_decimals(3),
        );
        ui.end_row();
        ui.label("Size")
            .on_hover_text("Body length of a dragonfly, world units (0, 0.5].");
        ui.add(
            egui::DragValue::new(&mut sw.size)
                .range(0.005..=0.5)
                .speed(0.001)
                .max_decimals(3),
        );
        ui.end_row();
    });
    if sw != before {
        if let Err(e) = st.set_swarm(sw) {
            st.report(e);
        }
    }
}

fn waterfalls_ui(ui: &mut egui::Ui, st: &mut EditorState) {
    ui.strong("Waterfalls");
    if st.graph.waterfalls.is_empty() {
        ui.label(
            "None yet: use \"Add waterfall\" in the preview (or hold W) and click on the rock.",
        );
        return;
    }
    let mut remove = None;
    let mut changed = None;
    egui::Grid::new("waterfalls").num_columns(2).show(ui, |ui| {
        for (i, w) in st.graph.waterfalls.iter().enumerate() {
            let mut v: Waterfall = *w;
            ui.label(format!("#{i}"));
            ui.horizontal(|ui| {
                ui.spacing_mut().item_spacing.x = 2.0;
                for (c, name) in v.position.iter_mut().zip(["x", "y", "z"]) {
                    ui.add(
                        egui::DragValue::new(c)
                            .range(-10.0..=10.0)
                            .speed(0.005)
                            .max_decimals(3)
                            .prefix(format!("{name}: ")),
                    )
                    .on_hover_text("Where the water is born (world units)");
                }
                if ui
                    .small_button("Delete")
                    .on_hover_text("Delete this waterfall")
                    .clicked()
                {
                    remove = Some(i);
                }
            });
            ui.end_row();
            ui.label("");
            ui.horizontal(|ui| {
                ui.label("rate");
                ui.add(
                    egui::DragValue::new(&mut v.rate)
                        .range(0.0..=MAX_WATERFALL_RATE)
                        .speed(10.0)
                        .max_decimals(0),
                )
                .on_hover_text("New water particles per second");
                ui.label("spread");
                ui.add(
                    egui::DragValue::new(&mut v.spread)
                        .range(0.0..=1.0)
                        .speed(0.002)
                        .max_decimals(3),
                )
                .on_hover_text("Radius of the disc the water is born in (world units)");
            });
            ui.end_row();
            if v != *w {
                changed = Some((i, v));
            }
        }
    });
    if let Some((i, v)) = changed {
        st.set_waterfall(i, v);
    }
    if let Some(i) = remove {
        st.remove_waterfall(i);
    }
}

/// A socket-coloured dot, as on the node.
fn dot(ui: &mut egui::Ui, color: egui::Color32) {
    let (rect, _) = ui.allocate_exact_size(egui::vec2(10.0, 10.0), egui::Sense::hover());
    ui.painter().circle_filled(rect.center(), 4.0, color);
}

/// An unconnected input's value in words.
fn default_text(d: &crate::nodes::InputDefault) -> String {
    use crate::nodes::InputDefault as D;
    match d {
        D::Position => "the position".into(),
        D::Normal => "the surface normal".into(),
        D::Scalar(v) => format!("{v}"),
        D::Vec2(a, b) => format!("({a}, {b})"),
        D::Vec3(a, b, c) | D::Color(a, b, c) => format!("({a}, {b}, {c})"),
    }
}
