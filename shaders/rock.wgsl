// Rock rendering: the mesher's triangles shaded by the graph's `material()`. Three directional
// lights, diffuse and Phong specular; occlusion darkens diffuse as-is and specular faster
// (saturate((occ - 0.2) / 0.2)); low-frequency colour noise comes from the graph. The rock
// texture sets are the textures baked at start-up (this stage is built with shared/rock_sampled
// in place of shared/rock), mip-mapped by the pixel's footprint. Quality 1 adds the detail bump
// map (tri-planar, the seed's narrowed blend) scaled by the material's bump strength; quality 2 adds displacement mapping where a pixel is smaller than the relief: 10 linear
// ray-march steps into the detail height field plus 5 refinement steps, and the material is
// evaluated at the displaced point.
// Wetness comes from the water stage's half-resolution wetness volume (group 2): the graph's
// material darkens and shines where wet, and the normal is perturbed by three octaves of
// animated noise flowing downward (time added to .y of each octave's coordinate).
// Distance fog blends into the sky colour. Keep Frame in sync with src/gpu/stages.rs.

//#import graph
//#import shared/rock
//#import shared/frame
//#import shared/wetness
//#import shared/noise

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) occlusion: f32,
    @location(2) normal: vec3<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) occlusion: f32,
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = frame.view_proj * vec4<f32>(v.position, 1.0);
    out.world = v.position;
    out.normal = v.normal;
    out.occlusion = v.occlusion;
    return out;
}

const DETAIL_SCALE: f32 = 6.0;
const DISPLACEMENT_DEPTH: f32 = 0.02;

fn detail_height(p: vec3<f32>, n: vec3<f32>) -> f32 {
    return rock_triplanar(p, n, DETAIL_SCALE, 2u).a;
}

// Normal perturbed by the slope of the detail height (the bump map), projected onto the surface.
fn bumped_normal(p: vec3<f32>, n: vec3<f32>, strength: f32) -> vec3<f32> {
    let g = rock_triplanar_gradient(p, n, DETAIL_SCALE, 2u);
    let tangential = g - n * dot(g, n);
    return normalize(n - 0.02 * strength * tangential);
}

// March the eye ray below the surface until it passes under the detail height field.
fn displaced_point(p: vec3<f32>, n: vec3<f32>, eye_dir: vec3<f32>) -> vec3<f32> {
    let cos_in = max(dot(eye_dir, n), 0.2);
    let step = DISPLACEMENT_DEPTH / cos_in / 10.0;
    var t = 0.0;
    var hit = -1.0;
    for (var i = 0; i < 10; i++) {
        t += step;
        let q = p - eye_dir * t;
        let depth = t * cos_in;
        if hit < 0.0 && depth >= (1.0 - detail_height(q, n)) * DISPLACEMENT_DEPTH {
            hit = t;
        }
    }
    if hit < 0.0 {
        return p - eye_dir * t;
    }
    var lo = hit - step;
    var hi = hit;
    for (var i = 0; i < 5; i++) {
        let mid = 0.5 * (lo + hi);
        let q = p - eye_dir * mid;
        if mid * cos_in >= (1.0 - detail_height(q, n)) * DISPLACEMENT_DEPTH {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    return p - eye_dir * hi;
}

// Three octaves of noise at varying scales and swizzles, each flowing down over time; only the
// part along the surface is kept, so it shows as dancing highlights rather than relief.
fn wet_ripples(p: vec3<f32>, n: vec3<f32>, wet: f32) -> vec3<f32> {
    let t = frame.params.x;
    var g = noise_volume3(vec3<f32>(p.x, p.y + t * 0.35, p.z) * 1.1, 11u) * 0.5;
    g += noise_volume3(vec3<f32>(p.z, p.y + t * 0.6, p.x) * 2.3, 14u) * 0.3;
    g += noise_volume3(vec3<f32>(p.x + p.z, p.y + t * 0.9, p.x - p.z) * 4.7, 17u) * 0.2;
    let tangential = g - n * dot(g, n);
    return normalize(n + 0.35 * wet * tangential);
}

@fragment
fn fs_main(v: VertexOut) -> @location(0) vec4<f32> {
    rock_footprint = mat2x3<f32>(dpdx(v.world), dpdy(v.world));
    let n0 = normalize(v.normal);
    let eye_dir = normalize(frame.eye.xyz - v.world);
    let quality = u32(frame.params.y);
    let dist = length(frame.eye.xyz - v.world);
    var p = v.world;
    // Displace where the relief spans more than a pixel (further away it could not show).
    let pixel = max(length(rock_footprint[0]), length(rock_footprint[1]));
    if quality >= 2u && pixel < DISPLACEMENT_DEPTH {
        p = displaced_point(v.world, n0, eye_dir);
    }
    let occ = saturate(v.occlusion);
    let wet = wetness_at(p);
    let m = material(Surface(p, n0, occ, wet));
    var n = n0;
    if quality >= 1u {
        n = bumped_normal(p, n0, m.bump);
    }
    if wet > 0.0 {
        n = wet_ripples(p, n, wet);
    }
    var diffuse = vec3<f32>(0.0);
    var spec = vec3<f32>(0.0);
    for (var i = 0; i < 3; i++) {
        let l = normalize(frame.light_dirs[i].xyz);
        let c = frame.light_colors[i].rgb;
        diffuse += c * max(dot(n, l), 0.0);
        spec += c * pow(max(dot(reflect(-l, n), eye_dir), 0.0), m.spec_power);
    }
    let ambient = sky_color(n) * 0.35;
    let spec_occ = saturate((occ - 0.2) / 0.2);
    var color = m.albedo * (diffuse + ambient) * occ + m.specular * spec * spec_occ;
    let fog = 1.0 - exp(-max(dist - 2.5, 0.0) * frame.params.z);
    color = mix(color, sky_color(-eye_dir), saturate(fog));
    return vec4<f32>(tonemap(color), 1.0);
}
