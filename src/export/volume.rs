//! Volume files: NumPy `.npy` and VTK `.vti`, written slab by slab ([`VolumeFile`]) so a bake
//! larger than memory streams to disk; a volume held in memory is one slab
//! ([`write_volume`]). Both formats store X fastest, then Y, then Z, so a slab of Y slices is
//! one run of bytes per Z plane, written where it belongs.

use super::{io_error, ExportError, VolumeFormat};
use crate::files::{AtomicFile, TempFile};
use crate::volume::Volume;
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::path::Path;

/// A volume file being written slab by slab; it replaces its path only when
/// [`VolumeFile::finish`] is called with every slice written (dropped before, it leaves
/// nothing behind).
#[derive(Debug)]
pub struct VolumeFile {
    path: std::path::PathBuf,
    format: VolumeFormat,
    dims: [u32; 3],
    origin: [f32; 3],
    voxel_size: f32,
    generator: String,
    /// The output (an .npy takes the samples in place after its header).
    out: AtomicFile,
    /// Where the samples go: the output itself for .npy, a scratch file for .vti (which
    /// base64-encodes them at the end).
    scratch: Option<TempFile>,
    /// Byte offset of the first sample in the file that takes the samples.
    data_at: u64,
    /// Slices written, in order from the bottom.
    written: u32,
}

impl VolumeFile {
    /// Starts the file at `path` for a volume of `dims` samples whose first sample lies at
    /// `origin`, `voxel_size` apart; `generator` goes into the file's header.
    pub fn create(
        path: &Path,
        dims: [u32; 3],
        origin: [f32; 3],
        voxel_size: f32,
        generator: &str,
    ) -> Result<Self, ExportError> {
        let format = VolumeFormat::from_path(path)?;
        let out = AtomicFile::create(path).map_err(io_error(path))?;
        let samples: u64 = dims.iter().map(|d| u64::from(*d)).product();
        let (scratch, data_at) = match format {
            VolumeFormat::Npy => {
                let head = npy_header(dims);
                out.file().write_all(&head).map_err(io_error(path))?;
                (None, head.len() as u64)
            }
            VolumeFormat::Vti => (Some(TempFile::beside(path).map_err(io_error(path))?), 0),
        };
        let samples_file = scratch.as_ref().map_or(out.file(), TempFile::file);
        samples_file
            .set_len(data_at + samples * 4)
            .map_err(io_error(path))?;
        Ok(VolumeFile {
            path: path.to_owned(),
            format,
            dims,
            origin,
            voxel_size,
            generator: crate::compile::comment_text(generator),
            out,
            scratch,
            data_at,
            written: 0,
        })
    }

    /// Writes the next slab: `slab` holds slices `y0..y0 + slab.dims[1]` of the volume
    /// (its X and Z match), from `from` on (the slices below were written with the slab
    /// before). Slabs come in order from the bottom.
    pub fn write_slices(&mut self, y0: u32, from: u32, slab: &Volume) -> Result<(), ExportError> {
        let [dx, dy, dz] = self.dims.map(u64::from);
        let [sx, sy, sz] = slab.dims;
        if [u64::from(sx), u64::from(sz)] != [dx, dz]
            || y0 + from != self.written
            || u64::from(y0 + sy) > dy
        {
            return Err(ExportError::Encode(format!(
                "slab {sx}x{sy}x{sz} at slice {y0} does not continue a {dx}x{dy}x{dz} volume written up to slice {}",
                self.written
            )));
        }
        let file = self
            .scratch
            .as_ref()
            .map_or(self.out.file(), TempFile::file);
        let mut file = file;
        let rows = (sy - from) as usize;
        let run = sx as usize * rows;
        for z in 0..sz as usize {
            let src = (z * sy as usize + from as usize) * sx as usize;
            let at = self.data_at + 4 * (dx * (u64::from(y0 + from) + dy * z as u64));
            file.seek(SeekFrom::Start(at))
                .map_err(io_error(&self.path))?;
            file.write_all(bytemuck::cast_slice(&slab.data[src..src + run]))
                .map_err(io_error(&self.path))?;
        }
        self.written = y0 + sy;
        Ok(())
    }

    /// Completes the file (a .vti encodes its samples now) and puts it in place.
    pub fn finish(self) -> Result<(), ExportError> {
        if self.written != self.dims[1] {
            return Err(ExportError::Encode(format!(
                "{} of {} slices written",
                self.written, self.dims[1]
            )));
        }
        let path = self.path.clone();
        if let (VolumeFormat::Vti, Some(scratch)) = (self.format, &self.scratch) {
            self.encode_vti(scratch).map_err(io_error(&path))?;
        }
        self.out.commit().map_err(io_error(&path))
    }

