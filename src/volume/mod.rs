//! CPU-side volume data: a density volume read back from the GPU as an array, its trilinear
//! lookup, ray picking against it, and the marching-cubes tables with the CPU reference mesher.
//! Nothing here touches the GPU; `gpu`, `export` and the editor all build on it.

pub mod mc;
mod pick;

pub use pick::{inside_rock, pick, sample_density, waterfall_source};

/// A density volume on the CPU: `x` fastest, then `y`, then `z`; texels at cell corners.
#[derive(Debug, Clone)]
pub struct Volume {
    /// Samples along X, Y, Z.
    pub dims: [u32; 3],
    /// World position of texel (0, 0, 0).
    pub origin: [f32; 3],
    /// World size of one cell.
    pub voxel_size: f32,
    /// The samples.
    pub data: Vec<f32>,
}

impl Volume {
    /// The sample at integer texel coordinates (clamped to the volume).
    pub fn at(&self, x: i64, y: i64, z: i64) -> f32 {
        let [nx, ny, nz] = self.dims.map(i64::from);
        let (x, y, z) = (x.clamp(0, nx - 1), y.clamp(0, ny - 1), z.clamp(0, nz - 1));
        self.data[((z * ny + y) * nx + x) as usize]
    }

    /// Whether world point `p` lies inside the volume's box.
    pub fn contains(&self, p: glam::Vec3) -> bool {
        let q = (p - glam::Vec3::from(self.origin)) / self.voxel_size;
        let top = glam::Vec3::from(self.dims.map(|d| d as f32 - 1.0));
        !q.is_nan() && q.cmpge(glam::Vec3::ZERO).all() && q.cmple(top).all()
    }

    /// Trilinear density at world point `p`, cells clamped to the volume: the CPU twin of the
    /// shaders' manual trilinear lookups (water, swarm).
    pub fn trilinear(&self, p: glam::Vec3) -> f32 {
        let t = (p - glam::Vec3::from(self.origin)) / self.voxel_size;
        let top = glam::Vec3::from(self.dims.map(|d| d as f32 - 2.0));
        let c = t.floor().clamp(glam::Vec3::ZERO, top);
        let f = (t - c).clamp(glam::Vec3::ZERO, glam::Vec3::ONE);
        let (x, y, z) = (c.x as i64, c.y as i64, c.z as i64);
        let at = |dx: i64, dy: i64, dz: i64| self.at(x + dx, y + dy, z + dz);
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        let x00 = lerp(at(0, 0, 0), at(1, 0, 0), f.x);
        let x10 = lerp(at(0, 1, 0), at(1, 1, 0), f.x);
        let x01 = lerp(at(0, 0, 1), at(1, 0, 1), f.x);
        let x11 = lerp(at(0, 1, 1), at(1, 1, 1), f.x);
        lerp(lerp(x00, x10, f.y), lerp(x01, x11, f.y), f.z)
    }

    /// The gradient at a texel by central differences (one-sided at the borders).
    pub fn gradient(&self, x: i64, y: i64, z: i64) -> [f32; 3] {
        [
            self.at(x + 1, y, z) - self.at(x - 1, y, z),
            self.at(x, y + 1, z) - self.at(x, y - 1, z),
            self.at(x, y, z + 1) - self.at(x, y, z - 1),
        ]
    }
}
