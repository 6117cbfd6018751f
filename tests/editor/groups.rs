//! Groups: Ctrl+G on a selection, Tab in and out, the breadcrumb, a group's ports, exposing a
//! param and dragging it on the group node, publishing to the library, and an edit of a
//! library subgraph reaching a second graph.

use super::*;
use cascades::editor::PortEdit;

/// A key press with `ids` selected (set in the same frame, as a click would have).
fn press_on(h: &mut Harness<'_, EditorApp>, ids: &[NodeId], k: egui::Key, mods: egui::Modifiers) {
    super::node_habits::key(h, ids, k, mods);
}

/// A key press with the selection as it is.
fn press(h: &mut Harness<'_, EditorApp>, k: egui::Key, mods: egui::Modifiers) {
    let sel = h.state().state.selection.clone();
    press_on(h, &sel, k, mods);
}

/// The parameter slot of `param` of the node inside group node `group`.
fn slot_under(c: &cascades::compile::CompiledGraph, group: NodeId, param: &str) -> usize {
    c.layout
        .slots
        .iter()
        .find(|s| s.path == vec![group] && s.param == param)
        .unwrap_or_else(|| panic!("no slot for {param} under {group}"))
        .slot as usize
}

/// Selects node `id` by clicking its title in the graph view.
fn click_node(h: &mut Harness<'_, EditorApp>, id: NodeId) {
    let title = {
        let st = &h.state().state;
        st.registry
            .get(&st.graph.nodes[&id].kind)
            .unwrap()
            .title
            .clone()
    };
    let at = label_in_node(h, id, &title).center();
    click(h, at);
    h.run_steps(2);
    assert_eq!(
        h.state().state.selection,
        vec![id],
        "clicking {title} selects it"
    );
}

fn shows(h: &Harness<'_, EditorApp>, text: &str) -> bool {
    h.query_all(egui_kittest::kittest::By::new().label_contains(text))
        .next()
        .is_some()
}

/// Transform -> Sphere -> Density Output.
fn chain() -> Graph {
    let mut g = Graph::new("chain");
    let t = g.add("transform");
    let s = g.add("sphere");
    let o = g.add("density_output");
    for (i, id) in [t, s, o].iter().enumerate() {
        g.nodes.get_mut(id).unwrap().pos = Some([40.0 + 300.0 * i as f32, 80.0]);
    }
    g.connect(PortRef::new(t, "p"), PortRef::new(s, "p"));
    g.connect(PortRef::new(s, "d"), PortRef::new(o, "density"));
    g
}

const CHAIN_SPHERE: NodeId = NodeId(1);

/// The chain with its sphere grouped (Ctrl+G) and the group opened (Tab).
fn sphere_grouped_and_open(name: &str) -> (Harness<'static, EditorApp>, NodeId) {
    let mut h = harness(state_with(name, chain()));
    press_on(
        &mut h,
        &[CHAIN_SPHERE],
        egui::Key::G,
        egui::Modifiers::COMMAND,
    );
    let group = the_group_node(&h.state().state);
    press_on(&mut h, &[group], egui::Key::Tab, egui::Modifiers::NONE);
    assert_eq!(h.state().state.levels().len(), 1);
    (h, group)
}

fn the_group_node(st: &EditorState) -> NodeId {
    st.graph
        .nodes
        .values()
        .find(|n| st.registry.get(&n.kind).is_some_and(|d| d.is_subgraph()))
        .expect("a group node")
        .id
}

