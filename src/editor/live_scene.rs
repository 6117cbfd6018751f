//! The preview's live scene: its GPU side, without egui. It owns the GPU context, the
//! [`Scene`], the picture's [`RenderTarget`], the water and the dragonfly swarm, keeps them in
//! step with the compiled graph and its params (a rebuild spread over frames on a software
//! adapter) and renders the picture. Its inputs are plain data ([`GraphInputs`],
//! [`LayerInputs`], [`FrameInputs`]: the compiled graph, params, camera, picture size, time
//! step), so it runs and is tested without a window; the panel around it is
//! [`super::preview`].
//!
//! A lost device (a driver reset, `Device::destroy`, or wgpu losing it after a failed
//! allocation) is noticed at the start and end of every update: the scene, its layers and the
//! target are dropped, the [`Outcome`] says why, and the next update makes a new headless
//! device and builds the scene again from the same inputs (the graph is the caller's and is
//! never touched). Scene, target and layer creation run in error scopes
//! ([`GpuContext::guarded`]), so a failed allocation is a message; a scene that failed is not
//! tried again until its inputs change.
//!
//! A param edit that only the material reads (every slot the graph's `density` reads is the
//! same, [`CompiledGraph::same_density`]: a colour, the moss, the shine) rebuilds nothing: the
//! volume and mesh stand, a rebuild under way goes on (it computes the same density), and the
//! next picture shades the rock with the new params.
//!
//! A recompile never holds a frame for its pipelines: they are built on a thread of their own
//! ([`Scene::prepare_graph`]) while the last good pipelines keep drawing, and swapped in by the
//! first update that finds them done, together with the parameter buffer of the new layout and
//! a rebuild of the volume and mesh. Until then the params of the new layout are held back (the
//! old pipelines' buffer has the old layout). One build runs at a time; a build that a newer
//! recompile overtook is dropped when it is done, and the newest is built next.
//!
//! On a software adapter, where a rebuild of the preview volume takes several frames, the edit
//! of a dragged param ([`GraphInputs::dragging`]) first rebuilds a coarse twin of the rock (the
//! same world at a 27th of the samples or fewer, [`coarse_config`], a sibling sharing the scene's
//! pipelines) in the frame of the edit, and the picture shows that mesh until the full rebuild
//! is in: a dragged slider moves the rock every frame, and the full rock follows once the drag
//! rests. An edit on its own (a typed value, a click, a recompile) goes straight to the full
//! rebuild: the coarse rock's rebuild and picture would put off the full rock by about a third
//! of its time, for a blurred rock shown a hundred milliseconds earlier. A graph whose coarse
//! rock took longer than [`coarse_budget_ms`] goes without it until its next recompile (which
//! tries again): its edits' frames stay as short as the pieces'.

use super::error::EditorError;
use crate::compile::{shaders::ShaderLibrary, CompiledGraph};
use crate::gpu::swarm::Swarm;
use crate::gpu::water::{Water, WaterConfig, WaterStats};
use crate::gpu::{
    BuiltGraph, Camera, Drawing, GpuContext, GpuError, Layer, Quality, RenderTarget, Retired,
    Scene, SceneConfig, Work,
};
use crate::graph::{Swarm as SwarmSettings, Waterfall};
use crate::volume::Volume;
use std::collections::VecDeque;
use std::sync::mpsc;
use std::time::Instant;

/// What a picture was rendered with: the camera, whether the swarm was shown, the cut-away.
type Drawn = (Camera, bool, Option<(usize, f32)>);

/// Timings and counts the status bar shows.
#[derive(Debug, Clone, Default)]
pub struct PreviewStats {
    /// Wall milliseconds of the last rebuild of the coarse rock (see the module doc).
    pub coarse_ms: f64,
    /// Triangles in the mesh.
    pub triangles: u64,
    /// GPU milliseconds of density, lighting and mesher in the last rebuild (when the adapter
    /// has timestamp queries).
    pub stage_ms: Option<[f64; 3]>,
    /// Whether the mesher ran in the lighting stage's pass (so `stage_ms`'s lighting holds
    /// most of the mesh's time, [`crate::gpu::StageTuning::mesher_beside_march`]).
    pub mesh_in_lighting: bool,
    /// Wall milliseconds from the start of the last rebuild until its mesh was done.
    pub rebuild_ms: f64,
    /// Wall milliseconds of the last render into the texture (until the GPU finished).
    pub render_ms: f64,
    /// Wall milliseconds of the last pipeline creation (a topology change; built on a thread of
    /// its own, so no frame waits for it).
    pub pipelines_ms: f64,
    /// Stage runs so far (density + lighting + mesh over the whole volume).
    pub rebuilds: u64,
    /// Pipeline sets put in use so far (a new scene or a new graph).
    pub pipeline_builds: u64,
    /// Pipeline sets built but dropped, because a newer recompile came while they were built.
    pub pipelines_dropped: u64,
    /// Pipelines of a graph shown before put back in use instead of built (see
    /// [`LiveScene::forget_recent`]).
    pub pipelines_reused: u64,
    /// Pictures rendered so far.
    pub renders: u64,
    /// Devices made after the one before was lost.
    pub device_resets: u64,
}

/// Samples of a draft preview volume, at most: the seed's 96 x 256 x 96 box at 49 x 130 x 49.
/// In the editor's half-resolution software pictures, where a cell of 64 x 170 x 64 spanned
/// about a pixel, the rock looks the same, and llvmpipe sets up about half the triangles.
pub const DRAFT_SAMPLES: u64 = 48 * 129 * 48;

/// Milliseconds the coarse rock's rebuild may take in the frame of an edit, when the last picture
/// took `picture_ms`: `share` of it ([`COARSE_SHARE`] unless a caller set
/// [`LiveScene::coarse_share`]). With the coarse rock's own picture, cheaper than the full
/// one's, the frame of an edit (a topology edit's too) then stays within about one and a half
/// idle ones. On lavapipe the coarse rock of the default graph takes about a quarter of a
/// picture; that of the generated 295-node graph about one and a third, so that graph goes
/// without one.
fn coarse_budget_ms(share: f64, picture_ms: f64) -> f64 {
    share * picture_ms
}

/// See [`coarse_budget_ms`].
pub const COARSE_SHARE: f64 = 0.6;

/// The coarse rock has this many times fewer samples than the preview (see [`coarse_config`]),
/// but no fewer than [`COARSE_SAMPLES`].
const COARSE_DIVISOR: u64 = 27;

/// Samples of the coarse rock, at least: 22 x 57 x 22 for the seed's box.
const COARSE_SAMPLES: u64 = 22 * 58 * 22;

/// A preview volume of fewer samples has no coarse rock: it is rebuilt in about a frame.
const COARSE_MIN_SAMPLES: u64 = 128 * 1024;

/// The coarse rock a software preview of `cfg` shows while a param is dragged (see the module
/// doc): the same world box at a third of the resolution along each axis (a 27th of the
/// samples: at half, an eighth of 64 x 170 x 64, its rebuild alone took 55-65 ms of the frame of
/// the edit on lavapipe for the default graph, at a third 17-26 ms), or at [`COARSE_SAMPLES`]
/// where that is more (the draft's 49 x 130 x 49 at a third would be a blur); `None` for a
/// volume small enough not to need one.
pub fn coarse_config(cfg: &SceneConfig) -> Option<SceneConfig> {
    let samples: u64 = cfg.dims.iter().map(|d| u64::from(*d)).product();
    (samples >= COARSE_MIN_SAMPLES).then(|| SceneConfig {
        window_first: None,
        vertex_capacity: None,
        ..cfg
            .clone()
            .with_resolution((samples / COARSE_DIVISOR).max(COARSE_SAMPLES))
    })
}

