//! The compiler: every node type alone, deterministic WGSL with params in the buffer, exact-WGSL
//! snapshots, naga errors on the node, validation messages, and random well-typed graphs.

mod common;

use cascades::compile::{self, CompileError};
use cascades::graph::{self, Graph, NodeId, PortRef};
use cascades::nodes::{NodeRegistry, NodeRole, ParamValue, PortType};
use common::*;
use proptest::prelude::*;

/// A minimal graph around one node of type `kind`: required inputs fed by constants of the
/// right type, and its first output routed to an output node.
fn alone(reg: &NodeRegistry, kind: &str) -> Graph {
    let def = reg.get(kind).unwrap();
    let mut g = Graph::new(format!("alone-{kind}"));
    g.settings.dims = [32, 32, 32];
    let id = g.add(kind);
    for input in def.inputs.iter().filter(|i| i.default.is_none()) {
        let (src, port) = match input.ty {
            PortType::Scalar => ("constant", "value_out"),
            PortType::Vec3 => ("constant_vec3", "value_out"),
            PortType::Color => ("color", "color_out"),
            PortType::Vec2 => panic!("no vec2 source node for {kind}"),
        };
        let c = g.add(src);
        g.connect(PortRef::new(c, port), PortRef::new(id, &input.name));
    }
    match def.role {
        NodeRole::DensityOutput => {}
        NodeRole::MaterialOutput => {
            let d = g.add("density_output");
            let c = g.add("constant");
            g.connect(PortRef::new(c, "value_out"), PortRef::new(d, "density"));
        }
        NodeRole::Function | NodeRole::Reroute => {
            let out = &def.outputs[0];
            let d = g.add("density_output");
            match out.ty {
                PortType::Scalar => {
                    g.connect(PortRef::new(id, &out.name), PortRef::new(d, "density"))
                }
                PortType::Vec3 => {
                    let l = g.add("length");
                    g.connect(PortRef::new(id, &out.name), PortRef::new(l, "v"));
                    g.connect(PortRef::new(l, "len"), PortRef::new(d, "density"));
                }
                PortType::Color => {
                    let m = g.add("material_output");
                    g.connect(PortRef::new(id, &out.name), PortRef::new(m, "albedo"));
                    let c = g.add("constant");
                    g.connect(PortRef::new(c, "value_out"), PortRef::new(d, "density"));
                }
                PortType::Vec2 => panic!("no vec2 consumer for {kind}"),
            }
        }
        NodeRole::GroupInput | NodeRole::GroupOutput => {
            panic!("{kind}: group ports live only inside subgraphs")
        }
    }
    g
}

#[test]
fn every_node_type_compiles_alone() {
    let reg = registry();
    let lib = shaders();
    for def in reg.iter() {
        let g = alone(&reg, &def.id);
        let c = compile::compile(&g, &reg, &lib)
            .unwrap_or_else(|e| panic!("{} ({}): {e}", def.id, def.source.display()));
        if def.role == NodeRole::Function {
            let name = if def.is_subgraph() {
                def.subgraph_fn_name()
            } else {
                def.fn_name()
            };
            assert!(c.code.contains(&format!("fn {name}(")), "{}", def.id);
        }
    }
}

#[test]
fn output_is_deterministic_and_params_live_in_the_buffer() {
    let reg = registry();
    let lib = shaders();
    let mut g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    let a = compile::compile(&g, &reg, &lib).unwrap();
    let b = compile::compile(&g, &reg, &lib).unwrap();
    assert_eq!(a.library, b.library);
    let helix = g.nodes.values().find(|n| n.kind == "helix").unwrap().id;
    let field = g
        .nodes
        .values()
        .find(|n| n.kind == "pillar_field")
        .unwrap()
        .id;
    let before = a.layout.fill(&g, &reg, 0.0);
    g.apply(graph::Command::SetParam {
        node: helix,
        name: "freq".into(),
        value: Some(ParamValue::Scalar(0.9)),
    })
    .unwrap();
    // The Pillar Field's exposed `roam` sets the roam of its three pillars.
    g.apply(graph::Command::SetParam {
        node: field,
        name: "roam".into(),
        value: Some(ParamValue::Scalar(0.5)),
    })
    .unwrap();
    let c = compile::compile(&g, &reg, &lib).unwrap();
    assert_eq!(
        a.library, c.library,
        "a param edit must not change the WGSL"
    );
    let after = c.layout.fill(&g, &reg, 0.0);
    let slot = c.layout.slot_of(helix, "freq").unwrap() as usize;
    assert_ne!(before[slot], after[slot]);
    assert_eq!(after[slot][0], 0.9);
    let roams: Vec<f32> = c
        .layout
        .slots
        .iter()
        .filter(|s| s.path == vec![field] && s.param == "roam")
        .map(|s| after[s.slot as usize][0])
        .collect();
    assert_eq!(roams, vec![0.5; 3]);
    assert_eq!(after[0][0], g.settings.seed as f32);
}

