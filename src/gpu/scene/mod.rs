//! The [`Scene`]: the density and lighting volumes, the chunked marching-cubes mesh and the
//! renderers for one compiled graph, plus roaming along Y.
//!
//! Roaming: the volume holds world slices `[window_first, window_first + dims.y)`, slice `s`
//! in texel row `s mod dims.y`. The mesh is kept in chunks of `chunk_rows` cell rows; chunk `j`
//! covers world cell rows `[j * chunk_rows, (j + 1) * chunk_rows)` and lives in vertex slot
//! `j mod slots`. Moving the window generates density for the new slices only, re-lights them
//! plus the rows whose occlusion rays reach them, and re-meshes the chunks those rows touch.
//! The CPU only writes a few uniforms.
//!
//! World box and resolution are apart: a [`VolumeBox`] is the world a volume covers (the
//! graph's: X spans [-1, 1] at the graph's dims, cells are cubes, Y is `dims.y - 1` of them),
//! and `SceneConfig::dims` is how finely it is sampled; a draft samples the graph's box more
//! coarsely ([`SceneConfig::with_resolution`]). The cell size, the bounds (which the water's
//! and the swarm's box checks and the camera's framing read) all come from the two.
//!
//! By job: this file holds the config types and the scene's state; `limits` says what a
//! config costs and whether an adapter holds it (before anything is allocated), `build`
//! allocates it, `work` is the window's arithmetic (pure, unit-tested), `encode` records and
//! times the volume stages, `read` copies results back, and `render` draws the rock and its
//! layers.

mod build;
mod encode;
mod limits;
mod pipeline_job;
mod read;
mod render;
mod work;

pub use limits::{
    Footprint, MemoryBudget, BUDGET_ENV, DEFAULT_BUDGET_BYTES, MAX_AXIS_ANY_ADAPTER, VERTEX_BYTES,
};
pub use pipeline_job::{BuiltGraph, GraphJob, Retired};
pub use render::{Drawing, Layer, RenderTarget};
pub use work::{wetness_dims, Work};

use super::rock_textures::RockTextures;
use super::stages::{
    mesher_rows_within, params_binding, FixedPipelines, GraphPipelines, Layouts, StageTuning,
};
use super::timestamps::Timestamps;
use super::volume_staging::VolumeStaging;
use super::{Camera, GpuContext, GpuError};
use crate::compile::{shaders::ShaderLibrary, CompiledGraph, ParamsBinding};
use glam::Vec3;
use std::cell::Cell;
use work::Window;

/// Rendering quality of the rock.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Quality {
    /// Material and lighting only.
    Low,
    /// Plus the detail maps (colour and bump).
    #[default]
    Medium,
    /// Plus displacement mapping up close (10 + 5 ray-march steps per projection).
    High,
}

/// The world box a volume covers, apart from how finely it is sampled. X starts at -1 and Z
/// at -1 (the shaders' origin), Y is centred on 0 (the roaming window starts there); cells are
/// cubes at every resolution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VolumeBox {
    /// World size along X, Y, Z, from the first texel to the last.
    pub size: [f32; 3],
}

impl VolumeBox {
    /// The box of a volume sampled at its own resolution `dims`: X spans [-1, 1] (2 units over
    /// `dims.x - 1` cells), and Y and Z span `dims - 1` cells of that size. The graph's box is
    /// `VolumeBox::of_dims(graph.settings.dims)`; the seed's 96 x 256 x 96 gives 2 x 5.33 x 2.
    pub fn of_dims(dims: [u32; 3]) -> Self {
        let cells = dims.map(|d| d.saturating_sub(1).max(1) as f32);
        let cell = 2.0 / cells[0];
        VolumeBox {
            size: [2.0, cells[1] * cell, cells[2] * cell],
        }
    }

    /// World size of one (cubic) cell when `dims` samples cover the box: X's size over its
    /// cells.
    pub fn cell_size(&self, dims: [u32; 3]) -> f32 {
        self.size[0] / dims[0].saturating_sub(1).max(1) as f32
    }

    /// Samples that cover the box with `cells_x` cubic cells along X: Y and Z get as many cells
    /// of that size as come nearest their own size (within half a cell).
    pub fn dims_at(&self, cells_x: u32) -> [u32; 3] {
        let cells_x = cells_x.max(1);
        let cell = self.size[0] / cells_x as f32;
        let cells = |size: f32| ((size / cell).round() as u32).max(1);
        [
            cells_x.saturating_add(1),
            cells(self.size[1]).saturating_add(1),
            cells(self.size[2]).saturating_add(1),
        ]
    }
}

