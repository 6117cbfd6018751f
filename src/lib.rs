//! Cascades Studio: a node-graph tool for authoring procedural GPU rock and waterfalls.
//!
//! Data flows one way: `nodes/*.ron` -> [`nodes::NodeRegistry`], `graphs/*.ron` ->
//! [`graph::Graph`]; both -> [`compile`] -> WGSL + parameter layout. `graph`, `nodes` and
//! `compile` import neither egui nor wgpu; [`gpu`] runs the compiled graph; [`export`] writes
//! shaders, meshes, volumes and pictures; [`bench`] measures; [`editor`] is the egui app over
//! them. The `cascades` binary is a thin command line over these.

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

use std::path::{Path, PathBuf};

/// The folder holding `nodes/`, `shaders/` and `graphs/`: `$CASCADES_HOME` if set, else the
/// current directory if it has a `nodes/` folder, else the source tree the program was built
/// from.
pub fn data_dir() -> PathBuf {
    if let Some(home) = std::env::var_os("CASCADES_HOME") {
        return PathBuf::from(home);
    }
    if Path::new("nodes").is_dir() {
        return PathBuf::new();
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Loads the node library from [`data_dir`]`/nodes`.
pub fn load_registry() -> Result<nodes::NodeRegistry, nodes::NodeLoadError> {
    nodes::NodeRegistry::load_dir(&data_dir().join("nodes"))
}

/// Loads the shader library from [`data_dir`]`/shaders` when present, else the embedded copy.
pub fn load_shaders() -> Result<compile::shaders::ShaderLibrary, compile::shaders::ShaderError> {
    let dir = data_dir().join("shaders");
    if dir.is_dir() {
        compile::shaders::ShaderLibrary::load_dir(&dir)
    } else {
        Ok(compile::shaders::ShaderLibrary::embedded())
    }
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
    /// Loads both from [`data_dir`] (see [`load_registry`] and [`load_shaders`]).
    pub fn load() -> Result<Self, LibraryError> {
        Ok(Library {
            nodes: load_registry().map_err(LibraryError::Nodes)?,
            shaders: load_shaders().map_err(LibraryError::Shaders)?,
        })
    }
}
