// Occlusion stage (the lighting stage's first pass): ambient occlusion at the texels of the
// occlusion lattice (see shared/volume), the seed's ray march (shared/occlusion_march). Occlusion changes over the
// ray length (about 19 texels by default), so marching one texel in eight loses no detail the
// lighting pass's interpolation cannot rebuild, and costs an eighth of the rays.
// A dispatch covers lighting slices [first, first + count) and so marches the lattice slices
// from first - 1 to first + count (clamped to the window): the ones those slices interpolate.
// Rock texels store -1 (the lighting pass leaves them out) without marching; air texels whose
// distance estimate |d| / |grad d| is well beyond the ray length store 1 (no ray could reach
// rock), which skips most of the open air.

//#import shared/volume
//#import shared/occlusion_out
//#import shared/occlusion_march
//#import shared/march_list

@group(0) @binding(0) var<uniform> cfg: VolumeConfig;
@group(0) @binding(1) var density_tex: texture_3d<f32>;
@group(0) @binding(2) var density_sampler: sampler;
@group(0) @binding(3) var<uniform> rays: RayDirs;
// @binding(4): occlusion_out, in shared/occlusion_out.
@group(0) @binding(5) var<storage, read> rock_blocks: array<u32>;

// Lattice texel `id` of this dispatch: its texel (x, world slice, z); .w = 1 where id is one.
fn lattice_texel(id: vec3<u32>) -> vec4<i32> {
    let last = vec3<i32>(cfg.dims) - vec3<i32>(1);
    let window_last = cfg.window_first + last.y;
    let lo = max(cfg.first - 4, cfg.window_first);
    let hi = min(cfg.first + i32(cfg.count) + 3, window_last);
    let n = vec3<u32>(lattice_count(0, last.x), lattice_count(lo, hi), lattice_count(0, last.z));
    let c = vec3<i32>(lattice_coord(id.x, 0, last.x), lattice_coord(id.y, lo, hi), lattice_coord(id.z, 0, last.z));
    return vec4<i32>(c, select(0, 1, all(id < n)));
}

fn store_lattice(c: vec3<i32>, occlusion: f32) {
    let at = vec3<u32>(u32(lattice_index(c.x)), wrap_row(c.y, cfg.dims.y), u32(lattice_index(c.z)));
    store_occlusion(at, lattice_dims(cfg.dims), occlusion);
}

// Each lattice texel stores what needs no rays, or is listed to march them (shared/march_list);
// then the first threads march the listed texels.
@compute @workgroup_size(VOLUME_WORKGROUP_X, VOLUME_WORKGROUP_Y, VOLUME_WORKGROUP_Z)
fn main(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) local: u32) {
    march_list_begin(local);
    let t = lattice_texel(volume_thread(group, local));
    if t.w == 1 {
        let c = t.xyz;
        let last = vec3<i32>(cfg.dims) - vec3<i32>(1);
        let window_last = cfg.window_first + last.y;
        let d = load_window(density_tex, c, cfg.dims, cfg.window_first);
        let g = window_gradient(density_tex, c, cfg.dims, cfg.window_first);
        // Central differences span two texels, so |grad d| per texel is |g| / 2.
        let far = -d > 0.75 * length(g) * cfg.ray_length;
        // Within about NEAR_TEXELS of the surface the fine lattice is marched; further out
        // only the coarse one, the rest is left to the lighting pass to interpolate from it.
        let near = -d < 0.5 * length(g) * NEAR_TEXELS;
        let coarse = on_coarse(c.x, 0, last.x) && on_coarse(c.y, cfg.window_first, window_last)
            && on_coarse(c.z, 0, last.z);
        if d > 0.0 {
            store_lattice(c, -1.0);
        } else if far {
            store_lattice(c, 1.0);
        } else if !near && !coarse {
            store_lattice(c, NOT_MARCHED);
        } else {
            march_list_add(local);
        }
    }
    let listed = march_list_take(local);
    if listed >= 0 {
        let c = lattice_texel(volume_thread(group, u32(listed))).xyz;
        store_lattice(c, march_occlusion(vec3<f32>(c)));
    }
}
