//! Node thumbnails on the software adapter: off until asked for, toggled by `T` on the
//! selected nodes and by View > Node thumbnails, computed on the preview's device, and redrawn after a
//! param edit without a new stage.

use super::*;

/// Frames until neither the preview nor the thumbnails have work under way.
fn settle_all(h: &mut Harness<'_, EditorApp>) {
    let start = std::time::Instant::now();
    while h.state().busy() {
        assert!(start.elapsed().as_secs() < 300, "the thumbnails never came");
        h.step();
    }
}

/// `T` with `node` selected.
fn press_t(h: &mut Harness<'_, EditorApp>, node: NodeId) {
    super::node_habits::key(h, &[node], egui::Key::T, egui::Modifiers::NONE);
}

/// Pixels of a heat map that show rock (warm: more red than blue), of all its pixels.
fn rock_pixels(h: &Harness<'_, EditorApp>, node: NodeId) -> (usize, usize) {
    let picture = h
        .state()
        .view
        .thumbnails
        .picture(node)
        .unwrap_or_else(|| panic!("node {node} has a picture"));
    let rock = picture.pixels.iter().filter(|c| c.r() > c.b()).count();
    (rock, picture.pixels.len())
}

#[test]
fn thumbnails_toggle_per_node_and_for_all_and_follow_a_param_edit() {
    let mut h = gpu_harness(
        state_with("thumbnails", small_graph()),
        egui::vec2(1000.0, 600.0),
    );
    settle_all(&mut h);
    let thumbs = |h: &Harness<'_, EditorApp>| h.state().view.thumbnails.stats;
    assert!(
        h.state()
            .view
            .thumbnails
            .shown_nodes(&h.state().state)
            .is_empty(),
        "off until asked for"
    );
    assert_eq!(thumbs(&h).builds, 0);

    // T on the selected sphere shows its thumbnail, and only its.
    press_t(&mut h, SPHERE);
    assert_eq!(
        h.state().view.thumbnails.shown_nodes(&h.state().state),
        [SPHERE]
    );
    settle_all(&mut h);
    h.run();
    assert_eq!(thumbs(&h).builds, 1);
    assert!(thumbs(&h).pictures >= 1);
    // On a device that cannot be shared between threads (GL), a device of their own.
    let preview_one_thread = h.state().preview.live().unwrap().ctx().one_thread();
    assert_eq!(
        h.state().view.thumbnails.on_own_device(),
        preview_one_thread
    );
    assert!(h.state().view.thumbnails.texture(SPHERE).is_some());
    assert!(h.state().view.thumbnails.picture(BOX).is_none());
    let (rock, all) = rock_pixels(&h, SPHERE);
    assert!(
        rock > 0 && rock < all,
        "the sphere's slice shows rock and air: {rock} of {all}"
    );

    // A param edit redraws the picture from the same stage.
    let before = thumbs(&h);
    h.state_mut()
        .state
        .set_param(SPHERE, "radius", ParamValue::Scalar(0.3))
        .unwrap();
    // The next frame writes the probe's params and runs its grid again.
    h.step();
    settle_all(&mut h);
    let after = thumbs(&h);
    assert_eq!(after.builds, before.builds, "no new stage for a param edit");
    assert!(after.pictures > before.pictures, "a new picture");
    let (smaller, _) = rock_pixels(&h, SPHERE);
    assert!(
        smaller < rock,
        "a smaller sphere shows less rock: {rock} -> {smaller}"
    );

    // T again hides it.
    press_t(&mut h, SPHERE);
    settle_all(&mut h);
    assert!(h.state().view.thumbnails.picture(SPHERE).is_none());

    // View > Node thumbnails shows every node's, the unconnected box and the output's too.
    h.get_by_label("View").click();
    h.run();
    h.get_by_label("Node thumbnails").click();
    // The thumbnails' build keeps frames coming: step, not run.
    h.step();
    assert!(h.state().view.thumbnails.all());
    settle_all(&mut h);
    for node in [SPHERE, BOX, OUTPUT] {
        let (rock, all) = rock_pixels(&h, node);
        assert!(rock > 0 && rock < all, "node {node}: {rock} of {all}");
    }
    // The output's thumbnail is the density itself: the sphere's.
    assert_eq!(rock_pixels(&h, OUTPUT), rock_pixels(&h, SPHERE));

    // And off again for all.
    h.state_mut().view.thumbnails.set_all(false);
    h.run();
    assert!(h
        .state()
        .view
        .thumbnails
        .shown_nodes(&h.state().state)
        .is_empty());
    assert!(h.state().view.thumbnails.picture(BOX).is_none());
}

