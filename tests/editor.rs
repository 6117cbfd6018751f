//! The editor, driven through its real state and UI with egui_kittest: the node finder,
//! connecting sockets (and refusing wrong ones), param edits that only touch the parameter
//! buffer, undo/redo, files, broken node code, hot reload, autosave and the quit prompt, waterfalls and the swarm.

mod common;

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

/// Drags the primary button from `a` to `b` the way a hand does: press, move, move, release.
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

fn drag(h: &mut Harness<'_, EditorApp>, a: egui::Pos2, b: egui::Pos2) {
    h.hover_at(a);
    h.step();
    h.drag_at(a);
    h.step();
    h.hover_at(a + egui::vec2(8.0, 0.0));
    h.step();
    h.hover_at(a.lerp(b, 0.5));
    h.step();
    h.hover_at(b);
    h.step();
    h.event(egui::Event::PointerButton {
        pos: b,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers: egui::Modifiers::NONE,
    });
    h.step();
    h.remove_cursor();
    h.run();
}

#[test]
fn node_finder_adds_a_node() {
    let mut h = harness(state_with("finder", small_graph()));
    let before = h.state().state.graph.nodes.len();
    // Right-click an empty part of the graph view.
    let spot = h.state().view.rect().center() + egui::vec2(150.0, 200.0);
    h.hover_at(spot);
    h.step();
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos: spot,
            button: egui::PointerButton::Secondary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
        h.step();
    }
    h.run();
    assert!(
        h.state().view.finder_open(),
        "right-click opens the node finder"
    );
    // Its categories are the folders of nodes/.
    for cat in ["basis", "noise", "warp", "math", "shading"] {
        h.get_by_label(cat);
    }
    h.get_by_role(egui::accesskit::Role::TextInput)
        .type_text("Torus");
    h.run();
    h.get_by_label("Torus").click();
    h.run();
    let st = &h.state().state;
    assert_eq!(st.graph.nodes.len(), before + 1);
    let torus = st
        .graph
        .nodes
        .values()
        .find(|n| n.kind == "torus")
        .expect("a torus");
    assert!(torus.pos.is_some(), "placed where the finder was opened");
    assert_eq!(st.selection, vec![torus.id]);
    assert!(!h.state().view.finder_open());
}

#[test]
fn dragging_between_sockets_connects_and_recompiles() {
    let mut h = harness(state_with("connect", small_graph()));
    let rev = h.state().state.compiled_revision;
    assert!(!h
        .state()
        .state
        .compiled
        .as_ref()
        .unwrap()
        .code
        .contains("node_box"));
    let from = socket(&h, BOX, "d", true);
    let to = socket(&h, OUTPUT, "density", false);
    drag(&mut h, from, to);
    let st = &h.state().state;
    let edge = st
        .graph
        .edge_into(&PortRef::new(OUTPUT, "density"))
        .expect("density is connected");
    assert_eq!(
        edge.from,
        PortRef::new(BOX, "d"),
        "the box now feeds the output"
    );
    assert!(st.compiled_revision > rev, "a new connection recompiles");
    let code = &st.compiled.as_ref().unwrap().code;
    assert!(
        code.contains("node_box") && !code.contains("node_sphere"),
        "{code}"
    );
    assert_eq!(st.undo_len(), 1);
}

#[test]
fn a_type_mismatch_is_refused_with_a_reason() {
    let mut g = small_graph();
    let t = g.add("transform");
    g.nodes.get_mut(&t).unwrap().pos = Some([420.0, 420.0]);
    let mut h = harness(state_with("mismatch", g.clone()));
    // Transform.p is a vec3; the Density Output wants a scalar.
    let from = socket(&h, t, "p", true);
    let to = socket(&h, OUTPUT, "density", false);
    drag(&mut h, from, to);
    let st = &h.state().state;
    assert_eq!(st.graph.edges, g.edges, "nothing was connected");
    let notice = st.current_notice().expect("a reason is shown");
    assert!(
        notice.contains("types differ") && notice.contains("vec3"),
        "{notice}"
    );
    assert_eq!(st.undo_len(), 0);
    // The reason is on screen.
    assert!(h.query_all_by_label_contains("the types differ").count() >= 1);
    // The model refuses it directly too.
    let mut st = state_with("mismatch2", g);
    let err = st
        .connect(PortRef::new(t, "p"), PortRef::new(OUTPUT, "density"))
        .unwrap_err();
    assert!(err.contains("vec3") && err.contains("scalar"), "{err}");
}

