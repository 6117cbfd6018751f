//! Pipelines of the volume stages (density, lighting, mesher) and the renderers (sky, rock),
//! with the Rust mirrors of their uniforms. Explicit bind group layouts: the density sampler is
//! filtering only where the adapter can filter r32float.

use super::{bind, volume_staging, GpuContext, GpuError, Quality};
use crate::compile::shaders::{ShaderError, ShaderLibrary};
use crate::compile::{CompiledGraph, ParamsBinding, PARAMS_BINDING, PARAMS_GROUP};

/// Mirror of `VolumeConfig` in shaders/shared/volume.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct VolumeConfig {
    pub dims: [u32; 3],
    pub window_first: i32,
    pub voxel_size: f32,
    pub first: i32,
    pub count: u32,
    pub chunk_rows: u32,
    pub ray_length: f32,
    pub samples: u32,
    pub rays: u32,
    pub vertex_capacity: u32,
    pub slots: u32,
    pub rows_per_thread: u32,
    /// Where the texels beside rock are marched: [`SURFACE_INTERPOLATED`] and after.
    pub march_surface: u32,
    /// Threads that march one texel's occlusion rays together ([`StageTuning::ray_lanes`]).
    pub ray_lanes: u32,
}

/// Mirror of `Frame` in shaders/shared/frame.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FrameUniform {
    pub view_proj: [[f32; 4]; 4],
    pub inv_view_proj: [[f32; 4]; 4],
    pub eye: [f32; 4],
    pub light_dirs: [[f32; 4]; 3],
    pub light_colors: [[f32; 4]; 3],
    pub params: [f32; 4],
    pub clip: [f32; 4],
}

/// Mirror of `WetVolume` in shaders/shared/wetness.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct WetVolumeUniform {
    pub dims: [u32; 3],
    pub cell: f32,
}

/// Bytes between two configs in the config ring (the dynamic offset alignment).
pub const CONFIG_STRIDE: u64 = 256;
/// Most rays the lighting stage's uniform holds.
pub const MAX_RAYS: usize = 64;

/// Threads of a workgroup of the volume stages (density, occlusion, lighting) along X, world
/// slices and Z: `VOLUME_WORKGROUP_*` in shaders/shared/volume.wgsl. Eight along X fill a CPU
/// adapter's 8-wide vectors row by row (on llvmpipe those stages ran in half the time they took
/// in groups of 4 x 4 x 4); 256 threads, the most every adapter must allow.
pub const VOLUME_WORKGROUP: [u32; 3] = [8, 4, 8];

/// Workgroups a volume stage dispatches to cover `texels` (X, slices, Z) with threads.
pub fn volume_workgroups(texels: [u32; 3]) -> [u32; 3] {
    std::array::from_fn(|i| texels[i].div_ceil(VOLUME_WORKGROUP[i]))
}

