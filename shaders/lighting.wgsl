// Lighting stage: for `count` world slices from `first`, the normal (minus the density
// gradient, central differences) and the ambient occlusion, baked into an RGBA8 volume:
// xyz = normal * 0.5 + 0.5, w = occlusion. An air texel face to face with rock marches its own
// rays (shared/surface_texel): here with SURFACE_IN_LIGHTING, before this pass, in the
// occlusion stage's dispatch, with SURFACE_WITH_LATTICE (which then stores every texel beside
// rock, those it marched as lattice texels too, and this pass leaves them as they are). Any
// other takes its occlusion from the occlusion lattice
// (shaders/occlusion.wgsl, run just before over the same slices, every texel of it marched or
// filled in from the coarse lattice, by the fill pass or here as it is read, see
// `load_lattice`): a lattice texel its own value, the others the mean of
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
//#import shared/coarse_occlusion

@group(0) @binding(0) var<uniform> cfg: VolumeConfig;
@group(0) @binding(1) var density_tex: texture_3d<f32>;
@group(0) @binding(2) var occlusion_tex: texture_3d<f32>;
// @binding(3): lighting_out, in shared/lighting_out.
@group(0) @binding(4) var density_sampler: sampler;
@group(0) @binding(5) var<uniform> rays: RayDirs;
@group(0) @binding(6) var rock_blocks: texture_3d<u32>;

// The lattice texel of lattice indices x and z (clamped to the lattice) at world slice `slice`;
// with LATTICE_FILL_IN_LIGHTING, the coarse lattice's occlusion there where the occlusion
// stage left it NOT_MARCHED (what its fill pass would have stored).
fn load_lattice(x: i32, slice: i32, z: i32) -> f32 {
    let last = vec3<i32>(lattice_dims(cfg.dims)) - vec3<i32>(1);
    let at = vec3<i32>(min(x, last.x), i32(wrap_row(slice, cfg.dims.y)), min(z, last.z));
    let v = textureLoad(occlusion_tex, at, 0).x;
    if LATTICE_FILL_IN_LIGHTING && v < -1.5 {
        let end = vec3<i32>(cfg.dims) - vec3<i32>(1);
        return coarse_occlusion(vec3<i32>(lattice_coord(u32(at.x), 0, end.x), slice, lattice_coord(u32(at.z), 0, end.z)));
    }
    return v;
}

// The lattice texel at q (x, world slice, z), for shared/coarse_occlusion.
fn lattice_value(q: vec3<i32>) -> f32 {
    return textureLoad(occlusion_tex, vec3<u32>(u32(lattice_index(q.x)), wrap_row(q.y, cfg.dims.y), u32(lattice_index(q.z))), 0).x;
}

// Which of its lattice neighbours texel c averages: per axis 1 where it lies between two
// lattice texels, else 0 (the one it is on).
fn lattice_between(c: vec3<i32>) -> vec3<i32> {
    let last = vec3<i32>(cfg.dims) - vec3<i32>(1);
    return vec3<i32>(
        select(0, 1, between_lattice(c.x, 0, last.x)),
        select(0, 1, between_lattice(c.y, cfg.window_first, cfg.window_first + last.y)),
        select(0, 1, between_lattice(c.z, 0, last.z)),
    );
}

// Texel c's lattice neighbour k (bits 0, 1, 2: the side along X, Y, Z) of those it averages
// (`lattice_between(c)`): c, less or plus one on the axes it lies between.
fn lattice_neighbour(c: vec3<i32>, between: vec3<i32>, k: i32) -> vec3<i32> {
    let side = vec3<i32>(k & 1, (k >> 1) & 1, (k >> 2) & 1) * 2 - vec3<i32>(1);
    return c + side * between;
}

// The lattice texel of lattice neighbour q of a texel (`lattice_neighbour`).
fn load_neighbour(q: vec3<i32>) -> f32 {
    return load_lattice(lattice_index(q.x), q.y, lattice_index(q.z));
}