#[test]
fn a_param_edit_writes_the_buffer_not_the_wgsl() {
    let mut h = harness(state_with("param", small_graph()));
    let (wgsl, layout_slot, rev) = {
        let st = &h.state().state;
        let c = st.compiled.as_ref().unwrap();
        (
            c.library.clone(),
            c.layout.slot_of(SPHERE, "radius").unwrap(),
            st.compiled_revision,
        )
    };
    assert_eq!(h.state().state.params[layout_slot as usize][0], 0.8);
    // Drag the sphere's inline radius value to the right.
    let label = label_in_node(&h, SPHERE, "radius");
    let value = h
        .query_all(egui_kittest::kittest::by().role(egui::accesskit::Role::SpinButton))
        .map(|n| n.rect())
        .find(|r| (r.center().y - label.center().y).abs() < 4.0 && r.left() > label.left())
        .expect("the radius drag value sits beside its label");
    drag(
        &mut h,
        value.center(),
        value.center() + egui::vec2(60.0, 0.0),
    );
    let st = &h.state().state;
    let radius = st.params[layout_slot as usize][0];
    assert!(radius > 0.8, "the buffer slot changed: {radius}");
    assert_eq!(
        st.graph.nodes[&SPHERE].params.get("radius"),
        Some(&ParamValue::Scalar(radius))
    );
    assert_eq!(st.compiled_revision, rev, "no recompile");
    assert_eq!(
        st.compiled.as_ref().unwrap().library,
        wgsl,
        "WGSL unchanged"
    );
    assert_eq!(st.undo_len(), 1, "one drag is one undo step");
}

#[test]
fn undo_and_redo_every_kind_of_edit() {
    let mut h = harness(state_with("undo", small_graph()));
    let original = h.state().state.graph.clone();
    {
        let st = &mut h.state_mut().state;
        let t = st.add_node("torus", [600.0, 400.0]).unwrap();
        st.connect(PortRef::new(t, "d"), PortRef::new(OUTPUT, "density"))
            .unwrap();
        st.set_param(t, "major", ParamValue::Scalar(1.2)).unwrap();
        st.end_gesture();
        st.move_nodes(&[(SPHERE, [10.0, 10.0])]).unwrap();
        st.remove_nodes(&[BOX]).unwrap();
        assert_eq!(st.undo_len(), 5);
    }
    h.run();
    let edited = h.state().state.graph.clone();
    for _ in 0..5 {
        h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
        h.run();
    }
    let st = &h.state().state;
    assert_eq!(st.graph.nodes, original.nodes);
    assert_eq!(st.graph.edges, original.edges);
    assert!(st.compiled.as_ref().unwrap().code.contains("node_sphere"));
    assert!(!st.compiled.as_ref().unwrap().code.contains("node_torus"));
    for i in 0..5 {
        let key = if i % 2 == 0 {
            egui::Key::Y
        } else {
            egui::Key::Z
        };
        let mods = if key == egui::Key::Z {
            egui::Modifiers::COMMAND | egui::Modifiers::SHIFT
        } else {
            egui::Modifiers::COMMAND
        };
        h.key_press_modifiers(mods, key);
        h.run();
    }
    let st = &h.state().state;
    assert_eq!(st.graph.nodes, edited.nodes);
    assert_eq!(st.graph.edges, edited.edges);
    assert!(st.compiled.as_ref().unwrap().code.contains("node_torus"));
    assert_eq!(st.redo_len(), 0);
}

#[test]
fn save_and_load_round_trip() {
    let dir = temp_dir("editor-save");
    let path = dir.join("roundtrip.ron");
    let mut h = harness(state_with("save", small_graph()));
    {
        let st = &mut h.state_mut().state;
        st.set_param(SPHERE, "center", ParamValue::Vector(vec![0.1, 0.2, 0.3]))
            .unwrap();
        st.save_as(&path).unwrap();
        assert!(!st.dirty);
        st.set_param(SPHERE, "radius", ParamValue::Scalar(0.5))
            .unwrap();
        assert!(st.dirty);
    }
    // Ctrl+S writes to the same file.
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::S);
    h.run();
    assert!(!h.state().state.dirty);
    assert!(
        h.state().title().ends_with("roundtrip.ron"),
        "{}",
        h.state().title()
    );
    let saved = h.state().state.graph.clone();
    let mut other = state_with("save2", small_graph());
    other.open(&path).unwrap();
    assert_eq!(other.graph.nodes, saved.nodes);
    assert_eq!(other.graph.edges, saved.edges);
    assert_eq!(other.graph.settings, saved.settings);
    assert_eq!(other.path.as_deref(), Some(path.as_path()));
    assert_eq!(
        other.recent.paths.first(),
        Some(&std::fs::canonicalize(&path).unwrap())
    );
}

#[test]
fn a_malformed_file_shows_its_error_and_keeps_the_graph() {
    let dir = temp_dir("editor-malformed");
    let bad = dir.join("bad.ron");
    std::fs::write(
        &bad,
        "(\n    version: 2,\n    nodes: [(id: 0, type: )],\n)\n",
    )
    .unwrap();
    let mut st = state_with("malformed", small_graph());
    st.set_param(SPHERE, "radius", ParamValue::Scalar(0.3))
        .unwrap();
    let before = st.graph.clone();
    let err = st.open(&bad).unwrap_err();
    assert!(err.contains("bad.ron:3:"), "file:line:col in {err}");
    assert_eq!(st.graph, before);
    assert!(st.dirty, "the unsaved edit is still there");
    assert_eq!(st.last_error.as_deref(), Some(err.as_str()));
}

/// A copy of `nodes/` to break files in.
fn nodes_copy(name: &str) -> PathBuf {
    let dst = temp_dir(&format!("editor-nodes-{name}"));
    copy_dir(&root().join("nodes"), &dst);
    dst
}

