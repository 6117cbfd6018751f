//! The workflows from a graph to a file through the GPU, shared by the command line and the
//! editor: the graph's scene built and its mesh or density volume written out
//! ([`bake_to_file`], slab by slab when the scene is larger than the GPU memory allowed:
//! [`slabs`]), or a lit picture after the water and the swarm have run
//! ([`render_to_png`], from the graph's own camera unless [`View`] says otherwise), or the
//! gallery of every shipped preset and the application icon ([`gallery`]). `gpu` computes,
//! `export` encodes; this module joins the two. What can
//! be checked without the GPU (the output's extension and folder, [`check_output`]) is checked
//! before any GPU work; every allocation runs inside the GPU's error scopes
//! ([`crate::gpu::GpuContext::guarded`]), so a refusal is a [`BakeError`], never a panic.

pub mod slabs;

use crate::compile::{shaders::ShaderLibrary, CompiledGraph};
use crate::export::{check_png, write_mesh, write_png, ExportError, MeshStream, VolumeFile};
use crate::export::{MeshFormat, MeshSource, VolumeFormat};
use crate::gpu::swarm::Swarm;
use crate::gpu::water::{Water, WaterConfig};
use crate::gpu::{
    Camera, GpuContext, Layer, MeshStats, Quality, RenderTarget, Scene, SceneConfig, STEP_S,
};
use crate::graph::Graph;
use crate::nodes::NodeRegistry;
use slabs::{Progress, SlabPlan};
use std::path::Path;

/// A bake or a picture could not be made.
#[derive(Debug, thiserror::Error)]
pub enum BakeError {
    /// The graph did not compile.
    #[error(transparent)]
    Compile(#[from] crate::compile::CompileError),
    /// The GPU refused or failed a stage.
    #[error(transparent)]
    Gpu(#[from] crate::gpu::GpuError),
    /// The file could not be encoded or written.
    #[error(transparent)]
    Export(#[from] ExportError),
    /// The volume cannot be cut into slabs that fit.
    #[error("{0}")]
    Slab(String),
    /// The bake was stopped before its file was written (nothing was left behind).
    #[error("stopped: no file was written")]
    Cancelled,
    /// The output path cannot take the file (checked before any GPU work).
    #[error("cannot write {path}: {reason}")]
    Output {
        /// The path given.
        path: String,
        /// Why not, in words (the OS error's text included).
        reason: String,
    },
}

/// Checks that a new file can be written at `path` before the GPU starts: it is not a folder,
/// its folder exists, is a folder and takes new files (a probe file is made there and removed;
/// the file itself is written atomically beside it later, the same way).
pub fn check_writable(path: &Path) -> Result<(), BakeError> {
    let fail = |reason: String| BakeError::Output {
        path: path.display().to_string(),
        reason,
    };
    if path.is_dir() {
        return Err(fail("a folder of that name is in the way".into()));
    }
    let name = path
        .file_name()
        .ok_or_else(|| fail("the path names no file".into()))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    match std::fs::metadata(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(fail(format!("its folder {} does not exist", dir.display())));
        }
        Err(e) => {
            return Err(fail(format!(
                "its folder {} cannot be read: {e}",
                dir.display()
            )))
        }
        Ok(m) if !m.is_dir() => {
            return Err(fail(format!("{} is not a folder", dir.display())));
        }
        Ok(_) => {}
    }
    let probe = dir.join(format!(
        ".{}.{}.probe",
        name.to_string_lossy(),
        std::process::id()
    ));
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(f) => {
            drop(f);
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(fail(format!(
            "its folder {} takes no new files: {e}",
            dir.display()
        ))),
    }
}

/// What a command writes, for [`check_output`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    /// A mesh or volume file ([`bake_to_file`]).
    Bake(BakeKind),
    /// A PNG picture ([`render_to_png`]).
    Picture,
}

/// Everything about an output path that needs no GPU: the extension names a format of `what`,
/// and the file can be written ([`check_writable`]). Call it before any GPU work.
pub fn check_output(path: &Path, what: Output) -> Result<(), BakeError> {
    match what {
        Output::Bake(kind) => kind.check(path)?,
        Output::Picture => check_png(path)?,
    }
    check_writable(path)
}

/// A compiled graph on its way to the GPU: what [`bake_to_file`] and [`render_to_png`] build
/// their scene from.
#[derive(Debug, Clone)]
pub struct Bake {
    /// The compiled graph.
    pub compiled: CompiledGraph,
    /// The shader library its stages import.
    pub shaders: ShaderLibrary,
    /// Its parameter buffer.
    pub params: Vec<[f32; 4]>,
    /// Volume dims and buffer sizes.
    pub config: SceneConfig,
    /// Names the graph's file in the header of what is written.
    pub source: String,
    /// GPU memory a bake may take, in bytes ([`bake_to_file`] cuts the volume into slabs to
    /// stay within it); `None`: the adapter's budget
    /// ([`crate::gpu::MemoryBudget::for_adapter`]).
    pub max_gpu_memory: Option<u64>,
    /// Slices per slab, whatever the memory (for tests and measurements); `None`: as deep as
    /// the memory allows.
    pub slab_rows: Option<u32>,
}

impl Bake {
    /// Compiles `graph` for a scene of its own `settings.dims`; `source` names its file.
    pub fn new(
        graph: &Graph,
        reg: &NodeRegistry,
        shaders: &ShaderLibrary,
        source: &str,
    ) -> Result<Self, BakeError> {
        let compiled = crate::compile::compile(graph, reg, shaders)?;
        let params = compiled.layout.fill(graph, reg, 0.0);
        Ok(Bake {
            compiled,
            shaders: shaders.clone(),
            params,
            config: SceneConfig::new(graph.settings.dims),
            source: source.into(),
            max_gpu_memory: None,
            slab_rows: None,
        })
    }

