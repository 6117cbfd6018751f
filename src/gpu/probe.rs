//! The probe stage (shaders/probe.wgsl): a graph's probed nodes evaluated on a small grid of
//! points (the editor's node thumbnails). A [`ProbeJob`] builds the pipeline and its buffers on
//! any thread (naga and the driver's compiler take seconds on a software adapter); the
//! [`NodeProbe`] it makes runs the grid a band of rows at a time ([`NodeProbe::run_rows`]) and
//! reads the values back without waiting: [`NodeProbe::start_read`] maps a staging buffer,
//! [`NodeProbe::try_read`] polls the device and hands the values over once the map is done.
//! Param edits only rewrite the parameter buffer ([`NodeProbe::write_params`]).

use super::{bind, GpuContext, GpuError, SceneConfig};
use crate::compile::{shaders::ShaderLibrary, CompiledGraph, Probe};
use std::sync::mpsc;
use std::time::Instant;

/// Points along each side of the probe grid.
pub const PROBE_GRID: u32 = 48;

/// Mirror of `ProbeGrid` in shaders/probe.wgsl (keep in sync).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
struct ProbeGrid {
    origin: [f32; 4],
    across: [f32; 4],
    up: [f32; 4],
    size: [u32; 4],
    /// `.x`: [`NORMAL_TAPS`].
    normal_taps: [u32; 4],
}

/// The taps of the material side's surface normal, which the shader only learns at run time,
/// from the grid's storage buffer (see [`crate::compile::probe`]).
const NORMAL_TAPS: u32 = 6;

/// Threads per workgroup of shaders/probe.wgsl.
const WORKGROUP: u32 = 64;

/// Where the grid lies: the square through the middle of the volume box of `config` (a fresh
/// scene's window) at constant Z, its sides the box's width along X, centred on the box's
/// centre. Returns (origin, step across, step up), row 0 at the bottom.
pub fn grid_plane(config: &SceneConfig) -> ([f32; 3], [f32; 3], [f32; 3]) {
    let (lo, hi) = config.bounds();
    let centre = (lo + hi) * 0.5;
    let side = hi.x - lo.x;
    let step = side / (PROBE_GRID - 1) as f32;
    let origin = [lo.x, centre.y - side * 0.5, centre.z];
    (origin, [step, 0.0, 0.0], [0.0, step, 0.0])
}

/// What building a probe pipeline needs, owned, so the build can run on any thread.
pub struct ProbeJob {
    ctx: GpuContext,
    compiled: CompiledGraph,
    lib: ShaderLibrary,
    plane: ([f32; 3], [f32; 3], [f32; 3]),
}

// The point of a job is to cross to another thread and back.
const _: () = {
    const fn send<T: Send>() {}
    send::<ProbeJob>();
    send::<NodeProbe>();
};

impl ProbeJob {
    /// A job for `compiled` (compiled with probes, see [`crate::compile::probe`]) on `ctx`,
    /// its grid on `config`'s [`grid_plane`].
    pub fn new(
        ctx: &GpuContext,
        compiled: CompiledGraph,
        lib: &ShaderLibrary,
        config: &SceneConfig,
    ) -> Self {
        ProbeJob {
            ctx: ctx.clone(),
            compiled,
            lib: lib.clone(),
            plane: grid_plane(config),
        }
    }

    /// Builds the pipeline and buffers (on the calling thread), then runs the stage once with
    /// no rows, waited for: a driver that compiles a shader only at its first dispatch
    /// (llvmpipe) does it here, not in a frame.
    pub fn build(self) -> Result<NodeProbe, GpuError> {
        let t = Instant::now();
        let ctx = &self.ctx;
        let count = self.compiled.probes.len() as u64;
        if count == 0 {
            return Err(GpuError::Pipeline {
                stage: "probe".into(),
                message: "the graph was compiled without probes".into(),
            });
        }
        let binding = ctx.params_binding(self.compiled.layout.slot_count);
        let source = self
            .compiled
            .stage_with(&self.lib, "probe", binding.substitutes())?;
        let compute = wgpu::ShaderStages::COMPUTE;
        let grid_layout = bind::layout(
            ctx,
            "probe grid",
            &[bind::storage(true, compute), bind::storage(false, compute)],
        );
        let (params_slot, params_usage) = bind::params(binding, compute);
        let params_layout = bind::layout(ctx, "probe params", &[params_slot]);
        let pipeline = super::stages::compute_pipeline(
            ctx,
            "probe",
            &source,
            &[Some(&grid_layout), Some(&params_layout)],
            "main",
        )?;
        let points = u64::from(PROBE_GRID * PROBE_GRID);
        let out_bytes = count * points * 16;
        let buffer = |label: &str, size: u64, usage: wgpu::BufferUsages| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            })
        };
        use wgpu::BufferUsages as U;
        let grid = buffer(
            "probe grid",
            std::mem::size_of::<ProbeGrid>() as u64,
            U::STORAGE | U::COPY_DST,
        );
        let out = buffer("probe values", out_bytes, U::STORAGE | U::COPY_SRC);
        let staging = buffer("probe read-back", out_bytes, U::MAP_READ | U::COPY_DST);
        let slots = u64::from(self.compiled.layout.slot_count.max(1));
        let params = buffer("probe params", slots * 16, params_usage | U::COPY_DST);
        let grid_bg = bind::group(
            ctx,
            "probe grid",
            &grid_layout,
            &[grid.as_entire_binding(), out.as_entire_binding()],
        );
        let params_bg = bind::group(
            ctx,
            "probe params",
            &params_layout,
            &[params.as_entire_binding()],
        );
        let (origin, across, up) = self.plane;
        let probe = NodeProbe {
            ctx: self.ctx.clone(),
            pipeline,
            grid,
            grid_bg,
            params,
            params_bg,
            out,
            staging,
            out_bytes,
            slot_count: self.compiled.layout.slot_count,
            plane: ProbeGrid {
                origin: [origin[0], origin[1], origin[2], 0.0],
                across: [across[0], across[1], across[2], 0.0],
                up: [up[0], up[1], up[2], 0.0],
                size: [PROBE_GRID, PROBE_GRID, 0, 0],
                normal_taps: [NORMAL_TAPS, 0, 0, 0],
            },
            reading: None,
            build_ms: 0.0,
            compiled: self.compiled,
        };
        ctx.scoped("probe warm-up", || probe.run_rows(0, 0))?;
        ctx.wait();
        Ok(NodeProbe {
            build_ms: t.elapsed().as_secs_f64() * 1e3,
            ..probe
        })
    }
}

