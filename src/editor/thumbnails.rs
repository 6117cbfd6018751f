//! Node thumbnails: a small live picture on a node's body of what the node computes, on the
//! square through the middle of the graph's volume (Z = its centre, X across, Y up; the grid of
//! [`crate::gpu::probe`]). Scalar outputs are a heat map with the zero contour (the slice
//! view's colouring, [`SliceView::heat_map`]), colours (and the Material Output's albedo) are
//! shown as they are, vectors as RGB (each component mapped from -m..m to 0..1, m the largest
//! magnitude in the picture).
//!
//! Shown per node (`T` on the selected nodes, or View > Thumbnails of the selection) or for all
//! (View > Node thumbnails; that choice clears the per-node ones). A key rather than a button on
//! the node: a button would widen the title bars, and the presets are laid out to their widths. View state only: nothing of it is saved in the graph file. Only
//! the top level of the graph has thumbnails (inside a group none are drawn).
//!
//! The pictures come from the GPU, from the same compiler: one extra stage compiled with the
//! shown nodes as probes ([`crate::compile::probe`]) on the preview's device (on wgpu's GL
//! backend, whose devices cannot be shared between threads doing long work, on a device of
//! their own, left alone by the frame while a stage is built for it). A topology edit, or
//! another set of shown nodes, compiles and builds that stage on a thread of its own (the
//! last pictures stay meanwhile; on a software adapter only once the preview has its new rock,
//! and the preview's water and swarm wait while it is built: the two would share the cores);
//! a param edit only rewrites its parameter buffer and runs the
//! grid again (on a software adapter from the frame after the edit, which is the preview's).
//! On a software adapter the grid runs a band of rows at a time within
//! [`BUDGET_MS`] a frame (bands sized by what a row cost so far); the values come back through
//! a mapped buffer polled without waiting, so no frame waits for them, and the pictures are
//! made from them on a thread of their own (shared out over the cores: 295 of them took 15 ms
//! on one core of an H200's host), one read-back's at a time.

use super::error::EditorError;
use super::preview::slice::SliceView;
use super::state::EditorState;
use crate::compile::{self, shaders::ShaderLibrary, CompileOptions, ProbeKind};
use crate::gpu::probe::{NodeProbe, ProbeJob, PROBE_GRID};
use crate::gpu::{GpuContext, SceneConfig};
use crate::graph::{Graph, NodeId};
use crate::nodes::NodeRegistry;
use eframe::egui;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::sync::{mpsc, Arc};
use std::time::Instant;

/// Wall milliseconds of grid work one frame aims at on a software adapter (at least one row
/// runs a frame).
pub const BUDGET_MS: f64 = 6.0;

/// Rows of the first band of a stage whose cost per row is not known yet.
const FIRST_BAND_ROWS: u32 = 1;

/// What a probe stage is built for: the compiled revision, the shown nodes, the volume.
type Key = (u64, Vec<NodeId>, [u32; 3]);

/// A probe stage being compiled and built on a thread of its own.
struct Build {
    key: Key,
    done: mpsc::Receiver<Result<NodeProbe, String>>,
}

/// The pictures of one read-back, being made on a thread of their own (a few hundred of them
/// take longer than a frame may).
type Making = mpsc::Receiver<Vec<(NodeId, egui::ColorImage)>>;

/// Counts the tests and the bench read.
#[derive(Debug, Clone, Copy, Default)]
pub struct ThumbnailStats {
    /// Read-backs turned into pictures so far.
    pub pictures: u64,
    /// Probe stages put in use so far.
    pub builds: u64,
    /// Wall milliseconds of the last build (on its own thread).
    pub build_ms: f64,
    /// The longest [`Thumbnails::update`] so far, wall milliseconds: the thumbnails' share of
    /// the slowest frame (the grid's bands, the read-back's pictures, starting a build).
    pub longest_update_ms: f64,
    /// The last [`Thumbnails::update`], wall milliseconds.
    pub last_update_ms: f64,
}