    /// The scene (checked against the adapter's limits and memory budget first).
    fn scene(&self, ctx: &GpuContext) -> Result<Scene, BakeError> {
        Ok(Scene::new(
            ctx,
            &self.compiled,
            &self.shaders,
            self.config.clone(),
            &self.params,
        )?)
    }
}

/// What [`bake_to_file`] writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BakeKind {
    /// The GPU mesh read back and welded (.glb, .obj, .ply).
    Mesh,
    /// The density volume (.npy, .vti).
    Volume,
}

impl BakeKind {
    /// Checks that `path`'s extension names a format of this kind (cheap: call it before the
    /// GPU starts).
    pub fn check(self, path: &Path) -> Result<(), BakeError> {
        match self {
            BakeKind::Mesh => MeshFormat::from_path(path).map(drop),
            BakeKind::Volume => VolumeFormat::from_path(path).map(drop),
        }
        .map_err(BakeError::from)
    }
}

/// What [`bake_to_file`] wrote.
#[derive(Debug, Clone)]
pub enum Baked {
    /// A mesh file.
    Mesh {
        /// Triangles written.
        triangles: usize,
        /// Vertices after welding.
        vertices: usize,
        /// The mesher's counts (an overflow means the mesh was cut: raise the capacity).
        stats: MeshStats,
        /// Slabs the volume was baked in (1: in one piece).
        slabs: usize,
        /// Things the user should know (occlusion approximate near slab seams).
        notes: Vec<String>,
    },
    /// A volume file.
    Volume {
        /// Samples along X, Y, Z.
        dims: [u32; 3],
        /// Slabs the volume was baked in (1: in one piece).
        slabs: usize,
    },
}

/// What watches a bake: told how far it has come after each slab, and asked whether to stop
/// (Ctrl+C on the command line). `()` watches nothing and never stops.
pub trait Watch {
    /// After each slab.
    fn progress(&mut self, _progress: &Progress) {}
    /// Whether to stop now, leaving no file.
    fn cancelled(&self) -> bool {
        false
    }
}

impl Watch for () {}

