// Per-frame uniforms shared by the renderers (rock, sky, water, swarm): camera, lights, time,
// quality, fog and exposure; the sky (lit by the same three lights as the rock), the aerial
// fog, the tone map (ACES, Hill's fit) and the dither that every renderer ends with. Keep Frame
// in sync with src/gpu/stages.rs (FrameUniform).

struct Frame {
    view_proj: mat4x4<f32>,
    inv_view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    // Directions towards the three lights (xyz): 0 the sun, 1 the sky's fill from the
    // opposite side, 2 the light bounced back from below the horizon.
    light_dirs: array<vec4<f32>, 3>,
    light_colors: array<vec4<f32>, 3>,
    // x = time in seconds, y = quality (0 low, 1 bump, 2 displacement), z = fog density per
    // world unit at height 0, w = exposure (a factor on linear light before the tone map).
    params: vec4<f32>,
    // A cut-away: what lies where dot(clip.xyz, p) > clip.w is not drawn (xyz = 0: no cut).
    clip: vec4<f32>,
}

// Whether world point p lies in the part a cut-away removes.
fn cut_away(p: vec3<f32>) -> bool {
    return any(frame.clip.xyz != vec3<f32>(0.0)) && dot(frame.clip.xyz, p) > frame.clip.w;
}

@group(0) @binding(0) var<uniform> frame: Frame;

// Fog thickens below this height and thins above it (world units; the box is about 5 tall).
const FOG_HEIGHT_FALLOFF: f32 = 0.35;
// Fog begins this far from the eye, so a close view stays crisp.
const FOG_START: f32 = 1.5;

fn sun_dir() -> vec3<f32> {
    return normalize(frame.light_dirs[0].xyz);
}

// The sky without the sun's disc: a blue zenith, a pale horizon warmed towards the sun, a
// glow round the sun, a dim ground haze below the horizon. The rock's ambient and the fog use
// it, so all three agree.
fn sky_dome(dir: vec3<f32>) -> vec3<f32> {
    let up = clamp(dir.y, -1.0, 1.0);
    let sun = sun_dir();
    let sun_color = frame.light_colors[0].rgb;
    let toward_sun = max(dot(dir, sun), 0.0);
    // Azimuthal warmth: the horizon on the sun's side is warmer and brighter.
    let flat_dir = normalize(vec3<f32>(dir.x, 0.0, dir.z) + vec3<f32>(1e-5, 0.0, 0.0));
    let flat_sun = normalize(vec3<f32>(sun.x, 0.0, sun.z) + vec3<f32>(1e-5, 0.0, 0.0));
    let side = 0.5 + 0.5 * dot(flat_dir, flat_sun);
    let horizon = mix(vec3<f32>(0.46, 0.56, 0.70), vec3<f32>(0.80, 0.72, 0.60), side * side);
    let zenith = vec3<f32>(0.09, 0.21, 0.50);
    let ground = vec3<f32>(0.20, 0.21, 0.22);
    // Both blends leave the horizon with the same colour and a finite slope, so no line shows.
    var sky = mix(horizon, zenith, 1.0 - pow(1.0 - saturate(up), 3.0));
    sky = select(mix(horizon, ground, smoothstep(0.0, 0.5, -up)), sky, up >= 0.0);
    // Glow round the sun (forward scattering), tinted by the sun's colour.
    sky += sun_color * (0.35 * pow(toward_sun, 8.0) + 0.6 * pow(toward_sun, 64.0));
    return sky;
}

// What the background shows in direction `dir`: the dome and the sun's disc (bright enough
// for the tone map to burn it white).
fn sky_color(dir: vec3<f32>) -> vec3<f32> {
    let cos_sun = dot(dir, sun_dir());
    let disc = smoothstep(0.99955, 0.99975, cos_sun);
    return sky_dome(dir) + frame.light_colors[0].rgb * disc * 24.0;
}

// Light from the sky reaching a surface with normal `n`: the dome seen from the normal, less
// of the bright sun side (the sun itself is the first light), a little from the ground.
fn sky_ambient(n: vec3<f32>) -> vec3<f32> {
    let up = 0.5 + 0.5 * n.y;
    let dome = mix(vec3<f32>(0.22, 0.23, 0.24), vec3<f32>(0.42, 0.52, 0.68), up);
    return dome;
}

// Aerial perspective between the eye and `world`: exponential height fog integrated along the
// ray (thicker low down, where the spray gathers), tinted with the sky in that direction.
fn apply_fog(color: vec3<f32>, world: vec3<f32>) -> vec3<f32> {
    let eye = frame.eye.xyz;
    let ray = world - eye;
    let dist = length(ray);
    if dist <= FOG_START {
        return color;
    }
    let dir = ray / dist;
    let travelled = dist - FOG_START;
    let start_y = eye.y + dir.y * FOG_START;
    let b = FOG_HEIGHT_FALLOFF;
    let dy = dir.y * b * travelled;
    // Integral of density * exp(-b * y) along the ray; its limit when the ray is level.
    var optical = frame.params.z * exp(-b * start_y) * travelled;
    if abs(dy) > 1e-4 {
        optical *= (1.0 - exp(-dy)) / dy;
    }
    let amount = 1.0 - exp(-max(optical, 0.0));
    return mix(color, sky_dome(dir), saturate(amount));
}

// ACES filmic tone map (Stephen Hill's fit of the RRT and ODT), after the exposure.
fn tonemap(c: vec3<f32>) -> vec3<f32> {
    // Rows of the sRGB -> ACES AP1 (RRT_SAT) matrix as columns: `v * m` is the matrix times v.
    let input = mat3x3<f32>(
        vec3<f32>(0.59719, 0.35458, 0.04823),
        vec3<f32>(0.07600, 0.90834, 0.01566),
        vec3<f32>(0.02840, 0.13383, 0.83777),
    );
    let output = mat3x3<f32>(
        vec3<f32>(1.60475, -0.53108, -0.07367),
        vec3<f32>(-0.10208, 1.10813, -0.00605),
        vec3<f32>(-0.00327, -0.07276, 1.07602),
    );
    let v = max(c, vec3<f32>(0.0)) * frame.params.w * input;
    let a = v * (v + 0.0245786) - 0.000090537;
    let b = v * (0.983729 * v + 0.4329510) + 0.238081;
    return saturate((a / b) * output);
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

// Ordered dither in the sRGB encoding the target stores, so smooth gradients (the sky, the
// fog) do not band: a 2 x 2 pattern of quarter steps, so the resolve's mean of each 2 x 2
// block of the supersampled picture recovers the colour to a quarter of an 8-bit step (and a
// pattern, unlike noise, keeps the PNG small). `pixel` is the fragment's position.
fn dither(c: vec3<f32>, pixel: vec2<f32>) -> vec3<f32> {
    let q = vec2<u32>(pixel) % vec2<u32>(2u);
    let rank = array<f32, 4>(0.0, 2.0, 3.0, 1.0);
    let offset = (rank[q.y * 2u + q.x] + 0.5) / 4.0 - 0.5;
    let s = linear_to_srgb(saturate(c)) + offset / 255.0;
    return srgb_to_linear(saturate(s));
}

// The end of every renderer: linear light to the display (tone map), dithered.
fn present(c: vec3<f32>, pixel: vec2<f32>) -> vec3<f32> {
    return dither(tonemap(c), pixel);
}
