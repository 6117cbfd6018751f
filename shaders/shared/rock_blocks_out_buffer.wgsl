// shared/rock_blocks_out for adapters that bind only the first slice of a 3D storage texture
// (wgpu's GL backend): the flags go to a storage buffer laid out as the texture with padded
// rows (`staging_index` in shared/volume), copied into the texture after the pass.

@group(0) @binding(2) var<storage, read_write> rock_blocks_out: array<u32>;

fn store_rock_block(at: vec3<u32>, dims: vec3<u32>, flag: u32) {
    rock_blocks_out[staging_index(at, dims)] = flag;
}
