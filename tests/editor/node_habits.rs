//! Mute (M), frames (Ctrl+J), reroute knots (Shift+right-drag across a wire), variadic nodes
//! that grow an input when the last is connected, and duplicates that follow the pointer.

use super::*;

pub(super) fn key(
    h: &mut Harness<'_, EditorApp>,
    ids: &[NodeId],
    key: egui::Key,
    mods: egui::Modifiers,
) {
    h.state_mut().state.selection = ids.to_vec();
    h.event(egui::Event::Key {
        key,
        physical_key: None,
        pressed: true,
        repeat: false,
        modifiers: mods,
    });
    h.step();
    h.run_steps(3);
}

/// Whether the window shows a label containing `text`.
fn shows(h: &Harness<'_, EditorApp>, text: &str) -> bool {
    h.query_all(egui_kittest::kittest::By::new().label_contains(text))
        .next()
        .is_some()
}

#[test]
fn m_mutes_and_unmutes_the_selection_recompiles_and_is_saved() {
    let mut h = harness(state_with("mute", small_graph()));
    let compiled = h.state().state.compiled_revision;
    key(&mut h, &[SPHERE], egui::Key::M, egui::Modifiers::NONE);
    let st = &h.state().state;
    assert!(st.graph.nodes[&SPHERE].muted);
    assert!(st.compiled_revision > compiled, "muting recompiles");
    assert!(st.compile_error.is_none(), "{:?}", st.compile_error);
    assert_eq!(st.undo_len(), 1);
    assert!(
        shows(&h, "muted: 0 -> d"),
        "a muted node says what it passes"
    );
    let file = temp_dir("mute-saved").join("muted.ron");
    h.state_mut().state.save_as(&file).unwrap();
    assert!(graph::load(&file).unwrap().nodes[&SPHERE].muted);

    key(&mut h, &[SPHERE], egui::Key::M, egui::Modifiers::NONE);
    assert!(
        !h.state().state.graph.nodes[&SPHERE].muted,
        "M again unmutes"
    );
    assert!(h.state_mut().state.undo());
    assert!(
        h.state().state.graph.nodes[&SPHERE].muted,
        "undo mutes again"
    );

    // An output node cannot be muted: nothing changes and the status line says why.
    let undo = h.state().state.undo_len();
    key(&mut h, &[OUTPUT], egui::Key::M, egui::Modifiers::NONE);
    let st = &h.state().state;
    assert!(!st.graph.nodes[&OUTPUT].muted);
    assert_eq!(st.undo_len(), undo);
    assert!(st
        .current_notice()
        .is_some_and(|n| n.contains("cannot be muted")));
}

#[test]
fn ctrl_j_frames_the_selection_and_its_header_moves_the_nodes() {
    let mut h = harness(state_with("frame", small_graph()));
    key(
        &mut h,
        &[SPHERE, BOX],
        egui::Key::J,
        egui::Modifiers::COMMAND,
    );
    let st = &h.state().state;
    assert_eq!(st.graph.frames.len(), 1);
    assert_eq!(st.graph.frames[0].nodes, vec![SPHERE, BOX]);
    assert_eq!(st.undo_len(), 1);
    let before = st.graph.clone();

    // The header sits above the framed nodes: drag it right and down.
    let rects = h.state().view.node_rects();
    let union = rects
        .iter()
        .filter(|(id, _)| [SPHERE, BOX].contains(id))
        .map(|(_, r)| *r)
        .reduce(|a, b| a.union(b))
        .unwrap();
    let header = h
        .state()
        .view
        .screen_pos([union.center().x, union.top() - 14.0 - 13.0]);
    let zoom = h.state().view.zoom();
    drag(&mut h, header, header + egui::vec2(60.0, 30.0));
    let st = &h.state().state;
    for id in [SPHERE, BOX] {
        let [x0, y0] = before.nodes[&id].pos.unwrap();
        let [x1, y1] = st.graph.nodes[&id].pos.unwrap();
        assert!(
            (x1 - x0 - 60.0 / zoom).abs() < 2.0 && (y1 - y0 - 30.0 / zoom).abs() < 2.0,
            "{id} moved with its frame: ({x0}, {y0}) -> ({x1}, {y1})"
        );
    }
    assert_eq!(st.graph.nodes[&OUTPUT].pos, before.nodes[&OUTPUT].pos);
    assert_eq!(st.undo_len(), 2, "the move is one undo step");

    // Saved in the file, in one line.
    let text = graph::to_ron(&st.graph);
    assert!(
        text.contains("frames: [\n        (title: \"Frame\", color: (0.29, 0.33, 0.41), nodes: [0, 1]),\n    ],"),
        "{text}"
    );
    assert_eq!(
        graph::parse(&text, Path::new("f.ron")).unwrap().frames,
        st.graph.frames
    );
    assert!(h.state_mut().state.undo() && h.state_mut().state.undo());
    assert!(h.state().state.graph.frames.is_empty());
}

