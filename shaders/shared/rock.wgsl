// Procedural rock texture sets: for a 2D texture coordinate, a colour, a matching height (the
// seed derived heights from the colour maps; here both come from the same 2D noise, so they
// always line up) and the height's slope (the bump map). Sets 0 to 3 differ in palette and
// grain; set 4 is the seed's detail set, one for all rock: sandy grey colour noise around 0.5
// (the renderer multiplies the albedo by twice it) and divots and creases. Every octave has a whole number of cells per uv unit and its lattice wraps there, so a set repeats
// seamlessly every uv unit: the renderer bakes them into textures at start-up
// (shaders/rock_textures.wgsl) and samples those instead (shared/rock_sampled); exported
// shaders evaluate these functions.

//#import shared/hash
//#import shared/triplanar

fn rock_value2(i: vec2<i32>, period: vec2<i32>, tex_set: u32) -> f32 {
    let w = ((i % period) + period) % period;
    let h = pcg3d(vec3<u32>(bitcast<vec2<u32>>(w), tex_set * 7919u + 17u));
    return unorm24(h.x);
}

// Value noise with `period` cells per uv unit along u and v (smoothstep between lattice values).
fn rock_noise2(uv: vec2<f32>, period: vec2<i32>, tex_set: u32) -> f32 {
    let t = uv * vec2<f32>(period);
    let c = floor(t);
    let f = t - c;
    let s = f * f * (3.0 - 2.0 * f);
    let i = vec2<i32>(c);
    let a = rock_value2(i, period, tex_set);
    let b = rock_value2(i + vec2<i32>(1, 0), period, tex_set);
    let c2 = rock_value2(i + vec2<i32>(0, 1), period, tex_set);
    let d = rock_value2(i + vec2<i32>(1, 1), period, tex_set);
    return mix(mix(a, b, s.x), mix(c2, d, s.x), s.y);
}

// Height in [0, 1] of set `tex_set` at `uv`: four octaves of 4, 8, 16 and 32 cells per unit (the
// strata of sets 1 and 3 run along u: a quarter of the cells along u, twice along v).
fn rock_height(uv: vec2<f32>, tex_set: u32) -> f32 {
    if tex_set == ROCK_DETAIL_SET {
        // Shallow creases: ridges of two octaves of noise.
        let a = 1.0 - abs(2.0 * rock_noise2(uv, vec2<i32>(16), 401u) - 1.0);
        let b = 1.0 - abs(2.0 * rock_noise2(uv, vec2<i32>(32), 433u) - 1.0);
        return 0.6 + 0.4 * (0.65 * a + 0.35 * b);
    }
    var cells = vec2<i32>(4, 4);
    if (tex_set % 2u) == 1u {
        cells = vec2<i32>(1, 8);
    }
    var h = 0.0;
    var amp = 0.5;
    for (var o = 0u; o < 4u; o++) {
        h += amp * rock_noise2(uv, cells, tex_set + o * 31u);
        amp *= 0.5;
        cells *= 2;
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

// Colour (rgb) and height (a) of set `tex_set` at `uv`.
fn rock_texture(uv: vec2<f32>, tex_set: u32) -> vec4<f32> {
    let h = rock_height(uv, tex_set);
    if tex_set == ROCK_DETAIL_SET {
        let sand = 0.5 + 0.18 * (rock_noise2(uv, vec2<i32>(128), 503u) - 0.5)
            + 0.1 * (rock_noise2(uv, vec2<i32>(32), 509u) - 0.5);
        return vec4<f32>(vec3<f32>(sand), h);
    }
    let pal = rock_palette(tex_set);
    let grain = rock_noise2(uv, vec2<i32>(64), tex_set + 101u);
    let col = mix(pal[0], pal[1], saturate(h * 1.2 - 0.1)) * (0.88 + 0.24 * grain);
    return vec4<f32>(col, h);
}

// Uv step of the bump map's central differences: a texel of the baked textures.
const ROCK_BUMP_STEP: f32 = 1.0 / 256.0;

// Slope of the height of set `tex_set` at `uv` (d height / du, d height / dv).
fn rock_bump(uv: vec2<f32>, tex_set: u32) -> vec2<f32> {
    let e = vec2<f32>(ROCK_BUMP_STEP, 0.0);
    return vec2<f32>(
        rock_height(uv + e.xy, tex_set) - rock_height(uv - e.xy, tex_set),
        rock_height(uv + e.yx, tex_set) - rock_height(uv - e.yx, tex_set),
    ) / (2.0 * ROCK_BUMP_STEP);
}

// The height for the displacement march, evaluated exactly (the sampled twin reads mip level
// `lod`).
fn rock_relief(uv: vec2<f32>, lod: f32, tex_set: u32) -> f32 {
    return rock_height(uv, tex_set);
}

// Mip level of a footprint: the procedural sets have none (see shared/rock_sampled).
fn rock_lod(duv_dx: vec2<f32>, duv_dy: vec2<f32>) -> f32 {
    return 0.0;
}
