//! Cascades Studio: a node-graph tool for authoring procedural GPU rock and waterfalls.
//!
//! Data flows one way: `nodes/*.ron` -> [`nodes::NodeRegistry`], `graphs/*.ron` ->
//! [`graph::Graph`]; both -> [`compile`] -> WGSL + parameter layout. `graph`, `nodes` and
//! `compile` import neither egui nor wgpu; [`gpu`] runs the compiled graph; [`export`] writes
//! shaders, meshes, volumes and pictures; [`bench`] measures; [`editor`] is the egui app over
//! them. The `cascades` binary is a thin command line over these.
//!
//! This file also owns where the libraries come from: the shipped `nodes/`, `shaders/` and
//! `graphs/` are built into the program ([`include_dir`]); inside the source tree the folders
//! on disk are used instead, so that editing them (and hot reload) works; the user's own node
//! types come from [`user_node_dirs`].

#![warn(missing_docs)]

pub mod bake;
pub mod bench;
pub mod compile;
pub mod editor;
pub mod export;
pub mod files;
pub mod gpu;
pub mod graph;
pub mod nodes;
pub mod volume;

use include_dir::{include_dir, Dir};
use std::path::{Path, PathBuf};

static SHIPPED_NODES: Dir<'static> = include_dir!("$CARGO_MANIFEST_DIR/nodes");
static SHIPPED_SHADERS: Dir<'static> = include_dir!("$CARGO_MANIFEST_DIR/shaders");
static SHIPPED_GRAPHS: Dir<'static> = include_dir!("$CARGO_MANIFEST_DIR/graphs");

/// The node library built into the program (`nodes/` of the source tree it was built from).
pub fn shipped_nodes() -> &'static Dir<'static> {
    &SHIPPED_NODES
}

/// The shader library built into the program (`shaders/`).
pub fn shipped_shaders() -> &'static Dir<'static> {
    &SHIPPED_SHADERS
}

/// The preset graphs built into the program (`graphs/`).
pub fn shipped_graphs() -> &'static Dir<'static> {
    &SHIPPED_GRAPHS
}

/// The name of this package, as its `Cargo.toml` says it.
const PACKAGE: &str = env!("CARGO_PKG_NAME");

/// The current directory, when it is a source tree of this package (it has `nodes/`,
/// `shaders/` and a `Cargo.toml` naming the package): its folders then replace the built-in
/// copies, so that editing them takes effect without a rebuild.
pub fn source_tree() -> Option<PathBuf> {
    let manifest = std::fs::read_to_string("Cargo.toml").ok()?;
    let names_us = manifest.lines().any(|l| {
        l.split_once('=')
            .is_some_and(|(k, v)| k.trim() == "name" && v.trim().trim_matches('"') == PACKAGE)
    });
    (names_us && Path::new("nodes").is_dir() && Path::new("shaders").is_dir()).then(PathBuf::new)
}

/// The user's data folder: `$XDG_DATA_HOME/cascades-studio`, by default
/// `~/.local/share/cascades-studio`; `None` when neither variable is set.
pub fn user_data_dir() -> Option<PathBuf> {
    let xdg = std::env::var_os("XDG_DATA_HOME")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .filter(|p| p.is_absolute());
    let base = xdg.or_else(|| {
        std::env::var_os("HOME")
            .filter(|v| !v.is_empty())
            .map(|h| PathBuf::from(h).join(".local/share"))
    })?;
    Some(base.join("cascades-studio"))
}

/// The folders of the user's own node types, in load order (a later one overrides an earlier
/// one, and both override the shipped library): [`user_data_dir`]`/nodes`, then
/// `$CASCADES_HOME/nodes` when `CASCADES_HOME` is set. Each holds `<category>/<id>.ron` like
/// `nodes/`; a folder that does not exist is skipped.
pub fn user_node_dirs() -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = user_data_dir()
        .map(|d| d.join("nodes"))
        .into_iter()
        .collect();
    if let Some(home) = std::env::var_os("CASCADES_HOME").filter(|v| !v.is_empty()) {
        dirs.push(PathBuf::from(home).join("nodes"));
    }
    dirs
}

/// The folder of the on-disk data: the source tree when running in one, else `$CASCADES_HOME`,
/// else [`user_data_dir`], else the current directory. The libraries themselves come from
/// [`LibrarySources::from_env`].
pub fn data_dir() -> PathBuf {
    source_tree()
        .or_else(|| std::env::var_os("CASCADES_HOME").map(PathBuf::from))
        .or_else(user_data_dir)
        .unwrap_or_default()
}

