//! The WGSL sources under `shaders/` and the one import resolver that runtime, tests and export
//! share. A line `//#import NAME` (NAME is a path under `shaders/` without `.wgsl`, e.g.
//! `shared/noise`, or `graph` for the generated code) is replaced by that file, each file at most
//! once per module, imports of imports first; a file importing itself through others is an
//! error naming the chain. The resolver keeps a [`SourceMap`] from lines of its output back to
//! `shaders/<file>.wgsl:<line>`, so that naga's messages name the file that is wrong
//! ([`ShaderLibrary::check_stage`]). The shipped files are built into the program
//! ([`crate::shipped_shaders`]).

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::path::Path;

/// The name under which the generated graph code is imported.
pub const GRAPH_IMPORT: &str = "graph";

/// A set of WGSL files by name.
#[derive(Debug, Clone)]
pub struct ShaderLibrary {
    files: BTreeMap<String, String>,
}

impl Default for ShaderLibrary {
    fn default() -> Self {
        ShaderLibrary::embedded()
    }
}

/// A shader file that could not be read or resolved.
#[derive(Debug, thiserror::Error)]
pub enum ShaderError {
    /// An import names a file that does not exist.
    #[error("{file}: line {line}: unknown import '{name}'")]
    UnknownImport {
        /// The importing file.
        file: String,
        /// 1-based line.
        line: usize,
        /// The missing name.
        name: String,
    },
    /// A file imports itself through the files of `chain` (`a -> b -> a`).
    #[error("import cycle: {}", .chain.join(" -> "))]
    ImportCycle {
        /// The names, from the first file of the cycle back to it.
        chain: Vec<String>,
    },
    /// The resolved stage failed naga's parser or validator.
    #[error("{}{message}", .location.as_ref().map(|l| format!("{l}: ")).unwrap_or_default())]
    Invalid {
        /// Where the first labelled span lies in the original files, when known.
        location: Option<SourceLocation>,
        /// naga's message, with the offending line.
        message: String,
    },
    /// Reading from disk failed.
    #[error("{path}: {cause}")]
    Io {
        /// The path.
        path: String,
        /// The cause (part of the message, not a separate source, so it is said once).
        cause: std::io::Error,
    },
}

impl ShaderLibrary {
    /// The files built into the program (every `*.wgsl` of the shipped `shaders/`).
    pub fn embedded() -> Self {
        fn walk(dir: &include_dir::Dir<'_>, files: &mut BTreeMap<String, String>) {
            for file in dir.files() {
                let path = file.path();
                if path.extension().is_some_and(|e| e == "wgsl") {
                    if let Some(text) = file.contents_utf8() {
                        let name = path.with_extension("").to_string_lossy().replace('\\', "/");
                        files.insert(name, text.to_owned());
                    }
                }
            }
            for sub in dir.dirs() {
                walk(sub, files);
            }
        }
        let mut files = BTreeMap::new();
        walk(crate::shipped_shaders(), &mut files);
        ShaderLibrary { files }
    }

