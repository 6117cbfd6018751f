//! The slice view: the preview's field on an axis-aligned plane through the volume, as a heat
//! map (rock warm, air cool, brighter further from the surface) with the zero contour (the
//! surface) drawn white, a slider for the plane's position, the plane's outline drawn in the 3D
//! picture, and a cut-away of the 3D picture at the plane. The field is the preview's density volume, so the slice follows the node being
//! previewed; it is read back after each finished rebuild, never while one is under way.

use super::Preview;
use crate::volume::Volume;
use eframe::egui;

/// Which axis the plane is perpendicular to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Axis {
    /// A plane of constant X (the picture shows Z across, Y up).
    X,
    /// A plane of constant Y (seen from above: X across, Z down).
    Y,
    /// A plane of constant Z (X across, Y up), the default: the rock's face.
    #[default]
    Z,
}

impl Axis {
    /// 0 for X, 1 for Y, 2 for Z.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// The volume axes shown across and up the picture.
    fn picture_axes(self) -> (usize, usize) {
        match self {
            Axis::X => (2, 1),
            Axis::Y => (0, 2),
            Axis::Z => (0, 1),
        }
    }
}

/// The slice view's state.
#[derive(Default)]
pub struct SliceView {
    /// Whether the slice is shown (below the 3D picture).
    pub open: bool,
    /// The plane's axis.
    pub axis: Axis,
    /// The plane's position along its axis, 0 to 1 across the volume.
    pub position: f32,
    /// Whether the 3D picture is cut away at the plane (what lies between it and the camera is
    /// not drawn), to see into caves and tunnels.
    pub cut: bool,
    volume: Option<Volume>,
    /// The rebuild count the volume was read at.
    read_at: Option<u64>,
    texture: Option<egui::TextureHandle>,
    /// What the texture shows: rebuild count, axis, slice index.
    drawn: Option<(u64, Axis, u32)>,
}

impl SliceView {
    /// A fresh slice view through the middle of the volume.
    pub fn new() -> Self {
        SliceView {
            position: 0.5,
            ..SliceView::default()
        }
    }

    /// The slice index along the axis for the current position.
    pub fn index(&self, dims: [u32; 3]) -> u32 {
        let n = dims[self.axis.index()].max(1);
        ((self.position.clamp(0.0, 1.0) * (n - 1) as f32).round() as u32).min(n - 1)
    }

    /// The plane's samples as (width, height, values), up the picture being +Y (or +Z seen
    /// from above).
    pub fn samples(&self, vol: &Volume) -> (usize, usize, Vec<f32>) {
        let (u, v) = self.axis.picture_axes();
        let (w, h) = (vol.dims[u] as usize, vol.dims[v] as usize);
        let k = i64::from(self.index(vol.dims));
        let mut out = Vec::with_capacity(w * h);
        for row in 0..h {
            // Row 0 at the top of the picture: the highest coordinate.
            let j = (h - 1 - row) as i64;
            for i in 0..w as i64 {
                let mut c = [0i64; 3];
                c[u] = i;
                c[v] = j;
                c[self.axis.index()] = k;
                out.push(vol.at(c[0], c[1], c[2]));
            }
        }
        (w, h, out)
    }

    /// The heat map of a plane of samples: rock (positive) orange, air (negative) blue, both
    /// brighter away from the surface; texels where the sign changes to a neighbour white.
    pub fn heat_map(w: usize, h: usize, values: &[f32]) -> egui::ColorImage {
        let scale = values
            .iter()
            .map(|v| v.abs())
            .filter(|v| v.is_finite())
            .fold(0.0f32, f32::max)
            .max(1e-6);
        let mut pixels = Vec::with_capacity(w * h);
        for row in 0..h {
            for col in 0..w {
                let d = values[row * w + col];
                let sign = |c: usize, r: usize| values[r * w + c] > 0.0;
                let edge = (col + 1 < w && sign(col + 1, row) != (d > 0.0))
                    || (row + 1 < h && sign(col, row + 1) != (d > 0.0));
                let t = (d.abs() / scale).sqrt().clamp(0.0, 1.0);
                let c = if !d.is_finite() {
                    egui::Color32::from_rgb(255, 0, 255)
                } else if edge {
                    egui::Color32::WHITE
                } else if d > 0.0 {
                    egui::Color32::from_rgb((90.0 + 165.0 * t) as u8, (50.0 + 90.0 * t) as u8, 30)
                } else {
                    egui::Color32::from_rgb(20, (40.0 + 80.0 * t) as u8, (70.0 + 170.0 * t) as u8)
                };
                pixels.push(c);
            }
        }
        egui::ColorImage::new([w, h], pixels)
    }
}

