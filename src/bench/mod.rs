//! Every measurement `cascades bench` prints: the GPU stages of a graph's scene (density,
//! lighting, mesh, rebuild, render), the water and the dragonfly swarm ([`gpu`]), graph
//! compilation ([`compile`]) and whole editor frames ([`editor`], through the editor's own API).
//! Each measurement is a [`Line`], a `Serialize` struct written as one JSON object; the fields
//! are the ones the README documents, so scripts can compare runs.

mod compile;
mod editor;
mod load;
mod stages;
mod swarm;
mod thumbnails;
mod water;

pub use compile::{compile, graphs};
pub use editor::editor_frames;
pub use load::load;
pub use stages::{gpu, rock_stages};
pub use thumbnails::thumbnails;

use crate::gpu::{GpuContext, Quality};
use crate::Library;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// A bench could not run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// A graph file did not load.
    #[error(transparent)]
    Load(#[from] crate::graph::LoadError),
    /// A graph argument (file or `@preset`) did not load.
    #[error(transparent)]
    Source(#[from] crate::GraphSourceError),
    /// A graph did not compile.
    #[error(transparent)]
    Compile(#[from] crate::compile::CompileError),
    /// The GPU refused or failed a stage.
    #[error(transparent)]
    Gpu(#[from] crate::gpu::GpuError),
    /// The graphs folder could not be listed.
    #[error("reading {path}: {cause}")]
    Io {
        /// The folder.
        path: String,
        /// The cause.
        cause: std::io::Error,
    },
    /// No headless device for the editor.
    #[error("{0}")]
    Editor(String),
}

/// Where a bench's results go, as they are measured.
pub trait Sink {
    /// The adapter the measurements run on, once it is known.
    fn adapter(&mut self, name: &str);
    /// One measurement.
    fn line(&mut self, line: &Line);
    /// Something worth knowing about the graph measured (a waterfall that makes no water).
    fn warning(&mut self, note: &str);
}

/// Collects the lines (warnings and the adapter are dropped): for tests and scripts.
impl Sink for Vec<Line> {
    fn adapter(&mut self, _name: &str) {}
    fn line(&mut self, line: &Line) {
        self.push(line.clone());
    }
    fn warning(&mut self, _note: &str) {}
}

/// One measurement; `stage` names it in the JSON object.
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "stage", rename_all = "snake_case")]
pub enum Line {
    /// The density pass over the whole volume.
    Density(StageLine),
    /// The lighting (normals + occlusion) pass.
    Lighting(StageLine),
    /// Marching cubes over every chunk.
    Mesh(StageLine),
    /// All three.
    Rebuild(StageLine),
    /// All three in the config the editor's preview uses on a software adapter.
    PreviewRebuild(StageLine),
    /// A frame of sky and rock.
    Render(RenderLine),
    /// A water step.
    Water(WaterLine),
    /// A water step plus sky, rock and water.
    FrameWithWater(FrameLine),
    /// A swarm step.
    Swarm(SwarmLine),
    /// Compiling a graph.
    Compile(CompileLine),
    /// Editor frames without a window.
    EditorFrame(EditorFrameLine),
    /// Loading and validating a graph file.
    Load(LoadLine),
    /// The node thumbnails' probe stage.
    Thumbnails(ThumbnailsLine),
}

/// How a time was taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Timer {
    /// GPU timestamp queries.
    Gpu,
    /// Wall-clock time from submit to the GPU's idle (software adapters always).
    Wall,
}

/// A density, lighting, mesh or rebuild measurement.
#[derive(Debug, Clone, Serialize)]
pub struct StageLine {
    /// The graph file.
    pub graph: String,
    /// Volume samples along X, Y, Z.
    pub dims: [u32; 3],
    /// Median milliseconds, by `timer`.
    pub ms: f64,
    /// How `ms` was taken.
    pub timer: Timer,
    /// Median wall-clock milliseconds.
    pub wall_ms: f64,
    /// Triangles of the mesh.
    pub triangles: u64,
    /// The adapter.
    pub adapter: String,
    /// GPU memory the scene holds.
    pub gpu_memory_mb: f64,
    /// The rock's own GPU memory (volumes and mesh buffers, [`crate::gpu::Scene::rock_bytes`])
    /// per volume sample.
    pub gpu_bytes_per_voxel: f64,
    /// Threads that marched one texel's occlusion rays ([`crate::gpu::StageTuning::ray_lanes`]).
    pub ray_lanes: u32,
    /// How the occlusion rays took their samples ([`crate::gpu::OcclusionMarch::name`]).
    pub march: &'static str,
    /// Whether the texels beside rock marched in the occlusion stage's dispatch
    /// ([`crate::gpu::StageTuning::surface_with_lattice`]).
    pub surface_with_lattice: bool,
    /// Whether the lighting pass filled in the lattice as it read it, with no fill pass
    /// ([`crate::gpu::StageTuning::fill_in_lighting`]).
    pub fill_in_lighting: bool,
    /// Whether a mesher thread wrote a triangle at a time
    /// ([`crate::gpu::StageTuning::mesher_triangles`]).
    pub mesher_triangles: bool,
    /// Whether a thread of the interpolating lighting pass lit four texels
    /// ([`crate::gpu::StageTuning::interpolate_quads`]).
    pub interpolate_quads: bool,
    /// Whether the mesher ran beside the occlusion march
    /// ([`crate::gpu::StageTuning::mesher_beside_march`]).
    pub mesher_beside_march: bool,
    /// How the graph's stages bound the parameter buffer, `uniform` or `storage`
    /// ([`crate::gpu::StageTuning::uniform_params`]).
    pub params_binding: &'static str,
}

