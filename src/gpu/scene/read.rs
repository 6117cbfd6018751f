//! Copies of the scene's results back to the CPU: the mesh's counts and vertices, the density
//! volume and the lighting volume, rows put back in world order.

use super::{MeshStats, Scene};
use crate::compile::shaders::ShaderLibrary;
use crate::gpu::bind::{self, view};
use crate::gpu::readback::{read_buffer, read_texture};
use crate::gpu::stages::{
    poisson_directions, reference_occlusion_pipeline, VolumeConfig, MAX_RAYS,
};
use crate::gpu::{GpuContext, GpuError};
use crate::volume::mc::{PackedVertex, Vertex};
use crate::volume::Volume;
use wgpu::util::DeviceExt;

impl Scene {
    /// The slots' words of `buf`, `words` a slot, read back.
    fn slot_words(
        &self,
        ctx: &GpuContext,
        buf: &wgpu::Buffer,
        words: u64,
        what: &str,
    ) -> Result<Vec<u32>, GpuError> {
        let bytes = u64::from(self.window.slots) * words * 4;
        let raw = read_buffer(ctx, buf, 0, bytes, what)?;
        Ok(bytemuck::pod_collect_to_vec(&raw))
    }

    pub(super) fn counters(&self, ctx: &GpuContext) -> Result<Vec<u32>, GpuError> {
        self.slot_words(ctx, &self.counters_buf, 1, "mesh counters")
    }

    /// Vertex counts of the mesh (reads a few bytes back).
    pub fn mesh_stats(&self, ctx: &GpuContext) -> Result<MeshStats, GpuError> {
        let counters = self.counters(ctx)?;
        let mut s = MeshStats {
            capacity: self.slot_ranges.iter().map(|r| u64::from(r[1])).sum(),
            ..Default::default()
        };
        for chunk in self.window.visible_chunks() {
            let slot = self.window.slot_of(chunk) as usize;
            let (n, cap) = (
                u64::from(counters[slot]),
                u64::from(self.slot_ranges[slot][1]),
            );
            s.needed += n;
            s.vertices += n.min(cap);
            if n > cap {
                s.overflowed_chunks += 1;
            }
        }
        Ok(s)
    }

    /// The indirect draws of the visible chunks' slots as the rock renderer issues them, bottom
    /// chunk first: (vertex count, instance count, first vertex, first instance) each.
    pub fn chunk_draws(&self, ctx: &GpuContext) -> Result<Vec<[u32; 4]>, GpuError> {
        let words = self.slot_words(ctx, &self.draw_args_buf, 4, "mesh draws")?;
        let draws: &[[u32; 4]] = bytemuck::cast_slice(&words);
        Ok(self
            .window
            .visible_chunks()
            .map(|chunk| draws[self.window.slot_of(chunk) as usize])
            .collect())
    }

    /// The mesh read back: every visible chunk's triangles, bottom chunk first, unpacked.
    pub fn read_mesh(&self, ctx: &GpuContext) -> Result<Vec<Vertex>, GpuError> {
        let counters = self.counters(ctx)?;
        let mut out = Vec::new();
        for chunk in self.window.visible_chunks() {
            out.extend(self.read_slot(ctx, chunk, &counters)?);
        }
        Ok(out)
    }

    /// The chunks `chunks` (of those visible) read back, bottom chunk first: each one's
    /// triangles and the vertices it needed (more than it holds when its slot overflowed).
    pub fn read_chunks(
        &self,
        ctx: &GpuContext,
        chunks: std::ops::Range<i64>,
    ) -> Result<Vec<(Vec<Vertex>, u64)>, GpuError> {
        let counters = self.counters(ctx)?;
        let visible = self.window.visible_chunks();
        chunks
            .filter(|c| visible.contains(c))
            .map(|chunk| {
                let needed = u64::from(counters[self.window.slot_of(chunk) as usize]);
                Ok((self.read_slot(ctx, chunk, &counters)?, needed))
            })
            .collect()
    }

    /// The triangles of `chunk`'s slot, as many as it holds, unpacked.
    fn read_slot(
        &self,
        ctx: &GpuContext,
        chunk: i64,
        counters: &[u32],
    ) -> Result<Vec<Vertex>, GpuError> {
        let stride = std::mem::size_of::<PackedVertex>() as u64;
        let slot = self.window.slot_of(chunk) as usize;
        let [start, cap] = self.slot_ranges[slot];
        let n = u64::from(counters[slot].min(cap));
        if n == 0 {
            return Ok(Vec::new());
        }
        let at = u64::from(start) * stride;
        let raw = read_buffer(ctx, &self.vertex_buf, at, n * stride, "mesh")?;
        // Read-back bytes carry no alignment guarantee: copy rather than cast in place.
        let packed = bytemuck::pod_collect_to_vec::<u8, PackedVertex>(&raw);
        Ok(packed.iter().map(PackedVertex::unpack).collect())
    }

