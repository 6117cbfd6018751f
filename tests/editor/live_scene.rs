//! The preview's live scene without a window: built on the headless adapter from plain inputs,
//! updated, and brought up to date with a param edit and with recompiles (whose pipelines are
//! built while frames go on: a newer one wins, a failed one keeps the last good pipelines). And
//! the layering that makes that possible: the live scene knows no egui, the document state no
//! GPU.

use super::*;
use cascades::editor::live_scene::{self, FrameInputs, GraphInputs, LayerInputs, LiveScene};
use cascades::gpu::{Camera, GpuContext, Scene, SceneConfig};
use cascades::graph::Command;

/// The mesh as bytes, to tell two meshes apart.
fn mesh_bytes(live: &LiveScene) -> Vec<u8> {
    let scene: &Scene = live.scene().expect("a scene");
    let mesh = scene.read_mesh(live.ctx()).expect("the mesh reads back");
    bytemuck::cast_slice(&mesh).to_vec()
}

#[test]
fn the_live_scene_meshes_the_default_graph_and_follows_a_param_edit() {
    let reg = registry();
    let lib = shaders();
    let mut g = graph::load(&root().join("graphs").join("cascades.ron")).unwrap();
    let compiled = cascades::compile::compile(&g, &reg, &lib).unwrap();
    let ctx = GpuContext::headless().expect("a headless adapter (lavapipe)");
    let mut live = LiveScene::new(ctx);
    let size_px = [64, 48];
    let camera = Camera::framing(glam::Vec3::splat(-1.0), glam::Vec3::splat(1.0));
    let frame = FrameInputs {
        camera,
        step_dt_s: None,
        show_swarm: false,
        others_busy: false,
        reset_water: false,
        cut: None,
    };
    let swarm = g.swarm_or_default();
    let draft = live_scene::draft_config(g.settings.dims);
    let update = |live: &mut LiveScene, params: &[[f32; 4]], params_revision: u64| {
        let graph = GraphInputs {
            compiled: &compiled,
            compiled_revision: 1,
            shaders: &lib,
            params,
            params_revision,
            config: draft.clone(),
            dragging: false,
        };
        let layers = LayerInputs {
            shaders: &lib,
            waterfalls: &[],
            waterfalls_revision: 1,
            swarm: swarm.clone(),
            swarm_revision: 1,
        };
        let out = live.update(&graph, &layers, &frame, size_px);
        assert!(out.errors.is_empty(), "{:?}", out.errors);
        out
    };

    let params = compiled.layout.fill(&g, &reg, 0.0);
    let out = update(&mut live, &params, 1);
    assert!(out.new_scene);
    assert_eq!(live.config().map(|c| c.dims), Some([49, 130, 49]));
    assert!(live.stats.triangles > 1000, "{:?}", live.stats);
    assert_eq!(live.stats.renders, 1, "a picture was rendered");
    assert_eq!(live.target().map(|t| t.size), Some(size_px));
    let picture = live.picture(&camera, size_px, false).unwrap().unwrap();
    let first = picture.get_pixel(0, 0);
    assert!(
        picture.pixels().any(|p| p != first),
        "the picture shows something"
    );
    let before = mesh_bytes(&live);

    // Nothing changed: no rebuild, no new picture.
    let rebuilds = live.stats.rebuilds;
    update(&mut live, &params, 1);
    assert_eq!(live.stats.rebuilds, rebuilds);
    assert_eq!(live.stats.renders, 1);

    // A param edit: the buffer is rewritten and the stages re-run, with the same pipelines.
    g.apply(Command::SetParam {
        node: NodeId(4),
        name: "strength".into(),
        value: Some(ParamValue::Scalar(1.0)),
    })
    .unwrap();
    let params = compiled.layout.fill(&g, &reg, 0.0);
    let builds = live.stats.pipeline_builds;
    let out = update(&mut live, &params, 2);
    assert!(!out.new_scene);
    assert_eq!(live.stats.rebuilds, rebuilds + 1);
    assert_eq!(live.stats.pipeline_builds, builds);
    assert_eq!(live.stats.renders, 2);
    assert!(!live.busy());
    assert_ne!(mesh_bytes(&live), before, "the mesh follows the param");
}

/// The default graph compiled, for the device-loss tests.
struct Rock {
    graph: Graph,
    compiled: cascades::compile::CompiledGraph,
    params: Vec<[f32; 4]>,
    lib: cascades::compile::shaders::ShaderLibrary,
}

impl Rock {
    fn default_graph() -> Rock {
        let reg = registry();
        let lib = shaders();
        let graph = graph::load(&root().join("graphs").join("cascades.ron")).unwrap();
        let compiled = cascades::compile::compile(&graph, &reg, &lib).unwrap();
        let params = compiled.layout.fill(&graph, &reg, 0.0);
        Rock {
            graph,
            compiled,
            params,
            lib,
        }
    }

    /// One update of `live` with a still camera and no layers, at `config`.
    fn update(&self, live: &mut LiveScene, config: SceneConfig) -> live_scene::Outcome {
        let graph = GraphInputs {
            compiled: &self.compiled,
            compiled_revision: 1,
            shaders: &self.lib,
            params: &self.params,
            params_revision: 1,
            config,
            dragging: false,
        };
        let layers = LayerInputs {
            shaders: &self.lib,
            waterfalls: &[],
            waterfalls_revision: 1,
            swarm: self.graph.swarm_or_default(),
            swarm_revision: 1,
        };
        let frame = FrameInputs {
            camera: Camera::framing(glam::Vec3::splat(-1.0), glam::Vec3::splat(1.0)),
            step_dt_s: None,
            show_swarm: false,
            others_busy: false,
            reset_water: false,
            cut: None,
        };
        live.update(&graph, &layers, &frame, [48, 32])
    }
}

