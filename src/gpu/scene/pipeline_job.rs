//! New pipelines for a scene, made away from the thread that draws it. Building a graph's
//! pipelines (naga, then the driver's compiler) takes tens of milliseconds on a GPU and seconds
//! on a software adapter, while the scene itself needs them only at the moment they are
//! swapped in. So the change is cut in two: [`Scene::prepare_graph`] takes what the build needs
//! (a clone of the context, the scene's bind group layouts, the compiled graph, the shader
//! library) into a [`GraphJob`] that any thread can [`GraphJob::build`], and
//! [`Scene::install_graph`] swaps the [`BuiltGraph`] in, with a parameter buffer of the new
//! layout's size. Until then the scene draws with its old pipelines and old parameter buffer,
//! untouched. [`Scene::set_graph`] does both in one step (the command line).

use super::{build, Quality, Scene};
use crate::compile::{shaders::ShaderLibrary, CompiledGraph, ParamsBinding};
use crate::gpu::bind;
use crate::gpu::stages::{
    stage_texture, GraphPipelines, GraphSources, Layouts, VolumeConfig, CONFIG_STRIDE,
    DENSITY_FORMAT, NOISE_TABLE_BYTES,
};
use crate::gpu::volume_staging;
use crate::gpu::{Drawing, GpuContext, GpuError, RenderTarget};
use std::time::Instant;

/// What building a graph's pipelines needs, owned, so the build can run on any thread.
pub struct GraphJob {
    ctx: GpuContext,
    layouts: Layouts,
    compiled: CompiledGraph,
    lib: ShaderLibrary,
    quality: Quality,
    cull_back_faces: bool,
    /// Whether the density pipeline reads the noise table (as the scene's pipelines do).
    noise_table: bool,
    /// How the pipelines bind the parameter buffer (as the scene binds the graph's).
    params: ParamsBinding,
    /// The scene's volume dims, for [`GraphJob::warmed`].
    dims: [u32; 3],
    /// The scene's bind groups the rock renderer draws with besides the params (the frame,
    /// the wetness, the rock textures), for [`GraphJob::warmed`].
    rock_groups: [wgpu::BindGroup; 3],
    warm: bool,
}

/// A graph's pipelines, built for one scene, waiting to be installed there.
pub struct BuiltGraph {
    graph: GraphPipelines,
    slot_count: u32,
    /// The parameter layout the pipelines were built against: only the scene that has it can
    /// take them.
    params_layout: wgpu::BindGroupLayout,
    /// Wall milliseconds the build took.
    pub build_ms: f64,
    /// Whether the density stage ran and the rock renderer drew once as [`GraphJob::warmed`]
    /// asks (not on devices whose volume stages write through staging buffers, nor where that
    /// work failed: then the first frames compile what it would have).
    pub warmed: bool,
}

/// Pipelines a scene stopped using ([`Scene::install_graph`], [`Scene::share_graph`],
/// [`Scene::reuse_graph`]): kept to be put back in use by [`Scene::reuse_graph`] should their
/// graph come back, or held until a moment that suits their release ([`Retired::release`]).
/// lavapipe destroys a pipeline on its queue's thread, before the work of the next
/// submission: a large graph's (295 nodes) took 14 ms there, which the first piece of the
/// rebuild that followed its recompile waited for (25-28 ms against 11-13 otherwise).
#[must_use = "pipelines are released by `Retired::release` or by dropping them"]
pub struct Retired(pub(super) std::sync::Arc<GraphPipelines>);

impl Retired {
    /// Whether these are the pipelines of `sources` (see [`Scene::graph_sources`]).
    pub fn built_from(&self, sources: &GraphSources) -> bool {
        self.0.built_from(sources)
    }

    /// Lets go of the pipelines (those no other scene shares are destroyed) and submits
    /// nothing, so that a driver that destroys them on its queue's thread does that now, beside
    /// whatever this thread does next, rather than before the next submission's work.
    pub fn release(retired: impl IntoIterator<Item = Retired>, ctx: &GpuContext) {
        let mut any = false;
        for r in retired {
            any = true;
            drop(r.0);
        }
        if any {
            ctx.queue.submit([]);
        }
    }
}

// The point of a job is to cross to another thread and back.
const _: () = {
    const fn send<T: Send>() {}
    send::<GraphJob>();
    send::<BuiltGraph>();
};