/// A cut-away: an axis-aligned plane through the volume; what lies between it and the camera
/// is not drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cut {
    /// The axis the plane is perpendicular to: 0 X, 1 Y, 2 Z.
    pub axis: usize,
    /// Where it crosses that axis, in world units.
    pub at: f32,
}

impl Cut {
    /// The plane as the shaders take it (`clip` in shaders/shared/frame.wgsl): the side towards
    /// `eye` is cut away.
    pub fn plane(&self, eye: Vec3) -> [f32; 4] {
        let axis = self.axis.min(2);
        let side = if eye[axis] >= self.at { 1.0 } else { -1.0 };
        let mut p = [0.0; 4];
        p[axis] = side;
        p[3] = side * self.at;
        p
    }

    /// The cut at `fraction` (0 to 1) of the way across `bounds` along `axis`.
    pub fn across(axis: usize, fraction: f32, (lo, hi): (Vec3, Vec3)) -> Self {
        let axis = axis.min(2);
        Cut {
            axis,
            at: lo[axis] + (hi[axis] - lo[axis]) * fraction.clamp(0.0, 1.0),
        }
    }
}

/// Sizes and counts of a scene.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneConfig {
    /// Density samples along X, Y, Z (cell corners): the volume's resolution.
    pub dims: [u32; 3],
    /// The world box the samples cover (the graph's, also for a draft of lower resolution).
    pub world: VolumeBox,
    /// Occlusion rays per texel (the seed: 32).
    pub rays: u32,
    /// Samples per ray (the seed: 16).
    pub samples: u32,
    /// Ray length as a fraction of the volume's width (the seed: 0.2).
    pub ray_fraction: f32,
    /// Cell rows per mesh chunk.
    pub chunk_rows: u32,
    /// March the occlusion of every air texel face to face with rock, where the mesh and the
    /// sliding water read it and where it changes fastest, as the seed does (within 0.01 of
    /// its march there), instead of interpolating it from the occlusion lattice like the other
    /// texels (within 0.035). About 2.4 times the lighting stage's time on lavapipe.
    pub march_surface: bool,
    /// Total vertex capacity of the mesh buffers; `None` picks one from the dims.
    pub vertex_capacity: Option<u64>,
    /// GPU memory the scene may take, in bytes; `None`: the adapter's budget
    /// ([`MemoryBudget::for_adapter`]).
    pub memory_budget: Option<u64>,
    /// The lowest world slice the window holds at the start; `None`: the window is centred on
    /// y = 0.
    pub window_first: Option<i32>,
    /// How the volume stages spread their work, which changes their time and not their
    /// texels; `None`: the adapter's ([`StageTuning::for_adapter`]).
    pub tuning: Option<StageTuning>,
}

impl SceneConfig {
    /// [`Self::tuning`], or the adapter's where it is `None` (its mesher rows as many as the
    /// adapter's workgroup memory holds).
    pub fn tuning_on(&self, ctx: &GpuContext) -> StageTuning {
        self.tuning.unwrap_or_else(|| {
            let t = StageTuning::for_adapter(
                ctx.is_software(),
                ctx.float32_filterable,
                self.occlusion_sample_spacing(),
            );
            let limit = ctx.device.limits().max_compute_workgroup_storage_size;
            StageTuning {
                mesher_rows: mesher_rows_within(t.mesher_rows, limit),
                ..t
            }
        })
    }

    /// Occlusion ray length in texels: `ray_fraction` of the volume's width.
    pub fn ray_length_texels(&self) -> f32 {
        self.ray_fraction * self.dims[0].saturating_sub(1) as f32
    }

    /// Texels between two samples of an occlusion ray: its length over its samples.
    pub fn occlusion_sample_spacing(&self) -> f32 {
        self.ray_length_texels() / self.samples.max(1) as f32
    }

    /// The seed's lighting numbers at these dims, over their own box
    /// ([`VolumeBox::of_dims`]).
    pub fn new(dims: [u32; 3]) -> Self {
        SceneConfig {
            dims,
            world: VolumeBox::of_dims(dims),
            rays: 32,
            samples: 16,
            ray_fraction: 0.2,
            chunk_rows: 16,
            march_surface: true,
            vertex_capacity: None,
            memory_budget: None,
            window_first: None,
            tuning: None,
        }
    }

