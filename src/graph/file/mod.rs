//! The graph file format (RON). Saved files are their own types: a `version` field with
//! migrations from older versions, layout (positions, view) optional so headless tools read the
//! same file, and unknown fields and node types kept so a round trip loses nothing. Loading
//! is linear in the file's size and bounded by [`Limits`] (checked by a pre-scan before the text
//! is parsed); every error names `file:line:column`, or the node, edge or field.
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
//!     edges: [
//!         (0, "d", 1, "density"),
//!     ],
//!     // optional; rate in particles per second, spread in world units
//!     waterfalls: [(position: (0.0, 2.0, 0.0), rate: 1500.0, spread: 0.04)],
//! )
//! ```

use super::{Edge, Extra, Graph, Node, NodeId, PortRef, Settings, Swarm};
use ron::extensions::Extensions;
use std::collections::HashMap;
use std::io::Read as _;
use std::path::{Path, PathBuf};

use super::scan::{position, scan};

mod records;
mod write;

use records::*;
use write::ron_str;
pub use write::{def_to_ron, fragment_to_ron, rounded_pos, save, save_with, to_ron, to_ron_with};

/// The version this program writes. Older files are migrated on load.
/// Version 3 added `groups` (local subgraphs); version 2 files read as they are.
pub const FORMAT_VERSION: u32 = 3;

/// Largest graph file that is read (64 MiB); a larger one is refused before it is read.
pub const MAX_FILE_BYTES: u64 = 64 * 1024 * 1024;
/// Most nodes one graph file may hold; counted before the file is parsed.
pub const MAX_NODES: usize = 1_000_000;
/// Longest string literal (in bytes of file text) a graph file may hold (64 KiB): names, node
/// types and port names are short, and the RON parser's cost grows with the square of an
/// escaped string's length.
pub const MAX_STRING_BYTES: usize = 64 * 1024;

/// Bounds on what the loader accepts, checked before parsing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Largest file, in bytes.
    pub max_bytes: u64,
    /// Most nodes.
    pub max_nodes: usize,
    /// Longest string literal, in bytes of file text.
    pub max_string_bytes: usize,
}

impl Limits {
    /// [`MAX_FILE_BYTES`], [`MAX_NODES`], [`MAX_STRING_BYTES`].
    pub const DEFAULT: Limits = Limits {
        max_bytes: MAX_FILE_BYTES,
        max_nodes: MAX_NODES,
        max_string_bytes: MAX_STRING_BYTES,
    };
}

impl Default for Limits {
    fn default() -> Self {
        Limits::DEFAULT
    }
}

/// A graph file that could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read. The cause is part of the message (not a separate source),
    /// so a report that prints error chains says it once.
    #[error("{path}: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        cause: std::io::Error,
    },
    /// The path names a folder, a FIFO, a device...: only regular files are read.
    #[error("{path}: not a regular file (graphs are read from plain files only)")]
    NotAFile {
        /// The path.
        path: PathBuf,
    },
    /// The file is larger than [`Limits::max_bytes`].
    #[error("{path}: {bytes} bytes is beyond the {} MiB limit of a graph file", limit / (1024 * 1024))]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its size.
        bytes: u64,
        /// The limit.
        limit: u64,
    },
    /// The file holds more nodes than [`Limits::max_nodes`].
    #[error("{path}: {nodes} nodes is beyond the limit of {limit} nodes in a graph file")]
    TooManyNodes {
        /// The file.
        path: PathBuf,
        /// Nodes found.
        nodes: usize,
        /// The limit.
        limit: usize,
    },
    /// The text is not a graph file (encoding, syntax or structure), at a position.
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column (in characters).
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// Written by a newer version of the program.
    #[error("{path}:{line}:{column}: format version {found} is newer than this program's {FORMAT_VERSION}")]
    TooNew {
        /// The file.
        path: PathBuf,
        /// 1-based line of the version value.
        line: usize,
        /// 1-based column of the version value.
        column: usize,
        /// The version found.
        found: u64,
    },
    /// Well-formed but inconsistent (duplicate ids, edges to missing nodes...); the message
    /// names the node, edge or field.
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
#[error("cannot save {path}: {cause}")]
pub struct SaveError {
    /// The destination.
    pub path: PathBuf,
    /// The cause (part of the message, not a separate source).
    pub cause: std::io::Error,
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
    "frames",
    "camera",
    "groups",
];
const SWARM_FIELDS: &[&str] = &["count", "speed", "size", "seed", "attractors"];
const SETTINGS_FIELDS: &[&str] = &["dims", "seed"];
const NODE_FIELDS: &[&str] = &["id", "type", "params", "pos", "muted"];

fn options() -> ron::Options {
    ron::Options::default().with_default_extension(Extensions::IMPLICIT_SOME)
}

/// Reads and parses a graph file within [`Limits::DEFAULT`].
pub fn load(path: &Path) -> Result<Graph, LoadError> {
    load_with_limits(path, &Limits::DEFAULT)
}

