//! The graph view: the node finder, connecting sockets (and refusing wrong ones), box
//! select, moving and deleting nodes, framing and arranging.

use super::*;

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
        .unwrap_err()
        .to_string();
    assert!(err.contains("vec3") && err.contains("scalar"), "{err}");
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
