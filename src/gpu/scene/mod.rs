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
//! By job: this file holds the config types and the scene's state; `build` allocates it,
//! `work` is the window's arithmetic (pure, unit-tested), `encode` records and times the volume
//! stages, `read` copies results back, and `render` draws the rock and its layers.

mod build;
mod encode;
mod read;
mod render;
mod work;

pub use render::{Layer, RenderTarget};
pub use work::{wetness_dims, Work};

use super::rock_textures::RockTextures;
use super::stages::{FixedPipelines, GraphPipelines, Layouts};
use super::timestamps::Timestamps;
use super::volume_staging::VolumeStaging;
use super::{Camera, GpuContext, GpuError};
use crate::compile::{shaders::ShaderLibrary, CompiledGraph};
use glam::Vec3;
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

/// Sizes and counts of a scene.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneConfig {
    /// Density samples along X, Y, Z (cell corners).
    pub dims: [u32; 3],
    /// Occlusion rays per texel (the seed: 32).
    pub rays: u32,
    /// Samples per ray (the seed: 16).
    pub samples: u32,
    /// Ray length as a fraction of the volume's width (the seed: 0.2).
    pub ray_fraction: f32,
    /// Cell rows per mesh chunk.
    pub chunk_rows: u32,
    /// Total vertex capacity of the mesh buffers; `None` picks one from the dims.
    pub vertex_capacity: Option<u64>,
}

impl SceneConfig {
    /// The seed's lighting numbers at these dims.
    pub fn new(dims: [u32; 3]) -> Self {
        SceneConfig {
            dims,
            rays: 32,
            samples: 16,
            ray_fraction: 0.2,
            chunk_rows: 16,
            vertex_capacity: None,
        }
    }

    /// The default capacity: 96 vertices per texel of the three box faces (a rock's surface is
    /// a few times its box's area; marching cubes emits about 2 triangles per surface cell).
    pub fn default_capacity(&self) -> u64 {
        let [x, y, z] = self.dims.map(u64::from);
        96 * (x * y + y * z + z * x)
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
    /// Lighting stage.
    pub lighting_ms: f64,
    /// Mesher (all chunks and the indirect arguments).
    pub mesh_ms: f64,
    /// From the start of the first stage to the end of the last.
    pub total_ms: f64,
}

/// The volumes, mesh and renderers of one graph.
pub struct Scene {
    cfg: SceneConfig,
    voxel_size: f32,
    window: Window,
    slot_capacity: u32,
    layouts: Layouts,
    fixed: FixedPipelines,
    graph: GraphPipelines,
    params_buf: wgpu::Buffer,
    params_slots: u32,
    params_bg: wgpu::BindGroup,
    density_tex: wgpu::Texture,
    lighting_tex: wgpu::Texture,
    occlusion_tex: wgpu::Texture,
    /// Where the volume stages write instead of the textures, on devices that need it.
    staging: Option<VolumeStaging>,
    density_view: wgpu::TextureView,
    lighting_view: wgpu::TextureView,
    config_ring: wgpu::Buffer,
    ring_slots: u32,
    vertex_buf: wgpu::Buffer,
    counters_buf: wgpu::Buffer,
    draw_args_buf: wgpu::Buffer,
    density_bg: wgpu::BindGroup,
    occlusion_bg: wgpu::BindGroup,
    lighting_bg: wgpu::BindGroup,
    mesher_bg: wgpu::BindGroup,
    frame_buf: wgpu::Buffer,
    frame_bg: wgpu::BindGroup,
    wet_dims: [u32; 3],
    wet_buf: wgpu::Buffer,
    wet_bg: wgpu::BindGroup,
    rock_textures: RockTextures,
    timestamps: Option<Timestamps>,
    memory_bytes: u64,
    /// Rendering quality.
    pub quality: Quality,
    /// Seconds since the scene started (animates wetness noise and particles).
    pub time_s: f32,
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
        let [dx, dy, dz] = self.cfg.dims;
        let v = self.voxel_size;
        let lo = Vec3::new(-1.0, self.window.first as f32 * v, -1.0);
        let hi = Vec3::new(
            -1.0 + (dx - 1) as f32 * v,
            (self.window.first + dy as i32 - 1) as f32 * v,
            -1.0 + (dz - 1) as f32 * v,
        );
        (lo, hi)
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
        let graph = GraphPipelines::new(ctx, lib, &self.layouts, compiled)?;
        self.graph = graph;
        if compiled.layout.slot_count != self.params_slots {
            let (buf, bg) = build::params_buffer(ctx, &self.layouts, compiled.layout.slot_count);
            self.params_buf = buf;
            self.params_bg = bg;
            self.params_slots = compiled.layout.slot_count;
        }
        Ok(())
    }

    /// Writes the parameter buffer (a param edit: no new WGSL, no new pipelines). Extra or
    /// missing slots are ignored.
    pub fn write_params(&self, ctx: &GpuContext, slots: &[[f32; 4]]) {
        let n = slots.len().min(self.params_slots as usize);
        ctx.queue
            .write_buffer(&self.params_buf, 0, bytemuck::cast_slice(&slots[..n]));
    }

    /// Everything: density, lighting and every visible chunk.
    pub fn full_work(&self) -> Work {
        self.window.full_work()
    }

    /// Regenerates the whole volume and mesh (after a param edit or a new graph).
    pub fn rebuild(&mut self, ctx: &GpuContext) {
        let work = self.full_work();
        self.submit(ctx, &work, false);
    }

    /// Moves the window so it starts at world slice `first`, generating only what changed.
    pub fn scroll_to(&mut self, ctx: &GpuContext, first: i32) -> Work {
        let work = self.window.scroll(first, self.ray_length());
        self.submit(ctx, &work, false);
        work
    }

    /// Occlusion ray length in texels.
    fn ray_length(&self) -> f32 {
        self.cfg.ray_fraction * (self.cfg.dims[0] - 1) as f32
    }
}
