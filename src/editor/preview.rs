//! The preview panel: the [`gpu::Scene`](crate::gpu::Scene) rendered into a texture that egui
//! draws, with an orbit camera (drag to orbit, right/middle-drag to pan, wheel to zoom,
//! Shift+wheel to travel along Y, where the rock roams; double-click to reframe).
//!
//! The frame's order matters for "same frame": the panel paints the texture while the UI is laid
//! out, and [`Preview::update`] runs after every panel has handled its input, so a param edit
//! made anywhere this frame is written to the buffer, the stages re-run and the texture is
//! re-rendered before egui draws the frame.
//!
//! The water and the dragonfly swarm are scene layers drawn after the rock; while the preview
//! plays, both take a step every frame (the water reads the volumes as they are, so it keeps
//! flowing over the rock across param edits and recompiles). In "Add waterfall" mode (the
//! header's button, or holding W over the picture) a click casts the camera ray through the
//! pointer into a density read-back and adds a waterfall where it meets the rock. Each
//! waterfall's source is marked on the picture with a ring and its number: drag a marker to move
//! the waterfall over the rock (one read-back at the start of the drag, the camera stays put,
//! one undo step), or press Delete / Backspace over it to remove the waterfall.

use super::state::EditorState;
use crate::gpu::{
    Camera, GpuContext, Layer, Quality, RenderTarget, Scene, SceneConfig, Swarm, Water,
    WaterConfig, WaterStats,
};
use crate::volume::Volume;
use eframe::egui;
use eframe::egui_wgpu;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, Receiver};
use std::time::Instant;

/// What the Export menu writes from the GPU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GpuExport {
    /// The mesh (.glb, .obj, .ply), at the graph's own volume dims.
    Mesh,
    /// The density volume (.npy, .vti), at the graph's own volume dims.
    Volume,
    /// The preview picture (.png) at 1920 x 1080, from the preview's camera.
    Screenshot,
}

impl GpuExport {
    /// The file extensions offered in the save dialog.
    pub fn extensions(self) -> &'static [&'static str] {
        match self {
            GpuExport::Mesh => &["glb", "obj", "ply"],
            GpuExport::Volume => &["npy", "vti"],
            GpuExport::Screenshot => &["png"],
        }
    }

    /// Menu and progress label.
    pub fn label(self) -> &'static str {
        match self {
            GpuExport::Mesh => "mesh",
            GpuExport::Volume => "volume",
            GpuExport::Screenshot => "screenshot",
        }
    }
}

/// An export running on its own thread.
struct Job {
    what: String,
    started: Instant,
    done: Receiver<Result<String, String>>,
}

/// Preview volume sizes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PreviewVolume {
    /// The graph's own dims (what export and `cascades render` use).
    Graph,
    /// 64 x 64 x 64 with fewer occlusion rays: interactive on a software adapter.
    Draft,
}

impl PreviewVolume {
    fn label(self) -> &'static str {
        match self {
            PreviewVolume::Graph => "graph volume",
            PreviewVolume::Draft => "draft 64³",
        }
    }
}

/// Timings and counts the status bar shows.
#[derive(Debug, Clone, Default)]
pub struct PreviewStats {
    /// Triangles in the mesh.
    pub triangles: u64,
    /// GPU milliseconds of density, lighting and mesher in the last rebuild (when the adapter
    /// has timestamp queries).
    pub stage_ms: Option<[f64; 3]>,
    /// Wall milliseconds from the start of the last rebuild until its mesh was done.
    pub rebuild_ms: f64,
    /// Wall milliseconds of the last render into the texture (until the GPU finished).
    pub render_ms: f64,
    /// Wall milliseconds of the last pipeline creation (a topology change).
    pub pipelines_ms: f64,
    /// Stage runs so far (density + lighting + mesh over the whole volume).
    pub rebuilds: u64,
    /// Pipeline sets made so far (a new scene or a new graph).
    pub pipeline_builds: u64,
    /// Pictures rendered so far.
    pub renders: u64,
}

struct Gpu {
    ctx: GpuContext,
    render_state: egui_wgpu::RenderState,
    scene: Option<Scene>,
    target: Option<RenderTarget>,
    texture: Option<egui::TextureId>,
    seen_compiled: u64,
    seen_params: u64,
    config: Option<SceneConfig>,
    water: Option<Water>,
    swarm: Option<Swarm>,
    seen_waterfalls: u64,
    seen_swarm: u64,
}

