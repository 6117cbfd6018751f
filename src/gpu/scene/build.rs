//! Making a [`Scene`]: the adapter checks (`limits`), then every texture, buffer and bind group
//! of the volume stages and the rock renderer, then the first rebuild, each inside error scopes.

use super::limits::{Footprint, VERTEX_BYTES};
use super::work::{block_dims, lattice_dims, wetness_dims, Window};
use super::{Quality, Scene, SceneConfig, Work};
use crate::compile::{shaders::ShaderLibrary, CompiledGraph, ParamsBinding};
use crate::gpu::bind::{self, view};
use crate::gpu::rock_textures::RockTextures;
use crate::gpu::stages::{
    params_binding, poisson_directions, stage_texture, FixedPipelines, FrameUniform,
    GraphPipelines, Layouts, StageTuning, VolumeConfig, WetVolumeUniform, CONFIG_STRIDE,
    DENSITY_FORMAT, LIGHTING_FORMAT, MAX_RAYS, NOISE_TABLE_BYTES, OCCLUSION_FORMAT,
    ROCK_BLOCK_FORMAT,
};
use crate::gpu::timestamps::Timestamps;
use crate::gpu::volume_staging::{Staged, VolumeStaging};
use crate::gpu::{GpuContext, GpuError};
use crate::volume::mc;
use std::sync::Arc;
use wgpu::util::DeviceExt;

fn texture_3d(
    ctx: &GpuContext,
    label: &str,
    dims: [u32; 3],
    format: wgpu::TextureFormat,
) -> wgpu::Texture {
    let size = wgpu::Extent3d {
        width: dims[0],
        height: dims[1],
        depth_or_array_layers: dims[2],
    };
    stage_texture(ctx, label, size, wgpu::TextureDimension::D3, 1, format)
}

fn buffer(ctx: &GpuContext, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage,
        mapped_at_creation: false,
    })
}

/// A graph's parameter buffer and its bind groups (group 1 of the graph's pipelines).
pub(super) struct ParamsBuffer {
    pub buf: wgpu::Buffer,
    /// The slots it holds (its graph's layout's).
    pub slots: u32,
    /// How the compute stages bind it ([`GraphPipelines::params`]).
    pub binding: ParamsBinding,
    /// As the compute stages bind it.
    pub stages_bg: wgpu::BindGroup,
    /// As the rock renderer binds it: storage always (see `stages::rock_pipeline`).
    pub rock_bg: wgpu::BindGroup,
}

impl ParamsBuffer {
    /// A buffer of `slots` slots, which the compute stages bind as `binding`.
    pub fn new(ctx: &GpuContext, layouts: &Layouts, slots: u32, binding: ParamsBinding) -> Self {
        let storage = ParamsBinding::Storage;
        let (_, usage) = bind::params(binding, wgpu::ShaderStages::COMPUTE);
        let (_, rock_usage) = bind::params(storage, wgpu::ShaderStages::FRAGMENT);
        let buf = buffer(
            ctx,
            "graph params",
            u64::from(slots.max(1)) * 16,
            usage | rock_usage | wgpu::BufferUsages::COPY_DST,
        );
        let group = |binding| {
            let layout = layouts.params(binding);
            bind::group(ctx, "graph params", layout, &[buf.as_entire_binding()])
        };
        ParamsBuffer {
            stages_bg: group(binding),
            rock_bg: group(storage),
            buf,
            slots,
            binding,
        }
    }
}

/// The mesher's bind group: the config ring, the density volume, the marching cubes table, the
/// vertices, the per-slot counters, the indirect draws and the slot ranges.
fn mesher_group(
    ctx: &GpuContext,
    layouts: &Layouts,
    config_ring: &wgpu::Buffer,
    density: &wgpu::TextureView,
    [table, vertices, counters, draws, ranges]: [&wgpu::Buffer; 5],
) -> wgpu::BindGroup {
    let ring = wgpu::BindingResource::Buffer(wgpu::BufferBinding {
        buffer: config_ring,
        offset: 0,
        size: wgpu::BufferSize::new(std::mem::size_of::<VolumeConfig>() as u64),
    });
    bind::group(
        ctx,
        "mesher",
        &layouts.mesher,
        &[
            ring,
            view(density),
            table.as_entire_binding(),
            vertices.as_entire_binding(),
            counters.as_entire_binding(),
            draws.as_entire_binding(),
            ranges.as_entire_binding(),
        ],
    )
}

