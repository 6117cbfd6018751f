//! The preview panel: the [`LiveScene`]'s picture drawn as an egui texture, the panel's header
//! (volume, Play / Pause, Reset water, Swarm, Add waterfall) and an orbit camera (drag to
//! orbit, right/middle-drag to pan, wheel to zoom, Shift+wheel or Page Up / Page Down to travel along Y, where the
//! rock roams; double-click to reframe). The waterfalls' markers are [`markers`]'s, the
//! Export menu's GPU jobs [`export_jobs`]'s.
//!
//! The frame's order matters for "same frame": the panel paints the texture while the UI is laid
//! out, and [`Preview::update`] runs after every panel has handled its input, so a param edit
//! made anywhere this frame is written to the buffer, the stages re-run and the texture is
//! re-rendered before egui draws the frame.
//!
//! The water and the dragonfly swarm are scene layers drawn after the rock; while the preview
//! plays, both take a step every frame (the water reads the volumes as they are, so it keeps
//! flowing over the rock across param edits and recompiles).
//!
//! The live scene runs on a headless device of its own, not on the window's: the heavy work
//! (a large volume, a long dispatch, a failed allocation) can then lose only the preview's
//! device, which the live scene replaces while the window, the graph and the undo history go
//! on. The price is a copy of each new picture through the CPU into an egui texture (a few MB
//! per frame at most, which the frame already waits for). Without a headless adapter the
//! preview falls back to the window's device (a loss there ends egui's drawing as well; the
//! live scene still moves to a headless device if one appears). The window's device gets the
//! same handlers, so an error there is logged rather than a panic and autosave goes on.

mod export_jobs;
mod markers;
pub mod slice;

pub use super::live_scene::PreviewStats;
pub use export_jobs::GpuExport;

use super::error::EditorError;
use super::live_scene::{self, FrameInputs, GraphInputs, LayerInputs, LiveScene, Outcome};
use super::state::EditorState;
use crate::gpu::water::WaterStats;
use crate::gpu::{Camera, Drawing, GpuContext, Quality, SceneConfig};
use crate::graph::ViewCamera;
use eframe::egui;
use eframe::egui_wgpu;

/// World units the camera travels along Y per point of Shift+wheel scroll.
const TRAVEL_PER_POINT: f32 = 0.004;
/// World units the camera travels along Y per Page Up / Page Down.
const TRAVEL_PER_PAGE: f32 = 0.5;

/// Preview volume sizes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PreviewVolume {
    /// The graph's own dims (what export and `cascades render` use).
    Graph,
    /// The graph's box at a lower resolution with fewer occlusion rays: interactive on a
    /// software adapter.
    Draft,
}

impl PreviewVolume {
    fn label(self) -> &'static str {
        match self {
            PreviewVolume::Graph => "graph volume",
            PreviewVolume::Draft => "draft volume",
        }
    }

    /// The scene configuration for a graph whose own dims are `graph_dims`.
    pub fn config(self, graph_dims: [u32; 3]) -> SceneConfig {
        match self {
            PreviewVolume::Graph => SceneConfig::new(graph_dims),
            PreviewVolume::Draft => live_scene::draft_config(graph_dims),
        }
    }
}

/// The live scene and the egui texture that shows its picture.
struct Gpu {
    live: LiveScene,
    /// The window's device, watched for a loss (reported once).
    window: GpuContext,
    window_lost_reported: bool,
    /// The picture as egui shows it (made on the first frame that has an egui context).
    texture: Option<egui::TextureHandle>,
    /// The live scene's render count when the texture was last filled.
    shown_renders: Option<u64>,
}

