//! The editor, driven through its real state and UI with egui_kittest: the node finder,
//! connecting sockets (and refusing wrong ones), param edits that only touch the parameter
//! buffer, undo/redo, files, broken node code, hot reload, autosave and the quit prompt,
//! waterfalls and the swarm, and the preview's live scene without a window. One test binary;
//! this file holds the shared helpers, each module an area of the editor.

#[path = "../common/mod.rs"]
mod common;

mod clipboard;
mod edits;
mod file_dialog;
mod files;
mod graph_view;
mod groups;
mod libraries;
mod live_scene;
mod node_habits;
mod preview;
mod start_page;
mod thumbnails;
mod waterfalls;

use cascades::editor::{EditorApp, EditorConfig, EditorState};
use cascades::graph::{self, Graph, NodeId, PortRef};
use cascades::nodes::ParamValue;
use common::*;
use eframe::egui;
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use std::path::{Path, PathBuf};

/// Sphere -> Density Output, plus an unconnected Box below the sphere.
fn small_graph() -> Graph {
    let mut g = Graph::new("small");
    let s = g.add("sphere");
    let b = g.add("box");
    let o = g.add("density_output");
    g.nodes.get_mut(&s).unwrap().pos = Some([40.0, 40.0]);
    g.nodes.get_mut(&b).unwrap().pos = Some([40.0, 330.0]);
    g.nodes.get_mut(&o).unwrap().pos = Some([420.0, 120.0]);
    g.connect(PortRef::new(s, "d"), PortRef::new(o, "density"));
    g
}

/// The small graph with a material: a Colour node (returned) as its albedo.
fn small_graph_coloured() -> (Graph, NodeId) {
    let mut g = small_graph();
    let colour = g.add("color");
    let material = g.add("material_output");
    g.connect(
        PortRef::new(colour, "color_out"),
        PortRef::new(material, "albedo"),
    );
    (g, colour)
}

const SPHERE: NodeId = NodeId(0);

const BOX: NodeId = NodeId(1);

const OUTPUT: NodeId = NodeId(2);

/// A config whose state folder is private to the test and whose libraries are the source
/// tree's (or `nodes_dir` when given).
fn config(name: &str, nodes_dir: Option<PathBuf>) -> EditorConfig {
    EditorConfig {
        state_dir: temp_dir(&format!("state-{name}")),
        nodes_dir: nodes_dir.unwrap_or_else(|| root().join("nodes")),
        shaders_dir: root().join("shaders"),
        user_nodes_dirs: Vec::new(),
    }
}

fn state_with(name: &str, g: Graph) -> EditorState {
    let mut st = EditorState::new(registry(), shaders(), config(name, None));
    st.set_document(g, None);
    assert!(st.compile_error.is_none(), "{:?}", st.compile_error);
    st
}

fn harness(st: EditorState) -> Harness<'static, EditorApp> {
    let app = EditorApp::new(st, None);
    let mut h = Harness::builder()
        .with_size(egui::vec2(1400.0, 800.0))
        .build_ui_state(|ui, app: &mut EditorApp| app.ui(ui), app);
    h.run();
    h
}

/// The screen rectangles of the labels `text` inside the node `id` of the graph view.
fn labels_in_node(h: &Harness<'_, EditorApp>, id: NodeId, text: &str) -> Vec<egui::Rect> {
    let app = h.state();
    let pos = app.state.graph.nodes[&id].pos.unwrap();
    let top_left = app.view.screen_pos(pos);
    let zoom = app.view.zoom();
    let area = egui::Rect::from_min_size(top_left, egui::vec2(260.0, 260.0) * zoom);
    let found: Vec<egui::Rect> = h
        .query_all_by_label(text)
        .map(|n| n.rect())
        .filter(|r| area.contains(r.center()))
        .collect();
    assert!(
        !found.is_empty(),
        "no label '{text}' in node {id} (area {area:?})"
    );
    found
}

