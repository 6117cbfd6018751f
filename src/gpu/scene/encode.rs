//! Recording [`Work`] for the GPU: the config ring of the volume stages, the density, lighting
//! and mesher passes, the wetness rows a scroll clears, and the timestamps around each stage.

use super::work::{
    block_dims, lattice_count, lattice_dims, mesher_blocks, wetness_runs, Work, COARSE_STRIDE,
};
use super::{Scene, StageTimes};
use crate::gpu::stages::{
    volume_workgroups, VolumeConfig, CONFIG_STRIDE, NOISE_TABLE_BYTES, SURFACE_INTERPOLATED,
    SURFACE_IN_LIGHTING, SURFACE_WITH_LATTICE, VOLUME_WORKGROUP,
};
use crate::gpu::GpuContext;
use std::ops::Range;

/// Most lighting ranges one submission re-lights.
pub(super) const LIGHTING_RANGES: usize = 2;

/// Timestamp pairs of the stages.
const DENSITY: u32 = 0;
/// See [`DENSITY`].
const LIGHTING: u32 = 1;
/// See [`DENSITY`].
const MESHER: u32 = 2;

impl Scene {
    pub(super) fn base_config(&self) -> VolumeConfig {
        VolumeConfig {
            dims: self.cfg.dims,
            window_first: self.window.first,
            voxel_size: self.voxel_size,
            ray_length: self.ray_length(),
            samples: self.cfg.samples,
            rays: self.cfg.rays,
            vertex_capacity: self.most_slot_capacity(),
            chunk_rows: self.cfg.chunk_rows,
            slots: self.window.slots,
            rows_per_thread: self.window.rows_per_thread(self.fixed.tuning.mesher_rows),
            march_surface: match (
                self.cfg.march_surface,
                self.fixed.tuning.surface_with_lattice,
            ) {
                (false, _) => SURFACE_INTERPOLATED,
                (true, false) => SURFACE_IN_LIGHTING,
                (true, true) => SURFACE_WITH_LATTICE,
            },
            ray_lanes: self.ray_lanes,
            ..Default::default()
        }
    }

    /// The most vertices a mesh slot holds.
    fn most_slot_capacity(&self) -> u32 {
        self.slot_ranges.iter().map(|r| r[1]).max().unwrap_or(0)
    }

    /// Writes the config of every dispatch of `work` into the ring: density at 0, the lighting
    /// ranges from 1, one per run of chunks after them. Returns the runs.
    fn write_configs(&self, ctx: &GpuContext, work: &Work) -> Vec<Range<i32>> {
        let base = self.base_config();
        let span = |first: i32, end: i32| VolumeConfig {
            first,
            count: (end - first) as u32,
            ..base
        };
        let mut configs = vec![VolumeConfig::default(); self.ring_slots as usize];
        if let Some(r) = &work.density {
            configs[0] = span(r.start, r.end);
        }
        for (i, r) in work.lighting.iter().enumerate().take(LIGHTING_RANGES) {
            configs[1 + i] = span(r.start, r.end);
        }
        // One mesher dispatch per run of consecutive chunks (a rebuild is one run).
        let runs = self.window.chunk_runs(&work.chunks);
        for (i, rows) in runs.iter().enumerate() {
            configs[1 + LIGHTING_RANGES + i] = span(rows.start, rows.end);
        }
        let mut bytes = vec![0u8; (CONFIG_STRIDE * u64::from(self.ring_slots)) as usize];
        for (i, c) in configs.iter().enumerate() {
            let at = i * CONFIG_STRIDE as usize;
            bytes[at..at + std::mem::size_of::<VolumeConfig>()]
                .copy_from_slice(bytemuck::bytes_of(c));
        }
        ctx.queue.write_buffer(&self.config_ring, 0, &bytes);
        runs
    }

