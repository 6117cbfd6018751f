// Mesher stage, last pass where the mesher ran beside the occlusion march, on its own after the
// lighting stage (shared/mesh_occlusion): one dispatch per run of chunks (the mesher's config),
// its workgroups in rows, each a block of 64 vertices of one chunk's slot.

//#import shared/mesh_occlusion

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
    store_vertex_occlusion(cfg, group.x + group.y * groups.x, local, 64u);
}
