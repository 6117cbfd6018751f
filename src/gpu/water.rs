//! The water stage: a GPU particle system of five types (emitter, sliding water, falling water,
//! falling mist, collision mist) that flows over the rock of a [`Scene`], wets it, and draws
//! itself as a [`Layer`].
//!
//! Particles live in two storage buffers used in turn (ping-pong). Each step (`shaders/
//! water_sim.wgsl`) reads the live buffer and appends every survivor and newborn to the other
//! through an atomic counter; a one-thread pass turns the count into the next indirect dispatch
//! and the indirect draw, so the CPU never reads the count back. The capacity is fixed when the
//! stage is made ([`WaterConfig::capacity`], at most [`MAX_CAPACITY`]); particles beyond it are
//! dropped and counted. Waterfalls become emitter particles: [`Water::set_waterfalls`] uploads
//! them with a new generation, and emitters of older generations die on the next step.
//!
//! Wetness: water splats into a fixed-point accumulation buffer (u32 atomics), and
//! `shaders/wetness.wgsl` folds it into the scene's half-resolution wetness volume, dries it a
//! little and clamps it to [0, 1], once per step.

use super::bind::{self, storage, uniform, view};
use super::readback::read_buffer;
use super::stages::{compute_pipeline, render_pipeline, Depth, Output, COLOR_FORMAT};
use super::timestamps::Timestamps;
use super::{GpuContext, GpuError, Layer, Scene};
use crate::compile::shaders::ShaderLibrary;
use crate::graph::Waterfall;
use glam::Vec3;
use wgpu::util::DeviceExt;

/// Particle capacity of a default water stage.
pub const DEFAULT_CAPACITY: u32 = 1 << 18;
/// Largest capacity a water stage accepts (keeps one dispatch within 65535 workgroups of 64).
pub const MAX_CAPACITY: u32 = 1 << 21;
/// Most emitter particles in a scene.
pub const MAX_EMITTERS: usize = 1024;
/// Most emitter particles one waterfall is split into.
pub const MAX_EMITTERS_PER_WATERFALL: u32 = 64;
/// New water one emitter particle is given per second; higher rates use more emitters
/// (the seed: several emitters per waterfall spread the work).
pub const EMITTER_RATE: f32 = 900.0;
/// Highest rate one waterfall gets (higher ones are clamped, with a message).
pub const MAX_RATE: f32 = EMITTER_RATE * MAX_EMITTERS_PER_WATERFALL as f32;
const WORKGROUP: u32 = 64;
const DROPLET_SIZE: u32 = 256;
const SHEET_SIZE: u32 = 256;

/// Particle types (the low byte of [`Particle::kind`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ParticleKind {
    /// Makes new falling water each step; never drawn.
    Emitter,
    /// Water flowing along the rock.
    Sliding,
    /// Water in the air.
    Falling,
    /// Mist shed by falling water.
    FallingMist,
    /// Mist thrown up where falling water hits the rock.
    CollisionMist,
}

impl ParticleKind {
    /// Whether this is one of the two water types.
    pub fn is_water(self) -> bool {
        matches!(self, ParticleKind::Sliding | ParticleKind::Falling)
    }

    /// Whether this is one of the two mist types.
    pub fn is_mist(self) -> bool {
        matches!(
            self,
            ParticleKind::FallingMist | ParticleKind::CollisionMist
        )
    }
}

/// Mirror of `Particle` in shaders/shared/water.wgsl (48 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Particle {
    /// World position.
    pub position: [f32; 3],
    /// Type in the low 8 bits ([`Particle::kind`]); emitters keep their generation above.
    pub kind_bits: u32,
    /// World velocity (emitters: x = spread, y = particles per second).
    pub velocity: [f32; 3],
    /// Seconds lived (emitters: the fraction of a particle still owed).
    pub age: f32,
    /// Fixed, unique id.
    pub id: u32,
    /// Sliding water: the rock normal (pack4x8snorm).
    pub normal: u32,
    /// 0 falling .. 1 sliding (billboard orientation).
    pub blend: f32,
    /// Seconds it may live.
    pub life: f32,
}

