//! GPU stages on wgpu: the density volume, the lighting volume (normals + occlusion), the
//! marching-cubes mesher, the rock renderer, the water particles and wet rock, the node probe
//! ([`probe`], the editor's node thumbnails), the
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
pub mod probe;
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
    wetness_dims, Cut, Drawing, Footprint, Layer, MemoryBudget, MeshStats, Quality, RenderTarget,
    Scene, SceneConfig, StageTimes, VolumeBox, Work, BUDGET_ENV, DEFAULT_BUDGET_BYTES,
    MAX_AXIS_ANY_ADAPTER, VERTEX_BYTES,
};
pub use scene::{BuiltGraph, GraphJob, Retired};
pub use stages::{
    poisson_directions, OcclusionMarch, StageTuning, MAX_MESHER_ROWS, VOLUME_WORKGROUP,
};

/// Seconds one simulation step advances the water, the swarm and the scene's clock: the
/// command line, the bench and the editor's preview all step by it.
pub const STEP_S: f32 = 1.0 / 60.0;

use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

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
    /// An allocation failed (a volume, mesh or picture too large for the adapter's memory).
    #[error("out of GPU memory ({what}): {message}; use smaller dims, a smaller vertex capacity or a smaller image")]
    OutOfMemory {
        /// What was being made.
        what: String,
        /// wgpu's message.
        message: String,
    },
    /// The device is gone (a driver reset, `Device::destroy`, or wgpu losing it after a failed
    /// allocation); nothing made on it works any more.
    #[error("GPU device lost: {0}")]
    Lost(String),
    /// wgpu reported an error outside any error scope (recorded by the device's handler).
    #[error("GPU error: {0}")]
    Uncaptured(String),
}

/// Uncaptured errors a context keeps until they are taken; later ones are dropped (and counted)
/// so a device that fails every frame cannot grow the list without bound.
const KEPT_ERRORS: usize = 16;

/// Uncaptured errors logged in full; after these only the count grows, so a failure repeated
/// every frame does not flood the log.
const LOGGED_ERRORS: u64 = 32;

/// wgpu's message for `err`. A validation error's description already tells its causes; an
/// out-of-memory error's only says "Out of Memory", so its causes (which call, which resource)
/// are added.
fn wgpu_message(err: &wgpu::Error) -> String {
    let mut message = err.to_string();
    if matches!(err, wgpu::Error::OutOfMemory { .. }) {
        let mut source = std::error::Error::source(err);
        while let Some(s) = source {
            message = format!("{message}: {s}");
            source = s.source();
        }
    }
    message
}

/// What a device's lost callback and uncaptured-error handler recorded.
#[derive(Default)]
struct Health {
    /// Why the device was lost, once it was.
    lost: Mutex<Option<String>>,
    /// Uncaptured errors not yet taken: (out of memory, message).
    errors: Mutex<Vec<(bool, String)>>,
    /// Uncaptured errors ever seen.
    error_count: AtomicU64,
}

impl Health {
    fn record(&self, err: &wgpu::Error) {
        let n = self.error_count.fetch_add(1, Ordering::Relaxed);
        let oom = matches!(err, wgpu::Error::OutOfMemory { .. });
        let message = wgpu_message(err);
        if n < LOGGED_ERRORS {
            log::error!("uncaptured GPU error: {message}");
        } else if n == LOGGED_ERRORS {
            log::error!("further uncaptured GPU errors are counted, not logged");
        }
        if let Ok(mut errors) = self.errors.lock() {
            if errors.len() < KEPT_ERRORS {
                errors.push((oom, message));
            }
        }
    }

    fn lose(&self, reason: wgpu::DeviceLostReason, message: &str) {
        let why = match (reason, message.is_empty()) {
            (wgpu::DeviceLostReason::Destroyed, true) => "the device was destroyed".to_string(),
            (wgpu::DeviceLostReason::Destroyed, false) => {
                format!("the device was destroyed ({message})")
            }
            (_, true) => "unknown reason (a driver reset?)".to_string(),
            (_, false) => message.to_string(),
        };
        log::error!("GPU device lost: {why}");
        if let Ok(mut lost) = self.lost.lock() {
            lost.get_or_insert(why);
        }
    }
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
    /// What the device's callbacks recorded, shared by every clone.
    health: Arc<Health>,
}

impl fmt::Debug for GpuContext {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "GpuContext({})", self.adapter_name())
    }
}

impl GpuContext {
    /// A headless device on the best adapter (`WGPU_BACKEND` = vulkan, gl, metal, dx12 honoured).
    pub fn headless() -> Result<Self, GpuError> {
        let desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        pollster::block_on(Self::headless_async(desc, None))
    }

