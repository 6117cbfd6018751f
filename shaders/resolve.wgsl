// Resolve of the supersampled picture: each output pixel is the mean of its FACTOR x FACTOR
// block of the drawn picture (a box filter: anti-aliasing of every edge the rock, water and
// swarm draw), dithered once more (ordered) before the 8-bit target. The drawn picture is sRGB-encoded;
// loads decode it, so the mean is of linear light. Self-contained (no imports): the renderer
// builds it without the shader library.

@group(0) @binding(0) var drawn: texture_2d<f32>;

// Samples per axis of one output pixel; keep in sync with SUPERSAMPLE in
// src/gpu/scene/render.rs.
const FACTOR: u32 = 2u;

struct ResolveOut {
    @builtin(position) clip: vec4<f32>,
}

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> ResolveOut {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    var out: ResolveOut;
    out.clip = vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
    return out;
}

fn linear_to_srgb(c: vec3<f32>) -> vec3<f32> {
    let lo = c * 12.92;
    let hi = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(hi, lo, c <= vec3<f32>(0.0031308));
}

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let lo = c / 12.92;
    let hi = pow((c + 0.055) / 1.055, vec3<f32>(2.4));
    return select(hi, lo, c <= vec3<f32>(0.04045));
}

@fragment
fn fs_main(v: ResolveOut) -> @location(0) vec4<f32> {
    let base = vec2<u32>(v.clip.xy) * FACTOR;
    var sum = vec3<f32>(0.0);
    for (var y = 0u; y < FACTOR; y++) {
        for (var x = 0u; x < FACTOR; x++) {
            sum += textureLoad(drawn, base + vec2<u32>(x, y), 0).rgb;
        }
    }
    let mean = sum / f32(FACTOR * FACTOR);
    // Ordered dither (4 x 4 Bayer) of one step in the stored encoding: it breaks up bands as
    // well as noise does, and its repeating pattern compresses far better in a PNG.
    let bayer = array<f32, 16>(0.0, 8.0, 2.0, 10.0, 12.0, 4.0, 14.0, 6.0, 3.0, 11.0, 1.0, 9.0, 15.0, 7.0, 13.0, 5.0);
    let q = vec2<u32>(v.clip.xy) % vec2<u32>(4u);
    let noise = (bayer[q.y * 4u + q.x] + 0.5) / 16.0 - 0.5;
    let s = linear_to_srgb(saturate(mean)) + noise / 255.0;
    return vec4<f32>(srgb_to_linear(saturate(s)), 1.0);
}
