//! The calls of one scope: the nodes of `density()` / `material()`, or of one subgraph's
//! function. Each node becomes `let vN = ...;`; a graph-defined node type becomes one WGSL
//! function (emitted once, whatever the number of uses) whose params start at a `base` slot
//! the caller passes, so every use reads its own values from the parameter buffer.

use super::{topo_order, SpanOwner, Writer};
use crate::graph::{self, subgraph, Graph, NodeId, PortRef};
use crate::nodes::{NodeDef, NodeRegistry, NodeRole, ParamDef, ParamType, MAX_VARIADIC_INPUTS};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::fmt::Write as _;

pub(super) fn var_name(id: NodeId) -> String {
    format!("v{}", id.0)
}

/// The WGSL that reads one param from slot expression `slot` (`graph_params.slots[..]`).
pub(super) fn param_read(slot: &str, ty: ParamType) -> String {
    let base = format!("graph_params.slots[{slot}]");
    match ty {
        ParamType::Scalar => format!("{base}.x"),
        ParamType::Int => format!("i32({base}.x)"),
        ParamType::Vec2 => format!("{base}.xy"),
        ParamType::Vec3 | ParamType::Color => format!("{base}.xyz"),
        ParamType::Rotation => format!("rotation_matrix({base})"),
    }
}

/// One param of a subgraph's body, by where it sits below the subgraph's base slot.
#[derive(Debug, Clone)]
pub(super) struct SubSlot {
    /// Group nodes from the subgraph down to the node (empty: a node of this body).
    pub path: Vec<NodeId>,
    pub node: NodeId,
    pub param: String,
    pub offset: u32,
    pub ty: ParamType,
}

/// A subgraph's body as compiled: its slots below its base, and the node types it uses.
#[derive(Debug, Clone, Default)]
pub(super) struct SubLayout {
    /// The subgraph's body, its emitted nodes and their order (what its function calls).
    pub body: Graph,
    pub live: BTreeSet<NodeId>,
    pub order: Vec<NodeId>,
    pub size: u32,
    pub slots: Vec<SubSlot>,
    /// Offsets of this body's own params and of its group nodes' blocks.
    pub offsets: BTreeMap<(NodeId, String), u32>,
    pub bases: BTreeMap<NodeId, u32>,
}

impl SubLayout {
    /// The slots of a use of this subgraph, group node `id`, whose block starts at `base`.
    pub fn placed(&self, id: NodeId, base: u32) -> impl Iterator<Item = SubSlot> + '_ {
        self.slots.iter().map(move |s| {
            let mut path = vec![id];
            path.extend_from_slice(&s.path);
            SubSlot {
                path,
                node: s.node,
                param: s.param.clone(),
                offset: base + s.offset,
                ty: s.ty,
            }
        })
    }
}

/// Every subgraph one compilation emits, inner ones first.
#[derive(Default)]
pub(super) struct Subgraphs {
    pub layouts: BTreeMap<String, SubLayout>,
    /// Emission order (a subgraph after every subgraph it uses).
    pub order: Vec<String>,
    /// Node types with a WGSL body used inside the subgraphs.
    pub kinds: BTreeSet<String>,
}

impl Subgraphs {
    /// Lays out `def` (and every subgraph it uses) once. Validation has refused cycles.
    pub fn visit(&mut self, def: &NodeDef, reg: &NodeRegistry) {
        if self.layouts.contains_key(&def.id) {
            return;
        }
        let body = subgraph::body_graph(def);
        let scoped = reg.scoped(def);
        let live = graph::live_nodes(&body, &scoped);
        let order = topo_order(&body, &live);
        let mut lay = SubLayout::default();
        for &id in &order {
            let node = &body.nodes[&id];
            let Some(d) = scoped.get(&node.kind) else {
                continue;
            };
            if d.is_subgraph() {
                self.visit(d, reg);
                if node.muted {
                    continue;
                }
                let inner = &self.layouts[&d.id];
                lay.bases.insert(id, lay.size);
                lay.slots.extend(inner.placed(id, lay.size));
                lay.size += inner.size;
                continue;
            }
            if !d.role.is_group_port() && d.role != NodeRole::Reroute {
                self.kinds.insert(d.id.clone());
            }
            for p in &d.params {
                lay.offsets.insert((id, p.name.clone()), lay.size);
                lay.slots.push(SubSlot {
                    path: Vec::new(),
                    node: id,
                    param: p.name.clone(),
                    offset: lay.size,
                    ty: p.ty,
                });
                lay.size += 1;
            }
        }
        lay.body = body;
        lay.live = live;
        lay.order = order;
        self.layouts.insert(def.id.clone(), lay);
        self.order.push(def.id.clone());
    }
}

/// How the nodes of one scope read their params and name their code.
pub(super) struct Scope<'a> {
    pub graph: &'a Graph,
    pub reg: &'a NodeRegistry,
    /// The slot expression (inside `graph_params.slots[..]`) of a node's param.
    pub slot: &'a dyn Fn(NodeId, &ParamDef) -> String,
    /// The base slot expression passed to a group node's function.
    pub base: &'a dyn Fn(NodeId) -> String,
    /// Who owns a node's line.
    pub owner: &'a dyn Fn(NodeId) -> SpanOwner,
    /// The subgraph whose function this is (`None`: `density` or `material`).
    pub inside: Option<&'a NodeDef>,
}