    /// The same world box sampled more coarsely: every axis's cells scaled by one factor (so
    /// cells stay cubes) until the volume holds about `max_samples` samples; never finer than
    /// `self.dims`. The seed's 96 x 256 x 96 within 64 x 171 x 64 samples gives 64 x 170 x 64.
    pub fn with_resolution(self, max_samples: u64) -> Self {
        let samples: f64 = self.dims.iter().map(|d| f64::from(*d)).product();
        let factor = (max_samples as f64 / samples).cbrt().min(1.0);
        let cells_x = (f64::from(self.dims[0].saturating_sub(1)) * factor).round() as u32;
        SceneConfig {
            dims: self.world.dims_at(cells_x),
            ..self
        }
    }

    /// The world box the samples cover.
    pub fn world_box(&self) -> VolumeBox {
        self.world
    }

    /// World size of one cell.
    pub fn cell_size(&self) -> f32 {
        self.world.cell_size(self.dims)
    }

    /// The world box a fresh scene of this config covers, as [`Scene::bounds`] gives it.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.bounds_from(self.first_slice())
    }

    /// The lowest world slice a fresh scene of this config holds: `window_first`, or the one
    /// that centres the window on y = 0.
    pub fn first_slice(&self) -> i32 {
        self.window_first
            .unwrap_or_else(|| work::centred_first(self.dims[1]))
    }

    /// The slices beyond a cell row that its mesh depends on: a vertex's occlusion reads
    /// density as far as [`work::lighting_reach`] from its corners, and its normal the
    /// gradient one slice further. A window that holds this many slices on each side of a
    /// chunk meshes it as a window over the whole volume would.
    pub fn mesh_reach(&self) -> u32 {
        (work::lighting_reach(self.ray_length_texels()) + 1).max(1) as u32
    }

    /// The memory budget of a scene of this config on the adapter `info`: `memory_budget`
    /// when set, else [`MemoryBudget::for_adapter`].
    pub fn budget(&self, info: &wgpu::AdapterInfo) -> Result<MemoryBudget, GpuError> {
        match self.memory_budget {
            Some(bytes) => Ok(MemoryBudget {
                bytes,
                source: format!("the bake's limit of {} MiB", bytes >> 20),
            }),
            None => MemoryBudget::for_adapter(info),
        }
    }

    /// The world box of the window that starts at world slice `first`.
    fn bounds_from(&self, first: i32) -> (Vec3, Vec3) {
        let [dx, dy, dz] = self.dims.map(|d| i64::from(d) - 1);
        let v = self.cell_size();
        let lo = Vec3::new(-1.0, first as f32 * v, -1.0);
        let hi = Vec3::new(
            -1.0 + dx as f32 * v,
            (i64::from(first) + dy) as f32 * v,
            -1.0 + dz as f32 * v,
        );
        (lo, hi)
    }

    /// The first mesh buffer's capacity when none is given: 12 vertices per texel of the three
    /// box faces (a rock's surface is a few times its box's area; marching cubes emits about 2
    /// triangles per surface cell, so this is a guess, not a bound). The scene then sizes the
    /// buffer to the surface it meshed ([`Scene::fit_mesh`]). Saturates rather than overflows
    /// for absurd dims (which the limits refuse anyway).
    pub fn default_capacity(&self) -> u64 {
        let [x, y, z] = self.dims.map(u64::from);
        let faces = x
            .saturating_mul(y)
            .saturating_add(y.saturating_mul(z))
            .saturating_add(z.saturating_mul(x));
        faces.saturating_mul(12)
    }
}

/// What the mesher produced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MeshStats {
    /// Vertices written and drawn (3 per triangle).
    pub vertices: u64,
    /// Vertices the surface needed; more than `vertices` means some chunk overflowed.
    pub needed: u64,
    /// Total capacity.
    pub capacity: u64,
    /// Chunks that did not fit their slot.
    pub overflowed_chunks: u32,
}

impl MeshStats {
    /// Triangles drawn.
    pub fn triangles(&self) -> u64 {
        self.vertices / 3
    }
}