/// What the preview computes for `cfg` on a software adapter, at any volume: the air texels
/// beside rock take their occlusion from the lattice around them instead of marching their
/// own rays, which would make each rebuild of the graph's own volume 2.5 times longer there.
/// `cascades bench` measures a rebuild of this config too (`preview_rebuild`).
pub fn software_preview_config(cfg: SceneConfig) -> SceneConfig {
    SceneConfig {
        march_surface: false,
        ..cfg
    }
}

/// The scene configuration of a draft preview of a graph whose own dims are `graph_dims`: the
/// same world box at a lower resolution (cubic cells, about [`DRAFT_SAMPLES`] samples) with
/// fewer occlusion rays and the texels next to rock interpolated rather than marched,
/// interactive on a software adapter.
pub fn draft_config(graph_dims: [u32; 3]) -> SceneConfig {
    SceneConfig {
        rays: 8,
        samples: 8,
        march_surface: false,
        ..SceneConfig::new(graph_dims).with_resolution(DRAFT_SAMPLES)
    }
}

/// What the rock is made of: the compiled graph, its parameter buffer, the volume to compute,
/// and revision counters that change whenever the graph or the params do (so an unchanged
/// input costs nothing).
pub struct GraphInputs<'a> {
    /// The last good compiled graph.
    pub compiled: &'a CompiledGraph,
    /// Changes whenever `compiled` is replaced.
    pub compiled_revision: u64,
    /// The shader library the graph compiled against.
    pub shaders: &'a ShaderLibrary,
    /// Parameter buffer contents for `compiled`.
    pub params: &'a [[f32; 4]],
    /// Changes whenever `params` is rewritten.
    pub params_revision: u64,
    /// The volume and shading the scene computes.
    pub config: SceneConfig,
    /// Whether the pointer is held: a param edit now is a dragged slider's, shown on the coarse
    /// rock first on a software adapter (see the module doc).
    pub dragging: bool,
}

/// The scene's layers over the rock: waterfalls and the swarm, with their revision counters.
pub struct LayerInputs<'a> {
    /// The shader library the layers' stages import from.
    pub shaders: &'a ShaderLibrary,
    /// The graph's waterfalls.
    pub waterfalls: &'a [Waterfall],
    /// Changes whenever `waterfalls` does.
    pub waterfalls_revision: u64,
    /// The graph's swarm settings (a count of 0: no swarm).
    pub swarm: SwarmSettings,
    /// Changes whenever `swarm` does.
    pub swarm_revision: u64,
}

/// What one frame shows and how far it moves.
#[derive(Debug, Clone, Copy)]
pub struct FrameInputs {
    /// The camera the picture is rendered from (its target also steers the roaming window).
    pub camera: Camera,
    /// Seconds the water and swarm move this frame; `None` while paused.
    pub step_dt_s: Option<f32>,
    /// Whether the swarm is stepped and drawn.
    pub show_swarm: bool,
    /// Whether the window's other GPU work (the node thumbnails': a stage built, the grid run,
    /// its pictures made) is under way: on a software adapter the water and swarm then wait as
    /// they do for the scene's own rebuild.
    pub others_busy: bool,
    /// Remove every water particle first (the waterfalls start again).
    pub reset_water: bool,
    /// A cut-away: the axis (0 X, 1 Y, 2 Z) and where the plane crosses it, 0 to 1 across the
    /// volume; the rock, water and dragonflies between it and the camera are not drawn.
    pub cut: Option<(usize, f32)>,
}

/// What an update produced for the user: errors (the last good scene stays on screen) and
/// notes about the waterfalls.
#[derive(Debug, Default)]
pub struct Outcome {
    /// Failures, each to be reported once.
    pub errors: Vec<EditorError>,
    /// Notices (a waterfall that found no rock, ...).
    pub notes: Vec<String>,
    /// A new scene was made this update (the camera may want framing again).
    pub new_scene: bool,
    /// The device was lost this update: what the preview says while it makes a new one.
    pub device_lost: Option<String>,
}

impl Outcome {
    /// Adds a GPU failure of `what` ("preview picture", ...).
    pub fn gpu(&mut self, what: &'static str, e: GpuError) {
        self.errors.push(EditorError::Preview {
            what,
            source: Box::new(e),
        });
    }
}

/// Replaced pipelines [`LiveScene`] holds at most, waiting for their release.
const MAX_RETIRED: usize = 4;

/// Graphs shown before whose pipelines [`LiveScene`] keeps, to put back in use when one comes
/// back (an undo, a node muted and unmuted): on lavapipe a 295-node graph's took 5.9-6.1 s to
/// build, on an NVIDIA H200 without the driver's shader cache 5.6-7.2 s.
const MAX_RECENT: usize = 3;

/// Seconds between attempts to make a new device when the last one failed.
const DEVICE_RETRY_S: f64 = 2.0;

/// Wall milliseconds of the window's own work (its UI, before the preview) and stage work
/// together that one frame of a rebuild spread over frames (software adapters) aims at, at
/// least. A frame of a rebuild neither steps the water nor renders a picture, so its pieces
/// may also take what the last picture took (the step with it): such a frame costs about what
/// an idle one does. Either way at least one band.
pub const PIECE_BUDGET_MS: f64 = 40.0;

/// The editor's [`LiveScene::spread_ms`] on a GPU: a rebuild after one that took longer than
/// this goes over frames in pieces of about this much, so that with a large graph's UI (about
/// 12 ms at 300 nodes) and the picture a frame stays within two of a 60 Hz display's (a card
/// at its idle clock took 16-25 ms for the 295-node graph's rebuild, 6-7 ms at full clock).
pub const GPU_SPREAD_MS: f64 = 12.0;

/// Milliseconds the pieces of a rebuild may take in a frame whose UI took `ui_ms`, when the
/// last picture took `picture_ms`, for a frame that aims at `frame_ms` (see
/// [`PIECE_BUDGET_MS`]).
fn piece_budget_ms(frame_ms: f64, ui_ms: f64, picture_ms: f64) -> f64 {
    (frame_ms - ui_ms).max(picture_ms)
}

/// How many pieces that cost `ms_each` so far fit in `left_ms`: none while the cost is unknown,
/// any number when it was nothing.
fn how_many_fit(left_ms: f64, ms_each: Option<f64>) -> i32 {
    match ms_each {
        Some(ms) if ms > 0.0 => (left_ms / ms).floor().clamp(0.0, f64::from(i32::MAX)) as i32,
        Some(_) => i32::MAX,
        None => 0,
    }
}

/// Slices a band of density or lighting is a multiple of: the height of the stages' workgroups
/// (shaders/density.wgsl, lighting.wgsl), so no band runs idle threads. Also the first band of
/// a stage whose cost per slice is not known yet (a new graph's density, a new scene's
/// lighting).
const BAND_SLICES: i32 = crate::gpu::VOLUME_WORKGROUP[1] as i32;

/// What the pieces of a rebuild spread over frames cost, measured as they run: wall
/// milliseconds per density slice (the graph's), per lighting slice and per mesh chunk (the
/// volume's).
#[derive(Debug, Clone, Copy, Default)]
struct PieceCosts {
    density_ms_per_slice: Option<f64>,
    lighting_ms_per_slice: Option<f64>,
    chunk_ms: Option<f64>,
}

