//! The graph view: egui-graph-edit drawing our [`graph::Graph`](crate::graph::Graph). This is the
//! only file that knows the widget crate. The model stays the truth: the widget's graph is a
//! view rebuilt incrementally from the model whenever the model's revision changes, node ids
//! map both ways, and whatever the user does in the widget (add through the finder, connect,
//! disconnect, delete, move, edit a param) comes back as an [`EditorState`] call, which may
//! refuse it (a type mismatch, a cycle) with a reason.

use super::frames::{FrameAction, FrameView};
use super::state::EditorState;
use super::thumbnails::Thumbnails;
use super::widgets::{param_editor, port_color};
use crate::graph::{self, EditError, NodeId, PortRef};
use crate::nodes::{NodeDef, ParamDef, PortType};
use eframe::egui::{self, Color32, Pos2, Vec2};
use egui_graph_edit as ge;
use std::borrow::Cow;
use std::collections::{HashMap, HashSet};
use std::sync::Arc;

type WidgetNodeId = ge::NodeId;

/// A socket: its type and which port it is. The widget only connects sockets whose types
/// compare equal; this type compares equal to every other so that the widget offers every
/// connection and the editor decides, refusing a wrong one with a reason the user can read.
/// The port's identity lets a socket turn red while a wire that it would refuse is dragged.
#[derive(Clone, Debug)]
pub struct SocketType {
    ty: PortType,
    key: PortKey,
}

/// A widget port: its node, whether it is an output, its name.
type PortKey = (WidgetNodeId, bool, Arc<str>);

/// The colour of a socket that would refuse the wire being dragged.
const REFUSED_SOCKET: Color32 = Color32::from_rgb(150, 30, 30);

/// The widget's margin around a node's contents at zoom 1 (`egui_graph_edit`'s node margin):
/// sockets sit this far outside the rows.
const NODE_MARGIN: Vec2 = Vec2::new(15.0, 5.0);

/// The zoom at which node text is the UI's own size (the widget scales the style by its zoom).
const READABLE_ZOOM: f32 = 1.0;

impl PartialEq for SocketType {
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}

impl Eq for SocketType {}

impl ge::DataTypeTrait<ViewCtx> for SocketType {
    fn data_type_color(&self, ctx: &mut ViewCtx) -> Color32 {
        if ctx.refused.contains_key(&self.key) {
            REFUSED_SOCKET
        } else {
            port_color(self.ty)
        }
    }

    fn name(&self) -> Cow<'_, str> {
        Cow::Borrowed(self.ty.name())
    }
}

/// What a widget input row holds: an input port (connections only) or one of the node's params
/// (an inline editor, never a socket).
#[derive(Clone, Debug, Default)]
pub enum SocketValue {
    /// An input port; its doc is the hover text.
    #[default]
    Port,
    /// A param and its current value (copied from the model on every sync).
    Param {
        /// The param's definition (range, type, doc).
        def: Box<ParamDef>,
        /// Current components.
        value: Vec<f32>,
    },
}

/// What the node widgets ask the editor to do.
#[derive(Clone, Debug)]
pub enum ViewResponse {
    /// A param was edited inline.
    SetParam {
        /// The model node.
        node: NodeId,
        /// The param.
        name: String,
        /// New components.
        value: Vec<f32>,
    },
    /// Preview this node's first output (or stop previewing it).
    TogglePreview(NodeId),
}

impl ge::UserResponseTrait for ViewResponse {}

/// Per-frame facts the node widgets draw from, and what they measured while drawing.
#[derive(Debug, Default)]
pub struct ViewCtx {
    error_node: Option<NodeId>,
    error_message: String,
    preview_node: Option<NodeId>,
    /// Muted nodes, with what each passes on (for its label).
    muted: HashMap<NodeId, String>,
    /// The widget's zoom this frame.
    zoom: f32,
    /// While a wire is dragged: the sockets it cannot go to, with the reason.
    refused: HashMap<PortKey, String>,
    /// Where each drawn socket answers the pointer (its row and the socket), in screen points.
    sockets: Vec<(PortKey, egui::Rect)>,
    /// Where each drawn socket is, in screen points (as estimated from its row).
    socket_pos: HashMap<PortKey, Pos2>,
    /// Each node's painted rectangle as last drawn, in screen points.
    node_rects: HashMap<WidgetNodeId, egui::Rect>,
    /// Nodes that show a thumbnail, with its picture once there is one.
    thumbnails: HashMap<NodeId, Option<egui::TextureId>>,
}

impl ViewCtx {
    /// Notes a socket drawn at `socket` beside the row whose label is `label`.
    fn add_socket(&mut self, key: PortKey, socket: Pos2, label: egui::Rect) {
        let reach = egui::Rect::from_center_size(socket, Vec2::splat(24.0 * self.zoom));
        self.socket_pos.insert(key.clone(), socket);
        self.sockets.push((key, reach.union(label)));
    }
}

/// A widget node's data: the model node it shows and its definition.
#[derive(Clone, Debug)]
pub struct NodeView {
    /// The model id (a placeholder until the editor has added the node to the model).
    id: NodeId,
    /// The node type (`None` for an unknown type, shown without ports).
    def: Option<Arc<NodeDef>>,
}

const PLACEHOLDER: NodeId = NodeId(u32::MAX);

/// Whether nodes of this type are reroutes (drawn as a bare knot: no title, no labels).
fn is_reroute(def: &NodeDef) -> bool {
    def.role == crate::nodes::NodeRole::Reroute
}

/// A port row's label: its name, or nothing on a reroute knot (drawn bare).
fn row_label<'a>(node: &NodeView, name: &'a str) -> &'a str {
    if node.def.as_deref().is_some_and(is_reroute) {
        ""
    } else {
        name
    }
}

/// What a muted node passes on, for its label: `a -> out`, or `zero`.
fn muted_label(def: &NodeDef) -> String {
    let passed: Vec<String> = def
        .outputs
        .iter()
        .map(|o| match def.bypass_input(o) {
            Some(i) => format!("{} -> {}", i.name, o.name),
            None => format!("0 -> {}", o.name),
        })
        .collect();
    passed.join(", ")
}

/// Title bar colour per category, like Blender's node headers.
fn category_color(category: &str) -> Color32 {
    match category {
        "basis" => Color32::from_rgb(52, 86, 120),
        "noise" => Color32::from_rgb(110, 70, 30),
        "warp" => Color32::from_rgb(40, 100, 90),
        "math" => Color32::from_rgb(60, 60, 90),
        "input" => Color32::from_rgb(120, 40, 40),
        "shading" => Color32::from_rgb(110, 100, 30),
        "output" => Color32::from_rgb(60, 30, 60),
        _ => Color32::from_rgb(70, 70, 70),
    }
}

/// The side of a node's thumbnail at zoom 1, in points.
const THUMBNAIL_PT: f32 = 64.0;

/// A node's thumbnail, centred on its body: the picture, or a dark square until it comes.
fn thumbnail_ui(ui: &mut egui::Ui, picture: Option<egui::TextureId>, zoom: f32) {
    let side = THUMBNAIL_PT * zoom;
    ui.vertical_centered(|ui| {
        let (rect, response) = ui.allocate_exact_size(Vec2::splat(side), egui::Sense::hover());
        let painter = ui.painter();
        match picture {
            Some(id) => {
                let uv = egui::Rect::from_min_max(Pos2::ZERO, egui::pos2(1.0, 1.0));
                painter.image(id, rect, uv, Color32::WHITE);
            }
            None => {
                painter.rect_filled(rect, 2.0, Color32::from_gray(28));
                painter.text(
                    rect.center(),
                    egui::Align2::CENTER_CENTER,
                    "…",
                    egui::FontId::proportional(14.0 * zoom),
                    Color32::GRAY,
                );
            }
        }
        response.on_hover_text(
            "The node's value on the plane through the middle of the volume (X across, Y up)",
        );
    });
}

