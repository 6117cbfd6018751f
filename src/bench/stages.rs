//! The scene's stages, one at a time and all together, and a frame of sky and rock; then the
//! water and swarm benches on the same scene.

use super::{
    gpu_or_wall, mib, quality_name, round3, time_frames, BenchError, Line, Options, RenderLine,
    Sink, StageLine, Timer,
};
use crate::editor::live_scene::software_preview_config;
use crate::gpu::{GpuContext, RenderTarget, Scene, SceneConfig, StageTimes, StageTuning, Work};
use crate::Library;
use std::time::Instant;

/// One graph at one volume size on the GPU: what the water and swarm benches share.
pub(super) struct Case<'a> {
    pub ctx: &'a GpuContext,
    pub lib: &'a Library,
    pub scene: &'a Scene,
    pub graph: &'a crate::graph::Graph,
    pub name: String,
    pub dims: [u32; 3],
    pub opts: &'a Options,
}

/// The rock's stage lines of graph `g` at its dims (`density`, `lighting`, `mesh`, `rebuild`,
/// and on a software adapter `preview_rebuild`: a rebuild in the config the editor's preview
/// uses there, [`software_preview_config`]); the scene and its triangles for the benches after.
pub fn rock_stages(
    ctx: &GpuContext,
    lib: &Library,
    g: &crate::graph::Graph,
    name: &str,
    opts: &Options,
    sink: &mut dyn Sink,
) -> Result<(Scene, u64), BenchError> {
    let compiled = crate::compile::compile(g, &lib.nodes, &lib.shaders)?;
    let params = compiled.layout.fill(g, &lib.nodes, 0.0);
    let dims = g.settings.dims;
    let mut cfg = SceneConfig::new(dims);
    // The adapter's tuning, with what the options say in its place.
    let adapters = cfg.tuning_on(ctx);
    cfg.tuning = Some(StageTuning {
        ray_lanes: opts.ray_lanes.unwrap_or(adapters.ray_lanes),
        march: opts.march.unwrap_or(adapters.march),
        surface_with_lattice: opts
            .surface_with_lattice
            .unwrap_or(adapters.surface_with_lattice),
        uniform_params: opts.uniform_params.unwrap_or(adapters.uniform_params),
        fill_in_lighting: opts.fill_in_lighting.unwrap_or(adapters.fill_in_lighting),
        mesher_triangles: opts.mesher_triangles.unwrap_or(adapters.mesher_triangles),
        interpolate_quads: opts.interpolate_quads.unwrap_or(adapters.interpolate_quads),
        mesher_beside_march: opts
            .mesher_beside_march
            .unwrap_or(adapters.mesher_beside_march),
        ..adapters
    });
    let mut scene = Scene::new(ctx, &compiled, &lib.shaders, cfg, &params)?;
    scene.quality = opts.quality;
    let triangles = scene.mesh_stats(ctx)?.triangles();
    let full = scene.full_work();
    let stages: [(Wrap, Work, Pick); 4] = [
        (
            Line::Density,
            Work {
                density: full.density.clone(),
                ..Default::default()
            },
            |t| t.density_ms,
        ),
        (
            Line::Lighting,
            Work {
                lighting: full.lighting.clone(),
                ..Default::default()
            },
            |t| t.lighting_ms,
        ),
        (
            Line::Mesh,
            Work {
                chunks: full.chunks.clone(),
                ..Default::default()
            },
            |t| t.mesh_ms,
        ),
        (Line::Rebuild, full.clone(), |t| t.total_ms),
    ];
    let line_of = |ms: f64, timer, wall: f64, scene: &Scene| {
        let tuning = scene.pipeline_tuning();
        StageLine {
            graph: name.to_string(),
            dims,
            ms: round3(ms),
            timer,
            wall_ms: round3(wall),
            triangles,
            adapter: ctx.adapter_name(),
            gpu_memory_mb: mib(scene.memory_bytes()),
            gpu_bytes_per_voxel: round3(scene.rock_bytes() as f64 / voxels(dims)),
            ray_lanes: scene.ray_lanes(),
            march: tuning.march.name(),
            surface_with_lattice: tuning.surface_with_lattice,
            fill_in_lighting: tuning.fill_in_lighting,
            mesher_triangles: tuning.mesher_triangles,
            interpolate_quads: tuning.interpolate_quads,
            mesher_beside_march: tuning.mesher_beside_march,
            params_binding: scene.params_binding_name(),
        }
    };
    for (line, work, pick) in &stages {
        let (ms, timer, wall) = time_work(ctx, &scene, work, *pick, opts.runs);
        sink.line(&line(line_of(ms, timer, wall, &scene)));
    }
    if ctx.is_software() {
        // What the editor's preview of this volume rebuilds on this adapter.
        let cfg = software_preview_config(SceneConfig::new(dims));
        let preview = scene.sibling(ctx, cfg, &params)?;
        let (ms, timer, wall) = time_work(ctx, &preview, &full, |t| t.total_ms, opts.runs);
        sink.line(&Line::PreviewRebuild(line_of(ms, timer, wall, &preview)));
    }
    Ok((scene, triangles))
}

