//! Graph compilation (validate + codegen + naga) per graph, and the graphs the compile and
//! editor benches share.

use super::{round3, BenchError, CompileLine, Line, Sink};
use crate::graph::Graph;
use crate::Library;
use std::path::PathBuf;
use std::time::Instant;

/// Function nodes of the generated graph both benches add.
const GENERATED_NODES: usize = 200;

/// The graphs the compile and editor benches measure, with the names their lines carry: the
/// files given (none: every shipped preset, see [`crate::preset_names`]), then a generated 200-node graph.
pub fn graphs(lib: &Library, given: &[PathBuf]) -> Result<Vec<(String, Graph)>, BenchError> {
    let args: Vec<PathBuf> = if given.is_empty() {
        crate::preset_names()
            .iter()
            .map(|n| crate::preset_arg(n))
            .collect()
    } else {
        given.to_vec()
    };
    let mut graphs = Vec::with_capacity(args.len() + 1);
    for arg in args {
        let g = crate::load_graph(&arg)?;
        graphs.push((crate::graph_source(&arg).to_string(), g));
    }
    graphs.push((
        format!("generated-{GENERATED_NODES}"),
        crate::graph::generate::random_graph(&lib.nodes, GENERATED_NODES, 7),
    ));
    Ok(graphs)
}

/// Local groups, function nodes per group and uses of each group in the generated graph of
/// subgraphs the compile bench adds (see [`crate::graph::generate::grouped_graph`]).
const GROUPED: (usize, usize, usize) = (20, 20, 10);

/// One `compile` line per graph: the median time of a compile after one warm-up; then the
/// generated graph of subgraphs.
pub fn compile(
    lib: &Library,
    graphs: &[(String, Graph)],
    runs: usize,
    sink: &mut dyn Sink,
) -> Result<(), BenchError> {
    let (groups, nodes, uses) = GROUPED;
    let grouped = crate::graph::generate::grouped_graph(&lib.nodes, groups, nodes, uses, 11);
    let extra = [(
        format!("generated-{groups}x{nodes}x{uses}-subgraphs"),
        grouped,
    )];
    for (name, g) in graphs.iter().chain(&extra) {
        let mut emitted = crate::compile::compile(g, &lib.nodes, &lib.shaders)?
            .live
            .len();
        let mut times = Vec::with_capacity(runs.max(1));
        for _ in 0..runs.max(1) {
            let t = Instant::now();
            emitted = crate::compile::compile(g, &lib.nodes, &lib.shaders)?
                .live
                .len();
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
        sink.line(&Line::Compile(CompileLine {
            graph: name.clone(),
            nodes: g.nodes.len(),
            emitted,
            ms: round3(super::median(times)),
        }));
    }
    Ok(())
}
