// shared/occlusion_out for adapters that bind only the first slice of a 3D storage texture
// (wgpu's GL backend): the lattice goes to a storage buffer laid out as the texture with
// padded rows (`staging_index` in shared/volume), copied into the texture after the pass.

@group(0) @binding(4) var<storage, read_write> occlusion_out: array<f32>;

fn store_occlusion(at: vec3<u32>, dims: vec3<u32>, occlusion: f32) {
    occlusion_out[staging_index(at, dims)] = occlusion;
}

fn load_occlusion(at: vec3<u32>, dims: vec3<u32>) -> f32 {
    return occlusion_out[staging_index(at, dims)];
}
