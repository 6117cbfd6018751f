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

use super::{
    Attractor, Edge, Extra, Graph, Node, NodeId, PortRef, Settings, Swarm, Waterfall, DEFAULT_DIMS,
};
use crate::nodes::{NodeRegistry, ParamValue};
use ron::extensions::Extensions;
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::io::Read as _;
use std::path::{Path, PathBuf};

use super::scan::{position, scan};

/// The version this program writes. Older files are migrated on load.
pub const FORMAT_VERSION: u32 = 2;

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

/// The file's top level; `N` is the node record of the file's version.
// Renamed so parser messages say `graph`, `node`... rather than the Rust type's name.
#[derive(Deserialize)]
#[serde(rename = "graph", bound(deserialize = "N: Deserialize<'de>"))]
struct FileOf<N> {
    #[serde(rename = "version")]
    _version: ron::Value,
    #[serde(default)]
    name: String,
    #[serde(default)]
    settings: SettingsFile,
    #[serde(default = "Vec::new")]
    nodes: Vec<N>,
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
#[serde(rename = "swarm")]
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
#[serde(rename = "settings")]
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

/// A node as the current version stores it: params as a map.
#[derive(Deserialize)]
#[serde(try_from = "NodeRecord<ParamMap>")]
struct NodeFile {
    id: u32,
    kind: String,
    params: BTreeMap<String, ParamValue>,
    pos: Option<[f32; 2]>,
}

/// A node as version 1 stored it: params as a list of `(name, value)` pairs.
#[derive(Deserialize)]
#[serde(try_from = "NodeRecord<ParamPairs>")]
struct NodeFileV1(NodeFile);

/// The fields of a node record, before the position is checked.
#[derive(Deserialize)]
#[serde(rename = "node", bound(deserialize = "P: Deserialize<'de> + Default"))]
struct NodeRecord<P> {
    id: u32,
    #[serde(rename = "type")]
    kind: String,
    #[serde(default)]
    params: P,
    // f64, so a coordinate beyond f32's range is reported rather than read as infinity.
    #[serde(default)]
    pos: Option<[f64; 2]>,
}

impl<P: Into<BTreeMap<String, ParamValue>>> TryFrom<NodeRecord<P>> for NodeFile {
    type Error = String;

    fn try_from(r: NodeRecord<P>) -> Result<Self, String> {
        let pos = match r.pos {
            None => None,
            Some([x, y]) => {
                let ok = |c: f64| c.is_finite() && c.abs() <= f64::from(f32::MAX);
                if !(ok(x) && ok(y)) {
                    return Err(format!(
                        "node {}: pos ({x}, {y}) is not a finite position",
                        r.id
                    ));
                }
                Some([x as f32, y as f32])
            }
        };
        Ok(NodeFile {
            id: r.id,
            kind: r.kind,
            params: r.params.into(),
            pos,
        })
    }
}

impl TryFrom<NodeRecord<ParamPairs>> for NodeFileV1 {
    type Error = String;

    fn try_from(r: NodeRecord<ParamPairs>) -> Result<Self, String> {
        NodeFile::try_from(r).map(NodeFileV1)
    }
}

/// Params written as a map (`{"radius": 0.5}`); a name given twice is an error.
#[derive(Default)]
struct ParamMap(BTreeMap<String, ParamValue>);

/// Params written as version 1 did (`[("radius", 0.5)]`), or as a map (a version 2 file whose
/// version line was edited); a name given twice is an error.
#[derive(Default)]
struct ParamPairs(BTreeMap<String, ParamValue>);

impl From<ParamMap> for BTreeMap<String, ParamValue> {
    fn from(p: ParamMap) -> Self {
        p.0
    }
}

impl From<ParamPairs> for BTreeMap<String, ParamValue> {
    fn from(p: ParamPairs) -> Self {
        p.0
    }
}

fn insert_param<E: de::Error>(
    map: &mut BTreeMap<String, ParamValue>,
    name: String,
    value: ParamValue,
) -> Result<(), E> {
    if map.contains_key(&name) {
        return Err(E::custom(format!("param \"{name}\" is given twice")));
    }
    map.insert(name, value);
    Ok(())
}

impl<'de> Deserialize<'de> for ParamMap {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = ParamMap;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a map of param names to values, like {\"radius\": 0.5}")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<ParamMap, A::Error> {
                let mut map = BTreeMap::new();
                while let Some(name) = a.next_key::<String>()? {
                    if map.contains_key(&name) {
                        return Err(de::Error::custom(format!(
                            "param \"{name}\" is given twice"
                        )));
                    }
                    let value = a.next_value::<ParamValue>()?;
                    map.insert(name, value);
                }
                Ok(ParamMap(map))
            }
        }
        d.deserialize_map(V)
    }
}