    /// A library of the given `(name, text)` files (names as in `//#import`, e.g.
    /// `shared/noise`).
    pub fn from_files<'a>(files: impl IntoIterator<Item = (&'a str, &'a str)>) -> Self {
        ShaderLibrary {
            files: files
                .into_iter()
                .map(|(k, v)| (k.to_owned(), v.to_owned()))
                .collect(),
        }
    }

    /// Every `*.wgsl` under `dir` (recursively), named by relative path without extension.
    pub fn load_dir(dir: &Path) -> Result<Self, ShaderError> {
        let mut files = BTreeMap::new();
        let mut stack = vec![dir.to_owned()];
        let io = |p: &Path| {
            let path = p.display().to_string();
            move |cause| ShaderError::Io { path, cause }
        };
        while let Some(d) = stack.pop() {
            for entry in std::fs::read_dir(&d).map_err(io(&d))? {
                let path = entry.map_err(io(&d))?.path();
                if path.is_dir() {
                    stack.push(path);
                } else if path.extension().is_some_and(|e| e == "wgsl") {
                    let rel = path.strip_prefix(dir).unwrap_or(&path).with_extension("");
                    let name = rel.to_string_lossy().replace('\\', "/");
                    let text = std::fs::read_to_string(&path).map_err(io(&path))?;
                    files.insert(name, text);
                }
            }
        }
        Ok(ShaderLibrary { files })
    }

    /// The text of a file.
    pub fn get(&self, name: &str) -> Option<&str> {
        self.files.get(name).map(String::as_str)
    }

    /// All file names.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.files.keys().map(String::as_str)
    }

    /// Resolves the imports of `name` into one module text. `extra` supplies further files (the
    /// generated `graph`).
    pub fn resolve(&self, name: &str, extra: &[(&str, &str)]) -> Result<String, ShaderError> {
        self.resolve_mapped(name, extra).map(|r| r.text)
    }

    /// [`ShaderLibrary::resolve`], with the map from output lines back to the files.
    pub fn resolve_mapped(
        &self,
        name: &str,
        extra: &[(&str, &str)],
    ) -> Result<Resolved, ShaderError> {
        let root = self
            .lookup(name, extra)
            .ok_or_else(|| ShaderError::UnknownImport {
                file: "(root)".into(),
                line: 0,
                name: name.into(),
            })?;
        let mut out = Resolved::default();
        let mut done = BTreeSet::new();
        done.insert(name.to_owned());
        let mut stack = vec![name.to_owned()];
        self.expand(name, root, extra, &mut done, &mut stack, &mut out)?;
        Ok(out)
    }

    /// Resolves the imports inside a piece of text (not itself a file of the library).
    pub fn resolve_text(
        &self,
        label: &str,
        text: &str,
        done: &mut BTreeSet<String>,
    ) -> Result<String, ShaderError> {
        self.resolve_text_mapped(label, text, done).map(|r| r.text)
    }

    /// [`ShaderLibrary::resolve_text`], with the map from output lines back to the files.
    pub fn resolve_text_mapped(
        &self,
        label: &str,
        text: &str,
        done: &mut BTreeSet<String>,
    ) -> Result<Resolved, ShaderError> {
        let mut out = Resolved::default();
        let mut stack = vec![label.to_owned()];
        self.expand(label, text, &[], done, &mut stack, &mut out)?;
        Ok(out)
    }

    /// Resolves the stage `name` and validates it with naga; an error names the original file
    /// and line (`shaders/shared/noise.wgsl:12: ...`).
    pub fn check_stage(
        &self,
        name: &str,
        extra: &[(&str, &str)],
    ) -> Result<(naga::Module, naga::valid::ModuleInfo), ShaderError> {
        let resolved = self.resolve_mapped(name, extra)?;
        super::naga_check(&resolved.text).map_err(|(offset, message)| ShaderError::Invalid {
            location: offset.and_then(|o| resolved.locate_offset(o)),
            message,
        })
    }

    fn lookup<'a>(&'a self, name: &str, extra: &'a [(&str, &str)]) -> Option<&'a str> {
        extra
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| *t)
            .or_else(|| self.get(name))
    }

    /// Where `name`'s text comes from, as messages say it.
    fn display_name(&self, name: &str, extra: &[(&str, &str)]) -> String {
        if extra.iter().any(|(n, _)| *n == name) || !self.files.contains_key(name) {
            name.to_owned()
        } else {
            format!("shaders/{name}.wgsl")
        }
    }

    fn expand(
        &self,
        file: &str,
        text: &str,
        extra: &[(&str, &str)],
        done: &mut BTreeSet<String>,
        stack: &mut Vec<String>,
        out: &mut Resolved,
    ) -> Result<(), ShaderError> {
        let shown = self.display_name(file, extra);
        for (i, line) in text.lines().enumerate() {
            if let Some(name) = line.trim().strip_prefix("//#import ") {
                let name = name.trim();
                if let Some(at) = stack.iter().position(|s| s == name) {
                    let mut chain = stack[at..].to_vec();
                    chain.push(name.to_owned());
                    return Err(ShaderError::ImportCycle { chain });
                }
                if !done.insert(name.to_owned()) {
                    continue;
                }
                let body = self
                    .lookup(name, extra)
                    .ok_or_else(|| ShaderError::UnknownImport {
                        file: file.into(),
                        line: i + 1,
                        name: name.into(),
                    })?;
                stack.push(name.to_owned());
                self.expand(name, body, extra, done, stack, out)?;
                stack.pop();
                out.push_line("", &shown, i + 1);
            } else {
                out.push_line(line, &shown, i + 1);
            }
        }
        Ok(())
    }
}

/// A place in an original shader file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SourceLocation {
    /// `shaders/<name>.wgsl` for a library file, else the name it was given under (`graph`).
    pub file: String,
    /// 1-based line.
    pub line: usize,
}

impl fmt::Display for SourceLocation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.file, self.line)
    }
}

/// Runs of output lines that come from consecutive lines of one file.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Run {
    /// 0-based first output line.
    out_line: usize,
    /// Number of lines.
    len: usize,
    /// Index into [`SourceMap::files`].
    file: usize,
    /// 1-based line of the file the run starts at.
    line: usize,
}

/// Output line ranges of a resolved module -> `file:line` of the text they were copied from.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SourceMap {
    files: Vec<String>,
    runs: Vec<Run>,
}

impl SourceMap {
    /// Where 1-based output line `line` came from.
    pub fn locate_line(&self, line: usize) -> Option<SourceLocation> {
        let at = line.checked_sub(1)?;
        let i = self
            .runs
            .partition_point(|r| r.out_line <= at)
            .checked_sub(1)?;
        let run = &self.runs[i];
        (at < run.out_line + run.len).then(|| SourceLocation {
            file: self.files[run.file].clone(),
            line: run.line + (at - run.out_line),
        })
    }

