//! The app shell: menus, panels (graph in the centre, preview and inspector on the right,
//! status bar below), shortcuts, file dialogs, drag-and-drop, the unsaved-changes prompt,
//! autosave and hot reload. The work itself is [`EditorState`]'s.

use super::error::EditorError;
use super::file_dialog::{DialogMode, DialogRequest, FileDialogs};
use super::graph_view::GraphView;
use super::hot_reload::HotReload;
use super::preview::{GpuExport, Preview};
use super::state::EditorState;
use crate::compile::export::Target;
use crate::graph::{Graph, PortRef};
use eframe::egui;
use eframe::egui_wgpu;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, Receiver};
use std::time::{Duration, Instant};

/// How often unsaved work is written to the recovery file.
pub const AUTOSAVE_INTERVAL: Duration = Duration::from_secs(30);

/// How far (model units, right and down) Duplicate puts the copies from the originals.
pub const DUPLICATE_OFFSET: [f32; 2] = [40.0, 40.0];

/// Something that waits for the unsaved-changes question.
#[derive(Debug, Clone, PartialEq)]
enum Pending {
    Quit,
    New,
    Open(PathBuf),
    OpenDialog,
    /// A shipped preset, by name, as a new unsaved document.
    Preset(String),
}

#[derive(Debug, Clone, PartialEq)]
enum Modal {
    Unsaved(Pending),
    Restore,
    Shortcuts,
    /// Saving would overwrite a shipped preset; then what the save was for.
    SavePreset(Option<Pending>),
}

/// Work a modal button schedules for after the modal is drawn.
type Deferred = Box<dyn FnOnce(&mut EditorApp)>;

/// What a file dialog (native, on its own thread, or built-in) answered.
enum DialogResult {
    Open(PathBuf),
    SaveAs(PathBuf, Option<Pending>),
    ExportShaders(Vec<Target>, PathBuf),
    ExportGpu(GpuExport, PathBuf),
}

/// The editor window's state.
pub struct EditorApp {
    /// The document and everything done to it.
    pub state: EditorState,
    /// The graph view.
    pub view: GraphView,
    /// The preview panel.
    pub preview: Preview,
    /// The "New from preset" page.
    pub start_page: super::start_page::StartPage,
    hot_reload: Option<HotReload>,
    last_autosave: Instant,
    dialog_rx: Receiver<DialogResult>,
    file_dialogs: FileDialogs<DialogResult>,
    modal: Option<Modal>,
    allow_close: bool,
    title: String,
    /// The shipped preset the user chose to overwrite (asked once per file).
    preset_overwrite_ok: Option<PathBuf>,
    /// Time spent in the last frame's UI code, in milliseconds.
    pub frame_ms: f64,
}

impl EditorApp {
    /// An app over `state` in a window drawn by `render_state` (the window's, or a test's;
    /// `None`: no preview; the preview makes a device of its own, see [`Preview::new`]). Offers to restore the recovery file if the last session left one.
    pub fn new(state: EditorState, render_state: Option<egui_wgpu::RenderState>) -> Self {
        let (dialog_tx, dialog_rx) = channel();
        let modal = state.recovery.exists().then_some(Modal::Restore);
        EditorApp {
            state,
            view: GraphView::default(),
            start_page: Default::default(),
            preview: Preview::new(render_state),
            hot_reload: None,
            last_autosave: Instant::now(),
            file_dialogs: FileDialogs::from_env(dialog_tx),
            dialog_rx,
            modal,
            allow_close: false,
            title: String::new(),
            preset_overwrite_ok: None,
            frame_ms: 0.0,
        }
    }

    /// Starts watching `nodes/` and `shaders/` (repaints `ctx` on a change).
    pub fn watch_libraries(&mut self, ctx: &egui::Context) {
        let ctx = ctx.clone();
        let dirs = self.state.config.watched_dirs();
        match HotReload::new(&dirs, move || ctx.request_repaint()) {
            Ok(h) => self.hot_reload = Some(h),
            Err(e) => self.state.report(EditorError::HotReload(e)),
        }
    }

