// The wetness volume as the rock renderer reads it: half the density resolution, wrapped on Y
// like the density volume (world half-slice s in row s mod dims.y), values in [0, 1] stored in a
// storage buffer, trilinear by hand. Keep WetVolume in sync with src/gpu/stages.rs.

//#import shared/volume

struct WetVolume {
    dims: vec3<u32>,
    // World size of one wetness cell (twice the density cell).
    cell: f32,
}

@group(2) @binding(0) var<uniform> wet_volume: WetVolume;
@group(2) @binding(1) var<storage, read> wet_data: array<f32>;

fn wet_texel(x: i32, s: i32, z: i32) -> f32 {
    let d = wet_volume.dims;
    let cx = u32(clamp(x, 0, i32(d.x) - 1));
    let cz = u32(clamp(z, 0, i32(d.z) - 1));
    return wet_data[(cz * d.y + wrap_row(s, d.y)) * d.x + cx];
}

// Wetness in [0, 1] at world position p.
fn wetness_at(p: vec3<f32>) -> f32 {
    let q = vec3<f32>((p.x + 1.0) / wet_volume.cell, p.y / wet_volume.cell, (p.z + 1.0) / wet_volume.cell);
    let c = floor(q);
    let f = q - c;
    let i = vec3<i32>(c);
    let x00 = mix(wet_texel(i.x, i.y, i.z), wet_texel(i.x + 1, i.y, i.z), f.x);
    let x10 = mix(wet_texel(i.x, i.y + 1, i.z), wet_texel(i.x + 1, i.y + 1, i.z), f.x);
    let x01 = mix(wet_texel(i.x, i.y, i.z + 1), wet_texel(i.x + 1, i.y, i.z + 1), f.x);
    let x11 = mix(wet_texel(i.x, i.y + 1, i.z + 1), wet_texel(i.x + 1, i.y + 1, i.z + 1), f.x);
    return saturate(mix(mix(x00, x10, f.y), mix(x01, x11, f.y), f.z));
}
