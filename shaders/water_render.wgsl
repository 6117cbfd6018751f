// Water rendering: one billboard of 3 vertices per particle, built in the vertex shader from
// vertex_index % 3 into a small corner table (no geometry stage). Sliding water lies parallel to
// the rock, falling water and mist face the camera (stretched along their motion), and the
// particle's blend turns one into the other smoothly. Falling water and mist show their own
// sub-rectangle of the animated droplet texture; sliding water a window scrolling over a wrapping
// sheet texture. Specular comes from the sheet's normal map, masked by the droplets. Alpha
// blended, depth-tested against the rock, no depth writes. Keep Frame in sync with stages.rs.

//#import shared/frame
//#import shared/water

@group(1) @binding(0) var<storage, read> particles: array<Particle>;
@group(1) @binding(1) var droplets: texture_2d<f32>;
@group(1) @binding(2) var sheet: texture_2d<f32>;
@group(1) @binding(3) var water_sampler: sampler;
@group(1) @binding(4) var<uniform> params: WaterParams;

// Corner offsets of one triangle around the unit disc (the billboard's visible part: the
// fragment shader drops everything at radius 1 and beyond); the texture coordinate is
// xy * 0.5 + 0.5. Half the vertices and triangles of a quad, the same pixels drawn.
const CORNERS = array<vec2<f32>, 3>(
    vec2<f32>(-1.7320508, -1.0), vec2<f32>(1.7320508, -1.0), vec2<f32>(0.0, 2.0),
);

// Packed into five varyings (of ten values): a software rasteriser sets up each varying of each
// triangle on its own, and its clipper copies whole vertices (every billboard whose triangle
// crosses the picture's edge is clipped), so fewer, fuller varyings cost it less; the values
// are interpolated the same either way.
struct WaterOut {
    @builtin(position) clip: vec4<f32>,
    // The billboard's texture coordinate, its blend from falling to sliding, its fade.
    @location(0) uv_blend_fade: vec4<f32>,
    // The particle's kind and its random value's bits.
    @location(1) @interpolate(flat) kind_rand: vec2<u32>,
    // The billboard's right, up and normal vectors, each with one coordinate of the world
    // position in w.
    @location(2) right_x: vec4<f32>,
    @location(3) up_y: vec4<f32>,
    @location(4) normal_z: vec4<f32>,
}

@vertex
fn vs_main(@builtin(vertex_index) vi: u32) -> WaterOut {
    var out: WaterOut;
    let p = particles[vi / 3u];
    let corner = CORNERS[vi % 3u];
    let kind = particle_type(p);
    if kind == EMITTER {
        // Emitters are not drawn: a triangle of no area inside the view (one outside it would
        // send its vertices' group through a software rasteriser's clipper, see GUARD_BAND in
        // src/gpu/scene/render.rs).
        out.clip = vec4<f32>(0.0, 0.0, 0.5, 1.0);
        return out;
    }
    let rand = particle_rand(p.id, 7u);
    let fwd = normalize(p.position - frame.eye.xyz);
    var cam_right = cross(fwd, vec3<f32>(0.0, 1.0, 0.0));
    cam_right = select(vec3<f32>(1.0, 0.0, 0.0), normalize(cam_right), length(cam_right) > 1e-4);
    var cam_up = cross(cam_right, fwd);
    // Falling water stretches along its motion on screen.
    let v = p.velocity;
    let across = v - fwd * dot(v, fwd);
    var stretch = 1.0;
    if length(across) > 1e-3 && kind == FALLING {
        cam_up = normalize(across);
        cam_right = normalize(cross(fwd, cam_up));
        stretch = 1.0 + min(length(across) * 0.8, 1.5);
    }
    // Sliding water: a quad in the rock's tangent plane, its long side down the flow.
    var n = unpack4x8snorm(p.normal).xyz;
    if dot(n, n) < 0.25 {
        n = -fwd;
    }
    n = normalize(n);
    var flow = v - n * dot(v, n);
    if length(flow) < 1e-3 {
        flow = vec3<f32>(0.0, -1.0, 0.0) - n * (-n.y);
    }
    var t_up = normalize(flow + vec3<f32>(1e-5, 0.0, 0.0));
    let t_right = normalize(cross(n, t_up));
    t_up = cross(t_right, n);
    let b = smoothstep(0.0, 1.0, p.blend);
    let right = normalize(mix(cam_right, t_right, b));
    let up = normalize(mix(cam_up, t_up, b));
    // Sizes in world units, small enough that spray reads as spray in a close view.
    var size = 0.012 * (0.7 + 0.6 * rand);
    if kind == SLIDING || b > 0.5 {
        size = 0.018 * (0.8 + 0.5 * rand);
    }
    if kind >= FALLING_MIST {
        size = (0.025 + 0.04 * saturate(p.age / p.life)) * (0.7 + 0.6 * rand);
    }
    let world = p.position + right * corner.x * size + up * corner.y * size * stretch
        + n * (0.006 * b);
    out.clip = frame.view_proj * vec4<f32>(world, 1.0);
    let fade = saturate(p.age * 8.0) * saturate((p.life - p.age) * 2.0);
    out.uv_blend_fade = vec4<f32>(corner * 0.5 + 0.5, b, fade);
    out.kind_rand = vec2<u32>(kind, bitcast<u32>(rand));
    out.right_x = vec4<f32>(right, world.x);
    out.up_y = vec4<f32>(up, world.y);
    out.normal_z = vec4<f32>(normalize(mix(-fwd, n, b)), world.z);
    return out;
}

