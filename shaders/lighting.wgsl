// Lighting stage: for `count` world slices from `first`, the normal (minus the density
// gradient, central differences) and the ambient occlusion, baked into an RGBA8 volume:
// xyz = normal * 0.5 + 0.5, w = occlusion. An air texel face to face with rock (where the
// mesh's vertices and the sliding water read the occlusion, and where it changes fastest) is
// marched itself (shared/occlusion_march) when `cfg.march_surface` is set. Any other takes its
// occlusion from the occlusion lattice (shaders/occlusion.wgsl, run just before over the same
// slices): a lattice texel its own value, the others the mean of their 2, 4 or 8 lattice
// neighbours that are air (trilinear at the midpoints); rock texels get 0.

//#import shared/volume
//#import shared/lighting_out
//#import shared/occlusion_march
//#import shared/march_list

@group(0) @binding(0) var<uniform> cfg: VolumeConfig;
@group(0) @binding(1) var density_tex: texture_3d<f32>;
@group(0) @binding(2) var occlusion_tex: texture_3d<f32>;
// @binding(3): lighting_out, in shared/lighting_out.
@group(0) @binding(4) var density_sampler: sampler;
@group(0) @binding(5) var<uniform> rays: RayDirs;
@group(0) @binding(6) var<storage, read> rock_blocks: array<u32>;

// Whether one of the 6 face neighbours of texel c is rock.
fn next_to_rock(c: vec3<i32>) -> bool {
    for (var k = 0; k < 6; k++) {
        let axis = vec3<i32>(select(0, 1, k / 2 == 0), select(0, 1, k / 2 == 1), select(0, 1, k / 2 == 2));
        let o = axis * select(-1, 1, (k & 1) == 1);
        if load_window(density_tex, c + o, cfg.dims, cfg.window_first) > 0.0 {
            return true;
        }
    }
    return false;
}

// Mean of the air lattice neighbours of air texel (x, slice, z); 0 when they are all rock;
// NOT_MARCHED when one of them was not marched (away from the surface).
fn interpolated_occlusion(x: i32, slice: i32, z: i32) -> f32 {
    let last = vec3<i32>(cfg.dims) - vec3<i32>(1);
    let o = vec3<i32>(
        select(0, 1, between_lattice(x, 0, last.x)),
        select(0, 1, between_lattice(slice, cfg.window_first, cfg.window_first + last.y)),
        select(0, 1, between_lattice(z, 0, last.z)),
    );
    var sum = 0.0;
    var n = 0.0;
    var skipped = false;
    for (var c = 0; c < 8; c++) {
        let side = vec3<i32>(c & 1, (c >> 1) & 1, (c >> 2) & 1) * 2 - vec3<i32>(1);
        let q = vec3<i32>(x, slice, z) + side * o;
        let at = vec3<i32>(lattice_index(q.x), i32(wrap_row(q.y, cfg.dims.y)), lattice_index(q.z));
        let v = textureLoad(occlusion_tex, at, 0).x;
        skipped = skipped || v < -1.5;
        if v >= 0.0 {
            sum += v;
            n += 1.0;
        }
    }
    if skipped {
        return NOT_MARCHED;
    }
    return select(0.0, sum / max(n, 1.0), n > 0.0);
}

// Trilinear occlusion of the coarse lattice at air texel (x, slice, z), rock corners left out;
// 0 when every corner is rock.
fn coarse_occlusion(x: i32, slice: i32, z: i32) -> f32 {
    let last = vec3<i32>(cfg.dims) - vec3<i32>(1);
    let hi = vec3<i32>(last.x, cfg.window_first + last.y, last.z);
    let lo = vec3<i32>(0, cfg.window_first, 0);
    let t = vec3<i32>(x, slice, z);
    let c0 = vec3<i32>(
        coarse_below(t.x, lo.x, hi.x),
        coarse_below(t.y, lo.y, hi.y),
        coarse_below(t.z, lo.z, hi.z),
    );
    let c1 = vec3<i32>(
        coarse_above(t.x, lo.x, hi.x),
        coarse_above(t.y, lo.y, hi.y),
        coarse_above(t.z, lo.z, hi.z),
    );
    let span = vec3<f32>(max(c1 - c0, vec3<i32>(1)));
    let f = vec3<f32>(t - c0) / span;
    var sum = 0.0;
    var weight = 0.0;
    for (var c = 0; c < 8; c++) {
        let pick = vec3<i32>(c & 1, (c >> 1) & 1, (c >> 2) & 1);
        let q = select(c0, c1, pick == vec3<i32>(1));
        let w3 = select(vec3<f32>(1.0) - f, f, pick == vec3<i32>(1));
        let w = w3.x * w3.y * w3.z + 1e-6;
        let at = vec3<i32>(lattice_index(q.x), i32(wrap_row(q.y, cfg.dims.y)), lattice_index(q.z));
        let v = textureLoad(occlusion_tex, at, 0).x;
        if v >= 0.0 {
            sum += w * v;
            weight += w;
        }
    }
    return select(0.0, sum / max(weight, 1e-12), weight > 0.0);
}

// The normal at texel c: minus the density gradient, normalised (straight up where it is 0).
fn texel_normal(c: vec3<i32>) -> vec3<f32> {
    let g = window_gradient(density_tex, c, cfg.dims, cfg.window_first);
    let len = length(g);
    return select(vec3<f32>(0.0, 1.0, 0.0), -g / len, len > 1e-12);
}

// Stores texel c (thread id) with its occlusion.
fn store_texel(id: vec3<u32>, c: vec3<i32>, occlusion: f32) {
    let row = wrap_row(c.y, cfg.dims.y);
    store_lighting(vec3<u32>(id.x, row, id.z), cfg.dims, vec4<f32>(texel_normal(c) * 0.5 + 0.5, occlusion));
}

fn texel_of(id: vec3<u32>) -> vec3<i32> {
    return vec3<i32>(i32(id.x), cfg.first + i32(id.y), i32(id.z));
}

// Each texel interpolates its occlusion, or is listed to march it (shared/march_list); then the
// first threads march the listed texels.
@compute @workgroup_size(VOLUME_WORKGROUP_X, VOLUME_WORKGROUP_Y, VOLUME_WORKGROUP_Z)
fn main(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) local: u32) {
    march_list_begin(local);
    let id = volume_thread(group, local);
    if id.x < cfg.dims.x && id.y < cfg.count && id.z < cfg.dims.z {
        let c = texel_of(id);
        if load_window(density_tex, c, cfg.dims, cfg.window_first) > 0.0 {
            store_texel(id, c, 0.0);
        } else if cfg.march_surface == 1u && next_to_rock(c) {
            march_list_add(local);
        } else {
            var occlusion = interpolated_occlusion(c.x, c.y, c.z);
            if occlusion < -1.5 {
                occlusion = coarse_occlusion(c.x, c.y, c.z);
            }
            store_texel(id, c, occlusion);
        }
    }
    let listed = march_list_take(local);
    if listed >= 0 {
        let id = volume_thread(group, u32(listed));
        let c = texel_of(id);
        store_texel(id, c, march_occlusion(vec3<f32>(c)));
    }
}