/// Builds the graph's scene on the GPU and writes its mesh or density volume to `path`, in the
/// format the extension names: in one piece when the scene fits the GPU memory allowed
/// ([`Bake::max_gpu_memory`]), else slab by slab ([`slabs`]), streaming to the file either
/// way. Nothing is left behind on an error or when `watch` stops it.
pub fn bake_to_file(
    ctx: &GpuContext,
    bake: &Bake,
    kind: BakeKind,
    path: &Path,
    watch: &mut dyn Watch,
) -> Result<Baked, BakeError> {
    check_output(path, Output::Bake(kind))?;
    let budget = match bake.max_gpu_memory {
        Some(bytes) => crate::gpu::MemoryBudget {
            bytes,
            source: "--max-gpu-memory".into(),
        },
        None => bake.config.budget(&ctx.info)?,
    };
    let mesh = kind == BakeKind::Mesh;
    let mut plan = SlabPlan::within(ctx, &bake.config, &budget, bake.slab_rows, mesh)?;
    let generator = crate::compile::export::header(&bake.compiled, &bake.source);
    if !mesh {
        return bake_volume(ctx, bake, &plan, path, &generator, watch);
    }
    loop {
        let (mesh, stats) = bake_mesh(ctx, bake, &plan, path, watch)?;
        let rows = plan.config.dims[1];
        let thinner = rows * 2 / 3;
        // A slab's mesh outgrew the memory left beside its volumes: thinner slabs leave more.
        if stats.overflowed_chunks > 0 && bake.slab_rows.is_none() && plan.steps.len() > 1 {
            if let Ok(p) = SlabPlan::within(ctx, &bake.config, &budget, Some(thinner), true) {
                log::info!(
                    "the mesh of slabs of {rows} slices outgrew the memory left; again in slabs of {thinner}"
                );
                plan = p;
                continue;
            }
        }
        write_mesh(path, &mesh, &generator)?;
        return Ok(Baked::Mesh {
            triangles: mesh.triangles() as usize,
            vertices: mesh.vertex_count() as usize,
            stats,
            slabs: plan.steps.len(),
            notes: plan.note().into_iter().collect(),
        });
    }
}

/// The scene of `plan`'s slabs, at its first step.
fn slab_scene(ctx: &GpuContext, bake: &Bake, plan: &SlabPlan) -> Result<Scene, BakeError> {
    log::info!(
        "baking in {} slab(s) of {} slices, {} slices of margin",
        plan.steps.len(),
        plan.config.dims[1],
        plan.margin
    );
    Ok(Scene::new(
        ctx,
        &bake.compiled,
        &bake.shaders,
        plan.config.clone(),
        &bake.params,
    )?)
}

/// The mesh of every step of `plan`, welded into scratch files beside `path`, and the
/// mesher's counts.
fn bake_mesh(
    ctx: &GpuContext,
    bake: &Bake,
    plan: &SlabPlan,
    path: &Path,
    watch: &mut dyn Watch,
) -> Result<(crate::export::SpilledMesh, MeshStats), BakeError> {
    let mut scene = slab_scene(ctx, bake, plan)?;
    let voxel = scene.voxel_size();
    let mut stream = MeshStream::beside(path)?;
    let mut stats = MeshStats::default();
    for (i, step) in plan.steps.iter().enumerate() {
        if scene.window_first() != step.first {
            scene.scroll_to(ctx, step.first);
        }
        let chunks = scene.read_chunks(ctx, step.chunks.clone())?;
        for (j, (soup, needed)) in step.chunks.clone().zip(chunks) {
            stats.vertices += soup.len() as u64;
            stats.needed += needed;
            stats.overflowed_chunks += u32::from(needed > soup.len() as u64);
            // The next chunk's lowest corners lie on its first slice; half a cell below it
            // nothing is shared any more.
            let seam = (j + 1) * i64::from(plan.config.chunk_rows);
            stream.push_chunk(&soup, (seam as f32 - 0.5) * voxel)?;
        }
        plan.after_step(i, watch)?;
    }
    stats.capacity = scene.mesh_stats(ctx)?.capacity;
    ctx.healthy()?;
    Ok((stream.finish()?, stats))
}

