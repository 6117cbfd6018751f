//! Copies from GPU buffers and textures back to the CPU.

use super::{GpuContext, GpuError};

/// Reads `size` bytes at `offset` of a buffer with COPY_SRC usage.
pub fn read_buffer(
    ctx: &GpuContext,
    buffer: &wgpu::Buffer,
    offset: u64,
    size: u64,
    what: &str,
) -> Result<Vec<u8>, GpuError> {
    if size == 0 {
        return Ok(Vec::new());
    }
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    enc.copy_buffer_to_buffer(buffer, offset, &staging, 0, size);
    ctx.queue.submit([enc.finish()]);
    map(ctx, &staging, what)
}

/// Maps a MAP_READ buffer and returns its contents.
pub fn map(ctx: &GpuContext, staging: &wgpu::Buffer, what: &str) -> Result<Vec<u8>, GpuError> {
    let (tx, rx) = std::sync::mpsc::channel();
    staging.slice(..).map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    log::debug!("waiting for {what}");
    ctx.wait();
    let err = |message: String| GpuError::Readback {
        what: what.into(),
        message,
    };
    rx.recv()
        .map_err(|e| err(e.to_string()))?
        .map_err(|e| err(e.to_string()))?;
    let bytes = staging.slice(..).get_mapped_range().to_vec();
    staging.unmap();
    Ok(bytes)
}

/// Reads a whole 2D or 3D texture of `bytes_per_texel`; rows are returned tightly packed.
pub fn read_texture(
    ctx: &GpuContext,
    texture: &wgpu::Texture,
    bytes_per_texel: u32,
    what: &str,
) -> Result<Vec<u8>, GpuError> {
    read_texture_level(ctx, texture, 0, bytes_per_texel, what)
}

/// Reads mip level `level` of a texture (every layer or slice), as [`read_texture`].
pub fn read_texture_level(
    ctx: &GpuContext,
    texture: &wgpu::Texture,
    level: u32,
    bytes_per_texel: u32,
    what: &str,
) -> Result<Vec<u8>, GpuError> {
    let size = texture.size().mip_level_size(level, texture.dimension());
    let row = size.width * bytes_per_texel;
    let padded =
        row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let layers = size.depth_or_array_layers;
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("texture readback"),
        size: u64::from(padded) * u64::from(size.height) * u64::from(layers),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    enc.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: level,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &staging,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(size.height),
            },
        },
        size,
    );
    ctx.queue.submit([enc.finish()]);
    let raw = map(ctx, &staging, what)?;
    let mut out = Vec::with_capacity(raw.len() / padded as usize * row as usize);
    for r in raw.chunks(padded as usize) {
        out.extend_from_slice(&r[..row as usize]);
    }
    Ok(out)
}
