// Mesher stage, last pass where the mesher ran beside the occlusion march
// (`StageTuning::mesher_beside_march` in src/gpu/stages.rs, shared/mesher_occlusion_later):
// each vertex of the chunks just meshed takes the occlusion of its edge's air corner from the
// lighting volume, done by now, in place of the edge code the mesher left in its occlusion
// byte (shared/mesh_edge): the vertex the mesher would have written after the lighting stage.
// One dispatch per run of chunks (the mesher's config), a chunk per workgroup layer (Z), its
// slot's vertices over the workgroups of X and Y.

//#import shared/volume
//#import shared/vertex
//#import shared/mesh_edge

// The mesher's bindings (shaders/mesher.wgsl) that this pass reads, and the lighting volume.
@group(0) @binding(0) var<uniform> cfg: VolumeConfig;
@group(0) @binding(3) var<storage, read_write> vertices: array<PackedVertex>;
@group(0) @binding(4) var<storage, read_write> counters: array<u32>;
@group(0) @binding(6) var<storage, read> slot_ranges: array<vec2<u32>>;
@group(1) @binding(0) var lighting_tex: texture_3d<f32>;

@compute @workgroup_size(64)
fn main(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    let slot = wrap_row(floor_div(cfg.first, cfg.chunk_rows) + i32(group.z), cfg.slots);
    let range = slot_ranges[slot];
    let i = (group.x + group.y * groups.x) * 64u + local;
    // The slot's counter keeps the true total, its vertices stop at its capacity.
    if i >= min(counters[slot], range.y) {
        return;
    }
    let v = vertices[range.x + i];
    let c = edge_air_corner(v.position, v.normal_occlusion >> 24u, cfg.voxel_size);
    let air = vec3<i32>(c.x, i32(wrap_row(c.y, cfg.dims.y)), c.z);
    let occlusion = occlusion_byte(textureLoad(lighting_tex, air, 0).w);
    vertices[range.x + i].normal_occlusion = (v.normal_occlusion & 0xffffffu) | (occlusion << 24u);
}