/// How the volume stages spread their work over an adapter's threads and memory: the same
/// texels whatever the choice (a GPU test holds them to it), only the time differs, and what
/// is fastest differs between GPUs and CPU adapters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StageTuning {
    /// Threads that march one texel's occlusion rays together, 1 to 256 (`march_lanes` in
    /// shaders/shared/march_list.wgsl). On a GPU a workgroup's texels each marching all 32 rays
    /// leave too few threads at work to hide the samples' latency: four lanes a texel (each
    /// taking every fourth ray) took the lighting stage on an H100 from 0.70 to 0.49 ms at
    /// 96 x 256 x 96 and from 11.9 to 10.4 ms at 512^3 with [`OcclusionMarch::BlockExits`];
    /// with the batched marches eight did best while a texel's lanes sat on adjacent threads
    /// (H200: 0.354 / 0.335 / 0.352 ms for 4 / 8 / 16 at 96 x 256 x 96, 8.36 / 8.14 / 8.26 ms
    /// at 512^3). Since adjacent threads take the same lane of adjacent texels (one ray
    /// direction a warp), sixteen do: lighting on an H200 0.265 / 0.247-0.248 / 0.243-0.244 /
    /// 0.240 ms for 4 / 8 / 16 / 32 at 96 x 256 x 96, 7.15 / 6.80-6.81 / 6.73-6.74 / 6.81 ms at
    /// 512^3. Where a ray's samples are close ([`OcclusionMarch::Batches`]) thirty-two do
    /// better still: rebuild on an H100 at 64 x 170 x 64 0.179-0.180 against 0.182-0.183 ms,
    /// 96 x 256 x 96 0.350 against 0.351-0.353, 128^3 0.307-0.308 against 0.311-0.312, 160^3
    /// 0.594 against 0.605 (H200 at 96 x 256 x 96: 0.345 against 0.346-0.347), but at 192^3
    /// 0.940-0.942 against 0.934-0.936 ms and at 512^3 lighting 6.81 against 6.73-6.74 ms on an
    /// H200. A CPU adapter's vectors gain nothing from shorter marches: one lane, the plain
    /// march.
    pub ray_lanes: u32,
    /// Whether the density stage reads the first [`NOISE_TABLE_VOLUMES`] noise volumes from a
    /// table of their values (shaders/noise_table.wgsl, filled under the params' seed, again
    /// only when that changes) rather than hashing
    /// every lattice point it reads (eight a sample): the same values. On an H100 it took the
    /// density at 512^3 from 5.34 to 3.89 ms; on llvmpipe hashes cost nothing measurable. A
    /// choice of the density pipeline, so a scene's siblings ([`super::Scene::sibling`]) follow
    /// the scene's.
    pub noise_table: bool,
    /// How an occlusion ray takes its samples. A choice of the occlusion and lighting
    /// pipelines, so a scene's siblings follow the scene's.
    pub march: OcclusionMarch,
    /// Whether the air texels face to face with rock march their rays in the occlusion stage's
    /// dispatch, after the lattice's texels ([`SURFACE_WITH_LATTICE`]), rather than in the
    /// lighting pass ([`SURFACE_IN_LIGHTING`]). Where a volume is small each march alone leaves
    /// a card waiting on its samples (too few threads to hide their latency), and together
    /// they overlap; where it is large the card is busy either way and the occlusion stage's
    /// own test of every texel near rock (which the lighting pass makes anyway) costs more.
    /// Rebuild on an H100, `@cascades`, with / without (the same volumes):
    ///
    /// | | 96 x 256 x 96 | 128^3 | 160^3 | 192^3 | 256^3 | 384^3 | 512^3 |
    /// |---|---|---|---|---|---|---|---|
    /// | sample spacing (texels) | 1.19 | 1.59 | 1.99 | 2.39 | 3.19 | 4.79 | 6.39 |
    /// | with the lattice | 0.482 | 0.420 | 0.754 | 1.099 | 2.334 | 6.48 | 14.46 ms |
    /// | in the lighting pass | 0.510 | 0.458 | 0.763 | 1.073 | 2.066 | 5.89 | 13.14 ms |
    ///
    /// So GPUs march them with the lattice below [`SKIP_BLOCKS_FROM_SPACING`], where they also
    /// march in [`OcclusionMarch::Batches`]. A CPU adapter gains nothing from the overlap.
    pub surface_with_lattice: bool,
    /// Whether the graph's stages read its parameter buffer as a uniform where the graph's
    /// slots fit in one (`GpuContext::params_binding`) rather than always as storage
    /// ([`ParamsBinding`]): the same values. On llvmpipe a uniform's read is one load for all
    /// lanes, a storage read a load per lane with its bounds test (the density of
    /// `cascades.ron` at 96 x 256 x 96 took 97-158 ms instead of 570-590 ms). A choice of the
    /// graph's pipelines, so a scene's siblings follow the scene's.
    pub uniform_params: bool,
    /// Most cell rows one mesher thread classifies, each row's top face the next one's bottom
    /// (1 to [`MAX_MESHER_ROWS`]; a scene's threads take the most that divides its chunks' rows,
    /// `MAX_ROWS_PER_THREAD` in shaders/mesher.wgsl, through [`MESHER_ROWS_IMPORT`]). On an
    /// H100 four instead of one took the mesh at 96 x 256 x 96 from 0.069 to 0.053 ms (4 texel
    /// loads a cell instead of 8). On llvmpipe every workgroup barrier makes a workgroup's
    /// vectors take turns, and sixteen rows a thread (a quarter of the workgroups, so of the
    /// turns) took the mesh line at 96 x 256 x 96 from 135 / 149 to 105 / 124 ms (least /
    /// median of four runs each). GPUs keep four: eight took the mesh on an H200 from 0.050 to
    /// 0.073 ms at 96 x 256 x 96 and from 1.15 to 1.81 ms at 512^3. A choice of the mesher
    /// pipeline, so a scene's siblings follow the scene's.
    pub mesher_rows: u32,
    /// Whether a mesher thread writes a triangle's three vertices at a time rather than one
    /// (`VERTICES_PER_THREAD` in shaders/mesher.wgsl, through [`MESHER_ROWS_IMPORT`]): a
    /// third of the searches of the workgroup's cell list for the cell a vertex is of, which
    /// llvmpipe loads a lane at a time. The same vertices in the same order. On llvmpipe at
    /// 96 x 256 x 96 it took the mesh line from 98 / 98 to 82 / 83 ms and `preview_rebuild`
    /// from 417 / 419 to 394 / 400 ms (least / median of three runs each, taking turns; the
    /// whole emission of the vertices was 64 ms of those 98). A choice of the mesher
    /// pipeline, so a scene's siblings follow the scene's.
    pub mesher_triangles: bool,
    /// Whether the lighting pass takes the coarse lattice's occlusion at the fine lattice texels
    /// the occlusion stage left unmarched as it reads them (`LATTICE_FILL_IN_LIGHTING`,
    /// shaders/shared/coarse_occlusion.wgsl) rather than after a fill pass has written them
    /// (`fill` in shaders/occlusion.wgsl): the same values, one dispatch and the wait for it
    /// fewer, the coarse lattice read again at each texel beside such a one instead of once
    /// per lattice texel: on llvmpipe `preview_rebuild` at 96 x 256 x 96 took 559 / 628 ms
    /// against 430 / 435 ms with the pass (least / median of three runs each, taking turns).
    /// A choice of the occlusion and lighting pipelines, so a scene's siblings follow the
    /// scene's.
    pub fill_in_lighting: bool,
    /// Whether a thread of the interpolating lighting pass (`interpolate` in
    /// shaders/lighting.wgsl, where the pass marches nothing) lights four texels along X rather
    /// than two (`INTERPOLATE_TEXELS`): 3 lattice loads a texel instead of 4 and 5.5 densities
    /// instead of 6. The same values. On llvmpipe at 96 x 256 x 96 `preview_rebuild` took
    /// 401 / 431 ms against 410 / 447 ms with two (least / median of eight runs each, taking
    /// turns). A choice of the lighting pipeline, so a scene's siblings follow the scene's.
    pub interpolate_quads: bool,
    /// Whether the mesher runs in the lighting stage's pass, right after the occlusion
    /// stage's march and before the wait for it, rather than after the lighting stage: it
    /// reads only the density then, so a GPU runs it beside the march (no barrier between
    /// the two), and leaves each vertex a code of its edge where the occlusion goes
    /// (shaders/shared/mesher_occlusion_later.wgsl); a pass after the march stores the
    /// occlusion of the edge's air corner there (shaders/shared/mesh_occlusion.wgsl). The same
    /// vertices. Where the occlusion stage marches the texels beside rock
    /// (`surface_with_lattice`) it lights them all, so that pass runs in its fill's dispatch
    /// ([`FixedPipelines::fill_and_mesh_occlusion`]). On an H200 at 96 x 256 x 96 it took the
    /// rebuild from 0.363-0.365 to 0.346-0.347 ms (0.355-0.357 with the pass on its own after
    /// the lighting stage), at 512^3, where the card is busy either way, from 11.65-11.67 to
    /// 11.71-11.73 ms: GPUs take it where the rays' samples are close (below
    /// [`SKIP_BLOCKS_FROM_SPACING`]). A CPU adapter runs its dispatches one
    /// after the other, so gains nothing and would pay for the extra pass (llvmpipe at 64^3:
    /// mesh 11.3 against 15.9 ms). A choice of the mesher pipelines, so a scene's siblings
    /// follow the scene's.
    pub mesher_beside_march: bool,
}

/// Most cell rows a mesher thread can be tuned to ([`StageTuning::mesher_rows`]).
pub const MAX_MESHER_ROWS: u32 = 16;

/// Workgroup memory of the mesher at `rows` cell rows a thread (shaders/mesher.wgsl: 16 bytes
/// a cell of its list, 64 cells a row, and four words): 16 rows take 16,400 bytes, more than
/// the 16,384 every adapter must allow.
pub fn mesher_workgroup_bytes(rows: u32) -> u32 {
    16 * 64 * rows + 16
}

/// Texels a thread of the interpolating lighting pass lights along X
/// ([`StageTuning::interpolate_quads`]; `INTERPOLATE_TEXELS` in shaders/shared/march_kind.wgsl).
fn interpolate_texels(quads: bool) -> u32 {
    if quads {
        4
    } else {
        2
    }
}

