//! The editor's document state, without a window: the graph (the truth), the node and shader
//! libraries, the last good compiled graph and its parameter buffer, undo/redo, selection, the
//! file and its dirty flag, and the errors to show. Every edit the UI makes goes through a
//! method here, so the tests drive exactly what a user drives.

use super::error::EditorError;
use super::files::{Recent, Recovery};
use crate::compile::{self, shaders::ShaderLibrary, CompileOptions, CompiledGraph};
use crate::graph::{
    self, Command, Edge, EditError, Graph, Node, NodeId, PortRef, Settings, Swarm, Waterfall,
};
use crate::nodes::{NodeRegistry, ParamValue};
use crate::volume::{self, Volume};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

mod groups;
pub use groups::{GroupLevel, PortEdit};

/// An error that belongs to a node (or to the graph when `node` is `None`).
#[derive(Debug, Clone, PartialEq)]
pub struct NodeError {
    /// The node to mark, if known.
    pub node: Option<NodeId>,
    /// What went wrong (naga's message for WGSL errors).
    pub message: String,
}

/// One undoable step: the edit that restores the state before it.
#[derive(Debug, Clone, PartialEq)]
enum Edit {
    /// A graph command (its inverse comes from [`Graph::apply`]).
    Graph(Command),
    /// Graph settings to put back.
    Settings(Settings),
    /// The waterfalls to put back.
    Waterfalls(Vec<Waterfall>),
    /// The swarm section to put back.
    Swarm(Option<Swarm>),
    /// The default camera to put back.
    Camera(Option<graph::ViewCamera>),
    /// Inside a group: its definition (ports, exposed params), body and the outer graph's
    /// edges to put back.
    Interface {
        def: Box<crate::nodes::NodeDef>,
        body: Box<Graph>,
        outer_edges: Vec<Edge>,
    },
}

/// What an edit changed, so only what depends on it is redone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Change {
    /// The graph's topology: recompile.
    Topology,
    /// Params or settings: rewrite the parameter buffer.
    Params,
    /// Scene data (waterfalls, swarm): neither recompile nor new params.
    Scene,
}

/// What a run of small edits is continuing (a slider drag), so it becomes one undo step.
#[derive(Debug, Clone, PartialEq)]
enum Gesture {
    Param(NodeId, String),
    Settings,
    Waterfall(usize),
    Swarm,
}

/// Timings the status bar shows.
#[derive(Debug, Clone, Default)]
pub struct Stats {
    /// Last compile (validate + codegen + naga), in milliseconds.
    pub compile_ms: f64,
}

/// Where the editor keeps its own files (recent list, autosave).
#[derive(Debug, Clone)]
pub struct EditorConfig {
    /// Folder for `recent.txt` and the recovery file.
    pub state_dir: PathBuf,
    /// Folder of the node library, loaded strictly (watched for hot reload); an empty path
    /// means the library built into the program.
    pub nodes_dir: PathBuf,
    /// Folder of the shader library (watched for hot reload); the built-in copy when it is
    /// not a folder.
    pub shaders_dir: PathBuf,
    /// The user's node folders, loaded over the library (watched for hot reload).
    pub user_nodes_dirs: Vec<PathBuf>,
}

impl EditorConfig {
    /// The defaults: the source tree's `nodes/` and `shaders/` when running in one (else the
    /// built-in copies), the user's node folders, and the user's state folder.
    pub fn from_env() -> Self {
        let sources = crate::LibrarySources::from_env();
        EditorConfig {
            state_dir: super::files::default_state_dir(),
            nodes_dir: sources.nodes_dir.unwrap_or_default(),
            shaders_dir: sources.shaders_dir.unwrap_or_default(),
            user_nodes_dirs: sources.user_nodes_dirs,
        }
    }

    /// The folders hot reload watches.
    pub fn watched_dirs(&self) -> Vec<&Path> {
        let mut dirs = vec![self.nodes_dir.as_path(), self.shaders_dir.as_path()];
        dirs.extend(self.user_nodes_dirs.iter().map(PathBuf::as_path));
        dirs.retain(|d| !d.as_os_str().is_empty());
        dirs
    }
}

/// The editor's state. Fields are public for reading; change them through the methods so undo,
/// the dirty flag and recompiles stay right.
pub struct EditorState {
    /// The document.
    pub graph: Graph,
    /// The node types the view sees: [`Self::library`], the document's local groups, and inside
    /// a group its Group Input and Output.
    pub registry: NodeRegistry,
    /// The node library in use (the last one that loaded).
    pub library: NodeRegistry,
    /// The shader library in use (the last one that loaded).
    pub shaders: ShaderLibrary,
    /// The last graph that compiled; the preview keeps showing it when a recompile fails.
    pub compiled: Option<CompiledGraph>,
    /// Why the latest compile failed, if it did.
    pub compile_error: Option<NodeError>,
    /// Parameter buffer contents for `compiled` (slot 0 = seed, time).
    pub params: Vec<[f32; 4]>,
    /// Changes whenever `params` is rewritten.
    pub params_revision: u64,
    /// Changes whenever `compiled` is replaced.
    pub compiled_revision: u64,
    /// Changes on every change of `graph` (the graph view resyncs on it).
    pub revision: u64,
    /// Changes when the node library is replaced (the graph view rebuilds its nodes).
    pub registry_revision: u64,
    /// Changes whenever `graph.waterfalls` changes (the preview hands them to the water).
    pub waterfalls_revision: u64,
    /// Changes whenever `graph.swarm` changes (the preview rebuilds the swarm).
    pub swarm_revision: u64,
    /// Selected nodes (the first is the one the inspector shows).
    pub selection: Vec<NodeId>,
    /// The output port previewed instead of the Density Output, if any.
    pub preview: Option<PortRef>,
    /// The file the graph was loaded from or saved to.
    pub path: Option<PathBuf>,
    /// The shipped preset the document was opened from, while it has no file of its own.
    pub preset: Option<String>,
    /// Unsaved changes.
    pub dirty: bool,
    /// The last error to show in the status bar (load, save, reload, export, preview); set
    /// through [`Self::report`].
    pub last_error: Option<EditorError>,
    /// A short notice (a refused connection, a saved file), with when it was set.
    pub notice: Option<(String, Instant)>,
    /// A broken file under `nodes/` or `shaders/` (the previous library stays in use).
    pub library_error: Option<String>,
    /// Timings.
    pub stats: Stats,
    /// Recently opened files.
    pub recent: Recent,
    /// The autosave file.
    pub recovery: Recovery,
    /// Where the libraries are read from.
    pub config: EditorConfig,
    undo: Vec<Edit>,
    redo: Vec<Edit>,
    gesture: Option<Gesture>,
    autosaved_revision: u64,
    /// The groups the view is inside, outermost first.
    inside: Vec<GroupLevel>,
}

