//! The built-in file dialog, driven through the window: File > Open into a folder and a
//! double-clicked `.ron` that opens, the same with the arrow keys and Enter; Save As with the
//! keyboard only (the name field has the focus, Enter saves), saving over a file that asks
//! first, and Esc.

use super::*;
use cascades::editor::file_dialog::DialogMode;

/// The editor on `st` with the built-in dialog, in steps short enough (50 ms) for two clicks
/// to make a double-click.
fn dialog_harness(st: EditorState) -> Harness<'static, EditorApp> {
    let mut app = EditorApp::new(st, None);
    app.set_file_dialog_mode(DialogMode::Builtin);
    let mut h = Harness::builder()
        .with_size(egui::vec2(1400.0, 800.0))
        .with_step_dt(0.05)
        .build_ui_state(|ui, app: &mut EditorApp| app.ui(ui), app);
    h.run();
    h
}

fn double_click(h: &mut Harness<'_, EditorApp>, label: &str) {
    // Half a second first, so the clicks do not continue an earlier click count.
    h.run_steps(10);
    let at = h.get_by_label(label).rect().center();
    h.hover_at(at);
    h.step();
    for pressed in [true, false, true, false] {
        h.event(egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
    }
    h.step();
    h.run();
}

/// A state whose file is `dir/start.ron`, so the dialogs start in `dir`.
fn state_in(name: &str, dir: &Path) -> EditorState {
    let mut st = state_with(name, small_graph());
    st.save_as(&dir.join("start.ron")).unwrap();
    st
}

#[test]
fn open_walks_into_a_folder_and_opens_the_picked_graph() {
    let dir = temp_dir("editor-dialog-open");
    let rocks = dir.join("rocks");
    std::fs::create_dir(&rocks).unwrap();
    let mut g = small_graph();
    g.name = "Picked".into();
    graph::save(&g, &rocks.join("picked.ron")).unwrap();
    std::fs::write(rocks.join("notes.txt"), "not a graph").unwrap();

    let mut h = dialog_harness(state_in("dialog-open", &dir));
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::O);
    h.run();
    assert!(h.state().shows_file_dialog());
    assert!(
        h.query_by_label("Open graph").is_some(),
        "the dialog's title"
    );
    assert!(h.query_by_label("start.ron").is_some());

    double_click(&mut h, "rocks");
    assert!(
        h.state().shows_file_dialog(),
        "a folder is entered, not picked"
    );
    assert!(h.query_by_label("start.ron").is_none());
    assert!(h.query_by_label("notes.txt").is_none(), "only .ron files");

    double_click(&mut h, "picked.ron");
    assert!(!h.state().shows_file_dialog());
    let st = &h.state().state;
    assert_eq!(st.graph.name, "Picked");
    assert_eq!(st.path.as_deref(), Some(rocks.join("picked.ron").as_path()));
    assert!(
        h.state().title().contains("picked.ron"),
        "{}",
        h.state().title()
    );
}

#[test]
fn open_works_from_the_keyboard_alone() {
    let dir = temp_dir("editor-dialog-keys");
    let rocks = dir.join("rocks");
    std::fs::create_dir(&rocks).unwrap();
    let mut g = small_graph();
    g.name = "Keyed".into();
    graph::save(&g, &rocks.join("keyed.ron")).unwrap();

    let mut h = dialog_harness(state_in("dialog-keys", &dir));
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::O);
    h.run();
    // Down selects the first entry (the folder), Enter enters it; then the file.
    for _ in 0..2 {
        h.key_press(egui::Key::ArrowDown);
        h.run();
        h.key_press(egui::Key::Enter);
        h.run();
    }
    assert!(!h.state().shows_file_dialog());
    assert_eq!(h.state().state.graph.name, "Keyed");
}

#[test]
fn save_as_takes_a_typed_name_and_asks_before_replacing() {
    let dir = temp_dir("editor-dialog-save");
    let mut h = dialog_harness(state_in("dialog-save", &dir));

    // The name field has the focus with "start" selected: typing replaces the name and keeps
    // the extension, Enter saves.
    h.key_press_modifiers(
        egui::Modifiers::COMMAND | egui::Modifiers::SHIFT,
        egui::Key::S,
    );
    h.run();
    assert!(h.state().shows_file_dialog());
    h.event(egui::Event::Text("copy".into()));
    h.run();
    h.key_press(egui::Key::Enter);
    h.run();
    assert!(!h.state().shows_file_dialog());
    assert_eq!(
        h.state().state.path.as_deref(),
        Some(dir.join("copy.ron").as_path())
    );
    assert!(dir.join("copy.ron").is_file());

    // Over an existing file: asked first; "Keep it" writes nothing, "Replace" writes.
    std::fs::write(dir.join("start.ron"), "old").unwrap();
    h.key_press_modifiers(
        egui::Modifiers::COMMAND | egui::Modifiers::SHIFT,
        egui::Key::S,
    );
    h.run();
    h.get_by_label("start.ron").click();
    h.run();
    h.get_by_label("Save").click();
    h.run();
    assert!(h.query_by_label_contains("already exists").is_some());
    h.get_by_label("Keep it").click();
    h.run();
    assert_eq!(
        std::fs::read_to_string(dir.join("start.ron")).unwrap(),
        "old"
    );
    h.get_by_label("Save").click();
    h.run();
    h.get_by_label("Replace").click();
    h.run();
    assert!(!h.state().shows_file_dialog());
    assert_ne!(
        std::fs::read_to_string(dir.join("start.ron")).unwrap(),
        "old"
    );
    assert_eq!(
        h.state().state.path.as_deref(),
        Some(dir.join("start.ron").as_path())
    );

    // Esc cancels: nothing written, the document stays where it is.
    h.key_press_modifiers(
        egui::Modifiers::COMMAND | egui::Modifiers::SHIFT,
        egui::Key::S,
    );
    h.run();
    assert!(h.state().shows_file_dialog());
    h.key_press(egui::Key::Escape);
    h.run();
    assert!(!h.state().shows_file_dialog());
    assert_eq!(
        h.state().state.path.as_deref(),
        Some(dir.join("start.ron").as_path())
    );
}

#[test]
fn recent_folders_are_one_click_away() {
    let dir = temp_dir("editor-dialog-recent");
    let (far, near) = (dir.join("far/away"), dir.join("near"));
    std::fs::create_dir_all(&far).unwrap();
    std::fs::create_dir_all(&near).unwrap();
    let mut st = state_in("dialog-recent", &near);
    // A file used earlier, in another folder: its folder is offered.
    st.save_as(&far.join("earlier.ron")).unwrap();
    st.save_as(&near.join("start.ron")).unwrap();
    let mut h = dialog_harness(st);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::O);
    h.run();
    assert!(h.query_by_label("Recent folders:").is_some());
    assert!(h.query_by_label("earlier.ron").is_none(), "starts in near/");
    h.get_by_label("away").click();
    h.run();
    assert!(
        h.query_by_label("earlier.ron").is_some(),
        "one click went to far/away"
    );
}