/// The text in place of [`MESHER_ROWS_IMPORT`] for a mesher tuned to `rows` cell rows a thread
/// ([`StageTuning::mesher_rows`]), writing a triangle at a time or not
/// ([`StageTuning::mesher_triangles`]).
pub fn mesher_rows_source(rows: u32, triangles: bool) -> String {
    let vertices = if triangles { 3 } else { 1 };
    format!("const MAX_ROWS_PER_THREAD: u32 = {rows}u;\nconst VERTICES_PER_THREAD: u32 = {vertices}u;\n")
}

/// `rows` ([`StageTuning::mesher_rows`]), halved until the mesher's workgroup memory fits an
/// adapter's `limit` bytes.
pub fn mesher_rows_within(rows: u32, limit: u32) -> u32 {
    let mut rows = rows.max(1);
    while rows > 1 && mesher_workgroup_bytes(rows) > limit {
        rows /= 2;
    }
    rows
}

/// How a scene tuned by `uniform_params` ([`StageTuning::uniform_params`]) binds the
/// parameter buffer of a graph of `slots` slots.
pub fn params_binding(ctx: &GpuContext, uniform_params: bool, slots: u32) -> ParamsBinding {
    if uniform_params {
        ctx.params_binding(slots)
    } else {
        ParamsBinding::Storage
    }
}

/// Values of `VolumeConfig::march_surface` (`SURFACE_*` in shaders/shared/surface_texel.wgsl):
/// the air texels face to face with rock not marched but interpolated from the lattice
/// (the software preview's, see `live_scene::software_preview_config`).
pub const SURFACE_INTERPOLATED: u32 = 0;
/// See [`SURFACE_INTERPOLATED`]: marched by the lighting pass.
pub const SURFACE_IN_LIGHTING: u32 = 1;
/// See [`SURFACE_INTERPOLATED`]: marched by the occlusion stage, in the dispatch that marches
/// the lattice.
pub const SURFACE_WITH_LATTICE: u32 = 2;

/// How an occlusion ray takes its samples (`MARCH` in shaders/shared/occlusion_march.wgsl,
/// set through [`MARCH_KIND_IMPORT`]):
/// the same counts of escaping rays every way (a sample in a 4^3 block clear of rock is air),
/// at costs that differ with the adapter and with how far apart a ray's samples are (its
/// length over its samples: 1.19 texels at 96 x 256 x 96, 6.4 at 512^3). Lighting stage on an
/// H200 (which gives an H100's figures), `@cascades`, lanes a texel in brackets:
///
/// | | 96 x 256 x 96 | 128^3 | 160^3 | 192^3 | 256^3 | 320^3 | 384^3 | 512^3 |
/// |---|---|---|---|---|---|---|---|---|
/// | sample spacing (texels) | 1.19 | 1.59 | 1.99 | 2.39 | 3.19 | 3.99 | 4.79 | 6.39 |
/// | `BlockExits` (4) | 0.49 | 0.39 | 0.58 | 0.84 | 1.70 | 3.05 | 4.89 | 10.38 ms |
/// | `BlockExits` (8) | 0.50 | 0.41 | 0.60 | 0.90 | 1.82 | 3.28 | 5.26 | 11.11 ms |
/// | `Batches` (8) | 0.34 | 0.31 | 0.50 | 0.80 | 1.77 | 3.33 | 5.71 | 14.43 ms |
/// | `BatchesSkippingBlocks` (8) | 0.45 | 0.38 | 0.53 | 0.74 | 1.37 | 2.37 | 3.77 | 8.14 ms |
///
/// Where samples are close a ray's are few blocks apart and the density is small enough to
/// stay in the card's cache, so taking them all at once wins over waiting for each in turn;
/// where they are far apart most fall in clear blocks, which are worth looking up first. On
/// lavapipe (llvmpipe through Vulkan on the 2-core development machine, Mesa 22.3.6) batches
/// win at every spacing measured, and spare the density stage the rock-block flags: rebuild / `preview_rebuild`
/// at 49 x 130 x 49 91-119 / 53-65 ms against 105-135 / 60-72 ms with block exits (density
/// 9-11 against 13-20 ms), at 96 x 256 x 96 424-438 / 264-274 against 460-550 / 298-311 ms,
/// at 192^3 1103-1121 against 1321-1322 ms, at 256^3 (3.19 texels apart) 2634-2715 against
/// 3028-4562 ms (one process each, taking turns); in the editor's draft the density piece of
/// a param edit 10-17 against 19-28 ms. (Before the lighting pass's march list and the
/// interpolating pass, block exits had taken the lighting stage 836 ms at 96 x 256 x 96 and
/// batches 844.) The batches that skip blocks take about twice as long there. Through wgpu's
/// GL backend, where a sample is eight texel loads, block exits stay faster (see
/// [`StageTuning::for_adapter`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum OcclusionMarch {
    /// One sample at a time; a clear block is crossed in one step (a lookup per block entered).
    BlockExits,
    /// Four samples of a ray at once, every one taken; no block looked up.
    Batches,
    /// Four samples of a ray at once, their blocks looked up at once first and only the samples
    /// in blocks that may hold rock taken.
    BatchesSkippingBlocks,
}

/// Sample spacing (texels) from which GPUs march in [`OcclusionMarch::BatchesSkippingBlocks`]
/// rather than [`OcclusionMarch::Batches`]: on an H100 and an H200 batches are a little faster
/// at 1.99 (160^3), the skipping ones at 2.39 (192^3).
pub const SKIP_BLOCKS_FROM_SPACING: f32 = 2.0;

impl OcclusionMarch {
    /// Its name on the command line and in bench lines.
    pub fn name(self) -> &'static str {
        match self {
            OcclusionMarch::BlockExits => "block-exits",
            OcclusionMarch::Batches => "batches",
            OcclusionMarch::BatchesSkippingBlocks => "batches-skipping-blocks",
        }
    }

    /// Whether its rays look the rock-block flags up (shaders/shared/rock_blocks.wgsl): where
    /// they do not, the density stage leaves the flags pass out: at 96 x 256 x 96, where GPUs march
    /// in [`OcclusionMarch::Batches`], the density line went from 0.092 to 0.067 ms on an H200.
    pub fn reads_rock_blocks(self) -> bool {
        self != OcclusionMarch::Batches
    }

    /// The value of `MARCH` (shaders/shared/march_kind.wgsl, [`MARCH_KIND_IMPORT`]).
    pub fn shader_value(self) -> u32 {
        match self {
            OcclusionMarch::BlockExits => 0,
            OcclusionMarch::Batches => 1,
            OcclusionMarch::BatchesSkippingBlocks => 2,
        }
    }
}

/// The import that names the occlusion stages' march and whether the occlusion stage marches
/// the texels beside rock: its file holds the defaults (block exits, and not), and the fixed
/// pipelines resolve the stages with the tuning's in its place.
pub const MARCH_KIND_IMPORT: &str = "shared/march_kind";