impl Scope<'_> {
    fn def_of(&self, id: NodeId) -> &NodeDef {
        // Validation guarantees every live node has a known type.
        self.reg
            .get(&self.graph.nodes[&id].kind)
            .expect("validated")
    }

    /// The expression of a wire's source.
    fn source(&self, from: &PortRef) -> String {
        let src = self.def_of(from.node);
        if src.role == NodeRole::GroupInput {
            format!("in_{}", from.port)
        } else if src.outputs.len() == 1 {
            var_name(from.node)
        } else {
            format!("{}.{}", var_name(from.node), src.output_field(&from.port))
        }
    }

    /// Emits `let vN = ...;` for each of `nodes` in `order`, and returns the call of the
    /// scope's output node (Density or Material Output, or Group Output) for the `return`.
    pub fn emit(
        &self,
        w: &mut Writer,
        order: &[NodeId],
        nodes: &BTreeSet<NodeId>,
    ) -> Option<(NodeId, String)> {
        let into: HashMap<&PortRef, &graph::Edge> = self.graph.edges_by_input();
        let mut last_output_call = None;
        for &id in order.iter().filter(|id| nodes.contains(id)) {
            let def = self.def_of(id);
            let node = &self.graph.nodes[&id];
            if def.role == NodeRole::GroupInput {
                continue;
            }
            // What an input of this node reads: the wire into it, else its default, else (an
            // open input of a muted node) its type's zero.
            let arg = |name: &str| -> Option<String> {
                let input = def.input(name)?;
                Some(match into.get(&PortRef::new(id, name)) {
                    Some(e) => self.source(&e.from),
                    None => input
                        .default
                        .as_ref()
                        .map_or_else(|| input.ty.zero_wgsl().into(), |d| d.wgsl("ctx")),
                })
            };
            // A group node's params (the exposed ones) live in the slots of the nodes inside.
            let params: Vec<String> = if def.is_subgraph() {
                Vec::new()
            } else {
                def.params
                    .iter()
                    .map(|p| param_read(&(self.slot)(id, p), p.ty))
                    .collect()
            };
            let call = |inputs: &[String]| {
                if def.is_subgraph() {
                    let mut args = vec!["ctx".to_owned(), (self.base)(id)];
                    args.extend_from_slice(inputs);
                    format!("{}({})", def.subgraph_fn_name(), args.join(", "))
                } else {
                    let mut args = vec!["ctx".to_owned()];
                    args.extend_from_slice(inputs);
                    args.extend_from_slice(&params);
                    format!("{}({})", def.fn_name(), args.join(", "))
                }
            };
            let value = if def.role == NodeRole::Reroute {
                def.inputs
                    .first()
                    .and_then(|i| arg(&i.name))
                    .unwrap_or_else(|| "0.0".into())
            } else if def.role == NodeRole::GroupOutput {
                let outs: Vec<String> = def
                    .inputs
                    .iter()
                    .map(|i| arg(&i.name).unwrap_or_default())
                    .collect();
                match outs.as_slice() {
                    [one] => one.clone(),
                    _ => {
                        let name = self
                            .inside
                            .map(NodeDef::out_struct_name)
                            .unwrap_or_default();
                        format!("{name}({})", outs.join(", "))
                    }
                }
            } else if node.muted && !def.role.is_output() {
                let passed: Vec<String> = def
                    .outputs
                    .iter()
                    .map(|o| match def.bypass_input(o) {
                        Some(i) => arg(&i.name).unwrap_or_else(|| o.ty.zero_wgsl().into()),
                        None => o.ty.zero_wgsl().into(),
                    })
                    .collect();
                if let [one] = passed.as_slice() {
                    one.clone()
                } else {
                    format!("{}({})", def.out_struct_name(), passed.join(", "))
                }
            } else if def.variadic {
                // f(f(a, b), c)...: `a` and `b` as declared, then every connected input after.
                let mut acc = call(&[arg("a").unwrap_or_default(), arg("b").unwrap_or_default()]);
                for i in 2..MAX_VARIADIC_INPUTS {
                    let name = crate::nodes::variadic_port_name(i);
                    if into.contains_key(&PortRef::new(id, &name)) {
                        acc = call(&[acc, arg(&name).unwrap_or_default()]);
                    }
                }
                acc
            } else {
                let inputs: Vec<String> = def
                    .inputs
                    .iter()
                    .map(|i| arg(&i.name).unwrap_or_default())
                    .collect();
                call(&inputs)
            };
            if def.role.is_output() || def.role == NodeRole::GroupOutput {
                last_output_call = Some((id, value));
            } else {
                w.owned((self.owner)(id), |c| {
                    let _ = writeln!(c, "    let {} = {value};", var_name(id));
                });
            }
        }
        last_output_call
    }
}