/// Pipelines of a recompiled graph being built on a thread of their own.
struct PipelineBuild {
    /// The compiled revision they are built for.
    revision: u64,
    /// Where the build sends them (or its error) when it is done.
    done: mpsc::Receiver<Result<BuiltGraph, GpuError>>,
}

/// The preview's GPU state; see the module doc.
pub struct LiveScene {
    ctx: GpuContext,
    /// The device was lost: make a new one before anything else.
    needs_device: bool,
    /// When making a new device last failed (it is tried again after [`DEVICE_RETRY_S`]).
    device_failed_at: Option<Instant>,
    /// The inputs (config, compiled and params revisions) of a scene that failed to build: not
    /// tried again every frame.
    failed: Option<(SceneConfig, u64, u64)>,
    scene: Option<Scene>,
    /// The coarse rock (software adapters; see the module doc).
    coarse: Option<Scene>,
    /// Whether the picture shows the coarse rock: a rebuild of the scene is under way.
    coarse_shown: bool,
    /// This frame's param edit rebuilt the coarse rock: the scene's rebuild gets what its
    /// rebuild and picture leave of the frame.
    coarse_rebuilt: bool,
    /// The frame before this one rebuilt the coarse rock too: edits come frame after frame (a
    /// dragged slider), and the next would supersede this one's pieces.
    coarse_rebuilt_before: bool,
    /// The coarse rock's last rebuild took more than [`coarse_budget_ms`]: not used until the
    /// next recompile.
    coarse_too_slow: bool,
    /// New pipelines went in since the last rebuild was queued: the next one is a recompile's.
    recompiled: bool,
    /// The queued rebuild is a recompile's: its pieces take about what a picture does rather
    /// than [`Self::piece_budget_ms`], so that its frames cost about an idle one (a recompile
    /// already waits seconds for the compiler; a param edit wants its mesh soon).
    recompile_rebuild: bool,
    /// The params revision of the rock the last picture showed, and of the scene's last
    /// finished rebuild (the coarse rock, while shown, has `seen_params`).
    drawn_params: u64,
    built_params: u64,
    target: Option<RenderTarget>,
    config: Option<SceneConfig>,
    water: Option<Water>,
    swarm: Option<Swarm>,
    /// The newest compiled revision whose pipelines were asked for (in use, being built, or
    /// failed: not tried again).
    seen_compiled: u64,
    /// The compiled revision whose pipelines draw; the parameter buffer has its layout.
    drawn_compiled: u64,
    /// Pipelines being built for a newer compiled graph than the drawn one.
    building: Option<PipelineBuild>,
    /// Pipelines replaced by newer ones, released before a frame's UI once their successors'
    /// rebuild is done (see [`Retired`] and [`Self::sync_builds`]).
    retired: Vec<Retired>,
    /// The pipelines of the last graphs shown before the current one, oldest first, put back
    /// in use when the graph comes back (see [`Self::reuse_recent`]).
    recent: Vec<Retired>,
    seen_params: u64,
    /// The params the scene's last rebuild (done or under way) computes the rock from: an edit
    /// that leaves the density's slots of them as they are rebuilds nothing (see the module
    /// doc). Empty when the next edit must rebuild (new pipelines).
    queued_params: Vec<[f32; 4]>,
    seen_waterfalls: u64,
    seen_swarm: u64,
    /// The rest of a rebuild spread over frames.
    pending: VecDeque<Work>,
    /// What its pieces cost so far.
    costs: PieceCosts,
    /// On a GPU, whether the rebuild under way is spread over frames ([`Self::spread_ms`]).
    spreading: bool,
    /// Wall milliseconds of the pieces of the rebuild under way so far, and of the last whole
    /// rebuild (0 before the first).
    work_ms: f64,
    last_work_ms: f64,
    rebuild_started: Instant,
    stage_acc_ms: [f64; 3],
    /// Wall milliseconds of the last frame that drew a picture, from its water and swarm step
    /// to the drawn picture (0 before the first).
    picture_ms: f64,
    /// The same for the last picture of the coarse rock (0 before the first).
    coarse_picture_ms: f64,
    /// Something changed that the last picture does not show.
    stale: bool,
    /// A rebuild spread over frames came in: its picture is the next frame's (a frame either
    /// runs pieces of a rebuild or renders the new picture, so it costs about one of them).
    picture_due: bool,
    /// What the last picture was rendered with.
    rendered: Option<Drawn>,
    /// Counts and timings.
    pub stats: PreviewStats,
    /// Shading quality of the rock, for scenes made from now on.
    pub quality: Quality,
    /// Whether rebuilds run in pieces over several frames (software adapters).
    pub progressive: bool,
    /// The share of the last picture's time the coarse rock's rebuild may take (see
    /// [`coarse_budget_ms`]; default [`COARSE_SHARE`]).
    pub coarse_share: f64,
    /// What a frame of a rebuild spread over frames aims at, UI and pieces together (see
    /// [`PIECE_BUDGET_MS`], the default).
    pub piece_budget_ms: f64,
    /// On a GPU (not [`Self::progressive`]), the most a frame's share of a rebuild may take: a
    /// rebuild queued after one that took longer (a card at its idle clock, a slow one, a large
    /// graph) is spread over frames in pieces of about this much; `None`: every rebuild in the
    /// frame of its edit.
    pub spread_ms: Option<f64>,
    /// How pictures are drawn (supersampled; on software adapters directly, a quarter of the
    /// shading, inside a guard band).
    pub drawing: Drawing,
    /// Whether the rock's back faces are culled, for scenes made from now on (on software
    /// adapters: see `Scene::cull_back_faces`).
    pub cull_back_faces: bool,
}

impl LiveScene {
    /// The cut-away the last picture was drawn with.
    pub fn drawn_cut(&self) -> Option<(usize, f32)> {
        self.rendered.and_then(|(_, _, cut)| cut)
    }

    /// A live scene on `ctx`, with no scene until the first update.
    pub fn new(ctx: GpuContext) -> Self {
        LiveScene {
            ctx,
            needs_device: false,
            device_failed_at: None,
            failed: None,
            scene: None,
            coarse: None,
            coarse_shown: false,
            coarse_rebuilt: false,
            coarse_rebuilt_before: false,
            coarse_too_slow: false,
            recompiled: false,
            recompile_rebuild: false,
            drawn_params: u64::MAX,
            built_params: u64::MAX,
            target: None,
            config: None,
            water: None,
            swarm: None,
            seen_compiled: u64::MAX,
            drawn_compiled: u64::MAX,
            building: None,
            retired: Vec::new(),
            recent: Vec::new(),
            seen_params: u64::MAX,
            queued_params: Vec::new(),
            seen_waterfalls: u64::MAX,
            seen_swarm: u64::MAX,
            pending: VecDeque::new(),
            costs: PieceCosts::default(),
            spreading: false,
            work_ms: 0.0,
            last_work_ms: 0.0,
            rebuild_started: Instant::now(),
            stage_acc_ms: [0.0; 3],
            picture_ms: 0.0,
            coarse_picture_ms: 0.0,
            stale: true,
            picture_due: false,
            rendered: None,
            stats: PreviewStats::default(),
            quality: Quality::Medium,
            progressive: false,
            coarse_share: COARSE_SHARE,
            piece_budget_ms: PIECE_BUDGET_MS,
            spread_ms: None,
            drawing: Drawing::Supersampled,
            cull_back_faces: false,
        }
    }

