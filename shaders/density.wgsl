// Density stage: evaluates the graph's `density(p)` into a 3D texture, one texel per cell
// corner, for `count` world slices from `first`. World X and Z span [-1, 1]; Y roams, the volume
// wrapping on Y (see shared/volume), so moving the view only generates the new slices. Also the
// exported "fill a 3D texture with the density" shader.

//#import graph
//#import shared/volume
//#import shared/density_out

@group(0) @binding(0) var<uniform> cfg: VolumeConfig;
// @binding(1): density_out, in shared/density_out.

@compute @workgroup_size(VOLUME_WORKGROUP_X, VOLUME_WORKGROUP_Y, VOLUME_WORKGROUP_Z)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= cfg.dims.x || id.y >= cfg.count || id.z >= cfg.dims.z {
        return;
    }
    let slice = cfg.first + i32(id.y);
    let p = texel_world(f32(id.x), f32(slice), f32(id.z), cfg.voxel_size);
    let d = density(p);
    // NaN or infinite densities become air, so one bad node cannot poison the mesh.
    let safe = select(-1.0, clamp(d, -1e6, 1e6), d == d && abs(d) < 3.0e38);
    store_density(vec3<u32>(id.x, wrap_row(slice, cfg.dims.y), id.z), cfg.dims, safe);
}