/// The prefix naming a shipped preset on the command line: `@cascades` is `graphs/cascades.ron`.
pub const PRESET_PREFIX: char = '@';

/// A graph named on the command line or opened by the editor.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum GraphSource {
    /// A file on disk.
    File(PathBuf),
    /// A shipped preset (`@name`), read from the built-in `graphs/`.
    Preset(String),
}

/// Reads a graph argument: `@name` names the shipped preset `graphs/<name>.ron` (in the source
/// tree the file on disk), anything else is a path.
pub fn graph_source(arg: &Path) -> GraphSource {
    match arg.to_str().and_then(|s| s.strip_prefix(PRESET_PREFIX)) {
        Some(name) => match source_tree() {
            Some(tree) => GraphSource::File(tree.join("graphs").join(format!("{name}.ron"))),
            None => GraphSource::Preset(name.to_owned()),
        },
        None => GraphSource::File(arg.to_owned()),
    }
}

impl GraphSource {
    /// The name exported files are given: the file stem, or the preset's name.
    pub fn stem(&self) -> String {
        match self {
            GraphSource::File(p) => p
                .file_stem()
                .map_or_else(|| "graph".into(), |s| s.to_string_lossy().into_owned()),
            GraphSource::Preset(name) => name.clone(),
        }
    }
}

impl std::fmt::Display for GraphSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GraphSource::File(p) => write!(f, "{}", p.display()),
            GraphSource::Preset(name) => write!(f, "{PRESET_PREFIX}{name}"),
        }
    }
}

/// The names of the shipped presets (file stems of `graphs/*.ron`; in the source tree, of the
/// files on disk), sorted.
pub fn preset_names() -> Vec<String> {
    let stem = |p: &Path| {
        (p.extension().is_some_and(|e| e == "ron"))
            .then(|| p.file_stem().and_then(|s| s.to_str()).map(str::to_owned))
            .flatten()
    };
    let on_disk = source_tree().and_then(|t| std::fs::read_dir(t.join("graphs")).ok());
    let mut names: Vec<String> = match on_disk {
        Some(entries) => entries
            .filter_map(|e| e.ok().and_then(|e| stem(&e.path())))
            .collect(),
        None => SHIPPED_GRAPHS
            .files()
            .filter_map(|f| stem(f.path()))
            .collect(),
    };
    names.sort_unstable();
    names
}

/// The argument naming the preset `name` (`@name`).
pub fn preset_arg(name: &str) -> PathBuf {
    PathBuf::from(format!("{PRESET_PREFIX}{name}"))
}

/// The text of the shipped preset `name` (`graphs/<name>.ron` as built in).
pub fn preset_text(name: &str) -> Option<&'static str> {
    SHIPPED_GRAPHS
        .get_file(format!("{name}.ron"))
        .and_then(|f| f.contents_utf8())
}

/// [`load_graph`] failed.
#[derive(Debug, thiserror::Error)]
pub enum GraphSourceError {
    /// `@name` names no shipped preset.
    #[error("no shipped preset '{name}' (there are: {})", preset_names().join(", "))]
    UnknownPreset {
        /// The name after `@`.
        name: String,
    },
    /// The file or preset did not load.
    #[error(transparent)]
    Load(#[from] graph::LoadError),
}

/// Loads a graph argument (see [`graph_source`]). A preset's messages name it
/// `graphs/<name>.ron`.
pub fn load_graph(arg: &Path) -> Result<graph::Graph, GraphSourceError> {
    match graph_source(arg) {
        GraphSource::File(path) => Ok(graph::load(&path)?),
        GraphSource::Preset(name) => {
            let text = preset_text(&name)
                .ok_or_else(|| GraphSourceError::UnknownPreset { name: name.clone() })?;
            Ok(graph::parse(
                text,
                &Path::new("graphs").join(format!("{name}.ron")),
            )?)
        }
    }
}

/// Where a node library and a shader library are loaded from.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LibrarySources {
    /// The shipped node library on disk, loaded strictly; `None`: the built-in copy.
    pub nodes_dir: Option<PathBuf>,
    /// The shader library on disk; `None`: the built-in copy.
    pub shaders_dir: Option<PathBuf>,
    /// The user's node folders (see [`user_node_dirs`]), loaded leniently over the shipped set.
    pub user_nodes_dirs: Vec<PathBuf>,
}

