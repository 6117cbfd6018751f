//! Marching cubes tables and the CPU reference mesher.
//!
//! The triangle table is generated, not typed in: for each of the 256 corner cases the
//! intersected cube edges are linked face by face (on a face with two inside corners diagonal
//! from each other, each inside corner is cut off on its own, a rule that depends only on the
//! face's four corners, so neighbouring cells always agree and the surface is closed), the links
//! are traced into loops, each loop is wound counter-clockwise seen from the air side, and
//! fanned into triangles. The GPU mesher and [`cpu_marching_cubes`] share these tables.
//!
//! Conventions (keep in sync with shaders/mesher.wgsl): corner `c` of a cell sits at offset
//! `(c & 1, (c >> 1) & 1, (c >> 2) & 1)`; a corner is inside (rock) when its density is > 0.

use super::Volume;
use std::sync::OnceLock;

/// The two corners each of the 12 cell edges joins: 4 along X, 4 along Y, 4 along Z.
pub const EDGE_CORNERS: [[u8; 2]; 12] = [
    [0, 1],
    [2, 3],
    [4, 5],
    [6, 7],
    [0, 2],
    [1, 3],
    [4, 6],
    [5, 7],
    [0, 4],
    [1, 5],
    [2, 6],
    [3, 7],
];

/// Entries per case in [`Tables::triangles`] (edge indices, three per triangle, -1 after the
/// last). Large enough for the worst case the generator produces (checked when generating).
pub const TRI_STRIDE: usize = 24;

/// The six faces of a cell as corner cycles.
const FACES: [[u8; 4]; 6] = [
    [0, 2, 6, 4],
    [1, 3, 7, 5],
    [0, 1, 5, 4],
    [2, 3, 7, 6],
    [0, 1, 3, 2],
    [4, 5, 7, 6],
];

/// The generated lookup tables.
#[derive(Debug, Clone)]
pub struct Tables {
    /// Number of vertices (3 per triangle) each case emits.
    pub vertex_count: [u32; 256],
    /// For each case, `TRI_STRIDE` edge indices (-1 padded).
    pub triangles: Vec<i32>,
}

fn corner_pos(c: u8) -> [f32; 3] {
    [(c & 1) as f32, ((c >> 1) & 1) as f32, ((c >> 2) & 1) as f32]
}

fn edge_of(a: u8, b: u8) -> usize {
    EDGE_CORNERS
        .iter()
        .position(|e| (e[0] == a && e[1] == b) || (e[0] == b && e[1] == a))
        .unwrap_or(usize::MAX)
}