/// How close (in points) the pointer must be to a waterfall's marker to grab it.
const MARKER_REACH: f32 = 8.0;

/// A waterfall's marker held with the primary button.
struct MarkerDrag {
    /// Which waterfall.
    index: usize,
    /// The camera ray through the pointer, not yet applied.
    ray: Option<(glam::Vec3, glam::Vec3)>,
    /// The density the rays are cast into, read back once when the drag starts.
    density: Option<Volume>,
    /// The button is up: the gesture ends on the next update.
    released: bool,
}

/// The preview panel's state.
pub struct Preview {
    /// The camera.
    pub camera: Camera,
    /// Which volume the preview computes.
    pub volume: PreviewVolume,
    /// Counts and timings.
    pub stats: PreviewStats,
    /// Why there is no picture, if there is none.
    pub unavailable: Option<String>,
    /// The adapter's name.
    pub adapter: String,
    /// Render resolution relative to the panel's pixels (lower on software adapters).
    pub render_scale: f32,
    /// Shading quality of the rock (lower on software adapters).
    pub quality: Quality,
    gpu: Option<Gpu>,
    job: Option<Job>,
    size_px: [u32; 2],
    rendered_camera: Option<Camera>,
    progressive: bool,
    pending: std::collections::VecDeque<crate::gpu::Work>,
    rebuild_started: Instant,
    stage_acc: [f64; 3],
    framed: bool,
    /// Whether the water and the swarm move (the header's Pause / Play).
    pub playing: bool,
    /// Whether the swarm is drawn and stepped (the header's Swarm toggle).
    pub show_swarm: bool,
    /// "Add waterfall" mode: a click on the rock adds a waterfall (holding W does the same).
    pub placing: bool,
    reset_water: bool,
    clicks: Vec<(glam::Vec3, glam::Vec3)>,
    drag: Option<MarkerDrag>,
    remove: Option<usize>,
    picture: egui::Rect,
}

impl Preview {
    /// A preview that draws with the window's wgpu device, or none without one.
    pub fn new(render_state: Option<egui_wgpu::RenderState>) -> Self {
        let mut p = Preview {
            camera: Camera::framing(glam::Vec3::splat(-1.0), glam::Vec3::splat(1.0)),
            volume: PreviewVolume::Graph,
            stats: PreviewStats::default(),
            unavailable: Some("no wgpu device (the editor needs the wgpu renderer)".into()),
            adapter: "no GPU".into(),
            render_scale: 1.0,
            quality: Quality::Medium,
            gpu: None,
            job: None,
            size_px: [0, 0],
            rendered_camera: None,
            progressive: false,
            pending: Default::default(),
            rebuild_started: Instant::now(),
            stage_acc: [0.0; 3],
            framed: false,
            playing: true,
            show_swarm: true,
            placing: false,
            reset_water: false,
            clicks: Vec::new(),
            drag: None,
            remove: None,
            picture: egui::Rect::NOTHING,
        };
        if let Some(rs) = render_state {
            let ctx =
                GpuContext::from_parts(rs.device.clone(), rs.queue.clone(), rs.adapter.get_info());
            p.adapter = format!("{} ({:?})", ctx.info.name, ctx.info.backend);
            if ctx.info.device_type == wgpu::DeviceType::Cpu {
                // Interactive on a software adapter: a small volume, half-resolution pictures,
                // plain shading, and rebuilds spread over frames.
                p.volume = PreviewVolume::Draft;
                p.render_scale = 0.5;
                p.quality = Quality::Low;
                p.progressive = true;
            }
            p.unavailable = None;
            p.gpu = Some(Gpu {
                ctx,
                render_state: rs,
                scene: None,
                target: None,
                texture: None,
                seen_compiled: u64::MAX,
                seen_params: u64::MAX,
                config: None,
                water: None,
                swarm: None,
                seen_waterfalls: u64::MAX,
                seen_swarm: u64::MAX,
            });
        }
        p
    }

    fn scene_config(&self, st: &EditorState) -> SceneConfig {
        match self.volume {
            PreviewVolume::Graph => SceneConfig::new(st.graph.settings.dims),
            PreviewVolume::Draft => SceneConfig {
                rays: 8,
                samples: 8,
                ..SceneConfig::new([64, 64, 64])
            },
        }
    }

