//! A picture of the editor without a window: the app runs its frames headless on the preview's
//! adapter until the preview has settled, and the last frame's egui output is drawn into a
//! texture and saved as a PNG (`cascades screenshot`, which makes the README's picture).

use super::{headless_render_state, EditorApp, EditorConfig, EditorState};
use crate::gpu::GpuContext;
use eframe::egui;
use eframe::egui_wgpu;
use std::path::Path;

/// Most frames run before the picture is taken, however busy the preview still is.
const MAX_FRAMES: usize = 400;

/// Opens `graph` as the editor would (named `name` in the title), runs frames at `size`
/// points until the preview is idle, and writes the window's picture to `out` (atomically).
pub fn screenshot(
    graph: crate::graph::Graph,
    library: &crate::Library,
    size: [u32; 2],
    out: &Path,
) -> Result<(), String> {
    let rs = headless_render_state()?;
    let config = EditorConfig {
        // A picture must not touch the user's autosave and recent files.
        state_dir: std::env::temp_dir().join("cascades-screenshot-state"),
        ..EditorConfig::from_env()
    };
    let mut st = EditorState::new(library.nodes.clone(), library.shaders.clone(), config);
    st.set_document(graph, None);
    let mut app = EditorApp::new(st, Some(rs.clone()));
    app.view.request_frame_all();
    let ctx = egui::Context::default();
    let input = || egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(
            egui::Pos2::ZERO,
            egui::vec2(size[0] as f32, size[1] as f32),
        )),
        ..Default::default()
    };
    let mut output = None;
    let mut quiet = 0;
    for _ in 0..MAX_FRAMES {
        let out = ctx.run_ui(input(), |ui| app.ui(ui));
        {
            let mut renderer = rs.renderer.write();
            for (id, delta) in &out.textures_delta.set {
                renderer.update_texture(&rs.device, &rs.queue, *id, delta);
            }
        }
        let free = out.textures_delta.free.clone();
        output = Some(out);
        // A few idle frames after the last rebuild: the layout and the picture are final.
        quiet = if app.preview.busy() { 0 } else { quiet + 1 };
        if quiet >= 4 {
            break;
        }
        let mut renderer = rs.renderer.write();
        for id in free {
            renderer.free_texture(&id);
        }
    }
    let output = output.ok_or("the editor drew no frame")?;
    let picture = draw(&rs, &ctx, output, size)?;
    let mut png = Vec::new();
    picture
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| format!("encoding the picture: {e}"))?;
    crate::files::write_atomic(out, &png).map_err(|e| format!("{}: {e}", out.display()))
}

/// Paints `output` into a texture of `size` pixels and reads it back.
fn draw(
    rs: &egui_wgpu::RenderState,
    ctx: &egui::Context,
    output: egui::FullOutput,
    size: [u32; 2],
) -> Result<image::RgbaImage, String> {
    let screen = egui_wgpu::ScreenDescriptor {
        size_in_pixels: size,
        pixels_per_point: 1.0,
    };
    let prims = ctx.tessellate(output.shapes, 1.0);
    let texture = rs.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("editor screenshot"),
        size: wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: rs.target_format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = texture.create_view(&Default::default());
    let mut renderer = rs.renderer.write();
    let mut enc = rs.device.create_command_encoder(&Default::default());
    let user = renderer.update_buffers(&rs.device, &rs.queue, &mut enc, &prims, &screen);
    {
        let mut pass = enc
            .begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("editor screenshot"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                    depth_slice: None,
                })],
                ..Default::default()
            })
            .forget_lifetime();
        renderer.render(&mut pass, &prims, &screen);
    }
    rs.queue.submit(user.into_iter().chain([enc.finish()]));
    drop(renderer);
    let gpu = GpuContext::from_parts(rs.device.clone(), rs.queue.clone(), rs.adapter.get_info());
    let mut picture = gpu.read_picture(&texture).map_err(|e| e.to_string())?;
    if matches!(
        rs.target_format,
        wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
    ) {
        for p in picture.pixels_mut() {
            p.0.swap(0, 2);
        }
    }
    Ok(picture)
}
