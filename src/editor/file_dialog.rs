//! File dialogs that never fail silently. [`FileDialogs`] owns the choice between the native
//! dialog (rfd: the desktop portal, else zenity, on a thread of its own) and the built-in egui
//! dialog [`FileDialog`], drawn over the window; the choice follows `CASCADES_FILE_DIALOG`
//! ([`DialogMode`]). Every answer, native or built-in, goes down the one channel the app reads.
//!
//! rfd answers "nothing" both when the user cancels and when no dialog could be shown, so a
//! failure is recognised two ways. Up front ([`native_unavailable`], Linux and the BSDs): with
//! no session bus (`DBUS_SESSION_BUS_ADDRESS` unset and no `$XDG_RUNTIME_DIR/bus`) no portal can
//! answer, and with no `zenity` on `PATH` there is no fallback, so `auto` goes straight to the
//! built-in dialog. After the fact: where a bus exists but no portal (or no portal back-end)
//! answers, rfd gives up within milliseconds, while a dialog that was shown takes a person far
//! longer to cancel, so "nothing" sooner than [`NATIVE_FAILURE_WINDOW`] counts as a failure: the
//! status line says so, the built-in dialog opens instead, and `auto` uses it from then on.

use eframe::egui;
use std::ffi::OsString;
use std::path::{Component, Path, PathBuf};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::time::{Duration, Instant};

/// The environment variable that picks the dialog: `native`, `builtin` or `auto` (the default).
pub const MODE_ENV: &str = "CASCADES_FILE_DIALOG";

/// A native dialog that answers "nothing" sooner than this was never shown (see the module doc).
pub const NATIVE_FAILURE_WINDOW: Duration = Duration::from_millis(300);

/// Which file dialog the editor opens.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DialogMode {
    /// The native dialog where one can be shown, else the built-in one.
    #[default]
    Auto,
    /// Always try the native dialog first (still falling back, with a notice, when it fails).
    Native,
    /// Always the built-in dialog.
    Builtin,
}

impl DialogMode {
    /// Parses a value of [`MODE_ENV`] (case and surrounding spaces ignored; empty is `auto`).
    pub fn parse(text: &str) -> Option<Self> {
        match text.trim().to_ascii_lowercase().as_str() {
            "" | "auto" => Some(DialogMode::Auto),
            "native" => Some(DialogMode::Native),
            "builtin" | "built-in" => Some(DialogMode::Builtin),
            _ => None,
        }
    }

    /// The mode [`MODE_ENV`] asks for; an unknown value is an error naming it (the caller
    /// shows it and uses `auto`).
    pub fn from_env() -> Result<Self, String> {
        let Some(value) = std::env::var_os(MODE_ENV) else {
            return Ok(DialogMode::Auto);
        };
        let text = value.to_string_lossy();
        DialogMode::parse(&text)
            .ok_or_else(|| format!("{MODE_ENV}={text} is not native, builtin or auto: using auto"))
    }
}

/// Why no native dialog can be shown on this machine, or `None` when one may be (see the
/// module doc for what is checked and what is left to [`NATIVE_FAILURE_WINDOW`]).
pub fn native_unavailable() -> Option<String> {
    if cfg!(all(unix, not(target_os = "macos"))) {
        native_unavailable_in(|name| std::env::var_os(name))
    } else {
        None
    }
}

/// [`native_unavailable`] for the Linux/BSD checks over the environment `var` gives.
pub fn native_unavailable_in(var: impl Fn(&str) -> Option<OsString>) -> Option<String> {
    let set = |name: &str| var(name).filter(|v| !v.is_empty());
    let zenity = set("PATH").is_some_and(|path| {
        std::env::split_paths(&path).any(|dir| is_executable(&dir.join("zenity")))
    });
    let bus = set("DBUS_SESSION_BUS_ADDRESS").is_some()
        || set("XDG_RUNTIME_DIR").is_some_and(|dir| Path::new(&dir).join("bus").exists());
    (!zenity && !bus)
        .then(|| "no D-Bus session bus for a desktop portal and no zenity on PATH".to_owned())
}

fn is_executable(path: &Path) -> bool {
    let Ok(meta) = std::fs::metadata(path) else {
        return false;
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        meta.is_file() && meta.permissions().mode() & 0o111 != 0
    }
    #[cfg(not(unix))]
    {
        meta.is_file()
    }
}

/// What a dialog picks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DialogKind {
    /// An existing file.
    Open,
    /// A file to write (it may exist: the dialog asks before replacing it).
    Save,
    /// An existing folder.
    Folder,
}

/// The files a dialog offers: a label and the extensions (without the dot, matched ignoring
/// case). A saved name without one of them gets the first.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Filter {
    /// What the files are ("Cascades graph").
    pub label: String,
    /// The extensions, without the dot, the first the default.
    pub extensions: Vec<String>,
}

impl Filter {
    /// A filter of `label` over `extensions`.
    pub fn new(label: impl Into<String>, extensions: &[&str]) -> Self {
        Filter {
            label: label.into(),
            extensions: extensions.iter().map(|e| e.to_string()).collect(),
        }
    }

    /// Whether `name` ends in one of the extensions.
    pub fn matches(&self, name: &str) -> bool {
        Path::new(name)
            .extension()
            .is_some_and(|e| self.has_extension(&e.to_string_lossy()))
    }

    fn has_extension(&self, ext: &str) -> bool {
        self.extensions.iter().any(|x| x.eq_ignore_ascii_case(ext))
    }

    /// "Cascades graph (*.ron)".
    pub fn describe(&self) -> String {
        let exts: Vec<String> = self.extensions.iter().map(|e| format!("*.{e}")).collect();
        format!("{} ({})", self.label, exts.join(", "))
    }
}

/// Most recent folders a dialog offers.
pub const MAX_RECENT_DIRS: usize = 6;

/// What to ask: the kind, the title, the folder to start in, the name to propose (Save) and the
/// files to offer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DialogRequest {
    /// What is picked.
    pub kind: DialogKind,
    /// The dialog's title ("Open graph").
    pub title: String,
    /// The folder it starts in.
    pub dir: PathBuf,
    /// The file name proposed (Save; empty otherwise).
    pub file_name: String,
    /// The files offered (none: all files).
    pub filter: Option<Filter>,
    /// Folders offered as one-click places (the folders of recently used files).
    pub recent_dirs: Vec<PathBuf>,
}

