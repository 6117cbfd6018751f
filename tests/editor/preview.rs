//! The preview panel on the software adapter: the snapshot, same-frame param edits, recompiles,
//! GPU exports, the water and the swarm.

use super::*;

#[test]
fn snapshot_of_the_editor_on_the_default_graph() {
    let mut st = EditorState::new(registry(), shaders(), config("snapshot", None));
    st.open(&root().join("graphs/cascades.ron")).unwrap();
    st.selection = vec![NodeId(7)];
    let mut app_state = Some(st);
    let mut h = gpu_harness(app_state.take().unwrap(), egui::vec2(1024.0, 600.0));
    h.state_mut().view.request_frame_all();
    h.run();
    let stats = h.state().preview.stats.clone();
    assert!(
        stats.triangles > 1000,
        "the preview shows the rock: {stats:?}"
    );
    // The status bar's timings differ run to run (and move what follows them).
    let status = h.get_by_label_contains("10 nodes").rect();
    h.mask(egui::Rect::from_x_y_ranges(
        0.0..=1024.0,
        status.top() - 4.0..=600.0,
    ));
    // Vulkan (lavapipe) and GL (llvmpipe) rasterise a few edge pixels of the 3D picture
    // differently (tens of pixels of 614k): allow 0.1% of the window, no more.
    let options = egui_kittest::SnapshotOptions::new().failed_pixel_count_threshold(614);
    h.snapshot_options("editor_default_graph", &options);
}

#[test]
fn a_param_edit_reruns_the_stages_in_the_same_frame_without_new_pipelines() {
    let mut h = gpu_harness(
        state_with("gpu-param", small_graph()),
        egui::vec2(1000.0, 600.0),
    );
    let before = h.state().preview.stats.clone();
    assert!(before.triangles > 0, "{before:?}");
    h.state_mut()
        .state
        .set_param(SPHERE, "radius", ParamValue::Scalar(0.3))
        .unwrap();
    // The next frame writes the buffer, runs the stages and redraws the picture; a software
    // adapter spreads the stages over a few frames so the window keeps answering.
    h.step();
    if h.state().preview.progressive() {
        assert!(h.state().preview.busy(), "the rebuild has started");
        settle(&mut h);
    } else {
        assert!(
            h.state().preview.stats.renders > before.renders,
            "redrawn in the same frame"
        );
    }
    assert!(h.state().preview.stats.renders > before.renders);
    assert!(!h.state().preview.busy());
    let after = h.state().preview.stats.clone();
    assert_eq!(after.rebuilds, before.rebuilds + 1);
    assert_eq!(
        after.pipeline_builds, before.pipeline_builds,
        "no new pipelines"
    );
    assert!(
        after.triangles < before.triangles,
        "a smaller sphere has fewer triangles: {} -> {}",
        before.triangles,
        after.triangles
    );
    // A topology edit makes new pipelines, on a thread of their own while frames go on.
    h.state_mut()
        .state
        .connect(PortRef::new(BOX, "d"), PortRef::new(OUTPUT, "density"))
        .unwrap();
    h.step();
    settle(&mut h);
    assert_eq!(
        h.state().preview.stats.pipeline_builds,
        after.pipeline_builds + 1
    );
    let topo = h.state().preview.stats.clone();
    assert_eq!(topo.rebuilds, after.rebuilds + 1);
}