fn copy_dir(src: &Path, dst: &Path) {
    std::fs::create_dir_all(dst).unwrap();
    for e in std::fs::read_dir(src).unwrap() {
        let p = e.unwrap().path();
        let to = dst.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_dir(&p, &to);
        } else {
            std::fs::copy(&p, &to).unwrap();
        }
    }
}

#[test]
fn a_node_with_broken_wgsl_is_marked_and_the_last_good_graph_stays() {
    let nodes = nodes_copy("broken");
    let mut st = EditorState::new(registry(), shaders(), config("broken", Some(nodes.clone())));
    st.set_document(small_graph(), None);
    let good = st.compiled.as_ref().unwrap().library.clone();
    // A new node type whose body does not compile.
    std::fs::write(
        nodes.join("math/wobble.ron"),
        r#"(
    id: "wobble", title: "Wobble", category: "math", doc: "Broken on purpose.",
    inputs: [(name: "a", ty: Scalar, default: Some(Scalar(0.0)))],
    outputs: [(name: "out_value", ty: Scalar)],
    body: "return a +* 2.0;",
)"#,
    )
    .unwrap();
    st.reload_library();
    assert!(st.library_error.is_none(), "{:?}", st.library_error);
    let w = st.add_node("wobble", [250.0, 40.0]).unwrap();
    st.connect(PortRef::new(SPHERE, "d"), PortRef::new(w, "a"))
        .unwrap();
    st.connect(
        PortRef::new(w, "out_value"),
        PortRef::new(OUTPUT, "density"),
    )
    .unwrap();
    let err = st.compile_error.clone().expect("the compile fails");
    assert_eq!(
        err.node,
        Some(w),
        "the error is on the broken node: {err:?}"
    );
    assert!(st.node_error(w).is_some());
    assert_eq!(
        st.compiled.as_ref().unwrap().library,
        good,
        "the last good compiled graph stays in use"
    );
    // The node is drawn with its error.
    let mut h = harness(st);
    let first_words: String = err.message.chars().take(20).collect();
    assert!(
        h.query_all_by_label_contains(&first_words).count() >= 2,
        "the error is on the node and in the status bar"
    );
    assert_eq!(
        h.state().state.compile_error.as_ref().unwrap().node,
        Some(w)
    );
    // Undo the connection: the graph compiles again.
    h.state_mut().state.undo();
    assert!(h.state().state.compile_error.is_none());
}

#[test]
fn hot_reload_keeps_the_last_good_library_on_a_broken_file() {
    let nodes = nodes_copy("hot");
    let mut st = EditorState::new(registry(), shaders(), config("hot", Some(nodes.clone())));
    st.set_document(small_graph(), None);
    let types = st.registry.len();
    let file = nodes.join("basis/sphere.ron");
    let text = std::fs::read_to_string(&file).unwrap();
    // A good edit: the new title shows up.
    std::fs::write(&file, text.replace("title: \"Sphere\"", "title: \"Ball\"")).unwrap();
    st.reload_library();
    assert_eq!(st.registry.get("sphere").unwrap().title, "Ball");
    // A broken edit: the error is shown and the library in use stays.
    std::fs::write(&file, "(id: \"sphere\", title: ").unwrap();
    st.reload_library();
    let err = st.library_error.clone().expect("an error");
    assert!(err.contains("sphere.ron:1:"), "{err}");
    assert_eq!(st.registry.len(), types);
    assert_eq!(st.registry.get("sphere").unwrap().title, "Ball");
    assert!(st.compiled.is_some() && st.compile_error.is_none());
    // And the watcher notices changes by itself.
    let seen = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = seen.clone();
    let mut hot = cascades::editor::HotReload::new(&[nodes.as_path()], move || {
        flag.store(true, std::sync::atomic::Ordering::SeqCst)
    })
    .unwrap();
    std::fs::write(&file, &text).unwrap();
    let start = std::time::Instant::now();
    let mut due = false;
    while start.elapsed() < std::time::Duration::from_secs(5) && !due {
        std::thread::sleep(std::time::Duration::from_millis(50));
        due = hot.poll().0;
    }
    assert!(
        due && seen.load(std::sync::atomic::Ordering::SeqCst),
        "the watcher saw the edit"
    );
}

#[test]
fn autosave_offers_a_restore_after_a_crash() {
    let cfg = config("autosave", None);
    let mut st = EditorState::new(registry(), shaders(), cfg.clone());
    st.set_document(small_graph(), Some(PathBuf::from("/tmp/not-saved-yet.ron")));
    st.set_param(SPHERE, "radius", ParamValue::Scalar(0.42))
        .unwrap();
    st.autosave();
    assert!(st.recovery.exists());
    let edited = st.graph.clone();
    drop(st); // the "crash": no save, no clean exit

    let next = EditorState::new(registry(), shaders(), cfg.clone());
    let mut h = harness(next);
    assert!(h.state().offers_restore());
    h.get_by_label("Restore").click();
    h.run();
    let st = &h.state().state;
    assert_eq!(st.graph.nodes, edited.nodes);
    assert!(st.dirty, "restored work is still unsaved");
    assert_eq!(
        st.path.as_deref(),
        Some(Path::new("/tmp/not-saved-yet.ron"))
    );
    // Saving removes the recovery file.
    let dir = temp_dir("editor-autosave-out");
    h.state_mut().state.save_as(&dir.join("g.ron")).unwrap();
    assert!(!h.state().state.recovery.exists());
}