impl ge::NodeDataTrait for NodeView {
    type Response = ViewResponse;
    type UserState = ViewCtx;
    type DataType = SocketType;
    type ValueType = SocketValue;

    fn top_bar_ui(
        &self,
        ui: &mut egui::Ui,
        _node_id: WidgetNodeId,
        _graph: &ge::Graph<Self, SocketType, SocketValue>,
        ctx: &mut ViewCtx,
    ) -> Vec<ge::NodeResponse<ViewResponse, Self>> {
        let mut out = Vec::new();
        let Some(def) = self.def.as_ref().filter(|d| !is_reroute(d)) else {
            return out;
        };
        ui.label(egui::RichText::new("?").weak())
            .on_hover_text(format!("{} ({}): {}", def.title, def.id, def.doc));
        if !def.outputs.is_empty() && !def.role.is_output() {
            let on = ctx.preview_node == Some(self.id);
            if ui
                .selectable_label(on, "👁")
                .on_hover_text("Preview this node's field as the rock")
                .clicked()
            {
                out.push(ge::NodeResponse::User(ViewResponse::TogglePreview(self.id)));
            }
        }
        out
    }

    fn bottom_ui(
        &self,
        ui: &mut egui::Ui,
        node_id: WidgetNodeId,
        _graph: &ge::Graph<Self, SocketType, SocketValue>,
        ctx: &mut ViewCtx,
    ) -> Vec<ge::NodeResponse<ViewResponse, Self>> {
        if self.def.is_none() {
            ui.colored_label(Color32::LIGHT_RED, "unknown node type (kept as is)");
        }
        if let Some(passes) = ctx.muted.get(&self.id) {
            ui.colored_label(Color32::from_gray(150), format!("muted: {passes}"))
                .on_hover_text("M unmutes");
        }
        if ctx.error_node == Some(self.id) {
            let short: String = ctx.error_message.chars().take(60).collect();
            ui.colored_label(Color32::from_rgb(255, 120, 120), short)
                .on_hover_text(&ctx.error_message);
        }
        if let Some(picture) = ctx.thumbnails.get(&self.id) {
            thumbnail_ui(ui, *picture, ctx.zoom);
        }
        // The widget paints the node's rounded bottom half a title bar below its contents.
        let margin = NODE_MARGIN * ctx.zoom;
        let mut painted = ui.min_rect().expand2(margin);
        painted.max.y += 0.5 * ui.spacing().interact_size.y + 2.0 * margin.y;
        ctx.node_rects.insert(node_id, painted);
        Vec::new()
    }

    fn output_ui(
        &self,
        ui: &mut egui::Ui,
        node_id: WidgetNodeId,
        _graph: &ge::Graph<Self, SocketType, SocketValue>,
        ctx: &mut ViewCtx,
        param_name: &str,
    ) -> Vec<ge::NodeResponse<ViewResponse, Self>> {
        let doc = self
            .def
            .as_ref()
            .and_then(|d| d.output(param_name))
            .map(|o| format!("{} ({})", o.name, o.ty))
            .unwrap_or_default();
        let label = ui
            .label(row_label(self, param_name))
            .on_hover_text(doc)
            .rect;
        let socket = egui::pos2(label.right() + NODE_MARGIN.x * ctx.zoom, label.center().y);
        ctx.add_socket((node_id, true, param_name.into()), socket, label);
        Vec::new()
    }

    fn titlebar_color(
        &self,
        _ui: &egui::Ui,
        _node_id: WidgetNodeId,
        _graph: &ge::Graph<Self, SocketType, SocketValue>,
        ctx: &mut ViewCtx,
    ) -> Option<Color32> {
        if ctx.error_node == Some(self.id) {
            return Some(Color32::from_rgb(170, 30, 30));
        }
        if ctx.muted.contains_key(&self.id) {
            return Some(Color32::from_gray(48));
        }
        Some(
            self.def
                .as_ref()
                .map_or(Color32::from_rgb(90, 40, 40), |d| {
                    category_color(&d.category)
                }),
        )
    }

    fn border_color(
        &self,
        _ui: &egui::Ui,
        _node_id: WidgetNodeId,
        _graph: &ge::Graph<Self, SocketType, SocketValue>,
        ctx: &mut ViewCtx,
    ) -> Option<Color32> {
        if ctx.error_node == Some(self.id) {
            Some(Color32::from_rgb(230, 40, 40))
        } else if ctx.preview_node == Some(self.id) {
            Some(Color32::from_rgb(60, 200, 220))
        } else {
            None
        }
    }

    fn can_flip(
        &self,
        _node_id: WidgetNodeId,
        _graph: &ge::Graph<Self, SocketType, SocketValue>,
        _ctx: &mut ViewCtx,
    ) -> bool {
        false
    }
}

impl ge::WidgetValueTrait for SocketValue {
    type Response = ViewResponse;
    type UserState = ViewCtx;
    type NodeData = NodeView;

    fn value_widget_connected(
        &mut self,
        param_name: &str,
        node_id: WidgetNodeId,
        ui: &mut egui::Ui,
        ctx: &mut ViewCtx,
        node: &NodeView,
    ) -> Vec<ViewResponse> {
        // The same row as unconnected: the label, its doc and where its socket answers.
        self.value_widget(param_name, node_id, ui, ctx, node)
    }

    fn value_widget(
        &mut self,
        param_name: &str,
        node_id: WidgetNodeId,
        ui: &mut egui::Ui,
        ctx: &mut ViewCtx,
        node: &NodeView,
    ) -> Vec<ViewResponse> {
        match self {
            SocketValue::Port => {
                let doc = node
                    .def
                    .as_ref()
                    .and_then(|d| d.input(param_name))
                    .map(|i| format!("{param_name} ({}): {}", i.ty, i.doc))
                    .unwrap_or_default();
                let label = ui
                    .label(row_label(node, param_name))
                    .on_hover_text(doc)
                    .rect;
                let socket = egui::pos2(
                    ui.max_rect().left() - NODE_MARGIN.x * ctx.zoom,
                    label.center().y,
                );
                ctx.add_socket((node_id, false, param_name.into()), socket, label);
                Vec::new()
            }
            SocketValue::Param { def, value } => {
                ui.label(param_name).on_hover_text(&def.doc);
                // Values in the strong text colour: the widgets' default grey is hard to read
                // on the node body.
                ui.visuals_mut().override_text_color = Some(ui.visuals().strong_text_color());
                if param_editor(ui, def, value) {
                    vec![ViewResponse::SetParam {
                        node: node.id,
                        name: param_name.to_owned(),
                        value: value.clone(),
                    }]
                } else {
                    Vec::new()
                }
            }
        }
    }
}

/// A node type offered by the finder.
#[derive(Clone, Debug)]
pub struct Template(Arc<NodeDef>);

impl ge::NodeTemplateTrait for Template {
    type NodeData = NodeView;
    type DataType = SocketType;
    type ValueType = SocketValue;
    type UserState = ViewCtx;
    type CategoryType = String;

