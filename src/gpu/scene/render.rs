//! Drawing a [`Scene`]: the frame uniforms (camera, the three lights the sky agrees with, fog,
//! exposure), the sky and rock pass with the [`Layer`]s drawn into it, and an offscreen
//! [`RenderTarget`] read back as a picture. Anti-aliasing is supersampling: the pass draws at
//! [`SUPERSAMPLE`] times the picture's size per axis and a resolve pass (`shaders/resolve.wgsl`)
//! averages each block into the picture, so every edge (rock, water, dragonflies) is smoothed
//! the same way on every backend (the renderers' pipelines are single-sampled; GL and lavapipe
//! need no multisample support). Every renderer tone-maps (ACES) and dithers its own output
//! (`shaders/shared/frame.wgsl`); the resolve dithers again. Software adapters draw pictures
//! directly (one sample a pixel), inside a guard band: see [`Drawing`].

use super::Scene;
use crate::gpu::readback::read_texture;
use crate::gpu::stages::{
    render_pipeline, Depth, FrameUniform, Output, COLOR_FORMAT, DEPTH_FORMAT,
};
use crate::gpu::{Camera, GpuContext, GpuError};
use glam::{Mat4, Vec3};

/// Samples per axis of one picture pixel (keep in sync with `FACTOR` in shaders/resolve.wgsl).
pub const SUPERSAMPLE: u32 = 2;

/// How a [`RenderTarget`] draws its picture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Drawing {
    /// At [`SUPERSAMPLE`] times the size per axis, averaged down (drawn directly where the
    /// adapter cannot hold the larger picture).
    Supersampled,
    /// One sample a pixel: a quarter of the shading.
    Direct,
    /// One sample a pixel, inside a guard band (see [`GUARD_BAND`]): for software adapters.
    DirectInGuardBand,
}

/// A picture drawn [`Drawing::DirectInGuardBand`] is drawn in the middle of a larger one, this
/// share of its width and height beyond each of its sides (the guard band), the pass scissored
/// to the picture, and copied out. llvmpipe has no guard band of its own: it sends every group
/// of a draw's vertices (1024) with one vertex beyond the picture through its clipper, a
/// vertex at a time, and the preview's rock and waterfalls run past the picture's edges in
/// most of their groups. With the band they lie inside the clip volume; the pixels shaded, and
/// their values, are the same.
pub const GUARD_BAND: f32 = 0.5;

/// Linear light is multiplied by this before the tone map (ACES maps mid-grey 0.18 to about
/// 0.1; the lights are set for an albedo near 0.4 to sit in the middle of the curve).
pub const EXPOSURE: f32 = 1.5;

/// Fog per world unit at height 0 (it thickens below and thins above; shared/frame.wgsl): a
/// haze that softens the far side of the box and the valley below it without hiding the rock.
pub const FOG_DENSITY_PER_UNIT: f32 = 0.02;

/// The sun (key light), towards which the sky glows and its disc sits: high and to the side,
/// so relief rakes across the rock.
pub const SUN_DIR: [f32; 3] = [0.8, 0.5, -0.1];

/// Something drawn into the scene's render pass after the rock (water, swarm): depth-tested
/// against the rock, with the frame uniforms (camera, lights, time) bound at group 0.
pub trait Layer {
    /// Records GPU work the draw needs before the render pass begins (e.g. choosing levels of
    /// detail for this camera and a picture of `picture_px` pixels). The default does nothing.
    fn prepare(
        &self,
        _ctx: &GpuContext,
        _enc: &mut wgpu::CommandEncoder,
        _scene: &Scene,
        _camera: &Camera,
        _picture_px: [u32; 2],
    ) {
    }

