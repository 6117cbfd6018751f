//! Edit commands. Applying a command returns its inverse, so an undo stack is a stack of the
//! returned commands and redo is applying the inverse's inverse.

use super::{Edge, Frame, Graph, Node, NodeId, PortRef};
use crate::nodes::{NodeDef, ParamValue};

/// One edit of a [`Graph`].
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Insert a node (its id must be free).
    AddNode(Node),
    /// Remove a node and every edge touching it.
    RemoveNode(NodeId),
    /// Add an edge, replacing the edge into the same input if there is one.
    Connect(Edge),
    /// Remove the edge into this input port.
    Disconnect(PortRef),
    /// Set (`Some`) or reset to default (`None`) a param.
    SetParam {
        /// Node.
        node: NodeId,
        /// Param name.
        name: String,
        /// New value.
        value: Option<ParamValue>,
    },
    /// Move a node in the graph view.
    Move {
        /// Node.
        node: NodeId,
        /// New position, or none.
        pos: Option<[f32; 2]>,
    },
    /// Mute (bypass) or unmute a node.
    SetMuted {
        /// Node.
        node: NodeId,
        /// Muted or not.
        muted: bool,
    },
    /// Replace the frames (layout only).
    SetFrames(Vec<Frame>),
    /// Add, replace (`Some`) or remove (`None`) the local group (a graph-defined node type kept
    /// in the graph's file) with this id.
    SetGroup {
        /// The group's type id.
        id: String,
        /// Its new definition.
        def: Option<Box<NodeDef>>,
    },
    /// Several commands as one undo step (applied in order, inverted in reverse order).
    Batch(Vec<Command>),
}

/// A command that does not fit the graph as it is.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EditError {
    /// The node does not exist.
    #[error("node {0} does not exist")]
    NoSuchNode(NodeId),
    /// The id is already taken.
    #[error("node {0} already exists")]
    NodeExists(NodeId),
    /// Nothing is connected to that input.
    #[error("input '{}' of node {} is not connected", .0.port, .0.node)]
    NotConnected(PortRef),
}

impl Command {
    /// Whether this command changes what the compiler would generate (as opposed to param
    /// values or layout only).
    pub fn changes_topology(&self) -> bool {
        match self {
            Command::AddNode(_)
            | Command::RemoveNode(_)
            | Command::Connect(_)
            | Command::Disconnect(_)
            | Command::SetMuted { .. }
            | Command::SetGroup { .. } => true,
            Command::SetParam { .. } | Command::Move { .. } | Command::SetFrames(_) => false,
            Command::Batch(cmds) => cmds.iter().any(Command::changes_topology),
        }
    }
}