    fn node_finder_label(&self, _ctx: &mut ViewCtx) -> Cow<'_, str> {
        Cow::Borrowed(&self.0.title)
    }

    fn node_finder_categories(&self, _ctx: &mut ViewCtx) -> Vec<String> {
        vec![self.0.category.clone()]
    }

    fn node_graph_label(&self, _ctx: &mut ViewCtx) -> String {
        self.0.title.clone()
    }

    fn user_data(&self, _ctx: &mut ViewCtx) -> NodeView {
        NodeView {
            id: PLACEHOLDER,
            def: Some(self.0.clone()),
        }
    }

    fn build_node(
        &self,
        graph: &mut ge::Graph<NodeView, SocketType, SocketValue>,
        _ctx: &mut ViewCtx,
        node_id: WidgetNodeId,
    ) {
        build_ports(graph, node_id, &self.0, &self.0.input_names(|_| false));
    }
}

/// Adds a widget node's rows: the inputs `inputs` (the type's, or a variadic node's current
/// ones), the params, the outputs.
fn build_ports(
    graph: &mut ge::Graph<NodeView, SocketType, SocketValue>,
    node_id: WidgetNodeId,
    def: &NodeDef,
    inputs: &[String],
) {
    let socket = |ty: PortType, output: bool, name: &str| SocketType {
        ty,
        key: (node_id, output, name.into()),
    };
    for name in inputs {
        let Some(i) = def.input(name) else {
            continue;
        };
        graph.add_input_param(
            node_id,
            name.clone(),
            socket(i.ty, false, name),
            SocketValue::Port,
            ge::InputParamKind::ConnectionOnly,
            true,
        );
    }
    for p in &def.params {
        graph.add_input_param(
            node_id,
            p.name.clone(),
            socket(PortType::Scalar, false, &p.name),
            SocketValue::Param {
                def: Box::new(p.clone()),
                value: p.default.components().to_vec(),
            },
            ge::InputParamKind::ConstantOnly,
            true,
        );
    }
    for o in &def.outputs {
        graph.add_output_param(node_id, o.name.clone(), socket(o.ty, true, &o.name));
    }
}

struct AllTemplates<'a>(&'a [Template]);

impl ge::NodeTemplateIter for AllTemplates<'_> {
    type Item = Template;
    fn all_kinds(&self) -> Vec<Template> {
        self.0.to_vec()
    }
}

type Widget = ge::GraphEditorState<NodeView, SocketType, SocketValue, Template, ViewCtx>;

/// The graph view's own state (the widget, the id maps, the view transform).
pub struct GraphView {
    widget: Widget,
    ctx: ViewCtx,
    to_widget: HashMap<NodeId, WidgetNodeId>,
    to_model: HashMap<WidgetNodeId, NodeId>,
    templates: Vec<Template>,
    defs: HashMap<String, Arc<NodeDef>>,
    synced_revision: Option<u64>,
    synced_registry: Option<u64>,
    /// How many groups deep the view was when last drawn.
    synced_depth: usize,
    /// Widget positions are `model * zoom + offset` (the widget bakes zoom into positions).
    offset: Vec2,
    moved: HashSet<WidgetNodeId>,
    /// The selection a drag started on, so the whole selection moves (the widget clears its
    /// selection on every press).
    drag_group: Option<Vec<WidgetNodeId>>,
    frames: FrameView,
    /// The pointer's path while Shift+right-drag draws across wires (screen points): each
    /// wire it crosses gets a reroute knot when the button is released.
    reroute_stroke: Option<Vec<Pos2>>,
    /// Nodes following the pointer until a click places them (a fresh duplicate), and the
    /// pointer position they last moved with.
    grab: Option<(Vec<NodeId>, Option<Pos2>)>,
    /// Frame the graph for reading (a freshly opened or arranged graph) on the next frame.
    frame_all: bool,
    /// Fit every node into the view, whatever the zoom (`F`), on the next frame.
    fit_all: bool,
    last_rect: egui::Rect,
    /// The nodes' thumbnails (which are shown, their pictures).
    pub thumbnails: Thumbnails,
}

impl Default for GraphView {
    fn default() -> Self {
        GraphView {
            widget: Widget::new(1.0),
            ctx: ViewCtx::default(),
            to_widget: HashMap::new(),
            to_model: HashMap::new(),
            templates: Vec::new(),
            defs: HashMap::new(),
            synced_revision: None,
            synced_registry: None,
            synced_depth: 0,
            offset: Vec2::new(20.0, 20.0),
            moved: HashSet::new(),
            drag_group: None,
            frames: FrameView::default(),
            reroute_stroke: None,
            grab: None,
            frame_all: false,
            fit_all: false,
            last_rect: egui::Rect::NOTHING,
            thumbnails: Thumbnails::default(),
        }
    }
}

impl GraphView {
    /// Asks for the view of a freshly opened or arranged graph on the next frame: every node
    /// if they all fit at a readable zoom (node text at the UI's own size), else the output
    /// nodes and what feeds them at that zoom.
    pub fn request_frame_all(&mut self) {
        self.frame_all = true;
    }

    /// Makes `nodes` follow the pointer until a click places them (one undo step with the edit
    /// that made them, e.g. a duplicate); Esc or a right-click leaves them where they are.
    pub fn grab(&mut self, nodes: Vec<NodeId>) {
        self.grab = (!nodes.is_empty()).then_some((nodes, None));
    }

    /// Whether nodes are following the pointer (see [`Self::grab`]).
    pub fn grabbing(&self) -> bool {
        self.grab.is_some()
    }

    /// Moves grabbed nodes with the pointer; a click places them, Esc or a right-click leaves
    /// them where they were put first. Returns whether the grab took this frame's press.
    fn follow_pointer(&mut self, ui: &egui::Ui, st: &mut EditorState) -> bool {
        let Some((nodes, last)) = self.grab.as_mut() else {
            return false;
        };
        let (pointer, place, cancel) = ui.input(|i| {
            (
                i.pointer.hover_pos(),
                i.pointer.primary_pressed() || i.key_pressed(egui::Key::Enter),
                i.key_pressed(egui::Key::Escape) || i.pointer.secondary_pressed(),
            )
        });
        if let (Some(p), Some(l)) = (pointer, *last) {
            for id in nodes.iter() {
                if let Some(pos) = self
                    .to_widget
                    .get(id)
                    .and_then(|w| self.widget.node_positions.get_mut(*w))
                {
                    *pos += p - l;
                }
            }
        }
        if pointer.is_some() {
            *last = pointer;
        }
        if !(place || cancel) {
            ui.ctx().request_repaint();
            return false;
        }
        let nodes = nodes.clone();
        self.grab = None;
        if place {
            let moves: Vec<(NodeId, [f32; 2])> = nodes
                .iter()
                .filter_map(|id| {
                    let p = self.widget.node_positions.get(*self.to_widget.get(id)?)?;
                    Some((*id, graph::rounded_pos(self.to_model_pos(*p))))
                })
                .collect();
            if let Err(e) = st.move_nodes_with_last(&moves) {
                st.report(e);
            }
        }
        st.selection = nodes;
        self.sync(st);
        place
    }

    /// Asks for every node in view on the next frame, zooming out as far as that takes (`F`).
    pub fn request_fit_all(&mut self) {
        self.fit_all = true;
    }

    /// Each node's rectangle as last drawn, in graph units (ports and param rows included).
    pub fn node_rects(&self) -> Vec<(NodeId, egui::Rect)> {
        let zoom = self.widget.pan_zoom.zoom;
        let mut out: Vec<(NodeId, egui::Rect)> = self
            .ctx
            .node_rects
            .iter()
            .filter_map(|(wid, r)| {
                let id = self.to_model.get(wid)?;
                let min = Pos2::from(self.model_pos(r.min));
                Some((*id, egui::Rect::from_min_size(min, r.size() / zoom)))
            })
            .collect();
        out.sort_by_key(|(id, _)| *id);
        out
    }

