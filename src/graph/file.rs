//! The graph file format (RON). Saved files are their own types: a `version` field with
//! migrations from older versions, layout (positions, view) optional so headless tools read the
//! same file, and unknown fields and node types kept so a round trip loses nothing.
//!
//! ```ron
//! (
//!     version: 2,
//!     name: "Sphere",
//!     settings: (dims: (64, 64, 64), seed: 1),
//!     nodes: [
//!         (id: 0, type: "sphere", params: {"radius": 0.8}, pos: (0.0, 0.0)),
//!         (id: 1, type: "density_output"),
//!     ],
//!     // from node, from output, to node, to input
//!     edges: [(0, "d", 1, "density")],
//!     // optional; rate in particles per second, spread in world units
//!     waterfalls: [(position: (0.0, 2.0, 0.0), rate: 1500.0, spread: 0.04)],
//! )
//! ```

use super::{
    Attractor, Edge, Extra, Graph, Node, NodeId, PortRef, Settings, Swarm, Waterfall, DEFAULT_DIMS,
};
use crate::nodes::ParamValue;
use ron::extensions::Extensions;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The version this program writes. Older files are migrated on load.
pub const FORMAT_VERSION: u32 = 2;

/// A graph file that could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The text is not a graph file (syntax or structure), at a position.
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// Written by a newer version of the program.
    #[error("{path}: format version {found} is newer than this program's {FORMAT_VERSION}")]
    TooNew {
        /// The file.
        path: PathBuf,
        /// The version found.
        found: u32,
    },
    /// Well-formed but inconsistent (duplicate ids, edges to missing nodes...).
    #[error("{path}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// A graph file that could not be written. The previous file, if any, is untouched.
#[derive(Debug, thiserror::Error)]
#[error("cannot save {path}: {source}")]
pub struct SaveError {
    /// The destination.
    pub path: PathBuf,
    /// The cause.
    pub source: std::io::Error,
}

#[derive(Deserialize)]
struct FileV2 {
    version: u32,
    #[serde(default)]
    name: String,
    #[serde(default)]
    settings: SettingsFile,
    #[serde(default)]
    nodes: Vec<NodeFile>,
    #[serde(default)]
    edges: Vec<(u32, String, u32, String)>,
    #[serde(default)]
    swarm: Option<SwarmFile>,
    #[serde(default)]
    view: Option<ron::Value>,
    #[serde(default)]
    waterfalls: Vec<Waterfall>,
}

/// The `swarm` section; fields left out take [`Swarm::default`]'s values.
#[derive(Deserialize)]
struct SwarmFile {
    #[serde(default = "default_count")]
    count: u32,
    #[serde(default = "default_speed")]
    speed: f32,
    #[serde(default = "default_size")]
    size: f32,
    #[serde(default = "default_swarm_seed")]
    seed: u32,
    #[serde(default = "default_attractors")]
    attractors: Vec<Attractor>,
}

fn default_count() -> u32 {
    Swarm::default().count
}

fn default_speed() -> f32 {
    Swarm::default().speed
}

fn default_size() -> f32 {
    Swarm::default().size
}

fn default_swarm_seed() -> u32 {
    Swarm::default().seed
}

fn default_attractors() -> Vec<Attractor> {
    Swarm::default().attractors
}

#[derive(Deserialize)]
struct SettingsFile {
    #[serde(default = "default_dims")]
    dims: [u32; 3],
    #[serde(default = "default_seed")]
    seed: u32,
}

impl Default for SettingsFile {
    fn default() -> Self {
        SettingsFile {
            dims: DEFAULT_DIMS,
            seed: default_seed(),
        }
    }
}

fn default_dims() -> [u32; 3] {
    DEFAULT_DIMS
}

fn default_seed() -> u32 {
    Settings::default().seed
}

#[derive(Deserialize)]
struct NodeFile {
    id: u32,
    #[serde(rename = "type")]
    kind: String,
    #[serde(default)]
    params: BTreeMap<String, ParamValue>,
    #[serde(default)]
    pos: Option<[f32; 2]>,
}

const TOP_FIELDS: &[&str] = &[
    "version",
    "name",
    "settings",
    "nodes",
    "edges",
    "view",
    "waterfalls",
    "swarm",
];
const SWARM_FIELDS: &[&str] = &["count", "speed", "size", "seed", "attractors"];
const SETTINGS_FIELDS: &[&str] = &["dims", "seed"];
const NODE_FIELDS: &[&str] = &["id", "type", "params", "pos"];

fn options() -> ron::Options {
    ron::Options::default().with_default_extension(Extensions::IMPLICIT_SOME)
}