    /// Picks the file dialog from the next one on (the window reads `CASCADES_FILE_DIALOG`).
    pub fn set_file_dialog_mode(&mut self, mode: DialogMode) {
        self.file_dialogs.set_mode(mode);
    }

    /// Whether the built-in file dialog is showing.
    pub fn shows_file_dialog(&self) -> bool {
        self.file_dialogs.builtin().is_some()
    }

    /// Whether the restore-after-crash question is showing.
    pub fn offers_restore(&self) -> bool {
        self.modal == Some(Modal::Restore)
    }

    /// Whether the unsaved-changes question is showing.
    pub fn asks_unsaved(&self) -> bool {
        matches!(self.modal, Some(Modal::Unsaved(_)))
    }

    /// Whether the "save over a shipped preset?" question is showing.
    pub fn asks_save_preset(&self) -> bool {
        matches!(self.modal, Some(Modal::SavePreset(_)))
    }

    /// Whether the preview or the node thumbnails have work under way (more frames are
    /// needed).
    pub fn busy(&self) -> bool {
        self.preview.busy() || self.view.thumbnails.busy()
    }

    /// One frame of the whole window.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let t0 = Instant::now();
        let ctx = ui.ctx().clone();
        self.background_work(&ctx);
        self.preview.start_builds(&mut self.state);
        self.handle_close_request(&ctx);
        self.handle_dropped_files(&ctx);
        self.shortcuts(&ctx);
        let held = ctx.input(|i| i.pointer.any_down());
        if !held {
            self.state.end_gesture();
        }
        self.preview.pointer_held = held;

        egui::Panel::top("menu").show(ui, |ui| {
            egui::MenuBar::new().ui(ui, |ui| self.menu_ui(ui));
        });
        egui::Panel::bottom("status").show(ui, |ui| self.status_ui(ui));
        egui::Panel::right("side")
            .resizable(true)
            .default_size(420.0)
            .min_size(280.0)
            .show(ui, |ui| {
                let h = (ui.available_height() * 0.5).max(160.0);
                egui::Panel::top("preview")
                    .resizable(true)
                    .default_size(h)
                    .min_size(120.0)
                    .show(ui, |ui| self.preview.ui(ui, &self.state));
                egui::CentralPanel::default()
                    .show(ui, |ui| super::inspector::ui(ui, &mut self.state));
            });
        egui::CentralPanel::no_frame().show(ui, |ui| {
            self.view.ui(ui, &mut self.state);
            // Every edit of this frame is in: bring the GPU up to date and redraw the picture
            // before egui paints the frame. On a software adapter the preview and the node
            // thumbnails take turns with the cores: a new thumbnail stage is built once the
            // preview has its new rock, and the preview's water and swarm wait while the
            // thumbnails build, run their grid or make their pictures (a frame of the grid with
            // a picture beside it took 1.5-2 times an idle one).
            let progressive = self.preview.progressive();
            self.preview.others_busy = self.view.thumbnails.busy();
            self.preview
                .update(&mut self.state, t0.elapsed().as_secs_f64() * 1e3);
            let gpu = self
                .preview
                .gpu_context()
                .map(|c| (c, self.preview.stats.device_resets));
            let defer_builds = progressive && self.preview.busy();
            self.view
                .thumbnails
                .update(ui.ctx(), &mut self.state, gpu, progressive, defer_builds);
            if self.busy() || self.preview.animating() {
                ui.ctx().request_repaint();
            }
            // A refused connection or a saved file: say so where the user is looking.
            if let Some(n) = self.state.current_notice() {
                let r = ui.max_rect();
                egui::Area::new(egui::Id::new("notice"))
                    .fixed_pos(r.left_bottom() + egui::vec2(12.0, -40.0))
                    .order(egui::Order::Foreground)
                    .interactable(false)
                    .show(ui.ctx(), |ui| {
                        egui::Frame::popup(ui.style()).show(ui, |ui| ui.label(n.to_owned()));
                    });
            }
        });

