//! Scene data: waterfalls added along rays, moved by dragging their markers and removed; the
//! swarm.

use super::*;

/// A sphere of radius 0.5 at the origin sampled on 32^3 texels over [-1, 1]^3 (rock inside).
fn sphere_volume() -> cascades::volume::Volume {
    let n = 32u32;
    let voxel = 2.0 / (n - 1) as f32;
    let mut data = Vec::new();
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let p = glam::Vec3::new(x as f32, y as f32, z as f32) * voxel - 1.0;
                data.push(0.5 - p.length());
            }
        }
    }
    cascades::volume::Volume {
        dims: [n; 3],
        origin: [-1.0; 3],
        voxel_size: voxel,
        data,
    }
}

#[test]
fn a_waterfall_added_along_a_ray_is_saved_and_undone() {
    let mut st = state_with("waterfall-ray", small_graph());
    let vol = sphere_volume();
    // A ray that misses the rock adds nothing.
    let missed = st.add_waterfall_at_ray(&vol, glam::vec3(0.9, 3.0, 0.9), glam::Vec3::NEG_Y);
    assert_eq!(missed, None);
    assert!(st.graph.waterfalls.is_empty());
    assert!(!st.dirty);
    // Straight down onto the top of the sphere: the source sits in air just above it.
    let i = st
        .add_waterfall_at_ray(&vol, glam::vec3(0.0, 3.0, 0.0), glam::Vec3::NEG_Y)
        .expect("the ray meets the rock");
    assert_eq!(i, 0);
    assert_eq!(st.graph.waterfalls.len(), 1);
    let w = st.graph.waterfalls[0];
    assert!(
        w.position[1] > 0.5 && w.position[1] < 0.8,
        "{:?}",
        w.position
    );
    assert!(cascades::volume::sample_density(&vol, w.position.into()) < 0.0);
    assert!(st.dirty);
    assert_eq!(st.undo_len(), 1);
    // A drag of the rate is one undo step; it is clamped to the file's range.
    let mut edited = w;
    for rate in [2000.0, 2500.0, 1.0e9] {
        edited.rate = rate;
        st.set_waterfall(0, edited);
    }
    st.end_gesture();
    assert_eq!(st.graph.waterfalls[0].rate, graph::MAX_WATERFALL_RATE);
    assert_eq!(st.undo_len(), 2);
    // Saved in the graph file.
    let path = temp_dir("waterfall-ray-file").join("w.ron");
    st.save_as(&path).unwrap();
    assert_eq!(graph::load(&path).unwrap().waterfalls, st.graph.waterfalls);
    // Delete, then undo everything back to no waterfall.
    st.remove_waterfall(0);
    assert!(st.graph.waterfalls.is_empty());
    assert!(st.undo());
    assert_eq!(st.graph.waterfalls[0].rate, graph::MAX_WATERFALL_RATE);
    assert!(st.undo());
    assert_eq!(st.graph.waterfalls, vec![w]);
    assert!(st.undo());
    assert!(st.graph.waterfalls.is_empty(), "undo removes the waterfall");
    assert!(st.redo());
    assert_eq!(st.graph.waterfalls, vec![w]);
}

#[test]
fn a_swarm_count_edit_is_saved_and_undone() {
    let mut st = state_with("swarm-count", small_graph());
    assert!(st.graph.swarm.is_none());
    let before = st.swarm_revision;
    let compiled = st.compiled_revision;
    let mut sw = st.graph.swarm_or_default();
    sw.count = 300;
    st.set_swarm(sw.clone()).unwrap();
    sw.count = 500;
    st.set_swarm(sw.clone()).unwrap();
    st.end_gesture();
    assert_eq!(st.graph.swarm_or_default().count, 500);
    assert_eq!(st.undo_len(), 1, "a drag is one undo step");
    assert!(st.dirty);
    assert!(st.swarm_revision > before, "the preview rebuilds the swarm");
    assert_eq!(st.compiled_revision, compiled, "no recompile");
    // Out of range: refused with the field's name, nothing changes.
    let mut bad = sw.clone();
    bad.speed = 0.0;
    assert!(st
        .set_swarm(bad)
        .unwrap_err()
        .to_string()
        .contains("swarm.speed"));
    assert_eq!(st.undo_len(), 1);
    let path = temp_dir("swarm-count-file").join("s.ron");
    st.save_as(&path).unwrap();
    assert_eq!(graph::load(&path).unwrap().swarm_or_default().count, 500);
    assert!(st.undo());
    assert!(st.graph.swarm.is_none());
    assert_eq!(st.graph.swarm_or_default().count, 2000);
    assert!(st.dirty);
}

