// Trilinear density at texel-space point q (x, world slice, z) through the texture unit, for
// adapters that filter r32float: the occlusion stage's ray samples. `sampler_` clamps X and Z
// and repeats Y, so world slices map to rows by themselves. Where r32float cannot be filtered
// (no FLOAT32_FILTERABLE, or wgpu's GL backend, which claims it but samples nearest)
// shared/density_sample_loads stands in for this file.

fn sample_density_trilinear(tex: texture_3d<f32>, sampler_: sampler, q: vec3<f32>, dims: vec3<u32>, window_first: i32) -> f32 {
    let uvw = (q + vec3<f32>(0.5)) / vec3<f32>(dims);
    return textureSampleLevel(tex, sampler_, uvw, 0.0).x;
}