impl DialogRequest {
    /// Pick an existing file under `dir`.
    pub fn open(title: impl Into<String>, dir: PathBuf) -> Self {
        DialogRequest {
            kind: DialogKind::Open,
            title: title.into(),
            dir,
            file_name: String::new(),
            filter: None,
            recent_dirs: Vec::new(),
        }
    }

    /// Pick a file to write under `dir`, proposing `file_name`.
    pub fn save(title: impl Into<String>, dir: PathBuf, file_name: impl Into<String>) -> Self {
        DialogRequest {
            kind: DialogKind::Save,
            file_name: file_name.into(),
            ..DialogRequest::open(title, dir)
        }
    }

    /// Pick an existing folder, starting in `dir`.
    pub fn folder(title: impl Into<String>, dir: PathBuf) -> Self {
        DialogRequest {
            kind: DialogKind::Folder,
            ..DialogRequest::open(title, dir)
        }
    }

    /// Offers `dirs` (those that exist, each once, at most [`MAX_RECENT_DIRS`]) as places to go
    /// with one click.
    pub fn recent_dirs(mut self, dirs: impl IntoIterator<Item = PathBuf>) -> Self {
        for d in dirs {
            if self.recent_dirs.len() < MAX_RECENT_DIRS
                && d.is_dir()
                && !self.recent_dirs.contains(&d)
            {
                self.recent_dirs.push(d);
            }
        }
        self
    }

    /// Offers only the files of `label` with `extensions`.
    pub fn filter(mut self, label: impl Into<String>, extensions: &[&str]) -> Self {
        self.filter = Some(Filter::new(label, extensions));
        self
    }
}

/// One line of the built-in dialog's list.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    /// The name as shown (lossy where it is not UTF-8).
    pub name: String,
    /// The entry's own path (exact, whatever its name's encoding).
    pub path: PathBuf,
    /// A folder (or a link to one).
    pub is_dir: bool,
    /// The file's size; `None` for folders.
    pub size_bytes: Option<u64>,
}

/// The entries of `dir`: folders first, then the files `filter` lets through, each group
/// sorted by name ignoring case; names starting with `.` only when `show_hidden`.
pub fn list_dir(
    dir: &Path,
    filter: Option<&Filter>,
    show_hidden: bool,
) -> std::io::Result<Vec<Entry>> {
    let mut entries = Vec::new();
    for item in std::fs::read_dir(dir)? {
        // One unreadable entry (gone since the listing began) does not hide the others.
        let Ok(item) = item else { continue };
        let name = item.file_name().to_string_lossy().into_owned();
        if !show_hidden && name.starts_with('.') {
            continue;
        }
        let path = item.path();
        // Follows links, so a link to a folder is a folder; a broken link is a plain file.
        let meta = std::fs::metadata(&path).ok();
        let is_dir = meta.as_ref().is_some_and(|m| m.is_dir());
        if !is_dir && filter.is_some_and(|f| !f.matches(&name)) {
            continue;
        }
        let size_bytes = (!is_dir).then(|| meta.map_or(0, |m| m.len()));
        entries.push(Entry {
            name,
            path,
            is_dir,
            size_bytes,
        });
    }
    sort_entries(&mut entries);
    Ok(entries)
}

/// Folders first, then files; by name ignoring case, ties by the exact name.
pub fn sort_entries(entries: &mut [Entry]) {
    entries.sort_by(|a, b| {
        b.is_dir
            .cmp(&a.is_dir)
            .then_with(|| a.name.to_lowercase().cmp(&b.name.to_lowercase()))
            .then_with(|| a.name.cmp(&b.name))
    });
}

/// Where typed text points, seen from the folder `current`: `~` is `home`, a relative path is
/// under `current`; `.` and `..` are resolved by name (as a shell's `cd` does), not through
/// links.
pub fn resolve_input(current: &Path, text: &str, home: Option<&Path>) -> PathBuf {
    let text = text.trim();
    let joined = match (text.strip_prefix('~'), home) {
        (Some(rest), Some(home)) if rest.is_empty() || rest.starts_with('/') => {
            home.join(rest.trim_start_matches('/'))
        }
        _ => current.join(text),
    };
    let mut out = PathBuf::new();
    for c in joined.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                // At the root, `..` stays there.
                if out.parent().is_some() {
                    out.pop();
                }
            }
            other => out.push(other),
        }
    }
    out
}

/// A file name as it will be written: trimmed, not empty, not `.` or `..`, no `/` or NUL, and
/// ending in one of `filter`'s extensions (a name without an extension gets the first one; a
/// name with another extension is refused, naming those allowed).
pub fn validate_name(name: &str, filter: Option<&Filter>) -> Result<String, String> {
    let name = name.trim();
    if name.is_empty() {
        return Err("type a file name".into());
    }
    if name == "." || name == ".." {
        return Err(format!("'{name}' is not a file name"));
    }
    if name.contains('/') || name.contains('\0') || (cfg!(windows) && name.contains('\\')) {
        return Err(format!("'{name}' is not a file name (no '/' in a name)"));
    }
    let Some(filter) = filter else {
        return Ok(name.to_owned());
    };
    match Path::new(name).extension() {
        None => match filter.extensions.first() {
            Some(ext) => Ok(format!("{name}.{ext}")),
            None => Ok(name.to_owned()),
        },
        Some(ext) if filter.has_extension(&ext.to_string_lossy()) => Ok(name.to_owned()),
        Some(_) if filter.extensions.is_empty() => Ok(name.to_owned()),
        Some(_) => {
            let exts: Vec<String> = filter.extensions.iter().map(|e| format!(".{e}")).collect();
            Err(format!(
                "'{name}': the name must end in {}",
                exts.join(", ")
            ))
        }
    }
}

fn home_dir() -> Option<PathBuf> {
    std::env::var_os("HOME")
        .filter(|h| !h.is_empty())
        .map(PathBuf::from)
}

fn human_size(bytes: u64) -> String {
    const KIB: f64 = 1024.0;
    let b = bytes as f64;
    if b < KIB {
        format!("{bytes} B")
    } else if b < KIB * KIB {
        format!("{:.1} KB", b / KIB)
    } else if b < KIB * KIB * KIB {
        format!("{:.1} MB", b / (KIB * KIB))
    } else {
        format!("{:.1} GB", b / (KIB * KIB * KIB))
    }
}

