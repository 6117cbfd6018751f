// Mesher stage: marching cubes over `count` world cell rows from `first` (whole mesh chunks of
// `chunk_rows` rows), each row into the slot of its chunk, one dispatch for every chunk of a
// rebuild. A workgroup takes 64 cells of one row: each thread finds its cell's case from the 8
// corner densities (inside = density > 0); the cells with triangles (only surface cells, a few
// percent) are listed in workgroup memory, the workgroup reserves their vertices in its slot
// with one atomic add, and then every thread writes vertices of the listed cells in turn (one
// at a time, or a triangle's three: `VERTICES_PER_THREAD`, shared/mesher_rows), so no thread
// idles while a neighbour loops over its triangles. A vertex is interpolated on its
// cut edge, with the normal from the interpolated density gradient and the occlusion of the
// lighting volume at the edge's air corner (or, where the mesher runs beside the occlusion
// march, a code of the edge that the mesher's occlusion pass, shared/mesh_occlusion, replaces
// with that occlusion once the texels beside rock are lit: shared/mesher_occlusion). The
// slot's counter keeps the true total, so overflow past the slot's capacity is reported, never
// silent; its indirect draw's vertex count is the highest end of the vertices its workgroups
// reserved, clamped to the capacity (an atomic max: no pass after the mesher turns counters
// into draws; the draw's other fields are the host's, src/gpu/scene/build.rs `slot_draws`).
// Vertices are stored packed (shared/vertex: 16 bytes); keep the tables' layout in sync with
// mc::gpu_table.

//#import shared/volume
//#import shared/vertex
//#import shared/mesher_rows
//#import shared/mesh_edge
//#import shared/mesher_occlusion

@group(0) @binding(0) var<uniform> cfg: VolumeConfig;
@group(0) @binding(1) var density_tex: texture_3d<f32>;
@group(0) @binding(2) var<storage, read> mc_table: array<i32>;
@group(0) @binding(3) var<storage, read_write> vertices: array<PackedVertex>;
@group(0) @binding(4) var<storage, read_write> counters: array<atomic<u32>>;
// Per slot an indirect draw: vertex count, instance count, first vertex, first instance.
@group(0) @binding(5) var<storage, read_write> draw_args: array<atomic<u32>>;
// Per slot: its first vertex in `vertices` and its capacity (slots are sized by the chunks
// they held, src/gpu/scene/build.rs `fit_mesh`).
@group(0) @binding(6) var<storage, read> slot_ranges: array<vec2<u32>>;
// The lighting volume (group 1) where the vertices read it, shared/mesher_occlusion.

const TRI_STRIDE: u32 = 24u;

const WORKGROUP: u32 = 64u;

// Active cells of the workgroup (low 16 bits) and their vertices (high 16 bits): one atomic
// hands each cell its list entry and its first vertex, so entries are in vertex order.
var<workgroup> wg_packed: atomic<u32>;
// Per active cell: local index + row in the block * WORKGROUP, case, first vertex within the
// workgroup.
var<workgroup> wg_cells: array<vec3<u32>, WORKGROUP * MAX_ROWS_PER_THREAD>;
// Where the workgroup's vertices start: its slot's first vertex, and its own within the slot.
var<workgroup> wg_slot_start: u32;
var<workgroup> wg_slot_capacity: u32;
var<workgroup> wg_first: u32;

fn corner_offset(c: u32) -> vec3<i32> {
    return vec3<i32>(i32(c & 1u), i32((c >> 1u) & 1u), i32((c >> 2u) & 1u));
}

// Texel of corner c of the cell at `base`: cells never reach past the volume or the window,
// so only the row wraps.
fn corner_texel(base: vec3<i32>, c: u32) -> vec3<i32> {
    let o = corner_offset(c);
    return vec3<i32>(base.x + o.x, i32(wrap_row(base.y + o.y, cfg.dims.y)), base.z + o.z);
}

// Cell `i` of an X-Z slice (X fastest) in world cell row `row`.
fn cell_base(i: u32, row: i32) -> vec3<i32> {
    let cells_x = cfg.dims.x - 1u;
    let z = floor_div(i32(i), cells_x);
    return vec3<i32>(i32(i) - z * i32(cells_x), row, z);
}

fn gradient(c: vec3<i32>) -> vec3<f32> {
    return window_gradient(density_tex, c, cfg.dims, cfg.window_first);
}

// Density of the 4 texels (x, z), (x + 1, z), (x, z + 1), (x + 1, z + 1) of world slice
// `slice` (clamped to the window): one face of a cell.
fn face(base: vec3<i32>, slice: i32) -> vec4<f32> {
    let s = clamp(slice, cfg.window_first, cfg.window_first + i32(cfg.dims.y) - 1);
    let r = i32(wrap_row(s, cfg.dims.y));
    return vec4<f32>(
        textureLoad(density_tex, vec3<i32>(base.x, r, base.z), 0).x,
        textureLoad(density_tex, vec3<i32>(base.x + 1, r, base.z), 0).x,
        textureLoad(density_tex, vec3<i32>(base.x, r, base.z + 1), 0).x,
        textureLoad(density_tex, vec3<i32>(base.x + 1, r, base.z + 1), 0).x,
    );
}

