//! The canonical written form of a graph file: one node per line and one edge per line, params
//! in their node type's declared order, positions in whole pixels. Same graph, same bytes.

use super::super::{Edge, Extra, Frame, Graph, Node, NodeId};
use super::{SaveError, FORMAT_VERSION};
use crate::nodes::{NodeDef, NodeRegistry, NodeRole, ParamValue};
use std::fmt::Write as _;
use std::path::Path;

pub(super) fn ron_str<T: serde::Serialize + ?Sized>(v: &T) -> String {
    // Serialising plain data (numbers, strings, maps of them) cannot fail.
    ron::to_string(v).unwrap_or_else(|e| format!("() /* {e} */"))
}

/// A string as RON text, with `'` left as it is (ron escapes it, which reads back but is noise
/// in docs such as "the seed's").
fn text_str(s: &str) -> String {
    ron_str(s).replace("\\'", "'")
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
    if !graph.groups.is_empty() {
        let reg = graph.registry(reg);
        let _ = writeln!(out, "    groups: [");
        for g in &graph.groups {
            let text = def_to_ron(g, &reg, "        ");
            let _ = writeln!(out, "        {},", text.trim_start());
        }
        let _ = writeln!(out, "    ],");
    }
    write_extra(&mut out, &graph.extra, "    ");
    let _ = writeln!(out, ")");
    out
}

/// A node type in its canonical written form, every line after the first indented by
/// `indent`: a library node file (`indent` empty) or a local group of a graph file. A
/// graph-defined type's nodes and edges are written one per line, as a graph file's are.
pub fn def_to_ron(def: &NodeDef, reg: &NodeRegistry, indent: &str) -> String {
    let i1 = format!("{indent}    ");
    let i2 = format!("{indent}        ");
    let i3 = format!("{indent}            ");
    let mut out = String::new();
    // An empty list is written `[],` on its opening line.
    let close = |out: &mut String, empty: bool| {
        if !empty {
            let _ = writeln!(out, "{i1}],");
        }
    };
    let _ = writeln!(out, "{indent}(");
    let _ = writeln!(out, "{i1}id: {},", text_str(&def.id));
    let _ = writeln!(out, "{i1}title: {},", text_str(&def.title));
    let _ = writeln!(out, "{i1}category: {},", text_str(&def.category));
    let _ = writeln!(out, "{i1}doc: {},", text_str(&def.doc));
    if def.role != NodeRole::Function {
        let _ = writeln!(out, "{i1}role: {},", ron_str(&def.role));
    }
    if def.variadic {
        let _ = writeln!(out, "{i1}variadic: true,");
    }
    let doc = |d: &str| {
        if d.is_empty() {
            String::new()
        } else {
            format!(", doc: {}", text_str(d))
        }
    };
    let _ = writeln!(
        out,
        "{i1}inputs: [{}",
        if def.inputs.is_empty() { "]," } else { "" }
    );
    for i in &def.inputs {
        let default = match &i.default {
            Some(d) => format!(", default: Some({})", ron_str(d)),
            None => String::new(),
        };
        let _ = writeln!(
            out,
            "{i2}(name: {}, ty: {}{default}{}),",
            text_str(&i.name),
            ron_str(&i.ty),
            doc(&i.doc)
        );
    }
    close(&mut out, def.inputs.is_empty());
    let _ = writeln!(
        out,
        "{i1}params: [{}",
        if def.params.is_empty() { "]," } else { "" }
    );
    for p in &def.params {
        let _ = writeln!(
            out,
            "{i2}(name: {}, ty: {}, default: {}, min: {}, max: {}{}),",
            text_str(&p.name),
            ron_str(&p.ty),
            param_text(&p.default),
            ron_str(&p.min),
            ron_str(&p.max),
            doc(&p.doc)
        );
    }
    close(&mut out, def.params.is_empty());
    let _ = writeln!(
        out,
        "{i1}outputs: [{}",
        if def.outputs.is_empty() { "]," } else { "" }
    );
    for o in &def.outputs {
        let _ = writeln!(
            out,
            "{i2}(name: {}, ty: {}),",
            text_str(&o.name),
            ron_str(&o.ty)
        );
    }
    close(&mut out, def.outputs.is_empty());
    if !def.imports.is_empty() {
        let _ = writeln!(out, "{i1}imports: {},", ron_str(&def.imports));
    }
    if !def.body.is_empty() {
        let _ = writeln!(out, "{i1}body: {},", ron_str(&def.body));
    }
    if let Some(sub) = &def.graph {
        let body = super::super::subgraph::body_graph(def);
        let reg = reg.scoped(def);
        let _ = writeln!(out, "{i1}graph: (");
        let _ = writeln!(out, "{i2}nodes: [");
        for node in body.nodes.values() {
            let _ = writeln!(out, "{i3}({}),", node_fields(node, &reg));
        }
        let _ = writeln!(out, "{i2}],");
        let _ = writeln!(out, "{i2}edges: [");
        for e in edges_in_order(&body, body.edges.iter(), &reg) {
            let _ = writeln!(out, "{i3}{},", edge_text(e));
        }
        let _ = writeln!(out, "{i2}],");
        let exposed = &sub.exposed;
        if !exposed.is_empty() {
            // In the order the params are declared.
            let mut names: Vec<&String> = exposed.keys().collect();
            names.sort_by_key(|n| def.params.iter().position(|p| &p.name == *n));
            let items: Vec<String> = names
                .into_iter()
                .map(|k| (k, &exposed[k]))
                .map(|(k, targets)| {
                    let t: Vec<String> = targets
                        .iter()
                        .map(|(n, p)| format!("({n}, {})", ron_str(p)))
                        .collect();
                    format!("{}: [{}]", ron_str(k), t.join(", "))
                })
                .collect();
            let _ = writeln!(out, "{i2}exposed: {{{}}},", items.join(", "));
        }
        let _ = writeln!(out, "{i1}),");
    }
    let _ = write!(out, "{indent})");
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