impl EditorState {
    /// A state with an empty, unsaved graph.
    pub fn new(registry: NodeRegistry, shaders: ShaderLibrary, config: EditorConfig) -> Self {
        let mut s = EditorState {
            graph: Graph::new("untitled"),
            library: registry.clone(),
            registry,
            shaders,
            compiled: None,
            compile_error: None,
            params: Vec::new(),
            params_revision: 0,
            compiled_revision: 0,
            revision: 0,
            registry_revision: 0,
            waterfalls_revision: 0,
            swarm_revision: 0,
            selection: Vec::new(),
            preview: None,
            path: None,
            preset: None,
            dirty: false,
            last_error: None,
            notice: None,
            library_error: None,
            stats: Stats::default(),
            recent: Recent::load(&config.state_dir),
            recovery: Recovery::new(&config.state_dir),
            config,
            undo: Vec::new(),
            redo: Vec::new(),
            gesture: None,
            autosaved_revision: 0,
            inside: Vec::new(),
        };
        s.recompile();
        s
    }

    /// Loads the libraries from `config` and opens `path` (a missing or broken file leaves an
    /// empty graph and the error in `last_error`).
    pub fn open_startup(config: EditorConfig, path: Option<&Path>) -> Result<Self, EditorError> {
        let (registry, shaders, problems) = load_libraries(&config)?;
        let mut s = EditorState::new(registry, shaders, config);
        if let Some(first) = problems.first() {
            s.notify(format!(
                "{} user node file(s) skipped: {first}",
                problems.len()
            ));
        }
        if let Some(p) = path {
            if let Err(e) = s.open(p) {
                s.report(e);
            }
        }
        Ok(s)
    }

    /// Replaces the document with the file at `path`. A file that does not load leaves the
    /// current graph as it was and returns the error, `file:line:col` included.
    pub fn open(&mut self, path: &Path) -> Result<(), EditorError> {
        let g = graph::load(path)?;
        self.set_document(g, Some(path.to_owned()));
        self.recent.add(path);
        Ok(())
    }

    /// Shows `e`, the one place errors are reported: a refused connection as a notice where
    /// the user is looking, everything else on the status line until the next document.
    pub fn report(&mut self, e: impl Into<EditorError>) {
        match e.into() {
            EditorError::Connection(reason) => self.notify(reason),
            e => self.last_error = Some(e),
        }
    }

    /// Replaces the document (no undo across documents).
    pub fn set_document(&mut self, graph: Graph, path: Option<PathBuf>) {
        self.inside.clear();
        self.graph = graph;
        self.refresh_registry();
        self.path = path;
        self.preset = None;
        self.dirty = false;
        self.undo.clear();
        self.redo.clear();
        self.gesture = None;
        self.selection.clear();
        self.preview = None;
        self.compiled = None;
        self.last_error = None;
        self.revision += 1;
        self.waterfalls_revision += 1;
        self.swarm_revision += 1;
        self.autosaved_revision = self.revision;
        self.recompile();
    }

