// Where the density stage writes: the density volume, an r32float 3D storage texture. On
// adapters that bind only the first slice of a 3D storage texture (wgpu's GL backend)
// shared/density_out_buffer stands in for this file. `dims` is for that variant.

@group(0) @binding(1) var density_out: texture_storage_3d<r32float, write>;

fn store_density(at: vec3<u32>, dims: vec3<u32>, d: f32) {
    textureStore(density_out, at, vec4<f32>(d, 0.0, 0.0, 0.0));
}