/// How the built-in dialog ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Answer {
    /// The file or folder chosen.
    Picked(PathBuf),
    /// Cancel, or Esc.
    Cancelled,
}

/// The built-in dialog: a path bar, Up and Home, the folder's entries, a name field (Open and
/// Save), a confirm and a Cancel button. Navigation and confirming are methods of their own, so
/// they are tested without a window; [`FileDialog::ui`] draws it as a modal.
pub struct FileDialog {
    request: DialogRequest,
    dir: PathBuf,
    path_text: String,
    entries: Vec<Entry>,
    list_error: Option<String>,
    show_hidden: bool,
    selected: Option<usize>,
    name: String,
    message: Option<String>,
    confirm_overwrite: Option<PathBuf>,
    focus_name: bool,
    select_stem: bool,
    /// The selection moved by the keyboard: scroll it into view.
    scroll_to_selected: bool,
    /// The list's scroll offset and visible height last frame, in points.
    scroll_y: f32,
    view_height: f32,
    /// The path bar's id last frame (the arrow keys are its own there).
    path_bar_id: Option<egui::Id>,
}

impl FileDialog {
    /// A dialog for `request`, listing its folder (a relative or missing one is resolved
    /// against the current directory; an unreadable one shows why in the dialog).
    pub fn new(request: DialogRequest) -> Self {
        let cwd = std::env::current_dir().unwrap_or_default();
        let start = resolve_input(&cwd, &request.dir.to_string_lossy(), home_dir().as_deref());
        let request_kind = request.kind;
        let mut d = FileDialog {
            name: request.file_name.clone(),
            request,
            dir: PathBuf::new(),
            path_text: String::new(),
            entries: Vec::new(),
            list_error: None,
            show_hidden: false,
            selected: None,
            message: None,
            confirm_overwrite: None,
            focus_name: true,
            select_stem: request_kind == DialogKind::Save,
            scroll_to_selected: false,
            scroll_y: 0.0,
            view_height: 0.0,
            path_bar_id: None,
        };
        d.go_to(start);
        d
    }

    /// What was asked.
    pub fn request(&self) -> &DialogRequest {
        &self.request
    }

    /// The folder shown.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The folder's entries as listed.
    pub fn entries(&self) -> &[Entry] {
        &self.entries
    }

    /// Why the folder could not be listed, if it could not.
    pub fn list_error(&self) -> Option<&str> {
        self.list_error.as_deref()
    }

    /// Why the last confirm did not finish (no such file, a bad name), if it did not.
    pub fn message(&self) -> Option<&str> {
        self.message.as_deref()
    }

    /// The text of the name field.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The file waiting for "replace it?", if saving would overwrite one.
    pub fn confirming_overwrite(&self) -> Option<&Path> {
        self.confirm_overwrite.as_deref()
    }

    /// Shows `dir` (re-listed; the path bar follows).
    pub fn go_to(&mut self, dir: PathBuf) {
        self.dir = dir;
        self.path_text = self.dir.to_string_lossy().into_owned();
        self.selected = None;
        self.message = None;
        self.confirm_overwrite = None;
        if self.request.kind == DialogKind::Open {
            self.name.clear();
        }
        self.focus_name = true;
        self.scroll_y = 0.0;
        self.scroll_to_selected = true;
        self.refresh();
    }

    /// Lists the folder again.
    pub fn refresh(&mut self) {
        self.selected = None;
        match list_dir(&self.dir, self.file_filter(), self.show_hidden) {
            Ok(mut e) => {
                if self.request.kind == DialogKind::Folder {
                    e.retain(|e| e.is_dir);
                }
                self.entries = e;
                self.list_error = None;
            }
            Err(e) => {
                self.entries.clear();
                self.list_error = Some(format!("cannot read {}: {e}", self.dir.display()));
            }
        }
    }

    /// A folder dialog lists only folders.
    fn file_filter(&self) -> Option<&Filter> {
        match self.request.kind {
            DialogKind::Folder => None,
            _ => self.request.filter.as_ref(),
        }
    }

    /// The parent folder (at the root, stays).
    pub fn go_up(&mut self) {
        if let Some(p) = self.dir.parent() {
            self.go_to(p.to_owned());
        }
    }

    /// The home folder (`$HOME`).
    pub fn go_home(&mut self) {
        if let Some(h) = home_dir() {
            self.go_to(h);
        }
    }

    /// Shows or hides names starting with `.`.
    pub fn set_show_hidden(&mut self, show: bool) {
        self.show_hidden = show;
        self.refresh();
    }

    /// Types `text` into the path bar (Enter is [`Self::submit_path_bar`]).
    pub fn set_path_text(&mut self, text: &str) {
        self.path_text = text.to_owned();
    }

    /// Goes where the path bar points: a folder is shown; a file in an existing folder shows
    /// that folder with the file's name in the name field; anything else is a message.
    pub fn submit_path_bar(&mut self) {
        let target = resolve_input(&self.dir, &self.path_text, home_dir().as_deref());
        if target.is_dir() {
            self.go_to(target);
            return;
        }
        let parent = target.parent().filter(|p| p.is_dir()).map(Path::to_owned);
        match (parent, target.file_name(), self.request.kind) {
            (Some(parent), Some(name), DialogKind::Open | DialogKind::Save) => {
                let name = name.to_string_lossy().into_owned();
                self.go_to(parent);
                self.select_named(&name);
                self.name = name;
            }
            _ => self.message = Some(format!("no folder {}", target.display())),
        }
    }

    /// Types `name` into the name field.
    pub fn set_name(&mut self, name: &str) {
        self.name = name.to_owned();
        self.name_edited();
    }

    /// A typed name wins over the selection.
    fn name_edited(&mut self) {
        self.selected = None;
        self.confirm_overwrite = None;
        self.message = None;
    }

    /// Selects the entry named `name` (a click), if there is one.
    pub fn select_named(&mut self, name: &str) {
        if let Some(i) = self.entries.iter().position(|e| e.name == name) {
            self.select(i);
        }
    }

    fn select(&mut self, i: usize) {
        let Some(e) = self.entries.get(i) else { return };
        self.selected = Some(i);
        self.message = None;
        self.confirm_overwrite = None;
        match self.request.kind {
            DialogKind::Open | DialogKind::Save if !e.is_dir => self.name = e.name.clone(),
            // Open names no file while a folder is selected; Save keeps the name to save.
            DialogKind::Open => self.name.clear(),
            _ => {}
        }
    }