#[test]
fn export_menu_writes_mesh_volume_and_screenshot() {
    use cascades::editor::preview::GpuExport;
    let dir = temp_dir("editor-gpu-export");
    let mut h = gpu_harness(
        state_with("gpu-export", small_graph()),
        egui::vec2(800.0, 500.0),
    );
    {
        let app = h.state_mut();
        app.state.graph.settings.dims = [32, 32, 32];
        assert!(app.preview.can_export());
        let shot = dir.join("shot.png");
        app.preview
            .export(&mut app.state, GpuExport::Screenshot, shot.clone());
        assert!(shot.is_file(), "{:?}", app.state.last_error);
        app.preview
            .export(&mut app.state, GpuExport::Mesh, dir.join("rock.obj"));
        assert!(
            app.preview.progress().is_some(),
            "the mesh is made on a thread"
        );
    }
    let start = std::time::Instant::now();
    while h.state().preview.progress().is_some() {
        assert!(start.elapsed().as_secs() < 60, "the export finishes");
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.step();
    }
    assert!(
        h.state().state.last_error.is_none(),
        "{:?}",
        h.state().state.last_error
    );
    let obj = std::fs::read_to_string(dir.join("rock.obj")).unwrap();
    assert!(obj.lines().filter(|l| l.starts_with("f ")).count() > 100);
    {
        let app = h.state_mut();
        app.preview
            .export(&mut app.state, GpuExport::Volume, dir.join("rock.npy"));
    }
    while h.state().preview.progress().is_some() {
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.step();
    }
    let npy = std::fs::metadata(dir.join("rock.npy")).unwrap().len();
    assert!(npy >= 32 * 32 * 32 * 4, "{npy} bytes");
    // A wrong extension is refused with a message, and nothing is written.
    {
        let app = h.state_mut();
        app.preview
            .export(&mut app.state, GpuExport::Mesh, dir.join("rock.txt"));
    }
    while h.state().preview.progress().is_some() {
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.step();
    }
    assert!(h
        .state()
        .state
        .last_error
        .as_ref()
        .map(ToString::to_string)
        .unwrap_or_default()
        .contains(".glb"));
    assert!(!dir.join("rock.txt").exists());
}

#[test]
fn the_preview_steps_water_and_swarm_on_a_draft_volume() {
    use cascades::editor::preview::PreviewVolume;
    let mut st = state_with("gpu-water", small_graph());
    let mut sw = st.graph.swarm_or_default();
    sw.count = 64;
    st.set_swarm(sw).unwrap();
    let mut h = gpu_harness(st, egui::vec2(900.0, 600.0));
    h.state_mut().preview.volume = PreviewVolume::Draft;
    h.step();
    settle(&mut h);
    assert_eq!(h.state().preview.swarm_count(), 64);
    // On the software adapter the half-resolution pictures are drawn without supersampling.
    let live = h.state().preview.live().unwrap();
    assert_eq!(live.ctx().info.device_type, wgpu::DeviceType::Cpu);
    assert_eq!(live.target().unwrap().samples_per_axis(), 1);
    // A click's ray, straight down onto the sphere: one density read-back, one waterfall.
    h.state_mut()
        .preview
        .place_waterfall_along(glam::vec3(0.0, 0.95, 0.0), glam::Vec3::NEG_Y);
    h.step();
    assert_eq!(
        h.state().state.graph.waterfalls.len(),
        1,
        "{:?}",
        h.state().state.current_notice()
    );
    h.state_mut().preview.playing = true;
    let renders = h.state().preview.stats.renders;
    for _ in 0..20 {
        h.step();
    }
    let app = h.state();
    assert!(app.state.last_error.is_none(), "{:?}", app.state.last_error);
    assert!(
        app.preview.stats.renders >= renders + 20,
        "a picture per frame"
    );
    assert!(app.preview.water_time_s().unwrap() > 0.3);
    let stats = app.preview.water_stats().unwrap();
    assert!(stats.particles > 1, "water flows: {stats:?}");
    assert_eq!(stats.culled, 0);
    // It keeps flowing across a param edit and a recompile, and Reset clears it.
    h.state_mut()
        .state
        .set_param(SPHERE, "radius", ParamValue::Scalar(0.45))
        .unwrap();
    h.step();
    settle(&mut h);
    h.state_mut()
        .state
        .connect(PortRef::new(BOX, "d"), PortRef::new(OUTPUT, "density"))
        .unwrap();
    h.step();
    settle(&mut h);
    assert!(h.state().preview.water_time_s().unwrap() > 0.35);
    h.state_mut().preview.playing = false;
    h.state_mut().preview.reset_water();
    h.step();
    assert!(h.state().preview.water_stats().unwrap().particles <= 64);
    assert!(h.state().state.last_error.is_none());
    // The graph's own volume on the software adapter: its dims, without the surface march.
    h.state_mut().preview.volume = PreviewVolume::Graph;
    h.step();
    settle(&mut h);
    let config = h.state().preview.live().unwrap().config().unwrap().clone();
    assert_eq!(config.dims, h.state().state.graph.settings.dims);
    assert!(!config.march_surface);
}

