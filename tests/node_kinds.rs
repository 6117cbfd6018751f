//! Variadic, muted and reroute nodes: each compiles to the density of the plain graph it stands
//! for, evaluated on the GPU (the software adapter is enough) and compared exactly.

mod common;

use cascades::compile;
use cascades::gpu::{Scene, SceneConfig};
use cascades::graph::{self, subgraph, Graph, NodeId, PortRef};
use cascades::nodes::ParamValue;
use common::*;
use proptest::prelude::*;
use std::collections::BTreeSet;

/// The density volume `g` makes, as raw samples.
fn density(g: &Graph) -> Vec<f32> {
    density_with(&registry(), g)
}

/// [`density`] with the node types of `reg`.
fn density_with(reg: &cascades::nodes::NodeRegistry, g: &Graph) -> Vec<f32> {
    let lib = shaders();
    let c = compile::compile(g, reg, &lib).unwrap_or_else(|e| panic!("{}: {e}", g.name));
    let params = c.layout.fill(g, reg, 0.0);
    let s = Scene::new(ctx(), &c, &lib, SceneConfig::new(g.settings.dims), &params).unwrap();
    s.read_density(ctx()).unwrap().data
}

fn port(n: NodeId, p: &str) -> PortRef {
    PortRef::new(n, p)
}

/// Five spheres of different radii and offsets feeding `combine` (a ladder of binary nodes, or
/// one variadic node), into the Density Output.
fn spheres(name: &str, kind: &str, variadic: bool) -> Graph {
    let mut g = Graph::new(name);
    g.settings.dims = [32, 48, 32];
    let out = g.add("density_output");
    let mut terms = Vec::new();
    for i in 0..5 {
        let t = g.add("transform");
        g.nodes.get_mut(&t).unwrap().params.insert(
            "translate".into(),
            ParamValue::Vector(vec![0.3 * i as f32 - 0.6, 0.4 * i as f32 - 0.8, 0.0]),
        );
        let s = g.add("sphere");
        g.nodes
            .get_mut(&s)
            .unwrap()
            .params
            .insert("radius".into(), ParamValue::Scalar(0.3 + 0.05 * i as f32));
        g.connect(port(t, "p"), port(s, "p"));
        terms.push(s);
    }
    if variadic {
        let v = g.add(kind);
        for (i, t) in terms.iter().enumerate() {
            let name = cascades::nodes::variadic_port_name(i);
            g.connect(port(*t, "d"), port(v, &name));
        }
        let out_port = registry().get(kind).unwrap().outputs[0].name.clone();
        g.connect(port(v, &out_port), port(out, "density"));
    } else {
        let out_port = registry().get(kind).unwrap().outputs[0].name.clone();
        let mut acc = (terms[0], "d".to_owned());
        for t in &terms[1..] {
            let n = g.add(kind);
            g.connect(port(acc.0, &acc.1), port(n, "a"));
            g.connect(port(*t, "d"), port(n, "b"));
            acc = (n, out_port.clone());
        }
        g.connect(port(acc.0, &acc.1), port(out, "density"));
    }
    g
}

#[test]
fn variadic_nodes_equal_their_binary_ladders() {
    // Sum against the binary Add, and each variadic node against a ladder of itself.
    for (variadic, binary) in [
        ("sum", "add"),
        ("min", "min"),
        ("max", "max"),
        ("smooth_union", "smooth_union"),
    ] {
        let one = density(&spheres(&format!("{variadic} node"), variadic, true));
        let ladder = density(&spheres(&format!("{binary} ladder"), binary, false));
        assert_eq!(one, ladder, "{variadic} differs from a ladder of {binary}");
        assert!(
            one.iter().any(|d| *d != one[0]),
            "{variadic}: a field, not a constant"
        );
    }
}

