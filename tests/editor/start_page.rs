//! The "New from preset" page: every shipped preset listed, thumbnails rendered in the
//! background and cached on disk, a click opens the preset as a new unsaved document.

use super::*;

#[test]
fn the_start_page_lists_the_presets_renders_their_thumbnails_and_opens_one() {
    let st = state_with("start-page", small_graph());
    let cache = st.config.state_dir.join("thumbnails");
    let mut h = harness(st);
    h.state_mut().start_page.show();
    h.step();
    assert!(h.query_by_label("New from preset").is_some());
    let names = cascades::preset_names();
    assert!(names.len() >= 8);
    for name in &names {
        assert!(
            h.query_by_label(&name.replace('_', " ")).is_some(),
            "{name} is listed"
        );
    }
    // The thumbnails come from a worker; the page keeps answering meanwhile.
    let t = std::time::Instant::now();
    while h.state().start_page.thumbnails().unwrap().ready() < names.len() {
        assert!(t.elapsed().as_secs() < 300, "thumbnails took too long");
        std::thread::sleep(std::time::Duration::from_millis(50));
        h.step();
    }
    let cached = std::fs::read_dir(&cache).unwrap().count();
    assert_eq!(cached, names.len(), "one cached picture per preset");

    h.get_by_label("caves").click();
    h.run_steps(3);
    let st = &h.state().state;
    assert_eq!(st.graph.name, "Caves");
    assert_eq!(st.preset.as_deref(), Some("caves"));
    assert!(st.path.is_none(), "a new, unsaved document");
    assert!(!h.state().start_page.open, "the page closes");

    // File > Open Preset lists them with their thumbnails too; a pick opens it.
    h.get_by_label("File").click();
    h.run();
    h.get_by_label("Open Preset ⏵").hover();
    h.run();
    for name in &names {
        assert!(
            h.query_all_by_label(&name.replace('_', " ")).count() >= 1,
            "{name} is in the menu"
        );
    }
    h.get_by_label("arches").click();
    h.run_steps(3);
    let st = &h.state().state;
    assert_eq!(st.preset.as_deref(), Some("arches"));
    assert!(st.path.is_none(), "a new, unsaved document");
}

#[test]
fn escape_closes_the_start_page_and_keeps_the_document() {
    let mut h = harness(state_with("start-page-escape", small_graph()));
    h.state_mut().start_page.show();
    h.step();
    assert!(h.query_by_label("New from preset").is_some());
    h.key_press(egui::Key::Escape);
    h.run_steps(2);
    assert!(!h.state().start_page.open, "the page closes");
    assert!(h.query_by_label("New from preset").is_none());
    assert_eq!(h.state().state.graph.name, "small", "the document stays");
}