/// GPU time per stage of the last timed run, in milliseconds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StageTimes {
    /// Density stage.
    pub density_ms: f64,
    /// Lighting stage (where the mesher runs beside the occlusion march,
    /// [`crate::gpu::StageTuning::mesher_beside_march`], the mesher too).
    pub lighting_ms: f64,
    /// Mesher (all chunks), or where the mesher ran in the lighting stage's pass what of its
    /// vertices' occlusion pass did not run there too (0, and no pass of its own, in a rebuild
    /// of every chunk whose occlusion stage lights the texels beside rock).
    pub mesh_ms: f64,
    /// From the start of the first stage to the end of the last.
    pub total_ms: f64,
}

/// The volumes, mesh and renderers of one graph.
pub struct Scene {
    cfg: SceneConfig,
    voxel_size: f32,
    window: Window,
    /// Per mesh slot: its first vertex and capacity (the mesher's `slot_ranges`).
    slot_ranges: Vec<[u32; 2]>,
    slot_ranges_buf: wgpu::Buffer,
    layouts: Layouts,
    fixed: FixedPipelines,
    /// Shared with the scene's siblings ([`Scene::sibling`]).
    graph: std::sync::Arc<GraphPipelines>,
    params: build::ParamsBuffer,
    /// The seed (slot 0's first value, its bits) the parameter buffer holds; `None` while its
    /// contents are undefined (a new buffer).
    params_seed: Cell<Option<u32>>,
    /// The seed the noise table was last filled under: it is filled again only when
    /// `params_seed` differs (or is unknown), so a param edit that keeps the seed keeps it.
    table_seed: Cell<Option<u32>>,
    density_tex: wgpu::Texture,
    lighting_tex: wgpu::Texture,
    occlusion_tex: wgpu::Texture,
    /// The rock-block flags (shaders/shared/rock_blocks.wgsl), a texel a block.
    rock_blocks_tex: wgpu::Texture,
    /// Where the volume stages write instead of the textures, on devices that need it.
    staging: Option<VolumeStaging>,
    density_view: wgpu::TextureView,
    lighting_view: wgpu::TextureView,
    config_ring: wgpu::Buffer,
    ring_slots: u32,
    vertex_buf: wgpu::Buffer,
    table_buf: wgpu::Buffer,
    counters_buf: wgpu::Buffer,
    draw_args_buf: wgpu::Buffer,
    density_bg: wgpu::BindGroup,
    /// The density stage's noise table, for the pass that fills it.
    noise_table_bg: wgpu::BindGroup,
    rock_blocks_bg: wgpu::BindGroup,
    occlusion_bg: wgpu::BindGroup,
    lighting_bg: wgpu::BindGroup,
    mesher_bg: wgpu::BindGroup,
    /// Group 1 of the mesher and its occlusion pass: the lighting volume.
    mesher_lighting_bg: wgpu::BindGroup,
    /// The occlusion stage's group with a stand-in for the lighting volume's storage, for the
    /// fill's dispatch that also gives the mesh its occlusion, reading that volume
    /// ([`crate::gpu::stages::FixedPipelines::fill_and_mesh_occlusion`]); where that runs
    /// (not with volume staging, whose lighting volume is copied in only after the lighting pass).
    occlusion_fill_bg: Option<wgpu::BindGroup>,
    frame_buf: wgpu::Buffer,
    frame_bg: wgpu::BindGroup,
    wet_dims: [u32; 3],
    wet_buf: wgpu::Buffer,
    wet_bg: wgpu::BindGroup,
    /// Whether the wetness volume is the scene's own (not a sibling's, which the scene must
    /// not clear).
    owns_wetness: bool,
    rock_textures: RockTextures,
    timestamps: Option<Timestamps>,
    memory_bytes: u64,
    /// Rendering quality.
    pub quality: Quality,
    /// Whether the rock's back faces are culled: about half the triangles set up, for software
    /// adapters; where the rock meets the volume's sides its cut-open inside is then not drawn.
    pub cull_back_faces: bool,
    /// A cut-away through the volume, if any: the rock, water and dragonflies on the camera's
    /// side of the plane are not drawn, so tunnels and caves show.
    pub cut: Option<Cut>,
    /// Seconds since the scene started (animates wetness noise and particles).
    pub time_s: f32,
    /// Threads that march one texel's occlusion rays ([`StageTuning::ray_lanes`]). The
    /// tuning's other parts are the pipelines': the noise table the graph's
    /// ([`GraphPipelines::noise_table`], chosen when the scene is built and kept by every
    /// rebuild of them), the march and where the texels beside rock march the fixed ones'
    /// ([`FixedPipelines::new`]).
    ray_lanes: u32,
    /// Whether the graph's pipelines read the params as a uniform where they fit
    /// ([`StageTuning::uniform_params`]); the binding itself is theirs
    /// ([`GraphPipelines::params`]), and the parameter buffer's.
    uniform_params: bool,
}

