// The seed's occlusion, marched by brute force at every texel of the held window: the fraction
// of `rays` rays (a 3D Poisson distribution) that see no positive density in `samples`
// trilinear samples over `ray_length` texels; rock texels get 0, rays that leave the window on
// Y see air. No lattice, no skipping, no shortcuts: the yardstick the lighting stage's
// occlusion is measured against (`Scene::reference_occlusion`). Output in world row order:
// index (z * dims.y + y) * dims.x + x, y counted from the window's first slice.

//#import shared/volume
//#import shared/density_sample

struct RayDirs {
    dirs: array<vec4<f32>, 64>,
}

@group(0) @binding(0) var<uniform> cfg: VolumeConfig;
@group(0) @binding(1) var density_tex: texture_3d<f32>;
@group(0) @binding(2) var density_sampler: sampler;
@group(0) @binding(3) var<uniform> rays: RayDirs;
@group(0) @binding(4) var<storage, read_write> occlusion_out: array<f32>;

fn sample_density(q: vec3<f32>) -> f32 {
    let lo = f32(cfg.window_first);
    if q.y < lo || q.y > lo + f32(cfg.dims.y - 1u) {
        return -1.0;
    }
    return sample_density_trilinear(density_tex, density_sampler, q, cfg.dims, cfg.window_first);
}

@compute @workgroup_size(4, 4, 4)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if any(id >= cfg.dims) {
        return;
    }
    let slice = cfg.window_first + i32(id.y);
    let c = vec3<i32>(i32(id.x), slice, i32(id.z));
    var occlusion = 0.0;
    if load_window(density_tex, c, cfg.dims, cfg.window_first) <= 0.0 {
        let p = vec3<f32>(c);
        let step = cfg.ray_length / f32(cfg.samples);
        var escaped = 0u;
        for (var r = 0u; r < cfg.rays; r++) {
            var hit = false;
            for (var i = 1u; i <= cfg.samples; i++) {
                hit = hit || sample_density(p + rays.dirs[r].xyz * step * f32(i)) > 0.0;
            }
            escaped += select(1u, 0u, hit);
        }
        occlusion = f32(escaped) / f32(max(cfg.rays, 1u));
    }
    occlusion_out[(id.z * cfg.dims.y + id.y) * cfg.dims.x + id.x] = occlusion;
}
