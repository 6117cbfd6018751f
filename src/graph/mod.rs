//! The graph model: nodes with stable ids, typed edges, param values, optional positions and
//! graph settings; edit commands that return their inverse (undo for free); validation as its
//! own pass; the RON file format with a version and migrations. No egui, no wgpu.

mod camera;
mod edit;
mod file;
pub mod fmt;
pub mod generate;
mod scan;
pub mod subgraph;
mod swarm;
mod validate;

pub use camera::{ViewCamera, MAX_CAMERA_DISTANCE, MAX_CAMERA_PITCH_RAD};
pub use edit::{Command, EditError};
pub use file::{
    def_to_ron, fragment_to_ron, load, load_with_limits, parse, parse_with_limits, rounded_pos,
    save, save_with, to_ron, to_ron_with, Limits, LoadError, SaveError, FORMAT_VERSION,
    MAX_FILE_BYTES, MAX_NODES, MAX_STRING_BYTES,
};
pub use swarm::{Attractor, Swarm, Wave, ATTRACTORS, MAX_DRAGONFLIES, MAX_WAVES};
pub use validate::{
    live_nodes, live_upstream, upstream, validate, validate_subgraph, validate_with_roots,
    Diagnostic, DiagnosticBody, Severity,
};

use crate::nodes::{NodeDef, NodeRegistry, ParamValue};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Stable id of a node within its graph. Never reused after a removal within a session.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(transparent)]
pub struct NodeId(pub u32);

impl std::fmt::Display for NodeId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "#{}", self.0)
    }
}

/// A port of a node: the node and the port's name.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct PortRef {
    /// The node.
    pub node: NodeId,
    /// Input or output name, as in the node's definition.
    pub port: String,
}

impl PortRef {
    /// Shorthand constructor.
    pub fn new(node: NodeId, port: impl Into<String>) -> Self {
        PortRef {
            node,
            port: port.into(),
        }
    }
}

/// A connection from an output port to an input port.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Edge {
    /// Output port.
    pub from: PortRef,
    /// Input port.
    pub to: PortRef,
}

/// Unknown fields read from a file, kept verbatim so a load/save round trip does not drop them.
pub type Extra = BTreeMap<String, ron::Value>;

/// One node instance.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Stable id.
    pub id: NodeId,
    /// Node type id (a key of the [`NodeRegistry`]); may be unknown (an opaque node).
    pub kind: String,
    /// Param values that differ from (or restate) the definition's defaults.
    pub params: BTreeMap<String, ParamValue>,
    /// Position in the editor's graph view, if any.
    pub pos: Option<[f32; 2]>,
    /// Muted (bypassed): the node passes its first input of each output's type through (or
    /// that type's zero) instead of computing.
    pub muted: bool,
    /// Fields this version does not know.
    pub extra: Extra,
}

impl Node {
    /// A node of type `kind` with default params.
    pub fn new(id: NodeId, kind: impl Into<String>) -> Self {
        Node {
            id,
            kind: kind.into(),
            params: BTreeMap::new(),
            pos: None,
            muted: false,
            extra: Extra::new(),
        }
    }

    /// The value of a param: the node's own, else the definition's default.
    pub fn param<'a>(&'a self, def: &'a NodeDef, name: &str) -> Option<&'a ParamValue> {
        self.params
            .get(name)
            .or_else(|| def.param(name).map(|p| &p.default))
    }
}

/// The volume's sample counts along world X, Y, Z. Texels sit at cell corners.
pub const DEFAULT_DIMS: [u32; 3] = [96, 256, 96];

/// Graph-wide settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Density volume samples along X, Y, Z.
    pub dims: [u32; 3],
    /// Seed of the random noise volumes.
    pub seed: u32,
    /// Fields this version does not know (e.g. scene data of later versions).
    pub extra: Extra,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            dims: DEFAULT_DIMS,
            seed: 1,
            extra: Extra::new(),
        }
    }
}

/// Most particles per second one waterfall may ask for in a file (the water stage clamps
/// further to what its emitters can produce).
pub const MAX_WATERFALL_RATE: f32 = 1.0e6;

