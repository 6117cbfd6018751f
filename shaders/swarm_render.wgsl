// Dragonfly rendering: instanced, three indirect draws (one per LOD) of meshes pulled from a
// storage buffer by vertex index (the index range says which LOD it is), the instance index
// looked up in that LOD's list. Each fly is oriented along its velocity and scaled to its body
// length; the wings flap about the body axis on the fly's own phase (hind wings lag the fore
// wings). Lit like the rock: three lights and the sky, darkened by the occlusion of the
// lighting volume at the fly, which the LOD pass put beside its index in the list. Keep Frame
// in sync with src/gpu/stages.rs.

//#import shared/frame
//#import shared/hash
//#import shared/swarm

@group(1) @binding(0) var<uniform> cfg: SwarmConfig;
@group(1) @binding(1) var<storage, read> flies: array<Dragonfly>;
// Per entry: the fly's index, the bits of its occlusion (shaders/swarm_lod.wgsl).
@group(1) @binding(2) var<storage, read> lists: array<vec2<u32>>;
@group(1) @binding(3) var<storage, read> mesh: array<MeshVertex>;

struct FlyOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) albedo: vec3<f32>,
    @location(3) occlusion: f32,
    @location(4) shine: f32,
}

@vertex
fn vs_main(@builtin(vertex_index) vi: u32, @builtin(instance_index) ii: u32) -> FlyOut {
    let lod = select(select(2u, 1u, vi < cfg.lod_vertices.y), 0u, vi < cfg.lod_vertices.x);
    let entry = lists[lod * cfg.list_capacity + ii];
    let fly = flies[entry.x];
    let mv = mesh[vi];
    var local = mv.position.xyz;
    var n = mv.normal.xyz;
    let part = u32(mv.position.w);
    if part > 0u {
        // Flap: rotate the wing about the body's long axis.
        let side = sign(local.x);
        let r = abs(local.x);
        let lag = select(0.0, 1.1, part == 2u);
        let angle = 0.75 * sin(fly.phase - lag);
        local = vec3<f32>(side * r * cos(angle), local.y + r * sin(angle), local.z);
        n = vec3<f32>(-side * sin(angle), cos(angle), 0.0);
    }
    let speed = length(fly.velocity);
    let fwd = select(vec3<f32>(0.0, 0.0, 1.0), fly.velocity / speed, speed > 1e-6);
    var right = cross(vec3<f32>(0.0, 1.0, 0.0), fwd);
    right = select(vec3<f32>(1.0, 0.0, 0.0), normalize(right), length(right) > 1e-4);
    let up = cross(fwd, right);
    let world = fly.position + (right * local.x + up * local.y + fwd * local.z) * cfg.size;
    var out: FlyOut;
    out.clip = frame.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    out.normal = right * n.x + up * n.y + fwd * n.z;
    let h = pcg3d(vec3<u32>(fly.id, 0xd7a9u, cfg.seed));
    let tint = unorm24(h.x);
    let body = mix(vec3<f32>(0.05, 0.22, 0.42), vec3<f32>(0.12, 0.40, 0.16), tint);
    out.albedo = select(body, vec3<f32>(0.78, 0.82, 0.86), part > 0u);
    out.shine = select(0.6, 0.25, part > 0u);
    out.occlusion = bitcast<f32>(entry.y);
    return out;
}

@fragment
fn fs_main(v: FlyOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    if cut_away(v.world) {
        discard;
    }
    var n = normalize(v.normal);
    n = select(-n, n, front);
    let eye_dir = normalize(frame.eye.xyz - v.world);
    var diffuse = vec3<f32>(0.0);
    var spec = vec3<f32>(0.0);
    for (var i = 0; i < 3; i++) {
        let l = normalize(frame.light_dirs[i].xyz);
        let c = frame.light_colors[i].rgb;
        diffuse += c * max(dot(n, l), 0.0);
        spec += c * pow(max(dot(reflect(-l, n), eye_dir), 0.0), 32.0);
    }
    let occ = v.occlusion;
    let ambient = sky_ambient(n) * 0.6;
    var color = v.albedo * (diffuse + ambient) * (0.25 + 0.75 * occ) + v.shine * spec * occ;
    color = apply_fog(color, v.world);
    return vec4<f32>(present(color, v.clip.xy), 1.0);
}
