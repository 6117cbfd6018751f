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
// With LIGHTING_TILES (CPU adapters) a workgroup first loads the density and lattice texels its
// texels read into workgroup memory, a load or two per thread, where each texel would otherwise
// load 7 to 15: texture loads are what the pass spends its time on there. A GPU's texture
// cache does that better, without the barrier (`StageTuning::lighting_tiles`).

//#import shared/volume
//#import shared/surface_texel
//#import shared/march_list

@group(0) @binding(0) var<uniform> cfg: VolumeConfig;
@group(0) @binding(1) var density_tex: texture_3d<f32>;
@group(0) @binding(2) var occlusion_tex: texture_3d<f32>;
// @binding(3): lighting_out, in shared/lighting_out.
@group(0) @binding(4) var density_sampler: sampler;
@group(0) @binding(5) var<uniform> rays: RayDirs;
@group(0) @binding(6) var<storage, read> rock_blocks: array<u32>;

// The density texels of a workgroup's texels and their face neighbours: a box one texel
// wider on each side, texel (x, world slice, z) = load_window of it (clamped as it clamps).
const DENSITY_TILE_X: u32 = VOLUME_WORKGROUP_X + 2u;
const DENSITY_TILE_Y: u32 = VOLUME_WORKGROUP_Y + 2u;
const DENSITY_TILE_Z: u32 = VOLUME_WORKGROUP_Z + 2u;
const DENSITY_TILE: u32 = DENSITY_TILE_X * DENSITY_TILE_Y * DENSITY_TILE_Z;
var<workgroup> density_tile: array<f32, DENSITY_TILE>;

// The lattice texels a workgroup's texels interpolate: along X and Z the lattice indices of
// texels origin to origin + size (the workgroup's origin is even there), along Y the world
// slices from 1 below to 1 above.
const LATTICE_TILE_X: u32 = VOLUME_WORKGROUP_X / 2u + 1u;
const LATTICE_TILE_Y: u32 = VOLUME_WORKGROUP_Y + 2u;
const LATTICE_TILE_Z: u32 = VOLUME_WORKGROUP_Z / 2u + 1u;
const LATTICE_TILE: u32 = LATTICE_TILE_X * LATTICE_TILE_Y * LATTICE_TILE_Z;
var<workgroup> lattice_tile: array<f32, LATTICE_TILE>;

// Texel (x, world slice, z) of workgroup `group`'s first thread.
fn group_origin(group: vec3<u32>) -> vec3<i32> {
    let o = vec3<i32>(group * vec3<u32>(VOLUME_WORKGROUP_X, VOLUME_WORKGROUP_Y, VOLUME_WORKGROUP_Z));
    return vec3<i32>(o.x, cfg.first + o.y, o.z);
}

// Fills both tiles of the workgroup at `origin` (every thread calls it; a barrier must follow).
fn load_tiles(origin: vec3<i32>, local: u32) {
    for (var t = local; t < DENSITY_TILE; t += VOLUME_WORKGROUP_THREADS) {
        let o = vec3<i32>(
            i32(t % DENSITY_TILE_X),
            i32((t / DENSITY_TILE_X) % DENSITY_TILE_Y),
            i32(t / (DENSITY_TILE_X * DENSITY_TILE_Y)),
        );
        density_tile[t] = window_density(origin - vec3<i32>(1) + o);
    }
    for (var t = local; t < LATTICE_TILE; t += VOLUME_WORKGROUP_THREADS) {
        let x = lattice_index(origin.x) + i32(t % LATTICE_TILE_X);
        let slice = origin.y - 1 + i32((t / LATTICE_TILE_X) % LATTICE_TILE_Y);
        let z = lattice_index(origin.z) + i32(t / (LATTICE_TILE_X * LATTICE_TILE_Y));
        lattice_tile[t] = load_lattice(x, slice, z);
    }
}

// The lattice texel of lattice indices x and z (clamped to the lattice) at world slice `slice`.
fn load_lattice(x: i32, slice: i32, z: i32) -> f32 {
    let last = vec3<i32>(lattice_dims(cfg.dims)) - vec3<i32>(1);
    let at = vec3<i32>(min(x, last.x), i32(wrap_row(slice, cfg.dims.y)), min(z, last.z));
    return textureLoad(occlusion_tex, at, 0).x;
}

