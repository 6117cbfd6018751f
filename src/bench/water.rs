//! The water: a step of the graph's waterfalls after 300 steps of flow, a whole frame (step +
//! sky, rock and water) at the bench size, and a step of 1 M particles.

use super::stages::Case;
use super::{gpu_or_wall, mib, quality_name, round3, time_frames, BenchError, Line, Sink, Timer};
use super::{FrameLine, WaterLine};
use crate::gpu::water::{self, Particle};
use crate::gpu::water::{Water, WaterConfig};
use crate::gpu::{Camera, Layer, RenderTarget, STEP_S};
use std::time::Instant;

/// Particles of the large step.
const MILLION: u32 = 1_000_000;

/// Steps of flow before the graph's waterfalls are timed, so the particles have spread.
const SETTLE_STEPS: u32 = 300;

pub(super) fn water(
    case: &Case,
    target: &RenderTarget,
    camera: &Camera,
    sink: &mut dyn Sink,
) -> Result<(), BenchError> {
    let Case {
        ctx, scene, opts, ..
    } = *case;
    let adapter = ctx.adapter_name();
    let mut w = Water::new(ctx, scene, &case.lib.shaders, WaterConfig::default())?;
    for note in &w.set_waterfalls(ctx, scene, &case.graph.waterfalls) {
        sink.warning(note);
    }
    for _ in 0..SETTLE_STEPS {
        w.step(ctx, scene, STEP_S, false);
    }
    ctx.wait();
    let timed = w.has_timestamps();
    let runs = opts.runs.max(1);
    let (mut gpu_ms, mut wall_ms) = (Vec::new(), Vec::new());
    for _ in 0..runs {
        let t = Instant::now();
        let ms = w.step(ctx, scene, STEP_S, timed);
        ctx.wait();
        wall_ms.push(t.elapsed().as_secs_f64() * 1e3);
        gpu_ms.extend(ms);
    }
    let particles = w.stats(ctx)?.particles;
    let (ms, timer, wall) = gpu_or_wall(gpu_ms, wall_ms);
    sink.line(&Line::Water(WaterLine {
        graph: case.name.clone(),
        dims: case.dims,
        particles,
        ms: round3(ms),
        timer,
        wall_ms: round3(wall),
        adapter: adapter.clone(),
        gpu_memory_mb: mib(w.memory_bytes()),
    }));
    let (ms, fps) = time_frames(ctx, opts.runs, |enc| {
        w.encode_step(ctx, scene, enc, STEP_S, false);
        let layers: [&dyn Layer; 1] = [&w];
        scene.render_layers(ctx, enc, target, camera, &layers);
    });
    sink.line(&Line::FrameWithWater(FrameLine {
        graph: case.name.clone(),
        dims: case.dims,
        size: opts.size,
        quality: quality_name(opts.quality),
        particles: w.stats(ctx)?.particles,
        ms: round3(ms),
        fps: round3(fps),
        timer: Timer::Wall,
        adapter: adapter.clone(),
    }));
    drop(w);
    // Falling particles spread through the volume, reloaded before each timed step.
    let mut big = Water::new(
        ctx,
        scene,
        &case.lib.shaders,
        WaterConfig {
            capacity: water::MAX_CAPACITY,
            ..Default::default()
        },
    )?;
    let (lo, hi) = scene.bounds();
    let mut rng = crate::graph::generate::SplitMix(0x000b_e4c4);
    let load: Vec<Particle> = (0..MILLION)
        .map(|id| Particle {
            position: [
                rng.range(lo.x, hi.x),
                rng.range(lo.y, hi.y),
                rng.range(lo.z, hi.z),
            ],
            kind_bits: 2,
            velocity: [
                rng.range(-0.2, 0.2),
                rng.range(-1.0, 0.0),
                rng.range(-0.2, 0.2),
            ],
            id,
            life: 8.0,
            ..Default::default()
        })
        .collect();
    let (mut gpu_ms, mut wall_ms) = (Vec::new(), Vec::new());
    for i in 0..runs + 1 {
        big.load_particles(ctx, &load);
        ctx.wait();
        let t = Instant::now();
        let ms = big.step(ctx, scene, STEP_S, timed);
        ctx.wait();
        if i > 0 {
            wall_ms.push(t.elapsed().as_secs_f64() * 1e3);
            gpu_ms.extend(ms);
        }
    }
    let (ms, timer, wall) = gpu_or_wall(gpu_ms, wall_ms);
    sink.line(&Line::Water(WaterLine {
        graph: case.name.clone(),
        dims: case.dims,
        particles: MILLION,
        ms: round3(ms),
        timer,
        wall_ms: round3(wall),
        adapter,
        gpu_memory_mb: mib(big.memory_bytes()),
    }));
    Ok(())
}
