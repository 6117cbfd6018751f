//! Validation, a pass of its own before codegen: types, cycles, required inputs, output count,
//! param values. Every diagnostic names the node (id and title) and, where it applies, the port.

use super::{Graph, NodeId};
use crate::nodes::{NodeDef, NodeRegistry, NodeRole, ParamType};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;

/// How bad a diagnostic is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    /// Compilation is refused.
    Error,
    /// Reported; the graph still compiles.
    Warning,
}

/// One finding of [`validate`].
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// The node it is about, with its title, if any.
    pub node: Option<(NodeId, String)>,
    /// The port or param it is about, if any.
    pub port: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl Diagnostic {
    /// Whether this is an error.
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

impl Diagnostic {
    /// The diagnostic without its `error: ` / `warning: ` prefix, for reports that already say
    /// how bad it is.
    pub fn body(&self) -> DiagnosticBody<'_> {
        DiagnosticBody(self)
    }
}

/// [`Diagnostic::body`]: the node, port and message.
pub struct DiagnosticBody<'a>(&'a Diagnostic);

impl fmt::Display for DiagnosticBody<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let d = self.0;
        if let Some((id, title)) = &d.node {
            write!(f, "node {id} '{title}'")?;
            if let Some(port) = &d.port {
                write!(f, ", '{port}'")?;
            }
            write!(f, ": ")?;
        }
        f.write_str(&d.message)
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let level = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        write!(f, "{level}: {}", self.body())
    }
}

struct Report<'a> {
    graph: &'a Graph,
    reg: &'a NodeRegistry,
    out: Vec<Diagnostic>,
}

impl Report<'_> {
    fn push(
        &mut self,
        severity: Severity,
        node: Option<NodeId>,
        port: Option<&str>,
        message: String,
    ) {
        let node = node.map(|id| (id, self.graph.title(self.reg, id).to_owned()));
        self.out.push(Diagnostic {
            severity,
            node,
            port: port.map(str::to_owned),
            message,
        });
    }
}

/// The nodes whose values reach an output node (the ones codegen emits), outputs included.
pub fn live_nodes(graph: &Graph, reg: &NodeRegistry) -> BTreeSet<NodeId> {
    let roots = graph.nodes.values().filter(|n| {
        reg.get(&n.kind)
            .is_some_and(|d| d.role.is_output() || d.role == NodeRole::GroupOutput)
    });
    live_upstream(graph, reg, roots.map(|n| n.id))
}

/// `roots` and every node whose value reaches them: like [`upstream`], except that a muted
/// node is fed only through the inputs it passes on (see [`NodeDef::bypass_input`]).
///
/// [`NodeDef::bypass_input`]: crate::nodes::NodeDef::bypass_input
pub fn live_upstream(
    graph: &Graph,
    reg: &NodeRegistry,
    roots: impl IntoIterator<Item = NodeId>,
) -> BTreeSet<NodeId> {
    let passes = |e: &super::Edge| {
        let Some(node) = graph.nodes.get(&e.to.node).filter(|n| n.muted) else {
            return true;
        };
        reg.get(&node.kind).is_none_or(|d| {
            d.role.is_output()
                || d.outputs
                    .iter()
                    .any(|o| d.bypass_input(o).is_some_and(|i| i.name == e.to.port))
        })
    };
    reach(graph.edges.iter().filter(|e| passes(e)), roots)
}

/// `roots` and every node that feeds them.
pub fn upstream(graph: &Graph, roots: impl IntoIterator<Item = NodeId>) -> BTreeSet<NodeId> {
    reach(graph.edges.iter(), roots)
}

fn reach<'a>(
    edges: impl Iterator<Item = &'a super::Edge>,
    roots: impl IntoIterator<Item = NodeId>,
) -> BTreeSet<NodeId> {
    let mut into: BTreeMap<NodeId, Vec<NodeId>> = BTreeMap::new();
    for e in edges {
        into.entry(e.to.node).or_default().push(e.from.node);
    }
    let mut seen = BTreeSet::new();
    let mut stack: Vec<NodeId> = roots.into_iter().collect();
    while let Some(id) = stack.pop() {
        if seen.insert(id) {
            stack.extend(into.get(&id).into_iter().flatten().copied());
        }
    }
    seen
}

