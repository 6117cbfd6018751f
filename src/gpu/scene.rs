//! The [`Scene`]: the density and lighting volumes, the chunked marching-cubes mesh and the
//! renderers for one compiled graph, plus roaming along Y.
//!
//! Roaming: the volume holds world slices `[window_first, window_first + dims.y)`, slice `s`
//! in texel row `s mod dims.y`. The mesh is kept in chunks of `chunk_rows` cell rows; chunk `j`
//! covers world cell rows `[j * chunk_rows, (j + 1) * chunk_rows)` and lives in vertex slot
//! `j mod slots`. Moving the window generates density for the new slices only, re-lights them
//! plus the rows whose occlusion rays reach them, and re-meshes the chunks those rows touch.
//! The CPU only writes a few uniforms.

use super::readback::{read_buffer, read_texture};
use super::rock_textures::RockTextures;
use super::stages::{
    poisson_directions, stage_texture, FixedPipelines, FrameUniform, GraphPipelines, Layouts,
    VolumeConfig, WetVolumeUniform, COLOR_FORMAT, CONFIG_STRIDE, DENSITY_FORMAT, DEPTH_FORMAT,
    LIGHTING_FORMAT, MAX_RAYS, OCCLUSION_FORMAT,
};
use super::volume_staging::VolumeStaging;
use super::{Camera, GpuContext, GpuError};
use crate::compile::{shaders::ShaderLibrary, CompiledGraph};
use crate::volume::mc::{self, Vertex};
use crate::volume::Volume;
use glam::Vec3;
use std::ops::Range;
use wgpu::util::DeviceExt;

/// Rendering quality of the rock.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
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

/// Which parts of the volume a submission regenerates.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Work {
    /// World slices whose density is generated.
    pub density: Option<Range<i32>>,
    /// World slices re-lit (at most two ranges: one at each end of the window).
    pub lighting: Vec<Range<i32>>,
    /// Chunks re-meshed.
    pub chunks: Vec<i64>,
    /// World slices that entered the window on a scroll: their wetness rows held the slices
    /// that left, and are cleared (dry rock).
    pub dry: Option<Range<i32>>,
}

/// Something drawn into the scene's render pass after the rock (water, swarm): depth-tested
/// against the rock, with the frame uniforms (camera, lights, time) bound at group 0.
pub trait Layer {
    /// Records GPU work the draw needs before the render pass begins (e.g. choosing levels of
    /// detail for this camera). The default does nothing.
    fn prepare(
        &self,
        _ctx: &GpuContext,
        _enc: &mut wgpu::CommandEncoder,
        _scene: &Scene,
        _camera: &Camera,
    ) {
    }