    /// VTK XML ImageData with the density as base64 binary point data, the samples read
    /// back from the scratch file.
    fn encode_vti(&self, scratch: &TempFile) -> std::io::Result<()> {
        let [x, y, z] = self.dims;
        let [ox, oy, oz] = self.origin;
        let s = self.voxel_size;
        let extent = format!("0 {} 0 {} 0 {}", x - 1, y - 1, z - 1);
        let mut w = BufWriter::with_capacity(1 << 20, self.out.file());
        write!(
            w,
            "<?xml version=\"1.0\"?>\n<!-- {} -->\n\
             <VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n\
             <ImageData WholeExtent=\"{extent}\" Origin=\"{ox} {oy} {oz}\" Spacing=\"{s} {s} {s}\">\n\
             <Piece Extent=\"{extent}\">\n<PointData Scalars=\"density\">\n\
             <DataArray type=\"Float32\" Name=\"density\" format=\"binary\">",
            self.generator
        )?;
        {
            let mut enc = base64::write::EncoderWriter::new(
                &mut w,
                &base64::engine::general_purpose::STANDARD,
            );
            let len = scratch.file().metadata()?.len();
            enc.write_all(&len.to_le_bytes())?;
            let mut src = scratch.file();
            src.rewind()?;
            std::io::copy(&mut src.take(len), &mut enc)?;
            enc.finish()?;
        }
        w.write_all(b"</DataArray>\n</PointData>\n</Piece>\n</ImageData>\n</VTKFile>\n")?;
        w.flush()
    }
}

/// NumPy format 1.0: `float32`, Fortran order, shape `(x, y, z)`, so `np.load(f)[x, y, z]`.
fn npy_header([x, y, z]: [u32; 3]) -> Vec<u8> {
    let mut header =
        format!("{{'descr': '<f4', 'fortran_order': True, 'shape': ({x}, {y}, {z}), }}");
    // Magic (6) + version (2) + length (2) + header + newline, padded to 64 bytes.
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out
}

/// Writes a volume in the format its extension names, atomically.
pub fn write_volume(path: &Path, vol: &Volume, generator: &str) -> Result<(), ExportError> {
    let mut file = VolumeFile::create(path, vol.dims, vol.origin, vol.voxel_size, generator)?;
    file.write_slices(0, 0, vol)?;
    file.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn volume(dims: [u32; 3], first: u32) -> Volume {
        let [x, y, z] = dims;
        let data = (0..z)
            .flat_map(|k| {
                (0..y).flat_map(move |j| {
                    (0..x).map(move |i| (i + 10 * (j + first) + 1000 * k) as f32)
                })
            })
            .collect();
        Volume {
            dims,
            origin: [0.0, first as f32, 0.0],
            voxel_size: 1.0,
            data,
        }
    }

    #[test]
    fn npy_header_is_aligned() {
        let b = npy_header([2, 3, 4]);
        let hlen = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        assert_eq!(b.len(), 10 + hlen);
        assert!(String::from_utf8_lossy(&b[10..]).contains("'shape': (2, 3, 4)"));
    }

    /// A volume written in overlapping slabs is byte for byte the volume written whole, in
    /// both formats, and an unfinished one leaves nothing.
    #[test]
    fn slabs_write_the_file_of_the_whole_volume() {
        let dir = std::env::temp_dir().join(format!("cascades-slabs-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let whole = volume([3, 7, 2], 0);
        for ext in ["npy", "vti"] {
            let a = dir.join(format!("a.{ext}"));
            let b = dir.join(format!("b.{ext}"));
            write_volume(&a, &whole, "g").unwrap();
            let mut f = VolumeFile::create(&b, whole.dims, whole.origin, 1.0, "g").unwrap();
            f.write_slices(0, 0, &volume([3, 3, 2], 0)).unwrap();
            // The last slab overlaps the one before by one slice, which it skips.
            f.write_slices(2, 1, &volume([3, 3, 2], 2)).unwrap();
            assert!(
                f.write_slices(6, 0, &volume([3, 3, 2], 6)).is_err(),
                "past the end"
            );
            f.write_slices(5, 0, &volume([3, 2, 2], 5)).unwrap();
            f.finish().unwrap();
            assert_eq!(
                std::fs::read(&a).unwrap(),
                std::fs::read(&b).unwrap(),
                "{ext}"
            );
            let c = dir.join(format!("c.{ext}"));
            let mut f = VolumeFile::create(&c, whole.dims, whole.origin, 1.0, "g").unwrap();
            f.write_slices(0, 0, &volume([3, 3, 2], 0)).unwrap();
            assert!(f.finish().is_err(), "3 of 7 slices");
            assert!(!c.exists());
        }
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names.len(), 4, "{names:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
