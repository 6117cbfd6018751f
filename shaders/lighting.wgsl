// Lighting stage: for `count` world slices from `first`, the normal (minus the density
// gradient, central differences) and the ambient occlusion (the fraction of `rays` rays in a 3D
// Poisson distribution that escape, `samples` samples each over `ray_length` texels, a hit
// being a positive density), baked into an RGBA8 volume: xyz = normal * 0.5 + 0.5, w = occlusion.
// Rays that leave the held window on Y see air. Rock texels get occlusion 0 without marching,
// and air texels whose distance estimate |d| / |grad d| is well beyond the ray length get 1
// (no ray could reach rock), which skips most of the open air.

//#import shared/volume

struct RayDirs {
    dirs: array<vec4<f32>, 64>,
}

@group(0) @binding(0) var<uniform> cfg: VolumeConfig;
@group(0) @binding(1) var density_tex: texture_3d<f32>;
@group(0) @binding(2) var density_sampler: sampler;
@group(0) @binding(3) var<uniform> rays: RayDirs;
@group(0) @binding(4) var lighting_out: texture_storage_3d<rgba8unorm, write>;

fn window_slice(slice: i32) -> i32 {
    return clamp(slice, cfg.window_first, cfg.window_first + i32(cfg.dims.y) - 1);
}

fn load_density(x: i32, slice: i32, z: i32) -> f32 {
    let c = vec3<i32>(
        clamp(x, 0, i32(cfg.dims.x) - 1),
        i32(wrap_row(window_slice(slice), cfg.dims.y)),
        clamp(z, 0, i32(cfg.dims.z) - 1),
    );
    return textureLoad(density_tex, c, 0).x;
}

// Trilinear (where the adapter filters r32float; else nearest) density at texel-space point q
// (x, world slice, z). The sampler repeats on Y, so world slices map to rows by themselves.
fn sample_density(q: vec3<f32>) -> f32 {
    let lo = f32(cfg.window_first);
    if q.y < lo || q.y > lo + f32(cfg.dims.y - 1u) {
        return -1.0;
    }
    let uvw = (q + vec3<f32>(0.5)) / vec3<f32>(cfg.dims);
    return textureSampleLevel(density_tex, density_sampler, uvw, 0.0).x;
}

@compute @workgroup_size(4, 4, 4)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= cfg.dims.x || id.y >= cfg.count || id.z >= cfg.dims.z {
        return;
    }
    let x = i32(id.x);
    let z = i32(id.z);
    let slice = cfg.first + i32(id.y);
    let g = vec3<f32>(
        load_density(x + 1, slice, z) - load_density(x - 1, slice, z),
        load_density(x, slice + 1, z) - load_density(x, slice - 1, z),
        load_density(x, slice, z + 1) - load_density(x, slice, z - 1),
    );
    let len = length(g);
    let n = select(vec3<f32>(0.0, 1.0, 0.0), -g / len, len > 1e-12);
    let d = load_density(x, slice, z);
    // Central differences span two texels, so |grad d| per texel is len / 2.
    let far = -d > 0.75 * len * cfg.ray_length;
    var occlusion = select(0.0, 1.0, far);
    if d <= 0.0 && !far {
        let p = vec3<f32>(f32(x), f32(slice), f32(z));
        let step = cfg.ray_length / f32(cfg.samples);
        var escaped = 0u;
        for (var r = 0u; r < cfg.rays; r++) {
            let ray_step = rays.dirs[r].xyz * step;
            var hit = false;
            for (var i = 1u; i <= cfg.samples; i++) {
                if sample_density(p + ray_step * f32(i)) > 0.0 {
                    hit = true;
                    break;
                }
            }
            escaped += select(1u, 0u, hit);
        }
        occlusion = f32(escaped) / f32(max(cfg.rays, 1u));
    }
    let row = wrap_row(slice, cfg.dims.y);
    textureStore(lighting_out, vec3<u32>(id.x, row, id.z), vec4<f32>(n * 0.5 + 0.5, occlusion));
}
