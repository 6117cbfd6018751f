//! The editor's own files: the recent-files list and the autosave (recovery) file, kept in the
//! user's state folder (`$CASCADES_STATE_DIR`, else `$XDG_STATE_HOME/cascades-studio`, else
//! `~/.local/state/cascades-studio`).

use crate::graph::{self, Graph};
use std::path::{Path, PathBuf};

/// How many recent files are remembered.
pub const MAX_RECENT: usize = 10;

/// The default folder for the editor's own files.
pub fn default_state_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("CASCADES_STATE_DIR") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_STATE_HOME") {
        return PathBuf::from(d).join("cascades-studio");
    }
    match std::env::var_os("HOME") {
        Some(h) => PathBuf::from(h).join(".local/state/cascades-studio"),
        None => std::env::temp_dir().join("cascades-studio"),
    }
}

/// Recently opened or saved files, newest first, stored one path a line.
#[derive(Debug, Clone)]
pub struct Recent {
    file: PathBuf,
    /// The paths, newest first.
    pub paths: Vec<PathBuf>,
}

impl Recent {
    /// Reads the list from `dir/recent.txt` (missing file: empty list).
    pub fn load(dir: &Path) -> Self {
        let file = dir.join("recent.txt");
        let paths = std::fs::read_to_string(&file)
            .map(|t| {
                t.lines()
                    .filter(|l| !l.trim().is_empty())
                    .map(PathBuf::from)
                    .collect()
            })
            .unwrap_or_default();
        Recent { file, paths }
    }

    /// Puts `path` first and writes the list (errors writing it are not worth a message).
    pub fn add(&mut self, path: &Path) {
        let path = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned());
        self.paths.retain(|p| p != &path);
        self.paths.insert(0, path);
        self.paths.truncate(MAX_RECENT);
        let text: String = self
            .paths
            .iter()
            .map(|p| format!("{}\n", p.display()))
            .collect();
        if let Some(dir) = self.file.parent() {
            let _ = std::fs::create_dir_all(dir);
        }
        let _ = crate::files::write_atomic(&self.file, text.as_bytes());
    }
}

/// The autosave file: the unsaved graph, plus the path it belongs to. It exists only while
/// there are unsaved changes, so finding it at start-up means the last session did not end
/// cleanly.
#[derive(Debug, Clone)]
pub struct Recovery {
    graph_file: PathBuf,
    path_file: PathBuf,
}

impl Recovery {
    /// The recovery files in `dir`.
    pub fn new(dir: &Path) -> Self {
        Recovery {
            graph_file: dir.join("recovery.ron"),
            path_file: dir.join("recovery.path"),
        }
    }

    /// The recovery graph file.
    pub fn file(&self) -> &Path {
        &self.graph_file
    }

    /// Whether a recovery file is waiting.
    pub fn exists(&self) -> bool {
        self.graph_file.is_file()
    }

    /// When the recovery file was written, if it exists.
    pub fn modified(&self) -> Option<std::time::SystemTime> {
        std::fs::metadata(&self.graph_file)
            .and_then(|m| m.modified())
            .ok()
    }

    /// Writes the graph (atomically) and the path it belongs to.
    pub fn write(&self, g: &Graph, path: Option<&Path>) -> std::io::Result<()> {
        if let Some(dir) = self.graph_file.parent() {
            std::fs::create_dir_all(dir)?;
        }
        let original = path.map(|p| p.display().to_string()).unwrap_or_default();
        crate::files::write_atomic(&self.path_file, original.as_bytes())?;
        crate::files::write_atomic(&self.graph_file, graph::to_ron(g).as_bytes())
    }

    /// Reads the graph back, with the path it belongs to.
    pub fn read(&self) -> Result<(Graph, Option<PathBuf>), graph::LoadError> {
        let g = graph::load(&self.graph_file)?;
        let path = std::fs::read_to_string(&self.path_file)
            .ok()
            .map(|s| s.trim().to_owned())
            .filter(|s| !s.is_empty())
            .map(PathBuf::from);
        Ok((g, path))
    }

    /// Removes the recovery files (after a save, a clean exit, or a declined restore).
    pub fn clear(&self) {
        let _ = std::fs::remove_file(&self.graph_file);
        let _ = std::fs::remove_file(&self.path_file);
    }
}