/// The import that bounds the cell rows of a mesher thread ([`StageTuning::mesher_rows`]): its
/// file holds the default (four), and the fixed pipelines resolve the mesher with the tuning's.
pub const MESHER_ROWS_IMPORT: &str = "shared/mesher_rows";

/// Noise volumes in the density stage's table (`NOISE_TABLE_VOLUMES` in
/// shaders/shared/noise_hash.wgsl): the Noise Octave node's 16.
pub const NOISE_TABLE_VOLUMES: u64 = 16;

/// Bytes of the density stage's noise table: 16^3 values of 4 bytes a volume.
pub const NOISE_TABLE_BYTES: u64 = NOISE_TABLE_VOLUMES * 4096 * 4;

impl StageTuning {
    /// The fastest measured on this kind of adapter, for occlusion rays whose samples are
    /// `sample_spacing` texels apart and are filtered by the texture unit or not
    /// (`filters_density`: r32float filterable, see `GpuContext::float32_filterable`; else
    /// each sample is eight texel loads).
    pub fn for_adapter(software: bool, filters_density: bool, sample_spacing: f32) -> Self {
        if software {
            StageTuning {
                ray_lanes: 1,
                noise_table: false,
                // Where a sample is eight loads (llvmpipe through wgpu's GL backend) a ray
                // does better to skip clear blocks than to take every sample: lighting at
                // 49 x 130 x 49 289-358 ms with block exits against 365-440 ms with batches.
                march: if filters_density {
                    OcclusionMarch::Batches
                } else {
                    OcclusionMarch::BlockExits
                },
                surface_with_lattice: false,
                uniform_params: true,
                mesher_rows: 16,
                mesher_triangles: true,
                fill_in_lighting: false,
                interpolate_quads: true,
                mesher_beside_march: false,
            }
        } else {
            let close = sample_spacing < SKIP_BLOCKS_FROM_SPACING;
            StageTuning {
                ray_lanes: if close { 32 } else { 16 },
                noise_table: true,
                march: if close {
                    OcclusionMarch::Batches
                } else {
                    OcclusionMarch::BatchesSkippingBlocks
                },
                surface_with_lattice: close,
                uniform_params: true,
                mesher_rows: 4,
                mesher_triangles: false,
                fill_in_lighting: false,
                interpolate_quads: false,
                mesher_beside_march: close,
            }
        }
    }
}

/// Formats of the volumes.
pub const DENSITY_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
/// See [`DENSITY_FORMAT`]. The occlusion lattice (shaders/occlusion.wgsl); -1 marks rock.
pub const OCCLUSION_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
/// See [`DENSITY_FORMAT`].
pub const LIGHTING_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// See [`DENSITY_FORMAT`]. The rock-block flags (shaders/shared/rock_blocks.wgsl), a texel a
/// block: a texture rather than a storage buffer, since llvmpipe loads a storage buffer a lane
/// at a time and a texture in one vector gather.
pub const ROCK_BLOCK_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;
/// Colour target of the renderers.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// Depth target of the renderers.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// A texture the stages write (storage) and read (sampled), that can be read back.
pub(super) fn stage_texture(
    ctx: &GpuContext,
    label: &str,
    size: wgpu::Extent3d,
    dimension: wgpu::TextureDimension,
    mip_level_count: u32,
    format: wgpu::TextureFormat,
) -> wgpu::Texture {
    ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size,
        mip_level_count,
        sample_count: 1,
        dimension,
        format,
        // COPY_DST: filled from a staging buffer where 3D storage textures fall short.
        usage: wgpu::TextureUsages::STORAGE_BINDING
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC
            | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    })
}

/// Where a volume stage writes (and, with `access` ReadWrite, reads back what it wrote): a 3D
/// storage texture, or its staging buffer where the device needs one (see
/// [`super::volume_staging`]).
fn volume_out(
    ctx: &GpuContext,
    access: wgpu::StorageTextureAccess,
    format: wgpu::TextureFormat,
) -> bind::Slot {
    if volume_staging::needed(ctx) {
        bind::storage(false, wgpu::ShaderStages::COMPUTE)
    } else {
        bind::storage_texture(access, format, wgpu::TextureViewDimension::D3)
    }
}

/// The layouts every pipeline is built against (made once per device).
#[derive(Clone)]
pub struct Layouts {
    /// Group 1 of the graph's stages: its parameter buffer as a uniform and as storage (see
    /// [`Layouts::params`]).
    params_uniform: wgpu::BindGroupLayout,
    params_storage: wgpu::BindGroupLayout,
    pub density: wgpu::BindGroupLayout,
    /// The density stage's noise table, written (shaders/noise_table.wgsl).
    pub noise_table: wgpu::BindGroupLayout,
    /// The rock-block pass (shaders/rock_blocks.wgsl).
    pub rock_blocks: wgpu::BindGroupLayout,
    pub occlusion: wgpu::BindGroupLayout,
    pub lighting: wgpu::BindGroupLayout,
    pub mesher: wgpu::BindGroupLayout,
    /// Group 1 of the mesher where it reads the lighting volume, and of its occlusion pass
    /// ([`StageTuning::mesher_beside_march`]).
    pub mesher_lighting: wgpu::BindGroupLayout,
    pub frame: wgpu::BindGroupLayout,
    /// Group 2 of the rock renderer: the wetness volume (shaders/shared/wetness.wgsl).
    pub wetness: wgpu::BindGroupLayout,
    /// Group 3 of the rock renderer: the baked rock texture sets
    /// (shaders/shared/rock_sampled.wgsl, [`super::rock_textures`]).
    pub rock_textures: wgpu::BindGroupLayout,
}

