//! The editor: an eframe app (wgpu renderer) for authoring graphs visually. The only module that
//! uses egui. [`EditorState`] holds the document and every edit, testable without a window or a
//! GPU; [`live_scene::LiveScene`] is the preview's GPU side, testable without a window (neither
//! imports egui); [`EditorApp`] is the window around them; [`graph_view`] is the one file that
//! knows the node-graph widget crate. Errors are [`EditorError`]s, shown by
//! [`EditorState::report`].

mod app;
mod error;
pub mod file_dialog;
pub mod files;
mod frames;
pub mod graph_view;
mod group_panel;
mod hot_reload;
pub mod inspector;
pub mod live_scene;
mod node_edits;
pub mod preview;
mod screenshot;
pub mod start_page;
mod state;
pub mod thumbnails;
pub mod widgets;

pub use app::{new_graph, EditorApp, AUTOSAVE_INTERVAL, DUPLICATE_OFFSET};
pub use error::EditorError;
pub use hot_reload::HotReload;
pub use screenshot::screenshot;
pub use state::{EditorConfig, EditorState, GroupLevel, NodeError, PortEdit, Stats};

use eframe::egui;
use eframe::egui_wgpu;
use std::path::PathBuf;
use std::sync::Arc;

/// The keyboard shortcuts, as shown in Help and the README.
pub const SHORTCUTS: &[(&str, &str)] = &[
    ("Right-click", "add a node (search, categories)"),
    (
        "Drag socket to socket",
        "connect; drag from a connected input to detach",
    ),
    ("Drag on background", "box select"),
    ("Middle-drag / wheel", "pan / zoom the graph"),
    ("F", "frame all nodes"),
    ("Del / Backspace", "delete the selected nodes"),
    (
        "Ctrl+C / Ctrl+X",
        "copy / cut the selected nodes (as graph text, system clipboard)",
    ),
    (
        "Ctrl+V",
        "paste nodes at the pointer (from this or another window, or a text editor)",
    ),
    (
        "Ctrl+D / Shift+D",
        "duplicate the selected nodes: the copies follow the pointer until a click places them (Esc leaves them down-right)",
    ),
    (
        "M",
        "mute / unmute the selected nodes (a muted node passes its first input of each output's type through)",
    ),
    (
        "T",
        "show / hide the thumbnails of the selected nodes (View > Node thumbnails: every node's)",
    ),
    (
        "Ctrl+J",
        "frame the selected nodes (drag the header to move them; double-click renames; right-click: colour, remove)",
    ),
    (
        "Ctrl+G / Ctrl+Alt+G",
        "group the selected nodes into one group node / put a group's nodes back",
    ),
    (
        "Tab",
        "open the selected group node; inside a group, go back out (or click the breadcrumb)",
    ),
    (
        "Shift+right-drag across wires",
        "insert a reroute knot on each wire crossed (or add Layout > Reroute from the finder)",
    ),
    ("Ctrl+Z", "undo"),
    ("Ctrl+Shift+Z / Ctrl+Y", "redo"),
    ("Ctrl+S / Ctrl+Shift+S", "save / save as"),
    ("Ctrl+O / Ctrl+N", "open / new"),
    ("Ctrl+Q", "quit (asks about unsaved changes)"),
    (
        "Preview: drag / right-drag / wheel",
        "orbit / pan / zoom the camera",
    ),
    ("Preview: Shift+wheel / Page Up / Page Down", "travel along Y"),
    (
        "Preview: hold W + click",
        "add a waterfall where the pointer meets the rock",
    ),
    (
        "Preview: drag a waterfall's ring",
        "move the waterfall over the rock",
    ),
    (
        "Preview: Del / Backspace over a ring",
        "remove that waterfall",
    ),
];

/// The name of the preset opened when no graph is named.
pub const DEFAULT_PRESET: &str = "cascades";

/// The graph opened when none is named: `graphs/cascades.ron` of the source tree when running
/// in one, else the shipped preset `@cascades`.
pub fn default_graph() -> crate::GraphSource {
    crate::graph_source(&crate::preset_arg(DEFAULT_PRESET))
}

/// Where file dialogs start when the document has no file: the source tree's `graphs/`, else
/// the current directory (a folder that exists, so a dialog never proposes a missing one).
pub fn default_graph_dir() -> PathBuf {
    crate::source_tree()
        .map(|t| t.join("graphs"))
        .filter(|d| d.is_dir())
        .and_then(|d| std::path::absolute(d).ok())
        .or_else(|| std::env::current_dir().ok())
        .unwrap_or_default()
}

