//! The preview's live scene without a window: built on the headless adapter from plain inputs,
//! updated, and brought up to date with a param edit. And the layering that makes that
//! possible: the live scene knows no egui, the document state no GPU.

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
        reset_water: false,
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
    assert_eq!(live.config().map(|c| c.dims), Some([64, 170, 64]));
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
            reset_water: false,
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