    /// Records the draws. `frame` is the scene's group-0 bind group (`shaders/shared/frame`).
    fn draw(&self, pass: &mut wgpu::RenderPass<'_>, frame: &wgpu::BindGroup);
}

impl Scene {
    fn frame_uniform(&self, camera: &Camera, target: &RenderTarget) -> FrameUniform {
        let [w, h] = target.size;
        let vp = target.band_scale() * camera.view_proj(w as f32 / h.max(1) as f32);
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
                dir(SUN_DIR[0], SUN_DIR[1], SUN_DIR[2]),
                // The sky's blue fill from the side away from the sun.
                dir(-0.6, 0.55, 0.45),
                // Warm light bounced up from the valley below.
                dir(-0.2, -0.6, -0.5),
            ],
            light_colors: [
                [1.45, 1.28, 1.05, 0.0],
                [0.30, 0.40, 0.56, 0.0],
                [0.20, 0.15, 0.11, 0.0],
            ],
            params: [
                self.time_s,
                self.quality as u32 as f32,
                FOG_DENSITY_PER_UNIT,
                EXPOSURE,
            ],
            clip: self.cut.map_or([0.0; 4], |c| c.plane(eye)),
        }
    }

    /// Draws sky and rock into `target`'s picture.
    pub fn render(
        &self,
        ctx: &GpuContext,
        enc: &mut wgpu::CommandEncoder,
        target: &RenderTarget,
        camera: &Camera,
    ) {
        self.render_layers(ctx, enc, target, camera, &[]);
    }

    /// Like [`Scene::render`], then draws `layers` into the same pass; the picture is resolved
    /// into [`RenderTarget::color`] at the end.
    pub fn render_layers(
        &self,
        ctx: &GpuContext,
        enc: &mut wgpu::CommandEncoder,
        target: &RenderTarget,
        camera: &Camera,
        layers: &[&dyn Layer],
    ) {
        self.render_with_rock(ctx, enc, target, camera, layers, self);
    }

    /// [`Scene::render_layers`] with the mesh of `rock` (this scene or a sibling of it, see
    /// [`Scene::sibling`]) in place of this scene's own.
    pub fn render_with_rock(
        &self,
        ctx: &GpuContext,
        enc: &mut wgpu::CommandEncoder,
        target: &RenderTarget,
        camera: &Camera,
        layers: &[&dyn Layer],
        rock: &Scene,
    ) {
        let size = target.size;
        ctx.queue.write_buffer(
            &self.frame_buf,
            0,
            bytemuck::bytes_of(&self.frame_uniform(camera, target)),
        );
        for layer in layers {
            layer.prepare(ctx, enc, self, camera, size);
        }
        let mut pass = target.begin_pass(enc, "scene", wgpu::StoreOp::Store);
        if let Some([x, y, w, h]) = target.scissor() {
            pass.set_scissor_rect(x, y, w, h);
        }
        pass.set_pipeline(
            self.graph
                .rock(ctx, &self.layouts, self.quality, self.cull_back_faces),
        );
        pass.set_bind_group(0, &self.frame_bg, &[]);
        pass.set_bind_group(1, &self.params.rock_bg, &[]);
        pass.set_bind_group(2, &self.wet_bg, &[]);
        pass.set_bind_group(3, &self.rock_textures.bind_group, &[]);
        pass.set_vertex_buffer(0, rock.vertex_buf.slice(..));
        for chunk in rock.window.visible_chunks() {
            pass.draw_indirect(
                &rock.draw_args_buf,
                u64::from(rock.window.slot_of(chunk)) * 16,
            );
        }
        // The sky after the rock, at the far plane: only the pixels the rock left are shaded.
        pass.set_pipeline(&self.fixed.sky);
        pass.set_bind_group(0, &self.frame_bg, &[]);
        pass.draw(0..3, 0..1);
        for layer in layers {
            layer.draw(&mut pass, &self.frame_bg);
        }
        drop(pass);
        target.resolve(enc);
    }
}

/// The supersampled picture the pass draws and the resolve that averages it down.
struct Supersampled {
    view: wgpu::TextureView,
    pipeline: wgpu::RenderPipeline,
    bind_group: wgpu::BindGroup,
}

/// An offscreen picture: what the pass draws (at [`SUPERSAMPLE`] times the size per axis where
/// the adapter takes it) and the resolved picture.
pub struct RenderTarget {
    /// The picture (Rgba8UnormSrgb, COPY_SRC and TEXTURE_BINDING), `size` pixels.
    pub color: wgpu::Texture,
    /// Its view.
    pub color_view: wgpu::TextureView,
    /// Depth of the drawn (supersampled, or guard-banded) picture.
    pub depth_view: wgpu::TextureView,
    /// Width, height of the picture.
    pub size: [u32; 2],
    /// What the scene's pass draws into.
    drawn: Drawn,
}

