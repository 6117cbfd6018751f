//! Graph + registry -> WGSL. Emits `fn density(p: vec3<f32>) -> f32` and
//! `fn material(s: Surface) -> Material` with one wrapper function per node type used, the
//! parameter layout (every numeric param reads a slot of the `graph_params` buffer, so param
//! edits never need new WGSL), and a span table that maps generated WGSL back to node ids so
//! naga's messages land on the node that caused them. Output is deterministic. With probes
//! ([`CompileOptions::probes`], see [`probe`]) it also emits `graph_probe`, the values of chosen
//! nodes at a point (the editor's node thumbnails).

mod emit;
pub mod export;
pub mod probe;
pub mod shaders;

use emit::var_name;
pub use probe::{Probe, ProbeKind};

use crate::graph::{self, Diagnostic, Graph, NodeId, PortRef};
use crate::nodes::{NodeDef, NodeRegistry, NodeRole, ParamType, PortType};
use shaders::{ShaderError, ShaderLibrary, GRAPH_IMPORT};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::ops::Range;

/// Bind group and binding of the `graph_params` buffer in every stage and export (declared in
/// shaders/shared/graph_params.wgsl and its uniform twin).
pub const PARAMS_GROUP: u32 = 1;
/// See [`PARAMS_GROUP`].
pub const PARAMS_BINDING: u32 = 0;
/// The import that declares `graph_params` (a storage buffer; see [`ParamsBinding`]).
pub const PARAMS_IMPORT: &str = "shared/graph_params";

/// How a stage binds the graph's parameter buffer. Exported shaders always read it as
/// storage, which holds any graph; the app's own stages read it as a uniform where the graph's
/// slots fit in the adapter's uniform binding (`GpuContext::params_binding`): on llvmpipe each
/// storage read is a load per lane with its bounds test, and a uniform's one load for all of
/// them took the density of graphs/cascades.ron from 570-590 ms to 97-158 ms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ParamsBinding {
    /// `var<uniform>` (shaders/shared/graph_params_uniform.wgsl).
    Uniform,
    /// `var<storage, read>` (shaders/shared/graph_params.wgsl).
    Storage,
}

impl ParamsBinding {
    /// The binding of a graph of `slots` slots where a uniform binding holds at most
    /// `max_uniform_bytes`.
    pub fn for_slots(slots: u32, max_uniform_bytes: u64) -> Self {
        if u64::from(slots.max(1)) * 16 <= max_uniform_bytes {
            ParamsBinding::Uniform
        } else {
            ParamsBinding::Storage
        }
    }

    /// Its name in bench lines.
    pub fn name(self) -> &'static str {
        match self {
            ParamsBinding::Uniform => "uniform",
            ParamsBinding::Storage => "storage",
        }
    }

    /// The `//#import` substitutes (import, library file) that make a stage read the params
    /// this way, for [`CompiledGraph::stage_with`].
    pub fn substitutes(self) -> &'static [(&'static str, &'static str)] {
        match self {
            ParamsBinding::Uniform => &[(PARAMS_IMPORT, "shared/graph_params_uniform")],
            ParamsBinding::Storage => &[],
        }
    }
}
/// Most parameter slots one graph may use (1 MiB of `vec4<f32>`, well inside the smallest
/// storage-buffer binding any adapter offers: a graph that uses its subgraphs many times has
/// many params, each use its own).
pub const MAX_SLOTS: u32 = 1 << 16;
/// Slot 0 holds graph-wide values: x = seed, y = time in seconds.
pub const GLOBALS_SLOT: u32 = 0;

/// Which piece of generated code a span belongs to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SpanOwner {
    /// The wrapper function of a node type (its body).
    NodeType(String),
    /// The call of one node instance.
    Node(NodeId),
    /// The call of a node inside a subgraph's function.
    Inner {
        /// The subgraph's type id.
        group: String,
        /// The node inside it.
        node: NodeId,
    },
}

/// A byte range of [`CompiledGraph::code`] and who owns it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Span {
    /// Byte range in `code`.
    pub range: Range<usize>,
    /// Owner.
    pub owner: SpanOwner,
}

/// Where one node param lives in the parameter buffer.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamSlot {
    /// The group nodes from the graph down to the node (empty for a node of the graph itself;
    /// `[g]` for a node inside group node `g`, `[g, h]` inside group node `h` inside `g`...).
    pub path: Vec<NodeId>,
    /// The node (in the graph, or in the body of the last group of `path`).
    pub node: NodeId,
    /// The param's name.
    pub param: String,
    /// Index into `graph_params.slots` (a `vec4<f32>` each).
    pub slot: u32,
    /// Its type.
    pub ty: ParamType,
}

/// The parameter buffer layout of a compiled graph.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ParamLayout {
    /// One entry per param of every emitted node.
    pub slots: Vec<ParamSlot>,
    /// Number of `vec4<f32>` slots, globals included.
    pub slot_count: u32,
}

impl ParamLayout {
    /// The buffer contents for `graph`'s current param values (missing values take the
    /// definition's default). `time_s` fills the globals slot.
    pub fn fill(&self, graph: &Graph, reg: &NodeRegistry, time_s: f32) -> Vec<[f32; 4]> {
        let mut out = vec![[0.0f32; 4]; self.slot_count as usize];
        out[GLOBALS_SLOT as usize] = [graph.settings.seed as f32, time_s, 0.0, 0.0];
        let reg = &*graph.registry(reg);
        for s in &self.slots {
            if let Some(v) = param_value(graph, reg, &s.path, s.node, &s.param) {
                out[s.slot as usize] = s.ty.slot(v.components());
            }
        }
        out
    }