    /// The entry selected, if any.
    pub fn selected(&self) -> Option<&Entry> {
        self.selected.and_then(|i| self.entries.get(i))
    }

    /// Arrow Down (`step` 1) or Up (-1), or several: selects the entry `step` rows on (from
    /// none: the first or the last), stopping at the ends.
    pub fn move_selection(&mut self, step: isize) {
        let Some(last) = self.entries.len().checked_sub(1) else {
            return;
        };
        let next = match self.selected {
            Some(i) => i.saturating_add_signed(step).min(last),
            None if step > 0 => 0,
            None => last,
        };
        self.select(next);
        self.scroll_to_selected = true;
    }

    /// A double-click on the entry `i`: a folder is entered, a file is taken.
    pub fn activate(&mut self, i: usize) -> Option<PathBuf> {
        let e = self.entries.get(i)?.clone();
        if e.is_dir {
            self.go_to(e.path);
            None
        } else {
            self.select(i);
            self.confirm()
        }
    }

    /// The folder a folder dialog would choose now: the selected one, else the one shown.
    pub fn folder_target(&self) -> &Path {
        match self.selected.and_then(|i| self.entries.get(i)) {
            Some(e) if e.is_dir => &e.path,
            _ => &self.dir,
        }
    }

    /// The confirm button (or Enter). Returns the path when the dialog is done; otherwise it
    /// has navigated (a folder is selected, or the name names one), asks "replace it?" (Save
    /// over an existing file; confirming again replaces it) or shows a message.
    pub fn confirm(&mut self) -> Option<PathBuf> {
        self.message = None;
        if self.request.kind == DialogKind::Folder {
            let target = self.folder_target().to_owned();
            if target.is_dir() {
                return Some(target);
            }
            self.message = Some(format!("no folder {}", target.display()));
            return None;
        }
        let text = self.name.trim().to_owned();
        let selected = self.selected.and_then(|i| self.entries.get(i)).cloned();
        if let Some(e) = selected.as_ref().filter(|e| e.is_dir) {
            self.go_to(e.path.clone());
            return None;
        }
        if text.is_empty() {
            self.message = Some("type a file name or pick a file".into());
            return None;
        }
        // The selected entry's own path, so a name that is not UTF-8 still opens.
        let target = match selected {
            Some(e) if e.name == text => e.path,
            _ => resolve_input(&self.dir, &text, home_dir().as_deref()),
        };
        if target.is_dir() {
            self.go_to(target);
            return None;
        }
        match self.request.kind {
            DialogKind::Open => {
                if target.is_file() {
                    Some(target)
                } else {
                    self.message = Some(format!("no file {}", target.display()));
                    None
                }
            }
            _ => self.confirm_save(target),
        }
    }

    fn confirm_save(&mut self, target: PathBuf) -> Option<PathBuf> {
        let Some(parent) = target.parent().filter(|p| p.is_dir()) else {
            self.message = Some(format!("no folder {}", target.display()));
            return None;
        };
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let name = match validate_name(&name, self.request.filter.as_ref()) {
            Ok(n) => n,
            Err(e) => {
                self.message = Some(e);
                return None;
            }
        };
        let path = parent.join(name);
        if path.is_dir() {
            self.go_to(path);
            return None;
        }
        if path.exists() && self.confirm_overwrite.as_deref() != Some(path.as_path()) {
            self.confirm_overwrite = Some(path);
            return None;
        }
        Some(path)
    }

    /// Leaves the "replace it?" question without replacing.
    pub fn keep_existing(&mut self) {
        self.confirm_overwrite = None;
        self.focus_name = true;
    }