    /// Records the draws. `frame` is the scene's group-0 bind group (`shaders/shared/frame`).
    fn draw(&self, pass: &mut wgpu::RenderPass<'_>, frame: &wgpu::BindGroup);
}

/// Most lighting ranges one submission re-lights.
const LIGHTING_RANGES: usize = 2;

struct Timestamps {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    period_ns: f32,
}

/// The volumes, mesh and renderers of one graph.
pub struct Scene {
    cfg: SceneConfig,
    voxel_size: f32,
    window_first: i32,
    slots: u32,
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

/// Dims of the occlusion lattice's texture: X and Z compacted to the even texels plus the last,
/// Y in rows like the volume (see shaders/shared/volume.wgsl).
fn lattice_dims([x, y, z]: [u32; 3]) -> [u32; 3] {
    [x / 2 + 1, y, z / 2 + 1]
}

/// How many lattice coordinates cover `lo..=hi` (`lattice_count` in shaders/shared/volume.wgsl).
fn lattice_count(lo: i32, hi: i32) -> u32 {
    let g = lo - lo.rem_euclid(2);
    ((hi - g + 1) / 2 + 1) as u32
}

/// Checks dims and buffer sizes against the adapter before anything is allocated.
fn check_limits(ctx: &GpuContext, cfg: &SceneConfig, vertex_bytes: u64) -> Result<(), GpuError> {
    let l = ctx.device.limits();
    let [x, y, z] = cfg.dims;
    if cfg.dims.iter().any(|d| *d < 2) {
        return Err(GpuError::Limits(format!(
            "volume dims {x}x{y}x{z}: each must be at least 2"
        )));
    }
    let max3 = l.max_texture_dimension_3d;
    if cfg.dims.iter().any(|d| *d > max3) {
        return Err(GpuError::Limits(format!(
            "volume dims {x}x{y}x{z} exceed this adapter's 3D texture limit of {max3} per axis"
        )));
    }
    let groups = (u64::from(x - 1) * u64::from(z - 1)).div_ceil(64);
    if groups > u64::from(l.max_compute_workgroups_per_dimension) {
        return Err(GpuError::Limits(format!(
            "volume dims {x}x{y}x{z}: an X-Z slice of {} cells is more than this adapter dispatches at once",
            (x - 1) * (z - 1)
        )));
    }
    let max_buf = l.max_buffer_size.min(l.max_storage_buffer_binding_size);
    if vertex_bytes > max_buf {
        return Err(GpuError::Limits(format!(
            "the mesh buffer for {x}x{y}x{z} needs {} MiB; this adapter allows {} MiB per buffer (use smaller dims or a smaller vertex capacity)",
            vertex_bytes >> 20,
            max_buf >> 20
        )));
    }
    if cfg.rays as usize > MAX_RAYS || cfg.rays == 0 || cfg.samples == 0 {
        return Err(GpuError::Limits(format!(
            "occlusion needs 1..={MAX_RAYS} rays and at least one sample (got {} rays, {} samples)",
            cfg.rays, cfg.samples
        )));
    }
    Ok(())
}

impl Scene {
    /// Creates the scene for `compiled` with the parameter buffer `params` (from
    /// `compiled.layout.fill`) and generates the whole volume and mesh.
    pub fn new(
        ctx: &GpuContext,
        compiled: &CompiledGraph,
        lib: &ShaderLibrary,
        cfg: SceneConfig,
        params: &[[f32; 4]],
    ) -> Result<Self, GpuError> {
        let stride = std::mem::size_of::<Vertex>() as u64;
        let limits = ctx.device.limits();
        let max_buf = limits
            .max_buffer_size
            .min(limits.max_storage_buffer_binding_size);
        // The default shrinks to what the adapter can bind; an explicit capacity is honoured or
        // refused.
        let wanted = cfg
            .vertex_capacity
            .unwrap_or_else(|| cfg.default_capacity().min(max_buf / stride));
        check_limits(ctx, &cfg, wanted * stride)?;
        let [dx, dy, dz] = cfg.dims;
        let slots = (dy - 1).div_ceil(cfg.chunk_rows) + 1;
        let slot_capacity =
            u32::try_from((wanted / u64::from(slots)).max(3)).unwrap_or(u32::MAX / 2);
        let d = &ctx.device;
        let layouts = Layouts::new(ctx);
        let fixed = FixedPipelines::new(ctx, lib, &layouts)?;
        let graph = GraphPipelines::new(ctx, lib, &layouts, compiled)?;

        let rock_textures = RockTextures::new(ctx, lib, &layouts.rock_textures)?;
        let density_tex = texture_3d(ctx, "density", cfg.dims, DENSITY_FORMAT);
        let occlusion_dims = lattice_dims(cfg.dims);
        let occlusion_tex = texture_3d(ctx, "occlusion lattice", occlusion_dims, OCCLUSION_FORMAT);
        let lighting_tex = texture_3d(ctx, "lighting", cfg.dims, LIGHTING_FORMAT);
        let density_view = density_tex.create_view(&Default::default());
        let lighting_view = lighting_tex.create_view(&Default::default());
        let occlusion_view = occlusion_tex.create_view(&Default::default());
        let staging = VolumeStaging::new(ctx, cfg.dims, occlusion_dims);
        let output =
            |view, staged: fn(&VolumeStaging) -> &super::volume_staging::Staged| match &staging {
                Some(s) => staged(s).binding(),
                None => wgpu::BindingResource::TextureView(view),
            };
        let filter = if ctx.float32_filterable {
            wgpu::FilterMode::Linear
        } else {
            wgpu::FilterMode::Nearest
        };
        let sampler = d.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("density"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::Repeat,
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: filter,
            min_filter: filter,
            ..Default::default()
        });
        // Density, the lighting ranges, one per chunk, finalize.
        let ring_slots = 1 + LIGHTING_RANGES as u32 + slots + 1;
        let config_ring = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("volume configs"),
            size: CONFIG_STRIDE * u64::from(ring_slots),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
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
        let vertex_bytes = u64::from(slots) * u64::from(slot_capacity) * stride;
        let vertex_buf = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("mesh vertices"),
            size: vertex_bytes,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::VERTEX
                | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let counters_buf = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("mesh counters"),
            size: u64::from(slots) * 4,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let draw_args_buf = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("mesh draws"),
            size: u64::from(slots) * 16,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::INDIRECT
                | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let ring_binding = |binding: u32| wgpu::BindGroupEntry {
            binding,
            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer: &config_ring,
                offset: 0,
                size: wgpu::BufferSize::new(std::mem::size_of::<VolumeConfig>() as u64),
            }),
        };
        let density_bg = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("density"),
            layout: &layouts.density,
            entries: &[
                ring_binding(0),
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: output(&density_view, |s| &s.density),
                },
            ],
        });
        fn texture(binding: u32, view: &wgpu::TextureView) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding,
                resource: wgpu::BindingResource::TextureView(view),
            }
        }
        let occlusion_bg = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("occlusion"),
            layout: &layouts.occlusion,
            entries: &[
                ring_binding(0),
                texture(1, &density_view),
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(&sampler),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: rays_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: output(&occlusion_view, |s| &s.occlusion),
                },
            ],
        });
        let lighting_bg = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lighting"),
            layout: &layouts.lighting,
            entries: &[
                ring_binding(0),
                texture(1, &density_view),
                texture(2, &occlusion_view),
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: output(&lighting_view, |s| &s.lighting),
                },
            ],
        });
        let mesher_bg = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mesher"),
            layout: &layouts.mesher,
            entries: &[
                ring_binding(0),
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&density_view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(&lighting_view),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: table_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: vertex_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: counters_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 6,
                    resource: draw_args_buf.as_entire_binding(),
                },
            ],
        });
        let frame_buf = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame"),
            size: std::mem::size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let frame_bg = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame"),
            layout: &layouts.frame,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: frame_buf.as_entire_binding(),
            }],
        });
        let (params_buf, params_bg) = params_buffer(ctx, &layouts, compiled.layout.slot_count);
        let voxel_size = 2.0 / (dx - 1) as f32;
        let wet_dims = wetness_dims(cfg.dims);
        let wet_bytes = wet_dims.iter().map(|d| u64::from(*d)).product::<u64>() * 4;
        // Created zeroed: dry rock until a water stage splats into it.
        let wet_buf = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("wetness"),
            size: wet_bytes,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let wet_uniform = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("wetness volume"),
            contents: bytemuck::bytes_of(&WetVolumeUniform {
                dims: wet_dims,
                cell: 2.0 * voxel_size,
            }),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let wet_bg = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("wetness"),
            layout: &layouts.wetness,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wet_uniform.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wet_buf.as_entire_binding(),
                },
            ],
        });
        let timestamps = ctx.timestamps.then(|| Timestamps {
            set: d.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("stage timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 6,
            }),
            resolve: d.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamp resolve"),
                // One aligned block per stage's pair of timestamps.
                size: 3 * wgpu::QUERY_RESOLVE_BUFFER_ALIGNMENT,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            period_ns: ctx.queue.get_timestamp_period(),
        });
        let texels = u64::from(dx) * u64::from(dy) * u64::from(dz);
        let memory_bytes = texels * 8
            + occlusion_dims
                .iter()
                .map(|d| u64::from(*d))
                .product::<u64>()
                * 4
            + vertex_bytes
            + table.len() as u64 * 4
            + CONFIG_STRIDE * u64::from(ring_slots)
            + wet_bytes
            + rock_textures.memory_bytes()
            + staging.as_ref().map_or(0, VolumeStaging::bytes);
        let mut scene = Scene {
            voxel_size,
            window_first: -((dy as i32 - 1) / 2),
            slots,
            slot_capacity,
            layouts,
            fixed,
            graph,
            params_buf,
            params_slots: compiled.layout.slot_count,
            params_bg,
            density_tex,
            lighting_tex,
            occlusion_tex,
            staging,
            density_view,
            lighting_view,
            config_ring,
            ring_slots,
            vertex_buf,
            counters_buf,
            draw_args_buf,
            density_bg,
            occlusion_bg,
            lighting_bg,
            mesher_bg,
            frame_buf,
            frame_bg,
            wet_dims,
            wet_buf,
            wet_bg,
            rock_textures,
            timestamps,
            memory_bytes,
            quality: Quality::default(),
            time_s: 0.0,
            cfg,
        };
        scene.write_params(ctx, params);
        scene.rebuild(ctx);
        if super::tracing() {
            // Only when tracing: wait, so a stalled stage shows up here.
            ctx.wait();
            super::trace("first rebuild done");
        }
        Ok(scene)
    }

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
        self.window_first
    }

    /// World-space box the volume covers now.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let [dx, dy, dz] = self.cfg.dims;
        let v = self.voxel_size;
        let lo = Vec3::new(-1.0, self.window_first as f32 * v, -1.0);
        let hi = Vec3::new(
            -1.0 + (dx - 1) as f32 * v,
            (self.window_first + dy as i32 - 1) as f32 * v,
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
            let (buf, bg) = params_buffer(ctx, &self.layouts, compiled.layout.slot_count);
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

    fn visible_chunks(&self) -> Range<i64> {
        let c = i64::from(self.cfg.chunk_rows);
        let lo = i64::from(self.window_first);
        let hi = lo + i64::from(self.cfg.dims[1]) - 1; // one past the last cell row
        lo.div_euclid(c)..(hi - 1).div_euclid(c) + 1
    }

    fn chunk_rows(&self, chunk: i64) -> Range<i32> {
        let c = i64::from(self.cfg.chunk_rows);
        let lo = i64::from(self.window_first);
        let hi = lo + i64::from(self.cfg.dims[1]) - 1;
        let a = (chunk * c).max(lo);
        let b = ((chunk + 1) * c).min(hi);
        a as i32..b.max(a) as i32
    }

    /// Cell rows one mesher thread classifies: up to 4 (`MAX_ROWS_PER_THREAD` in
    /// shaders/mesher.wgsl), dividing the chunk rows so no thread's rows straddle two chunks.
    fn rows_per_thread(&self) -> u32 {
        [4, 2, 1]
            .into_iter()
            .find(|k| self.cfg.chunk_rows % k == 0)
            .unwrap_or(1)
    }

    /// The cell rows of `chunks`, consecutive chunks merged into one range; empty ones dropped.
    fn chunk_runs(&self, chunks: &[i64]) -> Vec<Range<i32>> {
        let mut runs: Vec<Range<i32>> = Vec::new();
        for rows in chunks.iter().map(|c| self.chunk_rows(*c)) {
            match runs.last_mut() {
                _ if rows.is_empty() => {}
                Some(last) if last.end == rows.start => last.end = rows.end,
                _ => runs.push(rows),
            }
        }
        runs
    }

    fn slot_of(&self, chunk: i64) -> u32 {
        chunk.rem_euclid(i64::from(self.slots)) as u32
    }

    fn window(&self) -> Range<i32> {
        self.window_first..self.window_first + self.cfg.dims[1] as i32
    }

    /// Everything: density, lighting and every visible chunk.
    pub fn full_work(&self) -> Work {
        Work {
            density: Some(self.window()),
            lighting: vec![self.window()],
            chunks: self.visible_chunks().collect(),
            dry: None,
        }
    }

    /// Regenerates the whole volume and mesh (after a param edit or a new graph).
    pub fn rebuild(&mut self, ctx: &GpuContext) {
        let work = self.full_work();
        self.submit(ctx, &work, false);
    }

    /// Moves the window so it starts at world slice `first`, generating only what changed.
    pub fn scroll_to(&mut self, ctx: &GpuContext, first: i32) -> Work {
        let work = self.scroll_work(first);
        self.submit(ctx, &work, false);
        work
    }

    /// The work a move of the window to `first` needs (and moves the window).
    fn scroll_work(&mut self, first: i32) -> Work {
        let old = self.window();
        self.window_first = first;
        let new = self.window();
        if new == old {
            return Work::default();
        }
        if (new.start - old.start).unsigned_abs() >= self.cfg.dims[1] {
            return Work {
                dry: Some(new),
                ..self.full_work()
            };
        }
        let up = new.start > old.start;
        let fresh = if up {
            old.end..new.end
        } else {
            new.start..old.start
        };
        // Occlusion rays reach `margin` rows: rows next to the fresh slices see new rock, and
        // rows next to the end that was dropped now see air where rock was.
        let margin = (self.ray_length().ceil() as i32) + 1;
        let entering = if up {
            (fresh.start - margin).max(new.start)..fresh.end
        } else {
            fresh.start..(fresh.end + margin).min(new.end)
        };
        let leaving = if up {
            new.start..(new.start + margin).min(entering.start)
        } else {
            (new.end - margin).max(entering.end)..new.end
        };
        let lighting: Vec<Range<i32>> = [entering, leaving]
            .into_iter()
            .filter(|r| !r.is_empty())
            .collect();
        // Cells read the gradient one slice beyond their corners; the chunks at the dropped end
        // are re-meshed too, so none keeps triangles outside the window.
        let c = i64::from(self.cfg.chunk_rows);
        let visible = self.visible_chunks();
        let mut chunks: Vec<i64> = lighting
            .iter()
            .flat_map(|r| {
                (i64::from(r.start) - 2).div_euclid(c)..=(i64::from(r.end) + 1).div_euclid(c)
            })
            .filter(|j| visible.contains(j))
            .collect();
        chunks.sort_unstable();
        chunks.dedup();
        Work {
            density: Some(fresh.clone()),
            lighting,
            chunks,
            dry: Some(fresh),
        }
    }

    fn ray_length(&self) -> f32 {
        self.cfg.ray_fraction * (self.cfg.dims[0] - 1) as f32
    }

    fn base_config(&self) -> VolumeConfig {
        VolumeConfig {
            dims: self.cfg.dims,
            window_first: self.window_first,
            voxel_size: self.voxel_size,
            ray_length: self.ray_length(),
            samples: self.cfg.samples,
            rays: self.cfg.rays,
            vertex_capacity: self.slot_capacity,
            chunk_rows: self.cfg.chunk_rows,
            slots: self.slots,
            rows_per_thread: self.rows_per_thread(),
            ..Default::default()
        }
    }

    /// Encodes `work` into `enc`, with timestamps around each stage if `timed`.
    pub fn encode(
        &self,
        ctx: &GpuContext,
        enc: &mut wgpu::CommandEncoder,
        work: &Work,
        timed: bool,
    ) {
        let base = self.base_config();
        let mut configs = vec![VolumeConfig::default(); self.ring_slots as usize];
        let ring = |i: usize| (i as u64 * CONFIG_STRIDE) as u32;
        let [dx, _, dz] = self.cfg.dims;
        let ts = self.timestamps.as_ref().filter(|_| timed);
        let writes = |i: u32| {
            ts.map(|t| wgpu::ComputePassTimestampWrites {
                query_set: &t.set,
                beginning_of_pass_write_index: Some(2 * i),
                end_of_pass_write_index: Some(2 * i + 1),
            })
        };
        if let Some(r) = &work.density {
            configs[0] = VolumeConfig {
                first: r.start,
                count: (r.end - r.start) as u32,
                ..base
            };
        }
        for (i, r) in work.lighting.iter().enumerate().take(LIGHTING_RANGES) {
            configs[1 + i] = VolumeConfig {
                first: r.start,
                count: (r.end - r.start) as u32,
                ..base
            };
        }
        // One mesher dispatch per run of consecutive chunks (a rebuild is one run).
        let chunk_ring = 1 + LIGHTING_RANGES;
        let runs = self.chunk_runs(&work.chunks);
        for (i, rows) in runs.iter().enumerate() {
            configs[chunk_ring + i] = VolumeConfig {
                first: rows.start,
                count: (rows.end - rows.start) as u32,
                ..base
            };
        }
        let finalize = self.ring_slots as usize - 1;
        configs[finalize] = VolumeConfig {
            count: self.slots,
            ..base
        };
        let mut bytes = vec![0u8; (CONFIG_STRIDE * u64::from(self.ring_slots)) as usize];
        for (i, c) in configs.iter().enumerate() {
            let at = i * CONFIG_STRIDE as usize;
            bytes[at..at + std::mem::size_of::<VolumeConfig>()]
                .copy_from_slice(bytemuck::bytes_of(c));
        }
        ctx.queue.write_buffer(&self.config_ring, 0, &bytes);

        if let Some(r) = &work.dry {
            self.clear_wetness(enc, r.clone());
        }
        if let Some(r) = &work.density {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("density"),
                timestamp_writes: writes(0),
            });
            pass.set_pipeline(&self.graph.density);
            pass.set_bind_group(0, &self.density_bg, &[ring(0)]);
            pass.set_bind_group(1, &self.params_bg, &[]);
            pass.dispatch_workgroups(
                dx.div_ceil(4),
                ((r.end - r.start) as u32).div_ceil(4),
                dz.div_ceil(4),
            );
        }
        if let (Some(s), Some(_)) = (&self.staging, &work.density) {
            s.density.copy_to(enc, &self.density_tex);
        }
        if !work.lighting.is_empty() {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("lighting"),
                timestamp_writes: writes(1),
            });
            let window = self.window();
            let [lx, _, lz] = lattice_dims(self.cfg.dims);
            pass.set_pipeline(&self.fixed.occlusion);
            for (i, r) in work.lighting.iter().enumerate().take(LIGHTING_RANGES) {
                // The lattice slices that the slices of `r` interpolate (see occlusion.wgsl).
                let lo = (r.start - 1).max(window.start);
                let hi = r.end.min(window.end - 1);
                pass.set_bind_group(0, &self.occlusion_bg, &[ring(1 + i)]);
                pass.dispatch_workgroups(
                    lx.div_ceil(4),
                    lattice_count(lo, hi).div_ceil(4),
                    lz.div_ceil(4),
                );
            }
            if let Some(s) = &self.staging {
                // The lighting pass reads the lattice from its texture: copy it in between.
                drop(pass);
                s.occlusion.copy_to(enc, &self.occlusion_tex);
                pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("lighting"),
                    timestamp_writes: None,
                });
            }
            pass.set_pipeline(&self.fixed.lighting);
            for (i, r) in work.lighting.iter().enumerate().take(LIGHTING_RANGES) {
                pass.set_bind_group(0, &self.lighting_bg, &[ring(1 + i)]);
                pass.dispatch_workgroups(
                    dx.div_ceil(4),
                    ((r.end - r.start) as u32).div_ceil(4),
                    dz.div_ceil(4),
                );
            }
            drop(pass);
            if let Some(s) = &self.staging {
                s.lighting.copy_to(enc, &self.lighting_tex);
            }
        }
        for chunk in &work.chunks {
            let slot = u64::from(self.slot_of(*chunk));
            enc.clear_buffer(&self.counters_buf, slot * 4, Some(4));
        }
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("mesher"),
                timestamp_writes: writes(2),
            });
            pass.set_pipeline(&self.fixed.mesher);
            let plane = ((dx - 1) * (dz - 1)).div_ceil(64);
            let k = self.rows_per_thread() as i32;
            for (i, rows) in runs.iter().enumerate() {
                pass.set_bind_group(0, &self.mesher_bg, &[ring(chunk_ring + i)]);
                // Blocks of k rows aligned to world multiples of k (see mesher.wgsl).
                let blocks = (rows.end - 1).div_euclid(k) - rows.start.div_euclid(k) + 1;
                pass.dispatch_workgroups(plane, blocks as u32, 1);
            }
            pass.set_pipeline(&self.fixed.finalize);
            pass.set_bind_group(0, &self.mesher_bg, &[ring(finalize)]);
            pass.dispatch_workgroups(self.slots.div_ceil(64), 1, 1);
        }
        if let Some(t) = ts {
            // Resolve only the queries this submission wrote: some drivers wait forever on a
            // query that was never written.
            let mut written: Vec<Range<u32>> = Vec::with_capacity(3);
            written.push(4..6);
            if work.density.is_some() {
                written.push(0..2);
            }
            if !work.lighting.is_empty() {
                written.push(2..4);
            }
            for r in written {
                let offset = u64::from(r.start / 2) * wgpu::QUERY_RESOLVE_BUFFER_ALIGNMENT;
                enc.resolve_query_set(&t.set, r, &t.resolve, offset);
            }
        }
    }

    /// Clears the wetness rows of world slices `slices` (a wetness row spans two slices; the
    /// row past the last one is cleared too, as wetness is interpolated across it).
    fn clear_wetness(&self, enc: &mut wgpu::CommandEncoder, slices: Range<i32>) {
        let [wx, wy, wz] = self.wet_dims.map(u64::from);
        let first = slices.start.div_euclid(2);
        let count = ((slices.end - 1).div_euclid(2) - first + 2).clamp(0, wy as i32) as u64;
        let row = first.rem_euclid(wy as i32) as u64;
        // The rows, split where they wrap.
        let runs = [
            (row, count.min(wy - row)),
            (0, count.saturating_sub(wy - row)),
        ];
        for z in 0..wz {
            for (start, len) in runs.into_iter().filter(|(_, len)| *len > 0) {
                let at = ((z * wy + start) * wx) * 4;
                enc.clear_buffer(&self.wet_buf, at, Some(len * wx * 4));
            }
        }
    }

    /// Encodes and submits `work`; with `timed`, waits and returns the GPU time per stage
    /// (where the adapter has timestamp queries).
    pub fn submit(&self, ctx: &GpuContext, work: &Work, timed: bool) -> Option<StageTimes> {
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        self.encode(ctx, &mut enc, work, timed);
        ctx.queue.submit([enc.finish()]);
        let t = self.timestamps.as_ref().filter(|_| timed)?;
        let raw = read_buffer(
            ctx,
            &t.resolve,
            0,
            3 * wgpu::QUERY_RESOLVE_BUFFER_ALIGNMENT,
            "timestamps",
        )
        .ok()?;
        let words: Vec<u64> = bytemuck::pod_collect_to_vec(&raw);
        let block = (wgpu::QUERY_RESOLVE_BUFFER_ALIGNMENT / 8) as usize;
        let ticks: Vec<u64> = (0..3)
            .flat_map(|i| [words[i * block], words[i * block + 1]])
            .collect();
        let span = |a: usize, b: usize| {
            if ticks[b] >= ticks[a] && ticks[a] != 0 {
                (ticks[b] - ticks[a]) as f64 * f64::from(t.period_ns) * 1e-6
            } else {
                0.0
            }
        };
        let first = if work.density.is_some() {
            0
        } else if !work.lighting.is_empty() {
            2
        } else {
            4
        };
        Some(StageTimes {
            density_ms: if work.density.is_some() {
                span(0, 1)
            } else {
                0.0
            },
            lighting_ms: if work.lighting.is_empty() {
                0.0
            } else {
                span(2, 3)
            },
            mesh_ms: span(4, 5),
            total_ms: span(first, 5),
        })
    }

    /// Whether GPU timestamps are available.
    pub fn has_timestamps(&self) -> bool {
        self.timestamps.is_some()
    }

    fn counters(&self, ctx: &GpuContext) -> Result<Vec<u32>, GpuError> {
        let raw = read_buffer(
            ctx,
            &self.counters_buf,
            0,
            u64::from(self.slots) * 4,
            "mesh counters",
        )?;
        Ok(bytemuck::pod_collect_to_vec(&raw))
    }

    /// Vertex counts of the mesh (reads a few bytes back).
    pub fn mesh_stats(&self, ctx: &GpuContext) -> Result<MeshStats, GpuError> {
        let counters = self.counters(ctx)?;
        let cap = u64::from(self.slot_capacity);
        let mut s = MeshStats {
            capacity: cap * u64::from(self.slots),
            ..Default::default()
        };
        for chunk in self.visible_chunks() {
            let n = u64::from(counters[self.slot_of(chunk) as usize]);
            s.needed += n;
            s.vertices += n.min(cap);
            if n > cap {
                s.overflowed_chunks += 1;
            }
        }
        Ok(s)
    }

    /// The mesh read back: every visible chunk's triangles, bottom chunk first.
    pub fn read_mesh(&self, ctx: &GpuContext) -> Result<Vec<Vertex>, GpuError> {
        let counters = self.counters(ctx)?;
        let stride = std::mem::size_of::<Vertex>() as u64;
        let mut out = Vec::new();
        for chunk in self.visible_chunks() {
            let slot = self.slot_of(chunk);
            let n = u64::from(counters[slot as usize].min(self.slot_capacity));
            let at = u64::from(slot) * u64::from(self.slot_capacity) * stride;
            let raw = read_buffer(ctx, &self.vertex_buf, at, n * stride, "mesh")?;
            // Read-back bytes carry no alignment guarantee: copy rather than cast in place.
            out.extend(bytemuck::pod_collect_to_vec::<u8, Vertex>(&raw));
        }
        Ok(out)
    }

    /// The density volume read back, rows in world order from the window's first slice.
    pub fn read_density(&self, ctx: &GpuContext) -> Result<Volume, GpuError> {
        let raw = read_texture(ctx, &self.density_tex, 4, "density volume")?;
        let ring: Vec<f32> = bytemuck::pod_collect_to_vec(&raw);
        let [dx, dy, dz] = self.cfg.dims.map(|v| v as usize);
        let mut data = vec![0.0f32; dx * dy * dz];
        for z in 0..dz {
            for y in 0..dy {
                let row = (self.window_first + y as i32).rem_euclid(dy as i32) as usize;
                let src = (z * dy + row) * dx;
                let dst = (z * dy + y) * dx;
                data[dst..dst + dx].copy_from_slice(&ring[src..src + dx]);
            }
        }
        let (lo, _) = self.bounds();
        Ok(Volume {
            dims: self.cfg.dims,
            origin: lo.to_array(),
            voxel_size: self.voxel_size,
            data,
        })
    }

    /// The lighting volume read back (RGBA8: normal * 0.5 + 0.5, occlusion), world row order.
    pub fn read_lighting(&self, ctx: &GpuContext) -> Result<Vec<[u8; 4]>, GpuError> {
        let raw = read_texture(ctx, &self.lighting_tex, 4, "lighting volume")?;
        let ring: Vec<[u8; 4]> = bytemuck::pod_collect_to_vec(&raw);
        let [dx, dy, dz] = self.cfg.dims.map(|v| v as usize);
        let mut out = vec![[0u8; 4]; dx * dy * dz];
        for z in 0..dz {
            for y in 0..dy {
                let row = (self.window_first + y as i32).rem_euclid(dy as i32) as usize;
                let (src, dst) = ((z * dy + row) * dx, (z * dy + y) * dx);
                out[dst..dst + dx].copy_from_slice(&ring[src..src + dx]);
            }
        }
        Ok(out)
    }

    fn frame_uniform(&self, camera: &Camera, size: [u32; 2]) -> FrameUniform {
        let vp = camera.view_proj(size[0] as f32 / size[1].max(1) as f32);
        let eye = camera.eye();
        let dir = |x: f32, y: f32, z: f32| {
            let v = Vec3::new(x, y, z).normalize();
            [v.x, v.y, v.z, 0.0]
        };
        FrameUniform {
            view_proj: vp.to_cols_array_2d(),
            inv_view_proj: vp.inverse().to_cols_array_2d(),
            eye: [eye.x, eye.y, eye.z, 1.0],
            light_dirs: [
                dir(0.5, 0.8, 0.35),
                dir(-0.7, 0.35, -0.25),
                dir(0.1, 0.25, -0.95),
            ],
            light_colors: [
                [1.0, 0.95, 0.86, 0.0],
                [0.30, 0.36, 0.45, 0.0],
                [0.22, 0.22, 0.24, 0.0],
            ],
            params: [self.time_s, self.quality as u32 as f32, 0.03, 0.0],
        }
    }

    /// Draws sky and rock into `color` (Rgba8UnormSrgb) and `depth` (Depth32Float) of `size`.
    pub fn render(
        &self,
        ctx: &GpuContext,
        enc: &mut wgpu::CommandEncoder,
        color: &wgpu::TextureView,
        depth: &wgpu::TextureView,
        size: [u32; 2],
        camera: &Camera,
    ) {
        self.render_layers(ctx, enc, color, depth, size, camera, &[]);
    }

    /// Like [`Scene::render`], then draws `layers` into the same pass.
    #[allow(clippy::too_many_arguments)]
    pub fn render_layers(
        &self,
        ctx: &GpuContext,
        enc: &mut wgpu::CommandEncoder,
        color: &wgpu::TextureView,
        depth: &wgpu::TextureView,
        size: [u32; 2],
        camera: &Camera,
        layers: &[&dyn Layer],
    ) {
        ctx.queue.write_buffer(
            &self.frame_buf,
            0,
            bytemuck::bytes_of(&self.frame_uniform(camera, size)),
        );
        for layer in layers {
            layer.prepare(ctx, enc, self, camera);
        }
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: color,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.fixed.sky);
        pass.set_bind_group(0, &self.frame_bg, &[]);
        pass.draw(0..3, 0..1);
        pass.set_pipeline(self.graph.rock(ctx, &self.layouts, self.quality));
        pass.set_bind_group(0, &self.frame_bg, &[]);
        pass.set_bind_group(1, &self.params_bg, &[]);
        pass.set_bind_group(2, &self.wet_bg, &[]);
        pass.set_bind_group(3, &self.rock_textures.bind_group, &[]);
        pass.set_vertex_buffer(0, self.vertex_buf.slice(..));
        for chunk in self.visible_chunks() {
            pass.draw_indirect(&self.draw_args_buf, u64::from(self.slot_of(chunk)) * 16);
        }
        for layer in layers {
            layer.draw(&mut pass, &self.frame_bg);
        }
    }
}