/// The thumbnails' state; see the module doc.
#[derive(Default)]
pub struct Thumbnails {
    /// Whether nodes show a thumbnail unless they were toggled on their own.
    all: bool,
    /// Nodes toggled on their own since the last change of `all`.
    overrides: BTreeMap<NodeId, bool>,
    probe: Option<NodeProbe>,
    /// The key `probe` was built for.
    built: Option<Key>,
    building: Option<Build>,
    /// The key whose build failed (not tried again until something changes).
    failed: Option<Key>,
    /// The device the stage runs on belongs to this many preview device resets.
    resets: u64,
    /// Where the preview's device cannot be shared between threads (`GpuContext::one_thread`),
    /// a device of the thumbnails' own, so a stage can be built on a thread without holding up
    /// the window: the frame leaves it alone while a build is under way.
    own: Option<GpuContext>,
    /// Stages replaced while a build had the own device, dropped once it is done.
    retired: Vec<NodeProbe>,
    /// Whether making the own device failed (told once).
    own_failed: bool,
    seen_params: Option<u64>,
    /// The params the probe's grid last ran with (empty before a new stage's first run): an
    /// edit that leaves every slot the probes read as it was runs nothing again.
    probed_params: Vec<[f32; 4]>,
    /// Rows of the grid run since the params last changed.
    rows_done: u32,
    /// All rows ran: the values are to be read back.
    read_due: bool,
    /// The last read-back's pictures, being made.
    making: Option<Making>,
    ms_per_row: Option<f64>,
    textures: HashMap<NodeId, egui::TextureHandle>,
    /// What each texture shows (shared with the texture's upload).
    pictures: HashMap<NodeId, Arc<egui::ColorImage>>,
    /// Counts and timings.
    pub stats: ThumbnailStats,
}

impl Thumbnails {
    /// Whether every node shows a thumbnail (View > Node thumbnails).
    pub fn all(&self) -> bool {
        self.all
    }

    /// Shows (or hides) every node's thumbnail; forgets the per-node choices.
    pub fn set_all(&mut self, on: bool) {
        self.all = on;
        self.overrides.clear();
    }

    /// Whether `node` shows its thumbnail (when its type has one).
    pub fn shown(&self, node: NodeId) -> bool {
        self.overrides.get(&node).copied().unwrap_or(self.all)
    }

    /// Shows the thumbnails of `nodes` if any of them is hidden, else hides them all (`T` on
    /// the selected nodes).
    pub fn toggle_nodes(&mut self, nodes: &[NodeId]) {
        let on = nodes.iter().any(|n| !self.shown(*n));
        for n in nodes {
            self.overrides.insert(*n, on);
        }
    }

    /// The nodes of the top-level graph that show a thumbnail, by id (none inside a group).
    pub fn shown_nodes(&self, st: &EditorState) -> Vec<NodeId> {
        if !st.levels().is_empty() {
            return Vec::new();
        }
        compile::probe::probeable_nodes(&st.graph, &st.registry)
            .filter(|id| self.shown(*id))
            .collect()
    }

    /// Whether the stage runs on a device of the thumbnails' own (see `own`).
    pub fn on_own_device(&self) -> bool {
        self.own.is_some()
    }

    /// The picture of `node`, once there is one (its last, while a new one is computed).
    pub fn texture(&self, node: NodeId) -> Option<egui::TextureId> {
        self.textures.get(&node).map(egui::TextureHandle::id)
    }

    /// The picture of `node` as last made (what its texture shows).
    pub fn picture(&self, node: NodeId) -> Option<&egui::ColorImage> {
        self.pictures.get(&node).map(Arc::as_ref)
    }

    /// Whether work is under way for thumbnails that are shown (more frames are needed).
    pub fn busy(&self) -> bool {
        self.building.is_some()
            || self.making.is_some()
            || self
                .probe
                .as_ref()
                .is_some_and(|p| self.rows_done < PROBE_GRID || self.read_due || p.reading())
    }

    /// Whether a stage is being built on its thread.
    pub fn building(&self) -> bool {
        self.building.is_some()
    }