#[test]
fn a_lost_device_is_reported_and_the_scene_comes_back_on_a_new_one() {
    let rock = Rock::default_graph();
    let unchanged = rock.graph.clone();
    let mut live = LiveScene::new(GpuContext::headless().expect("a headless adapter (lavapipe)"));
    let out = rock.update(
        &mut live,
        live_scene::draft_config(cascades::graph::DEFAULT_DIMS),
    );
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    assert!(live.stats.triangles > 1000, "{:?}", live.stats);

    // The device goes away mid-session (as after a driver reset).
    live.ctx().device.destroy();
    let out = rock.update(
        &mut live,
        live_scene::draft_config(cascades::graph::DEFAULT_DIMS),
    );
    let note = out.device_lost.clone().expect("the loss is reported");
    assert!(
        note.starts_with("GPU device lost: ") && note.ends_with("recreating the preview…"),
        "{note}"
    );
    assert!(
        out.errors.iter().any(|e| e.to_string().contains(&note)),
        "the status line hears of it: {:?}",
        out.errors
    );
    assert!(live.scene().is_none() && live.target().is_none() && live.water().is_none());
    assert!(
        live.device_lost() && live.busy(),
        "a new device is on its way"
    );

    // The next update makes a new device and the scene again, from the same inputs.
    let rebuilds = live.stats.rebuilds;
    let out = rock.update(
        &mut live,
        live_scene::draft_config(cascades::graph::DEFAULT_DIMS),
    );
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    assert!(out.new_scene && out.device_lost.is_none());
    assert!(!live.device_lost() && !live.busy());
    assert_eq!(live.stats.device_resets, 1);
    assert_eq!(live.stats.rebuilds, rebuilds + 1);
    assert!(live.ctx().lost().is_none(), "a new device");
    let mesh = live.scene().unwrap().mesh_stats(live.ctx()).unwrap();
    assert!(mesh.triangles() > 1000, "the rock is back: {mesh:?}");
    let picture = live
        .read_picture()
        .expect("a target")
        .expect("it reads back");
    let corner = picture.get_pixel(0, 0);
    assert!(picture.pixels().any(|p| p != corner), "a picture again");
    assert_eq!(rock.graph, unchanged, "the graph is the caller's");

    // Nothing left over: the next update is quiet.
    let out = rock.update(
        &mut live,
        live_scene::draft_config(cascades::graph::DEFAULT_DIMS),
    );
    assert!(out.errors.is_empty() && out.device_lost.is_none() && !out.new_scene);
}

#[test]
fn a_volume_too_large_for_the_adapter_is_a_message_and_is_not_retried_every_frame() {
    let rock = Rock::default_graph();
    let mut live = LiveScene::new(GpuContext::headless().expect("a headless adapter (lavapipe)"));
    // Wider than any adapter's 3D textures: the scene's allocations fail.
    let absurd = SceneConfig::new([1 << 17, 8, 8]);
    let out = rock.update(&mut live, absurd.clone());
    assert!(live.scene().is_none());
    let message = out
        .errors
        .first()
        .map(ToString::to_string)
        .expect("a message, not a panic");
    assert!(message.starts_with("preview"), "{message}");
    // The same inputs are not tried again (no message every frame).
    let out = rock.update(&mut live, absurd);
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    // A volume that fits works on the same device.
    let out = rock.update(
        &mut live,
        live_scene::draft_config(cascades::graph::DEFAULT_DIMS),
    );
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    assert!(out.new_scene && live.stats.triangles > 1000);
}

#[test]
fn gpu_errors_outside_a_scope_are_recorded_not_panics_and_scopes_catch_allocations() {
    let ctx = GpuContext::headless().expect("a headless adapter (lavapipe)");
    let too_big = ctx.device.limits().max_buffer_size.saturating_add(4);
    let buffer = |ctx: &GpuContext| {
        ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("too big"),
            size: too_big,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        })
    };
    let caught = ctx.guarded("a huge buffer", || Ok(buffer(&ctx)));
    let e = caught.expect_err("the scope catches it");
    assert!(e.to_string().starts_with("a huge buffer: "), "{e}");
    assert_eq!(ctx.error_count(), 0, "a caught error is not uncaptured");

    // Outside any scope: logged and recorded instead of wgpu's default panic.
    let _lost_cause = buffer(&ctx);
    assert_eq!(ctx.error_count(), 1);
    let errors = ctx.take_errors();
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert!(
        errors[0].to_string().starts_with("GPU error: "),
        "{}",
        errors[0]
    );
    assert!(ctx.take_errors().is_empty(), "taken once");
    assert!(ctx.lost().is_none());
}

