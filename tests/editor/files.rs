//! Files: save and load, malformed files, autosave and restore, the quit prompt, shader
//! export, dropped files.

use super::*;

#[test]
fn save_and_load_round_trip() {
    let dir = temp_dir("editor-save");
    let path = dir.join("roundtrip.ron");
    let mut h = harness(state_with("save", small_graph()));
    {
        let st = &mut h.state_mut().state;
        st.set_param(SPHERE, "center", ParamValue::Vector(vec![0.1, 0.2, 0.3]))
            .unwrap();
        st.save_as(&path).unwrap();
        assert!(!st.dirty);
        st.set_param(SPHERE, "radius", ParamValue::Scalar(0.5))
            .unwrap();
        assert!(st.dirty);
    }
    // Ctrl+S writes to the same file.
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::S);
    h.run();
    assert!(!h.state().state.dirty);
    assert!(
        h.state().title().ends_with("roundtrip.ron"),
        "{}",
        h.state().title()
    );
    let saved = h.state().state.graph.clone();
    let mut other = state_with("save2", small_graph());
    other.open(&path).unwrap();
    assert_eq!(other.graph.nodes, saved.nodes);
    assert_eq!(other.graph.edges, saved.edges);
    assert_eq!(other.graph.settings, saved.settings);
    assert_eq!(other.path.as_deref(), Some(path.as_path()));
    assert_eq!(
        other.recent.paths.first(),
        Some(&std::fs::canonicalize(&path).unwrap())
    );
}

#[test]
fn a_malformed_file_shows_its_error_and_keeps_the_graph() {
    let dir = temp_dir("editor-malformed");
    let bad = dir.join("bad.ron");
    std::fs::write(
        &bad,
        "(\n    version: 2,\n    nodes: [(id: 0, type: )],\n)\n",
    )
    .unwrap();
    let mut st = state_with("malformed", small_graph());
    st.set_param(SPHERE, "radius", ParamValue::Scalar(0.3))
        .unwrap();
    let before = st.graph.clone();
    let err = st.open(&bad).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("bad.ron:3:"), "file:line:col in {msg}");
    assert_eq!(st.graph, before);
    assert!(st.dirty, "the unsaved edit is still there");
    // Returned, not yet shown: the caller reports it, once.
    assert!(st.last_error.is_none());
    st.report(err);
    let shown = st.last_error.as_ref().map(ToString::to_string);
    assert_eq!(shown.as_deref(), Some(msg.as_str()));
}

#[test]
fn autosave_offers_a_restore_after_a_crash() {
    let cfg = config("autosave", None);
    let mut st = EditorState::new(registry(), shaders(), cfg.clone());
    st.set_document(small_graph(), Some(PathBuf::from("/tmp/not-saved-yet.ron")));
    st.set_param(SPHERE, "radius", ParamValue::Scalar(0.42))
        .unwrap();
    st.autosave();
    assert!(st.recovery.exists());
    let edited = st.graph.clone();
    drop(st); // the "crash": no save, no clean exit

    let next = EditorState::new(registry(), shaders(), cfg.clone());
    let mut h = harness(next);
    assert!(h.state().offers_restore());
    h.get_by_label("Restore").click();
    h.run();
    let st = &h.state().state;
    assert_eq!(st.graph.nodes, edited.nodes);
    assert!(st.dirty, "restored work is still unsaved");
    assert_eq!(
        st.path.as_deref(),
        Some(Path::new("/tmp/not-saved-yet.ron"))
    );
    // Saving removes the recovery file.
    let dir = temp_dir("editor-autosave-out");
    h.state_mut().state.save_as(&dir.join("g.ron")).unwrap();
    assert!(!h.state().state.recovery.exists());
}

#[test]
fn quitting_with_unsaved_changes_asks_first() {
    let mut h = harness(state_with("quit", small_graph()));
    h.state_mut()
        .state
        .set_param(SPHERE, "radius", ParamValue::Scalar(0.2))
        .unwrap();
    h.run();
    assert!(h.state().title().ends_with('*'), "{}", h.state().title());
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Q);
    h.run();
    assert!(h.state().asks_unsaved());
    h.get_by_label("Cancel").click();
    h.run();
    assert!(!h.state().asks_unsaved());
    assert!(h.state().state.dirty);
}

#[test]
fn shader_export_writes_every_target() {
    let dir = temp_dir("editor-export");
    let mut st = state_with("export", small_graph());
    st.save_as(&dir.join("small.ron")).unwrap();
    let out = dir.join("out");
    let files = st
        .export_shaders(&cascades::compile::export::Target::ALL, &out)
        .unwrap();
    for ext in [
        "density.wgsl",
        "density.spv",
        "material.frag",
        "density.hlsl",
        "lib.wgsl",
    ] {
        assert!(
            files.iter().any(|f| f.to_string_lossy().ends_with(ext)),
            "{ext} in {files:?}"
        );
    }
    let _ = graph::load(&dir.join("small.ron")).unwrap();
}

#[test]
fn a_dropped_ron_file_opens_and_a_broken_one_keeps_the_graph() {
    let dir = temp_dir("editor-drop");
    let good = dir.join("dropped.ron");
    let mut g = small_graph();
    g.name = "Dropped".into();
    graph::save(&g, &good).unwrap();
    let bad = dir.join("broken.ron");
    std::fs::write(&bad, "(version: 2, nodes: [").unwrap();
    let mut h = harness(state_with("drop", small_graph()));
    let drop_file = |h: &mut Harness<'_, EditorApp>, p: &Path| {
        h.input_mut().dropped_files.push(egui::DroppedFile {
            path: Some(p.to_owned()),
            ..Default::default()
        });
        h.run();
    };
    drop_file(&mut h, &good);
    assert_eq!(h.state().state.graph.name, "Dropped");
    assert_eq!(h.state().state.path.as_deref(), Some(good.as_path()));
    assert!(h.state().title().ends_with("dropped.ron"));
    drop_file(&mut h, &bad);
    assert_eq!(
        h.state().state.graph.name,
        "Dropped",
        "the current graph stays"
    );
    let err = h.state().state.last_error.as_ref().unwrap().to_string();
    assert!(err.contains("broken.ron:1:"), "{err}");
    assert!(
        h.query_all_by_label_contains("broken.ron:1:").count() >= 1,
        "shown"
    );
}