    /// The graph position drawn at screen point `screen` (the inverse of [`Self::screen_pos`]).
    pub fn model_pos(&self, screen: Pos2) -> [f32; 2] {
        let w = screen - self.last_rect.min - self.widget.pan_zoom.pan;
        let m = (w - self.offset) / self.widget.pan_zoom.zoom;
        [m.x, m.y]
    }

    /// Lays the graph out in columns, outputs on the right and each node left of what it
    /// feeds, spaced by the nodes' drawn sizes so that none overlaps another (one undo step),
    /// then frames it for reading.
    pub fn arrange(&mut self, st: &mut EditorState) -> Result<(), EditError> {
        let sizes = self.model_sizes(st);
        st.arrange_with(&sizes)?;
        self.sync(st);
        self.frame_all = true;
        Ok(())
    }

    /// Each model node's size in graph units: as drawn, or estimated from its rows when it
    /// has not been drawn yet.
    fn model_sizes(&self, st: &EditorState) -> HashMap<NodeId, [f32; 2]> {
        let zoom = self.widget.pan_zoom.zoom;
        st.graph
            .nodes
            .iter()
            .map(|(id, n)| {
                let drawn = self
                    .to_widget
                    .get(id)
                    .and_then(|w| self.ctx.node_rects.get(w))
                    .map(|r| r.size() / zoom);
                let size = drawn.map_or_else(|| st.estimated_node_size(n), |d| [d.x, d.y]);
                (*id, size)
            })
            .collect()
    }

    /// The widget's zoom factor (1 = graph units are points).
    pub fn zoom(&self) -> f32 {
        self.widget.pan_zoom.zoom
    }

    /// Whether the node finder is open.
    pub fn finder_open(&self) -> bool {
        self.widget.node_finder.is_some()
    }

    /// The screen rectangle of the graph view last frame.
    pub fn rect(&self) -> egui::Rect {
        self.last_rect
    }

    /// Where a model position is drawn on screen (for tests and tooltips).
    pub fn screen_pos(&self, model: [f32; 2]) -> Pos2 {
        let w = Vec2::from(model) * self.widget.pan_zoom.zoom + self.offset;
        self.last_rect.min + self.widget.pan_zoom.pan + w
    }

    fn to_model_pos(&self, p: Pos2) -> [f32; 2] {
        let m = (p.to_vec2() - self.offset) / self.widget.pan_zoom.zoom;
        [m.x, m.y]
    }

    fn to_widget_pos(&self, m: [f32; 2]) -> Pos2 {
        (Vec2::from(m) * self.widget.pan_zoom.zoom + self.offset).to_pos2()
    }

    fn remove_widget_node(&mut self, wid: WidgetNodeId) {
        if self.widget.graph.nodes.contains_key(wid) {
            let _ = self.widget.graph.remove_node(wid);
        }
        self.widget.node_positions.remove(wid);
        self.widget.node_orientations.remove(wid);
        self.widget.node_order.retain(|n| *n != wid);
        self.widget.selected_nodes.retain(|n| *n != wid);
        self.ctx.node_rects.remove(&wid);
        if let Some(id) = self.to_model.remove(&wid) {
            self.to_widget.remove(&id);
        }
    }

    /// Brings the widget in line with the model.
    fn sync(&mut self, st: &EditorState) {
        if self.synced_registry != Some(st.registry_revision) {
            // Node types may have new ports: rebuild every widget node.
            for wid in self.to_model.keys().copied().collect::<Vec<_>>() {
                self.remove_widget_node(wid);
            }
            self.defs = st
                .registry
                .iter()
                .map(|d| (d.id.clone(), Arc::new(d.clone())))
                .collect();
            self.templates = st
                .registry
                .iter()
                .filter_map(|d| self.defs.get(&d.id))
                .map(|d| Template(d.clone()))
                .collect();
            self.synced_registry = Some(st.registry_revision);
        }
        // Nodes the model no longer has.
        let gone: Vec<WidgetNodeId> = self
            .to_model
            .iter()
            .filter(|(_, id)| !st.graph.nodes.contains_key(id))
            .map(|(w, _)| *w)
            .collect();
        for wid in gone {
            self.remove_widget_node(wid);
        }
        let into = st.graph.edges_by_input();
        // Variadic nodes whose inputs grew or shrank: rebuilt below with their new rows.
        let regrown: Vec<WidgetNodeId> = self
            .to_widget
            .iter()
            .filter_map(|(id, wid)| {
                let def = self.defs.get(&st.graph.nodes.get(id)?.kind)?;
                let shown = self.widget.graph.nodes.get(*wid)?.inputs.iter();
                let shown: Vec<&str> = shown
                    .map(|(n, _)| n.as_str())
                    .filter(|n| def.param(n).is_none())
                    .collect();
                (def.variadic && shown != input_names(&into, *id, def)).then_some(*wid)
            })
            .collect();
        for wid in regrown {
            self.remove_widget_node(wid);
        }
        // Widget nodes the model never had (e.g. a finder node the model refused).
        let orphans: Vec<WidgetNodeId> = self
            .widget
            .graph
            .iter_nodes()
            .filter(|w| !self.to_model.contains_key(w))
            .collect();
        for wid in orphans {
            self.remove_widget_node(wid);
        }
        // Nodes the widget lacks.
        for (i, (id, node)) in st.graph.nodes.iter().enumerate() {
            if self.to_widget.contains_key(id) {
                continue;
            }
            let def = self.defs.get(&node.kind).cloned();
            let label = match &def {
                Some(d) if is_reroute(d) => String::new(),
                Some(d) => d.title.clone(),
                None => format!("{} (unknown)", node.kind),
            };
            let data = NodeView { id: *id, def };
            let inputs = data.def.as_ref().map(|d| input_names(&into, *id, d));
            let wid = self.widget.graph.add_node(label, data.clone(), |g, w| {
                if let (Some(d), Some(inputs)) = (&data.def, &inputs) {
                    build_ports(g, w, d, inputs);
                }
            });
            // Nodes without a stored position get a grid slot.
            let fallback = [(i % 6) as f32 * 220.0, (i / 6) as f32 * 160.0];
            let pos = self.to_widget_pos(node.pos.unwrap_or(fallback));
            self.widget.node_positions.insert(wid, pos);
            self.widget
                .node_orientations
                .insert(wid, ge::NodeOrientation::LeftToRight);
            self.widget.node_order.push(wid);
            self.to_widget.insert(*id, wid);
            self.to_model.insert(wid, *id);
        }
        // Param values and positions.
        for (id, wid) in &self.to_widget {
            let Some(node) = st.graph.nodes.get(id) else {
                continue;
            };
            let def = st.registry.get(&node.kind);
            let inputs = self.widget.graph.nodes[*wid].inputs.clone();
            for (name, input) in inputs {
                if let SocketValue::Param { value, .. } = &mut self.widget.graph.inputs[input].value
                {
                    if let Some(v) = def.and_then(|d| node.param(d, &name)) {
                        value.clear();
                        value.extend_from_slice(v.components());
                    }
                }
            }
            if self.moved.is_empty() && self.grab.is_none() {
                if let Some(p) = node.pos {
                    let w = (Vec2::from(p) * self.widget.pan_zoom.zoom + self.offset).to_pos2();
                    self.widget.node_positions.insert(*wid, w);
                }
            }
        }
        // Connections: exactly the model's edges.
        self.widget.graph.connections.clear();
        for e in &st.graph.edges {
            let (Some(fw), Some(tw)) = (
                self.to_widget.get(&e.from.node),
                self.to_widget.get(&e.to.node),
            ) else {
                continue;
            };
            let out = self.widget.graph.nodes[*fw].get_output(&e.from.port);
            let inp = self.widget.graph.nodes[*tw].get_input(&e.to.port);
            if let (Ok(o), Ok(i)) = (out, inp) {
                self.widget.graph.add_connection(o, i);
            }
        }
        // Selection: what the model still has.
        self.widget.selected_nodes = st
            .selection
            .iter()
            .filter_map(|id| self.to_widget.get(id).copied())
            .collect();
        self.synced_revision = Some(st.revision);
    }