        self.modal_ui(&ctx);
        let thumbs = self.state.config.state_dir.join("thumbnails");
        let st = &self.state;
        if let Some(name) = self.start_page.ui(&ctx, &st.registry, &st.shaders, &thumbs) {
            self.request(&ctx, Pending::Preset(name));
        }
        if let Some(n) = self.file_dialogs.ui(&ctx) {
            self.state.notify(n);
        }
        self.update_title(&ctx);
        self.frame_ms = t0.elapsed().as_secs_f64() * 1e3;
    }

    fn background_work(&mut self, ctx: &egui::Context) {
        while let Ok(r) = self.dialog_rx.try_recv() {
            match r {
                DialogResult::Open(p) => {
                    if let Err(e) = self.state.open(&p) {
                        self.state.report(e);
                    }
                    self.view.request_frame_all();
                }
                DialogResult::SaveAs(p, then) => match self.state.save_as(&p) {
                    Ok(()) => {
                        if let Some(then) = then {
                            self.proceed(ctx, then);
                        }
                    }
                    Err(e) => self.state.report(e),
                },
                DialogResult::ExportShaders(targets, dir) => {
                    if let Err(e) = self.state.export_shaders(&targets, &dir) {
                        self.state.report(e);
                    }
                }
                DialogResult::ExportGpu(kind, path) => {
                    self.preview.export(&mut self.state, kind, path);
                }
            }
        }
        if let Some(h) = &mut self.hot_reload {
            let (due, wait) = h.poll();
            if due {
                self.state.reload_library();
            } else if let Some(w) = wait {
                ctx.request_repaint_after(w);
            }
        }
        self.preview.poll_export(&mut self.state);
        if self.preview.progress().is_some() {
            ctx.request_repaint_after(Duration::from_millis(100));
        }
        if self.last_autosave.elapsed() >= AUTOSAVE_INTERVAL {
            self.state.autosave();
            self.last_autosave = Instant::now();
        }
        ctx.request_repaint_after(AUTOSAVE_INTERVAL);
    }

    fn handle_close_request(&mut self, ctx: &egui::Context) {
        if ctx.input(|i| i.viewport().close_requested()) && !self.allow_close {
            if self.state.dirty {
                ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
                self.modal = Some(Modal::Unsaved(Pending::Quit));
            } else {
                self.state.recovery.clear();
            }
        }
    }

    fn handle_dropped_files(&mut self, ctx: &egui::Context) {
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .filter_map(|f| f.path.clone())
                .collect()
        });
        if let Some(p) = dropped
            .into_iter()
            .find(|p| p.extension().is_some_and(|e| e == "ron"))
        {
            self.request(ctx, Pending::Open(p));
        }
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        use egui::{Key, KeyboardShortcut as Sc, Modifiers as M};
        let typing = ctx.egui_wants_keyboard_input();
        let pressed = |m: M, k: Key| ctx.input_mut(|i| i.consume_shortcut(&Sc::new(m, k)));
        if pressed(M::COMMAND | M::SHIFT, Key::S) {
            self.save_as_dialog(ctx, None);
        } else if pressed(M::COMMAND, Key::S) {
            self.save(ctx, None);
        }
        if pressed(M::COMMAND, Key::O) {
            self.request(ctx, Pending::OpenDialog);
        }
        if pressed(M::COMMAND, Key::N) {
            self.request(ctx, Pending::New);
        }
        if pressed(M::COMMAND, Key::Q) {
            self.request(ctx, Pending::Quit);
        }
        if !typing {
            if pressed(M::COMMAND | M::SHIFT, Key::Z) || pressed(M::COMMAND, Key::Y) {
                self.state.redo();
            } else if pressed(M::COMMAND, Key::Z) {
                self.state.undo();
            }
            self.clipboard_shortcuts(ctx);
            if pressed(M::COMMAND, Key::D) || pressed(M::SHIFT, Key::D) {
                self.duplicate();
            }
            // Tab opens or leaves a group when there is one to open or leave (here, before
            // any widget: egui would move the keyboard focus with it).
            if self.view.can_toggle_group(&self.state) && pressed(M::NONE, Key::Tab) {
                ctx.memory_mut(|m| m.move_focus(egui::FocusDirection::None));
                self.view.toggle_group(&mut self.state);
            }
        }
    }

    /// Ctrl+C / Ctrl+X / Ctrl+V: egui-winit turns them into these events and fills `Paste`
    /// from the system clipboard; `copy_text` writes it.
    fn clipboard_shortcuts(&mut self, ctx: &egui::Context) {
        let events = ctx.input(|i| i.events.clone());
        for event in events {
            match event {
                egui::Event::Copy => {
                    if let Some(text) = self.state.copy_selection() {
                        ctx.copy_text(text);
                    }
                }
                egui::Event::Cut => match self.state.cut_selection() {
                    Ok(Some(text)) => ctx.copy_text(text),
                    Ok(None) => {}
                    Err(e) => self.state.report(e),
                },
                egui::Event::Paste(text) => {
                    let at = self.paste_pos(ctx);
                    self.state.paste(&text, at);
                }
                _ => {}
            }
        }
    }

    /// Where pasted nodes land: the pointer when it is over the graph, else the view's centre.
    fn paste_pos(&self, ctx: &egui::Context) -> [f32; 2] {
        let rect = self.view.rect();
        match ctx.pointer_latest_pos() {
            Some(p) if rect.contains(p) => self.view.model_pos(p),
            _ => self.view.model_pos(rect.center()),
        }
    }

    /// Ctrl+D / Shift+D: the copies land down and to the right of the originals, selected,
    /// and follow the pointer until a click places them (Esc leaves them there).
    fn duplicate(&mut self) {
        match self.state.duplicate_selection(DUPLICATE_OFFSET) {
            Ok(ids) => self.view.grab(ids),
            Err(e) => self.state.report(e),
        }
    }

    /// Does `p` now, or first asks about unsaved changes.
    fn request(&mut self, ctx: &egui::Context, p: Pending) {
        if self.state.dirty {
            self.modal = Some(Modal::Unsaved(p));
        } else {
            self.proceed(ctx, p);
        }
    }

    fn proceed(&mut self, ctx: &egui::Context, p: Pending) {
        match p {
            Pending::Quit => {
                self.allow_close = true;
                if !self.state.dirty {
                    self.state.recovery.clear();
                }
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
            Pending::New => {
                self.state.set_document(new_graph(), None);
                self.view.request_frame_all();
            }
            Pending::Open(path) => match self.state.open(&path) {
                Ok(()) => self.view.request_frame_all(),
                Err(e) => self.state.report(e),
            },
            Pending::Preset(name) => match crate::load_graph(&crate::preset_arg(&name)) {
                Ok(g) => {
                    self.state.set_preset(&name, g);
                    self.view.request_frame_all();
                }
                Err(e) => self.state.notify(format!("cannot open preset {name}: {e}")),
            },
            Pending::OpenDialog => {
                let ask = DialogRequest::open("Open graph", self.start_dir())
                    .filter("Cascades graph", &["ron"])
                    .recent_dirs(self.recent_dirs());
                self.file_dialogs.open(ctx, ask, DialogResult::Open);
            }
        }
    }

    /// The folders of the recently used files, newest first (the built-in dialog offers them).
    fn recent_dirs(&self) -> Vec<PathBuf> {
        self.state
            .recent
            .paths
            .iter()
            .filter_map(|p| p.parent().map(Path::to_path_buf))
            .collect()
    }

    fn start_dir(&self) -> PathBuf {
        self.state
            .path
            .as_ref()
            .and_then(|p| p.parent())
            .map(|p| p.to_owned())
            .unwrap_or_else(super::default_graph_dir)
    }

    fn save(&mut self, ctx: &egui::Context, then: Option<Pending>) {
        if self.state.is_shipped_preset() && self.preset_overwrite_ok != self.state.path {
            self.modal = Some(Modal::SavePreset(then));
            return;
        }
        match self.state.save() {
            Ok(true) => {
                if let Some(then) = then {
                    self.proceed(ctx, then);
                }
            }
            Ok(false) => self.save_as_dialog(ctx, then),
            // The old file is untouched.
            Err(e) => self.state.report(e),
        }
    }

    fn save_as_dialog(&mut self, ctx: &egui::Context, then: Option<Pending>) {
        let name = format!("{}.ron", self.state.file_stem());
        let ask = DialogRequest::save("Save graph as", self.start_dir(), name)
            .filter("Cascades graph", &["ron"])
            .recent_dirs(self.recent_dirs());
        self.file_dialogs
            .open(ctx, ask, move |p| DialogResult::SaveAs(p, then));
    }

    fn export_dialog(&mut self, ctx: &egui::Context, targets: Vec<Target>) {
        let ask = DialogRequest::folder("Export shaders to folder", self.start_dir())
            .recent_dirs(self.recent_dirs());
        self.file_dialogs
            .open(ctx, ask, move |p| DialogResult::ExportShaders(targets, p));
    }

    fn gpu_export_dialog(&mut self, ctx: &egui::Context, kind: GpuExport) {
        let exts = kind.extensions();
        let name = format!("{}.{}", self.state.file_stem(), exts[0]);
        let ask = DialogRequest::save(format!("Export {}", kind.label()), self.start_dir(), name)
            .filter(kind.label(), exts)
            .recent_dirs(self.recent_dirs());
        self.file_dialogs
            .open(ctx, ask, move |p| DialogResult::ExportGpu(kind, p));
    }

    fn menu_ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        ui.menu_button("File", |ui| {
            if ui
                .add(egui::Button::new("New").shortcut_text("Ctrl+N"))
                .clicked()
            {
                self.request(&ctx, Pending::New);
            }
            if ui
                .add(egui::Button::new("Open…").shortcut_text("Ctrl+O"))
                .clicked()
            {
                self.request(&ctx, Pending::OpenDialog);
            }
            if ui.button("New from preset…").clicked() {
                self.start_page.show();
            }
            ui.menu_button("Open Preset", |ui| {
                let thumbs = self.state.config.state_dir.join("thumbnails");
                let st = &self.state;
                let picked = self
                    .start_page
                    .preset_menu(ui, &st.registry, &st.shaders, &thumbs);
                if let Some(name) = picked {
                    self.request(&ctx, Pending::Preset(name));
                    ui.close();
                }
            });
            ui.menu_button("Open Recent", |ui| {
                let recent = self.state.recent.paths.clone();
                if recent.is_empty() {
                    ui.label("(none yet)");
                }
                for p in recent {
                    if ui.button(p.display().to_string()).clicked() {
                        self.request(&ctx, Pending::Open(p));
                    }
                }
            });
            ui.separator();
            if ui
                .add(egui::Button::new("Save").shortcut_text("Ctrl+S"))
                .clicked()
            {
                self.save(&ctx, None);
            }
            if ui
                .add(egui::Button::new("Save As…").shortcut_text("Ctrl+Shift+S"))
                .clicked()
            {
                self.save_as_dialog(&ctx, None);
            }
            ui.separator();
            if ui
                .add(egui::Button::new("Quit").shortcut_text("Ctrl+Q"))
                .clicked()
            {
                self.request(&ctx, Pending::Quit);
            }
        });
        ui.menu_button("Edit", |ui| {
            let undo = egui::Button::new("Undo").shortcut_text("Ctrl+Z");
            if ui.add_enabled(self.state.undo_len() > 0, undo).clicked() {
                self.state.undo();
            }
            let redo = egui::Button::new("Redo").shortcut_text("Ctrl+Shift+Z / Ctrl+Y");
            if ui.add_enabled(self.state.redo_len() > 0, redo).clicked() {
                self.state.redo();
            }
            ui.separator();
            let any = !self.state.selection.is_empty();
            let cut = egui::Button::new("Cut").shortcut_text("Ctrl+X");
            if ui.add_enabled(any, cut).clicked() {
                match self.state.cut_selection() {
                    Ok(Some(text)) => ctx.copy_text(text),
                    Ok(None) => {}
                    Err(e) => self.state.report(e),
                }
            }
            let copy = egui::Button::new("Copy").shortcut_text("Ctrl+C");
            if ui.add_enabled(any, copy).clicked() {
                if let Some(text) = self.state.copy_selection() {
                    ctx.copy_text(text);
                }
            }
            let dup = egui::Button::new("Duplicate").shortcut_text("Ctrl+D / Shift+D");
            if ui.add_enabled(any, dup).clicked() {
                self.duplicate();
            }
            let mute = egui::Button::new("Mute / unmute").shortcut_text("M");
            if ui.add_enabled(any, mute).clicked() {
                self.state.toggle_mute();
            }
            let frame = egui::Button::new("Frame selection").shortcut_text("Ctrl+J");
            if ui.add_enabled(any, frame).clicked() {
                self.state.frame_selection("Frame");
            }
            let group = egui::Button::new("Group").shortcut_text("Ctrl+G");
            if ui.add_enabled(any, group).clicked() {
                if let Err(e) = self.state.group_selection() {
                    self.state.notify(e);
                }
            }
            let ungroup = egui::Button::new("Ungroup").shortcut_text("Ctrl+Alt+G");
            if ui.add_enabled(any, ungroup).clicked() {
                if let Err(e) = self.state.ungroup_selection() {
                    self.state.notify(e);
                }
            }
            let inside = !self.state.levels().is_empty();
            let tab = egui::Button::new(if inside {
                "Open / leave group"
            } else {
                "Open group"
            })
            .shortcut_text("Tab");
            if ui.add_enabled(any || inside, tab).clicked() {
                self.view.toggle_group(&mut self.state);
            }
            let del = egui::Button::new("Delete selected").shortcut_text("Del");
            if ui
                .add_enabled(!self.state.selection.is_empty(), del)
                .clicked()
            {
                let sel = self.state.selection.clone();
                if let Err(e) = self.state.remove_nodes(&sel) {
                    self.state.report(e);
                }
            }
        });
        ui.menu_button("View", |ui| {
            if ui
                .add(egui::Button::new("Frame all").shortcut_text("F"))
                .clicked()
            {
                self.view.request_fit_all();
            }
            if ui.button("Arrange nodes").clicked() {
                if let Err(e) = self.view.arrange(&mut self.state) {
                    self.state.report(e);
                }
            }
            let mut all = self.view.thumbnails.all();
            if ui
                .checkbox(&mut all, "Node thumbnails")
                .on_hover_text(
                    "A small picture of each node's value on its body (T shows or hides the \
                     selected nodes' own)",
                )
                .changed()
            {
                self.view.thumbnails.set_all(all);
            }
            let selected = !self.state.selection.is_empty();
            if ui
                .add_enabled(
                    selected,
                    egui::Button::new("Thumbnails of the selection").shortcut_text("T"),
                )
                .clicked()
            {
                let sel = self.state.selection.clone();
                self.view.thumbnails.toggle_nodes(&sel);
            }
            let previewing = self.state.preview.is_some();
            if ui
                .add_enabled(previewing, egui::Button::new("Preview the Density Output"))
                .clicked()
            {
                self.state.set_preview(None);
            }
            if ui.button("Reset camera").clicked() {
                self.preview.reset_camera();
            }
            if ui.button("Set as default view").clicked() {
                self.preview.set_default_view(&mut self.state);
            }
        });
        ui.menu_button("Export", |ui| {
            ui.menu_button("Shaders", |ui| {
                if ui.button("All targets…").clicked() {
                    self.export_dialog(&ctx, Target::ALL.to_vec());
                }
                ui.separator();
                for t in Target::ALL {
                    if ui
                        .button(format!("{}…", t.to_string().to_uppercase()))
                        .clicked()
                    {
                        self.export_dialog(&ctx, vec![t]);
                    }
                }
            });
            let can = self.preview.can_export();
            for (kind, label) in [
                (GpuExport::Mesh, "Mesh (.glb, .obj, .ply)…"),
                (GpuExport::Volume, "Volume (.npy, .vti)…"),
                (GpuExport::Screenshot, "Screenshot (.png)…"),
            ] {
                if ui.add_enabled(can, egui::Button::new(label)).clicked() {
                    self.gpu_export_dialog(&ctx, kind);
                }
            }
        });
        ui.menu_button("Help", |ui| {
            if ui.button("Keyboard shortcuts").clicked() {
                self.modal = Some(Modal::Shortcuts);
            }
        });
    }

    fn status_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.label(self.preview.status());
            ui.separator();
            if let Some((what, s)) = self.preview.progress() {
                ui.spinner();
                ui.label(format!("exporting {what} ({s:.0} s)"));
                ui.separator();
            }
            ui.label(format!("compile {:.1} ms", self.state.stats.compile_ms));
            ui.separator();
            ui.label(format!("ui {:.1} ms", self.frame_ms));
            ui.separator();
            let nodes = self.state.graph.nodes.len();
            ui.label(format!("{nodes} nodes"));
            if let Some(p) = &self.state.preview {
                ui.separator();
                ui.colored_label(
                    egui::Color32::from_rgb(60, 200, 220),
                    format!(
                        "previewing {} '{}'.{}",
                        p.node,
                        self.state.graph.title(&self.state.registry, p.node),
                        p.port
                    ),
                );
            }
            ui.separator();
            if let Some(n) = self.state.current_notice() {
                ui.label(n.to_owned());
                ui.separator();
            }
            if let Some(e) = &self.state.compile_error {
                ui.colored_label(egui::Color32::LIGHT_RED, first_line(&e.message))
                    .on_hover_text(&e.message);
            } else if let Some(e) = &self.state.last_error {
                let e = e.to_string();
                ui.colored_label(egui::Color32::LIGHT_RED, first_line(&e))
                    .on_hover_text(e);
            }
        });
    }

    fn modal_ui(&mut self, ctx: &egui::Context) {
        let Some(modal) = self.modal.clone() else {
            return;
        };
        let mut close = false;
        let mut then: Option<Deferred> = None;
        egui::Modal::new(egui::Id::new("modal")).show(ctx, |ui| match &modal {
            Modal::Unsaved(p) => {
                ui.heading("Unsaved changes");
                ui.label(format!(
                    "\"{}\" has changes that are not saved.",
                    self.state.file_label()
                ));
                ui.horizontal(|ui| {
                    let p = p.clone();
                    if ui.button("Save").clicked() {
                        let ctx = ctx.clone();
                        then = Some(Box::new(move |app: &mut EditorApp| app.save(&ctx, Some(p))));
                        close = true;
                    } else if ui.button("Don't save").clicked() {
                        let ctx = ctx.clone();
                        let p = modal_pending(&modal);
                        then = Some(Box::new(move |app: &mut EditorApp| {
                            app.state.recovery.clear();
                            app.state.dirty = false;
                            app.proceed(&ctx, p);
                        }));
                        close = true;
                    } else if ui.button("Cancel").clicked() {
                        close = true;
                    }
                });
            }
            Modal::Restore => {
                ui.heading("Restore unsaved work?");
                let when = self
                    .state
                    .recovery
                    .modified()
                    .and_then(|t| t.elapsed().ok())
                    .map_or("earlier".into(), |d| {
                        format!("{} min ago", d.as_secs() / 60)
                    });
                ui.label(format!(
                    "The last session ended with unsaved changes (autosaved {when})."
                ));
                ui.horizontal(|ui| {
                    if ui.button("Restore").clicked() {
                        then = Some(Box::new(|app: &mut EditorApp| {
                            if let Err(e) = app.state.restore_recovery() {
                                app.state.report(e);
                            }
                            app.view.request_frame_all();
                        }));
                        close = true;
                    } else if ui.button("Discard").clicked() {
                        then = Some(Box::new(|app: &mut EditorApp| app.state.recovery.clear()));
                        close = true;
                    }
                });
            }
            Modal::SavePreset(p) => {
                ui.heading("Save over a shipped preset?");
                ui.label(format!(
                    "\"{}\" is a preset shipped with the program (in graphs/). Save your \
                     changes to a file of your own, or overwrite the preset?",
                    self.state.file_label()
                ));
                ui.horizontal(|ui| {
                    let p = p.clone();
                    let ctx = ctx.clone();
                    if ui.button("Save As…").clicked() {
                        then = Some(Box::new(move |app: &mut EditorApp| {
                            app.save_as_dialog(&ctx, p)
                        }));
                        close = true;
                    } else if ui.button("Overwrite").clicked() {
                        then = Some(Box::new(move |app: &mut EditorApp| {
                            app.preset_overwrite_ok = app.state.path.clone();
                            app.save(&ctx, p);
                        }));
                        close = true;
                    } else if ui.button("Cancel").clicked() {
                        close = true;
                    }
                });
            }
            Modal::Shortcuts => {
                ui.heading("Keyboard shortcuts");
                egui::Grid::new("keys").show(ui, |ui| {
                    for (k, what) in super::SHORTCUTS {
                        ui.strong(*k);
                        ui.label(*what);
                        ui.end_row();
                    }
                });
                if ui.button("Close").clicked() {
                    close = true;
                }
            }
        });
        if close {
            self.modal = None;
        }
        if let Some(f) = then {
            f(self);
        }
    }

    /// Answers the restore question (true: restore the autosave).
    pub fn answer_restore(&mut self, restore: bool) {
        if self.modal == Some(Modal::Restore) {
            self.modal = None;
            if restore {
                if let Err(e) = self.state.restore_recovery() {
                    self.state.report(e);
                }
            } else {
                self.state.recovery.clear();
            }
        }
    }

    fn update_title(&mut self, ctx: &egui::Context) {
        let title = format!(
            "Cascades Studio - {}{}",
            self.state.title_label(),
            if self.state.dirty { " *" } else { "" }
        );
        if title != self.title {
            ctx.send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.title = title;
        }
    }

    /// The window title as last set.
    pub fn title(&self) -> &str {
        &self.title
    }

    /// Jumps the preview to `port` (or back to the Density Output).
    pub fn preview_port(&mut self, port: Option<PortRef>) {
        self.state.set_preview(port);
    }
}

fn modal_pending(m: &Modal) -> Pending {
    match m {
        Modal::Unsaved(p) => p.clone(),
        _ => Pending::New,
    }
}

fn first_line(s: &str) -> String {
    let line = s.lines().next().unwrap_or("");
    if line.chars().count() > 140 {
        format!("{}…", line.chars().take(140).collect::<String>())
    } else {
        line.to_owned()
    }
}

/// The graph File > New starts from: a sphere into the Density Output.
pub fn new_graph() -> Graph {
    let mut g = Graph::new("untitled");
    let s = g.add("sphere");
    let o = g.add("density_output");
    if let Some(n) = g.nodes.get_mut(&s) {
        n.pos = Some([0.0, 0.0]);
    }
    if let Some(n) = g.nodes.get_mut(&o) {
        n.pos = Some([260.0, 0.0]);
    }
    g.connect(PortRef::new(s, "d"), PortRef::new(o, "density"));
    g
}

impl eframe::App for EditorApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        EditorApp::ui(self, ui);
    }

    fn on_exit(&mut self) {
        if !self.state.dirty {
            self.state.recovery.clear();
        } else {
            // Quitting with changes the user chose to keep unsaved still leaves them recoverable.
            self.state.autosave();
        }
    }
}