    /// Brings the pictures up to date: a new stage after a topology edit or another set of
    /// shown nodes (built on a thread; not started while `defer_builds`, the last stage and
    /// pictures staying meanwhile), new params after a param edit, this frame's share of the
    /// grid, and a finished read-back into textures. `gpu` is the preview's device with its
    /// count of device resets (a new device drops the stage); `progressive` spreads the grid
    /// over frames within [`BUDGET_MS`].
    pub fn update(
        &mut self,
        ui: &egui::Context,
        st: &mut EditorState,
        gpu: Option<(&GpuContext, u64)>,
        progressive: bool,
        defer_builds: bool,
    ) {
        let t = Instant::now();
        self.update_inner(ui, st, gpu, progressive, defer_builds);
        let ms = t.elapsed().as_secs_f64() * 1e3;
        self.stats.last_update_ms = ms;
        self.stats.longest_update_ms = self.stats.longest_update_ms.max(ms);
    }

    fn update_inner(
        &mut self,
        ui: &egui::Context,
        st: &mut EditorState,
        gpu: Option<(&GpuContext, u64)>,
        progressive: bool,
        defer_builds: bool,
    ) {
        let shown = self.shown_nodes(st);
        if shown.is_empty() {
            // Nothing to compute: the stage and the pictures go.
            self.drop_stage();
            self.making = None;
            self.textures.clear();
            self.pictures.clear();
            return;
        }
        let Some((preview, resets)) = gpu else {
            return;
        };
        let Some(ctx) = self.device(st, preview) else {
            return;
        };
        let on_own = self.own.is_some();
        // A new preview device drops the stage, unless it runs on the thumbnails' own.
        if (!on_own && resets != self.resets) || ctx.lost().is_some() {
            self.resets = resets;
            self.drop_stage();
            self.failed = None;
            if on_own {
                self.own = None; // lost: a new one next frame
            }
            return;
        }
        let key: Key = (st.compiled_revision, shown, st.graph.settings.dims);
        self.sync_build(st, &ctx, key, defer_builds);
        if on_own && self.building.is_some() {
            // The build's thread has the device; the last pictures stay.
            return;
        }
        self.retired.clear();
        let Some(probe) = self.probe.as_mut() else {
            return;
        };
        let mut edited = self.seen_params != Some(st.params_revision);
        if edited {
            self.seen_params = Some(st.params_revision);
            let (doc, reg) = st.compile_input();
            let params = probe.compiled().layout.fill(&doc, reg, 0.0);
            // A param no probe reads (the material's, with only density nodes shown): the
            // values and pictures stand.
            if probe.compiled().same_probes(&self.probed_params, &params) {
                edited = false;
            } else {
                if let Err(e) = probe.write_params(&params) {
                    st.report(thumbnail_error(e.to_string()));
                    self.probe = None;
                    return;
                }
                self.probed_params = params;
                self.rows_done = 0;
            }
        }
        // On a software adapter the frame of a param edit is the preview's (its first pieces
        // of the rebuild, or its coarse rock): the grid starts in the next one.
        if !(progressive && edited) {
            self.run_rows(progressive);
        }
        self.take_pictures(ui);
        // One read-back's pictures at a time, so they come in the order of the edits.
        if self.read_due && self.making.is_none() {
            if let Some(p) = self.probe.as_mut().filter(|p| !p.reading()) {
                p.start_read();
                self.read_due = false;
            }
        }
        let t = Instant::now();
        let read = self.probe.as_mut().and_then(NodeProbe::try_read);
        match read {
            Some(Ok(values)) => {
                log::debug!(
                    "thumbnails: {} values read back in {:.2} ms",
                    values.len(),
                    t.elapsed().as_secs_f64() * 1e3
                );
                self.make_pictures(values);
            }
            Some(Err(e)) => st.report(thumbnail_error(e.to_string())),
            None => {}
        }
    }

    /// The device the stage runs on: the preview's `preview`, or the thumbnails' own where
    /// the preview's cannot be shared (made on first need; `None` after reporting why not).
    fn device(&mut self, st: &mut EditorState, preview: &GpuContext) -> Option<GpuContext> {
        if !preview.one_thread() {
            self.own = None;
            return Some(preview.clone());
        }
        if self.own.is_none() {
            match preview.another() {
                Ok(own) => self.own = Some(own),
                Err(e) => {
                    if !self.own_failed {
                        self.own_failed = true;
                        st.report(thumbnail_error(format!(
                            "no device for the thumbnails: {e}"
                        )));
                    }
                    return None;
                }
            }
        }
        self.own.clone()
    }

