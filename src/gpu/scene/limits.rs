//! What a scene costs and whether an adapter can hold it, decided before anything is
//! allocated. [`SceneConfig::footprint`] adds up the bytes of every texture and buffer a config
//! implies (`build` allocates exactly these; a GPU test compares the two), with checked
//! arithmetic, since dims and capacities come from users. [`SceneConfig::check_adapter`] holds
//! them against an adapter's limits and a [`MemoryBudget`]; [`SceneConfig::check_unknown_adapter`]
//! is what `cascades check` can say with no adapter at hand. Whatever the driver still refuses
//! is caught by [`crate::gpu::GpuContext::guarded`]'s error scopes.

use super::encode::LIGHTING_RANGES;
use super::work::{block_dims, lattice_dims, wetness_dims, Window};
use super::SceneConfig;
use crate::gpu::rock_textures::{MIP_LEVELS, SETS, SIZE};
use crate::gpu::stages::{
    mesher_workgroup_bytes, FrameUniform, WetVolumeUniform, CONFIG_STRIDE, MAX_MESHER_ROWS,
    MAX_RAYS, NOISE_TABLE_BYTES, VOLUME_WORKGROUP,
};
use crate::gpu::GpuError;
use crate::volume::mc::{self, PackedVertex};

/// Bytes of one mesh vertex as the GPU stores it ([`PackedVertex`]).
pub const VERTEX_BYTES: u64 = std::mem::size_of::<PackedVertex>() as u64;

/// The largest 3D texture side adapters offer (Vulkan, D3D12 and Metal drivers report at most
/// 16384): dims beyond it fit no GPU.
pub const MAX_AXIS_ANY_ADAPTER: u32 = 16384;

/// The memory budget of a scene on an adapter whose memory size is unknown: wgpu reports none
/// for GPUs. 8 GiB; [`BUDGET_ENV`] sets another.
pub const DEFAULT_BUDGET_BYTES: u64 = 8 << 30;

/// Environment variable that sets the memory budget of one scene, in MiB (for a GPU with more
/// or less memory than [`DEFAULT_BUDGET_BYTES`]).
pub const BUDGET_ENV: &str = "CASCADES_GPU_MEMORY_MIB";

/// Bytes in a mebibyte, for messages.
const MIB: u64 = 1 << 20;

/// The bytes of GPU memory a scene allocates, by what holds them (the graph's parameter
/// buffer, 16 bytes a slot, and the timestamp queries aside).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Footprint {
    /// The density volume: `r32float`, 4 bytes a texel.
    pub density_bytes: u64,
    /// The lighting volume: `rgba8unorm`, 4 bytes a texel.
    pub lighting_bytes: u64,
    /// The occlusion lattice: `r32float`, about one texel in four.
    pub occlusion_bytes: u64,
    /// The rock-block flags the occlusion rays read: 4 bytes per 4 x 4 x 4 texels.
    pub rock_block_bytes: u64,
    /// The mesh's vertex buffer.
    pub vertex_bytes: u64,
    /// The half-resolution wetness volume, 4 bytes a texel.
    pub wetness_bytes: u64,
    /// What does not grow with the dims: the baked rock textures, the marching-cubes table, the
    /// uniforms and the per-chunk counters, draws and slot ranges.
    pub fixed_bytes: u64,
    /// Vertices one chunk slot of the mesh holds.
    pub slot_capacity: u64,
    /// Chunk slots of the mesh.
    pub slots: u32,
    /// Configs in the volume stages' uniform ring.
    pub ring_slots: u32,
}

impl Footprint {
    /// Everything, in bytes.
    pub fn total_bytes(&self) -> u64 {
        [
            self.density_bytes,
            self.lighting_bytes,
            self.occlusion_bytes,
            self.rock_block_bytes,
            self.vertex_bytes,
            self.wetness_bytes,
            self.fixed_bytes,
        ]
        .iter()
        .fold(0u64, |sum, b| sum.saturating_add(*b))
    }

    /// Vertices the mesh holds in all.
    pub fn vertex_capacity(&self) -> u64 {
        self.slot_capacity * u64::from(self.slots)
    }
}

/// How much GPU memory one scene may take, and where the figure comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MemoryBudget {
    /// Bytes one scene may allocate.
    pub bytes: u64,
    /// Where the figure comes from, for messages ("half of this machine's 23 GiB", ...).
    pub source: String,
}

