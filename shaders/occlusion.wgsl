// Occlusion stage (the lighting stage's first passes): ambient occlusion at the texels of the
// occlusion lattice (see shared/volume), the seed's ray march (shared/occlusion_march). Occlusion changes over the
// ray length (about 19 texels by default), so marching one texel in eight loses no detail the
// lighting pass's interpolation cannot rebuild, and costs an eighth of the rays.
// `main` covers lighting slices [first, first + count) and so marches the lattice slices from
// first - 4 to first + count + 3 (clamped to the window): the ones those slices interpolate
// and the coarse ones around them. Rock texels store -1 (the lighting pass leaves them out)
// without marching; air texels whose distance estimate |d| / |grad d| is well beyond the ray
// length store 1 (no ray could reach rock), which skips most of the open air. Away from the
// surface only the coarse lattice is marched: `fill`, dispatched next over the lattice slices
// from first - 1 to first + count (the ones the lighting pass reads), gives each fine texel
// left NOT_MARCHED the trilinear occlusion of the coarse texels around it, once per lattice
// texel rather than at each of the eight texels around it; or, with LATTICE_FILL_IN_LIGHTING
// (shared/march_kind), the lighting pass computes it as it reads such a texel, and `fill` is
// not dispatched.
// With SURFACE_WITH_LATTICE (shared/surface_texel) the same dispatch of `main` also marches
// the air texels face to face with rock of slices [first, first + count) and stores their
// lighting texels, which the lighting pass then leaves as they are: its workgroups after the
// lattice's take those slices' texels, so that both marches are in flight together; it also
// stores the lighting of the lattice texels it marches that are beside rock
// (`stored_with_lattice`), so that every texel beside rock is lit once it is done. Where the
// mesher ran beside it, the fill's dispatch also gives the mesh its occlusion
// (`fill_and_mesh_occlusion`).

//#import shared/volume
//#import shared/occlusion_out
//#import shared/surface_texel
//#import shared/march_list
//#import shared/coarse_occlusion
//#import shared/mesh_occlusion

@group(0) @binding(0) var<uniform> cfg: VolumeConfig;
@group(0) @binding(1) var density_tex: texture_3d<f32>;
@group(0) @binding(2) var density_sampler: sampler;
// @binding(3): lighting_out, in shared/lighting_out (shared/surface_texel).
// @binding(4): occlusion_out, in shared/occlusion_out.
@group(0) @binding(5) var rock_blocks: texture_3d<u32>;
@group(0) @binding(6) var<uniform> rays: RayDirs;

// Lattice slices below and above the dispatch's slices that `main` and `fill` cover. Keep in
// sync with src/gpu/scene/encode.rs.
const MARCH_MARGIN: i32 = 4;
const FILL_MARGIN: i32 = 1;

// The lattice slices from first - margin to first + count - 1 + margin (clamped to the
// window) of a dispatch over them, and how many lattice texels it covers along X, slices, Z.
struct LatticeSpan {
    lo: i32,
    hi: i32,
    texels: vec3<u32>,
}

fn lattice_span(margin: i32) -> LatticeSpan {
    let last = vec3<i32>(cfg.dims) - vec3<i32>(1);
    let lo = max(cfg.first - margin, cfg.window_first);
    let hi = min(cfg.first + i32(cfg.count) - 1 + margin, cfg.window_first + last.y);
    return LatticeSpan(lo, hi, vec3<u32>(lattice_count(0, last.x), lattice_count(lo, hi), lattice_count(0, last.z)));
}

// Lattice texel `id` of a dispatch over the lattice slices of `lattice_span(margin)`: its
// texel (x, world slice, z); .w = 1 where id is one.
fn lattice_texel(id: vec3<u32>, margin: i32) -> vec4<i32> {
    let last = vec3<i32>(cfg.dims) - vec3<i32>(1);
    let span = lattice_span(margin);
    let c = vec3<i32>(lattice_coord(id.x, 0, last.x), lattice_coord(id.y, span.lo, span.hi), lattice_coord(id.z, 0, last.z));
    return vec4<i32>(c, select(0, 1, all(id < span.texels)));
}

