//! The `cascades` command line.

use anyhow::{bail, Context, Result};
use cascades::compile::{self, export::Target, shaders::ShaderLibrary};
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
    /// Measure stages and print one JSON object per line.
    Bench(BenchArgs),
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
    /// Benchmark editor frames (UI + tessellation at 1600x900, no window), including a generated
    /// 200-node graph.
    #[arg(long)]
    editor: bool,
    /// Print JSON lines (the default and only format; accepted for scripts).
    #[arg(long)]
    json: bool,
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
    let result = match cli.command.unwrap_or(Command::Edit { graph: None }) {
        Command::Edit { graph } => cascades::editor::run(graph).map(|()| ExitCode::SUCCESS),
        Command::Check { graphs } => check(&graphs),
        Command::Nodes { json } => list_nodes(json),
        Command::Export { graph, target, out } => export(&graph, &target, &out),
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
        graph::write_atomic(&dest, &f.bytes)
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

fn bench(args: &BenchArgs) -> Result<ExitCode> {
    if !args.compile && !args.editor {
        bail!("choose what to measure: --compile and/or --editor");
    }
    let lib = library()?;
    let mut graphs: Vec<(String, Graph)> = Vec::new();
    for path in graph_paths(&args.graphs)? {
        graphs.push((path.display().to_string(), graph::load(&path)?));
    }
    graphs.push((
        "generated-200".into(),
        graph::generate::random_graph(&lib.reg, 200, 7),
    ));
    if args.editor {
        for (name, g) in &graphs {
            let config = cascades::editor::EditorConfig {
                state_dir: std::env::temp_dir().join("cascades-bench-state"),
                ..cascades::editor::EditorConfig::from_env()
            };
            let mut st =
                cascades::editor::EditorState::new(lib.reg.clone(), lib.shaders.clone(), config);
            st.set_document(g.clone(), None);
            let mut app = cascades::editor::EditorApp::new(st);
            let ms = cascades::editor::measure_frames(&mut app, [1600.0, 900.0], args.runs);
            println!(
                "{}",
                serde_json::json!({"stage": "editor_frame", "graph": name, "nodes": g.nodes.len(),
                                   "ms": (ms * 1000.0).round() / 1000.0})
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
