//! The `cascades` command line: parses arguments, calls the library, prints what it did, and
//! turns failures into one message and exit code 1. What needs no GPU (arguments, output paths)
//! is checked before any GPU work.

use anyhow::Result;
use cascades::bake::{self, Bake, BakeKind, Baked, Output, Picture};
use cascades::bench::{self, Line, Sink};
use cascades::compile::{self, export::Target};
use cascades::export;
use cascades::gpu::{GpuContext, OcclusionMarch, Quality, SceneConfig};
use cascades::graph::Graph;
use cascades::Library;
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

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
    Render(RenderArgs),
    /// Export the GPU mesh (with normals and occlusion), headless; a volume larger than the GPU
    /// memory allowed is baked in slabs along Y.
    Mesh {
        /// Graph file (RON).
        graph: PathBuf,
        /// Output .glb, .obj or .ply.
        #[arg(long, short)]
        out: PathBuf,
        #[command(flatten)]
        volume: VolumeArgs,
        #[command(flatten)]
        slabs: SlabArgs,
    },
    /// Export the density volume, headless; a volume larger than the GPU memory allowed is
    /// baked in slabs along Y.
    Volume {
        /// Graph file (RON).
        graph: PathBuf,
        /// Output .npy (NumPy, shape (x, y, z)) or .vti (ParaView).
        #[arg(long, short)]
        out: PathBuf,
        #[command(flatten)]
        volume: VolumeArgs,
        #[command(flatten)]
        slabs: SlabArgs,
    },
    /// Measure stages and print one JSON object per line.
    Bench(BenchArgs),
    /// Render every shipped preset from its own camera to DIR/<name>.png, and the icon.
    Gallery(GalleryArgs),
    /// Draw the editor window (without opening one) on a graph, as a PNG: the README's picture.
    Screenshot {
        /// Output PNG.
        out: PathBuf,
        /// Graph file (RON) or `@preset` (default: the cascades preset).
        #[arg(long)]
        graph: Option<PathBuf>,
        /// Window size in points (one pixel each).
        #[arg(long, value_parser = parse_size, default_value = "1600x900")]
        size: [u32; 2],
    },
    /// Rewrite graph files in the canonical form (comments are dropped, with a warning).
    Fmt {
        /// Name the files that are not canonical and exit 1; change nothing.
        #[arg(long)]
        check: bool,
        /// Graph files (RON).
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
}

#[derive(Args)]
struct RenderArgs {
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
    #[arg(long, value_enum, default_value_t = QualityArg::Medium)]
    quality: QualityArg,
    #[command(flatten)]
    water: WaterArgs,
    #[command(flatten)]
    view: ViewArgs,
}

/// Where `render` looks from: the graph's `camera` unless these say otherwise.
#[derive(Args, Clone)]
struct ViewArgs {
    /// Ignore the graph's camera and frame the whole volume (the other view flags still apply).
    #[arg(long)]
    framing: bool,
    /// The point looked at, X,Y,Z in world units.
    #[arg(long, value_parser = parse_point)]
    look_at: Option<[f32; 3]>,
    /// Angle about +Y in radians (0 looks from +Z).
    #[arg(long, value_parser = parse_finite, allow_hyphen_values = true)]
    yaw: Option<f32>,
    /// Angle above the horizon in radians, within -1.5..=1.5.
    #[arg(long, value_parser = parse_pitch, allow_hyphen_values = true)]
    pitch: Option<f32>,
    /// Distance from the eye to the point looked at, world units (above 0).
    #[arg(long, value_parser = parse_distance)]
    distance: Option<f32>,
    /// A cut-away, AXIS=FRACTION (x, y or z; 0 to 1 across the volume, e.g. z=0.5): the rock,
    /// water and dragonflies between that plane and the camera are not drawn.
    #[arg(long, value_parser = parse_cut)]
    cut: Option<(usize, f32)>,
}

