//! Groups in the editor. Ctrl+G turns the selection into a local group and Ctrl+Alt+G puts a
//! group's nodes back, one undo step each. Entering a group makes its body the graph the view
//! edits, with an undo history of its own; leaving writes the body back into the group's
//! definition as one undo step of the graph outside (for a library node type, into its file,
//! which every graph that uses it then sees). Inside, the Group Input and Output ports can be
//! added, renamed, retyped, reordered and removed, and any param of a node can be exposed on
//! the group node. A local group can be published to the user's library.

use super::{Change, Edit, EditorState};
use crate::graph::{self, subgraph, Command, Edge, Graph, NodeId};
use crate::nodes::{InputDef, InputDefault, NodeDef, NodeRegistry, OutputDef, PortType};
use std::collections::BTreeSet;
use std::path::PathBuf;

/// One group the view is inside.
#[derive(Debug, Clone)]
pub struct GroupLevel {
    /// The graph around the group node (restored on leaving).
    pub outer: Graph,
    /// The group's definition as edited (its ports and exposed params; its body is the
    /// editor's graph while inside).
    pub def: NodeDef,
    /// The definition on entering, to tell whether anything changed.
    original: NodeDef,
    /// The group node entered.
    pub instance: NodeId,
    /// The outer graph's edges on entering (a port renamed inside renames wires outside too;
    /// leaving turns the difference into commands, so one undo takes it all back).
    outer_edges: Vec<Edge>,
    /// A library node type (its file is written on leaving) rather than a local group.
    pub library: bool,
    /// The outer graph's history and view, put back on leaving.
    undo: Vec<Edit>,
    redo: Vec<Edit>,
    selection: Vec<NodeId>,
    preview: Option<crate::graph::PortRef>,
}

/// The parts of the top-level graph that every level shares (scene data, local groups): copied
/// into a group's body on entering and back on leaving.
fn carry_scene(from: &Graph, to: &mut Graph) {
    to.settings = from.settings.clone();
    to.waterfalls = from.waterfalls.clone();
    to.swarm = from.swarm.clone();
    to.camera = from.camera;
    to.groups = from.groups.clone();
}

/// The body of a level's graph as a subgraph holds it: no scene data, no groups.
fn bare(body: &Graph) -> Graph {
    let mut g = Graph::new(body.name.clone());
    g.nodes = body.nodes.clone();
    g.edges = body.edges.clone();
    g
}

/// What [`EditorState::edit_group_port`] does.
#[derive(Debug, Clone, PartialEq)]
pub enum PortEdit {
    /// Add a port of this type (named `value`, `value_2`...).
    Add(PortType),
    /// Rename port `index`.
    Rename(usize, String),
    /// Change the type of port `index`.
    Retype(usize, PortType),
    /// Move port `index` one place up (earlier).
    MoveUp(usize),
    /// Remove port `index` (and its wires, inside and outside).
    Remove(usize),
}

impl EditorState {
    /// The groups the view is inside, outermost first.
    pub fn levels(&self) -> &[GroupLevel] {
        &self.inside
    }

    /// The group being edited, if the view is inside one.
    pub fn current_group(&self) -> Option<&NodeDef> {
        self.inside.last().map(|l| &l.def)
    }

    /// The breadcrumb: the document's name, then each group entered.
    pub fn breadcrumb(&self) -> Vec<String> {
        let top = self
            .inside
            .first()
            .map_or(&self.graph, |l| &l.outer)
            .name
            .clone();
        let mut crumbs = vec![if top.is_empty() {
            "untitled".into()
        } else {
            top
        }];
        crumbs.extend(self.inside.iter().map(|l| l.def.title.clone()));
        crumbs
    }

    /// The top-level document: with every group entered written back (for saving); with
    /// `library` also the library node types being edited, as local groups that replace them
    /// (for compiling what the view shows).
    pub(super) fn fold(&self, library: bool) -> Graph {
        let mut body = self.graph.clone();
        let mut overrides = Vec::new();
        for level in self.inside.iter().rev() {
            let def = subgraph::with_body(&level.def, &bare(&body));
            let mut outer = level.outer.clone();
            carry_scene(&body, &mut outer);
            if level.library {
                overrides.push(def);
            } else if let Some(g) = outer.groups.iter_mut().find(|g| g.id == def.id) {
                *g = def;
            }
            body = outer;
        }
        if library {
            for def in overrides {
                body.groups.retain(|g| g.id != def.id);
                body.groups.push(def);
            }
            body.groups.sort_by(|a, b| a.id.cmp(&b.id));
        }
        body
    }

