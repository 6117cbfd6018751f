//! Drawing a [`Scene`]: the frame uniforms, the sky and rock pass with the [`Layer`]s drawn
//! into it, and an offscreen [`RenderTarget`] read back as a picture.

use super::Scene;
use crate::gpu::readback::read_texture;
use crate::gpu::stages::{FrameUniform, COLOR_FORMAT, DEPTH_FORMAT};
use crate::gpu::{Camera, GpuContext, GpuError};
use glam::Vec3;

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

impl Scene {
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
    #[expect(
        clippy::too_many_arguments,
        reason = "each argument is an independent input of the one job; a struct would only rename them"
    )]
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
        for chunk in self.window.visible_chunks() {
            pass.draw_indirect(
                &self.draw_args_buf,
                u64::from(self.window.slot_of(chunk)) * 16,
            );
        }
        for layer in layers {
            layer.draw(&mut pass, &self.frame_bg);
        }
    }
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
    /// A target of `size`; a size beyond the adapter's 2D limit (or of 0 pixels) is refused.
    pub fn new(ctx: &GpuContext, size: [u32; 2]) -> Result<Self, GpuError> {
        Self::check_size(&ctx.device.limits(), size)?;
        let what = format!("a {}x{} picture", size[0], size[1]);
        ctx.guarded(&what, || Ok(Self::allocate(ctx, size)))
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

    fn allocate(ctx: &GpuContext, size: [u32; 2]) -> Self {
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
        RenderTarget {
            color_view: color.create_view(&Default::default()),
            depth_view: depth.create_view(&Default::default()),
            color,
            size,
        }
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