#[test]
fn quitting_with_unsaved_changes_asks_first() {
    let mut h = harness(state_with("quit", small_graph()));
    h.state_mut()
        .state
        .set_param(SPHERE, "radius", ParamValue::Scalar(0.2))
        .unwrap();
    h.run();
    assert!(h.state().title().ends_with('*'), "{}", h.state().title());
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Q);
    h.run();
    assert!(h.state().asks_unsaved());
    h.get_by_label("Cancel").click();
    h.run();
    assert!(!h.state().asks_unsaved());
    assert!(h.state().state.dirty);
}

#[test]
fn previewing_a_node_compiles_its_field_as_the_density() {
    let mut st = state_with("preview", small_graph());
    st.set_preview(Some(PortRef::new(BOX, "d")));
    let c = st.compiled.as_ref().unwrap();
    assert!(c.code.contains("node_box") && !c.code.contains("node_sphere"));
    st.set_preview(None);
    assert!(st.compiled.as_ref().unwrap().code.contains("node_sphere"));
}

#[test]
fn shader_export_writes_every_target() {
    let dir = temp_dir("editor-export");
    let mut st = state_with("export", small_graph());
    st.save_as(&dir.join("small.ron")).unwrap();
    let out = dir.join("out");
    let files = st
        .export_shaders(&cascades::compile::export::Target::ALL, &out)
        .unwrap();
    for ext in [
        "density.wgsl",
        "density.spv",
        "material.frag",
        "density.hlsl",
        "lib.wgsl",
    ] {
        assert!(
            files.iter().any(|f| f.to_string_lossy().ends_with(ext)),
            "{ext} in {files:?}"
        );
    }
    let _ = graph::load(&dir.join("small.ron")).unwrap();
}