    /// The slot of a node's param, if that node was emitted.
    pub fn slot_of(&self, node: NodeId, param: &str) -> Option<u32> {
        self.slots
            .iter()
            .find(|s| s.path.is_empty() && s.node == node && s.param == param)
            .map(|s| s.slot)
    }
}

/// The value of param `param` of `node`, which sits below the group nodes `path` of `graph`:
/// each group's exposed params feed the nodes inside (see [`ParamSlot::path`]).
fn param_value(
    graph: &Graph,
    reg: &NodeRegistry,
    path: &[NodeId],
    node: NodeId,
    param: &str,
) -> Option<crate::nodes::ParamValue> {
    let Some((first, rest)) = path.split_first() else {
        let n = graph.nodes.get(&node)?;
        return n.param(reg.get(&n.kind)?, param).cloned();
    };
    let inst = graph.nodes.get(first)?;
    let mut def = reg.get(&inst.kind)?;
    // The params the current group node has: its own values (the rest take its defaults).
    let mut values = inst.params.clone();
    for id in rest {
        let inner = def.graph.as_ref()?.node(id.0)?;
        let inner_def = reg.get(&inner.kind)?;
        let mut next = BTreeMap::new();
        for p in &inner_def.params {
            if let Some(v) =
                graph::subgraph::inner_param_value(def, &values, inner, inner_def, &p.name)
            {
                next.insert(p.name.clone(), v);
            }
        }
        values = next;
        def = inner_def;
    }
    let inner = def.graph.as_ref()?.node(node.0)?;
    let inner_def = reg.get(&inner.kind)?;
    graph::subgraph::inner_param_value(def, &values, inner, inner_def, param)
}

/// Options of a compilation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CompileOptions {
    /// Make `density` return this output port instead of the Density Output's input (preview of
    /// any node). Vector outputs preview as `length(v) - 0.5`.
    pub density_from: Option<PortRef>,
    /// Nodes to probe (see [`probe`]): `graph_probe` evaluates each at any point. Nodes that
    /// have no probe ([`probe::probe_kind`]), unknown ones and repeats are left out; the
    /// probed nodes and what feeds them are validated as if they fed an output.
    pub probes: Vec<NodeId>,
}

/// A graph turned into WGSL.
#[derive(Debug, Clone)]
pub struct CompiledGraph {
    /// The graph's name (for headers).
    pub name: String,
    /// Shared helper files the code needs, e.g. `shared/noise`.
    pub imports: Vec<String>,
    /// The generated code alone (structs, params, node functions, `density`, `material`).
    pub code: String,
    /// A complete module: the imports resolved, then `code`. Validated by naga.
    pub library: String,
    /// Byte offset of `code` within `library`.
    pub code_offset: usize,
    /// Parameter buffer layout.
    pub layout: ParamLayout,
    /// Spans of `code` by owner.
    pub spans: Vec<Span>,
    /// Node ids that were emitted.
    pub live: BTreeSet<NodeId>,
    /// For each node type used, at any depth of subgraphs, the first emitted node of the graph
    /// that uses it (itself or through its subgraph): where a naga error in its code is shown.
    pub users: BTreeMap<String, NodeId>,
    /// Warnings from validation (unknown unused nodes, ignored params...).
    pub warnings: Vec<Diagnostic>,
    /// Whether the graph has a Material Output (else `material` is the default rock).
    pub has_material: bool,
    /// The probes `graph_probe` returns, in order (empty without [`CompileOptions::probes`]).
    pub probes: Vec<Probe>,
    /// The parameter slots `density` reads, sorted and merged: the globals and the params of
    /// every node feeding the density (a group node's whole block). An edit of any other
    /// param changes only the material (see [`CompiledGraph::same_density`]).
    pub density_slots: Vec<Range<u32>>,
    /// The same for `graph_probe` (empty without probes): the globals and the params of the
    /// probed nodes and every node feeding them, and the density's where it shades the
    /// material side by the surface normal (see [`CompiledGraph::same_probes`]).
    pub probe_slots: Vec<Range<u32>>,
}

impl CompiledGraph {
    /// Whether parameter buffers `a` and `b` of this graph's layout give the same density: the
    /// same length and the same bits in every slot of [`Self::density_slots`]. Then the volume
    /// and mesh of one are those of the other, and only the rock's shading can differ.
    pub fn same_density(&self, a: &[[f32; 4]], b: &[[f32; 4]]) -> bool {
        same_in(&self.density_slots, a, b)
    }

    /// The same as [`Self::same_density`] for the probes ([`Self::probe_slots`]): then
    /// `graph_probe` gives the same values with either buffer.
    pub fn same_probes(&self, a: &[[f32; 4]], b: &[[f32; 4]]) -> bool {
        same_in(&self.probe_slots, a, b)
    }

    /// The text that `//#import graph` expands to: the helper imports then the code.
    pub fn module_text(&self) -> String {
        let mut t = String::new();
        for i in &self.imports {
            let _ = writeln!(t, "//#import {i}");
        }
        t.push_str(&self.code);
        t
    }

