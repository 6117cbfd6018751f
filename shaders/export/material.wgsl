// Material export: a vertex stage passing world position, normal and occlusion through, and a
// fragment stage that evaluates the graph's `material()` and lights it with one directional
// light plus ambient, occlusion darkening diffuse and (faster) specular, as the seed does.

//#import graph

struct Camera {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
}

@group(0) @binding(0) var<uniform> camera: Camera;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) occlusion: f32,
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
    out.clip = camera.view_proj * vec4<f32>(v.position, 1.0);
    out.world = v.position;
    out.normal = v.normal;
    out.occlusion = v.occlusion;
    return out;
}

@fragment
fn fs_main(v: VertexOut) -> @location(0) vec4<f32> {
    let n = normalize(v.normal);
    let m = material(Surface(v.world, n, v.occlusion, 0.0));
    let l = normalize(vec3<f32>(0.4, 0.8, 0.3));
    let e = normalize(camera.eye.xyz - v.world);
    let diffuse = (0.25 + 0.75 * max(dot(n, l), 0.0)) * v.occlusion;
    let spec_occ = saturate((v.occlusion - 0.2) / 0.2);
    let spec = m.specular * pow(max(dot(reflect(-l, n), e), 0.0), m.spec_power) * spec_occ;
    return vec4<f32>(m.albedo * diffuse + vec3<f32>(spec), 1.0);
}