#[test]
fn arrange_lays_out_by_depth_in_one_undo_step() {
    let mut st = state_with("arrange", small_graph());
    let before = st.graph.clone();
    st.arrange().unwrap();
    let x = |st: &EditorState, id: NodeId| st.graph.nodes[&id].pos.unwrap()[0];
    assert!(x(&st, SPHERE) < x(&st, OUTPUT), "sources left of outputs");
    assert_eq!(st.undo_len(), 1);
    st.undo();
    assert_eq!(st.graph.nodes, before.nodes);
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

/// Steps until the preview's rebuild is done (a few frames on a software adapter).
fn settle(h: &mut Harness<'_, EditorApp>) {
    for _ in 0..100 {
        if !h.state().preview.busy() {
            return;
        }
        h.step();
    }
    panic!("the preview never finished its rebuild");
}

#[test]
fn snapshot_of_the_editor_on_the_default_graph() {
    let mut st = EditorState::new(registry(), shaders(), config("snapshot", None));
    st.open(&root().join("graphs/cascades.ron")).unwrap();
    st.selection = vec![NodeId(7)];
    let mut app_state = Some(st);
    let mut h = gpu_harness(app_state.take().unwrap(), egui::vec2(1024.0, 600.0));
    h.state_mut().view.request_frame_all();
    h.run();
    let stats = h.state().preview.stats.clone();
    assert!(
        stats.triangles > 1000,
        "the preview shows the rock: {stats:?}"
    );
    // The status bar's timings differ run to run (and move what follows them).
    let status = h.get_by_label_contains("27 nodes").rect();
    h.mask(egui::Rect::from_x_y_ranges(
        0.0..=1024.0,
        status.top() - 4.0..=600.0,
    ));
    h.snapshot("editor_default_graph");
}

#[test]
fn a_param_edit_reruns_the_stages_in_the_same_frame_without_new_pipelines() {
    let mut h = gpu_harness(
        state_with("gpu-param", small_graph()),
        egui::vec2(1000.0, 600.0),
    );
    let before = h.state().preview.stats.clone();
    assert!(before.triangles > 0, "{before:?}");
    h.state_mut()
        .state
        .set_param(SPHERE, "radius", ParamValue::Scalar(0.3))
        .unwrap();
    // The next frame writes the buffer, runs the stages and redraws the picture; a software
    // adapter spreads the stages over a few frames so the window keeps answering.
    h.step();
    if h.state().preview.progressive() {
        assert!(h.state().preview.busy(), "the rebuild has started");
        settle(&mut h);
    } else {
        assert!(
            h.state().preview.stats.renders > before.renders,
            "redrawn in the same frame"
        );
    }
    assert!(h.state().preview.stats.renders > before.renders);
    assert!(!h.state().preview.busy());
    let after = h.state().preview.stats.clone();
    assert_eq!(after.rebuilds, before.rebuilds + 1);
    assert_eq!(
        after.pipeline_builds, before.pipeline_builds,
        "no new pipelines"
    );
    assert!(
        after.triangles < before.triangles,
        "a smaller sphere has fewer triangles: {} -> {}",
        before.triangles,
        after.triangles
    );
    // A topology edit makes new pipelines, also within the frame.
    h.state_mut()
        .state
        .connect(PortRef::new(BOX, "d"), PortRef::new(OUTPUT, "density"))
        .unwrap();
    h.step();
    assert_eq!(
        h.state().preview.stats.pipeline_builds,
        after.pipeline_builds + 1
    );
    settle(&mut h);
    let topo = h.state().preview.stats.clone();
    assert_eq!(topo.rebuilds, after.rebuilds + 1);
}

#[test]
fn box_select_then_drag_moves_the_selection_as_one_step() {
    let mut h = harness(state_with("boxselect", small_graph()));
    // Drag a box over the sphere and the box (both at x = 40), starting on empty canvas.
    let a = h.state().view.screen_pos([20.0, 20.0]);
    let b = h.state().view.screen_pos([120.0, 360.0]);
    drag(&mut h, a, b);
    let mut sel = h.state().state.selection.clone();
    sel.sort();
    assert_eq!(sel, vec![SPHERE, BOX], "box select picks both nodes");
    // Drag the sphere by its title: both move by the same amount.
    let before: Vec<[f32; 2]> = [SPHERE, BOX]
        .iter()
        .map(|id| h.state().state.graph.nodes[id].pos.unwrap())
        .collect();
    let title = label_in_node(&h, SPHERE, "Sphere");
    drag(
        &mut h,
        title.center(),
        title.center() + egui::vec2(100.0, 50.0),
    );
    let st = &h.state().state;
    for (id, old) in [SPHERE, BOX].iter().zip(&before) {
        let new = st.graph.nodes[id].pos.unwrap();
        assert!(
            (new[0] - old[0] - 100.0).abs() < 2.0 && (new[1] - old[1] - 50.0).abs() < 2.0,
            "node {id} moved from {old:?} to {new:?}"
        );
    }
    assert_eq!(st.graph.nodes[&OUTPUT].pos, Some([420.0, 120.0]));
    assert_eq!(st.undo_len(), 1, "a multi-move is one undo step");
}

#[test]
fn delete_key_removes_the_selection_and_f_frames_all() {
    let mut g = small_graph();
    // A node far away, outside the view until framed.
    let far = g.add("torus");
    g.nodes.get_mut(&far).unwrap().pos = Some([3000.0, 2500.0]);
    let mut h = harness(state_with("delete", g));
    let view = h.state().view.rect();
    assert!(!view.contains(h.state().view.screen_pos([3000.0, 2500.0])));
    h.hover_at(view.center());
    h.key_press(egui::Key::F);
    h.run();
    let app = h.state();
    for id in [SPHERE, BOX, OUTPUT, far] {
        let p = app.view.screen_pos(app.state.graph.nodes[&id].pos.unwrap());
        assert!(
            view.contains(p),
            "node {id} at {p:?} is in view {view:?} after F"
        );
    }
    // Select the box by clicking its title, then press Delete.
    let title = label_in_node(&h, BOX, "Box").center();
    click(&mut h, title);
    h.run();
    assert_eq!(h.state().state.selection, vec![BOX]);
    h.key_press(egui::Key::Delete);
    h.run();
    let st = &h.state().state;
    assert!(!st.graph.nodes.contains_key(&BOX));
    assert!(st.selection.is_empty());
    assert_eq!(st.undo_len(), 1);
}

#[test]
fn export_menu_writes_mesh_volume_and_screenshot() {
    use cascades::editor::preview::GpuExport;
    let dir = temp_dir("editor-gpu-export");
    let mut h = gpu_harness(
        state_with("gpu-export", small_graph()),
        egui::vec2(800.0, 500.0),
    );
    {
        let app = h.state_mut();
        app.state.graph.settings.dims = [32, 32, 32];
        assert!(app.preview.can_export());
        let shot = dir.join("shot.png");
        app.preview
            .export(&mut app.state, GpuExport::Screenshot, shot.clone());
        assert!(shot.is_file(), "{:?}", app.state.last_error);
        app.preview
            .export(&mut app.state, GpuExport::Mesh, dir.join("rock.obj"));
        assert!(
            app.preview.progress().is_some(),
            "the mesh is made on a thread"
        );
    }
    let start = std::time::Instant::now();
    while h.state().preview.progress().is_some() {
        assert!(start.elapsed().as_secs() < 60, "the export finishes");
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.step();
    }
    assert!(
        h.state().state.last_error.is_none(),
        "{:?}",
        h.state().state.last_error
    );
    let obj = std::fs::read_to_string(dir.join("rock.obj")).unwrap();
    assert!(obj.lines().filter(|l| l.starts_with("f ")).count() > 100);
    {
        let app = h.state_mut();
        app.preview
            .export(&mut app.state, GpuExport::Volume, dir.join("rock.npy"));
    }
    while h.state().preview.progress().is_some() {
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.step();
    }
    let npy = std::fs::metadata(dir.join("rock.npy")).unwrap().len();
    assert!(npy >= 32 * 32 * 32 * 4, "{npy} bytes");
    // A wrong extension is refused with a message, and nothing is written.
    {
        let app = h.state_mut();
        app.preview
            .export(&mut app.state, GpuExport::Mesh, dir.join("rock.txt"));
    }
    while h.state().preview.progress().is_some() {
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.step();
    }
    assert!(h
        .state()
        .state
        .last_error
        .as_deref()
        .unwrap_or("")
        .contains(".glb"));
    assert!(!dir.join("rock.txt").exists());
}

#[test]
fn a_dropped_ron_file_opens_and_a_broken_one_keeps_the_graph() {
    let dir = temp_dir("editor-drop");
    let good = dir.join("dropped.ron");
    let mut g = small_graph();
    g.name = "Dropped".into();
    graph::save(&g, &good).unwrap();
    let bad = dir.join("broken.ron");
    std::fs::write(&bad, "(version: 2, nodes: [").unwrap();
    let mut h = harness(state_with("drop", small_graph()));
    let drop_file = |h: &mut Harness<'_, EditorApp>, p: &Path| {
        h.input_mut().dropped_files.push(egui::DroppedFile {
            path: Some(p.to_owned()),
            ..Default::default()
        });
        h.run();
    };
    drop_file(&mut h, &good);
    assert_eq!(h.state().state.graph.name, "Dropped");
    assert_eq!(h.state().state.path.as_deref(), Some(good.as_path()));
    assert!(h.state().title().ends_with("dropped.ron"));
    drop_file(&mut h, &bad);
    assert_eq!(
        h.state().state.graph.name,
        "Dropped",
        "the current graph stays"
    );
    let err = h.state().state.last_error.clone().unwrap();
    assert!(err.contains("broken.ron:1:"), "{err}");
    assert!(
        h.query_all_by_label_contains("broken.ron:1:").count() >= 1,
        "shown"
    );
}