/// The preview panel's state.
pub struct Preview {
    /// The camera.
    pub camera: Camera,
    /// Which volume the preview computes.
    pub volume: PreviewVolume,
    /// The live scene's counts and timings as of the last update.
    pub stats: PreviewStats,
    /// Why there is no picture, if there is none.
    pub unavailable: Option<String>,
    /// The adapter's name.
    pub adapter: String,
    /// Render resolution relative to the panel's pixels (lower on software adapters).
    pub render_scale: f32,
    /// Whether the water and the swarm move (the header's Pause / Play).
    pub playing: bool,
    /// Whether the swarm is drawn and stepped (the header's Swarm toggle).
    pub show_swarm: bool,
    /// Whether the window's other GPU work (the node thumbnails') is under way (see
    /// [`FrameInputs::others_busy`]).
    pub others_busy: bool,
    /// Whether the pointer is held this frame, so a param edit is a drag's (see
    /// [`GraphInputs::dragging`]).
    pub pointer_held: bool,
    /// "Add waterfall" mode: a click on the rock adds a waterfall (holding W does the same).
    pub placing: bool,
    /// The slice view below the picture.
    pub slice: slice::SliceView,
    gpu: Option<Gpu>,
    jobs: export_jobs::ExportJobs,
    markers: markers::Markers,
    size_px: [u32; 2],
    framed: bool,
    reset_water: bool,
    picture: egui::Rect,
}

impl Preview {
    /// A preview for a window that draws with wgpu (`render_state`), on a headless device of
    /// its own (see the module doc); none without a wgpu window.
    pub fn new(render_state: Option<egui_wgpu::RenderState>) -> Self {
        let mut p = Preview {
            camera: Camera::framing(glam::Vec3::splat(-1.0), glam::Vec3::splat(1.0)),
            volume: PreviewVolume::Graph,
            stats: PreviewStats::default(),
            unavailable: Some(
                "No preview: no wgpu device (the editor needs the wgpu renderer)".into(),
            ),
            adapter: "no GPU".into(),
            render_scale: 1.0,
            playing: true,
            show_swarm: true,
            others_busy: false,
            pointer_held: false,
            placing: false,
            slice: slice::SliceView::new(),
            gpu: None,
            jobs: Default::default(),
            markers: Default::default(),
            size_px: [0, 0],
            framed: false,
            reset_water: false,
            picture: egui::Rect::NOTHING,
        };
        if let Some(rs) = render_state {
            let window =
                GpuContext::from_parts(rs.device.clone(), rs.queue.clone(), rs.adapter.get_info());
            let ctx = match GpuContext::headless() {
                Ok(ctx) => ctx,
                Err(e) => {
                    log::warn!("the preview draws on the window's device: {e}");
                    window.clone()
                }
            };
            p.adapter = format!("{} ({:?})", ctx.info.name, ctx.info.backend);
            let software = ctx.is_software();
            let mut live = LiveScene::new(ctx);
            if software {
                // Interactive on a software adapter: a small volume, half-resolution pictures
                // drawn without supersampling (inside a guard band) or the rock's back faces,
                // plain shading, and rebuilds spread over frames.
                p.volume = PreviewVolume::Draft;
                p.render_scale = 0.5;
                live.quality = Quality::Low;
                live.progressive = true;
                live.drawing = Drawing::DirectInGuardBand;
                live.cull_back_faces = true;
            } else {
                // A card at its idle clock, or a slow one, spreads a long rebuild over frames.
                live.spread_ms = Some(live_scene::GPU_SPREAD_MS);
            }
            p.unavailable = None;
            p.gpu = Some(Gpu {
                live,
                window,
                window_lost_reported: false,
                texture: None,
                shown_renders: None,
            });
        }
        p
    }

