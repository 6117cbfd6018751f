//! Validation, a pass of its own before codegen: types, cycles, required inputs, output count,
//! param values. Every diagnostic names the node (id and title) and, where it applies, the port.

use super::{Graph, NodeId};
use crate::nodes::{NodeRegistry, NodeRole, ParamType};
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

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let level = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        write!(f, "{level}: ")?;
        if let Some((id, title)) = &self.node {
            write!(f, "node {id} '{title}'")?;
            if let Some(port) = &self.port {
                write!(f, ", '{port}'")?;
            }
            write!(f, ": ")?;
        }
        f.write_str(&self.message)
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
            .is_some_and(|d| d.role != NodeRole::Function)
    });
    upstream(graph, roots.map(|n| n.id))
}

/// `roots` and every node that feeds them.
pub fn upstream(graph: &Graph, roots: impl IntoIterator<Item = NodeId>) -> BTreeSet<NodeId> {
    let mut into: BTreeMap<NodeId, Vec<NodeId>> = BTreeMap::new();
    for e in &graph.edges {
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

/// Checks a graph against the registry. Errors make compilation refuse; warnings do not.
pub fn validate(graph: &Graph, reg: &NodeRegistry) -> Vec<Diagnostic> {
    let mut r = Report {
        graph,
        reg,
        out: Vec::new(),
    };
    let live = live_nodes(graph, reg);
    let sev = |id: NodeId| {
        if live.contains(&id) {
            Severity::Error
        } else {
            Severity::Warning
        }
    };

    // Node types and params.
    for node in graph.nodes.values() {
        let Some(def) = reg.get(&node.kind) else {
            let feeds = graph.edges.iter().any(|e| e.from.node == node.id);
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
        for input in &def.inputs {
            let to = super::PortRef::new(node.id, &input.name);
            if input.default.is_none() && graph.edge_into(&to).is_none() {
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
    r.out.sort();
    r.out
}

/// Each strongly connected set of two or more nodes (or a node feeding itself), in id order.
fn find_cycles(graph: &Graph) -> Vec<Vec<NodeId>> {
    // Tarjan's algorithm over the node ids, iterative-free for clarity: graphs are small.
    struct T<'a> {
        succ: &'a BTreeMap<NodeId, Vec<NodeId>>,
        index: BTreeMap<NodeId, usize>,
        low: BTreeMap<NodeId, usize>,
        stack: Vec<NodeId>,
        on: BTreeSet<NodeId>,
        next: usize,
        out: Vec<Vec<NodeId>>,
    }
    impl T<'_> {
        fn visit(&mut self, v: NodeId) {
            self.index.insert(v, self.next);
            self.low.insert(v, self.next);
            self.next += 1;
            self.stack.push(v);
            self.on.insert(v);
            for &w in self.succ.get(&v).into_iter().flatten() {
                if !self.index.contains_key(&w) {
                    self.visit(w);
                    let lw = self.low[&w];
                    let lv = self.low.get_mut(&v).expect("visited");
                    *lv = (*lv).min(lw);
                } else if self.on.contains(&w) {
                    let iw = self.index[&w];
                    let lv = self.low.get_mut(&v).expect("visited");
                    *lv = (*lv).min(iw);
                }
            }
            if self.low[&v] == self.index[&v] {
                let mut comp = Vec::new();
                while let Some(w) = self.stack.pop() {
                    self.on.remove(&w);
                    comp.push(w);
                    if w == v {
                        break;
                    }
                }
                let self_loop = self.succ.get(&v).is_some_and(|s| s.contains(&v));
                if comp.len() > 1 || self_loop {
                    comp.sort();
                    self.out.push(comp);
                }
            }
        }
    }
    let mut succ: BTreeMap<NodeId, Vec<NodeId>> = BTreeMap::new();
    for e in &graph.edges {
        succ.entry(e.from.node).or_default().push(e.to.node);
    }
    let mut t = T {
        succ: &succ,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        next: 0,
        out: Vec::new(),
    };
    for &id in graph.nodes.keys() {
        if !t.index.contains_key(&id) {
            t.visit(id);
        }
    }
    t.out.sort();
    t.out
}