/// Samples of a volume.
fn voxels(dims: [u32; 3]) -> f64 {
    dims.iter().map(|d| f64::from(*d)).product()
}

/// Least time `work` is submitted over and over to warm up before it is timed (and at least
/// three times). A card's driver lowers its clock while the card is idle or lightly loaded (an
/// H200 went down to 345 of 1980 MHz during a two-second shader compile) and raises it again
/// within about 0.25 s of full load: timed before that, the first stage measured after a long
/// compile took four times as long.
const WARM_UP: std::time::Duration = std::time::Duration::from_millis(500);

/// `work` submitted to warm up ([`WARM_UP`]), then `runs` times (at least once), each waited
/// for: the median of `pick` of the GPU timestamps where the scene has them (else of the wall
/// time), how it was timed, and the median wall time.
fn time_work(
    ctx: &GpuContext,
    scene: &Scene,
    work: &Work,
    pick: Pick,
    runs: usize,
) -> (f64, Timer, f64) {
    let warming = Instant::now();
    for i in 0.. {
        if i >= 3 && warming.elapsed() >= WARM_UP {
            break;
        }
        scene.submit(ctx, work, false);
        ctx.wait();
    }
    let timed = scene.has_timestamps();
    let (mut gpu_ms, mut wall_ms) = (Vec::new(), Vec::new());
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        let times = scene.submit(ctx, work, timed);
        ctx.wait();
        wall_ms.push(t.elapsed().as_secs_f64() * 1e3);
        gpu_ms.extend(times.as_ref().map(pick));
    }
    gpu_or_wall(gpu_ms, wall_ms)
}

/// Makes a stage's line from its measurement.
type Wrap = fn(StageLine) -> Line;
/// Picks a stage's GPU time out of the scene's timestamps.
type Pick = fn(&StageTimes) -> f64;

/// Runs the GPU bench: for each graph and dims, the rock's stage lines ([`rock_stages`]) and
/// `render`, then `water` (twice), `frame_with_water` and `swarm` (at the graph's
/// count and at 10 k).
pub fn gpu(
    ctx: &GpuContext,
    lib: &Library,
    opts: &Options,
    sink: &mut dyn Sink,
) -> Result<(), BenchError> {
    let paths = if opts.graphs.is_empty() {
        vec![crate::preset_arg(crate::editor::DEFAULT_PRESET)]
    } else {
        opts.graphs.clone()
    };
    let dims_list = if opts.dims.is_empty() {
        vec![crate::graph::DEFAULT_DIMS]
    } else {
        opts.dims.clone()
    };
    let adapter = ctx.adapter_name();
    for path in &paths {
        let mut g = crate::load_graph(path)?;
        for &dims in &dims_list {
            g.settings.dims = dims;
            let name = path.display().to_string();
            let (scene, triangles) = rock_stages(ctx, lib, &g, &name, opts, sink)?;
            if opts.rock {
                continue;
            }
            let target = RenderTarget::new(ctx, opts.size)?;
            let camera = scene.framing_camera();
            let (ms, fps) = time_frames(ctx, opts.runs, |enc| {
                scene.render(ctx, enc, &target, &camera);
            });
            sink.line(&Line::Render(RenderLine {
                graph: name.clone(),
                dims,
                size: opts.size,
                quality: quality_name(opts.quality),
                ms: round3(ms),
                fps: round3(fps),
                timer: Timer::Wall,
                triangles,
                adapter: adapter.clone(),
                gpu_memory_mb: mib(scene.memory_bytes()),
            }));
            let case = Case {
                ctx,
                lib,
                scene: &scene,
                graph: &g,
                name,
                dims,
                opts,
            };
            super::water::water(&case, &target, &camera, sink)?;
            super::swarm::swarm(&case, &target, &camera, sink)?;
        }
    }
    Ok(())
}
