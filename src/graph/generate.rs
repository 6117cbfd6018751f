//! Random well-typed graphs, for property tests and the compile benchmark.

use super::{Graph, PortRef};
use crate::nodes::{NodeRegistry, NodeRole, ParamType, ParamValue, PortType};

/// A small deterministic PRNG (SplitMix64), so generated graphs depend only on the seed.
#[derive(Debug, Clone)]
pub struct SplitMix(pub u64);

impl SplitMix {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    /// Uniform in [lo, hi].
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        let t = (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32;
        lo + (hi - lo) * t
    }
}

/// How far the random nodes' sum moves the surface of [`random_graph`]'s sphere.
const ROUGHNESS: f32 = 0.25;

/// A graph of `function_nodes` random function nodes, wired with matching types only, whose
/// dangling scalar outputs are summed (so nearly every node is live), the sum clamped to
/// +-[`ROUGHNESS`] and added to a Sphere's density in the Density Output (so the graph has a
/// surface), plus a Material Output fed by the last colour, if any. Params are random within
/// range.
pub fn random_graph(reg: &NodeRegistry, function_nodes: usize, seed: u64) -> Graph {
    let mut rng = SplitMix(seed);
    let kinds: Vec<_> = reg
        .iter()
        .filter(|d| d.role == NodeRole::Function)
        .collect();
    let mut g = Graph::new(format!("random-{function_nodes}-{seed}"));
    g.settings.seed = (seed % 1000) as u32;
    // Outputs available so far, by type.
    let mut outputs: Vec<(PortRef, PortType)> = Vec::new();
    let mut used = std::collections::BTreeSet::new();
    for _ in 0..function_nodes {
        let def = kinds[rng.below(kinds.len())];
        let id = g.add(&def.id);
        for p in &def.params {
            let comps: Vec<f32> = (0..p.ty.components())
                .map(|_| {
                    let v = rng.range(p.min, p.max.min(p.min + 20.0));
                    if p.ty == ParamType::Int {
                        v.round().clamp(p.min, p.max)
                    } else {
                        v
                    }
                })
                .collect();
            if rng.below(2) == 0 {
                if let Some(n) = g.nodes.get_mut(&id) {
                    n.params
                        .insert(p.name.clone(), ParamValue::from_components(&comps));
                }
            }
        }
        for input in &def.inputs {
            // Prefer recent outputs so chains grow deep; leave some inputs on their defaults.
            let candidates: Vec<&(PortRef, PortType)> = outputs
                .iter()
                .rev()
                .take(12)
                .filter(|(_, t)| *t == input.ty)
                .collect();
            let must = input.default.is_none();
            if !candidates.is_empty() && (must || rng.below(4) != 0) {
                let (from, _) = candidates[rng.below(candidates.len())].clone();
                used.insert(from.clone());
                g.connect(from, PortRef::new(id, &input.name));
            } else if must {
                let c = g.add("constant");
                g.connect(PortRef::new(c, "value_out"), PortRef::new(id, &input.name));
            }
        }
        for o in &def.outputs {
            outputs.push((PortRef::new(id, &o.name), o.ty));
        }
    }
    let mut total: Option<PortRef> = None;
    for (port, ty) in &outputs {
        if *ty != PortType::Scalar || used.contains(port) {
            continue;
        }
        total = Some(match total {
            None => port.clone(),
            Some(acc) => {
                let add = g.add("add");
                g.connect(acc, PortRef::new(add, "a"));
                g.connect(port.clone(), PortRef::new(add, "b"));
                PortRef::new(add, "sum")
            }
        });
    }
    let src = total.unwrap_or_else(|| {
        let c = g.add("constant");
        PortRef::new(c, "value_out")
    });
    // The sum, clamped, roughens a sphere: random params often take the sum far out of range
    // (to infinity, even) everywhere, and a graph without a surface would draw no rock.
    let clamp = g.add("clamp");
    if let Some(n) = g.nodes.get_mut(&clamp) {
        for (name, v) in [("low", -ROUGHNESS), ("high", ROUGHNESS)] {
            n.params.insert(name.into(), ParamValue::Scalar(v));
        }
    }
    g.connect(src, PortRef::new(clamp, "a"));
    let sphere = g.add("sphere");
    let rough = g.add("add");
    g.connect(PortRef::new(sphere, "d"), PortRef::new(rough, "a"));
    g.connect(PortRef::new(clamp, "clamped"), PortRef::new(rough, "b"));
    let out = g.add("density_output");
    g.connect(PortRef::new(rough, "sum"), PortRef::new(out, "density"));
    if let Some((color, _)) = outputs.iter().rev().find(|(_, t)| *t == PortType::Color) {
        let m = g.add("material_output");
        g.connect(color.clone(), PortRef::new(m, "albedo"));
    }
    g
}