/// `setup` with a device request fit for the GPU scene: the optional features it uses (linear
/// filtering of float volumes, timestamp queries) and the adapter's full limits (the mesh buffers
/// are large). The preview runs on a headless device of its own and falls back to this one
/// (see [`preview`]).
pub fn with_scene_device(setup: egui_wgpu::WgpuSetup) -> egui_wgpu::WgpuSetup {
    match setup {
        egui_wgpu::WgpuSetup::CreateNew(mut new) => {
            new.device_descriptor = Arc::new(|adapter: &wgpu::Adapter| {
                let wanted = wgpu::Features::FLOAT32_FILTERABLE | wgpu::Features::TIMESTAMP_QUERY;
                wgpu::DeviceDescriptor {
                    label: Some("cascades editor"),
                    required_features: adapter.features() & wanted,
                    required_limits: adapter.limits(),
                    ..Default::default()
                }
            });
            egui_wgpu::WgpuSetup::CreateNew(new)
        }
        existing => existing,
    }
}

/// Frame times of the whole window, in milliseconds (see [`measure_frames`]); medians. Each
/// field is a field of `cascades bench --editor`'s JSON line.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct FrameTimes {
    /// Nothing changes but the playing preview: UI and tessellation, the water and swarm
    /// stepped and a new picture.
    pub idle_ms: f64,
    /// The camera orbits: the same, from a new view.
    pub orbit_ms: f64,
    /// The preview paused, nothing changes: UI and tessellation only.
    pub paused_ms: f64,
    /// The preview paused, the camera orbits: plus a new picture (so `idle_ms` less this is
    /// the water's and swarm's step).
    pub paused_orbit_ms: f64,
    /// A param changes: the longest frame until the new mesh is drawn.
    pub param_frame_ms: f64,
    /// A param changes: from the edit until the new mesh is drawn (one frame on a GPU; several
    /// on a software adapter, which rebuilds in pieces).
    pub param_to_mesh_ms: f64,
    /// A param changes: from the edit until a picture first shows the edited rock (the new
    /// mesh: the edit is a typed value's, not a drag's).
    pub param_to_first_mesh_ms: f64,
    /// A param that only the material reads changes (the first of a node of the graph that
    /// does not feed the density; null where there is none): the longest frame until a
    /// picture shows it. Nothing is rebuilt, so one frame.
    pub shading_param_frame_ms: Option<f64>,
    /// The same: from the edit until a picture shows it.
    pub shading_param_to_picture_ms: Option<f64>,
    /// A param is dragged (the pointer held, an edit every frame as a slider moves it): the
    /// median frame (on a software adapter each draws the edit on the coarse rock).
    pub drag_frame_ms: f64,
    /// The compiled graph changes (a node the density reads muted, then unmuted: codegen and
    /// naga in the frame of the edit, the new pipelines built on a thread of their own while
    /// frames go on, then the rebuild): the longest frame until the new mesh is drawn. The
    /// preview's kept pipelines of graphs shown before are let go before each edit, so that
    /// each builds its pipelines.
    pub topology_frame_ms: f64,
    /// The compiled graph changes: from the edit until the new mesh is drawn (every frame until
    /// the new pipelines are in and the rebuild is done).
    pub topology_to_mesh_ms: f64,
    /// The same edit back to a graph shown just before (the node unmuted again, as an undo
    /// does), whose pipelines the preview kept: from the edit until its mesh is drawn (null
    /// where the graph has no node to mute).
    pub topology_back_to_mesh_ms: Option<f64>,
}

/// A param the bench edits (see [`measure_frames`]).
struct Nudged {
    node: crate::graph::NodeId,
    name: String,
    base: Vec<f32>,
    /// What one step of an edit adds to the first component.
    step: f32,
}

