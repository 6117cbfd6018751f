//! Subgraphs without a GPU: grouping and ungrouping as inverse commands, exposed params,
//! refusal of a subgraph that contains itself, the format version 2 -> 3 migration, the
//! library subgraphs' files, and codegen (each subgraph emitted once, params per use).

mod common;

use cascades::compile;
use cascades::graph::{self, subgraph, Command, Graph, NodeId, PortRef};
use cascades::nodes::{NodeRegistry, ParamValue};
use common::*;
use std::collections::BTreeSet;
use std::path::Path;

fn port(n: u32, p: &str) -> PortRef {
    PortRef::new(NodeId(n), p)
}

/// A sphere and a box, unioned, warped by a transform: the union and the box get grouped.
fn sample() -> Graph {
    let mut g = Graph::new("sample");
    g.settings.dims = [32, 32, 32];
    let t = g.add("transform"); // 0
    let s = g.add("sphere"); // 1
    let b = g.add("box"); // 2
    let u = g.add("smooth_union"); // 3
    let out = g.add("density_output"); // 4
    for (i, id) in [t, s, b, u, out].iter().enumerate() {
        g.nodes.get_mut(id).unwrap().pos = Some([i as f32 * 200.0, 0.0]);
    }
    g.nodes
        .get_mut(&s)
        .unwrap()
        .params
        .insert("radius".into(), ParamValue::Scalar(0.6));
    g.connect(port(0, "p"), port(1, "p"));
    g.connect(port(0, "p"), port(2, "p"));
    g.connect(port(1, "d"), port(3, "a"));
    g.connect(port(2, "d"), port(3, "b"));
    g.connect(port(3, "union"), port(4, "density"));
    let _ = (t, b, u, out);
    g
}

fn selection(ids: &[u32]) -> BTreeSet<NodeId> {
    ids.iter().map(|i| NodeId(*i)).collect()
}

#[test]
fn group_and_ungroup_are_single_undoable_commands() {
    let reg = registry();
    let g0 = sample();
    let mut g = g0.clone();
    let grouping = subgraph::group(&g, &reg, &selection(&[2, 3]), "blob", "Blob").unwrap();
    // The crossing wires became ports named after the ports they came from.
    let names = |v: Vec<&str>| v.into_iter().map(str::to_owned).collect::<Vec<_>>();
    let inputs: Vec<String> = grouping.def.inputs.iter().map(|i| i.name.clone()).collect();
    let outputs: Vec<String> = grouping
        .def
        .outputs
        .iter()
        .map(|o| o.name.clone())
        .collect();
    assert_eq!(
        inputs,
        names(vec!["p", "a"]),
        "transform.p -> p, sphere.d -> a"
    );
    assert_eq!(outputs, names(vec!["union"]));
    let undo = g.apply(grouping.command).unwrap();
    assert_eq!(g.groups.len(), 1);
    assert!(!g.nodes.contains_key(&NodeId(2)) && !g.nodes.contains_key(&NodeId(3)));
    assert_eq!(g.nodes[&grouping.instance].kind, "blob");
    assert!(graph::validate(&g, &reg).iter().all(|d| !d.is_error()));
    // One undo step restores the graph exactly.
    let mut back = g.clone();
    back.apply(undo).unwrap();
    assert_eq!(back.nodes, g0.nodes);
    assert_eq!(back.edges, g0.edges);
    assert!(back.groups.is_empty());

    // Ungroup puts the nodes back (new ids), wired the same way: the same WGSL behaviour.
    let u = subgraph::ungroup(&g, &reg, grouping.instance).unwrap();
    let mut flat = g.clone();
    let undo_ungroup = flat.apply(u.command).unwrap();
    assert_eq!(u.nodes.len(), 2);
    assert_eq!(flat.nodes.len(), g0.nodes.len());
    let kinds = |g: &Graph| {
        let mut k: Vec<String> = g.nodes.values().map(|n| n.kind.clone()).collect();
        k.sort();
        k
    };
    assert_eq!(kinds(&flat), kinds(&g0));
    assert_eq!(flat.edges.len(), g0.edges.len());
    let mut again = flat.clone();
    again.apply(undo_ungroup).unwrap();
    assert_eq!(again.nodes, g.nodes);
    assert_eq!(again.edges, g.edges);
}

