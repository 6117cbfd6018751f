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

@group(0) @binding(0) var<uniform> cfg: VolumeConfig;
@group(0) @binding(1) var density_tex: texture_3d<f32>;
@group(0) @binding(2) var density_sampler: sampler;
@group(0) @binding(3) var<uniform> rays: RayDirs;
// @binding(4): occlusion_out, in shared/occlusion_out.
@group(0) @binding(5) var<storage, read> rock_blocks: array<u32>;

@compute @workgroup_size(VOLUME_WORKGROUP_X, VOLUME_WORKGROUP_Y, VOLUME_WORKGROUP_Z)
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
        occlusion = march_occlusion(vec3<f32>(f32(x), f32(slice), f32(z)));
    }
    let at = vec3<u32>(u32(lattice_index(x)), wrap_row(slice, cfg.dims.y), u32(lattice_index(z)));
    store_occlusion(at, lattice_dims(cfg.dims), occlusion);
}