    fn push(&mut self, out_line: usize, file: &str, line: usize) {
        if let Some(last) = self.runs.last_mut() {
            let same_file = self.files[last.file] == file;
            if same_file && last.out_line + last.len == out_line && last.line + last.len == line {
                last.len += 1;
                return;
            }
        }
        let file = match self.files.iter().position(|f| f == file) {
            Some(i) => i,
            None => {
                self.files.push(file.to_owned());
                self.files.len() - 1
            }
        };
        self.runs.push(Run {
            out_line,
            len: 1,
            file,
            line,
        });
    }
}

/// A resolved module: its text and where each line came from.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Resolved {
    /// The module text, imports expanded.
    pub text: String,
    /// Output lines -> original files.
    pub map: SourceMap,
    lines: usize,
}

impl Resolved {
    /// Where the byte `offset` of [`Resolved::text`] came from.
    pub fn locate_offset(&self, offset: usize) -> Option<SourceLocation> {
        let before = self.text.get(..offset)?;
        self.map.locate_line(before.matches('\n').count() + 1)
    }

    fn push_line(&mut self, line: &str, file: &str, file_line: usize) {
        self.text.push_str(line);
        self.text.push('\n');
        self.map.push(self.lines, file, file_line);
        self.lines += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_matches_disk() {
        let disk = ShaderLibrary::load_dir(&Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders"))
            .unwrap();
        let emb = ShaderLibrary::embedded();
        let disk_names: Vec<&str> = disk.names().collect();
        let emb_names: Vec<&str> = emb.names().collect();
        assert_eq!(
            disk_names, emb_names,
            "the built-in copy is stale: a file was added or removed (touch src/lib.rs)"
        );
        for n in emb_names {
            assert_eq!(disk.get(n), emb.get(n), "{n}");
        }
    }

    #[test]
    fn imports_resolve_once_and_report_unknown() {
        let lib = ShaderLibrary::embedded();
        let text = lib.resolve("shared/noise", &[]).unwrap();
        assert_eq!(text.matches("fn pcg3d").count(), 1);
        let mut done = BTreeSet::new();
        let err = lib
            .resolve_text("x", "a\n//#import shared/nope\n", &mut done)
            .unwrap_err();
        assert_eq!(err.to_string(), "x: line 2: unknown import 'shared/nope'");
    }

    /// A stage importing a helper that imports a broken one.
    fn two_levels() -> ShaderLibrary {
        ShaderLibrary::from_files([
            (
                "stage",
                "// a stage\n//#import shared/outer\n@compute @workgroup_size(1)\nfn main() {\n    let v = outer(1.0);\n}\n",
            ),
            (
                "shared/outer",
                "// outer helper\n//#import shared/inner\nfn outer(x: f32) -> f32 {\n    return inner(x);\n}\n",
            ),
            (
                "shared/inner",
                "// inner helper\n\nfn inner(x: f32) -> f32 {\n    return x + not_defined;\n}\n",
            ),
        ])
    }

    #[test]
    fn a_broken_helper_two_imports_deep_is_named_by_file_and_line() {
        let lib = two_levels();
        let err = lib.check_stage("stage", &[]).unwrap_err();
        let msg = err.to_string();
        assert!(msg.starts_with("shaders/shared/inner.wgsl:4: "), "{msg}");
        let resolved = lib.resolve_mapped("stage", &[]).unwrap();
        let main = resolved
            .text
            .lines()
            .position(|l| l.starts_with("fn main"))
            .unwrap();
        assert_eq!(
            resolved.map.locate_line(main + 1).unwrap().to_string(),
            "shaders/stage.wgsl:4"
        );
        assert_eq!(resolved.text, lib.resolve("stage", &[]).unwrap());
    }

    #[test]
    fn an_import_cycle_is_an_error_naming_the_chain() {
        let lib = ShaderLibrary::from_files([
            ("shared/a", "//#import shared/b\nfn a() {}\n"),
            ("shared/b", "//#import shared/a\nfn b() {}\n"),
        ]);
        let err = lib.resolve("shared/a", &[]).unwrap_err();
        assert_eq!(
            err.to_string(),
            "import cycle: shared/a -> shared/b -> shared/a"
        );
        let err = lib.resolve_text("x", "//#import shared/b\n", &mut BTreeSet::new());
        assert!(
            matches!(err, Err(ShaderError::ImportCycle { .. })),
            "{err:?}"
        );
    }

    #[test]
    fn every_shipped_stage_resolves_with_a_map_covering_each_line() {
        let lib = ShaderLibrary::embedded();
        for name in lib.names().filter(|n| !n.starts_with("shared/")) {
            let r = lib.resolve_mapped(name, &[(GRAPH_IMPORT, "")]).unwrap();
            let n = r.text.lines().count();
            assert!(r.map.locate_line(n).is_some(), "{name}");
            assert!(r.map.locate_line(n + 1).is_none(), "{name}");
        }
    }
}