/// Vertices a grown mesh slot holds: what its chunk needs plus a quarter (so the next edit has
/// room), and at least half again the old capacity (so growing stays geometric), rounded up to
/// 256.
pub(super) fn grown_slot_capacity(needed: u64, old: u64) -> u64 {
    let want = (needed + needed / 4).max(old + old / 2);
    want.div_ceil(256) * 256
}

/// Slot ranges (first vertex, capacity) laid end to end for `capacities`.
pub(super) fn slot_ranges(capacities: &[u32]) -> Vec<[u32; 2]> {
    let mut start = 0u32;
    capacities
        .iter()
        .map(|c| {
            let r = [start, *c];
            start = start.saturating_add(*c);
            r
        })
        .collect()
}

/// The indirect draws of slots `ranges` with no vertices yet: (vertex count 0, one instance,
/// the slot's first vertex, first instance 0). The mesher raises a count as it meshes the
/// slot's chunk (shaders/mesher.wgsl).
pub(super) fn slot_draws(ranges: &[[u32; 2]]) -> Vec<[u32; 4]> {
    ranges.iter().map(|[start, _]| [0, 1, *start, 0]).collect()
}

impl Scene {
    /// Sizes the mesh buffer to the surface: reads the chunks' vertex counters (a wait) and, if
    /// any chunk did not fit its slot, grows those slots to [`grown_slot_capacity`], lays the
    /// slots out anew in a new buffer and re-meshes the visible chunks. Each slot is sized by
    /// the chunks it held, so the buffer follows the surface actually present. Returns whether
    /// it grew. A capacity given in the config ([`SceneConfig::vertex_capacity`]) is kept as it
    /// is (overflow is then reported by [`Scene::mesh_stats`]); so is one the adapter or the
    /// memory budget cannot raise.
    pub fn fit_mesh(&mut self, ctx: &GpuContext) -> Result<bool, GpuError> {
        if self.cfg.vertex_capacity.is_some() {
            return Ok(false);
        }
        let counters = self.counters(ctx)?;
        let mut grew = false;
        let capacities: Vec<u64> = self
            .slot_ranges
            .iter()
            .zip(&counters)
            .map(|([_, cap], n)| {
                let (cap, n) = (u64::from(*cap), u64::from(*n));
                if n > cap {
                    grew = true;
                    grown_slot_capacity(n, cap)
                } else {
                    cap
                }
            })
            .collect();
        if !grew {
            return Ok(false);
        }
        let total: u64 = capacities.iter().sum();
        let limits = ctx.device.limits();
        let max_buf = limits
            .max_buffer_size
            .min(limits.max_storage_buffer_binding_size);
        let budget = self.cfg.budget(&ctx.info)?;
        let others = self.memory_bytes - self.vertex_buf.size();
        let room = (budget.bytes.saturating_sub(others).min(max_buf) / VERTEX_BYTES)
            .min(u64::from(u32::MAX));
        if total > room {
            log::warn!(
                "the mesh needs {total} vertices with room to grow; this adapter and budget hold {room}"
            );
            return Ok(false);
        }
        let vertex_buf = ctx.guarded("growing the mesh buffer", || {
            Ok(buffer(
                ctx,
                "mesh vertices",
                total.max(1) * VERTEX_BYTES,
                wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::VERTEX,
            ))
        })?;
        self.memory_bytes = others + vertex_buf.size();
        let capacities: Vec<u32> = capacities.iter().map(|c| *c as u32).collect();
        self.slot_ranges = slot_ranges(&capacities);
        ctx.queue.write_buffer(
            &self.slot_ranges_buf,
            0,
            bytemuck::cast_slice(&self.slot_ranges),
        );
        // The visible chunks are meshed again below; a slot holding none draws nothing.
        ctx.queue.write_buffer(
            &self.draw_args_buf,
            0,
            bytemuck::cast_slice(&slot_draws(&self.slot_ranges)),
        );
        self.mesher_bg = mesher_group(
            ctx,
            &self.layouts,
            &self.config_ring,
            &self.density_view,
            [
                &self.table_buf,
                &vertex_buf,
                &self.counters_buf,
                &self.draw_args_buf,
                &self.slot_ranges_buf,
            ],
        );
        self.vertex_buf = vertex_buf;
        let work = Work {
            chunks: self.window.visible_chunks().collect(),
            ..Default::default()
        };
        self.submit(ctx, &work, false);
        log::debug!("mesh buffer grown to {total} vertices");
        Ok(true)
    }
}