impl Particle {
    /// The particle's type, if the bits name one.
    pub fn kind(&self) -> Option<ParticleKind> {
        Some(match self.kind_bits & 0xff {
            0 => ParticleKind::Emitter,
            1 => ParticleKind::Sliding,
            2 => ParticleKind::Falling,
            3 => ParticleKind::FallingMist,
            4 => ParticleKind::CollisionMist,
            _ => return None,
        })
    }
}

/// Mirror of `WaterParams` in shaders/shared/water.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct WaterParams {
    pub(super) dims: [u32; 3],
    pub(super) window_first: i32,
    pub(super) wet_dims: [u32; 3],
    pub(super) voxel_size: f32,
    pub(super) gravity: f32,
    pub(super) dt: f32,
    pub(super) time: f32,
    pub(super) random_seed: f32,
    pub(super) capacity: u32,
    pub(super) generation: u32,
    pub(super) inject_count: u32,
    pub(super) frame: u32,
    pub(super) dry_per_step: f32,
    pub(super) wet_per_particle: f32,
    pub(super) pad: [u32; 2],
}

/// Mirror of `Control` in shaders/water_sim.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct Control {
    pub(super) count: u32,
    pub(super) appended: u32,
    pub(super) next_id: u32,
    pub(super) dropped: u32,
    pub(super) blocked: u32,
    pub(super) culled: u32,
    pub(super) pad: [u32; 2],
}

/// Tunables of a water stage.
#[derive(Debug, Clone, PartialEq)]
pub struct WaterConfig {
    /// Most particles alive at once (all types together).
    pub capacity: u32,
    /// Downward acceleration, world units per second squared.
    pub gravity: f32,
    /// Wetness lost per second (a soaked texel dries in `1 / dry_per_second` seconds).
    pub dry_per_second: f32,
    /// Wetness one sliding water particle adds to its texel per step.
    pub wet_per_particle: f32,
}

impl Default for WaterConfig {
    fn default() -> Self {
        WaterConfig {
            capacity: DEFAULT_CAPACITY,
            gravity: 2.5,
            dry_per_second: 0.25,
            wet_per_particle: 0.02,
        }
    }
}

/// Counters of the water stage (a few bytes read back).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct WaterStats {
    /// Particles alive, emitters included.
    pub particles: u32,
    /// Particles dropped because the buffer was full (since the stage was made).
    pub dropped: u32,
    /// Non-finite particles removed (since the stage was made).
    pub culled: u32,
    /// Emitters that sat inside rock in the last step (they make no water).
    pub blocked_emitters: u32,
    /// Ids handed out so far.
    pub ids: u32,
}

/// The water particle system of one scene.
pub struct Water {
    cfg: WaterConfig,
    particles: [wgpu::Buffer; 2],
    live: usize,
    control: wgpu::Buffer,
    args: wgpu::Buffer,
    emitters: wgpu::Buffer,
    params: wgpu::Buffer,
    sim_bg: [wgpu::BindGroup; 2],
    args_bg: wgpu::BindGroup,
    render_bg: [wgpu::BindGroup; 2],
    droplet_bg: wgpu::BindGroup,
    droplet_view: wgpu::TextureView,
    begin: wgpu::ComputePipeline,
    simulate: wgpu::ComputePipeline,
    finish: wgpu::ComputePipeline,
    resolve: wgpu::ComputePipeline,
    draw: wgpu::RenderPipeline,
    droplets: wgpu::RenderPipeline,
    timestamps: Option<Timestamps>,
    wet_cells: u32,
    waterfalls: Vec<Waterfall>,
    emitter_count: u32,
    generation: u32,
    inject: u32,
    frame: u32,
    time_s: f32,
    memory_bytes: u64,
}