#[test]
fn grouping_refuses_outputs_and_empty_selections() {
    let reg = registry();
    let g = sample();
    let err = subgraph::group(&g, &reg, &selection(&[3, 4]), "x", "X")
        .err()
        .unwrap();
    assert!(err.contains("cannot go inside a group"), "{err}");
    assert!(subgraph::group(&g, &reg, &BTreeSet::new(), "x", "X").is_err());
}

#[test]
fn exposed_params_feed_the_nodes_inside_per_use() {
    let reg = registry();
    let lib = shaders();
    let mut g = sample();
    let grouping = subgraph::group(&g, &reg, &selection(&[1, 3]), "blob", "Blob").unwrap();
    g.apply(grouping.command).unwrap();
    let def = g.group("blob").unwrap().clone();
    let exposed = subgraph::expose(&def, &reg, NodeId(1), "radius", "radius").unwrap();
    assert_eq!(
        exposed.params[0].default,
        ParamValue::Scalar(0.6),
        "the node's value"
    );
    g.apply(Command::SetGroup {
        id: "blob".into(),
        def: Some(Box::new(exposed)),
    })
    .unwrap();
    // Exposing the same param twice is refused.
    assert!(subgraph::expose(g.group("blob").unwrap(), &reg, NodeId(1), "radius", "r").is_err());

    let c = compile::compile(&g, &reg, &lib).unwrap();
    let inst = grouping.instance;
    let slot = c
        .layout
        .slots
        .iter()
        .find(|s| s.path == vec![inst] && s.node == NodeId(1) && s.param == "radius")
        .expect("the inner radius has a slot under the group node")
        .slot;
    assert_eq!(c.layout.fill(&g, &reg, 0.0)[slot as usize][0], 0.6);
    // A value set on the group node is what the node inside reads; no recompile needed.
    g.apply(Command::SetParam {
        node: inst,
        name: "radius".into(),
        value: Some(ParamValue::Scalar(0.25)),
    })
    .unwrap();
    assert_eq!(c.layout.fill(&g, &reg, 0.0)[slot as usize][0], 0.25);
    // Ungrouping bakes the group node's value into the node.
    let u = subgraph::ungroup(&g, &reg, inst).unwrap();
    g.apply(u.command).unwrap();
    let sphere = g.nodes.values().find(|n| n.kind == "sphere").unwrap();
    assert_eq!(sphere.params["radius"], ParamValue::Scalar(0.25));
}

#[test]
fn a_subgraph_is_one_function_whatever_the_number_of_uses() {
    let reg = registry();
    let lib = shaders();
    let g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    let mut many = g.clone();
    // Ten more uses of the octaves, summed.
    let sum = many.add("sum");
    let out = many
        .nodes
        .values()
        .find(|n| n.kind == "density_output")
        .unwrap()
        .id;
    let old = many
        .edge_into(&PortRef::new(out, "density"))
        .unwrap()
        .from
        .clone();
    many.connect(old, PortRef::new(sum, "a"));
    for i in 1..=10 {
        let o = many.add("rotated_octaves");
        let name = cascades::nodes::variadic_port_name(i);
        many.connect(PortRef::new(o, "d"), PortRef::new(sum, &name));
    }
    many.connect(PortRef::new(sum, "sum"), PortRef::new(out, "density"));
    let c1 = compile::compile(&g, &reg, &lib).unwrap();
    let c11 = compile::compile(&many, &reg, &lib).unwrap();
    let fns = |c: &compile::CompiledGraph| c.code.matches("fn subgraph_rotated_octaves(").count();
    assert_eq!(fns(&c1), 1);
    assert_eq!(fns(&c11), 1);
    // Each use has its own block of slots (4 octaves x 4 params).
    assert_eq!(c11.layout.slot_count - c1.layout.slot_count, 10 * 16);
}