/// The code of a source file under `src/editor/`, without its comments.
fn code(file: &str) -> String {
    let text = std::fs::read_to_string(root().join("src").join("editor").join(file)).unwrap();
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn the_live_scene_knows_no_egui_and_the_document_state_no_gpu() {
    let live = code("live_scene.rs");
    for word in ["egui", "eframe"] {
        assert!(!live.contains(word), "live_scene.rs uses {word}");
    }
    for file in ["state.rs", "error.rs", "files.rs"] {
        let text = code(file);
        for word in ["crate::gpu", "egui", "eframe", "wgpu"] {
            assert!(!text.contains(word), "{file} uses {word}");
        }
    }
}

/// One compiled graph as the editor's state hands it to the live scene: the code, its params
/// and their revisions.
struct Revision {
    compiled: cascades::compile::CompiledGraph,
    params: Vec<[f32; 4]>,
    revision: u64,
    params_revision: u64,
    /// Whether the edit is a dragged slider's ([`GraphInputs::dragging`]).
    dragging: bool,
}

/// The small graph's versions on a small volume, and frames of a live scene that shows them.
struct Edits {
    reg: cascades::nodes::NodeRegistry,
    lib: cascades::compile::shaders::ShaderLibrary,
    config: SceneConfig,
}

impl Edits {
    fn new() -> Edits {
        Edits {
            reg: registry(),
            lib: shaders(),
            config: SceneConfig::new([33, 33, 33]),
        }
    }

    fn revision(&self, g: &Graph, revision: u64, params_revision: u64) -> Revision {
        let compiled = cascades::compile::compile(g, &self.reg, &self.lib).unwrap();
        let params = compiled.layout.fill(g, &self.reg, 0.0);
        Revision {
            compiled,
            params,
            revision,
            params_revision,
            dragging: false,
        }
    }

    /// The small graph (compiled revision 1) with the sphere's radius set: a param edit.
    fn radius_edit(&self, radius: f32, params_revision: u64) -> Revision {
        let mut g = small_graph();
        set(&mut g, SPHERE, "radius", radius);
        Revision {
            params_revision,
            ..self.revision(&g, 1, 1)
        }
    }

    /// [`Self::radius_edit`] while the slider is dragged.
    fn radius_drag(&self, radius: f32, params_revision: u64) -> Revision {
        Revision {
            dragging: true,
            ..self.radius_edit(radius, params_revision)
        }
    }

    /// What a live scene showing `r` is given.
    fn inputs<'a>(&'a self, r: &'a Revision) -> GraphInputs<'a> {
        GraphInputs {
            compiled: &r.compiled,
            compiled_revision: r.revision,
            shaders: &self.lib,
            params: &r.params,
            params_revision: r.params_revision,
            config: self.config.clone(),
            dragging: r.dragging,
        }
    }

    /// One frame showing `r`.
    fn frame(&self, live: &mut LiveScene, r: &Revision) -> live_scene::Outcome {
        self.frame_at(live, r, [32, 24])
    }

    /// [`Self::frame`] with a picture of `size_px`.
    fn frame_at(
        &self,
        live: &mut LiveScene,
        r: &Revision,
        size_px: [u32; 2],
    ) -> live_scene::Outcome {
        let camera = Camera::framing(glam::Vec3::splat(-1.0), glam::Vec3::splat(1.0));
        self.frame_seen(live, r, size_px, camera)
    }

    /// [`Self::frame_at`] from `camera`.
    fn frame_seen(
        &self,
        live: &mut LiveScene,
        r: &Revision,
        size_px: [u32; 2],
        camera: Camera,
    ) -> live_scene::Outcome {
        let graph = self.inputs(r);
        let layers = LayerInputs {
            shaders: &self.lib,
            waterfalls: &[],
            waterfalls_revision: 1,
            // No swarm: only the rock matters here.
            swarm: cascades::graph::Swarm {
                count: 0,
                ..small_graph().swarm_or_default()
            },
            swarm_revision: 1,
        };
        let frame = FrameInputs {
            camera,
            step_dt_s: None,
            show_swarm: false,
            others_busy: false,
            reset_water: false,
            cut: None,
        };
        live.update(&graph, &layers, &frame, size_px)
    }

    /// [`Self::frame`] with the camera's target moved by `dy` along Y (the window roams).
    fn frame_looking(&self, live: &mut LiveScene, r: &Revision, dy: f32) -> live_scene::Outcome {
        let mut camera = Camera::framing(glam::Vec3::splat(-1.0), glam::Vec3::splat(1.0));
        camera.target.y += dy;
        self.frame_seen(live, r, [32, 24], camera)
    }

    /// Frames showing `r` until the live scene is idle, `each` looking at it after every frame;
    /// the errors they reported.
    fn until_idle(
        &self,
        live: &mut LiveScene,
        r: &Revision,
        mut each: impl FnMut(&LiveScene),
    ) -> Vec<String> {
        let start = std::time::Instant::now();
        let mut errors = Vec::new();
        loop {
            let out = self.frame(live, r);
            errors.extend(out.errors.iter().map(ToString::to_string));
            each(live);
            if !live.busy() {
                return errors;
            }
            assert!(start.elapsed().as_secs() < 300, "the pipelines never came");
            // Leave the build its core.
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
    }

    /// The density a fresh scene computes for `r`: what the live one must end up showing.
    fn fresh_density(&self, ctx: &GpuContext, r: &Revision) -> Vec<f32> {
        let mut live = LiveScene::new(ctx.clone());
        let out = self.frame(&mut live, r);
        assert!(out.new_scene && out.errors.is_empty(), "{:?}", out.errors);
        density(&live)
    }
}

fn density(live: &LiveScene) -> Vec<f32> {
    live.read_density()
        .expect("a scene")
        .expect("the density reads back")
        .data
}

/// The small graph with the Box feeding the Density Output instead of the Sphere: another
/// layout of params (three slots, not two).
fn boxed(mut g: Graph) -> Graph {
    g.connect(PortRef::new(BOX, "d"), PortRef::new(OUTPUT, "density"));
    g
}

fn set(g: &mut Graph, node: NodeId, name: &str, value: f32) {
    g.apply(Command::SetParam {
        node,
        name: name.into(),
        value: Some(ParamValue::Scalar(value)),
    })
    .unwrap();
}

/// On a software adapter a rebuild is spread over frames, each frame's pieces fitted in what
/// its UI left of the frame's budget, or in what the last picture took (a frame of a rebuild
/// draws none): before any picture, frames whose UI took all of the budget run one piece each,
/// so the same rebuild takes more of them; after a costly picture they run more again. Each
/// way it ends with the same density.
#[test]
fn frames_of_a_rebuild_fit_what_the_ui_left_or_the_last_picture_took() {
    let edits = Edits::new();
    let ctx = GpuContext::headless().expect("a headless adapter (lavapipe)");
    let sphere = edits.revision(&small_graph(), 1, 1);
    let edited = edits.radius_edit(0.5, 2);
    // Frames of the param edit's rebuild, each after a UI that took `ui_ms`, once the scene is
    // made and, with `picture`, a picture of that size drawn.
    let rebuild = |ui_ms: f64, picture: Option<[u32; 2]>| {
        let mut live = LiveScene::new(ctx.clone());
        live.progressive = true;
        let mut out = live_scene::Outcome::default();
        live.sync_graph(&edits.inputs(&sphere), 0.0, &mut out);
        assert!(out.new_scene && out.errors.is_empty(), "{:?}", out.errors);
        while live.busy() {
            live.sync_graph(&edits.inputs(&sphere), 0.0, &mut out);
        }
        if let Some(size) = picture {
            let out = edits.frame_at(&mut live, &sphere, size);
            assert!(out.errors.is_empty(), "{:?}", out.errors);
            assert!(live.stats.renders > 0);
        }
        let mut frames = 0;
        loop {
            let mut out = live_scene::Outcome::default();
            live.sync_graph(&edits.inputs(&edited), ui_ms, &mut out);
            assert!(out.errors.is_empty(), "{:?}", out.errors);
            frames += 1;
            if !live.busy() {
                return (frames, density(&live));
            }
            assert!(frames < 1000, "the rebuild never ended");
        }
    };
    let (roomy, roomy_density) = rebuild(0.0, None);
    let (full, full_density) = rebuild(1e3, None);
    let (pictured, pictured_density) = rebuild(1e3, Some([640, 360]));
    // 33 slices in bands of 4: at least 9 density and 9 lighting pieces, and the mesh.
    assert!(full >= 19, "one piece a frame: {full} frames");
    assert!(roomy < full, "{roomy} frames with room, {full} without");
    assert!(
        pictured < full,
        "{pictured} frames after a 640 x 360 picture, {full} before any"
    );
    assert_eq!(roomy_density, full_density);
    assert_eq!(pictured_density, full_density);
    assert_eq!(full_density, edits.fresh_density(&ctx, &edited));
}

/// The density of a fresh scene of `cfg` showing `r`.
fn fresh_scene_density(
    ctx: &GpuContext,
    edits: &Edits,
    r: &Revision,
    cfg: SceneConfig,
) -> Vec<f32> {
    let scene = Scene::new(ctx, &r.compiled, &edits.lib, cfg, &r.params).unwrap();
    scene.read_density(ctx).unwrap().data
}

fn coarse_density(live: &LiveScene) -> Vec<f32> {
    let coarse = live.coarse().expect("a coarse rock");
    coarse.read_density(live.ctx()).unwrap().data
}

/// A software adapter's live scene (rebuilds spread over frames) after its first frame, which
/// made the scene of the small graph (revision 1).
fn progressive_scene(edits: &Edits, ctx: &GpuContext) -> LiveScene {
    let mut live = LiveScene::new(ctx.clone());
    live.progressive = true;
    let sphere = edits.revision(&small_graph(), 1, 1);
    let out = edits.frame(&mut live, &sphere);
    assert!(out.new_scene && out.errors.is_empty(), "{:?}", out.errors);
    live
}

/// On a software adapter the edit of a dragged param rebuilds the coarse rock (the same world at
/// a third of the resolution) in its own frame, whose picture shows it; the full volume follows
/// over the next frames and takes its place. Each ends up as a fresh scene of its volume
/// computes it, and after a recompile the coarse rock draws with the new graph's pipelines too.
#[test]
fn a_software_preview_shows_a_dragged_param_on_the_coarse_rock_at_once_then_on_the_full_one() {
    let edits = Edits {
        config: SceneConfig::new([65, 65, 65]),
        ..Edits::new()
    };
    let coarse_config = live_scene::coarse_config(&edits.config).expect("a coarse rock");
    // The seed's box: at a third of the graph's resolution, and the draft's as coarse as the
    // seed's was at 64 x 170 x 64.
    let seed = SceneConfig::new(cascades::graph::DEFAULT_DIMS);
    let coarse_seed = live_scene::coarse_config(&seed).expect("a coarse rock");
    let draft = live_scene::draft_config(cascades::graph::DEFAULT_DIMS);
    let coarse_draft = live_scene::coarse_config(&draft).expect("a coarse rock");
    assert_eq!(coarse_seed.dims, [33, 87, 33]);
    assert_eq!(coarse_draft.dims, [23, 60, 23]);
    assert_eq!(coarse_seed.world_box(), seed.world_box());
    // Here, 65^3: a third of it would be fewer samples than the seed's draft had.
    assert_eq!(coarse_config.dims, [31, 31, 31]);
    assert_eq!(coarse_config.world_box(), edits.config.world_box());
    assert!(live_scene::coarse_config(&SceneConfig::new([33, 33, 33])).is_none());
    let ctx = GpuContext::headless().expect("a headless adapter (lavapipe)");
    let mut live = progressive_scene(&edits, &ctx);
    assert_eq!(live.coarse().map(|c| c.config().dims), Some([31, 31, 31]));
    assert_eq!(live.drawn_params(), 1);
    assert!(!live.shows_coarse());

    let edited = edits.radius_drag(0.5, 2);
    let renders = live.stats.renders;
    let out = edits.frame(&mut live, &edited);
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    assert!(live.busy(), "the full rebuild is still to come");
    assert!(live.shows_coarse());
    assert_eq!(live.stats.renders, renders + 1);
    assert_eq!(live.drawn_params(), 2, "the frame of the edit shows it");
    assert!(
        coarse_density(&live) == fresh_scene_density(&ctx, &edits, &edited, coarse_config.clone()),
        "the coarse rock shows the edit"
    );
    let errors = edits.until_idle(&mut live, &edited, |_| {});
    assert!(errors.is_empty(), "{errors:?}");
    edits.frame(&mut live, &edited);
    assert!(!live.shows_coarse(), "the full rock took its place");
    assert_eq!(live.drawn_params(), 2);
    assert!(
        density(&live) == edits.fresh_density(&ctx, &edited),
        "the full rock shows the edit"
    );

    // A recompile (another param layout): the coarse rock takes the new pipelines, and a drag
    // of the new graph's params (the box rounded) shows on it.
    let mut rounded = boxed(small_graph());
    let boxed = edits.revision(&rounded, 2, 3);
    let errors = edits.until_idle(&mut live, &boxed, |_| {});
    assert!(errors.is_empty(), "{errors:?}");
    assert_eq!(live.pipelines_revision(), Some(2));
    set(&mut rounded, BOX, "rounding", 0.2);
    let boxed = Revision {
        params_revision: 4,
        dragging: true,
        ..edits.revision(&rounded, 2, 3)
    };
    edits.frame(&mut live, &boxed);
    assert!(live.shows_coarse());
    let errors = edits.until_idle(&mut live, &boxed, |_| {});
    assert!(errors.is_empty(), "{errors:?}");
    assert!(
        coarse_density(&live) == fresh_scene_density(&ctx, &edits, &boxed, coarse_config),
        "the coarse rock has the recompiled graph"
    );
    assert!(
        density(&live) == edits.fresh_density(&ctx, &boxed),
        "the full rock has the recompiled graph"
    );
}

/// The frame of a dragged param's edit on a software adapter rebuilds and draws the coarse rock
/// and gives what that leaves of its budget to the full rebuild: once the pieces' costs are
/// known (after a first edit), the frame of the next edit shows it and, with a roomy budget,
/// has begun the full rock too.
#[test]
fn the_frame_of_a_param_edit_begins_the_full_rebuild_in_what_the_coarse_rock_leaves() {
    let edits = Edits {
        config: SceneConfig::new([65, 65, 65]),
        ..Edits::new()
    };
    let ctx = GpuContext::headless().expect("a headless adapter (lavapipe)");
    let mut live = progressive_scene(&edits, &ctx);
    // The coarse rock is always used, and leaves the frame room, however the machine's load
    // (or the GL backend's waits) sets its time against the small pictures' here.
    live.coarse_share = f64::INFINITY;
    live.piece_budget_ms = 1e6;
    let first = edits.radius_drag(0.5, 2);
    let errors = edits.until_idle(&mut live, &first, |_| {});
    assert!(errors.is_empty(), "{errors:?}");
    let before = density(&live);

    let second = edits.radius_drag(0.6, 3);
    let out = edits.frame(&mut live, &second);
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    assert_eq!(live.drawn_params(), 3, "the frame of the edit shows it");
    assert!(
        density(&live) != before,
        "the full rebuild began in that frame"
    );
    let errors = edits.until_idle(&mut live, &second, |_| {});
    assert!(errors.is_empty(), "{errors:?}");
    assert!(density(&live) == edits.fresh_density(&ctx, &second));

    // Edits frame after frame (a dragged slider): the second one's frame shows it on the
    // coarse rock and leaves the full rebuild alone, which the next edit would supersede.
    edits.frame(&mut live, &edits.radius_drag(0.7, 4));
    let after_third = density(&live);
    let out = edits.frame(&mut live, &edits.radius_drag(0.8, 5));
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    assert_eq!(live.drawn_params(), 5, "the frame of the edit shows it");
    assert!(
        density(&live) == after_third,
        "no pieces while edits come frame after frame"
    );
    let errors = edits.until_idle(&mut live, &edits.radius_drag(0.8, 5), |_| {});
    assert!(errors.is_empty(), "{errors:?}");
    assert!(density(&live) == edits.fresh_density(&ctx, &edits.radius_edit(0.8, 5)));
}

/// An edit on its own (a typed value, a click: the pointer not held) goes straight to the full
/// rebuild on a software adapter: the coarse rock is neither rebuilt nor drawn, the frame of
/// the edit runs pieces of the full rebuild, and the old picture stays until the new mesh is
/// drawn, once.
#[test]
fn a_software_preview_shows_an_edit_on_its_own_with_the_full_rock_only() {
    let edits = Edits {
        config: SceneConfig::new([65, 65, 65]),
        ..Edits::new()
    };
    let ctx = GpuContext::headless().expect("a headless adapter (lavapipe)");
    let mut live = progressive_scene(&edits, &ctx);
    let coarse_before = coarse_density(&live);
    let before = density(&live);
    let renders = live.stats.renders;

    let edited = edits.radius_edit(0.5, 2);
    let out = edits.frame(&mut live, &edited);
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    assert!(!live.shows_coarse());
    assert!(
        density(&live) != before,
        "the frame of the edit began the full rebuild"
    );
    let mut pictures = Vec::new();
    let errors = edits.until_idle(&mut live, &edited, |live| {
        pictures.push((live.stats.renders, live.drawn_params()));
    });
    assert!(errors.is_empty(), "{errors:?}");
    let shown: Vec<u64> = pictures.iter().map(|p| p.1).collect();
    assert_eq!(
        shown.last(),
        Some(&2),
        "the new mesh is drawn: {pictures:?}"
    );
    assert!(
        shown.iter().all(|p| *p == 1 || *p == 2),
        "the old picture, then the new one: {pictures:?}"
    );
    assert_eq!(
        live.stats.renders,
        renders + 1,
        "one picture, of the new mesh: {pictures:?}"
    );
    assert!(
        coarse_density(&live) == coarse_before,
        "the coarse rock was not rebuilt"
    );
    assert!(density(&live) == edits.fresh_density(&ctx, &edited));
}

/// On a GPU (rebuilds in the frame of their edit) a rebuild queued after one that took longer
/// than `spread_ms` (a card at its idle clock) goes over frames in pieces of about that much:
/// the frame of the edit runs part of it, the picture keeps the old rock until the rest is in,
/// and it ends as a fresh scene computes it.
#[test]
fn a_gpu_preview_spreads_a_rebuild_after_a_long_one_over_frames() {
    let edits = Edits {
        config: SceneConfig::new([65, 65, 65]),
        ..Edits::new()
    };
    let ctx = GpuContext::headless().expect("a headless adapter (lavapipe)");
    let mut live = LiveScene::new(ctx.clone());
    let sphere = edits.revision(&small_graph(), 1, 1);
    let out = edits.frame(&mut live, &sphere);
    assert!(out.new_scene && out.errors.is_empty(), "{:?}", out.errors);
    // No rebuild took longer than this: each is all in the frame of its edit.
    live.spread_ms = Some(1e6);
    let first = edits.radius_edit(0.5, 2);
    let out = edits.frame(&mut live, &first);
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    assert!(!live.busy(), "the whole rebuild in the frame of the edit");
    assert_eq!(live.drawn_params(), 2);

    // That rebuild took longer than this (lavapipe's of 65^3 does): the next is spread.
    live.spread_ms = Some(0.5);
    let second = edits.radius_edit(0.6, 3);
    let out = edits.frame(&mut live, &second);
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    assert!(
        live.busy(),
        "part of the rebuild is left to the next frames"
    );
    assert_eq!(
        live.drawn_params(),
        2,
        "the old rock stays until the new one is in"
    );
    let mut frames = 1;
    let errors = edits.until_idle(&mut live, &second, |_| frames += 1);
    assert!(errors.is_empty(), "{errors:?}");
    assert!(frames > 2, "{frames} frames");
    assert_eq!(live.drawn_params(), 3);
    assert!(density(&live) == edits.fresh_density(&ctx, &second));
}

#[test]
fn a_topology_edit_returns_at_once_and_its_pipelines_and_params_come_in_a_later_frame() {
    let edits = Edits::new();
    let ctx = GpuContext::headless().expect("a headless adapter (lavapipe)");
    let mut live = LiveScene::new(ctx.clone());
    let sphere = edits.revision(&small_graph(), 1, 1);
    let out = edits.frame(&mut live, &sphere);
    assert!(out.new_scene && out.errors.is_empty(), "{:?}", out.errors);
    assert_eq!(live.pipelines_revision(), Some(1));
    let old = density(&live);
    let stats = live.stats.clone();

    // The recompile: the frame returns with the old pipelines still drawing, the new ones on
    // their way, and the new layout's params not written into the old buffer.
    let mut g = boxed(small_graph());
    let boxed1 = edits.revision(&g, 2, 2);
    assert_ne!(
        boxed1.compiled.layout.slot_count,
        sphere.compiled.layout.slot_count
    );
    let out = edits.frame(&mut live, &boxed1);
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    assert_eq!(live.pipelines_revision(), Some(1), "the old pipelines draw");
    assert_eq!(live.building_revision(), Some(2));
    assert!(live.busy(), "more frames are needed");
    assert_eq!(
        live.stats.rebuilds, stats.rebuilds,
        "no rebuild with old pipelines"
    );
    assert!(density(&live) == old, "the old density stays");

    // A param edit of the new graph while its pipelines are built: held back too, then written
    // with them. Every frame shows either the old graph whole or the new one.
    set(&mut g, BOX, "rounding", 0.2);
    let boxed2 = Revision {
        params: boxed1.compiled.layout.fill(&g, &edits.reg, 0.0),
        params_revision: 3,
        ..boxed1
    };
    let errors = edits.until_idle(&mut live, &boxed2, |live| {
        if live.pipelines_revision() == Some(1) {
            assert_eq!(live.stats.rebuilds, stats.rebuilds);
            assert_eq!(
                density(live),
                old,
                "the old buffer keeps the old layout's params"
            );
        }
    });
    assert!(errors.is_empty(), "{errors:?}");
    assert_eq!(live.pipelines_revision(), Some(2));
    assert_eq!(live.building_revision(), None);
    assert_eq!(live.stats.pipeline_builds, stats.pipeline_builds + 1);
    assert_eq!(
        live.stats.rebuilds,
        stats.rebuilds + 1,
        "one rebuild, once they came"
    );
    assert_eq!(
        live.scene().unwrap().params_slots(),
        boxed2.compiled.layout.slot_count
    );
    let new = density(&live);
    assert_ne!(new, old);
    assert_eq!(
        new,
        edits.fresh_density(&ctx, &boxed2),
        "the edited box, whole"
    );
}

#[test]
fn builds_start_before_a_frame_and_replaced_pipelines_go_once_the_rebuild_is_done() {
    // A rebuild spread over frames (a software adapter's), so that there are frames of it.
    let edits = Edits {
        config: SceneConfig::new([65, 65, 65]),
        ..Edits::new()
    };
    let ctx = GpuContext::headless().expect("a headless adapter (lavapipe)");
    let mut live = progressive_scene(&edits, &ctx);
    let boxed = edits.revision(&boxed(small_graph()), 2, 2);
    let before_frame = |live: &mut LiveScene, r: &Revision| {
        let mut out = live_scene::Outcome::default();
        live.sync_builds(&edits.inputs(r), &mut out);
        assert!(out.errors.is_empty(), "{:?}", out.errors);
    };

    // The recompile's build starts before the frame's UI, not at the frame's end.
    before_frame(&mut live, &boxed);
    let started = live.building_revision() == Some(2);
    // (Where the device cannot be shared, GL, the build ran right there.)
    assert!(
        started || live.pipelines_revision() == Some(2),
        "no build started"
    );
    assert_eq!(live.stats.rebuilds, 1, "nothing rebuilt before the frame");

    // Frames as the editor runs them: the start, then the frame's own update. The old
    // pipelines wait while the new ones rebuild the rock, then go before a frame's UI, never
    // within a frame's update.
    let start = std::time::Instant::now();
    let mut rebuilding = 0;
    while live.pipelines_revision() != Some(2) || live.busy() {
        before_frame(&mut live, &boxed);
        let held = live.retired_pipelines();
        let out = edits.frame(&mut live, &boxed);
        assert!(out.errors.is_empty(), "{:?}", out.errors);
        assert!(live.retired_pipelines() >= held, "released within a frame");
        if live.pipelines_revision() == Some(2) && live.busy() {
            rebuilding += 1;
            assert!(
                live.retired_pipelines() > 0,
                "released while the rebuild they were replaced for runs"
            );
        }
        assert!(start.elapsed().as_secs() < 300, "the pipelines never came");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(rebuilding > 1, "{rebuilding} frames of the rebuild");
    before_frame(&mut live, &boxed);
    assert_eq!(live.retired_pipelines(), 0, "released before the frame");
    assert_eq!(live.stats.pipeline_builds, 2);
    assert!(
        density(&live) == edits.fresh_density(&ctx, &boxed),
        "the box, whole"
    );

    // Another volume: the scene it needs is made in the frame, so nothing starts before it.
    let other = Edits {
        config: SceneConfig::new([24, 24, 24]),
        ..Edits::new()
    };
    let sphere_again = other.revision(&small_graph(), 3, 3);
    let mut out = live_scene::Outcome::default();
    live.sync_builds(&other.inputs(&sphere_again), &mut out);
    assert_eq!(live.building_revision(), None);
    assert_eq!(live.pipelines_revision(), Some(2));
}

/// A live scene on the headless adapter showing the small graph (compiled revision 1).
fn showing_the_sphere(edits: &Edits) -> (GpuContext, LiveScene, Revision) {
    let ctx = GpuContext::headless().expect("a headless adapter (lavapipe)");
    let mut live = LiveScene::new(ctx.clone());
    let sphere = edits.revision(&small_graph(), 1, 1);
    let out = edits.frame(&mut live, &sphere);
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    (ctx, live, sphere)
}

#[test]
fn the_triangle_count_follows_the_window_as_it_roams() {
    let edits = Edits::new();
    let (ctx, mut live, sphere) = showing_the_sphere(&edits);
    let before = live.stats.triangles;
    assert!(before > 0);
    let first = live.scene().unwrap().window_first();
    // Half the sphere out of the window.
    let out = edits.frame_looking(&mut live, &sphere, 1.0);
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    let scene = live.scene().unwrap();
    assert_ne!(scene.window_first(), first, "the window roamed");
    let now = scene.mesh_stats(&ctx).unwrap().triangles();
    assert_ne!(now, before, "other rock in the window");
    assert_eq!(live.stats.triangles, now);
}

#[test]
fn a_graph_shown_before_comes_back_with_its_kept_pipelines_at_once() {
    let edits = Edits::new();
    let (ctx, mut live, sphere) = showing_the_sphere(&edits);
    let box_rev = edits.revision(&boxed(small_graph()), 2, 2);
    let errors = edits.until_idle(&mut live, &box_rev, |_| {});
    assert!(errors.is_empty(), "{errors:?}");
    assert_eq!(live.pipelines_revision(), Some(2));
    let builds = live.stats.pipeline_builds;

    // Back to the sphere (an undo): in use in the frame of the edit, nothing built.
    let sphere_again = edits.revision(&small_graph(), 3, 3);
    let out = edits.frame(&mut live, &sphere_again);
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    assert_eq!(live.pipelines_revision(), Some(3), "in use at once");
    assert_eq!(live.building_revision(), None);
    let errors = edits.until_idle(&mut live, &sphere_again, |_| {});
    assert!(errors.is_empty(), "{errors:?}");
    assert_eq!(live.stats.pipeline_builds, builds, "nothing built");
    assert_eq!(live.stats.pipelines_reused, 1);
    assert_eq!(
        live.scene().unwrap().params_slots(),
        sphere.compiled.layout.slot_count
    );
    assert!(
        density(&live) == edits.fresh_density(&ctx, &sphere_again),
        "the sphere, whole"
    );

    // And the box again, once forgotten, is built again.
    live.forget_recent();
    let boxed_again = edits.revision(&boxed(small_graph()), 4, 4);
    let errors = edits.until_idle(&mut live, &boxed_again, |_| {});
    assert!(errors.is_empty(), "{errors:?}");
    assert_eq!(live.pipelines_revision(), Some(4));
    assert_eq!(live.stats.pipeline_builds, builds + 1);
    assert_eq!(live.stats.pipelines_reused, 1);
    assert!(density(&live) == edits.fresh_density(&ctx, &boxed_again));
}

#[test]
fn a_second_recompile_during_a_build_wins_and_only_its_pipelines_are_used() {
    let edits = Edits::new();
    let ctx = GpuContext::headless().expect("a headless adapter (lavapipe)");
    let mut live = LiveScene::new(ctx.clone());
    let out = edits.frame(&mut live, &edits.revision(&small_graph(), 1, 1));
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    let stats = live.stats.clone();

    let out = edits.frame(&mut live, &edits.revision(&boxed(small_graph()), 2, 2));
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    assert_eq!(live.building_revision(), Some(2));
    // Back to a sphere, a smaller one, before the box's pipelines are in use.
    let mut g = small_graph();
    set(&mut g, SPHERE, "radius", 0.5);
    let newest = edits.revision(&g, 3, 3);
    let out = edits.frame(&mut live, &newest);
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    assert_eq!(
        live.pipelines_revision(),
        Some(1),
        "the box's pipelines are never used"
    );
    let mut seen = std::collections::BTreeSet::new();
    let errors = edits.until_idle(&mut live, &newest, |live| {
        seen.extend(live.pipelines_revision());
    });
    assert!(errors.is_empty(), "{errors:?}");
    // The last good pipelines are drawn while the newest build on their thread (on a device
    // that cannot be shared, GL, the build runs in the frame and they are not seen again).
    seen.remove(&1);
    assert_eq!(
        seen,
        [3].into(),
        "only the newest pipelines were put in use"
    );
    assert_eq!(live.pipelines_revision(), Some(3));
    assert_eq!(live.stats.pipeline_builds, stats.pipeline_builds + 1);
    assert_eq!(
        live.stats.pipelines_dropped, 1,
        "the box's build was dropped"
    );
    assert!(
        density(&live) == edits.fresh_density(&ctx, &newest),
        "the newest sphere, whole"
    );
}

#[test]
fn a_failing_pipeline_build_keeps_the_last_good_pipelines_and_their_params() {
    let edits = Edits::new();
    let (ctx, mut live, _) = showing_the_sphere(&edits);
    let old = density(&live);
    let stats = live.stats.clone();

    // Code that passed the compiler but not the driver (as a WGSL the device refuses).
    let mut broken = edits.revision(&boxed(small_graph()), 2, 2);
    broken.compiled.code.push_str("\nfn broken( {\n");
    let errors = edits.until_idle(&mut live, &broken, |_| {});
    assert_eq!(errors.len(), 1, "reported once: {errors:?}");
    assert!(
        errors[0].starts_with("preview pipelines: "),
        "{}",
        errors[0]
    );
    assert_eq!(
        live.pipelines_revision(),
        Some(1),
        "the last good pipelines draw"
    );
    assert_eq!(live.stats.pipeline_builds, stats.pipeline_builds);
    assert!(density(&live) == old, "the old density stays");
    // Not built again every frame, and its params (another layout) are not written.
    let broken = Revision {
        params_revision: 3,
        ..broken
    };
    let errors = edits.until_idle(&mut live, &broken, |_| {});
    assert!(errors.is_empty(), "{errors:?}");
    assert_eq!(live.stats.rebuilds, stats.rebuilds);
    assert!(density(&live) == old, "the old density stays");

    // The next good recompile comes in as usual.
    let fixed = edits.revision(&boxed(small_graph()), 3, 4);
    let errors = edits.until_idle(&mut live, &fixed, |_| {});
    assert!(errors.is_empty(), "{errors:?}");
    assert_eq!(live.pipelines_revision(), Some(3));
    assert!(
        density(&live) == edits.fresh_density(&ctx, &fixed),
        "the box, whole"
    );
}

/// The small graph with a Colour node of `rgb` as its material's albedo and the sphere's
/// radius `radius`.
fn coloured(rgb: [f32; 3], radius: f32) -> Graph {
    let (mut g, colour) = small_graph_coloured();
    g.apply(Command::SetParam {
        node: colour,
        name: "color".into(),
        value: Some(ParamValue::Vector(rgb.to_vec())),
    })
    .unwrap();
    set(&mut g, SPHERE, "radius", radius);
    g
}

/// An edit of a param that only the material reads (the albedo's colour) rebuilds nothing:
/// the frame of the edit draws the rock it had in the new colour. An edit of the density's
/// params rebuilds as before, and a colour edit while that rebuild is under way (a software
/// adapter's, over frames) lets it go on to the rock a fresh scene computes, drawn in the
/// newest colour.
#[test]
fn an_edit_only_the_material_reads_draws_the_rock_anew_and_rebuilds_nothing() {
    let edits = Edits::new();
    let ctx = GpuContext::headless().expect("a headless adapter (lavapipe)");
    let grey = [0.5, 0.5, 0.5];
    let red = [0.9, 0.1, 0.1];
    let picture = |live: &LiveScene| live.read_picture().unwrap().unwrap();
    let mut live = LiveScene::new(ctx.clone());
    let first = edits.revision(&coloured(grey, 0.6), 1, 1);
    let out = edits.frame(&mut live, &first);
    assert!(out.new_scene && out.errors.is_empty(), "{:?}", out.errors);
    let (rebuilds, renders) = (live.stats.rebuilds, live.stats.renders);
    let (grey_density, grey_picture) = (density(&live), picture(&live));

    let reddened = Revision {
        params_revision: 2,
        ..edits.revision(&coloured(red, 0.6), 1, 1)
    };
    let out = edits.frame(&mut live, &reddened);
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    assert_eq!(live.stats.rebuilds, rebuilds, "the colour rebuilt the rock");
    assert_eq!(live.stats.renders, renders + 1);
    assert_eq!(live.drawn_params(), 2);
    assert!(!live.busy());
    assert!(density(&live) == grey_density);
    let red_picture = picture(&live);
    let redder = red_picture
        .pixels()
        .zip(grey_picture.pixels())
        .filter(|(r, g)| r[0] > g[0] && r[1] < g[1])
        .count();
    assert!(redder > 20, "{redder} pixels turned red");

    // The radius is the density's: rebuilt.
    let grown = Revision {
        params_revision: 3,
        ..edits.revision(&coloured(red, 0.7), 1, 1)
    };
    let out = edits.frame(&mut live, &grown);
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    assert_eq!(live.stats.rebuilds, rebuilds + 1);
    assert!(density(&live) != grey_density);

    // Over frames: the colour edit comes while the radius's rebuild is under way.
    live.progressive = true;
    let shrunk = Revision {
        params_revision: 4,
        ..edits.revision(&coloured(red, 0.5), 1, 1)
    };
    let out = edits.frame(&mut live, &shrunk);
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    assert!(live.busy(), "the rebuild goes over frames");
    let greyed = Revision {
        params_revision: 5,
        ..edits.revision(&coloured(grey, 0.5), 1, 1)
    };
    let errors = edits.until_idle(&mut live, &greyed, |_| {});
    assert!(errors.is_empty(), "{errors:?}");
    assert_eq!(
        live.stats.rebuilds,
        rebuilds + 2,
        "one rebuild more: the radius's"
    );
    assert_eq!(live.drawn_params(), 5);
    assert!(density(&live) == edits.fresh_density(&ctx, &greyed));
}
