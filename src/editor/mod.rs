//! The editor: an eframe app (wgpu renderer) for authoring graphs visually. The only module that
//! uses egui. [`EditorState`] holds the document and every edit, testable without a window;
//! [`EditorApp`] is the window around it; [`graph_view`] is the one file that knows the
//! node-graph widget crate.

mod app;
pub mod files;
pub mod graph_view;
mod hot_reload;
pub mod inspector;
pub mod preview;
mod state;
pub mod widgets;

pub use app::{new_graph, EditorApp, AUTOSAVE_INTERVAL};
pub use hot_reload::HotReload;
pub use state::{EditorConfig, EditorState, NodeError, Stats};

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
    ("Ctrl+Z", "undo"),
    ("Ctrl+Shift+Z / Ctrl+Y", "redo"),
    ("Ctrl+S / Ctrl+Shift+S", "save / save as"),
    ("Ctrl+O / Ctrl+N", "open / new"),
    ("Ctrl+Q", "quit (asks about unsaved changes)"),
    (
        "Preview: drag / right-drag / wheel",
        "orbit / pan / zoom the camera",
    ),
    ("Preview: Shift+wheel", "travel along Y"),
];

/// The graph opened when none is named: `graphs/cascades.ron` in the data dir.
pub fn default_graph() -> PathBuf {
    crate::data_dir().join("graphs").join("cascades.ron")
}

/// `setup` with a device request fit for the GPU scene: the optional features it uses (linear
/// filtering of float volumes, timestamp queries) and the adapter's full limits (the mesh buffers
/// are large). egui draws with the same device, so the preview is a texture egui samples.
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

/// Runs `frames` frames of the whole window (UI and tessellation, no window, no GPU) at
/// `size` points and returns the median frame time in milliseconds. The first frames, which
/// lay out and frame the graph, are not counted.
pub fn measure_frames(app: &mut EditorApp, size: [f32; 2], frames: usize) -> f64 {
    let ctx = egui::Context::default();
    let input = || egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(egui::Pos2::ZERO, size.into())),
        ..Default::default()
    };
    app.view.request_frame_all();
    for _ in 0..3 {
        let out = ctx.run_ui(input(), |ui| app.ui(ui));
        let _ = ctx.tessellate(out.shapes, out.pixels_per_point);
    }
    let mut times: Vec<f64> = (0..frames.max(1))
        .map(|_| {
            let t = std::time::Instant::now();
            let out = ctx.run_ui(input(), |ui| app.ui(ui));
            let _ = ctx.tessellate(out.shapes, out.pixels_per_point);
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// Opens the editor window on `path` (default [`default_graph`]) and runs until it closes.
pub fn run(path: Option<PathBuf>) -> anyhow::Result<()> {
    let path = path.unwrap_or_else(default_graph);
    let config = EditorConfig::from_env();
    let state = EditorState::open_startup(config, Some(&path)).map_err(anyhow::Error::msg)?;
    let title = format!("Cascades Studio - {}", state.file_label());
    let mut options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title(title)
            .with_inner_size([1600.0, 900.0])
            .with_drag_and_drop(true),
        ..Default::default()
    };
    options.wgpu_options.wgpu_setup = with_scene_device(options.wgpu_options.wgpu_setup.clone());
    eframe::run_native(
        "Cascades Studio",
        options,
        Box::new(move |cc| {
            let mut app = EditorApp::new(state, cc.wgpu_render_state.clone());
            app.watch_libraries(&cc.egui_ctx);
            app.view.request_frame_all();
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the editor window: {e}"))
}