fn parse_cut(s: &str) -> Result<(usize, f32), String> {
    let bad = || format!("expected AXIS=FRACTION, e.g. z=0.5 (x, y or z; 0 to 1), got '{s}'");
    let (axis, at) = s.split_once('=').ok_or_else(bad)?;
    let axis = match axis.trim().to_ascii_lowercase().as_str() {
        "x" => 0,
        "y" => 1,
        "z" => 2,
        _ => return Err(bad()),
    };
    match at.trim().parse::<f32>() {
        Ok(f) if (0.0..=1.0).contains(&f) => Ok((axis, f)),
        _ => Err(bad()),
    }
}

impl From<&ViewArgs> for bake::View {
    fn from(v: &ViewArgs) -> Self {
        bake::View {
            framing: v.framing,
            target: v.look_at,
            yaw: v.yaw,
            pitch: v.pitch,
            distance: v.distance,
            cut: v.cut,
        }
    }
}

#[derive(Args)]
struct GalleryArgs {
    /// Folder the pictures go to (created if missing).
    dir: PathBuf,
    /// Size of each picture.
    #[arg(long, value_parser = parse_size, default_value = "576x324")]
    size: [u32; 2],
    /// Shading quality.
    #[arg(long, value_enum, default_value_t = QualityArg::Medium)]
    quality: QualityArg,
    /// Where the 256x256 application icon (the cascades preset) goes; `none` for no icon.
    #[arg(long, default_value = "assets/icon.png")]
    icon: PathBuf,
    #[command(flatten)]
    water: WaterArgs,
}

#[derive(Args, Clone)]
struct VolumeArgs {
    /// Volume samples along X,Y,Z (default: the graph's settings.dims).
    #[arg(long, value_parser = parse_dims)]
    dims: Option<[u32; 3]>,
    /// Mesh vertex capacity, at least 1 (default: 96 per texel of the volume's three faces, or
    /// as many as the adapter can bind).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    vertex_capacity: Option<u64>,
}

#[derive(Args, Clone)]
struct SlabArgs {
    /// GPU memory the bake may take, e.g. 64MB, 2GB (MB = MiB, GB = GiB; a bare number is MiB).
    /// A volume whose scene needs more is baked in slabs of Y slices that fit (default: the
    /// adapter's budget: half the machine's memory on a CPU adapter, else 8 GiB or
    /// CASCADES_GPU_MEMORY_MIB).
    #[arg(long, value_parser = parse_bytes)]
    max_gpu_memory: Option<u64>,
    /// Slices per slab whatever the memory (for measurements; default: as deep as fits).
    #[arg(long, value_parser = clap::value_parser!(u32).range(2..))]
    slab_slices: Option<u32>,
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

impl WaterArgs {
    /// A picture of `size` at `quality` from `view`, with these water and swarm settings.
    fn picture(&self, size: [u32; 2], quality: QualityArg, view: bake::View) -> Picture {
        Picture {
            size,
            quality: quality.into(),
            steps: self.frames,
            water: !self.no_water,
            swarm: !self.no_swarm,
            view,
        }
    }
}

fn parse_dims(s: &str) -> Result<[u32; 3], String> {
    let parts: Vec<&str> = s.split([',', 'x']).collect();
    let nums: Result<Vec<u32>, _> = parts.iter().map(|p| p.trim().parse::<u32>()).collect();
    match nums {
        Ok(n) if n.len() == 3 => Ok([n[0], n[1], n[2]]),
        _ => Err(format!("expected X,Y,Z (three whole numbers), got '{s}'")),
    }
}

/// A memory size: a number with an optional unit (B, KB, MB, GB, TB or KiB, MiB, GiB, TiB,
/// binary either way; none: MiB).
fn parse_bytes(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let shift = match unit.trim().to_ascii_lowercase().as_str() {
        "b" => 0,
        "k" | "kb" | "kib" => 10,
        "" | "m" | "mb" | "mib" => 20,
        "g" | "gb" | "gib" => 30,
        "t" | "tb" | "tib" => 40,
        other => {
            return Err(format!(
                "unknown unit '{other}' in '{s}': use B, KB, MB, GB or TB"
            ))
        }
    };
    let n: f64 = num
        .parse()
        .map_err(|_| format!("expected a size such as 64MB or 2GB, got '{s}'"))?;
    let bytes = n * (1u64 << shift) as f64;
    if !(1.0..=u64::MAX as f64).contains(&bytes) {
        return Err(format!(
            "'{s}' is not a size above 0 bytes that fits 64 bits"
        ));
    }
    Ok(bytes as u64)
}

fn parse_finite(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(format!("expected a finite number, got '{s}'")),
    }
}