#[test]
fn ctrl_g_groups_tab_enters_and_leaves_and_the_breadcrumb_goes_back() {
    let mut h = harness(state_with("group-keys", chain()));
    let wgsl_before = h.state().state.compiled.as_ref().unwrap().library.clone();
    press_on(
        &mut h,
        &[CHAIN_SPHERE],
        egui::Key::G,
        egui::Modifiers::COMMAND,
    );
    let st = &h.state().state;
    assert_eq!(st.graph.groups.len(), 1, "{:?}", st.current_notice());
    assert_eq!(st.undo_len(), 1, "grouping is one undo step");
    let group = the_group_node(st);
    assert_eq!(st.selection, vec![group], "the group node is selected");
    assert!(st.compile_error.is_none(), "{:?}", st.compile_error);
    let wgsl = &st.compiled.as_ref().unwrap().library;
    assert!(
        wgsl.contains("fn subgraph_group("),
        "the group compiles to a function"
    );
    assert_ne!(wgsl, &wgsl_before);
    // Its ports are named after the ports the wires came from.
    assert!(!labels_in_node(&h, group, "p").is_empty());

    // Tab opens it: the sphere and the group's ports; the breadcrumb names the way back.
    press(&mut h, egui::Key::Tab, egui::Modifiers::NONE);
    let st = &h.state().state;
    assert_eq!(
        st.levels().len(),
        1,
        "{:?} {:?}",
        st.current_notice(),
        st.selection
    );
    let kinds: Vec<&str> = st.graph.nodes.values().map(|n| n.kind.as_str()).collect();
    assert!(
        kinds.contains(&"sphere") && kinds.contains(&"group_input"),
        "{kinds:?}"
    );
    assert!(shows(&h, "Group 1"), "the breadcrumb names the group");
    assert!(
        st.compile_error.is_none(),
        "inside, the whole rock still compiles"
    );

    // The breadcrumb's first name goes back out.
    let view = h.state().view.rect();
    let crumb = h
        .query_all_by_label("chain")
        .map(|n| n.rect())
        .find(|r| view.contains(r.center()))
        .expect("the breadcrumb at the top of the graph view")
        .center();
    click(&mut h, crumb);
    h.run_steps(2);
    assert!(
        h.state().state.levels().is_empty(),
        "the breadcrumb leaves the group"
    );
    // Tab in, Tab out.
    press_on(&mut h, &[group], egui::Key::Tab, egui::Modifiers::NONE);
    assert_eq!(h.state().state.levels().len(), 1);
    h.state_mut().state.selection.clear();
    press(&mut h, egui::Key::Tab, egui::Modifiers::NONE);
    assert!(h.state().state.levels().is_empty());
    assert_eq!(
        h.state().state.undo_len(),
        1,
        "looking inside changed nothing"
    );

    // Ctrl+Alt+G puts the sphere back; undo groups it again.
    press_on(
        &mut h,
        &[group],
        egui::Key::G,
        egui::Modifiers::COMMAND | egui::Modifiers::ALT,
    );
    let st = &h.state().state;
    assert!(st.graph.nodes.values().any(|n| n.kind == "sphere"));
    assert!(!st.graph.nodes.contains_key(&group));
    assert_eq!(st.undo_len(), 2);
    assert!(h.state_mut().state.undo());
    assert!(h.state().state.graph.nodes.contains_key(&group));
}

#[test]
fn an_exposed_param_shows_on_the_group_node_and_its_drag_only_writes_the_buffer() {
    let (mut h, group) = sphere_grouped_and_open("group-expose");
    // Inside: select the sphere and tick its radius's expose box in the inspector.
    click_node(&mut h, CHAIN_SPHERE);
    // The box on the radius row of the inspector (right of the graph view).
    let row = h
        .query_all_by_label("radius")
        .map(|n| n.rect())
        .find(|r| r.left() > h.state().view.rect().right())
        .expect("the inspector lists radius");
    let expose = h
        .query_all_by_label("⇧")
        .map(|n| n.rect())
        .find(|r| (r.center().y - row.center().y).abs() < 6.0)
        .expect("an expose box on each param row")
        .center();
    click(&mut h, expose);
    h.run_steps(2);
    assert_eq!(
        h.state()
            .state
            .exposed_name(CHAIN_SPHERE, "radius")
            .as_deref(),
        Some("radius"),
        "{:?} {:?}",
        h.state().state.current_notice(),
        h.state().state.selection
    );
    h.state_mut().state.selection.clear();
    press(&mut h, egui::Key::Tab, egui::Modifiers::NONE);
    let st = &h.state().state;
    assert!(st.levels().is_empty());
    let def = st.registry.get(&st.graph.nodes[&group].kind).unwrap();
    assert_eq!(def.params.len(), 1, "the group node has the exposed param");

    // Drag it on the group node: a buffer write, no recompile.
    let rev = st.compiled_revision;
    let slot = slot_under(st.compiled.as_ref().unwrap(), group, "radius");
    assert_eq!(st.params[slot][0], 0.8);
    let label = label_in_node(&h, group, "radius");
    let value = h
        .query_all(egui_kittest::kittest::by().role(egui::accesskit::Role::SpinButton))
        .map(|n| n.rect())
        .find(|r| (r.center().y - label.center().y).abs() < 4.0 && r.left() > label.left())
        .expect("the exposed radius drags inline");
    drag(
        &mut h,
        value.center(),
        value.center() + egui::vec2(60.0, 0.0),
    );
    let st = &h.state().state;
    assert!(st.params[slot][0] > 0.8, "the inner radius slot changed");
    assert_eq!(st.compiled_revision, rev, "no recompile");
}

