// shared/density_sample for adapters that cannot filter r32float: the same trilinear density
// from eight texel loads (`window_trilinear` in shared/volume); the sampler goes unused.

fn sample_density_trilinear(tex: texture_3d<f32>, sampler_: sampler, q: vec3<f32>, dims: vec3<u32>, window_first: i32) -> f32 {
    return window_trilinear(tex, q, dims, window_first).x;
}
