//! Copy, cut, paste and duplicate of selected nodes through the clipboard text (a graph
//! fragment in file syntax); the window title naming the file; the question before saving
//! over a shipped preset.

use super::*;
use cascades::editor::DUPLICATE_OFFSET;

/// The text the last frame put on the system clipboard.
fn copied(h: &Harness<'_, EditorApp>) -> Option<String> {
    h.output()
        .platform_output
        .commands
        .iter()
        .find_map(|c| match c {
            egui::OutputCommand::CopyText(t) => Some(t.clone()),
            _ => None,
        })
}

/// Selects `ids` and sends `event` in the same frame (the graph view re-reads the selection
/// from its widget at the end of every frame).
fn with_selection(h: &mut Harness<'_, EditorApp>, ids: &[NodeId], event: egui::Event) {
    h.state_mut().state.selection = ids.to_vec();
    h.event(event);
    h.step();
}

#[test]
fn copy_then_paste_adds_new_nodes_with_their_edges_at_the_pointer() {
    let mut h = harness(state_with("clip-copy", small_graph()));
    with_selection(&mut h, &[SPHERE, OUTPUT], egui::Event::Copy);
    let text = copied(&h).expect("Ctrl+C puts text on the clipboard");
    // The text is file syntax and reads back as the same two nodes and their edge.
    let fragment = graph::parse(&text, Path::new("clipboard")).unwrap();
    let g = h.state().state.graph.clone();
    assert_eq!(fragment.nodes.len(), 2, "{text}");
    for id in [SPHERE, OUTPUT] {
        assert_eq!(fragment.nodes[&id], g.nodes[&id]);
    }
    assert_eq!(fragment.edges, g.edges);
    assert!(!text.contains("\"box\""), "only the selection: {text}");
    assert_eq!(h.state().state.undo_len(), 0, "copy is not an edit");

    let pointer = h.state().view.rect().center() + egui::vec2(60.0, 40.0);
    h.hover_at(pointer);
    h.step();
    let undo_before = h.state().state.undo_len();
    h.event(egui::Event::Paste(text));
    h.run();
    let st = &h.state().state;
    assert_eq!(st.graph.nodes.len(), 5);
    let new: Vec<NodeId> = st.selection.clone();
    assert_eq!(new.len(), 2, "the pasted nodes are selected");
    assert!(new.iter().all(|id| !g.nodes.contains_key(id)), "fresh ids");
    let kind = |id: &NodeId| st.graph.nodes[id].kind.clone();
    let (s, o) = if kind(&new[0]) == "sphere" {
        (new[0], new[1])
    } else {
        (new[1], new[0])
    };
    assert_eq!(kind(&o), "density_output");
    assert!(st
        .graph
        .edge_into(&PortRef::new(o, "density"))
        .is_some_and(|e| e.from == PortRef::new(s, "d")));
    // The bounding box's top-left is at the pointer; the layout is kept.
    let top_left = h.state().view.screen_pos(st.graph.nodes[&s].pos.unwrap());
    assert!(
        (top_left - pointer).length() < 1.0,
        "{top_left:?} vs {pointer:?}"
    );
    let ps = st.graph.nodes[&s].pos.unwrap();
    let po = st.graph.nodes[&o].pos.unwrap();
    assert_eq!([po[0] - ps[0], po[1] - ps[1]], [380.0, 80.0]);
    assert_eq!(st.undo_len(), undo_before + 1, "one undo step");
    // The pasted nodes and edge survive a save and a load.
    let file = temp_dir("clip-saved").join("pasted.ron");
    let saved = st.graph.clone();
    h.state_mut().state.save_as(&file).unwrap();
    let loaded = graph::load(&file).unwrap();
    assert_eq!((loaded.nodes, loaded.edges), (saved.nodes, saved.edges));
    assert!(h.state_mut().state.undo());
    assert_eq!(h.state().state.graph.nodes, g.nodes);
    assert_eq!(h.state().state.graph.edges, g.edges);
}

#[test]
fn cut_removes_the_selection_and_undo_brings_it_back() {
    let mut h = harness(state_with("clip-cut", small_graph()));
    let g = h.state().state.graph.clone();
    with_selection(&mut h, &[BOX], egui::Event::Cut);
    let text = copied(&h).expect("Ctrl+X puts text on the clipboard");
    assert!(text.contains("type: \"box\""), "{text}");
    h.run();
    assert!(!h.state().state.graph.nodes.contains_key(&BOX));
    assert_eq!(h.state().state.graph.nodes.len(), 2);
    assert!(h.state_mut().state.undo());
    assert_eq!(h.state().state.graph, g);
    // And it pastes back as a box.
    h.event(egui::Event::Paste(text));
    h.run();
    assert_eq!(h.state().state.graph.nodes.len(), 4);
}

