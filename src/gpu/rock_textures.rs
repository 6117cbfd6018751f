//! The rock texture sets, baked at start-up: the procedural sets of `shaders/shared/rock.wgsl`
//! evaluated once into two mip-mapped 2D texture arrays (one layer per set) that the rock
//! renderer samples through `shaders/shared/rock_sampled.wgsl`: colour + height (`rgba8unorm`)
//! and bump, the height's slope (`rgba16float`). A few texture reads per pixel replace the dozens
//! of hashes the procedural sets cost, and mip-mapping keeps distant rock from shimmering.

use super::bind::{self, view};
use super::readback::read_texture_level;
use super::stages::{compute_pipeline, stage_texture};
use super::{GpuContext, GpuError};
use crate::compile::shaders::ShaderLibrary;

/// Texels along each side of a set (one texture repeat). `ROCK_BUMP_STEP` in
/// shaders/shared/rock.wgsl is one texel of this size.
pub const SIZE: u32 = 256;
/// Texture sets (layers): the four the `triplanar` node's `texture_set` param picks, and the
/// detail set (4) the renderer's detail maps use.
pub const SETS: u32 = 5;
/// Mip levels down to 1 x 1.
pub const MIP_LEVELS: u32 = SIZE.ilog2() + 1;
/// Format of the colour + height array.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// Format of the bump (slope) array.
pub const BUMP_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// The baked texture sets and the bind group (group 3 of the rock renderer) that samples them.
#[derive(Clone)]
pub struct RockTextures {
    color: wgpu::Texture,
    bump: wgpu::Texture,
    /// The textures and their sampler, as shaders/shared/rock_sampled.wgsl binds them.
    pub bind_group: wgpu::BindGroup,
}

fn array_texture(ctx: &GpuContext, label: &str, format: wgpu::TextureFormat) -> wgpu::Texture {
    let size = wgpu::Extent3d {
        width: SIZE,
        height: SIZE,
        depth_or_array_layers: SETS,
    };
    let d2 = wgpu::TextureDimension::D2;
    stage_texture(ctx, label, size, d2, MIP_LEVELS, format)
}

/// Copies mip level `level` of every layer of `from` into `to`.
fn copy_level(
    enc: &mut wgpu::CommandEncoder,
    from: &wgpu::Texture,
    to: &wgpu::Texture,
    level: u32,
) {
    let at = |texture| wgpu::TexelCopyTextureInfo {
        texture,
        mip_level: level,
        origin: wgpu::Origin3d::ZERO,
        aspect: wgpu::TextureAspect::All,
    };
    let side = (SIZE >> level).max(1);
    let size = wgpu::Extent3d {
        width: side,
        height: side,
        depth_or_array_layers: SETS,
    };
    enc.copy_texture_to_texture(at(from), at(to), size);
}

/// A view of `levels` mip levels from `base` of every layer.
fn levels(texture: &wgpu::Texture, base: u32, count: u32) -> wgpu::TextureView {
    texture.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::D2Array),
        base_mip_level: base,
        mip_level_count: Some(count),
        ..Default::default()
    })
}