    /// A stage shader of `lib` with the graph's code imported where it says `//#import graph`.
    pub fn stage(&self, lib: &ShaderLibrary, stage: &str) -> Result<String, ShaderError> {
        self.stage_with(lib, stage, &[])
    }

    /// Like [`CompiledGraph::stage`], with `substitutes` (import name, library file) read in
    /// place of those imports: the rock renderer samples the baked texture sets
    /// (`shared/rock_sampled`) where nodes import the procedural ones (`shared/rock`).
    pub fn stage_with(
        &self,
        lib: &ShaderLibrary,
        stage: &str,
        substitutes: &[(&str, &str)],
    ) -> Result<String, ShaderError> {
        self.stage_mapped(lib, stage, substitutes).map(|r| r.text)
    }

    /// Like [`CompiledGraph::stage_with`], with the map from lines of the text back to the
    /// shader files (see [`shaders::SourceMap`]).
    pub fn stage_mapped(
        &self,
        lib: &ShaderLibrary,
        stage: &str,
        substitutes: &[(&str, &str)],
    ) -> Result<shaders::Resolved, ShaderError> {
        let module = self.module_text();
        let mut extra = vec![(GRAPH_IMPORT, module.as_str())];
        for (import, file) in substitutes {
            let text = lib.get(file).ok_or_else(|| ShaderError::UnknownImport {
                file: stage.into(),
                line: 0,
                name: (*file).into(),
            })?;
            extra.push((*import, text));
        }
        lib.resolve_mapped(stage, &extra)
    }

    /// The node responsible for a byte offset of `library`, if any.
    pub fn node_at(&self, graph: &Graph, offset: usize) -> Option<NodeId> {
        let off = offset.checked_sub(self.code_offset)?;
        let span = self
            .spans
            .iter()
            .filter(|s| s.range.contains(&off))
            .min_by_key(|s| s.range.len())?;
        match &span.owner {
            SpanOwner::Node(id) => Some(*id),
            SpanOwner::NodeType(kind) | SpanOwner::Inner { group: kind, .. } => self
                .live
                .iter()
                .copied()
                .find(|id| graph.nodes.get(id).is_some_and(|n| &n.kind == kind))
                .or_else(|| self.users.get(kind).copied()),
        }
    }

    /// The node type whose function holds a byte offset of `library`, if one does.
    pub fn kind_at(&self, offset: usize) -> Option<String> {
        let off = offset.checked_sub(self.code_offset)?;
        self.spans
            .iter()
            .filter(|s| s.range.contains(&off))
            .find_map(|s| match &s.owner {
                SpanOwner::NodeType(kind) => Some(kind.clone()),
                _ => None,
            })
    }

    /// The subgraph and the node inside it responsible for a byte offset of `library`, if the
    /// offset is in a subgraph's function.
    pub fn inner_at(&self, offset: usize) -> Option<(String, NodeId)> {
        let off = offset.checked_sub(self.code_offset)?;
        self.spans
            .iter()
            .filter(|s| s.range.contains(&off))
            .min_by_key(|s| s.range.len())
            .and_then(|s| match &s.owner {
                SpanOwner::Inner { group, node } => Some((group.clone(), *node)),
                _ => None,
            })
    }
}

/// Why a graph did not compile.
#[derive(Debug, thiserror::Error)]
pub enum CompileError {
    /// Validation found errors (each names its node and port). Every one is an error, so the
    /// message does not repeat `error: ` before each.
    #[error("{}", .0.iter().map(|d| d.body().to_string()).collect::<Vec<_>>().join("\n"))]
    Invalid(Vec<Diagnostic>),
    /// The generated WGSL failed naga's parser or validator.
    #[error("{}{message}", .node.as_ref().map(|(id, t)| format!("node {id} '{t}': ")).unwrap_or_default())]
    Wgsl {
        /// The node whose code caused it, when known.
        node: Option<(NodeId, String)>,
        /// Inside a subgraph: its type id and the node there (`node` is the group node of the
        /// graph that uses it).
        inner: Option<(String, NodeId)>,
        /// naga's message, with the offending line.
        message: String,
    },
    /// A shared helper import is missing.
    #[error(transparent)]
    Shader(#[from] ShaderError),
    /// The graph needs more parameter slots than [`MAX_SLOTS`].
    #[error("the graph needs {0} parameter slots; at most {MAX_SLOTS} fit")]
    TooManyParams(u32),
}

impl CompileError {
    /// The subgraph and the node inside it this error is about, if one.
    pub fn inner(&self) -> Option<&(String, NodeId)> {
        match self {
            CompileError::Wgsl { inner, .. } => inner.as_ref(),
            _ => None,
        }
    }