/// The occlusion rays' density sampler: trilinear where the adapter filters r32float, clamped
/// on X and Z, repeating on Y (the rows wrap).
pub(super) fn density_sampler(ctx: &GpuContext) -> wgpu::Sampler {
    let filter = if ctx.float32_filterable {
        wgpu::FilterMode::Linear
    } else {
        wgpu::FilterMode::Nearest
    };
    ctx.device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("density"),
        address_mode_u: wgpu::AddressMode::ClampToEdge,
        address_mode_v: wgpu::AddressMode::Repeat,
        address_mode_w: wgpu::AddressMode::ClampToEdge,
        mag_filter: filter,
        min_filter: filter,
        ..Default::default()
    })
}

/// Bytes of mip level 0 of a texture, as allocated.
pub(super) fn texture_bytes(t: &wgpu::Texture) -> u64 {
    let texel = t.format().block_copy_size(None).unwrap_or(0);
    [t.width(), t.height(), t.depth_or_array_layers(), texel]
        .iter()
        .map(|v| u64::from(*v))
        .product()
}

impl Scene {
    /// Creates the scene for `compiled` with the parameter buffer `params` (from
    /// `compiled.layout.fill`) and generates the whole volume and mesh. The config is checked
    /// against the adapter's limits and memory budget before anything is allocated, and what
    /// the driver still refuses is an error, not a panic.
    pub fn new(
        ctx: &GpuContext,
        compiled: &CompiledGraph,
        lib: &ShaderLibrary,
        cfg: SceneConfig,
        params: &[[f32; 4]],
    ) -> Result<Self, GpuError> {
        let budget = cfg.budget(&ctx.info)?;
        let footprint = cfg.check_adapter(&ctx.device.limits(), &budget)?;
        let [x, y, z] = cfg.dims;
        let what = format!(
            "the scene's {x}x{y}x{z} volumes and mesh ({} MiB)",
            footprint.total_bytes() >> 20
        );
        let mut scene = ctx.guarded(&what, || {
            let shared = Shared::new(ctx, compiled, lib, cfg.tuning_on(ctx))?;
            Self::allocate(
                ctx,
                shared,
                compiled.layout.slot_count,
                cfg,
                &footprint,
                None,
            )
        })?;
        scene.first_rebuild(ctx, params)?;
        Ok(scene)
    }

    /// A scene of another volume (`cfg`) on the same device, sharing this one's pipelines,
    /// rock textures and wetness volume (the same world, so the same wetness: a sibling never
    /// clears it), built with `params`: the software preview's coarse rock while a param is
    /// dragged. [`Self::share_graph`] gives it this scene's newer pipelines.
    pub fn sibling(
        &self,
        ctx: &GpuContext,
        cfg: SceneConfig,
        params: &[[f32; 4]],
    ) -> Result<Self, GpuError> {
        let budget = cfg.budget(&ctx.info)?;
        let footprint = cfg.check_adapter(&ctx.device.limits(), &budget)?;
        let shared = Shared {
            layouts: self.layouts.clone(),
            fixed: self.fixed.clone(),
            graph: self.graph.clone(),
            rock_textures: self.rock_textures.clone(),
        };
        let wetness = Wetness {
            dims: self.wet_dims,
            buf: self.wet_buf.clone(),
            bg: self.wet_bg.clone(),
        };
        let mut scene = ctx.guarded("a sibling scene", || {
            Self::allocate(
                ctx,
                shared,
                self.params.slots,
                cfg,
                &footprint,
                Some(wetness),
            )
        })?;
        scene.first_rebuild(ctx, params)?;
        Ok(scene)
    }