/// Reads and parses a graph file.
pub fn load(path: &Path) -> Result<Graph, LoadError> {
    let text = std::fs::read_to_string(path).map_err(|source| LoadError::Io {
        path: path.to_owned(),
        source,
    })?;
    parse(&text, path)
}

/// Parses graph file text; `path` names the file in messages.
pub fn parse(text: &str, path: &Path) -> Result<Graph, LoadError> {
    let spanned = |e: ron::error::SpannedError| LoadError::Parse {
        path: path.to_owned(),
        line: e.span.start.line,
        column: e.span.start.col,
        message: e.code.to_string(),
    };
    let mut value: ron::Value = options().from_str(text).map_err(spanned)?;
    let version = match field(&value, "version") {
        Some(ron::Value::Number(n)) => n.into_f64() as u32,
        _ => {
            return Err(LoadError::Invalid {
                path: path.to_owned(),
                message: "missing `version` field (expected `version: 2`)".into(),
            })
        }
    };
    if version > FORMAT_VERSION {
        return Err(LoadError::TooNew {
            path: path.to_owned(),
            found: version,
        });
    }
    let file: FileV2 = if version == FORMAT_VERSION {
        // Typed parse of the text itself, so structural errors carry line:column.
        options().from_str(text).map_err(spanned)?
    } else {
        migrate(&mut value, version).map_err(|message| LoadError::Invalid {
            path: path.to_owned(),
            message,
        })?;
        value.clone().into_rust().map_err(|e| LoadError::Invalid {
            path: path.to_owned(),
            message: format!("after migrating from version {version}: {e}"),
        })?
    };
    build(file, &value).map_err(|message| LoadError::Invalid {
        path: path.to_owned(),
        message,
    })
}

/// Upgrades an older file's value tree to [`FORMAT_VERSION`], one version at a time.
fn migrate(value: &mut ron::Value, from: u32) -> Result<(), String> {
    let mut version = from;
    while version < FORMAT_VERSION {
        match version {
            // Version 1 stored params as a list of (name, value) pairs.
            1 => {
                for node in seq_mut(value, "nodes") {
                    if let Some(params) = field_mut(node, "params") {
                        if let ron::Value::Seq(pairs) = params {
                            let map = pairs
                                .drain(..)
                                .map(|pair| match pair {
                                    ron::Value::Seq(mut kv) if kv.len() == 2 => {
                                        let v = kv.pop().unwrap_or(ron::Value::Unit);
                                        let k = kv.pop().unwrap_or(ron::Value::Unit);
                                        Ok((k, v))
                                    }
                                    other => Err(format!(
                                        "version 1 params must be (name, value) pairs, found {other:?}"
                                    )),
                                })
                                .collect::<Result<ron::Map, String>>()?;
                            *params = ron::Value::Map(map);
                        }
                    }
                }
            }
            v => return Err(format!("no migration from format version {v}")),
        }
        version += 1;
    }
    if let Some(v) = field_mut(value, "version") {
        *v = ron::Value::Number(ron::value::Number::U32(FORMAT_VERSION));
    }
    Ok(())
}

fn key(name: &str) -> ron::Value {
    ron::Value::String(name.to_owned())
}

fn field<'a>(value: &'a ron::Value, name: &str) -> Option<&'a ron::Value> {
    match value {
        ron::Value::Map(m) => m.get(&key(name)),
        _ => None,
    }
}

fn field_mut<'a>(value: &'a mut ron::Value, name: &str) -> Option<&'a mut ron::Value> {
    match value {
        ron::Value::Map(m) => m.get_mut(&key(name)),
        _ => None,
    }
}

fn seq_mut<'a>(value: &'a mut ron::Value, name: &str) -> impl Iterator<Item = &'a mut ron::Value> {
    match field_mut(value, name) {
        Some(ron::Value::Seq(items)) => items.iter_mut(),
        _ => [].iter_mut(),
    }
}

/// The fields of a struct-like value that are not in `known`.
fn extra_fields(value: Option<&ron::Value>, known: &[&str]) -> Extra {
    let mut extra = Extra::new();
    if let Some(ron::Value::Map(m)) = value {
        for (k, v) in m.iter() {
            if let ron::Value::String(k) = k {
                if !known.contains(&k.as_str()) {
                    extra.insert(k.clone(), v.clone());
                }
            }
        }
    }
    extra
}

