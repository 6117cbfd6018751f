// The mesher's occlusion pass, where the mesher ran beside the occlusion march
// (`StageTuning::mesher_beside_march` in src/gpu/stages.rs, shared/mesher_occlusion_later):
// each vertex of the chunks just meshed takes the occlusion of its edge's air corner from the
// lighting volume, done there by now, in place of the edge code the mesher left in its
// occlusion byte (shared/mesh_edge): the vertex the mesher would have written after the
// lighting stage. Run on its own after the lighting stage (shaders/mesher_occlusion.wgsl), or in
// the occlusion stage's fill dispatch where the texels beside rock are all lit by then
// (shaders/occlusion.wgsl `fill_and_mesh_occlusion`). The importer declares the mesher's
// `vertices`, `counters` (as plain words) and `slot_ranges`, and `lighting_tex`.

//#import shared/volume
//#import shared/vertex
//#import shared/mesh_edge

// Chunks the cell rows of mesher config m cover.
fn run_chunks(m: VolumeConfig) -> u32 {
    let first = floor_div(m.first, m.chunk_rows);
    return u32(floor_div(m.first + i32(m.count) - 1, m.chunk_rows) - first + 1);
}

// Vertex `local` of block h of the pass over the chunks of mesher config m, blocks of
// `threads` vertices (block h is block h / chunks of chunk h mod chunks): its occlusion byte.
fn store_vertex_occlusion(m: VolumeConfig, h: u32, local: u32, threads: u32) {
    let chunks = run_chunks(m);
    let slot = wrap_row(floor_div(m.first, m.chunk_rows) + i32(h % chunks), m.slots);
    let range = slot_ranges[slot];
    let i = (h / chunks) * threads + local;
    // The slot's counter keeps the true total, its vertices stop at its capacity.
    if i >= min(counters[slot], range.y) {
        return;
    }
    let v = vertices[range.x + i];
    let c = edge_air_corner(v.position, v.normal_occlusion >> 24u, m.voxel_size);
    let air = vec3<i32>(c.x, i32(wrap_row(c.y, m.dims.y)), c.z);
    let occlusion = occlusion_byte(textureLoad(lighting_tex, air, 0).w);
    vertices[range.x + i].normal_occlusion = (v.normal_occlusion & 0xffffffu) | (occlusion << 24u);
}