    /// A headless device of its own on an adapter like this context's (same backend, same
    /// name where there is one), for work on another thread where [`Self::one_thread`] says the
    /// device cannot be shared.
    pub fn another(&self) -> Result<Self, GpuError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends = wgpu::Backends::from(self.info.backend);
        pollster::block_on(Self::headless_async(desc, Some(&self.info.name)))
    }

    /// Whether this device must be used from one thread at a time for long work. wgpu's GL
    /// backend runs every call on one GL context behind a lock that panics after 6 s of
    /// waiting, and a software GL runs a dispatch or compiles a shader inside it: a second
    /// thread on the device would wait for the first anyway, and can panic. Work meant for a
    /// worker thread runs on the calling thread there, or on [`Self::another`] device.
    pub fn one_thread(&self) -> bool {
        self.info.backend == wgpu::Backend::Gl
    }

    async fn headless_async(
        desc: wgpu::InstanceDescriptor,
        like: Option<&str>,
    ) -> Result<Self, GpuError> {
        let backends = desc.backends;
        let instance = wgpu::Instance::new(desc);
        let same_name = match like {
            Some(name) => instance
                .enumerate_adapters(backends)
                .await
                .into_iter()
                .find(|a| a.get_info().name == name),
            None => None,
        };
        let adapter = match same_name {
            Some(a) => Ok(a),
            None => {
                instance
                    .request_adapter(&wgpu::RequestAdapterOptions {
                        power_preference: wgpu::PowerPreference::from_env()
                            .unwrap_or(wgpu::PowerPreference::HighPerformance),
                        force_fallback_adapter: false,
                        compatible_surface: None,
                    })
                    .await
            }
        };
        let adapter =
            adapter.map_err(|e| GpuError::NoAdapter(format!(" (backends {backends:?}: {e})")))?;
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

    /// Wraps a device made elsewhere (e.g. by the editor's window), and takes over its lost
    /// callback and uncaptured-error handler: a lost device is reported by [`Self::lost`], an
    /// uncaptured error is logged and kept for [`Self::take_errors`] instead of panicking
    /// (wgpu's default). Each device has one of each, so wrap a device once; clone the context
    /// to share it.
    pub fn from_parts(device: wgpu::Device, queue: wgpu::Queue, info: wgpu::AdapterInfo) -> Self {
        let f = device.features();
        let health = Arc::new(Health::default());
        let on_error = Arc::clone(&health);
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| on_error.record(&e)));
        let on_lost = Arc::clone(&health);
        device.set_device_lost_callback(move |reason, message| on_lost.lose(reason, &message));
        GpuContext {
            health,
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

    /// Whether the adapter is a software one (lavapipe, llvmpipe through GL): the editor's
    /// preview then works in draft and in pieces, and `cascades bench` measures that too.
    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// How this device's stages bind the parameter buffer of a graph of `slots` slots: as a
    /// uniform where it fits in the device's uniform binding.
    pub fn params_binding(&self, slots: u32) -> crate::compile::ParamsBinding {
        let max = self.device.limits().max_uniform_buffer_binding_size;
        crate::compile::ParamsBinding::for_slots(slots, max)
    }

    /// "name (backend, driver)".
    pub fn adapter_name(&self) -> String {
        adapter_label(&self.info)
    }

    /// Blocks until the GPU is idle.
    pub fn wait(&self) {
        let _ = self.device.poll(wgpu::PollType::wait_indefinitely());
    }

    /// Why the device was lost, once it was (the callback runs when wgpu polls the device:
    /// [`Self::wait`] or [`Self::poll`]). A lost device stays lost: make a new context.
    pub fn lost(&self) -> Option<String> {
        self.health.lost.lock().ok().and_then(|l| l.clone())
    }

    /// Lets wgpu run finished work's callbacks (the lost callback among them) without waiting.
    pub fn poll(&self) {
        let _ = self.device.poll(wgpu::PollType::Poll);
    }

    /// The uncaptured errors recorded since the last call, oldest first (at most a few; see
    /// [`Self::error_count`] for all of them).
    pub fn take_errors(&self) -> Vec<GpuError> {
        let Ok(mut errors) = self.health.errors.lock() else {
            return Vec::new();
        };
        errors
            .drain(..)
            .map(|(oom, message)| {
                if oom {
                    GpuError::OutOfMemory {
                        what: "uncaptured".into(),
                        message,
                    }
                } else {
                    GpuError::Uncaptured(message)
                }
            })
            .collect()
    }

    /// `Ok` when the device is alive and recorded no uncaptured error since the last call;
    /// else the loss, or the first error recorded. Headless work calls it before it writes
    /// what the GPU made, so a result computed on a failing device is never written.
    pub fn healthy(&self) -> Result<(), GpuError> {
        self.poll();
        if let Some(reason) = self.lost() {
            return Err(GpuError::Lost(reason));
        }
        match self.take_errors().into_iter().next() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// Uncaptured errors the device reported since it was made.
    pub fn error_count(&self) -> u64 {
        self.health.error_count.load(Ordering::Relaxed)
    }

    /// Runs `f` inside out-of-memory and validation error scopes: an allocation that fails is
    /// [`GpuError::OutOfMemory`], a validation error [`GpuError::Pipeline`] naming `what`, and
    /// a device lost meanwhile [`GpuError::Lost`], instead of a panic or an invalid resource
    /// used later. A failed allocation is told before `f`'s own error, which comes before a
    /// validation error.
    pub fn guarded<T>(
        &self,
        what: &str,
        f: impl FnOnce() -> Result<T, GpuError>,
    ) -> Result<T, GpuError> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let value = f();
        // Scopes pop innermost first.
        let validation = pollster::block_on(validation.pop());
        let oom = pollster::block_on(oom.pop());
        // A failed allocation explains whatever failed after it, so it is told first.
        if let Some(e) = oom {
            return Err(GpuError::OutOfMemory {
                what: what.into(),
                message: wgpu_message(&e),
            });
        }
        let value = value?;
        if let Some(e) = validation {
            return Err(GpuError::Pipeline {
                stage: what.into(),
                message: e.to_string(),
            });
        }
        if let Some(why) = self.lost() {
            return Err(GpuError::Lost(why));
        }
        Ok(value)
    }

    /// Reads an Rgba8 texture back as a picture (the editor copies the preview's picture to
    /// the window's device this way).
    pub fn read_picture(&self, texture: &wgpu::Texture) -> Result<image::RgbaImage, GpuError> {
        let size = texture.size();
        let raw = readback::read_texture(self, texture, 4, "picture")?;
        image::RgbaImage::from_raw(size.width, size.height, raw).ok_or_else(|| GpuError::Readback {
            what: "picture".into(),
            message: "size mismatch".into(),
        })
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