/// What the scene's pass of a [`RenderTarget`] draws into.
enum Drawn {
    /// The picture itself ([`Drawing::Direct`], or a band or supersampled picture the adapter's
    /// textures have no room for).
    Picture,
    /// The supersampled picture, resolved into the picture.
    Supersampled(Supersampled),
    /// The picture inside its guard band ([`Drawing::DirectInGuardBand`]), copied out.
    Guarded(Guarded),
}

/// What the pass of a directly drawn picture draws into: the picture inside its guard band.
struct Guarded {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    /// Pixels of band beyond the picture's left and right, top and bottom sides.
    band: [u32; 2],
}

/// Pixels of guard band on each side of a picture of `size` where textures take
/// `max` pixels a side: [`GUARD_BAND`] of the picture's, as much as fits, and even (so the
/// renderers' 2 x 2 dither falls on the picture's pixels as without a band).
fn guard_band(size: [u32; 2], max: u32) -> [u32; 2] {
    size.map(|s| {
        let want = (s as f32 * GUARD_BAND).ceil() as u32;
        want.min(max.saturating_sub(s) / 2) & !1
    })
}

impl RenderTarget {
    /// A supersampled target of `size`; a size beyond the adapter's 2D limit (or of 0 pixels)
    /// is refused.
    pub fn new(ctx: &GpuContext, size: [u32; 2]) -> Result<Self, GpuError> {
        Self::with_drawing(ctx, size, Drawing::Supersampled)
    }

    /// [`Self::new`], drawn as `drawing` says.
    pub fn with_drawing(
        ctx: &GpuContext,
        size: [u32; 2],
        drawing: Drawing,
    ) -> Result<Self, GpuError> {
        Self::check_size(&ctx.device.limits(), size)?;
        let what = format!("a {}x{} picture", size[0], size[1]);
        ctx.guarded(&what, || Self::allocate(ctx, size, drawing))
    }

    /// Pixels of guard band beyond the picture's left and right, top and bottom sides (zero
    /// unless drawn [`Drawing::DirectInGuardBand`] and the adapter's textures have room).
    pub fn guard_band_px(&self) -> [u32; 2] {
        match &self.drawn {
            Drawn::Guarded(g) => g.band,
            _ => [0, 0],
        }
    }

    /// Whether an adapter with `limits` renders pictures of `size` (call it before any GPU
    /// work).
    pub fn check_size(limits: &wgpu::Limits, size: [u32; 2]) -> Result<(), GpuError> {
        let max = limits.max_texture_dimension_2d;
        if size.iter().any(|s| *s == 0 || *s > max) {
            return Err(GpuError::Limits(format!(
                "image size {}x{} must be between 1 and {max} per side on this adapter",
                size[0], size[1]
            )));
        }
        Ok(())
    }

    /// Samples per axis of one picture pixel: [`SUPERSAMPLE`], or 1 where the adapter cannot
    /// hold the larger picture.
    pub fn samples_per_axis(&self) -> u32 {
        match self.drawn {
            Drawn::Supersampled(_) => SUPERSAMPLE,
            _ => 1,
        }
    }

