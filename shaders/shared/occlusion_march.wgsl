// The seed's ambient occlusion at one texel: the fraction of `cfg.rays` rays in a 3D Poisson
// distribution that escape, `cfg.samples` samples each over `cfg.ray_length` texels, a hit being
// a positive density. Rays that leave the held window on Y see air. A ray crosses a block clear
// of rock (shared/rock_blocks) without sampling it: the same hits as sampling every step. The
// occlusion stage marches the lattice with it, and the air texels next to rock are marched with
// it too (shared/surface_texel).
// The importing stage declares `cfg: VolumeConfig`, `density_tex`, `density_sampler`,
// `rays: RayDirs` and `rock_blocks`.
//
// Three marches give the same counts (every sample in a clear block is air), at different
// costs: MARCH_BLOCK_EXITS takes one sample at a time and crosses a clear block in one step
// (a lookup per block entered); MARCH_BATCHES takes MARCH_BATCH samples of a ray at once and
// looks up no block, so the samples' loads are in flight together rather than one after the
// other; MARCH_BATCHES_SKIPPING_BLOCKS looks up the blocks of a batch's samples at once and
// takes only the samples in blocks that may hold rock. The pipeline picks one (`MARCH`, a
// constant of shared/march_kind, which the host replaces; `gpu::OcclusionMarch` in
// src/gpu/stages.rs says which is fastest where).

//#import shared/march_kind

const MARCH_BLOCK_EXITS: u32 = 0u;
const MARCH_BATCHES: u32 = 1u;
const MARCH_BATCHES_SKIPPING_BLOCKS: u32 = 2u;

// Samples of a ray the batched marches take at once.
const MARCH_BATCH: u32 = 4u;

//#import shared/density_sample
//#import shared/rock_blocks

struct RayDirs {
    dirs: array<vec4<f32>, 64>,
}

// Texel-space y of the held window's lowest and highest world slice.
fn window_rows() -> vec2<f32> {
    let lo = f32(cfg.window_first);
    return vec2<f32>(lo, lo + f32(cfg.dims.y - 1u));
}

// Ray r's step from one sample to the next, in texels.
fn ray_step_of(r: u32) -> vec3<f32> {
    return rays.dirs[min(r, 63u)].xyz * (cfg.ray_length / f32(cfg.samples));
}

// Trilinear density at texel-space point q (x, world slice, z); air outside the held window.
fn sample_density(q: vec3<f32>) -> f32 {
    let rows = window_rows();
    if q.y < rows.x || q.y > rows.y {
        return -1.0;
    }
    return sample_density_trilinear(density_tex, density_sampler, q, cfg.dims, cfg.window_first);
}

// Whether an air texel of density d and central-difference gradient g (spanning two texels,
// so |grad d| per texel is |g| / 2) is, by the distance estimate, beyond the reach of every
// ray: its occlusion is 1.
fn beyond_rays(d: f32, g: vec3<f32>) -> bool {
    return -d > 0.75 * length(g) * cfg.ray_length;
}

// Whether the occlusion stage marches the air lattice texel c (x, world slice, z) of density d
// and gradient g that is not beyond the rays: within about NEAR_TEXELS of the surface every
// lattice texel is marched, further out only the coarse lattice's (the lighting pass
// interpolates the rest). The lighting pass takes such a texel's value where it would march
// the texel itself.
fn lattice_marched(d: f32, g: vec3<f32>, c: vec3<i32>) -> bool {
    let last = vec3<i32>(cfg.dims) - vec3<i32>(1);
    let near = -d < 0.5 * length(g) * NEAR_TEXELS;
    let coarse = on_coarse(c.x, 0, last.x) && on_coarse(c.y, cfg.window_first, cfg.window_first + last.y)
        && on_coarse(c.z, 0, last.z);
    return near || coarse;
}

// How many of the rays `first_ray`, `first_ray + ray_stride`, ... (of `cfg.rays`) escape from
// texel-space point p (an air texel): the whole march of a texel with (0, 1), or one thread's
// share of it where several threads march a texel together (shared/march_list), by the
// pipeline's march. The rays are marched one after the other in a single loop, each pass of
// which takes one step of the ray at hand. Threads that march side by side in a warp (or a CPU
// adapter's vector) then wait only for the longest total of all rays among them, not for the
// longest ray of each in turn.
fn march_escaped(p: vec3<f32>, first_ray: u32, ray_stride: u32) -> u32 {
    if MARCH == MARCH_BLOCK_EXITS {
        return march_block_exits(p, first_ray, ray_stride);
    }
    return march_batches(p, first_ray, ray_stride);
}

// MARCH_BLOCK_EXITS: a step is a clear block crossed, or one sample (with a look at its block
// first where it enters one).
fn march_block_exits(p: vec3<f32>, first_ray: u32, ray_stride: u32) -> u32 {
    let rows = window_rows();
    var escaped = 0u;
    var r = first_ray;
    var ray_step = ray_step_of(r);
    // The ray's next sample, and the first one past the rock block it is in (samples before
    // `end` are taken without looking the block up again).
    var i = 1u;
    var end = 0u;
    while r < cfg.rays {
        var done = i > cfg.samples;
        var hit = false;
        if !done {
            let q = p + ray_step * f32(i);
            if q.y < rows.x || q.y > rows.y {
                done = true;
            } else {
                if i >= end {
                    let block = ray_block(p, ray_step, q, i);
                    end = select(block.y, 0u, block.x == 1u);
                    i = select(i, block.y, block.x == 1u);
                }
                if i < end {
                    hit = sample_density(q) > 0.0;
                    done = hit;
                    i++;
                }
            }
        }
        if done {
            escaped += select(1u, 0u, hit);
            r += ray_stride;
            ray_step = ray_step_of(r);
            i = 1u;
            end = 0u;
        }
    }
    return escaped;
}

// MARCH_BATCHES and MARCH_BATCHES_SKIPPING_BLOCKS: a step is MARCH_BATCH samples of the ray
// at hand, taken at once (past the ray's end or the window they count as air); the ray ends at
// the first batch with a hit. Skipping blocks, a sample is taken only where its block may hold
// rock (the lookups, independent of each other, are in flight together too).
fn march_batches(p: vec3<f32>, first_ray: u32, ray_stride: u32) -> u32 {
    let rows = window_rows();
    var escaped = 0u;
    var r = first_ray;
    var ray_step = ray_step_of(r);
    var i = 1u;
    while r < cfg.rays {
        var out = false;
        var hit = false;
        // Bitwise rather than short-circuit: no sample waits on the one before.
        for (var k = 0u; k < MARCH_BATCH; k++) {
            let q = p + ray_step * f32(i + k);
            let inside = i + k <= cfg.samples && q.y >= rows.x && q.y <= rows.y;
            out = out | !inside;
            if MARCH == MARCH_BATCHES_SKIPPING_BLOCKS {
                if inside && sample_may_see_rock(q) {
                    let d = sample_density_trilinear(density_tex, density_sampler, q, cfg.dims, cfg.window_first);
                    hit = hit | (d > 0.0);
                }
            } else {
                // Every sample taken, those not to count too: cheaper than a branch.
                let d = sample_density_trilinear(density_tex, density_sampler, q, cfg.dims, cfg.window_first);
                hit = hit | (inside & d > 0.0);
            }
        }
        i += MARCH_BATCH;
        if hit || out || i > cfg.samples {
            escaped += select(1u, 0u, hit);
            r += ray_stride;
            ray_step = ray_step_of(r);
            i = 1u;
        }
    }
    return escaped;
}