impl Preview {
    /// The slice's own row when it is open (the toggle is in the preview's header): the axis
    /// and the plane's position.
    pub(super) fn slice_header_ui(&mut self, ui: &mut egui::Ui) {
        if !self.slice.open {
            return;
        }
        ui.horizontal(|ui| {
            ui.label("Slice plane");
            for (axis, name) in [(Axis::X, "X"), (Axis::Y, "Y"), (Axis::Z, "Z")] {
                ui.selectable_value(&mut self.slice.axis, axis, name);
            }
            ui.add(egui::Slider::new(&mut self.slice.position, 0.0..=1.0).show_value(false))
                .on_hover_text("Where the plane cuts the volume");
            ui.checkbox(&mut self.slice.cut, "Cut away")
                .on_hover_text("Hide what lies between the plane and the camera in the 3D view");
        });
    }

    /// Reads the volume back after a finished rebuild and redraws the slice when needed;
    /// paints it into `rect`.
    pub(super) fn slice_ui(&mut self, ui: &egui::Ui, rect: egui::Rect) {
        let rebuilds = self.stats.rebuilds;
        if !self.busy() && self.slice.read_at != Some(rebuilds) {
            if let Some(Ok(vol)) = self.live().and_then(|l| l.read_density()) {
                self.slice.volume = Some(vol);
                self.slice.read_at = Some(rebuilds);
            }
        }
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 0.0, egui::Color32::from_rgb(20, 22, 26));
        let Some(vol) = &self.slice.volume else {
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "slice: waiting for the volume…",
                egui::FontId::proportional(13.0),
                egui::Color32::GRAY,
            );
            return;
        };
        let key = (rebuilds, self.slice.axis, self.slice.index(vol.dims));
        if self.slice.drawn != Some(key) || self.slice.texture.is_none() {
            let (w, h, values) = self.slice.samples(vol);
            let image = SliceView::heat_map(w, h, &values);
            let options = egui::TextureOptions::NEAREST;
            match &mut self.slice.texture {
                Some(t) => t.set(image, options),
                None => {
                    self.slice.texture = Some(ui.ctx().load_texture("slice view", image, options))
                }
            }
            self.slice.drawn = Some(key);
        }
        if let Some(t) = &self.slice.texture {
            // Cells are cubes: keep the slice's aspect, centred.
            let [w, h] = t.size().map(|s| s as f32);
            let scale = (rect.width() / w).min(rect.height() / h);
            let shown = egui::Rect::from_center_size(rect.center(), egui::vec2(w, h) * scale);
            let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
            painter.image(t.id(), shown, uv, egui::Color32::WHITE);
        }
    }

    /// The slice plane's outline in the 3D picture.
    pub(super) fn paint_slice_plane(&self, painter: &egui::Painter) {
        let Some(vol) = self.slice.volume.as_ref().filter(|_| self.slice.open) else {
            return;
        };
        let rect = self.picture;
        let vp = self.camera.view_proj(rect.width() / rect.height().max(1.0));
        let a = self.slice.axis.index();
        let (u, v) = self.slice.axis.picture_axes();
        let k = self.slice.index(vol.dims) as f32;
        let extent = |axis: usize| (vol.dims[axis].max(2) - 1) as f32;
        let world = |cu: f32, cv: f32| {
            let mut t = [0.0f32; 3];
            t[a] = k;
            t[u] = cu;
            t[v] = cv;
            glam::Vec3::from(vol.origin) + glam::Vec3::from(t) * vol.voxel_size
        };
        let corners = [
            world(0.0, 0.0),
            world(extent(u), 0.0),
            world(extent(u), extent(v)),
            world(0.0, extent(v)),
        ];
        let on_screen: Option<Vec<egui::Pos2>> = corners
            .iter()
            .map(|p| {
                let c = vp * p.extend(1.0);
                (c.w > 0.0).then(|| {
                    let n = c.truncate() / c.w;
                    egui::pos2(
                        rect.left() + (n.x * 0.5 + 0.5) * rect.width(),
                        rect.top() + (0.5 - n.y * 0.5) * rect.height(),
                    )
                })
            })
            .collect();
        if let Some(mut points) = on_screen {
            points.push(points[0]);
            painter.add(egui::Shape::line(
                points,
                egui::Stroke::new(1.5, egui::Color32::from_rgb(255, 220, 90)),
            ));
        }
    }

    /// The slice's volume as last read (for tests): `None` before the first read.
    pub fn slice_volume(&self) -> Option<&Volume> {
        self.slice.volume.as_ref()
    }
}