impl Graph {
    /// Applies `cmd` and returns the command that undoes it. On error nothing has changed.
    pub fn apply(&mut self, cmd: Command) -> Result<Command, EditError> {
        match cmd {
            Command::AddNode(node) => {
                if self.nodes.contains_key(&node.id) {
                    return Err(EditError::NodeExists(node.id));
                }
                let id = node.id;
                self.next_id = self.next_id.max(id.0 + 1);
                self.nodes.insert(id, node);
                Ok(Command::RemoveNode(id))
            }
            Command::RemoveNode(id) => {
                let node = self.nodes.remove(&id).ok_or(EditError::NoSuchNode(id))?;
                let (gone, kept): (Vec<Edge>, Vec<Edge>) = std::mem::take(&mut self.edges)
                    .into_iter()
                    .partition(|e| e.from.node == id || e.to.node == id);
                self.edges = kept;
                let mut undo = vec![Command::AddNode(node)];
                undo.extend(gone.into_iter().map(Command::Connect));
                Ok(Command::Batch(undo))
            }
            Command::Connect(edge) => {
                for n in [edge.from.node, edge.to.node] {
                    if !self.nodes.contains_key(&n) {
                        return Err(EditError::NoSuchNode(n));
                    }
                }
                let old = self.edge_into(&edge.to).cloned();
                let to = edge.to.clone();
                self.connect(edge.from, edge.to);
                Ok(match old {
                    Some(old) => Command::Connect(old),
                    None => Command::Disconnect(to),
                })
            }
            Command::Disconnect(to) => {
                let i = self
                    .edges
                    .iter()
                    .position(|e| e.to == to)
                    .ok_or(EditError::NotConnected(to))?;
                Ok(Command::Connect(self.edges.remove(i)))
            }
            Command::SetParam { node, name, value } => {
                let n = self
                    .nodes
                    .get_mut(&node)
                    .ok_or(EditError::NoSuchNode(node))?;
                let old = match value {
                    Some(v) => n.params.insert(name.clone(), v),
                    None => n.params.remove(&name),
                };
                Ok(Command::SetParam {
                    node,
                    name,
                    value: old,
                })
            }
            Command::Move { node, pos } => {
                let n = self
                    .nodes
                    .get_mut(&node)
                    .ok_or(EditError::NoSuchNode(node))?;
                let old = std::mem::replace(&mut n.pos, pos);
                Ok(Command::Move { node, pos: old })
            }
            Command::SetMuted { node, muted } => {
                let n = self
                    .nodes
                    .get_mut(&node)
                    .ok_or(EditError::NoSuchNode(node))?;
                let old = std::mem::replace(&mut n.muted, muted);
                Ok(Command::SetMuted { node, muted: old })
            }
            Command::SetFrames(frames) => Ok(Command::SetFrames(std::mem::replace(
                &mut self.frames,
                frames,
            ))),
            Command::SetGroup { id, def } => {
                let at = self.groups.iter().position(|g| g.id == id);
                let old = match (at, def) {
                    (Some(i), Some(def)) => Some(std::mem::replace(&mut self.groups[i], *def)),
                    (Some(i), None) => Some(self.groups.remove(i)),
                    (None, Some(def)) => {
                        self.groups.push(*def);
                        self.groups.sort_by(|a, b| a.id.cmp(&b.id));
                        None
                    }
                    (None, None) => None,
                };
                Ok(Command::SetGroup {
                    id,
                    def: old.map(Box::new),
                })
            }
            Command::Batch(cmds) => {
                let mut undo = Vec::with_capacity(cmds.len());
                for cmd in cmds {
                    match self.apply(cmd) {
                        Ok(inv) => undo.push(inv),
                        Err(e) => {
                            // Roll back what was applied so a failed batch changes nothing.
                            for inv in undo.into_iter().rev() {
                                let _ = self.apply(inv);
                            }
                            return Err(e);
                        }
                    }
                }
                undo.reverse();
                Ok(Command::Batch(undo))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Graph {
        let mut g = Graph::new("t");
        let a = g.add("sphere");
        let b = g.add("density_output");
        g.connect(PortRef::new(a, "d"), PortRef::new(b, "density"));
        g
    }

    #[test]
    fn every_command_undoes() {
        let g0 = sample();
        let (a, b) = (NodeId(0), NodeId(1));
        let cmds = vec![
            Command::AddNode(Node::new(NodeId(7), "box")),
            Command::RemoveNode(a),
            Command::Connect(Edge {
                from: PortRef::new(b, "x"),
                to: PortRef::new(a, "p"),
            }),
            Command::Disconnect(PortRef::new(b, "density")),
            Command::SetParam {
                node: a,
                name: "radius".into(),
                value: Some(ParamValue::Scalar(0.5)),
            },
            Command::Move {
                node: b,
                pos: Some([1.0, 2.0]),
            },
            Command::SetMuted {
                node: a,
                muted: true,
            },
            Command::SetFrames(vec![Frame {
                title: "Rock".into(),
                color: Frame::default_color(),
                nodes: vec![a, b],
            }]),
        ];
        for cmd in cmds {
            let mut g = g0.clone();
            let undo = g.apply(cmd.clone()).unwrap();
            assert_ne!(g, g0, "{cmd:?} changed nothing");
            let redo = g.apply(undo).unwrap();
            let doc = |g: &Graph| (g.nodes.clone(), g.edges.clone(), g.frames.clone());
            assert_eq!(doc(&g), doc(&g0), "{cmd:?}");
            g.apply(redo).unwrap();
            assert!(doc(&g) != doc(&g0), "redo of {cmd:?} restored nothing");
        }
    }

    #[test]
    fn failed_batch_changes_nothing() {
        let mut g = sample();
        let before = g.clone();
        let err = g
            .apply(Command::Batch(vec![
                Command::RemoveNode(NodeId(0)),
                Command::RemoveNode(NodeId(42)),
            ]))
            .unwrap_err();
        assert_eq!(err, EditError::NoSuchNode(NodeId(42)));
        assert_eq!(g.nodes, before.nodes);
        assert_eq!(g.edges, before.edges);
    }

    #[test]
    fn ids_are_not_reused() {
        let mut g = sample();
        g.apply(Command::RemoveNode(NodeId(1))).unwrap();
        assert_eq!(g.next_id(), NodeId(2));
    }
}