fn build(file: FileV2, value: &ron::Value) -> Result<Graph, String> {
    debug_assert_eq!(file.version, FORMAT_VERSION);
    let mut graph = Graph::new(file.name);
    graph.settings = Settings {
        dims: file.settings.dims,
        seed: file.settings.seed,
        extra: extra_fields(field(value, "settings"), SETTINGS_FIELDS),
    };
    if let Some(s) = file.swarm {
        let swarm = Swarm {
            count: s.count,
            speed: s.speed,
            size: s.size,
            seed: s.seed,
            attractors: s.attractors,
            extra: extra_fields(field(value, "swarm"), SWARM_FIELDS),
        };
        swarm.check()?;
        graph.swarm = Some(swarm);
    }
    graph.view = file.view;
    for (i, w) in file.waterfalls.iter().enumerate() {
        if let Some(problem) = w.problem() {
            return Err(format!("waterfall {i}: {problem}"));
        }
    }
    graph.waterfalls = file.waterfalls;
    graph.extra = extra_fields(Some(value), TOP_FIELDS);
    let node_values: Vec<&ron::Value> = match field(value, "nodes") {
        Some(ron::Value::Seq(items)) => items.iter().collect(),
        _ => Vec::new(),
    };
    for (i, n) in file.nodes.into_iter().enumerate() {
        let id = NodeId(n.id);
        let node = Node {
            id,
            kind: n.kind,
            params: n.params,
            pos: n.pos,
            extra: extra_fields(node_values.get(i).copied(), NODE_FIELDS),
        };
        if graph.nodes.insert(id, node).is_some() {
            return Err(format!("node id {} is used twice", n.id));
        }
    }
    for (from, out, to, inp) in file.edges {
        for n in [from, to] {
            if !graph.nodes.contains_key(&NodeId(n)) {
                return Err(format!(
                    "edge ({from}, \"{out}\", {to}, \"{inp}\") names node {n}, which does not exist"
                ));
            }
        }
        let to = PortRef::new(NodeId(to), inp);
        if let Some(e) = graph.edge_into(&to) {
            return Err(format!(
                "input '{}' of node {} has two edges (from node {} and node {from})",
                to.port, to.node.0, e.from.node.0
            ));
        }
        graph.connect(PortRef::new(NodeId(from), out), to);
    }
    Ok(graph)
}

fn ron_str<T: serde::Serialize + ?Sized>(v: &T) -> String {
    // Serialising plain data (numbers, strings, maps of them) cannot fail.
    ron::to_string(v).unwrap_or_else(|e| format!("() /* {e} */"))
}

fn write_extra(out: &mut String, extra: &Extra, indent: &str) {
    for (k, v) in extra {
        let _ = writeln!(out, "{indent}{k}: {},", ron_str(v));
    }
}

/// Serialises a graph in the current format (deterministic: same graph, same bytes).
pub fn to_ron(graph: &Graph) -> String {
    let mut out = String::new();
    let s = &graph.settings;
    let _ = writeln!(out, "(");
    let _ = writeln!(out, "    version: {FORMAT_VERSION},");
    let _ = writeln!(out, "    name: {},", ron_str(&graph.name));
    let mut settings = format!("dims: {}, seed: {}", ron_str(&s.dims), s.seed);
    for (k, v) in &s.extra {
        let _ = write!(settings, ", {k}: {}", ron_str(v));
    }
    let _ = writeln!(out, "    settings: ({settings}),");
    let _ = writeln!(out, "    nodes: [");
    for node in graph.nodes.values() {
        let mut line = format!("id: {}, type: {}", node.id.0, ron_str(&node.kind));
        if !node.params.is_empty() {
            let _ = write!(line, ", params: {}", ron_str(&node.params));
        }
        if let Some(pos) = node.pos {
            let _ = write!(line, ", pos: ({}, {})", ron_str(&pos[0]), ron_str(&pos[1]));
        }
        for (k, v) in &node.extra {
            let _ = write!(line, ", {k}: {}", ron_str(v));
        }
        let _ = writeln!(out, "        ({line}),");
    }
    let _ = writeln!(out, "    ],");
    let _ = writeln!(out, "    edges: [");
    for Edge { from, to } in &graph.edges {
        let _ = writeln!(
            out,
            "        ({}, {}, {}, {}),",
            from.node.0,
            ron_str(&from.port),
            to.node.0,
            ron_str(&to.port)
        );
    }
    let _ = writeln!(out, "    ],");
    if let Some(s) = &graph.swarm {
        let _ = writeln!(out, "    swarm: (");
        let _ = writeln!(
            out,
            "        count: {}, speed: {}, size: {}, seed: {},",
            s.count,
            ron_str(&s.speed),
            ron_str(&s.size),
            s.seed
        );
        let _ = writeln!(out, "        attractors: [");
        for a in &s.attractors {
            let _ = writeln!(out, "            {},", ron_str(a));
        }
        let _ = writeln!(out, "        ],");
        write_extra(&mut out, &s.extra, "        ");
        let _ = writeln!(out, "    ),");
    }
    if let Some(view) = &graph.view {
        let _ = writeln!(out, "    view: {},", ron_str(view));
    }
    if !graph.waterfalls.is_empty() {
        let _ = writeln!(out, "    waterfalls: [");
        for w in &graph.waterfalls {
            let [x, y, z] = w.position.map(|c| ron_str(&c));
            let _ = writeln!(
                out,
                "        (position: ({x}, {y}, {z}), rate: {}, spread: {}),",
                ron_str(&w.rate),
                ron_str(&w.spread)
            );
        }
        let _ = writeln!(out, "    ],");
    }
    write_extra(&mut out, &graph.extra, "    ");
    let _ = writeln!(out, ")");
    out
}

