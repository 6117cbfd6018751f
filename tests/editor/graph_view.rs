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

/// A harness the size of the window the editor opens (1600 x 900).
fn window_harness(st: EditorState) -> Harness<'static, EditorApp> {
    let app = EditorApp::new(st, None);
    let mut h = Harness::builder()
        .with_size(egui::vec2(1600.0, 900.0))
        .build_ui_state(|ui, app: &mut EditorApp| app.ui(ui), app);
    h.run();
    h
}

/// Every shape painted, nested ones (`Shape::Vec`) in their place, in paint order.
fn painted(h: &Harness<'_, EditorApp>) -> Vec<egui::Shape> {
    fn walk(s: &egui::Shape, out: &mut Vec<egui::Shape>) {
        match s {
            egui::Shape::Vec(v) => v.iter().for_each(|s| walk(s, out)),
            s => out.push(s.clone()),
        }
    }
    let mut out = Vec::new();
    for c in &h.output().shapes {
        walk(&c.shape, &mut out);
    }
    out
}

/// A node's drawn rectangle on screen.
fn node_screen_rect(h: &Harness<'_, EditorApp>, id: NodeId) -> egui::Rect {
    let view = &h.state().view;
    let (_, r) = view
        .node_rects()
        .into_iter()
        .find(|(n, _)| *n == id)
        .expect("the node was drawn");
    egui::Rect::from_min_size(view.screen_pos([r.min.x, r.min.y]), r.size() * view.zoom())
}

/// The WCAG contrast ratio of two colours.
fn contrast(a: egui::Color32, b: egui::Color32) -> f32 {
    let lum = |c: egui::Color32| {
        let ch = |v: u8| {
            let v = v as f32 / 255.0;
            if v <= 0.04045 {
                v / 12.92
            } else {
                ((v + 0.055) / 1.055).powf(2.4)
            }
        };
        0.2126 * ch(c.r()) + 0.7152 * ch(c.g()) + 0.0722 * ch(c.b())
    };
    let (la, lb) = (lum(a), lum(b));
    (la.max(lb) + 0.05) / (la.min(lb) + 0.05)
}

/// The pairs of nodes whose rectangles overlap.
fn overlaps(rects: &[(NodeId, egui::Rect)]) -> Vec<(NodeId, NodeId)> {
    let mut out = Vec::new();
    for (i, (a, ra)) in rects.iter().enumerate() {
        for (b, rb) in &rects[i + 1..] {
            if ra.intersects(*rb) {
                out.push((*a, *b));
            }
        }
    }
    out
}

