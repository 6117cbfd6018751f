// Dragonfly LOD selection on the GPU: each fly's distance to the camera picks one of three
// levels of detail (below the distances at which its body spans 24 and 8.5 pixels of the
// picture, src/gpu/swarm.rs `lod_distances`), and the fly's index is appended (one atomic add)
// to that level's instance list with the occlusion of the lighting volume at the fly (.w,
// manual trilinear, wrapped on Y; taken here once a fly rather than at each of its vertices);
// the atomics are the instance counts of the three indirect draws, whose other fields the
// application resets before this pass. No positions go back to the CPU.

//#import shared/volume
//#import shared/swarm

@group(0) @binding(0) var<uniform> cfg: SwarmConfig;
@group(0) @binding(1) var<storage, read> flies: array<Dragonfly>;
// Per entry: the fly's index, the bits of its occlusion.
@group(0) @binding(2) var<storage, read_write> lists: array<vec2<u32>>;
// Three draws of (vertex_count, instance_count, first_vertex, first_instance).
@group(0) @binding(3) var<storage, read_write> draws: array<atomic<u32>, 12>;
@group(0) @binding(4) var lighting_tex: texture_3d<f32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= cfg.count {
        return;
    }
    let p = flies[i].position;
    let lod = swarm_lod(distance(p, cfg.eye.xyz), cfg.lod_near, cfg.lod_far);
    let occlusion = saturate(window_trilinear(lighting_tex, swarm_texel(p, cfg.lo), cfg.dims, cfg.window_first).w);
    let slot = atomicAdd(&draws[lod * 4u + 1u], 1u);
    lists[lod * cfg.list_capacity + slot] = vec2<u32>(i, bitcast<u32>(occlusion));
}