/// A waterfall: where water is born and how much. Scene data saved with the graph; the water
/// stage turns each into one or more emitter particles.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename = "waterfall")]
pub struct Waterfall {
    /// World position of the source (in air, just above the rock).
    pub position: [f32; 3],
    /// New water particles per second.
    #[serde(default = "Waterfall::default_rate")]
    pub rate: f32,
    /// Radius (world units) of the disc new water is born in, and the spread of its velocity.
    #[serde(default = "Waterfall::default_spread")]
    pub spread: f32,
}

impl Waterfall {
    fn default_rate() -> f32 {
        1500.0
    }

    fn default_spread() -> f32 {
        0.04
    }

    /// A waterfall at `position` with the default rate and spread.
    pub fn at(position: [f32; 3]) -> Self {
        Waterfall {
            position,
            rate: Self::default_rate(),
            spread: Self::default_spread(),
        }
    }

    /// Why this waterfall is not acceptable, if it is not: non-finite numbers, a negative or
    /// absurd rate, a spread outside [0, 1], a position far outside any volume.
    pub fn problem(&self) -> Option<String> {
        let [x, y, z] = self.position;
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            return Some(format!("position ({x}, {y}, {z}) is not a finite point"));
        }
        if self.position.iter().any(|c| c.abs() > 1.0e4) {
            return Some(format!(
                "position ({x}, {y}, {z}) is absurdly far (|coordinate| > 10000)"
            ));
        }
        if !self.rate.is_finite() || self.rate < 0.0 || self.rate > MAX_WATERFALL_RATE {
            return Some(format!(
                "rate {} must be between 0 and {MAX_WATERFALL_RATE} particles per second",
                self.rate
            ));
        }
        if !self.spread.is_finite() || !(0.0..=1.0).contains(&self.spread) {
            return Some(format!("spread {} must be between 0 and 1", self.spread));
        }
        None
    }
}

/// Most characters of a frame's title.
pub const MAX_FRAME_TITLE_CHARS: usize = 200;

/// A frame (comment box): a titled, coloured rectangle drawn behind a group of nodes, which
/// moves them together. Layout only: the compiler ignores it. Its rectangle follows its nodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename = "frame")]
pub struct Frame {
    /// The title shown on the frame's header.
    #[serde(default)]
    pub title: String,
    /// sRGB colour, each component in [0, 1].
    #[serde(default = "Frame::default_color")]
    pub color: [f32; 3],
    /// The nodes inside, in id order.
    #[serde(default)]
    pub nodes: Vec<NodeId>,
}

impl Frame {
    /// The colour of a new frame: a muted blue-grey.
    pub fn default_color() -> [f32; 3] {
        [0.29, 0.33, 0.41]
    }

    /// Why this frame is not acceptable in `graph`, if it is not.
    pub fn problem(&self, graph: &Graph) -> Option<String> {
        if self.title.chars().count() > MAX_FRAME_TITLE_CHARS {
            return Some(format!(
                "title is longer than {MAX_FRAME_TITLE_CHARS} characters"
            ));
        }
        if self.color.iter().any(|c| !(0.0..=1.0).contains(c)) {
            let [r, g, b] = self.color;
            return Some(format!(
                "color ({r}, {g}, {b}) must have components in [0, 1]"
            ));
        }
        let missing = self.nodes.iter().find(|n| !graph.nodes.contains_key(n));
        missing.map(|n| format!("node {} does not exist", n.0))
    }
}