impl LibrarySources {
    /// The source tree's folders when running in one (else the built-in copies), plus the
    /// user's node folders.
    pub fn from_env() -> Self {
        let tree = source_tree();
        LibrarySources {
            nodes_dir: tree.as_ref().map(|t| t.join("nodes")),
            shaders_dir: tree.as_ref().map(|t| t.join("shaders")),
            user_nodes_dirs: user_node_dirs(),
        }
    }
}

/// A node library and what loading the user's folders had to say.
#[derive(Debug, Clone)]
pub struct LoadedNodes {
    /// Shipped node types with the user's over them.
    pub registry: nodes::NodeRegistry,
    /// One line per user node type that replaced a shipped (or earlier user) one.
    pub overrides: Vec<String>,
    /// One line per user file that did not load (`file:line:col: message`); the rest loaded.
    pub problems: Vec<String>,
}

/// Loads the shipped node library (strictly: the first broken file is the error) and the user's
/// folders over it (leniently: see [`nodes::NodeRegistry::overlay_dir`]). Overrides are logged at
/// info level and problems as warnings, and returned.
pub fn load_nodes(sources: &LibrarySources) -> Result<LoadedNodes, nodes::NodeLoadError> {
    let mut registry = match &sources.nodes_dir {
        Some(dir) => nodes::NodeRegistry::load_dir(dir)?,
        None => nodes::NodeRegistry::load_embedded(shipped_nodes())?,
    };
    let mut overrides = Vec::new();
    let mut problems = Vec::new();
    for dir in &sources.user_nodes_dirs {
        let overlay = registry.overlay_dir(dir);
        for o in overlay.overridden {
            let line = format!(
                "{}: user node type '{}' replaces the one of {}",
                o.path.display(),
                o.id,
                o.replaced.display()
            );
            log::info!("{line}");
            overrides.push(line);
        }
        for e in overlay.problems {
            log::warn!("{e}");
            problems.push(e.to_string());
        }
    }
    for line in graph::subgraph::check_library(&mut registry) {
        log::warn!("{line}");
        problems.push(line);
    }
    Ok(LoadedNodes {
        registry,
        overrides,
        problems,
    })
}

/// Loads the node library of [`LibrarySources::from_env`].
pub fn load_registry() -> Result<nodes::NodeRegistry, nodes::NodeLoadError> {
    load_nodes(&LibrarySources::from_env()).map(|l| l.registry)
}

/// Loads a shader library: the folder when given, else the built-in copy.
pub fn load_shaders_from(
    dir: Option<&Path>,
) -> Result<compile::shaders::ShaderLibrary, compile::shaders::ShaderError> {
    match dir {
        Some(dir) => compile::shaders::ShaderLibrary::load_dir(dir),
        None => Ok(compile::shaders::ShaderLibrary::embedded()),
    }
}

/// Loads the shader library of [`LibrarySources::from_env`].
pub fn load_shaders() -> Result<compile::shaders::ShaderLibrary, compile::shaders::ShaderError> {
    load_shaders_from(LibrarySources::from_env().shaders_dir.as_deref())
}

/// The node library and the shader library: what compiling and running a graph needs.
#[derive(Debug, Clone)]
pub struct Library {
    /// Node definitions.
    pub nodes: nodes::NodeRegistry,
    /// Hand-written WGSL stages and the helpers they import.
    pub shaders: compile::shaders::ShaderLibrary,
}

/// [`Library::load`] failed.
#[derive(Debug, thiserror::Error)]
pub enum LibraryError {
    /// A node definition did not load.
    #[error("loading the node library: {0}")]
    Nodes(nodes::NodeLoadError),
    /// A shader did not load.
    #[error("loading shaders: {0}")]
    Shaders(compile::shaders::ShaderError),
}

impl Library {
    /// Loads both from [`LibrarySources::from_env`].
    pub fn load() -> Result<Self, LibraryError> {
        Self::load_from(&LibrarySources::from_env())
    }

    /// Loads both from `sources` (the user folders' problems are logged, see [`load_nodes`]).
    pub fn load_from(sources: &LibrarySources) -> Result<Self, LibraryError> {
        Ok(Library {
            nodes: load_nodes(sources).map_err(LibraryError::Nodes)?.registry,
            shaders: load_shaders_from(sources.shaders_dir.as_deref())
                .map_err(LibraryError::Shaders)?,
        })
    }
}