/// Checks a graph against the registry (with the graph's local groups), and the body of every
/// group it uses: a problem inside a group is reported on the group node, naming the node
/// inside. Errors make compilation refuse; warnings do not.
pub fn validate(graph: &Graph, reg: &NodeRegistry) -> Vec<Diagnostic> {
    validate_with_roots(graph, reg, &[])
}

/// [`validate`] with `roots` (and what feeds them) held to the standard of nodes that feed an
/// output: what would only be a warning on an unused node is an error there. For code that
/// evaluates those nodes too (the editor's node thumbnails).
pub fn validate_with_roots(graph: &Graph, reg: &NodeRegistry, roots: &[NodeId]) -> Vec<Diagnostic> {
    let reg = &*graph.registry(reg);
    let mut cache = BTreeMap::new();
    let mut out = validate_scope(graph, reg, None, roots, &mut cache);
    out.sort();
    out
}

/// The errors of a graph-defined type's body (and of the bodies it uses), each naming the
/// node inside.
pub fn validate_subgraph(def: &NodeDef, reg: &NodeRegistry) -> Vec<Diagnostic> {
    if let Some(chain) = reg.subgraph_cycle(&def.id) {
        return vec![Diagnostic {
            severity: Severity::Error,
            node: None,
            port: None,
            message: crate::nodes::cycle_message(&chain),
        }];
    }
    let body = super::subgraph::body_graph(def);
    let mut cache = BTreeMap::new();
    let mut out = validate_scope(&body, &reg.scoped(def), Some(def), &[], &mut cache);
    out.retain(Diagnostic::is_error);
    out.sort();
    out
}

/// Diagnostics of each group's body, by type id (each body is checked once).
type BodyCache = BTreeMap<String, Vec<Diagnostic>>;

/// Checks `graph` as the top level (`inside: None`) or as the body of group `inside`; `roots`
/// count as live (see [`validate_with_roots`]).
fn validate_scope(
    graph: &Graph,
    reg: &NodeRegistry,
    inside: Option<&NodeDef>,
    roots: &[NodeId],
    cache: &mut BodyCache,
) -> Vec<Diagnostic> {
    let mut out = validate_one(graph, reg, inside, roots);
    let live = live_with_roots(graph, reg, roots);
    for node in graph.nodes.values() {
        let Some(def) = reg.get(&node.kind).filter(|d| d.is_subgraph()) else {
            continue;
        };
        let title = def.title.clone();
        let sev = |s: Severity| {
            if live.contains(&node.id) && !node.muted {
                s
            } else {
                Severity::Warning
            }
        };
        if let Some(chain) = reg.subgraph_cycle(&def.id) {
            out.push(Diagnostic {
                severity: sev(Severity::Error),
                node: Some((node.id, title)),
                port: None,
                message: crate::nodes::cycle_message(&chain),
            });
            continue;
        }
        if !cache.contains_key(&def.id) {
            cache.insert(def.id.clone(), Vec::new());
            let body = super::subgraph::body_graph(def);
            let found = validate_scope(&body, &reg.scoped(def), Some(def), &[], cache);
            cache.insert(def.id.clone(), found);
        }
        for d in &cache[&def.id] {
            let at = match (&d.node, &d.port) {
                (Some((id, t)), Some(p)) => format!("node {id} '{t}' '{p}': "),
                (Some((id, t)), None) => format!("node {id} '{t}': "),
                (None, _) => String::new(),
            };
            out.push(Diagnostic {
                severity: sev(d.severity),
                node: Some((node.id, title.clone())),
                port: None,
                message: format!("inside '{}': {at}{}", def.title, d.message),
            });
        }
    }
    out
}

/// The live nodes of `graph` and the nodes that feed `roots`.
fn live_with_roots(graph: &Graph, reg: &NodeRegistry, roots: &[NodeId]) -> BTreeSet<NodeId> {
    let mut live = live_nodes(graph, reg);
    if !roots.is_empty() {
        live.extend(live_upstream(graph, reg, roots.iter().copied()));
    }
    live
}