impl Layouts {
    /// Builds every layout on `ctx`'s device.
    pub fn new(ctx: &GpuContext) -> Self {
        use bind::{params, storage, uniform, uniform_dynamic, volume};
        // Every group of every stage numbers its bindings from 0.
        const _: () = assert!(PARAMS_BINDING == 0);
        let compute = wgpu::ShaderStages::COMPUTE;
        let fragment = wgpu::ShaderStages::FRAGMENT;
        let graph = compute | fragment;
        let array = wgpu::TextureViewDimension::D2Array;
        let d3 = wgpu::TextureViewDimension::D3;
        let filtering = wgpu::SamplerBindingType::Filtering;
        let density_sampler = if ctx.float32_filterable {
            filtering
        } else {
            wgpu::SamplerBindingType::NonFiltering
        };
        let layout = |label: &str, slots: &[bind::Slot]| bind::layout(ctx, label, slots);
        let write = wgpu::StorageTextureAccess::WriteOnly;
        Layouts {
            params_uniform: layout("graph params", &[params(ParamsBinding::Uniform, graph).0]),
            // A graph may need more than a uniform holds (its subgraphs used many times,
            // each use its own params).
            params_storage: layout("graph params", &[params(ParamsBinding::Storage, graph).0]),
            density: layout(
                "density",
                &[
                    uniform_dynamic(compute),
                    volume_out(ctx, write, DENSITY_FORMAT),
                    storage(true, compute),
                ],
            ),
            noise_table: layout("noise table", &[storage(false, compute)]),
            rock_blocks: layout(
                "rock blocks",
                &[
                    uniform_dynamic(compute),
                    volume(compute),
                    volume_out(ctx, write, ROCK_BLOCK_FORMAT),
                ],
            ),
            occlusion: layout(
                "occlusion",
                &[
                    uniform_dynamic(compute),
                    bind::texture(d3, ctx.float32_filterable, compute),
                    bind::sampler(density_sampler, compute),
                    // The texels beside rock it marches ([`StageTuning::surface_with_lattice`]).
                    volume_out(ctx, write, LIGHTING_FORMAT),
                    // Read back by the fill pass (shaders/occlusion.wgsl).
                    volume_out(ctx, wgpu::StorageTextureAccess::ReadWrite, OCCLUSION_FORMAT),
                    bind::uint_volume(compute),
                    uniform(compute),
                ],
            ),
            // The occlusion stage's bindings too: texels next to rock are marched here.
            lighting: layout(
                "lighting",
                &[
                    uniform_dynamic(compute),
                    bind::texture(d3, ctx.float32_filterable, compute),
                    volume(compute),
                    volume_out(ctx, write, LIGHTING_FORMAT),
                    bind::sampler(density_sampler, compute),
                    uniform(compute),
                    bind::uint_volume(compute),
                ],
            ),
            mesher: layout(
                "mesher",
                &[
                    uniform_dynamic(compute),
                    volume(compute),
                    storage(true, compute),
                    storage(false, compute),
                    storage(false, compute),
                    storage(false, compute),
                    storage(true, compute),
                ],
            ),
            mesher_lighting: layout("mesher lighting", &[volume(compute)]),
            frame: layout("frame", &[uniform(wgpu::ShaderStages::VERTEX_FRAGMENT)]),
            wetness: layout("wetness", &[uniform(fragment), storage(true, fragment)]),
            rock_textures: layout(
                "rock textures",
                &[
                    bind::texture(array, true, fragment),
                    bind::texture(array, true, fragment),
                    bind::sampler(filtering, fragment),
                ],
            ),
        }
    }

    /// The layout of a graph's parameter buffer bound as `binding`.
    pub fn params(&self, binding: ParamsBinding) -> &wgpu::BindGroupLayout {
        match binding {
            ParamsBinding::Uniform => &self.params_uniform,
            ParamsBinding::Storage => &self.params_storage,
        }
    }
}

/// The shader module of `source` and a pipeline layout of `layouts`, both named `label`.
fn module_and_layout(
    ctx: &GpuContext,
    label: &str,
    source: &str,
    layouts: &[Option<&wgpu::BindGroupLayout>],
) -> (wgpu::ShaderModule, wgpu::PipelineLayout) {
    let d = &ctx.device;
    let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let layout = d.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: layouts,
        immediate_size: 0,
    });
    (module, layout)
}

/// A compute pipeline of `entry` in `source`; wgpu validation errors become [`GpuError`].
pub(super) fn compute_pipeline(
    ctx: &GpuContext,
    label: &str,
    source: &str,
    layouts: &[Option<&wgpu::BindGroupLayout>],
    entry: &str,
) -> Result<wgpu::ComputePipeline, GpuError> {
    ctx.scoped(label, || {
        let (m, layout) = module_and_layout(ctx, label, source, layouts);
        ctx.device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(label),
                layout: Some(&layout),
                module: &m,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
    })
}

/// The graph-independent pipelines.
#[derive(Clone)]
pub struct FixedPipelines {
    /// Fill the density stage's noise table (shaders/noise_table.wgsl), reading the seed
    /// from the params bound as a uniform and as storage ([`FixedPipelines::noise_table`]).
    noise_table_uniform: wgpu::ComputePipeline,
    noise_table_storage: wgpu::ComputePipeline,
    pub rock_blocks: wgpu::ComputePipeline,
    pub occlusion: wgpu::ComputePipeline,
    /// The tuning these pipelines were built with. Its `march`, `surface_with_lattice`,
    /// `fill_in_lighting` and `interpolate_quads` are the occlusion and lighting pipelines',
    /// `mesher_rows`, `mesher_triangles` and `mesher_beside_march` the mesher's (the graph's
    /// pipelines make their own
    /// choices, [`GraphPipelines`]; a scene's ray lanes are its own).
    pub tuning: StageTuning,
    /// The occlusion stage's fill pass (`fill` in shaders/occlusion.wgsl).
    pub occlusion_fill: wgpu::ComputePipeline,
    /// The lighting pass where it marches the texels beside rock (`main` in
    /// shaders/lighting.wgsl) and where it marches nothing (`interpolate`, no workgroup
    /// barriers): [`FixedPipelines::lighting`] picks.
    lighting_marching: wgpu::ComputePipeline,
    lighting_interpolating: wgpu::ComputePipeline,
    pub mesher: wgpu::ComputePipeline,
    /// Where the mesher runs beside the occlusion march ([`StageTuning::mesher_beside_march`]):
    /// the pass that gives its vertices their occlusion, on its own after the lighting stage
    /// (shaders/mesher_occlusion.wgsl).
    pub mesher_occlusion: Option<wgpu::ComputePipeline>,
    /// And where the occlusion stage lights the texels beside rock too (its fill pass then
    /// dispatched, `surface_with_lattice`): that pass in the fill's dispatch
    /// (`fill_and_mesh_occlusion` in shaders/occlusion.wgsl).
    pub fill_and_mesh_occlusion: Option<wgpu::ComputePipeline>,
    pub sky: wgpu::RenderPipeline,
}