/// The node whose muting the bench's topology edit toggles: of the nodes the density reads
/// (not an output), the one whose muting leaves the most nodes in the density and still
/// changes its code, so that the edit recompiles a density of about the graph's size (muting
/// the last Add of a sum drops one term; previewing the port feeding the Density Output, as
/// the bench did before, compiles the same shader where that node passes its input on).
fn node_to_mute(state: &state::EditorState) -> Option<crate::graph::NodeId> {
    use crate::nodes::NodeRole;
    let base = state.compiled.as_ref()?;
    let (doc, reg) = state.compile_input();
    // What the Density Output reads, through the wires (not the material's nodes).
    let role = |id: &crate::graph::NodeId| {
        doc.nodes
            .get(id)
            .and_then(|n| reg.get(&n.kind))
            .map(|d| d.role)
    };
    let outputs = doc.nodes.keys().copied();
    let density = crate::graph::upstream(
        &doc,
        outputs.filter(|id| role(id) == Some(NodeRole::DensityOutput)),
    );
    let mut best: Option<(usize, crate::graph::NodeId)> = None;
    for id in base.live.intersection(&density) {
        let Some(node) = doc.nodes.get(id) else {
            continue;
        };
        if node.muted || role(id).is_none_or(NodeRole::is_output) {
            continue;
        }
        let mut g = (*doc).clone();
        if let Some(n) = g.nodes.get_mut(id) {
            n.muted = true;
        }
        let Ok(c) = crate::compile::compile(&g, reg, &state.shaders) else {
            continue;
        };
        if c.code != base.code && best.is_none_or(|(live, _)| c.live.len() > live) {
            best = Some((c.live.len(), *id));
        }
    }
    let (_, id) = best?;
    log::debug!("editor frames: the topology edit mutes node {id:?}");
    Some(id)
}