    /// Frames the graph: with `fit`, every node at whatever zoom that takes; else at a
    /// readable zoom, every node if they fit, else the output nodes and what feeds them.
    fn frame_now(&mut self, ui: &egui::Ui, st: &EditorState, fit: bool) {
        let rect = ui.max_rect();
        let sizes = self.model_sizes(st);
        let bounds = |ids: &mut dyn Iterator<Item = NodeId>| {
            ids.filter_map(|id| {
                let pos = st.graph.nodes.get(&id)?.pos.or_else(|| {
                    let w = self.to_widget.get(&id)?;
                    Some(self.to_model_pos(*self.widget.node_positions.get(*w)?))
                })?;
                let min = Pos2::from(pos);
                Some(egui::Rect::from_min_size(
                    min,
                    sizes.get(&id).copied()?.into(),
                ))
            })
            .reduce(|a, b| a.union(b))
        };
        let Some(all) = bounds(&mut st.graph.nodes.keys().copied()) else {
            return;
        };
        let room = (rect.size() - Vec2::splat(40.0)).max(Vec2::splat(1.0));
        let fits =
            |r: egui::Rect, zoom: f32| r.width() * zoom <= room.x && r.height() * zoom <= room.y;
        let fit_zoom = (room.x / all.width().max(1.0)).min(room.y / all.height().max(1.0));
        let (target, focus) = if fit {
            (fit_zoom.clamp(0.2, 1.0), all)
        } else if fits(all, READABLE_ZOOM) {
            (READABLE_ZOOM, all)
        } else {
            // The outputs and the nodes that feed them directly: what the graph makes.
            let outputs: HashSet<NodeId> = st
                .graph
                .nodes
                .iter()
                .filter(|(_, n)| st.registry.get(&n.kind).is_some_and(|d| d.role.is_output()))
                .map(|(id, _)| *id)
                .collect();
            let feeders = st
                .graph
                .edges
                .iter()
                .filter(|e| outputs.contains(&e.to.node))
                .map(|e| e.from.node);
            let mut ids = outputs.iter().copied().chain(feeders);
            (READABLE_ZOOM, bounds(&mut ids).unwrap_or(all))
        };
        let z0 = self.widget.pan_zoom.zoom;
        self.widget.zoom(ui, target / z0);
        self.track_zoom(z0);
        let zoom = self.widget.pan_zoom.zoom;
        // Centred where it fits; else its right edge (the outputs) and its top in view.
        let mut at = rect.center();
        let mut anchor = focus.center();
        if focus.width() * zoom > room.x {
            anchor.x = focus.right();
            at.x = rect.right() - 20.0;
        } else {
            at.x = rect.center().x;
        }
        if focus.height() * zoom > room.y {
            anchor.y = focus.top();
            at.y = rect.top() + 20.0;
        } else {
            at.y = rect.center().y;
        }
        let now = self.screen_pos_in(rect, [anchor.x, anchor.y]);
        self.widget.pan_zoom.pan += at.to_vec2() - now.to_vec2();
    }

    /// [`Self::screen_pos`] for a view whose rectangle is `rect`.
    fn screen_pos_in(&self, rect: egui::Rect, model: [f32; 2]) -> Pos2 {
        let w = Vec2::from(model) * self.widget.pan_zoom.zoom + self.offset;
        rect.min + self.widget.pan_zoom.pan + w
    }

    /// Zooms by `factor` keeping the graph point under `pointer` where it is.
    fn zoom_about(&mut self, ui: &egui::Ui, factor: f32, pointer: Pos2) {
        let anchor = self.model_pos(pointer);
        let z0 = self.widget.pan_zoom.zoom;
        self.widget.zoom(ui, factor);
        self.track_zoom(z0);
        let now = self.screen_pos(anchor);
        self.widget.pan_zoom.pan += pointer - now;
    }

    /// While a wire is dragged: every socket at its other end that would refuse it, and why.
    fn refused_sockets(&self, st: &EditorState) -> HashMap<PortKey, String> {
        let mut out = HashMap::new();
        let Some((_, origin)) = self.widget.connection_in_progress else {
            return out;
        };
        let g = &self.widget.graph;
        match origin {
            ge::AnyParameterId::Output(o) => {
                let Some(from) = self.output_ref(o) else {
                    return out;
                };
                for (wid, node) in g.nodes.iter() {
                    for (name, input) in &node.inputs {
                        let is_port = g
                            .inputs
                            .get(*input)
                            .is_some_and(|i| matches!(i.value, SocketValue::Port));
                        let Some(to) = self.input_ref(*input).filter(|_| is_port) else {
                            continue;
                        };
                        if let Some(why) = st.connection_problem(&from, &to) {
                            out.insert((wid, false, name.as_str().into()), why);
                        }
                    }
                }
            }
            ge::AnyParameterId::Input(i) => {
                let Some(to) = self.input_ref(i) else {
                    return out;
                };
                for (wid, node) in g.nodes.iter() {
                    for (name, output) in &node.outputs {
                        let Some(from) = self.output_ref(*output) else {
                            continue;
                        };
                        if let Some(why) = st.connection_problem(&from, &to) {
                            out.insert((wid, true, name.as_str().into()), why);
                        }
                    }
                }
            }
        }
        out
    }

    /// Updates the model-to-widget transform after the widget zoomed from `z0`.
    fn track_zoom(&mut self, z0: f32) {
        let z1 = self.widget.pan_zoom.zoom;
        if z1 != z0 {
            let d = z1 / z0;
            let h = self.widget.pan_zoom.clip_rect.size() / 2.0;
            let pan = self.widget.pan_zoom.pan;
            self.offset = (self.offset - h + pan) * d + h - pan;
        }
    }