/// The pipelines generated from a graph: `density()` in the density stage, `material()` in the
/// rock renderer. A failed build leaves the previous set in use.
pub struct GraphPipelines {
    pub density: wgpu::ComputePipeline,
    /// Whether `density` reads the noise table ([`StageTuning::noise_table`]), which must
    /// then be filled before it runs ([`FixedPipelines::noise_table`]).
    pub noise_table: bool,
    /// How the compute stages among these pipelines bind the parameter buffer (group 1; the
    /// rock renderer binds it as storage, see `rock_pipeline`).
    pub params: ParamsBinding,
    /// The rock renderer at low and medium quality.
    rock: wgpu::RenderPipeline,
    /// At high quality, with displacement mapping compiled in (`DISPLACEMENT` in
    /// shaders/rock.wgsl); built on first use. Without it the displacement code would cost
    /// software adapters, which run both sides of a branch, at every quality.
    rock_high: std::sync::OnceLock<Option<wgpu::RenderPipeline>>,
    /// At low and medium quality with back faces culled (the software preview's: about half
    /// the triangles set up); built on first use.
    rock_culled: std::sync::OnceLock<Option<wgpu::RenderPipeline>>,
    sources: GraphSources,
}

/// The WGSL a graph's pipelines are built from ([`GraphPipelines::sources`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GraphSources {
    pub density: String,
    pub rock: String,
}

/// `a` on a thread of its own while `b` runs on this one (one after the other here where no
/// thread can be started); a panic in `a` goes on in this thread.
fn at_once<A: Send, B>(a: impl FnOnce() -> A + Send + Copy, b: impl FnOnce() -> B) -> (A, B) {
    std::thread::scope(|s| {
        let thread = std::thread::Builder::new()
            .name("pipeline build".into())
            .spawn_scoped(s, a);
        let b = b();
        let a = match thread {
            Ok(t) => t
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
            Err(_) => a(),
        };
        (a, b)
    })
}

/// The rock renderer's vertex layout: the mesher's packed vertices (position, and the word of
/// normal and occlusion that shaders/shared/vertex.wgsl unpacks).
pub(super) const ROCK_VERTEX: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: std::mem::size_of::<crate::volume::mc::PackedVertex>() as u64,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Uint32],
};

/// The rock renderer. It reads the params as storage whatever the compute stages do: on
/// llvmpipe its pictures from a uniform differed from those from storage by up to 22 of 255
/// at most of the rock's pixels (its own rounding, the values being the same), and took no less
/// time.
fn rock_pipeline(
    ctx: &GpuContext,
    l: &Layouts,
    source: &str,
    displacement: bool,
    cull_back_faces: bool,
) -> Result<wgpu::RenderPipeline, GpuError> {
    render_pipeline_with(
        ctx,
        "rock",
        source,
        &[
            Some(&l.frame),
            Some(l.params(ParamsBinding::Storage)),
            Some(&l.wetness),
            Some(&l.rock_textures),
        ],
        &[ROCK_VERTEX],
        Output {
            cull_back_faces,
            ..Output::OPAQUE
        },
        &[("DISPLACEMENT", if displacement { 1.0 } else { 0.0 })],
    )
}

/// The `//#import` substitutes (import, library file) of the volume stages on this device:
/// buffer outputs where 3D storage textures fall short (see [`super::volume_staging`]), and
/// texel-load interpolation where r32float cannot be filtered.
fn volume_substitutes(ctx: &GpuContext) -> Vec<(&'static str, &'static str)> {
    let mut subs = volume_staging::substitutes(ctx).to_vec();
    if !ctx.float32_filterable {
        subs.push(("shared/density_sample", "shared/density_sample_loads"));
    }
    subs
}

/// [`volume_substitutes`] with the files' text, as `resolve` takes them.
fn volume_imports<'a>(
    ctx: &GpuContext,
    lib: &'a ShaderLibrary,
) -> Result<Vec<(&'static str, &'a str)>, GpuError> {
    substitute_texts(lib, &volume_substitutes(ctx))
}

/// Substitutes (import, library file) with the files' text, as `resolve` takes them.
fn substitute_texts<'a>(
    lib: &'a ShaderLibrary,
    substitutes: &[(&'static str, &'static str)],
) -> Result<Vec<(&'static str, &'a str)>, GpuError> {
    substitutes
        .iter()
        .map(|&(import, file)| {
            let text = lib.get(file).ok_or_else(|| ShaderError::UnknownImport {
                file: "(stages)".into(),
                line: 0,
                name: file.into(),
            })?;
            Ok((import, text))
        })
        .collect()
}

/// The brute-force occlusion of shaders/occlusion_reference.wgsl (the seed's march at every
/// texel, the yardstick of the lighting stage's occlusion) and its bind group layout: config,
/// density, its sampler, the rays and an output buffer.
pub(super) fn reference_occlusion_pipeline(
    ctx: &GpuContext,
    lib: &ShaderLibrary,
) -> Result<(wgpu::ComputePipeline, wgpu::BindGroupLayout), GpuError> {
    let compute = wgpu::ShaderStages::COMPUTE;
    let sampler = if ctx.float32_filterable {
        wgpu::SamplerBindingType::Filtering
    } else {
        wgpu::SamplerBindingType::NonFiltering
    };
    let layout = bind::layout(
        ctx,
        "reference occlusion",
        &[
            bind::uniform(compute),
            bind::texture(
                wgpu::TextureViewDimension::D3,
                ctx.float32_filterable,
                compute,
            ),
            bind::sampler(sampler, compute),
            bind::uniform(compute),
            bind::storage(false, compute),
        ],
    );
    let source = lib.resolve("occlusion_reference", &volume_imports(ctx, lib)?)?;
    let pipeline = compute_pipeline(
        ctx,
        "reference occlusion",
        &source,
        &[Some(&layout)],
        "main",
    )?;
    Ok((pipeline, layout))
}

impl FixedPipelines {
    /// The noise table's fill for params bound as `binding` (a graph's [`GraphPipelines::params`]).
    pub fn noise_table(&self, binding: ParamsBinding) -> &wgpu::ComputePipeline {
        match binding {
            ParamsBinding::Uniform => &self.noise_table_uniform,
            ParamsBinding::Storage => &self.noise_table_storage,
        }
    }