/// Reads and parses a graph file. Only a regular file is opened (a FIFO or device would block
/// or never end); its size is checked before it is read.
pub fn load_with_limits(path: &Path, limits: &Limits) -> Result<Graph, LoadError> {
    let io = |cause| LoadError::Io {
        path: path.to_owned(),
        cause,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(LoadError::NotAFile {
            path: path.to_owned(),
        });
    }
    let too_large = |bytes| LoadError::TooLarge {
        path: path.to_owned(),
        bytes,
        limit: limits.max_bytes,
    };
    if meta.len() > limits.max_bytes {
        return Err(too_large(meta.len()));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    // The file may grow between the check and the read: read one byte past the limit at most.
    std::fs::File::open(path)
        .and_then(|f| f.take(limits.max_bytes + 1).read_to_end(&mut bytes))
        .map_err(io)?;
    if bytes.len() as u64 > limits.max_bytes {
        return Err(too_large(bytes.len() as u64));
    }
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        let at = e.valid_up_to();
        // The valid prefix is text; the position is counted in it.
        let prefix = std::str::from_utf8(&bytes[..at]).unwrap_or_default();
        let (line, column) = position(prefix, at);
        LoadError::Parse {
            path: path.to_owned(),
            line,
            column,
            message: format!("invalid UTF-8 at byte {at} (a graph file is text)"),
        }
    })?;
    parse_with_limits(text, path, limits)
}

/// Parses graph file text within [`Limits::DEFAULT`]; `path` names the file in messages.
pub fn parse(text: &str, path: &Path) -> Result<Graph, LoadError> {
    parse_with_limits(text, path, &Limits::DEFAULT)
}

/// Parses graph file text; `path` names the file in messages. Limits are checked by a linear
/// scan before the text is parsed.
pub fn parse_with_limits(text: &str, path: &Path, limits: &Limits) -> Result<Graph, LoadError> {
    // Some editors start UTF-8 files with a byte order mark; positions are counted without it,
    // as those editors show the text.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let at = |offset: usize, message: String| {
        let (line, column) = position(text, offset);
        LoadError::Parse {
            path: path.to_owned(),
            line,
            column,
            message,
        }
    };
    if text.len() as u64 > limits.max_bytes {
        return Err(LoadError::TooLarge {
            path: path.to_owned(),
            bytes: text.len() as u64,
            limit: limits.max_bytes,
        });
    }
    let scanned = scan(text, limits.max_string_bytes).map_err(|(o, m)| at(o, m))?;
    if scanned.nodes > limits.max_nodes {
        return Err(LoadError::TooManyNodes {
            path: path.to_owned(),
            nodes: scanned.nodes,
            limit: limits.max_nodes,
        });
    }
    let spanned = |e: ron::error::SpannedError| LoadError::Parse {
        path: path.to_owned(),
        line: e.span.start.line,
        column: e.span.start.col,
        message: ron_message(&e.code),
    };
    let value: ron::Value = options().from_str(text).map_err(spanned)?;
    let version_at = scanned.version_at.unwrap_or(0);
    let version = match &value {
        ron::Value::Map(_) => match field(&value, "version") {
            Some(v) => version_number(v).map_err(|m| at(version_at, m))?,
            None => {
                return Err(at(
                    0,
                    format!("missing `version` field (expected `version: {FORMAT_VERSION}`)"),
                ))
            }
        },
        _ => {
            return Err(at(
                0,
                format!("not a graph file: expected `(version: {FORMAT_VERSION}, ...)`"),
            ))
        }
    };
    if version > u64::from(FORMAT_VERSION) {
        let (line, column) = position(text, version_at);
        return Err(LoadError::TooNew {
            path: path.to_owned(),
            line,
            column,
            found: version,
        });
    }
    // Typed parses of the text itself, so structural errors carry line:column.
    let file: FileOf<NodeFile> = match version {
        1 => migrate_v1(options().from_str(text).map_err(spanned)?),
        // Version 3 only added `groups`, which a version 2 file does not have.
        2 | 3 => options().from_str(text).map_err(spanned)?,
        v => {
            return Err(at(
                version_at,
                format!("format version {v} does not exist (versions start at 1)"),
            ))
        }
    };
    build(file, &value).map_err(|message| LoadError::Invalid {
        path: path.to_owned(),
        message,
    })
}

/// Version 1 stored params as a list of `(name, value)` pairs; everything else is as in
/// version 2.
fn migrate_v1(file: FileOf<NodeFileV1>) -> FileOf<NodeFile> {
    FileOf {
        _version: ron::Value::Number(ron::value::Number::U32(FORMAT_VERSION)),
        name: file.name,
        settings: file.settings,
        nodes: file.nodes.into_iter().map(|n| n.0).collect(),
        edges: file.edges,
        swarm: file.swarm,
        view: file.view,
        waterfalls: file.waterfalls,
        frames: file.frames,
        camera: file.camera,
        groups: file.groups,
    }
}