fn parse_pitch(s: &str) -> Result<f32, String> {
    let max = cascades::graph::MAX_CAMERA_PITCH_RAD;
    match parse_finite(s)? {
        p if p.abs() <= max => Ok(p),
        p => Err(format!(
            "pitch {p} must be between -{max} and {max} radians"
        )),
    }
}

fn parse_distance(s: &str) -> Result<f32, String> {
    let max = cascades::graph::MAX_CAMERA_DISTANCE;
    match parse_finite(s)? {
        d if d > 0.0 && d <= max => Ok(d),
        d => Err(format!("distance {d} must be above 0 and at most {max}")),
    }
}

fn parse_point(s: &str) -> Result<[f32; 3], String> {
    let nums: Result<Vec<f32>, _> = s.split(',').map(parse_finite).collect();
    match nums {
        Ok(n) if n.len() == 3 => Ok([n[0], n[1], n[2]]),
        _ => Err(format!("expected X,Y,Z (three finite numbers), got '{s}'")),
    }
}

fn parse_size(s: &str) -> Result<[u32; 2], String> {
    let nums: Result<Vec<u32>, _> = s.split('x').map(|p| p.trim().parse::<u32>()).collect();
    match nums {
        Ok(n) if n.len() == 2 && n[0] > 0 && n[1] > 0 => Ok([n[0], n[1]]),
        _ => Err(format!("expected WIDTHxHEIGHT, got '{s}'")),
    }
}

/// `--target`: the library's export targets, plus `all`.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum TargetArg {
    All,
    Wgsl,
    Spirv,
    Glsl,
    Hlsl,
    Msl,
}

impl TargetArg {
    fn targets(args: &[TargetArg]) -> Vec<Target> {
        if args.contains(&TargetArg::All) {
            return Target::ALL.to_vec();
        }
        args.iter()
            .map(|t| match t {
                TargetArg::Wgsl => Target::Wgsl,
                TargetArg::Spirv => Target::Spirv,
                TargetArg::Glsl => Target::Glsl,
                TargetArg::Hlsl => Target::Hlsl,
                TargetArg::Msl | TargetArg::All => Target::Msl,
            })
            .collect()
    }
}

/// `--quality`, mapped to [`Quality`].
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum QualityArg {
    /// Material and lighting only.
    Low,
    /// Plus the detail maps (colour and bump).
    Medium,
    /// Plus displacement mapping up close (10 + 5 ray-march steps per projection).
    High,
}

impl From<QualityArg> for Quality {
    fn from(q: QualityArg) -> Self {
        match q {
            QualityArg::Low => Quality::Low,
            QualityArg::Medium => Quality::Medium,
            QualityArg::High => Quality::High,
        }
    }
}

/// `--march`, mapped to [`OcclusionMarch`].
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum MarchArg {
    /// One sample at a time, a clear 4^3 block crossed in one step.
    BlockExits,
    /// Four samples of a ray at once, every one taken.
    Batches,
    /// Four samples at once, those in clear blocks left out.
    BatchesSkippingBlocks,
}

