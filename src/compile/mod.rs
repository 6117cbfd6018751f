//! Graph + registry -> WGSL. Emits `fn density(p: vec3<f32>) -> f32` and
//! `fn material(s: Surface) -> Material` with one wrapper function per node type used, the
//! parameter layout (every numeric param reads a slot of the `graph_params` uniform, so param
//! edits never need new WGSL), and a span table that maps generated WGSL back to node ids so
//! naga's messages land on the node that caused them. Output is deterministic.

pub mod export;
pub mod shaders;

use crate::graph::{self, Diagnostic, Graph, NodeId, PortRef};
use crate::nodes::{NodeDef, NodeRegistry, NodeRole, ParamType, PortType};
use shaders::{ShaderError, ShaderLibrary, GRAPH_IMPORT};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::ops::Range;

/// Bind group and binding of the `graph_params` uniform in every stage and export.
pub const PARAMS_GROUP: u32 = 1;
/// See [`PARAMS_GROUP`].
pub const PARAMS_BINDING: u32 = 0;
/// Most parameter slots one graph may use (64 KiB of `vec4<f32>`, the smallest uniform limit).
pub const MAX_SLOTS: u32 = 4096;
/// Slot 0 holds graph-wide values: x = seed, y = time in seconds.
pub const GLOBALS_SLOT: u32 = 0;

/// Which piece of generated code a span belongs to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SpanOwner {
    /// The wrapper function of a node type (its body).
    NodeType(String),
    /// The call of one node instance.
    Node(NodeId),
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
    /// The node.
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
        for s in &self.slots {
            let value = graph
                .nodes
                .get(&s.node)
                .and_then(|n| reg.get(&n.kind).and_then(|d| n.param(d, &s.param)));
            if let Some(v) = value {
                for (dst, src) in out[s.slot as usize].iter_mut().zip(v.components()) {
                    *dst = *src;
                }
            }
        }
        out
    }

    /// The slot of a node's param, if that node was emitted.
    pub fn slot_of(&self, node: NodeId, param: &str) -> Option<u32> {
        self.slots
            .iter()
            .find(|s| s.node == node && s.param == param)
            .map(|s| s.slot)
    }
}

/// Options of a compilation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CompileOptions {
    /// Make `density` return this output port instead of the Density Output's input (preview of
    /// any node). Vector outputs preview as `length(v) - 0.5`.
    pub density_from: Option<PortRef>,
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
    /// Warnings from validation (unknown unused nodes, ignored params...).
    pub warnings: Vec<Diagnostic>,
    /// Whether the graph has a Material Output (else `material` is the default rock).
    pub has_material: bool,
}

impl CompiledGraph {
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
            SpanOwner::NodeType(kind) => self
                .live
                .iter()
                .copied()
                .find(|id| graph.nodes.get(id).is_some_and(|n| &n.kind == kind)),
        }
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
        /// naga's message, with the offending line.
        message: String,
    },
    /// A shared helper import is missing.
    #[error(transparent)]
    Shader(#[from] ShaderError),
    /// The graph needs more parameter slots than a uniform buffer holds.
    #[error("the graph needs {0} parameter slots; at most {MAX_SLOTS} fit")]
    TooManyParams(u32),
}