/// The slots `density` reads are the globals (the seed) and the params of the nodes feeding the
/// Density Output (a group node's whole block), none of the material's: an edit of the
/// material's params gives the same density, one of the density's does not.
#[test]
fn the_density_reads_the_globals_and_its_own_nodes_params_only() {
    let reg = registry();
    let lib = shaders();
    let mut g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    let c = compile::compile(&g, &reg, &lib).unwrap();
    let read = |slot: u32| c.density_slots.iter().any(|r| r.contains(&slot));
    let of_kind = |kind: &str| g.nodes.values().find(|n| n.kind == kind).unwrap().id;
    let (helix, octaves, rock) = (
        of_kind("helix"),
        of_kind("rotated_octaves"),
        of_kind("wet_moss_rock"),
    );
    assert!(read(0), "the seed");
    assert!(read(c.layout.slot_of(helix, "freq").unwrap()));
    let inside = |group| {
        c.layout
            .slots
            .iter()
            .filter(move |s| s.path.first() == Some(&group))
    };
    assert!(inside(octaves).count() > 0 && inside(octaves).all(|s| read(s.slot)));
    assert!(inside(rock).count() > 0 && inside(rock).all(|s| !read(s.slot)));
    // Sorted, apart and within the buffer.
    assert!(c.density_slots.windows(2).all(|w| w[0].end < w[1].start));
    assert!(c
        .density_slots
        .iter()
        .all(|r| r.start < r.end && r.end <= c.layout.slot_count));

    let before = c.layout.fill(&g, &reg, 0.0);
    let moss = &reg.get("wet_moss_rock").unwrap().params[0];
    let value = g.nodes[&rock]
        .param(reg.get("wet_moss_rock").unwrap(), &moss.name)
        .unwrap();
    let mut moved = value.components().to_vec();
    moved[0] += 0.25;
    g.apply(graph::Command::SetParam {
        node: rock,
        name: moss.name.clone(),
        value: Some(ParamValue::from_components(&moved)),
    })
    .unwrap();
    let shaded = c.layout.fill(&g, &reg, 0.0);
    assert_ne!(before, shaded);
    assert!(c.same_density(&before, &shaded));
    g.apply(graph::Command::SetParam {
        node: helix,
        name: "freq".into(),
        value: Some(ParamValue::Scalar(0.9)),
    })
    .unwrap();
    assert!(!c.same_density(&before, &c.layout.fill(&g, &reg, 0.0)));
    assert!(!c.same_density(&before, &before[1..]), "another layout");
}