    /// The pipelines, their occlusion and lighting stages as `tuning` has them (its march, and
    /// where the texels beside rock march).
    pub fn new(
        ctx: &GpuContext,
        lib: &ShaderLibrary,
        l: &Layouts,
        tuning: &StageTuning,
    ) -> Result<Self, GpuError> {
        let StageTuning {
            march,
            surface_with_lattice,
            mesher_rows,
            mesher_triangles,
            fill_in_lighting,
            interpolate_quads,
            mesher_beside_march,
            ..
        } = *tuning;
        let outputs = volume_imports(ctx, lib)?;
        // Constants of the source, so that compilers drop the other marches (as an override
        // constant it left llvmpipe's block exits at twice their time), the occlusion stage's
        // march of the texels beside rock where it has none (compiled in but not run, it took
        // the lighting stage at 512^3 from 8.05 to 8.12 ms on an H200).
        let kind = format!(
            "const MARCH: u32 = {}u;\nconst MARCH_SURFACE_WITH_LATTICE: bool = {surface_with_lattice};\n\
             const LATTICE_FILL_IN_LIGHTING: bool = {fill_in_lighting};\n\
             const INTERPOLATE_TEXELS: u32 = {}u;\n",
            march.shader_value(),
            interpolate_texels(interpolate_quads)
        );
        let marching = [outputs.as_slice(), &[(MARCH_KIND_IMPORT, kind.as_str())]].concat();
        let noise_table = |params: ParamsBinding| {
            let imports = substitute_texts(lib, params.substitutes())?;
            let source = lib.resolve("noise_table", &imports)?;
            let layouts = [Some(&l.noise_table), Some(l.params(params))];
            compute_pipeline(ctx, "noise table", &source, &layouts, "main")
        };
        let rock_blocks = lib.resolve("rock_blocks", &outputs)?;
        let occlusion = lib.resolve("occlusion", &marching)?;
        let lighting = lib.resolve("lighting", &marching)?;
        let rows = mesher_rows_source(mesher_rows, mesher_triangles);
        let mut mesher_imports = vec![(MESHER_ROWS_IMPORT, rows.as_str())];
        // Where it runs beside the march, the mesher binds no lighting volume (group 1).
        let mesher_groups: &[Option<&wgpu::BindGroupLayout>] = if mesher_beside_march {
            mesher_imports.extend(substitute_texts(
                lib,
                &[("shared/mesher_occlusion", "shared/mesher_occlusion_later")],
            )?);
            &[Some(&l.mesher)]
        } else {
            &[Some(&l.mesher), Some(&l.mesher_lighting)]
        };
        let mesher = lib.resolve("mesher", &mesher_imports)?;
        let mesher_occlusion = if mesher_beside_march {
            let source = lib.resolve("mesher_occlusion", &[])?;
            let groups = [Some(&l.mesher), Some(&l.mesher_lighting)];
            Some(compute_pipeline(
                ctx,
                "mesher occlusion",
                &source,
                &groups,
                "main",
            )?)
        } else {
            None
        };
        let fill_and_mesh_occlusion =
            if mesher_beside_march && surface_with_lattice && !fill_in_lighting {
                let groups = [
                    Some(&l.occlusion),
                    Some(&l.mesher),
                    Some(&l.mesher_lighting),
                ];
                Some(compute_pipeline(
                    ctx,
                    "occlusion fill and mesh occlusion",
                    &occlusion,
                    &groups,
                    "fill_and_mesh_occlusion",
                )?)
            } else {
                None
            };
        let sky = lib.resolve("sky", &[])?;
        Ok(FixedPipelines {
            noise_table_uniform: noise_table(ParamsBinding::Uniform)?,
            noise_table_storage: noise_table(ParamsBinding::Storage)?,
            rock_blocks: compute_pipeline(
                ctx,
                "rock blocks",
                &rock_blocks,
                &[Some(&l.rock_blocks)],
                "main",
            )?,
            occlusion: compute_pipeline(
                ctx,
                "occlusion",
                &occlusion,
                &[Some(&l.occlusion)],
                "main",
            )?,
            tuning: *tuning,
            occlusion_fill: compute_pipeline(
                ctx,
                "occlusion fill",
                &occlusion,
                &[Some(&l.occlusion)],
                "fill",
            )?,
            lighting_marching: compute_pipeline(
                ctx,
                "lighting",
                &lighting,
                &[Some(&l.lighting)],
                "main",
            )?,
            lighting_interpolating: compute_pipeline(
                ctx,
                "lighting (interpolating)",
                &lighting,
                &[Some(&l.lighting)],
                "interpolate",
            )?,
            mesher: compute_pipeline(ctx, "mesher", &mesher, mesher_groups, "main")?,
            mesher_occlusion,
            fill_and_mesh_occlusion,
            sky: render_pipeline(
                ctx,
                "sky",
                &sky,
                &[Some(&l.frame)],
                &[],
                Output {
                    depth: Depth::Background,
                    ..Output::OPAQUE
                },
            )?,
        })
    }

    /// The lighting pass of a scene that marches the texels beside rock or not
    /// (`SceneConfig::march_surface`), and the texels each of its threads lights along X: `main`
    /// where the pass marches them itself, else `interpolate`, which lights two or four
    /// ([`StageTuning::interpolate_quads`]).
    pub fn lighting(&self, march_surface: bool) -> (&wgpu::ComputePipeline, u32) {
        if march_surface && !self.tuning.surface_with_lattice {
            (&self.lighting_marching, 1)
        } else {
            (
                &self.lighting_interpolating,
                interpolate_texels(self.tuning.interpolate_quads),
            )
        }
    }
}

impl GraphPipelines {
    pub fn new(
        ctx: &GpuContext,
        lib: &ShaderLibrary,
        l: &Layouts,
        compiled: &CompiledGraph,
        noise_table: bool,
        params: ParamsBinding,
    ) -> Result<Self, GpuError> {
        debug_assert_eq!(PARAMS_GROUP, 1);
        let sources = Self::sources(ctx, lib, compiled, noise_table, params)?;
        let params_layout = l.params(params);
        let density = || {
            let t = std::time::Instant::now();
            let layouts = [Some(&l.density), Some(params_layout)];
            let p = compute_pipeline(ctx, "density", &sources.density, &layouts, "main")?;
            Ok::<_, GpuError>((p, t.elapsed().as_secs_f64() * 1e3))
        };
        let rock = || {
            let t = std::time::Instant::now();
            let p = rock_pipeline(ctx, l, &sources.rock, false, false)?;
            Ok::<_, GpuError>((p, t.elapsed().as_secs_f64() * 1e3))
        };
        // Two drivers' compilers at once on a card's host; a software adapter's threads are
        // the cores the UI and the drawing need.
        let parallel = !ctx.one_thread() && !ctx.is_software();
        let (density, rock) = if parallel {
            at_once(density, rock)
        } else {
            (density(), rock())
        };
        let (density, density_ms) = density?;
        let (rock, rock_ms) = rock?;
        log::debug!(
            "graph pipelines: density {density_ms:.1} ms, rock {rock_ms:.1} ms{}",
            if parallel { ", at once" } else { "" }
        );
        Ok(GraphPipelines {
            density,
            noise_table,
            params,
            rock,
            rock_high: Default::default(),
            rock_culled: Default::default(),
            sources,
        })
    }