    /// Lets the stage and its build go. A build under way on the own device is let finish
    /// (its thread has the device until then; its result is not wanted), and a stage is
    /// dropped only when no build has that device.
    fn drop_stage(&mut self) {
        self.built = None;
        let parked = self.own.is_some() && self.building.is_some();
        if parked {
            self.retired.extend(self.probe.take());
            if let Some(build) = &self.building {
                if !matches!(build.done.try_recv(), Err(mpsc::TryRecvError::Empty)) {
                    self.building = None;
                    self.retired.clear();
                }
            }
        } else {
            self.probe = None;
            self.building = None;
            self.retired.clear();
        }
    }

    /// Puts a finished build in use if it is still wanted, and starts one for `key` if the
    /// stage in use (or being built) is for another, unless `defer`.
    fn sync_build(&mut self, st: &mut EditorState, ctx: &GpuContext, key: Key, defer: bool) {
        let done = match self.building.as_ref().map(|b| b.done.try_recv()) {
            None | Some(Err(mpsc::TryRecvError::Empty)) => None,
            Some(Ok(r)) => Some(r),
            Some(Err(mpsc::TryRecvError::Disconnected)) => {
                Some(Err("the build stopped without a result".into()))
            }
        };
        if let Some((result, build)) = done.and_then(|r| Some((r, self.building.take()?))) {
            if build.key == key {
                match result {
                    Ok(probe) => {
                        self.stats.builds += 1;
                        self.stats.build_ms = probe.build_ms;
                        // The pictures of nodes no longer shown go; the others stay until
                        // their new ones come.
                        self.textures.retain(|id, _| key.1.contains(id));
                        self.pictures.retain(|id, _| key.1.contains(id));
                        self.probe = Some(probe);
                        self.built = Some(key.clone());
                        self.seen_params = None;
                        self.probed_params.clear();
                        self.ms_per_row = None;
                    }
                    Err(e) => {
                        self.failed = Some(key.clone());
                        st.report(thumbnail_error(e));
                    }
                }
            }
        }
        let current = self.built.as_ref() == Some(&key) || self.failed.as_ref() == Some(&key);
        if self.building.is_none() && !current && !defer {
            self.start_build(st, ctx, key);
        }
    }

    /// Compiles the graph with `key`'s nodes as probes and builds the stage, on a thread.
    fn start_build(&mut self, st: &mut EditorState, ctx: &GpuContext, key: Key) {
        let (doc, reg) = st.compile_input();
        let doc = doc.into_owned();
        let reg = reg.clone();
        let lib = st.shaders.clone();
        let ctx = ctx.clone();
        let nodes = key.1.clone();
        let config = SceneConfig::new(key.2);
        let (send, done) = mpsc::channel();
        let spawned = std::thread::Builder::new()
            .name("node thumbnails".into())
            .spawn(move || {
                let built = build_probe(&ctx, &doc, &reg, &lib, &nodes, &config);
                // Nobody listens when a newer build or device came meanwhile.
                let _ = send.send(built);
            });
        match spawned {
            Ok(_) => self.building = Some(Build { key, done }),
            Err(e) => {
                self.failed = Some(key);
                st.report(thumbnail_error(e.to_string()));
            }
        }
    }