impl<'de> Deserialize<'de> for ParamPairs {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = ParamPairs;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a list of (name, value) pairs, like [(\"radius\", 0.5)]")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<ParamPairs, A::Error> {
                let mut map = BTreeMap::new();
                while let Some((name, value)) = a.next_element::<(String, ParamValue)>()? {
                    insert_param(&mut map, name, value)?;
                }
                Ok(ParamPairs(map))
            }
            fn visit_map<A: MapAccess<'de>>(self, a: A) -> Result<ParamPairs, A::Error> {
                ParamMap::deserialize(de::value::MapAccessDeserializer::new(a))
                    .map(|m| ParamPairs(m.0))
            }
        }
        d.deserialize_any(V)
    }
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
        2 => options().from_str(text).map_err(spanned)?,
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

/// Serialises a graph in the current format, in its canonical form, with the params of each
/// node in alphabetical order (no node library at hand). Same graph, same bytes.
/// [`to_ron_with`] writes params in their node type's declared order, as the editor and
/// `cascades fmt` do.
pub fn to_ron(graph: &Graph) -> String {
    to_ron_with(graph, &NodeRegistry::default())
}

/// Serialises a graph in the canonical form a person would also write: one node per line and
/// one edge per line, spaced as in the README (`(id: 0, type: "sphere", params: {"radius":
/// 0.8}, pos: (0.0, 0.0)),`), params in the order their node type in `reg` declares them
/// (undeclared ones and those of unknown types after, alphabetically), edges by the input they
/// feed (node, then the type's declared input order), positions
/// rounded to whole pixels. Same graph, same bytes; writing what it reads changes nothing.
pub fn to_ron_with(graph: &Graph, reg: &NodeRegistry) -> String {
    let mut out = String::new();
    let s = &graph.settings;
    let _ = writeln!(out, "(");
    let _ = writeln!(out, "    version: {FORMAT_VERSION},");
    let _ = writeln!(out, "    name: {},", ron_str(&graph.name));
    let [dx, dy, dz] = s.dims;
    let mut settings = format!("dims: ({dx}, {dy}, {dz}), seed: {}", s.seed);
    for (k, v) in &s.extra {
        let _ = write!(settings, ", {k}: {}", ron_str(v));
    }
    let _ = writeln!(out, "    settings: ({settings}),");
    let _ = writeln!(out, "    nodes: [");
    for node in graph.nodes.values() {
        let _ = writeln!(out, "        ({}),", node_fields(node, reg));
    }
    let _ = writeln!(out, "    ],");
    let _ = writeln!(out, "    edges: [");
    for e in edges_in_order(graph, graph.edges.iter(), reg) {
        let _ = writeln!(out, "        {},", edge_text(e));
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

/// The clipboard form of the nodes `ids` of `graph` and the edges between them: a graph file
/// holding only `version`, `nodes` and `edges`, written as [`to_ron_with`] writes them, so it
/// reads back with [`parse`] (and pastes into a text editor as file syntax).
pub fn fragment_to_ron(graph: &Graph, ids: &[NodeId], reg: &NodeRegistry) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "(");
    let _ = writeln!(out, "    version: {FORMAT_VERSION},");
    let _ = writeln!(out, "    nodes: [");
    let mut sorted: Vec<NodeId> = ids.to_vec();
    sorted.sort();
    sorted.dedup();
    for node in sorted.iter().filter_map(|id| graph.nodes.get(id)) {
        let _ = writeln!(out, "        ({}),", node_fields(node, reg));
    }
    let _ = writeln!(out, "    ],");
    let _ = writeln!(out, "    edges: [");
    let inside = |id: &NodeId| sorted.binary_search(id).is_ok();
    let internal = graph
        .edges
        .iter()
        .filter(|e| inside(&e.from.node) && inside(&e.to.node));
    for e in edges_in_order(graph, internal, reg) {
        let _ = writeln!(out, "        {},", edge_text(e));
    }
    let _ = writeln!(out, "    ],");
    let _ = writeln!(out, ")");
    out
}