/// The probes read the globals and the params of the probed nodes and what feeds them, and a
/// probe of the material side the density's too (its thumbnail is shaded by the surface
/// normal): a probe of the density's nodes alone reads none of the material's.
#[test]
fn the_probes_read_their_nodes_params_and_the_density_for_the_material_side() {
    let reg = registry();
    let lib = shaders();
    let g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    let of_kind = |kind: &str| g.nodes.values().find(|n| n.kind == kind).unwrap().id;
    let (helix, rock) = (of_kind("helix"), of_kind("wet_moss_rock"));
    let probing = |probes: Vec<NodeId>| {
        let opts = compile::CompileOptions {
            probes,
            ..Default::default()
        };
        compile::compile_with(&g, &reg, &lib, &opts).unwrap()
    };
    let none = probing(Vec::new());
    assert!(none.probe_slots.is_empty());
    let c = probing(vec![helix]);
    let read = |slot: u32| c.probe_slots.iter().any(|r| r.contains(&slot));
    let helix_freq = c.layout.slot_of(helix, "freq").unwrap();
    let inside = |group| {
        c.layout
            .slots
            .iter()
            .filter(move |s| s.path.first() == Some(&group))
    };
    assert!(read(0) && read(helix_freq));
    assert!(inside(rock).all(|s| !read(s.slot)), "the material's");
    let mut others = c
        .layout
        .slots
        .iter()
        .filter(|s| s.node != helix && s.path.is_empty());
    assert!(
        others.clone().count() > 0 && others.all(|s| !read(s.slot)),
        "other nodes'"
    );

    let c = probing(vec![rock]);
    let read = |slot: u32| c.probe_slots.iter().any(|r| r.contains(&slot));
    assert!(inside(rock).all(|s| read(s.slot)));
    assert!(
        read(c.layout.slot_of(helix, "freq").unwrap()),
        "the normal's density"
    );
    assert_eq!(
        c.probe_slots,
        merge(
            &c.density_slots,
            &inside(rock).map(|s| s.slot).collect::<Vec<_>>()
        )
    );
}

/// `ranges` with `slots` added, as the compiler merges them.
fn merge(ranges: &[std::ops::Range<u32>], slots: &[u32]) -> Vec<std::ops::Range<u32>> {
    let mut all: Vec<u32> = ranges
        .iter()
        .flat_map(|r| r.clone())
        .chain(slots.iter().copied())
        .collect();
    all.sort_unstable();
    all.dedup();
    let mut out: Vec<std::ops::Range<u32>> = Vec::new();
    for s in all {
        match out.last_mut() {
            Some(r) if r.end == s => r.end += 1,
            _ => out.push(s..s + 1),
        }
    }
    out
}

#[test]
fn only_nodes_feeding_an_output_are_emitted() {
    let reg = registry();
    let mut g = alone(&reg, "sphere");
    let stray = g.add("torus");
    let c = compile::compile(&g, &reg, &shaders()).unwrap();
    assert!(!c.live.contains(&stray));
    assert!(!c.code.contains("fn node_torus"));
}

#[test]
fn snapshot_sphere() {
    let reg = registry();
    let g = alone(&reg, "sphere");
    insta::assert_snapshot!(compile::compile(&g, &reg, &shaders()).unwrap().code);
}

#[test]
fn snapshot_warped_pillar_with_material() {
    let reg = registry();
    let mut g = Graph::new("warped pillar");
    let w = g.add("domain_warp");
    let p = g.add("pillar");
    let s = g.add("shelves");
    let add = g.add("add");
    let out = g.add("density_output");
    let tri = g.add("triplanar");
    let wet = g.add("wetness_response");
    let mat = g.add("material_output");
    g.connect(PortRef::new(w, "p"), PortRef::new(p, "p"));
    g.connect(PortRef::new(p, "d"), PortRef::new(add, "a"));
    g.connect(PortRef::new(s, "d"), PortRef::new(add, "b"));
    g.connect(PortRef::new(add, "sum"), PortRef::new(out, "density"));
    g.connect(PortRef::new(tri, "color"), PortRef::new(wet, "albedo"));
    g.connect(PortRef::new(wet, "wet_albedo"), PortRef::new(mat, "albedo"));
    g.connect(
        PortRef::new(wet, "wet_specular"),
        PortRef::new(mat, "specular"),
    );
    g.connect(PortRef::new(tri, "height"), PortRef::new(mat, "bump"));
    insta::assert_snapshot!(compile::compile(&g, &reg, &shaders()).unwrap().code);
}

#[test]
fn snapshot_preview_of_a_node() {
    let reg = registry();
    let mut g = alone(&reg, "sphere");
    let t = g.add("twist");
    let b = g.add("box");
    g.connect(PortRef::new(t, "p"), PortRef::new(b, "p"));
    let opts = compile::CompileOptions {
        density_from: Some(PortRef::new(b, "d")),
        ..Default::default()
    };
    insta::assert_snapshot!(
        compile::compile_with(&g, &reg, &shaders(), &opts)
            .unwrap()
            .code
    );
}