/// The presets shipped in graphs/, by file name.
fn presets() -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(root().join("graphs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    out.sort();
    out
}

#[test]
fn a_large_graph_opens_readable_and_f_still_frames_all() {
    // The seed's rock with its library subgraphs inlined: too large for the view at zoom 1.
    let grouped = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    let g = graph::subgraph::flatten(&grouped, &registry()).unwrap();
    let n = g.nodes.len();
    let mut h = window_harness(state_with("readable", g));
    h.state_mut().view.request_frame_all();
    h.run();
    let view = h.state().view.rect();
    assert!(
        h.state().view.zoom() >= 1.0 - 1e-4,
        "opened at zoom {}",
        h.state().view.zoom()
    );
    // The outputs are in view, with titles at least the size of body text.
    let body = egui::TextStyle::Body.resolve(&egui::Style::default()).size;
    let outputs: Vec<NodeId> = h
        .state()
        .state
        .graph
        .nodes
        .values()
        .filter(|n| n.kind.ends_with("_output"))
        .map(|n| n.id)
        .collect();
    assert_eq!(outputs.len(), 2);
    for id in outputs {
        let r = node_screen_rect(&h, id);
        assert!(view.contains_rect(r), "output {id} at {r:?} in {view:?}");
    }
    let title = label_in_node(&h, NodeId(21), "Density Output");
    assert!(title.height() >= body, "title {title:?}, body text {body}");
    // F still frames every node.
    h.hover_at(view.center());
    h.key_press(egui::Key::F);
    h.run();
    let app = h.state();
    assert!(app.view.zoom() < 1.0);
    assert_eq!(app.view.node_rects().len(), n);
    for id in app.state.graph.nodes.keys() {
        let r = node_screen_rect(&h, *id);
        assert!(
            view.contains_rect(r),
            "node {id} at {r:?} in {view:?} after F"
        );
    }
}

#[test]
fn wires_are_painted_beneath_nodes() {
    let h = harness(state_with("wires", small_graph()));
    let shapes = painted(&h);
    let last_wire = shapes
        .iter()
        .rposition(|s| matches!(s, egui::Shape::CubicBezier(_)))
        .expect("the sphere's wire is painted");
    // A node body: the widget's dark grey fill.
    let body = egui::Color32::from_rgb(0x3f, 0x3f, 0x3f);
    let first_node = shapes
        .iter()
        .position(|s| matches!(s, egui::Shape::Rect(r) if r.fill == body))
        .expect("node bodies are painted");
    assert!(
        last_wire < first_node,
        "wire shape {last_wire} is painted after node shape {first_node}"
    );
}

#[test]
fn the_wheel_zooms_about_the_pointer() {
    let mut h = harness(state_with("wheel", small_graph()));
    let p = h.state().view.rect().center() + egui::vec2(-260.0, -170.0);
    h.hover_at(p);
    h.step();
    let under = h.state().view.model_pos(p);
    let z0 = h.state().view.zoom();
    for delta in [-120.0, 200.0] {
        h.event(egui::Event::MouseWheel {
            unit: egui::MouseWheelUnit::Point,
            delta: egui::vec2(0.0, delta),
            phase: egui::TouchPhase::Move,
            modifiers: egui::Modifiers::NONE,
        });
        h.run();
        let z = h.state().view.zoom();
        assert!((z - z0).abs() > 0.05, "the wheel zoomed ({z0} -> {z})");
        let now = h.state().view.screen_pos(under);
        assert!(
            now.distance(p) < 1.0,
            "the graph point under the pointer moved from {p:?} to {now:?}"
        );
    }
}

#[test]
fn presets_are_stored_and_arranged_without_overlap() {
    // CASCADES_WRITE_LAYOUT=1 writes the arranged positions into graphs/*.ron (pos only).
    let write = std::env::var_os("CASCADES_WRITE_LAYOUT").is_some();
    for path in presets() {
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        let g = graph::load(&path).unwrap();
        let n = g.nodes.len();
        let mut h = window_harness(state_with(&format!("layout-{name}"), g));
        let shipped = h.state().view.node_rects();
        assert_eq!(shipped.len(), n, "{name}: every node is drawn");
        if !write {
            assert_eq!(overlaps(&shipped), vec![], "{name} as shipped overlaps");
        }
        {
            let app = h.state_mut();
            app.view.arrange(&mut app.state).unwrap();
        }
        h.run();
        // One undo step (none where the stored layout is already the arranged one).
        assert!(h.state().state.undo_len() <= 1, "{name}: one undo step");
        let arranged = h.state().view.node_rects();
        assert_eq!(arranged.len(), n);
        assert_eq!(overlaps(&arranged), vec![], "{name} arranged overlaps");
        if write {
            let st = &h.state().state;
            let text = std::fs::read_to_string(&path).unwrap();
            let mut out = String::new();
            for line in text.lines() {
                let id = line
                    .trim_start()
                    .strip_prefix("(id: ")
                    .and_then(|r| r.split(',').next())
                    .and_then(|i| i.parse::<u32>().ok());
                let pos = id.and_then(|i| st.graph.nodes.get(&NodeId(i))?.pos);
                match (pos, line.find("pos: (")) {
                    (Some(p), Some(at)) => {
                        let end = at + line[at..].find(')').unwrap() + 1;
                        out.push_str(&line[..at]);
                        out.push_str(&format!("pos: ({:?}, {:?})", p[0], p[1]));
                        out.push_str(&line[end..]);
                    }
                    _ => out.push_str(line),
                }
                out.push('\n');
            }
            std::fs::write(&path, out).unwrap();
        }
    }
}

#[test]
fn param_values_are_strong_text_on_the_node_body() {
    let h = harness(state_with("contrast", small_graph()));
    let node = node_screen_rect(&h, SPHERE);
    let body = egui::Color32::from_rgb(0x3f, 0x3f, 0x3f);
    let values: Vec<(String, egui::Color32)> = painted(&h)
        .into_iter()
        .filter_map(|s| match s {
            egui::Shape::Text(t) if node.contains(t.pos) => {
                let text = t.galley.job.text.clone();
                text.parse::<f32>().ok()?;
                let section = t.galley.job.sections.first()?.format.color;
                let color =
                    t.override_text_color
                        .unwrap_or(if section == egui::Color32::PLACEHOLDER {
                            t.fallback_color
                        } else {
                            section
                        });
                Some((text, color))
            }
            _ => None,
        })
        .collect();
    assert!(
        values.iter().any(|(t, _)| t.parse::<f32>() == Ok(0.8)),
        "the radius value is painted: {values:?}"
    );
    for (text, color) in values {
        let c = contrast(color, body);
        assert!(
            c >= 4.5,
            "'{text}' in {color:?}: contrast {c:.2} on the body"
        );
    }
}

#[test]
fn a_dragged_wire_marks_refused_sockets_and_says_why_before_the_drop() {
    let mut g = small_graph();
    let t = g.add("transform");
    g.nodes.get_mut(&t).unwrap().pos = Some([40.0, 520.0]);
    let mut h = harness(state_with("refuse", g.clone()));
    let from = socket(&h, t, "p", true);
    let to = socket(&h, OUTPUT, "density", false);
    // Over the input's row, short of its socket (which the widget lights white when near).
    let row = label_in_node(&h, OUTPUT, "density").center();
    press_and_move(&mut h, from, row, 3);
    let notice = h.state().state.current_notice().map(str::to_owned);
    let notice = notice.expect("the status line says why before the drop");
    assert!(notice.contains("types differ"), "{notice}");
    // The density socket is red; the sphere's vec3 input, which would take it, is not.
    let red = egui::Color32::from_rgb(150, 30, 30);
    let circle_at = |h: &Harness<'_, EditorApp>, at: egui::Pos2| {
        painted(h)
            .into_iter()
            .filter_map(|s| match s {
                egui::Shape::Circle(c) if c.center.distance(at) < 6.0 => Some(c.fill),
                _ => None,
            })
            .collect::<Vec<_>>()
    };
    assert!(circle_at(&h, to).contains(&red), "{:?}", circle_at(&h, to));
    let sphere_p = socket(&h, SPHERE, "p", false);
    assert!(!circle_at(&h, sphere_p).contains(&red));
    release(&mut h, to);
    assert_eq!(
        h.state().state.graph.edges,
        g.edges,
        "nothing was connected"
    );
    assert!(
        circle_at(&h, to).iter().all(|c| *c != red),
        "red only while dragging"
    );

    // A cycle names both ends by node id and port.
    let mut g = Graph::new("cycle");
    let a = g.add("add");
    let b = g.add("add");
    let o = g.add("density_output");
    g.nodes.get_mut(&a).unwrap().pos = Some([40.0, 40.0]);
    g.nodes.get_mut(&b).unwrap().pos = Some([340.0, 40.0]);
    g.nodes.get_mut(&o).unwrap().pos = Some([640.0, 40.0]);
    g.connect(PortRef::new(a, "sum"), PortRef::new(b, "a"));
    g.connect(PortRef::new(b, "sum"), PortRef::new(o, "density"));
    let mut st = EditorState::new(registry(), shaders(), config("cycle", None));
    st.set_document(g.clone(), None);
    let mut h = harness(st);
    let from = socket(&h, b, "sum", true);
    let to = socket(&h, a, "a", false);
    press_and_move(&mut h, from, to, 3);
    let notice = h
        .state()
        .state
        .current_notice()
        .unwrap_or_default()
        .to_owned();
    assert!(
        notice.contains("cycle") && notice.contains("#1.sum") && notice.contains("#0.a"),
        "{notice}"
    );
    release(&mut h, to);
    assert_eq!(h.state().state.graph.edges, g.edges);
}

/// A click whose press and release arrive in the same frame (`Harness::event` would give
/// each event a frame of its own).
fn quick_click(h: &mut Harness<'_, EditorApp>, at: egui::Pos2) {
    h.hover_at(at);
    h.step();
    for pressed in [true, false] {
        h.input_mut().events.push(egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
    }
    h.step();
    h.run();
}

#[test]
fn a_click_within_one_frame_selects_and_presses() {
    let mut h = harness(state_with("quick", small_graph()));
    let title = label_in_node(&h, BOX, "Box").center();
    quick_click(&mut h, title);
    assert_eq!(h.state().state.selection, vec![BOX], "the node is selected");
    let eye = label_in_node(&h, SPHERE, "👁").center();
    quick_click(&mut h, eye);
    let preview = h.state().state.preview.as_ref().map(|p| p.node);
    assert_eq!(preview, Some(SPHERE), "the preview button was pressed");
}