    /// The file name shown in the title bar.
    pub fn file_label(&self) -> String {
        match (&self.path, &self.preset) {
            (Some(p), _) => p
                .file_name()
                .map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into()),
            (None, Some(name)) => format!("{name}.ron (shipped preset)"),
            (None, None) => "untitled".into(),
        }
    }

    /// The document's file name without `.ron` (the preset's name, or `untitled`): what save
    /// and export dialogs propose.
    pub fn file_stem(&self) -> String {
        match (&self.path, &self.preset) {
            (Some(p), _) => p
                .file_stem()
                .map_or_else(|| "untitled".into(), |n| n.to_string_lossy().into()),
            (None, Some(name)) => name.clone(),
            (None, None) => "untitled".into(),
        }
    }

    /// Opens a shipped preset (see [`crate::load_graph`]): the document has no file, so Save
    /// asks where to write it.
    pub fn set_preset(&mut self, name: &str, graph: Graph) {
        self.set_document(graph, None);
        self.preset = Some(name.to_owned());
    }

    /// What the title bar names the document by: the file name, and where that is not enough
    /// to tell which file it is, its folder: a shipped preset says so (`cascades.ron —
    /// graphs/ (shipped preset)`); a name shared with another recent file gets as many parent
    /// folders as tell them apart (`graph.ron — a/`).
    pub fn title_label(&self) -> String {
        let name = self.file_label();
        let Some(path) = &self.path else {
            return name;
        };
        if self.is_shipped_preset() {
            return format!("{name} — graphs/ (shipped preset)");
        }
        let full = std::fs::canonicalize(path).unwrap_or_else(|_| path.clone());
        let twins: Vec<&PathBuf> = self
            .recent
            .paths
            .iter()
            .filter(|p| **p != full && p.file_name() == full.file_name())
            .collect();
        if twins.is_empty() {
            return name;
        }
        let parents: Vec<_> = full.parent().map_or_else(Vec::new, |p| p.iter().collect());
        for depth in 1..=parents.len() {
            let tail = |p: &Path| -> Vec<std::ffi::OsString> {
                let dirs: Vec<_> = p.parent().map_or_else(Vec::new, |d| d.iter().collect());
                dirs[dirs.len().saturating_sub(depth)..]
                    .iter()
                    .map(|c| c.to_os_string())
                    .collect()
            };
            let mine = tail(&full);
            if twins.iter().all(|t| tail(t) != mine) {
                let folder: PathBuf = mine.iter().collect();
                return format!("{name} — {}/", folder.display());
            }
        }
        format!("{name} — {}", full.display())
    }

    /// Whether the current file is one of the presets shipped in the program's `graphs/`
    /// folder (saving over one asks first).
    pub fn is_shipped_preset(&self) -> bool {
        let Some(path) = &self.path else {
            return false;
        };
        let dir = crate::data_dir().join("graphs");
        match (std::fs::canonicalize(path), std::fs::canonicalize(dir)) {
            (Ok(p), Ok(d)) => p.starts_with(d),
            _ => false,
        }
    }

    /// Sets a short notice for the status bar.
    pub fn notify(&mut self, text: impl Into<String>) {
        self.notice = Some((text.into(), Instant::now()));
    }

    /// The notice, while it is fresh (a few seconds).
    pub fn current_notice(&self) -> Option<&str> {
        self.notice
            .as_ref()
            .filter(|(_, t)| t.elapsed() < Duration::from_secs(6))
            .map(|(s, _)| s.as_str())
    }

    // ------------------------------------------------------------------ edits

    /// Applies a graph command as one undo step. Topology changes recompile; param changes only
    /// rewrite the parameter buffer.
    pub fn apply(&mut self, cmd: Command) -> Result<(), EditError> {
        self.gesture = None;
        self.apply_edit(Edit::Graph(cmd), true)
    }

    fn apply_edit(&mut self, edit: Edit, record: bool) -> Result<(), EditError> {
        let (inverse, change) = self.run_edit(edit)?;
        if record {
            self.undo.push(inverse);
            self.redo.clear();
        }
        self.after_change(change);
        Ok(())
    }

    /// Applies an edit; returns its inverse and what it changed.
    fn run_edit(&mut self, edit: Edit) -> Result<(Edit, Change), EditError> {
        Ok(match edit {
            Edit::Graph(cmd) => {
                let change = if cmd.changes_topology() {
                    Change::Topology
                } else {
                    Change::Params
                };
                let groups = touches_groups(&cmd);
                let inverse = Edit::Graph(self.graph.apply(cmd)?);
                if groups {
                    self.refresh_registry();
                }
                (inverse, change)
            }
            Edit::Interface {
                def,
                body,
                outer_edges,
            } => (
                self.swap_interface(*def, *body, outer_edges),
                Change::Topology,
            ),
            Edit::Settings(s) => {
                let old = std::mem::replace(&mut self.graph.settings, s);
                (Edit::Settings(old), Change::Params)
            }
            Edit::Waterfalls(w) => {
                let old = std::mem::replace(&mut self.graph.waterfalls, w);
                self.waterfalls_revision += 1;
                (Edit::Waterfalls(old), Change::Scene)
            }
            Edit::Swarm(s) => {
                let old = std::mem::replace(&mut self.graph.swarm, s);
                self.swarm_revision += 1;
                (Edit::Swarm(old), Change::Scene)
            }
            Edit::Camera(c) => {
                let old = std::mem::replace(&mut self.graph.camera, c);
                (Edit::Camera(old), Change::Scene)
            }
        })
    }

    fn after_change(&mut self, change: Change) {
        self.dirty = true;
        self.revision += 1;
        if change == Change::Scene {
            return;
        }
        let topology = change == Change::Topology;
        self.selection
            .retain(|id| self.graph.nodes.contains_key(id));
        if let Some(p) = &self.preview {
            if !self.graph.nodes.contains_key(&p.node) {
                self.preview = None;
                // The previewed node is gone: the next compile must use the Density Output.
                self.recompile();
                return;
            }
        }
        if topology {
            self.recompile();
        } else {
            self.refill_params();
        }
    }

    /// Undoes the last step; false when there is none.
    pub fn undo(&mut self) -> bool {
        self.gesture = None;
        let Some(edit) = self.undo.pop() else {
            return false;
        };
        match self.run_edit(edit) {
            Ok((inverse, change)) => {
                self.redo.push(inverse);
                self.after_change(change);
                true
            }
            Err(source) => {
                self.report(EditorError::History {
                    which: "undo",
                    source,
                });
                false
            }
        }
    }

    /// Redoes the last undone step; false when there is none.
    pub fn redo(&mut self) -> bool {
        self.gesture = None;
        let Some(edit) = self.redo.pop() else {
            return false;
        };
        match self.run_edit(edit) {
            Ok((inverse, change)) => {
                self.undo.push(inverse);
                self.after_change(change);
                true
            }
            Err(source) => {
                self.report(EditorError::History {
                    which: "redo",
                    source,
                });
                false
            }
        }
    }

    /// Number of undo steps available.
    pub fn undo_len(&self) -> usize {
        self.undo.len()
    }

    /// Number of redo steps available.
    pub fn redo_len(&self) -> usize {
        self.redo.len()
    }

    /// Ends a drag gesture: the next param edit starts a new undo step.
    pub fn end_gesture(&mut self) {
        self.gesture = None;
    }

    /// Adds a node of type `kind` at `pos` and returns its id.
    pub fn add_node(&mut self, kind: &str, pos: [f32; 2]) -> Result<NodeId, EditError> {
        let id = self.graph.next_id();
        let mut node = Node::new(id, kind);
        node.pos = Some(pos);
        self.apply(Command::AddNode(node))?;
        Ok(id)
    }

    /// Removes nodes (and their edges) as one undo step.
    pub fn remove_nodes(&mut self, ids: &[NodeId]) -> Result<(), EditError> {
        let cmds: Vec<Command> = ids
            .iter()
            .filter(|id| self.graph.nodes.contains_key(id))
            .map(|id| Command::RemoveNode(*id))
            .collect();
        if cmds.is_empty() {
            return Ok(());
        }
        self.apply(Command::Batch(cmds))
    }

    /// The selected nodes and the edges between them as clipboard text (a graph fragment in
    /// file syntax); `None` when nothing is selected.
    pub fn copy_selection(&self) -> Option<String> {
        if self.selection.is_empty() {
            return None;
        }
        Some(graph::fragment_to_ron(
            &self.graph,
            &self.selection,
            &self.registry,
        ))
    }

    /// Copies the selection (see [`EditorState::copy_selection`]) and removes it, one undo step.
    pub fn cut_selection(&mut self) -> Result<Option<String>, EditError> {
        let text = self.copy_selection();
        if text.is_some() {
            let sel = self.selection.clone();
            self.remove_nodes(&sel)?;
        }
        Ok(text)
    }

    /// Pastes clipboard `text` (a graph fragment, or a whole graph file) as new nodes with fresh
    /// ids and the fragment's edges, the top-left of their bounding box at `at` (model units),
    /// as one undo step; the new nodes become the selection. Text that is not a fragment
    /// changes nothing: the reason is a notice in the status line, and the result is empty.
    pub fn paste(&mut self, text: &str, at: [f32; 2]) -> Vec<NodeId> {
        let fragment = match graph::parse(text, Path::new("clipboard")) {
            Ok(f) if !f.nodes.is_empty() => f,
            Ok(_) => {
                self.notify("nothing to paste: the clipboard holds no nodes");
                return Vec::new();
            }
            Err(e) => {
                let why = e.to_string();
                let why = why.lines().next().unwrap_or_default();
                self.notify(format!(
                    "nothing to paste: the clipboard does not hold nodes ({why})"
                ));
                return Vec::new();
            }
        };
        match self.insert_fragment(&fragment, at) {
            Ok(ids) => ids,
            Err(e) => {
                self.report(e);
                Vec::new()
            }
        }
    }

    /// Copies the selection and its internal edges `offset` (model units) away as one undo
    /// step and selects the copies; returns their ids (empty when nothing is selected).
    pub fn duplicate_selection(&mut self, offset: [f32; 2]) -> Result<Vec<NodeId>, EditError> {
        let ids: std::collections::BTreeSet<NodeId> = self.selection.iter().copied().collect();
        if ids.is_empty() {
            return Ok(Vec::new());
        }
        let mut fragment = Graph::new("");
        for id in &ids {
            if let Some(n) = self.graph.nodes.get(id) {
                fragment.nodes.insert(*id, n.clone());
            }
        }
        fragment.edges = self
            .graph
            .edges
            .iter()
            .filter(|e| ids.contains(&e.from.node) && ids.contains(&e.to.node))
            .cloned()
            .collect();
        let [x, y] = fragment_origin(&fragment);
        self.insert_fragment(&fragment, [x + offset[0], y + offset[1]])
    }

    /// Adds `fragment`'s nodes under fresh ids (its bounding box's top-left moved to `at`) and
    /// its edges, as one undo step, and selects them.
    fn insert_fragment(
        &mut self,
        fragment: &Graph,
        at: [f32; 2],
    ) -> Result<Vec<NodeId>, EditError> {
        let [x0, y0] = fragment_origin(fragment);
        // Whole pixels, as the file stores them: what is pasted is what a save keeps.
        let at = graph::rounded_pos(at);
        let mut fresh = std::collections::BTreeMap::new();
        let mut cmds = Vec::new();
        for (old, n) in &fragment.nodes {
            let id = self.graph.next_id();
            fresh.insert(*old, id);
            let [x, y] = n.pos.unwrap_or([x0, y0]);
            let mut node = n.clone();
            node.id = id;
            node.pos = Some([at[0] + x - x0, at[1] + y - y0]);
            cmds.push(Command::AddNode(node));
        }
        for e in &fragment.edges {
            if let (Some(from), Some(to)) = (fresh.get(&e.from.node), fresh.get(&e.to.node)) {
                cmds.push(Command::Connect(Edge {
                    from: PortRef::new(*from, e.from.port.clone()),
                    to: PortRef::new(*to, e.to.port.clone()),
                }));
            }
        }
        self.apply(Command::Batch(cmds))?;
        self.selection = fresh.values().copied().collect();
        Ok(self.selection.clone())
    }

    /// Why `from` (an output) cannot feed `to` (an input), if it cannot.
    pub fn connection_problem(&self, from: &PortRef, to: &PortRef) -> Option<String> {
        let g = &self.graph;
        let (Some(src), Some(dst)) = (g.nodes.get(&from.node), g.nodes.get(&to.node)) else {
            return Some("that node no longer exists".into());
        };
        let (Some(sdef), Some(ddef)) = (self.registry.get(&src.kind), self.registry.get(&dst.kind))
        else {
            return Some("a node of unknown type cannot be connected".into());
        };
        let (Some(out), Some(inp)) = (sdef.output(&from.port), ddef.input(&to.port)) else {
            return Some("no such port".into());
        };
        if from.node == to.node {
            return Some("a node cannot feed itself".into());
        }
        if out.ty != inp.ty {
            return Some(format!(
                "cannot connect '{}' {} ({}) to '{}' {} ({}): the types differ",
                sdef.title, out.name, out.ty, ddef.title, inp.name, inp.ty
            ));
        }
        if graph::upstream(g, [from.node]).contains(&to.node) {
            return Some(format!(
                "cannot connect '{}' {}.{} to '{}' {}.{}: it would make a cycle",
                sdef.title, from.node, out.name, ddef.title, to.node, inp.name
            ));
        }
        None
    }

    /// Connects an output to an input (replacing the input's edge), or refuses with the reason
    /// ([`EditorError::Connection`], which [`Self::report`] shows as a notice).
    pub fn connect(&mut self, from: PortRef, to: PortRef) -> Result<(), EditorError> {
        if let Some(reason) = self.connection_problem(&from, &to) {
            return Err(EditorError::Connection(reason));
        }
        if self
            .graph
            .edge_into(&to)
            .is_some_and(|e| e.from == from && e.to == to)
        {
            return Ok(());
        }
        Ok(self.apply(Command::Connect(Edge { from, to }))?)
    }

    /// Removes the edge into an input.
    pub fn disconnect(&mut self, to: PortRef) -> Result<(), EditError> {
        if self.graph.edge_into(&to).is_none() {
            return Ok(());
        }
        self.apply(Command::Disconnect(to))
    }

    /// Sets a param. Successive calls for the same param without [`Self::end_gesture`] in
    /// between are one undo step (a slider drag). Values are clamped to the param's range, and
    /// a whole-number param's rounded.
    pub fn set_param(
        &mut self,
        node: NodeId,
        name: &str,
        value: ParamValue,
    ) -> Result<(), EditorError> {
        let def = self
            .graph
            .nodes
            .get(&node)
            .and_then(|n| self.registry.get(&n.kind))
            .ok_or(EditorError::NoNode(node))?;
        let p = def.param(name).ok_or_else(|| EditorError::NoParam {
            title: def.title.clone(),
            param: name.to_owned(),
        })?;
        // Within its range, and whole where it must be (as the file format checks).
        let whole = p.ty == crate::nodes::ParamType::Int;
        let clamped: Vec<f32> = value
            .components()
            .iter()
            .map(|v| {
                let v = if whole { v.round() } else { *v };
                v.clamp(p.min, p.max)
            })
            .collect();
        let value = ParamValue::from_components(&clamped);
        let key = Gesture::Param(node, name.to_owned());
        let record = self.gesture.as_ref() != Some(&key);
        let cmd = Command::SetParam {
            node,
            name: name.to_owned(),
            value: Some(value),
        };
        self.apply_edit(Edit::Graph(cmd), record)?;
        self.gesture = Some(key);
        Ok(())
    }

    /// Resets a param to its default.
    pub fn reset_param(&mut self, node: NodeId, name: &str) -> Result<(), EditError> {
        self.apply(Command::SetParam {
            node,
            name: name.to_owned(),
            value: None,
        })
    }

    /// Moves nodes in the graph view as one undo step.
    pub fn move_nodes(&mut self, moves: &[(NodeId, [f32; 2])]) -> Result<(), EditError> {
        let cmds: Vec<Command> = moves
            .iter()
            .filter(|(id, pos)| {
                self.graph
                    .nodes
                    .get(id)
                    .is_some_and(|n| n.pos != Some(*pos))
            })
            .map(|(id, pos)| Command::Move {
                node: *id,
                pos: Some(*pos),
            })
            .collect();
        if cmds.is_empty() {
            return Ok(());
        }
        self.apply(Command::Batch(cmds))
    }

    /// Moves nodes as part of the last undo step (a duplicate's copies placed where the
    /// pointer took them: duplicate and place undo together).
    pub fn move_nodes_with_last(&mut self, moves: &[(NodeId, [f32; 2])]) -> Result<(), EditError> {
        let undo_before = self.undo.len();
        self.move_nodes(moves)?;
        let n = self.undo.len();
        if n == undo_before + 1 && n >= 2 && matches!(self.undo[n - 2], Edit::Graph(_)) {
            let moved = self.undo.pop();
            let last = self.undo.pop();
            if let (Some(Edit::Graph(moved)), Some(Edit::Graph(last))) = (moved, last) {
                self.undo
                    .push(Edit::Graph(Command::Batch(vec![moved, last])));
            }
        }
        Ok(())
    }

    /// Lays the graph out in columns, outputs on the right and each node level with what it
    /// feeds, spaced by `sizes` (graph units; the graph view passes the drawn ones) so that no
    /// node overlaps another; one undo step.
    pub fn arrange_with(&mut self, sizes: &HashMap<NodeId, [f32; 2]>) -> Result<(), EditError> {
        let moves = layered_layout(self, sizes);
        self.move_nodes(&moves)
    }

    /// [`Self::arrange_with`] at sizes estimated from each node's rows (no window at hand).
    pub fn arrange(&mut self) -> Result<(), EditError> {
        let sizes = self
            .graph
            .nodes
            .iter()
            .map(|(id, n)| (*id, self.estimated_node_size(n)))
            .collect();
        self.arrange_with(&sizes)
    }

    /// A node's size in graph units before it is drawn: a title and one row per port and param.
    pub fn estimated_node_size(&self, n: &Node) -> [f32; 2] {
        let rows = self
            .registry
            .get(&n.kind)
            .map_or(1, |d| d.inputs.len() + d.params.len() + d.outputs.len());
        [200.0, 50.0 + rows as f32 * 24.0]
    }

    /// Changes graph settings (dims, seed); successive calls are one undo step until
    /// [`Self::end_gesture`].
    pub fn set_settings(&mut self, settings: Settings) {
        if settings == self.graph.settings {
            return;
        }
        let record = self.gesture != Some(Gesture::Settings);
        let _ = self.apply_edit(Edit::Settings(settings), record);
        self.gesture = Some(Gesture::Settings);
    }

    // ------------------------------------------------------------ scene data

    /// Sets the graph's default camera (saved in its file) as one undo step.
    pub fn set_camera(&mut self, camera: Option<graph::ViewCamera>) {
        self.gesture = None;
        if camera != self.graph.camera {
            let _ = self.apply_edit(Edit::Camera(camera), true);
        }
    }

    /// Adds a waterfall as one undo step; returns its index.
    pub fn add_waterfall(&mut self, w: Waterfall) -> usize {
        self.gesture = None;
        let mut all = self.graph.waterfalls.clone();
        all.push(w);
        let _ = self.apply_edit(Edit::Waterfalls(all), true);
        self.graph.waterfalls.len() - 1
    }

    /// Adds a waterfall where the ray from `origin` along `dir` first meets the rock of `vol`
    /// (a density read-back of the preview), as a click in the preview does. `None` (and a
    /// notice) when the ray misses the rock.
    pub fn add_waterfall_at_ray(
        &mut self,
        vol: &Volume,
        origin: glam::Vec3,
        dir: glam::Vec3,
    ) -> Option<usize> {
        match volume::waterfall_source(vol, origin, dir).map(|p| Waterfall::at(p.to_array())) {
            Some(w) => {
                let i = self.add_waterfall(w);
                let [x, y, z] = w.position;
                self.notify(format!("waterfall {i} added at ({x:.2}, {y:.2}, {z:.2})"));
                Some(i)
            }
            None => {
                self.notify("no rock under the pointer: no waterfall added");
                None
            }
        }
    }

    /// Moves waterfall `i` to where the ray from `origin` along `dir` first meets the rock of
    /// `vol`, keeping its rate and spread, as dragging its marker in the preview does. Like
    /// [`Self::set_waterfall`], successive calls are one undo step until
    /// [`Self::end_gesture`]. False (and nothing changes) when the ray misses the rock or there
    /// is no waterfall `i`.
    pub fn move_waterfall_to_ray(
        &mut self,
        i: usize,
        vol: &Volume,
        origin: glam::Vec3,
        dir: glam::Vec3,
    ) -> bool {
        let Some(&old) = self.graph.waterfalls.get(i) else {
            return false;
        };
        let Some(at) =
            volume::waterfall_source(vol, origin, dir).map(|p| Waterfall::at(p.to_array()))
        else {
            return false;
        };
        self.set_waterfall(
            i,
            Waterfall {
                position: at.position,
                ..old
            },
        );
        true
    }

    /// Changes waterfall `i` (position, rate, spread); successive calls for the same waterfall
    /// are one undo step until [`Self::end_gesture`]. Values are clamped to what a file allows.
    pub fn set_waterfall(&mut self, i: usize, w: Waterfall) {
        let Some(old) = self.graph.waterfalls.get(i) else {
            return;
        };
        let w = Waterfall {
            position: w.position.map(|c| {
                if c.is_finite() {
                    c.clamp(-1.0e4, 1.0e4)
                } else {
                    0.0
                }
            }),
            rate: if w.rate.is_finite() {
                w.rate.clamp(0.0, graph::MAX_WATERFALL_RATE)
            } else {
                old.rate
            },
            spread: if w.spread.is_finite() {
                w.spread.clamp(0.0, 1.0)
            } else {
                old.spread
            },
        };
        if *old == w {
            return;
        }
        let mut all = self.graph.waterfalls.clone();
        all[i] = w;
        let key = Gesture::Waterfall(i);
        let record = self.gesture.as_ref() != Some(&key);
        let _ = self.apply_edit(Edit::Waterfalls(all), record);
        self.gesture = Some(key);
    }

    /// Removes waterfall `i` as one undo step.
    pub fn remove_waterfall(&mut self, i: usize) {
        if i >= self.graph.waterfalls.len() {
            return;
        }
        self.gesture = None;
        let mut all = self.graph.waterfalls.clone();
        all.remove(i);
        let _ = self.apply_edit(Edit::Waterfalls(all), true);
    }

    /// Changes the swarm (count, speed, size, ...); successive calls are one undo step until
    /// [`Self::end_gesture`]. Settings that fail [`Swarm::check`] are refused with the reason.
    pub fn set_swarm(&mut self, swarm: Swarm) -> Result<(), EditorError> {
        swarm.check().map_err(EditorError::Swarm)?;
        if self.graph.swarm_or_default() == swarm && self.graph.swarm.is_some() {
            return Ok(());
        }
        let record = self.gesture != Some(Gesture::Swarm);
        self.apply_edit(Edit::Swarm(Some(swarm)), record)?;
        self.gesture = Some(Gesture::Swarm);
        Ok(())
    }

    /// Previews `port` (an output) as the density instead of the Density Output, or goes back
    /// to the Density Output with `None`.
    pub fn set_preview(&mut self, port: Option<PortRef>) {
        if self.preview != port {
            self.preview = port;
            self.recompile();
        }
    }

    // --------------------------------------------------------------- compile

    /// What the compiler reads: the top-level document (with the groups being edited written
    /// into it) and the node library.
    pub fn compile_input(&self) -> (std::borrow::Cow<'_, Graph>, &NodeRegistry) {
        let doc = if self.inside.is_empty() {
            std::borrow::Cow::Borrowed(&self.graph)
        } else {
            std::borrow::Cow::Owned(self.fold(true))
        };
        (doc, &self.library)
    }

    /// Compiles the graph (with the preview option). On failure the last good compiled graph
    /// stays and the error is kept, on its node when known.
    pub fn recompile(&mut self) {
        let t = Instant::now();
        let opts = CompileOptions {
            density_from: self.preview.clone(),
            ..Default::default()
        };
        let (doc, reg) = self.compile_input();
        let opts = if self.inside.is_empty() {
            opts
        } else {
            // Inside a group the preview shows the whole rock.
            CompileOptions::default()
        };
        let result = compile::compile_with(&doc, reg, &self.shaders, &opts);
        self.stats.compile_ms = t.elapsed().as_secs_f64() * 1e3;
        match result {
            Ok(c) => {
                self.compiled = Some(c);
                self.compiled_revision += 1;
                self.compile_error = None;
                self.refill_params();
            }
            Err(e) => {
                // Inside the group where it happened, the node there is the one marked.
                let inner = e
                    .inner()
                    .filter(|(group, _)| self.current_group().is_some_and(|g| &g.id == group))
                    .map(|(_, id)| *id);
                self.compile_error = Some(NodeError {
                    node: inner.or(e.node()),
                    message: e.to_string(),
                });
                // The old pipelines keep running: their buffer still gets the current values.
                self.refill_params();
            }
        }
    }

    /// Rewrites the parameter buffer from the graph's current values (no new WGSL).
    pub fn refill_params(&mut self) {
        if let Some(c) = &self.compiled {
            let (doc, reg) = self.compile_input();
            self.params = c.layout.fill(&doc, reg, 0.0);
            self.params_revision += 1;
        }
    }

    /// Reloads `nodes/` and `shaders/` from disk. A broken file keeps the libraries in use and
    /// shows its error; a good reload recompiles the graph.
    pub fn reload_library(&mut self) {
        match load_libraries(&self.config) {
            Ok((reg, lib, problems)) => {
                self.library = reg;
                self.shaders = lib;
                self.refresh_registry();
                self.revision += 1;
                self.library_error = None;
                self.recompile();
                match problems.first() {
                    // The rest of the user's files loaded; the first bad one is named.
                    Some(first) => self.notify(format!(
                        "reloaded; {} user node file(s) skipped: {first}",
                        problems.len()
                    )),
                    None => self.notify("reloaded nodes/ and shaders/"),
                }
            }
            Err(e) => {
                self.library_error = Some(e.to_string());
                self.report(e);
            }
        }
    }

    /// Replaces the node library directly (tests and tools); recompiles.
    pub fn set_registry(&mut self, registry: NodeRegistry) {
        self.library = registry;
        self.refresh_registry();
        self.revision += 1;
        self.recompile();
    }

    /// The error to show on a node, if that node has one.
    pub fn node_error(&self, id: NodeId) -> Option<&str> {
        self.compile_error
            .as_ref()
            .filter(|e| e.node == Some(id))
            .map(|e| e.message.as_str())
    }

    // ----------------------------------------------------------------- files

    /// Saves to the current file; without one, returns false (the UI asks for a path).
    pub fn save(&mut self) -> Result<bool, EditorError> {
        match self.path.clone() {
            Some(p) => self.save_as(&p).map(|()| true),
            None => Ok(false),
        }
    }

    /// Saves to `path` (atomically) and makes it the current file. On failure the old file and
    /// the dirty flag stay as they were.
    pub fn save_as(&mut self, path: &Path) -> Result<(), EditorError> {
        graph::save_with(&self.document(), &self.library, path)?;
        self.path = Some(path.to_owned());
        self.dirty = false;
        self.recent.add(path);
        self.recovery.clear();
        self.autosaved_revision = self.revision;
        self.notify(format!("saved {}", path.display()));
        Ok(())
    }

    /// Writes the recovery file if there are changes since the last autosave or save.
    pub fn autosave(&mut self) {
        if !self.dirty || self.autosaved_revision == self.revision {
            return;
        }
        match self.recovery.write(&self.document(), self.path.as_deref()) {
            Ok(()) => self.autosaved_revision = self.revision,
            Err(e) => self.report(EditorError::Autosave(e)),
        }
    }

    /// Restores the graph from the recovery file (it stays unsaved, with its original path).
    pub fn restore_recovery(&mut self) -> Result<(), EditorError> {
        let (g, path) = self.recovery.read().map_err(EditorError::Restore)?;
        self.set_document(g, path);
        self.dirty = true;
        self.revision += 1;
        Ok(())
    }

    /// Exports the compiled graph's shaders for `targets` into `dir`; nothing is written unless
    /// every target succeeds. Returns the files written (and says so in a notice).
    pub fn export_shaders(
        &mut self,
        targets: &[compile::export::Target],
        dir: &Path,
    ) -> Result<Vec<PathBuf>, EditorError> {
        let stem = self
            .path
            .as_ref()
            .and_then(|p| p.file_stem())
            .map_or("graph".into(), |s| s.to_string_lossy().into_owned());
        let source = self
            .path
            .as_ref()
            .map_or("unsaved".into(), |p| p.display().to_string());
        // Export what the graph is now, not a preview of one node; all files or none.
        let (doc, reg) = self.compile_input();
        let written =
            crate::export::export_shaders(&doc, reg, &self.shaders, targets, &stem, &source, dir)
                .map_err(EditorError::ShaderExport)?;
        self.notify(format!(
            "exported {} file(s) to {}",
            written.len(),
            dir.display()
        ));
        Ok(written)
    }
}