impl GraphJob {
    /// The same job, which also runs the new density stage once, on scratch resources and with
    /// no slices to compute, and draws a triangle of no area with the new rock renderer into a
    /// scratch target of the picture's formats, with the scene's textures, before it hands the
    /// pipelines over: a driver that compiles a shader for the machine only at its first
    /// dispatch or draw, for the textures and targets it is bound to (llvmpipe), does that
    /// here, not in the first frames that use them (on lavapipe the rock's fragment shader,
    /// when not in Mesa's shader cache, took 230-270 ms of the first picture after a
    /// recompile).
    pub fn warmed(self) -> Self {
        GraphJob { warm: true, ..self }
    }

    /// Builds the pipelines (on the calling thread: validation errors are caught in that
    /// thread's error scopes). At high quality the displacement renderer is built too, and
    /// the culled one where the scene culls back faces, so the first frame after the swap
    /// does not build it.
    pub fn build(self) -> Result<BuiltGraph, GpuError> {
        let t = Instant::now();
        let graph = GraphPipelines::new(
            &self.ctx,
            &self.lib,
            &self.layouts,
            &self.compiled,
            self.noise_table,
            self.params,
        )?;
        if self.quality == Quality::High || self.cull_back_faces {
            graph.rock(&self.ctx, &self.layouts, self.quality, self.cull_back_faces);
        }
        // Buffer outputs (GL) would need scratch buffers instead; the drivers this is for
        // write textures.
        let mut warmed = false;
        if self.warm && !volume_staging::needed(&self.ctx) {
            let warm_up = || {
                let t = Instant::now();
                self.run_density_once(&graph);
                let density_ms = t.elapsed().as_secs_f64() * 1e3;
                self.draw_rock_once(&graph)?;
                log::debug!(
                    "new pipelines warmed up: density {density_ms:.1} ms, rock {:.1} ms",
                    t.elapsed().as_secs_f64() * 1e3 - density_ms
                );
                Ok(())
            };
            match self.ctx.scoped("warm-up of the new pipelines", warm_up) {
                Ok(Ok(())) => warmed = true,
                // The pipelines are fine; the first frame compiles what this did not.
                Ok(Err(e)) | Err(e) => log::warn!("{e}"),
            }
        }
        Ok(BuiltGraph {
            slot_count: self.compiled.layout.slot_count,
            params_layout: self.layouts.params(graph.params).clone(),
            graph,
            build_ms: t.elapsed().as_secs_f64() * 1e3,
            warmed,
        })
    }
}

impl GraphJob {
    /// One dispatch of the density stage with a zeroed config (no slices: every thread
    /// returns) into a scratch volume of the scene's dims and format (drivers key what they
    /// compile on both), waited for.
    fn run_density_once(&self, graph: &GraphPipelines) {
        let ctx = &self.ctx;
        let [width, height, depth_or_array_layers] = self.dims;
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers,
        };
        let dimension = wgpu::TextureDimension::D3;
        let scratch = stage_texture(ctx, "density warm-up", size, dimension, 1, DENSITY_FORMAT);
        let scratch_view = scratch.create_view(&Default::default());
        // Zeroed on creation: a config of no slices.
        let config = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("density warm-up config"),
            size: CONFIG_STRIDE,
            usage: wgpu::BufferUsages::UNIFORM,
            mapped_at_creation: false,
        });
        let ring = wgpu::BindingResource::Buffer(wgpu::BufferBinding {
            buffer: &config,
            offset: 0,
            size: wgpu::BufferSize::new(std::mem::size_of::<VolumeConfig>() as u64),
        });
        // Read only where the pipelines use the noise table, and then not by threads that
        // return at once; bound since the layout has it.
        let noise_table = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("density warm-up noise table"),
            size: NOISE_TABLE_BYTES,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let density_bg = bind::group(
            ctx,
            "density warm-up",
            &self.layouts.density,
            &[
                ring,
                bind::view(&scratch_view),
                noise_table.as_entire_binding(),
            ],
        );
        let slots = self.compiled.layout.slot_count;
        let params = build::ParamsBuffer::new(ctx, &self.layouts, slots, graph.params);
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&graph.density);
            pass.set_bind_group(0, &density_bg, &[0]);
            pass.set_bind_group(1, &params.stages_bg, &[]);
            pass.dispatch_workgroups(1, 1, 1);
        }
        let index = ctx.queue.submit([enc.finish()]);
        let _ = ctx.device.poll(wgpu::PollType::Wait {
            submission_index: Some(index),
            timeout: None,
        });
    }

    /// One draw of the rock renderer the scene uses (its quality, its culling), three zeroed
    /// vertices, into an 8 x 8 picture's target (the pictures' formats), with the scene's
    /// frame, wetness and rock-texture bind groups and scratch params; waited for.
    fn draw_rock_once(&self, graph: &GraphPipelines) -> Result<(), GpuError> {
        let ctx = &self.ctx;
        let target = RenderTarget::with_drawing(ctx, [8, 8], Drawing::Direct)?;
        let vertices = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("rock warm-up vertices"),
            size: 3 * std::mem::size_of::<crate::volume::mc::PackedVertex>() as u64,
            usage: wgpu::BufferUsages::VERTEX,
            mapped_at_creation: false,
        });
        let slots = self.compiled.layout.slot_count;
        let params = build::ParamsBuffer::new(ctx, &self.layouts, slots, graph.params);
        let [frame, wet, textures] = &self.rock_groups;
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = target.begin_pass(&mut enc, "rock warm-up", wgpu::StoreOp::Discard);
            pass.set_pipeline(graph.rock(ctx, &self.layouts, self.quality, self.cull_back_faces));
            pass.set_bind_group(0, frame, &[]);
            pass.set_bind_group(1, &params.rock_bg, &[]);
            pass.set_bind_group(2, wet, &[]);
            pass.set_bind_group(3, textures, &[]);
            pass.set_vertex_buffer(0, vertices.slice(..));
            pass.draw(0..3, 0..1);
        }
        let index = ctx.queue.submit([enc.finish()]);
        let _ = ctx.device.poll(wgpu::PollType::Wait {
            submission_index: Some(index),
            timeout: None,
        });
        Ok(())
    }
}