#[test]
fn naga_errors_land_on_the_node() {
    let mut reg = registry();
    let text = r#"(id: "broken", title: "Broken", category: "math", doc: "bad body",
        inputs: [(name: "a", ty: Scalar)], outputs: [(name: "r", ty: Scalar)],
        body: "return a + vec2<f32>(1.0);")"#;
    reg.insert(
        NodeRegistry::parse_def(std::path::Path::new("nodes/math/broken.ron"), text).unwrap(),
    )
    .unwrap();
    let mut g = alone(&reg, "sphere");
    let sphere = g.nodes.values().find(|n| n.kind == "sphere").unwrap().id;
    let out = g
        .nodes
        .values()
        .find(|n| n.kind == "density_output")
        .unwrap()
        .id;
    let broken = g.add("broken");
    g.connect(PortRef::new(sphere, "d"), PortRef::new(broken, "a"));
    g.connect(PortRef::new(broken, "r"), PortRef::new(out, "density"));
    match compile::compile(&g, &reg, &shaders()) {
        Err(CompileError::Wgsl {
            node: Some((id, title)),
            message,
            ..
        }) => {
            assert_eq!(id, broken);
            assert_eq!(title, "Broken");
            assert!(!message.is_empty());
        }
        other => panic!("expected a WGSL error on the Broken node, got {other:?}"),
    }
}

#[test]
fn validation_names_nodes_and_ports() {
    let reg = registry();
    let lib = shaders();
    let errors = |g: &Graph| match compile::compile(g, &reg, &lib) {
        Err(CompileError::Invalid(d)) => d
            .iter()
            .map(|d| d.to_string())
            .collect::<Vec<_>>()
            .join("\n"),
        Err(e) => panic!("unexpected {e}"),
        Ok(_) => panic!("compiled"),
    };
    // Type mismatch: a vec3 into a scalar input.
    let mut g = alone(&reg, "sphere");
    let out = NodeId(1);
    let pos = g.add("position");
    g.connect(PortRef::new(pos, "p"), PortRef::new(out, "density"));
    let e = errors(&g);
    assert!(e.contains("node #1 'Density Output', 'density': type mismatch: input is scalar but node #2 'Position' output 'p' is vec3"), "{e}");
    // Cycle.
    let mut g = Graph::new("cycle");
    let a = g.add("add");
    let b = g.add("scale");
    let o = g.add("density_output");
    g.connect(PortRef::new(a, "sum"), PortRef::new(b, "a"));
    g.connect(PortRef::new(b, "scaled"), PortRef::new(a, "a"));
    g.connect(PortRef::new(a, "sum"), PortRef::new(o, "density"));
    let e = errors(&g);
    assert!(e.contains("cycle: #0 'Add' -> #1 'Scale' -> back"), "{e}");
    // Missing required input, zero and two density outputs.
    let mut g = Graph::new("missing");
    let s = g.add("scale");
    let o = g.add("density_output");
    g.connect(PortRef::new(s, "scaled"), PortRef::new(o, "density"));
    g.add("density_output");
    let e = errors(&g);
    assert!(
        e.contains("node #0 'Scale', 'a': required input is not connected"),
        "{e}"
    );
    assert!(
        e.contains("node #2 'Density Output': a graph has exactly one Density Output"),
        "{e}"
    );
    let e = errors(&Graph::new("empty"));
    assert!(e.contains("no Density Output"), "{e}");
    // NaN, infinite and out-of-range params.
    let mut g = alone(&reg, "sphere");
    let sp = NodeId(0);
    g.nodes
        .get_mut(&sp)
        .unwrap()
        .params
        .insert("radius".into(), ParamValue::Scalar(f32::NAN));
    g.nodes
        .get_mut(&sp)
        .unwrap()
        .params
        .insert("center".into(), ParamValue::Vector(vec![0.0, 99.0, 0.0]));
    let e = errors(&g);
    assert!(
        e.contains("node #0 'Sphere', 'radius': value NaN is not a finite number"),
        "{e}"
    );
    assert!(
        e.contains("node #0 'Sphere', 'center': value [0, 99, 0] is outside [-10, 10]"),
        "{e}"
    );
    // Unknown node type feeding the output.
    let mut g = alone(&reg, "sphere");
    let u = g.add("from_the_future");
    g.connect(PortRef::new(u, "x"), PortRef::new(NodeId(1), "density"));
    let e = errors(&g);
    assert!(
        e.contains(
            "node #2 'from_the_future': unknown node type 'from_the_future' (feeds an output"
        ),
        "{e}"
    );
}