/// The first label `text` inside the node `id`.
fn label_in_node(h: &Harness<'_, EditorApp>, id: NodeId, text: &str) -> egui::Rect {
    labels_in_node(h, id, text)[0]
}

/// Where the widget draws the socket of an output (right of its label, which is the rightmost
/// label of that name) or an input (left of the leftmost label).
fn socket(h: &Harness<'_, EditorApp>, id: NodeId, port: &str, output: bool) -> egui::Pos2 {
    let labels = labels_in_node(h, id, port);
    let margin = 15.0 * h.state().view.zoom();
    if output {
        let r = labels
            .iter()
            .max_by(|a, b| a.right().total_cmp(&b.right()))
            .unwrap();
        egui::pos2(r.right() + margin, r.center().y)
    } else {
        let r = labels
            .iter()
            .min_by(|a, b| a.left().total_cmp(&b.left()))
            .unwrap();
        egui::pos2(r.left() - margin, r.center().y)
    }
}

/// A primary click at `at`: hover, press, release, a frame after each.
fn click(h: &mut Harness<'_, EditorApp>, at: egui::Pos2) {
    h.hover_at(at);
    h.step();
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
        h.step();
    }
}

/// Presses the primary button at `a` and moves to `b` the way a hand does, staying over `b`
/// for `frames_at_b` frames with the button still down.
fn press_and_move(
    h: &mut Harness<'_, EditorApp>,
    a: egui::Pos2,
    b: egui::Pos2,
    frames_at_b: usize,
) {
    h.hover_at(a);
    h.step();
    h.drag_at(a);
    h.step();
    h.hover_at(a + egui::vec2(8.0, 0.0));
    h.step();
    h.hover_at(a.lerp(b, 0.5));
    h.step();
    for _ in 0..frames_at_b {
        h.hover_at(b);
        h.step();
    }
}

/// Releases the primary button at `at` and lets the app settle.
fn release(h: &mut Harness<'_, EditorApp>, at: egui::Pos2) {
    h.event(egui::Event::PointerButton {
        pos: at,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers: egui::Modifiers::NONE,
    });
    h.step();
    h.remove_cursor();
    h.run();
}

/// Drags the primary button from `a` to `b` the way a hand does: press, move, move, release.
fn drag(h: &mut Harness<'_, EditorApp>, a: egui::Pos2, b: egui::Pos2) {
    press_and_move(h, a, b, 1);
    release(h, b);
}

/// A harness whose renderer and editor preview share one wgpu device on the software adapter
/// (lavapipe), as the window's do. Fails, not skips, without an adapter.
fn gpu_harness(st: EditorState, size: egui::Vec2) -> Harness<'static, EditorApp> {
    let setup = cascades::editor::with_scene_device(egui_kittest::wgpu::default_wgpu_setup());
    let render_state = egui_kittest::wgpu::create_render_state(
        setup,
        eframe::egui_wgpu::RendererOptions::PREDICTABLE,
    );
    let mut app = EditorApp::new(st, Some(render_state.clone()));
    assert!(
        app.preview.unavailable.is_none(),
        "{:?}",
        app.preview.unavailable
    );
    // Still pictures: a playing preview asks for frames forever (tests step it by hand).
    app.preview.playing = false;
    let mut h = Harness::builder()
        .with_size(size)
        .renderer(egui_kittest::wgpu::WgpuTestRenderer::from_render_state(
            render_state,
        ))
        .build_ui_state(|ui, app: &mut EditorApp| app.ui(ui), app);
    h.run();
    h
}

/// Steps until the preview's rebuild is done: new pipelines built on their thread after a
/// recompile, and a rebuild in a few frames on a software adapter.
fn settle(h: &mut Harness<'_, EditorApp>) {
    let start = std::time::Instant::now();
    while h.state().preview.busy() {
        assert!(
            start.elapsed().as_secs() < 300,
            "the preview never finished its rebuild"
        );
        h.step();
    }
}
