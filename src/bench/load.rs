//! Loading graph files: a generated chain of nodes written out and read back at growing sizes,
//! to show that loading and validation stay linear in the file's size.

use super::{round3, BenchError, Line, LoadLine, Sink};
use std::path::Path;
use std::time::Instant;

/// Chain lengths measured: the last is the size a loader must handle in well under 2 s.
const NODES: [usize; 4] = [10_000, 45_000, 100_000, 200_000];

/// One `load` line per chain length: parse (text to `Graph`, with every check the file format
/// makes) and validate, the median of `runs` after the first.
pub fn load(runs: usize, sink: &mut dyn Sink) -> Result<(), BenchError> {
    let reg = crate::load_registry().map_err(|e| BenchError::Editor(e.to_string()))?;
    for n in NODES {
        let g = crate::graph::generate::chain(n);
        let text = crate::graph::to_ron(&g);
        let path = Path::new("generated-chain.ron");
        let (mut parse_ms, mut validate_ms) = (Vec::new(), Vec::new());
        for _ in 0..runs.clamp(1, 5) + 1 {
            let t = Instant::now();
            let loaded = crate::graph::parse(&text, path)?;
            parse_ms.push(t.elapsed().as_secs_f64() * 1e3);
            let t = Instant::now();
            let problems = crate::graph::validate(&loaded, &reg);
            validate_ms.push(t.elapsed().as_secs_f64() * 1e3);
            // The chain is valid by construction: a report would make the timing meaningless.
            if let Some(p) = problems.first() {
                return Err(BenchError::Editor(format!("generated chain: {p}")));
            }
        }
        parse_ms.remove(0);
        validate_ms.remove(0);
        sink.line(&Line::Load(LoadLine {
            graph: format!("generated-chain-{n}"),
            nodes: g.nodes.len(),
            bytes: text.len(),
            parse_ms: round3(super::median(parse_ms)),
            validate_ms: round3(super::median(validate_ms)),
        }));
    }
    Ok(())
}