impl Scene {
    /// What building the pipelines of `compiled` for this scene needs (cheap: clones of
    /// handles, the graph and the library); see the module doc.
    pub fn prepare_graph(
        &self,
        ctx: &GpuContext,
        compiled: &CompiledGraph,
        lib: &ShaderLibrary,
    ) -> GraphJob {
        GraphJob {
            ctx: ctx.clone(),
            layouts: self.layouts.clone(),
            compiled: compiled.clone(),
            lib: lib.clone(),
            quality: self.quality,
            cull_back_faces: self.cull_back_faces,
            noise_table: self.graph.noise_table,
            params: self.params_binding(ctx, compiled),
            dims: self.cfg.dims,
            rock_groups: [
                self.frame_bg.clone(),
                self.wet_bg.clone(),
                self.rock_textures.bind_group.clone(),
            ],
            warm: false,
        }
    }

    /// Swaps in pipelines built by [`Self::prepare_graph`]'s job, and a parameter buffer of
    /// their layout's size when it differs (its contents are then undefined: write the
    /// params next). Pipelines built for another scene are refused and nothing changes. With
    /// the pipelines the scene used before.
    pub fn install_graph(
        &mut self,
        ctx: &GpuContext,
        built: BuiltGraph,
    ) -> Result<Retired, GpuError> {
        if built.params_layout != *self.layouts.params(built.graph.params) {
            return Err(GpuError::Pipeline {
                stage: "graph pipelines".into(),
                message: "built for another scene".into(),
            });
        }
        Ok(self.use_graph(ctx, std::sync::Arc::new(built.graph), built.slot_count))
    }

    /// The WGSL its pipelines for `compiled` would be built from (see [`Retired::built_from`]).
    pub fn graph_sources(
        &self,
        ctx: &GpuContext,
        compiled: &CompiledGraph,
        lib: &ShaderLibrary,
    ) -> Result<GraphSources, GpuError> {
        GraphPipelines::sources(
            ctx,
            lib,
            compiled,
            self.graph.noise_table,
            self.params_binding(ctx, compiled),
        )
    }

    /// Puts pipelines this scene used before back in use ([`Self::install_graph`]'s or
    /// [`Self::reuse_graph`]'s replaced ones, of the graph whose layout has `slots` slots),
    /// with a parameter buffer of that size (write the params next). With the pipelines it
    /// used until now.
    pub fn reuse_graph(&mut self, ctx: &GpuContext, kept: Retired, slots: u32) -> Retired {
        self.use_graph(ctx, kept.0, slots)
    }

    /// Parameter slots the scene's buffer holds (the installed graph's layout).
    pub fn params_slots(&self) -> u32 {
        self.params.slots
    }
}
