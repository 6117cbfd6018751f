//! Probes: the value of chosen nodes at any point, for the editor's node thumbnails. With
//! [`super::CompileOptions::probes`] the compiler also emits the output buffer
//! `@group(0) @binding(1) var<storage, read_write> probe_out: array<vec4<f32>>` and
//! `fn graph_probe(p: vec3<f32>, point: u32, stride: u32, normal_taps: u32)`, which evaluates
//! every probed node (and what feeds it) at `p` and writes probe `k` (in the order of
//! [`super::CompiledGraph::probes`]) to `probe_out[k * stride + point]`, NaN and infinities as
//! 0; `const GRAPH_PROBES: u32` is their count. `normal_taps` must be 6, passed at run time
//! (see the material side below). Each value is written where it is computed, so
//! a graph of hundreds of probes needs no array of them in the shader (which made llvmpipe's
//! compile take minutes). `shaders/probe.wgsl` calls it on a grid of points.
//!
//! What a probe holds: a node's first output (a scalar in `.x`, a vec2 in `.xy`, a vec3 or a
//! colour in `.xyz`); for the Density Output, `density(p)`; for the Material Output, the albedo
//! of `material()`. Nodes of the material side see the density's outward gradient at `p` as
//! the surface normal (the Surface that the rock's shading would give them there), from
//! `density()` at six points around `p`, in a loop of `normal_taps` turns, a count the driver
//! only learns at run time, so that it keeps one copy of the density's code for them rather
//! than six. On llvmpipe six copies took 0.75 to 5.6 s to compile for the shipped presets (10
//! to 54 nodes), a generated graph of 67 nodes 34 s and one of 123 minutes; the loop compiles
//! the presets in 1.5 to 3 s and runs their grid as fast (`cascades bench --thumbnails`).
//! The count must come from a storage buffer: lavapipe recompiles a shader at every dispatch
//! whose loop is bounded by a uniform buffer's value (to unroll it), which took 0.56 s a band
//! of the grid for a generated graph of 295 nodes (2 ms from a storage buffer).

use super::emit::{var_name, Scope};
use super::{SpanOwner, Writer};
use crate::graph::{Graph, NodeId};
use crate::nodes::{NodeDef, NodeRegistry, NodeRole, PortType};
use std::collections::BTreeSet;
use std::fmt::Write as _;

/// How a probe's value reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProbeKind {
    /// A scalar field in `.x` (a density, a noise value...).
    Scalar,
    /// A vec2 or vec3 in `.xy` / `.xyz` (positions, warps, directions).
    Vector,
    /// A linear RGB colour in `.xyz`.
    Colour,
}

/// One probed node.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Probe {
    /// The node.
    pub node: NodeId,
    /// What its value is.
    pub kind: ProbeKind,
}

/// What a node's probe reads, if it can have one: its first output, `density(p)` for the
/// Density Output, the material's albedo for the Material Output. Reroute knots and group
/// ports have none.
pub fn probe_kind(def: &NodeDef) -> Option<ProbeKind> {
    match def.role {
        NodeRole::DensityOutput => Some(ProbeKind::Scalar),
        NodeRole::MaterialOutput => Some(ProbeKind::Colour),
        NodeRole::Function => def.outputs.first().map(|o| kind_of(o.ty)),
        _ => None,
    }
}

/// The nodes of `graph` (its own, not those inside groups) that can have a probe, by id; `reg`
/// is the graph's registry (with its local groups).
pub fn probeable_nodes<'a>(
    graph: &'a Graph,
    reg: &'a NodeRegistry,
) -> impl Iterator<Item = NodeId> + 'a {
    graph
        .nodes
        .values()
        .filter(|n| reg.get(&n.kind).and_then(probe_kind).is_some())
        .map(|n| n.id)
}

fn kind_of(ty: PortType) -> ProbeKind {
    match ty {
        PortType::Scalar => ProbeKind::Scalar,
        PortType::Vec2 | PortType::Vec3 => ProbeKind::Vector,
        PortType::Color => ProbeKind::Colour,
    }
}

