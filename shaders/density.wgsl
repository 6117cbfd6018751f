// Density stage: evaluates the graph's `density(p)` into a 3D texture, one texel per cell
// corner. World X and Z span [-1, 1]; Y roams: texel row `y` holds world slice `s` where
// s = first_slice + y' and y = s mod dims.y, so the volume wraps on Y and moving the view only
// regenerates the new slices. Also the exported "fill a 3D texture with the density" shader.
//
// Keep DensityConfig in sync with src/gpu/density.rs.

//#import graph

struct DensityConfig {
    // Texels along X, Y, Z.
    dims: vec3<u32>,
    // World slice index of the first slice this dispatch writes.
    first_slice: i32,
    // World-space size of one cell (the same along every axis).
    voxel_size: f32,
    // Number of slices this dispatch writes.
    slice_count: u32,
    _pad: vec2<u32>,
}

@group(0) @binding(0) var<uniform> cfg: DensityConfig;
@group(0) @binding(1) var density_out: texture_storage_3d<r32float, write>;

// World position of texel (x, slice, z).
fn texel_world(x: u32, slice: i32, z: u32) -> vec3<f32> {
    return vec3<f32>(
        -1.0 + f32(x) * cfg.voxel_size,
        f32(slice) * cfg.voxel_size,
        -1.0 + f32(z) * cfg.voxel_size,
    );
}

@compute @workgroup_size(4, 4, 4)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= cfg.dims.x || id.y >= cfg.slice_count || id.z >= cfg.dims.z {
        return;
    }
    let slice = cfg.first_slice + i32(id.y);
    let rows = i32(cfg.dims.y);
    let row = u32(((slice % rows) + rows) % rows);
    let d = density(texel_world(id.x, slice, id.z));
    textureStore(density_out, vec3<u32>(id.x, row, id.z), vec4<f32>(d, 0.0, 0.0, 0.0));
}