#[test]
fn a_subgraph_that_contains_itself_is_refused_with_the_chain() {
    let reg = registry();
    let mut g = sample();
    let a = subgraph::group(&g, &reg, &selection(&[1, 3]), "ring_a", "Ring A").unwrap();
    g.apply(a.command).unwrap();
    let b = subgraph::group(&g, &reg, &BTreeSet::from([a.instance]), "ring_b", "Ring B").unwrap();
    g.apply(b.command).unwrap();
    // Make ring_a use ring_b: a > b > a.
    let mut def = g.group("ring_a").unwrap().clone();
    def.graph
        .as_mut()
        .unwrap()
        .nodes
        .push(cascades::nodes::SubgraphNode {
            id: 99,
            kind: "ring_b".into(),
            params: Default::default(),
            pos: None,
            muted: false,
        });
    g.apply(Command::SetGroup {
        id: "ring_a".into(),
        def: Some(Box::new(def)),
    })
    .unwrap();
    let diags = graph::validate(&g, &reg);
    let msg = diags
        .iter()
        .find(|d| d.message.contains("contains itself"))
        .unwrap_or_else(|| panic!("{diags:?}"));
    assert!(
        msg.message.contains("ring_b > ring_a > ring_b"),
        "{}",
        msg.message
    );
    let err = compile::compile(&g, &reg, &shaders())
        .unwrap_err()
        .to_string();
    assert!(err.contains("contains itself"), "{err}");
    assert!(subgraph::flatten(&g, &reg).is_err());
}

#[test]
fn library_subgraphs_with_a_cycle_or_a_bad_body_are_reported_and_skipped() {
    let dir = temp_dir("bad-library");
    let cat = dir.join("basis");
    std::fs::create_dir_all(&cat).unwrap();
    let file = |id: &str, inner: &str| {
        format!(
            r#"(id: "{id}", title: "{id}", category: "basis", doc: "",
               outputs: [(name: "d", ty: Scalar)],
               graph: (nodes: [(id: 0, type: "{inner}"), (id: 1, type: "group_output")],
                       edges: [(0, "d", 1, "d")]))"#
        )
    };
    std::fs::write(cat.join("loop_a.ron"), file("loop_a", "loop_b")).unwrap();
    std::fs::write(cat.join("loop_b.ron"), file("loop_b", "loop_a")).unwrap();
    std::fs::write(cat.join("typo.ron"), file("typo", "spehre")).unwrap();
    std::fs::write(cat.join("fine.ron"), file("fine", "sphere")).unwrap();
    std::fs::write(cat.join("broken.ron"), "(id: \"broken\",\n  title: 3)").unwrap();
    let loaded = cascades::load_nodes(&cascades::LibrarySources {
        nodes_dir: Some(root().join("nodes")),
        shaders_dir: None,
        user_nodes_dirs: vec![dir.clone()],
    })
    .unwrap();
    let problems = loaded.problems.join("\n");
    assert!(problems.contains("loop_a > loop_b > loop_a"), "{problems}");
    assert!(
        problems.contains("typo.ron: node 'typo'") && problems.contains("spehre"),
        "{problems}"
    );
    assert!(problems.contains("broken.ron:2:"), "{problems}");
    assert!(loaded.registry.get("fine").is_some());
    assert!(loaded.registry.get("typo").is_none());

    // A graph that uses a skipped type still loads; the node is unknown and marked.
    let text = r#"(version: 3, nodes: [(id: 0, type: "typo"), (id: 1, type: "sphere"),
                   (id: 2, type: "density_output")], edges: [(1, "d", 2, "density")])"#;
    let g = graph::parse(text, Path::new("uses.ron")).unwrap();
    let diags = graph::validate(&g, &loaded.registry);
    assert!(diags
        .iter()
        .any(|d| d.message.contains("unknown node type 'typo'")));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn version_2_files_migrate_and_groups_round_trip_byte_for_byte() {
    let reg = registry();
    let v2 = r#"(version: 2, name: "old", nodes: [(id: 0, type: "sphere"), (id: 1, type: "density_output")],
                 edges: [(0, "d", 1, "density")])"#;
    let g = graph::parse(v2, Path::new("old.ron")).unwrap();
    let text = graph::to_ron_with(&g, &reg);
    assert!(text.contains(&format!("version: {},", graph::FORMAT_VERSION)));
    assert_eq!(graph::FORMAT_VERSION, 3);

    let mut g = sample();
    let grouping = subgraph::group(&g, &reg, &selection(&[1, 2, 3]), "blob", "Blob").unwrap();
    g.apply(grouping.command).unwrap();
    let text = graph::to_ron_with(&g, &reg);
    assert!(text.contains("    groups: ["), "{text}");
    let back = graph::parse(&text, Path::new("g.ron")).unwrap();
    assert_eq!(back.groups.len(), 1);
    assert_eq!(graph::to_ron_with(&back, &reg), text);
    // An unknown type inside a group survives the round trip too.
    let odd = text.replace("\"sphere\"", "\"future_sphere\"");
    let back = graph::parse(&odd, Path::new("g.ron")).unwrap();
    assert_eq!(graph::to_ron_with(&back, &reg), odd);
    let err = compile::compile(&back, &reg, &shaders())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("inside 'Blob'") && err.contains("future_sphere"),
        "{err}"
    );
}

