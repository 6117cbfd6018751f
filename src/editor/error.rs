//! The editor's one error type. Methods of the editor return it; the caller hands it to
//! [`EditorState::report`](super::EditorState::report), the one place that shows errors (the
//! status line, or a notice for a refused connection).

use crate::compile::{shaders::ShaderError, CompileError};
use crate::export::ExportError;
use crate::graph::{EditError, LoadError, NodeId, SaveError};
use crate::nodes::NodeLoadError;

/// Something the editor could not do. The message is what the status line shows.
#[derive(Debug, thiserror::Error)]
pub enum EditorError {
    /// The node library under `nodes/` did not load.
    #[error(transparent)]
    Nodes(#[from] NodeLoadError),
    /// The shader library under `shaders/` did not load.
    #[error(transparent)]
    Shaders(#[from] ShaderError),
    /// A graph file did not load (the message names file:line:column).
    #[error(transparent)]
    Load(#[from] LoadError),
    /// A graph file was not saved (the old file is untouched).
    #[error(transparent)]
    Save(#[from] SaveError),
    /// The recovery file did not load.
    #[error("restore: {0}")]
    Restore(LoadError),
    /// The recovery file was not written.
    #[error("autosave: {0}")]
    Autosave(std::io::Error),
    /// The graph refused an edit.
    #[error(transparent)]
    Edit(#[from] EditError),
    /// An undo or redo step did not apply (`which` is "undo" or "redo").
    #[error("{which}: {source}")]
    History {
        /// "undo" or "redo".
        which: &'static str,
        /// Why the graph refused the step.
        source: EditError,
    },
    /// A connection was refused; the reason says why (types, a cycle, a missing node).
    #[error("{0}")]
    Connection(String),
    /// There is no node with this id.
    #[error("node {0} does not exist")]
    NoNode(NodeId),
    /// The node has no param of this name.
    #[error("'{title}' has no param '{param}'")]
    NoParam {
        /// The node's title.
        title: String,
        /// The param asked for.
        param: String,
    },
    /// Swarm settings out of range (the message names the field).
    #[error("{0}")]
    Swarm(String),
    /// The graph does not compile, so there is nothing to export.
    #[error("export: the graph does not compile: {0}")]
    ExportCompile(CompileError),
    /// A shader export failed (nothing was written).
    #[error("export: {0}")]
    ShaderExport(ExportError),
    /// A GPU export (mesh, volume) failed on its thread.
    #[error("export: {0}")]
    GpuExport(String),
    /// A screenshot could not be written.
    #[error("screenshot: {0}")]
    Screenshot(String),
    /// There is no GPU to export with.
    #[error("export: no GPU")]
    NoGpu,
    /// The preview's GPU work failed; the last good picture stays on screen.
    #[error("{what}: {source}")]
    Preview {
        /// Which part of the preview ("preview pipelines", "preview water", ...).
        what: &'static str,
        /// The GPU's error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The node and shader folders cannot be watched for changes.
    #[error("hot reload unavailable: {0}")]
    HotReload(notify::Error),
}