    /// Encodes `work` into `enc`, with timestamps around each stage if `timed`. Returns
    /// whether the mesher's pass ran: where the mesher and its vertices' occlusion all went in
    /// the lighting stage's pass, there is none (its time is the lighting stage's).
    fn encode(
        &self,
        ctx: &GpuContext,
        enc: &mut wgpu::CommandEncoder,
        work: &Work,
        timed: bool,
    ) -> bool {
        let runs = self.write_configs(ctx, work);
        let [dx, _, dz] = self.cfg.dims;
        let ts = self.timestamps.as_ref().filter(|_| timed);
        // Flags no ray reads are not worth a pass (a scene's march never changes).
        let rock_blocks = self.fixed.tuning.march.reads_rock_blocks();

        // A sibling's wetness is the other scene's (see `Scene::sibling`).
        if let Some(r) = work.dry.as_ref().filter(|_| self.owns_wetness) {
            self.clear_wetness(enc, r);
        }
        // The counters and draws' vertex counts of the chunks' slots, first, so that the wait
        // for these clears is the mesher's wait for the stages before.
        for chunk in &work.chunks {
            let slot = u64::from(self.window.slot_of(*chunk));
            enc.clear_buffer(&self.counters_buf, slot * 4, Some(4));
            enc.clear_buffer(&self.draw_args_buf, slot * 16, Some(4));
        }
        // Where the mesher runs beside the occlusion march: in the lighting pass when there is
        // one, then its occlusion pass after the lighting stage.
        let occlusion_later = self.fixed.mesher_occlusion.as_ref();
        let mesh_beside = occlusion_later.is_some() && !work.lighting.is_empty();
        // Where the occlusion stage lights every texel beside rock, the first run's occlusion
        // pass goes in the first lighting range's fill dispatch (the others on their own).
        let fill_and_mesh = self
            .fixed
            .fill_and_mesh_occlusion
            .as_ref()
            .zip(self.occlusion_fill_bg.as_ref())
            .filter(|_| mesh_beside && self.cfg.march_surface && !runs.is_empty());
        let chunk_rows = self.window.chunk_rows as i32;
        // Per run: how many chunks it covers.
        let run_chunks = |rows: &Range<i32>| {
            ((rows.end - 1).div_euclid(chunk_rows) - rows.start.div_euclid(chunk_rows) + 1) as u32
        };
        let most = self.most_slot_capacity();
        if let Some(r) = &work.density {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("density"),
                timestamp_writes: ts.map(|t| t.pass(DENSITY)),
            });
            let seed = self.params_seed.get();
            if self.graph.noise_table && (seed.is_none() || seed != self.table_seed.get()) {
                // Its values under the seed the params hold now.
                self.table_seed.set(seed);
                pass.set_pipeline(self.fixed.noise_table(self.graph.params));
                pass.set_bind_group(0, &self.noise_table_bg, &[]);
                pass.set_bind_group(1, &self.params.stages_bg, &[]);
                pass.dispatch_workgroups((NOISE_TABLE_BYTES / 4).div_ceil(64) as u32, 1, 1);
            }
            pass.set_pipeline(&self.graph.density);
            pass.set_bind_group(0, &self.density_bg, &[ring_offset(0)]);
            pass.set_bind_group(1, &self.params.stages_bg, &[]);
            let [x, y, z] = volume_workgroups([dx, (r.end - r.start) as u32, dz]);
            pass.dispatch_workgroups(x, y, z);
            if self.staging.is_none() && rock_blocks {
                self.dispatch_rock_blocks(&mut pass);
            }
        }
        if let (Some(s), Some(_)) = (&self.staging, &work.density) {
            // The density reaches its texture only now: the flags come after the copy.
            s.density.copy_to(enc, &self.density_tex);
            if rock_blocks {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("rock blocks"),
                    timestamp_writes: None,
                });
                self.dispatch_rock_blocks(&mut pass);
                drop(pass);
                s.rock_blocks.copy_to(enc, &self.rock_blocks_tex);
            }
        }
        if !work.lighting.is_empty() {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("lighting"),
                timestamp_writes: ts.map(|t| t.pass(LIGHTING)),
            });
            let window = self.window.range();
            let [lx, _, lz] = lattice_dims(self.cfg.dims);
            let lattice_groups = |r: &Range<i32>, margin: i32| {
                let lo = (r.start - margin).max(window.start);
                let hi = (r.end + margin - 1).min(window.end - 1);
                volume_workgroups([lx, lattice_count(lo, hi), lz])
            };
            // The march over the lattice slices, fine and coarse, that the slices of `r`
            // interpolate (`MARCH_MARGIN` in occlusion.wgsl), its workgroups in a row and
            // then, marched there, those of the texels beside rock of `r` itself.
            pass.set_pipeline(&self.fixed.occlusion);
            for (i, r) in work.lighting.iter().enumerate().take(LIGHTING_RANGES) {
                let mut groups = count(lattice_groups(r, COARSE_STRIDE));
                if self.fixed.tuning.surface_with_lattice && self.cfg.march_surface {
                    groups += count(volume_workgroups([dx, (r.end - r.start) as u32, dz]));
                }
                let [x, y] = in_rows(groups);
                pass.set_bind_group(0, &self.occlusion_bg, &[ring_offset(1 + i)]);
                pass.dispatch_workgroups(x, y, 1);
            }
            // It shares no resource with the march (it reads only the density), so nothing
            // waits between them.
            if mesh_beside {
                self.dispatch_mesher(&mut pass, &runs);
            }
            // The fill of the fine lattice slices they read (`FILL_MARGIN`), unless the
            // lighting pass fills them in as it reads them.
            if !self.fixed.tuning.fill_in_lighting {
                pass.set_pipeline(&self.fixed.occlusion_fill);
                for (i, r) in work.lighting.iter().enumerate().take(LIGHTING_RANGES) {
                    let [x, y, z] = lattice_groups(r, 1);
                    match fill_and_mesh.filter(|_| i == 0) {
                        Some((pipeline, fill_bg)) => {
                            // The fill's workgroups in a row, then 256 vertices of the first
                            // run's chunks each (`fill_and_mesh_occlusion`).
                            let threads = VOLUME_WORKGROUP.iter().product::<u32>();
                            let groups = x * y * z + run_chunks(&runs[0]) * most.div_ceil(threads);
                            let [gx, gy] = in_rows(groups);
                            pass.set_pipeline(pipeline);
                            pass.set_bind_group(0, fill_bg, &[ring_offset(1 + i)]);
                            pass.set_bind_group(
                                1,
                                &self.mesher_bg,
                                &[ring_offset(1 + LIGHTING_RANGES)],
                            );
                            pass.set_bind_group(2, &self.mesher_lighting_bg, &[]);
                            pass.dispatch_workgroups(gx, gy, 1);
                            pass.set_pipeline(&self.fixed.occlusion_fill);
                        }
                        None => {
                            pass.set_bind_group(0, &self.occlusion_bg, &[ring_offset(1 + i)]);
                            pass.dispatch_workgroups(x, y, z);
                        }
                    }
                }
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
            let (lighting, texels_x) = self.fixed.lighting(self.cfg.march_surface);
            pass.set_pipeline(lighting);
            for (i, r) in work.lighting.iter().enumerate().take(LIGHTING_RANGES) {
                pass.set_bind_group(0, &self.lighting_bg, &[ring_offset(1 + i)]);
                let threads_x = dx.div_ceil(texels_x);
                let [x, y, z] = volume_workgroups([threads_x, (r.end - r.start) as u32, dz]);
                pass.dispatch_workgroups(x, y, z);
            }
            drop(pass);
            if let Some(s) = &self.staging {
                s.lighting.copy_to(enc, &self.lighting_tex);
            }
        }
        // Each run's chunks' vertices take their occlusion in the mesher's pass, but the first
        // run's where the fill's dispatch gave it.
        let done = usize::from(fill_and_mesh.is_some());
        let mesher_pass = !mesh_beside || (occlusion_later.is_some() && runs.len() > done);
        if mesher_pass {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("mesher"),
                timestamp_writes: ts.map(|t| t.pass(MESHER)),
            });
            if !mesh_beside {
                self.dispatch_mesher(&mut pass, &runs);
            }
            if let Some(occlusion) = occlusion_later {
                // Each run's chunks' slots in blocks of 64 vertices.
                pass.set_pipeline(occlusion);
                pass.set_bind_group(1, &self.mesher_lighting_bg, &[]);
                for (i, rows) in runs.iter().enumerate().skip(done) {
                    let [x, y] = in_rows(run_chunks(rows) * most.div_ceil(64));
                    pass.set_bind_group(
                        0,
                        &self.mesher_bg,
                        &[ring_offset(1 + LIGHTING_RANGES + i)],
                    );
                    pass.dispatch_workgroups(x, y, 1);
                }
            }
        }
        if let Some(t) = ts {
            if mesher_pass {
                t.resolve(enc, MESHER..MESHER + 1);
            }
            if work.density.is_some() {
                t.resolve(enc, DENSITY..DENSITY + 1);
            }
            if !work.lighting.is_empty() {
                t.resolve(enc, LIGHTING..LIGHTING + 1);
            }
        }
        mesher_pass
    }

    /// The mesher's dispatches over the cell rows of `runs` (the configs at their ring slots),
    /// with the lighting volume bound (group 1) where it reads it, having no occlusion pass
    /// after it (shaders/mesher.wgsl).
    fn dispatch_mesher(&self, pass: &mut wgpu::ComputePass, runs: &[Range<i32>]) {
        let [dx, _, dz] = self.cfg.dims;
        pass.set_pipeline(&self.fixed.mesher);
        if self.fixed.mesher_occlusion.is_none() {
            pass.set_bind_group(1, &self.mesher_lighting_bg, &[]);
        }
        let plane = ((dx - 1) * (dz - 1)).div_ceil(64);
        let k = self.window.rows_per_thread(self.fixed.tuning.mesher_rows);
        for (i, rows) in runs.iter().enumerate() {
            pass.set_bind_group(0, &self.mesher_bg, &[ring_offset(1 + LIGHTING_RANGES + i)]);
            pass.dispatch_workgroups(plane, mesher_blocks(rows, k), 1);
        }
    }

    /// The rock-block flags that see the slices the density stage just computed (the config at
    /// ring slot 0), which the occlusion rays read where the march looks them up
    /// ([`crate::gpu::OcclusionMarch::reads_rock_blocks`]): part of the density stage. Every
    /// block is dispatched; those clear of the slices return at once.
    fn dispatch_rock_blocks(&self, pass: &mut wgpu::ComputePass) {
        let [bx, by, bz] = block_dims(self.cfg.dims);
        pass.set_pipeline(&self.fixed.rock_blocks);
        pass.set_bind_group(0, &self.rock_blocks_bg, &[0]);
        pass.dispatch_workgroups(bx.div_ceil(4), by.div_ceil(4), bz.div_ceil(4));
    }

    /// Clears the wetness rows of world slices `slices` (see [`wetness_runs`]).
    fn clear_wetness(&self, enc: &mut wgpu::CommandEncoder, slices: &Range<i32>) {
        let [wx, wy, wz] = self.wet_dims.map(u64::from);
        let runs = wetness_runs(slices, self.wet_dims[1]);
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
        let mesher = self.encode(ctx, &mut enc, work, timed);
        ctx.queue.submit([enc.finish()]);
        let t = self.timestamps.as_ref().filter(|_| timed)?;
        let ticks = t.read(ctx, "timestamps")?;
        let ms = |pair: u32, ran: bool| ran.then(|| ticks.pair_ms(pair)).flatten().unwrap_or(0.0);
        let ran = [work.density.is_some(), !work.lighting.is_empty(), mesher];
        let first = (DENSITY..=MESHER)
            .find(|&p| ran[p as usize])
            .unwrap_or(MESHER);
        let last = (DENSITY..=MESHER)
            .rfind(|&p| ran[p as usize])
            .unwrap_or(MESHER);
        Some(StageTimes {
            density_ms: ms(DENSITY, ran[0]),
            lighting_ms: ms(LIGHTING, ran[1]),
            mesh_ms: ms(MESHER, ran[2]),
            total_ms: ticks.span_ms(2 * first, 2 * last + 1).unwrap_or(0.0),
        })
    }

    /// Whether GPU timestamps are available.
    pub fn has_timestamps(&self) -> bool {
        self.timestamps.is_some()
    }
}