#[test]
fn a_lost_preview_device_is_shown_and_replaced_while_the_graph_and_undo_stay() {
    let mut h = gpu_harness(
        state_with("device-lost", small_graph()),
        egui::vec2(1000.0, 600.0),
    );
    h.state_mut()
        .state
        .set_param(SPHERE, "radius", ParamValue::Scalar(0.4))
        .unwrap();
    h.step();
    settle(&mut h);
    let graph = h.state().state.graph.clone();
    let undo = h.state().state.undo_len();
    assert!(h.state().preview.stats.triangles > 0);

    // The preview's own device goes away; egui's is another one and keeps drawing.
    let lost = h.state().preview.gpu_context().unwrap().device.clone();
    lost.destroy();
    h.step();
    let note = h
        .state()
        .preview
        .unavailable
        .clone()
        .expect("the panel says why");
    assert!(note.starts_with("GPU device lost: "), "{note}");
    let status = h.state().state.last_error.as_ref().map(ToString::to_string);
    assert!(
        status
            .as_deref()
            .is_some_and(|s| s.contains("GPU device lost")),
        "{status:?}"
    );

    // The next frames make a new device and the rock again.
    settle(&mut h);
    h.run();
    let app = h.state();
    assert!(
        app.preview.unavailable.is_none(),
        "{:?}",
        app.preview.unavailable
    );
    assert_eq!(app.preview.stats.device_resets, 1);
    assert!(app.preview.stats.triangles > 0, "{:?}", app.preview.stats);
    assert!(
        app.preview.gpu_context().unwrap().lost().is_none(),
        "a new device"
    );
    assert!(app.preview.status().contains("device recreated once"));
    assert_eq!(app.state.graph, graph, "the graph is untouched");
    assert_eq!(app.state.undo_len(), undo, "so is the undo history");
}

#[test]
fn the_slice_view_follows_the_previewed_node_and_marks_the_surface() {
    let mut h = gpu_harness(
        state_with("slice", small_graph()),
        egui::vec2(1000.0, 700.0),
    );
    h.get_by_label("Slice").click();
    h.run_steps(2);
    settle(&mut h);
    h.run_steps(2);
    let sphere = h
        .state()
        .preview
        .slice_volume()
        .expect("the slice reads the preview's volume")
        .clone();
    // The plane through the middle crosses the sphere: rock, air and the surface between.
    let slice = &h.state().preview.slice;
    let (w, hh, values) = slice.samples(&sphere);
    assert!(values.iter().any(|d| *d > 0.0) && values.iter().any(|d| *d < 0.0));
    let map = cascades::editor::preview::slice::SliceView::heat_map(w, hh, &values);
    assert!(
        map.pixels.contains(&egui::Color32::WHITE),
        "the zero contour is drawn"
    );

    // "Cut away" draws the 3D picture cut at the slice's plane (Z through the middle);
    // unticked, whole again.
    for ticked in [true, false] {
        h.get_by_label("Cut away").click();
        h.run_steps(2);
        settle(&mut h);
        h.run_steps(2);
        let drawn = h.state().preview.live().unwrap().drawn_cut();
        assert_eq!(drawn, ticked.then_some((2, 0.5)));
    }

    // Previewing the Box instead: the slice shows the box's field.
    cascades::editor::graph_view::toggle_preview(&mut h.state_mut().state, BOX);
    for _ in 0..4 {
        h.step();
        settle(&mut h);
    }
    h.run_steps(2);
    let boxed = h.state().preview.slice_volume().unwrap();
    assert_ne!(
        boxed.data, sphere.data,
        "the slice follows the previewed node"
    );
}

