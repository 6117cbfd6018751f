//! Subgraphs: node types defined by a graph (local groups kept in a graph's file, or library
//! types in `nodes/`). Turning a selection into a group and a group back into its nodes, both
//! as one [`Command`] (so one undo step each); a graph with every group inlined (what the
//! compiled code must equal); exposing a param of a node inside on the group.

use super::{Command, Edge, Extra, Graph, Node, NodeId, PortRef};
use crate::nodes::{
    InputDef, NodeDef, NodeRegistry, NodeRole, OutputDef, ParamValue, SubgraphDef, SubgraphNode,
    GROUP_INPUT, GROUP_OUTPUT,
};
use std::collections::{BTreeMap, BTreeSet};

/// The body of a graph-defined node type as a [`Graph`] (for editing and validation); an empty
/// graph for a type with a WGSL body.
pub fn body_graph(def: &NodeDef) -> Graph {
    let mut g = Graph::new(def.title.clone());
    let Some(sub) = &def.graph else {
        return g;
    };
    for n in &sub.nodes {
        let id = NodeId(n.id);
        g.nodes.insert(
            id,
            Node {
                id,
                kind: n.kind.clone(),
                params: n.params.clone(),
                pos: n.pos,
                muted: n.muted,
                extra: Extra::new(),
            },
        );
    }
    g.edges = sub
        .edges
        .iter()
        .map(|(a, ap, b, bp)| Edge {
            from: PortRef::new(NodeId(*a), ap),
            to: PortRef::new(NodeId(*b), bp),
        })
        .collect();
    g.edges.sort();
    g
}

/// `def` with its body replaced by `body`'s nodes and edges. Exposures of nodes or params that
/// are gone are dropped with their params.
pub fn with_body(def: &NodeDef, body: &Graph) -> NodeDef {
    let mut def = def.clone();
    let sub = SubgraphDef {
        nodes: body
            .nodes
            .values()
            .map(|n| SubgraphNode {
                id: n.id.0,
                kind: n.kind.clone(),
                params: n.params.clone(),
                pos: n.pos,
                muted: n.muted,
            })
            .collect(),
        edges: body
            .edges
            .iter()
            .map(|e| {
                let (a, b) = (&e.from, &e.to);
                (a.node.0, a.port.clone(), b.node.0, b.port.clone())
            })
            .collect(),
        exposed: def
            .graph
            .as_ref()
            .map(|g| g.exposed.clone())
            .unwrap_or_default()
            .into_iter()
            .map(|(name, mut targets)| {
                targets.retain(|(node, _)| body.nodes.contains_key(&NodeId(*node)));
                (name, targets)
            })
            .filter(|(_, targets)| !targets.is_empty())
            .collect(),
    };
    def.params.retain(|p| sub.exposed.contains_key(&p.name));
    def.graph = Some(sub);
    def
}

/// Whether `name` is a usable port or param name (`[a-z][a-z0-9_]*`, not reserved).
fn ident(raw: &str) -> String {
    let mut s: String = raw
        .chars()
        .map(|c| c.to_ascii_lowercase())
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if !s.starts_with(|c: char| c.is_ascii_lowercase()) {
        s.insert(0, 'x');
    }
    if matches!(s.as_str(), "ctx" | "out" | "graph_params" | "base") {
        s.push_str("_in");
    }
    s
}

/// `base`, or `base_2`, `base_3`... whichever `taken` does not hold; then takes it.
fn unique(base: &str, taken: &mut BTreeSet<String>) -> String {
    let base = ident(base);
    let mut name = base.clone();
    let mut n = 2;
    while taken.contains(&name) {
        name = format!("{base}_{n}");
        n += 1;
    }
    taken.insert(name.clone());
    name
}

/// A type id for a new local group, from its title, that neither the registry nor the graph
/// uses.
pub fn new_group_id(graph: &Graph, reg: &NodeRegistry, title: &str) -> String {
    let mut taken: BTreeSet<String> = reg.iter().map(|d| d.id.clone()).collect();
    taken.extend(graph.groups.iter().map(|g| g.id.clone()));
    taken.insert(GROUP_INPUT.into());
    taken.insert(GROUP_OUTPUT.into());
    unique(title, &mut taken)
}

/// Why a selection cannot become a group, or the group it becomes.
pub struct Grouping {
    /// The new local group.
    pub def: NodeDef,
    /// The node that replaces the selection.
    pub instance: NodeId,
    /// The whole change, as one undo step: add the group, remove the selection, add the
    /// instance, wire it where the selection was wired.
    pub command: Command,
    /// Nodes that were not selected but went inside too, because they lie between selected
    /// nodes (fed by the selection and feeding it: outside, they would make a cycle).
    pub added: Vec<NodeId>,
}