/// The format version a `version` value names: a whole number from 1 up.
fn version_number(v: &ron::Value) -> Result<u64, String> {
    use ron::value::Number as N;
    let expected = format!("expected a whole number such as `version: {FORMAT_VERSION}`");
    let n = match v {
        ron::Value::Number(n) => n,
        ron::Value::String(s) => {
            return Err(format!(
                "version is the string {}, not a number ({expected})",
                ron_str(s)
            ))
        }
        _ => return Err(format!("version is not a number ({expected})")),
    };
    let whole: Option<u64> = match *n {
        N::I8(x) => u64::try_from(x).ok(),
        N::I16(x) => u64::try_from(x).ok(),
        N::I32(x) => u64::try_from(x).ok(),
        N::I64(x) => u64::try_from(x).ok(),
        N::U8(x) => Some(x.into()),
        N::U16(x) => Some(x.into()),
        N::U32(x) => Some(x.into()),
        N::U64(x) => Some(x),
        _ => None,
    };
    let shown = match *n {
        N::F32(x) => x.get().to_string(),
        N::F64(x) => x.get().to_string(),
        N::I8(x) => x.to_string(),
        N::I16(x) => x.to_string(),
        N::I32(x) => x.to_string(),
        N::I64(x) => x.to_string(),
        N::U8(x) => x.to_string(),
        N::U16(x) => x.to_string(),
        N::U32(x) => x.to_string(),
        N::U64(x) => x.to_string(),
        _ => "this value".to_owned(),
    };
    match whole {
        Some(w) if w <= u64::from(u32::MAX) => Ok(w),
        _ => Err(format!(
            "version {shown} is not a format version ({expected})"
        )),
    }
}

/// ron's message for an error, in words (ron prints some causes with Rust's debug text).
fn ron_message(code: &ron::Error) -> String {
    let text = code.to_string();
    // Debug text of ron's own types never helps a reader; say what was expected instead.
    if ["Seq(", "Map(", "String(", "Number(", "Some("]
        .iter()
        .any(|d| text.contains(d))
    {
        return "unexpected value here".to_owned();
    }
    text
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

fn build(file: FileOf<NodeFile>, value: &ron::Value) -> Result<Graph, String> {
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
    graph.camera = file.camera;
    graph.extra = extra_fields(Some(value), TOP_FIELDS);
    for mut def in file.groups {
        def.check()
            .map_err(|e| format!("group {}: {e}", ron_str(&def.id)))?;
        if graph.groups.iter().any(|g| g.id == def.id) {
            return Err(format!("group {} is defined twice", ron_str(&def.id)));
        }
        def.source = PathBuf::from(format!("group {}", def.id));
        graph.groups.push(def);
    }
    graph.groups.sort_by(|a, b| a.id.cmp(&b.id));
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
            muted: n.muted,
            extra: extra_fields(node_values.get(i).copied(), NODE_FIELDS),
        };
        if graph.nodes.insert(id, node).is_some() {
            return Err(format!("node id {} is used twice", n.id));
        }
    }
    // Edges are checked against a map of the inputs seen so far and sorted once: loading is
    // linear in the size of the graph.
    let mut into: HashMap<PortRef, u32> = HashMap::with_capacity(file.edges.len());
    let mut edges = Vec::with_capacity(file.edges.len());
    for (from, out, to, inp) in file.edges {
        for n in [from, to] {
            if !graph.nodes.contains_key(&NodeId(n)) {
                return Err(format!(
                    "edge ({from}, {}, {to}, {}) names node {n}, which does not exist",
                    ron_str(&out),
                    ron_str(&inp)
                ));
            }
        }
        let to = PortRef::new(NodeId(to), inp);
        if let Some(first) = into.insert(to.clone(), from) {
            return Err(format!(
                "input {} of node {} has two edges (from node {first} and node {from})",
                ron_str(&to.port),
                to.node.0
            ));
        }
        edges.push(Edge {
            from: PortRef::new(NodeId(from), out),
            to,
        });
    }
    edges.sort();
    graph.edges = edges;
    let mut framed: HashMap<NodeId, usize> = HashMap::new();
    for (i, mut f) in file.frames.into_iter().enumerate() {
        if let Some(problem) = f.problem(&graph) {
            return Err(format!("frame {i} {}: {problem}", ron_str(&f.title)));
        }
        f.nodes.sort();
        f.nodes.dedup();
        for n in &f.nodes {
            if let Some(first) = framed.insert(*n, i) {
                return Err(format!(
                    "frame {i} {}: node {} is already in frame {first}",
                    ron_str(&f.title),
                    n.0
                ));
            }
        }
        graph.frames.push(f);
    }
    Ok(graph)
}

#[cfg(test)]
mod tests {
    use super::super::{Waterfall, DEFAULT_DIMS};
    use super::*;
    use crate::nodes::ParamValue;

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
            .filter(|e| {
                e.file_name()
                    .to_string_lossy()
                    .contains(crate::files::TEMP_MARKER)
            })
            .collect();
        assert!(leftovers.is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