    /// This frame's rows of the grid: all of them on a GPU; on a software adapter bands that
    /// fit [`BUDGET_MS`] (at least one band a frame), each waited for and timed.
    fn run_rows(&mut self, progressive: bool) {
        let Some(probe) = self.probe.as_ref() else {
            return;
        };
        if self.rows_done >= PROBE_GRID {
            return;
        }
        if !progressive {
            probe.run_rows(self.rows_done, PROBE_GRID);
            self.rows_done = PROBE_GRID;
            self.read_due = true;
            return;
        }
        let frame = Instant::now();
        let mut first = true;
        while self.rows_done < PROBE_GRID {
            let left_ms = BUDGET_MS - frame.elapsed().as_secs_f64() * 1e3;
            let rows = match self.ms_per_row {
                Some(ms) if ms > 0.0 => (left_ms / ms).floor().clamp(0.0, f64::from(PROBE_GRID)),
                Some(_) => f64::from(PROBE_GRID),
                None if first => f64::from(FIRST_BAND_ROWS),
                None => 0.0,
            } as u32;
            let rows = if first { rows.max(1) } else { rows };
            if rows == 0 {
                break;
            }
            first = false;
            let rows = rows.min(PROBE_GRID - self.rows_done);
            let t = Instant::now();
            probe.run_rows(self.rows_done, rows);
            probe.ctx().wait();
            self.ms_per_row = Some(t.elapsed().as_secs_f64() * 1e3 / f64::from(rows));
            self.rows_done += rows;
        }
        if self.rows_done >= PROBE_GRID {
            self.read_due = true;
        }
    }

    /// Makes the pictures of the probed nodes from read-back values, on a thread of its own
    /// (here if no thread can be had).
    fn make_pictures(&mut self, values: Vec<[f32; 4]>) {
        let Some(probe) = self.probe.as_ref() else {
            return;
        };
        let job = Arc::new((probe.probes().to_vec(), values));
        let (send, done) = mpsc::channel();
        let (theirs, send_here) = (job.clone(), send.clone());
        let spawned = std::thread::Builder::new()
            .name("node thumbnail pictures".into())
            .spawn(move || {
                let t = Instant::now();
                let made = pictures(&theirs.0, &theirs.1);
                log::debug!(
                    "thumbnails: {} pictures made in {:.2} ms",
                    made.len(),
                    t.elapsed().as_secs_f64() * 1e3
                );
                // Nobody listens when the thumbnails were switched off meanwhile.
                let _ = send.send(made);
            });
        if let Err(e) = spawned {
            log::warn!("node thumbnails: no thread for the pictures ({e}): made in the frame");
            let _ = send_here.send(pictures(&job.0, &job.1));
        }
        self.making = Some(done);
    }

    /// Puts finished pictures into the textures of the nodes still shown by the stage in use.
    fn take_pictures(&mut self, ui: &egui::Context) {
        let Some(made) = self.making.as_ref().map(mpsc::Receiver::try_recv) else {
            return;
        };
        if matches!(made, Err(mpsc::TryRecvError::Empty)) {
            return;
        }
        self.making = None;
        // A thread that stopped without its pictures leaves the last ones; the next read-back
        // tries again.
        let Ok(pictures) = made else {
            return;
        };
        let shown = self.built.as_ref().map(|k| k.1.clone()).unwrap_or_default();
        for (node, image) in pictures.into_iter().filter(|(n, _)| shown.contains(n)) {
            self.show(ui, node, Arc::new(image));
        }
        self.stats.pictures += 1;
    }

    /// Shows `image` as the picture of `node`.
    fn show(&mut self, ui: &egui::Context, node: NodeId, image: Arc<egui::ColorImage>) {
        let options = egui::TextureOptions::LINEAR;
        match self.textures.get_mut(&node) {
            // Written into the texture it has (every picture is PROBE_GRID square): a
            // whole-texture `set` would make the renderer create a new texture and bind group
            // for each node at every update.
            Some(t) if t.size() == image.size => t.set_partial([0, 0], image.clone(), options),
            _ => {
                let name = format!("thumbnail {node}");
                let t = ui.load_texture(name, image.clone(), options);
                self.textures.insert(node, t);
            }
        }
        self.pictures.insert(node, image);
    }
}