impl From<MarchArg> for OcclusionMarch {
    fn from(m: MarchArg) -> Self {
        match m {
            MarchArg::BlockExits => OcclusionMarch::BlockExits,
            MarchArg::Batches => OcclusionMarch::Batches,
            MarchArg::BatchesSkippingBlocks => OcclusionMarch::BatchesSkippingBlocks,
        }
    }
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
    /// Benchmark loading graph files: generated chains of 10k to 200k nodes, parsed and
    /// validated.
    #[arg(long)]
    load: bool,
    /// Benchmark the node thumbnails' probe stage (every node that can show a thumbnail):
    /// its build, its whole grid and one row; including a generated 200-node graph.
    #[arg(long)]
    thumbnails: bool,
    /// Print JSON lines (the default and only format; accepted for scripts).
    #[arg(long)]
    json: bool,
    /// Only the rock's stage lines (density, lighting, mesh, rebuild), without the render,
    /// water and swarm lines.
    #[arg(long)]
    rock: bool,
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
    #[arg(long, value_enum, default_value_t = QualityArg::Medium)]
    quality: QualityArg,
    /// Threads that march one texel's occlusion rays in the stage lines, 1 to 256 (default:
    /// the adapter's: on a GPU 32 where a ray's samples are less than 2 texels apart, else 16;
    /// 1 on a CPU adapter): the same volumes, other times.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=256))]
    ray_lanes: Option<u32>,
    /// How occlusion rays take their samples in the stage lines (default: the adapter's and
    /// the volume's, see `gpu::OcclusionMarch`): the same volumes, other times.
    #[arg(long, value_enum)]
    march: Option<MarchArg>,
    /// Where the air texels beside rock march their occlusion rays in the stage lines
    /// (default: the adapter's, with the lattice on a GPU and in the lighting pass on a CPU
    /// adapter): the same volumes, other times.
    #[arg(long, value_enum)]
    surface_march: Option<SurfaceMarchArg>,
    /// Whether the graph's stages read its params from a uniform buffer where they fit, in the
    /// stage lines (default: the adapter's, yes; `false`: a storage buffer always): the same
    /// volumes, other times.
    #[arg(long)]
    uniform_params: Option<bool>,
    /// Where the occlusion lattice's unmarched texels get the coarse lattice's occlusion in the
    /// stage lines (default: the adapter's, a pass of their own on every adapter so far): the
    /// same volumes, other times.
    #[arg(long, value_enum)]
    lattice_fill: Option<LatticeFillArg>,
    /// Whether a mesher thread writes a triangle's three vertices at a time in the stage lines
    /// (default: the adapter's, yes on a CPU adapter, one vertex on a GPU): the same mesh,
    /// other times.
    #[arg(long)]
    mesher_triangles: Option<bool>,
    /// Whether a thread of the interpolating lighting pass lights four texels along X rather
    /// than two in the stage lines (default: the adapter's, four on a CPU adapter, two on a
    /// GPU): the same volumes, other times.
    #[arg(long)]
    interpolate_quads: Option<bool>,
    /// Whether the mesher runs beside the occlusion march, its vertices' occlusion stored by a
    /// pass after the lighting stage, in the stage lines (default: the adapter's, yes on a GPU,
    /// no on a CPU adapter): the same mesh, other times.
    #[arg(long)]
    mesher_beside_march: Option<bool>,
}

/// `--lattice-fill`, mapped to [`cascades::gpu::StageTuning::fill_in_lighting`].
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum LatticeFillArg {
    /// A pass of its own after the occlusion stage's march.
    Pass,
    /// The lighting pass, as it reads the lattice.
    InLighting,
}

/// `--surface-march`, mapped to [`cascades::gpu::StageTuning::surface_with_lattice`].
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum SurfaceMarchArg {
    /// In the occlusion stage's dispatch, after the lattice's texels.
    WithLattice,
    /// In the lighting pass.
    InLighting,
}

/// Warnings and errors of every crate (wgpu's and naga's included) on stderr, `RUST_LOG`
/// overriding; `CASCADES_TRACE` turns on this crate's trace lines too.
fn init_logging() {
    // wgpu probes EGL for its GL backend and logs a failed probe as an error even when another
    // display or backend then serves; a GL backend that really fails is reported as "no GPU
    // adapter" by the gpu module. winit's notes about the X server's settings and egui_wgpu's
    // "software rasterizer" note are not the user's to act on (every command prints its
    // adapter itself).
    let default = "warn,wgpu_hal::gles::egl=off,winit=error,egui_wgpu=error";
    let mut filter = std::env::var("RUST_LOG").unwrap_or_else(|_| default.into());
    if std::env::var_os("CASCADES_TRACE").is_some() {
        filter.push_str(",cascades=trace");
    }
    env_logger::Builder::new()
        .parse_filters(&filter)
        .format(|buf, record| {
            let level = match record.level() {
                log::Level::Warn => "warning".to_owned(),
                other => other.as_str().to_lowercase(),
            };
            // Our own lines read like the rest of the CLI's; other crates' say whose they are.
            match record.target() {
                t if t.starts_with("cascades") => writeln!(buf, "{level}: {}", record.args()),
                t => writeln!(buf, "{level}: {t}: {}", record.args()),
            }
        })
        .init();
}

