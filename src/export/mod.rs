//! Files made from a graph: its shaders for other engines ([`export_shaders`], a folder written
//! all or nothing), meshes (glTF binary, OBJ, PLY), density volumes (NumPy `.npy`, VTK `.vti`)
//! and PNG pictures. Every file is encoded in memory first and written atomically, so a failure
//! leaves nothing behind. No GPU here: the `bake` module runs the GPU and hands the results over.

mod folder;

pub use folder::{export_shaders, write_folder};

use crate::volume::{mc::Vertex, Volume};
use std::collections::HashMap;
use std::fmt::Write as _;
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

/// An indexed mesh: triangle-soup vertices welded where they are bit-for-bit equal (the mesher
/// computes a shared edge's vertex identically from both cells).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct IndexedMesh {
    /// Unique vertices.
    pub vertices: Vec<Vertex>,
    /// Three indices per triangle.
    pub indices: Vec<u32>,
}

impl IndexedMesh {
    /// Welds a triangle soup.
    pub fn weld(soup: &[Vertex]) -> Self {
        let mut map: HashMap<[u32; 3], u32> = HashMap::with_capacity(soup.len() / 4);
        let mut mesh = IndexedMesh::default();
        for v in soup {
            let key = v.position.map(f32::to_bits);
            let i = *map.entry(key).or_insert_with(|| {
                mesh.vertices.push(*v);
                (mesh.vertices.len() - 1) as u32
            });
            mesh.indices.push(i);
        }
        mesh
    }

    /// Number of triangles.
    pub fn triangles(&self) -> usize {
        self.indices.len() / 3
    }
}

/// Writes a mesh in the format its extension names; `generator` goes into the file's header.
pub fn write_mesh(path: &Path, mesh: &IndexedMesh, generator: &str) -> Result<(), ExportError> {
    // The header is one comment line whatever the graph's name or path holds.
    let generator = &crate::compile::comment_text(generator);
    let bytes = match MeshFormat::from_path(path)? {
        MeshFormat::Glb => glb(mesh, generator)?,
        MeshFormat::Obj => obj(mesh, generator).into_bytes(),
        MeshFormat::Ply => ply(mesh, generator),
    };
    write(path, &bytes)
}

fn obj(mesh: &IndexedMesh, generator: &str) -> String {
    let mut s = String::with_capacity(mesh.vertices.len() * 80);
    let _ = writeln!(s, "# {generator}");
    let _ = writeln!(s, "# vertex colour = ambient occlusion");
    for v in &mesh.vertices {
        let [x, y, z] = v.position;
        let o = v.occlusion;
        let _ = writeln!(s, "v {x} {y} {z} {o} {o} {o}");
    }
    for v in &mesh.vertices {
        let [x, y, z] = v.normal;
        let _ = writeln!(s, "vn {x} {y} {z}");
    }
    for t in mesh.indices.chunks(3) {
        let (a, b, c) = (t[0] + 1, t[1] + 1, t[2] + 1);
        let _ = writeln!(s, "f {a}//{a} {b}//{b} {c}//{c}");
    }
    s
}

fn ply(mesh: &IndexedMesh, generator: &str) -> Vec<u8> {
    let mut out = format!(
        "ply\nformat binary_little_endian 1.0\ncomment {generator}\nelement vertex {}\n\
         property float x\nproperty float y\nproperty float z\n\
         property float nx\nproperty float ny\nproperty float nz\nproperty float occlusion\n\
         property uchar red\nproperty uchar green\nproperty uchar blue\n\
         element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        mesh.vertices.len(),
        mesh.triangles()
    )
    .into_bytes();
    for v in &mesh.vertices {
        for f in v.position.iter().chain(&v.normal).chain([&v.occlusion]) {
            out.extend_from_slice(&f.to_le_bytes());
        }
        let g = (v.occlusion.clamp(0.0, 1.0) * 255.0).round() as u8;
        out.extend_from_slice(&[g, g, g]);
    }
    for t in mesh.indices.chunks(3) {
        out.push(3);
        for i in t {
            out.extend_from_slice(&(*i as i32).to_le_bytes());
        }
    }
    out
}