    /// Draws the panel: a header (volume size), then the picture. Handles camera input.
    pub fn ui(&mut self, ui: &mut egui::Ui, st: &EditorState) {
        self.header_ui(ui, st);
        self.slice_header_ui(ui);
        let mut size = ui.available_size().max(egui::vec2(16.0, 16.0));
        // With the slice open, it takes the lower part of the panel.
        let slice_height = if self.slice.open {
            (size.y * 0.45).floor()
        } else {
            0.0
        };
        size.y = (size.y - slice_height).max(16.0);
        let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
        if self.slice.open {
            let (slice_rect, _) =
                ui.allocate_exact_size(egui::vec2(size.x, slice_height), egui::Sense::hover());
            self.slice_ui(ui, slice_rect);
        }
        self.picture = rect;
        let ppp = ui.ctx().pixels_per_point() * self.render_scale;
        self.size_px = [
            (rect.width() * ppp).round().max(1.0) as u32,
            (rect.height() * ppp).round().max(1.0) as u32,
        ];
        let texture = self.ensure_texture(ui.ctx());
        self.handle_placing(ui, &response);
        if texture.is_some() && self.unavailable.is_none() {
            self.handle_markers(ui, &response, st);
        }
        self.handle_input(ui, &response);
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 0.0, egui::Color32::from_rgb(20, 22, 26));
        match (texture, &self.unavailable) {
            (Some(id), None) => {
                painter.image(
                    id,
                    rect,
                    egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                    egui::Color32::WHITE,
                );
                self.paint_markers(&painter, st);
                self.paint_slice_plane(&painter);
            }
            _ => {
                let text = self
                    .unavailable
                    .clone()
                    .unwrap_or_else(|| "No preview: preparing…".into());
                painter.text(
                    rect.center(),
                    egui::Align2::CENTER_CENTER,
                    text,
                    egui::FontId::proportional(14.0),
                    egui::Color32::GRAY,
                );
            }
        }
    }

    fn header_ui(&mut self, ui: &mut egui::Ui, st: &EditorState) {
        ui.horizontal(|ui| {
            ui.label("Preview");
            egui::ComboBox::from_id_salt("preview_volume")
                .selected_text(self.volume.label())
                .show_ui(ui, |ui| {
                    for v in [PreviewVolume::Draft, PreviewVolume::Graph] {
                        ui.selectable_value(&mut self.volume, v, v.label());
                    }
                });
            ui.checkbox(&mut self.slice.open, "Slice").on_hover_text(
                "The previewed field on a plane through the volume: rock warm, air cool, the surface white",
            );
            if let Some(p) = &st.preview {
                ui.colored_label(
                    egui::Color32::from_rgb(60, 200, 220),
                    format!("node {} .{}", p.node, p.port),
                );
            }
        });
        ui.horizontal(|ui| {
            let play = if self.playing { "Pause" } else { "Play" };
            if ui
                .button(play)
                .on_hover_text("Pause or resume the water and the swarm")
                .clicked()
            {
                self.playing = !self.playing;
            }
            if ui
                .button("Reset water")
                .on_hover_text("Remove every water particle; the waterfalls start again")
                .clicked()
            {
                self.reset_water = true;
            }
            ui.checkbox(&mut self.show_swarm, "Swarm")
                .on_hover_text("Show or hide the dragonflies");
            ui.toggle_value(&mut self.placing, "Add waterfall")
                .on_hover_text("Click on the rock to add a waterfall there (or hold W)");
        });
    }

    fn handle_input(&mut self, ui: &egui::Ui, response: &egui::Response) {
        if response.dragged_by(egui::PointerButton::Primary) && !self.dragging_marker() {
            let d = response.drag_delta();
            self.camera.orbit(-d.x * 0.01, d.y * 0.01);
        }
        if response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
        {
            let d = response.drag_delta();
            self.camera.pan(-d.x * 0.002, d.y * 0.002);
        }
        if response.hovered() {
            let (delta, shift, page_up, page_down) = ui.input(|i| {
                (
                    i.smooth_scroll_delta,
                    i.modifiers.shift,
                    i.key_pressed(egui::Key::PageUp),
                    i.key_pressed(egui::Key::PageDown),
                )
            });
            if shift {
                // Shift+wheel arrives as horizontal scroll on most platforms: take either axis.
                let travel = delta.y + delta.x;
                self.camera.target.y += travel * TRAVEL_PER_POINT;
            } else if delta.y != 0.0 {
                self.camera.zoom((-delta.y * 0.002).exp());
            }
            if page_up != page_down && !ui.ctx().egui_wants_keyboard_input() {
                let sign = if page_up { 1.0 } else { -1.0 };
                self.camera.target.y += sign * TRAVEL_PER_PAGE;
            }
        }
        if response.double_clicked() {
            self.framed = false;
        }
    }

    /// The camera ray (origin, direction) through the point `p` of the picture `rect`.
    pub fn ray_at(&self, rect: egui::Rect, p: egui::Pos2) -> (glam::Vec3, glam::Vec3) {
        let aspect = rect.width() / rect.height().max(1.0);
        let inv = self.camera.view_proj(aspect).inverse();
        let x = (p.x - rect.left()) / rect.width().max(1.0) * 2.0 - 1.0;
        let y = 1.0 - (p.y - rect.top()) / rect.height().max(1.0) * 2.0;
        let near = inv.project_point3(glam::Vec3::new(x, y, 0.0));
        let far = inv.project_point3(glam::Vec3::new(x, y, 1.0));
        (near, (far - near).normalize_or_zero())
    }

    /// Where the picture was drawn last frame.
    pub fn picture_rect(&self) -> egui::Rect {
        self.picture
    }

    /// Removes every water particle on the next update (the waterfalls start again).
    pub fn reset_water(&mut self) {
        self.reset_water = true;
    }

    /// Whether the preview animates (it wants a new frame as soon as possible).
    pub fn animating(&self) -> bool {
        self.playing
            && self.live().is_some_and(|l| {
                l.scene().is_some()
                    && (l.water().is_some() || (self.show_swarm && l.swarm().is_some()))
            })
    }

    /// The device the live scene runs on (its own headless one; see the module doc).
    pub fn gpu_context(&self) -> Option<&GpuContext> {
        self.live().map(LiveScene::ctx)
    }

    /// The preview mesh's vertex counts (a small read-back), once there is a scene.
    pub fn mesh_stats(&self) -> Option<Result<crate::gpu::MeshStats, crate::gpu::GpuError>> {
        let live = self.live()?;
        Some(live.scene()?.mesh_stats(live.ctx()))
    }

    /// The live scene, once the GPU is up.
    pub fn live(&self) -> Option<&LiveScene> {
        self.gpu.as_ref().map(|g| &g.live)
    }

    /// Lets go of the pipelines the live scene keeps of graphs shown before (see
    /// [`LiveScene::forget_recent`]).
    pub fn forget_recent_pipelines(&mut self) {
        if let Some(gpu) = self.gpu.as_mut() {
            gpu.live.forget_recent();
        }
    }

    /// The water's counters (reads a few bytes back), once there is water.
    pub fn water_stats(&self) -> Option<WaterStats> {
        self.live()?.water_stats()
    }

    /// Seconds the water has simulated, once there is water.
    pub fn water_time_s(&self) -> Option<f32> {
        self.live()?.water().map(crate::gpu::water::Water::time_s)
    }

    /// Dragonflies in the swarm (0 without one).
    pub fn swarm_count(&self) -> u32 {
        self.live()
            .and_then(LiveScene::swarm)
            .map_or(0, crate::gpu::swarm::Swarm::count)
    }

    /// The texture the picture is shown in, once a picture was copied into it.
    fn ensure_texture(&mut self, ctx: &egui::Context) -> Option<egui::TextureId> {
        let gpu = self.gpu.as_mut()?;
        let texture = gpu.texture.get_or_insert_with(|| {
            let blank = egui::ColorImage::filled([1, 1], egui::Color32::TRANSPARENT);
            ctx.load_texture("preview", blank, egui::TextureOptions::LINEAR)
        });
        gpu.shown_renders.map(|_| texture.id())
    }

    /// Copies a newly rendered picture into the texture (through the CPU: the picture is on
    /// the preview's device, the texture on the window's).
    fn show_picture(&mut self) -> Option<EditorError> {
        let gpu = self.gpu.as_mut()?;
        let renders = gpu.live.stats.renders;
        if gpu.shown_renders == Some(renders) || gpu.live.scene().is_none() {
            return None;
        }
        let texture = gpu.texture.as_mut()?;
        match gpu.live.read_picture()? {
            Ok(img) => {
                let size = [img.width() as usize, img.height() as usize];
                let image = egui::ColorImage::from_rgba_unmultiplied(size, img.as_raw());
                texture.set(image, egui::TextureOptions::LINEAR);
                gpu.shown_renders = Some(renders);
                None
            }
            Err(e) => Some(EditorError::Preview {
                what: "preview picture",
                source: Box::new(e),
            }),
        }
    }

    /// Reports, once, a loss of the window's own device (egui cannot draw any more; the
    /// document is still autosaved).
    fn check_window(&mut self, st: &mut EditorState) {
        let Some(gpu) = self.gpu.as_mut() else {
            return;
        };
        if gpu.window_lost_reported {
            return;
        }
        if let Some(why) = gpu.window.lost() {
            gpu.window_lost_reported = true;
            let msg = format!(
                "the window's GPU device was lost ({why}): save and restart the editor \
                 (unsaved work is autosaved)"
            );
            log::error!("{msg}");
            st.report(EditorError::Preview {
                what: "window",
                source: msg.into(),
            });
        }
    }

    /// Before the frame's UI: starts building the pipelines of a recompile made since the last
    /// frame, and puts finished ones in use (see [`LiveScene::sync_builds`]).
    pub fn start_builds(&mut self, st: &mut EditorState) {
        let Some(inputs) = self.graph_inputs(st) else {
            return;
        };
        let Some(gpu) = self.gpu.as_mut() else {
            return;
        };
        let mut out = Outcome::default();
        gpu.live.sync_builds(&inputs, &mut out);
        for e in out.errors {
            st.report(e);
        }
    }

    /// What the live scene is to show of the state: its compiled graph (none: nothing to show)
    /// and params, in the volume the preview shows for its dims.
    fn graph_inputs<'a>(&self, st: &'a EditorState) -> Option<GraphInputs<'a>> {
        let mut config = self.volume.config(st.graph.settings.dims);
        if self.progressive() {
            config = super::live_scene::software_preview_config(config);
        }
        Some(GraphInputs {
            compiled: st.compiled.as_ref()?,
            compiled_revision: st.compiled_revision,
            shaders: &st.shaders,
            params: &st.params,
            params_revision: st.params_revision,
            config,
            dragging: self.pointer_held,
        })
    }

    /// Brings the live scene up to date with the state (new pipelines after a recompile, the
    /// parameter buffer after a param edit, the window after a move along Y), applies this
    /// frame's waterfall clicks and drags, and renders the picture. Call once per frame after
    /// the UI has handled its input; `ui_ms`: what the frame took so far (a rebuild spread over
    /// frames fits its pieces in what that leaves).
    pub fn update(&mut self, st: &mut EditorState, ui_ms: f64) {
        self.apply_marker_edits(st);
        self.check_window(st);
        let Some(inputs) = self.graph_inputs(st) else {
            return;
        };
        let Some(gpu) = self.gpu.as_mut() else {
            return;
        };
        let mut out = Outcome::default();
        gpu.live.sync_graph(&inputs, ui_ms, &mut out);
        self.after_sync(&out, st.graph.camera.as_ref());
        // The panel sets the size while it is laid out; before that there is nothing to draw into.
        let sized = self.size_px.iter().all(|s| *s > 0);
        if let Some(gpu) = self
            .gpu
            .as_mut()
            .filter(|g| sized && g.live.scene().is_some())
        {
            if let Err(e) = gpu.live.ensure_target(self.size_px) {
                out.gpu("preview picture", e);
            }
        }
        if self.live().is_some_and(|l| l.scene().is_some()) {
            self.apply_rays(st, &mut out);
            let frame = FrameInputs {
                camera: self.camera,
                step_dt_s: self.playing.then_some(crate::gpu::STEP_S),
                show_swarm: self.show_swarm,
                others_busy: self.others_busy,
                reset_water: std::mem::take(&mut self.reset_water),
                cut: (self.slice.open && self.slice.cut)
                    .then(|| (self.slice.axis.index(), self.slice.position)),
            };
            let swarm = st.graph.swarm_or_default();
            let layers = LayerInputs {
                shaders: &st.shaders,
                waterfalls: &st.graph.waterfalls,
                waterfalls_revision: st.waterfalls_revision,
                swarm,
                swarm_revision: st.swarm_revision,
            };
            if let Some(gpu) = self.gpu.as_mut() {
                gpu.live.finish_frame(&layers, &frame, &mut out);
            }
            if let Some(e) = self.show_picture() {
                out.errors.push(e);
            }
        }
        if let Some(note) = &out.device_lost {
            self.unavailable = Some(note.clone());
        }
        if let Some(live) = self.live() {
            self.stats = live.stats.clone();
        }
        for note in out.notes {
            st.notify(note);
        }
        for e in out.errors {
            st.report(e);
        }
    }

    /// What the panel makes of a sync: a new scene is seen from the graph's default camera
    /// (`default_view`, else a view that frames the volume) and shown; a failed first scene
    /// says why there is no picture.
    fn after_sync(&mut self, out: &Outcome, default_view: Option<&ViewCamera>) {
        let Some(framing) = self.live().map(LiveScene::framing_camera) else {
            return;
        };
        if out.new_scene {
            self.unavailable = None;
            // A scene made again on a new device keeps the user's camera.
            if self.stats.device_resets == self.live().map_or(0, |l| l.stats.device_resets) {
                self.framed = false;
            }
        } else if framing.is_none() && out.device_lost.is_none() {
            if let Some(EditorError::Preview { source, .. }) = out.errors.first() {
                self.unavailable = Some(format!("No preview: {source}"));
            }
        }
        if let Some(camera) = framing.filter(|_| !self.framed) {
            self.camera = default_view.map_or(camera, Camera::from_view);
            self.framed = true;
        }
    }

    /// Whether a rebuild is still under way (more frames are needed).
    pub fn busy(&self) -> bool {
        self.live().is_some_and(LiveScene::busy)
    }

    /// Whether rebuilds run in pieces over several frames (software adapters).
    pub fn progressive(&self) -> bool {
        self.live().is_some_and(|l| l.progressive)
    }

    /// The volume dims the preview computes (once it has a scene).
    pub fn scene_dims(&self) -> Option<[u32; 3]> {
        self.live()?.config().map(|c| c.dims)
    }

    /// Goes back to the graph's default camera (or a view that frames the volume) on the
    /// next frame.
    pub fn reset_camera(&mut self) {
        self.framed = false;
    }

    /// Makes the preview's camera the graph's default view (saved with it; one undo step).
    pub fn set_default_view(&self, st: &mut EditorState) {
        let view = self.camera.to_view();
        st.set_camera(Some(view));
        let [x, y, z] = view.target;
        st.notify(format!(
            "default view set: looking at ({x:.2}, {y:.2}, {z:.2}), yaw {:.2}, pitch {:.2}, distance {:.2}",
            view.yaw, view.pitch, view.distance
        ));
    }

    /// One status-bar line: adapter, triangles, ms per stage.
    pub fn status(&self) -> String {
        let stats = &self.stats;
        let stages = match stats.stage_ms {
            Some([d, l, m]) if stats.mesh_in_lighting => {
                format!("density {d:.1} · lighting and mesh {:.1} ms", l + m)
            }
            Some([d, l, m]) => format!("density {d:.1} · lighting {l:.1} · mesh {m:.1} ms"),
            None => format!("rebuild {:.1} ms", stats.rebuild_ms),
        };
        // While a param is edited on a software adapter (see `live_scene`).
        let coarse = if self.live().is_some_and(LiveScene::shows_coarse) {
            format!(" · coarse rock {:.1} ms", stats.coarse_ms)
        } else {
            String::new()
        };
        let resets = match stats.device_resets {
            0 => String::new(),
            1 => " · device recreated once".into(),
            n => format!(" · device recreated {n} times"),
        };
        format!(
            "{} · {} triangles · {stages}{coarse} · draw {:.1} ms{resets}",
            self.adapter, stats.triangles, stats.render_ms
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compile::shaders::ShaderLibrary;
    use crate::editor::EditorConfig;
    use crate::nodes::NodeRegistry;

    #[test]
    fn set_as_default_view_is_one_undoable_edit_of_the_graph() {
        let config = EditorConfig {
            state_dir: std::env::temp_dir().join(format!("cascades-view-{}", std::process::id())),
            nodes_dir: Default::default(),
            shaders_dir: Default::default(),
            user_nodes_dirs: Vec::new(),
        };
        let mut st = EditorState::new(NodeRegistry::default(), ShaderLibrary::embedded(), config);
        let mut preview = Preview::new(None);
        preview.camera.yaw = 7.0;
        preview.camera.pitch = 0.25;
        preview.set_default_view(&mut st);
        let view = st.graph.camera.expect("the view is stored");
        assert_eq!(view.pitch, 0.25);
        assert!((-std::f32::consts::PI..=std::f32::consts::PI).contains(&view.yaw));
        assert!(view.problem().is_none());
        assert!(st.undo());
        assert_eq!(st.graph.camera, None);
        assert!(st.redo());
        assert_eq!(st.graph.camera, Some(view));
    }
}