/// The pictures of `probes` from read-back `values` (probe `k`'s grid at `k * PROBE_GRID²`),
/// shared out over the machine's cores.
fn pictures(probes: &[compile::Probe], values: &[[f32; 4]]) -> Vec<(NodeId, egui::ColorImage)> {
    let n = (PROBE_GRID * PROBE_GRID) as usize;
    let grids: Vec<_> = probes.iter().zip(values.chunks_exact(n)).collect();
    let threads = std::thread::available_parallelism().map_or(1, |t| t.get());
    let per_thread = grids.len().div_ceil(threads).max(1);
    let make = |part: &[(&compile::Probe, &[[f32; 4]])]| -> Vec<(NodeId, egui::ColorImage)> {
        part.iter()
            .map(|(p, grid)| (p.node, picture(p.kind, grid)))
            .collect()
    };
    std::thread::scope(|scope| {
        // A part with no thread of its own is made here, in turn.
        let parts: Vec<_> = grids
            .chunks(per_thread)
            .map(|part| {
                std::thread::Builder::new()
                    .spawn_scoped(scope, move || make(part))
                    .map_err(|_| part)
            })
            .collect();
        parts
            .into_iter()
            .flat_map(|part| match part {
                Ok(thread) => thread.join().unwrap_or_default(),
                Err(part) => make(part),
            })
            .collect()
    })
}

fn thumbnail_error(message: String) -> EditorError {
    EditorError::Preview {
        what: "node thumbnails",
        source: message.into(),
    }
}

/// Compiles `doc` with `nodes` as probes and builds the stage. Nodes whose value depends on
/// something broken (what would be an error if they fed an output) are left out.
pub fn build_probe(
    ctx: &GpuContext,
    doc: &Graph,
    reg: &NodeRegistry,
    lib: &ShaderLibrary,
    nodes: &[NodeId],
    config: &SceneConfig,
) -> Result<NodeProbe, String> {
    let broken: BTreeSet<NodeId> = crate::graph::validate_with_roots(doc, reg, nodes)
        .into_iter()
        .filter(|d| d.is_error())
        .filter_map(|d| d.node.map(|(id, _)| id))
        .collect();
    let scoped = doc.registry(reg);
    let probes: Vec<NodeId> = nodes
        .iter()
        .copied()
        .filter(|id| crate::graph::live_upstream(doc, &scoped, [*id]).is_disjoint(&broken))
        .collect();
    if probes.is_empty() {
        return Err("no shown node can be evaluated (each depends on a node with an error)".into());
    }
    let opts = CompileOptions {
        probes,
        ..Default::default()
    };
    let compiled = compile::compile_with(doc, reg, lib, &opts).map_err(|e| e.to_string())?;
    ProbeJob::new(ctx, compiled, lib, config)
        .build()
        .map_err(|e| e.to_string())
}

