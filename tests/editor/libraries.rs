//! The node and shader libraries: broken node code, hot reload of `nodes/`.

use super::*;

/// A copy of `nodes/` to break files in.
fn nodes_copy(name: &str) -> PathBuf {
    let dst = temp_dir(&format!("editor-nodes-{name}"));
    copy_dir(&root().join("nodes"), &dst);
    dst
}

fn copy_dir(src: &Path, dst: &Path) {
    std::fs::create_dir_all(dst).unwrap();
    for e in std::fs::read_dir(src).unwrap() {
        let p = e.unwrap().path();
        let to = dst.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_dir(&p, &to);
        } else {
            std::fs::copy(&p, &to).unwrap();
        }
    }
}

#[test]
fn a_node_with_broken_wgsl_is_marked_and_the_last_good_graph_stays() {
    let nodes = nodes_copy("broken");
    let mut st = EditorState::new(registry(), shaders(), config("broken", Some(nodes.clone())));
    st.set_document(small_graph(), None);
    let good = st.compiled.as_ref().unwrap().library.clone();
    // A new node type whose body does not compile.
    std::fs::write(
        nodes.join("math/wobble.ron"),
        r#"(
    id: "wobble", title: "Wobble", category: "math", doc: "Broken on purpose.",
    inputs: [(name: "a", ty: Scalar, default: Some(Scalar(0.0)))],
    outputs: [(name: "out_value", ty: Scalar)],
    body: "return a +* 2.0;",
)"#,
    )
    .unwrap();
    st.reload_library();
    assert!(st.library_error.is_none(), "{:?}", st.library_error);
    let w = st.add_node("wobble", [250.0, 40.0]).unwrap();
    st.connect(PortRef::new(SPHERE, "d"), PortRef::new(w, "a"))
        .unwrap();
    st.connect(
        PortRef::new(w, "out_value"),
        PortRef::new(OUTPUT, "density"),
    )
    .unwrap();
    let err = st.compile_error.clone().expect("the compile fails");
    assert_eq!(
        err.node,
        Some(w),
        "the error is on the broken node: {err:?}"
    );
    assert!(st.node_error(w).is_some());
    assert_eq!(
        st.compiled.as_ref().unwrap().library,
        good,
        "the last good compiled graph stays in use"
    );
    // The node is drawn with its error.
    let mut h = harness(st);
    let first_words: String = err.message.chars().take(20).collect();
    assert!(
        h.query_all_by_label_contains(&first_words).count() >= 2,
        "the error is on the node and in the status bar"
    );
    assert_eq!(
        h.state().state.compile_error.as_ref().unwrap().node,
        Some(w)
    );
    // Undo the connection: the graph compiles again.
    h.state_mut().state.undo();
    assert!(h.state().state.compile_error.is_none());
}

#[test]
fn hot_reload_keeps_the_last_good_library_on_a_broken_file() {
    let nodes = nodes_copy("hot");
    let mut st = EditorState::new(registry(), shaders(), config("hot", Some(nodes.clone())));
    st.set_document(small_graph(), None);
    let types = st.registry.len();
    let file = nodes.join("basis/sphere.ron");
    let text = std::fs::read_to_string(&file).unwrap();
    // A good edit: the new title shows up.
    std::fs::write(&file, text.replace("title: \"Sphere\"", "title: \"Ball\"")).unwrap();
    st.reload_library();
    assert_eq!(st.registry.get("sphere").unwrap().title, "Ball");
    // A broken edit: the error is shown and the library in use stays.
    std::fs::write(&file, "(id: \"sphere\", title: ").unwrap();
    st.reload_library();
    let err = st.library_error.clone().expect("an error");
    assert!(err.contains("sphere.ron:1:"), "{err}");
    assert_eq!(st.registry.len(), types);
    assert_eq!(st.registry.get("sphere").unwrap().title, "Ball");
    assert!(st.compiled.is_some() && st.compile_error.is_none());
    // And the watcher notices changes by itself.
    let seen = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = seen.clone();
    let mut hot = cascades::editor::HotReload::new(&[nodes.as_path()], move || {
        flag.store(true, std::sync::atomic::Ordering::SeqCst)
    })
    .unwrap();
    std::fs::write(&file, &text).unwrap();
    let start = std::time::Instant::now();
    let mut due = false;
    while start.elapsed() < std::time::Duration::from_secs(5) && !due {
        std::thread::sleep(std::time::Duration::from_millis(50));
        due = hot.poll().0;
    }
    assert!(
        due && seen.load(std::sync::atomic::Ordering::SeqCst),
        "the watcher saw the edit"
    );
}

#[test]
fn the_running_app_reloads_an_edited_node_file() {
    let nodes = nodes_copy("app-hot");
    let mut st = EditorState::new(
        registry(),
        shaders(),
        config("app-hot", Some(nodes.clone())),
    );
    st.set_document(small_graph(), None);
    let mut h = harness(st);
    let ctx = h.ctx.clone();
    h.state_mut().watch_libraries(&ctx);
    let file = nodes.join("basis/box.ron");
    let text = std::fs::read_to_string(&file).unwrap();
    std::fs::write(&file, text.replace("title: \"Box\"", "title: \"Crate\"")).unwrap();
    let start = std::time::Instant::now();
    while h.state().state.registry.get("box").unwrap().title != "Crate" {
        assert!(start.elapsed().as_secs() < 10, "the edit was picked up");
        std::thread::sleep(std::time::Duration::from_millis(50));
        h.step();
    }
    h.run();
    // The node in the graph view shows the new title.
    h.get_by_label("Crate");
}