    /// The GPU context everything runs on.
    pub fn ctx(&self) -> &GpuContext {
        &self.ctx
    }

    /// The scene, once one was made.
    pub fn scene(&self) -> Option<&Scene> {
        self.scene.as_ref()
    }

    /// The coarse rock, where the preview has one (see the module doc).
    pub fn coarse(&self) -> Option<&Scene> {
        self.coarse.as_ref()
    }

    /// Whether the picture shows the coarse rock (a rebuild of the scene is under way).
    pub fn shows_coarse(&self) -> bool {
        self.coarse_shown
    }

    /// The params revision of the rock in the last picture (the coarse rock's while it shows).
    pub fn drawn_params(&self) -> u64 {
        self.drawn_params
    }

    /// The render target the picture is drawn into, once there is one.
    pub fn target(&self) -> Option<&RenderTarget> {
        self.target.as_ref()
    }

    /// The volume configuration of the current scene.
    pub fn config(&self) -> Option<&SceneConfig> {
        self.config.as_ref()
    }

    /// Whether a rebuild is still under way, new pipelines are being built, or a lost device is
    /// being replaced (more frames are needed).
    pub fn busy(&self) -> bool {
        !self.pending.is_empty() || self.building.is_some() || self.picture_due || self.needs_device
    }

    /// The compiled revision whose pipelines draw the rock (after a recompile, the one before
    /// until the new pipelines are built); `None` before the first scene.
    pub fn pipelines_revision(&self) -> Option<u64> {
        self.scene.as_ref().map(|_| self.drawn_compiled)
    }

    /// How many replaced pipeline sets wait for their release (see [`Self::sync_builds`]).
    pub fn retired_pipelines(&self) -> usize {
        self.retired.len()
    }

    /// The compiled revision whose pipelines are being built, if any.
    pub fn building_revision(&self) -> Option<u64> {
        self.building.as_ref().map(|b| b.revision)
    }

    /// Whether the device was lost and no new one could be made yet.
    pub fn device_lost(&self) -> bool {
        self.needs_device
    }

    /// The water, once there is water.
    pub fn water(&self) -> Option<&Water> {
        self.water.as_ref()
    }

    /// The swarm, once there is one.
    pub fn swarm(&self) -> Option<&Swarm> {
        self.swarm.as_ref()
    }

    /// The water's counters (reads a few bytes back), once there is water.
    pub fn water_stats(&self) -> Option<WaterStats> {
        self.water.as_ref()?.stats(&self.ctx).ok()
    }

    /// A camera that frames the scene's volume, once there is a scene.
    pub fn framing_camera(&self) -> Option<Camera> {
        self.scene.as_ref().map(Scene::framing_camera)
    }

    /// Makes the render target `size_px` pixels; true when a new one was made (a texture that
    /// shows it must be pointed at it again).
    pub fn ensure_target(&mut self, size_px: [u32; 2]) -> Result<bool, GpuError> {
        if self.target.as_ref().is_some_and(|t| t.size == size_px) {
            return Ok(false);
        }
        if self.needs_device {
            return Err(GpuError::Lost("a new device is being made".into()));
        }
        self.target = Some(self.ctx.guarded("preview picture", || {
            RenderTarget::with_drawing(&self.ctx, size_px, self.drawing)
        })?);
        self.rendered = None;
        Ok(true)
    }

    /// The last rendered picture, read back (the editor copies it to the window's device);
    /// `None` before the first target.
    pub fn read_picture(&self) -> Option<Result<image::RgbaImage, GpuError>> {
        let target = self.target.as_ref()?;
        Some(self.ctx.read_picture(&target.color))
    }

    /// Looks for a lost device and for errors wgpu reported outside any scope: a lost device
    /// drops everything made on it, to be replaced by the next [`Self::sync_graph`] (a frame
    /// later, so the message is seen); a failed allocation drops the scene so it is built
    /// again; other errors are reported. Called by [`Self::sync_graph`] and
    /// [`Self::finish_frame`].
    pub fn check_device(&mut self, out: &mut Outcome) {
        if self.needs_device {
            return;
        }
        // The lost callback runs when wgpu polls the device.
        self.ctx.poll();
        if let Some(why) = self.ctx.lost() {
            let oom = why.to_lowercase().contains("memory");
            let note = if oom {
                format!("preview out of GPU memory: {why}; recreating the preview…")
            } else {
                format!("GPU device lost: {why}; recreating the preview…")
            };
            log::warn!("{note}");
            self.drop_gpu_state();
            self.needs_device = true;
            out.errors.push(EditorError::Preview {
                what: "preview",
                source: note.clone().into(),
            });
            out.device_lost = Some(note);
            return;
        }
        let errors = self.ctx.take_errors();
        if errors.is_empty() {
            return;
        }
        let oom = errors
            .iter()
            .any(|e| matches!(e, GpuError::OutOfMemory { .. }));
        if oom && self.scene.is_some() {
            // Whatever failed to allocate is invalid now: build the scene again (once; a
            // second failure stops at the scene's error scope).
            self.drop_gpu_state();
        }
        let more = errors.len() - 1;
        let mut errors = errors.into_iter();
        if let Some(first) = errors.next() {
            let first = if more > 0 {
                GpuError::Uncaptured(format!("{first} (and {more} more)"))
            } else {
                first
            };
            out.gpu("preview", first);
        }
    }

    /// Everything made on the device: a lost device's objects are useless, a failed
    /// allocation's scene is not to be trusted.
    fn drop_gpu_state(&mut self) {
        self.scene = None;
        self.recent.clear();
        self.retired.clear();
        self.coarse = None;
        self.coarse_shown = false;
        self.water = None;
        self.swarm = None;
        self.target = None;
        self.config = None;
        self.failed = None;
        self.pending.clear();
        // A build in flight sends to nobody; its pipelines die with the device.
        self.building = None;
        self.seen_compiled = u64::MAX;
        self.drawn_compiled = u64::MAX;
        self.seen_params = u64::MAX;
        self.seen_waterfalls = u64::MAX;
        self.seen_swarm = u64::MAX;
        self.rendered = None;
        self.stale = true;
        self.picture_due = false;
    }

    /// A new headless device in place of the lost one (the window's device, if the preview
    /// was on it, is not the preview's to replace); tried again every [`DEVICE_RETRY_S`].
    fn replace_device(&mut self, out: &mut Outcome) {
        if self
            .device_failed_at
            .is_some_and(|t| t.elapsed().as_secs_f64() < DEVICE_RETRY_S)
        {
            return;
        }
        match GpuContext::headless() {
            Ok(ctx) => {
                log::info!("preview device recreated on {}", ctx.adapter_name());
                self.ctx = ctx;
                self.needs_device = false;
                self.device_failed_at = None;
                self.stats.device_resets += 1;
            }
            Err(e) => {
                // Reported once, not on every retry.
                if self.device_failed_at.is_none() {
                    out.gpu("preview device", e);
                }
                self.device_failed_at = Some(Instant::now());
            }
        }
    }

    /// The density volume as it is now, read back (for rays cast from the picture).
    pub fn read_density(&self) -> Option<Result<Volume, GpuError>> {
        Some(self.scene.as_ref()?.read_density(&self.ctx))
    }

    /// Removes every water particle (the waterfalls start again).
    fn reset_water(&mut self) {
        if let Some(water) = self.water.as_mut() {
            water.reset(&self.ctx);
            self.stale = true;
        }
    }

