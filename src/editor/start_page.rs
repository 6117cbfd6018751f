//! "New from preset": the shipped presets as thumbnails, shown when the editor starts on the
//! default graph and from File > New from preset, and as a menu in File > Open Preset. The thumbnails are rendered in the
//! background, on a GPU device of their own on a worker thread (the user's adapter), and cached
//! on disk in the state folder, so the page opens at once and the UI never waits for them.

use crate::bake::{render_image, Bake, Picture, View};
use crate::compile::shaders::ShaderLibrary;
use crate::gpu::{GpuContext, Quality};
use crate::nodes::NodeRegistry;
use eframe::egui;
use std::collections::BTreeMap;
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, Receiver};

/// Thumbnail size in pixels (16:9).
pub const THUMB_SIZE: [u32; 2] = [192, 108];

/// What the worker sends: a preset's name and its picture, or why there is none.
type Arrival = (String, Result<image::RgbaImage, String>);

/// The presets' thumbnails as they arrive from the worker.
pub struct Thumbnails {
    rx: Receiver<Arrival>,
    textures: BTreeMap<String, egui::TextureHandle>,
    failed: BTreeMap<String, String>,
}

/// The cache file of preset `name` whose file text is `text`: a hash of the text, the
/// program's version and the size names it, so an edited preset or a new renderer makes a
/// new picture.
pub fn cache_file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    (text, env!("CARGO_PKG_VERSION"), THUMB_SIZE).hash(&mut h);
    dir.join(format!("{name}-{:016x}.png", h.finish()))
}

/// One preset's thumbnail: from the cache, else rendered on `gpu` (made on first need) and
/// written to the cache.
fn thumbnail(
    gpu: &mut Option<Result<GpuContext, String>>,
    reg: &NodeRegistry,
    shaders: &ShaderLibrary,
    cache_dir: &Path,
    name: &str,
) -> Result<image::RgbaImage, String> {
    let text = crate::preset_text(name).ok_or_else(|| format!("no preset '{name}'"))?;
    let file = cache_file(cache_dir, name, text);
    if let Ok(img) = image::open(&file) {
        return Ok(img.to_rgba8());
    }
    let mut g = crate::graph::parse(text, Path::new(name)).map_err(|e| e.to_string())?;
    // Half the samples per axis: the same world box, quick on a software adapter too.
    let [x, y, z] = g.settings.dims;
    g.settings.dims = [x.div_ceil(2), y.div_ceil(2), z.div_ceil(2)];
    let ctx = gpu
        .get_or_insert_with(|| GpuContext::headless().map_err(|e| e.to_string()))
        .as_ref()
        .map_err(Clone::clone)?;
    let bake = Bake::new(&g, reg, shaders, name).map_err(|e| e.to_string())?;
    let picture = Picture {
        size: THUMB_SIZE,
        quality: Quality::Low,
        steps: 60,
        water: true,
        swarm: false,
        view: View::default(),
    };
    let (img, _) = render_image(ctx, &bake, &g, &picture).map_err(|e| e.to_string())?;
    let mut png = Vec::new();
    if img
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .is_ok()
        && std::fs::create_dir_all(cache_dir).is_ok()
    {
        // A cache that cannot be written only costs a render next time.
        let _ = crate::files::write_atomic(&file, &png);
    }
    Ok(img)
}

impl Thumbnails {
    /// Starts the worker: every preset's thumbnail, from `cache_dir` or rendered.
    pub fn start(reg: NodeRegistry, shaders: ShaderLibrary, cache_dir: PathBuf) -> Self {
        let (tx, rx) = channel();
        let spawned = std::thread::Builder::new()
            .name("preset thumbnails".into())
            .spawn(move || {
                let mut gpu = None;
                for name in crate::preset_names() {
                    let result = thumbnail(&mut gpu, &reg, &shaders, &cache_dir, &name);
                    if tx.send((name, result)).is_err() {
                        return; // the page is gone
                    }
                }
            });
        let mut failed = BTreeMap::new();
        if let Err(e) = spawned {
            failed.insert(String::new(), format!("no thumbnails: {e}"));
        }
        Thumbnails {
            rx,
            textures: BTreeMap::new(),
            failed,
        }
    }

    /// Takes what has arrived (never waits).
    pub fn poll(&mut self, ctx: &egui::Context) {
        while let Ok((name, result)) = self.rx.try_recv() {
            match result {
                Ok(img) => {
                    let size = [img.width() as usize, img.height() as usize];
                    let color = egui::ColorImage::from_rgba_unmultiplied(size, img.as_raw());
                    let tex = ctx.load_texture(
                        format!("preset thumbnail {name}"),
                        color,
                        egui::TextureOptions::LINEAR,
                    );
                    self.textures.insert(name, tex);
                }
                Err(e) => {
                    log::warn!("thumbnail of preset {name}: {e}");
                    self.failed.insert(name, e);
                }
            }
        }
    }

