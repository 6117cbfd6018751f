// Which texel's occlusion a mesh vertex takes, where the mesher writes its vertices before the
// lighting volume is done (`StageTuning::mesher_beside_march` in src/gpu/stages.rs): the
// mesher stores, in place of the occlusion's byte of the vertex's packed word (shared/vertex),
// a code of the cut edge the vertex lies on, and the mesher's occlusion pass
// (shared/mesh_occlusion) finds from it and the vertex's position the edge's air corner
// and stores that texel's occlusion there: the value the mesher would have read.
// Bits 0-1: the edge's axis (0 X, 1 Y, 2 Z); bit 2: the vertex lies at least halfway along it
// (t >= 0.5 from the edge's lower corner); bit 3: the air corner is the upper one.

fn edge_code(axis: u32, t: f32, air_is_upper: bool) -> u32 {
    return axis | select(0u, 4u, t >= 0.5) | select(0u, 8u, air_is_upper);
}

// The air corner (texel x, world slice, z) of the cut edge of code `code` on which lies the
// vertex at world position `world` (`texel_world` of a point of the edge, in a volume of cells
// `voxel_size` wide). Off the edge's axis the point is on a texel; along it the lower corner
// is the nearest texel to the point less a quarter (t < 0.5) or three quarters of a cell:
// a margin of a quarter of a cell for the rounding of the world position.
fn edge_air_corner(world: vec3<f32>, code: u32, voxel_size: f32) -> vec3<i32> {
    let q = vec3<f32>(world.x + 1.0, world.y, world.z + 1.0) / voxel_size;
    let axis = code & 3u;
    var c = vec3<i32>(round(q));
    let lower = round(q[axis] - select(0.25, 0.75, (code & 4u) != 0u));
    c[axis] = i32(lower) + select(0, 1, (code & 8u) != 0u);
    return c;
}
