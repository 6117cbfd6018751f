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
use crate::compile::{shaders::ShaderLibrary, CompiledGraph};
use crate::gpu::stages::{GraphPipelines, Layouts};
use crate::gpu::{GpuContext, GpuError};
use std::time::Instant;

/// What building a graph's pipelines needs, owned, so the build can run on any thread.
pub struct GraphJob {
    ctx: GpuContext,
    layouts: Layouts,
    compiled: CompiledGraph,
    lib: ShaderLibrary,
    quality: Quality,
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
}

// The point of a job is to cross to another thread and back.
const _: () = {
    const fn send<T: Send>() {}
    send::<GraphJob>();
    send::<BuiltGraph>();
};

impl GraphJob {
    /// Builds the pipelines (on the calling thread: validation errors are caught in that
    /// thread's error scopes). At high quality the displacement renderer is built too, so the
    /// first frame after the swap does not build it.
    pub fn build(self) -> Result<BuiltGraph, GpuError> {
        let t = Instant::now();
        let graph = GraphPipelines::new(&self.ctx, &self.lib, &self.layouts, &self.compiled)?;
        if self.quality == Quality::High {
            graph.rock(&self.ctx, &self.layouts, Quality::High);
        }
        Ok(BuiltGraph {
            graph,
            slot_count: self.compiled.layout.slot_count,
            params_layout: self.layouts.params,
            build_ms: t.elapsed().as_secs_f64() * 1e3,
        })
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
        }
    }

    /// Swaps in pipelines built by [`Self::prepare_graph`]'s job, and a parameter buffer of
    /// their layout's size when it differs (its contents are then undefined: write the
    /// params next). Pipelines built for another scene are refused and nothing changes.
    pub fn install_graph(&mut self, ctx: &GpuContext, built: BuiltGraph) -> Result<(), GpuError> {
        if built.params_layout != self.layouts.params {
            return Err(GpuError::Pipeline {
                stage: "graph pipelines".into(),
                message: "built for another scene".into(),
            });
        }
        self.graph = built.graph;
        if built.slot_count != self.params_slots {
            let (buf, bg) = build::params_buffer(ctx, &self.layouts, built.slot_count);
            self.params_buf = buf;
            self.params_bg = bg;
            self.params_slots = built.slot_count;
        }
        Ok(())
    }

    /// Parameter slots the scene's buffer holds (the installed graph's layout).
    pub fn params_slots(&self) -> u32 {
        self.params_slots
    }
}
