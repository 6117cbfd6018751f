//! Mesh files: glTF binary, OBJ and PLY, each encoded straight into its file from a
//! [`MeshSource`], so a mesh held in memory ([`IndexedMesh`]) and one spilled to scratch files
//! as a bake streams it ([`MeshStream`]) take the same encoder. Vertices are welded where their
//! positions are bit-for-bit equal: the mesher computes a shared edge's vertex identically from
//! both cells, in one chunk or across two.

use super::{io_error, ExportError, MeshFormat};
use crate::files::{AtomicFile, TempFile};
use crate::volume::mc::Vertex;
use std::collections::HashMap;
use std::io::{BufReader, BufWriter, Read, Seek, Write};
use std::path::Path;

/// A welded mesh an encoder can read, as many times as it needs (a glTF file lists positions,
/// normals and colours apart, so it reads the vertices once for each).
pub trait MeshSource {
    /// Unique vertices.
    fn vertex_count(&self) -> u64;
    /// Indices, three per triangle.
    fn index_count(&self) -> u64;
    /// The smallest and largest position on each axis (zeros for an empty mesh).
    fn bounds(&self) -> ([f32; 3], [f32; 3]);
    /// Calls `f` with every vertex in index order.
    fn each_vertex(&self, f: &mut dyn FnMut(&Vertex) -> std::io::Result<()>)
        -> std::io::Result<()>;
    /// Calls `f` with every triangle's three indices in turn.
    fn each_triangle(
        &self,
        f: &mut dyn FnMut([u32; 3]) -> std::io::Result<()>,
    ) -> std::io::Result<()>;
    /// Triangles.
    fn triangles(&self) -> u64 {
        self.index_count() / 3
    }
}