/// Runs frames of the whole window at `size` points without a window (UI, tessellation and the
/// preview's GPU work, waited for; egui's own painting is not included). The first frames, which
/// lay out the graph and build the GPU scene, are not counted; each measurement is the median of
/// `runs`.
pub fn measure_frames(app: &mut EditorApp, size: [f32; 2], runs: usize) -> FrameTimes {
    let ctx = egui::Context::default();
    let input = |events| egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(egui::Pos2::ZERO, size.into())),
        events,
        ..Default::default()
    };
    let frame_with = |app: &mut EditorApp, events: Vec<egui::Event>| {
        let t = std::time::Instant::now();
        let out = ctx.run_ui(input(events), |ui| app.ui(ui));
        let _ = ctx.tessellate(out.shapes, out.pixels_per_point);
        let ms = t.elapsed().as_secs_f64() * 1e3;
        // Each frame on its own (`RUST_LOG=cascades=debug`), with the thumbnails' share.
        log::debug!(
            "editor frame: {ms:.2} ms (thumbnails {:.2} ms)",
            app.view.thumbnails.stats.last_update_ms
        );
        ms
    };
    let frame = |app: &mut EditorApp| frame_with(app, Vec::new());
    // Frames until the preview is idle (new pipelines built on their thread, every piece of the
    // rebuild run), the first `edit_ms` longer: the edit's own work, done here before the first
    // frame, which in the window is part of it. (Longest frame, total.)
    // Also when a picture first showed the params of the state (0 if none did).
    let settle = |app: &mut EditorApp, edit_ms: f64| {
        let t = std::time::Instant::now();
        let shown = |app: &EditorApp| {
            let drawn = app.preview.live().map(|l| l.drawn_params());
            drawn == Some(app.state.params_revision)
        };
        let mut longest = frame(app) + edit_ms;
        let mut first_ms = shown(app).then(|| t.elapsed().as_secs_f64() * 1e3 + edit_ms);
        while app.busy() {
            longest = longest.max(frame(app));
            if first_ms.is_none() && shown(app) {
                first_ms = Some(t.elapsed().as_secs_f64() * 1e3 + edit_ms);
            }
        }
        let total_ms = t.elapsed().as_secs_f64() * 1e3 + edit_ms;
        (longest, total_ms, first_ms.unwrap_or(total_ms))
    };
    app.view.request_frame_all();
    for _ in 0..3 {
        settle(app, 0.0);
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(0.0)
    };
    let n = runs.max(1);
    // Nothing changes, then the camera orbits: medians of `n` frames each.
    let still_and_orbiting = |app: &mut EditorApp| {
        let still = median((0..n).map(|_| frame(app)).collect());
        let orbiting = (0..n)
            .map(|_| {
                app.preview.camera.orbit(0.02, 0.0);
                frame(app)
            })
            .collect();
        (still, median(orbiting))
    };
    let (idle_ms, orbit_ms) = still_and_orbiting(app);
    let playing = app.preview.playing;
    app.preview.playing = false;
    let (paused_ms, paused_orbit_ms) = still_and_orbiting(app);
    app.preview.playing = playing;
    // A param of a node of the graph itself: the node, the param's name, its value's
    // components and the step of a nudge of its first (a thousandth, or one for a whole
    // number, downwards where upwards would leave its range).
    let param_of = |app: &EditorApp, id: crate::graph::NodeId, name: &str| {
        let node = app.state.graph.nodes.get(&id)?;
        let def = app.state.registry.get(&node.kind)?;
        let value = node.param(def, name)?;
        let p = def.param(name)?;
        let step = if p.ty == crate::nodes::ParamType::Int {
            1.0
        } else {
            1e-3
        };
        let components = value.components().to_vec();
        let step = if components[0] + 2.0 * step > p.max {
            -step
        } else {
            step
        };
        Some(Nudged {
            node: id,
            name: name.to_owned(),
            base: components,
            step,
        })
    };
    // The first param of the first emitted node of the graph itself, nudged back and forth.
    let param = app.state.compiled.as_ref().and_then(|c| {
        let slot = c.layout.slots.iter().find(|s| s.path.is_empty())?;
        param_of(app, slot.node, &slot.param)
    });
    // The first param of the first node of the graph whose slots the density does not read (a
    // slot of a group node's block stands for the group node and its first param).
    let shading = app.state.compiled.as_ref().and_then(|c| {
        let read = |slot: u32| c.density_slots.iter().any(|r| r.contains(&slot));
        let slot = c.layout.slots.iter().find(|s| !read(s.slot))?;
        let id = slot.path.first().copied().unwrap_or(slot.node);
        let node = app.state.graph.nodes.get(&id)?;
        let first = app.state.registry.get(&node.kind)?.params.first()?;
        param_of(app, id, &first.name)
    });
    // The param at its base value with `steps` of its nudge added to its first component;
    // false when the edit was refused (which would measure frames without a rebuild: said,
    // and the measurement stops).
    let edit = |app: &mut EditorApp, param: &Nudged, steps: f32| {
        let mut v = param.base.clone();
        v[0] += steps * param.step;
        let value = crate::nodes::ParamValue::from_components(&v);
        let refused = app.state.set_param(param.node, &param.name, value).err();
        if let Some(e) = &refused {
            log::warn!("bench: the param edit was refused: {e}");
        }
        refused.is_none()
    };
    // `n` typed edits of `param`, nudged back and forth, each until the preview is idle.
    let typed_edits = |app: &mut EditorApp, param: &Nudged, what| {
        let mut runs = Vec::new();
        for i in 0..n {
            if !edit(app, param, if i % 2 == 0 { 1.0 } else { 0.0 }) {
                break;
            }
            log::debug!("editor frames: {what} {i}");
            runs.push(settle(app, 0.0));
        }
        runs
    };
    let mut param_runs = Vec::new();
    let mut drag_frames = Vec::new();
    if let Some(param) = param {
        param_runs = typed_edits(app, &param, "param edit");
        // The param dragged: the pointer held (over the status bar's empty end) and an edit
        // every frame, as a slider moves it; then released, until the full rock is in.
        let button = |pressed| egui::Event::PointerButton {
            pos: egui::pos2(size[0] - 2.0, size[1] - 2.0),
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: Default::default(),
        };
        frame_with(app, vec![button(true)]);
        for i in 0..n {
            if !edit(app, &param, (i % 2 + 1) as f32) {
                break;
            }
            log::debug!("editor frames: param drag {i}");
            drag_frames.push(frame(app));
        }
        frame_with(app, vec![button(false)]);
        settle(app, 0.0);
        // Back where it was, so that the graph compiles as it did (for the topology edit).
        if edit(app, &param, 0.0) {
            settle(app, 0.0);
        }
    }
    let shading_runs = shading.map_or_else(Vec::new, |param| {
        typed_edits(app, &param, "shading param edit")
    });
    // A topology edit: a node the density depends on muted, then unmuted, in turn, each
    // building its pipelines; then one back to the graph before, with its pipelines kept.
    let mut topo_runs = Vec::new();
    let mut back_runs = Vec::new();
    if let Some(node) = node_to_mute(&app.state) {
        let mute = |app: &mut EditorApp, muted: bool, what: &str| {
            let t = std::time::Instant::now();
            if let Err(e) = app
                .state
                .apply(crate::graph::Command::SetMuted { node, muted })
            {
                log::warn!("bench: the topology edit failed: {e}");
                return None;
            }
            let compile_ms = t.elapsed().as_secs_f64() * 1e3;
            log::debug!("editor frames: {what} (compiled in {compile_ms:.2} ms)");
            Some(settle(app, compile_ms))
        };
        for i in 0..n {
            app.preview.forget_recent_pipelines();
            let Some(run) = mute(app, i % 2 == 0, &format!("topology edit {i}")) else {
                break;
            };
            topo_runs.push(run);
        }
        // Three edits back and forth between the last two graphs, whose pipelines are kept.
        let muted_now = n % 2 == 1;
        for k in 0..3 {
            let what = format!("topology edit back {k}");
            back_runs.extend(mute(app, (k % 2 == 0) != muted_now, &what));
        }
        if let Err(e) = app
            .state
            .apply(crate::graph::Command::SetMuted { node, muted: false })
        {
            log::warn!("bench: unmuting the topology edit's node failed: {e}");
        }
    }
    let pick = |v: &[(f64, f64, f64)], field: usize| {
        median(v.iter().map(|r| [r.0, r.1, r.2][field]).collect())
    };
    FrameTimes {
        idle_ms,
        orbit_ms,
        paused_ms,
        paused_orbit_ms,
        param_frame_ms: pick(&param_runs, 0),
        param_to_mesh_ms: pick(&param_runs, 1),
        param_to_first_mesh_ms: pick(&param_runs, 2),
        shading_param_frame_ms: (!shading_runs.is_empty()).then(|| pick(&shading_runs, 0)),
        shading_param_to_picture_ms: (!shading_runs.is_empty()).then(|| pick(&shading_runs, 1)),
        drag_frame_ms: median(drag_frames),
        topology_frame_ms: pick(&topo_runs, 0),
        topology_to_mesh_ms: pick(&topo_runs, 1),
        topology_back_to_mesh_ms: (!back_runs.is_empty()).then(|| pick(&back_runs, 1)),
    }
}

