// Dragonfly LOD selection on the GPU: each fly's distance to the camera picks one of three
// levels of detail (below the distances at which its body spans 24 and 8.5 pixels of the
// picture, src/gpu/swarm.rs `lod_distances`), and the fly's index is appended (one atomic add)
// to that level's instance list; the atomics are the instance counts of the three indirect
// draws, whose other fields the application resets before this pass. No positions go back to
// the CPU.

//#import shared/swarm

@group(0) @binding(0) var<uniform> cfg: SwarmConfig;
@group(0) @binding(1) var<storage, read> flies: array<Dragonfly>;
@group(0) @binding(2) var<storage, read_write> lists: array<u32>;
// Three draws of (vertex_count, instance_count, first_vertex, first_instance).
@group(0) @binding(3) var<storage, read_write> draws: array<atomic<u32>, 12>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= cfg.count {
        return;
    }
    let d = distance(flies[i].position, cfg.eye.xyz);
    let lod = swarm_lod(d, cfg.lod_near, cfg.lod_far);
    let slot = atomicAdd(&draws[lod * 4u + 1u], 1u);
    lists[lod * cfg.list_capacity + slot] = i;
}