    /// One whole frame: [`Self::sync_graph`], [`Self::ensure_target`], then
    /// [`Self::finish_frame`], into a picture of `size_px` pixels.
    pub fn update(
        &mut self,
        graph: &GraphInputs,
        layers: &LayerInputs,
        frame: &FrameInputs,
        size_px: [u32; 2],
    ) -> Outcome {
        let mut out = Outcome::default();
        self.sync_graph(graph, 0.0, &mut out);
        if !self.needs_device {
            if let Err(e) = self.ensure_target(size_px) {
                out.gpu("preview picture", e);
            }
        }
        self.finish_frame(layers, frame, &mut out);
        out
    }

    /// Brings the rock up to date with the graph: a new scene when the volume changes, new
    /// pipelines after a recompile (started on a thread, swapped in by a later update), the
    /// parameter buffer and a rebuild after a param edit, and this frame's piece of a rebuild.
    /// `ui_ms`: what the frame's UI took before this call (it counts against the piece's budget).
    pub fn sync_graph(&mut self, g: &GraphInputs, ui_ms: f64, out: &mut Outcome) {
        if std::mem::take(&mut self.picture_due) {
            self.stale = true;
        }
        if self.needs_device {
            self.replace_device(out);
        } else {
            self.check_device(out);
        }
        if self.needs_device {
            return;
        }
        let inputs = (g.config.clone(), g.compiled_revision, g.params_revision);
        let changed = self.config.as_ref() != Some(&g.config) || self.scene.is_none();
        if changed && self.failed.as_ref() != Some(&inputs) {
            self.make_scene(g, out);
        }
        if self.scene.is_none() {
            return;
        }
        self.sync_pipelines(g, out);
        if !out.new_scene {
            self.sync_params(g);
        }
        self.run_pending(ui_ms);
    }

    /// The rest of a frame, once the rock is in: the layers follow the graph, the water and
    /// the swarm take a step, the volume's window roams with the camera and the picture is
    /// rendered if anything it shows changed.
    pub fn finish_frame(&mut self, layers: &LayerInputs, frame: &FrameInputs, out: &mut Outcome) {
        if self.scene.is_none() {
            return;
        }
        self.finish_frame_on_device(layers, frame, out);
        // A device lost during this frame's work is told this frame.
        self.check_device(out);
    }

    fn finish_frame_on_device(
        &mut self,
        layers: &LayerInputs,
        frame: &FrameInputs,
        out: &mut Outcome,
    ) {
        self.sync_water(layers, out);
        self.sync_swarm(layers, out);
        if frame.reset_water {
            self.reset_water();
        }
        let t = Instant::now();
        let renders = self.stats.renders;
        if let Some(dt_s) = frame.step_dt_s {
            self.step(dt_s, frame.show_swarm, frame.others_busy);
        }
        self.follow(&frame.camera);
        self.render(&frame.camera, frame.show_swarm, frame.cut);
        let rendered = self.stats.renders != renders;
        if rendered {
            log::debug!(
                "preview: step and picture in {:.1} ms{}",
                t.elapsed().as_secs_f64() * 1e3,
                if self.coarse_shown {
                    " (the coarse rock)"
                } else {
                    ""
                }
            );
        }
        // The coarse rock's pictures are cheaper: they say nothing of the frames to come.
        if rendered {
            let ms = t.elapsed().as_secs_f64() * 1e3;
            if self.coarse_shown {
                self.coarse_picture_ms = ms;
            } else {
                self.picture_ms = ms;
            }
        }
    }

    /// A new scene for `g.config`; on failure what is on screen stays.
    fn make_scene(&mut self, g: &GraphInputs, out: &mut Outcome) {
        let t = Instant::now();
        self.config = Some(g.config.clone());
        let made = self.ctx.guarded("preview scene", || {
            Scene::new(&self.ctx, g.compiled, g.shaders, g.config.clone(), g.params)
        });
        match made {
            Ok(mut scene) => {
                self.failed = None;
                scene.quality = self.quality;
                scene.cull_back_faces = self.cull_back_faces;
                self.stats.pipelines_ms = t.elapsed().as_secs_f64() * 1e3;
                self.stats.pipeline_builds += 1;
                // Scene::new ran every stage already.
                self.stats.rebuild_ms = self.stats.pipelines_ms;
                self.stats.rebuilds += 1;
                if let Ok(m) = scene.mesh_stats(&self.ctx) {
                    self.stats.triangles = m.triangles();
                }
                self.coarse = self.make_coarse(&scene, g);
                // Its first edit tells (making it also allocated it).
                self.coarse_too_slow = false;
                self.coarse_shown = false;
                self.built_params = g.params_revision;
                // Built for the old scene's layouts.
                self.recent.clear();
                self.scene = Some(scene);
                self.seen_compiled = g.compiled_revision;
                self.drawn_compiled = g.compiled_revision;
                // Built for the old scene's layouts, and the new scene has the newest graph.
                self.building = None;
                self.seen_params = g.params_revision;
                self.queued_params = g.params.to_vec();
                self.pending.clear();
                self.costs = PieceCosts::default();
                self.stale = true;
                out.new_scene = true;
                // The layers belong to the scene's volumes: make them afresh.
                self.water = None;
                self.swarm = None;
                self.seen_waterfalls = u64::MAX;
                self.seen_swarm = u64::MAX;
            }
            Err(e) => {
                self.failed = Some((g.config.clone(), g.compiled_revision, g.params_revision));
                out.gpu("preview", e);
            }
        }
    }

    /// The coarse rock of `scene` on a software adapter, if its volume needs one; a failure is
    /// logged and leaves the preview without one.
    fn make_coarse(&self, scene: &Scene, g: &GraphInputs) -> Option<Scene> {
        let cfg = coarse_config(&g.config).filter(|_| self.progressive)?;
        let made = self.ctx.guarded("the preview's coarse rock", || {
            scene.sibling(&self.ctx, cfg, g.params)
        });
        match made {
            Ok(mut coarse) => {
                coarse.quality = self.quality;
                coarse.cull_back_faces = self.cull_back_faces;
                Some(coarse)
            }
            Err(e) => {
                log::warn!("no coarse rock while params are edited: {e}");
                None
            }
        }
    }

    /// Starts building the pipelines of a recompile, or puts finished ones in use, before the
    /// frame's UI (see [`Self::sync_pipelines`]): a recompile made between frames need not
    /// wait for the UI to start its build, and a build finished meanwhile is in use for the
    /// UI's edits. Nothing happens unless the scene is the one `g` asks for.
    ///
    /// Pipelines replaced earlier are released here too, once the rebuild that followed is
    /// done: a driver that destroys them on its queue's thread (lavapipe) does that beside the
    /// UI, not before a piece of that rebuild or a picture.
    pub fn sync_builds(&mut self, g: &GraphInputs, out: &mut Outcome) {
        if self.pending.is_empty() {
            Retired::release(self.retired.drain(..), &self.ctx);
        }
        if self.needs_device || self.config.as_ref() != Some(&g.config) {
            return;
        }
        self.sync_pipelines(g, out);
    }