/// An indexed mesh held in memory: triangle-soup vertices welded where they are bit-for-bit
/// equal.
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
            let i = *map.entry(v.position.map(f32::to_bits)).or_insert_with(|| {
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

impl MeshSource for IndexedMesh {
    fn vertex_count(&self) -> u64 {
        self.vertices.len() as u64
    }
    fn index_count(&self) -> u64 {
        self.indices.len() as u64
    }
    fn bounds(&self) -> ([f32; 3], [f32; 3]) {
        let mut b = Bounds::default();
        self.vertices.iter().for_each(|v| b.add(v));
        b.get()
    }
    fn each_vertex(
        &self,
        f: &mut dyn FnMut(&Vertex) -> std::io::Result<()>,
    ) -> std::io::Result<()> {
        self.vertices.iter().try_for_each(f)
    }
    fn each_triangle(
        &self,
        f: &mut dyn FnMut([u32; 3]) -> std::io::Result<()>,
    ) -> std::io::Result<()> {
        self.indices
            .chunks_exact(3)
            .try_for_each(|t| f([t[0], t[1], t[2]]))
    }
}

/// The running bounds of positions.
#[derive(Debug, Clone, Copy)]
struct Bounds {
    lo: [f32; 3],
    hi: [f32; 3],
}

impl Default for Bounds {
    fn default() -> Self {
        Bounds {
            lo: [f32::INFINITY; 3],
            hi: [f32::NEG_INFINITY; 3],
        }
    }
}

impl Bounds {
    fn add(&mut self, v: &Vertex) {
        for k in 0..3 {
            self.lo[k] = self.lo[k].min(v.position[k]);
            self.hi[k] = self.hi[k].max(v.position[k]);
        }
    }

    fn get(&self) -> ([f32; 3], [f32; 3]) {
        if self.lo[0] > self.hi[0] {
            ([0.0; 3], [0.0; 3])
        } else {
            (self.lo, self.hi)
        }
    }
}

/// A mesh welded and spilled to scratch files beside its output as it arrives, chunk by chunk
/// from the bottom up, so a bake's host memory stays bounded by one chunk's vertices plus the
/// seam it shares with the next. Vertices are welded as [`IndexedMesh::weld`] welds them: a
/// vertex is shared with every earlier one of the same position, which for a mesh cut into
/// chunks along Y means one on the seam below; so after each chunk only the vertices at or
/// above the seam it hands over are remembered. The scratch files go when it is dropped.
#[derive(Debug)]
pub struct MeshStream {
    vertices: BufWriter<TempFile>,
    indices: BufWriter<TempFile>,
    vertex_count: u64,
    index_count: u64,
    bounds: Bounds,
    /// Vertices that a later chunk may share, by position bits.
    seam: HashMap<[u32; 3], u32>,
    /// Where the scratch files are, for messages.
    target: String,
}

impl MeshStream {
    /// Scratch files beside `target`, the file the mesh will be written to.
    pub fn beside(target: &Path) -> Result<Self, ExportError> {
        let scratch = || TempFile::beside(target).map_err(io_error(target));
        Ok(MeshStream {
            vertices: BufWriter::with_capacity(1 << 20, scratch()?),
            indices: BufWriter::with_capacity(1 << 20, scratch()?),
            vertex_count: 0,
            index_count: 0,
            bounds: Bounds::default(),
            seam: HashMap::new(),
            target: target.display().to_string(),
        })
    }

    /// Adds one chunk's triangle soup, then forgets every vertex below `seam_y`: no later
    /// chunk reaches under it (the next chunk's lowest cell corners lie on it).
    pub fn push_chunk(&mut self, soup: &[Vertex], seam_y: f32) -> Result<(), ExportError> {
        let fail = |cause| ExportError::Io {
            path: format!("scratch files beside {}", self.target),
            cause,
        };
        let index_limit = u64::from(u32::MAX);
        let mut map = std::mem::take(&mut self.seam);
        for v in soup {
            let key = v.position.map(f32::to_bits);
            let i = match map.get(&key) {
                Some(i) => *i,
                None => {
                    if self.vertex_count >= index_limit {
                        return Err(ExportError::Encode(format!(
                            "the mesh has more than {index_limit} vertices, more than 32-bit indices can name"
                        )));
                    }
                    let i = self.vertex_count as u32;
                    self.vertices
                        .write_all(bytemuck::bytes_of(v))
                        .map_err(fail)?;
                    self.bounds.add(v);
                    self.vertex_count += 1;
                    map.insert(key, i);
                    i
                }
            };
            self.indices.write_all(&i.to_le_bytes()).map_err(fail)?;
            self.index_count += 1;
        }
        map.retain(|key, _| f32::from_bits(key[1]) >= seam_y);
        self.seam = map;
        Ok(())
    }

    /// The mesh as it stands, readable by an encoder (flushes the scratch files).
    pub fn finish(self) -> Result<SpilledMesh, ExportError> {
        let target = self.target.clone();
        let fail = |e: std::io::IntoInnerError<BufWriter<TempFile>>| ExportError::Io {
            path: format!("scratch files beside {target}"),
            cause: e.into_error(),
        };
        Ok(SpilledMesh {
            vertices: self.vertices.into_inner().map_err(fail)?,
            indices: self.indices.into_inner().map_err(fail)?,
            vertex_count: self.vertex_count,
            index_count: self.index_count,
            bounds: self.bounds.get(),
        })
    }
}

/// A welded mesh in scratch files ([`MeshStream::finish`]); removed when dropped.
#[derive(Debug)]
pub struct SpilledMesh {
    vertices: TempFile,
    indices: TempFile,
    vertex_count: u64,
    index_count: u64,
    bounds: ([f32; 3], [f32; 3]),
}

/// Reads `file` from its start in records of `N` bytes.
fn each_record<const N: usize>(
    file: &TempFile,
    f: &mut dyn FnMut(&[u8; N]) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let mut file = file.file();
    file.rewind()?;
    let mut r = BufReader::with_capacity(1 << 20, file);
    let mut rec = [0u8; N];
    loop {
        match r.read_exact(&mut rec) {
            Ok(()) => f(&rec)?,
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(()),
            Err(e) => return Err(e),
        }
    }
}

impl MeshSource for SpilledMesh {
    fn vertex_count(&self) -> u64 {
        self.vertex_count
    }
    fn index_count(&self) -> u64 {
        self.index_count
    }
    fn bounds(&self) -> ([f32; 3], [f32; 3]) {
        self.bounds
    }
    fn each_vertex(
        &self,
        f: &mut dyn FnMut(&Vertex) -> std::io::Result<()>,
    ) -> std::io::Result<()> {
        each_record::<32>(&self.vertices, &mut |rec| {
            f(&bytemuck::pod_read_unaligned::<Vertex>(rec))
        })
    }
    fn each_triangle(
        &self,
        f: &mut dyn FnMut([u32; 3]) -> std::io::Result<()>,
    ) -> std::io::Result<()> {
        each_record::<12>(&self.indices, &mut |rec| {
            let i = |k: usize| u32::from_le_bytes([rec[k], rec[k + 1], rec[k + 2], rec[k + 3]]);
            f([i(0), i(4), i(8)])
        })
    }
}

/// Writes a mesh in the format its extension names, atomically; `generator` goes into the
/// file's header.
pub fn write_mesh(path: &Path, mesh: &dyn MeshSource, generator: &str) -> Result<(), ExportError> {
    let format = MeshFormat::from_path(path)?;
    // The header is one comment line whatever the graph's name or path holds.
    let generator = &crate::compile::comment_text(generator);
    let file = AtomicFile::create(path).map_err(io_error(path))?;
    let mut w = BufWriter::with_capacity(1 << 20, file.file());
    match format {
        MeshFormat::Glb => glb(&mut w, mesh, generator),
        MeshFormat::Obj => obj(&mut w, mesh, generator).map_err(io_error(path)),
        MeshFormat::Ply => ply(&mut w, mesh, generator).map_err(io_error(path)),
    }?;
    w.flush().map_err(io_error(path))?;
    drop(w);
    file.commit().map_err(io_error(path))
}

fn obj(w: &mut dyn Write, mesh: &dyn MeshSource, generator: &str) -> std::io::Result<()> {
    writeln!(w, "# {generator}")?;
    writeln!(w, "# vertex colour = ambient occlusion")?;
    mesh.each_vertex(&mut |v| {
        let [x, y, z] = v.position;
        let o = v.occlusion;
        writeln!(w, "v {x} {y} {z} {o} {o} {o}")
    })?;
    mesh.each_vertex(&mut |v| {
        let [x, y, z] = v.normal;
        writeln!(w, "vn {x} {y} {z}")
    })?;
    mesh.each_triangle(&mut |t| {
        let [a, b, c] = t.map(|i| u64::from(i) + 1);
        writeln!(w, "f {a}//{a} {b}//{b} {c}//{c}")
    })
}

fn ply(w: &mut dyn Write, mesh: &dyn MeshSource, generator: &str) -> std::io::Result<()> {
    write!(
        w,
        "ply\nformat binary_little_endian 1.0\ncomment {generator}\nelement vertex {}\n\
         property float x\nproperty float y\nproperty float z\n\
         property float nx\nproperty float ny\nproperty float nz\nproperty float occlusion\n\
         property uchar red\nproperty uchar green\nproperty uchar blue\n\
         element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        mesh.vertex_count(),
        mesh.triangles()
    )?;
    mesh.each_vertex(&mut |v| {
        for f in v.position.iter().chain(&v.normal).chain([&v.occlusion]) {
            w.write_all(&f.to_le_bytes())?;
        }
        let g = (v.occlusion.clamp(0.0, 1.0) * 255.0).round() as u8;
        w.write_all(&[g, g, g])
    })?;
    mesh.each_triangle(&mut |t| {
        let mut rec = [3u8; 13];
        for (k, i) in t.iter().enumerate() {
            rec[1 + 4 * k..5 + 4 * k].copy_from_slice(&(*i as i32).to_le_bytes());
        }
        w.write_all(&rec)
    })
}

fn glb(w: &mut dyn Write, mesh: &dyn MeshSource, generator: &str) -> Result<(), ExportError> {
    let n = mesh.vertex_count();
    let (positions, normals, colors, occ) = (n * 12, n * 12, n * 12, n * 4);
    let indices = mesh.index_count() * 4;
    let (normals_at, colors_at) = (positions, positions + normals);
    let (occ_at, indices_at) = (colors_at + colors, colors_at + colors + occ);
    let bin_len = indices_at + indices;
    let view = |offset: u64, len: u64, target: u32| serde_json::json!({"buffer": 0, "byteOffset": offset, "byteLength": len, "target": target});
    let (vb, ib) = (34962, 34963);
    let (lo, hi) = mesh.bounds();
    let json = serde_json::json!({
        "asset": {"version": "2.0", "generator": generator},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": "rock"}],
        "meshes": [{"name": "rock", "primitives": [{
            "attributes": {"POSITION": 0, "NORMAL": 1, "COLOR_0": 2, "_OCCLUSION": 3},
            "indices": 4, "mode": 4
        }]}],
        "buffers": [{"byteLength": bin_len}],
        "bufferViews": [
            view(0, positions, vb),
            view(normals_at, normals, vb),
            view(colors_at, colors, vb),
            view(occ_at, occ, vb),
            view(indices_at, indices, ib),
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3", "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5126, "count": n, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": n, "type": "VEC3"},
            {"bufferView": 3, "componentType": 5126, "count": n, "type": "SCALAR"},
            {"bufferView": 4, "componentType": 5125, "count": mesh.index_count(), "type": "SCALAR"},
        ],
    });
    let mut json = serde_json::to_vec(&json).map_err(|e| ExportError::Encode(e.to_string()))?;
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    // Every section is a multiple of 4 bytes already: the binary chunk needs no padding.
    let total = 12 + 8 + json.len() as u64 + 8 + bin_len;
    let total = u32::try_from(total).map_err(|_| {
        ExportError::Encode(format!(
            "the mesh takes {} MiB, more than a .glb holds (4 GiB): write a .ply instead",
            total >> 20
        ))
    })?;
    let io = |e: std::io::Error| ExportError::Encode(format!("writing the .glb: {e}"));
    let mut head = Vec::with_capacity(28 + json.len());
    head.extend_from_slice(b"glTF");
    head.extend_from_slice(&2u32.to_le_bytes());
    head.extend_from_slice(&total.to_le_bytes());
    head.extend_from_slice(&(json.len() as u32).to_le_bytes());
    head.extend_from_slice(b"JSON");
    head.extend_from_slice(&json);
    head.extend_from_slice(&(bin_len as u32).to_le_bytes());
    head.extend_from_slice(b"BIN\0");
    w.write_all(&head).map_err(io)?;
    let floats =
        |w: &mut dyn Write, fs: &[f32]| fs.iter().try_for_each(|f| w.write_all(&f.to_le_bytes()));
    mesh.each_vertex(&mut |v| floats(w, &v.position))
        .map_err(io)?;
    mesh.each_vertex(&mut |v| floats(w, &v.normal))
        .map_err(io)?;
    mesh.each_vertex(&mut |v| {
        let o = v.occlusion.clamp(0.0, 1.0);
        floats(w, &[o, o, o])
    })
    .map_err(io)?;
    mesh.each_vertex(&mut |v| floats(w, &[v.occlusion.clamp(0.0, 1.0)]))
        .map_err(io)?;
    mesh.each_triangle(&mut |t| t.iter().try_for_each(|i| w.write_all(&i.to_le_bytes())))
        .map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f32, y: f32) -> Vertex {
        Vertex {
            position: [x, y, 0.0],
            occlusion: 1.0,
            normal: [0.0, 1.0, 0.0],
            pad: 0.0,
        }
    }

    #[test]
    fn weld_shares_identical_vertices() {
        let m = IndexedMesh::weld(&[
            v(0.0, 0.0),
            v(1.0, 0.0),
            v(2.0, 0.0),
            v(2.0, 0.0),
            v(1.0, 0.0),
            v(3.0, 0.0),
        ]);
        assert_eq!(m.vertices.len(), 4);
        assert_eq!(m.indices, vec![0, 1, 2, 2, 1, 3]);
    }

    /// Every file of a mesh streamed chunk by chunk is byte for byte the file of the same
    /// soup welded in memory, and the scratch files are gone afterwards.
    #[test]
    fn a_streamed_mesh_writes_the_files_of_the_welded_soup() {
        let dir = std::env::temp_dir().join(format!("cascades-stream-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        // Two chunks meeting on y = 1: the second shares (0, 1) and (1, 1) with the first.
        let lower = [
            v(0.0, 0.0),
            v(1.0, 1.0),
            v(0.0, 1.0),
            v(0.0, 0.0),
            v(2.0, 0.5),
            v(1.0, 1.0),
        ];
        let upper = [
            v(0.0, 1.0),
            v(1.0, 1.0),
            v(1.0, 2.0),
            v(1.0, 2.0),
            v(1.0, 1.0),
            v(3.0, 1.5),
        ];
        let soup: Vec<Vertex> = lower.iter().chain(&upper).copied().collect();
        let whole = IndexedMesh::weld(&soup);
        for ext in ["glb", "obj", "ply"] {
            let a = dir.join(format!("a.{ext}"));
            let b = dir.join(format!("b.{ext}"));
            write_mesh(&a, &whole, "test").unwrap();
            let mut s = MeshStream::beside(&b).unwrap();
            s.push_chunk(&lower, 1.0).unwrap();
            s.push_chunk(&upper, 2.0).unwrap();
            let spilled = s.finish().unwrap();
            assert_eq!(spilled.vertex_count(), whole.vertex_count());
            write_mesh(&b, &spilled, "test").unwrap();
            drop(spilled);
            assert_eq!(
                std::fs::read(&a).unwrap(),
                std::fs::read(&b).unwrap(),
                "{ext}"
            );
        }
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(crate::files::TEMP_MARKER))
            .collect();
        assert!(left.is_empty(), "{left:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