/// A graph of procedural nodes: the document the editor edits and the compiler reads.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Graph {
    /// Display name.
    pub name: String,
    /// Graph settings.
    pub settings: Settings,
    /// Nodes by id (sorted, so iteration and codegen are deterministic).
    pub nodes: BTreeMap<NodeId, Node>,
    /// Edges, at most one per input port, kept sorted.
    pub edges: Vec<Edge>,
    /// The dragonfly swarm; `None` (no `swarm` section in the file) means the default swarm,
    /// and saves without a section.
    pub swarm: Option<Swarm>,
    /// Editor view (pan/zoom), kept opaque here.
    pub view: Option<ron::Value>,
    /// Waterfalls flowing over the rock (scene data; empty when the file has none).
    pub waterfalls: Vec<Waterfall>,
    /// Frames around groups of nodes (layout; empty when the file has none). A node is in at
    /// most one.
    pub frames: Vec<Frame>,
    /// The default view (`None`: a view that frames the volume).
    pub camera: Option<ViewCamera>,
    /// Local groups: node types defined by a graph, kept in this file and used by its nodes
    /// like any type (sorted by id). A local group's id replaces a library type's.
    pub groups: Vec<NodeDef>,
    /// Top-level fields this version does not know.
    pub extra: Extra,
    next_id: u32,
}

impl Graph {
    /// An empty graph.
    pub fn new(name: impl Into<String>) -> Self {
        Graph {
            name: name.into(),
            ..Graph::default()
        }
    }

    /// A fresh id, never handed out before in this graph.
    pub fn next_id(&mut self) -> NodeId {
        let used = self.nodes.keys().next_back().map_or(0, |id| id.0 + 1);
        self.next_id = self.next_id.max(used);
        let id = NodeId(self.next_id);
        self.next_id += 1;
        id
    }

    /// Adds a node of type `kind` with default params and returns its id (no undo record;
    /// editors use [`Command::AddNode`]).
    pub fn add(&mut self, kind: &str) -> NodeId {
        let id = self.next_id();
        self.nodes.insert(id, Node::new(id, kind));
        id
    }

    /// Connects `from` (an output) to `to` (an input), replacing any edge into `to`.
    pub fn connect(&mut self, from: PortRef, to: PortRef) {
        self.edges.retain(|e| e.to != to);
        self.edges.push(Edge { from, to });
        self.edges.sort();
    }

    /// The edge into an input port, if any.
    pub fn edge_into(&self, to: &PortRef) -> Option<&Edge> {
        self.edges.iter().find(|e| &e.to == to)
    }

    /// Every edge by the input port it feeds: one pass over the edges, for code that looks up
    /// many inputs ([`Graph::edge_into`] is a linear search).
    pub fn edges_by_input(&self) -> std::collections::HashMap<&PortRef, &Edge> {
        self.edges.iter().map(|e| (&e.to, e)).collect()
    }

    /// Title of a node for messages: the definition's title, or the raw type id when unknown.
    pub fn title<'a>(&'a self, reg: &'a NodeRegistry, id: NodeId) -> &'a str {
        match self.nodes.get(&id) {
            Some(node) => reg.get(&node.kind).map_or(node.kind.as_str(), |d| &d.title),
            None => "?",
        }
    }

    /// The frame node `id` is in, if any (its index in [`Graph::frames`]).
    pub fn frame_of(&self, id: NodeId) -> Option<usize> {
        self.frames.iter().position(|f| f.nodes.contains(&id))
    }

    /// The node types this graph sees: `reg` with the graph's local groups added (`reg`
    /// itself when it has none).
    pub fn registry<'a>(&self, reg: &'a NodeRegistry) -> std::borrow::Cow<'a, NodeRegistry> {
        if self.groups.is_empty() {
            std::borrow::Cow::Borrowed(reg)
        } else {
            std::borrow::Cow::Owned(reg.with_local(&self.groups))
        }
    }

    /// The local group with this id.
    pub fn group(&self, id: &str) -> Option<&NodeDef> {
        self.groups.iter().find(|g| g.id == id)
    }

    /// The swarm this graph asks for: its own section, else the defaults.
    pub fn swarm_or_default(&self) -> Swarm {
        self.swarm.clone().unwrap_or_default()
    }

    /// Nodes whose type is not in the registry (kept as opaque nodes).
    pub fn unknown_nodes<'a>(&'a self, reg: &'a NodeRegistry) -> impl Iterator<Item = &'a Node> {
        self.nodes.values().filter(|n| reg.get(&n.kind).is_none())
    }
}