/// The wrapping sheet texture of sliding water: rgb = a normal map, a = streaky coverage.
/// Sums of sines with whole frequencies, so it tiles seamlessly.
fn sheet_texture() -> Vec<u8> {
    let tau = std::f32::consts::TAU;
    let n = SHEET_SIZE as usize;
    let height = |u: f32, v: f32| {
        0.5 + 0.22 * (tau * (3.0 * u + 0.35 * (tau * v).sin())).sin()
            + 0.14 * (tau * (7.0 * u + 2.0 * v)).sin()
            + 0.09 * (tau * (13.0 * u - 3.0 * v)).sin()
            + 0.05 * (tau * (29.0 * u + 5.0 * v)).sin()
    };
    let mut out = Vec::with_capacity(n * n * 4);
    let e = 1.0 / n as f32;
    for y in 0..n {
        for x in 0..n {
            let (u, v) = (x as f32 * e, y as f32 * e);
            let h = height(u, v);
            let du = (height(u + e, v) - height(u - e, v)) / (2.0 * e);
            let dv = (height(u, v + e) - height(u, v - e)) / (2.0 * e);
            let nrm = Vec3::new(-du * 0.02, -dv * 0.02, 1.0).normalize();
            let byte = |c: f32| ((c * 0.5 + 0.5).clamp(0.0, 1.0) * 255.0).round() as u8;
            out.extend_from_slice(&[
                byte(nrm.x),
                byte(nrm.y),
                byte(nrm.z),
                ((0.3 + 0.6 * h).clamp(0.0, 1.0) * 255.0) as u8,
            ]);
        }
    }
    out
}

