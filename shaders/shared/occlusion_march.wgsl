// The seed's ambient occlusion at one texel: the fraction of `cfg.rays` rays in a 3D Poisson
// distribution that escape, `cfg.samples` samples each over `cfg.ray_length` texels, a hit being
// a positive density. Rays that leave the held window on Y see air. A ray crosses a block clear
// of rock (shared/rock_blocks) without sampling it: the same hits as sampling every step. The
// occlusion stage marches the lattice with it, the lighting stage the air texels next to rock.
// The importing stage declares `cfg: VolumeConfig`, `density_tex`, `density_sampler`,
// `rays: RayDirs` and `rock_blocks`.

//#import shared/density_sample
//#import shared/rock_blocks

struct RayDirs {
    dirs: array<vec4<f32>, 64>,
}

// Trilinear density at texel-space point q (x, world slice, z); air outside the held window.
fn sample_density(q: vec3<f32>) -> f32 {
    let lo = f32(cfg.window_first);
    if q.y < lo || q.y > lo + f32(cfg.dims.y - 1u) {
        return -1.0;
    }
    return sample_density_trilinear(density_tex, density_sampler, q, cfg.dims, cfg.window_first);
}

// The occlusion at texel-space point p (an air texel).
fn march_occlusion(p: vec3<f32>) -> f32 {
    let step = cfg.ray_length / f32(cfg.samples);
    let lo = f32(cfg.window_first);
    let hi = lo + f32(cfg.dims.y - 1u);
    var escaped = 0u;
    for (var r = 0u; r < cfg.rays; r++) {
        let ray_step = rays.dirs[r].xyz * step;
        var hit = false;
        var i = 1u;
        // Block by block: a clear block is crossed without sampling, the others sampled at
        // every step inside them.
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
    return f32(escaped) / f32(max(cfg.rays, 1u));
}