impl MemoryBudget {
    /// The budget on an adapter: [`BUDGET_ENV`] when set; on a CPU adapter (whose memory is
    /// the machine's) half the machine's memory; else [`DEFAULT_BUDGET_BYTES`], as wgpu
    /// reports no GPU's memory size.
    pub fn for_adapter(info: &wgpu::AdapterInfo) -> Result<Self, GpuError> {
        if let Some(set) = Self::from_env()? {
            return Ok(set);
        }
        if info.device_type == wgpu::DeviceType::Cpu {
            if let Some(total) = system_memory_bytes() {
                return Ok(MemoryBudget {
                    bytes: total / 2,
                    source: format!(
                        "half of this machine's {} MiB, which a CPU adapter shares",
                        total / MIB
                    ),
                });
            }
        }
        Ok(Self::default_cap())
    }

    /// The budget with no adapter known: [`BUDGET_ENV`] when set, else
    /// [`DEFAULT_BUDGET_BYTES`].
    pub fn unknown() -> Result<Self, GpuError> {
        Ok(Self::from_env()?.unwrap_or_else(Self::default_cap))
    }

    fn default_cap() -> Self {
        MemoryBudget {
            bytes: DEFAULT_BUDGET_BYTES,
            source: format!(
                "the default cap of {} MiB (wgpu reports no GPU memory size; set {BUDGET_ENV} for another)",
                DEFAULT_BUDGET_BYTES / MIB
            ),
        }
    }

    fn from_env() -> Result<Option<Self>, GpuError> {
        let Some(raw) = std::env::var_os(BUDGET_ENV) else {
            return Ok(None);
        };
        let text = raw.to_string_lossy();
        let mib = text
            .trim()
            .parse::<u64>()
            .ok()
            .filter(|m| *m > 0)
            .ok_or_else(|| {
                GpuError::Limits(format!(
                    "{BUDGET_ENV}='{text}' is not a whole number of MiB above 0"
                ))
            })?;
        Ok(Some(MemoryBudget {
            bytes: mib.saturating_mul(MIB),
            source: format!("{BUDGET_ENV}={mib}"),
        }))
    }
}

/// The machine's memory from /proc/meminfo (Linux), if it can be read.
fn system_memory_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// Bytes of the baked rock texture sets: every mip level of each set, RGBA8 colour + height
/// and RGBA16F bump (as `RockTextures::memory_bytes` counts them).
fn rock_texture_bytes() -> u64 {
    let texels: u64 = (0..MIP_LEVELS)
        .map(|l| u64::from((SIZE >> l).max(1)).pow(2) * u64::from(SETS))
        .sum();
    texels * (4 + 8)
}

/// Samples in a volume of `dims`, if the count fits 64 bits.
fn samples(dims: [u32; 3]) -> Option<u64> {
    dims.iter()
        .try_fold(1u64, |n, d| n.checked_mul(u64::from(*d)))
}

/// Bytes of a volume of `dims` at `bytes_per_texel`, if they fit 64 bits.
fn volume_bytes(dims: [u32; 3], bytes_per_texel: u64) -> Option<u64> {
    samples(dims)?.checked_mul(bytes_per_texel)
}

