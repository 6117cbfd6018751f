//! The preview's live scene without a window: built on the headless adapter from plain inputs,
//! updated, and brought up to date with a param edit. And the layering that makes that
//! possible: the live scene knows no egui, the document state no GPU.

use super::*;
use cascades::editor::live_scene::{self, FrameInputs, GraphInputs, LayerInputs, LiveScene};
use cascades::gpu::{Camera, GpuContext, Scene};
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
