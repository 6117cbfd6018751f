//! Shader export into a folder, all or nothing.

use super::{io_error, ExportError};
use crate::compile::export::{ExportedFile, Target};
use crate::compile::shaders::ShaderLibrary;
use crate::graph::Graph;
use crate::nodes::NodeRegistry;
use std::path::{Path, PathBuf};

/// Compiles `graph` and writes its shaders for `targets` into `dir` (created if missing) as
/// `{stem}.*`; `source` names the graph's file in every header. All or nothing: see
/// [`write_folder`]. Returns the paths written.
pub fn export_shaders(
    graph: &Graph,
    reg: &NodeRegistry,
    shaders: &ShaderLibrary,
    targets: &[Target],
    stem: &str,
    source: &str,
    dir: &Path,
) -> Result<Vec<PathBuf>, ExportError> {
    let compiled = crate::compile::compile(graph, reg, shaders)?;
    let mut targets = targets.to_vec();
    targets.sort();
    targets.dedup();
    // Every target is generated and validated before the first byte is written.
    let files = crate::compile::export::export(&compiled, shaders, &targets, stem, source)?;
    write_folder(dir, &files)
}

/// Writes `files` into `dir`, all or nothing. Each is first written into a hidden staging
/// folder inside `dir`, beside its destination (so the final renames stay on one filesystem);
/// only when every one is there are they moved in, the files they replace kept aside until the
/// last move succeeds. On any failure the replaced files are put back and what was written is
/// removed: the staged files, the staging folder, and `dir` itself if this made it. Returns
/// the paths written.
pub fn write_folder(dir: &Path, files: &[ExportedFile]) -> Result<Vec<PathBuf>, ExportError> {
    let dests: Vec<PathBuf> = files.iter().map(|f| dir.join(&f.name)).collect();
    // Refused before anything is written; checked again as each file moves in.
    if let Some(dest) = dests.iter().find(|d| is_dir(d)) {
        return Err(occupied(dest));
    }
    let created = create_missing_dirs(dir).map_err(io_error(dir))?;
    let staging = dir.join(format!(".cascades-export.{}.tmp", std::process::id()));
    let result = match std::fs::create_dir(&staging) {
        Ok(()) => {
            let result = stage_and_commit(&staging, files, &dests);
            if result.is_ok() {
                // What is left is the replaced files, superseded now.
                let _ = std::fs::remove_dir_all(&staging);
            } else {
                remove_staging(&staging, files);
            }
            result
        }
        Err(e) => Err(io_error(&staging)(e)),
    };
    if result.is_err() {
        for d in created.iter().rev() {
            let _ = std::fs::remove_dir(d);
        }
    }
    result.map(|()| dests)
}

fn is_dir(path: &Path) -> bool {
    std::fs::symlink_metadata(path).is_ok_and(|m| m.is_dir())
}

fn occupied(path: &Path) -> ExportError {
    ExportError::Occupied {
        path: path.display().to_string(),
    }
}

/// The folders `create_dir_all(dir)` makes, outermost first, made.
fn create_missing_dirs(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut missing: Vec<PathBuf> = dir
        .ancestors()
        .take_while(|d| !d.as_os_str().is_empty() && !d.exists())
        .map(Path::to_path_buf)
        .collect();
    missing.reverse();
    std::fs::create_dir_all(dir)?;
    Ok(missing)
}

/// Name of the folder inside the staging folder that holds the files being replaced.
const REPLACED: &str = "replaced";