    /// Draws the panel: a header (volume size), then the picture. Handles camera input.
    pub fn ui(&mut self, ui: &mut egui::Ui, st: &EditorState) {
        ui.horizontal(|ui| {
            ui.label("Preview");
            egui::ComboBox::from_id_salt("preview_volume")
                .selected_text(self.volume.label())
                .show_ui(ui, |ui| {
                    for v in [PreviewVolume::Draft, PreviewVolume::Graph] {
                        ui.selectable_value(&mut self.volume, v, v.label());
                    }
                });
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
            if ui
                .checkbox(&mut self.show_swarm, "Swarm")
                .on_hover_text("Show or hide the dragonflies")
                .changed()
            {
                self.rendered_camera = None;
            }
            ui.toggle_value(&mut self.placing, "Add waterfall")
                .on_hover_text("Click on the rock to add a waterfall there (or hold W)");
        });
        let size = ui.available_size().max(egui::vec2(16.0, 16.0));
        let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
        self.picture = rect;
        let ppp = ui.ctx().pixels_per_point() * self.render_scale;
        self.size_px = [
            (rect.width() * ppp).round().max(1.0) as u32,
            (rect.height() * ppp).round().max(1.0) as u32,
        ];
        let texture = self
            .ensure_target()
            .and_then(|()| self.gpu.as_ref()?.texture);
        let holding_w = response.hovered()
            && !ui.ctx().egui_wants_keyboard_input()
            && ui.input(|i| i.key_down(egui::Key::W));
        if self.placing || holding_w {
            if response.hovered() {
                ui.ctx().set_cursor_icon(egui::CursorIcon::Crosshair);
            }
            // A click that let go of a marker adds nothing.
            if response.clicked_by(egui::PointerButton::Primary) && self.drag.is_none() {
                if let Some(p) = response.interact_pointer_pos() {
                    let (origin, dir) = self.ray_at(rect, p);
                    self.clicks.push((origin, dir));
                }
            }
        }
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
                // Where the waterfalls are born.
                for (i, at) in self.waterfall_markers(st) {
                    let blue = egui::Color32::from_rgb(90, 190, 255);
                    painter.circle_stroke(at, 5.0, egui::Stroke::new(1.5, blue));
                    painter.text(
                        at + egui::vec2(7.0, -7.0),
                        egui::Align2::LEFT_BOTTOM,
                        i.to_string(),
                        egui::FontId::proportional(11.0),
                        blue,
                    );
                }
            }
            _ => {
                let text = self
                    .unavailable
                    .clone()
                    .unwrap_or_else(|| "preparing…".into());
                painter.text(
                    rect.center(),
                    egui::Align2::CENTER_CENTER,
                    format!("No preview: {text}"),
                    egui::FontId::proportional(14.0),
                    egui::Color32::GRAY,
                );
            }
        }
    }

    /// The waterfalls' markers: a primary press near one starts dragging it (the moves are
    /// applied in [`Preview::update`]), Delete or Backspace over one removes it.
    fn handle_markers(&mut self, ui: &egui::Ui, response: &egui::Response, st: &EditorState) {
        if let Some(mut drag) = self.drag.take() {
            ui.ctx().set_cursor_icon(egui::CursorIcon::Grabbing);
            if !ui.input(|i| i.pointer.primary_down()) {
                drag.released = true;
            } else if response.dragged_by(egui::PointerButton::Primary)
                && response.drag_delta() != egui::Vec2::ZERO
            {
                if let Some(p) = response.interact_pointer_pos() {
                    drag.ray = Some(self.ray_at(self.picture, p));
                }
            }
            self.drag = Some(drag);
            return;
        }
        let Some(index) = response.hover_pos().and_then(|p| self.marker_at(st, p)) else {
            return;
        };
        ui.ctx().set_cursor_icon(egui::CursorIcon::Grab);
        response
            .clone()
            .on_hover_text_at_pointer(format!("Waterfall {index}: drag to move, Delete to remove"));
        if ui.input(|i| i.pointer.primary_pressed()) {
            self.drag = Some(MarkerDrag {
                index,
                ray: None,
                density: None,
                released: false,
            });
        } else if !ui.ctx().egui_wants_keyboard_input() {
            // Consumed, so the graph view does not also delete its selected nodes.
            let none = egui::Modifiers::NONE;
            let delete = ui.ctx().input_mut(|i| {
                i.consume_key(none, egui::Key::Delete) | i.consume_key(none, egui::Key::Backspace)
            });
            if delete {
                self.remove = Some(index);
            }
        }
    }

    fn handle_input(&mut self, ui: &egui::Ui, response: &egui::Response) {
        if response.dragged_by(egui::PointerButton::Primary) && self.drag.is_none() {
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
            let (scroll, shift) = ui.input(|i| (i.smooth_scroll_delta.y, i.modifiers.shift));
            if scroll != 0.0 {
                if shift {
                    self.camera.target.y += scroll * 0.004;
                } else {
                    self.camera.zoom((-scroll * 0.002).exp());
                }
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

    /// The waterfalls' markers on the picture, in points, with the waterfalls' indices: where
    /// their sources are seen from the camera, leaving out those behind it or off the picture.
    pub fn waterfall_markers(&self, st: &EditorState) -> Vec<(usize, egui::Pos2)> {
        let rect = self.picture;
        let vp = self.camera.view_proj(rect.width() / rect.height().max(1.0));
        st.graph
            .waterfalls
            .iter()
            .enumerate()
            .filter_map(|(i, w)| {
                let c = vp * glam::Vec3::from(w.position).extend(1.0);
                if c.w <= 0.0 {
                    return None;
                }
                let n = c.truncate() / c.w;
                let at = egui::pos2(
                    rect.left() + (n.x * 0.5 + 0.5) * rect.width(),
                    rect.top() + (0.5 - n.y * 0.5) * rect.height(),
                );
                rect.contains(at).then_some((i, at))
            })
            .collect()
    }

    /// The waterfall whose marker is nearest `p`, if one is within [`MARKER_REACH`] of it.
    fn marker_at(&self, st: &EditorState, p: egui::Pos2) -> Option<usize> {
        self.waterfall_markers(st)
            .into_iter()
            .map(|(i, at)| (i, at.distance(p)))
            .filter(|&(_, d)| d <= MARKER_REACH)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }

    /// Adds a waterfall where the ray meets the rock, on the next [`Preview::update`] (what a
    /// click in "Add waterfall" mode does).
    pub fn place_waterfall_along(&mut self, origin: glam::Vec3, dir: glam::Vec3) {
        self.clicks.push((origin, dir));
    }

    /// Removes every water particle on the next update (the waterfalls start again).
    pub fn reset_water(&mut self) {
        self.reset_water = true;
    }

    /// Whether the preview animates (it wants a new frame as soon as possible).
    pub fn animating(&self) -> bool {
        self.playing
            && self.gpu.as_ref().is_some_and(|g| {
                g.scene.is_some() && (g.water.is_some() || (self.show_swarm && g.swarm.is_some()))
            })
    }

    /// The water's counters (reads a few bytes back), once there is water.
    pub fn water_stats(&self) -> Option<WaterStats> {
        let gpu = self.gpu.as_ref()?;
        gpu.water.as_ref()?.stats(&gpu.ctx).ok()
    }

    /// Seconds the water has simulated, once there is water.
    pub fn water_time_s(&self) -> Option<f32> {
        self.gpu.as_ref()?.water.as_ref().map(Water::time_s)
    }

    /// Dragonflies in the swarm (0 without one).
    pub fn swarm_count(&self) -> u32 {
        self.gpu
            .as_ref()
            .and_then(|g| g.swarm.as_ref())
            .map_or(0, Swarm::count)
    }

    /// Makes the render target match the panel's size and registers it with egui.
    fn ensure_target(&mut self) -> Option<()> {
        let size = self.size_px;
        let gpu = self.gpu.as_mut()?;
        if gpu.target.as_ref().is_some_and(|t| t.size == size) {
            return Some(());
        }
        let target = match RenderTarget::new(&gpu.ctx, size) {
            Ok(t) => t,
            Err(e) => {
                self.unavailable = Some(e.to_string());
                return None;
            }
        };
        let mut renderer = gpu.render_state.renderer.write();
        let filter = wgpu::FilterMode::Linear;
        match gpu.texture {
            Some(id) => renderer.update_egui_texture_from_wgpu_texture(
                &gpu.ctx.device,
                &target.color_view,
                filter,
                id,
            ),
            None => {
                gpu.texture = Some(renderer.register_native_texture(
                    &gpu.ctx.device,
                    &target.color_view,
                    filter,
                ));
            }
        }
        drop(renderer);
        gpu.target = Some(target);
        self.rendered_camera = None;
        Some(())
    }

    /// Brings the GPU scene up to date with the state (new pipelines after a recompile, the
    /// parameter buffer after a param edit, the window after a move along Y) and renders the
    /// picture. Call once per frame after the UI has handled its input.
    pub fn update(&mut self, st: &mut EditorState) {
        // What the markers did that needs no GPU: a removal, the end of a drag.
        if let Some(i) = self.remove.take() {
            st.remove_waterfall(i);
        }
        if self.drag.as_ref().is_some_and(|d| d.released) {
            self.drag = None;
            st.end_gesture();
        }
        let cfg = self.scene_config(st);
        let Some(gpu) = self.gpu.as_mut() else {
            return;
        };
        let Some(compiled) = st.compiled.as_ref() else {
            return;
        };
        let mut rebuilt = false;
        let mut fresh = false;
        let rebuild_needed = gpu.config.as_ref() != Some(&cfg) || gpu.scene.is_none();
        if rebuild_needed {
            let t = Instant::now();
            match Scene::new(&gpu.ctx, compiled, &st.shaders, cfg.clone(), &st.params) {
                Ok(mut scene) => {
                    scene.quality = self.quality;
                    gpu.scene = Some(scene);
                    fresh = true;
                    gpu.config = Some(cfg);
                    gpu.seen_compiled = st.compiled_revision;
                    gpu.seen_params = st.params_revision;
                    self.stats.pipelines_ms = t.elapsed().as_secs_f64() * 1e3;
                    self.stats.pipeline_builds += 1;
                    self.unavailable = None;
                    self.framed = false;
                    self.pending.clear();
                    rebuilt = true;
                    // The layers belong to the scene's volumes: make them afresh.
                    gpu.water = None;
                    gpu.swarm = None;
                    gpu.seen_waterfalls = u64::MAX;
                    gpu.seen_swarm = u64::MAX;
                }
                Err(e) => {
                    // Keep what is on screen; say why nothing new came.
                    let msg = format!("preview: {e}");
                    if gpu.scene.is_none() {
                        self.unavailable = Some(e.to_string());
                    }
                    st.last_error = Some(msg);
                    gpu.config = Some(cfg);
                }
            }
        }
        let Some(scene) = gpu.scene.as_mut() else {
            return;
        };
        if gpu.seen_compiled != st.compiled_revision {
            gpu.seen_compiled = st.compiled_revision;
            let t = Instant::now();
            match scene.set_graph(&gpu.ctx, compiled, &st.shaders) {
                Ok(()) => {
                    self.stats.pipelines_ms = t.elapsed().as_secs_f64() * 1e3;
                    self.stats.pipeline_builds += 1;
                    gpu.seen_params = u64::MAX; // the buffer may be new: write it
                }
                Err(e) => st.last_error = Some(format!("preview pipelines: {e}")),
            }
        }
        if fresh {
            // Scene::new ran every stage already.
            self.stats.rebuild_ms = self.stats.pipelines_ms;
            self.stats.rebuilds += 1;
            if let Ok(m) = scene.mesh_stats(&gpu.ctx) {
                self.stats.triangles = m.triangles();
            }
        } else if gpu.seen_params != st.params_revision {
            gpu.seen_params = st.params_revision;
            scene.write_params(&gpu.ctx, &st.params);
            // A new edit supersedes whatever of the previous rebuild is left.
            let full = scene.full_work();
            self.pending = if self.progressive {
                split_work(full)
            } else {
                vec![full].into()
            };
            self.rebuild_started = Instant::now();
            self.stage_acc = [0.0; 3];
        }
        if !self.pending.is_empty() {
            // All of it at once on a real GPU (same frame); a piece per frame on a software
            // adapter, so the window keeps answering while the rock is rebuilt.
            let pieces = if self.progressive {
                1
            } else {
                self.pending.len()
            };
            for work in self.pending.drain(..pieces).collect::<Vec<_>>() {
                let t = Instant::now();
                let times = scene.submit(&gpu.ctx, &work, scene.has_timestamps());
                gpu.ctx.wait();
                let wall = t.elapsed().as_secs_f64() * 1e3;
                match times {
                    Some(s) => {
                        self.stage_acc[0] += s.density_ms;
                        self.stage_acc[1] += s.lighting_ms;
                        self.stage_acc[2] += s.mesh_ms;
                    }
                    None => {
                        let k = if work.density.is_some() {
                            0
                        } else if !work.lighting.is_empty() {
                            1
                        } else {
                            2
                        };
                        self.stage_acc[k] += wall;
                    }
                }
            }
            if self.pending.is_empty() {
                self.stats.rebuild_ms = self.rebuild_started.elapsed().as_secs_f64() * 1e3;
                self.stats.rebuilds += 1;
                self.stats.stage_ms = Some(self.stage_acc);
                if let Ok(m) = scene.mesh_stats(&gpu.ctx) {
                    self.stats.triangles = m.triangles();
                }
                // Draw once the whole rebuild is in (not after every piece of it).
                rebuilt = true;
            }
        }
        if !self.framed {
            self.camera = scene.framing_camera();
            self.framed = true;
        }
        // Clicks in "Add waterfall" mode: one density read-back per click, once the volume is
        // whole (a rebuild spread over frames waits for its last piece).
        let clicks = if self.pending.is_empty() {
            std::mem::take(&mut self.clicks)
        } else {
            Vec::new()
        };
        for (origin, dir) in clicks {
            match scene.read_density(&gpu.ctx) {
                Ok(vol) => {
                    st.add_waterfall_at_ray(&vol, origin, dir);
                }
                Err(e) => st.last_error = Some(format!("add waterfall: {e}")),
            }
        }
        // A dragged marker follows the pointer over the rock, by the same rule: the density is
        // read back once, when the drag starts, and every move is cast into it.
        if let Some(drag) = self.drag.as_mut().filter(|_| self.pending.is_empty()) {
            if drag.density.is_none() {
                match scene.read_density(&gpu.ctx) {
                    Ok(vol) => drag.density = Some(vol),
                    Err(e) => st.last_error = Some(format!("move waterfall: {e}")),
                }
            }
            if let (Some(vol), Some((origin, dir))) = (&drag.density, drag.ray.take()) {
                st.move_waterfall_to_ray(drag.index, vol, origin, dir);
            }
        }
        // The water: made once per scene, then only fed new waterfalls.
        if gpu.water.is_none() && gpu.seen_waterfalls == u64::MAX {
            match Water::new(&gpu.ctx, scene, &st.shaders, WaterConfig::default()) {
                Ok(w) => gpu.water = Some(w),
                Err(e) => {
                    st.last_error = Some(format!("preview water: {e}"));
                    gpu.seen_waterfalls = st.waterfalls_revision;
                }
            }
        }
        if let Some(water) = gpu.water.as_mut() {
            if gpu.seen_waterfalls != st.waterfalls_revision {
                gpu.seen_waterfalls = st.waterfalls_revision;
                let notes = water.set_waterfalls(&gpu.ctx, scene, &st.graph.waterfalls);
                match notes.len() {
                    0 => {}
                    1 => st.notify(notes[0].clone()),
                    n => st.notify(format!("{} (and {} more)", notes[0], n - 1)),
                }
                rebuilt = true;
            }
            if std::mem::take(&mut self.reset_water) {
                water.reset(&gpu.ctx);
                rebuilt = true;
            }
        }
        if gpu.seen_swarm != st.swarm_revision {
            gpu.seen_swarm = st.swarm_revision;
            let settings = st.graph.swarm_or_default();
            gpu.swarm = None;
            if settings.count > 0 {
                match Swarm::new(&gpu.ctx, &st.shaders, scene, &settings) {
                    Ok(s) => gpu.swarm = Some(s),
                    Err(e) => st.last_error = Some(format!("preview swarm: {e}")),
                }
            }
            rebuilt = true;
        }
        // A rebuild spread over frames (software adapters) holds the water and the swarm until
        // it is in, so each of its frames costs only its own piece of the rebuild.
        if self.playing && self.pending.is_empty() {
            if let Some(water) = gpu.water.as_mut() {
                water.step(&gpu.ctx, scene, crate::gpu::STEP_S, false);
                scene.time_s = water.time_s();
                rebuilt = true;
            }
            if let Some(swarm) = gpu.swarm.as_mut().filter(|_| self.show_swarm) {
                swarm.step(&gpu.ctx, scene, crate::gpu::STEP_S);
                rebuilt = true;
            }
        }
        // Roaming: keep the camera's target in the middle of the volume's window along Y.
        let rows = scene.config().dims[1] as i32;
        let want = (self.camera.target.y / scene.voxel_size()).floor() as i32 - rows / 2;
        if want != scene.window_first() && self.pending.is_empty() {
            scene.scroll_to(&gpu.ctx, want);
            rebuilt = true;
        }
        if rebuilt || self.rendered_camera != Some(self.camera) {
            if let Some(target) = &gpu.target {
                let t = Instant::now();
                let mut enc = gpu.ctx.device.create_command_encoder(&Default::default());
                let mut layers: Vec<&dyn Layer> = Vec::new();
                if let Some(w) = &gpu.water {
                    layers.push(w);
                }
                if let Some(s) = gpu.swarm.as_ref().filter(|_| self.show_swarm) {
                    layers.push(s);
                }
                scene.render_layers(
                    &gpu.ctx,
                    &mut enc,
                    &target.color_view,
                    &target.depth_view,
                    target.size,
                    &self.camera,
                    &layers,
                );
                gpu.ctx.queue.submit([enc.finish()]);
                gpu.ctx.wait();
                self.stats.render_ms = t.elapsed().as_secs_f64() * 1e3;
                self.stats.renders += 1;
                self.rendered_camera = Some(self.camera);
            }
        }
    }

    /// Whether a rebuild is still under way (more frames are needed).
    pub fn busy(&self) -> bool {
        !self.pending.is_empty()
    }

    /// Whether rebuilds run in pieces over several frames (software adapters).
    pub fn progressive(&self) -> bool {
        self.progressive
    }

    /// The volume dims the preview computes (once it has a scene).
    pub fn scene_dims(&self) -> Option<[u32; 3]> {
        self.gpu.as_ref()?.config.as_ref().map(|c| c.dims)
    }

    /// Whether a GPU is there to export from.
    pub fn can_export(&self) -> bool {
        self.gpu.as_ref().is_some_and(|g| g.scene.is_some()) && self.job.is_none()
    }

    /// What is being exported, with the seconds it has taken so far.
    pub fn progress(&self) -> Option<(String, f32)> {
        self.job
            .as_ref()
            .map(|j| (j.what.clone(), j.started.elapsed().as_secs_f32()))
    }

    /// Exports to `path`. The mesh and volume are computed afresh at the graph's own dims on a
    /// thread of their own (the editor stays responsive; the status bar shows progress); the
    /// screenshot is the preview's view, rendered large.
    pub fn export(&mut self, st: &mut EditorState, kind: GpuExport, path: PathBuf) {
        let Some(gpu) = self.gpu.as_ref() else {
            st.last_error = Some("export: no GPU".into());
            return;
        };
        if kind == GpuExport::Screenshot {
            let result = (|| {
                crate::export::check_png(&path).map_err(|e| e.to_string())?;
                let scene = gpu.scene.as_ref().ok_or("the preview has no scene yet")?;
                let target =
                    RenderTarget::new(&gpu.ctx, [1920, 1080]).map_err(|e| e.to_string())?;
                let mut layers: Vec<&dyn Layer> = Vec::new();
                if let Some(w) = &gpu.water {
                    layers.push(w);
                }
                if let Some(s) = gpu.swarm.as_ref().filter(|_| self.show_swarm) {
                    layers.push(s);
                }
                let img = target
                    .render_image_layers(&gpu.ctx, scene, &self.camera, &layers)
                    .map_err(|e| e.to_string())?;
                crate::export::write_png(&path, &img).map_err(|e| e.to_string())
            })();
            match result {
                Ok(()) => st.notify(format!("wrote {}", path.display())),
                Err(e) => st.last_error = Some(format!("screenshot: {e}")),
            }
            return;
        }
        let compiled = match crate::compile::compile(&st.graph, &st.registry, &st.shaders) {
            Ok(c) => c,
            Err(e) => {
                st.last_error = Some(format!("export: the graph does not compile: {e}"));
                return;
            }
        };
        let params = compiled.layout.fill(&st.graph, &st.registry, 0.0);
        let dims = st.graph.settings.dims;
        let ctx = gpu.ctx.clone();
        let shaders = st.shaders.clone();
        let source = st
            .path
            .as_ref()
            .map_or("unsaved".into(), |p| p.display().to_string());
        let (tx, done) = channel();
        let what = format!("{} {}", kind.label(), path.display());
        std::thread::spawn(move || {
            let r = export_on_gpu(
                &ctx, &compiled, &shaders, &params, dims, kind, &path, &source,
            );
            let _ = tx.send(r);
        });
        self.job = Some(Job {
            what,
            started: Instant::now(),
            done,
        });
    }

    /// Collects a finished export (call every frame).
    pub fn poll_export(&mut self, st: &mut EditorState) {
        let Some(job) = &self.job else {
            return;
        };
        match job.done.try_recv() {
            Ok(Ok(msg)) => {
                st.notify(msg);
                self.job = None;
            }
            Ok(Err(e)) => {
                st.last_error = Some(format!("export: {e}"));
                self.job = None;
            }
            Err(std::sync::mpsc::TryRecvError::Empty) => {}
            Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                st.last_error = Some("export: the export thread stopped".into());
                self.job = None;
            }
        }
    }

    /// Frames the volume again on the next frame.
    pub fn reset_camera(&mut self) {
        self.framed = false;
    }

    /// One status-bar line: adapter, triangles, ms per stage.
    pub fn status(&self) -> String {
        let stages = match self.stats.stage_ms {
            Some([d, l, m]) => format!("density {d:.1} · lighting {l:.1} · mesh {m:.1} ms"),
            None => format!("rebuild {:.1} ms", self.stats.rebuild_ms),
        };
        format!(
            "{} · {} triangles · {stages} · draw {:.1} ms",
            self.adapter, self.stats.triangles, self.stats.render_ms
        )
    }
}

#[allow(clippy::too_many_arguments)]
fn export_on_gpu(
    ctx: &GpuContext,
    compiled: &crate::compile::CompiledGraph,
    shaders: &crate::compile::shaders::ShaderLibrary,
    params: &[[f32; 4]],
    dims: [u32; 3],
    kind: GpuExport,
    path: &Path,
    source: &str,
) -> Result<String, String> {
    use crate::export::{BakeKind, Baked};
    let kind = match kind {
        GpuExport::Mesh => BakeKind::Mesh,
        GpuExport::Volume => BakeKind::Volume,
        GpuExport::Screenshot => return Err("screenshots are taken from the preview".into()),
    };
    let bake = crate::export::Bake {
        compiled: compiled.clone(),
        shaders: shaders.clone(),
        params: params.to_vec(),
        config: SceneConfig::new(dims),
        source: source.into(),
    };
    match crate::export::bake_to_file(ctx, &bake, kind, path).map_err(|e| e.to_string())? {
        Baked::Mesh {
            triangles, stats, ..
        } => {
            let cut =
                crate::export::overflow_note(&stats).map_or(String::new(), |n| format!("; {n}"));
            Ok(format!(
                "wrote {} ({triangles} triangles{cut})",
                path.display()
            ))
        }
        Baked::Volume { dims: [x, y, z] } => Ok(format!("wrote {} ({x}x{y}x{z})", path.display())),
    }
}

/// A rebuild in pieces of a frame or so each on a software adapter: the density in four bands,
/// the lighting in six, the mesh a chunk at a time (each stage reads only what the ones before
/// it wrote, so the pieces run in this order).
fn split_work(full: crate::gpu::Work) -> std::collections::VecDeque<crate::gpu::Work> {
    use crate::gpu::Work;
    let mut out = std::collections::VecDeque::new();
    let bands = |r: &std::ops::Range<i32>, n: i32| {
        let len = (r.end - r.start).max(0);
        (0..n)
            .map(move |i| (r.start + len * i / n)..(r.start + len * (i + 1) / n))
            .filter(|b| b.end > b.start)
            .collect::<Vec<_>>()
    };
    if let Some(r) = &full.density {
        for b in bands(r, 4) {
            out.push_back(Work {
                density: Some(b),
                ..Default::default()
            });
        }
    }
    for r in &full.lighting {
        for b in bands(r, 6) {
            out.push_back(Work {
                lighting: std::iter::once(b).collect(),
                ..Default::default()
            });
        }
    }
    for chunk in &full.chunks {
        out.push_back(Work {
            chunks: vec![*chunk],
            ..Default::default()
        });
    }
    out
}