#[test]
fn the_cascades_preset_with_sum_equals_its_ladder_of_adds() {
    // The preset as one Sum of the seed's eleven terms (before it used library subgraphs);
    // the preset of today must equal it too.
    let g = graph::load(&root().join("tests/fixtures/cascades_flat_v2.ron")).unwrap();
    let mut small = g.clone();
    small.settings.dims = [32, 64, 32];
    let mut grouped = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    grouped.settings.dims = small.settings.dims;
    assert_eq!(
        density(&grouped),
        density(&small),
        "the preset with Pillar Field and Rotated Octaves is the seed's formula"
    );
    // The same terms through a ladder of Add nodes, as the preset was once written.
    let sum = small
        .nodes
        .values()
        .find(|n| n.kind == "sum")
        .map(|n| n.id)
        .expect("the preset sums its terms with one Sum node");
    let mut ladder = small.clone();
    let mut terms: Vec<(usize, PortRef)> = ladder
        .edges
        .iter()
        .filter(|e| e.to.node == sum)
        .map(|e| {
            let rank = cascades::nodes::variadic_index(&e.to.port).unwrap();
            (rank, e.from.clone())
        })
        .collect();
    terms.sort_by_key(|(r, _)| *r);
    assert!(
        terms.len() >= 10,
        "the seed's formula has at least ten terms"
    );
    let into_out = ladder
        .edges
        .iter()
        .find(|e| e.from.node == sum)
        .unwrap()
        .to
        .clone();
    ladder
        .edges
        .retain(|e| e.to.node != sum && e.from.node != sum);
    ladder.nodes.remove(&sum);
    let mut acc = terms[0].1.clone();
    for (_, t) in &terms[1..] {
        let n = ladder.add("add");
        ladder.connect(acc, port(n, "a"));
        ladder.connect(t.clone(), port(n, "b"));
        acc = port(n, "sum");
    }
    ladder.connect(acc, into_out);
    assert_eq!(density(&small), density(&ladder));
}

#[test]
fn a_muted_node_passes_its_input_and_a_reroute_changes_nothing() {
    // transform -> sphere -> output, the graph the others must equal.
    let mut plain = Graph::new("plain");
    plain.settings.dims = [32, 48, 32];
    let out = plain.add("density_output");
    let t = plain.add("transform");
    let s = plain.add("sphere");
    plain.connect(port(t, "p"), port(s, "p"));
    plain.connect(port(s, "d"), port(out, "density"));
    let want = density(&plain);

    // A Smooth Union muted passes its first input (`a`) through, whatever feeds `b`.
    let mut muted = plain.clone();
    let u = muted.add("smooth_union");
    let other = muted.add("box");
    muted.connect(port(s, "d"), port(u, "a"));
    muted.connect(port(other, "d"), port(u, "b"));
    muted.connect(port(u, "union"), port(out, "density"));
    let unmuted = density(&muted);
    assert_ne!(unmuted, want, "the union adds the box");
    muted.nodes.get_mut(&u).unwrap().muted = true;
    assert_eq!(density(&muted), want, "muted, the union passes `a`");
    // Muting is saved and read back.
    let text = graph::to_ron(&muted);
    assert!(text.contains("muted: true"), "{text}");
    assert!(
        graph::parse(&text, std::path::Path::new("m.ron"))
            .unwrap()
            .nodes[&u]
            .muted
    );

    // A muted Transform passes its position input (the sample point) through.
    let mut no_transform = plain.clone();
    no_transform
        .nodes
        .get_mut(&t)
        .unwrap()
        .params
        .insert("translate".into(), ParamValue::Vector(vec![0.5, 0.0, 0.0]));
    assert_ne!(density(&no_transform), want);
    no_transform.nodes.get_mut(&t).unwrap().muted = true;
    assert_eq!(
        density(&no_transform),
        want,
        "muted, the transform passes p"
    );

    // Knots on both wires change nothing.
    let mut rerouted = plain.clone();
    let k1 = rerouted.add("reroute_vec3");
    let k2 = rerouted.add("reroute_scalar");
    rerouted.connect(port(t, "p"), port(k1, "value"));
    rerouted.connect(port(k1, "through"), port(s, "p"));
    rerouted.connect(port(s, "d"), port(k2, "value"));
    rerouted.connect(port(k2, "through"), port(out, "density"));
    assert_eq!(density(&rerouted), want);
}

#[test]
fn presets_that_use_groups_equal_their_flattened_graphs() {
    let reg = registry();
    let mut checked = 0;
    for path in presets() {
        let mut g = graph::load(&path).unwrap();
        let uses_groups = g.nodes.values().any(|n| {
            g.registry(&reg)
                .get(&n.kind)
                .is_some_and(|d| d.is_subgraph())
        });
        if !uses_groups {
            continue;
        }
        g.settings.dims = [32, 64, 32];
        let flat = subgraph::flatten(&g, &reg).unwrap();
        let (a, b) = (density(&g), density(&flat));
        assert_eq!(a, b, "{}: grouped and flattened differ", path.display());
        assert!(a.iter().any(|d| *d != a[0]), "{}: a field", path.display());
        checked += 1;
    }
    assert!(checked >= 1, "at least the cascades preset uses groups");
}