    /// The node this error is about, if one.
    pub fn node(&self) -> Option<NodeId> {
        match self {
            CompileError::Invalid(d) => d.iter().find_map(|d| d.node.as_ref().map(|n| n.0)),
            CompileError::Wgsl { node, .. } => node.as_ref().map(|n| n.0),
            _ => None,
        }
    }
}

/// Order `nodes` so every node comes after the nodes feeding it; ties by id (deterministic).
fn topo_order(graph: &Graph, nodes: &BTreeSet<NodeId>) -> Vec<NodeId> {
    let mut indeg: BTreeMap<NodeId, usize> = nodes.iter().map(|n| (*n, 0)).collect();
    let mut succ: BTreeMap<NodeId, Vec<NodeId>> = BTreeMap::new();
    for e in &graph.edges {
        if nodes.contains(&e.from.node) && nodes.contains(&e.to.node) {
            *indeg.entry(e.to.node).or_default() += 1;
            succ.entry(e.from.node).or_default().push(e.to.node);
        }
    }
    let mut ready: BTreeSet<NodeId> = indeg
        .iter()
        .filter(|(_, d)| **d == 0)
        .map(|(n, _)| *n)
        .collect();
    let mut order = Vec::with_capacity(nodes.len());
    while let Some(n) = ready.pop_first() {
        order.push(n);
        for s in succ.get(&n).into_iter().flatten() {
            let d = indeg.entry(*s).or_default();
            *d -= 1;
            if *d == 0 {
                ready.insert(*s);
            }
        }
    }
    order
}

/// Code writer that records which node owns which lines.
struct Writer {
    code: String,
    spans: Vec<Span>,
}

impl Writer {
    fn owned(&mut self, owner: SpanOwner, f: impl FnOnce(&mut String)) {
        let start = self.code.len();
        f(&mut self.code);
        self.spans.push(Span {
            range: start..self.code.len(),
            owner,
        });
    }
}

/// Compiles with default options. See [`compile_with`].
pub fn compile(
    graph: &Graph,
    reg: &NodeRegistry,
    lib: &ShaderLibrary,
) -> Result<CompiledGraph, CompileError> {
    compile_with(graph, reg, lib, &CompileOptions::default())
}

/// Validates `graph`, generates WGSL, and checks it with naga.
pub fn compile_with(
    graph: &Graph,
    reg: &NodeRegistry,
    lib: &ShaderLibrary,
    opts: &CompileOptions,
) -> Result<CompiledGraph, CompileError> {
    let probe_roots: Vec<NodeId> = {
        let reg = graph.registry(reg);
        let mut seen = BTreeSet::new();
        opts.probes
            .iter()
            .copied()
            .filter(|id| {
                graph
                    .nodes
                    .get(id)
                    .and_then(|n| reg.get(&n.kind))
                    .and_then(probe::probe_kind)
                    .is_some()
                    && seen.insert(*id)
            })
            .collect()
    };
    let diags = graph::validate_with_roots(graph, reg, &probe_roots);
    if diags.iter().any(Diagnostic::is_error) {
        return Err(CompileError::Invalid(
            diags.into_iter().filter(Diagnostic::is_error).collect(),
        ));
    }
    let reg = &*graph.registry(reg);
    let def_of = |id: NodeId| -> &NodeDef {
        // Validation guarantees every live node has a known type.
        reg.get(&graph.nodes[&id].kind).expect("validated")
    };
    let role_node = |role: NodeRole| {
        graph
            .nodes
            .values()
            .find(|n| reg.get(&n.kind).is_some_and(|d| d.role == role))
            .map(|n| n.id)
    };
    let density_out = role_node(NodeRole::DensityOutput);
    let material_out = role_node(NodeRole::MaterialOutput);

    if let Some(port) = &opts.density_from {
        let known = graph
            .nodes
            .get(&port.node)
            .and_then(|n| reg.get(&n.kind))
            .and_then(|d| d.output(&port.port));
        if known.is_none() {
            return Err(CompileError::Invalid(vec![Diagnostic {
                severity: graph::Severity::Error,
                node: Some((port.node, graph.title(reg, port.node).to_owned())),
                port: Some(port.port.clone()),
                message: "cannot preview: no such output".into(),
            }]));
        }
    }
    let density_roots: Vec<NodeId> = match &opts.density_from {
        Some(p) => vec![p.node],
        None => density_out.into_iter().collect(),
    };
    let density_nodes = graph::live_upstream(graph, reg, density_roots);
    let material_nodes = graph::live_upstream(graph, reg, material_out);
    let probe_nodes = graph::live_upstream(graph, reg, probe_roots.iter().copied());
    let mut live: BTreeSet<NodeId> = density_nodes.union(&material_nodes).copied().collect();
    live.extend(probe_nodes.iter().copied());
    let order = topo_order(graph, &live);

    // Subgraphs used, laid out once each (inner ones first).
    let mut subs = emit::Subgraphs::default();
    for &id in &order {
        let def = def_of(id);
        if def.is_subgraph() {
            subs.visit(def, reg);
        }
    }

    // Param slots, in topological order of every emitted node; a group node takes a block
    // of its subgraph's size.
    let mut layout = ParamLayout {
        slots: Vec::new(),
        slot_count: 1,
    };
    let mut bases: BTreeMap<NodeId, u32> = BTreeMap::new();
    for &id in &order {
        let def = def_of(id);
        if def.is_subgraph() {
            if graph.nodes[&id].muted {
                continue;
            }
            let sub = &subs.layouts[&def.id];
            let start = layout.slot_count;
            bases.insert(id, start);
            layout
                .slots
                .extend(sub.placed(id, start).map(|s| ParamSlot {
                    path: s.path,
                    node: s.node,
                    param: s.param,
                    slot: s.offset,
                    ty: s.ty,
                }));
            layout.slot_count = layout.slot_count.saturating_add(sub.size);
            continue;
        }
        for p in &def.params {
            layout.slots.push(ParamSlot {
                path: Vec::new(),
                node: id,
                param: p.name.clone(),
                slot: layout.slot_count,
                ty: p.ty,
            });
            layout.slot_count += 1;
        }
    }
    if layout.slot_count > MAX_SLOTS {
        return Err(CompileError::TooManyParams(layout.slot_count));
    }

    // Node types used (here and inside the subgraphs), and the shared helpers they import.
    // Reroutes emit no call, so no function either.
    let mut kinds: BTreeSet<&str> = live
        .iter()
        .map(|id| def_of(*id))
        .filter(|d| d.role != NodeRole::Reroute && !d.is_subgraph())
        .map(|d| d.id.as_str())
        .collect();
    kinds.extend(subs.kinds.iter().map(String::as_str));
    // The buffer `GraphParams` is read from (see [`ParamsBinding`]).
    let mut imports: BTreeSet<String> =
        BTreeSet::from(["shared/types".to_owned(), PARAMS_IMPORT.to_owned()]);
    for k in &kinds {
        let def = reg.get(k).expect("validated");
        imports.extend(def.imports.iter().map(|i| format!("shared/{i}")));
        // A rotation param is read through `rotation_matrix`.
        if def.params.iter().any(|p| p.ty == ParamType::Rotation) {
            imports.insert("shared/math".to_owned());
        }
    }
    let imports: Vec<String> = imports.into_iter().collect();

    let mut w = Writer {
        code: String::new(),
        spans: Vec::new(),
    };
    let name = if graph.name.is_empty() {
        "untitled"
    } else {
        &graph.name
    };
    let _ = writeln!(
        w.code,
        "// Generated from graph \"{}\".",
        comment_text(name)
    );
    let _ = writeln!(
        w.code,
        "\nstruct GraphParams {{\n    slots: array<vec4<f32>, {}>,\n}}\n",
        layout.slot_count
    );

    for k in &kinds {
        let def = reg.get(k).expect("validated");
        w.owned(SpanOwner::NodeType(def.id.clone()), |c| {
            emit_node_fn(c, def)
        });
    }
    for id in &subs.order {
        let def = reg.get(id).expect("validated");
        emit_subgraph_fn(&mut w, def, reg, &subs.layouts[id]);
    }

    let slot = |id: NodeId, p: &crate::nodes::ParamDef| -> String {
        layout
            .slot_of(id, &p.name)
            .expect("every live param has a slot")
            .to_string()
    };
    let base = |id: NodeId| format!("{}u", bases.get(&id).copied().unwrap_or(0));
    let owner = SpanOwner::Node;
    let scope = emit::Scope {
        graph,
        reg,
        slot: &slot,
        base: &base,
        owner: &owner,
        inside: None,
    };

    // density()
    w.code.push_str(
        "fn density(p: vec3<f32>) -> f32 {\n    let ctx = Surface(p, vec3<f32>(0.0), 1.0, 0.0);\n",
    );
    let density_calls: BTreeSet<NodeId> = density_nodes
        .iter()
        .copied()
        .filter(|id| Some(*id) != material_out)
        .collect();
    let out_call = scope.emit(&mut w, &order, &density_calls);
    match &opts.density_from {
        Some(port) => {
            let def = def_of(port.node);
            let ty = def.output(&port.port).map_or(PortType::Scalar, |o| o.ty);
            let v = if def.outputs.len() == 1 {
                var_name(port.node)
            } else {
                format!("{}.{}", var_name(port.node), def.output_field(&port.port))
            };
            let expr = match (def.role, ty) {
                (NodeRole::Function | NodeRole::Reroute, PortType::Scalar) => v,
                (NodeRole::Function | NodeRole::Reroute, _) => format!("length({v}) - 0.5"),
                _ => "0.0".into(),
            };
            let _ = writeln!(w.code, "    return {expr};\n}}\n");
        }
        None => {
            if let Some((id, call)) = out_call {
                w.owned(SpanOwner::Node(id), |c| {
                    let _ = writeln!(c, "    return {call};");
                });
            }
            w.code.push_str("}\n\n");
        }
    }

    // material()
    w.code
        .push_str("fn material(s: Surface) -> Material {\n    let ctx = s;\n");
    match material_out {
        Some(_) => {
            if let Some((id, call)) = scope.emit(&mut w, &order, &material_nodes) {
                w.owned(SpanOwner::Node(id), |c| {
                    let _ = writeln!(c, "    return {call};");
                });
            }
        }
        None => w.code.push_str("    return default_material(ctx);\n"),
    }
    w.code.push_str("}\n");

    let probes: Vec<Probe> = probe_roots
        .iter()
        .filter_map(|&id| probe::probe_kind(def_of(id)).map(|kind| Probe { node: id, kind }))
        .collect();
    // A probe of the material side is shaded by the density's surface normal.
    let material_side = probe_nodes
        .iter()
        .any(|id| material_nodes.contains(id) && !density_nodes.contains(id));
    if !probes.is_empty() {
        let inputs = probe::ProbeInputs {
            probes: &probes,
            order: &order,
            nodes: &probe_nodes,
            material_side,
        };
        probe::emit(&mut w, &scope, &def_of, &inputs);
    }

    // Which top-level node stands for each node type used (for errors inside subgraphs).
    let mut users: BTreeMap<String, NodeId> = BTreeMap::new();
    for &id in &order {
        let def = def_of(id);
        users.entry(def.id.clone()).or_insert(id);
        if def.is_subgraph() {
            let mut stack = vec![def.id.clone()];
            while let Some(k) = stack.pop() {
                let Some(g) = reg.get(&k).and_then(|d| d.graph.as_ref()) else {
                    continue;
                };
                for inner in g.kinds() {
                    if !users.contains_key(inner) {
                        users.insert(inner.to_owned(), id);
                        stack.push(inner.to_owned());
                    }
                }
            }
        }
    }

    // What code evaluating `nodes` reads: the globals (the seed) and each node's params (a
    // group node's whole block).
    let slots_read = |nodes: &mut dyn Iterator<Item = NodeId>| {
        let mut read: Vec<Range<u32>> = Vec::new();
        read.push(GLOBALS_SLOT..GLOBALS_SLOT + 1);
        for id in nodes {
            match (bases.get(&id), subs.layouts.get(&def_of(id).id)) {
                (Some(&base), Some(sub)) => read.push(base..base + sub.size),
                _ => read.extend(
                    layout
                        .slots
                        .iter()
                        .filter(|s| s.path.is_empty() && s.node == id)
                        .map(|s| s.slot..s.slot + 1),
                ),
            }
        }
        merge_ranges(read)
    };
    let density_slots = slots_read(&mut density_nodes.iter().copied());
    let probe_slots = if probes.is_empty() {
        Vec::new()
    } else {
        let normal = density_nodes.iter().filter(|_| material_side);
        slots_read(&mut probe_nodes.iter().chain(normal).copied())
    };

    let mut header = String::new();
    for i in &imports {
        let _ = writeln!(header, "//#import {i}");
    }
    let mut done = BTreeSet::new();
    let resolved = lib.resolve_text_mapped(GRAPH_IMPORT, &header, &mut done)?;
    let helpers = resolved.text.as_str();
    let library = format!("{helpers}{}", w.code);
    let compiled = CompiledGraph {
        name: name.to_owned(),
        imports,
        code_offset: helpers.len(),
        code: w.code,
        library,
        layout,
        spans: w.spans,
        live,
        users,
        warnings: diags,
        has_material: material_out.is_some(),
        probes,
        density_slots,
        probe_slots,
    };
    if let Err((offset, message)) = naga_check(&compiled.library) {
        let node = offset
            .and_then(|o| compiled.node_at(graph, o))
            .map(|id| (id, graph.title(reg, id).to_owned()));
        // Inside a subgraph: name the node there too (the call's node, or for a node type's
        // function used only inside subgraphs, the first node of that type in them).
        let inner = offset.and_then(|o| {
            compiled.inner_at(o).or_else(|| {
                let kind = compiled.kind_at(o)?;
                let inst_kind = &graph.nodes.get(&node.as_ref()?.0)?.kind;
                (inst_kind != &kind)
                    .then(|| first_inner_of_kind(reg, inst_kind, &kind, 0))
                    .flatten()
            })
        });
        let inner_at = inner.clone();
        let inner = inner.map(|(kind, id)| {
            let title = reg.get(&kind).map_or(kind.clone(), |d| d.title.clone());
            let inner_title = reg
                .get(&kind)
                .and_then(|d| d.graph.as_ref())
                .and_then(|g| g.node(id.0))
                .map(|n| reg.get(&n.kind).map_or(n.kind.clone(), |d| d.title.clone()))
                .unwrap_or_default();
            format!("inside '{title}', node {id} '{inner_title}': ")
        });
        // Not a node's code: a helper file, named by its own line.
        let message = match offset
            .filter(|_| node.is_none())
            .and_then(|o| resolved.locate_offset(o))
        {
            Some(at) => format!("{at}: {message}"),
            None => format!("{}{message}", inner.unwrap_or_default()),
        };
        return Err(CompileError::Wgsl {
            node,
            inner: inner_at,
            message,
        });
    }
    Ok(compiled)
}

/// Whether `a` and `b` have the same length and the same bits in every slot of `slots`.
fn same_in(slots: &[Range<u32>], a: &[[f32; 4]], b: &[[f32; 4]]) -> bool {
    let bits = |v: &[f32; 4]| v.map(f32::to_bits);
    a.len() == b.len()
        && slots.iter().all(|r| {
            let r = (r.start as usize).min(a.len())..(r.end as usize).min(a.len());
            a[r.clone()].iter().map(bits).eq(b[r].iter().map(bits))
        })
}

/// `ranges` sorted, overlapping and touching ones merged, empty ones dropped.
fn merge_ranges(mut ranges: Vec<Range<u32>>) -> Vec<Range<u32>> {
    ranges.retain(|r| r.start < r.end);
    ranges.sort_by_key(|r| r.start);
    let mut out: Vec<Range<u32>> = Vec::with_capacity(ranges.len());
    for r in ranges {
        match out.last_mut() {
            Some(last) if r.start <= last.end => last.end = last.end.max(r.end),
            _ => out.push(r),
        }
    }
    out
}

/// The first node of type `kind` inside subgraph `group` or the subgraphs it uses: that
/// subgraph's id and the node.
fn first_inner_of_kind(
    reg: &NodeRegistry,
    group: &str,
    kind: &str,
    depth: usize,
) -> Option<(String, NodeId)> {
    let g = reg.get(group)?.graph.as_ref()?;
    if depth > crate::nodes::MAX_SUBGRAPH_DEPTH {
        return None;
    }
    if let Some(n) = g.nodes.iter().find(|n| n.kind == kind) {
        return Some((group.to_owned(), NodeId(n.id)));
    }
    g.kinds()
        .into_iter()
        .find_map(|k| first_inner_of_kind(reg, k, kind, depth + 1))
}

/// One subgraph's function: `fn subgraph_<id>(ctx, base, in_<input>...) -> <output>`, the
/// calls of its body with params read at `base + offset`.
fn emit_subgraph_fn(w: &mut Writer, def: &NodeDef, reg: &NodeRegistry, lay: &emit::SubLayout) {
    let scoped = reg.scoped(def);
    let start = w.code.len();
    let ret = if def.outputs.len() == 1 {
        def.outputs[0].ty.wgsl().to_owned()
    } else {
        let _ = writeln!(w.code, "struct {} {{", def.out_struct_name());
        for o in &def.outputs {
            let _ = writeln!(
                w.code,
                "    {}: {},",
                def.output_field(&o.name),
                o.ty.wgsl()
            );
        }
        let _ = writeln!(w.code, "}}\n");
        def.out_struct_name()
    };
    let mut args = vec!["ctx: Surface".to_owned(), "base: u32".to_owned()];
    args.extend(
        def.inputs
            .iter()
            .map(|i| format!("in_{}: {}", i.name, i.ty.wgsl())),
    );
    let _ = writeln!(
        w.code,
        "// {} ({}, a subgraph): {}",
        comment_text(&def.title),
        def.id,
        comment_text(&def.doc)
    );
    let _ = writeln!(
        w.code,
        "fn {}({}) -> {ret} {{",
        def.subgraph_fn_name(),
        args.join(", ")
    );
    let slot = |id: NodeId, p: &crate::nodes::ParamDef| -> String {
        let k = lay.offsets.get(&(id, p.name.clone())).copied().unwrap_or(0);
        format!("base + {k}u")
    };
    let base = |id: NodeId| format!("base + {}u", lay.bases.get(&id).copied().unwrap_or(0));
    let kind = def.id.clone();
    let owner = move |id: NodeId| SpanOwner::Inner {
        group: kind.clone(),
        node: id,
    };
    let scope = emit::Scope {
        graph: &lay.body,
        reg: &scoped,
        slot: &slot,
        base: &base,
        owner: &owner,
        inside: Some(def),
    };
    let out = scope.emit(w, &lay.order, &lay.live);
    let value = out.map(|(_, call)| call).unwrap_or_else(|| {
        let zeros: Vec<&str> = def.outputs.iter().map(|o| o.ty.zero_wgsl()).collect();
        match zeros.as_slice() {
            [one] => (*one).to_owned(),
            _ => format!("{}({})", def.out_struct_name(), zeros.join(", ")),
        }
    });
    let _ = writeln!(w.code, "    return {value};\n}}\n");
    w.spans.push(Span {
        range: start..w.code.len(),
        owner: SpanOwner::NodeType(def.id.clone()),
    });
}

fn emit_node_fn(c: &mut String, def: &NodeDef) {
    let ret = match def.role {
        NodeRole::DensityOutput => "f32".to_owned(),
        NodeRole::MaterialOutput => "Material".to_owned(),
        // Group ports are never emitted as functions; they take the plain arms.
        _ if def.outputs.len() == 1 => def.outputs[0].ty.wgsl().to_owned(),
        _ => {
            let _ = writeln!(c, "struct {} {{", def.out_struct_name());
            for o in &def.outputs {
                let _ = writeln!(c, "    {}: {},", o.name, o.ty.wgsl());
            }
            let _ = writeln!(c, "}}\n");
            def.out_struct_name()
        }
    };
    let mut args = vec!["ctx: Surface".to_owned()];
    args.extend(
        def.inputs
            .iter()
            .map(|i| format!("{}: {}", i.name, i.ty.wgsl())),
    );
    args.extend(
        def.params
            .iter()
            .map(|p| format!("{}: {}", p.name, p.ty.wgsl())),
    );
    let _ = writeln!(
        c,
        "// {} ({}): {}",
        comment_text(&def.title),
        def.id,
        comment_text(&def.doc)
    );
    let _ = writeln!(c, "fn {}({}) -> {ret} {{", def.fn_name(), args.join(", "));
    let multi = def.role == NodeRole::Function && def.outputs.len() > 1;
    if multi {
        let _ = writeln!(c, "    var out: {ret};");
    }
    // Bodies are re-indented: common leading whitespace removed, four spaces added.
    let lines: Vec<&str> = def.body.trim_matches('\n').lines().collect();
    let indent = lines
        .iter()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.len() - l.trim_start().len())
        .min()
        .unwrap_or(0);
    for line in lines {
        let line = line.get(indent..).unwrap_or(line.trim_start()).trim_end();
        if line.is_empty() {
            c.push('\n');
        } else {
            let _ = writeln!(c, "    {line}");
        }
    }
    if multi {
        let _ = writeln!(c, "    return out;");
    }
    let _ = writeln!(c, "}}\n");
}