/// Whether a command adds, changes or removes a local group (the view's node types change).
fn touches_groups(cmd: &Command) -> bool {
    match cmd {
        Command::SetGroup { .. } => true,
        Command::Batch(cmds) => cmds.iter().any(touches_groups),
        _ => false,
    }
}

/// The node and shader libraries `config` names (the built-in copies where it names none),
/// with the user's node types over them, and the user files that did not load (the rest did).
fn load_libraries(
    config: &EditorConfig,
) -> Result<(NodeRegistry, ShaderLibrary, Vec<String>), EditorError> {
    let sources = crate::LibrarySources {
        nodes_dir: Some(config.nodes_dir.clone()).filter(|d| !d.as_os_str().is_empty()),
        shaders_dir: Some(config.shaders_dir.clone()).filter(|d| d.is_dir()),
        user_nodes_dirs: config.user_nodes_dirs.clone(),
    };
    let nodes = crate::load_nodes(&sources)?;
    let shaders = crate::load_shaders_from(sources.shaders_dir.as_deref())?;
    Ok((nodes.registry, shaders, nodes.problems))
}

/// The top-left of a fragment's bounding box (nodes without a position count as the origin).
fn fragment_origin(fragment: &Graph) -> [f32; 2] {
    let mut min = [f32::INFINITY; 2];
    for n in fragment.nodes.values() {
        let [x, y] = n.pos.unwrap_or([0.0, 0.0]);
        min = [min[0].min(x), min[1].min(y)];
    }
    if min[0].is_finite() {
        min
    } else {
        [0.0, 0.0]
    }
}

