//! The bind toolkit every stage uses: layout slots and bind groups, numbered by their place in
//! the list (every group of every stage binds 0, 1, 2, ... in the order its WGSL declares them).

use super::GpuContext;

/// One binding of a layout: what it holds and the stages that see it. Its number is its index
/// in the list given to [`layout`].
#[derive(Debug, Clone, Copy)]
pub(super) struct Slot {
    ty: wgpu::BindingType,
    visibility: wgpu::ShaderStages,
}

fn buffer(ty: wgpu::BufferBindingType, dynamic: bool, visibility: wgpu::ShaderStages) -> Slot {
    Slot {
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: dynamic,
            min_binding_size: None,
        },
        visibility,
    }
}

/// A uniform buffer.
pub(super) fn uniform(visibility: wgpu::ShaderStages) -> Slot {
    buffer(wgpu::BufferBindingType::Uniform, false, visibility)
}

/// A uniform buffer bound at a dynamic offset (a slot of a config ring).
pub(super) fn uniform_dynamic(visibility: wgpu::ShaderStages) -> Slot {
    buffer(wgpu::BufferBindingType::Uniform, true, visibility)
}

/// A storage buffer.
pub(super) fn storage(read_only: bool, visibility: wgpu::ShaderStages) -> Slot {
    buffer(
        wgpu::BufferBindingType::Storage { read_only },
        false,
        visibility,
    )
}

/// A graph's parameter buffer bound as `binding` (read-only), and the usage its buffer needs.
pub(super) fn params(
    binding: crate::compile::ParamsBinding,
    visibility: wgpu::ShaderStages,
) -> (Slot, wgpu::BufferUsages) {
    match binding {
        crate::compile::ParamsBinding::Uniform => {
            (uniform(visibility), wgpu::BufferUsages::UNIFORM)
        }
        crate::compile::ParamsBinding::Storage => {
            (storage(true, visibility), wgpu::BufferUsages::STORAGE)
        }
    }
}

fn sampled(
    sample_type: wgpu::TextureSampleType,
    view_dimension: wgpu::TextureViewDimension,
    visibility: wgpu::ShaderStages,
) -> Slot {
    Slot {
        ty: wgpu::BindingType::Texture {
            sample_type,
            view_dimension,
            multisampled: false,
        },
        visibility,
    }
}

/// A sampled float texture.
pub(super) fn texture(
    dimension: wgpu::TextureViewDimension,
    filterable: bool,
    visibility: wgpu::ShaderStages,
) -> Slot {
    sampled(
        wgpu::TextureSampleType::Float { filterable },
        dimension,
        visibility,
    )
}

/// A volume read with `textureLoad` (3D, not filtered).
pub(super) fn volume(visibility: wgpu::ShaderStages) -> Slot {
    texture(wgpu::TextureViewDimension::D3, false, visibility)
}

/// A volume of unsigned integers read with `textureLoad` (3D).
pub(super) fn uint_volume(visibility: wgpu::ShaderStages) -> Slot {
    sampled(
        wgpu::TextureSampleType::Uint,
        wgpu::TextureViewDimension::D3,
        visibility,
    )
}

/// A write-only storage texture of a compute stage.
pub(super) fn write_only(
    format: wgpu::TextureFormat,
    dimension: wgpu::TextureViewDimension,
) -> Slot {
    storage_texture(wgpu::StorageTextureAccess::WriteOnly, format, dimension)
}

/// A storage texture of a compute stage, written only or read and written.
pub(super) fn storage_texture(
    access: wgpu::StorageTextureAccess,
    format: wgpu::TextureFormat,
    dimension: wgpu::TextureViewDimension,
) -> Slot {
    Slot {
        ty: wgpu::BindingType::StorageTexture {
            access,
            format,
            view_dimension: dimension,
        },
        visibility: wgpu::ShaderStages::COMPUTE,
    }
}

/// A sampler.
pub(super) fn sampler(ty: wgpu::SamplerBindingType, visibility: wgpu::ShaderStages) -> Slot {
    Slot {
        ty: wgpu::BindingType::Sampler(ty),
        visibility,
    }
}

/// A bind group layout of `slots`, slot `i` at binding `i`.
pub(super) fn layout(ctx: &GpuContext, label: &str, slots: &[Slot]) -> wgpu::BindGroupLayout {
    let entries: Vec<wgpu::BindGroupLayoutEntry> = slots
        .iter()
        .zip(0..)
        .map(|(s, binding)| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: s.visibility,
            ty: s.ty,
            count: None,
        })
        .collect();
    ctx.device
        .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(label),
            entries: &entries,
        })
}

/// A bind group of `layout` with `resources`, resource `i` at binding `i`.
pub(super) fn group(
    ctx: &GpuContext,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    resources: &[wgpu::BindingResource<'_>],
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry<'_>> = resources
        .iter()
        .zip(0..)
        .map(|(r, binding)| wgpu::BindGroupEntry {
            binding,
            resource: r.clone(),
        })
        .collect();
    ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &entries,
    })
}

/// A texture view as a bind group resource.
pub(super) fn view(view: &wgpu::TextureView) -> wgpu::BindingResource<'_> {
    wgpu::BindingResource::TextureView(view)
}

/// A sampler as a bind group resource.
pub(super) fn sampler_resource(sampler: &wgpu::Sampler) -> wgpu::BindingResource<'_> {
    wgpu::BindingResource::Sampler(sampler)
}
