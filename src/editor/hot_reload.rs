//! Hot reload: watches the library folders (the source tree's `nodes/` and `shaders/`, the
//! user's node folders: `EditorConfig::watched_dirs`) and tells the app when a file there changed.
//! Events are debounced (editors write files in several steps) and only `.ron` / `.wgsl`
//! files count.

use notify::{RecursiveMode, Watcher};
use std::path::Path;
use std::sync::mpsc::{channel, Receiver};
use std::time::{Duration, Instant};

/// How long to wait after the last change before reloading.
const DEBOUNCE: Duration = Duration::from_millis(150);

/// A file watcher over the library folders.
pub struct HotReload {
    _watcher: notify::RecommendedWatcher,
    events: Receiver<()>,
    due: Option<Instant>,
}

impl HotReload {
    /// Watches `dirs` (those that exist). `wake` is called from the watcher thread on a change,
    /// e.g. to request a repaint.
    pub fn new(dirs: &[&Path], wake: impl Fn() + Send + 'static) -> notify::Result<Self> {
        let (tx, events) = channel();
        let mut watcher =
            notify::recommended_watcher(move |res: notify::Result<notify::Event>| {
                let Ok(event) = res else { return };
                if event.kind.is_access() {
                    return;
                }
                let relevant = event
                    .paths
                    .iter()
                    .any(|p| p.extension().is_some_and(|e| e == "ron" || e == "wgsl"));
                if relevant && tx.send(()).is_ok() {
                    wake();
                }
            })?;
        for d in dirs {
            if d.is_dir() {
                watcher.watch(d, RecursiveMode::Recursive)?;
            }
        }
        Ok(HotReload {
            _watcher: watcher,
            events,
            due: None,
        })
    }

    /// Whether it is time to reload (a change came and things have been quiet since).
    /// Returns how long to wait otherwise, so the caller can schedule a repaint.
    pub fn poll(&mut self) -> (bool, Option<Duration>) {
        while self.events.try_recv().is_ok() {
            self.due = Some(Instant::now() + DEBOUNCE);
        }
        match self.due {
            Some(t) if Instant::now() >= t => {
                self.due = None;
                (true, None)
            }
            Some(t) => (false, Some(t - Instant::now())),
            None => (false, None),
        }
    }
}