#[test]
fn unknown_unused_node_is_kept_and_reported() {
    let reg = registry();
    let mut g = alone(&reg, "sphere");
    g.add("from_the_future");
    let c = compile::compile(&g, &reg, &shaders()).unwrap();
    assert_eq!(c.warnings.len(), 1);
    assert!(c.warnings[0].to_string().contains("kept as-is"));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, .. ProptestConfig::default() })]
    #[test]
    fn random_well_typed_graphs_compile(seed in any::<u64>(), n in 1usize..24) {
        thread_local! {
            static LIB: (NodeRegistry, cascades::compile::shaders::ShaderLibrary) = (registry(), shaders());
        }
        LIB.with(|(reg, lib)| {
            let g = graph::generate::random_graph(reg, n, seed);
            let c = compile::compile(&g, reg, lib);
            prop_assert!(c.is_ok(), "seed {seed}, {n} nodes: {}", c.err().map(|e| e.to_string()).unwrap_or_default());
            Ok(())
        })?;
    }
}

#[test]
fn a_sum_of_one_to_sixteen_terms_compiles_to_one_call_per_pair() {
    let reg = registry();
    let lib = shaders();
    for n in 1..=16usize {
        let mut g = Graph::new(format!("sum of {n}"));
        let sum = g.add("sum");
        let out = g.add("density_output");
        for i in 0..n {
            let c = g.add("constant");
            let name = cascades::nodes::variadic_port_name(i);
            g.connect(PortRef::new(c, "value_out"), PortRef::new(sum, &name));
        }
        g.connect(PortRef::new(sum, "sum"), PortRef::new(out, "density"));
        let c = compile::compile(&g, &reg, &lib).unwrap_or_else(|e| panic!("{n} terms: {e}"));
        // `a` and `b` make the first call, every input after them one more.
        let calls = c.code.matches("node_sum(ctx,").count();
        assert_eq!(calls, n.max(2) - 1, "{n} terms:\n{}", c.code);
    }
}

#[test]
fn muting_changes_the_wgsl_and_reroutes_keep_their_wire_type() {
    let reg = registry();
    let lib = shaders();
    let mut g = Graph::new("muted");
    let t = g.add("twist");
    let s = g.add("sphere");
    let out = g.add("density_output");
    g.connect(PortRef::new(t, "p"), PortRef::new(s, "p"));
    g.connect(PortRef::new(s, "d"), PortRef::new(out, "density"));
    let plain = compile::compile(&g, &reg, &lib).unwrap().code;
    g.nodes.get_mut(&t).unwrap().muted = true;
    let muted = compile::compile(&g, &reg, &lib).unwrap().code;
    assert_ne!(plain, muted);
    assert!(plain.contains("node_twist(ctx, "), "{plain}");
    // Muted, the twist passes its input (the sample point) on: no call.
    assert!(!muted.contains("node_twist(ctx, "), "{muted}");
    assert!(
        muted.contains(&format!("let v{} = ctx.position;", t.0)),
        "{muted}"
    );

    // A scalar knot on a vec3 wire is a type error naming the knot, like any other port.
    let k = g.add("reroute_scalar");
    g.connect(PortRef::new(t, "p"), PortRef::new(k, "value"));
    g.connect(PortRef::new(k, "through"), PortRef::new(s, "p"));
    let e = compile::compile(&g, &reg, &lib).unwrap_err().to_string();
    assert!(e.contains("type mismatch"), "{e}");
    // The vec3 knot fits, and emits no function of its own.
    g.nodes.get_mut(&k).unwrap().kind = "reroute_vec3".into();
    let c = compile::compile(&g, &reg, &lib).unwrap();
    assert!(!c.code.contains("fn node_reroute"), "{}", c.code);
}

