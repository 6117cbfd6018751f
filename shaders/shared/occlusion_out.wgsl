// Where the occlusion stage writes, and its fill pass reads: the occlusion lattice, an
// r32float 3D storage texture. On adapters that bind only the first slice of a 3D storage
// texture (wgpu's GL backend) shared/occlusion_out_buffer stands in for this file. `dims` is
// for that variant.

@group(0) @binding(4) var occlusion_out: texture_storage_3d<r32float, read_write>;

fn store_occlusion(at: vec3<u32>, dims: vec3<u32>, occlusion: f32) {
    textureStore(occlusion_out, at, vec4<f32>(occlusion, 0.0, 0.0, 0.0));
}

fn load_occlusion(at: vec3<u32>, dims: vec3<u32>) -> f32 {
    return textureLoad(occlusion_out, at).x;
}
