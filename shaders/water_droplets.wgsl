// The animated droplet texture, redrawn every step: 256 small water drops on a 16 x 16 grid,
// each wiggling about its cell on its own sum of sines, drawn as domes (height in every channel)
// with max blending. Water billboards each read their own sub-rectangle of it.

//#import shared/water

@group(0) @binding(0) var<uniform> params: WaterParams;

struct DropOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) local: vec2<f32>,
}

const QUAD = array<vec2<f32>, 6>(
    vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
    vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0),
);

@vertex
fn vs_main(@builtin(vertex_index) vi: u32) -> DropOut {
    let drop = vi / 6u;
    let corner = QUAD[vi % 6u];
    let h = pcg3d(vec3<u32>(drop, 0xd20bu, 17u));
    let r = vec4<f32>(vec4<u32>(h.x, h.y, h.z, h.x ^ h.y) >> vec4<u32>(8u)) / 16777215.0;
    let t = params.time;
    let wiggle = vec2<f32>(
        0.28 * sin(t * (1.3 + 2.1 * r.x) + 6.28 * r.y) + 0.12 * sin(t * (3.7 + 3.0 * r.z) + 6.28 * r.w),
        0.28 * sin(t * (1.1 + 1.9 * r.z) + 6.28 * r.x) + 0.12 * sin(t * (4.3 + 2.0 * r.y) + 6.28 * r.z),
    );
    let cell = vec2<f32>(f32(drop % 16u), f32(drop / 16u));
    let center = (cell + 0.5 + wiggle) / 16.0;
    let radius = (0.18 + 0.22 * r.w) / 16.0;
    var out: DropOut;
    let q = center + corner * radius;
    out.clip = vec4<f32>(q * 2.0 - 1.0, 0.0, 1.0);
    out.local = corner;
    return out;
}

@fragment
fn fs_main(v: DropOut) -> @location(0) vec4<f32> {
    let d = 1.0 - dot(v.local, v.local);
    if d <= 0.0 {
        discard;
    }
    let h = sqrt(d);
    return vec4<f32>(h, h, h, h);
}