/// The density of every step of `plan`, written to `path` slab by slab.
fn bake_volume(
    ctx: &GpuContext,
    bake: &Bake,
    plan: &SlabPlan,
    path: &Path,
    generator: &str,
    watch: &mut dyn Watch,
) -> Result<Baked, BakeError> {
    let mut scene = slab_scene(ctx, bake, plan)?;
    let dims = bake.config.dims;
    let (lo, _) = bake.config.bounds();
    let mut file = VolumeFile::create(path, dims, lo.to_array(), scene.voxel_size(), generator)?;
    for (i, step) in plan.steps.iter().enumerate() {
        // The new scene generated its first window already.
        if scene.window_first() != step.first {
            scene.generate_density_at(ctx, step.first);
        }
        let slab = scene.read_density(ctx)?;
        let y0 = (step.first - plan.first) as u32;
        file.write_slices(y0, (step.slices.start - step.first) as u32, &slab)?;
        plan.after_step(i, watch)?;
    }
    ctx.healthy()?;
    file.finish()?;
    Ok(Baked::Volume {
        dims,
        slabs: plan.steps.len(),
    })
}

/// The warning for a mesh that needed more vertices than its buffers hold, if it did.
pub fn overflow_note(stats: &MeshStats) -> Option<String> {
    (stats.overflowed_chunks > 0).then(|| {
        format!(
            "the mesh needed {} vertices but {} chunk(s) overflowed the capacity of {}; {} drawn (raise --vertex-capacity)",
            stats.needed, stats.overflowed_chunks, stats.capacity, stats.vertices
        )
    })
}

/// A picture for [`render_to_png`].
#[derive(Debug, Clone)]
pub struct Picture {
    /// Width and height in pixels.
    pub size: [u32; 2],
    /// Shading quality.
    pub quality: Quality,
    /// Simulation steps of [`STEP_S`] before the picture (water flows, rock gets wet,
    /// dragonflies fly, time moves).
    pub steps: u32,
    /// Whether the graph's waterfalls run.
    pub water: bool,
    /// Whether the dragonfly swarm flies.
    pub swarm: bool,
    /// Where it is seen from.
    pub view: View,
}

/// Where a picture is seen from: the graph's own camera (`camera` in its file), or a view that
/// frames the volume when it has none or `framing` is set; each field given replaces that one
/// of the camera.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct View {
    /// Frame the volume, ignoring the graph's own camera.
    pub framing: bool,
    /// The point looked at.
    pub target: Option<[f32; 3]>,
    /// Angle about +Y, radians.
    pub yaw: Option<f32>,
    /// Angle above the horizon, radians.
    pub pitch: Option<f32>,
    /// Distance from the target, world units.
    pub distance: Option<f32>,
    /// A cut-away: the axis (0 X, 1 Y, 2 Z) and where the plane crosses it, 0 to 1 across
    /// the volume; what lies between the plane and the camera is not drawn.
    pub cut: Option<(usize, f32)>,
}

impl View {
    /// The camera for `graph` drawn in `scene`.
    pub fn camera(&self, graph: &Graph, scene: &Scene) -> Camera {
        let mut camera = match (&graph.camera, self.framing) {
            (Some(v), false) => Camera::from_view(v),
            _ => scene.framing_camera(),
        };
        if let Some(t) = self.target {
            camera.target = t.into();
        }
        camera.yaw = self.yaw.unwrap_or(camera.yaw);
        if let Some(p) = self.pitch {
            camera.pitch = p.clamp(
                -crate::graph::MAX_CAMERA_PITCH_RAD,
                crate::graph::MAX_CAMERA_PITCH_RAD,
            );
        }
        if let Some(d) = self.distance {
            camera.distance = d.clamp(1e-3, crate::graph::MAX_CAMERA_DISTANCE);
        }
        camera
    }
}

/// What [`render_to_png`] drew.
#[derive(Debug, Clone)]
pub struct Rendered {
    /// The mesher's counts.
    pub mesh: MeshStats,
    /// Water particles alive in the picture.
    pub particles: u32,
    /// Dragonflies in the picture.
    pub dragonflies: u32,
    /// Things the user should know (waterfalls clamped or inside rock, a mesh cut short).
    pub notes: Vec<String>,
}