@fragment
fn fs_main(v: WaterOut) -> @location(0) vec4<f32> {
    let uv = v.uv_blend_fade.xy;
    let blend = v.uv_blend_fade.z;
    let fade = v.uv_blend_fade.w;
    let kind = v.kind_rand.x;
    let rand = bitcast<f32>(v.kind_rand.y);
    let right = v.right_x.xyz;
    let up = v.up_y.xyz;
    let normal = v.normal_z.xyz;
    let world = vec3<f32>(v.right_x.w, v.up_y.w, v.normal_z.w);
    if cut_away(world) {
        discard;
    }
    // The billboard's triangle around the disc: nothing of it shows outside (its edge is 0).
    let r = length(uv * 2.0 - 1.0);
    if r >= 1.0 {
        discard;
    }
    let edge = saturate(1.0 - r * r);
    // Each billboard its own sub-rectangle of the droplets.
    let sub = vec2<f32>(fract(rand * 7.31), fract(rand * 13.17)) * 0.75;
    let drops = textureSample(droplets, water_sampler, sub + uv * 0.25).r;
    // Sliding water: a window scrolling down a wrapping sheet, faster than the particle moves.
    let time = params.time;
    let suv = vec2<f32>(rand * 0.8 + uv.x * 0.2, uv.y * 0.3 - time * 0.9);
    let sheet_texel = textureSample(sheet, water_sampler, suv);
    let drop_normal = textureSample(sheet, water_sampler, sub * 2.0 + uv * 0.5).xyz * 2.0 - 1.0;
    let bump = mix(drop_normal, sheet_texel.xyz * 2.0 - 1.0, blend);
    var n = normalize(normal * bump.z * 1.5 + right * bump.x + up * bump.y);
    let eye_dir = normalize(frame.eye.xyz - world);
    if dot(n, eye_dir) < 0.0 {
        n = reflect(n, eye_dir);
    }
    let spec_mask = mix(drops, sheet_texel.a, blend);
    let coverage = spec_mask * edge;
    var diffuse = vec3<f32>(0.0);
    var spec = vec3<f32>(0.0);
    for (var i = 0; i < 3; i++) {
        let l = normalize(frame.light_dirs[i].xyz);
        let c = frame.light_colors[i].rgb;
        diffuse += c * (0.4 + 0.6 * max(dot(n, l), 0.0));
        spec += c * pow(max(dot(reflect(-l, n), eye_dir), 0.0), 48.0);
    }
    let ambient = sky_dome(reflect(-eye_dir, n)) * 0.6;
    var color = vec3<f32>(0.50, 0.60, 0.66) * (diffuse * 0.5 + ambient) + spec * spec_mask * 1.6;
    var alpha = coverage * 0.9;
    if kind >= FALLING_MIST {
        color = vec3<f32>(0.85, 0.88, 0.9) * (diffuse * 0.5 + sky_ambient(vec3<f32>(0.0, 1.0, 0.0)) * 0.8);
        alpha = edge * edge * (0.25 + 0.35 * drops) * 0.5;
    }
    alpha *= fade;
    if alpha < 0.01 {
        discard;
    }
    color = apply_fog(color, world);
    return vec4<f32>(present(color, v.clip.xy), saturate(alpha));
}
