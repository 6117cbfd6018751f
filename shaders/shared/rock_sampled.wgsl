// The rock texture sets read from the textures baked at start-up from shared/rock
// (shaders/rock_textures.wgsl, src/gpu/rock_textures.rs): same colours, heights and slopes up
// to 8-bit colour, 16-bit slopes and filtering, for a few texture reads instead of dozens of
// hashes per sample. The rock renderer imports this in place of shared/rock. Trilinear and
// repeating; the mip level comes from the uv's screen derivatives (one per 2 x 2 pixels, which
// software adapters vectorise), and the displacement march's from the footprint.

//#import shared/triplanar

@group(3) @binding(0) var rock_colors: texture_2d_array<f32>;
@group(3) @binding(1) var rock_bumps: texture_2d_array<f32>;
@group(3) @binding(2) var rock_sampler: sampler;

fn rock_texture(uv: vec2<f32>, tex_set: u32) -> vec4<f32> {
    return textureSample(rock_colors, rock_sampler, uv, tex_set);
}

fn rock_bump(uv: vec2<f32>, tex_set: u32) -> vec2<f32> {
    return textureSample(rock_bumps, rock_sampler, uv, tex_set).xy;
}

fn rock_relief(uv: vec2<f32>, lod: f32, tex_set: u32) -> f32 {
    return textureSampleLevel(rock_colors, rock_sampler, uv, tex_set, lod).a;
}

// Mip level of a footprint in uv: log2 of the texels it spans along its longer side.
fn rock_lod(duv_dx: vec2<f32>, duv_dy: vec2<f32>) -> f32 {
    let texels = max(length(duv_dx), length(duv_dy)) * f32(textureDimensions(rock_colors).x);
    return log2(max(texels, 1e-6));
}