#[test]
fn pasting_text_that_is_not_a_fragment_changes_nothing_and_says_so() {
    let mut h = harness(state_with("clip-junk", small_graph()));
    let g = h.state().state.graph.clone();
    for junk in [
        "hello world",
        "(version: 2, nodes: [], edges: [])",
        "(nodes: [(id: 0)])",
    ] {
        h.event(egui::Event::Paste(junk.to_owned()));
        h.run();
        let st = &h.state().state;
        assert_eq!(st.graph, g, "{junk}");
        assert_eq!(st.undo_len(), 0, "{junk}");
        assert!(!st.dirty);
        let notice = st.current_notice().unwrap_or_default().to_owned();
        assert!(notice.starts_with("nothing to paste"), "{junk}: {notice}");
        assert!(
            h.query_all_by_label(&notice).count() >= 1,
            "shown in the status line: {notice}"
        );
    }
}

#[test]
fn duplicate_copies_the_selection_with_its_edges_at_an_offset_and_selects_the_copies() {
    for (mods, n) in [(egui::Modifiers::COMMAND, 1), (egui::Modifiers::SHIFT, 2)] {
        let mut h = harness(state_with(&format!("clip-dup-{n}"), small_graph()));
        let g = h.state().state.graph.clone();
        let key = egui::Event::Key {
            key: egui::Key::D,
            physical_key: None,
            pressed: true,
            repeat: false,
            modifiers: mods,
        };
        with_selection(&mut h, &[SPHERE, OUTPUT], key);
        // The copies follow the pointer until a click: there is none, so they stay put.
        h.run_steps(3);
        let st = &h.state().state;
        assert_eq!(st.graph.nodes.len(), 5, "{mods:?}");
        assert_eq!(st.undo_len(), 1);
        let copies = st.selection.clone();
        assert_eq!(copies.len(), 2);
        for c in &copies {
            let node = &st.graph.nodes[c];
            let original = g.nodes.values().find(|o| o.kind == node.kind).unwrap();
            let [x, y] = original.pos.unwrap();
            assert_eq!(
                node.pos,
                Some([x + DUPLICATE_OFFSET[0], y + DUPLICATE_OFFSET[1]])
            );
            assert_eq!(node.params, original.params);
        }
        assert_eq!(st.graph.edges.len(), 2, "the internal edge is copied");
        assert!(h.state_mut().state.undo());
        assert_eq!(h.state().state.graph.nodes, g.nodes);
        assert_eq!(h.state().state.graph.edges, g.edges);
    }
}

#[test]
fn the_title_tells_shipped_presets_and_same_named_files_apart() {
    let mut h = harness(state_with("title", small_graph()));
    let preset = root().join("graphs/cascades.ron");
    h.state_mut().state.open(&preset).unwrap();
    h.run();
    assert_eq!(
        h.state().title(),
        "Cascades Studio - cascades.ron — graphs/ (shipped preset)"
    );
    let dir = temp_dir("title-twins");
    let (a, b) = (dir.join("a/graph.ron"), dir.join("b/graph.ron"));
    for p in [&a, &b] {
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        graph::save(&small_graph(), p).unwrap();
    }
    h.state_mut().state.open(&a).unwrap();
    h.run();
    assert_eq!(h.state().title(), "Cascades Studio - graph.ron");
    h.state_mut().state.open(&b).unwrap();
    h.run();
    assert_eq!(h.state().title(), "Cascades Studio - graph.ron — b/");
    h.state_mut()
        .state
        .set_param(SPHERE, "radius", ParamValue::Scalar(0.3))
        .unwrap();
    h.run();
    assert_eq!(h.state().title(), "Cascades Studio - graph.ron — b/ *");
}

#[test]
fn saving_over_a_shipped_preset_asks_first() {
    let preset = root().join("graphs/caves.ron");
    let before = std::fs::read(&preset).unwrap();
    let mut st = EditorState::new(registry(), shaders(), config("preset-save", None));
    st.open(&preset).unwrap();
    let mut h = harness(st);
    let first = *h.state().state.graph.nodes.keys().next().unwrap();
    h.state_mut()
        .state
        .move_nodes(&[(first, [5.0, 5.0])])
        .unwrap();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::S);
    h.run();
    assert!(h.state().asks_save_preset());
    assert!(h
        .query_by_label_contains("shipped with the program")
        .is_some());
    for button in ["Save As…", "Overwrite", "Cancel"] {
        assert!(h.query_by_label(button).is_some(), "{button}");
    }
    assert_eq!(
        std::fs::read(&preset).unwrap(),
        before,
        "nothing written yet"
    );
    h.get_by_label("Cancel").click();
    h.run();
    assert!(!h.state().asks_save_preset());
    assert!(h.state().state.dirty);
    assert_eq!(std::fs::read(&preset).unwrap(), before);
}

#[test]
fn help_lists_the_clipboard_and_duplicate_keys() {
    let mut h = harness(state_with("clip-help", small_graph()));
    h.get_by_label("Help").click();
    h.run();
    h.get_by_label("Keyboard shortcuts").click();
    h.run();
    for key in ["Ctrl+C / Ctrl+X", "Ctrl+V", "Ctrl+D / Shift+D"] {
        assert!(
            h.query_by_label(key).is_some(),
            "{key} in Help > Keyboard shortcuts"
        );
    }
}