/// `selection` with every node between two of its nodes: fed (at any distance) by a selected
/// node and feeding one. A group of a selection without them would feed itself.
pub fn closed_selection(graph: &Graph, selection: &BTreeSet<NodeId>) -> BTreeSet<NodeId> {
    let upstream = super::upstream(graph, selection.iter().copied());
    let mut out: BTreeMap<NodeId, Vec<NodeId>> = BTreeMap::new();
    for e in &graph.edges {
        out.entry(e.from.node).or_default().push(e.to.node);
    }
    let mut downstream = BTreeSet::new();
    let mut stack: Vec<NodeId> = selection.iter().copied().collect();
    while let Some(n) = stack.pop() {
        for m in out.get(&n).into_iter().flatten() {
            if downstream.insert(*m) {
                stack.push(*m);
            }
        }
    }
    let mut closed = selection.clone();
    closed.extend(downstream.intersection(&upstream).copied());
    closed
}

/// Turns `selection` into a local group `id` titled `title`: the selected nodes (and those
/// between them, see [`closed_selection`]) move inside (with their ids and params), each outside output that fed the selection becomes one input
/// (named after the first input it fed), each selected output used outside becomes one output
/// (named after that output), and one node of the group takes the selection's place.
pub fn group(
    graph: &Graph,
    reg: &NodeRegistry,
    selection: &BTreeSet<NodeId>,
    id: &str,
    title: &str,
) -> Result<Grouping, String> {
    let reg = graph.registry(reg);
    if selection.is_empty() {
        return Err("select the nodes to group first".into());
    }
    let closed = closed_selection(graph, selection);
    let added: Vec<NodeId> = closed.difference(selection).copied().collect();
    let selection = &closed;
    for n in selection {
        let node = graph
            .nodes
            .get(n)
            .ok_or(format!("node {n} does not exist"))?;
        let def = reg.get(&node.kind).ok_or(format!(
            "node {n}: unknown type '{}' cannot be grouped",
            node.kind
        ))?;
        if def.role.is_output() || def.role.is_group_port() {
            return Err(format!(
                "node {n} '{}' cannot go inside a group (it is the graph's output or a group's port)",
                def.title
            ));
        }
    }
    let out_ty = |p: &PortRef| {
        let node = &graph.nodes[&p.node];
        reg.get(&node.kind)
            .and_then(|d| d.output(&p.port))
            .map(|o| o.ty)
    };
    // Incoming: one input per outside source, in the order of the inputs they feed.
    let mut incoming: Vec<&Edge> = graph
        .edges
        .iter()
        .filter(|e| selection.contains(&e.to.node) && !selection.contains(&e.from.node))
        .collect();
    incoming.sort_by_key(|e| (e.to.node, port_rank(graph, &reg, &e.to)));
    let mut inputs: Vec<InputDef> = Vec::new();
    let mut input_of: BTreeMap<PortRef, String> = BTreeMap::new();
    let mut taken = BTreeSet::new();
    for e in &incoming {
        if input_of.contains_key(&e.from) {
            continue;
        }
        let ty =
            out_ty(&e.from).ok_or(format!("node {}: no output '{}'", e.from.node, e.from.port))?;
        let inner = reg
            .get(&graph.nodes[&e.to.node].kind)
            .and_then(|d| d.input(&e.to.port));
        let name = unique(&e.to.port, &mut taken);
        inputs.push(InputDef {
            name: name.clone(),
            ty,
            default: inner.and_then(|i| i.default.clone()),
            doc: inner.map(|i| i.doc.clone()).unwrap_or_default(),
        });
        input_of.insert(e.from.clone(), name);
    }
    // Outgoing: one output per selected output used outside.
    let mut outgoing: Vec<&Edge> = graph
        .edges
        .iter()
        .filter(|e| selection.contains(&e.from.node) && !selection.contains(&e.to.node))
        .collect();
    outgoing.sort_by(|a, b| a.from.cmp(&b.from));
    let mut outputs: Vec<OutputDef> = Vec::new();
    let mut output_of: BTreeMap<PortRef, String> = BTreeMap::new();
    let mut taken_out = BTreeSet::new();
    for e in &outgoing {
        if output_of.contains_key(&e.from) {
            continue;
        }
        let ty =
            out_ty(&e.from).ok_or(format!("node {}: no output '{}'", e.from.node, e.from.port))?;
        let name = unique(&e.from.port, &mut taken_out);
        outputs.push(OutputDef {
            name: name.clone(),
            ty,
        });
        output_of.insert(e.from.clone(), name);
    }
    if outputs.is_empty() {
        return Err(
            "nothing outside uses the selection, so a group of it would have no output".into(),
        );
    }

    // Placement: the ports beside the selection's bounding box, the instance at its centre.
    let positions: Vec<[f32; 2]> = selection
        .iter()
        .filter_map(|n| graph.nodes[n].pos)
        .collect();
    let (lo, hi) = bounds(&positions);
    let mid = [(lo[0] + hi[0]) * 0.5, (lo[1] + hi[1]) * 0.5];

    let mut body = Graph::new(title);
    for n in selection {
        body.nodes.insert(*n, graph.nodes[n].clone());
    }
    let max_id = selection.iter().next_back().map_or(0, |n| n.0);
    let (gin, gout) = (NodeId(max_id + 1), NodeId(max_id + 2));
    let mut gin_node = Node::new(gin, GROUP_INPUT);
    gin_node.pos = Some([lo[0] - 260.0, mid[1]]);
    let mut gout_node = Node::new(gout, GROUP_OUTPUT);
    gout_node.pos = Some([hi[0] + 260.0, mid[1]]);
    body.nodes.insert(gout, gout_node);
    if !inputs.is_empty() {
        body.nodes.insert(gin, gin_node);
    }
    for e in &graph.edges {
        match (
            selection.contains(&e.from.node),
            selection.contains(&e.to.node),
        ) {
            (true, true) => body.edges.push(e.clone()),
            (false, true) => body.edges.push(Edge {
                from: PortRef::new(gin, &input_of[&e.from]),
                to: e.to.clone(),
            }),
            _ => {}
        }
    }
    for (from, name) in &output_of {
        body.edges.push(Edge {
            from: from.clone(),
            to: PortRef::new(gout, name),
        });
    }
    body.edges.sort();
    body.edges.dedup();

    let shell = NodeDef {
        id: id.to_owned(),
        title: title.to_owned(),
        category: "group".into(),
        doc: String::new(),
        role: NodeRole::Function,
        inputs,
        params: Vec::new(),
        outputs,
        variadic: false,
        imports: Vec::new(),
        body: String::new(),
        graph: Some(SubgraphDef::default()),
        source: Default::default(),
    };
    let def = with_body(&shell, &body);
    def.check()
        .map_err(|e| format!("the group would not be a valid node type: {e}"))?;

    let instance = fresh_id(graph);
    let mut node = Node::new(instance, id);
    node.pos = Some(mid);
    let mut cmds = vec![Command::SetGroup {
        id: id.to_owned(),
        def: Some(Box::new(def.clone())),
    }];
    // Frames lose the grouped nodes (the group node joins none).
    let frames: Vec<_> = graph
        .frames
        .iter()
        .cloned()
        .map(|mut f| {
            f.nodes.retain(|n| !selection.contains(n));
            f
        })
        .filter(|f| !f.nodes.is_empty())
        .collect();
    if frames != graph.frames {
        cmds.push(Command::SetFrames(frames));
    }
    cmds.extend(selection.iter().map(|n| Command::RemoveNode(*n)));
    cmds.push(Command::AddNode(node));
    for (from, name) in &input_of {
        cmds.push(Command::Connect(Edge {
            from: from.clone(),
            to: PortRef::new(instance, name),
        }));
    }
    for e in &outgoing {
        cmds.push(Command::Connect(Edge {
            from: PortRef::new(instance, &output_of[&e.from]),
            to: e.to.clone(),
        }));
    }
    Ok(Grouping {
        def,
        instance,
        command: Command::Batch(cmds),
        added,
    })
}

