// The rock texture sets read from the textures baked at start-up from shared/rock
// (shaders/rock_textures.wgsl, src/gpu/rock_textures.rs): same colours, heights and slopes up
// to 8-bit colour, 16-bit slopes and filtering, for a few texture reads instead of dozens of
// hashes per sample. The rock renderer imports this in place of shared/rock. Mip levels follow
// the screen footprint (`rock_footprint`), trilinear and repeating.

//#import shared/triplanar

@group(3) @binding(0) var rock_colors: texture_2d_array<f32>;
@group(3) @binding(1) var rock_bumps: texture_2d_array<f32>;
@group(3) @binding(2) var rock_sampler: sampler;

fn rock_texture(uv: vec2<f32>, duv_dx: vec2<f32>, duv_dy: vec2<f32>, tex_set: u32) -> vec4<f32> {
    return textureSampleGrad(rock_colors, rock_sampler, uv, tex_set, duv_dx, duv_dy);
}

fn rock_bump(uv: vec2<f32>, duv_dx: vec2<f32>, duv_dy: vec2<f32>, tex_set: u32) -> vec2<f32> {
    return textureSampleGrad(rock_bumps, rock_sampler, uv, tex_set, duv_dx, duv_dy).xy;
}