    /// New pipelines after a recompile, built on a thread of their own: a finished build is put
    /// in use if its graph is still the newest (else dropped), then the newest graph is built
    /// if nothing is. A failure keeps the last good pipelines.
    fn sync_pipelines(&mut self, g: &GraphInputs, out: &mut Outcome) {
        if self.scene.is_none() {
            return;
        }
        let done = match self.building.as_ref().map(|b| b.done.try_recv()) {
            None | Some(Err(mpsc::TryRecvError::Empty)) => None,
            Some(Ok(result)) => Some(result),
            Some(Err(mpsc::TryRecvError::Disconnected)) => Some(Err(GpuError::Pipeline {
                stage: "graph pipelines".into(),
                message: "the build stopped without a result".into(),
            })),
        };
        let finished = done.and_then(|result| Some((result, self.building.take()?)));
        if let Some((result, build)) = finished {
            if build.revision == g.compiled_revision {
                self.install(build.revision, result, out);
            } else {
                // Overtaken by a newer recompile: neither its pipelines nor its error matter.
                self.stats.pipelines_dropped += 1;
            }
        }
        if self.seen_compiled != g.compiled_revision && self.reuse_recent(g) {
            // A build in flight is for an older graph now: its result will be dropped.
            self.seen_compiled = g.compiled_revision;
        }
        if self.building.is_none() && self.seen_compiled != g.compiled_revision {
            self.seen_compiled = g.compiled_revision;
            self.start_build(g, out);
        }
    }

    /// Starts building the pipelines of `g.compiled` on a thread of its own (on this one where
    /// the device cannot be shared: the result is taken the same way).
    fn start_build(&mut self, g: &GraphInputs, out: &mut Outcome) {
        let Some(scene) = self.scene.as_ref() else {
            return;
        };
        let job = scene.prepare_graph(&self.ctx, g.compiled, g.shaders);
        // On a software adapter a shader is compiled at its first dispatch or draw, which
        // would be a frame's (the rock's fragment shader took 230-270 ms there).
        let job = if self.progressive { job.warmed() } else { job };
        let (send, done) = mpsc::channel();
        let spawned = if self.ctx.one_thread() {
            // The device's calls wait for the build anyway (see `GpuContext::one_thread`).
            let _ = send.send(job.build());
            Ok(())
        } else {
            std::thread::Builder::new()
                .name("preview pipelines".into())
                .spawn(move || {
                    // Nobody listens when a newer scene or device came meanwhile.
                    let _ = send.send(job.build());
                })
                .map(drop)
        };
        match spawned {
            Ok(_) => {
                self.building = Some(PipelineBuild {
                    revision: g.compiled_revision,
                    done,
                });
            }
            Err(e) => out.errors.push(EditorError::Preview {
                what: "preview pipelines",
                source: Box::new(e),
            }),
        }
    }

    /// Puts built pipelines in use, with the parameter buffer of their layout (written by the
    /// next [`Self::sync_params`], which also queues the rebuild); a failed build keeps the last
    /// good pipelines and their params.
    fn install(&mut self, revision: u64, built: Result<BuiltGraph, GpuError>, out: &mut Outcome) {
        let Some(scene) = self.scene.as_mut() else {
            return;
        };
        let installed = built.and_then(|b| {
            let build_ms = b.build_ms;
            scene.install_graph(&self.ctx, b).map(|old| (build_ms, old))
        });
        match installed {
            Ok((build_ms, old)) => {
                log::debug!("preview: new pipelines in use (built in {build_ms:.1} ms)");
                self.stats.pipelines_ms = build_ms;
                self.stats.pipeline_builds += 1;
                self.swapped_in(revision, old);
            }
            Err(e) => out.gpu("preview pipelines", e),
        }
    }

    /// Puts the pipelines of a graph shown before back in use, if `g.compiled` is one whose
    /// pipelines are still kept (see [`MAX_RECENT`]): an undo of a topology edit, or a node
    /// muted and unmuted again, then builds nothing. Whether it did.
    fn reuse_recent(&mut self, g: &GraphInputs) -> bool {
        let Some(scene) = self.scene.as_mut() else {
            return false;
        };
        if self.recent.is_empty() {
            return false;
        }
        let Ok(sources) = scene.graph_sources(&self.ctx, g.compiled, g.shaders) else {
            return false;
        };
        let Some(i) = self.recent.iter().position(|r| r.built_from(&sources)) else {
            return false;
        };
        let kept = self.recent.remove(i);
        let old = scene.reuse_graph(&self.ctx, kept, g.compiled.layout.slot_count);
        log::debug!("preview: the pipelines of a graph shown before are in use again");
        self.stats.pipelines_ms = 0.0;
        self.stats.pipelines_reused += 1;
        self.swapped_in(g.compiled_revision, old);
        true
    }

    /// What putting another graph's pipelines in use asks of the rest: the coarse rock shares
    /// them, the pipelines they replaced are kept for a while, and the params are written and
    /// the rock rebuilt by the next [`Self::sync_params`].
    fn swapped_in(&mut self, revision: u64, old: Retired) {
        let Some(scene) = self.scene.as_ref() else {
            return;
        };
        self.recent.push(old);
        if self.recent.len() > MAX_RECENT {
            self.retired.push(self.recent.remove(0));
        }
        if let Some(coarse) = self.coarse.as_mut() {
            // The same pipelines as the scene's old ones: nothing of its own to keep.
            self.retired.push(coarse.share_graph(&self.ctx, scene));
            // Another graph, another cost: tried again.
            self.coarse_too_slow = false;
        }
        // Where `sync_builds` is not called, a few at most wait.
        if self.retired.len() > MAX_RETIRED {
            Retired::release(self.retired.drain(..), &self.ctx);
        }
        self.recompiled = true;
        self.drawn_compiled = revision;
        self.seen_params = u64::MAX; // the buffer may be new, and has a new layout: write it
        self.queued_params.clear(); // and the new graph's density is another: rebuild
        self.costs.density_ms_per_slice = None; // another graph, another cost
    }

    /// Lets go of the pipelines kept of graphs shown before (the next return to one of them
    /// builds its pipelines again; the bench measures builds so).
    pub fn forget_recent(&mut self) {
        self.retired.append(&mut self.recent);
    }

    /// Writes new params and queues a rebuild of the whole volume, unless only the material
    /// reads what changed (then the next picture shows them). Params of a graph whose
    /// pipelines are not in use yet wait for them: their slots are another layout's.
    fn sync_params(&mut self, g: &GraphInputs) {
        let Some(scene) = self.scene.as_mut() else {
            return;
        };
        if self.seen_params == g.params_revision || self.drawn_compiled != g.compiled_revision {
            return;
        }
        self.seen_params = g.params_revision;
        scene.write_params(&self.ctx, g.params);
        if g.compiled.same_density(&self.queued_params, g.params) {
            // The rock stands (or the rebuild under way brings the same one); the new shading
            // is the next picture's.
            if self.pending.is_empty() {
                self.built_params = self.seen_params;
            }
            self.stale = true;
            return;
        }
        self.queued_params.clear();
        self.queued_params.extend_from_slice(g.params);
        // A new edit supersedes whatever of the previous rebuild is left.
        self.recompile_rebuild = std::mem::take(&mut self.recompiled);
        let full = scene.full_work();
        self.spreading =
            !self.progressive && self.spread_ms.is_some_and(|most| self.last_work_ms > most);
        self.pending = if self.progressive || self.spreading {
            split_work(full)
        } else {
            vec![full].into()
        };
        self.work_ms = 0.0;
        self.rebuild_started = Instant::now();
        self.stage_acc_ms = [0.0; 3];
        // A coarse rock of an older edit is not shown over this one.
        self.coarse_shown = false;
        let coarse = self
            .coarse
            .as_mut()
            .filter(|_| g.dragging && !self.coarse_too_slow);
        if let Some(coarse) = coarse {
            let t = Instant::now();
            // All of it with the new params, over the scene's window (the graph's pipelines
            // are the scene's: see `install`).
            coarse.write_params(&self.ctx, g.params);
            coarse.rebuild_at(&self.ctx, centred_like(scene, coarse));
            self.ctx.wait();
            self.stats.coarse_ms = t.elapsed().as_secs_f64() * 1e3;
            self.coarse_too_slow =
                self.stats.coarse_ms > coarse_budget_ms(self.coarse_share, self.picture_ms);
            log::debug!(
                "coarse rock rebuilt in {:.1} ms (may take {:.1} ms)",
                self.stats.coarse_ms,
                coarse_budget_ms(self.coarse_share, self.picture_ms)
            );
            self.coarse_shown = true;
            self.coarse_rebuilt = true;
            self.stale = true;
        }
    }