// The density at texel c of the workgroup at `origin` or a face neighbour of one of its texels:
// from the tile, or without tiles (LIGHTING_TILES, shared/march_kind) from the texture.
fn tile_density(origin: vec3<i32>, c: vec3<i32>) -> f32 {
    if !LIGHTING_TILES {
        return window_density(c);
    }
    let t = vec3<u32>(c - origin + vec3<i32>(1));
    return density_tile[(t.z * DENSITY_TILE_Y + t.y) * DENSITY_TILE_X + t.x];
}

// The lattice texel at lattice point q (x, world slice, z) that a texel of the workgroup at
// `origin` interpolates.
fn tile_lattice(origin: vec3<i32>, q: vec3<i32>) -> f32 {
    if !LIGHTING_TILES {
        return load_lattice(lattice_index(q.x), q.y, lattice_index(q.z));
    }
    let t = vec3<u32>(
        u32(lattice_index(q.x) - lattice_index(origin.x)),
        u32(q.y - origin.y + 1),
        u32(lattice_index(q.z) - lattice_index(origin.z)),
    );
    return lattice_tile[(t.z * LATTICE_TILE_Y + t.y) * LATTICE_TILE_X + t.x];
}

// The densities of the 6 face neighbours of texel c, from the workgroup's tile (or without
// tiles from the texture).
fn face_neighbours(origin: vec3<i32>, c: vec3<i32>) -> FaceNeighbours {
    if !LIGHTING_TILES {
        return window_face_neighbours(c);
    }
    let dx = vec3<i32>(1, 0, 0);
    let dy = vec3<i32>(0, 1, 0);
    let dz = vec3<i32>(0, 0, 1);
    return FaceNeighbours(
        vec3<f32>(tile_density(origin, c - dx), tile_density(origin, c - dy), tile_density(origin, c - dz)),
        vec3<f32>(tile_density(origin, c + dx), tile_density(origin, c + dy), tile_density(origin, c + dz)),
    );
}

// Mean of the air lattice neighbours of air texel c; 0 when they are all rock.
fn interpolated_occlusion(origin: vec3<i32>, c: vec3<i32>) -> f32 {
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
        let v = tile_lattice(origin, c + side * o);
        if v >= 0.0 {
            sum += v;
            n += 1.0;
        }
    }
    return select(0.0, sum / max(n, 1.0), n > 0.0);
}

// The tiles are loaded; each texel interpolates its occlusion, or is listed to march it
// (shared/march_list); then the workgroup marches the listed texels.
@compute @workgroup_size(VOLUME_WORKGROUP_X, VOLUME_WORKGROUP_Y, VOLUME_WORKGROUP_Z)
fn main(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) local: u32) {
    let origin = group_origin(group);
    if LIGHTING_TILES {
        load_tiles(origin, local);
    }
    // Its barrier also makes the tiles visible to the whole workgroup.
    march_list_begin(local);
    let id = volume_thread(group, local);
    if id.x < cfg.dims.x && id.y < cfg.count && id.z < cfg.dims.z {
        let c = lighting_texel(id);
        let d = tile_density(origin, c);
        let n = face_neighbours(origin, c);
        if d > 0.0 {
            store_texel(id, c, n, 0.0);
        } else if marches_itself(c, d, n) {
            // With SURFACE_WITH_LATTICE the occlusion stage has stored it.
            if cfg.march_surface == SURFACE_IN_LIGHTING {
                march_list_add(local);
            }
        } else {
            store_texel(id, c, n, interpolated_occlusion(origin, c));
        }
    }
    let items = march_list_items();
    for (var j = local; j < items; j += VOLUME_WORKGROUP_THREADS) {
        let id = volume_thread(group, march_item_texel(j));
        let c = lighting_texel(id);
        let total = march_item_done(j, march_escaped(vec3<f32>(c), march_item_lane(j), march_lanes()));
        if total >= 0 {
            store_texel(id, c, face_neighbours(origin, c), f32(total) / f32(max(cfg.rays, 1u)));
        }
    }
}