/// Mesa's Vulkan device-select layer asks the Wayland compositor which GPU drives the screen;
/// with no session (no `XDG_RUNTIME_DIR`) libwayland prints "error: XDG_RUNTIME_DIR is invalid"
/// though nothing failed. Without a session there is no screen to match, so the layer is left
/// out, unless the user steers it.
fn quiet_device_select() {
    let steered = [
        "XDG_RUNTIME_DIR",
        "MESA_VK_DEVICE_SELECT",
        "DRI_PRIME",
        "NODEVICE_SELECT",
    ];
    if !steered.iter().any(|v| std::env::var_os(v).is_some()) {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
}

/// Turns Mesa's shader cache off for this process (unless the user set it either way), so a
/// measurement compiles every shader as a new graph's would: on lavapipe the bench's recompiles
/// switch between two graphs, whose shaders would otherwise come from the cache after the
/// first time, hiding what compiling them costs (the rock's fragment shader, 230-270 ms there).
/// Other drivers ignore it.
fn compile_shaders_afresh() {
    if std::env::var_os("MESA_SHADER_CACHE_DISABLE").is_none() {
        // No other thread has started: only the command line was parsed.
        std::env::set_var("MESA_SHADER_CACHE_DISABLE", "true");
    }
}

/// Keeps freed heap memory in the process rather than handing it back to the kernel at once.
/// The software adapter (llvmpipe) allocates its vertex outputs afresh for every draw (15 MB for
/// the preview's rock) and frees them after; glibc returned a thread's freed heap top above
/// its trim threshold with `madvise(MADV_DONTNEED)`, so every picture faulted those pages in and
/// cleared them again (a third of the software renderer's own thread). Large blocks then come
/// from the heap up to 32 MiB (glibc's most for a thread's heap) and the heap is trimmed once
/// 64 MiB at its top are free. Nothing else changes; other C libraries keep their defaults.
fn keep_freed_heap() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets allocator parameters; called before any other thread starts.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 64 << 20);
    }
}

/// The error and its causes on one line, each cause left out where the text before it already
/// says it (library errors often quote their source).
fn message(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let cause = cause.to_string();
        if !text.contains(&cause) {
            text.push_str(": ");
            text.push_str(&cause);
        }
    }
    text
}

fn main() -> ExitCode {
    keep_freed_heap();
    init_logging();
    quiet_device_select();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // A bad argument exits 1 like every other error; help and version exit 0.
        Err(e) if e.use_stderr() => {
            let _ = e.print();
            return ExitCode::FAILURE;
        }
        Err(e) => e.exit(),
    };
    let result = match cli.command.unwrap_or(Command::Edit { graph: None }) {
        Command::Edit { graph } => cascades::editor::run(graph).map(|()| ExitCode::SUCCESS),
        Command::Check { graphs } => check(&graphs),
        Command::Nodes { json } => list_nodes(json),
        Command::Export { graph, target, out } => export(&graph, &target, &out),
        Command::Render(args) => render(&args),
        Command::Gallery(args) => gallery(&args),
        Command::Screenshot { out, graph, size } => screenshot(&out, graph.as_deref(), size),
        Command::Mesh {
            graph,
            out,
            volume,
            slabs,
        } => bake(&graph, &out, &volume, &slabs, BakeKind::Mesh),
        Command::Volume {
            graph,
            out,
            volume,
            slabs,
        } => bake(&graph, &out, &volume, &slabs, BakeKind::Volume),
        Command::Bench(args) => {
            compile_shaders_afresh();
            run_bench(&args)
        }
        Command::Fmt { check, files } => cascades::graph::fmt::main(&files, check)
            .map(ExitCode::from)
            .map_err(anyhow::Error::from),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", message(&e));
            ExitCode::FAILURE
        }
    }
}