fn generate() -> Tables {
    let mut vertex_count = [0u32; 256];
    let mut triangles = vec![-1i32; 256 * TRI_STRIDE];
    for case in 0..256usize {
        let inside = |c: u8| case & (1 << c) != 0;
        let mut links: [Vec<usize>; 12] = Default::default();
        for face in FACES {
            let edges: Vec<(usize, u8)> = (0..4)
                .map(|i| (edge_of(face[i], face[(i + 1) % 4]), face[i]))
                .collect();
            let cut: Vec<usize> = edges
                .iter()
                .filter(|(e, _)| {
                    let [a, b] = EDGE_CORNERS[*e];
                    inside(a) != inside(b)
                })
                .map(|(e, _)| *e)
                .collect();
            let mut link = |a: usize, b: usize| {
                links[a].push(b);
                links[b].push(a);
            };
            match cut.len() {
                2 => link(cut[0], cut[1]),
                4 => {
                    // Saddle face: cut off each inside corner with the two edges beside it.
                    for i in 0..4 {
                        if inside(face[i]) {
                            link(edges[(i + 3) % 4].0, edges[i].0);
                        }
                    }
                }
                _ => {}
            }
        }
        let mut seen = [false; 12];
        let mut out = Vec::new();
        for start in 0..12 {
            if seen[start] || links[start].is_empty() {
                continue;
            }
            let mut cycle = vec![start];
            seen[start] = true;
            let (mut prev, mut cur) = (start, links[start][0]);
            while cur != start {
                seen[cur] = true;
                cycle.push(cur);
                let next = if links[cur][0] == prev {
                    links[cur][1]
                } else {
                    links[cur][0]
                };
                prev = cur;
                cur = next;
            }
            // Wind the loop counter-clockwise seen from the air (Newell normal vs. in->out).
            let mid = |e: usize| {
                let [a, b] = EDGE_CORNERS[e];
                let (pa, pb) = (corner_pos(a), corner_pos(b));
                [0, 1, 2].map(|k| 0.5 * (pa[k] + pb[k]))
            };
            let mut n = [0.0f32; 3];
            let mut outward = [0.0f32; 3];
            for i in 0..cycle.len() {
                let (p, q) = (mid(cycle[i]), mid(cycle[(i + 1) % cycle.len()]));
                n[0] += (p[1] - q[1]) * (p[2] + q[2]);
                n[1] += (p[2] - q[2]) * (p[0] + q[0]);
                n[2] += (p[0] - q[0]) * (p[1] + q[1]);
                let [a, b] = EDGE_CORNERS[cycle[i]];
                let (inner, outer) = if inside(a) { (a, b) } else { (b, a) };
                let (pi, po) = (corner_pos(inner), corner_pos(outer));
                for k in 0..3 {
                    outward[k] += po[k] - pi[k];
                }
            }
            if n[0] * outward[0] + n[1] * outward[1] + n[2] * outward[2] < 0.0 {
                cycle.reverse();
            }
            for i in 1..cycle.len() - 1 {
                out.extend([cycle[0], cycle[i], cycle[i + 1]]);
            }
        }
        assert!(
            out.len() <= TRI_STRIDE,
            "case {case} needs {} entries",
            out.len()
        );
        vertex_count[case] = out.len() as u32;
        for (i, e) in out.into_iter().enumerate() {
            triangles[case * TRI_STRIDE + i] = e as i32;
        }
    }
    Tables {
        vertex_count,
        triangles,
    }
}

/// The tables, generated once.
pub fn tables() -> &'static Tables {
    static TABLES: OnceLock<Tables> = OnceLock::new();
    TABLES.get_or_init(generate)
}

/// The table as the GPU reads it: 256 vertex counts, then `256 * TRI_STRIDE` edge indices.
pub fn gpu_table() -> Vec<i32> {
    let t = tables();
    let mut v: Vec<i32> = t.vertex_count.iter().map(|c| *c as i32).collect();
    v.extend_from_slice(&t.triangles);
    v
}

/// One mesh vertex, unpacked: what [`cpu_marching_cubes`] makes and the GPU mesh reads back as
/// (the GPU stores [`PackedVertex`]).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    /// World position.
    pub position: [f32; 3],
    /// Ambient occlusion (1 open, 0 buried).
    pub occlusion: f32,
    /// Unit surface normal, pointing into the air.
    pub normal: [f32; 3],
    /// Padding to 32 bytes.
    pub pad: f32,
}

/// One mesh vertex as the GPU stores it (16 bytes; shaders/shared/vertex.wgsl `PackedVertex`):
/// the exact position, and one word of octahedral normal (12 bits per coordinate) and 8-bit
/// occlusion (the lighting volume's own precision). [`PackedVertex::unpack`] gives the
/// [`Vertex`] the exports and tests read.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct PackedVertex {
    /// World position.
    pub position: [f32; 3],
    /// Bits 0-11 and 12-23: the octahedral normal; bits 24-31: occlusion * 255.
    pub normal_occlusion: u32,
}

/// Most value of a 12-bit octahedral coordinate.
const OCT_MAX: f32 = 4095.0;