    /// Preset `name`'s thumbnail at `size` as a button, or a placeholder saying it is on its
    /// way (or has none); whether it was clicked.
    fn button(&self, ui: &mut egui::Ui, name: &str, size: egui::Vec2) -> bool {
        if let Some(t) = self.texture(name) {
            return ui
                .add(egui::Button::image(egui::Image::new((t.id(), size))))
                .clicked();
        }
        let (rect, r) = ui.allocate_exact_size(size, egui::Sense::click());
        ui.painter()
            .rect_filled(rect, 4.0, ui.visuals().extreme_bg_color);
        let note = self.failed.get(name).map_or("rendering…", |_| "no picture");
        ui.painter().text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            note,
            egui::FontId::proportional(12.0),
            ui.visuals().weak_text_color(),
        );
        r.clicked()
    }

    /// The thumbnail of `name`, once it is in.
    pub fn texture(&self, name: &str) -> Option<&egui::TextureHandle> {
        self.textures.get(name)
    }

    /// How many thumbnails are in.
    pub fn ready(&self) -> usize {
        self.textures.len()
    }
}

/// The "New from preset" window.
#[derive(Default)]
pub struct StartPage {
    /// Whether the window is shown.
    pub open: bool,
    thumbs: Option<Thumbnails>,
}

impl StartPage {
    /// Shows the page; the thumbnails start rendering the first time.
    pub fn show(&mut self) {
        self.open = true;
    }

    /// The thumbnails (started by the first [`Self::ui`] of an open page).
    pub fn thumbnails(&self) -> Option<&Thumbnails> {
        self.thumbs.as_ref()
    }

    /// The presets as a menu of thumbnails and names (File > Open Preset); returns the one
    /// picked. Starts the thumbnails if the page has not.
    pub fn preset_menu(
        &mut self,
        ui: &mut egui::Ui,
        reg: &NodeRegistry,
        shaders: &ShaderLibrary,
        cache_dir: &Path,
    ) -> Option<String> {
        let thumbs = self.thumbs.get_or_insert_with(|| {
            Thumbnails::start(reg.clone(), shaders.clone(), cache_dir.to_owned())
        });
        thumbs.poll(ui.ctx());
        let names = crate::preset_names();
        if thumbs.ready() + thumbs.failed.len() < names.len() {
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(100));
        }
        let size = egui::vec2(THUMB_SIZE[0] as f32, THUMB_SIZE[1] as f32) * 0.5;
        let mut picked = None;
        for name in &names {
            ui.horizontal(|ui| {
                let clicked = thumbs.button(ui, name, size);
                if clicked | ui.button(name.replace('_', " ")).clicked() {
                    picked = Some(name.clone());
                }
            });
        }
        picked
    }

    /// Draws the page when open; returns the preset the user picked.
    pub fn ui(
        &mut self,
        ctx: &egui::Context,
        reg: &NodeRegistry,
        shaders: &ShaderLibrary,
        cache_dir: &Path,
    ) -> Option<String> {
        if !self.open {
            return None;
        }
        let thumbs = self.thumbs.get_or_insert_with(|| {
            Thumbnails::start(reg.clone(), shaders.clone(), cache_dir.to_owned())
        });
        thumbs.poll(ctx);
        let names = crate::preset_names();
        if thumbs.ready() + thumbs.failed.len() < names.len() {
            // Look again for arrivals soon, without spinning.
            ctx.request_repaint_after(std::time::Duration::from_millis(100));
        }
        let mut picked = None;
        let mut open = self.open;
        egui::Window::new("New from preset")
            .open(&mut open)
            .collapsible(false)
            .resizable(false)
            .anchor(egui::Align2::CENTER_CENTER, egui::Vec2::ZERO)
            .show(ctx, |ui| {
                ui.label(
                    "Start from one of the shipped rocks (it opens unsaved; Save As keeps it).",
                );
                ui.add_space(6.0);
                let size = egui::vec2(THUMB_SIZE[0] as f32, THUMB_SIZE[1] as f32);
                egui::Grid::new("presets")
                    .spacing([12.0, 12.0])
                    .show(ui, |ui| {
                        for (i, name) in names.iter().enumerate() {
                            ui.vertical(|ui| {
                                let clicked = thumbs.button(ui, name, size);
                                if clicked | ui.button(name.replace('_', " ")).clicked() {
                                    picked = Some(name.clone());
                                }
                            });
                            if i % 4 == 3 {
                                ui.end_row();
                            }
                        }
                    });
            });
        // Escape closes it, as it does the other windows that ask something.
        let escaped = ctx.input_mut(|i| i.consume_key(egui::Modifiers::NONE, egui::Key::Escape));
        self.open = open && picked.is_none() && !escaped;
        picked
    }
}