#[test]
fn the_running_app_reloads_an_edited_node_file() {
    let nodes = nodes_copy("app-hot");
    let mut st = EditorState::new(
        registry(),
        shaders(),
        config("app-hot", Some(nodes.clone())),
    );
    st.set_document(small_graph(), None);
    let mut h = harness(st);
    let ctx = h.ctx.clone();
    h.state_mut().watch_libraries(&ctx);
    let file = nodes.join("basis/box.ron");
    let text = std::fs::read_to_string(&file).unwrap();
    std::fs::write(&file, text.replace("title: \"Box\"", "title: \"Crate\"")).unwrap();
    let start = std::time::Instant::now();
    while h.state().state.registry.get("box").unwrap().title != "Crate" {
        assert!(start.elapsed().as_secs() < 10, "the edit was picked up");
        std::thread::sleep(std::time::Duration::from_millis(50));
        h.step();
    }
    h.run();
    // The node in the graph view shows the new title.
    h.get_by_label("Crate");
}

/// A sphere of radius 0.5 at the origin sampled on 32^3 texels over [-1, 1]^3 (rock inside).
fn sphere_volume() -> cascades::volume::Volume {
    let n = 32u32;
    let voxel = 2.0 / (n - 1) as f32;
    let mut data = Vec::new();
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let p = glam::Vec3::new(x as f32, y as f32, z as f32) * voxel - 1.0;
                data.push(0.5 - p.length());
            }
        }
    }
    cascades::volume::Volume {
        dims: [n; 3],
        origin: [-1.0; 3],
        voxel_size: voxel,
        data,
    }
}

#[test]
fn a_waterfall_added_along_a_ray_is_saved_and_undone() {
    let mut st = state_with("waterfall-ray", small_graph());
    let vol = sphere_volume();
    // A ray that misses the rock adds nothing.
    let missed = st.add_waterfall_at_ray(&vol, glam::vec3(0.9, 3.0, 0.9), glam::Vec3::NEG_Y);
    assert_eq!(missed, None);
    assert!(st.graph.waterfalls.is_empty());
    assert!(!st.dirty);
    // Straight down onto the top of the sphere: the source sits in air just above it.
    let i = st
        .add_waterfall_at_ray(&vol, glam::vec3(0.0, 3.0, 0.0), glam::Vec3::NEG_Y)
        .expect("the ray meets the rock");
    assert_eq!(i, 0);
    assert_eq!(st.graph.waterfalls.len(), 1);
    let w = st.graph.waterfalls[0];
    assert!(
        w.position[1] > 0.5 && w.position[1] < 0.8,
        "{:?}",
        w.position
    );
    assert!(cascades::volume::sample_density(&vol, w.position.into()) < 0.0);
    assert!(st.dirty);
    assert_eq!(st.undo_len(), 1);
    // A drag of the rate is one undo step; it is clamped to the file's range.
    let mut edited = w;
    for rate in [2000.0, 2500.0, 1.0e9] {
        edited.rate = rate;
        st.set_waterfall(0, edited);
    }
    st.end_gesture();
    assert_eq!(st.graph.waterfalls[0].rate, graph::MAX_WATERFALL_RATE);
    assert_eq!(st.undo_len(), 2);
    // Saved in the graph file.
    let path = temp_dir("waterfall-ray-file").join("w.ron");
    st.save_as(&path).unwrap();
    assert_eq!(graph::load(&path).unwrap().waterfalls, st.graph.waterfalls);
    // Delete, then undo everything back to no waterfall.
    st.remove_waterfall(0);
    assert!(st.graph.waterfalls.is_empty());
    assert!(st.undo());
    assert_eq!(st.graph.waterfalls[0].rate, graph::MAX_WATERFALL_RATE);
    assert!(st.undo());
    assert_eq!(st.graph.waterfalls, vec![w]);
    assert!(st.undo());
    assert!(st.graph.waterfalls.is_empty(), "undo removes the waterfall");
    assert!(st.redo());
    assert_eq!(st.graph.waterfalls, vec![w]);
}