fn port_rank(graph: &Graph, reg: &NodeRegistry, p: &PortRef) -> usize {
    graph
        .nodes
        .get(&p.node)
        .and_then(|n| reg.get(&n.kind))
        .and_then(|d| d.input_rank(&p.port))
        .unwrap_or(usize::MAX)
}

fn bounds(points: &[[f32; 2]]) -> ([f32; 2], [f32; 2]) {
    if points.is_empty() {
        return ([0.0; 2], [0.0; 2]);
    }
    let mut lo = [f32::MAX; 2];
    let mut hi = [f32::MIN; 2];
    for p in points {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

/// An id no node of `graph` has had (the ids a command adds must be free).
fn fresh_id(graph: &Graph) -> NodeId {
    let used = graph.nodes.keys().next_back().map_or(0, |id| id.0 + 1);
    NodeId(used.max(graph.next_id))
}

/// What [`ungroup`] makes.
pub struct Ungrouping {
    /// The nodes that took the group node's place.
    pub nodes: Vec<NodeId>,
    /// The change, as one undo step.
    pub command: Command,
}

/// Puts the nodes of group node `instance` in its place (one level: groups inside stay
/// groups), with the group's exposed param values set on the nodes they expose, wired as the
/// group was. The group's definition stays (other nodes may use it).
pub fn ungroup(graph: &Graph, reg: &NodeRegistry, instance: NodeId) -> Result<Ungrouping, String> {
    let reg = graph.registry(reg);
    let inst = graph
        .nodes
        .get(&instance)
        .ok_or(format!("node {instance} does not exist"))?;
    let def = reg
        .get(&inst.kind)
        .filter(|d| d.is_subgraph())
        .ok_or(format!("node {instance} is not a group"))?;
    if inst.muted {
        return Err(format!(
            "node {instance} '{}' is muted: unmute it to ungroup",
            def.title
        ));
    }
    let sub = def.graph.as_ref().expect("a subgraph");
    let body = body_graph(def);
    let port_kind = |n: NodeId| body.nodes.get(&n).map(|n| n.kind.as_str());
    let is_port = |n: NodeId| matches!(port_kind(n), Some(GROUP_INPUT | GROUP_OUTPUT));

    // New ids, in body order, after every id the graph has had.
    let first = fresh_id(graph).0;
    let mut ids: BTreeMap<NodeId, NodeId> = BTreeMap::new();
    for n in body.nodes.keys().filter(|n| !is_port(**n)) {
        ids.insert(*n, NodeId(first + ids.len() as u32));
    }
    // Inner positions keep their layout, moved so their box is centred on the group node.
    let inner_pos: Vec<[f32; 2]> = ids.keys().filter_map(|n| body.nodes[n].pos).collect();
    let (lo, hi) = bounds(&inner_pos);
    let at = inst.pos.unwrap_or([0.0; 2]);
    let shift = [at[0] - (lo[0] + hi[0]) * 0.5, at[1] - (lo[1] + hi[1]) * 0.5];

    let mut cmds = vec![Command::RemoveNode(instance)];
    for (old, new) in &ids {
        let mut node = body.nodes[old].clone();
        node.id = *new;
        node.pos = node.pos.map(|p| [p[0] + shift[0], p[1] + shift[1]]);
        for (name, targets) in &sub.exposed {
            for (target, param) in targets {
                if NodeId(*target) == *old {
                    if let Some(v) = inst.param(def, name) {
                        node.params.insert(param.clone(), v.clone());
                    }
                }
            }
        }
        cmds.push(Command::AddNode(node));
    }
    // Where an input of the group came from outside (None: open).
    let outside = |port: &str| {
        graph
            .edge_into(&PortRef::new(instance, port))
            .map(|e| e.from.clone())
    };
    // What feeds an inner input: an inner node's output, or what fed the group's input.
    let source = |from: &PortRef| -> Option<PortRef> {
        if port_kind(from.node) == Some(GROUP_INPUT) {
            outside(&from.port)
        } else {
            ids.get(&from.node).map(|n| PortRef::new(*n, &from.port))
        }
    };
    for e in &body.edges {
        let Some(to) = ids.get(&e.to.node) else {
            continue;
        };
        if let Some(from) = source(&e.from) {
            cmds.push(Command::Connect(Edge {
                from,
                to: PortRef::new(*to, &e.to.port),
            }));
        }
    }
    // Consumers of the group's outputs read what fed the Group Output.
    for e in graph.edges.iter().filter(|e| e.from.node == instance) {
        let fed = body
            .edges
            .iter()
            .find(|b| port_kind(b.to.node) == Some(GROUP_OUTPUT) && b.to.port == e.from.port);
        if let Some(from) = fed.and_then(|b| source(&b.from)) {
            cmds.push(Command::Connect(Edge {
                from,
                to: e.to.clone(),
            }));
        }
    }
    Ok(Ungrouping {
        nodes: ids.values().copied().collect(),
        command: Command::Batch(cmds),
    })
}

/// `graph` with every group node (local or library, at every depth) replaced by its nodes:
/// the graph the compiled code of `graph` must equal. Muted group nodes and unknown types
/// stay as they are.
pub fn flatten(graph: &Graph, reg: &NodeRegistry) -> Result<Graph, String> {
    let reg_all = graph.registry(reg);
    let is_group = |n: &Node| !n.muted && reg_all.get(&n.kind).is_some_and(|d| d.is_subgraph());
    for n in graph.nodes.values().filter(|n| is_group(n)) {
        if let Some(chain) = reg_all.subgraph_cycle(&n.kind) {
            return Err(crate::nodes::cycle_message(&chain));
        }
    }
    let mut g = graph.clone();
    while let Some(id) = g.nodes.values().find(|n| is_group(n)).map(|n| n.id) {
        let u = ungroup(&g, reg, id)?;
        g.apply(u.command).map_err(|e| e.to_string())?;
        if g.nodes.len() > super::MAX_NODES {
            return Err("the flattened graph is too large".into());
        }
    }
    g.groups.clear();
    Ok(g)
}

/// Exposes param `param` of node `node` inside group `def` on the group as `name`, with the
/// node's current value as the default and its range. `None` when the node or param does not
/// exist, or `name` is taken.
pub fn expose(
    def: &NodeDef,
    reg: &NodeRegistry,
    node: NodeId,
    param: &str,
    name: &str,
) -> Result<NodeDef, String> {
    let sub = def.graph.as_ref().ok_or("not a group")?;
    let inner = sub
        .node(node.0)
        .ok_or(format!("node {node} is not in the group"))?;
    let inner_def = reg
        .get(&inner.kind)
        .ok_or(format!("node {node}: unknown type '{}'", inner.kind))?;
    let p = inner_def
        .param(param)
        .ok_or(format!("node {node} has no param '{param}'"))?;
    if exposed_as(def, node, param).is_some() {
        return Err(format!("'{param}' of node {node} is already exposed"));
    }
    let mut taken: BTreeSet<String> = def
        .inputs
        .iter()
        .map(|i| i.name.clone())
        .chain(def.params.iter().map(|p| p.name.clone()))
        .collect();
    let name = unique(name, &mut taken);
    let mut out = def.clone();
    let mut exposed = p.clone();
    exposed.name = name.clone();
    exposed.default = inner
        .params
        .get(param)
        .cloned()
        .unwrap_or(p.default.clone());
    out.params.push(exposed);
    out.graph
        .as_mut()
        .expect("a subgraph")
        .exposed
        .insert(name, vec![(node.0, param.to_owned())]);
    Ok(out)
}

/// `def` with exposed param `name` taken off the group (the node inside keeps its own value).
pub fn unexpose(def: &NodeDef, name: &str) -> NodeDef {
    let mut out = def.clone();
    out.params.retain(|p| p.name != name);
    if let Some(g) = out.graph.as_mut() {
        g.exposed.remove(name);
    }
    out
}

/// The exposed name of param `param` of node `node` inside `def`, if it is exposed.
pub fn exposed_as<'a>(def: &'a NodeDef, node: NodeId, param: &str) -> Option<&'a str> {
    def.graph
        .as_ref()?
        .exposed
        .iter()
        .find_map(|(name, targets)| {
            targets
                .iter()
                .any(|(n, p)| *n == node.0 && p == param)
                .then_some(name.as_str())
        })
}