/// The dynamic offset of config ring slot `i`.
fn ring_offset(i: usize) -> u32 {
    (i as u64 * CONFIG_STRIDE) as u32
}

/// Workgroups of a grid.
fn count(groups: [u32; 3]) -> u32 {
    groups.iter().product()
}

/// `groups` workgroups as a dispatch of rows (X, Y) within the per-dimension limit every
/// adapter allows, the rows as even as can be: the last may reach past `groups` by less than a
/// workgroup a row (the shader leaves those out; rows 65,535 wide left 60k workgroups of
/// 131k idle at 512^3, about 1% of the lighting stage on an H100 and an H200).
fn in_rows(groups: u32) -> [u32; 2] {
    const MOST: u32 = 65_535;
    let rows = groups.div_ceil(MOST).max(1);
    [groups.div_ceil(rows), rows]
}

#[cfg(test)]
mod tests {
    use super::in_rows;

    #[test]
    fn rows_cover_the_workgroups_within_the_limit_and_waste_little() {
        for groups in [
            0,
            1,
            7,
            65_535,
            65_536,
            70_785,
            131_071,
            600_000,
            u32::MAX / 2,
        ] {
            let [x, y] = in_rows(groups);
            assert!(x <= 65_535 && y <= 65_535, "{groups}: {x} x {y}");
            let total = u64::from(x) * u64::from(y);
            assert!(total >= u64::from(groups), "{groups}: {x} x {y} too few");
            assert!(
                total - u64::from(groups) < u64::from(y),
                "{groups}: {x} x {y} too many"
            );
        }
    }
}
