// Occlusion stage (the lighting stage's first pass): ambient occlusion at the texels of the
// occlusion lattice (see shared/volume) as the fraction of `rays` rays in a 3D Poisson
// distribution that escape, `samples` samples each over `ray_length` texels, a hit being a
// positive density. Rays that leave the held window on Y see air. Occlusion changes over the
// ray length (about 19 texels by default), so marching one texel in eight loses no detail the
// lighting pass's interpolation cannot rebuild, and costs an eighth of the rays.
// A dispatch covers lighting slices [first, first + count) and so marches the lattice slices
// from first - 1 to first + count (clamped to the window): the ones those slices interpolate.
// Rock texels store -1 (the lighting pass leaves them out) without marching; air texels whose
// distance estimate |d| / |grad d| is well beyond the ray length store 1 (no ray could reach
// rock), which skips most of the open air.

//#import shared/volume
//#import shared/occlusion_out
//#import shared/density_sample
//#import shared/rock_blocks

struct RayDirs {
    dirs: array<vec4<f32>, 64>,
}

@group(0) @binding(0) var<uniform> cfg: VolumeConfig;
@group(0) @binding(1) var density_tex: texture_3d<f32>;
@group(0) @binding(2) var density_sampler: sampler;
@group(0) @binding(3) var<uniform> rays: RayDirs;
// @binding(4): occlusion_out, in shared/occlusion_out.
@group(0) @binding(5) var<storage, read> rock_blocks: array<u32>;


// Trilinear density at texel-space point q (x, world slice, z); air outside the held window.
fn sample_density(q: vec3<f32>) -> f32 {
    let lo = f32(cfg.window_first);
    if q.y < lo || q.y > lo + f32(cfg.dims.y - 1u) {
        return -1.0;
    }
    return sample_density_trilinear(density_tex, density_sampler, q, cfg.dims, cfg.window_first);
}

@compute @workgroup_size(4, 4, 4)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let last = vec3<i32>(cfg.dims) - vec3<i32>(1);
    let window_last = cfg.window_first + last.y;
    let lo = max(cfg.first - 4, cfg.window_first);
    let hi = min(cfg.first + i32(cfg.count) + 3, window_last);
    let n = vec3<u32>(lattice_count(0, last.x), lattice_count(lo, hi), lattice_count(0, last.z));
    if any(id >= n) {
        return;
    }
    let x = lattice_coord(id.x, 0, last.x);
    let slice = lattice_coord(id.y, lo, hi);
    let z = lattice_coord(id.z, 0, last.z);
    let c = vec3<i32>(x, slice, z);
    let d = load_window(density_tex, c, cfg.dims, cfg.window_first);
    let g = window_gradient(density_tex, c, cfg.dims, cfg.window_first);
    // Central differences span two texels, so |grad d| per texel is |g| / 2.
    let far = -d > 0.75 * length(g) * cfg.ray_length;
    // Within about NEAR_TEXELS of the surface the fine lattice is marched; further out only
    // the coarse one, the rest is left to the lighting pass to interpolate from it.
    let near = -d < 0.5 * length(g) * NEAR_TEXELS;
    let coarse = on_coarse(x, 0, last.x) && on_coarse(slice, cfg.window_first, window_last)
        && on_coarse(z, 0, last.z);
    var occlusion = select(1.0, -1.0, d > 0.0);
    if d <= 0.0 && !far && !near && !coarse {
        occlusion = NOT_MARCHED;
    } else if d <= 0.0 && !far {
        let p = vec3<f32>(f32(x), f32(slice), f32(z));
        let step = cfg.ray_length / f32(cfg.samples);
        let lo = f32(cfg.window_first);
        let hi = lo + f32(cfg.dims.y - 1u);
        var escaped = 0u;
        for (var r = 0u; r < cfg.rays; r++) {
            let ray_step = rays.dirs[r].xyz * step;
            var hit = false;
            var i = 1u;
            // Block by block: a clear block is crossed without sampling, the others sampled
            // at every step inside them.
            while i <= cfg.samples && !hit {
                let q = p + ray_step * f32(i);
                if q.y < lo || q.y > hi {
                    break;
                }
                let block = ray_block(p, ray_step, q, i);
                if block.x == 1u {
                    i = block.y;
                    continue;
                }
                let end = min(block.y, cfg.samples + 1u);
                for (; i < end; i++) {
                    if sample_density(p + ray_step * f32(i)) > 0.0 {
                        hit = true;
                        break;
                    }
                }
            }
            escaped += select(1u, 0u, hit);
        }
        occlusion = f32(escaped) / f32(max(cfg.rays, 1u));
    }
    let at = vec3<u32>(u32(lattice_index(x)), wrap_row(slice, cfg.dims.y), u32(lattice_index(z)));
    store_occlusion(at, lattice_dims(cfg.dims), occlusion);
}