    /// The document as it would be saved: the top-level graph, with the groups being edited
    /// written back.
    pub fn document(&self) -> std::borrow::Cow<'_, Graph> {
        if self.inside.is_empty() {
            std::borrow::Cow::Borrowed(&self.graph)
        } else {
            std::borrow::Cow::Owned(self.fold(false))
        }
    }

    /// The node types the view sees: the library, the document's local groups, and inside a
    /// group its Group Input and Output.
    pub(super) fn refresh_registry(&mut self) {
        let top = if self.inside.is_empty() {
            self.library.with_local(&self.graph.groups)
        } else {
            self.library.with_local(&self.fold(true).groups)
        };
        self.registry = match self.inside.last() {
            Some(level) => top.scoped(&level.def),
            None => top,
        };
        self.registry_revision += 1;
    }

    /// Ctrl+G: the selection becomes one group node, as one undo step; returns the group node.
    pub fn group_selection(&mut self) -> Result<NodeId, String> {
        if self.inside.last().is_some_and(|l| l.library) {
            return Err(
                "a library node type can use only library types: publish a group before using it here"
                    .into(),
            );
        }
        let sel: BTreeSet<NodeId> = self.selection.iter().copied().collect();
        let id = subgraph::new_group_id(&self.graph, &self.registry, "group");
        let title = format!("Group {}", self.graph.groups.len() + 1);
        let g = subgraph::group(&self.graph, &self.registry, &sel, &id, &title)?;
        self.apply(g.command).map_err(|e| e.to_string())?;
        self.selection = vec![g.instance];
        let also = match g.added.len() {
            0 => String::new(),
            n => format!(", with {n} node(s) between them"),
        };
        self.notify(format!(
            "grouped {} nodes{also} into '{title}' (Tab opens it)",
            sel.len()
        ));
        Ok(g.instance)
    }

    /// Ctrl+Alt+G: every selected group node is replaced by its nodes, as one undo step.
    pub fn ungroup_selection(&mut self) -> Result<(), String> {
        let mut scratch = self.graph.clone();
        let mut cmds = Vec::new();
        let mut placed = Vec::new();
        for id in self.selection.clone() {
            let is_group = scratch
                .nodes
                .get(&id)
                .and_then(|n| self.registry.get(&n.kind))
                .is_some_and(NodeDef::is_subgraph);
            if !is_group {
                continue;
            }
            let u = subgraph::ungroup(&scratch, &self.registry, id)?;
            scratch
                .apply(u.command.clone())
                .map_err(|e| e.to_string())?;
            placed.extend(u.nodes);
            cmds.push(u.command);
        }
        if cmds.is_empty() {
            return Err("select a group node to ungroup".into());
        }
        self.apply(Command::Batch(cmds))
            .map_err(|e| e.to_string())?;
        self.selection = placed;
        Ok(())
    }

    /// Tab on a group node: its body becomes the graph the view edits.
    pub fn enter_group(&mut self, node: NodeId) -> Result<(), String> {
        let inst = self
            .graph
            .nodes
            .get(&node)
            .ok_or(format!("node {node} does not exist"))?;
        let def = self
            .registry
            .get(&inst.kind)
            .filter(|d| d.is_subgraph())
            .ok_or(format!("node {node} is not a group"))?
            .clone();
        if self.inside.iter().any(|l| l.def.id == def.id) || self.inside.len() >= 32 {
            return Err(format!("'{}' is already open", def.title));
        }
        let library = !self.graph.groups.iter().any(|g| g.id == def.id);
        let mut body = subgraph::body_graph(&def);
        // The definition as leaving would write it, so that no change means equal.
        let original = subgraph::with_body(&def, &body);
        carry_scene(&self.graph, &mut body);
        // The settings panel inside still names the document.
        body.name = self.graph.name.clone();
        let outer = std::mem::replace(&mut self.graph, body);
        self.inside.push(GroupLevel {
            outer_edges: outer.edges.clone(),
            outer,
            original,
            def,
            instance: node,
            library,
            undo: std::mem::take(&mut self.undo),
            redo: std::mem::take(&mut self.redo),
            selection: std::mem::take(&mut self.selection),
            preview: self.preview.take(),
        });
        self.gesture = None;
        self.after_navigation();
        Ok(())
    }

    /// Tab inside a group (or the breadcrumb): back to the graph around it. A changed local
    /// group becomes one undo step there; a changed library node type is saved to its file.
    pub fn leave_group(&mut self) -> Result<(), String> {
        let Some(level) = self.inside.pop() else {
            return Ok(());
        };
        let body = std::mem::replace(&mut self.graph, level.outer.clone());
        // The wires outside as they were; what changed comes back as commands below.
        let renamed_edges = std::mem::replace(&mut self.graph.edges, level.outer_edges.clone());
        let def = subgraph::with_body(&level.def, &bare(&body));
        // Scene data edited inside belongs to the document; groups go back through commands.
        let groups_inside = body.groups.clone();
        let mut scene = body;
        scene.groups = self.graph.groups.clone();
        carry_scene(&scene, &mut self.graph);
        self.undo = level.undo;
        self.redo = level.redo;
        self.selection = level.selection;
        self.preview = level.preview;
        self.gesture = None;

        let mut cmds = Vec::new();
        for g in &groups_inside {
            if self.graph.group(&g.id) != Some(g) && g.id != def.id {
                cmds.push(Command::SetGroup {
                    id: g.id.clone(),
                    def: Some(Box::new(g.clone())),
                });
            }
        }
        let mut result = Ok(());
        if def != level.original {
            if level.library {
                match self.save_library_def(def.clone()) {
                    Ok(path) => self.notify(format!(
                        "saved library node '{}' to {} (every graph using it changes)",
                        def.title,
                        path.display()
                    )),
                    Err(e) => result = Err(e),
                }
            } else {
                cmds.push(Command::SetGroup {
                    id: def.id.clone(),
                    def: Some(Box::new(def)),
                });
            }
        }
        for e in self
            .graph
            .edges
            .iter()
            .filter(|e| !renamed_edges.contains(e))
        {
            cmds.push(Command::Disconnect(e.to.clone()));
        }
        for e in renamed_edges
            .iter()
            .filter(|e| !self.graph.edges.contains(e))
        {
            cmds.push(Command::Connect(e.clone()));
        }
        self.after_navigation();
        // Wires to ports the group no longer has go too (as the graph will be after `cmds`).
        let mut after = self.graph.clone();
        if after.apply(Command::Batch(cmds.clone())).is_ok() {
            let reg = match self.inside.last() {
                Some(l) => self.library.with_local(&after.groups).scoped(&l.def),
                None => self.library.with_local(&after.groups),
            };
            cmds.extend(stale_wires(&after, &reg));
        }
        if !cmds.is_empty() {
            if let Err(e) = self.apply(Command::Batch(cmds)) {
                result = Err(e.to_string());
            }
        }
        result
    }

    /// Leaves groups until `depth` are open (0: the document itself).
    pub fn leave_to(&mut self, depth: usize) -> Result<(), String> {
        while self.inside.len() > depth {
            self.leave_group()?;
        }
        Ok(())
    }

    fn after_navigation(&mut self) {
        self.refresh_registry();
        self.revision += 1;
        self.recompile();
    }

    /// Writes a library node type to the user's node folder (where a shipped type with the
    /// same id is replaced by it) and uses it at once.
    fn save_library_def(&mut self, mut def: NodeDef) -> Result<PathBuf, String> {
        let in_user_dir = self
            .config
            .user_nodes_dirs
            .iter()
            .any(|d| !d.as_os_str().is_empty() && def.source.starts_with(d));
        let path = if in_user_dir {
            def.source.clone()
        } else {
            let dir = self
                .config
                .user_nodes_dirs
                .iter()
                .find(|d| !d.as_os_str().is_empty())
                .ok_or("no user node folder is set (CASCADES_USER_NODES)")?;
            dir.join(&def.category).join(format!("{}.ron", def.id))
        };
        let text = graph::def_to_ron(&def, &self.library, "") + "\n";
        // What is written must read back as the same node type.
        let check = NodeRegistry::parse_def(&path, &text).map_err(|e| e.to_string())?;
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)
                .map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
        }
        crate::files::write_atomic(&path, text.as_bytes())
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        def.source = check.source;
        self.library.replace(def);
        Ok(path)
    }

    /// Publishes local group `node`'s type to the user's library: its file is written and
    /// the graph's nodes of that type use the library one (the local copy is removed, as one
    /// undo step; the file stays).
    pub fn publish_group(&mut self, node: NodeId) -> Result<PathBuf, String> {
        let kind = self
            .graph
            .nodes
            .get(&node)
            .map(|n| n.kind.clone())
            .ok_or(format!("node {node} does not exist"))?;
        let mut def = self
            .graph
            .group(&kind)
            .cloned()
            .ok_or("only a local group can be published")?;
        if def.category == "group" || def.category.is_empty() {
            def.category = "group".into();
        }
        def.source = PathBuf::new();
        let path = self.save_library_def(def)?;
        self.apply(Command::SetGroup {
            id: kind,
            def: None,
        })
        .map_err(|e| e.to_string())?;
        self.refresh_registry();
        self.notify(format!("published to {}", path.display()));
        Ok(path)
    }

    /// Whether param `param` of node `node` (inside the current group) is exposed, and as what.
    pub fn exposed_name(&self, node: NodeId, param: &str) -> Option<String> {
        let def = self.current_group()?;
        subgraph::exposed_as(def, node, param).map(str::to_owned)
    }

    /// Exposes (or takes back) param `param` of node `node` inside the current group on the
    /// group node; undoable inside the group.
    pub fn set_exposed(&mut self, node: NodeId, param: &str, exposed: bool) -> Result<(), String> {
        let Some(level) = self.inside.last() else {
            return Err("open a group (Tab) to expose its params".into());
        };
        let current = subgraph::with_body(&level.def, &bare(&self.graph));
        let def = match (exposed, subgraph::exposed_as(&current, node, param)) {
            (true, None) => subgraph::expose(&current, &self.registry, node, param, param)?,
            (false, Some(name)) => subgraph::unexpose(&current, name),
            _ => return Ok(()),
        };
        self.change_interface(def, self.graph.clone(), Vec::new());
        Ok(())
    }

    /// Changes the ports of the current group: inputs (`input`) or outputs. Wires inside
    /// follow a rename; wires outside follow it when leaving.
    pub fn edit_group_port(&mut self, input: bool, edit: PortEdit) -> Result<(), String> {
        let Some(level) = self.inside.last() else {
            return Err("open a group (Tab) to change its ports".into());
        };
        let mut def = level.def.clone();
        let mut body = self.graph.clone();
        let port_node = |kind: &str| body.nodes.values().find(|n| n.kind == kind).map(|n| n.id);
        let gin = port_node(crate::nodes::GROUP_INPUT);
        let gout = port_node(crate::nodes::GROUP_OUTPUT);
        let names: Vec<String> = if input {
            def.inputs.iter().map(|i| i.name.clone()).collect()
        } else {
            def.outputs.iter().map(|o| o.name.clone()).collect()
        };
        let len = names.len();
        let check = |i: usize| {
            if i < len {
                Ok(())
            } else {
                Err(format!("no port {i}"))
            }
        };
        // (old name, new name) wires inside follow.
        let mut renamed: Option<(String, Option<String>)> = None;
        match edit {
            PortEdit::Add(ty) => {
                let mut n = 1;
                let mut name = "value".to_owned();
                let taken = |s: &str| names.iter().any(|x| x == s) || def.param(s).is_some();
                while taken(&name) {
                    n += 1;
                    name = format!("value_{n}");
                }
                if input {
                    def.inputs.push(InputDef {
                        name,
                        ty,
                        default: Some(InputDefault::zero(ty)),
                        doc: String::new(),
                    });
                } else {
                    def.outputs.push(OutputDef { name, ty });
                }
            }
            PortEdit::Rename(i, new) => {
                check(i)?;
                let new = new.trim().to_owned();
                if names.contains(&new) {
                    return Err(format!("a port is already called '{new}'"));
                }
                if input {
                    def.inputs[i].name = new.clone();
                } else {
                    def.outputs[i].name = new.clone();
                }
                renamed = Some((names[i].clone(), Some(new)));
            }
            PortEdit::Retype(i, ty) => {
                check(i)?;
                if input {
                    def.inputs[i].ty = ty;
                    def.inputs[i].default = Some(InputDefault::zero(ty));
                } else {
                    def.outputs[i].ty = ty;
                }
            }
            PortEdit::MoveUp(i) => {
                check(i)?;
                if i > 0 {
                    if input {
                        def.inputs.swap(i, i - 1);
                    } else {
                        def.outputs.swap(i, i - 1);
                    }
                }
            }
            PortEdit::Remove(i) => {
                check(i)?;
                if input {
                    def.inputs.remove(i);
                } else {
                    def.outputs.remove(i);
                }
                renamed = Some((names[i].clone(), None));
            }
        }
        let mut probe = def.clone();
        probe.graph = Some(crate::nodes::SubgraphDef {
            nodes: vec![crate::nodes::SubgraphNode {
                id: 0,
                kind: crate::nodes::GROUP_OUTPUT.into(),
                params: Default::default(),
                pos: None,
                muted: false,
            }],
            ..Default::default()
        });
        probe.params.clear();
        probe
            .check()
            .map_err(|e| format!("the ports would not be valid: {e}"))?;
        let mut outer_edges = Vec::new();
        if let Some((old, new)) = renamed {
            let follow = |e: &Edge, side_input: bool| -> Option<Option<Edge>> {
                let mut e = e.clone();
                let hit = if side_input {
                    Some(e.from.node) == gin && e.from.port == old
                } else {
                    Some(e.to.node) == gout && e.to.port == old
                };
                if !hit {
                    return None;
                }
                Some(new.as_ref().map(|n| {
                    if side_input {
                        e.from.port = n.clone();
                    } else {
                        e.to.port = n.clone();
                    }
                    e
                }))
            };
            let mut edges = Vec::new();
            for e in &body.edges {
                match follow(e, input) {
                    None => edges.push(e.clone()),
                    Some(Some(moved)) => edges.push(moved),
                    Some(None) => {}
                }
            }
            edges.sort();
            body.edges = edges;
            // The wires outside, to every node of this group, follow too.
            let level = self.inside.last().expect("inside");
            let kind = &level.def.id;
            let instances: BTreeSet<NodeId> = level
                .outer
                .nodes
                .values()
                .filter(|n| &n.kind == kind)
                .map(|n| n.id)
                .collect();
            for e in &level.outer.edges {
                let (node, port) = if input {
                    (e.to.node, &e.to.port)
                } else {
                    (e.from.node, &e.from.port)
                };
                if !(instances.contains(&node) && *port == old) {
                    continue;
                }
                let moved = new.as_ref().map(|n| {
                    let mut m = e.clone();
                    if input {
                        m.to.port = n.clone();
                    } else {
                        m.from.port = n.clone();
                    }
                    m
                });
                outer_edges.push((e.clone(), moved));
            }
        }
        self.change_interface(def, body, outer_edges);
        Ok(())
    }

    /// Replaces the current group's definition and body as one undo step inside it; edges of
    /// the graph outside are renamed (`Some`) or removed (`None`).
    fn change_interface(
        &mut self,
        def: NodeDef,
        body: Graph,
        outer_edges: Vec<(Edge, Option<Edge>)>,
    ) {
        let level = self.inside.last_mut().expect("inside a group");
        let old_outer = level.outer.edges.clone();
        for (old, new) in outer_edges {
            level.outer.edges.retain(|x| x != &old);
            level.outer.edges.extend(new);
        }
        level.outer.edges.sort();
        let old_def = std::mem::replace(&mut level.def, def);
        let old_body = std::mem::replace(&mut self.graph, body);
        self.gesture = None;
        self.undo.push(Edit::Interface {
            def: Box::new(old_def),
            body: Box::new(old_body),
            outer_edges: old_outer,
        });
        self.redo.clear();
        self.refresh_registry();
        self.after_change(Change::Topology);
    }

    /// Undo/redo of [`Edit::Interface`]: swaps in `def`, `body` and the outer edges, returns
    /// the edit that swaps them back.
    pub(super) fn swap_interface(
        &mut self,
        def: NodeDef,
        body: Graph,
        outer_edges: Vec<Edge>,
    ) -> Edit {
        let Some(level) = self.inside.last_mut() else {
            return Edit::Interface {
                def: Box::new(def),
                body: Box::new(body),
                outer_edges,
            };
        };
        let old_def = std::mem::replace(&mut level.def, def);
        let old_edges = std::mem::replace(&mut level.outer.edges, outer_edges);
        let old_body = std::mem::replace(&mut self.graph, body);
        self.refresh_registry();
        Edit::Interface {
            def: Box::new(old_def),
            body: Box::new(old_body),
            outer_edges: old_edges,
        }
    }
}

/// Disconnects edges into or out of ports the nodes' types in `reg` do not have (after a
/// group's ports changed).
fn stale_wires(graph: &Graph, reg: &NodeRegistry) -> Vec<Command> {
    let def_of = |id: NodeId| graph.nodes.get(&id).and_then(|n| reg.get(&n.kind));
    graph
        .edges
        .iter()
        .filter(|e| {
            let from = def_of(e.from.node).is_some_and(|d| d.output(&e.from.port).is_none());
            let to = def_of(e.to.node).is_some_and(|d| d.input(&e.to.port).is_none());
            from || to
        })
        .map(|e| Command::Disconnect(e.to.clone()))
        .collect()
}