impl Scene {
    /// The configuration the scene was made with.
    pub fn config(&self) -> &SceneConfig {
        &self.cfg
    }

    /// The baked rock texture sets the renderer samples.
    pub fn rock_textures(&self) -> &RockTextures {
        &self.rock_textures
    }

    /// GPU memory the scene allocated, in bytes.
    pub fn memory_bytes(&self) -> u64 {
        self.memory_bytes
    }

    /// Of [`Self::memory_bytes`], the staging buffers the volume stages write on adapters whose
    /// 3D storage textures bind one slice (GL); 0 elsewhere. [`SceneConfig::footprint`] leaves
    /// them out: on GL a scene takes this much more than its footprint.
    pub fn staging_bytes(&self) -> u64 {
        self.staging.as_ref().map_or(0, VolumeStaging::bytes)
    }

    /// The density volume (`r32float`, rows wrapped on Y; see the module docs).
    pub fn density_view(&self) -> &wgpu::TextureView {
        &self.density_view
    }

    /// The lighting volume (`rgba8unorm`: normal * 0.5 + 0.5, occlusion).
    pub fn lighting_view(&self) -> &wgpu::TextureView {
        &self.lighting_view
    }

    /// The wetness volume: `f32` per texel in [0, 1], half the density resolution per axis
    /// ([`wetness_dims`]), rows wrapped on Y like the density (world half-slice `s` in row
    /// `s mod dims.y`). Zero until a water stage writes it; read by the rock renderer.
    pub fn wetness_buffer(&self) -> &wgpu::Buffer {
        &self.wet_buf
    }

    /// Texels of the wetness volume along X, Y, Z.
    pub fn wetness_dims(&self) -> [u32; 3] {
        self.wet_dims
    }

    /// Layout of the frame uniforms (group 0 of every renderer).
    pub fn frame_layout(&self) -> &wgpu::BindGroupLayout {
        &self.layouts.frame
    }

    /// World size of one cell.
    pub fn voxel_size(&self) -> f32 {
        self.voxel_size
    }

    /// Lowest world slice the volume holds.
    pub fn window_first(&self) -> i32 {
        self.window.first
    }