/// A chain of `n_nodes` nodes (at least 2): a Constant, `n_nodes - 2` Negates one after the
/// other, then the Density Output; every node has a position. The loader's benchmark and its
/// linear-time test load `to_ron(&chain(n))`.
pub fn chain(n_nodes: usize) -> Graph {
    let n = n_nodes.max(2);
    let mut g = Graph::new(format!("chain-{n}"));
    let mut prev = PortRef::new(g.add("constant"), "value_out");
    for i in 1..n {
        let last = i == n - 1;
        let id = g.add(if last { "density_output" } else { "negate" });
        let input = if last { "density" } else { "a" };
        if let Some(node) = g.nodes.get_mut(&id) {
            node.pos = Some([(i % 100) as f32 * 200.0, (i / 100) as f32 * 150.0]);
        }
        g.edges.push(super::Edge {
            from: prev,
            to: PortRef::new(id, input),
        });
        prev = PortRef::new(id, "negated");
    }
    g.edges.sort();
    g
}

/// A graph of `groups` local groups, each a [`random_graph`] of `nodes` function nodes (its
/// outputs' wires become the group's outputs), each group used `uses` times, every use's
/// first scalar output summed into the Density Output: the compile benchmark's test of
/// subgraphs emitted once and called many times.
pub fn grouped_graph(
    reg: &NodeRegistry,
    groups: usize,
    nodes: usize,
    uses: usize,
    seed: u64,
) -> Graph {
    let mut g = Graph::new(format!("grouped-{groups}x{nodes}x{uses}"));
    let mut terms: Vec<PortRef> = Vec::new();
    for i in 0..groups {
        let body = random_graph(reg, nodes, seed.wrapping_add(i as u64));
        let inner: std::collections::BTreeSet<_> = body
            .nodes
            .values()
            .filter(|n| reg.get(&n.kind).is_some_and(|d| !d.role.is_output()))
            .map(|n| n.id)
            .collect();
        let id = format!("group_{i}");
        let Ok(grouping) = super::subgraph::group(&body, reg, &inner, &id, &format!("Group {i}"))
        else {
            continue;
        };
        let Some(out) = grouping
            .def
            .outputs
            .iter()
            .find(|o| o.ty == PortType::Scalar)
            .map(|o| o.name.clone())
        else {
            continue;
        };
        g.groups.push(grouping.def);
        for _ in 0..uses {
            let n = g.add(&id);
            terms.push(PortRef::new(n, &out));
        }
    }
    g.groups.sort_by(|a, b| a.id.cmp(&b.id));
    // Sums of at most 64 terms, each feeding the next.
    let mut acc: Option<PortRef> = None;
    for chunk in terms.chunks(crate::nodes::MAX_VARIADIC_INPUTS - 1) {
        let sum = g.add("sum");
        let inputs = acc.take().into_iter().chain(chunk.iter().cloned());
        for (k, t) in inputs.enumerate() {
            g.connect(t, PortRef::new(sum, crate::nodes::variadic_port_name(k)));
        }
        acc = Some(PortRef::new(sum, "sum"));
    }
    let out = g.add("density_output");
    if let Some(total) = acc {
        g.connect(total, PortRef::new(out, "density"));
    }
    g
}
