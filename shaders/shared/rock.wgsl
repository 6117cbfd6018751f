// Procedural rock texture sets for tri-planar shading: for a 2D texture coordinate, a colour and
// a matching height (the seed derived heights from the colour maps; here both come from the same
// 2D noise, so they always line up). Sets differ in palette and grain.

//#import shared/hash

fn rock_value2(i: vec2<i32>, tex_set: u32) -> f32 {
    let h = pcg3d(vec3<u32>(bitcast<vec2<u32>>(i) & vec2<u32>(255u), tex_set * 7919u + 17u));
    return unorm24(h.x);
}

fn rock_noise2(uv: vec2<f32>, tex_set: u32) -> f32 {
    let c = floor(uv);
    let f = uv - c;
    let s = f * f * (3.0 - 2.0 * f);
    let i = vec2<i32>(c);
    let a = rock_value2(i, tex_set);
    let b = rock_value2(i + vec2<i32>(1, 0), tex_set);
    let c2 = rock_value2(i + vec2<i32>(0, 1), tex_set);
    let d = rock_value2(i + vec2<i32>(1, 1), tex_set);
    return mix(mix(a, b, s.x), mix(c2, d, s.x), s.y);
}

// Height in [0, 1] of texture tex_set `tex_set` at `uv` (four octaves; the strata of tex_set 1 and 3 run
// along v).
fn rock_height(uv: vec2<f32>, tex_set: u32) -> f32 {
    var q = uv;
    if (tex_set % 2u) == 1u {
        q = vec2<f32>(uv.x * 0.35, uv.y * 2.2);
    }
    var h = 0.0;
    var amp = 0.5;
    var freq = 4.0;
    for (var o = 0u; o < 4u; o++) {
        h += amp * rock_noise2(q * freq, tex_set + o * 31u);
        amp *= 0.5;
        freq *= 2.03;
    }
    return h / 0.9375;
}

fn rock_palette(tex_set: u32) -> mat2x3<f32> {
    switch tex_set % 4u {
        case 0u: { return mat2x3<f32>(vec3<f32>(0.23, 0.21, 0.19), vec3<f32>(0.58, 0.54, 0.48)); }
        case 1u: { return mat2x3<f32>(vec3<f32>(0.35, 0.22, 0.15), vec3<f32>(0.74, 0.52, 0.36)); }
        case 2u: { return mat2x3<f32>(vec3<f32>(0.16, 0.17, 0.19), vec3<f32>(0.44, 0.46, 0.48)); }
        default: { return mat2x3<f32>(vec3<f32>(0.42, 0.38, 0.30), vec3<f32>(0.80, 0.76, 0.64)); }
    }
}

// Colour (rgb) and height (a) of texture tex_set `tex_set` at `uv`.
fn rock_texture(uv: vec2<f32>, tex_set: u32) -> vec4<f32> {
    let h = rock_height(uv, tex_set);
    let pal = rock_palette(tex_set);
    let grain = rock_noise2(uv * 61.0, tex_set + 101u);
    let col = mix(pal[0], pal[1], saturate(h * 1.2 - 0.1)) * (0.88 + 0.24 * grain);
    return vec4<f32>(col, h);
}

// The seed's narrowed tri-planar blend: abs(N) - 0.2, times 7, cubed, clamped, normalised.
fn triplanar_weights(n: vec3<f32>) -> vec3<f32> {
    var w = (abs(n) - 0.2) * 7.0;
    w = max(w * w * w, vec3<f32>(0.0));
    return w / max(dot(w, vec3<f32>(1.0)), 1e-6);
}

// Tri-planar sample of tex_set `tex_set` at world position `p` with normal `n`, `scale` repeats per unit.
fn rock_triplanar(p: vec3<f32>, n: vec3<f32>, scale: f32, tex_set: u32) -> vec4<f32> {
    let w = triplanar_weights(n);
    var acc = vec4<f32>(0.0);
    // Dynamic branches skip projections whose weight is zero, as the seed does.
    if w.x > 0.0 { acc += w.x * rock_texture(p.yz * scale, tex_set); }
    if w.y > 0.0 { acc += w.y * rock_texture(p.zx * scale, tex_set); }
    if w.z > 0.0 { acc += w.z * rock_texture(p.xy * scale, tex_set); }
    return acc;
}
