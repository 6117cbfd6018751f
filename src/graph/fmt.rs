//! `cascades fmt`: rewrites graph files in the canonical form of [`to_ron_with`] (or, with
//! `--check`, names the files that are not in it), warning before a rewrite drops comments
//! (the graph model keeps none, so a save loses them).

use super::file::{parse, to_ron_with, LoadError};
use crate::nodes::NodeRegistry;
use std::io::Write;
use std::path::{Path, PathBuf};

/// What formatting one file found (and did).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileReport {
    /// The file.
    pub path: PathBuf,
    /// Its text was not canonical (and, unless checking, has been rewritten).
    pub differs: bool,
    /// It holds `//` or `/*` comments, which the canonical form does not keep.
    pub has_comments: bool,
}

/// A file `fmt` could not read, parse or write.
#[derive(Debug, thiserror::Error)]
pub enum FmtError {
    /// The file could not be read, or is not a graph file.
    #[error(transparent)]
    Load(#[from] LoadError),
    /// The canonical text could not be written (the old file is untouched).
    #[error("cannot write {path}: {cause}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        cause: std::io::Error,
    },
}

/// The canonical text of a graph file's `text`; `path` names the file in errors.
pub fn canonical(text: &str, path: &Path, reg: &NodeRegistry) -> Result<String, LoadError> {
    Ok(to_ron_with(&parse(text, path)?, reg))
}

/// Whether RON `text` holds a `//` or `/*` comment outside string literals (plain `"..."`
/// with backslash escapes, and raw `r#"..."#`).
pub fn has_comments(text: &str) -> bool {
    let b = text.as_bytes();
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
            }
            b'r' if matches!(b.get(i + 1), Some(b'"' | b'#'))
                && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_')) =>
            {
                let hashes = b[i + 1..].iter().take_while(|&&c| c == b'#').count();
                let open = i + 1 + hashes;
                if b.get(open) == Some(&b'"') {
                    let close: Vec<u8> = std::iter::once(b'"')
                        .chain(std::iter::repeat_n(b'#', hashes))
                        .collect();
                    i = b[open + 1..]
                        .windows(close.len())
                        .position(|w| w == close.as_slice())
                        .map_or(b.len(), |p| open + 1 + p + close.len() - 1);
                } else {
                    i = open - 1;
                }
            }
            b'/' if matches!(b.get(i + 1), Some(b'/' | b'*')) => return true,
            _ => {}
        }
        i += 1;
    }
    false
}

/// Formats one file: compares it with its canonical text and, unless `check_only`, rewrites it
/// atomically when they differ. `before_write` sees the report just before the file is
/// rewritten (where a warning about dropped comments belongs).
pub fn format_file(
    path: &Path,
    reg: &NodeRegistry,
    check_only: bool,
    before_write: &mut dyn FnMut(&FileReport),
) -> Result<FileReport, FmtError> {
    let text = std::fs::read_to_string(path).map_err(|cause| LoadError::Io {
        path: path.to_owned(),
        cause,
    })?;
    let canonical = canonical(&text, path, reg)?;
    let report = FileReport {
        path: path.to_owned(),
        differs: canonical != text,
        has_comments: has_comments(&text),
    };
    if report.differs && !check_only {
        before_write(&report);
        crate::files::write_atomic(path, canonical.as_bytes()).map_err(|cause| {
            FmtError::Write {
                path: path.to_owned(),
                cause,
            }
        })?;
    }
    Ok(report)
}

/// `cascades fmt [--check] FILE...`: formats each file, writing what it finds to `out` (with
/// `--check`, one line per file that differs) and warnings and errors to `err`. The exit
/// status: 0 when every file is (now) canonical, 1 when a checked file differs or a file
/// could not be formatted. A file with comments is named in a warning before they are dropped.
pub fn run(
    paths: &[PathBuf],
    check_only: bool,
    reg: &NodeRegistry,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> u8 {
    let mut status = 0;
    for path in paths {
        // Messages are best effort: a closed pipe must not change the exit status.
        let mut warn = |r: &FileReport| {
            if r.has_comments {
                let _ = writeln!(
                    err,
                    "warning: {}: comments are dropped (graph files keep no comments)",
                    r.path.display()
                );
            }
        };
        match format_file(path, reg, check_only, &mut warn) {
            Ok(r) if r.differs && check_only => {
                status = 1;
                let comments = if r.has_comments {
                    " (its comments would be dropped)"
                } else {
                    ""
                };
                let _ = writeln!(out, "{}: not in canonical form{comments}", path.display());
            }
            Ok(_) => {}
            Err(e) => {
                status = 1;
                let _ = writeln!(err, "error: {e}");
            }
        }
    }
    status
}

/// [`run`] with the node library of [`crate::data_dir`], on the process's stdout and stderr.
pub fn main(paths: &[PathBuf], check_only: bool) -> Result<u8, crate::nodes::NodeLoadError> {
    let reg = crate::load_registry()?;
    Ok(run(
        paths,
        check_only,
        &reg,
        &mut std::io::stdout().lock(),
        &mut std::io::stderr().lock(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comments_are_found_outside_strings_only() {
        assert!(has_comments("(a: 1) // note"));
        assert!(has_comments("(/* x */ a: 1)"));
        assert!(!has_comments(r#"(name: "a // b /* c")"#));
        assert!(!has_comments(r#"(name: "quote \" // still in")"#));
        assert!(!has_comments(r##"(name: r#"raw " // in"#)"##));
        assert!(has_comments(
            r##"(name: r#"raw"#, // out
        )"##
        ));
        assert!(!has_comments("(a: 1.0, b: [2, 3])"));
    }
}