/// Builds the graph's scene, runs its water and swarm for `picture.steps`, and writes a lit
/// picture from `picture.view` to `path` (.png).
pub fn render_to_png(
    ctx: &GpuContext,
    bake: &Bake,
    graph: &Graph,
    picture: &Picture,
    path: &Path,
) -> Result<Rendered, BakeError> {
    check_output(path, Output::Picture)?;
    let (img, rendered) = render_image(ctx, bake, graph, picture)?;
    write_png(path, &img)?;
    Ok(rendered)
}

/// [`render_to_png`] without the file: the picture itself.
pub fn render_image(
    ctx: &GpuContext,
    bake: &Bake,
    graph: &Graph,
    picture: &Picture,
) -> Result<(image::RgbaImage, Rendered), BakeError> {
    RenderTarget::check_size(&ctx.device.limits(), picture.size)?;
    let mut scene = bake.scene(ctx)?;
    scene.quality = picture.quality;
    scene.cut = picture
        .view
        .cut
        .map(|(axis, at)| crate::gpu::Cut::across(axis, at, scene.bounds()));
    let target = RenderTarget::new(ctx, picture.size)?;
    let camera = picture.view.camera(graph, &scene);
    let mut notes = Vec::new();
    let water = if picture.water {
        let mut w = ctx.guarded("the water", || {
            Water::new(ctx, &scene, &bake.shaders, WaterConfig::default())
        })?;
        notes.extend(w.set_waterfalls(ctx, &scene, &graph.waterfalls));
        if !w.waterfalls().is_empty() {
            let vol = scene.read_density(ctx)?;
            for (i, f) in w.waterfalls().iter().enumerate() {
                if crate::volume::inside_rock(&vol, f.position.into()) {
                    notes.push(format!(
                        "waterfall {i} at {:?} is inside rock: it makes no water until the rock moves away",
                        f.position
                    ));
                }
            }
        }
        for _ in 0..picture.steps {
            w.step(ctx, &scene, STEP_S, false);
        }
        scene.time_s = w.time_s();
        Some(w)
    } else {
        scene.time_s = picture.steps as f32 * STEP_S;
        None
    };
    let settings = graph.swarm_or_default();
    let swarm = if picture.swarm && settings.count > 0 {
        let mut swarm = ctx.guarded("the dragonfly swarm", || {
            Swarm::new(ctx, &bake.shaders, &scene, &settings)
        })?;
        swarm.run(ctx, &scene, picture.steps, STEP_S);
        Some(swarm)
    } else {
        None
    };
    let mut layers: Vec<&dyn Layer> = water.iter().map(|w| w as &dyn Layer).collect();
    layers.extend(swarm.iter().map(|s| s as &dyn Layer));
    let img = target.render_image_layers(ctx, &scene, &camera, &layers)?;
    let mesh = scene.mesh_stats(ctx)?;
    notes.extend(overflow_note(&mesh));
    ctx.healthy()?;
    let particles = match &water {
        Some(w) => w.stats(ctx)?.particles,
        None => 0,
    };
    let rendered = Rendered {
        mesh,
        particles,
        dragonflies: swarm.as_ref().map_or(0, Swarm::count),
        notes,
    };
    Ok((img, rendered))
}

/// Width and height of the application icon.
pub const ICON_SIZE_PX: u32 = 256;
/// The preset the icon shows.
pub const ICON_PRESET: &str = "cascades";

/// One picture [`gallery`] wrote.
#[derive(Debug, Clone)]
pub struct GalleryPicture {
    /// The preset's name (file stem).
    pub name: String,
    /// The file written.
    pub path: std::path::PathBuf,
    /// What the render reported.
    pub rendered: Rendered,
}

