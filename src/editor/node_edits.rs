//! Editing habits that act on the selection and the wires, beside the basic edits of
//! [`EditorState`]: mute (bypass), frames, reroute knots. Each is one undo step; none needs a
//! window.

use super::state::EditorState;
use crate::graph::{Command, Edge, Frame, Node, PortRef};
use crate::nodes::NodeRole;

impl EditorState {
    /// Mutes the selected nodes, or unmutes them when all are muted already (`M`), as one
    /// undo step. Output nodes cannot be muted: they are left as they are, with a notice.
    pub fn toggle_mute(&mut self) {
        let nodes: Vec<_> = self
            .selection
            .iter()
            .filter_map(|id| self.graph.nodes.get(id))
            .collect();
        let (outputs, mutable): (Vec<_>, Vec<_>) = nodes.into_iter().partition(|n| {
            self.registry
                .get(&n.kind)
                .is_some_and(|d| d.role.is_output())
        });
        let mute = !mutable.iter().all(|n| n.muted);
        let cmds: Vec<Command> = mutable
            .iter()
            .filter(|n| n.muted != mute)
            .map(|n| Command::SetMuted {
                node: n.id,
                muted: mute,
            })
            .collect();
        if let Some(first) = outputs.first() {
            let title = self.graph.title(&self.registry, first.id).to_owned();
            self.notify(format!("{title} cannot be muted: it is the graph's output"));
        }
        if cmds.is_empty() {
            return;
        }
        if let Err(e) = self.apply(Command::Batch(cmds)) {
            self.report(e);
        }
    }

    /// Puts the selected nodes in a new frame titled `title` (`Ctrl+J`), taking them out of
    /// any frame they were in (frames left empty go), as one undo step.
    pub fn frame_selection(&mut self, title: &str) {
        let mut nodes: Vec<_> = self
            .selection
            .iter()
            .copied()
            .filter(|id| self.graph.nodes.contains_key(id))
            .collect();
        if nodes.is_empty() {
            self.notify("select the nodes to frame first");
            return;
        }
        nodes.sort();
        nodes.dedup();
        let mut frames = self.graph.frames.clone();
        for f in &mut frames {
            f.nodes.retain(|n| !nodes.contains(n));
        }
        frames.retain(|f| !f.nodes.is_empty());
        frames.push(Frame {
            title: title.to_owned(),
            color: Frame::default_color(),
            nodes,
        });
        self.set_frames(frames);
    }

    /// Replaces frame `i` with what `f` makes of it (a new title or colour), one undo step.
    pub fn edit_frame(&mut self, i: usize, f: impl FnOnce(&mut Frame)) {
        let mut frames = self.graph.frames.clone();
        if let Some(frame) = frames.get_mut(i) {
            f(frame);
            self.set_frames(frames);
        }
    }

    /// Removes frame `i`; its nodes stay where they are. One undo step.
    pub fn remove_frame(&mut self, i: usize) {
        let mut frames = self.graph.frames.clone();
        if i < frames.len() {
            frames.remove(i);
            self.set_frames(frames);
        }
    }

    fn set_frames(&mut self, frames: Vec<Frame>) {
        if frames != self.graph.frames {
            if let Err(e) = self.apply(Command::SetFrames(frames)) {
                self.report(e);
            }
        }
    }

    /// Puts a reroute knot on each of `wires` (an edge and where, in graph units), as one undo
    /// step: the wire then runs through the knot. The knot's type is the wire's (the reroute
    /// node type of the library whose port has that type). Returns the new knots.
    pub fn insert_reroutes(&mut self, wires: &[(Edge, [f32; 2])]) -> Vec<crate::graph::NodeId> {
        let mut cmds = Vec::new();
        let mut knots = Vec::new();
        for (edge, at) in wires {
            let ty = self
                .graph
                .nodes
                .get(&edge.from.node)
                .and_then(|n| self.registry.get(&n.kind))
                .and_then(|d| d.output(&edge.from.port))
                .map(|o| o.ty);
            let reroute = ty.and_then(|ty| {
                self.registry
                    .iter()
                    .find(|d| d.role == NodeRole::Reroute && d.outputs[0].ty == ty)
            });
            let Some(def) = reroute else {
                let what = ty.map_or("this".to_owned(), |t| t.to_string());
                self.notify(format!(
                    "no reroute node type for {what} wires in the library"
                ));
                continue;
            };
            // Ids are never handed out twice, so reserving them here is safe.
            let id = self.graph.next_id();
            let mut node = Node::new(id, &def.id);
            // The knot is small: centred on the crossing.
            node.pos = Some(crate::graph::rounded_pos([at[0] - 20.0, at[1] - 14.0]));
            cmds.push(Command::AddNode(node));
            cmds.push(Command::Connect(Edge {
                from: edge.from.clone(),
                to: PortRef::new(id, &def.inputs[0].name),
            }));
            cmds.push(Command::Connect(Edge {
                from: PortRef::new(id, &def.outputs[0].name),
                to: edge.to.clone(),
            }));
            knots.push(id);
        }
        if cmds.is_empty() {
            return Vec::new();
        }
        match self.apply(Command::Batch(cmds)) {
            Ok(()) => {
                self.selection = knots.clone();
                knots
            }
            Err(e) => {
                self.report(e);
                Vec::new()
            }
        }
    }
}