impl PackedVertex {
    /// Packs a vertex as the mesher does (`pack_normal` and `occlusion_byte` in
    /// shaders/shared/vertex.wgsl).
    pub fn pack(v: &Vertex) -> Self {
        let [x, y, z] = v.normal;
        let l1 = (x.abs() + y.abs() + z.abs()).max(1e-20);
        let (mut u, mut w) = (x / l1, y / l1);
        if z < 0.0 {
            let sign = |c: f32| if c >= 0.0 { 1.0 } else { -1.0 };
            (u, w) = ((1.0 - w.abs()) * sign(u), (1.0 - u.abs()) * sign(w));
        }
        let q = |c: f32| (((c * 0.5 + 0.5) * OCT_MAX).round() as u32).min(4095);
        let o = (v.occlusion.clamp(0.0, 1.0) * 255.0).round() as u32;
        PackedVertex {
            position: v.position,
            normal_occlusion: q(u) | (q(w) << 12) | (o << 24),
        }
    }

    /// The unit normal and occlusion unpacked, as the rock renderer reads them.
    pub fn unpack(&self) -> Vertex {
        let p = self.normal_occlusion;
        let e = |bits: u32| (bits & 4095) as f32 / OCT_MAX * 2.0 - 1.0;
        let (u, w) = (e(p), e(p >> 12));
        let z = 1.0 - u.abs() - w.abs();
        let t = (-z).max(0.0);
        let sign = |c: f32| if c >= 0.0 { 1.0 } else { -1.0 };
        let n = [u - sign(u) * t, w - sign(w) * t, z];
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(1e-20);
        Vertex {
            position: self.position,
            occlusion: (p >> 24) as f32 / 255.0,
            normal: n.map(|c| c / len),
            pad: 0.0,
        }
    }
}