#[test]
fn a_click_on_the_rock_in_add_waterfall_mode_adds_one() {
    let mut h = gpu_harness(
        state_with("gpu-click", small_graph()),
        egui::vec2(900.0, 600.0),
    );
    settle(&mut h);
    let rect = h.state().preview.picture_rect();
    assert!(rect.width() > 16.0, "{rect:?}");
    let click_centre = |h: &mut Harness<'_, EditorApp>| {
        click(h, rect.center());
        h.step();
    };
    // Outside the mode a click only orbits (nothing is added).
    click_centre(&mut h);
    assert!(h.state().state.graph.waterfalls.is_empty());
    h.state_mut().preview.placing = true;
    click_centre(&mut h);
    let app = h.state();
    assert_eq!(
        app.state.graph.waterfalls.len(),
        1,
        "{:?}",
        app.state.current_notice()
    );
    let p = glam::Vec3::from(app.state.graph.waterfalls[0].position);
    // The sphere (radius 0.8) is what the middle of the picture shows: the source sits on it.
    assert!((p.length() - 0.8).abs() < 0.25, "{p}");
    assert_eq!(app.state.undo_len(), 1);
    // One waterfall per press of the button: the mode ends with the click...
    assert!(
        !app.preview.placing,
        "Add waterfall places one and returns to normal"
    );
    click_centre(&mut h);
    assert_eq!(
        h.state().state.graph.waterfalls.len(),
        1,
        "a later click orbits"
    );
    // ... unless Shift is held, which keeps placing (away from the first one's marker, which a
    // press would grab).
    h.state_mut().preview.placing = true;
    let beside = rect.center() + egui::vec2(-14.0, 10.0);
    h.hover_at(beside);
    h.step();
    for pressed in [true, false] {
        h.event_modifiers(
            egui::Event::PointerButton {
                pos: beside,
                button: egui::PointerButton::Primary,
                pressed,
                modifiers: egui::Modifiers::SHIFT,
            },
            egui::Modifiers::SHIFT,
        );
    }
    h.run();
    settle(&mut h);
    h.step();
    let app = h.state();
    assert_eq!(
        app.state.graph.waterfalls.len(),
        2,
        "{:?} {:?}",
        app.state.current_notice(),
        app.state.last_error
    );
    assert!(h.state().preview.placing, "Shift+click keeps placing");
}

#[test]
fn moving_a_waterfall_along_rays_is_one_undo_step() {
    let mut st = state_with("waterfall-move", small_graph());
    let vol = sphere_volume();
    st.add_waterfall_at_ray(&vol, glam::vec3(0.0, 3.0, 0.0), glam::Vec3::NEG_Y)
        .expect("the ray meets the rock");
    let mut w = st.graph.waterfalls[0];
    w.rate = 1234.0;
    w.spread = 0.3;
    st.set_waterfall(0, w);
    st.end_gesture();
    let steps = st.undo_len();
    // Two moves of one drag: onto the +X side, then onto the +Z side of the sphere.
    assert!(st.move_waterfall_to_ray(0, &vol, glam::vec3(3.0, 0.0, 0.0), glam::Vec3::NEG_X));
    assert!(st.move_waterfall_to_ray(0, &vol, glam::vec3(0.0, 0.0, 3.0), glam::Vec3::NEG_Z));
    st.end_gesture();
    let moved = st.graph.waterfalls[0];
    let hit =
        cascades::volume::waterfall_source(&vol, glam::vec3(0.0, 0.0, 3.0), glam::Vec3::NEG_Z)
            .unwrap();
    assert_eq!(moved.position, hit.to_array());
    assert!(moved.position[2] > 0.5, "{:?}", moved.position);
    assert_eq!((moved.rate, moved.spread), (1234.0, 0.3));
    assert_eq!(st.undo_len(), steps + 1, "a drag is one undo step");
    // A ray past the rock, or a waterfall that is not there, changes nothing.
    assert!(!st.move_waterfall_to_ray(0, &vol, glam::vec3(0.9, 3.0, 0.9), glam::Vec3::NEG_Y));
    assert!(!st.move_waterfall_to_ray(1, &vol, glam::vec3(0.0, 3.0, 0.0), glam::Vec3::NEG_Y));
    assert_eq!(st.graph.waterfalls, vec![moved]);
    assert_eq!(st.undo_len(), steps + 1);
    assert!(st.undo());
    assert_eq!(st.graph.waterfalls, vec![w], "one undo puts it back");
}