/// Most characters of a user string that [`comment_text`] keeps.
pub const COMMENT_TEXT_CHARS: usize = 200;

/// Whether `c` may not appear in a one-line comment: control characters (newlines, NUL, C1),
/// the Unicode line and paragraph separators (line breaks to WGSL and JavaScript), bidi
/// controls (they reorder how the code around them reads) and the byte order mark.
fn unsafe_in_comment(c: char) -> bool {
    c.is_control()
        || matches!(
            c,
            '\u{2028}' | '\u{2029}' | '\u{061c}' | '\u{200e}' | '\u{200f}' | '\u{feff}'
        )
        || ('\u{202a}'..='\u{202e}').contains(&c)
        || ('\u{2066}'..='\u{2069}').contains(&c)
}

/// Any user string (a graph name, a file path, a node's title or doc) made safe to paste into
/// a one-line comment of generated text (WGSL, GLSL, HLSL, MSL, OBJ, PLY, XML): control
/// characters, line breaks and bidi controls become spaces; comment markers (`/*`, `*/`, `//`,
/// XML's `--`) are split by a space so they open or close nothing; a trailing backslash (a line
/// continuation in GLSL and C) is dropped; the text is cut to [`COMMENT_TEXT_CHARS`] characters
/// with an ellipsis. Other Unicode is kept.
pub fn comment_text(s: &str) -> String {
    let mut out = String::with_capacity(s.len().min(4 * COMMENT_TEXT_CHARS) + 4);
    let mut count = 0;
    let mut cut = false;
    let mut prev = ' ';
    for c in s.chars() {
        if count >= COMMENT_TEXT_CHARS {
            cut = true;
            break;
        }
        let c = if unsafe_in_comment(c) { ' ' } else { c };
        // `/*`, `*/`, `//` and `--` split apart.
        if matches!((prev, c), ('/', '*') | ('*', '/') | ('/', '/') | ('-', '-')) {
            out.push(' ');
            count += 1;
        }
        out.push(c);
        count += 1;
        prev = c;
    }
    while out.ends_with('\\') {
        out.pop();
    }
    if cut {
        out.push('…');
    }
    out
}