/// Writes `graph` to `path` atomically: a temporary file beside it, flushed, then renamed over
/// the destination. On any failure the old file is untouched and the temporary is removed.
pub fn save(graph: &Graph, path: &Path) -> Result<(), SaveError> {
    crate::write_atomic(path, to_ron(graph).as_bytes()).map_err(|source| SaveError {
        path: path.to_owned(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = r#"(
    version: 2,
    name: "Small",
    settings: (dims: (32, 32, 32), seed: 3, future_setting: "keep me"),
    nodes: [
        (id: 0, type: "sphere", params: {"radius": 0.5}, pos: (10.0, 20.0)),
        (id: 1, type: "density_output", colour_tag: 7),
        (id: 5, type: "node_from_the_future", params: {"k": [1.0, 2.0]}),
    ],
    edges: [(0, "d", 1, "density")],
    future_top: [1, 2, 3],
)"#;

    #[test]
    fn round_trip_keeps_unknown_fields_and_nodes() {
        let g = parse(SMALL, Path::new("small.ron")).unwrap();
        assert_eq!(g.settings.dims, [32, 32, 32]);
        assert_eq!(g.nodes[&NodeId(0)].pos, Some([10.0, 20.0]));
        assert_eq!(g.nodes[&NodeId(5)].kind, "node_from_the_future");
        assert!(g.nodes[&NodeId(1)].extra.contains_key("colour_tag"));
        assert!(g.settings.extra.contains_key("future_setting"));
        assert!(g.extra.contains_key("future_top"));
        let text = to_ron(&g);
        let g2 = parse(&text, Path::new("again.ron")).unwrap();
        assert_eq!(g, g2);
        assert_eq!(text, to_ron(&g2), "writing is deterministic");
    }

    #[test]
    fn swarm_section_round_trips_and_defaults_when_absent() {
        let g = parse(SMALL, Path::new("small.ron")).unwrap();
        assert_eq!(g.swarm, None);
        assert_eq!(g.swarm_or_default(), Swarm::default());
        let text = r#"(version: 2, nodes: [], edges: [],
            swarm: (count: 500, speed: 0.4, later: 3,
                attractors: [
                    (center: (0.0, 0.5, 0.0), waves: [(amplitude: (0.5, 1.0, 0.5), frequency: (0.2, 0.1, 0.3))]),
                    (waves: []),
                ]))"#;
        let g = parse(text, Path::new("s.ron")).unwrap();
        let s = g.swarm.clone().unwrap();
        assert_eq!((s.count, s.speed), (500, 0.4));
        assert_eq!(
            s.size,
            Swarm::default().size,
            "fields left out take defaults"
        );
        assert_eq!(s.attractors[0].waves[0].phase, [0.0; 3]);
        assert!(s.extra.contains_key("later"), "unknown fields are kept");
        let again = parse(&to_ron(&g), Path::new("again.ron")).unwrap();
        assert_eq!(g, again);
        let mut d = g.clone();
        d.swarm = Some(Swarm::default());
        assert_eq!(parse(&to_ron(&d), Path::new("d.ron")).unwrap(), d);
    }

    #[test]
    fn bad_swarm_values_are_clear_errors() {
        for (section, wanted) in [
            ("(speed: NaN)", "swarm.speed = NaN"),
            ("(count: 99999999)", "swarm.count"),
            ("(size: -1.0)", "swarm.size"),
            ("(attractors: [(waves: [])])", "exactly 2"),
            (
                "(attractors: [(center: (0.0, 1e9, 0.0)), ()])",
                "swarm.attractors[0].center[1]",
            ),
        ] {
            let text = format!("(version: 2, nodes: [], edges: [], swarm: {section})");
            let err = parse(&text, Path::new("bad.ron")).unwrap_err().to_string();
            assert!(err.contains(wanted), "{section}: {err}");
            assert!(err.starts_with("bad.ron"), "{err}");
        }
    }

    #[test]
    fn layout_is_optional() {
        let g = parse(
            r#"(version: 2, nodes: [(id: 0, type: "sphere")], edges: [])"#,
            Path::new("x.ron"),
        )
        .unwrap();
        assert_eq!(g.nodes[&NodeId(0)].pos, None);
        assert_eq!(g.settings.dims, DEFAULT_DIMS);
    }

    #[test]
    fn version_1_params_migrate() {
        let v1 = r#"(version: 1, nodes: [(id: 0, type: "sphere", params: [("radius", 0.25)])], edges: [])"#;
        let g = parse(v1, Path::new("old.ron")).unwrap();
        assert_eq!(
            g.nodes[&NodeId(0)].params["radius"],
            ParamValue::Scalar(0.25)
        );
    }

    #[test]
    fn errors_name_the_place() {
        let err = parse("(version: 2, nodes: [(id: 0, type: ", Path::new("cut.ron")).unwrap_err();
        assert!(err.to_string().starts_with("cut.ron:1:"), "{err}");
        let err = parse(
            "(version: 2,\n nodes: [(id: \"zero\", type: \"x\")])",
            Path::new("t.ron"),
        )
        .unwrap_err();
        assert!(err.to_string().starts_with("t.ron:2:"), "{err}");
        let err = parse("(version: 9, nodes: [])", Path::new("new.ron")).unwrap_err();
        assert!(err.to_string().contains("newer"), "{err}");
        let err = parse(
            "(version: 2, nodes: [(id: 0, type: \"a\")], edges: [(0, \"d\", 4, \"x\")])",
            Path::new("e.ron"),
        )
        .unwrap_err();
        assert!(
            err.to_string().contains("node 4, which does not exist"),
            "{err}"
        );
        let err = load(Path::new("/nonexistent/dir/graph.ron")).unwrap_err();
        assert!(
            err.to_string().contains("/nonexistent/dir/graph.ron"),
            "{err}"
        );
    }

    #[test]
    fn waterfalls_round_trip_and_default_to_none() {
        let g = parse(SMALL, Path::new("small.ron")).unwrap();
        assert!(g.waterfalls.is_empty());
        let text = r#"(version: 2, nodes: [], edges: [],
            waterfalls: [(position: (0.1, 2.0, -0.2), rate: 800.0, spread: 0.05), (position: (0.0, 1.0, 0.0))])"#;
        let g = parse(text, Path::new("w.ron")).unwrap();
        assert_eq!(g.waterfalls.len(), 2);
        assert_eq!(g.waterfalls[0].rate, 800.0);
        assert_eq!(g.waterfalls[1], Waterfall::at([0.0, 1.0, 0.0]));
        let again = parse(&to_ron(&g), Path::new("again.ron")).unwrap();
        assert_eq!(again, g);
    }

    #[test]
    fn bad_waterfalls_are_refused_with_a_reason() {
        for (field, want) in [
            ("position: (NaN, 0.0, 0.0)", "finite"),
            ("position: (0.0, 1e9, 0.0)", "far"),
            ("position: (0.0, 0.0, 0.0), rate: -1.0", "rate"),
            ("position: (0.0, 0.0, 0.0), rate: 1e12", "rate"),
            ("position: (0.0, 0.0, 0.0), rate: inf", "rate"),
            ("position: (0.0, 0.0, 0.0), spread: 5.0", "spread"),
        ] {
            let text = format!("(version: 2, nodes: [], waterfalls: [({field})])");
            let err = parse(&text, Path::new("bad.ron")).unwrap_err().to_string();
            assert!(
                err.contains("waterfall 0") && err.contains(want),
                "{field}: {err}"
            );
        }
    }

    #[test]
    fn failed_save_leaves_old_file() {
        let dir = std::env::temp_dir().join(format!("cascades-save-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("g.ron");
        std::fs::write(&path, "old").unwrap();
        let g = parse(SMALL, Path::new("small.ron")).unwrap();
        save(&g, &path).unwrap();
        assert_eq!(
            parse(&std::fs::read_to_string(&path).unwrap(), &path).unwrap(),
            g
        );
        // A directory where the file should go: the rename fails, nothing else changes.
        let blocked = dir.join("blocked.ron");
        std::fs::create_dir_all(blocked.join("inner")).unwrap();
        assert!(save(&g, &blocked).is_err());
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
            .collect();
        assert!(leftovers.is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