fn check(paths: &[PathBuf]) -> Result<ExitCode> {
    let lib = Library::load()?;
    let mut failed = 0;
    for path in paths {
        let result = cascades::load_graph(path)
            .map_err(anyhow::Error::from)
            .and_then(|g| Ok((compile::compile(&g, &lib.nodes, &lib.shaders)?, g)))
            .and_then(|(c, g)| {
                // No adapter here: the dims are held against what every adapter offers.
                let dims = SceneConfig::new(g.settings.dims).check_unknown_adapter()?;
                Ok((c, g, dims))
            });
        match result {
            Ok((c, g, dims)) => {
                let warnings = c.warnings.len() + usize::from(dims.is_some());
                println!(
                    "ok    {}: \"{}\", {} nodes ({} emitted), {} param slots, {} bytes of WGSL, {} warning(s)",
                    path.display(),
                    compile::comment_text(&g.name),
                    g.nodes.len(),
                    c.live.len(),
                    c.layout.slot_count,
                    c.library.len(),
                    warnings
                );
                for w in &c.warnings {
                    println!("      {w}");
                }
                if let Some(w) = dims {
                    println!("      warning: {w}");
                }
            }
            Err(e) => {
                failed += 1;
                println!("FAIL  {}", path.display());
                for line in message(&e).lines() {
                    println!("      {line}");
                }
            }
        }
    }
    Ok(ExitCode::from(u8::from(failed > 0)))
}

