//! The `cascades` command line.

use anyhow::{Context, Result};
use cascades::compile::{self, export::Target, shaders::ShaderLibrary};
use cascades::gpu::swarm::Swarm;
use cascades::gpu::water::{self, Water, WaterConfig, DEFAULT_DT};
use cascades::gpu::{GpuContext, Layer, Quality, RenderTarget, Scene, SceneConfig, Work};
use cascades::graph::{self, Graph};
use cascades::nodes::NodeRegistry;
use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Cascades Studio: author procedural GPU rock and waterfalls as node graphs.
#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    /// What to do; without one, the editor opens on the default graph.
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Open the editor window (the default command).
    Edit {
        /// Graph file to open (default: graphs/cascades.ron).
        graph: Option<PathBuf>,
    },
    /// Load, validate, compile and naga-validate graphs; one summary line per graph.
    Check {
        /// Graph files (RON).
        #[arg(required = true)]
        graphs: Vec<PathBuf>,
    },
    /// List the node library (id, title, category, ports, params, doc).
    Nodes {
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Export a graph's shaders for other engines.
    Export {
        /// Graph file (RON).
        graph: PathBuf,
        /// Target language(s); `all` for every one.
        #[arg(long, value_delimiter = ',', default_value = "all")]
        target: Vec<TargetArg>,
        /// Output folder (created if missing).
        #[arg(long, short)]
        out: PathBuf,
    },
    /// Render a lit picture of a graph's rock, headless.
    Render {
        /// Graph file (RON).
        graph: PathBuf,
        /// Output PNG.
        #[arg(long, short)]
        out: PathBuf,
        /// Image size.
        #[arg(long, value_parser = parse_size, default_value = "1280x720")]
        size: [u32; 2],
        #[command(flatten)]
        volume: VolumeArgs,
        /// Shading quality.
        #[arg(long, value_enum, default_value_t = Quality::Medium)]
        quality: Quality,
        #[command(flatten)]
        water: WaterArgs,
    },
    /// Export the GPU mesh (with normals and occlusion), headless.
    Mesh {
        /// Graph file (RON).
        graph: PathBuf,
        /// Output .glb, .obj or .ply.
        #[arg(long, short)]
        out: PathBuf,
        #[command(flatten)]
        volume: VolumeArgs,
    },
    /// Export the density volume, headless.
    Volume {
        /// Graph file (RON).
        graph: PathBuf,
        /// Output .npy (NumPy, shape (x, y, z)) or .vti (ParaView).
        #[arg(long, short)]
        out: PathBuf,
        #[command(flatten)]
        volume: VolumeArgs,
    },
    /// Measure stages and print one JSON object per line.
    Bench(BenchArgs),
}

#[derive(Args, Clone)]
struct VolumeArgs {
    /// Volume samples along X,Y,Z (default: the graph's settings.dims).
    #[arg(long, value_parser = parse_dims)]
    dims: Option<[u32; 3]>,
    /// Mesh vertex capacity (default: 96 per texel of the volume's three faces, or as many as
    /// the adapter can bind).
    #[arg(long)]
    vertex_capacity: Option<u64>,
}

#[derive(Args, Clone)]
struct WaterArgs {
    /// Simulation steps of 1/60 s before the picture (water flows, rock gets wet, dragonflies
    /// fly, time moves).
    #[arg(long, default_value_t = 240)]
    frames: u32,
    /// Switch the water stage off (no particles, dry rock).
    #[arg(long)]
    no_water: bool,
    /// Leave the dragonfly swarm out.
    #[arg(long)]
    no_swarm: bool,
}

fn parse_dims(s: &str) -> Result<[u32; 3], String> {
    let parts: Vec<&str> = s.split([',', 'x']).collect();
    let nums: Result<Vec<u32>, _> = parts.iter().map(|p| p.trim().parse::<u32>()).collect();
    match nums {
        Ok(n) if n.len() == 3 => Ok([n[0], n[1], n[2]]),
        _ => Err(format!("expected X,Y,Z (three whole numbers), got '{s}'")),
    }
}