/// A graph's probe stage with its buffers; see the module doc.
pub struct NodeProbe {
    ctx: GpuContext,
    pipeline: wgpu::ComputePipeline,
    grid: wgpu::Buffer,
    grid_bg: wgpu::BindGroup,
    params: wgpu::Buffer,
    params_bg: wgpu::BindGroup,
    out: wgpu::Buffer,
    staging: wgpu::Buffer,
    out_bytes: u64,
    slot_count: u32,
    plane: ProbeGrid,
    /// A read-back under way: where the map's result arrives.
    reading: Option<mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>>,
    /// The compiled graph the stage was built from (its layout fills the parameter buffer).
    compiled: CompiledGraph,
    /// Wall milliseconds the build took.
    pub build_ms: f64,
}

impl NodeProbe {
    /// The compiled graph the stage runs (its probes, its parameter layout).
    pub fn compiled(&self) -> &CompiledGraph {
        &self.compiled
    }

    /// The probes, in the order of the values [`Self::try_read`] returns.
    pub fn probes(&self) -> &[Probe] {
        &self.compiled.probes
    }

    /// The device the stage runs on.
    pub fn ctx(&self) -> &GpuContext {
        &self.ctx
    }

    /// Writes the parameter buffer (contents for [`Self::compiled`]'s layout); a buffer of
    /// another size is refused.
    pub fn write_params(&self, params: &[[f32; 4]]) -> Result<(), GpuError> {
        if params.len() != self.slot_count as usize {
            return Err(GpuError::Pipeline {
                stage: "probe".into(),
                message: format!(
                    "{} parameter slots given, the probe's layout has {}",
                    params.len(),
                    self.slot_count
                ),
            });
        }
        self.ctx
            .queue
            .write_buffer(&self.params, 0, bytemuck::cast_slice(params));
        Ok(())
    }

    /// Submits grid rows `first..first + rows` (clamped to the grid). Does not wait.
    pub fn run_rows(&self, first: u32, rows: u32) {
        let first = first.min(PROBE_GRID);
        let rows = rows.min(PROBE_GRID - first);
        let grid = ProbeGrid {
            size: [PROBE_GRID, PROBE_GRID, first, rows],
            ..self.plane
        };
        self.ctx
            .queue
            .write_buffer(&self.grid, 0, bytemuck::bytes_of(&grid));
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.grid_bg, &[]);
            pass.set_bind_group(1, &self.params_bg, &[]);
            pass.dispatch_workgroups((PROBE_GRID * rows).div_ceil(WORKGROUP).max(1), 1, 1);
        }
        self.ctx.queue.submit([enc.finish()]);
    }

    /// Whether a read-back is under way.
    pub fn reading(&self) -> bool {
        self.reading.is_some()
    }

    /// Starts reading the values back (after the rows submitted so far); does nothing while a
    /// read-back is under way.
    pub fn start_read(&mut self) {
        if self.reading.is_some() {
            return;
        }
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(&self.out, 0, &self.staging, 0, self.out_bytes);
        self.ctx.queue.submit([enc.finish()]);
        let (send, done) = mpsc::channel();
        self.staging
            .slice(..)
            .map_async(wgpu::MapMode::Read, move |r| {
                let _ = send.send(r);
            });
        self.reading = Some(done);
    }

    /// Polls the device without waiting; once the read-back is done, the values: probe `k`'s
    /// grid, row by row from the bottom, at `k * PROBE_GRID²`.
    pub fn try_read(&mut self) -> Option<Result<Vec<[f32; 4]>, GpuError>> {
        let done = self.reading.as_ref()?;
        self.ctx.poll();
        let result = match done.try_recv() {
            Err(mpsc::TryRecvError::Empty) => return None,
            Ok(r) => r.map_err(|e| e.to_string()),
            Err(mpsc::TryRecvError::Disconnected) => Err("the read-back was dropped".into()),
        };
        self.reading = None;
        Some(
            result
                .map(|()| {
                    let values = {
                        let bytes = self.staging.slice(..).get_mapped_range();
                        bytemuck::pod_collect_to_vec::<u8, [f32; 4]>(&bytes)
                    };
                    self.staging.unmap();
                    values
                })
                .map_err(|message| GpuError::Readback {
                    what: "node thumbnails".into(),
                    message,
                }),
        )
    }
}