fn list_nodes(json: bool) -> Result<ExitCode> {
    let lib = Library::load()?;
    if json {
        // Each type as its file has it, with `subgraph` saying whether a graph defines it.
        let mut defs = Vec::new();
        for d in lib.nodes.iter() {
            let mut v = serde_json::to_value(d)?;
            if let Some(map) = v.as_object_mut() {
                map.insert("subgraph".into(), d.is_subgraph().into());
            }
            defs.push(v);
        }
        println!("{}", serde_json::to_string_pretty(&defs)?);
        return Ok(ExitCode::SUCCESS);
    }
    let list = |items: Vec<String>| items.join(", ");
    for cat in lib.nodes.categories() {
        println!("{cat}:");
        for d in lib.nodes.iter().filter(|d| d.category == cat) {
            let ins = list(
                d.inputs
                    .iter()
                    .map(|i| format!("{}: {}", i.name, i.ty))
                    .chain(d.variadic.then(|| "c, ...".to_owned()))
                    .collect(),
            );
            let outs = list(
                d.outputs
                    .iter()
                    .map(|o| format!("{}: {}", o.name, o.ty))
                    .collect(),
            );
            let made_of = if d.is_subgraph() { "  [subgraph]" } else { "" };
            println!("  {:<18} {} ({ins}) -> ({outs}){made_of}", d.id, d.title);
            if !d.params.is_empty() {
                let params = d
                    .params
                    .iter()
                    .map(|p| format!("{} = {} [{}, {}]", p.name, p.default, p.min, p.max));
                println!("  {:<18} params: {}", "", list(params.collect()));
            }
            println!("  {:<18} {}", "", d.doc);
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn export(path: &Path, targets: &[TargetArg], out: &Path) -> Result<ExitCode> {
    let lib = Library::load()?;
    let g = cascades::load_graph(path)?;
    let stem = cascades::graph_source(path).stem();
    let targets = TargetArg::targets(targets);
    let source = path.display().to_string();
    let written =
        export::export_shaders(&g, &lib.nodes, &lib.shaders, &targets, &stem, &source, out)?;
    for dest in written {
        println!("wrote {}", dest.display());
    }
    Ok(ExitCode::SUCCESS)
}

fn gpu() -> Result<GpuContext> {
    let ctx = GpuContext::headless()?;
    eprintln!("adapter: {}", ctx.adapter_name());
    Ok(ctx)
}

/// A graph loaded with `--dims` applied and compiled for a scene.
fn prepare(lib: &Library, path: &Path, args: &VolumeArgs) -> Result<(Graph, Bake)> {
    let mut graph = cascades::load_graph(path)?;
    if let Some(d) = args.dims {
        graph.settings.dims = d;
    }
    let mut bake = Bake::new(
        &graph,
        &lib.nodes,
        &lib.shaders,
        &path.display().to_string(),
    )?;
    bake.config.vertex_capacity = args.vertex_capacity;
    Ok((graph, bake))
}

fn render(args: &RenderArgs) -> Result<ExitCode> {
    let (out, water) = (&args.out, &args.water);
    bake::check_output(out, Output::Picture)?;
    let lib = Library::load()?;
    let (graph, bake) = prepare(&lib, &args.graph, &args.volume)?;
    let ctx = gpu()?;
    let picture = water.picture(args.size, args.quality, (&args.view).into());
    let r = bake::render_to_png(&ctx, &bake, &graph, &picture, out)?;
    for note in &r.notes {
        eprintln!("warning: {note}");
    }
    println!(
        "wrote {} ({}x{}, {} triangles, {} water particles, {} dragonflies, graph \"{}\")",
        out.display(),
        args.size[0],
        args.size[1],
        r.mesh.triangles(),
        r.particles,
        r.dragonflies,
        graph.name
    );
    Ok(ExitCode::SUCCESS)
}

fn screenshot(out: &Path, graph: Option<&Path>, size: [u32; 2]) -> Result<ExitCode> {
    let lib = Library::load()?;
    let default = cascades::preset_arg(cascades::editor::DEFAULT_PRESET);
    let g = cascades::load_graph(graph.unwrap_or(&default))?;
    cascades::editor::screenshot(g, &lib, size, out).map_err(|e| anyhow::anyhow!(e))?;
    println!("wrote {} ({}x{})", out.display(), size[0], size[1]);
    Ok(ExitCode::SUCCESS)
}

fn gallery(args: &GalleryArgs) -> Result<ExitCode> {
    std::fs::create_dir_all(&args.dir)
        .map_err(|e| anyhow::anyhow!("cannot make the folder {}: {e}", args.dir.display()))?;
    let icon = (args.icon.as_os_str() != "none").then_some(args.icon.as_path());
    if let Some(dir) = icon
        .and_then(Path::parent)
        .filter(|d| !d.as_os_str().is_empty())
    {
        std::fs::create_dir_all(dir)
            .map_err(|e| anyhow::anyhow!("cannot make the folder {}: {e}", dir.display()))?;
    }
    let lib = Library::load()?;
    let ctx = gpu()?;
    let water = &args.water;
    let picture = water.picture(args.size, args.quality, bake::View::default());
    for p in bake::gallery(&ctx, &lib, &args.dir, icon, &picture)? {
        for note in &p.rendered.notes {
            eprintln!("warning: {}: {note}", p.name);
        }
        println!(
            "wrote {} ({} triangles, {} water particles)",
            p.path.display(),
            p.rendered.mesh.triangles(),
            p.rendered.particles
        );
    }
    if let Some(icon) = icon {
        println!("wrote {}", icon.display());
    }
    Ok(ExitCode::SUCCESS)
}

fn bake(
    path: &Path,
    out: &Path,
    args: &VolumeArgs,
    slabs: &SlabArgs,
    kind: BakeKind,
) -> Result<ExitCode> {
    bake::check_output(out, Output::Bake(kind))?;
    let lib = Library::load()?;
    let (_, mut bake) = prepare(&lib, path, args)?;
    bake.max_gpu_memory = slabs.max_gpu_memory;
    bake.slab_rows = slabs.slab_slices;
    let mut watch = Terminal::new();
    let baked = match bake::bake_to_file(&gpu()?, &bake, kind, out, &mut watch) {
        Err(bake::BakeError::Cancelled) => {
            watch.clear();
            eprintln!("stopped: {} was not written", out.display());
            return Ok(ExitCode::from(130));
        }
        other => other?,
    };
    watch.clear();
    let in_slabs = |n: usize| {
        if n > 1 {
            format!(", in {n} slabs")
        } else {
            String::new()
        }
    };
    match baked {
        Baked::Mesh {
            triangles,
            vertices,
            stats,
            slabs,
            notes,
        } => {
            for note in bake::overflow_note(&stats).into_iter().chain(notes) {
                eprintln!("warning: {note}");
            }
            println!(
                "wrote {} ({triangles} triangles, {vertices} vertices{})",
                out.display(),
                in_slabs(slabs)
            );
        }
        Baked::Volume {
            dims: [x, y, z],
            slabs,
        } => {
            println!(
                "wrote {} ({x}x{y}x{z} float32 density{})",
                out.display(),
                in_slabs(slabs)
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Set by Ctrl+C during a bake.
static STOP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// A bake's watcher on the terminal: a progress bar with the time left, once a bake takes more
/// than one slab (drawn only when stderr is a terminal), and Ctrl+C, which stops the bake
/// after the slab in hand with no file written (a second Ctrl+C quits at once; the next write
/// of the same file removes what that leaves).
struct Terminal {
    bar: Option<indicatif::ProgressBar>,
}

impl Terminal {
    fn new() -> Self {
        let handler = ctrlc::set_handler(|| {
            if STOP.swap(true, std::sync::atomic::Ordering::SeqCst) {
                std::process::exit(130);
            }
        });
        if let Err(e) = handler {
            log::warn!("Ctrl+C will not stop the bake cleanly: {e}");
        }
        Terminal { bar: None }
    }

    fn clear(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

impl bake::Watch for Terminal {
    fn progress(&mut self, p: &bake::slabs::Progress) {
        if p.slabs < 2 {
            return;
        }
        let bar = self.bar.get_or_insert_with(|| {
            let bar = indicatif::ProgressBar::new(p.slices);
            let style = indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {pos}/{len} slices, {msg}, {eta} left",
            );
            if let Ok(style) = style {
                bar.set_style(style.progress_chars("=> "));
            }
            bar
        });
        bar.set_message(format!("slab {} of {}", p.slab, p.slabs));
        bar.set_position(p.slices_done);
    }

    fn cancelled(&self) -> bool {
        STOP.load(std::sync::atomic::Ordering::SeqCst)
    }
}

/// Bench results as they come: one JSON line each on stdout, the rest on stderr.
struct Print;

impl Sink for Print {
    fn adapter(&mut self, name: &str) {
        eprintln!("adapter: {name}");
    }
    fn line(&mut self, line: &Line) {
        match serde_json::to_string(line) {
            Ok(text) => println!("{text}"),
            Err(e) => eprintln!("error: bench line: {e}"),
        }
    }
    fn warning(&mut self, note: &str) {
        eprintln!("warning: {note}");
    }
}

fn run_bench(args: &BenchArgs) -> Result<ExitCode> {
    let opts = bench::Options {
        graphs: args.graphs.clone(),
        dims: args.dims.clone(),
        size: args.size,
        runs: args.runs,
        quality: args.quality.into(),
        compile: args.compile,
        editor: args.editor,
        load: args.load,
        thumbnails: args.thumbnails,
        rock: args.rock,
        ray_lanes: args.ray_lanes,
        march: args.march.map(Into::into),
        surface_with_lattice: args
            .surface_march
            .map(|m| m == SurfaceMarchArg::WithLattice),
        uniform_params: args.uniform_params,
        fill_in_lighting: args.lattice_fill.map(|f| f == LatticeFillArg::InLighting),
        mesher_triangles: args.mesher_triangles,
        interpolate_quads: args.interpolate_quads,
        mesher_beside_march: args.mesher_beside_march,
    };
    bench::run(&Library::load()?, &opts, &mut Print)?;
    Ok(ExitCode::SUCCESS)
}