    /// Moves the window to start at world slice `first` and generates the density of every
    /// slice it holds, and nothing else: the lighting, the mesh and the wetness are left as they
    /// were, stale. For bakes of the density alone, which read it back next
    /// ([`Self::read_density`]).
    pub fn generate_density_at(&mut self, ctx: &GpuContext, first: i32) {
        self.window.first = first;
        let work = super::Work {
            density: Some(self.window.range()),
            ..Default::default()
        };
        self.submit(ctx, &work, false);
    }

    /// The density volume read back, rows in world order from the window's first slice.
    pub fn read_density(&self, ctx: &GpuContext) -> Result<Volume, GpuError> {
        let raw = ctx.guarded("reading the density volume back", || {
            read_texture(ctx, &self.density_tex, 4, "density volume")
        })?;
        let ring: Vec<f32> = bytemuck::pod_collect_to_vec(&raw);
        let [dx, dy, dz] = self.cfg.dims.map(|v| v as usize);
        let mut data = vec![0.0f32; dx * dy * dz];
        for z in 0..dz {
            for y in 0..dy {
                let row = self.window.texel_row(self.window.first + y as i32) as usize;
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
        let raw = ctx.guarded("reading the lighting volume back", || {
            read_texture(ctx, &self.lighting_tex, 4, "lighting volume")
        })?;
        let ring: Vec<[u8; 4]> = bytemuck::pod_collect_to_vec(&raw);
        let [dx, dy, dz] = self.cfg.dims.map(|v| v as usize);
        let mut out = vec![[0u8; 4]; dx * dy * dz];
        for z in 0..dz {
            for y in 0..dy {
                let row = self.window.texel_row(self.window.first + y as i32) as usize;
                let (src, dst) = ((z * dy + row) * dx, (z * dy + y) * dx);
                out[dst..dst + dx].copy_from_slice(&ring[src..src + dx]);
            }
        }
        Ok(out)
    }

    /// The seed's occlusion marched by brute force on the GPU at every texel of the window
    /// (shaders/occlusion_reference.wgsl: every ray, every sample, no lattice or skipping),
    /// world row order like [`Self::read_lighting`]; 0 at rock texels. The yardstick the
    /// lighting volume's occlusion is held against; as slow as the seed's pass over every
    /// texel, so for tests and comparisons, not for rebuilds.
    pub fn reference_occlusion(
        &self,
        ctx: &GpuContext,
        lib: &ShaderLibrary,
    ) -> Result<Vec<f32>, GpuError> {
        let (pipeline, layout) = reference_occlusion_pipeline(ctx, lib)?;
        let d = &ctx.device;
        let config = VolumeConfig {
            first: self.window.first,
            count: self.cfg.dims[1],
            ..self.base_config()
        };
        let config_buf = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("reference occlusion config"),
            contents: bytemuck::bytes_of(&config),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let mut dirs = poisson_directions(self.cfg.rays as usize);
        dirs.resize(MAX_RAYS, [0.0; 4]);
        let rays_buf = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("reference occlusion rays"),
            contents: bytemuck::cast_slice(&dirs),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let texels: u64 = self.cfg.dims.iter().map(|v| u64::from(*v)).product();
        let out = ctx.guarded("the reference occlusion buffer", || {
            Ok(d.create_buffer(&wgpu::BufferDescriptor {
                label: Some("reference occlusion"),
                size: texels * 4,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }))
        })?;
        let sampler = super::build::density_sampler(ctx);
        let bg = bind::group(
            ctx,
            "reference occlusion",
            &layout,
            &[
                config_buf.as_entire_binding(),
                view(&self.density_view),
                bind::sampler_resource(&sampler),
                rays_buf.as_entire_binding(),
                out.as_entire_binding(),
            ],
        );
        let mut enc = d.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bg, &[]);
            let [x, y, z] = self.cfg.dims;
            pass.dispatch_workgroups(x.div_ceil(4), y.div_ceil(4), z.div_ceil(4));
        }
        ctx.queue.submit([enc.finish()]);
        let raw = read_buffer(ctx, &out, 0, texels * 4, "reference occlusion")?;
        Ok(bytemuck::pod_collect_to_vec(&raw))
    }
}
