//! The WGSL sources under `shaders/` and the one import resolver that runtime, tests and export
//! share. A line `//#import NAME` (NAME is a path under `shaders/` without `.wgsl`, e.g.
//! `shared/noise`, or `graph` for the generated code) is replaced by that file, each file at most
//! once per module, imports of imports first.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

macro_rules! embedded {
    ($($name:literal),* $(,)?) => {
        &[$(($name, include_str!(concat!("../../shaders/", $name, ".wgsl")))),*]
    };
}

/// Every shader file shipped with the program (used when no `shaders/` folder is on disk).
const EMBEDDED: &[(&str, &str)] = embedded![
    "shared/types",
    "shared/hash",
    "shared/math",
    "shared/noise",
    "shared/triplanar",
    "shared/rock",
    "shared/rock_sampled",
    "shared/volume",
    "shared/density_out",
    "shared/density_out_buffer",
    "shared/occlusion_out",
    "shared/occlusion_out_buffer",
    "shared/lighting_out",
    "shared/lighting_out_buffer",
    "shared/density_sample",
    "shared/density_sample_loads",
    "shared/frame",
    "shared/water",
    "shared/wetness",
    "shared/swarm",
    "density",
    "occlusion",
    "lighting",
    "mesher",
    "rock",
    "rock_textures",
    "sky",
    "water_sim",
    "wetness",
    "water_render",
    "water_droplets",
    "swarm_sim",
    "swarm_lod",
    "swarm_render",
    "export/material",
];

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
    /// The files compiled into the program.
    pub fn embedded() -> Self {
        ShaderLibrary {
            files: EMBEDDED
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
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
        let root = self
            .lookup(name, extra)
            .ok_or_else(|| ShaderError::UnknownImport {
                file: "(root)".into(),
                line: 0,
                name: name.into(),
            })?;
        let mut out = String::new();
        let mut done = BTreeSet::new();
        done.insert(name.to_owned());
        self.expand(name, root, extra, &mut done, &mut out)?;
        Ok(out)
    }

    /// Resolves the imports inside a piece of text (not itself a file of the library).
    pub fn resolve_text(
        &self,
        label: &str,
        text: &str,
        done: &mut BTreeSet<String>,
    ) -> Result<String, ShaderError> {
        let mut out = String::new();
        self.expand(label, text, &[], done, &mut out)?;
        Ok(out)
    }

    fn lookup<'a>(&'a self, name: &str, extra: &'a [(&str, &str)]) -> Option<&'a str> {
        extra
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| *t)
            .or_else(|| self.get(name))
    }

    fn expand(
        &self,
        file: &str,
        text: &str,
        extra: &[(&str, &str)],
        done: &mut BTreeSet<String>,
        out: &mut String,
    ) -> Result<(), ShaderError> {
        for (i, line) in text.lines().enumerate() {
            if let Some(name) = line.trim().strip_prefix("//#import ") {
                let name = name.trim();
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
                self.expand(name, body, extra, done, out)?;
                out.push('\n');
            } else {
                out.push_str(line);
                out.push('\n');
            }
        }
        Ok(())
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
        assert_eq!(disk_names, emb_names, "add new shader files to EMBEDDED");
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
}
