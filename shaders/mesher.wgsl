// Mesher stage: marching cubes over `count` world cell rows from `first` (whole mesh chunks of
// `chunk_rows` rows), each row into the slot of its chunk. One thread per cell, one dispatch
// for every chunk of a rebuild: the case from the 8 corner densities (inside = density > 0);
// a cell with triangles reserves space in the slot with one atomic add (only surface cells,
// a few percent, do), then writes its triangles: positions interpolated on the cut edges,
// normals from the interpolated density gradient, occlusion from the lighting volume at the
// edge's air corner. The slot's counter keeps the true total, so overflow past
// `vertex_capacity` is reported, never silent. `finalize` turns counters into indirect draws.
// Keep Vertex in sync with src/gpu/mc.rs and the tables' layout with mc::gpu_table.

//#import shared/volume

struct Vertex {
    position: vec3<f32>,
    occlusion: f32,
    normal: vec3<f32>,
    pad: f32,
}

@group(0) @binding(0) var<uniform> cfg: VolumeConfig;
@group(0) @binding(1) var density_tex: texture_3d<f32>;
@group(0) @binding(2) var lighting_tex: texture_3d<f32>;
@group(0) @binding(3) var<storage, read> mc_table: array<i32>;
@group(0) @binding(4) var<storage, read_write> vertices: array<Vertex>;
@group(0) @binding(5) var<storage, read_write> counters: array<atomic<u32>>;
@group(0) @binding(6) var<storage, read_write> draw_args: array<u32>;

const TRI_STRIDE: u32 = 24u;

fn corner_offset(c: u32) -> vec3<i32> {
    return vec3<i32>(i32(c & 1u), i32((c >> 1u) & 1u), i32((c >> 2u) & 1u));
}

fn load(c: vec3<i32>) -> f32 {
    return load_window(density_tex, c, cfg.dims, cfg.window_first);
}

fn gradient(c: vec3<i32>) -> vec3<f32> {
    return window_gradient(density_tex, c, cfg.dims, cfg.window_first);
}

fn occlusion_at(c: vec3<i32>) -> f32 {
    let t = vec3<i32>(c.x, i32(wrap_row(c.y, cfg.dims.y)), c.z);
    return textureLoad(lighting_tex, t, 0).w;
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    var edge_a = array<u32, 12>(0u, 2u, 4u, 6u, 0u, 1u, 4u, 5u, 0u, 1u, 2u, 3u);
    var edge_b = array<u32, 12>(1u, 3u, 5u, 7u, 2u, 3u, 6u, 7u, 4u, 5u, 6u, 7u);
    let cells_x = cfg.dims.x - 1u;
    let cells_z = cfg.dims.z - 1u;
    let valid = gid.x < cells_x * cells_z && gid.y < cfg.count;
    let base = vec3<i32>(i32(gid.x % cells_x), cfg.first + i32(gid.y), i32(gid.x / max(cells_x, 1u)));
    var f: array<f32, 8>;
    var mc_case = 0u;
    if valid {
        for (var c = 0u; c < 8u; c++) {
            f[c] = load(base + corner_offset(c));
            mc_case |= select(0u, 1u << c, f[c] > 0.0);
        }
    }
    let count = select(0u, u32(mc_table[mc_case]), valid);
    if count == 0u {
        return;
    }
    let slot = wrap_row(floor_div(base.y, cfg.chunk_rows), cfg.slots);
    let first_vertex = atomicAdd(&counters[slot], count);

    for (var k = 0u; k < count; k++) {
        let index = first_vertex + k;
        if index >= cfg.vertex_capacity {
            break;
        }
        let e = u32(mc_table[256u + mc_case * TRI_STRIDE + k]);
        let a = edge_a[e];
        let b = edge_b[e];
        let t = clamp(f[a] / (f[a] - f[b]), 0.0, 1.0);
        let ca = base + corner_offset(a);
        let cb = base + corner_offset(b);
        let pa = vec3<f32>(ca);
        let pb = vec3<f32>(cb);
        let q = pa + t * (pb - pa);
        let g = gradient(ca) + t * (gradient(cb) - gradient(ca));
        let len = length(g);
        var v: Vertex;
        v.position = texel_world(q.x, q.y, q.z, cfg.voxel_size);
        v.normal = select(vec3<f32>(0.0, 1.0, 0.0), -g / len, len > 1e-20);
        v.occlusion = occlusion_at(select(ca, cb, f[a] > 0.0));
        v.pad = 0.0;
        vertices[slot * cfg.vertex_capacity + index] = v;
    }
}

// One thread per slot: the indirect draw (vertex count, instance count, first vertex, first
// instance) of every slot, clamped to capacity.
@compute @workgroup_size(64)
fn finalize(@builtin(global_invocation_id) gid: vec3<u32>) {
    let slot = gid.x;
    if slot >= cfg.count {
        return;
    }
    let n = atomicLoad(&counters[slot]);
    draw_args[slot * 4u + 0u] = min(n, cfg.vertex_capacity);
    draw_args[slot * 4u + 1u] = 1u;
    draw_args[slot * 4u + 2u] = slot * cfg.vertex_capacity;
    draw_args[slot * 4u + 3u] = 0u;
}