/// A render measurement.
#[derive(Debug, Clone, Serialize)]
pub struct RenderLine {
    /// The graph file.
    pub graph: String,
    /// Volume samples along X, Y, Z.
    pub dims: [u32; 3],
    /// Image width and height in pixels.
    pub size: [u32; 2],
    /// Shading quality (`low`, `medium`, `high`).
    pub quality: &'static str,
    /// Median milliseconds of a frame submitted and waited for alone.
    pub ms: f64,
    /// Frames per second submitted back to back.
    pub fps: f64,
    /// Always wall time.
    pub timer: Timer,
    /// Triangles of the mesh.
    pub triangles: u64,
    /// The adapter.
    pub adapter: String,
    /// GPU memory the scene holds.
    pub gpu_memory_mb: f64,
}

/// A water step measurement.
#[derive(Debug, Clone, Serialize)]
pub struct WaterLine {
    /// The graph file.
    pub graph: String,
    /// Volume samples along X, Y, Z.
    pub dims: [u32; 3],
    /// Particles alive during the step.
    pub particles: u32,
    /// Median milliseconds, by `timer`.
    pub ms: f64,
    /// How `ms` was taken.
    pub timer: Timer,
    /// Median wall-clock milliseconds.
    pub wall_ms: f64,
    /// The adapter.
    pub adapter: String,
    /// GPU memory the water stage holds.
    pub gpu_memory_mb: f64,
}

/// A whole frame with water.
#[derive(Debug, Clone, Serialize)]
pub struct FrameLine {
    /// The graph file.
    pub graph: String,
    /// Volume samples along X, Y, Z.
    pub dims: [u32; 3],
    /// Image width and height in pixels.
    pub size: [u32; 2],
    /// Shading quality (`low`, `medium`, `high`).
    pub quality: &'static str,
    /// Particles alive after the frames.
    pub particles: u32,
    /// Median milliseconds of a frame submitted and waited for alone.
    pub ms: f64,
    /// Frames per second submitted back to back.
    pub fps: f64,
    /// Always wall time.
    pub timer: Timer,
    /// The adapter.
    pub adapter: String,
}

/// A swarm step measurement.
#[derive(Debug, Clone, Serialize)]
pub struct SwarmLine {
    /// Dragonflies flying.
    pub dragonflies: u32,
    /// Median milliseconds of the behaviour pass, by `timer`.
    pub ms: f64,
    /// Median milliseconds of the LOD pass (GPU timestamps only, else null).
    pub lod_ms: Option<f64>,
    /// How `ms` was taken.
    pub timer: Timer,
    /// Median wall-clock milliseconds of a step.
    pub wall_ms: f64,
    /// Median wall-clock milliseconds of a picture of the rock with the flies (the render
    /// stage's size and quality, the framing camera), submitted and waited for alone.
    pub frame_ms: f64,
    /// The same picture without the flies: `frame_ms` less this is what drawing them costs.
    pub rock_frame_ms: f64,
    /// The graph file.
    pub graph: String,
    /// Volume samples along X, Y, Z.
    pub dims: [u32; 3],
    /// The adapter.
    pub adapter: String,
}

/// A graph file loaded (text to `Graph`, every check of the format) and validated.
#[derive(Debug, Clone, Serialize)]
pub struct LoadLine {
    /// `generated-chain-N`.
    pub graph: String,
    /// Nodes in the graph.
    pub nodes: usize,
    /// Size of its text.
    pub bytes: usize,
    /// Median milliseconds to parse the text.
    pub parse_ms: f64,
    /// Median milliseconds to validate the graph.
    pub validate_ms: f64,
}