#[test]
fn dragging_a_waterfall_marker_moves_it_and_delete_over_it_removes_it() {
    // A cube of a box, which the sphere fills in the picture (the preview frames the box).
    let mut g = small_graph();
    g.settings.dims = [64, 64, 64];
    let mut h = gpu_harness(state_with("gpu-drag", g), egui::vec2(900.0, 600.0));
    settle(&mut h);
    // A waterfall on top of the sphere, with its own rate and spread.
    h.state_mut()
        .preview
        .place_waterfall_along(glam::vec3(0.0, 0.95, 0.0), glam::Vec3::NEG_Y);
    h.step();
    h.run();
    assert_eq!(h.state().state.graph.waterfalls.len(), 1);
    let mut before = h.state().state.graph.waterfalls[0];
    before.rate = 1234.0;
    before.spread = 0.3;
    h.state_mut().state.set_waterfall(0, before);
    h.state_mut().state.end_gesture();
    let app = h.state();
    let camera = app.preview.camera;
    let steps = app.state.undo_len();
    let rect = app.preview.picture_rect();
    let markers = app.preview.waterfall_markers(&app.state);
    assert_eq!(markers.len(), 1, "{markers:?} in {rect:?}");
    let marker = markers[0].1;
    // Down to the middle of the picture, where the sphere faces the camera.
    let target = rect.center();
    assert!(marker.distance(target) > 40.0, "{marker:?} {target:?}");
    let (origin, dir) = app.preview.ray_at(rect, target);
    drag(&mut h, marker, target);
    let app = h.state();
    assert_eq!(
        app.preview.camera, camera,
        "dragging a marker does not orbit"
    );
    assert_eq!(app.state.undo_len(), steps + 1, "a drag is one undo step");
    let after = app.state.graph.waterfalls[0];
    let p = glam::Vec3::from(after.position);
    assert!((p.length() - 0.8).abs() < 0.25, "{p}");
    let off_ray = (p - origin).cross(dir).length();
    assert!(
        off_ray < 0.15,
        "{p} is {off_ray} from the ray under the pointer"
    );
    assert!(p.distance(before.position.into()) > 0.3, "{p}");
    assert_eq!((after.rate, after.spread), (before.rate, before.spread));
    assert!(app.state.last_error.is_none(), "{:?}", app.state.last_error);
    // Delete over the marker removes the waterfall, not the selected node.
    let marker = app.preview.waterfall_markers(&app.state)[0].1;
    let title = label_in_node(&h, BOX, "Box").center();
    click(&mut h, title);
    h.run();
    assert_eq!(h.state().state.selection, vec![BOX]);
    h.hover_at(marker);
    h.step();
    h.key_press(egui::Key::Delete);
    h.step();
    let st = &h.state().state;
    assert!(st.graph.waterfalls.is_empty());
    assert!(
        st.graph.nodes.contains_key(&BOX),
        "the graph view deleted too"
    );
    assert_eq!(st.undo_len(), steps + 2);
    h.state_mut().state.undo();
    assert_eq!(h.state().state.graph.waterfalls, vec![after]);
}

#[test]
fn shift_wheel_and_page_keys_travel_along_y_over_the_preview() {
    let mut h = gpu_harness(
        state_with("gpu-travel", small_graph()),
        egui::vec2(900.0, 600.0),
    );
    settle(&mut h);
    let centre = h.state().preview.picture_rect().center();
    h.hover_at(centre);
    h.run();
    let y0 = h.state().preview.camera.target.y;
    let zoom0 = h.state().preview.camera.distance;
    // Shift+wheel arrives as horizontal scroll (as winit delivers it on X11 and elsewhere).
    h.event_modifiers(
        egui::Event::MouseWheel {
            unit: egui::MouseWheelUnit::Point,
            delta: egui::vec2(120.0, 0.0),
            phase: egui::TouchPhase::Move,
            modifiers: egui::Modifiers::SHIFT,
        },
        egui::Modifiers::SHIFT,
    );
    h.run();
    let y1 = h.state().preview.camera.target.y;
    assert!(y1 > y0 + 0.1, "Shift+wheel travels up: {y0} -> {y1}");
    assert_eq!(
        h.state().preview.camera.distance,
        zoom0,
        "and does not zoom"
    );
    h.key_press(egui::Key::PageDown);
    h.run();
    let y2 = h.state().preview.camera.target.y;
    assert!(y2 < y1 - 0.25, "Page Down travels down: {y1} -> {y2}");
    h.key_press(egui::Key::PageUp);
    h.run();
    let y3 = h.state().preview.camera.target.y;
    assert!((y3 - y1).abs() < 1e-4, "Page Up travels back: {y2} -> {y3}");
}