// The marching cubes case of a cell from its bottom and top faces (corner bit c: x = c & 1,
// y = (c >> 1) & 1, z = (c >> 2) & 1).
fn cell_case(bottom: vec4<f32>, top: vec4<f32>) -> u32 {
    let b = vec4<u32>(bottom > vec4<f32>(0.0));
    let t = vec4<u32>(top > vec4<f32>(0.0));
    return b.x | (b.y << 1u) | (t.x << 2u) | (t.y << 3u) | (b.z << 4u) | (b.w << 5u) | (t.z << 6u)
        | (t.w << 7u);
}

@compute @workgroup_size(64)
fn main(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
    @builtin(workgroup_id) wid: vec3<u32>,
) {
    if lid == 0u {
        atomicStore(&wg_packed, 0u);
    }
    workgroupBarrier();
    // The workgroup's block of rows: `rows_per_thread` rows aligned to world multiples of it,
    // so a block never straddles two chunks; rows outside [first, first + count) are skipped.
    let k = cfg.rows_per_thread;
    let block = (floor_div(cfg.first, k) + i32(wid.y)) * i32(k);
    let end = cfg.first + i32(cfg.count);
    let cells = (cfg.dims.x - 1u) * (cfg.dims.z - 1u);
    let base = cell_base(min(gid.x, cells - 1u), block);
    // Each row's top face is the next row's bottom face: 4 loads per cell, not 8.
    var bottom = face(base, block);
    for (var j = 0u; j < k; j++) {
        let row = block + i32(j);
        let top = face(base, row + 1);
        var mc_case = cell_case(bottom, top);
        bottom = top;
        if gid.x >= cells || row < cfg.first || row >= end {
            mc_case = 0u;
        }
        let count = u32(mc_table[mc_case]);
        if count > 0u {
            let old = atomicAdd(&wg_packed, (count << 16u) | 1u);
            wg_cells[old & 0xffffu] = vec3<u32>(lid + j * WORKGROUP, mc_case, old >> 16u);
        }
    }
    workgroupBarrier();
    let packed = atomicLoad(&wg_packed);
    let listed = packed & 0xffffu;
    let total = packed >> 16u;
    if lid == 0u && total > 0u {
        let slot = wrap_row(floor_div(block, cfg.chunk_rows), cfg.slots);
        wg_slot_start = slot_ranges[slot].x;
        wg_slot_capacity = slot_ranges[slot].y;
        wg_first = atomicAdd(&counters[slot], total);
        atomicMax(&draw_args[slot * 4u], min(wg_first + total, wg_slot_capacity));
    }
    workgroupBarrier();

    var edge_a = array<u32, 12>(0u, 2u, 4u, 6u, 0u, 1u, 4u, 5u, 0u, 1u, 2u, 3u);
    var edge_b = array<u32, 12>(1u, 3u, 5u, 7u, 2u, 3u, 6u, 7u, 4u, 5u, 6u, 7u);
    // A thread takes VERTICES_PER_THREAD vertices at a time: one, or a triangle (three of one
    // cell, since a cell's vertices start at a multiple of three), for one search of the list.
    for (var item = lid; item * VERTICES_PER_THREAD < total; item += WORKGROUP) {
        let first = item * VERTICES_PER_THREAD;
        // The listed cell holding vertex `first`: the last entry whose first vertex is <= it.
        var lo = 0u;
        var hi = listed;
        while hi - lo > 1u {
            let mid = (lo + hi) / 2u;
            if wg_cells[mid].z <= first {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let cell = wg_cells[lo];
        let local = cell.x % WORKGROUP;
        let base = cell_base(wid.x * WORKGROUP + local, block + i32(cell.x / WORKGROUP));
        for (var v = 0u; v < VERTICES_PER_THREAD; v++) {
            let i = first + v;
            let index = wg_first + i;
            if index >= wg_slot_capacity {
                break;
            }
            let e = u32(mc_table[256u + cell.y * TRI_STRIDE + i - cell.z]);
            let a = edge_a[e];
            let b = edge_b[e];
            let ta = corner_texel(base, a);
            let tb = corner_texel(base, b);
            let fa = textureLoad(density_tex, ta, 0).x;
            let fb = textureLoad(density_tex, tb, 0).x;
            let t = clamp(fa / (fa - fb), 0.0, 1.0);
            let ca = base + corner_offset(a);
            let cb = base + corner_offset(b);
            let q = mix(vec3<f32>(ca), vec3<f32>(cb), t);
            let ga = gradient(ca);
            let g = ga + t * (gradient(cb) - ga);
            let len = length(g);
            let normal = select(vec3<f32>(0.0, 1.0, 0.0), -g / len, len > 1e-20);
            // Edges 0-3 lie along X, 4-7 along Y, 8-11 along Z, from corner a up to b.
            let code = edge_code(e / 4u, t, fa > 0.0);
            let occlusion = vertex_occlusion_byte(select(ta, tb, fa > 0.0), code);
            vertices[wg_slot_start + index] = PackedVertex(
                texel_world(q.x, q.y, q.z, cfg.voxel_size),
                pack_normal(normal) | (occlusion << 24u),
            );
        }
    }
}