#[test]
fn library_subgraph_files_are_in_canonical_form() {
    let reg = registry();
    for id in ["rotated_octaves", "pillar_field", "wet_moss_rock"] {
        let def = reg.get(id).unwrap_or_else(|| panic!("{id} is shipped"));
        assert!(def.is_subgraph());
        let text = std::fs::read_to_string(&def.source).unwrap();
        let written = graph::def_to_ron(def, &reg, "");
        assert_eq!(
            written.trim_end(),
            text.trim_end(),
            "{}",
            def.source.display()
        );
        assert!(graph::validate_subgraph(def, &reg).is_empty());
    }
    // `cascades.ron` reads as the seed's formula: basis shapes, the octaves, the material.
    let g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    for kind in ["pillar_field", "rotated_octaves", "wet_moss_rock"] {
        assert!(g.nodes.values().any(|n| n.kind == kind), "{kind}");
    }
}

#[test]
fn flattening_gives_a_graph_without_groups_that_compiles() {
    let reg = registry();
    let lib = shaders();
    for path in presets() {
        let g = graph::load(&path).unwrap();
        let flat = subgraph::flatten(&g, &reg).unwrap();
        assert!(flat.groups.is_empty());
        assert!(flat
            .nodes
            .values()
            .all(|n| !reg.get(&n.kind).is_some_and(|d| d.is_subgraph())));
        compile::compile(&flat, &reg, &lib).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
}

#[test]
fn check_and_export_work_on_graphs_with_local_and_library_subgraphs() {
    let reg = registry();
    let dir = temp_dir("subgraph-cli");
    let mut g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    let sel: BTreeSet<NodeId> = g
        .nodes
        .values()
        .filter(|n| ["negative_channel", "outer_wall"].contains(&n.kind.as_str()))
        .map(|n| n.id)
        .collect();
    let grouping = subgraph::group(&g, &reg, &sel, "walls", "Walls").unwrap();
    g.apply(grouping.command).unwrap();
    let file = dir.join("grouped.ron");
    graph::save_with(&g, &reg, &file).unwrap();
    let f = file.to_str().unwrap();
    let out = cascades(&["check", f]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let shaders_dir = dir.join("shaders");
    let out = cascades(&["export", f, "--out", shaders_dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let wgsl: String = std::fs::read_dir(&shaders_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "wgsl"))
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect();
    assert!(
        wgsl.contains("fn subgraph_walls("),
        "exports carry the local group"
    );
    assert!(
        wgsl.contains("fn subgraph_rotated_octaves("),
        "and the library ones"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_naga_error_inside_a_group_names_the_node_inside_and_marks_the_group_node() {
    let mut reg = registry();
    let lib = shaders();
    // A node type whose body does not type-check, used only inside a group.
    let bad = NodeRegistry::parse_def(
        Path::new("nodes/basis/bad_body.ron"),
        r#"(id: "bad_body", title: "Bad Body", category: "basis", doc: "",
            outputs: [(name: "d", ty: Scalar)], body: "return vec3<f32>(1.0);")"#,
    )
    .unwrap();
    reg.insert(bad).unwrap();
    let mut g = sample();
    g.nodes.get_mut(&NodeId(2)).unwrap().kind = "bad_body".into();
    g.edges.retain(|e| e.to.node != NodeId(2));
    let grouping = subgraph::group(&g, &reg, &selection(&[2, 3]), "blob", "Blob").unwrap();
    g.apply(grouping.command).unwrap();
    let err = compile::compile(&g, &reg, &lib).unwrap_err();
    assert_eq!(err.node(), Some(grouping.instance), "{err}");
    let msg = err.to_string();
    assert!(msg.contains("inside 'Blob', node #2 'Bad Body'"), "{msg}");
    assert_eq!(err.inner(), Some(&("blob".to_owned(), NodeId(2))));
}