/// The picture of one probe's grid (row 0 at the bottom), top row first.
pub fn picture(kind: ProbeKind, grid: &[[f32; 4]]) -> egui::ColorImage {
    let side = PROBE_GRID as usize;
    // Top row first: the highest Y.
    let rows: Vec<&[[f32; 4]]> = grid.chunks(side).rev().collect();
    match kind {
        ProbeKind::Scalar => {
            let values: Vec<f32> = rows.iter().flat_map(|r| r.iter().map(|v| v[0])).collect();
            SliceView::heat_map(side, rows.len(), &values)
        }
        ProbeKind::Colour => {
            let pixels = rows
                .iter()
                .flat_map(|r| r.iter())
                .map(|v| {
                    let c = |x: f32| x.clamp(0.0, 1.0);
                    egui::Color32::from(egui::Rgba::from_rgb(c(v[0]), c(v[1]), c(v[2])))
                })
                .collect();
            egui::ColorImage::new([side, rows.len()], pixels)
        }
        ProbeKind::Vector => {
            let m = grid
                .iter()
                .flat_map(|v| v[..3].iter())
                .fold(0.0f32, |m, x| m.max(x.abs()))
                .max(1e-6);
            let pixels = rows
                .iter()
                .flat_map(|r| r.iter())
                .map(|v| {
                    let c = |x: f32| ((0.5 + 0.5 * x / m).clamp(0.0, 1.0) * 255.0).round() as u8;
                    egui::Color32::from_rgb(c(v[0]), c(v[1]), c(v[2]))
                })
                .collect();
            egui::ColorImage::new([side, rows.len()], pixels)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grid of one value everywhere except `top` in its two highest rows.
    fn grid(all: [f32; 4], top: [f32; 4]) -> Vec<[f32; 4]> {
        let side = PROBE_GRID as usize;
        let mut g = vec![all; side * side];
        g[side * (side - 2)..].fill(top);
        g
    }

    #[test]
    fn pictures_put_the_highest_row_on_top_and_colour_by_kind() {
        let side = PROBE_GRID as usize;
        // Vectors: each component from -m..m to 0..255, m the largest magnitude.
        let img = picture(
            ProbeKind::Vector,
            &grid([0.0, 0.0, 0.0, 1.0], [2.0, -2.0, 1.0, 1.0]),
        );
        assert_eq!(img.size, [side, side]);
        assert_eq!(img.pixels[0], egui::Color32::from_rgb(255, 0, 191));
        assert_eq!(
            img.pixels[side * side - 1],
            egui::Color32::from_rgb(128, 128, 128)
        );
        // Colours as they are (linear, shown in sRGB), clamped.
        let img = picture(
            ProbeKind::Colour,
            &grid([0.0, 0.0, 0.0, 1.0], [1.0, 4.0, -1.0, 1.0]),
        );
        assert_eq!(img.pixels[0], egui::Color32::from_rgb(255, 255, 0));
        assert_eq!(img.pixels[side * side - 1], egui::Color32::BLACK);
        // Scalars: the slice view's heat map, rock warm over air cool, the sign change white.
        let img = picture(
            ProbeKind::Scalar,
            &grid([-1.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0]),
        );
        assert!(img.pixels[0].r() > img.pixels[0].b(), "rock on top");
        assert_eq!(img.pixels[side], egui::Color32::WHITE, "the zero contour");
        let below = img.pixels[side * side - 1];
        assert!(below.b() > below.r(), "air below");
    }

    #[test]
    fn each_probe_gets_the_picture_of_its_own_grid() {
        // More probes than most machines have cores, so the work is shared out.
        let probes: Vec<compile::Probe> = (0..37)
            .map(|i| compile::Probe {
                node: NodeId(100 + i),
                kind: [ProbeKind::Scalar, ProbeKind::Vector, ProbeKind::Colour][i as usize % 3],
            })
            .collect();
        let values: Vec<[f32; 4]> = (0..probes.len())
            .flat_map(|k| {
                let v = k as f32 / 40.0;
                grid([v - 0.5, v, 1.0 - v, 1.0], [0.5 - v, 0.3, v, 1.0])
            })
            .collect();
        let made = pictures(&probes, &values);
        assert_eq!(made.len(), probes.len());
        let side = (PROBE_GRID * PROBE_GRID) as usize;
        for (k, (p, (node, image))) in probes.iter().zip(&made).enumerate() {
            assert_eq!(*node, p.node);
            let own = picture(p.kind, &values[k * side..(k + 1) * side]);
            assert_eq!(image.pixels, own.pixels, "probe {k}");
        }
        // A read-back short of a grid makes pictures of the whole grids only.
        assert_eq!(pictures(&probes, &values[..side * 3 + 5]).len(), 3);
    }

    #[test]
    fn the_view_menu_choice_replaces_the_per_node_ones() {
        let mut t = Thumbnails::default();
        assert!(!t.shown(NodeId(3)));
        t.toggle_nodes(&[NodeId(3)]);
        assert!(t.shown(NodeId(3)) && !t.shown(NodeId(4)));
        // One hidden among the selection: all shown; then all hidden.
        t.toggle_nodes(&[NodeId(3), NodeId(4)]);
        assert!(t.shown(NodeId(3)) && t.shown(NodeId(4)));
        t.toggle_nodes(&[NodeId(3), NodeId(4)]);
        assert!(!t.shown(NodeId(3)) && !t.shown(NodeId(4)));
        t.set_all(true);
        assert!(t.shown(NodeId(4)));
        t.toggle_nodes(&[NodeId(4)]);
        assert!(!t.shown(NodeId(4)) && t.shown(NodeId(3)));
        t.set_all(false);
        assert!(!t.shown(NodeId(3)) && !t.shown(NodeId(4)));
        assert!(!t.busy());
    }
}
