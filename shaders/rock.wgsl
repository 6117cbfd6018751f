// Rock rendering: the mesher's triangles shaded by the graph's `material()`. Three directional
// lights, diffuse and Phong specular; occlusion darkens diffuse as-is and specular faster
// (saturate((occ - 0.2) / 0.2)); low-frequency colour noise comes from the graph. The rock
// texture sets are the textures baked at start-up (this stage is built with shared/rock_sampled
// in place of shared/rock), mip-mapped by the pixel's footprint. Quality 1 adds the seed's
// detail maps (texture set 4, tri-planar): a colour detail map on the albedo and a bump detail
// map scaled by the material's bump strength. Quality 2 adds displacement mapping where a pixel
// is smaller than the relief: each projection of the material's tri-planar lookups marches the
// eye ray 10 + 5 steps into its own height map and reads its colour there (shared/triplanar).
// Wetness comes from the water stage's half-resolution wetness volume (group 2): the graph's
// material darkens and shines where wet, and the normal is perturbed by three octaves of
// animated noise flowing downward (time added to .y of each octave's coordinate).
// Aerial fog (shared/frame) blends into the sky, then the tone map and dither. Keep Frame in
// sync with src/gpu/stages.rs.

//#import graph
//#import shared/rock
//#import shared/frame
//#import shared/wetness
//#import shared/noise
//#import shared/vertex

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal_occlusion: u32,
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
    out.normal = unpack_normal(v.normal_occlusion);
    out.occlusion = unpack_occlusion(v.normal_occlusion);
    return out;
}

// Repeats per world unit of the detail set.
const DETAIL_SCALE: f32 = 6.0;

// Whether displacement mapping is compiled in (the pipeline for --quality high).
override DISPLACEMENT: bool = false;

// Normal perturbed by the slope of the detail height (the bump map), projected onto the surface.
fn bumped_normal(p: vec3<f32>, n: vec3<f32>, strength: f32) -> vec3<f32> {
    let g = rock_triplanar_gradient(p, n, DETAIL_SCALE, ROCK_DETAIL_SET);
    let tangential = g - n * dot(g, n);
    return normalize(n - 0.008 * strength * tangential);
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
    if cut_away(v.world) {
        discard;
    }
    rock_footprint = mat2x3<f32>(dpdx(v.world), dpdy(v.world));
    let n0 = normalize(v.normal);
    let eye_dir = normalize(frame.eye.xyz - v.world);
    let quality = u32(frame.params.y);
    let p = v.world;
    // The material's tri-planar lookups displace where the relief spans more than a pixel
    // (further away it could not show).
    let pixel = max(length(rock_footprint[0]), length(rock_footprint[1]));
    rock_eye = eye_dir;
    rock_displace = DISPLACEMENT && pixel < ROCK_RELIEF_DEPTH;
    let occ = saturate(v.occlusion);
    let wet = wetness_at(p);
    var m = material(Surface(p, n0, occ, wet));
    rock_displace = false;
    var n = n0;
    if quality >= 1u {
        // The detail maps: sandy colour (mean 0.5, so twice it keeps the albedo on average)
        // and divots; mip-mapping fades both out with distance.
        m.albedo *= 2.0 * rock_triplanar(p, n0, DETAIL_SCALE, ROCK_DETAIL_SET).rgb;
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
    // Occlusion squared for the sky's light: crevices lose the open sky faster than the sun
    // and read as dark seams.
    let ambient = sky_ambient(n) * 0.55 * occ * occ;
    let spec_occ = saturate((occ - 0.2) / 0.2);
    var color = m.albedo * (diffuse * occ + ambient) + m.specular * spec * spec_occ;
    color = apply_fog(color, v.world);
    return vec4<f32>(present(color, v.clip.xy), 1.0);
}