/// Texels of the half-resolution wetness volume for density `dims` (cell corners: one wetness
/// texel on every other density texel).
pub fn wetness_dims(dims: [u32; 3]) -> [u32; 3] {
    dims.map(|d| (d - 1) / 2 + 1)
}

fn params_buffer(
    ctx: &GpuContext,
    layouts: &Layouts,
    slots: u32,
) -> (wgpu::Buffer, wgpu::BindGroup) {
    let buf = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("graph params"),
        size: u64::from(slots.max(1)) * 16,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let bg = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("graph params"),
        layout: &layouts.params,
        entries: &[wgpu::BindGroupEntry {
            binding: crate::compile::PARAMS_BINDING,
            resource: buf.as_entire_binding(),
        }],
    });
    (buf, bg)
}

/// An offscreen colour + depth target.
pub struct RenderTarget {
    /// Colour (Rgba8UnormSrgb, COPY_SRC and TEXTURE_BINDING).
    pub color: wgpu::Texture,
    /// Its view.
    pub color_view: wgpu::TextureView,
    /// Depth.
    pub depth_view: wgpu::TextureView,
    /// Width, height.
    pub size: [u32; 2],
}

impl RenderTarget {
    /// A target of `size` (clamped to the adapter's 2D limit).
    pub fn new(ctx: &GpuContext, size: [u32; 2]) -> Result<Self, GpuError> {
        let max = ctx.device.limits().max_texture_dimension_2d;
        if size.iter().any(|s| *s == 0 || *s > max) {
            return Err(GpuError::Limits(format!(
                "image size {}x{} must be between 1 and {max} per side on this adapter",
                size[0], size[1]
            )));
        }
        let extent = wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: 1,
        };
        let tex = |format, usage, label| {
            ctx.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: extent,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let color = tex(
            COLOR_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::TEXTURE_BINDING,
            "colour target",
        );
        let depth = tex(
            DEPTH_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
            "depth target",
        );
        Ok(RenderTarget {
            color_view: color.create_view(&Default::default()),
            depth_view: depth.create_view(&Default::default()),
            color,
            size,
        })
    }

    /// Renders `scene` and reads the picture back.
    pub fn render_image(
        &self,
        ctx: &GpuContext,
        scene: &Scene,
        camera: &Camera,
    ) -> Result<image::RgbaImage, GpuError> {
        self.render_image_layers(ctx, scene, camera, &[])
    }

    /// Renders `scene` with `layers` (water, swarm) and reads the picture back.
    pub fn render_image_layers(
        &self,
        ctx: &GpuContext,
        scene: &Scene,
        camera: &Camera,
        layers: &[&dyn Layer],
    ) -> Result<image::RgbaImage, GpuError> {
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        scene.render_layers(
            ctx,
            &mut enc,
            &self.color_view,
            &self.depth_view,
            self.size,
            camera,
            layers,
        );
        ctx.queue.submit([enc.finish()]);
        let raw = read_texture(ctx, &self.color, 4, "image")?;
        image::RgbaImage::from_raw(self.size[0], self.size[1], raw).ok_or_else(|| {
            GpuError::Readback {
                what: "image".into(),
                message: "size mismatch".into(),
            }
        })
    }
}
