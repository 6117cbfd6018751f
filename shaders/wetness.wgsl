// Wetness stage: once per step, each texel of the half-resolution wetness volume takes the
// wetness the water particles splatted into it (fixed-point atomics, cleared here), loses a
// little to drying, and is clamped to [0, 1] (the seed's UNORM clamp). Same bindings as
// water_sim.wgsl's group 0, plus the scene's wetness buffer.

//#import shared/water

@group(0) @binding(0) var<uniform> params: WaterParams;
@group(0) @binding(7) var<storage, read_write> wet_accum: array<atomic<u32>>;
@group(0) @binding(8) var<storage, read_write> wet: array<f32>;

@compute @workgroup_size(64)
fn resolve(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = gid.x + gid.y * groups.x * 64u;
    let total = params.wet_dims.x * params.wet_dims.y * params.wet_dims.z;
    if i >= total {
        return;
    }
    let added = f32(atomicExchange(&wet_accum[i], 0u)) / WET_SCALE;
    wet[i] = clamp(wet[i] - params.dry_per_step + added, 0.0, 1.0);
}