/// Bytes of the staging buffer that reads a volume of `dims` back (`bytes_per_texel`, rows
/// padded to wgpu's copy alignment), if they fit 64 bits.
fn readback_bytes(dims: [u32; 3], bytes_per_texel: u64) -> Option<u64> {
    let align = u64::from(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let row = u64::from(dims[0])
        .checked_mul(bytes_per_texel)?
        .div_ceil(align)
        .checked_mul(align)?;
    row.checked_mul(u64::from(dims[1]))?
        .checked_mul(u64::from(dims[2]))
}

/// The largest buffer an adapter lets a shader bind as storage.
fn max_storage_buffer(limits: &wgpu::Limits) -> u64 {
    limits
        .max_buffer_size
        .min(limits.max_storage_buffer_binding_size)
}

fn mib(bytes: u64) -> String {
    format!("{} MiB", bytes.div_ceil(MIB))
}

/// Limits that every adapter stays within: what no GPU offers, no check against them passes.
fn widest_limits() -> wgpu::Limits {
    wgpu::Limits {
        max_texture_dimension_3d: MAX_AXIS_ANY_ADAPTER,
        max_buffer_size: u64::MAX,
        max_storage_buffer_binding_size: u64::MAX,
        max_compute_workgroups_per_dimension: u32::MAX,
        ..wgpu::Limits::default()
    }
}

impl SceneConfig {
    /// The bytes of every texture and buffer a scene of this config allocates on an adapter
    /// with `limits` (which bound the default mesh capacity). Fails on dims below 2, no chunk
    /// rows, a zero vertex capacity and sizes whose bytes overflow 64 bits; whether the
    /// adapter holds the rest is [`Self::check_adapter`]'s call.
    pub fn footprint(&self, limits: &wgpu::Limits) -> Result<Footprint, GpuError> {
        let [x, y, z] = self.dims;
        let dims_text = format!("volume dims {x}x{y}x{z}");
        if self.dims.iter().any(|d| *d < 2) {
            return Err(GpuError::Limits(format!(
                "{dims_text}: each must be at least 2"
            )));
        }
        if self.chunk_rows == 0 {
            return Err(GpuError::Limits(
                "mesh chunks of 0 cell rows: each needs at least 1".into(),
            ));
        }
        let overflow = || {
            GpuError::Limits(format!(
                "{dims_text}: {} samples, whose bytes overflow 64 bits",
                self.dims.iter().map(|d| u128::from(*d)).product::<u128>()
            ))
        };
        let density_bytes = volume_bytes(self.dims, 4).ok_or_else(overflow)?;
        let occlusion_bytes = volume_bytes(lattice_dims(self.dims), 4).ok_or_else(overflow)?;
        let wetness_bytes = volume_bytes(wetness_dims(self.dims), 4).ok_or_else(overflow)?;
        let rock_block_bytes = volume_bytes(block_dims(self.dims), 4).ok_or_else(overflow)?;
        let slots = Window::centred(y, self.chunk_rows).slots;
        let min_capacity = 3 * u64::from(slots);
        let capacity = match self.vertex_capacity {
            Some(n) if n < min_capacity => {
                return Err(GpuError::Limits(format!(
                    "vertex capacity {n}: the mesh of {dims_text} has {slots} chunks, each needs room for a triangle (at least {min_capacity} vertices in all)"
                )))
            }
            Some(n) => n,
            // The default shrinks to what the adapter binds; an explicit capacity is honoured
            // or refused.
            None => self
                .default_capacity()
                .min(max_storage_buffer(limits) / VERTEX_BYTES)
                .max(min_capacity),
        };
        let slot_capacity = capacity / u64::from(slots);
        let vertex_bytes = (slot_capacity * u64::from(slots))
            .checked_mul(VERTEX_BYTES)
            .ok_or_else(|| {
                GpuError::Limits(format!(
                    "vertex capacity {capacity}: {capacity} vertices of {VERTEX_BYTES} bytes overflow 64 bits; this adapter holds at most {} vertices ({} per buffer)",
                    max_storage_buffer(limits) / VERTEX_BYTES,
                    mib(max_storage_buffer(limits))
                ))
            })?;
        // Density, the lighting ranges, one per chunk.
        let ring_slots = 1 + LIGHTING_RANGES as u32 + slots;
        let fixed_bytes = rock_texture_bytes()
            + mc::gpu_table().len() as u64 * 4
            + NOISE_TABLE_BYTES
            + CONFIG_STRIDE * u64::from(ring_slots)
            + MAX_RAYS as u64 * 16
            + u64::from(slots) * (4 + 16 + 8)
            + std::mem::size_of::<FrameUniform>() as u64
            + std::mem::size_of::<WetVolumeUniform>() as u64;
        Ok(Footprint {
            density_bytes,
            lighting_bytes: density_bytes,
            occlusion_bytes,
            rock_block_bytes,
            vertex_bytes,
            wetness_bytes,
            fixed_bytes,
            slot_capacity,
            slots,
            ring_slots,
        })
    }

    /// The bytes a scene of this config takes on `ctx`'s device: its footprint plus, where the
    /// device needs them, the volume stages' staging buffers.
    pub fn device_bytes(&self, ctx: &crate::gpu::GpuContext) -> Result<u64, GpuError> {
        let staging = crate::gpu::volume_staging::staging_bytes(
            ctx,
            self.dims,
            lattice_dims(self.dims),
            block_dims(self.dims),
        );
        Ok(self
            .footprint(&ctx.device.limits())?
            .total_bytes()
            .saturating_add(staging))
    }

    /// Whether an adapter with `limits` and `budget` holds a scene of this config: every
    /// texture side, dispatch, buffer and the memory in all. Returns the footprint it will
    /// allocate. The messages name the value, the limit and `whose` limits they are.
    pub fn check_adapter(
        &self,
        limits: &wgpu::Limits,
        budget: &MemoryBudget,
    ) -> Result<Footprint, GpuError> {
        self.check_against(limits, budget, "this adapter")
    }

    /// What can be said of this config with no adapter at hand (`cascades check`): `Err` when
    /// it fits no adapter at all (a side beyond [`MAX_AXIS_ANY_ADAPTER`], sizes whose bytes
    /// overflow), `Ok(Some(warning))` when it exceeds wgpu's default limits (which every
    /// adapter offers) or the default memory budget but might fit a bigger GPU, `Ok(None)`
    /// when it fits those.
    pub fn check_unknown_adapter(&self) -> Result<Option<String>, GpuError> {
        let [x, y, z] = self.dims;
        if self.dims.iter().any(|d| *d > MAX_AXIS_ANY_ADAPTER) {
            return Err(GpuError::Limits(format!(
                "volume dims {x}x{y}x{z}: no adapter offers more than {MAX_AXIS_ANY_ADAPTER} samples per axis"
            )));
        }
        self.footprint(&widest_limits())?;
        let budget = MemoryBudget::unknown()?;
        match self.check_against(&wgpu::Limits::default(), &budget, "wgpu's default limits") {
            Ok(_) => Ok(None),
            Err(e) => Ok(Some(format!(
                "{e} (`check` does not know the adapter's own limits: these are wgpu's defaults, which every adapter offers; `render`, `mesh` and `volume` check against the adapter's)"
            ))),
        }
    }

    fn check_against(
        &self,
        limits: &wgpu::Limits,
        budget: &MemoryBudget,
        whose: &str,
    ) -> Result<Footprint, GpuError> {
        let [x, y, z] = self.dims;
        let dims_text = format!("volume dims {x}x{y}x{z}");
        if self.dims.iter().any(|d| *d < 2) {
            return Err(GpuError::Limits(format!(
                "{dims_text}: each must be at least 2"
            )));
        }
        let max3 = limits.max_texture_dimension_3d;
        if self.dims.iter().any(|d| *d > max3) {
            return Err(GpuError::Limits(format!(
                "{dims_text} exceed the 3D texture limit of {whose}: {max3} per axis"
            )));
        }
        let plane_cells = u64::from(x - 1) * u64::from(z - 1);
        let groups = plane_cells.div_ceil(64);
        let max_groups = limits.max_compute_workgroups_per_dimension;
        if groups > u64::from(max_groups) {
            return Err(GpuError::Limits(format!(
                "{dims_text}: an X-Z slice of {plane_cells} cells needs {groups} workgroups, more than the {max_groups} per dispatch of {whose}"
            )));
        }
        let [wx, wy, wz] = VOLUME_WORKGROUP;
        let threads = wx * wy * wz;
        if threads > limits.max_compute_invocations_per_workgroup
            || wx > limits.max_compute_workgroup_size_x
            || wy > limits.max_compute_workgroup_size_y
            || wz > limits.max_compute_workgroup_size_z
        {
            return Err(GpuError::Limits(format!(
                "the volume stages run workgroups of {wx} x {wy} x {wz} threads ({threads}); {whose} runs at most {} threads a workgroup, {} x {} x {}",
                limits.max_compute_invocations_per_workgroup,
                limits.max_compute_workgroup_size_x,
                limits.max_compute_workgroup_size_y,
                limits.max_compute_workgroup_size_z
            )));
        }
        if self.rays as usize > MAX_RAYS || self.rays == 0 || self.samples == 0 {
            return Err(GpuError::Limits(format!(
                "occlusion needs 1..={MAX_RAYS} rays and at least one sample (got {} rays, {} samples)",
                self.rays, self.samples
            )));
        }
        let lanes = self.tuning.map(|t| t.ray_lanes);
        if let Some(lanes) = lanes.filter(|l| !(1..=256).contains(l)) {
            return Err(GpuError::Limits(format!(
                "occlusion rays are marched by 1..=256 threads a texel (got {lanes})"
            )));
        }
        let rows = self.tuning.map(|t| t.mesher_rows);
        if let Some(rows) = rows.filter(|r| !(1..=MAX_MESHER_ROWS).contains(r)) {
            return Err(GpuError::Limits(format!(
                "a mesher thread takes 1..={MAX_MESHER_ROWS} cell rows (got {rows})"
            )));
        }
        let shared = limits.max_compute_workgroup_storage_size;
        if let Some(rows) = rows.filter(|r| mesher_workgroup_bytes(*r) > shared) {
            return Err(GpuError::Limits(format!(
                "{rows} cell rows a mesher thread need {} bytes of workgroup memory; {whose} allows {shared}",
                mesher_workgroup_bytes(rows)
            )));
        }
        let fp = self.footprint(limits)?;
        let max_buf = max_storage_buffer(limits);
        if fp.vertex_bytes > max_buf {
            return Err(GpuError::Limits(format!(
                "the mesh buffer for {dims_text} and {} vertices needs {}; {whose} allows {} per buffer, {} vertices (use smaller dims or a smaller vertex capacity)",
                fp.vertex_capacity(),
                mib(fp.vertex_bytes),
                mib(max_buf),
                max_buf / VERTEX_BYTES
            )));
        }
        if u32::try_from(fp.slot_capacity).is_err() {
            return Err(GpuError::Limits(format!(
                "vertex capacity {}: {} vertices per mesh chunk exceed the mesher's 32-bit counters (at most {} per chunk)",
                fp.vertex_capacity(),
                fp.slot_capacity,
                u32::MAX
            )));
        }
        let total = fp.total_bytes();
        if total > budget.bytes {
            return Err(GpuError::Limits(format!(
                "{dims_text} need {} of GPU memory (density {}, lighting {}, occlusion {}, mesh {}, wetness {}, the rest {}); the budget is {} ({}); {whose} allows {} per buffer and {max3} per 3D texture side",
                mib(total),
                mib(fp.density_bytes),
                mib(fp.lighting_bytes),
                mib(fp.occlusion_bytes + fp.rock_block_bytes),
                mib(fp.vertex_bytes),
                mib(fp.wetness_bytes),
                mib(fp.fixed_bytes),
                mib(budget.bytes),
                budget.source,
                mib(limits.max_buffer_size)
            )));
        }
        if fp.wetness_bytes > max_buf {
            return Err(GpuError::Limits(format!(
                "{dims_text}: the wetness volume needs {}; {whose} allows {} per storage buffer",
                mib(fp.wetness_bytes),
                mib(max_buf)
            )));
        }
        // The density is read back whole (the volume export, waterfalls and picking): one
        // staging buffer.
        let readback = readback_bytes(self.dims, 4).unwrap_or(u64::MAX);
        if readback > limits.max_buffer_size {
            return Err(GpuError::Limits(format!(
                "{dims_text}: reading the density volume back needs a buffer of {}; {whose} allows {} per buffer",
                mib(readback),
                mib(limits.max_buffer_size)
            )));
        }
        Ok(fp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::StageTuning;

    fn budget(bytes: u64) -> MemoryBudget {
        MemoryBudget {
            bytes,
            source: "a test".into(),
        }
    }

    #[test]
    fn the_seed_volume_fits_the_default_limits() {
        let cfg = SceneConfig::new([96, 256, 96]);
        let fp = cfg
            .check_adapter(&wgpu::Limits::default(), &budget(DEFAULT_BUDGET_BYTES))
            .unwrap();
        assert_eq!(fp.density_bytes, 96 * 256 * 96 * 4);
        assert_eq!(fp.occlusion_bytes, 49 * 256 * 49 * 4);
        assert_eq!(fp.wetness_bytes, 48 * 128 * 48 * 4);
        assert!(
            fp.vertex_bytes <= 128 << 20,
            "shrunk to the storage binding"
        );
        assert_eq!(cfg.check_unknown_adapter().unwrap(), None);
    }

    #[test]
    fn huge_capacities_are_refused_with_their_size_not_wrapped() {
        let limits = wgpu::Limits::default();
        for n in [1_152_921_504_606_846_976u64, u64::MAX] {
            let cfg = SceneConfig {
                vertex_capacity: Some(n),
                ..SceneConfig::new([16, 16, 16])
            };
            let e = cfg
                .check_adapter(&limits, &budget(u64::MAX))
                .unwrap_err()
                .to_string();
            assert!(e.contains(&format!("vertex capacity {n}")), "{e}");
            assert!(e.contains("overflow 64 bits"), "{e}");
        }
        let cfg = SceneConfig {
            vertex_capacity: Some(1 << 40),
            ..SceneConfig::new([16, 16, 16])
        };
        let e = cfg.check_adapter(&limits, &budget(u64::MAX)).unwrap_err();
        assert!(e.to_string().contains("16777216 MiB"), "{e}");
    }

    #[test]
    fn too_small_capacities_are_refused() {
        for n in [0, 5] {
            let cfg = SceneConfig {
                vertex_capacity: Some(n),
                ..SceneConfig::new([16, 16, 16])
            };
            let e = cfg.footprint(&wgpu::Limits::default()).unwrap_err();
            assert!(
                e.to_string().contains(&format!("vertex capacity {n}:")),
                "{e}"
            );
        }
    }

    #[test]
    fn the_budget_is_checked_with_the_figures() {
        let cfg = SceneConfig::new([2048, 2048, 2048]);
        let wide = wgpu::Limits {
            max_buffer_size: u64::MAX,
            max_storage_buffer_binding_size: u64::MAX,
            ..widest_limits()
        };
        let e = cfg
            .check_adapter(&wide, &budget(8 << 30))
            .unwrap_err()
            .to_string();
        assert!(e.contains("volume dims 2048x2048x2048 need"), "{e}");
        assert!(e.contains("density 32768 MiB"), "{e}");
        assert!(e.contains("the budget is 8192 MiB (a test)"), "{e}");
    }

    #[test]
    fn check_without_an_adapter_tells_never_from_maybe() {
        for dims in [[100_000, 100_000, 100_000], [4_294_967_295, 2, 2]] {
            let e = SceneConfig::new(dims).check_unknown_adapter().unwrap_err();
            assert!(e.to_string().contains("16384 samples per axis"), "{e}");
        }
        let w = SceneConfig::new([4096, 64, 64])
            .check_unknown_adapter()
            .unwrap()
            .expect("a warning");
        assert!(w.contains("wgpu's default limits: 2048 per axis"), "{w}");
        assert!(w.contains("does not know the adapter's own limits"), "{w}");
    }

    #[test]
    fn mesher_rows_beyond_the_workgroup_memory_are_refused() {
        let tuned = |mesher_rows| SceneConfig {
            tuning: Some(StageTuning {
                mesher_rows,
                ..StageTuning::for_adapter(true, true, 1.0)
            }),
            ..SceneConfig::new([33, 33, 33])
        };
        // 16 rows need 16,400 bytes, 8 need 8,208; every adapter allows 16,384.
        let e = tuned(16)
            .check_adapter(&wgpu::Limits::default(), &budget(8 << 30))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("16400 bytes of workgroup memory") && e.contains("16384"),
            "{e}"
        );
        assert!(tuned(8)
            .check_adapter(&wgpu::Limits::default(), &budget(8 << 30))
            .is_ok());
        let roomy = wgpu::Limits {
            max_compute_workgroup_storage_size: 32_768,
            ..wgpu::Limits::default()
        };
        assert!(tuned(16).check_adapter(&roomy, &budget(8 << 30)).is_ok());
    }

    #[test]
    fn an_adapter_with_smaller_workgroups_is_refused_by_name() {
        let small = wgpu::Limits {
            max_compute_invocations_per_workgroup: 128,
            ..wgpu::Limits::default()
        };
        let config = SceneConfig::new([33, 33, 33]);
        let e = config.check_adapter(&small, &budget(8 << 30)).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("8 x 4 x 8 threads (256)") && text.contains("at most 128 threads"),
            "{text}"
        );
        assert!(config
            .check_adapter(&wgpu::Limits::default(), &budget(8 << 30))
            .is_ok());
    }

    #[test]
    fn absurd_dims_never_overflow() {
        let cfg = SceneConfig::new([u32::MAX; 3]);
        assert!(cfg.footprint(&widest_limits()).is_err());
        assert!(cfg.check_unknown_adapter().is_err());
        assert!(cfg
            .check_adapter(&widest_limits(), &budget(u64::MAX))
            .is_err());
        let _ = cfg.bounds();
    }

    #[test]
    fn readback_rows_are_padded() {
        assert_eq!(readback_bytes([3, 2, 2], 4), Some(256 * 4));
        assert_eq!(readback_bytes([u32::MAX, u32::MAX, u32::MAX], 4), None);
    }
}