#[test]
fn probes_compile_to_one_value_per_node_in_a_valid_probe_stage() {
    let reg = registry();
    let lib = shaders();
    let g = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    let all: Vec<NodeId> = g.nodes.keys().copied().collect();
    let opts = compile::CompileOptions {
        probes: all.clone(),
        ..Default::default()
    };
    let c = compile::compile_with(&g, &reg, &lib, &opts).unwrap();
    // Every node of the preset has a value to show: first outputs and the two outputs.
    let probed: Vec<NodeId> = c.probes.iter().map(|p| p.node).collect();
    assert_eq!(probed, all);
    let material = g
        .nodes
        .values()
        .find(|n| n.kind == "material_output")
        .unwrap()
        .id;
    let kind_of = |id| c.probes.iter().find(|p| p.node == id).unwrap().kind;
    let body = |code: &str, f: &str| {
        let start = code.find(f).unwrap();
        code[start..start + code[start..].find("\n}\n").unwrap()].to_owned()
    };
    assert_eq!(kind_of(material), compile::ProbeKind::Colour);
    assert!(c
        .code
        .contains(&format!("const GRAPH_PROBES: u32 = {}u;", all.len())));
    // The material side sees a surface normal: one call of density() in a loop whose count the
    // driver learns at run time (six copies of a big density took minutes to compile on
    // llvmpipe), for the preset and a generated graph of 200 nodes.
    let big = graph::generate::random_graph(&reg, 200, 7);
    let opts = compile::CompileOptions {
        probes: big.nodes.keys().copied().collect(),
        ..Default::default()
    };
    let big_code = compile::compile_with(&big, &reg, &lib, &opts).unwrap().code;
    for code in [&c.code, &big_code] {
        let normal = body(code, "fn graph_probe_normal(");
        assert_eq!(normal.matches("density(").count(), 1, "{normal}");
        assert!(normal.contains("i < taps"), "{normal}");
    }
    let stage = c.stage(&lib, "probe").unwrap();
    compile::naga_check(&stage).unwrap_or_else(|(_, m)| panic!("probe stage: {m}"));
    // Every node of the preset feeds an output, so density() and material() are the plain
    // compile's, to the byte: the probes only add code.
    let plain = compile::compile(&g, &reg, &lib).unwrap();
    for f in ["fn density(", "fn material("] {
        assert_eq!(body(&c.code, f), body(&plain.code, f), "{f}");
    }
    // Without probes there is no probe code.
    assert!(plain.probes.is_empty());
    assert!(!plain.code.contains("graph_probe"));
}

#[test]
fn a_probed_node_is_validated_as_if_it_fed_an_output() {
    let reg = registry();
    let lib = shaders();
    let mut g = alone(&reg, "sphere");
    // An unused Twist fed by an unknown node: a warning only, until it is probed.
    let u = g.add("from_the_future");
    let t = g.add("twist");
    g.connect(PortRef::new(u, "x"), PortRef::new(t, "p"));
    assert!(compile::compile(&g, &reg, &lib).is_ok());
    let opts = compile::CompileOptions {
        probes: vec![t],
        ..Default::default()
    };
    let e = compile::compile_with(&g, &reg, &lib, &opts).unwrap_err();
    assert!(
        e.to_string()
            .contains("unknown node type 'from_the_future'"),
        "{e}"
    );
    // Repeats are left out.
    let opts = compile::CompileOptions {
        probes: vec![NodeId(0), NodeId(0), NodeId(1)],
        ..Default::default()
    };
    let c = compile::compile_with(&g, &reg, &lib, &opts).unwrap();
    let probed: Vec<NodeId> = c.probes.iter().map(|p| p.node).collect();
    assert_eq!(probed, [NodeId(0), NodeId(1)]);
}