/// The value a param of a node inside `def` takes for instance `inst`: the instance's value
/// of the param that exposes it, else the inner node's own, else the inner type's default.
pub fn inner_param_value(
    def: &NodeDef,
    inst_params: &BTreeMap<String, ParamValue>,
    inner: &SubgraphNode,
    inner_def: &NodeDef,
    param: &str,
) -> Option<ParamValue> {
    if let Some(name) = exposed_as(def, NodeId(inner.id), param) {
        if let Some(v) = inst_params.get(name) {
            return Some(v.clone());
        }
        return def.param(name).map(|p| p.default.clone());
    }
    inner
        .params
        .get(param)
        .or_else(|| inner_def.param(param).map(|p| &p.default))
        .cloned()
}

/// Removes from `reg` every graph-defined type whose body does not validate (a node of an
/// unknown type, a type mismatch, a cycle...), and those that then use a removed one; returns
/// one line per type removed, naming its file and the node inside. Graphs that use a removed
/// type still load, with that node unknown.
pub fn check_library(reg: &mut NodeRegistry) -> Vec<String> {
    let mut problems = Vec::new();
    loop {
        let bad = reg.iter().filter(|d| d.is_subgraph()).find_map(|d| {
            let errors = super::validate_subgraph(d, reg);
            let first = errors.first()?;
            let more = match errors.len() {
                1 => String::new(),
                n => format!(" (and {} more)", n - 1),
            };
            Some((
                d.id.clone(),
                format!(
                    "{}: node '{}': {}{more}",
                    d.source.display(),
                    d.id,
                    first.body()
                ),
            ))
        });
        let Some((id, line)) = bad else {
            return problems;
        };
        reg.remove(&id);
        problems.push(line);
    }
}