impl RockTextures {
    /// Bakes every set and its mip levels (one submission; the GPU runs it before anything that
    /// samples them). `layout` is [`Layouts::rock_textures`](super::stages::Layouts::rock_textures).
    pub fn new(
        ctx: &GpuContext,
        lib: &ShaderLibrary,
        layout: &wgpu::BindGroupLayout,
    ) -> Result<Self, GpuError> {
        let d = &ctx.device;
        let array = wgpu::TextureViewDimension::D2Array;
        let compute = wgpu::ShaderStages::COMPUTE;
        let bake_layout = bind::layout(
            ctx,
            "rock texture baking",
            &[
                bind::write_only(COLOR_FORMAT, array),
                bind::write_only(BUMP_FORMAT, array),
                bind::texture(array, false, compute),
                bind::texture(array, false, compute),
            ],
        );
        let source = lib.resolve("rock_textures", &[])?;
        let layouts = [Some(&bake_layout)];
        let bake = compute_pipeline(ctx, "rock texture bake", &source, &layouts, "bake")?;
        let downsample =
            compute_pipeline(ctx, "rock texture mips", &source, &layouts, "downsample")?;
        let color = array_texture(ctx, "rock colour + height", COLOR_FORMAT);
        let bump = array_texture(ctx, "rock bump", BUMP_FORMAT);
        // Each level is read from a copy of the level above, not from the texture being
        // written: GL keeps one mip range per texture object, so a sampled view of level n - 1
        // makes image stores to level n of the same texture invalid (dropped).
        let color_copy = array_texture(ctx, "rock colour + height, read side", COLOR_FORMAT);
        let bump_copy = array_texture(ctx, "rock bump, read side", BUMP_FORMAT);

        let mut enc = d.create_command_encoder(&Default::default());
        for level in 0..MIP_LEVELS {
            // Level 0 from the procedural sets (`bake` reads nothing; its inputs are bound to
            // level 0 of the copies), then each level from the one above.
            let source_level = level.saturating_sub(1);
            let (cw, bw) = (levels(&color, level, 1), levels(&bump, level, 1));
            let (cr, br) = (
                levels(&color_copy, source_level, 1),
                levels(&bump_copy, source_level, 1),
            );
            let group = bind::group(
                ctx,
                "rock texture level",
                &bake_layout,
                &[view(&cw), view(&bw), view(&cr), view(&br)],
            );
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(if level == 0 { &bake } else { &downsample });
                pass.set_bind_group(0, &group, &[]);
                let side = (SIZE >> level).max(1);
                pass.dispatch_workgroups(side.div_ceil(8), side.div_ceil(8), SETS);
            }
            if level + 1 < MIP_LEVELS {
                for (from, to) in [(&color, &color_copy), (&bump, &bump_copy)] {
                    copy_level(&mut enc, from, to, level);
                }
            }
        }
        ctx.queue.submit([enc.finish()]);

        let sampler = d.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("rock textures"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            // Anisotropic filtering keeps grazing rock sharp; a software adapter filters it
            // texel by texel, many times slower, and gets trilinear.
            anisotropy_clamp: if ctx.is_software() { 1 } else { 4 },
            ..Default::default()
        });
        let (color_view, bump_view) = (levels(&color, 0, MIP_LEVELS), levels(&bump, 0, MIP_LEVELS));
        let bind_group = bind::group(
            ctx,
            "rock textures",
            layout,
            &[
                view(&color_view),
                view(&bump_view),
                bind::sampler_resource(&sampler),
            ],
        );
        Ok(RockTextures {
            color,
            bump,
            bind_group,
        })
    }

    /// GPU memory of both arrays, every level.
    pub fn memory_bytes(&self) -> u64 {
        let texels: u64 = (0..MIP_LEVELS)
            .map(|l| u64::from((SIZE >> l).max(1)).pow(2) * u64::from(SETS))
            .sum();
        texels * (4 + 8)
    }

    /// Mip level `level` of every set read back, set after set, rows top first: colour +
    /// height (RGBA8) and bump (d height / du, d height / dv).
    pub fn read_level(&self, ctx: &GpuContext, level: u32) -> Result<Level, GpuError> {
        let color = read_texture_level(ctx, &self.color, level, 4, "rock textures")?;
        let bump = read_texture_level(ctx, &self.bump, level, 8, "rock bump maps")?;
        let bump: Vec<[u16; 4]> = bytemuck::pod_collect_to_vec(&bump);
        let f = |bits: u16| half::f16::from_bits(bits).to_f32();
        Ok(Level {
            side: (SIZE >> level).max(1),
            color: bytemuck::pod_collect_to_vec(&color),
            bump: bump.iter().map(|t| [f(t[0]), f(t[1])]).collect(),
        })
    }
}

/// One mip level of the texture sets on the CPU (see [`RockTextures::read_level`]).
#[derive(Debug, Clone)]
pub struct Level {
    /// Texels along each side.
    pub side: u32,
    /// Colour (rgb) and height (a) of every texel, set after set.
    pub color: Vec<[u8; 4]>,
    /// Slope of the height of every texel, set after set.
    pub bump: Vec<[f32; 2]>,
}
