// shared/lighting_out for adapters that bind only the first slice of a 3D storage texture
// (wgpu's GL backend): the RGBA8 texels, packed as the texture stores them, go to a storage
// buffer laid out as the texture with padded rows (`staging_index` in shared/volume), copied
// into the texture after the pass.

@group(0) @binding(3) var<storage, read_write> lighting_out: array<u32>;

fn store_lighting(at: vec3<u32>, dims: vec3<u32>, v: vec4<f32>) {
    lighting_out[staging_index(at, dims)] = pack4x8unorm(v);
}