    /// The WGSL of the density stage and the rock renderer for `compiled` on this device
    /// (what [`Self::new`] builds; see [`Self::built_from`]).
    pub fn sources(
        ctx: &GpuContext,
        lib: &ShaderLibrary,
        compiled: &CompiledGraph,
        noise_table: bool,
        params: ParamsBinding,
    ) -> Result<GraphSources, GpuError> {
        let mut subs = volume_substitutes(ctx);
        subs.extend_from_slice(params.substitutes());
        if noise_table {
            subs.push(("shared/noise_lattice", "shared/noise_lattice_table"));
        }
        Ok(GraphSources {
            density: compiled.stage_with(lib, "density", &subs)?,
            rock: compiled.stage_with(lib, "rock", &[("shared/rock", "shared/rock_sampled")])?,
        })
    }

    /// Whether these pipelines are those of `sources`.
    pub fn built_from(&self, sources: &GraphSources) -> bool {
        self.sources == *sources
    }

    /// The rock renderer for `quality`, with back faces culled if `cull_back_faces` (at low
    /// and medium quality). The high one and the culled one are built on first use; should
    /// that fail, the medium one (every face) draws, with a warning.
    pub fn rock(
        &self,
        ctx: &GpuContext,
        l: &Layouts,
        quality: Quality,
        cull_back_faces: bool,
    ) -> &wgpu::RenderPipeline {
        let (cell, displacement, cull, what, instead) = match (quality, cull_back_faces) {
            (Quality::High, _) => (
                &self.rock_high,
                true,
                false,
                "high-quality",
                "medium quality",
            ),
            (_, true) => (&self.rock_culled, false, true, "culled", "every face"),
            (_, false) => return &self.rock,
        };
        cell.get_or_init(
            || match rock_pipeline(ctx, l, &self.sources.rock, displacement, cull) {
                Ok(p) => Some(p),
                Err(e) => {
                    log::warn!("{what} rock renderer: {e}; drawing {instead}");
                    None
                }
            },
        )
        .as_ref()
        .unwrap_or(&self.rock)
    }
}

/// How a render pipeline uses the depth buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Depth {
    /// No depth attachment at all (offscreen passes).
    None,
    /// Drawn where nothing is yet, after the opaque geometry: at the far plane, tested
    /// `LessEqual` against the cleared depth, not written (the sky; its pixels behind the rock
    /// are never shaded).
    Background,
    /// Tested against what is drawn, not written (transparent layers).
    Test,
    /// Tested and written (opaque geometry).
    TestWrite,
}

/// The colour target, depth use and face culling of a render pipeline.
#[derive(Debug, Clone, Copy)]
pub(super) struct Output {
    pub format: wgpu::TextureFormat,
    pub blend: Option<wgpu::BlendState>,
    pub depth: Depth,
    /// Whether triangles facing away (clockwise on screen) are dropped.
    pub cull_back_faces: bool,
}

impl Output {
    /// An opaque draw into the scene's colour and depth targets.
    pub const OPAQUE: Output = Output {
        format: COLOR_FORMAT,
        blend: None,
        depth: Depth::TestWrite,
        cull_back_faces: false,
    };
}

/// A render pipeline of `vs_main` and `fs_main` in `source`, drawing into `output`.
pub(super) fn render_pipeline(
    ctx: &GpuContext,
    label: &str,
    source: &str,
    layouts: &[Option<&wgpu::BindGroupLayout>],
    buffers: &[wgpu::VertexBufferLayout<'_>],
    output: Output,
) -> Result<wgpu::RenderPipeline, GpuError> {
    render_pipeline_with(ctx, label, source, layouts, buffers, output, &[])
}

/// [`render_pipeline`] with values for the shader's pipeline-overridable constants.
pub(super) fn render_pipeline_with(
    ctx: &GpuContext,
    label: &str,
    source: &str,
    layouts: &[Option<&wgpu::BindGroupLayout>],
    buffers: &[wgpu::VertexBufferLayout<'_>],
    output: Output,
    constants: &[(&str, f64)],
) -> Result<wgpu::RenderPipeline, GpuError> {
    let options = || wgpu::PipelineCompilationOptions {
        constants,
        ..Default::default()
    };
    let depth_stencil = |write: bool, compare| wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(write),
        depth_compare: Some(compare),
        stencil: Default::default(),
        bias: Default::default(),
    };
    let depth = match output.depth {
        Depth::None => None,
        Depth::Background => Some(depth_stencil(false, wgpu::CompareFunction::LessEqual)),
        Depth::Test => Some(depth_stencil(false, wgpu::CompareFunction::Less)),
        Depth::TestWrite => Some(depth_stencil(true, wgpu::CompareFunction::Less)),
    };
    ctx.scoped(label, || {
        let (m, layout) = module_and_layout(ctx, label, source, layouts);
        ctx.device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &m,
                    entry_point: Some("vs_main"),
                    compilation_options: options(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    cull_mode: output.cull_back_faces.then_some(wgpu::Face::Back),
                    ..Default::default()
                },
                depth_stencil: depth,
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &m,
                    entry_point: Some("fs_main"),
                    compilation_options: options(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: output.format,
                        blend: output.blend,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
    })
}

/// 3D directions in a Poisson distribution on the sphere (dart throwing with a minimum angle,
/// from a fixed seed): the occlusion rays.
pub fn poisson_directions(count: usize) -> Vec<[f32; 4]> {
    let mut rng = crate::graph::generate::SplitMix(0x0cc1_0510);
    // Spacing of a Poisson-disk set: a little under the angle each point's share of the
    // sphere would span.
    let spacing = 0.8 * (4.0 * std::f32::consts::PI / count.max(1) as f32).sqrt();
    let min_dot = spacing.cos();
    let mut dirs: Vec<[f32; 3]> = Vec::with_capacity(count);
    let mut tries = 0;
    while dirs.len() < count {
        let z = rng.range(-1.0, 1.0);
        let a = rng.range(0.0, std::f32::consts::TAU);
        let r = (1.0 - z * z).max(0.0).sqrt();
        let d = [r * a.cos(), r * a.sin(), z];
        tries += 1;
        // Relax the spacing if dart throwing stalls, so any count terminates.
        let limit = if tries > 20_000 { 1.0 } else { min_dot };
        if dirs
            .iter()
            .all(|o| o[0] * d[0] + o[1] * d[1] + o[2] * d[2] < limit)
        {
            dirs.push(d);
        }
    }
    dirs.into_iter().map(|d| [d[0], d[1], d[2], 0.0]).collect()
}

#[cfg(test)]
mod tests {
    use super::at_once;

    #[test]
    fn at_once_runs_the_first_on_another_thread_and_hands_its_panic_back() {
        let here = std::thread::current().id();
        let (a, b) = at_once(
            || std::thread::current().id(),
            || std::thread::current().id(),
        );
        assert_ne!(a, here);
        assert_eq!(b, here);
        let panicked = std::panic::catch_unwind(|| at_once(|| -> u32 { panic!("a's own") }, || 1));
        assert!(panicked.is_err());
    }
}