    /// Draws the graph and turns what the user did into editor calls.
    pub fn ui(&mut self, ui: &mut egui::Ui, st: &mut EditorState) {
        if self.synced_depth != st.levels().len() {
            // Into or out of a group: show the whole of the graph now edited.
            self.synced_depth = st.levels().len();
            self.frame_all = true;
        }
        if self.synced_revision != Some(st.revision)
            || self.synced_registry != Some(st.registry_revision)
        {
            self.sync(st);
        }
        self.ctx.error_node = st.compile_error.as_ref().and_then(|e| e.node);
        self.ctx.error_message = st
            .compile_error
            .as_ref()
            .map(|e| e.message.clone())
            .unwrap_or_default();
        self.ctx.preview_node = st.preview.as_ref().map(|p| p.node);
        self.ctx.thumbnails = self
            .thumbnails
            .shown_nodes(st)
            .into_iter()
            .map(|id| (id, self.thumbnails.texture(id)))
            .collect();
        self.ctx.muted = st
            .graph
            .nodes
            .values()
            .filter(|n| n.muted)
            .filter_map(|n| Some((n.id, muted_label(self.defs.get(&n.kind)?))))
            .collect();

        ui.set_clip_rect(ui.max_rect());
        self.last_rect = ui.max_rect();
        let keys_free = !ui.ctx().egui_wants_keyboard_input();
        let hovered = ui.rect_contains_pointer(self.last_rect);
        if keys_free && ui.input(|i| i.key_pressed(egui::Key::F) && i.modifiers.is_none()) {
            self.fit_all = true;
        }
        if (self.frame_all || self.fit_all)
            && !self.to_widget.is_empty()
            && self.last_rect.width() > 50.0
        {
            // Frame by the nodes' drawn sizes: wait a frame for nodes not drawn yet.
            let measured = self
                .to_model
                .keys()
                .all(|w| self.ctx.node_rects.contains_key(w));
            if measured {
                self.frame_now(ui, st, self.fit_all);
                self.frame_all = false;
                self.fit_all = false;
            } else {
                ui.ctx().request_repaint();
            }
        }
        // The wheel zooms about the pointer (the widget would zoom about the view's centre).
        if hovered && self.widget.node_finder.is_none() {
            let wheel = ui.input(|i| i.smooth_scroll_delta.y);
            let pointer = ui.input(|i| i.pointer.hover_pos());
            if let (true, Some(p)) = (wheel != 0.0, pointer) {
                ui.ctx().input_mut(|i| i.smooth_scroll_delta = Vec2::ZERO);
                self.zoom_about(ui, (wheel * 0.002).exp(), p);
            }
        }
        if keys_free
            && (hovered || !st.selection.is_empty())
            && ui.input(|i| i.key_pressed(egui::Key::Delete) || i.key_pressed(egui::Key::Backspace))
        {
            let sel = st.selection.clone();
            if let Err(e) = st.remove_nodes(&sel) {
                st.report(e);
            }
            self.sync(st);
        }

        let placed = self.follow_pointer(ui, st);
        if keys_free
            && (hovered || !st.selection.is_empty())
            && ui.input_mut(|i| i.consume_key(egui::Modifiers::NONE, egui::Key::M))
        {
            st.toggle_mute();
        }
        if keys_free
            && !st.selection.is_empty()
            && ui.input_mut(|i| i.consume_key(egui::Modifiers::NONE, egui::Key::T))
        {
            self.thumbnails.toggle_nodes(&st.selection);
        }
        if keys_free
            && !st.selection.is_empty()
            && ui.input_mut(|i| i.consume_key(egui::Modifiers::COMMAND, egui::Key::J))
        {
            st.frame_selection("Frame");
        }
        self.group_keys(ui, st, keys_free);
        if ui.input(|i| i.pointer.primary_pressed()) {
            self.drag_group =
                (self.widget.selected_nodes.len() > 1).then(|| self.widget.selected_nodes.clone());
        }
        let selected_at_draw = self.widget.selected_nodes.clone();
        self.ctx.zoom = self.widget.pan_zoom.zoom;
        self.ctx.sockets.clear();
        self.ctx.socket_pos.clear();
        self.ctx.refused = self.refused_sockets(st);
        // Frames lie beneath wires, wires beneath nodes: slots painted before the widget's.
        let frames_slot = ui.painter().add(egui::Shape::Noop);
        // The widget paints wires after the nodes, over them; they move to this slot.
        let wires_slot = ui.painter().add(egui::Shape::Noop);
        let z0 = self.widget.pan_zoom.zoom;
        // The widget deselects on any press, even one in the inspector or the preview: a
        // press outside the view keeps the selection (the inspector edits the selected node).
        let pressed_outside = !hovered && ui.input(|i| i.pointer.any_pressed());
        let selected_before = self.widget.selected_nodes.clone();
        let response = self.widget.draw_graph_editor(
            ui,
            AllTemplates(&self.templates),
            &mut self.ctx,
            Vec::new(),
        );
        self.track_zoom(z0);
        if pressed_outside {
            self.widget.selected_nodes = selected_before;
        }
        let wires = wires_beneath_nodes(ui, wires_slot);
        self.frames_ui(ui, st, frames_slot);
        self.reroute_ui(ui, st, &wires);
        self.explain_refusal(ui, st);
        self.breadcrumb_ui(ui, st);
        // A press and its release in one frame (a quick click, or a slow frame): the widget
        // selects the node, then clears the selection for the press; keep the click's.
        if ui.input(|i| i.pointer.any_pressed()) {
            let clicked = response.node_responses.iter().rev().find_map(|r| match r {
                ge::NodeResponse::SelectNode(n) => Some(*n),
                _ => None,
            });
            if let Some(n) = clicked {
                self.widget.selected_nodes = vec![n];
            }
        }

        let mut resync = false;
        let mut deleted: Vec<NodeId> = Vec::new();
        let deleted_widgets: HashSet<WidgetNodeId> = response
            .node_responses
            .iter()
            .filter_map(|r| match r {
                ge::NodeResponse::DeleteNodeFull { node_id, .. } => Some(*node_id),
                _ => None,
            })
            .collect();
        for r in response.node_responses {
            match r {
                ge::NodeResponse::CreatedNode(wid) => {
                    let kind = self.widget.graph.nodes[wid]
                        .user_data
                        .def
                        .as_ref()
                        .map(|d| d.id.clone());
                    let pos = self.to_model_pos(self.widget.node_positions[wid]);
                    match kind.map(|k| st.add_node(&k, pos)) {
                        Some(Ok(id)) => {
                            self.widget.graph.nodes[wid].user_data.id = id;
                            self.to_widget.insert(id, wid);
                            self.to_model.insert(wid, id);
                            st.selection = vec![id];
                            self.widget.selected_nodes = vec![wid];
                        }
                        _ => resync = true,
                    }
                }
                ge::NodeResponse::ConnectEventEnded { output, input } => {
                    if let (Some(from), Some(to)) = (self.output_ref(output), self.input_ref(input))
                    {
                        if let Err(e) = st.connect(from, to) {
                            st.report(e);
                        }
                    }
                    resync = true;
                }
                ge::NodeResponse::DisconnectEvent { output, input } => {
                    let out_node = self.widget.graph.outputs.get(output).map(|o| o.node);
                    let in_node = self.widget.graph.inputs.get(input).map(|i| i.node);
                    let touches_deleted = [out_node, in_node]
                        .iter()
                        .any(|n| n.is_none_or(|n| deleted_widgets.contains(&n)));
                    if !touches_deleted {
                        if let Some(to) = self.input_ref(input) {
                            if let Err(e) = st.disconnect(to) {
                                st.report(e);
                            }
                        }
                    }
                }
                ge::NodeResponse::DeleteNodeFull { node_id, .. } => {
                    if let Some(id) = self.to_model.get(&node_id) {
                        deleted.push(*id);
                    }
                }
                ge::NodeResponse::MoveNode { node, drag_delta } => {
                    self.moved.insert(node);
                    let widget_moved_all =
                        selected_at_draw.contains(&node) && selected_at_draw.len() > 1;
                    if widget_moved_all {
                        self.moved.extend(selected_at_draw.iter().copied());
                    } else if let Some(group) = self.drag_group.clone() {
                        if group.contains(&node) {
                            for n in group.iter().filter(|n| **n != node) {
                                if let Some(p) = self.widget.node_positions.get_mut(*n) {
                                    *p += drag_delta;
                                }
                            }
                            self.moved.extend(group.iter().copied());
                            self.widget.selected_nodes = group;
                        }
                    }
                }
                ge::NodeResponse::User(ViewResponse::SetParam { node, name, value }) => {
                    let value = crate::nodes::ParamValue::from_components(&value);
                    if let Err(e) = st.set_param(node, &name, value) {
                        st.report(e);
                    }
                }
                ge::NodeResponse::User(ViewResponse::TogglePreview(node)) => {
                    toggle_preview(st, node);
                }
                _ => {}
            }
        }
        if !deleted.is_empty() {
            for wid in &deleted_widgets {
                self.remove_widget_node(*wid);
            }
            if let Err(e) = st.remove_nodes(&deleted) {
                st.report(e);
            }
        }
        if let Some(group) = &self.drag_group {
            if self.moved.iter().any(|m| group.contains(m)) {
                // Keep showing the moved group selected (the widget cleared it on press).
                self.widget.selected_nodes = group.clone();
            }
        }
        if !ui.input(|i| i.pointer.primary_down()) {
            self.drag_group = None;
        }
        // Moves become one undo step when the drag ends.
        if !self.moved.is_empty() && !ui.input(|i| i.pointer.primary_down()) {
            let moves: Vec<(NodeId, [f32; 2])> = self
                .moved
                .iter()
                .filter_map(|w| {
                    let id = self.to_model.get(w)?;
                    let p = self.widget.node_positions.get(*w)?;
                    Some((*id, self.to_model_pos(*p)))
                })
                .collect();
            self.moved.clear();
            if let Err(e) = st.move_nodes(&moves) {
                st.report(e);
            }
        }
        if placed {
            // The click that placed a grab keeps the placed nodes selected.
            self.widget.selected_nodes = st
                .selection
                .iter()
                .filter_map(|id| self.to_widget.get(id).copied())
                .collect();
        }
        // The widget owns clicks and box selection; the model learns the result.
        let sel: Vec<NodeId> = self
            .widget
            .selected_nodes
            .iter()
            .filter_map(|w| self.to_model.get(w).copied())
            .collect();
        if sel != st.selection {
            st.selection = sel;
        }
        if resync {
            self.sync(st);
        }
        // Keep the view in step with the model's revision from here on.
        if self.synced_revision != Some(st.revision) && self.moved.is_empty() {
            self.sync(st);
        }
    }

