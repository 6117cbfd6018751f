// Rock texture baking: the procedural texture sets of shared/rock evaluated once at start-up
// into two 2D texture arrays (one layer per set, one texture repeat each): colour + height
// (rgba8unorm) and bump, the height's slope (rgba16float, xy). `bake` fills mip level 0 at
// texel centres; `downsample` makes each further level the mean of 2 x 2 texels of the one
// above. The rock renderer samples them through shared/rock_sampled.

//#import shared/rock

@group(0) @binding(0) var color_out: texture_storage_2d_array<rgba8unorm, write>;
@group(0) @binding(1) var bump_out: texture_storage_2d_array<rgba16float, write>;
@group(0) @binding(2) var color_in: texture_2d_array<f32>;
@group(0) @binding(3) var bump_in: texture_2d_array<f32>;

// Level 0's side and the number of sets: keep in sync with gpu::rock_textures::{SIZE, SETS}.
// Sizes come from constants and from the sampled input, never from textureDimensions of a
// storage texture array, which naga's GLSL output gets wrong (the GL backend would refuse it).
const SIZE: u32 = 256u;
const SETS: u32 = 5u;

@compute @workgroup_size(8, 8, 1)
fn bake(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = vec2<u32>(SIZE);
    if id.x >= size.x || id.y >= size.y || id.z >= SETS {
        return;
    }
    let uv = (vec2<f32>(id.xy) + 0.5) / vec2<f32>(size);
    textureStore(color_out, id.xy, id.z, rock_texture(uv, id.z));
    textureStore(bump_out, id.xy, id.z, vec4<f32>(rock_bump(uv, id.z), 0.0, 0.0));
}

@compute @workgroup_size(8, 8, 1)
fn downsample(@builtin(global_invocation_id) id: vec3<u32>) {
    // The written level is half the level above (color_in), at least one texel.
    let size = max(textureDimensions(color_in, 0) / 2u, vec2<u32>(1u));
    if id.x >= size.x || id.y >= size.y || id.z >= SETS {
        return;
    }
    var color = vec4<f32>(0.0);
    var bump = vec4<f32>(0.0);
    for (var k = 0u; k < 4u; k++) {
        let at = id.xy * 2u + vec2<u32>(k & 1u, k >> 1u);
        color += textureLoad(color_in, at, id.z, 0);
        bump += textureLoad(bump_in, at, id.z, 0);
    }
    textureStore(color_out, id.xy, id.z, color * 0.25);
    textureStore(bump_out, id.xy, id.z, bump * 0.25);
}