// Mean of the air lattice neighbours of air texel c; 0 when they are all rock. (`interpolate`
// sums the same values in the same order, `air_mean`.)
fn interpolated_occlusion(c: vec3<i32>) -> f32 {
    let o = lattice_between(c);
    var sum = 0.0;
    var n = 0.0;
    for (var k = 0; k < 8; k++) {
        let v = load_neighbour(lattice_neighbour(c, o, k));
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

// Stores texel c (thread `id`'s, density d, face neighbours n) as `light_texel` does, the
// values of its lattice neighbours 0 to 3 (a) and 4 to 7 (b) loaded already.
fn store_interpolated(id: vec3<u32>, c: vec3<i32>, d: f32, n: FaceNeighbours, a: vec4<f32>, b: vec4<f32>) {
    if d > 0.0 {
        store_texel(id, c, n, 0.0);
    } else if !stored_with_lattice(n) {
        store_texel(id, c, n, air_mean(a, b));
    }
}

// Lattice neighbour k (its X side left out) of the texels of a row from c0 (`interpolate`),
// at lattice X index x.
fn row_neighbour(c0: vec3<i32>, between: vec3<i32>, k: i32, x: i32) -> f32 {
    let q = lattice_neighbour(c0, between, k);
    return load_lattice(x, q.y, lattice_index(q.z));
}

// The lattice neighbours at lattice X index x of the texels of c0's row and column (Y side,
// Z side: 00, 10, 01, 11).
fn lattice_column(c0: vec3<i32>, between: vec3<i32>, x: i32) -> vec4<f32> {
    return vec4<f32>(row_neighbour(c0, between, 0, x), row_neighbour(c0, between, 2, x), row_neighbour(c0, between, 4, x), row_neighbour(c0, between, 6, x));
}

// Stores texel t (at c, density d, its row neighbours along X `left` and `right`) if it is in
// the volume, as `light_texel` does, from its lattice neighbours at the lattice X indices
// whose columns are `a` and `b` (the same where it lies on the lattice along X).
fn light_in_row(t: vec3<u32>, c: vec3<i32>, left: f32, d: f32, right: f32, a: vec4<f32>, b: vec4<f32>) {
    if t.x >= cfg.dims.x {
        return;
    }
    let dy = vec3<i32>(0, 1, 0);
    let dz = vec3<i32>(0, 0, 1);
    let n = FaceNeighbours(
        vec3<f32>(left, window_density(c - dy), window_density(c - dz)),
        vec3<f32>(right, window_density(c + dy), window_density(c + dz)),
    );
    store_interpolated(t, c, d, n, vec4<f32>(a.x, b.x, a.y, b.y), vec4<f32>(a.z, b.z, a.w, b.w));
}

// Otherwise (the texels beside rock interpolated, or marched by the occlusion stage): the
// same pass with no march list, so with no workgroup barrier (on llvmpipe a workgroup's
// vectors take turns at every barrier, and the two of the march list took about a tenth of
// the software preview's rebuild at 96 x 256 x 96 with nothing listed). A thread lights
// INTERPOLATE_TEXELS (2 or 4, shared/march_kind) texels x0 = INTERPOLATE_TEXELS id.x, x0 + 1,
// ... of its row, which share their lattice neighbours and the densities along the row: x0 is
// even, so on the lattice along X at index j = x0 / 2; x0 + 1 averages indices j and j + 1
// (or is the last texel and on j + 1), x0 + 2 is on j + 1, x0 + 3 between j + 1 and j + 2. Two
// texels load 8 lattice texels instead of 16 and 12 densities instead of 14, four 12 and 22
// instead of 32 and 28; the same values as `main`'s.
@compute @workgroup_size(VOLUME_WORKGROUP_X, VOLUME_WORKGROUP_Y, VOLUME_WORKGROUP_Z)
fn interpolate(@builtin(global_invocation_id) id: vec3<u32>) {
    let x0 = INTERPOLATE_TEXELS * id.x;
    if x0 >= cfg.dims.x || id.y >= cfg.count || id.z >= cfg.dims.z {
        return;
    }
    let t0 = vec3<u32>(x0, id.y, id.z);
    let c0 = lighting_texel(t0);
    let dx = vec3<i32>(1, 0, 0);
    // Past the last texel clamped as `window_face_neighbours` clamps (then not stored).
    let left = window_density(c0 - dx);
    let d0 = window_density(c0);
    let d1 = window_density(c0 + dx);
    let d2 = window_density(c0 + 2 * dx);
    // Vectors, not arrays: a card keeps an indexed array in memory.
    let o = lattice_between(c0);
    let j = i32(x0 / 2u);
    let a = lattice_column(c0, o, j);
    let b = lattice_column(c0, o, j + 1);
    light_in_row(t0, c0, left, d0, d1, a, a);
    let between1 = lattice_between(c0 + dx).x == 1;
    light_in_row(t0 + vec3<u32>(1u, 0u, 0u), c0 + dx, d0, d1, d2, select(b, a, between1), b);
    if INTERPOLATE_TEXELS == 4u && x0 + 2u < cfg.dims.x {
        let d3 = window_density(c0 + 3 * dx);
        let d4 = window_density(c0 + 4 * dx);
        let e = lattice_column(c0, o, j + 2);
        light_in_row(t0 + vec3<u32>(2u, 0u, 0u), c0 + 2 * dx, d1, d2, d3, b, b);
        let between3 = lattice_between(c0 + 3 * dx).x == 1;
        light_in_row(t0 + vec3<u32>(3u, 0u, 0u), c0 + 3 * dx, d2, d3, d4, select(e, b, between3), e);
    }
}