fn parse_size(s: &str) -> Result<[u32; 2], String> {
    let nums: Result<Vec<u32>, _> = s.split('x').map(|p| p.trim().parse::<u32>()).collect();
    match nums {
        Ok(n) if n.len() == 2 && n[0] > 0 && n[1] > 0 => Ok([n[0], n[1]]),
        _ => Err(format!("expected WIDTHxHEIGHT, got '{s}'")),
    }
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum TargetArg {
    All,
    Wgsl,
    Spirv,
    Glsl,
    Hlsl,
    Msl,
}

#[derive(Args)]
struct BenchArgs {
    /// Graph files (default: every graph in graphs/).
    graphs: Vec<PathBuf>,
    /// Benchmark graph compilation (validate + codegen + naga), including a generated
    /// 200-node graph.
    #[arg(long)]
    compile: bool,
    /// Benchmark editor frames at 1600x900 without a window (UI, tessellation and the preview's
    /// GPU work): idle, orbiting, a param change per frame, a recompile per frame; including a
    /// generated 200-node graph. `--dims` sets the preview volume (default: the draft volume on
    /// software adapters, else the graph's).
    #[arg(long)]
    editor: bool,
    /// Print JSON lines (the default and only format; accepted for scripts).
    #[arg(long)]
    json: bool,
    /// Volume dims to measure (repeat for several; default 96,256,96).
    #[arg(long = "dims", value_parser = parse_dims)]
    dims: Vec<[u32; 3]>,
    /// Image size of the render stage.
    #[arg(long, value_parser = parse_size, default_value = "1920x1080")]
    size: [u32; 2],
    /// Timed repetitions per measurement (after one warm-up).
    #[arg(long, default_value_t = 15)]
    runs: usize,
    /// Shading quality of the render and frame stages.
    #[arg(long, value_enum, default_value_t = Quality::Medium)]
    quality: Quality,
}

struct Library {
    reg: NodeRegistry,
    shaders: ShaderLibrary,
}

fn library() -> Result<Library> {
    let reg = cascades::load_registry().context("loading the node library")?;
    let shaders = cascades::load_shaders().context("loading shaders")?;
    Ok(Library { reg, shaders })
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command.unwrap_or(Command::Edit { graph: None }) {
        Command::Edit { graph } => cascades::editor::run(graph).map(|()| ExitCode::SUCCESS),
        Command::Check { graphs } => check(&graphs),
        Command::Nodes { json } => list_nodes(json),
        Command::Export { graph, target, out } => export(&graph, &target, &out),
        Command::Render {
            graph,
            out,
            size,
            volume,
            quality,
            water,
        } => render(&graph, &out, size, &volume, quality, &water),
        Command::Mesh { graph, out, volume } => mesh(&graph, &out, &volume),
        Command::Volume { graph, out, volume } => export_volume(&graph, &out, &volume),
        Command::Bench(args) => bench(&args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn check(paths: &[PathBuf]) -> Result<ExitCode> {
    let lib = library()?;
    let mut failed = 0;
    for path in paths {
        let result = graph::load(path)
            .map_err(anyhow::Error::from)
            .and_then(|g| {
                let c = compile::compile(&g, &lib.reg, &lib.shaders)?;
                Ok((g, c))
            });
        match result {
            Ok((g, c)) => {
                println!(
                    "ok    {}: \"{}\", {} nodes ({} emitted), {} param slots, {} bytes of WGSL, {} warning(s)",
                    path.display(),
                    g.name,
                    g.nodes.len(),
                    c.live.len(),
                    c.layout.slot_count,
                    c.library.len(),
                    c.warnings.len()
                );
                for w in &c.warnings {
                    println!("      {w}");
                }
            }
            Err(e) => {
                failed += 1;
                println!("FAIL  {}", path.display());
                for line in format!("{e:#}").lines() {
                    println!("      {line}");
                }
            }
        }
    }
    Ok(if failed > 0 {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    })
}

fn list_nodes(json: bool) -> Result<ExitCode> {
    let lib = library()?;
    if json {
        let defs: Vec<_> = lib.reg.iter().collect();
        println!("{}", serde_json::to_string_pretty(&defs)?);
        return Ok(ExitCode::SUCCESS);
    }
    for cat in lib.reg.categories() {
        println!("{cat}:");
        for d in lib.reg.iter().filter(|d| d.category == cat) {
            let ins: Vec<String> = d
                .inputs
                .iter()
                .map(|i| format!("{}: {}", i.name, i.ty))
                .collect();
            let outs: Vec<String> = d
                .outputs
                .iter()
                .map(|o| format!("{}: {}", o.name, o.ty))
                .collect();
            let params: Vec<String> = d
                .params
                .iter()
                .map(|p| format!("{} = {} [{}, {}]", p.name, p.default, p.min, p.max))
                .collect();
            println!(
                "  {:<18} {} ({}) -> ({})",
                d.id,
                d.title,
                ins.join(", "),
                outs.join(", ")
            );
            if !params.is_empty() {
                println!("  {:<18} params: {}", "", params.join(", "));
            }
            println!("  {:<18} {}", "", d.doc);
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn export(path: &Path, targets: &[TargetArg], out: &Path) -> Result<ExitCode> {
    let lib = library()?;
    let g = graph::load(path)?;
    let compiled = compile::compile(&g, &lib.reg, &lib.shaders)?;
    let mut chosen: Vec<Target> = if targets.contains(&TargetArg::All) {
        Target::ALL.to_vec()
    } else {
        targets
            .iter()
            .map(|t| match t {
                TargetArg::Wgsl => Target::Wgsl,
                TargetArg::Spirv => Target::Spirv,
                TargetArg::Glsl => Target::Glsl,
                TargetArg::Hlsl => Target::Hlsl,
                TargetArg::Msl | TargetArg::All => Target::Msl,
            })
            .collect()
    };
    chosen.sort();
    chosen.dedup();
    let stem = path
        .file_stem()
        .map_or("graph".into(), |s| s.to_string_lossy().into_owned());
    // Everything is generated and validated before the first file is written.
    let files = compile::export::export(
        &compiled,
        &lib.shaders,
        &chosen,
        &stem,
        &path.display().to_string(),
    )?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    for f in &files {
        let dest = out.join(&f.name);
        cascades::write_atomic(&dest, &f.bytes)
            .with_context(|| format!("writing {}", dest.display()))?;
        println!("wrote {}", dest.display());
    }
    Ok(ExitCode::SUCCESS)
}

fn median_ms(runs: usize, mut f: impl FnMut() -> Result<()>) -> Result<f64> {
    f()?; // warm-up
    let mut times = Vec::with_capacity(runs);
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        f()?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    Ok(times[times.len() / 2])
}

fn graph_paths(given: &[PathBuf]) -> Result<Vec<PathBuf>> {
    if !given.is_empty() {
        return Ok(given.to_vec());
    }
    let dir = cascades::data_dir().join("graphs");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    paths.sort();
    Ok(paths)
}

/// A graph loaded, compiled, and its scene on the GPU.
struct Opened {
    graph: Graph,
    ctx: GpuContext,
    scene: Scene,
    generator: String,
}

fn gpu() -> Result<GpuContext> {
    let ctx = GpuContext::headless()?;
    eprintln!("adapter: {}", ctx.adapter_name());
    Ok(ctx)
}

fn open(lib: &Library, path: &Path, args: &VolumeArgs) -> Result<Opened> {
    let mut graph = graph::load(path)?;
    if let Some(d) = args.dims {
        graph.settings.dims = d;
    }
    let compiled = compile::compile(&graph, &lib.reg, &lib.shaders)?;
    let ctx = gpu()?;
    let mut cfg = SceneConfig::new(graph.settings.dims);
    cfg.vertex_capacity = args.vertex_capacity;
    let params = compiled.layout.fill(&graph, &lib.reg, 0.0);
    let scene = Scene::new(&ctx, &compiled, &lib.shaders, cfg, &params)?;
    let generator = compile::export::header(&compiled, &path.display().to_string());
    Ok(Opened {
        graph,
        ctx,
        scene,
        generator,
    })
}

fn report_mesh(o: &Opened) -> Result<cascades::gpu::MeshStats> {
    let stats = o.scene.mesh_stats(&o.ctx)?;
    if stats.overflowed_chunks > 0 {
        eprintln!(
            "warning: the mesh needed {} vertices but {} chunk(s) overflowed the capacity of {}; {} drawn (raise --vertex-capacity)",
            stats.needed, stats.overflowed_chunks, stats.capacity, stats.vertices
        );
    }
    Ok(stats)
}

/// The water stage of an opened graph with its waterfalls, warnings printed.
fn start_water(lib: &Library, o: &Opened, cfg: WaterConfig) -> Result<Water> {
    let mut w = Water::new(&o.ctx, &o.scene, &lib.shaders, cfg)?;
    for note in w.set_waterfalls(&o.ctx, &o.scene, &o.graph.waterfalls) {
        eprintln!("warning: {note}");
    }
    if !w.waterfalls().is_empty() {
        let vol = o.scene.read_density(&o.ctx)?;
        for (i, f) in w.waterfalls().iter().enumerate() {
            if cascades::volume::inside_rock(&vol, f.position.into()) {
                eprintln!(
                    "warning: waterfall {i} at {:?} is inside rock: it makes no water until the rock moves away",
                    f.position
                );
            }
        }
    }
    Ok(w)
}

fn render(
    path: &Path,
    out: &Path,
    size: [u32; 2],
    args: &VolumeArgs,
    quality: Quality,
    water_args: &WaterArgs,
) -> Result<ExitCode> {
    cascades::export::check_png(out)?;
    let lib = library()?;
    let mut o = open(&lib, path, args)?;
    o.scene.quality = quality;
    let target = RenderTarget::new(&o.ctx, size)?;
    let camera = o.scene.framing_camera();
    let mut water = None;
    if !water_args.no_water {
        let mut w = start_water(&lib, &o, WaterConfig::default())?;
        for _ in 0..water_args.frames {
            w.step(&o.ctx, &o.scene, DEFAULT_DT, false);
        }
        o.scene.time_s = w.time_s();
        water = Some(w);
    }
    if water_args.no_water {
        o.scene.time_s = water_args.frames as f32 * DEFAULT_DT;
    }
    let settings = o.graph.swarm_or_default();
    let swarm = if water_args.no_swarm || settings.count == 0 {
        None
    } else {
        let mut swarm = Swarm::new(&o.ctx, &lib.shaders, &o.scene, &settings)?;
        swarm.run(&o.ctx, &o.scene, water_args.frames, SWARM_DT_S);
        Some(swarm)
    };
    let mut layers: Vec<&dyn Layer> = water.iter().map(|w| w as &dyn Layer).collect();
    layers.extend(swarm.iter().map(|s| s as &dyn Layer));
    let img = target.render_image_layers(&o.ctx, &o.scene, &camera, &layers)?;
    let stats = report_mesh(&o)?;
    cascades::export::write_png(out, &img)?;
    let flies = swarm.as_ref().map_or(0, Swarm::count);
    let particles = match &water {
        Some(w) => w.stats(&o.ctx)?.particles,
        None => 0,
    };
    println!(
        "wrote {} ({}x{}, {} triangles, {particles} water particles, {flies} dragonflies, graph \"{}\")",
        out.display(),
        size[0],
        size[1],
        stats.triangles(),
        o.graph.name
    );
    Ok(ExitCode::SUCCESS)
}

fn mesh(path: &Path, out: &Path, args: &VolumeArgs) -> Result<ExitCode> {
    cascades::export::MeshFormat::from_path(out)?;
    let lib = library()?;
    let o = open(&lib, path, args)?;
    report_mesh(&o)?;
    let soup = o.scene.read_mesh(&o.ctx)?;
    let mesh = cascades::export::IndexedMesh::weld(&soup);
    cascades::export::write_mesh(out, &mesh, &o.generator)?;
    println!(
        "wrote {} ({} triangles, {} vertices)",
        out.display(),
        mesh.triangles(),
        mesh.vertices.len()
    );
    Ok(ExitCode::SUCCESS)
}

fn export_volume(path: &Path, out: &Path, args: &VolumeArgs) -> Result<ExitCode> {
    cascades::export::VolumeFormat::from_path(out)?;
    let lib = library()?;
    let o = open(&lib, path, args)?;
    let vol = o.scene.read_density(&o.ctx)?;
    cascades::export::write_volume(out, &vol, &o.generator)?;
    let [x, y, z] = vol.dims;
    println!("wrote {} ({x}x{y}x{z} float32 density)", out.display());
    Ok(ExitCode::SUCCESS)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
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

fn quality_name(q: Quality) -> String {
    use clap::ValueEnum;
    q.to_possible_value()
        .map(|v| v.get_name().to_owned())
        .unwrap_or_default()
}

fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

fn bench(args: &BenchArgs) -> Result<ExitCode> {
    let lib = library()?;
    if args.compile || args.editor {
        return bench_compile(args, &lib);
    }
    let paths = if args.graphs.is_empty() {
        vec![cascades::data_dir().join("graphs/cascades.ron")]
    } else {
        args.graphs.clone()
    };
    let dims_list = if args.dims.is_empty() {
        vec![graph::DEFAULT_DIMS]
    } else {
        args.dims.clone()
    };
    let ctx = gpu()?;
    let adapter = ctx.adapter_name();
    for path in &paths {
        let mut g = graph::load(path)?;
        for dims in &dims_list {
            g.settings.dims = *dims;
            let compiled = compile::compile(&g, &lib.reg, &lib.shaders)?;
            let params = compiled.layout.fill(&g, &lib.reg, 0.0);
            let mut scene = Scene::new(
                &ctx,
                &compiled,
                &lib.shaders,
                SceneConfig::new(*dims),
                &params,
            )?;
            scene.quality = args.quality;
            let stats = scene.mesh_stats(&ctx)?;
            let full = scene.full_work();
            let stages: [(&str, Work); 4] = [
                (
                    "density",
                    Work {
                        density: full.density.clone(),
                        ..Default::default()
                    },
                ),
                (
                    "lighting",
                    Work {
                        lighting: full.lighting.clone(),
                        ..Default::default()
                    },
                ),
                (
                    "mesh",
                    Work {
                        chunks: full.chunks.clone(),
                        ..Default::default()
                    },
                ),
                ("rebuild", full.clone()),
            ];
            let timed = scene.has_timestamps();
            for (name, work) in &stages {
                for _ in 0..3 {
                    scene.submit(&ctx, work, false);
                }
                ctx.wait();
                let (mut gpu_ms, mut wall_ms) = (Vec::new(), Vec::new());
                for _ in 0..args.runs.max(1) {
                    let t = Instant::now();
                    let times = scene.submit(&ctx, work, timed);
                    ctx.wait();
                    wall_ms.push(t.elapsed().as_secs_f64() * 1e3);
                    if let Some(t) = times {
                        gpu_ms.push(match *name {
                            "density" => t.density_ms,
                            "lighting" => t.lighting_ms,
                            "mesh" => t.mesh_ms,
                            _ => t.total_ms,
                        });
                    }
                }
                let wall = median(wall_ms);
                let (ms, timer) = if gpu_ms.is_empty() {
                    (wall, "wall")
                } else {
                    (median(gpu_ms), "gpu")
                };
                println!(
                    "{}",
                    serde_json::json!({"stage": name, "graph": path.display().to_string(), "dims": dims,
                        "ms": round3(ms), "timer": timer, "wall_ms": round3(wall),
                        "triangles": stats.triangles(), "adapter": adapter,
                        "gpu_memory_mb": round3(scene.memory_bytes() as f64 / 1048576.0)})
                );
            }
            let target = RenderTarget::new(&ctx, args.size)?;
            let camera = scene.framing_camera();
            let (ms, fps) = time_frames(&ctx, args.runs, |enc| {
                scene.render(
                    &ctx,
                    enc,
                    &target.color_view,
                    &target.depth_view,
                    target.size,
                    &camera,
                );
            });
            println!(
                "{}",
                serde_json::json!({"stage": "render", "graph": path.display().to_string(), "dims": dims,
                    "size": args.size, "quality": quality_name(args.quality), "ms": round3(ms),
                    "fps": round3(fps), "timer": "wall", "triangles": stats.triangles(),
                    "adapter": adapter,
                    "gpu_memory_mb": round3(scene.memory_bytes() as f64 / 1048576.0)})
            );
            bench_water(args, &lib, &ctx, &scene, &g, path, dims, &target, &camera)?;
            bench_swarm(args, &lib, &ctx, &scene, &g.swarm_or_default(), path, dims)?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Median of the GPU step times where there are any, else of the wall times.
fn step_ms(gpu_ms: Vec<f64>, wall_ms: Vec<f64>) -> (f64, &'static str, f64) {
    let wall = median(wall_ms);
    if gpu_ms.is_empty() {
        (wall, "wall", wall)
    } else {
        (median(gpu_ms), "gpu", wall)
    }
}

/// Water lines: a step of the graph's waterfalls after 300 steps of flow, a step of 1 M
/// particles, and a whole frame (step + render with water) at the bench size.
#[allow(clippy::too_many_arguments)]
fn bench_water(
    args: &BenchArgs,
    lib: &Library,
    ctx: &GpuContext,
    scene: &Scene,
    g: &Graph,
    path: &Path,
    dims: &[u32; 3],
    target: &RenderTarget,
    camera: &cascades::gpu::Camera,
) -> Result<()> {
    let adapter = ctx.adapter_name();
    let mut w = Water::new(ctx, scene, &lib.shaders, WaterConfig::default())?;
    for note in w.set_waterfalls(ctx, scene, &g.waterfalls) {
        eprintln!("warning: {note}");
    }
    for _ in 0..300 {
        w.step(ctx, scene, DEFAULT_DT, false);
    }
    ctx.wait();
    let timed = w.has_timestamps();
    let runs = args.runs.max(1);
    let (mut gpu_ms, mut wall_ms) = (Vec::new(), Vec::new());
    for _ in 0..runs {
        let t = Instant::now();
        let ms = w.step(ctx, scene, DEFAULT_DT, timed);
        ctx.wait();
        wall_ms.push(t.elapsed().as_secs_f64() * 1e3);
        gpu_ms.extend(ms);
    }
    let particles = w.stats(ctx)?.particles;
    let (ms, timer, wall) = step_ms(gpu_ms, wall_ms);
    println!(
        "{}",
        serde_json::json!({"stage": "water", "graph": path.display().to_string(), "dims": dims,
            "particles": particles, "ms": round3(ms), "timer": timer, "wall_ms": round3(wall),
            "adapter": adapter, "gpu_memory_mb": round3(w.memory_bytes() as f64 / 1048576.0)})
    );
    // A whole frame: one step, then sky, rock and water at the bench size.
    let (ms, fps) = time_frames(ctx, args.runs, |enc| {
        w.encode_step(ctx, scene, enc, DEFAULT_DT, false);
        let layers: [&dyn Layer; 1] = [&w];
        scene.render_layers(
            ctx,
            enc,
            &target.color_view,
            &target.depth_view,
            target.size,
            camera,
            &layers,
        );
    });
    println!(
        "{}",
        serde_json::json!({"stage": "frame_with_water", "graph": path.display().to_string(),
            "dims": dims, "size": args.size, "quality": quality_name(args.quality),
            "particles": w.stats(ctx)?.particles, "ms": round3(ms), "fps": round3(fps),
            "timer": "wall", "adapter": adapter})
    );
    drop(w);
    // 1 M falling particles spread through the volume, reloaded before each timed step.
    let million = 1_000_000u32;
    let mut big = Water::new(
        ctx,
        scene,
        &lib.shaders,
        WaterConfig {
            capacity: water::MAX_CAPACITY,
            ..Default::default()
        },
    )?;
    let (lo, hi) = scene.bounds();
    let mut rng = graph::generate::SplitMix(0x000b_e4c4);
    let load: Vec<water::Particle> = (0..million)
        .map(|id| water::Particle {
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
        let ms = big.step(ctx, scene, DEFAULT_DT, timed);
        ctx.wait();
        if i > 0 {
            wall_ms.push(t.elapsed().as_secs_f64() * 1e3);
            gpu_ms.extend(ms);
        }
    }
    let (ms, timer, wall) = step_ms(gpu_ms, wall_ms);
    println!(
        "{}",
        serde_json::json!({"stage": "water", "graph": path.display().to_string(), "dims": dims,
            "particles": million, "ms": round3(ms), "timer": timer, "wall_ms": round3(wall),
            "adapter": adapter, "gpu_memory_mb": round3(big.memory_bytes() as f64 / 1048576.0)})
    );
    Ok(())
}

fn bench_compile(args: &BenchArgs, lib: &Library) -> Result<ExitCode> {
    let mut graphs: Vec<(String, Graph)> = Vec::new();
    for path in graph_paths(&args.graphs)? {
        graphs.push((path.display().to_string(), graph::load(&path)?));
    }
    graphs.push((
        "generated-200".into(),
        graph::generate::random_graph(&lib.reg, 200, 7),
    ));
    if args.editor {
        let render_state = cascades::editor::headless_render_state().map_err(anyhow::Error::msg)?;
        eprintln!("adapter: {}", render_state.adapter.get_info().name);
        for (name, g) in &graphs {
            let config = cascades::editor::EditorConfig {
                state_dir: std::env::temp_dir().join("cascades-bench-state"),
                ..cascades::editor::EditorConfig::from_env()
            };
            let mut st =
                cascades::editor::EditorState::new(lib.reg.clone(), lib.shaders.clone(), config);
            st.set_document(g.clone(), None);
            let mut app = cascades::editor::EditorApp::new(st, Some(render_state.clone()));
            if let Some(dims) = args.dims.first() {
                app.state.graph.settings.dims = *dims;
                app.preview.volume = cascades::editor::preview::PreviewVolume::Graph;
            }
            let t = cascades::editor::measure_frames(&mut app, [1600.0, 900.0], args.runs);
            let cfg = app.preview.scene_dims();
            println!(
                "{}",
                serde_json::json!({"stage": "editor_frame", "graph": name, "nodes": g.nodes.len(),
                                   "preview_dims": cfg, "triangles": app.preview.stats.triangles,
                                   "idle_ms": round3(t.idle_ms), "orbit_ms": round3(t.orbit_ms),
                                   "param_frame_ms": round3(t.param_frame_ms),
                                   "param_to_mesh_ms": round3(t.param_to_mesh_ms),
                                   "topology_frame_ms": round3(t.topology_frame_ms),
                                   "topology_to_mesh_ms": round3(t.topology_to_mesh_ms)})
            );
        }
    }
    for (name, g) in graphs.iter().filter(|_| args.compile) {
        let mut live = 0;
        let ms = median_ms(args.runs, || {
            let c = compile::compile(g, &lib.reg, &lib.shaders)?;
            live = c.live.len();
            Ok(())
        })?;
        println!(
            "{}",
            serde_json::json!({"stage": "compile", "graph": name, "nodes": g.nodes.len(),
                               "emitted": live, "ms": (ms * 1000.0).round() / 1000.0})
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Seconds per swarm step in `render` and `bench` (the water's step, so both move together).
const SWARM_DT_S: f32 = DEFAULT_DT;

/// One `swarm` line at the graph's count (if any) and one at 10 k dragonflies: the median time
/// of a behaviour step, and of the LOD pass.
fn bench_swarm(
    args: &BenchArgs,
    lib: &Library,
    ctx: &GpuContext,
    scene: &Scene,
    settings: &graph::Swarm,
    path: &Path,
    dims: &[u32; 3],
) -> Result<()> {
    let mut counts = vec![settings.count, 10_000];
    counts.retain(|c| *c > 0);
    counts.dedup();
    for count in counts {
        let mut s = settings.clone();
        s.count = count;
        let mut swarm = Swarm::new(ctx, &lib.shaders, scene, &s)?;
        swarm.run(ctx, scene, 10, SWARM_DT_S);
        ctx.wait();
        let (mut step_ms, mut lod_ms, mut wall_ms) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..args.runs.max(1) {
            let t = Instant::now();
            let times = swarm.step_timed(ctx, scene, SWARM_DT_S);
            ctx.wait();
            wall_ms.push(t.elapsed().as_secs_f64() * 1e3);
            if let Some(t) = times {
                step_ms.push(t.step_ms);
                lod_ms.push(t.lod_ms);
            }
        }
        let wall = median(wall_ms);
        let (ms, lod, timer) = if step_ms.is_empty() {
            (wall, serde_json::Value::Null, "wall")
        } else {
            (median(step_ms), round3(median(lod_ms)).into(), "gpu")
        };
        println!(
            "{}",
            serde_json::json!({"stage": "swarm", "dragonflies": count, "ms": round3(ms),
                "lod_ms": lod, "timer": timer, "wall_ms": round3(wall),
                "graph": path.display().to_string(), "dims": dims, "adapter": ctx.adapter_name()})
        );
    }
    Ok(())
}