// Where lattice texel c (x, world slice, z) lives in the lattice's texture.
fn lattice_at(c: vec3<i32>) -> vec3<u32> {
    return vec3<u32>(u32(lattice_index(c.x)), wrap_row(c.y, cfg.dims.y), u32(lattice_index(c.z)));
}

fn store_lattice(c: vec3<i32>, occlusion: f32) {
    store_occlusion(lattice_at(c), lattice_dims(cfg.dims), occlusion);
}

// Workgroups that cover `texels` (X, slices, Z).
fn workgroups_of(texels: vec3<u32>) -> vec3<u32> {
    let size = vec3<u32>(VOLUME_WORKGROUP_X, VOLUME_WORKGROUP_Y, VOLUME_WORKGROUP_Z);
    return (texels + size - vec3<u32>(1u)) / size;
}

// Workgroup g of a grid of n, counted along X, then Y, then Z.
fn grid_group(g: u32, n: vec3<u32>) -> vec3<u32> {
    return vec3<u32>(g % n.x, (g / n.x) % n.y, g / (n.x * n.y));
}

// Lists thread `local`'s lattice texel of lattice workgroup `group` if it marches; stores it
// if it needs no rays.
fn list_lattice_texel(group: vec3<u32>, local: u32) {
    let t = lattice_texel(volume_thread(group, local), MARCH_MARGIN);
    if t.w == 1 {
        let c = t.xyz;
        let d = load_window(density_tex, c, cfg.dims, cfg.window_first);
        let g = window_gradient(density_tex, c, cfg.dims, cfg.window_first);
        if d > 0.0 {
            store_lattice(c, -1.0);
        } else if beyond_rays(d, g) {
            store_lattice(c, 1.0);
        } else if !lattice_marched(d, g, c) {
            store_lattice(c, NOT_MARCHED);
        } else {
            march_list_add(local);
        }
    }
}

// Lists thread `local`'s texel of workgroup `group` of a dispatch over the lighting slices if
// it is an air texel beside rock that marches itself (shared/surface_texel).
fn list_surface_texel(group: vec3<u32>, local: u32) {
    let id = volume_thread(group, local);
    if id.x < cfg.dims.x && id.y < cfg.count && id.z < cfg.dims.z {
        let c = lighting_texel(id);
        let d = window_density(c);
        if d <= 0.0 && marches_itself(c, d, window_face_neighbours(c)) {
            march_list_add(local);
        }
    }
}

// The dispatch's workgroups, counted along X then Y, are first the lattice's (over the lattice
// slices of `lattice_span(MARCH_MARGIN)`), then with SURFACE_WITH_LATTICE the lighting
// slices'. Each of its texels stores what needs no rays or is listed to march them
// (shared/march_list); then the workgroup marches the listed texels.
@compute @workgroup_size(VOLUME_WORKGROUP_X, VOLUME_WORKGROUP_Y, VOLUME_WORKGROUP_Z)
fn main(
    @builtin(workgroup_id) id: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    march_list_begin(local);
    let g = id.x + id.y * groups.x;
    let lattice = workgroups_of(lattice_span(MARCH_MARGIN).texels);
    let lattice_groups = lattice.x * lattice.y * lattice.z;
    // Without the texels beside rock (compiled out), every workgroup is the lattice's.
    let on_lattice = !MARCH_SURFACE_WITH_LATTICE || g < lattice_groups;
    let surface = vec3<u32>(cfg.dims.x, cfg.count, cfg.dims.z);
    let group = select(grid_group(g - lattice_groups, workgroups_of(surface)), grid_group(g, lattice), on_lattice);
    if on_lattice {
        list_lattice_texel(group, local);
    } else if cfg.march_surface == SURFACE_WITH_LATTICE {
        list_surface_texel(group, local);
    }
    let items = march_list_items();
    for (var j = local; j < items; j += VOLUME_WORKGROUP_THREADS) {
        let texel = volume_thread(group, march_item_texel(j));
        let c = select(lighting_texel(texel), lattice_texel(texel, MARCH_MARGIN).xyz, on_lattice);
        let total = march_item_done(j, march_escaped(vec3<f32>(c), march_item_lane(j), march_lanes()));
        if total >= 0 {
            let occlusion = f32(total) / f32(max(cfg.rays, 1u));
            if on_lattice {
                store_lattice(c, occlusion);
                store_surface_lattice_texel(c, occlusion);
            } else {
                store_texel(texel, c, window_face_neighbours(c), occlusion);
            }
        }
    }
}

