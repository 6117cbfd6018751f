//! The Export menu's GPU exports: the mesh and the density volume, computed afresh at the
//! graph's own dims on a thread of their own (the editor stays responsive; the status bar shows
//! progress), and the screenshot, the preview's view rendered large.

use super::Preview;
use crate::editor::error::EditorError;
use crate::editor::state::EditorState;
use crate::gpu::{GpuContext, SceneConfig};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, Receiver, TryRecvError};
use std::time::Instant;

/// Pixels of a screenshot.
const SCREENSHOT_PX: [u32; 2] = [1920, 1080];

/// What the Export menu writes from the GPU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GpuExport {
    /// The mesh (.glb, .obj, .ply), at the graph's own volume dims.
    Mesh,
    /// The density volume (.npy, .vti), at the graph's own volume dims.
    Volume,
    /// The preview picture (.png) at 1920 x 1080, from the preview's camera.
    Screenshot,
}

impl GpuExport {
    /// The file extensions offered in the save dialog.
    pub fn extensions(self) -> &'static [&'static str] {
        match self {
            GpuExport::Mesh => &["glb", "obj", "ply"],
            GpuExport::Volume => &["npy", "vti"],
            GpuExport::Screenshot => &["png"],
        }
    }

    /// Menu and progress label.
    pub fn label(self) -> &'static str {
        match self {
            GpuExport::Mesh => "mesh",
            GpuExport::Volume => "volume",
            GpuExport::Screenshot => "screenshot",
        }
    }
}

/// An export running on its own thread.
struct Job {
    what: String,
    started: Instant,
    done: Receiver<Result<String, String>>,
}

/// The export under way, if any (one at a time).
#[derive(Default)]
pub(super) struct ExportJobs {
    job: Option<Job>,
}

impl Preview {
    /// Whether a GPU is there to export from.
    pub fn can_export(&self) -> bool {
        self.live().is_some_and(|l| l.scene().is_some()) && self.jobs.job.is_none()
    }

    /// What is being exported, with the seconds it has taken so far.
    pub fn progress(&self) -> Option<(String, f32)> {
        self.jobs
            .job
            .as_ref()
            .map(|j| (j.what.clone(), j.started.elapsed().as_secs_f32()))
    }

    /// Exports to `path`. The mesh and volume are computed afresh at the graph's own dims on a
    /// thread of their own (the editor stays responsive; the status bar shows progress); the
    /// screenshot is the preview's view, rendered large. A failure is reported to `st`.
    pub fn export(&mut self, st: &mut EditorState, kind: GpuExport, path: PathBuf) {
        let result = if kind == GpuExport::Screenshot {
            self.screenshot(&path)
        } else {
            self.start_export(st, kind, path)
        };
        match result {
            Ok(Some(note)) => st.notify(note),
            Ok(None) => {}
            Err(e) => st.report(e),
        }
    }

    /// The preview's view at [`SCREENSHOT_PX`], written to `path`.
    fn screenshot(&self, path: &Path) -> Result<Option<String>, EditorError> {
        let live = self.live().ok_or(EditorError::NoGpu)?;
        let shot = |e: &dyn std::fmt::Display| EditorError::Screenshot(e.to_string());
        crate::export::check_png(path).map_err(|e| shot(&e))?;
        let img = live
            .picture(&self.camera, SCREENSHOT_PX, self.show_swarm)
            .ok_or_else(|| shot(&"the preview has no scene yet"))?
            .map_err(|e| shot(&e))?;
        crate::export::write_png(path, &img).map_err(|e| shot(&e))?;
        Ok(Some(format!("wrote {}", path.display())))
    }

    /// Starts the mesh or volume export on its own thread.
    fn start_export(
        &mut self,
        st: &EditorState,
        kind: GpuExport,
        path: PathBuf,
    ) -> Result<Option<String>, EditorError> {
        let live = self.live().ok_or(EditorError::NoGpu)?;
        let (doc, reg) = st.compile_input();
        let compiled =
            crate::compile::compile(&doc, reg, &st.shaders).map_err(EditorError::ExportCompile)?;
        let params = compiled.layout.fill(&doc, reg, 0.0);
        let dims = st.graph.settings.dims;
        let ctx = live.ctx().clone();
        let shaders = st.shaders.clone();
        let source = st
            .path
            .as_ref()
            .map_or("unsaved".into(), |p| p.display().to_string());
        let (tx, done) = channel();
        let what = format!("{} {}", kind.label(), path.display());
        std::thread::spawn(move || {
            // A device that cannot be shared (see `GpuContext::one_thread`) bakes on one of
            // its own, so the preview keeps drawing.
            let own = if ctx.one_thread() {
                ctx.another().map(Some)
            } else {
                Ok(None)
            };
            let r = own
                .map_err(|e| format!("no device for the export: {e}"))
                .and_then(|own| {
                    let ctx = own.as_ref().unwrap_or(&ctx);
                    export_on_gpu(
                        ctx, &compiled, &shaders, &params, dims, kind, &path, &source,
                    )
                });
            let _ = tx.send(r);
        });
        self.jobs.job = Some(Job {
            what,
            started: Instant::now(),
            done,
        });
        Ok(None)
    }

    /// Collects a finished export (call every frame).
    pub fn poll_export(&mut self, st: &mut EditorState) {
        let Some(job) = &self.jobs.job else {
            return;
        };
        let result = match job.done.try_recv() {
            Err(TryRecvError::Empty) => return,
            Ok(r) => r.map_err(EditorError::GpuExport),
            Err(TryRecvError::Disconnected) => {
                Err(EditorError::GpuExport("the export thread stopped".into()))
            }
        };
        self.jobs.job = None;
        match result {
            Ok(msg) => st.notify(msg),
            Err(e) => st.report(e),
        }
    }
}

#[expect(
    clippy::too_many_arguments,
    reason = "each argument is an independent input of the one job; a struct would only rename them"
)]
fn export_on_gpu(
    ctx: &GpuContext,
    compiled: &crate::compile::CompiledGraph,
    shaders: &crate::compile::shaders::ShaderLibrary,
    params: &[[f32; 4]],
    dims: [u32; 3],
    kind: GpuExport,
    path: &Path,
    source: &str,
) -> Result<String, String> {
    use crate::bake::{BakeKind, Baked};
    let kind = match kind {
        GpuExport::Mesh => BakeKind::Mesh,
        GpuExport::Volume => BakeKind::Volume,
        GpuExport::Screenshot => return Err("screenshots are taken from the preview".into()),
    };
    let bake = crate::bake::Bake {
        compiled: compiled.clone(),
        shaders: shaders.clone(),
        params: params.to_vec(),
        config: SceneConfig::new(dims),
        source: source.into(),
        max_gpu_memory: None,
        slab_rows: None,
    };
    match crate::bake::bake_to_file(ctx, &bake, kind, path, &mut ()).map_err(|e| e.to_string())? {
        Baked::Mesh {
            triangles,
            stats,
            notes,
            ..
        } => {
            let notes: String = crate::bake::overflow_note(&stats)
                .into_iter()
                .chain(notes)
                .map(|n| format!("; {n}"))
                .collect();
            Ok(format!(
                "wrote {} ({triangles} triangles{notes})",
                path.display()
            ))
        }
        Baked::Volume {
            dims: [x, y, z], ..
        } => Ok(format!("wrote {} ({x}x{y}x{z})", path.display())),
    }
}