    /// Ctrl+G groups the selection, Ctrl+Alt+G ungroups it (Tab is the app's, see
    /// [`Self::toggle_group`]).
    fn group_keys(&mut self, ui: &egui::Ui, st: &mut EditorState, keys_free: bool) {
        if !keys_free {
            return;
        }
        let ctrl_alt = egui::Modifiers::COMMAND | egui::Modifiers::ALT;
        let selected = !st.selection.is_empty();
        if selected && ui.input_mut(|i| i.consume_key(ctrl_alt, egui::Key::G)) {
            let r = st.ungroup_selection();
            self.after_group_change(st, r);
        } else if selected
            && ui.input_mut(|i| i.consume_key(egui::Modifiers::COMMAND, egui::Key::G))
        {
            let r = st.group_selection().map(|_| ());
            self.after_group_change(st, r);
        }
    }

    /// The selected group node, if the first selected node is one.
    fn selected_group(st: &EditorState) -> Option<NodeId> {
        st.selection.first().copied().filter(|id| {
            st.graph
                .nodes
                .get(id)
                .and_then(|n| st.registry.get(&n.kind))
                .is_some_and(|d| d.is_subgraph())
        })
    }

    /// Whether Tab has a group to open (the selected node) or leave (the one the view is in).
    pub fn can_toggle_group(&self, st: &EditorState) -> bool {
        Self::selected_group(st).is_some() || !st.levels().is_empty()
    }

    /// Tab: into the selected group node, else out of the group the view is in.
    pub fn toggle_group(&mut self, st: &mut EditorState) {
        let group = Self::selected_group(st);
        let r = match group {
            Some(id) => st.enter_group(id),
            None if !st.levels().is_empty() => st.leave_group(),
            None => return,
        };
        self.after_group_change(st, r);
        self.frame_all = true;
    }

    /// After a group edit: report a refusal, resync, and show the model's selection.
    fn after_group_change(&mut self, st: &mut EditorState, r: Result<(), String>) {
        if let Err(e) = r {
            st.notify(e);
        }
        self.sync(st);
        self.widget.selected_nodes = st
            .selection
            .iter()
            .filter_map(|id| self.to_widget.get(id).copied())
            .collect();
    }

    /// Inside a group: the path from the document (`Cascades > Octaves`) at the top left of
    /// the view; a click on a name goes back there.
    fn breadcrumb_ui(&mut self, ui: &egui::Ui, st: &mut EditorState) {
        if st.levels().is_empty() {
            return;
        }
        let crumbs = st.breadcrumb();
        let mut go = None;
        egui::Area::new(ui.id().with("breadcrumb"))
            .fixed_pos(self.last_rect.min + Vec2::new(8.0, 8.0))
            .order(egui::Order::Foreground)
            .show(ui.ctx(), |ui| {
                egui::Frame::popup(ui.style()).show(ui, |ui| {
                    ui.horizontal(|ui| {
                        let last = crumbs.len() - 1;
                        for (i, c) in crumbs.iter().enumerate() {
                            if i == last {
                                ui.strong(c);
                            } else {
                                if ui
                                    .link(c)
                                    .on_hover_text("Back to here (Tab goes up one)")
                                    .clicked()
                                {
                                    go = Some(i);
                                }
                                ui.label("›");
                            }
                        }
                    });
                });
            });
        if let Some(depth) = go {
            let r = st.leave_to(depth);
            self.after_group_change(st, r);
            self.frame_all = true;
        }
    }

    /// Shift+right-drag: draws the stroke and, on release, puts a reroute knot on every wire
    /// it crossed (one undo step). The widget opens its node finder on any right release;
    /// after a stroke that finder is closed again.
    fn reroute_ui(&mut self, ui: &egui::Ui, st: &mut EditorState, wires: &[[Pos2; 4]]) {
        let (pointer, shift, pressed, down) = ui.input(|i| {
            (
                i.pointer.hover_pos(),
                i.modifiers.shift,
                i.pointer.secondary_pressed(),
                i.pointer.secondary_down(),
            )
        });
        let inside = pointer.filter(|p| self.last_rect.contains(*p));
        if let (true, true, Some(p)) = (pressed, shift, inside) {
            self.reroute_stroke = Some(vec![p]);
        }
        let Some(stroke) = self.reroute_stroke.as_mut() else {
            return;
        };
        if let Some(p) = pointer {
            if stroke.last().is_none_or(|l| l.distance(p) > 2.0) {
                stroke.push(p);
            }
        }
        if down {
            let dash = egui::Stroke::new(1.5, Color32::from_gray(220));
            ui.painter()
                .extend(egui::Shape::dashed_line(stroke, dash, 6.0, 4.0));
            ui.ctx().request_repaint();
            return;
        }
        let stroke = self.reroute_stroke.take().unwrap_or_default();
        self.widget.node_finder = None;
        if stroke.len() < 2 {
            return;
        }
        let mut crossed = Vec::new();
        for curve in wires {
            if let Some(p) = stroke_crossing(&stroke, curve) {
                if let Some(edge) = self.edge_of_wire(st, curve) {
                    if !crossed.iter().any(|(e, _)| *e == edge) {
                        crossed.push((edge, self.model_pos(p)));
                    }
                }
            }
        }
        if !crossed.is_empty() {
            st.insert_reroutes(&crossed);
            self.sync(st);
        }
    }