/// A random graph from `seed`: sources (shapes and noise, some through transforms) combined
/// pairwise by random operators into the Density Output; and a random selection of its nodes.
fn random_graph(seed: u64) -> (Graph, BTreeSet<NodeId>) {
    let mut state = seed | 1;
    let mut next = move |n: u64| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state % n
    };
    let mut g = Graph::new("random");
    g.settings.dims = [16, 16, 16];
    let out = g.add("density_output");
    let sources = [
        "sphere",
        "box",
        "torus",
        "noise_octave",
        "plane",
        "cylinder",
    ];
    let ops = ["add", "min", "max", "smooth_union", "subtract", "multiply"];
    let unary = ["scale", "abs", "negate"];
    let mut open: Vec<PortRef> = Vec::new();
    for _ in 0..2 + next(4) {
        let s = g.add(sources[next(sources.len() as u64) as usize]);
        if next(2) == 0 {
            let t = g.add("transform");
            let v = |n: u64| (n as f32 - 8.0) * 0.05;
            g.nodes.get_mut(&t).unwrap().params.insert(
                "translate".into(),
                ParamValue::Vector(vec![v(next(16)), v(next(16)), v(next(16))]),
            );
            g.connect(port(t, "p"), port(s, "p"));
        }
        let out_name = registry().get(&g.nodes[&s].kind).unwrap().outputs[0]
            .name
            .clone();
        open.push(port(s, &out_name));
    }
    while open.len() > 1 {
        let a = open.remove(next(open.len() as u64) as usize);
        if next(3) == 0 {
            let u = g.add(unary[next(unary.len() as u64) as usize]);
            g.connect(a, port(u, "a"));
            let name = registry().get(&g.nodes[&u].kind).unwrap().outputs[0]
                .name
                .clone();
            open.push(port(u, &name));
            continue;
        }
        let b = open.remove(next(open.len() as u64) as usize);
        let op = g.add(ops[next(ops.len() as u64) as usize]);
        g.connect(a, port(op, "a"));
        g.connect(b, port(op, "b"));
        let name = registry().get(&g.nodes[&op].kind).unwrap().outputs[0]
            .name
            .clone();
        open.push(port(op, &name));
    }
    g.connect(open.pop().unwrap(), port(out, "density"));
    let selection = g
        .nodes
        .keys()
        .copied()
        .filter(|id| *id != out && next(2) == 0)
        .collect();
    (g, selection)
}

/// The density volume of `g`, in one scene kept for every call (only the graph's pipelines
/// are rebuilt), so that hundreds of random graphs stay quick on a software adapter.
fn density_reusing_scene(g: &Graph) -> Vec<f32> {
    static SCENE: std::sync::Mutex<Option<Scene>> = std::sync::Mutex::new(None);
    let reg = registry();
    let lib = shaders();
    let c = compile::compile(g, &reg, &lib).unwrap_or_else(|e| panic!("{}: {e}", g.name));
    let params = c.layout.fill(g, &reg, 0.0);
    let mut scene = SCENE.lock().unwrap_or_else(|e| e.into_inner());
    match scene.as_mut() {
        Some(s) if s.config().dims == g.settings.dims => {
            s.set_graph(ctx(), &c, &lib).unwrap();
            s.write_params(ctx(), &params);
            s.rebuild(ctx());
        }
        _ => {
            let cfg = SceneConfig::new(g.settings.dims);
            *scene = Some(Scene::new(ctx(), &c, &lib, cfg, &params).unwrap());
        }
    }
    scene.as_ref().unwrap().read_density(ctx()).unwrap().data
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(200),
        failure_persistence: None,
        .. ProptestConfig::default()
    })]

    /// 200 random graphs, each with a random selection grouped (and, half the time, that
    /// group grouped again with its neighbours): the density is the same, sample for sample.
    #[test]
    fn random_graphs_grouped_at_random_keep_their_density(seed in any::<u64>()) {
        let reg = registry();
        let (g, sel) = random_graph(seed);
        let Ok(first) = subgraph::group(&g, &reg, &sel, "random_group", "Random Group") else {
            // Nothing outside uses the selection (or it is empty): nothing to group.
            return Ok(());
        };
        let mut grouped = g.clone();
        grouped.apply(first.command).unwrap();
        if seed % 2 == 0 {
            let mut outer: BTreeSet<NodeId> = BTreeSet::from([first.instance]);
            outer.extend(grouped.edges.iter().filter(|e| e.to.node == first.instance).map(|e| e.from.node));
            if let Ok(second) = subgraph::group(&grouped, &reg, &outer, "outer_group", "Outer Group") {
                grouped.apply(second.command).unwrap();
            }
        }
        prop_assert_eq!(density_reusing_scene(&grouped), density_reusing_scene(&g));
    }
}