/// A compile measurement.
#[derive(Debug, Clone, Serialize)]
pub struct CompileLine {
    /// The graph file, or `generated-200`.
    pub graph: String,
    /// Nodes in the graph.
    pub nodes: usize,
    /// Nodes that reached the generated WGSL.
    pub emitted: usize,
    /// Median milliseconds of validate + codegen + naga.
    pub ms: f64,
}

/// A node thumbnails measurement: the probe stage of every node that can show one.
#[derive(Debug, Clone, Serialize)]
pub struct ThumbnailsLine {
    /// The graph file, or `generated-200`.
    pub graph: String,
    /// Nodes in the graph.
    pub nodes: usize,
    /// Nodes probed (those with a thumbnail).
    pub probes: usize,
    /// Wall milliseconds to build the stage (codegen, naga, the pipeline and its first
    /// dispatch, where a software adapter compiles it).
    pub build_ms: f64,
    /// Median wall milliseconds of the whole grid, waited for.
    pub grid_ms: f64,
    /// Median wall milliseconds of one row of the grid, waited for (the least a software
    /// adapter's frame runs).
    pub row_ms: f64,
    /// The adapter.
    pub adapter: String,
}

/// Editor frames, see [`crate::editor::FrameTimes`].
#[derive(Debug, Clone, Serialize)]
pub struct EditorFrameLine {
    /// The graph file, or `generated-200`.
    pub graph: String,
    /// Nodes in the graph.
    pub nodes: usize,
    /// The preview's volume dims (null without a scene).
    pub preview_dims: Option<[u32; 3]>,
    /// Triangles in the preview.
    pub triangles: u64,
    /// Whether every node showed its thumbnail (the frames then also wait for the
    /// thumbnails: an edit counts until they show it too).
    pub thumbnails: bool,
    /// With thumbnails: the longest wall time their work took in one frame (their share of
    /// the slowest frame; on a software adapter the grid runs within a budget a frame).
    pub thumbnails_longest_ms: Option<f64>,
    /// The frame times, each rounded to the microsecond.
    #[serde(flatten)]
    pub frames: crate::editor::FrameTimes,
}

/// What `cascades bench` measures.
#[derive(Debug, Clone)]
pub struct Options {
    /// Graph files (empty: `graphs/cascades.ron` for the GPU bench, every graph in `graphs/`
    /// for the compile and editor benches).
    pub graphs: Vec<PathBuf>,
    /// Volume dims, each in turn (empty: [`crate::graph::DEFAULT_DIMS`]); the editor bench
    /// takes the first as its preview volume.
    pub dims: Vec<[u32; 3]>,
    /// Image size of the render and frame lines, in pixels.
    pub size: [u32; 2],
    /// Timed repetitions per measurement (after warm-up).
    pub runs: usize,
    /// Shading quality of the render and frame lines.
    pub quality: Quality,
    /// Measure graph compilation instead of the GPU stages.
    pub compile: bool,
    /// Measure editor frames instead of the GPU stages.
    pub editor: bool,
    /// Measure graph loading (generated chains up to 200k nodes) instead of the GPU stages.
    pub load: bool,
    /// Measure the node thumbnails' probe stage instead of the GPU stages.
    pub thumbnails: bool,
    /// Only the rock's stage lines of the GPU bench ([`rock_stages`]): no render, water or
    /// swarm lines.
    pub rock: bool,
    /// Threads that march one texel's occlusion rays in the stage lines
    /// ([`crate::gpu::StageTuning::ray_lanes`]; `None`: the adapter's).
    pub ray_lanes: Option<u32>,
    /// How occlusion rays take their samples in the stage lines
    /// ([`crate::gpu::StageTuning::march`]; `None`: the adapter's and the volume's).
    pub march: Option<crate::gpu::OcclusionMarch>,
    /// Where the texels beside rock march in the stage lines
    /// ([`crate::gpu::StageTuning::surface_with_lattice`]; `None`: the adapter's).
    pub surface_with_lattice: Option<bool>,
    /// Whether the graph's stages read the params as a uniform where they fit, in the stage
    /// lines ([`crate::gpu::StageTuning::uniform_params`]; `None`: the adapter's).
    pub uniform_params: Option<bool>,
    /// Whether the lighting pass fills in the lattice as it reads it, in the stage lines
    /// ([`crate::gpu::StageTuning::fill_in_lighting`]; `None`: the adapter's).
    pub fill_in_lighting: Option<bool>,
    /// Whether a mesher thread writes a triangle at a time, in the stage lines
    /// ([`crate::gpu::StageTuning::mesher_triangles`]; `None`: the adapter's).
    pub mesher_triangles: Option<bool>,
    /// Whether a thread of the interpolating lighting pass lights four texels, in the stage
    /// lines ([`crate::gpu::StageTuning::interpolate_quads`]; `None`: the adapter's).
    pub interpolate_quads: Option<bool>,
    /// Whether the mesher runs beside the occlusion march, in the stage lines
    /// ([`crate::gpu::StageTuning::mesher_beside_march`]; `None`: the adapter's).
    pub mesher_beside_march: Option<bool>,
}