/// The CPU reference: every triangle of the isosurface density = 0, three vertices each, with
/// normals from the interpolated density gradient and occlusion 1. Same table and the same
/// edge interpolation as the GPU mesher.
pub fn cpu_marching_cubes(vol: &Volume) -> Vec<Vertex> {
    let t = tables();
    let [nx, ny, nz] = vol.dims.map(i64::from);
    let mut out = Vec::new();
    for z in 0..nz - 1 {
        for y in 0..ny - 1 {
            for x in 0..nx - 1 {
                let corner = |c: u8| {
                    (
                        x + i64::from(c & 1),
                        y + i64::from((c >> 1) & 1),
                        z + i64::from((c >> 2) & 1),
                    )
                };
                let mut case = 0usize;
                let mut f = [0.0f32; 8];
                for c in 0..8u8 {
                    let (cx, cy, cz) = corner(c);
                    f[c as usize] = vol.at(cx, cy, cz);
                    if f[c as usize] > 0.0 {
                        case |= 1 << c;
                    }
                }
                let n = t.vertex_count[case] as usize;
                for k in 0..n {
                    let e = t.triangles[case * TRI_STRIDE + k] as usize;
                    let [a, b] = EDGE_CORNERS[e];
                    let (fa, fb) = (f[a as usize], f[b as usize]);
                    let s = (fa / (fa - fb)).clamp(0.0, 1.0);
                    let (ca, cb) = (corner(a), corner(b));
                    let pa = [ca.0, ca.1, ca.2].map(|v| v as f32);
                    let pb = [cb.0, cb.1, cb.2].map(|v| v as f32);
                    let ga = vol.gradient(ca.0, ca.1, ca.2);
                    let gb = vol.gradient(cb.0, cb.1, cb.2);
                    let mut position = [0.0; 3];
                    let mut normal = [0.0; 3];
                    for i in 0..3 {
                        position[i] =
                            vol.origin[i] + (pa[i] + s * (pb[i] - pa[i])) * vol.voxel_size;
                        normal[i] = -(ga[i] + s * (gb[i] - ga[i]));
                    }
                    let len =
                        (normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2])
                            .sqrt()
                            .max(1e-20);
                    out.push(Vertex {
                        position,
                        occlusion: 1.0,
                        normal: normal.map(|v| v / len),
                        pad: 0.0,
                    });
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    #[test]
    fn packed_vertices_keep_position_exact_and_normal_within_a_thousandth() {
        // Normals spread over the whole sphere (a Fibonacci spiral).
        for i in 0..2000 {
            let z = 1.0 - 2.0 * (i as f32 + 0.5) / 2000.0;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let a = i as f32 * 2.399_963;
            let n = [r * a.cos(), r * a.sin(), z];
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(1e-6);
            let v = Vertex {
                position: [i as f32 * 0.37, -1.25, 1e-3],
                occlusion: (i % 256) as f32 / 255.0,
                normal: n.map(|c| c / len),
                pad: 0.0,
            };
            let u = PackedVertex::pack(&v).unpack();
            assert_eq!(u.position, v.position);
            assert_eq!(u.occlusion, v.occlusion);
            let dot: f32 = (0..3).map(|k| u.normal[k] * v.normal[k]).sum();
            assert!(dot > 0.9995, "{v:?} -> {u:?}");
        }
    }

    #[test]
    fn tables_are_sane() {
        let t = tables();
        assert_eq!(t.vertex_count[0], 0);
        assert_eq!(t.vertex_count[255], 0);
        assert_eq!(t.vertex_count[1], 3, "one corner: one triangle");
        assert_eq!(t.vertex_count[0b0000_0011], 6, "an edge: a quad");
        for case in 0..256 {
            assert_eq!(t.vertex_count[case] % 3, 0);
            for k in 0..t.vertex_count[case] as usize {
                let e = t.triangles[case * TRI_STRIDE + k];
                let [a, b] = EDGE_CORNERS[e as usize];
                assert_ne!(
                    case & (1 << a) != 0,
                    case & (1 << b) != 0,
                    "case {case} edge {e} not cut"
                );
            }
        }
    }

    fn sphere(n: u32, r: f32) -> Volume {
        let h = 2.0 / (n - 1) as f32;
        let mut data = Vec::new();
        for z in 0..n {
            for y in 0..n {
                for x in 0..n {
                    let p = [x, y, z].map(|v| -1.0 + v as f32 * h);
                    data.push(r - (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt());
                }
            }
        }
        Volume {
            dims: [n; 3],
            origin: [-1.0; 3],
            voxel_size: h,
            data,
        }
    }

    #[test]
    fn sphere_mesh_is_closed_and_outward() {
        let verts = cpu_marching_cubes(&sphere(24, 0.7));
        assert!(verts.len() > 300);
        let key = |v: &Vertex| v.position.map(|c| (c * 1e4).round() as i64);
        let mut edges: BTreeMap<([i64; 3], [i64; 3]), i32> = BTreeMap::new();
        for tri in verts.chunks(3) {
            let k: Vec<[i64; 3]> = tri.iter().map(key).collect();
            // Degenerate triangles (two vertices on one corner) carry no edges worth counting.
            if k[0] == k[1] || k[1] == k[2] || k[0] == k[2] {
                continue;
            }
            for i in 0..3 {
                let (a, b) = (k[i], k[(i + 1) % 3]);
                *edges
                    .entry(if a < b { (a, b) } else { (b, a) })
                    .or_default() += 1;
            }
            // Winding: the geometric normal agrees with the outward (gradient) normal.
            let p: Vec<[f32; 3]> = tri.iter().map(|v| v.position).collect();
            let u = [0, 1, 2].map(|i| p[1][i] - p[0][i]);
            let w = [0, 1, 2].map(|i| p[2][i] - p[0][i]);
            let n = [
                u[1] * w[2] - u[2] * w[1],
                u[2] * w[0] - u[0] * w[2],
                u[0] * w[1] - u[1] * w[0],
            ];
            let c = [0, 1, 2].map(|i| (p[0][i] + p[1][i] + p[2][i]) / 3.0);
            assert!(
                n[0] * c[0] + n[1] * c[1] + n[2] * c[2] > 0.0,
                "inward triangle"
            );
        }
        let open = edges.values().filter(|c| **c != 2).count();
        assert_eq!(open, 0, "{open} edges not shared by exactly two triangles");
    }
}