    /// Runs this frame's share of the queued rebuild: all of it on a real GPU (same frame; in
    /// pieces of about [`Self::spread_ms`] when the last rebuild took longer), on a software
    /// adapter pieces of about [`piece_budget_ms`] together, so the window keeps answering
    /// while the rock is rebuilt.
    fn run_pending(&mut self, ui_ms: f64) {
        let coarse_frame = std::mem::take(&mut self.coarse_rebuilt);
        let dragged = coarse_frame && self.coarse_rebuilt_before;
        self.coarse_rebuilt_before = coarse_frame;
        if dragged || self.scene.is_none() || self.pending.is_empty() {
            return;
        }
        let frame = Instant::now();
        let mut budget_ms = match self.spread_ms.filter(|_| self.spreading) {
            Some(most) => most,
            None if self.recompile_rebuild => self.picture_ms,
            None => piece_budget_ms(self.piece_budget_ms, ui_ms, self.picture_ms),
        };
        // A frame that rebuilt the coarse rock also draws it: the scene's pieces get what that
        // leaves of the budget (the coarse rock's picture as the last one took, else as a full
        // one), so the frame of an edit costs about an idle one, and none is forced. While
        // edits come frame after frame (above) they get nothing: the drag's frames stay short.
        if coarse_frame {
            let picture_ms = if self.coarse_picture_ms > 0.0 {
                self.coarse_picture_ms
            } else {
                self.picture_ms
            };
            budget_ms -= self.stats.coarse_ms + picture_ms;
        }
        let mut first = !coarse_frame;
        loop {
            let left_ms = budget_ms - frame.elapsed().as_secs_f64() * 1e3;
            let piece = if self.progressive || self.spreading {
                self.next_piece(left_ms, first)
            } else {
                self.pending.pop_front().map(|w| (w, 0))
            };
            let Some((work, slices)) = piece else {
                break;
            };
            first = false;
            self.run_piece(&work, slices);
        }
        let Some(scene) = self.scene.as_mut() else {
            return;
        };
        if self.pending.is_empty() {
            self.last_work_ms = self.work_ms;
            self.stats.rebuild_ms = self.rebuild_started.elapsed().as_secs_f64() * 1e3;
            self.stats.rebuilds += 1;
            self.stats.stage_ms = Some(self.stage_acc_ms);
            self.stats.mesh_in_lighting = scene.pipeline_tuning().mesher_beside_march;
            let mut mesh = scene.mesh_stats(&self.ctx);
            // A param edit may have grown the surface past a chunk's mesh slot: only then grow
            // the slots and re-mesh, as a fresh scene does (one counter read otherwise).
            if mesh.as_ref().is_ok_and(|m| m.overflowed_chunks > 0) {
                scene.fit_mesh_or_warn(&self.ctx);
                mesh = scene.mesh_stats(&self.ctx);
            }
            if let Ok(m) = mesh {
                self.stats.triangles = m.triangles();
            }
            self.built_params = self.seen_params;
            self.coarse_shown = false;
            // Draw once the whole rebuild is in (not after every piece of it).
            if self.progressive {
                self.picture_due = true;
            } else {
                self.stale = true;
            }
        }
    }

    /// The next piece of a rebuild spread over frames, if it fits the `left_ms` of this frame
    /// (the `first` of a frame always does): density and lighting a band of slices sized by
    /// what a slice cost so far (in steps of [`BAND_SLICES`]), the mesh as many chunks as fit
    /// by what a chunk cost (one submission: each of their own cost a wait). With the slices it
    /// spans (0 for chunks).
    fn next_piece(&mut self, left_ms: f64, first: bool) -> Option<(Work, i32)> {
        let costs = self.costs;
        // The slices of `r` that fit, taken off its front.
        let carve = |r: &mut std::ops::Range<i32>, ms_per_slice: Option<f64>| {
            let fit = how_many_fit(left_ms, ms_per_slice);
            let fit = fit / BAND_SLICES * BAND_SLICES;
            let n = if first { fit.max(BAND_SLICES) } else { fit }.min(r.end - r.start);
            (n > 0).then(|| {
                let piece = r.start..r.start + n;
                r.start += n;
                piece
            })
        };
        // Each entry is one stage (see `split_work`).
        let front = self.pending.front_mut()?;
        let (piece, slices, rest) = if let Some(r) = front.density.as_mut() {
            let band = carve(r, costs.density_ms_per_slice)?;
            let slices = band.end - band.start;
            let piece = Work {
                density: Some(band),
                ..Default::default()
            };
            (piece, slices, r.end > r.start)
        } else if let Some(r) = front.lighting.first_mut() {
            let band = carve(r, costs.lighting_ms_per_slice)?;
            let slices = band.end - band.start;
            let piece = Work {
                lighting: vec![band],
                ..Default::default()
            };
            (piece, slices, r.end > r.start)
        } else {
            // As many chunks as fit, in one submission.
            let fit = how_many_fit(left_ms, costs.chunk_ms) as usize;
            let n = if first { fit.max(1) } else { fit }.min(front.chunks.len());
            if n == 0 {
                return None;
            }
            let piece = Work {
                chunks: front.chunks.drain(..n).collect(),
                ..Default::default()
            };
            let rest = !front.chunks.is_empty();
            (piece, 0, rest)
        };
        if !rest {
            self.pending.pop_front();
        }
        Some((piece, slices))
    }

    /// Runs one piece of a rebuild (waiting for it), adds its time to its stage and, on a
    /// software adapter, to what its kind of piece costs.
    fn run_piece(&mut self, work: &Work, slices: i32) {
        let Some(scene) = self.scene.as_ref() else {
            return;
        };
        let t = Instant::now();
        let times = scene.submit(&self.ctx, work, scene.has_timestamps());
        self.ctx.wait();
        let wall_ms = t.elapsed().as_secs_f64() * 1e3;
        self.work_ms += wall_ms;
        log::debug!(
            "rebuild piece: density {:?}, lighting {:?}, {} chunks in {wall_ms:.1} ms",
            work.density,
            work.lighting,
            work.chunks.len()
        );
        let stage = if work.density.is_some() {
            0
        } else if !work.lighting.is_empty() {
            1
        } else {
            2
        };
        match times {
            Some(s) => {
                self.stage_acc_ms[0] += s.density_ms;
                self.stage_acc_ms[1] += s.lighting_ms;
                self.stage_acc_ms[2] += s.mesh_ms;
            }
            None => self.stage_acc_ms[stage] += wall_ms,
        }
        if !self.progressive && !self.spreading {
            return;
        }
        let per_slice = (slices > 0).then(|| wall_ms / f64::from(slices));
        match stage {
            0 => self.costs.density_ms_per_slice = per_slice,
            1 => self.costs.lighting_ms_per_slice = per_slice,
            _ => self.costs.chunk_ms = Some(wall_ms / work.chunks.len().max(1) as f64),
        }
    }