    fn confirm_label(&self) -> &'static str {
        match self.request.kind {
            DialogKind::Open => "Open",
            DialogKind::Save => "Save",
            DialogKind::Folder => "Choose folder",
        }
    }

    fn name_id(&self) -> egui::Id {
        egui::Id::new("file dialog name")
    }

    /// Draws the dialog as a modal over the window; `Some` when it is done this frame. Esc
    /// cancels (or leaves the "replace it?" question); Enter confirms (in the path bar: goes
    /// there).
    pub fn ui(&mut self, ctx: &egui::Context) -> Option<Answer> {
        use egui::{Key, Modifiers};
        // Read before any widget runs: a text field that Enter takes the focus from would
        // otherwise look like nothing had it.
        let focused_before = ctx.memory(|m| m.focused());
        let enter = ctx.input(|i| i.key_pressed(Key::Enter));
        if focused_before.is_none() || focused_before != self.path_bar_id {
            // Every press of the frame counts (a slow frame can hold several).
            let steps = ctx.input_mut(|i| {
                let mut steps = 0isize;
                while i.consume_key(Modifiers::NONE, Key::ArrowDown) {
                    steps += 1;
                }
                while i.consume_key(Modifiers::NONE, Key::ArrowUp) {
                    steps -= 1;
                }
                steps
            });
            if steps != 0 {
                self.move_selection(steps);
            }
        }
        if ctx.input_mut(|i| i.consume_key(Modifiers::NONE, Key::Escape)) {
            if self.confirm_overwrite.is_some() {
                self.keep_existing();
            } else {
                return Some(Answer::Cancelled);
            }
        }
        let mut answer = None;
        let screen = ctx.content_rect();
        let width = (screen.width() - 80.0).clamp(320.0, 760.0);
        let list_height = (screen.height() - 320.0).clamp(100.0, 420.0);
        egui::Modal::new(egui::Id::new("file dialog")).show(ctx, |ui| {
            ui.set_width(width);
            ui.heading(&self.request.title);
            ui.add_space(4.0);
            let path_bar = self.toolbar_ui(ui);
            self.path_bar_id = Some(path_bar);
            self.recent_ui(ui);
            ui.add_space(4.0);
            egui::Frame::group(ui.style())
                .inner_margin(2.0)
                .show(ui, |ui| self.list_ui(ui, list_height, &mut answer));
            ui.horizontal(|ui| {
                let mut hidden = self.show_hidden;
                if ui.checkbox(&mut hidden, "Hidden files").changed() {
                    self.set_show_hidden(hidden);
                }
                if let Some(f) = self.file_filter() {
                    ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                        ui.weak(f.describe());
                    });
                }
            });
            let name_field = self.name_ui(ui);
            // The line is kept when empty, so a message does not shift the dialog.
            let m = self.message.as_deref().or(self.list_error.as_deref());
            ui.colored_label(ui.visuals().error_fg_color, m.unwrap_or(" "));
            ui.add_space(4.0);
            if let Some(done) = self.buttons_ui(ui) {
                answer = Some(done);
            }
            // Enter in the path bar goes there; in the name field, or with nothing focused,
            // it confirms.
            if answer.is_none() && enter {
                let in_path_bar = focused_before == Some(path_bar);
                let in_name = focused_before == Some(name_field);
                if in_path_bar {
                    self.submit_path_bar();
                } else if in_name || focused_before.is_none() {
                    answer = self.confirm().map(Answer::Picked);
                    self.focus_name = true;
                }
            }
        });
        if answer.is_some() {
            ctx.memory_mut(|m| m.surrender_focus(self.name_id()));
        }
        answer
    }

    /// Up, Home, Refresh and the path bar; returns the path bar's id.
    fn toolbar_ui(&mut self, ui: &mut egui::Ui) -> egui::Id {
        ui.horizontal(|ui| {
            let can_up = self.dir.parent().is_some();
            if ui
                .add_enabled(can_up, egui::Button::new("⬆ Up"))
                .on_hover_text("The parent folder")
                .clicked()
            {
                self.go_up();
            }
            if ui
                .button("🏠 Home")
                .on_hover_text("Your home folder")
                .clicked()
            {
                self.go_home();
            }
            if ui.button("⟳").on_hover_text("List again").clicked() {
                self.refresh();
            }
            let bar = ui.add(
                egui::TextEdit::singleline(&mut self.path_text)
                    .desired_width(f32::INFINITY)
                    .hint_text("folder")
                    .id_salt("file dialog path"),
            );
            bar.on_hover_text("Type a folder and press Enter").id
        })
        .inner
    }

    /// The recent folders, one button each (the folder's name; the whole path on hover).
    fn recent_ui(&mut self, ui: &mut egui::Ui) {
        if self.request.recent_dirs.is_empty() {
            return;
        }
        let mut go = None;
        ui.horizontal_wrapped(|ui| {
            ui.weak("Recent folders:");
            for d in &self.request.recent_dirs {
                let name = d.file_name().map_or_else(
                    || d.display().to_string(),
                    |n| n.to_string_lossy().into_owned(),
                );
                let here = *d == self.dir;
                if ui
                    .selectable_label(here, name)
                    .on_hover_text(d.display().to_string())
                    .clicked()
                {
                    go = Some(d.clone());
                }
            }
        });
        if let Some(d) = go {
            self.go_to(d);
        }
    }

    fn list_ui(&mut self, ui: &mut egui::Ui, height: f32, answer: &mut Option<Answer>) {
        let row_height = ui.text_style_height(&egui::TextStyle::Body) + 6.0;
        let mut clicked = None;
        let mut activated = None;
        let mut area = egui::ScrollArea::vertical()
            .auto_shrink([false, false])
            .max_height(height)
            .min_scrolled_height(height);
        if std::mem::take(&mut self.scroll_to_selected) {
            let top = self.selected.map_or(0.0, |i| i as f32 * row_height);
            let view = if self.view_height > 0.0 {
                self.view_height
            } else {
                height
            };
            let y = if top < self.scroll_y {
                top
            } else if top + row_height > self.scroll_y + view {
                top + row_height - view
            } else {
                self.scroll_y
            };
            area = area.vertical_scroll_offset(y.max(0.0));
        }
        // Rows touch: show_rows places them by the spacing of the Ui it is given.
        ui.spacing_mut().item_spacing.y = 0.0;
        let out = area.show_rows(ui, row_height, self.entries.len(), |ui, rows| {
            for i in rows {
                let r = self.row_ui(ui, i, row_height);
                if r.double_clicked() {
                    activated = Some(i);
                } else if r.clicked() {
                    clicked = Some(i);
                }
            }
        });
        self.scroll_y = out.state.offset.y;
        self.view_height = out.inner_rect.height();
        if self.entries.is_empty() && self.list_error.is_none() {
            let what = match (self.request.kind, self.file_filter()) {
                (DialogKind::Folder, _) => "(no folders in here)".to_owned(),
                (_, Some(f)) => format!("(no folders or {} files here)", f.label),
                (_, None) => "(empty folder)".to_owned(),
            };
            let r = ui.min_rect();
            ui.painter().text(
                r.center_top() + egui::vec2(0.0, 20.0),
                egui::Align2::CENTER_CENTER,
                what,
                egui::TextStyle::Body.resolve(ui.style()),
                ui.visuals().weak_text_color(),
            );
        }
        if let Some(i) = clicked {
            self.select(i);
            self.focus_name = true;
        }
        if let Some(i) = activated {
            if let Some(p) = self.activate(i) {
                *answer = Some(Answer::Picked(p));
            }
        }
    }

    fn row_ui(&self, ui: &mut egui::Ui, i: usize, height: f32) -> egui::Response {
        let e = &self.entries[i];
        let selected = self.selected == Some(i);
        let (rect, resp) = ui.allocate_exact_size(
            egui::vec2(ui.available_width(), height),
            egui::Sense::click(),
        );
        resp.widget_info(|| {
            egui::WidgetInfo::selected(egui::WidgetType::SelectableLabel, true, selected, &e.name)
        });
        if ui.is_rect_visible(rect) {
            let v = ui.visuals();
            let fill = if selected {
                Some(v.selection.bg_fill)
            } else if resp.hovered() {
                Some(v.widgets.hovered.weak_bg_fill)
            } else {
                None
            };
            if let Some(fill) = fill {
                ui.painter().rect_filled(rect, 2.0, fill);
            }
            let text_color = if selected {
                v.selection.stroke.color
            } else {
                v.text_color()
            };
            let font = egui::TextStyle::Body.resolve(ui.style());
            let (icon, color) = if e.is_dir {
                ("🗀", egui::Color32::from_rgb(230, 190, 90))
            } else {
                ("🗋", text_color)
            };
            let left = rect.left_center() + egui::vec2(6.0, 0.0);
            ui.painter()
                .text(left, egui::Align2::LEFT_CENTER, icon, font.clone(), color);
            let name = if e.is_dir {
                format!("{}/", e.name)
            } else {
                e.name.clone()
            };
            ui.painter().text(
                left + egui::vec2(22.0, 0.0),
                egui::Align2::LEFT_CENTER,
                name,
                font.clone(),
                text_color,
            );
            if let Some(size) = e.size_bytes {
                ui.painter().text(
                    rect.right_center() - egui::vec2(8.0, 0.0),
                    egui::Align2::RIGHT_CENTER,
                    human_size(size),
                    font,
                    ui.visuals().weak_text_color(),
                );
            }
        }
        resp
    }

    /// The name field (Open and Save) or the folder to be chosen; returns the field's id.
    fn name_ui(&mut self, ui: &mut egui::Ui) -> egui::Id {
        let id = self.name_id();
        if self.request.kind == DialogKind::Folder {
            ui.horizontal(|ui| {
                ui.label("Folder:");
                ui.strong(self.folder_target().display().to_string());
            });
            return id;
        }
        ui.horizontal(|ui| {
            ui.label("Name:");
            let before = self.name.clone();
            let field = egui::TextEdit::singleline(&mut self.name)
                .id(id)
                .desired_width(f32::INFINITY)
                .hint_text(match self.request.kind {
                    DialogKind::Save => "file name",
                    _ => "file to open",
                });
            let out = field.show(ui);
            if self.name != before {
                self.name_edited();
            }
            if self.focus_name {
                self.focus_name = false;
                out.response.request_focus();
                if self.select_stem {
                    // Saving: the name without its extension is selected, so typing replaces
                    // the name and keeps the extension.
                    self.select_stem = false;
                    let stem_chars = match self.name.rfind('.') {
                        Some(dot) if dot > 0 => self.name[..dot].chars().count(),
                        _ => self.name.chars().count(),
                    };
                    let mut state = out.state;
                    state
                        .cursor
                        .set_char_range(Some(egui::text::CCursorRange::two(
                            egui::text::CCursor::new(0),
                            egui::text::CCursor::new(stem_chars),
                        )));
                    state.store(ui.ctx(), id);
                }
            }
        });
        id
    }

    fn buttons_ui(&mut self, ui: &mut egui::Ui) -> Option<Answer> {
        let mut answer = None;
        ui.horizontal(|ui| {
            if let Some(path) = self.confirm_overwrite.clone() {
                let name = path
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                ui.colored_label(
                    ui.visuals().warn_fg_color,
                    format!("\"{name}\" already exists. Replace it?"),
                );
                ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                    if ui.add(button("Replace")).clicked() {
                        answer = Some(Answer::Picked(path));
                    }
                    if ui.add(button("Keep it")).clicked() {
                        self.keep_existing();
                    }
                });
                return;
            }
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                if ui.add(button(self.confirm_label())).clicked() {
                    answer = self.confirm().map(Answer::Picked);
                    self.focus_name = true;
                }
                if ui.add(button("Cancel")).clicked() {
                    answer = Some(Answer::Cancelled);
                }
            });
        });
        answer
    }
}