#[test]
fn a_swarm_count_edit_is_saved_and_undone() {
    let mut st = state_with("swarm-count", small_graph());
    assert!(st.graph.swarm.is_none());
    let before = st.swarm_revision;
    let compiled = st.compiled_revision;
    let mut sw = st.graph.swarm_or_default();
    sw.count = 300;
    st.set_swarm(sw.clone()).unwrap();
    sw.count = 500;
    st.set_swarm(sw.clone()).unwrap();
    st.end_gesture();
    assert_eq!(st.graph.swarm_or_default().count, 500);
    assert_eq!(st.undo_len(), 1, "a drag is one undo step");
    assert!(st.dirty);
    assert!(st.swarm_revision > before, "the preview rebuilds the swarm");
    assert_eq!(st.compiled_revision, compiled, "no recompile");
    // Out of range: refused with the field's name, nothing changes.
    let mut bad = sw.clone();
    bad.speed = 0.0;
    assert!(st.set_swarm(bad).unwrap_err().contains("swarm.speed"));
    assert_eq!(st.undo_len(), 1);
    let path = temp_dir("swarm-count-file").join("s.ron");
    st.save_as(&path).unwrap();
    assert_eq!(graph::load(&path).unwrap().swarm_or_default().count, 500);
    assert!(st.undo());
    assert!(st.graph.swarm.is_none());
    assert_eq!(st.graph.swarm_or_default().count, 2000);
    assert!(st.dirty);
}

#[test]
fn the_preview_steps_water_and_swarm_on_a_draft_volume() {
    use cascades::editor::preview::PreviewVolume;
    let mut st = state_with("gpu-water", small_graph());
    let mut sw = st.graph.swarm_or_default();
    sw.count = 64;
    st.set_swarm(sw).unwrap();
    let mut h = gpu_harness(st, egui::vec2(900.0, 600.0));
    h.state_mut().preview.volume = PreviewVolume::Draft;
    h.step();
    settle(&mut h);
    assert_eq!(h.state().preview.swarm_count(), 64);
    // A click's ray, straight down onto the sphere: one density read-back, one waterfall.
    h.state_mut()
        .preview
        .place_waterfall_along(glam::vec3(0.0, 0.95, 0.0), glam::Vec3::NEG_Y);
    h.step();
    assert_eq!(
        h.state().state.graph.waterfalls.len(),
        1,
        "{:?}",
        h.state().state.current_notice()
    );
    h.state_mut().preview.playing = true;
    let renders = h.state().preview.stats.renders;
    for _ in 0..20 {
        h.step();
    }
    let app = h.state();
    assert!(app.state.last_error.is_none(), "{:?}", app.state.last_error);
    assert!(
        app.preview.stats.renders >= renders + 20,
        "a picture per frame"
    );
    assert!(app.preview.water_time_s().unwrap() > 0.3);
    let stats = app.preview.water_stats().unwrap();
    assert!(stats.particles > 1, "water flows: {stats:?}");
    assert_eq!(stats.culled, 0);
    // It keeps flowing across a param edit and a recompile, and Reset clears it.
    h.state_mut()
        .state
        .set_param(SPHERE, "radius", ParamValue::Scalar(0.45))
        .unwrap();
    h.step();
    settle(&mut h);
    h.state_mut()
        .state
        .connect(PortRef::new(BOX, "d"), PortRef::new(OUTPUT, "density"))
        .unwrap();
    h.step();
    settle(&mut h);
    assert!(h.state().preview.water_time_s().unwrap() > 0.35);
    h.state_mut().preview.playing = false;
    h.state_mut().preview.reset_water();
    h.step();
    assert!(h.state().preview.water_stats().unwrap().particles <= 64);
    assert!(h.state().state.last_error.is_none());
}

#[test]
fn a_click_on_the_rock_in_add_waterfall_mode_adds_one() {
    let mut h = gpu_harness(
        state_with("gpu-click", small_graph()),
        egui::vec2(900.0, 600.0),
    );
    settle(&mut h);
    let rect = h.state().preview.picture_rect();
    assert!(rect.width() > 16.0, "{rect:?}");
    let click_centre = |h: &mut Harness<'_, EditorApp>| {
        click(h, rect.center());
        h.step();
    };
    // Outside the mode a click only orbits (nothing is added).
    click_centre(&mut h);
    assert!(h.state().state.graph.waterfalls.is_empty());
    h.state_mut().preview.placing = true;
    click_centre(&mut h);
    let app = h.state();
    assert_eq!(
        app.state.graph.waterfalls.len(),
        1,
        "{:?}",
        app.state.current_notice()
    );
    let p = glam::Vec3::from(app.state.graph.waterfalls[0].position);
    // The sphere (radius 0.8) is what the middle of the picture shows: the source sits on it.
    assert!((p.length() - 0.8).abs() < 0.25, "{p}");
    assert_eq!(app.state.undo_len(), 1);
}