    /// The water: made once per scene, then only fed new waterfalls.
    fn sync_water(&mut self, l: &LayerInputs, out: &mut Outcome) {
        let Some(scene) = self.scene.as_ref() else {
            return;
        };
        if self.water.is_none() && self.seen_waterfalls == u64::MAX {
            let made = self.ctx.guarded("preview water", || {
                Water::new(&self.ctx, scene, l.shaders, WaterConfig::default())
            });
            match made {
                Ok(w) => self.water = Some(w),
                Err(e) => {
                    out.gpu("preview water", e);
                    self.seen_waterfalls = l.waterfalls_revision;
                }
            }
        }
        let Some(water) = self.water.as_mut() else {
            return;
        };
        if self.seen_waterfalls != l.waterfalls_revision {
            self.seen_waterfalls = l.waterfalls_revision;
            let notes = water.set_waterfalls(&self.ctx, scene, l.waterfalls);
            match notes.len() {
                0 => {}
                1 => out.notes.push(notes[0].clone()),
                n => out.notes.push(format!("{} (and {} more)", notes[0], n - 1)),
            }
            self.stale = true;
        }
    }

    /// The swarm: made afresh whenever its settings change.
    fn sync_swarm(&mut self, l: &LayerInputs, out: &mut Outcome) {
        let Some(scene) = self.scene.as_ref() else {
            return;
        };
        if self.seen_swarm == l.swarm_revision {
            return;
        }
        self.seen_swarm = l.swarm_revision;
        self.swarm = None;
        if l.swarm.count > 0 {
            let made = self.ctx.guarded("preview swarm", || {
                Swarm::new(&self.ctx, l.shaders, scene, &l.swarm)
            });
            match made {
                Ok(s) => self.swarm = Some(s),
                Err(e) => out.gpu("preview swarm", e),
            }
        }
        self.stale = true;
    }

    /// Moves the water and the swarm on by `dt_s`. On a software adapter a rebuild spread over
    /// frames holds them until it is in, so each of its frames costs only its own piece, and so
    /// do new pipelines being built, the scene's, and (`others_busy`) the window's other GPU
    /// work: that work has the cores that a new picture every frame would take (the last
    /// picture stays; moving the camera or a new rock still draws).
    fn step(&mut self, dt_s: f32, show_swarm: bool, others_busy: bool) {
        let Some(scene) = self.scene.as_mut() else {
            return;
        };
        // Nor in the frame a rebuild spread over frames ends: its picture is the next frame's.
        if !self.pending.is_empty()
            || (self.progressive && (self.building.is_some() || others_busy || self.picture_due))
        {
            return;
        }
        if let Some(water) = self.water.as_mut() {
            water.step(&self.ctx, scene, dt_s, false);
            scene.time_s = water.time_s();
            self.stale = true;
        }
        if let Some(swarm) = self.swarm.as_mut().filter(|_| show_swarm) {
            swarm.step(&self.ctx, scene, dt_s);
            self.stale = true;
        }
    }

    /// Roaming: keeps the camera's target in the middle of the volume's window along Y.
    fn follow(&mut self, camera: &Camera) {
        let Some(scene) = self.scene.as_mut() else {
            return;
        };
        let rows = scene.config().dims[1] as i32;
        let want = (camera.target.y / scene.voxel_size()).floor() as i32 - rows / 2;
        if want != scene.window_first() && self.pending.is_empty() {
            let work = scene.scroll_to(&self.ctx, want);
            self.stale = true;
            // Other rock in the window: the status bar's count follows (the scroll read the
            // counters already, so nothing waits for long).
            if !work.chunks.is_empty() {
                if let Ok(m) = scene.mesh_stats(&self.ctx) {
                    self.stats.triangles = m.triangles();
                }
            }
        }
    }

    /// The layers drawn over the rock.
    fn layers(&self, show_swarm: bool) -> Vec<&dyn Layer> {
        let mut layers: Vec<&dyn Layer> = Vec::new();
        if let Some(w) = &self.water {
            layers.push(w);
        }
        if let Some(s) = self.swarm.as_ref().filter(|_| show_swarm) {
            layers.push(s);
        }
        layers
    }

    /// Renders the picture into the target when anything it shows changed.
    fn render(&mut self, camera: &Camera, show_swarm: bool, cut: Option<(usize, f32)>) {
        if !self.stale && self.rendered == Some((*camera, show_swarm, cut)) {
            return;
        }
        if let Some(scene) = self.scene.as_mut() {
            scene.cut = cut.map(|(axis, at)| crate::gpu::Cut::across(axis, at, scene.bounds()));
        }
        let (Some(scene), Some(target)) = (&self.scene, &self.target) else {
            return;
        };
        let t = Instant::now();
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        let rock = self.coarse.as_ref().filter(|_| self.coarse_shown);
        scene.render_with_rock(
            &self.ctx,
            &mut enc,
            target,
            camera,
            &self.layers(show_swarm),
            rock.unwrap_or(scene),
        );
        self.drawn_params = if rock.is_some() {
            self.seen_params
        } else {
            self.built_params
        };
        self.ctx.queue.submit([enc.finish()]);
        self.ctx.wait();
        self.stats.render_ms = t.elapsed().as_secs_f64() * 1e3;
        self.stats.renders += 1;
        self.rendered = Some((*camera, show_swarm, cut));
        self.stale = false;
    }

    /// The picture from `camera` at `size_px`, read back (a screenshot, rendered afresh into a
    /// target of its own); `None` before the first scene.
    pub fn picture(
        &self,
        camera: &Camera,
        size_px: [u32; 2],
        show_swarm: bool,
    ) -> Option<Result<image::RgbaImage, GpuError>> {
        let scene = self.scene.as_ref()?;
        Some(RenderTarget::new(&self.ctx, size_px).and_then(|target| {
            target.render_image_layers(&self.ctx, scene, camera, &self.layers(show_swarm))
        }))
    }
}

/// The first world slice of a window of `coarse`'s rows centred where `scene`'s window is.
fn centred_like(scene: &Scene, coarse: &Scene) -> i32 {
    // The middle row of each window, as a fresh scene's window is centred on world slice 0.
    let middle = |s: &Scene| (s.config().dims[1] as i32 - 1) / 2;
    let centre = (scene.window_first() + middle(scene)) as f32 * scene.voxel_size();
    (centre / coarse.voxel_size()).round() as i32 - middle(coarse)
}

/// A rebuild in the entries a software adapter runs it from, one stage each: the density, the
/// lighting ranges, the mesh chunks ([`LiveScene::next_piece`] cuts them into bands and runs of
/// chunks; each stage reads only what the ones before it wrote, so the pieces run in this
/// order).
fn split_work(full: Work) -> VecDeque<Work> {
    let mut out = VecDeque::new();
    if let Some(r) = full.density.filter(|r| r.end > r.start) {
        out.push_back(Work {
            density: Some(r),
            ..Default::default()
        });
    }
    for r in full.lighting.into_iter().filter(|r| r.end > r.start) {
        out.push_back(Work {
            lighting: vec![r],
            ..Default::default()
        });
    }
    if !full.chunks.is_empty() {
        out.push_back(Work {
            chunks: full.chunks,
            ..Default::default()
        });
    }
    out
}