impl Water {
    /// Makes the water stage of `scene`, with no waterfalls.
    pub fn new(
        ctx: &GpuContext,
        scene: &Scene,
        lib: &ShaderLibrary,
        cfg: WaterConfig,
    ) -> Result<Self, GpuError> {
        let d = &ctx.device;
        let stride = std::mem::size_of::<Particle>() as u64;
        let limits = d.limits();
        let max_buf = limits
            .max_buffer_size
            .min(limits.max_storage_buffer_binding_size);
        if cfg.capacity == 0 || cfg.capacity > MAX_CAPACITY {
            return Err(GpuError::Limits(format!(
                "water capacity {} must be between 1 and {MAX_CAPACITY} particles",
                cfg.capacity
            )));
        }
        if u64::from(cfg.capacity) * stride > max_buf {
            return Err(GpuError::Limits(format!(
                "water capacity {} needs {} MiB per buffer; this adapter allows {} MiB",
                cfg.capacity,
                (u64::from(cfg.capacity) * stride) >> 20,
                max_buf >> 20
            )));
        }
        let [wx, wy, wz] = scene.wetness_dims();
        let wet_cells = wx * wy * wz;
        let compute = wgpu::ShaderStages::COMPUTE;
        let vf = wgpu::ShaderStages::VERTEX_FRAGMENT;
        let d2 = wgpu::TextureViewDimension::D2;
        let fragment = wgpu::ShaderStages::FRAGMENT;
        let sim_layout = bind::layout(
            ctx,
            "water sim",
            &[
                uniform(compute),
                storage(false, compute),
                storage(false, compute),
                storage(false, compute),
                storage(true, compute),
                bind::volume(compute),
                bind::volume(compute),
                storage(false, compute),
                storage(false, compute),
            ],
        );
        let args_layout = bind::layout(ctx, "water args", &[storage(false, compute)]);
        let render_layout = bind::layout(
            ctx,
            "water render",
            &[
                storage(true, wgpu::ShaderStages::VERTEX),
                bind::texture(d2, true, fragment),
                bind::texture(d2, true, fragment),
                bind::sampler(wgpu::SamplerBindingType::Filtering, fragment),
                uniform(vf),
            ],
        );
        let droplet_layout = bind::layout(ctx, "water droplets", &[uniform(vf)]);

        let buffer = |label: &str, size: u64, usage: wgpu::BufferUsages| {
            d.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            })
        };
        let pusage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST;
        let bytes = u64::from(cfg.capacity) * stride;
        let particles = [
            buffer("water particles a", bytes, pusage),
            buffer("water particles b", bytes, pusage),
        ];
        let control = buffer("water control", 32, pusage);
        let args = buffer(
            "water indirect",
            32,
            wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::INDIRECT
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
        );
        let emitters = buffer(
            "water emitters",
            MAX_EMITTERS as u64 * stride,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        );
        let accum = buffer("wetness splats", u64::from(wet_cells) * 4, pusage);
        let params = buffer(
            "water params",
            std::mem::size_of::<WaterParams>() as u64,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        let sim_group = |src: usize| {
            bind::group(
                ctx,
                "water sim",
                &sim_layout,
                &[
                    params.as_entire_binding(),
                    control.as_entire_binding(),
                    particles[src].as_entire_binding(),
                    particles[1 - src].as_entire_binding(),
                    emitters.as_entire_binding(),
                    view(scene.density_view()),
                    view(scene.lighting_view()),
                    accum.as_entire_binding(),
                    scene.wetness_buffer().as_entire_binding(),
                ],
            )
        };
        let sim_bg = [sim_group(0), sim_group(1)];
        let args_bg = bind::group(ctx, "water args", &args_layout, &[args.as_entire_binding()]);

        let tex2d =
            |label: &'static str, size: u32, usage: wgpu::TextureUsages| wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: size,
                    height: size,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba8Unorm,
                usage,
                view_formats: &[],
            };
        let droplet_tex = d.create_texture(&tex2d(
            "water droplets",
            DROPLET_SIZE,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        ));
        let droplet_view = droplet_tex.create_view(&Default::default());
        let sheet_tex = d.create_texture_with_data(
            &ctx.queue,
            &tex2d(
                "water sheet",
                SHEET_SIZE,
                wgpu::TextureUsages::TEXTURE_BINDING,
            ),
            wgpu::util::TextureDataOrder::LayerMajor,
            &sheet_texture(),
        );
        let sheet_view = sheet_tex.create_view(&Default::default());
        let sampler = d.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("water"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let render_group = |live: usize| {
            bind::group(
                ctx,
                "water render",
                &render_layout,
                &[
                    particles[live].as_entire_binding(),
                    view(&droplet_view),
                    view(&sheet_view),
                    bind::sampler_resource(&sampler),
                    params.as_entire_binding(),
                ],
            )
        };
        let render_bg = [render_group(0), render_group(1)];
        let droplet_bg = bind::group(
            ctx,
            "water droplets",
            &droplet_layout,
            &[params.as_entire_binding()],
        );

        let sim_src = lib.resolve("water_sim", &[])?;
        let wet_src = lib.resolve("wetness", &[])?;
        let draw_src = lib.resolve("water_render", &[])?;
        let drop_src = lib.resolve("water_droplets", &[])?;
        let both = [Some(&sim_layout), Some(&args_layout)];
        let begin = compute_pipeline(ctx, "water begin", &sim_src, &both, "begin")?;
        let simulate = compute_pipeline(
            ctx,
            "water simulate",
            &sim_src,
            &[Some(&sim_layout)],
            "simulate",
        )?;
        let finish = compute_pipeline(ctx, "water finish", &sim_src, &both, "finish")?;
        let resolve = compute_pipeline(ctx, "wetness", &wet_src, &[Some(&sim_layout)], "resolve")?;
        // Tested against the rock, never written: water does not hide water.
        let draw = render_pipeline(
            ctx,
            "water render",
            &draw_src,
            &[Some(scene.frame_layout()), Some(&render_layout)],
            &[],
            Output {
                format: COLOR_FORMAT,
                blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                depth: Depth::Test,
                cull_back_faces: false,
            },
        )?;
        let max = wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::One,
            dst_factor: wgpu::BlendFactor::One,
            operation: wgpu::BlendOperation::Max,
        };
        let droplets = render_pipeline(
            ctx,
            "water droplets",
            &drop_src,
            &[Some(&droplet_layout)],
            &[],
            Output {
                format: wgpu::TextureFormat::Rgba8Unorm,
                blend: Some(wgpu::BlendState {
                    color: max,
                    alpha: max,
                }),
                depth: Depth::None,
                cull_back_faces: false,
            },
        )?;
        // One pair around the simulation and wetness passes.
        let timestamps = Timestamps::new(ctx, "water timestamps", 1);
        let memory_bytes = 2 * bytes
            + MAX_EMITTERS as u64 * stride
            + u64::from(wet_cells) * 4
            + u64::from(DROPLET_SIZE * DROPLET_SIZE + SHEET_SIZE * SHEET_SIZE) * 4;
        Ok(Water {
            cfg,
            particles,
            live: 0,
            control,
            args,
            emitters,
            params,
            sim_bg,
            args_bg,
            render_bg,
            droplet_bg,
            droplet_view,
            begin,
            simulate,
            finish,
            resolve,
            draw,
            droplets,
            timestamps,
            wet_cells,
            waterfalls: Vec::new(),
            emitter_count: 0,
            generation: 0,
            inject: 0,
            frame: 0,
            time_s: 0.0,
            memory_bytes,
        })
    }

    /// The configuration the stage was made with.
    pub fn config(&self) -> &WaterConfig {
        &self.cfg
    }

    /// GPU memory the stage allocated, in bytes.
    pub fn memory_bytes(&self) -> u64 {
        self.memory_bytes
    }

    /// The waterfalls in use (after clamping).
    pub fn waterfalls(&self) -> &[Waterfall] {
        &self.waterfalls
    }

    /// Seconds simulated so far.
    pub fn time_s(&self) -> f32 {
        self.time_s
    }

    /// Replaces the waterfalls. Water already flowing keeps flowing; the old emitters stop on
    /// the next step. Returns one message per waterfall refused or changed: bad numbers or a
    /// position outside the volume (refused), zero rate (no water), too high a rate (clamped to
    /// [`MAX_RATE`]), or more than [`MAX_EMITTERS`] emitters in all (the rest refused).
    pub fn set_waterfalls(
        &mut self,
        ctx: &GpuContext,
        scene: &Scene,
        waterfalls: &[Waterfall],
    ) -> Vec<String> {
        let mut notes = Vec::new();
        let mut kept = Vec::new();
        let mut total = 0usize;
        let (lo, hi) = scene.bounds();
        for (i, w) in waterfalls.iter().enumerate() {
            if let Some(problem) = w.problem() {
                notes.push(format!("waterfall {i} refused: {problem}"));
                continue;
            }
            let p = Vec3::from(w.position);
            if p.x < lo.x || p.x > hi.x || p.z < lo.z || p.z > hi.z || p.y < lo.y || p.y > hi.y {
                notes.push(format!(
                    "waterfall {i} refused: position ({}, {}, {}) is outside the volume ({:.2}..{:.2}, {:.2}..{:.2}, {:.2}..{:.2})",
                    p.x, p.y, p.z, lo.x, hi.x, lo.y, hi.y, lo.z, hi.z
                ));
                continue;
            }
            let mut w = *w;
            if w.rate == 0.0 {
                notes.push(format!("waterfall {i} has rate 0: it makes no water"));
            }
            if w.rate > MAX_RATE {
                notes.push(format!(
                    "waterfall {i}: rate {} clamped to {MAX_RATE} particles per second",
                    w.rate
                ));
                w.rate = MAX_RATE;
            }
            let n = emitters_for(w.rate);
            if total + n as usize > MAX_EMITTERS {
                notes.push(format!(
                    "waterfall {i} refused: the scene holds at most {MAX_EMITTERS} emitters"
                ));
                continue;
            }
            total += n as usize;
            kept.push(w);
        }
        self.waterfalls = kept;
        self.upload_emitters(ctx);
        notes
    }

    /// Removes every particle (the waterfalls start again on the next step). Wetness dries on
    /// its own.
    pub fn reset(&mut self, ctx: &GpuContext) {
        ctx.queue
            .write_buffer(&self.control, 0, &0u32.to_le_bytes());
        ctx.queue.write_buffer(&self.args, 16, &0u32.to_le_bytes());
        self.upload_emitters(ctx);
    }

    /// A new generation of emitters for the waterfalls, injected on the next step.
    fn upload_emitters(&mut self, ctx: &GpuContext) {
        self.generation = self.generation.wrapping_add(1) & 0x00ff_ffff;
        let mut out = Vec::new();
        for w in &self.waterfalls {
            let n = emitters_for(w.rate);
            for k in 0..n {
                out.push(Particle {
                    position: w.position,
                    kind_bits: self.generation << 8,
                    velocity: [w.spread, w.rate / n as f32, 0.0],
                    age: k as f32 / n as f32,
                    ..Default::default()
                });
            }
        }
        if !out.is_empty() {
            ctx.queue
                .write_buffer(&self.emitters, 0, bytemuck::cast_slice(&out));
        }
        self.emitter_count = out.len() as u32;
        self.inject = self.emitter_count;
    }

    /// Replaces the particles with `particles` (up to the capacity); for benchmarks and tests.
    pub fn load_particles(&mut self, ctx: &GpuContext, particles: &[Particle]) {
        let n = particles.len().min(self.cfg.capacity as usize);
        ctx.queue.write_buffer(
            &self.particles[self.live],
            0,
            bytemuck::cast_slice(&particles[..n]),
        );
        let next_id = particles[..n].iter().map(|p| p.id + 1).max().unwrap_or(0);
        let control = Control {
            count: n as u32,
            next_id,
            ..Default::default()
        };
        ctx.queue
            .write_buffer(&self.control, 0, bytemuck::bytes_of(&control));
        self.upload_emitters(ctx);
    }

    fn write_params(&self, ctx: &GpuContext, scene: &Scene, dt: f32) {
        // A deterministic per-step seed in (0, 1), as the seed's application updates RandomCB.
        let mut h = crate::graph::generate::SplitMix(u64::from(self.frame) ^ 0x005e_ed0f_ca5c);
        let random_seed = 0.05 + 0.9 * h.range(0.0, 1.0);
        let params = WaterParams {
            dims: scene.config().dims,
            window_first: scene.window_first(),
            wet_dims: scene.wetness_dims(),
            voxel_size: scene.voxel_size(),
            gravity: self.cfg.gravity,
            dt,
            time: self.time_s,
            random_seed,
            capacity: self.cfg.capacity,
            generation: self.generation,
            inject_count: self.inject,
            frame: self.frame,
            dry_per_step: self.cfg.dry_per_second * dt,
            wet_per_particle: self.cfg.wet_per_particle,
            pad: [0; 2],
        };
        ctx.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
    }

    /// Encodes one step of `dt` seconds (clamped to [0, 0.1]; non-finite counts as 0) into
    /// `enc`: simulation, wetness, and the droplet texture. Call [`Water::after_submit`] once
    /// the encoder is submitted (or use [`Water::step`]).
    pub fn encode_step(
        &mut self,
        ctx: &GpuContext,
        scene: &Scene,
        enc: &mut wgpu::CommandEncoder,
        dt: f32,
        timed: bool,
    ) {
        let dt = if dt.is_finite() {
            dt.clamp(0.0, 0.1)
        } else {
            0.0
        };
        self.write_params(ctx, scene, dt);
        let ts = self.timestamps.as_ref().filter(|_| timed);
        let bg = &self.sim_bg[self.live];
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("water begin"),
                timestamp_writes: ts.map(|t| t.begin(0)),
            });
            pass.set_pipeline(&self.begin);
            pass.set_bind_group(0, bg, &[]);
            pass.set_bind_group(1, &self.args_bg, &[]);
            pass.dispatch_workgroups(1, 1, 1);
        }
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("water simulate"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.simulate);
            pass.set_bind_group(0, bg, &[]);
            pass.dispatch_workgroups_indirect(&self.args, 0);
        }
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("water finish"),
                timestamp_writes: ts.map(|t| t.end(0)),
            });
            pass.set_pipeline(&self.finish);
            pass.set_bind_group(0, bg, &[]);
            pass.set_bind_group(1, &self.args_bg, &[]);
            pass.dispatch_workgroups(1, 1, 1);
            pass.set_pipeline(&self.resolve);
            pass.set_bind_group(0, bg, &[]);
            let groups = self.wet_cells.div_ceil(WORKGROUP);
            let x = groups.min(32768);
            pass.dispatch_workgroups(x, groups.div_ceil(x), 1);
        }
        if let Some(t) = ts {
            t.resolve(enc, 0..1);
        }
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("water droplets"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &self.droplet_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.droplets);
            pass.set_bind_group(0, &self.droplet_bg, &[]);
            pass.draw(0..256 * 6, 0..1);
        }
        self.live = 1 - self.live;
        self.inject = 0;
        self.frame = self.frame.wrapping_add(1);
        self.time_s += dt;
    }

    /// Simulates one step of `dt` seconds and submits it. With `timed`, waits and returns the
    /// GPU time of the simulation and wetness passes in milliseconds (where the adapter has
    /// timestamp queries).
    pub fn step(&mut self, ctx: &GpuContext, scene: &Scene, dt: f32, timed: bool) -> Option<f64> {
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        self.encode_step(ctx, scene, &mut enc, dt, timed);
        ctx.queue.submit([enc.finish()]);
        let t = self.timestamps.as_ref().filter(|_| timed)?;
        t.read(ctx, "water timestamps")?.pair_ms(0)
    }

    /// Whether GPU timestamps are available.
    pub fn has_timestamps(&self) -> bool {
        self.timestamps.is_some()
    }

    /// The counters (reads 32 bytes back).
    pub fn stats(&self, ctx: &GpuContext) -> Result<WaterStats, GpuError> {
        let raw = read_buffer(ctx, &self.control, 0, 32, "water counters")?;
        let c: Control = bytemuck::pod_read_unaligned(&raw);
        Ok(WaterStats {
            particles: c.count,
            dropped: c.dropped,
            culled: c.culled,
            blocked_emitters: c.blocked,
            ids: c.next_id,
        })
    }

    /// The live particles read back.
    pub fn read_particles(&self, ctx: &GpuContext) -> Result<Vec<Particle>, GpuError> {
        let n = u64::from(self.stats(ctx)?.particles.min(self.cfg.capacity));
        let stride = std::mem::size_of::<Particle>() as u64;
        let raw = read_buffer(ctx, &self.particles[self.live], 0, n * stride, "particles")?;
        Ok(bytemuck::pod_collect_to_vec(&raw))
    }
}

impl Layer for Water {
    fn draw(&self, pass: &mut wgpu::RenderPass<'_>, frame: &wgpu::BindGroup) {
        pass.set_pipeline(&self.draw);
        pass.set_bind_group(0, frame, &[]);
        pass.set_bind_group(1, &self.render_bg[self.live], &[]);
        pass.draw_indirect(&self.args, 16);
    }
}

/// Emitter particles for a waterfall of `rate` particles per second.
fn emitters_for(rate: f32) -> u32 {
    ((rate / EMITTER_RATE).ceil() as u32).clamp(1, MAX_EMITTERS_PER_WATERFALL)
}

/// The scene's wetness volume read back (values in [0, 1], rows wrapped as the GPU keeps them).
pub fn read_wetness(ctx: &GpuContext, scene: &Scene) -> Result<Vec<f32>, GpuError> {
    let n: u64 = scene.wetness_dims().iter().map(|d| u64::from(*d)).product();
    let raw = read_buffer(ctx, scene.wetness_buffer(), 0, n * 4, "wetness")?;
    Ok(bytemuck::pod_collect_to_vec(&raw))
}