/// The dialog's buttons, one width.
fn button(text: &str) -> egui::Button<'_> {
    egui::Button::new(text).min_size(egui::vec2(90.0, 0.0))
}

/// What turns the chosen path into the app's message.
type Finish<T> = Box<dyn FnOnce(PathBuf) -> T + Send>;

/// The editor's file dialogs: opens the native or the built-in one for each request (see the
/// module doc), draws the built-in one, and sends every chosen path, turned into a `T` by the
/// request's `finish`, down one channel. Nothing is sent on cancel.
pub struct FileDialogs<T> {
    mode: DialogMode,
    /// Why no native dialog can be shown here, checked once.
    unavailable: Option<String>,
    /// A native dialog failed this session (`auto` then stays with the built-in one).
    native_failed: bool,
    /// The "using the built-in dialog" notice was given.
    told: bool,
    tx: Sender<T>,
    failed_tx: Sender<(DialogRequest, Finish<T>)>,
    failed_rx: Receiver<(DialogRequest, Finish<T>)>,
    builtin: Option<(FileDialog, Finish<T>)>,
    notice: Option<String>,
}

impl<T: Send + 'static> FileDialogs<T> {
    /// Dialogs in `mode` whose answers go to `tx`.
    pub fn new(mode: DialogMode, tx: Sender<T>) -> Self {
        let (failed_tx, failed_rx) = channel();
        FileDialogs {
            mode,
            unavailable: native_unavailable(),
            native_failed: false,
            told: false,
            tx,
            failed_tx,
            failed_rx,
            builtin: None,
            notice: None,
        }
    }

    /// Dialogs in the mode [`MODE_ENV`] asks for (an unknown value is a notice, and `auto`).
    pub fn from_env(tx: Sender<T>) -> Self {
        let (mode, notice) = match DialogMode::from_env() {
            Ok(m) => (m, None),
            Err(e) => (DialogMode::Auto, Some(e)),
        };
        let mut d = FileDialogs::new(mode, tx);
        d.notice = notice;
        d
    }

    /// The mode in use.
    pub fn mode(&self) -> DialogMode {
        self.mode
    }

    /// Uses `mode` from the next request on.
    pub fn set_mode(&mut self, mode: DialogMode) {
        self.mode = mode;
    }

    /// The built-in dialog, while it is showing.
    pub fn builtin(&self) -> Option<&FileDialog> {
        self.builtin.as_ref().map(|(d, _)| d)
    }

    /// Asks `request`; the chosen path, through `finish`, goes down the channel (a built-in
    /// dialog open already is replaced).
    pub fn open(
        &mut self,
        ctx: &egui::Context,
        request: DialogRequest,
        finish: impl FnOnce(PathBuf) -> T + Send + 'static,
    ) {
        let native = match self.mode {
            DialogMode::Builtin => false,
            DialogMode::Native => true,
            DialogMode::Auto if self.native_failed => false,
            DialogMode::Auto => match &self.unavailable {
                Some(why) => {
                    if !self.told {
                        self.told = true;
                        self.notice = Some(format!(
                            "no native file dialog here ({why}): using the built-in one"
                        ));
                    }
                    false
                }
                None => true,
            },
        };
        if !native {
            self.builtin = Some((FileDialog::new(request), Box::new(finish)));
            ctx.request_repaint();
            return;
        }
        let tx = self.tx.clone();
        let failed_tx = self.failed_tx.clone();
        let ctx = ctx.clone();
        std::thread::spawn(move || {
            let t0 = Instant::now();
            match native_pick(&request) {
                Some(p) => {
                    let _ = tx.send(finish(p));
                }
                None if t0.elapsed() < NATIVE_FAILURE_WINDOW => {
                    let _ = failed_tx.send((request, Box::new(finish)));
                }
                // Cancelled.
                None => {}
            }
            ctx.request_repaint();
        });
    }

    /// Draws the built-in dialog when one is showing (call once a frame, after the window's
    /// panels). Returns a notice for the status line: a native dialog that failed, the
    /// built-in one used instead, a bad [`MODE_ENV`].
    pub fn ui(&mut self, ctx: &egui::Context) -> Option<String> {
        while let Ok((request, finish)) = self.failed_rx.try_recv() {
            self.native_failed = true;
            self.told = true;
            self.notice = Some(
                "the native file dialog could not be shown (no desktop portal or zenity \
                 answered): using the built-in one"
                    .into(),
            );
            self.builtin = Some((FileDialog::new(request), finish));
        }
        let answer = self.builtin.as_mut().and_then(|(d, _)| d.ui(ctx));
        match answer {
            Some(Answer::Picked(p)) => {
                if let Some((_, finish)) = self.builtin.take() {
                    let _ = self.tx.send(finish(p));
                    ctx.request_repaint();
                }
            }
            Some(Answer::Cancelled) => self.builtin = None,
            None => {}
        }
        self.notice.take()
    }
}

