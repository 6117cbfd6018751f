//! Storage-buffer stand-ins for the volume stages' 3D storage textures, on adapters whose 3D
//! storage textures show a shader only their first slice: wgpu's GL backend binds them with
//! `glBindImageTexture(layered = false)`, so every store beyond slice z = 0 is dropped. There the
//! density, rock-block, occlusion and lighting stages write a buffer laid out as the texture (rows padded
//! to the 256 bytes a copy needs: `staging_index` in shaders/shared/volume.wgsl), and the
//! buffer is copied into the texture after the pass, so every reader still samples a texture.

use super::GpuContext;

/// Texels per padded row (`STAGING_ROW_TEXELS` in shaders/shared/volume.wgsl): 256 bytes of
/// 4-byte texels, [`wgpu::COPY_BYTES_PER_ROW_ALIGNMENT`].
pub const STAGING_ROW_TEXELS: u32 = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT / 4;

/// The `//#import` substitutes that make the volume stages write buffers.
pub const BUFFER_OUTPUTS: [(&str, &str); 4] = [
    ("shared/density_out", "shared/density_out_buffer"),
    ("shared/rock_blocks_out", "shared/rock_blocks_out_buffer"),
    ("shared/occlusion_out", "shared/occlusion_out_buffer"),
    ("shared/lighting_out", "shared/lighting_out_buffer"),
];

/// Whether the volume stages must write through buffers on this device.
pub fn needed(ctx: &GpuContext) -> bool {
    ctx.info.backend == wgpu::Backend::Gl
}

/// The substitutes for [`crate::compile::CompiledGraph::stage_with`] and
/// [`crate::compile::shaders::ShaderLibrary::resolve`] on this device (none where 3D storage
/// textures work).
pub fn substitutes(ctx: &GpuContext) -> &'static [(&'static str, &'static str)] {
    if needed(ctx) {
        &BUFFER_OUTPUTS
    } else {
        &[]
    }
}

/// Bytes of the staging buffer of a 4-byte-texel volume of `dims` (rows padded).
fn staged_bytes(dims: [u32; 3]) -> u64 {
    let row_bytes = u64::from(dims[0].div_ceil(STAGING_ROW_TEXELS) * STAGING_ROW_TEXELS) * 4;
    row_bytes * u64::from(dims[1]) * u64::from(dims[2])
}

/// Bytes of the staging buffers a scene of `dims` (occlusion lattice `lattice_dims`, rock
/// blocks `block_dims`) takes on this device: 0 where none are needed.
pub fn staging_bytes(
    ctx: &GpuContext,
    dims: [u32; 3],
    lattice_dims: [u32; 3],
    block_dims: [u32; 3],
) -> u64 {
    if needed(ctx) {
        2 * staged_bytes(dims) + staged_bytes(lattice_dims) + staged_bytes(block_dims)
    } else {
        0
    }
}

/// One volume's staging buffer and the texture it is copied into.
pub struct Staged {
    buffer: wgpu::Buffer,
    dims: [u32; 3],
}

impl Staged {
    /// A zeroed buffer for a 4-byte-texel volume of `dims` texels.
    pub fn new(ctx: &GpuContext, label: &str, dims: [u32; 3]) -> Self {
        let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: staged_bytes(dims),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        Staged { buffer, dims }
    }

    /// The binding the stage writes.
    pub fn binding(&self) -> wgpu::BindingResource<'_> {
        self.buffer.as_entire_binding()
    }

    /// Bytes of GPU memory.
    pub fn bytes(&self) -> u64 {
        self.buffer.size()
    }

    /// Copies the whole buffer into `texture` (the buffer holds every texel the stages have
    /// written so far, so untouched rows copy over unchanged).
    pub fn copy_to(&self, enc: &mut wgpu::CommandEncoder, texture: &wgpu::Texture) {
        let [x, y, z] = self.dims;
        enc.copy_buffer_to_texture(
            wgpu::TexelCopyBufferInfo {
                buffer: &self.buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(x.div_ceil(STAGING_ROW_TEXELS) * STAGING_ROW_TEXELS * 4),
                    rows_per_image: Some(y),
                },
            },
            texture.as_image_copy(),
            wgpu::Extent3d {
                width: x,
                height: y,
                depth_or_array_layers: z,
            },
        );
    }
}

/// The staging buffers of the density, rock-block, occlusion-lattice and lighting volumes.
pub struct VolumeStaging {
    /// Of the density volume.
    pub density: Staged,
    /// Of the rock-block flags.
    pub rock_blocks: Staged,
    /// Of the occlusion lattice.
    pub occlusion: Staged,
    /// Of the lighting volume.
    pub lighting: Staged,
}

impl VolumeStaging {
    /// The buffers for volumes of `dims`, a lattice of `lattice_dims` and rock blocks of
    /// `block_dims`, where the device needs them.
    pub fn new(
        ctx: &GpuContext,
        dims: [u32; 3],
        lattice_dims: [u32; 3],
        block_dims: [u32; 3],
    ) -> Option<Self> {
        needed(ctx).then(|| {
            log::debug!("volume stages write staging buffers (3D storage textures bind one slice)");
            VolumeStaging {
                density: Staged::new(ctx, "density staging", dims),
                rock_blocks: Staged::new(ctx, "rock blocks staging", block_dims),
                occlusion: Staged::new(ctx, "occlusion staging", lattice_dims),
                lighting: Staged::new(ctx, "lighting staging", dims),
            }
        })
    }

    /// Bytes of GPU memory of all four.
    pub fn bytes(&self) -> u64 {
        self.density.bytes()
            + self.rock_blocks.bytes()
            + self.occlusion.bytes()
            + self.lighting.bytes()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compile::shaders::ShaderLibrary;

    #[test]
    fn gl_variants_of_the_volume_stages_validate() {
        let lib = ShaderLibrary::embedded();
        let reg = crate::load_registry().unwrap();
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("graphs/cascades.ron");
        let g = crate::graph::load(&path).unwrap();
        let compiled = crate::compile::compile(&g, &reg, &lib).unwrap();
        let mut subs = BUFFER_OUTPUTS.to_vec();
        subs.push(("shared/density_sample", "shared/density_sample_loads"));
        let check = |stage: &str, source: String| {
            assert!(!source.contains("texture_storage_3d"), "{stage}");
            if let Err((_, msg)) = crate::compile::naga_check(&source) {
                panic!("{stage} with buffer outputs: {msg}");
            }
        };
        for stage in ["density", "occlusion", "lighting"] {
            check(stage, compiled.stage_with(&lib, stage, &subs).unwrap());
        }
        let imports: Vec<_> = BUFFER_OUTPUTS
            .iter()
            .map(|&(import, file)| (import, lib.get(file).unwrap()))
            .collect();
        check("rock_blocks", lib.resolve("rock_blocks", &imports).unwrap());
    }
}
