//! Writing files so that nothing partial is ever left behind: [`write_atomic`] writes a
//! temporary beside the target, syncs it, renames it over the target and syncs the folder.
//! Temporaries share one recognisable name, `.<name>.cascades-tmp.<pid>.<n>`, so a write
//! interrupted by a kill is cleaned up by the next write of the same target. [`AtomicFile`] does
//! the same for a file written piece by piece, and [`TempFile`] is a scratch file beside a
//! target, removed when dropped.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// The marker between a target's name and the writer's pid in a temporary's name.
pub const TEMP_MARKER: &str = ".cascades-tmp.";

/// Distinguishes temporaries of one process (two threads may write the same target).
static NEXT_TEMP: AtomicU64 = AtomicU64::new(0);

/// The prefix every temporary of `name` starts with: `.<name>.cascades-tmp.`.
fn temp_prefix(name: &str) -> String {
    format!(".{name}{TEMP_MARKER}")
}

/// The temporary a write of `path` by process `pid` with sequence number `seq` uses.
pub fn temp_path(path: &Path, pid: u32, seq: u64) -> Option<PathBuf> {
    let name = path.file_name()?.to_string_lossy();
    Some(folder_of(path).join(format!("{}{pid}.{seq}", temp_prefix(&name))))
}

fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_owned(),
        _ => PathBuf::from("."),
    }
}

/// Whether process `pid` may still be running. Only Linux's `/proc` can tell; elsewhere every
/// pid counts as alive, so nothing that might be in use is removed.
fn pid_alive(pid: u32) -> bool {
    let proc = Path::new("/proc");
    if !proc.join("self").exists() {
        return true;
    }
    proc.join(pid.to_string()).exists()
}

/// Removes temporaries of `path` left by processes that are no longer running (killed during a
/// write). Temporaries of this process and of live processes are left alone. Best effort: a
/// folder that cannot be listed is not an error of the write that follows.
pub fn remove_stale_temporaries(path: &Path) {
    let Some(name) = path.file_name() else {
        return;
    };
    let prefix = temp_prefix(&name.to_string_lossy());
    let Ok(entries) = std::fs::read_dir(folder_of(path)) else {
        return;
    };
    let me = std::process::id();
    for entry in entries.flatten() {
        let file_name = entry.file_name();
        let file_name = file_name.to_string_lossy();
        let Some(rest) = file_name.strip_prefix(&prefix) else {
            continue;
        };
        let pid = rest.split('.').next().and_then(|p| p.parse::<u32>().ok());
        match pid {
            Some(pid) if pid != me && !pid_alive(pid) => {
                let _ = std::fs::remove_file(entry.path());
            }
            _ => {}
        }
    }
}

/// Writes `bytes` to `path` atomically: stale temporaries of `path` are removed, the bytes go
/// to a fresh temporary beside it, which is synced and renamed over `path`, then the folder is
/// synced so the rename survives a power cut. On failure the old file is untouched and the
/// temporary removed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let file = AtomicFile::create(path)?;
    file.file().write_all(bytes)?;
    file.commit()
}

/// A temporary file beside a target, named as [`temp_path`] names them (so what a killed
/// process leaves is removed by the next write of the target), opened for reading and
/// writing, and removed when dropped.
#[derive(Debug)]
pub struct TempFile {
    path: PathBuf,
    file: std::fs::File,
    /// Set once the file was renamed away ([`AtomicFile::commit`]): nothing to remove.
    kept: bool,
}

impl TempFile {
    /// A new, empty temporary beside `target` (stale temporaries of `target` are removed
    /// first).
    pub fn beside(target: &Path) -> std::io::Result<Self> {
        let seq = NEXT_TEMP.fetch_add(1, Ordering::Relaxed);
        let path = temp_path(target, std::process::id(), seq)
            .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidInput, "no file name"))?;
        remove_stale_temporaries(target);
        let file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create_new(true)
            .open(&path)?;
        Ok(TempFile {
            path,
            file,
            kept: false,
        })
    }

    /// The open file (`&File` reads, writes and seeks).
    pub fn file(&self) -> &std::fs::File {
        &self.file
    }

    /// Where it is.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl std::io::Write for TempFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        (&self.file).write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        (&self.file).flush()
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if !self.kept {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// A file that replaces `path` only once it is whole: written to a [`TempFile`] beside it,
/// then synced and renamed over `path` by [`AtomicFile::commit`]. Dropped without a commit (an
/// error, a cancelled bake), it leaves nothing behind and the old file untouched.
#[derive(Debug)]
pub struct AtomicFile {
    target: PathBuf,
    temp: TempFile,
}

impl AtomicFile {
    /// Starts the file that will replace `path`.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        Ok(AtomicFile {
            target: path.to_owned(),
            temp: TempFile::beside(path)?,
        })
    }

    /// The file being written (`&File` writes and seeks).
    pub fn file(&self) -> &std::fs::File {
        self.temp.file()
    }

    /// Syncs the file, renames it over the target and syncs the folder, so the rename
    /// survives a power cut.
    pub fn commit(mut self) -> std::io::Result<()> {
        self.temp.file.sync_all()?;
        std::fs::rename(&self.temp.path, &self.target)?;
        self.temp.kept = true;
        sync_folder(&folder_of(&self.target))
    }
}

/// Makes a rename in `dir` durable. Some file systems cannot sync a folder; that is not an
/// error of the write, which has already happened.
fn sync_folder(dir: &Path) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        let synced = std::fs::File::open(dir).and_then(|d| d.sync_all());
        match synced {
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::InvalidInput | std::io::ErrorKind::Unsupported
                ) =>
            {
                Ok(())
            }
            other => other,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("cascades-files-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn leftovers(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(TEMP_MARKER))
            .collect();
        v.sort();
        v
    }

    #[test]
    fn stale_temporary_of_a_dead_process_is_removed_and_a_live_one_kept() {
        let dir = temp_dir("stale");
        let target = dir.join("out.glb");
        // A process that has exited: its pid is (almost surely) free.
        let mut dead = std::process::Command::new("true").spawn().unwrap();
        let dead_pid = dead.id();
        dead.wait().unwrap();
        let mut live = std::process::Command::new("sleep")
            .arg("30")
            .spawn()
            .unwrap();
        let stale = temp_path(&target, dead_pid, 0).unwrap();
        let in_use = temp_path(&target, live.id(), 0).unwrap();
        let other_target = temp_path(&dir.join("other.glb"), dead_pid, 0).unwrap();
        for p in [&stale, &in_use, &other_target] {
            std::fs::write(p, "partial").unwrap();
        }
        write_atomic(&target, b"whole").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"whole");
        assert!(!stale.exists(), "the dead writer's temporary is removed");
        assert!(in_use.exists(), "a live writer's temporary is kept");
        assert!(other_target.exists(), "another target's temporary is kept");
        live.kill().unwrap();
        live.wait().unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn failed_write_leaves_no_temporary_and_the_old_file() {
        let dir = temp_dir("failed");
        let blocked = dir.join("blocked");
        std::fs::create_dir_all(blocked.join("inner")).unwrap();
        assert!(write_atomic(&blocked, b"x").is_err());
        assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
        assert!(blocked.join("inner").is_dir());
        let file = dir.join("g.ron");
        write_atomic(&file, b"one").unwrap();
        write_atomic(&file, b"two").unwrap();
        assert_eq!(std::fs::read(&file).unwrap(), b"two");
        assert!(leftovers(&dir).is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