/// A node record's fields as the canonical form writes them, without the parentheses.
pub(crate) fn node_fields(node: &Node, reg: &NodeRegistry) -> String {
    let mut line = format!("id: {}, type: {}", node.id.0, ron_str(&node.kind));
    if !node.params.is_empty() {
        let declared: Vec<&str> = reg
            .get(&node.kind)
            .map(|d| d.params.iter().map(|p| p.name.as_str()).collect())
            .unwrap_or_default();
        let mut names: Vec<&str> = declared
            .iter()
            .copied()
            .filter(|n| node.params.contains_key(*n))
            .collect();
        // BTreeMap order: the undeclared rest alphabetically.
        names.extend(
            node.params
                .keys()
                .map(String::as_str)
                .filter(|n| !declared.contains(n)),
        );
        let params: Vec<String> = names
            .iter()
            .map(|n| format!("{}: {}", ron_str(*n), param_text(&node.params[*n])))
            .collect();
        let _ = write!(line, ", params: {{{}}}", params.join(", "));
    }
    if let Some(pos) = node.pos {
        let [x, y] = rounded_pos(pos);
        let _ = write!(line, ", pos: ({}, {})", ron_str(&x), ron_str(&y));
    }
    for (k, v) in &node.extra {
        let _ = write!(line, ", {k}: {}", ron_str(v));
    }
    line
}

/// Edges in the order a person lists them: by the node they feed, then by its inputs in the
/// order its type declares them (undeclared inputs after, alphabetically). An input has at
/// most one edge, so the order is total.
fn edges_in_order<'a>(
    graph: &Graph,
    edges: impl Iterator<Item = &'a Edge>,
    reg: &NodeRegistry,
) -> Vec<&'a Edge> {
    let input_rank = |e: &Edge| {
        graph
            .nodes
            .get(&e.to.node)
            .and_then(|n| reg.get(&n.kind))
            .and_then(|d| d.inputs.iter().position(|i| i.name == e.to.port))
            .unwrap_or(usize::MAX)
    };
    let mut edges: Vec<&Edge> = edges.collect();
    edges.sort_by_cached_key(|e| (e.to.node, input_rank(e), e.to.port.clone(), e.from.clone()));
    edges
}

/// An edge as the canonical form writes it: `(from, "out", to, "in")`.
pub(crate) fn edge_text(e: &Edge) -> String {
    format!(
        "({}, {}, {}, {})",
        e.from.node.0,
        ron_str(&e.from.port),
        e.to.node.0,
        ron_str(&e.to.port)
    )
}

/// A position rounded to whole pixels, as files store it (`+ 0.0` turns `-0.0` into `0.0`).
pub fn rounded_pos(pos: [f32; 2]) -> [f32; 2] {
    pos.map(|c| c.round() + 0.0)
}

fn param_text(v: &ParamValue) -> String {
    match v {
        ParamValue::Scalar(x) => ron_str(x),
        ParamValue::Vector(xs) => {
            let parts: Vec<String> = xs.iter().map(ron_str).collect();
            format!("[{}]", parts.join(", "))
        }
    }
}

/// Writes `graph` to `path` atomically: a temporary file beside it, flushed, then renamed over
/// the destination. On any failure the old file is untouched and the temporary is removed.
pub fn save(graph: &Graph, path: &Path) -> Result<(), SaveError> {
    save_with(graph, &NodeRegistry::default(), path)
}

/// [`save`] with params in the declared order of their node types in `reg` ([`to_ron_with`]).
pub fn save_with(graph: &Graph, reg: &NodeRegistry, path: &Path) -> Result<(), SaveError> {
    crate::files::write_atomic(path, to_ron_with(graph, reg).as_bytes()).map_err(|cause| {
        SaveError {
            path: path.to_owned(),
            cause,
        }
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