    /// World-space box the volume covers now.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.cfg.bounds_from(self.window.first)
    }

    /// A camera that frames the volume.
    pub fn framing_camera(&self) -> Camera {
        let (lo, hi) = self.bounds();
        Camera::framing(lo, hi)
    }

    /// Replaces the graph's pipelines (after a topology change). On error the old pipelines
    /// stay in use and the scene is unchanged.
    pub fn set_graph(
        &mut self,
        ctx: &GpuContext,
        compiled: &CompiledGraph,
        lib: &ShaderLibrary,
    ) -> Result<(), GpuError> {
        let graph = GraphPipelines::new(
            ctx,
            lib,
            &self.layouts,
            compiled,
            self.graph.noise_table,
            self.params_binding(ctx, compiled),
        )?;
        // The command line's: nothing to wait for.
        drop(self.use_graph(ctx, std::sync::Arc::new(graph), compiled.layout.slot_count));
        Ok(())
    }

    /// How this scene's pipelines for `compiled` bind its parameter buffer.
    fn params_binding(&self, ctx: &GpuContext, compiled: &CompiledGraph) -> ParamsBinding {
        params_binding(ctx, self.uniform_params, compiled.layout.slot_count)
    }

    /// Draws and computes with `graph`, whose parameter layout has `slots` slots: a parameter
    /// buffer of that size and binding when the current one differs (its contents are then
    /// undefined: write the params next).
    fn use_graph(
        &mut self,
        ctx: &GpuContext,
        graph: std::sync::Arc<GraphPipelines>,
        slots: u32,
    ) -> Retired {
        let old = std::mem::replace(&mut self.graph, graph);
        if slots != self.params.slots || self.graph.params != self.params.binding {
            self.params = build::ParamsBuffer::new(ctx, &self.layouts, slots, self.graph.params);
            self.params_seed.set(None);
        }
        Retired(old)
    }

    /// Writes the parameter buffer (a param edit: no new WGSL, no new pipelines). Extra or
    /// missing slots are ignored.
    pub fn write_params(&self, ctx: &GpuContext, slots: &[[f32; 4]]) {
        let n = slots.len().min(self.params.slots as usize);
        ctx.queue
            .write_buffer(&self.params.buf, 0, bytemuck::cast_slice(&slots[..n]));
        if n > 0 {
            self.params_seed.set(Some(slots[0][0].to_bits()));
        }
    }

    /// Everything: density, lighting and every visible chunk.
    pub fn full_work(&self) -> Work {
        self.window.full_work()
    }

    /// [`Self::rebuild`] over the window moved to start at world slice `first` (what a scroll
    /// there would generate is part of the rebuild; the wetness of the slices that entered is
    /// cleared all the same).
    pub fn rebuild_at(&mut self, ctx: &GpuContext, first: i32) {
        let dry = self.window.scroll(first, self.ray_length()).dry;
        let work = Work {
            dry,
            ..self.full_work()
        };
        self.submit(ctx, &work, false);
        self.fit_mesh_or_warn(ctx);
    }

    /// Regenerates the whole volume and mesh (after a param edit or a new graph), growing the
    /// mesh buffer if the surface outgrew it ([`Self::fit_mesh`]).
    pub fn rebuild(&mut self, ctx: &GpuContext) {
        let work = self.full_work();
        self.submit(ctx, &work, false);
        self.fit_mesh_or_warn(ctx);
    }

    /// Moves the window so it starts at world slice `first`, generating only what changed (and
    /// growing the mesh buffer if the new chunks outgrew it).
    pub fn scroll_to(&mut self, ctx: &GpuContext, first: i32) -> Work {
        let work = self.window.scroll(first, self.ray_length());
        self.submit(ctx, &work, false);
        if !work.chunks.is_empty() {
            self.fit_mesh_or_warn(ctx);
        }
        work
    }

    /// [`Self::fit_mesh`], a failure logged rather than returned (the mesh keeps its slots and
    /// [`Self::mesh_stats`] reports the overflow).
    pub fn fit_mesh_or_warn(&mut self, ctx: &GpuContext) {
        if let Err(e) = self.fit_mesh(ctx) {
            log::warn!("growing the mesh buffer: {e}");
        }
    }

    /// Bytes of the rock's own GPU memory: the density, lighting and occlusion volumes (and
    /// their staging buffers where the adapter needs them) plus the mesh's buffers; not the
    /// baked textures, uniforms or the wetness volume. `cascades bench` divides it by the
    /// samples (`gpu_bytes_per_voxel`).
    pub fn rock_bytes(&self) -> u64 {
        [&self.density_tex, &self.lighting_tex, &self.occlusion_tex]
            .into_iter()
            .map(build::texture_bytes)
            .sum::<u64>()
            + [
                &self.vertex_buf,
                &self.counters_buf,
                &self.draw_args_buf,
                &self.slot_ranges_buf,
            ]
            .into_iter()
            .map(wgpu::Buffer::size)
            .sum::<u64>()
            + self.staging_bytes()
    }

    /// Threads that march one texel's occlusion rays ([`StageTuning::ray_lanes`]).
    pub fn ray_lanes(&self) -> u32 {
        self.ray_lanes
    }

    /// The tuning the scene's fixed pipelines were built with (their march, where the texels
    /// beside rock march, the lattice's fill, the interpolating pass's texels, the mesher's
    /// rows and triangles; see [`super::FixedPipelines::tuning`]).
    pub fn pipeline_tuning(&self) -> &StageTuning {
        &self.fixed.tuning
    }

    /// How the graph's pipelines bind the parameter buffer ([`StageTuning::uniform_params`]):
    /// `uniform` or `storage`.
    pub fn params_binding_name(&self) -> &'static str {
        self.graph.params.name()
    }

    /// Occlusion ray length in texels ([`SceneConfig::ray_length_texels`]).
    fn ray_length(&self) -> f32 {
        self.cfg.ray_length_texels()
    }
}
