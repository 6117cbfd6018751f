// Lighting stage: for `count` world slices from `first`, the normal (minus the density
// gradient, central differences) and the ambient occlusion, baked into an RGBA8 volume:
// xyz = normal * 0.5 + 0.5, w = occlusion. An air texel face to face with rock marches its own
// rays (shared/surface_texel): here with SURFACE_IN_LIGHTING, before this pass, in the
// occlusion stage's dispatch, with SURFACE_WITH_LATTICE (this pass then leaves the texel as
// that stored it). Any other takes its occlusion from the occlusion lattice
// (shaders/occlusion.wgsl, run just before over the same slices, every texel of it marched or
// filled in from the coarse lattice): a lattice texel its own value, the others the mean of
// their 2, 4 or 8 lattice neighbours that are air (trilinear at the midpoints); rock texels
// get 0.
// Each texel loads its densities and lattice texels from the textures. (Workgroup tiles of
// them, a load or two a thread, were faster once on llvmpipe and slower on a card; with the
// march list on llvmpipe too, as of Mesa 22.3, whose workgroup loads go a lane at a time, the
// pass without them took the lighting stage at 96 x 256 x 96 from 657-673 to 599-639 ms on
// Vulkan and from 3.4-7.4 to 2.0-2.3 s on GL.)

//#import shared/volume
//#import shared/surface_texel
//#import shared/march_list

@group(0) @binding(0) var<uniform> cfg: VolumeConfig;
@group(0) @binding(1) var density_tex: texture_3d<f32>;
@group(0) @binding(2) var occlusion_tex: texture_3d<f32>;
// @binding(3): lighting_out, in shared/lighting_out.
@group(0) @binding(4) var density_sampler: sampler;
@group(0) @binding(5) var<uniform> rays: RayDirs;
@group(0) @binding(6) var rock_blocks: texture_3d<u32>;

// The lattice texel of lattice indices x and z (clamped to the lattice) at world slice `slice`.
fn load_lattice(x: i32, slice: i32, z: i32) -> f32 {
    let last = vec3<i32>(lattice_dims(cfg.dims)) - vec3<i32>(1);
    let at = vec3<i32>(min(x, last.x), i32(wrap_row(slice, cfg.dims.y)), min(z, last.z));
    return textureLoad(occlusion_tex, at, 0).x;
}

// Mean of the air lattice neighbours of air texel c; 0 when they are all rock.
fn interpolated_occlusion(c: vec3<i32>) -> f32 {
    let last = vec3<i32>(cfg.dims) - vec3<i32>(1);
    let o = vec3<i32>(
        select(0, 1, between_lattice(c.x, 0, last.x)),
        select(0, 1, between_lattice(c.y, cfg.window_first, cfg.window_first + last.y)),
        select(0, 1, between_lattice(c.z, 0, last.z)),
    );
    var sum = 0.0;
    var n = 0.0;
    for (var k = 0; k < 8; k++) {
        let side = vec3<i32>(k & 1, (k >> 1) & 1, (k >> 2) & 1) * 2 - vec3<i32>(1);
        let q = c + side * o;
        let v = load_lattice(lattice_index(q.x), q.y, lattice_index(q.z));
        if v >= 0.0 {
            sum += v;
            n += 1.0;
        }
    }
    return select(0.0, sum / max(n, 1.0), n > 0.0);
}

// Stores the lighting of thread `id`'s texel unless the texel marches itself; returns whether
// it does (with SURFACE_WITH_LATTICE the occlusion stage has stored it).
fn light_texel(id: vec3<u32>) -> bool {
    if id.x >= cfg.dims.x || id.y >= cfg.count || id.z >= cfg.dims.z {
        return false;
    }
    let c = lighting_texel(id);
    let d = window_density(c);
    let n = window_face_neighbours(c);
    if d > 0.0 {
        store_texel(id, c, n, 0.0);
    } else if marches_itself(c, d, n) {
        return true;
    } else {
        store_texel(id, c, n, interpolated_occlusion(c));
    }
    return false;
}

// With SURFACE_IN_LIGHTING: each texel interpolates its occlusion, or is listed to march it
// (shared/march_list); then the workgroup marches the listed texels.
@compute @workgroup_size(VOLUME_WORKGROUP_X, VOLUME_WORKGROUP_Y, VOLUME_WORKGROUP_Z)
fn main(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) local: u32) {
    march_list_begin(local);
    if light_texel(volume_thread(group, local)) && cfg.march_surface == SURFACE_IN_LIGHTING {
        march_list_add(local);
    }
    let items = march_list_items();
    for (var j = local; j < items; j += VOLUME_WORKGROUP_THREADS) {
        let id = volume_thread(group, march_item_texel(j));
        let c = lighting_texel(id);
        let total = march_item_done(j, march_escaped(vec3<f32>(c), march_item_lane(j), march_lanes()));
        if total >= 0 {
            store_texel(id, c, window_face_neighbours(c), f32(total) / f32(max(cfg.rays, 1u)));
        }
    }
}

// Otherwise (the texels beside rock interpolated, or marched by the occlusion stage): the
// same pass with no march list, so with no workgroup barrier. On llvmpipe a workgroup's
// vectors take turns at every barrier, and the two of the march list took about a tenth of
// the software preview's rebuild at 96 x 256 x 96 with nothing listed.
@compute @workgroup_size(VOLUME_WORKGROUP_X, VOLUME_WORKGROUP_Y, VOLUME_WORKGROUP_Z)
fn interpolate(@builtin(global_invocation_id) id: vec3<u32>) {
    _ = light_texel(id);
}
