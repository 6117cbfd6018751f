// Per-frame uniforms shared by the renderers (rock, sky): camera, lights, time, quality; the sky
// colour and the tone map. Keep Frame in sync with src/gpu/stages.rs (FrameUniform).

struct Frame {
    view_proj: mat4x4<f32>,
    inv_view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    // Directions towards the three lights (xyz).
    light_dirs: array<vec4<f32>, 3>,
    light_colors: array<vec4<f32>, 3>,
    // x = time in seconds, y = quality (0 low, 1 bump, 2 displacement), z = fog density.
    params: vec4<f32>,
}

@group(0) @binding(0) var<uniform> frame: Frame;

fn sky_color(dir: vec3<f32>) -> vec3<f32> {
    let up = clamp(dir.y, -1.0, 1.0);
    let horizon = vec3<f32>(0.62, 0.68, 0.72);
    let zenith = vec3<f32>(0.22, 0.36, 0.58);
    let ground = vec3<f32>(0.26, 0.25, 0.23);
    return select(mix(horizon, ground, saturate(-up * 3.0)), mix(horizon, zenith, pow(saturate(up), 0.6)), up >= 0.0);
}

fn tonemap(c: vec3<f32>) -> vec3<f32> {
    // Reinhard on luminance-ish; the target is sRGB, so no gamma here.
    return c / (vec3<f32>(1.0) + c * 0.25);
}
