//! GPU stages on wgpu: the density volume, the lighting volume (normals + occlusion), the
//! marching-cubes mesher, the rock renderer, the water particles and wet rock, the
//! [`Scene`] that owns them, and the dragonfly [`swarm::Swarm`] drawn into it. Runs headless on
//! any adapter (`WGPU_BACKEND` picks the backend). No egui here.
//!
//! One path per item: the scene and its toolkit are re-exported here (`gpu::Scene`,
//! `gpu::Camera`, ...); each layer drawn into the scene is a public module of its own with its
//! records and constants (`gpu::water::Water`, `gpu::swarm::Swarm`,
//! `gpu::rock_textures::SIZE`). Every stage builds its bind groups with [`bind`] and times
//! itself with [`timestamps`]; the mesher's vertex is [`crate::volume::mc::Vertex`].
//!
//! Dependencies: `gpu` reads the graph's scene data, [`crate::graph::Waterfall`] (the water's
//! emitters) and [`crate::graph::Swarm`] (the dragonflies' settings and attractor paths), and
//! no other graph data; the one other item it takes from `graph` is the crate's seeded PRNG,
//! [`crate::graph::generate::SplitMix`] (the occlusion rays' directions and the water's
//! per-step seed), which has no home outside `graph` yet. Compiled shaders come through
//! `compile`, CPU volumes through `volume`. Progress goes to the `log` facade (`debug` for
//! pipeline builds and GPU waits, `warn` for a fallback).

mod bind;
mod camera;
#[cfg(test)]
mod mirrors;
mod readback;
pub mod rock_textures;
mod scene;
mod stages;
pub mod swarm;
mod timestamps;
mod volume_staging;
pub mod water;

pub use camera::Camera;
pub use scene::{
    wetness_dims, Layer, MeshStats, Quality, RenderTarget, Scene, SceneConfig, StageTimes, Work,
};
pub use stages::poisson_directions;

/// Seconds one simulation step advances the water, the swarm and the scene's clock: the
/// command line, the bench and the editor's preview all step by it.
pub const STEP_S: f32 = 1.0 / 60.0;

use std::fmt;

/// A GPU failure with a message fit for the user.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No adapter matched (none installed, or not the one `WGPU_BACKEND` asked for).
    #[error("no GPU adapter found{0}; install a Vulkan driver (e.g. `apt-get install mesa-vulkan-drivers` for the lavapipe software adapter) or set WGPU_BACKEND")]
    NoAdapter(String),
    /// The adapter refused the device.
    #[error("the adapter refused a device: {0}")]
    Device(String),
    /// The request exceeds what the adapter can do.
    #[error("{0}")]
    Limits(String),
    /// A shader or pipeline failed wgpu validation.
    #[error("{stage}: {message}")]
    Pipeline {
        /// Which stage.
        stage: String,
        /// wgpu's message.
        message: String,
    },
    /// Reading results back failed.
    #[error("reading back {what}: {message}")]
    Readback {
        /// What was read.
        what: String,
        /// The cause.
        message: String,
    },
    /// A shader import could not be resolved.
    #[error(transparent)]
    Shader(#[from] crate::compile::shaders::ShaderError),
}

/// The device and queue every stage uses, and what the adapter can do.
#[derive(Clone)]
pub struct GpuContext {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The adapter's name, backend and driver.
    pub info: wgpu::AdapterInfo,
    /// Whether r32float textures can be sampled with linear filtering.
    pub float32_filterable: bool,
    /// Whether GPU timestamp queries are available (and trusted: not on software adapters).
    pub timestamps: bool,
}

impl fmt::Debug for GpuContext {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "GpuContext({})", self.adapter_name())
    }
}

impl GpuContext {
    /// A headless device on the best adapter (`WGPU_BACKEND` = vulkan, gl, metal, dx12 honoured).
    pub fn headless() -> Result<Self, GpuError> {
        pollster::block_on(Self::headless_async())
    }

    async fn headless_async() -> Result<Self, GpuError> {
        let desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        let backends = desc.backends;
        let instance = wgpu::Instance::new(desc);
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::from_env()
                    .unwrap_or(wgpu::PowerPreference::HighPerformance),
                force_fallback_adapter: false,
                compatible_surface: None,
            })
            .await
            .map_err(|e| GpuError::NoAdapter(format!(" (backends {backends:?}: {e})")))?;
        let wanted = wgpu::Features::FLOAT32_FILTERABLE | wgpu::Features::TIMESTAMP_QUERY;
        let features = adapter.features() & wanted;
        let limits = adapter.limits();
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("cascades"),
                required_features: features,
                required_limits: limits,
                ..Default::default()
            })
            .await
            .map_err(|e| GpuError::Device(e.to_string()))?;
        Ok(Self::from_parts(device, queue, adapter.get_info()))
    }

    /// Wraps a device made elsewhere (e.g. by the editor's window).
    pub fn from_parts(device: wgpu::Device, queue: wgpu::Queue, info: wgpu::AdapterInfo) -> Self {
        let f = device.features();
        GpuContext {
            // wgpu's GL backend reports FLOAT32_FILTERABLE from GL_EXT_color_buffer_float (a
            // render-target extension); llvmpipe's GLES then samples r32float nearest.
            float32_filterable: f.contains(wgpu::Features::FLOAT32_FILTERABLE)
                && info.backend != wgpu::Backend::Gl,
            // A software adapter's timestamps can bracket the recording of a pass rather than
            // its execution (lavapipe reported 0.03 ms for a 240 ms density pass): wall time
            // is measured there instead.
            timestamps: f.contains(wgpu::Features::TIMESTAMP_QUERY)
                && info.device_type != wgpu::DeviceType::Cpu,
            device,
            queue,
            info,
        }
    }

    /// "name (backend, driver)".
    pub fn adapter_name(&self) -> String {
        adapter_label(&self.info)
    }

    /// Blocks until the GPU is idle.
    pub fn wait(&self) {
        let _ = self.device.poll(wgpu::PollType::wait_indefinitely());
    }

    /// Runs `f` inside a validation error scope and returns its first error.
    pub(crate) fn scoped<T>(&self, stage: &str, f: impl FnOnce() -> T) -> Result<T, GpuError> {
        log::debug!("building {stage}");
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let value = f();
        match pollster::block_on(scope.pop()) {
            Some(e) => Err(GpuError::Pipeline {
                stage: stage.into(),
                message: e.to_string(),
            }),
            None => Ok(value),
        }
    }
}

/// An adapter's name, backend and driver, as every command prints it.
pub fn adapter_label(i: &wgpu::AdapterInfo) -> String {
    let driver = if i.driver.is_empty() {
        String::new()
    } else {
        format!(", {} {}", i.driver, i.driver_info)
    };
    format!("{} ({:?}{driver})", i.name, i.backend)
}