#[test]
fn a_variadic_node_grows_an_input_when_the_last_is_connected() {
    let mut g = small_graph();
    let sum = g.add("sum");
    g.nodes.get_mut(&sum).unwrap().pos = Some([420.0, 330.0]);
    let mut h = harness(state_with("variadic", g));
    assert!(
        h.query_all_by_label("c").next().is_none(),
        "two inputs to start"
    );
    for (port, next) in [("a", None), ("b", Some("c")), ("c", Some("d"))] {
        let from = socket(&h, BOX, "d", true);
        let to = socket(&h, sum, port, false);
        drag(&mut h, from, to);
        assert!(
            h.state()
                .state
                .graph
                .edge_into(&PortRef::new(sum, port))
                .is_some(),
            "connected {port}"
        );
        if let Some(next) = next {
            assert_eq!(labels_in_node(&h, sum, next).len(), 1, "{next} appeared");
        }
    }
}

#[test]
fn duplicate_follows_the_pointer_until_a_click_places_it() {
    let mut h = harness(state_with("dup-grab", small_graph()));
    let start = h.state().view.rect().center();
    h.hover_at(start);
    h.step();
    key(&mut h, &[SPHERE], egui::Key::D, egui::Modifiers::COMMAND);
    assert!(h.state().view.grabbing());
    let copy = h.state().state.selection[0];
    let first = h.state().state.graph.nodes[&copy].pos.unwrap();
    for step in 1..=4 {
        h.hover_at(start + egui::vec2(25.0, 10.0) * step as f32);
        h.step();
    }
    click(&mut h, start + egui::vec2(100.0, 40.0));
    h.run();
    let st = &h.state().state;
    assert!(!h.state().view.grabbing(), "the click placed the copy");
    let zoom = h.state().view.zoom();
    let placed = st.graph.nodes[&copy].pos.unwrap();
    assert!(
        (placed[0] - first[0] - 100.0 / zoom).abs() < 2.0
            && (placed[1] - first[1] - 40.0 / zoom).abs() < 2.0,
        "the copy followed the pointer: {first:?} -> {placed:?}"
    );
    assert_eq!(st.selection, vec![copy]);
    assert_eq!(st.undo_len(), 1, "duplicate and place are one undo step");
    assert!(h.state_mut().state.undo());
    assert_eq!(h.state().state.graph.nodes.len(), 3);
}

#[test]
fn shift_right_drag_across_a_wire_inserts_a_reroute_knot() {
    let mut h = harness(state_with("reroute", small_graph()));
    let a = socket(&h, SPHERE, "d", true);
    let b = socket(&h, OUTPUT, "density", false);
    let mid = a.lerp(b, 0.5);
    h.input_mut().modifiers = egui::Modifiers::SHIFT;
    let press = |h: &mut Harness<'_, EditorApp>, at: egui::Pos2, pressed: bool| {
        h.event(egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Secondary,
            pressed,
            modifiers: egui::Modifiers::SHIFT,
        });
        h.step();
    };
    let top = mid - egui::vec2(0.0, 60.0);
    h.hover_at(top);
    h.step();
    press(&mut h, top, true);
    for t in 1..=6 {
        h.hover_at(top + egui::vec2(0.0, 20.0 * t as f32));
        h.step();
    }
    let bottom = top + egui::vec2(0.0, 120.0);
    press(&mut h, bottom, false);
    h.input_mut().modifiers = egui::Modifiers::NONE;
    h.run();
    let st = &h.state().state;
    assert!(
        !h.state().view.finder_open(),
        "no node finder after the stroke"
    );
    let knot = st
        .graph
        .nodes
        .values()
        .find(|n| n.kind == "reroute_scalar")
        .expect("a scalar knot on the scalar wire")
        .id;
    let into_out = st
        .graph
        .edge_into(&PortRef::new(OUTPUT, "density"))
        .unwrap();
    assert_eq!(into_out.from, PortRef::new(knot, "through"));
    let into_knot = st.graph.edge_into(&PortRef::new(knot, "value")).unwrap();
    assert_eq!(into_knot.from, PortRef::new(SPHERE, "d"));
    assert!(st.compile_error.is_none());
    assert_eq!(st.undo_len(), 1);
}

#[test]
fn help_lists_mute_frame_and_reroute() {
    let keys: Vec<&str> = cascades::editor::SHORTCUTS
        .iter()
        .map(|(k, _)| *k)
        .collect();
    for k in ["M", "Ctrl+J", "Shift+right-drag across wires"] {
        assert!(keys.contains(&k), "{k} in {keys:?}");
    }
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    for k in [
        "| `M` |",
        "| `Ctrl+J` |",
        "| `Shift`+right-drag across wires |",
    ] {
        assert!(readme.contains(k), "README lists {k}");
    }
}