/// A wgpu device and egui renderer without a window (for measurements and tools), on the best
/// adapter (`WGPU_BACKEND` honoured).
pub fn headless_render_state() -> Result<egui_wgpu::RenderState, String> {
    let setup = with_scene_device(egui_wgpu::WgpuSetup::CreateNew(
        egui_wgpu::WgpuSetupCreateNew::without_display_handle(),
    ));
    let instance = pollster::block_on(setup.new_instance());
    pollster::block_on(egui_wgpu::RenderState::create(
        &egui_wgpu::WgpuConfiguration {
            wgpu_setup: setup,
            ..Default::default()
        },
        &instance,
        None,
        egui_wgpu::RendererOptions::default(),
    ))
    .map_err(|e| e.to_string())
}

/// Opens the editor window on `path` (a file or `@preset`, see [`crate::graph_source`];
/// default [`default_graph`]) and runs until it closes.
pub fn run(path: Option<PathBuf>) -> anyhow::Result<()> {
    // Opened on the default graph: offer the presets too.
    let offer_presets = path.is_none();
    let source = path.map_or_else(default_graph, |p| crate::graph_source(&p));
    let config = EditorConfig::from_env();
    let state = match source {
        crate::GraphSource::File(path) => EditorState::open_startup(config, Some(&path))?,
        crate::GraphSource::Preset(name) => {
            let graph = crate::load_graph(&crate::preset_arg(&name))?;
            let mut state = EditorState::open_startup(config, None)?;
            state.set_preset(&name, graph);
            state
        }
    };
    let title = format!("Cascades Studio - {}", state.file_label());
    let mut viewport = egui::ViewportBuilder::default()
        .with_title(title)
        .with_inner_size([1600.0, 900.0])
        .with_drag_and_drop(true);
    if let Some(icon) = window_icon() {
        viewport = viewport.with_icon(icon);
    }
    let mut options = eframe::NativeOptions {
        viewport,
        ..Default::default()
    };
    options.wgpu_options.wgpu_setup = with_scene_device(options.wgpu_options.wgpu_setup.clone());
    eframe::run_native(
        "Cascades Studio",
        options,
        Box::new(move |cc| {
            // Every command names its adapter on stderr; the editor's is the window's.
            if let Some(rs) = &cc.wgpu_render_state {
                eprintln!(
                    "adapter: {}",
                    crate::gpu::adapter_label(&rs.adapter.get_info())
                );
            }
            let mut app = EditorApp::new(state, cc.wgpu_render_state.clone());
            app.watch_libraries(&cc.egui_ctx);
            app.view.request_frame_all();
            if offer_presets && !app.offers_restore() {
                app.start_page.show();
            }
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the editor window: {e}"))
}

/// The window's icon: `assets/icon.png` (a render of the cascades preset, made by `cascades
/// gallery`), built into the binary.
fn window_icon() -> Option<egui::IconData> {
    let img = image::load_from_memory(include_bytes!("../../assets/icon.png"))
        .ok()?
        .to_rgba8();
    Some(egui::IconData {
        width: img.width(),
        height: img.height(),
        rgba: img.into_raw(),
    })
}
