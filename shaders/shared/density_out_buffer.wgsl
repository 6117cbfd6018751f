// shared/density_out for adapters that bind only the first slice of a 3D storage texture
// (wgpu's GL backend): the density goes to a storage buffer laid out as the texture with
// padded rows (`staging_index` in shared/volume), copied into the texture after the pass.

@group(0) @binding(1) var<storage, read_write> density_out: array<f32>;

fn store_density(at: vec3<u32>, dims: vec3<u32>, d: f32) {
    density_out[staging_index(at, dims)] = d;
}