/// Noise Octave and Transform as they were before `Rotation` params: Euler angles handed to
/// the body, which builds the matrix itself (`rotation_euler`) at every sample.
const EULER_NODES: [(&str, &str); 2] = [
    (
        "nodes/noise/euler_octave.ron",
        r#"(id: "euler_octave", title: "Euler Octave", category: "noise", doc: "",
            inputs: [(name: "p", ty: Vec3, default: Some(Position))],
            params: [
                (name: "freq", ty: Scalar, default: 0.5, min: 0.0, max: 64.0),
                (name: "amp", ty: Scalar, default: 1.0, min: -10.0, max: 10.0),
                (name: "rotation", ty: Vec3, default: [0.0, 0.0, 0.0], min: -360.0, max: 360.0),
                (name: "volume", ty: Int, default: 0.0, min: 0.0, max: 15.0),
            ],
            outputs: [(name: "d", ty: Scalar)],
            imports: ["noise", "math"],
            body: "return amp * noise_volume(rotation_euler(rotation) * p * freq, u32(volume));")"#,
    ),
    (
        "nodes/warp/euler_transform.ron",
        r#"(id: "euler_transform", title: "Euler Transform", category: "warp", doc: "",
            inputs: [(name: "p", ty: Vec3, default: Some(Position))],
            params: [
                (name: "translate", ty: Vec3, default: [0.0, 0.0, 0.0], min: -20.0, max: 20.0),
                (name: "rotate", ty: Vec3, default: [0.0, 0.0, 0.0], min: -360.0, max: 360.0),
                (name: "scale", ty: Scalar, default: 1.0, min: 0.01, max: 100.0),
            ],
            outputs: [(name: "p", ty: Vec3)],
            imports: ["math"],
            body: "return transpose(rotation_euler(rotate)) * (p - translate) / scale;")"#,
    ),
];

/// A rotated box plus a rotated noise octave, with `octave` and `transform` node types.
fn rotated(
    octave: &str,
    transform: &str,
    box_rotation: [f32; 3],
    noise_rotation: [f32; 3],
) -> Graph {
    let mut g = Graph::new("rotated");
    g.settings.dims = [32, 48, 32];
    let out = g.add("density_output");
    let t = g.add(transform);
    let b = g.add("box");
    let n = g.add(octave);
    let sum = g.add("sum");
    let params = &mut g.nodes.get_mut(&t).unwrap().params;
    params.insert("rotate".into(), ParamValue::Vector(box_rotation.to_vec()));
    params.insert(
        "translate".into(),
        ParamValue::Vector(vec![0.1, -0.2, 0.05]),
    );
    let params = &mut g.nodes.get_mut(&n).unwrap().params;
    params.insert(
        "rotation".into(),
        ParamValue::Vector(noise_rotation.to_vec()),
    );
    params.insert("freq".into(), ParamValue::Scalar(2.0));
    params.insert("amp".into(), ParamValue::Scalar(0.4));
    g.connect(port(t, "p"), port(b, "p"));
    g.connect(port(b, "d"), port(sum, "a"));
    g.connect(port(n, "d"), port(sum, "b"));
    g.connect(port(sum, "sum"), port(out, "density"));
    g
}

/// A `Rotation` param reaches the body as the matrix of a quaternion worked out on the CPU:
/// the same rock as building the matrix from the Euler angles on the GPU, to rounding.
#[test]
fn rotation_params_give_the_rock_of_euler_angles() {
    let mut reg = registry();
    for (path, text) in EULER_NODES {
        let def = cascades::nodes::NodeRegistry::parse_def(std::path::Path::new(path), text)
            .unwrap_or_else(|e| panic!("{path}: {e}"));
        reg.insert(def).unwrap();
    }
    for (box_rotation, noise_rotation) in [
        ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        ([30.0, 0.0, 0.0], [0.0, 75.0, 0.0]),
        ([12.0, -47.0, 133.0], [-200.0, 33.0, 310.0]),
    ] {
        let quaternion = density_with(
            &reg,
            &rotated("noise_octave", "transform", box_rotation, noise_rotation),
        );
        let euler = density_with(
            &reg,
            &rotated(
                "euler_octave",
                "euler_transform",
                box_rotation,
                noise_rotation,
            ),
        );
        let worst = quaternion
            .iter()
            .zip(&euler)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        assert!(
            worst < 1e-4,
            "{box_rotation:?} / {noise_rotation:?}: off by {worst}"
        );
        let unrotated = density_with(
            &reg,
            &rotated("noise_octave", "transform", [0.0; 3], [0.0; 3]),
        );
        if box_rotation != [0.0; 3] {
            assert_ne!(quaternion, unrotated, "the rotations change the rock");
        }
    }
}
