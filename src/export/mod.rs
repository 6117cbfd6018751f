//! Files made from a graph: its shaders for other engines ([`export_shaders`], a folder written
//! all or nothing), meshes (glTF binary, OBJ, PLY), density volumes (NumPy `.npy`, VTK `.vti`)
//! and PNG pictures. Every file is written atomically (to a temporary renamed into place when
//! whole), so a failure leaves nothing behind; meshes and volumes stream into their files, so a
//! bake larger than memory passes through in pieces ([`MeshStream`], [`VolumeFile`]). No GPU here: the `bake` module runs the GPU and hands the results over.

mod folder;
mod mesh;
mod volume;

pub use folder::{export_shaders, write_folder};
pub use mesh::{write_mesh, IndexedMesh, MeshSource, MeshStream, SpilledMesh};
pub use volume::{write_volume, VolumeFile};

use std::path::Path;

/// A file could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The extension names no format this command writes.
    #[error("{path}: unknown extension; use one of {expected}")]
    Extension {
        /// The path given.
        path: String,
        /// The extensions accepted.
        expected: &'static str,
    },
    /// Writing failed.
    // The cause is part of the message, not a chained source, so it is printed once.
    #[error("cannot write {path}: {cause}")]
    Io {
        /// The path.
        path: String,
        /// The cause.
        cause: std::io::Error,
    },
    /// Encoding failed.
    #[error("{0}")]
    Encode(String),
    /// A folder has the name a file is to be written under.
    #[error("cannot write {path}: a folder of that name is in the way")]
    Occupied {
        /// The file's path.
        path: String,
    },
    /// The graph did not compile.
    #[error(transparent)]
    Compile(#[from] crate::compile::CompileError),
    /// A shader target could not be generated.
    #[error(transparent)]
    Shader(#[from] crate::compile::export::ExportError),
}

/// Mesh file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    /// glTF 2.0 binary.
    Glb,
    /// Wavefront OBJ (vertex colours carry the occlusion).
    Obj,
    /// Stanford PLY, binary little-endian.
    Ply,
}

/// Volume file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VolumeFormat {
    /// NumPy array, `float32`, shape `(x, y, z)`.
    Npy,
    /// VTK XML image data (ParaView).
    Vti,
}

fn extension(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default()
}

impl MeshFormat {
    /// The format a path's extension names.
    pub fn from_path(path: &Path) -> Result<Self, ExportError> {
        match extension(path).as_str() {
            "glb" => Ok(MeshFormat::Glb),
            "obj" => Ok(MeshFormat::Obj),
            "ply" => Ok(MeshFormat::Ply),
            _ => Err(ExportError::Extension {
                path: path.display().to_string(),
                expected: ".glb, .obj, .ply",
            }),
        }
    }
}

impl VolumeFormat {
    /// The format a path's extension names.
    pub fn from_path(path: &Path) -> Result<Self, ExportError> {
        match extension(path).as_str() {
            "npy" => Ok(VolumeFormat::Npy),
            "vti" => Ok(VolumeFormat::Vti),
            _ => Err(ExportError::Extension {
                path: path.display().to_string(),
                expected: ".npy, .vti",
            }),
        }
    }
}

/// Checks that a path ends in `.png`.
pub fn check_png(path: &Path) -> Result<(), ExportError> {
    if extension(path) == "png" {
        Ok(())
    } else {
        Err(ExportError::Extension {
            path: path.display().to_string(),
            expected: ".png",
        })
    }
}

pub(super) fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> ExportError + '_ {
    move |cause| ExportError::Io {
        path: path.display().to_string(),
        cause,
    }
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), ExportError> {
    crate::files::write_atomic(path, bytes).map_err(io_error(path))
}

/// Encodes and writes a PNG.
pub fn write_png(path: &Path, img: &image::RgbaImage) -> Result<(), ExportError> {
    check_png(path)?;
    let mut bytes = Vec::new();
    image::DynamicImage::ImageRgba8(img.clone())
        .write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .map_err(|e| ExportError::Encode(e.to_string()))?;
    write(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_write_error_says_its_cause_once() {
        let path = std::env::temp_dir().join("cascades-no-such-folder/x.obj");
        let err = write(&path, b"x").unwrap_err();
        // What `{:#}` prints: the message and each source in turn.
        let mut text = err.to_string();
        let mut source = std::error::Error::source(&err);
        while let Some(s) = source {
            text += &format!(": {s}");
            source = s.source();
        }
        assert_eq!(text.matches("os error").count(), 1, "{text}");
        assert!(text.contains("x.obj"), "{text}");
    }

    #[test]
    fn unknown_extensions_are_refused() {
        assert!(MeshFormat::from_path(Path::new("a.stl")).is_err());
        assert!(VolumeFormat::from_path(Path::new("a")).is_err());
        assert!(check_png(Path::new("a.jpg")).is_err());
    }
}