fn validate_one(
    graph: &Graph,
    reg: &NodeRegistry,
    inside: Option<&NodeDef>,
    roots: &[NodeId],
) -> Vec<Diagnostic> {
    let mut r = Report {
        graph,
        reg,
        out: Vec::new(),
    };
    let live = live_with_roots(graph, reg, roots);
    let sev = |id: NodeId| {
        if live.contains(&id) {
            Severity::Error
        } else {
            Severity::Warning
        }
    };

    let into = graph.edges_by_input();
    let feeding: BTreeSet<NodeId> = graph.edges.iter().map(|e| e.from.node).collect();
    // Node types and params.
    for node in graph.nodes.values() {
        let Some(def) = reg.get(&node.kind) else {
            let feeds = feeding.contains(&node.id);
            let s = if feeds && live.contains(&node.id) {
                Severity::Error
            } else {
                Severity::Warning
            };
            let what = if s == Severity::Error {
                "feeds an output, so the graph cannot compile"
            } else {
                "kept as-is"
            };
            r.push(
                s,
                Some(node.id),
                None,
                format!("unknown node type '{}' ({what})", node.kind),
            );
            continue;
        };
        for (name, value) in &node.params {
            let Some(p) = def.param(name) else {
                r.push(
                    Severity::Warning,
                    Some(node.id),
                    Some(name),
                    "no such param (ignored)".into(),
                );
                continue;
            };
            let c = value.components();
            if c.len() != p.ty.components() {
                r.push(
                    Severity::Error,
                    Some(node.id),
                    Some(name),
                    format!("needs {} number(s), got {value}", p.ty.components()),
                );
            } else if c.iter().any(|v| !v.is_finite()) {
                r.push(
                    Severity::Error,
                    Some(node.id),
                    Some(name),
                    format!("value {value} is not a finite number"),
                );
            } else if c.iter().any(|v| !(p.min..=p.max).contains(v)) {
                r.push(
                    Severity::Error,
                    Some(node.id),
                    Some(name),
                    format!("value {value} is outside [{}, {}]", p.min, p.max),
                );
            } else if p.ty == ParamType::Int && c.iter().any(|v| v.fract() != 0.0) {
                r.push(
                    Severity::Error,
                    Some(node.id),
                    Some(name),
                    format!("value {value} must be a whole number"),
                );
            }
        }
        if node.muted && def.role.is_output() {
            r.push(
                Severity::Warning,
                Some(node.id),
                None,
                "an output node cannot be muted (ignored)".into(),
            );
        }
        // A muted node computes nothing, so its inputs may stay open.
        let bypassed = node.muted && !def.role.is_output();
        for input in def.inputs.iter().filter(|_| !bypassed) {
            let to = super::PortRef::new(node.id, &input.name);
            if input.default.is_none() && !into.contains_key(&to) {
                r.push(
                    sev(node.id),
                    Some(node.id),
                    Some(&input.name),
                    "required input is not connected".into(),
                );
            }
        }
    }

    // Edges: ports exist, types match.
    for e in &graph.edges {
        let (Some(from), Some(to)) = (graph.nodes.get(&e.from.node), graph.nodes.get(&e.to.node))
        else {
            r.push(
                Severity::Error,
                None,
                None,
                format!("edge {} -> {} names a missing node", e.from.node, e.to.node),
            );
            continue;
        };
        let (Some(fd), Some(td)) = (reg.get(&from.kind), reg.get(&to.kind)) else {
            continue; // opaque nodes: their ports are unknown
        };
        let Some(out) = fd.output(&e.from.port) else {
            r.push(
                sev(to.id),
                Some(from.id),
                Some(&e.from.port),
                "no such output".into(),
            );
            continue;
        };
        let Some(inp) = td.input(&e.to.port) else {
            r.push(
                sev(to.id),
                Some(to.id),
                Some(&e.to.port),
                "no such input".into(),
            );
            continue;
        };
        if out.ty != inp.ty {
            r.push(
                Severity::Error,
                Some(to.id),
                Some(&e.to.port),
                format!(
                    "type mismatch: input is {} but node {} '{}' output '{}' is {}",
                    inp.ty, from.id, fd.title, out.name, out.ty
                ),
            );
        }
    }

    // Cycles.
    for cycle in find_cycles(graph) {
        let names: Vec<String> = cycle
            .iter()
            .map(|id| format!("{id} '{}'", graph.title(reg, *id)))
            .collect();
        r.push(
            Severity::Error,
            Some(cycle[0]),
            None,
            format!("cycle: {} -> back", names.join(" -> ")),
        );
    }

    if inside.is_some() {
        for node in graph.nodes.values() {
            if reg.get(&node.kind).is_some_and(|d| d.role.is_output()) {
                r.push(
                    Severity::Error,
                    Some(node.id),
                    None,
                    "a group cannot hold the graph's Density or Material Output".into(),
                );
            }
        }
        return r.out;
    }
    // Outputs.
    let outputs_of = |role: NodeRole| -> Vec<NodeId> {
        graph
            .nodes
            .values()
            .filter(|n| reg.get(&n.kind).is_some_and(|d| d.role == role))
            .map(|n| n.id)
            .collect()
    };
    let density = outputs_of(NodeRole::DensityOutput);
    if density.is_empty() {
        r.push(
            Severity::Error,
            None,
            None,
            "the graph has no Density Output node".into(),
        );
    }
    for extra in density.iter().skip(1) {
        r.push(
            Severity::Error,
            Some(*extra),
            None,
            format!(
                "a graph has exactly one Density Output; {} is the first",
                density[0]
            ),
        );
    }
    let material = outputs_of(NodeRole::MaterialOutput);
    for extra in material.iter().skip(1) {
        r.push(
            Severity::Error,
            Some(*extra),
            None,
            format!(
                "a graph has at most one Material Output; {} is the first",
                material[0]
            ),
        );
    }
    let [x, y, z] = graph.settings.dims;
    if [x, y, z].iter().any(|d| *d < 2) {
        r.push(
            Severity::Error,
            None,
            None,
            format!("volume dims {x}x{y}x{z}: each must be at least 2"),
        );
    }
    if graph.settings.seed >= 1 << 24 {
        r.push(
            Severity::Error,
            None,
            None,
            format!(
                "seed {} is too large (the largest is {})",
                graph.settings.seed,
                (1u32 << 24) - 1
            ),
        );
    }
    if let Some(Err(message)) = graph.swarm.as_ref().map(super::Swarm::check) {
        r.push(Severity::Error, None, None, message);
    }
    r.out
}