#[test]
fn moving_a_waterfall_along_rays_is_one_undo_step() {
    let mut st = state_with("waterfall-move", small_graph());
    let vol = sphere_volume();
    st.add_waterfall_at_ray(&vol, glam::vec3(0.0, 3.0, 0.0), glam::Vec3::NEG_Y)
        .expect("the ray meets the rock");
    let mut w = st.graph.waterfalls[0];
    w.rate = 1234.0;
    w.spread = 0.3;
    st.set_waterfall(0, w);
    st.end_gesture();
    let steps = st.undo_len();
    // Two moves of one drag: onto the +X side, then onto the +Z side of the sphere.
    assert!(st.move_waterfall_to_ray(0, &vol, glam::vec3(3.0, 0.0, 0.0), glam::Vec3::NEG_X));
    assert!(st.move_waterfall_to_ray(0, &vol, glam::vec3(0.0, 0.0, 3.0), glam::Vec3::NEG_Z));
    st.end_gesture();
    let moved = st.graph.waterfalls[0];
    let hit =
        cascades::volume::waterfall_source(&vol, glam::vec3(0.0, 0.0, 3.0), glam::Vec3::NEG_Z)
            .unwrap();
    assert_eq!(moved.position, hit.to_array());
    assert!(moved.position[2] > 0.5, "{:?}", moved.position);
    assert_eq!((moved.rate, moved.spread), (1234.0, 0.3));
    assert_eq!(st.undo_len(), steps + 1, "a drag is one undo step");
    // A ray past the rock, or a waterfall that is not there, changes nothing.
    assert!(!st.move_waterfall_to_ray(0, &vol, glam::vec3(0.9, 3.0, 0.9), glam::Vec3::NEG_Y));
    assert!(!st.move_waterfall_to_ray(1, &vol, glam::vec3(0.0, 3.0, 0.0), glam::Vec3::NEG_Y));
    assert_eq!(st.graph.waterfalls, vec![moved]);
    assert_eq!(st.undo_len(), steps + 1);
    assert!(st.undo());
    assert_eq!(st.graph.waterfalls, vec![w], "one undo puts it back");
}

#[test]
fn dragging_a_waterfall_marker_moves_it_and_delete_over_it_removes_it() {
    let mut h = gpu_harness(
        state_with("gpu-drag", small_graph()),
        egui::vec2(900.0, 600.0),
    );
    settle(&mut h);
    // A waterfall on top of the sphere, with its own rate and spread.
    h.state_mut()
        .preview
        .place_waterfall_along(glam::vec3(0.0, 0.95, 0.0), glam::Vec3::NEG_Y);
    h.step();
    h.run();
    assert_eq!(h.state().state.graph.waterfalls.len(), 1);
    let mut before = h.state().state.graph.waterfalls[0];
    before.rate = 1234.0;
    before.spread = 0.3;
    h.state_mut().state.set_waterfall(0, before);
    h.state_mut().state.end_gesture();
    let app = h.state();
    let camera = app.preview.camera;
    let steps = app.state.undo_len();
    let rect = app.preview.picture_rect();
    let markers = app.preview.waterfall_markers(&app.state);
    assert_eq!(markers.len(), 1, "{markers:?} in {rect:?}");
    let marker = markers[0].1;
    // Down to the middle of the picture, where the sphere faces the camera.
    let target = rect.center();
    assert!(marker.distance(target) > 40.0, "{marker:?} {target:?}");
    let (origin, dir) = app.preview.ray_at(rect, target);
    drag(&mut h, marker, target);
    let app = h.state();
    assert_eq!(
        app.preview.camera, camera,
        "dragging a marker does not orbit"
    );
    assert_eq!(app.state.undo_len(), steps + 1, "a drag is one undo step");
    let after = app.state.graph.waterfalls[0];
    let p = glam::Vec3::from(after.position);
    assert!((p.length() - 0.8).abs() < 0.25, "{p}");
    let off_ray = (p - origin).cross(dir).length();
    assert!(
        off_ray < 0.15,
        "{p} is {off_ray} from the ray under the pointer"
    );
    assert!(p.distance(before.position.into()) > 0.3, "{p}");
    assert_eq!((after.rate, after.spread), (before.rate, before.spread));
    assert!(app.state.last_error.is_none(), "{:?}", app.state.last_error);
    // Delete over the marker removes the waterfall, not the selected node.
    let marker = app.preview.waterfall_markers(&app.state)[0].1;
    let title = label_in_node(&h, BOX, "Box").center();
    click(&mut h, title);
    h.run();
    assert_eq!(h.state().state.selection, vec![BOX]);
    h.hover_at(marker);
    h.step();
    h.key_press(egui::Key::Delete);
    h.step();
    let st = &h.state().state;
    assert!(st.graph.waterfalls.is_empty());
    assert!(
        st.graph.nodes.contains_key(&BOX),
        "the graph view deleted too"
    );
    assert_eq!(st.undo_len(), steps + 2);
    h.state_mut().state.undo();
    assert_eq!(h.state().state.graph.waterfalls, vec![after]);
}