    fn allocate(ctx: &GpuContext, size: [u32; 2], drawing: Drawing) -> Result<Self, GpuError> {
        let max = ctx.device.limits().max_texture_dimension_2d;
        let fits = size.iter().all(|s| s.saturating_mul(SUPERSAMPLE) <= max);
        let factor = if drawing == Drawing::Supersampled && fits {
            SUPERSAMPLE
        } else {
            1
        };
        let band = if drawing == Drawing::DirectInGuardBand {
            guard_band(size, max)
        } else {
            [0, 0]
        };
        // The pass's targets: the picture supersampled, or inside its guard band.
        let drawn = [0, 1].map(|i| size[i] * factor + 2 * band[i]);
        let tex = |format, usage, label, extent: [u32; 2]| {
            ctx.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: extent[0],
                    height: extent[1],
                    depth_or_array_layers: 1,
                },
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
                | wgpu::TextureUsages::COPY_DST
                | wgpu::TextureUsages::TEXTURE_BINDING,
            "colour target",
            size,
        );
        let depth = tex(
            DEPTH_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
            "depth target",
            drawn,
        );
        let drawn = if factor > 1 {
            let drawn = tex(
                COLOR_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
                "supersampled colour",
                drawn,
            );
            Drawn::Supersampled(Self::resolver(ctx, drawn.create_view(&Default::default()))?)
        } else if band != [0, 0] {
            let texture = tex(
                COLOR_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                "guard-banded colour",
                drawn,
            );
            Drawn::Guarded(Guarded {
                view: texture.create_view(&Default::default()),
                texture,
                band,
            })
        } else {
            Drawn::Picture
        };
        Ok(RenderTarget {
            color_view: color.create_view(&Default::default()),
            depth_view: depth.create_view(&Default::default()),
            color,
            size,
            drawn,
        })
    }

    /// The resolve pass reading `view`.
    fn resolver(ctx: &GpuContext, view: wgpu::TextureView) -> Result<Supersampled, GpuError> {
        let layout = ctx
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("resolve"),
                entries: &[wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                }],
            });
        let pipeline = render_pipeline(
            ctx,
            "resolve",
            include_str!("../../../shaders/resolve.wgsl"),
            &[Some(&layout)],
            &[],
            Output {
                format: COLOR_FORMAT,
                blend: None,
                depth: Depth::None,
                cull_back_faces: false,
            },
        )?;
        let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("resolve"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&view),
            }],
        });
        Ok(Supersampled {
            view,
            pipeline,
            bind_group,
        })
    }

    /// The view the scene's pass draws into.
    fn drawn_view(&self) -> &wgpu::TextureView {
        match &self.drawn {
            Drawn::Picture => &self.color_view,
            Drawn::Supersampled(s) => &s.view,
            Drawn::Guarded(g) => &g.view,
        }
    }

    /// A render pass into the drawn view and the depth, both cleared (to black and the far
    /// plane), their contents kept or discarded at its end as `store` says.
    pub(super) fn begin_pass<'e>(
        &'e self,
        enc: &'e mut wgpu::CommandEncoder,
        label: &str,
        store: wgpu::StoreOp,
    ) -> wgpu::RenderPass<'e> {
        enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some(label),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: self.drawn_view(),
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        })
    }

    /// The clip-space scale that puts the camera's view of the picture into its part of the
    /// drawn target: the identity unless a guard band surrounds the picture.
    fn band_scale(&self) -> Mat4 {
        let Drawn::Guarded(g) = &self.drawn else {
            return Mat4::IDENTITY;
        };
        let [sx, sy] = [0, 1].map(|i| {
            let s = self.size[i] as f32;
            s / (s + 2.0 * g.band[i] as f32)
        });
        Mat4::from_scale(Vec3::new(sx, sy, 1.0))
    }

    /// The picture's rectangle (x, y, width, height) in the drawn target, where a guard band
    /// surrounds it: the pass shades nothing beyond it.
    fn scissor(&self) -> Option<[u32; 4]> {
        let Drawn::Guarded(g) = &self.drawn else {
            return None;
        };
        Some([g.band[0], g.band[1], self.size[0], self.size[1]])
    }

    /// Copies the picture out of its guard band into [`Self::color`].
    fn copy_out(&self, enc: &mut wgpu::CommandEncoder, g: &Guarded) {
        let at = |texture, x, y| wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d { x, y, z: 0 },
            aspect: wgpu::TextureAspect::All,
        };
        enc.copy_texture_to_texture(
            at(&g.texture, g.band[0], g.band[1]),
            at(&self.color, 0, 0),
            wgpu::Extent3d {
                width: self.size[0],
                height: self.size[1],
                depth_or_array_layers: 1,
            },
        );
    }

    /// Averages the drawn picture into [`Self::color`], or copies it out of its guard band
    /// (nothing to do when drawn into it directly).
    fn resolve(&self, enc: &mut wgpu::CommandEncoder) {
        let s = match &self.drawn {
            Drawn::Picture => return,
            Drawn::Supersampled(s) => s,
            Drawn::Guarded(g) => return self.copy_out(enc, g),
        };
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("resolve"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &self.color_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&s.pipeline);
        pass.set_bind_group(0, &s.bind_group, &[]);
        pass.draw(0..3, 0..1);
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
        scene.render_layers(ctx, &mut enc, self, camera, layers);
        ctx.queue.submit([enc.finish()]);
        let raw = ctx.guarded("reading the picture back", || {
            read_texture(ctx, &self.color, 4, "image")
        })?;
        image::RgbaImage::from_raw(self.size[0], self.size[1], raw).ok_or_else(|| {
            GpuError::Readback {
                what: "image".into(),
                message: "size mismatch".into(),
            }
        })
    }
}