fn glb(mesh: &IndexedMesh, generator: &str) -> Result<Vec<u8>, ExportError> {
    let n = mesh.vertices.len();
    let mut bin: Vec<u8> = Vec::with_capacity(n * 40 + mesh.indices.len() * 4);
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for v in &mesh.vertices {
        for k in 0..3 {
            lo[k] = lo[k].min(v.position[k]);
            hi[k] = hi[k].max(v.position[k]);
        }
        for f in v.position {
            bin.extend_from_slice(&f.to_le_bytes());
        }
    }
    let normals_at = bin.len();
    for v in &mesh.vertices {
        for f in v.normal {
            bin.extend_from_slice(&f.to_le_bytes());
        }
    }
    let colors_at = bin.len();
    for v in &mesh.vertices {
        let o = v.occlusion.clamp(0.0, 1.0);
        for f in [o, o, o] {
            bin.extend_from_slice(&f.to_le_bytes());
        }
    }
    let occ_at = bin.len();
    for v in &mesh.vertices {
        bin.extend_from_slice(&v.occlusion.clamp(0.0, 1.0).to_le_bytes());
    }
    let indices_at = bin.len();
    for i in &mesh.indices {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    let view = |offset: usize, len: usize, target: u32| serde_json::json!({"buffer": 0, "byteOffset": offset, "byteLength": len, "target": target});
    let (vb, ib) = (34962, 34963);
    let (bounds_lo, bounds_hi) = if n == 0 {
        ([0.0; 3], [0.0; 3])
    } else {
        (lo, hi)
    };
    let json = serde_json::json!({
        "asset": {"version": "2.0", "generator": generator},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": "rock"}],
        "meshes": [{"name": "rock", "primitives": [{
            "attributes": {"POSITION": 0, "NORMAL": 1, "COLOR_0": 2, "_OCCLUSION": 3},
            "indices": 4, "mode": 4
        }]}],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [
            view(0, normals_at, vb),
            view(normals_at, colors_at - normals_at, vb),
            view(colors_at, occ_at - colors_at, vb),
            view(occ_at, indices_at - occ_at, vb),
            view(indices_at, bin.len() - indices_at, ib),
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3", "min": bounds_lo, "max": bounds_hi},
            {"bufferView": 1, "componentType": 5126, "count": n, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": n, "type": "VEC3"},
            {"bufferView": 3, "componentType": 5126, "count": n, "type": "SCALAR"},
            {"bufferView": 4, "componentType": 5125, "count": mesh.indices.len(), "type": "SCALAR"},
        ],
    });
    let mut json = serde_json::to_vec(&json).map_err(|e| ExportError::Encode(e.to_string()))?;
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let total = u32::try_from(total)
        .map_err(|_| ExportError::Encode("mesh too large for a .glb (4 GiB)".into()))?;
    let mut out = Vec::with_capacity(total as usize);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total.to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    Ok(out)
}

/// Writes a volume in the format its extension names.
pub fn write_volume(path: &Path, vol: &Volume, generator: &str) -> Result<(), ExportError> {
    let generator = &crate::compile::comment_text(generator);
    let bytes = match VolumeFormat::from_path(path)? {
        VolumeFormat::Npy => npy(vol),
        VolumeFormat::Vti => vti(vol, generator).into_bytes(),
    };
    write(path, &bytes)
}

/// NumPy format 1.0: `float32`, Fortran order, shape `(x, y, z)`, so `np.load(f)[x, y, z]`.
fn npy(vol: &Volume) -> Vec<u8> {
    let [x, y, z] = vol.dims;
    let mut header =
        format!("{{'descr': '<f4', 'fortran_order': True, 'shape': ({x}, {y}, {z}), }}");
    // Magic (6) + version (2) + length (2) + header + newline, padded to 64 bytes.
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + vol.data.len() * 4);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(bytemuck::cast_slice(&vol.data));
    out
}

/// VTK XML ImageData with the density as base64 binary point data.
fn vti(vol: &Volume, generator: &str) -> String {
    use base64::Engine as _;
    let [x, y, z] = vol.dims;
    let [ox, oy, oz] = vol.origin;
    let s = vol.voxel_size;
    let mut raw = Vec::with_capacity(8 + vol.data.len() * 4);
    raw.extend_from_slice(&((vol.data.len() * 4) as u64).to_le_bytes());
    raw.extend_from_slice(bytemuck::cast_slice(&vol.data));
    let data = base64::engine::general_purpose::STANDARD.encode(raw);
    let extent = format!("0 {} 0 {} 0 {}", x - 1, y - 1, z - 1);
    format!(
        "<?xml version=\"1.0\"?>\n<!-- {generator} -->\n\
         <VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n\
         <ImageData WholeExtent=\"{extent}\" Origin=\"{ox} {oy} {oz}\" Spacing=\"{s} {s} {s}\">\n\
         <Piece Extent=\"{extent}\">\n<PointData Scalars=\"density\">\n\
         <DataArray type=\"Float32\" Name=\"density\" format=\"binary\">{data}</DataArray>\n\
         </PointData>\n</Piece>\n</ImageData>\n</VTKFile>\n"
    )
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
    fn npy_header_is_aligned() {
        let v = Volume {
            dims: [2, 3, 4],
            origin: [0.0; 3],
            voxel_size: 1.0,
            data: vec![0.0; 24],
        };
        let b = npy(&v);
        let hlen = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        assert_eq!(b.len(), 10 + hlen + 96);
        assert!(String::from_utf8_lossy(&b[10..10 + hlen]).contains("'shape': (2, 3, 4)"));
    }

    #[test]
    fn weld_shares_identical_vertices() {
        let v = |x: f32| Vertex {
            position: [x, 0.0, 0.0],
            occlusion: 1.0,
            normal: [0.0, 1.0, 0.0],
            pad: 0.0,
        };
        let m = IndexedMesh::weld(&[v(0.0), v(1.0), v(2.0), v(2.0), v(1.0), v(3.0)]);
        assert_eq!(m.vertices.len(), 4);
        assert_eq!(m.indices, vec![0, 1, 2, 2, 1, 3]);
    }

    #[test]
    fn unknown_extensions_are_refused() {
        assert!(MeshFormat::from_path(Path::new("a.stl")).is_err());
        assert!(VolumeFormat::from_path(Path::new("a")).is_err());
        assert!(check_png(Path::new("a.jpg")).is_err());
    }
}