    /// Uses `other`'s pipelines (a sibling's, after a topology change), with a parameter buffer
    /// of their layout's size (write the params next). With the pipelines it used before.
    pub fn share_graph(&mut self, ctx: &GpuContext, other: &Scene) -> super::Retired {
        self.use_graph(ctx, other.graph.clone(), other.params.slots)
    }

    fn first_rebuild(&mut self, ctx: &GpuContext, params: &[[f32; 4]]) -> Result<(), GpuError> {
        ctx.guarded("the first rebuild", || {
            self.write_params(ctx, params);
            self.rebuild(ctx);
            Ok(())
        })?;
        if log::log_enabled!(log::Level::Debug) {
            // Only when debugging: wait, so a stalled stage shows up here.
            ctx.wait();
            log::debug!("first rebuild done");
        }
        Ok(())
    }

    /// Every texture, buffer and bind group of a scene whose `footprint` was checked.
    fn allocate(
        ctx: &GpuContext,
        shared: Shared,
        params_slots: u32,
        cfg: SceneConfig,
        footprint: &Footprint,
        wetness: Option<Wetness>,
    ) -> Result<Self, GpuError> {
        let window = Window {
            first: cfg.first_slice(),
            ..Window::centred(cfg.dims[1], cfg.chunk_rows)
        };
        let slots = window.slots;
        debug_assert_eq!(slots, footprint.slots);
        let slot_capacity = u32::try_from(footprint.slot_capacity).map_err(|_| {
            GpuError::Limits(format!(
                "{} vertices per mesh chunk exceed 32 bits",
                footprint.slot_capacity
            ))
        })?;
        let d = &ctx.device;
        let tuning = cfg.tuning_on(ctx);
        let Shared {
            layouts,
            fixed,
            graph,
            rock_textures,
        } = shared;
        let density_tex = texture_3d(ctx, "density", cfg.dims, DENSITY_FORMAT);
        let occlusion_dims = lattice_dims(cfg.dims);
        let occlusion_tex = texture_3d(ctx, "occlusion lattice", occlusion_dims, OCCLUSION_FORMAT);
        let lighting_tex = texture_3d(ctx, "lighting", cfg.dims, LIGHTING_FORMAT);
        let density_view = density_tex.create_view(&Default::default());
        let lighting_view = lighting_tex.create_view(&Default::default());
        let occlusion_view = occlusion_tex.create_view(&Default::default());
        let blocks = block_dims(cfg.dims);
        let rock_blocks_tex = texture_3d(ctx, "rock blocks", blocks, ROCK_BLOCK_FORMAT);
        let rock_blocks_view = rock_blocks_tex.create_view(&Default::default());
        let staging = VolumeStaging::new(ctx, cfg.dims, occlusion_dims, blocks);
        // What a volume stage writes: its texture, or its staging buffer.
        let output = |texture, staged: fn(&VolumeStaging) -> &Staged| match &staging {
            Some(s) => staged(s).binding(),
            None => view(texture),
        };
        let sampler = density_sampler(ctx);
        let ring_slots = footprint.ring_slots;
        let config_ring = buffer(
            ctx,
            "volume configs",
            CONFIG_STRIDE * u64::from(ring_slots),
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        let mut dirs = poisson_directions(cfg.rays as usize);
        dirs.resize(MAX_RAYS, [0.0; 4]);
        let rays_buf = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("occlusion rays"),
            contents: bytemuck::cast_slice(&dirs),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let table = mc::gpu_table();
        let table_buf = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("marching cubes table"),
            contents: bytemuck::cast_slice(&table),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let readable = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC;
        let vertex_buf = buffer(
            ctx,
            "mesh vertices",
            footprint.vertex_bytes,
            readable | wgpu::BufferUsages::VERTEX,
        );
        let noise_table_buf = buffer(
            ctx,
            "noise table",
            NOISE_TABLE_BYTES,
            wgpu::BufferUsages::STORAGE,
        );
        let counters_buf = buffer(
            ctx,
            "mesh counters",
            u64::from(slots) * 4,
            readable | wgpu::BufferUsages::COPY_DST,
        );
        // Every volume stage reads one config of the ring, chosen by a dynamic offset.
        let ring = wgpu::BindingResource::Buffer(wgpu::BufferBinding {
            buffer: &config_ring,
            offset: 0,
            size: wgpu::BufferSize::new(std::mem::size_of::<VolumeConfig>() as u64),
        });
        let density_bg = bind::group(
            ctx,
            "density",
            &layouts.density,
            &[
                ring.clone(),
                output(&density_view, |s| &s.density),
                noise_table_buf.as_entire_binding(),
            ],
        );
        let noise_table_bg = bind::group(
            ctx,
            "noise table",
            &layouts.noise_table,
            &[noise_table_buf.as_entire_binding()],
        );
        let rock_blocks_bg = bind::group(
            ctx,
            "rock blocks",
            &layouts.rock_blocks,
            &[
                ring.clone(),
                view(&density_view),
                output(&rock_blocks_view, |s| &s.rock_blocks),
            ],
        );
        let occlusion_bg = bind::group(
            ctx,
            "occlusion",
            &layouts.occlusion,
            &[
                ring.clone(),
                view(&density_view),
                bind::sampler_resource(&sampler),
                output(&lighting_view, |s| &s.lighting),
                output(&occlusion_view, |s| &s.occlusion),
                view(&rock_blocks_view),
                rays_buf.as_entire_binding(),
            ],
        );
        let occlusion_fill_bg = fixed
            .fill_and_mesh_occlusion
            .as_ref()
            .filter(|_| staging.is_none())
            .map(|_| {
                let stand_in = texture_3d(ctx, "lighting stand-in", [1, 1, 1], LIGHTING_FORMAT)
                    .create_view(&Default::default());
                bind::group(
                    ctx,
                    "occlusion fill",
                    &layouts.occlusion,
                    &[
                        ring.clone(),
                        view(&density_view),
                        bind::sampler_resource(&sampler),
                        view(&stand_in),
                        output(&occlusion_view, |s| &s.occlusion),
                        view(&rock_blocks_view),
                        rays_buf.as_entire_binding(),
                    ],
                )
            });
        let lighting_bg = bind::group(
            ctx,
            "lighting",
            &layouts.lighting,
            &[
                ring.clone(),
                view(&density_view),
                view(&occlusion_view),
                output(&lighting_view, |s| &s.lighting),
                bind::sampler_resource(&sampler),
                rays_buf.as_entire_binding(),
                view(&rock_blocks_view),
            ],
        );
        let slot_ranges = slot_ranges(&vec![slot_capacity; slots as usize]);
        let slot_ranges_buf = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh slot ranges"),
            contents: bytemuck::cast_slice(&slot_ranges),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        });
        let draw_args_buf = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh draws"),
            contents: bytemuck::cast_slice(&slot_draws(&slot_ranges)),
            usage: readable | wgpu::BufferUsages::INDIRECT | wgpu::BufferUsages::COPY_DST,
        });
        let mesher_bg = mesher_group(
            ctx,
            &layouts,
            &config_ring,
            &density_view,
            [
                &table_buf,
                &vertex_buf,
                &counters_buf,
                &draw_args_buf,
                &slot_ranges_buf,
            ],
        );
        let mesher_lighting_bg = bind::group(
            ctx,
            "mesher lighting",
            &layouts.mesher_lighting,
            &[view(&lighting_view)],
        );
        let frame_buf = buffer(
            ctx,
            "frame",
            std::mem::size_of::<FrameUniform>() as u64,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        let frame_bg = bind::group(
            ctx,
            "frame",
            &layouts.frame,
            &[frame_buf.as_entire_binding()],
        );
        let params = ParamsBuffer::new(ctx, &layouts, params_slots, graph.params);
        let voxel_size = cfg.cell_size();
        let owns_wetness = wetness.is_none();
        let wetness = match wetness {
            Some(w) => w,
            None => Wetness::new(ctx, &layouts, cfg.dims, voxel_size, footprint.wetness_bytes),
        };
        // One pair per stage: density, lighting, mesher.
        let timestamps = Timestamps::new(ctx, "stage timestamps", 3);
        // What was allocated, counted from the resources themselves (the parameter buffer
        // aside, as in `Footprint`).
        let memory_bytes = [&density_tex, &occlusion_tex, &lighting_tex, &rock_blocks_tex]
            .into_iter()
            .map(texture_bytes)
            .chain(
                [
                    &config_ring,
                    &rays_buf,
                    &table_buf,
                    &noise_table_buf,
                    &vertex_buf,
                    &counters_buf,
                    &draw_args_buf,
                    &slot_ranges_buf,
                    &frame_buf,
                ]
                .into_iter()
                .map(wgpu::Buffer::size),
            )
            .sum::<u64>()
            // A sibling's wetness and rock textures are the other scene's.
            + if owns_wetness {
                wetness.buf.size()
                    + std::mem::size_of::<WetVolumeUniform>() as u64
                    + rock_textures.memory_bytes()
            } else {
                0
            }
            + staging.as_ref().map_or(0, VolumeStaging::bytes);
        let scene = Scene {
            voxel_size,
            window,
            slot_ranges,
            slot_ranges_buf,
            layouts,
            fixed,
            graph,
            params,
            params_seed: Default::default(),
            table_seed: Default::default(),
            density_tex,
            lighting_tex,
            occlusion_tex,
            rock_blocks_tex,
            staging,
            density_view,
            lighting_view,
            config_ring,
            ring_slots,
            vertex_buf,
            table_buf,
            counters_buf,
            draw_args_buf,
            density_bg,
            noise_table_bg,
            rock_blocks_bg,
            occlusion_bg,
            lighting_bg,
            mesher_bg,
            mesher_lighting_bg,
            occlusion_fill_bg,
            frame_buf,
            frame_bg,
            wet_dims: wetness.dims,
            wet_buf: wetness.buf,
            wet_bg: wetness.bg,
            owns_wetness,
            rock_textures,
            timestamps,
            memory_bytes,
            quality: Quality::default(),
            cull_back_faces: false,
            cut: None,
            time_s: 0.0,
            ray_lanes: tuning.ray_lanes,
            uniform_params: tuning.uniform_params,
            cfg,
        };
        Ok(scene)
    }
}