/// Writes every file into `staging`, then moves each to its destination; on a failure, undoes
/// the moves and puts the replaced files back.
fn stage_and_commit(
    staging: &Path,
    files: &[ExportedFile],
    dests: &[PathBuf],
) -> Result<(), ExportError> {
    use std::io::Write as _;
    for (f, dest) in files.iter().zip(dests) {
        (|| {
            let mut out = std::fs::File::create(staging.join(&f.name))?;
            out.write_all(&f.bytes)?;
            out.sync_all()
        })()
        .map_err(io_error(dest))?;
    }
    let aside = staging.join(REPLACED);
    let mut replaced: Vec<(PathBuf, &Path)> = Vec::new();
    let mut moved: Vec<&Path> = Vec::new();
    let mut commit = || -> Result<(), ExportError> {
        for (f, dest) in files.iter().zip(dests) {
            match std::fs::symlink_metadata(dest) {
                Ok(m) if m.is_dir() => return Err(occupied(dest)),
                Ok(_) => {
                    if !aside.exists() {
                        std::fs::create_dir(&aside).map_err(io_error(&aside))?;
                    }
                    let kept = aside.join(&f.name);
                    std::fs::rename(dest, &kept).map_err(io_error(dest))?;
                    replaced.push((kept, dest));
                }
                Err(_) => {}
            }
            std::fs::rename(staging.join(&f.name), dest).map_err(io_error(dest))?;
            moved.push(dest);
        }
        Ok(())
    };
    let result = commit();
    if result.is_err() {
        for dest in moved {
            let _ = std::fs::remove_file(dest);
        }
        for (kept, dest) in &replaced {
            let _ = std::fs::rename(kept, dest);
        }
    }
    result
}

/// Removes what a failed export staged. Only the staged files are deleted: a replaced file
/// that could not be put back stays in the staging folder rather than being lost.
fn remove_staging(staging: &Path, files: &[ExportedFile]) {
    for f in files {
        let _ = std::fs::remove_file(staging.join(&f.name));
    }
    let _ = std::fs::remove_dir(staging.join(REPLACED));
    let _ = std::fs::remove_dir(staging);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(name: &str, text: &str) -> ExportedFile {
        ExportedFile {
            name: name.into(),
            bytes: text.as_bytes().to_vec(),
        }
    }

    /// A fresh folder in the system's temp folder, removed when dropped.
    fn temp(name: &str) -> tempfile::TempDir {
        tempfile::Builder::new()
            .prefix(&format!("cascades-folder-{name}-"))
            .tempdir()
            .unwrap()
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn writes_every_file_and_replaces_old_ones() {
        let tmp = temp("ok");
        let dir = tmp.path().join("a/b");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("x.wgsl"), "old").unwrap();
        let written = write_folder(&dir, &[file("x.wgsl", "new"), file("y.spv", "y")]).unwrap();
        assert_eq!(written, vec![dir.join("x.wgsl"), dir.join("y.spv")]);
        assert_eq!(names(&dir), ["x.wgsl", "y.spv"]);
        assert_eq!(std::fs::read_to_string(dir.join("x.wgsl")).unwrap(), "new");
    }

    #[test]
    fn a_folder_in_the_way_leaves_nothing_and_removes_what_it_made() {
        let tmp = temp("made");
        let root = tmp.path();
        std::fs::create_dir_all(root).unwrap();
        // The folder does not exist yet: a failure must not leave it behind.
        let dir = root.join("out/deeper");
        assert!(write_folder(&dir, &[file("x", "x"), file("bad\0name", "y")]).is_err());
        assert!(names(root).is_empty(), "{:?}", names(root));
        std::fs::create_dir_all(dir.join("y")).unwrap();
        std::fs::write(dir.join("x"), "old").unwrap();
        let err = write_folder(&dir, &[file("x", "new"), file("y", "y")]).unwrap_err();
        assert!(
            err.to_string().contains(&*dir.join("y").to_string_lossy()),
            "{err}"
        );
        assert_eq!(names(&dir), ["x", "y"]);
        assert_eq!(std::fs::read_to_string(dir.join("x")).unwrap(), "old");
    }

    #[test]
    fn a_failed_move_undoes_the_ones_before_it() {
        // A folder appearing after the check (a race): the commit itself must roll back.
        let tmp = temp("race");
        let dir = tmp.path();
        std::fs::create_dir_all(dir.join("c")).unwrap();
        std::fs::write(dir.join("a"), "old a").unwrap();
        let staging = dir.join(".staging");
        std::fs::create_dir(&staging).unwrap();
        let files = [file("a", "new a"), file("b", "b"), file("c", "c")];
        let dests: Vec<PathBuf> = files.iter().map(|f| dir.join(&f.name)).collect();
        assert!(stage_and_commit(&staging, &files, &dests).is_err());
        remove_staging(&staging, &files);
        assert_eq!(names(dir), ["a", "c"]);
        assert_eq!(std::fs::read_to_string(dir.join("a")).unwrap(), "old a");
    }
}