#[test]
fn renaming_a_group_port_keeps_its_wires_inside_and_outside() {
    let (mut h, group) = sphere_grouped_and_open("group-ports");
    let st = &mut h.state_mut().state;
    st.edit_group_port(true, PortEdit::Rename(0, "where".into()))
        .unwrap();
    st.edit_group_port(false, PortEdit::Add(cascades::nodes::PortType::Scalar))
        .unwrap();
    assert!(st.graph.edges.iter().any(|e| e.from.port == "where"));
    assert!(st.undo());
    assert!(st.graph.edges.iter().all(|e| e.from.port != "value"));
    assert!(st.redo());
    st.leave_group().unwrap();
    let st = &h.state().state;
    let def = st.registry.get(&st.graph.nodes[&group].kind).unwrap();
    assert_eq!(def.inputs[0].name, "where");
    assert_eq!(def.outputs.len(), 2);
    assert!(
        st.graph.edge_into(&PortRef::new(group, "where")).is_some(),
        "the wire outside follows the rename"
    );
    assert!(st.compile_error.is_none(), "{:?}", st.compile_error);
    // One undo step outside takes the whole visit back.
    let h2 = &mut h.state_mut().state;
    assert!(h2.undo());
    assert!(h2.graph.edge_into(&PortRef::new(group, "p")).is_some());
}

#[test]
fn publish_to_library_and_a_library_edit_reaches_a_second_graph() {
    let user = temp_dir("group-user-nodes");
    let mut cfg = config("group-publish", None);
    cfg.user_nodes_dirs = vec![user.clone()];
    let mut st = EditorState::new(registry(), shaders(), cfg.clone());
    st.set_document(chain(), None);
    let mut h = harness(st);
    press_on(
        &mut h,
        &[CHAIN_SPHERE],
        egui::Key::G,
        egui::Modifiers::COMMAND,
    );
    let group = the_group_node(&h.state().state);
    click_node(&mut h, group);
    let publish = h.get_by_label("Publish to library").rect().center();
    click(&mut h, publish);
    h.run_steps(2);
    let file = user.join("group/group.ron");
    assert!(file.is_file(), "{:?}", h.state().state.current_notice());
    let st = &h.state().state;
    assert!(
        st.graph.groups.is_empty(),
        "the graph uses the library type now"
    );
    assert!(st.library.get("group").is_some_and(|d| d.is_subgraph()));
    assert!(st.compile_error.is_none(), "{:?}", st.compile_error);

    // Edit the library subgraph: open it, change the sphere, leave (its file is saved).
    press_on(&mut h, &[group], egui::Key::Tab, egui::Modifiers::NONE);
    let st = &mut h.state_mut().state;
    assert!(st.levels()[0].library);
    st.set_param(CHAIN_SPHERE, "radius", ParamValue::Scalar(0.3))
        .unwrap();
    st.leave_group().unwrap();
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(text.contains("\"radius\": 0.3"), "{text}");

    // A second graph using that type sees the edit.
    let mut second = EditorState::open_startup(cfg, None).unwrap();
    let mut g = Graph::new("second");
    let n = g.add("group");
    let o = g.add("density_output");
    g.connect(PortRef::new(n, "d"), PortRef::new(o, "density"));
    second.set_document(g, None);
    assert!(second.compile_error.is_none(), "{:?}", second.compile_error);
    let slot = slot_under(second.compiled.as_ref().unwrap(), n, "radius");
    assert_eq!(second.params[slot][0], 0.3);
    let _ = std::fs::remove_dir_all(&user);
}

#[test]
fn looking_inside_a_library_subgraph_changes_nothing() {
    let g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    let octaves = g
        .nodes
        .values()
        .find(|n| n.kind == "rotated_octaves")
        .unwrap()
        .id;
    let mut h = harness(state_with("group-library-look", g));
    let (wgsl, params) = {
        let st = &h.state().state;
        (
            st.compiled.as_ref().unwrap().library.clone(),
            st.params.clone(),
        )
    };
    press_on(&mut h, &[octaves], egui::Key::Tab, egui::Modifiers::NONE);
    let st = &h.state().state;
    assert_eq!(st.levels().len(), 1);
    assert!(st.levels()[0].library);
    assert_eq!(st.breadcrumb(), vec!["Cascades", "Rotated Octaves"]);
    assert_eq!(
        st.compiled.as_ref().unwrap().library,
        wgsl,
        "the same code inside"
    );
    assert_eq!(st.params, params, "and the same params");
    h.state_mut().state.selection.clear();
    press(&mut h, egui::Key::Tab, egui::Modifiers::NONE);
    let st = &h.state().state;
    assert!(st.levels().is_empty());
    assert_eq!(st.undo_len(), 0, "nothing to undo");
    assert!(!st.dirty);
}