/// What the scenes of one device can share: bind group layouts, pipelines and the baked rock
/// textures (handles; cloning shares them).
struct Shared {
    layouts: Layouts,
    fixed: FixedPipelines,
    graph: Arc<GraphPipelines>,
    rock_textures: RockTextures,
}

impl Shared {
    fn new(
        ctx: &GpuContext,
        compiled: &CompiledGraph,
        lib: &ShaderLibrary,
        tuning: StageTuning,
    ) -> Result<Self, GpuError> {
        let layouts = Layouts::new(ctx);
        let fixed = FixedPipelines::new(ctx, lib, &layouts, &tuning)?;
        let params = params_binding(ctx, tuning.uniform_params, compiled.layout.slot_count);
        let graph = GraphPipelines::new(ctx, lib, &layouts, compiled, tuning.noise_table, params)?;
        let graph = Arc::new(graph);
        let rock_textures = RockTextures::new(ctx, lib, &layouts.rock_textures)?;
        Ok(Shared {
            layouts,
            fixed,
            graph,
            rock_textures,
        })
    }
}

/// The wetness volume the rock renderer reads, and the water stage writes.
struct Wetness {
    dims: [u32; 3],
    buf: wgpu::Buffer,
    bg: wgpu::BindGroup,
}

impl Wetness {
    /// A dry wetness volume for a density volume of `dims` texels `voxel_size` apart.
    fn new(
        ctx: &GpuContext,
        layouts: &Layouts,
        dims: [u32; 3],
        voxel_size: f32,
        bytes: u64,
    ) -> Self {
        let dims = wetness_dims(dims);
        let readable = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC;
        // Created zeroed: dry rock until a water stage splats into it.
        let buf = buffer(
            ctx,
            "wetness",
            bytes,
            readable | wgpu::BufferUsages::COPY_DST,
        );
        let uniform = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("wetness volume"),
                contents: bytemuck::bytes_of(&WetVolumeUniform {
                    dims,
                    cell: 2.0 * voxel_size,
                }),
                usage: wgpu::BufferUsages::UNIFORM,
            });
        let bg = bind::group(
            ctx,
            "wetness",
            &layouts.wetness,
            &[uniform.as_entire_binding(), buf.as_entire_binding()],
        );
        Wetness { dims, buf, bg }
    }
}