/// Renders every shipped preset (`lib.rs`'s [`crate::preset_names`]) from its own default
/// camera at `size` into `dir/<name>.png`, and the application icon ([`icon_from`]) from the
/// [`ICON_PRESET`] into `icon` when given. `dir` must exist. Each picture goes through
/// [`render_image`] with `picture`'s quality, steps, water and swarm (its size and view are
/// replaced).
pub fn gallery(
    ctx: &GpuContext,
    lib: &crate::Library,
    dir: &Path,
    icon: Option<&Path>,
    picture: &Picture,
) -> Result<Vec<GalleryPicture>, GalleryError> {
    let mut out = Vec::new();
    let names = crate::preset_names();
    for name in &names {
        let path = dir.join(format!("{name}.png"));
        check_output(&path, Output::Picture).map_err(|e| GalleryError::new(name, e))?;
        let (graph, bake) = preset_bake(lib, name)?;
        let (img, rendered) =
            render_image(ctx, &bake, &graph, picture).map_err(|e| GalleryError::new(name, e))?;
        write_small_png(&path, &img).map_err(|message| GalleryError {
            name: name.clone(),
            message,
        })?;
        if let (Some(icon), true) = (icon, name == ICON_PRESET) {
            let square = Picture {
                size: [ICON_SIZE_PX * 2; 2],
                ..picture.clone()
            };
            let (big, _) = render_image(ctx, &bake, &graph, &square)
                .map_err(|e| GalleryError::new(name, e))?;
            write_png(icon, &icon_from(&big)).map_err(|e| GalleryError::new(name, e.into()))?;
        }
        out.push(GalleryPicture {
            name: name.clone(),
            path,
            rendered,
        });
    }
    Ok(out)
}

/// Writes an opaque picture as a small PNG (RGB, the encoder's best compression), as pictures
/// committed to the repository want.
fn write_small_png(path: &Path, img: &image::RgbaImage) -> Result<(), String> {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    use image::ImageEncoder as _;
    let rgb = image::DynamicImage::ImageRgba8(img.clone()).to_rgb8();
    let mut bytes = Vec::new();
    PngEncoder::new_with_quality(&mut bytes, CompressionType::Best, FilterType::Adaptive)
        .write_image(
            rgb.as_raw(),
            rgb.width(),
            rgb.height(),
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| e.to_string())?;
    crate::files::write_atomic(path, &bytes)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// The preset `name` loaded and compiled for a picture.
fn preset_bake(lib: &crate::Library, name: &str) -> Result<(Graph, Bake), GalleryError> {
    let arg = crate::preset_arg(name);
    let graph = crate::load_graph(&arg).map_err(|e| GalleryError {
        name: name.into(),
        message: e.to_string(),
    })?;
    let bake = Bake::new(&graph, &lib.nodes, &lib.shaders, &arg.display().to_string())
        .map_err(|e| GalleryError::new(name, e))?;
    Ok((graph, bake))
}

/// The application icon from a square picture: scaled to [`ICON_SIZE_PX`] and given round
/// corners (transparent outside), so it sits well in a task bar.
pub fn icon_from(picture: &image::RgbaImage) -> image::RgbaImage {
    let n = ICON_SIZE_PX;
    let mut icon = image::imageops::resize(picture, n, n, image::imageops::FilterType::Triangle);
    let radius = n as f32 * 0.18;
    for (x, y, p) in icon.enumerate_pixels_mut() {
        // Distance outside the rounded square, in pixels (negative inside).
        let (fx, fy) = (x as f32 + 0.5, y as f32 + 0.5);
        let cx = fx.clamp(radius, n as f32 - radius);
        let cy = fy.clamp(radius, n as f32 - radius);
        let outside = ((fx - cx).powi(2) + (fy - cy).powi(2)).sqrt() - radius;
        let coverage = (0.5 - outside).clamp(0.0, 1.0);
        p.0[3] = (f32::from(p.0[3]) * coverage).round() as u8;
    }
    icon
}

/// A preset of [`gallery`] could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("preset {name}: {message}")]
pub struct GalleryError {
    /// The preset.
    pub name: String,
    /// What went wrong, in words.
    pub message: String,
}

impl GalleryError {
    fn new(name: &str, e: BakeError) -> Self {
        GalleryError {
            name: name.into(),
            message: e.to_string(),
        }
    }
}
