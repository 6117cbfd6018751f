//! GPU timestamp queries of every stage: pairs of queries (begin, end) around compute passes,
//! each pair resolved into its own aligned block of one buffer and read back as milliseconds.

use super::readback::read_buffer;
use super::GpuContext;
use std::ops::Range;

/// Bytes of the resolve buffer given to each pair.
const BLOCK_BYTES: u64 = wgpu::QUERY_RESOLVE_BUFFER_ALIGNMENT;

/// `pairs` begin/end timestamp pairs of one stage; pair `p` is queries `2p` and `2p + 1`.
pub(super) struct Timestamps {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    period_ns: f32,
    pairs: u32,
}

impl Timestamps {
    /// The queries of a stage, or `None` where the adapter has no (trusted) timestamps.
    pub fn new(ctx: &GpuContext, label: &str, pairs: u32) -> Option<Self> {
        ctx.timestamps.then(|| Timestamps {
            set: ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some(label),
                ty: wgpu::QueryType::Timestamp,
                count: 2 * pairs,
            }),
            resolve: ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: u64::from(pairs) * BLOCK_BYTES,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            period_ns: ctx.queue.get_timestamp_period(),
            pairs,
        })
    }

    /// Writes of a pass that pair `pair` brackets alone.
    pub fn pass(&self, pair: u32) -> wgpu::ComputePassTimestampWrites<'_> {
        self.writes(Some(2 * pair), Some(2 * pair + 1))
    }

    /// Writes of the first of several passes that pair `pair` brackets.
    pub fn begin(&self, pair: u32) -> wgpu::ComputePassTimestampWrites<'_> {
        self.writes(Some(2 * pair), None)
    }

    /// Writes of the last of several passes that pair `pair` brackets.
    pub fn end(&self, pair: u32) -> wgpu::ComputePassTimestampWrites<'_> {
        self.writes(None, Some(2 * pair + 1))
    }

    fn writes(&self, begin: Option<u32>, end: Option<u32>) -> wgpu::ComputePassTimestampWrites<'_> {
        wgpu::ComputePassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: begin,
            end_of_pass_write_index: end,
        }
    }

    /// Resolves `pairs` (each into its block). Resolve only pairs this submission wrote: some
    /// drivers wait forever on a query that was never written.
    pub fn resolve(&self, enc: &mut wgpu::CommandEncoder, pairs: Range<u32>) {
        for pair in pairs {
            let queries = 2 * pair..2 * pair + 2;
            enc.resolve_query_set(
                &self.set,
                queries,
                &self.resolve,
                u64::from(pair) * BLOCK_BYTES,
            );
        }
    }

    /// Waits for the GPU and reads every pair back.
    pub fn read(&self, ctx: &GpuContext, what: &str) -> Option<Ticks> {
        let bytes = u64::from(self.pairs) * BLOCK_BYTES;
        let raw = read_buffer(ctx, &self.resolve, 0, bytes, what).ok()?;
        let words: Vec<u64> = bytemuck::pod_collect_to_vec(&raw);
        let block = (BLOCK_BYTES / 8) as usize;
        let ticks = (0..self.pairs as usize)
            .flat_map(|p| [words[p * block], words[p * block + 1]])
            .collect();
        Some(Ticks {
            ticks,
            period_ns: self.period_ns,
        })
    }
}

/// Timestamps read back, by query index.
pub(super) struct Ticks {
    ticks: Vec<u64>,
    period_ns: f32,
}

impl Ticks {
    /// Milliseconds from query `begin` to query `end`; `None` where either was not written (a
    /// zero tick) or they run backwards.
    pub fn span_ms(&self, begin: u32, end: u32) -> Option<f64> {
        let (a, b) = (self.ticks[begin as usize], self.ticks[end as usize]);
        (b >= a && a != 0).then(|| (b - a) as f64 * f64::from(self.period_ns) * 1e-6)
    }

    /// Milliseconds of pair `pair`.
    pub fn pair_ms(&self, pair: u32) -> Option<f64> {
        self.span_ms(2 * pair, 2 * pair + 1)
    }
}

#[cfg(test)]
mod tests {
    use super::Ticks;

    #[test]
    fn spans_scale_by_the_period_and_skip_unwritten_queries() {
        let t = Ticks {
            ticks: vec![1000, 3000, 0, 500, 9000, 8000],
            period_ns: 2.0,
        };
        // 2000 ticks of 2 ns.
        assert_eq!(t.pair_ms(0), Some(0.004));
        // A query never written reads 0; one that runs backwards is no time either.
        assert_eq!(t.pair_ms(1), None);
        assert_eq!(t.pair_ms(2), None);
        assert_eq!(t.span_ms(0, 4), Some(0.016));
    }
}