/// Node positions for [`EditorState::arrange_with`]: a column per distance from the outputs
/// (the longest path to a node that feeds nothing), outputs on the right; in each column, nodes
/// sit level with the inputs they feed, pushed down so that none overlaps the one above.
fn layered_layout(st: &EditorState, sizes: &HashMap<NodeId, [f32; 2]>) -> Vec<(NodeId, [f32; 2])> {
    const GAP_X: f32 = 60.0;
    const GAP_Y: f32 = 30.0;
    /// Roughly a node row's height: an input lower on its node is fed from lower down.
    const ROW: f32 = 22.0;
    let g = &st.graph;
    let mut column: BTreeMap<NodeId, usize> = g.nodes.keys().map(|id| (*id, 0)).collect();
    // Bounded passes: a cycle (refused on connect, possible in a file) cannot loop forever.
    for _ in 0..g.nodes.len() {
        let mut changed = false;
        for e in &g.edges {
            let c = column.get(&e.to.node).copied().unwrap_or(0) + 1;
            if let Some(from) = column.get_mut(&e.from.node) {
                if *from < c {
                    *from = c;
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
    }
    let mut columns: BTreeMap<usize, Vec<NodeId>> = BTreeMap::new();
    for (id, c) in &column {
        columns.entry(*c).or_default().push(*id);
    }
    let size = |id: &NodeId| sizes.get(id).copied().unwrap_or([200.0, 100.0]);
    let old_y = |id: &NodeId| g.nodes.get(id).and_then(|n| n.pos).map_or(0.0, |p| p[1]);
    let mut placed: HashMap<NodeId, [f32; 2]> = HashMap::new();
    let mut left = 0.0f32;
    for (c, ids) in &columns {
        let width = ids.iter().map(|id| size(id)[0]).fold(0.0, f32::max);
        if *c > 0 {
            left -= GAP_X + width;
        }
        // Level with the inputs this node feeds (their mean), else where it was.
        let mut wanted: Vec<(f32, f32, NodeId)> = ids
            .iter()
            .map(|id| {
                let targets: Vec<f32> = g
                    .edges
                    .iter()
                    .filter(|e| e.from.node == *id)
                    .filter_map(|e| {
                        let to = placed.get(&e.to.node)?;
                        let row = g
                            .nodes
                            .get(&e.to.node)
                            .and_then(|n| st.registry.get(&n.kind))
                            .and_then(|d| d.input_rank(&e.to.port))
                            .unwrap_or(0);
                        Some(to[1] + row as f32 * ROW)
                    })
                    .collect();
                let y = if targets.is_empty() {
                    f32::MAX
                } else {
                    targets.iter().sum::<f32>() / targets.len() as f32
                };
                (y, old_y(id), *id)
            })
            .collect();
        wanted.sort_by(|a, b| {
            a.0.total_cmp(&b.0)
                .then(a.1.total_cmp(&b.1))
                .then(a.2.cmp(&b.2))
        });
        let mut next_free = f32::MIN;
        for (y, _, id) in wanted {
            let y = if y == f32::MAX {
                if next_free == f32::MIN {
                    0.0
                } else {
                    next_free
                }
            } else {
                y.max(next_free)
            };
            placed.insert(id, [left, y]);
            next_free = y + size(&id)[1] + GAP_Y;
        }
    }
    // Graph coordinates from the origin: the leftmost column at x = 0, the top node at y = 0.
    let min_x = placed.values().map(|p| p[0]).fold(f32::MAX, f32::min);
    let min_y = placed.values().map(|p| p[1]).fold(f32::MAX, f32::min);
    let mut moves: Vec<(NodeId, [f32; 2])> = placed
        .into_iter()
        .map(|(id, p)| (id, [(p[0] - min_x).round(), (p[1] - min_y).round()]))
        .collect();
    moves.sort_by_key(|(id, _)| *id);
    moves
}