// Stores the lighting texel of lattice texel c, just marched to `occlusion`, where it is in
// the dispatch's lighting slices and beside rock (`stored_with_lattice`, shared/surface_texel).
fn store_surface_lattice_texel(c: vec3<i32>, occlusion: f32) {
    if !MARCH_SURFACE_WITH_LATTICE || c.y < cfg.first || c.y >= cfg.first + i32(cfg.count) {
        return;
    }
    let n = window_face_neighbours(c);
    if stored_with_lattice(n) {
        store_texel(vec3<u32>(u32(c.x), 0u, u32(c.z)), c, n, air_mean(vec4<f32>(occlusion), vec4<f32>(occlusion)));
    }
}

// The lattice texel at q, for shared/coarse_occlusion.
fn lattice_value(q: vec3<i32>) -> f32 {
    return load_occlusion(lattice_at(q), lattice_dims(cfg.dims));
}

// After `main`: the fine lattice texels it left NOT_MARCHED get the coarse lattice's
// occlusion. Only texels off the coarse lattice are written, only coarse ones read.
@compute @workgroup_size(VOLUME_WORKGROUP_X, VOLUME_WORKGROUP_Y, VOLUME_WORKGROUP_Z)
fn fill(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) local: u32) {
    fill_texel(group, local);
}

// Thread `local` of workgroup `group` of the fill.
fn fill_texel(group: vec3<u32>, local: u32) {
    let t = lattice_texel(volume_thread(group, local), FILL_MARGIN);
    if t.w == 1 {
        let c = t.xyz;
        if load_occlusion(lattice_at(c), lattice_dims(cfg.dims)) < -1.5 {
            store_lattice(c, coarse_occlusion(c));
        }
    }
}

// Where the mesher ran beside this stage's march with SURFACE_WITH_LATTICE: the mesher's
// occlusion pass (shared/mesh_occlusion) in the fill's dispatch, whose workgroups after the
// fill's take the vertices of the chunks of mesher config `mesh_cfg`. It reads only the
// texels beside rock, all stored by `main` (`stored_with_lattice`), so it needs not wait for
// the lighting pass, and the two passes wait for `main` together. The fill's bindings (group 0)
// then hold no lighting volume to write (a stand-in), since this one reads it (group 2).
@group(1) @binding(0) var<uniform> mesh_cfg: VolumeConfig;
@group(1) @binding(3) var<storage, read_write> vertices: array<PackedVertex>;
@group(1) @binding(4) var<storage, read_write> counters: array<u32>;
@group(1) @binding(6) var<storage, read> slot_ranges: array<vec2<u32>>;
@group(2) @binding(0) var lighting_tex: texture_3d<f32>;

@compute @workgroup_size(VOLUME_WORKGROUP_X, VOLUME_WORKGROUP_Y, VOLUME_WORKGROUP_Z)
fn fill_and_mesh_occlusion(
    @builtin(workgroup_id) id: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    let g = id.x + id.y * groups.x;
    let lattice = workgroups_of(lattice_span(FILL_MARGIN).texels);
    let fill_groups = lattice.x * lattice.y * lattice.z;
    if g < fill_groups {
        fill_texel(grid_group(g, lattice), local);
    } else {
        store_vertex_occlusion(mesh_cfg, g - fill_groups, local, VOLUME_WORKGROUP_THREADS);
    }
}
