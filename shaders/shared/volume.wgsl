// The volume stages' shared configuration and the roaming-Y addressing: the volume holds world
// slices [window_first, window_first + dims.y); world slice s lives in texel row s mod dims.y.
// Keep VolumeConfig in sync with src/gpu/stages.rs (VolumeConfig).

struct VolumeConfig {
    // Texels along X, Y, Z (texels sit at cell corners).
    dims: vec3<u32>,
    // Lowest world slice the volume holds.
    window_first: i32,
    // World size of one cell, the same along every axis.
    voxel_size: f32,
    // First world slice (density, lighting) or first world cell row (mesher) of this dispatch.
    first: i32,
    // Number of slices or cell rows of this dispatch.
    count: u32,
    // Mesher: the chunk slot written.
    slot: u32,
    // Lighting: occlusion ray length in texels.
    ray_length: f32,
    // Lighting: samples per ray.
    samples: u32,
    // Lighting: number of rays.
    rays: u32,
    // Mesher: vertex capacity of one chunk slot.
    vertex_capacity: u32,
}

fn wrap_row(slice: i32, rows: u32) -> u32 {
    let r = i32(rows);
    return u32(((slice % r) + r) % r);
}

// World position of texel column x, world slice `slice`, column z.
fn texel_world(x: f32, slice: f32, z: f32, voxel_size: f32) -> vec3<f32> {
    return vec3<f32>(-1.0 + x * voxel_size, slice * voxel_size, -1.0 + z * voxel_size);
}
