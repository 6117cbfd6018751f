// Where the lighting stage writes: the lighting volume, an rgba8unorm 3D storage texture. On
// adapters that bind only the first slice of a 3D storage texture (wgpu's GL backend)
// shared/lighting_out_buffer stands in for this file. `dims` is for that variant.

@group(0) @binding(3) var lighting_out: texture_storage_3d<rgba8unorm, write>;

fn store_lighting(at: vec3<u32>, dims: vec3<u32>, v: vec4<f32>) {
    textureStore(lighting_out, at, v);
}