/// The WGSL `vec4<f32>` of a probe of `id` (of type `def`).
fn probe_value(id: NodeId, def: &NodeDef) -> String {
    match def.role {
        NodeRole::DensityOutput => "vec4<f32>(density(p), 0.0, 0.0, 1.0)".into(),
        NodeRole::MaterialOutput => "vec4<f32>(material(ctx).albedo, 1.0)".into(),
        _ => {
            let Some(out) = def.outputs.first() else {
                return "vec4<f32>(0.0)".into();
            };
            let v = if def.outputs.len() == 1 {
                var_name(id)
            } else {
                format!("{}.{}", var_name(id), def.output_field(&out.name))
            };
            match out.ty {
                PortType::Scalar => format!("vec4<f32>({v}, 0.0, 0.0, 1.0)"),
                PortType::Vec2 => format!("vec4<f32>({v}, 0.0, 1.0)"),
                PortType::Vec3 | PortType::Color => format!("vec4<f32>({v}, 1.0)"),
            }
        }
    }
}

/// What [`emit`] needs of the compilation.
pub(super) struct ProbeInputs<'a> {
    /// The probes, in output order.
    pub probes: &'a [Probe],
    /// Every emitted node in topological order.
    pub order: &'a [NodeId],
    /// The nodes the probes need (the probed nodes and what feeds them).
    pub nodes: &'a BTreeSet<NodeId>,
    /// Whether any of them is on the material side (they then see a surface normal).
    pub material_side: bool,
}

/// Emits `GRAPH_PROBES`, `probe_out` and `graph_probe` (see the module doc).
pub(super) fn emit<'a>(
    w: &mut Writer,
    scope: &Scope<'_>,
    def_of: &dyn Fn(NodeId) -> &'a NodeDef,
    p: &ProbeInputs<'_>,
) {
    let count = p.probes.len();
    let _ = writeln!(
        w.code,
        "\nconst GRAPH_PROBES: u32 = {count}u;\n\n\
         @group(0) @binding(1) var<storage, read_write> probe_out: array<vec4<f32>>;\n\n\
         // NaN or infinite values become 0, so one bad node cannot poison a picture's scale.\n\
         fn graph_probe_store(i: u32, v: vec4<f32>) {{\n    \
         let finite = v == v & abs(v) < vec4<f32>(3.0e38);\n    \
         probe_out[i] = select(vec4<f32>(0.0), v, finite);\n}}\n"
    );
    let normal = if p.material_side {
        w.code.push_str(
            "// The outward surface normal at p: minus the density's gradient, by central\n\
             // differences. `taps` is 6 (the caller's, from the host): a loop that the driver\n\
             // cannot unroll holds one copy of density() for the six taps.\n\
             fn graph_probe_normal(p: vec3<f32>, taps: u32) -> vec3<f32> {\n    \
             let e = 0.01;\n    \
             var g = vec3<f32>(0.0);\n    \
             for (var i = 0u; i < taps; i++) {\n        \
             let axis = min(i / 2u, 2u);\n        \
             let s = select(-1.0, 1.0, (i & 1u) == 0u);\n        \
             var o = vec3<f32>(0.0);\n        \
             o[axis] = s * e;\n        \
             g[axis] += s * density(p + o);\n    \
             }\n    \
             let l = length(g);\n    \
             return select(vec3<f32>(0.0, 1.0, 0.0), -g / l, l > 1e-12);\n}\n\n",
        );
        "graph_probe_normal(p, normal_taps)"
    } else {
        "vec3<f32>(0.0)"
    };
    let _ = writeln!(
        w.code,
        "fn graph_probe(p: vec3<f32>, point: u32, stride: u32, normal_taps: u32) {{\n    let ctx = Surface(p, {normal}, 1.0, 0.0);"
    );
    // Output nodes are not calls of their own here: their probe is density() or material().
    let calls: BTreeSet<NodeId> = p
        .nodes
        .iter()
        .copied()
        .filter(|id| !def_of(*id).role.is_output())
        .collect();
    scope.emit(w, p.order, &calls);
    for (k, probe) in p.probes.iter().enumerate() {
        let value = probe_value(probe.node, def_of(probe.node));
        w.owned(SpanOwner::Node(probe.node), |c| {
            let _ = writeln!(c, "    graph_probe_store({k}u * stride + point, {value});");
        });
    }
    w.code.push_str("}\n");
}
