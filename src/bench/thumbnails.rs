//! The node thumbnails' probe stage per graph (every node that can show a thumbnail probed,
//! as with View > Node thumbnails): how long it takes to build, to run its whole grid and to
//! run one row of it (a software adapter runs the grid a band of rows a frame).

use super::{median, round3, BenchError, Line, Sink, ThumbnailsLine};
use crate::gpu::probe::PROBE_GRID;
use crate::gpu::{GpuContext, SceneConfig};
use crate::graph::Graph;
use crate::Library;
use std::time::Instant;

/// One `thumbnails` line per graph.
pub fn thumbnails(
    ctx: &GpuContext,
    lib: &Library,
    graphs: &[(String, Graph)],
    runs: usize,
    sink: &mut dyn Sink,
) -> Result<(), BenchError> {
    for (name, g) in graphs {
        let reg = g.registry(&lib.nodes);
        let nodes: Vec<_> = crate::compile::probe::probeable_nodes(g, &reg).collect();
        let config = SceneConfig::new(g.settings.dims);
        let probe = crate::editor::thumbnails::build_probe(
            ctx,
            g,
            &lib.nodes,
            &lib.shaders,
            &nodes,
            &config,
        )
        .map_err(|message| {
            BenchError::Gpu(crate::gpu::GpuError::Pipeline {
                stage: format!("probe of {name}"),
                message,
            })
        })?;
        let params = probe.compiled().layout.fill(g, &lib.nodes, 0.0);
        probe.write_params(&params)?;
        let time = |first: u32, rows: u32| {
            let t = Instant::now();
            probe.run_rows(first, rows);
            ctx.wait();
            t.elapsed().as_secs_f64() * 1e3
        };
        time(0, PROBE_GRID);
        let grid: Vec<f64> = (0..runs.max(1)).map(|_| time(0, PROBE_GRID)).collect();
        // Rows spread over the grid: the plane's rows cross rock and air differently.
        let rows: Vec<f64> = (0..runs.max(1) as u32)
            .map(|i| time(i * 7 % PROBE_GRID, 1))
            .collect();
        sink.line(&Line::Thumbnails(ThumbnailsLine {
            graph: name.clone(),
            nodes: g.nodes.len(),
            probes: probe.probes().len(),
            build_ms: round3(probe.build_ms),
            grid_ms: round3(median(grid)),
            row_ms: round3(median(rows)),
            adapter: ctx.adapter_name(),
        }));
    }
    Ok(())
}
