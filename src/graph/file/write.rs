//! The canonical written form of a graph file: one node per line and one edge per line, params
//! in their node type's declared order, positions in whole pixels. Same graph, same bytes.

use super::super::{Edge, Extra, Frame, Graph, Node, NodeId};
use super::{SaveError, FORMAT_VERSION};
use crate::nodes::{NodeRegistry, ParamValue};
use std::fmt::Write as _;
use std::path::Path;

pub(super) fn ron_str<T: serde::Serialize + ?Sized>(v: &T) -> String {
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
    if let Some(c) = &graph.camera {
        let [x, y, z] = c.target.map(|v| ron_str(&v));
        let _ = writeln!(
            out,
            "    camera: (target: ({x}, {y}, {z}), yaw: {}, pitch: {}, distance: {}),",
            ron_str(&c.yaw),
            ron_str(&c.pitch),
            ron_str(&c.distance)
        );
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
    let frames: Vec<String> = graph
        .frames
        .iter()
        .filter_map(|f| frame_text(graph, f))
        .collect();
    if !frames.is_empty() {
        let _ = writeln!(out, "    frames: [");
        for f in frames {
            let _ = writeln!(out, "        {f},");
        }
        let _ = writeln!(out, "    ],");
    }
    write_extra(&mut out, &graph.extra, "    ");
    let _ = writeln!(out, ")");
    out
}

/// A frame as the canonical form writes it, its nodes those that exist, in id order; `None`
/// for a frame none of whose nodes exists.
fn frame_text(graph: &Graph, f: &Frame) -> Option<String> {
    let mut nodes: Vec<u32> = f
        .nodes
        .iter()
        .filter(|n| graph.nodes.contains_key(n))
        .map(|n| n.0)
        .collect();
    if nodes.is_empty() {
        return None;
    }
    nodes.sort_unstable();
    nodes.dedup();
    let [r, g, b] = f.color.map(|c| ron_str(&((c * 1000.0).round() / 1000.0)));
    let nodes: Vec<String> = nodes.iter().map(u32::to_string).collect();
    Some(format!(
        "(title: {}, color: ({r}, {g}, {b}), nodes: [{}])",
        ron_str(&f.title),
        nodes.join(", ")
    ))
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
    if node.muted {
        line.push_str(", muted: true");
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
            .and_then(|d| d.input_rank(&e.to.port))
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
