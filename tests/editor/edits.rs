//! Edits of the document state: param edits that only touch the parameter buffer, undo/redo
//! of every kind of edit, previewing one node.

use super::*;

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
fn previewing_a_node_compiles_its_field_as_the_density() {
    let mut st = state_with("preview", small_graph());
    st.set_preview(Some(PortRef::new(BOX, "d")));
    let c = st.compiled.as_ref().unwrap();
    assert!(c.code.contains("node_box") && !c.code.contains("node_sphere"));
    st.set_preview(None);
    assert!(st.compiled.as_ref().unwrap().code.contains("node_sphere"));
}

#[test]
fn a_whole_number_param_is_set_to_a_whole_number_within_its_range() {
    let mut st = state_with("whole", small_graph());
    let f = st.add_node("fbm", [600.0, 400.0]).unwrap();
    st.connect(PortRef::new(f, "d"), PortRef::new(OUTPUT, "density"))
        .unwrap();
    for (typed, kept) in [(2.6, 3.0), (4.001, 4.0), (0.2, 1.0), (99.0, 10.0)] {
        st.set_param(f, "octaves", ParamValue::Scalar(typed))
            .unwrap();
        st.end_gesture();
        assert_eq!(
            st.graph.nodes[&f].params.get("octaves"),
            Some(&ParamValue::Scalar(kept)),
            "{typed}"
        );
    }
    // The graph stays one the file format accepts: the next recompile succeeds.
    st.set_preview(Some(PortRef::new(f, "d")));
    assert!(st.compile_error.is_none(), "{:?}", st.compile_error);
}
