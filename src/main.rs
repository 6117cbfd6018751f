//! The `cascades` command line.

use anyhow::{Context, Result};
use cascades::compile::{self, export::Target, shaders::ShaderLibrary};
use cascades::gpu::{GpuContext, Layer, Quality, RenderTarget, Scene, SceneConfig, Swarm, Work};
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
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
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
        /// Leave the dragonfly swarm out.
        #[arg(long)]
        no_swarm: bool,
        /// Swarm steps (of 1/30 s) simulated before the picture is taken.
        #[arg(long, default_value_t = 90)]
        frames: u32,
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
    /// Mesh vertex capacity (default: 36 per texel of the volume's three faces).
    #[arg(long)]
    vertex_capacity: Option<u64>,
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
    let result = match cli.command {
        Command::Check { graphs } => check(&graphs),
        Command::Nodes { json } => list_nodes(json),
        Command::Export { graph, target, out } => export(&graph, &target, &out),
        Command::Render {
            graph,
            out,
            size,
            volume,
            quality,
            no_swarm,
            frames,
        } => render(
            &graph,
            &out,
            size,
            &volume,
            quality,
            (!no_swarm).then_some(frames),
        ),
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

/// Seconds per swarm step in `render` and `bench`.
const SWARM_DT_S: f32 = 1.0 / 30.0;

/// `swarm_frames`: `None` leaves the swarm out, else the steps simulated before the picture.
fn render(
    path: &Path,
    out: &Path,
    size: [u32; 2],
    args: &VolumeArgs,
    quality: Quality,
    swarm_frames: Option<u32>,
) -> Result<ExitCode> {
    cascades::export::check_png(out)?;
    let lib = library()?;
    let mut o = open(&lib, path, args)?;
    o.scene.quality = quality;
    let target = RenderTarget::new(&o.ctx, size)?;
    let camera = o.scene.framing_camera();
    let settings = o.graph.swarm_or_default();
    let swarm = match swarm_frames {
        Some(frames) if settings.count > 0 => {
            let mut swarm = Swarm::new(&o.ctx, &lib.shaders, &o.scene, &settings)?;
            o.scene.time_s = frames as f32 * SWARM_DT_S;
            swarm.run(&o.ctx, &o.scene, frames, SWARM_DT_S);
            Some(swarm)
        }
        _ => None,
    };
    let layers: Vec<&dyn Layer> = swarm.iter().map(|s| s as &dyn Layer).collect();
    let img = target.render_image_layers(&o.ctx, &o.scene, &camera, &layers)?;
    let stats = report_mesh(&o)?;
    cascades::export::write_png(out, &img)?;
    let flies = swarm.as_ref().map_or(0, Swarm::count);
    println!(
        "wrote {} ({}x{}, {} triangles, {flies} dragonflies, graph \"{}\")",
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

fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

fn bench(args: &BenchArgs) -> Result<ExitCode> {
    let lib = library()?;
    if args.compile {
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
            let scene = Scene::new(
                &ctx,
                &compiled,
                &lib.shaders,
                SceneConfig::new(*dims),
                &params,
            )?;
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
            let mut wall_ms = Vec::new();
            for i in 0..args.runs.max(1) + 2 {
                let t = Instant::now();
                let mut enc = ctx.device.create_command_encoder(&Default::default());
                scene.render(
                    &ctx,
                    &mut enc,
                    &target.color_view,
                    &target.depth_view,
                    target.size,
                    &camera,
                );
                ctx.queue.submit([enc.finish()]);
                ctx.wait();
                if i >= 2 {
                    wall_ms.push(t.elapsed().as_secs_f64() * 1e3);
                }
            }
            println!(
                "{}",
                serde_json::json!({"stage": "render", "graph": path.display().to_string(), "dims": dims,
                    "size": args.size, "ms": round3(median(wall_ms)), "timer": "wall",
                    "triangles": stats.triangles(), "adapter": adapter,
                    "gpu_memory_mb": round3(scene.memory_bytes() as f64 / 1048576.0)})
            );
            bench_swarm(args, &lib, &ctx, &scene, &g.swarm_or_default(), path, dims)?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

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

fn bench_compile(args: &BenchArgs, lib: &Library) -> Result<ExitCode> {
    let mut graphs: Vec<(String, Graph)> = Vec::new();
    for path in graph_paths(&args.graphs)? {
        graphs.push((path.display().to_string(), graph::load(&path)?));
    }
    graphs.push((
        "generated-200".into(),
        graph::generate::random_graph(&lib.reg, 200, 7),
    ));
    for (name, g) in &graphs {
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
