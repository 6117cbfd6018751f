//! The dragonfly swarm: a behaviour step and the LOD pass, at the graph's count and at 10 k,
//! and a picture with the flies against one without them.

use super::stages::Case;
use super::{median, round3, time_frames, BenchError, Line, Sink, SwarmLine, Timer};
use crate::gpu::swarm::Swarm;
use crate::gpu::{Camera, Layer, RenderTarget, STEP_S};
use std::time::Instant;

/// The large swarm measured besides the graph's own.
const LARGE_SWARM: u32 = 10_000;

/// Steps flown before timing, so the flies have left their start positions.
const SETTLE_STEPS: u32 = 10;

pub(super) fn swarm(
    case: &Case,
    target: &RenderTarget,
    camera: &Camera,
    sink: &mut dyn Sink,
) -> Result<(), BenchError> {
    let ctx = case.ctx;
    let (rock_frame_ms, _) = time_frames(ctx, case.opts.runs, |enc| {
        case.scene.render(ctx, enc, target, camera);
    });
    let settings = case.graph.swarm_or_default();
    let mut counts = vec![settings.count, LARGE_SWARM];
    counts.retain(|c| *c > 0);
    counts.dedup();
    for count in counts {
        let mut s = settings.clone();
        s.count = count;
        let mut swarm = Swarm::new(ctx, &case.lib.shaders, case.scene, &s)?;
        swarm.run(ctx, case.scene, SETTLE_STEPS, STEP_S);
        ctx.wait();
        let (mut step_ms, mut lod_ms, mut wall_ms) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..case.opts.runs.max(1) {
            let t = Instant::now();
            let times = swarm.step_timed(ctx, case.scene, STEP_S);
            ctx.wait();
            wall_ms.push(t.elapsed().as_secs_f64() * 1e3);
            if let Some(t) = times {
                step_ms.push(t.step_ms);
                lod_ms.push(t.lod_ms);
            }
        }
        let wall = median(wall_ms);
        let (frame_ms, _) = time_frames(ctx, case.opts.runs, |enc| {
            let layers: [&dyn Layer; 1] = [&swarm];
            case.scene.render_layers(ctx, enc, target, camera, &layers);
        });
        let (ms, lod, timer) = if step_ms.is_empty() {
            (wall, None, Timer::Wall)
        } else {
            (median(step_ms), Some(round3(median(lod_ms))), Timer::Gpu)
        };
        sink.line(&Line::Swarm(SwarmLine {
            dragonflies: count,
            ms: round3(ms),
            lod_ms: lod,
            timer,
            wall_ms: round3(wall),
            frame_ms: round3(frame_ms),
            rock_frame_ms: round3(rock_frame_ms),
            graph: case.name.clone(),
            dims: case.dims,
            adapter: ctx.adapter_name(),
        }));
    }
    Ok(())
}