    /// The model edge a drawn wire shows: the edge whose two sockets lie nearest the wire's
    /// ends.
    fn edge_of_wire(&self, st: &EditorState, curve: &[Pos2; 4]) -> Option<graph::Edge> {
        let socket = |node: NodeId, output: bool, port: &str| {
            let w = *self.to_widget.get(&node)?;
            self.ctx
                .socket_pos
                .get(&(w, output, Arc::<str>::from(port)))
                .copied()
        };
        let reach = 40.0 * self.widget.pan_zoom.zoom.max(0.5);
        st.graph
            .edges
            .iter()
            .filter_map(|e| {
                let from = socket(e.from.node, true, &e.from.port)?;
                let to = socket(e.to.node, false, &e.to.port)?;
                let d = from.distance(curve[0]) + to.distance(curve[3]);
                (d < reach).then_some((d, e))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, e)| e.clone())
    }

    /// Draws the frames behind the nodes and applies what was done to their headers.
    fn frames_ui(&mut self, ui: &mut egui::Ui, st: &mut EditorState, slot: egui::layers::ShapeIdx) {
        if st.graph.frames.is_empty() {
            return;
        }
        let rects: HashMap<NodeId, egui::Rect> = self
            .ctx
            .node_rects
            .iter()
            .filter_map(|(w, r)| Some((*self.to_model.get(w)?, *r)))
            .collect();
        let zoom = self.widget.pan_zoom.zoom;
        for action in self.frames.ui(ui, slot, &st.graph.frames, &rects, zoom) {
            match action {
                FrameAction::Drag(i, delta) => {
                    for id in st.graph.frames[i].nodes.clone() {
                        if let Some(w) = self.to_widget.get(&id).copied() {
                            if let Some(p) = self.widget.node_positions.get_mut(w) {
                                *p += delta;
                                self.moved.insert(w);
                            }
                        }
                    }
                }
                FrameAction::Select(i) => {
                    st.selection = st.graph.frames[i].nodes.clone();
                    self.widget.selected_nodes = st
                        .selection
                        .iter()
                        .filter_map(|id| self.to_widget.get(id).copied())
                        .collect();
                }
                FrameAction::Rename(i, title) => st.edit_frame(i, |f| f.title = title),
                FrameAction::Recolor(i, color) => st.edit_frame(i, |f| f.color = color),
                FrameAction::Remove(i) => st.remove_frame(i),
            }
        }
    }

    /// While a wire is dragged over a socket that would refuse it, says why on the status line
    /// before the drop.
    fn explain_refusal(&self, ui: &egui::Ui, st: &mut EditorState) {
        if self.widget.connection_in_progress.is_none() || self.ctx.refused.is_empty() {
            return;
        }
        let Some(p) = ui.input(|i| i.pointer.hover_pos()) else {
            return;
        };
        let why = self
            .ctx
            .sockets
            .iter()
            .filter(|(_, reach)| reach.contains(p))
            .find_map(|(key, _)| self.ctx.refused.get(key));
        if let Some(why) = why {
            st.notify(why.clone());
        }
    }

    fn output_ref(&self, output: ge::OutputId) -> Option<PortRef> {
        let o = self.widget.graph.outputs.get(output)?;
        let node = self.widget.graph.nodes.get(o.node)?;
        let name = node.outputs.iter().find(|(_, id)| *id == output)?.0.clone();
        Some(PortRef::new(*self.to_model.get(&o.node)?, name))
    }

    fn input_ref(&self, input: ge::InputId) -> Option<PortRef> {
        let i = self.widget.graph.inputs.get(input)?;
        let node = self.widget.graph.nodes.get(i.node)?;
        let name = node.inputs.iter().find(|(_, id)| *id == input)?.0.clone();
        Some(PortRef::new(*self.to_model.get(&i.node)?, name))
    }
}

/// Moves the wires the widget painted after `slot` (cubic Béziers: nodes have none) into
/// `slot`, painted before the nodes, so that wires run beneath them as in Blender.
/// Returns each wire's Bézier control points (screen points).
fn wires_beneath_nodes(ui: &egui::Ui, slot: egui::layers::ShapeIdx) -> Vec<[Pos2; 4]> {
    let layer = ui.layer_id();
    let clip = ui.clip_rect();
    let mut curves = Vec::new();
    ui.ctx().graphics_mut(|g| {
        let list = g.entry(layer);
        let mut wires = Vec::new();
        for i in slot.0 + 1..list.next_idx().0 {
            list.mutate_shape(egui::layers::ShapeIdx(i), |c| {
                if let egui::Shape::CubicBezier(b) = &c.shape {
                    if !curves.contains(&b.points) {
                        curves.push(b.points);
                    }
                    wires.push(std::mem::replace(&mut c.shape, egui::Shape::Noop));
                }
            });
        }
        list.set(slot, clip, egui::Shape::Vec(wires));
    });
    curves
}

/// Where the polyline `stroke` first crosses the cubic Bézier `curve`, if it does.
fn stroke_crossing(stroke: &[Pos2], curve: &[Pos2; 4]) -> Option<Pos2> {
    const STEPS: usize = 32;
    let at = |t: f32| {
        let u = 1.0 - t;
        let [p0, p1, p2, p3] = curve.map(|p| p.to_vec2());
        (p0 * (u * u * u) + p1 * (3.0 * u * u * t) + p2 * (3.0 * u * t * t) + p3 * (t * t * t))
            .to_pos2()
    };
    let points: Vec<Pos2> = (0..=STEPS).map(|i| at(i as f32 / STEPS as f32)).collect();
    for s in stroke.windows(2) {
        for c in points.windows(2) {
            if let Some(p) = segment_crossing(s[0], s[1], c[0], c[1]) {
                return Some(p);
            }
        }
    }
    None
}

/// The crossing point of segments `a0 a1` and `b0 b1`, if they cross.
fn segment_crossing(a0: Pos2, a1: Pos2, b0: Pos2, b1: Pos2) -> Option<Pos2> {
    let (r, s) = (a1 - a0, b1 - b0);
    let denom = r.x * s.y - r.y * s.x;
    if denom.abs() < 1e-6 {
        return None;
    }
    let q = b0 - a0;
    let t = (q.x * s.y - q.y * s.x) / denom;
    let u = (q.x * r.y - q.y * r.x) / denom;
    ((0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u)).then(|| a0 + r * t)
}

/// The inputs node `id` of type `def` shows (a variadic node's grow with its wires).
fn input_names(into: &Connected<'_>, id: NodeId, def: &NodeDef) -> Vec<String> {
    if !def.variadic {
        return def.input_names(|_| false);
    }
    def.input_names(|name| into.contains_key(&PortRef::new(id, name)))
}

/// The model's edges by the input they feed (one pass, for many lookups).
type Connected<'a> = HashMap<&'a PortRef, &'a graph::Edge>;

/// Previews `node`'s first output, or goes back to the Density Output if it is previewed.
pub fn toggle_preview(st: &mut EditorState, node: NodeId) {
    if st.preview.as_ref().is_some_and(|p| p.node == node) {
        st.set_preview(None);
        return;
    }
    let port = st
        .graph
        .nodes
        .get(&node)
        .and_then(|n| st.registry.get(&n.kind))
        .and_then(|d| d.outputs.first())
        .map(|o| PortRef::new(node, &o.name));
    if port.is_some() {
        st.set_preview(port);
    }
}