/// Runs what `opts` asks for: the editor and/or compile benches (editor lines first) over
/// [`graphs`], or else the GPU bench on a headless device.
pub fn run(lib: &Library, opts: &Options, sink: &mut dyn Sink) -> Result<(), BenchError> {
    if opts.load {
        load(opts.runs, sink)?;
        if !(opts.compile || opts.editor) {
            return Ok(());
        }
    }
    if opts.thumbnails {
        let ctx = GpuContext::headless()?;
        sink.adapter(&ctx.adapter_name());
        thumbnails(&ctx, lib, &graphs(lib, &opts.graphs)?, opts.runs, sink)?;
        if !(opts.compile || opts.editor) {
            return Ok(());
        }
    }
    if opts.compile || opts.editor {
        let graphs = graphs(lib, &opts.graphs)?;
        if opts.editor {
            editor_frames(lib, &graphs, opts.dims.first().copied(), opts.runs, sink)?;
        }
        if opts.compile {
            compile(lib, &graphs, opts.runs, sink)?;
        }
        return Ok(());
    }
    let ctx = GpuContext::headless()?;
    sink.adapter(&ctx.adapter_name());
    gpu(&ctx, lib, opts, sink)
}

/// The name `--quality` takes for a quality.
pub fn quality_name(q: Quality) -> &'static str {
    match q {
        Quality::Low => "low",
        Quality::Medium => "medium",
        Quality::High => "high",
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

fn mib(bytes: u64) -> f64 {
    round3(bytes as f64 / 1_048_576.0)
}

/// Median of the GPU times where there are any, else of the wall times: (ms, timer, wall ms).
fn gpu_or_wall(gpu_ms: Vec<f64>, wall_ms: Vec<f64>) -> (f64, Timer, f64) {
    let wall = median(wall_ms);
    if gpu_ms.is_empty() {
        (wall, Timer::Wall, wall)
    } else {
        (median(gpu_ms), Timer::Gpu, wall)
    }
}

/// Times the frames `encode` records: the median ms of a frame submitted and waited for alone
/// (after two warm-up frames), and the frames per second of `runs` frames submitted back to
/// back (as a window presents them, the GPU never waiting for the CPU).
fn time_frames(
    ctx: &GpuContext,
    runs: usize,
    mut encode: impl FnMut(&mut wgpu::CommandEncoder),
) -> (f64, f64) {
    let mut frame = || {
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        encode(&mut enc);
        ctx.queue.submit([enc.finish()]);
    };
    let runs = runs.max(1);
    let mut wall_ms = Vec::new();
    for i in 0..runs + 2 {
        let t = Instant::now();
        frame();
        ctx.wait();
        if i >= 2 {
            wall_ms.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    let t = Instant::now();
    for _ in 0..runs {
        frame();
    }
    ctx.wait();
    (median(wall_ms), runs as f64 / t.elapsed().as_secs_f64())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_carry_their_stage_first() {
        let line = Line::FrameWithWater(FrameLine {
            graph: "g.ron".into(),
            dims: [2, 3, 4],
            size: [8, 6],
            quality: quality_name(Quality::Medium),
            particles: 5,
            ms: 1.5,
            fps: 600.0,
            timer: Timer::Wall,
            adapter: "a".into(),
        });
        let text = serde_json::to_string(&line).unwrap();
        assert!(
            text.starts_with(r#"{"stage":"frame_with_water","graph":"g.ron","dims":[2,3,4]"#),
            "{text}"
        );
        assert!(text.contains(r#""quality":"medium""#) && text.contains(r#""timer":"wall""#));
        let swarm = serde_json::to_value(Line::Swarm(SwarmLine {
            dragonflies: 1,
            ms: 1.0,
            lod_ms: None,
            timer: Timer::Wall,
            wall_ms: 1.0,
            frame_ms: 3.0,
            rock_frame_ms: 2.0,
            graph: String::new(),
            dims: [2; 3],
            adapter: String::new(),
        }))
        .unwrap();
        assert!(swarm["lod_ms"].is_null() && swarm["stage"] == "swarm");
        assert!(swarm["frame_ms"] == 3.0 && swarm["rock_frame_ms"] == 2.0);
    }

    #[test]
    fn median_takes_the_middle() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(Vec::new()), 0.0);
        assert_eq!(round3(1.23456), 1.235);
    }
}
