// Where the rock-block pass writes its flags: an r32uint 3D storage texture, a texel a block.
// On adapters that bind only the first slice of a 3D storage texture (wgpu's GL backend)
// shared/rock_blocks_out_buffer stands in for this file. `dims` is for that variant.

@group(0) @binding(2) var rock_blocks_out: texture_storage_3d<r32uint, write>;

fn store_rock_block(at: vec3<u32>, dims: vec3<u32>, flag: u32) {
    textureStore(rock_blocks_out, at, vec4<u32>(flag, 0u, 0u, 0u));
}