/// The native dialog for `request`, blocking until it answers.
fn native_pick(request: &DialogRequest) -> Option<PathBuf> {
    let mut d = rfd::FileDialog::new()
        .set_title(&request.title)
        .set_directory(&request.dir);
    if let Some(f) = &request.filter {
        d = d.add_filter(&f.label, f.extensions.as_slice());
    }
    match request.kind {
        DialogKind::Open => d.pick_file(),
        DialogKind::Save => d.set_file_name(&request.file_name).save_file(),
        DialogKind::Folder => d.pick_folder(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh folder in the system's temp folder, removed when dropped.
    fn temp(name: &str) -> tempfile::TempDir {
        tempfile::Builder::new()
            .prefix(&format!("cascades-file-dialog-{name}-"))
            .tempdir()
            .unwrap()
    }

    fn touch(p: &Path) {
        std::fs::write(p, b"x").unwrap();
    }

    fn names(entries: &[Entry]) -> Vec<&str> {
        entries.iter().map(|e| e.name.as_str()).collect()
    }

    #[test]
    fn listing_puts_folders_first_sorts_ignoring_case_and_filters() {
        let tmp = temp("list");
        let d = tmp.path();
        for f in ["b.ron", "A.ron", "c.RON", "notes.txt", ".hidden.ron"] {
            touch(&d.join(f));
        }
        for f in ["zeta", "Alpha", ".git"] {
            std::fs::create_dir(d.join(f)).unwrap();
        }
        let ron = Filter::new("Cascades graph", &["ron"]);
        let e = list_dir(d, Some(&ron), false).unwrap();
        assert_eq!(names(&e), ["Alpha", "zeta", "A.ron", "b.ron", "c.RON"]);
        assert!(e[0].is_dir && e[0].size_bytes.is_none());
        assert_eq!(e[2].size_bytes, Some(1));
        let all = list_dir(d, Some(&ron), true).unwrap();
        assert_eq!(
            names(&all),
            [
                ".git",
                "Alpha",
                "zeta",
                ".hidden.ron",
                "A.ron",
                "b.ron",
                "c.RON"
            ]
        );
        let unfiltered = list_dir(d, None, false).unwrap();
        assert!(names(&unfiltered).contains(&"notes.txt"));
        assert!(list_dir(&d.join("missing"), None, false).is_err());
    }

    #[test]
    fn path_input_resolves_relative_home_and_dots() {
        let cur = Path::new("/a/b");
        let home = Some(Path::new("/home/u"));
        assert_eq!(resolve_input(cur, "c", home), Path::new("/a/b/c"));
        assert_eq!(resolve_input(cur, "../c/./d", home), Path::new("/a/c/d"));
        assert_eq!(resolve_input(cur, "/x/y/", home), Path::new("/x/y"));
        assert_eq!(resolve_input(cur, " ~ ", home), Path::new("/home/u"));
        assert_eq!(resolve_input(cur, "~/g", home), Path::new("/home/u/g"));
        assert_eq!(resolve_input(cur, "~g", home), Path::new("/a/b/~g"));
        assert_eq!(resolve_input(cur, "../../../..", home), Path::new("/"));
    }

    #[test]
    fn names_are_validated_and_get_the_default_extension() {
        let ron = Filter::new("Cascades graph", &["ron"]);
        let mesh = Filter::new("mesh", &["glb", "obj", "ply"]);
        assert_eq!(validate_name(" rock ", Some(&ron)).unwrap(), "rock.ron");
        assert_eq!(validate_name("rock.RON", Some(&ron)).unwrap(), "rock.RON");
        assert_eq!(validate_name("rock.obj", Some(&mesh)).unwrap(), "rock.obj");
        assert_eq!(validate_name("rock", Some(&mesh)).unwrap(), "rock.glb");
        assert!(validate_name("rock.txt", Some(&ron))
            .unwrap_err()
            .contains(".ron"));
        assert_eq!(validate_name("any.txt", None).unwrap(), "any.txt");
        for bad in ["", "  ", ".", "..", "a/b", "a\0b"] {
            assert!(validate_name(bad, Some(&ron)).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn the_path_bar_navigates_and_refuses_missing_folders() {
        let tmp = temp("nav");
        let d = tmp.path();
        std::fs::create_dir_all(d.join("sub/deeper")).unwrap();
        touch(&d.join("sub/g.ron"));
        let mut fd =
            FileDialog::new(DialogRequest::open("Open", d.to_path_buf()).filter("g", &["ron"]));
        assert_eq!(names(fd.entries()), ["sub"]);
        fd.set_path_text("sub");
        fd.submit_path_bar();
        assert_eq!(fd.dir(), d.join("sub"));
        assert_eq!(names(fd.entries()), ["deeper", "g.ron"]);
        fd.set_path_text("nope/also");
        fd.submit_path_bar();
        assert_eq!(fd.dir(), d.join("sub"), "stays");
        assert!(fd.message().unwrap().contains("no folder"));
        // A file in the path bar: its folder, with its name ready to open.
        fd.set_path_text(&d.join("sub/g.ron").to_string_lossy());
        fd.submit_path_bar();
        assert_eq!(fd.name(), "g.ron");
        assert_eq!(fd.confirm(), Some(d.join("sub/g.ron")));
        fd.go_up();
        assert_eq!(fd.dir(), d);
        // Typing a folder's name in the name field enters it.
        fd.set_name("sub");
        assert_eq!(fd.confirm(), None);
        assert_eq!(fd.dir(), d.join("sub"));
        fd.set_name("missing.ron");
        assert_eq!(fd.confirm(), None);
        assert!(fd.message().unwrap().contains("no file"));
    }

    #[test]
    fn the_arrow_keys_move_the_selection_within_the_list() {
        let tmp = temp("arrows");
        let d = tmp.path();
        std::fs::create_dir(d.join("sub")).unwrap();
        touch(&d.join("a.ron"));
        touch(&d.join("b.ron"));
        let mut fd =
            FileDialog::new(DialogRequest::open("Open", d.to_path_buf()).filter("g", &["ron"]));
        fd.move_selection(-1);
        assert_eq!(
            fd.selected().unwrap().name,
            "b.ron",
            "from none, up is the last"
        );
        fd.move_selection(1);
        assert_eq!(fd.selected().unwrap().name, "b.ron", "stays at the end");
        fd.move_selection(-1);
        assert_eq!(fd.name(), "a.ron", "a file fills the name field");
        fd.move_selection(-5);
        assert_eq!(fd.selected().unwrap().name, "sub");
        assert_eq!(fd.name(), "", "a folder selected names no file to open");
        assert_eq!(fd.confirm(), None, "Enter on a folder enters it");
        assert_eq!(fd.dir(), d.join("sub"));
        fd.move_selection(1);
        assert!(
            fd.selected().is_none(),
            "an empty folder has nothing to select"
        );
    }

    #[test]
    fn an_unreadable_folder_is_a_message_not_a_panic() {
        let tmp = temp("unreadable");
        let d = tmp.path();
        let mut fd = FileDialog::new(DialogRequest::open("Open", d.join("gone")));
        assert!(fd.entries().is_empty());
        assert!(fd.list_error().unwrap().contains("cannot read"));
        fd.go_up();
        assert_eq!(fd.dir(), d);
        assert!(fd.list_error().is_none());
    }

    #[test]
    fn saving_over_a_file_asks_first() {
        let tmp = temp("save");
        let d = tmp.path();
        touch(&d.join("old.ron"));
        let req = DialogRequest::save("Save", d.to_path_buf(), "new").filter("g", &["ron"]);
        let mut fd = FileDialog::new(req);
        assert_eq!(fd.confirm(), Some(d.join("new.ron")), "extension added");
        fd.set_name("old");
        assert_eq!(fd.confirm(), None);
        assert_eq!(fd.confirming_overwrite(), Some(d.join("old.ron").as_path()));
        assert_eq!(fd.confirm(), Some(d.join("old.ron")), "confirmed");
        fd.set_name("old.txt");
        assert_eq!(fd.confirm(), None);
        assert!(fd.message().unwrap().contains(".ron"));
        // A selected folder is entered; a name typed after selecting it is saved here.
        std::fs::create_dir(d.join("sub")).unwrap();
        fd.refresh();
        fd.set_name("kept");
        fd.select_named("sub");
        assert_eq!(fd.name(), "kept");
        fd.set_name("typed");
        assert_eq!(fd.confirm(), Some(d.join("typed.ron")));
        fd.select_named("sub");
        assert_eq!(fd.confirm(), None);
        assert_eq!(fd.dir(), d.join("sub"));
        assert_eq!(fd.confirm(), Some(d.join("sub/typed.ron")));
    }

    #[test]
    fn a_folder_dialog_chooses_the_selected_folder_or_the_one_shown() {
        let tmp = temp("folder");
        let d = tmp.path();
        std::fs::create_dir(d.join("out")).unwrap();
        touch(&d.join("file.ron"));
        let mut fd = FileDialog::new(DialogRequest::folder("Export", d.to_path_buf()));
        assert_eq!(names(fd.entries()), ["out"], "only folders");
        assert_eq!(fd.confirm(), Some(d.to_path_buf()));
        fd.select_named("out");
        assert_eq!(fd.confirm(), Some(d.join("out")));
    }

    #[test]
    fn the_mode_parses_and_the_native_check_reads_the_environment() {
        assert_eq!(DialogMode::parse(" Builtin "), Some(DialogMode::Builtin));
        assert_eq!(DialogMode::parse("native"), Some(DialogMode::Native));
        assert_eq!(DialogMode::parse(""), Some(DialogMode::Auto));
        assert_eq!(DialogMode::parse("gtk"), None);
        let tmp = temp("env");
        let d = tmp.path();
        let bin = d.join("bin");
        std::fs::create_dir(&bin).unwrap();
        let env = |vars: &'static [(&'static str, &'static str)], path: Option<PathBuf>| {
            move |name: &str| {
                if name == "PATH" {
                    return path.clone().map(OsString::from);
                }
                vars.iter()
                    .find(|(k, _)| *k == name)
                    .map(|(_, v)| OsString::from(v))
            }
        };
        assert!(native_unavailable_in(env(&[], Some(bin.clone()))).is_some());
        assert!(native_unavailable_in(env(&[("DBUS_SESSION_BUS_ADDRESS", "")], None)).is_some());
        assert!(native_unavailable_in(env(
            &[("DBUS_SESSION_BUS_ADDRESS", "unix:path=/run/user/1/bus")],
            None
        ))
        .is_none());
        let zenity = bin.join("zenity");
        touch(&zenity);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            assert!(
                native_unavailable_in(env(&[], Some(bin.clone()))).is_some(),
                "not executable"
            );
            std::fs::set_permissions(&zenity, std::fs::Permissions::from_mode(0o755)).unwrap();
        }
        assert!(native_unavailable_in(env(&[], Some(bin.clone()))).is_none());
    }
}
