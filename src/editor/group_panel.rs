//! The inspector's part for groups: on a group node, open / ungroup / publish; on a group's
//! Group Input or Output node, its ports (rename, type, order, add, remove).

use super::state::{EditorState, PortEdit};
use super::widgets::port_color;
use crate::graph::NodeId;
use crate::nodes::{NodeDef, NodeRole, PortType};
use eframe::egui;

const TYPES: [PortType; 4] = [
    PortType::Scalar,
    PortType::Vec2,
    PortType::Vec3,
    PortType::Color,
];

/// The group part of the inspector for node `id` of type `def`.
pub fn ui(ui: &mut egui::Ui, st: &mut EditorState, id: NodeId, def: &NodeDef) {
    if def.is_subgraph() {
        group_node_ui(ui, st, id, def);
    }
    match def.role {
        NodeRole::GroupInput => ports_ui(ui, st, true),
        NodeRole::GroupOutput => ports_ui(ui, st, false),
        _ => {}
    }
}

fn group_node_ui(ui: &mut egui::Ui, st: &mut EditorState, id: NodeId, def: &NodeDef) {
    let local = st.graph.group(&def.id).is_some();
    let what = if local {
        "A local group: kept in this graph's file.".to_owned()
    } else {
        let user = st
            .config
            .user_nodes_dirs
            .iter()
            .any(|d| !d.as_os_str().is_empty() && def.source.starts_with(d));
        let file = format!("{}/{}.ron", def.category, def.id);
        let place = if user {
            format!("the user's node folder, {file}")
        } else {
            format!("nodes/{file}")
        };
        format!(
            "A library node type defined by a graph ({place}). Changes made inside are saved to the user's node folder and reach every graph that uses it."
        )
    };
    ui.add(egui::Label::new(egui::RichText::new(what).weak()).wrap());
    ui.horizontal(|ui| {
        if ui
            .button("Open")
            .on_hover_text("Edit the nodes inside (Tab; Tab again comes back)")
            .clicked()
        {
            if let Err(e) = st.enter_group(id) {
                st.notify(e);
            }
        }
        if ui
            .button("Ungroup")
            .on_hover_text("Put the nodes inside in its place (Ctrl+Alt+G)")
            .clicked()
        {
            st.selection = vec![id];
            if let Err(e) = st.ungroup_selection() {
                st.notify(e);
            }
        }
        if local
            && ui
                .button("Publish to library")
                .on_hover_text("Write it to the user's node folder as a node type of its own")
                .clicked()
        {
            if let Err(e) = st.publish_group(id) {
                st.notify(e);
            }
        }
    });
    if local {
        let mut title = def.title.clone();
        ui.horizontal(|ui| {
            ui.label("Title");
            let r = ui.text_edit_singleline(&mut title);
            if r.lost_focus() && title.trim() != def.title && !title.trim().is_empty() {
                let mut new = def.clone();
                new.title = title.trim().to_owned();
                let cmd = crate::graph::Command::SetGroup {
                    id: def.id.clone(),
                    def: Some(Box::new(new)),
                };
                if let Err(e) = st.apply(cmd) {
                    st.report(e);
                }
            }
        });
    }
}

fn ports_ui(ui: &mut egui::Ui, st: &mut EditorState, input: bool) {
    let Some(def) = st.current_group().cloned() else {
        return;
    };
    ui.add_space(6.0);
    ui.strong(if input {
        "Group inputs"
    } else {
        "Group outputs"
    });
    let ports: Vec<(String, PortType)> = if input {
        def.inputs.iter().map(|i| (i.name.clone(), i.ty)).collect()
    } else {
        def.outputs.iter().map(|o| (o.name.clone(), o.ty)).collect()
    };
    let mut edit = None;
    for (i, (name, ty)) in ports.iter().enumerate() {
        ui.horizontal(|ui| {
            dot(ui, port_color(*ty));
            // The name being typed lives in egui's memory until Enter or focus leaves.
            let key = ui.id().with(("group-port", input, i, name.as_str()));
            let mut text: String = ui
                .data_mut(|d| d.get_temp(key))
                .unwrap_or_else(|| name.clone());
            let r = ui.add(egui::TextEdit::singleline(&mut text).desired_width(90.0));
            if r.changed() {
                ui.data_mut(|d| d.insert_temp(key, text.clone()));
            }
            if r.lost_focus() {
                ui.data_mut(|d| d.remove::<String>(key));
                if text.trim() != name {
                    edit = Some(PortEdit::Rename(i, text.clone()));
                }
            }
            let mut chosen = *ty;
            egui::ComboBox::from_id_salt(("group-port-type", input, i))
                .selected_text(ty.name())
                .width(70.0)
                .show_ui(ui, |ui| {
                    for t in TYPES {
                        ui.selectable_value(&mut chosen, t, t.name());
                    }
                });
            if chosen != *ty {
                edit = Some(PortEdit::Retype(i, chosen));
            }
            if ui
                .add_enabled(i > 0, egui::Button::new("↑").small())
                .on_hover_text("Move up")
                .clicked()
            {
                edit = Some(PortEdit::MoveUp(i));
            }
            if ui
                .button("✕")
                .on_hover_text("Remove this port (and its wires)")
                .clicked()
            {
                edit = Some(PortEdit::Remove(i));
            }
        });
    }
    ui.horizontal(|ui| {
        ui.menu_button(if input { "+ Add input" } else { "+ Add output" }, |ui| {
            for t in TYPES {
                if ui.button(t.name()).clicked() {
                    edit = Some(PortEdit::Add(t));
                    ui.close();
                }
            }
        });
    });
    if let Some(e) = edit {
        if let Err(e) = st.edit_group_port(input, e) {
            st.notify(e);
        }
    }
}

fn dot(ui: &mut egui::Ui, color: egui::Color32) {
    let (r, _) = ui.allocate_exact_size(egui::vec2(10.0, 10.0), egui::Sense::hover());
    ui.painter().circle_filled(r.center(), 4.0, color);
}