impl CompileError {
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

fn var_name(id: NodeId) -> String {
    format!("v{}", id.0)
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
    let diags = graph::validate(graph, reg);
    if diags.iter().any(Diagnostic::is_error) {
        return Err(CompileError::Invalid(
            diags.into_iter().filter(Diagnostic::is_error).collect(),
        ));
    }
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
    let live: BTreeSet<NodeId> = density_nodes.union(&material_nodes).copied().collect();

    // Param slots, in topological order of every emitted node.
    let order = topo_order(graph, &live);
    let mut layout = ParamLayout {
        slots: Vec::new(),
        slot_count: 1,
    };
    for &id in &order {
        for p in &def_of(id).params {
            layout.slots.push(ParamSlot {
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

    // Node types used, and the shared helpers they import.
    // Reroutes emit no call, so no function either.
    let kinds: BTreeSet<&str> = live
        .iter()
        .map(|id| def_of(*id))
        .filter(|d| d.role != NodeRole::Reroute)
        .map(|d| d.id.as_str())
        .collect();
    let mut imports: BTreeSet<String> = BTreeSet::from(["shared/types".to_owned()]);
    for k in &kinds {
        let def = reg.get(k).expect("validated");
        imports.extend(def.imports.iter().map(|i| format!("shared/{i}")));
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
    let _ = writeln!(
        w.code,
        "@group({PARAMS_GROUP}) @binding({PARAMS_BINDING}) var<uniform> graph_params: GraphParams;\n"
    );

    for k in &kinds {
        let def = reg.get(k).expect("validated");
        w.owned(SpanOwner::NodeType(def.id.clone()), |c| {
            emit_node_fn(c, def)
        });
    }

    let slot_expr = |id: NodeId, p: &crate::nodes::ParamDef| -> String {
        let slot = layout
            .slot_of(id, &p.name)
            .expect("every live param has a slot");
        let base = format!("graph_params.slots[{slot}]");
        match p.ty {
            ParamType::Scalar => format!("{base}.x"),
            ParamType::Int => format!("i32({base}.x)"),
            ParamType::Vec2 => format!("{base}.xy"),
            ParamType::Vec3 | ParamType::Color => format!("{base}.xyz"),
        }
    };
    // Emits the calls of `nodes` in order; returns the output node's call, which the caller
    // turns into the `return`.
    let into = graph.edges_by_input();
    let emit_calls = |w: &mut Writer, nodes: &BTreeSet<NodeId>| -> Option<(NodeId, String)> {
        let mut last_output_call = None;
        for &id in order.iter().filter(|id| nodes.contains(id)) {
            let def = def_of(id);
            let node = &graph.nodes[&id];
            // What an input of this node reads: the wire into it, else its default, else (an
            // open input of a muted node) its type's zero.
            let arg = |name: &str| -> Option<String> {
                let input = def.input(name)?;
                Some(match into.get(&PortRef::new(id, name)) {
                    Some(e) => {
                        let src = def_of(e.from.node);
                        if src.outputs.len() == 1 {
                            var_name(e.from.node)
                        } else {
                            format!("{}.{}", var_name(e.from.node), e.from.port)
                        }
                    }
                    None => input
                        .default
                        .as_ref()
                        .map_or_else(|| input.ty.zero_wgsl().into(), |d| d.wgsl("ctx")),
                })
            };
            let params: Vec<String> = def.params.iter().map(|p| slot_expr(id, p)).collect();
            let call = |inputs: &[String]| {
                let mut args = vec!["ctx".to_owned()];
                args.extend_from_slice(inputs);
                args.extend_from_slice(&params);
                format!("{}({})", def.fn_name(), args.join(", "))
            };
            let value = if def.role == NodeRole::Reroute {
                def.inputs
                    .first()
                    .and_then(|i| arg(&i.name))
                    .unwrap_or_else(|| "0.0".into())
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
                for i in 2..crate::nodes::MAX_VARIADIC_INPUTS {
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
            if def.role.is_output() {
                last_output_call = Some((id, value));
            } else {
                w.owned(SpanOwner::Node(id), |c| {
                    let _ = writeln!(c, "    let {} = {value};", var_name(id));
                });
            }
        }
        last_output_call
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
    let out_call = emit_calls(&mut w, &density_calls);
    match &opts.density_from {
        Some(port) => {
            let def = def_of(port.node);
            let ty = def.output(&port.port).map_or(PortType::Scalar, |o| o.ty);
            let v = if def.outputs.len() == 1 {
                var_name(port.node)
            } else {
                format!("{}.{}", var_name(port.node), port.port)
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
            if let Some((id, call)) = emit_calls(&mut w, &material_nodes) {
                w.owned(SpanOwner::Node(id), |c| {
                    let _ = writeln!(c, "    return {call};");
                });
            }
        }
        None => w.code.push_str("    return default_material(ctx);\n"),
    }
    w.code.push_str("}\n");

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
        warnings: diags,
        has_material: material_out.is_some(),
    };
    if let Err((offset, message)) = naga_check(&compiled.library) {
        let node = offset
            .and_then(|o| compiled.node_at(graph, o))
            .map(|id| (id, graph.title(reg, id).to_owned()));
        // Not a node's code: a helper file, named by its own line.
        let message = match offset
            .filter(|_| node.is_none())
            .and_then(|o| resolved.locate_offset(o))
        {
            Some(at) => format!("{at}: {message}"),
            None => message,
        };
        return Err(CompileError::Wgsl { node, message });
    }
    Ok(compiled)
}

fn emit_node_fn(c: &mut String, def: &NodeDef) {
    let ret = match def.role {
        NodeRole::DensityOutput => "f32".to_owned(),
        NodeRole::MaterialOutput => "Material".to_owned(),
        NodeRole::Function | NodeRole::Reroute if def.outputs.len() == 1 => {
            def.outputs[0].ty.wgsl().to_owned()
        }
        NodeRole::Function | NodeRole::Reroute => {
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