/// Parses and validates a WGSL module with naga. On failure: the byte offset of the first
/// labelled span (if any) and a message that quotes the offending line.
pub fn naga_check(
    source: &str,
) -> Result<(naga::Module, naga::valid::ModuleInfo), (Option<usize>, String)> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| {
        let offset = e
            .labels()
            .next()
            .map(|(span, _)| span.to_range().map_or(0, |r| r.start));
        (offset, with_line(source, offset, e.message()))
    })?;
    let mut validator = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    );
    let info = validator.validate(&module).map_err(|e| {
        let offset = e
            .spans()
            .next()
            .and_then(|(span, _)| span.to_range())
            .map(|r| r.start);
        let mut msg = e.as_inner().to_string();
        let mut src: &dyn std::error::Error = e.as_inner();
        while let Some(next) = src.source() {
            let _ = write!(msg, ": {next}");
            src = next;
        }
        (offset, with_line(source, offset, &msg))
    })?;
    Ok((module, info))
}

fn with_line(source: &str, offset: Option<usize>, message: &str) -> String {
    match offset {
        Some(o) if o <= source.len() => {
            let line_no = source[..o].matches('\n').count() + 1;
            let line = source.lines().nth(line_no - 1).unwrap_or("").trim();
            format!("{message} (at `{line}`)")
        }
        _ => message.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::ParamsBinding;

    #[test]
    fn params_are_a_uniform_up_to_the_binding_size_and_storage_beyond() {
        let kib64 = 64 << 10;
        assert_eq!(ParamsBinding::for_slots(0, kib64), ParamsBinding::Uniform);
        assert_eq!(
            ParamsBinding::for_slots(4096, kib64),
            ParamsBinding::Uniform
        );
        assert_eq!(
            ParamsBinding::for_slots(4097, kib64),
            ParamsBinding::Storage
        );
        assert_eq!(
            ParamsBinding::for_slots(1024, 16 << 10),
            ParamsBinding::Uniform
        );
        assert_eq!(
            ParamsBinding::for_slots(1025, 16 << 10),
            ParamsBinding::Storage
        );
        assert_eq!(
            ParamsBinding::for_slots(super::MAX_SLOTS, u64::MAX),
            ParamsBinding::Uniform
        );
        assert!(ParamsBinding::Storage.substitutes().is_empty());
        // Both declarations bind where the layouts and exports say.
        let lib = super::ShaderLibrary::embedded();
        let at = format!(
            "@group({}) @binding({}) var<",
            super::PARAMS_GROUP,
            super::PARAMS_BINDING
        );
        for file in [super::PARAMS_IMPORT, "shared/graph_params_uniform"] {
            let text = lib.get(file).expect(file);
            assert!(text.contains(&at), "{file} does not bind at `{at}`");
        }
        assert_eq!(
            ParamsBinding::Uniform.substitutes(),
            &[(super::PARAMS_IMPORT, "shared/graph_params_uniform")]
        );
    }
}