#[test]
fn on_a_software_adapter_thumbnails_and_preview_take_turns_after_a_topology_edit() {
    let mut h = gpu_harness(
        state_with("thumbnail-turns", small_graph()),
        egui::vec2(1000.0, 600.0),
    );
    h.state_mut().view.thumbnails.set_all(true);
    h.step();
    settle_all(&mut h);
    let builds = h.state().view.thumbnails.stats.builds;
    assert!(builds >= 1);
    let progressive = h.state().preview.progressive();

    // A topology edit (the preview switches to the sphere) while the preview plays.
    h.state_mut().preview.playing = true;
    h.state_mut()
        .state
        .set_preview(Some(PortRef::new(SPHERE, "d")));
    let start = std::time::Instant::now();
    let (mut preview_first, mut held_frames) = (false, 0);
    // The frame of the edit, then frames until nothing is under way.
    let mut first = true;
    while std::mem::take(&mut first) || h.state().busy() {
        assert!(start.elapsed().as_secs() < 300, "the edit never settled");
        // Building their stage, running its grid or making their pictures.
        let thumbs_busy = h.state().view.thumbnails.busy();
        let renders = h.state().preview.stats.renders;
        h.step();
        let app = h.state();
        if progressive {
            // The thumbnails' stage is built only once the preview has its new rock...
            if app.preview.busy() {
                assert!(
                    !app.view.thumbnails.building(),
                    "the thumbnails' build started while the preview was rebuilding"
                );
                preview_first = true;
            }
            // ...and while the thumbnails are at work, the water and the swarm wait: no new
            // picture beside their grid's bands.
            if thumbs_busy {
                assert_eq!(
                    app.preview.stats.renders, renders,
                    "a picture while the thumbnails were at work"
                );
                held_frames += 1;
            }
        }
    }
    assert_eq!(h.state().view.thumbnails.stats.builds, builds + 1);
    if progressive {
        assert!(preview_first && held_frames > 0);
        // Once the stage is in, the playing preview draws again.
        let renders = h.state().preview.stats.renders;
        h.step();
        h.step();
        assert!(h.state().preview.stats.renders > renders);
    }
}

/// A param edit that no shown thumbnail reads (the albedo's colour, with only the sphere's
/// thumbnail shown) runs nothing again; one of the sphere's does, and with the colour's own
/// thumbnail shown the colour's edit does too.
#[test]
fn an_edit_no_shown_thumbnail_reads_runs_nothing_again() {
    let (g, colour) = small_graph_coloured();
    let mut h = gpu_harness(
        state_with("thumbnails-unread", g),
        egui::vec2(1000.0, 600.0),
    );
    settle_all(&mut h);
    let pictures = |h: &Harness<'_, EditorApp>| h.state().view.thumbnails.stats.pictures;
    let edit = |h: &mut Harness<'_, EditorApp>, node, name: &str, value| {
        h.state_mut().state.set_param(node, name, value).unwrap();
        h.step();
        settle_all(h);
    };
    press_t(&mut h, SPHERE);
    settle_all(&mut h);
    let shown = pictures(&h);
    assert!(shown >= 1);
    edit(
        &mut h,
        colour,
        "color",
        ParamValue::Vector(vec![0.9, 0.1, 0.1]),
    );
    assert_eq!(pictures(&h), shown, "the colour is no probe's");
    edit(&mut h, SPHERE, "radius", ParamValue::Scalar(0.3));
    assert!(pictures(&h) > shown, "the radius is the sphere's");

    let before = pictures(&h);
    press_t(&mut h, colour);
    settle_all(&mut h);
    let both = pictures(&h);
    assert!(both > before);
    edit(
        &mut h,
        colour,
        "color",
        ParamValue::Vector(vec![0.1, 0.9, 0.1]),
    );
    assert!(pictures(&h) > both, "the colour is its own thumbnail's");
}
