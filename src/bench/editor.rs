//! Whole editor frames at 1600 x 900 without a window, through the editor's own API
//! ([`crate::editor::measure_frames`]): UI, tessellation and the preview's GPU work; each graph
//! twice, node thumbnails off and then on for every node (View > Node thumbnails).

use super::{round3, BenchError, EditorFrameLine, Line, Sink};
use crate::editor::{self, preview::PreviewVolume, EditorApp, EditorConfig, EditorState};
use crate::graph::Graph;
use crate::Library;

/// The window size measured, in points.
const WINDOW_PT: [f32; 2] = [1600.0, 900.0];

/// Two `editor_frame` lines per graph, thumbnails off and on. `dims` sets the preview volume
/// (none: the editor's own choice, the draft volume on software adapters).
pub fn editor_frames(
    lib: &Library,
    graphs: &[(String, Graph)],
    dims: Option<[u32; 3]>,
    runs: usize,
    sink: &mut dyn Sink,
) -> Result<(), BenchError> {
    let render_state = editor::headless_render_state().map_err(BenchError::Editor)?;
    sink.adapter(&render_state.adapter.get_info().name);
    for ((name, g), thumbnails) in graphs.iter().flat_map(|g| [(g, false), (g, true)]) {
        let config = EditorConfig {
            // A bench must not touch the user's autosave and recent files.
            state_dir: std::env::temp_dir().join("cascades-bench-state"),
            ..EditorConfig::from_env()
        };
        let mut st = EditorState::new(lib.nodes.clone(), lib.shaders.clone(), config);
        st.set_document(g.clone(), None);
        let mut app = EditorApp::new(st, Some(render_state.clone()));
        if let Some(dims) = dims {
            app.state.graph.settings.dims = dims;
            app.preview.volume = PreviewVolume::Graph;
        }
        app.view.thumbnails.set_all(thumbnails);
        let t = editor::measure_frames(&mut app, WINDOW_PT, runs);
        sink.line(&Line::EditorFrame(EditorFrameLine {
            graph: name.clone(),
            nodes: g.nodes.len(),
            preview_dims: app.preview.scene_dims(),
            triangles: app.preview.stats.triangles,
            thumbnails,
            thumbnails_longest_ms: thumbnails
                .then(|| round3(app.view.thumbnails.stats.longest_update_ms)),
            frames: editor::FrameTimes {
                idle_ms: round3(t.idle_ms),
                orbit_ms: round3(t.orbit_ms),
                paused_ms: round3(t.paused_ms),
                paused_orbit_ms: round3(t.paused_orbit_ms),
                param_frame_ms: round3(t.param_frame_ms),
                param_to_mesh_ms: round3(t.param_to_mesh_ms),
                param_to_first_mesh_ms: round3(t.param_to_first_mesh_ms),
                shading_param_frame_ms: t.shading_param_frame_ms.map(round3),
                shading_param_to_picture_ms: t.shading_param_to_picture_ms.map(round3),
                drag_frame_ms: round3(t.drag_frame_ms),
                topology_frame_ms: round3(t.topology_frame_ms),
                topology_to_mesh_ms: round3(t.topology_to_mesh_ms),
                topology_back_to_mesh_ms: t.topology_back_to_mesh_ms.map(round3),
            },
        }));
    }
    Ok(())
}