/// Each strongly connected set of two or more nodes (or a node feeding itself), in id order.
/// Tarjan's algorithm with an explicit stack, so a long chain cannot overflow the call stack.
fn find_cycles(graph: &Graph) -> Vec<Vec<NodeId>> {
    let mut succ: BTreeMap<NodeId, Vec<NodeId>> = BTreeMap::new();
    for e in &graph.edges {
        succ.entry(e.from.node).or_default().push(e.to.node);
    }
    let no_succ: Vec<NodeId> = Vec::new();
    let succ_of = |v: NodeId| succ.get(&v).unwrap_or(&no_succ);
    let mut index: BTreeMap<NodeId, usize> = BTreeMap::new();
    let mut low: BTreeMap<NodeId, usize> = BTreeMap::new();
    let mut stack: Vec<NodeId> = Vec::new();
    let mut on: BTreeSet<NodeId> = BTreeSet::new();
    let mut out = Vec::new();
    let mut next = 0usize;
    for &root in graph.nodes.keys() {
        if index.contains_key(&root) {
            continue;
        }
        // Each frame: a node and how many of its successors have been looked at.
        let mut frames: Vec<(NodeId, usize)> = vec![(root, 0)];
        index.insert(root, next);
        low.insert(root, next);
        next += 1;
        stack.push(root);
        on.insert(root);
        while let Some(&mut (v, ref mut k)) = frames.last_mut() {
            let succs = succ_of(v);
            if let Some(&w) = succs.get(*k) {
                *k += 1;
                match index.entry(w) {
                    std::collections::btree_map::Entry::Vacant(slot) => {
                        slot.insert(next);
                        low.insert(w, next);
                        next += 1;
                        stack.push(w);
                        on.insert(w);
                        frames.push((w, 0));
                    }
                    std::collections::btree_map::Entry::Occupied(seen) if on.contains(&w) => {
                        let iw = *seen.get();
                        if let Some(lv) = low.get_mut(&v) {
                            *lv = (*lv).min(iw);
                        }
                    }
                    std::collections::btree_map::Entry::Occupied(_) => {}
                }
                continue;
            }
            frames.pop();
            let lv = low[&v];
            if let Some(&(parent, _)) = frames.last() {
                if let Some(lp) = low.get_mut(&parent) {
                    *lp = (*lp).min(lv);
                }
            }
            if lv == index[&v] {
                let mut comp = Vec::new();
                while let Some(w) = stack.pop() {
                    on.remove(&w);
                    comp.push(w);
                    if w == v {
                        break;
                    }
                }
                if comp.len() > 1 || succs.contains(&v) {
                    comp.sort();
                    out.push(comp);
                }
            }
        }
    }
    out.sort();
    out
}