#[test]
fn a_param_edit_that_grows_the_surface_grows_the_preview_mesh() {
    let mut h = gpu_harness(
        state_with("grow-mesh", small_graph()),
        egui::vec2(1000.0, 600.0),
    );
    // A small ball first, so the mesh slots are sized for a small surface.
    for radius in [0.15, 0.95] {
        h.state_mut()
            .state
            .set_param(SPHERE, "radius", ParamValue::Scalar(radius))
            .unwrap();
        h.state_mut().state.end_gesture();
        h.step();
        settle(&mut h);
    }
    let stats = h.state().preview.mesh_stats().unwrap().unwrap();
    assert_eq!(stats.overflowed_chunks, 0, "{stats:?}");
    assert!(
        stats.vertices > 0 && stats.vertices == stats.needed,
        "{stats:?}"
    );
}

#[test]
fn frame_measurements_cover_the_paused_preview_and_leave_it_playing() {
    let render_state = cascades::editor::headless_render_state().expect("a headless adapter");
    let st = state_with("frame-times", small_graph());
    let mut app = EditorApp::new(st, Some(render_state));
    assert!(app.preview.playing);
    let before = app.preview.stats.clone();
    let renders = before.renders;
    let t = cascades::editor::measure_frames(&mut app, [900.0, 600.0], 2);
    // The graph's pipelines, then those of each of its two topology edits (a node muted, then
    // unmuted), each built; then three edits back and forth, with the pipelines kept; and its
    // param edits rebuilt the rock.
    let after = &app.preview.stats;
    assert_eq!(
        after.pipeline_builds,
        before.pipeline_builds + 3,
        "{after:?}"
    );
    assert_eq!(
        after.pipelines_reused,
        before.pipelines_reused + 3,
        "{after:?}"
    );
    assert!(after.rebuilds >= before.rebuilds + 4, "{after:?}");
    assert!(
        app.state.compile_error.is_none(),
        "{:?}",
        app.state.compile_error
    );
    let all = [
        t.idle_ms,
        t.orbit_ms,
        t.paused_ms,
        t.paused_orbit_ms,
        t.param_frame_ms,
        t.param_to_mesh_ms,
        t.topology_frame_ms,
        t.topology_to_mesh_ms,
        t.topology_back_to_mesh_ms.unwrap_or(f64::NAN),
    ];
    assert!(all.iter().all(|ms| ms.is_finite() && *ms > 0.0), "{t:?}");
    assert_eq!(
        t.shading_param_frame_ms, None,
        "no material: no shading param"
    );
    assert!(app.preview.playing, "the preview plays again afterwards");
    // Every orbit, paused or not, drew a new picture.
    assert!(
        app.preview.stats.renders >= renders + 4,
        "{:?}",
        app.preview.stats
    );
}

/// With a material, the bench also times an edit of its param (which rebuilds nothing, see
/// the live scene's tests).
#[test]
fn frame_measurements_time_an_edit_of_the_materials_params() {
    let render_state = cascades::editor::headless_render_state().expect("a headless adapter");
    let (g, _) = small_graph_coloured();
    let mut app = EditorApp::new(state_with("frame-times-material", g), Some(render_state));
    let builds = app.preview.stats.pipeline_builds;
    let t = cascades::editor::measure_frames(&mut app, [900.0, 600.0], 2);
    // The graph's pipelines and those of each topology edit.
    let after = &app.preview.stats;
    assert_eq!(after.pipeline_builds, builds + 3, "{after:?}");
    let shading = [t.shading_param_frame_ms, t.shading_param_to_picture_ms];
    assert!(
        shading
            .iter()
            .all(|ms| ms.is_some_and(|ms| ms.is_finite() && ms > 0.0)),
        "{t:?}"
    );
}
