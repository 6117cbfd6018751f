//! The graph file format: presets, migrations, the version field, limits, positioned errors,
//! linear-time loading, and user strings (graph names, file paths) reaching generated text.

mod common;

use cascades::compile;
use cascades::graph::{self, Graph, NodeId};
use cascades::nodes::ParamValue;
use common::*;
use std::path::Path;
use std::time::{Duration, Instant};

#[test]
fn every_preset_checks_is_small_and_round_trips() {
    let reg = registry();
    let lib = shaders();
    let presets = presets();
    assert!(presets.len() >= 5);
    for path in presets {
        let size = std::fs::metadata(&path).unwrap().len();
        assert!(size <= 16 * 1024, "{} is {size} bytes", path.display());
        let g = graph::load(&path).unwrap();
        let c =
            compile::compile(&g, &reg, &lib).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            c.warnings.is_empty(),
            "{}: {:?}",
            path.display(),
            c.warnings
        );
        let again = graph::parse(&graph::to_ron(&g), &path).unwrap();
        assert_eq!(g, again, "{}", path.display());
    }
    let out = cascades(&["check", "graphs/cascades.ron", "graphs/caves.ron"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert_eq!(
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter(|l| l.starts_with("ok"))
            .count(),
        2
    );
}

#[test]
fn cascades_preset_has_the_seeds_shapes() {
    // The preset uses library subgraphs (Pillar Field, Rotated Octaves): count what they hold.
    let grouped = graph::load(&root().join("graphs/cascades.ron")).unwrap();
    let g = cascades::graph::subgraph::flatten(&grouped, &registry()).unwrap();
    let count = |k: &str| g.nodes.values().filter(|n| n.kind == k).count();
    assert_eq!(count("pillar"), 3);
    assert_eq!(count("negative_channel"), 1);
    assert_eq!(count("outer_wall"), 1);
    assert_eq!(count("helix"), 1);
    assert_eq!(count("shelves"), 1);
    assert_eq!(count("noise_octave"), 4);
    let rotations: std::collections::BTreeSet<String> = g
        .nodes
        .values()
        .filter(|n| n.kind == "noise_octave")
        .map(|n| format!("{:?}", n.params.get("rotation")))
        .collect();
    assert_eq!(rotations.len(), 4, "each octave has its own rotation");
}

/// The error message of parsing `text` as file `name`.
fn parse_err(text: &str, name: &str) -> String {
    match graph::parse(text, Path::new(name)) {
        Ok(_) => panic!("{name} parsed:\n{text}"),
        Err(e) => e.to_string(),
    }
}

/// Rust debug text that must never reach a message.
fn assert_no_debug_text(msg: &str) {
    for bad in [
        "Seq(", "String(", "Number(", "Map(", "Some(", "Value::", "Error {", "kind: ",
    ] {
        assert!(!msg.contains(bad), "debug text {bad:?} in: {msg}");
    }
}

/// `g` written the way format version 1 stored it: params as a list of `(name, value)` pairs.
fn as_version_1(g: &Graph) -> String {
    let mut text = graph::to_ron(g).replacen(
        &format!("version: {},", graph::FORMAT_VERSION),
        "version: 1,",
        1,
    );
    for node in g.nodes.values() {
        if node.params.is_empty() {
            continue;
        }
        // `to_ron` writes params alphabetically, spaced as a person writes them.
        let value = |v: &ParamValue| match v {
            ParamValue::Scalar(x) => ron::to_string(x).unwrap(),
            ParamValue::Vector(xs) => format!(
                "[{}]",
                xs.iter()
                    .map(|x| ron::to_string(x).unwrap())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        let entries: Vec<String> = node
            .params
            .iter()
            .map(|(k, v)| format!("{}: {}", ron::to_string(k).unwrap(), value(v)))
            .collect();
        let map = format!("params: {{{}}}", entries.join(", "));
        let pairs: Vec<String> = node
            .params
            .iter()
            .map(|(k, v)| format!("({}, {})", ron::to_string(k).unwrap(), value(v)))
            .collect();
        let list = format!("params: [{}]", pairs.join(", "));
        assert!(text.contains(&map), "{map}");
        text = text.replacen(&map, &list, 1);
    }
    text
}

#[test]
fn every_preset_in_the_version_1_format_migrates() {
    for path in presets() {
        let g = graph::load(&path).unwrap();
        let v1 = as_version_1(&g);
        assert!(v1.contains("version: 1,") && v1.contains("params: [("));
        let migrated =
            graph::parse(&v1, &path).unwrap_or_else(|e| panic!("{}: {e}\n{v1}", path.display()));
        assert_eq!(migrated, g, "{}", path.display());
    }
    // The reported case: a plain text edit of the version line (map params in a version 1
    // file) loads as the version 2 file does.
    let path = root().join("graphs/caves.ron");
    let caves = std::fs::read_to_string(&path).unwrap();
    let old = caves.replace("version: 3", "version: 1");
    let migrated = graph::parse(&old, Path::new("v1.ron")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(migrated, graph::load(&path).unwrap());
}

#[test]
fn malformed_version_1_params_are_positioned_errors_without_debug_text() {
    let text =
        "(version: 1,\n nodes: [(id: 0, type: \"sphere\", params: [(\"radius\")])], edges: [])";
    let e = parse_err(text, "old.ron");
    assert!(e.starts_with("old.ron:2:"), "{e}");
    assert_no_debug_text(&e);
}

#[test]
fn bad_version_values_are_positioned_errors() {
    for (value, want) in [
        ("1.9", "1.9"),
        ("-5", "-5"),
        ("NaN", "NaN"),
        ("1e10", "10000000000"),
        ("\"2\"", "string"),
        ("()", "version"),
        ("4294967296", "4294967296"),
    ] {
        let text = format!("(\n    version: {value},\n    nodes: [],\n    edges: [],\n)");
        let e = parse_err(&text, "v.ron");
        assert!(e.starts_with("v.ron:2:14:"), "{value}: {e}");
        assert!(e.contains(want), "{value}: {e}");
        assert!(!e.contains("missing"), "{value}: {e}");
        assert!(!e.contains("version 0"), "{value}: {e}");
        assert_no_debug_text(&e);
    }
    let e = parse_err("(nodes: [], edges: [])", "none.ron");
    assert!(
        e.starts_with("none.ron:1:1:") && e.contains("missing `version`"),
        "{e}"
    );
    let e = parse_err("(version: 0, nodes: [])", "zero.ron");
    assert!(e.starts_with("zero.ron:1:11:"), "{e}");
    let e = parse_err("(version: 4, nodes: [])", "new.ron");
    assert!(e.starts_with("new.ron:1:11:") && e.contains("newer"), "{e}");
}

#[test]
fn duplicate_param_keys_are_refused_with_position() {
    let text = "(version: 2, nodes: [\n    (id: 0, type: \"sphere\", params: {\"radius\": NaN, \"radius\": 0.5}),\n], edges: [])";
    let e = parse_err(text, "d.ron");
    assert!(e.starts_with("d.ron:2:"), "{e}");
    assert!(e.contains("\"radius\"") && e.contains("twice"), "{e}");
    let v1 = "(version: 1, nodes: [\n    (id: 0, type: \"sphere\", params: [(\"radius\", 1.0), (\"radius\", 0.5)]),\n], edges: [])";
    let e = parse_err(v1, "d1.ron");
    assert!(e.starts_with("d1.ron:2:") && e.contains("twice"), "{e}");
}

#[test]
fn non_finite_node_positions_are_refused_with_node_and_position() {
    for pos in ["(NaN, 0.0)", "(0.0, inf)", "(-inf, 1.0)", "(1e39, 0.0)"] {
        let text = format!(
            "(version: 2, nodes: [\n    (id: 0, type: \"sphere\"),\n    (id: 7, type: \"box\", pos: {pos}),\n], edges: [])"
        );
        let e = parse_err(&text, "p.ron");
        assert!(e.starts_with("p.ron:3:"), "{pos}: {e}");
        assert!(e.contains("node 7") && e.contains("pos"), "{pos}: {e}");
    }
}

#[test]
fn invalid_utf8_names_the_byte_offset_once() {
    let dir = temp_dir("utf8");
    let path = dir.join("bad.ron");
    let mut bytes = b"(version: 2,\n name: \"ab".to_vec();
    bytes.extend_from_slice(&[0xff, 0xfe]);
    bytes.extend_from_slice(b"\", nodes: [])");
    std::fs::write(&path, &bytes).unwrap();
    let e = graph::load(&path).unwrap_err().to_string();
    assert!(e.contains("bad.ron:2:11:"), "{e}");
    assert!(e.contains("byte 23"), "{e}");
    let out = cascades(&["check", path.to_str().unwrap()]);
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert_eq!(text.matches("UTF-8").count(), 1, "{text}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missing_file_error_is_said_once() {
    let out = cascades(&["check", "/nonexistent/dir/graph.ron"]);
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert_eq!(text.matches("No such file").count(), 1, "{text}");
}

#[test]
fn compile_errors_are_not_prefixed_twice() {
    let dir = temp_dir("dims");
    let path = dir.join("flat.ron");
    std::fs::write(
        &path,
        "(version: 2, settings: (dims: (1, 1, 1)), nodes: [(id: 0, type: \"sphere\"), (id: 1, type: \"density_output\")], edges: [(0, \"d\", 1, \"density\")])",
    )
    .unwrap();
    let out_dir = dir.join("out");
    let out = cascades(&[
        "export",
        path.to_str().unwrap(),
        "--target",
        "wgsl",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("volume dims"), "{err}");
    assert!(!err.contains("error: error:"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[cfg(unix)]
#[test]
fn a_fifo_is_refused_without_blocking() {
    let dir = temp_dir("fifo");
    let fifo = dir.join("pipe.ron");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    let (tx, rx) = std::sync::mpsc::channel();
    let f = fifo.clone();
    std::thread::spawn(move || {
        let _ = tx.send(graph::load(&f).map(|_| ()).map_err(|e| e.to_string()));
    });
    let result = rx
        .recv_timeout(Duration::from_secs(10))
        .expect("loading a FIFO must not block");
    let e = result.unwrap_err();
    assert!(
        e.contains("pipe.ron") && e.contains("not a regular file"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn files_beyond_the_size_limit_are_refused_before_reading() {
    let dir = temp_dir("huge");
    let path = dir.join("huge.ron");
    let f = std::fs::File::create(&path).unwrap();
    f.set_len(graph::MAX_FILE_BYTES + 1).unwrap();
    drop(f);
    let t = Instant::now();
    let e = graph::load(&path).unwrap_err().to_string();
    assert!(t.elapsed() < Duration::from_secs(1), "{:?}", t.elapsed());
    assert!(e.contains("huge.ron") && e.contains("64 MiB"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn graphs_beyond_the_node_limit_are_refused() {
    let text = graph::to_ron(&graph::generate::chain(12));
    let limits = graph::Limits {
        max_nodes: 10,
        ..graph::Limits::DEFAULT
    };
    let e = graph::parse_with_limits(&text, Path::new("many.ron"), &limits)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("many.ron") && e.contains("12 nodes") && e.contains("10"),
        "{e}"
    );
    assert!(graph::parse_with_limits(&text, Path::new("ok.ron"), &graph::Limits::DEFAULT).is_ok());
}

fn load_time(n: usize) -> Duration {
    let text = graph::to_ron(&graph::generate::chain(n));
    let t = Instant::now();
    let g = graph::parse(&text, Path::new("chain.ron")).unwrap();
    let elapsed = t.elapsed();
    assert_eq!(g.nodes.len(), n);
    assert_eq!(g.edges.len(), n - 1);
    elapsed
}

#[test]
fn loading_is_linear_in_the_node_count() {
    let small = load_time(10_000);
    let large = load_time(80_000);
    // Linear would be 8x; quadratic 64x. Debug builds: a generous absolute bound too.
    assert!(
        large < small * 24 + Duration::from_millis(200),
        "10k nodes {small:?}, 80k nodes {large:?}"
    );
    assert!(large < Duration::from_secs(20), "80k nodes took {large:?}");
    // The chain validates without deep recursion.
    let g = graph::generate::chain(80_000);
    let diags = graph::validate(&g, &registry());
    assert!(diags.iter().all(|d| !d.is_error()), "{:?}", diags.first());
}

/// The figures for 200,000 nodes (`cargo test --release --test file_format -- --ignored
/// --nocapture`); the benchmark loads the same graph.
#[test]
#[ignore]
fn load_time_of_200k_nodes() {
    for n in [10_000, 45_000, 200_000] {
        eprintln!("{n} nodes: {:?}", load_time(n));
    }
    let g = graph::generate::chain(200_000);
    let t = Instant::now();
    let diags = graph::validate(&g, &registry());
    eprintln!(
        "validate 200k: {:?} ({} diagnostics)",
        t.elapsed(),
        diags.len()
    );
}

#[test]
fn a_cycle_through_100k_nodes_is_reported_without_deep_recursion() {
    let n = 100_000;
    let mut g = graph::generate::chain(n);
    // Feed the first Negate from the last one: a cycle through n - 2 nodes.
    let first = graph::PortRef::new(graph::NodeId(1), "a");
    g.edges.retain(|e| e.to != first);
    g.connect(
        graph::PortRef::new(graph::NodeId(n as u32 - 2), "negated"),
        first,
    );
    let diags = graph::validate(&g, &registry());
    let cycles: Vec<_> = diags
        .iter()
        .filter(|d| d.message.starts_with("cycle:"))
        .collect();
    assert_eq!(cycles.len(), 1, "{:?}", diags.first());
}

#[test]
fn a_long_string_of_escapes_loads_or_is_refused_quickly() {
    let escapes = "\\n".repeat(1_000_000);
    let text = format!("(version: 2, name: \"{escapes}\", nodes: [], edges: [])");
    let t = Instant::now();
    let result = graph::parse(&text, Path::new("esc.ron"));
    assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
    if let Err(e) = result {
        let e = e.to_string();
        assert!(e.starts_with("esc.ron:1:20:") && e.contains("KiB"), "{e}");
    }
}

/// Graph names meant to break out of a comment.
fn hostile_names() -> Vec<String> {
    vec![
        "x\nalias injected = f32;\n//".into(),
        "a */ fn evil() {} /* b".into(),
        "/* unclosed".into(),
        "*/".into(),
        "// line\r\nvar<private> g: f32;".into(),
        "tab\there\u{0}nul\u{7f}del\u{85}nel\u{2028}ls\u{2029}ps".into(),
        "bidi \u{202e}desrever\u{202c} text".into(),
        "trailing backslash \\".into(),
        "xml --> <!-- comment".into(),
        "Gießbach Wasserfall 滝 🌊".into(),
        "#version 100\n#define x".into(),
        "x".repeat(10_000),
        "é".repeat(5_000),
    ]
}

#[test]
fn comment_text_makes_any_string_one_safe_line() {
    for name in hostile_names() {
        let safe = compile::comment_text(&name);
        assert!(!safe.chars().any(|c| c.is_control()), "{safe:?}");
        for bad in [
            "*/", "/*", "//", "-->", "--", "\u{2028}", "\u{2029}", "\u{202e}",
        ] {
            assert!(!safe.contains(bad), "{bad:?} in {safe:?}");
        }
        assert!(!safe.ends_with('\\'), "{safe:?}");
        assert!(
            safe.chars().count() <= 201,
            "{} chars",
            safe.chars().count()
        );
    }
    assert_eq!(compile::comment_text("Canyon"), "Canyon");
    assert_eq!(
        compile::comment_text("Gießbach 滝 🌊"),
        "Gießbach 滝 🌊",
        "unicode is kept"
    );
    assert!(compile::comment_text(&"x".repeat(10_000)).ends_with('…'));
}

fn sphere_named(name: &str) -> Graph {
    let text = format!(
        "(version: 2, name: {}, settings: (dims: (32, 32, 32)), nodes: [(id: 0, type: \"sphere\"), (id: 1, type: \"density_output\")], edges: [(0, \"d\", 1, \"density\")])",
        ron::to_string(name).unwrap()
    );
    graph::parse(&text, Path::new("hostile.ron")).unwrap()
}

#[test]
fn hostile_graph_names_and_paths_stay_inside_one_comment_line() {
    let reg = registry();
    let lib = shaders();
    let glslang = tool("glslangValidator");
    let dir = temp_dir("hostile");
    for (i, name) in hostile_names().iter().enumerate() {
        let g = sphere_named(name);
        let c = compile::compile(&g, &reg, &lib).unwrap_or_else(|e| panic!("{name:?}: {e}"));
        let first = c.code.lines().next().unwrap();
        assert!(first.starts_with("// "), "{first}");
        assert_eq!(
            c.code.lines().nth(1),
            Some(""),
            "{name:?}: the header is one line"
        );
        let source = format!("graphs/{name}.ron");
        let head = compile::export::header(&c, &source);
        assert!(!head.contains('\n') && !head.contains('\r'), "{head:?}");
        assert!(head.len() < 1200, "{} bytes", head.len());
        let files =
            compile::export::export(&c, &lib, &compile::export::Target::ALL, "hostile", &source)
                .unwrap_or_else(|e| panic!("{name:?}: {e}"));
        for f in &files {
            if f.name.ends_with(".spv") {
                continue;
            }
            let text = String::from_utf8(f.bytes.clone()).unwrap();
            if f.name.ends_with(".wgsl") {
                compile::naga_check(&text)
                    .unwrap_or_else(|(_, m)| panic!("{name:?} {}: {m}", f.name));
            }
            let header_lines = text
                .lines()
                .take(2)
                .filter(|l| l.contains("Cascades Studio"))
                .count();
            assert_eq!(header_lines, 1, "{name:?} {}", f.name);
            if let Some(glslang) = &glslang {
                let ext = f.name.rsplit('.').next().unwrap();
                if ["comp", "vert", "frag"].contains(&ext) {
                    let p = dir.join(format!("s{i}.{ext}"));
                    std::fs::write(&p, &f.bytes).unwrap();
                    let out = std::process::Command::new(glslang)
                        .arg(&p)
                        .output()
                        .unwrap();
                    assert!(
                        out.status.success(),
                        "{name:?} {}: {}",
                        f.name,
                        String::from_utf8_lossy(&out.stdout)
                    );
                }
            }
        }
        // Mesh headers: OBJ and PLY keep their structure, glTF stays valid JSON.
        let mesh = cascades::export::IndexedMesh::default();
        let obj = dir.join(format!("m{i}.obj"));
        cascades::export::write_mesh(&obj, &mesh, &head).unwrap();
        let obj = std::fs::read_to_string(&obj).unwrap();
        let lines: Vec<&str> = obj.lines().collect();
        assert!(lines[0].starts_with("# Generated by"), "{:?}", lines[0]);
        assert_eq!(lines[1], "# vertex colour = ambient occlusion", "{name:?}");
        let ply = dir.join(format!("m{i}.ply"));
        cascades::export::write_mesh(&ply, &mesh, &head).unwrap();
        let ply = std::fs::read(&ply).unwrap();
        let ply = String::from_utf8_lossy(&ply);
        let lines: Vec<&str> = ply.lines().collect();
        assert!(lines[2].starts_with("comment "), "{name:?}");
        assert!(
            lines[3].starts_with("element vertex"),
            "{name:?}: {:?}",
            lines[3]
        );
        // A hostile generator string handed straight to the writers is made safe there too.
        let obj = dir.join(format!("raw{i}.obj"));
        cascades::export::write_mesh(&obj, &mesh, name).unwrap();
        let obj = std::fs::read_to_string(&obj).unwrap();
        assert_eq!(
            obj.lines().nth(1),
            Some("# vertex colour = ambient occlusion"),
            "{name:?}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

// ------------------------------------------------------------------ the canonical form

/// The lines of `a` and `b` that differ (both must have as many lines).
fn changed_lines(a: &str, b: &str) -> Vec<(String, String)> {
    assert_eq!(a.lines().count(), b.lines().count(), "{a}\n---\n{b}");
    a.lines()
        .zip(b.lines())
        .filter(|(x, y)| x != y)
        .map(|(x, y)| (x.to_owned(), y.to_owned()))
        .collect()
}

#[test]
fn every_preset_is_stored_in_the_canonical_form() {
    let reg = registry();
    for path in presets() {
        let text = std::fs::read_to_string(&path).unwrap();
        let g = graph::load(&path).unwrap();
        let written = graph::to_ron_with(&g, &reg);
        assert!(
            written == text,
            "{} is not canonical (run `cascades fmt {}`):\n{}",
            path.display(),
            path.display(),
            changed_lines(&text, &written)
                .iter()
                .map(|(a, b)| format!("- {a}\n+ {b}"))
                .collect::<Vec<_>>()
                .join("\n")
        );
        // Through the file, as the editor saves.
        let dir = temp_dir("canonical-save");
        let copy = dir.join(path.file_name().unwrap());
        graph::save_with(&g, &reg, &copy).unwrap();
        assert_eq!(std::fs::read_to_string(&copy).unwrap(), text);
    }
}

#[test]
fn one_param_edit_changes_exactly_one_line_of_every_preset() {
    let reg = registry();
    for path in presets() {
        let g = graph::load(&path).unwrap();
        let before = graph::to_ron_with(&g, &reg);
        let mut edits = 0;
        for node in g.nodes.values() {
            let Some(def) = reg.get(&node.kind) else {
                continue;
            };
            for p in &def.params {
                let mut edited = g.clone();
                let n = edited.nodes.get_mut(&node.id).unwrap();
                let old = n.param(def, &p.name).unwrap().clone();
                let new = ParamValue::from_components(
                    &old.components()
                        .iter()
                        .map(|c| c + 0.25)
                        .collect::<Vec<_>>(),
                );
                n.params.insert(p.name.clone(), new);
                let after = graph::to_ron_with(&edited, &reg);
                let changed = changed_lines(&before, &after);
                assert_eq!(
                    changed.len(),
                    1,
                    "{} {}: {changed:?}",
                    path.display(),
                    p.name
                );
                assert!(changed[0].0.contains(&format!("(id: {}, ", node.id.0)));
                edits += 1;
            }
        }
        assert!(edits > 0, "{} has no params to edit", path.display());
    }
}

#[test]
fn the_canonical_form_is_what_the_readme_shows() {
    let reg = registry();
    let text = r#"(version: 2, name: "Sphere", settings: (dims: (64, 64, 64), seed: 1),
        nodes: [(id: 1, type: "density_output"), (id: 0, pos: (0.4, -0.3), type: "sphere", params: {"radius": 0.8})],
        edges: [(0, "d", 1, "density")])"#;
    let g = graph::parse(text, Path::new("readme.ron")).unwrap();
    assert_eq!(
        graph::to_ron_with(&g, &reg),
        r#"(
    version: 3,
    name: "Sphere",
    settings: (dims: (64, 64, 64), seed: 1),
    nodes: [
        (id: 0, type: "sphere", params: {"radius": 0.8}, pos: (0.0, 0.0)),
        (id: 1, type: "density_output"),
    ],
    edges: [
        (0, "d", 1, "density"),
    ],
)
"#
    );
}

#[test]
fn params_follow_the_declared_order_and_positions_round_to_pixels() {
    let reg = registry();
    let def = reg.get("noise_octave").unwrap();
    let declared: Vec<&str> = def.params.iter().map(|p| p.name.as_str()).collect();
    let mut g = Graph::new("order");
    let id = g.add("noise_octave");
    let n = g.nodes.get_mut(&id).unwrap();
    for (i, p) in def.params.iter().enumerate() {
        let value = ParamValue::from_components(&vec![i as f32; p.default.components().len()]);
        n.params.insert(p.name.clone(), value);
    }
    n.params
        .insert("zz_unknown".into(), ParamValue::Scalar(1.0));
    n.params
        .insert("aa_unknown".into(), ParamValue::Scalar(2.0));
    n.pos = Some([12.6, -7.4]);
    let text = graph::to_ron_with(&g, &reg);
    let line = text.lines().find(|l| l.contains("noise_octave")).unwrap();
    let at = |name: &str| line.find(&format!("\"{name}\":")).unwrap();
    let mut order: Vec<&str> = declared.clone();
    order.extend(["aa_unknown", "zz_unknown"]);
    assert!(
        order.windows(2).all(|w| at(w[0]) < at(w[1])),
        "{order:?} in {line}"
    );
    assert!(line.ends_with("pos: (13.0, -7.0)),"), "{line}");
    assert_eq!(graph::rounded_pos([-0.4, 0.49]), [0.0, 0.0]);
    assert!(!graph::to_ron_with(&g, &reg).contains("-0.0"));
    // Written, loaded and written again: the same bytes.
    let again = graph::parse(&text, Path::new("o.ron")).unwrap();
    assert_eq!(graph::to_ron_with(&again, &reg), text);
    assert_eq!(again.nodes[&NodeId(0)].pos, Some([13.0, -7.0]));
}

#[test]
fn fmt_rewrites_files_and_check_names_those_that_differ() {
    let dir = temp_dir("fmt-cli");
    let canonical = std::fs::read_to_string(root().join("graphs/caves.ron")).unwrap();
    let good = dir.join("good.ron");
    let messy = dir.join("messy.ron");
    let commented = dir.join("commented.ron");
    std::fs::write(&good, &canonical).unwrap();
    let squashed: String = canonical
        .lines()
        .map(str::trim)
        .collect::<Vec<_>>()
        .join(" ");
    std::fs::write(&messy, &squashed).unwrap();
    std::fs::write(
        &commented,
        canonical.replacen("    nodes: [", "    // the rock\n    nodes: [", 1),
    )
    .unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_owned();

    let out = cascades(&["fmt", "--check", &s(&good)]);
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    assert!(out.stdout.is_empty(), "{out:?}");

    let out = cascades(&["fmt", "--check", &s(&good), &s(&messy), &s(&commented)]);
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("messy.ron") && stdout.contains("commented.ron"),
        "{stdout}"
    );
    assert!(!stdout.contains("good.ron"), "{stdout}");
    assert_eq!(
        std::fs::read_to_string(&messy).unwrap(),
        squashed,
        "--check changes nothing"
    );

    let out = cascades(&["fmt", &s(&good), &s(&messy), &s(&commented)]);
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("commented.ron") && stderr.contains("comments"),
        "{stderr}"
    );
    assert!(!stderr.contains("messy.ron"), "{stderr}");
    for p in [&good, &messy, &commented] {
        assert_eq!(
            std::fs::read_to_string(p).unwrap(),
            canonical,
            "{}",
            p.display()
        );
    }
    let out = cascades(&["fmt", "--check", &s(&good), &s(&messy), &s(&commented)]);
    assert_eq!(out.status.code(), Some(0), "{out:?}");

    // Not a graph: an error naming the file, exit 1, the file untouched.
    let junk = dir.join("junk.ron");
    std::fs::write(&junk, "not a graph").unwrap();
    let out = cascades(&["fmt", &s(&junk)]);
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("junk.ron"));
    assert_eq!(std::fs::read_to_string(&junk).unwrap(), "not a graph");
}

#[test]
fn muted_nodes_and_frames_round_trip_and_bad_frames_are_named() {
    let text = r#"(
    version: 3,
    name: "Framed",
    settings: (dims: (96, 256, 96), seed: 1),
    nodes: [
        (id: 0, type: "sphere", pos: (0.0, 0.0), muted: true),
        (id: 1, type: "box", pos: (0.0, 200.0)),
        (id: 2, type: "density_output", pos: (300.0, 0.0)),
    ],
    edges: [
        (0, "d", 2, "density"),
    ],
    frames: [
        (title: "Rock", color: (0.3, 0.4, 0.5), nodes: [0, 1]),
    ],
)
"#;
    let g = graph::parse(text, Path::new("framed.ron")).unwrap();
    assert!(g.nodes[&NodeId(0)].muted && !g.nodes[&NodeId(1)].muted);
    assert_eq!(g.frames.len(), 1);
    assert_eq!(g.frames[0].nodes, vec![NodeId(0), NodeId(1)]);
    // The canonical form writes what it read, byte for byte.
    assert_eq!(graph::to_ron_with(&g, &registry()), text);
    // A frame whose nodes are all gone is not written; one that lost a node keeps the others.
    let mut fewer = g.clone();
    fewer.nodes.remove(&NodeId(1));
    fewer.edges.clear();
    assert!(graph::to_ron(&fewer).contains("nodes: [0])"));

    for (bad, says) in [
        ("nodes: [0, 7]", "frame 0 \"Rock\": node 7 does not exist"),
        ("color: (2.0, 0.4, 0.5)", "must have components in [0, 1]"),
    ] {
        let broken = text
            .replace(
                "nodes: [0, 1]",
                if bad.starts_with("nodes") {
                    bad
                } else {
                    "nodes: [0, 1]"
                },
            )
            .replace(
                "color: (0.3, 0.4, 0.5)",
                if bad.starts_with("color") {
                    bad
                } else {
                    "color: (0.3, 0.4, 0.5)"
                },
            );
        let e = graph::parse(&broken, Path::new("bad.ron"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("bad.ron") && e.contains(says), "{e}");
    }
    let twice = text.replace(
        "    ],\n)",
        "        (title: \"Again\", nodes: [1]),\n    ],\n)",
    );
    let e = graph::parse(&twice, Path::new("twice.ron"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("node 1 is already in frame 0"), "{e}");
}
